/* ebs.c — EBS deceleration controller (ebs.h). */
#include <math.h>

#include "ebs.h"

void ab_ebs_default(ab_ebs_params *p)
{
    *p = (ab_ebs_params){.ff_pa_per_m_s2 = 1.2e5, .kp_pa_per_m_s2 = 0.5e5, .ki_pa_per_m_s = 2e5,
                         .front_gain = 1.0, .rear_gain = 1.0, .p_max_pa = 8e5};
}

void ab_ebs_reset(ab_ebs *s) { s->integ_pa = 0.0; }

static double clamp(double v, double hi) { return fmin(fmax(v, 0.0), hi); }

void ab_ebs_step(ab_ebs *s, const ab_ebs_params *p, double demand_m_s2, double a_measured_m_s2, double dt_s,
                 double p_axle_pa[2])
{
    double want = fmax(0.0, -demand_m_s2), have = -a_measured_m_s2;
    if (!isfinite(want) || !isfinite(have) || want <= 0.0) {
        s->integ_pa = 0.0;
        p_axle_pa[0] = p_axle_pa[1] = 0.0;
        return;
    }
    double e = want - have;
    double u = p->ff_pa_per_m_s2 * want + p->kp_pa_per_m_s2 * e + s->integ_pa;
    int sat_hi = u >= p->p_max_pa && e > 0, sat_lo = u <= 0.0 && e < 0;
    int in_band = !(p->i_band_m_s2 > 0.0) || fabs(e) <= p->i_band_m_s2;
    if (!sat_hi && !sat_lo && in_band)
        s->integ_pa += p->ki_pa_per_m_s * e * dt_s; /* anti-windup: conditional integration */
    p_axle_pa[0] = clamp(p->front_gain * u, p->p_max_pa);
    p_axle_pa[1] = clamp(p->rear_gain * u, p->p_max_pa);
}
