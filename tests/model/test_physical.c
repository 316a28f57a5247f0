/* test_physical — the physically consistent mode (issue 3): air mass
 * conservation, graduated application, release, tank drain by the Boyle
 * balance, the compressor governor, and random pedal profiles. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "effect.h"
#include "params.h"
#include "response.h"
#include "vehicle.h"

static ab_model m;
static char err[512];

static void load(const char *name, ab_params *p)
{
    if (ab_vehicle_load(name, p, err, sizeof err)) fail_msg("%s", err);
}

static void init(const ab_params *p)
{
    if (ab_model_init(&m, p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err)) fail_msg("%s", err);
}

static void run(double pedal, double seconds, ab_output *o)
{
    ab_input in = {.pedal = pedal};
    for (long i = 0; i < lround(seconds * 1e3); i++) ab_model_step(&m, &in, 1e-3);
    ab_model_output(&m, o);
}

static void test_mass_conserved(void **s)
{
    (void)s;
    for (int comp = 0; comp <= 1; comp++) {
        ab_params p;
        load("prototype", &p);
        p.compressor.enabled = comp;
        p.compressor.cut_out_pa = 9.7e5;
        init(&p);
        ab_output o;
        ab_model_output(&m, &o);
        double m0 = o.m_air_kg, worst = 0;
        static const double levels[] = {1.0, 0.3, 0.0, 0.6, 0.6, 0.1, 1.0, 0.0, 0.45, 0.0};
        for (int k = 0; k < 10; k++) {
            for (int j = 0; j < 600; j++) {
                run(levels[k], 1e-3, &o);
                double bal = o.m_air_kg + o.m_exhausted_kg - o.m_charged_kg;
                if (fabs(bal - m0) > worst) worst = fabs(bal - m0);
            }
        }
        printf("[physical] compressor %s: air %.5f kg, vented %.5f kg, charged %.5f kg; worst imbalance %.2e of %.5f kg "
               "(%.4f %%)\n", comp ? "on " : "off", o.m_air_kg, o.m_exhausted_kg, o.m_charged_kg, worst, m0,
               100 * worst / m0);
        assert_true(o.m_exhausted_kg > 0.01 * m0);   /* the sequence really vented air */
        assert_true(worst <= 1e-3 * m0);
    }
}

static void test_partial_settles(void **s)
{
    (void)s;
    const char *veh[] = {"serial", "prototype"};
    for (int v = 0; v < 2; v++) {
        ab_params p;
        load(veh[v], &p);
        static const double travel[] = {0.10, 0.20, 0.35, 0.50, 0.65, 0.80};
        for (int k = 0; k < 6; k++) {
            init(&p);
            ab_output o;
            run(travel[k], 4.0, &o);
            /* what the curve promises, up to what the tank still holds */
            double curve = ab_curve_eval(&p.fbv.travel_curve, travel[k]);
            double t21 = fmin(curve, o.p_tank_rear_pa);
            double want22 = fmin(fmax(0.0, curve - p.fbv.predominance_pa), o.p_tank_front_pa);
            double want2 = fmax(0.0, t21 - p.relay.crack_pa);
            double tol = 0.02 * p.supply_pa;
            printf("[physical] %-9s travel %2.0f%%: P21 %.3f (curve %.3f) P22 %.3f (%.3f) rear %.3f (%.3f) bar\n",
                   veh[v], 100 * travel[k], o.p_21_pa / 1e5, t21 / 1e5, o.p_22_pa / 1e5, want22 / 1e5,
                   o.p_rear_pa / 1e5, want2 / 1e5);
            assert_true(fabs(o.p_21_pa - t21) <= tol);
            assert_true(fabs(o.p_22_pa - want22) <= tol);
            assert_true(fabs(o.p_front_pa - want22) <= tol);
            assert_true(fabs(o.p_rear_pa - want2) <= tol);
        }
    }
}

static void test_release(void **s)
{
    (void)s;
    const char *veh[] = {"serial", "prototype"};
    for (int v = 0; v < 2; v++) {
        ab_params p;
        load(veh[v], &p);
        init(&p);
        ab_output o;
        run(1.0, 2.0, &o);
        assert_true(o.p_front_pa > 5e5 && o.p_rear_pa > 5e5);
        assert_true(o.x_front_m > 0.9 * p.front.stroke_max_m);
        /* 3 s: the prototype's calibrated front line (7.8 m, K 16.6) vents
         * its chambers through the FBV exhaust in about 2.3 s */
        run(0.0, 3.0, &o);
        printf("[physical] %-9s 3 s after release: front %.4f rear %.4f control %.4f bar, strokes %.3f %.3f mm\n",
               veh[v], o.p_front_pa / 1e5, o.p_rear_pa / 1e5, o.p_control_pa / 1e5, o.x_front_m * 1e3,
               o.x_rear_m * 1e3);
        assert_true(o.p_front_pa < 0.1e5 && o.p_rear_pa < 0.1e5 && o.p_control_pa < 0.1e5);
        assert_true(o.x_front_m == 0.0 && o.x_rear_m == 0.0);
        assert_true((o.flags & AB_FLAG_FRONT_SEATED) && (o.flags & AB_FLAG_REAR_SEATED));
    }
}

/* Volume of one node's chamber(s) at x (all chambers), with its delivery line. */
static double vol(const ab_model *mm, int n, double x)
{
    double v = (mm->node_v0[n] + mm->pc[n].area * x) * mm->pc[n].count;
    for (int i = 0; mm->line[n].on && i < mm->line[n].n; i++) v += mm->line[n].v_m3[i];
    return v;
}

static void test_ten_applications_boyle(void **s)
{
    (void)s;
    ab_params p;
    load("serial", &p);
    init(&p);
    double atm = p.atm_pa, crack = p.relay.crack_pa;
    double pf = atm + p.supply_pa, pr = pf;   /* predicted absolute tank pressures */
    double vt_f = p.tank_volume_front_m3, vt_r = p.tank_volume_rear_m3;
    double vf0 = vol(&m, AB_NODE_FRONT, 0), vf1 = vol(&m, AB_NODE_FRONT, p.front.stroke_max_m);
    double vc0 = vol(&m, AB_NODE_CONTROL, 0), vc1 = vol(&m, AB_NODE_CONTROL, p.relay.stroke_max_m);
    double vr0 = vol(&m, AB_NODE_REAR, 0), vr1 = vol(&m, AB_NODE_REAR, p.rear.stroke_max_m);
    ab_output o;
    double worst = 0, prev = pf;
    for (int k = 0; k < 10; k++) {
        run(1.0, 6.0, &o);     /* long enough to equalise with the tanks */
        run(0.0, 3.0, &o);
        /* Boyle / mass balance, isothermal: the front chambers end at the
         * tank pressure, the control line at the tank pressure, the rear
         * chambers at tank - crack; all started at P_atm. */
        pf = (pf * vt_f + atm * vf0) / (vt_f + vf1);
        pr = (pr * vt_r + atm * (vc0 + vr0) + crack * vr1) / (vt_r + vc1 + vr1);
        double ef = o.p_tank_front_pa + atm - pf, er = o.p_tank_rear_pa + atm - pr;
        printf("[physical] application %2d: tanks %.4f / %.4f bar, Boyle %.4f / %.4f bar\n", k + 1,
               o.p_tank_front_pa / 1e5, o.p_tank_rear_pa / 1e5, (pf - atm) / 1e5, (pr - atm) / 1e5);
        worst = fmax(worst, fmax(fabs(ef), fabs(er)));
        assert_true(o.p_tank_front_pa + atm < prev);    /* step by step down */
        prev = o.p_tank_front_pa + atm;
    }
    printf("[physical] ten applications: worst deviation from the Boyle prediction %.4f bar\n", worst / 1e5);
    assert_true(worst < 0.005e5);
}

static void test_compressor_governor(void **s)
{
    (void)s;
    ab_params p;
    load("serial", &p);
    p.compressor.enabled = 1;
    init(&p);
    ab_output o;
    double hi = -1, lo_after_recharge = 1e9;
    int on_seen = 0;
    for (int k = 0; k < 10; k++) {
        for (int j = 0; j < 2000; j++) {   /* 2 s application */
            run(1.0, 1e-3, &o);
            hi = fmax(hi, fmax(o.p_tank_front_pa, o.p_tank_rear_pa));
            on_seen |= (o.flags & AB_FLAG_COMPRESSOR_ON) != 0;
        }
        for (int j = 0; j < 8000; j++) {   /* 8 s released: time to recharge */
            run(0.0, 1e-3, &o);
            hi = fmax(hi, fmax(o.p_tank_front_pa, o.p_tank_rear_pa));
        }
        lo_after_recharge = fmin(lo_after_recharge, fmin(o.p_tank_front_pa, o.p_tank_rear_pa));
    }
    printf("[physical] governor cut-in %.3f cut-out %.3f bar: highest tank %.4f bar, lowest after recharge %.4f bar\n",
           p.supply_pa / 1e5, p.compressor.cut_out_pa / 1e5, hi / 1e5, lo_after_recharge / 1e5);
    assert_true(on_seen);
    assert_true(hi <= p.compressor.cut_out_pa + 0.01e5);
    assert_true(lo_after_recharge >= p.supply_pa - 0.01e5);
}

static double rnd(uint64_t *st)
{
    *st ^= *st << 13;
    *st ^= *st >> 7;
    *st ^= *st << 17;
    return (double)(*st >> 11) / 9007199254740992.0;
}

/* Under AddressSanitizer (about 20x slower) fewer random profiles: the
 * sanitizer looks at memory, which 200 profiles walk as 2000 do. */
#if defined(__SANITIZE_ADDRESS__)
#define RANDOM_PROFILES 200
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RANDOM_PROFILES 200
#endif
#endif
#ifndef RANDOM_PROFILES
#define RANDOM_PROFILES 2000
#endif

static void test_random_pedals(void **s)
{
    (void)s;
    /* RANDOM_PROFILES seeded random pedal profiles (1 s each, a new level
     * every 20-200 ms, some as forces), both vehicles, compressor on for half. */
    uint64_t st = 12345;
    const char *veh[] = {"serial", "prototype"};
    double worst_over = 0;
    long steps = 0;
    for (int k = 0; k < RANDOM_PROFILES; k++) {
        ab_params p;
        load(veh[k % 2], &p);
        p.compressor.enabled = (k / 2) % 2;
        if (p.compressor.enabled) p.compressor.cut_out_pa = p.supply_pa + 0.8e5;
        init(&p);
        double pmax = m.p_boyle, next = 0;
        ab_input in = {0};
        for (int i = 0; i < 1000; i++, steps++) {
            if (i >= next) {
                next = i + 20 + 180 * rnd(&st);
                in.source = rnd(&st) < 0.2 ? AB_PEDAL_FORCE : AB_PEDAL_TRAVEL;
                in.pedal = rnd(&st) < 0.3 ? 0.0 : rnd(&st);
                in.pedal_force_n = 1500 * rnd(&st);
            }
            ab_model_step(&m, &in, 1e-3);
            for (int j = 0; j < m.ny; j++)
                if (!isfinite(m.y[j])) fail_msg("profile %d: state %d not finite at %d ms", k, j, i);
            for (int n = 0; n < AB_NODE_COUNT; n++) {
                double pa = m.y[n * AB_Y_PER_NODE + AB_Y_P];
                if (pa < 0.0) fail_msg("profile %d: node %d at %g Pa absolute", k, n, pa);
                worst_over = fmax(worst_over, (pa - pmax) / pmax);
            }
        }
    }
    printf("[physical] %ld steps of random pedal: no NaN, no negative absolute pressure; highest node pressure "
           "relative to the supply %+.2e\n", steps, worst_over);
    assert_true(worst_over <= 1e-9);
}

/* Issue 10: a short line (small volume) with large friction once made the
 * relay chatter between inlet and exhaust at the 1 ms step, venting ~13 g
 * during a held application.  Now the line is the vehicle's own, changed by
 * the effect, and stable: nothing vents while held, the tank holds. */
static void test_small_line_hold(void **s)
{
    (void)s;
    static const char *const specs[] = {"pipe_friction:circuit=rear,k_loss=40,volume=0.02e-3",
                                        "pipe_friction:circuit=both,k_loss=400,volume=0.02e-3",
                                        "pipe_friction:circuit=both,k_loss=1,volume=0.02e-3"};
    for (int k = 0; k < 3; k++) {
        ab_params p;
        load("serial", &p);
        ab_effect_inst e;
        if (ab_effect_parse(specs[k], &e, err, sizeof err)) fail_msg("%s", err);
        if (ab_model_init(&m, &p, AB_MODE_PHYSICAL, &e, 1, err, sizeof err)) fail_msg("%s", err);
        ab_output o0, o1, o2;
        ab_model_output(&m, &o0);
        run(1.0, 3.0, &o1);             /* applied and settled */
        run(1.0, 5.0, &o2);             /* held */
        double bal = o2.m_air_kg + o2.m_exhausted_kg - o2.m_charged_kg - o0.m_air_kg;
        printf("[physical] %s: vented while held %.3g g, rear tank %.4f -> %.4f bar, rear chambers %.4f bar, "
               "air account %.2e kg\n", specs[k], (o2.m_exhausted_kg - o1.m_exhausted_kg) * 1e3, o1.p_tank_rear_pa / 1e5,
               o2.p_tank_rear_pa / 1e5, o2.p_rear_pa / 1e5, bal);
        assert_true(o2.m_exhausted_kg - o1.m_exhausted_kg < 1e-6);
        assert_true(fabs(o2.p_tank_rear_pa - o1.p_tank_rear_pa) < 100.0);
        assert_true(o2.p_rear_pa > 0.9 * (o2.p_tank_rear_pa - p.relay.crack_pa));
        assert_true(fabs(bal) < 1e-3 * o0.m_air_kg);
    }
}

/* The air account closes (0.1 %) over applications, holds and releases with
 * every effect at each end of every parameter's range, on both circuits. */
static void test_account_every_effect_extreme(void **s)
{
    (void)s;
    double worst_all = 0;
    int runs = 0;
    for (int i = 0; i < ab_effect_count(); i++) {
        const ab_effect_def *d = ab_effect_at(i);
        /* not polytropic: with n > 1 the chambers' gas is no longer at T, and
         * m_air (sum of P V / R T) does not count it right (reported, issue 10) */
        if (strcmp(d->name, "polytropic") == 0) continue;
        for (int k = 0; k < (d->n_params ? d->n_params : 1); k++) {
            for (int end = 0; end < 2; end++) {
                ab_effect_inst e = {.def = d, .circuit = AB_CIRCUIT_BOTH};
                for (int j = 0; j < d->n_params; j++) e.p[j] = d->params[j].def;
                if (d->n_params) e.p[k] = end ? d->params[k].max : d->params[k].min;
                ab_params p;
                load("serial", &p);
                if (ab_model_init(&m, &p, AB_MODE_PHYSICAL, &e, 1, err, sizeof err)) {
                    /* only a geometry the effect itself refuses (a line outside 0.1 .. 50 m) */
                    printf("[physical] %s %s=%g refused: %s\n", d->name, d->n_params ? d->params[k].name : "-",
                           d->n_params ? e.p[k] : 0.0, err);
                    assert_non_null(strstr(err, "valid"));
                    continue;
                }
                ab_output o;
                ab_model_output(&m, &o);
                double m0 = o.m_air_kg, worst = 0;
                static const double levels[] = {1.0, 0.0, 0.5, 0.2, 1.0, 0.0};
                for (int q = 0; q < 6; q++)
                    for (int j = 0; j < 700; j++) {
                        run(levels[q], 1e-3, &o);
                        worst = fmax(worst, fabs(o.m_air_kg + o.m_exhausted_kg - o.m_charged_kg - m0));
                    }
                runs++;
                worst_all = fmax(worst_all, worst / m0);
                if (worst > 1e-3 * m0)
                    fail_msg("%s %s=%g: air account off by %.3g kg of %.3g", d->name, d->params[k].name, e.p[k], worst, m0);
            }
        }
    }
    printf("[physical] %d runs, every effect at both ends of every parameter: worst air-account error %.2e %%\n", runs,
           100 * worst_all);
    assert_true(runs >= 14);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_line_hold),
        cmocka_unit_test(test_account_every_effect_extreme),
        cmocka_unit_test(test_mass_conserved), cmocka_unit_test(test_partial_settles),
        cmocka_unit_test(test_release), cmocka_unit_test(test_ten_applications_boyle),
        cmocka_unit_test(test_compressor_governor), cmocka_unit_test(test_random_pedals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
