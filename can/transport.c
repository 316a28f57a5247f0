/* transport.c: SocketCAN and socketpair transports. Contracts in transport.h. */
#define _GNU_SOURCE /* SOCK_NONBLOCK, SOCK_CLOEXEC */
#include "transport.h"
#include "socketcan_internal.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

static int sock_recv_batch(struct can_transport *t, struct can_rx_frame *out, size_t max_frames)
{
    return can_sock_recv_batch(&t->sock, out, max_frames);
}

static int sock_send(struct can_transport *t, const struct can_frame *frame)
{
    return can_sock_send(&t->sock, frame);
}

static void sock_close(struct can_transport *t)
{
    can_sock_close(&t->sock);
}

static const struct can_transport_ops sock_ops = {
    .recv_batch = sock_recv_batch,
    .send = sock_send,
    .close = sock_close,
};

int can_transport_socketcan(struct can_transport *t, const struct can_sock_config *cfg)
{
    if (t == NULL) {
        errno = EINVAL;
        return -1;
    }
    memset(t, 0, sizeof *t);
    if (can_sock_open(&t->sock, cfg) != 0)
        return -1;
    t->ops = &sock_ops;
    t->kind = "socketcan";
    return 0;
}

int can_transport_pair(struct can_transport *loop_end, struct can_transport *bench_end,
                       int sndbuf_bytes, bool deliver_error_frames)
{
    if (loop_end == NULL || bench_end == NULL || loop_end == bench_end || sndbuf_bytes < 0) {
        errno = EINVAL;
        return -1;
    }
    memset(loop_end, 0, sizeof *loop_end);
    memset(bench_end, 0, sizeof *bench_end);
    loop_end->sock.fd = -1;
    bench_end->sock.fd = -1;
    int fds[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) != 0) {
        const int e = errno;
        snprintf(loop_end->sock.err, sizeof loop_end->sock.err,
                 "can_transport_pair: socketpair(AF_UNIX, SOCK_SEQPACKET): %s", strerror(e));
        errno = e;
        return -1;
    }
    if (sndbuf_bytes > 0) {
        for (int i = 0; i < 2; i++) {
            if (setsockopt(fds[i], SOL_SOCKET, SO_SNDBUF, &sndbuf_bytes, sizeof sndbuf_bytes) != 0) {
                const int e = errno;
                snprintf(loop_end->sock.err, sizeof loop_end->sock.err,
                         "can_transport_pair: setsockopt(SO_SNDBUF, %d): %s", sndbuf_bytes,
                         strerror(e));
                (void)close(fds[0]);
                (void)close(fds[1]);
                errno = e;
                return -1;
            }
        }
    }
    can_sock_adopt_fd(&loop_end->sock, fds[0], "pair-loop", deliver_error_frames);
    can_sock_adopt_fd(&bench_end->sock, fds[1], "pair-bench", deliver_error_frames);
    loop_end->ops = &sock_ops;
    bench_end->ops = &sock_ops;
    loop_end->kind = "pair";
    bench_end->kind = "pair";
    return 0;
}
