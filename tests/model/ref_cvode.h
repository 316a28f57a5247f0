/* ref_cvode.h — a high-accuracy reference solution of the same model
 * equations: SUNDIALS CVODE (variable order BDF, tight tolerances) with
 * root finding on the model's own event functions, so every seat, stop and
 * valve switch happens at its located instant. */
#ifndef AIRBRAKE_TESTS_REF_CVODE_H
#define AIRBRAKE_TESTS_REF_CVODE_H

#include "model.h"
#include "response.h"

/* Samples the standard application every sample_s up to duration_s into
 * out[0 .. n) (out[i] at t = i * sample_s).  Returns the number of samples,
 * or -1 with a message. */
int ref_cvode_run(const ab_params *p, ab_mode mode, const ab_effect_inst *fx, int nfx, const ab_pedal *pd, double sample_s,
                  double duration_s, ab_output *out, int max, char *err, size_t errlen);

#endif
