/* leak — a leaking chamber or fitting: an orifice of effective area
 * `area` (C_d A) from the node to atmosphere, with the same compressible
 * law as the valves (eqs. 2.10-2.16).  The flow per chamber is
 *   w -= w_orifice(area, P, P_atm)
 * where P_atm is the state value of atmosphere in the mode's convention.
 * R13 leakage checks allow a pressure drop of about 0.2-0.3 bar in 3 min;
 * a visible, audible leak is ~0.1-1 mm2. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"area", AB_DIM_AREA, 0.2e-6, 0.0, 2e-6, "effective leak area C_d*A per chamber, m2", 1},
};

static void node(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c)
{
    if (c->node == AB_NODE_CONTROL) return;      /* chambers only */
    /* atmosphere is m->p_zero in the mode's convention */
    double w = ab_orifice_flow(&m->gas, e->p[0], c->p, m->p_zero, NULL);
    c->w_kg_s -= w;
    c->w_vent_kg_s += w;
}

const ab_effect_def ab_effect_leak = {
    .name = "leak",
    .summary = "leak to atmosphere: w -= w_orifice(C_d A_leak, P, P_atm) per chamber",
    .params = params,
    .n_params = 1,
    .test_spec = "leak:circuit=front,area=0.5mm2",
    .node = node,
};
