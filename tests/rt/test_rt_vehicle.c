/* test_rt_vehicle — the vehicle layer, XBR/EBS and the ABS plant in the
 * node's cycle (rt/rt_vehicle.c), on a virtual clock over the socketpair test
 * transport, with dbc/airbrake_ecu.dbc + .map: the test plays the ACC ECU and
 * the bench on the other end.  XBR frames are built by dbc/j1939_xbr.c
 * (xbr_encode, J1939-71 checksum), not through the DBC the node decodes with. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "abs_ref.h"
#include "dynamics.h"
#include "j1939_xbr.h"
#include "rt_test.h"

#define P_NS 1000000 /* 1 ms */
#define T0 ((int64_t)5000000000)
#define ACC_SA 0x2Au

static rt_node node;
static struct can_transport loop_end, bench_end;
static ab_params par;
static ab_dyn_params dyn;

static int setup(void **state)
{
    (void)state;
    char err[512];
    if (rt_load_dbc(AB_SRC_DIR "/dbc/airbrake_ecu.dbc", AB_SRC_DIR "/dbc/airbrake_ecu.map", &t_db, &t_map, err,
                    sizeof err) != 0)
        fail_msg("%s", err);
    t_params(&par);
    if (ab_dyn_load(AB_DEFAULT_VEHICLE, &dyn, err, sizeof err) != 0)
        fail_msg("%s", err);
    return 0;
}

static int teardown(void **state) { return t_teardown(state); }

static void start(double kmh, uint32_t xbr_timeout_ms)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.dyn = &dyn;
    cfg.speed_m_s = kmh / 3.6;
    cfg.xbr_timeout_us = xbr_timeout_ms * 1000u;
    t_pair_start(&node, &cfg, &par, &loop_end, &bench_end, T0);
}

static void stop(void) { t_pair_stop(&node, &loop_end, &bench_end); }

static void bench_send(struct can_frame f) { t_send(&bench_end, f); }

static unsigned g_ebi; /* the XBR frames' EBI mode (0: no endurance brake integration) */
static struct can_frame xbr_frame(double demand, unsigned mode, unsigned counter, bool bad_checksum)
{
    uint32_t id = xbr_id(3, XBR_BRAKES_ADDRESS, ACC_SA);
    xbr_msg m = {
        .demand_m_s2 = demand, .ebi_mode = g_ebi, .control_mode = mode, .urgency_pct = 100.0, .counter = counter & 15u};
    struct can_frame f;
    memset(&f, 0, sizeof f);
    assert_int_equal(xbr_encode(&m, id, f.data), XBR_OK);
    if (bad_checksum)
        f.data[7] ^= 0x10;
    f.can_id = id | CAN_EFF_FLAG;
    f.len = 8;
    return f;
}

/* What the bench sees of the node. */
typedef struct fb {
    int ebc1, ebc2, ebc5, wheels, vehicle;
    double v_kmh, a, wheel_kmh[4], front_axle_kmh, slip_max_pct;
    double xbr_state, xbr_mode, ctrl_sa, abs_active;
} fb;

static void drain(fb *s)
{
    struct can_rx_frame rx[64];
    int r;
    static const char *const ws[4] = {"WheelSpeedFL", "WheelSpeedFR", "WheelSpeedRL", "WheelSpeedRR"};
    while ((r = can_transport_recv_batch(&bench_end, rx, 64)) > 0) {
        for (int i = 0; i < r; i++) {
            const struct can_frame *f = &rx[i].frame;
            if (t_is(f, "HIL_Vehicle")) {
                s->vehicle++;
                s->v_kmh = t_sig(f, "HIL_Vehicle", "VehicleSpeed");
                s->a = t_sig(f, "HIL_Vehicle", "VehicleAccel");
                s->slip_max_pct = t_sig(f, "HIL_Vehicle", "SlipMax");
            } else if (t_is(f, "HIL_WheelSpeeds")) {
                s->wheels++;
                for (int w = 0; w < 4; w++)
                    s->wheel_kmh[w] = t_sig(f, "HIL_WheelSpeeds", ws[w]);
            } else if (t_is(f, "EBC5")) {
                s->ebc5++;
                s->xbr_state = t_sig(f, "EBC5", "XBRSystemState");
                s->xbr_mode = t_sig(f, "EBC5", "XBRActiveControlMode");
            } else if (t_is(f, "EBC1")) {
                s->ebc1++;
                s->ctrl_sa = t_sig(f, "EBC1", "SrcAddrCtrlDevBrakeCtrl");
                s->abs_active = t_sig(f, "EBC1", "ABSActive");
            } else if (t_is(f, "EBC2")) {
                s->ebc2++;
                s->front_axle_kmh = t_sig(f, "EBC2", "FrontAxleSpeed");
            }
        }
    }
}

static void cycle(int64_t k, fb *s)
{
    rt_node_cycle(&node, &loop_end, T0 + k * P_NS, T0 + k * P_NS);
    drain(s);
}

/* --speed: standing by default, rolling at the speed given; the layer's
 * outputs reach the bus through the map at their cycle times. */
static void test_speed(void **state)
{
    (void)state;
    fb s = {0};
    start(0.0, 0);
    for (int64_t k = 0; k < 200; k++)
        cycle(k, &s);
    assert_true(s.vehicle >= 3 && s.wheels >= 19 && s.ebc2 >= 2 && s.ebc1 >= 2 && s.ebc5 >= 2);
    assert_true(s.v_kmh == 0.0 && s.wheel_kmh[0] == 0.0);
    stop();

    memset(&s, 0, sizeof s);
    start(80.0, 0);
    for (int64_t k = 0; k < 1000; k++)
        cycle(k, &s);
    /* rolling resistance only: f_r g = ~0.06 m/s^2 (vehicle file) over 1 s is ~0.2 km/h */
    print_message(
        "from 80 km/h, 1 s unbraked: %.3f km/h, a %.3f m/s^2, wheels %.3f %.3f %.3f %.3f km/h, front axle %.3f\n",
        s.v_kmh, s.a, s.wheel_kmh[0], s.wheel_kmh[1], s.wheel_kmh[2], s.wheel_kmh[3], s.front_axle_kmh);
    assert_true(s.v_kmh > 79.0 && s.v_kmh < 80.0);
    assert_true(s.a < 0.0 && s.a > -0.2);
    for (int w = 0; w < 4; w++)
        assert_true(fabs(s.wheel_kmh[w] - s.v_kmh) < 0.1);
    assert_true(fabs(s.front_axle_kmh - s.v_kmh) < 0.1);
    assert_true(s.xbr_mode == RT_XBR_ACTIVE_NONE && s.ctrl_sa == 255.0);
    stop();
}

/* The driver's pedal alone brakes the vehicle through the pneumatics. */
static void test_pedal_stop(void **state)
{
    (void)state;
    fb s = {0};
    start(60.0, 0);
    double amin = 0.0;
    int64_t k = 0;
    for (unsigned c = 0; k < 15000 && !node.veh.dyn.out.stopped; k++) {
        if (k % 10 == 0)
            bench_send(t_pedal(100.0, 0.0, c++));
        cycle(k, &s);
        amin = fmin(amin, node.veh.dyn.out.a_m_s2);
    }
    print_message(
        "60 km/h, full pedal: stopped after %.3f s, %.2f m, strongest deceleration %.2f m/s^2; EBC5 mode %g\n",
        (double)k * 1e-3, node.veh.dyn.out.s_m, -amin, s.xbr_mode);
    assert_true(node.veh.dyn.out.stopped);
    assert_true(amin < -4.0); /* README: serial's MFDD from 60 km/h is 5.5 m/s^2 */
    assert_true(s.xbr_mode == RT_XBR_ACTIVE_DRIVER);
    stop();
}

/* -3 m/s^2 demanded at 20 ms from 80 km/h (maximum mode): the time to reach
 * the band +-0.3 m/s^2 and the largest error after it, until 10 km/h. */
static void xbr_run(double *t_in, double *worst, double *t_01, fb *s)
{
    start(80.0, 0);
    *t_in = NAN;
    *t_01 = NAN;
    *worst = 0.0;
    unsigned c = 0;
    for (int64_t k = 0; k < 20000 && node.veh.dyn.out.v_m_s > 10.0 / 3.6; k++) {
        if (k % 20 == 0)
            bench_send(xbr_frame(-3.0, XBR_MODE_MAXIMUM, c++, false));
        cycle(k, s);
        double e = fabs(node.veh.dyn.out.a_m_s2 + 3.0);
        if (isnan(*t_in) && e <= 0.3)
            *t_in = (double)k * 1e-3;
        if (e > 0.1)
            *t_01 = NAN;
        else if (isnan(*t_01))
            *t_01 = (double)k * 1e-3; /* from when it stays within 0.1 */
        if (!isnan(*t_in))
            *worst = fmax(*worst, e);
    }
}

static void test_xbr_decel(void **state)
{
    (void)state;
    fb s = {0};
    double t_in, worst, t_01;
    xbr_run(&t_in, &worst, &t_01, &s);
    print_message(
        "XBR -3 m/s^2 from 80 km/h: within +-0.3 m/s^2 after %.3f s (first XBR frame at 0) and stays (largest "
        "error from then %.3f m/s^2 until 10 km/h), within +-0.1 from %.3f s; EBC5 mode %g state %g, EBC1 "
        "controller SA %g, bus accel %.3f\n",
        t_in, worst, t_01, s.xbr_mode, s.xbr_state, s.ctrl_sa, s.a);
    assert_false(isnan(t_in));
    assert_true(t_in < 1.0); /* README: the time stated */
    assert_true(worst <= 0.3);
    assert_true(s.xbr_mode == RT_XBR_ACTIVE_MAXIMUM && s.xbr_state == RT_XBR_STATE_ANY);
    assert_true(s.ctrl_sa == (double)ACC_SA);
    assert_true(fabs(s.a + 3.0) <= 0.3); /* the bus says so too (HIL_Vehicle, 1 mm/s^2 per bit) */
    assert_true(node.stats.rx_checksum_errors == 0 && node.stats.counter_errors == 0);
    stop();
}

/* The EBS modulators' air comes out of the tanks (ab_input.w_draw_kg_s): over
 * an XBR stop without the pedal the tanks lose what the modulators took, the
 * core's air account closes with it (m_air + m_exhausted - m_charged), and so
 * does the modulators' own (drawn - vented = the air they hold now). */
static void test_xbr_air(void **state)
{
    (void)state;
    fb s = {0};
    ab_output o0, o1;
    start(80.0, 0);
    ab_model_output(&node.model, &o0);
    stop();
    double t_in, worst, t_01;
    xbr_run(&t_in, &worst, &t_01, &s);
    ab_model_output(&node.model, &o1);
    const rt_vehicle *v = &node.veh;
    const ab_params *mp = &node.model.par;
    double rt = node.model.gas.rt;
    double tank = ((o1.p_tank_front_pa - o0.p_tank_front_pa) * mp->tank_volume_front_m3 +
                   (o1.p_tank_rear_pa - o0.p_tank_rear_pa) * mp->tank_volume_rear_m3) /
                  rt;
    double held = 0.0;
    const ab_chamber_params *ch[2] = {&mp->front, &mp->rear};
    for (int a = 0; a < 2; a++)
        held += v->p_mod[a] * ch[a]->count * ch[a]->volume_max_m3 / rt;
    double bal0 = o0.m_air_kg + o0.m_exhausted_kg - o0.m_charged_kg,
           bal1 = o1.m_air_kg + o1.m_exhausted_kg - o1.m_charged_kg;
    print_message(
        "XBR stop from 80 km/h: the modulators drew %.4f g (the wheels' beyond them %.2e g; %.4f g out of the "
        "tanks, %.2e g pending), vented %.4f g, hold %.4f g; the tanks lost %.4f g; core account %.3e g off\n",
        1e3 * v->m_drawn_kg, 1e3 * v->m_abs_drawn_kg, 1e3 * v->m_tank_kg,
        1e3 * (v->m_draw_pending_kg[0] + v->m_draw_pending_kg[1]), 1e3 * v->m_vented_kg, 1e3 * held, -1e3 * tank,
        1e3 * (bal1 - bal0));
    assert_true(v->m_drawn_kg > 1e-3); /* grams: two axles' chambers at a few bar */
    assert_true(fabs(v->m_drawn_kg + v->m_abs_drawn_kg - v->m_tank_kg - v->m_draw_pending_kg[0] -
                     v->m_draw_pending_kg[1]) < 1e-12);
    /* the wheel modulators (on with this database) take their air from the EBS's nodes */
    assert_true(v->m_abs_drawn_kg < 1e-3 * v->m_drawn_kg);
    assert_true(fabs(-tank - v->m_tank_kg) < 1e-3 * v->m_tank_kg); /* no pedal: only the EBS takes air */
    assert_true(fabs(bal1 - bal0) < 1e-6 * o0.m_air_kg);
    assert_true(fabs(v->m_drawn_kg - v->m_vented_kg - held) < 1e-9 * v->m_drawn_kg);
    stop();
}

/* EBI mode (J1939-71 SPN 2914) "only endurance brakes allowed": this brake system has
 * none, so it does not take XBR control (no braking, EBC5 active mode 0); "endurance
 * brake integration allowed" is taken (the foundation brakes are all it has). */
static void test_xbr_ebi_mode(void **state)
{
    (void)state;
    for (unsigned ebi = XBR_EBI_ENDURANCE_ONLY; ebi <= XBR_EBI_ALLOWED; ebi++) {
        fb s = {0};
        g_ebi = ebi;
        start(80.0, 0);
        unsigned c = 0;
        double a_min = 0.0;
        for (int64_t k = 0; k < 1000; k++) {
            if (k % 20 == 0)
                bench_send(xbr_frame(-3.0, XBR_MODE_MAXIMUM, c++, false));
            cycle(k, &s);
            a_min = fmin(a_min, node.veh.dyn.out.a_m_s2);
        }
        print_message(
            "XBR -3 m/s^2, EBI mode %u: executed %d, strongest deceleration %.3f m/s^2, EBC5 mode %g state %g\n", ebi,
            node.veh.xbr_active, -a_min, s.xbr_mode, s.xbr_state);
        if (ebi == XBR_EBI_ENDURANCE_ONLY) {
            assert_false(node.veh.xbr_active);
            assert_true(a_min > -0.3); /* rolling resistance only */
            assert_true(s.xbr_mode == RT_XBR_ACTIVE_NONE && s.xbr_state == RT_XBR_STATE_ANY);
        } else {
            assert_true(node.veh.xbr_active);
            assert_true(a_min < -2.7);
            assert_true(s.xbr_mode == RT_XBR_ACTIVE_MAXIMUM);
        }
        assert_int_equal(node.stats.rx_checksum_errors, 0);
        stop();
    }
    g_ebi = 0;
}

/* After 2 s of XBR control: bad checksums (3 in a row disqualify the sender)
 * or silence (the timeout) release it; EBC5 says so and the brakes release. */
static void release_run(bool bad_checksum, uint32_t timeout_ms, double *t_release, fb *s)
{
    start(80.0, timeout_ms);
    unsigned c = 0;
    *t_release = NAN;
    const int64_t k_fault = 2000;
    for (int64_t k = 0; k < 4000; k++) {
        if (k % 20 == 0 && (k < k_fault || bad_checksum))
            bench_send(xbr_frame(-3.0, XBR_MODE_MAXIMUM, c++, k >= k_fault));
        cycle(k, s);
        if (k == k_fault - 1) {
            assert_true(node.veh.xbr_active);
            assert_true(s->xbr_mode == RT_XBR_ACTIVE_MAXIMUM);
        }
        if (k >= k_fault && isnan(*t_release) && !node.veh.xbr_active)
            *t_release = (double)(k - k_fault) * 1e-3;
    }
}

static void test_xbr_bad_checksum_releases(void **state)
{
    (void)state;
    fb s = {0};
    double t;
    release_run(true, 0, &t, &s);
    print_message(
        "bad XBR checksums from 2 s: XBR released %.3f s later; EBC5 state %g mode %g; a %.3f m/s^2 after 2 s; "
        "%llu checksum errors\n",
        t, s.xbr_state, s.xbr_mode, node.veh.dyn.out.a_m_s2, (unsigned long long)node.stats.rx_checksum_errors);
    /* the 3rd bad frame (40 ms after the first) disqualifies the sender */
    assert_true(t >= 0.039 && t <= 0.042);
    assert_true(s.xbr_state == RT_XBR_STATE_NONE && s.xbr_mode == RT_XBR_ACTIVE_NONE);
    assert_true(node.stats.rx_checksum_errors >= 90);
    assert_true(node.veh.dyn.out.a_m_s2 > -0.3); /* the brakes released */
    stop();
}

static void test_xbr_timeout_releases(void **state)
{
    (void)state;
    fb s = {0};
    double t;
    release_run(false, 0, &t, &s); /* default: 3 cycle times of 20 ms after the last frame (at 1.98 s) */
    print_message("XBR silent from 2 s: released %.3f s later (default timeout); EBC5 state %g mode %g\n", t,
                  s.xbr_state, s.xbr_mode);
    assert_true(t >= 0.040 && t <= 0.042);
    assert_true(s.xbr_state == RT_XBR_STATE_ANY && s.xbr_mode == RT_XBR_ACTIVE_NONE);
    assert_true(node.veh.dyn.out.a_m_s2 > -0.3);
    stop();
    memset(&s, 0, sizeof s);
    release_run(false, 250, &t, &s); /* --xbr-timeout-ms 250 */
    print_message("... with a 250 ms timeout: released %.3f s later\n", t);
    assert_true(t >= 0.229 && t <= 0.232);
    stop();
}

/* The default bus load of this database, by hand: every frame is 8 bytes
 * extended, 160 bits worst case (Davis); frames per second: PedalCmd 100,
 * XBR 50, AbsCmd 100, EBC1 + EBC2 + EBC5 30, WheelSpeeds 100, Vehicle 20,
 * Status 50 = 450.  The budget is dbc/airbrake.dbc's: 30 % at 250 and 500 kbit/s. */
static void test_bus_load(void **state)
{
    (void)state;
    double l250 = dbc_bus_load(t_db, 250000.0, DBC_BITS_DAVIS, NULL),
           l500 = dbc_bus_load(t_db, 500000.0, DBC_BITS_DAVIS, NULL);
    print_message("airbrake_ecu.dbc bus load: %.2f %% at 250 kbit/s, %.2f %% at 500 kbit/s\n", 100 * l250, 100 * l500);
    assert_true(fabs(l250 - 450.0 * 160.0 / 250000.0) < 1e-12);
    assert_true(l250 < 0.30 && l500 < 0.30);
}

/* replay on a virtual clock of a generated log: XBR -3 m/s^2 at 20 ms from
 * 80 km/h for 3 s, then one second of frames with a wrong checksum.  What the
 * node sent, read back from its output log through the DBC. */
static void test_replay_xbr(void **state)
{
    (void)state;
    const char *in = "/tmp/test_rt_vehicle_xbr_in.log", *out = "/tmp/test_rt_vehicle_xbr_out.log";
    FILE *f = fopen(in, "w");
    assert_non_null(f);
    for (int i = 0; i < 200; i++) {
        struct can_frame x = xbr_frame(-3.0, XBR_MODE_MAXIMUM, (unsigned)i, i >= 150);
        fprintf(f, "(%d.%06d) vcan0 %08X#", 1000 + i / 50, (i % 50) * 20000, x.can_id & CAN_EFF_MASK);
        for (int b = 0; b < 8; b++)
            fprintf(f, "%02X", x.data[b]);
        fprintf(f, "\n");
    }
    assert_int_equal(fclose(f), 0);
    start(80.0, 0);
    rt_node_set_t0(&node, 0);
    FILE *o = fopen(out, "w");
    assert_non_null(o);
    rt_replay_opts ro;
    rt_replay_opts_defaults(&ro);
    ro.tail_us = 500000;
    rt_replay_result res;
    char err[256];
    if (rt_replay(&node, in, o, &ro, &res, err, sizeof err) != 0)
        fail_msg("%s", err);
    assert_int_equal(fclose(o), 0);
    stop();
    f = fopen(out, "r");
    assert_non_null(f);
    char line[256];
    double t_in = NAN, worst = 0.0, t0 = 1000.0, a_end = NAN, t_rel = NAN;
    int n_veh = 0, state_end = -1, mode_end = -1, mode_mid = -1;
    while (fgets(line, sizeof line, f)) {
        double ts;
        char ifn[32], hex[32];
        unsigned id;
        if (sscanf(line, "(%lf) %31s %x#%31s", &ts, ifn, &id, hex) != 4)
            continue;
        struct can_frame fr = {.can_id = id | CAN_EFF_FLAG, .len = 8};
        for (int b = 0; b < 8; b++)
            sscanf(hex + 2 * b, "%2hhx", &fr.data[b]);
        double t = ts - t0;
        if (t_is(&fr, "HIL_Vehicle") && t < 3.0) {
            n_veh++;
            double e = fabs(t_sig(&fr, "HIL_Vehicle", "VehicleAccel") + 3.0);
            if (isnan(t_in) && e <= 0.3)
                t_in = t;
            if (!isnan(t_in))
                worst = fmax(worst, e);
        } else if (t_is(&fr, "HIL_Vehicle")) {
            a_end = t_sig(&fr, "HIL_Vehicle", "VehicleAccel");
        } else if (t_is(&fr, "EBC5")) {
            int st = (int)t_sig(&fr, "EBC5", "XBRSystemState"), md = (int)t_sig(&fr, "EBC5", "XBRActiveControlMode");
            if (t > 1.0 && t < 3.0)
                mode_mid = md;
            if (t > 3.0 && isnan(t_rel) && md == RT_XBR_ACTIVE_NONE && st == RT_XBR_STATE_NONE)
                t_rel = t - 3.0;
            state_end = st;
            mode_end = md;
        }
    }
    fclose(f);
    print_message("replay: %llu frames in, %llu out; HIL_Vehicle (50 ms) within +-0.3 m/s^2 of -3 from %.3f s, largest "
                  "error then %.3f until 3 s; bad checksums from 3 s: EBC5 says released (state 2, mode 0) in the "
                  "frame %.3f s later; acceleration at the end %.3f m/s^2\n",
                  (unsigned long long)res.frames_in, (unsigned long long)res.frames_out, t_in, worst, t_rel, a_end);
    assert_int_equal(res.frames_in, 200);
    assert_true(n_veh >= 59);
    assert_true(t_in <= 0.2 && worst <= 0.3);
    assert_int_equal(mode_mid, RT_XBR_ACTIVE_MAXIMUM);
    assert_true(t_rel >= 0.04 &&
                t_rel <= 0.141); /* disqualified at the 3rd bad frame (40 ms), next EBC5 <= 100 ms later */
    assert_true(state_end == RT_XBR_STATE_NONE && mode_end == RT_XBR_ACTIVE_NONE);
    assert_true(a_end > -0.3);
}

/* The ABS plant on the bus: full pedal from v0 on mu = 0.2; the ABS ECU
 * (bench/abs_ref.h, the reference client) sees only the wheel speeds of
 * HIL_WheelSpeeds and answers each with HIL_AbsCmd; without it, nobody sends
 * HIL_AbsCmd (the solenoids stay off).  Slip and locks are judged above
 * 10 km/h; slip_late after the first cycle (1 s) and above 20 km/h (at lower
 * speeds the same latency is a larger slip: 1 km/h is 0.08 at 12 km/h). */
typedef struct abs_result {
    double dist_m, t_s, slip_max, slip_late;
    double p_tank_pa[2]; /* the supply tanks at the stop (gauge; front, rear) */
    int locked;
} abs_result;

/* The air of a run (abs_air, when g_air is set): the node's model and layer at the
 * start (0) and at the stop (1). */
typedef struct abs_air {
    ab_output o[2];
    double core[2][2], wheels[2][2]; /* [start/stop][axle]: the core's chamber air, the wheels' */
    double tank[2];                  /* the supply tanks' air */
} abs_air;
static abs_air *g_air;

static void air_of(abs_air *x, int i)
{
    const ab_params *mp = &node.model.par;
    ab_model_output(&node.model, &x->o[i]);
    for (int a = 0; a < 2; a++) {
        x->core[i][a] = ab_model_chamber_air_kg(&node.model, a);
        x->wheels[i][a] = ab_dyn_modulator_air_kg(&node.veh.dyn, a);
    }
    x->tank[i] = ((x->o[i].p_tank_front_pa + mp->atm_pa) * mp->tank_volume_front_m3 +
                  (x->o[i].p_tank_rear_pa + mp->atm_pa) * mp->tank_volume_rear_m3) /
                 node.model.gas.rt;
}

/* the ABS ECU's commands go out this many ms after the wheel-speed frame */
static int g_cmd_delay_ms;
/* the bench's road (bench/profiles/snow_mu02.ini: the snow curve rescaled to 0.2)
 * instead of the default vehicle's dry curve rescaled to 0.2 */
static bool g_snow;
/* the bench's timing: each wheel-speed frame's command reaches the node 0.5 ms +
 * U(0, g_jitter_ms) after the frame's tick (the node's wake-up latency, the bus, the ECU;
 * seed g_seed), and the node takes it at the next tick; the ECU's step is from those
 * receive times, through abs_ref_sample_dt as abs-ecu does */
static double g_jitter_ms;
static uint32_t g_seed;
/* the vehicle's compressor ([compressor] enabled): a driving truck's runs, its
 * governor charging the tanks from cut-in (where they start) to cut-out */
static bool g_compressor;
/* HIL_AbsCmd with these commands and the next counter value */
static struct can_frame abs_frame(const unsigned sol[AB_N_WHEELS], unsigned *c_abs)
{
    static const char *const cs[4] = {"AbsCmd_FL", "AbsCmd_FR", "AbsCmd_RL", "AbsCmd_RR"};
    const dbc_message *am = t_msg("HIL_AbsCmd");
    struct can_frame a = t_frame_of(am);
    for (int w = 0; w < 4; w++)
        dbc_signal_encode(dbc_find_signal(am, cs[w]), (double)sol[w], a.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(am, "AbsCmd_Counter"), (double)((*c_abs)++ & 15u), a.data, 8, NULL);
    unsigned sum = 0;
    for (int b = 0; b < 7; b++)
        sum += a.data[b];
    a.data[7] = (uint8_t)sum;
    return a;
}

/* the commands waiting for their tick, in the order the ECU sent them (a frame is not
 * taken before the one sent ahead of it) */
static void queue_cmd(struct can_frame q[64], int64_t qk[64], int *qn, struct can_frame f, int64_t tick)
{
    assert_true(*qn < 64);
    if (*qn > 0 && qk[*qn - 1] > tick)
        tick = qk[*qn - 1];
    q[*qn] = f;
    qk[(*qn)++] = tick;
}

/* the ECU's frames of a run: in answer to a wheel-speed sample, on its own clock (a pulse's end) */
static unsigned long g_frames_sample, g_frames_timer;

/* The tick that takes a command the ECU's clock sends at t_s: late by the command delay and,
 * with the bench's timing, by U(0, g_jitter_ms) (its timer's wake-up, the bus) */
static int64_t timer_tick(double t_s, uint32_t *rng)
{
    if (!isfinite(t_s))
        return INT64_MAX;
    double e = 0.0;
    if (g_jitter_ms > 0.0) {
        *rng = *rng * 1664525u + 1013904223u;
        e = g_jitter_ms * (double)(*rng >> 8) / 16777216.0;
    }
    return (int64_t)ceil(1e3 * t_s + e + (double)g_cmd_delay_ms - 1e-9);
}

/* The ECU's commands on its own clock up to t_s: each change (a pulse's end) goes out at
 * its time, taken by the node at timer_tick */
static void timer_due(abs_ref_timer *tim, double *t_next, double t_s, struct can_frame q[64], int64_t qk[64], int *qn,
                      unsigned *c_abs, uint32_t *rng, unsigned last[AB_N_WHEELS])
{
    while (*t_next <= t_s) {
        unsigned sol[AB_N_WHEELS];
        double t = *t_next;
        *t_next = abs_ref_timer_at(tim, t, sol);
        queue_cmd(q, qk, qn, abs_frame(sol, c_abs), timer_tick(t, rng));
        memcpy(last, sol, sizeof sol);
        g_frames_timer++;
    }
}

static void abs_run(bool with_abs, double kmh, double dt_ecu, abs_result *res)
{
    struct can_frame q[64]; /* commands waiting for their time (g_cmd_delay_ms) */
    int64_t qk[64];
    int qn = 0;
    static ab_dyn_params saved;
    saved = dyn;
    dyn.mu_peak = 0.2;
    if (g_snow)
        dyn.surface_left = dyn.surface_right = AB_SURF_SNOW;
    double compressor = par.compressor.enabled;
    par.compressor.enabled = g_compressor ? 1.0 : 0.0;
    start(kmh, 0);
    dyn = saved;
    par.compressor.enabled = compressor;
    if (g_air)
        air_of(g_air, 0);
    abs_ref ecu;
    abs_ref_init(&ecu);
    abs_ref_timer tim;
    memset(&tim, 0, sizeof tim);
    double t_next = INFINITY;                  /* the ECU's clock (s): its next command change between samples */
    unsigned last[AB_N_WHEELS] = {0, 0, 0, 0}; /* the commands sent last */
    unsigned long timer_seen = 0;              /* g_frames_timer at the last sample */
    unsigned c_ped = 0, c_abs = 0;
    uint32_t rng = 12345u + g_seed; /* the jitter's: an LCG (Numerical Recipes' constants) */
    uint32_t rng_t = 54321u + g_seed; /* the ECU's timer's */
    double t_rx_prev = -1.0;
    memset(res, 0, sizeof *res);
    g_frames_sample = g_frames_timer = 0;
    int64_t k = 0;
    for (; k < 40000 && !node.veh.dyn.out.stopped; k++) {
        if (k % 10 == 0)
            bench_send(t_pedal(100.0, 0.0, c_ped++));
        /* the ECU's own clock: a pulse that ended since the last tick goes out (late by the
         * command delay and its timer's wake-up, timer_tick) */
        timer_due(&tim, &t_next, 1e-3 * (double)k, q, qk, &qn, &c_abs, &rng_t, last);
        while (qn > 0 && qk[0] <= k) {
            bench_send(q[0]);
            memmove(q, q + 1, (size_t)(qn - 1) * sizeof q[0]);
            memmove(qk, qk + 1, (size_t)(qn - 1) * sizeof qk[0]);
            qn--;
        }
        rt_node_cycle(&node, &loop_end, T0 + k * P_NS, T0 + k * P_NS);
        struct can_rx_frame rx[64];
        int r;
        while ((r = can_transport_recv_batch(&bench_end, rx, 64)) > 0) {
            for (int i = 0; i < r; i++) {
                if (!with_abs || !t_is(&rx[i].frame, "HIL_WheelSpeeds"))
                    continue;
                static const char *const ws[4] = {"WheelSpeedFL", "WheelSpeedFR", "WheelSpeedRL", "WheelSpeedRR"};
                ab_dyn_output seen;
                memset(&seen, 0, sizeof seen);
                for (int w = 0; w < 4; w++)
                    seen.w[w].speed_m_s = t_sig(&rx[i].frame, "HIL_WheelSpeeds", ws[w]) / 3.6;
                unsigned sol[AB_N_WHEELS];
                double dt = dt_ecu, t_rx = (double)k + 0.5; /* ms */
                if (g_jitter_ms > 0.0) {
                    rng = rng * 1664525u + 1013904223u;
                    t_rx = (double)k + 0.5 + g_jitter_ms * (double)(rng >> 8) / 16777216.0;
                    if (t_rx_prev >= 0.0)
                        dt = abs_ref_sample_dt(1e-3 * (t_rx - t_rx_prev), dt_ecu);
                    t_rx_prev = t_rx;
                }
                timer_due(&tim, &t_next, 1e-3 * t_rx, q, qk, &qn, &c_abs, &rng_t, last); /* before the sample */
                abs_ref_step(&ecu, &seen, dt, sol);
                abs_ref_timer_sample(&tim, &ecu, sol, 1e-3 * t_rx);
                t_next = abs_ref_timer_at(&tim, 1e-3 * t_rx, sol);
                /* HIL_AbsCmd on change, else once per sample when no frame went out since the
                 * last one (abs-ecu's rule); taken at the first tick after t_rx (+ the delay) */
                if (g_frames_timer == timer_seen || memcmp(sol, last, sizeof last) != 0) {
                    queue_cmd(q, qk, &qn, abs_frame(sol, &c_abs), (int64_t)ceil(t_rx + (double)g_cmd_delay_ms - 1e-9));
                    g_frames_sample++;
                }
                timer_seen = g_frames_timer;
                memcpy(last, sol, sizeof last);
            }
        }
        const ab_dyn_output *y = &node.veh.dyn.out;
        if (y->v_m_s > 10.0 / 3.6)
            for (int w = 0; w < 4; w++) {
                res->slip_max = fmax(res->slip_max, y->w[w].slip);
                if (k >= 1000 && y->v_m_s > 20.0 / 3.6)
                    res->slip_late = fmax(res->slip_late, y->w[w].slip);
                res->locked |= y->w[w].locked << w;
            }
    }
    res->dist_m = node.veh.dyn.out.s_m;
    res->t_s = (double)k * 1e-3;
    ab_output o;
    ab_model_output(&node.model, &o);
    res->p_tank_pa[0] = o.p_tank_front_pa;
    res->p_tank_pa[1] = o.p_tank_rear_pa;
    assert_true(node.veh.dyn.out.stopped);
    assert_int_equal(node.stats.rx_checksum_errors + node.stats.counter_errors, 0);
    if (g_air)
        air_of(g_air, 1);
    stop();
}

/* dst = src with the first `from` replaced by `to` */
static void replace_once(char *dst, size_t n, const char *src, const char *from, const char *to)
{
    const char *p = strstr(src, from);
    assert_non_null(p);
    snprintf(dst, n, "%.*s%s%s", (int)(p - src), src, to, p + strlen(from));
}

/* The database with HIL_AbsCmd and HIL_WheelSpeeds every `ms` (the shipped one: 10 ms). */
static void load_ecu_rate(int ms)
{
    t_unload();
    FILE *f = fopen(AB_SRC_DIR "/dbc/airbrake_ecu.dbc", "rb");
    assert_non_null(f);
    static char text[32768], tmp[32768];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    char to[64];
    snprintf(to, sizeof to, "BO_ 2365526521 %d;", ms);
    replace_once(tmp, sizeof tmp, text, "BO_ 2365526521 10;", to);
    snprintf(to, sizeof to, "BO_ 2365530891 %d;", ms);
    replace_once(text, sizeof text, tmp, "BO_ 2365530891 10;", to);
    dbc_error e;
    t_db = dbc_parse_string(text, strlen(text), "airbrake_ecu.dbc (test rates)", &e);
    if (t_db == NULL)
        fail_msg("%s", e.text);
    t_map = dbc_map_parse_file(AB_SRC_DIR "/dbc/airbrake_ecu.map", t_db, rt_input_quantities, RT_IN_COUNT,
                               rt_output_quantities, RT_OUT_COUNT, &e);
    if (t_map == NULL)
        fail_msg("%s", e.text);
}

static void print_abs(const char *what, const abs_result *r)
{
    print_message("  %-34s %6.1f m in %5.2f s, locked above 10 km/h 0x%x, largest slip %.2f, after 1 s above 20 km/h "
                  "%.2f, tanks %.2f / %.2f bar\n",
                  what, r->dist_m, r->t_s, (unsigned)r->locked, r->slip_max, r->slip_late, 1e-5 * r->p_tank_pa[0],
                  1e-5 * r->p_tank_pa[1]);
}

/* The runs' count of the slip after 1 s above 20 km/h below the bench's 0.3 (bench/check.py),
 * [0] without the compressor, [1] with it (the asserted runs) */
typedef struct abs_tally {
    int n, within[2];
} abs_tally;

/* One case of the ABS loop over nseq timing sequences (jitter_ms > 0; else one run), each
 * run with the vehicle's compressor (a driving truck) and without it (the R13 Annex 6 tanks
 * alone): prints both side by side (the stop, the slip after 1 s above 20 km/h, the tanks at
 * the stop, the ECU's command rate) and asserts in every run no wheel lock above 10 km/h, a
 * stop under stop_ratio of the locked one (`locked`), the slip below ABS_SLIP (one bound for
 * every run), and the bus load with the ECU's measured command rate within the database's
 * 30 %.  The wheel modulators take their air from the tanks, more than the compressor's
 * 5 g/s, so the tanks fall either way (README). */
#define ABS_SLIP 0.3 /* the bench's bound (bench/check.py) */
/* every ABS run's stop against the locked one: one bound for all (measured
 * 0.81-0.84, the run with commands 10 ms late 0.886: README) */
#define ABS_STOP 0.90

/* The database's bus load at 250 kbit/s with HIL_AbsCmd at `rate` frames per second instead
 * of its cycle time's (the ECU sends on change: test_bus_load counts the cycle) */
static double abs_bus_load(double rate)
{
    const dbc_message *m = t_msg("HIL_AbsCmd");
    return dbc_bus_load(t_db, 250000.0, DBC_BITS_DAVIS, NULL) +
           (rate - 1000.0 / m->cycle_time_ms) * dbc_frame_bits(m->extended, m->dlc_bytes, DBC_BITS_DAVIS) / 250000.0;
}
static void abs_case(const char *what, bool snow, double kmh, int delay_ms, double jitter_ms, int nseq,
                     const abs_result *locked, double stop_ratio, abs_tally *t)
{
    int within[2] = {0, 0};
    double worst[2] = {0.0, 0.0};
    g_snow = snow;
    g_cmd_delay_ms = delay_ms;
    g_jitter_ms = jitter_ms;
    if (jitter_ms <= 0.0)
        nseq = 1;
    for (int i = 0; i < nseq; i++) {
        abs_result r[2];
        double rate[2];
        unsigned long timer[2];
        g_seed = (uint32_t)i;
        for (int c = 0; c < 2; c++) {
            g_compressor = c == 1;
            abs_run(true, kmh, 0.010, &r[c]);
            rate[c] = (double)(g_frames_sample + g_frames_timer) / r[c].t_s;
            timer[c] = g_frames_timer;
            assert_int_equal(r[c].locked, 0);
            assert_true(r[c].dist_m < stop_ratio * locked->dist_m);
            assert_true(abs_bus_load(rate[c]) < 0.30);
            within[c] += r[c].slip_late < 0.3;
            worst[c] = fmax(worst[c], r[c].slip_late);
        }
        g_compressor = false;
        print_message(
            "  %-26s run %2d  compressor off: %5.1f m, slip %.3f (peak %.2f), tanks %.2f / %.2f bar, %.1f cmd/s "
            "(%lu timed)  |  on: %5.1f m, slip %.3f (peak %.2f), tanks %.2f / %.2f bar, %.1f cmd/s (%lu timed)\n",
            what, i, r[0].dist_m, r[0].slip_late, r[0].slip_max, 1e-5 * r[0].p_tank_pa[0], 1e-5 * r[0].p_tank_pa[1],
            rate[0], timer[0], r[1].dist_m, r[1].slip_late, r[1].slip_max, 1e-5 * r[1].p_tank_pa[0],
            1e-5 * r[1].p_tank_pa[1], rate[1], timer[1]);
        assert_true(r[0].slip_late < ABS_SLIP && r[1].slip_late < ABS_SLIP);
    }
    g_snow = false;
    g_cmd_delay_ms = 0;
    g_jitter_ms = 0.0;
    g_seed = 0;
    print_message("  -> slip after 1 s above 20 km/h < 0.3 in %d of %d without the compressor (worst %.3f), %d of %d "
                  "with it (worst %.3f; asserted < %.2f)\n",
                  within[0], nseq, worst[0], within[1], nseq, worst[1], ABS_SLIP);
    t->n += nseq;
    t->within[0] += within[0];
    t->within[1] += within[1];
}

static void test_abs_plant(void **state)
{
    (void)state;
    abs_result r0[2], rs0, r5, r2;
    abs_tally t = {0, {0, 0}};
    for (int i = 0; i < 2; i++) {
        double kmh = i ? 80.0 : 60.0;
        g_compressor = true; /* the locked stops too */
        abs_run(false, kmh, 0.010, &r0[i]);
        print_message("mu = 0.2 (the default vehicle's dry curve rescaled), full pedal from %.0f km/h:\n", kmh);
        print_abs("without ABS (compressor on)", &r0[i]);
        assert_true(r0[i].locked != 0 && r0[i].slip_max > 0.99);
        abs_case("ABS ECU, 10 ms (shipped)", false, kmh, 0, 0.0, 1, &r0[i], ABS_STOP, &t);
    }
    enum { NSEQ = 10 };
    /* the bench's timing (below) on this road: the slip after 1 s reached 0.45 with the
     * client's re-apply in 16 ms steps only, without the refill pulse (README) */
    print_message("from 60 km/h with the bench's timing (below):\n");
    abs_case("+ the bench's timing", false, 60.0, 0, 2.0, NSEQ, &r0[0], ABS_STOP, &t);
    print_message("from 60 km/h, commands 10 ms late:\n");
    abs_case("10 ms + 10 ms cmd delay", false, 60.0, 10, 0.0, 1, &r0[0], ABS_STOP, &t);
    g_snow = true;
    g_compressor = true;
    abs_run(false, 60.0, 0.010, &rs0);
    g_snow = false;
    print_message("the bench's road (snow curve, peak 0.2) from 60 km/h:\n");
    print_abs("without ABS (compressor on)", &rs0);
    assert_true(rs0.locked != 0 && rs0.slip_max > 0.99);
    abs_case("ABS ECU, 10 ms", true, 60.0, 0, 0.0, 1, &rs0, ABS_STOP, &t);
    /* the bench's timing (commands 0.5-2.5 ms after their tick; the quiet bench run's record:
     * 0.9 ms p50 / 2.2 ms p99 after the frame, which leaves ~0.4 ms after its tick), NSEQ
     * sequences.  On this road (the snow curve peaks at slip 0.06 and stays flat beyond) a
     * re-apply pulse's step (16 ms: 4/5 of a 20 ms pulse's ~1.4 bar, half the lock pressure) can take a held wheel
     * past the peak, and it runs away until the dump acts (10 ms sample + 15 ms solenoid) */
    abs_case("+ the bench's timing", true, 60.0, 0, 2.0, NSEQ, &rs0, ABS_STOP, &t);
    print_message("the slip after 1 s above 20 km/h < 0.3 in %d of these %d runs without the compressor, %d with it\n",
                  t.within[0], t.n, t.within[1]);
    g_compressor = true;
    load_ecu_rate(5);
    abs_run(true, 60.0, 0.005, &r5);
    load_ecu_rate(2);
    abs_run(true, 60.0, 0.002, &r2);
    g_compressor = false;
    print_message("from 60 km/h with faster loops (compressor on):\n");
    print_abs("wheel speeds and commands 5 ms", &r5);
    print_abs("wheel speeds and commands 2 ms", &r2);
    assert_int_equal(r5.locked | r2.locked, 0);
    assert_true(r5.slip_late < ABS_SLIP && r2.slip_late < ABS_SLIP);
    t_unload();
    char err[512];
    if (rt_load_dbc(AB_SRC_DIR "/dbc/airbrake_ecu.dbc", AB_SRC_DIR "/dbc/airbrake_ecu.map", &t_db, &t_map, err,
                    sizeof err) != 0)
        fail_msg("%s", err);
}

/* The ABS wheel modulators' air comes out of the tanks (ab_dyn_modulator_draw,
 * dynamics.h): over an ABS stop on mu = 0.2 the modulators' own account closes
 * (inlets - dumps = the wheels' air), what they drew left the tanks (through
 * ab_input.w_draw_kg_s), the core's account closes with it, and the tanks lost
 * what the lines and the wheels' chambers took and the dumps (and a little the
 * valves) exhausted; no compressor. */
static void test_abs_air(void **state)
{
    (void)state;
    abs_result r;
    abs_air x;
    memset(&x, 0, sizeof x); /* abs_run fills it */
    g_air = &x;
    abs_run(true, 60.0, 0.010, &r);
    g_air = NULL;
    const rt_vehicle *v = &node.veh;
    const ab_dyn *d = &v->dyn;
    double in = 0.0, dump = 0.0, drawn = 0.0, wheels = 0.0, core = 0.0, resid = 0.0;
    for (int a = 0; a < 2; a++) {
        in += d->mod_in_kg[a];
        dump += d->mod_dump_kg[a];
        drawn += d->mod_drawn_kg[a];
        wheels += x.wheels[1][a] - x.wheels[0][a];
        core += x.core[1][a] - x.core[0][a];
        resid += d->mod_in_kg[a] - (x.core[1][a] - d->core_air0_kg[a]) - d->mod_drawn_kg[a];
    }
    double pending = v->m_draw_pending_kg[0] + v->m_draw_pending_kg[1];
    double tank_loss = x.tank[0] - x.tank[1], charged = x.o[1].m_charged_kg - x.o[0].m_charged_kg;
    /* the core's air outside its tanks and chambers: lines, relay control node */
    double other = (x.o[1].m_air_kg - x.tank[1] - x.core[1][0] - x.core[1][1]) -
                   (x.o[0].m_air_kg - x.tank[0] - x.core[0][0] - x.core[0][1]);
    double bal0 = x.o[0].m_air_kg + x.o[0].m_exhausted_kg - x.o[0].m_charged_kg,
           bal1 = x.o[1].m_air_kg + x.o[1].m_exhausted_kg - x.o[1].m_charged_kg;
    /* what the valves (FBV, relay) vented: the core's exhaust less the draws it counts there */
    double vent = x.o[1].m_exhausted_kg - x.o[0].m_exhausted_kg - v->m_tank_kg;
    print_message(
        "ABS stop on mu = 0.2 from 60 km/h (%.1f m): the wheels' inlets passed %.3f g, the dumps exhausted "
        "%.3f g, the wheels hold %.3f g more (the core's chambers %.3f g); drawn from the tanks %.3f g "
        "(%.2e g not yet out, %.2e g not yet drawn); the tanks lost %.3f g (%.1f kPa front, %.1f kPa rear) "
        "= lines %.3f + wheels %.3f + dumps %.3f + valves' vent %.3f - charged %.3f; core account %.2e g off\n",
        r.dist_m, 1e3 * in, 1e3 * dump, 1e3 * wheels, 1e3 * core, 1e3 * drawn, 1e3 * pending, 1e3 * resid,
        1e3 * tank_loss, 1e-3 * (x.o[0].p_tank_front_pa - x.o[1].p_tank_front_pa),
        1e-3 * (x.o[0].p_tank_rear_pa - x.o[1].p_tank_rear_pa), 1e3 * other, 1e3 * wheels, 1e3 * dump, 1e3 * vent,
        1e3 * charged, 1e3 * (bal1 - bal0));
    assert_true(dump > 1e-3);                          /* grams: the ABS cycled */
    assert_true(fabs(in - dump - wheels) < 1e-9 * in); /* the modulators' own account */
    assert_true(fabs(drawn - v->m_abs_drawn_kg) < 1e-15);
    assert_true(fabs(v->m_abs_drawn_kg + v->m_drawn_kg - v->m_tank_kg - pending) < 1e-12);
    assert_true(fabs(bal1 - bal0) < 1e-6 * x.o[0].m_air_kg); /* the core's, with the draw */
    /* the tanks gave what the lines and the wheels' chambers took and what the dumps and the
     * valves exhausted (the valves vent a little: the tanks fall below the full pedal's demand) */
    assert_true(fabs(tank_loss - (other + wheels + dump + vent - charged - resid - pending)) < 1e-6 * tank_loss);
    assert_true(vent >= 0.0 && vent < 0.1 * dump);
    assert_true(tank_loss > dump + wheels); /* without the draw they lost only the core's own fill */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_speed),
        cmocka_unit_test(test_pedal_stop),
        cmocka_unit_test(test_xbr_decel),
        cmocka_unit_test(test_xbr_air),
        cmocka_unit_test(test_xbr_ebi_mode),
        cmocka_unit_test(test_xbr_bad_checksum_releases),
        cmocka_unit_test(test_xbr_timeout_releases),
        cmocka_unit_test(test_bus_load),
        cmocka_unit_test(test_replay_xbr),
        cmocka_unit_test(test_abs_plant),
        cmocka_unit_test(test_abs_air),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
