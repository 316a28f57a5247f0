/* Runtime fault injection (rt.h, "Fault scenario"): the parser's good and
 * bad lines (file:line:column and what is valid), the checks at init, and
 * replays with a scenario: a circuit failure (the other circuit still
 * brakes), a stuck sensor (the signal freezes while the model goes on),
 * J1939 error / not-available values, a message dropout, a ramp; the air
 * account closes; the same input and scenario give byte-identical output. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <unistd.h>

#include "effect.h"
#include "rt_test.h"

static rt_node node;
static ab_params par;
static rt_scenario scn;
static char in_path[] = "/tmp/test_rt_fault_in_XXXXXX";

/* 4 s of pedal every 10 ms: 80 % from 0.2 s, released at 2.5 s */
static double travel_of(double t) { return t >= 0.2 && t < 2.5 ? 80.0 : 0.0; }

static int setup(void **state)
{
    (void)state;
    t_setup(&par);
    return t_pedal_log(in_path, 400, travel_of, 0, NULL);
}

static int teardown(void **state)
{
    unlink(in_path);
    return t_teardown(state);
}

static void parse_ok(const char *text)
{
    char err[512];
    if (rt_scenario_parse(text, strlen(text), "t.scn", &scn, err, sizeof err) != 0)
        fail_msg("%s", err);
}

static void test_parse_good(void **state)
{
    (void)state;
    parse_ok("# the issue's examples\n"
             "1.5 s  leak front area=2mm2\n"
             "3.0 s  sensor p22 stuck   # a comment\n"
             "\n"
             "  4 s clear leak front\n"
             "4s ramp leak rear area=0..1.5mm2 over 1 s\n"
             "4500 ms loss rear\r\n"
             "5 sensor p21 offset=0.2bar\n"
             "5 s sensor p21 gain=1.1\n"
             "5 s sensor tank_rear error\n"
             "5 s sensor control na\n"
             "5 s drop HIL_Strokes\n"
             "6 s ramp sensor front offset=-0.1..0.1bar over 500ms\n"
             "7 s clear sensor p21\n"
             "7 s clear drop HIL_Strokes\n"
             "8 s clear all\n");
    assert_int_equal(scn.n_events, 14);
    const rt_event *e = scn.ev;
    assert_int_equal(e[0].t_ns, 1500000000);
    assert_int_equal(e[0].op, RT_EV_SET);
    assert_int_equal(scn.fault[e[0].fault].kind, RT_FK_LEAK);
    assert_int_equal(scn.fault[e[0].fault].where, 0);
    assert_true(fabs(e[0].a - 2e-6) < 1e-15);
    assert_int_equal(e[0].line, 2);
    assert_int_equal(scn.fault[e[1].fault].kind, RT_FK_STUCK);
    assert_int_equal(scn.fault[e[1].fault].where, AB_CH_22);
    assert_int_equal(e[2].op, RT_EV_CLEAR);
    assert_int_equal(e[2].fault, e[0].fault); /* the same fault */
    assert_int_equal(e[3].op, RT_EV_RAMP);
    assert_true(e[3].a == 0.0 && fabs(e[3].b - 1.5e-6) < 1e-15);
    assert_int_equal(e[3].dur_ns, 1000000000);
    assert_int_equal(e[4].t_ns, 4500000000);
    assert_int_equal(scn.fault[e[4].fault].kind, RT_FK_LOSS);
    assert_int_equal(scn.fault[e[4].fault].where, 1);
    assert_int_equal(e[5].t_ns, 5000000000); /* a bare time is seconds */
    assert_true(fabs(e[5].a - 0.2e5) < 1e-9);
    assert_int_equal(scn.fault[e[6].fault].kind, RT_FK_GAIN);
    assert_true(fabs(e[6].a - 1.1) < 1e-12);
    assert_int_equal(scn.fault[e[7].fault].kind, RT_FK_ERROR);
    assert_int_equal(scn.fault[e[8].fault].kind, RT_FK_NA);
    assert_int_equal(scn.fault[e[9].fault].kind, RT_FK_DROP);
    assert_string_equal(scn.fault[e[9].fault].msg, "HIL_Strokes");
    assert_true(fabs(e[10].a + 0.1e5) < 1e-9 && fabs(e[10].b - 0.1e5) < 1e-9); /* -0.1 takes bar */
    assert_int_equal(e[10].dur_ns, 500000000);
    assert_int_equal(e[11].op, RT_EV_CLEAR);
    assert_int_equal(e[11].clear_channel, AB_CH_21);
    assert_int_equal(e[12].fault, e[9].fault);
    assert_int_equal(e[13].op, RT_EV_CLEAR_ALL);
    /* the signal faults */
    parse_ok("1 s sensor p22 noise=0.1bar seed=4294967295\n"
             "1 s signal HIL_Strokes.PushRodStrokeFront drift=-2/s\n"
             "2 s ramp signal B.BrakePrimaryPressure offset=0..-8 over 1 s\n"
             "2 s ramp sensor rear drift=0..1bar/s over 2 s\n"
             "3 s freeze_counter HIL_Status\n3 s bad_checksum HIL_Status\n3 s delay HIL_Pressures1 by=20ms\n"
             "4 s clear signal HIL_Strokes.PushRodStrokeFront\n4 s signal HIL_Strokes.PushRodStrokeFront na\n"
             "5 s clear delay HIL_Pressures1\n");
    assert_int_equal(scn.n_events, 10);
    const rt_fault *fz = &scn.fault[e[0].fault];
    assert_int_equal(fz->kind, RT_FK_NOISE);
    assert_true(fz->seed == 4294967295u && fabs(e[0].a - 1e4) < 1e-9 && !fz->on_signal);
    fz = &scn.fault[e[1].fault];
    assert_true(fz->kind == RT_FK_DRIFT && fz->on_signal && e[1].a == -2.0);
    assert_string_equal(fz->msg, "HIL_Strokes");
    assert_string_equal(fz->sig, "PushRodStrokeFront");
    assert_true(e[2].op == RT_EV_RAMP && e[2].a == 0.0 && e[2].b == -8.0); /* a signal's bare DBC unit */
    assert_true(e[3].op == RT_EV_RAMP && e[3].b == 1e5 && scn.fault[e[3].fault].where == AB_CH_REAR);
    assert_int_equal(scn.fault[e[4].fault].kind, RT_FK_FREEZE_COUNTER);
    assert_int_equal(scn.fault[e[5].fault].kind, RT_FK_BAD_CHECKSUM);
    assert_true(scn.fault[e[6].fault].kind == RT_FK_DELAY && fabs(e[6].a - 0.02) < 1e-15);
    assert_true(e[7].op == RT_EV_CLEAR && e[7].clear_signal && e[7].fault == e[1].fault);
    assert_true(scn.fault[e[8].fault].kind == RT_FK_NA && scn.fault[e[8].fault].on_signal);
    assert_true(e[9].fault == e[6].fault && e[9].op == RT_EV_CLEAR);
    /* blocked and restricted lines: block = restrict open=0, one fault per circuit */
    parse_ok("1 s restrict front open=30%\n2 s block front\n2 s ramp restrict rear open=1..0.25 over 1 s\n"
             "3 s clear block front\n");
    assert_int_equal(scn.n_events, 4);
    assert_true(scn.fault[e[0].fault].kind == RT_FK_RESTRICT && scn.fault[e[0].fault].where == 0);
    assert_true(fabs(e[0].a - 0.3) < 1e-12);
    assert_true(e[1].fault == e[0].fault && e[1].op == RT_EV_SET && e[1].a == 0.0);
    assert_true(e[2].op == RT_EV_RAMP && e[2].a == 1.0 && e[2].b == 0.25 && scn.fault[e[2].fault].where == 1);
    assert_true(e[3].op == RT_EV_CLEAR && e[3].fault == e[0].fault);
    parse_ok("");
    assert_int_equal(scn.n_events, 0);
}

static void test_parse_bad(void **state)
{
    (void)state;
    static const struct {
        const char *text, *want;
    } bad[] = {
        {"1.5 s leak middle area=2mm2\n", "t.scn:1:12: unknown circuit 'middle' (valid: front, rear)"},
        {"0x10 s loss front\n", "t.scn:1:1: time: '0x10 s' is not a decimal number"},
        {"inf loss front\n", "t.scn:1:1: time:"},
        {"-1 s loss front\n", "t.scn:1:1: time -1 s: valid 0 .. 1e7 s"},
        {"2 s loss front\n1 s clear all\n", "t.scn:2:1: time 1 s is before the previous event's 2 s"},
        {"1 s sensor p23 stuck\n", "t.scn:1:12: unknown channel 'p23' (valid: front, rear, p22, p21, control"},
        {"1 s sensor p22 wobble\n", "t.scn:1:16: unknown sensor fault 'wobble' (valid: offset=PRESSURE"},
        {"1 s sensor p22\n", "t.scn:1:15: missing sensor fault"},
        {"1 s sensor p22 stuck=3\n", "t.scn:1:16: 'stuck' takes no value here"},
        {"1 s ramp loss front area=0..1mm2 over 1 s\n", "t.scn:1:10: 'loss' cannot be ramped"},
        {"1 s ramp leak front area=0..1mm2\n", "a ramp needs 'over DURATION'"},
        {"1 s ramp leak front area=1mm2 over 1 s\n", "t.scn:1:26: a ramp needs area=FROM..TO"},
        {"1 s ramp leak front area=0..1mm2 over 0 s\n", "ramp duration 0 s: valid 1 ns"},
        {"1 s ramp leak front area=0..1mm2 over 77E-15 s\n", "ramp duration 7.7e-14 s: valid 1 ns"},
        {"1 s sensor p22 stuck extra\n", "t.scn:1:22: unexpected 'extra' at the end of the line"},
        {"1 s frobnicate\n", "t.scn:1:5: unknown fault 'frobnicate' (valid: leak, leak_tank, leak_control, leak_port, "
                             "loss"},
        {"1 s leak_port\n", "t.scn:1:14: 'leak_port' needs a port (valid: p22, p21, p2)"},
        {"1 s leak_port p3 area=1mm2\n", "t.scn:1:15: unknown port 'p3' (valid: p22 (FBV port 22), p21"},
        {"1 s leak_port p22\n", "t.scn:1:18: missing area=VALUE"},
        {"1 s leak front area=2bar\n", "t.scn:1:21: unit 'bar' is not a unit of area"},
        {"1 s leak front area=2 mm2\n", "t.scn:1:23: unexpected 'mm2'"},
        {"1 s leak front\n", "t.scn:1:15: missing area=VALUE"},
        {"1 s leak front size=1mm2\n", "t.scn:1:16: expected area=VALUE, got 'size=1mm2'"},
        {"1 s leak\n", "t.scn:1:9: 'leak' needs a circuit"},
        {"1 s\n", "t.scn:1:4: missing fault"},
        {"1 s drop\n", "'drop' needs an output message name"},
        {"1 s clear all now\n", "t.scn:1:15: unexpected 'now' after 'clear all'"},
        {"1 s loss \001"
         "front\n",
         "t.scn:1:10: byte 0x01 is not allowed"},
        {"1 s drop HIL_\001Strokes\n", "t.scn:1:14: byte 0x01 is not allowed"}, /* inside a word too */
        {"1 s sensor p22 offset=0x10bar\n", "t.scn:1:23: '0x10bar' is not a decimal number"},
        {"1 s sensor p22 drift=0.1bar\n", "t.scn:1:22: drift is a rate: drift=PRESSURE/s, got '0.1bar'"},
        {"1 s sensor p22 noise=-1bar\n", "t.scn:1:22: noise is a standard deviation: valid >= 0"},
        {"1 s sensor p22 noise=1bar seed=x1\n", "t.scn:1:32: seed 'x1': a decimal integer 0 .. 4294967295"},
        {"1 s sensor p22 noise=1bar seed=4294967296\n", "t.scn:1:32: seed '4294967296': a decimal integer"},
        {"1 s sensor p22 drift=1bar/s seed=1\n", "t.scn:1:29: unexpected 'seed=1'"},
        {"1 s signal HIL_Strokes stuck\n", "t.scn:1:12: 'HIL_Strokes' is not MESSAGE.SIGNAL"},
        {"1 s signal .X stuck\n", "t.scn:1:12: '.X' is not MESSAGE.SIGNAL"},
        {"1 s signal\n", "t.scn:1:11: 'signal' needs MESSAGE.SIGNAL"},
        {"1 s signal A.B\n", "t.scn:1:15: missing signal fault (valid: offset=X, gain=X, noise=X, drift=X/s, stuck"},
        {"1 s signal A.B wobble\n", "t.scn:1:16: unknown signal fault 'wobble'"},
        {"1 s signal A.B offset=1kPa\n", "t.scn:1:23: '1kPa' is not a bare decimal number (a signal's values are in "
                                         "its DBC unit)"},
        {"1 s signal A.B offset=1e999\n", "t.scn:1:23: offset: valid magnitude up to 1e9"},
        {"1 s clear signal A.B\n", "t.scn:1:18: no fault on signal A.B before this line"},
        {"1 s delay HIL_Pressures1\n", "t.scn:1:25: missing by=VALUE (s, ms"},
        {"1 s delay HIL_Pressures1 by=0ms\n", "t.scn:1:29: delay 0 s: valid above 0 .. 60 s"},
        {"1 s delay HIL_Pressures1 by=61s\n", "t.scn:1:29: delay 61 s: valid above 0 .. 60 s"},
        {"1 s ramp delay HIL_Pressures1 by=0..1s over 1 s\n", "t.scn:1:10: 'delay' cannot be ramped"},
        {"1 s ramp signal A.B stuck\n", "'stuck' cannot be ramped"},
        {"1 s freeze_counter\n", "t.scn:1:19: 'freeze_counter' needs an output message name (e.g. HIL_Status)"},
        {"1 s bad_checksum HIL_Status now\n", "t.scn:1:29: unexpected 'now' at the end of the line"},
        {"1 s stuck_closed\n", "t.scn:1:17: 'stuck_closed' needs a valve (valid: fbv_front, fbv_rear, relay)"},
        {"1 s stuck_open fbv\n", "t.scn:1:16: unknown valve 'fbv' (valid: fbv_front (port 22 seat), fbv_rear"},
        {"1 s ramp stuck_open relay\n", "t.scn:1:10: 'stuck_open' cannot be ramped"},
        {"1 s compressor\n", "t.scn:1:15: missing delivery=VALUE"},
        {"1 s compressor delivery=1.5\n", "t.scn:1:25: delivery: valid 0 .. 1 (0 failed, 1 healthy)"},
        {"1 s ramp compressor fail\n", "t.scn:1:21: 'compressor fail' is switched on"},
        {"1 s compressor fail now\n", "t.scn:1:21: unexpected 'now'"},
        {"1 s restrict\n", "t.scn:1:13: 'restrict' needs a circuit (valid: front, rear)"},
        {"1 s block middle\n", "t.scn:1:11: unknown circuit 'middle'"},
        {"1 s restrict front\n", "t.scn:1:19: missing open=VALUE"},
        {"1 s restrict front open=130%\n", "t.scn:1:25: open: valid 0 .. 1 or 0 .. 100% (0 blocked, 1 free)"},
        {"1 s restrict front open=2mm2\n", "t.scn:1:25: unit 'mm2'"},
        {"1 s ramp block front\n", "t.scn:1:10: 'block' is switched on"},
        {"1 s block front open=0\n", "t.scn:1:17: unexpected 'open=0'"},
    };
    int wrong = 0;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char err[512] = "";
        int rc = rt_scenario_parse(bad[i].text, strlen(bad[i].text), "t.scn", &scn, err, sizeof err);
        if (rc != -1 || strstr(err, bad[i].want) == NULL) {
            print_error("'%s': rc %d, message '%s', expected '%s'\n", bad[i].text, rc, err, bad[i].want);
            wrong++;
        }
    }
    assert_int_equal(wrong, 0);
    /* more events than the table holds */
    static char many[RT_SCN_MAX_EVENTS * 16 + 64];
    size_t o = 0;
    for (int i = 0; i <= RT_SCN_MAX_EVENTS; i++)
        o += (size_t)snprintf(many + o, sizeof many - o, "%d s clear all\n", i);
    char err[256];
    assert_int_equal(rt_scenario_parse(many, o, "t.scn", &scn, err, sizeof err), -1);
    assert_non_null(strstr(err, "more than 128 events"));
}

/* init: values outside the effect's range, unknown messages, named by line */
static void test_init_checks(void **state)
{
    (void)state;
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.scenario = &scn;
    char err[512];
    parse_ok("1 s loss front\n2 s leak front area=3mm2\n");
    assert_int_equal(rt_node_init(&node, &cfg, t_db, t_map, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err), -1);
    assert_non_null(strstr(err, "t.scn:2: leak area 3e-06 m2 is outside the effect leak's range 0 .. 2e-06 m2"));
    rt_node_free(&node);
    parse_ok("1 s drop HIL_Nothing\n");
    assert_int_equal(rt_node_init(&node, &cfg, t_db, t_map, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err), -1);
    assert_non_null(strstr(err, "drop HIL_Nothing: not an output message of the node (valid: HIL_Pressures1"));
    rt_node_free(&node);
    parse_ok("1 s sensor front offset=2bar\n");
    assert_int_equal(rt_node_init(&node, &cfg, t_db, t_map, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err), -1);
    assert_non_null(strstr(err, "t.scn:1: offset offset 200000 Pa is outside"));
    rt_node_free(&node);
}

typedef struct sample {
    double t, front, rear, p21, ctrl;
} sample;

#define MAXS 4096
static sample smp[MAXS];
static int nsmp;
static int n_strokes_1_2, n_strokes_after;

/* replay with the scenario in scn (NULL: none) into out; reads the output's HIL_Pressures1/2 */
static double replay(const char *text, const char *out, double *air_err)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    if (text) {
        parse_ok(text);
        cfg.scenario = &scn;
    }
    t_node_init(&node, &cfg, &par);
    ab_output o0;
    ab_model_output(&node.model, &o0);
    FILE *f = fopen(out, "w");
    assert_non_null(f);
    rt_replay_result res;
    rt_replay_opts ro;
    rt_replay_opts_defaults(&ro);
    ro.tail_us = 500000;
    char err[256];
    if (rt_replay(&node, in_path, f, &ro, &res, err, sizeof err) != 0)
        fail_msg("%s", err);
    assert_int_equal(fclose(f), 0);
    assert_false(node.stats.model_fault);
    ab_output o;
    ab_model_output(&node.model, &o);
    double bal = o.m_air_kg + o.m_exhausted_kg - o.m_charged_kg;
    if (air_err)
        *air_err = (bal - o0.m_air_kg) / o0.m_air_kg;
    uint64_t sw = node.stats.fault_switches;
    rt_node_free(&node);
    /* read back */
    canlog_error ce;
    canlog_reader *r = canlog_open(out, &ce);
    assert_non_null(r);
    canlog_frame lf;
    nsmp = 0;
    n_strokes_1_2 = n_strokes_after = 0;
    double ctrl = NAN;
    while (canlog_next(r, &lf, &ce) == 1) {
        struct can_frame c;
        memset(&c, 0, sizeof c);
        c.can_id = lf.frame.can_id;
        c.len = lf.frame.len;
        memcpy(c.data, lf.frame.data, 8);
        double t = (double)(lf.ts_sec - 1700000000) + lf.ts_usec * 1e-6;
        if (t_is(&c, "HIL_Strokes")) {
            if (t >= 1.01 && t < 2.0)
                n_strokes_1_2++;
            if (t >= 2.01)
                n_strokes_after++;
        }
        if (t_is(&c, "HIL_Pressures2"))
            ctrl = t_sig(&c, "HIL_Pressures2", "RelayControlPress");
        if (t_is(&c, "HIL_Pressures1") && nsmp < MAXS)
            smp[nsmp++] = (sample){t, t_sig(&c, "HIL_Pressures1", "ChamberPressFront"),
                                   t_sig(&c, "HIL_Pressures1", "ChamberPressRear"),
                                   t_sig(&c, "HIL_Pressures1", "FBVDeliveryPress21"), ctrl};
    }
    canlog_close(r);
    return (double)sw;
}

static const sample *at_t(double t)
{
    for (int i = 0; i < nsmp; i++)
        if (smp[i].t >= t - 1e-9)
            return &smp[i];
    fail_msg("no sample at %g s", t);
    return NULL;
}

/* loss of the front circuit at 1 s: the front chambers empty, the rear
 * circuit still brakes as it did without the fault; the port-21 sensor
 * stuck at 1.5 s: its signal holds while the model releases at 2.5 s */
static void test_replay_loss_and_stuck(void **state)
{
    (void)state;
    double air0, air1;
    replay(NULL, "/tmp/test_rt_fault_base.log", &air0);
    sample base_2 = *at_t(2.0), base_3 = *at_t(3.5);
    double sw = replay("1.0 s loss front\n1.5 s sensor p21 stuck\n", "/tmp/test_rt_fault_a.log", &air1);
    assert_int_equal((int)sw, 2);
    sample s09 = *at_t(0.9), s2 = *at_t(2.0), s3 = *at_t(3.5), s15 = *at_t(1.51);
    print_message("front %.1f -> %.1f kPa (no fault: %.1f), rear %.1f (no fault %.1f); p21 at 1.5 s %.1f, at 3.5 s "
                  "%.1f (no fault %.1f), rear at 3.5 s %.1f; air account %.2e / %.2e\n",
                  s09.front, s2.front, base_2.front, s2.rear, base_2.rear, s15.p21, s3.p21, base_3.p21, s3.rear, air0,
                  air1);
    assert_true(s09.front > 400.0);                 /* braking before the failure */
    assert_true(s2.front < 0.1 * base_2.front);     /* the failed circuit */
    assert_true(fabs(s2.rear - base_2.rear) < 1.0); /* the other circuit brakes as before */
    assert_true(s2.rear > 400.0);
    /* stuck: the value of the cycle it switched on, for good, while the model released */
    for (int i = 0; i < nsmp; i++)
        if (smp[i].t >= 1.501)
            assert_true(smp[i].p21 == s15.p21);
    assert_true(s15.p21 > 400.0);
    assert_true(base_3.p21 < 20.0 && s3.rear < 20.0);
    assert_true(fabs(air0) < 1e-3 && fabs(air1) < 1e-3);
}

/* error / na raw values, dropout, ramp, clear; the same run twice is byte-identical */
static void test_replay_signals_deterministic(void **state)
{
    (void)state;
    const char *text = "0.5 s sensor front error\n0.7 s sensor front na\n0.9 s clear sensor front\n"
                       "1.0 s drop HIL_Strokes\n1.0 s ramp leak rear area=0..2mm2 over 0.5 s\n"
                       "1.2 s sensor rear offset=0.5bar\n1.3 s sensor control gain=2\n2.0 s clear drop HIL_Strokes\n";
    double air;
    replay(text, "/tmp/test_rt_fault_b.log", &air);
    const dbc_signal *sf = dbc_find_signal(t_msg("HIL_Pressures1"), "ChamberPressFront");
    double fac = sf->factor;
    const sample *e = at_t(0.6), *na = at_t(0.8), *ok = at_t(0.95);
    print_message("front: error %.3f, na %.3f, cleared %.1f kPa; rear offset at 1.25 s %.1f; air %.2e\n", e->front,
                  na->front, ok->front, at_t(1.25)->rear, air);
    assert_true(e->front == 0xFE00 * fac);  /* J1939-71 5.1.4: 16-bit error 0xFExx */
    assert_true(na->front == 0xFFFF * fac); /* not available: all ones */
    assert_true(ok->front > 300.0 && ok->front < 1000.0);
    assert_int_equal(n_strokes_1_2, 0);
    assert_true(n_strokes_after > 0);
    assert_true(fabs(air) < 1e-3);
    sample r_before = *at_t(1.19), r_after = *at_t(1.21);
    assert_true(r_after.rear - r_before.rear > 45.0); /* + 50 kPa offset (the leak moves it a little) */
    sample c_before = *at_t(1.29), c_after = *at_t(1.35);
    print_message("control reading x gain 2: %.1f -> %.1f kPa\n", c_before.ctrl, c_after.ctrl);
    assert_true(fabs(c_after.ctrl / c_before.ctrl - 2.0) < 0.02);
    replay(text, "/tmp/test_rt_fault_c.log", NULL);
    FILE *a = fopen("/tmp/test_rt_fault_b.log", "rb"), *b = fopen("/tmp/test_rt_fault_c.log", "rb"),
         *z = fopen("/tmp/test_rt_fault_base.log", "rb");
    assert_true(a && b && z);
    int ca, cb, same = 1, differs_base = 0, cz;
    long n = 0;
    do {
        ca = fgetc(a);
        cb = fgetc(b);
        cz = fgetc(z);
        same &= ca == cb;
        differs_base |= ca != cz;
        n++;
    } while (ca != EOF || cb != EOF);
    fclose(a);
    fclose(b);
    fclose(z);
    print_message("%ld bytes, identical %d\n", n, same);
    assert_true(same);
    assert_true(differs_base); /* the scenario did change the output */
    unlink("/tmp/test_rt_fault_a.log");
    unlink("/tmp/test_rt_fault_b.log");
    unlink("/tmp/test_rt_fault_c.log");
    unlink("/tmp/test_rt_fault_base.log");
}

/* ---- the signal faults: every frame of a replay, decoded through the DBC ---- */

typedef struct rframe {
    double t;
    struct can_frame c;
} rframe;

#define MAXF 8192
static rframe fr_base[MAXF], fr_got[MAXF];
static int n_base, n_got;
static double all_air_err, all_m_charged; /* the last replay_all's air account (relative) and charged air, kg */
static ab_mode all_mode = AB_MODE_DEFAULT; /* replay_all's model mode */

/* replay with `text` (NULL none) and keep every output frame in fr[] */
static int replay_all(const char *text, rframe *fr, char *err_out, size_t errlen)
{
    static const char out[] = "/tmp/test_rt_fault_all.log";
    rt_config cfg;
    rt_config_defaults(&cfg);
    if (text) {
        parse_ok(text);
        cfg.scenario = &scn;
    }
    char err[512];
    if (rt_node_init(&node, &cfg, t_db, t_map, &par, all_mode, NULL, 0, err, sizeof err) != 0) {
        snprintf(err_out, errlen, "%s", err);
        rt_node_free(&node);
        return -1;
    }
    FILE *f = fopen(out, "w");
    assert_non_null(f);
    ab_output o0, o;
    ab_model_output(&node.model, &o0);
    rt_replay_result res;
    rt_replay_opts ro;
    rt_replay_opts_defaults(&ro);
    ro.tail_us = 500000;
    if (rt_replay(&node, in_path, f, &ro, &res, err, sizeof err) != 0)
        fail_msg("%s", err);
    assert_int_equal(fclose(f), 0);
    assert_false(node.stats.model_fault);
    ab_model_output(&node.model, &o);
    all_air_err = (o.m_air_kg + o.m_exhausted_kg - o.m_charged_kg - o0.m_air_kg) / o0.m_air_kg;
    all_m_charged = o.m_charged_kg;
    rt_node_free(&node);
    canlog_error ce;
    canlog_reader *r = canlog_open(out, &ce);
    assert_non_null(r);
    canlog_frame lf;
    int nf = 0;
    while (canlog_next(r, &lf, &ce) == 1 && nf < MAXF) {
        rframe *x = &fr[nf++];
        memset(&x->c, 0, sizeof x->c);
        x->c.can_id = lf.frame.can_id;
        x->c.len = lf.frame.len;
        memcpy(x->c.data, lf.frame.data, 8);
        x->t = (double)(lf.ts_sec - 1700000000) + lf.ts_usec * 1e-6;
    }
    canlog_close(r);
    unlink(out);
    return nf;
}

static void replay_pair(const char *text)
{
    char err[512];
    n_base = replay_all(NULL, fr_base, err, sizeof err);
    n_got = replay_all(text, fr_got, err, sizeof err);
    if (n_got < 0)
        fail_msg("%s", err);
    assert_true(n_base > 1000 && n_got > 1000);
}

/* the value of MSG.SIG in the k-th frame of MSG at or after time t, NAN if none */
static double value_at(const rframe *fr, int nf, const char *msg, const char *sig, double t, double *t_frame)
{
    for (int i = 0; i < nf; i++)
        if (fr[i].t >= t - 1e-9 && t_is(&fr[i].c, msg)) {
            if (t_frame)
                *t_frame = fr[i].t;
            return t_sig(&fr[i].c, msg, sig);
        }
    return NAN;
}

static uint64_t raw_of(const struct can_frame *c, const char *msg, const char *sig)
{
    uint64_t raw = 0;
    assert_int_equal(dbc_raw_extract(dbc_find_signal(t_msg(msg), sig), c->data, c->len, &raw), DBC_OK);
    return raw;
}

/* noise: zero mean, the stated standard deviation, only on its channel /
 * signal, only from its time; the same in every replay, another seed other */
static void test_noise(void **state)
{
    (void)state;
    const char *text = "1 s sensor front noise=0.2bar seed=7\n1 s signal HIL_Strokes.PushRodStrokeRear noise=0.5\n";
    replay_pair(text);
    assert_int_equal(n_got, n_base);
    double sum = 0, sum2 = 0, ssum = 0, ssum2 = 0;
    int n = 0, ns = 0, other_diff = 0, early_diff = 0;
    for (int i = 0; i < n_got; i++) {
        const struct can_frame *a = &fr_base[i].c, *b = &fr_got[i].c;
        double t = fr_got[i].t;
        assert_true(a->can_id == b->can_id && fr_base[i].t == fr_got[i].t);
        if (t < 1.0 - 1e-9) {
            early_diff += memcmp(a->data, b->data, 8) != 0;
            continue;
        }
        if (t_is(a, "HIL_Pressures1")) {
            other_diff +=
                t_sig(a, "HIL_Pressures1", "ChamberPressRear") != t_sig(b, "HIL_Pressures1", "ChamberPressRear");
            if (t < 2.0) { /* braking: far from the codec's 0 */
                double d =
                    t_sig(b, "HIL_Pressures1", "ChamberPressFront") - t_sig(a, "HIL_Pressures1", "ChamberPressFront");
                sum += d;
                sum2 += d * d;
                n++;
            }
        }
        if (t_is(a, "HIL_Strokes") && t < 2.0) {
            double d = t_sig(b, "HIL_Strokes", "PushRodStrokeRear") - t_sig(a, "HIL_Strokes", "PushRodStrokeRear");
            ssum += d;
            ssum2 += d * d;
            ns++;
            other_diff +=
                t_sig(a, "HIL_Strokes", "PushRodStrokeFront") != t_sig(b, "HIL_Strokes", "PushRodStrokeFront");
        }
    }
    double mean = sum / n, sd = sqrt(sum2 / n - mean * mean);
    double smean = ssum / ns, ssd = sqrt(ssum2 / ns - smean * smean);
    print_message("front noise: %d frames, mean %.2f kPa, sd %.2f kPa (20); stroke: %d frames, mean %.3f, sd %.3f mm "
                  "(0.5)\n",
                  n, mean, sd, ns, smean, ssd);
    assert_int_equal(early_diff, 0);
    assert_int_equal(other_diff, 0);
    assert_true(n == 200);
    assert_true(fabs(sd - 20.0) < 0.15 * 20.0);           /* 200 samples: the sd's sd ~5 % */
    assert_true(fabs(mean) < 4.0 * 20.0 / sqrt(n));       /* 4 standard errors */
    assert_true(ns == 20 && fabs(ssd - 0.5) < 0.4 * 0.5); /* 20 samples: ~16 % */
    /* deterministic: the same again; another seed: other values */
    static rframe again[MAXF];
    char err[256];
    int n2 = replay_all(text, again, err, sizeof err);
    assert_int_equal(n2, n_got);
    assert_memory_equal(again, fr_got, sizeof(rframe) * (size_t)n_got);
    n2 = replay_all("1 s sensor front noise=0.2bar seed=8\n1 s signal HIL_Strokes.PushRodStrokeRear noise=0.5\n", again,
                    err, sizeof err);
    int differ = 0;
    for (int i = 0; i < n2; i++)
        if (t_is(&again[i].c, "HIL_Pressures1") && again[i].t >= 1.0 && again[i].t < 2.0)
            differ += t_sig(&again[i].c, "HIL_Pressures1", "ChamberPressFront") !=
                      t_sig(&fr_got[i].c, "HIL_Pressures1", "ChamberPressFront");
    assert_true(differ > 190);
}

/* drift: rate x time since it switched on, on the channel (every signal
 * carrying it) or on one signal; ramped rate integrates */
static void test_drift(void **state)
{
    (void)state;
    replay_pair("1 s sensor rear drift=0.5bar/s\n1 s signal HIL_Strokes.PushRodStrokeFront drift=2/s\n"
                "3 s clear sensor rear\n");
    double worst = 0, worst_s = 0;
    for (int step = 0; step < 20; step++) {
        double t = 1.0 + 0.1 * step;
        double tf = -1.0, tb = -2.0;
        double got = value_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", t, &tf);
        double base = value_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", t, &tb);
        assert_true(tf == tb);
        /* kPa: 0.5 bar/s over the model time since 1 s; a frame of tick k carries
         * the model at k + 1 periods (rt.h, 1.) */
        double want = 50.0 * (tf + 0.001 - 1.0);
        if (fabs(got - base - want) > worst)
            worst = fabs(got - base - want);
        got = value_at(fr_got, n_got, "HIL_Strokes", "PushRodStrokeFront", t, &tf);
        base = value_at(fr_base, n_base, "HIL_Strokes", "PushRodStrokeFront", t, NULL);
        if (fabs(got - base - 2.0 * (tf + 0.001 - 1.0)) > worst_s)
            worst_s = fabs(got - base - 2.0 * (tf + 0.001 - 1.0));
    }
    print_message("drift: worst error %.4f kPa (0.025 kPa/bit), stroke %.4f mm (0.005 mm/bit)\n", worst, worst_s);
    assert_true(worst <= 0.0251); /* both values rounded to the bit: at most one bit apart */
    assert_true(worst_s <= 0.0051);
    double after = value_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 3.2, NULL);
    assert_true(after == value_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 3.2, NULL));
    /* a ramped rate: 0 .. 1 bar/s over 1 s gives 50 kPa after that second */
    replay_pair("1 s ramp sensor p21 drift=0..1bar/s over 1 s\n");
    double tf = -1.0;
    double d = value_at(fr_got, n_got, "HIL_Pressures1", "FBVDeliveryPress21", 2.0, &tf) -
               value_at(fr_base, n_base, "HIL_Pressures1", "FBVDeliveryPress21", 2.0, NULL);
    print_message("ramped drift after 1 s: %.3f kPa (50)\n", d);
    assert_true(fabs(d - 50.0) < 0.2);
}

/* error / na / offset / gain / stuck on one signal: the other signals
 * carrying the same quantity keep the true value */
static void test_signal_values(void **state)
{
    (void)state;
    replay_pair("0.5 s signal B.BrakePrimaryPressure error\n0.5 s signal AIR1.ServiceBrakeCircuit2AirPress na\n"
                "0.5 s signal HIL_Pressures1.ChamberPressRear offset=10\n"
                "0.5 s signal HIL_Pressures1.FBVDeliveryPress22 gain=0.5\n"
                "0.5 s signal HIL_Pressures2.TankPressFront stuck\n");
    int nb = 0;
    for (int i = 0; i < n_got; i++) {
        const struct can_frame *a = &fr_base[i].c, *b = &fr_got[i].c;
        if (fr_got[i].t < 0.5)
            continue;
        if (t_is(b, "B")) {
            nb++;
            assert_true(raw_of(b, "B", "BrakePrimaryPressure") == 0xFE); /* J1939-71 5.1.4 */
            assert_true(raw_of(b, "B", "BrakeSecondaryPressure") == raw_of(a, "B", "BrakeSecondaryPressure"));
        }
        if (t_is(b, "AIR1")) {
            assert_true(raw_of(b, "AIR1", "ServiceBrakeCircuit2AirPress") == 0xFF);
            assert_true(raw_of(b, "AIR1", "ServiceBrakeCircuit1AirPress") ==
                        raw_of(a, "AIR1", "ServiceBrakeCircuit1AirPress"));
        }
        if (t_is(b, "HIL_Pressures1")) {
            assert_true(fabs(t_sig(b, "HIL_Pressures1", "ChamberPressRear") -
                             t_sig(a, "HIL_Pressures1", "ChamberPressRear") - 10.0) < 0.026);
            assert_true(fabs(t_sig(b, "HIL_Pressures1", "FBVDeliveryPress22") -
                             0.5 * t_sig(a, "HIL_Pressures1", "FBVDeliveryPress22")) < 0.026);
            assert_true(t_sig(b, "HIL_Pressures1", "ChamberPressFront") ==
                        t_sig(a, "HIL_Pressures1", "ChamberPressFront"));
        }
        if (t_is(b, "HIL_Pressures2")) {
            assert_true(t_sig(b, "HIL_Pressures2", "TankPressFront") ==
                        value_at(fr_base, n_base, "HIL_Pressures2", "TankPressFront", 0.5, NULL));
            assert_true(t_sig(b, "HIL_Pressures2", "TankPressRear") == t_sig(a, "HIL_Pressures2", "TankPressRear"));
        }
    }
    double t0 = value_at(fr_base, n_base, "HIL_Pressures2", "TankPressFront", 0.5, NULL),
           t3 = value_at(fr_base, n_base, "HIL_Pressures2", "TankPressFront", 3.0, NULL);
    print_message("%d B frames with 0xFE; tank front held at %.3f kPa (true value at 3 s %.3f)\n", nb, t0, t3);
    assert_true(nb >= 4);
    assert_true(t0 != t3); /* the stuck value differs from the true one */
}

/* the status message's rolling counter frozen and its checksum wrong, each
 * until cleared; decoded as an ECU would check them */
static void test_counter_checksum(void **state)
{
    (void)state;
    replay_pair("1 s freeze_counter HIL_Status\n2 s clear freeze_counter HIL_Status\n"
                "2.5 s bad_checksum HIL_Status\n3 s clear bad_checksum HIL_Status\n");
    int last = -1, repeats_in = 0, steps_out = 0, bad_steps = 0, bad_in = 0, bad_out = 0, n_bad_window = 0;
    for (int i = 0; i < n_got; i++) {
        const struct can_frame *b = &fr_got[i].c;
        if (!t_is(b, "HIL_Status"))
            continue;
        double t = fr_got[i].t;
        int a = (int)raw_of(b, "HIL_Status", "Status_AliveCounter");
        unsigned sum = 0;
        for (int j = 0; j < 7; j++)
            sum += b->data[j];
        bool ck_ok = (sum & 0xFFu) == raw_of(b, "HIL_Status", "Status_Checksum");
        bool in_freeze = t >= 1.0 && t < 2.0, in_bad = t >= 2.5 && t < 3.0;
        if (last >= 0) {
            if (in_freeze && t > 1.0)
                repeats_in += a == last;
            else if (!in_freeze && t > 1.0)
                steps_out += a == (last + 1) % 16;
            if (!in_freeze && t > 1.0 && a != (last + 1) % 16)
                bad_steps++;
        }
        if (in_bad) {
            n_bad_window++;
            bad_in += !ck_ok;
        } else {
            bad_out += !ck_ok;
        }
        last = a;
    }
    print_message("frozen: %d repeats in 1..2 s; %d +1 steps outside; checksum wrong in %d of %d frames in 2.5..3 s, "
                  "%d outside\n",
                  repeats_in, steps_out, bad_in, n_bad_window, bad_out);
    assert_int_equal(repeats_in, 49); /* 50 frames of 20 ms: the first repeats the last before it */
    assert_int_equal(bad_steps, 0);   /* after the clear: +1 again from where it was */
    assert_int_equal(bad_in, n_bad_window);
    assert_int_equal(n_bad_window, 25);
    assert_int_equal(bad_out, 0);
}

/* a delayed message: the same frames, 30 ms later, in order; none lost
 * while delayed; on clear the frames in flight are dropped */
static void test_delay(void **state)
{
    (void)state;
    replay_pair("1 s delay HIL_Pressures1 by=30ms\n2 s clear delay HIL_Pressures1\n");
    /* the k-th Pressures1 frame sent in [1.03, 2.0) is the baseline's sent 30 ms earlier */
    int matched = 0, early = 0, after_ok = 0, after = 0;
    for (int i = 0; i < n_got; i++) {
        const rframe *g = &fr_got[i];
        if (!t_is(&g->c, "HIL_Pressures1"))
            continue;
        if (g->t >= 1.0 - 1e-9 && g->t < 1.03 - 1e-9)
            early++;
        if (g->t >= 1.03 - 1e-9 && g->t < 2.0 - 1e-9) {
            double t_b;
            int j;
            for (j = 0; j < n_base; j++)
                if (t_is(&fr_base[j].c, "HIL_Pressures1") && fr_base[j].t >= g->t - 0.030 - 1e-9)
                    break;
            t_b = j < n_base ? fr_base[j].t : -1;
            matched += j < n_base && fabs(t_b - (g->t - 0.030)) < 1e-6 && memcmp(fr_base[j].c.data, g->c.data, 8) == 0;
        }
        if (g->t >= 2.0 - 1e-9 && g->t < 2.5) {
            after++;
            double tb = -1.0;
            double vb = value_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", g->t, &tb);
            after_ok += tb == g->t && vb == t_sig(&g->c, "HIL_Pressures1", "ChamberPressFront");
        }
    }
    print_message("delay 30 ms: %d frames in the first 30 ms (0), %d of 194 matched 30 ms late, after clear %d of %d "
                  "on time\n",
                  early, matched, after_ok, after);
    assert_int_equal(early, 0);
    assert_int_equal(matched, 194); /* 1.03 .. 2.0 s every 5 ms */
    assert_int_equal(after, 100);
    assert_int_equal(after_ok, after);
    /* the other messages were not delayed */
    for (int i = 0; i < n_got; i++)
        if (t_is(&fr_got[i].c, "HIL_Pressures2"))
            assert_true(value_at(fr_base, n_base, "HIL_Pressures2", "TankPressFront", fr_got[i].t, NULL) ==
                        t_sig(&fr_got[i].c, "HIL_Pressures2", "TankPressFront"));
}

/* init: targets that do not exist or cannot carry the fault, too long delays */
static void test_init_signal_checks(void **state)
{
    (void)state;
    static const struct {
        const char *text, *want;
    } bad[] = {
        {"1 s signal HIL_Nothing.X stuck\n", "t.scn: signal HIL_Nothing: not an output message of the node (valid: "
                                             "HIL_Pressures1, HIL_Pressures2"},
        {"1 s signal HIL_Strokes.PushRod stuck\n", "t.scn: signal HIL_Strokes.PushRod: not a model signal of the "
                                                   "message (valid: PushRodStrokeFront, PushRodStrokeRear)"},
        {"1 s signal HIL_Status.Status_FailSafe stuck\n", "not a model signal of the message (valid: )"},
        {"1 s freeze_counter HIL_Pressures1\n",
         "t.scn: freeze_counter HIL_Pressures1: the message has no rolling "
         "counter (a signal \"...Counter\") the node fills (valid: HIL_Status, HIL_FaultStatus)"},
        {"1 s bad_checksum B\n", "t.scn: bad_checksum B: the message has no checksum (a signal \"...Checksum\") the "
                                 "node fills (valid: HIL_Status, HIL_FaultStatus)"},
        {"1 s delay HIL_Pressures1 by=1.5s\n", "t.scn:1: delay HIL_Pressures1 by 1.5 s: 317 frames in flight (every 5 "
                                               "ms, and on change); at most 256 (RT_DELAY_FRAMES): valid up to "
                                               "1.196 s"},
        {"1 s delay HIL_Nothing by=1ms\n", "t.scn: delay HIL_Nothing: not an output message"},
    };
    int wrong = 0;
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char err[512] = "";
        int rc = replay_all(bad[i].text, fr_got, err, sizeof err);
        if (rc != -1 || strstr(err, bad[i].want) == NULL) {
            print_error("'%s': rc %d, message '%s', expected '%s'\n", bad[i].text, rc, err, bad[i].want);
            wrong++;
        }
    }
    assert_int_equal(wrong, 0);
}

/* ---- physical faults switched at run time: stuck valve seats, compressor ---- */

static double sig_at(const rframe *fr, int nf, const char *msg, const char *sig, double t)
{
    return value_at(fr, nf, msg, sig, t, NULL);
}

/* relay supply seat stuck closed from 0.1 s: the rear chambers get no air
 * although the control pressure is there; the front circuit brakes as
 * without the fault; cleared at 1.5 s, the relay delivers again.  Stuck
 * open: the rear chambers fill with the pedal released.  FBV port-22 seat
 * stuck closed: no front pressure, the rear brakes.  The air account closes
 * in every run. */
static void test_valve_seats(void **state)
{
    (void)state;
    char err[256];
    n_base = replay_all(NULL, fr_base, err, sizeof err);
    double base_air = all_air_err;
    n_got = replay_all("0.1 s stuck_closed relay\n1.5 s clear stuck_closed relay\n", fr_got, err, sizeof err);
    double rear1 = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 1.0),
           rear1_base = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 1.0),
           ctrl1 = sig_at(fr_got, n_got, "HIL_Pressures2", "RelayControlPress", 1.0),
           front1 = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 1.0),
           front1_base = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", 1.0),
           rear2 = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 2.2);
    double air_closed = all_air_err;
    print_message("relay stuck closed: rear %.1f kPa (no fault %.1f) with control %.1f; front %.1f (%.1f); cleared: "
                  "rear %.1f at 2.2 s; air %.1e (no fault %.1e)\n",
                  rear1, rear1_base, ctrl1, front1, front1_base, rear2, air_closed, base_air);
    assert_true(rear1_base > 400.0 && ctrl1 > 400.0);
    assert_true(rear1 < 5.0);
    assert_true(fabs(front1 - front1_base) < 1.0);
    assert_true(rear2 > 0.9 * sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 2.2));
    assert_true(fabs(air_closed) < 1e-3);

    n_got = replay_all("0.05 s stuck_open relay\n", fr_got, err, sizeof err);
    double rear_open = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 0.19),
           rear_rel = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 3.5),
           rear_rel_base = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 3.5);
    double air_open = all_air_err;
    print_message("relay stuck open: rear %.1f kPa before the pedal, %.1f after the release (no fault %.1f); air "
                  "%.1e\n",
                  rear_open, rear_rel, rear_rel_base, air_open);
    assert_true(sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 0.19) < 1.0);
    assert_true(rear_open > 20.0); /* filling against the exhaust seat, which the law opens: blow-through */
    assert_true(rear_rel > 100.0 && rear_rel_base < 20.0);
    assert_true(fabs(air_open) < 1e-3);

    n_got = replay_all("0.1 s stuck_closed fbv_front\n0.1 s stuck_open fbv_rear\n", fr_got, err, sizeof err);
    double f_front = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 1.0),
           p22 = sig_at(fr_got, n_got, "HIL_Pressures1", "FBVDeliveryPress22", 1.0),
           p21_idle = sig_at(fr_got, n_got, "HIL_Pressures1", "FBVDeliveryPress21", 0.19),
           f_rear = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 1.0);
    print_message("fbv port-22 seat closed: front %.1f, p22 %.1f kPa; port-21 seat open: p21 %.1f kPa before the "
                  "pedal, rear %.1f at 1 s; air %.1e\n",
                  f_front, p22, p21_idle, f_rear, all_air_err);
    assert_true(f_front < 5.0 && p22 < 5.0);
    assert_true(p21_idle > 100.0);
    assert_true(f_rear > 400.0);
    assert_true(fabs(all_air_err) < 1e-3);
}

/* compressor failure at 0.1 s (a vehicle with a governed compressor): the
 * tanks are not recharged after the application; without the fault they
 * are.  The air account holds, and nothing is charged after the failure. */
static void test_compressor_fail(void **state)
{
    (void)state;
    char err[256];
    double saved = par.compressor.enabled;
    par.compressor.enabled = 1;
    n_base = replay_all(NULL, fr_base, err, sizeof err);
    double charged_base = all_m_charged, air_base = all_air_err;
    n_got = replay_all("0.1 s compressor fail\n", fr_got, err, sizeof err);
    double charged_fail = all_m_charged, air_fail = all_air_err;
    int n_ramp = replay_all("0.1 s ramp compressor delivery=1..0.5 over 0.2 s\n", fr_base + 0, err, sizeof err);
    double charged_half = all_m_charged;
    n_base = replay_all(NULL, fr_base, err, sizeof err); /* fr_base again for the comparisons below */
    n_got = replay_all("0.1 s compressor fail\n", fr_got, err, sizeof err);
    char err2[256] = "";
    par.compressor.enabled = 0; /* the vehicle file's default: no compressor */
    static rframe none[MAXF];
    int rc = replay_all("1 s compressor fail\n", none, err2, sizeof err2);
    par.compressor.enabled = saved;
    double tank_end_base = sig_at(fr_base, n_base, "HIL_Pressures2", "TankPressRear", 4.4),
           tank_end = sig_at(fr_got, n_got, "HIL_Pressures2", "TankPressRear", 4.4),
           tank_mid = sig_at(fr_got, n_got, "HIL_Pressures2", "TankPressRear", 2.4);
    print_message(
        "compressor: charged %.2f g (no fault), %.2f g (failed at 0.1 s), %.2f g (delivery 0.5); rear tank at "
        "4.4 s %.1f kPa (no fault %.1f), at 2.4 s %.1f; air %.1e / %.1e\n",
        charged_base * 1e3, charged_fail * 1e3, charged_half * 1e3, tank_end, tank_end_base, tank_mid, air_base,
        air_fail);
    assert_true(n_ramp > 0);
    assert_true(charged_base > 1e-3);  /* the healthy compressor recharged the tanks */
    assert_true(charged_fail < 1e-12); /* nothing after 0.1 s (it had not run before) */
    assert_true(charged_half > 0.3 * charged_base && charged_half < 0.9 * charged_base);
    assert_true(tank_end_base > tank_end + 10.0);
    assert_true(tank_end <= tank_mid + 0.05); /* it only falls (within one bit) */
    assert_true(fabs(air_base) < 1e-3 && fabs(air_fail) < 1e-3);
    assert_int_equal(rc, -1);
    assert_non_null(strstr(err2, "t.scn: compressor: the model has no compressor to fail (valid: the physical mode"));
}

/* the first time at or after t0 at which MSG.SIG reaches `level`, NAN if never */
static double time_to(const rframe *fr, int nf, const char *msg, const char *sig, double t0, double level)
{
    for (int i = 0; i < nf; i++)
        if (fr[i].t >= t0 - 1e-9 && t_is(&fr[i].c, msg) && t_sig(&fr[i].c, msg, sig) >= level)
            return fr[i].t;
    return NAN;
}

/* A blocked and a restricted front delivery line (line_restrict, the valve
 * hook), in both model modes.  Blocked from 0.1 s (before the 80 % pedal at
 * 0.2 s): the front chambers stay empty while the rear brakes as without
 * the fault; blocked at 0.4 s, on the way up: the front chambers go no
 * further than the air shut in with them (the physical mode's line, at
 * most at port 22's pressure) and keep it after the release at 2.5 s (the
 * line is shut both ways).  Restricted to 50 % from 0.1 s: the front takes
 * longer to 90 % of its final pressure and still gets there.  The air
 * account closes in the physical mode (the thesis mode's tanks are held at
 * their pressure: no account). */
static void test_line_restrict(void **state)
{
    (void)state;
    char err[256];
    static const ab_mode modes[2] = {AB_MODE_PHYSICAL, AB_MODE_THESIS};
    for (int mi = 0; mi < 2; mi++) {
        all_mode = modes[mi];
        const char *mn = ab_mode_name(all_mode);
        n_base = replay_all(NULL, fr_base, err, sizeof err);
        assert_true(n_base > 1000);
        double f_end = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", 2.4),
               r_base = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 1.0),
               t90_base = time_to(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", 0.2, 0.9 * f_end) - 0.2;
        /* blocked before the pedal */
        n_got = replay_all("0.1 s block front\n", fr_got, err, sizeof err);
        if (n_got < 0)
            fail_msg("%s", err);
        double f_blk = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 2.0),
               r_blk = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 1.0), air_blk = all_air_err;
        /* blocked on the way up */
        n_got = replay_all("0.4 s block front\n", fr_got, err, sizeof err);
        double f_at = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", 0.4),
               p22_at = sig_at(fr_base, n_base, "HIL_Pressures1", "FBVDeliveryPress22", 0.4),
               f_held = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 2.0),
               f_rel = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 3.5),
               f_rel_base = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", 3.5);
        double f_max = 0.0;
        for (int i = 0; i < n_got; i++)
            if (t_is(&fr_got[i].c, "HIL_Pressures1")) {
                double v = t_sig(&fr_got[i].c, "HIL_Pressures1", "ChamberPressFront");
                f_max = v > f_max ? v : f_max;
            }
        double air_held = all_air_err;
        /* restricted to 30 % */
        n_got = replay_all("0.1 s restrict front open=50%\n", fr_got, err, sizeof err);
        double t90_r = time_to(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 0.2, 0.9 * f_end) - 0.2,
               f_r_end = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 2.4),
               r_r = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 1.0), air_r = all_air_err;
        print_message("%s: blocked at 0.1 s: front %.1f kPa at 2 s, rear %.1f (no fault %.1f); blocked at 0.4 s: "
                      "front %.1f (port 22 %.1f) at the block, %.1f at most, %.1f at 2 s, %.1f after the release (no "
                      "fault %.1f); open 50 %%: front to 90 %% of %.1f in %.1f ms (no fault %.1f ms), %.1f at 2.4 s; "
                      "air %.1e / %.1e / %.1e\n",
                      mn, f_blk, r_blk, r_base, f_at, p22_at, f_max, f_held, f_rel, f_rel_base, f_end, t90_r * 1e3,
                      t90_base * 1e3, f_r_end, air_blk, air_held, air_r);
        assert_true(f_end > 400.0 && r_base > 400.0);
        assert_true(f_blk < 1.0);                       /* nothing reaches the front chambers */
        assert_true(fabs(r_blk - r_base) < 1.0);        /* the rear brakes as without the fault */
        assert_true(f_at > 50.0 && f_at < 0.9 * f_end); /* blocked on the way up */
        /* no further than the air shut in with them: the line's, at most at port 22's pressure (the physical
           mode's line; the thesis mode has none) */
        assert_true(f_max <= (all_mode == AB_MODE_PHYSICAL ? p22_at : f_at) + 1.0);
        assert_true(f_max < 0.9 * f_end);
        assert_true(fabs(f_held - f_rel) < 1.0 && f_rel > 50.0); /* held through the release ... */
        if (all_mode == AB_MODE_PHYSICAL)
            assert_true(f_rel_base < 0.5 * f_rel); /* ... which empties them without the fault (the thesis law
                                                      exhausts nothing) */
        assert_true(t90_r > 1.5 * t90_base);       /* slower (NAN: never got there) */
        assert_true(f_r_end > 0.9 * f_end);
        assert_true(fabs(r_r - r_base) < 1.0);
        if (all_mode == AB_MODE_PHYSICAL)
            assert_true(fabs(air_blk) < 1e-3 && fabs(air_held) < 1e-3 && fabs(air_r) < 1e-3);
    }
    all_mode = AB_MODE_DEFAULT;
}

/* A leak at each valve delivery port (leak_port p22 / p21 / p2) while an
 * 80 % pedal brakes, both modes: the leaking port's circuit loses air
 * (physical mode: its tank falls) while the other circuit brakes as
 * without it; the air account closes with the vented air counted.  The
 * thesis mode has no lines: p22 / p2 leak from the chambers' node, p21 from
 * the relay control node, and its tanks are held at the Boyle pressure (so
 * there is no air account to close, with this leak or the chambers'). */
static void test_leak_port(void **state)
{
    (void)state;
    char err[256];
    static const ab_mode modes[2] = {AB_MODE_PHYSICAL, AB_MODE_THESIS};
    static const char *const text[3] = {"0.1 s leak_port p22 area=2mm2\n", "0.1 s leak_port p21 area=2mm2\n",
                                        "0.1 s leak_port p2 area=2mm2\n"};
    for (int mi = 0; mi < 2; mi++) {
        all_mode = modes[mi];
        const char *mn = ab_mode_name(all_mode);
        n_base = replay_all(NULL, fr_base, err, sizeof err);
        assert_true(n_base > 1000);
        double b_f = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressFront", 2.4),
               b_r = sig_at(fr_base, n_base, "HIL_Pressures1", "ChamberPressRear", 2.4),
               b_22 = sig_at(fr_base, n_base, "HIL_Pressures1", "FBVDeliveryPress22", 2.4),
               b_ctl = sig_at(fr_base, n_base, "HIL_Pressures2", "RelayControlPress", 2.4),
               b_tf = sig_at(fr_base, n_base, "HIL_Pressures2", "TankPressFront", 2.4),
               b_tr = sig_at(fr_base, n_base, "HIL_Pressures2", "TankPressRear", 2.4);
        for (int k = 0; k < 3; k++) {
            n_got = replay_all(text[k], fr_got, err, sizeof err);
            if (n_got < 0)
                fail_msg("%s", err);
            double f = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressFront", 2.4),
                   r = sig_at(fr_got, n_got, "HIL_Pressures1", "ChamberPressRear", 2.4),
                   p22 = sig_at(fr_got, n_got, "HIL_Pressures1", "FBVDeliveryPress22", 2.4),
                   ctl = sig_at(fr_got, n_got, "HIL_Pressures2", "RelayControlPress", 2.4),
                   tf = sig_at(fr_got, n_got, "HIL_Pressures2", "TankPressFront", 2.4),
                   tr = sig_at(fr_got, n_got, "HIL_Pressures2", "TankPressRear", 2.4);
            print_message("%s, %.*s at 2.4 s: front %.1f (no leak %.1f), rear %.1f (%.1f), p22 %.1f (%.1f), control "
                          "%.1f (%.1f), tank front %.1f (%.1f), tank rear %.1f (%.1f) kPa; air %.1e\n",
                          mn, (int)strlen(text[k]) - 1, text[k], f, b_f, r, b_r, p22, b_22, ctl, b_ctl, tf, b_tf, tr,
                          b_tr, all_air_err);
            if (all_mode == AB_MODE_PHYSICAL) /* the thesis mode's tanks are held: no account with any leak */
                assert_true(fabs(all_air_err) < 1e-3);
            bool front = k == 0;
            /* the other circuit as without it */
            if (front)
                assert_true(fabs(r - b_r) < 1.0 && fabs(tr - b_tr) < 1.0);
            else
                assert_true(fabs(f - b_f) < 1.0 && fabs(tf - b_tf) < 1.0);
            if (all_mode == AB_MODE_PHYSICAL) /* the leaking circuit's tank pays for it */
                assert_true(front ? tf < b_tf - 5.0 : tr < b_tr - 5.0);
            else /* the node it leaks from: the chambers (p22, p2) or the relay control (p21), lower by 40 bits at
                    least (the relay, fed at the Boyle pressure, makes good most of a rear leak: 1.6 kPa) */
                assert_true(k == 0 ? f < b_f - 1.0 : k == 1 ? ctl < b_ctl - 1.0 : r < b_r - 1.0);
        }
        if (all_mode == AB_MODE_THESIS) { /* the same account with the chambers' own leak */
            n_got = replay_all("0.1 s leak front area=1mm2\n", fr_got, err, sizeof err);
            print_message("thesis, leak front area=1mm2: air %.1e\n", all_air_err);
        }
    }
    all_mode = AB_MODE_DEFAULT;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_good),
        cmocka_unit_test(test_parse_bad),
        cmocka_unit_test(test_init_checks),
        cmocka_unit_test(test_replay_loss_and_stuck),
        cmocka_unit_test(test_replay_signals_deterministic),
        cmocka_unit_test(test_noise),
        cmocka_unit_test(test_drift),
        cmocka_unit_test(test_signal_values),
        cmocka_unit_test(test_counter_checksum),
        cmocka_unit_test(test_delay),
        cmocka_unit_test(test_init_signal_checks),
        cmocka_unit_test(test_valve_seats),
        cmocka_unit_test(test_compressor_fail),
        cmocka_unit_test(test_line_restrict),
        cmocka_unit_test(test_leak_port),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
