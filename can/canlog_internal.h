/* canlog_internal.h — the reader state shared by the candump reader
 * (canlog.c) and the ASC / CSV formats (canlog_fmt.c). */
#ifndef AIRBRAKE_CAN_CANLOG_INTERNAL_H
#define AIRBRAKE_CAN_CANLOG_INTERNAL_H

#include "canlog.h"

struct canlog_reader {
    FILE *f;
    bool close_f;
    char *name;
    unsigned line;
    unsigned skipped;      /* non-frame lines */
    unsigned unrecognised; /* of those, lines that are not of the format at all */
    unsigned long frames;
    bool eof_reported;
    canlog_fmt fmt;
    /* ASC */
    bool asc_dec;          /* "base dec" */
    uint64_t asc_start_us; /* time of the date / Begin Triggerblock line, UTC */
    /* CSV */
    bool csv_header; /* header line seen */
};

/* One line (no '\n', no '\r') of the reader's format: 1 frame, 0 a line of
 * the format that is no frame (header, event), 2 a line that is not of the
 * format, -1 malformed frame (*err filled). */
int canlog_asc_line(canlog_reader *r, const char *l, size_t n, canlog_frame *out, canlog_error *err);
int canlog_csv_line(canlog_reader *r, const char *l, size_t n, canlog_frame *out, canlog_error *err);

/* "file:line:col: what" into *err (err may be NULL). */
void canlog_set_error(canlog_error *err, const char *src, unsigned line, size_t col0, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

#endif
