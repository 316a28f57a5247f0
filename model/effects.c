/* effects.c — the registry of effects and the "NAME:param=value" syntax.
 * To add an effect: write model/effects/NAME.c defining
 * `const ab_effect_def ab_effect_NAME`, add it to the list below and to
 * model/CMakeLists.txt.  See docs/effects.md. */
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

const ab_effect_def *const ab_effects[] = {
    &ab_effect_pipe_friction, &ab_effect_line_volume, &ab_effect_transport_delay, &ab_effect_lining_wear,
    &ab_effect_leak, &ab_effect_polytropic, &ab_effect_relay_crack,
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
        char names[256];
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
        if (!(v >= q->min && v <= q->max)) {
            snprintf(err, errlen, "effect %s: %s = %g %s is out of range (valid: %g .. %g %s)", d->name, key, v,
                     ab_dim_si(q->dim), q->min, q->max, ab_dim_si(q->dim));
            return -1;
        }
        out->p[k] = v;
    }
    return 0;
}

int ab_effect_format(const ab_effect_inst *e, char *buf, size_t len)
{
    const char *c = e->circuit == AB_CIRCUIT_FRONT ? "front" : e->circuit == AB_CIRCUIT_REAR ? "rear" : "both";
    int w = snprintf(buf, len, "%s:circuit=%s", e->def->name, c);
    for (int i = 0; i < e->def->n_params && w > 0 && (size_t)w < len; i++)
        w += snprintf(buf + w, len - (size_t)w, ",%s=%.6g", e->def->params[i].name, e->p[i]);
    return w;
}
