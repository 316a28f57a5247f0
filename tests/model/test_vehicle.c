/* test_vehicle — vehicle files: built-ins, units, and every kind of bad input. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "params.h"
#include "units.h"
#include "vehicle.h"

static char err[1024];

static void test_builtins(void **s)
{
    (void)s;
    assert_int_equal(ab_vehicle_builtin_count(), 7);
    const char *names[] = {"serial", "prototype", "DP1", "DP2", "DP3", "DP4", "DP5"};
    for (int i = 0; i < 7; i++) {
        ab_params p;
        if (ab_vehicle_load(names[i], &p, err, sizeof err)) fail_msg("%s", err);
        assert_string_equal(p.name, names[i]);
    }
    /* serial.ini is exactly the built-in default */
    ab_params a, b;
    ab_params_default(&a);
    assert_int_equal(ab_vehicle_load("serial", &b, err, sizeof err), 0);
    for (int i = 0; i < ab_n_params; i++) {
        const ab_param_def *d = &ab_param_table[i];
        if (fabs(ab_param_get(&a, d) - ab_param_get(&b, d)) > 1e-12 * fabs(ab_param_get(&a, d)))
            fail_msg("%s.%s: default %g, serial.ini %g", d->section, d->key, ab_param_get(&a, d), ab_param_get(&b, d));
    }
    /* design points are changes to the prototype (Table 5.5) */
    ab_params dp3, dp5;
    assert_int_equal(ab_vehicle_load("DP3", &dp3, err, sizeof err), 0);
    assert_int_equal(ab_vehicle_load("DP5", &dp5, err, sizeof err), 0);
    assert_true(fabs(dp3.tank_volume_front_m3 - 30e-3) < 1e-12 && fabs(dp3.front.area_m2 - 0.0142) < 1e-12);
    assert_true(fabs(dp5.front.volume_max_m3 - 0.70e-3) < 1e-12 && fabs(dp5.rear.area_m2 - 0.0129) < 1e-12);
}

/* Parses text and expects an error containing every needle. */
static void bad(const char *text, const char *n1, const char *n2)
{
    ab_params p;
    int rc = ab_vehicle_parse(text, "t.ini", &p, err, sizeof err);
    if (rc == 0) fail_msg("accepted: %s", text);
    if (!strstr(err, n1) || (n2 && !strstr(err, n2))) fail_msg("message '%s' lacks '%s' / '%s'", err, n1, n2 ? n2 : "");
}

static void test_errors(void **s)
{
    (void)s;
    const char *hdr = "[vehicle]\nbase = serial\nname = x\n";
    char buf[4096];
#define WITH(body) (snprintf(buf, sizeof buf, "%s%s", hdr, body), buf)
    bad(WITH("[front_chamber]\nareaa = 1 m2\n"), "t.ini:5", "unknown key front_chamber.areaa");
    bad(WITH("[front_chamber]\nareaa = 1 m2\n"), "stroke_max", NULL);            /* lists the valid keys */
    bad(WITH("[front_chamber]\narea = 0.0774 m2\n"), "t.ini:5", "out of range (valid: 0.001 .. 0.05 m2)");
    bad(WITH("[front_chamber]\narea = 15 bar\n"), "unit 'bar' is not a unit of area", "mm2");
    bad(WITH("[front_chamber]\narea = abc\n"), "not a finite number", NULL);
    bad(WITH("[front_chamber]\narea = 1e999\n"), "not a finite number", NULL);
    bad(WITH("[front_chamber]\narea = \n"), "empty value", NULL);
    bad(WITH("[front_chamber]\ncount = 2.5\n"), "whole number", NULL);
    bad(WITH("[front_chamber]\narea = 0.01\narea = 0.02\n"), "t.ini:6", "given twice");
    bad(WITH("[frnt]\narea = 0.01\n"), "unknown section [frnt]", "front_chamber");
    bad(WITH("this is not ini\n"), "t.ini:4", "expected");
    bad(WITH("[front_chamber]\nvolume_max = 0.01 L\n"), "volume_max", "volume0");
    bad("[vehicle]\nname = x\nbase = serial\n", "base must be the first key", NULL);
    bad("[vehicle]\nbase = nosuch\n", "nosuch", "not a built-in vehicle");
    bad("[vehicle]\nname = x\n[supply]\npressure = 7 bar\n", "is missing", "base = serial");
#undef WITH
    /* an over-long line */
    char *big = malloc(10000);
    assert_non_null(big);
    snprintf(big, 10000, "[vehicle]\nbase = serial\nname = x\n[fbv]\npredominance = 0.3");
    size_t n = strlen(big);
    memset(big + n, '0', 5000);
    snprintf(big + n + 5000, 100, " bar\n");
    bad(big, "t.ini:5", "longer than");
    free(big);
    /* binary garbage never crashes */
    char junk[512];
    srand(7);
    for (int k = 0; k < 200; k++) {
        for (size_t i = 0; i < sizeof junk - 1; i++) junk[i] = (char)(1 + rand() % 255);
        junk[sizeof junk - 1] = '\0';
        ab_params p;
        (void)ab_vehicle_parse(junk, "junk", &p, err, sizeof err);
    }
}

static void test_curve_and_effects(void **s)
{
    (void)s;
    ab_params p;
    const char *ok = "[vehicle]\nbase = serial\nname = x\n[fbv_curve]\ntravel = 0, 10, 100 %\npressure = 0, 0.5, 9 bar\n"
                     "force = 0, 1000 N\nforce_pressure = 0, 9 bar\n[effects]\neffect = lining_wear:circuit=front,extra_stroke=2mm\n"
                     "effect = leak:area=0.1mm2\n";
    if (ab_vehicle_parse(ok, "t.ini", &p, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(p.fbv.travel_curve.n, 3);
    assert_true(fabs(p.fbv.travel_curve.x[1] - 0.10) < 1e-15 && fabs(p.fbv.travel_curve.y[2] - 9e5) < 1e-9);
    assert_int_equal(p.fbv.force_curve.n, 2);
    assert_int_equal(p.n_effects, 2);
    assert_string_equal(p.effects[0].def->name, "lining_wear");
    assert_true(fabs(p.effects[0].p[0] - 0.002) < 1e-15);
    /* the vehicle's effects act: the front takes longer with its worn linings */
    static ab_model mm;
    assert_int_equal(ab_model_init(&mm, &p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err), 0);
    assert_int_equal(mm.nfx, 2);
    assert_true(fabs(mm.par.front.stroke_max_m - 0.029) < 1e-12);
    /* a base's effects are inherited */
    const char *hdr = "[vehicle]\nbase = serial\nname = x\n";
    char buf[1024];
#define WITH(body) (snprintf(buf, sizeof buf, "%s%s", hdr, body), buf)
    bad(WITH("[fbv_curve]\ntravel = 0, 50, 100 %\n"), "travel and pressure", "never mixed");
    bad(WITH("[fbv_curve]\npressure = 0, 1 bar\n"), "needs fbv_curve.travel first", NULL);
    bad(WITH("[fbv_curve]\ntravel = 0, 100 %\npressure = 0, 1 bar\npressure = 0, 2 bar\n"), "t.ini:7", "given twice");
    bad(WITH("[fbv_curve]\ntravel = 0, 100\npressure = 0, 1 bar\n"), "give the travel in %", NULL);
    bad(WITH("[fbv_curve]\ntravel = 0, 100 %\npressure = 0, 1, 2 bar\n"), "different number of points", NULL);
    bad(WITH("[fbv_curve]\ntravel = 0, 60, 50 %\npressure = 0, 1, 2 bar\n"), "must increase strictly", NULL);
    bad(WITH("[fbv_curve]\ntravel = 0, 100 %\npressure = 0, 5 kg\n"), "not a unit of pressure", NULL);
    bad(WITH("[fbv_curve]\nslope = 3\n"), "unknown key fbv_curve.slope", "valid: travel");
    bad(WITH("[effects]\neffect = wear\n"), "t.ini:5", "unknown effect 'wear'");
    bad(WITH("[effects]\nfx = leak\n"), "unknown key effects.fx", NULL);
#undef WITH
}

static void test_inherit_name(void **s)
{
    (void)s;
    ab_params p;
    /* A file with only a base inherits everything, its name included. */
    assert_int_equal(ab_vehicle_parse("[vehicle]\nbase = prototype\n", "t.ini", &p, err, sizeof err), 0);
    assert_string_equal(p.name, "prototype");
}

static void test_set_and_units(void **s)
{
    (void)s;
    ab_params p;
    ab_params_default(&p);
    assert_int_equal(ab_param_set(&p, "front_chamber.area=142 cm2", err, sizeof err), 0);
    assert_true(fabs(p.front.area_m2 - 0.0142) < 1e-15);
    assert_int_equal(ab_param_set(&p, "supply.pressure=116 psi", err, sizeof err), 0);
    /* psi = lbf/in^2, computed here independently of model/units.c's table */
    assert_true(fabs(p.supply_pa - 116 * 0.45359237 * 9.80665 / (0.0254 * 0.0254)) < 1e-9);
    assert_int_equal(ab_param_set(&p, "ambient.temperature=25 degC", err, sizeof err), 0);
    assert_true(fabs(p.temperature_k - 298.15) < 1e-12);
    assert_int_equal(ab_param_set(&p, "fbv.orifice_area=15mm2", err, sizeof err), 0);
    assert_true(fabs(p.fbv.orifice_area_m2 - 15e-6) < 1e-18);
    assert_int_equal(ab_param_set(&p, "front_chamber.nope=1", err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown parameter 'front_chamber.nope'"));
    assert_int_equal(ab_param_set(&p, "area=1", err, sizeof err), -1);
    assert_int_equal(ab_param_set(&p, "relay.threshold=-1 bar", err, sizeof err), -1);
    assert_non_null(strstr(err, "out of range"));
}

/* The one unit table (model/units.h): the units the map files and DAQ headers
 * use too, with the same factors there (test_dbc_map, test_measure). */
static void test_unit_table(void **s)
{
    (void)s;
    double sc = 0, off = 0;
    assert_int_equal(ab_unit_find(AB_DIM_PRESSURE, "psi", 0, &sc, &off), 0);
    assert_true(sc == AB_PA_PER_PSI && off == 0);
    assert_true(fabs(AB_PA_PER_PSI - 0.45359237 * 9.80665 / (0.0254 * 0.0254)) < 1e-9);
    assert_int_equal(ab_unit_find(AB_DIM_PRESSURE, "KPA", 1, &sc, &off), 0);
    assert_true(sc == 1e3);
    assert_int_equal(ab_unit_find(AB_DIM_PRESSURE, "KPA", 0, &sc, &off), -1);
    assert_int_equal(ab_unit_find(AB_DIM_TEMPERATURE, "degC", 0, &sc, &off), 0);
    assert_true(sc == 1.0 && off == 273.15);
    assert_int_equal(ab_unit_find(AB_DIM_LENGTH, "bar", 0, &sc, &off), -1);
    assert_int_equal(ab_dim_of_si("Pa"), AB_DIM_PRESSURE);
    assert_int_equal(ab_dim_of_si("%"), AB_DIM_PERCENT);
    assert_int_equal(ab_dim_of_si("kg/s"), AB_DIM_MASS_FLOW);
    assert_int_equal(ab_dim_of_si("kPa"), -1); /* not an SI unit */
    char err[256];
    double v = 0;
    assert_int_equal(ab_parse_quantity("3 daN", AB_DIM_FORCE, &v, err, sizeof err), 0);
    assert_true(v == 30.0);
    assert_int_equal(ab_parse_quantity("250 us", AB_DIM_TIME, &v, err, sizeof err), 0);
    assert_true(fabs(v - 250e-6) < 1e-18);
}

static void test_missing_file(void **s)
{
    (void)s;
    ab_params p;
    assert_int_equal(ab_vehicle_load("/nonexistent/truck.ini", &p, err, sizeof err), -1);
    assert_non_null(strstr(err, "prototype"));
    assert_non_null(strstr(err, "serial"));
    assert_non_null(strstr(err, "No such file"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_builtins),      cmocka_unit_test(test_errors),
        cmocka_unit_test(test_inherit_name),  cmocka_unit_test(test_curve_and_effects),
        cmocka_unit_test(test_set_and_units), cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_unit_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
