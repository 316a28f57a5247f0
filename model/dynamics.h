/* dynamics.h — vehicle and wheels: the manual of the layer that turns the
 * chamber pressures of the pneumatic model into brake torques, tyre forces
 * and the motion of a two-axle truck.  It knows nothing of CAN or the CLI,
 * and the pneumatic core knows nothing of it: it is fed, once per step,
 * with the chamber pressures and strokes of ab_output.
 *
 * Vehicle (one body, straight line, no pitch dynamics):
 *   m dv/dt = -sum F_x,i - F_roll - m g sin(theta)          (v >= 0)
 *   F_roll  = f_r m g cos(theta)   while v > 0
 *   static + dynamic axle loads, moments about the rear contact patch:
 *   N_front = (m g cos(theta) (L - a) + F_ret h) / L,  N_rear = m g cos(theta) - N_front
 *   with F_ret = sum F_x + F_roll the retarding force at the ground (of the
 *   previous sub-step: the algebraic loop is cut there), a = CoG behind the
 *   front axle, h = CoG height, L = wheelbase.  Each axle side carries half.
 *   No lateral load transfer and no yaw: on a mu-split surface the report
 *   shows each side's slip, not the yaw moment.
 *
 * Brake torque per wheel (foundation brake, no fade, no hysteresis):
 *   F_rod = max(0, p_gauge A - F_PL - k x)              push-rod force of one chamber
 *           (the chamber equation of model.h, ab_chamber_params, without the
 *           inertia and damping of the rod)
 *   F_act = max(0, n_ch F_rod - F_th) * i * eta         actuation force:
 *           i = lever ratio: S-cam: slack-adjuster arm / cam base radius;
 *           wedge: 1 / (2 tan alpha); disc: caliper lever ratio;
 *           F_th = threshold (return springs, clearance)
 *   T_cap = C* F_act r_eff                              C* = brake factor (disc: 2 mu_pad)
 * The brake is a friction torque: -T_cap sign(omega) while the wheel turns;
 * at omega = 0 it holds any torque up to T_cap.
 *
 * Tyre (Burckhardt 1993, as tabulated by Kiencke & Nielsen, Automotive
 * Control Systems, 2000, Table 7.1; the velocity term c4 is left out):
 *   lambda = (v - omega r) / max(v, AB_DYN_V_EPS)        braking slip
 *   mu(lambda) = k (c1 (1 - exp(-c2 lambda)) - c3 lambda), odd in lambda
 *   F_x = mu(lambda) N
 * The coefficients are a passenger-car tyre's; truck tyres reach a lower
 * peak (higher contact pressure), so mu is scaled by k = road.truck_scale
 * (0.8 by default, an assumption: truck tyres' dry peak 0.85-0.95) with the
 * slip at the peak unchanged.  Surfaces: dry, wet (asphalt), snow, ice; the
 * left and right sides may differ (mu-split).  ab_dyn_params.mu_peak, if
 * set, rescales both sides' curves to that peak (e.g. 0.2).
 *
 * Wheel:  J domega/dt = F_x r - T_brake.  Integrated semi-implicitly (the
 * tyre force linearised in omega: stable for any step although the tyre is
 * stiff at low speed), on sub-steps of at most substep_s.  Contact modes,
 * as the pneumatic model treats its pistons: a wheel whose speed reaches
 * zero LOCKS when the brake can hold the sliding tyre torque (T_cap >=
 * mu(1) N r) and then stays locked — omega = 0, sliding force mu(1) N —
 * until T_cap falls below mu(1) N r; it cannot chatter.  The vehicle has a
 * mode too: when v reaches 0 inside a sub-step the stop is located there,
 * and a stopped vehicle stays stopped (roll-away on a grade is not modelled);
 * on a downhill grade a body below AB_DYN_V_HOLD that is not slowing stops
 * when its standing wheels hold it (sum min(T_cap / r, mu(1) N) >= the
 * grade's force less rolling resistance).
 *
 * Modulator (ABS, per wheel, optional: ab_dyn.modulators_on): a pressure
 * node between the axle's chamber pressure (the core's node) and the
 * wheel's chambers: normally open hold (inlet) solenoid, normally closed
 * exhaust solenoid; both off = apply, hold = hold, hold + exhaust = dump;
 * each switches delay_s after its command (a command that reverts sooner is
 * lost); flow through ab_orifice_flow (effect.h, eqs. 2.10-2.16), node
 * volume n_ch * V_max (chambers at full stroke), isothermal.  The wheels'
 * chambers are these nodes; the core's axle chamber node is their upstream
 * (the delivery: relay port 2 at the rear, FBV port 22 at the front, fed by
 * the circuit's tank) and fills as without ABS.  Their air comes out of the
 * circuit's tank (ab_dyn_modulator_draw): the tank must give what the inlets
 * passed beyond what the core's chambers took,
 *   X = sum over the axle's wheels of the inlet's air - (M_core - M_core,0)
 *     = the dumps' air + (the wheels' air - the core chambers' air) - (the same at init),
 * drawn through ab_input.w_draw_kg_s over the next model step while it
 * grows (X falls when the core's chambers fill ahead of held wheels: that
 * credit is not returned to the tank, it is used by the next draws).  Not
 * modelled: the pressure drop of that flow in the delivery line and valve
 * (the core's delivery carries the flow without ABS), and the case of the
 * EBS axle modulators (rt_vehicle.h) as the upstream, whose node also
 * counts the chambers' air.  With the modulators off the wheel pressure is
 * the axle's chamber pressure.
 *
 * Circuit failure (R13 secondary braking): ab_dyn.failed_axle zeroes the
 * pressure that axle's brakes see (a broken delivery line), nothing else.
 *
 * Contract: ab_dyn is a fixed-size plain struct; ab_dyn_step allocates
 * nothing, does not block, is deterministic, and does
 * min(ceil(dt / substep_s), AB_DYN_MAX_SUBSTEPS) equal sub-steps of four
 * wheels (beyond 64 sub-steps per call they grow longer than substep_s; the
 * wheel integration stays stable, the 1 kHz path needs 4).  Wheel locks and
 * the vehicle's stop are resolved to the sub-step (the stop's time and
 * distance exactly, by locating v = 0 inside it).
 *
 * Parameters: INI sections in the vehicle file (parsed here, not by
 * vehicle.c, which only checks their keys through ab_dyn_check_key):
 *   [vehicle_dynamics] mass, cog_height, wheelbase, cog_to_front, wheel_radius,
 *                      wheel_inertia_front, wheel_inertia_rear (per axle side,
 *                      kg*m2), rolling_resistance, grade (% , + = uphill), substep
 *   [front_brake] [rear_brake]  type = disc|scam|wedge, chambers_per_wheel,
 *                      lever_ratio, efficiency, brake_factor, radius, threshold
 *   [road]             surface_left, surface_right = dry|wet|snow|ice, truck_scale,
 *                      mu_peak (optional, default 0: the surfaces' own peaks)
 *   [modulator]        inlet_area, exhaust_area, discharge_coeff, delay (optional:
 *                      defaults 40 mm2, 60 mm2, 0.7, 15 ms)
 * A file with vehicle.base inherits the base's values; a file without
 * vehicle.base either gives none of these sections (then it has no vehicle
 * dynamics: ab_dyn_params.present = 0) or every key of the first four.
 */
#ifndef AIRBRAKE_DYNAMICS_H
#define AIRBRAKE_DYNAMICS_H

#include <stddef.h>

#include "model.h"

#define AB_DYN_G 9.80665          /* standard gravity, m/s^2 */
#define AB_DYN_V_EPS 0.5          /* slip denominator floor, m/s (slip is undefined at standstill) */
#define AB_DYN_MAX_SUBSTEPS 64    /* per call (see the contract above) */
#define AB_DYN_V_HOLD 0.05        /* m/s: below it a body that is not slowing, on wheels standing and
                                     holding it, stops (the creep the slip floor allows on a grade) */

enum { AB_WHEEL_FL, AB_WHEEL_FR, AB_WHEEL_RL, AB_WHEEL_RR, AB_N_WHEELS };
typedef enum ab_actuation { AB_ACT_DISC, AB_ACT_SCAM, AB_ACT_WEDGE } ab_actuation;
typedef enum ab_surface { AB_SURF_DRY, AB_SURF_WET, AB_SURF_SNOW, AB_SURF_ICE, AB_N_SURFACES } ab_surface;

/* Solenoid commands of a wheel's modulator. */
enum { AB_MOD_HOLD = 1u << 0, AB_MOD_EXHAUST = 1u << 1 };

typedef struct ab_brake_params {
    double type;               /* ab_actuation */
    double chambers_per_wheel; /* n_ch; 2 x n_ch must equal the axle's chamber count */
    double lever_ratio;        /* i */
    double efficiency;         /* eta */
    double brake_factor;       /* C* */
    double radius_m;           /* effective friction radius r_eff */
    double threshold_n;        /* F_th, on the summed push-rod force of the wheel */
} ab_brake_params;

typedef struct ab_dyn_params {
    int present;               /* 0: the vehicle file gives no dynamics */
    double mass_kg, cog_height_m, wheelbase_m, cog_to_front_m;
    double wheel_radius_m;
    double wheel_inertia_front_kgm2, wheel_inertia_rear_kgm2;   /* per axle side */
    double rolling_resistance; /* f_r */
    double grade;              /* tan(theta), + = uphill */
    double substep_s;
    ab_brake_params front, rear;
    double surface_left, surface_right;   /* ab_surface */
    double truck_scale;        /* k */
    double mu_peak;            /* > 0: rescale both sides to this peak ([road] mu_peak, or `stop --mu`) */
    double mod_inlet_area_m2, mod_exhaust_area_m2, mod_discharge_coeff, mod_delay_s;
} ab_dyn_params;

/* ---- tyre ---- */
const char *ab_surface_name(ab_surface s);
int ab_surface_parse(const char *name, ab_surface *s);   /* 0, or -1 */
/* Burckhardt coefficients of a surface (car tyre, unscaled). */
void ab_surface_coeffs(ab_surface s, double c[3]);
/* mu(lambda) for coefficients c (scaled), odd in lambda; *dmu = dmu/dlambda if given. */
double ab_burckhardt(const double c[3], double lambda, double *dmu);
/* Peak of mu over lambda in [0, 1] and where it is. */
double ab_burckhardt_peak(const double c[3], double *lambda_peak);

/* ---- brake ---- */
/* Push-rod force of one chamber at a gauge pressure and stroke, N. */
double ab_pushrod_force(const ab_chamber_params *c, double p_gauge_pa, double x_m);
/* Brake torque capacity of one wheel for the summed push-rod force of its chambers. */
double ab_brake_torque(const ab_brake_params *b, double f_rod_total_n);

/* ---- the layer ---- */
typedef struct ab_dyn_input {
    double p_front_pa, p_rear_pa;   /* axle chamber pressures, gauge (ab_output) */
    double x_front_m, x_rear_m;     /* push-rod strokes (ab_output) */
    unsigned solenoid[AB_N_WHEELS]; /* AB_MOD_* (used while modulators_on) */
} ab_dyn_input;

void ab_dyn_input_from(ab_dyn_input *in, const ab_output *o);   /* pressures and strokes; solenoids off */

typedef struct ab_wheel_out {
    double omega_rad_s, speed_m_s, slip;
    double torque_nm;          /* brake torque capacity T_cap */
    double force_n;            /* tyre force F_x, + = retarding */
    double normal_n;
    double p_pa;               /* pressure the wheel's chambers see, gauge */
    int locked;
} ab_wheel_out;

typedef struct ab_dyn_output {
    double t_s;
    double v_m_s, a_m_s2, s_m; /* speed, acceleration (negative when braking), distance */
    double n_front_n, n_rear_n;/* axle loads */
    int stopped;
    ab_wheel_out w[AB_N_WHEELS];
    /* energy accounts since init, J: kinetic (body + wheels) now, and the work of
     * brakes (T omega), tyre slip (F_x (v - omega r)), rolling resistance, grade */
    double e_kin_j, w_brake_j, w_slip_j, w_roll_j, w_grade_j;
} ab_dyn_output;

typedef struct ab_dyn {
    ab_dyn_params par;
    ab_chamber_params ch[2];   /* front, rear chamber (from ab_params) */
    ab_gas gas;                /* orifice law of the model */
    double p_atm;
    double t_s, v, s, a, f_ret;
    double omega[AB_N_WHEELS];
    int locked[AB_N_WHEELS];
    int stopped;
    double coef[AB_N_WHEELS][3];   /* scaled Burckhardt coefficients per wheel */
    double mu_lock[AB_N_WHEELS];   /* mu(1) */
    /* modulators */
    int modulators_on;
    int failed_axle;           /* 0 none, 1 front, 2 rear */
    double p_wheel[AB_N_WHEELS];   /* absolute, while modulators_on */
    unsigned sol_cmd[AB_N_WHEELS], sol_act[AB_N_WHEELS];
    double sol_due[AB_N_WHEELS][2];
    /* the modulators' air per axle, kg since init: through the inlets (from the delivery;
     * negative = back into it), out of the exhausts; the core's chamber air at init
     * (ab_model_chamber_air_kg) and what ab_dyn_modulator_draw gave out of the tanks */
    double mod_in_kg[2], mod_dump_kg[2], core_air0_kg[2], mod_drawn_kg[2];
    double w_brake, w_slip, w_roll, w_grade;
    ab_dyn_output out;         /* last step's */
} ab_dyn;

/* Prepares the layer for a vehicle at speed v0_m_s (0 = standing, wheels
 * rolling freely at v0), using the chamber parameters of `par` and the gas
 * law of an initialised model `m`.  0, or -1 with a message. */
int ab_dyn_init(ab_dyn *d, const ab_dyn_params *dp, const ab_params *par, const ab_model *m, double v0_m_s,
                char *err, size_t errlen);
/* Advances by dt_s (0 < dt_s <= AB_MAX_DT_S) with the input held.  0, or -1 (dt out of range). */
int ab_dyn_step(ab_dyn *d, const ab_dyn_input *in, double dt_s);
void ab_dyn_output_get(const ab_dyn *d, ab_dyn_output *o);
/* Air in an axle's wheel modulator nodes (the wheels' chambers), kg. */
double ab_dyn_modulator_air_kg(const ab_dyn *d, int axle);
/* The modulators' air out of the supply tanks (see "Modulator" above), after an
 * ab_dyn_step: core_air_kg = ab_model_chamber_air_kg of both axles now; draw_kg =
 * what to take out of each axle's tank over the next model step (>= 0; 0 while the
 * modulators are off), counted in mod_drawn_kg. */
void ab_dyn_modulator_draw(ab_dyn *d, const double core_air_kg[2], double draw_kg[2]);

/* ---- parameters ---- */
void ab_dyn_params_clear(ab_dyn_params *dp);   /* present = 0, modulator defaults */
/* Is this section one of this layer's? */
int ab_dyn_is_section(const char *section);
/* Checks one key (known, value parses with its unit, in range); 0, or -1 with
 * "section.key: what (valid: ...)".  vehicle.c calls it for the line number. */
int ab_dyn_check_key(const char *section, const char *key, const char *value, char *err, size_t errlen);
/* Reads the dynamics sections of a built-in vehicle or an INI file (following
 * vehicle.base).  0, or -1 with a message. */
int ab_dyn_load(const char *name_or_path, ab_dyn_params *dp, char *err, size_t errlen);

#endif
