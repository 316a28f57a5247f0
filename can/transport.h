/* transport.h: how the real-time loop moves CAN frames, whatever carries them.
 *
 * The loop of rt/ talks to a `struct can_transport` only:
 *   - in production, can_transport_socketcan(): a raw CAN socket (socketcan.h);
 *   - in unit and integration tests, can_transport_pair(): two connected ends
 *     of socketpair(AF_UNIX, SOCK_SEQPACKET), one struct can_frame per
 *     datagram; the test plays the ECU / bench on the other end.
 * Both run the same receive and send code (can_sock_recv_batch / can_sock_send
 * in socketcan.c), so they have the same semantics:
 *   - recv_batch never blocks: nothing pending -> 0 frames;
 *   - send never blocks: full buffer -> returns 0, counted in tx_busy, retry
 *     next cycle;
 *   - a CANFD_MTU datagram is rejected and counted in fd_rejected, a frame
 *     with len > 8 in dlc_rejected, any other size in bad_size;
 *   - error frames (CAN_ERR_FLAG) are decoded into stats->err.
 * Differences of the pair: no kernel filters (every frame is delivered, error
 * frames included: there is no CAN_RAW_ERR_FILTER), and timestamps come from
 * clock_gettime(CLOCK_REALTIME) at receive instead of SO_TIMESTAMPNS.
 *
 * One cycle of the loop, typically:
 *
 *     struct can_rx_frame rx[32];
 *     int n = can_transport_recv_batch(t, rx, 32);     // 0..32, or -1
 *     if (n < 0) report(can_transport_error(t));
 *     ... decode rx[0..n-1], step the model, encode ...
 *     if (can_transport_send(t, &frame) == 0) retry_next_cycle(&frame);
 *     if (can_transport_stats(t)->err.state == CAN_BUS_STATE_BUS_OFF)
 *         wake_supervisor();  // which may call can_link_restart_if_bus_off(
 *                             //     t->sock.ifname, &info) outside the cycle
 *
 * Memory: a struct can_transport is caller-owned (static or stack); nothing is
 * allocated, ever. recv_batch and send keep the real-time contract of
 * socketcan.h (no heap, no blocking). Not thread-safe: one thread per
 * transport (the two ends of a pair may be used by two threads).
 */
#ifndef AIRBRAKE_CAN_TRANSPORT_H
#define AIRBRAKE_CAN_TRANSPORT_H

#include "socketcan.h"

struct can_transport;

/* The vtable. Other transports (e.g. a log replayer) may provide their own. */
struct can_transport_ops {
    /* As can_sock_recv_batch(): frames stored in out[], 0 if none, -1 + errno. */
    int (*recv_batch)(struct can_transport *t, struct can_rx_frame *out, size_t max_frames);
    /* As can_sock_send(): 1 sent, 0 busy (retry next cycle), -1 + errno. */
    int (*send)(struct can_transport *t, const struct can_frame *frame);
    /* Release the transport (idempotent). Stats stay readable. */
    void (*close)(struct can_transport *t);
};

struct can_transport {
    const struct can_transport_ops *ops; /* NULL until constructed */
    const char *kind;                    /* "socketcan" or "pair" */
    struct can_sock sock;                /* backing socket of both built-in kinds */
    void *impl;                          /* for transports defined elsewhere */
};

/* Open a SocketCAN transport (can_sock_open() with cfg). Returns 0, or -1 with
 * errno set and t->sock.err describing the failure (t->ops stays NULL). */
int can_transport_socketcan(struct can_transport *t, const struct can_sock_config *cfg);

/* Make a connected pair: `loop_end` for the code under test, `bench_end` for
 * the test playing the other side. Frames sent on one end are received on
 * the other. sndbuf_bytes > 0 sets SO_SNDBUF on both ends (a small buffer lets
 * a test reach "full" quickly; the kernel doubles the value and enforces a
 * minimum); 0 keeps the default. deliver_error_frames as in can_sock_config.
 * Returns 0, or -1 with errno set and loop_end->sock.err filled. */
int can_transport_pair(struct can_transport *loop_end, struct can_transport *bench_end,
                       int sndbuf_bytes, bool deliver_error_frames);

/* Dispatch helpers: the calls the loop makes. `t` must have been constructed
 * successfully (t->ops != NULL); only can_transport_close accepts any t. */
static inline int can_transport_recv_batch(struct can_transport *t, struct can_rx_frame *out,
                                           size_t max_frames)
{
    return t->ops->recv_batch(t, out, max_frames);
}

static inline int can_transport_send(struct can_transport *t, const struct can_frame *frame)
{
    return t->ops->send(t, frame);
}

static inline void can_transport_close(struct can_transport *t)
{
    if (t->ops != NULL)
        t->ops->close(t);
}

/* Counters of the transport (see struct can_io_stats); never NULL. */
static inline const struct can_io_stats *can_transport_stats(const struct can_transport *t)
{
    return &t->sock.stats;
}

/* Last error message ("" if none); never NULL. */
static inline const char *can_transport_error(const struct can_transport *t)
{
    return t->sock.err;
}

#endif
