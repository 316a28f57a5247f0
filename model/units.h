/* units.h — the one table of units (model/units.c).
 *
 * Every unit a vehicle file, an effect parameter, a fault scenario
 * (model/vehicle.h, effect.h, rt/rt.h), a map file (dbc/dbc_map.h) or a
 * measurement header (diag/measure.h) may write, with its dimension and its
 * conversion to SI: si = value * scale + offset.  Defined constants:
 * bar 1e5 Pa, psi = lbf/in^2 = 0.45359237 kg * 9.80665 m/s^2 / (0.0254 m)^2
 * = 6894.757293168361 Pa (NIST SP 811, B.8), degC = K - 273.15.  Needs
 * nothing else of the model: the dbc layer links it alone (airbrake_units).
 */
#ifndef AIRBRAKE_MODEL_UNITS_H
#define AIRBRAKE_MODEL_UNITS_H

#include <stddef.h>

typedef enum ab_dim {
    AB_DIM_NONE,
    AB_DIM_PRESSURE,
    AB_DIM_VOLUME,
    AB_DIM_AREA,
    AB_DIM_LENGTH,
    AB_DIM_MASS,
    AB_DIM_FORCE,
    AB_DIM_DAMPING,
    AB_DIM_STIFFNESS,
    AB_DIM_TIME,
    AB_DIM_TEMPERATURE,
    AB_DIM_GAS_CONSTANT,
    AB_DIM_COUNT,
    AB_DIM_MASS_FLOW,
    AB_DIM_PERCENT,
    AB_DIM_SPEED,        /* m/s (the vehicle layer, map files) */
    AB_DIM_ACCELERATION, /* m/s2 */
    AB_DIM_RATIO,        /* "1": a plain ratio or code in a map file ("" or %) */
} ab_dim;

#define AB_PA_PER_PSI 6894.757293168361 /* 0.45359237 * 9.80665 / 0.0254^2 */

/* Parses "18 L", "7.427 bar", "15 mm2", "1.2e-3" (a bare number is SI) for
 * a dimension.  Returns 0, or -1 with a message listing the units accepted
 * for that dimension. */
int ab_parse_quantity(const char *text, ab_dim dim, double *si, char *err, size_t errlen);
const char *ab_dim_units(ab_dim dim); /* "Pa, kPa, MPa, bar, mbar, psi" */
const char *ab_dim_si(ab_dim dim);    /* "Pa" */

/* The unit NAME of DIM (nocase: compared ignoring case): 0 with its scale
 * and offset, or -1 if DIM has no such unit. */
int ab_unit_find(ab_dim dim, const char *name, int nocase, double *scale, double *offset);
/* The dimension whose SI unit is SI ("Pa": AB_DIM_PRESSURE), or -1. */
int ab_dim_of_si(const char *si);

#endif
