/* abs_ref.c — reference ABS controller, a test client (abs_ref.h). */
#include <math.h>

#include "abs_ref.h"

void abs_ref_init(abs_ref *a)
{
    /* v_ref may fall no faster than the truck can brake: before any wheel is in control about
     * 1 g (truck tyres' dry peak mu 0.85-0.95, dynamics.h; at 4 m/s^2 it fell behind a 5.5 m/s^2
     * dry stop, read that as slip and dumped the brakes: MFDD 4.15, test_abs_dry), once a wheel
     * cycles (all wheels may be low together) the measured slope (abs_ref.h), 4 m/s^2 until it is
     * measured.  dump_slip: above the peak of mu on snow (Burckhardt's snow curve peaks at 0.06,
     * dynamics.h) and below the dry one (0.17).  lookahead: 15 ms kept the slip on mu 0.2 below
     * 0.3 with up to 10 ms more latency than the bus's 10 ms + 15 ms solenoid delay (0.48 without
     * it, test_abs_plant) while the modulators' air came from nowhere; from the tanks 0.48 with
     * 20 ms sample-timed pulses, 0.26 with the pulses below (README); longer dumps earlier and
     * stops longer (25 ms: 90.1 m against 87.6 m).
     * hold_settle_s: the 15 ms solenoid delay (dynamics.h) and a 10 ms sample, in whole samples;
     * hold_unstable_s: more than one sample of a still falling a_w (two at 10 ms).
     * pulse_s: the shortest pulse the modulator passes (abs_ref.h); refill_frac: the first pulse
     * after a dump gives back about what the dump let out (the inlet, 40 mm2 from the delivery,
     * against the exhaust's 60 mm2 to the air), then 16 ms steps: without it the pressure came
     * back in 16 ms steps only, and the slip after 1 s reached 0.45 on the default road with
     * the bench's timing (test_abs_plant, README) */
    *a = (abs_ref){.dump_slip = 0.12,
                   .apply_slip = 0.05,
                   .decel_max_m_s2 = 10.0,
                   .decel_ctrl_m_s2 = 4.0,
                   .decel_min_m_s2 = 1.5,
                   .decel_margin_ref_m_s2 = 0.3,
                   .off_speed_m_s = 2.0,
                   .decel_margin_m_s2 = 3.0,
                   .recover_accel_m_s2 = 1.0,
                   .pulse_s = 0.016,
                   .pulse_period_s = 0.06,
                   .refill_frac = 1.0,
                   .hold_unstable_s = 0.015,
                   .hold_settle_s = 0.03,
                   .lookahead_s = 0.015};
}

void abs_ref_step(abs_ref *a, const ab_dyn_output *o, double dt_s, unsigned sol[AB_N_WHEELS])
{
    double vmax = 0.0;
    for (int w = 0; w < AB_N_WHEELS; w++)
        vmax = fmax(vmax, o->w[w].speed_m_s);
    int first = !a->started;
    if (first) {
        a->v_ref = vmax;
        a->a_ref = 0.0;
        a->started = 1;
        for (int w = 0; w < AB_N_WHEELS; w++)
            a->v_prev[w] = o->w[w].speed_m_s;
    }
    int any = 0;
    for (int w = 0; w < AB_N_WHEELS; w++)
        any |= a->cycled[w];
    /* once a wheel cycles the reference falls at the truck's deceleration measured between two
     * wheels that caught up with it (below), x 1.15 + a margin: at a fixed 4 m/s^2 it fell 2 m/s^2
     * faster than a truck on mu 0.2 while every wheel slipped and read slipping wheels as stable */
    double slope =
        any ? fmin(fmax(1.15 * a->decel_ctrl_m_s2 + a->decel_margin_ref_m_s2, a->decel_min_m_s2), a->decel_max_m_s2)
            : a->decel_max_m_s2;
    double v_ref0 = a->v_ref;
    a->t_s += dt_s;
    a->v_ref = fmax(vmax, a->v_ref - slope * dt_s);
    a->a_ref += ((v_ref0 - a->v_ref) / dt_s - a->a_ref) * fmin(1.0, dt_s / 0.05);
    double unstable = -(fmax(a->a_ref, 0.0) + a->decel_margin_m_s2);
    for (int w = 0; w < AB_N_WHEELS; w++) {
        double v = o->w[w].speed_m_s, aw = first ? 0.0 : (v - a->v_prev[w]) / dt_s;
        a->v_prev[w] = v;
        double aw_last = a->aw_last[w];
        a->aw_last[w] = aw;
        if (a->v_ref < a->off_speed_m_s) {
            sol[w] = 0;
            a->phase[w] = ABS_REF_APPLY;
            continue;
        }
        double slip = 1.0 - v / a->v_ref;
        /* the slip one loop latency ahead (d slip / dt = -(a_w + a_ref (1 - slip)) / v_ref): a wheel
         * decelerating fast is dumped before its slip is there */
        double ahead = slip - a->lookahead_s * (aw + fmax(a->a_ref, 0.0) * (1.0 - slip)) / a->v_ref;
        int *ph = &a->phase[w], ph0 = *ph;
        a->hold_s[w] = *ph == ABS_REF_HOLD ? a->hold_s[w] + dt_s : 0.0;
        if (*ph != ABS_REF_HOLD)
            a->unstable_s[w] = 0.0;
        switch (*ph) {
        case ABS_REF_APPLY:
        case ABS_REF_HOLD:
            /* a held wheel (after a dump) whose deceleration keeps growing beyond the unstable
             * threshold is past the tyre's peak, whatever the pulse that brought it there added
             * (it grows with the supply pressure, which the ECU does not see): dumped then, not
             * when its slip has run to dump_slip.  A stable wheel's pulse deceleration fades
             * once the pressure stops rising (the tyre force grows with the slip below the peak) */
            a->unstable_s[w] =
                *ph == ABS_REF_HOLD && a->cycled[w] && a->hold_s[w] > a->hold_settle_s && aw < unstable && aw <= aw_last
                    ? a->unstable_s[w] + dt_s
                    : 0.0;
            if (fmax(slip, ahead) > a->dump_slip || a->unstable_s[w] > a->hold_unstable_s)
                *ph = ABS_REF_DUMP;
            else if (aw < unstable)
                *ph = ABS_REF_HOLD;
            else if (*ph == ABS_REF_HOLD && slip < a->apply_slip)
                *ph = a->cycled[w] ? ABS_REF_REAPPLY : ABS_REF_APPLY;
            break;
        case ABS_REF_DUMP:
            /* the wheel stopped decelerating; or it is stable and not slipping (a dump on a
             * reference error).  Not on slip alone: a wheel that decelerates hard at small slip
             * flipped DUMP, RECOVER, REAPPLY every sample, and commands that revert within the
             * switching delay are lost (the brakes stayed applied) */
            if (aw > 0.0 || (aw > unstable && slip < a->apply_slip)) {
                *ph = ABS_REF_RECOVER;
                a->aw_peak[w] = aw;
            }
            break;
        case ABS_REF_RECOVER:
            if (slip > a->dump_slip && aw < 0.0)
                *ph = ABS_REF_DUMP;
            else if (aw < a->recover_accel_m_s2 &&
                     (a->aw_peak[w] > 2.0 * a->recover_accel_m_s2 || slip < a->apply_slip)) {
                *ph = ABS_REF_REAPPLY; /* spun up and caught up, or back under the apply slip */
                a->since_pulse_s[w] = a->pulse_period_s; /* a pulse now */
                a->first_pulse[w] = 1;
                if (a->aw_peak[w] > 2.0 * a->recover_accel_m_s2) { /* caught up: at the truck's speed */
                    if (a->t_sync_s > 0.0 && a->t_s - a->t_sync_s >= 0.15)
                        a->decel_ctrl_m_s2 = fmax((a->v_sync - v) / (a->t_s - a->t_sync_s), 0.0);
                    if (a->t_sync_s <= 0.0 || a->t_s - a->t_sync_s >= 0.15) {
                        a->v_sync = v;
                        a->t_sync_s = a->t_s;
                    }
                }
            }
            a->aw_peak[w] = fmax(a->aw_peak[w], aw);
            break;
        default: /* ABS_REF_REAPPLY */
            /* a wheel decelerating hard is held, not dumped: each re-apply pulse's pressure step
             * decelerates a stable wheel for a moment (~20 m/s^2 for 1 kN m on 25 kg m^2 at 10 ms
             * sampling), and dumping then kept the brakes under-applied (108.9 m on mu 0.2) */
            if (fmax(slip, ahead) > a->dump_slip)
                *ph = ABS_REF_DUMP;
            else if (aw < unstable)
                *ph = ABS_REF_HOLD;
            break;
        }
        if (*ph == ABS_REF_DUMP)
            a->cycled[w] = 1;
        a->dump_s[w] = *ph == ABS_REF_DUMP ? (ph0 == ABS_REF_DUMP ? a->dump_s[w] + dt_s : dt_s) : a->dump_s[w];
        a->pulse_left_s[w] = *ph == ABS_REF_REAPPLY ? fmax(a->pulse_left_s[w] - dt_s, 0.0) : 0.0;
        a->pulse_new[w] = 0;
        if (*ph == ABS_REF_REAPPLY) {
            /* a pulse of pulse_s every pulse_period_s from the phase's start (judged at the middle of
             * the sample: the samples' spacing jitters); its command holds until the next sample, or
             * until pulse_left_s after it for a caller with its own clock (abs_ref_timer) */
            if (a->pulse_left_s[w] <= 0.0 && a->since_pulse_s[w] + 0.5 * dt_s >= a->pulse_period_s) {
                a->pulse_left_s[w] = a->first_pulse[w] ? fmax(a->pulse_s, a->refill_frac * a->dump_s[w]) : a->pulse_s;
                a->first_pulse[w] = 0;
                a->since_pulse_s[w] = 0.0;
                a->pulse_new[w] = 1;
            }
            sol[w] = a->pulse_left_s[w] > 1e-9 ? 0 : AB_MOD_HOLD;
            a->since_pulse_s[w] += dt_s;
        } else
            sol[w] = *ph == ABS_REF_DUMP ? AB_MOD_HOLD | AB_MOD_EXHAUST : *ph == ABS_REF_APPLY ? 0 : AB_MOD_HOLD;
    }
}

double abs_ref_sample_dt(double rx_dt_s, double period_s)
{
    if (!(period_s > 0.0))
        return rx_dt_s;
    double n = rint(rx_dt_s / period_s);
    return (n < 1.0 ? 1.0 : n) * period_s;
}

void abs_ref_timer_sample(abs_ref_timer *t, const abs_ref *a, const unsigned sol[AB_N_WHEELS], double now_s)
{
    for (int w = 0; w < AB_N_WHEELS; w++) {
        t->sol[w] = sol[w];
        if (a->pulse_new[w])
            t->end_s[w] = now_s + a->pulse_left_s[w];
        else if (sol[w] != 0 || a->phase[w] != ABS_REF_REAPPLY)
            t->end_s[w] = INFINITY;
    }
}

double abs_ref_timer_at(const abs_ref_timer *t, double now_s, unsigned sol[AB_N_WHEELS])
{
    double next = INFINITY;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        sol[w] = now_s >= t->end_s[w] ? AB_MOD_HOLD : t->sol[w];
        if (now_s < t->end_s[w])
            next = fmin(next, t->end_s[w]);
    }
    return next;
}
