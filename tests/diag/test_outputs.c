/* test_outputs.c — the three views of the model's outputs agree with the one
 * table (model/outputs.h): the rt node's output quantities (rt/rt.h), the
 * measurement channels (diag/measure.h) and, field by field, ab_output
 * itself. (The sim CSV header, the third view, is checked whole by
 * tests/tools/cli_test.sh, sim-header.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "measure.h"
#include "outputs.h"
#include "rt.h"

/* every double of ab_output, written by name: not through the table */
static ab_output filled(void)
{
    ab_output o;
    memset(&o, 0, sizeof o);
    o.t_s = 1;
    o.p_front_pa = 2;
    o.p_rear_pa = 3;
    o.p_22_pa = 4;
    o.p_21_pa = 5;
    o.p_control_pa = 6;
    o.p_tank_front_pa = 7;
    o.p_tank_rear_pa = 8;
    o.x_front_m = 9;
    o.x_rear_m = 10;
    o.x_relay_m = 11;
    o.w_front_kg_s = 12;
    o.w_rear_kg_s = 13;
    o.w_control_kg_s = 14;
    o.m_air_kg = 15;
    o.m_exhausted_kg = 16;
    o.m_charged_kg = 17;
    return o;
}

static const struct {
    const char *name, *unit;
    double v;
} fields[] = {
    {"t_s", "s", 1},
    {"p_front_pa", "Pa", 2},
    {"p_rear_pa", "Pa", 3},
    {"p_22_pa", "Pa", 4},
    {"p_21_pa", "Pa", 5},
    {"p_control_pa", "Pa", 6},
    {"p_tank_front_pa", "Pa", 7},
    {"p_tank_rear_pa", "Pa", 8},
    {"x_front_m", "m", 9},
    {"x_rear_m", "m", 10},
    {"x_relay_m", "m", 11},
    {"w_front_kg_s", "kg/s", 12},
    {"w_rear_kg_s", "kg/s", 13},
    {"w_control_kg_s", "kg/s", 14},
    {"m_air_kg", "kg", 15},
    {"m_exhausted_kg", "kg", 16},
    {"m_charged_kg", "kg", 17},
};
enum { N_FIELDS = sizeof fields / sizeof fields[0] };

static void table_is_ab_output(void **state)
{
    (void)state;
    ab_output o = filled();
    assert_int_equal(AB_OUT_COUNT, N_FIELDS); /* every double of ab_output once */
    for (int k = 0; k < AB_OUT_COUNT; k++) {
        int f = -1;
        for (int i = 0; i < N_FIELDS; i++)
            if (strcmp(fields[i].name, ab_outputs[k].name) == 0)
                f = i;
        if (f < 0) {
            fail_msg("output %s is no double of ab_output", ab_outputs[k].name);
            return;
        }
        assert_string_equal(ab_outputs[k].unit, fields[f].unit);
        assert_true(ab_output_value(&o, k) == fields[f].v);
        assert_int_equal(ab_output_find(ab_outputs[k].name), k);
        assert_int_equal(ab_output_find(ab_outputs[k].stem), k);
    }
    assert_int_equal(ab_output_find("p_nowhere_pa"), -1);
}

static void rt_quantities_are_the_table(void **state)
{
    (void)state;
    /* the model's outputs first, in the table's order; the vehicle layer's follow (rt_vehicle.c) */
    assert_int_equal(RT_OUT_MODEL_COUNT, AB_OUT_COUNT);
    assert_true(RT_OUT_COUNT > RT_OUT_MODEL_COUNT);
    for (int k = 0; k < RT_OUT_MODEL_COUNT; k++) {
        assert_string_equal(rt_output_quantities[k].name, ab_outputs[k].name);
        assert_string_equal(rt_output_quantities[k].si_unit, ab_outputs[k].unit);
    }
    /* the names the rt layer's own code uses pick the same outputs */
    assert_string_equal(rt_output_quantities[RT_OUT_P_22].name, "p_22_pa");
    assert_string_equal(rt_output_quantities[RT_OUT_P_TANK_REAR].name, "p_tank_rear_pa");
    assert_string_equal(rt_output_quantities[RT_OUT_T].name, "t_s");
}

static void measurement_channels_are_outputs(void **state)
{
    (void)state;
    ab_output o = filled();
    static const char *const want[MEAS_NCH] = {"p_front_pa", "p_rear_pa",       "p_21_pa",
                                               "p_22_pa",    "p_tank_front_pa", "p_tank_rear_pa"};
    for (int k = 0; k < MEAS_NCH; k++) {
        int q = ab_output_find(meas_ch_name(k)); /* the channel's CSV stem is the sim column's */
        assert_true(q >= 0);
        assert_string_equal(ab_outputs[q].name, want[k]);
        assert_true(meas_ch_value(&o, k) == ab_output_value(&o, q));
        assert_string_equal(ab_outputs[q].unit, "Pa");
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(table_is_ab_output),
        cmocka_unit_test(rt_quantities_are_the_table),
        cmocka_unit_test(measurement_channels_are_outputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
