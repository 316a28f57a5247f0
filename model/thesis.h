/* thesis.h — the thesis's published numbers beside this model's.
 * Source: docs/thesis-notes.md "Numbers to reproduce" (thesis
 * sections 5.1.1.2, 5.1.2.2, Tables 5.2, 5.4, 5.6). */
#ifndef AIRBRAKE_MODEL_THESIS_H
#define AIRBRAKE_MODEL_THESIS_H

typedef enum thesis_kind {
    TK_RESPONSE,   /* response time, s (thesis rounds to 0.01 s) */
    TK_STOP,       /* push rod reaches its hard stop, s */
    TK_FLOW,       /* choked mass flow, kg/s */
    TK_SETTLE,     /* pressure reaches P_st, s (the thesis reads it off a plot) */
    TK_UNCHOKE,    /* flow leaves choking (P = 0.528 P_st), s */
} thesis_kind;

typedef struct thesis_row {
    const char *what;
    const char *vehicle;
    thesis_kind kind;
    double thesis;      /* the thesis's number */
    double measured;    /* the vehicle test's number, NAN if none */
    double model;       /* this model's, filled by thesis_compute */
} thesis_row;

#define THESIS_MAX_ROWS 40

/* Runs every vehicle in thesis mode at dt_s and fills rows; returns the
 * number of rows, or -1 with a message. */
int thesis_compute(double dt_s, thesis_row *rows, int max, char *err, unsigned long errlen);

#endif
