/* test_ebs — the EBS deceleration controller (model/ebs.h) closed around the
 * vehicle layer (model/dynamics.h) offline: an XBR-like demand of -3 m/s^2
 * from 80 km/h.  The axle modulators are stood in for by a first-order lag
 * (tau = 0.15 s, an assumption for relay-valve physics with an electrical
 * pilot; not the pneumatic core).  The deceleration must settle within
 * +-0.3 m/s^2 of the demand and stay there until 10 km/h; the time is printed. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <cmocka.h>

#include "dynamics.h"
#include "ebs.h"
#include "vehicle.h"

static char err[1024];

static double run(const char *vehicle, double demand, double *t_settle, double *worst_after, double *overshoot)
{
    static ab_params p;
    static ab_dyn_params dp;
    static ab_model m;
    static ab_dyn d;
    if (ab_vehicle_load(vehicle, &p, err, sizeof err) || ab_dyn_load(vehicle, &dp, err, sizeof err)) fail_msg("%s", err);
    if (ab_model_init(&m, &p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err)) fail_msg("%s", err);
    if (ab_dyn_init(&d, &dp, &p, &m, 80.0 / 3.6, err, sizeof err)) fail_msg("%s", err);
    ab_ebs_params ep;
    ab_ebs_default(&ep);
    ab_ebs e;
    ab_ebs_reset(&e);
    const double dt = 1e-3, tau = 0.15;
    double pa[2] = {0, 0};
    *t_settle = NAN;
    *worst_after = 0.0;
    *overshoot = 0.0;
    double t = 0.0;
    for (int k = 0; k < 60000 && d.out.v_m_s > 10.0 / 3.6; k++, t += dt) {
        double dem[2];
        ab_ebs_step(&e, &ep, demand, d.out.a_m_s2, dt, dem);
        for (int a = 0; a < 2; a++) pa[a] += (dem[a] - pa[a]) * dt / tau;
        ab_dyn_input in = {.p_front_pa = pa[0], .p_rear_pa = pa[1]};
        ab_dyn_step(&d, &in, dt);
        /* first entry into the band; after it, the largest error (must stay in the band) */
        double err_a = fabs(d.out.a_m_s2 - demand);
        if (isnan(*t_settle) && err_a <= 0.3) *t_settle = t;
        if (!isnan(*t_settle)) *worst_after = fmax(*worst_after, err_a);
        *overshoot = fmax(*overshoot, demand - d.out.a_m_s2);   /* braking harder than asked */
    }
    return fabs(d.out.a_m_s2 - demand);
}

static void test_xbr_decel_loop(void **s)
{
    (void)s;
    const char *v[2] = {"serial", "prototype"};
    for (int i = 0; i < 2; i++) {
        double ts, worst, over;
        double fin = run(v[i], -3.0, &ts, &worst, &over);
        printf("  %-9s demand -3.0 m/s^2 from 80 km/h: first within +-0.3 m/s^2 at %.3f s, largest error after that"
               " %.3f, overshoot %.3f, error at 10 km/h %.4f m/s^2\n", v[i], ts, worst, over, fin);
        assert_true(fin < 0.05);
        assert_false(isnan(ts));
        assert_true(ts < 1.5);
        assert_true(worst <= 0.3);
    }
}

/* No demand, no pressure; a positive demand (acceleration) is not the brakes' job. */
static void test_no_demand(void **s)
{
    (void)s;
    ab_ebs_params ep;
    ab_ebs_default(&ep);
    ab_ebs e = {.integ_pa = 1e5};
    double pa[2];
    ab_ebs_step(&e, &ep, 0.5, -1.0, 1e-3, pa);
    assert_true(pa[0] == 0.0 && pa[1] == 0.0 && e.integ_pa == 0.0);
    ab_ebs_step(&e, &ep, -20.0, 0.0, 1e-3, pa);   /* saturates at p_max, no wind-up */
    assert_true(pa[0] == ep.p_max_pa);
    double i0 = e.integ_pa;
    for (int k = 0; k < 1000; k++) ab_ebs_step(&e, &ep, -20.0, 0.0, 1e-3, pa);
    assert_true(e.integ_pa == i0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_xbr_decel_loop),
        cmocka_unit_test(test_no_demand),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
