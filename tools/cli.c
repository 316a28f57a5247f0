/* cli.c — the option parser of the airbrake subcommands (cli.h) and the
 * model options they share. */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canlog.h"
#include "cli.h"
#include "params.h"
#include "vehicle.h"

/* ---- the parser ------------------------------------------------------------------ */

enum { HELP_COL = 24 }; /* the column the help texts start in */

static bool takes_value(const cli_opt *o)
{
    return o->kind == CLI_STR || o->kind == CLI_NUM || o->kind == CLI_INT || o->kind == CLI_CHOICE || o->kind == CLI_FN;
}

/* "a|b|c" -> "a, b, c" */
static void choices_list(const char *choices, char *buf, size_t len)
{
    size_t u = 0;
    for (const char *c = choices; *c && u + 3 < len; c++) {
        if (*c == '|') {
            buf[u++] = ',';
            buf[u++] = ' ';
        } else {
            buf[u++] = *c;
        }
    }
    buf[u] = '\0';
}

/* index of `v` in "a|b|c", or -1 */
static int choice_index(const char *choices, const char *v)
{
    size_t n = strlen(v);
    int k = 0;
    for (const char *c = choices;; k++) {
        const char *e = strchr(c, '|');
        size_t len = e ? (size_t)(e - c) : strlen(c);
        if (len == n && strncmp(c, v, n) == 0) {
            return k;
        }
        if (!e) {
            return -1;
        }
        c = e + 1;
    }
}

static bool decimal_text(const char *s)
{
    /* strtod also takes "0x10", "inf" and "nan" */
    return s[0] != '\0' && s[strspn(s, "0123456789+-.eE")] == '\0';
}

int cli_number(const char *cmd, const char *opt, const char *s, double lo, double hi, double *v)
{
    char *end = NULL;
    errno = 0;
    double x = decimal_text(s) ? strtod(s, &end) : NAN;
    if (end == NULL || end == s || *end != '\0' || errno || !isfinite(x) || x < lo || x > hi) {
        fprintf(stderr, "airbrake %s: %s '%s': expected a number in %g .. %g\n", cmd, opt, s, lo, hi);
        return -1;
    }
    *v = x;
    return 0;
}

static int set_value(const char *cmd, const cli_opt *o, const char *v)
{
    char err[512] = "";
    char valid[256];
    double x;
    switch (o->kind) {
    case CLI_STR:
        *(const char **)o->target = v;
        return 0;
    case CLI_NUM:
        if (cli_number(cmd, o->name, v, o->lo, o->hi, &x)) {
            return -1;
        }
        *(double *)o->target = x;
        return 0;
    case CLI_INT: {
        char *end = NULL;
        errno = 0;
        x = decimal_text(v) ? strtod(v, &end) : NAN;
        if (end == NULL || end == v || *end != '\0' || errno || !isfinite(x) || x != floor(x) || x < o->lo ||
            x > o->hi) {
            fprintf(stderr, "airbrake %s: %s '%s': expected a number in %.0f .. %.0f (an integer)\n", cmd, o->name, v,
                    o->lo, o->hi);
            return -1;
        }
        *(double *)o->target = x;
        return 0;
    }
    case CLI_CHOICE: {
        int k = choice_index(o->choices, v);
        if (k < 0) {
            choices_list(o->choices, valid, sizeof valid);
            fprintf(stderr, "airbrake %s: %s '%s' (valid: %s)\n", cmd, o->name, v, valid);
            return -1;
        }
        *(int *)o->target = k;
        return 0;
    }
    case CLI_FN:
        if (o->fn(o->target, v, err, sizeof err)) {
            fprintf(stderr, "airbrake %s: %s '%s': %s\n", cmd, o->name, v, err);
            return -1;
        }
        return 0;
    default:
        return -1;
    }
}

static const cli_opt *find(const cli_opt *const *tabs, const char *name)
{
    for (size_t t = 0; tabs[t]; t++) {
        for (const cli_opt *o = tabs[t]; o->kind != CLI_END; o++) {
            if (o->name && strcmp(o->name, name) == 0) {
                return o;
            }
        }
    }
    return NULL;
}

int cli_parse(const char *cmd, const char *usage, const cli_opt *const *tabs, int argc, char **argv, int first)
{
    for (int i = first; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            cli_help(stdout, usage, tabs);
            return 1;
        }
        const cli_opt *o = find(tabs, a);
        if (!o) {
            if (a[0] == '-' && a[1] == '-') {
                fprintf(stderr, "airbrake %s: unknown option '%s' (see airbrake %s --help)\n", cmd, a, cmd);
            } else {
                fprintf(stderr,
                        "airbrake %s: unexpected argument '%s' (options start with --; see airbrake %s --help)\n", cmd,
                        a, cmd);
            }
            return -1;
        }
        if (o->kind == CLI_REFUSED) {
            fprintf(stderr, "airbrake %s: %s: %s\n", cmd, a, o->help);
            return -1;
        }
        if (o->kind == CLI_FLAG) {
            *(int *)o->target = 1;
            continue;
        }
        if (i + 1 >= argc) {
            char valid[256];
            if (o->kind == CLI_CHOICE) {
                choices_list(o->choices, valid, sizeof valid);
            }
            fprintf(stderr, "airbrake %s: %s needs a value (%s)\n", cmd, a,
                    o->arg                  ? o->arg
                    : o->kind == CLI_CHOICE ? valid
                                            : "see --help");
            return -1;
        }
        if (set_value(cmd, o, argv[++i])) {
            return -1;
        }
    }
    return 0;
}

void cli_help(FILE *f, const char *usage, const cli_opt *const *tabs)
{
    fputs(usage, f);
    for (size_t t = 0; tabs[t]; t++) {
        for (const cli_opt *o = tabs[t]; o->kind != CLI_END; o++) {
            if (o->kind == CLI_REFUSED) {
                continue;
            }
            if (o->kind == CLI_TEXT) {
                fprintf(f, "%s\n", o->help);
                continue;
            }
            char left[128];
            const char *arg = o->arg ? o->arg : o->kind == CLI_CHOICE ? o->choices : NULL;
            int w = snprintf(left, sizeof left, "  %s%s%s", o->name, takes_value(o) && arg ? " " : "",
                             takes_value(o) && arg ? arg : "");
            if (w < HELP_COL - 1) {
                fprintf(f, "%s%*s", left, HELP_COL - w, "");
            } else { /* a long name and value: the help on the next line */
                fprintf(f, "%s\n%*s", left, HELP_COL, "");
            }
            for (const char *h = o->help; *h; h++) {
                fputc(*h, f);
                if (*h == '\n') {
                    fprintf(f, "%*s", HELP_COL, "");
                }
            }
            fputc('\n', f);
        }
    }
}

int cli_log_format(void *target, const char *v, char *err, size_t errlen)
{
    canlog_fmt f = canlog_fmt_parse(v);
    if (f == CANLOG_FMT_UNKNOWN) {
        snprintf(err, errlen, "not a log format (valid: " CANLOG_FMT_NAMES ")");
        return -1;
    }
    *(canlog_fmt *)target = f;
    return 0;
}

int cli_append(const char **list, int *n, int max, const char *value, const char *opt, char *err, size_t errlen)
{
    if (*n >= max) {
        snprintf(err, errlen, "more than %d %s", max, opt);
        return -1;
    }
    list[(*n)++] = value;
    return 0;
}

/* ---- the model options ----------------------------------------------------------- */

void cli_model_defaults(cli_model_opts *o)
{
    memset(o, 0, sizeof *o);
    o->vehicle = AB_DEFAULT_VEHICLE;
    o->mode = AB_MODE_DEFAULT;
    o->dt_s = 1e-3;
    o->duration_s = 2.0;
}

static int mode_of(cli_model_opts *o, const char *v, bool both, char *err, size_t errlen)
{
    if (both && strcmp(v, "both") == 0) {
        o->both_modes = 1;
        return 0;
    }
    if (ab_mode_parse(v, &o->mode)) {
        snprintf(err, errlen, "not a mode (valid: physical, thesis%s)", both ? ", both" : "");
        return -1;
    }
    o->both_modes = 0;
    return 0;
}

static int mode_fn(void *t, const char *v, char *err, size_t errlen) { return mode_of(t, v, false, err, errlen); }
static int mode_both_fn(void *t, const char *v, char *err, size_t errlen) { return mode_of(t, v, true, err, errlen); }

static int set_fn(void *t, const char *v, char *err, size_t errlen)
{
    cli_model_opts *o = t; /* applied by cli_model_load, after the vehicle is loaded */
    return cli_append(o->sets, &o->nsets, CLI_MAX_SETS, v, "--set", err, errlen);
}

static int effect_fn(void *t, const char *v, char *err, size_t errlen)
{
    cli_model_opts *o = t;
    if (o->nfx >= AB_MAX_EFFECTS) {
        snprintf(err, errlen, "more than %d --effect", AB_MAX_EFFECTS);
        return -1;
    }
    if (ab_effect_parse(v, &o->fx[o->nfx], err, errlen)) {
        return -1;
    }
    o->nfx++;
    return 0;
}

void cli_model_table(cli_model_opts *o, unsigned which, const char *out_help, cli_opt tab[CLI_MODEL_MAX + 1])
{
    const cli_opt all[] = {
        CLI_OPT_STR("--vehicle", "NAME|FILE", &o->vehicle,
                    "built-in vehicle (serial, prototype, DP1..DP5) or INI file [serial]"),
        CLI_OPT_FN("--mode", "physical|thesis", mode_fn, o,
                   "model convention [physical]; thesis = the thesis's M-files exactly"),
        CLI_OPT_FN("--mode", "physical|thesis|both", mode_both_fn, o,
                   "model convention [physical]; thesis = the thesis's M-files exactly;\n"
                   "both = the physical and the thesis mode side by side"),
        CLI_OPT_STR("--pedal", "SPEC", &o->pedal,
                    "standard | step[:at=S,level=L] | ramp[:at=S,time=S,level=L,hold=S,release=S]\n"
                    "| repeat:n=N[,on=S,off=S,time=S,level=L] | csv:FILE   (L in % or N) [standard]"),
        CLI_OPT_FN("--set", "SEC.KEY=VALUE", set_fn, o,
                   "override a parameter, units allowed (e.g. front_chamber.area=0.0142m2)"),
        CLI_OPT_FN("--effect", "NAME[:p=v,...]", effect_fn, o,
                   "enable an effect (see 'airbrake effects'), e.g. lining_wear:circuit=front,extra_stroke=4mm"),
        CLI_OPT_NUM("--dt", "S", 1e-6, AB_MAX_DT_S, &o->dt_s, "fixed step [0.001]"),
        CLI_OPT_NUM("--duration", "S", 1e-3, 3600, &o->duration_s, "simulated time [2]"),
        CLI_OPT_FLAG("--json", &o->json, "machine-readable output"),
        CLI_OPT_STR("--out", "FILE", &o->out, out_help ? out_help : "output file"),
    };
    /* the bit of each entry of `all`, in its order */
    const unsigned bit[] = {CLI_M_VEHICLE, CLI_M_MODE, CLI_M_MODE_BOTH, CLI_M_PEDAL, CLI_M_SET,
                            CLI_M_EFFECT,  CLI_M_DT,   CLI_M_DURATION,  CLI_M_JSON,  CLI_M_OUT};
    size_t n = 0;
    for (size_t k = 0; k < sizeof all / sizeof all[0] && n < CLI_MODEL_MAX; k++) {
        bool on = (which & bit[k]) != 0;
        if (bit[k] == CLI_M_MODE) {
            on = on && !(which & CLI_M_MODE_BOTH); /* one --mode entry */
        }
        if (on) {
            tab[n++] = all[k];
        }
    }
    tab[n] = (cli_opt)CLI_OPT_END;
}

int cli_model_load(cli_model_opts *o, const char *cmd)
{
    char err[1024];
    if (ab_vehicle_load(o->vehicle, &o->par, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        return -1;
    }
    for (int i = 0; i < o->nsets; i++) {
        if (ab_param_set(&o->par, o->sets[i], err, sizeof err)) {
            fprintf(stderr, "airbrake %s: --set %s\n", cmd, err);
            return -1;
        }
    }
    if (ab_params_check(&o->par, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: after --set: %s\n", cmd, err);
        return -1;
    }
    return 0;
}
