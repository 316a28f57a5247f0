/* vehicle.h — vehicle parameter files.
 *
 * INI text (libinih), one section per component, keys as in params.c
 * (`airbrake params` lists them with units and ranges), values with units:
 *
 *   [vehicle]
 *   base = prototype            ; optional, first key: start from that vehicle
 *   name = my-truck
 *   [front_chamber]
 *   area = 0.0142 m2            ; or 142 cm2; a bare number is SI
 *
 * Without `base`, every key of the sections supply, front_chamber,
 * rear_chamber, fbv, relay, control_line, front_line, rear_line and pipes must be given (nothing
 * the user meant to write is silently defaulted); ambient, gas and solver
 * default to 1.0133e5 Pa, 298 K, R = 287 J/(kg K), gamma = 1.4, n = 1,
 * 0.25 ms.  Unknown sections or keys, duplicate keys, bad units and
 * out-of-range values are errors "file:line: section.key: what (valid: ...)".
 *
 * Built-in vehicles (compiled in from vehicles/NAME.ini): serial, prototype,
 * DP1 .. DP5.  The default vehicle is "serial".
 */
#ifndef AIRBRAKE_VEHICLE_H
#define AIRBRAKE_VEHICLE_H

#include <stddef.h>

#include "model.h"

#define AB_DEFAULT_VEHICLE "serial"

/* A built-in name, or a path to an INI file. 0, or -1 with a message. */
int ab_vehicle_load(const char *name_or_path, ab_params *p, char *err, size_t errlen);

/* Parses INI text; `source` names it in messages. */
int ab_vehicle_parse(const char *text, const char *source, ab_params *p, char *err, size_t errlen);

/* Built-in vehicles: count, and the i-th name (NULL past the end). */
int ab_vehicle_builtin_count(void);
const char *ab_vehicle_builtin_name(int i);

#endif
