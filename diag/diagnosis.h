/* diagnosis.h — the diag layer's manual: the model against measurements.
 *
 * The layer sits beside rt/: it uses the model (model/), the DBC and CAN logs
 * (dbc/, can/) and the built-in DBC and map (rt/), and knows nothing of the
 * command line; `airbrake compare | diagnose | fit | synth` (tools/cmd_diag.c)
 * are its users.  Nothing here runs on the 1 kHz path: it reads files,
 * allocates and fits.  Its parts, in the order a diagnosis uses them:
 *
 *   measure.h  a measurement: a DAQ CSV (separators, decimal commas, units in
 *              the header, time in s or ms) or a CAN log with the DBC and map,
 *              as pressure channels with their own sample times (gauge, Pa);
 *              errors name file:line and the column.
 *   diag.h     the model against it: time alignment (pedal onset, else the
 *              first rising channel), residuals and per-phase errors,
 *              bounded fits (NLopt), the forward selection of effects and
 *              base parameters by BIC, intervals, the verdict
 *              (adequate / explained / unexplained), and `synth`, data with
 *              hidden effects.
 *   report.h   the HTML report of compare/diagnose (gnuplot SVGs).
 *   calib.h    calibration against single measured numbers (response times,
 *              port timings, final pressures: vehicles/thesis_tests.csv),
 *              `airbrake fit --targets`.
 *
 * Libraries: airbrake_diag (measure, diag, report) and airbrake_calib.
 * Tests: tests/diag/ (test_measure, test_diagnose and its hidden-effect
 * matrix, test_effect_guide, test_diagnose_indep on the independent data
 * of tests/indep/); the cost: perf/perf_diagnose.c.
 */
#ifndef AIRBRAKE_DIAG_DIAGNOSIS_H
#define AIRBRAKE_DIAG_DIAGNOSIS_H

#include "calib.h"
#include "diag.h"
#include "measure.h"
#include "report.h"

#endif
