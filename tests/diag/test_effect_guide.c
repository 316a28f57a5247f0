/* test_effect_guide — docs/effects.md, done exactly as written.  The four
 * example effects of the page (one per kind: physics node, command, port,
 * measured output) are compiled from the page itself (CMake copies each
 * "/ * model/effects/NAME.c" block into NAME.c, tests/diag/guide_extract.cmake);
 * this test registers them as step 2 says, checks each in both modes the
 * way test_effects checks the shipped ones, and then lets `diagnose` find
 * each one hidden at its test size in synthetic data: the error must fall. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "diag.h"
#include "effect.h"
#include "response.h"
#include "vehicle.h"

/* step 1: the files of the page (built from docs/effects.md) */
extern const ab_effect_def ab_effect_return_spring, ab_effect_pedal_ratio, ab_effect_check_valve, ab_effect_sensor_clip;

static const struct {
    const ab_effect_def *d;
    ab_effect_kind kind;        /* the page's table */
} guide[] = {
    {&ab_effect_return_spring, AB_KIND_PHYSICS},
    {&ab_effect_pedal_ratio, AB_KIND_COMMAND},
    {&ab_effect_check_valve, AB_KIND_PORT},
    {&ab_effect_sensor_clip, AB_KIND_MEASURE},
};
enum { N_GUIDE = sizeof guide / sizeof guide[0] };

static char err[1024];

static int setup_register(void **s)
{
    (void)s;
    /* step 2, second variant: register once at start-up */
    for (int i = 0; i < N_GUIDE; i++)
        if (ab_effect_register(guide[i].d, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
    return 0;
}

static void test_registered(void **s)
{
    (void)s;
    assert_int_equal(ab_effect_register(&ab_effect_return_spring, err, sizeof err), -1);   /* once only */
    assert_non_null(strstr(err, "already registered"));
    for (int i = 0; i < N_GUIDE; i++) {
        const ab_effect_def *d = guide[i].d;
        assert_ptr_equal(ab_effect_find(d->name), d);
        assert_int_equal(ab_effect_kind_of(d), guide[i].kind);
        assert_non_null(d->test_spec);
        ab_effect_inst e;
        if (ab_effect_parse(d->test_spec, &e, err, sizeof err)) fail_msg("%s: %s", d->test_spec, err);
        assert_ptr_equal(e.def, d);
        /* the page says it: the range holds the default, "no effect" where there is one */
        for (int k = 0; k < d->n_params; k++) assert_true(d->params[k].min <= d->params[k].def && d->params[k].def <= d->params[k].max);
    }
}

/* Each example in both modes: it runs, it changes what it should, the
 * measured-output one leaves the physics alone, the others keep the air
 * account (physical mode). */
static void test_both_modes(void **s)
{
    (void)s;
    for (int i = 0; i < N_GUIDE; i++) {
        const ab_effect_def *d = guide[i].d;
        ab_effect_inst e;
        assert_int_equal(ab_effect_parse(d->test_spec, &e, err, sizeof err), 0);
        for (int mode = 0; mode <= 1; mode++) {
            ab_params p;
            assert_int_equal(ab_vehicle_load("serial", &p, err, sizeof err), 0);
            static ab_model a, b;
            if (ab_model_init(&a, &p, mode, NULL, 0, err, sizeof err)) fail_msg("%s", err);
            if (ab_model_init(&b, &p, mode, &e, 1, err, sizeof err)) fail_msg("%s (%s): %s", d->test_spec, ab_mode_name(mode), err);
            static ab_pedal pd;
            ab_pedal_standard(&p, mode, &pd);
            double moved = 0.0, m0 = 0.0;
            ab_output oa, ob;
            ab_model_output(&b, &ob);
            m0 = ob.m_air_kg;
            for (int k = 0; k < 2000; k++) {
                ab_input in = ab_pedal_input(&pd, k * 1e-3);
                ab_model_step(&a, &in, 1e-3);
                ab_model_step(&b, &in, 1e-3);
                ab_model_output(&a, &oa);
                ab_model_output(&b, &ob);
                moved = fmax(moved, fmax(fabs(oa.p_front_pa - ob.p_front_pa), fabs(oa.p_rear_pa - ob.p_rear_pa)));
            }
            printf("  %-8s %-48s [%s] chambers change by up to %.3f bar\n", ab_mode_name(mode), d->test_spec,
                   ab_effect_kind_name(guide[i].kind), moved / 1e5);
            assert_true(moved > 0.05e5);
            if (guide[i].kind == AB_KIND_MEASURE) assert_memory_equal(a.y, b.y, sizeof(double) * AB_Y_CORE);
            else if (mode == AB_MODE_PHYSICAL) {
                double bal = ob.m_air_kg + ob.m_exhausted_kg - ob.m_charged_kg;
                if (fabs(bal - m0) > 1e-3 * m0) fail_msg("%s: air account off by %g kg of %g", d->test_spec, bal - m0, m0);
            }
        }
    }
}

/* step 3/5: hidden at its test size, diagnose finds it and the error falls */
static diag_problem P;
static diag_report rep;

static void test_diagnose_finds(void **s)
{
    (void)s;
    for (int i = 0; i < N_GUIDE; i++) {
        const ab_effect_def *d = guide[i].d;
        ab_effect_inst fx;
        assert_int_equal(ab_effect_parse(d->test_spec, &fx, err, sizeof err), 0);
        memset(&P, 0, sizeof P);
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
        for (int k = 0; k < rep.n && at < 0; k++)
            if (rep.r[k].fx.def == d && rep.r[k].fx.circuit == fx.circuit) at = k;
        if (at < 0) fail_msg("%s: not among the %d candidates", d->test_spec, rep.n);
        const diag_rank *r = &rep.r[at];
        char got[200], best[200];
        ab_effect_format(&r->fx, got, sizeof got);
        ab_effect_format(&rep.r[0].fx, best, sizeof best);
        printf("  %-48s hidden: rank %d of %d, fitted %s, RMSE %.4f -> %.4f bar (best: %s)\n", d->test_spec, at + 1, rep.n,
               got, r->rmse_before_pa / 1e5, r->rmse_after_pa / 1e5, best);
        assert_int_equal(at, 0);
        assert_false(rep.adequate);
        assert_true(r->rmse_after_pa < 0.4 * r->rmse_before_pa);
        assert_true(fabs(r->fx.p[0] - fx.p[0]) < 0.25 * fabs(fx.p[0]));
        diag_release(&P);
        meas_free(&m);
    }
}

int main(void)
{
    const struct CMUnitTest t[] = {cmocka_unit_test(test_registered), cmocka_unit_test(test_both_modes),
                                   cmocka_unit_test(test_diagnose_finds)};
    return cmocka_run_group_tests(t, setup_register, NULL);
}
