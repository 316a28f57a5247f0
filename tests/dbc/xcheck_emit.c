/* xcheck_emit: our side of the canmatrix cross-check (xcheck_canmatrix.py).
 * Usage: xcheck_emit FILE.dbc < cases > results
 * Each input line is one case; each gets exactly one output line:
 *   E <msg> <sig> <phys>        -> E <hex bytes> <status>    dbc_signal_encode into zeroes
 *   R <msg> <sig> <raw hex>     -> R <hex bytes>             dbc_raw_insert into zeroes
 *   D <msg> <hex bytes>         -> D <n> {<sig> s<int>|u<uint>|f <phys %.17g>}  dbc_message_decode
 *   M <msg> <phys> <phys> ...   -> M <hex bytes> <n saturated>           dbc_message_encode
 * The parser's warnings go to stderr as "warning: ..." lines.
 * xcheck_emit FILE.dbc --layout prints what was loaded instead, one line each:
 *   NODE <name>
 *   MSG <name> <id hex> <0|1 extended> <dlc> <comment or ->
 *   SIG <name> <start> <len> <1 Intel|0 Motorola> <+|-> <factor> <offset> <mux> <switch> <ranges> <comment or ->
 *   with mux - | M | m<N> | m<N>M, switch the selecting signal or -, ranges lo-hi,... or -.
 * Errors go to stderr with exit status 2. */
#define _POSIX_C_SOURCE 200809L /* strtok_r */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dbc.h"

static void hex(const uint8_t *d, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        printf("%02X", d[i]);
    }
    if (n == 0) {
        printf("-");
    }
}

static int die(unsigned long line, const char *what)
{
    fprintf(stderr, "xcheck_emit: case line %lu: %s\n", line, what);
    return 2;
}

int main(int argc, char **argv)
{
    if (argc != 2 && !(argc == 3 && strcmp(argv[2], "--layout") == 0)) {
        fprintf(stderr, "usage: xcheck_emit FILE.dbc [--layout] < cases\n");
        return 2;
    }
    dbc_error err = {0};
    dbc_db *db = dbc_parse_file(argv[1], &err);
    if (!db) {
        fprintf(stderr, "xcheck_emit: %s\n", err.text);
        return 2;
    }
    for (size_t i = 0; i < db->n_warnings; i++) {
        fprintf(stderr, "warning: %s\n", db->warnings[i]);
    }
    if (argc == 3) {
        for (size_t i = 0; i < db->n_nodes; i++) {
            printf("NODE %s\n", db->nodes[i].name);
        }
        for (size_t i = 0; i < db->n_messages; i++) {
            const dbc_message *m = &db->messages[i];
            printf("MSG %s %X %d %u %s\n", m->name, (unsigned)m->id, m->extended, m->dlc_bytes,
                   m->comment ? m->comment : "-");
            for (size_t k = 0; k < m->n_signals; k++) {
                const dbc_signal *s = &m->signals[k];
                printf("SIG %s %u %u %d %c %.17g %.17g ", s->name, s->start_bit, s->length_bits,
                       s->byte_order == DBC_INTEL, s->is_signed ? '-' : '+', s->factor, s->offset);
                if (s->mux_role == DBC_MUX_SWITCH) {
                    printf("M - ");
                } else if (s->mux_role == DBC_MUX_MULTIPLEXED) {
                    printf("m%" PRIu64 "%s %s ", s->mux_value, s->is_switch ? "M" : "",
                           s->mux_switch >= 0 ? m->signals[s->mux_switch].name : "-");
                } else {
                    printf("- - ");
                }
                for (size_t r = 0; r < s->n_mux_ranges; r++) {
                    printf("%s%" PRIu64 "-%" PRIu64, r ? "," : "", s->mux_ranges[r].lo, s->mux_ranges[r].hi);
                }
                printf("%s %s\n", s->n_mux_ranges ? "" : "-", s->comment ? s->comment : "-");
            }
        }
        dbc_free(db);
        return 0;
    }
    static char line[1 << 16];
    unsigned long ln = 0;
    int rc = 0;
    while (fgets(line, sizeof line, stdin)) {
        ln++;
        char *save = NULL;
        char *kind = strtok_r(line, " \n", &save);
        char *mname = strtok_r(NULL, " \n", &save);
        if (!kind || !mname) {
            rc = die(ln, "need a kind and a message name");
            break;
        }
        const dbc_message *m = dbc_find_message(db, mname);
        if (!m) {
            rc = die(ln, "unknown message");
            break;
        }
        uint8_t data[DBC_MAX_FRAME_BYTES];
        memset(data, 0, sizeof data);
        if (kind[0] == 'E' || kind[0] == 'R') {
            const dbc_signal *s = dbc_find_signal(m, strtok_r(NULL, " \n", &save));
            char *v = strtok_r(NULL, " \n", &save);
            if (!s || !v) {
                rc = die(ln, "unknown signal or missing value");
                break;
            }
            if (kind[0] == 'E') {
                unsigned flags = 0;
                dbc_status st = dbc_signal_encode(s, strtod(v, NULL), data, m->dlc_bytes, &flags);
                printf("E ");
                hex(data, m->dlc_bytes);
                printf(" %d\n", (int)st);
            } else {
                dbc_status st = dbc_raw_insert(s, strtoull(v, NULL, 16), data, m->dlc_bytes);
                printf("R ");
                hex(data, m->dlc_bytes);
                printf(" %d\n", (int)st);
            }
        } else if (kind[0] == 'D') {
            char *h = strtok_r(NULL, " \n", &save);
            size_t n = h ? strlen(h) / 2 : 0;
            if (!h || n > sizeof data) {
                rc = die(ln, "bad hex");
                break;
            }
            for (size_t i = 0; i < n; i++) {
                unsigned b;
                if (sscanf(h + 2 * i, "%2x", &b) != 1) {
                    return die(ln, "bad hex digit");
                }
                data[i] = (uint8_t)b;
            }
            double vals[512];
            uint8_t present[512];
            if (m->n_signals > 512) {
                rc = die(ln, "too many signals");
                break;
            }
            int k = dbc_message_decode(m, data, n, vals, present);
            printf("D %d", k);
            for (size_t i = 0; i < m->n_signals; i++) {
                if (present[i]) {
                    uint64_t raw = 0;
                    (void)dbc_raw_extract(&m->signals[i], data, n, &raw);
                    const dbc_signal *sg = &m->signals[i];
                    if (sg->value_type != DBC_INTEGER) {
                        printf(" %s f %.17g", sg->name, vals[i]);
                    } else if (sg->is_signed) {
                        printf(" %s s%" PRId64 " %.17g", sg->name, dbc_signal_raw_as_int(sg, raw), vals[i]);
                    } else {
                        printf(" %s u%" PRIu64 " %.17g", sg->name, raw, vals[i]);
                    }
                }
            }
            printf("\n");
        } else if (kind[0] == 'M') {
            double vals[512];
            if (m->n_signals > 512) {
                rc = die(ln, "too many signals");
                break;
            }
            for (size_t i = 0; i < m->n_signals; i++) {
                char *v = strtok_r(NULL, " \n", &save);
                if (!v) {
                    return die(ln, "missing value");
                }
                vals[i] = strtod(v, NULL);
            }
            size_t len = 0, nsat = 0;
            dbc_status st = dbc_message_encode(m, vals, data, sizeof data, &len, &nsat);
            printf("M ");
            hex(data, len);
            printf(" %zu %d\n", nsat, (int)st);
        } else {
            rc = die(ln, "unknown case kind");
            break;
        }
    }
    dbc_free(db);
    return rc;
}
