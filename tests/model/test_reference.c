/* test_reference — the 1 kHz fixed-step solution against a CVODE reference
 * of the same equations (events located by root finding), in both modes;
 * the physical runs include a release and cover the delivery lines (P_21,
 * P_22, short lines with large and small friction).  Prints the error
 * figures; asserts response times within 2 ms (issue 2) and pressures
 * within 1 % of the supply pressure at every 1 ms sample. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <cmocka.h>

#include "effect.h"
#include "ref_cvode.h"
#include "vehicle.h"

#define REF_SAMPLE_S 1e-5
#define DURATION_S 1.5
#define NREF 150001 /* DURATION_S / REF_SAMPLE_S + 1 */
#define NFIX 1501   /* DURATION_S / 1 ms + 1 */

static ab_output ref[NREF], fix[NFIX];
static int nfix;

static void collect(void *user, const ab_output *o)
{
    (void)user;
    if (nfix < NFIX) fix[nfix++] = *o;
}

static double crossing(const ab_output *s, int n, int which, double level)
{
    ab_crossing c;
    ab_crossing_init(&c, level);
    for (int i = 0; i < n; i++) ab_crossing_feed(&c, s[i].t_s, which == 0 ? s[i].p_front_pa : s[i].p_rear_pa);
    return c.t_s;
}

static void compare_fx(const char *vehicle, ab_mode mode, const char *effect)
{
    ab_params p;
    char err[512];
    assert_int_equal(ab_vehicle_load(vehicle, &p, err, sizeof err), 0);
    ab_effect_inst fx;
    int nfx = 0;
    if (effect) { assert_int_equal(ab_effect_parse(effect, &fx, err, sizeof err), 0); nfx = 1; }
    /* The reference integrates the lines with their conductance cap 250
     * times looser (made for a 1 us sub-step instead of 0.25 ms): what it
     * differs by includes what the cap changes, not only the integrator. */
    ab_params pref = p;
    pref.line_substep_s = 1e-6;
    static ab_pedal pd;
    if (mode == AB_MODE_THESIS) ab_pedal_standard(&p, mode, &pd);
    /* physical: full step at 40 ms, released as a step at 1.0 s */
    else assert_int_equal(ab_pedal_parse("ramp:at=0.04,time=0,hold=0.96,release=0", &p, mode, &pd, err, sizeof err), 0);
    int nref = ref_cvode_run(&pref, mode, nfx ? &fx : NULL, nfx, &pd, REF_SAMPLE_S, DURATION_S, ref, NREF, err, sizeof err);
    if (nref < 0) fail_msg("%s", err);
    assert_int_equal(nref, NREF);
    nfix = 0;
    ab_run_result r;
    assert_int_equal(ab_run(&p, mode, nfx ? &fx : NULL, nfx, &pd, 1e-3, DURATION_S, collect, NULL, &r, err, sizeof err), 0);
    assert_int_equal(nfix, NFIX);

    double thr = 0.75 * p.supply_pa;
    double cf = crossing(ref, nref, 0, thr), cr = crossing(ref, nref, 1, thr);
    /* a circuit that never reaches the threshold in either solution agrees */
    double ef = isnan(cf) && isnan(r.front.response_s) ? 0.0 : r.front.response_s + r.front.onset_s - cf;
    double er = isnan(cr) && isnan(r.rear.response_s) ? 0.0 : r.rear.response_s + r.rear.onset_s - cr;
    double maxe[5] = {0}, sum2[5] = {0}, tmax[5] = {0};
    for (int i = 0; i < nfix; i++) {
        const ab_output *a = &fix[i], *b = &ref[i * 100];
        assert_true(fabs(a->t_s - b->t_s) < 1e-9);
        double d[5] = {a->p_front_pa - b->p_front_pa, a->p_rear_pa - b->p_rear_pa, a->p_control_pa - b->p_control_pa,
                       a->p_22_pa - b->p_22_pa, a->p_21_pa - b->p_21_pa};
        for (int k = 0; k < 5; k++) {
            sum2[k] += d[k] * d[k];
            if (fabs(d[k]) > maxe[k]) { maxe[k] = fabs(d[k]); tmax[k] = a->t_s; }
        }
    }
    printf("[reference] %-9s %-8s %s response error front %+.3f ms rear %+.3f ms (1 kHz RK4 minus CVODE)\n", vehicle,
           ab_mode_name(mode), effect ? effect : "", ef * 1e3, er * 1e3);
    const char *nm[5] = {"front", "rear", "control", "P_22", "P_21"};
    for (int k = 0; k < 5; k++)
        printf("[reference] %-9s %-8s %-7s pressure error max %.3f mbar at %.3f s, rms %.3f mbar\n", vehicle,
               ab_mode_name(mode), nm[k],
               maxe[k] / 1e2, tmax[k], sqrt(sum2[k] / nfix) / 1e2);
    assert_true(fabs(ef) <= 2e-3);
    assert_true(fabs(er) <= 2e-3);
    /* 10 mbar: under half the 25 mbar accuracy of the thesis's 0-10 bar
     * sensors (Keller PR-23, 0.25 % FS), so the step never matters against a
     * measurement; observed here up to 2.4 mbar */
    for (int k = 0; k < 5; k++) assert_true(maxe[k] <= 10e2);
}

static void compare(const char *vehicle, ab_mode mode) { compare_fx(vehicle, mode, NULL); }

static void test_serial(void **s) { (void)s; compare("serial", AB_MODE_THESIS); }
static void test_prototype(void **s) { (void)s; compare("prototype", AB_MODE_THESIS); }
static void test_serial_physical(void **s) { (void)s; compare("serial", AB_MODE_PHYSICAL); }
static void test_prototype_physical(void **s) { (void)s; compare("prototype", AB_MODE_PHYSICAL); }
/* a short line with large friction, and one with small friction */
static void test_small_lines(void **s)
{
    (void)s;
    compare_fx("serial", AB_MODE_PHYSICAL, "pipe_friction:circuit=both,k_loss=400,volume=0.02e-3");
    compare_fx("serial", AB_MODE_PHYSICAL, "pipe_friction:circuit=front,k_loss=40,volume=0.02e-3");
    compare_fx("prototype", AB_MODE_PHYSICAL, "pipe_friction:circuit=rear,k_loss=1,volume=0.05e-3");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_serial),
        cmocka_unit_test(test_prototype),
        cmocka_unit_test(test_serial_physical),
        cmocka_unit_test(test_prototype_physical),
        cmocka_unit_test(test_small_lines),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
