/* perf_dbc: DBC parsing cost against file size.
 *
 * Generates DBC texts with 1k, 8k and 32k messages (4 signals each, plus a
 * CM_ BO_, a BA_ BO_ and a VAL_ per message, so that references by ID are
 * resolved too: what large generated files contain) and parses each several
 * times. Prints the median parse time, the time per message and the ratio to
 * the smallest size: a linear parser keeps the per-message time flat (the
 * 8k/1k time ratio near 8, 32k/1k near 32); the parser of a4cecc1 grew
 * quadratically (2.5 s at 8,000 messages).
 *
 * Usage: perf_dbc [RUNS]   (default 5) */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "perf_util.h"
#include "dbc.h"

static char *make_text(unsigned n_msgs, size_t *len)
{
    size_t cap = (size_t)n_msgs * 600u + 4096u, n = 0;
    char *t = malloc(cap);
    if (!t) {
        return NULL;
    }
    n += (size_t)snprintf(t + n, cap - n,
                          "VERSION \"\"\n\nBU_: ECU HIL\n\nBA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n"
                          "BA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n");
    for (unsigned i = 0; i < n_msgs; i++) {
        unsigned long id = 0x80000000ul | (0x18000000ul + i * 7u); /* distinct 29-bit IDs */
        n += (size_t)snprintf(t + n, cap - n,
                              "BO_ %lu M%u: 8 ECU\n"
                              " SG_ A%u : 0|8@1+ (1,0) [0|255] \"\" HIL\n"
                              " SG_ B%u : 15|16@0- (0.1,-40) [-100|100] \"bar\" HIL\n"
                              " SG_ C%u : 32|12@1+ (0.25,0) [0|1000] \"kPa\" HIL\n"
                              " SG_ D%u : 44|4@1+ (1,0) [0|15] \"\" HIL\n\n",
                              id, i, i, i, i, i);
    }
    for (unsigned i = 0; i < n_msgs; i++) {
        unsigned long id = 0x80000000ul | (0x18000000ul + i * 7u);
        n += (size_t)snprintf(t + n, cap - n,
                              "CM_ BO_ %lu \"message %u\";\nBA_ \"GenMsgCycleTime\" BO_ %lu 100;\n"
                              "VAL_ %lu D%u 0 \"off\" 1 \"on\" ;\n",
                              id, i, id, id, i);
    }
    *len = n;
    return t;
}

int main(int argc, char **argv)
{
    int runs = argc > 1 ? atoi(argv[1]) : 5;
    if (runs < 1 || runs > 101) {
        fprintf(stderr, "usage: perf_dbc [RUNS 1..101]\n");
        return 2;
    }
    const unsigned sizes[] = {1000, 8000, 32000};
    double per0 = 0;
    printf("%-10s %-10s %-14s %-16s %s\n", "messages", "MiB", "median_s", "us_per_message", "time_vs_1k");
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        size_t len = 0;
        char *t = make_text(sizes[k], &len);
        if (!t) {
            fprintf(stderr, "perf_dbc: out of memory\n");
            return 1;
        }
        double v[101];
        for (int r = 0; r < runs; r++) {
            dbc_error err;
            double t0 = bench_now_s();
            dbc_db *db = dbc_parse_string(t, len, "bench.dbc", &err);
            v[r] = bench_now_s() - t0;
            if (!db || db->n_messages != sizes[k] || db->n_warnings != 0 ||
                db->messages[sizes[k] - 1].cycle_time_ms != 100) {
                fprintf(stderr, "perf_dbc: parse of %u messages wrong: %s\n", sizes[k], db ? "content" : err.text);
                return 1;
            }
            dbc_free(db);
        }
        double med = bench_median(v, runs);
        if (k == 0) {
            per0 = med;
        }
        printf("%-10u %-10.2f %-14.4f %-16.2f %.1f\n", sizes[k], (double)len / 1048576.0, med, 1e6 * med / sizes[k],
               med / per0);
        free(t);
    }
    return 0;
}
