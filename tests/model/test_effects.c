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

static ab_run_result run(const char *vehicle, const char *spec)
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
        ab_pedal_standard(&p, AB_MODE_THESIS, &pd);
    ab_run_result r;
    if (ab_run(&p, AB_MODE_THESIS, &e, n, &pd, 1e-3, 2.0, NULL, NULL, &r, err, sizeof err)) fail_msg("%s", err);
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
    assert_non_null(strstr(err, "valid: lining_wear, leak"));
    assert_int_equal(ab_effect_parse("lining_wear:wear=3mm", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "extra_stroke"));
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke=3 bar", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke=1 m", &e, err, sizeof err), -1);
    assert_non_null(strstr(err, "out of range"));
    assert_int_equal(ab_effect_parse("lining_wear:circuit=middle", &e, err, sizeof err), -1);
    assert_int_equal(ab_effect_parse("lining_wear:extra_stroke", &e, err, sizeof err), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lining_wear), cmocka_unit_test(test_leak), cmocka_unit_test(test_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
