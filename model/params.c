/* params.c — defaults (thesis vehicle 1), parameter table and checks. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "params.h"

#define F(field) offsetof(ab_params, field)
#define PI 3.14159265358979323846

/* The macros below take field names, which cannot be parenthesised. */
/* NOLINTBEGIN(bugprone-macro-parentheses) */
const ab_param_def ab_param_table[] = {
    {"supply", "pressure", AB_DIM_PRESSURE, F(supply_pa), 1e5, 2e6, "compressor cut-in pressure, gauge (P_S)"},
    {"supply", "tank_volume_front", AB_DIM_VOLUME, F(tank_volume_front_m3), 1e-3, 0.2, "front supply tank (V_S_f)"},
    {"supply", "tank_volume_rear", AB_DIM_VOLUME, F(tank_volume_rear_m3), 1e-3, 0.2, "rear supply tank (V_S_r)"},
#define CHAMBER(sec, f) \
    {sec, "count", AB_DIM_COUNT, F(f.count), 1, 8, "chambers on the axle (n)"}, \
    {sec, "mass", AB_DIM_MASS, F(f.mass_kg), 0.05, 20, "diaphragm + push rod mass (m)"}, \
    {sec, "damping", AB_DIM_DAMPING, F(f.damping_ns_m), 0, 1000, "viscous friction (b)"}, \
    {sec, "spring_rate", AB_DIM_STIFFNESS, F(f.spring_n_m), 0, 1e5, "return spring rate (k)"}, \
    {sec, "preload", AB_DIM_FORCE, F(f.preload_n), 0, 5000, "return spring pre-load (F_PL)"}, \
    {sec, "load", AB_DIM_FORCE, F(f.load_n), 0, 5000, "foundation-brake load while x > 0 (F_load)"}, \
    {sec, "area", AB_DIM_AREA, F(f.area_m2), 1e-3, 0.05, "diaphragm area (A_b); Type 12 = 0.00774 m2, Type 24 = 0.0155 m2"}, \
    {sec, "stroke_max", AB_DIM_LENGTH, F(f.stroke_max_m), 1e-3, 0.1, "push-rod hard stop (x_max)"}, \
    {sec, "volume0", AB_DIM_VOLUME, F(f.volume0_m3), 1e-5, 5e-3, "chamber volume at x = 0 (V_0)"}, \
    {sec, "volume_max", AB_DIM_VOLUME, F(f.volume_max_m3), 1e-6, 1e-2, "chamber volume at x_max (V_max, Boyle balance)"}
    CHAMBER("front_chamber", front),
    CHAMBER("rear_chamber", rear),
#undef CHAMBER
    {"fbv", "orifice_area", AB_DIM_AREA, F(fbv.orifice_area_m2), 1e-6, 3e-4, "orifice area at full pedal (A_v)"},
    {"fbv", "discharge_coeff", AB_DIM_NONE, F(fbv.discharge_coeff), 0.1, 1.0, "discharge coefficient (C_d)"},
    {"fbv", "predominance", AB_DIM_PRESSURE, F(fbv.predominance_pa), 0, 2e5,
     "front circuit lag behind port 21 (P_FBV), gauge"},
    {"fbv", "actuation_time", AB_DIM_TIME, F(fbv.actuation_time_s), 0, 1.0,
     "pedal actuation time of the thesis's application (t_delay)"},
    {"fbv", "inlet_area", AB_DIM_AREA, F(fbv.inlet_area_m2), 1e-6, 3e-4,
     "inlet seat area, fully open (physical mode; orifice_area is the thesis mode's)"},
    {"fbv", "exhaust_area", AB_DIM_AREA, F(fbv.exhaust_area_m2), 1e-6, 3e-4,
     "exhaust area, fully open (physical mode)"},
    {"fbv", "band", AB_DIM_PRESSURE, F(fbv.band_pa), 1e3, 2e5,
     "pressure error that opens a seat fully (physical mode)"},
    {"fbv", "port_volume", AB_DIM_VOLUME, F(fbv.port_volume_m3), 1e-5, 1e-3,
     "delivery chamber of each port inside the valve (physical mode)"},
    {"relay", "mass", AB_DIM_MASS, F(relay.mass_kg), 0.02, 2, "relay piston mass (m_rv)"},
    {"relay", "damping", AB_DIM_DAMPING, F(relay.damping_ns_m), 0, 200, "viscous friction (b_rv)"},
    {"relay", "spring_rate", AB_DIM_STIFFNESS, F(relay.spring_n_m), 0, 1e5, "return spring rate (k_rv)"},
    {"relay", "preload", AB_DIM_FORCE, F(relay.preload_n), 0, 1000, "return spring pre-load (F_PL_rv)"},
    {"relay", "stroke_max", AB_DIM_LENGTH, F(relay.stroke_max_m), 1e-4, 0.02, "piston hard stop (x_max_rv)"},
    {"relay", "piston_area", AB_DIM_AREA, F(relay.piston_area_m2), 1e-4, 0.05, "piston area (A_rv)"},
    {"relay", "volume0", AB_DIM_VOLUME, F(relay.volume0_m3), 0, 1e-3, "control chamber volume at x_rv = 0 (V_0_rv)"},
    {"relay", "orifice_area", AB_DIM_AREA, F(relay.orifice_area_m2), 1e-6, 5e-4, "supply orifice area (A_v_rv)"},
    {"relay", "discharge_coeff", AB_DIM_NONE, F(relay.discharge_coeff), 0.1, 1.0, "discharge coefficient (C_d_rv)"},
    {"relay", "threshold", AB_DIM_PRESSURE, F(relay.threshold_pa), 0, 2e6,
     "control pressure opening the supply orifice (P_th_rv), gauge (thesis mode)"},
    {"relay", "inlet_area", AB_DIM_AREA, F(relay.inlet_area_m2), 1e-6, 5e-4,
     "supply seat area, fully open (physical mode; orifice_area is the thesis mode's)"},
    {"relay", "crack", AB_DIM_PRESSURE, F(relay.crack_pa), 0, 1e5, "delivery = control - crack (physical mode)"},
    {"relay", "exhaust_area", AB_DIM_AREA, F(relay.exhaust_area_m2), 1e-6, 5e-4,
     "exhaust area, fully open (physical mode)"},
    {"relay", "band", AB_DIM_PRESSURE, F(relay.band_pa), 1e3, 2e5,
     "pressure error that opens a seat fully (physical mode)"},
    {"relay", "port_volume", AB_DIM_VOLUME, F(relay.port_volume_m3), 1e-5, 1e-3,
     "delivery chamber (port 2) inside the valve (physical mode)"},
#define LINE(sec, f, what)                                                                                              \
    {sec, "diameter", AB_DIM_LENGTH, F(f.diameter_m), 2e-3, 0.02, "inner diameter" what},                               \
        {sec, "length", AB_DIM_LENGTH, F(f.length_m), 0.1, 50, "length of one pipe"},                                   \
        {sec, "count", AB_DIM_COUNT, F(f.count), 1, 8, "identical pipes in parallel (physical mode)"},                  \
        {sec, "k_minor", AB_DIM_NONE, F(f.k_minor), 0, 50, "minor losses of the fittings, whole line (physical mode)"}, \
        {sec,                                                                                                           \
         "roughness",                                                                                                   \
         AB_DIM_LENGTH,                                                                                                 \
         F(f.roughness_m),                                                                                              \
         0,                                                                                                             \
         1e-3,                                                                                                          \
         "wall roughness (0: smooth PA / copper tube; commercial steel 0.045 mm, Moody)"},                              \
    {                                                                                                                   \
        sec, "segments", AB_DIM_COUNT, F(f.segments), 1, AB_LINE_MAX_SEGMENTS,                                          \
            "pressure nodes along the line (physical mode)"                                                             \
    }
    LINE("control_line", control_line, " (d_cl); length FBV port 21 -> relay port 4 (L_cl)"),
    LINE("front_line", front_line, "; FBV port 22 -> front chambers"),
    LINE("rear_line", rear_line, "; relay port 2 -> rear chambers"),
#undef LINE
#define PIPE(key, i, what) \
    {"pipes", key "_diameter", AB_DIM_LENGTH, F(pipes[i].diameter_m), 1e-3, 0.05, "inner diameter, " what}, \
    {"pipes", key "_length", AB_DIM_LENGTH, F(pipes[i].length_m), 0, 100, "total length, " what}
    PIPE("d8x1", AB_PIPE_8X1, "tube 8x1 (d8, L8)"),
    PIPE("d10x1", AB_PIPE_10X1, "tube 10x1 (d10, L10)"),
    PIPE("d12x1_5", AB_PIPE_12X1_5, "tube 12x1.5 (d12, L12)"),
    PIPE("hose_1_2in", AB_PIPE_1_2IN, "1/2 inch hose (d1_2, L1_2)"),
#undef PIPE
    /* NOLINTEND(bugprone-macro-parentheses) */
    {"compressor", "enabled", AB_DIM_COUNT, F(compressor.enabled), 0, 1,
     "1: governor-controlled compressor charges the tanks (physical mode)"},
    {"compressor", "cut_out", AB_DIM_PRESSURE, F(compressor.cut_out_pa), 1e5, 2e6,
     "governor cut-out, gauge (cut-in is supply.pressure)"},
    {"compressor", "flow", AB_DIM_MASS_FLOW, F(compressor.flow_kg_s), 1e-4, 0.05,
     "charging mass flow (~0.005 kg/s = 250 L/min free air)"},
    {"ambient", "pressure", AB_DIM_PRESSURE, F(atm_pa), 5e4, 1.1e5, "atmospheric pressure (P_atm), absolute"},
    {"ambient", "temperature", AB_DIM_TEMPERATURE, F(temperature_k), 200, 400, "air temperature (T)"},
    {"gas", "gas_constant", AB_DIM_GAS_CONSTANT, F(gas_constant_j_kgk), 100, 1000, "specific gas constant (R)"},
    {"gas", "gamma", AB_DIM_NONE, F(gamma), 1.01, 1.7, "ratio of specific heats"},
    {"gas", "polytropic_n", AB_DIM_NONE, F(polytropic_n), 1.0, 1.4,
     "polytropic exponent of the chambers (n; 1 = isothermal, 1.4 = adiabatic)"},
    {"solver", "substep", AB_DIM_TIME, F(solver_substep_s), 1e-6, 1e-3, "longest RK4 sub-step"},
    {"solver", "line_substep", AB_DIM_TIME, F(line_substep_s), 1e-6, 1e-3,
     "physical mode: sub-step the delivery lines are made stable for (their near-zero-flow conductance is capped to "
     "it)"},
    {"solver", "orifice_band", AB_DIM_NONE, F(orifice_band), 1e-5, 1e-2,
     "1 - pressure ratio below which the orifice law is continued linearly (its exact slope is infinite at 1; smaller: "
     "closer to it, shorter sub-steps)"},
};
const int ab_n_params = (int)(sizeof ab_param_table / sizeof ab_param_table[0]);

void ab_params_default(ab_params *p)
{
    /* Vehicle 1 (serial production, wedge drum brakes): thesis Table 5.1 as
     * run_air_brake.m sets it (see docs/thesis-notes: A_b = 0.00774 m2, the
     * pipe lengths of the M-file). */
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "serial");
    p->atm_pa = 1.0133e5;
    p->supply_pa = 7.33 * p->atm_pa;            /* 7.427e5 Pa */
    p->tank_volume_front_m3 = 18e-3;
    p->tank_volume_rear_m3 = 18e-3;
    ab_chamber_params c = {
        .count = 4, .mass_kg = 1.5, .damping_ns_m = 12, .spring_n_m = 1250, .preload_n = 150,
        .load_n = 90, .area_m2 = 0.00774, .stroke_max_m = 0.027, .volume0_m3 = 0.12e-3,
        .volume_max_m3 = 0.30e-3,
    };
    p->front = c;
    c.mass_kg = 2;
    p->rear = c;
    p->fbv = (ab_fbv_params){.orifice_area_m2 = 15e-6, .discharge_coeff = 0.7,
                             .predominance_pa = 0.3 * p->atm_pa, .actuation_time_s = 0.04,
                             .exhaust_area_m2 = 30e-6, .band_pa = 0.3e5};
    /* Default characteristic of a dual-circuit FBV (typical of WABCO 461
     * 315 / Knorr DX datasheets): free travel, then roughly linear; the
     * last 10 % of travel opens the valve fully (target above any supply). */
    static const double tx[] = {0, 0.05, 0.20, 0.50, 0.80, 0.90, 1.0};
    static const double ty[] = {0, 0, 0.8e5, 3.5e5, 7.0e5, 8.5e5, 12e5};
    static const double fx[] = {0, 50, 300, 600, 900, 1100};
    static const double fy[] = {0, 0, 2e5, 5e5, 8e5, 12e5};
    p->fbv.travel_curve.n = 7;
    p->fbv.force_curve.n = 6;
    for (int i = 0; i < 7; i++) { p->fbv.travel_curve.x[i] = tx[i]; p->fbv.travel_curve.y[i] = ty[i]; }
    for (int i = 0; i < 6; i++) { p->fbv.force_curve.x[i] = fx[i]; p->fbv.force_curve.y[i] = fy[i]; }
    p->relay = (ab_relay_params){.mass_kg = 0.1, .damping_ns_m = 12, .spring_n_m = 1320,
                                 .preload_n = 21.32, .stroke_max_m = 3.5e-3, .piston_area_m2 = 0.0056,
                                 .volume0_m3 = 0, .orifice_area_m2 = 28e-6, .discharge_coeff = 0.7,
                                 .threshold_pa = 6.5 * p->atm_pa, .crack_pa = 0.1e5,
                                 .exhaust_area_m2 = 56e-6, .band_pa = 0.3e5};
    p->compressor = (ab_compressor_params){.enabled = 0, .cut_out_pa = 8.2e5, .flow_kg_s = 5e-3};
    p->fbv.port_volume_m3 = 0.05e-3;
    p->fbv.inlet_area_m2 = 18.76e-6;    /* physical mode, calibrated: vehicles/calibrate.sh */
    p->relay.inlet_area_m2 = 23.68e-6;
    p->relay.port_volume_m3 = 0.05e-3;
    /* Pdot_rv.m; the lines' split of the [pipes] totals: vehicles/serial.ini */
    p->control_line = (ab_line_params){.diameter_m = 0.006, .length_m = 9.666, .count = 1, .k_minor = 2, .segments = 3};
    p->front_line = (ab_line_params){.diameter_m = 0.009, .length_m = 7.09, .count = 1, .k_minor = 2, .segments = 3};
    p->rear_line = (ab_line_params){.diameter_m = 0.008, .length_m = 4.05, .count = 2, .k_minor = 2, .segments = 2};
    p->pipes[AB_PIPE_8X1] = (ab_pipe_params){0.006, 13.183};
    p->pipes[AB_PIPE_10X1] = (ab_pipe_params){0.008, 5.436};
    p->pipes[AB_PIPE_12X1_5] = (ab_pipe_params){0.009, 11.831};
    p->pipes[AB_PIPE_1_2IN] = (ab_pipe_params){0.0125, 1.810};
    p->gas_constant_j_kgk = 287;
    p->temperature_k = 298;
    p->gamma = 1.4;
    p->polytropic_n = 1.0;
    p->solver_substep_s = 1e-3;   /* one RK4 step per 1 kHz tick: test_reference shows < 0.1 ms, 2.4 mbar */
    p->line_substep_s = 0.25e-3;  /* four per tick in the physical mode: the lines' cap stays within ~1 mbar (test_reference) */
    p->orifice_band = 1e-3;       /* core.c: one RK4 step per tick in the thesis mode */
}

const ab_line_params *ab_params_line(const ab_params *p, int node)
{
    return node == AB_NODE_FRONT ? &p->front_line : node == AB_NODE_REAR ? &p->rear_line : &p->control_line;
}

ab_line_params *ab_params_line_mut(ab_params *p, int node)
{
    return node == AB_NODE_FRONT ? &p->front_line : node == AB_NODE_REAR ? &p->rear_line : &p->control_line;
}

const ab_param_def *ab_param_find(const char *section, const char *key)
{
    for (int i = 0; i < ab_n_params; i++)
        if (strcmp(ab_param_table[i].section, section) == 0 && strcmp(ab_param_table[i].key, key) == 0)
            return &ab_param_table[i];
    return NULL;
}

const ab_param_def *ab_param_find_dotted(const char *dotted)
{
    const char *dot = strchr(dotted, '.');
    if (!dot || dot == dotted) return NULL;
    char sec[64];
    size_t n = (size_t)(dot - dotted);
    if (n >= sizeof sec) return NULL;
    memcpy(sec, dotted, n);
    sec[n] = '\0';
    return ab_param_find(sec, dot + 1);
}

/* offset is offsetof() a double member, so the casts are exact. */
double *ab_param_ptr(ab_params *p, const ab_param_def *d)
{
    // cppcheck-suppress invalidPointerCast
    return (double *)(void *)((char *)p + d->offset);
}

double ab_param_get(const ab_params *p, const ab_param_def *d)
{
    // cppcheck-suppress invalidPointerCast
    return *(const double *)(const void *)((const char *)p + d->offset);
}

void ab_param_section_keys(const char *section, char *buf, size_t len)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < ab_n_params; i++) {
        if (strcmp(ab_param_table[i].section, section) != 0) continue;
        int w = snprintf(buf + used, len - used, "%s%s", used ? ", " : "", ab_param_table[i].key);
        if (w < 0 || (size_t)w >= len - used) break;
        used += (size_t)w;
    }
}

static void fmt_range(const ab_param_def *d, char *buf, size_t len)
{
    snprintf(buf, len, "%g .. %g %s", d->min, d->max, ab_dim_si(d->dim));
}

int ab_param_set(ab_params *p, const char *assignment, char *err, size_t errlen)
{
    const char *eq = strchr(assignment, '=');
    char key[96];
    if (!eq || (size_t)(eq - assignment) >= sizeof key) {
        snprintf(err, errlen, "'%s': expected section.key=value (e.g. front_chamber.area=0.0142 m2)", assignment);
        return -1;
    }
    memcpy(key, assignment, (size_t)(eq - assignment));
    key[eq - assignment] = '\0';
    const ab_param_def *d = ab_param_find_dotted(key);
    if (!d) {
        char secs[512];
        const char *dot = strchr(key, '.');
        if (dot) {
            char sec[64];
            snprintf(sec, sizeof sec, "%.*s", (int)(dot - key), key);
            ab_param_section_keys(sec, secs, sizeof secs);
        } else {
            secs[0] = '\0';
        }
        snprintf(err, errlen, "unknown parameter '%s'%s%s%s", key,
                 secs[0] ? " (keys of this section: " : " (write section.key, see 'airbrake params')",
                 secs, secs[0] ? ")" : "");
        return -1;
    }
    double v;
    char e2[256];
    if (ab_parse_quantity(eq + 1, d->dim, &v, e2, sizeof e2)) {
        snprintf(err, errlen, "%s: %s", key, e2);
        return -1;
    }
    if (!(v >= d->min && v <= d->max)) {
        char r[96];
        fmt_range(d, r, sizeof r);
        snprintf(err, errlen, "%s = %g %s is out of range (valid: %s)", key, v, ab_dim_si(d->dim), r);
        return -1;
    }
    *ab_param_ptr(p, d) = v;
    return 0;
}

int ab_params_check(const ab_params *p, char *err, size_t errlen)
{
    for (int i = 0; i < ab_n_params; i++) {
        const ab_param_def *d = &ab_param_table[i];
        double v = ab_param_get(p, d);
        if (!(v >= d->min && v <= d->max) || (d->dim == AB_DIM_COUNT && v != floor(v))) {
            char r[96];
            fmt_range(d, r, sizeof r);
            snprintf(err, errlen, "%s.%s = %g %s is out of range (valid: %s%s)", d->section, d->key, v,
                     ab_dim_si(d->dim), r, d->dim == AB_DIM_COUNT ? ", whole number" : "");
            return -1;
        }
    }
    const ab_chamber_params *ch[2] = {&p->front, &p->rear};
    const char *nm[2] = {"front_chamber", "rear_chamber"};
    for (int i = 0; i < 2; i++) {
        if (ch[i]->volume_max_m3 < ch[i]->volume0_m3) {
            snprintf(err, errlen, "%s.volume_max = %g m3 is below %s.volume0 = %g m3 (valid: volume_max >= volume0)",
                     nm[i], ch[i]->volume_max_m3, nm[i], ch[i]->volume0_m3);
            return -1;
        }
    }
    if (p->relay.volume0_m3 + PI / 4 * p->control_line.diameter_m * p->control_line.diameter_m * p->control_line.length_m < 1e-7) {
        snprintf(err, errlen, "relay.volume0 + control line volume is %g m3; the control node needs at least 1e-7 m3 "
                 "(give relay.volume0 or a control_line length)", p->relay.volume0_m3);
        return -1;
    }
    /* von Karman's fully rough law (core.c) was fitted to Nikuradse's sand-grain
     * pipes up to e/d = 1/30; beyond it the law is no physics (and at e = 3.7 d
     * it is infinite) */
    const ab_line_params *ln[3] = {&p->control_line, &p->front_line, &p->rear_line};
    const char *lnm[3] = {"control_line", "front_line", "rear_line"};
    for (int i = 0; i < 3; i++) {
        if (ln[i]->roughness_m > ln[i]->diameter_m / 30.0) {
            snprintf(err, errlen,
                     "%s.roughness = %g mm with diameter = %g mm (valid: roughness <= diameter / 30, the "
                     "roughest of Nikuradse's pipes that the fully rough friction law is fitted to)",
                     lnm[i], ln[i]->roughness_m * 1e3, ln[i]->diameter_m * 1e3);
            return -1;
        }
    }
    const ab_curve *cv[2] = {&p->fbv.travel_curve, &p->fbv.force_curve};
    const char *cn[2] = {"fbv_curve.travel", "fbv_curve.force"};
    for (int i = 0; i < 2; i++) {
        if (cv[i]->n < 2 || cv[i]->n > AB_CURVE_MAX) {
            snprintf(err, errlen, "%s has %d points (valid: 2 .. %d)", cn[i], cv[i]->n, AB_CURVE_MAX);
            return -1;
        }
        for (int k = 0; k < cv[i]->n; k++) {
            if (!isfinite(cv[i]->x[k]) || !isfinite(cv[i]->y[k]) || cv[i]->y[k] < 0 || cv[i]->y[k] > 2e6
                || (k > 0 && (cv[i]->x[k] <= cv[i]->x[k - 1] || cv[i]->y[k] < cv[i]->y[k - 1]))) {
                snprintf(err, errlen, "%s point %d (%g, %g Pa): the inputs must increase strictly and the pressures "
                         "must not fall, within 0 .. 20 bar", cn[i], k + 1, cv[i]->x[k], cv[i]->y[k]);
                return -1;
            }
        }
    }
    if (p->fbv.travel_curve.x[0] < 0 || p->fbv.travel_curve.x[p->fbv.travel_curve.n - 1] > 1.0) {
        snprintf(err, errlen, "fbv_curve.travel spans %g .. %g %% (valid: within 0 .. 100 %%)",
                 100 * p->fbv.travel_curve.x[0], 100 * p->fbv.travel_curve.x[p->fbv.travel_curve.n - 1]);
        return -1;
    }
    if (p->compressor.enabled != 0 && p->compressor.cut_out_pa <= p->supply_pa) {
        snprintf(err, errlen, "compressor.cut_out = %g Pa must be above the cut-in supply.pressure = %g Pa",
                 p->compressor.cut_out_pa, p->supply_pa);
        return -1;
    }
    if (p->supply_pa <= p->fbv.predominance_pa) {
        snprintf(err, errlen, "fbv.predominance = %g Pa must be below supply.pressure = %g Pa",
                 p->fbv.predominance_pa, p->supply_pa);
        return -1;
    }
    return 0;
}

double ab_curve_eval(const ab_curve *c, double x)
{
    if (x <= c->x[0]) return c->y[0];
    for (int i = 1; i < c->n; i++)
        if (x < c->x[i]) return c->y[i - 1] + (c->y[i] - c->y[i - 1]) * (x - c->x[i - 1]) / (c->x[i] - c->x[i - 1]);
    return c->y[c->n - 1];
}

static double pipe_volume(const ab_pipe_params *q) { return PI / 4 * q->diameter_m * q->diameter_m * q->length_m; }

double ab_params_pipe_volume_m3(const ab_params *p)
{
    double v = 0;
    for (int i = 0; i < AB_PIPE_COUNT; i++) v += pipe_volume(&p->pipes[i]);
    return v;
}

double ab_params_boyle_pa(const ab_params *p)
{
    /* eq. 2.26: P_S_f V_S_f + P_S_r V_S_r = P_st (V_S_f + V_S_r + n_f V_max_f
     * + n_r V_max_r + V_8 + V_10 + V_12 + V_1_2); the second "V12" of the
     * printed equation is the 1/2" hose (thesis-notes); a line_volume's
     * extra volume fills with the chambers, so it is in the balance too. */
    double vt = p->tank_volume_front_m3 + p->tank_volume_rear_m3;
    double v = vt + p->front.count * p->front.volume_max_m3 + p->rear.count * p->rear.volume_max_m3
               + ab_params_pipe_volume_m3(p) + p->front_line.extra_volume_m3 + p->rear_line.extra_volume_m3;
    return p->supply_pa * vt / v;
}
