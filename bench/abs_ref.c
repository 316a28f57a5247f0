/* abs_ref.c — reference ABS controller, a test client (abs_ref.h). */
#include <math.h>

#include "abs_ref.h"

void abs_ref_init(abs_ref *a)
{
    /* v_ref may fall no faster than the truck can brake: before any wheel is in control about
     * 1 g (truck tyres' dry peak mu 0.85-0.95, dynamics.h; at 4 m/s^2 it fell behind a 5.5 m/s^2
     * dry stop, read that as slip and dumped the brakes: MFDD 4.15, test_abs_dry), once a wheel
     * cycles (all wheels may be low together) 4 m/s^2 */
    *a = (abs_ref){.dump_slip = 0.15, .apply_slip = 0.05, .decel_max_m_s2 = 10.0, .decel_ctrl_m_s2 = 4.0, .off_speed_m_s = 2.0, .pulse_s = 0.02};
}

void abs_ref_step(abs_ref *a, const ab_dyn_output *o, double dt_s, unsigned sol[AB_N_WHEELS])
{
    double vmax = 0.0;
    for (int w = 0; w < AB_N_WHEELS; w++) vmax = fmax(vmax, o->w[w].speed_m_s);
    if (!a->started) { a->v_ref = vmax; a->started = 1; }
    int any = 0;
    for (int w = 0; w < AB_N_WHEELS; w++) any |= a->cycled[w];
    a->v_ref = fmax(vmax, a->v_ref - (any ? a->decel_ctrl_m_s2 : a->decel_max_m_s2) * dt_s);
    for (int w = 0; w < AB_N_WHEELS; w++) {
        if (a->v_ref < a->off_speed_m_s) { sol[w] = 0; continue; }
        double slip = 1.0 - o->w[w].speed_m_s / a->v_ref;
        if (slip > a->dump_slip) { sol[w] = AB_MOD_HOLD | AB_MOD_EXHAUST; a->cycled[w] = 1; a->phase_s[w] = 0.0; }
        else if (slip >= a->apply_slip) sol[w] = AB_MOD_HOLD;
        else if (!a->cycled[w]) sol[w] = 0;
        else {   /* re-apply in pulses after the first cycle: apply pulse_s, hold 2 pulse_s */
            a->phase_s[w] = fmod(a->phase_s[w] + dt_s, 3.0 * a->pulse_s);
            sol[w] = a->phase_s[w] < a->pulse_s ? 0 : AB_MOD_HOLD;
        }
    }
}
