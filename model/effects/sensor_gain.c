/* sensor_gain — a pressure sensor whose span is off: r = gain * p (gauge).
 * Transducers hold their span to ~0.25-1 % (accuracy class); a wrong
 * calibration or a sensor of another range than configured gives more
 * (a 16 bar sensor scaled as 10 bar reads 0.625 of the truth).  Range
 * 0.5 .. 2.  It changes what is measured, not the physics. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"gain", AB_DIM_NONE, 1.03, 0.5, 2.0, "span error of the sensor: reading / true gauge pressure, - (0.5 .. 2: "
     "class 0.25-1 % up to a sensor of another range)", 1},
};

static void measure(const ab_effect_inst *e, const ab_model *m, int ch, double t_s, const double *y, double *dydt,
                    double *value)
{
    (void)m, (void)ch, (void)t_s, (void)y, (void)dydt;   /* a reading, not the physics: no state */
    *value *= e->p[0];
}

const ab_effect_def ab_effect_sensor_gain = {
    .name = "sensor_gain",
    .summary = "sensor span error: r = gain * p (gauge)",
    .params = params,
    .n_params = 1,
    .test_spec = "sensor_gain:circuit=rear,channels=chambers,gain=1.05",
    .measure = measure,
};
