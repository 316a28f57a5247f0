/* The real-time loop (rt_start) over the socketpair test transport, with
 * the test as the bench: pedal frames every 10 ms, pressures back at the DBC
 * cycle times; the record of the run; and the same input replayed on the
 * virtual clock gives the same pressures within one period of time skew. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <unistd.h>

#include "rt_test.h"

static rt_node node, vnode;
static ab_params par;

typedef struct sample {
    int64_t t_ns;      /* CLOCK_REALTIME at which the bench received it */
    double p_front_kpa, p_rear_kpa;
} sample;

#define MAX_SAMPLES 4000
static sample samples[MAX_SAMPLES];

/* HIL_Pressures1 frames of a candump log (sent ones only, when the log is
 * a record); *first_rx gets the timestamp of the first received frame. */
static int read_pressures(const char *path, sample *out, int64_t *first_rx)
{
    canlog_error le;
    canlog_reader *rd = canlog_open(path, &le);
    assert_non_null(rd);
    int n = 0;
    canlog_frame lf;
    while (canlog_next(rd, &lf, &le) == 1 && n < MAX_SAMPLES) {
        int64_t t = (int64_t)lf.ts_sec * 1000000000 + (int64_t)lf.ts_usec * 1000;
        if (lf.dir == 'R') {
            if (first_rx && *first_rx == 0)
                *first_rx = t;
            continue;
        }
        struct can_frame f;
        memset(&f, 0, sizeof f);
        f.can_id = lf.frame.can_id;
        f.len = lf.frame.len;
        memcpy(f.data, lf.frame.data, 8);
        if (!t_is(&f, "HIL_Pressures1"))
            continue;
        out[n].t_ns = t;
        out[n].p_front_kpa = t_sig(&f, "HIL_Pressures1", "ChamberPressFront");
        out[n].p_rear_kpa = t_sig(&f, "HIL_Pressures1", "ChamberPressRear");
        n++;
    }
    canlog_close(rd);
    return n;
}

static void test_loop_and_replay_agree(void **state)
{
    (void)state;
    /* HIL_Pressures1 every period, so that both runs can be compared tick by tick */
    t_load("2365530240", 1);
    t_params(&par);
    char rec_path[] = "/tmp/test_rt_loop_rec_XXXXXX";
    int fd = mkstemp(rec_path);
    assert_true(fd >= 0);
    FILE *rec = fdopen(fd, "w");
    assert_non_null(rec);

    struct can_transport loop_end, bench_end;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, false), 0);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.record = rec;
    char err[256];
    t_node_init(&node, &cfg, &par);
    t_node_start(&node, &loop_end);

    /* bench: 100 ms released, 500 ms full pedal, 300 ms released */
    int n = 0;
    unsigned ctr = 0;
    int64_t start = t_now_ns(CLOCK_MONOTONIC);
    int64_t next_pedal = start;
    struct can_rx_frame rx[64];
    double p_before = -1, p_full = -1;
    for (;;) {
        int64_t now = t_now_ns(CLOCK_MONOTONIC);
        int64_t el = now - start;
        if (el > 900000000)
            break;
        if (now >= next_pedal) {
            double travel = (el >= 100000000 && el < 600000000) ? 100.0 : 0.0;
            struct can_frame f = t_pedal(travel, 0, ctr++);
            assert_int_equal(can_transport_send(&bench_end, &f), 1);
            next_pedal += 10000000;
        }
        int r;
        while ((r = can_transport_recv_batch(&bench_end, rx, 64)) > 0) {
            for (int i = 0; i < r; i++) {
                if (!t_is(&rx[i].frame, "HIL_Pressures1") || n >= MAX_SAMPLES)
                    continue;
                samples[n].t_ns = rx[i].ts_ns;
                samples[n].p_front_kpa = t_sig(&rx[i].frame, "HIL_Pressures1", "ChamberPressFront");
                samples[n].p_rear_kpa = t_sig(&rx[i].frame, "HIL_Pressures1", "ChamberPressRear");
                if (el < 95000000)
                    p_before = samples[n].p_front_kpa;
                if (el < 600000000)
                    p_full = samples[n].p_front_kpa;
                n++;
            }
        }
        t_sleep_ns(200000);
    }
    int64_t t_stop = t_now_ns(CLOCK_MONOTONIC);
    rt_stop(&node);
    rt_join(&node);
    int64_t stop_ns = t_now_ns(CLOCK_MONOTONIC) - t_stop;
    assert_int_equal(fclose(rec), 0);
    const rt_stats *st = &node.stats;
    print_message("real-time run: %d pressure frames at the bench, %llu cycles, %llu overruns, latency p99 %.0f us, "
                  "max %.1f us; stop took %.3f ms; record %llu passed / %llu written / %llu dropped\n",
                  n, (unsigned long long)st->cycles, (unsigned long long)st->overruns,
                  rt_hist_quantile_us(&st->latency, 0.99), (double)st->latency.max_ns / 1e3, (double)stop_ns / 1e6,
                  (unsigned long long)st->record_pushed, (unsigned long long)st->record_written,
                  (unsigned long long)st->record_dropped);
    /* ends within one period of rt_stop (plus scheduling slack of a loaded CI machine) */
    assert_true(stop_ns < 20000000);
    /* one Pressures1 per period: ~900 */
    assert_true(n > 800);
    assert_true(p_before >= 0 && p_before < 0.5);   /* at rest before the pedal */
    assert_true(p_full > 300.0);
    assert_true(st->rx_accepted >= 85);
    assert_int_equal(st->rx_dlc_errors + st->rx_checksum_errors + st->counter_errors, 0);
    /* the record lost nothing */
    assert_int_equal(st->record_dropped, 0);
    assert_int_equal(st->record_written, st->record_pushed);
    assert_int_equal(st->record_pushed, st->rx_frames + st->tx_frames);
    FILE *rf = fopen(rec_path, "r");
    assert_non_null(rf);
    char line[256];
    uint64_t lines = 0, t_lines = 0;
    while (fgets(line, sizeof line, rf)) {
        lines++;
        if (strstr(line, " T\n"))
            t_lines++;
    }
    fclose(rf);
    assert_int_equal(lines, st->record_pushed);
    assert_int_equal(t_lines, st->tx_frames);

    /* replay the recorded inputs (frames marked T are skipped) on the virtual clock */
    char out_path[] = "/tmp/test_rt_loop_out_XXXXXX";
    int ofd = mkstemp(out_path);
    assert_true(ofd >= 0);
    FILE *out = fdopen(ofd, "w");
    rt_config vcfg;
    rt_config_defaults(&vcfg);
    t_node_init(&vnode, &vcfg, &par);
    rt_replay_result res;
    if (rt_replay(&vnode, rec_path, out, NULL, &res, err, sizeof err) != 0)
        fail_msg("%s", err);
    fclose(out);
    assert_int_equal(vnode.stats.rx_accepted, st->rx_accepted);

    /* pressures of both runs by time: the real-time ones from the record
     * (stamped with CLOCK_REALTIME at the cycle's wake-up), the virtual ones
     * from the replay (stamped with the virtual tick) */
    static sample v[MAX_SAMPLES], r[MAX_SAMPLES];
    int nv = read_pressures(out_path, v, NULL);
    int64_t first_rx = 0;
    int nr = read_pressures(rec_path, r, &first_rx);
    /* The virtual clock starts at the first input frame's receive time, a
     * little after the wake-up of the real cycle that received it: delta. */
    int64_t delta = -1;
    for (int i = 0; i < nr; i++)
        if (r[i].t_ns <= first_rx)
            delta = first_rx - r[i].t_ns;
    assert_true(delta >= 0 && delta < 1000000);
    /* Same pressures within one period of time skew. The two runs see each
     * input frame at the same tick or one tick apart (the pair transport
     * stamps a frame when the cycle reads it, and that moment's phase within
     * the period varies), so after each pedal edge their pressures may differ
     * by what the pressure changes in one period, and keep that difference
     * while it holds. Bound: per frame of the same tick, |rt - virtual| <=
     * (number of pedal edges = 2) x (largest one-period change of the
     * virtual pressure) + one bit. A wake-up late by k periods (a loaded
     * machine: stats.latency.max) lets the real run see an edge up to k more
     * ticks late, so the bound is 2 x (1 + k) x that change + one bit. A
     * wrong time base, a double step or a lost frame breaks it by far more. */
    double d1 = 0;
    for (int j = 1; j < nv; j++)
        d1 = fmax(d1, fmax(fabs(v[j].p_front_kpa - v[j - 1].p_front_kpa), fabs(v[j].p_rear_kpa - v[j - 1].p_rear_kpa)));
    const double lsb = 0.025;
    const int64_t P = 1000000, slack = 1000; /* log timestamps have 1 us resolution */
    int compared = 0, exact = 0, worst_i = -1;
    double worst = 0;
    for (int i = 0; i < nr; i++) {
        int64_t t = r[i].t_ns + delta;
        int j = -1;
        for (int q = 0; q < nv; q++)
            if (llabs(v[q].t_ns - t) <= P / 2 + slack && (j < 0 || llabs(v[q].t_ns - t) < llabs(v[j].t_ns - t)))
                j = q;
        if (j < 0)
            continue;   /* before the first input frame or after the last */
        compared++;
        double d = fmax(fabs(r[i].p_front_kpa - v[j].p_front_kpa), fabs(r[i].p_rear_kpa - v[j].p_rear_kpa));
        if (d <= lsb + 1e-9)
            exact++;
        if (d > worst) {
            worst = d;
            worst_i = i;
        }
    }
    int64_t late = st->latency.max_ns / P; /* whole periods the latest wake-up was late */
    print_message("compared %d real-time pressure frames with the virtual run's frame of the same tick (%d frames, "
                  "delta %.1f us): %d within one bit; worst |diff| %.3f kPa (frame %d), bound 2 x (1 + %lld late "
                  "periods) x %.3f + %.3f kPa\n",
                  compared, nv, (double)delta / 1e3, exact, worst, worst_i, (long long)late, d1, lsb);
    assert_true(compared > 700);
    assert_true(d1 > 0 && d1 < 20.0);
    assert_true(worst <= 2.0 * (double)(1 + late) * d1 + lsb + 1e-9);

    rt_node_free(&vnode);
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    unlink(rec_path);
    unlink(out_path);
    t_unload();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_loop_and_replay_agree),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
