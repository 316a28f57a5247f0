/* pipe_friction — more pressure loss in a delivery line than the vehicle
 * file gives (the thesis's third reason for its prototype error, section
 * 5.1.2.2): kinked or crushed tube, undersized fittings, a clogged filter.
 * It changes the circuit's delivery line (model.h: isothermal Darcy-
 * Weisbach pipe, friction factor from Re, minor losses K): the line's
 * minor losses grow by k_loss (dp = K rho v^2 / 2), and optionally its
 * inner diameter and its volume are set (the length follows from the
 * volume).  The valve then leads the chambers: P_22 (or the relay
 * delivery) rises ahead of the chamber pressure.  In the thesis mode, which
 * has no delivery lines, the circuit gets a pipe of its own: the vehicle's
 * line diameter (or `diameter`), its volume (`volume`; 0: the vehicle's
 * line), its own wall friction and k_loss; not the valve delivery chamber
 * nor the fittings' k_minor of the physical mode's line (the thesis's
 * orifices and chamber volumes hold those).  Its geometry and its wall are
 * then unknown, so diagnose fits them there too: the diameter (of each of
 * the line's `count` pipes), the volume, the roughness (a steel pipe's
 * friction factor hardly falls with Re, a smooth tube's does: model.h).
 * K, the diameter and the roughness all set the friction: their intervals
 * say how little the data separate them; the volume is the best determined.
 * Typical K: a 90-degree bend 0.3-1, a tee 1-2, a push-in fitting 1-3. */
#include <math.h>
#include <stdio.h>

#include "../effect.h"

#define PI 3.14159265358979323846

static const ab_effect_param params[] = {
    {"k_loss", AB_DIM_NONE, 40.0, 1.0, 400.0, "added minor-loss coefficient K of the line, -", AB_FIT_BOTH},
    {"diameter", AB_DIM_LENGTH, 0.0, 0.0, 20e-3, "inner diameter of the line (0: the vehicle's; else 2 .. 20 mm), m",
     AB_FIT_THESIS},
    {"volume", AB_DIM_VOLUME, 0.0, 0.0, 3e-3, "air volume of the line (0: the vehicle's; sets its length), m3",
     AB_FIT_THESIS},
    {"roughness", AB_DIM_LENGTH, 0.0, 0.0, 1e-3,
     "wall roughness of the line (0: the vehicle's; commercial steel 0.045 mm, drawn tube ~0.0015 mm, Moody), m",
     AB_FIT_THESIS},
};
/* diagnose searches (0 would be the vehicle's line) diameters of 3 .. 20 mm
 * (6x1 to 1" tubes) from 8 mm, volumes of 10 mL .. 3 L from 0.3 L (5 m of
 * 9 mm tube), and roughness from smooth to 0.1 mm (inside d / 30 of the
 * narrowest tube, ab_params_check) from commercial steel's 0.045 mm */
static const double fit_range[][3] = {{0.0, 0.0, 0.0}, {3e-3, 20e-3, 8e-3}, {1e-5, 3e-3, 3e-4}, {0.0, 1e-4, 4.5e-5}};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    static const int nodes[2] = {AB_NODE_FRONT, AB_NODE_REAR};
    static const ab_circuit cc[2] = {AB_CIRCUIT_FRONT, AB_CIRCUIT_REAR};
    if (e->p[1] != 0.0 && e->p[1] < 2e-3) {
        snprintf(err, errlen, "diameter = %g m: give 0 (the vehicle's) or 2 .. 20 mm", e->p[1]);
        return -1;
    }
    for (int i = 0; i < 2; i++) {
        if (!(e->circuit & cc[i])) continue;
        ab_line_params *l = ab_params_line_mut(par, nodes[i]);
        l->k_extra += e->p[0];
        if (e->p[1] > 0.0) l->diameter_m = e->p[1];
        if (e->p[3] > 0.0)
            l->roughness_m = e->p[3];
        if (e->p[2] > 0.0) {
            double len = e->p[2] / (PI / 4 * l->diameter_m * l->diameter_m * l->count);
            if (len < 0.1 || len > 50) {
                snprintf(err, errlen, "volume = %g m3 makes the line %g m long (valid: 0.1 .. 50 m at d = %g mm, %g pipes)",
                         e->p[2], len, l->diameter_m * 1e3, l->count);
                return -1;
            }
            l->length_m = len;
        }
    }
    return 0;
}

const ab_effect_def ab_effect_pipe_friction = {
    .name = "pipe_friction",
    .summary = "more loss in the delivery line: K += k_loss (optionally its diameter, volume and wall roughness)",
    .params = params,
    .n_params = 4,
    .fit_range = fit_range,
    .setup = setup,
    .test_spec = "pipe_friction:circuit=rear,k_loss=40",
};
