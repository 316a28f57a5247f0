/* rt_vehicle.c — the vehicle layer, XBR/EBS and the ABS plant in the HIL
 * node's cycle (rt.h "Vehicle, XBR, ABS" is the manual; rt_vehicle.h the
 * state).  Everything after rt_vehicle_init is allocation-free and bounded. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "effect.h"
#include "j1939_xbr.h"
#include "rt.h"

#define RT_EBS_SUBSTEP_S 0.25e-3 /* modulator integration step (as the core's line sub-step) */

bool rt_vehicle_is_pedal_source(const rt_node *n, int src)
{
    return n->src[src].sig[RT_IN_PEDAL_TRAVEL_PCT] >= 0 || n->src[src].sig[RT_IN_PEDAL_FORCE_N] >= 0;
}

static bool src_fresh(const rt_source *s, int64_t k)
{
    return s->last_tick >= 0 && (uint64_t)(k - s->last_tick) <= s->timeout_ticks && !s->invalid;
}

int rt_vehicle_init(rt_node *n, char *err, size_t errlen)
{
    rt_vehicle *v = &n->veh;
    memset(v, 0, sizeof *v);
    v->xbr_src = -1;
    for (int w = 0; w < AB_N_WHEELS; w++)
        v->abs_src[w] = -1;
    bool abs_bound = false;
    for (int i = 0; i < n->n_src; i++) {
        const rt_source *s = &n->src[i];
        if (s->sig[RT_IN_XBR_DEMAND] >= 0 && v->xbr_src < 0)
            v->xbr_src = i;
        for (int w = 0; w < AB_N_WHEELS; w++)
            if (s->sig[RT_IN_ABS_FL + w] >= 0 && v->abs_src[w] < 0) {
                v->abs_src[w] = i;
                abs_bound = true;
            }
        if (rt_vehicle_is_pedal_source(n, i) && (s->sig[RT_IN_XBR_DEMAND] >= 0 || abs_bound)) {
            snprintf(err, errlen,
                     "input message %s carries a pedal quantity and XBR or ABS commands: bind them to "
                     "separate messages (each has its own timeout and monitor)",
                     s->msg->name);
            return -1;
        }
    }
    if (v->xbr_src >= 0 && n->src[v->xbr_src].sig[RT_IN_XBR_MODE] < 0) {
        snprintf(err, errlen,
                 "input message %s binds xbr_demand_m_s2 but not xbr_control_mode (both are needed: "
                 "J1939-71 SPN 2920 and 2916)",
                 n->src[v->xbr_src].msg->name);
        return -1;
    }
    if (v->xbr_src >= 0 && n->cfg.xbr_timeout_us > 0) {
        rt_source *s = &n->src[v->xbr_src];
        s->timeout_ticks = (n->cfg.xbr_timeout_us + n->cfg.period_us - 1) / n->cfg.period_us;
    }
    v->system_state = v->xbr_src >= 0 ? RT_XBR_STATE_ANY : RT_XBR_STATE_NA;
    ab_ebs_default(&v->ep);
    /* The node's tuning, closed around these modulators and the default vehicle
     * (serial): 3.72 bar at the axles hold 3.0 m/s^2 from 80 km/h, so the
     * feed-forward carries the demand and a slow integrator, held while the
     * pressure rises (|e| > 0.3 m/s^2), trims the rest; a proportional term
     * overshoots (ebs.h's defaults: 0.46 m/s^2 beyond a -3 m/s^2 demand). */
    v->ep.ff_pa_per_m_s2 = 1.24e5;
    v->ep.kp_pa_per_m_s2 = 0.0;
    v->ep.ki_pa_per_m_s = 1e5;
    v->ep.i_band_m_s2 = 0.3;
    ab_ebs_reset(&v->ebs);
    if (n->cfg.dyn == NULL || !n->cfg.dyn->present) {
        if (n->cfg.speed_m_s > 0.0) {
            snprintf(err, errlen,
                     "an initial speed needs the vehicle layer: vehicle %s has no vehicle dynamics "
                     "(model/dynamics.h)",
                     n->model.par.name);
            return -1;
        }
        if (v->xbr_src >= 0 || abs_bound) {
            snprintf(err, errlen,
                     "the map binds XBR or ABS commands, but vehicle %s has no vehicle dynamics "
                     "(model/dynamics.h): the EBS loop and the wheels need them",
                     n->model.par.name);
            return -1;
        }
        return 0;
    }
    if (ab_dyn_init(&v->dyn, n->cfg.dyn, &n->model.par, &n->model, n->cfg.speed_m_s, err, errlen) != 0)
        return -1;
    v->dyn.modulators_on = abs_bound;
    v->on = true;
    return 0;
}

void rt_vehicle_input(rt_node *n, int64_t k)
{
    rt_vehicle *v = &n->veh;
    bool was = v->xbr_active;
    v->xbr_active = false;
    v->xbr_demand = 0.0;
    if (v->xbr_src >= 0) {
        const rt_source *s = &n->src[v->xbr_src];
        v->system_state = s->invalid ? RT_XBR_STATE_NONE : RT_XBR_STATE_ANY;
        double mode = s->value[RT_IN_XBR_MODE], dem = s->value[RT_IN_XBR_DEMAND];
        /* EBI mode 1 (SPN 2914): only endurance brakes may realise the demand; this brake
         * system has none (no retarder in the model), so it does not take XBR control */
        bool ebi_only = s->sig[RT_IN_XBR_EBI] >= 0 && s->value[RT_IN_XBR_EBI] == (double)XBR_EBI_ENDURANCE_ONLY;
        if (src_fresh(s, k) && isfinite(mode) && isfinite(dem) && !ebi_only &&
            ((unsigned)mode == XBR_MODE_ADDITION || (unsigned)mode == XBR_MODE_MAXIMUM)) {
            v->xbr_active = true;
            v->xbr_mode = (unsigned)mode;
            v->xbr_demand = dem;
        }
    }
    if (was && !v->xbr_active)
        v->xbr_releases++;
    bool abs = false;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        v->sol[w] = 0; /* no fresh command: solenoids off (apply) = braking without ABS */
        if (v->abs_src[w] < 0)
            continue;
        const rt_source *s = &n->src[v->abs_src[w]];
        double c = s->value[RT_IN_ABS_FL + w];
        if (src_fresh(s, k) && isfinite(c) && c >= 0.0)
            v->sol[w] = (unsigned)c & (AB_MOD_HOLD | AB_MOD_EXHAUST);
        abs |= v->sol[w] != 0;
    }
    v->abs_active = abs;
}

/* One axle's electro-pneumatic modulator over h: a balanced relay valve whose
 * control is the pilot (rt_vehicle.h): seats open in proportion to the error,
 * fully at RT_EBS_BAND_PA; orifice flow eqs. 2.10-2.16 (ab_orifice_flow);
 * isothermal node of the axle's chambers at full stroke (dp/dt = R T w / V). */
static double modulator(const rt_node *n, double p_mod_g, double p_pilot_g, double p_tank_g, double vol_m3, double h)
{
    const ab_gas *g = &n->model.gas;
    double atm = n->model.par.atm_pa;
    double p = p_mod_g + atm, e = p_pilot_g - p_mod_g;
    double open_in = fmin(fmax(e / RT_EBS_BAND_PA, 0.0), 1.0), open_ex = fmin(fmax(-e / RT_EBS_BAND_PA, 0.0), 1.0);
    double w = 0.0;
    if (open_in > 0.0 && p_tank_g + atm > p)
        w += ab_orifice_flow(g, RT_EBS_CD * RT_EBS_INLET_AREA_M2 * open_in, p_tank_g + atm, p, NULL);
    if (open_ex > 0.0)
        w -= ab_orifice_flow(g, RT_EBS_CD * RT_EBS_EXHAUST_AREA_M2 * open_ex, p, atm, NULL);
    double pn = p + g->rt * w / vol_m3 * h - atm;
    /* the seat closes at the pilot: the step cannot cross it (nor the tank, nor the atmosphere) */
    double lo = e >= 0.0 ? p_mod_g : fmax(p_pilot_g, 0.0),
           hi = e >= 0.0 ? fmin(p_pilot_g, fmax(p_tank_g, p_mod_g)) : p_mod_g;
    return fmin(fmax(pn, lo), fmax(lo, hi));
}

void rt_vehicle_draw(rt_node *n, double dt_s)
{
    rt_vehicle *v = &n->veh;
    for (int a = 0; a < 2; a++) {
        n->input.w_draw_kg_s[a] = v->on ? v->m_draw_pending_kg[a] / dt_s : 0.0;
        v->m_tank_kg += v->on ? v->m_draw_pending_kg[a] : 0.0;
        v->m_draw_pending_kg[a] = 0.0;
    }
}

void rt_vehicle_step(rt_node *n, double dt_s)
{
    rt_vehicle *v = &n->veh;
    if (!v->on)
        return;
    ab_output o;
    ab_model_output(&n->model, &o);
    const double p_core[2] = {o.p_front_pa, o.p_rear_pa}, p_tank[2] = {o.p_tank_front_pa, o.p_tank_rear_pa};
    const ab_chamber_params *ch[2] = {&n->model.par.front, &n->model.par.rear};
    double dem[2] = {0.0, 0.0};
    if (v->xbr_active) {
        /* the driver's deceleration, from the pneumatic axle pressure through the
         * controller's own feed-forward (its inverse): pedal and XBR combine by the mode */
        double d_drv = fmax(fmax(p_core[0], p_core[1]), 0.0) / v->ep.ff_pa_per_m_s2;
        double d_xbr = fmax(-v->xbr_demand, 0.0);
        v->target = v->xbr_mode == XBR_MODE_ADDITION ? d_xbr + d_drv : fmax(d_xbr, d_drv);
        ab_ebs_step(&v->ebs, &v->ep, -v->target, v->dyn.out.a_m_s2, dt_s, dem);
    } else {
        v->target = 0.0;
        ab_ebs_reset(&v->ebs);
    }
    int nsub = (int)ceil(dt_s / RT_EBS_SUBSTEP_S - 1e-9);
    if (nsub < 1)
        nsub = 1;
    double h = dt_s / nsub;
    for (int a = 0; a < 2; a++) {
        double vol = ch[a]->count * ch[a]->volume_max_m3;
        for (int i = 0; i < nsub; i++) {
            v->p_pilot[a] += (dem[a] - v->p_pilot[a]) * fmin(1.0, h / RT_EBS_PILOT_TAU_S);
            double p0 = v->p_mod[a];
            v->p_mod[a] = modulator(n, v->p_mod[a], v->p_pilot[a], p_tank[a], vol, h);
            /* isothermal node: the mass it gained came from the tank (inlet seat), what it
             * lost went out of its exhaust (the seats are never open together, modulator()) */
            double dm = (v->p_mod[a] - p0) * vol / n->model.gas.rt;
            if (dm > 0.0) {
                v->m_draw_pending_kg[a] += dm;
                v->m_drawn_kg += dm;
            } else
                v->m_vented_kg -= dm;
        }
        v->p_axle[a] = fmax(p_core[a], v->p_mod[a]);
    }
    ab_dyn_input in;
    ab_dyn_input_from(&in, &o);
    in.p_front_pa = v->p_axle[0];
    in.p_rear_pa = v->p_axle[1];
    /* the EBS's pressure above the pneumatic one: its push rods are where the
     * pneumatic ones are at such a pressure, against the lining (stroke_max) */
    for (int a = 0; a < 2; a++)
        if (v->p_mod[a] > p_core[a] && v->p_mod[a] * ch[a]->area_m2 > ch[a]->preload_n) {
            if (a == 0)
                in.x_front_m = ch[a]->stroke_max_m;
            else
                in.x_rear_m = ch[a]->stroke_max_m;
        }
    for (int w = 0; w < AB_N_WHEELS; w++)
        in.solenoid[w] = v->sol[w];
    (void)ab_dyn_step(&v->dyn, &in, dt_s);
    if (v->dyn.modulators_on) {
        /* the wheels' air out of the tanks, over the next model step: what the inlets passed
         * beyond what the upstream's accounts already took for the chambers, the core's
         * chambers and the EBS modulators' nodes (the chambers' volume too, drawn above) */
        double core[2], dr[2];
        for (int a = 0; a < 2; a++)
            core[a] = ab_model_chamber_air_kg(&n->model, a) +
                      v->p_mod[a] * ch[a]->count * ch[a]->volume_max_m3 / n->model.gas.rt;
        ab_dyn_modulator_draw(&v->dyn, core, dr);
        for (int a = 0; a < 2; a++) {
            v->m_draw_pending_kg[a] += dr[a];
            v->m_abs_drawn_kg += dr[a];
        }
    }
}

void rt_vehicle_outputs(const rt_node *n, double *qv)
{
    const rt_vehicle *v = &n->veh;
    const ab_dyn_output *y = &v->dyn.out;
    bool on = v->on;
    qv[RT_OUT_V] = on ? y->v_m_s : 0.0;
    qv[RT_OUT_A] = on ? y->a_m_s2 : 0.0;
    qv[RT_OUT_S] = on ? y->s_m : 0.0;
    qv[RT_OUT_N_FRONT] = on ? y->n_front_n : 0.0;
    qv[RT_OUT_N_REAR] = on ? y->n_rear_n : 0.0;
    double smax = 0.0;
    for (int w = 0; w < AB_N_WHEELS && on; w++)
        smax = fmax(smax, y->w[w].slip);
    qv[RT_OUT_SLIP_MAX] = smax;
    double vfa = on ? 0.5 * (y->w[AB_WHEEL_FL].speed_m_s + y->w[AB_WHEEL_FR].speed_m_s) : 0.0;
    qv[RT_OUT_V_FRONT_AXLE] = vfa;
    for (int w = 0; w < AB_N_WHEELS; w++) {
        qv[RT_OUT_W_FL + w] = on ? y->w[w].speed_m_s : 0.0;
        qv[RT_OUT_SLIP_FL + w] = on ? y->w[w].slip : 0.0;
        qv[RT_OUT_REL_FL + w] = on ? y->w[w].speed_m_s - vfa : 0.0; /* EBC2: relative to the front axle speed */
    }
    qv[RT_OUT_ABS_ACTIVE] = v->abs_active ? 1.0 : 0.0;
    bool pressed = n->input.pedal > 0.005 || n->input.pedal_force_n > 5.0;
    qv[RT_OUT_EBS_SWITCH] = pressed ? 1.0 : 0.0;
    qv[RT_OUT_PEDAL_POS] = 100.0 * n->input.pedal;
    qv[RT_OUT_XBR_STATE] = (double)v->system_state;
    unsigned am = v->xbr_active ? (v->xbr_mode == XBR_MODE_ADDITION ? RT_XBR_ACTIVE_ADDITION : RT_XBR_ACTIVE_MAXIMUM)
                                : (pressed ? RT_XBR_ACTIVE_DRIVER : RT_XBR_ACTIVE_NONE);
    qv[RT_OUT_XBR_ACTIVE] = (double)am;
    /* XBR acceleration limit: what the road allows, -mu_peak g of the weaker side */
    double lim = 0.0;
    if (on) {
        double pk = fmin(ab_burckhardt_peak(v->dyn.coef[AB_WHEEL_FL], NULL),
                         ab_burckhardt_peak(v->dyn.coef[AB_WHEEL_FR], NULL));
        lim = -pk * AB_DYN_G;
    }
    qv[RT_OUT_XBR_LIMIT] = lim;
    double sa = 255.0; /* SPN 1481: not available when no external device controls the brakes */
    if (v->xbr_active) {
        const dbc_message *m = n->src[v->xbr_src].msg;
        sa = (double)(m->id & 0xFFu);
    }
    qv[RT_OUT_CTRL_SA] = sa;
}

long rt_vehicle_checksum(const rt_node *n, uint32_t id, bool ext, const uint8_t *data, size_t len)
{
    (void)n;
    if (!ext || len != 8 || ((id >> 16) & 0x3FFu) != (XBR_PGN >> 8))
        return -1;
    return (long)xbr_checksum(data, id);
}
