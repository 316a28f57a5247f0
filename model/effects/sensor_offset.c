/* sensor_offset — a pressure sensor whose zero is off: r = p + offset
 * (gauge).  Transducers hold their zero to ~0.1-0.5 % of full scale
 * (10 bar: 0.01-0.05 bar) when new; drift, a zero not taken at mounting or
 * a DAQ offset add more; an absolute sensor read as gauge is off by one
 * atmosphere.  Range -1.2 .. +1.2 bar covers that last mistake.  It changes
 * what is measured, not the physics. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"offset", AB_DIM_PRESSURE, 0.05e5, -1.2e5, 1.2e5, "zero error of the sensor, Pa (-1.2 .. 1.2 bar: drift up to "
     "an absolute sensor read as gauge)", 1},
};

static void measure(const ab_effect_inst *e, const ab_model *m, int ch, double t_s, const double *y, double *dydt,
                    double *value)
{
    (void)m, (void)ch, (void)t_s, (void)y, (void)dydt;   /* a reading, not the physics: no state */
    *value += e->p[0];
}

const ab_effect_def ab_effect_sensor_offset = {
    .name = "sensor_offset",
    .summary = "sensor zero error: r = p + offset (gauge)",
    .params = params,
    .n_params = 1,
    .test_spec = "sensor_offset:circuit=front,channels=chambers,offset=0.1bar",
    .measure = measure,
};
