/* abs_ref.h — a simple reference ABS controller: a TEST CLIENT of the
 * vehicle layer (model/dynamics.h), not part of the node.  It sees only what
 * an ABS ECU sees, the four wheel speeds, and drives each wheel's modulator
 * solenoids (AB_MOD_HOLD, AB_MOD_EXHAUST) by slip thresholds against a
 * reference speed estimated from the wheels:
 *   v_ref = max(fastest wheel, v_ref - decel dt), decel = decel_max until a
 *   wheel has been dumped, then decel_ctrl
 *   slip = 1 - v_wheel / v_ref;  slip > dump_slip: dump (hold + exhaust),
 *   slip < apply_slip: apply (both off; after a wheel's first dump in pulses:
 *   apply pulse_s, hold 2 pulse_s), between: hold;
 *   below off_speed the controller lets the brakes apply (as ABS does).
 */
#ifndef AIRBRAKE_TOOLS_ABS_REF_H
#define AIRBRAKE_TOOLS_ABS_REF_H

#include "dynamics.h"

typedef struct abs_ref {
    double dump_slip, apply_slip, decel_max_m_s2, decel_ctrl_m_s2, off_speed_m_s;
    double pulse_s;            /* re-apply pulse after the first dump: apply pulse_s, hold 2 pulse_s */
    double v_ref;
    int started;
    int cycled[AB_N_WHEELS];
    double phase_s[AB_N_WHEELS];
} abs_ref;

void abs_ref_init(abs_ref *a);   /* 0.15, 0.05, 10 m/s^2 (~1 g) then 4 m/s^2, 2 m/s, 20 ms */
void abs_ref_step(abs_ref *a, const ab_dyn_output *o, double dt_s, unsigned sol[AB_N_WHEELS]);

#endif
