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
    [RT_FK_LEAK] = "leak",
    [RT_FK_LEAK_TANK] = "leak_tank",
    [RT_FK_LEAK_CONTROL] = "leak_control",
    [RT_FK_LOSS] = "loss",
    [RT_FK_OFFSET] = "offset",
    [RT_FK_GAIN] = "gain",
    [RT_FK_NOISE] = "noise",
    [RT_FK_DRIFT] = "drift",
    [RT_FK_STUCK] = "stuck",
    [RT_FK_ERROR] = "error",
    [RT_FK_NA] = "na",
    [RT_FK_DROP] = "drop",
    [RT_FK_FREEZE_COUNTER] = "freeze_counter",
    [RT_FK_BAD_CHECKSUM] = "bad_checksum",
    [RT_FK_DELAY] = "delay",
    [RT_FK_STUCK_CLOSED] = "stuck_closed",
    [RT_FK_STUCK_OPEN] = "stuck_open",
    [RT_FK_COMPRESSOR] = "compressor",
    [RT_FK_RESTRICT] = "restrict",
    [RT_FK_LEAK_PORT] = "leak_port",
};

#define VALID_FAULTS                                                                                                   \
    "leak, leak_tank, leak_control, leak_port, loss, restrict, block, stuck_closed, stuck_open, compressor, sensor, "  \
    "signal, "                                                                                                         \
    "drop, "                                                                                                           \
    "freeze_counter, bad_checksum, delay, clear, ramp"
#define VALID_SENSOR "offset=PRESSURE, gain=NUMBER, noise=PRESSURE, drift=PRESSURE/s, stuck, error, na"
#define VALID_SIGNAL "offset=X, gain=X, noise=X, drift=X/s, stuck, error, na (X in the signal's DBC unit)"

/* kinds of a sensor channel or a signal */
static bool is_value_kind(rt_fault_kind k) { return k >= RT_FK_OFFSET && k <= RT_FK_NA; }
/* kinds that name a message (signal faults name one too) */
static bool is_msg_kind(rt_fault_kind k) { return k >= RT_FK_DROP && k <= RT_FK_DELAY; }
/* kinds that take PARAM=VALUE */
static bool has_value(rt_fault_kind k)
{
    return k <= RT_FK_LEAK_CONTROL || (k >= RT_FK_OFFSET && k <= RT_FK_DRIFT) || k == RT_FK_DELAY ||
           k == RT_FK_COMPRESSOR || k == RT_FK_RESTRICT || k == RT_FK_LEAK_PORT;
}
static bool can_ramp(rt_fault_kind k)
{
    return k <= RT_FK_LEAK_CONTROL || (k >= RT_FK_OFFSET && k <= RT_FK_DRIFT) || k == RT_FK_COMPRESSOR ||
           k == RT_FK_RESTRICT || k == RT_FK_LEAK_PORT;
}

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

/* the fault of this kind on this target, added if new; -2 when the table is full */
static int find_fault(rt_scenario *s, rt_fault_kind kind, int where, const tok *msg, const tok *sig)
{
    for (int i = 0; i < s->n_faults; i++) {
        const rt_fault *f = &s->fault[i];
        if (f->kind != kind || f->where != where || f->on_signal != (sig != NULL))
            continue;
        if (msg && !teq(msg, f->msg))
            continue;
        if (sig && !teq(sig, f->sig))
            continue;
        return i;
    }
    if (s->n_faults >= RT_SCN_MAX_FAULTS)
        return -2;
    rt_fault *f = &s->fault[s->n_faults];
    memset(f, 0, sizeof *f);
    f->kind = kind;
    f->where = where;
    f->on_signal = sig != NULL;
    f->inst[0] = f->inst[1] = -1;
    f->tx = -1;
    f->sig_index = -1;
    f->q = -1;
    f->dline = -1;
    f->seed = 1;
    if (msg)
        snprintf(f->msg, sizeof f->msg, "%.*s", (int)msg->len, msg->s);
    if (sig)
        snprintf(f->sig, sizeof f->sig, "%.*s", (int)sig->len, sig->s);
    return s->n_faults++;
}

static int parse_circuit(const tok *t) { return teq(t, "front") ? 0 : teq(t, "rear") ? 1 : -1; }
static int parse_port(const tok *t)
{
    return teq(t, "p22") ? RT_PORT_22 : teq(t, "p21") ? RT_PORT_21 : teq(t, "p2") ? RT_PORT_2 : -1;
}

static int parse_valve(const tok *t)
{
    return teq(t, "fbv_front")  ? RT_VALVE_FBV_FRONT
           : teq(t, "fbv_rear") ? RT_VALVE_FBV_REAR
           : teq(t, "relay")    ? RT_VALVE_RELAY
                                : -1;
}

static int parse_channel(const tok *t)
{
    for (int c = 0; c < AB_CH_COUNT; c++)
        if (teq(t, ab_channel_names[c]))
            return c;
    return -1;
}

/* the dimension and the name of a kind's parameter */
static ab_dim kind_dim(rt_fault_kind k)
{
    return k == RT_FK_RESTRICT                                         ? AB_DIM_RATIO
           : k == RT_FK_GAIN || k == RT_FK_COMPRESSOR                  ? AB_DIM_NONE
           : k == RT_FK_OFFSET || k == RT_FK_NOISE || k == RT_FK_DRIFT ? AB_DIM_PRESSURE
           : k == RT_FK_DELAY                                          ? AB_DIM_TIME
                                                                       : AB_DIM_AREA;
}
static const char *kind_param(rt_fault_kind k)
{
    return k <= RT_FK_LOSS || k == RT_FK_LEAK_PORT ? "area"
           : k == RT_FK_DELAY                      ? "by"
           : k == RT_FK_COMPRESSOR                 ? "delivery"
           : k == RT_FK_RESTRICT                   ? "open"
           : k < RT_FK_KINDS                       ? kind_word[k]
                                                   : "value";
}

/* A value of a kind: a quantity with a unit, or (bare) a plain decimal in
 * the DBC signal's unit.  -1 with a message (no location). */
static int value_of(const char *s, size_t len, rt_fault_kind kind, bool bare, double *out, char *msg, size_t msglen)
{
    if (!bare)
        return quantity(s, len, kind_dim(kind), out, msg, msglen);
    char buf[64];
    if (len == 0 || len >= sizeof buf || decimal_len(s, len) != len) {
        snprintf(msg, msglen, "'%.*s' is not a bare decimal number (a signal's values are in its DBC unit)",
                 (int)(len < 40 ? len : 40), s);
        return -1;
    }
    memcpy(buf, s, len);
    buf[len] = '\0';
    *out = strtod(buf, NULL);
    return 0;
}

#define FAIL(col, ...)                                                                                                 \
    do {                                                                                                               \
        int o_ = snprintf(err, errlen, "%s:%d:%d: ", name, line, (col));                                               \
        if (o_ > 0 && (size_t)o_ < errlen)                                                                             \
            snprintf(err + o_, errlen - (size_t)o_, __VA_ARGS__);                                                      \
        return -1;                                                                                                     \
    } while (0)

/* "offset", "gain=1.1", "stuck" ...: the kind of a sensor / signal fault, RT_FK_KINDS if none */
static rt_fault_kind value_kind(const tok *k, size_t *klen, const char **eq)
{
    *klen = k->len;
    *eq = memchr(k->s, '=', k->len);
    if (*eq)
        *klen = (size_t)(*eq - k->s);
    tok kw = {k->s, *klen, k->col};
    for (int c = RT_FK_OFFSET; c <= RT_FK_NA; c++)
        if (teq(&kw, kind_word[c]))
            return (rt_fault_kind)c;
    return RT_FK_KINDS;
}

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
        FAIL(i > 0 ? t[i - 1].col + (int)t[i - 1].len : col0, "missing fault (valid: " VALID_FAULTS ")");
    const tok *w = &t[i++];
    rt_fault_kind kind = RT_FK_KINDS;
    int where = -1;
    const tok *mname = NULL;
    tok mtok, stok;
    bool on_signal = false, fail_now = false;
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
    } else if (teq(w, "restrict") || teq(w, "block")) {
        kind = RT_FK_RESTRICT;
        if (teq(w, "block")) { /* restrict open=0 */
            if (ev->op == RT_EV_RAMP)
                FAIL(w->col, "'block' is switched on (ramp: ramp restrict CIRCUIT open=FROM..TO over DURATION)");
            fail_now = true;
        }
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'%.*s' needs a circuit (valid: front, rear)", (int)w->len, w->s);
        where = parse_circuit(&t[i]);
        if (where < 0)
            FAIL(t[i].col, "unknown circuit '%.*s' (valid: front, rear)", (int)t[i].len, t[i].s);
        i++;
    } else if (teq(w, "leak_control")) {
        kind = RT_FK_LEAK_CONTROL;
    } else if (teq(w, "leak_port")) {
        kind = RT_FK_LEAK_PORT;
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'leak_port' needs a port (valid: p22, p21, p2)");
        where = parse_port(&t[i]);
        if (where < 0)
            FAIL(t[i].col, "unknown port '%.*s' (valid: p22 (FBV port 22), p21 (FBV port 21), p2 (relay port 2))",
                 (int)t[i].len, t[i].s);
        i++;
    } else if (teq(w, "stuck_closed") || teq(w, "stuck_open")) {
        kind = teq(w, "stuck_closed") ? RT_FK_STUCK_CLOSED : RT_FK_STUCK_OPEN;
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'%s' needs a valve (valid: fbv_front, fbv_rear, relay)", kind_word[kind]);
        where = parse_valve(&t[i]);
        if (where < 0)
            FAIL(t[i].col, "unknown valve '%.*s' (valid: fbv_front (port 22 seat), fbv_rear (port 21), relay)",
                 (int)t[i].len, t[i].s);
        i++;
    } else if (teq(w, "compressor")) {
        kind = RT_FK_COMPRESSOR;
        if (i < nt && teq(&t[i], "fail")) {
            if (ev->op != RT_EV_SET)
                FAIL(t[i].col, "'compressor fail' is switched on (ramp: compressor delivery=FROM..TO; clear: clear "
                               "compressor)");
            i++;
            fail_now = true;
        }
    } else if (teq(w, "drop") || teq(w, "freeze_counter") || teq(w, "bad_checksum") || teq(w, "delay")) {
        for (int c = RT_FK_DROP; c <= RT_FK_DELAY; c++)
            if (teq(w, kind_word[c]))
                kind = (rt_fault_kind)c;
        if (i >= nt)
            FAIL(w->col + (int)w->len, "'%s' needs an output message name (e.g. %s)", kind_word[kind],
                 kind == RT_FK_DROP || kind == RT_FK_DELAY ? "HIL_Pressures1" : "HIL_Status");
        if (t[i].len >= RT_SCN_NAME)
            FAIL(t[i].col, "message name longer than %d characters", RT_SCN_NAME - 1);
        mname = &t[i++];
    } else if (teq(w, "sensor") || teq(w, "signal")) {
        on_signal = teq(w, "signal");
        if (i >= nt)
            FAIL(w->col + (int)w->len,
                 on_signal ? "'signal' needs MESSAGE.SIGNAL (e.g. HIL_Strokes.PushRodStrokeFront)"
                           : "'sensor' needs a channel (valid: front, rear, p22, p21, control, tank_front, tank_rear)");
        if (on_signal) {
            const char *dot = memchr(t[i].s, '.', t[i].len);
            size_t ml = dot ? (size_t)(dot - t[i].s) : 0;
            if (!dot || ml == 0 || ml + 1 >= t[i].len)
                FAIL(t[i].col, "'%.*s' is not MESSAGE.SIGNAL (e.g. HIL_Strokes.PushRodStrokeFront)", (int)t[i].len,
                     t[i].s);
            if (ml >= RT_SCN_NAME || t[i].len - ml - 1 >= RT_SCN_NAME)
                FAIL(t[i].col, "message or signal name longer than %d characters", RT_SCN_NAME - 1);
            mtok = (tok){t[i].s, ml, t[i].col};
            stok = (tok){dot + 1, t[i].len - ml - 1, t[i].col + (int)ml + 1};
            mname = &mtok;
        } else {
            where = parse_channel(&t[i]);
            if (where < 0)
                FAIL(t[i].col, "unknown channel '%.*s' (valid: front, rear, p22, p21, control, tank_front, tank_rear)",
                     (int)t[i].len, t[i].s);
        }
        i++;
        if (i >= nt) {
            if (ev->op == RT_EV_CLEAR && !on_signal) {
                ev->clear_channel = where;
                return 0;
            }
            if (ev->op == RT_EV_CLEAR) { /* every fault on the signal: one of them names it */
                for (int f = 0; f < s->n_faults; f++)
                    if (s->fault[f].on_signal && teq(&mtok, s->fault[f].msg) && teq(&stok, s->fault[f].sig)) {
                        ev->fault = f;
                        ev->clear_signal = true;
                        return 0;
                    }
                FAIL(t[i - 1].col, "no fault on signal %.*s before this line", (int)t[i - 1].len, t[i - 1].s);
            }
            FAIL(t[i - 1].col + (int)t[i - 1].len, "missing %s fault (valid: %s)", on_signal ? "signal" : "sensor",
                 on_signal ? VALID_SIGNAL : VALID_SENSOR);
        }
        const tok *k = &t[i];
        size_t klen;
        const char *eq;
        kind = value_kind(k, &klen, &eq);
        if (kind == RT_FK_KINDS)
            FAIL(k->col, "unknown %s fault '%.*s' (valid: %s)", on_signal ? "signal" : "sensor", (int)klen, k->s,
                 on_signal ? VALID_SIGNAL : VALID_SENSOR);
        if (kind >= RT_FK_STUCK || ev->op == RT_EV_CLEAR) {
            if (eq)
                FAIL(k->col, "'%.*s' takes no value here", (int)klen, k->s);
            i++;
        }
    } else {
        FAIL(w->col, "unknown fault '%.*s' (valid: " VALID_FAULTS ")", (int)w->len, w->s);
    }
    if (ev->op == RT_EV_RAMP && !can_ramp(kind))
        FAIL(w->col,
             "'%s' cannot be ramped (valid: leak, leak_tank, leak_control, leak_port, restrict, compressor, sensor "
             "CHANNEL or "
             "signal MSG.SIG with offset|gain|noise|drift)",
             kind_word[kind]);
    int f = find_fault(s, kind, where, mname, on_signal ? &stok : NULL);
    if (f == -2)
        FAIL(w->col, "more than %d distinct faults", RT_SCN_MAX_FAULTS);
    ev->fault = f;
    if (ev->op != RT_EV_CLEAR && has_value(kind) && !fail_now) {
        const char *p = kind_param(kind);
        if (i >= nt)
            FAIL(t[i - 1].col + (int)t[i - 1].len, "missing %s=VALUE (%s)", p,
                 on_signal ? "a bare decimal in the signal's DBC unit" : ab_dim_units(kind_dim(kind)));
        const tok *v = &t[i++];
        size_t pl = strlen(p);
        if (v->len <= pl || strncmp(v->s, p, pl) != 0 || v->s[pl] != '=')
            FAIL(v->col, "expected %s=VALUE, got '%.*s'", p, (int)v->len, v->s);
        const char *val = v->s + pl + 1;
        size_t vlen = v->len - pl - 1;
        int vcol = v->col + (int)pl + 1;
        if (kind == RT_FK_DRIFT) { /* a rate: VALUE/s */
            if (vlen < 3 || val[vlen - 2] != '/' || val[vlen - 1] != 's')
                FAIL(vcol, "drift is a rate: drift=%s/s, got '%.*s'", on_signal ? "X" : "PRESSURE", (int)vlen, val);
            vlen -= 2;
        }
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
            if (value_of(b, lb, kind, on_signal, &ev->b, msg, sizeof msg))
                FAIL(vcol + (int)la + 2, "%s", msg);
            char abuf[64];
            size_t na = decimal_len(val, la);
            if (!on_signal && na == la && la > 0) { /* a bare FROM takes TO's unit */
                size_t nb = decimal_len(b, lb);
                if (la + (lb - nb) >= sizeof abuf)
                    FAIL(vcol, "value too long");
                memcpy(abuf, val, la);
                memcpy(abuf + la, b + nb, lb - nb);
                if (quantity(abuf, la + lb - nb, kind_dim(kind), &ev->a, msg, sizeof msg))
                    FAIL(vcol, "%s", msg);
            } else if (value_of(val, la, kind, on_signal, &ev->a, msg, sizeof msg)) {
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
        } else {
            if (value_of(val, vlen, kind, on_signal, &ev->a, msg, sizeof msg))
                FAIL(vcol, "%s", msg);
            ev->b = ev->a;
        }
        if (!isfinite(ev->a) || !isfinite(ev->b) || fabs(ev->a) > 1e9 || fabs(ev->b) > 1e9)
            FAIL(vcol, "%s: valid magnitude up to 1e9", p);
        if (kind == RT_FK_NOISE && (ev->a < 0.0 || ev->b < 0.0))
            FAIL(vcol, "noise is a standard deviation: valid >= 0");
        if (kind == RT_FK_COMPRESSOR && !(ev->a >= 0.0 && ev->a <= 1.0 && ev->b >= 0.0 && ev->b <= 1.0))
            FAIL(vcol, "delivery: valid 0 .. 1 (0 failed, 1 healthy)");
        if (kind == RT_FK_RESTRICT && !(ev->a >= 0.0 && ev->a <= 1.0 && ev->b >= 0.0 && ev->b <= 1.0))
            FAIL(vcol, "open: valid 0 .. 1 or 0 .. 100%% (0 blocked, 1 free)");
        if (kind == RT_FK_DELAY && !(ev->a > 0.0 && ev->a <= 60.0))
            FAIL(vcol, "delay %g s: valid above 0 .. 60 s", ev->a);
        if (kind == RT_FK_NOISE && i < nt && t[i].len > 5 && strncmp(t[i].s, "seed=", 5) == 0) {
            const char *q = t[i].s + 5;
            size_t ql = t[i].len - 5;
            uint64_t seed = 0;
            for (size_t j = 0; j < ql; j++) {
                if (!isdigit((unsigned char)q[j]) || ql > 10)
                    FAIL(t[i].col + 5, "seed '%.*s': a decimal integer 0 .. 4294967295", (int)ql, q);
                seed = seed * 10u + (uint64_t)(q[j] - '0');
            }
            if (seed > 0xFFFFFFFFu)
                FAIL(t[i].col + 5, "seed '%.*s': a decimal integer 0 .. 4294967295", (int)ql, q);
            s->fault[f].seed = (uint32_t)seed;
            i++;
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
            while (k < ll && l[k] != ' ' && l[k] != '\t' && l[k] != '\r' && l[k] != '#') {
                unsigned char b = (unsigned char)l[k];
                if (b < 0x20 || b >= 0x7f) /* inside a word too: a name must not end at a NUL */
                    FAIL((int)k + 1, "byte 0x%02x is not allowed (text only)", b);
                k++;
            }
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

/* fbv_inlet_stuck / relay_inlet_stuck — a valve's inlet (supply) seat held
 * at a fraction of its full area whatever the valve's law (effect.h, valve
 * hook): opening 0 stuck closed, 1 stuck open; `stuck` blends from the law
 * (0, the neutral size the scenario enables it at) to the held seat (1).
 * The exhaust seat keeps its law.  Full area: C_d x inlet_area (physical),
 * C_d x orifice_area (thesis mode: the area of a unit command). */
static const ab_effect_param seat_params[] = {
    {"stuck", AB_DIM_NONE, 0.0, 0.0, 1.0, "0 the valve's law .. 1 the seat held at `opening`", 0},
    {"opening", AB_DIM_NONE, 0.0, 0.0, 1.0, "held opening, fraction of the full inlet area: 0 closed, 1 open", 0},
};

static void seat_hold(const ab_effect_inst *e, const ab_model *m, int node, double *a_in)
{
    const ab_params *p = &m->par;
    bool phys = m->mode != AB_MODE_THESIS;
    double full = node == AB_NODE_REAR
                      ? p->relay.discharge_coeff * (phys ? p->relay.inlet_area_m2 : p->relay.orifice_area_m2)
                      : p->fbv.discharge_coeff * (phys ? p->fbv.inlet_area_m2 : p->fbv.orifice_area_m2);
    *a_in = (1.0 - e->p[0]) * *a_in + e->p[0] * e->p[1] * full;
}

static void fbv_seat(const ab_effect_inst *e, const ab_model *m, int node, double *a_in, double *a_ex)
{
    (void)a_ex;
    if (node != AB_NODE_REAR) /* port 22 (front circuit), port 21 (rear) */
        seat_hold(e, m, node, a_in);
}

static void relay_seat(const ab_effect_inst *e, const ab_model *m, int node, double *a_in, double *a_ex)
{
    (void)a_ex;
    if (node == AB_NODE_REAR)
        seat_hold(e, m, node, a_in);
}

static const ab_effect_def rt_effect_fbv_seat = {
    .name = "fbv_inlet_stuck",
    .summary = "foot brake valve inlet seat held: A_in = (1 - stuck) A_law + stuck opening A_full",
    .params = seat_params,
    .n_params = 2,
    .test_spec = "fbv_inlet_stuck:circuit=both,stuck=1,opening=0",
    .valve = fbv_seat,
};

static const ab_effect_def rt_effect_relay_seat = {
    .name = "relay_inlet_stuck",
    .summary = "relay valve supply seat held: A_in = (1 - stuck) A_law + stuck opening A_full",
    .params = seat_params,
    .n_params = 2,
    .test_spec = "relay_inlet_stuck:circuit=rear,stuck=1,opening=0",
    .valve = relay_seat,
};

/* compressor_fail — the compressor delivers `delivery` of its flow while the
 * governor runs it (effect.h, charge hook): 1 healthy (the neutral size), 0
 * failed (a broken drive belt, a stuck unloader). */
static const ab_effect_param compressor_params[] = {
    {"delivery", AB_DIM_NONE, 1.0, 0.0, 1.0, "fraction of compressor.flow that reaches the tanks: 1 healthy, 0 failed",
     0},
};

static void compressor_charge(const ab_effect_inst *e, const ab_model *m, double *w_kg_s)
{
    (void)m;
    *w_kg_s *= e->p[0];
}

static const ab_effect_def rt_effect_compressor = {
    .name = "compressor_fail",
    .summary = "compressor delivery: w_charge = delivery x compressor.flow while it runs",
    .params = compressor_params,
    .n_params = 1,
    .test_spec = "compressor_fail:delivery=0",
    .charge = compressor_charge,
};

/* line_restrict — a blocked or restricted delivery line (a kinked or
 * crushed hose, a frozen or clogged fitting) at the valve's delivery port:
 * the seats of the valve feeding the circuit's chambers (FBV port 22 for
 * the front, the relay valve for the rear; effect.h, valve hook) pass only
 * `open` of the C_d A their law gives, inlet and exhaust alike, so the
 * chambers fill and empty through the restriction, and with open = 0
 * (blocked) keep the air they have.  The flows follow from the areas, so
 * the air account closes.  A separate orifice in series with the seat
 * would combine with it (subsonic, roughly 1/A^2 = 1/A_seat^2 + 1/A_r^2);
 * the scaled seat is exact at 0 (blocked) and 1 (free) and in between a
 * restriction whose share of the flow area does not depend on the valve's
 * opening.  1 = free (the neutral size); not a fitting parameter
 * (pipe_friction / line_volume fit a line's loss at init). */
static const ab_effect_param restrict_params[] = {
    {"open", AB_DIM_RATIO, 1.0, 0.0, 1.0, "share of the valve's C_d A the line passes: 1 free, 0 blocked", 0},
};

static void restrict_valve(const ab_effect_inst *e, const ab_model *m, int node, double *a_in, double *a_ex)
{
    (void)m;
    if (node == AB_NODE_CONTROL)
        return; /* the chambers' delivery lines, not the relay control line */
    *a_in *= e->p[0];
    *a_ex *= e->p[0];
}

static const ab_effect_def rt_effect_restrict = {
    .name = "line_restrict",
    .summary = "blocked / restricted delivery line at the valve: A_in, A_ex x open (0 blocked, 1 free)",
    .params = restrict_params,
    .n_params = 1,
    .test_spec = "line_restrict:circuit=front,open=0.3",
    .valve = restrict_valve,
};

/* leak_port — a leak at a valve's delivery port (a cracked fitting or a
 * hose split at the valve): an orifice of effective area C_d A from the
 * port to atmosphere, eqs. 2.10-2.16, added to the exhaust seat's C_d A
 * (effect.h, valve hook): the exhaust's flow is the orifice law from the
 * port's pressure to atmosphere and linear in the area, so this is exact
 * and the vented air is counted (m_exhaust).  Port 22 feeds the front
 * chambers (node AB_NODE_FRONT), port 21 the relay control (AB_NODE_CONTROL),
 * the relay's port 2 the rear chambers (AB_NODE_REAR); the physical mode's
 * port is the delivery line's first node, the thesis mode's (no lines) the
 * node itself.  One instance, one area per port; range 0 .. 2 mm2 as leak. */
static const ab_effect_param port_leak_params[] = {
    {"area22", AB_DIM_AREA, 0.0, 0.0, 2e-6, "effective leak area C_d*A at FBV port 22, m2", 0},
    {"area21", AB_DIM_AREA, 0.0, 0.0, 2e-6, "effective leak area C_d*A at FBV port 21, m2", 0},
    {"area2", AB_DIM_AREA, 0.0, 0.0, 2e-6, "effective leak area C_d*A at relay port 2, m2", 0},
};

static void port_leak_valve(const ab_effect_inst *e, const ab_model *m, int node, double *a_in, double *a_ex)
{
    (void)m;
    (void)a_in;
    *a_ex += e->p[node == AB_NODE_FRONT ? RT_PORT_22 : node == AB_NODE_CONTROL ? RT_PORT_21 : RT_PORT_2];
}

static const ab_effect_def rt_effect_port_leak = {
    .name = "leak_port",
    .summary = "leak at a valve's delivery port (22, 21, relay 2): A_ex += C_d A_leak of the port",
    .params = port_leak_params,
    .n_params = 3,
    .test_spec = "leak_port:circuit=both,area22=1mm2",
    .valve = port_leak_valve,
};

static int need_effect(const ab_effect_def *d, char *err, size_t errlen)
{
    return ab_effect_find(d->name) || ab_effect_register(d, err, errlen) == 0 ? 0 : -1;
}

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
        if (fx[i].def == e.def && fx[i].circuit == e.circuit && fx[i].channels == e.channels &&
            (e.def->n_params < 2 || fx[i].p[1] == e.p[1])) /* stuck closed and open: two instances */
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
        if ((f->kind == RT_FK_RESTRICT || f->kind == RT_FK_LEAK_PORT) && !f->on_signal)
            continue; /* below, after every other instance */
        const char *circ = f->where == 0 ? "front" : "rear";
        const char *chn = f->where >= 0 && f->where < AB_CH_COUNT ? ab_channel_names[f->where] : "";
        spec[0] = '\0';
        switch (f->on_signal ? RT_FK_KINDS : f->kind) {
        case RT_FK_LEAK:
            snprintf(spec, sizeof spec, "leak:circuit=%s,area=0", circ);
            break;
        case RT_FK_STUCK_CLOSED:
        case RT_FK_STUCK_OPEN: {
            bool relay = f->where == RT_VALVE_RELAY;
            if (need_effect(relay ? &rt_effect_relay_seat : &rt_effect_fbv_seat, err, errlen) != 0)
                return -1;
            snprintf(spec, sizeof spec, "%s:circuit=%s,stuck=0,opening=%d",
                     relay ? "relay_inlet_stuck" : "fbv_inlet_stuck", f->where == RT_VALVE_FBV_FRONT ? "front" : "rear",
                     f->kind == RT_FK_STUCK_OPEN);
            break;
        }
        case RT_FK_COMPRESSOR:
            if (need_effect(&rt_effect_compressor, err, errlen) != 0)
                return -1;
            snprintf(spec, sizeof spec, "compressor_fail:delivery=1");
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
            if (f->inst[0] < 0 && !f->cmd)
                return -1;
            f->unavailable = f->inst[0] < 0; /* a command's fault: refused, the node still runs */
            if (f->unavailable)
                err[0] = '\0';
        }
        if (!f->on_signal && f->kind >= RT_FK_NOISE && f->kind <= RT_FK_NA)
            f->q = ch_quantity(f->where);
    }
    /* the restrictions last: they scale the seat areas the other valve hooks
     * (stuck seats) leave, the line being downstream of the seat */
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        if (f->kind != RT_FK_RESTRICT || f->on_signal)
            continue;
        if (need_effect(&rt_effect_restrict, err, errlen) != 0)
            return -1;
        snprintf(spec, sizeof spec, "line_restrict:circuit=%s,open=1", f->where == 0 ? "front" : "rear");
        f->inst[0] = want_inst(fx, nfx, n_user, spec, err, errlen);
        if (f->inst[0] < 0 && !f->cmd)
            return -1;
        f->unavailable = f->inst[0] < 0;
        if (f->unavailable)
            err[0] = '\0';
    }
    /* the port leaks after them: the port (the line's first node) is downstream of the restriction, so its
       leak is not scaled by it; one instance, the port's area its parameter */
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        if (f->kind != RT_FK_LEAK_PORT || f->on_signal)
            continue;
        if (need_effect(&rt_effect_port_leak, err, errlen) != 0)
            return -1;
        f->inst[0] = want_inst(fx, nfx, n_user, "leak_port:circuit=both,area22=0,area21=0,area2=0", err, errlen);
        f->param = f->where;
        if (f->inst[0] < 0 && !f->cmd)
            return -1;
        f->unavailable = f->inst[0] < 0;
        if (f->unavailable)
            err[0] = '\0';
    }
    return 0;
}

static double neutral(const ab_effect_def *d)
{
    return strcmp(d->name, "sensor_gain") == 0 || strcmp(d->name, "compressor_fail") == 0 ||
                   strcmp(d->name, "line_restrict") == 0
               ? 1.0
               : 0.0;
}

/* a delay in periods, rounded up, at least one */
static int64_t delay_ticks(const rt_node *n, double d_s)
{
    int64_t t = (int64_t)ceil(d_s * 1e9 / (double)n->period_ns - 1e-9);
    return t < 1 ? 1 : t;
}

/* "A, B, C": the names of the node's output messages that pass `ok` */
static void tx_names(const rt_node *n, bool (*ok)(const rt_tx_msg *), char *buf, size_t len)
{
    size_t o = 0;
    buf[0] = '\0';
    for (int t = 0; t < n->n_tx && o < len; t++)
        if (ok(&n->tx[t]))
            o += (size_t)snprintf(buf + o, len - o, "%s%s", o ? ", " : "", n->tx[t].msg->name);
    if (o == 0)
        snprintf(buf, len, "none");
}
static bool any_tx(const rt_tx_msg *x) { return x->msg != NULL; }
static bool has_counter(const rt_tx_msg *x) { return x->counter_sig >= 0; }
static bool has_checksum(const rt_tx_msg *x) { return x->checksum_sig >= 0; }

/* frames of x in flight through a delay of `ticks`: one per cycle time and
 * the one leaving, and with send on change a full bucket and its refill */
static int64_t delay_frames(const rt_tx_msg *x, int64_t ticks)
{
    int64_t need = ticks / x->cycle_ticks + 1;
    if (x->n_oc > 0)
        need += (int64_t)((x->tokens_cap + (uint64_t)ticks * x->refill_per_tick + 999999u) / 1000000u);
    return need;
}

static int resolve_target(rt_node *n, rt_fault *f, char *err, size_t errlen)
{
    const rt_scenario *s = &n->scn;
    char valid[512];
    for (int t = 0; t < n->n_tx; t++)
        if (strcmp(n->tx[t].msg->name, f->msg) == 0)
            f->tx = t;
    if (f->tx < 0) {
        tx_names(n, any_tx, valid, sizeof valid);
        snprintf(err, errlen, "%s: %s %s: not an output message of the node (valid: %s)", s->file,
                 f->on_signal ? "signal" : kind_word[f->kind], f->msg, valid);
        return -1;
    }
    const rt_tx_msg *x = &n->tx[f->tx];
    if (f->on_signal) {
        for (size_t k = 0; k < x->msg->n_signals; k++)
            if (x->quantity[k] >= 0 && strcmp(x->msg->signals[k].name, f->sig) == 0)
                f->sig_index = (int)k;
        if (f->sig_index < 0) {
            size_t o = 0;
            valid[0] = '\0';
            for (size_t k = 0; k < x->msg->n_signals && o < sizeof valid; k++)
                if (x->quantity[k] >= 0)
                    o += (size_t)snprintf(valid + o, sizeof valid - o, "%s%s", o ? ", " : "", x->msg->signals[k].name);
            snprintf(err, errlen, "%s: signal %s.%s: not a model signal of the message (valid: %s)", s->file, f->msg,
                     f->sig, valid);
            return -1;
        }
        if (x->is_status) /* not reached: the status message binds no model quantity */
            return -1;
    } else if ((f->kind == RT_FK_FREEZE_COUNTER && x->counter_sig < 0) ||
               (f->kind == RT_FK_BAD_CHECKSUM && x->checksum_sig < 0)) {
        bool ctr = f->kind == RT_FK_FREEZE_COUNTER;
        tx_names(n, ctr ? has_counter : has_checksum, valid, sizeof valid);
        snprintf(err, errlen, "%s: %s %s: the message has no %s the node fills (valid: %s)", s->file,
                 kind_word[f->kind], f->msg,
                 ctr ? "rolling counter (a signal \"...Counter\")" : "checksum (a signal \"...Checksum\")", valid);
        return -1;
    } else if (f->kind == RT_FK_DELAY) {
        if (x->cycle_ticks == 0) {
            snprintf(err, errlen, "%s: delay %s: the message is not sent (no GenMsgCycleTime)", s->file, f->msg);
            return -1;
        }
        if (f->cmd)
            return 0; /* a command's: a line when it switches on (free_line) */
        int lines = 0;
        for (int i = 0; i < s->n_faults; i++)
            if (&s->fault[i] != f && s->fault[i].kind == RT_FK_DELAY && s->fault[i].dline >= 0)
                lines++;
        if (lines >= RT_MAX_DELAYS) {
            snprintf(err, errlen, "%s: delay %s: more than %d delayed messages (RT_MAX_DELAYS)", s->file, f->msg,
                     RT_MAX_DELAYS);
            return -1;
        }
        f->dline = lines;
    }
    return 0;
}

static void push_effects(rt_node *n);

int rt_fault_resolve(rt_node *n, char *err, size_t errlen)
{
    rt_scenario *s = &n->scn;
    memset(n->delay, 0, sizeof n->delay);
    for (int i = 0; i < s->n_faults; i++) {
        rt_fault *f = &s->fault[i];
        if ((f->on_signal || is_msg_kind(f->kind)) && !f->slot && resolve_target(n, f, err, errlen) != 0)
            return -1; /* a pool slot names its signal when a command takes it */
        if (f->kind == RT_FK_COMPRESSOR && !(n->model.mode == AB_MODE_PHYSICAL && n->model.par.compressor.enabled)) {
            snprintf(err, errlen,
                     "%s: compressor: the model has no compressor to fail (valid: the physical mode with "
                     "compressor.enabled = 1; %s mode, enabled = %g)",
                     s->file, ab_mode_name(n->model.mode), (double)n->model.par.compressor.enabled);
            return -1;
        }
        f->value = f->inst[0] >= 0 ? neutral(n->model.fx[f->inst[0]].def) : f->kind == RT_FK_GAIN ? 1.0 : 0.0;
    }
    for (int e = 0; e < s->n_events; e++) {
        rt_event *ev = &s->ev[e];
        ev->tick = (ev->t_ns + n->period_ns - 1) / n->period_ns;
        if (ev->fault < 0 || (ev->op != RT_EV_SET && ev->op != RT_EV_RAMP))
            continue;
        const rt_fault *f = &s->fault[ev->fault];
        if (f->kind == RT_FK_DELAY) { /* frames in flight: one per cycle time, and the one leaving */
            const rt_tx_msg *x = &n->tx[f->tx];
            int64_t ticks = delay_ticks(n, ev->a);
            int64_t need = delay_frames(x, ticks);
            if (need > RT_DELAY_FRAMES) {
                /* the longest delay that fits: frames per tick 1/cycle + refill, after the bucket */
                double per_tick = 1.0 / x->cycle_ticks + (x->n_oc > 0 ? (double)x->refill_per_tick * 1e-6 : 0.0);
                double room = RT_DELAY_FRAMES - 1 - (x->n_oc > 0 ? (double)x->tokens_cap * 1e-6 + 1.0 : 0.0);
                snprintf(err, errlen,
                         "%s:%d: delay %s by %g s: %lld frames in flight (every %u ms%s); at most %d "
                         "(RT_DELAY_FRAMES): valid up to %g s",
                         s->file, ev->line, f->msg, ev->a, (long long)need, (unsigned)x->msg->cycle_time_ms,
                         x->n_oc > 0 ? ", and on change" : "", RT_DELAY_FRAMES,
                         floor(room / per_tick) * (double)n->period_ns * 1e-9);
                return -1;
            }
            continue;
        }
        if (f->inst[0] < 0 || f->kind == RT_FK_LOSS || f->kind == RT_FK_STUCK_CLOSED || f->kind == RT_FK_STUCK_OPEN)
            continue;
        double lo, hi;
        const ab_effect_def *d = n->model.fx[f->inst[0]].def;
        ab_effect_param_range(d, f->param, n->model.mode, &lo, &hi);
        double vals[2] = {ev->a, ev->op == RT_EV_RAMP ? ev->b : ev->a};
        for (int k = 0; k < 2; k++)
            if (!(vals[k] >= lo && vals[k] <= hi)) {
                snprintf(err, errlen, "%s:%d: %s %s %g %s is outside the effect %s's range %g .. %g %s (%s mode)",
                         s->file, ev->line, kind_word[f->kind], d->params[f->param].name, vals[k],
                         ab_dim_si(d->params[f->param].dim), d->name, lo, hi, ab_dim_si(d->params[f->param].dim),
                         ab_mode_name(n->model.mode));
                return -1;
            }
    }
    s->next = 0;
    push_effects(n); /* every instance at its neutral size: idle until its fault switches on */
    return 0;
}

/* ---- in the cycle (no heap) ---- */

/* Writes every scenario instance's parameter from the faults that act on it. */
static void push_effects(rt_node *n)
{
    rt_scenario *s = &n->scn;
    double v[AB_MAX_EFFECTS][AB_EFFECT_MAX_PARAMS];
    bool used[AB_MAX_EFFECTS][AB_EFFECT_MAX_PARAMS] = {{false}};
    for (int i = 0; i < s->n_faults; i++)
        for (int k = 0; k < 2; k++) {
            int in = s->fault[i].inst[k], pk = s->fault[i].param;
            if (in >= 0 && !used[in][pk]) {
                used[in][pk] = true;
                v[in][pk] = neutral(n->model.fx[in].def);
            }
        }
    for (int i = 0; i < s->n_faults; i++) {
        const rt_fault *f = &s->fault[i];
        if (!f->active)
            continue;
        for (int k = 0; k < 2; k++) {
            int in = f->inst[k], pk = f->param;
            if (in < 0)
                continue;
            if (f->kind == RT_FK_LOSS) {
                v[in][pk] = RT_LOSS_AREA_M2;
            } else if (f->kind == RT_FK_STUCK_CLOSED || f->kind == RT_FK_STUCK_OPEN) {
                v[in][pk] = 1.0; /* held */
            } else if (f->kind <= RT_FK_LEAK_CONTROL || f->kind == RT_FK_LEAK_PORT) {
                if (f->value > v[in][pk])
                    v[in][pk] = f->value; /* leaks of one node: the larger opening */
            } else {
                v[in][pk] = f->value;
            }
        }
    }
    for (int in = 0; in < AB_MAX_EFFECTS; in++) {
        bool any = false, idle = true;
        double z = in < n->model.nfx ? neutral(n->model.fx[in].def) : 0.0;
        for (int pk = 0; pk < AB_EFFECT_MAX_PARAMS; pk++) {
            if (!used[in][pk])
                continue;
            any = true;
            if (n->model.fx[in].p[pk] != v[in][pk])
                (void)ab_model_effect_set(&n->model, in, pk, v[in][pk]); /* checked in range at init */
            idle &= v[in][pk] == z;
        }
        /* at its neutral size it does nothing: not evaluated (refused for an effect with states: then it runs) */
        if (any)
            (void)ab_model_effect_idle(&n->model, in, idle);
    }
}

static void fault_off(rt_fault *f)
{
    f->active = false;
    f->ramp_ticks = 0;
    f->held_set = false;
}

static void fault_on(rt_fault *f, int64_t now)
{
    if (!f->active) { /* drift starts from nothing; a ramp of a running drift goes on from where it is */
        f->acc = 0.0;
        f->acc_tick = now;
    }
    f->active = true;
}

static bool same_signal(const rt_fault *a, const rt_fault *b)
{
    return a->on_signal && b->on_signal && strcmp(a->msg, b->msg) == 0 && strcmp(a->sig, b->sig) == 0;
}

void rt_fault_cycle(rt_node *n)
{
    rt_scenario *s = &n->scn;
    if (s->n_faults == 0)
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
            if (ev->fault >= 0 && ev->clear_signal) {
                const rt_fault *g = &s->fault[ev->fault];
                for (int i = 0; i < s->n_faults; i++)
                    if (&s->fault[i] != g && same_signal(&s->fault[i], g))
                        fault_off(&s->fault[i]);
                fault_off(&s->fault[ev->fault]);
            } else if (ev->fault >= 0) {
                fault_off(&s->fault[ev->fault]);
            } else {
                for (int i = 0; i < s->n_faults; i++)
                    if (is_value_kind(s->fault[i].kind) && !s->fault[i].on_signal &&
                        s->fault[i].where == ev->clear_channel)
                        fault_off(&s->fault[i]);
            }
            break;
        case RT_EV_SET: {
            rt_fault *f = &s->fault[ev->fault];
            fault_on(f, now);
            f->ramp_ticks = 0;
            f->value = ev->a;
            break;
        }
        case RT_EV_RAMP: {
            rt_fault *f = &s->fault[ev->fault];
            fault_on(f, now);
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
        if (f->kind == RT_FK_DRIFT) { /* the rate so far, before it changes */
            f->acc += f->value * (double)(now - f->acc_tick) * (double)n->period_ns * 1e-9;
            f->acc_tick = now;
        }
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

bool rt_fault_msg(const rt_node *n, rt_fault_kind kind, int tx)
{
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (f->active && f->kind == kind && !f->on_signal && f->tx == tx)
            return true;
    }
    return false;
}

int rt_fault_delay(const rt_node *n, int tx, int64_t *ticks)
{
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (f->active && f->kind == RT_FK_DELAY && f->tx == tx) {
            *ticks = delay_ticks(n, f->value);
            return f->dline;
        }
    }
    return -1;
}

bool rt_fault_delay_on(const rt_node *n, int line)
{
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (f->kind == RT_FK_DELAY && f->dline == line)
            return f->active;
    }
    return false;
}

/* splitmix64 (Steele, Lea, Flood 2014): a stateless hash, so noise depends
 * on (seed, fault, tick) only, never on how many cycles ran */
static uint64_t mix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/* a standard normal deviate (Box-Muller) for fault i at tick k */
static double gauss(uint32_t seed, int i, int64_t k)
{
    uint64_t h1 = mix64(mix64(((uint64_t)seed << 8) ^ (uint64_t)i) ^ (uint64_t)k);
    uint64_t h2 = mix64(h1);
    double u1 = ((double)(h1 >> 11) + 1.0) * 0x1p-53; /* (0, 1] */
    double u2 = (double)(h2 >> 11) * 0x1p-53;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

void rt_fault_outputs(rt_node *n, double *qv)
{
    int64_t now = (int64_t)n->stats.ticks;
    double period_s = (double)n->period_ns * 1e-9;
    for (int i = 0; i < n->scn.n_faults; i++) { /* drift: integrate the rate to now */
        rt_fault *f = &n->scn.fault[i];
        if (f->kind == RT_FK_DRIFT && f->active) {
            f->acc += f->value * (double)(now - f->acc_tick) * period_s;
            f->acc_tick = now;
        }
    }
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (!f->active || f->on_signal)
            continue;
        if (f->kind == RT_FK_DRIFT)
            qv[f->q] += f->acc;
        else if (f->kind == RT_FK_NOISE)
            qv[f->q] += f->value * gauss(f->seed, i, now);
    }
    for (int i = 0; i < n->scn.n_faults; i++) {
        rt_fault *f = &n->scn.fault[i];
        if (f->kind != RT_FK_STUCK || !f->active || f->on_signal)
            continue;
        if (!f->held_set) { /* the value of the cycle in which it switched on */
            f->held = qv[f->q];
            f->held_set = true;
        }
        qv[f->q] = f->held;
    }
}

double rt_fault_signal(rt_node *n, int tx, int sig, double v)
{
    double gain = 1.0, add = 0.0;
    rt_fault *stuck = NULL;
    int64_t now = (int64_t)n->stats.ticks;
    for (int i = 0; i < n->scn.n_faults; i++) {
        rt_fault *f = &n->scn.fault[i];
        if (!f->active || !f->on_signal || f->tx != tx || f->sig_index != sig)
            continue;
        switch (f->kind) {
        case RT_FK_GAIN:
            gain *= f->value;
            break;
        case RT_FK_OFFSET:
            add += f->value;
            break;
        case RT_FK_DRIFT:
            add += f->acc;
            break;
        case RT_FK_NOISE:
            add += f->value * gauss(f->seed, i, now);
            break;
        case RT_FK_STUCK:
            stuck = f;
            break;
        default:
            break;
        }
    }
    v = v * gain + add;
    if (stuck) {
        if (!stuck->held_set) { /* the value of the first frame after it switched on */
            stuck->held = v;
            stuck->held_set = true;
        }
        v = stuck->held;
    }
    return v;
}

int rt_fault_raw(const rt_node *n, int q, int tx, int sig)
{
    int r = 0;
    for (int i = 0; i < n->scn.n_faults; i++) {
        const rt_fault *f = &n->scn.fault[i];
        if (!f->active || (f->kind != RT_FK_ERROR && f->kind != RT_FK_NA))
            continue;
        if (f->on_signal ? (f->tx == tx && f->sig_index == sig) : f->q == q)
            r = f->kind == RT_FK_ERROR ? 1 : 2;
    }
    return r;
}

/* ---- the fault command (rt.h, "Fault command") ---- */

/* the kind and target count of each command id */
static const struct {
    rt_fault_kind kind;
    int targets; /* 2 circuits, 1, or AB_CH_COUNT channels */
} cmd_kind[RT_CMD_IDS] = {
    [RT_CMD_LOSS] = {RT_FK_LOSS, 2},
    [RT_CMD_LEAK] = {RT_FK_LEAK, 2},
    [RT_CMD_LEAK_TANK] = {RT_FK_LEAK_TANK, 2},
    [RT_CMD_COMPRESSOR] = {RT_FK_COMPRESSOR, 1},
    [RT_CMD_STUCK] = {RT_FK_STUCK, AB_CH_COUNT},
    [RT_CMD_ERROR] = {RT_FK_ERROR, AB_CH_COUNT},
    [RT_CMD_NA] = {RT_FK_NA, AB_CH_COUNT},
    [RT_CMD_NOISE] = {RT_FK_NOISE, AB_CH_COUNT},
    [RT_CMD_DRIFT] = {RT_FK_DRIFT, AB_CH_COUNT},
    [RT_CMD_STUCK_CLOSED] = {RT_FK_STUCK_CLOSED, 3}, /* RT_VALVE_* */
    [RT_CMD_STUCK_OPEN] = {RT_FK_STUCK_OPEN, 3},
    [RT_CMD_OFFSET] = {RT_FK_OFFSET, AB_CH_COUNT},
    [RT_CMD_GAIN] = {RT_FK_GAIN, AB_CH_COUNT},
    [RT_CMD_LEAK_CONTROL] = {RT_FK_LEAK_CONTROL, 1},
    [RT_CMD_RESTRICT] = {RT_FK_RESTRICT, 2},
    [RT_CMD_DROP] = {RT_FK_DROP, RT_CMD_TARGETS}, /* output messages (rt_fault_add_msg_commands) */
    [RT_CMD_FREEZE_COUNTER] = {RT_FK_FREEZE_COUNTER, RT_CMD_TARGETS},
    [RT_CMD_BAD_CHECKSUM] = {RT_FK_BAD_CHECKSUM, RT_CMD_TARGETS},
    [RT_CMD_DELAY] = {RT_FK_DELAY, RT_CMD_TARGETS},
    [RT_CMD_SIG_STUCK] = {RT_FK_STUCK, RT_CMD_TARGETS}, /* a signal of an output message (the pool) */
    [RT_CMD_SIG_ERROR] = {RT_FK_ERROR, RT_CMD_TARGETS},
    [RT_CMD_SIG_NA] = {RT_FK_NA, RT_CMD_TARGETS},
    [RT_CMD_SIG_NOISE] = {RT_FK_NOISE, RT_CMD_TARGETS},
    [RT_CMD_SIG_DRIFT] = {RT_FK_DRIFT, RT_CMD_TARGETS},
    [RT_CMD_SIG_OFFSET] = {RT_FK_OFFSET, RT_CMD_TARGETS},
    [RT_CMD_SIG_GAIN] = {RT_FK_GAIN, RT_CMD_TARGETS},
    [RT_CMD_LEAK_PORT] = {RT_FK_LEAK_PORT, 3}, /* RT_PORT_* */
};

int rt_fault_add_commands(rt_scenario *s, bool compressor, int table[RT_CMD_IDS][RT_CMD_TARGETS])
{
    for (int id = 0; id < RT_CMD_IDS; id++)
        for (int w = 0; w < RT_CMD_TARGETS; w++)
            table[id][w] = -1;
    int max = (int)(sizeof s->fault / sizeof s->fault[0]);
    for (int id = 1; id < RT_CMD_IDS; id++) {
        if ((id == RT_CMD_COMPRESSOR && !compressor) || (id >= RT_CMD_MSG_ID0 && id < RT_CMD_TOP_ID0))
            continue; /* message and signal faults: rt_fault_add_msg_commands, once the messages are known */
        for (int w = 0; w < cmd_kind[id].targets; w++) {
            rt_fault_kind kind = cmd_kind[id].kind;
            int where = kind == RT_FK_COMPRESSOR || kind == RT_FK_LEAK_CONTROL ? -1 : w;
            int i = 0;
            while (i < s->n_faults && (s->fault[i].kind != kind || s->fault[i].where != where || s->fault[i].on_signal))
                i++;
            if (i == s->n_faults) { /* new: as find_fault makes one */
                if (s->n_faults >= max)
                    return -1; /* not reached: the table has room for RT_CMD_MAX_FAULTS */
                rt_fault *f = &s->fault[s->n_faults++];
                memset(f, 0, sizeof *f);
                f->kind = kind;
                f->where = where;
                f->inst[0] = f->inst[1] = -1;
                f->tx = f->sig_index = f->q = f->dline = -1;
                f->seed = 1;
                f->cmd = true;
            }
            table[id][w] = i;
        }
    }
    return 0;
}

void rt_fault_add_msg_commands(rt_node *n)
{
    rt_scenario *s = &n->scn;
    int max = (int)(sizeof s->fault / sizeof s->fault[0]), k = 0;
    for (int t = 0; t < RT_CMD_TARGETS; t++)
        n->cmd.out_tx[t] = -1;
    for (size_t mi = 0; mi < n->db->n_messages && k < RT_CMD_TARGETS; mi++) { /* the DBC's order */
        int tx = -1;
        for (int t = 0; t < n->n_tx; t++)
            if (n->tx[t].msg == &n->db->messages[mi])
                tx = t;
        if (tx < 0)
            continue;
        const rt_tx_msg *x = &n->tx[tx];
        n->cmd.out_tx[k] = tx;
        for (int id = RT_CMD_MSG_ID0; id < RT_CMD_SIG_ID0; id++) {
            rt_fault_kind kind = cmd_kind[id].kind;
            if ((kind == RT_FK_FREEZE_COUNTER && x->counter_sig < 0) ||
                (kind == RT_FK_BAD_CHECKSUM && x->checksum_sig < 0) || (kind == RT_FK_DELAY && x->cycle_ticks == 0))
                continue; /* refused with its reason (rt_fault_command) */
            int i = 0;
            while (i < s->n_faults &&
                   (s->fault[i].kind != kind || s->fault[i].on_signal || strcmp(s->fault[i].msg, x->msg->name) != 0))
                i++;
            if (i == s->n_faults) {
                if (s->n_faults >= max)
                    break; /* not reached: RT_CMD_MAX_FAULTS has room for 4 per target */
                rt_fault *f = &s->fault[s->n_faults++];
                memset(f, 0, sizeof *f);
                f->kind = kind;
                f->where = -1;
                f->inst[0] = f->inst[1] = -1;
                f->tx = f->sig_index = f->q = f->dline = -1;
                f->seed = 1;
                f->cmd = true;
                snprintf(f->msg, sizeof f->msg, "%s", x->msg->name);
            }
            n->cmd.fault[id][k] = i;
        }
        k++;
    }
    if (s->n_faults + RT_CMD_SIG_SLOTS > max)
        return;                 /* not reached: RT_CMD_MAX_FAULTS counts the pool */
    n->cmd.slot0 = s->n_faults; /* the signal pool (ids 20-26): free until a command takes a slot */
    for (int i = 0; i < RT_CMD_SIG_SLOTS; i++) {
        rt_fault *f = &s->fault[s->n_faults++];
        memset(f, 0, sizeof *f);
        f->kind = RT_FK_STUCK;
        f->where = -1;
        f->on_signal = true;
        f->inst[0] = f->inst[1] = -1;
        f->tx = f->sig_index = f->q = f->dline = -1;
        f->seed = 1;
        f->cmd = f->slot = true;
    }
}

/* ids 20-26: the entry of (kind, message tx, signal sig): the scenario's
 * signal fault on it, or the pool slot that has it on, or a free slot (named
 * now); NULL with *why if none is free (or nothing is on to switch off: *why
 * RT_CMD_WHY_NONE) */
static rt_fault *signal_entry(rt_node *n, rt_fault_kind kind, int tx, int sig, bool enable, int *why)
{
    rt_scenario *s = &n->scn;
    for (int i = 0; i < s->n_faults; i++) {
        const rt_fault *g = &s->fault[i];
        if (g->on_signal && g->kind == kind && g->tx == tx && g->sig_index == sig && (!g->slot || g->active))
            return &s->fault[i];
    }
    *why = RT_CMD_WHY_NONE;
    if (!enable)
        return NULL; /* off: it is not on */
    for (int i = n->cmd.slot0; i < n->cmd.slot0 + RT_CMD_SIG_SLOTS; i++) {
        rt_fault *f = &s->fault[i];
        if (f->active)
            continue;
        const dbc_message *m = n->tx[tx].msg;
        f->kind = kind;
        f->tx = tx;
        f->sig_index = sig;
        f->held_set = false;
        f->ramp_ticks = 0;
        f->value = kind == RT_FK_GAIN ? 1.0 : 0.0;
        snprintf(f->msg, sizeof f->msg, "%s", m->name); /* clear signal MSG.SIG of the scenario clears it too */
        snprintf(f->sig, sizeof f->sig, "%s", m->signals[sig].name);
        return f;
    }
    *why = RT_CMD_WHY_NO_SLOT;
    return NULL;
}

/* delay by command: a delay line for f, -1 if all RT_MAX_DELAYS are taken
 * (by the scenario's delays, or by other command delays that are on); a
 * line taken back from a command delay that is off is emptied */
static int free_line(rt_node *n, rt_fault *f)
{
    rt_scenario *s = &n->scn;
    if (f->dline >= 0)
        return f->dline;
    for (int l = 0; l < RT_MAX_DELAYS; l++) {
        bool taken = false;
        for (int i = 0; i < s->n_faults; i++) {
            const rt_fault *g = &s->fault[i];
            taken |= g != f && g->kind == RT_FK_DELAY && g->dline == l && (!g->cmd || g->active);
        }
        if (taken)
            continue;
        for (int i = 0; i < s->n_faults; i++)
            if (s->fault[i].kind == RT_FK_DELAY && s->fault[i].dline == l)
                s->fault[i].dline = -1;
        n->delay[l].head = n->delay[l].count = 0;
        f->dline = l;
        return l;
    }
    return -1;
}

/* the command id of a fault (FaultStatus_ActiveMask), 0 for none (a signal fault: RT_CMD_OTHER_BIT) */
static int cmd_id_of(const rt_fault *f)
{
    if (!f->on_signal)
        for (int id = 1; id < RT_CMD_IDS; id++)
            if (cmd_kind[id].kind == f->kind)
                return id;
    return 0;
}

static void cmd_result(rt_node *n, int result, int64_t k)
{
    n->cmd.last_result = result;
    if (result != RT_CMD_REFUSED)
        n->cmd.last_reason = RT_CMD_WHY_NONE;
    if (result == RT_CMD_ACCEPTED)
        n->stats.cmd_accepted++;
    else if (result == RT_CMD_REFUSED)
        n->stats.cmd_refused++;
    else
        n->stats.cmd_rejected++;
    if (n->cmd.ack_tx >= 0) { /* answered in this cycle */
        rt_tx_msg *x = &n->tx[n->cmd.ack_tx];
        if (x->cycle_ticks > 0 && x->next_due_tick > (uint64_t)k)
            x->next_due_tick = (uint64_t)k;
    }
}

static void refuse(rt_node *n, int why, int64_t k)
{
    n->cmd.last_reason = why;
    cmd_result(n, RT_CMD_REFUSED, k);
}

/* why a known id has no fault at this target */
static int refuse_reason(const rt_node *n, int id, int target)
{
    if (id == RT_CMD_COMPRESSOR && target == 0)
        return RT_CMD_WHY_INSTANCE; /* no compressor to fail */
    if (id < RT_CMD_MSG_ID0 || id >= RT_CMD_TOP_ID0 || target < 0 || target >= RT_CMD_TARGETS ||
        n->cmd.out_tx[target] < 0)
        return RT_CMD_WHY_TARGET;
    const rt_tx_msg *x = &n->tx[n->cmd.out_tx[target]];
    return id == RT_CMD_FREEZE_COUNTER && x->counter_sig < 0  ? RT_CMD_WHY_NO_COUNTER
           : id == RT_CMD_BAD_CHECKSUM && x->checksum_sig < 0 ? RT_CMD_WHY_NO_CHECKSUM
           : id == RT_CMD_DELAY && x->cycle_ticks == 0        ? RT_CMD_WHY_NOT_SENT
                                                              : RT_CMD_WHY_TARGET;
}

void rt_fault_command(rt_node *n, const rt_source *src, bool passed, int64_t k)
{
    if (!passed || src->invalid) {
        cmd_result(n, RT_CMD_REJECTED, k);
        return;
    }
    const double *v = src->value;
    double id_d = v[RT_IN_FAULT_ID], tg_d = v[RT_IN_FAULT_TARGET];
    int id = isfinite(id_d) ? (int)id_d : -1;
    int target = isfinite(tg_d) ? (int)tg_d : 0;
    bool enable = v[RT_IN_FAULT_ENABLE] > 0.5;
    double value = isfinite(v[RT_IN_FAULT_VALUE]) ? v[RT_IN_FAULT_VALUE] : 0.0;
    double ramp_s = isfinite(v[RT_IN_FAULT_RAMP]) ? v[RT_IN_FAULT_RAMP] : 0.0;
    double sig_d = v[RT_IN_FAULT_SIGNAL];
    n->cmd.last_id = id;
    n->cmd.last_target = target;
    n->cmd.last_seq = (int)(src->last_counter >= 0 ? src->last_counter : 0);
    rt_scenario *s = &n->scn;
    int64_t now = (int64_t)n->stats.ticks;
    if (id == RT_CMD_CLEAR_ALL) {
        for (int i = 0; i < s->n_faults; i++)
            fault_off(&s->fault[i]);
    } else {
        if (id < 0 || id >= RT_CMD_IDS) {
            refuse(n, RT_CMD_WHY_ID, k);
            return;
        }
        rt_fault *f = NULL;
        if (id >= RT_CMD_SIG_ID0 && id < RT_CMD_TOP_ID0) { /* a signal of output message `target` (the pool) */
            if (target < 0 || target >= RT_CMD_TARGETS || n->cmd.out_tx[target] < 0 || n->cmd.slot0 < 0) {
                refuse(n, RT_CMD_WHY_TARGET, k);
                return;
            }
            int tx = n->cmd.out_tx[target];
            const rt_tx_msg *x = &n->tx[tx];
            int sig = isfinite(sig_d) && sig_d >= 0.0 && sig_d < (double)x->msg->n_signals ? (int)sig_d : -1;
            if (sig < 0 || x->quantity[sig] < 0) {
                refuse(n, RT_CMD_WHY_SIGNAL, k);
                return;
            }
            int why = RT_CMD_WHY_NONE;
            f = signal_entry(n, cmd_kind[id].kind, tx, sig, enable, &why);
            if (f == NULL && why != RT_CMD_WHY_NONE) {
                refuse(n, why, k);
                return;
            }
        } else if (target < 0 || target >= RT_CMD_TARGETS || n->cmd.fault[id][target] < 0) {
            refuse(n, refuse_reason(n, id, target), k);
            return;
        } else {
            f = &s->fault[n->cmd.fault[id][target]];
        }
        if (f == NULL) { /* off, and it was not on */
            n->stats.fault_switches++;
            n->latch_fault_switched = true;
            cmd_result(n, RT_CMD_ACCEPTED, k);
            return;
        }
        if (f->unavailable) {
            refuse(n, RT_CMD_WHY_INSTANCE, k);
            return;
        }
        /* the value in SI (rt.h's table), checked as the scenario's are at init */
        double si = id == RT_CMD_LEAK || id == RT_CMD_LEAK_TANK || id == RT_CMD_LEAK_CONTROL || id == RT_CMD_LEAK_PORT
                        ? value * 1e-6
                    : id == RT_CMD_NOISE || id == RT_CMD_DRIFT || id == RT_CMD_OFFSET ? value * 1e3
                    : id == RT_CMD_DELAY                                              ? value * 1e-3
                                                                                      : value;
        if (enable && f->kind == RT_FK_DELAY) { /* > 0, within the line's frames; a line free */
            const rt_tx_msg *x = &n->tx[f->tx];
            if (!(si > 0.0 && si <= 60.0) || delay_frames(x, delay_ticks(n, si)) > RT_DELAY_FRAMES) {
                refuse(n, RT_CMD_WHY_VALUE, k);
                return;
            }
            if (free_line(n, f) < 0) {
                refuse(n, RT_CMD_WHY_NO_LINE, k);
                return;
            }
        }
        if (enable && has_value(f->kind) && f->kind != RT_FK_DELAY) {
            bool ok = true;
            if (f->inst[0] >= 0) {
                double lo, hi;
                ab_effect_param_range(n->model.fx[f->inst[0]].def, f->param, n->model.mode, &lo, &hi);
                ok = si >= lo && si <= hi;
            } else if (f->kind == RT_FK_NOISE) {
                ok = si >= 0.0;
            }
            if (!ok) {
                refuse(n, RT_CMD_WHY_VALUE, k);
                return;
            }
        }
        if (!enable) {
            fault_off(f);
        } else if (can_ramp(f->kind) && ramp_s > 0.0) {
            double from = f->active               ? f->value
                          : f->inst[0] >= 0       ? neutral(n->model.fx[f->inst[0]].def)
                          : f->kind == RT_FK_GAIN ? 1.0
                                                  : 0.0;
            fault_on(f, now);
            f->ramp_a = from;
            f->ramp_b = si;
            f->ramp_t0 = now;
            f->ramp_ticks = (int64_t)ceil(ramp_s * 1e9 / (double)n->period_ns - 1e-9);
            if (f->ramp_ticks < 1)
                f->ramp_ticks = 1;
            f->value = from;
        } else {
            fault_on(f, now);
            f->ramp_ticks = 0;
            if (has_value(f->kind))
                f->value = si;
        }
    }
    n->stats.fault_switches++;
    n->latch_fault_switched = true;
    push_effects(n);
    cmd_result(n, RT_CMD_ACCEPTED, k);
}

void rt_fault_fill_ack(const rt_node *n, double *v)
{
    const struct rt_cmd *c = &n->cmd;
    unsigned mask = 0, mask_hi = 0, mask_top = 0;
    int count = 0;
    for (int i = 0; i < n->scn.n_faults; i++)
        if (n->scn.fault[i].active) {
            int id = cmd_id_of(&n->scn.fault[i]);
            if (id >= RT_CMD_TOP_ID0)
                mask_top |= 1u << (id - RT_CMD_TOP_ID0);
            else if (id >= RT_CMD_MSG_ID0)
                mask_hi |= 1u << (id - RT_CMD_MSG_ID0);
            else
                mask |= 1u << (id > 0 ? id - 1 : RT_CMD_OTHER_BIT);
            count++;
        }
    if (c->mask >= 0)
        v[c->mask] = (double)mask;
    if (c->mask_hi >= 0)
        v[c->mask_hi] = (double)mask_hi;
    if (c->mask_top >= 0)
        v[c->mask_top] = (double)mask_top;
    if (c->reason >= 0)
        v[c->reason] = (double)c->last_reason;
    if (c->count >= 0)
        v[c->count] = (double)count; /* the codec saturates */
    if (c->result >= 0)
        v[c->result] = (double)c->last_result;
    if (c->seq >= 0)
        v[c->seq] = (double)c->last_seq;
    if (c->target >= 0)
        v[c->target] = (double)c->last_target;
    if (c->id >= 0)
        v[c->id] = (double)c->last_id;
    if (c->refused >= 0)
        v[c->refused] = (double)(n->stats.cmd_refused + n->stats.cmd_rejected);
}
