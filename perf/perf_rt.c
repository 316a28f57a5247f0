/* perf_rt: figures of the real-time HIL node (not a test; prints numbers).
 *
 *   perf_rt jitter SECONDS PRIO [CPU [record]]   the loop over the socketpair test
 *       transport with a bench thread sending the pedal every 10 ms and
 *       draining the outputs: wake-up latency and compute time per cycle
 *       (p50/p99/p99.9/max), overruns, resident memory while running.
 *       perf/rt_jitter.sh runs cyclictest beside it.
 *   perf_rt cost CYCLES                 compute time of rt_node_cycle alone
 *       (virtual clock, default DBC, pedal every 10 cycles, all outputs),
 *       without and with the record's ring push, with 15 faults on, and
 *       with the fault command's neutral effect instances evaluated (not
 *       idle, as before ab_model_effect_idle), alternating, twice; then the
 *       record writer's cost per line (format + write(2)).
 *   perf_rt inout TRIALS PRIO [CYCLE_MS] pedal frame sent by the bench ->
 *       first HIL_Pressures1 frame at the bench that shows a pressure,
 *       each trial a fresh node at rest, cyclic only and with send on
 *       change (rt.h) interleaved at the same phases; CYCLE_MS overrides
 *       the GenMsgCycleTime of HIL_Pressures1 (default DBC: 5).
 */
#define _GNU_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "rt.h"
#include "vehicle.h"

static dbc_db *db;
static dbc_map *map;
static ab_params par;
static rt_node node;

static int64_t now_ns(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void sleep_ns(int64_t ns)
{
    struct timespec d = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
    nanosleep(&d, NULL);
}

static void load(int p1_cycle_ms)
{
    char err[512];
    if (p1_cycle_ms <= 0) {
        if (rt_load_dbc(NULL, NULL, &db, &map, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            exit(1);
        }
    } else {
        const char *key = "BA_ \"GenMsgCycleTime\" BO_ 2365530240 ";
        const char *p = strstr(rt_default_dbc_text, key);
        const char *semi = p ? strchr(p, ';') : NULL;
        if (semi == NULL)
            exit(1);
        size_t len = strlen(rt_default_dbc_text) + 64;
        char *text = malloc(len);
        if (text == NULL)
            exit(1);
        snprintf(text, len, "%.*s%d%s", (int)(p - rt_default_dbc_text + (long)strlen(key)), rt_default_dbc_text,
                 p1_cycle_ms, semi);
        dbc_error e;
        db = dbc_parse_string(text, strlen(text), "bench.dbc", &e);
        free(text);
        if (db == NULL) {
            fprintf(stderr, "%s\n", e.text);
            exit(1);
        }
        map = dbc_map_parse_string(rt_default_map_text, strlen(rt_default_map_text), "map", db, rt_input_quantities,
                                   RT_IN_COUNT, rt_output_quantities, RT_OUT_COUNT, &e);
        if (map == NULL) {
            fprintf(stderr, "%s\n", e.text);
            exit(1);
        }
    }
    if (ab_vehicle_load(AB_DEFAULT_VEHICLE, &par, err, sizeof err) != 0)
        exit(1);
}

static struct can_frame pedal(double travel_pct, unsigned ctr)
{
    const dbc_message *m = dbc_find_message(db, "HIL_PedalCmd");
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = m->id | CAN_EFF_FLAG;
    f.len = 8;
    dbc_signal_encode(dbc_find_signal(m, "PedalTravel"), travel_pct, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "PedalCmd_Counter"), (double)(ctr & 15u), f.data, 8, NULL);
    unsigned s = 0;
    for (int i = 0; i < 7; i++)
        s += f.data[i];
    f.data[7] = (uint8_t)s;
    return f;
}

static long status_kb(const char *key)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (!f)
        return -1;
    char line[256];
    long v = -1;
    size_t kl = strlen(key);
    while (fgets(line, sizeof line, f))
        if (strncmp(line, key, kl) == 0)
            v = strtol(line + kl, NULL, 10);
    fclose(f);
    return v;
}

static void init_node(rt_config *cfg)
{
    char err[256];
    if (rt_node_init(&node, cfg, db, map, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
}

static void print_hist(const char *name, const rt_hist *h)
{
    printf("%-24s n %8llu  p50 %5.0f  p99 %5.0f  p99.9 %5.0f  max %8.1f us\n", name, (unsigned long long)h->n,
           rt_hist_quantile_us(h, 0.5), rt_hist_quantile_us(h, 0.99), rt_hist_quantile_us(h, 0.999),
           (double)h->max_ns / 1e3);
}

static int jitter(double seconds, int prio, int cpu, bool with_record)
{
    load(0);
    struct can_transport loop_end, bench_end;
    if (can_transport_pair(&loop_end, &bench_end, 0, false) != 0)
        return 1;
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.prio = prio;
    cfg.cpu = cpu;
    cfg.duration_us = (uint64_t)(seconds * 1e6);
    FILE *rec = with_record ? tmpfile() : NULL;
    cfg.record = rec;
    init_node(&cfg);
    char err[256];
    if (rt_start(&node, &loop_end, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    struct can_rx_frame rx[64];
    unsigned ctr = 0;
    uint64_t got = 0;
    long rss_max = 0, hwm = 0;
    int64_t t0 = now_ns(CLOCK_MONOTONIC), next = t0;
    while (rt_running(&node)) {
        int64_t t = now_ns(CLOCK_MONOTONIC);
        if (t >= next) {
            /* 1 s full pedal, 1 s released, ... */
            struct can_frame f = pedal(((t - t0) / 1000000000) % 2 ? 0.0 : 100.0, ctr++);
            can_transport_send(&bench_end, &f);
            next += 10000000;
            if (ctr % 100 == 0) {
                long r = status_kb("VmRSS:");
                if (r > rss_max)
                    rss_max = r;
            }
        }
        int r;
        while ((r = can_transport_recv_batch(&bench_end, rx, 64)) > 0)
            got += (uint64_t)r;
        sleep_ns(1000000);
    }
    rt_join(&node);
    hwm = status_kb("VmHWM:");
    const rt_stats *s = &node.stats;
    printf("jitter: %.0f s, period 1000 us, SCHED_FIFO %s prio %d, CPU %s, memory %s\n", seconds,
           s->sched_fifo ? "yes" : "NO", prio, s->cpu_pinned ? "pinned" : "any", s->mem_locked ? "locked" : "NOT locked");
    print_hist("wake-up latency", &s->latency);
    print_hist("compute per cycle", &s->compute);
    printf("overruns %llu, frames in %llu, out %llu (bench got %llu), tx busy %llu\n",
           (unsigned long long)s->overruns, (unsigned long long)s->rx_frames, (unsigned long long)s->tx_frames,
           (unsigned long long)got, (unsigned long long)s->tx_busy);
    printf("resident memory while running: VmRSS max %ld kB, VmHWM %ld kB (node + bench thread, one process%s)\n",
           rss_max, hwm, rec ? ", recording" : "");
    if (rec)
        printf("record: %llu frames passed, %llu written, %llu dropped\n", (unsigned long long)s->record_pushed,
               (unsigned long long)s->record_written, (unsigned long long)s->record_dropped);
    /* machine-readable line for perf/rt_jitter.sh */
    printf("LAT %.0f %.0f %.0f %.1f\n", rt_hist_quantile_us(&s->latency, 0.5), rt_hist_quantile_us(&s->latency, 0.99),
           rt_hist_quantile_us(&s->latency, 0.999), (double)s->latency.max_ns / 1e3);
    if (rec)
        fclose(rec);
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    return 0;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Cycle cost without and with the record (ring push per frame; the ring is
 * emptied between cycles, outside the timing, as the writer thread would),
 * side by side in one run; then the writer's own cost per line (canlog_format
 * + write(2) of whole-line buffers), which is off the 1 kHz path. */
static int cost_variant(long cycles, bool with_record, const rt_scenario *scn, bool busy_neutral, int64_t *t)
{
    struct can_transport loop_end, bench_end;
    if (can_transport_pair(&loop_end, &bench_end, 0, false) != 0)
        return 1;
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.rate_min_pct = 0;   /* the pair's wall-clock stamps are not this virtual clock */
    FILE *rec = with_record ? tmpfile() : NULL;
    cfg.record = rec;
    cfg.scenario = scn;
    init_node(&cfg);
    if (busy_neutral) /* the fault instances at neutral size evaluated every step, as before they were idle */
        for (int i = 0; i < node.model.nfx; i++)
            (void)ab_model_effect_idle(&node.model, i, 0);
    rt_node_set_t0(&node, 0);
    struct can_rx_frame rx[64];
    unsigned ctr = 0;
    for (long k = 0; k < cycles; k++) {
        if (k % 10 == 0) {
            struct can_frame f = pedal((k / 1000) % 2 ? 0.0 : 100.0, ctr++);
            can_transport_send(&bench_end, &f);
        }
        int64_t a = now_ns(CLOCK_MONOTONIC);
        rt_node_cycle(&node, &loop_end, (int64_t)k * 1000000, (int64_t)k * 1000000);
        int64_t b = now_ns(CLOCK_MONOTONIC);
        t[k] = b - a;
        if (with_record)
            atomic_store(&node.ring_tail, atomic_load(&node.ring_head));
        while (can_transport_recv_batch(&bench_end, rx, 64) > 0) {
        }
    }
    qsort(t, (size_t)cycles, sizeof *t, cmp_i64);
    double sum = 0;
    for (long k = 0; k < cycles; k++)
        sum += (double)t[k];
    int64_t t50 = t[(size_t)cycles / 2u];
    printf("  %-22s p50 %.2f us, p99 %.2f us, p99.9 %.2f us, max %.2f us, mean %.2f us (frames out %llu, in %llu, "
           "recorded %llu)\n",
           scn            ? "with 15 faults on:"
           : with_record  ? "with record:"
           : busy_neutral ? "neutral ones not idle:"
                          : "without record:",
           (double)t50 / 1e3, (double)t[(long)(cycles * 0.99)] / 1e3, (double)t[(long)(cycles * 0.999)] / 1e3,
           (double)t[cycles - 1] / 1e3, sum / (double)cycles / 1e3, (unsigned long long)node.stats.tx_frames,
           (unsigned long long)node.stats.rx_accepted, (unsigned long long)node.stats.record_pushed);
    rt_node_free(&node);
    if (rec)
        fclose(rec);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    return 0;
}

static int writer_cost(long lines)
{
    FILE *f = tmpfile();
    if (f == NULL)
        return 1;
    char *buf = malloc(RT_RECORD_WBUF);
    if (buf == NULL) {
        fclose(f);
        return 1;
    }
    canlog_frame lf;
    memset(&lf, 0, sizeof lf);
    strcpy(lf.ifname, "vcan0");
    lf.frame.can_id = 0x0CFF2080 | CAN_EFF_FLAG;
    lf.frame.len = 8;
    lf.dir = 'T';
    size_t used = 0;
    long writes = 0;
    int64_t t_write = 0, t0 = now_ns(CLOCK_MONOTONIC);
    /* 20 ms of default traffic is ~6.4 lines per ms: one write per 130 lines */
    for (long i = 0; i < lines; i++) {
        lf.ts_sec = 1700000000u + (uint64_t)(i / 1000);
        lf.ts_usec = (uint32_t)(i % 1000) * 1000u;
        memcpy(lf.frame.data, &i, sizeof i);
        int len = canlog_format(buf + used, RT_RECORD_WBUF - used, &lf);
        if (len < 0)
            break;
        used += (size_t)len;
        if (i % 130 == 129 || i == lines - 1) {
            int64_t a = now_ns(CLOCK_MONOTONIC);
            if (write(fileno(f), buf, used) != (ssize_t)used)
                break;
            t_write += now_ns(CLOCK_MONOTONIC) - a;
            writes++;
            used = 0;
        }
    }
    int64_t total = now_ns(CLOCK_MONOTONIC) - t0;
    printf("  record writer (its own thread, off the cycle): %.0f ns per line in all (format %.0f ns, write(2) %.1f us "
           "per call of ~130 lines = 20 ms of default traffic)\n",
           (double)total / (double)lines, (double)(total - t_write) / (double)lines,
           (double)t_write / (double)writes / 1e3);
    free(buf);
    fclose(f);
    return 0;
}

static int cost(long cycles)
{
    load(0);
    int64_t *t = malloc((size_t)cycles * sizeof *t);
    if (t == NULL)
        return 1;
    printf("cost: %ld cycles of rt_node_cycle (default DBC, input monitor on, pedal every 10 cycles, all outputs)\n",
           cycles);
    /* faults switched on at 10 ms and left on: physical (leak, stuck seat) and every
     * kind the frames carry (rt.h, "Fault scenario") */
    static const char faults[] = "10 ms leak rear area=1mm2\n10 ms stuck_closed fbv_front\n"
                                 "10 ms sensor p22 noise=0.1bar\n10 ms sensor rear drift=0.1bar/s\n"
                                 "10 ms sensor p21 stuck\n10 ms sensor tank_rear error\n"
                                 "10 ms signal HIL_Strokes.PushRodStrokeFront noise=0.2\n"
                                 "10 ms signal HIL_Pressures1.ChamberPressFront drift=1/s\n"
                                 "10 ms signal HIL_Pressures2.TankPressFront gain=1.1\n"
                                 "10 ms signal B.BrakePrimaryPressure na\n10 ms freeze_counter HIL_Status\n"
                                 "10 ms bad_checksum HIL_Status\n10 ms delay HIL_Pressures1 by=20ms\n"
                                 "10 ms delay HIL_Pressures2 by=50ms\n10 ms drop HIL_Strokes\n";
    static rt_scenario scn;
    char err[256];
    if (rt_scenario_parse(faults, sizeof faults - 1, "bench.scn", &scn, err, sizeof err) != 0) {
        fprintf(stderr, "perf_rt: %s\n", err);
        free(t);
        return 1;
    }
    for (int rep = 0; rep < 2; rep++) /* alternating, twice: the ratios in one run */
        for (int v = 0; v < 4; v++)
            if (cost_variant(cycles, v == 1, v == 2 ? &scn : NULL, v == 3, t) != 0) {
                free(t);
                return 1;
            }
    free(t);
    return writer_cost(cycles);
}

/* One trial: a fresh node at rest, a full-pedal frame at a random phase;
 * returns the time from its send to the first HIL_Pressures1 with p21 > 0
 * at the bench (0: none within 100 ms). */
static int64_t inout_trial(int prio, bool cyclic_only, int64_t phase_us, rt_hist *node_hist, uint64_t *overruns,
                           double *lat_p99_max, int64_t *wake_max_ns)
{
    const dbc_message *p1 = dbc_find_message(db, "HIL_Pressures1");
    const dbc_signal *s21 = dbc_find_signal(p1, "FBVDeliveryPress21");
    struct can_transport loop_end, bench_end;
    if (can_transport_pair(&loop_end, &bench_end, 0, false) != 0)
        exit(1);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.prio = prio;
    cfg.cyclic_only = cyclic_only;
    init_node(&cfg);
    char err[256];
    if (rt_start(&node, &loop_end, err, sizeof err) != 0) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    struct can_rx_frame rx[64];
    sleep_ns(20000000 + phase_us * 1000); /* a random phase of the period and of the message cycles */
    while (can_transport_recv_batch(&bench_end, rx, 64) > 0) {
    }
    struct can_frame f = pedal(100.0, 0);
    int64_t sent = now_ns(CLOCK_REALTIME);
    can_transport_send(&bench_end, &f);
    int64_t seen = 0;
    while (seen == 0 && now_ns(CLOCK_REALTIME) - sent < 100000000) {
        int r = can_transport_recv_batch(&bench_end, rx, 64);
        for (int i = 0; i < r && seen == 0; i++) {
            double v = 0;
            if ((rx[i].frame.can_id & CAN_EFF_MASK) == p1->id &&
                dbc_signal_decode(s21, rx[i].frame.data, rx[i].frame.len, &v) == DBC_OK && v > 0)
                seen = rx[i].ts_ns;
        }
        if (seen == 0) {
            /* busy-poll briefly: the bench's own latency should not be measured */
            struct timespec d = {0, 20000};
            nanosleep(&d, NULL);
        }
    }
    rt_stop(&node);
    rt_join(&node);
    *overruns += node.stats.overruns;
    *wake_max_ns = (int64_t)node.stats.latency.max_ns;
    double p99 = rt_hist_quantile_us(&node.stats.latency, 0.99);
    if (p99 > *lat_p99_max)
        *lat_p99_max = p99;
    for (uint32_t i = 0; i <= RT_HIST_US; i++)
        node_hist->bin[i] += node.stats.in_out.bin[i];
    node_hist->n += node.stats.in_out.n;
    if (node.stats.in_out.max_ns > node_hist->max_ns)
        node_hist->max_ns = node.stats.in_out.max_ns;
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    return seen ? seen - sent : 0;
}

/* Pedal -> pressure frame latency, cyclic only (the database's cycle, as
 * before send on change) and with send on change, trial by trial
 * interleaved at the same random phases: the two side by side in one run. */
static int inout(int trials, int prio, int p1_cycle_ms)
{
    load(p1_cycle_ms);
    int64_t *lat[2];
    rt_hist *node_hist[2];
    int ok[2] = {0, 0}, beyond[2] = {0, 0};
    uint64_t overruns[2] = {0, 0};
    double lat_p99_max[2] = {0, 0};
    for (int v = 0; v < 2; v++) {
        lat[v] = malloc((size_t)trials * sizeof *lat[v]);
        node_hist[v] = calloc(1, sizeof *node_hist[v]);
    }
    if (lat[0] == NULL || lat[1] == NULL || node_hist[0] == NULL || node_hist[1] == NULL) {
        for (int v = 0; v < 2; v++) {
            free(lat[v]);
            free(node_hist[v]);
        }
        return 1;
    }
    srand(12345);
    for (int tr = 0; tr < trials; tr++) {
        int64_t phase_us = rand() % 10000;
        for (int v = 0; v < 2; v++) {
            int64_t wake = 0;
            int64_t d = inout_trial(prio, v == 0, phase_us, node_hist[v], &overruns[v], &lat_p99_max[v], &wake);
            if (d > 0)
                lat[v][ok[v]++] = d;
            /* the goal: one period + the wake-up latency (this trial's worst) + 0.3 ms for the bench's side */
            if (d <= 0 || d > 1000000 + wake + 300000)
                beyond[v]++;
        }
    }
    printf("inout: HIL_Pressures1 every %d ms, period 1000 us, %d trials each (interleaved, same phases), SCHED_FIFO "
           "prio %d\n",
           p1_cycle_ms > 0 ? p1_cycle_ms : 5, trials, prio);
    for (int v = 0; v < 2; v++) {
        int n = ok[v];
        size_t i50 = (size_t)n / 2u;
        qsort(lat[v], (size_t)n, sizeof *lat[v], cmp_i64);
        printf(" %s (%d answered)\n",
               v == 0 ? "cyclic only (cfg.cyclic_only: as before send on change)"
                      : "send on change (the DBC's HilSpont* attributes)",
               n);
        if (n > 0)
            printf("  bench: pedal frame sent -> first HIL_Pressures1 with p21 > 0 received: p50 %.0f us, p99 %.0f "
                   "us, max %.0f us (min %.0f us)\n",
                   (double)lat[v][i50] / 1e3, (double)lat[v][(int)(n * 0.99)] / 1e3, (double)lat[v][n - 1] / 1e3,
                   (double)lat[v][0] / 1e3);
        print_hist("  node: pedal rx -> first frame sent", node_hist[v]);
        printf("  wake-up latency p99 (worst trial) %.0f us, overruns %llu; %d of %d trials later than 1 period + "
               "their worst wake-up + 0.3 ms\n",
               lat_p99_max[v], (unsigned long long)overruns[v], beyond[v], trials);
        /* machine-readable: variant p50_us p99_us */
        if (n > 0)
            printf("INOUT %s %.0f %.0f\n", v == 0 ? "cyclic" : "onchange", (double)lat[v][i50] / 1e3,
                   (double)lat[v][(int)(n * 0.99)] / 1e3);
        free(lat[v]);
        free(node_hist[v]);
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 3 && strcmp(argv[1], "jitter") == 0)
        return jitter(atof(argv[2]), argc > 3 ? atoi(argv[3]) : 80, argc > 4 ? atoi(argv[4]) : -1,
                      argc > 5 && strcmp(argv[5], "record") == 0);
    if (argc >= 3 && strcmp(argv[1], "cost") == 0)
        return cost(atol(argv[2]));
    if (argc >= 3 && strcmp(argv[1], "inout") == 0)
        return inout(atoi(argv[2]), argc > 3 ? atoi(argv[3]) : 80, argc > 4 ? atoi(argv[4]) : 0);
    fprintf(stderr,
            "usage: perf_rt jitter SECONDS [PRIO [CPU [record]]] | cost CYCLES | inout TRIALS [PRIO [CYCLE_MS]]\n");
    return 2;
}
