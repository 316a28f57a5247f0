/* Map file parser and unit binder (see dbc_map.h). */
#include "dbc_map.h"
#include "dbc_internal.h"
#include "units.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The units are model/units.h's: a quantity's SI unit names a dimension
 * whose units are pure scales (not temperature: degC has an offset). */
int dbc_unit_factor(const char *dbc_unit, const char *si_unit, double *si_per_unit, char *why, size_t why_len)
{
    if (!dbc_unit || !si_unit || !si_per_unit) {
        if (why && why_len) {
            (void)snprintf(why, why_len, "missing argument");
        }
        return 0;
    }
    int dim = ab_dim_of_si(si_unit);
    double scale = 0;
    double offset = 0;
    if (dim < 0 || dim == AB_DIM_TEMPERATURE || dim == AB_DIM_NONE) {
        if (why && why_len) {
            (void)snprintf(why, why_len, "'%s' is not a supported SI unit (Pa, m, %%, N, s, kg, kg/s, m2, m3, ...)",
                           si_unit);
        }
        return 0;
    }
    if (ab_unit_find((ab_dim)dim, dbc_unit, 0, &scale, &offset) == 0 && offset == 0) {
        *si_per_unit = scale;
        return 1;
    }
    if (why && why_len) {
        (void)snprintf(why, why_len, "unit \"%.40s\" cannot be converted to %s (valid: %s)", dbc_unit, si_unit,
                       ab_dim_units((ab_dim)dim));
    }
    return 0;
}

typedef struct mp {
    const char *name;
    dbc_error *err;
    bool failed;
} mp;

static void merr(mp *p, unsigned line, unsigned col, const char *fmt, ...)
{
    if (p->failed) {
        return;
    }
    p->failed = true;
    va_list ap;
    va_start(ap, fmt);
    dbc_error_vset(p->err, p->name, line, col, fmt, ap);
    va_end(ap);
}

static bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }
static bool is_name(char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

/* names of quantities for messages */
static void list_names(const dbc_quantity *q, size_t n, char *buf, size_t cap)
{
    size_t k = 0;
    buf[0] = '\0';
    for (size_t i = 0; i < n; i++) {
        int w = snprintf(buf + k, cap - k, "%s%s", i ? ", " : "", q[i].name);
        if (w < 0 || (size_t)w >= cap - k) {
            return;
        }
        k += (size_t)w;
    }
    if (n == 0) {
        (void)snprintf(buf, cap, "(none)");
    }
}

dbc_map *dbc_map_parse_string(const char *text, size_t len, const char *source_name, const dbc_db *db,
                              const dbc_quantity *inputs, size_t n_inputs, const dbc_quantity *outputs,
                              size_t n_outputs, dbc_error *err)
{
    mp p = {source_name ? source_name : "<string>", err, false};
    if ((!text && len) || !db || (!inputs && n_inputs) || (!outputs && n_outputs)) {
        merr(&p, 0, 0, "missing argument");
        return NULL;
    }
    dbc_map *map = calloc(1, sizeof *map);
    if (!map) {
        merr(&p, 0, 0, "out of memory");
        return NULL;
    }
    int section = -1; /* -1 none, else dbc_map_dir */
    size_t pos = 0;
    unsigned line = 0;
    while (pos < len && !p.failed) {
        line++;
        size_t ls = pos;
        while (pos < len && text[pos] != '\n') {
            pos++;
        }
        size_t le = pos; /* [ls, le) */
        if (pos < len) {
            pos++;
        }
        size_t i = ls;
#define COL() ((unsigned)(i - ls + 1))
        while (i < le && is_blank(text[i])) {
            i++;
        }
        if (i == le || text[i] == '#' || text[i] == ';') {
            continue;
        }
        if (text[i] == '[') {
            size_t s = ++i;
            while (i < le && text[i] != ']') {
                i++;
            }
            if (i == le) {
                merr(&p, line, COL(), "expected ']' to close the section name");
                break;
            }
            size_t n = i - s;
            if (n == 6 && memcmp(text + s, "inputs", 6) == 0) {
                section = DBC_MAP_INPUT;
            } else if (n == 7 && memcmp(text + s, "outputs", 7) == 0) {
                section = DBC_MAP_OUTPUT;
            } else {
                i = s;
                merr(&p, line, COL(), "unknown section [%.*s] (valid: [inputs], [outputs])", (int)(n > 40 ? 40 : n),
                     text + s);
                break;
            }
            i++;
            while (i < le && is_blank(text[i])) {
                i++;
            }
            if (i < le && text[i] != '#' && text[i] != ';') {
                merr(&p, line, COL(), "unexpected text after the section header");
            }
            continue;
        }
        /* quantity = MESSAGE.SIGNAL */
        size_t qs = i;
        while (i < le && is_name(text[i])) {
            i++;
        }
        size_t qn = i - qs;
        unsigned qcol = (unsigned)(qs - ls + 1);
        if (qn == 0) {
            merr(&p, line, COL(), "expected a quantity name (letters, digits, '_') or a [section]");
            break;
        }
        if (section < 0) {
            merr(&p, line, qcol, "binding outside a section: put it under [inputs] or [outputs]");
            break;
        }
        while (i < le && is_blank(text[i])) {
            i++;
        }
        if (i == le || text[i] != '=') {
            merr(&p, line, COL(), "expected '=' after the quantity name");
            break;
        }
        i++;
        while (i < le && is_blank(text[i])) {
            i++;
        }
        size_t ms = i;
        while (i < le && is_name(text[i])) {
            i++;
        }
        size_t mn = i - ms;
        if (mn == 0 || i == le || text[i] != '.') {
            merr(&p, line, mn == 0 ? COL() : (unsigned)(i - ls + 1), "expected MESSAGE.SIGNAL after '='");
            break;
        }
        i++;
        size_t ss = i;
        while (i < le && is_name(text[i])) {
            i++;
        }
        size_t sn = i - ss;
        if (sn == 0) {
            merr(&p, line, COL(), "expected a signal name after '.'");
            break;
        }
        while (i < le && is_blank(text[i])) {
            i++;
        }
        if (i < le && text[i] != '#' && text[i] != ';') {
            merr(&p, line, COL(), "unexpected text after MESSAGE.SIGNAL (a comment starts with '#')");
            break;
        }
        const dbc_quantity *qs_arr = section == DBC_MAP_INPUT ? inputs : outputs;
        size_t nq = section == DBC_MAP_INPUT ? n_inputs : n_outputs;
        size_t qi = nq;
        for (size_t k = 0; k < nq; k++) {
            if (strlen(qs_arr[k].name) == qn && memcmp(qs_arr[k].name, text + qs, qn) == 0) {
                qi = k;
            }
        }
        if (qi == nq) {
            char names[400];
            list_names(qs_arr, nq, names, sizeof names);
            merr(&p, line, qcol, "unknown %s quantity '%.*s' (valid: %s)", section == DBC_MAP_INPUT ? "input" : "output",
                 (int)(qn > 64 ? 64 : qn), text + qs, names);
            break;
        }
        char mname[DBC_MAX_NAME_LEN + 1], sname[DBC_MAX_NAME_LEN + 1];
        if (mn > DBC_MAX_NAME_LEN || sn > DBC_MAX_NAME_LEN) {
            merr(&p, line, (unsigned)(ms - ls + 1), "name longer than %u characters", DBC_MAX_NAME_LEN);
            break;
        }
        memcpy(mname, text + ms, mn);
        mname[mn] = '\0';
        memcpy(sname, text + ss, sn);
        sname[sn] = '\0';
        const dbc_message *m = dbc_find_message(db, mname);
        if (!m) {
            merr(&p, line, (unsigned)(ms - ls + 1), "message '%s' is not in %s", mname, db->source);
            break;
        }
        long si = dbc_signal_index(m, sname);
        if (si < 0) {
            merr(&p, line, (unsigned)(ss - ls + 1), "message '%s' has no signal '%s'", mname, sname);
            break;
        }
        const dbc_signal *sig = &m->signals[si];
        double f = 0;
        char why[256];
        if (!dbc_unit_factor(sig->unit, qs_arr[qi].si_unit, &f, why, sizeof why)) {
            merr(&p, line, (unsigned)(ss - ls + 1), "%s.%s for '%s': %s", mname, sname, qs_arr[qi].name, why);
            break;
        }
        if (section == DBC_MAP_OUTPUT) {
            for (size_t k = 0; k < map->n_bindings; k++) {
                const dbc_binding *o = &map->bindings[k];
                if (o->dir == DBC_MAP_OUTPUT && o->sig == sig && o->quantity != qi) {
                    merr(&p, line, (unsigned)(ms - ls + 1), "%s.%s is already written by '%s' (line %u)", mname, sname,
                         outputs[o->quantity].name, o->line);
                    break;
                }
            }
            if (p.failed) {
                break;
            }
        }
        dbc_binding *nb = realloc(map->bindings, (map->n_bindings + 1) * sizeof *nb);
        if (!nb) {
            merr(&p, line, 1, "out of memory");
            break;
        }
        map->bindings = nb;
        dbc_binding *b = &map->bindings[map->n_bindings++];
        b->dir = (dbc_map_dir)section;
        b->quantity = qi;
        b->msg = m;
        b->sig = sig;
        b->signal_index = (size_t)si;
        b->si_per_unit = f;
        b->line = line;
#undef COL
    }
    if (p.failed) {
        dbc_map_free(map);
        return NULL;
    }
    return map;
}

dbc_map *dbc_map_parse_file(const char *path, const dbc_db *db, const dbc_quantity *inputs, size_t n_inputs,
                            const dbc_quantity *outputs, size_t n_outputs, dbc_error *err)
{
    mp p = {path ? path : "(null)", err, false};
    FILE *f = path ? fopen(path, "rb") : NULL;
    if (!f) {
        merr(&p, 0, 0, "cannot open: %s", path ? strerror(errno) : "no file name");
        return NULL;
    }
    size_t n = 0;
    const char *why = NULL;
    char why_buf[64];
    char *buf = dbc_slurp(f, (size_t)16 << 20, &n, &why, why_buf, sizeof why_buf);
    if (!buf) {
        merr(&p, 0, 0, "%s", why);
        return NULL;
    }
    dbc_map *m = dbc_map_parse_string(buf, n, path, db, inputs, n_inputs, outputs, n_outputs, err);
    free(buf);
    return m;
}

void dbc_map_free(dbc_map *map)
{
    if (!map) {
        return;
    }
    free(map->bindings);
    free(map);
}

const dbc_binding *dbc_map_find(const dbc_map *map, dbc_map_dir dir, size_t quantity)
{
    if (!map) {
        return NULL;
    }
    for (size_t i = 0; i < map->n_bindings; i++) {
        if (map->bindings[i].dir == dir && map->bindings[i].quantity == quantity) {
            return &map->bindings[i];
        }
    }
    return NULL;
}
