/* model.h — the air brake model: the manual of the physics layer.
 *
 * A dual-circuit service brake of a heavy vehicle, after the thesis
 * "Modelling, analysis and experimental verification of pneumatic brake
 * system" (Guleryuz, 2017; equation numbers below are the thesis's):
 *
 *   front:  tank -> foot brake valve (FBV) port 22 -> front line -> front chambers
 *   rear:   tank -> FBV port 21 -> control line -> relay valve port 4
 *           tank -> relay valve port 1 -> 2 -> rear line -> rear chambers
 *
 * Three pneumatic nodes, each a volume closed by a spring-loaded piston:
 *   front chamber   (eqs. 2.1, 2.3, 2.5, 2.17, 2.19, 2.21)
 *   rear chamber    (eqs. 2.2, 2.4, 2.6, 2.18, 2.20, 2.22)
 *   relay control   (eqs. 2.7-2.9, 2.23-2.25; volume includes the control line)
 * fed through compressible sharp-edged orifices (eqs. 2.10-2.16), from
 * supply tanks (eqs. 2.26-2.28).  A chamber node stands for `count`
 * identical chambers in parallel: the orifice flow is shared equally.
 *
 * Delivery lines (physical mode; not in the thesis, whose M-files lump the
 * control line with the relay node and use the other pipes only in the
 * Boyle balance): each of the three lines (front: port 22 -> front
 * chambers, control: port 21 -> relay port 4, rear: relay port 2 -> rear
 * chambers) is `count` identical pipes of length L and inner diameter d,
 * cut into `segments` equal pieces: a ladder of pressure nodes (the valve
 * end holds half a segment plus the valve's own delivery chamber, inner
 * nodes a whole segment, the last half segment is lumped with the chamber
 * node) joined by isothermal compressible Darcy-Weisbach pipe flow
 *     P1^2 - P2^2 = R T (m_dot / A)^2 (f l / d + K)
 * with f from the Reynolds number (laminar 64/Re, Blasius 0.3164 Re^-1/4
 * for the smooth tube and, for a wall of roughness e, the fully rough
 * f_r = (2 log10(3.7 d / e))^-2 of von Karman / Nikuradse: blended
 * f = (f_lam^4 + f_Blasius^4 + f_r^4)^(1/4)) and the minor losses K
 * of the fittings shared equally by the pieces.  The valve then delivers
 * into the line's first node: P_22 / P_21 are the pressures at the valve,
 * where the thesis's sensors sat (section 4.1).  The lines are isothermal
 * (thin tubes exchange heat with their walls within milliseconds).  Their
 * conductance near zero flow (laminar, Re below ~1000) is capped at what
 * the sub-step solver.line_substep integrates stably (see core.c), and the
 * segments are chosen so that the cap acts only within AB_LINE_CAP_BAND_PA
 * of equilibrium.
 *
 * Units: SI everywhere inside (Pa, m, m^2, m^3, kg, N, s, K).  Pressures in
 * ab_output are gauge.  Names carry units at this boundary.
 *
 * Use:
 *   ab_params p;  ab_params_default(&p)  or  ab_vehicle_load(...)  (vehicle.h)
 *   ab_model m;   if (ab_model_init(&m, &p, AB_MODE_THESIS, NULL, 0, err, sizeof err)) ...
 *   for each 1 ms:  ab_input in = { .pedal = 1.0 };  ab_model_step(&m, &in, 1e-3);
 *                   ab_model_output(&m, &out);
 *
 * ab_model is a plain struct of fixed size: no heap, ever.  ab_model_step is
 * deterministic (same inputs, same bits), allocation-free and bounded in
 * time: it integrates with classic RK4 on sub-steps of at most
 * ab_params.solver_substep_s (and shorter where the parameters are stiff:
 * ab_model_init estimates the stable step and refuses parameter sets that
 * would need more than AB_MAX_SUBSTEPS_PER_MS per millisecond), and locates every switching event (seat, hard
 * stop, valve switch) inside a sub-step by Illinois regula falsi (a bracketed secant), so contacts are
 * inelastic and do not chatter.  The work per call is at most
 * ceil(dt/h_max) * (1 + AB_MAX_EVENTS_PER_SUBSTEP * (1 + AB_EVENT_ITER)) RK4 steps.
 */
#ifndef AIRBRAKE_MODEL_H
#define AIRBRAKE_MODEL_H

#include <stddef.h>
#include <stdint.h>

#define AB_NAME_LEN 64
#define AB_MAX_EFFECTS 32           /* effect instances per model (idle ones cost nothing: ab_model_effect_idle) */
#define AB_EFFECT_MAX_PARAMS 6      /* named parameters per effect */
#define AB_EFFECT_MAX_STATES 8      /* continuous states per effect instance */
#define AB_MAX_DT_S 0.1             /* longest single ab_model_step */
#define AB_MAX_EVENTS_PER_SUBSTEP 8
#define AB_EVENT_ITER 4
#define AB_MAX_SUBSTEPS_PER_MS 64  /* stiffer parameter sets are refused at init */
#define AB_ORIFICE_TAB 256         /* intervals of the orifice-law table */
#define AB_LINE_MAX_SEGMENTS 8     /* pressure nodes per delivery line */
#define AB_LINE_NEWTON_ITER 4      /* Newton steps of the pipe-flow law (converged to < 1e-6, test_step) */
#define AB_LINE_CAP_BAND_PA 500.0  /* the lines' conductance cap may act only below this dP (core.c) */
#define AB_LINE_SEGMENT_SUBSTEP_S 0.25e-3  /* sub-step the segments are chosen for (at least) */
#define AB_FX_MEM 2048              /* doubles of discrete memory for all effect instances
                                       (ring buffers of the `step` hook, effect.h): 16 KiB */

/* ---- parameters (a vehicle) --------------------------------------------- */

/* Circuits, for effects: the front circuit has the front node; the rear
 * circuit the control and rear nodes. */
typedef enum ab_circuit { AB_CIRCUIT_FRONT = 1, AB_CIRCUIT_REAR = 2, AB_CIRCUIT_BOTH = 3 } ab_circuit;

#define AB_N_EVENTS (2 * AB_NODE_COUNT + 3)   /* see ab_model_events */

struct ab_effect_def;

/* One enabled effect: which, where, with what parameter values. */
typedef struct ab_effect_inst {
    const struct ab_effect_def *def;
    ab_circuit circuit;
    unsigned channels;                /* measured-output effects: AB_CH_* bits it reads (0: all
                                         channels of its circuit(s)); effect.h */
    double p[AB_EFFECT_MAX_PARAMS];   /* SI, in the order of def->params */
    int y0;                           /* index of its first state in ab_model.y */
    int mem0;                         /* index of its memory in ab_model.fx_mem */
    int idle;                         /* 1: its hooks are skipped (ab_model_effect_idle); 0 when parsed */
} ab_effect_inst;


/* Brake chamber (diaphragm + push rod), thesis Table 5.1 / 5.3. */
typedef struct ab_chamber_params {
    double count;          /* chambers on the axle, sharing the valve flow [-]  (n_f, n_r) */
    double mass_kg;        /* diaphragm + push rod mass                         (m_f)      */
    double damping_ns_m;   /* viscous friction                                  (b_f)      */
    double spring_n_m;     /* return spring rate                                (k_f)      */
    double preload_n;      /* return spring pre-load                            (F_PL_f)   */
    double load_n;         /* foundation-brake reaction, present while x > 0    (F_load_f) */
    double area_m2;        /* diaphragm area                                    (A_b_f)    */
    double stroke_max_m;   /* hard stop                                         (x_max_f)  */
    double volume0_m3;     /* volume at x = 0                                   (V_0_f)    */
    double volume_max_m3;  /* volume at x = x_max, used by the Boyle balance    (V_max_f)  */
} ab_chamber_params;

#define AB_CURVE_MAX 16

/* A characteristic curve: y(x) piecewise linear through n points (x
 * strictly increasing), held constant beyond its ends. */
typedef struct ab_curve {
    int n;
    double x[AB_CURVE_MAX], y[AB_CURVE_MAX];
} ab_curve;

double ab_curve_eval(const ab_curve *c, double x);

/* Foot brake valve, dual circuit (Table 5.1). */
typedef struct ab_fbv_params {
    double orifice_area_m2;    /* inlet area, fully open (A_v; thesis: 1 N pedal -> 15 mm^2) */
    double discharge_coeff;    /* C_d                                                     */
    double predominance_pa;    /* front delivery lags port 21 by this (P_FBV), gauge       */
    double actuation_time_s;   /* pedal actuation time of the thesis's application (t_delay) */
    /* physical mode only (not in the thesis): */
    double inlet_area_m2;      /* inlet seat area, fully open (the thesis's A_v was fitted in its own convention) */
    double exhaust_area_m2;    /* exhaust orifice area, fully open                         */
    double band_pa;            /* proportional band: pressure error that opens a seat fully */
    double port_volume_m3;     /* delivery chamber of each port inside the valve (line's first node) */
    ab_curve travel_curve;     /* pedal travel [0..1] -> delivered pressure port 21 [Pa gauge] */
    ab_curve force_curve;      /* pedal force [N] -> delivered pressure port 21 [Pa gauge]  */
} ab_fbv_params;

/* Relay valve: piston (eqs. 2.7-2.9) and supply orifice (eqs. 2.15-2.16). */
typedef struct ab_relay_params {
    double mass_kg, damping_ns_m, spring_n_m, preload_n;  /* m_rv b_rv k_rv F_PL_rv */
    double stroke_max_m;       /* x_max_rv */
    double piston_area_m2;     /* A_rv */
    double volume0_m3;         /* control chamber volume at x_rv = 0 (V_0_rv), control line excluded */
    double orifice_area_m2;    /* A_v_rv */
    double discharge_coeff;    /* C_d_rv */
    double threshold_pa;       /* control pressure that opens the supply orifice (P_th_rv), gauge; thesis mode */
    /* physical mode only (not in the thesis): */
    double inlet_area_m2;      /* supply seat area, fully open (the thesis's A_v_rv: its own convention) */
    double crack_pa;           /* delivery = control - crack; below it the valve stays shut  */
    double exhaust_area_m2;    /* exhaust orifice area, fully open                         */
    double band_pa;            /* proportional band of the balanced valve                  */
    double port_volume_m3;     /* delivery chamber (port 2) inside the valve (rear line's first node) */
} ab_relay_params;

/* Compressor with governor (physical mode): charges the tanks at flow_kg_s
 * from cut-in (supply_pa) until cut-out, through a protection valve that
 * feeds the lower tank first. */
typedef struct ab_compressor_params {
    double enabled;            /* 0 or 1 */
    double cut_out_pa;         /* governor cut-out, gauge */
    double flow_kg_s;          /* charging mass flow */
} ab_compressor_params;

typedef struct ab_pipe_params {
    double diameter_m;         /* inner diameter */
    double length_m;           /* total length */
} ab_pipe_params;

/* A delivery line (physical mode, see the top of this file). */
typedef struct ab_line_params {
    double diameter_m;         /* inner diameter */
    double length_m;           /* length of one pipe */
    double count;              /* identical pipes in parallel */
    double k_minor;            /* minor losses of the fittings, whole line (dp = K rho v^2 / 2) */
    double roughness_m;        /* wall roughness e (0: smooth, drawn PA / copper tube; commercial steel 45 um) */
    double segments;           /* pressure nodes along the line, 1 .. AB_LINE_MAX_SEGMENTS (at most:
                                  fewer where the cap would act above AB_LINE_CAP_BAND_PA; none --
                                  lumped with the chambers -- where even one would and the line's
                                  own drop at full flow is smaller than that; see core.c) */
    /* set by effects' setup, not by vehicle files: */
    double extra_volume_m3;    /* more volume along the line (line_volume), all pipes */
    double k_extra;            /* more minor losses (pipe_friction); > 0 also puts the line in the thesis mode */
} ab_line_params;

/* Pipes of the layout that enter the Boyle balance (eq. 2.26). */
enum { AB_PIPE_8X1, AB_PIPE_10X1, AB_PIPE_12X1_5, AB_PIPE_1_2IN, AB_PIPE_COUNT };

typedef struct ab_params {
    char name[AB_NAME_LEN];
    char description[128];
    double supply_pa;              /* compressor cut-in pressure, gauge (P_S_f = P_S_r) */
    double tank_volume_front_m3;   /* V_S_f */
    double tank_volume_rear_m3;    /* V_S_r */
    ab_chamber_params front, rear;
    ab_fbv_params fbv;
    ab_relay_params relay;
    ab_line_params control_line;   /* FBV port 21 -> relay port 4 (V_cl, eq. 2.24; thesis: lumped) */
    ab_line_params front_line;     /* FBV port 22 -> front chambers (physical mode) */
    ab_line_params rear_line;      /* relay port 2 -> rear chambers (physical mode) */
    ab_compressor_params compressor;
    ab_effect_inst effects[AB_MAX_EFFECTS];   /* enabled by the vehicle file ([effects]) */
    int n_effects;
    ab_pipe_params pipes[AB_PIPE_COUNT];   /* totals of the layout: the thesis mode's Boyle balance */
    double atm_pa;                 /* P_atm */
    double gas_constant_j_kgk;     /* R */
    double temperature_k;          /* T */
    double gamma;                  /* ratio of specific heats */
    double polytropic_n;           /* n in eqs. 2.17/2.18/2.23 (1 = isothermal) */
    double solver_substep_s;       /* longest RK4 sub-step inside ab_model_step */
    double line_substep_s;         /* physical mode: sub-step the delivery lines are made stable for */
    double orifice_band;           /* 1 - PR below which the orifice law is linear (1e-3; core.c) */
} ab_params;

/* The line feeding a node (AB_NODE_*): front_line, control_line, rear_line. */
const ab_line_params *ab_params_line(const ab_params *p, int node);
ab_line_params *ab_params_line_mut(ab_params *p, int node);

/* Built-in defaults: vehicle 1 of the thesis ("serial"). */
void ab_params_default(ab_params *p);

/* Checks every parameter against its documented range and the cross-field
 * rules (V_max >= V_0, ...).  Returns 0, or -1 with a message naming the
 * parameter (section.key), its value and the valid range. */
int ab_params_check(const ab_params *p, char *err, size_t errlen);

/* Steady system pressure of the Boyle balance (eq. 2.26), in the same
 * reading as supply_pa (gauge).  The thesis uses it as the constant
 * upstream pressure P_st = P_S - dP (eqs. 2.27, 2.28). */
double ab_params_boyle_pa(const ab_params *p);

/* Total volume of the [pipes] of the layout, m^3. */
double ab_params_pipe_volume_m3(const ab_params *p);

/* ---- modes --------------------------------------------------------------- */

typedef enum ab_mode {
    /* The thesis exactly as its M-files behave: pressure states start at 0
     * and read as gauge, yet the orifice laws treat them as absolute;
     * the relay piston force is P_rv*A_rv; the upstream pressure is the
     * constant Boyle pressure P_st; valves open as switches (FBV area
     * proportional to pedal; front open while P_rv > P_FBV; relay open while
     * P_rv > P_th_rv); no exhaust. */
    AB_MODE_THESIS = 0,
    /* Physically consistent: absolute pressures inside (gauge at outputs),
     * atmosphere at P_atm behind every piston and at every exhaust; tanks
     * drain by their mass balance and an optional compressor recharges
     * them; the FBV is a dual-circuit graduating valve (pedal -> delivered
     * pressure by a characteristic curve, front = rear - predominance);
     * the relay valve a balanced valve (delivery = control - crack); both
     * open their inlet or exhaust seat in proportion to the pressure error
     * (fully at band_pa).  Graduated application, hold, release,
     * re-application all work. */
    AB_MODE_PHYSICAL = 1,
} ab_mode;

/* The mode the tools use unless told otherwise. */
#define AB_MODE_DEFAULT AB_MODE_PHYSICAL

const char *ab_mode_name(ab_mode mode);
/* "thesis" -> AB_MODE_THESIS.  Returns 0, or -1 (unknown name). */
int ab_mode_parse(const char *name, ab_mode *mode);

/* ---- inputs and outputs -------------------------------------------------- */

typedef enum ab_pedal_source { AB_PEDAL_TRAVEL = 0, AB_PEDAL_FORCE = 1 } ab_pedal_source;

typedef struct ab_input {
    double pedal;          /* pedal travel, 0 (released) .. 1 (full); clamped; non-finite = 0 */
    double pedal_force_n;  /* pedal force, N, used when source == AB_PEDAL_FORCE */
    ab_pedal_source source;/* which of the two drives the foot brake valve (default travel) */
    double w_draw_kg_s[2]; /* air drawn from the front and rear supply tanks by consumers outside the
                              core (the HIL node's EBS axle modulators, rt/rt_vehicle.c; the ABS wheel modulators,
                              dynamics.h), kg/s, held
                              over the step; it leaves the tank and is counted in m_exhausted_kg, as
                              the tank hooks of effects are; non-finite or negative = 0 */
} ab_input;

typedef struct ab_output {
    double t_s;
    double p_front_pa, p_rear_pa;          /* chamber pressures, gauge */
    double p_22_pa, p_21_pa;               /* FBV delivery ports 22 (front) and 21 (rear), gauge */
    double p_control_pa;                   /* relay control chamber (port 4), gauge */
    double p_tank_front_pa, p_tank_rear_pa;/* supply (tank side of the valves), gauge */
    double x_front_m, x_rear_m, x_relay_m; /* push-rod / piston strokes */
    double w_front_kg_s;                   /* into one front chamber (w_f) */
    double w_rear_kg_s;                    /* into one rear chamber (w_rv) */
    double w_control_kg_s;                 /* FBV port 21 into the control line (w_r) */
    double m_air_kg;                       /* air in tanks, lines and chambers */
    double m_exhausted_kg;                 /* air vented to atmosphere since init */
    double m_charged_kg;                   /* air delivered by the compressor since init */
    uint32_t flags;                        /* AB_FLAG_* */
} ab_output;

enum {
    AB_FLAG_FRONT_SEATED = 1u << 0, AB_FLAG_FRONT_STOP = 1u << 1,
    AB_FLAG_REAR_SEATED = 1u << 2,  AB_FLAG_REAR_STOP = 1u << 3,
    AB_FLAG_RELAY_SEATED = 1u << 4, AB_FLAG_RELAY_STOP = 1u << 5,
    AB_FLAG_FRONT_VALVE_OPEN = 1u << 6, AB_FLAG_RELAY_VALVE_OPEN = 1u << 7,
    AB_FLAG_FRONT_CHOKED = 1u << 8, AB_FLAG_REAR_CHOKED = 1u << 9,
    AB_FLAG_CONTROL_CHOKED = 1u << 10,
    AB_FLAG_COMPRESSOR_ON = 1u << 11,
};

/* ---- the model ------------------------------------------------------------ */

/* Pneumatic nodes, each closed by a piston. */
enum { AB_NODE_FRONT, AB_NODE_CONTROL, AB_NODE_REAR, AB_NODE_COUNT };
/* Piston contact modes (inelastic seat and hard stop). */
enum { AB_PISTON_SEATED, AB_PISTON_FREE, AB_PISTON_STOP };

/* State vector layout: per node [pressure, stroke, velocity], then the two
 * tank pressures, then the states of effects. */
enum {
    AB_Y_P = 0, AB_Y_X = 1, AB_Y_V = 2, AB_Y_PER_NODE = 3,
    AB_Y_TANK_FRONT = AB_NODE_COUNT * AB_Y_PER_NODE,
    AB_Y_TANK_REAR,
    AB_Y_M_EXHAUST,     /* kg vented (valve exhausts and effects' vents) */
    AB_Y_M_CHARGED,     /* kg delivered by the compressor */
    AB_Y_CORE,
    /* then the effects' states, then the line nodes (valve end first) */
    AB_MAX_STATES = AB_Y_CORE + AB_MAX_EFFECTS * AB_EFFECT_MAX_STATES + AB_NODE_COUNT * AB_LINE_MAX_SEGMENTS,
};

/* One pipe piece of a line, constants of its flow law (core.c). */
typedef struct ab_pipe_piece {
    double area_m2;       /* flow area of all parallel pipes */
    double d_m;           /* inner diameter */
    double l_over_d;      /* length of the piece / d */
    double k;             /* minor loss of the piece */
    double f_rough4;      /* f_r^4 of the wall's roughness (0: smooth) */
    double q_scale;       /* d^2 / (R T mu^2): (P1^2 - P2^2) q_scale = Re^2 (f l/d + K) */
    double w_per_re;      /* mu A / d: mass flow per unit Reynolds number */
    double cap_kg_s_pa;   /* conductance cap (stability at line_substep_s) */
} ab_pipe_piece;

/* The pipe-flow law of a line's pieces (they share l/d and K) as a table:
 * Re(target), target = (P1^2 - P2^2) d^2 / (R T mu^2), on cells that split
 * each octave of target in AB_PIPE_TAB_PER_OCT (indexed by the bits of the
 * double, no log), cubic Hermite with the exact slope dRe/dtarget =
 * Re / (target s).  Relative error < 1e-7 against the Newton solution
 * (test_step); outside the table the Newton solution is used. */
#define AB_PIPE_TAB_PER_OCT 16
#define AB_PIPE_TAB_OCTAVES 48
#define AB_PIPE_TAB_NODES (AB_PIPE_TAB_PER_OCT * AB_PIPE_TAB_OCTAVES + 1)
typedef struct ab_pipe_tab {
    int e0;                            /* target of node 0 = 2^e0 */
    int cells;                         /* cells in use (0: no table) */
    double key[4];                     /* what it was built for: l/d, K, target_max, f_r^4 */
    double re[AB_PIPE_TAB_NODES];      /* Re at the nodes */
    double dre[AB_PIPE_TAB_NODES];     /* dRe/dtarget at the nodes */
} ab_pipe_tab;

/* A delivery line of the model. */
typedef struct ab_line {
    int on;               /* 0: the node's valve delivers into the node itself */
    int n;                /* pressure nodes (= pieces) */
    int y0;               /* index of node 0 (the valve end) in ab_model.y */
    double cap_band_pa;   /* dP below which the cap acts (<= AB_LINE_CAP_BAND_PA) */
    double v_m3[AB_LINE_MAX_SEGMENTS];      /* volume of each node, all pipes */
    ab_pipe_piece piece[AB_LINE_MAX_SEGMENTS]; /* piece i: node i -> node i+1 (the last: -> chambers) */
    ab_pipe_tab tab;      /* the law of its pieces, tabulated at init */
} ab_line;

/* Mass flow through a pipe piece (isothermal Darcy-Weisbach, see the top),
 * positive from p1 to p2, without (cap = 0) or with the conductance cap:
 * the Newton solution (the reference; used at init). */
double ab_pipe_flow(const ab_pipe_piece *q, double p1, double p2, int capped);

/* The same law from the line's table, capped: what the model steps with. */
double ab_line_flow(const ab_line *ln, int piece, double p1, double p2);

/* Fills ln->tab for its pieces' l/d and K, for targets up to target_max. */
void ab_pipe_tab_build(ab_line *ln, double target_max);

/* Gas constants derived from ab_params at init (eqs. 2.10-2.16). */
typedef struct ab_gas {
    double rt;            /* R T */
    double cr;            /* critical pressure ratio, eq. 2.14 */
    double k_unchoked;    /* sqrt(2 gamma / ((gamma - 1) R T)) */
    double k_choked;      /* sqrt(gamma / (R T) * Cr^((gamma + 1) / gamma)) */
    double e1, e2;        /* 2/gamma, (gamma+1)/gamma */
    double band;          /* the orifice law's linear band in 1 - PR (ab_params.orifice_band) */
    double band_f;        /* f(1 - band), see core.c */
    /* f(PR) = sqrt(PR^e1 - PR^e2) = sqrt(1 - PR) H(PR); H is smooth on
     * [Cr, 1] and tabulated for linear interpolation (relative error < 1e-6) */
    double tab_inv_h;
    double tab[AB_ORIFICE_TAB + 2];
} ab_gas;

/* A node's piston constants (chamber: eqs. 2.3-2.6; relay: 2.8-2.9). */
typedef struct ab_piston {
    double count, mass, damping, spring, preload, load, area, stroke_max;
} ab_piston;

typedef struct ab_model {
    ab_params par;                 /* after effects' setup */
    ab_mode mode;
    ab_input in;
    double t_s;
    double y[AB_MAX_STATES];
    int ny;
    int piston[AB_NODE_COUNT];     /* AB_PISTON_* */
    int valve_front_open, valve_relay_open;   /* thesis switches */
    int compressor_on;
    ab_effect_inst fx[AB_MAX_EFFECTS];
    int nfx;
    int fx_measure_rhs;            /* measure hooks the right-hand side runs: up to the last
                                      instance with sensor states (effect.h) */
    int fx_step, fx_step_ch;       /* a step hook is enabled; one of a measure effect (readings needed) */
    int fx_mem_used;               /* doubles of fx_mem handed out at init */
    double fx_mem[AB_FX_MEM];      /* the effects' discrete memory (step hook), zero at init */
    /* derived constants */
    ab_gas gas;
    double p_zero;                 /* state value that reads 0 gauge */
    double p_back[AB_NODE_COUNT];  /* pressure on the back of each piston */
    double p_boyle;                /* thesis: state value of the Boyle pressure P_st;
                                      physical: the highest supply pressure, absolute */
    double node_v0[AB_NODE_COUNT]; /* dead volume at x = 0 per chamber */
    ab_piston pc[AB_NODE_COUNT];
    ab_line line[AB_NODE_COUNT];   /* the line feeding each node */
    double h_max;                  /* stable RK4 sub-step for these parameters, s */
    double g_cache[AB_N_EVENTS];   /* event functions at (t_s, y), when g_valid */
    int g_valid;
    uint64_t steps, substeps, events;
} ab_model;

/* Prepares a model: copies the parameters, lets each effect adjust them and
 * add states, checks the result, sets the initial state (brakes released).
 * Returns 0, or -1 with a message. */
int ab_model_init(ab_model *m, const ab_params *p, ab_mode mode,
                  const ab_effect_inst *effects, int n_effects,
                  char *err, size_t errlen);

/* The same on a model that ab_model_init (or this) has prepared before:
 * what does not depend on the new parameters is kept instead of rebuilt
 * (a delivery line's flow table when the line's l/d, K and pressure range
 * are the same).  For callers that re-run one model thousands of times
 * with a few parameters changed (the diagnosis); the result is identical
 * to ab_model_init's. */
int ab_model_reinit(ab_model *m, const ab_params *p, ab_mode mode, const ab_effect_inst *effects, int n_effects,
                    char *err, size_t errlen);

/* Advances model time by dt_s (0 < dt_s <= AB_MAX_DT_S) with the input held
 * constant.  Returns 0, or -1 if dt_s is out of range (state unchanged). */
int ab_model_step(ab_model *m, const ab_input *in, double dt_s);

void ab_model_output(const ab_model *m, ab_output *out);
/* Air in an axle's brake chambers (axle 0 front, 1 rear): the chamber node's pressure in
 * the chambers' own volume, count x (V_0 + A x), without the line volume lumped with the
 * node; kg.  For consumers that replace the chambers (the ABS wheel modulators, dynamics.h). */
double ab_model_chamber_air_kg(const ab_model *m, int axle);

/* ---- the model as an ODE with events, for reference integrators ---------- */

/* dy/dt at (t, y) in the current discrete mode (pistons, valve switches). */
void ab_model_rhs(const ab_model *m, double t, const double *y, double *dydt);
/* Event functions: a transition is due where g[k] falls below 0. */
void ab_model_events(const ab_model *m, const double *y, double *g);
/* Applies transition k (valid when g[k] < 0 or at its root) to the mode and y. */
void ab_model_apply_event(ab_model *m, int k, double *y);

#endif
