/* effects.c — the registry of effects and the "NAME:param=value" syntax.
 * To add an effect: write model/effects/NAME.c defining
 * `const ab_effect_def ab_effect_NAME` and add it to the list below (CMake
 * builds every file in model/effects/ by itself; a file not listed here is
 * compiled but not registered).  See docs/effects.md. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "effect.h"

extern const ab_effect_def ab_effect_pipe_friction;
extern const ab_effect_def ab_effect_line_volume;
extern const ab_effect_def ab_effect_transport_delay;
extern const ab_effect_def ab_effect_lining_wear;
extern const ab_effect_def ab_effect_leak;
extern const ab_effect_def ab_effect_polytropic;
extern const ab_effect_def ab_effect_relay_crack;
extern const ab_effect_def ab_effect_relay_opening;
extern const ab_effect_def ab_effect_leak_control;
extern const ab_effect_def ab_effect_leak_tank;
extern const ab_effect_def ab_effect_sensor_lag;
extern const ab_effect_def ab_effect_sensor_offset;
extern const ab_effect_def ab_effect_sensor_gain;
extern const ab_effect_def ab_effect_channel_skew;

const ab_effect_def *const ab_effects[] = {
    &ab_effect_pipe_friction, &ab_effect_line_volume, &ab_effect_transport_delay, &ab_effect_lining_wear,
    &ab_effect_leak, &ab_effect_polytropic, &ab_effect_relay_crack, &ab_effect_relay_opening,
    &ab_effect_leak_control, &ab_effect_leak_tank,
    &ab_effect_sensor_lag, &ab_effect_sensor_offset, &ab_effect_sensor_gain, &ab_effect_channel_skew,
};
const int ab_n_effects = (int)(sizeof ab_effects / sizeof ab_effects[0]);

/* Effects registered at run time (ab_effect_register), after the built-ins. */
static const ab_effect_def *registered[AB_MAX_REGISTERED_EFFECTS];
static int n_registered;

int ab_effect_count(void) { return ab_n_effects + n_registered; }

const ab_effect_def *ab_effect_at(int i)
{
    if (i < 0 || i >= ab_effect_count()) return NULL;
    return i < ab_n_effects ? ab_effects[i] : registered[i - ab_n_effects];
}

const ab_effect_def *ab_effect_find(const char *name)
{
    for (int i = 0; i < ab_effect_count(); i++)
        if (strcmp(ab_effect_at(i)->name, name) == 0) return ab_effect_at(i);
    return NULL;
}

int ab_effect_register(const ab_effect_def *d, char *err, size_t errlen)
{
    if (!d || !d->name || !d->name[0] || strchr(d->name, ':') || strchr(d->name, ',')) {
        snprintf(err, errlen, "effect without a valid name (letters, digits, '_')");
        return -1;
    }
    if (ab_effect_find(d->name)) { snprintf(err, errlen, "effect '%s' is already registered", d->name); return -1; }
    if (d->n_params < 0 || d->n_params > AB_EFFECT_MAX_PARAMS || (d->n_params && !d->params)) {
        snprintf(err, errlen, "effect %s: %d parameters (valid: 0 .. %d)", d->name, d->n_params, AB_EFFECT_MAX_PARAMS);
        return -1;
    }
    if (d->n_states < 0 || d->n_states > AB_EFFECT_MAX_STATES) {
        snprintf(err, errlen, "effect %s: %d states (valid: 0 .. %d)", d->name, d->n_states, AB_EFFECT_MAX_STATES);
        return -1;
    }
    if (d->n_mem < 0 || d->n_mem > AB_FX_MEM) {
        snprintf(err, errlen, "effect %s: %d doubles of memory (valid: 0 .. %d)", d->name, d->n_mem, AB_FX_MEM);
        return -1;
    }
    for (int i = 0; i < d->n_params; i++) {
        const ab_effect_param *q = &d->params[i];
        if (!q->name || !(q->min <= q->def && q->def <= q->max)) {
            snprintf(err, errlen, "effect %s: parameter %d: default outside [min, max]", d->name, i);
            return -1;
        }
    }
    if (n_registered >= AB_MAX_REGISTERED_EFFECTS) {
        snprintf(err, errlen, "effect %s: registry full (%d run-time effects)", d->name, AB_MAX_REGISTERED_EFFECTS);
        return -1;
    }
    registered[n_registered++] = d;
    return 0;
}

int ab_effect_on_node(const ab_effect_inst *e, int node)
{
    int circuit = node == AB_NODE_FRONT ? AB_CIRCUIT_FRONT : AB_CIRCUIT_REAR;
    return (e->circuit & circuit) != 0;
}

const char *const ab_channel_names[AB_CH_COUNT] = {"front", "rear", "p22", "p21", "control", "tank_front", "tank_rear"};

/* groups of "channels=" */
static const struct { const char *name; unsigned bits; } channel_groups[] = {
    {"chambers", 1u << AB_CH_FRONT | 1u << AB_CH_REAR},
    {"ports", 1u << AB_CH_22 | 1u << AB_CH_21},
    {"tanks", 1u << AB_CH_TANK_FRONT | 1u << AB_CH_TANK_REAR},
    {"all", (1u << AB_CH_COUNT) - 1},
};

int ab_effect_on_channel(const ab_effect_inst *e, int ch)
{
    static const ab_circuit circuit[AB_CH_COUNT] = {AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR, AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR,
                                                    AB_CIRCUIT_REAR, AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR};
    if (ch < 0 || ch >= AB_CH_COUNT || !(e->circuit & circuit[ch])) return 0;
    return e->channels == 0 || (e->channels & (1u << ch)) != 0;
}

ab_effect_kind ab_effect_kind_of(const ab_effect_def *d)
{
    if (d->measure) return AB_KIND_MEASURE;
    if (d->command) return AB_KIND_COMMAND;
    if (d->port) return AB_KIND_PORT;
    return AB_KIND_PHYSICS;
}

const char *ab_effect_kind_name(ab_effect_kind k)
{
    static const char *const names[] = {"physics", "command", "port", "measured output"};
    return k >= AB_KIND_PHYSICS && k <= AB_KIND_MEASURE ? names[k] : "?";
}

void ab_effect_param_range(const ab_effect_def *d, int k, ab_mode mode, double *min, double *max)
{
    if (mode == AB_MODE_THESIS && d->thesis_range) { *min = d->thesis_range[k][0]; *max = d->thesis_range[k][1]; }
    else { *min = d->params[k].min; *max = d->params[k].max; }
}

int ab_effect_param_fitted(const ab_effect_def *d, int k, ab_mode mode)
{
    int f = d->params[k].fit;
    return f == AB_FIT_BOTH || (f == AB_FIT_THESIS && mode == AB_MODE_THESIS);
}

void ab_effect_fit_range(const ab_effect_def *d, int k, ab_mode mode, double *min, double *max)
{
    ab_effect_param_range(d, k, mode, min, max);
    if (d->fit_range && d->fit_range[k][1] > d->fit_range[k][0]) {
        *min = fmax(*min, d->fit_range[k][0]);
        *max = fmin(*max, d->fit_range[k][1]);
    }
}

double ab_effect_fit_start(const ab_effect_def *d, int k, ab_mode mode)
{
    double lo, hi, x = d->params[k].def;
    ab_effect_fit_range(d, k, mode, &lo, &hi);
    if (d->fit_range && d->fit_range[k][1] > d->fit_range[k][0])
        x = d->fit_range[k][2];
    return fmin(fmax(x, lo), hi);
}

/* the widest range of a parameter (what the syntax accepts before the mode is known) */
static void any_range(const ab_effect_def *d, int k, double *min, double *max)
{
    *min = d->params[k].min;
    *max = d->params[k].max;
    if (d->thesis_range) {
        if (d->thesis_range[k][0] < *min) *min = d->thesis_range[k][0];
        if (d->thesis_range[k][1] > *max) *max = d->thesis_range[k][1];
    }
}

int ab_model_effect_set(ab_model *m, int inst, int param, double value_si)
{
    if (!m || inst < 0 || inst >= m->nfx || param < 0 || param >= m->fx[inst].def->n_params) return -1;
    double lo, hi;
    ab_effect_param_range(m->fx[inst].def, param, m->mode, &lo, &hi);
    if (!(value_si >= lo && value_si <= hi)) return -1;
    m->fx[inst].p[param] = value_si;
    m->g_valid = 0;
    return 0;
}

int ab_model_effect_idle(ab_model *m, int inst, int idle)
{
    if (!m || inst < 0 || inst >= m->nfx)
        return -1;
    const ab_effect_def *d = m->fx[inst].def;
    if (idle && (d->n_states > 0 || d->n_mem > 0 || d->step || d->mass))
        return -1; /* it has a history to keep */
    m->fx[inst].idle = idle ? 1 : 0;
    m->g_valid = 0;
    return 0;
}

/* "front+ports" -> bits; 0 or -1 with a message */
static int parse_channels(const ab_effect_def *d, const char *val, unsigned *bits, char *err, size_t errlen)
{
    char buf[128];
    if (strlen(val) >= sizeof buf || !val[0]) { snprintf(err, errlen, "effect %s: channels '%s' is empty or too long", d->name, val); return -1; }
    memcpy(buf, val, strlen(val) + 1);
    *bits = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, "+", &save); tok; tok = strtok_r(NULL, "+", &save)) {
        unsigned b = 0;
        for (int c = 0; c < AB_CH_COUNT; c++)
            if (strcmp(tok, ab_channel_names[c]) == 0) b = 1u << c;
        for (size_t g = 0; g < sizeof channel_groups / sizeof channel_groups[0]; g++)
            if (strcmp(tok, channel_groups[g].name) == 0) b = channel_groups[g].bits;
        if (!b) {
            snprintf(err, errlen, "effect %s: unknown channel '%s' (valid: front, rear, p22, p21, control, tank_front, "
                     "tank_rear, chambers, ports, tanks, all; join with '+')", d->name, tok);
            return -1;
        }
        *bits |= b;
    }
    if (*bits == (1u << AB_CH_COUNT) - 1) *bits = 0;    /* all: the default */
    return 0;
}

static void list_effects(char *buf, size_t len)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < ab_effect_count(); i++) {
        int w = snprintf(buf + used, len - used, "%s%s", i ? ", " : "", ab_effect_at(i)->name);
        if (w < 0 || (size_t)w >= len - used) return;
        used += (size_t)w;
    }
}

static void list_params(const ab_effect_def *d, char *buf, size_t len)
{
    size_t used = 0;
    int w = snprintf(buf, len, "circuit");
    if (w < 0 || (size_t)w >= len) return;
    used = (size_t)w;
    for (int i = 0; i < d->n_params; i++) {
        w = snprintf(buf + used, len - used, ", %s", d->params[i].name);
        if (w < 0 || (size_t)w >= len - used) return;
        used += (size_t)w;
    }
}

int ab_effect_parse(const char *spec, ab_effect_inst *out, char *err, size_t errlen)
{
    char buf[256];
    if (strlen(spec) >= sizeof buf) { snprintf(err, errlen, "effect spec is too long (%zu chars, max %zu)", strlen(spec), sizeof buf - 1); return -1; }
    memcpy(buf, spec, strlen(spec) + 1);
    char *colon = strchr(buf, ':');
    if (colon) *colon = '\0';
    const ab_effect_def *d = ab_effect_find(buf);
    if (!d) {
        char names[512];
        list_effects(names, sizeof names);
        snprintf(err, errlen, "unknown effect '%s' (valid: %s)", buf, names);
        return -1;
    }
    memset(out, 0, sizeof *out);
    out->def = d;
    out->circuit = AB_CIRCUIT_BOTH;
    for (int i = 0; i < d->n_params; i++) out->p[i] = d->params[i].def;
    if (!colon) return 0;
    char *save = NULL;
    for (char *tok = strtok_r(colon + 1, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(tok, '=');
        if (!eq) { snprintf(err, errlen, "effect %s: '%s' is not param=value", d->name, tok); return -1; }
        *eq = '\0';
        const char *key = tok, *val = eq + 1;
        if (strcmp(key, "channels") == 0) {
            if (ab_effect_kind_of(d) != AB_KIND_MEASURE) {
                snprintf(err, errlen, "effect %s: 'channels' is only for measured-output effects (%s is of kind %s; "
                         "valid: circuit and its parameters)", d->name, d->name, ab_effect_kind_name(ab_effect_kind_of(d)));
                return -1;
            }
            if (parse_channels(d, val, &out->channels, err, errlen)) return -1;
            continue;
        }
        if (strcmp(key, "circuit") == 0) {
            if (strcmp(val, "front") == 0) out->circuit = AB_CIRCUIT_FRONT;
            else if (strcmp(val, "rear") == 0) out->circuit = AB_CIRCUIT_REAR;
            else if (strcmp(val, "both") == 0) out->circuit = AB_CIRCUIT_BOTH;
            else { snprintf(err, errlen, "effect %s: circuit '%s' (valid: front, rear, both)", d->name, val); return -1; }
            continue;
        }
        int k = -1;
        for (int i = 0; i < d->n_params; i++)
            if (strcmp(d->params[i].name, key) == 0) k = i;
        if (k < 0) {
            char names[256];
            list_params(d, names, sizeof names);
            snprintf(err, errlen, "effect %s has no parameter '%s' (valid: %s)", d->name, key, names);
            return -1;
        }
        const ab_effect_param *q = &d->params[k];
        char e2[200];
        double v;
        if (ab_parse_quantity(val, q->dim, &v, e2, sizeof e2)) {
            snprintf(err, errlen, "effect %s: %s: %s", d->name, key, e2);
            return -1;
        }
        double lo, hi;
        any_range(d, k, &lo, &hi);
        if (!(v >= lo && v <= hi)) {
            snprintf(err, errlen, "effect %s: %s = %g %s is out of range (valid: %g .. %g %s)", d->name, key, v,
                     ab_dim_si(q->dim), lo, hi, ab_dim_si(q->dim));
            return -1;
        }
        out->p[k] = v;
    }
    if (out->channels) {
        int any = 0;
        for (int c = 0; c < AB_CH_COUNT; c++) any |= ab_effect_on_channel(out, c);
        if (!any) {
            const char *cn = out->circuit == AB_CIRCUIT_FRONT ? "front" : "rear";
            snprintf(err, errlen, "effect %s: channels= names none of the %s circuit's channels, so it would change "
                     "nothing (valid for circuit=%s: %s)", d->name, cn, cn,
                     out->circuit == AB_CIRCUIT_FRONT ? "front, p22, tank_front" : "rear, p21, control, tank_rear");
            return -1;
        }
    }
    return 0;
}

int ab_effect_format(const ab_effect_inst *e, char *buf, size_t len)
{
    const char *c = e->circuit == AB_CIRCUIT_FRONT ? "front" : e->circuit == AB_CIRCUIT_REAR ? "rear" : "both";
    int w = snprintf(buf, len, "%s:circuit=%s", e->def->name, c);
    if (e->channels) {
        const char *sep = ",channels=";
        for (int k = 0; k < AB_CH_COUNT && w > 0 && (size_t)w < len; k++)
            if (e->channels & (1u << k)) { w += snprintf(buf + w, len - (size_t)w, "%s%s", sep, ab_channel_names[k]); sep = "+"; }
    }
    for (int i = 0; i < e->def->n_params && w > 0 && (size_t)w < len; i++)
        w += snprintf(buf + w, len - (size_t)w, ",%s=%.6g", e->def->params[i].name, e->p[i]);
    return w;
}
