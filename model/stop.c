/* stop.c — a stop of the model with the vehicle layer, and R13's figures (stop.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "stop.h"

double stop_limit_service_m(double v_kmh) { return 0.15 * v_kmh + v_kmh * v_kmh / 130.0; }
double stop_limit_secondary_m(double v_kmh) { return 0.15 * v_kmh + 2.0 * v_kmh * v_kmh / 115.0; }

/* distance at which the speed falls through level, linear between samples */
static int cross(double v_prev, double s_prev, double v, double s, double level, double *at)
{
    if (!(v_prev > level && v <= level)) return 0;
    *at = s_prev + (s - s_prev) * (v_prev - level) / (v_prev - v);
    return 1;
}

int stop_run(const stop_opts *o, stop_result *r, char *err, size_t errlen)
{
    static ab_model m;
    static ab_dyn d;
    static ab_pedal std_pedal;
    memset(r, 0, sizeof *r);
    r->mfdd_m_s2 = NAN;
    if (ab_model_init(&m, o->par, o->mode, o->fx, o->nfx, err, errlen)) return -1;
    if (ab_dyn_init(&d, &o->dyn, o->par, &m, o->v0_m_s, err, errlen)) return -1;
    d.failed_axle = o->failed_axle;
    d.modulators_on = o->client != NULL;
    const ab_pedal *pd = o->pedal;
    if (!pd) {
        ab_pedal_standard(o->par, o->mode, &std_pedal);
        pd = &std_pedal;
    }
    ab_output out;
    ab_dyn_input in;
    ab_dyn_output dy;
    ab_model_output(&m, &out);
    ab_dyn_output_get(&d, &dy);
    if (o->on_sample) o->on_sample(o->user, &out, &dy);
    double v0 = o->v0_m_s, sb = NAN, se = NAN, onset = ab_pedal_onset(pd), s_onset = 0.0;
    int nsteps = (int)ceil(o->t_max_s / o->dt_s);
    int was_locked[AB_N_WHEELS] = {0};
    double draw[2] = {0.0, 0.0}; /* the wheel modulators' air, out of the tanks over the next step */
    for (int k = 0; k < nsteps && !dy.stopped; k++) {
        double t = k * o->dt_s;
        if (t <= onset) s_onset = dy.s_m;
        ab_input mi = ab_pedal_input(pd, t);
        for (int a = 0; a < 2; a++)
            mi.w_draw_kg_s[a] = draw[a] / o->dt_s;
        if (ab_model_step(&m, &mi, o->dt_s)) { snprintf(err, errlen, "model step failed at t = %g s", t); return -1; }
        ab_model_output(&m, &out);
        ab_dyn_input_from(&in, &out);
        if (o->client)
            o->client(o->client_ctx, &dy, o->dt_s, in.solenoid);
        double v_prev = dy.v_m_s, s_prev = dy.s_m;
        ab_dyn_step(&d, &in, o->dt_s);
        const double core[2] = {ab_model_chamber_air_kg(&m, 0), ab_model_chamber_air_kg(&m, 1)};
        ab_dyn_modulator_draw(&d, core, draw);
        ab_dyn_output_get(&d, &dy);
        if (o->on_sample) o->on_sample(o->user, &out, &dy);
        double tmp;
        if (cross(v_prev, s_prev, dy.v_m_s, dy.s_m, 0.8 * v0, &tmp)) sb = tmp;
        if (cross(v_prev, s_prev, dy.v_m_s, dy.s_m, 0.1 * v0, &tmp)) se = tmp;
        r->a_peak_m_s2 = fmax(r->a_peak_m_s2, -dy.a_m_s2);
        r->p_peak_pa[0] = fmax(r->p_peak_pa[0], out.p_front_pa);
        r->p_peak_pa[1] = fmax(r->p_peak_pa[1], out.p_rear_pa);
        /* wheels are judged above STOP_JUDGE_MIN_M_S: slip means little near standstill, and ABS
         * lets the wheels lock below a few km/h */
        for (int w = 0; w < AB_N_WHEELS && dy.v_m_s >= STOP_JUDGE_MIN_M_S; w++) {
            const ab_wheel_out *wo = &dy.w[w];
            r->max_slip[w] = fmax(r->max_slip[w], wo->slip);
            if (dy.t_s > onset + 1.0) r->max_slip_late[w] = fmax(r->max_slip_late[w], wo->slip);
            r->torque_peak_nm[w] = fmax(r->torque_peak_nm[w], wo->torque_nm);
            if (wo->locked && !was_locked[w]) r->lock_events[w]++;
            was_locked[w] = wo->locked;
            if (wo->locked) { r->ever_locked[w] = 1; r->locked_s[w] += o->dt_s; }
        }
    }
    r->stopped = dy.stopped;
    r->t_stop_s = dy.t_s - onset;
    r->s_stop_m = dy.s_m - s_onset;   /* from the start of actuation (R13 Annex 4, 1.1.2) */
    if (isfinite(sb) && isfinite(se) && se > sb) {
        double vb = 0.8 * v0, ve = 0.1 * v0;
        r->mfdd_m_s2 = (vb * vb - ve * ve) / (2.0 * (se - sb));
    }
    return 0;
}
