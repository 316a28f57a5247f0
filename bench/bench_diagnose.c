/* bench_diagnose — wall time of `diagnose` on a 2 s, 2 kHz, six-channel
 * recording (synthesised, line_volume hidden on the front circuit) against
 * every candidate effect; median of 5 runs per vehicle.  Goal: < 2 s.
 * Figures, not a test. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_util.h"
#include "diag.h"
#include "vehicle.h"


static diag_problem P;
static diag_report rep;

int main(void)
{
    const char *veh[] = {"serial", "prototype"};
    char err[1024];
    for (int v = 0; v < 2; v++) {
        memset(&P, 0, sizeof P);
        if (ab_vehicle_load(veh[v], &P.par, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
        P.mode = AB_MODE_PHYSICAL;
        P.dt_s = 1e-3;
        P.t0_fixed_s = NAN;
        ab_pedal_standard(&P.par, P.mode, &P.pedal);
        ab_effect_inst fx;
        if (ab_effect_parse("line_volume:circuit=front,volume=0.5L", &fx, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
        diag_synth_opts so;
        diag_synth_defaults(&so);
        so.pretrigger_s = 0.0;   /* exactly 2 s of record */
        measurement m;
        if (diag_synth(&P.par, P.mode, &fx, 1, &P.pedal, &so, &m, err, sizeof err)) { fprintf(stderr, "%s\n", err); return 1; }
        P.m = &m;
        double t[5];
        for (int r = 0; r < 5; r++) {
            double t0 = bench_now_s();
            if (diag_prepare(&P, err, sizeof err) || diag_diagnose(&P, &rep, NULL, NULL, err, sizeof err)) {
                fprintf(stderr, "%s\n", err);
                return 1;
            }
            t[r] = bench_now_s() - t0;
            diag_release(&P);
        }
        qsort(t, 5, sizeof t[0], bench_cmp_double);
        printf("diagnose %-9s: %zu samples (6 channels x %zu), %d candidates, %ld simulations: median %.3f s (min %.3f, max %.3f); "
               "found %s; goal < 2 s\n", veh[v], meas_samples(&m), m.ch[0].n, rep.n, rep.evals, t[2], t[0], t[4],
               rep.n ? rep.r[0].c.fx.def ? rep.r[0].c.fx.def->name : rep.r[0].c.vp->key : "-");
        meas_free(&m);
    }
    return 0;
}
