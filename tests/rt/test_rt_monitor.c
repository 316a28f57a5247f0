/* The input monitor and the status message, on a scripted transport whose
 * frames carry the test's own timestamps (the rate monitor needs them):
 * rolling counter (repeated, stuck, skipped, tolerance), checksum, DLC,
 * range, rate, impostor; each counted, latched in Status_InputErrors and
 * leading to the fail-safe after bad_frames_failsafe frames in a row. The
 * last tests read the claims of the DBC's CM_ comments on HIL_Status and
 * checks each against what the node sends; the fault command (HIL_FaultCmd)
 * through the same monitor and its acknowledgement HIL_FaultStatus, whose
 * comments' claims are checked the same way. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <ctype.h>

#include "rt_test.h"

#define P_NS 1000000  /* 1 ms */
#define T0 ((int64_t)7000000000)
#define MAXQ 4096

/* ---- the scripted transport: queued frames with timestamps, captured sends ---- */
typedef struct script {
    struct can_rx_frame q[MAXQ];
    size_t nq, next;
    int64_t now_ns;
    struct can_frame sent[MAXQ];
    size_t nsent;
} script;

static script sc;

static int s_recv(struct can_transport *t, struct can_rx_frame *out, size_t max)
{
    script *s = t->impl;
    size_t got = 0;
    while (got < max && s->next < s->nq && s->q[s->next].ts_ns <= s->now_ns)
        out[got++] = s->q[s->next++];
    return (int)got;
}

static int s_send(struct can_transport *t, const struct can_frame *f)
{
    script *s = t->impl;
    if (s->nsent < MAXQ)
        s->sent[s->nsent++] = *f;
    return 1;
}

static void s_close(struct can_transport *t)
{
    (void)t;
}

static const struct can_transport_ops s_ops = {s_recv, s_send, s_close};
static struct can_transport tp;
static rt_node node;
static ab_params par;
static int64_t k_now;

T_GROUP_FIXTURE(par)

static void start(const rt_config *cfg)
{
    memset(&sc, 0, sizeof sc);
    memset(&tp, 0, sizeof tp);
    tp.ops = &s_ops;
    tp.kind = "script";
    tp.sock.fd = -1;
    tp.impl = &sc;
    t_node_init(&node, cfg, &par);
    rt_node_set_t0(&node, T0);
    k_now = 0;
}

static int64_t tick_ns(int64_t k)
{
    return T0 + k * P_NS;
}

/* queue a frame received at tick k (+ us) */
static void at(int64_t k, int64_t us, struct can_frame f)
{
    assert_true(sc.nq < MAXQ);
    int64_t ts = tick_ns(k) + us * 1000;
    size_t i = sc.nq++;   /* kept in time order (stable) */
    for (; i > sc.next && sc.q[i - 1].ts_ns > ts; i--)
        sc.q[i] = sc.q[i - 1];
    sc.q[i].frame = f;
    sc.q[i].ts_ns = ts;
}

/* run the cycles up to (excluding) tick k_end */
static void run_to(int64_t k_end)
{
    for (; k_now < k_end; k_now++) {
        sc.now_ns = tick_ns(k_now);
        rt_node_cycle(&node, &tp, sc.now_ns, sc.now_ns);
        rt_node_account(&node, 0, 0);
    }
}

/* the n-th last status frame's signal (n = 0: the last one) */
static double status_sig(int nth_last, const char *sig)
{
    int seen = 0;
    for (size_t i = sc.nsent; i-- > 0;)
        if (t_is(&sc.sent[i], "HIL_Status") && seen++ == nth_last)
            return t_sig(&sc.sent[i], "HIL_Status", sig);
    fail_msg("no status frame %d", nth_last);
    return NAN;
}

/* OR of Status_InputErrors / max of a signal over status frames sent from index `from` */
static unsigned status_or(size_t from, const char *sig)
{
    unsigned v = 0;
    for (size_t i = from; i < sc.nsent; i++)
        if (t_is(&sc.sent[i], "HIL_Status"))
            v |= (unsigned)t_sig(&sc.sent[i], "HIL_Status", sig);
    return v;
}

/* good pedal frames every 10 ms at +100 us from tick k0 to k1, counter from c */
static unsigned good(int64_t k0, int64_t k1, double travel, unsigned c)
{
    for (int64_t k = k0; k < k1; k += 10)
        at(k, 100, t_pedal(travel, 0, c++));
    return c;
}

static void test_stuck_counter_failsafe(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    unsigned c = good(0, 200, 80.0, 0);
    /* from 200 ms: 80 % with a frozen counter for 1 s (the issue: 4 s of it braked) */
    for (int64_t k = 200; k < 1200; k += 10)
        at(k, 100, t_pedal(80.0, 0, c));
    run_to(200);
    assert_true(fabs(node.input.pedal - 0.8) < 1e-12);
    assert_false(node.stats.failsafe);
    /* the first frozen frame continues the sequence (c); the 2nd repeats, the 3rd+ are stuck */
    run_to(240);   /* frames at 200 (good), 210 (repeated), 220, 230 (stuck): 3 bad in a row */
    assert_int_equal(node.stats.rx_counter_repeated, 1);
    assert_int_equal(node.stats.rx_counter_stuck, 2);
    assert_true(node.stats.input_invalid);
    assert_true(node.stats.failsafe);
    assert_true(node.input.pedal == 0.0);   /* release */
    run_to(1200);
    assert_true(node.input.pedal == 0.0);
    assert_int_equal(node.stats.input_invalid_episodes, 1);
    assert_int_equal((int)status_sig(0, "Status_InputInvalid"), 1);
    assert_int_equal((int)status_sig(0, "Status_FailSafe"), 1);
    assert_int_equal((int)status_sig(0, "Status_InputErrors"), 1 << RT_MON_COUNTER);
    /* the counter moves again: the first good frame qualifies the source */
    at(1200, 100, t_pedal(30.0, 0, c + 1));
    at(1210, 100, t_pedal(30.0, 0, c + 2));
    run_to(1215);
    assert_false(node.stats.input_invalid);
    assert_false(node.stats.failsafe);
    assert_true(fabs(node.input.pedal - 0.3) < 1e-12);
    rt_node_free(&node);
}

/* bad_frames_failsafe: with 5, four bad frames in a row do not disqualify */
static void test_bad_frames_threshold(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.bad_frames_failsafe = 5;
    cfg.input_timeout_us = 100000;   /* the timeout must not decide this, */
    cfg.counter_max_delta = 8;       /* nor the counter's jump over the rejected frames */
    start(&cfg);
    unsigned c = good(0, 100, 50.0, 0);
    for (int i = 0; i < 4; i++) {     /* 4 bad checksums */
        struct can_frame f = t_pedal(50.0, 0, c++);
        f.data[7] ^= 1;
        at(100 + 10 * i, 100, f);
    }
    c = good(140, 150, 50.0, c);
    run_to(150);
    assert_int_equal(node.stats.rx_checksum_errors, 4);
    assert_int_equal(node.stats.input_invalid_episodes, 0);
    assert_false(node.stats.failsafe);
    for (int i = 0; i < 5; i++) {     /* 5 bad checksums */
        struct can_frame f = t_pedal(50.0, 0, c++);
        f.data[7] ^= 1;
        at(150 + 10 * i, 100, f);
    }
    run_to(200);
    assert_int_equal(node.stats.input_invalid_episodes, 1);
    assert_true(node.stats.failsafe);
    rt_node_free(&node);
}

/* counter_max_delta 2: one lost frame is tolerated, two are a skip */
static void test_counter_tolerance(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.counter_max_delta = 2;
    start(&cfg);
    at(0, 100, t_pedal(10, 0, 0));
    at(10, 100, t_pedal(10, 0, 2));   /* +2: ok */
    at(20, 100, t_pedal(10, 0, 5));   /* +3: skip */
    at(30, 100, t_pedal(10, 0, 6));
    at(40, 100, t_pedal(10, 0, 7));
    at(50, 100, t_pedal(20, 0, 8));
    at(60, 100, t_pedal(20, 0, 12)); /* +4: skip, 15 -> 0 wraps */
    at(70, 100, t_pedal(20, 0, 13));
    at(80, 100, t_pedal(20, 0, 14));
    at(90, 100, t_pedal(20, 0, 15));
    at(100, 100, t_pedal(20, 0, 0));
    run_to(110);
    assert_int_equal(node.stats.rx_counter_skipped, 2);
    assert_int_equal(node.stats.counter_errors, 2);
    assert_int_equal(node.stats.rx_accepted, 11);   /* a skip is fresh data: used */
    assert_false(node.stats.failsafe);
    rt_node_free(&node);
}

/* rate: frames 2 ms apart (< 50 % of 10 ms) are rate errors; 6 ms are not */
static void test_rate(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    assert_int_equal(cfg.rate_min_pct, 0);   /* off by default (rt.h) */
    cfg.rate_min_pct = 50;
    start(&cfg);
    unsigned c = 0;
    at(0, 0, t_pedal(10, 0, c++));
    at(6, 0, t_pedal(10, 0, c++));    /* 6 ms: ok */
    at(8, 0, t_pedal(10, 0, c++));    /* 2 ms: rate error */
    at(20, 0, t_pedal(10, 0, c++));
    run_to(25);
    assert_int_equal(node.stats.rx_rate_errors, 1);
    assert_int_equal(node.stats.rx_accepted, 4);
    assert_int_equal(status_or(0, "Status_InputErrors"), 1 << RT_MON_RATE);
    /* a flood of 20 frames in 1 ms: the source is disqualified */
    for (int i = 0; i < 20; i++)
        at(30, i * 50, t_pedal(90, 0, c++));
    run_to(32);
    assert_true(node.stats.rx_rate_errors >= 19);
    assert_true(node.stats.failsafe);
    assert_true(node.input.pedal == 0.0);
    rt_node_free(&node);
}

/* Frames with our own output IDs: counted, flagged, no effect on the pedal */
static void test_impostor(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    good(0, 100, 40.0, 0);
    for (int64_t k = 2; k < 100; k += 5) {   /* another node's 1638 kPa on HIL_Pressures1 */
        struct can_frame f = t_frame_of(t_msg("HIL_Pressures1"));
        memset(f.data, 0xFF, 8);
        at(k, 300, f);
    }
    run_to(100);
    assert_int_equal(node.stats.rx_impostor, 20);
    assert_int_equal(node.stats.rx_ignored, 0);
    assert_false(node.stats.failsafe);
    assert_true(fabs(node.input.pedal - 0.4) < 1e-12);
    assert_int_equal(status_or(0, "Status_InputErrors"), 1 << RT_MON_IMPOSTOR);
    rt_node_free(&node);
}

/* ---- the claims of the DBC's comments on HIL_Status, each checked ---- */

static const char *comment_of(const char *sig)
{
    const dbc_signal *s = dbc_find_signal(t_msg("HIL_Status"), sig);
    assert_non_null(s);
    assert_non_null(s->comment);
    return s->comment;
}

/* A bad frame of one kind, named as in Status_InputErrors' comment. */
static struct can_frame bad_of(const char *kind, unsigned counter, bool *ok)
{
    struct can_frame f = t_pedal(20.0, 0, counter);
    *ok = true;
    if (strcmp(kind, "rolling") == 0) {
        f = t_pedal(20.0, 0, counter + 5);   /* a skip */
    } else if (strcmp(kind, "checksum") == 0) {
        f.data[7] ^= 0x10;
    } else if (strcmp(kind, "DLC") == 0) {
        f.len = 6;
    } else if (strcmp(kind, "range") == 0) {
        f.data[2] = 0xFF;
        f.data[3] = 0xFF;   /* 163.8 % */
        unsigned sum = 0;
        for (int i = 0; i < 7; i++)
            sum += f.data[i];
        f.data[7] = (uint8_t)sum;
    } else if (strcmp(kind, "impostor") == 0) {
        f = t_frame_of(t_msg("HIL_Strokes"));
    } else if (strcmp(kind, "rate") != 0) {
        *ok = false;
    }
    return f;
}

static void check_input_errors_claim(void)
{
    const char *c = comment_of("Status_InputErrors");
    assert_non_null(strstr(c, "since the previous status frame (latched until sent)"));
    int kinds = 0;
    for (const char *p = strstr(c, "bit "); p != NULL; p = strstr(p + 1, "bit ")) {
        int bit = -1, len = 0;
        char word[32];
        if (sscanf(p, "bit %d %31[A-Za-z]%n", &bit, word, &len) != 2)
            continue;
        kinds++;
        rt_config cfg;
        rt_config_defaults(&cfg);
        cfg.rate_min_pct = 50;   /* the rate monitor is off by default */
        start(&cfg);
        unsigned ctr = good(0, 100, 20.0, 0);
        bool ok;
        struct can_frame f = bad_of(word, ctr, &ok);
        if (!ok)
            fail_msg("Status_InputErrors: bit %d '%s': a kind this test does not know", bit, word);
        /* rate: a second frame 1 ms after the last good one (at 90 ms + 100 us) */
        at(strcmp(word, "rate") == 0 ? 91 : 105, 100, f);
        run_to(100);
        size_t from = sc.nsent;
        run_to(121);   /* status frames at 100 and 120 */
        unsigned v = status_or(from, "Status_InputErrors");
        print_message("Status_InputErrors bit %d (%s): status %u\n", bit, word, v);
        assert_int_equal(v, 1u << bit);
        /* latched until sent: the next status frame is clear again */
        from = sc.nsent;
        run_to(141);
        assert_int_equal(status_or(from, "Status_InputErrors"), 0);
        rt_node_free(&node);
    }
    assert_int_equal(kinds, RT_MON_KINDS);
}

/* A fail-safe episode of 3 ms between two status frames is in the next one. */
static void check_latched_flag(const char *sig)
{
    assert_non_null(strstr(comment_of(sig), "at any time since the previous status frame (latched until sent)"));
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.input_timeout_us = 50000;   /* the timeout must not decide this, */
    cfg.counter_max_delta = 8;      /* nor the counter's jump over the rejected frames */
    start(&cfg);
    unsigned ctr = good(0, 100, 20.0, 0);
    /* three bad checksums at 100.2, 110.2, 120.2 ms disqualify (in the cycle
     * of 121 ms, after the status frame of 120 ms); a good frame at 128.2 ms
     * qualifies again (cycle 129): an 8 ms episode between two status frames */
    for (int i = 0; i < 3; i++) {
        struct can_frame f = t_pedal(20.0, 0, ctr++);
        f.data[7] ^= 1;
        at(100 + 10 * i, 200, f);
    }
    at(128, 200, t_pedal(20.0, 0, ctr++));
    for (int64_t k = 138; k < 200; k += 10)
        at(k, 200, t_pedal(20.0, 0, ctr++));
    run_to(122);
    assert_int_equal((int)status_sig(0, sig), 0);   /* 120 */
    assert_true(node.stats.failsafe);
    run_to(130);
    assert_false(node.stats.failsafe);
    size_t from = sc.nsent;
    run_to(161);   /* status at 140 and 160 */
    assert_int_equal((int)status_sig(1, sig), 1);   /* 140: the episode, latched */
    assert_int_equal(status_or(from, sig), 1);
    assert_int_equal((int)status_sig(0, sig), 0);   /* 160: over and reported */
    rt_node_free(&node);
}

/* FaultsActive "Number of injected faults (scenario file) active now", FaultSwitched "1 when an injected
 * fault switched ... since the previous status frame (latched until sent)": a scenario switches two
 * faults on at 30 ms and one off at 70 ms; status frames every 20 ms. */
static void check_fault_claims(void)
{
    assert_non_null(strstr(comment_of("Status_FaultsActive"),
                           "Number of injected faults (scenario file and HIL_FaultCmd) active now"));
    assert_non_null(strstr(comment_of("Status_FaultSwitched"), "1 when an injected fault switched on, off or started a "
                                                               "ramp at any time since the previous status frame "
                                                               "(latched until sent)"));
    static rt_scenario scn;
    char err[256];
    const char *text = "0.030 s sensor p22 stuck\n30 ms leak front area=1mm2\n0.070 s clear leak front\n";
    if (rt_scenario_parse(text, strlen(text), "claims.scn", &scn, err, sizeof err) != 0)
        fail_msg("%s", err);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.scenario = &scn;
    start(&cfg);
    good(0, 200, 20.0, 0);
    run_to(21); /* status at 0, 20: nothing yet */
    assert_int_equal((int)status_sig(0, "Status_FaultsActive"), 0);
    assert_int_equal((int)status_sig(0, "Status_FaultSwitched"), 0);
    run_to(41); /* 40: both on, switched */
    assert_int_equal((int)status_sig(0, "Status_FaultsActive"), 2);
    assert_int_equal((int)status_sig(0, "Status_FaultSwitched"), 1);
    run_to(61); /* 60: still on, the latch was sent */
    assert_int_equal((int)status_sig(0, "Status_FaultsActive"), 2);
    assert_int_equal((int)status_sig(0, "Status_FaultSwitched"), 0);
    run_to(81); /* 80: the leak cleared at 70 */
    assert_int_equal((int)status_sig(0, "Status_FaultsActive"), 1);
    assert_int_equal((int)status_sig(0, "Status_FaultSwitched"), 1);
    run_to(101);
    assert_int_equal((int)status_sig(0, "Status_FaultSwitched"), 0);
    assert_int_equal((int)node.stats.fault_switches, 3);
    rt_node_free(&node);
}

static void test_status_claims(void **state)
{
    (void)state;
    const dbc_message *st = t_msg("HIL_Status");
    /* every signal's comment is one this test knows and checks */
    static const char *const known[] = {
        "Status_ModelRunning", "Status_ModelFault",   "Status_InputTimeout",  "Status_PedalSource",
        "Status_FailSafe",     "Status_InputInvalid", "Status_OverrunCount",  "Status_StepTimeMax",
        "Status_AliveCounter", "Status_InputErrors",  "Status_Checksum",      "Status_LateCycle",
        "Status_Watchdog",     "Status_FaultsActive", "Status_FaultSwitched", NULL};
    for (size_t i = 0; i < st->n_signals; i++) {
        bool found = false;
        for (int j = 0; known[j]; j++)
            found |= strcmp(known[j], st->signals[i].name) == 0;
        if (!found)
            fail_msg("HIL_Status.%s: its comment's claim is not checked by this test", st->signals[i].name);
    }
    check_input_errors_claim();
    check_fault_claims();
    check_latched_flag("Status_FailSafe");
    check_latched_flag("Status_InputInvalid");

    /* PedalSource "0 none, 1 HIL_PedalCmd, 2 EBC1": each value seen with that source */
    const char *c = comment_of("Status_PedalSource");
    int vals = 0;
    for (const char *p = c; *p; p++) {
        int v, len = 0;
        char name[32];
        if (!isdigit((unsigned char)*p) || (p > c && isalnum((unsigned char)p[-1])) ||
            sscanf(p, "%d %31[A-Za-z0-9_]%n", &v, name, &len) != 2)
            continue;
        vals++;
        rt_config cfg;
        rt_config_defaults(&cfg);
        start(&cfg);
        if (strcmp(name, "HIL_PedalCmd") == 0) {
            good(0, 100, 20.0, 0);
        } else if (strcmp(name, "EBC1") == 0) {
            struct can_frame f = t_frame_of(t_msg("EBC1"));
            f.data[1] = 50;   /* 20 % */
            at(0, 100, f);
            at(60, 100, f);
        } else if (strcmp(name, "none") != 0) {
            fail_msg("Status_PedalSource: '%s' unknown to this test", name);
        }
        run_to(81);
        assert_int_equal((int)status_sig(0, "Status_PedalSource"), v);
        rt_node_free(&node);
        p += len - 1;
    }
    assert_int_equal(vals, 3);

    /* ModelRunning "1 while the brake model is stepping", ModelFault "1 when the model stopped",
     * InputTimeout "1 when no valid pedal input arrived within its timeout",
     * AliveCounter "Incremented by one in every status frame (0..15)", Checksum "Sum of bytes 0..6 modulo 256",
     * StepTimeMax "Longest step computation time in the last status period" (us) */
    assert_non_null(strstr(comment_of("Status_ModelRunning"), "1 while the brake model is stepping"));
    assert_non_null(strstr(comment_of("Status_ModelFault"), "1 when the model stopped on an error"));
    assert_non_null(strstr(comment_of("Status_InputTimeout"), "1 when no valid pedal input arrived within its timeout"));
    assert_non_null(strstr(comment_of("Status_AliveCounter"), "Incremented by one in every status frame (0..15)"));
    assert_non_null(strstr(comment_of("Status_Checksum"), "Sum of bytes 0..6 modulo 256"));
    assert_non_null(strstr(comment_of("Status_StepTimeMax"), "Longest step computation time in the last status period"));
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    good(0, 60, 20.0, 0);
    for (k_now = 0; k_now < 200; k_now++) {
        sc.now_ns = tick_ns(k_now);
        rt_node_cycle(&node, &tp, sc.now_ns, sc.now_ns);
        rt_node_account(&node, 0, k_now == 130 ? 777000 : 5000);   /* one 777 us cycle at 130 ms */
    }
    int n_st = 0, last_alive = -1;
    for (size_t i = 0; i < sc.nsent; i++) {
        const struct can_frame *f = &sc.sent[i];
        if (!t_is(f, "HIL_Status"))
            continue;
        double t_ms = 20.0 * n_st++;   /* status every 20 ms from tick 0 */
        unsigned sum = 0;
        for (int b = 0; b < 7; b++)
            sum += f->data[b];
        assert_int_equal(f->data[7], sum & 0xFF);
        int alive = (int)t_sig(f, "HIL_Status", "Status_AliveCounter");
        if (last_alive >= 0)
            assert_int_equal(alive, (last_alive + 1) % 16);
        last_alive = alive;
        assert_int_equal((int)t_sig(f, "HIL_Status", "Status_ModelRunning"), 1);
        assert_int_equal((int)t_sig(f, "HIL_Status", "Status_ModelFault"), 0);
        /* frames until 50 ms, timeout 3 x 10 ms: timed out from 81 ms (and before the first frame at 0.1 ms) */
        int expect_to = t_ms >= 90 || t_ms == 0 ? 1 : 0;
        assert_int_equal((int)t_sig(f, "HIL_Status", "Status_InputTimeout"), expect_to);
        /* StepTimeMax: the frame at 140 ms covers 121..140 (sent in cycle 140 before its accounting) */
        double stm = t_sig(f, "HIL_Status", "Status_StepTimeMax");
        if (n_st > 1)
            assert_true(stm == (t_ms == 140 ? 777.0 : 5.0));
    }
    assert_int_equal(n_st, 10);
    rt_node_free(&node);
}

/* Status_OverrunCount "steps ... that missed their deadline", Status_LateCycle
 * and Status_Watchdog latched; the watchdog's J1939 error values. */
static void test_late_and_watchdog(void **state)
{
    (void)state;
    assert_non_null(strstr(comment_of("Status_OverrunCount"), "Number of steps (periods, 1 ms by default) that missed "
                                                             "their deadline since start: periods without a cycle of their own"));
    assert_non_null(strstr(comment_of("Status_LateCycle"), "1 when a cycle was late (periods without a cycle of their own) "
                                                          "at any time since the previous status frame (latched until sent)"));
    assert_non_null(strstr(comment_of("Status_Watchdog"), "1 when the watchdog marked the outputs invalid (J1939 error "
                                                         "values) at any time since the previous status frame (latched until sent)"));
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.watchdog_periods = 20;
    start(&cfg);
    good(0, 400, 100.0, 0);
    run_to(105);
    /* a 7-period stall after 105 ms (below the watchdog's 20): cycles 105..111 never run */
    k_now = 112;
    run_to(130);
    assert_int_equal(node.stats.overruns, 1);
    assert_int_equal(node.stats.missed_ticks, 7);
    assert_int_equal(node.stats.watchdog_trips, 0);
    assert_int_equal((int)status_sig(0, "Status_LateCycle"), 1);   /* at 120: the late cycle of 112 */
    assert_int_equal((int)status_sig(0, "Status_OverrunCount"), 7);
    assert_int_equal((int)status_sig(0, "Status_Watchdog"), 0);
    run_to(150);
    assert_int_equal((int)status_sig(0, "Status_LateCycle"), 0);   /* 140: reported, over */
    /* a 31-period stall: cycles 150..180 never run; the watchdog trips */
    k_now = 181;
    size_t from = sc.nsent;
    run_to(200);
    assert_int_equal(node.stats.missed_ticks, 38);
    assert_int_equal(node.stats.watchdog_trips, 1);
    assert_int_equal(node.stats.late_max_us, 31000);
    int p1 = 0;
    for (size_t i = from; i < sc.nsent; i++) {
        const struct can_frame *f = &sc.sent[i];
        if (!t_is(f, "HIL_Pressures1"))
            continue;
        unsigned raw0 = f->data[0] | (unsigned)f->data[1] << 8, raw3 = f->data[6] | (unsigned)f->data[7] << 8;
        if (p1++ == 0) {   /* the first after the stall: 0xFE00, J1939 "error", in every signal */
            assert_int_equal(raw0, 0xFE00);
            assert_int_equal(raw3, 0xFE00);
        } else {           /* then values again: the front chamber at 100 % pedal */
            assert_true(raw0 < 0xFA01 && raw0 > 0);
        }
    }
    assert_true(p1 >= 3);
    assert_int_equal((int)status_sig(0, "Status_Watchdog"), 1);   /* 200: latched from 181 */
    assert_int_equal((int)status_sig(0, "Status_OverrunCount"), 38);
    run_to(221);
    assert_int_equal((int)status_sig(0, "Status_Watchdog"), 0);
    rt_node_free(&node);
}

/* ---- the fault command HIL_FaultCmd and its acknowledgement HIL_FaultStatus ---- */

static const char *ack_comment(const char *sig)
{
    const dbc_signal *s = dbc_find_signal(t_msg("HIL_FaultStatus"), sig);
    assert_non_null(s);
    assert_non_null(s->comment);
    return s->comment;
}

/* the last HIL_FaultStatus frame's signal, and how many were sent at tick k0 or later */
static double ack_sig(const char *sig)
{
    for (size_t i = sc.nsent; i-- > 0;)
        if (t_is(&sc.sent[i], "HIL_FaultStatus"))
            return t_sig(&sc.sent[i], "HIL_FaultStatus", sig);
    fail_msg("no HIL_FaultStatus frame");
    return NAN;
}
static int acks_since(size_t from)
{
    int c = 0;
    for (size_t i = from; i < sc.nsent; i++)
        c += t_is(&sc.sent[i], "HIL_FaultStatus");
    return c;
}
static double last_p1(const char *sig)
{
    for (size_t i = sc.nsent; i-- > 0;)
        if (t_is(&sc.sent[i], "HIL_Pressures1"))
            return t_sig(&sc.sent[i], "HIL_Pressures1", sig);
    return NAN;
}

/* one command at tick k (+200 us); returns the sent index before the cycle that reads it */
static size_t command(int64_t k, int id, int target, int enable, double value, double ramp_s, unsigned ctr)
{
    at(k, 200, t_fault_cmd(id, target, enable, value, ramp_s, ctr));
    run_to(k + 1);
    size_t before = sc.nsent;
    run_to(k + 2); /* the cycle at k + 1 reads it */
    return before;
}

/* Loss of the front circuit switched on and off by HIL_FaultCmd while an 80 %
 * pedal brakes: the rear circuit keeps braking, the acknowledgement comes in
 * the cycle that read the command with the active set; a repeated counter
 * and a bad checksum are rejected by the monitor, an unknown id, a target
 * out of range and a value out of range refused; all counted. */
static void test_fault_command(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg); /* the reference: no command */
    good(0, 3000, 80.0, 0);
    run_to(1000);
    double rear_ref = last_p1("ChamberPressRear");
    run_to(2000);
    double front_ref = last_p1("ChamberPressFront");
    rt_node_free(&node);
    start(&cfg);
    assert_true(node.cmd.src >= 0 && node.cmd.ack_tx >= 0);
    good(0, 3000, 80.0, 0);
    run_to(500);
    double front0 = last_p1("ChamberPressFront"), rear0 = last_p1("ChamberPressRear");
    assert_true(front0 > 400.0 && rear0 > 400.0);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_NONE);
    /* loss front, counter 3 */
    size_t b = command(500, RT_CMD_LOSS, 0, 1, 0, 0, 3);
    assert_int_equal(acks_since(b), 1); /* answered in the cycle that read it */
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << (RT_CMD_LOSS - 1));
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 1);
    assert_int_equal((int)ack_sig("FaultStatus_LastCmdSeq"), 3);
    assert_int_equal((int)ack_sig("FaultStatus_LastId"), RT_CMD_LOSS);
    assert_int_equal((int)ack_sig("FaultStatus_LastTarget"), 0);
    run_to(1000);
    assert_int_equal((int)status_sig(0, "Status_FaultsActive"), 1);
    double front1 = last_p1("ChamberPressFront"), rear1 = last_p1("ChamberPressRear");
    print_message("loss front by command: front %.1f -> %.1f kPa, rear %.1f -> %.1f kPa (no fault %.1f)\n", front0,
                  front1, rear0, rear1, rear_ref);
    assert_true(front1 < 0.1 * front0);        /* the failed circuit */
    assert_true(fabs(rear1 - rear_ref) < 1.0); /* the other one brakes as without the fault */
    /* the same counter again: rejected by the monitor, nothing switched */
    b = command(1000, RT_CMD_CLEAR_ALL, 0, 0, 0, 0, 3);
    assert_int_equal(acks_since(b), 1);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REJECTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 1);
    assert_int_equal((int)ack_sig("FaultStatus_LastCmdSeq"), 3);
    assert_int_equal(node.stats.rx_counter_repeated, 1);
    /* a bad checksum: rejected */
    struct can_frame bad = t_fault_cmd(RT_CMD_CLEAR_ALL, 0, 0, 0, 0, 4);
    bad.data[7] ^= 1;
    at(1010, 200, bad);
    run_to(1020);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REJECTED);
    assert_int_equal(node.stats.rx_checksum_errors, 1);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 1);
    /* refused: unknown id, a loss of circuit 2, a leak larger than the effect's range */
    command(1020, RT_CMD_IDS, 0, 1, 0, 0, 4);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REFUSED);
    assert_int_equal((int)ack_sig("FaultStatus_LastId"), RT_CMD_IDS);
    command(1030, RT_CMD_LOSS, 2, 1, 0, 0, 5);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REFUSED);
    assert_int_equal((int)ack_sig("FaultStatus_LastTarget"), 2);
    command(1040, RT_CMD_LEAK, 1, 1, 50.0, 0, 6);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REFUSED);
    assert_int_equal((int)ack_sig("FaultStatus_RefusedCount"), 5);
    assert_int_equal((int)node.stats.cmd_refused, 3);
    assert_int_equal((int)node.stats.cmd_rejected, 2);
    /* a leak of the rear tank ramped 0 -> 2 mm2 over 0.4 s: half-way at 0.2 s */
    command(1050, RT_CMD_LEAK_TANK, 1, 1, 2.0, 0.4, 7);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), (1 << (RT_CMD_LOSS - 1)) | (1 << (RT_CMD_LEAK_TANK - 1)));
    const rt_fault *lt = &node.scn.fault[node.cmd.fault[RT_CMD_LEAK_TANK][1]];
    run_to(1252);
    assert_true(fabs(node.model.fx[lt->inst[0]].p[0] - 1e-6) < 0.02e-6);
    run_to(1500);
    assert_true(node.model.fx[lt->inst[0]].p[0] == 2e-6);
    /* loss front off: the front circuit brakes again */
    command(1500, RT_CMD_LOSS, 0, 0, 0, 0, 8);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << (RT_CMD_LEAK_TANK - 1));
    run_to(2000);
    double front2 = last_p1("ChamberPressFront");
    print_message("loss front off: front %.1f kPa (no fault %.1f; the front tank lost air in the 1 s of loss)\n",
                  front2, front_ref);
    assert_true(front2 > 10.0 * front1 && front2 > 0.5 * front_ref); /* brakes again */
    /* clear all */
    command(2000, RT_CMD_CLEAR_ALL, 0, 0, 0, 0, 9);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 0);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 0);
    assert_true(node.model.fx[lt->inst[0]].p[0] == 0.0);
    assert_int_equal((int)node.stats.cmd_accepted, 4);
    /* cyclic: every 500 ms after the last one (2001) */
    size_t from = sc.nsent;
    run_to(3000);
    assert_int_equal(acks_since(from), 1);
    rt_node_free(&node);
}

static double last_of(const char *msg, const char *sig)
{
    for (size_t i = sc.nsent; i-- > 0;)
        if (t_is(&sc.sent[i], msg))
            return t_sig(&sc.sent[i], msg, sig);
    return NAN;
}

/* The stuck valve seats and the sensor offset / gain by HIL_FaultCmd (ids
 * 10-13, the effects the scenario's lines switch): the relay's supply seat
 * held closed keeps the rear chambers empty while the front circuit brakes
 * as without it, and they fill once it is off; an offset on p21 and a gain
 * on the relay control reading move only those signals; the front FBV seat
 * held open fills the front chambers with the pedal released.  Every
 * instance kept for commands is idle until its command (the model skips
 * it) and idle again when it is off. */
/* the relay seat held closed from 0.1 s to 0.8 s by command, then (sensors)
 * an offset on p21 and a gain on the control reading from 1.5 s; up to
 * 1.6 s: p21, p22, control at 1.6 s in v */
static void valves_run(bool sensors, double *v)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    int idle0 = 0;
    for (int i = 0; i < node.model.nfx; i++)
        idle0 += node.model.fx[i].idle;
    assert_true(node.model.nfx >= 26); /* loss, leaks, seats, offset and gain per channel */
    assert_int_equal(idle0, node.model.nfx);
    unsigned c = good(0, 200, 0.0, 0); /* released, then 80 % from 0.2 s to 2 s */
    c = good(200, 2000, 80.0, c);
    (void)good(2000, 3000, 0.0, c);
    size_t b = command(100, RT_CMD_STUCK_CLOSED, RT_VALVE_RELAY, 1, 0, 0, 1);
    assert_int_equal(acks_since(b), 1);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << (RT_CMD_STUCK_CLOSED - 1));
    const rt_fault *rs = &node.scn.fault[node.cmd.fault[RT_CMD_STUCK_CLOSED][RT_VALVE_RELAY]];
    assert_int_equal(node.model.fx[rs->inst[0]].idle, 0);
    run_to(800);
    double front_s = last_p1("ChamberPressFront"), rear_s = last_p1("ChamberPressRear");
    double ctrl_s = last_of("HIL_Pressures2", "RelayControlPress");
    command(800, RT_CMD_STUCK_CLOSED, RT_VALVE_RELAY, 0, 0, 0, 2);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 0);
    assert_int_equal(node.model.fx[rs->inst[0]].idle, 1);
    run_to(1500);
    double rear_after = last_p1("ChamberPressRear"), front_after = last_p1("ChamberPressFront");
    print_message("relay stuck closed by command: rear %.1f kPa with control %.1f, front %.1f; off: rear %.1f, "
                  "front %.1f kPa\n",
                  rear_s, ctrl_s, front_s, rear_after, front_after);
    assert_true(rear_s < 5.0 && ctrl_s > 400.0 && front_s > 400.0);
    assert_true(rear_after > 400.0 && front_after > 400.0);
    if (sensors) {
        command(1500, RT_CMD_OFFSET, AB_CH_21, 1, 20.0, 0, 3);
        command(1510, RT_CMD_GAIN, AB_CH_CONTROL, 1, 1.5, 0, 4);
        assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), (1 << (RT_CMD_OFFSET - 1)) | (1 << (RT_CMD_GAIN - 1)));
    }
    run_to(1600);
    v[0] = last_p1("FBVDeliveryPress21");
    v[1] = last_p1("FBVDeliveryPress22");
    v[2] = last_of("HIL_Pressures2", "RelayControlPress");
}

/* The stuck valve seats and the sensor offset / gain by HIL_FaultCmd (ids
 * 10-13, the effects the scenario's lines switch): the relay's supply seat
 * held closed keeps the rear chambers empty while the front circuit brakes,
 * and they fill once it is off; an offset on p21 and a gain on the relay
 * control reading move only those signals (against the same run without
 * them); the front FBV seat held open fills the front chambers again while
 * the pedal is released (the rear ones empty).  Every instance kept for commands is idle until its
 * command (the model skips it) and idle again when it is off. */
static void test_fault_command_valves_sensors(void **state)
{
    (void)state;
    double ref[3], got[3];
    valves_run(false, ref);
    rt_node_free(&node);
    valves_run(true, got);
    print_message("offset p21: %.3f -> %.3f kPa; gain control: %.3f -> %.3f kPa; p22 %.3f -> %.3f\n", ref[0], got[0],
                  ref[2], got[2], ref[1], got[1]);
    assert_true(fabs(got[0] - ref[0] - 20.0) <= 0.025 + 1e-9); /* a bit of 25 Pa */
    assert_true(fabs(got[2] - 1.5 * ref[2]) <= 0.05);
    assert_true(got[1] == ref[1]);
    /* a gain outside the effect's range 0.5 .. 2: refused */
    command(1600, RT_CMD_GAIN, AB_CH_CONTROL, 1, 3.0, 0, 5);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REFUSED);
    command(1610, RT_CMD_CLEAR_ALL, 0, 0, 0, 0, 6);
    /* the relay control line leaks 0.5 mm2 (id 14): its pressure falls below the port 21 that feeds it */
    run_to(1700);
    double ctrl_a = last_of("HIL_Pressures2", "RelayControlPress"), p21_a = last_p1("FBVDeliveryPress21");
    command(1700, RT_CMD_LEAK_CONTROL, 0, 1, 0.5, 0, 7);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << (RT_CMD_LEAK_CONTROL - 1));
    run_to(1900);
    double ctrl_b = last_of("HIL_Pressures2", "RelayControlPress"), p21_b = last_p1("FBVDeliveryPress21");
    print_message("control line leak: control %.2f -> %.2f kPa, p21 %.2f -> %.2f kPa\n", ctrl_a, ctrl_b, p21_a, p21_b);
    assert_true(ctrl_b < ctrl_a - 1.0 && ctrl_b < p21_b - 1.0);
    command(1900, RT_CMD_LEAK_CONTROL, 0, 0, 0, 0, 8);
    /* the pedal released at 2 s; the front FBV seat held open: the front chambers fill again */
    run_to(2500);
    double front_rel = last_p1("ChamberPressFront");
    command(2500, RT_CMD_STUCK_OPEN, RT_VALVE_FBV_FRONT, 1, 0, 0, 9);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << (RT_CMD_STUCK_OPEN - 1));
    run_to(3000);
    double front_open = last_p1("ChamberPressFront"), rear_open = last_p1("ChamberPressRear");
    print_message("fbv front stuck open, pedal released: front %.1f -> %.1f kPa, rear %.1f kPa\n", front_rel,
                  front_open, rear_open);
    assert_true(front_open > front_rel + 50.0 && rear_open < 50.0); /* released, yet the front rises */
    assert_int_equal((int)node.stats.cmd_accepted, 8);
    int idle1 = 0;
    for (int i = 0; i < node.model.nfx; i++)
        idle1 += node.model.fx[i].idle;
    assert_int_equal(idle1, node.model.nfx - 1); /* only the seat held open runs */
    rt_node_free(&node);
}

/* The front delivery line blocked by HIL_FaultCmd (id 15, open 0) while an
 * 80 % pedal brakes: the front chambers go no further than the air shut in
 * with them while the rear keeps braking; opened to 50 % (a restriction) they
 * rise again, slower than without the fault; an opening outside 0 .. 1 is
 * refused; off, the instance is idle again. */
static void test_fault_command_restrict(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg); /* the reference */
    good(0, 1500, 80.0, 0);
    run_to(100);
    double p22_ref = last_p1("FBVDeliveryPress22");
    run_to(700);
    double front_ref = last_p1("ChamberPressFront");
    run_to(1000);
    double rear_ref = last_p1("ChamberPressRear");
    rt_node_free(&node);
    start(&cfg);
    good(0, 1500, 80.0, 0);
    run_to(90);
    size_t b = command(100, RT_CMD_RESTRICT, 0, 1, 0.0, 0, 1);
    assert_int_equal(acks_since(b), 1);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << (RT_CMD_RESTRICT - 1));
    const rt_fault *rf = &node.scn.fault[node.cmd.fault[RT_CMD_RESTRICT][0]];
    assert_int_equal(node.model.fx[rf->inst[0]].idle, 0);
    double front_b = last_p1("ChamberPressFront");
    double front_max = 0.0;
    for (int64_t k = 110; k <= 500; k += 10) {
        run_to(k);
        double v = last_p1("ChamberPressFront");
        front_max = v > front_max ? v : front_max;
    }
    double rear_b = last_p1("ChamberPressRear");
    command(500, RT_CMD_RESTRICT, 0, 1, 1.5, 0, 2); /* outside 0 .. 1 */
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REFUSED);
    command(510, RT_CMD_RESTRICT, 0, 1, 0.5, 0, 3);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    run_to(700);
    double front_r = last_p1("ChamberPressFront");
    run_to(1000);
    double rear_1 = last_p1("ChamberPressRear");
    command(1000, RT_CMD_RESTRICT, 0, 0, 0, 0, 4);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 0);
    assert_int_equal(node.model.fx[rf->inst[0]].idle, 1);
    print_message("front line blocked by command at 0.1 s: front %.1f kPa then, %.1f at most to 0.5 s (port 22 was "
                  "%.1f), rear %.1f (no fault %.1f); open 50 %% from 0.51 s: front %.1f at 0.7 s (no fault %.1f)\n",
                  front_b, front_max, p22_ref, rear_b, rear_ref, front_r, front_ref);
    assert_true(front_max <= p22_ref + 1.0 && front_max < 0.3 * front_ref);
    assert_true(rear_b > 400.0 && fabs(rear_1 - rear_ref) < 1.0);
    assert_true(front_r > front_max + 50.0 && front_r < front_ref - 20.0);
    rt_node_free(&node);
}

/* frames of MSG sent from index `from` on */
static int count_from(size_t from, const char *msg)
{
    int c = 0;
    for (size_t i = from; i < sc.nsent; i++)
        c += t_is(&sc.sent[i], msg);
    return c;
}

/* the target of an output message for ids 16-19: its place among the HIL's
 * messages in the DBC file (read here from the transmitters, not the node) */
static int out_index(const char *name)
{
    int k = 0;
    for (size_t i = 0; i < t_db->n_messages; i++) {
        const dbc_message *m = &t_db->messages[i];
        if (strcmp(m->transmitter, "HIL") != 0)
            continue;
        if (strcmp(m->name, name) == 0)
            return k;
        k++;
    }
    fail_msg("%s is not a HIL message", name);
    return -1;
}

/* The message faults by HIL_FaultCmd (ids 16-19) on messages addressed by
 * their place in the DBC, checked on the frames sent: HIL_Strokes dropped
 * (none while on, back after), HIL_Status's AliveCounter frozen and its
 * checksum wrong (every frame while on, right after), HIL_Pressures1 delayed
 * 30 ms (no frame for 30 ms, then at its rate); ActiveMaskHigh shows them;
 * the refusals carry their reason: a message without a counter, a target
 * past the last output, a delay of 0, a fifth delayed message, an unknown
 * id, a circuit 2. */
static void test_fault_command_messages(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    good(0, 3000, 50.0, 0);
    int strokes = out_index("HIL_Strokes"), status = out_index("HIL_Status"), p1 = out_index("HIL_Pressures1"),
        n_out = out_index("AIR1") + 1;
    assert_int_equal(node.cmd.out_tx[n_out - 1] >= 0 && node.cmd.out_tx[n_out] < 0, 1); /* all, and no more */
    run_to(100);
    unsigned c = 0;
    /* dropout of HIL_Strokes (50 ms) for 300 ms */
    size_t b = command(100, RT_CMD_DROP, strokes, 1, 0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskHigh"), 1 << (RT_CMD_DROP - RT_CMD_MSG_ID0));
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 0);
    run_to(400);
    int dropped = count_from(b, "HIL_Strokes");
    b = command(400, RT_CMD_DROP, strokes, 0, 0, 0, c++);
    run_to(700);
    int back = count_from(b, "HIL_Strokes");
    /* HIL_Status: frozen counter and bad checksum from 0.7 s to 1 s */
    command(700, RT_CMD_FREEZE_COUNTER, status, 1, 0, 0, c++);
    b = command(710, RT_CMD_BAD_CHECKSUM, status, 1, 0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskHigh"),
                     (1 << (RT_CMD_FREEZE_COUNTER - RT_CMD_MSG_ID0)) | (1 << (RT_CMD_BAD_CHECKSUM - RT_CMD_MSG_ID0)));
    run_to(1000);
    size_t e = sc.nsent;
    int n_st = 0, bad_sum = 0, moved = 0;
    double alive0 = NAN;
    for (size_t i = b; i < e; i++) {
        const struct can_frame *f = &sc.sent[i];
        if (!t_is(f, "HIL_Status"))
            continue;
        unsigned sum = 0;
        for (int k = 0; k < 7; k++)
            sum += f->data[k];
        bad_sum += f->data[7] != (sum & 0xFF);
        double a = t_sig(f, "HIL_Status", "Status_AliveCounter");
        if (n_st++ == 0)
            alive0 = a;
        moved += a != alive0;
    }
    command(1000, RT_CMD_FREEZE_COUNTER, status, 0, 0, 0, c++);
    b = command(1010, RT_CMD_BAD_CHECKSUM, status, 0, 0, 0, c++);
    run_to(1300);
    int n_after = 0, bad_after = 0, steps_after = 0;
    double prev = NAN;
    for (size_t i = b; i < sc.nsent; i++) {
        const struct can_frame *f = &sc.sent[i];
        if (!t_is(f, "HIL_Status"))
            continue;
        unsigned sum = 0;
        for (int k = 0; k < 7; k++)
            sum += f->data[k];
        bad_after += f->data[7] != (sum & 0xFF);
        double a = t_sig(f, "HIL_Status", "Status_AliveCounter");
        if (n_after++ > 0)
            steps_after += a == fmod(prev + 1.0, 16.0);
        prev = a;
    }
    /* HIL_Pressures1 (5 ms) delayed by 30 ms */
    b = command(1300, RT_CMD_DELAY, p1, 1, 30.0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskHigh"), 1 << (RT_CMD_DELAY - RT_CMD_MSG_ID0));
    run_to(1330); /* the command's cycle was 1301: the first delayed frame leaves at 1331 */
    int in_delay = count_from(b, "HIL_Pressures1");
    size_t b2 = sc.nsent;
    int64_t first = -1; /* the tick of the first delayed frame */
    for (int64_t k = 1331; k <= 1430; k++) {
        size_t q = sc.nsent;
        run_to(k);
        if (first < 0 && count_from(q, "HIL_Pressures1") > 0)
            first = k - 1;
    }
    int after_delay = count_from(b2, "HIL_Pressures1");
    print_message("by command: HIL_Strokes %d frames while dropped (300 ms), %d after; HIL_Status %d frames with the "
                  "counter frozen: %d moved, %d bad checksums, then %d frames, %d +1 steps, %d bad; HIL_Pressures1 "
                  "delayed 30 ms: %d frames in the first 29 ms, %d in the next 100 ms, the first at tick %lld\n",
                  dropped, back, n_st, moved, bad_sum, n_after, steps_after, bad_after, in_delay, after_delay,
                  (long long)first);
    assert_int_equal(dropped, 0);
    assert_true(back >= 5);
    assert_true(n_st >= 10 && moved == 0 && bad_sum == n_st);
    assert_true(n_after >= 10 && steps_after == n_after - 1 && bad_after == 0);
    assert_int_equal(in_delay, 0);
    /* the frames of ticks 1305, 1310, ... (its 5 ms phase; the one of 1300 left before the command) leave
       30 ms later: 1335 .. 1425 */
    assert_int_equal(first, 1335);
    assert_int_equal(after_delay, 19);
    /* refusals, each with its reason */
    static const struct {
        int id, target;
        double value;
        int why;
    } bad[] = {
        {RT_CMD_FREEZE_COUNTER, 0, 0, RT_CMD_WHY_NO_COUNTER}, /* HIL_Pressures1: no counter */
        {RT_CMD_BAD_CHECKSUM, 1, 0, RT_CMD_WHY_NO_CHECKSUM},
        {RT_CMD_DROP, 7, 0, RT_CMD_WHY_TARGET}, /* past AIR1 */
        {RT_CMD_DELAY, 2, 0.0, RT_CMD_WHY_VALUE},
        {RT_CMD_DELAY, 2, 300.0, RT_CMD_WHY_NONE}, /* accepted: 7 frames of HIL_Strokes in flight */
        {RT_CMD_DELAY, 3, 10.0, RT_CMD_WHY_NONE},
        {RT_CMD_DELAY, 5, 10.0, RT_CMD_WHY_NONE},
        {RT_CMD_DELAY, 6, 10.0, RT_CMD_WHY_NO_LINE}, /* a fifth delayed message */
        {31, 0, 0, RT_CMD_WHY_ID}, /* FaultCmd_Id's range is 0..31: past the range the monitor rejects it */
        {RT_CMD_LOSS, 2, 0, RT_CMD_WHY_TARGET},
    };
    int wrong = 0;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        command(1430 + 10 * (int64_t)i, bad[i].id, bad[i].target, 1, bad[i].value, 0, c++);
        int res = (int)ack_sig("FaultStatus_LastResult"), why = (int)ack_sig("FaultStatus_RefuseReason");
        if (res != (bad[i].why == RT_CMD_WHY_NONE ? RT_CMD_ACCEPTED : RT_CMD_REFUSED) || why != bad[i].why) {
            print_error("id %d target %d value %g: result %d reason %d, expected reason %d\n", bad[i].id, bad[i].target,
                        bad[i].value, res, why, bad[i].why);
            wrong++;
        }
    }
    assert_int_equal(wrong, 0);
    /* a delay off gives its line back: now the fifth one fits */
    command(1600, RT_CMD_DELAY, 2, 0, 0, 0, c++);
    command(1610, RT_CMD_DELAY, 6, 1, 10.0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_RefuseReason"), RT_CMD_WHY_NONE);
    command(1620, RT_CMD_CLEAR_ALL, 0, 0, 0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskHigh"), 0);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 0);
    rt_node_free(&node);
}

/* a signal's index in its message in the DBC's order (FaultCmd_Signal), read from the DBC */
static int sig_index(const char *msg, const char *sig)
{
    const dbc_message *m = t_msg(msg);
    for (size_t i = 0; i < m->n_signals; i++)
        if (strcmp(m->signals[i].name, sig) == 0)
            return (int)i;
    fail_msg("%s.%s: no such signal", msg, sig);
    return -1;
}

/* one signal command at tick k (ids 20-26) */
static void sig_command(int64_t k, int id, const char *msg, const char *sig, int enable, double value, double ramp_s,
                        unsigned ctr)
{
    at(k, 200, t_fault_cmd_signal(id, out_index(msg), sig_index(msg, sig), enable, value, ramp_s, ctr));
    run_to(k + 2); /* the cycle at k + 1 reads it */
}

/* the values of the signals the run below faults, decoded from the last frames sent */
static void sig_values(double *v)
{
    v[0] = last_of("HIL_Strokes", "PushRodStrokeFront");
    v[1] = last_of("HIL_Strokes", "PushRodStrokeRear");
    v[2] = last_p1("ChamberPressRear");
    v[3] = last_p1("ChamberPressFront");
    v[4] = last_of("HIL_Pressures2", "TankPressFront");
    v[5] = last_of("HIL_Pressures2", "TankPressRear");
}

/* Per-signal faults by HIL_FaultCmd (ids 20-26) on output signals while a
 * 50 % pedal brakes, against the same run without commands (the model is
 * deterministic): an offset of 10 mm on HIL_Strokes.PushRodStrokeFront moves
 * only that signal, a gain of 1.5 on ChamberPressRear only that one, J1939
 * "not available" on TankPressFront its raw bits; a ramped offset goes
 * linearly; off, the signals are the reference again.  The pool of
 * RT_CMD_SIG_SLOTS entries: a ninth signal fault is refused (no slot), one
 * off gives its slot back; a bad message, a signal that is not the model's
 * and one past the message's end are refused with their reasons. */
static void sig_run(bool faults, double v[4][6])
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    (void)good(0, 2500, 50.0, 0);
    unsigned c = 0;
    if (faults) {
        sig_command(600, RT_CMD_SIG_OFFSET, "HIL_Strokes", "PushRodStrokeFront", 1, 10.0, 0, c++);
        sig_command(610, RT_CMD_SIG_GAIN, "HIL_Pressures1", "ChamberPressRear", 1, 1.5, 0, c++);
        sig_command(620, RT_CMD_SIG_NA, "HIL_Pressures2", "TankPressFront", 1, 0, 0, c++);
        assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
        assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 1 << RT_CMD_OTHER_BIT);
        assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 3);
    }
    run_to(800);
    sig_values(v[0]);
    if (faults) { /* off again; an offset of the rear stroke ramped 0 -> 20 mm over 1 s from 0.8 s */
        sig_command(800, RT_CMD_SIG_OFFSET, "HIL_Strokes", "PushRodStrokeFront", 0, 0, 0, c++);
        sig_command(810, RT_CMD_SIG_GAIN, "HIL_Pressures1", "ChamberPressRear", 0, 0, 0, c++);
        sig_command(820, RT_CMD_SIG_NA, "HIL_Pressures2", "TankPressFront", 0, 0, 0, c++);
        assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 0);
        sig_command(830, RT_CMD_SIG_OFFSET, "HIL_Strokes", "PushRodStrokeRear", 1, 20.0, 1.0, c++);
    }
    run_to(1000);
    sig_values(v[1]);
    run_to(1301); /* the command's cycle 831; HIL_Strokes (50 ms) sent at 1300: 469 of 1000 periods */
    sig_values(v[2]);
    run_to(2000);
    sig_values(v[3]);
    if (!faults)
        return;
    /* the pool: 8 at once (the ramp's slot and 7 more), a ninth refused, one off frees its slot */
    static const char *const p1s[] = {"ChamberPressFront", "ChamberPressRear", "FBVDeliveryPress21",
                                      "FBVDeliveryPress22"};
    static const char *const p2s[] = {"RelayControlPress", "TankPressFront", "TankPressRear"};
    int64_t k = 2000;
    for (int i = 0; i < 4; i++, k += 10)
        sig_command(k, RT_CMD_SIG_STUCK, "HIL_Pressures1", p1s[i], 1, 0, 0, c++);
    for (int i = 0; i < 3; i++, k += 10)
        sig_command(k, RT_CMD_SIG_ERROR, "HIL_Pressures2", p2s[i], 1, 0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), RT_CMD_SIG_SLOTS);
    sig_command(k, RT_CMD_SIG_DRIFT, "HIL_Strokes", "PushRodStrokeFront", 1, 1.0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_REFUSED);
    assert_int_equal((int)ack_sig("FaultStatus_RefuseReason"), RT_CMD_WHY_NO_SLOT);
    /* the same fault again only changes its value: no slot needed */
    sig_command(k + 10, RT_CMD_SIG_OFFSET, "HIL_Strokes", "PushRodStrokeRear", 1, 5.0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    sig_command(k + 20, RT_CMD_SIG_STUCK, "HIL_Pressures1", p1s[0], 0, 0, 0, c++);
    sig_command(k + 30, RT_CMD_SIG_DRIFT, "HIL_Strokes", "PushRodStrokeFront", 1, 1.0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), RT_CMD_SIG_SLOTS);
    /* refusals, each with its reason */
    static const struct {
        int id, target, signal, why;
        double value;
    } bad[] = {
        {RT_CMD_SIG_OFFSET, 7, 0, RT_CMD_WHY_TARGET, 1.0},   /* past AIR1 */
        {RT_CMD_SIG_OFFSET, 2, 2, RT_CMD_WHY_SIGNAL, 1.0},   /* HIL_Strokes has 2 signals */
        {RT_CMD_SIG_OFFSET, 3, 0, RT_CMD_WHY_SIGNAL, 1.0},   /* HIL_Status: not a model signal */
        {RT_CMD_SIG_OFFSET, 2, 200, RT_CMD_WHY_SIGNAL, 1.0}, /* far past */
        {RT_CMD_SIG_NOISE, 0, 0, RT_CMD_WHY_VALUE, -1.0},    /* a negative standard deviation */
    };
    command(k + 40, RT_CMD_CLEAR_ALL, 0, 0, 0, 0, c++);
    int wrong = 0;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        at(k + 50 + 10 * (int64_t)i, 200,
           t_fault_cmd_signal(bad[i].id, bad[i].target, bad[i].signal, 1, bad[i].value, 0, c++));
        run_to(k + 52 + 10 * (int64_t)i);
        int res = (int)ack_sig("FaultStatus_LastResult"), why = (int)ack_sig("FaultStatus_RefuseReason");
        if (res != RT_CMD_REFUSED || why != bad[i].why) {
            print_error("id %d target %d signal %d value %g: result %d reason %d, expected reason %d\n", bad[i].id,
                        bad[i].target, bad[i].signal, bad[i].value, res, why, bad[i].why);
            wrong++;
        }
    }
    assert_int_equal(wrong, 0);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 0);
}

static void test_fault_command_signals(void **state)
{
    (void)state;
    double ref[4][6], got[4][6];
    sig_run(false, ref);
    rt_node_free(&node);
    sig_run(true, got);
    print_message("by command: stroke front %.3f -> %.3f mm (offset 10), p rear %.3f -> %.3f kPa (gain 1.5), tank "
                  "front %.3f -> %.3f kPa (na); off: %.3f/%.3f; rear stroke ramp 0->20 mm over 1 s: +%.3f at 0.469 s, "
                  "+%.3f at 1.17 s\n",
                  ref[0][0], got[0][0], ref[0][2], got[0][2], ref[0][4], got[0][4], got[1][0] - ref[1][0],
                  got[1][2] - ref[1][2], got[2][1] - ref[2][1], got[3][1] - ref[3][1]);
    assert_true(ref[0][0] > 1.0);                                    /* the pedal strokes the front rod */
    assert_true(fabs(got[0][0] - ref[0][0] - 10.0) <= 0.005 + 1e-9); /* one bit of 0.005 mm */
    assert_true(got[0][1] == ref[0][1]);                             /* the other signals as they were */
    assert_true(fabs(got[0][2] - 1.5 * ref[0][2]) <= 0.025 + 1e-9);
    assert_true(got[0][3] == ref[0][3]);
    assert_true(fabs(got[0][4] / 0.025 - 65535.0) < 0.5); /* raw 0xFFFF: not available */
    assert_true(got[0][5] == ref[0][5]);
    for (int i = 0; i < 6; i++) /* off: all as without */
        assert_true(i == 1 || got[1][i] == ref[1][i]);
    assert_true(fabs(got[2][1] - ref[2][1] - 20.0 * 469 / 1000) <= 0.005 + 1e-9); /* linear */
    assert_true(fabs(got[3][1] - ref[3][1] - 20.0) <= 0.005 + 1e-9);
    rt_node_free(&node);
}

/* A leak at FBV port 22 by HIL_FaultCmd (id 27, 2 mm2) while an 80 % pedal
 * brakes, against the same run without it: the front tank and chambers fall,
 * the rear circuit as without it; ActiveMaskTop says so; an area above 2 mm2
 * and a fourth port are refused; off, the instance is idle again. */
static void leak_port_run(bool leak, double *v)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    start(&cfg);
    (void)good(0, 3000, 80.0, 0);
    unsigned c = 0;
    if (leak) {
        command(500, RT_CMD_LEAK_PORT, RT_PORT_22, 1, 2.0, 0, c++);
        assert_int_equal((int)ack_sig("FaultStatus_LastResult"), RT_CMD_ACCEPTED);
        assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskTop"), 1 << (RT_CMD_LEAK_PORT - RT_CMD_TOP_ID0));
        assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), 0);
        assert_int_equal((int)ack_sig("FaultStatus_LastId"), RT_CMD_LEAK_PORT);
    }
    run_to(2000);
    v[0] = last_of("HIL_Pressures2", "TankPressFront");
    v[1] = last_p1("ChamberPressFront");
    v[2] = last_p1("ChamberPressRear");
    v[3] = last_of("HIL_Pressures2", "TankPressRear");
    if (!leak)
        return;
    command(2000, RT_CMD_LEAK_PORT, RT_PORT_22, 1, 2.5, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_RefuseReason"), RT_CMD_WHY_VALUE);
    command(2010, RT_CMD_LEAK_PORT, 3, 1, 1.0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_RefuseReason"), RT_CMD_WHY_TARGET);
    command(2020, RT_CMD_LEAK_PORT, RT_PORT_22, 0, 0, 0, c++);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskTop"), 0);
    int idle = 0;
    for (int i = 0; i < node.model.nfx; i++)
        idle += node.model.fx[i].idle;
    assert_int_equal(idle, node.model.nfx);
}

static void test_fault_command_leak_port(void **state)
{
    (void)state;
    double ref[4], got[4];
    leak_port_run(false, ref);
    rt_node_free(&node);
    leak_port_run(true, got);
    print_message("port 22 leak 2 mm2 by command: tank front %.1f -> %.1f kPa, front chambers %.1f -> %.1f, rear "
                  "%.1f -> %.1f, tank rear %.1f -> %.1f\n",
                  ref[0], got[0], ref[1], got[1], ref[2], got[2], ref[3], got[3]);
    assert_true(got[0] < ref[0] - 5.0 && got[1] < ref[1] - 5.0);
    assert_true(got[2] == ref[2] && got[3] == ref[3]);
    rt_node_free(&node);
}

/* Every HIL_FaultStatus comment's claim, checked by test_fault_command or here. */
static void test_fault_status_claims(void **state)
{
    (void)state;
    const dbc_message *m = t_msg("HIL_FaultStatus");
    static const struct {
        const char *sig, *claim;
    } claims[] = {
        {"FaultStatus_ActiveMask", "Bit (id - 1) set while a fault of that FaultCmd_Id is on at any target, switched "
                                   "by HIL_FaultCmd or the scenario file; bit 15: a signal fault is on (a scenario "
                                   "signal MSG.SIG line, or ids 20-26); ids 16-19 in FaultStatus_ActiveMaskHigh."},
        {"FaultStatus_ActiveMaskTop", "Bit (id - 27) set while a fault of FaultCmd_Id 27 (leak at a valve's delivery "
                                      "port) is on at any port, switched by HIL_FaultCmd or the scenario file."},
        {"FaultStatus_ActiveMaskHigh", "Bit (id - 16) set while a fault of FaultCmd_Id 16-19 (dropout, frozen counter, "
                                       "bad checksum, delay) is on at any message, switched by HIL_FaultCmd or the "
                                       "scenario file."},
        {"FaultStatus_RefuseReason", "0 not refused, 1 unknown id, 2 no such target, 3 value out of range, 4 no effect "
                                     "instance for it, 5 the message has no rolling counter the HIL fills, 6 no "
                                     "checksum it fills, 7 the message is not sent (no cycle time), 8 no delay line "
                                     "free (4 messages delayed already), 9 no such signal in the message or not one "
                                     "the HIL fills from the model, 10 no signal fault slot free (8 signal faults on "
                                     "already)."},
        {"FaultStatus_ActiveCount", "Number of injected faults on now, HIL_FaultCmd and scenario file together"},
        {"FaultStatus_LastResult", "0 none yet, 1 accepted (switched), 2 refused (unknown id or target, value out of "
                                   "range, or no effect instance left; FaultStatus_RefuseReason says which), 3 "
                                   "rejected by the input monitor"},
        {"FaultStatus_LastCmdSeq", "FaultCmd_Counter of the last HIL_FaultCmd frame that passed the input monitor."},
        {"FaultStatus_LastTarget", "FaultCmd_Target of the last HIL_FaultCmd frame that passed the input monitor."},
        {"FaultStatus_LastId", "FaultCmd_Id of the last HIL_FaultCmd frame that passed the input monitor."},
        {"FaultStatus_AliveCounter", "Incremented by one in every HIL_FaultStatus frame (0..15)."},
        {"FaultStatus_RefusedCount", "HIL_FaultCmd frames refused or rejected since start (saturates at 15)."},
        {"FaultStatus_Checksum", "Sum of bytes 0..6 modulo 256."},
    };
    size_t nc = sizeof claims / sizeof claims[0];
    for (size_t i = 0; i < m->n_signals; i++) {
        bool found = false;
        for (size_t j = 0; j < nc; j++)
            if (strcmp(claims[j].sig, m->signals[i].name) == 0) {
                found = true;
                if (strstr(ack_comment(claims[j].sig), claims[j].claim) == NULL)
                    fail_msg("%s: the comment no longer says \"%s\"", claims[j].sig, claims[j].claim);
            }
        if (!found)
            fail_msg("HIL_FaultStatus.%s: its comment's claim is not checked by this test", m->signals[i].name);
    }
    /* scenario faults in the mask and the count: a sensor stuck (id 5), a message drop (id 16, the high mask),
       a signal fault (bit 15) */
    static rt_scenario scn;
    char err[256];
    const char *text = "10 ms sensor p22 stuck\n10 ms drop HIL_Strokes\n10 ms signal HIL_Strokes.PushRodStrokeFront "
                       "offset=1\n";
    if (rt_scenario_parse(text, strlen(text), "ack.scn", &scn, err, sizeof err) != 0)
        fail_msg("%s", err);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.scenario = &scn;
    start(&cfg);
    good(0, 1200, 20.0, 0);
    run_to(20);
    /* 20 ms of frames: AliveCounter +1, checksum; refusals saturate at 15 */
    for (unsigned c = 0; c < 20; c++)
        command(20 + 10 * c, RT_CMD_IDS, 0, 1, 0, 0, c);
    run_to(1200);
    int n = 0, last = -1;
    for (size_t i = 0; i < sc.nsent; i++) {
        const struct can_frame *f = &sc.sent[i];
        if (!t_is(f, "HIL_FaultStatus"))
            continue;
        unsigned sum = 0;
        for (int b = 0; b < 7; b++)
            sum += f->data[b];
        assert_int_equal(f->data[7], sum & 0xFF);
        int alive = (int)t_sig(f, "HIL_FaultStatus", "FaultStatus_AliveCounter");
        if (last >= 0)
            assert_int_equal(alive, (last + 1) % 16);
        last = alive;
        n++;
    }
    assert_true(n >= 22); /* 20 answers + the cyclic ones */
    assert_int_equal((int)ack_sig("FaultStatus_RefusedCount"), 15);
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMask"), (1 << (RT_CMD_STUCK - 1)) | (1 << RT_CMD_OTHER_BIT));
    assert_int_equal((int)ack_sig("FaultStatus_ActiveMaskHigh"), 1 << (RT_CMD_DROP - RT_CMD_MSG_ID0));
    assert_int_equal((int)ack_sig("FaultStatus_ActiveCount"), 3);
    assert_int_equal((int)ack_sig("FaultStatus_RefuseReason"), RT_CMD_WHY_ID);
    rt_node_free(&node);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stuck_counter_failsafe),
        cmocka_unit_test(test_bad_frames_threshold),
        cmocka_unit_test(test_counter_tolerance),
        cmocka_unit_test(test_rate),
        cmocka_unit_test(test_impostor),
        cmocka_unit_test(test_status_claims),
        cmocka_unit_test(test_late_and_watchdog),
        cmocka_unit_test(test_fault_command),
        cmocka_unit_test(test_fault_command_valves_sensors),
        cmocka_unit_test(test_fault_command_restrict),
        cmocka_unit_test(test_fault_command_messages),
        cmocka_unit_test(test_fault_command_signals),
        cmocka_unit_test(test_fault_command_leak_port),
        cmocka_unit_test(test_fault_status_claims),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
