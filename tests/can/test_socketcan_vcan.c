/* can_sock on a real virtual CAN interface: the bench check of socketcan.c
 * with the kernel's CAN stack (no fakes). Needs CAN in the kernel and an up
 * vcan interface, named by $AIRBRAKE_VCAN (default vcan0):
 *     modprobe vcan; ip link add dev vcan0 type vcan; ip link set up vcan0
 * Where there is none (e.g. the development and CI machines, whose kernel
 * has no CAN), it prints why and exits 77, which ctest reports as Skipped,
 * not Passed. For the FD-rejection check, vcan must allow FD frames:
 *     ip link set vcan0 mtu 72 */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <errno.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>

#include "socketcan.h"

static const char *ifname = "vcan0";
static struct can_sock a, b, c;

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* Poll (1 ms steps, up to 1 s) until `want` frames arrived; returns the count.
 * Waits the full second when want == 0, to show that nothing arrives. */
static int recv_wait(struct can_sock *s, struct can_rx_frame *out, int max, int want)
{
    int n = 0;
    for (int ms = 0; ms < 1000 && (want == 0 || n < want); ms++) {
        const int r = can_sock_recv_batch(s, out + n, (size_t)(max - n));
        if (r < 0)
            fail_msg("%s", s->err);
        n += r;
        if (want != 0 && n >= want)
            break;
        const struct timespec ms1 = { 0, 1000000L };
        nanosleep(&ms1, NULL);
    }
    return n;
}

static void open_or_fail(struct can_sock *s, const struct can_sock_config *cfg)
{
    if (can_sock_open(s, cfg) != 0)
        fail_msg("%s", s->err);
}

static int teardown(void **state)
{
    (void)state;
    can_sock_close(&a);
    can_sock_close(&b);
    can_sock_close(&c);
    return 0;
}

static void test_frame_between_sockets_with_kernel_timestamp(void **state)
{
    (void)state;
    const struct can_sock_config cfg = { .ifname = ifname };
    open_or_fail(&a, &cfg);
    open_or_fail(&b, &cfg);
    assert_true(a.kernel_timestamps);
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = 0x18FEFA0B | CAN_EFF_FLAG;
    f.len = 8;
    for (int i = 0; i < 8; i++)
        f.data[i] = (uint8_t)(0x11 * i);
    const int64_t t0 = now_ns();
    assert_int_equal(can_sock_send(&b, &f), 1);
    struct can_rx_frame in[4];
    assert_int_equal(recv_wait(&a, in, 4, 1), 1);
    const int64_t t1 = now_ns();
    assert_int_equal(in[0].frame.can_id, f.can_id);
    assert_int_equal(in[0].frame.len, 8);
    assert_memory_equal(in[0].frame.data, f.data, 8);
    assert_true(in[0].ts_ns >= t0 && in[0].ts_ns <= t1);
    assert_int_equal(a.stats.ts_fallback, 0);
    assert_int_equal(recv_wait(&b, in, 4, 0), 0); /* own frames are not echoed */
}

static void test_kernel_filters(void **state)
{
    (void)state;
    const struct can_filter only_123 = { .can_id = 0x123, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG };
    const struct can_sock_config fcfg = { .ifname = ifname, .filters = &only_123, .n_filters = 1 };
    const struct can_sock_config cfg = { .ifname = ifname };
    open_or_fail(&c, &fcfg);
    open_or_fail(&b, &cfg);
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.len = 1;
    f.can_id = 0x124;
    assert_int_equal(can_sock_send(&b, &f), 1);
    f.can_id = 0x123 | CAN_EFF_FLAG; /* same number, extended: filtered out */
    assert_int_equal(can_sock_send(&b, &f), 1);
    f.can_id = 0x123;
    assert_int_equal(can_sock_send(&b, &f), 1);
    struct can_rx_frame in[4];
    assert_int_equal(recv_wait(&c, in, 4, 1), 1);
    assert_int_equal(in[0].frame.can_id, 0x123);
    assert_int_equal(recv_wait(&c, in, 4, 0), 0);
}

static void test_error_frames_reach_only_subscribers(void **state)
{
    (void)state;
    const struct can_sock_config all = { .ifname = ifname, .err_mask = CAN_ERR_MASK };
    const struct can_sock_config none = { .ifname = ifname };
    open_or_fail(&a, &all);
    open_or_fail(&c, &none);
    open_or_fail(&b, &none);
    struct can_frame e;
    assert_int_equal(can_err_frame_build(CAN_ERRK_BUSOFF, 0, &e), 0);
    assert_int_equal(can_sock_send(&b, &e), 1);
    struct can_rx_frame in[4];
    for (int ms = 0; ms < 1000 && a.stats.err.bus_off == 0; ms++) {
        if (can_sock_recv_batch(&a, in, 4) < 0) /* decoded, not delivered */
            fail_msg("%s", a.err);
        const struct timespec ms1 = { 0, 1000000L };
        nanosleep(&ms1, NULL);
    }
    assert_int_equal(a.stats.err.bus_off, 1);
    assert_int_equal(a.stats.err.state, CAN_BUS_STATE_BUS_OFF);
    assert_int_equal(recv_wait(&c, in, 4, 0), 0);
    assert_int_equal(c.stats.rx_err_frames, 0);
}

static void test_fd_frame_rejected(void **state)
{
    (void)state;
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    const struct can_sock_config cfg = { .ifname = ifname };
    open_or_fail(&a, &cfg);
    open_or_fail(&b, &cfg);
    assert_int_equal(ioctl(b.fd, SIOCGIFMTU, &ifr), 0);
    if (ifr.ifr_mtu != (int)CANFD_MTU) {
        print_message("%s has MTU %d, not %d: FD check skipped (ip link set %s mtu 72)\n",
                      ifname, ifr.ifr_mtu, (int)CANFD_MTU, ifname);
        skip();
    }
    assert_true(a.fd_frames_visible);
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    fd.can_id = 0x321;
    fd.len = 64;
    assert_int_equal(send(b.fd, &fd, CANFD_MTU, MSG_DONTWAIT), (ssize_t)CANFD_MTU);
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = 0x322;
    assert_int_equal(can_sock_send(&b, &f), 1);
    struct can_rx_frame in[4];
    assert_int_equal(recv_wait(&a, in, 4, 1), 1);
    assert_int_equal(in[0].frame.can_id, 0x322);
    assert_int_equal(a.stats.fd_rejected, 1);
}

static void test_link_query_reports_vcan(void **state)
{
    (void)state;
    struct can_link_info li;
    assert_int_equal(can_link_query(ifname, &li), 0);
    assert_false(li.has_controller);
    char want[CAN_ERRMSG_MAX];
    snprintf(want, sizeof want,
             "%s: no CAN controller (virtual interface): state and bit rate not available", ifname);
    assert_string_equal(li.description, want);
}

int main(void)
{
    const char *env = getenv("AIRBRAKE_VCAN");
    if (env != NULL && env[0] != '\0')
        ifname = env;
    const struct can_sock_config cfg = { .ifname = ifname };
    if (can_sock_open(&a, &cfg) != 0) {
        const int e = errno;
        printf("SKIP: no usable %s: %s\n", ifname, a.err);
        if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT || e == ENODEV)
            return 77;
        return 1; /* CAN exists but the socket failed for another reason: a real failure */
    }
    can_sock_close(&a);
    b.fd = c.fd = -1; /* static storage starts at fd 0: never close stdin */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_frame_between_sockets_with_kernel_timestamp, teardown),
        cmocka_unit_test_teardown(test_kernel_filters, teardown),
        cmocka_unit_test_teardown(test_error_frames_reach_only_subscribers, teardown),
        cmocka_unit_test_teardown(test_fd_frame_rejected, teardown),
        cmocka_unit_test_teardown(test_link_query_reports_vcan, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
