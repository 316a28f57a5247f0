/* response.c — standard application, R13 response times, thesis metrics. */
#include <math.h>
#include <stdio.h>

#include "response.h"

double ab_pedal_at(const ab_pedal *pd, double t_s)
{
    if (t_s < pd->t_start_s) return 0.0;
    if (pd->t_ramp_s <= 0.0 || t_s >= pd->t_start_s + pd->t_ramp_s) return pd->level;
    return pd->level * (t_s - pd->t_start_s) / pd->t_ramp_s;
}

ab_pedal ab_pedal_standard(const ab_params *p)
{
    return (ab_pedal){.t_start_s = p->fbv.actuation_time_s, .t_ramp_s = 0.0, .level = 1.0};
}

void ab_crossing_init(ab_crossing *c, double level)
{
    *c = (ab_crossing){.level = level, .t_s = NAN};
}

void ab_crossing_feed(ab_crossing *c, double t_s, double v)
{
    if (!isnan(c->t_s)) return;
    if (v >= c->level) {
        if (c->have_prev && c->prev_v < c->level && v > c->prev_v)
            c->t_s = c->prev_t + (t_s - c->prev_t) * (c->level - c->prev_v) / (v - c->prev_v);
        else
            c->t_s = t_s;
    }
    c->prev_t = t_s;
    c->prev_v = v;
    c->have_prev = 1;
}

double ab_round_tenth(double t_s) { return isnan(t_s) ? NAN : round(t_s * 10.0) / 10.0; }

typedef struct tracker {
    ab_crossing resp, settle;
    double stop_s, unchoke_s, w_choked;
    int was_choked;
} tracker;

static void track(tracker *k, double t, double p, double w, int at_stop, int choked)
{
    ab_crossing_feed(&k->resp, t, p);
    ab_crossing_feed(&k->settle, t, p);
    if (at_stop && isnan(k->stop_s)) k->stop_s = t;
    if (choked) {
        k->was_choked = 1;
        if (fabs(w) > k->w_choked) k->w_choked = fabs(w);
    } else if (k->was_choked && isnan(k->unchoke_s)) {
        k->unchoke_s = t;
    }
}

static void finish(const tracker *k, double p_final, ab_circuit_result *c)
{
    c->response_s = k->resp.t_s;
    c->response_rounded_s = ab_round_tenth(c->response_s);
    c->pass = !isnan(c->response_s) && c->response_rounded_s <= AB_R13_LIMIT_S + 1e-9;
    c->stop_s = k->stop_s;
    c->choked_w_kg_s = k->w_choked;
    c->unchoke_s = k->unchoke_s;
    c->settle_s = k->settle.t_s;
    c->p_final_pa = p_final;
}

int ab_run(const ab_params *p, ab_mode mode, const ab_effect_inst *fx, int nfx, const ab_pedal *pedal,
           double dt_s, double duration_s, ab_sample_fn on_sample, void *user, ab_run_result *r,
           char *err, size_t errlen)
{
    static ab_model m;   /* large; not reentrant-safe across threads, fine for the CLI */
    ab_model *mp = &m;
    if (!(dt_s > 0.0 && dt_s <= AB_MAX_DT_S)) {
        snprintf(err, errlen, "time step %g s is out of range (valid: > 0 .. %g s)", dt_s, AB_MAX_DT_S);
        return -1;
    }
    if (!(duration_s > 0.0 && duration_s <= 3600.0)) {
        snprintf(err, errlen, "duration %g s is out of range (valid: > 0 .. 3600 s)", duration_s);
        return -1;
    }
    if (ab_model_init(mp, p, mode, fx, nfx, err, errlen)) return -1;
    r->threshold_pa = AB_R13_FRACTION * mp->par.supply_pa;
    double settle_level = 0.999 * (mp->p_boyle - mp->p_zero);
    tracker k[3];
    for (int i = 0; i < 3; i++) {
        k[i] = (tracker){.stop_s = NAN, .unchoke_s = NAN};
        ab_crossing_init(&k[i].resp, r->threshold_pa);
        ab_crossing_init(&k[i].settle, settle_level);
    }
    ab_output o;
    long nsteps = lround(duration_s / dt_s);
    ab_model_output(mp, &o);
    if (on_sample) on_sample(user, &o);
    for (long i = 0; i < nsteps; i++) {
        /* The input is held over a step at its value at the step start. */
        ab_input in = {.pedal = ab_pedal_at(pedal, (double)i * dt_s)};
        ab_model_step(mp, &in, dt_s);
        mp->t_s = (double)(i + 1) * dt_s;   /* no drift over long runs */
        ab_model_output(mp, &o);
        if (on_sample) on_sample(user, &o);
        track(&k[0], o.t_s, o.p_front_pa, o.w_front_kg_s, (o.flags & AB_FLAG_FRONT_STOP) != 0,
              (o.flags & AB_FLAG_FRONT_CHOKED) != 0);
        track(&k[1], o.t_s, o.p_rear_pa, o.w_rear_kg_s, (o.flags & AB_FLAG_REAR_STOP) != 0,
              (o.flags & AB_FLAG_REAR_CHOKED) != 0);
        track(&k[2], o.t_s, o.p_control_pa, o.w_control_kg_s, (o.flags & AB_FLAG_RELAY_STOP) != 0,
              (o.flags & AB_FLAG_CONTROL_CHOKED) != 0);
    }
    finish(&k[0], o.p_front_pa, &r->front);
    finish(&k[1], o.p_rear_pa, &r->rear);
    finish(&k[2], o.p_control_pa, &r->control);
    r->t_end_s = o.t_s;
    r->steps = (unsigned long)nsteps;
    return 0;
}
