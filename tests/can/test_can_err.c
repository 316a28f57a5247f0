/* Error-frame decoding and construction (can/socketcan_err.c): pure
 * functions, tested on frames crafted byte by byte from <linux/can/error.h>. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <errno.h>
#include <linux/can/error.h>
#include <string.h>

#include "socketcan.h"

static struct can_frame err_frame(canid_t classes, const uint8_t data[8])
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = CAN_ERR_FLAG | classes;
    f.len = CAN_ERR_DLC;
    if (data != NULL)
        memcpy(f.data, data, 8);
    return f;
}

static void test_rejects_data_frame_and_null(void **state)
{
    (void)state;
    struct can_err_counters c, zero;
    memset(&c, 0, sizeof c);
    memset(&zero, 0, sizeof zero);
    struct can_frame f = { .can_id = 0x18F001FE | CAN_EFF_FLAG, .len = 8 };
    errno = 0;
    assert_int_equal(can_err_decode(&f, &c), -1);
    assert_int_equal(errno, EINVAL);
    assert_memory_equal(&c, &zero, sizeof c);
    assert_int_equal(can_err_decode(NULL, &c), -1);
    assert_int_equal(can_err_decode(&f, NULL), -1);
}

static void test_bus_off(void **state)
{
    (void)state;
    struct can_err_counters c;
    memset(&c, 0, sizeof c);
    struct can_frame f = err_frame(CAN_ERR_BUSOFF, NULL);
    assert_int_equal(f.can_id, 0x20000040); /* as candump shows it (docs/can-notes.md) */
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.frames, 1);
    assert_int_equal(c.bus_off, 1);
    assert_int_equal(c.controller, 0);
    assert_int_equal(c.state, CAN_BUS_STATE_BUS_OFF);
    assert_string_equal(can_bus_state_name(c.state), "bus-off");
}

static void test_controller_states_and_counters(void **state)
{
    (void)state;
    struct can_err_counters c;
    memset(&c, 0, sizeof c);
    const uint8_t warn[8] = { 0, CAN_ERR_CRTL_RX_WARNING, 0, 0, 0, 0, 97, 3 };
    struct can_frame f = err_frame(CAN_ERR_CRTL | CAN_ERR_CNT, warn);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.error_warning, 1);
    assert_int_equal(c.error_passive, 0);
    assert_int_equal(c.state, CAN_BUS_STATE_WARNING);
    assert_true(c.counters_valid);
    assert_int_equal(c.tx_error_count, 97);
    assert_int_equal(c.rx_error_count, 3);

    const uint8_t pass[8] = { 0, CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 130, 4 };
    f = err_frame(CAN_ERR_CRTL | CAN_ERR_CNT, pass);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.error_passive, 1);
    assert_int_equal(c.error_warning, 2); /* the frame carries both bits */
    assert_int_equal(c.state, CAN_BUS_STATE_PASSIVE); /* passive beats warning */
    assert_int_equal(c.tx_error_count, 130);

    const uint8_t ovf[8] = { 0, CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW, 0, 0, 0, 0, 0, 0 };
    f = err_frame(CAN_ERR_CRTL, ovf);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.rx_overflow, 1);
    assert_int_equal(c.tx_overflow, 1);
    assert_int_equal(c.state, CAN_BUS_STATE_PASSIVE); /* overflow says nothing of state */
    assert_int_equal(c.tx_error_count, 130);          /* no CAN_ERR_CNT: kept */

    const uint8_t act[8] = { 0, CAN_ERR_CRTL_ACTIVE, 0, 0, 0, 0, 0, 0 };
    f = err_frame(CAN_ERR_CRTL, act);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.back_to_active, 1);
    assert_int_equal(c.state, CAN_BUS_STATE_ACTIVE);
    assert_int_equal(c.controller, 4);
    assert_int_equal(c.frames, 4);
}

static void test_other_classes(void **state)
{
    (void)state;
    struct can_err_counters c;
    memset(&c, 0, sizeof c);
    const uint8_t d[8] = { 17, 0, CAN_ERR_PROT_BIT0 | CAN_ERR_PROT_TX, CAN_ERR_PROT_LOC_ACK,
                           CAN_ERR_TRX_CANL_SHORT_TO_GND, 0, 0, 0 };
    struct can_frame f = err_frame(CAN_ERR_LOSTARB | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
                                       CAN_ERR_TX_TIMEOUT | CAN_ERR_BUSERROR,
                                   d);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.frames, 1);
    assert_int_equal(c.lost_arbitration, 1);
    assert_int_equal(c.last_lostarb_bit, 17);
    assert_int_equal(c.protocol, 1);
    assert_int_equal(c.last_prot_type, CAN_ERR_PROT_BIT0 | CAN_ERR_PROT_TX);
    assert_int_equal(c.last_prot_location, CAN_ERR_PROT_LOC_ACK);
    assert_int_equal(c.transceiver, 1);
    assert_int_equal(c.last_trx_status, CAN_ERR_TRX_CANL_SHORT_TO_GND);
    assert_int_equal(c.ack, 1);
    assert_int_equal(c.tx_timeout, 1);
    assert_int_equal(c.bus_error, 1);
    assert_int_equal(c.bus_off, 0);
    assert_int_equal(c.restarted, 0);
    assert_false(c.counters_valid);
    assert_int_equal(c.state, CAN_BUS_STATE_UNKNOWN); /* none of these is a state */
}

static void test_bus_off_then_restart(void **state)
{
    (void)state;
    struct can_err_counters c;
    memset(&c, 0, sizeof c);
    const uint8_t pass[8] = { 0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 0, 0 };
    /* one frame with bus-off and passive: bus-off wins */
    struct can_frame f = err_frame(CAN_ERR_BUSOFF | CAN_ERR_CRTL, pass);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.state, CAN_BUS_STATE_BUS_OFF);
    assert_int_equal(c.error_passive, 1);
    f = err_frame(CAN_ERR_RESTARTED, NULL);
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.restarted, 1);
    assert_int_equal(c.state, CAN_BUS_STATE_ACTIVE);
    assert_int_equal(c.bus_off, 1);
}

static void test_short_frame_counts_classes_ignores_data(void **state)
{
    (void)state;
    struct can_err_counters c;
    memset(&c, 0, sizeof c);
    const uint8_t pass[8] = { 9, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 200, 200 };
    struct can_frame f = err_frame(CAN_ERR_CRTL | CAN_ERR_LOSTARB | CAN_ERR_CNT, pass);
    f.len = 2; /* data[1] is inside len, but an error frame must have 8 */
    assert_int_equal(can_err_decode(&f, &c), 0);
    assert_int_equal(c.malformed, 1);
    assert_int_equal(c.controller, 1);
    assert_int_equal(c.lost_arbitration, 1);
    assert_int_equal(c.error_passive, 0);
    assert_int_equal(c.last_lostarb_bit, 0);
    assert_false(c.counters_valid);
    assert_int_equal(c.state, CAN_BUS_STATE_UNKNOWN);
}

/* Every kind builds an error frame that decodes to the counter it names. */
static void test_build_roundtrip(void **state)
{
    (void)state;
    for (int k = 0; k < (int)CAN_ERRK_COUNT; k++) {
        struct can_frame f;
        memset(&f, 0xAA, sizeof f);
        assert_int_equal(can_err_frame_build((enum can_err_kind)k, 21, &f), 0);
        assert_true((f.can_id & CAN_ERR_FLAG) != 0);
        assert_int_equal(f.can_id & CAN_EFF_FLAG, 0);
        assert_int_equal(f.len, CAN_ERR_DLC);
        assert_int_equal(f.data[5], 0);
        struct can_err_counters c;
        memset(&c, 0, sizeof c);
        assert_int_equal(can_err_decode(&f, &c), 0);
        assert_int_equal(c.frames, 1);
        assert_int_equal(c.malformed, 0);
        switch ((enum can_err_kind)k) {
        case CAN_ERRK_BUSOFF:
            assert_int_equal(f.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
            assert_int_equal(c.bus_off, 1);
            assert_int_equal(c.state, CAN_BUS_STATE_BUS_OFF);
            break;
        case CAN_ERRK_PASSIVE:
            assert_int_equal(c.error_passive, 1);
            assert_int_equal(c.state, CAN_BUS_STATE_PASSIVE);
            assert_int_equal(c.tx_error_count, 128);
            assert_int_equal(c.rx_error_count, 128);
            break;
        case CAN_ERRK_WARNING:
            assert_int_equal(c.error_warning, 1);
            assert_int_equal(c.error_passive, 0);
            assert_int_equal(c.state, CAN_BUS_STATE_WARNING);
            assert_int_equal(c.tx_error_count, 96);
            break;
        case CAN_ERRK_ACTIVE:
            assert_int_equal(c.back_to_active, 1);
            assert_int_equal(c.state, CAN_BUS_STATE_ACTIVE);
            assert_true(c.counters_valid);
            assert_int_equal(c.tx_error_count, 0);
            break;
        case CAN_ERRK_RESTARTED:
            assert_int_equal(c.restarted, 1);
            assert_int_equal(c.state, CAN_BUS_STATE_ACTIVE);
            break;
        case CAN_ERRK_LOSTARB:
            assert_int_equal(c.lost_arbitration, 1);
            assert_int_equal(c.last_lostarb_bit, 21);
            break;
        case CAN_ERRK_PROT:
            assert_int_equal(c.protocol, 1);
            assert_int_equal(c.last_prot_type, CAN_ERR_PROT_STUFF);
            assert_int_equal(c.last_prot_location, CAN_ERR_PROT_LOC_DATA);
            break;
        case CAN_ERRK_TRX:
            assert_int_equal(c.transceiver, 1);
            assert_int_equal(c.last_trx_status, CAN_ERR_TRX_CANH_NO_WIRE);
            break;
        case CAN_ERRK_ACK: assert_int_equal(c.ack, 1); break;
        case CAN_ERRK_TX_TIMEOUT: assert_int_equal(c.tx_timeout, 1); break;
        case CAN_ERRK_RX_OVERFLOW:
            assert_int_equal(c.rx_overflow, 1);
            assert_int_equal(c.state, CAN_BUS_STATE_UNKNOWN);
            break;
        case CAN_ERRK_COUNT: fail(); break;
        }
        if (k != CAN_ERRK_LOSTARB)
            assert_int_equal(f.data[0], 0); /* arg only used by lostarb */
    }
    struct can_frame f;
    assert_int_equal(can_err_frame_build(CAN_ERRK_COUNT, 0, &f), -1);
    assert_int_equal(errno, EINVAL);
    assert_int_equal(can_err_frame_build(CAN_ERRK_BUSOFF, 0, NULL), -1);
}

static void test_kind_names(void **state)
{
    (void)state;
    for (int k = 0; k < (int)CAN_ERRK_COUNT; k++) {
        const char *name = can_err_kind_name((enum can_err_kind)k);
        assert_non_null(name);
        enum can_err_kind back = CAN_ERRK_COUNT;
        assert_int_equal(can_err_kind_parse(name, &back), 0);
        assert_int_equal(back, k);
    }
    assert_string_equal(can_err_kind_name(CAN_ERRK_BUSOFF), "bus-off");
    assert_null(can_err_kind_name(CAN_ERRK_COUNT));
    enum can_err_kind k;
    errno = 0;
    assert_int_equal(can_err_kind_parse("busoff", &k), -1);
    assert_int_equal(errno, EINVAL);
    assert_int_equal(can_err_kind_parse(NULL, &k), -1);
    assert_string_equal(can_bus_state_name(CAN_BUS_STATE_UNKNOWN), "unknown");
    assert_string_equal(can_bus_state_name(CAN_BUS_STATE_PASSIVE), "error-passive");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rejects_data_frame_and_null),
        cmocka_unit_test(test_bus_off),
        cmocka_unit_test(test_controller_states_and_counters),
        cmocka_unit_test(test_other_classes),
        cmocka_unit_test(test_bus_off_then_restart),
        cmocka_unit_test(test_short_frame_counts_classes_ignores_data),
        cmocka_unit_test(test_build_roundtrip),
        cmocka_unit_test(test_kind_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
