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
static int setup(void **state)
{
    (void)state;
    t_load(NULL, 0);
    t_params(&par);
    int fd = mkstemp(in_path);
    if (fd < 0)
        return -1;
    FILE *f = fdopen(fd, "w");
    canlog_frame lf;
    memset(&lf, 0, sizeof lf);
    strcpy(lf.ifname, "vcan0");
    for (int i = 0; i < 400; i++) {
        double t = i * 0.01;
        double travel = t >= 0.2 && t < 2.5 ? 80.0 : 0.0;
        struct can_frame c = t_pedal(travel, travel * 5.0, (unsigned)i);
        lf.ts_sec = 1700000000 + (uint64_t)(i / 100);
        lf.ts_usec = (uint32_t)((i % 100) * 10000);
        lf.frame.can_id = c.can_id;
        lf.frame.len = c.len;
        memcpy(lf.frame.data, c.data, 8);
        canlog_write(f, &lf);
    }
    fclose(f);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    unlink(in_path);
    t_unload();
    return 0;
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
        {"1 s frobnicate\n", "t.scn:1:5: unknown fault 'frobnicate' (valid: leak, leak_tank, leak_control, loss"},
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
        {"1 s sensor p22 offset=0x10bar\n", "t.scn:1:23: '0x10bar' is not a decimal number"},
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_good),
        cmocka_unit_test(test_parse_bad),
        cmocka_unit_test(test_init_checks),
        cmocka_unit_test(test_replay_loss_and_stuck),
        cmocka_unit_test(test_replay_signals_deterministic),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
