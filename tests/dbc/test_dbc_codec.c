/* Codec tests: known bit layouts, rounding, saturation, DLC, multiplexing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <string.h>

#include "dbc_fixture.h"

static const char k_db[] =
    "BO_ 2565865982 EBC1: 8 X\n"
    " SG_ BrakePedalPos : 8|8@1+ (0.4,0) [0|100] \"%\" X\n"
    "BO_ 1 T: 8 X\n"
    " SG_ Fine : 0|16@1+ (0.025,0) [0|0] \"bar\" X\n"
    " SG_ Moto : 7|16@0+ (1,0) [0|0] \"\" X\n"
    " SG_ Neg : 16|12@1- (0.5,-10) [-1000|1000] \"\" X\n"
    " SG_ Odd : 43|11@0- (1,0) [0|0] \"\" X\n"
    "BO_ 2 W: 8 X\n"
    " SG_ U64 : 0|64@1+ (1,0) [0|0] \"\" X\n"
    "BO_ 3 W2: 8 X\n"
    " SG_ S64 : 7|64@0- (1,0) [0|0] \"\" X\n"
    "BO_ 4 FL: 8 X\n"
    " SG_ F32 : 0|32@1- (1,0) [0|0] \"\" X\n"
    " SG_ F64M : 39|32@0- (1,0) [0|0] \"\" X\n"
    "BO_ 5 DB: 8 X\n"
    " SG_ F64 : 0|64@1- (1,0) [0|0] \"\" X\n"
    "BO_ 6 MX: 8 X\n"
    " SG_ Sel M : 0|4@1+ (1,0) [0|15] \"\" X\n"
    " SG_ A m0 : 8|8@1+ (1,0) [0|0] \"\" X\n"
    " SG_ B m1 : 8|16@1+ (1,0) [0|0] \"\" X\n"
    " SG_ C : 56|8@1+ (1,0) [0|0] \"\" X\n"
    "SIG_VALTYPE_ 4 F32 : 1;\nSIG_VALTYPE_ 4 F64M : 1;\nSIG_VALTYPE_ 5 F64 : 2;\n";

static int setup(void **state)
{
    (void)state;
    dbc_error err = {0};
    return fixture_keep(dbc_parse_string(k_db, strlen(k_db), "codec.dbc", &err), &err);
}

static const dbc_signal *sig(const char *m, const char *s)
{
    const dbc_signal *x = dbc_find_signal(dbc_find_message(g_db, m), s);
    assert_non_null(x);
    return x;
}

static void test_known_layouts(void **state)
{
    (void)state;
    uint8_t d[8] = {0};
    /* J1939 EBC1 SPN 521: byte 2 (index 1), 0.4 %/bit: 40 % -> 100 = 0x64 */
    assert_int_equal(dbc_signal_encode(sig("EBC1", "BrakePedalPos"), 40.0, d, 8, NULL), DBC_OK);
    assert_int_equal(d[1], 0x64);
    /* Motorola 7|16: MSB byte 0 bit 7, LSB byte 1 bit 0 -> big-endian bytes */
    memset(d, 0, 8);
    assert_int_equal(dbc_signal_encode(sig("T", "Moto"), 0x1234, d, 8, NULL), DBC_OK);
    assert_int_equal(d[0], 0x12);
    assert_int_equal(d[1], 0x34);
    /* Motorola 43|11 signed -1 = 0x7FF: bits 43..40 of byte 5, then 55..49 of byte 6 */
    memset(d, 0, 8);
    assert_int_equal(dbc_signal_encode(sig("T", "Odd"), -1.0, d, 8, NULL), DBC_OK);
    assert_int_equal(d[5], 0x0F);
    assert_int_equal(d[6], 0xFE);
    double v = 0;
    assert_int_equal(dbc_signal_decode(sig("T", "Odd"), d, 8, &v), DBC_OK);
    assert_true(v == -1.0);
    /* other bits untouched by insert */
    memset(d, 0xFF, 8);
    assert_int_equal(dbc_raw_insert(sig("T", "Moto"), 0, d, 8), DBC_OK);
    assert_int_equal(d[0], 0x00);
    assert_int_equal(d[1], 0x00);
    assert_int_equal(d[2], 0xFF);
}

static void test_rounding(void **state)
{
    (void)state;
    uint64_t raw;
    const dbc_signal *f = sig("T", "Fine");
    /* 52.8 / 0.025 is 2111.99999... in doubles: must round to 2112 */
    assert_int_equal(dbc_signal_phys_to_raw(f, 52.8, &raw, NULL), DBC_OK);
    assert_int_equal(raw, 2112);
    assert_int_equal(dbc_signal_phys_to_raw(f, 0.0125, &raw, NULL), DBC_OK); /* exact half: away from zero */
    assert_int_equal(raw, 1);
    assert_int_equal(dbc_signal_phys_to_raw(f, 0.0124, &raw, NULL), DBC_OK);
    assert_int_equal(raw, 0);
    /* signed with offset: (-10.25 + 10) / 0.5 = -0.5 -> -1 (away from zero) */
    const dbc_signal *n = sig("T", "Neg");
    assert_int_equal(dbc_signal_phys_to_raw(n, -10.25, &raw, NULL), DBC_OK);
    assert_int_equal(dbc_signal_raw_as_int(n, raw), -1);
    assert_true(dbc_signal_raw_to_phys(n, raw) == -10.5);
}

static void test_saturation(void **state)
{
    (void)state;
    uint64_t raw;
    unsigned fl;
    const dbc_signal *b = sig("EBC1", "BrakePedalPos");
    assert_int_equal(dbc_signal_phys_to_raw(b, 150.0, &raw, &fl), DBC_SATURATED);
    assert_int_equal(fl, DBC_SAT_RANGE);
    assert_int_equal(raw, 250); /* clamped to max 100 % */
    assert_int_equal(dbc_signal_phys_to_raw(b, -3.0, &raw, &fl), DBC_SATURATED);
    assert_int_equal(raw, 0);
    /* no [min|max] (0|0): only the raw range applies */
    const dbc_signal *f = sig("T", "Fine");
    assert_int_equal(dbc_signal_phys_to_raw(f, 1e9, &raw, &fl), DBC_SATURATED);
    assert_int_equal(fl, DBC_SAT_RAW);
    assert_int_equal(raw, 0xFFFF);
    assert_int_equal(dbc_signal_phys_to_raw(f, -1.0, &raw, &fl), DBC_SATURATED);
    assert_int_equal(raw, 0);
    assert_int_equal(dbc_signal_phys_to_raw(f, INFINITY, &raw, &fl), DBC_SATURATED);
    assert_int_equal(raw, 0xFFFF);
    /* range limits inside the raw range: Neg is 12 bit signed (-2048..2047), range -1000..1000 */
    const dbc_signal *n = sig("T", "Neg");
    assert_int_equal(dbc_signal_phys_to_raw(n, 5000.0, &raw, &fl), DBC_SATURATED);
    assert_int_equal(fl, DBC_SAT_RANGE); /* clamped to 1000 -> raw 2020, which fits */
    assert_int_equal(dbc_signal_raw_as_int(n, raw), 2020);
    /* 64-bit limits */
    const dbc_signal *u = sig("W", "U64");
    assert_int_equal(dbc_signal_phys_to_raw(u, 1e30, &raw, &fl), DBC_SATURATED);
    assert_true(raw == UINT64_MAX);
    assert_int_equal(dbc_signal_phys_to_raw(u, 18446744073709549568.0, &raw, &fl), DBC_OK); /* 2^64-2048 */
    assert_true(raw == 18446744073709549568u);
    const dbc_signal *s = sig("W2", "S64");
    assert_int_equal(dbc_signal_phys_to_raw(s, -1e30, &raw, &fl), DBC_SATURATED);
    assert_true(dbc_signal_raw_as_int(s, raw) == INT64_MIN);
    assert_int_equal(dbc_signal_phys_to_raw(s, 9223372036854775808.0, &raw, &fl), DBC_SATURATED);
    assert_true(dbc_signal_raw_as_int(s, raw) == INT64_MAX);
    /* NaN: refused for integers */
    assert_int_equal(dbc_signal_phys_to_raw(f, NAN, &raw, &fl), DBC_EINVAL);
    uint8_t d[8] = {0};
    assert_int_equal(dbc_signal_encode(f, NAN, d, 8, &fl), DBC_EINVAL);
}

static void test_floats(void **state)
{
    (void)state;
    uint8_t d[8] = {0};
    double v;
    assert_int_equal(dbc_signal_encode(sig("FL", "F32"), 1.5, d, 8, NULL), DBC_OK);
    assert_memory_equal(d, "\x00\x00\xC0\x3F", 4); /* 1.5f = 0x3FC00000, little-endian */
    assert_int_equal(dbc_signal_encode(sig("FL", "F64M"), -2.0, d, 8, NULL), DBC_OK);
    assert_memory_equal(d + 4, "\xC0\x00\x00\x00", 4); /* -2.0f = 0xC0000000, big-endian */
    assert_int_equal(dbc_signal_decode(sig("FL", "F64M"), d, 8, &v), DBC_OK);
    assert_true(v == -2.0);
    unsigned fl;
    assert_int_equal(dbc_signal_encode(sig("FL", "F32"), 1e300, d, 8, &fl), DBC_SATURATED);
    assert_int_equal(dbc_signal_decode(sig("FL", "F32"), d, 8, &v), DBC_OK);
    assert_true(v == (double)FLT_MAX);
    assert_int_equal(dbc_signal_encode(sig("DB", "F64"), 0.1, d, 8, NULL), DBC_OK);
    assert_int_equal(dbc_signal_decode(sig("DB", "F64"), d, 8, &v), DBC_OK);
    assert_true(v == 0.1);
    assert_int_equal(dbc_signal_encode(sig("DB", "F64"), NAN, d, 8, NULL), DBC_OK);
    assert_int_equal(dbc_signal_decode(sig("DB", "F64"), d, 8, &v), DBC_OK);
    assert_true(isnan(v));
}

static void test_dlc(void **state)
{
    (void)state;
    uint8_t d[8] = {0, 0x64, 0, 0, 0, 0, 0, 0};
    double v = -1;
    const dbc_signal *b = sig("EBC1", "BrakePedalPos");
    assert_int_equal(dbc_signal_decode(b, d, 1, &v), DBC_NOT_PRESENT); /* byte 1 not received */
    assert_true(v == -1);
    assert_int_equal(dbc_signal_decode(b, d, 2, &v), DBC_OK);
    assert_true(fabs(v - 40.0) < 1e-12);
    assert_int_equal(dbc_signal_encode(b, 1.0, d, 1, NULL), DBC_NOT_PRESENT);
    assert_int_equal(d[0], 0);
    /* whole message */
    const dbc_message *t = dbc_find_message(g_db, "T");
    double vals[4];
    uint8_t present[4];
    assert_int_equal(dbc_message_decode(t, d, 2, vals, present), 2); /* Fine (bytes 0-1), Moto (0-1) */
    assert_int_equal(present[0], 1);
    assert_int_equal(present[1], 1);
    assert_int_equal(present[2], 0);
    assert_int_equal(present[3], 0);
}

static void test_mux(void **state)
{
    (void)state;
    const dbc_message *m = dbc_find_message(g_db, "MX");
    double vals[4] = {1, 7, 0x1234, 9}; /* Sel=1: B is sent, A is not */
    uint8_t d[8];
    size_t len = 0, sat = 9;
    assert_int_equal(dbc_message_encode(m, vals, d, sizeof d, &len, &sat), DBC_OK);
    assert_int_equal(len, 8);
    assert_int_equal(sat, 0);
    assert_memory_equal(d, "\x01\x34\x12\x00\x00\x00\x00\x09", 8);
    double out[4] = {0};
    uint8_t pr[4];
    assert_int_equal(dbc_message_decode(m, d, 8, out, pr), 3);
    assert_int_equal(pr[1], 0); /* A: m0 does not match Sel=1 */
    assert_int_equal(pr[2], 1);
    assert_true(out[2] == 0x1234);
    d[0] = 0;
    assert_int_equal(dbc_message_decode(m, d, 8, out, pr), 3);
    assert_int_equal(pr[1], 1);
    assert_int_equal(pr[2], 0);
    assert_true(out[1] == 0x34);
    d[0] = 5; /* no group 5 */
    assert_int_equal(dbc_message_decode(m, d, 8, out, pr), 2);
    assert_int_equal(pr[1] + pr[2], 0);
    /* saturation is counted and reported */
    double big[4] = {0, 300, 0, -5};
    assert_int_equal(dbc_message_encode(m, big, d, sizeof d, &len, &sat), DBC_SATURATED);
    assert_int_equal(sat, 2);
    assert_int_equal(d[1], 0xFF);
    assert_int_equal(d[7], 0);
    /* bad arguments */
    assert_int_equal(dbc_message_encode(m, vals, d, 4, &len, &sat), DBC_EINVAL);
    assert_int_equal(dbc_message_decode(NULL, d, 8, out, pr), -1);
}

static void test_frame_bits(void **state)
{
    (void)state;
    /* 111/131 without stuffing, 135/160 worst case (Davis et al. 2007, the formula in dbc.h) */
    assert_int_equal(dbc_frame_bits(false, 8, DBC_BITS_NO_STUFFING), 111);
    assert_int_equal(dbc_frame_bits(true, 8, DBC_BITS_NO_STUFFING), 131);
    assert_int_equal(dbc_frame_bits(false, 8, DBC_BITS_DAVIS), 135);
    assert_int_equal(dbc_frame_bits(true, 8, DBC_BITS_DAVIS), 160);
    /* can-utils canframelen.c CFL_WORSTCASE: (269 + 48n)/5, (389 + 48n)/5 */
    assert_int_equal(dbc_frame_bits(false, 8, DBC_BITS_CANUTILS), 130);
    assert_int_equal(dbc_frame_bits(true, 8, DBC_BITS_CANUTILS), 154);
    assert_int_equal(dbc_frame_bits(false, 0, DBC_BITS_DAVIS), 34 + 13 + 33 / 4);
    assert_int_equal(dbc_frame_bits(true, 9, DBC_BITS_DAVIS), 0);
    /* one 8-byte extended frame per ms on 500 kbit/s: 160 bits * 1000 / 500000 = 32 % */
    dbc_error err = {0};
    const char *t = "BO_ 2147483649 A: 8 X\nBO_ 5 E: 8 X\nBA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 10000;\n"
                    "BA_ \"GenMsgCycleTime\" BO_ 2147483649 1;\n";
    dbc_db *db = dbc_parse_string(t, strlen(t), NULL, &err);
    assert_non_null(db);
    size_t unc;
    assert_true(fabs(dbc_bus_load(db, 500000, DBC_BITS_DAVIS, &unc) - 0.32) < 1e-12);
    assert_int_equal(unc, 1);
    assert_true(dbc_bus_load(db, 0, DBC_BITS_DAVIS, NULL) < 0);
    dbc_free(db);
}

/* Extended multiplexing (m<N>M + SG_MUL_VAL_): Leaf is present when Sub is
 * selected (Sw = 3) and Sub's raw value is 7 or in 9..12; Other (m5 of Sw)
 * when Sw = 5. Every case is computed here by hand from the ranges. */
static void test_extended_mux(void **state)
{
    (void)state;
    dbc_error err = {0};
    const char *t = "BO_ 2147484160 Ext: 8 X\n"
                    " SG_ Sw M : 0|8@1+ (1,0) [0|0] \"\" X\n"
                    " SG_ Sub m3M : 8|8@1+ (1,0) [0|0] \"\" X\n"
                    " SG_ Leaf m7 : 16|8@1+ (0.5,0) [0|0] \"\" X\n"
                    " SG_ Other m5 : 8|16@1+ (1,0) [0|0] \"\" X\n"
                    "SG_MUL_VAL_ 2147484160 Sub Sw 3-3;\n"
                    "SG_MUL_VAL_ 2147484160 Leaf Sub 7-7, 9-12;\n";
    dbc_db *db = dbc_parse_string_ex(t, strlen(t), "x.dbc", DBC_PARSE_STRICT, &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    const dbc_message *m = &db->messages[0];
    double v[4];
    uint8_t pr[4];
    const struct {
        uint8_t sw, sub;
        uint8_t want[4]; /* present: Sw Sub Leaf Other */
    } cases[] = {
        {3, 7, {1, 1, 1, 0}},  {3, 9, {1, 1, 1, 0}}, {3, 12, {1, 1, 1, 0}}, {3, 8, {1, 1, 0, 0}},
        {3, 13, {1, 1, 0, 0}}, {4, 7, {1, 0, 0, 0}}, {5, 7, {1, 0, 0, 1}},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        uint8_t d[8] = {cases[c].sw, cases[c].sub, 0x42, 0, 0, 0, 0, 0};
        int n = dbc_message_decode(m, d, 8, v, pr);
        int want_n = 0;
        for (int k = 0; k < 4; k++) {
            if (pr[k] != cases[c].want[k]) {
                fail_msg("case %zu (Sw=%u Sub=%u): signal %d present=%u, want %u", c, cases[c].sw, cases[c].sub, k,
                         pr[k], cases[c].want[k]);
            }
            want_n += cases[c].want[k];
        }
        assert_int_equal(n, want_n);
        if (pr[2]) {
            assert_true(v[2] == 0x42 * 0.5);
        }
    }
    /* encode writes what the chain selects and nothing else */
    double in[4] = {3, 10, 21.5, 999};
    uint8_t out[8];
    size_t len = 0;
    assert_int_equal(dbc_message_encode(m, in, out, sizeof out, &len, NULL), DBC_OK);
    const uint8_t want[8] = {3, 10, 43, 0, 0, 0, 0, 0};
    assert_memory_equal(out, want, 8);
    in[1] = 8; /* Sub = 8 does not select Leaf */
    assert_int_equal(dbc_message_encode(m, in, out, sizeof out, &len, NULL), DBC_OK);
    assert_int_equal(out[2], 0);
    dbc_free(db);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_known_layouts), cmocka_unit_test(test_rounding),     cmocka_unit_test(test_saturation),
        cmocka_unit_test(test_floats),        cmocka_unit_test(test_dlc),          cmocka_unit_test(test_mux),
        cmocka_unit_test(test_frame_bits),    cmocka_unit_test(test_extended_mux),
    };
    return cmocka_run_group_tests(tests, setup, teardown_dbc);
}
