/* diag.c — model against measurement (see diag.h). */
#include "diag.h"

#include <math.h>
#include <nlopt.h>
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

/* White-noise sigma from second differences: var(d2) = 6 sigma^2; median
 * absolute deviation so that the rise (a minority of samples) does not count. */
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
    free(d);
    double s = 1.4826 * mad / sqrt(6.0);
    if (s <= 0) s = sqrt(ss / (double)(n - 2) / 6.0);
    return s;
}

static int is_tank(int k) { return k == MEAS_TANK_F || k == MEAS_TANK_R; }
static int circ_index(int k) { return meas_ch_circuit(k) == AB_CIRCUIT_FRONT ? 0 : 1; }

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
    for (int k = 0; k < MEAS_NCH; k++) { free(P->phase[k]); free(P->tr[k]); P->phase[k] = NULL; P->tr[k] = NULL; }
    for (int c = 0; c < 2; c++) { free(P->w[c]); free(P->x[c]); P->w[c] = P->x[c] = NULL; }
    free(P->flags);
    P->flags = NULL;
}

double diag_rmse_pa(const diag_result *r) { return r->n ? sqrt(r->rss_pa2 / (double)r->n) : NAN; }

static ab_model g_model;   /* large; the tools run one simulation at a time */

/* Runs the model and fills P->tr; returns 0 / -1 (model refused). */
static int simulate(diag_problem *P, const ab_params *par, const ab_effect_inst *fx, int nfx, double *t0,
                    char *err, size_t errlen)
{
    ab_model *m = &g_model;
    if (ab_model_init(m, par, P->mode, fx, nfx, err, errlen)) return -1;
    P->evals++;
    ab_output o;
    ab_model_output(m, &o);
    const double dt = P->dt_s;
    int fixed = !isnan(P->t0_fixed_s);
    double tau_end = fixed ? P->t_last_s - P->t0_fixed_s : (double)(P->cap - 2) * dt;
    double y0a = meas_ch_value(&o, P->anchor), lvl = y0a + P->level_pa, prev = y0a;
    double tau_c = NAN;
    size_t i = 0;
    for (;;) {
        for (int k = 0; k < MEAS_NCH; k++) P->tr[k][i] = meas_ch_value(&o, k);
        P->flags[i] = o.flags;
        P->w[0][i] = o.w_front_kg_s;
        P->w[1][i] = o.w_rear_kg_s;
        P->x[0][i] = o.x_front_m;
        P->x[1][i] = o.x_rear_m;
        double ya = P->tr[P->anchor][i];
        if (!fixed && isnan(tau_c) && ya > lvl) {
            tau_c = i == 0 ? 0.0 : ((double)i - 1 + (lvl - prev) / (ya - prev)) * dt;
            double e = tau_c + (P->t_last_s - P->t_anchor_s) + 2 * dt;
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

static double trace_at(const diag_problem *P, int k, double tau)
{
    if (tau <= 0) return P->tr[k][0];
    double u = tau / P->dt_s;
    size_t i = (size_t)u;
    if (i + 1 >= P->ntr) return P->tr[k][P->ntr - 1];
    double f = u - (double)i;
    return P->tr[k][i] + f * (P->tr[k][i + 1] - P->tr[k][i]);
}

int diag_eval(diag_problem *P, const ab_params *par, const ab_effect_inst *fx, int nfx, diag_result *r,
              double *const *yhat, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    double t0;
    if (simulate(P, par, fx, nfx, &t0, err, errlen)) return -1;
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
        }
        r->rss_ch[k] = s;
        r->n_ch[k] = c->n;
        r->rss_pa2 += s;
        r->n += c->n;
    }
    return 0;
}

int diag_prepare(diag_problem *P, char *err, size_t errlen)
{
    const measurement *m = P->m;
    if (!(P->dt_s > 0)) P->dt_s = 1e-3;
    P->t_first_s = meas_t_first(m);
    P->t_last_s = meas_t_last(m);
    P->n_total = meas_samples(m);
    if (!(P->t_last_s > P->t_first_s)) { snprintf(err, errlen, "%s: no time span", m->source); return -1; }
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
    P->cap = (size_t)(span / P->dt_s) + 4;
    for (int k = 0; k < MEAS_NCH; k++) {
        P->tr[k] = malloc(P->cap * sizeof(double));
        if (m->ch[k].present) P->phase[k] = calloc(m->ch[k].n, 1);
        if (!P->tr[k] || (m->ch[k].present && !P->phase[k])) goto oom;
    }
    P->flags = malloc(P->cap * sizeof *P->flags);
    for (int c = 0; c < 2; c++) {
        P->w[c] = malloc(P->cap * sizeof(double));
        P->x[c] = malloc(P->cap * sizeof(double));
        if (!P->w[c] || !P->x[c]) goto oom;
    }
    if (!P->flags) goto oom;
    /* the base run: phases */
    double t0;
    if (simulate(P, &P->par, NULL, 0, &t0, err, errlen)) return -1;
    P->base_t0_s = t0;
    const uint32_t stopf[2] = {AB_FLAG_FRONT_STOP, AB_FLAG_REAR_STOP};
    const uint32_t chokef[2] = {AB_FLAG_FRONT_CHOKED, AB_FLAG_REAR_CHOKED};
    const int pk[2] = {MEAS_FRONT, MEAS_REAR};
    for (int c = 0; c < 2; c++) {
        size_t n = P->ntr, iflow = n, istop = n, iun = n, iset = 0;
        for (size_t i = 0; i < n; i++)
            if (fabs(P->w[c][i]) > 1e-6) { iflow = i; break; }
        for (size_t i = iflow; i < n; i++)
            if (P->flags[i] & stopf[c]) { istop = i; break; }
        for (size_t i = istop; i < n; i++)
            if (!(P->flags[i] & chokef[c])) { iun = i; break; }
        double pend = P->tr[pk[c]][n - 1], tol = fmax(0.02 * fabs(pend), 0.05e5);
        for (size_t i = n; i-- > 0;)
            if (fabs(P->tr[pk[c]][i] - pend) > tol) { iset = i + 1; break; }
        if (iset < iflow) iset = iflow;
        if (istop > iset) istop = iset;
        if (iun > iset) iun = iset;
        if (iun < istop) iun = istop;
        size_t b[DIAG_PH_N] = {0, iflow, istop, iun, iset};
        for (int j = 0; j < DIAG_PH_N; j++) P->phase_t_s[c][j] = j == 0 ? -INFINITY : t0 + (double)b[j] * P->dt_s;
    }
    for (int k = 0; k < MEAS_NCH; k++) {
        const meas_channel *ch = &m->ch[k];
        if (!ch->present) continue;
        int c = circ_index(k);
        for (size_t i = 0; i < ch->n; i++) {
            int ph = 0;
            for (int j = 1; j < DIAG_PH_N; j++)
                if (ch->t_s[i] >= P->phase_t_s[c][j]) ph = j;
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
#define LB_CHI2_99 37.566   /* chi-square, 20 degrees of freedom, 99 % */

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
        out->white = out->ljung_box_q < LB_CHI2_99;
        out->r1 = r[1];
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

int diag_fit(diag_problem *P, ab_params *par, ab_effect_inst *fx, int nfx, const diag_target *tg, int nt,
             diag_result *best, char *err, size_t errlen)
{
    if (nt < 1 || nt > AB_EFFECT_MAX_PARAMS + 8) { snprintf(err, errlen, "nothing to fit"); return -1; }
    fit_ctx c = {.P = P, .par = par, .fx = fx, .nfx = nfx, .tg = tg, .nt = nt, .best_f = INFINITY};
    double u[AB_EFFECT_MAX_PARAMS + 8], lb[AB_EFFECT_MAX_PARAMS + 8], ub[AB_EFFECT_MAX_PARAMS + 8];
    for (int j = 0; j < nt; j++) {
        double x0 = tg[j].vp ? ab_param_get(par, tg[j].vp) : fx[tg[j].fx_i].p[tg[j].fx_p];
        u[j] = x_to_u(&tg[j], x0);
        lb[j] = 0;
        ub[j] = 1;
    }
    nlopt_opt o;
    if (nt == 1) {
        for (int g = 0; g < FIT_GRID; g++) {
            double ug = (double)g / (FIT_GRID - 1);
            objective(1, &ug, NULL, &c);
        }
        if (!c.have_best) { snprintf(err, errlen, "the model refused every value in the range"); return -1; }
        u[0] = c.best_u[0];
        o = nlopt_create(NLOPT_LN_COBYLA, 1);
        nlopt_set_initial_step1(o, 0.5 / (FIT_GRID - 1));
        nlopt_set_maxeval(o, 24);
    } else {
        o = nlopt_create(NLOPT_LN_BOBYQA, (unsigned)nt);
        nlopt_set_initial_step1(o, 0.1);
        nlopt_set_maxeval(o, 40 * nt);
    }
    if (!o) { snprintf(err, errlen, "nlopt: cannot create the optimiser"); return -1; }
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

int diag_candidates(const ab_params *par, ab_mode mode, ab_effect_inst *out, int max)
{
    static ab_model m;
    char err[256];
    int n = 0;
    const ab_circuit circ[3] = {AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR, AB_CIRCUIT_BOTH};
    for (int e = 0; e < ab_effect_count(); e++) {
        const ab_effect_def *d = ab_effect_at(e);
        int nfit = 0;
        for (int j = 0; j < d->n_params; j++) nfit += d->params[j].fit != 0;
        if (!nfit) continue;
        int ok[3];
        for (int c = 0; c < 3; c++) {
            ab_effect_inst fx;
            memset(&fx, 0, sizeof fx);
            fx.def = d;
            fx.circuit = circ[c];
            for (int j = 0; j < d->n_params; j++) fx.p[j] = d->params[j].def;
            ok[c] = ab_model_init(&m, par, mode, &fx, 1, err, sizeof err) == 0;
            /* "both" is a candidate of its own only where the effect acts on both */
            if (c == 2 && !(ok[0] && ok[1])) ok[c] = 0;
            if (ok[c] && n < max) out[n++] = fx;
        }
    }
    return n;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bic(const diag_result *r, int k)
{
    double n = (double)r->n;
    return n * log(r->rss_pa2 / n) + k * log(n);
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

int diag_diagnose(diag_problem *P, diag_report *rep, diag_progress_fn progress, void *user, char *err, size_t errlen)
{
    double t_start = now_s();
    long ev0 = P->evals;
    memset(rep, 0, sizeof *rep);
    rep->sep_channel = -1;
    if (diag_eval(P, &P->par, NULL, 0, &rep->base, NULL, err, errlen)) return -1;
    ab_effect_inst *cand = malloc(DIAG_MAX_CAND * sizeof *cand);
    if (!cand) { snprintf(err, errlen, "out of memory"); return -1; }
    int nc = diag_candidates(&P->par, P->mode, cand, DIAG_MAX_CAND);
    double bic0 = bic(&rep->base, 0), rmse0 = diag_rmse_pa(&rep->base);
    for (int i = 0; i < nc; i++) {
        char what[128];
        snprintf(what, sizeof what, "%s on %s", cand[i].def->name,
                 cand[i].circuit == AB_CIRCUIT_FRONT ? "front" : cand[i].circuit == AB_CIRCUIT_REAR ? "rear" : "both");
        if (progress) progress(user, i, nc, what);
        diag_target tg[AB_EFFECT_MAX_PARAMS];
        int nt = 0;
        const ab_effect_def *d = cand[i].def;
        for (int j = 0; j < d->n_params; j++) {
            if (!d->params[j].fit) continue;
            const ab_effect_param *q = &d->params[j];
            tg[nt++] = (diag_target){.fx_i = 0, .fx_p = j, .lo = q->min, .hi = q->max,
                                     .logscale = q->min > 0 && q->max / q->min >= 20};
        }
        diag_rank *r = &rep->r[rep->n];
        r->fx = cand[i];
        long e0 = P->evals;
        ab_params par = P->par;
        if (diag_fit(P, &par, &r->fx, 1, tg, nt, &r->after, err, errlen)) continue;   /* refused everywhere: not a candidate */
        r->evals = P->evals - e0;
        r->k = nt;
        r->dbic = bic(&r->after, nt) - bic0;
        r->rmse_before_pa = rmse0;
        r->rmse_after_pa = diag_rmse_pa(&r->after);
        r->significant = r->dbic < DIAG_SIGNIFICANT_DBIC && r->rmse_after_pa < DIAG_SIGNIFICANT_RMSE * rmse0;
        double gain = -INFINITY;
        for (int ph = 0; ph < DIAG_PH_N; ph++) {
            double g = rep->base.rss_ph[ph] - r->after.rss_ph[ph];
            if (g > gain) { gain = g; r->phase = ph; }
        }
        rep->n++;
    }
    free(cand);
    if (progress) progress(user, nc, nc, "done");
    qsort(rep->r, (size_t)rep->n, sizeof rep->r[0], cmp_rank);
    rep->adequate = rep->n == 0 || !rep->r[0].significant;
    rep->amb_with = -1;
    if (!rep->adequate) {
        for (int j = 1; j < rep->n; j++) {
            if (!rep->r[j].significant) continue;
            if (rep->r[j].rmse_after_pa <= DIAG_AMBIGUOUS_RMSE * rep->r[0].rmse_after_pa) { rep->ambiguous = 1; rep->amb_with = j; }
            break;   /* only the runner-up */
        }
    }
    if (rep->ambiguous) {
        /* which output tells the two apart: RMS difference of the two fitted models over the record */
        size_t cap = P->cap;
        double *ta[MEAS_NCH];
        size_t na = 0;
        double t0a = 0, t0b = 0;
        int fail = 0;
        for (int k = 0; k < MEAS_NCH; k++) ta[k] = malloc(cap * sizeof(double));
        for (int k = 0; k < MEAS_NCH; k++) fail |= ta[k] == NULL;
        if (!fail && simulate(P, &P->par, &rep->r[0].fx, 1, &t0a, err, errlen) == 0) {
            na = P->ntr;
            for (int k = 0; k < MEAS_NCH; k++) memcpy(ta[k], P->tr[k], na * sizeof(double));
            if (simulate(P, &P->par, &rep->r[rep->amb_with].fx, 1, &t0b, err, errlen) == 0) {
                size_t nb = P->ntr < na ? P->ntr : na;
                double best = -1;
                for (int k = 0; k < MEAS_NCH; k++) {
                    double s = 0;
                    size_t cnt = 0;
                    /* compare at the same measurement times: shift by the two t0 */
                    for (size_t i = 0; i < nb; i++) {
                        double t = t0a + (double)i * P->dt_s;
                        if (t < P->t_first_s || t > P->t_last_s) continue;
                        double d = ta[k][i] - trace_at(P, k, t - t0b);
                        s += d * d;
                        cnt++;
                    }
                    double rms = cnt ? sqrt(s / (double)cnt) : 0;
                    /* prefer a channel not yet measured */
                    double score = rms * (P->m->ch[k].present ? 0.5 : 1.0);
                    if (score > best) { best = score; rep->sep_channel = k; rep->sep_rms_pa = rms; }
                }
                rep->sep_measured = rep->sep_channel >= 0 && P->m->ch[rep->sep_channel].present;
            }
        }
        for (int k = 0; k < MEAS_NCH; k++) free(ta[k]);
        rep->hint = find_hint(rep->r[0].fx.def->name, rep->r[rep->amb_with].fx.def->name);
    }
    rep->seconds = now_s() - t_start;
    rep->evals = P->evals - ev0;
    return 0;
}

/* ---- synthetic measurements ---- */

void diag_synth_defaults(diag_synth_opts *o)
{
    *o = (diag_synth_opts){.rate_hz = 2000, .noise_pa = 0.01e5, .quant_pa = 0.005e5, .pretrigger_s = 0.137,
                           .duration_s = 2.0, .dt_s = 0.25e-3, .seed = 1, .channels = 0};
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
    ab_model *mm = &g_model;
    if (ab_model_init(mm, par, mode, fx, nfx, err, errlen)) return -1;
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
