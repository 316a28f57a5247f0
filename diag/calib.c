/* calib.c — airbrake fit --targets: several parameters at once against the
 * single numbers of vehicle tests (calib.h). */
#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "calib.h"
#include "params.h"
#include "response.h"
#include "vehicle.h"

#define THESIS_ATM_PA 1.0133e5     /* the thesis's P_atm: its plotted "bar" is P / P_atm */
#define RUN_S 2.5                  /* long enough for the ports' and chambers' final pressure */
#define NSAMP 2502

static const char *const kind_names[AB_T_COUNT] = {
    "response_front", "response_rear", "response_front_rounded", "response_rear_rounded", "port22_t10",
    "port21_t10", "port22_t75", "port21_t75", "port22_final", "port21_final", "cut_in", "pedal_time", "pedal_delay"};

const char *ab_target_name(ab_target_kind k) { return k < AB_T_COUNT ? kind_names[k] : "?"; }

static int is_time(ab_target_kind k) { return k <= AB_T_PORT21_T75 || k >= AB_T_PEDAL_TIME; }

/* ---- the targets file ------------------------------------------------------ */

static int parse_num(const char *s, double *v)
{
    char *end;
    *v = strtod(s, &end);
    return end != s && *end == '\0' && isfinite(*v) ? 0 : -1;
}

int ab_targets_load(const char *path, ab_target *t, int max, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) { snprintf(err, errlen, "%s: cannot open", path); return -1; }
    char line[512];
    int n = 0, ln = 0, header = 0;
    while (fgets(line, sizeof line, f)) {
        ln++;
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] == '#' || line[0] == '\0') continue;
        if (!header) {
            if (strncmp(line, "vehicle,target,value,unit,resolution,tolerance,source", 53) != 0) {
                snprintf(err, errlen, "%s:%d: expected the header vehicle,target,value,unit,resolution,tolerance,source",
                         path, ln);
                fclose(f);
                return -1;
            }
            header = 1;
            continue;
        }
        char *fld[7] = {0};
        int nf = 0;
        char *s = line;
        while (nf < 7) {
            fld[nf++] = s;
            char *c = nf < 7 ? strchr(s, ',') : NULL;
            if (!c) break;
            *c = '\0';
            s = c + 1;
        }
        if (nf < 7) {
            snprintf(err, errlen, "%s:%d: %d fields (valid: 7, vehicle,target,value,unit,resolution,tolerance,source)",
                     path, ln, nf);
            fclose(f);
            return -1;
        }
        if (n >= max) { snprintf(err, errlen, "%s:%d: more than %d targets", path, ln, max); fclose(f); return -1; }
        ab_target *x = &t[n];
        memset(x, 0, sizeof *x);
        x->line = ln;
        if (!fld[0][0] || strlen(fld[0]) >= sizeof x->vehicle) {
            snprintf(err, errlen, "%s:%d: vehicle name empty or longer than %d", path, ln, AB_NAME_LEN - 1);
            fclose(f);
            return -1;
        }
        snprintf(x->vehicle, sizeof x->vehicle, "%s", fld[0]);
        int k = 0;
        while (k < AB_T_COUNT && strcmp(kind_names[k], fld[1]) != 0) k++;
        if (k == AB_T_COUNT) {
            char valid[400] = "";
            for (int i = 0; i < AB_T_COUNT; i++)
                snprintf(valid + strlen(valid), sizeof valid - strlen(valid), "%s%s", i ? ", " : "", kind_names[i]);
            snprintf(err, errlen, "%s:%d:2: unknown target '%s' (valid: %s)", path, ln, fld[1], valid);
            fclose(f);
            return -1;
        }
        x->kind = (ab_target_kind)k;
        x->check_only = x->kind == AB_T_RESPONSE_FRONT_ROUNDED || x->kind == AB_T_RESPONSE_REAR_ROUNDED;
        x->condition = x->kind >= AB_T_PEDAL_TIME;
        double scale;
        const char *u = fld[3];
        if (is_time(x->kind)) {
            if (strcmp(u, "s") == 0) scale = 1.0;
            else if (strcmp(u, "ms") == 0) scale = 1e-3;
            else { snprintf(err, errlen, "%s:%d:4: unit '%s' for a time (valid: s, ms)", path, ln, u); fclose(f); return -1; }
        } else {
            if (strcmp(u, "atm") == 0) scale = THESIS_ATM_PA;
            else if (strcmp(u, "bar") == 0) scale = 1e5;
            else if (strcmp(u, "Pa") == 0) scale = 1.0;
            else {
                snprintf(err, errlen, "%s:%d:4: unit '%s' for a pressure (valid: atm, bar, Pa; gauge)", path, ln, u);
                fclose(f);
                return -1;
            }
        }
        double v[3];
        for (int i = 0; i < 3; i++) {
            if (parse_num(fld[i == 0 ? 2 : i + 3], &v[i]) || v[i] < 0 || (i > 0 && v[i] <= 0)) {
                static const char *const what[3] = {"value", "resolution", "tolerance"};
                snprintf(err, errlen, "%s:%d:%d: %s '%s' (valid: a number %s 0)", path, ln, i == 0 ? 3 : i + 4, what[i],
                         fld[i == 0 ? 2 : i + 3], i ? ">" : ">=");
                fclose(f);
                return -1;
            }
        }
        x->value = v[0] * scale;
        x->resolution = v[1] * scale;
        x->tolerance = v[2] * scale;
        snprintf(x->source, sizeof x->source, "%s", fld[6]);
        n++;
    }
    fclose(f);
    if (!header) { snprintf(err, errlen, "%s: no header line (vehicle,target,value,unit,resolution,tolerance,source)", path); return -1; }
    return n;
}

/* ---- the model's values ----------------------------------------------------- */

typedef struct trace { int n; double t[NSAMP], p21[NSAMP], p22[NSAMP]; } trace;

static void sample(void *user, const ab_output *o)
{
    trace *tr = user;
    if (tr->n >= NSAMP) return;
    tr->t[tr->n] = o->t_s;
    tr->p21[tr->n] = o->p_21_pa;
    tr->p22[tr->n] = o->p_22_pa;
    tr->n++;
}

static double first_crossing(const trace *tr, const double *v, double level)
{
    ab_crossing c;
    ab_crossing_init(&c, level);
    for (int i = 0; i < tr->n; i++) ab_crossing_feed(&c, tr->t[i], v[i]);
    return c.t_s;
}

int ab_calib_eval(const ab_params *p, ab_mode mode, double pedal_delay_s, double pedal_time_s, double *value, char *err,
                  size_t errlen)
{
    static ab_pedal pd;
    static trace tr;
    char spec[96];
    snprintf(spec, sizeof spec, "ramp:at=%.9g,time=%.9g,level=100%%", pedal_delay_s, pedal_time_s);
    if (ab_pedal_parse(spec, p, mode, &pd, err, errlen)) return -1;
    pd.t_actuation_s = 0.0;
    tr.n = 0;
    ab_run_result r;
    if (ab_run(p, mode, NULL, 0, &pd, 1e-3, RUN_S, sample, &tr, &r, err, errlen)) return -1;
    double f21 = tr.p21[tr.n - 1], f22 = tr.p22[tr.n - 1];
    value[AB_T_RESPONSE_FRONT] = r.front.response_s;
    value[AB_T_RESPONSE_REAR] = r.rear.response_s;
    value[AB_T_RESPONSE_FRONT_ROUNDED] = ab_round_tenth(r.front.response_s);
    value[AB_T_RESPONSE_REAR_ROUNDED] = ab_round_tenth(r.rear.response_s);
    value[AB_T_PORT22_T10] = first_crossing(&tr, tr.p22, 0.10 * f22);
    value[AB_T_PORT21_T10] = first_crossing(&tr, tr.p21, 0.10 * f21);
    value[AB_T_PORT22_T75] = first_crossing(&tr, tr.p22, 0.75 * f22);
    value[AB_T_PORT21_T75] = first_crossing(&tr, tr.p21, 0.75 * f21);
    value[AB_T_PORT22_FINAL] = f22;
    value[AB_T_PORT21_FINAL] = f21;
    value[AB_T_CUT_IN] = p->supply_pa;
    value[AB_T_PEDAL_TIME] = pedal_time_s;
    value[AB_T_PEDAL_DELAY] = pedal_delay_s;
    return 0;
}

/* ---- the fit ------------------------------------------------------------------ */

typedef struct freep {
    int veh;                     /* -1: every vehicle */
    const ab_param_def *d;       /* NULL: pedal.time or pedal.delay */
    int delay;                   /* pedal.delay */
    double lo, hi, x0;
    char name[96];
} freep;

typedef struct problem {
    ab_mode mode;
    int nveh, nt, nfree;
    char vname[AB_CALIB_MAX_VEHICLES][AB_NAME_LEN];
    ab_params base[AB_CALIB_MAX_VEHICLES];
    double pedal_s[AB_CALIB_MAX_VEHICLES], delay_s[AB_CALIB_MAX_VEHICLES];
    ab_target t[AB_CALIB_MAX_TARGETS];
    int tveh[AB_CALIB_MAX_TARGETS];
    freep fr[AB_CALIB_MAX_FREE];
    double model[AB_CALIB_MAX_TARGETS];
    long evals;
    int failed;
    char err[512];
} problem;

/* log scale for ranges over a decade, else linear: u in [0, 1] */
static int logscale(const freep *f) { return f->lo > 0 && f->hi / f->lo > 10; }
static double from_u(const freep *f, double u)
{
    return logscale(f) ? f->lo * pow(f->hi / f->lo, u) : f->lo + u * (f->hi - f->lo);
}
static double to_u(const freep *f, double x)
{
    return logscale(f) ? log(x / f->lo) / log(f->hi / f->lo) : (x - f->lo) / (f->hi - f->lo);
}

/* Model values of every target for parameter values x (SI). 0 or -1. */
static int evaluate_all(problem *P, const double *x)
{
    P->evals++;
    for (int v = 0; v < P->nveh; v++) {
        ab_params p = P->base[v];
        double ped = P->pedal_s[v], del = P->delay_s[v];
        for (int j = 0; j < P->nfree; j++) {
            const freep *f = &P->fr[j];
            if (f->veh >= 0 && f->veh != v) continue;
            if (f->d) *ab_param_ptr(&p, f->d) = x[j];
            else if (f->delay) del = x[j];
            else ped = x[j];
        }
        double val[AB_T_COUNT];
        if (ab_calib_eval(&p, P->mode, del, ped, val, P->err, sizeof P->err)) return -1;
        for (int i = 0; i < P->nt; i++)
            if (P->tveh[i] == v) P->model[i] = val[P->t[i].kind];
    }
    return 0;
}

/* weighted residuals; a target never reached counts as 10 tolerances */
static double weighted(const problem *P, int i)
{
    double r = (P->model[i] - P->t[i].value) / P->t[i].tolerance;
    return isfinite(r) ? r : 10.0;
}

static double objective(unsigned n, const double *u, double *grad, void *data)
{
    (void)grad;
    problem *P = data;
    double x[AB_CALIB_MAX_FREE] = {0};
    for (unsigned j = 0; j < n; j++) x[j] = from_u(&P->fr[j], u[j] < 0 ? 0 : u[j] > 1 ? 1 : u[j]);
    if (evaluate_all(P, x)) { P->failed = 1; return HUGE_VAL; }
    double s = 0;
    for (int i = 0; i < P->nt; i++)
        if (!P->t[i].check_only) { double r = weighted(P, i); s += r * r; }
    return s;
}

/* in-place inverse of a small SPD matrix (Gauss-Jordan); -1 if singular */
static int invert(double *a, int n)
{
    double b[AB_CALIB_MAX_FREE * AB_CALIB_MAX_FREE * 2];
    int w = 2 * n;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < w; j++) b[i * w + j] = j < n ? a[i * n + j] : (j - n == i);
    for (int c = 0; c < n; c++) {
        int piv = c;
        for (int r = c + 1; r < n; r++) if (fabs(b[r * w + c]) > fabs(b[piv * w + c])) piv = r;
        if (fabs(b[piv * w + c]) < 1e-300) return -1;
        for (int j = 0; j < w; j++) { double t = b[c * w + j]; b[c * w + j] = b[piv * w + j]; b[piv * w + j] = t; }
        double d = b[c * w + c];
        for (int j = 0; j < w; j++) b[c * w + j] /= d;
        for (int r = 0; r < n; r++) {
            if (r == c) continue;
            double fct = b[r * w + c];
            for (int j = 0; j < w; j++) b[r * w + j] -= fct * b[c * w + j];
        }
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) a[i * n + j] = b[i * w + n + j];
    return 0;
}

static int find_vehicle(const problem *P, const char *name)
{
    for (int v = 0; v < P->nveh; v++) if (strcmp(P->vname[v], name) == 0) return v;
    return -1;
}

/* "[VEH:]SEC.KEY" -> vehicle index (-1 all) and parameter (NULL: pedal.time, *delay: pedal.delay) */
static int parse_target_param(problem *P, const char *spec, int *veh, const ab_param_def **d, int *delay, char *rest,
                              size_t rl)
{
    *delay = 0;
    const char *colon = strchr(spec, ':');
    *veh = -1;
    if (colon) {
        char vn[AB_NAME_LEN];
        snprintf(vn, sizeof vn, "%.*s", (int)(colon - spec), spec);
        *veh = find_vehicle(P, vn);
        if (*veh < 0) { snprintf(P->err, sizeof P->err, "'%s': vehicle '%s' is not in the targets file", spec, vn); return -1; }
        spec = colon + 1;
    }
    const char *eq = strchr(spec, '=');
    if (!eq) { snprintf(P->err, sizeof P->err, "'%s': expected [VEHICLE:]SECTION.KEY=...", spec); return -1; }
    char key[96];
    snprintf(key, sizeof key, "%.*s", (int)(eq - spec), spec);
    snprintf(rest, rl, "%s", eq + 1);
    if (strcmp(key, "pedal.time") == 0) { *d = NULL; return 0; }
    if (strcmp(key, "pedal.delay") == 0) { *d = NULL; *delay = 1; return 0; }
    *d = ab_param_find_dotted(key);
    if (!*d) {
        snprintf(P->err, sizeof P->err, "'%s': unknown parameter '%s' (valid: pedal.time, pedal.delay, or see airbrake params)", spec, key);
        return -1;
    }
    return 0;
}

static int parse_value(problem *P, const ab_param_def *d, const char *text, double *v)
{
    char e2[256];
    if (!d) { if (ab_parse_quantity(text, AB_DIM_TIME, v, e2, sizeof e2)) goto bad; return 0; }
    if (ab_parse_quantity(text, d->dim, v, e2, sizeof e2)) goto bad;
    if (!(*v >= d->min && *v <= d->max)) {
        snprintf(P->err, sizeof P->err, "%s.%s = %g is out of range (valid: %g .. %g %s)", d->section, d->key, *v, d->min,
                 d->max, ab_dim_si(d->dim));
        return -1;
    }
    return 0;
bad:
    snprintf(P->err, sizeof P->err, "'%s': %s", text, e2);
    return -1;
}

int ab_calib_run(const ab_calib_opts *o)
{
    static problem P;
    memset(&P, 0, sizeof P);
    P.mode = o->mode;
    const char *tfile = o->targets, *const *frees = o->frees, *const *sets = o->sets;
    int nfr = o->nfree, nset = o->nset, maxeval = o->maxeval;
    if (!tfile) { fprintf(stderr, "airbrake fit: --targets FILE is required\n"); return 2; }
    char err[512];
    P.nt = ab_targets_load(tfile, P.t, AB_CALIB_MAX_TARGETS, err, sizeof err);
    if (P.nt < 0) { fprintf(stderr, "airbrake fit: %s\n", err); return 2; }
    for (int i = 0; i < P.nt; i++) {
        int v = find_vehicle(&P, P.t[i].vehicle);
        if (v < 0) {
            if (P.nveh >= AB_CALIB_MAX_VEHICLES) { fprintf(stderr, "airbrake fit: more than %d vehicles\n", AB_CALIB_MAX_VEHICLES); return 2; }
            v = P.nveh++;
            snprintf(P.vname[v], sizeof P.vname[v], "%s", P.t[i].vehicle);
            if (ab_vehicle_load(P.vname[v], &P.base[v], err, sizeof err)) {
                fprintf(stderr, "airbrake fit: %s:%d: %s\n", tfile, P.t[i].line, err);
                return 2;
            }
            P.pedal_s[v] = AB_R13_ACTUATION_S;
        }
        P.tveh[i] = v;
    }
    for (int i = 0; i < P.nt; i++) {
        if (P.t[i].kind == AB_T_PEDAL_TIME) P.pedal_s[P.tveh[i]] = P.t[i].value;
        if (P.t[i].kind == AB_T_PEDAL_DELAY) P.delay_s[P.tveh[i]] = P.t[i].value;
        if (P.t[i].condition) P.t[i].check_only = 1;
    }
    for (int k = 0; k < nset; k++) {
        int veh, delay; const ab_param_def *d; char rest[96]; double val;
        if (parse_target_param(&P, sets[k], &veh, &d, &delay, rest, sizeof rest) || parse_value(&P, d, rest, &val)) {
            fprintf(stderr, "airbrake fit: --set %s\n", P.err);
            return 2;
        }
        for (int v = 0; v < P.nveh; v++) {
            if (veh >= 0 && v != veh) continue;
            if (d) *ab_param_ptr(&P.base[v], d) = val;
            else if (delay) P.delay_s[v] = val;
            else P.pedal_s[v] = val;
        }
    }
    for (int k = 0; k < nfr; k++) {
        freep *f = &P.fr[P.nfree];
        char rest[96];
        if (parse_target_param(&P, frees[k], &f->veh, &f->d, &f->delay, rest, sizeof rest)) { fprintf(stderr, "airbrake fit: --free %s\n", P.err); return 2; }
        char *dots = strstr(rest, "..");
        if (!dots) { fprintf(stderr, "airbrake fit: --free %s: expected MIN..MAX\n", frees[k]); return 2; }
        *dots = '\0';
        if (parse_value(&P, f->d, rest, &f->lo) || parse_value(&P, f->d, dots + 2, &f->hi) || !(f->hi > f->lo)) {
            fprintf(stderr, "airbrake fit: --free %s: %s\n", frees[k], P.err[0] ? P.err : "MIN must be below MAX");
            return 2;
        }
        int v0 = f->veh >= 0 ? f->veh : 0;
        f->x0 = f->d ? ab_param_get(&P.base[v0], f->d) : f->delay ? P.delay_s[v0] : P.pedal_s[v0];
        if (f->x0 < f->lo) f->x0 = f->lo;
        if (f->x0 > f->hi) f->x0 = f->hi;
        snprintf(f->name, sizeof f->name, "%s%s%s%s%s", f->veh >= 0 ? P.vname[f->veh] : "", f->veh >= 0 ? ":" : "",
                 f->d ? f->d->section : "pedal", ".", f->d ? f->d->key : f->delay ? "delay" : "time");
        P.nfree++;
    }
    /* before */
    double x[AB_CALIB_MAX_FREE] = {0}, u[AB_CALIB_MAX_FREE] = {0}, before[AB_CALIB_MAX_TARGETS] = {0};
    for (int j = 0; j < P.nfree; j++) { x[j] = P.fr[j].x0; u[j] = to_u(&P.fr[j], x[j]); }
    if (evaluate_all(&P, x)) { fprintf(stderr, "airbrake fit: %s\n", P.err); return 2; }
    memcpy(before, P.model, sizeof before);
    double chi0 = 0;
    for (int i = 0; i < P.nt; i++) if (!P.t[i].check_only) chi0 += weighted(&P, i) * weighted(&P, i);
    double chi = chi0, sig[AB_CALIB_MAX_FREE] = {0};
    int nfit = 0;
    int ncond = 0;
    for (int i = 0; i < P.nt; i++) { nfit += !P.t[i].check_only; ncond += P.t[i].condition; }
    if (P.nfree > 0) {
        nlopt_opt o = nlopt_create(NLOPT_LN_BOBYQA, (unsigned)P.nfree);
        double lo[AB_CALIB_MAX_FREE], hi[AB_CALIB_MAX_FREE];
        for (int j = 0; j < P.nfree; j++) { lo[j] = 0; hi[j] = 1; }
        nlopt_set_lower_bounds(o, lo);
        nlopt_set_upper_bounds(o, hi);
        nlopt_set_min_objective(o, objective, &P);
        nlopt_set_maxeval(o, maxeval);
        nlopt_set_xtol_abs1(o, 1e-4);
        nlopt_set_initial_step1(o, 0.1);
        double f;
        nlopt_result rc = nlopt_optimize(o, u, &f);
        nlopt_destroy(o);
        if (P.failed || rc < 0) { fprintf(stderr, "airbrake fit: the fit failed (%s)\n", P.failed ? P.err : "nlopt"); return 2; }
        for (int j = 0; j < P.nfree; j++) x[j] = from_u(&P.fr[j], u[j]);
        /* uncertainty: J of the weighted residuals by central differences */
        static double J[AB_CALIB_MAX_TARGETS][AB_CALIB_MAX_FREE];
        for (int j = 0; j < P.nfree; j++) {
            double xp[AB_CALIB_MAX_FREE] = {0}, xm[AB_CALIB_MAX_FREE] = {0}, rp[AB_CALIB_MAX_TARGETS] = {0}, h = 0.01 * (P.fr[j].hi - P.fr[j].lo);
            memcpy(xp, x, sizeof xp);
            memcpy(xm, x, sizeof xm);
            xp[j] = fmin(x[j] + h, P.fr[j].hi);
            xm[j] = fmax(x[j] - h, P.fr[j].lo);
            if (evaluate_all(&P, xp)) { fprintf(stderr, "airbrake fit: %s\n", P.err); return 2; }
            for (int i = 0; i < P.nt; i++) rp[i] = weighted(&P, i);
            if (evaluate_all(&P, xm)) { fprintf(stderr, "airbrake fit: %s\n", P.err); return 2; }
            for (int i = 0; i < P.nt; i++) J[i][j] = (rp[i] - weighted(&P, i)) / (xp[j] - xm[j]);
        }
        if (evaluate_all(&P, x)) { fprintf(stderr, "airbrake fit: %s\n", P.err); return 2; }
        chi = 0;
        for (int i = 0; i < P.nt; i++) if (!P.t[i].check_only) chi += weighted(&P, i) * weighted(&P, i);
        double A[AB_CALIB_MAX_FREE * AB_CALIB_MAX_FREE];
        for (int a = 0; a < P.nfree; a++)
            for (int b = 0; b < P.nfree; b++) {
                double s = 0;
                for (int i = 0; i < P.nt; i++) if (!P.t[i].check_only) s += J[i][a] * J[i][b];
                A[a * P.nfree + b] = s;
            }
        double s2 = nfit > P.nfree ? fmax(1.0, chi / (nfit - P.nfree)) : 1.0;
        if (invert(A, P.nfree) == 0)
            for (int j = 0; j < P.nfree; j++) sig[j] = A[j * P.nfree + j] > 0 ? sqrt(A[j * P.nfree + j] * s2) : NAN;
        else
            for (int j = 0; j < P.nfree; j++) sig[j] = NAN;
    }
    printf("fit --targets %s: %s mode, %d targets (%d fitted), %d free parameters, %ld simulations\n", tfile,
           ab_mode_name(P.mode), P.nt - ncond, nfit, P.nfree, P.evals);
    for (int v = 0; v < P.nveh; v++)
        printf("test of %s: full pedal travel in a %.4f s ramp from t = %.4f s\n", P.vname[v], P.pedal_s[v], P.delay_s[v]);
    printf("%-10s %-22s %10s %10s %10s %10s %9s %-4s %s\n", "vehicle", "target", "measured", "before", "model",
           "residual", "tolerance", "ok", "source");
    int fails = 0;
    for (int i = 0; i < P.nt; i++) {
        const ab_target *t = &P.t[i];
        if (t->condition) continue;
        double sc = is_time(t->kind) ? 1.0 : 1e5;
        const char *un = is_time(t->kind) ? "s" : "bar";
        int ok = fabs(P.model[i] - t->value) <= t->tolerance * (1 + 1e-9);
        if (!ok && !t->check_only) fails++;
        printf("%-10s %-22s %9.4f%s %9.4f%s %9.4f%s %+9.4f%s %8.4f%s %-4s %s\n", t->vehicle, ab_target_name(t->kind),
               t->value / sc, un, before[i] / sc, un, P.model[i] / sc, un, (P.model[i] - t->value) / sc, un, t->tolerance / sc,
               un, ok ? "yes" : t->check_only ? "(no)" : "NO", t->source);
    }
    printf("weighted sum of squares %.3f -> %.3f; %d fitted target(s) outside tolerance\n", chi0, chi, fails);
    for (int j = 0; j < P.nfree; j++) {
        const freep *f = &P.fr[j];
        printf("fitted %-34s = %.6g %s +- %.2g (bounds %g .. %g)%s\n", f->name, x[j], f->d ? ab_dim_si(f->d->dim) : "s",
               sig[j], f->lo, f->hi, fabs(u[j]) < 1e-3 || fabs(u[j] - 1) < 1e-3 ? "  AT A BOUND" : "");
    }
    return fails ? 1 : 0;
}
