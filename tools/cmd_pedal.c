/* cmd_pedal.c — airbrake pedal | drive: the pedal frames of a --pedal profile,
 * written to a log or sent live (see cmd_pedal.h).
 *
 *   airbrake pedal --pedal SPEC --out FILE [--format F] [options]
 *   airbrake drive --iface IFACE --pedal SPEC [options]
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "canlog.h"
#include "cli.h"
#include "cmd_pedal.h"
#include "commands.h"
#include "rt.h"

/* ---- the frame generator ------------------------------------------------------- */

static long find_suffix(const dbc_message *m, const char *suffix)
{
    size_t b = strlen(suffix);
    for (size_t i = 0; i < m->n_signals; i++) {
        size_t a = strlen(m->signals[i].name);
        if (a >= b && strcmp(m->signals[i].name + a - b, suffix) == 0) {
            return (long)i;
        }
    }
    return -1;
}

int pedal_gen_init(pedal_gen *g, const ab_pedal *pd, const dbc_db *db, const dbc_map *map, uint32_t period_us,
                   char *err, size_t errlen)
{
    (void)db;
    memset(g, 0, sizeof *g);
    bool force = pd->source == AB_PEDAL_FORCE;
    size_t q = force ? RT_IN_PEDAL_FORCE_N : RT_IN_PEDAL_TRAVEL_PCT;
    const dbc_binding *b = dbc_map_find(map, DBC_MAP_INPUT, q);
    if (!b) {
        snprintf(err, errlen, "the map binds no signal to %s: nothing to send the %s profile in",
                 rt_input_quantities[q].name, force ? "force" : "travel");
        return -1;
    }
    if (b->msg->dlc_bytes > CAN_MAX_DLEN) {
        snprintf(err, errlen, "pedal message %s is %u bytes: only classic frames (<= 8) are sent", b->msg->name,
                 b->msg->dlc_bytes);
        return -1;
    }
    g->pd = pd;
    g->msg = b->msg;
    g->value_sig = (long)b->signal_index;
    g->si_per_unit = b->si_per_unit;
    g->si_scale = force ? 1.0 : 100.0; /* ab_pedal: travel 0..1, force in N */
    g->counter_sig = find_suffix(b->msg, "Counter");
    g->checksum_sig = find_suffix(b->msg, "Checksum");
    if (period_us == 0) {
        period_us = b->msg->cycle_time_ms > 0 ? (uint32_t)b->msg->cycle_time_ms * 1000u : 10000u;
    }
    g->period_us = period_us;
    g->can_id = b->msg->id | (b->msg->extended ? CAN_EFF_FLAG : 0u);
    return 0;
}

int pedal_gen_frame(const pedal_gen *g, uint64_t k, struct can_frame *out)
{
    double values[64] = {0};
    const dbc_message *m = g->msg;
    if (m->n_signals > sizeof values / sizeof values[0]) {
        return -1;
    }
    double t_s = (double)k * (double)g->period_us * 1e-6;
    values[g->value_sig] = g->si_scale * ab_pedal_at(g->pd, t_s) / g->si_per_unit;
    uint8_t data[DBC_MAX_FRAME_BYTES];
    size_t len = 0;
    if (dbc_message_encode(m, values, data, sizeof data, &len, NULL) == DBC_EINVAL || len > CAN_MAX_DLEN) {
        return -1;
    }
    if (g->counter_sig >= 0) {
        const dbc_signal *c = &m->signals[g->counter_sig];
        uint64_t mask = c->length_bits >= 64u ? UINT64_MAX : ((uint64_t)1 << c->length_bits) - 1u;
        (void)dbc_raw_insert(c, k & mask, data, len);
    }
    if (g->checksum_sig >= 0) {
        const dbc_signal *c = &m->signals[g->checksum_sig];
        (void)dbc_raw_insert(c, dbc_checksum_sum8(c, data, len), data, len);
    }
    memset(out, 0, sizeof *out);
    out->can_id = g->can_id;
    out->len = (uint8_t)len;
    memcpy(out->data, data, len);
    return 0;
}

long pedal_frames(const pedal_gen *g, uint64_t n_frames, int64_t start_ns, pedal_wait_fn wait_until, void *wait_ctx,
                  pedal_put_fn put, void *put_ctx)
{
    long taken = 0;
    for (uint64_t k = 0; k < n_frames; k++) {
        if (wait_until) {
            wait_until(wait_ctx, start_ns + (int64_t)k * (int64_t)g->period_us * 1000);
        }
        struct can_frame f;
        if (pedal_gen_frame(g, k, &f) != 0) {
            return -1;
        }
        int rc = put(put_ctx, k, &f);
        if (rc < 0) {
            return -1;
        }
        taken += rc > 0;
    }
    return taken;
}

typedef struct bus_sink {
    struct can_transport *t;
    unsigned long *busy;
} bus_sink;

/* pedal_put_fn of the live sender: 1 sent, 0 not taken (queue full, counted), -1 error */
static int put_bus(void *ctx, uint64_t k, const struct can_frame *f)
{
    (void)k;
    bus_sink *s = ctx;
    int rc = can_transport_send(s->t, f);
    if (rc == 0 && s->busy) {
        (*s->busy)++;
    }
    return rc < 0 ? -1 : rc > 0;
}

long pedal_drive(struct can_transport *t, const pedal_gen *g, uint64_t n_frames, int64_t start_ns,
                 pedal_wait_fn wait_until, void *ctx, unsigned long *busy)
{
    bus_sink s = {.t = t, .busy = busy};
    return pedal_frames(g, n_frames, start_ns, wait_until, ctx, put_bus, &s);
}

/* ---- the commands ------------------------------------------------------------------ */

static const char k_pedal_usage[] =
    "usage: airbrake pedal --pedal SPEC --out FILE [--format candump|asc|csv] [options]\n"
    "       airbrake drive --iface IFACE --pedal SPEC [options]\n"
    "\n"
    "pedal  writes the pedal frames of a profile to a CAN log (format from the\n"
    "       extension: .log candump -L, .asc Vector ASC, .csv python-can CSV).\n"
    "drive  sends them live on IFACE, one frame per period (CLOCK_MONOTONIC,\n"
    "       absolute deadlines), for benches without canplayer scripts.\n"
    "\n"
    "SPEC is the --pedal grammar of airbrake response/sim: standard, step:..., ramp:...,\n"
    "repeat:..., csv:FILE (levels in % travel, or N for a force profile). The profile\n"
    "is sampled at t = k * period and encoded through the DBC and map into the\n"
    "message of the map's first pedal_travel_pct binding (pedal_force_n for force);\n"
    "a '...Counter' signal rolls, a '...Checksum' signal is the sum of the other bytes.\n"
    "\n"
    "options:\n";

typedef struct pedal_opts {
    cli_model_opts m;
    const char *dbc, *map, *out, *iface, *log_iface;
    canlog_fmt fmt;
    double period_ms, duration_s, t0_s;
} pedal_opts;

/* pedal (to a log) or drive (live): the options of `cmd`. 0, 1 (--help), -1. */
static int parse_opts(pedal_opts *o, int argc, char **argv, const char *cmd)
{
    memset(o, 0, sizeof *o);
    cli_model_defaults(&o->m);
    o->fmt = CANLOG_FMT_AUTO;
    o->t0_s = 1700000000.0;
    o->log_iface = "vcan0";
    o->duration_s = -1;
    bool live = strcmp(cmd, "drive") == 0;
    cli_opt model[CLI_MODEL_MAX + 1];
    cli_model_table(&o->m, CLI_M_VEHICLE | CLI_M_MODE | CLI_M_PEDAL | CLI_M_SET, NULL, model);
    const cli_opt own[] = {
        CLI_OPT_DBC_MAP(&o->dbc, &o->map),
        CLI_OPT_NUM("--period-ms", "MS", 0.1, 60000, &o->period_ms, "[the message's GenMsgCycleTime, else 10]"),
        CLI_OPT_NUM("--duration", "S", 0, 86400, &o->duration_s, "[the profile's last point + 1 s]"),
        CLI_OPT_END,
    };
    const cli_opt log_opts[] = {
        CLI_OPT_STR("--out", "FILE", &o->out, "the log: .log, .asc, .csv, or '-' (stdout) with --format [required]"),
        CLI_OPT_FN("--format", "candump|asc|csv", cli_log_format, &o->fmt, "[from the extension of --out]"),
        CLI_OPT_NUM("--t0", "EPOCH_S", 0, 1e11, &o->t0_s, "time of the first frame in the log [1700000000]"),
        CLI_OPT_STR("--log-iface", "NAME", &o->log_iface, "interface name written in the log [vcan0]"),
        CLI_OPT_END,
    };
    const cli_opt bus_opts[] = {
        CLI_OPT_STR("--iface", "IFACE", &o->iface, "SocketCAN interface, e.g. vcan0 [required]"),
        CLI_OPT_END,
    };
    const cli_opt *tabs[] = {live ? bus_opts : log_opts, own, model, NULL};
    int rc = cli_parse(cmd, k_pedal_usage, tabs, argc, argv, 1);
    if (rc) {
        return rc;
    }
    if (!o->m.pedal) {
        fprintf(stderr, "airbrake %s: --pedal SPEC is required (e.g. ramp:at=0.5,time=0.2,level=100,hold=2)\n", cmd);
        return -1;
    }
    return cli_model_load(&o->m, cmd);
}

/* Profile, DBC, map, generator and frame count of the options. */
static int setup(pedal_opts *o, const char *cmd, ab_pedal *pd, dbc_db **db, dbc_map **map, pedal_gen *g,
                 uint64_t *n_frames)
{
    char err[512];
    if (ab_pedal_parse(o->m.pedal, &o->m.par, o->m.mode == AB_MODE_THESIS ? AB_MODE_THESIS : AB_MODE_PHYSICAL, pd, err,
                       sizeof err)) {
        fprintf(stderr, "airbrake %s: --pedal: %s\n", cmd, err);
        return -1;
    }
    if (rt_load_dbc(o->dbc, o->map, db, map, err, sizeof err) != 0) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        return -1;
    }
    uint32_t period_us = o->period_ms > 0 ? (uint32_t)lround(o->period_ms * 1000.0) : 0u;
    if (pedal_gen_init(g, pd, *db, *map, period_us, err, sizeof err) != 0) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        return -1;
    }
    double dur = o->duration_s >= 0 ? o->duration_s : (pd->n > 0 ? pd->t_s[pd->n - 1] : 0.0) + 1.0;
    *n_frames = (uint64_t)llround(dur * 1e6 / g->period_us);
    return 0;
}

/* What pedal and drive work from: options, profile, DBC, map, generator,
 * number of frames. */
typedef struct pedal_job {
    pedal_opts o;
    ab_pedal pd;
    dbc_db *db;
    dbc_map *map;
    pedal_gen g;
    uint64_t n;
} pedal_job;

/* pedal and drive: the options (and the one `cmd` requires), the job set
 * up, then `emit` (the log, or the bus), then freed. The exit status. */
static int run(int argc, char **argv, const char *cmd, int (*emit)(pedal_job *j))
{
    static pedal_job j; /* the profile is large: static, not on the stack */
    memset(&j, 0, sizeof j);
    int pr = parse_opts(&j.o, argc, argv, cmd);
    if (pr) {
        return pr > 0 ? 0 : 2;
    }
    const bool live = strcmp(cmd, "drive") == 0;
    if (live ? !j.o.iface : !j.o.out) {
        fprintf(stderr, "airbrake %s: %s\n", cmd,
                live ? "--iface IFACE is required (e.g. vcan0)"
                     : "--out FILE is required (.log, .asc, .csv, or '-' with --format)");
        return 2;
    }
    int rc = setup(&j.o, cmd, &j.pd, &j.db, &j.map, &j.g, &j.n) ? 2 : emit(&j);
    dbc_map_free(j.map);
    dbc_free(j.db);
    return rc;
}

typedef struct log_sink {
    canlog_writer *w;
    uint64_t t0_us, period_us;
    const char *ifname;
    canlog_error *err;
} log_sink;

/* pedal_put_fn of the log: frame k at t0 + k * period */
static int put_log(void *ctx, uint64_t k, const struct can_frame *cf)
{
    log_sink *s = ctx;
    canlog_frame f;
    memset(&f, 0, sizeof f);
    uint64_t us = s->t0_us + k * s->period_us;
    f.ts_sec = us / 1000000u;
    f.ts_usec = (uint32_t)(us % 1000000u);
    snprintf(f.ifname, sizeof f.ifname, "%s", s->ifname);
    f.frame.can_id = cf->can_id;
    f.frame.len = cf->len;
    memcpy(f.frame.data, cf->data, cf->len);
    return canlog_put(s->w, &f, s->err) != 0 ? -1 : 1;
}

/* airbrake pedal: the frames into a log */
static int to_log(pedal_job *j)
{
    const pedal_gen *g = &j->g;
    canlog_error le = {0};
    canlog_writer *w = canlog_create(j->o.out, j->o.fmt, &le);
    if (!w) {
        fprintf(stderr, "airbrake pedal: %s\n", le.text);
        return 2;
    }
    int rc = 0;
    log_sink sink = {.w = w,
                     .t0_us = (uint64_t)llround(j->o.t0_s * 1e6),
                     .period_us = g->period_us,
                     .ifname = j->o.log_iface,
                     .err = &le};
    if (pedal_frames(g, j->n, 0, NULL, NULL, put_log, &sink) < 0) {
        if (le.text[0]) {
            fprintf(stderr, "airbrake pedal: %s\n", le.text);
        } else {
            fprintf(stderr, "airbrake pedal: message %s cannot be encoded\n", g->msg->name);
        }
        rc = 2;
    }
    if (canlog_finish(w, &le) != 0) {
        fprintf(stderr, "airbrake pedal: %s\n", le.text);
        rc = 2;
    }
    if (rc == 0) {
        fprintf(stderr, "airbrake pedal: %llu frames of %s (%s.%s) every %.3f ms, onset at %.6f s\n",
                (unsigned long long)j->n, g->msg->name, g->msg->name, g->msg->signals[g->value_sig].name,
                g->period_us / 1000.0, j->o.t0_s + j->pd.t_actuation_s);
    }
    return rc;
}

int airbrake_cmd_pedal(int argc, char **argv) { return run(argc, argv, "pedal", to_log); }

static void wait_monotonic(void *ctx, int64_t deadline_ns)
{
    (void)ctx;
    struct timespec ts = {(time_t)(deadline_ns / 1000000000), (long)(deadline_ns % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

/* airbrake drive: the frames sent live, each when its period is due */
static int to_bus(pedal_job *j)
{
    const char *iface = j->o.iface;
    struct can_sock_config cfg;
    memset(&cfg, 0, sizeof cfg);
    cfg.ifname = iface;
    struct can_transport t;
    memset(&t, 0, sizeof t);
    if (can_transport_socketcan(&t, &cfg) != 0) {
        if (t.sock.err[0]) {
            fprintf(stderr, "airbrake drive: %s\n", t.sock.err);
        } else {
            fprintf(stderr, "airbrake drive: %s: %s\n", iface, strerror(errno));
        }
        return 2;
    }
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    int64_t start = (int64_t)now.tv_sec * 1000000000 + now.tv_nsec + 10000000; /* 10 ms lead */
    unsigned long busy = 0;
    long sent = pedal_drive(&t, &j->g, j->n, start, wait_monotonic, NULL, &busy);
    int rc = 0;
    if (sent < 0) {
        fprintf(stderr, "airbrake drive: %s: %s\n", iface, can_transport_error(&t));
        rc = 2;
    } else {
        fprintf(stderr,
                "airbrake drive: %ld of %llu frames of %s sent on %s every %.3f ms (%lu not taken: queue full)\n", sent,
                (unsigned long long)j->n, j->g.msg->name, iface, j->g.period_us / 1000.0, busy);
    }
    can_transport_close(&t);
    return rc;
}

int airbrake_cmd_drive(int argc, char **argv) { return run(argc, argv, "drive", to_bus); }
