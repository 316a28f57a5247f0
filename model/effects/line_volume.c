/* line_volume — more air volume in a delivery line than the vehicle file
 * gives: inexact pipe lengths (the thesis's first reason for its prototype
 * error, section 5.1.2.2), hoses, fittings, a quick-release valve.  The
 * volume is spread along the circuit's delivery line like the line's own
 * (model.h), so the port and the chambers both fill more slowly, port still
 * ahead by the line's friction — unlike pipe_friction, which widens the gap
 * between them.  In the thesis mode (no lines) it is lumped with the
 * chambers (per chamber V_line / n).  12x1.5 tube: 0.064 L per metre. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"volume", AB_DIM_VOLUME, 0.5e-3, 0.0, 3e-3, "extra delivery-line volume of the circuit, m3", 1},
};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    (void)err;
    (void)errlen;
    if (e->circuit & AB_CIRCUIT_FRONT) par->front_line.extra_volume_m3 += e->p[0];
    if (e->circuit & AB_CIRCUIT_REAR) par->rear_line.extra_volume_m3 += e->p[0];
    return 0;
}

const ab_effect_def ab_effect_line_volume = {
    .name = "line_volume",
    .summary = "extra volume along the delivery line (thesis mode: lumped with the chambers, V_line / n)",
    .params = params,
    .n_params = 1,
    .test_spec = "line_volume:circuit=rear,volume=0.3L",   /* 0.5 L lowers the thesis prototype's P_st below its relay threshold */
    .setup = setup,
};
