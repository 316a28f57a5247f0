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
    assert_non_null(strstr(err, "valid: pipe_friction, line_volume, transport_delay, lining_wear, leak, polytropic, relay_crack"));
    assert_int_equal(ab_effect_parse("lining_wear:wear=3mm", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "extra_stroke"));
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke=3 bar", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke=1 m", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "out of range"));
    assert_int_equal(ab_effect_parse("lining_wear:circuit=middle", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke", &e, err, sizeof err), -1);
}

/* Every registered effect, at its default size, on each circuit, in both
 * modes: it must change the circuit it acts on in the direction its physics
 * says (slower or lower for all but polytropic, whose heat of compression
 * makes the pressure rise faster),
 * and in the physical mode keep the air account (but polytropic, whose
 * n != 1 makes P V = m R T no longer the mass). */
static void test_every_effect(void **s)
{
    (void)s;
    for (int i = 0; i < ab_n_effects; i++) {
        const ab_effect_def *d = ab_effects[i];
        for (int mode = 0; mode <= 1; mode++) {
            for (int circ = 0; circ < 2; circ++) {
                char spec[128];
                /* the thesis's P_th_rv sits 0.08 bar below P_st: a larger crack is refused there */
                snprintf(spec, sizeof spec, "%s:circuit=%s%s", d->name, circ ? "rear" : "front",
                         strcmp(d->name, "relay_crack") == 0 && mode == AB_MODE_THESIS ? ",crack=0.05bar" : "");
                ab_effect_inst e;
                if (ab_effect_parse(spec, &e, err, sizeof err)) fail_msg("%s", err);
                ab_params p;
                assert_int_equal(ab_vehicle_load("prototype", &p, err, sizeof err), 0);
                static ab_model mm;
                if (ab_model_init(&mm, &p, mode, &e, 1, err, sizeof err)) {
                    /* only relay_crack refuses, and only on the front */
                    assert_string_equal(d->name, "relay_crack");
                    assert_int_equal(circ, 0);
                    continue;
                }
                ab_run_result base = run_mode("prototype", NULL, mode), with = run_mode("prototype", spec, mode);
                double b = circ ? base.rear.response_s : base.front.response_s;
                double w = circ ? with.rear.response_s : with.front.response_s;
                double pb = circ ? base.rear.p_final_pa : base.front.p_final_pa;
                double pw = circ ? with.rear.p_final_pa : with.front.p_final_pa;
                printf("[effects] %-8s %-34s response %.4f -> %.4f s, final %.3f -> %.3f bar\n", mode ? "physical" : "thesis",
                       spec, b, w, pb / 1e5, pw / 1e5);
                if (strcmp(d->name, "polytropic") == 0) assert_true(w < b - 1e-3);   /* heat of compression: faster */
                else assert_true(w > b + 1e-3 || pw < pb - 100.0);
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
                    if (fabs(bal - m0) > 1e-3 * m0) fail_msg("%s: air account off by %g kg of %g", spec, bal - m0, m0);
                }
            }
        }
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lining_wear), cmocka_unit_test(test_leak), cmocka_unit_test(test_parse),
        cmocka_unit_test(test_every_effect), cmocka_unit_test(test_pipe_friction_port),
        cmocka_unit_test(test_relay_crack_refused_in_thesis),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
