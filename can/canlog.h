/* canlog: CAN log files behind one reader/writer interface.
 *
 * Formats (canlog_fmt), chosen from the file name's extension or given:
 *   .log  candump -L (can-utils; canplayer, log2asc read it)   CANLOG_FMT_CANDUMP
 *   .asc  Vector ASC (CANoe/CANalyzer; classic and CAN FD)      CANLOG_FMT_ASC
 *   .csv  python-can's CSV (can.CSVWriter/CSVReader)            CANLOG_FMT_CSV
 * Any other extension is an error that names the valid ones (never a silent
 * empty log); so is a file with lines but not one frame of its format.
 * All formats read to the same canlog_frame (absolute time in microseconds,
 * interface, SocketCAN ID flags, FD flags, direction).
 *
 * Vector ASC as read and written here (the subset can-utils' log2asc/asc2log
 * and python-can write):
 *   header  "date <weekday> <month> <day> <h:m:s[.ms]> [am|pm] <year>" (taken
 *           as UTC), "base hex|dec  timestamps absolute|relative", "[no]
 *           internal events logged", "Begin Triggerblock <date>", "// ...";
 *   classic "<t> <ch> <id>[x] Rx|Tx d <dlc> <bytes...> [anything]"
 *           "<t> <ch> <id>[x] Rx|Tx r [<dlc>]"     remote frame
 *           "<t> <ch> ErrorFrame"                   error frame (read as
 *                                                   20000080#00.. as asc2log)
 *   CAN FD  "<t> CANFD <ch> Rx|Tx <id>[x] [name] <brs> <esi> <dlc> <len> <bytes...> [anything]"
 *   <t> is seconds since the date line, channel n is read as interface
 *   "can<n-1>"; written channels number the interfaces 1, 2, ... in order of
 *   appearance; the date line is the first frame's time (UTC) cut to the
 *   millisecond and times are relative to it. Other event lines
 *   (statistics, status, J1939, ...) are skipped and counted. A classic DLC
 *   9..15 (len8_dlc) is read from "d 9".."d f" but written as "d 8", as
 *   log2asc writes it (asc2log skips such lines).
 * python-can CSV: header "timestamp,arbitration_id,extended,remote,error,dlc,data",
 *   rows "1700000000.100000,0x123,0,0,0,4,3q2+7w==" (data base64). It has no
 *   CAN FD flags: a row longer than 8 bytes reads as an FD frame without
 *   BRS/ESI, and writing an FD frame of <= 8 bytes or with flags is an error.
 *
 * candump -L:
 *
 * One frame per line:
 *
 *     (1607120998.528012) vcan0 0E7D3A28#0EE8651E732FBF64
 *     |   seconds  .usec| iface |  ID  #  data (hex, 2 digits per byte)
 *
 *   timestamp  '(' decimal seconds '.' exactly 6 decimals ')'   (candump writes
 *              10-digit seconds, zero-padded; asc2log does not pad)
 *   interface  1..15 characters, no blanks
 *   ID         3 hex digits: 11-bit ID (000..7FF)
 *              8 hex digits: 29-bit ID (CAN_EFF_FLAG), or an error frame when
 *                            the value has CAN_ERR_FLAG (0x20000000) set
 *   '#' data   classic frame: 0..8 bytes; "_<hex>" after 8 bytes gives a
 *              DLC of 9..15 (len8_dlc)
 *   '#R' [n]   RTR frame, optional length digit 0..8 (written only when > 0)
 *   '##' f data  CAN FD: one hex digit of flags (CANFD_BRS 1, CANFD_ESI 2),
 *              then 0..64 bytes; the length must be a valid FD length
 *              (0..8, 12, 16, 20, 24, 32, 48, 64)
 *   " R" / " T" optional direction suffix (asc2log writes it)
 *
 * Upper-case hex is written; both cases are read. Lines that do not start
 * with '(' are not frames (canplayer ignores them): canlog_parse_line returns
 * 0 for them. A line read and written again is byte-identical (the seconds'
 * digit count is kept in the record).
 *
 * Real-time use: canlog_format() writes into a caller buffer and allocates
 * nothing; canlog_write() adds one fwrite() of one line. Reading allocates only
 * in canlog_open().
 */
#ifndef AIRBRAKE_CAN_CANLOG_H
#define AIRBRAKE_CAN_CANLOG_H

#include <linux/can.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CANLOG_IFNAME_MAX 15u   /* characters, as IFNAMSIZ - 1 */
#define CANLOG_LINE_MAX 256u    /* longest valid candump line is < 200 characters + newline */
#define CANLOG_READ_LINE_MAX 1024u /* lines read (ASC FD lines with 64 bytes are ~400) */

typedef struct canlog_frame {
    uint64_t ts_sec;
    uint32_t ts_usec;   /* 0..999999 */
    uint8_t sec_width;  /* digits of ts_sec to write (zero-padded); 0 = 10 like candump */
    char ifname[CANLOG_IFNAME_MAX + 1];
    bool fd;            /* CAN FD frame ("##") */
    char dir;           /* 0, or 'R' / 'T' for a direction suffix */
    uint8_t len8_dlc;   /* classic frames with 8 bytes: DLC 9..15, else 0 */
    /* can_id carries CAN_EFF_FLAG / CAN_RTR_FLAG / CAN_ERR_FLAG as in SocketCAN;
     * len is the payload length; flags the FD flags (fd frames only). */
    struct canfd_frame frame;
} canlog_frame;

typedef struct canlog_error {
    unsigned line;   /* 1-based; 0 when not tied to a line */
    unsigned column; /* 1-based */
    char text[320];  /* "file:line:column: what, what would be valid" */
} canlog_error;

/* Parse one line (without or with its trailing '\n'). `src`/`line_no` name
 * the place in messages (src may be NULL). Returns 1 and fills *out for a
 * frame, 0 for a non-frame line, -1 with *err filled on a malformed line. */
int canlog_parse_line(const char *line, size_t len, const char *src, unsigned line_no, canlog_frame *out,
                      canlog_error *err);

/* Format one frame plus '\n' into buf (NUL-terminated). Returns the number of
 * characters written excluding the NUL, or -1 if the frame is invalid (bad
 * length, ID, interface name) or cap is too small (CANLOG_LINE_MAX always
 * suffices). No allocation. */
int canlog_format(char *buf, size_t cap, const canlog_frame *f);

/* canlog_format + one fwrite. Returns 0, or -1 (invalid frame or write error). */
int canlog_write(FILE *out, const canlog_frame *f);

/* Sequential reader over a file ("-" = stdin). */
typedef struct canlog_reader canlog_reader;

canlog_reader *canlog_open(const char *path, canlog_error *err);
/* Next frame: 1 frame, 0 end of file, -1 error (*err says where and why; the
 * offending line is consumed, so reading may continue). Non-frame lines are
 * skipped and counted in canlog_skipped(); a trailing '\r' (CRLF) is
 * ignored. Lines longer than CANLOG_READ_LINE_MAX are an error, and so is
 * the end of a file that had lines but no frame of its format (-1 once, then
 * 0): it is not a log of that format. */
int canlog_next(canlog_reader *r, canlog_frame *out, canlog_error *err);
unsigned canlog_line(const canlog_reader *r);     /* line number of the last line read */
unsigned canlog_skipped(const canlog_reader *r);  /* non-frame lines skipped so far */
void canlog_close(canlog_reader *r);

/* Valid CAN FD payload lengths: 0..8, 12, 16, 20, 24, 32, 48, 64. */
bool canlog_fd_len_valid(unsigned len);

/* ---- formats --------------------------------------------------------------- */

typedef enum canlog_fmt {
    CANLOG_FMT_UNKNOWN = -1,
    CANLOG_FMT_AUTO = 0, /* from the extension (canlog_fmt_of_path) */
    CANLOG_FMT_CANDUMP,
    CANLOG_FMT_ASC,
    CANLOG_FMT_CSV
} canlog_fmt;

#define CANLOG_FMT_NAMES "candump, asc, csv"

/* "candump" (or "log"), "asc", "csv" -> format; CANLOG_FMT_UNKNOWN otherwise. */
canlog_fmt canlog_fmt_parse(const char *name);
const char *canlog_fmt_name(canlog_fmt f);
/* From the extension: .log candump, .asc ASC, .csv CSV (any case); "-" is
 * candump. Otherwise CANLOG_FMT_UNKNOWN and *err says what is valid (BLF and
 * TRC get a conversion hint). */
canlog_fmt canlog_fmt_of_path(const char *path, canlog_error *err);

/* Open for reading in format `fmt` (CANLOG_FMT_AUTO: from the extension).
 * canlog_open(path) is canlog_open_as(path, CANLOG_FMT_CANDUMP). */
canlog_reader *canlog_open_as(const char *path, canlog_fmt fmt, canlog_error *err);
canlog_fmt canlog_reader_fmt(const canlog_reader *r);
unsigned long canlog_frames(const canlog_reader *r); /* frames returned so far */

/* Writer in any format ("-" = stdout). canlog_put: 0, or -1 with *err (a
 * frame the format cannot carry, a write error). canlog_finish writes the
 * format's trailer, closes and frees (NULL is fine): 0 or -1 (write error).
 * Allocates in canlog_create only. */
typedef struct canlog_writer canlog_writer;
canlog_writer *canlog_create(const char *path, canlog_fmt fmt, canlog_error *err);
int canlog_put(canlog_writer *w, const canlog_frame *f, canlog_error *err);
int canlog_finish(canlog_writer *w, canlog_error *err);

#ifdef __cplusplus
}
#endif
#endif
