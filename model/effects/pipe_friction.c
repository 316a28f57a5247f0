/* pipe_friction — pressure loss in the delivery line (the thesis's third
 * reason for its prototype error, section 5.1.2.2).  The line becomes a node
 * of its own between the valve and the chambers: the valve delivers into the
 * line (so P_22 / the relay delivery is the line's pressure), and the line
 * feeds the chambers through its friction, written as an equivalent orifice
 * of the same compressible law (eqs. 2.10-2.16):
 *   C_d A_eq = (pi d^2 / 4) / sqrt(K),   K = f L / d + minor losses
 * (Darcy: dp = K rho v^2 / 2).  Typical K: 10 m of 9 mm tube with f = 0.03
 * and a few fittings, K ~ 30-60.  One state: the line pressure. */
#include <math.h>

#include "../effect.h"

#define PI 3.14159265358979323846

static const ab_effect_param params[] = {
    {"k_loss", AB_DIM_NONE, 40.0, 1.0, 400.0, "loss coefficient K = f L / d + fittings, -", 1},
    {"diameter", AB_DIM_LENGTH, 9e-3, 3e-3, 20e-3, "inner diameter of the line, m", 0},
    {"volume", AB_DIM_VOLUME, 0.3e-3, 0.02e-3, 3e-3, "air volume of the line itself, m3", 0},
};

static int slot(const ab_effect_inst *e, int node) { return (e->circuit == AB_CIRCUIT_BOTH && node == AB_NODE_REAR) ? 1 : 0; }

/* the chambers of the front and rear nodes; the control line has its own volume */
static int acts(int node) { return node != AB_NODE_CONTROL; }

static void init(const ab_effect_inst *e, const ab_model *m, double *y)
{
    (void)e;
    y[0] = y[1] = m->p_zero;
}

static void port(const ab_effect_inst *e, const ab_model *m, int node, const double *y, double *p)
{
    (void)m;
    if (acts(node)) *p = y[slot(e, node)];
}

static void node(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c)
{
    if (!acts(c->node)) return;
    int k = slot(e, c->node);
    double cda = PI / 4 * e->p[1] * e->p[1] / sqrt(e->p[0]);
    double w = ab_orifice_flow(&m->gas, cda, c->y[k], c->p, NULL);     /* line -> all chambers */
    if (c->dydt) c->dydt[k] += m->gas.rt / e->p[2] * (c->w_valve_kg_s - w);
    c->w_kg_s = w / c->count;
}

static double mass(const ab_effect_inst *e, const ab_model *m, const double *y)
{
    double kg = 0;
    if (e->circuit & AB_CIRCUIT_FRONT) kg += y[0] * e->p[2] / m->gas.rt;
    if (e->circuit & AB_CIRCUIT_REAR) kg += y[e->circuit == AB_CIRCUIT_BOTH ? 1 : 0] * e->p[2] / m->gas.rt;
    return kg;
}

const ab_effect_def ab_effect_pipe_friction = {
    .name = "pipe_friction",
    .summary = "a line node between valve and chambers; friction as C_d A = (pi d^2/4)/sqrt(K)",
    .params = params,
    .n_params = 3,
    .test_spec = "pipe_friction:circuit=rear,k_loss=40",
    .n_states = 2,
    .init = init,
    .port = port,
    .node = node,
    .mass = mass,
};
