/* cmd_model.c — airbrake sim | response | study | thesis | params | effects. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "dynamics.h"
#include "outputs.h"
#include "commands.h"
#include "params.h"
#include "response.h"
#include "thesis.h"
#include "vehicle.h"

/* Parses the model options in `which` and the command's own (`own`, may be
 * NULL), then loads the vehicle. 0; 1 --help printed; -1 error printed. */
static int parse_common(cli_model_opts *o, int argc, char **argv, const char *cmd, unsigned which, const char *out_help,
                        const cli_opt *own)
{
    cli_model_defaults(o);
    cli_opt model[CLI_MODEL_MAX + 1];
    cli_model_table(o, which, out_help, model);
    const cli_opt *tabs[] = {model, own, NULL};
    char usage[128];
    snprintf(usage, sizeof usage, "usage: airbrake %s [options]\n", cmd);
    int rc = cli_parse(cmd, usage, tabs, argc, argv, 1);
    if (rc)
        return rc;
    return cli_model_load(o, cmd);
}

/* parse_common's result as the exit status of a command that stops here */
#define PARSED(rc) ((rc) > 0 ? 0 : 2)

/* ---- sim ---- */

typedef struct csv_sink { FILE *f; const ab_pedal *pd; ab_dyn *dyn; double dt_s; } csv_sink;   /* dyn: --speed */

/* The profile of --pedal, or the mode's standard application. */
static int get_pedal(const cli_model_opts *o, ab_mode mode, ab_pedal *pd, const char *cmd)
{
    char err[512];
    if (!o->pedal) { ab_pedal_standard(&o->par, mode, pd); return 0; }
    if (ab_pedal_parse(o->pedal, &o->par, mode, pd, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: --pedal: %s\n", cmd, err);
        return -1;
    }
    return 0;
}

/* --speed: the vehicle layer stepped with the model's output (dynamics.h); columns after flags */
static const char sim_dyn_header[] = ",v_kmh,a_m_s2,s_m,N_front_kN,N_rear_kN,v_fl_kmh,v_fr_kmh,v_rl_kmh,v_rr_kmh,"
                                     "slip_fl,slip_fr,slip_rl,slip_rr";
static void sim_dyn_row(FILE *f, ab_dyn *d, const ab_output *o, double dt_s)
{
    ab_dyn_input in;
    ab_dyn_input_from(&in, o);
    if (o->t_s > 0.0) ab_dyn_step(d, &in, dt_s);
    const ab_dyn_output *y = &d->out;
    fprintf(f, ",%.4f,%.4f,%.4f,%.3f,%.3f", 3.6 * y->v_m_s, y->a_m_s2, y->s_m, y->n_front_n / 1e3, y->n_rear_n / 1e3);
    for (int w = 0; w < AB_N_WHEELS; w++) fprintf(f, ",%.4f", 3.6 * y->w[w].speed_m_s);
    for (int w = 0; w < AB_N_WHEELS; w++) fprintf(f, ",%.5f", y->w[w].slip);
}

static void csv_row(void *user, const ab_output *o)
{
    csv_sink *s = user;
    FILE *f = s->f;
    double pv = ab_pedal_at(s->pd, o->t_s);
    /* the columns of model/outputs.h, the pedal after t_s, flags last */
    for (int k = 0; k < AB_OUT_COUNT; k++) {
        if (k)
            fputc(',', f);
        fprintf(f, ab_outputs[k].fmt, ab_output_value(o, k) * ab_outputs[k].mul / ab_outputs[k].div);
        if (k == AB_OUT_T)
            fprintf(f, ",%.4f", s->pd->source == AB_PEDAL_FORCE ? pv : 100.0 * pv);
    }
    fprintf(f, ",%u", o->flags);
    if (s->dyn) sim_dyn_row(f, s->dyn, o, s->dt_s);
    fputc('\n', f);
}

int airbrake_cmd_sim(int argc, char **argv)
{
    cli_model_opts o;
    double kmh = NAN;
    const cli_opt own[] = {
        CLI_OPT_NUM("--speed", "KMH", 0, 250, &kmh, "initial speed; adds the vehicle layer's columns (dynamics.h)"),
        CLI_OPT_END,
    };
    int pr = parse_common(&o, argc, argv, "sim", CLI_M_MODEL | CLI_M_OUT, "trace CSV ('-' = stdout) [required]", own);
    if (pr)
        return PARSED(pr);
    static ab_dyn dyn;
    static ab_model m0;
    const int speed = !isnan(kmh);
    char derr[512] = "";
    ab_dyn_params dp;
    if (speed && (ab_dyn_load(o.vehicle, &dp, derr, sizeof derr) ||
                  ab_model_init(&m0, &o.par, o.mode, o.fx, o.nfx, derr, sizeof derr) ||
                  ab_dyn_init(&dyn, &dp, &o.par, &m0, kmh / 3.6, derr, sizeof derr))) {
        if (derr[0]) fprintf(stderr, "airbrake sim: --speed: %s\n", derr);
        return 2;
    }
    if (!o.out) { fprintf(stderr, "airbrake sim: --out FILE is required ('-' for stdout)\n"); return 2; }
    FILE *f = strcmp(o.out, "-") == 0 ? stdout : fopen(o.out, "w");
    if (!f) { fprintf(stderr, "airbrake sim: cannot write %s: %s\n", o.out, strerror(errno)); return 2; }
    char pspec[256];
    snprintf(pspec, sizeof pspec, "%s", o.pedal ? o.pedal : "standard");
    for (char *q = pspec; *q; q++)
        if (*q == ',') *q = ';';   /* keep the comment line free of the separator */
    fprintf(f, "# airbrake sim: vehicle %s; mode %s; dt %g s; pedal %s; pressures gauge%s\n", o.par.name,
            ab_mode_name(o.mode), o.dt_s, pspec,
            o.mode == AB_MODE_THESIS ? " (thesis convention: 0-based states)" : "");
    static ab_pedal pd;
    if (get_pedal(&o, o.mode, &pd, "sim")) { if (f != stdout) fclose(f); return 2; }
    for (int k = 0; k < AB_OUT_COUNT; k++) {
        fprintf(f, "%s%s_%s", k ? "," : "", ab_outputs[k].stem, ab_outputs[k].csv_unit);
        if (k == AB_OUT_T)
            fprintf(f, ",%s", pd.source == AB_PEDAL_FORCE ? "pedal_force_n" : "pedal_pct");
    }
    fprintf(f, ",flags%s\n", speed ? sim_dyn_header : "");
    csv_sink s = {.f = f, .pd = &pd, .dyn = speed ? &dyn : NULL, .dt_s = o.dt_s};
    ab_run_result r;
    char err[512];
    int rc = ab_run(&o.par, o.mode, o.fx, o.nfx, &pd, o.dt_s, o.duration_s, csv_row, &s, &r, err, sizeof err);
    if (f != stdout && fclose(f) != 0) { fprintf(stderr, "airbrake sim: writing %s: %s\n", o.out, strerror(errno)); return 2; }
    if (rc) { fprintf(stderr, "airbrake sim: %s\n", err); return 2; }
    if (f != stdout) fprintf(stderr, "airbrake sim: %lu steps to %s\n", r.steps + 1, o.out);
    return 0;
}

/* ---- response ---- */

static void print_circuit_json(const char *name, const ab_circuit_result *c, int last)
{
    printf("  \"%s\": {\"response_time_s\": ", name);
    if (isnan(c->response_s)) printf("null, \"response_time_rounded_s\": null");
    else printf("%.4f, \"response_time_rounded_s\": %.1f", c->response_s, c->response_rounded_s);
    printf(", \"pass\": %s, \"p_final_bar\": %.4f}%s\n", c->pass ? "true" : "false", c->p_final_pa / 1e5,
           last ? "" : ",");
}

static void print_effects(const cli_model_opts *o, FILE *f)
{
    for (int i = 0; i < o->nfx; i++) {
        char b[256];
        ab_effect_format(&o->fx[i], b, sizeof b);
        fprintf(f, "%s%s", i ? ", " : "", b);
    }
}

static int run_mode(const cli_model_opts *o, ab_mode mode, ab_run_result *r)
{
    static ab_pedal pd;
    char err[512];
    if (get_pedal(o, mode, &pd, "response")) return -1;
    if (ab_run(&o->par, mode, o->fx, o->nfx, &pd, o->dt_s, o->duration_s, NULL, NULL, r, err, sizeof err)) {
        fprintf(stderr, "airbrake response: %s\n", err);
        return -1;
    }
    return 0;
}

static void print_table(const cli_model_opts *o, ab_mode mode, const ab_run_result *r)
{
    printf("mode %s: %s; threshold 75 %% of cut-in = %.3f bar gauge\n", ab_mode_name(mode),
           o->pedal ? o->pedal
           : mode == AB_MODE_THESIS ? "pedal actuation from t = 0, FBV opens as a step at fbv.actuation_time"
                                    : "full travel in a 0.2 s ramp from t = 0 (R13)",
           r->threshold_pa / 1e5);
    printf("%-8s %12s %10s %10s %8s %14s\n", "circuit", "response_s", "rounded_s", "limit_s", "R13", "final_bar");
    const ab_circuit_result *c[2] = {&r->front, &r->rear};
    const char *nm[2] = {"front", "rear"};
    for (int i = 0; i < 2; i++) {
        if (isnan(c[i]->response_s))
            printf("%-8s %12s %10s %10.1f %8s %14.3f\n", nm[i], "never", "-", AB_R13_LIMIT_S, "FAIL",
                   c[i]->p_final_pa / 1e5);
        else
            printf("%-8s %12.4f %10.1f %10.1f %8s %14.3f\n", nm[i], c[i]->response_s, c[i]->response_rounded_s,
                   AB_R13_LIMIT_S, c[i]->pass ? "pass" : "FAIL", c[i]->p_final_pa / 1e5);
    }
}

int airbrake_cmd_response(int argc, char **argv)
{
    cli_model_opts o;
    int pr = parse_common(&o, argc, argv, "response", CLI_M_MODEL | CLI_M_MODE_BOTH | CLI_M_JSON, NULL, NULL);
    if (pr)
        return PARSED(pr);
    ab_mode modes[2] = {o.mode, AB_MODE_THESIS};
    int nmodes = o.both_modes ? 2 : 1;
    if (o.both_modes) modes[0] = AB_MODE_PHYSICAL;
    ab_run_result r[2];
    for (int k = 0; k < nmodes; k++)
        if (run_mode(&o, modes[k], &r[k])) return 2;
    if (o.json) {
        printf("{\n  \"vehicle\": \"%s\", \"dt_s\": %g,\n  \"effects\": \"", o.par.name, o.dt_s);
        print_effects(&o, stdout);
        printf("\",\n");
        for (int k = 0; k < nmodes; k++) {
            if (nmodes > 1) printf("  \"%s\": {\n", ab_mode_name(modes[k]));
            else printf("  \"mode\": \"%s\",\n", ab_mode_name(modes[k]));
            printf("  \"threshold_bar\": %.4f, \"limit_s\": %.1f,\n", r[k].threshold_pa / 1e5, AB_R13_LIMIT_S);
            print_circuit_json("front", &r[k].front, 0);
            print_circuit_json("rear", &r[k].rear, 0);
            printf("  \"pass\": %s\n", r[k].front.pass && r[k].rear.pass ? "true" : "false");
            if (nmodes > 1) printf("  }%s\n", k + 1 < nmodes ? "," : "");
        }
        printf("}\n");
        return 0;
    }
    printf("UNECE R13 response time: %s (%s)\n", o.par.name, o.par.description[0] ? o.par.description : "-");
    if (o.nfx) { printf("effects: "); print_effects(&o, stdout); printf("\n"); }
    for (int k = 0; k < nmodes; k++) {
        print_table(&o, modes[k], &r[k]);
        printf("overall (%s): %s\n", ab_mode_name(modes[k]), r[k].front.pass && r[k].rear.pass ? "pass" : "FAIL");
    }
    return 0;
}

/* ---- study ---- */

int airbrake_cmd_study(int argc, char **argv)
{
    cli_model_opts o;
    const char *dps = "DP1,DP2,DP3,DP4,DP5";
    const cli_opt own[] = {
        CLI_OPT_STR("--design-points", "A,B", &dps, "vehicles compared with --vehicle [DP1,DP2,DP3,DP4,DP5]"),
        CLI_OPT_END,
    };
    int pr = parse_common(&o, argc, argv, "study", CLI_M_MODEL | CLI_M_JSON, NULL, own);
    if (pr)
        return PARSED(pr);
    char list[512];
    snprintf(list, sizeof list, "%s", dps);
    char err[1024];
    /* check every design point before printing anything */
    {
        char chk[512];
        snprintf(chk, sizeof chk, "%s", dps);
        char *sv = NULL;
        int n = 0;
        for (char *dp = strtok_r(chk, ",", &sv); dp; dp = strtok_r(NULL, ",", &sv), n++) {
            ab_params q;
            if (ab_vehicle_load(dp, &q, err, sizeof err)) { fprintf(stderr, "airbrake study: --design-points: %s\n", err); return 2; }
        }
        if (n == 0) { fprintf(stderr, "airbrake study: --design-points is empty (e.g. DP1,DP2)\n"); return 2; }
    }
    ab_run_result base;
    static ab_pedal pd;
    if (get_pedal(&o, o.mode, &pd, "study")) return 2;
    if (ab_run(&o.par, o.mode, o.fx, o.nfx, &pd, o.dt_s, o.duration_s, NULL, NULL, &base, err, sizeof err)) {
        fprintf(stderr, "airbrake study: %s\n", err);
        return 2;
    }
    if (o.json) printf("{\"base\": \"%s\", \"points\": [\n", o.par.name);
    else {
        printf("Design study against %s (thesis Table 5.6 layout); improvement = time saved / base time\n", o.par.name);
        printf("%-12s %9s %9s %8s %9s %9s %8s\n", "design", "front_s", "improve", "R13", "rear_s", "improve", "R13");
        printf("%-12s %9.3f %9s %8s %9.3f %9s %8s\n", o.par.name, base.front.response_s, "-",
               base.front.pass ? "pass" : "FAIL", base.rear.response_s, "-", base.rear.pass ? "pass" : "FAIL");
    }
    char *save = NULL;
    int first = 1;
    for (char *dp = strtok_r(list, ",", &save); dp; dp = strtok_r(NULL, ",", &save)) {
        ab_params p;
        if (ab_vehicle_load(dp, &p, err, sizeof err)) { fprintf(stderr, "airbrake study: %s\n", err); return 2; }
        for (int i = 0; i < o.nsets; i++)
            if (ab_param_set(&p, o.sets[i], err, sizeof err)) { fprintf(stderr, "airbrake study: --set %s\n", err); return 2; }
        ab_run_result r;
        static ab_pedal pdp;
        if (get_pedal(&o, o.mode, &pdp, "study")) return 2;
        if (!o.pedal) ab_pedal_standard(&p, o.mode, &pdp);   /* the thesis's t_delay is per vehicle */
        if (ab_run(&p, o.mode, o.fx, o.nfx, &pdp, o.dt_s, o.duration_s, NULL, NULL, &r, err, sizeof err)) {
            fprintf(stderr, "airbrake study: %s: %s\n", dp, err);
            return 2;
        }
        double gf = 100.0 * (base.front.response_s - r.front.response_s) / base.front.response_s;
        double gr = 100.0 * (base.rear.response_s - r.rear.response_s) / base.rear.response_s;
        if (o.json)
            printf("%s  {\"design\": \"%s\", \"front\": {\"response_time_s\": %.4f, \"improvement_pct\": %.2f, \"pass\": %s},"
                   " \"rear\": {\"response_time_s\": %.4f, \"improvement_pct\": %.2f, \"pass\": %s}}",
                   first ? "" : ",\n", p.name, r.front.response_s, gf, r.front.pass ? "true" : "false",
                   r.rear.response_s, gr, r.rear.pass ? "true" : "false");
        else
            printf("%-12s %9.3f %8.1f%% %8s %9.3f %8.1f%% %8s\n", p.name, r.front.response_s, gf,
                   r.front.pass ? "pass" : "FAIL", r.rear.response_s, gr, r.rear.pass ? "pass" : "FAIL");
        first = 0;
    }
    if (o.json) printf("\n]}\n");
    return 0;
}

/* ---- thesis ---- */

int airbrake_cmd_thesis(int argc, char **argv)
{
    double dt = 1e-3;
    int mode = 0;
    const cli_opt opts[] = {
        CLI_OPT_NUM("--dt", "S", 1e-6, AB_MAX_DT_S, &dt, "fixed step [0.001]"),
        CLI_OPT_CHOICE("--mode", "thesis", &mode, "the thesis's numbers are of the thesis convention only [thesis]"),
        CLI_OPT_END,
    };
    const cli_opt *tabs[] = {opts, NULL};
    int pr = cli_parse("thesis", "usage: airbrake thesis [options]\n", tabs, argc, argv, 1);
    if (pr)
        return PARSED(pr);
    thesis_row rows[THESIS_MAX_ROWS];
    char err[512];
    int n = thesis_compute(dt, rows, THESIS_MAX_ROWS, err, sizeof err);
    if (n < 0) { fprintf(stderr, "airbrake thesis: %s\n", err); return 2; }
    printf("Thesis numbers (thesis-notes.md) beside this model, thesis convention, fixed step %g s\n", dt);
    printf("%-10s %-38s %10s %10s %10s %9s\n", "vehicle", "quantity", "thesis", "model", "diff", "measured");
    for (int i = 0; i < n; i++) {
        const thesis_row *r = &rows[i];
        char meas[16] = "-";
        if (!isnan(r->measured)) snprintf(meas, sizeof meas, "%.2f", r->measured);
        if (r->kind == TK_FLOW)
            printf("%-10s %-38s %10.6f %10.6f %+9.2f%% %9s\n", r->vehicle, r->what, r->thesis, r->model,
                   100.0 * (r->model - r->thesis) / r->thesis, meas);
        else
            printf("%-10s %-38s %9.2fs %9.4fs %+9.4fs %9s\n", r->vehicle, r->what, r->thesis, r->model,
                   r->model - r->thesis, meas);
    }
    printf("Response times: the thesis prints 0.01 s; \"reaches P_st\" and \"unchokes\" are read off its plots.\n");
    return 0;
}

/* ---- params / effects ---- */

int airbrake_cmd_params(int argc, char **argv)
{
    cli_model_opts o;
    int pr = parse_common(&o, argc, argv, "params", CLI_M_VEHICLE | CLI_M_SET, NULL, NULL);
    if (pr)
        return PARSED(pr);
    printf("# vehicle %s: %s\n", o.par.name, o.par.description);
    const char *sec = "";
    for (int i = 0; i < ab_n_params; i++) {
        const ab_param_def *d = &ab_param_table[i];
        if (strcmp(sec, d->section) != 0) { sec = d->section; printf("\n[%s]\n", sec); }
        printf("%-22s = %-12.6g %-10s ; %s (valid %g .. %g)\n", d->key, ab_param_get(&o.par, d), ab_dim_si(d->dim),
               d->doc, d->min, d->max);
    }
    const ab_curve *cv[2] = {&o.par.fbv.travel_curve, &o.par.fbv.force_curve};
    printf("\n[fbv_curve]                ; physical mode: pedal -> port-21 pressure (gauge)\n");
    for (int k = 0; k < 2; k++) {
        printf("%s = ", k ? "force" : "travel");
        for (int i = 0; i < cv[k]->n; i++) printf("%s%g", i ? ", " : "", k ? cv[k]->x[i] : 100 * cv[k]->x[i]);
        printf(" %s\n%s = ", k ? "N" : "%", k ? "force_pressure" : "pressure");
        for (int i = 0; i < cv[k]->n; i++) printf("%s%g", i ? ", " : "", cv[k]->y[i] / 1e5);
        printf(" bar\n");
    }
    if (o.par.n_effects) {
        printf("\n[effects]\n");
        for (int i = 0; i < o.par.n_effects; i++) {
            char b[256];
            ab_effect_format(&o.par.effects[i], b, sizeof b);
            printf("effect = %s\n", b);
        }
    }
    printf("\n# Boyle pressure P_st (eq. 2.26): %.6g Pa; pipe volume %.4g L\n", ab_params_boyle_pa(&o.par),
           1e3 * ab_params_pipe_volume_m3(&o.par));
    return 0;
}

int airbrake_cmd_effects(int argc, char **argv)
{
    const cli_opt none[] = {CLI_OPT_END};
    const cli_opt *tabs[] = {none, NULL};
    int pr = cli_parse("effects", "usage: airbrake effects   (the effects that --effect enables, their parameters)\n",
                       tabs, argc, argv, 1);
    if (pr)
        return PARSED(pr);
    printf("Effects (enable with --effect NAME[:circuit=front|rear|both,param=value,...]; measured-output effects\n"
           "also take channels=front|rear|p22|p21|control|tank_front|tank_rear|chambers|ports|tanks|all, joined by '+'):\n");
    for (int i = 0; i < ab_effect_count(); i++) {
        const ab_effect_def *d = ab_effect_at(i);
        printf("\n%s [%s] — %s\n", d->name, ab_effect_kind_name(ab_effect_kind_of(d)), d->summary);
        if (d->test_spec) printf("  test size: %s\n", d->test_spec);
        for (int k = 0; k < d->n_params; k++) {
            const ab_effect_param *q = &d->params[k];
            printf("  %-14s default %-10g range %g .. %g %s", q->name, q->def, q->min, q->max, ab_dim_si(q->dim));
            if (d->thesis_range) printf(" (thesis mode %g .. %g)", d->thesis_range[k][0], d->thesis_range[k][1]);
            printf("%s: %s\n",
                   q->fit == AB_FIT_BOTH     ? ""
                   : q->fit == AB_FIT_THESIS ? ", fitted in the thesis mode only"
                                             : ", not fitted",
                   q->doc);
        }
    }
    return 0;
}
