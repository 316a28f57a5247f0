/* Map files: the shipped dbc/airbrake.map binds every model quantity; unit
 * conversion; errors name file:line:column and what is valid. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dbc_fixture.h"
#include "dbc_map.h"

static const dbc_quantity k_in[] = {{"pedal_travel_pct", "%"}, {"pedal_force_n", "N"}, {"fault_id", "1"},
                                    {"fault_target", "1"},     {"fault_enable", "1"},  {"fault_value", "1"},
                                    {"fault_ramp_s", "s"},     {"fault_signal", "1"}};
static const dbc_quantity k_out[] = {
    {"p_front_pa", "Pa"},      {"p_rear_pa", "Pa"},     {"p_22_pa", "Pa"},  {"p_21_pa", "Pa"},  {"p_control_pa", "Pa"},
    {"p_tank_front_pa", "Pa"}, {"p_tank_rear_pa", "Pa"}, {"x_front_m", "m"}, {"x_rear_m", "m"},
};
#define N_IN (sizeof k_in / sizeof k_in[0])
#define N_OUT (sizeof k_out / sizeof k_out[0])


static void test_shipped_map(void **state)
{
    (void)state;
    const char *top = getenv("AIRBRAKE_SOURCE_DIR");
    char path[4096];
    (void)snprintf(path, sizeof path, "%s/dbc/airbrake.map", top ? top : ".");
    dbc_error err = {0};
    dbc_map *m = dbc_map_parse_file(path, g_db, k_in, N_IN, k_out, N_OUT, &err);
    if (!m) {
        fail_msg("%s", err.text);
        return;
    }
    for (size_t i = 0; i < N_IN; i++) {
        if (!dbc_map_find(m, DBC_MAP_INPUT, i)) {
            fail_msg("input %s not bound", k_in[i].name);
        }
    }
    for (size_t i = 0; i < N_OUT; i++) {
        if (!dbc_map_find(m, DBC_MAP_OUTPUT, i)) {
            fail_msg("output %s not bound", k_out[i].name);
        }
    }
    /* first pedal_travel binding is the proprietary one, EBC1 is the fallback */
    const dbc_binding *b = dbc_map_find(m, DBC_MAP_INPUT, 0);
    assert_string_equal(b->msg->name, "HIL_PedalCmd");
    assert_string_equal(m->bindings[1].msg->name, "EBC1");
    /* kPa -> Pa, mm -> m */
    b = dbc_map_find(m, DBC_MAP_OUTPUT, 0);
    assert_string_equal(b->sig->name, "ChamberPressFront");
    assert_true(b->si_per_unit == 1000.0);
    assert_true(dbc_binding_from_si(b, 652800.0) == 652.8);
    b = dbc_map_find(m, DBC_MAP_OUTPUT, 7);
    assert_true(b->si_per_unit == 1e-3);
    assert_true(fabs(dbc_binding_to_si(b, 25.0) - 0.025) < 1e-15);
    dbc_map_free(m);
}

static void test_units(void **state)
{
    (void)state;
    double f = 0;
    char why[200];
    assert_true(dbc_unit_factor("bar", "Pa", &f, why, sizeof why) && f == 1e5);
    assert_true(dbc_unit_factor("mbar", "Pa", &f, why, sizeof why) && f == 100.0);
    assert_true(dbc_unit_factor("MPa", "Pa", &f, why, sizeof why) && f == 1e6);
    /* psi: 0.45359237 * 9.80665 / 0.0254^2, computed independently here */
    assert_true(dbc_unit_factor("psi", "Pa", &f, why, sizeof why) && fabs(f - 0.45359237 * 9.80665 / (0.0254 * 0.0254)) < 1e-9);
    assert_true(dbc_unit_factor("mm", "m", &f, why, sizeof why) && f == 1e-3);
    assert_true(dbc_unit_factor("%", "%", &f, why, sizeof why) && f == 1.0);
    assert_true(dbc_unit_factor("N", "N", &f, why, sizeof why) && f == 1.0);
    /* the units are model/units.h's: every dimension of an output quantity (model/outputs.h) */
    assert_true(dbc_unit_factor("g/s", "kg/s", &f, why, sizeof why) && f == 1e-3);
    assert_true(dbc_unit_factor("g", "kg", &f, why, sizeof why) && f == 1e-3);
    assert_false(dbc_unit_factor("degC", "K", &f, why, sizeof why)); /* an offset is not a factor */
    assert_false(dbc_unit_factor("mm", "Pa", &f, why, sizeof why));
    assert_string_equal(why, "unit \"mm\" cannot be converted to Pa (valid: Pa, kPa, MPa, bar, mbar, psi)");
    assert_false(dbc_unit_factor("", "m", &f, why, sizeof why));
    assert_false(dbc_unit_factor("kPa", "K", &f, why, sizeof why));
    assert_non_null(strstr(why, "'K' is not a supported SI unit"));
}

typedef struct bad {
    const char *text;
    const char *want;
} bad;

static const bad k_bad[] = {
    {"p_front_pa = HIL_Pressures1.ChamberPressFront\n", "m.map:1:1: binding outside a section"},
    {"[outputs]\np_front_pa = HIL_Pressures1.Nope\n", "m.map:2:29: message 'HIL_Pressures1' has no signal 'Nope'"},
    {"[outputs]\np_front_pa = Nope.X\n", "m.map:2:14: message 'Nope' is not in"},
    {"[outputs]\np_fromt_pa = B.BrakePrimaryPressure\n",
     "m.map:2:1: unknown output quantity 'p_fromt_pa' (valid: p_front_pa, p_rear_pa, p_22_pa, p_21_pa,"},
    {"[inputs]\np_front_pa = B.BrakePrimaryPressure\n",
     "m.map:2:1: unknown input quantity 'p_front_pa' (valid: pedal_travel_pct, pedal_force_n, fault_id, fault_target, "
     "fault_enable, fault_value, fault_ramp_s, fault_signal)"},
    {"[outputs]\nx_front_m = B.BrakePrimaryPressure\n", "m.map:2:15: B.BrakePrimaryPressure for 'x_front_m': unit "
                                                        "\"kPa\" cannot be converted to m (valid: m, cm, mm, um)"},
    {"[outputs]\np_front_pa = HIL_Status.Status_ModelRunning\n", "unit \"\" cannot be converted to Pa"},
    {"[outputs]\np_front_pa B.X\n", "m.map:2:12: expected '=' after the quantity name"},
    {"[outputs]\np_front_pa = B\n", "m.map:2:15: expected MESSAGE.SIGNAL after '='"},
    {"[outputs]\np_front_pa = B.BrakePrimaryPressure extra\n", "m.map:2:37: unexpected text after MESSAGE.SIGNAL"},
    {"[output]\n", "m.map:1:2: unknown section [output] (valid: [inputs], [outputs])"},
    {"[outputs\n", "expected ']'"},
    {"[outputs]\np_front_pa = B.BrakePrimaryPressure\np_rear_pa = B.BrakePrimaryPressure\n",
     "m.map:3:13: B.BrakePrimaryPressure is already written by 'p_front_pa' (line 2)"},
    {"[outputs]\n=x\n", "m.map:2:1: expected a quantity name"},
};

static void test_bad_maps(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof k_bad / sizeof k_bad[0]; i++) {
        dbc_error err = {0};
        memset(&err, 0, sizeof err);
        dbc_map *m = dbc_map_parse_string(k_bad[i].text, strlen(k_bad[i].text), "m.map", g_db, k_in, N_IN, k_out,
                                          N_OUT, &err);
        if (m) {
            dbc_map_free(m);
            fail_msg("case %zu accepted: %s", i, k_bad[i].text);
        }
        if (!strstr(err.text, k_bad[i].want)) {
            fail_msg("case %zu: error\n  '%s'\nlacks\n  '%s'", i, err.text, k_bad[i].want);
        }
    }
    dbc_error err = {0};
    assert_null(dbc_map_parse_file("/nonexistent.map", g_db, k_in, N_IN, k_out, N_OUT, &err));
    assert_non_null(strstr(err.text, "/nonexistent.map"));
    /* comments and blank lines are fine; an empty map binds nothing */
    const char *ok = "# c\n; c\n\n[inputs] # x\n\tpedal_force_n = HIL_PedalCmd.PedalForce # y\n";
    dbc_map *m = dbc_map_parse_string(ok, strlen(ok), "ok.map", g_db, k_in, N_IN, k_out, N_OUT, &err);
    if (!m) {
        fail_msg("%s", err.text);
        return;
    }
    assert_int_equal(m->n_bindings, 1);
    assert_int_equal(m->bindings[0].line, 5);
    dbc_map_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_map),
        cmocka_unit_test(test_units),
        cmocka_unit_test(test_bad_maps),
    };
    return cmocka_run_group_tests(tests, setup_default_dbc, teardown_dbc);
}
