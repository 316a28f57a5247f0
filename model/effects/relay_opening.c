/* relay_opening — the control pressure at which the relay valve starts to
 * deliver, as an absolute value, below or above the vehicle's: the thesis
 * mode's opening threshold P_th_rv (the relay's supply orifice opens while
 * P_rv > P_th_rv), the physical mode's crack (delivery = control - crack).
 * Beside relay_crack (which adds to both, one way only), so that "your
 * relay opens at 0.5 bar, not 6.6" can be said in either mode.  Rear
 * circuit only.
 * Ranges: physical 0 .. 1 bar (relay.crack's range; relay valves respond at
 * 0.1-0.5 bar, worn or sticking ones later); thesis 0 .. 8 bar (the thesis
 * sets P_th_rv just below P_st: 7.802 bar on the prototype, Table 5.3, 6.586
 * bar on the serial vehicle, Table 5.1; ab_model_init refuses a threshold
 * at or above P_st, where the valve would never open). */
#include "../effect.h"
#include "../params.h"

#include <stdio.h>

static const ab_effect_param params[] = {
    {"pressure", AB_DIM_PRESSURE, 0.3e5, 0.0, 1e5, "control pressure at which the relay opens, gauge, Pa (physical "
     "0 .. 1 bar: the crack; thesis 0 .. 8 bar: P_th_rv, below P_st)", 1},
};

static const double thesis_range[][2] = {{0.0, 8e5}};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    if (!(e->circuit & AB_CIRCUIT_REAR)) {
        snprintf(err, errlen, "the relay valve is in the rear circuit (use circuit=rear)");
        return -1;
    }
    par->relay.threshold_pa = e->p[0];
    /* the crack is read in the physical mode only, where the range keeps
     * the pressure within relay.crack's; in the thesis mode it is unused
     * and held inside that range so the parameter check passes */
    const ab_param_def *crack = ab_param_find("relay", "crack");
    par->relay.crack_pa = crack && e->p[0] > crack->max ? crack->max : e->p[0];
    return 0;
}

const ab_effect_def ab_effect_relay_opening = {
    .name = "relay_opening",
    .summary = "relay opening pressure, absolute: P_th_rv (thesis) / crack (physical) = pressure",
    .params = params,
    .n_params = 1,
    .test_spec = "relay_opening:circuit=rear,pressure=0.3bar",
    .thesis_range = thesis_range,
    .setup = setup,
};
