/* relay_crack — the relay valve opens later than the model says: a stiffer
 * piston spring or seat friction needs more control pressure before the
 * supply seat lifts.  Physical mode: delivery = control - (crack + dP);
 * thesis mode: the switch threshold P_th_rv rises by dP.  Rear circuit only.
 * Relay valves crack at 0.1-0.5 bar (datasheets); worn ones later.  In the
 * thesis mode P_th_rv already sits just below P_st (7.802 vs 7.886 bar on the
 * prototype), so more than that margin keeps the relay shut for good. */
#include <stdio.h>

#include "../effect.h"

static const ab_effect_param params[] = {
    {"crack", AB_DIM_PRESSURE, 0.2e5, 0.0, 2e5, "added crack pressure of the relay valve, Pa", 1},
};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    if (!(e->circuit & AB_CIRCUIT_REAR)) {
        snprintf(err, errlen, "the relay valve is in the rear circuit (use circuit=rear)");
        return -1;
    }
    par->relay.crack_pa += e->p[0];
    par->relay.threshold_pa += e->p[0];
    return 0;
}

const ab_effect_def ab_effect_relay_crack = {
    .name = "relay_crack",
    .summary = "later relay opening: crack (physical) and P_th_rv (thesis) += dP",
    .params = params,
    .n_params = 1,
    .test_spec = "relay_crack:circuit=rear,crack=0.3bar",
    .setup = setup,
};
