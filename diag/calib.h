/* calib.h — calibration against measured single numbers (targets): the
 * response times, port timings and final pressures of vehicle tests such as
 * the thesis's Test-1 and Test-2 (vehicles/thesis_tests.csv).
 *
 *   airbrake fit --targets FILE [--free [VEH:]SEC.KEY=MIN..MAX]... [--set [VEH:]SEC.KEY=VALUE]...
 *
 * Every vehicle named in FILE runs the test's application (full pedal travel
 * in a ramp of VEH:pedal.time, 0.2 s unless set or freed) in the physical
 * mode (or --mode thesis); each target's model value is computed as the
 * thesis defines it; free parameters (shared by all vehicles, or one
 * vehicle's with a VEH: prefix) are fitted together, inside their bounds,
 * by minimising sum ((model - measured) / tolerance)^2 (NLopt BOBYQA).  It
 * prints every target's residual and the fitted values with a 1-sigma
 * uncertainty from the Jacobian of the weighted residuals, (J^T J)^-1
 * scaled by the reduced chi-square. */
#ifndef AIRBRAKE_CALIB_H
#define AIRBRAKE_CALIB_H

#include <stddef.h>

#include "model.h"

#define AB_CALIB_MAX_TARGETS 64
#define AB_CALIB_MAX_VEHICLES 4
#define AB_CALIB_MAX_FREE 16

typedef enum ab_target_kind {
    AB_T_RESPONSE_FRONT, AB_T_RESPONSE_REAR, AB_T_RESPONSE_FRONT_ROUNDED, AB_T_RESPONSE_REAR_ROUNDED,
    AB_T_PORT22_T10, AB_T_PORT21_T10, AB_T_PORT22_T75, AB_T_PORT21_T75, AB_T_PORT22_FINAL, AB_T_PORT21_FINAL,
    AB_T_CUT_IN,
    AB_T_PEDAL_TIME, AB_T_PEDAL_DELAY,   /* not targets: the test's application (ramp time, start) */
    AB_T_COUNT
} ab_target_kind;

typedef struct ab_target {
    double value, resolution, tolerance;   /* SI (s, Pa gauge) */
    char vehicle[AB_NAME_LEN];
    char source[128];
    ab_target_kind kind;
    int check_only;                        /* the rounded duplicates: printed, not fitted */
    int condition;                         /* pedal_time / pedal_delay: sets the test's application */
    int line;
} ab_target;

const char *ab_target_name(ab_target_kind k);

/* Reads a targets CSV (header vehicle,target,value,unit,resolution,
 * tolerance,source; '#' comments; units s, ms, atm (1.0133e5 Pa), bar, Pa).
 * Returns the count, or -1 with "file:line: what (valid: ...)". */
int ab_targets_load(const char *path, ab_target *t, int max, char *err, size_t errlen);

/* The model values of one vehicle's targets: kinds [AB_T_COUNT], NAN where
 * never reached.  The application: full travel in a ramp of pedal_time_s
 * starting pedal_delay_s after t = 0, from which the times count. */
int ab_calib_eval(const ab_params *p, ab_mode mode, double pedal_delay_s, double pedal_time_s, double *value, char *err,
                  size_t errlen);

/* What `airbrake fit --targets` was given (its options: tools/cmd_diag.c). */
#define AB_CALIB_MAX_SETS 32
typedef struct ab_calib_opts {
    const char *targets;                  /* the targets CSV */
    const char *frees[AB_CALIB_MAX_FREE]; /* [VEH:]SEC.KEY=MIN..MAX */
    int nfree;
    const char *sets[AB_CALIB_MAX_SETS]; /* [VEH:]SEC.KEY=VALUE */
    int nset;
    ab_mode mode;
    int maxeval; /* simulations of the fit */
} ab_calib_opts;

/* airbrake fit --targets: loads, fits and prints; the exit status (0, or 2
 * with the error printed as "airbrake fit: ..."). */
int ab_calib_run(const ab_calib_opts *o);

#endif
