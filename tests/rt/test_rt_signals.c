/* The supervision of `airbrake hil`: SIGUSR1 prints the statistics while the
 * loop runs; SIGINT (and SIGTERM) end it cleanly within one period (plus the
 * wake-up latency of this machine). Over the socketpair test transport. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <signal.h>
#include <unistd.h>

#include "rt_test.h"

static rt_node node;

static void *killer(void *arg)
{
    int last = *(int *)arg;
    t_sleep_ns(100000000);
    kill(getpid(), SIGUSR1);
    t_sleep_ns(100000000);
    kill(getpid(), last);
    return NULL;
}

static void run(int sig)
{
    t_load(NULL, 0);
    ab_params par;
    t_params(&par);
    struct can_transport loop_end, bench_end;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, false), 0);
    rt_config cfg;
    rt_config_defaults(&cfg);
    t_node_init(&node, &cfg, &par);
    rt_block_signals();
    t_node_start(&node, &loop_end);
    pthread_t k;
    assert_int_equal(pthread_create(&k, NULL, killer, &sig), 0);
    FILE *rep = tmpfile();
    int by = rt_supervise(&node, rep);
    rt_join(&node);
    pthread_join(k, NULL);
    assert_int_equal(by, sig);
    rewind(rep);
    char buf[4096];
    size_t n = fread(buf, 1, sizeof buf - 1, rep);
    buf[n] = 0;
    fclose(rep);
    print_message("%s: loop ended %.3f ms after rt_stop; SIGUSR1 printed %zu bytes\n", sig == SIGINT ? "SIGINT" : "SIGTERM",
                  (double)node.stop_to_end_ns / 1e6, n);
    assert_non_null(strstr(buf, "cycles of 1000 us"));
    assert_non_null(strstr(buf, "wake-up latency"));
    assert_true(node.stop_to_end_ns >= 0);
    /* one period, plus this machine's wake-up latency (ms spikes on a VM) */
    assert_true(node.stop_to_end_ns <= 1000000 + 20000000);
    assert_false(rt_running(&node));
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    t_unload();
}

static void test_sigint(void **state)
{
    (void)state;
    run(SIGINT);
}

static void test_sigterm(void **state)
{
    (void)state;
    run(SIGTERM);
}

/* A SCHED_FIFO request the kernel refuses (priority 100 is out of range, as
 * EPERM would be without the privilege): one warning, and the loop runs with
 * the normal policy. */
static void test_runs_without_fifo(void **state)
{
    (void)state;
    t_load(NULL, 0);
    ab_params par;
    t_params(&par);
    struct can_transport loop_end, bench_end;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, false), 0);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.prio = 100;
    cfg.duration_us = 50000;
    t_node_init(&node, &cfg, &par);
    t_node_start(&node, &loop_end);
    rt_join(&node);
    assert_false(node.stats.sched_fifo);
    /* every tick of the 50 ms ran, or was counted as missed (normal policy on a loaded machine) */
    assert_true(node.stats.cycles > 0);
    assert_true(node.stats.cycles + node.stats.missed_ticks >= 50);
    assert_true(node.stats.tx_frames > 0);
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    t_unload();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sigint),
        cmocka_unit_test(test_sigterm),
        cmocka_unit_test(test_runs_without_fifo),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
