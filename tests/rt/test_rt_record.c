/* The record after kill -9: a child process runs the real-time loop with a
 * record over the socketpair transport, the test plays the bench from the
 * parent (pedal frames every 2 ms, one CAN FD frame, one error frame) and
 * kills the child with SIGKILL. Every line of the record must parse (the
 * reader of dbc decode and replay), the file must end with a whole line,
 * replay must take it, the FD and error frames must be in it, and no frame
 * received earlier than the loss bound (rt.h: record_flush_ms + 2 ms, plus
 * one period and scheduling slack) before the kill may be missing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "rt_test.h"

#define N_RUNS 3
#define SEND_EVERY_NS 2000000
#define FLUSH_MS 20
/* the stated bound (flush + the writer's 2 ms poll) plus one period and
 * 50 ms of slack for a loaded CI machine */
#define BOUND_NS ((int64_t)(FLUSH_MS + 2 + 1 + 50) * 1000000)

static ab_params par;

T_GROUP_FIXTURE(par)

static void child(struct can_transport *loop_end, const char *path)
{
    static rt_node node;
    FILE *rec = fopen(path, "w");
    if (rec == NULL)
        _exit(3);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.prio = 0;
    cfg.record = rec;
    cfg.record_flush_ms = FLUSH_MS;
    char err[256];
    if (rt_node_init(&node, &cfg, t_db, t_map, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err) != 0)
        _exit(4);
    if (rt_start(&node, loop_end, err, sizeof err) != 0)
        _exit(5);
    for (;;)
        pause();
}

static void one_run(int run)
{
    char path[64];
    snprintf(path, sizeof path, "/tmp/test_rt_record_%d_%d.log", (int)getpid(), run);
    struct can_transport loop_end, bench_end;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, true), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        can_transport_close(&bench_end);
        child(&loop_end, path);
    }
    can_transport_close(&loop_end);
    static int64_t sent_ns[4096];
    int n_sent = 0;
    t_sleep_ns(50000000);   /* the child starts its loop */
    /* one FD frame and one error frame, then pedal frames for 300 + 7 * run ms */
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    fd.can_id = 0x123;
    fd.len = 12;
    fd.data[11] = 0xAB;
    assert_int_equal(send(bench_end.sock.fd, &fd, CANFD_MTU, 0), (ssize_t)CANFD_MTU);
    struct can_frame e;
    assert_int_equal(can_err_frame_build(CAN_ERRK_BUSOFF, 0, &e), 0);
    assert_int_equal(can_transport_send(&bench_end, &e), 1);
    int64_t end = t_now_ns(CLOCK_REALTIME) + (300 + 7 * run) * 1000000ll;
    unsigned ctr = 0;
    while (t_now_ns(CLOCK_REALTIME) < end && n_sent < 4096) {
        struct can_frame f = t_pedal(50.0, 0, ctr++);
        f.data[5] = (uint8_t)(n_sent & 0xFF);   /* the frame's number, bytes 5..6 */
        f.data[6] = (uint8_t)(n_sent >> 8);
        unsigned sum = 0;
        for (int i = 0; i < 7; i++)
            sum += f.data[i];
        f.data[7] = (uint8_t)sum;
        sent_ns[n_sent++] = t_now_ns(CLOCK_REALTIME);
        assert_int_equal(can_transport_send(&bench_end, &f), 1);
        struct can_rx_frame rx[64];
        while (can_transport_recv_batch(&bench_end, rx, 64) > 0) {
        }
        t_sleep_ns(SEND_EVERY_NS);
    }
    int64_t kill_ns = t_now_ns(CLOCK_REALTIME);
    assert_int_equal(kill(pid, SIGKILL), 0);
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    can_transport_close(&bench_end);

    /* the file ends with a whole line */
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, -1, SEEK_END), 0);
    assert_int_equal(fgetc(f), '\n');
    fclose(f);
    /* every line parses */
    canlog_error le;
    canlog_reader *r = canlog_open(path, &le);
    assert_non_null(r);
    canlog_frame lf;
    int rc, lines = 0, got_fd = 0, got_err = 0, t_frames = 0;
    static unsigned char seen[4096];
    memset(seen, 0, sizeof seen);
    while ((rc = canlog_next(r, &lf, &le)) == 1) {
        lines++;
        if (lf.fd && lf.frame.len == 12 && lf.frame.data[11] == 0xAB)
            got_fd++;
        if (lf.frame.can_id & CAN_ERR_FLAG)
            got_err++;
        if (lf.dir == 'T')
            t_frames++;
        if (lf.dir == 'R' && !lf.fd && t_is((const struct can_frame *)&lf.frame, "HIL_PedalCmd")) {
            unsigned k = lf.frame.data[5] | (unsigned)lf.frame.data[6] << 8;
            if (k < 4096)
                seen[k] = 1;
        }
    }
    if (rc < 0)
        fail_msg("run %d: the record after kill -9 has a bad line: %s", run, le.text);
    canlog_close(r);
    /* frames received before the bound are all there; report the actual loss */
    int missing_old = 0, lost = 0;
    int64_t newest_lost_age = -1, oldest_lost_age = -1;
    for (int i = 0; i < n_sent; i++) {
        if (seen[i])
            continue;
        lost++;
        int64_t age = kill_ns - sent_ns[i];
        if (oldest_lost_age < 0 || age > oldest_lost_age)
            oldest_lost_age = age;
        if (newest_lost_age < 0 || age < newest_lost_age)
            newest_lost_age = age;
        if (age > BOUND_NS)
            missing_old++;
    }
    print_message("run %d: %d lines, %d pedal frames sent, %d lost (the oldest lost sent %.1f ms before the kill), "
                  "%d frames sent by the node, FD %d, error %d\n",
                  run, lines, n_sent, lost, oldest_lost_age / 1e6, t_frames, got_fd, got_err);
    assert_int_equal(missing_old, 0);
    assert_int_equal(got_fd, 1);
    assert_int_equal(got_err, 1);
    assert_true(t_frames > 50);
    /* replay takes it */
    static rt_node vnode;
    rt_config cfg;
    rt_config_defaults(&cfg);
    t_node_init(&vnode, &cfg, &par);
    char err[512];
    rt_replay_result res;
    if (rt_replay(&vnode, path, NULL, NULL, &res, err, sizeof err) != 0)
        fail_msg("replay of the killed record: %s", err);
    assert_true(vnode.stats.rx_accepted > 0);
    rt_node_free(&vnode);
    unlink(path);
}

static void test_kill9_record(void **state)
{
    (void)state;
    for (int run = 0; run < N_RUNS; run++)
        one_run(run);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_kill9_record),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
