/* abs-ecu: the "ABS ECU" of the vcan bench (issue 14).  It reads the node's
 * wheel speeds from the bus (a message of the DBC with four signals ending in
 * FL, FR, RL, RR, unit km/h or m/s), runs the reference ABS controller
 * (bench/abs_ref.h, the same client as `airbrake stop --abs` and
 * test_rt_vehicle) once per wheel-speed frame, and sends the solenoid command
 * message (signals ending in _FL .. _RR: bit 0 hold, bit 1 exhaust; a
 * ...Counter signal rolls, a ...Checksum is the sum of the other bytes, as
 * the node checks) in answer to each frame, and on its own clock when a
 * re-apply pulse ends between frames (abs_ref_timer); a frame's answer that
 * changes nothing is left out when a pulse's end went out since the last
 * frame (on average about one command per wheel-speed frame: the database's
 * cycle time, which its bus-load budget counts).  What it sees is the bus
 * only: the controller's time step is the kernel receive time between two
 * wheel-speed frames, in whole cycle times of the wheel-speed message
 * (abs_ref_sample_dt).
 *
 *   abs-ecu --iface vcan0 --dbc dbc/airbrake_ecu.dbc [--speeds HIL_WheelSpeeds]
 *           [--cmd HIL_AbsCmd] [--duration S]
 * Runs until SIGINT/SIGTERM (or --duration); prints what it did on stderr.
 * Exit 0, 1 on a socket error, 2 on bad arguments or a database without the
 * messages. */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "abs_ref.h"
#include "dbc.h"
#include "socketcan.h"
#include "units.h"

static volatile sig_atomic_t stop_flag;
static void on_signal(int sig)
{
    (void)sig;
    stop_flag = 1;
}

static const char *const wheel_suffix[AB_N_WHEELS] = {"FL", "FR", "RL", "RR"};

/* The signal of msg whose name ends in suffix (the first), or NULL. */
static const dbc_signal *by_suffix(const dbc_message *m, const char *suffix)
{
    size_t ls = strlen(suffix);
    for (size_t i = 0; i < m->n_signals; i++) {
        size_t ln = strlen(m->signals[i].name);
        if (ln >= ls && strcmp(m->signals[i].name + ln - ls, suffix) == 0)
            return &m->signals[i];
    }
    return NULL;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The command frame's layout and the ECU's count of what it sent */
typedef struct cmd_tx {
    const dbc_message *m;
    const dbc_signal *sig[AB_N_WHEELS], *counter, *checksum;
    unsigned cmask, cnt;
    unsigned last[AB_N_WHEELS]; /* the commands sent last */
    unsigned long n_out, n_busy, n_timed, n_active, n_dump;
} cmd_tx;

/* Sends sol (counter +1 per frame the kernel took: a refused one is not a gap in the
 * count); 0, or -1 on a socket error. */
static int send_cmd(struct can_sock *sock, cmd_tx *x, const unsigned sol[AB_N_WHEELS])
{
    struct can_frame c;
    memset(&c, 0, sizeof c);
    c.can_id = x->m->id | (x->m->extended ? CAN_EFF_FLAG : 0u);
    c.len = (uint8_t)x->m->dlc_bytes;
    int any = 0;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        (void)dbc_signal_encode(x->sig[w], (double)sol[w], c.data, c.len, NULL);
        any |= sol[w] != 0;
        x->n_dump += (sol[w] & AB_MOD_EXHAUST) != 0;
    }
    x->n_active += any;
    if (x->counter)
        (void)dbc_signal_encode(x->counter, (double)(x->cnt & x->cmask), c.data, c.len, NULL);
    if (x->checksum)
        (void)dbc_signal_encode(x->checksum, (double)dbc_checksum_sum8(x->checksum, c.data, c.len), c.data, c.len,
                                NULL);
    memcpy(x->last, sol, sizeof x->last);
    int s = can_sock_send(sock, &c);
    if (s == 1) {
        x->n_out++;
        x->cnt++;
    } else if (s == 0)
        x->n_busy++;
    return s < 0 ? -1 : 0;
}

static int usage(FILE *to, int rc)
{
    fprintf(to, "usage: abs-ecu --iface IFACE --dbc FILE [--speeds MSG] [--cmd MSG] [--duration S]\n"
                "  the reference ABS controller (bench/abs_ref.h) on a CAN bus: wheel speeds in (MSG, default\n"
                "  HIL_WheelSpeeds: signals ...FL ...FR ...RL ...RR in km/h or m/s), solenoid commands out\n"
                "  (default HIL_AbsCmd: ..._FL .. _RR, bit 0 hold, bit 1 exhaust; ...Counter, ...Checksum)\n");
    return rc;
}

int main(int argc, char **argv)
{
    const char *iface = NULL, *dbc_path = NULL, *ws_name = "HIL_WheelSpeeds", *cmd_name = "HIL_AbsCmd";
    double duration = 0.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0)
            return usage(stdout, 0);
        if (i + 1 >= argc) {
            fprintf(stderr, "abs-ecu: %s: unknown option or missing value\n", a);
            return usage(stderr, 2);
        }
        const char *v = argv[++i];
        if (strcmp(a, "--iface") == 0)
            iface = v;
        else if (strcmp(a, "--dbc") == 0)
            dbc_path = v;
        else if (strcmp(a, "--speeds") == 0)
            ws_name = v;
        else if (strcmp(a, "--cmd") == 0)
            cmd_name = v;
        else if (strcmp(a, "--duration") == 0) {
            char *end = NULL;
            duration = strtod(v, &end);
            if (end == v || *end || !(duration > 0.0 && duration <= 1e6)) {
                fprintf(stderr, "abs-ecu: --duration '%s': expected seconds, 0 < S <= 1e6\n", v);
                return 2;
            }
        } else {
            fprintf(stderr, "abs-ecu: unknown option '%s'\n", a);
            return usage(stderr, 2);
        }
    }
    if (!iface || !dbc_path) {
        fprintf(stderr, "abs-ecu: --iface and --dbc are required\n");
        return usage(stderr, 2);
    }
    dbc_error e;
    dbc_db *db = dbc_parse_file(dbc_path, &e);
    if (!db) {
        fprintf(stderr, "abs-ecu: %s\n", e.text);
        return 2;
    }
    int rc = 2;
    const dbc_message *ws = dbc_find_message(db, ws_name), *cm = dbc_find_message(db, cmd_name);
    const dbc_signal *wsig[AB_N_WHEELS];
    cmd_tx tx;
    memset(&tx, 0, sizeof tx);
    tx.m = cm;
    double wscale[AB_N_WHEELS];
    struct can_sock sock;
    sock.fd = -1;
    if (!ws || !cm) {
        fprintf(stderr, "abs-ecu: %s: no message %s\n", dbc_path, !ws ? ws_name : cmd_name);
        goto out;
    }
    for (int w = 0; w < AB_N_WHEELS; w++) {
        char suf[8];
        snprintf(suf, sizeof suf, "_%s", wheel_suffix[w]);
        wsig[w] = by_suffix(ws, wheel_suffix[w]);
        tx.sig[w] = by_suffix(cm, suf);
        double off = 0.0;
        if (!wsig[w] || !tx.sig[w]) {
            fprintf(stderr, "abs-ecu: %s: message %s has no signal ending in %s\n", dbc_path,
                    !wsig[w] ? ws_name : cmd_name, !wsig[w] ? wheel_suffix[w] : suf);
            goto out;
        }
        if (ab_unit_find(AB_DIM_SPEED, wsig[w]->unit, 1, &wscale[w], &off) != 0 || off != 0.0) {
            fprintf(stderr, "abs-ecu: %s: %s.%s: unit '%s' is not a speed (valid: %s)\n", dbc_path, ws_name,
                    wsig[w]->name, wsig[w]->unit, ab_dim_units(AB_DIM_SPEED));
            goto out;
        }
    }
    tx.counter = by_suffix(cm, "Counter");
    tx.checksum = by_suffix(cm, "Checksum");
    tx.cmask = tx.counter && tx.counter->length_bits < 32 ? (1u << tx.counter->length_bits) - 1u : 0xFFFFFFFFu;
    struct can_filter flt = {.can_id = ws->id | (ws->extended ? CAN_EFF_FLAG : 0u),
                             .can_mask = (ws->extended ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG};
    struct can_sock_config cfg = {.ifname = iface, .filters = &flt, .n_filters = 1};
    rc = 1;
    if (can_sock_open(&sock, &cfg) != 0) {
        fprintf(stderr, "abs-ecu: %s\n", sock.err);
        goto out;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    abs_ref ecu;
    abs_ref_init(&ecu);
    abs_ref_timer tim;
    memset(&tim, 0, sizeof tim);
    double t_end = duration > 0.0 ? now_s() + duration : INFINITY, t_next = INFINITY;
    double dt_nominal = ws->cycle_time_ms > 0 ? 1e-3 * ws->cycle_time_ms : 0.010;
    int64_t ts_prev = -1;
    unsigned long n_in = 0, n_bad = 0, timed_seen = 0;
    rc = 0;
    while (!stop_flag && now_s() < t_end) {
        /* wait for a wheel-speed frame, or until a pulse ends (the ECU's own clock) */
        double wait = fmin(fmax(t_next - now_s(), 0.0), 0.1);
        struct timespec to = {.tv_sec = 0, .tv_nsec = (long)(wait * 1e9)};
        struct pollfd p = {.fd = sock.fd, .events = POLLIN};
        int pr = ppoll(&p, 1, &to, NULL);
        if (pr < 0 && errno == EINTR)
            continue;
        double t = now_s();
        if (t >= t_next) { /* a re-apply pulse ends between samples */
            unsigned sol[AB_N_WHEELS];
            t_next = abs_ref_timer_at(&tim, t, sol);
            tx.n_timed++;
            if (send_cmd(&sock, &tx, sol) != 0) {
                fprintf(stderr, "abs-ecu: %s\n", sock.err);
                rc = 1;
            }
        }
        if (pr <= 0)
            continue;
        struct can_rx_frame rx[32];
        int r = can_sock_recv_batch(&sock, rx, 32);
        if (r < 0) {
            fprintf(stderr, "abs-ecu: %s\n", sock.err);
            rc = 1;
            break;
        }
        for (int i = 0; i < r; i++) {
            const struct can_frame *f = &rx[i].frame;
            if (f->len < ws->dlc_bytes) {
                n_bad++;
                continue;
            }
            ab_dyn_output seen;
            memset(&seen, 0, sizeof seen);
            int good = 1;
            for (int w = 0; w < AB_N_WHEELS; w++) {
                double v;
                if (dbc_signal_decode(wsig[w], f->data, f->len, &v) != DBC_OK || !isfinite(v))
                    good = 0;
                else
                    seen.w[w].speed_m_s = v * wscale[w];
            }
            if (!good) {
                n_bad++;
                continue;
            }
            /* the step: the samples' spacing, whole cycle times from the receive times'
             * difference (abs_ref_sample_dt), at most 10 of them.  The receive times alone
             * jitter by the node's wake-up latency (p1-p99 7.8-11.6 ms on the emulated bench)
             * while the samples are 10 ms apart on the node's tick grid */
            double dt =
                ts_prev < 0 ? dt_nominal : abs_ref_sample_dt(1e-9 * (double)(rx[i].ts_ns - ts_prev), dt_nominal);
            dt = fmin(dt, 10.0 * dt_nominal);
            ts_prev = rx[i].ts_ns;
            n_in++;
            unsigned sol[AB_N_WHEELS];
            abs_ref_step(&ecu, &seen, dt, sol);
            /* a pulse started here ends pulse_left_s after now, when its command goes out */
            abs_ref_timer_sample(&tim, &ecu, sol, now_s());
            t_next = abs_ref_timer_at(&tim, now_s(), sol);
            /* on change, else once per sample when no pulse's end went out since the last one:
             * at most one frame per sample on average beyond the pulses' ends */
            if (tx.n_timed != timed_seen && memcmp(sol, tx.last, sizeof sol) == 0) {
                timed_seen = tx.n_timed;
                continue;
            }
            if (send_cmd(&sock, &tx, sol) != 0) {
                fprintf(stderr, "abs-ecu: %s\n", sock.err);
                rc = 1;
            }
            timed_seen = tx.n_timed;
        }
    }
    fprintf(stderr,
            "abs-ecu: %lu wheel-speed frames in (%lu unreadable), %lu commands sent (%lu refused: queue full), %lu "
            "with a modulator active, %lu wheel dumps, %lu at a pulse's end on the ECU's clock\n",
            n_in, n_bad, tx.n_out, tx.n_busy, tx.n_active, tx.n_dump, tx.n_timed);
out:
    if (sock.fd >= 0)
        can_sock_close(&sock);
    dbc_free(db);
    return rc;
}
