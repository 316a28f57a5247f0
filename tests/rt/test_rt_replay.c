/* Replay: the node on the virtual clock over a candump log. Two runs are
 * byte-identical; the comparison passes on an identical golden log, finds a
 * changed signal (first and largest deviation), honours tolerances, and
 * finds missing frames and shifted timestamps. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <unistd.h>

#include "rt_test.h"

static rt_node node;
static ab_params par;
static char in_path[] = "/tmp/test_rt_replay_in_XXXXXX";

/* 2 s of pedal every 10 ms: ramp to 80 % over 0.3 s, hold, release at 1.2 s;
 * with some noise a bench log has: an unknown ID, a bad checksum */
static double travel_of(double t) { return t < 0.2 ? 0 : t < 0.5 ? (t - 0.2) / 0.3 * 80.0 : t < 1.2 ? 80.0 : 0.0; }

static void noise(FILE *f, int i, canlog_frame *lf)
{
    if (i == 77)
        lf->frame.data[7] ^= 1;
    if (i == 50) { /* frame 50, then a copy with an ID the DBC does not know */
        canlog_write(f, lf);
        lf->frame.can_id = 0x321;
    }
}

static int setup(void **state)
{
    (void)state;
    t_setup(&par);
    return t_pedal_log(in_path, 200, travel_of, 123, noise);
}

static int teardown(void **state)
{
    unlink(in_path);
    return t_teardown(state);
}

static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    b[n] = 0;
    fclose(f);
    *len = (size_t)n;
    return b;
}

static void run(const char *out_path)
{
    rt_config cfg;
    rt_config_defaults(&cfg);
    char err[256];
    t_node_init(&node, &cfg, &par);
    FILE *o = fopen(out_path, "w");
    assert_non_null(o);
    rt_replay_result res;
    rt_replay_opts ro;
    rt_replay_opts_defaults(&ro);
    ro.tail_us = 200000;
    if (rt_replay(&node, in_path, o, &ro, &res, err, sizeof err) != 0)
        fail_msg("%s", err);
    assert_int_equal(fclose(o), 0);
    assert_int_equal(res.frames_in, 201);
    assert_int_equal(node.stats.rx_accepted, 199);
    assert_int_equal(node.stats.rx_checksum_errors, 1);
    assert_int_equal(node.stats.rx_unknown_id, 1);
    rt_node_free(&node);
}

static void test_two_runs_identical(void **state)
{
    (void)state;
    run("/tmp/test_rt_replay_a.log");
    run("/tmp/test_rt_replay_b.log");
    size_t la, lb;
    char *a = slurp("/tmp/test_rt_replay_a.log", &la);
    char *b = slurp("/tmp/test_rt_replay_b.log", &lb);
    assert_true(la > 10000);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    /* and it did something: the front pressure rose */
    assert_non_null(strstr(a, "0CFF2080#"));
    free(a);
    free(b);
}

/* Copy src to dst adding delta to the 16-bit Intel value at `byte` of the n-th frame of ID `id_hex` by +delta. */
static void perturb(const char *src, const char *dst, const char *id_hex, int nth, int byte, int delta,
                    long shift_us, int drop)
{
    canlog_error le;
    canlog_reader *r = canlog_open(src, &le);
    assert_non_null(r);
    FILE *o = fopen(dst, "w");
    canlog_frame lf;
    int seen = 0;
    unsigned id = (unsigned)strtoul(id_hex, NULL, 16);
    while (canlog_next(r, &lf, &le) == 1) {
        if ((lf.frame.can_id & CAN_EFF_MASK) == id && seen++ == nth) {
            if (drop)
                continue;
            unsigned v = (unsigned)lf.frame.data[byte] | (unsigned)lf.frame.data[byte + 1] << 8;
            v = (v + (unsigned)delta) & 0xFFFFu;   /* a 16-bit Intel signal */
            lf.frame.data[byte] = (uint8_t)v;
            lf.frame.data[byte + 1] = (uint8_t)(v >> 8);
            lf.ts_usec = (uint32_t)((long)lf.ts_usec + shift_us);
        }
        canlog_write(o, &lf);
    }
    canlog_close(r);
    fclose(o);
}

static void test_expect(void **state)
{
    (void)state;
    const char *a = "/tmp/test_rt_replay_a.log", *g = "/tmp/test_rt_replay_g.log";
    char err[256];
    FILE *rep = tmpfile();
    /* identical golden: passes */
    assert_int_equal(rt_compare_logs(t_db, a, a, NULL, 0, rep, err, sizeof err), 0);
    /* ChamberPressFront of the 100th Pressures1 frame +3 bits (75 Pa = 0.075 kPa) */
    perturb(a, g, "0CFF2080", 100, 0, 3, 0, 0);
    assert_int_equal(rt_compare_logs(t_db, a, g, NULL, 0, rep, err, sizeof err), 1);
    assert_int_equal(rt_compare_logs(t_db, a, g, "0.1", 0, rep, err, sizeof err), 0);
    assert_int_equal(rt_compare_logs(t_db, a, g, "ChamberPressFront=0.05", 0, rep, err, sizeof err), 1);
    assert_int_equal(rt_compare_logs(t_db, a, g, "HIL_Pressures1.ChamberPressFront=0.08,0", 0, rep, err, sizeof err), 0);
    assert_int_equal(rt_compare_logs(t_db, a, g, "bogus=x", 0, rep, err, sizeof err), -1);
    /* a missing frame, a shifted timestamp */
    perturb(a, g, "0CFF2180", 7, 0, 0, 0, 1);
    assert_int_equal(rt_compare_logs(t_db, a, g, "1e9", 0, rep, err, sizeof err), 1);
    perturb(a, g, "0CFF2180", 7, 0, 0, 500, 0);
    assert_int_equal(rt_compare_logs(t_db, a, g, NULL, 0, rep, err, sizeof err), 1);
    assert_int_equal(rt_compare_logs(t_db, a, g, NULL, 500, rep, err, sizeof err), 0);
    /* the report names the first and the largest deviation */
    perturb(a, g, "0CFF2080", 100, 0, 3, 0, 0);
    FILE *rep2 = tmpfile();
    assert_int_equal(rt_compare_logs(t_db, a, g, NULL, 0, rep2, err, sizeof err), 1);
    rewind(rep2);
    char buf[2048];
    size_t n = fread(buf, 1, sizeof buf - 1, rep2);
    buf[n] = 0;
    print_message("%s", buf);
    assert_non_null(strstr(buf, "first:   t="));
    assert_non_null(strstr(buf, "HIL_Pressures1.ChamberPressFront"));
    assert_non_null(strstr(buf, "|diff| 0.075"));
    fclose(rep2);
    fclose(rep);
    unlink(g);
    unlink(a);
    unlink("/tmp/test_rt_replay_b.log");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_runs_identical),
        cmocka_unit_test(test_expect),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
