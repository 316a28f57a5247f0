/* test_j1939_xbr — the XBR codec (dbc/j1939_xbr.h): a worked frame, the
 * checksum's failure cases, round trips, and the field positions against the
 * J1939 database Debian's python3-canmatrix ships (an independent layout),
 * decoded with the project's DBC codec. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "dbc.h"
#include "j1939_xbr.h"

/* -3 m/s^2, maximum mode, priority 0, EBI 0, urgency 100 %, counter 5, from
 * an ACC at 0x2A to the brakes 0x0B at priority 3.  Worked by hand from the
 * rule in j1939_xbr.h (raw demand (15.687 - 3) * 2048 = 25983 = 0x657F;
 * s = 0x7F + 0x65 + 0xE0 + 0xFA + 3 * 0xFF + 5 + 0x2A + 0x0B + 0x04 + 0x0C = 1541;
 * (1541 >> 4) + 1541 = 1637 -> 0x5):  candump  0C040B2A#7F65E0FAFFFFFF55 */
static const uint8_t worked[8] = {0x7F, 0x65, 0xE0, 0xFA, 0xFF, 0xFF, 0xFF, 0x55};
static const uint32_t worked_id = 0x0C040B2Au;

static void test_worked_frame(void **s)
{
    (void)s;
    assert_int_equal(xbr_id(3, XBR_BRAKES_ADDRESS, 0x2A), worked_id);
    xbr_msg m = {.demand_m_s2 = -3.0, .control_mode = XBR_MODE_MAXIMUM, .urgency_pct = 100, .counter = 5};
    uint8_t d[8];
    assert_int_equal(xbr_encode(&m, worked_id, d), XBR_OK);
    assert_memory_equal(d, worked, 8);
    xbr_msg r;
    assert_int_equal(xbr_decode(worked_id, worked, 8, &r), XBR_OK);
    assert_true(fabs(r.demand_m_s2 - -3.0) <= 0.5 / 2048);
    assert_int_equal(r.control_mode, XBR_MODE_MAXIMUM);
    assert_int_equal(r.counter, 5);
    assert_int_equal(r.checksum, 5);
    assert_true(fabs(r.urgency_pct - 100.0) < 1e-9);
}

static void test_checksum_failures(void **s)
{
    (void)s;
    xbr_msg r;
    uint8_t d[8];
    for (int byte = 0; byte < 8; byte++) {
        for (int bit = 0; bit < 8; bit++) {
            memcpy(d, worked, 8);
            d[byte] ^= (uint8_t)(1u << bit);
            xbr_status st = xbr_decode(worked_id, d, 8, &r);   /* every single-bit error is caught */
            if (st != XBR_BAD_CHECKSUM) fail_msg("byte %d bit %d flipped: %s", byte + 1, bit + 1, xbr_status_text(st));
        }
    }
    for (int byte = 4; byte <= 6; byte++) {   /* the unused bytes are protected as well */
        memcpy(d, worked, 8);
        d[byte] = 0x00;
        assert_int_equal(xbr_decode(worked_id, d, 8, &r), XBR_BAD_CHECKSUM);
    }
    /* another sender (source address) or priority changes the checksum */
    assert_int_equal(xbr_decode(xbr_id(3, 0x0B, 0x2B), worked, 8, &r), XBR_BAD_CHECKSUM);
    assert_int_equal(xbr_decode(xbr_id(6, 0x0B, 0x2A), worked, 8, &r), XBR_BAD_CHECKSUM);
    memset(&r, 0xA5, sizeof r);   /* a short frame leaves no stale or uninitialised fields */
    assert_int_equal(xbr_decode(worked_id, worked, 7, &r), XBR_BAD_LENGTH);
    assert_true(r.demand_m_s2 == 0.0 && r.counter == 0 && r.checksum == 0 && r.control_mode == 0 && r.urgency_pct == 0.0);
    assert_int_equal(xbr_decode(0x18FEF10Bu, worked, 8, &r), XBR_BAD_PGN);   /* CCVS1 */
}

static void test_round_trip(void **s)
{
    (void)s;
    for (int k = 0; k <= 200; k++) {
        xbr_msg m = {.demand_m_s2 = -10.0 + 0.05 * k, .ebi_mode = (unsigned)k % 4, .priority = (unsigned)(k / 4) % 4,
                     .control_mode = (unsigned)(k / 16) % 3, .urgency_pct = 0.4 * (k % 251), .counter = (unsigned)k % 16};
        uint32_t id = xbr_id(3, 0x0B, (unsigned)(k * 7) & 0xFF);
        uint8_t d[8];
        xbr_msg r;
        assert_int_equal(xbr_encode(&m, id, d), XBR_OK);
        assert_int_equal(xbr_decode(id, d, 8, &r), XBR_OK);
        assert_true(fabs(r.demand_m_s2 - m.demand_m_s2) <= 0.5 / 2048 + 1e-12);
        assert_int_equal(r.ebi_mode, m.ebi_mode);
        assert_int_equal(r.priority, m.priority);
        assert_int_equal(r.control_mode, m.control_mode);
        assert_int_equal(r.counter, m.counter);
        assert_true(fabs(r.urgency_pct - m.urgency_pct) < 0.2 + 1e-9);
    }
    xbr_msg bad = {.demand_m_s2 = 20.0};
    uint8_t d[8];
    assert_int_equal(xbr_encode(&bad, worked_id, d), XBR_OUT_OF_RANGE);
    bad.demand_m_s2 = 0;
    bad.counter = 16;
    assert_int_equal(xbr_encode(&bad, worked_id, d), XBR_OUT_OF_RANGE);
    /* not-available values decode as such (with a valid checksum) */
    uint8_t na[8] = {0xFF, 0xFF, 0xC0, 0x00, 0xFF, 0xFF, 0xFF, 0x00};
    na[7] = (uint8_t)(xbr_checksum(na, worked_id) << 4);
    xbr_msg r;
    assert_int_equal(xbr_decode(worked_id, na, 8, &r), XBR_DEMAND_NA);
}

/* The same frames through canmatrix's J1939 database and our DBC codec. */
static void test_against_canmatrix_layout(void **s)
{
    (void)s;
    dbc_error e;
    dbc_db *db = dbc_parse_file("/usr/lib/python3/dist-packages/canmatrix/j1939.dbc", &e);
    assert_non_null(db);
    const dbc_message *msg = dbc_find_message(db, "XBR");
    assert_non_null(msg);
    const char *names[] = {"External_Acceleration_Demand", "XBR_EBI_Mode", "XBR_Priority", "XBR_Control_Mode",
                           "XBR_urgency", "XBR_Message_Counter", "XBR_Message_Checksum"};
    for (int k = 0; k < 50; k++) {
        xbr_msg m = {.demand_m_s2 = -8.0 + 0.3 * k, .ebi_mode = (unsigned)k % 4, .priority = (unsigned)(k / 2) % 4,
                     .control_mode = (unsigned)k % 3, .urgency_pct = 2.0 * k, .counter = (unsigned)k % 16};
        uint32_t id = xbr_id(3, 0x0B, 0x2A);
        uint8_t d[8];
        assert_int_equal(xbr_encode(&m, id, d), XBR_OK);
        double v[7];
        for (int i = 0; i < 7; i++) {
            const dbc_signal *sg = dbc_find_signal(msg, names[i]);
            assert_non_null(sg);
            assert_int_equal(dbc_signal_decode(sg, d, 8, &v[i]), DBC_OK);
        }
        /* that database gives raw values (factor 1): scale here */
        assert_true(fabs(v[0] / 2048.0 - 15.687 - m.demand_m_s2) <= 0.5 / 2048 + 1e-12);
        assert_true(v[1] == m.ebi_mode && v[2] == m.priority && v[3] == m.control_mode);
        assert_true(fabs(v[4] * 0.4 - m.urgency_pct) < 0.2 + 1e-9);
        assert_true(v[5] == m.counter && v[6] == xbr_checksum(d, id));
    }
    dbc_free(db);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_worked_frame),
        cmocka_unit_test(test_checksum_failures),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_against_canmatrix_layout),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
