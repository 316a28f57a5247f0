/* measure.h — pressure measurements of a brake application, as recorded.
 *
 * Two sources:
 *
 *  1. CSV as data-acquisition systems export it.
 *       - lines starting with '#' and blank lines are skipped;
 *       - the first other line is the header; the separator is ';' if the
 *         header holds one, else ','.  With ';' a decimal comma is accepted
 *         ("0,25");
 *       - a time column named t, t_s, time, time_s, timestamp (seconds) or
 *         t_ms, time_ms (milliseconds), also "time [s]" / "t [ms]";
 *       - pressure channels named like `airbrake sim --out` writes them:
 *           P_f  P_r  P_21  P_22  P_tank_f  P_tank_r
 *         (also front, rear, p_front, p_rear, p_21, p_22, p_tank_front,
 *         p_tank_rear, the model's own output names), with the unit as a
 *         suffix (P_f_bar, P_f_kPa, P_f_Pa, P_f_psi, P_f_mbar, P_f_MPa) or in
 *         brackets ("P_f [kPa]"); no unit = bar.  Gauge, unless the unit says
 *         absolute (bara, psia, "bar(a)", "kPa abs"): then 1.01325 bar is
 *         subtracted.
 *       - a pedal column, if any: travel pedal_pct / pedal_travel_pct /
 *         "pedal [%]" (stored 0..1), force pedal_force_N / force_N (N), or a
 *         brake-light switch brake_switch / bls (0/1); diagnose aligns the
 *         model on its onset (diag.h);
 *       - numbers are decimal ([sign] digits [. digits] [e exponent]):
 *         "0x10", "inf", "1,5" with ',' as separator are errors;  Any other column is ignored, unless --channel names it
 *         (meas_map).  Any subset of channels; at least one.
 *       - errors name file:line, the column (1-based field number and its
 *         header) and what would be valid: wrong field count (truncated
 *         rows), empty / non-numeric / NaN / infinite cells of a used
 *         column, time not strictly increasing, unknown units, no time
 *         column, no usable channel, fewer than 2 rows.
 *
 *  2. A candump log (`candump -L`) with a DBC and a map (dbc/dbc_map.h):
 *     every output binding of p_front_pa ... p_tank_rear_pa gives a channel
 *     at the timestamps of its message (the first binding that has frames
 *     in the log wins).  Times start at 0 at the first frame.  The pedal:
 *     the first input binding of pedal_travel_pct (stored 0..1), else of
 *     pedal_force_n, that has frames in the log (diagnose aligns on it as
 *     on a CSV pedal column).
 *
 * Every channel has its own sample times (CAN messages arrive at their own
 * rates); CSV channels share theirs.  Pressures are gauge, Pa.
 * Reading allocates; meas_free releases.  Not for the 1 kHz path.
 */
#ifndef AIRBRAKE_DIAG_MEASURE_H
#define AIRBRAKE_DIAG_MEASURE_H

#include <stddef.h>

#include "model.h"

/* The measurable model outputs, in this order everywhere. */
enum { MEAS_FRONT, MEAS_REAR, MEAS_21, MEAS_22, MEAS_TANK_F, MEAS_TANK_R, MEAS_NCH };

#define MEAS_ATM_PA 101325.0   /* subtracted from absolute readings */

typedef struct meas_channel {
    int present;
    char column[64];       /* where it came from: CSV header or MESSAGE.SIGNAL */
    size_t n;
    double *t_s;           /* strictly increasing */
    double *p_pa;          /* gauge */
} meas_channel;

enum { MEAS_PEDAL_NONE, MEAS_PEDAL_TRAVEL, MEAS_PEDAL_FORCE, MEAS_PEDAL_SWITCH };

typedef struct measurement {
    char source[256];
    meas_channel ch[MEAS_NCH];
    meas_channel pedal;    /* pedal travel (0..1), force (N) or brake switch (0/1); p_pa holds the value */
    int pedal_kind;        /* MEAS_PEDAL_* */
    size_t rows;           /* data rows (CSV) or frames used (CAN) */
} measurement;

/* --channel front=COLUMN: explicit column per channel (NULL = by name). */
typedef struct meas_map {
    const char *column[MEAS_NCH];
} meas_map;

/* "P_f", "P_r", "P_21", "P_22", "P_tank_f", "P_tank_r" (CSV header stems). */
const char *meas_ch_name(int k);
/* "front", "rear", "21", "22", "tank_front", "tank_rear" (--channel keys). */
const char *meas_ch_key(int k);
/* The circuit whose valve feeds the channel: front for P_f, P_22, P_tank_f. */
ab_circuit meas_ch_circuit(int k);
/* The channel's value in a model output, Pa gauge. */
double meas_ch_value(const ab_output *o, int k);
/* Parses a --channel key (front, rear, 21, 22, tank_front, tank_rear, or a
 * stem such as P_f).  -1 if unknown. */
int meas_ch_parse(const char *key);
/* "front=COLUMN" into map.  0, or -1 with a message. */
int meas_map_add(meas_map *map, const char *spec, char *err, size_t errlen);

/* CSV from memory; src names the file in messages.  0, or -1 with a message
 * (m is then empty: nothing to free, though meas_free is harmless). */
int meas_read_csv_buf(const char *buf, size_t len, const char *src, const meas_map *map, measurement *m,
                      char *err, size_t errlen);
int meas_read_csv(const char *path, const meas_map *map, measurement *m, char *err, size_t errlen);
int meas_read_candump(const char *log_path, const char *dbc_path, const char *map_path, measurement *m, char *err,
                      size_t errlen);
/* By content: a file whose first non-blank character is '(' is a candump
 * log (read with dbc_path and map_path; NULL: the built-in dbc/airbrake.dbc
 * and .map), anything else CSV. */
int meas_read(const char *path, const meas_map *map, const char *dbc_path, const char *map_path, measurement *m,
              char *err, size_t errlen);
void meas_free(measurement *m);

/* Adds a channel from arrays (copied).  0, or -1 (out of memory). */
int meas_set_channel(measurement *m, int k, const char *column, const double *t_s, const double *p_pa, size_t n);

/* First and last sample time over all channels. */
double meas_t_first(const measurement *m);
double meas_t_last(const measurement *m);
size_t meas_samples(const measurement *m);   /* over all channels */

#endif
