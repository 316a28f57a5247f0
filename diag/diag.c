/* diag.c — model against measurement (see diag.h). */
#include "diag.h"

#include <math.h>
#include <nlopt.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char *const ph_names[DIAG_PH_N] = {"dead", "filling", "choked", "approach", "settled"};
static const char *const ph_words[DIAG_PH_N] = {
    "dead time before flow", "chamber filling while the push rod strokes", "choked filling at the hard stop",
    "unchoked approach", "settled"};
const char *diag_phase_name(int ph) { return ph >= 0 && ph < DIAG_PH_N ? ph_names[ph] : "?"; }
const char *diag_phase_words(int ph) { return ph >= 0 && ph < DIAG_PH_N ? ph_words[ph] : "?"; }

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* White-noise sigma from second differences: var(d2) = 6 sigma^2.  The
 * median absolute deviation gives a first estimate that the rise (a
 * minority of samples) does not move; the variance of the d2 within 4
 * such sigmas of 0 then gives the estimate (quantised noise is not
 * Gaussian and MAD alone reads it ~10 % low). */
static double noise_sigma(const double *y, size_t n)
{
    if (n < 5) return 0.0;
    double *d = malloc((n - 2) * sizeof *d);
    if (!d) return 0.0;
    double ss = 0;
    for (size_t i = 1; i + 1 < n; i++) {
        d[i - 1] = fabs(y[i + 1] - 2 * y[i] + y[i - 1]);
        ss += d[i - 1] * d[i - 1];
    }
    qsort(d, n - 2, sizeof *d, cmp_d);
    double mad = d[(n - 2) / 2];
    double s = 1.4826 * mad / sqrt(6.0);
    if (s > 0) {
        double lim = 4 * sqrt(6.0) * s, st = 0;
        size_t cnt = 0;
        for (size_t i = 0; i < n - 2 && d[i] <= lim; i++) { st += d[i] * d[i]; cnt++; }
        if (cnt > 0) s = sqrt(st / (double)cnt / 6.0);
    } else {
        s = sqrt(ss / (double)(n - 2) / 6.0);
    }
    free(d);
    return s;
}

static int is_tank(int k) { return k == MEAS_TANK_F || k == MEAS_TANK_R; }

/* First time the series exceeds base + level (linear between samples); NAN. */
static double rise_time(const double *t, const double *y, size_t n, double level)
{
    for (size_t i = 0; i < n; i++)
        if (y[i] > level) {
            if (i == 0) return t[0];
            return t[i - 1] + (t[i] - t[i - 1]) * (level - y[i - 1]) / (y[i] - y[i - 1]);
        }
    return NAN;
}

void diag_release(diag_problem *P)
{
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!P->is_clone) free(P->phase[k]);
        free(P->tr[k]);
        P->phase[k] = NULL;
        P->tr[k] = NULL;
    }
    for (int c = 0; c < 3; c++) { free(P->w[c]); P->w[c] = NULL; }
    for (int c = 0; c < 2; c++) { free(P->x[c]); P->x[c] = NULL; }
    free(P->flags);
    free(P->model);
    P->flags = NULL;
    P->model = NULL;
    P->model_ready = 0;
}

static int alloc_work(diag_problem *P)
{
    for (int k = 0; k < MEAS_NCH; k++)
        if (!(P->tr[k] = malloc(P->cap * sizeof(double)))) return -1;
    for (int c = 0; c < 3; c++)
        if (!(P->w[c] = malloc(P->cap * sizeof(double)))) return -1;
    for (int c = 0; c < 2; c++)
        if (!(P->x[c] = malloc(P->cap * sizeof(double)))) return -1;
    P->flags = malloc(P->cap * sizeof *P->flags);
    P->model = malloc(sizeof *P->model);
    P->model_ready = 0;
    return P->flags && P->model ? 0 : -1;
}

int diag_clone(const diag_problem *P, diag_problem *Q)
{
    *Q = *P;
    Q->is_clone = 1;
    Q->evals = 0;
    for (int k = 0; k < MEAS_NCH; k++) Q->tr[k] = NULL;
    for (int c = 0; c < 3; c++) Q->w[c] = NULL;
    for (int c = 0; c < 2; c++) Q->x[c] = NULL;
    Q->flags = NULL;
    Q->model = NULL;
    if (alloc_work(Q)) { diag_release(Q); return -1; }
    return 0;
}

int diag_clone_fine(const diag_problem *P, diag_problem *Q)
{
    int k = (int)ceil(P->dt_s / DIAG_FINE_DT_S - 1e-9);
    diag_problem R = *P;
    if (k > 1) {
        R.dt_s = P->dt_s / k;
        R.cap = (P->cap - 8) * (size_t)k + 8;
    }
    R.orifice_band = DIAG_FINE_ORIFICE_BAND;
    return diag_clone(&R, Q);
}

double diag_rmse_pa(const diag_result *r) { return r->n ? sqrt(r->rss_pa2 / (double)r->n) : NAN; }

/* Model traces at the measured samples, one array per recorded channel
 * (as diag_eval writes them); 0, or -1 out of memory (nothing kept). */
static int yh_alloc(const diag_problem *P, double **yh)
{
    for (int k = 0; k < MEAS_NCH; k++)
        yh[k] = NULL;
    for (int k = 0; k < MEAS_NCH; k++)
        if (P->m->ch[k].present && !(yh[k] = malloc(P->m->ch[k].n * sizeof(double)))) {
            for (int j = 0; j < k; j++) {
                free(yh[j]);
                yh[j] = NULL;
            }
            return -1;
        }
    return 0;
}

static void yh_free(double **yh)
{
    for (int k = 0; k < MEAS_NCH; k++)
        free(yh[k]);
}

/* Runs the model and fills P->tr; returns 0 / -1 (model refused). */
static int simulate(diag_problem *P, const ab_params *par, const ab_effect_inst *fx, int nfx, double *t0,
                    char *err, size_t errlen)
{
    ab_model *m = P->model;
    ab_params pb;
    if (P->orifice_band > 0 && par->orifice_band != P->orifice_band) {
        pb = *par;
        pb.orifice_band = P->orifice_band;
        par = &pb;
    }
    if ((P->model_ready ? ab_model_reinit : ab_model_init)(m, par, P->mode, fx, nfx, err, errlen))
        return -1;
    P->model_ready = 1;
    P->evals++;
    ab_output o;
    ab_model_output(m, &o);
    const double dt = P->dt_s;
    int fixed = !isnan(P->t0_fixed_s);
    double tau_end = fixed ? P->t_last_s - P->t0_fixed_s + DIAG_T0_SEARCH_S : (double)(P->cap - 2) * dt;
    double y0a = meas_ch_value(&o, P->anchor), lvl = y0a + P->level_pa, prev = y0a;
    double tau_c = NAN;
    size_t i = 0;
    for (;;) {
        for (int k = 0; k < MEAS_NCH; k++) P->tr[k][i] = meas_ch_value(&o, k);
        P->flags[i] = o.flags;
        P->w[0][i] = o.w_front_kg_s;
        P->w[1][i] = o.w_rear_kg_s;
        P->w[2][i] = o.w_control_kg_s;
        P->x[0][i] = o.x_front_m;
        P->x[1][i] = o.x_rear_m;
        double ya = P->tr[P->anchor][i];
        if (!fixed && isnan(tau_c) && ya > lvl) {
            tau_c = i == 0 ? 0.0 : ((double)i - 1 + (lvl - prev) / (ya - prev)) * dt;
            double e = tau_c + (P->t_last_s - P->t_anchor_s) + 2 * dt + DIAG_T0_SEARCH_S;
            if (e < tau_end) tau_end = e;
        }
        prev = ya;
        if ((double)i * dt >= tau_end || i + 1 >= P->cap) break;
        ab_input in = ab_pedal_input(&P->pedal, ((double)i + 0.5) * dt);   /* midpoint: the step's mean pedal */
        ab_model_step(m, &in, dt);
        ab_model_output(m, &o);
        i++;
    }
    P->ntr = i + 1;
    if (fixed) *t0 = P->t0_fixed_s;
    else *t0 = isnan(tau_c) ? P->t_anchor_s : P->t_anchor_s - tau_c;   /* never rises: a poor fit, not an error */
    return 0;
}

/* The model trace of channel k at tau after t0 (linear between steps; held
 * before the first and after the last), and its slope there (0 where held). */
static double trace_slope_at(const diag_problem *P, int k, double tau, double *slope)
{
    *slope = 0;
    if (tau <= 0) return P->tr[k][0];
    double u = tau / P->dt_s;
    size_t i = (size_t)u;
    if (i + 1 >= P->ntr) return P->tr[k][P->ntr - 1];
    double d = P->tr[k][i + 1] - P->tr[k][i];
    *slope = d / P->dt_s;
    return P->tr[k][i] + (u - (double)i) * d;
}

static double trace_at(const diag_problem *P, int k, double tau)
{
    double slope;
    return trace_slope_at(P, k, tau, &slope);
}

/* Squared error for a start time t0 on every stride-th sample, with its
 * derivative in t0 (*g) and Gauss-Newton curvature (*h): the model sample
 * at t - t0 moves by -slope dt0, so de/dt0 = slope of the model trace. */
static double rss_d_at(const diag_problem *P, double t0, size_t stride, double *g, double *h)
{
    double s = 0, sg = 0, sh = 0;
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *c = &P->m->ch[k];
        if (!c->present) continue;
        for (size_t i = 0; i < c->n; i += stride) {
            double sl, e = c->p_pa[i] - trace_slope_at(P, k, c->t_s[i] - t0, &sl);
            s += e * e;
            sg += 2 * e * sl;
            sh += 2 * sl * sl;
        }
    }
    *g = sg;
    *h = sh;
    return s;
}

/* The anchor crossing leaves t0 uncertain by a fraction of a sample (noise
 * on a steep rise): Gauss-Newton steps on the squared error in t0 (each
 * halved until the error falls), within +-DIAG_T0_SEARCH_S of it, find the
 * start the whole record agrees on -- to 0.1 us in 2-4 passes over the
 * samples (a golden-section search took 18 for 7 us). */
static double refine_t0(const diag_problem *P, double t0)
{
    size_t stride = P->n_total > 12000 ? 3 : 1;
    const double lo = t0 - DIAG_T0_SEARCH_S, hi = t0 + DIAG_T0_SEARCH_S;
    double g, h, t = t0, f = rss_d_at(P, t, stride, &g, &h);
    for (int it = 0; it < 8 && h > 0; it++) {
        double tn = fmin(hi, fmax(lo, t - g / h)), gn, hn, fn = rss_d_at(P, tn, stride, &gn, &hn);
        for (int half = 0; half < 6 && !(fn < f); half++) {
            tn = 0.5 * (t + tn);
            fn = rss_d_at(P, tn, stride, &gn, &hn);
        }
        if (!(fn < f))
            break;
        int done = fabs(tn - t) < 1e-7;
        t = tn;
        f = fn;
        g = gn;
        h = hn;
        if (done)
            break;
    }
    return t;
}

int diag_eval(diag_problem *P, const ab_params *par, const ab_effect_inst *fx, int nfx, diag_result *r,
              double *const *yhat, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    double t0;
    if (simulate(P, par, fx, nfx, &t0, err, errlen)) return -1;
    if (isnan(P->t0_fixed_s)) t0 = refine_t0(P, t0);
    r->ok = 1;
    r->t0_s = t0;
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *c = &P->m->ch[k];
        if (!c->present) continue;
        double s = 0;
        for (size_t i = 0; i < c->n; i++) {
            double yh = trace_at(P, k, c->t_s[i] - t0);
            if (yhat && yhat[k]) yhat[k][i] = yh;
            double e = c->p_pa[i] - yh, e2 = e * e;
            s += e2;
            int ph = P->phase[k] ? P->phase[k][i] : 0;
            r->rss_ph[ph] += e2;
            r->n_ph[ph]++;
            r->rss_ch_ph[k][ph] += e2;
            r->n_ch_ph[k][ph]++;
        }
        r->rss_ch[k] = s;
        r->n_ch[k] = c->n;
        r->rss_pa2 += s;
        r->n += c->n;
    }
    return 0;
}

/* Phase boundaries of one channel from the base run: flow w into its node,
 * the node's hard-stop and choke flags, its own trace for the settled band. */
static void phase_bounds(const diag_problem *P, const double *w, uint32_t stopf, uint32_t chokef, const double *tr,
                         double t0, double *out)
{
    size_t n = P->ntr, iflow = n, istop = n, iun = n, iset = 0;
    for (size_t i = 0; i < n; i++)
        if (fabs(w[i]) > 1e-6) { iflow = i; break; }
    for (size_t i = iflow; i < n; i++)
        if (P->flags[i] & stopf) { istop = i; break; }
    for (size_t i = istop; i < n; i++)
        if (!(P->flags[i] & chokef)) { iun = i; break; }
    double pend = tr[n - 1], tol = fmax(0.02 * fabs(pend), 0.05e5);
    for (size_t i = n; i-- > 0;)
        if (fabs(tr[i] - pend) > tol) { iset = i + 1; break; }
    if (iset < iflow) iset = iflow;
    if (istop > iset) istop = iset;
    if (iun > iset) iun = iset;
    if (iun < istop) iun = istop;
    size_t b[DIAG_PH_N] = {0, iflow, istop, iun, iset};
    for (int j = 0; j < DIAG_PH_N; j++) out[j] = j == 0 ? -INFINITY : t0 + (double)b[j] * P->dt_s;
}

/* Measured pedal onset: the last sample at rest before the pedal leaves
 * it.  The pedal first exceeds its resting value by 1 % of its travel
 * (force: of its largest value) at sample k; from there back to the last
 * sample within the resting noise (4 sigma of the samples before k/2, at
 * least 1e-6 of the travel), so a ramp is not read late by the time it
 * takes to reach 1 % (2 ms for R13's 0.2 s ramp), and between that
 * sample and the next (below).  A brake switch: the sample before it
 * closes (> 0.5). */
static double pedal_onset(const measurement *m)
{
    const meas_channel *c = &m->pedal;
    if (m->pedal_kind == MEAS_PEDAL_NONE || !c->present || c->n < 2) return NAN;
    double mx = -INFINITY, rest = c->p_pa[0];
    for (size_t i = 0; i < c->n; i++) mx = fmax(mx, c->p_pa[i]);
    double lvl = m->pedal_kind == MEAS_PEDAL_SWITCH ? 0.5 : rest + 0.01 * (mx - rest);
    if (!(mx > rest) || rest > lvl) return NAN;
    size_t k = 0;
    for (size_t i = 1; i < c->n && !k; i++)
        if (c->p_pa[i] > lvl) k = i;
    if (!k) return NAN;
    if (m->pedal_kind == MEAS_PEDAL_SWITCH) return c->t_s[k - 1];
    size_t nr = k / 2;
    double mean = rest, sd = 0.0;
    if (nr >= 2) {
        double s1 = 0.0, s2 = 0.0;
        for (size_t i = 0; i < nr; i++) { s1 += c->p_pa[i]; s2 += c->p_pa[i] * c->p_pa[i]; }
        mean = s1 / (double)nr;
        sd = sqrt(fmax(0.0, s2 / (double)nr - mean * mean));
    }
    double tol = fmax(4.0 * sd, 1e-6 * (mx - rest));
    size_t j = k;
    while (j > 1 && c->p_pa[j - 1] > mean + tol) j--;
    /* sample j is the first off rest: the pedal left it in (t[j-1], t[j]].
     * A rise (samples j and j+1 below half the travel and rising): back
     * along it to the resting level; a step (half the travel in one
     * sample): the middle.  At 2 kHz this moves the onset by < 0.5 ms; a
     * CAN pedal message every 10 ms would otherwise read it up to 10 ms
     * early. */
    double t0 = c->t_s[j - 1], t1 = c->t_s[j], half = mean + 0.5 * (mx - mean);
    if (c->p_pa[j] >= half)
        return 0.5 * (t0 + t1);
    if (j + 1 < c->n && c->p_pa[j + 1] > c->p_pa[j] && c->p_pa[j + 1] < half) {
        double t = t1 - (c->p_pa[j] - mean) * (c->t_s[j + 1] - t1) / (c->p_pa[j + 1] - c->p_pa[j]);
        return fmin(fmax(t, t0), t1);
    }
    return t0;
}

int diag_prepare(diag_problem *P, char *err, size_t errlen)
{
    const measurement *m = P->m;
    if (!(P->dt_s > 0)) P->dt_s = 1e-3;
    P->is_clone = 0;
    P->t_first_s = meas_t_first(m);
    P->t_last_s = meas_t_last(m);
    P->n_total = meas_samples(m);
    if (!(P->t_last_s > P->t_first_s)) { snprintf(err, errlen, "%s: no time span", m->source); return -1; }
    P->t_pedal_s = pedal_onset(m);
    P->t0_from_pedal = 0;
    if (isnan(P->t0_fixed_s) && !isnan(P->t_pedal_s)) {
        /* the model's application starts at t_actuation_s (the thesis mode's FBV
         * then opens fbv.actuation_time later): align it on the measured onset */
        P->t0_fixed_s = P->t_pedal_s - P->pedal.t_actuation_s;
        P->t0_from_pedal = 1;
    }
    double nsum = 0;
    size_t nn = 0;
    P->anchor = -1;
    P->t_anchor_s = INFINITY;
    double level_all = DIAG_LEVEL_MIN_PA;
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *c = &m->ch[k];
        if (!c->present) continue;
        size_t nb = c->n / 50;
        if (nb < 1) nb = 1;
        if (nb > 20) nb = 20;
        double b = 0;
        for (size_t i = 0; i < nb; i++) b += c->p_pa[i];
        P->baseline_pa[k] = b / (double)nb;
        P->noise_pa[k] = noise_sigma(c->p_pa, c->n);
        nsum += P->noise_pa[k] * P->noise_pa[k] * (double)c->n;
        nn += c->n;
        if (!is_tank(k) && 6 * P->noise_pa[k] > level_all) level_all = 6 * P->noise_pa[k];
    }
    P->noise_all_pa = nn ? sqrt(nsum / (double)nn) : 0;
    P->level_pa = level_all;
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *c = &m->ch[k];
        if (!c->present || is_tank(k)) continue;
        double t = rise_time(c->t_s, c->p_pa, c->n, P->baseline_pa[k] + P->level_pa);
        if (!isnan(t) && t < P->t_anchor_s) { P->t_anchor_s = t; P->anchor = k; }
    }
    if (P->anchor < 0 && isnan(P->t0_fixed_s)) {
        snprintf(err, errlen, "%s: no chamber or delivery pressure rises %.2f bar above its start: cannot find the start of "
                 "actuation (give --t0 S, or measure P_f, P_r, P_21 or P_22)", m->source, P->level_pa / 1e5);
        return -1;
    }
    if (P->anchor < 0) P->anchor = MEAS_FRONT;
    double span = P->t_last_s - P->t_first_s + 1.0;
    if (!isnan(P->t0_fixed_s) && P->t_last_s - P->t0_fixed_s + 0.01 > span) span = P->t_last_s - P->t0_fixed_s + 0.01;
    if (span > 3600) { snprintf(err, errlen, "%s: record longer than 1 h", m->source); return -1; }
    P->cap = (size_t)((span + 2 * DIAG_T0_SEARCH_S) / P->dt_s) + 8;
    for (int k = 0; k < MEAS_NCH; k++) {
        P->tr[k] = NULL;
        P->phase[k] = NULL;
    }
    for (int c = 0; c < 3; c++) P->w[c] = NULL;
    for (int c = 0; c < 2; c++) P->x[c] = NULL;
    P->flags = NULL;
    P->model = NULL;
    if (alloc_work(P)) goto oom;
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present && !(P->phase[k] = calloc(m->ch[k].n, 1))) goto oom;
    /* the base run: phases */
    double t0;
    if (simulate(P, &P->par, NULL, 0, &t0, err, errlen)) { diag_release(P); return -1; }
    if (isnan(P->t0_fixed_s)) t0 = refine_t0(P, t0);
    P->base_t0_s = t0;
    /* each channel gets the phases of its own node: P_21 the relay control
     * delivery (port 21 into the control line), P_22 the front delivery */
    phase_bounds(P, P->w[0], AB_FLAG_FRONT_STOP, AB_FLAG_FRONT_CHOKED, P->tr[MEAS_FRONT], t0, P->phase_t_s[MEAS_FRONT]);
    phase_bounds(P, P->w[1], AB_FLAG_REAR_STOP, AB_FLAG_REAR_CHOKED, P->tr[MEAS_REAR], t0, P->phase_t_s[MEAS_REAR]);
    phase_bounds(P, P->w[2], AB_FLAG_RELAY_STOP, AB_FLAG_CONTROL_CHOKED, P->tr[MEAS_21], t0, P->phase_t_s[MEAS_21]);
    phase_bounds(P, P->w[0], AB_FLAG_FRONT_STOP, AB_FLAG_FRONT_CHOKED, P->tr[MEAS_22], t0, P->phase_t_s[MEAS_22]);
    memcpy(P->phase_t_s[MEAS_TANK_F], P->phase_t_s[MEAS_FRONT], sizeof P->phase_t_s[0]);
    memcpy(P->phase_t_s[MEAS_TANK_R], P->phase_t_s[MEAS_REAR], sizeof P->phase_t_s[0]);
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *ch = &m->ch[k];
        if (!ch->present) continue;
        for (size_t i = 0; i < ch->n; i++) {
            int ph = 0;
            for (int j = 1; j < DIAG_PH_N; j++)
                if (ch->t_s[i] >= P->phase_t_s[k][j]) ph = j;
            P->phase[k][i] = (uint8_t)ph;
        }
    }
    return 0;
oom:
    snprintf(err, errlen, "out of memory");
    diag_release(P);
    return -1;
}

/* ---- metrics ---- */

void diag_autocorr(const double *e, size_t n, int nlag, double *r)
{
    double mean = 0;
    for (size_t i = 0; i < n; i++) mean += e[i];
    mean /= (double)(n ? n : 1);
    double c0 = 0;
    for (size_t i = 0; i < n; i++) c0 += (e[i] - mean) * (e[i] - mean);
    for (int l = 0; l <= nlag; l++) {
        double s = 0;
        for (size_t i = (size_t)l; i < n; i++) s += (e[i] - mean) * (e[i - (size_t)l] - mean);
        r[l] = c0 > 0 ? s / c0 : (l == 0 ? 1.0 : 0.0);
    }
}

#define LB_LAGS 20

void diag_channel_metrics(const diag_problem *P, int k, const double *yhat, double t0_s, diag_metrics *out)
{
    const meas_channel *c = &P->m->ch[k];
    memset(out, 0, sizeof *out);
    size_t n = c->n;
    if (n < 2) return;   /* the reader guarantees >= 2 samples */
    double mean = 0, ss = 0, sd = 0, mx = -1;
    for (size_t i = 0; i < n; i++) mean += c->p_pa[i];
    mean /= (double)n;
    double *e = malloc(n * sizeof *e);
    for (size_t i = 0; i < n; i++) {
        double d = c->p_pa[i] - yhat[i];
        if (e) e[i] = d;
        ss += d * d;
        sd += (c->p_pa[i] - mean) * (c->p_pa[i] - mean);
        if (fabs(d) > mx) { mx = fabs(d); out->max_err_pa = d; out->max_err_t_s = c->t_s[i]; }
    }
    out->rmse_pa = sqrt(ss / (double)n);
    out->fit_pct = sd > 0 ? 100.0 * (1.0 - sqrt(ss) / sqrt(sd)) : NAN;
    double thr = AB_R13_FRACTION * P->par.supply_pa;
    out->t75_meas_s = rise_time(c->t_s, c->p_pa, n, thr) - t0_s;
    out->t75_model_s = rise_time(c->t_s, yhat, n, thr) - t0_s;
    if (is_tank(k)) out->t75_meas_s = out->t75_model_s = NAN;
    out->t75_err_s = out->t75_model_s - out->t75_meas_s;
    size_t i0 = n - n / 10 - 1;
    double a = 0, b = 0;
    for (size_t i = i0; i < n; i++) { a += c->p_pa[i]; b += yhat[i]; }
    out->settled_meas_pa = a / (double)(n - i0);
    out->settled_model_pa = b / (double)(n - i0);
    out->settled_err_pa = out->settled_model_pa - out->settled_meas_pa;
    if (e && n > 2 * LB_LAGS) {
        double r[LB_LAGS + 1], q = 0;
        diag_autocorr(e, n, LB_LAGS, r);
        for (int l = 1; l <= LB_LAGS; l++) q += r[l] * r[l] / (double)(n - (size_t)l);
        out->ljung_box_q = (double)n * ((double)n + 2) * q;
        out->r1 = r[1];
        for (int l = 1; l <= LB_LAGS; l++) out->r_max = fmax(out->r_max, fabs(r[l]));
        out->white = out->ljung_box_q < DIAG_LB_CHI2_999 || out->r_max < DIAG_R_WHITE;
    }
    free(e);
}

/* ---- fitting ---- */

typedef struct fit_ctx {
    diag_problem *P;
    ab_params *par;
    ab_effect_inst *fx;
    int nfx;
    const diag_target *tg;
    int nt;
    double best_f;
    double best_u[AB_EFFECT_MAX_PARAMS + 8];
    diag_result best;
    int have_best;
    /* one parameter: grid points whose results are known (the coarse pass
     * simulated them on the same model) */
    const double *known_u;
    const diag_result *known_r;
    int nknown;
} fit_ctx;

static double u_to_x(const diag_target *t, double u)
{
    if (u < 0) u = 0;
    if (u > 1) u = 1;
    return t->logscale ? t->lo * pow(t->hi / t->lo, u) : t->lo + u * (t->hi - t->lo);
}

static double x_to_u(const diag_target *t, double x)
{
    double u = t->logscale ? log(x / t->lo) / log(t->hi / t->lo) : (x - t->lo) / (t->hi - t->lo);
    return u < 0 ? 0 : u > 1 ? 1 : u;
}

static void apply(fit_ctx *c, const double *u)
{
    for (int j = 0; j < c->nt; j++) {
        const diag_target *t = &c->tg[j];
        double x = u_to_x(t, u[j]);
        if (t->vp) *ab_param_ptr(c->par, t->vp) = x;
        else c->fx[t->fx_i].p[t->fx_p] = x;
    }
}

static double objective(unsigned n, const double *u, double *grad, void *data)
{
    (void)grad;
    fit_ctx *c = data;
    apply(c, u);
    diag_result r;
    char err[256];
    if (diag_eval(c->P, c->par, c->fx, c->nfx, &r, NULL, err, sizeof err)) return 1e30;
    double f = r.rss_pa2 / (double)(r.n ? r.n : 1) / 1e10;   /* bar^2 */
    if (f < c->best_f) {
        c->best_f = f;
        memcpy(c->best_u, u, n * sizeof *u);
        c->best = r;
        c->have_best = 1;
    }
    return f;
}

#define FIT_GRID 9
#define FIT_EDGE 8 /* points in the cell where a dead zone ends */

/* One parameter: Brent's minimisation (golden section with parabolic
 * steps; R. P. Brent, Algorithms for Minimization without Derivatives,
 * 1973, ch. 5) in u on [a, b], started at the grid's best point x with its
 * neighbours w, v as the first parabola; stops when the bracket is within
 * tol of x (the xtol the multi-parameter fit uses), or after max_eval. */
static void brent_1d(fit_ctx *c, double a, double b, double x, double fx, double w, double fw, double v, double fv,
                     double tol, int max_eval)
{
    const double cg = 0.3819660112501051; /* (3 - sqrt 5) / 2 */
    double d = 0, e = b - a;
    for (int it = 0; it < max_eval; it++) {
        double m = 0.5 * (a + b), tol1 = tol, tol2 = 2 * tol1;
        if (fabs(x - m) <= tol2 - 0.5 * (b - a))
            break;
        int golden = 1;
        if (fabs(e) > tol1) {
            double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw), p = (x - v) * q - (x - w) * r;
            q = 2 * (q - r);
            if (q > 0)
                p = -p;
            else
                q = -q;
            double etemp = e;
            e = d;
            if (fabs(p) < fabs(0.5 * q * etemp) && p > q * (a - x) && p < q * (b - x)) {
                d = p / q;
                double u = x + d;
                if (u - a < tol2 || b - u < tol2)
                    d = x < m ? tol1 : -tol1;
                golden = 0;
            }
        }
        if (golden) {
            e = x < m ? b - x : a - x;
            d = cg * e;
        }
        double u = x + (fabs(d) >= tol1 ? d : d > 0 ? tol1 : -tol1);
        double fu = objective(1, &u, NULL, c);
        if (fu <= fx) {
            if (u < x)
                b = x;
            else
                a = x;
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if (u < x)
                a = u;
            else
                b = u;
            if (fu <= fw || w == x) {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if (fu <= fv || v == x || v == w) {
                v = u;
                fv = fu;
            }
        }
    }
}

/* The objective at a grid point from a known result (as objective()
 * would find it), or by a simulation. */
static double objective_grid(fit_ctx *c, double ug)
{
    for (int k = 0; k < c->nknown; k++)
        if (c->known_u[k] == ug && c->known_r[k].ok) {
            const diag_result *r = &c->known_r[k];
            double f = r->rss_pa2 / (double)(r->n ? r->n : 1) / 1e10;
            if (f < c->best_f) {
                c->best_f = f;
                c->best_u[0] = ug;
                c->best = *r;
                c->have_best = 1;
            }
            return f;
        }
    return objective(1, &ug, NULL, c);
}

static int fit_known(diag_problem *P, ab_params *par, ab_effect_inst *fx, int nfx, const diag_target *tg, int nt,
                     const double *known_u, const diag_result *known_r, int nknown, diag_result *best, char *err,
                     size_t errlen)
{
    if (nt < 1 || nt > AB_EFFECT_MAX_PARAMS + 8) { snprintf(err, errlen, "nothing to fit"); return -1; }
    fit_ctx c = {.P = P,
                 .par = par,
                 .fx = fx,
                 .nfx = nfx,
                 .tg = tg,
                 .nt = nt,
                 .best_f = INFINITY,
                 .known_u = known_u,
                 .known_r = known_r,
                 .nknown = nt == 1 ? nknown : 0};
    if (nt == 1) {
        /* a grid over the whole range (the residual need not be unimodal in
         * it), then Brent within the best point's two cells */
        double fg[FIT_GRID];
        int gb = -1;
        for (int g = 0; g < FIT_GRID; g++) {
            double ug = (double)g / (FIT_GRID - 1);
            fg[g] = objective_grid(&c, ug);
            if (fg[g] < 1e30 && (gb < 0 || fg[g] < fg[gb]))
                gb = g;
        }
        if (!c.have_best || gb < 0) {
            snprintf(err, errlen, "the model refused every value in the range");
            return -1;
        }
        const double h = 1.0 / (FIT_GRID - 1);
        /* a dead zone: the lowest grid points change nothing (a front dead
         * time shorter than the front valve's wait for the relay), so a
         * valley may hide in the cell where the change starts; searched on
         * FIT_EDGE points there when the best point is in the zone */
        int z = 0;
        double same = 1e-9 * fg[0]; /* the same trace, summed in another order */
        while (z + 1 < FIT_GRID && fabs(fg[z + 1] - fg[0]) <= same)
            z++;
        if (z > 0 && z + 1 < FIT_GRID && fg[z + 1] < 1e30 && fabs(fg[gb] - fg[0]) <= same) {
            double eb = INFINITY, ue = 0;
            for (int k = 1; k <= FIT_EDGE; k++) {
                double ug = (z + (double)k / (FIT_EDGE + 1)) * h, f = objective(1, &ug, NULL, &c);
                if (f < eb) {
                    eb = f;
                    ue = ug;
                }
            }
            if (eb < fg[gb]) {
                double he = h / (FIT_EDGE + 1), ea = ue - he, ec = ue + he;
                brent_1d(&c, ea, ec, ue, eb, ea, objective(1, &ea, NULL, &c), ec, objective(1, &ec, NULL, &c), 1e-5,
                         16);
                apply(&c, c.best_u);
                *best = c.best;
                return 0;
            }
        }
        int gw = gb > 0 ? gb - 1 : gb + 1, gv = gb < FIT_GRID - 1 ? gb + 1 : gb - 2;
        brent_1d(&c, gb > 0 ? (gb - 1) * h : 0.0, gb < FIT_GRID - 1 ? (gb + 1) * h : 1.0, gb * h, fg[gb], gw * h,
                 fg[gw], gv * h, fg[gv], 1e-4, 16);
        apply(&c, c.best_u);
        *best = c.best;
        return 0;
    }
    double u[AB_EFFECT_MAX_PARAMS + 8], lb[AB_EFFECT_MAX_PARAMS + 8], ub[AB_EFFECT_MAX_PARAMS + 8];
    for (int j = 0; j < nt; j++) {
        double x0 = tg[j].vp ? ab_param_get(par, tg[j].vp) : fx[tg[j].fx_i].p[tg[j].fx_p];
        u[j] = x_to_u(&tg[j], x0);
        lb[j] = 0;
        ub[j] = 1;
    }
    nlopt_opt o = nlopt_create(NLOPT_LN_BOBYQA, (unsigned)nt);
    if (!o) { snprintf(err, errlen, "nlopt: cannot create the optimiser"); return -1; }
    nlopt_set_initial_step1(o, 0.1);
    nlopt_set_maxeval(o, 40 * nt);
    nlopt_set_lower_bounds(o, lb);
    nlopt_set_upper_bounds(o, ub);
    nlopt_set_min_objective(o, objective, &c);
    nlopt_set_xtol_abs1(o, 1e-4);
    nlopt_set_ftol_rel(o, 1e-7);
    double f;
    nlopt_result res = nlopt_optimize(o, u, &f);
    nlopt_destroy(o);
    if (!c.have_best) { snprintf(err, errlen, "nlopt: %s; the model refused every value tried", nlopt_result_to_string(res)); return -1; }
    apply(&c, c.best_u);
    *best = c.best;
    return 0;
}

/* ---- diagnosis ---- */

int diag_fit(diag_problem *P, ab_params *par, ab_effect_inst *fx, int nfx, const diag_target *tg, int nt,
             diag_result *best, char *err, size_t errlen)
{
    return fit_known(P, par, fx, nfx, tg, nt, NULL, NULL, 0, best, err, errlen);
}

const char *diag_verdict_name(int v)
{
    return v == DIAG_ADEQUATE ? "adequate" : v == DIAG_EXPLAINED ? "explained" : "unexplained";
}

const char *diag_step_op_name(int op) { return op == 2 ? "exchange" : op > 0 ? "add" : "remove"; }

void diag_options_default(diag_options *o)
{
    *o = (diag_options){.max_effects = 3, .threads = 2, .miscalibration = 1};
}

static const char *circ_word(ab_circuit c)
{
    return c == AB_CIRCUIT_FRONT ? "front" : c == AB_CIRCUIT_REAR ? "rear" : "both";
}

void diag_cand_name(const diag_cand *c, char *buf, size_t len)
{
    if (c->vp) {
        snprintf(buf, len, "%s.%s", c->vp->section, c->vp->key);
        return;
    }
    int w = snprintf(buf, len, "%s on %s", c->fx.def->name, circ_word(c->fx.circuit));
    if (!c->fx.channels || w < 0 || (size_t)w >= len)
        return;
    /* a measured-output effect on a group: the channels of its circuit it reads */
    const char *sep = " (";
    for (int k = 0; k < AB_CH_COUNT && (size_t)w < len; k++)
        if (ab_effect_on_channel(&c->fx, k)) {
            w += snprintf(buf + w, len - (size_t)w, "%s%s", sep, ab_channel_names[k]);
            sep = "+";
        }
    if ((size_t)w < len)
        snprintf(buf + w, len - (size_t)w, ")");
}

int diag_meas_ab_channel(int k)
{
    static const int map[MEAS_NCH] = {AB_CH_FRONT, AB_CH_REAR, AB_CH_21, AB_CH_22, AB_CH_TANK_FRONT, AB_CH_TANK_REAR};
    return k >= 0 && k < MEAS_NCH ? map[k] : -1;
}

unsigned diag_cand_measured(const diag_cand *c, const measurement *m)
{
    unsigned b = 0;
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present && (c->vp || ab_effect_kind_of(c->fx.def) != AB_KIND_MEASURE ||
                                 ab_effect_on_channel(&c->fx, diag_meas_ab_channel(k))))
            b |= 1u << k;
    return b;
}

/* The base parameters a user would refit when a vehicle file is not
 * calibrated: valve orifice areas (the thesis mode's orifice_area, the
 * physical mode's inlet_area), the relay's opening pressure, the tank
 * volumes and the chamber dead volumes.  Searched a factor 3 either side
 * of the file's value (inside the documented range); in the thesis mode
 * the chamber dead volume only downwards (more volume is the effect
 * line_volume there: the same volume lumped with the chambers, so offering
 * both would be one explanation twice; in the physical mode line_volume is
 * along the line, and a larger dead volume at the chambers -- a fitting,
 * a quick-release valve -- is another explanation); the relay opening over
 * its whole documented range (it may open far earlier or later than the
 * file says). */
typedef struct calib_spec {
    const char *name;
    double down, up, up_physical;
    int thesis_only, physical_only;
} calib_spec;
static const calib_spec calib[] = {
    {"fbv.orifice_area", 3, 3, 3, 1, 0},         {"relay.orifice_area", 3, 3, 3, 1, 0},
    {"fbv.inlet_area", 3, 3, 3, 0, 1},           {"relay.inlet_area", 3, 3, 3, 0, 1},
    {"relay.threshold", 0, 0, 0, 1, 0},          {"relay.crack", 0, 0, 0, 0, 1},
    {"supply.tank_volume_front", 3, 3, 3, 0, 0}, {"supply.tank_volume_rear", 3, 3, 3, 0, 0},
    {"front_chamber.volume0", 3, 1, 3, 0, 0},    {"rear_chamber.volume0", 3, 1, 3, 0, 0},
};

/* Whether the model accepts candidate cd at its start values (the
 * effect's defaults); if not, its fitted parameters are moved halfway
 * towards the low end of their ranges, up to four times (0.5 L of
 * line_volume puts the thesis prototype's P_st below its relay threshold;
 * 0.25 L does not).  1: accepted, cd holds the start values. */
static int cand_start(ab_model *m, const ab_params *par, ab_mode mode, diag_cand *cd)
{
    char err[256];
    const ab_effect_def *d = cd->fx.def;
    for (int t = 0; t <= 4; t++) {
        if (ab_model_init(m, par, mode, &cd->fx, 1, err, sizeof err) == 0)
            return 1;
        for (int j = 0; j < d->n_params; j++)
            if (ab_effect_param_fitted(d, j, mode)) {
                double lo, hi;
                ab_effect_fit_range(d, j, mode, &lo, &hi);
                cd->fx.p[j] = lo + 0.5 * (cd->fx.p[j] - lo);
            }
    }
    return 0;
}

/* A candidate's start value of parameter j: its default, inside the range
 * a fit searches where it is fitted, else inside its valid range. */
static double cand_default(const ab_effect_def *d, int j, ab_mode mode)
{
    if (ab_effect_param_fitted(d, j, mode))
        return ab_effect_fit_start(d, j, mode);
    double lo, hi;
    ab_effect_param_range(d, j, mode, &lo, &hi);
    return fmin(fmax(d->params[j].def, lo), hi);
}

int diag_candidates(const ab_params *par, ab_mode mode, int miscalibration, diag_cand *out, int max)
{
    ab_model *m = malloc(sizeof *m);
    if (!m)
        return 0;
    int n = 0;
    const ab_circuit circ[3] = {AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR, AB_CIRCUIT_BOTH};
    for (int e = 0; e < ab_effect_count(); e++) {
        const ab_effect_def *d = ab_effect_at(e);
        int nfit = 0;
        for (int j = 0; j < d->n_params; j++)
            nfit += ab_effect_param_fitted(d, j, mode);
        if (!nfit) continue;
        /* measured-output effects: every circuit, on all its channels, its
         * chambers, its valve ports or both (a sensor fault is per channel
         * group); diagnose drops those that read no measured channel or the
         * same measured channels as another of the effect */
        if (ab_effect_kind_of(d) == AB_KIND_MEASURE) {
            /* all, chambers, ports, and chambers + ports (the brake-line sensors
             * without the tanks': the tank sensors are often another module) */
            const unsigned chp = 1u << AB_CH_FRONT | 1u << AB_CH_REAR, prt = 1u << AB_CH_21 | 1u << AB_CH_22;
            const unsigned groups[4] = {0, chp, prt, chp | prt};
            for (int c = 0; c < 3; c++)
                for (int g = 0; g < 4; g++) {
                    diag_cand cd;
                    memset(&cd, 0, sizeof cd);
                    cd.fx.def = d;
                    cd.fx.circuit = circ[c];
                    cd.fx.channels = groups[g];
                    for (int j = 0; j < d->n_params; j++) {
                        cd.fx.p[j] = cand_default(d, j, mode);
                    }
                    if (cand_start(m, par, mode, &cd) && n < max)
                        out[n++] = cd;
                }
            continue;
        }
        int ok[3];
        for (int c = 0; c < 3; c++) {
            diag_cand cd;
            memset(&cd, 0, sizeof cd);
            cd.fx.def = d;
            cd.fx.circuit = circ[c];
            for (int j = 0; j < d->n_params; j++) {
                cd.fx.p[j] = cand_default(d, j, mode);
            }
            ok[c] = cand_start(m, par, mode, &cd);
            /* "both" is a candidate of its own only where the effect acts on both */
            if (c == 2 && !(ok[0] && ok[1])) ok[c] = 0;
            if (ok[c] && n < max) out[n++] = cd;
        }
    }
    for (size_t i = 0; miscalibration && i < sizeof calib / sizeof calib[0]; i++) {
        if ((calib[i].thesis_only && mode != AB_MODE_THESIS) || (calib[i].physical_only && mode != AB_MODE_PHYSICAL)) continue;
        const ab_param_def *d = ab_param_find_dotted(calib[i].name);
        if (!d) continue;
        double v = ab_param_get(par, d);
        diag_cand cd;
        memset(&cd, 0, sizeof cd);
        cd.vp = d;
        cd.value = cd.vehicle_value = v;
        if (calib[i].down > 0) {
            if (!(v > 0)) continue;
            cd.lo = fmax(d->min, v / calib[i].down);
            cd.hi = fmin(d->max, v * (mode == AB_MODE_PHYSICAL ? calib[i].up_physical : calib[i].up));
        } else {
            cd.lo = d->min;
            cd.hi = d->max;
            if (strcmp(d->key, "threshold") == 0) cd.hi = fmin(d->max, par->supply_pa);   /* never above the supply */
        }
        if (!(cd.hi > cd.lo) || n >= max) continue;
        out[n++] = cd;
    }
    free(m);
    return n;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bic_of(const diag_result *r, int k)
{
    double n = (double)r->n;
    return n * log(fmax(r->rss_pa2, 1e-30) / n) + k * log(n);
}

static int cmp_rank(const void *a, const void *b)
{
    const diag_rank *x = a, *y = b;
    return (x->dbic > y->dbic) - (x->dbic < y->dbic);
}

typedef struct pair_hint { const char *a, *b, *text; } pair_hint;
static const pair_hint hints[] = {
    {"pipe_friction", "line_volume",
     "P_22 (or the relay delivery) separates them: pipe_friction makes the valve port lead the chamber, line_volume "
     "does not (the extra volume fills at the chamber's own pressure)"},
    {"transport_delay", "relay_crack",
     "P_21 against P_r separates them: a delay shifts the valve command (P_21 / P_22 late too), a later relay "
     "crack leaves P_21 on time and holds P_r back until the control pressure is higher"},
    {"line_volume", "lining_wear",
     "the push-rod stroke (HIL_Strokes on CAN, or a stroke sensor) separates them: lining wear lengthens the "
     "stroke and the choked filling at the stop; extra line volume slows the whole rise with the stroke unchanged"},
    {"line_volume", "polytropic",
     "the settled approach separates them: heat of compression speeds the rise and relaxes afterwards; extra "
     "volume slows it throughout"},
    {"leak", "line_volume", "the tank pressures separate them: a leak keeps drawing air after the chambers settle"},
};

static const char *find_hint(const char *a, const char *b)
{
    for (size_t i = 0; i < sizeof hints / sizeof hints[0]; i++)
        if ((strcmp(hints[i].a, a) == 0 && strcmp(hints[i].b, b) == 0) ||
            (strcmp(hints[i].a, b) == 0 && strcmp(hints[i].b, a) == 0))
            return hints[i].text;
    return NULL;
}

static const char *cand_kind(const diag_cand *c) { return c->vp ? c->vp->key : c->fx.def->name; }

/* ---- models built of selected items ---- */

static void set_init(diag_set *S, const ab_params *par, ab_mode mode)
{
    memset(S, 0, sizeof *S);
    S->par = *par;
    S->mode = mode;
}

/* Appends a candidate with its current values; its fitted quantities
 * become targets tg0 .. tg0+ntg-1.  0, or -1 (model full). */
static int set_add(diag_set *S, const diag_cand *c, int known)
{
    if (S->ns >= DIAG_MAX_SEL) return -1;
    diag_sel *s = &S->s[S->ns];
    memset(s, 0, sizeof *s);
    s->c = *c;
    s->known = known;
    s->tg0 = S->nt;
    if (c->vp) {
        if (S->nt >= DIAG_MAX_TG) return -1;
        S->tg[S->nt++] = (diag_target){.vp = c->vp, .lo = c->lo, .hi = c->hi, .logscale = c->lo > 0 && c->hi / c->lo >= 20};
        *ab_param_ptr(&S->par, c->vp) = c->value;
    } else {
        if (S->nfx >= AB_MAX_EFFECTS) return -1;
        const ab_effect_def *d = c->fx.def;
        int nf = 0;
        for (int j = 0; j < d->n_params; j++)
            nf += ab_effect_param_fitted(d, j, S->mode);
        if (S->nt + nf > DIAG_MAX_TG) return -1;
        S->fx[S->nfx] = c->fx;
        for (int j = 0; j < d->n_params; j++) {
            if (!ab_effect_param_fitted(d, j, S->mode))
                continue;
            double lo, hi;
            ab_effect_fit_range(d, j, S->mode, &lo, &hi);
            /* a given value the fit does not search (a known pipe_friction's
             * volume = 0, the vehicle's line) starts where a candidate would */
            if (!(S->fx[S->nfx].p[j] >= lo && S->fx[S->nfx].p[j] <= hi))
                S->fx[S->nfx].p[j] = ab_effect_fit_start(d, j, S->mode);
            S->tg[S->nt++] = (diag_target){.fx_i = S->nfx, .fx_p = j, .lo = lo, .hi = hi, .logscale = lo > 0 && hi / lo >= 20};
        }
        s->fx_index = S->nfx;
        S->nfx++;
    }
    s->ntg = S->nt - s->tg0;
    S->ns++;
    return 0;
}

/* Copies the fitted values back into the items. */
static void set_sync(diag_set *S)
{
    for (int i = 0; i < S->ns; i++) {
        diag_sel *s = &S->s[i];
        if (s->c.vp) s->c.value = ab_param_get(&S->par, s->c.vp);
        else s->c.fx = S->fx[s->fx_index];
    }
}

int diag_set_eval(diag_problem *P, const diag_set *S, diag_result *r, double *const *yhat, char *err, size_t errlen)
{
    return diag_eval(P, &S->par, S->fx, S->nfx, r, yhat, err, errlen);
}

/* Fits targets from `from` on (the others held), updates res, bic. */
static int set_fit_known(diag_problem *P, diag_set *S, int from, const double *ku, const diag_result *kr, int nk,
                         char *err, size_t errlen)
{
    if (S->nt - from < 1) {
        if (diag_set_eval(P, S, &S->res, NULL, err, errlen)) return -1;
    } else if (fit_known(P, &S->par, S->fx, S->nfx, &S->tg[from], S->nt - from, ku, kr, nk, &S->res, err, errlen)) {
        return -1;
    }
    set_sync(S);
    S->bic = bic_of(&S->res, S->nt);
    return 0;
}

static int set_fit(diag_problem *P, diag_set *S, int from, char *err, size_t errlen)
{
    return set_fit_known(P, S, from, NULL, NULL, 0, err, errlen);
}

/* The same items without item `skip` (-1: none), from the base vehicle. */
static int set_rebuild(const diag_set *S, const ab_params *base, int skip, diag_set *out)
{
    set_init(out, base, S->mode);
    for (int i = 0; i < S->ns; i++)
        if (i != skip && set_add(out, &S->s[i].c, S->s[i].known)) return -1;
    for (int i = 0, j = 0; i < S->ns; i++)
        if (i != skip) out->s[j++].rmse_after_pa = S->s[i].rmse_after_pa;
    return 0;
}

static double *target_ptr(diag_set *S, int j)
{
    const diag_target *t = &S->tg[j];
    return t->vp ? ab_param_ptr(&S->par, t->vp) : &S->fx[t->fx_i].p[t->fx_p];
}

/* Does the candidate duplicate something in the model? */
static int set_has(const diag_set *S, const diag_cand *c)
{
    for (int i = 0; i < S->ns; i++) {
        const diag_cand *s = &S->s[i].c;
        if (c->vp && s->vp == c->vp) return 1;
        if (!c->vp && !s->vp && s->fx.def == c->fx.def && (s->fx.circuit & c->fx.circuit)) return 1;
    }
    return 0;
}

/* ---- screening the candidates, two threads ---- */

/* A parallel loop: task(W, i, ctx) for i = 0 .. n-1 on the work spaces P
 * and (if given) Q, one thread each; tasks are independent and each is
 * deterministic, so which thread runs one does not change its result. */
typedef void (*task_fn)(diag_problem *W, int i, void *ctx, int main_thread);
typedef struct pfor { task_fn fn; void *ctx; int n, next; pthread_mutex_t mu; } pfor;
typedef struct pfor_worker { pfor *job; diag_problem *W; int main_thread; } pfor_worker;

static void *pfor_run(void *arg)
{
    pfor_worker *w = arg;
    for (;;) {
        pthread_mutex_lock(&w->job->mu);
        int i = w->job->next++;
        pthread_mutex_unlock(&w->job->mu);
        if (i >= w->job->n) break;
        w->job->fn(w->W, i, w->job->ctx, w->main_thread);
    }
    return NULL;
}

static void parallel_for(diag_problem *P, diag_problem *Q, int n, task_fn fn, void *ctx)
{
    pfor job = {.fn = fn, .ctx = ctx, .n = n};
    pthread_mutex_init(&job.mu, NULL);
    pfor_worker w0 = {&job, P, 1}, w1 = {&job, Q, 0};
    pthread_t th;
    int threaded = Q && n > 1 && pthread_create(&th, NULL, pfor_run, &w1) == 0;
    pfor_run(&w0);
    if (threaded) pthread_join(th, NULL);
    pthread_mutex_destroy(&job.mu);
    if (Q) { P->evals += Q->evals; Q->evals = 0; }
}


/* The ranking entry of T = S + the candidate last added to it. */
static void rank_of(const diag_set *S, const diag_set *T, long evals, diag_rank *r)
{
    r->c = T->s[T->ns - 1].c;
    r->k = T->nt - S->nt;
    r->after = T->res;
    r->evals = evals;
    r->rmse_before_pa = diag_rmse_pa(&S->res);
    r->rmse_after_pa = diag_rmse_pa(&T->res);
    r->dbic = T->bic - S->bic;
}

static void screen_one(diag_problem *P, const diag_set *S, const diag_cand *c, const double *ku, const diag_result *kr,
                       int nk, diag_rank *r, int *ok)
{
    char err[256];
    *ok = 0;
    memset(r, 0, sizeof *r);
    if (set_has(S, c)) return;
    diag_set *T = malloc(sizeof *T);
    if (!T) return;
    *T = *S;
    long e0 = P->evals;
    if (set_add(T, c, 0) == 0 && set_fit_known(P, T, S->nt, ku, kr, nk, err, sizeof err) == 0) {
        rank_of(S, T, P->evals - e0, r);
        /* it must remove 5 % of the RMSE, or -- a residual already near the
         * noise, 1.04x with a 0.8 ms shift of the front -- half of the
         * squared error above the noise */
        double b2 = r->rmse_before_pa * r->rmse_before_pa, a2 = r->rmse_after_pa * r->rmse_after_pa,
               n2 = P->noise_all_pa * P->noise_all_pa;
        r->significant =
            r->dbic < DIAG_SIGNIFICANT_DBIC && (r->rmse_after_pa < DIAG_SIGNIFICANT_RMSE * r->rmse_before_pa ||
                                                (b2 > n2 && b2 - a2 >= DIAG_SIGNIFICANT_EXCESS * (b2 - n2)));
        double gain = -INFINITY;
        for (int ph = 0; ph < DIAG_PH_N; ph++) {
            double g = S->res.rss_ph[ph] - T->res.rss_ph[ph];
            if (g > gain) { gain = g; r->phase = ph; }
        }
        *ok = 1;
    }
    free(T);
}

static int residual(diag_problem *P, const diag_set *S, double *const *yh, double *e, diag_result *r);

/* The coarse pass: an effect's own parameter at three points of its
 * fitted scale, u = 0, 1/4 and 3/4 (an effect with more fitted parameters
 * moves its first, the others stay at their start values: the fit moves
 * them, ab_effect_fit_start), a base
 * parameter at four: both ends and 1/32 either side of its value in S (or
 * half the way to an end that is nearer).  Its value is known and inside
 * the range, so the near points give the local derivative, the score test
 * of the parameter: a relay that opens a little later than the file says
 * is a small shift of the rear, which the trace of a far step (a threshold
 * near the supply) does not resemble.  Each is read as a step from
 * S: with e the residual of S and d the change of the model trace the
 * step makes, the best part alpha in [0, 1] of that step is
 * alpha = d.e / d.d (linearised), which removes 2 alpha d.e - alpha^2 d.d
 * of the squared error (alpha = 1 is the point itself).  The best point
 * is the candidate's coarse score: 3-4 simulations instead of the ~20 of
 * a fit.  A small true size still scores (a leak of 0.1 mm2 under the
 * point at 0.5 mm2), and u = 0 covers a change below the vehicle's value
 * when S sits inside the range (a relay opening earlier than the file's
 * crack pressure).  It only has to put the candidates that explain the
 * residual ahead of those that do not; the best are then fitted.  The
 * score-test points may be extrapolated up to alpha = DIAG_COARSE_EXTRAP
 * (1/8 of the range): 1/32 is a local slope, not a size. */
#define DIAG_COARSE_MAX 4
#define DIAG_COARSE_EXTRAP 4.0
/* What the coarse pass keeps of a candidate across the steps: its effect
 * at u = 0 changed nothing (a leak of 0: not simulated there again), and
 * each simulated point's change of the residual d (float: a score, not a
 * fit), for the later steps' linear re-scoring (coarse_restale). */
typedef struct coarse_mem {
    unsigned char neutral0;
    long set_id; /* the screen that simulated the points (screen_ctx) */
    int np;      /* points kept (0: none) */
    double u[DIAG_COARSE_MAX], uc;
    unsigned char score_pt[DIAG_COARSE_MAX];
    float *d[DIAG_COARSE_MAX]; /* n_total values each */
    diag_result res[DIAG_COARSE_MAX];
} coarse_mem;

static void coarse_mem_free(coarse_mem *cm, int n)
{
    for (int i = 0; i < n; i++)
        for (int g = 0; g < DIAG_COARSE_MAX; g++) {
            free(cm[i].d[g]);
            cm[i].d[g] = NULL;
        }
}

/* The best part a in [0, amax] of a step d from S (d.e = de, d.d = dd):
 * the squared error left, with a. */
static double coarse_score(double rss_s, double de, double dd, double amax, double *a)
{
    *a = dd > 0 ? fmin(fmax(de / dd, 0.0), amax) : 0.0;
    return fmax(rss_s - 2 * *a * de + *a * *a * dd, 0.0);
}

/* A coarse rank: T (S and the candidate) with the candidate's targets at
 * best_u and the coarse result res (its rss the linearised score). */
static void coarse_rank(const diag_set *S, diag_set *T, double best_u, const diag_result *res, long evals, diag_rank *r)
{
    *target_ptr(T, S->nt) = u_to_x(&T->tg[S->nt], best_u);
    set_sync(T);
    T->res = *res;
    T->bic = bic_of(&T->res, T->nt);
    rank_of(S, T, evals, r);
    r->coarse = 1;
}

static void coarse_one(diag_problem *P, const diag_set *S, const double *eS, const diag_cand *c, diag_rank *r, int *ok,
                       coarse_mem *cm)
{
    unsigned char *neutral0 = &cm->neutral0;
    cm->np = 0;
    *ok = 0;
    memset(r, 0, sizeof *r);
    if (set_has(S, c))
        return;
    size_t N = P->n_total;
    diag_set *T = malloc(sizeof *T);
    double *e = malloc(N * sizeof *e), *yh[MEAS_NCH];
    int have_yh = yh_alloc(P, yh) == 0;
    long e0 = P->evals;
    double best_u = NAN, best_rss = INFINITY;
    diag_result best;
    memset(&best, 0, sizeof best);
    /* a measured-output effect without states and step memory changes each
     * reading by itself (effect.h): scored on S's readings, no simulation */
    int pointwise = !c->vp && ab_effect_kind_of(c->fx.def) == AB_KIND_MEASURE && c->fx.def->n_states == 0 &&
                    c->fx.def->n_mem == 0 && !c->fx.def->step;
    if (!T || !e || !have_yh) {
        free(T);
        free(e);
        if (have_yh)
            yh_free(yh);
        return;
    }
    {
        *T = *S;
        double pts[DIAG_COARSE_MAX] = {0.0, 0.25, 0.75}, uc = 0;
        int np = 3;
        int added = set_add(T, c, 0) == 0;
        if (added && !c->vp && T->nt > S->nt)
            uc = x_to_u(&T->tg[S->nt], T->fx[T->tg[S->nt].fx_i].p[T->tg[S->nt].fx_p]);
        if (added && c->vp) {
            uc = x_to_u(&T->tg[S->nt], ab_param_get(&S->par, c->vp));
            double cand_u[4] = {0.0, uc - fmin(1.0 / 32, 0.5 * uc), uc + fmin(1.0 / 32, 0.5 * (1 - uc)), 1.0};
            np = 0;
            for (int g = 0; g < 4; g++) {
                double u = fmin(fmax(cand_u[g], 0.0), 1.0);
                int dup = fabs(u - uc) < 1e-9;
                for (int h = 0; h < np; h++)
                    dup |= fabs(u - pts[h]) < 1e-9;
                if (!dup)
                    pts[np++] = u;
            }
        }
        if (T->ns > S->ns)
            for (int g = 0; g < np; g++) {
                double u = pts[g];
                if (u == 0.0 && !c->vp && *neutral0)
                    continue; /* known: the effect at u = 0 is no effect */
                *target_ptr(T, S->nt) = u_to_x(&T->tg[S->nt], u);
                diag_result res;
                double de = 0, dd = 0;
                if (pointwise) {
                    /* a reading's error without states or memory: applied to the
                     * model's readings of S as the model would apply it last in
                     * its chain (t0 held: a coarse score) */
                    const ab_effect_inst *fi = &T->fx[T->nfx - 1];
                    size_t at = 0;
                    for (int k = 0; k < MEAS_NCH; k++) {
                        const meas_channel *mc = &P->m->ch[k];
                        if (!mc->present)
                            continue;
                        int abk = diag_meas_ab_channel(k);
                        int on = ab_effect_on_channel(fi, abk);
                        for (size_t i = 0; i < mc->n; i++, at++) {
                            if (!on)
                                continue;
                            double y = mc->p_pa[i] - eS[at], v = y;
                            fi->def->measure(fi, P->model, abk, mc->t_s[i], NULL, NULL, &v);
                            double d = v - y;
                            de += d * eS[at];
                            dd += d * d;
                        }
                    }
                    res = S->res;
                } else {
                    /* a value may have a limit its range does not show (the
                     * thesis relay's opening below P_st): halfway back towards
                     * the candidate's start (its value in S; an effect's
                     * start value, which the model accepted: diag_candidates),
                     * up to three times */
                    int bad = residual(P, T, yh, e, &res);
                    for (int h = 0; bad && h < 3; h++) {
                        u = 0.5 * (u + uc);
                        *target_ptr(T, S->nt) = u_to_x(&T->tg[S->nt], u);
                        bad = residual(P, T, yh, e, &res);
                    }
                    if (bad)
                        continue;
                    for (size_t i = 0; i < N; i++) {
                        double d = eS[i] - e[i];
                        de += d * eS[i];
                        dd += d * d;
                    }
                    if (u == 0.0 && !c->vp && dd == 0.0)
                        *neutral0 = 1; /* skipped at the next steps */
                    int q = cm->np;
                    if (!cm->d[q])
                        cm->d[q] = malloc(N * sizeof *cm->d[q]);
                    if (cm->d[q]) {
                        for (size_t i = 0; i < N; i++)
                            cm->d[q][i] = (float)(eS[i] - e[i]);
                        cm->u[q] = u;
                        cm->score_pt[q] = c->vp && u > 0.0 && u < 1.0;
                        cm->res[q] = res;
                        cm->np++;
                    }
                }
                /* the step to the point, scaled by a in [0, 1]; a base
                 * parameter's score-test points (1/32 either side) may be
                 * extrapolated to DIAG_COARSE_EXTRAP of that: a chamber
                 * dead volume 60 % larger is 1/10 of its log range away */
                int score_pt = c->vp && u > 0.0 && u < 1.0;
                double a, rss = coarse_score(S->res.rss_pa2, de, dd, score_pt ? DIAG_COARSE_EXTRAP : 1.0, &a);
                if (rss < best_rss) {
                    best_rss = rss;
                    best = res;
                    best.rss_pa2 = rss;
                    best_u = score_pt ? fmin(fmax(uc + a * (u - uc), 0.0), 1.0) : u;
                }
            }
        cm->uc = uc;
    }
    if (!isnan(best_u)) {
        coarse_rank(S, T, best_u, &best, P->evals - e0, r);
        *ok = 1;
    }
    free(T);
    free(e);
    if (have_yh)
        yh_free(yh);
}

/* A later step's coarse score without a simulation: the points' changes d
 * kept from the step that simulated them, read against S's residual eS
 * (the linearisation about that step's model; the best of these are
 * simulated again on S, screen).  0: nothing kept. */
static int coarse_restale(const diag_problem *P, const diag_set *S, const double *eS, const diag_cand *c,
                          const coarse_mem *cm, diag_rank *r)
{
    memset(r, 0, sizeof *r);
    if (cm->np == 0 || set_has(S, c))
        return 0;
    diag_set *T = malloc(sizeof *T);
    if (!T)
        return 0;
    *T = *S;
    if (set_add(T, c, 0) != 0 || T->ns == S->ns) {
        free(T);
        return 0;
    }
    size_t N = P->n_total;
    double best_rss = INFINITY, best_u = NAN;
    int bg = 0; /* np > 0 */
    for (int g = 0; g < cm->np; g++) {
        double de = 0, dd = 0;
        for (size_t i = 0; i < N; i++) {
            double d = cm->d[g][i];
            de += d * eS[i];
            dd += d * d;
        }
        double a, rss = coarse_score(S->res.rss_pa2, de, dd, cm->score_pt[g] ? DIAG_COARSE_EXTRAP : 1.0, &a);
        if (rss < best_rss) {
            best_rss = rss;
            bg = g;
            best_u = cm->score_pt[g] ? fmin(fmax(cm->uc + a * (cm->u[g] - cm->uc), 0.0), 1.0) : cm->u[g];
        }
    }
    diag_result best = cm->res[bg];
    best.rss_pa2 = best_rss;
    coarse_rank(S, T, best_u, &best, 0, r);
    free(T);
    return 1;
}

typedef struct screen_ctx {
    const diag_set *S;
    const diag_cand *cand;
    const int *idx;   /* which candidates (NULL: all) */
    const double *eS; /* the coarse pass: the residual of S */
    coarse_mem *mem;  /* per candidate: what the coarse pass keeps across the steps */
    long set_id;      /* this screen's (its model S): kept points simulated on S have it */
    int nc, coarse;
    diag_rank *out;
    int *ok;
    diag_progress_fn progress;
    void *user;
} screen_ctx;

static void screen_task(diag_problem *W, int i, void *ctx, int main_thread)
{
    screen_ctx *j = ctx;
    const diag_cand *c = &j->cand[j->idx ? j->idx[i] : i];
    if (main_thread && j->progress) {
        char what[160];
        diag_cand_name(c, what, sizeof what);
        if (j->coarse)
            strncat(what, " (coarse)", sizeof what - strlen(what) - 1);
        j->progress(j->user, i, j->nc, what);
    }
    coarse_mem *cm = &j->mem[j->idx ? j->idx[i] : i];
    if (j->coarse) {
        coarse_one(W, j->S, j->eS, c, &j->out[i], &j->ok[i], cm);
        cm->set_id = j->set_id;
    } else if (cm->set_id == j->set_id) { /* the fit's grid points the coarse pass simulated on S */
        screen_one(W, j->S, c, cm->u, cm->res, cm->np, &j->out[i], &j->ok[i]);
    } else {
        screen_one(W, j->S, c, NULL, NULL, 0, &j->out[i], &j->ok[i]);
    }
}

/* Ranks every candidate on top of S (its own parameters only, the others
 * held): a coarse pass over all of them, then a full fit of the best
 * DIAG_SCREEN_FINE (at most DIAG_SCREEN_PER_KIND of one effect or
 * parameter, so one effect's circuits and channel groups cannot crowd the
 * others out).  out: the fitted ones, best BIC first, then the coarse
 * rest (coarse = 1: values and RMSE from the coarse pass only).  Returns
 * how many are in out (-1: out of memory). mem: per candidate, kept
 * across the steps (coarse_one).  At the first step (fresh) every
 * candidate is simulated; at the later ones each is first re-scored from
 * its kept changes against the new residual (coarse_restale: S moved by
 * the effects added since, which changes the residual much and a
 * candidate's own change little), and the best DIAG_COARSE_FRESH of those
 * and every one without kept points are simulated again on S. */
#define DIAG_SCREEN_FINE 6
#define DIAG_SCREEN_PER_KIND 2
#define DIAG_COARSE_FRESH 12
static int screen(diag_problem *P, diag_problem *Q, const diag_set *S, const diag_cand *cand, int nc, int fresh,
                  coarse_mem *mem, long set_id, diag_rank *out, diag_progress_fn progress, void *user)
{
    if (nc <= 0) return 0;
    diag_rank *tmp = malloc((size_t)nc * sizeof *tmp), *fine = malloc(DIAG_SCREEN_FINE * sizeof *fine);
    int *ok = calloc((size_t)nc, sizeof *ok), *idx = malloc((size_t)nc * sizeof *idx);
    double *eS = malloc(P->n_total * sizeof *eS), *yh[MEAS_NCH];
    int have_yh = yh_alloc(P, yh) == 0;

    diag_result rS;
    int fail = !tmp || !fine || !ok || !idx || !eS || !have_yh || residual(P, S, yh, eS, &rS);
    if (have_yh)
        yh_free(yh);
    if (fail) {
        free(tmp);
        free(fine);
        free(ok);
        free(idx);
        free(eS);
        return -1;
    }
    screen_ctx job = {.S = S,
                      .cand = cand,
                      .eS = eS,
                      .mem = mem,
                      .set_id = set_id,
                      .nc = nc,
                      .coarse = 1,
                      .out = tmp,
                      .ok = ok,
                      .progress = progress,
                      .user = user};
    if (fresh) {
        parallel_for(P, Q, nc, screen_task, &job);
    } else {
        int nre = 0, nneed = 0;
        int *re = malloc((size_t)nc * sizeof *re);
        diag_rank *t2 = malloc((size_t)nc * sizeof *t2);
        int *ok2 = calloc((size_t)nc, sizeof *ok2);
        if (!re || !t2 || !ok2) {
            free(re);
            free(t2);
            free(ok2);
            free(tmp);
            free(fine);
            free(ok);
            free(idx);
            free(eS);
            return -1;
        }
        for (int i = 0; i < nc; i++) {
            ok[i] = coarse_restale(P, S, eS, &cand[i], &mem[i], &tmp[i]);
            if (ok[i])
                re[nre++] = i;
            else
                idx[nneed++] = i;
        }
        for (int x = 1; x < nre; x++) /* best re-scored first */
            for (int y = x; y > 0 && tmp[re[y]].dbic < tmp[re[y - 1]].dbic; y--) {
                int t = re[y];
                re[y] = re[y - 1];
                re[y - 1] = t;
            }
        for (int x = 0; x < nre && x < DIAG_COARSE_FRESH; x++)
            idx[nneed++] = re[x];
        screen_ctx j2 = job;
        j2.idx = idx;
        j2.nc = nneed;
        j2.out = t2;
        j2.ok = ok2;
        parallel_for(P, Q, nneed, screen_task, &j2);
        for (int x = 0; x < nneed; x++) {
            tmp[idx[x]] = t2[x];
            ok[idx[x]] = ok2[x];
        }
        free(re);
        free(t2);
        free(ok2);
    }
    free(eS);
    int n = 0;
    for (int i = 0; i < nc; i++)
        if (ok[i]) {
            tmp[n] = tmp[i];
            idx[n++] = i;
        }
    /* coarse order (indices sorted with their ranks) */
    for (int x = 1; x < n; x++)
        for (int y = x; y > 0 && tmp[y].dbic < tmp[y - 1].dbic; y--) {
            diag_rank t = tmp[y];
            tmp[y] = tmp[y - 1];
            tmp[y - 1] = t;
            int ti = idx[y];
            idx[y] = idx[y - 1];
            idx[y - 1] = ti;
        }
    int pick[DIAG_SCREEN_FINE], pickx[DIAG_SCREEN_FINE], np = 0, taken[DIAG_MAX_CAND] = {0};
    for (int x = 0; x < n && np < DIAG_SCREEN_FINE; x++) {
        int same = 0, twin = 0;
        for (int y = 0; y < np; y++) {
            const diag_cand *a = &cand[pick[y]], *b = &cand[idx[x]];
            int kind = a->vp == b->vp && (a->vp || a->fx.def == b->fx.def);
            same += kind;
            /* the same effect on another channel group whose extra channels
             * it does not change here (a skew of a tank that holds its
             * pressure): the same explanation, not fitted twice */
            twin |= kind && tmp[x].after.rss_pa2 == tmp[pickx[y]].after.rss_pa2;
        }
        if (same >= DIAG_SCREEN_PER_KIND || twin)
            continue;
        pickx[np] = x;
        taken[x] = 1;
        pick[np++] = idx[x];
    }
    int fok[DIAG_SCREEN_FINE] = {0};
    screen_ctx fj = {.S = S,
                     .cand = cand,
                     .idx = pick,
                     .mem = mem,
                     .set_id = set_id,
                     .nc = np,
                     .out = fine,
                     .ok = fok,
                     .progress = progress,
                     .user = user};
    parallel_for(P, Q, np, screen_task, &fj);
    int m = 0;
    for (int y = 0; y < np; y++)
        if (fok[y])
            out[m++] = fine[y];
    qsort(out, (size_t)m, sizeof out[0], cmp_rank);
    for (int x = 0; x < n; x++)
        if (!taken[x])
            out[m++] = tmp[x];
    free(tmp);
    free(fine);
    free(ok);
    free(idx);
    if (progress) progress(user, nc, nc, "done");
    return m;
}

/* The joint refit of S + each of the best screened candidates. */
#define DIAG_JOINT_TOP 3
typedef struct joint_ctx { const diag_set *S; const diag_rank *rk; diag_set *T; int *ok; } joint_ctx;

static void joint_task(diag_problem *W, int i, void *ctx, int main_thread)
{
    (void)main_thread;
    joint_ctx *j = ctx;
    char err[256];
    j->T[i] = *j->S;
    j->ok[i] = set_add(&j->T[i], &j->rk[i].c, 0) == 0 && set_fit(W, &j->T[i], 0, err, sizeof err) == 0;
}

/* The backward check's refits: S without item i (known items stay). */
typedef struct back_ctx {
    const diag_set *S;
    const ab_params *base;
    diag_set *R;
    int *ok;
} back_ctx;

static void back_task(diag_problem *W, int i, void *ctx, int main_thread)
{
    (void)main_thread;
    back_ctx *b = ctx;
    char err[256];
    b->ok[i] = !b->S->s[i].known && set_rebuild(b->S, b->base, i, &b->R[i]) == 0 &&
               set_fit(W, &b->R[i], 0, err, sizeof err) == 0;
}

/* ---- uncertainty: Gauss-Newton covariance from the residual's Jacobian ---- */

static double u_of(const diag_target *t, double x) { return x_to_u(t, x); }


/* Residual at every sample of every channel into e (n_total). */
static int residual(diag_problem *P, const diag_set *S, double *const *yh, double *e, diag_result *r)
{
    char err[256];
    if (diag_set_eval(P, S, r, yh, err, sizeof err)) return -1;
    size_t u = 0;
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *c = &P->m->ch[k];
        if (!c->present) continue;
        for (size_t i = 0; i < c->n; i++) e[u++] = c->p_pa[i] - yh[k][i];
    }
    return 0;
}

/* Inverts the symmetric positive definite n x n matrix a (row-major) in
 * place by Gauss-Jordan with pivoting; -1 when singular. */
static int invert(double *a, int n)
{
    int piv[DIAG_MAX_TG];
    double b[DIAG_MAX_TG * DIAG_MAX_TG];
    for (int i = 0; i < n * n; i++) b[i] = 0;
    for (int i = 0; i < n; i++) b[i * n + i] = 1;
    double scale = 0;
    for (int i = 0; i < n; i++) scale = fmax(scale, fabs(a[i * n + i]));
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(a[r * n + c]) > fabs(a[p * n + c])) p = r;
        if (!(fabs(a[p * n + c]) > 1e-12 * scale)) return -1;
        piv[c] = p;
        for (int k = 0; k < n; k++) {
            double t = a[c * n + k]; a[c * n + k] = a[p * n + k]; a[p * n + k] = t;
            t = b[c * n + k]; b[c * n + k] = b[p * n + k]; b[p * n + k] = t;
        }
        double d = a[c * n + c];
        for (int k = 0; k < n; k++) { a[c * n + k] /= d; b[c * n + k] /= d; }
        for (int r = 0; r < n; r++) {
            if (r == c) continue;
            double f = a[r * n + c];
            for (int k = 0; k < n; k++) { a[r * n + k] -= f * a[c * n + k]; b[r * n + k] -= f * b[c * n + k]; }
        }
    }
    (void)piv;
    for (int i = 0; i < n * n; i++) a[i] = b[i];
    return 0;
}

/* J = d residual / d u by central differences of 0.5 % of the search range
 * (one-sided at a bound), one column per task (two workers when a second
 * work space is given); e0 the residual at S, S->res its result. */
typedef struct jac_scratch {
    double *ep, *em;
    double *yh[MEAS_NCH];
    diag_set *T;
    int bad;
} jac_scratch;

typedef struct jac_ctx {
    const diag_set *S;
    double *J;
    size_t N;
    jac_scratch *w[2]; /* [0] the calling thread's, [1] the second worker's */
} jac_ctx;

static void jac_task(diag_problem *W, int j, void *ctx, int main_thread)
{
    jac_ctx *c = ctx;
    jac_scratch *x = c->w[main_thread ? 0 : 1];
    const double h = 0.005;
    const diag_target *t = &c->S->tg[j];
    diag_result r;
    double u0 = u_of(t, *target_ptr((diag_set *)c->S, j)), up = fmin(1, u0 + h), um = fmax(0, u0 - h);
    *x->T = *c->S;
    *target_ptr(x->T, j) = u_to_x(t, up);
    if (residual(W, x->T, x->yh, x->ep, &r)) {
        x->bad = 1;
        return;
    }
    *x->T = *c->S;
    *target_ptr(x->T, j) = u_to_x(t, um);
    if (residual(W, x->T, x->yh, x->em, &r)) {
        x->bad = 1;
        return;
    }
    for (size_t i = 0; i < c->N; i++)
        c->J[(size_t)j * c->N + i] = (x->ep[i] - x->em[i]) / (up - um);
}

static int jacobian(diag_problem *P, diag_problem *Q, diag_set *S, double *J, double *e0, jac_scratch *w)
{
    if (residual(P, S, w[0].yh, e0, &S->res)) /* S's residual at P's step */
        return -1;
    w[0].bad = w[1].bad = 0;
    jac_ctx c = {.S = S, .J = J, .N = P->n_total, .w = {&w[0], &w[1]}};
    parallel_for(P, Q, S->nt, jac_task, &c);
    return w[0].bad || w[1].bad ? -1 : 0;
}

static void jac_scratch_free(jac_scratch *x)
{
    free(x->ep);
    free(x->em);
    free(x->T);
    yh_free(x->yh);
}

static int jac_scratch_alloc(const diag_problem *P, jac_scratch *x)
{
    memset(x, 0, sizeof *x);
    x->ep = malloc(P->n_total * sizeof *x->ep);
    x->em = malloc(P->n_total * sizeof *x->em);
    x->T = malloc(sizeof *x->T);
    if (!x->ep || !x->em || !x->T || yh_alloc(P, x->yh)) {
        jac_scratch_free(x);
        return -1;
    }
    return 0;
}

static void normal_matrix(const double *J, int p, size_t N, double *A)
{
    for (int a = 0; a < p; a++)
        for (int b = 0; b <= a; b++) {
            double s = 0;
            for (size_t i = 0; i < N; i++) s += J[(size_t)a * N + i] * J[(size_t)b * N + i];
            A[a * p + b] = A[b * p + a] = s;
        }
}

/* The derivative-free fit stops within ~1e-4 of the range (at the
 * selection's step); one Gauss-Newton step, u -= (J'J)^-1 J'e (kept only
 * when the squared error falls), takes it to the optimum the intervals are
 * centred on (at the fine step the shift is a fraction of the interval).  Then the
 * covariance: the sandwich (J'J)^-1 Omega (J'J)^-1 with Omega from blocks of
 * DIAG_HAC_BLOCK_S (block_omega: a residual that is not white noise -- a
 * structure the model lacks, another implementation's physics -- counts
 * with its correlation), never below the white-noise Gauss-Newton
 * covariance s^2 (J'J)^-1, s^2 = RSS / (N - p).  95 % intervals u +- t sigma_u,
 * t of Student with (blocks - p) degrees of freedom, mapped to the
 * parameter (asymmetric on a log scale), clipped to the range. */
/* The sandwich's meat from time blocks: G_b = sum of J_i e_i over the
 * samples of every channel in block b (DIAG_HAC_BLOCK_S long), omega =
 * nb / (nb - p) sum_b G_b G_b' (nb: blocks holding samples).  A residual
 * correlated within a block (and across channels at the same time) counts
 * as it is, not as independent samples.  0, or -1 (out of memory, or no
 * more blocks than parameters). */
static int block_omega(const diag_problem *P, const double *J, const double *e, int p, double *omega, int *nb_out)
{
    const double block_s = DIAG_HAC_BLOCK_S;
    size_t N = P->n_total, nb = (size_t)((P->t_last_s - P->t_first_s) / block_s) + 2;
    double *G = calloc(nb * (size_t)p, sizeof *G);
    unsigned char *used = calloc(nb, 1);
    int rc = -1;
    if (!G || !used)
        goto out;
    size_t u = 0;
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *c = &P->m->ch[k];
        if (!c->present)
            continue;
        for (size_t i = 0; i < c->n; i++, u++) {
            double x = (c->t_s[i] - P->t_first_s) / block_s;
            size_t b = x <= 0 ? 0 : (size_t)x;
            if (b >= nb)
                b = nb - 1;
            used[b] = 1;
            for (int a = 0; a < p; a++)
                G[b * (size_t)p + (size_t)a] += J[(size_t)a * N + u] * e[u];
        }
    }
    int n = 0;
    for (int a = 0; a < p * p; a++)
        omega[a] = 0;
    for (size_t b = 0; b < nb; b++) {
        n += used[b];
        for (int a = 0; a < p; a++)
            for (int q = 0; q < p; q++)
                omega[a * p + q] += G[b * (size_t)p + (size_t)a] * G[b * (size_t)p + (size_t)q];
    }
    *nb_out = n;
    if (n > p) {
        for (int a = 0; a < p * p; a++)
            omega[a] *= (double)n / (double)(n - p);
        rc = 0;
    }
out:
    free(G);
    free(used);
    return rc;
}

/* The two-sided 95 % point of Student's t with nu degrees of freedom
 * (Cornish-Fisher expansion about 1.96; 2.086 at nu = 20, exact to 1e-3
 * from nu = 5). */
static double t975(double nu)
{
    const double z = 1.959964;
    if (!(nu >= 1))
        nu = 1;
    return z + (z * z * z + z) / (4 * nu) + (5 * pow(z, 5) + 16 * z * z * z + 3 * z) / (96 * nu * nu);
}


void diag_estimate(diag_problem *P, diag_problem *Q, diag_set *S, diag_est *est, double (*corr)[DIAG_MAX_TG])
{
    int p = S->nt;
    size_t N = P->n_total;
    for (int j = 0; j < p; j++) {
        est[j].sigma = NAN;
        for (int i = 0; i < p; i++) corr[j][i] = NAN;
    }
    if (p == 0) return;
    double *J = malloc((size_t)p * N * sizeof *J), *e0 = malloc(N * sizeof *e0);
    jac_scratch w[2];
    memset(w, 0, sizeof w);
    int fail = !J || !e0 || jac_scratch_alloc(P, &w[0]);
    if (Q && !fail && jac_scratch_alloc(P, &w[1]))
        Q = NULL;
    diag_set *U = malloc(sizeof *U);
    fail |= U == NULL;
    char err[256];
    double A[DIAG_MAX_TG * DIAG_MAX_TG];
    int have_a = 0;
    for (int it = 0; it < 2 && !fail; it++) {
        if (jacobian(P, Q, S, J, e0, w)) {
            fail = 1;
            break;
        }
        S->bic = bic_of(&S->res, S->nt);
        normal_matrix(J, p, N, A);
        have_a = 1;
        if (it == 1)
            break;
        double g[DIAG_MAX_TG], Ai[DIAG_MAX_TG * DIAG_MAX_TG];
        memcpy(Ai, A, sizeof(double) * (size_t)(p * p));
        if (invert(Ai, p)) break;
        for (int a = 0; a < p; a++) {
            double sg = 0;
            for (size_t i = 0; i < N; i++) sg += J[(size_t)a * N + i] * e0[i];
            g[a] = sg;
        }
        *U = *S;
        for (int a = 0; a < p; a++) {
            double d = 0;
            for (int b = 0; b < p; b++) d -= Ai[a * p + b] * g[b];
            const diag_target *t = &S->tg[a];
            *target_ptr(U, a) = u_to_x(t, u_of(t, *target_ptr(S, a)) + d);
        }
        if (diag_set_eval(P, U, &U->res, NULL, err, sizeof err) || !(U->res.rss_pa2 < S->res.rss_pa2)) break;
        set_sync(U);
        U->bic = bic_of(&U->res, U->nt);
        *S = *U;
    }
    if (!fail && have_a) {
        double s2 = S->res.rss_pa2 / (double)(N > (size_t)p ? N - (size_t)p : 1);
        double Ai[DIAG_MAX_TG * DIAG_MAX_TG], om[DIAG_MAX_TG * DIAG_MAX_TG], V[DIAG_MAX_TG * DIAG_MAX_TG];
        memcpy(Ai, A, sizeof(double) * (size_t)(p * p));
        int nb = 0;
        if (invert(Ai, p) == 0) {
            int hac = block_omega(P, J, e0, p, om, &nb) == 0;
            for (int j = 0; j < p; j++)
                for (int i = 0; i < p; i++) {
                    double v = 0;
                    for (int a = 0; hac && a < p; a++)
                        for (int c = 0; c < p; c++)
                            v += Ai[j * p + a] * om[a * p + c] * Ai[c * p + i];
                    V[j * p + i] = hac ? v : s2 * Ai[j * p + i];
                }
            /* never narrower than white noise alone: scale row and column j up
             * (the correlations stay those of the sandwich) */
            double f[DIAG_MAX_TG];
            for (int j = 0; j < p; j++)
                f[j] = V[j * p + j] < s2 * Ai[j * p + j] ? sqrt(s2 * Ai[j * p + j] / fmax(V[j * p + j], 1e-300)) : 1.0;
            for (int j = 0; j < p; j++)
                for (int i = 0; i < p; i++)
                    V[j * p + i] *= f[j] * f[i];
            double tq = hac ? t975((double)(nb - p)) : 1.959964;
            for (int j = 0; j < p; j++) {
                diag_est *e = &est[j];
                const diag_target *t = &S->tg[j];
                double x = *target_ptr(S, j);
                double su = sqrt(fmax(V[j * p + j], 0));
                double u0 = u_of(t, x);
                double dxdu = t->logscale ? x * log(t->hi / t->lo) : t->hi - t->lo;
                e->sigma = su * dxdu;
                e->ci_lo = u_to_x(t, u0 - tq * su);
                e->ci_hi = u_to_x(t, u0 + tq * su);
                for (int i = 0; i < p; i++)
                    corr[j][i] = V[j * p + i] / sqrt(fmax(V[j * p + j] * V[i * p + i], 1e-300));
            }
        }
    }
    for (int j = 0; j < p; j++) {
        diag_est *e = &est[j];
        const diag_target *t = &S->tg[j];
        e->value = *target_ptr(S, j);
        e->lo = t->lo;
        e->hi = t->hi;
        double u = u_of(t, e->value);
        /* an effect's further parameter at a lower end of 0 is at a physical
         * limit (a smooth wall: pipe_friction's roughness), not a search bound */
        int zero_floor = !t->vp && t->lo == 0.0 && j > 0 && !S->tg[j - 1].vp && S->tg[j - 1].fx_i == t->fx_i;
        e->at_bound = (u < DIAG_AT_BOUND_U && !zero_floor) || u > 1 - DIAG_AT_BOUND_U;
        if (!isfinite(e->sigma)) { e->ci_lo = t->lo; e->ci_hi = t->hi; }
    }
    free(J);
    free(e0);
    free(U);
    jac_scratch_free(&w[0]);
    jac_scratch_free(&w[1]);
}

/* Residual whiteness and the lag-1 autocorrelation of the final model. */
static int final_metrics(diag_problem *P, diag_report *rep, char *err, size_t errlen)
{
    double *yh[MEAS_NCH] = {0};
    int fail = 0;
    if (yh_alloc(P, yh))
        fail = 1;
    diag_result r;
    if (fail || diag_set_eval(P, &rep->final, &r, yh, err, errlen)) {
        if (fail) snprintf(err, errlen, "out of memory");
        yh_free(yh);
        return -1;
    }
    rep->all_white = 1;
    double r1s = 0;
    size_t n1 = 0;
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!P->m->ch[k].present) continue;
        diag_metrics mt;
        diag_channel_metrics(P, k, yh[k], r.t0_s, &mt);
        rep->q[k] = mt.ljung_box_q;
        rep->white[k] = mt.white;
        rep->rmse_ch_pa[k] = mt.rmse_pa;
        rep->all_white &= rep->white[k];
        r1s += mt.r1 * (double)P->m->ch[k].n;
        n1 += P->m->ch[k].n;
    }
    rep->r1 = n1 ? r1s / (double)n1 : 0;
    yh_free(yh);
    return 0;
}

/* The residual of S on every recorded channel: its lag-1 autocorrelation
 * (mean over channels, weighted by samples) and whether every channel's is
 * white (diag_metrics.white).  -1 if S cannot be evaluated. */
static int set_residual(diag_problem *P, const diag_set *S, double *r1, int *white)
{
    double *yh[MEAS_NCH] = {0}, r1s = 0;
    size_t n1 = 0;
    int fail = 0;
    *r1 = 0;
    *white = 1;
    if (yh_alloc(P, yh))
        fail = 1;
    diag_result r;
    char err[256];
    if (!fail && diag_set_eval(P, S, &r, yh, err, sizeof err) == 0) {
        for (int k = 0; k < MEAS_NCH; k++) {
            if (!P->m->ch[k].present) continue;
            diag_metrics mt;
            diag_channel_metrics(P, k, yh[k], r.t0_s, &mt);
            r1s += mt.r1 * (double)P->m->ch[k].n;
            n1 += P->m->ch[k].n;
            *white &= mt.white;
        }
    } else {
        fail = 1;
    }
    yh_free(yh);
    *r1 = n1 ? r1s / (double)n1 : 0;
    return fail ? -1 : 0;
}

double diag_residual_r1(diag_problem *P, const diag_set *S)
{
    double r1;
    int white;
    (void)set_residual(P, S, &r1, &white);
    return r1;
}

/* Which output tells two fitted models apart (RMS difference). */
static void separate(diag_problem *P, const diag_set *A, const diag_set *B, diag_report *rep)
{
    char err[256];
    double *ta[MEAS_NCH];
    int fail = 0;
    for (int k = 0; k < MEAS_NCH; k++) { ta[k] = malloc(P->cap * sizeof(double)); fail |= ta[k] == NULL; }
    double t0a = 0, t0b = 0;
    if (!fail && simulate(P, &A->par, A->fx, A->nfx, &t0a, err, sizeof err) == 0) {
        size_t na = P->ntr;
        for (int k = 0; k < MEAS_NCH; k++) memcpy(ta[k], P->tr[k], na * sizeof(double));
        if (simulate(P, &B->par, B->fx, B->nfx, &t0b, err, sizeof err) == 0) {
            size_t nb = P->ntr < na ? P->ntr : na;
            double best = -1;
            for (int k = 0; k < MEAS_NCH; k++) {
                double s = 0;
                size_t cnt = 0;
                for (size_t i = 0; i < nb; i++) {
                    double t = t0a + (double)i * P->dt_s;
                    if (t < P->t_first_s || t > P->t_last_s) continue;
                    double d = ta[k][i] - trace_at(P, k, t - t0b);
                    s += d * d;
                    cnt++;
                }
                double rms = cnt ? sqrt(s / (double)cnt) : 0;
                double score = rms * (P->m->ch[k].present ? 0.5 : 1.0);   /* prefer a channel not yet measured */
                if (score > best) { best = score; rep->sep_channel = k; rep->sep_rms_pa = rms; }
            }
            rep->sep_measured = rep->sep_channel >= 0 && P->m->ch[rep->sep_channel].present;
        }
    }
    for (int k = 0; k < MEAS_NCH; k++) free(ta[k]);
}

/* Is every channel's residual of S white (diag_metrics.white)? */
static int set_white(diag_problem *P, const diag_set *S)
{
    double r1;
    int white;
    (void)set_residual(P, S, &r1, &white);
    return white;
}

static int n_selected(const diag_set *S)
{
    int n = 0;
    for (int i = 0; i < S->ns; i++) n += !S->s[i].known;
    return n;
}

/* ---- the selection: forward steps, the backward check, exchanges ---- */

typedef struct sel_ctx {
    diag_problem *P, *Q;
    const diag_cand *cand;
    int nc;
    coarse_mem *cmem;
    diag_rank *rk;
    const diag_options *opt;
    diag_report *rep;
    diag_set *R; /* scratch */
    diag_progress_fn progress;
    void *user;
    double floor_pa;
    long screen_id; /* counts the screens (coarse_mem.set_id) */
} sel_ctx;

/* One forward step on top of S: the screen, the best few refitted jointly
 * with everything in S (a greedy screen with the earlier values held can
 * prefer a stand-in that the joint fit does not need); T: the best joint
 * model by BIC, its last item the addition; st: an add step with the
 * alternatives (the other joint fits, best first).  Returns 1 with a step,
 * 0 none that pays for itself, -1 out of memory. nrk: the ranking's size. */
static int forward_step(sel_ctx *x, const diag_set *S, int fresh, diag_set *T, diag_step *st, int *nrk)
{
    diag_rank *rk = x->rk;
    int n = screen(x->P, x->Q, S, x->cand, x->nc, fresh, x->cmem, ++x->screen_id, rk, x->progress, x->user);
    *nrk = n < 0 ? 0 : n;
    if (n < 0)
        return -1;
    if (n == 0 || !rk[0].significant)
        return 0;
    int nj = 0;
    while (nj < n && nj < DIAG_JOINT_TOP && rk[nj].significant)
        nj++;
    diag_set *J = malloc((size_t)nj * sizeof *J);
    int jok[DIAG_JOINT_TOP] = {0};
    if (!J)
        return -1;
    joint_ctx jc = {.S = S, .rk = rk, .T = J, .ok = jok};
    parallel_for(x->P, x->Q, nj, joint_task, &jc);
    int bj = -1;
    for (int j = 0; j < nj; j++)
        if (jok[j] && (bj < 0 || J[j].bic < J[bj].bic))
            bj = j;
    int order[DIAG_JOINT_TOP], no = 0;
    for (int j = 0; j < nj; j++)
        if (j != bj && jok[j])
            order[no++] = j;
    for (int a = 1; a < no; a++)
        for (int y = a; y > 0 && J[order[y]].bic < J[order[y - 1]].bic; y--) {
            int t = order[y];
            order[y] = order[y - 1];
            order[y - 1] = t;
        }
    if (bj < 0) {
        free(J);
        return 0;
    }
    *T = J[bj];
    if (bj > 0) { /* the pick changed: it leads the ranking of this step */
        diag_rank t = rk[bj];
        memmove(&rk[1], &rk[0], (size_t)bj * sizeof rk[0]);
        rk[0] = t;
    }
    if (T->bic > S->bic + DIAG_SIGNIFICANT_DBIC) { /* the joint refit lost it */
        free(J);
        return 0;
    }
    T->s[T->ns - 1].rmse_after_pa = diag_rmse_pa(&T->res);
    memset(st, 0, sizeof *st);
    st->op = +1;
    st->c = T->s[T->ns - 1].c;
    st->model = *T;
    st->rmse_pa = diag_rmse_pa(&T->res);
    st->bic = T->bic;
    if (no && diag_rmse_pa(&J[order[0]].res) <= DIAG_AMBIGUOUS_RMSE * st->rmse_pa) {
        st->ambiguous = 1;
        st->alt = J[order[0]].s[J[order[0]].ns - 1].c;
        st->alt_rmse_pa = diag_rmse_pa(&J[order[0]].res);
        for (int a = 0; a < no && a < 2; a++)
            if (diag_rmse_pa(&J[order[a]].res) <= DIAG_AMBIGUOUS_RMSE * st->rmse_pa)
                st->alts[st->nalt++] = J[order[a]].s[J[order[a]].ns - 1].c;
    }
    free(J);
    return 1;
}

/* The first ambiguous step: the two alternatives on top of the same model,
 * the measurement that separates them. */
static void note_ambiguous(sel_ctx *x, const diag_set *S, const diag_step *st, const diag_cand *pick)
{
    diag_report *rep = x->rep;
    if (!st->ambiguous || rep->amb_step >= 0)
        return;
    rep->ambiguous = 1;
    rep->amb_step = rep->nsteps;
    *x->R = *S;
    diag_set *Aset = malloc(sizeof *Aset);
    if (Aset && set_add(x->R, &st->alt, 0) == 0) {
        *Aset = *S;
        if (set_add(Aset, pick, 0) == 0)
            separate(x->P, Aset, x->R, rep);
    }
    free(Aset);
    rep->hint = find_hint(cand_kind(pick), cand_kind(&st->alt));
}

static int above_floor(sel_ctx *x, const diag_set *S)
{
    return diag_rmse_pa(&S->res) > x->floor_pa || !set_white(x->P, S);
}

/* Forward selection: while the residual is above the noise floor or
 * structured, and the best candidate pays for itself. */
static int select_forward(sel_ctx *x, diag_set *S, diag_set *T, char *err, size_t errlen)
{
    diag_report *rep = x->rep;
    while (n_selected(S) < x->opt->max_effects && rep->nsteps < DIAG_MAX_STEPS && above_floor(x, S)) {
        diag_step *st = &rep->steps[rep->nsteps];
        int nrk, fresh = rep->nsteps == 0, f = forward_step(x, S, fresh, T, st, &nrk);
        if (f < 0) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        if (fresh) {
            memcpy(rep->r, x->rk, (size_t)nrk * sizeof *x->rk);
            rep->n = nrk;
        }
        if (f == 0)
            break;
        note_ambiguous(x, S, st, &x->rk[0].c);
        rep->nsteps++;
        *S = *T;
    }
    return 0;
}

/* Backward check: does every selected item still pay for itself?  The
 * model without each item is refitted (in parallel); the first in
 * selection order whose removal the BIC accepts goes, and again.
 * Returns how many went (-1: out of memory). */
static int select_backward(sel_ctx *x, diag_set *S, char *err, size_t errlen)
{
    diag_report *rep = x->rep;
    int removed = 0;
    for (int changed = 1; changed && n_selected(S) >= 2 && rep->nsteps < DIAG_MAX_STEPS;) {
        changed = 0;
        diag_set *B = malloc((size_t)S->ns * sizeof *B);
        int bok[DIAG_MAX_SEL] = {0};
        if (!B) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        back_ctx bc = {.S = S, .base = &x->P->par, .R = B, .ok = bok};
        parallel_for(x->P, x->Q, S->ns, back_task, &bc);
        for (int i = 0; i < S->ns && !changed; i++) {
            if (!bok[i] || !(B[i].bic < S->bic - DIAG_SIGNIFICANT_DBIC))
                continue;
            diag_step *st = &rep->steps[rep->nsteps++];
            memset(st, 0, sizeof *st);
            st->op = -1;
            st->c = S->s[i].c;
            st->model = B[i];
            st->rmse_pa = diag_rmse_pa(&B[i].res);
            st->bic = B[i].bic;
            *S = B[i];
            changed = 1;
            removed++;
        }
        free(B);
    }
    return removed;
}

/* Exchanges, while the residual stays above the floor: each selected item
 * in turn is taken out, the model without it refitted, and the best
 * addition to that (a forward step, the coarse pass re-scored) put in its
 * place when the BIC then falls by more than DIAG_SIGNIFICANT_DBIC.  A
 * greedy first step can take one explanation of two effects (a line volume
 * on both circuits for worn front linings and a rear leak) that the later
 * steps only patch; the exchange lets the second effect's evidence choose
 * the first again.  Returns how many were exchanged (-1: out of memory). */
static int select_exchange(sel_ctx *x, diag_set *S, diag_set *T, char *err, size_t errlen)
{
    diag_report *rep = x->rep;
    int swapped = 0;
    diag_set *W = malloc(sizeof *W);
    if (!W) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (int i = 0; i < S->ns && n_selected(S) >= 2 && rep->nsteps < DIAG_MAX_STEPS && above_floor(x, S); i++) {
        if (S->s[i].known)
            continue;
        char e2[256];
        if (set_rebuild(S, &x->P->par, i, W) || set_fit(x->P, W, 0, e2, sizeof e2))
            continue;
        diag_step *st = &rep->steps[rep->nsteps];
        int nrk, f = forward_step(x, W, 0, T, st, &nrk);
        if (f < 0) {
            free(W);
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        const diag_cand *in = &T->s[T->ns - 1].c, *out = &S->s[i].c;
        int same = in->vp == out->vp && (in->vp || (in->fx.def == out->fx.def && in->fx.circuit == out->fx.circuit &&
                                                    in->fx.channels == out->fx.channels));
        if (f == 0 || same || !(T->bic < S->bic - DIAG_SIGNIFICANT_DBIC))
            continue;
        st->op = 2;
        st->out = *out;
        note_ambiguous(x, W, st, &x->rk[0].c);
        rep->nsteps++;
        *S = *T;
        swapped++;
        i = -1; /* the new set from its first item */
    }
    free(W);
    return swapped;
}

/* Forward, backward; then, while the residual is above the floor,
 * exchanges and again (at most DIAG_EXCHANGE_ROUNDS). */
#define DIAG_EXCHANGE_ROUNDS 2
static int select_all(sel_ctx *x, diag_set *S, diag_set *T, char *err, size_t errlen)
{
    for (int round = 0;; round++) {
        if (select_forward(x, S, T, err, errlen) || select_backward(x, S, err, errlen) < 0)
            return -1;
        if (round >= DIAG_EXCHANGE_ROUNDS || !above_floor(x, S))
            return 0;
        int sw = select_exchange(x, S, T, err, errlen);
        if (sw < 0)
            return -1;
        if (sw == 0)
            return 0;
    }
}

int diag_diagnose(diag_problem *P, diag_report *rep, diag_progress_fn progress, void *user, char *err, size_t errlen)
{
    diag_options o;
    diag_options_default(&o);
    o.miscalibration = 0;   /* the registry's effects only, as before the options existed */
    return diag_diagnose_opt(P, &o, rep, progress, user, err, errlen);
}

int diag_diagnose_opt(diag_problem *P, const diag_options *opt_in, diag_report *rep, diag_progress_fn progress, void *user,
                      char *err, size_t errlen)
{
    double t_start = now_s();
    long ev0 = P->evals;
    diag_options opt;
    if (opt_in) opt = *opt_in;
    else diag_options_default(&opt);
    memset(rep, 0, sizeof *rep);
    rep->sep_channel = -1;
    rep->amb_step = -1;
    rep->t0_from_pedal = P->t0_from_pedal;
    rep->noise_pa = P->noise_all_pa;
    if (diag_eval(P, &P->par, NULL, 0, &rep->base, NULL, err, errlen)) return -1;
    diag_cand *cand = malloc(DIAG_MAX_CAND * sizeof *cand);
    diag_rank *rk = malloc(DIAG_MAX_CAND * sizeof *rk);
    diag_set *S = malloc(sizeof *S), *T = malloc(sizeof *T), *R = malloc(sizeof *R);
    diag_problem Q;
    int have_q = opt.threads > 1 && diag_clone(P, &Q) == 0, have_f = 0, have_g = 0;
    diag_problem F, G;
    int rc = -1;
    coarse_mem *cmem = calloc(DIAG_MAX_CAND, sizeof *cmem); /* the coarse pass's memory across steps */
    if (!cand || !rk || !S || !T || !R || !cmem) {
        snprintf(err, errlen, "out of memory");
        goto done;
    }
    int nc = diag_candidates(&P->par, P->mode, opt.miscalibration, cand, DIAG_MAX_CAND);
    /* a measured-output candidate that reads no channel of this file, or the
     * same ones as an earlier candidate of the same effect, is no candidate */
    unsigned seen[DIAG_MAX_CAND];
    int kept = 0;
    for (int i = 0; i < nc; i++) {
        unsigned b = diag_cand_measured(&cand[i], P->m);
        int dup = !b;
        if (!cand[i].vp && ab_effect_kind_of(cand[i].fx.def) == AB_KIND_MEASURE)
            for (int j = 0; j < kept && !dup; j++)
                dup = !cand[j].vp && cand[j].fx.def == cand[i].fx.def && seen[j] == b;
        if (dup)
            continue;
        seen[kept] = b;
        cand[kept++] = cand[i];
    }
    nc = kept;
    /* the model with what the user knows, fitted */
    set_init(S, &P->par, P->mode);
    for (int i = 0; i < opt.nknown; i++) {
        diag_cand c;
        memset(&c, 0, sizeof c);
        c.fx = opt.known[i];
        if (set_add(S, &c, 1)) { snprintf(err, errlen, "too many effects (at most %d)", DIAG_MAX_SEL); goto done; }
    }
    if (set_fit(P, S, 0, err, errlen)) goto done;
    for (int i = 0; i < S->ns; i++) S->s[i].rmse_after_pa = diag_rmse_pa(&S->res);
    rep->nknown = opt.nknown;
    rep->rmse_known_pa = diag_rmse_pa(&S->res);
    rep->bic_known = S->bic;
    double floor_pa = DIAG_FLOOR * P->noise_all_pa;
    /* forward selection, the backward check, and exchanges while the
     * residual stays above the floor (diag_select) */
    sel_ctx sx = {.P = P,
                  .Q = have_q ? &Q : NULL,
                  .cand = cand,
                  .nc = nc,
                  .cmem = cmem,
                  .rk = rk,
                  .opt = &opt,
                  .rep = rep,
                  .R = R,
                  .progress = progress,
                  .user = user,
                  .floor_pa = floor_pa};
    if (select_all(&sx, S, T, err, errlen))
        goto done;
    /* the final estimate at the fine step (DIAG_FINE_DT_S): values,
     * intervals, the final residual and verdict */
    rep->final = *S;
    have_f = diag_clone_fine(P, &F) == 0;
    have_g = have_f && have_q && diag_clone(&F, &G) == 0;
    diag_problem *E = have_f ? &F : P;
    long ef0 = have_f ? F.evals : 0;
    diag_estimate(E, have_g ? &G : have_f ? NULL : have_q ? &Q : NULL, &rep->final, rep->est, rep->corr);
    *S = rep->final;
    int fm = final_metrics(E, rep, err, errlen);
    if (have_f)
        P->evals += F.evals - ef0;
    if (fm)
        goto done;
    rep->rmse_final_pa = diag_rmse_pa(&S->res);
    for (int j = 0; j < S->nt; j++) rep->any_at_bound |= rep->est[j].at_bound;
    rep->removed_pct = rep->base.rss_pa2 > 0 ? 100 * (1 - S->res.rss_pa2 / rep->base.rss_pa2) : 0;
    /* where the rest is: the channel and phase with the most squared error above the noise */
    double worst = -INFINITY;
    rep->worst_channel = -1;
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!P->m->ch[k].present) continue;
        for (int ph = 0; ph < DIAG_PH_N; ph++) {
            double x = S->res.rss_ch_ph[k][ph] - (double)S->res.n_ch_ph[k][ph] * P->noise_pa[k] * P->noise_pa[k];
            if (x > worst) { worst = x; rep->worst_channel = k; rep->worst_phase = ph; }
        }
    }
    int floor_ok = rep->rmse_final_pa <= floor_pa;
    rep->verdict = floor_ok && rep->all_white ? (n_selected(S) ? DIAG_EXPLAINED : DIAG_ADEQUATE) : DIAG_UNEXPLAINED;
    rep->adequate = rep->verdict == DIAG_ADEQUATE;
    rc = 0;
done:
    if (have_q) diag_release(&Q);
    if (have_f)
        diag_release(&F);
    if (have_g)
        diag_release(&G);
    if (cmem)
        coarse_mem_free(cmem, DIAG_MAX_CAND);
    free(cmem);
    free(cand);
    free(rk);
    free(S);
    free(T);
    free(R);
    rep->seconds = now_s() - t_start;
    rep->evals = P->evals - ev0;
    return rc;
}

/* ---- synthetic measurements ---- */

void diag_synth_defaults(diag_synth_opts *o)
{
    *o = (diag_synth_opts){.rate_hz = 2000,
                           .noise_pa = 0.01e5,
                           .quant_pa = 0.005e5,
                           .pretrigger_s = 0.137,
                           .duration_s = 2.0,
                           .dt_s = DIAG_FINE_DT_S,
                           .orifice_band = DIAG_FINE_ORIFICE_BAND,
                           .seed = 1,
                           .channels = 0};
}

static uint64_t splitmix(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double gauss(uint64_t *s)
{
    double u1 = ((double)(splitmix(s) >> 11) + 0.5) / 9007199254740992.0;
    double u2 = (double)(splitmix(s) >> 11) / 9007199254740992.0;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

int diag_synth(const ab_params *par, ab_mode mode, const ab_effect_inst *fx, int nfx, const ab_pedal *pd,
               const diag_synth_opts *o, measurement *m, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    snprintf(m->source, sizeof m->source, "synth(seed %llu)", (unsigned long long)o->seed);
    if (!(o->rate_hz >= 1 && o->rate_hz <= 1e5) || !(o->duration_s > 0 && o->duration_s <= 600) ||
        !(o->pretrigger_s >= 0 && o->pretrigger_s <= 60) || !(o->dt_s > 0 && o->dt_s <= 1e-3) || !(o->noise_pa >= 0) ||
        !(o->quant_pa >= 0)) {
        snprintf(err, errlen, "synth: rate 1 .. 1e5 Hz, duration 0 .. 600 s, pretrigger 0 .. 60 s, dt 0 .. 1 ms, noise and quantisation >= 0");
        return -1;
    }
    ab_model *mm = malloc(sizeof *mm);
    if (!mm) { snprintf(err, errlen, "synth: out of memory"); return -1; }
    ab_params pb = *par;
    if (o->orifice_band > 0)
        pb.orifice_band = o->orifice_band;
    if (ab_model_init(mm, &pb, mode, fx, nfx, err, errlen)) {
        free(mm);
        return -1;
    }
    size_t ns = (size_t)floor((o->pretrigger_s + o->duration_s) * o->rate_hz) + 1;
    double *t = malloc(ns * sizeof *t), *y[MEAS_NCH];
    int fail = t == NULL;
    for (int k = 0; k < MEAS_NCH; k++) { y[k] = malloc(ns * sizeof(double)); fail |= y[k] == NULL; }
    uint64_t st = o->seed * 0x2545F4914F6CDD1Dull + 12345;
    ab_output prev, cur;
    ab_model_output(mm, &prev);
    cur = prev;
    double tau = 0;
    long step = 0;
    for (size_t i = 0; !fail && i < ns; i++) {
        t[i] = (double)i / o->rate_hz;
        double want = t[i] - o->pretrigger_s;
        while (tau < want) {
            prev = cur;
            ab_input in = ab_pedal_input(pd, tau + 0.5 * o->dt_s);
            ab_model_step(mm, &in, o->dt_s);
            step++;
            tau = (double)step * o->dt_s;
            ab_model_output(mm, &cur);
        }
        double f = want <= 0 ? 1.0 : 1.0 - (tau - want) / o->dt_s;
        for (int k = 0; k < MEAS_NCH; k++) {
            double v = want <= 0 ? meas_ch_value(&cur, k)
                                 : meas_ch_value(&prev, k) + f * (meas_ch_value(&cur, k) - meas_ch_value(&prev, k));
            v += o->noise_pa * gauss(&st);
            if (o->quant_pa > 0) v = o->quant_pa * round(v / o->quant_pa);
            y[k][i] = v;
        }
    }
    for (int k = 0; !fail && k < MEAS_NCH; k++) {
        if (o->channels && !(o->channels & (1u << k))) continue;
        char col[32];
        snprintf(col, sizeof col, "%s_bar", meas_ch_name(k));
        fail |= meas_set_channel(m, k, col, t, y[k], ns) != 0;
    }
    free(t);
    free(mm);
    for (int k = 0; k < MEAS_NCH; k++) free(y[k]);
    if (fail) { snprintf(err, errlen, "synth: out of memory"); meas_free(m); return -1; }
    m->rows = ns;
    return 0;
}

int diag_write_csv(const measurement *m, const char *path, const char *comment, char *err, size_t errlen)
{
    FILE *f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    if (!f) { snprintf(err, errlen, "%s: cannot write", path); return -1; }
    int first = -1;
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present) {
            if (first < 0) first = k;
            if (m->ch[k].n != m->ch[first].n) { snprintf(err, errlen, "channels on different time bases"); if (f != stdout) fclose(f); return -1; }
        }
    if (comment) fprintf(f, "# %s\n", comment);
    fprintf(f, "t_s");
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present) fprintf(f, ",%s_bar", meas_ch_name(k));
    fprintf(f, "\n");
    for (size_t i = 0; first >= 0 && i < m->ch[first].n; i++) {
        fprintf(f, "%.6f", m->ch[first].t_s[i]);
        for (int k = 0; k < MEAS_NCH; k++)
            if (m->ch[k].present) fprintf(f, ",%.5f", m->ch[k].p_pa[i] / 1e5);
        fprintf(f, "\n");
    }
    int bad = ferror(f);
    if (f != stdout) bad |= fclose(f) != 0;
    if (bad) { snprintf(err, errlen, "%s: write error", path); return -1; }
    return 0;
}
