/* test_effect_guide — docs/effects.md, done exactly as written: a new
 * effect in one file (here inline: return_spring), one registration
 * (ab_effect_register), then `diagnose` fits and ranks it like any other,
 * and the error falls when it is added to data made with it. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "diag.h"
#include "vehicle.h"

/* ---- the guide's example effect (docs/effects.md, step 1) ---- */

/* return_spring — a stiffer chamber return spring (replaced with the wrong
 * part, or a spring-brake section dragging): the push rod needs more
 * pressure before it strokes.  Pre-load += dF on the circuit's chambers.
 * Chamber return springs pre-load at ~100-400 N; a wrong spring adds
 * 100-500 N. */
static const ab_effect_param return_spring_params[] = {
    {"extra_preload", AB_DIM_FORCE, 200.0, 0.0, 1500.0, "added return-spring pre-load per chamber, N", 1},
};

static int return_spring_setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    (void)err;
    (void)errlen;
    if (e->circuit & AB_CIRCUIT_FRONT) par->front.preload_n += e->p[0];
    if (e->circuit & AB_CIRCUIT_REAR) par->rear.preload_n += e->p[0];
    return 0;
}

static const ab_effect_def ab_effect_return_spring = {
    .name = "return_spring",
    .summary = "stiffer chamber return spring: F_PL += extra_preload",
    .params = return_spring_params,
    .n_params = 1,
    .setup = return_spring_setup,
};

/* ---- step 2: register; step 3: diagnose finds it ---- */

static diag_problem P;
static diag_report rep;

static void test_guide(void **s)
{
    (void)s;
    char err[1024];
    assert_int_equal(ab_effect_register(&ab_effect_return_spring, err, sizeof err), 0);
    assert_int_equal(ab_effect_register(&ab_effect_return_spring, err, sizeof err), -1);   /* once only */
    assert_non_null(strstr(err, "already registered"));
    assert_ptr_equal(ab_effect_find("return_spring"), &ab_effect_return_spring);

    ab_effect_inst fx;
    assert_int_equal(ab_effect_parse("return_spring:circuit=front,extra_preload=400N", &fx, err, sizeof err), 0);
    assert_int_equal(ab_vehicle_load("serial", &P.par, err, sizeof err), 0);
    P.mode = AB_MODE_PHYSICAL;
    P.dt_s = 1e-3;
    P.t0_fixed_s = NAN;
    ab_pedal_standard(&P.par, P.mode, &P.pedal);
    diag_synth_opts so;
    diag_synth_defaults(&so);
    measurement m;
    if (diag_synth(&P.par, P.mode, &fx, 1, &P.pedal, &so, &m, err, sizeof err)) fail_msg("%s", err);
    P.m = &m;
    if (diag_prepare(&P, err, sizeof err)) fail_msg("%s", err);
    if (diag_diagnose(&P, &rep, NULL, NULL, err, sizeof err)) fail_msg("%s", err);
    int at = -1;
    for (int i = 0; i < rep.n; i++)
        if (rep.r[i].fx.def == &ab_effect_return_spring && rep.r[i].fx.circuit == AB_CIRCUIT_FRONT) { at = i; break; }
    assert_true(at >= 0);
    if (at < 0) return;
    const diag_rank *r = &rep.r[at];
    printf("  return_spring front 400 N hidden: rank %d of %d, fitted %.1f N, RMSE %.4f -> %.4f bar (best: %s)\n", at + 1,
           rep.n, r->fx.p[0], r->rmse_before_pa / 1e5, r->rmse_after_pa / 1e5, rep.r[0].fx.def->name);
    assert_int_equal(at, 0);
    assert_false(rep.adequate);
    assert_true(r->rmse_after_pa < 0.4 * r->rmse_before_pa);
    assert_true(fabs(r->fx.p[0] - 400.0) < 100.0);
    diag_release(&P);
    meas_free(&m);
}

int main(void)
{
    const struct CMUnitTest t[] = {cmocka_unit_test(test_guide)};
    return cmocka_run_group_tests(t, NULL, NULL);
}
