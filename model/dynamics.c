/* dynamics.c — vehicle, wheels, tyres, foundation brakes, modulators (dynamics.h). */
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics.h"
#include "effect.h"

/* ---- tyre ------------------------------------------------------------------ */

/* Burckhardt (1993) via Kiencke & Nielsen (2000) Table 7.1: c1, c2, c3 of a
 * car tyre on asphalt dry / wet, snow, ice. */
static const double burckhardt[AB_N_SURFACES][3] = {
    {1.2801, 23.990, 0.5200},   /* dry asphalt */
    {0.8570, 33.822, 0.3470},   /* wet asphalt */
    {0.1946, 94.129, 0.0646},   /* snow */
    {0.0500, 306.39, 0.0000},   /* ice */
};
static const char *const surface_names[AB_N_SURFACES] = {"dry", "wet", "snow", "ice"};

const char *ab_surface_name(ab_surface s) { return s >= 0 && s < AB_N_SURFACES ? surface_names[s] : "?"; }

int ab_surface_parse(const char *name, ab_surface *s)
{
    for (int i = 0; i < AB_N_SURFACES; i++)
        if (strcmp(name, surface_names[i]) == 0) { *s = (ab_surface)i; return 0; }
    return -1;
}

void ab_surface_coeffs(ab_surface s, double c[3])
{
    for (int k = 0; k < 3; k++) c[k] = burckhardt[s][k];
}

double ab_burckhardt(const double c[3], double lambda, double *dmu)
{
    double sg = lambda < 0 ? -1.0 : 1.0, l = fabs(lambda);
    if (l > 1.0) l = 1.0;   /* beyond lock (not reached in braking) */
    double e = exp(-c[1] * l);
    if (dmu) *dmu = fabs(lambda) > 1.0 ? 0.0 : c[0] * c[1] * e - c[2];
    return sg * (c[0] * (1.0 - e) - c[2] * l);
}

double ab_burckhardt_peak(const double c[3], double *lambda_peak)
{
    /* d mu / d lambda = c1 c2 exp(-c2 l) - c3 = 0 */
    double l = 1.0;
    if (c[2] > 0.0 && c[0] * c[1] > c[2]) l = fmin(1.0, log(c[0] * c[1] / c[2]) / c[1]);
    if (lambda_peak) *lambda_peak = l;
    return ab_burckhardt(c, l, NULL);
}

/* ---- brake ----------------------------------------------------------------- */

double ab_pushrod_force(const ab_chamber_params *c, double p_gauge_pa, double x_m)
{
    if (!(p_gauge_pa > 0.0)) return 0.0;
    return fmax(0.0, p_gauge_pa * c->area_m2 - c->preload_n - c->spring_n_m * fmax(0.0, x_m));
}

double ab_brake_torque(const ab_brake_params *b, double f_rod_total_n)
{
    double f_act = fmax(0.0, f_rod_total_n - b->threshold_n) * b->lever_ratio * b->efficiency;
    return b->brake_factor * f_act * b->radius_m;
}

/* ---- the layer --------------------------------------------------------------- */

void ab_dyn_input_from(ab_dyn_input *in, const ab_output *o)
{
    memset(in, 0, sizeof *in);
    in->p_front_pa = o->p_front_pa;
    in->p_rear_pa = o->p_rear_pa;
    in->x_front_m = o->x_front_m;
    in->x_rear_m = o->x_rear_m;
}

static int axle_of(int w) { return w >= AB_WHEEL_RL; }
static const ab_brake_params *brake_of(const ab_dyn *d, int w) { return axle_of(w) ? &d->par.rear : &d->par.front; }
static double inertia_of(const ab_dyn *d, int w)
{
    return axle_of(w) ? d->par.wheel_inertia_rear_kgm2 : d->par.wheel_inertia_front_kgm2;
}

static double mod_volume(const ab_dyn *d, int w)
{
    return brake_of(d, w)->chambers_per_wheel * d->ch[axle_of(w)].volume_max_m3;
}

int ab_dyn_init(ab_dyn *d, const ab_dyn_params *dp, const ab_params *par, const ab_model *m, double v0_m_s,
                char *err, size_t errlen)
{
    if (!dp->present) {
        snprintf(err, errlen, "vehicle %s has no vehicle dynamics (give [vehicle_dynamics], [front_brake], "
                 "[rear_brake] and [road] in its file, or base it on serial or prototype)", par->name);
        return -1;
    }
    if (!(v0_m_s >= 0.0 && v0_m_s <= 70.0)) {
        snprintf(err, errlen, "initial speed %g m/s is out of range (valid: 0 .. 70 m/s = 252 km/h)", v0_m_s);
        return -1;
    }
    const ab_chamber_params *ch[2] = {&par->front, &par->rear};
    const ab_brake_params *br[2] = {&dp->front, &dp->rear};
    static const char *const nm[2] = {"front", "rear"};
    for (int a = 0; a < 2; a++) {
        if (fabs(2.0 * br[a]->chambers_per_wheel - ch[a]->count) > 1e-9) {
            snprintf(err, errlen, "%s_brake.chambers_per_wheel = %g does not match %s_chamber.count = %g "
                     "(two wheels per axle: count must be 2 x chambers_per_wheel)", nm[a], br[a]->chambers_per_wheel,
                     nm[a], ch[a]->count);
            return -1;
        }
    }
    if (!(dp->cog_to_front_m < dp->wheelbase_m)) {
        snprintf(err, errlen, "vehicle_dynamics.cog_to_front = %g m must be less than the wheelbase %g m",
                 dp->cog_to_front_m, dp->wheelbase_m);
        return -1;
    }
    if (!(dp->mu_peak >= 0.0 && dp->mu_peak <= 1.5)) {
        snprintf(err, errlen, "peak friction %g is out of range (valid: 0 = surface's own, or 0.01 .. 1.5)", dp->mu_peak);
        return -1;
    }
    memset(d, 0, sizeof *d);
    d->par = *dp;
    d->ch[0] = par->front;
    d->ch[1] = par->rear;
    d->gas = m->gas;
    d->p_atm = par->atm_pa;
    d->v = v0_m_s;
    d->stopped = v0_m_s <= 0.0;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        d->omega[w] = v0_m_s / dp->wheel_radius_m;
        int left = w == AB_WHEEL_FL || w == AB_WHEEL_RL;
        ab_surface_coeffs((ab_surface)(int)(left ? dp->surface_left : dp->surface_right), d->coef[w]);
        double k = dp->truck_scale;
        if (dp->mu_peak > 0.0) k = dp->mu_peak / ab_burckhardt_peak(d->coef[w], NULL);
        d->coef[w][0] *= k;
        d->coef[w][2] *= k;
        d->mu_lock[w] = ab_burckhardt(d->coef[w], 1.0, NULL);   /* sliding (locked) friction */
        d->p_wheel[w] = d->p_atm;
    }
    for (int a = 0; a < 2; a++)
        d->core_air0_kg[a] = ab_model_chamber_air_kg(m, a);
    ab_dyn_step(d, &(ab_dyn_input){0}, 0.0);   /* fills the outputs at t = 0 without moving */
    return 0;
}

/* Axle loads for a retarding force at the ground (see dynamics.h). */
static void axle_loads(const ab_dyn *d, double f_ret, double *nf, double *nr)
{
    const ab_dyn_params *p = &d->par;
    double cth = 1.0 / sqrt(1.0 + p->grade * p->grade);
    double wgt = p->mass_kg * AB_DYN_G * cth;
    double f = (wgt * (p->wheelbase_m - p->cog_to_front_m) + f_ret * p->cog_height_m) / p->wheelbase_m;
    f = fmin(fmax(f, 0.0), wgt);
    *nf = f;
    *nr = wgt - f;
}

/* Modulator solenoids: a command takes effect delay_s after it was given. */
static void solenoids(ab_dyn *d, const ab_dyn_input *in)
{
    for (int w = 0; w < AB_N_WHEELS; w++) {
        for (int k = 0; k < 2; k++) {
            unsigned bit = 1u << k;
            if ((in->solenoid[w] & bit) != (d->sol_cmd[w] & bit)) d->sol_due[w][k] = d->t_s + d->par.mod_delay_s;
            if ((d->sol_act[w] & bit) != (in->solenoid[w] & bit) && d->t_s >= d->sol_due[w][k] - 1e-12)
                d->sol_act[w] = (d->sol_act[w] & ~bit) | (in->solenoid[w] & bit);
        }
        d->sol_cmd[w] = in->solenoid[w];
    }
}

/* One sub-step of length h. p_axle: gauge pressure per axle after a failure. */
static void substep(ab_dyn *d, const ab_dyn_input *in, const double p_axle[2], double h)
{
    const ab_dyn_params *p = &d->par;
    double r = p->wheel_radius_m;
    double nf, nr;
    axle_loads(d, d->f_ret, &nf, &nr);
    double xs[2] = {in->x_front_m, in->x_rear_m};
    double sum_f = 0.0, t_total = 0.0, hold = 0.0;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        int a = axle_of(w);
        const ab_brake_params *b = brake_of(d, w);
        /* pressure the wheel's chambers see */
        double pg = p_axle[a];
        if (d->modulators_on) {
            double pa = p_axle[a] + d->p_atm, pw = d->p_wheel[w];
            double cd = p->mod_discharge_coeff, w_in = 0.0, w_ex = 0.0, vol = mod_volume(d, w);
            int inlet = !(d->sol_act[w] & AB_MOD_HOLD);
            if (inlet)
                w_in = ab_orifice_flow(&d->gas, cd * p->mod_inlet_area_m2, pa, pw, NULL);
            if (d->sol_act[w] & AB_MOD_EXHAUST)
                w_ex = ab_orifice_flow(&d->gas, cd * p->mod_exhaust_area_m2, pw, d->p_atm, NULL);
            /* isothermal node: dp/dt = R T w / V; the step is limited so it cannot overshoot the upstream */
            double dp = d->gas.rt * (w_in - w_ex) / vol * h;
            double lo = fmin(pw, (d->sol_act[w] & AB_MOD_EXHAUST) ? d->p_atm : pa), hi = fmax(pw, pa);
            d->p_wheel[w] = fmin(fmax(pw + dp, lo), hi);
            /* the node's gain, split: the exhaust's flow as computed, the inlet the rest (the
             * limit acts on the valve that is open: the inlet, or the exhaust alone), so
             * inlets - exhausts = the nodes' air exactly */
            double dm = (d->p_wheel[w] - pw) * vol / d->gas.rt, m_ex = inlet ? w_ex * h : -dm;
            d->mod_dump_kg[a] += m_ex;
            d->mod_in_kg[a] += dm + m_ex;
            pg = d->p_wheel[w] - d->p_atm;
        }
        double t_cap = ab_brake_torque(b, b->chambers_per_wheel * ab_pushrod_force(&d->ch[a], pg, xs[a]));
        double n = 0.5 * (a ? nr : nf);
        double j = inertia_of(d, w), om = d->omega[w], f, slip;
        d->out.w[w].torque_nm = t_cap;
        d->out.w[w].normal_n = n;
        d->out.w[w].p_pa = pg;
        if (d->stopped) {
            d->omega[w] = 0.0;
            d->out.w[w].force_n = 0.0;
            d->out.w[w].slip = 0.0;
            d->out.w[w].locked = 0;
            continue;
        }
        double vd = fmax(d->v, AB_DYN_V_EPS);
        double mu_lock = d->mu_lock[w];
        if (d->locked[w] && t_cap < mu_lock * n * r) d->locked[w] = 0;   /* the brake lets go */
        double t_b = 0.0;
        if (d->locked[w]) {
            slip = 1.0;
            f = mu_lock * n;
            om = 0.0;
        } else {
            double dmu;
            slip = (d->v - om * r) / vd;
            f = ab_burckhardt(d->coef[w], slip, &dmu) * n;
            /* a standing wheel's brake holds any torque up to T_cap (dynamics.h) */
            t_b = om > 0.0 ? t_cap : fmin(t_cap, fmax(f * r, 0.0));
            double rhs = (f * r - t_b) / j;
            double dfdom = -fmax(dmu, 0.0) * n * r / vd;           /* d F / d omega, stiff part */
            double jac = dfdom * r / j;
            double om1 = om + h * rhs / (1.0 - h * jac);
            if (om1 <= 0.0) {
                om1 = 0.0;
                if (t_cap >= mu_lock * n * r) d->locked[w] = 1;   /* lock: stays until the torque falls */
            } else {
                /* the force of the linearly implicit step, F(omega_1): the one the wheel saw, so the
                 * body gets it too (with F(omega_0) free rolling would be biased by 1 - h jac) */
                f += dfdom * (om1 - om);
            }
            /* brake work over the sub-step at the mean speed */
            d->w_brake += t_b * 0.5 * (om + om1) * h;
            om = om1;
        }
        d->omega[w] = om;
        d->w_slip += f * (d->v - om * r) * h;
        sum_f += f;
        t_total += t_b;
        hold += om > 0.0 ? 0.0 : fmin(t_cap / r, mu_lock * n);   /* static: brake or tyre, the weaker */
        d->out.w[w].force_n = f;
        d->out.w[w].slip = slip;
        d->out.w[w].locked = d->locked[w];
    }
    (void)t_total;
    d->out.n_front_n = nf;
    d->out.n_rear_n = nr;
    if (d->stopped) { d->a = 0.0; d->f_ret = 0.0; return; }
    double cth = 1.0 / sqrt(1.0 + p->grade * p->grade), sth = p->grade * cth;
    double f_roll = p->rolling_resistance * p->mass_kg * AB_DYN_G * cth;
    double f_grade = p->mass_kg * AB_DYN_G * sth;
    double acc = -(sum_f + f_roll + f_grade) / p->mass_kg;
    double v1 = d->v + h * acc, hh = h;
    if (v1 <= 0.0 && acc < 0.0) {   /* the stop, located inside the sub-step */
        hh = d->v / -acc;
        v1 = 0.0;
        d->stopped = 1;
    } else if (acc >= 0.0 && v1 < AB_DYN_V_HOLD && hold >= -f_grade - f_roll) {
        /* standstill on a downhill grade: below AB_DYN_V_HOLD the slip floor makes the tyres a
         * viscous drag that balances the grade at a creep of mm/s and never stops; the body is
         * not slowing (acc >= 0) and the standing wheels can hold it, so it stops here; its
         * remaining kinetic energy (< m V_HOLD^2 / 2) goes to the brakes' account */
        d->w_brake += 0.5 * p->mass_kg * v1 * v1;
        hh = 0.0;
        v1 = 0.0;
        d->stopped = 1;
    }
    double ds = 0.5 * (d->v + v1) * hh;
    d->s += ds;
    d->w_roll += f_roll * ds;
    d->w_grade += f_grade * ds;
    d->v = v1;
    d->a = acc;
    d->f_ret = sum_f + f_roll;
    if (d->stopped)
        for (int w = 0; w < AB_N_WHEELS; w++) { d->omega[w] = 0.0; d->locked[w] = 0; }
}

int ab_dyn_step(ab_dyn *d, const ab_dyn_input *in, double dt_s)
{
    if (!(dt_s >= 0.0 && dt_s <= AB_MAX_DT_S)) return -1;
    double p_axle[2] = {in->p_front_pa, in->p_rear_pa};
    if (d->failed_axle == 1) p_axle[0] = 0.0;
    if (d->failed_axle == 2) p_axle[1] = 0.0;
    int n = dt_s > 0.0 ? (int)ceil(dt_s / d->par.substep_s - 1e-9) : 0;
    if (n > AB_DYN_MAX_SUBSTEPS) n = AB_DYN_MAX_SUBSTEPS;
    if (dt_s == 0.0) substep(d, in, p_axle, 0.0);
    for (int k = 0; k < n; k++) {
        solenoids(d, in);
        substep(d, in, p_axle, dt_s / n);
        d->t_s += dt_s / n;
    }
    ab_dyn_output *o = &d->out;
    o->t_s = d->t_s;
    o->v_m_s = d->v;
    o->a_m_s2 = d->a;
    o->s_m = d->s;
    o->stopped = d->stopped;
    double ek = 0.5 * d->par.mass_kg * d->v * d->v;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        o->w[w].omega_rad_s = d->omega[w];
        o->w[w].speed_m_s = d->omega[w] * d->par.wheel_radius_m;
        ek += 0.5 * inertia_of(d, w) * d->omega[w] * d->omega[w];
        if (d->stopped) o->w[w].slip = 0.0;
    }
    o->e_kin_j = ek;
    o->w_brake_j = d->w_brake;
    o->w_slip_j = d->w_slip;
    o->w_roll_j = d->w_roll;
    o->w_grade_j = d->w_grade;
    return 0;
}

void ab_dyn_output_get(const ab_dyn *d, ab_dyn_output *o) { *o = d->out; }

double ab_dyn_modulator_air_kg(const ab_dyn *d, int axle)
{
    double m = 0.0;
    for (int w = 0; w < AB_N_WHEELS; w++)
        if (axle_of(w) == axle)
            m += d->p_wheel[w] * mod_volume(d, w) / d->gas.rt;
    return m;
}

void ab_dyn_modulator_draw(ab_dyn *d, const double core_air_kg[2], double draw_kg[2])
{
    for (int a = 0; a < 2; a++) {
        double x = d->mod_in_kg[a] - (core_air_kg[a] - d->core_air0_kg[a]); /* X (dynamics.h) */
        draw_kg[a] = d->modulators_on && x > d->mod_drawn_kg[a] ? x - d->mod_drawn_kg[a] : 0.0;
        d->mod_drawn_kg[a] += draw_kg[a];
    }
}

/* ---- parameters ---------------------------------------------------------------- */

typedef enum kind { K_DIM, K_INERTIA, K_PERCENT, K_ACTUATION, K_SURFACE } kind;

typedef struct dyn_key {
    const char *section, *key;
    kind kind;
    ab_dim dim;
    size_t off;
    double min, max;
    const char *doc;
} dyn_key;

#define F(field) offsetof(ab_dyn_params, field)
/* NOLINTBEGIN(bugprone-macro-parentheses) */
#define BRAKE(sec, f) \
    {sec, "type", K_ACTUATION, AB_DIM_NONE, F(f.type), 0, 2, "disc, scam or wedge"}, \
    {sec, "chambers_per_wheel", K_DIM, AB_DIM_COUNT, F(f.chambers_per_wheel), 1, 4, "chambers acting on one wheel"}, \
    {sec, "lever_ratio", K_DIM, AB_DIM_NONE, F(f.lever_ratio), 0.5, 40, "actuation ratio i"}, \
    {sec, "efficiency", K_DIM, AB_DIM_NONE, F(f.efficiency), 0.3, 1, "mechanical efficiency eta"}, \
    {sec, "brake_factor", K_DIM, AB_DIM_NONE, F(f.brake_factor), 0.1, 10, "brake factor C*"}, \
    {sec, "radius", K_DIM, AB_DIM_LENGTH, F(f.radius_m), 0.05, 0.4, "effective friction radius"}, \
    {sec, "threshold", K_DIM, AB_DIM_FORCE, F(f.threshold_n), 0, 5000, "push-rod force before torque builds"}
static const dyn_key keys[] = {
    {"vehicle_dynamics", "mass", K_DIM, AB_DIM_MASS, F(mass_kg), 1000, 60000, "vehicle mass"},
    {"vehicle_dynamics", "cog_height", K_DIM, AB_DIM_LENGTH, F(cog_height_m), 0.3, 3, "centre-of-gravity height"},
    {"vehicle_dynamics", "wheelbase", K_DIM, AB_DIM_LENGTH, F(wheelbase_m), 1.5, 8, "wheelbase"},
    {"vehicle_dynamics", "cog_to_front", K_DIM, AB_DIM_LENGTH, F(cog_to_front_m), 0.1, 8, "CoG behind the front axle"},
    {"vehicle_dynamics", "wheel_radius", K_DIM, AB_DIM_LENGTH, F(wheel_radius_m), 0.2, 0.8, "rolling radius"},
    {"vehicle_dynamics", "wheel_inertia_front", K_INERTIA, AB_DIM_NONE, F(wheel_inertia_front_kgm2), 0.5, 200,
     "per axle side, kg*m2"},
    {"vehicle_dynamics", "wheel_inertia_rear", K_INERTIA, AB_DIM_NONE, F(wheel_inertia_rear_kgm2), 0.5, 200,
     "per axle side, kg*m2"},
    {"vehicle_dynamics", "rolling_resistance", K_DIM, AB_DIM_NONE, F(rolling_resistance), 0, 0.05, "coefficient f_r"},
    {"vehicle_dynamics", "grade", K_PERCENT, AB_DIM_NONE, F(grade), -0.3, 0.3, "road grade, % (+ = uphill)"},
    {"vehicle_dynamics", "substep", K_DIM, AB_DIM_TIME, F(substep_s), 1e-5, 1e-3, "longest sub-step"},
    BRAKE("front_brake", front),
    BRAKE("rear_brake", rear),
    {"road", "surface_left", K_SURFACE, AB_DIM_NONE, F(surface_left), 0, 3, "dry, wet, snow or ice"},
    {"road", "surface_right", K_SURFACE, AB_DIM_NONE, F(surface_right), 0, 3, "dry, wet, snow or ice"},
    {"road", "truck_scale", K_DIM, AB_DIM_NONE, F(truck_scale), 0.3, 1.2, "truck tyre mu / car tyre mu"},
    {"road", "mu_peak", K_DIM, AB_DIM_NONE, F(mu_peak), 0, 1.5,
     "peak friction both sides are rescaled to, 0 = the surfaces' own (optional)"},
    {"modulator", "inlet_area", K_DIM, AB_DIM_AREA, F(mod_inlet_area_m2), 1e-6, 3e-4, "hold (inlet) valve area"},
    {"modulator", "exhaust_area", K_DIM, AB_DIM_AREA, F(mod_exhaust_area_m2), 1e-6, 3e-4, "exhaust valve area"},
    {"modulator", "discharge_coeff", K_DIM, AB_DIM_NONE, F(mod_discharge_coeff), 0.1, 1, "C_d of both valves"},
    {"modulator", "delay", K_DIM, AB_DIM_TIME, F(mod_delay_s), 0, 0.1, "solenoid switching delay"},
};
/* NOLINTEND(bugprone-macro-parentheses) */
#undef BRAKE
#undef F
enum { N_KEYS = sizeof keys / sizeof keys[0] };
static const char *const sections[] = {"vehicle_dynamics", "front_brake", "rear_brake", "road", "modulator"};

void ab_dyn_params_clear(ab_dyn_params *dp)
{
    memset(dp, 0, sizeof *dp);
    dp->mod_inlet_area_m2 = 40e-6;     /* ~7 mm bore, typical ABS modulator (WABCO 472 195 class) */
    dp->mod_exhaust_area_m2 = 60e-6;
    dp->mod_discharge_coeff = 0.7;     /* as the FBV and relay (Selvaraj et al. 2014) */
    dp->mod_delay_s = 0.015;           /* solenoid switching, 10-20 ms */
}

int ab_dyn_is_section(const char *section)
{
    for (size_t i = 0; i < sizeof sections / sizeof sections[0]; i++)
        if (strcmp(section, sections[i]) == 0) return 1;
    return 0;
}

static const dyn_key *find_key(const char *section, const char *key)
{
    for (int i = 0; i < N_KEYS; i++)
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].key, key) == 0) return &keys[i];
    return NULL;
}

/* A number followed by `unit` (or by nothing). */
static int number_with(const char *value, const char *unit, double *v)
{
    char *end = NULL;
    *v = strtod(value, &end);
    if (end == value) return -1;
    while (*end == ' ') end++;
    if (*end && strcmp(end, unit) != 0) return -1;
    return isfinite(*v) ? 0 : -1;
}

static int parse_value(const dyn_key *k, const char *value, double *v, char *err, size_t errlen)
{
    char e2[256];
    ab_actuation act;
    ab_surface su;
    switch (k->kind) {
    case K_INERTIA:
        if (number_with(value, "kg*m2", v)) { snprintf(err, errlen, "%s.%s: '%s' is not a moment of inertia (valid: e.g. 20 kg*m2)", k->section, k->key, value); return -1; }
        break;
    case K_PERCENT:
        if (number_with(value, "%", v)) { snprintf(err, errlen, "%s.%s: '%s' is not a grade (valid: e.g. 2 %%, + = uphill)", k->section, k->key, value); return -1; }
        *v /= 100.0;
        break;
    case K_ACTUATION:
        if (strcmp(value, "disc") == 0) act = AB_ACT_DISC;
        else if (strcmp(value, "scam") == 0) act = AB_ACT_SCAM;
        else if (strcmp(value, "wedge") == 0) act = AB_ACT_WEDGE;
        else { snprintf(err, errlen, "%s.%s: '%s' is not a brake type (valid: disc, scam, wedge)", k->section, k->key, value); return -1; }
        *v = act;
        return 0;
    case K_SURFACE:
        if (ab_surface_parse(value, &su)) { snprintf(err, errlen, "%s.%s: '%s' is not a surface (valid: dry, wet, snow, ice)", k->section, k->key, value); return -1; }
        *v = su;
        return 0;
    case K_DIM:
        if (ab_parse_quantity(value, k->dim, v, e2, sizeof e2)) { snprintf(err, errlen, "%s.%s: %s", k->section, k->key, e2); return -1; }
        break;
    }
    if (!(*v >= k->min && *v <= k->max)) {
        snprintf(err, errlen, "%s.%s: %g is out of range (valid: %g .. %g %s)", k->section, k->key,
                 k->kind == K_PERCENT ? 100.0 * *v : *v, k->kind == K_PERCENT ? 100.0 * k->min : k->min,
                 k->kind == K_PERCENT ? 100.0 * k->max : k->max,
                 k->kind == K_PERCENT ? "%" : k->kind == K_INERTIA ? "kg*m2" : ab_dim_si(k->dim));
        return -1;
    }
    return 0;
}

int ab_dyn_check_key(const char *section, const char *key, const char *value, char *err, size_t errlen)
{
    const dyn_key *k = find_key(section, key);
    if (!k) {
        char list[400] = "";
        size_t used = 0;
        for (int i = 0; i < N_KEYS; i++) {
            if (strcmp(keys[i].section, section) != 0) continue;
            int w = snprintf(list + used, sizeof list - used, "%s%s", used ? ", " : "", keys[i].key);
            if (w < 0 || (size_t)w >= sizeof list - used) break;
            used += (size_t)w;
        }
        snprintf(err, errlen, "unknown key %s.%s (valid: %s)", section, key, list);
        return -1;
    }
    double v;
    return parse_value(k, value, &v, err, errlen);
}

/* ---- loading: the vehicle file, read a second time for these sections ---- */

extern const char *const ab_builtin_vehicle_names[];
extern const char *const ab_builtin_vehicle_texts[];
extern const int ab_builtin_vehicle_count;

typedef struct lctx {
    ab_dyn_params *dp;
    const char *source;
    int depth, nkeys, has_base, failed, is_file;
    unsigned char seen[N_KEYS];
    char *err;
    size_t errlen;
} lctx;

static int load_dyn(const char *name_or_path, ab_dyn_params *dp, int depth, char *err, size_t errlen);

static int lhandler(void *user, const char *section, const char *name, const char *value)
{
    lctx *c = user;
    if (c->failed) return 1;
    c->nkeys++;
    if (strcmp(section, "vehicle") == 0 && strcmp(name, "base") == 0 && c->nkeys == 1) {
        char path[1024], e2[512];
        const char *slash = strrchr(c->source, '/');
        int builtin = 0;
        for (int i = 0; i < ab_builtin_vehicle_count; i++)
            if (strcmp(ab_builtin_vehicle_names[i], value) == 0) builtin = 1;
        if (!builtin && value[0] != '/' && slash && c->is_file)
            snprintf(path, sizeof path, "%.*s/%s", (int)(slash - c->source), c->source, value);
        else
            snprintf(path, sizeof path, "%s", value);
        if (c->depth >= 4 || load_dyn(path, c->dp, c->depth + 1, e2, sizeof e2)) {
            snprintf(c->err, c->errlen, "%s: vehicle.base = %s: %s", c->source, value, c->depth >= 4 ? "nested too deep" : e2);
            c->failed = 1;
        }
        c->has_base = 1;
        return 1;
    }
    if (!ab_dyn_is_section(section)) return 1;
    const dyn_key *k = find_key(section, name);
    char e2[400];
    double v;
    if (!k) {
        ab_dyn_check_key(section, name, value, e2, sizeof e2);
        snprintf(c->err, c->errlen, "%s: %s", c->source, e2);
        c->failed = 1;
        return 1;
    }
    if (c->seen[k - keys]) {
        snprintf(c->err, c->errlen, "%s: %s.%s is given twice", c->source, section, name);
        c->failed = 1;
        return 1;
    }
    c->seen[k - keys] = 1;
    if (parse_value(k, value, &v, e2, sizeof e2)) {
        snprintf(c->err, c->errlen, "%s: %s", c->source, e2);
        c->failed = 1;
        return 1;
    }
    *(double *)(void *)((char *)c->dp + k->off) = v;
    return 1;
}

static int parse_dyn(const char *text, FILE *f, const char *source, ab_dyn_params *dp, int depth, char *err,
                     size_t errlen)
{
    lctx c = {.dp = dp, .source = source, .depth = depth, .is_file = f != NULL, .err = err, .errlen = errlen};
    ab_dyn_params_clear(dp);
    int rc = text ? ini_parse_string(text, lhandler, &c) : ini_parse_file(f, lhandler, &c);
    if (c.failed) return -1;
    if (rc != 0) {
        snprintf(err, errlen, "%s:%d: cannot parse", source, rc);
        return -1;
    }
    int any = 0;
    for (int i = 0; i < N_KEYS; i++) any |= c.seen[i];
    if (any) dp->present = 1;
    if (!c.has_base && any) {
        for (int i = 0; i < N_KEYS; i++) {
            if (!c.seen[i] && strcmp(keys[i].section, "modulator") != 0 &&
                keys[i].off != offsetof(ab_dyn_params, mu_peak)) {
                snprintf(err, errlen, "%s: %s.%s is missing (a file without vehicle.base that gives vehicle dynamics "
                         "must give every key of [vehicle_dynamics], [front_brake], [rear_brake] and [road])", source,
                         keys[i].section, keys[i].key);
                return -1;
            }
        }
    }
    return 0;
}

static int load_dyn(const char *name_or_path, ab_dyn_params *dp, int depth, char *err, size_t errlen)
{
    for (int i = 0; i < ab_builtin_vehicle_count; i++) {
        if (strcmp(ab_builtin_vehicle_names[i], name_or_path) == 0) {
            char src[96];
            snprintf(src, sizeof src, "vehicles/%s.ini", name_or_path);
            return parse_dyn(ab_builtin_vehicle_texts[i], NULL, src, dp, depth, err, errlen);
        }
    }
    FILE *f = fopen(name_or_path, "r");
    if (!f) {
        snprintf(err, errlen, "vehicle '%s': not a built-in vehicle and not a readable file", name_or_path);
        return -1;
    }
    int rc = parse_dyn(NULL, f, name_or_path, dp, depth, err, errlen);
    fclose(f);
    return rc;
}

int ab_dyn_load(const char *name_or_path, ab_dyn_params *dp, char *err, size_t errlen)
{
    return load_dyn(name_or_path, dp, 0, err, errlen);
}
