/* report.h — the HTML report of `airbrake compare --report`: per channel,
 * measured against the model (and the model with effects), the residual
 * over time with the model's phases shaded; tables of the figures.  Plots
 * are SVG drawn by gnuplot (Debian gnuplot-nox), embedded in one
 * self-contained HTML file. */
#ifndef AIRBRAKE_DIAG_REPORT_H
#define AIRBRAKE_DIAG_REPORT_H

#include "diag.h"

typedef struct report_side {
    const char *label;               /* "model", "model + effects" */
    double *yhat[MEAS_NCH];
    diag_metrics met[MEAS_NCH];
    diag_result res;
} report_side;

/* before is required; after may be NULL.  0, or -1 with a message (e.g.
 * gnuplot missing). */
int report_write(const char *path, const diag_problem *P, const char *title, const char *summary,
                 const report_side *before, const report_side *after, const diag_report *rep, char *err, size_t errlen);

#endif
