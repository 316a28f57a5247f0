/* test_effects — the effect door: parsing, per-circuit scope, and that
 * each effect changes what physics says it must. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "effect.h"
#include "response.h"
#include "vehicle.h"

static char err[512];

static ab_run_result run_mode(const char *vehicle, const char *spec, ab_mode mode);
static ab_run_result run(const char *vehicle, const char *spec) { return run_mode(vehicle, spec, AB_MODE_THESIS); }

static ab_run_result run_mode(const char *vehicle, const char *spec, ab_mode mode)
{
    ab_params p;
    assert_int_equal(ab_vehicle_load(vehicle, &p, err, sizeof err), 0);
    ab_effect_inst e;
    int n = 0;
    if (spec) {
        if (ab_effect_parse(spec, &e, err, sizeof err)) fail_msg("%s", err);
        n = 1;
    }
    static ab_pedal pd;
    ab_pedal_standard(&p, mode, &pd);
    ab_run_result r;
    if (ab_run(&p, mode, &e, n, &pd, 1e-3, 2.0, NULL, NULL, &r, err, sizeof err)) fail_msg("%s", err);
    return r;
}

static void test_lining_wear(void **s)
{
    (void)s;
    ab_run_result base = run("prototype", NULL);
    ab_run_result worn = run("prototype", "lining_wear:circuit=front,extra_stroke=6mm");
    /* a longer stroke takes longer to fill: the front is later; the rear
     * moves only through the Boyle pressure, which the larger V_max lowers */
    printf("[effects] prototype front %.4f s -> %.4f s with 6 mm lining wear; stop %.4f -> %.4f s\n",
           base.front.response_s, worn.front.response_s, base.front.stop_s, worn.front.stop_s);
    assert_true(worn.front.response_s > base.front.response_s + 0.005);
    assert_true(worn.front.stop_s > base.front.stop_s);
    printf("[effects] rear %.4f s -> %.4f s (Boyle pressure only)\n", base.rear.response_s, worn.rear.response_s);
    assert_true(worn.rear.response_s >= base.rear.response_s);
    assert_true(worn.rear.response_s - base.rear.response_s < 0.2 * (worn.front.response_s - base.front.response_s));
    ab_run_result both = run("prototype", "lining_wear:extra_stroke=6mm");
    assert_true(both.rear.response_s > base.rear.response_s);
    /* zero wear is the base model, bit for bit */
    ab_run_result zero = run("prototype", "lining_wear:extra_stroke=0");
    assert_true(zero.front.response_s == base.front.response_s && zero.rear.response_s == base.rear.response_s);
}

static void test_leak(void **s)
{
    (void)s;
    ab_run_result base = run("serial", NULL);
    ab_run_result leak = run("serial", "leak:circuit=rear,area=1mm2");
    /* a leak lowers the settled rear pressure; the front does not see it */
    printf("[effects] serial rear final %.4f bar -> %.4f bar with a 1 mm2 leak\n", base.rear.p_final_pa / 1e5,
           leak.rear.p_final_pa / 1e5);
    assert_true(leak.rear.p_final_pa < base.rear.p_final_pa - 1e3);
    assert_true(fabs(leak.front.p_final_pa - base.front.p_final_pa) < 1e-9);
}

static void test_parse(void **s)
{
    (void)s;
    ab_effect_inst e;
    assert_int_equal(ab_effect_parse("lining_wear:circuit=rear,extra_stroke=4 mm", &e, err, sizeof err), 0);
    assert_int_equal(e.circuit, AB_CIRCUIT_REAR);
    assert_true(fabs(e.p[0] - 0.004) < 1e-15);
    char buf[128];
    ab_effect_format(&e, buf, sizeof buf);
    assert_string_equal(buf, "lining_wear:circuit=rear,extra_stroke=0.004");
    assert_int_equal(ab_effect_parse("nosuch", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "valid: pipe_friction, line_volume, transport_delay, lining_wear, leak, polytropic, relay_crack, "
                                "relay_opening, leak_control, leak_tank, sensor_lag, sensor_offset, sensor_gain, channel_skew"));
    assert_int_equal(ab_effect_parse("lining_wear:wear=3mm", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "extra_stroke"));
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke=3 bar", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke=1 m", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "out of range"));
    assert_int_equal(ab_effect_parse("lining_wear:circuit=middle", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke", &e, err, sizeof err), -1);
}

/* A model stepped along the standard application, recording the outputs. */
#define NREC 2000
typedef struct trace {
    ab_output o[NREC + 1];
    double y[AB_Y_CORE];        /* core states at the end */
} trace;

static void run_trace(const char *vehicle, const char *spec, ab_mode mode, double dt_s, trace *tr)
{
    ab_params p;
    assert_int_equal(ab_vehicle_load(vehicle, &p, err, sizeof err), 0);
    ab_effect_inst e;
    int n = 0;
    if (spec) {
        if (ab_effect_parse(spec, &e, err, sizeof err)) fail_msg("%s: %s", spec, err);
        n = 1;
    }
    static ab_model mm;
    if (ab_model_init(&mm, &p, mode, &e, n, err, sizeof err)) fail_msg("%s: %s", spec ? spec : "base", err);
    static ab_pedal pd;
    ab_pedal_standard(&p, mode, &pd);
    ab_model_output(&mm, &tr->o[0]);
    int per = (int)lround(1e-3 / dt_s);
    for (int i = 0; i < NREC; i++) {
        for (int k = 0; k < per; k++) {
            ab_input in = ab_pedal_input(&pd, (i * per + k) * dt_s);
            ab_model_step(&mm, &in, dt_s);
        }
        ab_model_output(&mm, &tr->o[i + 1]);
    }
    memcpy(tr->y, mm.y, sizeof tr->y);
}

static double channel(const ab_output *o, int c)
{
    const double v[AB_CH_COUNT] = {o->p_front_pa, o->p_rear_pa, o->p_22_pa, o->p_21_pa, o->p_control_pa,
                                   o->p_tank_front_pa, o->p_tank_rear_pa};
    return v[c];
}

/* Every registered effect, at its documented test size (test_spec), in
 * both modes.  Physics, command and port effects must change the circuit
 * they act on in the direction their physics says (slower or lower for all
 * but polytropic, whose heat of compression makes the pressure rise faster,
 * and relay_opening, which moves the opening to an absolute value either
 * way), and in the physical mode keep the air account (but polytropic,
 * whose n != 1 makes P V = m R T no longer the mass).  Measured-output
 * effects must leave the physics bit for bit, change the channels they read
 * and no other. */
static void test_every_effect(void **s)
{
    (void)s;
    static trace base[2], with;
    for (int mode = 0; mode <= 1; mode++) run_trace("prototype", NULL, mode, 1e-3, &base[mode]);
    for (int i = 0; i < ab_effect_count(); i++) {
        const ab_effect_def *d = ab_effect_at(i);
        if (!d->test_spec) fail_msg("effect %s declares no test_spec", d->name);
        ab_effect_inst e;
        if (ab_effect_parse(d->test_spec, &e, err, sizeof err)) fail_msg("%s: %s", d->test_spec, err);
        assert_ptr_equal(e.def, d);
        ab_effect_kind kind = ab_effect_kind_of(d);
        for (int mode = 0; mode <= 1; mode++) {
            ab_params p;
            assert_int_equal(ab_vehicle_load("prototype", &p, err, sizeof err), 0);
            static ab_model mm;
            if (ab_model_init(&mm, &p, mode, &e, 1, err, sizeof err)) {
                /* only relay_crack is refused, in the thesis mode: P_th_rv sits 0.08 bar below P_st */
                printf("[effects] %-8s %-50s refused: %s\n", ab_mode_name(mode), d->test_spec, err);
                assert_string_equal(d->name, "relay_crack");
                assert_int_equal(mode, AB_MODE_THESIS);
                continue;
            }
            run_trace("prototype", d->test_spec, mode, 1e-3, &with);
            const trace *b = &base[mode];
            if (kind == AB_KIND_MEASURE) {
                assert_memory_equal(with.y, b->y, sizeof with.y);       /* the physics untouched */
                double moved[AB_CH_COUNT] = {0};
                for (int k = 0; k <= NREC; k++) {
                    for (int c = 0; c < AB_CH_COUNT; c++)
                        moved[c] = fmax(moved[c], fabs(channel(&with.o[k], c) - channel(&b->o[k], c)));
                    assert_true(with.o[k].m_air_kg == b->o[k].m_air_kg && with.o[k].x_front_m == b->o[k].x_front_m);
                }
                printf("[effects] %-8s %-50s %s: largest change per channel", ab_mode_name(mode), d->test_spec,
                       ab_effect_kind_name(kind));
                for (int c = 0; c < AB_CH_COUNT; c++) printf(" %s %.3f", ab_channel_names[c], moved[c] / 1e5);
                printf(" bar\n");
                for (int c = 0; c < AB_CH_COUNT; c++) {
                    if (!ab_effect_on_channel(&e, c)) { assert_true(moved[c] == 0.0); continue; }
                    /* a reading that moves (thesis tanks sit still: only offset and gain show there) */
                    int still = mode == AB_MODE_THESIS && (c == AB_CH_TANK_FRONT || c == AB_CH_TANK_REAR);
                    if (!still) assert_true(moved[c] > 1e3);
                }
                continue;
            }
            ab_run_result rb = run_mode("prototype", NULL, mode), rw = run_mode("prototype", d->test_spec, mode);
            int rear = !(e.circuit & AB_CIRCUIT_FRONT);
            double bt = rear ? rb.rear.response_s : rb.front.response_s, wt = rear ? rw.rear.response_s : rw.front.response_s;
            double bp = rear ? rb.rear.p_final_pa : rb.front.p_final_pa, wp = rear ? rw.rear.p_final_pa : rw.front.p_final_pa;
            int tk = rear ? AB_CH_TANK_REAR : AB_CH_TANK_FRONT;
            double btank = channel(&b->o[NREC], tk), wtank = channel(&with.o[NREC], tk);
            printf("[effects] %-8s %-50s %s: response %.4f -> %.4f s, final %.3f -> %.3f bar, tank %.3f -> %.3f bar\n",
                   ab_mode_name(mode), d->test_spec, ab_effect_kind_name(kind), bt, wt, bp / 1e5, wp / 1e5, btank / 1e5,
                   wtank / 1e5);
            if (strcmp(d->name, "polytropic") == 0) assert_true(wt < bt - 1e-3);   /* heat of compression: faster */
            else if (strcmp(d->name, "relay_opening") == 0) {
                double was = mode == AB_MODE_THESIS ? p.relay.threshold_pa : p.relay.crack_pa;
                if (e.p[0] < was) assert_true(wt < bt - 1e-3);    /* opens earlier */
                else assert_true(wt > bt + 1e-3);
            } else if (strcmp(d->name, "leak_tank") == 0) assert_true(wtank < btank - 0.05e5);
            else assert_true(wt > bt + 1e-3 || wp < bp - 100.0);
            if (mode == AB_MODE_PHYSICAL && strcmp(d->name, "polytropic") != 0) {
                ab_input in = {.pedal = 1.0};
                ab_output o;
                ab_model_output(&mm, &o);
                double m0 = o.m_air_kg;
                for (int k = 0; k < 3000; k++) {
                    in.pedal = k < 1500 ? 1.0 : 0.0;
                    ab_model_step(&mm, &in, 1e-3);
                }
                ab_model_output(&mm, &o);
                double bal = o.m_air_kg + o.m_exhausted_kg - o.m_charged_kg;
                if (fabs(bal - m0) > 1e-3 * m0) fail_msg("%s: air account off by %g kg of %g", d->test_spec, bal - m0, m0);
            }
        }
    }
}

/* transport_delay is a true dead time: with tau a whole number of steps the
 * outputs are the base's tau later (to rounding); between, the response
 * moves continuously; tau = 0 is the base bit for bit; with steps 4x
 * shorter and tau longer than the ring (merged segments) it still holds. */
static void test_dead_time(void **s)
{
    (void)s;
    static trace b, w;
    for (int mode = 0; mode <= 1; mode++) {
        run_trace("serial", NULL, mode, 1e-3, &b);
        run_trace("serial", "transport_delay:circuit=both,tau=30ms", mode, 1e-3, &w);
        double worst = 0.0;
        for (int k = 30; k <= NREC; k++)
            for (int c = 0; c < AB_CH_COUNT; c++) worst = fmax(worst, fabs(channel(&w.o[k], c) - channel(&b.o[k - 30], c)));
        for (int k = 0; k < 30; k++) assert_true(w.o[k].p_front_pa == b.o[0].p_front_pa);   /* nothing before tau */
        printf("[effects] %s: 30 ms dead time = the base 30 ms later to %.3g Pa\n", ab_mode_name(mode), worst);
        assert_true(worst < 1.0);
        run_trace("serial", "transport_delay:tau=0", mode, 1e-3, &w);
        assert_memory_equal(w.o, b.o, sizeof w.o);
        ab_run_result r0 = run_mode("serial", NULL, mode);
        double prev = r0.front.response_s;
        for (int q = 0; q <= 8; q++) {
            double tau = 0.030 + 0.00025 * q;
            char spec[80];
            snprintf(spec, sizeof spec, "transport_delay:tau=%.5f", tau);
            ab_run_result r = run_mode("serial", spec, mode);
            double shift = r.front.response_s - r0.front.response_s;
            /* the response time is read at 1 ms: within a step of tau, never backwards */
            assert_true(fabs(shift - tau) <= 1.0001e-3);
            assert_true(r.front.response_s >= prev);
            prev = r.front.response_s;
        }
        /* 0.25 ms steps, 0.2 s: 800 steps of history in a ring of 256 segments */
        static trace b4, w4;
        run_trace("serial", NULL, mode, 0.25e-3, &b4);
        run_trace("serial", "transport_delay:tau=0.2", mode, 0.25e-3, &w4);
        worst = 0.0;
        for (int k = 200; k <= NREC; k++) worst = fmax(worst, fabs(w4.o[k].p_front_pa - b4.o[k - 200].p_front_pa));
        printf("[effects] %s: 0.2 s dead time at 0.25 ms steps (merged ring) = the base 0.2 s later to %.3f bar\n",
               ab_mode_name(mode), worst / 1e5);
        assert_true(worst < 0.05e5);
    }
}

/* The sensor effects against their definitions, computed here from the
 * base model's true outputs (an independent discrete form: the exact
 * first-order response to a signal linear between samples). */
static void test_sensors(void **s)
{
    (void)s;
    static trace b, w;
    for (int mode = 0; mode <= 1; mode++) {
        run_trace("serial", NULL, mode, 1e-3, &b);
        /* lag */
        run_trace("serial", "sensor_lag:circuit=both,tau=30ms", mode, 1e-3, &w);
        double tau = 0.03, h = 1e-3, a = exp(-h / tau), worst = 0.0;
        for (int c = 0; c < AB_CH_COUNT; c++) {
            double r = channel(&b.o[0], c);
            for (int k = 1; k <= NREC; k++) {
                double u0 = channel(&b.o[k - 1], c), u1 = channel(&b.o[k], c);
                /* r' = (u - r)/tau with u linear over the step */
                double slope = (u1 - u0) / h;
                r = u1 - slope * tau + (r - u0 + slope * tau) * a;
                worst = fmax(worst, fabs(channel(&w.o[k], c) - r));
            }
        }
        printf("[effects] %s: sensor_lag 30 ms against the exact lag of the true readings: %.4f bar\n", ab_mode_name(mode),
               worst / 1e5);
        assert_true(worst < 0.01e5);
        /* offset, gain: exact on the channels they read */
        run_trace("serial", "sensor_offset:circuit=front,channels=chambers,offset=0.1bar", mode, 1e-3, &w);
        for (int k = 0; k <= NREC; k++) {
            assert_true(fabs(w.o[k].p_front_pa - (b.o[k].p_front_pa + 1e4)) < 1e-6);
            assert_true(w.o[k].p_22_pa == b.o[k].p_22_pa && w.o[k].p_rear_pa == b.o[k].p_rear_pa);
        }
        run_trace("serial", "sensor_gain:circuit=rear,gain=0.9", mode, 1e-3, &w);
        for (int k = 0; k <= NREC; k++) {
            assert_true(fabs(w.o[k].p_21_pa - 0.9 * b.o[k].p_21_pa) < 1e-6);
            assert_true(fabs(w.o[k].p_tank_rear_pa - 0.9 * b.o[k].p_tank_rear_pa) < 1e-6);
            assert_true(w.o[k].p_front_pa == b.o[k].p_front_pa);
        }
        /* skew: the ports are the base's 10 ms (and 10.5 ms) earlier, the chambers are not moved */
        run_trace("serial", "channel_skew:channels=ports,skew=10ms", mode, 1e-3, &w);
        worst = 0.0;
        for (int k = 10; k <= NREC; k++) {
            worst = fmax(worst, fabs(w.o[k].p_22_pa - b.o[k - 10].p_22_pa) + fabs(w.o[k].p_21_pa - b.o[k - 10].p_21_pa));
            assert_true(w.o[k].p_front_pa == b.o[k].p_front_pa);
        }
        printf("[effects] %s: channel_skew 10 ms = the base ports 10 ms earlier to %.3g Pa\n", ab_mode_name(mode), worst);
        assert_true(worst < 1e-6);
        run_trace("serial", "channel_skew:channels=ports,skew=10.5ms", mode, 1e-3, &w);
        worst = 0.0;
        for (int k = 11; k <= NREC; k++)
            worst = fmax(worst, fabs(w.o[k].p_22_pa - 0.5 * (b.o[k - 10].p_22_pa + b.o[k - 11].p_22_pa)));
        assert_true(worst < 1e-6);
    }
}

/* channels= naming none of the circuit's channels would do nothing, silently */
static void test_channels_outside_circuit(void **s)
{
    (void)s;
    ab_effect_inst e;
    assert_int_equal(ab_effect_parse("sensor_offset:channels=front,circuit=rear,offset=0.5bar", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "none of the rear circuit's channels"));
    assert_int_equal(ab_effect_parse("sensor_offset:circuit=front,channels=p21+tank_rear", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("sensor_offset:circuit=rear,channels=front+p21", &e, err, sizeof err), 0);
    assert_true(ab_effect_on_channel(&e, AB_CH_21) && !ab_effect_on_channel(&e, AB_CH_FRONT));
}

/* channels=, kinds, memory, the run-time setter */
static void test_measure_api(void **s)
{
    (void)s;
    ab_effect_inst e;
    char buf[160];
    assert_int_equal(ab_effect_parse("sensor_lag:circuit=front,channels=chambers+p22,tau=10ms", &e, err, sizeof err), 0);
    assert_true(ab_effect_on_channel(&e, AB_CH_FRONT) && ab_effect_on_channel(&e, AB_CH_22));
    assert_false(ab_effect_on_channel(&e, AB_CH_REAR) || ab_effect_on_channel(&e, AB_CH_TANK_FRONT));
    ab_effect_format(&e, buf, sizeof buf);
    assert_string_equal(buf, "sensor_lag:circuit=front,channels=front+rear+p22,tau=0.01");
    ab_effect_inst e2;
    assert_int_equal(ab_effect_parse(buf, &e2, err, sizeof err), 0);
    assert_int_equal(e2.channels, e.channels);
    assert_int_equal(ab_effect_parse("sensor_lag:channels=all", &e, err, sizeof err), 0);
    assert_int_equal(e.channels, 0);
    assert_int_equal(ab_effect_parse("sensor_lag:channels=wheel", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown channel 'wheel'"));
    assert_int_equal(ab_effect_parse("leak:channels=front", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "only for measured-output effects"));
    assert_string_equal(ab_effect_kind_name(ab_effect_kind_of(ab_effect_find("leak"))), "physics");
    assert_string_equal(ab_effect_kind_name(ab_effect_kind_of(ab_effect_find("transport_delay"))), "command");
    /* pipe_friction changes the delivery lines at setup (a physics effect since the lines are in the core) */
    assert_string_equal(ab_effect_kind_name(ab_effect_kind_of(ab_effect_find("pipe_friction"))), "physics");
    assert_string_equal(ab_effect_kind_name(ab_effect_kind_of(ab_effect_find("channel_skew"))), "measured output");
    /* the memory pool is fixed: too many ring buffers are refused with a message */
    ab_effect_inst fx[AB_MAX_EFFECTS];
    for (int i = 0; i < AB_MAX_EFFECTS; i++) assert_int_equal(ab_effect_parse("transport_delay", &fx[i], err, sizeof err), 0);
    ab_params p;
    assert_int_equal(ab_vehicle_load("serial", &p, err, sizeof err), 0);
    static ab_model mm;
    assert_int_equal(ab_model_init(&mm, &p, AB_MODE_PHYSICAL, fx, AB_MAX_EFFECTS, err, sizeof err), -1);
    assert_non_null(strstr(err, "AB_FX_MEM"));
    printf("[effects] ab_model is %zu bytes (AB_FX_MEM %d doubles); %d transport_delay fit in it\n", sizeof(ab_model),
           AB_FX_MEM, AB_FX_MEM / ab_effect_find("transport_delay")->n_mem);
    /* the setter: range of the mode, then the value is what the hooks read */
    assert_int_equal(ab_effect_parse("sensor_offset:offset=0", &fx[0], err, sizeof err), 0);
    assert_int_equal(ab_effect_parse("relay_opening:circuit=rear,pressure=5bar", &fx[1], err, sizeof err), 0);
    assert_int_equal(ab_model_init(&mm, &p, AB_MODE_PHYSICAL, fx + 1, 1, err, sizeof err), -1);    /* > 1 bar crack */
    assert_non_null(strstr(err, "physical mode"));
    assert_int_equal(ab_model_init(&mm, &p, AB_MODE_THESIS, fx, 2, err, sizeof err), 0);
    assert_int_equal(ab_model_effect_set(&mm, 0, 0, 5e5), -1);
    assert_int_equal(ab_model_effect_set(&mm, 2, 0, 0.0), -1);
    assert_int_equal(ab_model_effect_set(&mm, 0, 1, 0.0), -1);
    assert_int_equal(ab_model_effect_set(&mm, 0, 0, 0.2e5), 0);
    ab_output o;
    ab_model_output(&mm, &o);
    assert_true(fabs(o.p_front_pa - 0.2e5) < 1e-9 && fabs(o.p_tank_rear_pa - mm.y[AB_Y_TANK_REAR] - 0.2e5) < 1e-6);
}

/* relay_opening: the same value in both modes means the same control
 * pressure, below or above the vehicle's */
static void test_relay_opening(void **s)
{
    (void)s;
    for (int mode = 0; mode <= 1; mode++) {
        ab_run_result b = run_mode("serial", NULL, mode);
        const char *lo = mode ? "relay_opening:circuit=rear,pressure=0.02bar" : "relay_opening:circuit=rear,pressure=3bar";
        const char *hi = mode ? "relay_opening:circuit=rear,pressure=0.8bar" : "relay_opening:circuit=rear,pressure=6.65bar";
        ab_run_result l = run_mode("serial", lo, mode), h = run_mode("serial", hi, mode);
        printf("[effects] %s serial rear response %.4f s; %s %.4f s; %s %.4f s\n", ab_mode_name(mode), b.rear.response_s,
               lo, l.rear.response_s, hi, h.rear.response_s);
        assert_true(l.rear.response_s < b.rear.response_s - 1e-3);
        assert_true(h.rear.response_s > b.rear.response_s + 1e-3);
    }
}

static void test_relay_crack_refused_in_thesis(void **s)
{
    (void)s;
    ab_effect_inst e;
    assert_int_equal(ab_effect_parse("relay_crack:circuit=rear,crack=0.2bar", &e, err, sizeof err), 0);
    ab_params p;
    assert_int_equal(ab_vehicle_load("prototype", &p, err, sizeof err), 0);
    static ab_model mm;
    assert_int_equal(ab_model_init(&mm, &p, AB_MODE_THESIS, &e, 1, err, sizeof err), -1);
    assert_non_null(strstr(err, "would never open"));
    assert_int_equal(ab_model_init(&mm, &p, AB_MODE_PHYSICAL, &e, 1, err, sizeof err), 0);
}

static void test_pipe_friction_port(void **s)
{
    (void)s;
    /* The delivery line's friction makes the valve's port lead the chamber;
     * pipe_friction widens that lead, line_volume (more volume, the same
     * friction) much less: the measurement that tells them apart. */
    const char *specs[3] = {NULL, "pipe_friction:circuit=front,k_loss=100", "line_volume:circuit=front,volume=0.5L"};
    double lead[3];
    for (int k = 0; k < 3; k++) {
        ab_effect_inst e;
        if (specs[k]) assert_int_equal(ab_effect_parse(specs[k], &e, err, sizeof err), 0);
        ab_params p;
        assert_int_equal(ab_vehicle_load("prototype", &p, err, sizeof err), 0);
        static ab_model mm;
        assert_int_equal(ab_model_init(&mm, &p, AB_MODE_PHYSICAL, &e, specs[k] ? 1 : 0, err, sizeof err), 0);
        ab_input in = {.pedal = 1.0};
        ab_output o;
        lead[k] = 0;
        for (int i = 0; i < 600; i++) {
            ab_model_step(&mm, &in, 1e-3);
            ab_model_output(&mm, &o);
            if (o.p_22_pa - o.p_front_pa > lead[k]) lead[k] = o.p_22_pa - o.p_front_pa;
        }
        printf("[effects] %s: P_22 leads the chamber by up to %.3f bar\n", specs[k] ? specs[k] : "no effect", lead[k] / 1e5);
    }
    assert_true(lead[0] > 0.05e5);                  /* the vehicle's own line */
    assert_true(lead[1] > lead[0] + 1e5);
    assert_true(lead[2] - lead[0] < 0.5 * (lead[1] - lead[0]));
}

/* Every effect's fitted ranges (fit_range, in both modes) lie inside its
 * valid ranges with lo < hi and the start inside: a reversed or outside
 * range would make a fit search nothing or refuse every point. */
static void test_fit_ranges(void **s)
{
    (void)s;
    int checked = 0;
    for (int i = 0; i < ab_effect_count(); i++) {
        const ab_effect_def *d = ab_effect_at(i);
        for (int k = 0; k < d->n_params; k++)
            for (int mode = 0; mode <= 1; mode++) {
                ab_mode md = mode ? AB_MODE_PHYSICAL : AB_MODE_THESIS;
                if (!ab_effect_param_fitted(d, k, md))
                    continue;
                double vlo, vhi, flo, fhi;
                ab_effect_param_range(d, k, md, &vlo, &vhi);
                ab_effect_fit_range(d, k, md, &flo, &fhi);
                double x0 = ab_effect_fit_start(d, k, md);
                if (!(flo < fhi && flo >= vlo && fhi <= vhi && x0 >= flo && x0 <= fhi))
                    fail_msg("%s.%s (%s mode): fit range %g .. %g from %g, valid %g .. %g", d->name, d->params[k].name,
                             ab_mode_name(md), flo, fhi, x0, vlo, vhi);
                if (d->fit_range && d->fit_range[k][1] > d->fit_range[k][0] &&
                    (d->fit_range[k][0] < vlo || d->fit_range[k][1] > vhi))
                    fail_msg("%s.%s: fit_range %g .. %g is not inside the valid %g .. %g (%s mode)", d->name,
                             d->params[k].name, d->fit_range[k][0], d->fit_range[k][1], vlo, vhi, ab_mode_name(md));
                checked++;
            }
    }
    printf("[effects] %d fitted parameter ranges checked\n", checked);
    assert_true(checked > 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lining_wear),
        cmocka_unit_test(test_leak),
        cmocka_unit_test(test_parse),
        cmocka_unit_test(test_every_effect),
        cmocka_unit_test(test_pipe_friction_port),
        cmocka_unit_test(test_relay_crack_refused_in_thesis),
        cmocka_unit_test(test_dead_time),
        cmocka_unit_test(test_sensors),
        cmocka_unit_test(test_measure_api),
        cmocka_unit_test(test_channels_outside_circuit),
        cmocka_unit_test(test_relay_opening),
        cmocka_unit_test(test_fit_ranges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
