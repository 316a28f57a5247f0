/* can_transport_pair(): the test transport the rt loop runs over in tests.
 * Real sockets (socketpair AF_UNIX SOCK_SEQPACKET), real can_sock code. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <errno.h>
#include <linux/can/error.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "transport.h"

static struct can_transport loop_end, bench_end;

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static struct can_frame frame(canid_t id, uint8_t len, uint8_t fill)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id;
    f.len = len;
    for (uint8_t i = 0; i < len && i < 8; i++)
        f.data[i] = (uint8_t)(fill + i);
    return f;
}

static void assert_same_frame(const struct can_frame *a, const struct can_frame *b)
{
    assert_int_equal(a->can_id, b->can_id);
    assert_int_equal(a->len, b->len);
    assert_memory_equal(a->data, b->data, a->len);
}

static int setup(void **state)
{
    (void)state;
    return can_transport_pair(&loop_end, &bench_end, 0, false);
}

static int teardown(void **state)
{
    (void)state;
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    return 0;
}

static void test_frames_flow_both_ways(void **state)
{
    (void)state;
    assert_string_equal(loop_end.kind, "pair");
    const struct can_frame out[3] = {
        frame(0x123, 8, 0x10),
        frame(0x18F001FE | CAN_EFF_FLAG, 8, 0x20),
        frame(0x7FF | CAN_RTR_FLAG, 0, 0),
    };
    const int64_t t0 = now_ns();
    for (int i = 0; i < 3; i++)
        assert_int_equal(can_transport_send(&loop_end, &out[i]), 1);
    struct can_rx_frame in[8];
    assert_int_equal(can_transport_recv_batch(&bench_end, in, 8), 3);
    const int64_t t1 = now_ns();
    for (int i = 0; i < 3; i++) {
        assert_same_frame(&in[i].frame, &out[i]);
        assert_true(in[i].ts_ns >= t0 && in[i].ts_ns <= t1);
    }
    assert_int_equal(can_transport_stats(&loop_end)->tx_frames, 3);
    assert_int_equal(can_transport_stats(&bench_end)->rx_frames, 3);

    const struct can_frame back = frame(0x18FEFA0B | CAN_EFF_FLAG, 3, 0x40);
    assert_int_equal(can_transport_send(&bench_end, &back), 1);
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 8), 1);
    assert_same_frame(&in[0].frame, &back);
    assert_int_equal(can_transport_stats(&loop_end)->ts_fallback, 0);
}

static void test_empty_returns_zero_without_blocking(void **state)
{
    (void)state;
    struct can_rx_frame in[4];
    const int64_t t0 = now_ns();
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 4), 0);
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 0), 0);
    assert_true(now_ns() - t0 < 100000000LL); /* well under 100 ms: did not wait */
    assert_string_equal(can_transport_error(&loop_end), "");
}

static void test_batch_returns_pending_up_to_array_size(void **state)
{
    (void)state;
    for (uint8_t i = 0; i < 10; i++) {
        const struct can_frame f = frame(0x100U + i, 1, i);
        assert_int_equal(can_transport_send(&bench_end, &f), 1);
    }
    struct can_rx_frame in[4];
    unsigned next = 0;
    const int expect[] = { 4, 4, 2, 0 };
    for (int call = 0; call < 4; call++) {
        const int n = can_transport_recv_batch(&loop_end, in, 4);
        assert_int_equal(n, expect[call]);
        for (int i = 0; i < n; i++, next++)
            assert_int_equal(in[i].frame.can_id, 0x100U + next); /* order kept */
    }
    assert_int_equal(next, 10);
}

static void test_full_buffer_is_counted_not_blocking(void **state)
{
    (void)state;
    teardown(state);
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 4096, false), 0);
    const struct can_frame f = frame(0x321, 8, 0);
    int sent = 0, r = 1;
    while (sent < 100000 && (r = can_transport_send(&loop_end, &f)) == 1)
        sent++;
    assert_int_equal(r, 0); /* the buffer filled before 100000 frames */
    assert_true(sent > 0);
    assert_int_equal(can_transport_stats(&loop_end)->tx_busy, 1);
    assert_int_equal(can_transport_stats(&loop_end)->tx_frames, (uint64_t)sent);
    assert_int_equal(can_transport_send(&loop_end, &f), 0); /* still full: counted again */
    assert_int_equal(can_transport_stats(&loop_end)->tx_busy, 2);

    struct can_rx_frame in[16];
    int got = 0, n;
    while ((n = can_transport_recv_batch(&bench_end, in, 16)) > 0)
        got += n;
    assert_int_equal(n, 0);
    assert_int_equal(got, sent); /* nothing lost, nothing duplicated */
    assert_int_equal(can_transport_send(&loop_end, &f), 1); /* drained: sends again */
}

static void send_raw(const void *buf, size_t len)
{
    assert_int_equal(send(bench_end.sock.fd, buf, len, MSG_DONTWAIT), (ssize_t)len);
}

static void test_fd_and_bad_datagrams_rejected(void **state)
{
    (void)state;
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    fd.can_id = 0x123;
    fd.len = 64;
    fd.flags = CANFD_BRS;
    send_raw(&fd, CANFD_MTU);
    struct can_frame bad_dlc = frame(0x124, 8, 0);
    bad_dlc.len = 9;
    send_raw(&bad_dlc, CAN_MTU);
    const unsigned char odd[10] = { 0 };
    send_raw(odd, sizeof odd);
    unsigned char big[100];
    memset(big, 0, sizeof big);
    send_raw(big, sizeof big); /* longer than an FD frame: truncated */
    const struct can_frame good = frame(0x125, 2, 7);
    send_raw(&good, CAN_MTU);

    struct can_rx_frame in[8];
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 8), 1);
    assert_same_frame(&in[0].frame, &good);
    const struct can_io_stats *st = can_transport_stats(&loop_end);
    assert_int_equal(st->fd_rejected, 1);
    assert_int_equal(st->dlc_rejected, 1);
    assert_int_equal(st->bad_size, 2);
    assert_int_equal(st->rx_frames, 1);
}

static void test_send_rejects_len_over_8(void **state)
{
    (void)state;
    struct can_frame f = frame(0x100, 8, 0);
    f.len = 12;
    errno = 0;
    assert_int_equal(can_transport_send(&loop_end, &f), -1);
    assert_int_equal(errno, EINVAL);
    assert_int_equal(can_transport_stats(&loop_end)->tx_invalid, 1);
    assert_int_equal(can_transport_stats(&loop_end)->tx_frames, 0);
    assert_non_null(strstr(can_transport_error(&loop_end), "valid for classic CAN: 0 to 8"));
    struct can_rx_frame in[2];
    assert_int_equal(can_transport_recv_batch(&bench_end, in, 2), 0); /* nothing went out */
}

static void test_error_frames_decoded(void **state)
{
    (void)state;
    struct can_frame e;
    assert_int_equal(can_err_frame_build(CAN_ERRK_BUSOFF, 0, &e), 0);
    assert_int_equal(can_transport_send(&bench_end, &e), 1);
    const struct can_frame d = frame(0x200, 1, 1);
    assert_int_equal(can_transport_send(&bench_end, &d), 1);
    struct can_rx_frame in[4];
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 4), 1); /* decoded, not delivered */
    assert_same_frame(&in[0].frame, &d);
    const struct can_io_stats *st = can_transport_stats(&loop_end);
    assert_int_equal(st->rx_err_frames, 1);
    assert_int_equal(st->err.bus_off, 1);
    assert_int_equal(st->err.state, CAN_BUS_STATE_BUS_OFF);
    assert_int_equal(st->rx_frames, 1);

    teardown(state);
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, true), 0);
    assert_int_equal(can_transport_send(&bench_end, &e), 1);
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 4), 1); /* delivered as well */
    assert_int_equal(in[0].frame.can_id, CAN_ERR_FLAG | CAN_ERR_BUSOFF);
    assert_int_equal(can_transport_stats(&loop_end)->err.bus_off, 1);
}

/* A flood of rejected datagrams cannot keep one call busy: at most
 * max_frames + CAN_SOCK_RX_EXTRA_MAX datagrams are read per call. */
static void test_read_budget_is_bounded(void **state)
{
    (void)state;
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    const int n_fd = CAN_SOCK_RX_EXTRA_MAX + 8;
    for (int i = 0; i < n_fd; i++)
        send_raw(&fd, CANFD_MTU);
    const struct can_frame good = frame(0x42, 1, 0);
    send_raw(&good, CAN_MTU);
    struct can_rx_frame in[1];
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 1), 0);
    assert_int_equal(can_transport_stats(&loop_end)->fd_rejected, 1 + CAN_SOCK_RX_EXTRA_MAX);
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 1), 1);
    assert_int_equal(in[0].frame.can_id, 0x42);
    assert_int_equal(can_transport_stats(&loop_end)->fd_rejected, n_fd);
}

static void test_peer_closed_and_closed_socket(void **state)
{
    (void)state;
    const struct can_frame f = frame(0x1, 0, 0);
    assert_int_equal(can_transport_send(&bench_end, &f), 1);
    can_transport_close(&bench_end);
    can_transport_close(&bench_end); /* idempotent */
    struct can_rx_frame in[4];
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 4), 1); /* pending frame kept */
    errno = 0;
    assert_int_equal(can_transport_recv_batch(&loop_end, in, 4), -1);
    assert_int_equal(errno, ENOTCONN);
    assert_non_null(strstr(can_transport_error(&loop_end), "pair-loop: recvmsg: peer closed"));
    errno = 0;
    assert_int_equal(can_transport_send(&loop_end, &f), -1); /* EPIPE, and no SIGPIPE */
    assert_int_equal(errno, EPIPE);
    errno = 0;
    assert_int_equal(can_transport_recv_batch(&bench_end, in, 4), -1);
    assert_int_equal(errno, EBADF);
}

static void test_pair_bad_arguments(void **state)
{
    (void)state;
    static struct can_transport t, u;
    errno = 0;
    assert_int_equal(can_transport_pair(&t, &t, 0, false), -1);
    assert_int_equal(errno, EINVAL);
    errno = 0;
    assert_int_equal(can_transport_pair(&t, NULL, 0, false), -1);
    assert_int_equal(errno, EINVAL);
    errno = 0;
    assert_int_equal(can_transport_pair(&t, &u, -1, false), -1);
    assert_int_equal(errno, EINVAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_frames_flow_both_ways, setup, teardown),
        cmocka_unit_test_setup_teardown(test_empty_returns_zero_without_blocking, setup, teardown),
        cmocka_unit_test_setup_teardown(test_batch_returns_pending_up_to_array_size, setup, teardown),
        cmocka_unit_test_setup_teardown(test_full_buffer_is_counted_not_blocking, setup, teardown),
        cmocka_unit_test_setup_teardown(test_fd_and_bad_datagrams_rejected, setup, teardown),
        cmocka_unit_test_setup_teardown(test_send_rejects_len_over_8, setup, teardown),
        cmocka_unit_test_setup_teardown(test_error_frames_decoded, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_budget_is_bounded, setup, teardown),
        cmocka_unit_test_setup_teardown(test_peer_closed_and_closed_socket, setup, teardown),
        cmocka_unit_test_setup_teardown(test_pair_bad_arguments, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
