/* measure.c — reading measurements (see measure.h). */
#include "measure.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "canlog.h"
#include "dbc.h"
#include "dbc_map.h"
#include "units.h"
#include "outputs.h"
#include "rt.h" /* rt_default_dbc_text, rt_default_map_text: the built-in DBC and map */

/* the model output each channel measures (model/outputs.h: its CSV stem is the channel's) */
static const int ch_out[MEAS_NCH] = {AB_OUT_P_FRONT, AB_OUT_P_REAR,       AB_OUT_P_21,
                                     AB_OUT_P_22,    AB_OUT_P_TANK_FRONT, AB_OUT_P_TANK_REAR};
#define STEM(k) (ab_outputs[ch_out[k]].stem)
static const char *const keys[MEAS_NCH] = {"front", "rear", "21", "22", "tank_front", "tank_rear"};
/* other spellings of each channel's stem (compared case-insensitively) */
static const char *const aliases[MEAS_NCH][3] = {
    {"p_front", "front", "P_front"}, {"p_rear", "rear", "P_rear"},  {"p_21", "port21", "P21"},
    {"p_22", "port22", "P22"},       {"p_tank_front", "tank_f", "tank_front"}, {"p_tank_rear", "tank_r", "tank_rear"},
};

/* The channel that measures output quantity q (AB_OUT_*), or -1. */
static int ch_of_quantity(int q)
{
    for (int k = 0; k < MEAS_NCH; k++)
        if (ch_out[k] == q)
            return k;
    return -1;
}

const char *meas_ch_name(int k) { return k >= 0 && k < MEAS_NCH ? STEM(k) : "?"; }
const char *meas_ch_key(int k) { return k >= 0 && k < MEAS_NCH ? keys[k] : "?"; }

ab_circuit meas_ch_circuit(int k)
{
    return (k == MEAS_FRONT || k == MEAS_22 || k == MEAS_TANK_F) ? AB_CIRCUIT_FRONT : AB_CIRCUIT_REAR;
}

double meas_ch_value(const ab_output *o, int k)
{
    return ab_output_value(o, ch_out[k >= 0 && k < MEAS_NCH ? k : MEAS_TANK_R]);
}

static int stem_channel(const char *s)
{
    for (int k = 0; k < MEAS_NCH; k++) {
        if (strcasecmp(s, STEM(k)) == 0 || strcasecmp(s, keys[k]) == 0)
            return k;
        for (int a = 0; a < 3; a++)
            if (strcasecmp(s, aliases[k][a]) == 0) return k;
    }
    return -1;
}

int meas_ch_parse(const char *key) { return stem_channel(key); }

int meas_map_add(meas_map *map, const char *spec, char *err, size_t errlen)
{
    const char *eq = strchr(spec, '=');
    char key[32];
    if (!eq || eq == spec || (size_t)(eq - spec) >= sizeof key || !eq[1]) {
        snprintf(err, errlen, "--channel '%s': expected CHANNEL=COLUMN (CHANNEL: front, rear, 21, 22, tank_front, tank_rear)",
                 spec);
        return -1;
    }
    memcpy(key, spec, (size_t)(eq - spec));
    key[eq - spec] = '\0';
    int k = stem_channel(key);
    if (k < 0) {
        snprintf(err, errlen, "--channel '%s': unknown channel '%s' (valid: front, rear, 21, 22, tank_front, tank_rear)", spec,
                 key);
        return -1;
    }
    map->column[k] = eq + 1;
    return 0;
}

/* ---- units ---- */

/* the DAQ spellings: gauge or absolute, each a pressure unit of model/units.h */
typedef struct unit_def {
    const char *name, *unit;
    int absolute;
} unit_def;
static const unit_def units[] = {
    {"bar", "bar", 0},     {"barg", "bar", 0},   {"bara", "bar", 1},    {"bar(a)", "bar", 1},
    {"bar abs", "bar", 1}, {"bar(g)", "bar", 0}, {"mbar", "mbar", 0},   {"kpa", "kPa", 0},
    {"kpa(a)", "kPa", 1},  {"kpaa", "kPa", 1},   {"kpa abs", "kPa", 1}, {"pa", "Pa", 0},
    {"mpa", "MPa", 0},     {"psi", "psi", 0},    {"psig", "psi", 0},    {"psia", "psi", 1},
};

static double unit_pa(const unit_def *u)
{
    double scale = 1e5, offset = 0;
    (void)ab_unit_find(AB_DIM_PRESSURE, u->unit, 0, &scale, &offset); /* every row names a pressure unit of the table */
    return scale;
}
#define UNIT_LIST "bar, barg, bara, bar(a), mbar, kPa, kPa(a), Pa, MPa, psi, psig, psia"

static const unit_def *find_unit(const char *s)
{
    for (size_t i = 0; i < sizeof units / sizeof units[0]; i++)
        if (strcasecmp(s, units[i].name) == 0) return &units[i];
    return NULL;
}

/* Splits a header cell into stem and unit: "P_f [kPa]", "P_f_kPa", "P_f".
 * Returns 1 with *u set, 0 when no unit is written (bar), -1 when a
 * bracketed unit is unknown (stem still set). */
static int split_unit(const char *cell, char *stem, size_t stemlen, const unit_def **u)
{
    snprintf(stem, stemlen, "%s", cell);
    char *br = strchr(stem, '[');
    if (br) {
        char *end = strchr(br, ']');
        char unit[32];
        size_t n = end ? (size_t)(end - br - 1) : strlen(br + 1);
        if (n >= sizeof unit) n = sizeof unit - 1;
        memcpy(unit, br + 1, n);
        unit[n] = '\0';
        while (br > stem && br[-1] == ' ') br--;
        *br = '\0';
        *u = find_unit(unit);
        return *u ? 1 : -1;
    }
    char *us = strrchr(stem, '_');
    if (us && us != stem) {
        const unit_def *f = find_unit(us + 1);
        if (f) { *us = '\0'; *u = f; return 1; }
    }
    return 0;
}

/* ---- channel storage ---- */

static int ch_push(meas_channel *c, double t, double p, size_t *cap)
{
    if (c->n == *cap) {
        size_t nc = *cap ? 2 * *cap : 1024;
        double *nt = realloc(c->t_s, nc * sizeof *nt);
        if (!nt) return -1;
        c->t_s = nt;
        double *np = realloc(c->p_pa, nc * sizeof *np);
        if (!np) return -1;
        c->p_pa = np;
        *cap = nc;
    }
    c->t_s[c->n] = t;
    c->p_pa[c->n] = p;
    c->n++;
    return 0;
}

void meas_free(measurement *m)
{
    for (int k = 0; k < MEAS_NCH; k++) {
        free(m->ch[k].t_s);
        free(m->ch[k].p_pa);
    }
    free(m->pedal.t_s);
    free(m->pedal.p_pa);
    memset(m, 0, sizeof *m);
}

int meas_set_channel(measurement *m, int k, const char *column, const double *t_s, const double *p_pa, size_t n)
{
    meas_channel *c = &m->ch[k];
    free(c->t_s);
    free(c->p_pa);
    memset(c, 0, sizeof *c);
    c->t_s = malloc((n ? n : 1) * sizeof *c->t_s);
    c->p_pa = malloc((n ? n : 1) * sizeof *c->p_pa);
    if (!c->t_s || !c->p_pa) return -1;
    memcpy(c->t_s, t_s, n * sizeof *t_s);
    memcpy(c->p_pa, p_pa, n * sizeof *p_pa);
    c->n = n;
    c->present = 1;
    snprintf(c->column, sizeof c->column, "%s", column);
    if (n > m->rows) m->rows = n;
    return 0;
}

double meas_t_first(const measurement *m)
{
    double t = INFINITY;
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present && m->ch[k].n && m->ch[k].t_s[0] < t) t = m->ch[k].t_s[0];
    return t;
}

double meas_t_last(const measurement *m)
{
    double t = -INFINITY;
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present && m->ch[k].n && m->ch[k].t_s[m->ch[k].n - 1] > t) t = m->ch[k].t_s[m->ch[k].n - 1];
    return t;
}

size_t meas_samples(const measurement *m)
{
    size_t n = 0;
    for (int k = 0; k < MEAS_NCH; k++)
        if (m->ch[k].present) n += m->ch[k].n;
    return n;
}

/* ---- CSV ---- */

#define CSV_MAX_COLS 256

typedef struct col_use {
    int channel;        /* MEAS_*, MEAS_NCH for the pedal, or -1 */
    double scale, offset;
} col_use;

/* Splits line[0..len) at sep into fields (in place: the caller's copy). */
static int split(char *line, char sep, char **f, int maxf)
{
    int n = 0;
    char *s = line;
    for (;;) {
        if (n == maxf) return maxf + 1;
        f[n++] = s;
        char *p = strchr(s, sep);
        if (!p) break;
        *p = '\0';
        s = p + 1;
    }
    return n;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '"') s++;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '"' || s[n - 1] == '\r')) s[--n] = '\0';
    return s;
}

/* Pedal travel (to 0..1), pedal force (N) or a brake-light switch (0/1). */
static int is_pedal_name(const char *cell, int *kind, double *scale)
{
    static const char *const travel[] = {"pedal_pct", "pedal_travel_pct", "pedal [%]", "pedal travel [%]", "pedal_travel [%]",
                                         "pedal_travel_%", "pedal_%"};
    static const char *const force[] = {"pedal_force_n", "force_n", "pedal_force [n]", "pedal force [n]", "pedal_n"};
    static const char *const sw[] = {"brake_switch", "brake switch", "brake_light_switch", "bls", "stop_switch"};
    for (size_t i = 0; i < sizeof travel / sizeof travel[0]; i++)
        if (strcasecmp(cell, travel[i]) == 0) { *kind = MEAS_PEDAL_TRAVEL; *scale = 0.01; return 1; }
    for (size_t i = 0; i < sizeof force / sizeof force[0]; i++)
        if (strcasecmp(cell, force[i]) == 0) { *kind = MEAS_PEDAL_FORCE; *scale = 1.0; return 1; }
    for (size_t i = 0; i < sizeof sw / sizeof sw[0]; i++)
        if (strcasecmp(cell, sw[i]) == 0) { *kind = MEAS_PEDAL_SWITCH; *scale = 1.0; return 1; }
    return 0;
}

static int is_time_name(const char *stem, double *scale)
{
    static const char *const sec[] = {"t", "t_s", "time", "time_s", "timestamp", "zeit", "t [s]", "time [s]"};
    static const char *const ms[] = {"t_ms", "time_ms", "t [ms]", "time [ms]"};
    for (size_t i = 0; i < sizeof sec / sizeof sec[0]; i++)
        if (strcasecmp(stem, sec[i]) == 0) { *scale = 1.0; return 1; }
    for (size_t i = 0; i < sizeof ms / sizeof ms[0]; i++)
        if (strcasecmp(stem, ms[i]) == 0) { *scale = 1e-3; return 1; }
    return 0;
}

/* A decimal number as DAQ exports write it: [sign] digits [. digits]
 * [e|E [sign] digits].  strtod alone would also take "0x10" (16), "inf",
 * "nan" and "1e" prefixes; those are errors here. */
static int decimal_syntax(const char *s)
{
    const char *p = s;
    if (*p == '+' || *p == '-') p++;
    int digits = 0;
    while (*p >= '0' && *p <= '9') { p++; digits++; }
    if (*p == '.') {
        p++;
        while (*p >= '0' && *p <= '9') { p++; digits++; }
    }
    if (!digits) return 0;
    if (*p == 'e' || *p == 'E') {
        p++;
        if (*p == '+' || *p == '-') p++;
        if (!(*p >= '0' && *p <= '9')) return 0;
        while (*p >= '0' && *p <= '9') p++;
    }
    return *p == '\0';
}

static int parse_cell(char *s, char sep, double *v)
{
    s = trim(s);
    if (!*s) return -1;
    if (sep == ';')
        for (char *p = s; *p; p++)
            if (*p == ',') *p = '.';
    const char *w = s + (*s == '+' || *s == '-');
    if (strncasecmp(w, "nan", 3) == 0 || strncasecmp(w, "inf", 3) == 0) return -2;
    if (!decimal_syntax(s)) return -1;
    char *end = NULL;
    errno = 0;
    double x = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE) return -1;
    if (!isfinite(x)) return -2;
    *v = x;
    return 0;
}

int meas_read_csv_buf(const char *buf, size_t len, const char *src, const meas_map *map, measurement *m,
                      char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    snprintf(m->source, sizeof m->source, "%s", src);
    char line[8192];
    char *f[CSV_MAX_COLS + 1];
    col_use use[CSV_MAX_COLS];
    char head[CSV_MAX_COLS][64];
    size_t cap[MEAS_NCH + 1] = {0};
    int ncols = 0, tcol = -1, have_header = 0;
    double tscale = 1.0, t_prev = -INFINITY;
    char sep = ',';
    unsigned lineno = 0;
    size_t pos = 0;
    while (pos < len) {
        const char *nl = memchr(buf + pos, '\n', len - pos);
        size_t ll = nl ? (size_t)(nl - (buf + pos)) : len - pos;
        const char *ls = buf + pos;
        pos += ll + (nl ? 1 : 0);
        lineno++;
        if (ll >= sizeof line) {
            snprintf(err, errlen, "%s:%u: line longer than %zu characters", src, lineno, sizeof line - 1);
            goto fail;
        }
        if (memchr(ls, '\0', ll)) {
            snprintf(err, errlen, "%s:%u: NUL byte: not a text CSV file", src, lineno);
            goto fail;
        }
        memcpy(line, ls, ll);
        line[ll] = '\0';
        char *s = line;
        while (*s == ' ' || *s == '\t' || *s == '\r') s++;
        if (*s == '\0' || *s == '#') continue;
        if (!have_header) {
            sep = strchr(s, ';') ? ';' : ',';
            ncols = split(s, sep, f, CSV_MAX_COLS);
            if (ncols > CSV_MAX_COLS) {
                snprintf(err, errlen, "%s:%u: more than %d columns", src, lineno, CSV_MAX_COLS);
                goto fail;
            }
            int nch = 0;
            for (int c = 0; c < ncols; c++) {
                char *cell = trim(f[c]);
                snprintf(head[c], sizeof head[c], "%s", cell);
                use[c] = (col_use){.channel = -1, .scale = 1e5};
                double ts;
                if (tcol < 0 && is_time_name(cell, &ts)) { tcol = c; tscale = ts; continue; }
                int pk;
                double psc;
                if (m->pedal_kind == MEAS_PEDAL_NONE && is_pedal_name(cell, &pk, &psc)) {
                    m->pedal_kind = pk;
                    m->pedal.present = 1;
                    snprintf(m->pedal.column, sizeof m->pedal.column, "%s", cell);
                    use[c] = (col_use){.channel = MEAS_NCH, .scale = psc};
                    continue;
                }
                char stem[64];
                const unit_def *u = NULL;
                int ur = split_unit(cell, stem, sizeof stem, &u);
                int k = -1;
                int explicit_map = 0;
                for (int j = 0; j < MEAS_NCH && map; j++)
                    if (map->column[j] && strcmp(map->column[j], cell) == 0) { k = j; explicit_map = 1; }
                if (k < 0) {
                    k = stem_channel(stem);
                    /* a column named for a channel by --channel elsewhere is not taken by name */
                    if (k >= 0 && map && map->column[k]) k = -1;
                }
                if (k < 0 || k >= MEAS_NCH) continue;
                if (ur < 0) {
                    snprintf(err, errlen, "%s:%u: column %d '%s': unknown pressure unit (valid: %s)", src, lineno, c + 1,
                             cell, UNIT_LIST);
                    goto fail;
                }
                for (int c2 = 0; c2 < c; c2++)
                    if (use[c2].channel == k) {
                        snprintf(err, errlen, "%s:%u: column %d '%s': channel %s already read from column %d '%s'", src,
                                 lineno, c + 1, cell, STEM(k), c2 + 1, head[c2]);
                        goto fail;
                    }
                (void)explicit_map;
                use[c].channel = k;
                use[c].scale = u ? unit_pa(u) : 1e5;
                use[c].offset = (u && u->absolute) ? -MEAS_ATM_PA : 0.0;
                m->ch[k].present = 1;
                snprintf(m->ch[k].column, sizeof m->ch[k].column, "%s", cell);
                nch++;
            }
            if (tcol < 0) {
                snprintf(err, errlen, "%s:%u: no time column (expected one named t, t_s, time, time_s, timestamp [s], or t_ms, time_ms)",
                         src, lineno);
                goto fail;
            }
            for (int j = 0; j < MEAS_NCH && map; j++)
                if (map->column[j] && !m->ch[j].present) {
                    snprintf(err, errlen, "%s:%u: --channel %s=%s: no such column in the header", src, lineno, keys[j],
                             map->column[j]);
                    goto fail;
                }
            if (nch == 0) {
                snprintf(err, errlen, "%s:%u: no usable pressure channel (expected columns P_f, P_r, P_21, P_22, P_tank_f, P_tank_r with a unit suffix such as _bar, or --channel front=COLUMN)",
                         src, lineno);
                goto fail;
            }
            have_header = 1;
            continue;
        }
        int n = split(s, sep, f, CSV_MAX_COLS);
        if (n == ncols + 1 && !*trim(f[ncols])) n = ncols;   /* a trailing separator */
        if (n != ncols) {
            snprintf(err, errlen, "%s:%u: %d fields, the header has %d (truncated or malformed row)", src, lineno,
                     n > CSV_MAX_COLS ? CSV_MAX_COLS : n, ncols);
            goto fail;
        }
        double t;
        int r = parse_cell(f[tcol], sep, &t);
        if (r) {
            snprintf(err, errlen, "%s:%u: column %d '%s': %s '%s'", src, lineno, tcol + 1, head[tcol],
                     r == -2 ? "not a finite number" : "not a number", trim(f[tcol]));
            goto fail;
        }
        t *= tscale;
        if (!(t > t_prev)) {
            snprintf(err, errlen, "%s:%u: column %d '%s': time %.9g s does not increase (previous %.9g s)", src, lineno,
                     tcol + 1, head[tcol], t, t_prev);
            goto fail;
        }
        t_prev = t;
        for (int c = 0; c < ncols; c++) {
            int k = use[c].channel;
            if (k < 0 || c == tcol) continue;
            double v;
            r = parse_cell(f[c], sep, &v);
            if (r) {
                snprintf(err, errlen, "%s:%u: column %d '%s': %s '%s'", src, lineno, c + 1, head[c],
                         r == -2 ? "not a finite number (NaN/inf)" : "not a number", trim(f[c]));
                goto fail;
            }
            if (ch_push(k == MEAS_NCH ? &m->pedal : &m->ch[k], t, v * use[c].scale + use[c].offset, &cap[k])) {
                snprintf(err, errlen, "%s:%u: out of memory", src, lineno);
                goto fail;
            }
        }
        m->rows++;
    }
    if (!have_header) {
        snprintf(err, errlen, "%s:%u: no header row (the file is empty or only comments)", src, lineno);
        goto fail;
    }
    if (m->rows < 2) {
        snprintf(err, errlen, "%s:%u: %zu data rows; at least 2 are needed", src, lineno, m->rows);
        goto fail;
    }
    return 0;
fail:
    meas_free(m);
    return -1;
}

static char *slurp(const char *path, size_t *len, char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { snprintf(err, errlen, "%s: %s", path, strerror(errno)); return NULL; }
    size_t cap = 65536, n = 0;
    char *b = malloc(cap);
    while (b) {
        size_t r = fread(b + n, 1, cap - n, fp);
        n += r;
        if (n < cap) break;
        if (cap >= ((size_t)1 << 30)) { snprintf(err, errlen, "%s: larger than 1 GiB", path); free(b); b = NULL; break; }
        char *nb = realloc(b, cap * 2);
        if (!nb) { free(b); b = NULL; break; }
        b = nb;
        cap *= 2;
    }
    int bad = ferror(fp);
    fclose(fp);
    if (!b) { if (!err[0]) snprintf(err, errlen, "%s: out of memory", path); return NULL; }
    if (bad) { snprintf(err, errlen, "%s: read error", path); free(b); return NULL; }
    *len = n;
    return b;
}

int meas_read_csv(const char *path, const meas_map *map, measurement *m, char *err, size_t errlen)
{
    size_t len = 0;
    err[0] = '\0';
    memset(m, 0, sizeof *m);
    char *b = slurp(path, &len, err, errlen);
    if (!b) return -1;
    int rc = meas_read_csv_buf(b, len, path, map, m, err, errlen);
    free(b);
    return rc;
}

/* ---- candump + DBC ---- */

/* the quantities a map may bind are the rt node's (model/outputs.h): a map the node takes is one this takes */

int meas_read_candump(const char *log_path, const char *dbc_path, const char *map_path, measurement *m, char *err,
                      size_t errlen)
{
    memset(m, 0, sizeof *m);
    snprintf(m->source, sizeof m->source, "%s", log_path);
    dbc_error de = {0};
    dbc_db *db = dbc_path ? dbc_parse_file(dbc_path, &de)
                          : dbc_parse_string(rt_default_dbc_text, strlen(rt_default_dbc_text),
                                             "dbc/airbrake.dbc (built in)", &de);
    if (!db) { snprintf(err, errlen, "%s", de.text); return -1; }
    dbc_map *map =
        map_path ? dbc_map_parse_file(map_path, db, rt_input_quantities, RT_IN_COUNT, rt_output_quantities,
                                      RT_OUT_COUNT, &de)
                 : dbc_map_parse_string(rt_default_map_text, strlen(rt_default_map_text), "dbc/airbrake.map (built in)",
                                        db, rt_input_quantities, RT_IN_COUNT, rt_output_quantities, RT_OUT_COUNT, &de);
    if (!map) { snprintf(err, errlen, "%s", de.text); dbc_free(db); return -1; }
    canlog_error le = {0};
    canlog_fmt lf = canlog_fmt_of_path(log_path, NULL); /* .asc: Vector ASC; else candump -L */
    canlog_reader *r = canlog_open_as(log_path, lf == CANLOG_FMT_ASC ? lf : CANLOG_FMT_CANDUMP, &le);
    if (!r) { snprintf(err, errlen, "%s", le.text); dbc_map_free(map); dbc_free(db); return -1; }
    size_t nb = map->n_bindings;
    meas_channel *per = calloc(nb ? nb : 1, sizeof *per);   /* one series per binding */
    size_t *cap = calloc(nb ? nb : 1, sizeof *cap);
    int rc = 0, st;
    uint64_t sec0 = 0;
    uint32_t usec0 = 0;
    int have_t0 = 0;
    canlog_frame fr;
    if (!per || !cap) { snprintf(err, errlen, "%s: out of memory", log_path); rc = -1; }
    while (rc == 0 && (st = canlog_next(r, &fr, &le)) != 0) {
        if (st < 0) { snprintf(err, errlen, "%s", le.text); rc = -1; break; }
        if (fr.frame.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) continue;
        int ext = (fr.frame.can_id & CAN_EFF_FLAG) != 0;
        uint32_t id = fr.frame.can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK);
        const dbc_message *msg = dbc_find_message_by_id(db, id, ext);
        if (!msg) continue;
        /* relative to the first frame in integers: epoch seconds in a double lose the microseconds */
        if (!have_t0) { sec0 = fr.ts_sec; usec0 = fr.ts_usec; have_t0 = 1; }
        double t = (double)(int64_t)(fr.ts_sec - sec0) + 1e-6 * ((double)fr.ts_usec - (double)usec0);
        for (size_t b = 0; b < nb; b++) {
            const dbc_binding *bd = &map->bindings[b];
            if (bd->msg != msg ||
                (bd->dir == DBC_MAP_OUTPUT ? ch_of_quantity((int)bd->quantity) < 0 : bd->quantity >= 2))
                continue;
            double v;
            if (dbc_signal_decode(bd->sig, fr.frame.data, fr.frame.len, &v) != DBC_OK) continue;
            if (per[b].n && !(t > per[b].t_s[per[b].n - 1])) {
                snprintf(err, errlen, "%s:%u: %s.%s: time %.6f s does not increase", log_path, canlog_line(r),
                         msg->name, bd->sig->name, t);
                rc = -1;
                break;
            }
            if (ch_push(&per[b], t, dbc_binding_to_si(bd, v), &cap[b])) {
                snprintf(err, errlen, "%s: out of memory", log_path);
                rc = -1;
                break;
            }
        }
        m->rows++;
    }
    int nch = 0;
    for (int k = 0; rc == 0 && k < MEAS_NCH; k++) {
        for (size_t b = 0; b < nb; b++) {
            const dbc_binding *bd = &map->bindings[b];
            if (bd->dir != DBC_MAP_OUTPUT || (int)bd->quantity != ch_out[k] || per[b].n < 2)
                continue;
            m->ch[k] = per[b];
            m->ch[k].present = 1;
            snprintf(m->ch[k].column, sizeof m->ch[k].column, "%s.%s", bd->msg->name, bd->sig->name);
            memset(&per[b], 0, sizeof per[b]);
            nch++;
            break;
        }
    }
    /* the pedal: the first input binding with frames, travel before force
     * (the map lists its sources in order of preference); travel % -> 0..1 */
    for (size_t q = 0; rc == 0 && q < 2 && m->pedal_kind == MEAS_PEDAL_NONE; q++)
        for (size_t b = 0; b < nb; b++) {
            const dbc_binding *bd = &map->bindings[b];
            if (bd->dir != DBC_MAP_INPUT || bd->quantity != q || per[b].n < 2)
                continue;
            m->pedal = per[b];
            m->pedal.present = 1;
            m->pedal_kind = q == 0 ? MEAS_PEDAL_TRAVEL : MEAS_PEDAL_FORCE;
            if (q == 0)
                for (size_t i = 0; i < m->pedal.n; i++)
                    m->pedal.p_pa[i] /= 100.0;
            snprintf(m->pedal.column, sizeof m->pedal.column, "%s.%s", bd->msg->name, bd->sig->name);
            memset(&per[b], 0, sizeof per[b]);
            break;
        }
    if (rc == 0 && nch == 0) {
        snprintf(err, errlen, "%s: no frame of %s carries a pressure bound in %s (p_front_pa .. p_tank_rear_pa)", log_path,
                 dbc_path, map_path);
        rc = -1;
    }
    for (size_t b = 0; per && b < nb; b++) { free(per[b].t_s); free(per[b].p_pa); }
    free(per);
    free(cap);
    canlog_close(r);
    dbc_map_free(map);
    dbc_free(db);
    if (rc) meas_free(m);
    return rc;
}

int meas_read(const char *path, const meas_map *map, const char *dbc_path, const char *map_path, measurement *m,
              char *err, size_t errlen)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) { snprintf(err, errlen, "%s: %s", path, strerror(errno)); return -1; }
    int c;
    while ((c = fgetc(fp)) != EOF && isspace(c)) {}
    fclose(fp);
    if (c == '(' || canlog_fmt_of_path(path, NULL) == CANLOG_FMT_ASC)
        return meas_read_candump(path, dbc_path, map_path, m, err, errlen);
    return meas_read_csv(path, map, m, err, errlen);
}
