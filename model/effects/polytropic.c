/* polytropic — fast filling is not isothermal: the air compressed into a
 * chamber heats up, so its pressure responds with the exponent n of
 * eqs. 2.17/2.18 (n = 1 isothermal, the thesis's assumption; n = 1.4
 * adiabatic).  Brake chambers filling in ~0.3 s are in between:
 * n = 1.2-1.3 is typical.  Acts on the chambers of the circuit (and the
 * relay control chamber for the rear).
 * Limits: there is no temperature state and no heat transfer back to T, so
 * the gas never cools during a hold, and P V / (R T) is no longer the air
 * mass (the air account of ab_output holds for n = 1 only).  Use it for the
 * fast transient it describes. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"n", AB_DIM_NONE, 1.2, 1.0, 1.4, "polytropic exponent of the circuit's nodes, -", 1},
};

static void node(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c)
{
    (void)m;
    c->polytropic_n = e->p[0];
}

const ab_effect_def ab_effect_polytropic = {
    .name = "polytropic",
    .summary = "heat of compression: dP/dt = n R T / V (w - P dV/dt / (R T)) with n in 1 .. 1.4",
    .params = params,
    .n_params = 1,
    .test_spec = "polytropic:circuit=front,n=1.25",
    .node = node,
};
