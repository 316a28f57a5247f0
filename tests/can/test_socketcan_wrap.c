/* can/socketcan.c against faked syscalls: the linker's --wrap redirects the
 * library's calls to socket, ioctl, setsockopt, bind, recvmsg, send, close,
 * if_nametoindex and libsocketcan's can_get_state, can_get_bittiming and
 * can_do_restart to the __wrap_* fakes below (cmocka's documented technique).
 * This kernel has no CAN, so these are the real code paths under fakes. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <errno.h>
#include <linux/can/error.h>
#include <linux/can/netlink.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>

#include "socketcan.h"

#define FAKE_FD 1000

struct fake_dgram {
    unsigned char bytes[128];
    size_t len;
    int err;                 /* recvmsg fails with this errno instead */
    bool has_tsns;
    struct timespec tsns;
    bool has_tv;
    struct timeval tv;
    bool has_ovfl;
    uint32_t ovfl;
};

struct fake_opt {
    int level, name;
    unsigned char val[CAN_SOCK_FILTERS_MAX * sizeof(struct can_filter)];
    socklen_t len;
};

static struct {
    int socket_calls, socket_errno, socket_domain, socket_type, socket_protocol;
    unsigned long ioctl_req;
    char ioctl_name[IFNAMSIZ];
    int ioctl_errno, ifindex;
    struct fake_opt opts[16];
    int n_opts;
    int fail_level, fail_name, fail_errno; /* setsockopt(level, name) fails */
    int fail2_level, fail2_name;           /* a second failing option */
    int bind_calls, bind_errno;
    struct sockaddr_can bind_addr;
    socklen_t bind_len;
    int close_calls;
    struct fake_dgram rxq[64];
    int rx_n, rx_pos, recv_calls, recv_flags;
    size_t recv_controllen;
    int send_calls, send_flags, send_errno;
    size_t send_len;
    ssize_t send_ret; /* when > 0 and != CAN_MTU: a short write */
    struct can_frame sent;
    unsigned nametoindex;
    int state_ret, state, bt_ret, restart_ret, restart_errno, restart_calls;
    struct can_bittiming bt;
    char restart_name[IFNAMSIZ];
} fk;

int __real_socket(int domain, int type, int protocol);
int __real_close(int fd);

int __wrap_socket(int domain, int type, int protocol)
{
    if (domain != PF_CAN)
        return __real_socket(domain, type, protocol);
    fk.socket_calls++;
    fk.socket_domain = domain;
    fk.socket_type = type;
    fk.socket_protocol = protocol;
    if (fk.socket_errno != 0) {
        errno = fk.socket_errno;
        return -1;
    }
    return FAKE_FD;
}

int __wrap_ioctl(int fd, unsigned long req, ...)
{
    assert_int_equal(fd, FAKE_FD);
    va_list ap;
    va_start(ap, req);
    struct ifreq *ifr = va_arg(ap, struct ifreq *);
    va_end(ap);
    fk.ioctl_req = req;
    memcpy(fk.ioctl_name, ifr->ifr_name, IFNAMSIZ);
    if (fk.ioctl_errno != 0) {
        errno = fk.ioctl_errno;
        return -1;
    }
    ifr->ifr_ifindex = fk.ifindex;
    return 0;
}

int __wrap_setsockopt(int fd, int level, int name, const void *val, socklen_t len)
{
    assert_int_equal(fd, FAKE_FD);
    assert_true(fk.n_opts < 16);
    struct fake_opt *o = &fk.opts[fk.n_opts++];
    o->level = level;
    o->name = name;
    assert_true(len <= sizeof o->val);
    memcpy(o->val, val, len);
    o->len = len;
    if ((level == fk.fail_level && name == fk.fail_name) ||
        (level == fk.fail2_level && name == fk.fail2_name)) {
        errno = fk.fail_errno;
        return -1;
    }
    return 0;
}

int __wrap_bind(int fd, const struct sockaddr *addr, socklen_t len)
{
    assert_int_equal(fd, FAKE_FD);
    fk.bind_calls++;
    assert_true(len <= sizeof fk.bind_addr);
    memcpy(&fk.bind_addr, addr, len);
    fk.bind_len = len;
    if (fk.bind_errno != 0) {
        errno = fk.bind_errno;
        return -1;
    }
    return 0;
}

int __wrap_close(int fd)
{
    if (fd != FAKE_FD)
        return __real_close(fd);
    fk.close_calls++;
    return 0;
}

static void put_cmsg(struct msghdr *mh, size_t *used, int type, const void *data, size_t len)
{
    assert_true(*used + CMSG_SPACE(len) <= fk.recv_controllen); /* can_sock's buffer fits it */
    struct cmsghdr *c = (struct cmsghdr *)((unsigned char *)mh->msg_control + *used);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = type;
    c->cmsg_len = CMSG_LEN(len);
    memcpy(CMSG_DATA(c), data, len);
    *used += CMSG_SPACE(len);
}

ssize_t __wrap_recvmsg(int fd, struct msghdr *mh, int flags)
{
    assert_int_equal(fd, FAKE_FD);
    fk.recv_calls++;
    fk.recv_flags = flags;
    fk.recv_controllen = mh->msg_controllen;
    if (fk.rx_pos >= fk.rx_n) {
        errno = EAGAIN;
        return -1;
    }
    const struct fake_dgram *d = &fk.rxq[fk.rx_pos++];
    if (d->err != 0) {
        errno = d->err;
        return -1;
    }
    assert_int_equal(mh->msg_iovlen, 1);
    const size_t cap = mh->msg_iov[0].iov_len;
    const size_t n = d->len < cap ? d->len : cap;
    memcpy(mh->msg_iov[0].iov_base, d->bytes, n);
    mh->msg_flags = d->len > cap ? MSG_TRUNC : 0;
    size_t used = 0;
    if (d->has_tsns)
        put_cmsg(mh, &used, SCM_TIMESTAMPNS, &d->tsns, sizeof d->tsns);
    if (d->has_tv)
        put_cmsg(mh, &used, SCM_TIMESTAMP, &d->tv, sizeof d->tv);
    if (d->has_ovfl)
        put_cmsg(mh, &used, SO_RXQ_OVFL, &d->ovfl, sizeof d->ovfl);
    mh->msg_controllen = used;
    return (ssize_t)n;
}

ssize_t __wrap_send(int fd, const void *buf, size_t len, int flags)
{
    assert_int_equal(fd, FAKE_FD);
    fk.send_calls++;
    fk.send_flags = flags;
    fk.send_len = len;
    if (fk.send_errno != 0) {
        errno = fk.send_errno;
        return -1;
    }
    memcpy(&fk.sent, buf, len < sizeof fk.sent ? len : sizeof fk.sent);
    return fk.send_ret > 0 ? fk.send_ret : (ssize_t)len;
}

unsigned int __wrap_if_nametoindex(const char *name)
{
    (void)name;
    return fk.nametoindex;
}

int __wrap_can_get_state(const char *name, int *state)
{
    (void)name;
    if (fk.state_ret == 0)
        *state = fk.state;
    return fk.state_ret;
}

int __wrap_can_get_bittiming(const char *name, struct can_bittiming *bt)
{
    (void)name;
    if (fk.bt_ret == 0)
        *bt = fk.bt;
    return fk.bt_ret;
}

int __wrap_can_do_restart(const char *name)
{
    fk.restart_calls++;
    snprintf(fk.restart_name, sizeof fk.restart_name, "%s", name);
    if (fk.restart_ret != 0)
        errno = fk.restart_errno;
    return fk.restart_ret;
}

/* ------------------------------------------------------------------------- */

static struct can_sock sock;

static int reset(void **state)
{
    (void)state;
    memset(&fk, 0, sizeof fk);
    fk.ifindex = 7;
    fk.fail_level = fk.fail2_level = -1;
    return 0;
}

static const struct fake_opt *find_opt(int level, int name)
{
    const struct fake_opt *found = NULL;
    for (int i = 0; i < fk.n_opts; i++)
        if (fk.opts[i].level == level && fk.opts[i].name == name)
            found = &fk.opts[i];
    return found;
}

static int opt_int(int level, int name)
{
    const struct fake_opt *o = find_opt(level, name);
    assert_non_null(o);
    assert_int_equal(o->len, sizeof(int));
    int v;
    memcpy(&v, o->val, sizeof v);
    return v;
}

static void open_ok(const char *ifname, can_err_mask_t err_mask)
{
    const struct can_sock_config cfg = { .ifname = ifname, .err_mask = err_mask };
    assert_int_equal(can_sock_open(&sock, &cfg), 0);
    assert_int_equal(sock.fd, FAKE_FD);
}

static void test_open_no_can_in_kernel(void **state)
{
    (void)state;
    fk.socket_errno = EAFNOSUPPORT;
    const struct can_sock_config cfg = { .ifname = "can0" };
    errno = 0;
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_int_equal(errno, EAFNOSUPPORT);
    assert_int_equal(sock.fd, -1);
    assert_int_equal(fk.close_calls, 0);
    assert_non_null(strstr(sock.err, "can0: socket(PF_CAN, SOCK_RAW, CAN_RAW)"));
    assert_non_null(strstr(sock.err, "this kernel has no CAN support"));
    assert_non_null(strstr(sock.err, "modprobe vcan; ip link add dev vcan0 type vcan; "
                                     "ip link set up vcan0"));
}

static void test_open_can_raw_missing(void **state)
{
    (void)state;
    fk.socket_errno = EPROTONOSUPPORT;
    const struct can_sock_config cfg = { .ifname = "can0" };
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_int_equal(errno, EPROTONOSUPPORT);
    assert_non_null(strstr(sock.err, "modprobe can-raw"));
}

static void test_open_missing_interface(void **state)
{
    (void)state;
    fk.ioctl_errno = ENODEV;
    const struct can_sock_config cfg = { .ifname = "can7" };
    errno = 0;
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_int_equal(errno, ENODEV);
    assert_int_equal(fk.ioctl_req, SIOCGIFINDEX);
    assert_string_equal(fk.ioctl_name, "can7");
    assert_int_equal(fk.close_calls, 1); /* the socket is not leaked */
    assert_int_equal(fk.bind_calls, 0);
    assert_int_equal(sock.fd, -1);
    assert_non_null(strstr(sock.err, "can7: no such network interface (ioctl SIOCGIFINDEX"));
    assert_non_null(strstr(sock.err, "ip link add dev vcan0 type vcan"));
}

static void test_open_bad_config_makes_no_syscall(void **state)
{
    (void)state;
    assert_int_equal(can_sock_open(&sock, NULL), -1);
    assert_int_equal(errno, EINVAL);
    assert_non_null(strstr(sock.err, "no interface name"));
    struct can_sock_config cfg = { .ifname = "" };
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    cfg.ifname = "sixteen_chars_xx";
    errno = 0;
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_int_equal(errno, EINVAL);
    assert_non_null(strstr(sock.err, "'sixteen_chars_xx' is 16 characters long, at most 15"));
    static struct can_filter many[CAN_SOCK_FILTERS_MAX + 1];
    cfg.ifname = "can0";
    cfg.filters = many;
    cfg.n_filters = CAN_SOCK_FILTERS_MAX + 1;
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_non_null(strstr(sock.err, "can0: 513 filters given, valid: 0 (receive all) to 512"));
    cfg.filters = NULL;
    cfg.n_filters = 2;
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_non_null(strstr(sock.err, "with a NULL array"));
    assert_int_equal(fk.socket_calls, 0);
    assert_int_equal(can_sock_open(NULL, &cfg), -1);
}

static void test_open_passes_filters_and_options(void **state)
{
    (void)state;
    const struct can_filter filters[3] = {
        { .can_id = 0x18F00100 | CAN_EFF_FLAG, .can_mask = CAN_EFF_FLAG | 0x1FFFFF00 },
        { .can_id = 0x123, .can_mask = CAN_SFF_MASK },
        { .can_id = 0x700 | CAN_INV_FILTER, .can_mask = 0x700 },
    };
    const struct can_sock_config cfg = {
        .ifname = "can1", .filters = filters, .n_filters = 3,
        .err_mask = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_FLAG, /* flag bit is dropped */
    };
    assert_int_equal(can_sock_open(&sock, &cfg), 0);
    assert_int_equal(fk.socket_domain, PF_CAN);
    assert_int_equal(fk.socket_type, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC);
    assert_int_equal(fk.socket_protocol, CAN_RAW);
    const struct fake_opt *f = find_opt(SOL_CAN_RAW, CAN_RAW_FILTER);
    assert_non_null(f);
    assert_int_equal(f->len, sizeof filters);
    assert_memory_equal(f->val, filters, sizeof filters);
    const struct fake_opt *e = find_opt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER);
    assert_non_null(e);
    assert_int_equal(e->len, sizeof(can_err_mask_t));
    can_err_mask_t m;
    memcpy(&m, e->val, sizeof m);
    assert_int_equal(m, CAN_ERR_BUSOFF | CAN_ERR_CRTL);
    assert_int_equal(opt_int(SOL_CAN_RAW, CAN_RAW_FD_FRAMES), 1);
    assert_int_equal(opt_int(SOL_SOCKET, SO_TIMESTAMPNS), 1);
    assert_int_equal(opt_int(SOL_SOCKET, SO_RXQ_OVFL), 1);
    assert_null(find_opt(SOL_SOCKET, SO_TIMESTAMP)); /* only as a fallback */
    assert_int_equal(fk.bind_calls, 1);
    assert_int_equal(fk.bind_len, sizeof(struct sockaddr_can));
    assert_int_equal(fk.bind_addr.can_family, AF_CAN);
    assert_int_equal(fk.bind_addr.can_ifindex, 7);
    assert_int_equal(sock.ifindex, 7);
    assert_string_equal(sock.ifname, "can1");
    assert_true(sock.fd_frames_visible);
    assert_true(sock.kernel_timestamps);
    assert_string_equal(sock.err, "");
    can_sock_close(&sock);
    can_sock_close(&sock);
    assert_int_equal(fk.close_calls, 1);
    assert_int_equal(sock.fd, -1);
}

static void test_open_without_filters_keeps_kernel_default(void **state)
{
    (void)state;
    open_ok("vcan0", 0);
    assert_null(find_opt(SOL_CAN_RAW, CAN_RAW_FILTER));
    const struct fake_opt *e = find_opt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER);
    assert_non_null(e);
    can_err_mask_t m = 1;
    memcpy(&m, e->val, sizeof m);
    assert_int_equal(m, 0);
}

static void test_open_filter_refused(void **state)
{
    (void)state;
    fk.fail_level = SOL_CAN_RAW;
    fk.fail_name = CAN_RAW_FILTER;
    fk.fail_errno = ENOMEM;
    const struct can_filter one = { .can_id = 0x100, .can_mask = 0x700 };
    const struct can_sock_config cfg = { .ifname = "can0", .filters = &one, .n_filters = 1 };
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_int_equal(errno, ENOMEM);
    assert_non_null(strstr(sock.err, "can0: setsockopt(CAN_RAW_FILTER, 1 filters)"));
    assert_int_equal(fk.close_calls, 1);
    assert_int_equal(fk.bind_calls, 0);
}

static void test_open_optional_features_refused(void **state)
{
    (void)state;
    fk.fail_level = SOL_CAN_RAW;
    fk.fail_name = CAN_RAW_FD_FRAMES;
    fk.fail2_level = SOL_SOCKET;
    fk.fail2_name = SO_TIMESTAMPNS;
    fk.fail_errno = ENOPROTOOPT;
    open_ok("can0", 0);
    assert_false(sock.fd_frames_visible);
    assert_int_equal(opt_int(SOL_SOCKET, SO_TIMESTAMP), 1); /* fallback tried */
    assert_true(sock.kernel_timestamps);
}

static void test_open_bind_fails(void **state)
{
    (void)state;
    fk.bind_errno = ENODEV;
    const struct can_sock_config cfg = { .ifname = "eth0" };
    assert_int_equal(can_sock_open(&sock, &cfg), -1);
    assert_int_equal(errno, ENODEV);
    assert_non_null(strstr(sock.err, "eth0: bind(AF_CAN, ifindex 7)"));
    assert_non_null(strstr(sock.err, "not a CAN interface"));
    assert_int_equal(fk.close_calls, 1);
}

static struct fake_dgram *queue_frame(canid_t id, uint8_t len)
{
    struct fake_dgram *d = &fk.rxq[fk.rx_n++];
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = id;
    f.len = len;
    for (uint8_t i = 0; i < 8; i++)
        f.data[i] = (uint8_t)(0xA0 + i);
    memcpy(d->bytes, &f, sizeof f);
    d->len = CAN_MTU;
    return d;
}

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void test_recv_timestamps_from_cmsg(void **state)
{
    (void)state;
    open_ok("can0", CAN_ERR_MASK);
    struct fake_dgram *d = queue_frame(0x18FEFA0B | CAN_EFF_FLAG, 8);
    d->has_tsns = true;
    d->tsns.tv_sec = 1607120998;
    d->tsns.tv_nsec = 528012345;
    d = queue_frame(0x123, 2);
    d->has_tv = true; /* SO_TIMESTAMP (µs) form */
    d->tv.tv_sec = 1607120999;
    d->tv.tv_usec = 1;
    d = queue_frame(0x124, 1);
    d->has_ovfl = true; /* no timestamp, but a drop counter */
    d->ovfl = 5;
    d = queue_frame(0x125, 0);
    d->has_tsns = true;
    d->tsns.tv_sec = 1;
    d->has_ovfl = true;
    d->ovfl = 7;

    struct can_rx_frame in[8];
    const int64_t t0 = now_ns();
    assert_int_equal(can_sock_recv_batch(&sock, in, 8), 4);
    const int64_t t1 = now_ns();
    assert_true((fk.recv_flags & MSG_DONTWAIT) != 0);
    assert_int_equal(fk.recv_calls, 5); /* 4 frames, then EAGAIN */
    assert_int_equal(in[0].frame.can_id, 0x18FEFA0B | CAN_EFF_FLAG);
    assert_int_equal(in[0].frame.len, 8);
    assert_int_equal(in[0].frame.data[7], 0xA7);
    assert_int_equal(in[0].ts_ns, 1607120998528012345LL);
    assert_int_equal(in[1].ts_ns, 1607120999000001000LL);
    assert_true(in[2].ts_ns >= t0 && in[2].ts_ns <= t1); /* fallback clock */
    assert_int_equal(in[3].ts_ns, 1000000000LL);
    assert_int_equal(sock.stats.ts_fallback, 1);
    assert_int_equal(sock.stats.rx_kernel_drops, 7); /* cumulative 5, then 7 */
    assert_int_equal(sock.stats.rx_frames, 4);
}

static void test_recv_rejects_fd_and_bad_frames(void **state)
{
    (void)state;
    open_ok("can0", CAN_ERR_MASK);
    struct fake_dgram *d = &fk.rxq[fk.rx_n++];
    struct canfd_frame fd;
    memset(&fd, 0, sizeof fd);
    fd.can_id = 0x100;
    fd.len = 64;
    memcpy(d->bytes, &fd, sizeof fd);
    d->len = CANFD_MTU;
    queue_frame(0x101, 9);                /* classic with len > 8 */
    fk.rxq[fk.rx_n++].len = 13;           /* odd size */
    fk.rxq[fk.rx_n++].len = 100;          /* larger than the buffer: MSG_TRUNC */
    queue_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8);
    queue_frame(0x102, 3);
    struct can_rx_frame in[8];
    memset(in, 0, sizeof in);
    assert_int_equal(can_sock_recv_batch(&sock, in, 8), 1);
    assert_int_equal(in[0].frame.can_id, 0x102);
    assert_int_equal(in[1].frame.can_id, 0); /* nothing else written */
    assert_int_equal(sock.stats.fd_rejected, 1);
    assert_int_equal(sock.stats.dlc_rejected, 1);
    assert_int_equal(sock.stats.bad_size, 2);
    assert_int_equal(sock.stats.rx_err_frames, 1);
    assert_int_equal(sock.stats.err.bus_off, 1);
    assert_int_equal(sock.stats.err.state, CAN_BUS_STATE_BUS_OFF);
    assert_int_equal(sock.stats.rx_frames, 1);
}

static void test_recv_error_frames_delivered_on_request(void **state)
{
    (void)state;
    const struct can_sock_config cfg = { .ifname = "can0", .err_mask = CAN_ERR_MASK,
                                         .deliver_error_frames = true };
    assert_int_equal(can_sock_open(&sock, &cfg), 0);
    struct fake_dgram *d = queue_frame(CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT, 8);
    d->bytes[offsetof(struct can_frame, data) + 1] = CAN_ERR_CRTL_TX_PASSIVE;
    d->bytes[offsetof(struct can_frame, data) + 6] = 140;
    struct can_rx_frame in[2];
    assert_int_equal(can_sock_recv_batch(&sock, in, 2), 1);
    assert_int_equal(in[0].frame.can_id, CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT);
    assert_int_equal(sock.stats.err.error_passive, 1);
    assert_int_equal(sock.stats.err.tx_error_count, 140);
    assert_int_equal(sock.stats.rx_frames, 0);
    assert_int_equal(sock.stats.rx_err_frames, 1);
}

static void test_recv_errors(void **state)
{
    (void)state;
    open_ok("can0", 0);
    struct can_rx_frame in[4];
    assert_int_equal(can_sock_recv_batch(&sock, in, 4), 0); /* EAGAIN: nothing pending */
    fk.rxq[fk.rx_n++].err = EINTR;                           /* retried */
    queue_frame(0x10, 1);
    fk.rxq[fk.rx_n++].err = ENETDOWN; /* after a frame: count returned, error kept */
    fk.rxq[fk.rx_n++].err = ENETDOWN;
    assert_int_equal(can_sock_recv_batch(&sock, in, 4), 1);
    errno = 0;
    assert_int_equal(can_sock_recv_batch(&sock, in, 4), -1);
    assert_int_equal(errno, ENETDOWN);
    assert_non_null(strstr(sock.err, "can0: recvmsg: "));
    assert_int_equal(can_sock_recv_batch(&sock, NULL, 4), -1);
    assert_int_equal(errno, EINVAL);
    can_sock_close(&sock);
    assert_int_equal(can_sock_recv_batch(&sock, in, 4), -1);
    assert_int_equal(errno, EBADF);
}

static void test_send_paths(void **state)
{
    (void)state;
    open_ok("can0", 0);
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = 0x18FF0011 | CAN_EFF_FLAG;
    f.len = 8;
    f.data[0] = 0x5A;
    assert_int_equal(can_sock_send(&sock, &f), 1);
    assert_int_equal(fk.send_len, CAN_MTU);
    assert_true((fk.send_flags & MSG_DONTWAIT) != 0);
    assert_memory_equal(&fk.sent, &f, sizeof f);
    assert_int_equal(sock.stats.tx_frames, 1);

    fk.send_errno = ENOBUFS; /* device queue full: counted, not fatal */
    assert_int_equal(can_sock_send(&sock, &f), 0);
    fk.send_errno = EAGAIN; /* socket buffer full: same */
    assert_int_equal(can_sock_send(&sock, &f), 0);
    assert_int_equal(sock.stats.tx_busy, 2);
    assert_string_equal(sock.err, "");
    fk.send_errno = 0;
    assert_int_equal(can_sock_send(&sock, &f), 1); /* next cycle: goes out */
    assert_int_equal(sock.stats.tx_frames, 2);

    fk.send_errno = ENETDOWN;
    errno = 0;
    assert_int_equal(can_sock_send(&sock, &f), -1);
    assert_int_equal(errno, ENETDOWN);
    assert_non_null(strstr(sock.err, "can0: send: "));
    assert_non_null(strstr(sock.err, "ip link set up can0"));
    fk.send_errno = 0;
    fk.send_ret = 4;
    assert_int_equal(can_sock_send(&sock, &f), -1);
    assert_int_equal(errno, EIO);
    assert_non_null(strstr(sock.err, "short write, 4 of 16 bytes"));

    const int calls = fk.send_calls;
    f.len = 9;
    assert_int_equal(can_sock_send(&sock, &f), -1);
    assert_int_equal(errno, EINVAL);
    assert_int_equal(fk.send_calls, calls); /* refused before the syscall */
    assert_int_equal(sock.stats.tx_invalid, 1);
    assert_int_equal(sock.stats.tx_busy, 2);
}

static void test_link_vcan_reported_cleanly(void **state)
{
    (void)state;
    fk.nametoindex = 5;
    fk.state_ret = -1; /* vcan: no CAN netlink data */
    fk.bt_ret = -1;
    struct can_link_info li;
    assert_int_equal(can_link_query("vcan0", &li), 0);
    assert_false(li.has_controller);
    assert_false(li.state_known);
    assert_false(li.bitrate_known);
    assert_string_equal(li.description,
                        "vcan0: no CAN controller (virtual interface): state and bit rate not available");
    assert_int_equal(can_link_restart_if_bus_off("vcan0", &li), 0);
    assert_int_equal(fk.restart_calls, 0);
}

static void test_link_real_controller(void **state)
{
    (void)state;
    fk.nametoindex = 3;
    fk.state = CAN_STATE_ERROR_PASSIVE;
    fk.bt.bitrate = 250000;
    fk.bt.sample_point = 875;
    struct can_link_info li;
    assert_int_equal(can_link_query("can0", &li), 0);
    assert_true(li.has_controller);
    assert_true(li.state_known);
    assert_int_equal(li.state, CAN_STATE_ERROR_PASSIVE);
    assert_true(li.bitrate_known);
    assert_int_equal(li.bitrate_bps, 250000);
    assert_int_equal(li.sample_point_permille, 875);
    assert_string_equal(li.description, "can0: error-passive, 250000 bit/s, sample point 87.5 %");
    assert_int_equal(can_link_restart_if_bus_off("can0", NULL), 0); /* not bus-off */
    assert_int_equal(fk.restart_calls, 0);

    fk.bt_ret = -1;
    assert_int_equal(can_link_query("can0", &li), 0);
    assert_false(li.bitrate_known);
    assert_non_null(strstr(li.description, "can0: error-passive, bit rate not available"));
}

static void test_link_missing_interface(void **state)
{
    (void)state;
    fk.nametoindex = 0;
    struct can_link_info li;
    errno = 0;
    assert_int_equal(can_link_query("can9", &li), -1);
    assert_int_equal(errno, ENODEV);
    assert_string_equal(li.description, "can9: no such network interface (if_nametoindex)");
    assert_int_equal(can_link_query("waytoolonginterface", &li), -1);
    assert_int_equal(errno, EINVAL);
    assert_int_equal(can_link_query(NULL, &li), -1);
    assert_int_equal(can_link_query("can0", NULL), -1);
    assert_int_equal(can_link_restart_if_bus_off("can9", NULL), -1);
    assert_int_equal(fk.restart_calls, 0);
}

static void test_bus_off_triggers_restart(void **state)
{
    (void)state;
    fk.nametoindex = 3;
    fk.state = CAN_STATE_BUS_OFF;
    fk.bt.bitrate = 500000;
    struct can_link_info li;
    assert_int_equal(can_link_restart_if_bus_off("can0", &li), 1);
    assert_int_equal(fk.restart_calls, 1);
    assert_string_equal(fk.restart_name, "can0");
    assert_int_equal(li.state, CAN_STATE_BUS_OFF);
    assert_string_equal(can_link_state_name(li.state), "bus-off");

    fk.restart_ret = -1;
    fk.restart_errno = EPERM;
    errno = 0;
    assert_int_equal(can_link_restart_if_bus_off("can0", &li), -1);
    assert_int_equal(errno, EPERM);
    assert_int_equal(fk.restart_calls, 2);
    assert_non_null(strstr(li.description, "can0: bus-off, can_do_restart failed"));
    assert_non_null(strstr(li.description, "CAP_NET_ADMIN"));
    fk.restart_errno = 0; /* libsocketcan failed without an errno */
    assert_int_equal(can_link_restart_if_bus_off("can0", NULL), -1);
    assert_int_equal(errno, EIO);
}

static void test_state_names(void **state)
{
    (void)state;
    assert_string_equal(can_link_state_name(CAN_STATE_ERROR_ACTIVE), "error-active");
    assert_string_equal(can_link_state_name(CAN_STATE_ERROR_WARNING), "error-warning");
    assert_string_equal(can_link_state_name(CAN_STATE_STOPPED), "stopped");
    assert_string_equal(can_link_state_name(CAN_STATE_SLEEPING), "sleeping");
    assert_string_equal(can_link_state_name(42), "invalid");
}

#define T(f) cmocka_unit_test_setup(f, reset)
int main(void)
{
    const struct CMUnitTest tests[] = {
        T(test_open_no_can_in_kernel),
        T(test_open_can_raw_missing),
        T(test_open_missing_interface),
        T(test_open_bad_config_makes_no_syscall),
        T(test_open_passes_filters_and_options),
        T(test_open_without_filters_keeps_kernel_default),
        T(test_open_filter_refused),
        T(test_open_optional_features_refused),
        T(test_open_bind_fails),
        T(test_recv_timestamps_from_cmsg),
        T(test_recv_rejects_fd_and_bad_frames),
        T(test_recv_error_frames_delivered_on_request),
        T(test_recv_errors),
        T(test_send_paths),
        T(test_link_vcan_reported_cleanly),
        T(test_link_real_controller),
        T(test_link_missing_interface),
        T(test_bus_off_triggers_restart),
        T(test_state_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
