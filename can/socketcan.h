/* socketcan.h: raw SocketCAN sockets, error-frame decoding, CAN link state.
 *
 * The can/ layer moves classic CAN frames. It knows nothing of the physics or
 * of DBC signals. This header is the manual; read it top to bottom.
 *
 * Real-time contract (the 1 kHz loop of rt/ calls these):
 *   - can_sock_recv_batch() and can_sock_send() never block (the socket is
 *     opened O_NONBLOCK and every call passes MSG_DONTWAIT), never allocate
 *     heap memory, take no locks and do no formatted output on their normal
 *     paths. On an unexpected error they write one message into
 *     `struct can_sock.err` with snprintf (no heap).
 *   - can_sock_open(), can_sock_close(), can_link_query() and
 *     can_link_restart_if_bus_off() are set-up / supervision calls: they make
 *     several syscalls (netlink for can_link_*), so call them outside the
 *     cycle or from a supervisor thread, never between two time-critical
 *     deadlines.
 *
 * Errors: functions that can fail return -1 and set errno, and write a
 * one-line message that names the interface, the syscall and what would be
 * valid, e.g.
 *   "can0: bind: No such device (interface vanished after SIOCGIFINDEX?)".
 *
 * Time: every timestamp is `int64_t ..._ts_ns`, nanoseconds since the Unix
 * epoch on CLOCK_REALTIME, the clock the kernel uses for SO_TIMESTAMPNS.
 *
 * Memory: a `struct can_sock` is caller-owned storage (static or stack); it
 * holds the receive scratch buffers, so nothing is allocated after open.
 */
#ifndef AIRBRAKE_CAN_SOCKETCAN_H
#define AIRBRAKE_CAN_SOCKETCAN_H

#include <linux/can.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Interface names: at most CAN_IFNAME_MAX - 1 characters (the kernel's
 * IFNAMSIZ is 16, the terminating NUL included). */
#define CAN_IFNAME_MAX 16
/* Size of every human-readable message buffer in this header. */
#define CAN_ERRMSG_MAX 256
/* The kernel refuses more than this many CAN_RAW_FILTER entries
 * (CAN_RAW_FILTER_MAX in <linux/can/raw.h>). */
#define CAN_SOCK_FILTERS_MAX 512
/* can_sock_recv_batch() reads at most max_frames + CAN_SOCK_RX_EXTRA_MAX
 * datagrams per call, so a flood of error frames or rejected FD frames cannot
 * keep the loop inside one call. */
#define CAN_SOCK_RX_EXTRA_MAX 32

/* ---------------------------------------------------------------------------
 * Error frames (CAN_ERR_FLAG set in can_id), as the kernel's CAN drivers
 * report them (<linux/can/error.h>):
 *
 *   can_id  = CAN_ERR_FLAG | class bits (CAN_ERR_TX_TIMEOUT, _LOSTARB, _CRTL,
 *             _PROT, _TRX, _ACK, _BUSOFF, _BUSERROR, _RESTARTED, _CNT)
 *   len     = CAN_ERR_DLC (8)
 *   data[0] = bit number where arbitration was lost     (with _LOSTARB)
 *   data[1] = controller status bits CAN_ERR_CRTL_*     (with _CRTL)
 *   data[2] = protocol error type CAN_ERR_PROT_*        (with _PROT)
 *   data[3] = protocol error location CAN_ERR_PROT_LOC_*(with _PROT)
 *   data[4] = transceiver status CAN_ERR_TRX_*          (with _TRX)
 *   data[5] = reserved
 *   data[6] = TX error counter, data[7] = RX error counter (with _CNT)
 * ------------------------------------------------------------------------- */

/* Bus state as last reported by error frames. */
enum can_bus_state {
    CAN_BUS_STATE_UNKNOWN = 0, /* no state-bearing error frame seen yet */
    CAN_BUS_STATE_ACTIVE,      /* error active (after CAN_ERR_CRTL_ACTIVE or _RESTARTED) */
    CAN_BUS_STATE_WARNING,     /* an error counter reached 96 (CAN_ERR_CRTL_*_WARNING) */
    CAN_BUS_STATE_PASSIVE,     /* an error counter exceeded 127 (CAN_ERR_CRTL_*_PASSIVE) */
    CAN_BUS_STATE_BUS_OFF      /* TX error counter reached 256 (CAN_ERR_BUSOFF) */
};

/* Counters of decoded error frames. Each counter counts frames that carry
 * the condition, so one frame can raise several counters. Zero-initialise. */
struct can_err_counters {
    uint64_t frames;           /* error frames decoded */
    uint64_t tx_timeout;       /* CAN_ERR_TX_TIMEOUT */
    uint64_t lost_arbitration; /* CAN_ERR_LOSTARB */
    uint64_t controller;       /* CAN_ERR_CRTL, any data[1] */
    uint64_t rx_overflow;      /* data[1] CAN_ERR_CRTL_RX_OVERFLOW */
    uint64_t tx_overflow;      /* data[1] CAN_ERR_CRTL_TX_OVERFLOW */
    uint64_t error_warning;    /* data[1] CAN_ERR_CRTL_RX_WARNING or _TX_WARNING */
    uint64_t error_passive;    /* data[1] CAN_ERR_CRTL_RX_PASSIVE or _TX_PASSIVE */
    uint64_t back_to_active;   /* data[1] CAN_ERR_CRTL_ACTIVE */
    uint64_t protocol;         /* CAN_ERR_PROT */
    uint64_t transceiver;      /* CAN_ERR_TRX */
    uint64_t ack;              /* CAN_ERR_ACK: nobody acknowledged our frame */
    uint64_t bus_off;          /* CAN_ERR_BUSOFF */
    uint64_t bus_error;        /* CAN_ERR_BUSERROR */
    uint64_t restarted;        /* CAN_ERR_RESTARTED: controller restarted */
    uint64_t malformed;        /* CAN_ERR_FLAG set but len < CAN_ERR_DLC: data bytes ignored */
    /* Last values seen, valid once the matching class has been seen. */
    uint8_t last_lostarb_bit;  /* data[0] */
    uint8_t last_prot_type;    /* data[2] */
    uint8_t last_prot_location;/* data[3] */
    uint8_t last_trx_status;   /* data[4] */
    bool counters_valid;       /* set once a CAN_ERR_CNT frame was seen */
    uint8_t tx_error_count;    /* data[6] of the last CAN_ERR_CNT frame */
    uint8_t rx_error_count;    /* data[7] of the last CAN_ERR_CNT frame */
    enum can_bus_state state;  /* last state an error frame reported */
};

/* Decode one error frame into counters (pure function: no syscalls, no
 * globals). Returns 0 when `frame` is an error frame (CAN_ERR_FLAG set in
 * can_id) and the counters were updated; -1 with errno = EINVAL when an
 * argument is NULL or the frame is not an error frame (counters untouched).
 * A frame shorter than CAN_ERR_DLC still counts its can_id classes, but its
 * data bytes are ignored and `malformed` is incremented.
 * State: BUS_OFF beats PASSIVE beats WARNING; _RESTARTED or
 * CAN_ERR_CRTL_ACTIVE alone mean ACTIVE. */
int can_err_decode(const struct can_frame *frame, struct can_err_counters *c);

/* Name of a bus state ("unknown", "error-active", "error-warning",
 * "error-passive", "bus-off"); never NULL. */
const char *can_bus_state_name(enum can_bus_state state);

/* Kinds of error frame can_err_frame_build() makes (tools/canerr_inject.c). */
enum can_err_kind {
    CAN_ERRK_BUSOFF = 0,  /* "bus-off":     CAN_ERR_BUSOFF */
    CAN_ERRK_PASSIVE,     /* "passive":     CAN_ERR_CRTL, RX+TX passive, counters 128/128 */
    CAN_ERRK_WARNING,     /* "warning":     CAN_ERR_CRTL, RX+TX warning, counters 96/96 */
    CAN_ERRK_ACTIVE,      /* "active":      CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE, counters 0/0 */
    CAN_ERRK_RESTARTED,   /* "restarted":   CAN_ERR_RESTARTED */
    CAN_ERRK_LOSTARB,     /* "lostarb":     CAN_ERR_LOSTARB, data[0] = arg (bit number) */
    CAN_ERRK_PROT,        /* "prot":        CAN_ERR_PROT, stuff error in the data field */
    CAN_ERRK_TRX,         /* "trx":         CAN_ERR_TRX, CANH no wire */
    CAN_ERRK_ACK,         /* "ack":         CAN_ERR_ACK */
    CAN_ERRK_TX_TIMEOUT,  /* "tx-timeout":  CAN_ERR_TX_TIMEOUT */
    CAN_ERRK_RX_OVERFLOW, /* "rx-overflow": CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW */
    CAN_ERRK_COUNT
};

/* Name of an error-frame kind (as above), or NULL when out of range. */
const char *can_err_kind_name(enum can_err_kind kind);

/* Parse a kind name as listed above. Returns 0 and stores the kind, or -1
 * with errno = EINVAL when `name` is not one of them. */
int can_err_kind_parse(const char *name, enum can_err_kind *kind);

/* Build the error frame of `kind` into *out (pure function). `arg` is only
 * used by CAN_ERRK_LOSTARB (bit number, 0 = unspecified). The frame always has
 * len = CAN_ERR_DLC. PASSIVE, WARNING and ACTIVE also set CAN_ERR_CNT with the
 * counter values listed, as drivers do. Returns 0, or -1 with errno = EINVAL
 * when kind is out of range or out is NULL. */
int can_err_frame_build(enum can_err_kind kind, uint8_t arg, struct can_frame *out);

/* ---------------------------------------------------------------------------
 * Raw CAN sockets
 * ------------------------------------------------------------------------- */

/* Counters kept by a socket (and by every can_transport). Zeroed at open;
 * only ever incremented by this layer. */
struct can_io_stats {
    uint64_t rx_frames;      /* classic data/RTR frames handed to the caller */
    uint64_t rx_err_frames;  /* error frames decoded into `err` */
    uint64_t fd_rejected;    /* CAN FD frames (CANFD_MTU datagrams) dropped */
    uint64_t dlc_rejected;   /* classic frames with len > 8 dropped */
    uint64_t bad_size;       /* datagrams neither CAN_MTU nor CANFD_MTU (or truncated) */
    uint64_t rx_kernel_drops;/* frames the kernel dropped because our receive queue
                                was full (SO_RXQ_OVFL; 0 if unsupported) */
    uint64_t ts_fallback;    /* frames that should have carried a kernel timestamp
                                but did not: stamped with
                                clock_gettime(CLOCK_REALTIME) at receive */
    uint64_t tx_frames;      /* frames the kernel accepted */
    uint64_t tx_busy;        /* sends refused with ENOBUFS/EAGAIN: retry next cycle */
    uint64_t tx_invalid;     /* sends refused before the syscall (len > 8) */
    struct can_err_counters err; /* decoded error frames */
};

/* One received classic frame. */
struct can_rx_frame {
    struct can_frame frame; /* can_id with CAN_EFF_FLAG / CAN_RTR_FLAG as on the wire */
    int64_t ts_ns;          /* receive time, CLOCK_REALTIME, ns since the epoch */
};

/* Open-time options. Zero-initialise and set what you need. */
struct can_sock_config {
    const char *ifname;               /* e.g. "can0", "vcan0" (required) */
    const struct can_filter *filters; /* kernel acceptance filters, copied at open.
                                         A frame passes when
                                         (rx_id & can_mask) == (can_id & can_mask);
                                         CAN_INV_FILTER in can_id inverts one entry. */
    size_t n_filters;                 /* 0: keep the kernel default (receive all);
                                         at most CAN_SOCK_FILTERS_MAX */
    can_err_mask_t err_mask;          /* CAN_RAW_ERR_FILTER: error classes to
                                         receive; 0 none, CAN_ERR_MASK all.
                                         stats.err only counts what passes:
                                         with 0 it stays zero. */
    bool deliver_error_frames;        /* also hand error frames to the caller
                                         (after decoding them); default: decode only */
    bool join_filters;                /* CAN_RAW_JOIN_FILTERS: a frame passes only
                                         when it matches every filter (with
                                         CAN_INV_FILTER entries: "none of these
                                         IDs"); default: any one filter */
};

/* A raw CAN socket. Caller-owned; all fields are readable, none writable. */
struct can_sock {
    int fd;                          /* -1 when closed */
    char ifname[CAN_IFNAME_MAX];
    int ifindex;                     /* 0 for a can_transport_pair end */
    bool fd_frames_visible;          /* CAN_RAW_FD_FRAMES was accepted: FD frames
                                        reach us and are counted in fd_rejected */
    bool kernel_timestamps;          /* SO_TIMESTAMPNS accepted */
    bool deliver_error_frames;
    uint32_t rxq_ovfl_last;          /* last cumulative SO_RXQ_OVFL value */
    /* Called (inside recv_batch, so it must not block) with every CAN FD
     * frame before it is rejected: e.g. a recorder. Set with
     * can_sock_set_fd_sink; NULL none. */
    void (*fd_sink)(void *ctx, const struct canfd_frame *f, int64_t ts_ns);
    void *fd_sink_ctx;
    struct can_io_stats stats;
    char err[CAN_ERRMSG_MAX];        /* last error message, "" if none */
    /* Receive scratch: room for one CAN FD frame, so an FD frame is seen
     * whole and rejected instead of truncated, plus the control messages. */
    struct canfd_frame rx_buf;
    union {
        uint64_t align;
        unsigned char bytes[128];
    } rx_ctl;
};

/* Open a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW), non-blocking, bound to
 * cfg->ifname, with cfg's filters and error mask; enable CAN_RAW_FD_FRAMES
 * (so FD frames can be recognised and rejected; refused on old kernels, then
 * fd_frames_visible = false), SO_TIMESTAMPNS and SO_RXQ_OVFL.
 * Kernel defaults are kept for loopback: frames sent on this socket are not
 * received back on it (CAN_RAW_RECV_OWN_MSGS off), other sockets of the host
 * on the same interface do see them (CAN_RAW_LOOPBACK on).
 * *s must not be open (it is overwritten: close it first).
 * Returns 0, or -1 with errno set and s->err describing the failure; on
 * failure s->fd is -1 and nothing is left open. Notable errnos:
 *   EAFNOSUPPORT  the kernel has no CAN (message says how to get vcan)
 *   ENODEV        no interface of that name (SIOCGIFINDEX)
 *   EINVAL        bad config: NULL/empty/too long ifname, too many filters */
int can_sock_open(struct can_sock *s, const struct can_sock_config *cfg);

/* Receive every pending classic frame, up to max_frames, without blocking
 * (one non-blocking recvmsg per datagram; timestamps from the
 * SCM_TIMESTAMPNS / SCM_TIMESTAMP control message).
 * Error frames update s->stats.err (and are also stored in out[] when
 * deliver_error_frames was set); FD frames, len > 8 frames and odd-sized
 * datagrams are dropped and counted. At most max_frames +
 * CAN_SOCK_RX_EXTRA_MAX datagrams are read per call.
 * Returns the number of frames stored in out[0..] (0 when nothing is pending),
 * or -1 with errno set and s->err filled on a socket error (e.g. ENETDOWN;
 * ENOTCONN when the peer of a can_transport_pair end has closed).
 * When an error occurs after some frames were stored, their count is
 * returned instead (no frame is lost); a lasting error recurs and is reported
 * by the next call. */
int can_sock_recv_batch(struct can_sock *s, struct can_rx_frame *out, size_t max_frames);

/* Hand every received CAN FD frame (still counted in fd_rejected, never
 * delivered) to sink(ctx, frame, receive time); sink NULL: none. */
void can_sock_set_fd_sink(struct can_sock *s, void (*sink)(void *ctx, const struct canfd_frame *f, int64_t ts_ns),
                          void *ctx);

/* Queue one classic frame for transmission, without blocking.
 * Returns 1 when the kernel accepted it, 0 when it did not because the queue
 * is full (ENOBUFS: the device TX queue, EAGAIN: the socket send buffer);
 * that is counted in tx_busy and the caller retries next cycle. Returns -1
 * with errno set and s->err filled otherwise: EINVAL (frame->len > 8, counted
 * in tx_invalid, or NULL arguments), ENETDOWN (interface down), EPIPE (peer
 * of a can_transport_pair end closed; never SIGPIPE), ... */
int can_sock_send(struct can_sock *s, const struct can_frame *frame);

/* Close the socket (idempotent; s->fd becomes -1). Counters stay readable. */
void can_sock_close(struct can_sock *s);

/* ---------------------------------------------------------------------------
 * CAN link state and bit rate (libsocketcan, netlink). Not for the cycle.
 * ------------------------------------------------------------------------- */

struct can_link_info {
    char ifname[CAN_IFNAME_MAX];
    bool has_controller;    /* libsocketcan found CAN controller data; false on
                               vcan and other interfaces without a controller */
    bool state_known;
    int state;              /* enum can_state from <linux/can/netlink.h>
                               (CAN_STATE_ERROR_ACTIVE ... CAN_STATE_SLEEPING) */
    bool bitrate_known;
    uint32_t bitrate_bps;   /* nominal bit rate, bit/s */
    uint32_t sample_point_permille; /* sample point, 0.1 % units (875 = 87.5 %) */
    char description[CAN_ERRMSG_MAX]; /* human-readable summary or error, e.g.
        "can0: error-active, 250000 bit/s, sample point 87.5 %" or
        "vcan0: no CAN controller (virtual interface): state and bit rate not available" */
};

/* Name of an enum can_state value ("error-active", "error-warning",
 * "error-passive", "bus-off", "stopped", "sleeping"), or "invalid". */
const char *can_link_state_name(int state);

/* Find out what is known about interface `ifname`. Returns 0 when the
 * interface exists, including when it has no CAN controller (vcan): that is
 * a normal answer with has_controller = false, not an error. Returns -1 with
 * errno = ENODEV (no such interface) or EINVAL (bad name, NULL info), with
 * info->description saying so.
 * Note: on vcan, libsocketcan itself prints "no link data found" to stderr
 * (its own fprintf, not ours); the answer is still as described above. */
int can_link_query(const char *ifname, struct can_link_info *info);

/* Query the link and, if it is a real controller in BUS-OFF, restart it with
 * can_do_restart() (needs CAP_NET_ADMIN; the kernel refuses with EBUSY when
 * automatic restart-ms is configured). *info (optional, may be NULL) gets the
 * state before the restart. Returns 1 when a restart was requested, 0 when
 * none was needed (not bus-off, or no controller), -1 with errno set when the
 * query or the restart failed (info->description, if given, says which). */
int can_link_restart_if_bus_off(const char *ifname, struct can_link_info *info);

#endif
