/* dbc_internal.h — helpers shared by the DBC parser and the map parser. */
#ifndef AIRBRAKE_DBC_INTERNAL_H
#define AIRBRAKE_DBC_INTERNAL_H

#include <stdarg.h>

#include "dbc.h"

/* Writes "name:line:col: message" (or "name: message" when line is 0) into
 * *err; a NULL err is ignored. */
void dbc_error_vset(dbc_error *err, const char *name, unsigned line, unsigned col, const char *fmt, va_list ap);

#endif
