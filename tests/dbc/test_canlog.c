/* candump log lines: parsing, formatting, and located errors; ASC and CSV. */
#define _DEFAULT_SOURCE         /* mkstemps */
#define _POSIX_C_SOURCE 200809L /* mkstemp, fdopen */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canlog.h"
#include <linux/can/error.h>

static int parse(const char *s, canlog_frame *f, canlog_error *e)
{
    memset(e, 0, sizeof *e);
    return canlog_parse_line(s, strlen(s), "t.log", 7, f, e);
}

static void roundtrip(const char *s)
{
    canlog_frame f;
    canlog_error e = {0};
    if (parse(s, &f, &e) != 1) {
        fail_msg("%s: %s", s, e.text);
    }
    char buf[CANLOG_LINE_MAX];
    int n = canlog_format(buf, sizeof buf, &f);
    assert_int_equal(n, (int)strlen(s));
    assert_string_equal(buf, s);
}

static void test_kinds(void **state)
{
    (void)state;
    canlog_frame f;
    canlog_error e = {0};
    assert_int_equal(parse("(1607120998.528012) vcan0 0E7D3A28#0EE8651E732FBF64\n", &f, &e), 1);
    assert_true(f.ts_sec == 1607120998u);
    assert_int_equal(f.ts_usec, 528012);
    assert_string_equal(f.ifname, "vcan0");
    assert_int_equal(f.frame.can_id, 0x0E7D3A28u | CAN_EFF_FLAG);
    assert_int_equal(f.frame.len, 8);
    assert_int_equal(f.frame.data[7], 0x64);
    assert_false(f.fd);
    assert_int_equal(parse("(1.000000) can0 123#R5", &f, &e), 1);
    assert_int_equal(f.frame.can_id, 0x123u | CAN_RTR_FLAG);
    assert_int_equal(f.frame.len, 5);
    assert_int_equal(parse("(1.000000) can0 20000040#0000000000000000", &f, &e), 1);
    assert_int_equal(f.frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
    assert_int_equal(parse("(1.000000) can0 123##2AABB", &f, &e), 1);
    assert_true(f.fd);
    assert_int_equal(f.frame.flags, CANFD_ESI);
    assert_int_equal(f.frame.len, 2);
    assert_int_equal(parse("# a comment\n", &f, &e), 0);
    assert_int_equal(parse("\n", &f, &e), 0);
    roundtrip("(1607120998.528012) vcan0 0E7D3A28#0EE8651E732FBF64\n");
    roundtrip("(0000000001.000000) can0 123#\n");
    roundtrip("(1.000000) can0 123#R\n");
    roundtrip("(1.000000) can0 1FFFFFFF#R8\n");
    roundtrip("(1.000000) can0 7FF#1122334455667788_F\n");
    roundtrip("(1.000000) can0 123##0\n");
    roundtrip("(1.000000) can0 12345678##100112233445566778899AABBCCDDEEFF\n");
    roundtrip("(1.000000) can0 20000080#0000000000000000 R\n");
    roundtrip("(18446744073709551615.999999) abcdefghijklmno 000#00 T\n");
}

static void test_writer(void **state)
{
    (void)state;
    canlog_frame f;
    memset(&f, 0, sizeof f);
    f.ts_sec = 1607120998u;
    f.ts_usec = 5;
    strcpy(f.ifname, "can0");
    f.frame.can_id = 0x18F0010Bu | CAN_EFF_FLAG;
    f.frame.len = 2;
    f.frame.data[0] = 0xAB;
    f.frame.data[1] = 0x01;
    char buf[CANLOG_LINE_MAX];
    assert_int_equal(canlog_format(buf, sizeof buf, &f), 39);
    assert_string_equal(buf, "(1607120998.000005) can0 18F0010B#AB01\n");
    f.ts_sec = 3; /* candump pads seconds to 10 digits */
    f.frame.can_id = 0x7u;
    (void)canlog_format(buf, sizeof buf, &f);
    assert_string_equal(buf, "(0000000003.000005) can0 007#AB01\n");
    /* invalid frames are refused, not half-written */
    f.frame.len = 9;
    assert_int_equal(canlog_format(buf, sizeof buf, &f), -1);
    f.frame.len = 2;
    f.fd = true;
    f.frame.len = 13;
    assert_int_equal(canlog_format(buf, sizeof buf, &f), -1);
    f.fd = false;
    f.frame.len = 1;
    f.ifname[0] = '\0';
    assert_int_equal(canlog_format(buf, sizeof buf, &f), -1);
    strcpy(f.ifname, "a b");
    assert_int_equal(canlog_format(buf, sizeof buf, &f), -1);
    strcpy(f.ifname, "can0");
    assert_int_equal(canlog_format(buf, 10, &f), -1);
    f.ts_usec = 1000000;
    assert_int_equal(canlog_format(buf, sizeof buf, &f), -1);
}

typedef struct bad {
    const char *line;
    const char *want;
} bad;

static const bad k_bad[] = {
    {"(1607120998.52801) can0 123#", "t.log:7:13: expected exactly 6 decimals in the timestamp"},
    {"(1607120998.5280123) can0 123#", "t.log:7:13: expected exactly 6 decimals"},
    {"(1607120998528012) can0 123#", "t.log:7:18: expected '.' in the timestamp"},
    {"(x.000000) can0 123#", "t.log:7:2: expected the timestamp's seconds"},
    {"(999999999999999999999.000000) can0 123#", "t.log:7:2: timestamp seconds overflow"},
    {"(1.000000)can0 123#", "t.log:7:11: expected one space after the timestamp"},
    {"(1.000000) can0  123#", "t.log:7:17: expected a CAN ID"},
    {"(1.000000) can0 1234#00", "t.log:7:17: expected a CAN ID of 3 hex digits (11-bit) or 8 hex digits"},
    {"(1.000000) can0 800#00", "t.log:7:17: 11-bit ID 800 is larger than 7FF"},
    {"(1.000000) can0 40000000#00", "29-bit ID 40000000 is larger than 1FFFFFFF"},
    {"(1.000000) can0 123#123", "t.log:7:23: expected two hex digits per data byte"},
    {"(1.000000) can0 123#112233445566778899", "t.log:7:21: more than 8 data bytes"},
    {"(1.000000) can0 123##0112233445566778899", "t.log:7:23: CAN FD payload of 9 bytes is not valid"},
    {"(1.000000) can0 123##", "t.log:7:22: expected one hex digit of CAN FD flags"},
    {"(1.000000) can0 123#R9", "t.log:7:22: RTR length 9 is larger than 8"},
    {"(1.000000) can0 123#11 X", "t.log:7:23: unexpected ' ' after the frame"},
    {"(1.000000) can0 123#11\r\r", "unexpected byte 0x0D after the frame"},
    {"(1.000000) can0 20000004##0", "error frame cannot be a CAN FD frame"},
    {"(1.000000) can0 7FF#1122334455667788_3", "expected a DLC 9..F after '_'"},
    {"(1.000000) averyveryverylongifname 123#", "t.log:7:12: expected an interface name of 1..15 characters"},
    {"(1.000000", "t.log:7:10: expected ')' after the timestamp, found end of line"},
    {"(", "t.log:7:2: expected the timestamp's seconds"},
};

static void test_bad_lines(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof k_bad / sizeof k_bad[0]; i++) {
        canlog_frame f;
        canlog_error e = {0};
        if (parse(k_bad[i].line, &f, &e) != -1) {
            fail_msg("case %zu accepted: %s", i, k_bad[i].line);
        }
        if (!strstr(e.text, k_bad[i].want)) {
            fail_msg("case %zu: error\n  '%s'\nlacks\n  '%s'", i, e.text, k_bad[i].want);
        }
    }
}

static void test_reader(void **state)
{
    (void)state;
    char path[] = "/tmp/test_canlog_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs("(1.000000) can0 123#01\n", f);
    fputs("# comment\n", f);
    fputs("(2.000000) can0 123#0\n", f); /* odd digits */
    for (int i = 0; i < 1100; i++) {
        fputc('A', f); /* overlong line */
    }
    fputs("\n(3.000000) can0 124#02", f); /* last line without newline */
    fclose(f);
    canlog_error e = {0};
    canlog_reader *r = canlog_open(path, &e);
    assert_non_null(r);
    canlog_frame fr;
    assert_int_equal(canlog_next(r, &fr, &e), 1);
    assert_int_equal(fr.frame.data[0], 1);
    assert_int_equal(canlog_next(r, &fr, &e), -1);
    assert_non_null(strstr(e.text, ":3:21: expected two hex digits"));
    assert_int_equal(canlog_skipped(r), 1);
    assert_int_equal(canlog_next(r, &fr, &e), -1);
    assert_non_null(strstr(e.text, ":4:"));
    assert_non_null(strstr(e.text, "line longer than 1024"));
    assert_int_equal(canlog_next(r, &fr, &e), 1);
    assert_int_equal(fr.frame.can_id, 0x124);
    assert_int_equal(canlog_line(r), 5);
    assert_int_equal(canlog_next(r, &fr, &e), 0);
    canlog_close(r);
    remove(path);
    assert_null(canlog_open("/nonexistent/x.log", &e));
    assert_non_null(strstr(e.text, "/nonexistent/x.log"));
}

static char *write_tmp(const char *text, const char *suffix)
{
    static char path[64];
    (void)snprintf(path, sizeof path, "/tmp/test_canlog_XXXXXX%s", suffix);
    int fd = mkstemps(path, (int)strlen(suffix));
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs(text, f);
    fclose(f);
    return path;
}

/* Frames of every kind, written in each format and read back: identical
 * (ASC: interface names become can<channel-1>, direction Rx; CSV: one
 * interface and no FD flags, so those frames are left out there). */
static void test_formats_round_trip(void **state)
{
    (void)state;
    const char *in =
        "(1700000000.000001) can0 123#DEADBEEF\n"
        "(1700000000.100500) can0 1F334455#0102\n"
        "(1700000000.200000) can0 321#R\n"
        "(1700000000.200001) can0 321#R4\n"
        "(1700000000.300000) can0 456##3112233445566778899AABBCC\n"
        "(1700000000.400000) can0 20000080#0000000000000000\n"
        "(1700000001.000000) can0 7FF#\n"
        "(1700000002.999999) can0 12345678##0000102030405060708090A0B0C0D0E0F101112131415161718191A1B1C1D1E1F"
        "202122232425262728292A2B2C2D2E2F303132333435363738393A3B3C3D3E3F\n"
        "(1700000003.000000) can0 001#1122334455667788_C\n";
    for (int fmt = CANLOG_FMT_CANDUMP; fmt <= CANLOG_FMT_CSV; fmt++) {
        char src[64];
        (void)snprintf(src, sizeof src, "%s", write_tmp(in, ".log"));
        char dst[64];
        (void)snprintf(dst, sizeof dst, "%s",
                       write_tmp("", fmt == CANLOG_FMT_ASC   ? ".asc"
                                     : fmt == CANLOG_FMT_CSV ? ".csv"
                                                             : ".log"));
        canlog_error e = {0};
        canlog_reader *r = canlog_open_as(src, CANLOG_FMT_AUTO, &e);
        assert_non_null(r);
        canlog_writer *w = canlog_create(dst, CANLOG_FMT_AUTO, &e);
        assert_non_null(w);
        canlog_frame fr[16];
        int n = 0, rejected = 0;
        while (n < 16 && canlog_next(r, &fr[n], &e) == 1) {
            if (canlog_put(w, &fr[n], &e) != 0) {
                assert_int_equal(fmt, CANLOG_FMT_CSV); /* only CSV cannot carry some FD frames */
                assert_non_null(strstr(e.text, "python-can's CSV has no CAN FD column"));
                rejected++;
                continue;
            }
            n++;
        }
        canlog_close(r);
        assert_int_equal(canlog_finish(w, &e), 0);
        assert_int_equal(rejected, fmt == CANLOG_FMT_CSV ? 1 : 0);
        r = canlog_open_as(dst, CANLOG_FMT_AUTO, &e);
        assert_non_null(r);
        assert_int_equal(canlog_reader_fmt(r), fmt);
        canlog_frame g;
        for (int i = 0; i < n; i++) {
            int rc = canlog_next(r, &g, &e);
            if (rc != 1) {
                fail_msg("format %d frame %d: %d %s", fmt, i, rc, e.text);
            }
            assert_int_equal(g.ts_sec, fr[i].ts_sec);
            assert_int_equal(g.ts_usec, fr[i].ts_usec);
            assert_int_equal(g.frame.can_id, fr[i].frame.can_id);
            assert_int_equal(g.frame.len, fr[i].frame.len);
            assert_int_equal(g.fd, fr[i].fd);
            assert_int_equal(g.frame.flags, fr[i].frame.flags);
            if (fmt == CANLOG_FMT_CANDUMP) { /* ASC writes DLC 9..15 as 8 (log2asc does), CSV has no DLC */
                assert_int_equal(g.len8_dlc, fr[i].len8_dlc);
            }
            if (!(g.frame.can_id & CAN_RTR_FLAG)) {
                assert_memory_equal(g.frame.data, fr[i].frame.data, g.frame.len);
            }
            assert_string_equal(g.ifname, "can0");
        }
        assert_int_equal(canlog_next(r, &g, &e), 0);
        canlog_close(r);
        remove(src);
        remove(dst);
    }
}

static void test_format_errors(void **state)
{
    (void)state;
    canlog_error e = {0};
    /* unknown extensions are an error naming the valid ones, BLF with a hint */
    assert_null(canlog_open_as("x.trc", CANLOG_FMT_AUTO, &e));
    assert_non_null(strstr(e.text, "x.trc: unknown log format '.trc' (valid: .log candump -L, .asc Vector ASC"));
    assert_null(canlog_open_as("x.blf", CANLOG_FMT_AUTO, &e));
    assert_non_null(strstr(e.text, "python3 -m can.logconvert"));
    assert_null(canlog_create("x", CANLOG_FMT_AUTO, &e));
    assert_non_null(strstr(e.text, "unknown log format 'no extension'"));
    assert_int_equal(canlog_fmt_parse("ASC"), CANLOG_FMT_ASC);
    assert_int_equal(canlog_fmt_parse("trc"), CANLOG_FMT_UNKNOWN);
    /* a file of another format: no frame in it is an error, not an empty log */
    const char *trc =
        write_tmp(";$FILEVERSION=1.1\n;   Message Number\n     1)         1.0  Rx        0123  8  01 02\n", ".log");
    canlog_reader *r = canlog_open_as(trc, CANLOG_FMT_AUTO, &e);
    assert_non_null(r);
    canlog_frame f;
    assert_int_equal(canlog_next(r, &f, &e), -1);
    assert_non_null(strstr(e.text, "no candump -L frame in 3 lines: not a candump -L log"));
    assert_int_equal(canlog_next(r, &f, &e), 0);
    canlog_close(r);
    remove(trc);
    /* CRLF candump */
    const char *crlf = write_tmp("(1.000000) can0 123#01\r\n(2.000000) can0 124#R\r\n", ".log");
    r = canlog_open_as(crlf, CANLOG_FMT_AUTO, &e);
    assert_int_equal(canlog_next(r, &f, &e), 1);
    assert_int_equal(canlog_next(r, &f, &e), 1);
    assert_int_equal(f.frame.can_id, 0x124 | CAN_RTR_FLAG);
    assert_int_equal(canlog_next(r, &f, &e), 0);
    canlog_close(r);
    remove(crlf);
    /* ASC: CANoe's trailing fields, base dec, events skipped, bad frames located */
    const char *asc =
        write_tmp("date Wed Dec 16 14:00:00.000 2026\r\nbase dec  timestamps absolute\r\n"
                  "internal events logged\r\n// version 9.0.0\r\nBegin Triggerblock Wed Dec 16 14:00:00.000 2026\r\n"
                  "   0.000000 Start of measurement\r\n"
                  "   0.001000 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%\r\n"
                  "   0.002500 2  291             Rx   d 2 1 255  Length = 231000 BitCount = 119 ID = 291\r\n"
                  "   0.003000 1  12x             Tx   d 1 300\r\n"
                  "End TriggerBlock\r\n",
                  ".asc");
    r = canlog_open_as(asc, CANLOG_FMT_AUTO, &e);
    assert_int_equal(canlog_next(r, &f, &e), 1);
    assert_int_equal(f.ts_sec, 1797429600u); /* 2026-12-16 14:00:00 UTC */
    assert_int_equal(f.ts_usec, 2500);
    assert_string_equal(f.ifname, "can1");
    assert_int_equal(f.frame.can_id, 291);
    assert_int_equal(f.frame.len, 2);
    assert_int_equal(f.frame.data[1], 255);
    assert_int_equal(f.dir, 'R');
    assert_int_equal(canlog_next(r, &f, &e), -1);
    assert_non_null(strstr(e.text, ":9:"));
    assert_non_null(strstr(e.text, "data byte 0: expected 0..255, found '300'"));
    assert_int_equal(canlog_next(r, &f, &e), 0);
    canlog_close(r);
    remove(asc);
    /* CSV: the header is required */
    const char *csv = write_tmp("t,id\n", ".csv");
    r = canlog_open_as(csv, CANLOG_FMT_AUTO, &e);
    assert_int_equal(canlog_next(r, &f, &e), -1);
    assert_non_null(strstr(e.text, ":1:1: expected python-can's CSV header"));
    canlog_close(r);
    remove(csv);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kinds),
        cmocka_unit_test(test_writer),
        cmocka_unit_test(test_bad_lines),
        cmocka_unit_test(test_reader),
        cmocka_unit_test(test_formats_round_trip),
        cmocka_unit_test(test_format_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
