/* response.c — standard application, R13 response times, thesis metrics. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "response.h"

double ab_pedal_at(const ab_pedal *pd, double t_s)
{
    if (pd->n <= 0) return 0.0;
    if (t_s < pd->t_s[0]) return pd->v[0];
    /* last segment whose start is <= t: steps take their later value */
    int lo = 0, hi = pd->n - 1;
    if (t_s >= pd->t_s[hi]) return pd->v[hi];
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (pd->t_s[mid] <= t_s) lo = mid; else hi = mid;
    }
    double dt = pd->t_s[hi] - pd->t_s[lo];
    if (dt <= 0.0) return pd->v[hi];
    return pd->v[lo] + (pd->v[hi] - pd->v[lo]) * (t_s - pd->t_s[lo]) / dt;
}

ab_input ab_pedal_input(const ab_pedal *pd, double t_s)
{
    ab_input in = {.source = pd->source};
    double v = ab_pedal_at(pd, t_s);
    if (pd->source == AB_PEDAL_FORCE) in.pedal_force_n = v; else in.pedal = v;
    return in;
}

double ab_pedal_onset(const ab_pedal *pd)
{
    for (int i = 0; i < pd->n; i++)
        if (pd->v[i] > 0.0) return i > 0 ? pd->t_s[i - 1] : pd->t_s[0];
    return 0.0;
}

static void pt(ab_pedal *pd, double t, double v)
{
    if (pd->n < AB_PEDAL_MAX) { pd->t_s[pd->n] = t; pd->v[pd->n] = v; pd->n++; }
}

void ab_pedal_standard(const ab_params *p, ab_mode mode, ab_pedal *pd)
{
    pd->n = 0;
    pd->source = AB_PEDAL_TRAVEL;
    pt(pd, 0.0, 0.0);
    if (mode == AB_MODE_THESIS) {
        pt(pd, p->fbv.actuation_time_s, 0.0);
        pt(pd, p->fbv.actuation_time_s, 1.0);
    } else {
        pt(pd, AB_R13_ACTUATION_S, 1.0);
    }
    pd->t_actuation_s = 0.0;
}

static int kv_number(const char *what, const char *v, double lo, double hi, double *out, char *err, size_t errlen)
{
    char *end = NULL;
    double x = strtod(v, &end);
    while (end && *end == ' ') end++;
    if (end && (strcmp(end, "s") == 0)) end += 1;
    if (end == v || !end || *end != '\0' || !isfinite(x) || x < lo || x > hi) {
        snprintf(err, errlen, "pedal %s = '%s' (valid: a number in %g .. %g)", what, v, lo, hi);
        return -1;
    }
    *out = x;
    return 0;
}

/* "100", "100%", "60 %" -> travel 1.0, 0.6; "600N" -> force 600. */
static int level_value(const char *v, ab_pedal_source *src, double *out, char *err, size_t errlen)
{
    char *end = NULL;
    double x = strtod(v, &end);
    while (end && *end == ' ') end++;
    if (end != v && end && isfinite(x)) {
        if ((*end == '\0' || strcmp(end, "%") == 0) && x >= 0 && x <= 100) {
            *src = AB_PEDAL_TRAVEL; *out = x / 100.0; return 0;
        }
        if (strcmp(end, "N") == 0 && x >= 0 && x <= 5000) { *src = AB_PEDAL_FORCE; *out = x; return 0; }
    }
    snprintf(err, errlen, "pedal level = '%s' (valid: travel 0 .. 100 %% or force 0 .. 5000 N, e.g. 60%% or 450N)", v);
    return -1;
}

static int read_csv(const char *path, ab_pedal *pd, char *err, size_t errlen)
{
    struct stat sb;   /* a device or FIFO (/dev/zero) would never end */
    if (stat(path, &sb) == 0 && !S_ISREG(sb.st_mode)) {
        snprintf(err, errlen, "pedal csv %s: not a regular file (a CSV file is needed)", path);
        return -1;
    }
    FILE *f = fopen(path, "r");
    if (!f) { snprintf(err, errlen, "pedal csv %s: %s", path, strerror(errno)); return -1; }
    char line[512];
    int lineno = 0, header = 0;
    pd->n = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        size_t len = strlen(line);
        if (len == sizeof line - 1 && line[len - 1] != '\n') {
            snprintf(err, errlen, "%s:%d: line longer than %zu characters", path, lineno, sizeof line - 2);
            fclose(f);
            return -1;
        }
        char *s = line;
        while (*s == ' ' || *s == '\t') s++;
        if (*s == '#' || *s == '\n' || *s == '\r' || *s == '\0') continue;
        if (!header) {
            size_t hl = strcspn(s, "\r\n");
            if (hl == 13 && strncmp(s, "t_s,pedal_pct", 13) == 0) pd->source = AB_PEDAL_TRAVEL;
            else if (hl == 11 && (strncmp(s, "t_s,force_n", 11) == 0 || strncmp(s, "t_s,force_N", 11) == 0))
                pd->source = AB_PEDAL_FORCE;
            else {
                snprintf(err, errlen, "%s:%d:1: expected the header 't_s,pedal_pct' or 't_s,force_n'", path, lineno);
                fclose(f);
                return -1;
            }
            header = 1;
            continue;
        }
        char *end = NULL;
        double t = strtod(s, &end);
        if (end == s || *end != ',' || !isfinite(t) || t < 0) {
            snprintf(err, errlen, "%s:%d:1: expected a time in seconds, >= 0", path, lineno);
            fclose(f);
            return -1;
        }
        char *s2 = end + 1;
        double v = strtod(s2, &end);
        while (*end == ' ' || *end == '\r' || *end == '\n') end++;
        if (end == s2 || *end != '\0' || !isfinite(v)) {
            snprintf(err, errlen, "%s:%d:%d: expected a pedal value and the end of the line (two columns: t_s, value)",
                     path, lineno, (int)(s2 - line) + 1);
            fclose(f);
            return -1;
        }
        double vmax = pd->source == AB_PEDAL_FORCE ? 5000 : 100;
        if (v < 0 || v > vmax) {
            snprintf(err, errlen, "%s:%d:%d: pedal value %g out of range (valid: 0 .. %g %s)", path, lineno,
                     (int)(s2 - line) + 1, v, vmax, pd->source == AB_PEDAL_FORCE ? "N" : "%");
            fclose(f);
            return -1;
        }
        if (pd->n > 0 && t < pd->t_s[pd->n - 1]) {
            snprintf(err, errlen, "%s:%d:1: time %g s goes back (previous %g s): times must not decrease", path, lineno,
                     t, pd->t_s[pd->n - 1]);
            fclose(f);
            return -1;
        }
        if (pd->n >= AB_PEDAL_MAX) {
            snprintf(err, errlen, "%s:%d: more than %d points", path, lineno, AB_PEDAL_MAX);
            fclose(f);
            return -1;
        }
        pt(pd, t, pd->source == AB_PEDAL_FORCE ? v : v / 100.0);
    }
    fclose(f);
    if (!header || pd->n == 0) { snprintf(err, errlen, "%s: no pedal points", path); return -1; }
    return 0;
}

static int parse_profile(const char *spec, ab_pedal *pd, char *err, size_t errlen);

int ab_pedal_parse(const char *spec, const ab_params *p, ab_mode mode, ab_pedal *pd, char *err, size_t errlen)
{
    if (strcmp(spec, "standard") == 0) { ab_pedal_standard(p, mode, pd); return 0; }
    int rc = strncmp(spec, "csv:", 4) == 0 ? read_csv(spec + 4, pd, err, errlen)
                                           : parse_profile(spec, pd, err, errlen);
    if (rc == 0) pd->t_actuation_s = ab_pedal_onset(pd);
    return rc;
}

static int parse_profile(const char *spec, ab_pedal *pd, char *err, size_t errlen)
{
    char buf[256];
    if (strlen(spec) >= sizeof buf) { snprintf(err, errlen, "pedal spec too long"); return -1; }
    snprintf(buf, sizeof buf, "%s", spec);
    char *colon = strchr(buf, ':');
    if (colon) *colon = '\0';
    const char *kind = buf;
    int k_step = strcmp(kind, "step") == 0, k_ramp = strcmp(kind, "ramp") == 0, k_rep = strcmp(kind, "repeat") == 0;
    if (!k_step && !k_ramp && !k_rep) {
        snprintf(err, errlen, "pedal '%s': unknown profile (valid: standard, step, ramp, repeat, csv:FILE)", kind);
        return -1;
    }
    double at = 0, time = AB_R13_ACTUATION_S, level = 1.0, hold = -1, release = 0, on = 1.0, off = 1.0, n = 1;
    ab_pedal_source src = AB_PEDAL_TRAVEL;
    char *save = NULL;
    for (char *tok = colon ? strtok_r(colon + 1, ",", &save) : NULL; tok; tok = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(tok, '=');
        if (!eq) { snprintf(err, errlen, "pedal %s: '%s' is not key=value", kind, tok); return -1; }
        *eq = '\0';
        const char *key = tok, *val = eq + 1;
        int rc;
        if (strcmp(key, "at") == 0) rc = kv_number(key, val, 0, 3600, &at, err, errlen);
        else if (strcmp(key, "level") == 0) rc = level_value(val, &src, &level, err, errlen);
        else if (k_ramp && strcmp(key, "hold") == 0) rc = kv_number(key, val, 0, 3600, &hold, err, errlen);
        else if ((k_ramp || k_rep) && strcmp(key, "time") == 0) rc = kv_number(key, val, 0, 60, &time, err, errlen);
        else if (k_ramp && strcmp(key, "release") == 0) rc = kv_number(key, val, 0, 60, &release, err, errlen);
        else if (k_rep && strcmp(key, "on") == 0) rc = kv_number(key, val, 0, 3600, &on, err, errlen);
        else if (k_rep && strcmp(key, "off") == 0) rc = kv_number(key, val, 0, 3600, &off, err, errlen);
        else if (k_rep && strcmp(key, "n") == 0) {
            rc = kv_number(key, val, 1, 500, &n, err, errlen);
            if (rc == 0 && n != floor(n)) { snprintf(err, errlen, "pedal n = '%s' (valid: a whole number 1 .. 500)", val); rc = -1; }
        }
        else {
            snprintf(err, errlen, "pedal %s has no key '%s' (valid: %s)", kind, key,
                     k_step ? "at, level" : k_ramp ? "at, time, level, hold, release" : "n, on, off, time, level, at");
            return -1;
        }
        if (rc) return -1;
    }
    pd->n = 0;
    pd->source = src;
    pt(pd, 0.0, 0.0);
    if (k_step) {
        pt(pd, at, 0.0);
        pt(pd, at, level);
    } else if (k_ramp) {
        pt(pd, at, 0.0);
        pt(pd, at + time, level);
        if (hold >= 0) {
            pt(pd, at + time + hold, level);
            pt(pd, at + time + hold + release, 0.0);
        }
    } else {
        double t = at;
        for (int i = 0; i < (int)n; i++) {
            pt(pd, t, 0.0);
            pt(pd, t + time, level);
            pt(pd, t + time + on, level);
            pt(pd, t + 2 * time + on, 0.0);
            t += 2 * time + on + off;
        }
    }
    return 0;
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

static void finish(const tracker *k, double p_final, double onset, ab_circuit_result *c)
{
    c->onset_s = onset;
    c->response_s = k->resp.t_s - onset;
    c->response_rounded_s = ab_round_tenth(c->response_s);
    c->pass = !isnan(c->response_s) && c->response_rounded_s <= AB_R13_LIMIT_S + 1e-9;
    c->stop_s = k->stop_s - onset;
    c->choked_w_kg_s = k->w_choked;
    c->unchoke_s = k->unchoke_s - onset;
    c->settle_s = k->settle.t_s - onset;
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
    double onset = pedal->t_actuation_s;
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
        ab_input in = ab_pedal_input(pedal, (double)i * dt_s);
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
    finish(&k[0], o.p_front_pa, onset, &r->front);
    finish(&k[1], o.p_rear_pa, onset, &r->rear);
    finish(&k[2], o.p_control_pa, onset, &r->control);
    r->t_end_s = o.t_s;
    r->steps = (unsigned long)nsteps;
    return 0;
}
