/* dbc_internal.h — helpers shared by the DBC parser and the map parser. */
#ifndef AIRBRAKE_DBC_INTERNAL_H
#define AIRBRAKE_DBC_INTERNAL_H

#include <stdarg.h>
#include <stdio.h>

#include "dbc.h"

/* Writes "name:line:col: message" (or "name: message" when line is 0) into
 * *err; a NULL err is ignored. */
void dbc_error_vset(dbc_error *err, const char *name, unsigned line, unsigned col, const char *fmt, va_list ap);

/* Reads all of f (closing it) into a new buffer.  Returns it (free() it)
 * with *len set, or NULL with *why set to a message: "read error", "out of
 * memory" or "file is larger than MAX bytes" (written into why_buf). */
char *dbc_slurp(FILE *f, size_t max_bytes, size_t *len, const char **why, char *why_buf, size_t why_len);

#endif
