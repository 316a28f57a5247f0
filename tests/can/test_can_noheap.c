/* The real-time contract of socketcan.h: can_sock_recv_batch() and
 * can_sock_send() allocate no heap memory. This program replaces malloc,
 * calloc, realloc and free for the whole process (glibc included: symbols in
 * the executable take precedence) with counting forwarders to glibc's
 * __libc_* allocator, arms the counter, and drives the receive and send
 * paths over a real socketpair transport, kernel timestamps (SO_TIMESTAMPNS
 * cmsgs) included. Not built with ASan, which brings its own malloc. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdlib.h>

#include "alloc_count.h"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "transport.h"


static struct can_transport loop_end, bench_end;

/* The counter itself must work, or the test below proves nothing. */
static void test_counter_sees_allocations(void **state)
{
    (void)state;
    assert_true(alloc_count_works());
}

static void test_recv_send_allocate_nothing(void **state)
{
    (void)state;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 4096, false), 0);
    const int one = 1;
    assert_int_equal(setsockopt(loop_end.sock.fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one), 0);
    loop_end.sock.kernel_timestamps = true; /* white box: as can_sock_open sets it */

    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = 0x18FF0011 | CAN_EFF_FLAG;
    f.len = 8;
    struct can_frame e;
    assert_int_equal(can_err_frame_build(CAN_ERRK_PASSIVE, 0, &e), 0);
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    struct can_rx_frame in[16];

    alloc_count_arm(1);
    for (int cycle = 0; cycle < 1000; cycle++) {
        int ok = can_transport_send(&bench_end, &f);
        ok &= can_transport_send(&bench_end, &e);
        ok &= send(bench_end.sock.fd, &fd, CANFD_MTU, MSG_DONTWAIT) == (ssize_t)CANFD_MTU;
        ok &= can_transport_recv_batch(&loop_end, in, 16) == 1;
        ok &= can_transport_recv_batch(&loop_end, in, 16) == 0; /* empty */
        if (!ok) {
            alloc_count_arm(0);
            fail_msg("cycle %d: %s", cycle, can_transport_error(&loop_end));
        }
    }
    int sent = 0;
    while (can_transport_send(&loop_end, &f) == 1 && sent < 100000) /* until full */
        sent++;
    alloc_count_arm(0);

    assert_int_equal(alloc_count(), 0);
    const struct can_io_stats *st = can_transport_stats(&loop_end);
    assert_int_equal(st->rx_frames, 1000);
    assert_int_equal(st->fd_rejected, 1000);
    assert_int_equal(st->err.error_passive, 1000);
    assert_int_equal(st->ts_fallback, 0); /* every frame carried a kernel timestamp */
    assert_int_equal(st->tx_busy, 1);
    assert_true(sent > 0);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counter_sees_allocations),
        cmocka_unit_test(test_recv_send_allocate_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
