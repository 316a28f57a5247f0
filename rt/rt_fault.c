/* rt_fault.c — runtime fault injection: the scenario parser (once, before
 * the loop) and the switching of faults in the cycle (no heap).  Grammar and
 * behaviour: rt/rt.h, "Fault scenario". */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "effect.h"
#include "rt.h"
#include "rt_fault.h"

#define MAX_TOK 12

typedef struct tok {
    const char *s;
    size_t len;
    int col;
} tok;

static const char *const kind_word[RT_FK_KINDS] = {
    [RT_FK_LEAK] = "leak",   [RT_FK_LEAK_TANK] = "leak_tank", [RT_FK_LEAK_CONTROL] = "leak_control",
    [RT_FK_LOSS] = "loss",   [RT_FK_OFFSET] = "offset",       [RT_FK_GAIN] = "gain",
    [RT_FK_STUCK] = "stuck", [RT_FK_ERROR] = "error",         [RT_FK_NA] = "na",
    [RT_FK_DROP] = "drop",
};

static bool teq(const tok *t, const char *w) { return t->len == strlen(w) && strncmp(t->s, w, t->len) == 0; }

/* A strict decimal number at the start of s (no hex, no inf/nan): its length, 0 if none. */
static size_t decimal_len(const char *s, size_t len)
{
    size_t i = 0;
    if (i < len && (s[i] == '+' || s[i] == '-'))
        i++;
    size_t d0 = i;
    while (i < len && isdigit((unsigned char)s[i]))
        i++;
    if (i < len && s[i] == '.') {
        i++;
        while (i < len && isdigit((unsigned char)s[i]))
            i++;
    }
    if (i == d0 || (i == d0 + 1 && s[d0] == '.'))
        return 0;
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        size_t j = i + 1;
        if (j < len && (s[j] == '+' || s[j] == '-'))
            j++;
        size_t e0 = j;
        while (j < len && isdigit((unsigned char)s[j]))
            j++;
        if (j > e0)
            i = j;
    }
    return i;
}

/* "NUMBER[UNIT]" of a dimension -> SI; -1 with a message (no location) */
static int quantity(const char *s, size_t len, ab_dim dim, double *si, char *msg, size_t msglen)
{
    char buf[64];
    size_t n = decimal_len(s, len);
    if (n == 0 || len + 1 >= sizeof buf || (n < len && (s[n] == 'x' || s[n] == 'X'))) {
        snprintf(msg, msglen, "'%.*s' is not a decimal number with a unit (units: %s)", (int)(len < 40 ? len : 40), s,
                 ab_dim_units(dim));
        return -1;
    }
    /* the number, a space, the unit: strtod then cannot read hex ("0x10") */
    memcpy(buf, s, n);
    buf[n] = ' ';
    memcpy(buf + n + 1, s + n, len - n);
    buf[len + 1] = '\0';
    if (ab_parse_quantity(buf, dim, si, msg, msglen) != 0)
        return -1;
    return 0;
}

static int find_fault(rt_scenario *s, rt_fault_kind kind, int where, const tok *msg)
{
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        if (f->kind == kind && f->where == where && (kind != RT_FK_DROP || (msg && teq(msg, f->msg))))
            return i;
    }
    if (s->n_faults >= RT_SCN_MAX_FAULTS)
        return -2;
    rt_fault *f = &s->fault[s->n_faults];
    memset(f, 0, sizeof *f);
    f->kind = kind;
    f->where = where;
    f->inst[0] = f->inst[1] = -1;
    f->tx = -1;
    f->q = -1;
    if (msg)
        snprintf(f->msg, sizeof f->msg, "%.*s", (int)msg->len, msg->s);
    return s->n_faults++;
}

static int parse_circuit(const tok *t) { return teq(t, "front") ? 0 : teq(t, "rear") ? 1 : -1; }

static int parse_channel(const tok *t)
{
    for (int c = 0; c < AB_CH_COUNT; c++)
        if (teq(t, ab_channel_names[c]))
            return c;
    return -1;
}

/* the dimension and neutral value of a kind's parameter */
static ab_dim kind_dim(rt_fault_kind k)
{
    return k == RT_FK_OFFSET ? AB_DIM_PRESSURE : k == RT_FK_GAIN ? AB_DIM_NONE : AB_DIM_AREA;
}
static const char *kind_param(rt_fault_kind k)
{
    return k == RT_FK_OFFSET ? "offset" : k == RT_FK_GAIN ? "gain" : "area";
}

#define FAIL(col, ...)                                                                                                 \
    do {                                                                                                               \
        int o_ = snprintf(err, errlen, "%s:%d:%d: ", name, line, (col));                                               \
        if (o_ > 0 && (size_t)o_ < errlen)                                                                             \
            snprintf(err + o_, errlen - (size_t)o_, __VA_ARGS__);                                                      \
        return -1;                                                                                                     \
    } while (0)

/* One line's tokens after the time: fills the event. */
static int parse_action(rt_scenario *s, rt_event *ev, const tok *t, int nt, int col0, const char *name, int line,
                        char *err, size_t errlen)
{
    char msg[256];
    int i = 0;
    ev->op = RT_EV_SET;
    ev->fault = -1;
    ev->clear_channel = -1;
    if (i < nt && teq(&t[i], "clear")) {
        ev->op = RT_EV_CLEAR;
        i++;
    } else if (i < nt && teq(&t[i], "ramp")) {
        ev->op = RT_EV_RAMP;
        i++;
    }
    if (i >= nt)
        FAIL(i > 0 ? t[i - 1].col + (int)t[i - 1].len : col0,
             "missing fault (valid: leak, leak_tank, leak_control, loss, "
             "sensor, drop, clear, ramp)");
    const tok *w = &t[i++];
    rt_fault_kind kind = RT_FK_KINDS;
    int where = -1;
    const tok *mname = NULL;
    if (ev->op == RT_EV_CLEAR && teq(w, "all")) {
        if (i < nt)
            FAIL(t[i].col, "unexpected '%.*s' after 'clear all'", (int)t[i].len, t[i].s);
        ev->op = RT_EV_CLEAR_ALL;
        return 0;
    }
    if (teq(w, "leak") || teq(w, "leak_tank") || teq(w, "loss")) {
        kind = teq(w, "leak") ? RT_FK_LEAK : teq(w, "leak_tank") ? RT_FK_LEAK_TANK : RT_FK_LOSS;
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'%.*s' needs a circuit (valid: front, rear)", (int)w->len, w->s);
        where = parse_circuit(&t[i]);
        if (where < 0)
            FAIL(t[i].col, "unknown circuit '%.*s' (valid: front, rear)", (int)t[i].len, t[i].s);
        i++;
    } else if (teq(w, "leak_control")) {
        kind = RT_FK_LEAK_CONTROL;
    } else if (teq(w, "drop")) {
        kind = RT_FK_DROP;
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'drop' needs an output message name (e.g. HIL_Pressures1)");
        if (t[i].len >= RT_SCN_NAME)
            FAIL(t[i].col, "message name longer than %d characters", RT_SCN_NAME - 1);
        mname = &t[i++];
    } else if (teq(w, "sensor")) {
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'sensor' needs a channel (valid: front, rear, p22, p21, control, "
                                       "tank_front, tank_rear)");
        where = parse_channel(&t[i]);
        if (where < 0)
            FAIL(t[i].col, "unknown channel '%.*s' (valid: front, rear, p22, p21, control, tank_front, tank_rear)",
                 (int)t[i].len, t[i].s);
        i++;
        if (i >= nt) {
            if (ev->op == RT_EV_CLEAR) {
                ev->clear_channel = where;
                return 0;
            }
            FAIL(t[i - 1].col + (int)t[i - 1].len, "missing sensor fault (valid: offset=PRESSURE, gain=NUMBER, stuck, "
                                                   "error, na)");
        }
        const tok *k = &t[i];
        size_t klen = k->len;
        const char *eq = memchr(k->s, '=', k->len);
        if (eq)
            klen = (size_t)(eq - k->s);
        tok kw = {k->s, klen, k->col};
        if (teq(&kw, "offset"))
            kind = RT_FK_OFFSET;
        else if (teq(&kw, "gain"))
            kind = RT_FK_GAIN;
        else if (teq(&kw, "stuck"))
            kind = RT_FK_STUCK;
        else if (teq(&kw, "error"))
            kind = RT_FK_ERROR;
        else if (teq(&kw, "na"))
            kind = RT_FK_NA;
        else
            FAIL(k->col, "unknown sensor fault '%.*s' (valid: offset=PRESSURE, gain=NUMBER, stuck, error, na)",
                 (int)klen, k->s);
        if (kind >= RT_FK_STUCK || ev->op == RT_EV_CLEAR) {
            if (eq)
                FAIL(k->col, "'%.*s' takes no value here", (int)klen, k->s);
            i++;
        }
    } else {
        FAIL(w->col, "unknown fault '%.*s' (valid: leak, leak_tank, leak_control, loss, sensor, drop, clear, ramp)",
             (int)w->len, w->s);
    }
    if (ev->op == RT_EV_RAMP && (kind == RT_FK_LOSS || kind >= RT_FK_STUCK))
        FAIL(w->col, "'%s' cannot be ramped (valid: leak, leak_tank, leak_control, sensor CHANNEL offset|gain)",
             kind_word[kind]);
    int f = find_fault(s, kind, where, mname);
    if (f == -2)
        FAIL(w->col, "more than %d distinct faults", RT_SCN_MAX_FAULTS);
    ev->fault = f;
    bool has_value = kind <= RT_FK_LEAK_CONTROL || kind == RT_FK_OFFSET || kind == RT_FK_GAIN;
    if (ev->op != RT_EV_CLEAR && has_value) {
        const char *p = kind_param(kind);
        if (i >= nt)
            FAIL(t[i - 1].col + (int)t[i - 1].len, "missing %s=VALUE (%s)", p, ab_dim_units(kind_dim(kind)));
        const tok *v = &t[i++];
        size_t pl = strlen(p);
        if (v->len <= pl || strncmp(v->s, p, pl) != 0 || v->s[pl] != '=')
            FAIL(v->col, "expected %s=VALUE, got '%.*s'", p, (int)v->len, v->s);
        const char *val = v->s + pl + 1;
        size_t vlen = v->len - pl - 1;
        int vcol = v->col + (int)pl + 1;
        if (ev->op == RT_EV_RAMP) {
            const char *dd = NULL;
            for (size_t j = 0; j + 1 < vlen; j++)
                if (val[j] == '.' && val[j + 1] == '.') {
                    dd = val + j;
                    break;
                }
            if (!dd)
                FAIL(vcol, "a ramp needs %s=FROM..TO (e.g. area=0..3mm2)", p);
            size_t la = (size_t)(dd - val), lb = vlen - la - 2;
            const char *b = dd + 2;
            if (quantity(b, lb, kind_dim(kind), &ev->b, msg, sizeof msg))
                FAIL(vcol + (int)la + 2, "%s", msg);
            char abuf[64];
            size_t na = decimal_len(val, la);
            if (na == la && la > 0) { /* a bare FROM takes TO's unit */
                size_t nb = decimal_len(b, lb);
                if (la + (lb - nb) >= sizeof abuf)
                    FAIL(vcol, "value too long");
                memcpy(abuf, val, la);
                memcpy(abuf + la, b + nb, lb - nb);
                if (quantity(abuf, la + lb - nb, kind_dim(kind), &ev->a, msg, sizeof msg))
                    FAIL(vcol, "%s", msg);
            } else if (quantity(val, la, kind_dim(kind), &ev->a, msg, sizeof msg)) {
                FAIL(vcol, "%s", msg);
            }
            if (i >= nt || !teq(&t[i], "over"))
                FAIL(i < nt ? t[i].col : v->col + (int)v->len, "a ramp needs 'over DURATION' (e.g. over 1 s)");
            i++;
            if (i >= nt)
                FAIL(t[i - 1].col + (int)t[i - 1].len, "missing DURATION after 'over' (s, ms)");
            double d;
            const tok *dt = &t[i++];
            tok joined = *dt;
            if (i < nt && (teq(&t[i], "s") || teq(&t[i], "ms"))) {
                joined.len = (size_t)(t[i].s + t[i].len - dt->s);
                i++;
            }
            if (quantity(joined.s, joined.len, AB_DIM_TIME, &d, msg, sizeof msg))
                FAIL(dt->col, "%s", msg);
            if (!(d >= 1e-9 && d <= 1e6)) /* held as whole ns: a shorter ramp would be 0 ns */
                FAIL(dt->col, "ramp duration %g s: valid 1 ns .. 1e6 s", d);
            ev->dur_ns = (int64_t)llround(d * 1e9);
        } else if (quantity(val, vlen, kind_dim(kind), &ev->a, msg, sizeof msg)) {
            FAIL(vcol, "%s", msg);
        }
    }
    if (i < nt)
        FAIL(t[i].col, "unexpected '%.*s' at the end of the line", (int)t[i].len, t[i].s);
    return 0;
}

int rt_scenario_parse(const char *text, size_t len, const char *name, rt_scenario *s, char *err, size_t errlen)
{
    memset(s, 0, sizeof *s);
    snprintf(s->file, sizeof s->file, "%s", name);
    int line = 0;
    size_t pos = 0;
    int64_t t_prev = 0;
    while (pos < len) {
        line++;
        size_t e = pos;
        while (e < len && text[e] != '\n')
            e++;
        const char *l = text + pos;
        size_t ll = e - pos;
        pos = e + 1;
        tok t[MAX_TOK + 1];
        int nt = 0;
        for (size_t j = 0; j < ll;) {
            unsigned char c = (unsigned char)l[j];
            if (c == '#')
                break;
            if (c == ' ' || c == '\t' || c == '\r') {
                j++;
                continue;
            }
            if (c < 0x20 || c >= 0x7f)
                FAIL((int)j + 1, "byte 0x%02x is not allowed (text only)", c);
            size_t k = j;
            while (k < ll && l[k] != ' ' && l[k] != '\t' && l[k] != '\r' && l[k] != '#')
                k++;
            if (nt >= MAX_TOK)
                FAIL((int)j + 1, "too many words on the line (at most %d)", MAX_TOK);
            t[nt++] = (tok){l + j, k - j, (int)j + 1};
            j = k;
        }
        if (nt == 0)
            continue;
        if (s->n_events >= RT_SCN_MAX_EVENTS)
            FAIL(1, "more than %d events", RT_SCN_MAX_EVENTS);
        /* the time: "1.5", "1.5s", "1.5 s", "1500 ms" */
        int i = 1;
        tok tt = t[0];
        if (nt > 1 && (teq(&t[1], "s") || teq(&t[1], "ms"))) {
            tt.len = (size_t)(t[1].s + t[1].len - t[0].s);
            i = 2;
        }
        double ts;
        char msg[256];
        if (quantity(tt.s, tt.len, AB_DIM_TIME, &ts, msg, sizeof msg))
            FAIL(t[0].col, "time: %s", msg);
        if (!(ts >= 0.0 && ts <= 1e7))
            FAIL(t[0].col, "time %g s: valid 0 .. 1e7 s", ts);
        int64_t tns = (int64_t)llround(ts * 1e9);
        if (tns < t_prev)
            FAIL(t[0].col, "time %.9g s is before the previous event's %.9g s (times must not decrease)", ts,
                 (double)t_prev * 1e-9);
        t_prev = tns;
        rt_event *ev = &s->ev[s->n_events];
        memset(ev, 0, sizeof *ev);
        ev->t_ns = tns;
        ev->line = line;
        if (parse_action(s, ev, t + i, nt - i, t[i - 1].col + (int)t[i - 1].len, name, line, err, errlen))
            return -1;
        s->n_events++;
    }
    return 0;
}

int rt_scenario_load(const char *path, rt_scenario *s, char *err, size_t errlen)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    if (!S_ISREG(st.st_mode)) {
        snprintf(err, errlen, "%s: not a regular file", path);
        return -1;
    }
    if (st.st_size > (1 << 20)) {
        snprintf(err, errlen, "%s: larger than 1 MiB", path);
        return -1;
    }
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    char *buf = malloc((size_t)st.st_size + 1);
    size_t n = buf ? fread(buf, 1, (size_t)st.st_size, f) : 0;
    fclose(f);
    if (!buf) {
        snprintf(err, errlen, "%s: out of memory", path);
        return -1;
    }
    if (memchr(buf, '\0', n)) {
        free(buf);
        snprintf(err, errlen, "%s: contains a NUL byte (text only)", path);
        return -1;
    }
    int rc = rt_scenario_parse(buf, n, path, s, err, errlen);
    free(buf);
    return rc;
}

/* ---- at init ---- */

/* burst — loss of one circuit (R13 Annex 4, failure of a part of the
 * transmission): a severed delivery line, an orifice of effective area
 * `area` per chamber to atmosphere (eqs. 2.10-2.16, as leak, whose fitting
 * range stops at 2 mm2).  Range 0 .. 100 mm2: a severed 8 x 1 mm line has
 * a 28 mm2 bore (C_d A ~ 0.8 x 28 = 23 mm2; RT_LOSS_AREA_M2), a 12 mm line
 * ~ 80 mm2.  Registered by the rt layer (ab_effect_register) when a
 * scenario needs it; not a fitting parameter. */
static const ab_effect_param burst_params[] = {
    {"area", AB_DIM_AREA, 0.0, 0.0, 100e-6, "effective area C_d*A of the break per chamber, m2", 0},
};

static void burst_node(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c)
{
    if (c->node == AB_NODE_CONTROL)
        return; /* chambers only */
    double w = ab_orifice_flow(&m->gas, e->p[0], c->p, m->p_zero, NULL);
    c->w_kg_s -= w;
    c->w_vent_kg_s += w;
}

static const ab_effect_def rt_effect_burst = {
    .name = "burst",
    .summary = "severed delivery line (loss of a circuit): w -= w_orifice(C_d A_break, P, P_atm) per chamber",
    .params = burst_params,
    .n_params = 1,
    .test_spec = "burst:circuit=front,area=23mm2",
    .node = burst_node,
};

static int ch_circuit(int ch) { return (ch == AB_CH_FRONT || ch == AB_CH_22 || ch == AB_CH_TANK_FRONT) ? 0 : 1; }

static int ch_quantity(int ch)
{
    static const int q[AB_CH_COUNT] = {RT_OUT_P_FRONT,   RT_OUT_P_REAR,       RT_OUT_P_22,       RT_OUT_P_21,
                                       RT_OUT_P_CONTROL, RT_OUT_P_TANK_FRONT, RT_OUT_P_TANK_REAR};
    return q[ch];
}

/* find or add an instance "spec" after the vehicle's n_user ones */
static int want_inst(ab_effect_inst *fx, int *nfx, int n_user, const char *spec, char *err, size_t errlen)
{
    ab_effect_inst e;
    if (ab_effect_parse(spec, &e, err, errlen) != 0)
        return -1;
    for (int i = n_user; i < *nfx; i++)
        if (fx[i].def == e.def && fx[i].circuit == e.circuit && fx[i].channels == e.channels)
            return i;
    if (*nfx >= AB_MAX_EFFECTS) {
        snprintf(err, errlen, "the scenario needs more effect instances than fit beside the vehicle's %d (at most %d)",
                 n_user, AB_MAX_EFFECTS);
        return -1;
    }
    fx[*nfx] = e;
    return (*nfx)++;
}

int rt_fault_prepare(rt_scenario *s, const ab_effect_inst *fx_user, int n_user, ab_effect_inst *fx, int *nfx, char *err,
                     size_t errlen)
{
    if (n_user < 0 || n_user > AB_MAX_EFFECTS) {
        snprintf(err, errlen, "%d effects: valid 0 .. %d", n_user, AB_MAX_EFFECTS);
        return -1;
    }
    if (n_user > 0)
        memcpy(fx, fx_user, (size_t)n_user * sizeof *fx);
    *nfx = n_user;
    char spec[160];
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        const char *circ = f->where == 0 ? "front" : "rear";
        const char *chn = f->where >= 0 && f->where < AB_CH_COUNT ? ab_channel_names[f->where] : "";
        spec[0] = '\0';
        switch (f->kind) {
        case RT_FK_LEAK:
            snprintf(spec, sizeof spec, "leak:circuit=%s,area=0", circ);
            break;
        case RT_FK_LOSS:
            if (!ab_effect_find("burst") && ab_effect_register(&rt_effect_burst, err, errlen) != 0)
                return -1;
            snprintf(spec, sizeof spec, "burst:circuit=%s,area=0", circ);
            break;
        case RT_FK_LEAK_TANK:
            snprintf(spec, sizeof spec, "leak_tank:circuit=%s,area=0", circ);
            break;
        case RT_FK_LEAK_CONTROL:
            snprintf(spec, sizeof spec, "leak_control:circuit=rear,area=0");
            break;
        case RT_FK_OFFSET:
            snprintf(spec, sizeof spec, "sensor_offset:circuit=%s,channels=%s,offset=0",
                     ch_circuit(f->where) ? "rear" : "front", chn);
            break;
        case RT_FK_GAIN:
            snprintf(spec, sizeof spec, "sensor_gain:circuit=%s,channels=%s,gain=1",
                     ch_circuit(f->where) ? "rear" : "front", chn);
            break;
        default:
            break;
        }
        if (spec[0]) {
            f->inst[0] = want_inst(fx, nfx, n_user, spec, err, errlen);
            if (f->inst[0] < 0)
                return -1;
        }
        if (f->kind == RT_FK_STUCK || f->kind == RT_FK_ERROR || f->kind == RT_FK_NA)
            f->q = ch_quantity(f->where);
    }
    return 0;
}

static double neutral(const ab_effect_def *d) { return strcmp(d->name, "sensor_gain") == 0 ? 1.0 : 0.0; }

int rt_fault_resolve(rt_node *n, char *err, size_t errlen)
{
    rt_scenario *s = &n->scn;
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        if (f->kind == RT_FK_DROP) {
            for (int t = 0; t < n->n_tx; t++)
                if (strcmp(n->tx[t].msg->name, f->msg) == 0)
                    f->tx = t;
            if (f->tx < 0) {
                char valid[512];
                size_t o = 0;
                valid[0] = '\0';
                for (int t = 0; t < n->n_tx && o < sizeof valid; t++)
                    o += (size_t)snprintf(valid + o, sizeof valid - o, "%s%s", t ? ", " : "", n->tx[t].msg->name);
                snprintf(err, errlen, "%s: drop %s: not an output message of the node (valid: %s)", s->file, f->msg,
                         valid);
                return -1;
            }
        }
        f->value = f->inst[0] >= 0 ? neutral(n->model.fx[f->inst[0]].def) : 0.0;
    }
    for (int e = 0; e < s->n_events; e++) {
        rt_event *ev = &s->ev[e];
        ev->tick = (ev->t_ns + n->period_ns - 1) / n->period_ns;
        if (ev->fault < 0 || (ev->op != RT_EV_SET && ev->op != RT_EV_RAMP))
            continue;
        const rt_fault *f = &s->fault[ev->fault];
        if (f->inst[0] < 0 || f->kind == RT_FK_LOSS)
            continue;
        double lo, hi;
        const ab_effect_def *d = n->model.fx[f->inst[0]].def;
        ab_effect_param_range(d, 0, n->model.mode, &lo, &hi);
        double vals[2] = {ev->a, ev->op == RT_EV_RAMP ? ev->b : ev->a};
        for (int k = 0; k < 2; k++)
            if (!(vals[k] >= lo && vals[k] <= hi)) {
                snprintf(err, errlen, "%s:%d: %s %s %g %s is outside the effect %s's range %g .. %g %s (%s mode)",
                         s->file, ev->line, kind_word[f->kind], d->params[0].name, vals[k], ab_dim_si(d->params[0].dim),
                         d->name, lo, hi, ab_dim_si(d->params[0].dim), ab_mode_name(n->model.mode));
                return -1;
            }
    }
    s->next = 0;
    return 0;
}

/* ---- in the cycle (no heap) ---- */

/* Writes every scenario instance's parameter from the faults that act on it. */
static void push_effects(rt_node *n)
{
    rt_scenario *s = &n->scn;
    double v[AB_MAX_EFFECTS] = {0};
    bool used[AB_MAX_EFFECTS] = {false};
    for (int i = 0; i < s->n_faults; i++)
        for (int k = 0; k < 2; k++) {
            int in = s->fault[i].inst[k];
            if (in >= 0 && !used[in]) {
                used[in] = true;
                v[in] = neutral(n->model.fx[in].def);
            }
        }
    for (int i = 0; i < s->n_faults; i++) {
        const rt_fault *f = &s->fault[i];
        if (!f->active)
            continue;
        for (int k = 0; k < 2; k++) {
            int in = f->inst[k];
            if (in < 0)
                continue;
            if (f->kind == RT_FK_LOSS) {
                v[in] = RT_LOSS_AREA_M2;
            } else if (f->kind <= RT_FK_LEAK_CONTROL) {
                if (f->value > v[in])
                    v[in] = f->value; /* leaks of one node: the larger opening */
            } else {
                v[in] = f->value;
            }
        }
    }
    for (int in = 0; in < AB_MAX_EFFECTS; in++)
        if (used[in] && n->model.fx[in].p[0] != v[in])
            (void)ab_model_effect_set(&n->model, in, 0, v[in]); /* checked in range at init */
}

static void fault_off(rt_fault *f)
{
    f->active = false;
    f->ramp_ticks = 0;
    f->held_set = false;
}

void rt_fault_cycle(rt_node *n)
{
    rt_scenario *s = &n->scn;
    if (s->n_events == 0)
        return;
    int64_t now = (int64_t)n->stats.ticks; /* model time in periods */
    bool changed = false;
    while (s->next < s->n_events && s->ev[s->next].tick <= now) {
        const rt_event *ev = &s->ev[s->next++];
        n->stats.fault_switches++;
        n->latch_fault_switched = true;
        changed = true;
        switch (ev->op) {
        case RT_EV_CLEAR_ALL:
            for (int i = 0; i < s->n_faults; i++)
                fault_off(&s->fault[i]);
            break;
        case RT_EV_CLEAR:
            if (ev->fault >= 0)
                fault_off(&s->fault[ev->fault]);
            else
                for (int i = 0; i < s->n_faults; i++)
                    if (s->fault[i].kind >= RT_FK_OFFSET && s->fault[i].kind <= RT_FK_NA &&
                        s->fault[i].where == ev->clear_channel)
                        fault_off(&s->fault[i]);
            break;
        case RT_EV_SET: {
            rt_fault *f = &s->fault[ev->fault];
            f->active = true;
            f->ramp_ticks = 0;
            f->value = ev->a;
            break;
        }
        case RT_EV_RAMP: {
            rt_fault *f = &s->fault[ev->fault];
            f->active = true;
            f->ramp_a = ev->a;
            f->ramp_b = ev->b;
            f->ramp_t0 = ev->tick;
            f->ramp_ticks = (ev->dur_ns + n->period_ns - 1) / n->period_ns;
            if (f->ramp_ticks < 1)
                f->ramp_ticks = 1;
            f->value = ev->a;
            break;
        }
        }
    }
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        if (!f->active || f->ramp_ticks == 0)
            continue;
        int64_t k = now - f->ramp_t0;
        double x = k >= f->ramp_ticks ? 1.0 : (double)k / (double)f->ramp_ticks;
        f->value = f->ramp_a + (f->ramp_b - f->ramp_a) * x;
        if (k >= f->ramp_ticks)
            f->ramp_ticks = 0;
        changed = true;
    }
    if (changed)
        push_effects(n);
}

int rt_fault_active_count(const rt_node *n)
{
    int c = 0;
    for (int i = 0; i < n->scn.n_faults; i++)
        c += n->scn.fault[i].active;
    return c;
}

bool rt_fault_dropped(const rt_node *n, int tx)
{
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (f->active && f->kind == RT_FK_DROP && f->tx == tx)
            return true;
    }
    return false;
}

void rt_fault_outputs(rt_node *n, double *qv)
{
    for (int i = 0; i < n->scn.n_faults; i++) {
        rt_fault *f = &n->scn.fault[i];
        if (f->kind != RT_FK_STUCK || !f->active)
            continue;
        if (!f->held_set) { /* the value of the cycle in which it switched on */
            f->held = qv[f->q];
            f->held_set = true;
        }
        qv[f->q] = f->held;
    }
}

int rt_fault_raw(const rt_node *n, int q)
{
    int r = 0;
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (f->active && f->q == q && (f->kind == RT_FK_ERROR || f->kind == RT_FK_NA))
            r = f->kind == RT_FK_ERROR ? 1 : 2;
    }
    return r;
}
