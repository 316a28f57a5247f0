/* params.h — the table of vehicle parameters: names, units, ranges.
 * One row per field of ab_params; vehicle files, --set and ab_params_check
 * all go through it, so a parameter is named the same everywhere
 * ("front_chamber.area"). */
#ifndef AIRBRAKE_PARAMS_H
#define AIRBRAKE_PARAMS_H

#include <stddef.h>

#include "effect.h"

typedef struct ab_param_def {
    const char *section, *key;
    ab_dim dim;
    size_t offset;              /* of the double in ab_params */
    double min, max;            /* documented valid range, SI */
    const char *doc;
} ab_param_def;

extern const ab_param_def ab_param_table[];
extern const int ab_n_params;

/* Finds "section.key" or (section, key).  NULL if unknown. */
const ab_param_def *ab_param_find(const char *section, const char *key);
const ab_param_def *ab_param_find_dotted(const char *dotted);
double *ab_param_ptr(ab_params *p, const ab_param_def *d);
double ab_param_get(const ab_params *p, const ab_param_def *d);

/* Lists the valid keys of a section, comma separated, into buf. */
void ab_param_section_keys(const char *section, char *buf, size_t len);

/* Sets "section.key=value with unit", checking the range.  0 or -1 + message. */
int ab_param_set(ab_params *p, const char *assignment, char *err, size_t errlen);

#endif
