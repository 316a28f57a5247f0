/* The shipped default database dbc/airbrake.dbc: parses without warnings,
 * carries the J1939 messages at their standard positions, and its bus load
 * stays under 30 % of 500 kbit/s. */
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


static const dbc_message *msg(const char *name)
{
    const dbc_message *m = dbc_find_message(g_db, name);
    if (!m) {
        fail_msg("message %s missing", name);
    }
    return m;
}

static unsigned pgn(const dbc_message *m) { return (m->id >> 8) & 0x3FFFFu; }

static void test_clean(void **state)
{
    (void)state;
    for (size_t i = 0; i < g_db->n_warnings; i++) {
        print_error("warning: %s\n", g_db->warnings[i]);
    }
    assert_int_equal(g_db->n_warnings, 0);
    for (size_t i = 0; i < g_db->n_messages; i++) {
        const dbc_message *m = &g_db->messages[i];
        assert_true(m->extended);
        assert_int_equal(m->dlc_bytes, 8);
        assert_true(m->cycle_time_ms > 0);
        /* the fault command is sent on demand, at most every GenMsgCycleTime */
        /* ... and the controlled pressures also on change (rt.h, "Send on change") */
        assert_string_equal(m->send_type, strcmp(m->name, "HIL_FaultCmd") == 0     ? "IfActive"
                                          : strcmp(m->name, "HIL_Pressures1") == 0 ? "CyclicAndSpontaneous"
                                                                                   : "Cyclic");
        for (size_t k = 0; k < m->n_signals; k++) {
            assert_true(m->signals[k].bytes_needed <= 8);
        }
    }
}

static void test_j1939(void **state)
{
    (void)state;
    const dbc_message *ebc1 = msg("EBC1");
    assert_int_equal(pgn(ebc1), 61441);
    assert_int_equal(ebc1->id >> 26, 6);
    const dbc_signal *s = dbc_find_signal(ebc1, "BrakePedalPosition");
    assert_int_equal(s->start_bit, 8); /* byte 2 in J1939 numbering */
    assert_int_equal(s->length_bits, 8);
    assert_true(s->factor == 0.4);
    const dbc_message *b = msg("B");
    assert_int_equal(pgn(b), 65274);
    assert_int_equal(b->cycle_time_ms, 1000);
    const char *bsig[] = {"BrakeApplicationPressure", "BrakePrimaryPressure", "BrakeSecondaryPressure"};
    for (unsigned i = 0; i < 3; i++) {
        s = dbc_find_signal(b, bsig[i]);
        assert_int_equal(s->start_bit, 8 * i); /* bytes 1, 2, 3 */
        assert_true(s->factor == 4.0);
        assert_string_equal(s->unit, "kPa");
    }
    const dbc_message *air1 = msg("AIR1");
    assert_int_equal(pgn(air1), 65198);
    assert_int_equal(air1->cycle_time_ms, 1000);
    assert_int_equal(dbc_find_signal(air1, "PneumaticSupplyPressure")->start_bit, 0);              /* byte 1 */
    assert_int_equal(dbc_find_signal(air1, "ServiceBrakeCircuit1AirPress")->start_bit, 16);        /* byte 3 */
    assert_int_equal(dbc_find_signal(air1, "ServiceBrakeCircuit2AirPress")->start_bit, 24);        /* byte 4 */
    assert_true(dbc_find_signal(air1, "ServiceBrakeCircuit2AirPress")->factor == 8.0);
    const dbc_attr_value *spn =
        dbc_attr_get(g_db, dbc_find_signal(air1, "ServiceBrakeCircuit1AirPress")->attrs,
                     dbc_find_signal(air1, "ServiceBrakeCircuit1AirPress")->n_attrs, "SPN");
    assert_true(spn && spn->number == 1087.0);
    /* proprietary outputs: PGNs 0xFF00..0xFFFF, fine resolution */
    const char *prop[] = {"HIL_PedalCmd", "HIL_Pressures1", "HIL_Pressures2", "HIL_Strokes",
                          "HIL_Status",   "HIL_FaultCmd",   "HIL_FaultStatus"};
    for (unsigned i = 0; i < 7; i++) {
        unsigned p = pgn(msg(prop[i]));
        assert_true(p >= 0xFF00 && p <= 0xFFFF);
    }
    s = dbc_find_signal(msg("HIL_Pressures1"), "ChamberPressFront");
    assert_true(s->factor * 1000.0 <= 25.0 + 1e-9); /* <= 25 Pa per bit */
    /* a 4-bit rolling counter on the pedal input */
    assert_int_equal(dbc_find_signal(msg("HIL_PedalCmd"), "PedalCmd_Counter")->length_bits, 4);
    assert_int_equal(dbc_find_signal(msg("HIL_FaultCmd"), "FaultCmd_Counter")->length_bits, 4);
}

static void test_bus_load(void **state)
{
    (void)state;
    size_t unc = 9;
    double davis = dbc_bus_load(g_db, 500000.0, DBC_BITS_DAVIS, &unc);
    double cu = dbc_bus_load(g_db, 500000.0, DBC_BITS_CANUTILS, NULL);
    double davis250 = dbc_bus_load(g_db, 250000.0, DBC_BITS_DAVIS, NULL);
    print_message("bus load at 500 kbit/s: %.3f %% (Davis worst case), %.3f %% (can-utils CFL_WORSTCASE); "
                  "at 250 kbit/s: %.3f %%\n",
                  100 * davis, 100 * cu, 100 * davis250);
    assert_int_equal(unc, 0);
    /* By hand: all 8 frames are 8-byte extended = 160 bits (Davis) / 154 bits
     * (can-utils). Frames per second: PedalCmd 100 + EBC1 10 + Pressures1 200
     * + Pressures2 50 + Strokes 20 + Status 50 + B 1 + AIR1 1 + FaultCmd 10
     * (its most) + FaultStatus 2 = 444, and Pressures1's send on change at its most in one second: its
     * bucket 10 + its refill 4 = 458. */
    assert_int_equal(msg("HIL_Pressures1")->spont_burst, 10);
    assert_int_equal(msg("HIL_Pressures1")->spont_rate_per_s, 4);
    assert_int_equal(msg("HIL_Pressures1")->delay_time_ms, 1);
    assert_true(fabs(davis - 458.0 * 160.0 / 500000.0) < 1e-12);
    assert_true(fabs(cu - 458.0 * 154.0 / 500000.0) < 1e-12);
    /* the budget (airbrake.dbc's comment): 30 % at 250 and 500 kbit/s */
    assert_true(davis250 < 0.30);
    assert_true(davis < 0.30);
    assert_true(cu < 0.30);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean),
        cmocka_unit_test(test_j1939),
        cmocka_unit_test(test_bus_load),
    };
    return cmocka_run_group_tests(tests, setup_default_dbc, teardown_dbc);
}
