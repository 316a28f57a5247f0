/* libFuzzer target: the measurement CSV reader.  Any input either reads
 * (then every channel is present, non-empty, finite and strictly
 * increasing in time) or fails with a message naming the file. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "measure.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    measurement m;
    char err[512];
    meas_map map = {{0}};
    if (size > 0 && data[0] == '!') map.column[MEAS_REAR] = "x";   /* exercise --channel too */
    if (meas_read_csv_buf((const char *)data, size, "fuzz.csv", &map, &m, err, sizeof err) == 0) {
        int any = 0;
        for (int k = 0; k < MEAS_NCH; k++) {
            const meas_channel *c = &m.ch[k];
            if (!c->present) continue;
            any = 1;
            if (c->n < 2) __builtin_trap();
            for (size_t i = 0; i < c->n; i++) {
                if (!isfinite(c->t_s[i]) || !isfinite(c->p_pa[i])) __builtin_trap();
                if (i && !(c->t_s[i] > c->t_s[i - 1])) __builtin_trap();
            }
        }
        if (!any) __builtin_trap();
        meas_free(&m);
    } else if (strncmp(err, "fuzz.csv", 8) != 0) {
        __builtin_trap();
    }
    return 0;
}
