/* test_diagnose — hidden effects: synthesise a measurement with effects
 * on (2 kHz, 0.01 bar noise, 0.005 bar quantisation, a pre-trigger offset
 * the tool must find), hide them, and ask diagnose.
 *
 * matrix: every effect of the registry (ab_effect_count / ab_effect_at) at
 * its documented test size, on both vehicles:
 *   - the hidden effect is selected (same effect, same circuit), or the
 *     step that selected something else is flagged ambiguous with it;
 *   - the verdict is not "adequate", and the selected model brings the RMSE
 *     to the noise floor (verdict "explained");
 *   - the true value lies within 3.29 standard errors of the fitted one
 *     (the 99.9 % interval); and over the matrix, the number of true values
 *     outside their 95 % intervals must not be improbable for intervals that
 *     really cover 95 %: binomial tail P(X >= misses | n, 0.05) >= 1 % (95 %
 *     intervals miss one value in twenty by design; a fixed share such as
 *     "90 % inside" rejects correct intervals 12 % of the time at n = 24).
 * An effect without a documented test size fails the matrix: a new effect
 * must say how large it is tested.  With no hidden effect the verdict must
 * be "adequate".  Also: two effects at once (both selected), and a
 * miscalibrated vehicle (relay opening at 0.5 bar instead of 6.6 in the
 * thesis mode; a 20 % larger FBV orifice) named as such.
 * `test_diagnose` alone runs the quick cases (also in the ASan build);
 * `matrix` all of them (plain build only, label no-sanitize). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "diag.h"
#include "vehicle.h"

static diag_problem P;
static diag_report rep;
static unsigned g_channels;   /* 0: all six */

/* The effect at its documented test size (ab_effect_def.test_spec). */
static const char *test_spec_of(const ab_effect_def *d) { return d->test_spec; }

static void run_mode(const char *vehicle, ab_mode mode, const char *set, const char *const *specs, int nspec, unsigned seed,
                     measurement *m)
{
    char err[1024];
    memset(&P, 0, sizeof P);
    assert_int_equal(ab_vehicle_load(vehicle, &P.par, err, sizeof err), 0);
    ab_params truth = P.par;
    if (set && ab_param_set(&truth, set, err, sizeof err)) fail_msg("%s", err);
    P.mode = mode;
    P.dt_s = 1e-3;
    P.t0_fixed_s = NAN;
    ab_pedal_standard(&P.par, P.mode, &P.pedal);
    ab_effect_inst fx[4];
    for (int i = 0; i < nspec; i++)
        if (ab_effect_parse(specs[i], &fx[i], err, sizeof err)) fail_msg("%s", err);
    diag_synth_opts so;
    diag_synth_defaults(&so);
    so.seed = seed;
    so.channels = g_channels;
    so.pretrigger_s = 0.05 + 0.013 * seed;
    if (diag_synth(&truth, P.mode, fx, nspec, &P.pedal, &so, m, err, sizeof err)) fail_msg("%s", err);
    P.m = m;
    if (diag_prepare(&P, err, sizeof err)) fail_msg("%s", err);
    if (diag_diagnose_opt(&P, NULL, &rep, NULL, NULL, err, sizeof err)) fail_msg("%s", err);   /* defaults: base parameters too */
    if (!nspec && !set) assert_true(fabs(rep.base.t0_s - so.pretrigger_s) < 2e-3);
}

/* The mode the matrix group runs in ("matrix thesis|physical"; the quick
 * test and the default: physical). */
static ab_mode g_mode = AB_MODE_PHYSICAL;

static void run(const char *vehicle, const char *const *specs, int nspec, unsigned seed, measurement *m)
{
    run_mode(vehicle, g_mode, NULL, specs, nspec, seed, m);
}

static void print_final(const char *label)
{
    printf("  %-56s -> %-11s RMSE %.4f -> %.4f bar (noise %.4f)", label, diag_verdict_name(rep.verdict),
           diag_rmse_pa(&rep.base) / 1e5, rep.rmse_final_pa / 1e5, rep.noise_pa / 1e5);
    for (int i = 0; i < rep.final.ns; i++) {
        char nm[128];
        diag_cand_name(&rep.final.s[i].c, nm, sizeof nm);
        printf("%s%s", i ? " + " : ": ", nm);
    }
    if (rep.ambiguous) {
        char an[128];
        diag_cand_name(&rep.steps[rep.amb_step].alt, an, sizeof an);
        printf(" (ambiguous with %s)", an);
    }
    printf("\n");
}

/* Index of the selected item that is the truth; -1. */
static int selected(const ab_effect_inst *truth)
{
    for (int i = 0; i < rep.final.ns; i++) {
        const diag_cand *c = &rep.final.s[i].c;
        if (!c->vp && c->fx.def == truth->def && c->fx.circuit == truth->circuit) return i;
    }
    return -1;
}

/* The truth named as a step's ambiguous alternative; NULL. */
static const diag_cand *ambiguous_alt(const ab_effect_inst *truth)
{
    for (int i = 0; i < rep.nsteps; i++)
        for (int j = 0; j < rep.steps[i].nalt; j++) {
            const diag_cand *a = &rep.steps[i].alts[j];
            if (!a->vp && a->fx.def == truth->def && a->fx.circuit == truth->circuit)
                return a;
        }
    return NULL;
}

static int named_ambiguous(const ab_effect_inst *truth) { return ambiguous_alt(truth) != NULL; }

static int g_values, g_in95;   /* coverage of the 95 % intervals */

/* The truth of every fitted parameter within 3.29 sigma (counted: inside the 95 % interval). */
static int check_values(const ab_effect_inst *truth, int at)
{
    const diag_sel *s = &rep.final.s[at];
    int ok = 1;
    for (int j = s->tg0; j < s->tg0 + s->ntg; j++) {
        const diag_target *t = &rep.final.tg[j];
        const diag_est *e = &rep.est[j];
        double want = truth->p[t->fx_p];
        const char *pn = truth->def->params[t->fx_p].name;
        if (want == 0.0 && truth->def == ab_effect_find("pipe_friction")) {
            /* 0: the vehicle's line (its diameter; the volume of all its pipes) */
            const ab_line_params *l =
                ab_params_line(&P.par, truth->circuit == AB_CIRCUIT_REAR ? AB_NODE_REAR : AB_NODE_FRONT);
            if (strcmp(pn, "volume") == 0)
                want = 3.14159265358979323846 / 4 * l->diameter_m * l->diameter_m * l->length_m * l->count;
            if (strcmp(pn, "diameter") == 0)
                want = l->diameter_m;
        }
        int in = want >= e->ci_lo && want <= e->ci_hi;
        if (e->ci_hi - e->ci_lo >= 0.9 * (e->hi - e->lo)) {
            /* an interval of (nearly) the whole search range says the data do
             * not determine the value: not a hit */
            printf(
                "            %s = %.6g (truth %.6g): undetermined (95 %% %.6g .. %.6g of %.6g .. %.6g), not counted\n",
                truth->def->params[t->fx_p].name, e->value, want, e->ci_lo, e->ci_hi, e->lo, e->hi);
            continue;
        }
        double z = isfinite(e->sigma) && e->sigma > 0 ? (e->value - want) / e->sigma : INFINITY;
        printf("            %s = %.6g (truth %.6g, z = %+.2f), 95 %% %.6g .. %.6g %s%s\n", truth->def->params[t->fx_p].name,
               e->value, want, z, e->ci_lo, e->ci_hi, in ? "contains it" : "misses it", e->at_bound ? " AT BOUND" : "");
        g_values++;
        g_in95 += in;
        ok &= fabs(z) <= 3.29 && !e->at_bound;
    }
    return ok;
}

/* One hidden effect; returns 1 when every check holds (all asserted at the end). */
static int hidden_ok(const char *vehicle, const char *spec, unsigned seed)
{
    measurement m;
    run(vehicle, &spec, 1, seed, &m);
    ab_effect_inst truth;
    char err[256], label[200];
    assert_int_equal(ab_effect_parse(spec, &truth, err, sizeof err), 0);
    snprintf(label, sizeof label, "%s %s", vehicle, spec);
    print_final(label);
    int at = selected(&truth), ok = 1;
    if (at < 0 && !named_ambiguous(&truth)) { printf("            MISS: not selected\n"); ok = 0; }
    if (rep.verdict != DIAG_EXPLAINED) { printf("            MISS: verdict %s\n", diag_verdict_name(rep.verdict)); ok = 0; }
    if (at >= 0) ok &= check_values(&truth, at);
    diag_release(&P);
    meas_free(&m);
    return ok;
}

/* P(X >= k) for X ~ Binomial(n, p). */
static double binomial_tail(int n, int k, double p)
{
    double below = 0, term = pow(1 - p, n);   /* P(X = 0) */
    for (int i = 0; i < k; i++) {
        below += term;
        term *= (double)(n - i) / (double)(i + 1) * p / (1 - p);
    }
    return 1 - below;
}

/* An effect's test size may not exist in every mode (relay_crack +0.3 bar
 * lifts the thesis mode's P_th_rv above P_st: refused by ab_model_init,
 * with the reason printed); such a case is skipped and said so. */
static int valid_in_mode(const char *spec)
{
    static ab_model vm;
    ab_params par;
    ab_effect_inst fx;
    char err[512];
    if (ab_vehicle_load("serial", &par, err, sizeof err) || ab_effect_parse(spec, &fx, err, sizeof err) ||
        ab_model_init(&vm, &par, g_mode, &fx, 1, err, sizeof err) == 0)
        return 1;   /* (a spec that does not parse fails in hidden_ok) */
    printf("  %s: skipped in the %s mode: %s\n", spec, ab_mode_name(g_mode), err);
    return 0;
}

static void test_matrix(void **s)
{
    (void)s;
    int n = 0, good = 0, skipped = 0;
    const char *veh[2] = {"serial", "prototype"};
    for (int i = 0; i < ab_effect_count(); i++) {
        const ab_effect_def *d = ab_effect_at(i);
        const char *spec = test_spec_of(d);
        if (!spec) { printf("  %s: no documented test size: FAIL\n", d->name); n++; continue; }
        if (!valid_in_mode(spec)) { skipped++; continue; }
        for (int v = 0; v < 2; v++) {
            n++;
            good += hidden_ok(veh[v], spec, (unsigned)(2 * i + v + 1));
        }
    }
    int miss = g_values - g_in95;
    double tail = binomial_tail(g_values, miss, 0.05);
    printf("matrix (%s mode): %d effects skipped as not valid there (printed above)\n", ab_mode_name(g_mode), skipped);
    printf("matrix: %d of %d cases pass; %d of %d true values inside their 95 %% intervals (P(>= %d misses) = %.3f)\n", good, n,
           g_in95, g_values, miss, tail);
    assert_int_equal(good, n);
    assert_true(tail >= 0.01);
}

static void test_quick(void **s)
{
    (void)s;
    assert_true(hidden_ok("serial", "line_volume:circuit=front,volume=0.5L", 2));
}

static void check_adequate(const char *vehicle, unsigned seed)
{
    measurement m;
    run(vehicle, NULL, 0, seed, &m);
    print_final(vehicle);
    assert_int_equal(rep.verdict, DIAG_ADEQUATE);
    assert_int_equal(rep.final.ns, 0);
    diag_release(&P);
    meas_free(&m);
}

static void test_adequate(void **s)
{
    (void)s;
    for (unsigned seed = 11; seed < 14; seed++) {
        check_adequate("serial", seed);
        check_adequate("prototype", seed);
    }
}

/* two effects at once: both selected, error at the noise */
static void test_pair(void **s)
{
    (void)s;
    /* a later relay: relay_crack in the physical mode; in the thesis mode its
     * threshold already sits near P_st, so the relay opens earlier there */
    const char *specs[2] = {"line_volume:circuit=front,volume=0.5L",
                            g_mode == AB_MODE_THESIS ? "relay_opening:circuit=rear,pressure=5bar"
                                                     : "relay_crack:circuit=rear,crack=0.3bar"};
    measurement m;
    run("serial", specs, 2, 5, &m);
    print_final(specs[1]);
    for (int i = 0; i < 2; i++) {
        ab_effect_inst t;
        char err[256];
        assert_int_equal(ab_effect_parse(specs[i], &t, err, sizeof err), 0);
        int at = selected(&t);
        /* relay_crack and the vehicle's relay.crack are one physics: either, flagged ambiguous */
        assert_true(at >= 0 || named_ambiguous(&t));
        if (at >= 0) assert_true(check_values(&t, at));
    }
    assert_int_equal(rep.verdict, DIAG_EXPLAINED);
    assert_true(rep.nsteps >= 2);
    assert_true(rep.steps[1].rmse_pa < rep.steps[0].rmse_pa);   /* the error falls */
    diag_release(&P);
    meas_free(&m);
}

/* a pair whose greedy first step is wrong: worn front linings and a rear
 * leak both slow the rise, and a line volume on both circuits explains more
 * of it than either; forward selection then patches the rear (tank leak,
 * polytropic) and ends at ~4x the noise.  The exchanges (diag.c,
 * select_exchange) must find both effects, at the noise, values inside
 * their intervals.  Physical mode, also in the thesis-mode run. */
static void test_pair_exchange(void **s)
{
    (void)s;
    const char *specs[2] = {"lining_wear:circuit=front,extra_stroke=6mm", "leak:circuit=rear,area=0.4mm2"};
    measurement m;
    run_mode("serial", AB_MODE_PHYSICAL, NULL, specs, 2, 5, &m);
    print_final("lining_wear front + leak rear (physical)");
    int swaps = 0;
    for (int i = 0; i < rep.nsteps; i++)
        swaps += rep.steps[i].op == 2;
    printf("            %d steps, %d exchanges\n", rep.nsteps, swaps);
    for (int i = 0; i < 2; i++) {
        ab_effect_inst t;
        char err[256];
        assert_int_equal(ab_effect_parse(specs[i], &t, err, sizeof err), 0);
        int at = selected(&t);
        assert_true(at >= 0);
        assert_true(check_values(&t, at));
    }
    assert_int_equal(rep.final.ns, 2);
    assert_int_equal(rep.verdict, DIAG_EXPLAINED);
    diag_release(&P);
    meas_free(&m);
}

/* A dead time in a dead zone: in the thesis mode the front valve waits
 * for the relay (P_rv > P_FBV), so 8 ms of front dead time move the front by
 * 1.6 ms only and 5 ms by nothing: the delay's fit finds the valley at the
 * end of the zone (FIT_EDGE), selected or named as the ambiguous
 * alternative of the front channels' skew that reads the same. */
static void test_dead_zone_delay(void **s)
{
    (void)s;
    if (g_mode != AB_MODE_THESIS) {
        skip();
    } /* the zone is the thesis convention's */
    /* 8 ms: 1.6 ms of the front moved; 7.2 ms: 0.8 ms, the base model already
     * at 1.04x the noise, structured (DIAG_SIGNIFICANT_EXCESS) */
    const char *specs[2] = {"transport_delay:circuit=front,tau=8ms", "transport_delay:circuit=front,tau=7.2ms"};
    const double truth[2] = {8e-3, 7.2e-3};
    const unsigned seeds[2] = {11, 3};
    for (int k = 0; k < 2; k++) {
        measurement m;
        run_mode("serial", AB_MODE_THESIS, NULL, &specs[k], 1, seeds[k], &m);
        print_final(specs[k]);
        ab_effect_inst t;
        char err[256];
        assert_int_equal(ab_effect_parse(specs[k], &t, err, sizeof err), 0);
        double tau = NAN;
        int at = selected(&t);
        const diag_cand *alt = at >= 0 ? NULL : ambiguous_alt(&t);
        if (at >= 0)
            tau = rep.final.s[at].c.fx.p[0];
        else if (alt)
            tau = alt->fx.p[0];
        printf("            transport_delay on front: tau = %.4g ms (truth %.4g ms)%s\n", tau * 1e3, truth[k] * 1e3,
               at >= 0 ? "" : ", the ambiguous alternative");
        assert_true(fabs(tau - truth[k]) <= 0.3e-3);
        assert_int_equal(rep.verdict, DIAG_EXPLAINED);
        diag_release(&P);
        meas_free(&m);
    }
}

/* a miscalibrated vehicle: the base parameter is named with its value */
static void check_calibration(ab_mode mode, const char *set, const char *name, double want)
{
    measurement m;
    run_mode("serial", mode, set, NULL, 0, 7, &m);
    print_final(set);
    int found = 0;
    for (int i = 0; i < rep.final.ns; i++) {
        const diag_cand *c = &rep.final.s[i].c;
        char nm[128];
        diag_cand_name(c, nm, sizeof nm);
        if (c->vp && strcmp(nm, name) == 0) {
            found = 1;
            printf("            %s = %.6g (truth %.6g)\n", nm, c->value, want);
            assert_true(fabs(c->value - want) <= 0.03 * want);
        }
    }
    /* an effect that expresses the same physics (relay_opening) may be
     * selected instead, with the parameter flagged as the equal alternative */
    for (int i = 0; i < rep.nsteps && !found; i++)
        for (int j = 0; j < rep.steps[i].nalt; j++) {
            char nm[128];
            diag_cand_name(&rep.steps[i].alts[j], nm, sizeof nm);
            if (rep.steps[i].alts[j].vp && strcmp(nm, name) == 0) {
                found = 1;
                printf("            %s = %.6g (truth %.6g), the ambiguous alternative\n", nm, rep.steps[i].alts[j].value, want);
                assert_true(fabs(rep.steps[i].alts[j].value - want) <= 0.03 * want);
            }
        }
    assert_true(found);
    assert_int_not_equal(rep.verdict, DIAG_ADEQUATE);
    diag_release(&P);
    meas_free(&m);
}

static void test_calibration(void **s)
{
    (void)s;
    if (g_mode == AB_MODE_THESIS) check_calibration(AB_MODE_THESIS, "relay.threshold=0.5bar", "relay.threshold", 0.5e5);
    /* the physical mode's FBV seat (inlet_area; orifice_area is the thesis mode's) */
    else check_calibration(AB_MODE_PHYSICAL, "fbv.inlet_area=25mm2", "fbv.inlet_area", 25e-6);
}

/* pipe friction without P_22 / P_21: still told apart from extra volume? */
static void test_pipe_friction_no_port(void **s)
{
    (void)s;
    measurement m;
    g_channels = 1u << MEAS_FRONT | 1u << MEAS_REAR | 1u << MEAS_TANK_F | 1u << MEAS_TANK_R;
    const char *spec = "pipe_friction:circuit=front,k_loss=40";
    run("serial", &spec, 1, 21, &m);
    g_channels = 0;
    print_final("chambers and tanks only: pipe_friction front");
    ab_effect_inst t;
    char err[256];
    assert_int_equal(ab_effect_parse(spec, &t, err, sizeof err), 0);
    assert_true(selected(&t) >= 0 || named_ambiguous(&t));
    diag_release(&P);
    meas_free(&m);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest quick[] = {cmocka_unit_test(test_quick)};
    const struct CMUnitTest matrix[] = {cmocka_unit_test(test_matrix),
                                        cmocka_unit_test(test_adequate),
                                        cmocka_unit_test(test_pair),
                                        cmocka_unit_test(test_pair_exchange),
                                        cmocka_unit_test(test_dead_zone_delay),
                                        cmocka_unit_test(test_calibration),
                                        cmocka_unit_test(test_pipe_friction_no_port)};
    if (argc > 1 && strcmp(argv[1], "matrix") == 0) {
        if (argc > 2 && ab_mode_parse(argv[2], &g_mode)) {
            fprintf(stderr, "test_diagnose: unknown mode '%s' (valid: thesis, physical)\n", argv[2]);
            return 2;
        }
        printf("matrix in the %s mode\n", ab_mode_name(g_mode));
        return cmocka_run_group_tests(matrix, NULL, NULL);
    }
    return cmocka_run_group_tests(quick, NULL, NULL);
}
