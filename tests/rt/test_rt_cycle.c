/* rt_node_cycle on a virtual clock over the socketpair test transport: the
 * test plays the bench on the other end and calls the cycle itself, so every
 * tick is deterministic. Pressures against an independent model run, DBC
 * cycle times, input timeout and fail-safe, overrun/catch-up accounting, bad
 * input. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <sys/socket.h>

#include "rt_test.h"

#define P_NS 1000000  /* 1 ms */
#define T0 ((int64_t)5000000000)

static rt_node node;
static struct can_transport loop_end, bench_end;
static ab_params par;

T_GROUP_FIXTURE(par)

static void start(const rt_config *cfg_in)
{
    /* The pair stamps frames with the wall clock, which this virtual clock
     * does not follow: no rate monitor here (test_rt_monitor.c tests it with
     * timestamps of its own). */
    rt_config cfg = *cfg_in;
    cfg.rate_min_pct = 0;
    t_pair_start(&node, &cfg, &par, &loop_end, &bench_end, T0);
}

static void stop(void) { t_pair_stop(&node, &loop_end, &bench_end); }

static void bench_send(struct can_frame f) { t_send(&bench_end, f); }

typedef struct seen {
    int n, pressures1, pressures2, strokes, status, b, air1, fault_status;
    double p_front_kpa, p_rear_kpa, p21_kpa; /* last HIL_Pressures1 */
    double timeout, source, alive;    /* last HIL_Status */
    int bad_status_checksum;
    int alive_errors;                 /* AliveCounter not last + 1 (mod 16) */
} seen;

static void bench_drain(seen *s)
{
    struct can_rx_frame rx[64];
    int r;
    while ((r = can_transport_recv_batch(&bench_end, rx, 64)) > 0) {
        for (int i = 0; i < r; i++) {
            const struct can_frame *f = &rx[i].frame;
            s->n++;
            if (t_is(f, "HIL_Pressures1")) {
                s->pressures1++;
                s->p_front_kpa = t_sig(f, "HIL_Pressures1", "ChamberPressFront");
                s->p_rear_kpa = t_sig(f, "HIL_Pressures1", "ChamberPressRear");
                s->p21_kpa = t_sig(f, "HIL_Pressures1", "FBVDeliveryPress21");
            } else if (t_is(f, "HIL_FaultStatus")) {
                s->fault_status++;
            } else if (t_is(f, "HIL_Pressures2")) {
                s->pressures2++;
            } else if (t_is(f, "HIL_Strokes")) {
                s->strokes++;
            } else if (t_is(f, "HIL_Status")) {
                s->status++;
                s->timeout = t_sig(f, "HIL_Status", "Status_InputTimeout");
                s->source = t_sig(f, "HIL_Status", "Status_PedalSource");
                double a = t_sig(f, "HIL_Status", "Status_AliveCounter");
                if (s->status > 1 && (int)a != ((int)s->alive + 1) % 16)
                    s->alive_errors++;
                s->alive = a;
                unsigned sum = 0;
                for (int b = 0; b < 7; b++)
                    sum += f->data[b];
                if ((sum & 0xFFu) != f->data[7])
                    s->bad_status_checksum++;
            } else if (t_is(f, "B")) {
                s->b++;
            } else if (t_is(f, "AIR1")) {
                s->air1++;
            }
        }
    }
}

static int64_t tick_ns(int64_t k) { return T0 + k * P_NS; }

/* Full pedal, then release: the pressures the loop sends are those of an
 * independent ab_model run with the same input at the same ticks (within one
 * bit, 25 Pa), they rise after the full pedal, and after the release they do
 * what the mode does (thesis: no exhaust, they hold; a mode with exhaust:
 * they fall) — never rise further. */
static void test_pressures_follow_the_model(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    ab_model ref;
    char err[256];
    assert_int_equal(ab_model_init(&ref, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err), 0);
    seen s = {0};
    unsigned ctr = 0;
    double p_at_release = 0, ref_at_release = 0, max_diff_pa = 0, max_after = 0;
    int checked = 0;
    for (int64_t k = 0; k < 1500; k++) {
        double travel = (k >= 100 && k < 800) ? 100.0 : 0.0;
        if (k % 10 == 0)
            bench_send(t_pedal(travel, 0, ctr++));
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        /* the reference sees the pedal from the tick its frame was sent */
        ab_input in = {.pedal = (k >= 100 && k < 800) ? 1.0 : 0.0};
        assert_int_equal(ab_model_step(&ref, &in, 1e-3), 0);
        int before = s.pressures1;
        bench_drain(&s);
        if (s.pressures1 > before) {
            ab_output o;
            ab_model_output(&ref, &o);
            double d = fabs(s.p_front_kpa * 1e3 - o.p_front_pa);
            double d2 = fabs(s.p_rear_kpa * 1e3 - o.p_rear_pa);
            if (d2 > d)
                d = d2;
            if (d > max_diff_pa)
                max_diff_pa = d;
            checked++;
            if (k == 800) {   /* the first frame computed with the released pedal */
                p_at_release = s.p_front_kpa;
                ref_at_release = o.p_front_pa;
            }
            if (k > 800 && s.p_front_kpa > max_after)
                max_after = s.p_front_kpa;
        }
        if (k == 99)
            assert_true(s.p_front_kpa < 0.5);   /* at rest (any mode): no pressure yet */
        if (k == 400)
            assert_true(s.p_front_kpa > 100.0); /* kPa, 0.3 s after full pedal */
    }
    print_message("checked %d pressure frames: largest |loop - model| %.2f Pa\n", checked, max_diff_pa);
    /* every 5 ms, and on change (rt.h, "Send on change"): the application's and the release's first
     * frames, at most the bucket (10) and its refill (4/s) over the 1.5 s */
    print_message("%llu of them on change\n", (unsigned long long)node.stats.tx_on_change);
    assert_int_equal(checked, 300 + (int)node.stats.tx_on_change);
    assert_true(node.stats.tx_on_change >= 10 && node.stats.tx_on_change <= 10 + 6);
    assert_true(max_diff_pa <= 12.5 + 1e-6); /* half a bit of 25 Pa: the codec rounds */
    assert_true(p_at_release > 300.0);
    ab_output o;
    ab_model_output(&ref, &o);
    print_message("front chamber: %.3f kPa at the release, at most %.3f kPa after it, %.3f kPa at the end "
                  "(mode %s)\n", p_at_release, max_after, s.p_front_kpa, ab_mode_name(AB_MODE_DEFAULT));
    assert_true(max_after <= p_at_release + 0.025);   /* never rises after the release */
    if (o.p_front_pa < ref_at_release - 1000.0)
        assert_true(s.p_front_kpa < p_at_release - 1.0); /* the mode exhausts: so does the loop */
    assert_false(node.stats.model_fault);
    assert_int_equal(node.stats.rx_accepted, 150);
    stop();
}

/* GenMsgCycleTime of the default DBC's outputs: 5, 20, 50, 20, 500, 1000, 1000 ms. */
/* Send on change (rt.h): a full-pedal frame read in cycle k0, between two
 * 5 ms frames of HIL_Pressures1, puts the port-21 pressure step on the bus in
 * cycle k0 itself (the model's value within half a bit); without it
 * (cyclic_only) the step waits for the next 5 ms frame.  Over the next second
 * the on-change frames stay within the bucket (10) and its refill (4/s),
 * and every 5 ms frame is still sent in its phase. */
static int step_cycles_late(bool cyclic_only, uint64_t *on_change, int *cyclic_1s)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.cyclic_only = cyclic_only;
    start(&cfg);
    seen s = {0};
    unsigned ctr = 0;
    const int64_t k0 = 101; /* HIL_Pressures1 due at 100, 105: the step falls between */
    int late = -1, cyclic = 0;
    for (int64_t k = 0; k < k0 + 1000; k++) {
        if (k % 10 == 1)
            bench_send(t_pedal(k >= k0 ? 100.0 : 0.0, 0, ctr++));
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        int before = s.pressures1;
        bench_drain(&s);
        assert_true(s.pressures1 - before <= 1); /* one frame per cycle at most (GenMsgDelayTime 1 ms) */
        if (k < k0)
            assert_true(s.pressures1 == before || s.p21_kpa == 0.0);
        if (k >= k0 && late < 0 && s.pressures1 > before && s.p21_kpa > 5.0) {
            late = (int)(k - k0);
            ab_output o;
            ab_model_output(&node.model, &o);
            assert_true(fabs(s.p21_kpa * 1e3 - o.p_21_pa) <= 12.5 + 1e-6); /* this cycle's model value */
        }
        if (k >= k0 && k % 5 == 0)
            cyclic++; /* the 5 ms frames due in the second after the step */
    }
    *on_change = node.stats.tx_on_change;
    *cyclic_1s = s.pressures1 - (int)(k0 / 5 + 1) - (int)node.stats.tx_on_change;
    assert_int_equal(*cyclic_1s, cyclic);
    stop();
    return late;
}

static void test_pressure_step_on_change(void **state)
{
    (void)state;
    uint64_t oc = 0, oc_cyclic = 0;
    int cyc = 0, cyc2 = 0;
    int late = step_cycles_late(false, &oc, &cyc);
    int late_cyclic = step_cycles_late(true, &oc_cyclic, &cyc2);
    print_message("pedal step read in cycle k0: p21 on the bus %d cycles later with send on change (%llu frames on "
                  "change in 1 s, %d cyclic), %d cycles later cyclic only\n",
                  late, (unsigned long long)oc, cyc, late_cyclic);
    assert_int_equal(late, 0);        /* in the cycle that read the pedal frame */
    assert_int_equal(late_cyclic, 4); /* the next 5 ms frame, at 105 */
    assert_int_equal(oc_cyclic, 0);
    assert_true(oc >= 10 && oc <= 10 + 4); /* the bucket, and its refill over the second */
    assert_int_equal(cyc, 200);
}

static void test_cycle_times(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    seen s = {0};
    for (int64_t k = 0; k < 1000; k++) {
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        bench_drain(&s);
    }
    assert_int_equal(s.pressures1, 200);
    assert_int_equal(s.pressures2, 50);
    assert_int_equal(s.strokes, 20);
    assert_int_equal(s.status, 50);
    assert_int_equal(s.b, 1);
    assert_int_equal(s.air1, 1);
    assert_int_equal(s.bad_status_checksum, 0);
    assert_int_equal(s.alive_errors, 0);
    assert_int_equal((int)s.alive, 49 % 16);   /* 50 status frames: 0 .. 49, wrapping at 16 */
    assert_int_equal(node.stats.tx_frames, 324); /* + 2 HIL_FaultStatus (500 ms) */
    assert_int_equal(node.stats.tx_busy + node.stats.tx_errors, 0);
    stop();
}

static void timeout_case(rt_failsafe fs)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.failsafe = fs;
    start(&cfg);
    seen s = {0};
    unsigned ctr = 0;
    int64_t k = 0;
    /* 200 ms of 60 % pedal every 10 ms */
    for (; k < 200; k++) {
        if (k % 10 == 0)
            bench_send(t_pedal(60.0, 0, ctr++));
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        bench_drain(&s);
    }
    assert_false(node.stats.input_timeout);
    assert_int_equal((int)s.timeout, 0);
    assert_int_equal((int)s.source, 1);
    assert_true(fabs(node.input.pedal - 0.6) < 1e-12);
    /* the last frame was at tick 190; the default timeout is 3 x 10 ms */
    for (; k < 221; k++) {
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        if (k <= 220)
            assert_false(node.stats.input_timeout);
    }
    rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k)); /* tick 221: 31 ms without a frame */
    k++;
    assert_true(node.stats.input_timeout);
    assert_int_equal(node.stats.input_timeouts, 1);
    assert_true(fabs(node.input.pedal - (fs == RT_FAILSAFE_HOLD ? 0.6 : 0.0)) < 1e-12);
    for (; k < 300; k++) {
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        bench_drain(&s);
    }
    assert_int_equal((int)s.timeout, 1); /* the status says so */
    assert_int_equal((int)s.source, 0);
    /* frames back: normal operation from the first one */
    bench_send(t_pedal(20.0, 0, ctr++));
    rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    k++;
    assert_false(node.stats.input_timeout);
    assert_true(fabs(node.input.pedal - 0.2) < 1e-12);
    for (; k < 340; k++) {
        if (k % 10 == 0)
            bench_send(t_pedal(20.0, 0, ctr++));
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        bench_drain(&s);
    }
    assert_int_equal((int)s.timeout, 0);
    assert_int_equal((int)s.source, 1);
    assert_int_equal(node.stats.input_timeouts, 1);
    assert_int_equal(node.stats.counter_errors, 0);
    stop();
}

static void test_timeout_release(void **state)
{
    (void)state;
    timeout_case(RT_FAILSAFE_RELEASE);
}

static void test_timeout_hold(void **state)
{
    (void)state;
    timeout_case(RT_FAILSAFE_HOLD);
}

/* A late cycle: the clock jumps 5 periods. One overrun, 4 missed ticks, the
 * model stepped for the 5 ms that passed, each due message sent once. A
 * jump beyond max_catchup_us steps only the bound and counts the rest. */
static void test_overrun_catchup(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    seen s = {0};
    int64_t k = 0;
    bench_send(t_pedal(100.0, 0, 0));
    for (; k < 50; k++) {
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        bench_drain(&s);
    }
    ab_output o;
    ab_model_output(&node.model, &o);
    assert_true(fabs(o.t_s - 0.050) < 1e-9);   /* (k + 1) periods after tick 0 */
    assert_int_equal(node.stats.overruns, 0);
    /* tick 50 never happens; the next wake-up is late, 0.3 ms after tick 54 */
    seen late = {0};
    assert_int_equal(rt_node_cycle(&node, &loop_end, tick_ns(54) + 300000, tick_ns(54)), 5);
    bench_drain(&late);
    ab_model_output(&node.model, &o);
    assert_true(fabs(o.t_s - 0.055) < 1e-9);
    assert_int_equal(node.stats.overruns, 1);
    assert_int_equal(node.stats.missed_ticks, 4);
    assert_int_equal(node.stats.ticks, 55);
    /* due in 50..54: Pressures1 (every 5), Strokes (every 50): once each, no
     * burst; Pressures2 (every 20: 40, 60) is not due */
    assert_int_equal(late.pressures1, 1);
    assert_int_equal(late.pressures2, 0);
    assert_int_equal(late.strokes, 1);
    assert_true(late.n <= node.n_tx);
    /* back on time: no further overrun, the messages keep their phase */
    seen after = {0};
    for (k = 55; k < 60; k++) {
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        bench_drain(&after);
    }
    assert_int_equal(node.stats.overruns, 1);
    assert_int_equal(after.pressures1, 1); /* at tick 55 */
    /* a 500 ms stall: the model steps the 100 ms bound, 400 ms are dropped */
    assert_int_equal(rt_node_cycle(&node, &loop_end, tick_ns(559), tick_ns(559)), 500);
    assert_int_equal(node.stats.overruns, 2);
    assert_int_equal(node.stats.dropped_model_us, 400000);
    assert_int_equal(node.stats.caught_up_us, 4000 + 99000);
    assert_int_equal(node.stats.late_max_us, 499000);
    ab_model_output(&node.model, &o);
    assert_true(fabs(o.t_s - (0.060 + 0.100)) < 1e-9);
    assert_false(node.stats.model_fault);
    stop();

    /* a cap of 1 s: the 500 ms stall is caught up in 5 model steps of 100 ms */
    rt_config_defaults(&cfg);
    cfg.max_catchup_us = 1000000;
    start(&cfg);
    for (k = 0; k < 60; k++)
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    assert_int_equal(rt_node_cycle(&node, &loop_end, tick_ns(559), tick_ns(559)), 500);
    ab_model_output(&node.model, &o);
    assert_true(fabs(o.t_s - 0.560) < 1e-9);
    assert_int_equal(node.stats.dropped_model_us, 0);
    assert_int_equal(node.stats.caught_up_us, 499000);
    stop();

    /* skip: one period, the missed time is dropped */
    rt_config_defaults(&cfg);
    cfg.catchup = RT_CATCHUP_SKIP;
    start(&cfg);
    for (k = 0; k < 60; k++)
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    assert_int_equal(rt_node_cycle(&node, &loop_end, tick_ns(64), tick_ns(64)), 5);
    ab_model_output(&node.model, &o);
    assert_true(fabs(o.t_s - 0.061) < 1e-9);
    assert_int_equal(node.stats.dropped_model_us, 4000);
    assert_int_equal(node.stats.caught_up_us, 0);
    stop();
}

static void raw_send(const void *buf, size_t len)
{
    assert_int_equal(send(bench_end.sock.fd, buf, len, MSG_DONTWAIT), (ssize_t)len);
}

/* Frames with wrong DLC, unknown IDs, RTR, out-of-range values, bad checksums,
 * error frames, FD and oversized frames: none crashes, none moves the pedal,
 * each is counted where it belongs. */
static void test_bad_input(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    int64_t k = 0;
    struct can_frame f;

    f = t_pedal(100.0, 0, 0); f.len = 4;                    /* wrong DLC */
    bench_send(f);
    f = t_pedal(100.0, 0, 0); f.len = 0;
    bench_send(f);
    f = t_pedal(100.0, 0, 0); f.can_id = 0x123;              /* unknown 11-bit ID */
    bench_send(f);
    f = t_pedal(100.0, 0, 0); f.can_id ^= 0x7;               /* unknown 29-bit ID */
    bench_send(f);
    f = t_pedal(100.0, 0, 0); f.can_id |= CAN_RTR_FLAG;      /* RTR */
    bench_send(f);
    f = t_pedal(100.0, 0, 0); f.data[2] = 0xFF; f.data[3] = 0xFF; /* travel 163.8 % > 100 */
    {
        unsigned sum = 0;
        for (int i = 0; i < 7; i++) sum += f.data[i];
        f.data[7] = (uint8_t)sum;
    }
    bench_send(f);
    f = t_pedal(100.0, 0, 0); f.data[7] ^= 0x55;             /* bad checksum */
    bench_send(f);
    const dbc_message *ebc1 = t_msg("EBC1");
    f = t_frame_of(ebc1); f.data[1] = 0xFE;                  /* J1939 "error" 101.6 % */
    bench_send(f);
    f = t_frame_of(t_msg("HIL_Pressures1"));                 /* our own output ID: an impostor */
    bench_send(f);
    struct can_frame e;
    assert_int_equal(can_err_frame_build(CAN_ERRK_BUSOFF, 0, &e), 0);
    bench_send(e);                                           /* error frame */
    struct can_frame big = t_pedal(100.0, 0, 0); big.len = 12; /* len > 8 */
    raw_send(&big, sizeof big);
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    fd.can_id = t_msg("HIL_PedalCmd")->id | CAN_EFF_FLAG;
    fd.len = 16;
    raw_send(&fd, CANFD_MTU);                                /* CAN FD */
    unsigned char junk[5] = {1, 2, 3, 4, 5};
    raw_send(junk, sizeof junk);                             /* odd-sized datagram */
    for (; k < 20; k++)
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    const rt_stats *st = &node.stats;
    assert_int_equal(st->rx_dlc_errors, 2);
    assert_int_equal(st->rx_unknown_id, 2);
    assert_int_equal(st->rx_rtr, 1);
    assert_int_equal(st->rx_range_errors, 2);
    assert_int_equal(st->rx_checksum_errors, 1);
    assert_int_equal(st->rx_ignored, 0);
    assert_int_equal(st->rx_impostor, 1);
    assert_int_equal(st->rx_err_frames, 1);
    assert_int_equal(st->tp_dlc_rejected, 1);
    assert_int_equal(st->tp_fd_rejected, 1);
    assert_int_equal(st->tp_bad_size, 1);
    assert_int_equal(st->rx_accepted, 0);
    assert_true(st->input_timeout);
    assert_true(node.input.pedal == 0.0);

    /* counter: 0, 1, 3 (skip: fresh data, used), 3 (repeat: stale, rejected)
     * -> two counter errors, three frames used */
    bench_send(t_pedal(10.0, 0, 0));
    bench_send(t_pedal(10.0, 0, 1));
    bench_send(t_pedal(20.0, 0, 3));
    bench_send(t_pedal(30.0, 0, 3));
    rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    k++;
    assert_int_equal(st->counter_errors, 2);
    assert_int_equal(st->rx_counter_skipped, 1);
    assert_int_equal(st->rx_counter_repeated, 1);
    assert_int_equal(st->rx_accepted, 3);
    assert_true(fabs(node.input.pedal - 0.2) < 1e-12);
    assert_false(st->model_fault);
    stop();
}

/* 50 000 random frames (IDs of the DBC and others, any length, any bytes,
 * RTR and extended flags): no crash (ASan/UBSan build), every frame counted
 * exactly once in one of the node's rx counters. */
static uint64_t xs(uint64_t *x)
{
    *x ^= *x << 13;
    *x ^= *x >> 7;
    *x ^= *x << 17;
    return *x;
}

static void test_random_frames(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    uint64_t x = 0x9E3779B97F4A7C15ull;
    int64_t k = 0;
    for (int i = 0; i < 50000; i++) {
        struct can_frame f;
        memset(&f, 0, sizeof f);
        const dbc_message *m = &t_db->messages[xs(&x) % t_db->n_messages];
        uint64_t r = xs(&x);
        f.can_id = r % 4 == 0 ? (uint32_t)(xs(&x) & CAN_SFF_MASK)
                              : (m->id | CAN_EFF_FLAG) ^ (r % 16 == 1 ? 1u : 0u);
        if (xs(&x) % 8 == 0)
            f.can_id |= CAN_RTR_FLAG;
        f.len = (uint8_t)(xs(&x) % 10 == 0 ? xs(&x) % 8 : 8);
        uint64_t d = xs(&x);
        memcpy(f.data, &d, 8);
        if (m == dbc_find_message(t_db, "HIL_PedalCmd") && xs(&x) % 2 == 0) {
            unsigned sum = 0;   /* half of them with a valid checksum */
            for (int b = 0; b < 7; b++)
                sum += f.data[b];
            f.data[7] = (uint8_t)sum;
        }
        bench_send(f);
        if (i % 16 == 15) {
            rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
            k++;
            seen s = {0};
            bench_drain(&s);
        }
    }
    rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    const rt_stats *st = &node.stats;
    uint64_t counted = st->rx_accepted + st->rx_unknown_id + st->rx_ignored + st->rx_rtr + st->rx_dlc_errors +
                       st->rx_range_errors + st->rx_checksum_errors + st->rx_impostor + st->rx_counter_repeated +
                       st->rx_counter_stuck;
    print_message("50000 random frames: accepted %llu, unknown %llu, ignored %llu, rtr %llu, dlc %llu, range %llu, "
                  "checksum %llu\n", (unsigned long long)st->rx_accepted, (unsigned long long)st->rx_unknown_id,
                  (unsigned long long)st->rx_ignored, (unsigned long long)st->rx_rtr,
                  (unsigned long long)st->rx_dlc_errors, (unsigned long long)st->rx_range_errors,
                  (unsigned long long)st->rx_checksum_errors);
    assert_int_equal(st->rx_frames, 50000);
    assert_int_equal(counted, 50000);
    assert_false(st->model_fault);
    stop();
}

/* A full transmit buffer: the send is refused as busy, counted, and the
 * message goes out in the next cycle with fresh values (no frame is lost
 * for good, none is sent twice). */
static void test_tx_busy_retried(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 1, false), 0);  /* the kernel's minimum */
    t_node_init(&node, &cfg, &par);
    rt_node_set_t0(&node, T0);
    int64_t k = 0;
    while (node.stats.tx_busy == 0 && k < 5000) {   /* the bench does not read: the buffer fills */
        rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
        k++;
    }
    assert_true(node.stats.tx_busy > 0);
    uint64_t sent = node.stats.tx_frames, busy = node.stats.tx_busy;
    seen s = {0};
    bench_drain(&s);                                 /* room again */
    assert_int_equal((uint64_t)s.n, sent);
    rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    k++;
    seen s2 = {0};
    bench_drain(&s2);
    assert_true(s2.n >= 1);                          /* the refused message went out */
    assert_int_equal(s2.fault_status, 1);            /* (HIL_FaultStatus, due at tick 0, refused) */
    assert_int_equal(node.stats.tx_busy, busy);
    assert_int_equal(node.stats.tx_errors, 0);
    print_message("buffer full after %llu frames; %llu busy refusals, then %d frames in the next cycle\n",
                  (unsigned long long)sent, (unsigned long long)busy, s2.n);
    stop();
}

/* The force input: with --pedal force the model gets pedal_force_n. */
static void test_force_source(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.pedal_source = AB_PEDAL_FORCE;
    start(&cfg);
    bench_send(t_pedal(40.0, 250.0, 0));
    rt_node_cycle(&node, &loop_end, tick_ns(0), tick_ns(0));
    assert_int_equal(node.input.source, AB_PEDAL_FORCE);
    assert_true(fabs(node.input.pedal_force_n - 250.0) < 1e-9);
    assert_true(fabs(node.input.pedal - 0.4) < 1e-12);
    /* EBC1 has travel only: it drives by travel */
    stop();
    start(&cfg);
    struct can_frame f = t_frame_of(t_msg("EBC1"));
    f.data[1] = 125; /* 50 % */
    bench_send(f);
    rt_node_cycle(&node, &loop_end, tick_ns(0), tick_ns(0));
    assert_int_equal(node.stats.pedal_source_index, 1);
    assert_int_equal(node.input.source, AB_PEDAL_TRAVEL);
    assert_true(fabs(node.input.pedal - 0.5) < 1e-12);
    stop();
}

/* The kernel's CAN_RAW_FILTER rule (linux/can.h: a frame passes an entry
 * when (id & mask) == (can_id & mask), negated by CAN_INV_FILTER; any entry,
 * or every entry with CAN_RAW_JOIN_FILTERS), written here from its
 * documentation to check the node's tables; vcan0 checks the kernel itself
 * (bench/scenarios/badtraffic.sh: no pedal frame lost in a flood). */
static bool passes(const struct can_filter *f, int n, canid_t id, bool join)
{
    for (int i = 0; i < n; i++) {
        canid_t want = f[i].can_id & ~(canid_t)CAN_INV_FILTER;
        bool m = (id & f[i].can_mask) == (want & f[i].can_mask);
        if (f[i].can_id & CAN_INV_FILTER)
            m = !m;
        if (join && !m)
            return false;
        if (!join && m)
            return true;
    }
    return join;
}

/* Flood protection: the input filters take exactly the node's own data
 * frames, the counting socket's joined inverse everything else; a node with
 * a monitor transport counts what comes there and still takes every pedal
 * frame from its own. */
static void test_input_filters(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    struct can_filter f[CAN_SOCK_FILTERS_MAX], inv[CAN_SOCK_FILTERS_MAX];
    int nf = rt_node_input_filters(&node, f, CAN_SOCK_FILTERS_MAX, false);
    int ni = rt_node_input_filters(&node, inv, CAN_SOCK_FILTERS_MAX, true);
    assert_int_equal(nf, 10); /* 3 inputs (HIL_PedalCmd, EBC1, HIL_FaultCmd) + 7 outputs */
    assert_int_equal(ni, nf);
    assert_int_equal(rt_node_input_filters(&node, f, 4, false), -1);
    int own = 0;
    uint32_t x = 12345;
    assert_true(t_db->n_messages > 0);
    size_t nm = t_db->n_messages > 0 ? t_db->n_messages : 1; /* (for the analyzer, which does not know cmocka) */
    for (size_t i = 0; i < t_db->n_messages + 20000; i++) {
        canid_t id;
        bool known = i < t_db->n_messages;
        if (known) {
            const dbc_message *m = &t_db->messages[i];
            id = m->id | (m->extended ? CAN_EFF_FLAG : 0u);
        } else { /* random 11- and 29-bit IDs, some RTR, some one bit off a known one */
            x = x * 1103515245u + 12345u;
            const dbc_message *m = &t_db->messages[x % nm];
            id = (x >> 3) & 1u   ? (m->id ^ (1u << (x >> 8) % 29)) | CAN_EFF_FLAG
                 : (x >> 4) & 1u ? ((x >> 5) & CAN_SFF_MASK)
                                 : (((x >> 5) & CAN_EFF_MASK) | CAN_EFF_FLAG);
            if ((x >> 30) & 1u)
                id |= CAN_RTR_FLAG;
        }
        bool a = passes(f, nf, id, false), b = passes(inv, ni, id, true);
        assert_true(a != b); /* exactly one of the two sockets gets it */
        own += a;
        if (known) /* every message of the default DBC is an input or an output of the node */
            assert_true(a);
    }
    print_message("%d filters; of %zu IDs %d to the input socket, the rest to the counting one\n", nf,
                  t_db->n_messages + 20000, own);
    /* the node with a monitor transport */
    struct can_transport mon_loop, mon_bench;
    assert_int_equal(can_transport_pair(&mon_loop, &mon_bench, 0, false), 0);
    rt_node_set_monitor(&node, &mon_loop);
    int64_t k = 0;
    unsigned unknown = 0;
    for (unsigned i = 0; i < 100; i++) {
        bench_send(t_pedal(40.0, 0, i));
        for (int j = 0; j < 3; j++) { /* other traffic on the counting socket, as the kernel would split it */
            struct can_frame u = {.can_id = 0x555, .len = 8};
            if (can_transport_send(&mon_bench, &u) == 1)
                unknown++;
        }
        struct can_frame r = t_frame_of(t_msg("HIL_PedalCmd"));
        r.can_id |= CAN_RTR_FLAG;
        r.len = 0;
        if (i % 50 == 0)
            assert_int_equal(can_transport_send(&mon_bench, &r), 1);
        for (int c = 0; c < 10; c++, k++)
            rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    }
    assert_int_equal(node.stats.rx_accepted, 100);
    assert_int_equal(node.stats.rx_unknown_id, unknown);
    assert_int_equal(node.stats.rx_rtr, 2);
    assert_int_equal(node.stats.mon_frames, unknown + 2);
    assert_int_equal(node.stats.mon_kernel_drops, 0);
    can_transport_close(&mon_loop);
    can_transport_close(&mon_bench);
    stop();
}

/* The record's received frames in kernel-timestamp order: the counting
 * socket's frames (other IDs) are read after the inputs', so three frames
 * that reached it before the pedal frame were recorded after it, 0.95 ms
 * earlier, and replay refused the node's own record (a CI run's kill9
 * bench).  Staged and sorted per cycle: the ring's stamps never decrease. */
static void test_record_time_order(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    FILE *rec = tmpfile();
    assert_non_null(rec);
    cfg.record = rec;
    start(&cfg);
    struct can_transport mon_loop, mon_bench;
    assert_int_equal(can_transport_pair(&mon_loop, &mon_bench, 0, false), 0);
    rt_node_set_monitor(&node, &mon_loop);
    /* the kernel stamps each datagram when it is queued, as a CAN socket does
     * on arrival (without it the pair stamps on reading, in reading order) */
    int one = 1;
    assert_int_equal(setsockopt(mon_loop.sock.fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one), 0);
    assert_int_equal(setsockopt(loop_end.sock.fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one), 0);
    int64_t k = 0;
    for (unsigned i = 0; i < 20; i++) {
        for (int j = 0; j < 3; j++) { /* first on the wire, read second */
            struct can_frame u = {.can_id = 0x7FE, .len = 1};
            assert_int_equal(can_transport_send(&mon_bench, &u), 1);
        }
        struct timespec ns = {0, 20000};
        nanosleep(&ns, NULL);
        bench_send(t_pedal(40.0, 0, i));
        for (int c = 0; c < 5; c++, k++)
            rt_node_cycle(&node, &loop_end, tick_ns(k), tick_ns(k));
    }
    uint64_t head = atomic_load(&node.ring_head), tail = atomic_load(&node.ring_tail);
    int received = 0, decreasing = 0;
    int64_t last = INT64_MIN;
    for (uint64_t i = tail; i < head; i++) {
        const rt_record_entry *e = &node.ring[i & (RT_RECORD_RING - 1)];
        if (e->dir != 'R')
            continue;
        received++;
        decreasing += e->ts_ns < last;
        last = e->ts_ns;
    }
    print_message("record: %d received frames, %d with a stamp earlier than the one before\n", received, decreasing);
    assert_int_equal(received, 20 * 4);
    assert_int_equal(decreasing, 0);
    rt_node_set_monitor(&node, NULL);
    can_transport_close(&mon_loop);
    can_transport_close(&mon_bench);
    stop();
    fclose(rec);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pressures_follow_the_model),
        cmocka_unit_test(test_pressure_step_on_change),
        cmocka_unit_test(test_cycle_times),
        cmocka_unit_test(test_timeout_release),
        cmocka_unit_test(test_timeout_hold),
        cmocka_unit_test(test_overrun_catchup),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_random_frames),
        cmocka_unit_test(test_tx_busy_retried),
        cmocka_unit_test(test_force_source),
        cmocka_unit_test(test_input_filters),
        cmocka_unit_test(test_record_time_order),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
