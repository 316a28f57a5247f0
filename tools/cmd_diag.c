/* cmd_diag.c — airbrake compare | diagnose | fit | synth: the model against
 * a measurement (tools/diag.h). */
#include <errno.h>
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
} diag_opts;

static const char diag_usage[] =
    "  --measured FILE       measurement: CSV (t_s,P_f_bar,...) or candump log (with --dbc, --map)\n"
    "  --channel CH=COLUMN   take channel CH (front, rear, 21, 22, tank_front, tank_rear) from COLUMN\n"
    "  --t0 S                start of actuation in the recording [found from the pressure rise]\n"
    "  --dbc FILE --map FILE DBC and binding for candump logs [built-in dbc/airbrake.dbc, .map]\n";

static int num(const char *cmd, const char *opt, const char *s, double lo, double hi, double *v)
{
    char *end = NULL;
    errno = 0;
    double x = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(x) || x < lo || x > hi) {
        fprintf(stderr, "airbrake %s: %s '%s': expected a number in %g .. %g\n", cmd, opt, s, lo, hi);
        return -1;
    }
    *v = x;
    return 0;
}

static int parse(diag_opts *o, int argc, char **argv, const char *cmd, const char *extra)
{
    memset(o, 0, sizeof *o);
    cli_model_defaults(&o->m);
    o->t0 = NAN;
    o->dbc = NULL; /* the built-in dbc/airbrake.dbc and .map (measure.h): no file read from the source tree */
    o->map = NULL;
    diag_synth_defaults(&o->syn);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            printf("usage: airbrake %s [options]\n%s%s%s", cmd, cli_model_usage, strcmp(cmd, "synth") ? diag_usage : "", extra);
            exit(0);
        }
        int rc = cli_model_option(&o->m, argc, argv, &i, cmd);
        if (rc < 0) return -1;
        if (rc == 1) continue;
        if (i + 1 >= argc) { fprintf(stderr, "airbrake %s: unknown option '%s' or missing value (see --help)\n", cmd, a); return -1; }
        const char *v = argv[++i];
        char err[256];
        double x;
        if (strcmp(a, "--measured") == 0) o->measured = v;
        else if (strcmp(a, "--report") == 0) o->report = v;
        else if (strcmp(a, "--dbc") == 0) o->dbc = v;
        else if (strcmp(a, "--map") == 0) o->map = v;
        else if (strcmp(a, "--channel") == 0) {
            if (meas_map_add(&o->chmap, v, err, sizeof err)) { fprintf(stderr, "airbrake %s: %s\n", cmd, err); return -1; }
        } else if (strcmp(a, "--t0") == 0) {
            if (num(cmd, a, v, -3600, 3600, &o->t0)) return -1;
        } else if (strcmp(a, "--param") == 0) {
            if (o->nparams >= 16) { fprintf(stderr, "airbrake %s: more than 16 --param\n", cmd); return -1; }
            o->params[o->nparams++] = v;
        } else if (strcmp(a, "--rate") == 0) {
            if (num(cmd, a, v, 10, 1e5, &o->syn.rate_hz)) return -1;
        } else if (strcmp(a, "--noise") == 0) {
            if (ab_parse_quantity(v, AB_DIM_PRESSURE, &o->syn.noise_pa, err, sizeof err)) { fprintf(stderr, "airbrake %s: --noise: %s\n", cmd, err); return -1; }
        } else if (strcmp(a, "--quant") == 0) {
            if (ab_parse_quantity(v, AB_DIM_PRESSURE, &o->syn.quant_pa, err, sizeof err)) { fprintf(stderr, "airbrake %s: --quant: %s\n", cmd, err); return -1; }
        } else if (strcmp(a, "--pretrigger") == 0) {
            if (num(cmd, a, v, 0, 60, &o->syn.pretrigger_s)) return -1;
            o->pretrigger_given = 1;
        } else if (strcmp(a, "--channels") == 0) {
            char lst[256];
            snprintf(lst, sizeof lst, "%s", v);
            char *sv = NULL;
            o->syn.channels = 0;
            for (char *tok = strtok_r(lst, ",", &sv); tok; tok = strtok_r(NULL, ",", &sv)) {
                int k = meas_ch_parse(tok);
                if (k < 0) { fprintf(stderr, "airbrake %s: --channels: unknown channel '%s' (valid: front, rear, 21, 22, tank_front, tank_rear)\n", cmd, tok); return -1; }
                o->syn.channels |= 1u << k;
            }
        } else if (strcmp(a, "--seed") == 0) {
            if (num(cmd, a, v, 0, 4e9, &x)) return -1;
            o->syn.seed = (uint64_t)x;
        } else {
            fprintf(stderr, "airbrake %s: unknown option '%s' (see airbrake %s --help)\n", cmd, a, cmd);
            return -1;
        }
    }
    if (o->m.both_modes) { fprintf(stderr, "airbrake %s: --mode both is for response\n", cmd); return -1; }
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

static void json_metrics(const report_side *s)
{
    int first = 1;
    printf("{");
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!g_meas.ch[k].present) continue;
        const diag_metrics *m = &s->met[k];
        printf("%s\"%s\": {\"rmse_bar\": %.6f, \"max_error_bar\": %.6f, \"max_error_t_s\": %.6f, \"fit_pct\": %.3f, ",
               first ? "" : ", ", meas_ch_name(k), m->rmse_pa / 1e5, m->max_err_pa / 1e5, m->max_err_t_s, m->fit_pct);
        if (isnan(m->t75_err_s)) printf("\"t75_error_s\": null, ");
        else printf("\"t75_measured_s\": %.6f, \"t75_model_s\": %.6f, \"t75_error_s\": %.6f, ", m->t75_meas_s, m->t75_model_s, m->t75_err_s);
        printf("\"settled_error_bar\": %.6f, \"ljung_box_q\": %.2f, \"white\": %s}", m->settled_err_pa / 1e5, m->ljung_box_q,
               m->white ? "true" : "false");
        first = 0;
    }
    printf("}");
}

static void json_phases(const diag_result *r)
{
    printf("{");
    for (int ph = 0; ph < DIAG_PH_N; ph++)
        printf("%s\"%s\": {\"samples\": %zu, \"rmse_bar\": %.6f, \"share\": %.4f}", ph ? ", " : "", diag_phase_name(ph),
               r->n_ph[ph], r->n_ph[ph] ? sqrt(r->rss_ph[ph] / (double)r->n_ph[ph]) / 1e5 : 0, r->rss_ph[ph] / r->rss_pa2);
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
    if (parse(&o, argc, argv, "compare", "  --report FILE.html    plots (gnuplot SVG) and tables in one HTML page\n")) return 2;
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
                      isnan(o.t0) ? "found from the pressure rise" : "--t0", P->noise_all_pa / 1e5, diag_rmse_pa(&b.res) / 1e5,
                      100 * b.res.rss_ph[wb] / b.res.rss_pa2, diag_phase_words(wb));
    if (ap && sl > 0 && (size_t)sl < sizeof summary)
        snprintf(summary + sl, sizeof summary - (size_t)sl, " With %s: RMSE %.4f bar (%+.0f %%).", fxs,
                 diag_rmse_pa(&a.res) / 1e5, 100 * (diag_rmse_pa(&a.res) / diag_rmse_pa(&b.res) - 1));
    if (o.m.json) {
        printf("{\"vehicle\": \"%s\", \"mode\": \"%s\", \"measured\": \"%s\", \"t0_s\": %.6f, \"noise_bar\": %.6f,\n", P->par.name,
               ab_mode_name(P->mode), g_meas.source, b.res.t0_s, P->noise_all_pa / 1e5);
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
        if (report_write(o.report, P, title, summary, &b, ap, err, sizeof err)) { fprintf(stderr, "airbrake compare: %s\n", err); rc = 2; }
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
        if (!q->fit) continue;
        int w = json ? snprintf(buf + u, len - u, "%s\"%s\": %.6g", first ? "" : ", ", q->name, fx->p[j])
                     : snprintf(buf + u, len - u, "%s%s=%.4g%s", first ? "" : " ", q->name, fx->p[j] * show_scale(q->dim),
                                show_unit(q->dim));
        if (w < 0) break;
        u += (size_t)w;
        first = 0;
    }
}

int airbrake_cmd_diagnose(int argc, char **argv)
{
    diag_opts o;
    if (parse(&o, argc, argv, "diagnose", "")) return 2;
    if (o.m.nfx) { fprintf(stderr, "airbrake diagnose: --effect is for compare; diagnose tries every effect\n"); return 2; }
    if (setup(&o, "diagnose")) return 2;
    diag_problem *P = &g_prob;
    char err[1024];
    static diag_report rep;
    if (diag_diagnose(P, &rep, progress, "diagnose", err, sizeof err)) { fprintf(stderr, "airbrake diagnose: %s\n", err); return 2; }
    double rm0 = diag_rmse_pa(&rep.base);
    if (o.m.json) {
        printf("{\"vehicle\": \"%s\", \"mode\": \"%s\", \"measured\": \"%s\", \"t0_s\": %.6f, \"noise_bar\": %.6f, "
               "\"rmse_bar_base\": %.6f, \"adequate\": %s, \"ambiguous\": %s, ", P->par.name, ab_mode_name(P->mode),
               g_meas.source, rep.base.t0_s, P->noise_all_pa / 1e5, rm0 / 1e5, rep.adequate ? "true" : "false",
               rep.ambiguous ? "true" : "false");
        if (rep.ambiguous)
            printf("\"ambiguous_with\": %d, \"separating_channel\": \"%s\", \"separating_rms_bar\": %.5f, \"separating_measured\": %s, ",
                   rep.amb_with, rep.sep_channel >= 0 ? meas_ch_name(rep.sep_channel) : "", rep.sep_rms_pa / 1e5,
                   rep.sep_measured ? "true" : "false");
        printf("\"seconds\": %.3f, \"simulations\": %ld,\n \"ranking\": [", rep.seconds, rep.evals);
        for (int i = 0; i < rep.n; i++) {
            const diag_rank *r = &rep.r[i];
            char ps[512], spec[300];
            params_text(&r->fx, ps, sizeof ps, 1);
            ab_effect_format(&r->fx, spec, sizeof spec);
            printf("%s\n  {\"effect\": \"%s\", \"circuit\": \"%s\", \"params\": {%s}, \"rmse_bar_before\": %.6f, "
                   "\"rmse_bar_after\": %.6f, \"delta_bic\": %.2f, \"significant\": %s, \"phase\": \"%s\", \"spec\": \"%s\"}",
                   i ? "," : "", r->fx.def->name, circ_name(r->fx.circuit), ps, r->rmse_before_pa / 1e5, r->rmse_after_pa / 1e5,
                   r->dbic, r->significant ? "true" : "false", diag_phase_name(r->phase), spec);
        }
        printf("\n ]}\n");
    } else {
        int nch = 0;
        for (int k = 0; k < MEAS_NCH; k++) nch += g_meas.ch[k].present;
        printf("diagnose: %s (%s mode) against %s: %d channels, %zu samples, t0 = %.4f s\n", P->par.name, ab_mode_name(P->mode),
               g_meas.source, nch, P->n_total, rep.base.t0_s);
        printf("base model RMSE %.4f bar; noise estimate %.4f bar; %d candidates, %ld simulations in %.2f s\n\n", rm0 / 1e5,
               P->noise_all_pa / 1e5, rep.n, rep.evals, rep.seconds);
        printf("%-4s %-16s %-7s %-28s %10s %10s %9s %-9s %s\n", "rank", "effect", "circuit", "fitted", "RMSE_bar", "after_bar",
               "dBIC", "phase", "");
        for (int i = 0; i < rep.n; i++) {
            const diag_rank *r = &rep.r[i];
            char ps[256];
            params_text(&r->fx, ps, sizeof ps, 0);
            printf("%-4d %-16s %-7s %-28s %10.4f %10.4f %9.1f %-9s %s\n", i + 1, r->fx.def->name, circ_name(r->fx.circuit), ps,
                   r->rmse_before_pa / 1e5, r->rmse_after_pa / 1e5, r->dbic, diag_phase_name(r->phase),
                   r->significant ? "significant" : "");
        }
        printf("\n");
        if (rep.adequate) {
            printf("The model is adequate: its RMSE is %.4f bar against a noise estimate of %.4f bar, and no effect lowers "
                   "BIC by more than %.0f and the RMSE by more than %.0f %%. Nothing to add.\n",
                   rm0 / 1e5, P->noise_all_pa / 1e5, -DIAG_SIGNIFICANT_DBIC, 100 * (1 - DIAG_SIGNIFICANT_RMSE));
        } else {
            const diag_rank *r = &rep.r[0];
            char ps[256], spec[300];
            params_text(&r->fx, ps, sizeof ps, 0);
            ab_effect_format(&r->fx, spec, sizeof spec);
            double removed = 100 * (1 - r->after.rss_pa2 / rep.base.rss_pa2);
            printf("Missing effect: %s on the %s circuit%s, %s. It removes %.0f %% of the squared error (RMSE %.4f -> %.4f "
                   "bar), most of it in the %s phase (RMSE there %.4f -> %.4f bar).\n",
                   r->fx.def->name, circ_name(r->fx.circuit), r->fx.circuit == AB_CIRCUIT_BOTH ? "s" : "", ps, removed,
                   r->rmse_before_pa / 1e5, r->rmse_after_pa / 1e5, diag_phase_words(r->phase),
                   rep.base.n_ph[r->phase] ? sqrt(rep.base.rss_ph[r->phase] / (double)rep.base.n_ph[r->phase]) / 1e5 : 0,
                   r->after.n_ph[r->phase] ? sqrt(r->after.rss_ph[r->phase] / (double)r->after.n_ph[r->phase]) / 1e5 : 0);
            if (rep.ambiguous) {
                const diag_rank *q = &rep.r[rep.amb_with];
                char qs[256];
                params_text(&q->fx, qs, sizeof qs, 0);
                printf("Ambiguous: %s on the %s circuit (%s) explains it about as well (RMSE %.4f bar); this measurement "
                       "cannot tell the two apart.\n", q->fx.def->name, circ_name(q->fx.circuit), qs, q->rmse_after_pa / 1e5);
                if (rep.hint) printf("  %s.\n", rep.hint);
                if (rep.sep_channel >= 0)
                    printf("  The two fitted models differ most on %s (RMS %.4f bar)%s.\n", meas_ch_name(rep.sep_channel),
                           rep.sep_rms_pa / 1e5, rep.sep_measured ? ", which is measured: the difference is near the noise"
                                                                  : ": measure it to decide");
            }
            printf("Add it:\n  airbrake compare --vehicle %s%s%s --measured %s --effect %s\n", o.m.vehicle,
                   P->mode != AB_MODE_DEFAULT ? " --mode " : "", P->mode != AB_MODE_DEFAULT ? ab_mode_name(P->mode) : "",
                   o.measured, spec);
        }
    }
    diag_release(P);
    meas_free(&g_meas);
    return 0;
}

int airbrake_cmd_fit(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (strcmp(argv[i], "--targets") == 0) return ab_calib_cmd(argc, argv);   /* calib.h */
    diag_opts o;
    if (parse(&o, argc, argv, "fit", "  --param SEC.KEY       a vehicle parameter to fit (airbrake params), repeatable\n")) return 2;
    if (!o.nparams) { fprintf(stderr, "airbrake fit: --param SEC.KEY is required (e.g. fbv.orifice_area)\n"); return 2; }
    diag_target tg[16];
    memset(tg, 0, sizeof tg);
    for (int i = 0; i < o.nparams; i++) {
        const ab_param_def *d = ab_param_find_dotted(o.params[i]);
        if (!d) { fprintf(stderr, "airbrake fit: --param '%s': unknown parameter (see airbrake params)\n", o.params[i]); return 2; }
        double v = ab_param_get(&o.m.par, d);
        /* a decade either side of the vehicle's value, inside the documented range */
        double lo = v > 0 ? fmax(d->min, v / 10) : d->min, hi = v > 0 ? fmin(d->max, v * 10) : d->max;
        tg[i] = (diag_target){.vp = d, .lo = lo, .hi = hi, .logscale = lo > 0 && hi / lo >= 20};
    }
    if (setup(&o, "fit")) return 2;
    diag_problem *P = &g_prob;
    char err[1024];
    diag_result r0, r1;
    if (diag_eval(P, &P->par, o.m.fx, o.m.nfx, &r0, NULL, err, sizeof err)) { fprintf(stderr, "airbrake fit: %s\n", err); return 2; }
    ab_params par = P->par;
    if (isatty(2)) fprintf(stderr, "airbrake fit: fitting %d parameter(s)...", o.nparams);
    long e0 = P->evals;
    if (diag_fit(P, &par, o.m.fx, o.m.nfx, tg, o.nparams, &r1, err, sizeof err)) { fprintf(stderr, "airbrake fit: %s\n", err); return 2; }
    if (isatty(2)) fprintf(stderr, "\r%-60s\r", "");
    if (o.m.json) printf("{\"vehicle\": \"%s\", \"rmse_bar_before\": %.6f, \"rmse_bar_after\": %.6f, \"simulations\": %ld, \"params\": {",
                         P->par.name, diag_rmse_pa(&r0) / 1e5, diag_rmse_pa(&r1) / 1e5, P->evals - e0);
    else printf("fit: %s against %s, %ld simulations; RMSE %.4f -> %.4f bar\n", P->par.name, g_meas.source, P->evals - e0,
                diag_rmse_pa(&r0) / 1e5, diag_rmse_pa(&r1) / 1e5);
    for (int i = 0; i < o.nparams; i++) {
        const ab_param_def *d = tg[i].vp;
        if (!d) continue;
        double v0 = ab_param_get(&P->par, d), v1 = ab_param_get(&par, d);
        int at_bound = fabs(v1 - tg[i].lo) <= 1e-6 * fabs(tg[i].lo) + 1e-300 || fabs(v1 - tg[i].hi) <= 1e-6 * fabs(tg[i].hi);
        if (o.m.json) printf("%s\"%s.%s\": {\"before\": %.6g, \"after\": %.6g, \"unit\": \"%s\", \"at_bound\": %s}", i ? ", " : "",
                             d->section, d->key, v0, v1, ab_dim_si(d->dim), at_bound ? "true" : "false");
        else printf("  %s.%s: %.6g -> %.6g %s (searched %.4g .. %.4g)%s\n", d->section, d->key, v0, v1, ab_dim_si(d->dim),
                    tg[i].lo, tg[i].hi, at_bound ? "  AT THE BOUND: the optimum may lie outside" : "");
    }
    if (o.m.json) printf("}}\n");
    else {
        printf("use: --set");
        for (int i = 0; i < o.nparams; i++)
            if (tg[i].vp) printf(" %s.%s=%.6g", tg[i].vp->section, tg[i].vp->key, ab_param_get(&par, tg[i].vp));
        printf("\n");
    }
    diag_release(P);
    meas_free(&g_meas);
    return 0;
}

int airbrake_cmd_synth(int argc, char **argv)
{
    diag_opts o;
    if (parse(&o, argc, argv, "synth",
              "  --out FILE            CSV to write ('-' = stdout) [required]\n"
              "  --rate HZ             DAQ sample rate [2000]\n"
              "  --noise P             sensor noise, rms (units allowed) [0.01bar]\n"
              "  --quant P             quantisation step [0.005bar]\n"
              "  --pretrigger S        recording starts S before the pedal [0.05 .. 0.25 s from the seed]\n"
              "  --seed N              [1]\n"
              "  --channels LIST       channels to write, e.g. front,rear [all six]\n"
              "The effects (--effect) and the pre-trigger time go to stderr, not into the file.\n"))
        return 2;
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
