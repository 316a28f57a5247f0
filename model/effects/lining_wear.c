/* lining_wear — worn foundation-brake linings: the push rod travels further
 * before the linings engage, so the hard stop moves out by `extra_stroke`
 * and the chamber volume at the stop grows by A_b * extra_stroke (which the
 * Boyle balance, eq. 2.26, sees too).  The thesis names it as a cause of
 * its prototype error (section 5.1.2.2).  Typical wear adjustments leave
 * 0..15 mm of extra stroke before a slack adjuster takes it up. */
#include "../effect.h"

static const ab_effect_param params[] = {
    {"extra_stroke", AB_DIM_LENGTH, 0.003, 0.0, 0.03, "added push-rod travel to the hard stop, m", 1},
};

static int setup(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen)
{
    (void)err;
    (void)errlen;
    double dx = e->p[0];
    if (e->circuit & AB_CIRCUIT_FRONT) {
        par->front.stroke_max_m += dx;
        par->front.volume_max_m3 += par->front.area_m2 * dx;
    }
    if (e->circuit & AB_CIRCUIT_REAR) {
        par->rear.stroke_max_m += dx;
        par->rear.volume_max_m3 += par->rear.area_m2 * dx;
    }
    return 0;
}

const ab_effect_def ab_effect_lining_wear = {
    .name = "lining_wear",
    .summary = "worn linings: x_max += extra_stroke, V_max += A_b * extra_stroke",
    .params = params,
    .n_params = 1,
    .test_spec = "lining_wear:circuit=front,extra_stroke=6mm",
    .setup = setup,
};
