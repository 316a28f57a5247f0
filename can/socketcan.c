/* socketcan.c: raw CAN sockets and CAN link state (libsocketcan).
 * Contracts are in socketcan.h. */
#define _GNU_SOURCE /* struct ifreq, SIOCGIFINDEX, SOCK_NONBLOCK */
#include "socketcan.h"
#include "socketcan_internal.h"

#include <errno.h>
#include <libsocketcan.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

_Static_assert(CAN_IFNAME_MAX == IFNAMSIZ, "CAN_IFNAME_MAX must match the kernel's IFNAMSIZ");
_Static_assert(CAN_SOCK_FILTERS_MAX == CAN_RAW_FILTER_MAX, "filter limit must match the kernel");
_Static_assert(sizeof(struct canfd_frame) == CANFD_MTU, "receive buffer holds one FD frame");

#define VCAN_HOWTO "modprobe vcan; ip link add dev vcan0 type vcan; ip link set up vcan0"

static int64_t realtime_ns(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_REALTIME, &ts) != 0)
        return 0;
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* Fail in can_sock_open: close what is open, keep errno `e`. */
static int open_fail(struct can_sock *s, int e)
{
    if (s->fd >= 0) {
        (void)close(s->fd);
        s->fd = -1;
    }
    errno = e;
    return -1;
}

static int set_int_opt(int fd, int level, int name, int value)
{
    return setsockopt(fd, level, name, &value, sizeof value);
}

int can_sock_open(struct can_sock *s, const struct can_sock_config *cfg)
{
    if (s == NULL) {
        errno = EINVAL;
        return -1;
    }
    memset(s, 0, sizeof *s);
    s->fd = -1;
    if (cfg == NULL || cfg->ifname == NULL || cfg->ifname[0] == '\0') {
        snprintf(s->err, sizeof s->err,
                 "can_sock_open: no interface name given (expected e.g. \"can0\" or \"vcan0\")");
        return open_fail(s, EINVAL);
    }
    const size_t name_len = strlen(cfg->ifname);
    if (name_len >= CAN_IFNAME_MAX) {
        snprintf(s->err, sizeof s->err,
                 "can_sock_open: interface name '%.64s' is %zu characters long, at most %d are valid",
                 cfg->ifname, name_len, CAN_IFNAME_MAX - 1);
        return open_fail(s, EINVAL);
    }
    memcpy(s->ifname, cfg->ifname, name_len + 1);
    if (cfg->n_filters > CAN_SOCK_FILTERS_MAX || (cfg->n_filters > 0 && cfg->filters == NULL)) {
        snprintf(s->err, sizeof s->err,
                 "%s: %zu filters given%s, valid: 0 (receive all) to %d (CAN_RAW_FILTER_MAX)",
                 s->ifname, cfg->n_filters, cfg->filters == NULL ? " with a NULL array" : "",
                 CAN_SOCK_FILTERS_MAX);
        return open_fail(s, EINVAL);
    }

    s->fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (s->fd < 0) {
        const int e = errno;
        if (e == EAFNOSUPPORT)
            snprintf(s->err, sizeof s->err,
                     "%s: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s: this kernel has no CAN support "
                     "(CONFIG_CAN); on a kernel with CAN, get a virtual bus with: " VCAN_HOWTO,
                     s->ifname, strerror(e));
        else if (e == EPROTONOSUPPORT)
            snprintf(s->err, sizeof s->err,
                     "%s: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s: the can-raw module is not loaded "
                     "(modprobe can-raw)",
                     s->ifname, strerror(e));
        else
            snprintf(s->err, sizeof s->err, "%s: socket(PF_CAN, SOCK_RAW, CAN_RAW): %s", s->ifname,
                     strerror(e));
        return open_fail(s, e);
    }

    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    memcpy(ifr.ifr_name, s->ifname, name_len + 1);
    if (ioctl(s->fd, SIOCGIFINDEX, &ifr) < 0) {
        const int e = errno;
        if (e == ENODEV)
            snprintf(s->err, sizeof s->err,
                     "%s: no such network interface (ioctl SIOCGIFINDEX: %s); list CAN interfaces "
                     "with 'ip -details link show type can', or create a virtual one: " VCAN_HOWTO,
                     s->ifname, strerror(e));
        else
            snprintf(s->err, sizeof s->err, "%s: ioctl SIOCGIFINDEX: %s", s->ifname, strerror(e));
        return open_fail(s, e);
    }
    s->ifindex = ifr.ifr_ifindex;

    if (cfg->n_filters > 0 &&
        setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_FILTER, cfg->filters,
                   (socklen_t)(cfg->n_filters * sizeof cfg->filters[0])) < 0) {
        const int e = errno;
        snprintf(s->err, sizeof s->err, "%s: setsockopt(CAN_RAW_FILTER, %zu filters): %s",
                 s->ifname, cfg->n_filters, strerror(e));
        return open_fail(s, e);
    }
    can_err_mask_t err_mask = cfg->err_mask & CAN_ERR_MASK;
    int join = 1;
    if (cfg->join_filters && cfg->n_filters > 0 &&
        setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_JOIN_FILTERS, &join, sizeof join) < 0) {
        const int e = errno;
        snprintf(s->err, sizeof s->err, "%s: setsockopt(CAN_RAW_JOIN_FILTERS): %s", s->ifname, strerror(e));
        return open_fail(s, e);
    }
    if (setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
        const int e = errno;
        snprintf(s->err, sizeof s->err, "%s: setsockopt(CAN_RAW_ERR_FILTER, 0x%08x): %s",
                 s->ifname, (unsigned)err_mask, strerror(e));
        return open_fail(s, e);
    }
    /* Optional features: their absence is recorded, not fatal. */
    s->fd_frames_visible = set_int_opt(s->fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1) == 0;
    s->kernel_timestamps = set_int_opt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, 1) == 0 ||
                           set_int_opt(s->fd, SOL_SOCKET, SO_TIMESTAMP, 1) == 0;
    (void)set_int_opt(s->fd, SOL_SOCKET, SO_RXQ_OVFL, 1);

    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = s->ifindex;
    if (bind(s->fd, (const struct sockaddr *)&addr, sizeof addr) < 0) {
        const int e = errno;
        snprintf(s->err, sizeof s->err, "%s: bind(AF_CAN, ifindex %d): %s%s", s->ifname,
                 s->ifindex, strerror(e),
                 e == ENODEV ? " (not a CAN interface? valid: type can or vcan, see "
                               "'ip -details link show')"
                             : "");
        return open_fail(s, e);
    }
    s->deliver_error_frames = cfg->deliver_error_frames;
    return 0;
}

void can_sock_adopt_fd(struct can_sock *s, int fd, const char *name, bool deliver_error_frames)
{
    memset(s, 0, sizeof *s);
    s->fd = fd;
    snprintf(s->ifname, sizeof s->ifname, "%s", name != NULL ? name : "");
    s->fd_frames_visible = true;
    s->deliver_error_frames = deliver_error_frames;
}

/* Walk the control messages of one received datagram: timestamp and
 * SO_RXQ_OVFL drop counter. Returns the timestamp in ns, 0 if none. */
static int64_t parse_cmsgs(struct can_sock *s, struct msghdr *mh)
{
    int64_t ts_ns = 0;
    for (struct cmsghdr *c = CMSG_FIRSTHDR(mh); c != NULL; c = CMSG_NXTHDR(mh, c)) {
        if (c->cmsg_level != SOL_SOCKET)
            continue;
        if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(struct timespec))) {
            struct timespec ts;
            memcpy(&ts, CMSG_DATA(c), sizeof ts);
            ts_ns = (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
        } else if (c->cmsg_type == SCM_TIMESTAMP &&
                   c->cmsg_len >= CMSG_LEN(sizeof(struct timeval))) {
            struct timeval tv;
            memcpy(&tv, CMSG_DATA(c), sizeof tv);
            ts_ns = (int64_t)tv.tv_sec * 1000000000LL + (int64_t)tv.tv_usec * 1000LL;
        } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
            uint32_t dropped;
            memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
            /* cumulative count since the socket was opened; uint32 wraps */
            s->stats.rx_kernel_drops += (uint32_t)(dropped - s->rxq_ovfl_last);
            s->rxq_ovfl_last = dropped;
        }
    }
    return ts_ns;
}

int can_sock_recv_batch(struct can_sock *s, struct can_rx_frame *out, size_t max_frames)
{
    if (s == NULL || (out == NULL && max_frames > 0)) {
        errno = EINVAL;
        return -1;
    }
    if (s->fd < 0) {
        snprintf(s->err, sizeof s->err, "%s: can_sock_recv_batch on a closed socket", s->ifname);
        errno = EBADF;
        return -1;
    }
    size_t n = 0;
    size_t budget = max_frames + CAN_SOCK_RX_EXTRA_MAX;
    while (n < max_frames && budget > 0) {
        budget--;
        struct iovec iov = { .iov_base = &s->rx_buf, .iov_len = sizeof s->rx_buf };
        struct msghdr mh;
        memset(&mh, 0, sizeof mh);
        mh.msg_iov = &iov;
        mh.msg_iovlen = 1;
        mh.msg_control = s->rx_ctl.bytes;
        mh.msg_controllen = sizeof s->rx_ctl.bytes;
        const ssize_t r = recvmsg(s->fd, &mh, MSG_DONTWAIT);
        if (r < 0) {
            const int e = errno;
            if (e == EINTR)
                continue;
            if (e == EAGAIN || e == EWOULDBLOCK)
                break;
            snprintf(s->err, sizeof s->err, "%s: recvmsg: %s", s->ifname, strerror(e));
            if (n > 0)
                break;
            errno = e;
            return -1;
        }
        if (r == 0) {
            /* no CAN datagram is empty: the peer of a socketpair has closed */
            snprintf(s->err, sizeof s->err, "%s: recvmsg: peer closed the connection", s->ifname);
            if (n > 0)
                break;
            errno = ENOTCONN;
            return -1;
        }
        int64_t ts_ns = parse_cmsgs(s, &mh);
        if (ts_ns == 0) {
            ts_ns = realtime_ns();
            if (s->kernel_timestamps)
                s->stats.ts_fallback++;
        }
        if ((mh.msg_flags & MSG_TRUNC) != 0) {
            s->stats.bad_size++;
            continue;
        }
        if ((size_t)r == CANFD_MTU) {
            s->stats.fd_rejected++;
            if (s->fd_sink != NULL)
                s->fd_sink(s->fd_sink_ctx, &s->rx_buf, ts_ns);
            continue;
        }
        if ((size_t)r != CAN_MTU) {
            s->stats.bad_size++;
            continue;
        }
        struct can_frame f;
        memcpy(&f, &s->rx_buf, CAN_MTU);
        if (f.len > CAN_MAX_DLEN) {
            s->stats.dlc_rejected++;
            continue;
        }
        if ((f.can_id & CAN_ERR_FLAG) != 0U) {
            (void)can_err_decode(&f, &s->stats.err);
            s->stats.rx_err_frames++;
            if (!s->deliver_error_frames)
                continue;
        } else {
            s->stats.rx_frames++;
        }
        out[n].frame = f;
        out[n].ts_ns = ts_ns;
        n++;
    }
    return (int)n;
}

void can_sock_set_fd_sink(struct can_sock *s, void (*sink)(void *ctx, const struct canfd_frame *f, int64_t ts_ns),
                          void *ctx)
{
    s->fd_sink = sink;
    s->fd_sink_ctx = ctx;
}

int can_sock_send(struct can_sock *s, const struct can_frame *frame)
{
    if (s == NULL || frame == NULL) {
        errno = EINVAL;
        return -1;
    }
    if (frame->len > CAN_MAX_DLEN) {
        s->stats.tx_invalid++;
        snprintf(s->err, sizeof s->err,
                 "%s: send: frame 0x%x has len %u, valid for classic CAN: 0 to %d", s->ifname,
                 (unsigned)frame->can_id, (unsigned)frame->len, CAN_MAX_DLEN);
        errno = EINVAL;
        return -1;
    }
    if (s->fd < 0) {
        snprintf(s->err, sizeof s->err, "%s: can_sock_send on a closed socket", s->ifname);
        errno = EBADF;
        return -1;
    }
    /* MSG_NOSIGNAL: a closed socketpair peer gives EPIPE, not SIGPIPE */
    ssize_t r = send(s->fd, frame, CAN_MTU, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (r < 0 && errno == EINTR)
        r = send(s->fd, frame, CAN_MTU, MSG_DONTWAIT | MSG_NOSIGNAL); /* one retry: bounded */
    if (r == (ssize_t)CAN_MTU) {
        s->stats.tx_frames++;
        return 1;
    }
    if (r < 0) {
        const int e = errno;
        if (e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK) {
            s->stats.tx_busy++;
            return 0;
        }
        if (e == ENETDOWN)
            snprintf(s->err, sizeof s->err, "%s: send: %s (bring it up: ip link set up %s)",
                     s->ifname, strerror(e), s->ifname);
        else
            snprintf(s->err, sizeof s->err, "%s: send: %s", s->ifname, strerror(e));
        errno = e;
        return -1;
    }
    snprintf(s->err, sizeof s->err, "%s: send: short write, %zd of %zu bytes", s->ifname, r,
             (size_t)CAN_MTU);
    errno = EIO;
    return -1;
}

void can_sock_close(struct can_sock *s)
{
    if (s != NULL && s->fd >= 0) {
        (void)close(s->fd);
        s->fd = -1;
    }
}

/* ------------------------------------------------------------------------- */

const char *can_link_state_name(int state)
{
    switch (state) {
    case CAN_STATE_ERROR_ACTIVE: return "error-active";
    case CAN_STATE_ERROR_WARNING: return "error-warning";
    case CAN_STATE_ERROR_PASSIVE: return "error-passive";
    case CAN_STATE_BUS_OFF: return "bus-off";
    case CAN_STATE_STOPPED: return "stopped";
    case CAN_STATE_SLEEPING: return "sleeping";
    default: return "invalid";
    }
}

int can_link_query(const char *ifname, struct can_link_info *info)
{
    if (info == NULL) {
        errno = EINVAL;
        return -1;
    }
    memset(info, 0, sizeof *info);
    if (ifname == NULL || ifname[0] == '\0' || strlen(ifname) >= CAN_IFNAME_MAX) {
        snprintf(info->description, sizeof info->description,
                 "can_link_query: interface name '%.64s' is not valid (1 to %d characters)",
                 ifname != NULL ? ifname : "(null)", CAN_IFNAME_MAX - 1);
        errno = EINVAL;
        return -1;
    }
    snprintf(info->ifname, sizeof info->ifname, "%s", ifname);
    if (if_nametoindex(ifname) == 0) {
        snprintf(info->description, sizeof info->description,
                 "%s: no such network interface (if_nametoindex)", ifname);
        errno = ENODEV;
        return -1;
    }
    int state = -1;
    if (can_get_state(ifname, &state) != 0) {
        snprintf(info->description, sizeof info->description,
                 "%s: no CAN controller (virtual interface): state and bit rate not available",
                 ifname);
        return 0;
    }
    info->has_controller = true;
    info->state_known = true;
    info->state = state;
    struct can_bittiming bt;
    memset(&bt, 0, sizeof bt);
    if (can_get_bittiming(ifname, &bt) == 0 && bt.bitrate > 0) {
        info->bitrate_known = true;
        info->bitrate_bps = bt.bitrate;
        info->sample_point_permille = bt.sample_point;
        snprintf(info->description, sizeof info->description,
                 "%s: %s, %u bit/s, sample point %u.%u %%", ifname, can_link_state_name(state),
                 (unsigned)bt.bitrate, (unsigned)bt.sample_point / 10U,
                 (unsigned)bt.sample_point % 10U);
    } else {
        snprintf(info->description, sizeof info->description,
                 "%s: %s, bit rate not available (not configured? e.g. ip link set %s type can "
                 "bitrate 250000)",
                 ifname, can_link_state_name(state), ifname);
    }
    return 0;
}

int can_link_restart_if_bus_off(const char *ifname, struct can_link_info *info)
{
    struct can_link_info local;
    memset(&local, 0, sizeof local);
    struct can_link_info *li = info != NULL ? info : &local;
    if (can_link_query(ifname, li) != 0)
        return -1;
    if (!li->has_controller || li->state != CAN_STATE_BUS_OFF)
        return 0;
    errno = 0;
    if (can_do_restart(ifname) != 0) {
        const int e = errno != 0 ? errno : EIO;
        snprintf(li->description, sizeof li->description,
                 "%s: bus-off, can_do_restart failed (%s): it needs CAP_NET_ADMIN, and the kernel "
                 "refuses a manual restart while restart-ms is set (see ip -details link show %s)",
                 ifname, strerror(e), ifname);
        errno = e;
        return -1;
    }
    return 1;
}
