/* transport_delay — a long line delays the pressure front by L / c (speed
 * of sound ~340 m/s: ~30 ms for 10 m) and the valve's own actuation adds
 * more.  The circuit's valve sees the pedal command through a chain of
 * three first-order lags of tau/3 each (a smooth dead time of mean tau;
 * third-order Pade-like), so steps arrive late and slightly rounded.
 * States: 3 per circuit it acts on. */
#include "../effect.h"

#define STAGES 3

static const ab_effect_param params[] = {
    {"tau", AB_DIM_TIME, 0.03, 1e-3, 0.3, "mean delay of the circuit's valve command, s", 1},
};

static void command(const ab_effect_inst *e, const ab_model *m, ab_circuit circuit, const double *y, double *dydt,
                    double *value)
{
    (void)m;
    int k = (circuit == AB_CIRCUIT_REAR && e->circuit == AB_CIRCUIT_BOTH) ? STAGES : 0;
    double rate = STAGES / e->p[0];
    if (dydt) {
        dydt[k] += rate * (*value - y[k]);
        for (int i = 1; i < STAGES; i++) dydt[k + i] += rate * (y[k + i - 1] - y[k + i]);
    }
    *value = y[k + STAGES - 1];
}

const ab_effect_def ab_effect_transport_delay = {
    .name = "transport_delay",
    .summary = "valve command through 3 lags of tau/3: a smooth dead time tau",
    .params = params,
    .n_params = 1,
    .n_states = 2 * STAGES,
    .command = command,
};
