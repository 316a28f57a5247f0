/* response.h — the standard brake application and its UNECE R13 analysis.
 *
 * R13 Annex 6: from the start of pedal actuation, the least favourable
 * chamber must reach 75 % of its asymptotic pressure within 0.6 s; the test
 * starts at the compressor cut-in pressure; times are rounded to the
 * nearest 0.1 s.  As the thesis does, the threshold is 75 % of the cut-in
 * pressure (0.75 * supply.pressure, gauge).
 */
#ifndef AIRBRAKE_RESPONSE_H
#define AIRBRAKE_RESPONSE_H

#include "model.h"

#define AB_R13_LIMIT_S 0.6
#define AB_R13_FRACTION 0.75
#define AB_R13_ACTUATION_S 0.2      /* R13 Annex 6: actuation time of the test */
#define AB_PEDAL_MAX 4096

/* A pedal profile: piecewise linear through (t_s[i], v[i]), held beyond
 * its ends; equal times make a step (the later value holds from then on).
 * v is travel 0..1, or force in N when source == AB_PEDAL_FORCE. */
typedef struct ab_pedal {
    int n;
    ab_pedal_source source;
    double t_actuation_s;      /* start of pedal actuation: response times count from here */
    double t_s[AB_PEDAL_MAX], v[AB_PEDAL_MAX];
} ab_pedal;

double ab_pedal_at(const ab_pedal *pd, double t_s);
/* The model input at time t. */
ab_input ab_pedal_input(const ab_pedal *pd, double t_s);

/* The standard application of a mode:
 *   thesis:   actuation starts at t = 0; the FBV opens as a full step at
 *             fbv.actuation_time (thesis-notes);
 *   physical: full travel in a linear ramp over 0.2 s from t = 0 (R13). */
void ab_pedal_standard(const ab_params *p, ab_mode mode, ab_pedal *pd);

/* Parses a profile (levels in % travel, or N with the unit N):
 *   step[:at=S,level=L]                       (defaults at=0, level=100%)
 *   ramp[:at=S,time=S,level=L,hold=S,release=S]   rise over time (0.2 s),
 *                                              then, if hold is given, hold
 *                                              and release over `release`
 *   repeat:n=N[,on=S,off=S,time=S,level=L]    N applications: ramp up over
 *                                              time, held for on, ramp down
 *                                              over time, released for off
 *   csv:FILE                                  header 't_s,pedal_pct' or
 *                                              't_s,force_n'; '#' comments
 * Returns 0, or -1 with a message naming the bad part. */
int ab_pedal_parse(const char *spec, const ab_params *p, ab_mode mode, ab_pedal *pd, char *err, size_t errlen);

/* Time of the first application (first rise above zero); 0 if none.
 * ab_pedal_parse sets t_actuation_s to it; the thesis's standard
 * application sets 0 (its FBV opens t_delay after actuation starts). */
double ab_pedal_onset(const ab_pedal *pd);

/* First time a sampled signal reaches a level, interpolated linearly
 * between samples.  NAN until it does. */
typedef struct ab_crossing {
    double level, t_s, prev_t, prev_v;
    int have_prev;
} ab_crossing;

void ab_crossing_init(ab_crossing *c, double level);
void ab_crossing_feed(ab_crossing *c, double t_s, double v);

typedef struct ab_circuit_result {
    double onset_s;            /* start of pedal actuation the times count from */
    double response_s;         /* to 75 % of cut-in; NAN if never reached */
    double response_rounded_s; /* R13 rounding to 0.1 s */
    int pass;                  /* rounded time <= 0.6 s */
    double stop_s;             /* push rod reaches its hard stop; NAN if never */
    double choked_w_kg_s;      /* flow per chamber while choked (largest seen) */
    double unchoke_s;          /* flow leaves choking; NAN if never */
    double settle_s;           /* pressure within 0.1 % of the Boyle pressure (thesis mode) */
    double p_final_pa;         /* gauge, at the end of the run */
} ab_circuit_result;

typedef struct ab_run_result {
    double threshold_pa;       /* 0.75 * cut-in, gauge */
    ab_circuit_result front, rear, control;   /* control: relay control chamber (stop = piston stop) */
    double t_end_s;
    unsigned long steps;
} ab_run_result;

typedef void (*ab_sample_fn)(void *user, const ab_output *o);

/* Runs the model from release with a pedal profile for duration_s at the
 * fixed step dt_s, calling on_sample (if given) at t = 0 and after every
 * step, and analyses the run.  0, or -1 with a message. */
int ab_run(const ab_params *p, ab_mode mode, const ab_effect_inst *fx, int nfx, const ab_pedal *pedal,
           double dt_s, double duration_s, ab_sample_fn on_sample, void *user, ab_run_result *r,
           char *err, size_t errlen);

double ab_round_tenth(double t_s);

#endif
