/* socketcan_internal.h: what can/transport.c needs from can/socketcan.c.
 * Not part of the public API. */
#ifndef AIRBRAKE_CAN_SOCKETCAN_INTERNAL_H
#define AIRBRAKE_CAN_SOCKETCAN_INTERNAL_H

#include "socketcan.h"

/* Make *s a can_sock over an already-open, non-blocking datagram socket `fd`
 * that carries one struct can_frame (or canfd_frame) per datagram, e.g. one
 * end of socketpair(AF_UNIX, SOCK_SEQPACKET). `name` (truncated to
 * CAN_IFNAME_MAX - 1 chars) names it in messages. No kernel timestamps are
 * expected: frames are stamped with clock_gettime(CLOCK_REALTIME) at receive
 * and not counted in ts_fallback. Error frames are decoded (no kernel error
 * filter applies) and delivered per deliver_error_frames. */
void can_sock_adopt_fd(struct can_sock *s, int fd, const char *name, bool deliver_error_frames);

#endif
