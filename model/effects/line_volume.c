/* line_volume — more air volume in the delivery line than the model has:
 * inexact pipe lengths (the thesis's first reason for its prototype error,
 * section 5.1.2.2), a reservoir of hoses, fittings, a quick-release valve.
 * The volume is lumped with the chambers of the circuit (per chamber
 * V_line / n), so it fills at the chamber's pressure: it slows the whole
 * rise, and P_22 (= the chamber, no restriction) rises with it — which tells
 * it apart from pipe_friction.  12x1.5 tube: 0.064 L per metre. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"volume", AB_DIM_VOLUME, 0.5e-3, 0.0, 3e-3, "extra delivery-line volume of the circuit, m3", 1},
};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    (void)err;
    (void)errlen;
    if (e->circuit & AB_CIRCUIT_FRONT) par->line_volume_front_m3 += e->p[0];
    if (e->circuit & AB_CIRCUIT_REAR) par->line_volume_rear_m3 += e->p[0];
    return 0;
}

const ab_effect_def ab_effect_line_volume = {
    .name = "line_volume",
    .summary = "extra line volume lumped with the chambers: V = V_0 + A_b x + V_line / n",
    .params = params,
    .n_params = 1,
    .test_spec = "line_volume:circuit=rear,volume=0.5L",
    .setup = setup,
};
