/* stop.h — a straight-line stop of the pneumatic model with the vehicle layer
 * (model/dynamics.h) and its UNECE R13 Annex 4 analysis (used by
 * `airbrake stop` and the tests). An ABS ECU is a client: a function that
 * sees the vehicle layer's output and sets the modulator solenoids
 * (bench/abs_ref.h is the reference one); the physics knows none.
 *
 * R13 Annex 4, 1.1.2: the stopping distance runs from the moment the driver
 * begins to actuate the control until the vehicle stops; the mean fully
 * developed deceleration is averaged over distance between vb = 0.8 v0 and
 * ve = 0.1 v0:  dm = (vb^2 - ve^2) / (25.92 (Se - Sb))  [km/h, m], i.e.
 * (vb^2 - ve^2) / (2 (Se - Sb)) in SI.
 * Requirements for category N3 (Annex 4, 2.1 and 2.2):
 *   service (Type-0, from 60 km/h):   s <= 0.15 v + v^2 / 130,    dm >= 5.0 m/s^2
 *   secondary (from 40 km/h, 2.2.4):  s <= 0.15 v + 2 v^2 / 115,  dm >= 2.2 m/s^2
 * (v in km/h, s in m).  They apply on a dry road.
 */
#ifndef AIRBRAKE_MODEL_STOP_H
#define AIRBRAKE_MODEL_STOP_H

#include <stddef.h>

#include "dynamics.h"
#include "response.h"

#define STOP_R13_SERVICE_DM 5.0
#define STOP_R13_SECONDARY_DM 2.2
#define STOP_JUDGE_MIN_M_S (10.0 / 3.6)   /* slip and lock are recorded above 10 km/h */

typedef void (*stop_sample_fn)(void *user, const ab_output *o, const ab_dyn_output *d);
/* Every step, before the vehicle layer's: the solenoid commands (AB_MOD_HOLD,
 * AB_MOD_EXHAUST per wheel) from the last output. */
typedef void (*stop_client_fn)(void *ctx, const ab_dyn_output *d, double dt_s, unsigned sol[AB_N_WHEELS]);

typedef struct stop_opts {
    const ab_params *par;
    ab_mode mode;
    const ab_effect_inst *fx;
    int nfx;
    ab_dyn_params dyn;        /* surfaces and mu_peak as wanted */
    const ab_pedal *pedal;    /* NULL: the mode's standard application (full travel) */
    double v0_m_s;
    int failed_axle;          /* 0, 1 front, 2 rear: zero pressure at that axle's brakes */
    stop_client_fn client;    /* non-NULL: it drives the modulators (an ABS ECU), with client_ctx */
    void *client_ctx;
    double dt_s;              /* 1e-3 */
    double t_max_s;           /* give up after this (no stop) */
    stop_sample_fn on_sample;
    void *user;
} stop_opts;

typedef struct stop_result {
    int stopped;
    double t_stop_s, s_stop_m;
    double mfdd_m_s2;          /* NAN if 0.1 v0 was not reached */
    double a_peak_m_s2;        /* largest deceleration */
    double max_slip[AB_N_WHEELS];       /* slip and lock: above STOP_JUDGE_MIN_M_S */
    double max_slip_late[AB_N_WHEELS];   /* after the first second of braking */
    int ever_locked[AB_N_WHEELS];
    double locked_s[AB_N_WHEELS];        /* time spent locked */
    int lock_events[AB_N_WHEELS];        /* times a wheel went from turning to locked */
    double torque_peak_nm[AB_N_WHEELS];
    double p_peak_pa[2];                 /* axle chamber pressures, gauge */
} stop_result;

int stop_run(const stop_opts *o, stop_result *r, char *err, size_t errlen);

double stop_limit_service_m(double v_kmh);    /* 0.15 v + v^2 / 130 */
double stop_limit_secondary_m(double v_kmh);  /* 0.15 v + 2 v^2 / 115 */

#endif
