/* report.c — HTML + gnuplot SVG report (see report.h). */
#include "report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *const ph_color[DIAG_PH_N] = {"#eeeeee", "#fff2cc", "#f8cecc", "#dae8fc", "#d5e8d4"};

static void html_escape(FILE *f, const char *s)
{
    for (; *s; s++) {
        if (*s == '<') fputs("&lt;", f);
        else if (*s == '>') fputs("&gt;", f);
        else if (*s == '&') fputs("&amp;", f);
        else fputc(*s, f);
    }
}

static int run_gnuplot(const char *script, char *err, size_t errlen);

/* One channel's SVG into svg_path. */
static int plot_channel(const diag_problem *P, int k, const report_side *b, const report_side *a, const char *svg_path,
                        char *err, size_t errlen)
{
    const meas_channel *c = &P->m->ch[k];
    char script[] = "/tmp/airbrake-plot-XXXXXX";
    int fd = mkstemp(script);
    if (fd < 0) { snprintf(err, errlen, "report: cannot create a temporary file"); return -1; }
    FILE *g = fdopen(fd, "w");
    if (!g) { close(fd); unlink(script); snprintf(err, errlen, "report: cannot write a temporary file"); return -1; }
    size_t step = c->n > 2500 ? (c->n + 2499) / 2500 : 1;
    fprintf(g, "$d << EOD\n");
    for (size_t i = 0; i < c->n; i += step) {
        fprintf(g, "%.6f %.5f %.5f %.5f", c->t_s[i], c->p_pa[i] / 1e5, b->yhat[k][i] / 1e5, (c->p_pa[i] - b->yhat[k][i]) / 1e5);
        if (a) fprintf(g, " %.5f %.5f", a->yhat[k][i] / 1e5, (c->p_pa[i] - a->yhat[k][i]) / 1e5);
        fprintf(g, "\n");
    }
    fprintf(g, "EOD\n");
    fprintf(g, "set terminal svg size 980,560 dynamic noenhanced font 'DejaVu Sans,12' background '#ffffff'\n");
    fprintf(g, "set output '%s'\n", svg_path);
    fprintf(g, "set multiplot layout 2,1 title '%s (%s)'\n", meas_ch_name(k), c->column);
    fprintf(g, "set grid; set key top left opaque box; set xrange [%.6f:%.6f]\n", c->t_s[0], c->t_s[c->n - 1]);
    fprintf(g, "set ylabel 'pressure, bar gauge'; set format x ''\n");
    fprintf(g, "set lmargin 10; set rmargin 3\n");
    fprintf(g, "plot $d using 1:3 with lines lw 2 lc rgb '#1f77b4' title '%s'", b->label);
    if (a) fprintf(g, ", $d using 1:5 with lines lw 2 dt 2 lc rgb '#d62728' title '%s'", a->label);
    fprintf(g, ", $d using 1:2 with points pt 7 ps 0.25 lc rgb '#333333' title 'measured'\n");
    fprintf(g, "set key bottom right opaque box\n");
    /* phases shaded behind the residual */
    fprintf(g, "set format x '%%g'; set xlabel 'time, s'; set ylabel 'residual (measured - model), bar'\n");
    int obj = 1;
    for (int ph = 0; ph < DIAG_PH_N; ph++) {
        double t1 = ph == 0 ? c->t_s[0] : P->phase_t_s[k][ph];
        double t2 = ph + 1 < DIAG_PH_N ? P->phase_t_s[k][ph + 1] : c->t_s[c->n - 1];
        if (t1 < c->t_s[0]) t1 = c->t_s[0];
        if (t2 > c->t_s[c->n - 1]) t2 = c->t_s[c->n - 1];
        if (!(t2 > t1)) continue;
        fprintf(g, "set object %d rect from %.6f, graph 0 to %.6f, graph 1 fc rgb '%s' fs solid 1.0 noborder behind\n", obj++,
                t1, t2, ph_color[ph]);
        fprintf(g, "set label %d '%s' at %.6f, graph 0.94 font ',10'\n", obj, diag_phase_name(ph), t1 + 0.004);
    }
    fprintf(g, "plot $d using 1:4 with lines lw 1 lc rgb '#1f77b4' title '%s'", b->label);
    if (a) fprintf(g, ", $d using 1:6 with lines lw 1 lc rgb '#d62728' title '%s'", a->label);
    fprintf(g, ", 0 with lines lc rgb '#000000' notitle\nunset multiplot\n");
    fclose(g);
    int rc = run_gnuplot(script, err, errlen);
    unlink(script);
    return rc;
}

static int run_gnuplot(const char *script, char *err, size_t errlen)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "gnuplot '%s' 2>&1", script);
    FILE *p = popen(cmd, "r");
    char out[512] = "";
    size_t no = p ? fread(out, 1, sizeof out - 1, p) : 0;
    out[no] = '\0';
    int rc = p ? pclose(p) : -1;
    if (rc != 0) {
        snprintf(err, errlen, "report: gnuplot failed (install gnuplot-nox): %s", out[0] ? out : "not found");
        return -1;
    }
    return 0;
}

/* The error-fall chart: RMSE after each step of the selection against the
 * noise estimate and the floor (DIAG_FLOOR x noise). */
static int plot_error_fall(const diag_report *rep, const char *svg_path, char *err, size_t errlen)
{
    char script[] = "/tmp/airbrake-plot-XXXXXX";
    int fd = mkstemp(script);
    if (fd < 0) { snprintf(err, errlen, "report: cannot create a temporary file"); return -1; }
    FILE *g = fdopen(fd, "w");
    if (!g) { close(fd); unlink(script); snprintf(err, errlen, "report: cannot write a temporary file"); return -1; }
    fprintf(g, "$d << EOD\n0 %.6f \"base\"\n", diag_rmse_pa(&rep->base) / 1e5);
    for (int i = 0; i < rep->nsteps; i++) {
        char nm[128];
        diag_cand_name(&rep->steps[i].c, nm, sizeof nm);
        for (char *c = nm; *c; c++)
            if (*c == '"' || *c == '\'') *c = ' ';
        fprintf(g, "%d %.6f \"%s%s\"\n", i + 1, rep->steps[i].rmse_pa / 1e5,
                rep->steps[i].op == 2  ? "<> "
                : rep->steps[i].op > 0 ? "+ "
                                       : "- ",
                nm);
    }
    fprintf(g, "EOD\n");
    fprintf(g, "set terminal svg size 980,420 dynamic noenhanced font 'DejaVu Sans,12' background '#ffffff'\n");
    fprintf(g, "set output '%s'\n", svg_path);
    fprintf(g, "set title 'Error fall: RMSE after each step of the selection'\n");
    fprintf(g, "set grid; set key top right opaque box; set logscale y; set xrange [-0.5:%d.5]; set xtics 1\n", rep->nsteps);
    fprintf(g, "set xlabel 'step'; set ylabel 'RMSE, bar (log scale)'; set lmargin 10\n");
    fprintf(g, "plot $d using 1:2 with linespoints lw 2 pt 7 lc rgb '#1f77b4' title 'RMSE after each step', "
               "$d using 1:2:3 with labels offset 0,1.2 font ',10' notitle, "
               "%.6f with lines dt 2 lw 2 lc rgb '#2ca02c' title 'noise floor (%.1fx noise)', "
               "%.6f with lines dt 3 lc rgb '#555555' title 'noise estimate'\n",
            DIAG_FLOOR * rep->noise_pa / 1e5, DIAG_FLOOR, rep->noise_pa / 1e5);
    fclose(g);
    int rc = run_gnuplot(script, err, errlen);
    unlink(script);
    return rc;
}

static void embed(FILE *f, const char *path)
{
    FILE *s = fopen(path, "r");
    if (!s) return;
    char buf[8192];
    size_t n;
    int skip_head = 1;
    while ((n = fread(buf, 1, sizeof buf - 1, s)) > 0) {
        buf[n] = '\0';
        char *b = buf;
        if (skip_head) {   /* drop the XML prolog and DOCTYPE: inline SVG */
            char *svg = strstr(b, "<svg");
            if (svg) { b = svg; skip_head = 0; }
            else continue;
        }
        fputs(b, f);
    }
    fclose(s);
}

static void cell_num(FILE *f, double v, const char *fmt)
{
    if (isnan(v)) fputs("<td>—</td>", f);
    else { fputs("<td>", f); fprintf(f, fmt, v); fputs("</td>", f); }
}

static void metrics_rows(FILE *f, const diag_problem *P, const report_side *s)
{
    for (int k = 0; k < MEAS_NCH; k++) {
        if (!P->m->ch[k].present) continue;
        const diag_metrics *m = &s->met[k];
        fprintf(f, "<tr><td>%s</td><td>%s</td>", meas_ch_name(k), s->label);
        cell_num(f, m->rmse_pa / 1e5, "%.4f");
        cell_num(f, m->max_err_pa / 1e5, "%+.3f");
        cell_num(f, m->max_err_t_s, "%.3f");
        cell_num(f, m->fit_pct, "%.1f");
        cell_num(f, m->t75_meas_s, "%.3f");
        cell_num(f, m->t75_model_s, "%.3f");
        cell_num(f, m->t75_err_s * 1e3, "%+.1f");
        cell_num(f, m->settled_err_pa / 1e5, "%+.4f");
        fprintf(f, "<td>%s (Q = %.0f)</td></tr>\n", m->white ? "white: noise" : "structured", m->ljung_box_q);
    }
}

/* diagnose: verdict, the selection, the error fall, the fitted values. */
static int diag_sections(FILE *f, const diag_report *rep, const char *svg, char *err, size_t errlen)
{
    fprintf(f, "<h2 id='verdict'>Verdict: %s</h2>\n<p>adequate / explained only when the RMSE is within %.1fx the noise "
               "estimate (%.4f bar) and every channel's residual is white (Ljung-Box Q, 20 lags, below %.1f, or no autocorrelation "
               "above %.2f); the final RMSE is %.4f bar (%.2fx the noise), %.0f %% of the base model's squared error removed.",
            diag_verdict_name(rep->verdict), DIAG_FLOOR, rep->noise_pa / 1e5, DIAG_LB_CHI2_999, DIAG_R_WHITE,
            rep->rmse_final_pa / 1e5, rep->rmse_final_pa / rep->noise_pa, rep->removed_pct);
    if (rep->verdict == DIAG_UNEXPLAINED && rep->worst_channel >= 0)
        fprintf(f, " The rest is in the %s phase of %s: the model structure or its calibration is off there.",
                diag_phase_words(rep->worst_phase), meas_ch_name(rep->worst_channel));
    fprintf(f, "</p>\n<h2 id='error-fall'>The error falling</h2>\n");
    if (plot_error_fall(rep, svg, err, errlen)) return -1;
    fprintf(f, "<div class='errfall'>\n");
    embed(f, svg);
    fprintf(f, "</div>\n<table><tr><th>step</th><th>item</th><th>RMSE bar</th><th>x noise</th><th>BIC</th></tr>\n"
               "<tr><td>0</td><td>base model</td><td>%.4f</td><td>%.2f</td><td>—</td></tr>\n",
            diag_rmse_pa(&rep->base) / 1e5, diag_rmse_pa(&rep->base) / rep->noise_pa);
    for (int i = 0; i < rep->nsteps; i++) {
        char nm[128];
        diag_cand_name(&rep->steps[i].c, nm, sizeof nm);
        fprintf(f, "<tr><td>%d</td><td>%s ", i + 1, diag_step_op_name(rep->steps[i].op));
        html_escape(f, nm);
        if (rep->steps[i].op == 2) {
            diag_cand_name(&rep->steps[i].out, nm, sizeof nm);
            fprintf(f, " for ");
            html_escape(f, nm);
        }
        fprintf(f, "%s</td><td>%.4f</td><td>%.2f</td><td>%.1f</td></tr>\n", rep->steps[i].ambiguous ? " (ambiguous)" : "",
                rep->steps[i].rmse_pa / 1e5, rep->steps[i].rmse_pa / rep->noise_pa, rep->steps[i].bic);
    }
    fprintf(f, "</table>\n<h2 id='fitted'>Fitted values, 95 %% intervals</h2>\n<table><tr><th>item</th><th>parameter</th>"
               "<th>value (SI)</th><th>95 %% interval</th><th>search range</th><th>flag</th></tr>\n");
    const diag_set *S = &rep->final;
    for (int i = 0; i < S->ns; i++) {
        const diag_sel *sl = &S->s[i];
        char nm[128];
        diag_cand_name(&sl->c, nm, sizeof nm);
        for (int j = sl->tg0; j < sl->tg0 + sl->ntg; j++) {
            const diag_target *t = &S->tg[j];
            const diag_est *e = &rep->est[j];
            fprintf(f, "<tr><td>");
            html_escape(f, nm);
            fprintf(f, "</td><td>%s</td><td>%.5g</td>", t->vp ? t->vp->key : S->fx[t->fx_i].def->params[t->fx_p].name, e->value);
            if (isfinite(e->sigma)) fprintf(f, "<td>%.5g .. %.5g</td>", e->ci_lo, e->ci_hi);
            else fprintf(f, "<td>not identifiable</td>");
            fprintf(f, "<td>%.4g .. %.4g</td><td>%s</td></tr>\n", e->lo, e->hi, e->at_bound ? "AT THE BOUND: not an estimate" : "");
        }
    }
    if (!S->ns) fprintf(f, "<tr><td colspan='6'>nothing selected</td></tr>\n");
    fprintf(f, "</table>\n");
    return 0;
}

int report_write(const char *path, const diag_problem *P, const char *title, const char *summary,
                 const report_side *before, const report_side *after, const diag_report *rep, char *err, size_t errlen)
{
    FILE *f = fopen(path, "w");
    if (!f) { snprintf(err, errlen, "%s: cannot write", path); return -1; }
    fprintf(f, "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>");
    html_escape(f, title);
    fprintf(f, "</title>\n<style>body{font-family:'DejaVu Sans',sans-serif;max-width:1020px;margin:20px auto;color:#222}"
               "table{border-collapse:collapse;margin:8px 0 18px;font-size:13px}td,th{border:1px solid #bbb;padding:3px 7px;"
               "text-align:right}th{background:#f0f0f0}td:first-child,td:nth-child(2){text-align:left}"
               ".sum{background:#f7f7f7;border-left:4px solid #1f77b4;padding:8px 12px}svg{width:100%%;height:auto}"
               ".sw{display:inline-block;width:12px;height:12px;border:1px solid #999;margin:0 4px 0 10px}</style></head><body>\n<h1>");
    html_escape(f, title);
    fprintf(f, "</h1>\n<p class='sum'>");
    html_escape(f, summary);
    fprintf(f, "</p>\n");
    char svg0[] = "/tmp/airbrake-svg-XXXXXX";
    int fd0 = mkstemp(svg0);
    if (fd0 < 0) { fclose(f); snprintf(err, errlen, "report: cannot create a temporary file"); return -1; }
    close(fd0);
    if (rep && diag_sections(f, rep, svg0, err, errlen)) { unlink(svg0); fclose(f); return -1; }
    unlink(svg0);
    fprintf(f, "<h2>Per channel</h2>\n<table><tr><th>channel</th><th>model</th><th>RMSE bar</th><th>largest error bar</th>"
               "<th>at s</th><th>fit %%</th><th>t75 measured s</th><th>t75 model s</th><th>t75 error ms</th>"
               "<th>settled error bar</th><th>residual</th></tr>\n");
    metrics_rows(f, P, before);
    if (after) metrics_rows(f, P, after);
    fprintf(f, "</table>\n<p>fit %% = 100 (1 - ||y - y&#770;|| / ||y - mean(y)||); t75 = time from the start of actuation "
               "(t0 = %.4f s) to 75 %% of the cut-in pressure (R13); settled = mean of the last 10 %% of the record; "
               "residual white: Ljung-Box Q over 20 lags below the chi-square 99.9 %% point %.1f, or no autocorrelation at lags 1..20 "
               "above %.2f.</p>\n",
            before->res.t0_s, DIAG_LB_CHI2_999, DIAG_R_WHITE);
    fprintf(f, "<h2>Where the error is (phases of the base model)</h2>\n<table><tr><th>phase</th><th>samples</th>");
    const report_side *sides[2] = {before, after};
    for (int s = 0; s < 2 && sides[s]; s++) fprintf(f, "<th>RMSE bar, %s</th><th>share of squared error, %s</th>", sides[s]->label, sides[s]->label);
    fprintf(f, "</tr>\n");
    for (int ph = 0; ph < DIAG_PH_N; ph++) {
        fprintf(f, "<tr><td><span class='sw' style='background:%s'></span>%s</td><td>%zu</td>", ph_color[ph],
                diag_phase_words(ph), before->res.n_ph[ph]);
        for (int s = 0; s < 2 && sides[s]; s++) {
            const diag_result *r = &sides[s]->res;
            cell_num(f, r->n_ph[ph] ? sqrt(r->rss_ph[ph] / (double)r->n_ph[ph]) / 1e5 : NAN, "%.4f");
            cell_num(f, r->rss_pa2 > 0 ? 100.0 * r->rss_ph[ph] / r->rss_pa2 : NAN, "%.1f");
        }
        fprintf(f, "</tr>\n");
    }
    fprintf(f, "</table>\n<h2>Measured against the model</h2>\n");
    char svg[] = "/tmp/airbrake-svg-XXXXXX";
    int fd = mkstemp(svg);
    if (fd < 0) { fclose(f); snprintf(err, errlen, "report: cannot create a temporary file"); return -1; }
    close(fd);
    int rc = 0;
    for (int k = 0; k < MEAS_NCH && rc == 0; k++) {
        if (!P->m->ch[k].present) continue;
        rc = plot_channel(P, k, before, after, svg, err, errlen);
        if (rc == 0) { fprintf(f, "<div>\n"); embed(f, svg); fprintf(f, "</div>\n"); }
    }
    unlink(svg);
    fprintf(f, "<p>Plots: gnuplot; measured samples grey, the model blue%s. Phases shaded in the residual plots: ",
            after ? ", the model with effects red" : "");
    for (int ph = 0; ph < DIAG_PH_N; ph++)
        fprintf(f, "<span class='sw' style='background:%s'></span>%s", ph_color[ph], diag_phase_words(ph));
    fprintf(f, ".</p>\n</body></html>\n");
    if (fclose(f) != 0 && rc == 0) { snprintf(err, errlen, "%s: write error", path); rc = -1; }
    return rc;
}
