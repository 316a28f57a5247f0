/* leak_control — a leak in the relay control line or the relay valve's
 * control chamber: an orifice of effective area `area` (C_d A) from the
 * control node to atmosphere, the compressible law of eqs. 2.10-2.16:
 *   w_control -= w_orifice(area, P_rv, P_atm).
 * The control pressure settles lower, so the relay delivers less (thesis
 * mode: it may stay below P_th_rv and keep the relay shut).  The control
 * line is an 8x1 tube (6 mm bore, 28 mm2): a cracked fitting or a worn
 * piston seal is ~0.02-0.3 mm2; range 0 .. 0.5 mm2 (a leak that R13's
 * 3-minute leakage check, ~0.2-0.3 bar drop, would already fail at the
 * low end).  Rear circuit only. */
#include <stdio.h>

#include "../effect.h"

static const ab_effect_param params[] = {
    {"area", AB_DIM_AREA, 0.1e-6, 0.0, 0.5e-6, "effective leak area C_d*A of the control line/chamber, m2", 1},
};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    (void)par;
    if (!(e->circuit & AB_CIRCUIT_REAR)) {
        snprintf(err, errlen, "the relay control line is in the rear circuit (use circuit=rear)");
        return -1;
    }
    return 0;
}

static void node(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c)
{
    if (c->node != AB_NODE_CONTROL) return;
    double w = ab_orifice_flow(&m->gas, e->p[0], c->p, m->p_zero, NULL);   /* atmosphere: p_zero */
    c->w_kg_s -= w;
    c->w_vent_kg_s += w;
}

const ab_effect_def ab_effect_leak_control = {
    .name = "leak_control",
    .summary = "leak of the relay control line to atmosphere: w_r -= w_orifice(C_d A_leak, P_rv, P_atm)",
    .params = params,
    .n_params = 1,
    .test_spec = "leak_control:circuit=rear,area=0.2mm2",
    .setup = setup,
    .node = node,
};
