/* cmd_stop.c — airbrake stop: a straight-line stop with the vehicle layer
 * against UNECE R13 Annex 4 (stop.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "abs_ref.h"
#include "cli.h"
#include "commands.h"
#include "stop.h"

typedef struct trace { FILE *f; } trace;

/* --abs: the reference ABS client drives the modulators (stop.h stop_client_fn) */
static void abs_client(void *ctx, const ab_dyn_output *d, double dt_s, unsigned sol[AB_N_WHEELS])
{
    abs_ref_step(ctx, d, dt_s, sol);
}

static void trace_row(void *user, const ab_output *o, const ab_dyn_output *d)
{
    FILE *f = ((trace *)user)->f;
    fprintf(f, "%.4f,%.3f,%.3f,%.3f,%.4f,%.4f,%.2f,%.2f", d->t_s, 3.6 * d->v_m_s, d->a_m_s2, d->s_m, o->p_front_pa / 1e5,
            o->p_rear_pa / 1e5, d->n_front_n / 1e3, d->n_rear_n / 1e3);
    for (int w = 0; w < AB_N_WHEELS; w++)
        fprintf(f, ",%.3f,%.4f,%.1f,%.4f,%d", 3.6 * d->w[w].speed_m_s, d->w[w].slip, d->w[w].torque_nm,
                d->w[w].p_pa / 1e5, d->w[w].locked);
    fputc('\n', f);
}

int airbrake_cmd_stop(int argc, char **argv)
{
    cli_model_opts o;
    cli_model_defaults(&o);
    double kmh = NAN, mu = 0.0;
    const char *csv = NULL;
    int abs = 0, surface = -1, fail = -1;
    cli_opt model[CLI_MODEL_MAX + 1];
    cli_model_table(&o, CLI_M_VEHICLE | CLI_M_MODE | CLI_M_PEDAL | CLI_M_SET | CLI_M_EFFECT | CLI_M_DT, NULL, model);
    const cli_opt own[] = {
        CLI_OPT_NUM("--speed", "KMH", 1, 200, &kmh,
                    "initial speed [60; 40 with --fail-circuit: R13 Annex 4 2.2.4, N3]"),
        CLI_OPT_CHOICE("--surface", "dry|wet|snow|ice|split", &surface,
                       "the road; split: left dry, right snow [from the vehicle file]"),
        CLI_OPT_NUM("--mu", "PEAK", 0.01, 1.5, &mu,
                    "rescale the surface's tyre curve to this peak friction (e.g. 0.2)"),
        CLI_OPT_CHOICE("--fail-circuit", "front|rear", &fail, "that axle's brakes get no pressure (secondary braking)"),
        CLI_OPT_FLAG("--abs", &abs, "the reference ABS client (bench/abs_ref.h) drives the modulators"),
        CLI_OPT_STR("--csv", "FILE", &csv,
                    "trace: t, speed, deceleration, distance, per wheel speed, slip, torque, lock"),
        CLI_OPT_END,
    };
    const cli_opt *tabs[] = {model, own, NULL};
    int pr = cli_parse("stop", "usage: airbrake stop [options]\n", tabs, argc, argv, 1);
    if (pr)
        return pr > 0 ? 0 : 2;
    if (isnan(kmh))
        kmh = fail >= 0 ? 40.0 : 60.0; /* R13 Annex 4 2.1.1 / 2.2.4, category N3 */
    if (cli_model_load(&o, "stop")) return 2;
    char err[1024];
    stop_opts so = {
        .par = &o.par, .mode = o.mode, .fx = o.fx, .nfx = o.nfx, .v0_m_s = kmh / 3.6, .dt_s = o.dt_s, .t_max_s = 120.0};
    static abs_ref ecu;
    if (abs) {
        abs_ref_init(&ecu);
        so.client = abs_client;
        so.client_ctx = &ecu;
    }
    if (ab_dyn_load(o.vehicle, &so.dyn, err, sizeof err)) {
        fprintf(stderr, "airbrake stop: %s\n", err);
        return 2;
    }
    /* --surface's choices are the ab_surface values in their order, then split */
    _Static_assert(AB_SURF_DRY == 0 && AB_SURF_WET == 1 && AB_SURF_SNOW == 2 && AB_SURF_ICE == 3 && AB_N_SURFACES == 4,
                   "--surface choices follow ab_surface");
    if (surface == AB_N_SURFACES) {
        so.dyn.surface_left = AB_SURF_DRY;
        so.dyn.surface_right = AB_SURF_SNOW;
    } else if (surface >= 0)
        so.dyn.surface_left = so.dyn.surface_right = (ab_surface)surface;
    if (mu > 0.0)
        so.dyn.mu_peak = mu; /* else the vehicle file's [road] mu_peak, if any */
    if (fail >= 0)
        so.failed_axle = fail + 1; /* 1 front, 2 rear */
    static ab_pedal pd;
    if (o.pedal) {
        if (ab_pedal_parse(o.pedal, &o.par, o.mode, &pd, err, sizeof err)) { fprintf(stderr, "airbrake stop: --pedal: %s\n", err); return 2; }
        so.pedal = &pd;
    }
    trace tr = {NULL};
    if (csv) {
        tr.f = strcmp(csv, "-") == 0 ? stdout : fopen(csv, "w");
        if (!tr.f) { fprintf(stderr, "airbrake stop: cannot write %s\n", csv); return 2; }
        fprintf(tr.f, "t_s,v_kmh,a_m_s2,s_m,P_f_bar,P_r_bar,N_front_kN,N_rear_kN");
        static const char *const wn[AB_N_WHEELS] = {"fl", "fr", "rl", "rr"};
        for (int w = 0; w < AB_N_WHEELS; w++)
            fprintf(tr.f, ",v_%s_kmh,slip_%s,T_%s_Nm,P_%s_bar,locked_%s", wn[w], wn[w], wn[w], wn[w], wn[w]);
        fputc('\n', tr.f);
        so.on_sample = trace_row;
        so.user = &tr;
    }
    stop_result r;
    int rc = stop_run(&so, &r, err, sizeof err);
    if (tr.f && tr.f != stdout) fclose(tr.f);
    if (rc) { fprintf(stderr, "airbrake stop: %s\n", err); return 2; }
    int dry = so.dyn.surface_left == AB_SURF_DRY && so.dyn.surface_right == AB_SURF_DRY && so.dyn.mu_peak == 0.0;
    int secondary = so.failed_axle != 0;
    double lim_s = secondary ? stop_limit_secondary_m(kmh) : stop_limit_service_m(kmh);
    double lim_dm = secondary ? STOP_R13_SECONDARY_DM : STOP_R13_SERVICE_DM;
    FILE *f = csv && strcmp(csv, "-") == 0 ? stderr : stdout;
    fprintf(f, "Stop from %.0f km/h: %s, mode %s, road %s/%s", kmh, o.par.name, ab_mode_name(o.mode),
            ab_surface_name((ab_surface)(int)so.dyn.surface_left), ab_surface_name((ab_surface)(int)so.dyn.surface_right));
    if (so.dyn.mu_peak > 0)
        fprintf(f, " rescaled to peak mu %.3g", so.dyn.mu_peak);
    if (secondary) fprintf(f, ", %s circuit failed (zero pressure at its axle)", so.failed_axle == 1 ? "front" : "rear");
    fprintf(f, "%s\n", abs ? ", reference ABS client" : "");
    fprintf(f, "  %s braking, R13 Annex 4 %s (category N3, test speed %s km/h)\n", secondary ? "secondary" : "service",
            secondary ? "2.2" : "2.1", secondary ? "40" : "60");
    if (!r.stopped) fprintf(f, "  the vehicle did not stop within %.0f s\n", so.t_max_s);
    int ok_dm = r.mfdd_m_s2 >= lim_dm, ok_s = r.stopped && r.s_stop_m <= lim_s;
    const char *na = "n/a";
    fprintf(f, "  %-28s %10s %12s %6s\n", "", "value", "requirement", "R13");
    fprintf(f, "  %-28s %10.2f %9s%.1f %6s\n", "MFDD [m/s2]", r.mfdd_m_s2, ">= ", lim_dm, dry ? (ok_dm ? "pass" : "FAIL") : na);
    fprintf(f, "  %-28s %10.1f %9s%.1f %6s\n", "stopping distance [m]", r.s_stop_m, "<= ", lim_s, dry ? (ok_s ? "pass" : "FAIL") : na);
    fprintf(f, "  %-28s %10.2f\n", "stopping time [s]", r.t_stop_s);
    fprintf(f, "  %-28s %10.2f\n", "peak deceleration [m/s2]", r.a_peak_m_s2);
    fprintf(f, "  peak chamber pressure front %.2f bar, rear %.2f bar (gauge)\n", r.p_peak_pa[0] / 1e5, r.p_peak_pa[1] / 1e5);
    static const char *const wn[AB_N_WHEELS] = {"front left", "front right", "rear left", "rear right"};
    fprintf(f, "  %-12s %12s %10s %12s %10s   (slip, lock: above 10 km/h)\n", "wheel", "T_peak_kNm", "max_slip", "slip_after_1s", "locked_s");
    for (int w = 0; w < AB_N_WHEELS; w++)
        fprintf(f, "  %-12s %12.2f %10.3f %12.3f %10.2f\n", wn[w], r.torque_peak_nm[w] / 1e3, r.max_slip[w],
                r.max_slip_late[w], r.locked_s[w]);
    if (!dry) fprintf(f, "  (R13's figures apply on a dry road; printed for comparison)\n");
    return dry && !(ok_dm && ok_s) ? 1 : 0;
}
