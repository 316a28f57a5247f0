/* abs_ref.h — a reference ABS controller: a TEST CLIENT of the vehicle layer
 * (model/dynamics.h), not part of the node.  It sees only what an ABS ECU
 * sees, the four wheel speeds sampled every dt_s (1 ms offline, the wheel-speed
 * message's period on the bus), and drives each wheel's modulator solenoids
 * (AB_MOD_HOLD, AB_MOD_EXHAUST).  A threshold controller of the classic kind
 * (wheel deceleration and slip thresholds, pressure held and rebuilt in pulses;
 * e.g. Bosch, Automotive Handbook, "Antilock braking system", control cycle on
 * a slippery road), with its own numbers:
 *   v_ref  = max(fastest wheel, v_ref - decel dt), decel = decel_max until a
 *            wheel has been dumped, then 1.15 x the deceleration measured between
 *            two wheels that caught up with the truck (RECOVER -> REAPPLY after
 *            spinning up, >= 0.15 s apart) + decel_margin_ref, within
 *            [decel_min, decel_max]; decel_ctrl (4 m/s^2) until the first one
 *   a_w    = the wheel's acceleration, difference of two samples
 *   a_ref  = the reference's own deceleration, low-passed (50 ms)
 *   slip   = 1 - v_wheel / v_ref
 *   ahead  = slip + lookahead d slip/dt, d slip/dt = -(a_w + a_ref (1 - slip)) / v_ref: the
 *            slip one loop latency ahead
 *   unstable: a_w < -(a_ref + decel_margin)
 * per wheel, phases:
 *   APPLY    both off (the driver's pressure)  -> DUMP when max(slip, ahead) > dump_slip,
 *                                               -> HOLD when unstable
 *   HOLD     hold                              -> DUMP as APPLY, or (a wheel that was dumped) when,
 *                                                 held > hold_settle_s, a_w stays unstable and falls
 *                                                 for > hold_unstable_s (past the tyre's peak,
 *                                                 whatever pressure step brought it there);
 *                                               -> REAPPLY (APPLY before the
 *                                                 first dump) when slip < apply_slip
 *   DUMP     hold + exhaust                    -> RECOVER when a_w > 0 (the wheel stopped
 *                                                 decelerating), or not unstable and slip < apply_slip
 *   RECOVER  hold (the wheel spins up)          -> DUMP when slip > dump_slip and a_w < 0;
 *                                               -> REAPPLY when a_w < recover_accel after it passed
 *                                                 2 recover_accel, or a_w < recover_accel and
 *                                                 slip < apply_slip
 *   REAPPLY  pulses: the first refill_frac x    -> DUMP when max(slip, ahead) > dump_slip,
 *            the dump's time (>= pulse_s), then -> HOLD when unstable (a pulse's pressure step
 *            pulse_s each pulse_period_s          decelerates a stable wheel for a moment)
 * Below off_speed the controller lets the brakes apply (as ABS does).
 * Re-apply pulses are timed by the ECU's own clock, not by the samples (a real
 * ECU pulses its valves for a few ms): a pulse starts at a sample and ends
 * pulse_s later, between samples (abs_ref_timer; a caller without a clock
 * ends it at the first sample pulse_s or more after its start: whole samples).
 * pulse_s = 16 ms is the shortest the modulator passes: a command that
 * reverts within its 15 ms switching delay is lost, a longer one reaches the
 * valve whole (dynamics.h, test_solenoid_pulse), and the node takes commands
 * at its 1 ms ticks.  Sample-timed, the shortest was 20 ms (two 10 ms samples).
 */
#ifndef AIRBRAKE_TOOLS_ABS_REF_H
#define AIRBRAKE_TOOLS_ABS_REF_H

#include "dynamics.h"

enum { ABS_REF_APPLY, ABS_REF_HOLD, ABS_REF_DUMP, ABS_REF_RECOVER, ABS_REF_REAPPLY };

typedef struct abs_ref {
    double dump_slip, apply_slip, decel_max_m_s2, decel_ctrl_m_s2, off_speed_m_s;
    double decel_margin_m_s2;  /* a wheel decelerating this much faster than the reference is unstable */
    double recover_accel_m_s2; /* a recovering wheel whose acceleration falls below this has caught up */
    double pulse_s;            /* re-apply pulse: apply this long (longer than the solenoids' delay) */
    double pulse_period_s;     /* ... one every pulse_period_s, held between */
    double refill_frac;        /* the first pulse after a dump: this many times the dump's time */
    double lookahead_s;        /* the slip is judged this far ahead (the loop's latency) */
    double hold_unstable_s; /* a cycled wheel held, unstable and decelerating harder for longer than this is dumped */
    double hold_settle_s;   /* ... judged once held this long (the solenoid's delay and a sample) */
    double decel_min_m_s2, decel_margin_ref_m_s2; /* bounds of the measured reference slope */
    double v_ref, a_ref, t_s, v_sync, t_sync_s;
    int started;
    int cycled[AB_N_WHEELS];
    int phase[AB_N_WHEELS];
    double v_prev[AB_N_WHEELS];
    double aw_peak[AB_N_WHEELS]; /* largest acceleration since the dump ended */
    double since_pulse_s[AB_N_WHEELS]; /* in REAPPLY since the last pulse's start */
    double pulse_left_s[AB_N_WHEELS];  /* the pulse's apply time left after this sample (0: none) */
    int pulse_new[AB_N_WHEELS];        /* the pulse started at this sample */
    int first_pulse[AB_N_WHEELS];      /* the next pulse is the first after a dump */
    double dump_s[AB_N_WHEELS];        /* the last dump's time */
    double unstable_s[AB_N_WHEELS]; /* held, unstable and decelerating harder since */
    double aw_last[AB_N_WHEELS];    /* the previous sample's wheel acceleration */
    double hold_s[AB_N_WHEELS];     /* in HOLD since */
} abs_ref;

/* 0.12, 0.05, 10 m/s^2 (~1 g) then the measured slope, 2 m/s, margin 3 m/s^2, recover 1 m/s^2,
 * pulses 16 ms every 60 ms after a first one as long as the dump, lookahead 15 ms, held-unstable 15 ms after 30 ms of hold */
void abs_ref_init(abs_ref *a);
void abs_ref_step(abs_ref *a, const ab_dyn_output *o, double dt_s, unsigned sol[AB_N_WHEELS]);
/* The step between two wheel-speed samples of a node that takes them every period_s on its
 * own clock (the message's cycle time), from the difference of their receive times: whole
 * periods, at least one.  The receive times carry the node's wake-up latency and the bus's
 * delay, not the samples' spacing (a frame sent 1 ms late still holds the values of its
 * tick); a frame the node skipped counts as two periods. */
double abs_ref_sample_dt(double rx_dt_s, double period_s);

/* The client's own clock (an ECU times its solenoid pulses itself, not by the wheel-speed
 * samples): after each abs_ref_step, abs_ref_timer_sample with the time its commands went
 * out; abs_ref_timer_at gives the commands at a later time (a re-apply pulse ends
 * pulse_left_s after its start, between samples) and the next time they change (INFINITY:
 * not before the next sample).  Times in seconds on any one clock; the first call is
 * abs_ref_timer_sample. */
typedef struct abs_ref_timer {
    unsigned sol[AB_N_WHEELS]; /* the last sample's commands */
    double end_s[AB_N_WHEELS]; /* their re-apply pulse ends then (INFINITY: none) */
} abs_ref_timer;
void abs_ref_timer_sample(abs_ref_timer *t, const abs_ref *a, const unsigned sol[AB_N_WHEELS], double now_s);
double abs_ref_timer_at(const abs_ref_timer *t, double now_s, unsigned sol[AB_N_WHEELS]);

#endif
