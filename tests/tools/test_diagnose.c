/* test_diagnose — hidden effects: synthesise a measurement with one effect
 * on (2 kHz, 0.01 bar noise, 0.005 bar quantisation, a pre-trigger offset
 * the tool must find), hide it, and ask diagnose.  For every effect at a
 * realistic size (from its doc comment), on both vehicles:
 *   - the hidden effect ranks first, or the honest ambiguity flag names it
 *     with the best one among the top two;
 *   - its fitted value is within 25 % of the truth, measured from the
 *     parameter's no-effect value (n - 1 for polytropic, the value itself
 *     otherwise);
 *   - the RMSE falls by at least 60 % with it added.
 * With no hidden effect diagnose must say the model is adequate.
 * `test_diagnose` alone runs one case (also in the ASan build); `matrix`
 * all of them and the adequacy checks (plain build only, label no-sanitize). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "diag.h"
#include "vehicle.h"

typedef struct hidden { const char *vehicle, *spec; double null_value; } hidden;

static diag_problem P;
static diag_report rep;
static unsigned g_channels;   /* 0: all six */

static void run(const char *vehicle, const char *spec, unsigned seed, measurement *m)
{
    char err[1024];
    memset(&P, 0, sizeof P);
    assert_int_equal(ab_vehicle_load(vehicle, &P.par, err, sizeof err), 0);
    P.mode = AB_MODE_PHYSICAL;
    P.dt_s = 1e-3;
    P.t0_fixed_s = NAN;
    ab_pedal_standard(&P.par, P.mode, &P.pedal);
    ab_effect_inst fx;
    int nfx = 0;
    if (spec) {
        if (ab_effect_parse(spec, &fx, err, sizeof err)) fail_msg("%s", err);
        nfx = 1;
    }
    diag_synth_opts so;
    diag_synth_defaults(&so);
    so.seed = seed;
    so.channels = g_channels;
    so.pretrigger_s = 0.05 + 0.013 * seed;
    if (diag_synth(&P.par, P.mode, &fx, nfx, &P.pedal, &so, m, err, sizeof err)) fail_msg("%s", err);
    P.m = m;
    if (diag_prepare(&P, err, sizeof err)) fail_msg("%s", err);
    if (diag_diagnose(&P, &rep, NULL, NULL, err, sizeof err)) fail_msg("%s", err);
    /* with nothing hidden, the start of actuation is found within 2 ms
     * (a hidden effect may legitimately move the base model's anchor) */
    if (!spec) assert_true(fabs(rep.base.t0_s - so.pretrigger_s) < 2e-3);
}

static void check_hidden(const hidden *h, unsigned seed)
{
    measurement m;
    run(h->vehicle, h->spec, seed, &m);
    ab_effect_inst truth;
    char err[256];
    assert_int_equal(ab_effect_parse(h->spec, &truth, err, sizeof err), 0);
    int at = -1;
    for (int i = 0; i < rep.n && i < 2; i++)
        if (rep.r[i].fx.def == truth.def && rep.r[i].fx.circuit == truth.circuit) at = i;
    const diag_rank *r = at >= 0 ? &rep.r[at] : NULL;
    char spec[256] = "-";
    if (rep.n) ab_effect_format(&rep.r[0].fx, spec, sizeof spec);
    printf("  %-9s %-44s -> #1 %-60s dBIC %9.0f RMSE %.4f -> %.4f bar%s%s\n", h->vehicle, h->spec, spec,
           rep.n ? rep.r[0].dbic : 0, rep.n ? rep.r[0].rmse_before_pa / 1e5 : 0, rep.n ? rep.r[0].rmse_after_pa / 1e5 : 0,
           rep.ambiguous ? " AMBIGUOUS with " : "", rep.ambiguous ? rep.r[rep.amb_with].fx.def->name : "");
    assert_false(rep.adequate);
    assert_non_null(r);
    if (!r) return;
    if (at == 1) assert_true(rep.ambiguous && rep.amb_with == 1);   /* second only when flagged honestly */
    int k = 0;
    while (!truth.def->params[k].fit) k++;
    double want = truth.p[k] - h->null_value, got = r->fx.p[k] - h->null_value;
    printf("            fitted %s = %.6g (truth %.6g, %+.1f %%), RMSE -%.0f %%\n", truth.def->params[k].name, r->fx.p[k],
           truth.p[k], 100 * (got - want) / want, 100 * (1 - r->rmse_after_pa / r->rmse_before_pa));
    assert_true(fabs(got - want) <= 0.25 * fabs(want));
    assert_true(r->rmse_after_pa <= 0.4 * r->rmse_before_pa);
    diag_release(&P);
    meas_free(&m);
}

static void check_adequate(const char *vehicle)
{
    measurement m;
    run(vehicle, NULL, 11, &m);
    printf("  %-9s no effect: base RMSE %.4f bar, noise %.4f bar, best %s dBIC %.0f RMSE %.4f -> adequate=%d\n", vehicle,
           diag_rmse_pa(&rep.base) / 1e5, P.noise_all_pa / 1e5, rep.n ? rep.r[0].fx.def->name : "-", rep.n ? rep.r[0].dbic : 0,
           rep.n ? rep.r[0].rmse_after_pa / 1e5 : 0, rep.adequate);
    assert_true(rep.adequate);
    assert_true(diag_rmse_pa(&rep.base) < 1.3 * P.noise_all_pa);
    diag_release(&P);
    meas_free(&m);
}

/* realistic sizes: pipe K 30-60, 0.5 L of hose (8 m of 12x1.5), 30 ms
 * (10 m of line), 6 mm of wear, a 0.5 mm2 audible leak, n = 1.25, +0.3 bar
 * relay crack.  serial on the front circuit, prototype on the rear. */
static const hidden cases[] = {
    {"serial", "pipe_friction:circuit=front,k_loss=40", 0},   {"serial", "line_volume:circuit=front,volume=0.5L", 0},
    {"serial", "transport_delay:circuit=front,tau=30ms", 0},  {"serial", "lining_wear:circuit=front,extra_stroke=6mm", 0},
    {"serial", "leak:circuit=front,area=0.5mm2", 0},          {"serial", "polytropic:circuit=front,n=1.25", 1.0},
    {"serial", "relay_crack:circuit=rear,crack=0.3bar", 0},   {"prototype", "pipe_friction:circuit=rear,k_loss=40", 0},
    {"prototype", "line_volume:circuit=rear,volume=0.5L", 0}, {"prototype", "transport_delay:circuit=rear,tau=30ms", 0},
    {"prototype", "lining_wear:circuit=rear,extra_stroke=6mm", 0}, {"prototype", "leak:circuit=rear,area=0.5mm2", 0},
    {"prototype", "polytropic:circuit=rear,n=1.25", 1.0},     {"prototype", "relay_crack:circuit=rear,crack=0.3bar", 0},
};

static void test_matrix(void **s)
{
    (void)s;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) check_hidden(&cases[i], (unsigned)i + 1);
}

static void test_quick(void **s)
{
    (void)s;
    check_hidden(&cases[1], 2);
}

static void test_adequate(void **s)
{
    (void)s;
    check_adequate("serial");
    check_adequate("prototype");
}

/* pipe friction without P_22 / P_21: still told apart from extra volume? */
static void test_pipe_friction_no_port(void **s)
{
    (void)s;
    measurement m;
    g_channels = 1u << MEAS_FRONT | 1u << MEAS_REAR | 1u << MEAS_TANK_F | 1u << MEAS_TANK_R;
    run("serial", "pipe_friction:circuit=front,k_loss=40", 21, &m);
    g_channels = 0;
    assert_true(rep.n > 1);
    printf("  chambers and tanks only: #1 %s (RMSE %.4f), #2 %s (RMSE %.4f)\n", rep.r[0].fx.def->name, rep.r[0].rmse_after_pa / 1e5,
           rep.r[1].fx.def->name, rep.r[1].rmse_after_pa / 1e5);
    assert_string_equal(rep.r[0].fx.def->name, "pipe_friction");
    diag_release(&P);
    meas_free(&m);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest quick[] = {cmocka_unit_test(test_quick)};
    const struct CMUnitTest matrix[] = {cmocka_unit_test(test_matrix), cmocka_unit_test(test_adequate),
                                        cmocka_unit_test(test_pipe_friction_no_port)};
    if (argc > 1 && strcmp(argv[1], "matrix") == 0) return cmocka_run_group_tests(matrix, NULL, NULL);
    return cmocka_run_group_tests(quick, NULL, NULL);
}
