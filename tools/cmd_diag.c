/* cmd_diag.c — airbrake compare | diagnose | fit | synth: the model against
 * a measurement (diag/diag.h). */
#include <errno.h>
#include <stdarg.h>
#include <stdbool.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "calib.h"
#include "cli.h"
#include "commands.h"
#include "diag.h"
#include "report.h"

typedef struct diag_opts {
    cli_model_opts m;
    const char *measured, *report, *dbc, *map, *out;
    meas_map chmap;
    double t0;
    const char *params[16];
    int nparams;
    diag_synth_opts syn;
    int pretrigger_given;
    int max_effects, threads, no_calibration;   /* diagnose */
} diag_opts;

static int channel_fn(void *t, const char *v, char *err, size_t errlen) { return meas_map_add(t, v, err, errlen); }

static int pressure_fn(void *t, const char *v, char *err, size_t errlen)
{
    return ab_parse_quantity(v, AB_DIM_PRESSURE, t, err, errlen);
}

static int param_fn(void *t, const char *v, char *err, size_t errlen)
{
    diag_opts *o = t;
    return cli_append(o->params, &o->nparams, (int)(sizeof o->params / sizeof o->params[0]), v, "--param", err, errlen);
}

static int channels_fn(void *t, const char *v, char *err, size_t errlen)
{
    unsigned *channels = t;
    char lst[256];
    snprintf(lst, sizeof lst, "%s", v);
    char *sv = NULL;
    *channels = 0;
    for (char *tok = strtok_r(lst, ",", &sv); tok; tok = strtok_r(NULL, ",", &sv)) {
        int k = meas_ch_parse(tok);
        if (k < 0) {
            snprintf(err, errlen, "unknown channel '%s' (valid: front, rear, 21, 22, tank_front, tank_rear)", tok);
            return -1;
        }
        *channels |= 1u << k;
    }
    return 0;
}

/* The options of compare, diagnose, fit (a measurement) and synth (one
 * written), then the vehicle loaded. 0; 1 (--help printed); -1 (error printed). */
static int parse(diag_opts *o, int argc, char **argv, const char *cmd)
{
    memset(o, 0, sizeof *o);
    cli_model_defaults(&o->m);
    o->t0 = NAN;
    o->dbc = NULL; /* the built-in dbc/airbrake.dbc and .map (measure.h): no file read from the source tree */
    o->map = NULL;
    diag_synth_defaults(&o->syn);
    o->max_effects = 3;
    o->threads = 2;
    double max_effects = 3, threads = 2, seed = (double)o->syn.seed, pretrigger = NAN;
    const bool synth = strcmp(cmd, "synth") == 0;
    cli_opt model[CLI_MODEL_MAX + 1];
    /* synth has its own --dt (the data's step, 0.25 ms: diag_synth_defaults), not the model's 1 ms */
    cli_model_table(&o->m, synth ? (CLI_M_MODEL & ~CLI_M_DT) | CLI_M_OUT : (CLI_M_MODEL & ~CLI_M_DURATION) | CLI_M_JSON,
                    "CSV to write ('-' = stdout) [required]", model);
    if (strcmp(cmd, "diagnose") == 0) {
        for (cli_opt *e = model; e->kind != CLI_END; e++) {
            if (strcmp(e->name, "--effect") == 0) {
                e->arg = "SPEC";
                e->help = "an effect you already know: fitted first, then the others are selected";
            }
        }
    }
    const cli_opt measured[] = {
        CLI_OPT_STR("--measured", "FILE", &o->measured,
                    "measurement: CSV (t_s,P_f_bar,...) or CAN log (.asc, or candump with --dbc, --map)"),
        CLI_OPT_FN("--channel", "CH=COLUMN", channel_fn, &o->chmap,
                   "take channel CH (front, rear, 21, 22, tank_front, tank_rear) from COLUMN"),
        CLI_OPT_NUM("--t0", "S", -3600, 3600, &o->t0,
                    "start of actuation in the recording [found from the pressure rise]"),
        CLI_OPT_STR("--dbc", "FILE", &o->dbc, "DBC for CAN logs [built-in dbc/airbrake.dbc]"),
        CLI_OPT_STR("--map", "FILE", &o->map, "binding of its signals to the channels [built-in dbc/airbrake.map]"),
        CLI_OPT_END,
    };
    const cli_opt compare[] = {
        CLI_OPT_STR("--report", "FILE.html", &o->report, "plots (gnuplot SVG) and tables in one HTML page"),
        CLI_OPT_END,
    };
    const cli_opt diagnose[] = {
        CLI_OPT_INT("--max-effects", "N", 0, DIAG_MAX_SEL - 1, &max_effects,
                    "forward selection adds at most N items [3]"),
        CLI_OPT_INT("--threads", "N", 1, 2, &threads, "candidates fitted on N threads (1 or 2) [2]"),
        CLI_OPT_FLAG("--no-calibration", &o->no_calibration,
                     "do not offer base parameters (orifice areas, relay opening, volumes) as candidates"),
        CLI_OPT_STR("--report", "FILE.html", &o->report,
                    "error-fall chart, measured vs model before/after, residuals, fitted values"),
        CLI_OPT_END,
    };
    const cli_opt fit[] = {
        CLI_OPT_FN("--param", "NAME", param_fn, o,
                   "what to fit, repeatable: a vehicle parameter SECTION.KEY (airbrake params) or an\n"
                   "effect's EFFECT.PARAM (airbrake effects; the --effect of that name, else added)"),
        CLI_OPT_TEXT("  --targets FILE        instead: calibrate the base vehicle against a file of targets\n"
                     "                        (airbrake fit --targets FILE --help: its own options)"),
        CLI_OPT_END,
    };
    const cli_opt synth_opts[] = {
        CLI_OPT_NUM("--dt", "S", 1e-6, 1e-3, &o->syn.dt_s,
                    "model step the data are made at [0.00025; orifice band 1e-4: diagnose's final estimate]"),
        CLI_OPT_NUM("--rate", "HZ", 10, 1e5, &o->syn.rate_hz, "DAQ sample rate [2000]"),
        CLI_OPT_FN("--noise", "P", pressure_fn, &o->syn.noise_pa, "sensor noise, rms (units allowed) [0.01bar]"),
        CLI_OPT_FN("--quant", "P", pressure_fn, &o->syn.quant_pa, "quantisation step [0.005bar]"),
        CLI_OPT_NUM("--pretrigger", "S", 0, 60, &pretrigger,
                    "recording starts S before the pedal [0.05 .. 0.25 s from the seed]"),
        CLI_OPT_INT("--seed", "N", 0, 4e9, &seed, "[1]"),
        CLI_OPT_FN("--channels", "LIST", channels_fn, &o->syn.channels, "channels to write, e.g. front,rear [all six]"),
        CLI_OPT_TEXT("The effects (--effect) and the pre-trigger time go to stderr, not into the file."),
        CLI_OPT_END,
    };
    const cli_opt *own = synth                          ? synth_opts
                         : strcmp(cmd, "diagnose") == 0 ? diagnose
                         : strcmp(cmd, "fit") == 0      ? fit
                                                        : compare;
    const cli_opt *tabs[] = {model, synth ? own : measured, synth ? NULL : own, NULL};
    char usage[128];
    snprintf(usage, sizeof usage, "usage: airbrake %s [options]\n", cmd);
    int rc = cli_parse(cmd, usage, tabs, argc, argv, 1);
    if (rc)
        return rc;
    o->max_effects = (int)max_effects;
    o->threads = (int)threads;
    o->syn.seed = (uint64_t)seed;
    if (!isnan(pretrigger)) {
        o->syn.pretrigger_s = pretrigger;
        o->pretrigger_given = 1;
    }
    o->out = o->m.out;
    return cli_model_load(&o->m, cmd);
}

static int pedal_of(const diag_opts *o, ab_pedal *pd, const char *cmd)
{
    char err[512];
    if (!o->m.pedal) { ab_pedal_standard(&o->m.par, o->m.mode, pd); return 0; }
    if (ab_pedal_parse(o->m.pedal, &o->m.par, o->m.mode, pd, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: --pedal: %s\n", cmd, err);
        return -1;
    }
    return 0;
}

static measurement g_meas;
static diag_problem g_prob;

/* Loads the measurement and prepares the problem. */
static int setup(diag_opts *o, const char *cmd)
{
    char err[1024];
    if (!o->measured) { fprintf(stderr, "airbrake %s: --measured FILE is required\n", cmd); return -1; }
    if (meas_read(o->measured, &o->chmap, o->dbc, o->map, &g_meas, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        return -1;
    }
    diag_problem *P = &g_prob;
    memset(P, 0, sizeof *P);
    P->par = o->m.par;
    P->mode = o->m.mode;
    P->dt_s = o->m.dt_s;
    P->m = &g_meas;
    P->t0_fixed_s = o->t0;
    if (pedal_of(o, &P->pedal, cmd)) return -1;
    if (diag_prepare(P, err, sizeof err)) { fprintf(stderr, "airbrake %s: %s\n", cmd, err); return -1; }
    return 0;
}

static const char *circ_name(ab_circuit c) { return c == AB_CIRCUIT_FRONT ? "front" : c == AB_CIRCUIT_REAR ? "rear" : "both"; }

static void progress(void *user, int done, int total, const char *what)
{
    const char *cmd = user;
    if (!isatty(2)) return;
    if (done >= total) fprintf(stderr, "\r%-72s\r", "");
    else fprintf(stderr, "\rairbrake %s: %d/%d %-40s", cmd, done + 1, total, what);
    fflush(stderr);
}

static int alloc_side(report_side *s, const char *label)
{
    memset(s, 0, sizeof *s);
    s->label = label;
    for (int k = 0; k < MEAS_NCH; k++)
        if (g_meas.ch[k].present) {
            s->yhat[k] = malloc(g_meas.ch[k].n * sizeof(double));
            if (!s->yhat[k]) return -1;
        }
    return 0;
}

static void free_side(report_side *s)
{
    for (int k = 0; k < MEAS_NCH; k++) free(s->yhat[k]);
}

static void print_metrics_text(const report_side *s)
{
    printf("%-9s %-16s %9s %10s %7s %7s %9s %9s %9s %11s  %s\n", "channel", s->label, "RMSE_bar", "maxerr_bar", "at_s",
           "fit_%", "t75_meas", "t75_mod", "t75_err_ms", "settle_err", "residual");
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!g_meas.ch[k].present) continue;
        const diag_metrics *m = &s->met[k];
        printf("%-9s %-16.16s %9.4f %+10.3f %7.3f %7.1f %9.3f %9.3f %+9.1f %+11.4f  %s (Q=%.0f)\n", meas_ch_name(k),
               g_meas.ch[k].column, m->rmse_pa / 1e5, m->max_err_pa / 1e5, m->max_err_t_s, m->fit_pct, m->t75_meas_s,
               m->t75_model_s, m->t75_err_s * 1e3, m->settled_err_pa / 1e5, m->white ? "white (noise)" : "structured",
               m->ljung_box_q);
    }
}

static int worst_phase(const diag_result *r)
{
    int w = 0;
    for (int ph = 1; ph < DIAG_PH_N; ph++)
        if (r->rss_ph[ph] > r->rss_ph[w]) w = ph;
    return w;
}

static void print_phases_text(const report_side *b, const report_side *a)
{
    printf("%-44s %8s %10s %7s", "phase (base model)", "samples", "RMSE_bar", "share%");
    if (a) printf(" %10s %7s", "after_bar", "share%");
    printf("\n");
    for (int ph = 0; ph < DIAG_PH_N; ph++) {
        const diag_result *r = &b->res;
        double rm = r->n_ph[ph] ? sqrt(r->rss_ph[ph] / (double)r->n_ph[ph]) / 1e5 : 0;
        printf("%-44s %8zu %10.4f %7.1f", diag_phase_words(ph), r->n_ph[ph], rm, 100 * r->rss_ph[ph] / r->rss_pa2);
        if (a) {
            const diag_result *q = &a->res;
            printf(" %10.4f %7.1f", q->n_ph[ph] ? sqrt(q->rss_ph[ph] / (double)q->n_ph[ph]) / 1e5 : 0,
                   100 * q->rss_ph[ph] / q->rss_pa2);
        }
        printf("\n");
    }
}

static void jnum(const char *fmt, double v);

static void json_metrics(const report_side *s)
{
    int first = 1;
    printf("{");
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!g_meas.ch[k].present) continue;
        const diag_metrics *m = &s->met[k];
        printf("%s\"%s\": {\"rmse_bar\": ", first ? "" : ", ", meas_ch_name(k));
        jnum("%.6f", m->rmse_pa / 1e5);
        printf(", \"max_error_bar\": ");
        jnum("%.6f", m->max_err_pa / 1e5);
        printf(", \"max_error_t_s\": ");
        jnum("%.6f", m->max_err_t_s);
        printf(", \"fit_pct\": ");
        jnum("%.3f", m->fit_pct);
        if (!isfinite(m->fit_pct)) printf(", \"fit_pct_null\": \"constant channel: no variance for the model to explain\"");
        printf(", ");
        if (!isfinite(m->t75_err_s)) printf("\"t75_error_s\": null, \"t75_null\": \"%s\", ",
                                            k == MEAS_TANK_F || k == MEAS_TANK_R ? "tank channel" : "75 %% of cut-in not reached");
        else printf("\"t75_measured_s\": %.6f, \"t75_model_s\": %.6f, \"t75_error_s\": %.6f, ", m->t75_meas_s, m->t75_model_s, m->t75_err_s);
        printf("\"settled_error_bar\": ");
        jnum("%.6f", m->settled_err_pa / 1e5);
        printf(", \"ljung_box_q\": ");
        jnum("%.2f", m->ljung_box_q);
        printf(", \"white\": %s}", m->white ? "true" : "false");
        first = 0;
    }
    printf("}");
}

static void json_phases(const diag_result *r)
{
    printf("{");
    for (int ph = 0; ph < DIAG_PH_N; ph++)
        printf("%s\"%s\": {\"samples\": %zu, \"rmse_bar\": %.6f, \"share\": %.4f}", ph ? ", " : "", diag_phase_name(ph),
               r->n_ph[ph], r->n_ph[ph] ? sqrt(r->rss_ph[ph] / (double)r->n_ph[ph]) / 1e5 : 0,
               r->rss_pa2 > 0 ? r->rss_ph[ph] / r->rss_pa2 : 0);
    printf("}");
}

static void effects_text(const ab_effect_inst *fx, int n, char *buf, size_t len)
{
    size_t u = 0;
    buf[0] = '\0';
    for (int i = 0; i < n && u < len; i++) {
        char b[256];
        ab_effect_format(&fx[i], b, sizeof b);
        int w = snprintf(buf + u, len - u, "%s%s", i ? " " : "", b);
        if (w < 0) break;
        u += (size_t)w;
    }
}

int airbrake_cmd_compare(int argc, char **argv)
{
    diag_opts o;
    int pr = parse(&o, argc, argv, "compare");
    if (pr)
        return pr > 0 ? 0 : 2;
    if (setup(&o, "compare")) return 2;
    diag_problem *P = &g_prob;
    char err[1024];
    static report_side b, a;
    if (alloc_side(&b, "model") || (o.m.nfx && alloc_side(&a, "model + effects"))) { fprintf(stderr, "airbrake compare: out of memory\n"); return 2; }
    if (diag_eval(P, &P->par, NULL, 0, &b.res, b.yhat, err, sizeof err)) { fprintf(stderr, "airbrake compare: %s\n", err); return 2; }
    for (int k = 0; k < MEAS_NCH; k++)
        if (g_meas.ch[k].present) diag_channel_metrics(P, k, b.yhat[k], b.res.t0_s, &b.met[k]);
    report_side *ap = NULL;
    if (o.m.nfx) {
        if (diag_eval(P, &P->par, o.m.fx, o.m.nfx, &a.res, a.yhat, err, sizeof err)) { fprintf(stderr, "airbrake compare: %s\n", err); return 2; }
        for (int k = 0; k < MEAS_NCH; k++)
            if (g_meas.ch[k].present) diag_channel_metrics(P, k, a.yhat[k], a.res.t0_s, &a.met[k]);
        ap = &a;
    }
    char fxs[1024];
    effects_text(o.m.fx, o.m.nfx, fxs, sizeof fxs);
    int nch = 0;
    for (int k = 0; k < MEAS_NCH; k++) nch += g_meas.ch[k].present;
    char summary[2048];
    int wb = worst_phase(&b.res);
    int sl = snprintf(summary, sizeof summary,
                      "%s (%s mode) against %s: %d channels, %zu samples; start of actuation t0 = %.4f s (%s). "
                      "Noise estimate %.4f bar. Model RMSE %.4f bar; most of its error (%.0f %%) is in the %s phase.",
                      P->par.name, ab_mode_name(P->mode), g_meas.source, nch, P->n_total, b.res.t0_s,
                      !isnan(o.t0) ? "--t0" : P->t0_from_pedal ? "from the pedal channel" : "found from the pressure rise", P->noise_all_pa / 1e5, diag_rmse_pa(&b.res) / 1e5,
                      100 * b.res.rss_ph[wb] / b.res.rss_pa2, diag_phase_words(wb));
    if (ap && sl > 0 && (size_t)sl < sizeof summary)
        snprintf(summary + sl, sizeof summary - (size_t)sl, " With %s: RMSE %.4f bar (%+.0f %%).", fxs,
                 diag_rmse_pa(&a.res) / 1e5, 100 * (diag_rmse_pa(&a.res) / diag_rmse_pa(&b.res) - 1));
    if (o.m.json) {
        printf("{\"vehicle\": \"%s\", \"mode\": \"%s\", \"measured\": \"%s\", \"t0_s\": %.6f, \"t0_source\": \"%s\", "
               "\"noise_bar\": %.6f,\n",
               P->par.name, ab_mode_name(P->mode), g_meas.source, b.res.t0_s,
               !isnan(o.t0)       ? "--t0"
               : P->t0_from_pedal ? "pedal"
                                  : "pressure rise",
               P->noise_all_pa / 1e5);
        if (!P->t0_from_pedal && isnan(o.t0))
            printf(
                " \"note\": \"no pedal or brake-switch channel: a delay common to every channel cannot be told from a "
                "later trigger\",\n");
        printf(" \"model\": {\"rmse_bar\": %.6f, \"worst_phase\": \"%s\", \"channels\": ", diag_rmse_pa(&b.res) / 1e5, diag_phase_name(wb));
        json_metrics(&b);
        printf(", \"phases\": ");
        json_phases(&b.res);
        printf("}");
        if (ap) {
            printf(",\n \"effects\": \"%s\", \"with_effects\": {\"rmse_bar\": %.6f, \"worst_phase\": \"%s\", \"channels\": ", fxs,
                   diag_rmse_pa(&a.res) / 1e5, diag_phase_name(worst_phase(&a.res)));
            json_metrics(&a);
            printf(", \"phases\": ");
            json_phases(&a.res);
            printf("}");
        }
        printf("}\n");
    } else {
        printf("%s\n\n", summary);
        print_metrics_text(&b);
        if (ap) print_metrics_text(&a);
        printf("\n");
        print_phases_text(&b, ap);
    }
    int rc = 0;
    if (o.report) {
        char title[400];
        snprintf(title, sizeof title, "%.63s against %.300s", P->par.name, g_meas.source);
        if (report_write(o.report, P, title, summary, &b, ap, NULL, err, sizeof err)) { fprintf(stderr, "airbrake compare: %s\n", err); rc = 2; }
        else fprintf(stderr, "airbrake compare: report %s\n", o.report);
    }
    free_side(&b);
    if (ap) free_side(&a);
    diag_release(P);
    meas_free(&g_meas);
    return rc;
}

/* engineers' units for the text output (the specs stay SI) */
static double show_scale(ab_dim d)
{
    return d == AB_DIM_VOLUME ? 1e3 : d == AB_DIM_LENGTH ? 1e3 : d == AB_DIM_AREA ? 1e6 : d == AB_DIM_PRESSURE ? 1e-5
         : d == AB_DIM_TIME ? 1e3 : 1.0;
}

static const char *show_unit(ab_dim d)
{
    return d == AB_DIM_VOLUME ? " L" : d == AB_DIM_LENGTH ? " mm" : d == AB_DIM_AREA ? " mm2" : d == AB_DIM_PRESSURE ? " bar"
         : d == AB_DIM_TIME ? " ms" : d == AB_DIM_NONE ? "" : " (SI)";
}

static void params_text(const ab_effect_inst *fx, char *buf, size_t len, int json)
{
    size_t u = 0;
    buf[0] = '\0';
    int first = 1;
    for (int j = 0; j < fx->def->n_params && u < len; j++) {
        const ab_effect_param *q = &fx->def->params[j];
        if (!ab_effect_param_fitted(fx->def, j, g_prob.mode))
            continue;
        int w = json ? snprintf(buf + u, len - u, "%s\"%s\": %.6g", first ? "" : ", ", q->name, fx->p[j])
                     : snprintf(buf + u, len - u, "%s%s=%.4g%s", first ? "" : " ", q->name, fx->p[j] * show_scale(q->dim),
                                show_unit(q->dim));
        if (w < 0) break;
        u += (size_t)w;
        first = 0;
    }
}

static int n_sel(const diag_set *S)
{
    int n = 0;
    for (int i = 0; i < S->ns; i++) n += !S->s[i].known;
    return n;
}

static int diag_report_html(const diag_opts *o, diag_problem *P, const diag_report *rep, char *err, size_t errlen);

/* JSON numbers: never NaN or Inf (null instead; the caller says why). */
static void jnum(const char *fmt, double v)
{
    if (isfinite(v)) printf(fmt, v);
    else printf("null");
}

/* A shell word: quoted when it holds anything but plain characters. */
static void shell_word(char *buf, size_t len, const char *w)
{
    int plain = *w != '\0';
    for (const char *c = w; *c; c++)
        if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./:=,+-%@", *c)) plain = 0;
    if (plain) { snprintf(buf, len, "%s", w); return; }
    size_t u = 0;
    if (u + 1 < len) buf[u++] = '\'';
    for (const char *c = w; *c && u + 5 < len; c++) {
        if (*c == '\'') { memcpy(buf + u, "'\\''", 4); u += 4; }
        else buf[u++] = *c;
    }
    if (u + 1 < len) buf[u++] = '\'';
    buf[u] = '\0';
}

/* Appends printf-formatted text to buf[*u..len). */
static void cat(char *buf, size_t len, size_t *u, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static void cat(char *buf, size_t len, size_t *u, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    if (*u < len) {
        int w = vsnprintf(buf + *u, len - *u, fmt, ap);   // NOLINT(clang-analyzer-valist.Uninitialized): va_start is above
        if (w > 0) *u += (size_t)w;
        if (*u >= len) *u = len - 1;
    }
    va_end(ap);
}

/* "airbrake compare --vehicle V [--mode M] [--set ...] [--pedal P] [--t0 S] --measured F"
 * plus the --set and --effect of a model: a command that pastes and runs. */
static void model_command(const diag_opts *o, const diag_set *S, char *buf, size_t len)
{
    char w[1200];
    size_t u = 0;
    buf[0] = '\0';
    shell_word(w, sizeof w, o->m.vehicle ? o->m.vehicle : "serial");
    cat(buf, len, &u, "airbrake compare --vehicle %s", w);
    if (o->m.mode != AB_MODE_DEFAULT) cat(buf, len, &u, " --mode %s", ab_mode_name(o->m.mode));
    for (int i = 0; i < o->m.nsets; i++) {
        int dup = 0;   /* a refitted parameter replaces the user's --set of it */
        for (int j = 0; S && j < S->ns; j++) {
            const ab_param_def *d = S->s[j].c.vp;
            char nm[128];
            if (!d) continue;
            snprintf(nm, sizeof nm, "%s.%s=", d->section, d->key);
            if (strncmp(o->m.sets[i], nm, strlen(nm)) == 0) dup = 1;
        }
        if (dup) continue;
        shell_word(w, sizeof w, o->m.sets[i]);
        cat(buf, len, &u, " --set %s", w);
    }
    if (o->m.pedal) { shell_word(w, sizeof w, o->m.pedal); cat(buf, len, &u, " --pedal %s", w); }
    if (!isnan(o->t0)) cat(buf, len, &u, " --t0 %.6g", o->t0);
    shell_word(w, sizeof w, o->measured);
    cat(buf, len, &u, " --measured %s", w);
    for (int j = 0; S && j < S->ns; j++) {
        const diag_cand *c = &S->s[j].c;
        if (c->vp) cat(buf, len, &u, " --set %s.%s=%.6g", c->vp->section, c->vp->key, c->value);
    }
    for (int j = 0; S && j < S->ns; j++) {
        const diag_cand *c = &S->s[j].c;
        if (c->vp) continue;
        char spec[300];
        ab_effect_format(&c->fx, spec, sizeof spec);
        cat(buf, len, &u, " --effect %s", spec);
    }
}

/* Fitted values of a candidate in engineers' units ("volume=0.5 L"). */
static void cand_values(const diag_cand *c, char *buf, size_t len)
{
    if (c->vp) snprintf(buf, len, "%.4g%s (file: %.4g%s)", c->value * show_scale(c->vp->dim), show_unit(c->vp->dim),
                        c->vehicle_value * show_scale(c->vp->dim), show_unit(c->vp->dim));
    else params_text(&c->fx, buf, len, 0);
}

static void json_cand_head(const diag_cand *c)
{
    if (c->vp) printf("\"effect\": \"%s.%s\", \"circuit\": \"vehicle\", \"params\": {\"%s.%s\": %.6g}, \"kind\": \"parameter\", "
                      "\"vehicle_value\": %.6g", c->vp->section, c->vp->key, c->vp->section, c->vp->key, c->value, c->vehicle_value);
    else {
        char ps[512];
        params_text(&c->fx, ps, sizeof ps, 1);
        printf("\"effect\": \"%s\", \"circuit\": \"%s\", \"params\": {%s}", c->fx.def->name, circ_name(c->fx.circuit), ps);
        if (ab_effect_kind_of(c->fx.def) == AB_KIND_MEASURE) { /* the measured channels it reads */
            unsigned b = diag_cand_measured(c, &g_meas);
            printf(", \"channels\": [");
            for (int k = 0, n = 0; k < MEAS_NCH; k++)
                if (b & (1u << k))
                    printf("%s\"%s\"", n++ ? ", " : "", meas_ch_name(k));
            printf("]");
        }
    }
}

/* The name of target j of the final model ("line_volume.volume", "relay.threshold"). */
static void target_name(const diag_set *S, int j, char *buf, size_t len, ab_dim *dim)
{
    const diag_target *t = &S->tg[j];
    if (t->vp) { snprintf(buf, len, "%s.%s", t->vp->section, t->vp->key); *dim = t->vp->dim; }
    else {
        const ab_effect_param *q = &S->fx[t->fx_i].def->params[t->fx_p];
        snprintf(buf, len, "%s.%s", S->fx[t->fx_i].def->name, q->name);
        *dim = q->dim;
    }
}

static void print_diag_json(const diag_opts *o, const diag_problem *P, const diag_report *rep, const char *cmdline)
{
    double rm0 = diag_rmse_pa(&rep->base);
    printf("{\"vehicle\": \"%s\", \"mode\": \"%s\", \"measured\": \"%s\", \"t0_s\": ", P->par.name, ab_mode_name(P->mode), g_meas.source);
    jnum("%.6f", rep->base.t0_s);
    printf(", \"t0_source\": \"%s\", \"noise_bar\": ", !isnan(o->t0) ? "--t0" : rep->t0_from_pedal ? "pedal" : "pressure rise");
    jnum("%.6f", P->noise_all_pa / 1e5);
    printf(", \"rmse_bar_base\": ");
    jnum("%.6f", rm0 / 1e5);
    if (rep->nknown) { /* the model with the --effect items fitted, before the selection */
        printf(", \"rmse_bar_known\": ");
        jnum("%.6f", rep->rmse_known_pa / 1e5);
    }
    printf(", \"rmse_bar_final\": ");
    jnum("%.6f", rep->rmse_final_pa / 1e5);
    printf(", \"verdict\": \"%s\", \"adequate\": %s, \"ambiguous\": %s, \"any_at_bound\": %s, \"removed_pct\": ",
           diag_verdict_name(rep->verdict), rep->adequate ? "true" : "false", rep->ambiguous ? "true" : "false",
           rep->any_at_bound ? "true" : "false");
    jnum("%.2f", rep->removed_pct);
    printf(", \"floor_factor\": %.2f, \"residual_white\": %s", DIAG_FLOOR, rep->all_white ? "true" : "false");
    if (rep->worst_channel >= 0)
        printf(", \"worst_channel\": \"%s\", \"worst_phase\": \"%s\"", meas_ch_name(rep->worst_channel), diag_phase_name(rep->worst_phase));
    if (!rep->t0_from_pedal && isnan(o->t0))
        printf(", \"note\": \"no pedal or brake-switch channel: a delay common to every channel cannot be told from a later trigger\"");
    if (rep->ambiguous) {
        const diag_step *st = &rep->steps[rep->amb_step];
        char an[128];
        diag_cand_name(&st->alt, an, sizeof an);
        printf(", \"ambiguous_alternatives\": %d", st->nalt);
        printf(", \"ambiguous_step\": %d, \"ambiguous_with\": \"%s\", \"separating_channel\": \"%s\", \"separating_rms_bar\": %.5f, "
               "\"separating_measured\": %s", rep->amb_step + 1, an, rep->sep_channel >= 0 ? meas_ch_name(rep->sep_channel) : "",
               rep->sep_rms_pa / 1e5, rep->sep_measured ? "true" : "false");
    }
    printf(", \"seconds\": %.3f, \"simulations\": %ld,\n \"channels\": {", rep->seconds, rep->evals);
    int first = 1;
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!g_meas.ch[k].present) continue;
        printf("%s\"%s\": {\"rmse_bar_final\": %.6f, \"noise_bar\": %.6f, \"ljung_box_q\": ", first ? "" : ", ", meas_ch_name(k),
               rep->rmse_ch_pa[k] / 1e5, P->noise_pa[k] / 1e5);
        jnum("%.2f", rep->q[k]);
        printf(", \"white\": %s}", rep->white[k] ? "true" : "false");
        first = 0;
    }
    printf("},\n \"selected\": [");
    const diag_set *S = &rep->final;
    for (int i = 0; i < S->ns; i++) {
        const diag_sel *sl = &S->s[i];
        printf("%s\n  {", i ? "," : "");
        json_cand_head(&sl->c);
        printf(", \"known\": %s, \"interval\": {", sl->known ? "true" : "false");
        int atb = 0;
        for (int j = sl->tg0; j < sl->tg0 + sl->ntg; j++) {
            char nm[128];
            ab_dim dim;
            target_name(S, j, nm, sizeof nm, &dim);
            const char *leaf = sl->c.vp ? nm : strchr(nm, '.') + 1;
            printf("%s\"%s\": [", j > sl->tg0 ? ", " : "", leaf);
            jnum("%.6g", rep->est[j].ci_lo);
            printf(", ");
            jnum("%.6g", rep->est[j].ci_hi);
            printf("]");
            atb |= rep->est[j].at_bound;
        }
        printf("}, \"sigma\": {");
        for (int j = sl->tg0; j < sl->tg0 + sl->ntg; j++) {
            char nm[128];
            ab_dim dim;
            target_name(S, j, nm, sizeof nm, &dim);
            printf("%s\"%s\": ", j > sl->tg0 ? ", " : "", sl->c.vp ? nm : strchr(nm, '.') + 1);
            jnum("%.6g", rep->est[j].sigma);
        }
        printf("}%s, \"rmse_bar_after\": ", isfinite(sl->ntg ? rep->est[sl->tg0].sigma : 0) ? ""
                                             : ", \"sigma_null\": \"not identifiable (singular Jacobian)\"");
        jnum("%.6f", sl->rmse_after_pa / 1e5);
        printf(", \"at_bound\": %s}", atb ? "true" : "false");
    }
    printf("\n ],\n \"correlations\": [");
    first = 1;
    for (int a = 0; a < S->nt; a++)
        for (int b = a + 1; b < S->nt; b++) {
            if (!isfinite(rep->corr[a][b])) continue;
            char na[128], nb[128];
            ab_dim d;
            target_name(S, a, na, sizeof na, &d);
            target_name(S, b, nb, sizeof nb, &d);
            printf("%s{\"a\": \"%s\", \"b\": \"%s\", \"r\": %.4f}", first ? "" : ", ", na, nb, rep->corr[a][b]);
            first = 0;
        }
    printf("],\n \"steps\": [\n  {\"step\": 0, \"op\": \"base\", \"rmse_bar\": ");
    jnum("%.6f", rm0 / 1e5);
    printf(", \"bic\": %.2f}", rep->base.n ? (double)rep->base.n * log(rep->base.rss_pa2 / (double)rep->base.n) : 0);
    for (int i = 0; i < rep->nsteps; i++) {
        const diag_step *st = &rep->steps[i];
        printf(",\n  {\"step\": %d, \"op\": \"%s\", ", i + 1, diag_step_op_name(st->op));
        json_cand_head(&st->c);
        if (st->op == 2) { /* the item it replaced */
            printf(", \"replaced\": {");
            json_cand_head(&st->out);
            printf("}");
        }
        printf(", \"rmse_bar\": ");
        jnum("%.6f", st->rmse_pa / 1e5);
        printf(", \"bic\": %.2f, \"ambiguous\": %s", st->bic, st->ambiguous ? "true" : "false");
        if (st->ambiguous) { /* the explanations that fit as well, each on top of the same model */
            printf(", \"alternatives\": [");
            for (int a = 0; a < st->nalt; a++) {
                printf("%s{", a ? ", " : "");
                json_cand_head(&st->alts[a]);
                printf("}");
            }
            printf("]");
        }
        printf("}");
    }
    printf("\n ],\n \"command\": \"");
    for (const char *c = cmdline; *c; c++) {
        if (*c == '"' || *c == '\\') putchar('\\');
        putchar(*c);
    }
    printf("\",\n \"ranking\": [");
    for (int i = 0; i < rep->n; i++) {
        const diag_rank *r = &rep->r[i];
        printf("%s\n  {", i ? "," : "");
        json_cand_head(&r->c);
        printf(", \"rmse_bar_before\": %.6f, \"rmse_bar_after\": %.6f, \"delta_bic\": %.2f, \"significant\": %s, "
               "\"phase\": \"%s\", "
               "\"fitted\": %s",
               r->rmse_before_pa / 1e5, r->rmse_after_pa / 1e5, r->dbic, r->significant ? "true" : "false",
               r->coarse ? "" : diag_phase_name(r->phase), r->coarse ? "false" : "true");
        if (r->c.vp) printf(", \"spec\": \"--set %s.%s=%.6g\"}", r->c.vp->section, r->c.vp->key, r->c.value);
        else {
            char spec[300];
            ab_effect_format(&r->c.fx, spec, sizeof spec);
            printf(", \"spec\": \"%s\"}", spec);
        }
    }
    printf("\n ]}\n");
}

static void print_diag_text(const diag_opts *o, const diag_problem *P, const diag_report *rep, const char *cmdline, int nc)
{
    double rm0 = diag_rmse_pa(&rep->base), noise = P->noise_all_pa;
    int nch = 0;
    for (int k = 0; k < MEAS_NCH; k++) nch += g_meas.ch[k].present;
    printf("diagnose: %s (%s mode) against %s: %d channels, %zu samples, t0 = %.4f s (%s)\n", P->par.name, ab_mode_name(P->mode),
           g_meas.source, nch, P->n_total, rep->base.t0_s,
           !isnan(o->t0) ? "--t0" : rep->t0_from_pedal ? "from the pedal channel" : "from the pressure rise, refined by least squares");
    printf("base model RMSE %.4f bar; noise estimate %.4f bar (floor %.1fx = %.4f bar); %d candidates, %ld simulations in %.2f s\n",
           rm0 / 1e5, noise / 1e5, DIAG_FLOOR, DIAG_FLOOR * noise / 1e5, nc, rep->evals, rep->seconds);
    if (!rep->t0_from_pedal && isnan(o->t0))
        printf("Note: the file has no pedal or brake-switch column, so t0 is found from the pressures: a delay common to every "
               "channel cannot be told from a later trigger (it is absorbed into t0).\n");
    int nfit = 0;
    for (int i = 0; i < rep->n; i++)
        nfit += !rep->r[i].coarse;
    printf(
        "\nFirst step: every candidate scored by a coarse pass (3 simulations, linearised), the best %d fitted alone "
        "(\"coarse\": not fitted, the coarse score):\n%-4s %-26s %-34s %10s %10s %9s %-9s %s\n",
        nfit, "rank", "candidate", "fitted", "RMSE_bar", "after_bar", "dBIC", "phase", "");
    for (int i = 0; i < rep->n && i < 12; i++) {
        const diag_rank *r = &rep->r[i];
        char nm[128], ps[256];
        diag_cand_name(&r->c, nm, sizeof nm);
        cand_values(&r->c, ps, sizeof ps);
        printf("%-4d %-26s %-34s %10.4f %10.4f %9.1f %-9s %s\n", i + 1, nm, ps, r->rmse_before_pa / 1e5,
               r->rmse_after_pa / 1e5, r->dbic, r->coarse ? "" : diag_phase_name(r->phase),
               r->coarse        ? "coarse"
               : r->significant ? "significant"
                                : "");
    }
    if (rep->n > 12) printf("     (%d more)\n", rep->n - 12);
    printf(
        "\nForward selection (joint refit of every selected parameter after each step), then the backward check; above "
        "the noise floor, exchanges (swap: an item replaced by the best addition to the model without it):\n");
    printf("%-5s %-6s %-26s %-40s %10s %8s %12s\n", "step", "", "item", "fitted (joint)", "RMSE_bar", "x noise", "BIC");
    printf("%-5d %-6s %-26s %-40s %10.4f %8.2f %12.1f\n", 0, "base", "model", "", rm0 / 1e5, rm0 / noise,
           rep->base.n ? (double)rep->base.n * log(rep->base.rss_pa2 / (double)rep->base.n) : 0);
    if (rep->nknown) /* the effects given with --effect, fitted before the selection */
        printf("%-5s %-6s %-26s %-40s %10.4f %8.2f %12.1f\n", "", "known", "model + --effect", "",
               rep->rmse_known_pa / 1e5, rep->rmse_known_pa / noise, rep->bic_known);
    for (int i = 0; i < rep->nsteps; i++) {
        const diag_step *st = &rep->steps[i];
        char nm[128], ps[256];
        diag_cand_name(&st->c, nm, sizeof nm);
        cand_values(&st->c, ps, sizeof ps);
        printf("%-5d %-6s %-26s %-40s %10.4f %8.2f %12.1f%s\n", i + 1,
               st->op == 2  ? "swap"
               : st->op > 0 ? "add"
                            : "remove",
               nm, st->op > 0 ? ps : "", st->rmse_pa / 1e5, st->rmse_pa / noise, st->bic,
               st->ambiguous ? "  ambiguous" : "");
        if (st->op == 2) {
            diag_cand_name(&st->out, nm, sizeof nm);
            printf("%-5s %-6s   (for %s)\n", "", "", nm);
        }
    }
    const diag_set *S = &rep->final;
    if (S->ns) {
        printf("\nFinal model, fitted values with 95 %% intervals (sandwich covariance over %.0f ms blocks of the "
               "residual, "
               "at least the white-noise one; residual lag-1 autocorrelation r1 = %.2f):\n",
               DIAG_HAC_BLOCK_S * 1e3, rep->r1);
        for (int i = 0; i < S->ns; i++) {
            const diag_sel *sl = &S->s[i];
            char nm[128];
            diag_cand_name(&sl->c, nm, sizeof nm);
            printf("  %s%s\n", nm, sl->known ? " (given with --effect)" : "");
            for (int j = sl->tg0; j < sl->tg0 + sl->ntg; j++) {
                char tn[128];
                ab_dim dim;
                target_name(S, j, tn, sizeof tn, &dim);
                const diag_est *e = &rep->est[j];
                double sc = show_scale(dim);
                printf("    %-28s %10.4g%s", tn, e->value * sc, show_unit(dim));
                if (isfinite(e->sigma)) printf("  (95 %%: %.4g .. %.4g)", e->ci_lo * sc, e->ci_hi * sc);
                else printf("  (interval: not identifiable from this measurement)");
                if (e->at_bound)
                    printf("  AT THE BOUND of its range %.4g .. %.4g%s: the optimum may lie outside, the value is no estimate",
                           e->lo * sc, e->hi * sc, show_unit(dim));
                printf("\n");
            }
            if (sl->c.vp) {
                double v = sl->c.value, f = sl->c.vehicle_value;
                if (f > 0 && strstr(sl->c.vp->key, "area"))
                    printf("    -> your %s is %.0f %% %s than the vehicle file says\n", sl->c.vp->section, fabs(100 * (v / f - 1)),
                           v > f ? "larger" : "smaller");
                else
                    printf("    -> your %s.%s is %.4g%s, not %.4g%s\n", sl->c.vp->section, sl->c.vp->key, v * show_scale(sl->c.vp->dim),
                           show_unit(sl->c.vp->dim), f * show_scale(sl->c.vp->dim), show_unit(sl->c.vp->dim));
            }
        }
        for (int a = 0; a < S->nt; a++)
            for (int b = a + 1; b < S->nt; b++)
                if (fabs(rep->corr[a][b]) > 0.7) {
                    char na[128], nb[128];
                    ab_dim d;
                    target_name(S, a, na, sizeof na, &d);
                    target_name(S, b, nb, sizeof nb, &d);
                    printf("  correlated: %s and %s (r = %+.2f): the data constrain a combination of the two\n", na, nb, rep->corr[a][b]);
                }
    }
    printf("\n");
    double ratio = rep->rmse_final_pa / noise;
    if (rep->verdict == DIAG_ADEQUATE)
        printf("Verdict: adequate. RMSE %.4f bar is within %.1fx the noise estimate (%.4f bar) and every channel's residual is "
               "white (Ljung-Box Q, 20 lags, below the chi-square 99.9 %% point %.1f, or no autocorrelation above %.2f). "
               "Nothing to add.\n", rep->rmse_final_pa / 1e5, DIAG_FLOOR, noise / 1e5, DIAG_LB_CHI2_999, DIAG_R_WHITE);
    else if (rep->verdict == DIAG_EXPLAINED)
        printf("Verdict: explained. With the selected items the RMSE is %.4f bar (%.2fx the noise, floor %.1fx) and every "
               "channel's residual is white (Ljung-Box Q < %.1f or no autocorrelation above %.2f).\n", rep->rmse_final_pa / 1e5, ratio,
               DIAG_FLOOR, DIAG_LB_CHI2_999, DIAG_R_WHITE);
    else {
        const char *where = rep->worst_channel >= 0 ? diag_phase_words(rep->worst_phase) : "?";
        const char *chn = rep->worst_channel >= 0 ? meas_ch_name(rep->worst_channel) : "?";
        if (n_sel(S))
            printf("Verdict: UNEXPLAINED. The best explanation removes %.0f %% of the squared error but leaves %.1fx the noise%s; "
                   "the rest is in the %s phase of %s: the model structure or its calibration is off here.\n",
                   rep->removed_pct, ratio, rep->all_white ? "" : " and a structured residual", where, chn);
        else
            printf("Verdict: UNEXPLAINED. No candidate explains it: the model leaves %.1fx the noise%s, most of it in the %s phase "
                   "of %s: the model structure or its calibration is off here.\n",
                   ratio, rep->all_white ? "" : " and a structured residual", where, chn);
        printf("  Structured channels (Ljung-Box Q >= %.1f and an autocorrelation above %.2f):", DIAG_LB_CHI2_999, DIAG_R_WHITE);
        for (int k = 0; k < MEAS_NCH; k++)
            if (g_meas.ch[k].present && !rep->white[k]) printf(" %s (Q=%.0f, RMSE %.4f bar)", meas_ch_name(k), rep->q[k], rep->rmse_ch_pa[k] / 1e5);
        printf("\n");
    }
    if (rep->any_at_bound) printf("Warning: a fitted value sits on a bound of its range (above): it is not an estimate.\n");
    if (rep->ambiguous) {
        const diag_step *st = &rep->steps[rep->amb_step];
        char an[128], av[256], bn[128];
        diag_cand_name(&st->alt, an, sizeof an);
        cand_values(&st->alt, av, sizeof av);
        diag_cand_name(&st->c, bn, sizeof bn);
        printf("Ambiguous at step %d: %s (%s) explains it about as well as %s (RMSE %.4f bar); this measurement cannot tell "
               "the two apart.\n", rep->amb_step + 1, an, av, bn, st->alt_rmse_pa / 1e5);
        if (st->nalt > 1) {
            char cn[128], cv[256];
            diag_cand_name(&st->alts[1], cn, sizeof cn);
            cand_values(&st->alts[1], cv, sizeof cv);
            printf("  So does %s (%s).\n", cn, cv);
        }
        if (rep->hint) printf("  %s.\n", rep->hint);
        if (rep->sep_channel >= 0)
            printf("  The two fitted models differ most on %s (RMS %.4f bar)%s.\n", meas_ch_name(rep->sep_channel), rep->sep_rms_pa / 1e5,
                   rep->sep_measured ? ", which is measured: the difference is near the noise" : ": measure it to decide");
    }
    printf("%s:\n  %s\n", S->ns ? "The model" : "The model as it is", cmdline);
}

int airbrake_cmd_diagnose(int argc, char **argv)
{
    diag_opts o;
    int pr = parse(&o, argc, argv, "diagnose");
    if (pr)
        return pr > 0 ? 0 : 2;
    if (setup(&o, "diagnose")) return 2;
    diag_problem *P = &g_prob;
    char err[1024];
    static diag_report rep;
    diag_options opt;
    diag_options_default(&opt);
    opt.max_effects = o.max_effects;
    opt.threads = o.threads;
    opt.miscalibration = !o.no_calibration;
    opt.known = o.m.fx;
    opt.nknown = o.m.nfx;
    if (diag_diagnose_opt(P, &opt, &rep, progress, "diagnose", err, sizeof err)) { fprintf(stderr, "airbrake diagnose: %s\n", err); return 2; }
    static diag_cand cands[DIAG_MAX_CAND];
    int nc = diag_candidates(&P->par, P->mode, opt.miscalibration, cands, DIAG_MAX_CAND);
    char cmdline[4096];
    model_command(&o, &rep.final, cmdline, sizeof cmdline);
    if (o.m.json) print_diag_json(&o, P, &rep, cmdline);
    else print_diag_text(&o, P, &rep, cmdline, nc);
    int rc = 0;
    if (o.report && diag_report_html(&o, P, &rep, err, sizeof err)) { fprintf(stderr, "airbrake diagnose: %s\n", err); rc = 2; }
    diag_release(P);
    meas_free(&g_meas);
    return rc;
}

/* The HTML report of diagnose: the base model and the final one. */
static int diag_report_html(const diag_opts *o, diag_problem *P, const diag_report *rep, char *err, size_t errlen)
{
    static report_side b, a;
    int rc = -1;
    if (alloc_side(&b, "model") || alloc_side(&a, "selected model")) { snprintf(err, errlen, "out of memory"); goto out; }
    if (diag_eval(P, &P->par, o->m.fx, 0, &b.res, b.yhat, err, errlen) || diag_set_eval(P, &rep->final, &a.res, a.yhat, err, errlen))
        goto out;
    for (int k = 0; k < MEAS_NCH; k++)
        if (g_meas.ch[k].present) {
            diag_channel_metrics(P, k, b.yhat[k], b.res.t0_s, &b.met[k]);
            diag_channel_metrics(P, k, a.yhat[k], a.res.t0_s, &a.met[k]);
        }
    char title[400], summary[1024];
    snprintf(title, sizeof title, "diagnose: %.63s against %.300s", P->par.name, g_meas.source);
    snprintf(summary, sizeof summary, "Verdict: %s. RMSE %.4f bar (base) -> %.4f bar (selected model); noise estimate %.4f bar.",
             diag_verdict_name(rep->verdict), diag_rmse_pa(&rep->base) / 1e5, rep->rmse_final_pa / 1e5, P->noise_all_pa / 1e5);
    rc = report_write(o->report, P, title, summary, &b, &a, rep, err, errlen);
    if (rc == 0) fprintf(stderr, "airbrake diagnose: report %s\n", o->report);
out:
    free_side(&b);
    free_side(&a);
    return rc;
}

/* --param NAME for fit: a vehicle parameter (SECTION.KEY, a decade either
 * side of the file's value inside its documented range) or an effect's
 * (EFFECT.PARAM, over the effect's plausible range): the instance is the
 * --effect of that name, or one added at its defaults on both circuits
 * (on the front, then the rear, where "both" is refused). */
static int fit_target(diag_opts *o, const char *name, diag_target *tg)
{
    const ab_param_def *d = ab_param_find_dotted(name);
    if (d) {
        double v = ab_param_get(&o->m.par, d);
        double lo = v > 0 ? fmax(d->min, v / 10) : d->min, hi = v > 0 ? fmin(d->max, v * 10) : d->max;
        *tg = (diag_target){.vp = d, .lo = lo, .hi = hi, .logscale = lo > 0 && hi / lo >= 20};
        return 0;
    }
    const char *dot = strchr(name, '.');
    char en[AB_NAME_LEN];
    const ab_effect_def *e = NULL;
    if (dot && (size_t)(dot - name) < sizeof en) {
        memcpy(en, name, (size_t)(dot - name));
        en[dot - name] = '\0';
        e = ab_effect_find(en);
    }
    if (!e) {
        fprintf(stderr, "airbrake fit: --param '%s': unknown parameter (a vehicle parameter SECTION.KEY, see airbrake params, "
                        "or EFFECT.PARAM, see airbrake effects)\n", name);
        return -1;
    }
    int j = -1;
    for (int q = 0; q < e->n_params; q++)
        if (strcmp(e->params[q].name, dot + 1) == 0) j = q;
    if (j < 0) {
        char keys[512] = "";
        size_t u = 0;
        for (int q = 0; q < e->n_params; q++) cat(keys, sizeof keys, &u, "%s%s", q ? ", " : "", e->params[q].name);
        fprintf(stderr, "airbrake fit: --param '%s': effect %s has no parameter '%s' (valid: %s)\n", name, e->name, dot + 1, keys);
        return -1;
    }
    int fi = -1;
    for (int i = 0; i < o->m.nfx; i++)
        if (o->m.fx[i].def == e) { fi = i; break; }
    if (fi < 0) {
        if (o->m.nfx >= AB_MAX_EFFECTS) { fprintf(stderr, "airbrake fit: more than %d effects\n", AB_MAX_EFFECTS); return -1; }
        static ab_model m;
        const ab_circuit circ[3] = {AB_CIRCUIT_BOTH, AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR};
        char err[512];
        for (int c = 0; c < 3 && fi < 0; c++) {
            ab_effect_inst x;
            memset(&x, 0, sizeof x);
            x.def = e;
            x.circuit = circ[c];
            for (int q = 0; q < e->n_params; q++) {
                double lo, hi;
                ab_effect_param_range(e, q, o->m.mode, &lo, &hi);
                x.p[q] = fmin(fmax(e->params[q].def, lo), hi);
            }
            if (ab_model_init(&m, &o->m.par, o->m.mode, &x, 1, err, sizeof err) == 0) {
                fi = o->m.nfx;
                o->m.fx[o->m.nfx++] = x;
            }
        }
        if (fi < 0) { fprintf(stderr, "airbrake fit: --param '%s': the model refuses %s on any circuit: %s\n", name, e->name, err); return -1; }
    }
    double lo, hi;
    ab_effect_fit_range(e, j, o->m.mode, &lo, &hi);
    *tg = (diag_target){.fx_i = fi, .fx_p = j, .lo = lo, .hi = hi, .logscale = lo > 0 && hi / lo >= 20};
    return 0;
}

static int free_fn(void *t, const char *v, char *err, size_t errlen)
{
    ab_calib_opts *c = t;
    return cli_append(c->frees, &c->nfree, AB_CALIB_MAX_FREE, v, "--free", err, errlen);
}

static int calib_set_fn(void *t, const char *v, char *err, size_t errlen)
{
    ab_calib_opts *c = t;
    return cli_append(c->sets, &c->nset, AB_CALIB_MAX_SETS, v, "--set", err, errlen);
}

/* airbrake fit --targets FILE: several parameters against measured single numbers (calib.h). */
static int fit_targets(int argc, char **argv)
{
    ab_calib_opts c = {.mode = AB_MODE_PHYSICAL, .maxeval = 300};
    int mode = 0;
    double maxeval = 300;
    const cli_opt opts[] = {
        CLI_OPT_STR("--targets", "FILE", &c.targets, "measured single numbers (vehicles/thesis_tests.csv) [required]"),
        CLI_OPT_FN("--free", "[VEH:]SEC.KEY=MIN..MAX", free_fn, &c,
                   "fit this parameter (units allowed), shared by every vehicle\n"
                   "or one vehicle's; VEH:pedal.time = the test's pedal ramp time [0.2 s],\n"
                   "VEH:pedal.delay = when the ramp starts after the test's time 0 [0 s]"),
        CLI_OPT_FN("--set", "[VEH:]SEC.KEY=VALUE", calib_set_fn, &c, "hold a parameter at a value"),
        CLI_OPT_CHOICE("--mode", "physical|thesis", &mode, "[physical]"),
        CLI_OPT_INT("--maxeval", "N", 1, 100000, &maxeval, "simulations of the fit [300]"),
        CLI_OPT_END,
    };
    const cli_opt *tabs[] = {opts, NULL};
    int pr = cli_parse("fit", "usage: airbrake fit --targets FILE [options]\n", tabs, argc, argv, 1);
    if (pr)
        return pr > 0 ? 0 : 2;
    if (!c.targets) {
        fprintf(stderr, "airbrake fit: --targets FILE is required\n");
        return 2;
    }
    c.mode = mode == 0 ? AB_MODE_PHYSICAL : AB_MODE_THESIS;
    c.maxeval = (int)maxeval;
    return ab_calib_run(&c);
}

int airbrake_cmd_fit(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (strcmp(argv[i], "--targets") == 0)
            return fit_targets(argc, argv);
    diag_opts o;
    int pr = parse(&o, argc, argv, "fit");
    if (pr)
        return pr > 0 ? 0 : 2;
    /* other ways of choosing what to fit dispatch here, before --param is required */
    if (!o.nparams) { fprintf(stderr, "airbrake fit: --param NAME is required (e.g. fbv.inlet_area or line_volume.volume)\n"); return 2; }
    static diag_set S;
    memset(&S, 0, sizeof S);
    for (int i = 0; i < o.nparams; i++)
        if (fit_target(&o, o.params[i], &S.tg[S.nt++])) return 2;
    if (setup(&o, "fit")) return 2;
    diag_problem *P = &g_prob;
    char err[1024];
    diag_result r0;
    if (diag_eval(P, &P->par, o.m.fx, o.m.nfx, &r0, NULL, err, sizeof err)) { fprintf(stderr, "airbrake fit: %s\n", err); return 2; }
    S.par = P->par;
    memcpy(S.fx, o.m.fx, sizeof S.fx);
    S.nfx = o.m.nfx;
    if (isatty(2)) fprintf(stderr, "airbrake fit: fitting %d parameter(s)...", S.nt);
    long e0 = P->evals;
    if (diag_fit(P, &S.par, S.fx, S.nfx, S.tg, S.nt, &S.res, err, sizeof err)) { fprintf(stderr, "airbrake fit: %s\n", err); return 2; }
    static diag_est est[DIAG_MAX_TG];
    static double corr[DIAG_MAX_TG][DIAG_MAX_TG];
    /* values and intervals of the physics: at the fine step, the columns on two threads */
    static diag_problem F, G;
    int have_f = diag_clone_fine(P, &F) == 0, have_g = have_f && diag_clone(&F, &G) == 0;
    diag_estimate(have_f ? &F : P, have_g ? &G : NULL, &S, est, corr);
    if (have_g)
        diag_release(&G);
    if (have_f)
        diag_release(&F);
    if (isatty(2)) fprintf(stderr, "\r%-60s\r", "");
    /* the command that uses the result: every fitted value as --set / --effect */
    static diag_set U;
    memset(&U, 0, sizeof U);
    for (int j = 0; j < S.nt && U.ns < DIAG_MAX_SEL; j++)
        if (S.tg[j].vp) {
            diag_cand *c = &U.s[U.ns++].c;
            c->vp = S.tg[j].vp;
            c->value = ab_param_get(&S.par, S.tg[j].vp);
        }
    for (int i = 0; i < S.nfx && U.ns < DIAG_MAX_SEL; i++) U.s[U.ns++].c.fx = S.fx[i];
    char cmdline[4096];
    model_command(&o, &U, cmdline, sizeof cmdline);
    double rm0 = diag_rmse_pa(&r0), rm1 = diag_rmse_pa(&S.res);
    if (o.m.json) {
        printf("{\"vehicle\": \"%s\", \"rmse_bar_before\": ", P->par.name);
        jnum("%.6f", rm0 / 1e5);
        printf(", \"rmse_bar_after\": ");
        jnum("%.6f", rm1 / 1e5);
        printf(", \"noise_bar\": ");
        jnum("%.6f", P->noise_all_pa / 1e5);
        printf(", \"simulations\": %ld, \"params\": {", P->evals - e0);
    } else {
        printf("fit: %s against %s, %ld simulations; RMSE %.4f -> %.4f bar (noise estimate %.4f bar)\n", P->par.name, g_meas.source,
               P->evals - e0, rm0 / 1e5, rm1 / 1e5, P->noise_all_pa / 1e5);
    }
    for (int j = 0; j < S.nt; j++) {
        const diag_target *t = &S.tg[j];
        char nm[128];
        ab_dim dim;
        target_name(&S, j, nm, sizeof nm, &dim);
        double v0 = t->vp ? ab_param_get(&P->par, t->vp) : o.m.fx[t->fx_i].p[t->fx_p], v1 = est[j].value;
        const char *unit = ab_dim_si(dim);
        if (o.m.json) {
            printf("%s\"%s\": {\"before\": %.6g, \"after\": %.6g, \"unit\": \"%s\", \"interval\": [", j ? ", " : "", nm, v0, v1, unit);
            jnum("%.6g", isfinite(est[j].sigma) ? est[j].ci_lo : NAN);
            printf(", ");
            jnum("%.6g", isfinite(est[j].sigma) ? est[j].ci_hi : NAN);
            printf("], \"sigma\": ");
            jnum("%.6g", est[j].sigma);
            if (!isfinite(est[j].sigma)) printf(", \"sigma_null\": \"not identifiable (singular Jacobian)\"");
            printf(", \"at_bound\": %s}", est[j].at_bound ? "true" : "false");
        } else {
            printf("  %s: %.6g -> %.6g %s", nm, v0, v1, unit);
            if (isfinite(est[j].sigma)) printf(" (95 %%: %.4g .. %.4g)", est[j].ci_lo, est[j].ci_hi);
            printf(" (searched %.4g .. %.4g)%s\n", t->lo, t->hi, est[j].at_bound ? "  AT THE BOUND: the optimum may lie outside" : "");
        }
    }
    if (o.m.json) {
        printf("}, \"command\": \"");
        for (const char *c = cmdline; *c; c++) {
            if (*c == '"' || *c == '\\') putchar('\\');
            putchar(*c);
        }
        printf("\"}\n");
    } else {
        for (int a = 0; a < S.nt; a++)
            for (int b = a + 1; b < S.nt; b++)
                if (fabs(corr[a][b]) > 0.7) {
                    char na[128], nb[128];
                    ab_dim d;
                    target_name(&S, a, na, sizeof na, &d);
                    target_name(&S, b, nb, sizeof nb, &d);
                    printf("  correlated: %s and %s (r = %+.2f)\n", na, nb, corr[a][b]);
                }
        printf("use:\n  %s\n", cmdline);
    }
    diag_release(P);
    meas_free(&g_meas);
    return 0;
}

int airbrake_cmd_synth(int argc, char **argv)
{
    diag_opts o;
    int pr = parse(&o, argc, argv, "synth");
    if (pr)
        return pr > 0 ? 0 : 2;
    if (!o.out) { fprintf(stderr, "airbrake synth: --out FILE is required\n"); return 2; }
    o.syn.duration_s = o.m.duration_s;
    if (!o.pretrigger_given) {
        uint64_t s = o.syn.seed * 0x9E3779B97F4A7C15ull + 7;
        s ^= s >> 31;
        s *= 0xBF58476D1CE4E5B9ull;
        s ^= s >> 29;
        o.syn.pretrigger_s = 0.05 + 0.2 * (double)(s >> 11) / 9007199254740992.0;
    }
    static ab_pedal pd;
    if (pedal_of(&o, &pd, "synth")) return 2;
    char err[1024];
    measurement m;
    if (diag_synth(&o.m.par, o.m.mode, o.m.fx, o.m.nfx, &pd, &o.syn, &m, err, sizeof err)) { fprintf(stderr, "airbrake synth: %s\n", err); return 2; }
    char comment[200];
    snprintf(comment, sizeof comment, "airbrake synth: DAQ %.0f Hz, pressures bar gauge", o.syn.rate_hz);
    int rc = diag_write_csv(&m, o.out, comment, err, sizeof err);
    meas_free(&m);
    if (rc) { fprintf(stderr, "airbrake synth: %s\n", err); return 2; }
    char fxs[1024];
    effects_text(o.m.fx, o.m.nfx, fxs, sizeof fxs);
    fprintf(stderr, "airbrake synth: %s, %s; pre-trigger %.4f s, noise %.4f bar, quantisation %.4f bar, seed %llu\n",
            o.m.par.name, o.m.nfx ? fxs : "no effects", o.syn.pretrigger_s, o.syn.noise_pa / 1e5, o.syn.quant_pa / 1e5,
            (unsigned long long)o.syn.seed);
    return 0;
}
