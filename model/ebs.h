/* ebs.h — an EBS deceleration controller as a pure function: a PI loop on
 * the measured deceleration (with feed-forward of the demand) that turns an
 * external deceleration demand (e.g. J1939 XBR, dbc/j1939_xbr.h) into axle
 * pressure demands for electro-pneumatic axle modulators.
 *
 *   d* = max(0, -demand), d = -a_measured              (m/s^2, + = braking)
 *   e  = d* - d
 *   p  = ff d* + kp e + I,   dI/dt = ki e  (held while p is saturated in e's direction,
 *                                         and, with i_band > 0, while |e| > i_band)
 *   p_front = clamp(front_gain p), p_rear = clamp(rear_gain p), clamp to [0, p_max]
 * With no demand (d* = 0) the integrator is reset and both demands are 0.
 * The HIL node runs it (rt/rt_vehicle.c, with a tuning of its own).
 */
#ifndef AIRBRAKE_EBS_H
#define AIRBRAKE_EBS_H

typedef struct ab_ebs_params {
    double ff_pa_per_m_s2;      /* feed-forward: axle pressure per m/s^2 demanded */
    double kp_pa_per_m_s2;      /* proportional gain */
    double ki_pa_per_m_s;       /* integral gain, Pa per (m/s^2 s) */
    double front_gain, rear_gain;   /* brake-force distribution */
    double p_max_pa;            /* gauge */
    double i_band_m_s2;         /* > 0: integrate only while |e| <= this (no wind-up while the pressure rises) */
} ab_ebs_params;

typedef struct ab_ebs { double integ_pa; } ab_ebs;

/* Defaults for a truck of the serial/prototype class (ff 1.2 bar per m/s^2,
 * kp 0.5 bar per m/s^2, ki 2 bar per m/s^2 per s, gains 1, p_max 8 bar, no band). */
void ab_ebs_default(ab_ebs_params *p);
void ab_ebs_reset(ab_ebs *s);
/* One control step of dt_s; writes the front and rear pressure demands (gauge, Pa). */
void ab_ebs_step(ab_ebs *s, const ab_ebs_params *p, double demand_m_s2, double a_measured_m_s2, double dt_s,
                 double p_axle_pa[2]);

#endif
