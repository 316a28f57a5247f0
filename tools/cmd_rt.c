/* cmd_rt.c — airbrake hil | replay: the real-time HIL node and its offline
 * replay (rt/rt.h is the manual). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "commands.h"
#include "rt.h"

/* The numbers of the node's options as given (NAN: not given), before they
 * become rt_config's integers. */
typedef struct rt_nums {
    double period_us, input_timeout_ms, bad_frames, counter_max_delta, rate_min_pct, max_catchup_ms, watchdog_periods,
        speed_kmh, xbr_timeout_ms;
} rt_nums;

typedef struct rt_opts {
    cli_model_opts m;
    rt_config cfg;
    rt_nums num;
    int failsafe, pedal_signal, catchup; /* CLI_CHOICE indices, -1: not given */
    int cyclic_only;                     /* CLI_FLAG (an int) */
    const char *scenario;
    const char *iface, *dbc, *map, *record, *stats_json, *in, *out, *expect, *tolerance;
} rt_opts;

/* Options common to hil and replay (the shared model options without those
 * of the offline simulations, and the node's), then the command's own
 * table. Returns 0, 1 (--help printed), -1. */
static int parse(rt_opts *o, int argc, char **argv, const char *cmd, const char *usage, const cli_opt *own)
{
    cli_model_defaults(&o->m);
    o->m.mode = AB_MODE_DEFAULT;
    rt_config_defaults(&o->cfg);
    rt_nums *u = &o->num;
    u->period_us = u->input_timeout_ms = u->bad_frames = u->counter_max_delta = u->rate_min_pct = NAN;
    u->max_catchup_ms = u->watchdog_periods = u->speed_kmh = u->xbr_timeout_ms = NAN;
    o->failsafe = o->pedal_signal = o->catchup = -1;
    cli_opt model[CLI_MODEL_MAX + 1];
    cli_model_table(&o->m, CLI_M_VEHICLE | CLI_M_MODE | CLI_M_SET | CLI_M_EFFECT, NULL, model);
    const cli_opt node[] = {
        CLI_OPT_DBC_MAP(&o->dbc, &o->map),
        CLI_OPT_INT("--period-us", "N", 50, 100000, &u->period_us, "cycle period [1000]"),
        CLI_OPT_NUM("--input-timeout-ms", "N", 1, 60000, &u->input_timeout_ms,
                    "pedal input timeout [3 cycle times of each pedal message]"),
        CLI_OPT_CHOICE("--failsafe", "release|hold", &o->failsafe, "pedal on input timeout [release]"),
        CLI_OPT_CHOICE("--pedal-signal", "travel|force", &o->pedal_signal,
                       "which pedal quantity drives the foot brake valve [travel]"),
        CLI_OPT_STR("--status-msg", "NAME", &o->cfg.status_msg, "status message filled by the loop [HIL_Status]"),
        CLI_OPT_FLAG("--cyclic-only", &o->cyclic_only,
                     "send every message at its cycle time only: ignore the DBC's send on change (rt/rt.h)"),
        CLI_OPT_TEXT("  input monitor (rt/rt.h): a source is disqualified (fail-safe) after N bad frames in a row"),
        CLI_OPT_INT("--bad-frames", "N", 1, 1e6, &u->bad_frames,
                    "bad frames in a row that disqualify a pedal source [3]"),
        CLI_OPT_INT("--counter-max-delta", "N", 1, 1000, &u->counter_max_delta,
                    "rolling counter steps 1 .. N are good (N > 1 tolerates lost frames) [1]"),
        CLI_OPT_INT("--rate-min-pct", "N", 0, 100, &u->rate_min_pct,
                    "a frame sooner than N % of its cycle time is a rate error, 0 = off [0]"),
        CLI_OPT_TEXT("  late cycles (rt/rt.h): the missed time is stepped (catch-up) or dropped"),
        CLI_OPT_CHOICE("--catchup", "step|skip", &o->catchup,
                       "step the model over the missed time, or only one period [step]"),
        CLI_OPT_NUM("--max-catchup-ms", "N", 0.05, RT_MAX_CATCHUP_US / 1000.0, &u->max_catchup_ms,
                    "most model time one late cycle catches up, 1 period .. 1000 ms [100]"),
        CLI_OPT_INT("--watchdog-periods", "N", 0, 1e6, &u->watchdog_periods,
                    "a cycle that missed N periods sends J1939 error values once, 0 = off [0]"),
        CLI_OPT_STR("--scenario", "FILE", &o->scenario,
                    "timed faults, one per line: '1.5 s leak front area=2mm2', '3 s sensor p22 stuck',\n"
                    "'4 s clear leak front', '2 s ramp leak rear area=0..2mm2 over 1 s', 'loss front',\n"
                    "'sensor p21 offset=0.2bar|gain=1.1|error|na', 'drop MESSAGE' (grammar: rt/rt.h)"),
        CLI_OPT_TEXT(
            "  vehicle, XBR, ABS (rt/rt.h): the vehicle layer (model/dynamics.h) runs when the vehicle has it"),
        CLI_OPT_NUM("--speed", "KMH", 0, 250, &u->speed_kmh, "initial vehicle speed, 0 .. 250 [0: standing]"),
        CLI_OPT_NUM("--xbr-timeout-ms", "N", 1, 60000, &u->xbr_timeout_ms,
                    "XBR input timeout: XBR control is released [3 cycle times of the XBR message]"),
        CLI_OPT_REFUSED("--pedal", "a pedal profile of the offline commands; the pedal signal of the node is chosen "
                                   "with --pedal-signal travel|force"),
        CLI_OPT_END,
    };
    const cli_opt *tabs[] = {own, model, node, NULL};
    int rc = cli_parse(cmd, usage, tabs, argc, argv, 1);
    if (rc) {
        return rc;
    }
    rt_config *c = &o->cfg;
    if (!isnan(u->period_us))
        c->period_us = (uint32_t)u->period_us;
    if (!isnan(u->input_timeout_ms))
        c->input_timeout_us = (uint32_t)(u->input_timeout_ms * 1000.0);
    if (!isnan(u->bad_frames))
        c->bad_frames_failsafe = (uint32_t)u->bad_frames;
    if (!isnan(u->counter_max_delta))
        c->counter_max_delta = (uint32_t)u->counter_max_delta;
    if (!isnan(u->rate_min_pct))
        c->rate_min_pct = (uint32_t)u->rate_min_pct;
    if (!isnan(u->max_catchup_ms))
        c->max_catchup_us = (uint32_t)(u->max_catchup_ms * 1000.0 + 0.5);
    if (!isnan(u->watchdog_periods))
        c->watchdog_periods = (uint32_t)u->watchdog_periods;
    if (!isnan(u->speed_kmh))
        c->speed_m_s = u->speed_kmh / 3.6;
    if (!isnan(u->xbr_timeout_ms))
        c->xbr_timeout_us = (uint32_t)(u->xbr_timeout_ms * 1000.0);
    if (o->failsafe >= 0)
        c->failsafe = o->failsafe == 0 ? RT_FAILSAFE_RELEASE : RT_FAILSAFE_HOLD;
    if (o->pedal_signal >= 0)
        c->pedal_source = o->pedal_signal == 0 ? AB_PEDAL_TRAVEL : AB_PEDAL_FORCE;
    if (o->catchup >= 0)
        c->catchup = o->catchup == 0 ? RT_CATCHUP_STEP : RT_CATCHUP_SKIP;
    c->cyclic_only = o->cyclic_only != 0;
    return 0;
}

static int setup(rt_opts *o, const char *cmd, rt_node *n, dbc_db **db, dbc_map **map)
{
    if (cli_model_load(&o->m, cmd))
        return -1;
    char err[1024];
    if (rt_load_dbc(o->dbc, o->map, db, map, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        return -1;
    }
    static ab_dyn_params dyn; /* the vehicle layer (none when the vehicle file has no dynamics) */
    if (ab_dyn_load(o->m.vehicle, &dyn, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: vehicle dynamics: %s\n", cmd, err);
        dbc_map_free(*map);
        dbc_free(*db);
        return -1;
    }
    o->cfg.dyn = &dyn;
    static rt_scenario scn; /* large: static, not on the stack */
    if (o->scenario) {
        if (rt_scenario_load(o->scenario, &scn, err, sizeof err)) {
            fprintf(stderr, "airbrake %s: --scenario %s\n", cmd, err);
            dbc_map_free(*map);
            dbc_free(*db);
            return -1;
        }
        o->cfg.scenario = &scn;
    }
    if (rt_node_init(n, &o->cfg, *db, *map, &o->m.par, o->m.mode, o->m.fx, o->m.nfx, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        dbc_map_free(*map);
        dbc_free(*db);
        return -1;
    }
    if (n->warn[0])
        fprintf(stderr, "airbrake %s: warning: %s\n", cmd, n->warn);
    return 0;
}

/* ---- hil ---- */

static rt_node g_node;   /* large (histograms): static, not on the stack */

int airbrake_cmd_hil(int argc, char **argv)
{
    rt_opts o;
    memset(&o, 0, sizeof o);
    double prio = NAN, cpu = NAN, dur = NAN, flush = NAN;
    const cli_opt own[] = {
        CLI_OPT_STR("--iface", "IFACE", &o.iface, "SocketCAN interface, e.g. vcan0 [required]"),
        CLI_OPT_INT("--prio", "N", 0, 99, &prio, "SCHED_FIFO priority 1..99, 0 = normal policy [80]"),
        CLI_OPT_INT("--cpu", "N", 0, 1023, &cpu, "pin the cycle thread to CPU N [any]"),
        CLI_OPT_STR("--record", "FILE", &o.record,
                    "candump log of every frame received (error and CAN FD frames too) and sent;\n"
                    "whole lines only: after kill -9 at most the last flush interval + 2 ms is lost"),
        CLI_OPT_INT("--record-flush-ms", "N", 1, 10000, &flush,
                    "hand the record's lines to the kernel at least every N ms [20]"),
        CLI_OPT_STR("--stats-json", "FILE", &o.stats_json, "statistics as JSON at exit"),
        CLI_OPT_NUM("--duration", "S", 0.001, 1e7, &dur, "stop after S seconds [until SIGINT/SIGTERM]"),
        CLI_OPT_END,
    };
    static const char usage[] = "usage: airbrake hil --iface IFACE [options]\n"
                                "  the real-time HIL node: pedal from CAN, pressures to CAN, every period;\n"
                                "  SIGUSR1 prints the statistics, SIGINT/SIGTERM end the loop within one period\n";
    int pr = parse(&o, argc, argv, "hil", usage, own);
    if (pr)
        return pr > 0 ? 0 : 2;
    if (!isnan(prio))
        o.cfg.prio = (int)prio;
    if (!isnan(cpu))
        o.cfg.cpu = (int)cpu;
    if (!isnan(flush))
        o.cfg.record_flush_ms = (uint32_t)flush;
    if (!isnan(dur))
        o.cfg.duration_us = (uint64_t)(dur * 1e6);
    if (o.iface == NULL) {
        fprintf(stderr, "airbrake hil: --iface IFACE is required (e.g. vcan0)\n");
        return 2;
    }
    o.cfg.record_ifname = o.iface;
    FILE *rec = NULL;
    if (o.record) {
        rec = fopen(o.record, "w");
        if (!rec) {
            fprintf(stderr, "airbrake hil: --record %s: %s\n", o.record, strerror(errno));
            return 2;
        }
        o.cfg.record = rec;
    }
    dbc_db *db = NULL;
    dbc_map *map = NULL;
    rt_node *n = &g_node;
    if (setup(&o, "hil", n, &db, &map)) {
        if (rec) fclose(rec);
        return 2;
    }
    struct can_transport t, mon;
    memset(&t, 0, sizeof t);
    memset(&mon, 0, sizeof mon);
    mon.sock.fd = -1;
    /* flood protection (rt.h, rt_node_input_filters): the node's IDs on a
     * socket of their own, every other ID on a counting one */
    static struct can_filter filt[CAN_SOCK_FILTERS_MAX], inv[CAN_SOCK_FILTERS_MAX];
    int nf = rt_node_input_filters(n, filt, CAN_SOCK_FILTERS_MAX, false);
    (void)rt_node_input_filters(n, inv, CAN_SOCK_FILTERS_MAX, true);
    struct can_sock_config sc;
    memset(&sc, 0, sizeof sc);
    sc.ifname = o.iface;
    sc.err_mask = CAN_ERR_MASK;
    sc.deliver_error_frames = o.record != NULL;   /* so that the record has them */
    sc.filters = filt;
    sc.n_filters = nf > 0 ? (size_t)nf : 0;
    int rc = 2;
    if (nf < 0) {
        fprintf(stderr, "airbrake hil: the node has more than %d message IDs for the kernel's input filters\n",
                CAN_SOCK_FILTERS_MAX);
        goto out;
    }
    if (can_transport_socketcan(&t, &sc) != 0) {
        fprintf(stderr, "airbrake hil: %s\n", can_transport_error(&t));
        goto out;
    }
    struct can_sock_config mc = sc;
    mc.filters = inv;
    mc.join_filters = true;
    mc.err_mask = 0;
    mc.deliver_error_frames = false;
    if (nf > 0 && can_transport_socketcan(&mon, &mc) != 0) {
        fprintf(stderr, "airbrake hil: the counting socket: %s\n", can_transport_error(&mon));
        can_transport_close(&t);
        can_transport_close(&mon);
        goto out;
    }
    if (nf > 0)
        rt_node_set_monitor(n, &mon);
    /* signals are handled by rt_supervise (sigtimedwait), never in the cycle thread */
    rt_block_signals();
    char err[512];
    if (rt_start(n, &t, err, sizeof err)) {
        fprintf(stderr, "airbrake hil: %s\n", err);
        can_transport_close(&t);
        can_transport_close(&mon);
        goto out;
    }
    fprintf(stderr, "airbrake hil: running on %s, period %u us, vehicle %s, mode %s (SIGUSR1: stats, SIGINT: stop)\n",
            o.iface, o.cfg.period_us, o.m.par.name, ab_mode_name(o.m.mode));
    rt_stats *s = malloc(sizeof *s);
    if (s == NULL) {
        rt_stop(n);
        rt_join(n);
        can_transport_close(&t);
        can_transport_close(&mon);
        goto out;
    }
    (void)rt_supervise(n, stderr);
    rt_join(n);
    can_transport_close(&t);
    can_transport_close(&mon);
    *s = n->stats;
    rt_stats_print(stderr, s, o.cfg.period_us);
    rc = 0;
    if (o.stats_json) {
        FILE *f = fopen(o.stats_json, "w");
        if (!f || rt_stats_json(f, s, o.cfg.period_us) != 0 || fclose(f) != 0) {
            fprintf(stderr, "airbrake hil: --stats-json %s: %s\n", o.stats_json, strerror(errno));
            rc = 2;
        }
    }
    free(s);
out:
    if (rec && fclose(rec) != 0) {
        fprintf(stderr, "airbrake hil: --record %s: %s\n", o.record, strerror(errno));
        rc = 2;
    }
    rt_node_free(n);
    dbc_map_free(map);
    dbc_free(db);
    return rc;
}

/* ---- replay ---- */

int airbrake_cmd_replay(int argc, char **argv)
{
    rt_opts o;
    memset(&o, 0, sizeof o);
    double tail = 0, tt = 0, max_gap = NAN, max_out = NAN;
    int sort = 0;
    const char *iface = NULL;
    const cli_opt own[] = {
        CLI_OPT_STR("--in", "FILE", &o.in, "CAN log of inputs (frames marked ' T' are skipped) [required]"),
        CLI_OPT_STR("--out", "FILE", &o.out, "candump log of every frame the node sends [required]"),
        CLI_OPT_NUM("--tail", "S", 0, 3600, &tail, "keep running S seconds after the last input frame [0]"),
        CLI_OPT_STR("--iface", "NAME", &iface, "replay the frames of interface NAME [the log must have only one]"),
        CLI_OPT_FLAG("--sort", &sort, "order the frames by timestamp [a decreasing timestamp is an error]"),
        CLI_OPT_NUM("--max-gap", "S", 0.001, 864000, &max_gap, "longest gap between consecutive frames [60]"),
        CLI_OPT_NUM("--max-out-mb", "N", 0.001, 1e7, &max_out,
                    "refuse a replay whose output log could exceed N MB [1073.7 = 1 GiB]"),
        CLI_OPT_STR("--expect", "FILE", &o.expect,
                    "compare --out with FILE signal by signal (decoded through the DBC);\n"
                    "prints the first and the largest deviation; exit status 1 on mismatch"),
        CLI_OPT_STR("--tolerance", "T", &o.tolerance,
                    "VALUE (every signal) or SIGNAL=VALUE,MSG.SIGNAL=VALUE,...[,VALUE],\n"
                    "in the signal's DBC unit [0: exact]"),
        CLI_OPT_NUM("--time-tolerance-us", "N", 0, 1e9, &tt, "allowed timestamp difference [0]"),
        CLI_OPT_STR("--stats-json", "FILE", &o.stats_json, "statistics as JSON"),
        CLI_OPT_END,
    };
    static const char usage[] =
        "usage: airbrake replay --in INPUTS.log --out OUT.log [--expect GOLDEN.log [--tolerance T]] [options]\n"
        "  runs the HIL node's cycle on a virtual clock from the log's timestamps, as fast as possible;\n"
        "  the same input gives the same output, byte for byte\n";
    int pr = parse(&o, argc, argv, "replay", usage, own);
    if (pr)
        return pr > 0 ? 0 : 2;
    if (!o.in || !o.out) {
        fprintf(stderr, "airbrake replay: --in FILE and --out FILE are required\n");
        return 2;
    }
    rt_replay_opts ro;
    rt_replay_opts_defaults(&ro);
    ro.tail_us = (uint64_t)(tail * 1e6);
    ro.iface = iface;
    ro.sort = sort != 0;
    if (!isnan(max_gap))
        ro.max_gap_us = (uint64_t)(max_gap * 1e6);
    if (!isnan(max_out))
        ro.max_out_bytes = (uint64_t)(max_out * 1e6);
    o.cfg.prio = 0;
    dbc_db *db = NULL;
    dbc_map *map = NULL;
    rt_node *n = &g_node;
    if (setup(&o, "replay", n, &db, &map))
        return 2;
    int rc = 2;
    char err[1024];
    FILE *out = fopen(o.out, "w");
    if (!out) {
        fprintf(stderr, "airbrake replay: --out %s: %s\n", o.out, strerror(errno));
        goto done;
    }
    rt_replay_result res;
    int r = rt_replay(n, o.in, out, &ro, &res, err, sizeof err);
    if (fclose(out) != 0 && r == 0) {
        snprintf(err, sizeof err, "--out %s: %s", o.out, strerror(errno));
        r = -1;
    }
    if (r != 0) {
        fprintf(stderr, "airbrake replay: %s\n", err);
        goto done;
    }
    fprintf(stderr, "airbrake replay: %llu input frames, %llu ticks of %u us, %llu frames to %s\n",
            (unsigned long long)res.frames_in, (unsigned long long)res.ticks, o.cfg.period_us,
            (unsigned long long)res.frames_out, o.out);
    rc = 0;
    if (o.stats_json) {
        FILE *f = fopen(o.stats_json, "w");
        if (!f || rt_stats_json(f, &n->stats, o.cfg.period_us) != 0 || fclose(f) != 0) {
            fprintf(stderr, "airbrake replay: --stats-json %s: %s\n", o.stats_json, strerror(errno));
            rc = 2;
            goto done;
        }
    }
    if (o.expect) {
        int c = rt_compare_logs(db, o.out, o.expect, o.tolerance, (uint64_t)tt, stdout, err, sizeof err);
        if (c < 0) {
            fprintf(stderr, "airbrake replay: %s\n", err);
            rc = 2;
        } else {
            rc = c;
        }
    }
done:
    rt_node_free(n);
    dbc_map_free(map);
    dbc_free(db);
    return rc;
}
