/* effect.h — adding an effect without editing the core: the manual.
 *
 * An effect is one C file in model/effects/ that defines one
 * `const ab_effect_def ab_effect_NAME` (CMake builds every file there; the
 * registry is the list in model/effects.c, one line per effect).  It has
 * named, documented parameters (SI inside; the user may write units:
 * "3 mm"), may add up to AB_EFFECT_MAX_STATES continuous states and
 * `n_mem` doubles of discrete memory, and hooks into the model at these
 * points, all optional.  By the hook it uses an effect is of one KIND
 * (ab_effect_kind, `airbrake effects` prints it):
 *
 * physics (what the air and the pistons do):
 *   setup(e, par)        once at ab_model_init: change vehicle parameters
 *                        (e.g. lining wear: longer stroke).
 *   node(e, m, c)        inside the right-hand side, for every pneumatic node
 *                        of the circuit(s) it is enabled on: change the
 *                        node's volume, the flow into it, the force on its
 *                        piston or its polytropic exponent; read and write
 *                        its own state derivatives.
 *   tank(e, m, circuit, p_tank, w)  inside the right-hand side, per circuit:
 *                        air leaving the circuit's supply tank, kg/s (it is
 *                        vented: the air account counts it).
 *   mass(e, m, y)        air held in its own states, kg (for the air account).
 *   valve(e, m, node, a_in, a_ex)  inside the right-hand side: the valve
 *                        seat areas feeding a node (a stuck inlet seat).
 *   charge(e, m, w)      inside the right-hand side: the compressor's
 *                        delivery while it runs (a failed compressor).
 * command:
 *   command(e, m, circuit, y, dydt, value)
 *                        the pedal command (travel 0..1 or force N) the
 *                        circuit's valve sees; may delay it through states
 *                        or through its memory (see step).
 * port:
 *   port(e, m, node, y, p) the pressure at the valve's delivery port for the
 *                        node (default: the node's own pressure), e.g. a
 *                        pipe node between valve and chamber.
 * measured output (what is measured, not the physics; moves no air):
 *   measure(e, m, ch, t, y, dydt, value)
 *                        the reading of channel ch (AB_CH_*, gauge Pa) at
 *                        time t: *value comes in as the true value (after
 *                        the measure hooks of the instances before it) and
 *                        leaves as what the sensor reports.  Called by
 *                        ab_model_output with dydt == NULL, and inside the
 *                        right-hand side with dydt != NULL (there only up
 *                        to the last measure instance with states, which
 *                        is all a state needs) so that a sensor state can
 *                        integrate the true value (sensor_lag:
 *                        dydt += (value - y) / tau; value = y).  Acts on the
 *                        channels of its circuit(s) (front circuit: front,
 *                        p22, tank_front; rear: rear, p21, control,
 *                        tank_rear), narrowed by the user's "channels=".
 *                        Without states, memory and step hook, the reading
 *                        must depend on its parameters, ch, t and *value
 *                        only: diagnose's coarse screen applies such a hook
 *                        to recorded readings (y == NULL, m any model).
 * any kind, once per step (discrete time):
 *   step(e, m, s)        at the start of every ab_model_step, before it
 *                        integrates: s->t_s, s->dt_s (the step about to be
 *                        taken), s->command (the pedal command of the step
 *                        as the valves see it without effects),
 *                        s->channel[AB_CH_*] (for measured-output effects:
 *                        the readings at t_s as they reach this instance;
 *                        NULL for the other kinds, which may call
 *                        ab_model_channels) and s->mem (its n_mem doubles
 *                        of ab_model.fx_mem, zero at init, kept across
 *                        steps: ring buffers; AB_FX_MEM doubles for all
 *                        instances, inside ab_model, addressed by offset,
 *                        so a model copied by value keeps its history;
 *                        ab_model_init refuses effects that do not fit).
 *                        The other hooks read that
 *                        memory with ab_effect_mem(m, e).  transport_delay
 *                        keeps the command history there (a true dead
 *                        time), channel_skew the readings'.
 *   init(e, m, y)        initial values of its own states, y = &m->y[e->y0]
 *                        (measure effects are initialised last, so
 *                        ab_model_channels(m, ch) gives them the true
 *                        readings at t = 0).
 *
 * The circuit an instance acts on is chosen by the user ("circuit=front");
 * parameters are per instance, so the same effect may be enabled on both
 * circuits with different values.  Hooks must be pure functions of their
 * arguments (no globals, no allocation, no I/O; only `step` writes, and only
 * its memory): ab_model_step stays deterministic, allocation-free and
 * bounded.  A measure hook must not change the physics, so measure effects
 * leave the states of the core bit for bit as they are (test_effects).
 *
 * How an effect is fitted and ranked: every parameter has a plausible range
 * [min, max] (and, where the thesis convention needs another, thesis_range
 * of the definition; fit_range where a fit should search less of it); tools
 * fit the `fit` parameters inside that range, so make it honest and state
 * its source in the doc comment.  `test_spec` is
 * the effect at its documented test size ("sensor_lag:circuit=both,
 * tau=30ms"): test_effects runs every registered effect at that size in
 * both modes (what the diagnose tests do with it: docs/effects.md, 4).
 */
#ifndef AIRBRAKE_EFFECT_H
#define AIRBRAKE_EFFECT_H

#include "model.h"
#include "units.h" /* ab_dim, ab_parse_quantity */

enum { AB_FIT_NONE = 0, AB_FIT_BOTH = 1, AB_FIT_THESIS = 2 };

/* (the field order is that of the effects' positional initialisers; 8
 * bytes of padding per row of a constant table) */
typedef struct ab_effect_param { // NOLINT(clang-analyzer-optin.performance.Padding)
    const char *name;
    ab_dim dim;
    double def, min, max;       /* SI */
    const char *doc;            /* meaning, with unit */
    int fit;                    /* AB_FIT_BOTH: fitted by `airbrake diagnose`; AB_FIT_THESIS: there in the
                                   thesis mode only; 0: held at its value (`fit --param` fits any) */
} ab_effect_param;

/* Measured channels (the pressures of ab_output, gauge Pa). */
enum {
    AB_CH_FRONT,        /* front chambers, p_front_pa   (front circuit) */
    AB_CH_REAR,         /* rear chambers, p_rear_pa     (rear) */
    AB_CH_22,           /* FBV port 22, p_22_pa         (front) */
    AB_CH_21,           /* FBV port 21, p_21_pa         (rear) */
    AB_CH_CONTROL,      /* relay control, p_control_pa  (rear) */
    AB_CH_TANK_FRONT,   /* p_tank_front_pa              (front) */
    AB_CH_TANK_REAR,    /* p_tank_rear_pa               (rear) */
    AB_CH_COUNT,
};
/* "front", "p22", ... as in "channels=" (groups: chambers, ports, tanks, all). */
extern const char *const ab_channel_names[AB_CH_COUNT];

/* What the step hook sees (see the manual above). */
typedef struct ab_step_ctx {
    double t_s, dt_s;
    double command;
    const double *channel;      /* [AB_CH_COUNT], gauge Pa */
    double *mem;                /* the instance's n_mem doubles */
} ab_step_ctx;

typedef enum ab_effect_kind {
    AB_KIND_PHYSICS, AB_KIND_COMMAND, AB_KIND_PORT, AB_KIND_MEASURE,
} ab_effect_kind;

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
    int n_mem;                  /* doubles of discrete memory (step hook), from AB_FX_MEM in all */
    const char *test_spec;      /* the effect at its documented test size, "NAME:circuit=...,p=v" */
    const double (*thesis_range)[2];  /* per parameter: [min, max] in the thesis mode where the
                                         convention needs another range; NULL: params' ranges */
    const double (*fit_range)[3];     /* per parameter: {min, max, start} of a fit where it searches
                                         less than the valid range (a 0 that means "the vehicle's" is
                                         valid, but not a size to search from); NULL or {0, 0, 0}: the
                                         valid range from the default */
    int (*setup)(const ab_effect_inst *e, ab_params *par, char *err, size_t errlen);
    void (*init)(const ab_effect_inst *e, const ab_model *m, double *y);
    void (*node)(const ab_effect_inst *e, const ab_model *m, ab_node_ctx *c);
    void (*command)(const ab_effect_inst *e, const ab_model *m, ab_circuit circuit, const double *y, double *dydt,
                    double *value);
    void (*port)(const ab_effect_inst *e, const ab_model *m, int node, const double *y, double *p);
    double (*mass)(const ab_effect_inst *e, const ab_model *m, const double *y);
    void (*tank)(const ab_effect_inst *e, const ab_model *m, ab_circuit circuit, double p_tank, double *w_out_kg_s);
    void (*measure)(const ab_effect_inst *e, const ab_model *m, int channel, double t_s, const double *y,
                    double *dydt, double *value);
    void (*step)(const ab_effect_inst *e, const ab_model *m, ab_step_ctx *s);
    /* physics, inside the right-hand side: the seat areas (C_d A, m2) of the
     * valve feeding `node` (AB_NODE_*: FBV port 22 / port 21, relay) as the
     * valve's law set them, inlet from the tank and exhaust to atmosphere;
     * may change them (a stuck seat).  The flows follow from the areas, so
     * the air account holds. */
    void (*valve)(const ab_effect_inst *e, const ab_model *m, int node, double *a_in_m2, double *a_ex_m2);
    /* physics, inside the right-hand side while the compressor runs: its
     * delivery into both tanks, kg/s (the protection valve splits it after);
     * may change it (a failed compressor).  m_charged counts what is left. */
    void (*charge)(const ab_effect_inst *e, const ab_model *m, double *w_kg_s);
} ab_effect_def;

/* The kind of an effect by its hooks: measure -> measured output, else
 * command -> command, else port -> port, else physics; and its name
 * ("physics", "command", "port", "measured output"). */
ab_effect_kind ab_effect_kind_of(const ab_effect_def *d);
const char *ab_effect_kind_name(ab_effect_kind k);

/* The range of parameter k in a mode (thesis_range where given). */
void ab_effect_param_range(const ab_effect_def *d, int k, ab_mode mode, double *min, double *max);

/* Whether diagnose fits parameter k in a mode (its `fit`), and the range a
 * fit searches for it (fit_range where given, inside the valid range). */
int ab_effect_param_fitted(const ab_effect_def *d, int k, ab_mode mode);
void ab_effect_fit_range(const ab_effect_def *d, int k, ab_mode mode, double *min, double *max);
/* Where a fit of parameter k starts: fit_range's start, else the default,
 * inside the fit range. */
double ab_effect_fit_start(const ab_effect_def *d, int k, ab_mode mode);

/* An instance's memory (read-only; the step hook gets it writable). */
static inline const double *ab_effect_mem(const ab_model *m, const ab_effect_inst *e) { return &m->fx_mem[e->mem0]; }

/* True readings of the channels at (m->t_s, m->y), gauge Pa, before any
 * measure effect: ch[AB_CH_COUNT]. */
void ab_model_channels(const ab_model *m, double *ch);

/* Does a measure instance read channel ch (its circuit and channels=)? */
int ab_effect_on_channel(const ab_effect_inst *e, int ch);

/* Sets parameter `param` of instance `inst` of a running model (fault
 * injection, fits): checks the mode's range, invalidates cached event
 * values.  0, or -1 (bad index or out of range; nothing changed).  For
 * parameters read by hooks at run time (not by setup, which ran at init). */
int ab_model_effect_set(ab_model *m, int inst, int param, double value_si);

/* Marks instance `inst` idle (1) or not (0): the model skips every hook of
 * an idle instance, so an instance kept at its neutral size for later
 * switching (the rt layer's faults) costs nothing while it is idle.  Only
 * for instances without states, memory, a step or a mass hook (they have a
 * history to keep): -1 for those, and for a bad index; nothing changed. */
int ab_model_effect_idle(ab_model *m, int inst, int idle);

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
 * allowed in values), and for measured-output effects
 * "channels=NAME+NAME..." (ab_channel_names or chambers, ports, tanks,
 * all).  Unnamed parameters keep their defaults; circuit defaults to both,
 * channels to all of the circuit's.  Returns 0, or -1 with a message naming
 * the bad part and what is valid. */
int ab_effect_parse(const char *spec, ab_effect_inst *out, char *err, size_t errlen);

/* Writes the spec back ("lining_wear:circuit=front,extra_stroke=0.003"). */
int ab_effect_format(const ab_effect_inst *e, char *buf, size_t len);

/* Does the instance act on this node? */
int ab_effect_on_node(const ab_effect_inst *e, int node);

#endif
