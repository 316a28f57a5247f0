/* effect.h — adding a physical effect without editing the core.
 *
 * An effect is one C file that defines one `const ab_effect_def` and is
 * listed once in model/effects.c (the registry).  It has named, documented
 * parameters (SI inside; the user may write units: "3 mm"), may add up to
 * AB_EFFECT_MAX_STATES continuous states, and hooks into the model at these
 * points, all optional:
 *
 *   setup(e, par)        once at ab_model_init: change vehicle parameters
 *                        (e.g. lining wear: longer stroke).
 *   init(e, m, y)        initial values of its own states, y = &m->y[e->y0].
 *   command(e, m, circuit, y, dydt, value)
 *                        the pedal command (travel 0..1 or force N) the
 *                        circuit's valve sees; may delay it through states.
 *   port(e, m, node, y, p) the pressure at the valve's delivery port for the
 *                        node (default: the node's own pressure), e.g. a
 *                        pipe node between valve and chamber.
 *   node(e, m, c)        inside the right-hand side, for every pneumatic node
 *                        of the circuit(s) it is enabled on: change the
 *                        node's volume, the flow into it, the force on its
 *                        piston or its polytropic exponent; read and write
 *                        its own state derivatives.
 *   mass(e, m, y)        air held in its own states, kg (for the air account).
 *
 * The circuit an instance acts on is chosen by the user ("circuit=front");
 * parameters are per instance, so the same effect may be enabled on both
 * circuits with different values.  Hooks must be pure functions of their
 * arguments (no globals, no allocation, no I/O): ab_model_step stays
 * deterministic, allocation-free and bounded.
 *
 * How an effect is fitted and ranked: every parameter has a plausible range
 * [min, max]; tools fit them inside that range, so make it honest.
 */
#ifndef AIRBRAKE_EFFECT_H
#define AIRBRAKE_EFFECT_H

#include "model.h"

typedef enum ab_dim {
    AB_DIM_NONE, AB_DIM_PRESSURE, AB_DIM_VOLUME, AB_DIM_AREA, AB_DIM_LENGTH,
    AB_DIM_MASS, AB_DIM_FORCE, AB_DIM_DAMPING, AB_DIM_STIFFNESS, AB_DIM_TIME,
    AB_DIM_TEMPERATURE, AB_DIM_GAS_CONSTANT, AB_DIM_COUNT, AB_DIM_MASS_FLOW,
} ab_dim;

typedef struct ab_effect_param {
    const char *name;
    ab_dim dim;
    double def, min, max;       /* SI */
    const char *doc;            /* meaning, with unit */
    int fit;                    /* 1: fitted by `airbrake diagnose` / `fit`; 0: held at its value */
} ab_effect_param;

/* What a node hook sees and may change (per chamber of the node). */
typedef struct ab_node_ctx {
    int node;                   /* AB_NODE_* */
    double t_s;
    double p, x, v;             /* node pressure (state units), stroke, velocity */
    double volume_m3;           /* in/out: volume of one chamber */
    double dvolume_m3_s;        /* in/out: its rate of change */
    double count;               /* chambers of the node */
    double p_port;              /* pressure at the valve's delivery port */
    double w_valve_kg_s;        /* through the valve into the port, all chambers */
    double w_kg_s;              /* in/out: mass flow into one chamber */
    double w_vent_kg_s;         /* in/out: of that, what an effect vents to atmosphere
                                   (>= 0; for the air-mass account) */
    double force_n;             /* in/out: extra force on the piston (+ = apply) */
    double polytropic_n;        /* in/out */
    const double *y;            /* the effect's own states */
    double *dydt;               /* their derivatives (accumulate: +=) */
} ab_node_ctx;

typedef struct ab_effect_def {
    const char *name;
    const char *summary;        /* one line: what, and the equation */
    const ab_effect_param *params;
    int n_params;
    int n_states;
    int (*setup)(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen);
    void (*init)(const ab_effect_inst *e, const ab_model *m, double *y);
    void (*node)(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c);
    void (*command)(const ab_effect_inst *e, const ab_model *m, ab_circuit circuit, const double *y, double *dydt,
                    double *value);
    void (*port)(const ab_effect_inst *e, const ab_model *m, int node, const double *y, double *p);
    double (*mass)(const ab_effect_inst *e, const ab_model *m, const double *y);
} ab_effect_def;

/* Mass flow through a sharp-edged orifice of effective area cda = C_d A
 * (eqs. 2.10-2.16), positive from p_up to p_down, either direction; sets
 * *choked (if given) when sonic.  For effects that add flow paths. */
double ab_orifice_flow(const ab_gas *g, double cda, double p_up, double p_down, int *choked);

/* The registry (model/effects.c): the built-in effects ... */
extern const ab_effect_def *const ab_effects[];
extern const int ab_n_effects;
/* ... and effects a program registers at start-up, before it makes any
 * model (a fixed table of AB_MAX_REGISTERED_EFFECTS, no heap; not
 * thread-safe: register from main, then only read).  The definition must
 * outlive the program's use of it (a `static const` object).  0, or -1 with
 * a message (bad definition, duplicate name, table full).  docs/effects.md. */
#define AB_MAX_REGISTERED_EFFECTS 16
int ab_effect_register(const ab_effect_def *d, char *err, size_t errlen);
/* All effects, built-in first: i in 0 .. ab_effect_count() - 1. */
int ab_effect_count(void);
const ab_effect_def *ab_effect_at(int i);
const ab_effect_def *ab_effect_find(const char *name);

/* Parses "NAME:param=value,param=value,circuit=front|rear|both" (units
 * allowed in values).  Unnamed parameters keep their defaults; circuit
 * defaults to both.  Returns 0, or -1 with a message naming the bad part
 * and what is valid. */
int ab_effect_parse(const char *spec, ab_effect_inst *out, char *err, size_t errlen);

/* Writes the spec back ("lining_wear:circuit=front,extra_stroke=0.003"). */
int ab_effect_format(const ab_effect_inst *e, char *buf, size_t len);

/* Does the instance act on this node? */
int ab_effect_on_node(const ab_effect_inst *e, int node);

/* Units (model/units.c): parses "18 L", "7.427 bar", "15 mm2", "1.2e-3"
 * (a bare number is SI) for a dimension.  Returns 0, or -1 with a message
 * listing the units accepted for that dimension. */
int ab_parse_quantity(const char *text, ab_dim dim, double *si, char *err, size_t errlen);
const char *ab_dim_units(ab_dim dim);   /* "Pa, kPa, MPa, bar, mbar, psi" */
const char *ab_dim_si(ab_dim dim);      /* "Pa" */

#endif
