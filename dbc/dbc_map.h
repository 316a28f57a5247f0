/* dbc_map: bind DBC signals to named model quantities, without recompiling.
 *
 * The dbc layer does not know the physics: the caller passes the quantity
 * names it accepts with their SI unit, and this binder checks a text file
 * against them and against a parsed database.
 *
 * File format (INI-like, one binding per line):
 *
 *     # comment ('#' or ';' at the start of a line)
 *     [inputs]                      # quantities the model reads (CAN -> model)
 *     pedal_travel_pct = HIL_PedalCmd.PedalTravel
 *     pedal_travel_pct = EBC1.BrakePedalPosition   # same input again: a fallback,
 *                                                  # bindings keep file order
 *     [outputs]                     # quantities the model produces (model -> CAN)
 *     p_front_pa = HIL_Pressures1.ChamberPressFront
 *     p_front_pa = B.BrakePrimaryPressure          # one output may feed several signals
 *
 * Rules (each violation is an error naming file:line:column and what is valid):
 *   - a binding line must be inside [inputs] or [outputs];
 *   - the quantity must be one the caller listed for that direction;
 *   - MESSAGE.SIGNAL must exist in the database;
 *   - the signal's unit must convert to the quantity's SI unit (below);
 *   - one signal may be written by only one output quantity.
 *
 * Units (DBC unit string, exact spelling -> SI):
 *   pressure "Pa":  Pa 1, kPa 1e3, MPa 1e6, bar 1e5, mbar 1e2,
 *                   psi 6894.757293168361 (lbf/in^2 = 0.45359237 kg * 9.80665 m/s^2 / (0.0254 m)^2);
 *                   the table is model/units.h's
 *   length   "m":   m 1, cm 1e-2, mm 1e-3, um 1e-6
 *   ratio    "%":   % 1
 *   force    "N":   N 1, kN 1e3, daN 10
 *   time     "s":   s 1, ms 1e-3, us 1e-6
 *   speed    "m/s": m/s 1, km/h 1/3.6
 *   accel.   "m/s2": m/s2 1, m/s^2 1
 *   number   "1":   "" (no unit) 1, % 1e-2 (slip, modes, solenoid commands)
 * All conversions are linear without offset: si = dbc_value * si_per_unit.
 * (Pressures are gauge on both sides; the binder does not convert gauge/absolute.)
 */
#ifndef AIRBRAKE_DBC_DBC_MAP_H
#define AIRBRAKE_DBC_DBC_MAP_H

#include "dbc.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A quantity the caller accepts: name and SI unit ("Pa", "m", "%", "N", "s"). */
typedef struct dbc_quantity {
    const char *name;
    const char *si_unit;
} dbc_quantity;

typedef enum dbc_map_dir { DBC_MAP_INPUT = 0, DBC_MAP_OUTPUT = 1 } dbc_map_dir;

typedef struct dbc_binding {
    dbc_map_dir dir;
    size_t quantity;          /* index into the caller's inputs[] or outputs[] */
    const dbc_message *msg;   /* points into the database: keep it alive */
    const dbc_signal *sig;
    size_t signal_index;      /* index of sig in msg->signals */
    double si_per_unit;       /* si = dbc_value * si_per_unit */
    unsigned line;            /* where the binding is in the map file */
} dbc_binding;

typedef struct dbc_map {
    dbc_binding *bindings; /* in file order */
    size_t n_bindings;
} dbc_map;

/* Parse and check a map. Returns NULL and fills *err on the first error. The
 * quantity arrays and the database must outlive the map. */
dbc_map *dbc_map_parse_file(const char *path, const dbc_db *db, const dbc_quantity *inputs, size_t n_inputs,
                            const dbc_quantity *outputs, size_t n_outputs, dbc_error *err);
dbc_map *dbc_map_parse_string(const char *text, size_t len, const char *source_name, const dbc_db *db,
                              const dbc_quantity *inputs, size_t n_inputs, const dbc_quantity *outputs,
                              size_t n_outputs, dbc_error *err);
void dbc_map_free(dbc_map *map);

/* SI per DBC unit for `dbc_unit` measured as `si_unit`: 0 and a reason in
 * why[] when not convertible (why may be NULL). */
int dbc_unit_factor(const char *dbc_unit, const char *si_unit, double *si_per_unit, char *why, size_t why_len);

/* First binding of a quantity (by index) in a direction, or NULL. */
const dbc_binding *dbc_map_find(const dbc_map *map, dbc_map_dir dir, size_t quantity);

/* Conversions for one binding; no allocation (real-time safe). */
static inline double dbc_binding_to_si(const dbc_binding *b, double dbc_value) { return dbc_value * b->si_per_unit; }
static inline double dbc_binding_from_si(const dbc_binding *b, double si) { return si / b->si_per_unit; }

#ifdef __cplusplus
}
#endif
#endif
