/* cmd_pedal.h — pedal frames from a --pedal profile (airbrake pedal, drive).
 *
 * One grammar (response.h ab_pedal_parse: standard, step:, ramp:, repeat:,
 * csv:) for the offline model and for the bench: the profile is sampled at
 * t = k * period (k = 0, 1, ...) and encoded through the DBC and map into the
 * message that the map's first binding of pedal_travel_pct (or of
 * pedal_force_n, for a force profile) names. The message's other signals are
 * 0, except a signal whose name ends in "Counter" (rolling raw value k mod
 * 2^length) and one ending in "Checksum" (dbc_checksum_sum8 over the other
 * bytes) — the rules the HIL node checks (rt/rt_node.c).
 */
#ifndef AIRBRAKE_TOOLS_CMD_PEDAL_H
#define AIRBRAKE_TOOLS_CMD_PEDAL_H

#include <linux/can.h>
#include <stdint.h>

#include "dbc.h"
#include "dbc_map.h"
#include "response.h"
#include "transport.h"

typedef struct pedal_gen {
    const ab_pedal *pd;
    const dbc_message *msg;
    long value_sig;     /* the signal the profile drives */
    double si_per_unit; /* of that binding: dbc value = si / si_per_unit */
    double si_scale;    /* profile value -> SI: 100 (travel 0..1 -> %) or 1 (force N) */
    long counter_sig;   /* -1 if none */
    long checksum_sig;  /* -1 if none */
    uint32_t period_us;
    canid_t can_id; /* with CAN_EFF_FLAG for 29-bit messages */
} pedal_gen;

/* Binds the profile to the map's pedal message. period_us 0: the message's
 * GenMsgCycleTime (10 ms when it has none). 0, or -1 with err filled. */
int pedal_gen_init(pedal_gen *g, const ab_pedal *pd, const dbc_db *db, const dbc_map *map, uint32_t period_us,
                   char *err, size_t errlen);

/* Frame k (time k * period after the start). No allocation, bounded time:
 * the real-time sender calls it every period. 0, or -1 if the message
 * cannot be encoded (too long for a classic frame). */
int pedal_gen_frame(const pedal_gen *g, uint64_t k, struct can_frame *out);

/* The real-time sender: frames 0..n_frames-1, frame k sent when the clock
 * reaches start_ns + k * period. `wait_until(ctx, deadline_ns)` sleeps until
 * then (clock_nanosleep TIMER_ABSTIME in `drive`; a test passes its own).
 * A frame the transport does not take (queue full) is counted in *busy and
 * not retried: the next period has the next value. No allocation, no system
 * call but the transport's send and wait_until. Returns the number of frames
 * sent, or -1 on a transport error. */
typedef void (*pedal_wait_fn)(void *ctx, int64_t deadline_ns);
long pedal_drive(struct can_transport *t, const pedal_gen *g, uint64_t n_frames, int64_t start_ns,
                 pedal_wait_fn wait_until, void *ctx, unsigned long *busy);

/* The loop of both: frame k of 0..n_frames-1 is made and handed to
 * put(put_ctx, k, frame) — after wait_until(wait_ctx, start_ns + k * period)
 * when wait_until is not NULL. put returns 1 (taken), 0 (not taken) or -1
 * (error: the loop stops). Returns the frames taken, or -1 (put's error, or
 * a frame that cannot be encoded). No allocation of its own: pedal_drive is
 * this loop with a put that sends on the transport; `airbrake pedal` puts
 * into a log. */
typedef int (*pedal_put_fn)(void *ctx, uint64_t k, const struct can_frame *f);
long pedal_frames(const pedal_gen *g, uint64_t n_frames, int64_t start_ns, pedal_wait_fn wait_until, void *wait_ctx,
                  pedal_put_fn put, void *put_ctx);

#endif
