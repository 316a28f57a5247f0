/* core.c — the air brake model: right-hand side, events, fixed-step solver.
 * Equation numbers are those of the thesis (see model.h). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "effect.h"
#include "params.h"

#define PI 3.14159265358979323846
/* Below 1 - PR = solver.orifice_band (ab_params.orifice_band, default
 * 1e-3), the orifice law is continued linearly to PR = 1: the exact law has
 * an infinite slope there (thesis-notes).  1e-3 (within 7 mbar of a 7 bar
 * upstream) moves no thesis response time by more than 0.2 ms against
 * 1e-4, and keeps the Jacobian small enough for one RK4 step per
 * millisecond in both modes (see stable_substep); a smaller band is closer
 * to the exact law and needs shorter sub-steps (chosen by stable_substep). */

/* ---- gas and orifice (eqs. 2.10-2.16) ----------------------------------- */

typedef ab_gas gas;

static void gas_init(gas *g, const ab_params *p)
{
    double gm = p->gamma;
    g->rt = p->gas_constant_j_kgk * p->temperature_k;
    g->cr = pow(2.0 / (gm + 1.0), gm / (gm - 1.0));
    g->e1 = 2.0 / gm;
    g->e2 = (gm + 1.0) / gm;
    g->k_unchoked = sqrt(2.0 * gm / ((gm - 1.0) * g->rt));
    g->k_choked = sqrt(gm / g->rt * pow(g->cr, g->e2));
    g->band = p->orifice_band;
    double pr = 1.0 - g->band;
    g->band_f = sqrt(pow(pr, g->e1) - pow(pr, g->e2));
    double h = (1.0 - g->cr) / AB_ORIFICE_TAB;
    g->tab_inv_h = 1.0 / h;
    for (int i = 0; i <= AB_ORIFICE_TAB + 1; i++) {
        double x = g->cr + h * i;
        if (i >= AB_ORIFICE_TAB) g->tab[i] = sqrt(g->e2 - g->e1);      /* H(1) = sqrt((gamma-1)/gamma) */
        else g->tab[i] = sqrt((pow(x, g->e1) - pow(x, g->e2)) / (1.0 - x));
    }
}

/* f(PR) for Cr < PR < 1 - band, from the table. */
static double orifice_f(const gas *g, double pr)
{
    double u = (pr - g->cr) * g->tab_inv_h;
    int i = (int)u;
    if (i < 0) i = 0;
    if (i >= AB_ORIFICE_TAB) i = AB_ORIFICE_TAB - 1;
    double fr = u - (double)i;
    return sqrt(1.0 - pr) * (g->tab[i] + fr * (g->tab[i + 1] - g->tab[i]));
}

/* Mass flow from the higher to the lower pressure through a sharp-edged
 * orifice of effective area cda = C_d A.  Positive from p_up to p_down. */
double ab_orifice_flow(const ab_gas *g, double cda, double p_up, double p_down, int *choked)
{
    if (cda <= 0.0) return 0.0;
    double hi = p_up, lo = p_down, sign = 1.0;
    if (lo > hi) { hi = p_down; lo = p_up; sign = -1.0; }
    if (hi <= 0.0) return 0.0;
    double pr = lo / hi;
    if (pr <= g->cr) {
        if (choked) *choked = 1;
        return sign * cda * hi * g->k_choked;                           /* eq. 2.11 */
    }
    double f;
    if (1.0 - pr < g->band)
        f = g->band_f * (1.0 - pr) / g->band;
    else f = orifice_f(g, pr);                                            /* eq. 2.10 */
    return sign * cda * hi * g->k_unchoked * f;
}

/* ---- delivery lines ------------------------------------------------------- */

/* Dynamic viscosity of air, Sutherland's law (mu_0 = 1.716e-5 Pa s at
 * 273.15 K, S = 110.4 K; White, Viscous Fluid Flow, Table 1-2). */
static double air_viscosity(double t_k)
{
    return 1.716e-5 * pow(t_k / 273.15, 1.5) * (273.15 + 110.4) / (t_k + 110.4);
}

/* Phi(Re) = Re^2 (f(Re) l/d + K) and s = dln Phi / dln Re, with f the
 * blend of laminar 64/Re, Blasius 0.3164 Re^-1/4 and the rough wall's
 * constant f_r (a 4-norm: within 2 % of the laminar law below Re 600 and of
 * Blasius above Re 3000 in a smooth tube; a rough one tends to f_r, Moody's
 * fully rough regime). */
static double pipe_phi(const ab_pipe_piece *q, double re, double *slope)
{
    double fl = 64.0 / re, ft = 0.3164 / sqrt(sqrt(re));
    double fl4 = fl * fl * fl * fl, ft4 = ft * ft * ft * ft, sum = fl4 + ft4 + q->f_rough4;
    double f = sqrt(sqrt(sum));
    double fr = f * q->l_over_d, F = fr + q->k;
    if (slope) *slope = 2.0 - fr * (fl4 + 0.25 * ft4) / sum / F;
    return re * re * F;
}

/* Isothermal compressible pipe flow (friction dominated, the acceleration
 * term 2 ln(P1/P2) neglected against f l/d + K):
 *   P1^2 - P2^2 = R T G^2 (f l/d + K),   G = m_dot / A,   Re = G d / mu,
 * i.e. Phi(Re) = (P1^2 - P2^2) d^2 / (R T mu^2).  Phi is convex and
 * increasing, so Newton from the upper bound min(laminar, Blasius, K plus
 * rough wall) solutions decreases monotonically to the root; the bound is within a
 * factor 3 of it, and AB_LINE_NEWTON_ITER steps reach < 1e-6 (test_step).
 * With `capped`, the flow is min(law, cap * dP): the law is concave in dP,
 * so the cap only acts near dP = 0, where its laminar slope would make the
 * line too stiff for the sub-step. */
double ab_pipe_flow(const ab_pipe_piece *q, double p1, double p2, int capped)
{
    double sign = 1.0;
    if (p2 > p1) { double t = p1; p1 = p2; p2 = t; sign = -1.0; }
    double dp = p1 - p2;
    if (!(dp > 0.0) || p2 < 0.0) return 0.0;
    double target = (p1 + p2) * dp * q->q_scale;
    if (capped) {
        double re_cap = q->cap_kg_s_pa * dp / q->w_per_re;
        if (re_cap <= 0.0) return 0.0;
        if (pipe_phi(q, re_cap, NULL) <= target) return sign * q->cap_kg_s_pa * dp;
    }
    double re = target / (64.0 * q->l_over_d);                         /* laminar */
    double re_t = pow(target / (0.3164 * q->l_over_d), 4.0 / 7.0);     /* Blasius */
    if (re_t < re) re = re_t;
    double k_hi = q->k + sqrt(sqrt(q->f_rough4)) * q->l_over_d; /* K and the rough wall: Phi >= Re^2 k_hi */
    if (k_hi > 0.0 && sqrt(target / k_hi) < re)
        re = sqrt(target / k_hi);
    for (int it = 0; it < AB_LINE_NEWTON_ITER; it++) {
        double s1, phi = pipe_phi(q, re, &s1);
        re -= (phi - target) * re / (phi * s1);
    }
    return sign * re * q->w_per_re;
}

/* target = 2^e (1 + t') for the bits of a positive double: the octave e
 * and the position in it, as the table's cells are laid out. */
static double tab_target(int e0, int node)
{
    return ldexp(1.0 + (double)(node % AB_PIPE_TAB_PER_OCT) / AB_PIPE_TAB_PER_OCT, e0 + node / AB_PIPE_TAB_PER_OCT);
}

_Static_assert(AB_PIPE_TAB_PER_OCT == 16, "ab_line_flow reads the cell from 4 mantissa bits");

void ab_pipe_tab_build(ab_line *ln, double target_max)
{
    ab_pipe_tab *tb = &ln->tab;
    const ab_pipe_piece *q = &ln->piece[0];
    if (tb->cells > 0 && tb->key[0] == q->l_over_d && tb->key[1] == q->k && tb->key[2] == target_max &&
        tb->key[3] == q->f_rough4)
        return; /* kept by ab_model_reinit */
    tb->key[0] = q->l_over_d;
    tb->key[1] = q->k;
    tb->key[2] = target_max;
    tb->key[3] = q->f_rough4;
    tb->cells = 0;
    /* from Re = 1 (deep laminar; below it the flow is capped or Newton's) */
    int e0 = ilogb(pipe_phi(q, 1.0, NULL));
    int top = ilogb(target_max) + 1;
    if (!(target_max > 0.0) || top <= e0) return;
    int cells = (top - e0 + 1) * AB_PIPE_TAB_PER_OCT;
    if (cells > AB_PIPE_TAB_NODES - 1) cells = AB_PIPE_TAB_NODES - 1;
    double re = 1.0;
    for (int j = 0; j <= cells; j++) {
        double target = tab_target(e0, j), s1 = 1.0, phi = pipe_phi(q, re, &s1);
        re *= pow(target / phi, 1.0 / s1);             /* warm start from the last node */
        for (int it = 0; it < 8; it++) {
            phi = pipe_phi(q, re, &s1);
            double dre = (phi - target) * re / (phi * s1);
            re -= dre;
            if (fabs(dre) < 1e-14 * re) break;
        }
        phi = pipe_phi(q, re, &s1);
        tb->re[j] = re;
        tb->dre[j] = re / (phi * s1);
    }
    tb->e0 = e0;
    tb->cells = cells;
}

double ab_line_flow(const ab_line *ln, int piece, double p1, double p2)
{
    const ab_pipe_piece *q = &ln->piece[piece];
    const ab_pipe_tab *tb = &ln->tab;
    double sign = 1.0;
    if (p2 > p1) { double t = p1; p1 = p2; p2 = t; sign = -1.0; }
    double dp = p1 - p2;
    if (!(dp > 0.0) || p2 < 0.0) return 0.0;
    double target = (p1 + p2) * dp * q->q_scale;
    uint64_t bits;
    memcpy(&bits, &target, sizeof bits);
    int e = (int)((bits >> 52) & 0x7ff) - 1023;
    long c = (long)(e - tb->e0) * AB_PIPE_TAB_PER_OCT + (long)((bits >> 48) & 0xf);
    double w;
    if (c >= 0 && c < tb->cells) {
        /* cubic Hermite on the cell [T_c, T_c + 2^(e-4)], t in [0, 1) */
        /* the cell's width 2^(e-4): the target with its mantissa cleared, / 16
         * (a normal double here: e >= e0; as ldexp, bit for bit, without the call) */
        uint64_t eb = bits & 0x7ff0000000000000ULL;
        double width;
        memcpy(&width, &eb, sizeof width);
        width *= 0x1p-4;
        double t = (double)(bits & 0xffffffffffffULL) * 0x1p-48, u = 1.0 - t;
        double re = (1.0 + 2.0 * t) * u * u * tb->re[c] + t * t * (3.0 - 2.0 * t) * tb->re[c + 1] +
                    width * t * u * (u * tb->dre[c] - t * tb->dre[c + 1]);
        w = re * q->w_per_re;
    } else if (c < 0) {
        /* Re < 1: laminar (the Blasius part of the blend is < 1e-9 there) plus
         * K, Phi = 64 l/d Re + K Re^2, solved without cancellation */
        double a = 64.0 * q->l_over_d;
        w = 2.0 * target / (a + sqrt(a * a + 4.0 * q->k * target)) * q->w_per_re;
    } else {
        w = ab_pipe_flow(q, p1, p2, 0);
    }
    double cap = q->cap_kg_s_pa * dp;        /* the law is concave in dP: min(law, cap dP) */
    return sign * (cap < w ? cap : w);
}

/* ---- nodes ---------------------------------------------------------------- */

typedef ab_piston piston;

static piston node_piston(const ab_params *p, int node)
{
    if (node == AB_NODE_CONTROL) {
        const ab_relay_params *r = &p->relay;
        return (piston){1, r->mass_kg, r->damping_ns_m, r->spring_n_m, r->preload_n, 0.0,
                        r->piston_area_m2, r->stroke_max_m};
    }
    const ab_chamber_params *c = node == AB_NODE_FRONT ? &p->front : &p->rear;
    return (piston){c->count, c->mass_kg, c->damping_ns_m, c->spring_n_m, c->preload_n, c->load_n,
                    c->area_m2, c->stroke_max_m};
}

typedef struct eval {
    ab_node_ctx c[AB_NODE_COUNT];
    double w_in[AB_NODE_COUNT];         /* from the tank through the inlet seat, all chambers */
    double w_ex[AB_NODE_COUNT];         /* to atmosphere through the exhaust seat, all chambers */
    double w_charge[2];                 /* compressor into the front / rear tank */
    double w_line[AB_NODE_COUNT][AB_LINE_MAX_SEGMENTS];   /* piece i of each line, node i -> i+1 */
    int choked[AB_NODE_COUNT];
} eval;

static double sat01(double u) { return u <= 0.0 ? 0.0 : u >= 1.0 ? 1.0 : u; }

/* Pressure the foot brake valve is asked to deliver for a command (travel
 * 0..1 or force N, per m->in.source), gauge. */
static double fbv_target(const ab_model *m, double command)
{
    const ab_fbv_params *f = &m->par.fbv;
    if (m->in.source == AB_PEDAL_FORCE) return ab_curve_eval(&f->force_curve, command);
    return ab_curve_eval(&f->travel_curve, command);
}

/* Seat areas (C_d A) of the valves feeding each node: inlet from the tank,
 * exhaust to atmosphere. */
static void valve_areas(const ab_model *m, const double *y, const double *port, const double *cmd, double *in,
                        double *ex)
{
    const ab_params *p = &m->par;
    double cd = p->fbv.discharge_coeff, cdr = p->relay.discharge_coeff;
    if (m->mode == AB_MODE_THESIS) {
        /* The thesis law: FBV area proportional to the pedal (1 N -> A_v);
         * the front opens once port 21 exceeds the predominance; the relay
         * supply orifice opens while P_rv > P_th_rv (thesis-notes: no latch,
         * no hysteresis); nothing exhausts. */
        double a = cd * p->fbv.orifice_area_m2;
        in[AB_NODE_CONTROL] = a * cmd[1];
        in[AB_NODE_FRONT] = m->valve_front_open ? a * cmd[0] : 0.0;
        in[AB_NODE_REAR] = m->valve_relay_open ? cdr * p->relay.orifice_area_m2 : 0.0;
        ex[0] = ex[1] = ex[2] = 0.0;
        return;
    }
    /* Graduating FBV: the pedal sets the port-21 target; the front (port
     * 22) follows the rear by the predominance.  Balanced relay valve:
     * delivery follows control - crack.  Each seat opens in proportion to
     * its pressure error, fully at band_pa. */
    double z = m->p_zero;
    double p21 = port[AB_NODE_CONTROL] - z;
    double p22 = port[AB_NODE_FRONT] - z;
    double p2 = port[AB_NODE_REAR] - z;
    /* the relay balances its delivery against its own control chamber
     * (port 4), at the far end of the control line */
    double p4 = y[AB_NODE_CONTROL * AB_Y_PER_NODE + AB_Y_P] - z;
    double t21 = fbv_target(m, cmd[1]);
    double t22 = fbv_target(m, cmd[0]) - p->fbv.predominance_pa;
    double e[AB_NODE_COUNT];
    e[AB_NODE_CONTROL] = (t21 - p21) / p->fbv.band_pa;
    e[AB_NODE_FRONT] = (t22 - p22) / p->fbv.band_pa;
    e[AB_NODE_REAR] = (p4 - p->relay.crack_pa - p2) / p->relay.band_pa;
    double amax_in[AB_NODE_COUNT] = {cd * p->fbv.inlet_area_m2, cd * p->fbv.inlet_area_m2,
                                     cdr * p->relay.inlet_area_m2};
    double amax_ex[AB_NODE_COUNT] = {cd * p->fbv.exhaust_area_m2, cd * p->fbv.exhaust_area_m2,
                                     cdr * p->relay.exhaust_area_m2};
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        in[n] = amax_in[n] * sat01(e[n]);
        ex[n] = amax_ex[n] * sat01(-e[n]);
    }
    /* The relay piston (eqs. 2.7-2.9) lifts the supply seat as it travels:
     * the inlet opens with its stroke. */
    const double *yc = &y[AB_NODE_CONTROL * AB_Y_PER_NODE];
    in[AB_NODE_REAR] *= sat01(yc[AB_Y_X] / p->relay.stroke_max_m);
}

/* The pedal command the valves see without effects (travel 0..1 or force
 * N; thesis: m->in.pedal already holds the unit pedal force, ab_model_step). */
static double raw_command(const ab_model *m)
{
    return m->in.source == AB_PEDAL_FORCE && m->mode != AB_MODE_THESIS ? m->in.pedal_force_n : m->in.pedal;
}

/* Everything the right-hand side, the events and the outputs need at (t, y). */
static void evaluate(const ab_model *m, double t, const double *y, double *dydt_fx, int flows, eval *ev)
{
    const ab_params *p = &m->par;
    const gas *g = &m->gas;
    double a_in[AB_NODE_COUNT] = {0}, a_ex[AB_NODE_COUNT] = {0}, port[AB_NODE_COUNT];
    for (int n = 0; n < AB_NODE_COUNT; n++)
        port[n] = m->line[n].on ? y[m->line[n].y0] : y[n * AB_Y_PER_NODE + AB_Y_P];
    if (flows) {
        /* the command each circuit's valve sees: [0] front, [1] rear */
        double cmd0 = raw_command(m);
        double cmd[2] = {cmd0, cmd0};
        for (int i = 0; i < m->nfx; i++) {
            const ab_effect_inst *e = &m->fx[i];
            if (e->idle)
                continue; /* ab_model_effect_idle */
            for (int k = 0; k < 2; k++) {
                ab_circuit cc = k == 0 ? AB_CIRCUIT_FRONT : AB_CIRCUIT_REAR;
                if (e->def->command && (e->circuit & cc))
                    e->def->command(e, m, cc, &y[e->y0], dydt_fx ? &dydt_fx[e->y0] : NULL, &cmd[k]);
            }
            if (e->def->port)
                for (int n = 0; n < AB_NODE_COUNT; n++)
                    if (ab_effect_on_node(e, n)) e->def->port(e, m, n, &y[e->y0], &port[n]);
        }
        valve_areas(m, y, port, cmd, a_in, a_ex);
        for (int i = 0; i < m->nfx; i++) { /* stuck seats (effect.h, valve) */
            const ab_effect_inst *e = &m->fx[i];
            if (e->def->valve && !e->idle)
                for (int n = 0; n < AB_NODE_COUNT; n++)
                    if (ab_effect_on_node(e, n))
                        e->def->valve(e, m, n, &a_in[n], &a_ex[n]);
        }
    }
    double supply[AB_NODE_COUNT] = {y[AB_Y_TANK_FRONT], y[AB_Y_TANK_REAR], y[AB_Y_TANK_REAR]};

    for (int n = 0; n < AB_NODE_COUNT; n++) {
        const double *yn = &y[n * AB_Y_PER_NODE];
        const piston *pc = &m->pc[n];
        ab_node_ctx *c = &ev->c[n];
        c->node = n;
        c->t_s = t;
        c->p = yn[AB_Y_P];
        c->x = yn[AB_Y_X];
        c->v = yn[AB_Y_V];
        c->volume_m3 = m->node_v0[n] + pc->area * c->x;                  /* eqs. 2.19, 2.20, 2.24 */
        c->dvolume_m3_s = pc->area * c->v;                                /* eqs. 2.21, 2.22, 2.25 */
        ev->choked[n] = 0;
        ev->w_in[n] = flows ? ab_orifice_flow(g, a_in[n], supply[n], port[n], &ev->choked[n]) : 0.0;
        ev->w_ex[n] = flows && a_ex[n] > 0.0 ? ab_orifice_flow(g, a_ex[n], port[n], m->p_zero, NULL) : 0.0;
        c->count = pc->count;
        c->p_port = port[n];
        c->w_valve_kg_s = ev->w_in[n] - ev->w_ex[n];
        const ab_line *ln = &m->line[n];
        if (ln->on) {
            /* the valve feeds the line; the line's last piece feeds the chambers */
            for (int i = 0; i < ln->n; i++) {
                double pd = i + 1 < ln->n ? y[ln->y0 + i + 1] : c->p;
                ev->w_line[n][i] = flows ? ab_line_flow(ln, i, y[ln->y0 + i], pd) : 0.0;
            }
            c->w_valve_kg_s = ev->w_line[n][ln->n - 1];
        }
        c->w_kg_s = c->w_valve_kg_s / pc->count;                          /* flow split per chamber */
        c->w_vent_kg_s = 0.0;
        c->force_n = 0.0;
        c->polytropic_n = p->polytropic_n;
        c->y = NULL;
        c->dydt = NULL;
    }
    ev->w_charge[0] = ev->w_charge[1] = 0.0;
    if (flows && m->compressor_on) {
        /* protection valve: the lower tank takes the flow, shared smoothly
         * within ~0.05 bar of equal pressure */
        double share_f = 0.5 + 0.5 * tanh((y[AB_Y_TANK_REAR] - y[AB_Y_TANK_FRONT]) / 5e3);
        double w = p->compressor.flow_kg_s;
        for (int i = 0; i < m->nfx; i++) /* a failing compressor (effect.h, charge) */
            if (m->fx[i].def->charge && !m->fx[i].idle)
                m->fx[i].def->charge(&m->fx[i], m, &w);
        ev->w_charge[0] = w * share_f;
        ev->w_charge[1] = w * (1.0 - share_f);
    }
    for (int i = 0; i < m->nfx; i++) {
        const ab_effect_inst *e = &m->fx[i];
        if (!e->def->node || e->idle)
            continue;
        for (int n = 0; n < AB_NODE_COUNT; n++) {
            if (!ab_effect_on_node(e, n)) continue;
            ab_node_ctx *c = &ev->c[n];
            c->y = &y[e->y0];
            c->dydt = dydt_fx ? &dydt_fx[e->y0] : NULL;
            e->def->node(e, m, c);
        }
    }
}

/* The true readings (AB_CH_*, gauge) of an evaluation. */
static void true_channels(const ab_model *m, const eval *ev, const double *y, double *ch)
{
    double z = m->p_zero;
    ch[AB_CH_FRONT] = y[AB_NODE_FRONT * AB_Y_PER_NODE + AB_Y_P] - z;
    ch[AB_CH_REAR] = y[AB_NODE_REAR * AB_Y_PER_NODE + AB_Y_P] - z;
    ch[AB_CH_CONTROL] = y[AB_NODE_CONTROL * AB_Y_PER_NODE + AB_Y_P] - z;
    ch[AB_CH_22] = ev->c[AB_NODE_FRONT].p_port - z;     /* at the valve: the front line's first node */
    ch[AB_CH_21] = ev->c[AB_NODE_CONTROL].p_port - z;
    ch[AB_CH_TANK_FRONT] = y[AB_Y_TANK_FRONT] - z;
    ch[AB_CH_TANK_REAR] = y[AB_Y_TANK_REAR] - z;
}

/* One instance's measure hook on the channels it reads: readings in, its
 * readings out; dydt != NULL inside the right-hand side. */
static void measure_one(const ab_model *m, const ab_effect_inst *e, double t, const double *y, double *dydt, double *ch)
{
    if (!e->def->measure || e->idle)
        return;
    for (int c = 0; c < AB_CH_COUNT; c++)
        if (ab_effect_on_channel(e, c)) e->def->measure(e, m, c, t, &y[e->y0], dydt ? &dydt[e->y0] : NULL, &ch[c]);
}

/* All measure hooks in instance order: true readings in, sensor readings out. */
static void measure_chain(const ab_model *m, double t, const double *y, double *dydt, double *ch)
{
    for (int i = 0; i < m->nfx; i++) measure_one(m, &m->fx[i], t, y, dydt, ch);
}

void ab_model_channels(const ab_model *m, double *ch)
{
    eval ev;
    evaluate(m, m->t_s, m->y, NULL, 1, &ev);
    true_channels(m, &ev, m->y, ch);
}

/* Net force on the piston apart from damping (eqs. 2.3, 2.4, 2.8). */
static double drive_force(const ab_model *m, const ab_node_ctx *c, const piston *pc, int with_load)
{
    return (c->p - m->p_back[c->node]) * pc->area - pc->spring * c->x - pc->preload
           - (with_load ? pc->load : 0.0) + c->force_n;
}

void ab_model_rhs(const ab_model *m, double t, const double *y, double *dydt)
{
    for (int i = 0; i < m->ny; i++) dydt[i] = 0.0;
    eval ev;
    evaluate(m, t, y, dydt, 1, &ev);
    double rt = m->gas.rt;
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        const ab_node_ctx *c = &ev.c[n];
        const piston *pc = &m->pc[n];
        double *d = &dydt[n * AB_Y_PER_NODE];
        /* eqs. 2.17, 2.18, 2.23: dP/dt = n R T / V (w - P dV/dt / (R T)) */
        d[AB_Y_P] = c->polytropic_n / c->volume_m3 * (rt * c->w_kg_s - c->p * c->dvolume_m3_s);
        if (m->piston[n] == AB_PISTON_FREE) {
            d[AB_Y_X] = c->v;
            d[AB_Y_V] = (drive_force(m, c, pc, 1) - pc->damping * c->v) / pc->mass;
        } else {
            d[AB_Y_X] = 0.0;
            d[AB_Y_V] = 0.0;
        }
    }
    if (m->mode == AB_MODE_THESIS) {
        /* The tanks sit at the Boyle pressure from the start (eq. 2.26). */
        dydt[AB_Y_TANK_FRONT] = 0.0;
        dydt[AB_Y_TANK_REAR] = 0.0;
    } else {
        /* Mass balance of isothermal tanks: dP/dt = R T / V (w_charge - w_out). */
        const ab_params *p = &m->par;
        dydt[AB_Y_TANK_FRONT] = rt / p->tank_volume_front_m3 * (ev.w_charge[0] - ev.w_in[AB_NODE_FRONT]);
        dydt[AB_Y_TANK_REAR] = rt / p->tank_volume_rear_m3
                               * (ev.w_charge[1] - ev.w_in[AB_NODE_CONTROL] - ev.w_in[AB_NODE_REAR]);
    }
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        const ab_line *ln = &m->line[n];
        if (!ln->on) continue;
        /* isothermal line nodes: dP_i/dt = R T / V_i (w_{i-1} - w_i) */
        double w_prev = ev.w_in[n] - ev.w_ex[n];
        for (int i = 0; i < ln->n; i++) {
            dydt[ln->y0 + i] = rt / ln->v_m3[i] * (w_prev - ev.w_line[n][i]);
            w_prev = ev.w_line[n][i];
        }
    }
    double vent = 0.0;
    for (int n = 0; n < AB_NODE_COUNT; n++) vent += ev.w_ex[n] + ev.c[n].w_vent_kg_s * m->pc[n].count;
    for (int i = 0; i < m->nfx; i++) {      /* effects drawing on the tanks (both modes) */
        const ab_effect_inst *e = &m->fx[i];
        if (!e->def->tank || e->idle)
            continue;
        for (int k = 0; k < 2; k++) {
            ab_circuit cc = k == 0 ? AB_CIRCUIT_FRONT : AB_CIRCUIT_REAR;
            if (!(e->circuit & cc)) continue;
            int it = k == 0 ? AB_Y_TANK_FRONT : AB_Y_TANK_REAR;
            double w = 0.0;
            e->def->tank(e, m, cc, y[it], &w);
            dydt[it] -= rt / (k == 0 ? m->par.tank_volume_front_m3 : m->par.tank_volume_rear_m3) * w;
            vent += w;
        }
    }
    for (int k = 0; k < 2; k++) { /* consumers outside the core (ab_input.w_draw_kg_s) */
        double w = m->in.w_draw_kg_s[k];
        if (w > 0.0) {
            dydt[k == 0 ? AB_Y_TANK_FRONT : AB_Y_TANK_REAR] -=
                rt / (k == 0 ? m->par.tank_volume_front_m3 : m->par.tank_volume_rear_m3) * w;
            vent += w;
        }
    }
    if (m->fx_measure_rhs) {                /* sensor states integrate the true readings */
        double ch[AB_CH_COUNT];
        true_channels(m, &ev, y, ch);
        for (int i = 0; i < m->fx_measure_rhs; i++) measure_one(m, &m->fx[i], t, y, dydt, ch);
    }
    dydt[AB_Y_M_EXHAUST] = vent;
    dydt[AB_Y_M_CHARGED] = ev.w_charge[0] + ev.w_charge[1];
}

/* Events k = 2 node + j (pistons), then 6: front valve switch, 7: relay switch. */
void ab_model_events(const ab_model *m, const double *y, double *g)
{
    eval ev;
    evaluate(m, m->t_s, y, NULL, 0, &ev);
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        const ab_node_ctx *c = &ev.c[n];
        const piston *pc = &m->pc[n];
        switch (m->piston[n]) {
        case AB_PISTON_SEATED:   /* leaves when the pressure force beats F_PL + F_load (eq. 2.5) */
            g[2 * n] = -drive_force(m, c, pc, 1);
            g[2 * n + 1] = 1.0;
            break;
        case AB_PISTON_FREE:
            g[2 * n] = c->x;                         /* back on the seat */
            g[2 * n + 1] = pc->stroke_max - c->x;    /* at the hard stop */
            break;
        default:                 /* at the stop: leaves when the net force reverses */
            g[2 * n] = drive_force(m, c, pc, 1);
            g[2 * n + 1] = 1.0;
            break;
        }
    }
    double *gv = &g[2 * AB_NODE_COUNT];
    gv[0] = gv[1] = gv[2] = 1.0;
    if (m->mode == AB_MODE_THESIS) {
        double p21 = y[AB_NODE_CONTROL * AB_Y_PER_NODE + AB_Y_P] - m->p_zero;
        double s1 = p21 - m->par.fbv.predominance_pa;
        double s2 = p21 - m->par.relay.threshold_pa;
        gv[0] = m->valve_front_open ? s1 : -s1;
        gv[1] = m->valve_relay_open ? s2 : -s2;
    }
    if (m->mode == AB_MODE_PHYSICAL && m->par.compressor.enabled != 0) {
        /* governor on the lower tank, with cut-in / cut-out hysteresis */
        double pt = fmin(y[AB_Y_TANK_FRONT], y[AB_Y_TANK_REAR]) - m->p_zero;
        gv[2] = m->compressor_on ? m->par.compressor.cut_out_pa - pt : pt - m->par.supply_pa;
    }
}

/* Moves a piston to a contact and keeps the node's gas mass: P V^n const. */
static void clamp_piston(ab_model *m, int n, double *y, double x_new)
{
    double *yn = &y[n * AB_Y_PER_NODE];
    const piston *pc = &m->pc[n];
    double v_old = m->node_v0[n] + pc->area * yn[AB_Y_X];
    double v_new = m->node_v0[n] + pc->area * x_new;
    if (v_old > 0.0 && v_new > 0.0) yn[AB_Y_P] *= pow(v_old / v_new, m->par.polytropic_n);
    yn[AB_Y_X] = x_new;
    yn[AB_Y_V] = 0.0;
}

void ab_model_apply_event(ab_model *m, int k, double *y)
{
    m->events++;
    m->g_valid = 0;
    if (k < 2 * AB_NODE_COUNT) {
        int n = k / 2, j = k % 2;
        if (m->piston[n] == AB_PISTON_FREE) {
            if (j == 0) { clamp_piston(m, n, y, 0.0); m->piston[n] = AB_PISTON_SEATED; }
            else { clamp_piston(m, n, y, m->pc[n].stroke_max); m->piston[n] = AB_PISTON_STOP; }
        } else if (j == 0) {
            m->piston[n] = AB_PISTON_FREE;
        }
    } else if (k == 2 * AB_NODE_COUNT) {
        m->valve_front_open = !m->valve_front_open;
    } else if (k == 2 * AB_NODE_COUNT + 1) {
        m->valve_relay_open = !m->valve_relay_open;
    } else if (k == 2 * AB_NODE_COUNT + 2) {
        m->compressor_on = !m->compressor_on;
    }
}

static double stable_substep(const ab_model *m, int *worst_node, int *pneumatic);

/* Pressure difference below which the cap decides a piece's flow (at the
 * highest pressure of the model): where law(dP) = cap dP.  0 if the cap
 * never acts above 1 Pa. */
static double cap_band_pa(const ab_pipe_piece *pp, double p_hi)
{
    double lo = 1.0, hi = 0.5 * p_hi;
    if (ab_pipe_flow(pp, p_hi, p_hi - lo, 0) <= pp->cap_kg_s_pa * lo) return 0.0;
    if (ab_pipe_flow(pp, p_hi, p_hi - hi, 0) > pp->cap_kg_s_pa * hi) return hi;
    for (int it = 0; it < 40; it++) {
        double mid = sqrt(lo * hi);
        if (ab_pipe_flow(pp, p_hi, p_hi - mid, 0) > pp->cap_kg_s_pa * mid) lo = mid;
        else hi = mid;
    }
    return hi;
}

/* The pieces' conductance caps for sub-step h (see line_setup). */
static void line_caps(ab_line *ln, double v_chambers, double v_half, double h, double rt)
{
    for (int i = 0; i < ln->n; i++) {
        double v_down = i + 1 < ln->n ? ln->v_m3[i + 1] : v_chambers + v_half;
        ln->piece[i].cap_kg_s_pa = fmin(ln->v_m3[i], v_down) / (2.0 * rt * h);
    }
}

/* Cuts the line feeding node n into pieces (model.h): node 0 holds half a
 * piece and the valve's delivery chamber, inner nodes a piece, and the last
 * half piece is lumped with the chamber node; extra volume (effects) is
 * spread the same way.  Each piece's conductance cap makes the ladder
 * stable at solver.line_substep: by Gershgorin, node i with volume V_i and
 * two pieces of conductance <= c has |lambda| <= 2 R T (2 c) / V_i; with
 * c = min(V_ends) / (2 R T h) that is 2 / h, inside RK4's 2.78.  The cap
 * must not change the physics: the line takes the most segments (up to its
 * `segments`) for which it acts only below AB_LINE_CAP_BAND_PA; a line
 * that fails even as one piece is so short and wide that its pressure drop
 * is of that order too, and it is lumped with the chambers (no line node,
 * as before issue 10).  States follow those of the effects.  Returns the
 * volume lumped with the node (all chambers). */
static double line_setup(ab_model *m, int n, const ab_line_params *lp)
{
    const ab_params *q = &m->par;
    ab_line *ln = &m->line[n];
    double area = PI / 4 * lp->diameter_m * lp->diameter_m * lp->count;
    double v_line = area * lp->length_m + lp->extra_volume_m3;
    double mu = air_viscosity(q->temperature_k);
    double v_chambers = n == AB_NODE_CONTROL ? q->relay.volume0_m3
                        : n == AB_NODE_FRONT ? q->front.volume0_m3 * q->front.count : q->rear.volume0_m3 * q->rear.count;
    /* the thesis mode has no valve delivery chambers, and the fittings of
     * the physical mode's line are not those of the pipe an effect adds
     * there (pipe_friction) */
    int thesis = m->mode == AB_MODE_THESIS;
    double v_port = thesis ? 0.0 : n == AB_NODE_REAR ? q->relay.port_volume_m3 : q->fbv.port_volume_m3;
    double k_line = (thesis ? 0.0 : lp->k_minor) + lp->k_extra;
    double f_rough4 = 0.0;
    if (lp->roughness_m > 0.0) { /* fully rough f_r = (2 log10(3.7 d / e))^-2 (von Karman, Nikuradse) */
        double g = 2.0 * log10(3.7 * lp->diameter_m / lp->roughness_m), f_r = 1.0 / (g * g);
        f_rough4 = f_r * f_r * f_r * f_r;
    }
    /* the segments are chosen for the default sub-step or a longer one, so
     * that a shorter line_substep (the CVODE reference) only loosens the cap */
    double p_hi = fabs(m->p_boyle) + q->atm_pa, h = fmax(q->line_substep_s, AB_LINE_SEGMENT_SUBSTEP_S);
    int segs = (int)lp->segments;
    for (; segs >= 1; segs--) {
        double v_piece = v_line / segs, worst = 0.0;
        ln->n = segs;
        for (int i = 0; i < segs; i++) ln->v_m3[i] = (i == 0 ? 0.5 * v_piece + v_port : v_piece);
        for (int i = 0; i < segs; i++) {
            ab_pipe_piece *pp = &ln->piece[i];
            pp->area_m2 = area;
            pp->d_m = lp->diameter_m;
            pp->l_over_d = lp->length_m / segs / lp->diameter_m;
            pp->k = k_line / segs;
            pp->f_rough4 = f_rough4;
            pp->q_scale = lp->diameter_m * lp->diameter_m / (m->gas.rt * mu * mu);
            pp->w_per_re = mu * area / lp->diameter_m;
            double v_down = i + 1 < segs ? ln->v_m3[i + 1] : v_chambers + 0.5 * v_piece;
            pp->cap_kg_s_pa = fmin(ln->v_m3[i], v_down) / (2.0 * m->gas.rt * h);
            worst = fmax(worst, cap_band_pa(pp, p_hi));
        }
        ln->cap_band_pa = worst;
        if (worst <= AB_LINE_CAP_BAND_PA) {
            ab_pipe_tab_build(ln, 16.0 * p_hi * p_hi * ln->piece[0].q_scale);   /* (2 P1)^2 x 4: margin */
            ln->y0 = m->ny;
            m->ny += segs;
            line_caps(ln, v_chambers, 0.5 * v_piece, q->line_substep_s, m->gas.rt);
            return 0.5 * v_piece;
        }
    }
    /* Even one piece lets the cap act above the band.  If the line's own
     * pressure drop at the valve's full (choked) flow is smaller still, its
     * friction cannot matter: lump it.  Otherwise keep the one piece: the
     * cap then only slows the last cap_band_pa of its equalisation. */
    const ab_pipe_piece *pp = &ln->piece[0];
    int phys = m->mode == AB_MODE_PHYSICAL;
    double a_in = n == AB_NODE_REAR ? q->relay.discharge_coeff * (phys ? q->relay.inlet_area_m2 : q->relay.orifice_area_m2)
                                    : q->fbv.discharge_coeff * (phys ? q->fbv.inlet_area_m2 : q->fbv.orifice_area_m2);
    double w_ref = a_in * m->gas.k_choked * p_hi, lo = 0.0, hi = 0.5 * p_hi;
    for (int it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        if (ab_pipe_flow(pp, p_hi, p_hi - mid, 0) < w_ref) lo = mid;
        else hi = mid;
    }
    if (hi >= ln->cap_band_pa) {
        ab_pipe_tab_build(ln, 16.0 * p_hi * p_hi * pp->q_scale);
        ln->y0 = m->ny;
        m->ny += 1;
        line_caps(ln, v_chambers, 0.5 * v_line, q->line_substep_s, m->gas.rt);
        return 0.5 * v_line;
    }
    ln->on = 0;
    ln->n = 0;
    return v_line + v_port;      /* the valve's delivery chamber joins the chambers too */
}

/* ---- init ------------------------------------------------------------------ */

const char *ab_mode_name(ab_mode mode)
{
    return mode == AB_MODE_THESIS ? "thesis" : mode == AB_MODE_PHYSICAL ? "physical" : "?";
}

int ab_mode_parse(const char *name, ab_mode *mode)
{
    if (strcmp(name, "thesis") == 0) { *mode = AB_MODE_THESIS; return 0; }
    if (strcmp(name, "physical") == 0) { *mode = AB_MODE_PHYSICAL; return 0; }
    return -1;
}

static int model_init(ab_model *m, const ab_params *p, ab_mode mode, const ab_effect_inst *effects, int n_effects,
                      char *err, size_t errlen);

int ab_model_init(ab_model *m, const ab_params *p, ab_mode mode, const ab_effect_inst *effects,
                  int n_effects, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    return model_init(m, p, mode, effects, n_effects, err, errlen);
}

int ab_model_reinit(ab_model *m, const ab_params *p, ab_mode mode, const ab_effect_inst *effects, int n_effects,
                    char *err, size_t errlen)
{
    /* everything zeroed but the lines' tables (ab_pipe_tab_build checks their key) */
    unsigned char *b = (unsigned char *)m;
    size_t at = 0;
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        size_t t0 = (size_t)((unsigned char *)&m->line[n].tab - b);
        memset(b + at, 0, t0 - at);
        at = t0 + sizeof m->line[n].tab;
    }
    memset(b + at, 0, sizeof *m - at);
    return model_init(m, p, mode, effects, n_effects, err, errlen);
}

static int model_init(ab_model *m, const ab_params *p, ab_mode mode, const ab_effect_inst *effects, int n_effects,
                      char *err, size_t errlen)
{
    if (mode != AB_MODE_THESIS && mode != AB_MODE_PHYSICAL) {
        snprintf(err, errlen, "unknown mode %d (valid: thesis, physical)", (int)mode);
        return -1;
    }
    /* the vehicle's own effects ([effects] of its file) come first */
    int n_total = n_effects + p->n_effects;
    if (n_effects < 0 || p->n_effects < 0 || n_total > AB_MAX_EFFECTS) {
        snprintf(err, errlen, "%d effects from the vehicle and %d given: at most %d in all", p->n_effects, n_effects,
                 AB_MAX_EFFECTS);
        return -1;
    }
    if (ab_params_check(p, err, errlen)) return -1;
    m->par = *p;
    m->mode = mode;
    m->ny = AB_Y_CORE;
    for (int i = 0; i < n_total; i++) {
        ab_effect_inst *e = &m->fx[m->nfx];
        *e = i < p->n_effects ? p->effects[i] : effects[i - p->n_effects];
        if (!e->def) { snprintf(err, errlen, "effect %d has no definition", i); return -1; }
        if (e->def->n_states < 0 || e->def->n_states > AB_EFFECT_MAX_STATES) {
            snprintf(err, errlen, "effect %s declares %d states (valid: 0 .. %d)", e->def->name,
                     e->def->n_states, AB_EFFECT_MAX_STATES);
            return -1;
        }
        for (int k = 0; k < e->def->n_params; k++) {
            const ab_effect_param *q = &e->def->params[k];
            double lo, hi;
            ab_effect_param_range(e->def, k, mode, &lo, &hi);
            if (!(e->p[k] >= lo && e->p[k] <= hi)) {
                snprintf(err, errlen, "effect %s: %s = %g %s is out of range in the %s mode (valid: %g .. %g %s)",
                         e->def->name, q->name, e->p[k], ab_dim_si(q->dim), ab_mode_name(mode), lo, hi, ab_dim_si(q->dim));
                return -1;
            }
        }
        if (e->channels && !e->def->measure) {
            snprintf(err, errlen, "effect %s: channels= is only for measured-output effects", e->def->name);
            return -1;
        }
        if (e->def->n_mem < 0 || e->def->n_mem > AB_FX_MEM - m->fx_mem_used) {
            snprintf(err, errlen, "effect %s needs %d doubles of step memory, %d of AB_FX_MEM = %d are left "
                     "(fewer effects with memory, or raise AB_FX_MEM)", e->def->name, e->def->n_mem,
                     AB_FX_MEM - m->fx_mem_used, AB_FX_MEM);
            return -1;
        }
        e->mem0 = m->fx_mem_used;
        m->fx_mem_used += e->def->n_mem;
        if (e->def->measure && e->def->n_states > 0) m->fx_measure_rhs = m->nfx + 1;   /* the chain up to it */
        if (e->def->measure && e->def->step) m->fx_step_ch = 1;
        if (e->def->step) m->fx_step = 1;
        e->y0 = m->ny;
        m->ny += e->def->n_states;
        m->nfx++;
        if (e->def->setup) {
            char e2[256];
            if (e->def->setup(e, &m->par, e2, sizeof e2)) {
                snprintf(err, errlen, "effect %s: %s", e->def->name, e2);
                return -1;
            }
        }
    }
    if (ab_params_check(&m->par, err, errlen)) return -1;

    const ab_params *q = &m->par;
    gas_init(&m->gas, q);
    m->p_back[AB_NODE_FRONT] = q->atm_pa;
    m->p_back[AB_NODE_REAR] = q->atm_pa;
    double tank0;
    if (mode == AB_MODE_THESIS) {
        /* Thesis convention (thesis-notes): states start at 0 and read as
         * gauge; the chamber back side is P_atm (eq. 2.3), the relay piston
         * has none (eq. 2.8: P_rv A_rv); the tanks sit at P_st. */
        m->p_zero = 0.0;
        m->p_back[AB_NODE_CONTROL] = 0.0;
        m->p_boyle = ab_params_boyle_pa(q);
        tank0 = m->p_boyle;
        if (q->relay.threshold_pa >= m->p_boyle) {
            snprintf(err, errlen, "relay.threshold = %g Pa (with any relay_crack or relay_opening) is not below the Boyle pressure P_st "
                     "= %g Pa: in the thesis mode the relay valve would never open (valid: below P_st)",
                     q->relay.threshold_pa, m->p_boyle);
            return -1;
        }
    } else {
        /* Absolute pressures; atmosphere behind every piston; the tanks
         * start at the compressor cut-in (R13 Annex 6 test condition). */
        m->p_zero = q->atm_pa;
        m->p_back[AB_NODE_CONTROL] = q->atm_pa;
        tank0 = q->atm_pa + q->supply_pa;
        m->p_boyle = q->atm_pa + fmax(q->supply_pa, q->compressor.enabled != 0 ? q->compressor.cut_out_pa : 0.0);
    }
    double v_cl = PI / 4 * q->control_line.diameter_m * q->control_line.diameter_m * q->control_line.length_m;
    /* The thesis mode lumps the control line with the relay node (eq. 2.24)
     * and has no other lines, unless an effect adds friction to one
     * (pipe_friction); the physical mode has all three (model.h). */
    for (int n = 0; n < AB_NODE_COUNT; n++)
        m->line[n].on = mode == AB_MODE_PHYSICAL || ab_params_line(q, n)->k_extra > 0.0;
    double lumped[AB_NODE_COUNT];
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        const ab_line_params *lp = ab_params_line(q, n);
        lumped[n] = lp->extra_volume_m3;
        if (m->line[n].on) lumped[n] = line_setup(m, n, lp);
        else if (n == AB_NODE_CONTROL) lumped[n] = v_cl;
    }
    m->node_v0[AB_NODE_FRONT] = q->front.volume0_m3 + lumped[AB_NODE_FRONT] / q->front.count;
    m->node_v0[AB_NODE_REAR] = q->rear.volume0_m3 + lumped[AB_NODE_REAR] / q->rear.count;
    m->node_v0[AB_NODE_CONTROL] = q->relay.volume0_m3 + lumped[AB_NODE_CONTROL];

    for (int n = 0; n < AB_NODE_COUNT; n++) {
        m->y[n * AB_Y_PER_NODE + AB_Y_P] = m->p_zero;
        m->piston[n] = AB_PISTON_SEATED;
        m->pc[n] = node_piston(q, n);
    }
    m->y[AB_Y_TANK_FRONT] = tank0;
    m->y[AB_Y_TANK_REAR] = tank0;
    for (int n = 0; n < AB_NODE_COUNT; n++)
        for (int i = 0; m->line[n].on && i < m->line[n].n; i++) m->y[m->line[n].y0 + i] = m->p_zero;
    m->compressor_on = 0;
    for (int pass = 0; pass < 2; pass++)    /* measure effects last: they may read the true channels */
        for (int i = 0; i < m->nfx; i++)
            if (m->fx[i].def->init && (m->fx[i].def->measure != NULL) == pass)
                m->fx[i].def->init(&m->fx[i], m, &m->y[m->fx[i].y0]);
    int worst = 0, pneu = 0;
    double h_stable = stable_substep(m, &worst, &pneu);
    m->h_max = h_stable;
    if (m->h_max > q->solver_substep_s) m->h_max = q->solver_substep_s;
    for (int n = 0; n < AB_NODE_COUNT; n++)
        if (m->line[n].on && m->h_max > q->line_substep_s) m->h_max = q->line_substep_s;
    /* refused for stiffness, not for a short sub-step the user asked for */
    if (h_stable < 1e-3 / AB_MAX_SUBSTEPS_PER_MS) {
        m->h_max = h_stable;
        static const char *const sec[AB_NODE_COUNT] = {"front_chamber", "relay", "rear_chamber"};
        static const char *const what[AB_NODE_COUNT] = {"front chambers", "relay control node", "rear chambers"};
        const char *fix = !pneu ? (worst == AB_NODE_CONTROL ? "raise %s.mass, or lower its damping / spring_rate / piston_area"
                                                            : "raise %s.mass, or lower its damping / spring_rate / area")
                          : worst == AB_NODE_CONTROL ? "raise relay.volume0 or control_line.length/diameter, or lower fbv.inlet_area (thesis: orifice_area)"
                          : worst == AB_NODE_FRONT ? "raise front_chamber.volume0, or lower fbv.inlet_area (thesis: orifice_area) / exhaust_area"
                          : "raise rear_chamber.volume0, or lower relay.inlet_area (thesis: orifice_area) / exhaust_area";
        char fixbuf[200];
        snprintf(fixbuf, sizeof fixbuf, fix, sec[worst]);
        snprintf(err, errlen, "parameters too stiff for a bounded real-time step: the %s (%s) would need an RK4 "
                 "sub-step of %.3g us (valid: >= %.3g us): %s", what[worst], pneu ? "orifice against its volume"
                 : "piston mass against its damping and springs", m->h_max * 1e6, 1e3 / AB_MAX_SUBSTEPS_PER_MS, fixbuf);
        return -1;
    }
    return 0;
}

/* ---- fixed-step solver -------------------------------------------------------- */

/* Largest eigenvalue magnitude per node, from the steepest parts of the
 * model: the linear band of the orifice law (conductance dw/dP) against the
 * smallest node volume, and the piston with its gas spring n P A^2 / V.
 * RK4 is stable for |lambda h| < 2.78 on the real axis; use 2.0. */
static double stable_substep(const ab_model *m, int *worst_node, int *pneumatic)
{
    const ab_params *p = &m->par;
    const gas *g = &m->gas;
    int phys = m->mode == AB_MODE_PHYSICAL;
    double a_fbv = phys ? p->fbv.inlet_area_m2 : p->fbv.orifice_area_m2;
    double a_rv = phys ? p->relay.inlet_area_m2 : p->relay.orifice_area_m2;
    double cda[AB_NODE_COUNT] = {p->fbv.discharge_coeff * a_fbv, p->fbv.discharge_coeff * a_fbv,
                                 p->relay.discharge_coeff * a_rv};
    double pmax = fabs(m->p_boyle) + p->atm_pa, h = 1.0;
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        const piston *pc = &m->pc[n];
        double v = m->node_v0[n];
        /* the valve delivers into its line's first node, if it has a line */
        double cnt = m->line[n].on ? 1.0 : pc->count, v_port = m->line[n].on ? m->line[n].v_m3[0] : v;
        double dwdp = cda[n] / cnt * g->k_unchoked * g->band_f / g->band;
        if (m->mode == AB_MODE_PHYSICAL) {
            /* the proportional seats: d(area)/dP = A / band */
            double band = n == AB_NODE_REAR ? p->relay.band_pa : p->fbv.band_pa;
            double aex = n == AB_NODE_REAR ? p->relay.discharge_coeff * p->relay.exhaust_area_m2
                                           : p->fbv.discharge_coeff * p->fbv.exhaust_area_m2;
            double amax = cda[n] > aex ? cda[n] : aex;
            dwdp += amax / band * pmax * g->k_choked / cnt;
            if (aex > cda[n])
                dwdp += (aex - cda[n]) / cnt * g->k_unchoked * g->band_f / g->band;
        }
        double lp = (m->line[n].on ? 1.0 : p->polytropic_n) * g->rt / v_port * dwdp;
        double kgas = p->polytropic_n * pmax * pc->area * pc->area / v;
        double lm = pc->damping / pc->mass + sqrt((pc->spring + kgas) / pc->mass);
        double l = lp > lm ? lp : lm;
        if (2.0 / l < h) { h = 2.0 / l; *worst_node = n; *pneumatic = lp > lm; }
    }
    return h;
}

static void rk4(const ab_model *m, double t, const double *y, double h, double *out)
{
    double k1[AB_MAX_STATES], k2[AB_MAX_STATES], k3[AB_MAX_STATES], k4[AB_MAX_STATES], tmp[AB_MAX_STATES];
    int n = m->ny;
    ab_model_rhs(m, t, y, k1);
    for (int i = 0; i < n; i++) tmp[i] = y[i] + 0.5 * h * k1[i];
    ab_model_rhs(m, t + 0.5 * h, tmp, k2);
    for (int i = 0; i < n; i++) tmp[i] = y[i] + 0.5 * h * k2[i];
    ab_model_rhs(m, t + 0.5 * h, tmp, k3);
    for (int i = 0; i < n; i++) tmp[i] = y[i] + h * k3[i];
    ab_model_rhs(m, t + h, tmp, k4);
    for (int i = 0; i < n; i++) out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* Integrates one sub-step of length h, locating events inside it. */
static void substep(ab_model *m, double h)
{
    double remaining = h;
    double g0[AB_N_EVENTS], g1[AB_N_EVENTS], y1[AB_MAX_STATES], ya[AB_MAX_STATES];
    for (int nev = 0; remaining > 0.0; nev++) {
        if (m->g_valid) memcpy(g0, m->g_cache, sizeof g0);
        else ab_model_events(m, m->y, g0);
        /* A transition already due at the start (g < 0) happens now. */
        int due = -1;
        for (int k = 0; k < AB_N_EVENTS; k++)
            if (g0[k] < 0.0) { due = k; break; }
        if (due >= 0 && nev < AB_MAX_EVENTS_PER_SUBSTEP) {
            ab_model_apply_event(m, due, m->y);
            continue;
        }
        rk4(m, m->t_s, m->y, remaining, y1);
        ab_model_events(m, y1, g1);
        int first = -1;
        double theta = 1.0;
        for (int k = 0; k < AB_N_EVENTS; k++) {
            if (g1[k] < 0.0 && g0[k] >= 0.0) {
                double th = g0[k] / (g0[k] - g1[k]);
                if (first < 0 || th < theta) { first = k; theta = th; }
            }
        }
        if (first < 0 || nev >= AB_MAX_EVENTS_PER_SUBSTEP) {
            memcpy(m->y, y1, sizeof(double) * (size_t)m->ny);
            m->t_s += remaining;
            memcpy(m->g_cache, g1, sizeof g1);
            m->g_valid = 1;
            break;
        }
        /* Illinois regula falsi on theta in [lo, hi]: g(lo) >= 0 > g(hi). */
        double lo = 0.0, hi = 1.0, glo = g0[first], ghi = g1[first];
        double yhi[AB_MAX_STATES];
        memcpy(yhi, y1, sizeof(double) * (size_t)m->ny);
        for (int it = 0; it < AB_EVENT_ITER && (hi - lo) * remaining > 1e-9; it++) {
            double th = hi - ghi * (hi - lo) / (ghi - glo);
            if (!(th > lo && th < hi)) th = 0.5 * (lo + hi);
            rk4(m, m->t_s, m->y, th * remaining, ya);
            double ga[AB_N_EVENTS];
            ab_model_events(m, ya, ga);
            if (ga[first] < 0.0) { hi = th; ghi = ga[first]; memcpy(yhi, ya, sizeof(double) * (size_t)m->ny); glo *= 0.5; }
            else { lo = th; glo = ga[first]; ghi *= 0.5; }
        }
        memcpy(m->y, yhi, sizeof(double) * (size_t)m->ny);
        m->t_s += hi * remaining;
        remaining -= hi * remaining;
        ab_model_apply_event(m, first, m->y);
    }
    m->substeps++;
}

int ab_model_step(ab_model *m, const ab_input *in, double dt_s)
{
    if (!(dt_s > 0.0 && dt_s <= AB_MAX_DT_S)) return -1;
    double pedal = in ? in->pedal : 0.0, force = in ? in->pedal_force_n : 0.0;
    if (!isfinite(pedal) || pedal < 0.0) pedal = 0.0;
    if (pedal > 1.0) pedal = 1.0;
    if (!isfinite(force) || force < 0.0) force = 0.0;
    m->in.source = in && in->source == AB_PEDAL_FORCE ? AB_PEDAL_FORCE : AB_PEDAL_TRAVEL;
    m->in.pedal_force_n = force;
    /* Thesis: the FBV area is proportional to the pedal force, 1 N -> A_v
     * (section 5.1.1.1); the travel input reads as that unit force. */
    if (m->in.source == AB_PEDAL_FORCE && m->mode == AB_MODE_THESIS) pedal = force > 1.0 ? 1.0 : force;
    m->in.pedal = pedal;
    for (int k = 0; k < 2; k++) {
        double w = in ? in->w_draw_kg_s[k] : 0.0;
        m->in.w_draw_kg_s[k] = isfinite(w) && w > 0.0 ? w : 0.0;
    }
    m->g_valid = 0;       /* the caller may have changed y or the effects' inputs */
    if (m->fx_step) {     /* the discrete hooks, once per step (effect.h) */
        double ch[AB_CH_COUNT];
        if (m->fx_step_ch) ab_model_channels(m, ch);
        ab_step_ctx sc = {.t_s = m->t_s, .dt_s = dt_s, .command = raw_command(m)};
        for (int i = 0; i < m->nfx; i++) {
            const ab_effect_inst *e = &m->fx[i];
            sc.mem = &m->fx_mem[e->mem0];
            sc.channel = e->def->measure ? ch : NULL;      /* computed when such a step hook exists */
            if (e->def->step && !e->idle)
                e->def->step(e, m, &sc);
            if (m->fx_step_ch) measure_one(m, e, m->t_s, m->y, NULL, ch);
        }
    }
    double t_end = m->t_s + dt_s;
    int nsub = (int)ceil(dt_s / m->h_max - 1e-9);
    if (nsub < 1) nsub = 1;
    for (int i = 0; i < nsub; i++) {
        double h = (t_end - m->t_s) / (double)(nsub - i);
        substep(m, h);
    }
    m->t_s = t_end;
    m->steps++;
    return 0;
}

double ab_model_chamber_air_kg(const ab_model *m, int axle)
{
    int n = axle ? AB_NODE_REAR : AB_NODE_FRONT;
    const ab_chamber_params *c = axle ? &m->par.rear : &m->par.front;
    const double *yn = &m->y[n * AB_Y_PER_NODE];
    return yn[AB_Y_P] * (c->volume0_m3 + c->area_m2 * yn[AB_Y_X]) * c->count / m->gas.rt; /* eqs. 2.19, 2.20 */
}

void ab_model_output(const ab_model *m, ab_output *o)
{
    eval ev;
    evaluate(m, m->t_s, m->y, NULL, 1, &ev);
    memset(o, 0, sizeof *o);
    o->t_s = m->t_s;
    double ch[AB_CH_COUNT];
    true_channels(m, &ev, m->y, ch);
    measure_chain(m, m->t_s, m->y, NULL, ch);     /* what the sensors report */
    o->p_front_pa = ch[AB_CH_FRONT];
    o->p_rear_pa = ch[AB_CH_REAR];
    o->p_control_pa = ch[AB_CH_CONTROL];
    o->p_22_pa = ch[AB_CH_22];
    o->p_21_pa = ch[AB_CH_21];
    o->p_tank_front_pa = ch[AB_CH_TANK_FRONT];
    o->p_tank_rear_pa = ch[AB_CH_TANK_REAR];
    o->x_front_m = m->y[AB_NODE_FRONT * AB_Y_PER_NODE + AB_Y_X];
    o->x_rear_m = m->y[AB_NODE_REAR * AB_Y_PER_NODE + AB_Y_X];
    o->x_relay_m = m->y[AB_NODE_CONTROL * AB_Y_PER_NODE + AB_Y_X];
    o->w_front_kg_s = ev.c[AB_NODE_FRONT].w_kg_s;
    o->w_rear_kg_s = ev.c[AB_NODE_REAR].w_kg_s;
    o->w_control_kg_s = m->line[AB_NODE_CONTROL].on ? ev.w_in[AB_NODE_CONTROL] - ev.w_ex[AB_NODE_CONTROL]
                                                    : ev.c[AB_NODE_CONTROL].w_kg_s;
    double mass = (m->y[AB_Y_TANK_FRONT] * m->par.tank_volume_front_m3 + m->y[AB_Y_TANK_REAR] * m->par.tank_volume_rear_m3);
    for (int n = 0; n < AB_NODE_COUNT; n++)
        mass += ev.c[n].p * ev.c[n].volume_m3 * m->pc[n].count;
    for (int n = 0; n < AB_NODE_COUNT; n++)
        for (int i = 0; m->line[n].on && i < m->line[n].n; i++) mass += m->y[m->line[n].y0 + i] * m->line[n].v_m3[i];
    o->m_air_kg = mass / m->gas.rt;
    for (int i = 0; i < m->nfx; i++)
        if (m->fx[i].def->mass) o->m_air_kg += m->fx[i].def->mass(&m->fx[i], m, &m->y[m->fx[i].y0]);
    o->m_exhausted_kg = m->y[AB_Y_M_EXHAUST];
    o->m_charged_kg = m->y[AB_Y_M_CHARGED];
    if (m->compressor_on) o->flags |= AB_FLAG_COMPRESSOR_ON;
    static const uint32_t seat[3] = {AB_FLAG_FRONT_SEATED, AB_FLAG_RELAY_SEATED, AB_FLAG_REAR_SEATED};
    static const uint32_t stop[3] = {AB_FLAG_FRONT_STOP, AB_FLAG_RELAY_STOP, AB_FLAG_REAR_STOP};
    static const uint32_t chk[3] = {AB_FLAG_FRONT_CHOKED, AB_FLAG_CONTROL_CHOKED, AB_FLAG_REAR_CHOKED};
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        if (m->piston[n] == AB_PISTON_SEATED) o->flags |= seat[n];
        if (m->piston[n] == AB_PISTON_STOP) o->flags |= stop[n];
        if (ev.choked[n]) o->flags |= chk[n];
    }
    if (m->valve_front_open) o->flags |= AB_FLAG_FRONT_VALVE_OPEN;
    if (m->valve_relay_open) o->flags |= AB_FLAG_RELAY_VALVE_OPEN;
}
