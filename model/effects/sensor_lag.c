/* sensor_lag — a pressure sensor that reads late: a first-order lag of its
 * reading, tau dr/dt = p - r, per channel (one state per channel it reads,
 * started at the true reading).  Piezo-resistive transducers themselves
 * answer in < 1 ms; what lags is the measurement chain: a sensor on a long
 * thin sensing hose or a snubber/damping orifice (tens of ms), or a DAQ's
 * anti-alias filter (a 5-50 Hz low-pass is 3-30 ms).  Range 1 ms .. 0.2 s
 * (1 ms keeps the RK4 sub-step of 1 ms stable: h / tau < 2.78).  It changes
 * what is measured, not the physics: no air moves. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"tau", AB_DIM_TIME, 0.03, 1e-3, 0.2, "time constant of the sensor's first-order lag, s (1 ms .. 0.2 s: "
     "sensing hoses, snubbers, DAQ low-pass filters)", 1},
};

static void init(const ab_effect_inst *e, const ab_model *m, double *y)
{
    double ch[AB_CH_COUNT];
    ab_model_channels(m, ch);
    for (int c = 0; c < AB_CH_COUNT; c++) y[c] = ab_effect_on_channel(e, c) ? ch[c] : 0.0;
}

static void measure(const ab_effect_inst *e, const ab_model *m, int ch, double t_s, const double *y, double *dydt,
                    double *value)
{
    (void)m;
    (void)t_s;
    if (dydt) dydt[ch] += (*value - y[ch]) / e->p[0];
    *value = y[ch];
}

const ab_effect_def ab_effect_sensor_lag = {
    .name = "sensor_lag",
    .summary = "sensor reads through a first-order lag: tau dr/dt = p - r (per channel)",
    .params = params,
    .n_params = 1,
    .n_states = AB_CH_COUNT,
    .test_spec = "sensor_lag:circuit=both,tau=30ms",
    .init = init,
    .measure = measure,
};
