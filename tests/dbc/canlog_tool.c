/* canlog_tool: helper of canlog_canutils.py.
 *   canlog_tool cat FILE            read FILE with canlog_next, write every frame with canlog_write
 *   canlog_tool convert IN OUT      read IN, write OUT, formats from the extensions (canlog_open_as/canlog_create)
 *   canlog_tool gen SEED N TRUTH    write N random frames (log on stdout) and their fields to TRUTH:
 *                                   "<can_id hex> <len> <fd> <flags> <data hex or ->" per line */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canlog.h"

static unsigned long long g_state;
static unsigned rnd(unsigned n) /* xorshift64*, deterministic */
{
    g_state ^= g_state >> 12;
    g_state ^= g_state << 25;
    g_state ^= g_state >> 27;
    return (unsigned)(((g_state * 2685821657736338717ull) >> 33) % n);
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "cat") == 0) {
        canlog_error err = {0};
        canlog_reader *r = canlog_open(argv[2], &err);
        if (!r) {
            fprintf(stderr, "canlog_tool: %s\n", err.text);
            return 2;
        }
        canlog_frame f;
        int rc;
        while ((rc = canlog_next(r, &f, &err)) == 1) {
            if (canlog_write(stdout, &f) != 0) {
                fprintf(stderr, "canlog_tool: cannot write line %u\n", canlog_line(r));
                canlog_close(r);
                return 2;
            }
        }
        canlog_close(r);
        if (rc < 0) {
            fprintf(stderr, "canlog_tool: %s\n", err.text);
            return 2;
        }
        return 0;
    }
    if (argc == 4 && strcmp(argv[1], "convert") == 0) {
        canlog_error err = {0};
        canlog_reader *r = canlog_open_as(argv[2], CANLOG_FMT_AUTO, &err);
        canlog_writer *w = r ? canlog_create(argv[3], CANLOG_FMT_AUTO, &err) : NULL;
        if (!w) {
            fprintf(stderr, "canlog_tool: %s\n", err.text);
            canlog_close(r);
            return 2;
        }
        canlog_frame f;
        int rc;
        while ((rc = canlog_next(r, &f, &err)) == 1 && canlog_put(w, &f, &err) == 0) {
        }
        canlog_close(r);
        if (rc != 0) {
            fprintf(stderr, "canlog_tool: %s\n", err.text);
            (void)canlog_finish(w, NULL);
            return 2;
        }
        if (canlog_finish(w, &err) != 0) {
            fprintf(stderr, "canlog_tool: %s\n", err.text);
            return 2;
        }
        return 0;
    }
    if (argc == 5 && strcmp(argv[1], "gen") == 0) {
        g_state = strtoull(argv[2], NULL, 10) * 0x9E3779B97F4A7C15ull + 1u;
        unsigned n = (unsigned)strtoul(argv[3], NULL, 10);
        FILE *t = fopen(argv[4], "w");
        if (!t) {
            perror(argv[4]);
            return 2;
        }
        static const unsigned fdlens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
        for (unsigned i = 0; i < n; i++) {
            canlog_frame f;
            memset(&f, 0, sizeof f);
            f.ts_sec = 1600000000u + rnd(100000000u);
            f.ts_usec = rnd(1000000u);
            (void)snprintf(f.ifname, sizeof f.ifname, "%s%u", rnd(2) ? "vcan" : "can", rnd(12));
            unsigned kind = rnd(10);
            f.frame.can_id = rnd(2) ? (rnd(0x20000000u) | CAN_EFF_FLAG) : rnd(0x800u);
            if (kind < 5) {
                f.frame.len = (uint8_t)rnd(9);
            } else if (kind < 6) {
                f.frame.can_id |= CAN_RTR_FLAG;
                f.frame.len = (uint8_t)rnd(9);
            } else if (kind < 9) {
                f.fd = true;
                f.frame.flags = (uint8_t)rnd(4);
                f.frame.len = (uint8_t)fdlens[rnd(16)];
            } else {
                f.frame.can_id = CAN_ERR_FLAG | rnd(0x200u);
                f.frame.len = 8;
            }
            bool rtr = (f.frame.can_id & CAN_RTR_FLAG) != 0;
            for (unsigned k = 0; k < f.frame.len && !rtr; k++) {
                f.frame.data[k] = (uint8_t)rnd(256);
            }
            if (canlog_write(stdout, &f) != 0) {
                fprintf(stderr, "canlog_tool: frame %u not writable\n", i);
                (void)fclose(t);
                return 2;
            }
            fprintf(t, "%08X %u %d %u ", (unsigned)f.frame.can_id, f.frame.len, f.fd, f.frame.flags);
            for (unsigned k = 0; k < f.frame.len && !rtr; k++) {
                fprintf(t, "%02X", f.frame.data[k]);
            }
            fprintf(t, "%s\n", (f.frame.len == 0 || rtr) ? "-" : "");
        }
        return fclose(t) == 0 ? 0 : 2;
    }
    fprintf(stderr, "usage: canlog_tool cat FILE | canlog_tool gen SEED N TRUTHFILE\n");
    return 2;
}
