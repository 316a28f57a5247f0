/* Zero heap allocations after rt_start while frames flow: the cycle thread,
 * the record writer and the bench (this thread) together. malloc, calloc,
 * realloc and free of the whole process (glibc included) are counted by tests/common/alloc_count. Not built with ASan, which brings its own
 * malloc. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdlib.h>

#include "alloc_count.h"

#include <unistd.h>

#include "rt_test.h"


static rt_node node;

/* The counter itself must work, or the test below proves nothing. */
static void test_counter_sees_allocations(void **state)
{
    (void)state;
    assert_true(alloc_count_works());
}

static void test_loop_allocates_nothing(void **state)
{
    (void)state;
    t_load(NULL, 0);
    ab_params par;
    t_params(&par);
    FILE *rec = tmpfile();
    assert_non_null(rec);
    struct can_transport loop_end, bench_end;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, false), 0);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.record = rec;
    t_node_init(&node, &cfg, &par);
    t_node_start(&node, &loop_end);

    struct can_frame bad = t_pedal(50.0, 0, 0);
    bad.len = 3;
    struct can_frame e;
    can_err_frame_build(CAN_ERRK_PASSIVE, 0, &e);
    struct can_rx_frame rx[64];
    uint64_t got = 0;
    alloc_count_arm(1);
    unsigned ctr = 0;
    const unsigned n_pedal = 40;
    for (unsigned i = 0; i < n_pedal; i++) {   /* ~10 ms per round: at least 400 cycles */
        struct can_frame f = t_pedal(ctr & 8 ? 100.0 : 0.0, 0, ctr);
        ctr++;
        can_transport_send(&bench_end, &f);
        can_transport_send(&bench_end, &bad);
        can_transport_send(&bench_end, &e);
        for (int k = 0; k < 10; k++) {
            int r = can_transport_recv_batch(&bench_end, rx, 64);
            if (r > 0)
                got += (uint64_t)r;
            t_sleep_ns(1000000);
        }
    }
    t_sleep_ns(20000000);   /* the loop takes the last frames */
    rt_stats snap;
    rt_stats_snapshot(&node, &snap);   /* SIGUSR1's path: no heap either */
    alloc_count_arm(0);
    rt_stop(&node);
    rt_join(&node);
    const rt_stats *st = &node.stats;
    print_message("%lu allocations; %llu frames in (%llu accepted), %llu out, %llu received by the bench, "
                  "%llu recorded\n", alloc_count(), (unsigned long long)st->rx_frames,
                  (unsigned long long)st->rx_accepted, (unsigned long long)st->tx_frames, (unsigned long long)got,
                  (unsigned long long)st->record_written);
    assert_int_equal(alloc_count(), 0);
    assert_int_equal(st->rx_accepted, n_pedal);
    assert_int_equal(st->rx_dlc_errors, n_pedal);
    assert_int_equal(st->rx_err_frames, n_pedal);
    assert_true(st->cycles >= 400);
    assert_true(st->tx_frames >= 120);   /* 400 ms: 80 Pressures1, 20 Pressures2, 8 Strokes, 20 Status */
    assert_true(got >= 100);
    assert_true(snap.cycles > 0);
    assert_int_equal(st->record_written, st->record_pushed);
    fclose(rec);          /* before rt_node_free: the record's stdio buffer is the node's */
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    t_unload();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counter_sees_allocations),
        cmocka_unit_test(test_loop_allocates_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
