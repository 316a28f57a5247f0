/* perf_diagnose — wall time of `diagnose` (forward selection up to three
 * effects, joint refits, backward check, intervals) on a 2 s, 2 kHz,
 * six-channel recording synthesised with three hidden effects (line_volume
 * front 0.5 L, relay_crack rear 0.3 bar, leak front 0.3 mm2), candidates on
 * 1 and on 2 threads side by side; median of 5 runs per vehicle.
 * Goal: < 3 s on 2 threads.  Figures, not a test. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "perf_util.h"
#include "diag.h"
#include "vehicle.h"

static diag_problem P;
static diag_report rep;

int main(void)
{
    const char *veh[] = {"serial", "prototype"};
    const char *hidden[] = {"line_volume:circuit=front,volume=0.5L", "relay_crack:circuit=rear,crack=0.3bar",
                            "leak:circuit=front,area=0.3mm2"};
    char err[1024];
    for (int v = 0; v < 2; v++) {
        memset(&P, 0, sizeof P);
        if (ab_vehicle_load(veh[v], &P.par, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
        P.mode = AB_MODE_PHYSICAL;
        P.dt_s = 1e-3;
        P.t0_fixed_s = NAN;
        ab_pedal_standard(&P.par, P.mode, &P.pedal);
        ab_effect_inst fx[3];
        for (int i = 0; i < 3; i++)
            if (ab_effect_parse(hidden[i], &fx[i], err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
        diag_synth_opts so;
        diag_synth_defaults(&so);
        so.pretrigger_s = 0.0;   /* exactly 2 s of record */
        measurement m;
        if (diag_synth(&P.par, P.mode, fx, 3, &P.pedal, &so, &m, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
        P.m = &m;
        double med[3] = {0};
        for (int th = 1; th <= 2; th++) {
            double t[5];
            for (int r = 0; r < 5; r++) {
                diag_options o;
                diag_options_default(&o);
                o.threads = th;
                double t0 = bench_now_s();
                if (diag_prepare(&P, err, sizeof err) || diag_diagnose_opt(&P, &o, &rep, NULL, NULL, err, sizeof err)) {
                    fprintf(stderr, "%s\n", err);
                    return 1;
                }
                t[r] = bench_now_s() - t0;
                diag_release(&P);
            }
            qsort(t, 5, sizeof t[0], bench_cmp_double);
            med[th] = t[2];
            char sel[512] = "";
            size_t u = 0;
            for (int i = 0; i < rep.final.ns && u < sizeof sel; i++) {
                char nm[128];
                diag_cand_name(&rep.final.s[i].c, nm, sizeof nm);
                int w = snprintf(sel + u, sizeof sel - u, "%s%s", i ? " + " : "", nm);
                if (w > 0) u += (size_t)w;
            }
            printf("diagnose %-9s %d thread%s: %zu samples (6 x %zu), %d steps, %ld simulations: median %.3f s (min %.3f, max %.3f); "
                   "selected %s, verdict %s; goal < 3 s\n", veh[v], th, th > 1 ? "s" : " ", meas_samples(&m), m.ch[0].n,
                   rep.nsteps, rep.evals, t[2], t[0], t[4], sel, diag_verdict_name(rep.verdict));
        }
        printf("diagnose %-9s 2 threads / 1 thread: %.2f\n", veh[v], med[2] / med[1]);
        meas_free(&m);
    }
    return 0;
}
