/* leak_tank — a leaking supply tank (drain valve not shut, corroded tank,
 * a fitting on the supply side): an orifice of effective area `area`
 * (C_d A) from the circuit's tank to atmosphere, the compressible law of
 * eqs. 2.10-2.16: dP_S/dt -= R T / V_S w_orifice(area, P_S, P_atm).  The
 * tank pressure falls during the application (both modes: in the thesis
 * mode the tanks otherwise sit at P_st), and with it the supply of the
 * valves.  1 mm2 at 8 bar drains ~2 g/s, ~0.1-0.2 bar in 2 s from a 20-40 L
 * tank; range 0 .. 5 mm2 (R13's leakage check, ~0.2-0.3 bar in 3 min, fails
 * at a few hundredths of a mm2: the range spans an audible to a gross
 * leak). */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"area", AB_DIM_AREA, 1e-6, 0.0, 5e-6, "effective leak area C_d*A of the circuit's supply tank, m2", 1},
};

static void tank(const ab_effect_inst *e, const ab_model *m, ab_circuit circuit, double p_tank, double *w_out_kg_s)
{
    (void)circuit;
    *w_out_kg_s += ab_orifice_flow(&m->gas, e->p[0], p_tank, m->p_zero, NULL);   /* atmosphere: p_zero */
}

const ab_effect_def ab_effect_leak_tank = {
    .name = "leak_tank",
    .summary = "leaking supply tank: dP_S/dt -= R T / V_S w_orifice(C_d A_leak, P_S, P_atm)",
    .params = params,
    .n_params = 1,
    .test_spec = "leak_tank:circuit=rear,area=1mm2",
    .tank = tank,
};
