/* diag.h — the model against a measurement: residuals, where they are,
 * fitting, and which missing effect explains them.
 *
 * Time alignment.  The model starts from release at model time tau = 0 with
 * the pedal profile (physical mode: the R13 0.2 s ramp); measurement time
 * t = t0 + tau.  t0 is --t0 when given; otherwise it is found from the data
 * for every simulation: the earliest-rising pressure channel (the "anchor",
 * tank channels excluded) crosses `level` above its pre-trigger baseline at
 * t_anchor, the model crosses the same level on the same channel at
 * tau_anchor, and t0 = t_anchor - tau_anchor.  level = max(0.2 bar, 6 x the
 * channel's noise).  So a delay common to every measured channel is read as
 * a later trigger: without a pedal channel it cannot be told from one.  A
 * delay on one circuit is seen (the other circuit anchors).
 *
 * The model is stepped at dt (1 ms) and interpolated linearly to every
 * sample time of every channel; before t0 it is at rest.  Residual =
 * measured - model, pooled over all samples of all channels (Pa), so RMSE
 * is in pressure units and every sample counts once.
 *
 * Phases (per circuit, from the model's own flags and flows on the base
 * run — no effects — so before and after are cut the same way):
 *   dead      before the first flow into the circuit's chambers (incl. pre-trigger)
 *   filling   flow, push rod not yet at its hard stop (seated build-up + stroke)
 *   choked    at the hard stop, valve flow still choked
 *   approach  at the stop, unchoked, pressure still > 2 % (min 0.05 bar) from its end value
 *   settled   within that band to the end
 * P_21 and P_tank_r follow the rear circuit, P_22 and P_tank_f the front.
 *
 * Fitting: bounded derivative-free (NLopt).  One parameter: a 9-point grid
 * over [min, max] (logarithmic when min > 0 and max/min >= 20), then COBYLA
 * from the best point; several: BOBYQA from the start values.  Ranking: BIC
 * of the pooled Gaussian residual, N ln(RSS/N) + k ln N (k = parameters
 * fitted); an effect counts ("significant") when it lowers BIC by more than
 * 10 and the RMSE by more than 5 %.  No significant effect: the model is
 * adequate.  Two effects are "ambiguous" when the runner-up, fitted, leaves
 * an RMSE within 5 % of the best one's: both explain the data to about the
 * noise.
 */
#ifndef AIRBRAKE_DIAG_DIAG_H
#define AIRBRAKE_DIAG_DIAG_H

#include <stddef.h>
#include <stdint.h>

#include "effect.h"
#include "measure.h"
#include "params.h"
#include "response.h"

enum { DIAG_PH_DEAD, DIAG_PH_FILL, DIAG_PH_CHOKED, DIAG_PH_APPROACH, DIAG_PH_SETTLED, DIAG_PH_N };
const char *diag_phase_name(int ph);          /* "dead", "filling", ... */
const char *diag_phase_words(int ph);         /* "dead time before flow", ... */

#define DIAG_LEVEL_MIN_PA 0.2e5
#define DIAG_T0_SEARCH_S 3e-3        /* t0 refined by least squares within this of the anchor crossing */
#define DIAG_SIGNIFICANT_DBIC (-10.0)
#define DIAG_SIGNIFICANT_RMSE 0.95
#define DIAG_SIGNIFICANT_EXCESS 0.5 /* or this share of the squared error above the noise */
#define DIAG_AMBIGUOUS_RMSE 1.05
/* The selection runs at the problem's step (1 ms, the node's); the final
 * estimate -- the values, their intervals and the final residual -- at
 * this step or finer, so that a fitted value is the physics' and not the
 * 1 ms discretisation's (measured on the independent implementation's
 * data: a 30 ms sensor lag fitted 0.13 % short and a 20 ms skew 0.6 % short
 * at 1 ms, 0.01 % and 0.25-0.4 % at 0.25 ms; README). */
#define DIAG_FINE_DT_S 0.25e-3
/* ... and with the orifice law's linear band (solver.orifice_band, 1e-3 for
 * the 1 ms RK4 step) at this, closer to the exact law: a valve that feeds
 * a leak at hold works within 1e-3 of a pressure ratio of 1, where the
 * linear band passes less than the law (a physical-mode 0.04 mm2 leak
 * fitted 3 % small, outside its interval; inside at 1e-4). */
#define DIAG_FINE_ORIFICE_BAND 1e-4

typedef struct diag_problem {
    /* inputs (set before diag_prepare) */
    ab_params par;
    ab_mode mode;
    ab_pedal pedal;
    double dt_s;                     /* model step, 1e-3 */
    const measurement *m;
    double t0_fixed_s;               /* NAN: find from the data */
    /* derived by diag_prepare */
    double baseline_pa[MEAS_NCH];    /* pre-trigger level of each channel */
    double noise_pa[MEAS_NCH];       /* white-noise estimate (second differences, MAD) */
    double noise_all_pa;             /* pooled */
    int anchor;                      /* channel that anchors t0 */
    double level_pa, t_anchor_s;
    double t_first_s, t_last_s;
    size_t n_total;
    double base_t0_s;                /* t0 of the base run */
    double phase_t_s[MEAS_NCH][DIAG_PH_N];  /* per channel: start of each phase, measurement time */
    int t0_from_pedal;               /* t0 taken from the measured pedal / brake switch */
    double t_pedal_s;                /* measured pedal onset (NAN: no pedal channel) */
    uint8_t *phase[MEAS_NCH];        /* per sample */
    size_t cap;                      /* trace buffer (model steps) */
    double *tr[MEAS_NCH];
    uint32_t *flags;
    double *w[3];                    /* flows into front, rear, control (port 21) */
    double *x[2];
    ab_model *model;                 /* work space of one simulation */
    int model_ready;                 /* model initialised once (then re-initialised, keeping its tables) */
    int is_clone;                    /* diag_clone: shares the measurement and phases */
    size_t ntr;                      /* steps in the last run + 1 */
    long evals;                      /* simulations so far */
    double orifice_band;             /* > 0: replaces the parameters' solver.orifice_band (diag_clone_fine) */
} diag_problem;

typedef struct diag_result {
    int ok;                          /* 0: the model refused these parameters */
    double t0_s;
    double rss_pa2, rss_ch[MEAS_NCH], rss_ph[DIAG_PH_N];
    size_t n, n_ch[MEAS_NCH], n_ph[DIAG_PH_N];
    double rss_ch_ph[MEAS_NCH][DIAG_PH_N];
    size_t n_ch_ph[MEAS_NCH][DIAG_PH_N];
} diag_result;

/* Checks the measurement, finds baselines, noise, the anchor and the
 * phases.  0, or -1 with a message. */
int diag_prepare(diag_problem *P, char *err, size_t errlen);
void diag_release(diag_problem *P);
/* A second work space for another thread (same problem, own buffers).
 * 0, or -1 (out of memory).  Release with diag_release. */
int diag_clone(const diag_problem *P, diag_problem *Q);

/* One simulation against the measurement.  yhat[k] (if given and channel k
 * present) receives the model at every sample of channel k. */
int diag_eval(diag_problem *P, const ab_params *par, const ab_effect_inst *fx, int nfx, diag_result *r,
              double *const *yhat, char *err, size_t errlen);

/* The same problem (own buffers) stepped at DIAG_FINE_DT_S or finer (P's
 * step divided by a whole number; P's own step when it is that fine), the
 * orifice band at DIAG_FINE_ORIFICE_BAND: the final estimate's work
 * space.  0, or -1 (out of memory). */
int diag_clone_fine(const diag_problem *P, diag_problem *Q);

double diag_rmse_pa(const diag_result *r);

/* Per channel metrics of a model curve yhat against channel k. */
typedef struct diag_metrics {
    double rmse_pa, max_err_pa, max_err_t_s, fit_pct;
    double t75_meas_s, t75_model_s, t75_err_s;   /* from t0 to 75 % of cut-in; NAN if not reached */
    double settled_meas_pa, settled_model_pa, settled_err_pa;   /* mean over the last 10 % of the record */
    double ljung_box_q;              /* 20 lags */
    int white;                       /* Q < DIAG_LB_CHI2_999 or r_max < DIAG_R_WHITE */
    double r1;                       /* lag-1 autocorrelation */
    double r_max;                    /* largest |autocorrelation| at lags 1..20 */
} diag_metrics;
void diag_channel_metrics(const diag_problem *P, int k, const double *yhat, double t0_s, diag_metrics *out);
/* Autocorrelation of a sequence at lags 0..nlag (r[0] = 1). */
void diag_autocorr(const double *e, size_t n, int nlag, double *r);

/* What is fitted: an effect parameter or a vehicle parameter. */
typedef struct diag_target {
    const ab_param_def *vp;          /* vehicle parameter, or NULL */
    int fx_i, fx_p;                  /* effect instance and its parameter */
    double lo, hi;
    int logscale;
} diag_target;

/* Fits targets (values in par / fx are the start and receive the best).
 * best gets the best result.  0, or -1 with a message. */
int diag_fit(diag_problem *P, ab_params *par, ab_effect_inst *fx, int nfx, const diag_target *tg, int nt,
             diag_result *best, char *err, size_t errlen);

#define DIAG_MAX_CAND 96
#define DIAG_MAX_SEL 6               /* effects + recalibrated parameters in one model */
#define DIAG_MAX_TG 16               /* fitted quantities in one model */
#define DIAG_MAX_STEPS 12
#define DIAG_FLOOR 1.2               /* adequate / explained: RMSE <= 1.2 x noise ... */
#define DIAG_LB_CHI2_999 45.315      /* ... and every channel's residual white: Ljung-Box Q (20 lags) below
                                        chi-square 99.9 %, */
#define DIAG_R_WHITE 0.1             /* or every autocorrelation at lags 1..20 below 0.1 (a correlated part
                                        under ~10 % of the residual variance: detectable at 4000 samples,
                                        too small for any effect to be fitted to) */
#define DIAG_HAC_BLOCK_S                                                                                               \
    0.1                              /* blocks of the intervals' sandwich, s: about a filling phase, over
                                        which the residual of a misfit stays correlated */
#define DIAG_AT_BOUND_U 0.01         /* fitted within 1 % of the search range from a bound */

/* A candidate: an effect instance (its fit-flagged parameters are fitted)
 * or a base parameter of the vehicle (miscalibration; vp != NULL). */
typedef struct diag_cand {
    const ab_param_def *vp;
    double lo, hi;                   /* vp: the search range */
    double value;                    /* vp: fitted value (the vehicle's before fitting) */
    double vehicle_value;            /* vp: the vehicle file's value */
    ab_effect_inst fx;               /* effect: with its fitted values */
} diag_cand;

/* "line_volume on front" / "relay.threshold" / "sensor_lag on both (front+rear+p22+p21)" */
void diag_cand_name(const diag_cand *c, char *buf, size_t len);
/* The model's channel (AB_CH_*) of measured channel k (MEAS_*). */
int diag_meas_ab_channel(int k);
/* The measured channels of m (bit k = MEAS_* k) a candidate changes: for a
 * measured-output effect those it reads, for anything else every present one. */
unsigned diag_cand_measured(const diag_cand *c, const measurement *m);

/* One fitted quantity of a model, with its uncertainty. */
typedef struct diag_est {
    double value, lo, hi;            /* SI; search range */
    double sigma;                    /* standard error (NAN: not identifiable) */
    double ci_lo, ci_hi;             /* 95 % interval, clipped to the range */
    int at_bound;
} diag_est;

/* A model: the vehicle (with recalibrated parameters), the effects, the
 * fitted quantities (targets), the selected items in the order added. */
typedef struct diag_sel {
    diag_cand c;
    int known;                       /* given with --effect: fitted, not selected */
    int tg0, ntg;                    /* its targets */
    int fx_index;                    /* effect: its index in the set's fx */
    double rmse_after_pa;            /* RMSE of the model once it was added */
} diag_sel;

typedef struct diag_set {
    ab_params par;
    ab_mode mode;
    ab_effect_inst fx[AB_MAX_EFFECTS];
    int nfx;
    diag_sel s[DIAG_MAX_SEL];
    int ns;
    diag_target tg[DIAG_MAX_TG];
    int nt;
    diag_result res;
    double bic;
} diag_set;

typedef struct diag_rank {
    union {                          /* fitted (alone, on top of what was selected before) */
        diag_cand c;
        struct {                     /* the same fields by name: r->fx is the effect (def NULL for a parameter) */
            const ab_param_def *vp;
            double lo, hi, value, vehicle_value;
            ab_effect_inst fx;
        };
    };
    int k;                           /* parameters fitted */
    diag_result after;
    double dbic, rmse_before_pa, rmse_after_pa;
    int significant;
    int phase;                       /* where it removes most error */
    long evals;
    int coarse; /* 1: not fitted, the best of the coarse pass's three points */
} diag_rank;

typedef struct diag_step {
    int op;                          /* +1 added, -1 removed by the backward check, 2 exchanged */
    diag_cand c;                     /* after the joint refit */
    diag_cand out;                   /* op 2: the item c replaced */
    diag_set model;                  /* the model after this step */
    double rmse_pa, bic;
    int ambiguous;                   /* an alternative of this step fits about as well */
    diag_cand alt;                   /* the best alternative (= alts[0]) */
    double alt_rmse_pa;
    int nalt;                        /* every alternative within DIAG_AMBIGUOUS_RMSE */
    diag_cand alts[2];
} diag_step;

typedef void (*diag_progress_fn)(void *user, int done, int total, const char *what);

enum { DIAG_ADEQUATE, DIAG_EXPLAINED, DIAG_UNEXPLAINED };
const char *diag_verdict_name(int v);   /* "adequate" | "explained" | "unexplained" */
const char *diag_step_op_name(int op);  /* "add" | "remove" | "exchange" */

typedef struct diag_options {
    int max_effects;                 /* forward selection adds at most this many (3) */
    int threads;                     /* 2 */
    int miscalibration;              /* 1: base parameters compete with the effects */
    const ab_effect_inst *known;     /* effects the user already knows (fitted first) */
    int nknown;
} diag_options;
void diag_options_default(diag_options *o);

typedef struct diag_report {
    diag_result base;
    int n;                           /* ranking of the first step, best first */
    diag_rank r[DIAG_MAX_CAND];
    int nsteps;
    diag_step steps[DIAG_MAX_STEPS];
    diag_set final;                  /* the selected model, its fitted values */
    diag_est est[DIAG_MAX_TG];       /* per target of final */
    double corr[DIAG_MAX_TG][DIAG_MAX_TG];
    double rmse_final_pa, noise_pa;
    double r1;                       /* lag-1 autocorrelation of the final residual (pooled) */
    int white[MEAS_NCH];             /* final residual per channel */
    double q[MEAS_NCH], rmse_ch_pa[MEAS_NCH];
    int all_white;
    int verdict;
    int any_at_bound;
    double removed_pct;              /* of the base model's squared error */
    int worst_channel, worst_phase;  /* of the final residual */
    int adequate;                    /* verdict == DIAG_ADEQUATE (kept for old callers) */
    int ambiguous;                   /* some step had an equally good alternative */
    int amb_step;
    int sep_channel;                 /* channel that tells the two apart most; -1 */
    double sep_rms_pa;
    int sep_measured;
    const char *hint;                /* physics of the pair, or NULL */
    int t0_from_pedal;
    int nknown;                      /* effects given by the user (diag_options.known) */
    double rmse_known_pa, bic_known; /* the model with them fitted, before the selection */
    double seconds;
    long evals;
} diag_report;

_Static_assert(offsetof(diag_rank, fx) == offsetof(diag_cand, fx), "diag_rank mirrors diag_cand");


/* Every registered effect with a fitted parameter, on every circuit it
 * can act on, and (miscalibration) the base parameters a user would
 * refit.  Returns how many. */
int diag_candidates(const ab_params *par, ab_mode mode, int miscalibration, diag_cand *out, int max);
/* The selection: forward steps (a coarse pass over every candidate, the
 * best fitted alone, the best few refitted jointly with everything
 * selected, the best BIC added), the backward check (each item removed if
 * the BIC accepts it), and, while the residual stays above the noise floor,
 * exchanges (each item replaced by the best addition to the model without
 * it, if the BIC falls); then the final estimate at DIAG_FINE_DT_S.  Every
 * step is in rep->steps (op +1, -1, 2). */
int diag_diagnose_opt(diag_problem *P, const diag_options *opt, diag_report *rep, diag_progress_fn progress, void *user,
                      char *err, size_t errlen);
/* diag_diagnose_opt with the default options, but effects only (no base
 * parameters among the candidates): the ranking callers knew. */
int diag_diagnose(diag_problem *P, diag_report *rep, diag_progress_fn progress, void *user, char *err, size_t errlen);
/* Intervals of the fitted quantities (targets) of S: the sandwich
 * covariance of the residual's Jacobian with the meat from time blocks of
 * DIAG_HAC_BLOCK_S (robust to a residual correlated within a block), never
 * below the white-noise Gauss-Newton covariance; 95 % with Student's t of
 * (blocks - parameters) degrees of freedom.  Re-evaluates S at P's step
 * (S->res) and polishes the optimum by one Gauss-Newton step (S updated
 * when it helps).  Q: a second work space of the same problem
 * (diag_clone of P) for the Jacobian's columns, or NULL.  Run it on
 * diag_clone_fine's problem for the physics' values (diagnose and fit do).
 * est[j], corr[j][i] for j, i < S->nt. */
void diag_estimate(diag_problem *P, diag_problem *Q, diag_set *S, diag_est *est, double (*corr)[DIAG_MAX_TG]);
/* Lag-1 autocorrelation of S's residual, pooled over channels. */
double diag_residual_r1(diag_problem *P, const diag_set *S);
/* The model of a set with its residual at every sample (yhat as in diag_eval). */
int diag_set_eval(diag_problem *P, const diag_set *S, diag_result *r, double *const *yhat, char *err, size_t errlen);

/* ---- synthetic measurements (airbrake synth, tests) ---- */

/* The model with chosen effects, then what a DAQ does to it: the model is
 * stepped at dt_s (0.25 ms) and sampled at rate_hz from a recording that
 * starts pretrigger_s before the pedal; each sample gets Gaussian noise of
 * noise_pa (rms) and is rounded to quant_pa.  seed makes it repeatable
 * (splitmix64 + Box-Muller).  channels: bit k = channel k (0 = all). */
typedef struct diag_synth_opts {
    double rate_hz, noise_pa, quant_pa, pretrigger_s, duration_s, dt_s;
    double orifice_band; /* > 0: replaces the parameters' solver.orifice_band */
    uint64_t seed;
    unsigned channels;
} diag_synth_opts;
/* 2 kHz, 0.01 bar, 0.005 bar, 0.137 s, 2 s, and the final estimate's
 * resolution: 0.25 ms, orifice band 1e-4 (DIAG_FINE_*), seed 1 */
void diag_synth_defaults(diag_synth_opts *o);
int diag_synth(const ab_params *par, ab_mode mode, const ab_effect_inst *fx, int nfx, const ab_pedal *pd,
               const diag_synth_opts *o, measurement *m, char *err, size_t errlen);
/* Writes a measurement as CSV (t_s, P_*_bar), the inverse of meas_read_csv. */
int diag_write_csv(const measurement *m, const char *path, const char *comment, char *err, size_t errlen);

#endif
