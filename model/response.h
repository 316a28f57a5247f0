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

/* A pedal application: 0 until t_start_s, then a linear ramp over
 * t_ramp_s (0 = step) to `level` (0..1), held. */
typedef struct ab_pedal {
    double t_start_s, t_ramp_s, level;
} ab_pedal;

double ab_pedal_at(const ab_pedal *pd, double t_s);

/* The standard application of the thesis: actuation starts at t = 0 and
 * the FBV opens as a full step at fbv.actuation_time (thesis-notes). */
ab_pedal ab_pedal_standard(const ab_params *p);

/* First time a sampled signal reaches a level, interpolated linearly
 * between samples.  NAN until it does. */
typedef struct ab_crossing {
    double level, t_s, prev_t, prev_v;
    int have_prev;
} ab_crossing;

void ab_crossing_init(ab_crossing *c, double level);
void ab_crossing_feed(ab_crossing *c, double t_s, double v);

typedef struct ab_circuit_result {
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
