/* outputs.c — the table of outputs.h. */
#include "outputs.h"

#include <string.h>

const ab_output_info ab_outputs[AB_OUT_COUNT] = {
#define AB_OUT_ROW_(id, field, unit, stem, cunit, mul, div, fmt)                                                       \
    [AB_OUT_##id] = {#field, unit, offsetof(ab_output, field), stem, cunit, mul, div, fmt},
    AB_OUTPUTS(AB_OUT_ROW_)
#undef AB_OUT_ROW_
};

/* every line names a double of ab_output */
#define AB_OUT_CHECK_(id, field, ...)                                                                                  \
    _Static_assert(sizeof(((ab_output *)0)->field) == sizeof(double), #field " is a double of ab_output");
AB_OUTPUTS(AB_OUT_CHECK_)
#undef AB_OUT_CHECK_

int ab_output_find(const char *s)
{
    for (int k = 0; k < AB_OUT_COUNT; k++)
        if (strcmp(s, ab_outputs[k].name) == 0 || strcmp(s, ab_outputs[k].stem) == 0)
            return k;
    return -1;
}
