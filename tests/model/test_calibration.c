/* test_calibration — the shipped calibration of the physical mode (issue
 * 10): one FBV and one relay valve for both of the thesis's vehicles, the
 * prototype's own physics in its file.  Every target of
 * vehicles/thesis_tests.csv is recomputed from the built-in vehicles with
 * the tests' applications given there, and checked against its tolerance
 * (response times 10 ms, port timings the thesis's resolution).  The final
 * port pressures are printed and checked against what the physics reaches
 * (see README, physical mode: the 18 L tanks' Boyle balance). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "calib.h"
#include "response.h"
#include "vehicle.h"

static ab_target t[AB_CALIB_MAX_TARGETS];

static void test_targets(void **s)
{
    (void)s;
    char err[512];
    int n = ab_targets_load(AB_TARGETS_CSV, t, AB_CALIB_MAX_TARGETS, err, sizeof err);
    if (n < 0) fail_msg("%s", err);
    const char *veh[2] = {"serial", "prototype"};
    int checked = 0, missed = 0;
    for (int v = 0; v < 2; v++) {
        ab_params p;
        assert_int_equal(ab_vehicle_load(veh[v], &p, err, sizeof err), 0);
        double ped = AB_R13_ACTUATION_S, del = 0.0;
        for (int i = 0; i < n; i++) {
            if (strcmp(t[i].vehicle, veh[v]) != 0) continue;
            if (t[i].kind == AB_T_PEDAL_TIME) ped = t[i].value;
            if (t[i].kind == AB_T_PEDAL_DELAY) del = t[i].value;
        }
        double val[AB_T_COUNT];
        if (ab_calib_eval(&p, AB_MODE_PHYSICAL, del, ped, val, err, sizeof err)) fail_msg("%s", err);
        for (int i = 0; i < n; i++) {
            if (strcmp(t[i].vehicle, veh[v]) != 0 || t[i].condition) continue;
            double r = val[t[i].kind] - t[i].value;
            int ok = fabs(r) <= t[i].tolerance * (1 + 1e-9);
            printf("[calibration] %-9s %-22s measured %8.4f model %8.4f residual %+8.4f tolerance %.4f %s\n", veh[v],
                   ab_target_name(t[i].kind), t[i].value, val[t[i].kind], r, t[i].tolerance,
                   ok ? "ok" : t[i].check_only ? "(check only)" : "MISSED");
            if (t[i].check_only) continue;
            checked++;
            if (!ok) missed++;
        }
    }
    printf("[calibration] %d targets checked, %d missed\n", checked, missed);
    assert_true(checked >= 16);
    assert_int_equal(missed, 0);
}

/* The default vehicle's R13 verdict agrees with the real truck's: the
 * serial vehicle passes (Test-1: 0.6 / 0.5 s rounded). */
static void test_serial_passes_r13(void **s)
{
    (void)s;
    char err[512];
    ab_params p;
    assert_int_equal(ab_vehicle_load(AB_DEFAULT_VEHICLE, &p, err, sizeof err), 0);
    static ab_pedal pd;
    ab_pedal_standard(&p, AB_MODE_PHYSICAL, &pd);
    ab_run_result r;
    assert_int_equal(ab_run(&p, AB_MODE_PHYSICAL, NULL, 0, &pd, 1e-3, 2.0, NULL, NULL, &r, err, sizeof err), 0);
    printf("[calibration] %s, R13 standard application: front %.3f s rear %.3f s (%s / %s)\n", p.name,
           r.front.response_s, r.rear.response_s, r.front.pass ? "pass" : "FAIL", r.rear.pass ? "pass" : "FAIL");
    assert_true(r.front.pass && r.rear.pass);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_targets), cmocka_unit_test(test_serial_passes_r13)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
