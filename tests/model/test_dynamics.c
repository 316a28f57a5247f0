/* test_dynamics — the vehicle layer (model/dynamics.h) against analytic
 * answers: textbook stopping distance at constant deceleration, the lock
 * threshold mu N r, the energy balance of a stop, no heap in the step, and
 * the stops of both thesis vehicles against R13 (model/stop.h).
 * Built twice: test_dynamics (everything but the heap count) and, outside
 * ASan, test_dynamics_noheap (DYN_ALLOC_COUNT: the heap count only). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "abs_ref.h"
#include "dynamics.h"
#include "response.h"
#include "stop.h"
#include "vehicle.h"
#ifdef DYN_ALLOC_COUNT
#include "alloc_count.h"
#endif

static char err[1024];

static void load(const char *name, ab_params *p, ab_dyn_params *dp)
{
    if (ab_vehicle_load(name, p, err, sizeof err)) fail_msg("%s", err);
    if (ab_dyn_load(name, dp, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(dp->present, 1);
}

static void init(ab_model *m, ab_dyn *d, const ab_params *p, const ab_dyn_params *dp, double v0)
{
    if (ab_model_init(m, p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err)) fail_msg("%s", err);
    if (ab_dyn_init(d, dp, p, m, v0, err, sizeof err)) fail_msg("%s", err);
}

#ifndef DYN_ALLOC_COUNT

/* No brake pressure: the only retarding forces are rolling resistance and
 * grade, a constant deceleration a = g (f_r cos + sin): s = v0^2 / (2 a),
 * t = v0 / a. */
static void test_constant_deceleration(void **s)
{
    (void)s;
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    load("serial", &p, &dp);
    const double f_r[2] = {0.02, 0.01}, grade[2] = {0.0, 0.03};
    for (int k = 0; k < 2; k++) {
        dp.rolling_resistance = f_r[k];
        dp.grade = grade[k];
        double v0 = 20.0, th = atan(grade[k]);
        /* textbook with the rotating wheels: equivalent mass m + sum J / r^2 */
        double m_eq = dp.mass_kg + 2.0 * (dp.wheel_inertia_front_kgm2 + dp.wheel_inertia_rear_kgm2) /
                                       (dp.wheel_radius_m * dp.wheel_radius_m);
        double a = AB_DYN_G * (f_r[k] * cos(th) + sin(th)) * dp.mass_kg / m_eq;
        init(&m, &d, &p, &dp, v0);
        ab_dyn_input in = {0};
        int n = 0;
        while (!d.stopped && n < 200000) { ab_dyn_step(&d, &in, 1e-3); n++; }
        ab_dyn_output o;
        ab_dyn_output_get(&d, &o);
        assert_true(o.stopped);
        double s_exact = v0 * v0 / (2.0 * a), t_exact = v0 / a;
        printf("  f_r %.2f grade %.0f %%: s %.4f m (exact %.4f), t %.3f s (exact %.3f)\n", f_r[k], 100 * grade[k], o.s_m,
               s_exact, o.t_s, t_exact);
        /* the stop is located inside the sub-step; what remains (~1e-6) is the wheels' spin-down
         * transient at the start, which the equivalent mass leaves out: distance to 1e-5 relative,
         * time to one step */
        assert_true(fabs(o.s_m - s_exact) < 1e-5 * s_exact);
        assert_true(fabs(o.t_s - t_exact) <= 1e-3 + 1e-9);
        /* the free-rolling wheels follow the body (no brake torque, no slip to speak of) */
        assert_int_equal(o.w[0].locked, 0);
    }
}

/* The pressure that gives brake torque capacity T on a front wheel (x = 0). */
static double pressure_for(const ab_dyn *d, const ab_brake_params *b, double t_nm)
{
    double f_rod = t_nm / (b->brake_factor * b->lever_ratio * b->efficiency * b->radius_m) + b->threshold_n;
    return (f_rod / b->chambers_per_wheel + d->ch[0].preload_n) / d->ch[0].area_m2;
}

/* Front axle braked alone (rear circuit failed), the torque ramped slowly
 * (quasi-static): a front wheel locks when its brake torque exceeds
 *   T* = mu_peak N r + J a (1 - lambda*) / r
 * (the tyre's most, plus what the wheel's inertia takes to follow the body),
 * with N from the static load and the load transfer of the front braking
 * force: N_w = W (L - a_cg) / (2 (L - mu h)), a = 2 mu N_w / m. */
static void test_lock_threshold(void **s)
{
    (void)s;
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    load("serial", &p, &dp);
    dp.rolling_resistance = 0.0;
    /* ice (c3 = 0) has no peak below lambda = 1: mu rises to the end, and the wheel creeps to
     * a lock at a rate set by the excess torque alone; it is left out here */
    for (int surf = 0; surf < AB_SURF_ICE; surf++) {
        dp.surface_left = dp.surface_right = surf;
        init(&m, &d, &p, &dp, 50.0);
        d.failed_axle = 2;
        double lam_peak, mu = ab_burckhardt_peak(d.coef[0], &lam_peak), r = dp.wheel_radius_m, L = dp.wheelbase_m;
        double w = dp.mass_kg * AB_DYN_G;
        double n_w = w * (L - dp.cog_to_front_m) / (2.0 * (L - mu * dp.cog_height_m));
        double acc = 2.0 * mu * n_w / dp.mass_kg;
        double t_star = mu * n_w * r + dp.wheel_inertia_front_kgm2 * acc * (1.0 - lam_peak) / r;
        /* from 0.98 T* up by 0.5 % of T* per second; the wheel becomes unstable where its slip
         * passes the peak of mu (t_peak), and locks after the run-away */
        double t_lock = NAN, t_peak = NAN;
        for (int k = 0; k < 60000 && !d.stopped; k++) {
            double t = t_star * (0.98 + 0.005 * k * 1e-3);
            ab_dyn_input in = {.p_front_pa = pressure_for(&d, &dp.front, t)};
            ab_dyn_step(&d, &in, 1e-3);
            assert_true(fabs(d.out.w[0].torque_nm - t) < 1e-6 * t);   /* the torque the pressure gives */
            if (isnan(t_peak) && d.out.w[0].slip > lam_peak) t_peak = t;
            if (d.locked[AB_WHEEL_FL]) { t_lock = t; break; }
        }
        printf("  %-5s mu_peak %.3f  N %.0f N  T* %.0f N m: past the peak at %.0f N m (%+.2f %%), locked at %+.2f %%,"
               " v %.1f m/s\n", ab_surface_name(surf), mu, n_w, t_star, t_peak, 100 * (t_peak / t_star - 1),
               100 * (t_lock / t_star - 1), d.v);
        assert_true(d.locked[AB_WHEEL_FL] && d.v > 2.0 * AB_DYN_V_EPS);   /* locked, while slip is defined */
        assert_true(fabs(t_peak / t_star - 1.0) < 0.01);   /* quasi-static: near the peak the wheel slows down (dmu/dlambda -> 0) */
        assert_true(t_lock >= t_peak);
    }
}

/* A stop on a downhill grade with the brakes held at a constant pressure
 * that the front wheels' tyres can outgrow (T_cap < mu(1) N r: they cannot
 * lock): the brakes' force, sum T_cap / r, is well above m g sin(theta), so
 * the vehicle stops, within the time of a constant deceleration
 * (sum T_cap / r - m g sin theta) / m plus the pressure's rise, and stays
 * stopped.  A wheel standing still while the body moves has slip 1 (its
 * contact slides) and its brake opposes its spinning up. */
static void test_downhill_stop(void **s)
{
    (void)s;
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    load("serial", &p, &dp);
    dp.grade = -0.12;
    init(&m, &d, &p, &dp, 60.0 / 3.6);
    double r = dp.wheel_radius_m, t_cap = 8000.0;      /* N m per wheel, below mu(1) N r of every wheel */
    ab_dyn_input in = {.p_front_pa = pressure_for(&d, &dp.front, t_cap), .p_rear_pa = pressure_for(&d, &dp.rear, t_cap)};
    double th = atan(dp.grade);
    double a = (4.0 * t_cap / r + dp.mass_kg * AB_DYN_G * (sin(th) + dp.rolling_resistance * cos(th))) / dp.mass_kg;
    double t_bound = 1.5 * d.v / a;
    int k = 0;
    for (; k < 60000 && !d.stopped; k++) ab_dyn_step(&d, &in, 1e-3);
    printf("  downhill %.0f %%: a %.2f m/s2, stopped %d after %.3f s (bound %.3f s), v %.4f m/s\n", 100 * dp.grade, a,
           d.stopped, k * 1e-3, t_bound, d.v);
    assert_true(a > 1.0);
    assert_true(d.stopped);
    assert_true(k * 1e-3 < t_bound);
    for (int j = 0; j < 1000; j++) ab_dyn_step(&d, &in, 1e-3);
    assert_true(d.stopped && d.v == 0.0);
}

/* A full stop of the pneumatic model on a grade: the body's kinetic energy
 * equals the work of the tyre forces, rolling resistance and grade, summed
 * here from the outputs (trapezoid, 1 ms); and the layer's own accounts
 * close: E_kin(0) = W_brake + W_slip + W_roll + W_grade + E_kin(end). */
static void test_energy_balance(void **s)
{
    (void)s;
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    static ab_pedal pd;
    load("prototype", &p, &dp);
    dp.grade = 0.04;
    const double v0 = 60.0 / 3.6, th = atan(dp.grade);
    init(&m, &d, &p, &dp, v0);
    ab_pedal_standard(&p, AB_MODE_PHYSICAL, &pd);
    double f_const = dp.mass_kg * AB_DYN_G * (dp.rolling_resistance * cos(th) + sin(th));
    ab_dyn_output o, prev;
    ab_dyn_output_get(&d, &prev);
    o = prev;
    double e0 = prev.e_kin_j, work = 0.0;
    for (int k = 0; k < 20000 && !prev.stopped; k++) {
        ab_input in = ab_pedal_input(&pd, k * 1e-3);
        ab_model_step(&m, &in, 1e-3);
        ab_output mo;
        ab_model_output(&m, &mo);
        ab_dyn_input di;
        ab_dyn_input_from(&di, &mo);
        ab_dyn_step(&d, &di, 1e-3);
        ab_dyn_output_get(&d, &o);
        double f0 = f_const, f1 = o.stopped ? 0.0 : f_const;
        for (int w = 0; w < AB_N_WHEELS; w++) { f0 += prev.w[w].force_n; f1 += o.w[w].force_n; }
        work += 0.5 * (f0 * prev.v_m_s + f1 * o.v_m_s) * 1e-3;
        prev = o;
    }
    assert_true(o.stopped);
    double ek_body = 0.5 * dp.mass_kg * v0 * v0;
    double acc = o.w_brake_j + o.w_slip_j + o.w_roll_j + o.w_grade_j + o.e_kin_j;
    printf("  body E_kin %.1f kJ, work of tyre + rolling + grade forces %.1f kJ (%.3f %%)\n", ek_body / 1e3, work / 1e3,
           100 * (work - ek_body) / ek_body);
    printf("  accounts: E_kin %.1f kJ = brakes %.1f + slip %.1f + rolling %.1f + grade %.1f kJ (%.3f %%)\n", e0 / 1e3,
           o.w_brake_j / 1e3, o.w_slip_j / 1e3, o.w_roll_j / 1e3, o.w_grade_j / 1e3, 100 * (acc - e0) / e0);
    assert_true(fabs(work - ek_body) < 0.01 * ek_body);
    assert_true(fabs(acc - e0) < 0.01 * e0);
    /* the grade did work: m g sin(theta) s */
    assert_true(fabs(o.w_grade_j - dp.mass_kg * AB_DYN_G * sin(th) * o.s_m) < 1e-6 * o.w_grade_j);
}

/* Published orders of magnitude (issue 14): a Type 30 chamber (30 in2) gives
 * about 13 kN at 100 psi; both vehicles' brakes give 10-14 kN m per wheel at
 * full pressure (here: 100 psi). */
static void test_orders_of_magnitude(void **s)
{
    (void)s;
    ab_chamber_params t30 = {.area_m2 = 30 * 0.0254 * 0.0254, .preload_n = 150, .spring_n_m = 1250};
    double f = ab_pushrod_force(&t30, 100 * 6894.757, 0.03);
    printf("  Type 30 at 100 psi: %.1f kN\n", f / 1e3);
    assert_true(f > 12.5e3 && f < 13.5e3);
    const char *v[2] = {"serial", "prototype"};
    for (int i = 0; i < 2; i++) {
        ab_params p;
        ab_dyn_params dp;
        load(v[i], &p, &dp);
        double tf = ab_brake_torque(&dp.front, dp.front.chambers_per_wheel * ab_pushrod_force(&p.front, 100 * 6894.757, 0.0));
        double tr = ab_brake_torque(&dp.rear, dp.rear.chambers_per_wheel * ab_pushrod_force(&p.rear, 100 * 6894.757, 0.0));
        printf("  %-9s torque per wheel at 100 psi: front %.1f kN m, rear %.1f kN m\n", v[i], tf / 1e3, tr / 1e3);
        assert_true(tf > 9e3 && tf < 15e3);
        assert_true(tr > 9e3 && tr < 15e3);
    }
}

/* R13 Annex 4: both vehicles from 60 km/h on a dry road, standard full
 * application: MFDD >= 5.0 m/s^2 and s <= 0.15 v + v^2/130; with either
 * circuit failed (secondary braking, N3 from 40 km/h) MFDD >= 2.2 and
 * s <= 0.15 v + 2 v^2/115. */
static void test_r13_stops(void **s)
{
    (void)s;
    const char *v[2] = {"serial", "prototype"};
    for (int i = 0; i < 2; i++) {
        static ab_params p;
        stop_opts so = {.par = &p, .mode = AB_MODE_PHYSICAL, .v0_m_s = 60 / 3.6, .dt_s = 1e-3, .t_max_s = 60};
        load(v[i], &p, &so.dyn);
        for (int fail = 0; fail <= 2; fail++) {
            stop_result r;
            so.failed_axle = fail;
            so.v0_m_s = (fail ? 40.0 : 60.0) / 3.6;
            if (stop_run(&so, &r, err, sizeof err)) fail_msg("%s", err);
            double lim = fail ? stop_limit_secondary_m(40) : stop_limit_service_m(60);
            double dm = fail ? STOP_R13_SECONDARY_DM : STOP_R13_SERVICE_DM;
            printf("  %-9s %-14s MFDD %.2f m/s2 (>= %.1f), s %.1f m (<= %.1f)\n", v[i],
                   fail == 0 ? "service" : fail == 1 ? "front failed" : "rear failed", r.mfdd_m_s2, dm, r.s_stop_m, lim);
            assert_true(r.stopped);
            assert_true(r.mfdd_m_s2 >= dm);
            assert_true(r.s_stop_m <= lim);
            for (int w = 0; w < AB_N_WHEELS; w++) assert_int_equal(r.ever_locked[w], 0);
        }
    }
}

/* The reference ABS client (bench/abs_ref.h), fresh for each stop, drives the
 * modulators (on), or none does (off). */
static abs_ref g_ecu;
static void abs_client(void *ctx, const ab_dyn_output *d, double dt_s, unsigned sol[AB_N_WHEELS])
{
    abs_ref_step(ctx, d, dt_s, sol);
}
/* stop_opts.on_sample: the supply tanks (gauge), the last sample's at the end */
static void tank_at_stop(void *user, const ab_output *o, const ab_dyn_output *d)
{
    (void)d;
    double *t = user;
    t[0] = o->p_tank_front_pa;
    t[1] = o->p_tank_rear_pa;
}
static void with_abs(stop_opts *so, int on)
{
    abs_ref_init(&g_ecu);
    so->client = on ? abs_client : NULL;
    so->client_ctx = &g_ecu;
}

/* mu = 0.2 (snow curve rescaled): without ABS the wheels lock; with the
 * reference ABS client at 1 ms no wheel locks above 10 km/h, the slip stays
 * below 0.3 and the stop is clearly shorter than on locked wheels (README).
 * The vehicle: the bench's abs road (bench/profiles/snow_mu02.ini: serial,
 * snow rescaled to 0.2, the compressor on as on a driving truck); the same
 * with the compressor off (the tanks alone) for comparison, judged alike. */
static void test_abs_low_mu(void **s)
{
    (void)s;
    static ab_params p;
    stop_opts so = {.par = &p, .mode = AB_MODE_PHYSICAL, .v0_m_s = 60 / 3.6, .dt_s = 1e-3, .t_max_s = 60};
    load(AB_SRC_DIR "/bench/profiles/snow_mu02.ini", &p, &so.dyn);
    assert_true(so.dyn.surface_left == AB_SURF_SNOW && so.dyn.mu_peak == 0.2 && p.compressor.enabled == 1);
    for (int c = 1; c >= 0; c--) {
        p.compressor.enabled = c;
        stop_result plain, abs;
        double tank[2] = {0.0, 0.0};
        with_abs(&so, 0);
        if (stop_run(&so, &plain, err, sizeof err)) fail_msg("%s", err);
        with_abs(&so, 1);
        so.on_sample = tank_at_stop;
        so.user = tank;
        if (stop_run(&so, &abs, err, sizeof err)) fail_msg("%s", err);
        so.on_sample = NULL;
        double slip = 0.0;
        for (int w = 0; w < AB_N_WHEELS; w++) slip = fmax(slip, abs.max_slip[w]);
        printf("  mu 0.2, compressor %s: without ABS s %.1f m, wheels locked %.1f s (%d lock event); with ABS s %.1f m, "
               "max slip %.3f, locked %.2f s, tanks at the stop %.2f / %.2f bar\n",
               c ? "on" : "off", plain.s_stop_m, plain.locked_s[0], plain.lock_events[0], abs.s_stop_m, slip,
               abs.locked_s[0], 1e-5 * tank[0], 1e-5 * tank[1]);
        for (int w = 0; w < AB_N_WHEELS; w++) {
            assert_int_equal(plain.ever_locked[w], 1);
            assert_int_equal(plain.lock_events[w], 1);   /* locked once and stayed locked: no chatter */
            assert_int_equal(abs.ever_locked[w], 0);
            assert_true(abs.max_slip[w] < 0.3);
        }
        assert_true(abs.s_stop_m < 0.85 * plain.s_stop_m);
    }
}

/* The modulator's solenoid delay (dynamics.h) on both edges: a command pulse that
 * reverts within delay_s never reaches the valve, a longer one reaches it whole, delay_s
 * late.  The reference ABS client's shortest re-apply pulse (bench/abs_ref.h) is the
 * shortest one that passes at 1 ms commands: 16 ms for the default 15 ms. */
static void test_solenoid_pulse(void **s)
{
    (void)s;
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    load("serial", &p, &dp);
    assert_true(fabs(dp.mod_delay_s - 0.015) < 1e-12);
    static const int len_ms[] = {1, 5, 14, 15, 16, 17, 20, 30};
    for (size_t i = 0; i < sizeof len_ms / sizeof len_ms[0]; i++) {
        init(&m, &d, &p, &dp, 16.0);
        d.modulators_on = 1;
        ab_dyn_input in;
        memset(&in, 0, sizeof in);
        int open_ms = 0, first = -1;
        for (int k = 0; k < 200; k++) {
            /* held from 0, the inlet commanded open (hold off) from 100 ms for len_ms */
            unsigned hold = k >= 100 && k < 100 + len_ms[i] ? 0u : AB_MOD_HOLD;
            for (int w = 0; w < AB_N_WHEELS; w++)
                in.solenoid[w] = hold;
            ab_dyn_step(&d, &in, 1e-3);
            if (k >= 50 && !(d.sol_act[0] & AB_MOD_HOLD)) {
                open_ms++;
                if (first < 0)
                    first = k;
            }
        }
        int want = len_ms[i] > 15 ? len_ms[i] : 0;
        printf("  a %2d ms command pulse opens the inlet %2d ms (from %d ms after the command)\n", len_ms[i], open_ms,
               first < 0 ? -1 : first - 100);
        assert_int_equal(open_ms, want);
        if (want)
            assert_int_equal(first - 100, 15); /* it opened in the step from 115 ms */
    }
}

/* On a dry road the wheels stay below the peak of mu without ABS (slip
 * < 0.05): an ABS must not intervene there, so with the reference client
 * the stop is as long as without it, up to the modulator node's filling
 * (a few %), and still meets R13's 5.0 m/s^2. */
static void test_abs_dry(void **s)
{
    (void)s;
    static ab_params p;
    stop_opts so = {.par = &p, .mode = AB_MODE_PHYSICAL, .v0_m_s = 60 / 3.6, .dt_s = 1e-3, .t_max_s = 60};
    stop_result plain, abs;
    for (int v = 0; v < 2; v++) {
        load(v ? "prototype" : "serial", &p, &so.dyn);
        with_abs(&so, 0);
        if (stop_run(&so, &plain, err, sizeof err)) fail_msg("%s", err);
        with_abs(&so, 1);
        if (stop_run(&so, &abs, err, sizeof err)) fail_msg("%s", err);
        printf("  %s dry: without ABS s %.2f m, MFDD %.2f m/s2; with ABS s %.2f m, MFDD %.2f m/s2\n", p.name,
               plain.s_stop_m, plain.mfdd_m_s2, abs.s_stop_m, abs.mfdd_m_s2);
        for (int w = 0; w < AB_N_WHEELS; w++) assert_true(plain.max_slip[w] < 0.1);
        assert_true(abs.s_stop_m < 1.05 * plain.s_stop_m);
        assert_true(abs.mfdd_m_s2 >= STOP_R13_SERVICE_DM);
    }
}

/* Bad values in the dynamics sections are reported with file:line by the
 * vehicle parser. */
static void test_bad_input(void **s)
{
    (void)s;
    ab_params p;
    const char *bad[][2] = {
        {"[vehicle]\nbase = serial\n[vehicle_dynamics]\nmass = 3 bar\n",
         "x.ini:4: [vehicle_dynamics]: vehicle_dynamics.mass"},
        {"[vehicle]\nbase = serial\n[front_brake]\ntype = drum\n",
         "x.ini:4: [front_brake]: front_brake.type: 'drum' is not a brake type"},
        {"[vehicle]\nbase = serial\n[road]\nsurface_left = mud\n", "x.ini:4: [road]: road.surface_left: 'mud'"},
        {"[vehicle]\nbase = serial\n[road]\nfriction = 1\n",
         "x.ini:4: [road]: unknown key road.friction (valid: surface_left"},
        {"[vehicle]\nbase = serial\n[vehicle_dynamics]\ngrade = 40 %\n",
         "x.ini:4: [vehicle_dynamics]: vehicle_dynamics.grade: 40 is out of range"},
        {"[vehicle]\nbase = serial\n[road]\nmu_peak = 2\n",
         "x.ini:4: [road]: road.mu_peak: 2 is out of range (valid: 0 .. 1.5"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        assert_int_equal(ab_vehicle_parse(bad[i][0], "x.ini", &p, err, sizeof err), -1);
        if (strncmp(err, bad[i][1], strlen(bad[i][1])) != 0) fail_msg("got '%s', want '%s...'", err, bad[i][1]);
    }
    /* every DP vehicle inherits its base's dynamics */
    ab_dyn_params dp;
    assert_int_equal(ab_dyn_load("DP3", &dp, err, sizeof err), 0);
    assert_int_equal(dp.present, 1);
    assert_true(dp.front.type == AB_ACT_DISC);
    /* [road] mu_peak is optional (the built-in files do not give it) and read from a file */
    assert_true(dp.mu_peak == 0.0);
    const char *path = "/tmp/test_dynamics_mu02.ini";
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("[vehicle]\nbase = serial\n[road]\nsurface_left = snow\nsurface_right = snow\nmu_peak = 0.2\n", f);
    assert_int_equal(fclose(f), 0);
    if (ab_dyn_load(path, &dp, err, sizeof err))
        fail_msg("%s", err);
    assert_true(dp.mu_peak == 0.2 && dp.surface_left == AB_SURF_SNOW);
    remove(path);
}

#else

/* The 1 kHz path: model step plus dynamics step (with modulators and the
 * ABS-like solenoid traffic) allocates nothing. */
static void test_no_heap(void **s)
{
    (void)s;
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    assert_true(alloc_count_works());
    load("serial", &p, &dp);
    init(&m, &d, &p, &dp, 16.0);
    d.modulators_on = 1;
    alloc_count_arm(1);
    for (int k = 0; k < 5000; k++) {
        ab_input in = {.pedal = 1.0};
        ab_model_step(&m, &in, 1e-3);
        ab_output mo;
        ab_model_output(&m, &mo);
        ab_dyn_input di;
        ab_dyn_input_from(&di, &mo);
        for (int w = 0; w < AB_N_WHEELS; w++) di.solenoid[w] = (unsigned)((k / 40 + w) % 3);
        ab_dyn_step(&d, &di, 1e-3);
    }
    alloc_count_arm(0);
    assert_int_equal(alloc_count(), 0);
}

#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
#ifndef DYN_ALLOC_COUNT
        cmocka_unit_test(test_constant_deceleration),
        cmocka_unit_test(test_lock_threshold),
        cmocka_unit_test(test_downhill_stop),
        cmocka_unit_test(test_energy_balance),
        cmocka_unit_test(test_orders_of_magnitude),
        cmocka_unit_test(test_r13_stops),
        cmocka_unit_test(test_solenoid_pulse),
        cmocka_unit_test(test_abs_low_mu),
        cmocka_unit_test(test_abs_dry),
        cmocka_unit_test(test_bad_input),
#else
        cmocka_unit_test(test_no_heap),
#endif
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
