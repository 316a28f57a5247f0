/* canerr-inject: send CAN error frames (CAN_ERR_FLAG set) on a virtual CAN
 * interface, so the error handling of a receiver can be exercised on vcan.
 * Debian 12's can-utils (2020.11) has no canerrsim; this is our stand-in.
 * Frames are built by can_err_frame_build() (can/socketcan.h, unit-tested).
 *
 * Receivers only see error frames they asked for: e.g.
 *   candump -L vcan0,#FFFFFFFF        (all error classes)
 */
#define _GNU_SOURCE /* nanosleep, getopt */
#include "socketcan.h"

#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void print_usage(FILE *to, const char *prg)
{
    fprintf(to,
            "%s - send CAN error frames on a virtual CAN interface.\n\n"
            "Usage: %s [options] <ifname> <kind> [<kind>...]\n\n"
            "Options:\n"
            "  -n <count>   send the whole sequence <count> times (1..1000000, default 1)\n"
            "  -g <ms>      gap between two frames in ms (0..60000, default 10)\n"
            "  -a <bit>     bit number for 'lostarb' (0..255, 0 = unspecified, default 0)\n"
            "  -f           send even if <ifname> has a CAN controller (not vcan)\n"
            "  -v           print each frame sent, in candump -L format\n"
            "  -l           list the kinds and exit\n"
            "  -h           this help\n\n"
            "Kinds:",
            prg, prg);
    for (int k = 0; k < (int)CAN_ERRK_COUNT; k++)
        fprintf(to, " %s", can_err_kind_name((enum can_err_kind)k));
    fprintf(to,
            "\n\nExample:\n"
            "  %s -v vcan0 warning passive bus-off restarted active\n"
            "  (watch with: candump -L vcan0,#FFFFFFFF)\n",
            prg);
}

/* Parse a whole decimal number in [lo, hi]; 0 on success. */
static int parse_ulong(const char *s, unsigned long lo, unsigned long hi, unsigned long *out)
{
    if (s == NULL || *s == '\0' || *s == '-' || *s == '+')
        return -1;
    char *end = NULL;
    errno = 0;
    const unsigned long v = strtoul(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static void sleep_ms(unsigned long ms)
{
    struct timespec ts = { .tv_sec = (time_t)(ms / 1000UL), .tv_nsec = (long)(ms % 1000UL) * 1000000L };
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

int main(int argc, char **argv)
{
    const char *prg = "canerr-inject";
    unsigned long count = 1, gap_ms = 10, arb_bit = 0;
    bool force = false, verbose = false;
    int opt;
    while ((opt = getopt(argc, argv, "n:g:a:fvlh")) != -1) {
        switch (opt) {
        case 'n':
            if (parse_ulong(optarg, 1, 1000000, &count) != 0) {
                fprintf(stderr, "%s: bad count '-n %s': expected an integer 1..1000000\n", prg,
                        optarg);
                return 2;
            }
            break;
        case 'g':
            if (parse_ulong(optarg, 0, 60000, &gap_ms) != 0) {
                fprintf(stderr, "%s: bad gap '-g %s': expected milliseconds 0..60000\n", prg,
                        optarg);
                return 2;
            }
            break;
        case 'a':
            if (parse_ulong(optarg, 0, 255, &arb_bit) != 0) {
                fprintf(stderr, "%s: bad bit number '-a %s': expected 0..255\n", prg, optarg);
                return 2;
            }
            break;
        case 'f': force = true; break;
        case 'v': verbose = true; break;
        case 'l':
            for (int k = 0; k < (int)CAN_ERRK_COUNT; k++)
                printf("%s\n", can_err_kind_name((enum can_err_kind)k));
            return 0;
        case 'h': print_usage(stdout, prg); return 0;
        default: print_usage(stderr, prg); return 2;
        }
    }
    if (argc - optind < 2) {
        fprintf(stderr, "%s: need an interface and at least one kind\n\n", prg);
        print_usage(stderr, prg);
        return 2;
    }
    const char *ifname = argv[optind];
    enum can_err_kind kinds[64];
    const int n_kinds = argc - optind - 1;
    if (n_kinds > (int)(sizeof kinds / sizeof kinds[0])) {
        fprintf(stderr, "%s: %d kinds given, at most %zu\n", prg, n_kinds,
                sizeof kinds / sizeof kinds[0]);
        return 2;
    }
    for (int i = 0; i < n_kinds; i++) {
        const char *name = argv[optind + 1 + i];
        if (can_err_kind_parse(name, &kinds[i]) != 0) {
            fprintf(stderr, "%s: unknown kind '%s' (argument %d); valid:", prg, name,
                    optind + 2 + i);
            for (int k = 0; k < (int)CAN_ERRK_COUNT; k++)
                fprintf(stderr, " %s", can_err_kind_name((enum can_err_kind)k));
            fprintf(stderr, "\n");
            return 2;
        }
    }

    struct can_link_info li;
    if (can_link_query(ifname, &li) != 0) {
        fprintf(stderr, "%s: %s\n", prg, li.description);
        return 1;
    }
    if (li.has_controller && !force) {
        fprintf(stderr,
                "%s: %s has a CAN controller (%s); error frames are meant for virtual "
                "interfaces (vcan). Use -f to send anyway.\n",
                prg, ifname, li.description);
        return 2;
    }

    static struct can_sock sock;
    const struct can_sock_config cfg = { .ifname = ifname };
    if (can_sock_open(&sock, &cfg) != 0) {
        fprintf(stderr, "%s: %s\n", prg, sock.err);
        return 1;
    }
    int status = 0;
    for (unsigned long rep = 0; rep < count && status == 0; rep++) {
        for (int i = 0; i < n_kinds; i++) {
            struct can_frame f;
            (void)can_err_frame_build(kinds[i], (uint8_t)arb_bit, &f);
            int r = 0;
            for (int tries = 0; tries < 100 && (r = can_sock_send(&sock, &f)) == 0; tries++)
                sleep_ms(1); /* queue full: wait for it to drain */
            if (r != 1) {
                fprintf(stderr, "%s: %s\n", prg,
                        r == 0 ? "send queue stayed full for 100 ms" : sock.err);
                status = 1;
                break;
            }
            if (verbose) {
                printf("%s %08X#", ifname, (unsigned)(f.can_id & (CAN_EFF_MASK | CAN_ERR_FLAG)));
                for (unsigned b = 0; b < f.len; b++)
                    printf("%02X", f.data[b]);
                printf("  (%s)\n", can_err_kind_name(kinds[i]));
            }
            if (gap_ms > 0)
                sleep_ms(gap_ms);
        }
    }
    can_sock_close(&sock);
    return status;
}
