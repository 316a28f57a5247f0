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

static const char rt_usage[] =
    "  --dbc FILE            CAN database [dbc/airbrake.dbc, built in]\n"
    "  --map FILE            map of DBC signals to model quantities [dbc/airbrake.map, built in]\n"
    "  --period-us N         cycle period [1000]\n"
    "  --input-timeout-ms N  pedal input timeout [3 cycle times of each pedal message]\n"
    "  --failsafe release|hold  pedal on input timeout [release]\n"
    "  --pedal-signal travel|force  which pedal quantity drives the foot brake valve [travel]\n"
    "  --status-msg NAME     status message filled by the loop [HIL_Status]\n"
    "  input monitor (rt/rt.h): a source is disqualified (fail-safe) after N bad frames in a row\n"
    "  --bad-frames N        bad frames in a row that disqualify a pedal source [3]\n"
    "  --counter-max-delta N rolling counter steps 1 .. N are good (N > 1 tolerates lost frames) [1]\n"
    "  --rate-min-pct N      a frame sooner than N %% of its cycle time is a rate error, 0 = off [0]\n"
    "  late cycles (rt/rt.h): the missed time is stepped (catch-up) or dropped\n"
    "  --catchup step|skip   step the model over the missed time, or only one period [step]\n"
    "  --max-catchup-ms N    most model time one late cycle catches up, 1 period .. 1000 ms [100]\n"
    "  --watchdog-periods N  a cycle that missed N periods sends J1939 error values once, 0 = off [0]\n"
    "  --scenario FILE       timed faults, one per line: '1.5 s leak front area=2mm2', '3 s sensor p22 stuck',\n"
    "                        '4 s clear leak front', '2 s ramp leak rear area=0..2mm2 over 1 s', 'loss front',\n"
    "                        'sensor p21 offset=0.2bar|gain=1.1|error|na', 'drop MESSAGE' (grammar: rt/rt.h)\n"
    "  vehicle, XBR, ABS (rt/rt.h): the vehicle layer (model/dynamics.h) runs when the vehicle has it\n"
    "  --speed KMH           initial vehicle speed, 0 .. 250 [0: standing]\n"
    "  --xbr-timeout-ms N    XBR input timeout: XBR control is released [3 cycle times of the XBR message]\n";

typedef struct rt_opts {
    cli_model_opts m;
    rt_config cfg;
    const char *scenario;
    const char *iface, *dbc, *map, *record, *stats_json, *in, *out, *expect, *tolerance;
    double duration_s, tail_s;
} rt_opts;

/* Options common to hil and replay, plus the command's own (names listed in
 * `own`, stored through `dst`). Returns 0, 1 (--help printed), -1. */
static int parse(rt_opts *o, int argc, char **argv, const char *cmd, const char *usage, const char *const *own,
                 const char **const *dst)
{
    memset(o, 0, sizeof *o);
    cli_model_defaults(&o->m);
    o->m.mode = AB_MODE_DEFAULT;
    rt_config_defaults(&o->cfg);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            /* the shared model options, without those of the offline simulations */
            printf("%s", usage);
            for (const char *l = cli_model_usage; *l;) {
                const char *e = strchr(l, '\n');
                size_t len = e ? (size_t)(e - l + 1) : strlen(l);
                if (strncmp(l, "  --dt ", 7) != 0 && strncmp(l, "  --duration ", 13) != 0 &&
                    strncmp(l, "  --json ", 9) != 0)
                    printf("%.*s", (int)len, l);
                l += len;
            }
            printf("%s", rt_usage);
            return 1;
        }
        bool matched = false;
        for (int k = 0; own[k] != NULL; k++) {
            if (strcmp(a, own[k]) == 0) {
                if (i + 1 >= argc) {
                    fprintf(stderr, "airbrake %s: %s needs a value\n", cmd, a);
                    return -1;
                }
                *dst[k] = argv[++i];
                matched = true;
            }
        }
        if (matched)
            continue;
        static const char *const with_value[] = {"--dbc",
                                                 "--map",
                                                 "--period-us",
                                                 "--input-timeout-ms",
                                                 "--failsafe",
                                                 "--pedal-signal",
                                                 "--status-msg",
                                                 "--bad-frames",
                                                 "--counter-max-delta",
                                                 "--rate-min-pct",
                                                 "--catchup",
                                                 "--max-catchup-ms",
                                                 "--watchdog-periods",
                                                 "--scenario",
                                                 "--speed",
                                                 "--xbr-timeout-ms",
                                                 NULL};
        int idx = -1;
        for (int k = 0; with_value[k] != NULL; k++)
            if (strcmp(a, with_value[k]) == 0)
                idx = k;
        if (idx >= 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "airbrake %s: %s needs a value\n", cmd, a);
                return -1;
            }
            const char *v = argv[++i];
            double x;
            switch (idx) {
            case 0: o->dbc = v; break;
            case 1: o->map = v; break;
            case 2:
                if (cli_number(cmd, a, v, 50, 100000, &x)) return -1;
                o->cfg.period_us = (uint32_t)x;
                break;
            case 3:
                if (cli_number(cmd, a, v, 1, 60000, &x)) return -1;
                o->cfg.input_timeout_us = (uint32_t)(x * 1000.0);
                break;
            case 4:
                if (strcmp(v, "release") == 0) o->cfg.failsafe = RT_FAILSAFE_RELEASE;
                else if (strcmp(v, "hold") == 0) o->cfg.failsafe = RT_FAILSAFE_HOLD;
                else { fprintf(stderr, "airbrake %s: --failsafe '%s' (valid: release, hold)\n", cmd, v); return -1; }
                break;
            case 5:
                if (strcmp(v, "travel") == 0) o->cfg.pedal_source = AB_PEDAL_TRAVEL;
                else if (strcmp(v, "force") == 0) o->cfg.pedal_source = AB_PEDAL_FORCE;
                else { fprintf(stderr, "airbrake %s: --pedal-signal '%s' (valid: travel, force)\n", cmd, v); return -1; }
                break;
            case 6: o->cfg.status_msg = v; break;
            case 7:
                if (cli_number(cmd, a, v, 1, 1e6, &x)) return -1;
                o->cfg.bad_frames_failsafe = (uint32_t)x;
                break;
            case 8:
                if (cli_number(cmd, a, v, 1, 1000, &x)) return -1;
                o->cfg.counter_max_delta = (uint32_t)x;
                break;
            case 9:
                if (cli_number(cmd, a, v, 0, 100, &x)) return -1;
                o->cfg.rate_min_pct = (uint32_t)x;
                break;
            case 10:
                if (strcmp(v, "step") == 0) o->cfg.catchup = RT_CATCHUP_STEP;
                else if (strcmp(v, "skip") == 0) o->cfg.catchup = RT_CATCHUP_SKIP;
                else { fprintf(stderr, "airbrake %s: --catchup '%s' (valid: step, skip)\n", cmd, v); return -1; }
                break;
            case 11:
                if (cli_number(cmd, a, v, 0.05, RT_MAX_CATCHUP_US / 1000.0, &x)) return -1;
                o->cfg.max_catchup_us = (uint32_t)(x * 1000.0 + 0.5);
                break;
            case 12:
                if (cli_number(cmd, a, v, 0, 1e6, &x)) return -1;
                o->cfg.watchdog_periods = (uint32_t)x;
                break;
            case 13:
                o->scenario = v;
                break;
            case 14:
                if (cli_number(cmd, a, v, 0, 250, &x))
                    return -1;
                o->cfg.speed_m_s = x / 3.6;
                break;
            default:
                if (cli_number(cmd, a, v, 1, 60000, &x))
                    return -1;
                o->cfg.xbr_timeout_us = (uint32_t)(x * 1000.0);
                break;
            }
            continue;
        }
        if (strcmp(a, "--pedal") == 0) {
            fprintf(stderr, "airbrake %s: --pedal is a pedal profile of the offline commands; the pedal signal of the "
                            "node is chosen with --pedal-signal travel|force\n", cmd);
            return -1;
        }
        if (strcmp(a, "--duration") == 0 || strcmp(a, "--dt") == 0 || strcmp(a, "--out") == 0 ||
            strcmp(a, "--json") == 0) {
            fprintf(stderr, "airbrake %s: unknown option '%s' (see airbrake %s --help)\n", cmd, a, cmd);
            return -1;
        }
        int rc = cli_model_option(&o->m, argc, argv, &i, cmd);
        if (rc < 0)
            return -1;
        if (rc == 1)
            continue;
        fprintf(stderr, "airbrake %s: unknown option '%s' (see airbrake %s --help)\n", cmd, a, cmd);
        return -1;
    }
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
    const char *prio = NULL, *cpu = NULL, *dur = NULL;
    const char *flush = NULL;
    static const char *const own[] = {"--iface", "--record", "--stats-json", "--prio", "--cpu", "--duration",
                                      "--record-flush-ms", NULL};
    const char **const dst[] = {&o.iface, &o.record, &o.stats_json, &prio, &cpu, &dur, &flush};
    static const char usage[] =
        "usage: airbrake hil --iface IFACE [options]\n"
        "  the real-time HIL node: pedal from CAN, pressures to CAN, every period\n"
        "  --iface IFACE         SocketCAN interface, e.g. vcan0 [required]\n"
        "  --prio N              SCHED_FIFO priority 1..99, 0 = normal policy [80]\n"
        "  --cpu N               pin the cycle thread to CPU N [any]\n"
        "  --record FILE         candump log of every frame received (error and CAN FD frames too) and sent;\n"
        "                        whole lines only: after kill -9 at most the last flush interval + 2 ms is lost\n"
        "  --record-flush-ms N   hand the record's lines to the kernel at least every N ms [20]\n"
        "  --stats-json FILE     statistics as JSON at exit\n"
        "  --duration S          stop after S seconds [until SIGINT/SIGTERM]\n"
        "  SIGUSR1 prints the statistics; SIGINT/SIGTERM end the loop within one period.\n";
    int pr = parse(&o, argc, argv, "hil", usage, own, dst);
    if (pr)
        return pr > 0 ? 0 : 2;
    double x;
    if (prio) {
        if (cli_number("hil", "--prio", prio, 0, 99, &x)) return 2;
        o.cfg.prio = (int)x;
    }
    if (cpu) {
        if (cli_number("hil", "--cpu", cpu, 0, 1023, &x)) return 2;
        o.cfg.cpu = (int)x;
    }
    if (flush) {
        if (cli_number("hil", "--record-flush-ms", flush, 1, 10000, &x)) return 2;
        o.cfg.record_flush_ms = (uint32_t)x;
    }
    if (dur) {
        if (cli_number("hil", "--duration", dur, 0.001, 1e7, &x)) return 2;
        o.cfg.duration_us = (uint64_t)(x * 1e6);
    }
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
    const char *tail = NULL, *time_tol = NULL, *iface = NULL, *max_gap = NULL, *max_out = NULL;
    int sort = 0;
    for (int i = 1; i < argc; i++)   /* the one flag without a value */
        if (strcmp(argv[i], "--sort") == 0) {
            sort = 1;
            for (int j = i; j + 1 < argc; j++)
                argv[j] = argv[j + 1];
            argc--;
            i--;
        }
    static const char *const own[] = {"--in", "--out", "--expect", "--tolerance", "--tail", "--time-tolerance-us",
                                      "--stats-json", "--iface", "--max-gap", "--max-out-mb", NULL};
    const char **const dst[] = {&o.in, &o.out, &o.expect, &o.tolerance, &tail, &time_tol, &o.stats_json,
                                &iface, &max_gap, &max_out};
    static const char usage[] =
        "usage: airbrake replay --in INPUTS.log --out OUT.log [--expect GOLDEN.log [--tolerance T]] [options]\n"
        "  runs the HIL node's cycle on a virtual clock from the log's timestamps, as fast as possible;\n"
        "  the same input gives the same output, byte for byte\n"
        "  --in FILE             candump log of inputs (frames marked ' T' are skipped) [required]\n"
        "  --out FILE            candump log of every frame the node sends [required]\n"
        "  --tail S              keep running S seconds after the last input frame [0]\n"
        "  --iface NAME          replay the frames of interface NAME [the log must have only one]\n"
        "  --sort                order the frames by timestamp [a decreasing timestamp is an error]\n"
        "  --max-gap S           longest gap between consecutive frames [60]\n"
        "  --max-out-mb N        refuse a replay whose output log could exceed N MB [1073.7 = 1 GiB]\n"
        "  --expect FILE         compare --out with FILE signal by signal (decoded through the DBC);\n"
        "                        prints the first and the largest deviation; exit status 1 on mismatch\n"
        "  --tolerance T         VALUE (every signal) or SIGNAL=VALUE,MSG.SIGNAL=VALUE,...[,VALUE],\n"
        "                        in the signal's DBC unit [0: exact]\n"
        "  --time-tolerance-us N allowed timestamp difference [0]\n"
        "  --stats-json FILE     statistics as JSON\n";
    int pr = parse(&o, argc, argv, "replay", usage, own, dst);
    if (pr)
        return pr > 0 ? 0 : 2;
    if (!o.in || !o.out) {
        fprintf(stderr, "airbrake replay: --in FILE and --out FILE are required\n");
        return 2;
    }
    double x = 0;
    if (tail && cli_number("replay", "--tail", tail, 0, 3600, &x)) return 2;
    rt_replay_opts ro;
    rt_replay_opts_defaults(&ro);
    ro.tail_us = (uint64_t)(x * 1e6);
    ro.iface = iface;
    ro.sort = sort != 0;
    if (max_gap) {
        if (cli_number("replay", "--max-gap", max_gap, 0.001, 864000, &x)) return 2;
        ro.max_gap_us = (uint64_t)(x * 1e6);
    }
    if (max_out) {
        if (cli_number("replay", "--max-out-mb", max_out, 0.001, 1e7, &x)) return 2;
        ro.max_out_bytes = (uint64_t)(x * 1e6);
    }
    double tt = 0;
    if (time_tol && cli_number("replay", "--time-tolerance-us", time_tol, 0, 1e9, &tt)) return 2;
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
