/* outputs.h — the model's outputs in one table.
 *
 * One line per double of ab_output (model.h): its quantity name, which is the
 * field's name with its SI unit (what a map file binds, dbc/dbc_map.h, and
 * the rt node offers as an output quantity, rt/rt.h), the SI unit, and the
 * column `airbrake sim --out` writes (stem, the column's unit, the
 * conversion SI -> column as value * mul / div, the printf format). From it
 * come the rt node's output quantities (rt_output_quantities, RT_OUT_*), the
 * sim CSV header and rows, and the measurement channels' CSV stems
 * (diag/measure.h: the six pressures a DAQ records). Adding an output: its
 * field in ab_output and one line here. (flags, a bit set, is not a
 * quantity: the sim CSV writes it as its last model column.)
 *
 *   X(ID,          field,           SI unit, stem,        column unit, mul, div, format)
 */
#ifndef AIRBRAKE_MODEL_OUTPUTS_H
#define AIRBRAKE_MODEL_OUTPUTS_H

#include <stddef.h>
#include <string.h>

#include "model.h"

/* clang-format off */
#define AB_OUTPUTS(X)                                                                \
    X(T,            t_s,             "s",    "t",         "s",    1.0, 1.0, "%.6f")  \
    X(P_FRONT,      p_front_pa,      "Pa",   "P_f",       "bar",  1.0, 1e5, "%.6f")  \
    X(P_REAR,       p_rear_pa,       "Pa",   "P_r",       "bar",  1.0, 1e5, "%.6f")  \
    X(P_21,         p_21_pa,         "Pa",   "P_21",      "bar",  1.0, 1e5, "%.6f")  \
    X(P_22,         p_22_pa,         "Pa",   "P_22",      "bar",  1.0, 1e5, "%.6f")  \
    X(P_CONTROL,    p_control_pa,    "Pa",   "P_control", "bar",  1.0, 1e5, "%.6f")  \
    X(P_TANK_FRONT, p_tank_front_pa, "Pa",   "P_tank_f",  "bar",  1.0, 1e5, "%.6f")  \
    X(P_TANK_REAR,  p_tank_rear_pa,  "Pa",   "P_tank_r",  "bar",  1.0, 1e5, "%.6f")  \
    X(X_FRONT,      x_front_m,       "m",    "x_f",       "mm",   1e3, 1.0, "%.4f")  \
    X(X_REAR,       x_rear_m,        "m",    "x_r",       "mm",   1e3, 1.0, "%.4f")  \
    X(X_RELAY,      x_relay_m,       "m",    "x_rv",      "mm",   1e3, 1.0, "%.4f")  \
    X(W_FRONT,      w_front_kg_s,    "kg/s", "w_f",       "kg_s", 1.0, 1.0, "%.7g")  \
    X(W_REAR,       w_rear_kg_s,     "kg/s", "w_rv",      "kg_s", 1.0, 1.0, "%.7g")  \
    X(W_CONTROL,    w_control_kg_s,  "kg/s", "w_r",       "kg_s", 1.0, 1.0, "%.7g")  \
    X(M_AIR,        m_air_kg,        "kg",   "m_air",     "kg",   1.0, 1.0, "%.7g")  \
    X(M_EXHAUSTED,  m_exhausted_kg,  "kg",   "m_vented",  "kg",   1.0, 1.0, "%.7g")  \
    X(M_CHARGED,    m_charged_kg,    "kg",   "m_charged", "kg",   1.0, 1.0, "%.7g")

enum {
#define AB_OUT_ENUM_(id, ...) AB_OUT_##id,
    AB_OUTPUTS(AB_OUT_ENUM_)
#undef AB_OUT_ENUM_
    AB_OUT_COUNT
};
/* clang-format on */

typedef struct ab_output_info {
    const char *name;     /* quantity: "p_front_pa" */
    const char *unit;     /* SI: "Pa" */
    size_t offset;        /* of the double in ab_output */
    const char *stem;     /* sim CSV column stem: "P_f" */
    const char *csv_unit; /* the column's unit: "bar" (column name P_f_bar) */
    double mul, div;      /* column value = SI value * mul / div */
    const char *fmt;      /* printf format of the column */
} ab_output_info;

extern const ab_output_info ab_outputs[AB_OUT_COUNT];

/* The output k (AB_OUT_*) of o, SI.  No allocation (the 1 kHz path uses it). */
static inline double ab_output_value(const ab_output *o, int k)
{
    double v;
    memcpy(&v, (const char *)o + ab_outputs[k].offset, sizeof v);
    return v;
}

/* Index of the output whose quantity name or sim column stem is s, or -1. */
int ab_output_find(const char *s);

#endif
