/* rt_node.c — binding a DBC + map to the model, and the one cycle function
 * (rt.h is the manual). Everything after rt_node_init is allocation-free. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rt.h"
#include "rt_fault.h"

const dbc_quantity rt_input_quantities[RT_IN_COUNT] = {
    [RT_IN_PEDAL_TRAVEL_PCT] = {"pedal_travel_pct", "%"},
    [RT_IN_PEDAL_FORCE_N] = {"pedal_force_n", "N"},
    /* XBR (J1939-71 SPN 2920, 2916, 2914, 2915, 4099) and ABS modulator commands (rt_vehicle.c) */
    [RT_IN_XBR_DEMAND] = {"xbr_demand_m_s2", "m/s2"},
    [RT_IN_XBR_MODE] = {"xbr_control_mode", "1"},
    [RT_IN_XBR_EBI] = {"xbr_ebi_mode", "1"},
    [RT_IN_XBR_PRIORITY] = {"xbr_priority", "1"},
    [RT_IN_XBR_URGENCY] = {"xbr_urgency_pct", "%"},
    [RT_IN_ABS_FL] = {"abs_cmd_fl", "1"},
    [RT_IN_ABS_FR] = {"abs_cmd_fr", "1"},
    [RT_IN_ABS_RL] = {"abs_cmd_rl", "1"},
    [RT_IN_ABS_RR] = {"abs_cmd_rr", "1"},
    /* the runtime fault command (rt.h, "Fault command") */
    [RT_IN_FAULT_ID] = {"fault_id", "1"},
    [RT_IN_FAULT_TARGET] = {"fault_target", "1"},
    [RT_IN_FAULT_ENABLE] = {"fault_enable", "1"},
    [RT_IN_FAULT_VALUE] = {"fault_value", "1"},
    [RT_IN_FAULT_RAMP] = {"fault_ramp_s", "s"},
    [RT_IN_FAULT_SIGNAL] = {"fault_signal", "1"},
};

/* clang-format off */
const dbc_quantity rt_output_quantities[RT_OUT_COUNT] = {
#define RT_OUT_Q_(id, field, unit, ...) [RT_OUT_##id] = {#field, unit},
    AB_OUTPUTS(RT_OUT_Q_)
#undef RT_OUT_Q_
    /* the vehicle layer (model/dynamics.h) and the brake system's feedback (rt_vehicle.c) */
    [RT_OUT_V] = {"v_m_s", "m/s"},
    [RT_OUT_A] = {"a_m_s2", "m/s2"},
    [RT_OUT_S] = {"s_m", "m"},
    [RT_OUT_N_FRONT] = {"n_front_n", "N"},
    [RT_OUT_N_REAR] = {"n_rear_n", "N"},
    [RT_OUT_W_FL] = {"v_wheel_fl_m_s", "m/s"},
    [RT_OUT_W_FR] = {"v_wheel_fr_m_s", "m/s"},
    [RT_OUT_W_RL] = {"v_wheel_rl_m_s", "m/s"},
    [RT_OUT_W_RR] = {"v_wheel_rr_m_s", "m/s"},
    [RT_OUT_SLIP_FL] = {"slip_fl", "1"},
    [RT_OUT_SLIP_FR] = {"slip_fr", "1"},
    [RT_OUT_SLIP_RL] = {"slip_rl", "1"},
    [RT_OUT_SLIP_RR] = {"slip_rr", "1"},
    [RT_OUT_V_FRONT_AXLE] = {"v_front_axle_m_s", "m/s"},
    [RT_OUT_REL_FL] = {"v_rel_fl_m_s", "m/s"},
    [RT_OUT_REL_FR] = {"v_rel_fr_m_s", "m/s"},
    [RT_OUT_REL_RL] = {"v_rel_rl_m_s", "m/s"},
    [RT_OUT_REL_RR] = {"v_rel_rr_m_s", "m/s"},
    [RT_OUT_ABS_ACTIVE] = {"abs_active", "1"},
    [RT_OUT_EBS_SWITCH] = {"ebs_brake_switch", "1"},
    [RT_OUT_PEDAL_POS] = {"brake_pedal_pct", "%"},
    [RT_OUT_CTRL_SA] = {"brake_control_sa", "1"},
    [RT_OUT_XBR_STATE] = {"xbr_system_state", "1"},
    [RT_OUT_XBR_ACTIVE] = {"xbr_active_mode", "1"},
    [RT_OUT_XBR_LIMIT] = {"xbr_accel_limit_m_s2", "m/s2"},
    [RT_OUT_SLIP_MAX] = {"slip_max", "1"},
};
/* clang-format on */

void rt_config_defaults(rt_config *c)
{
    memset(c, 0, sizeof *c);
    c->period_us = RT_DEFAULT_PERIOD_US;
    c->prio = RT_DEFAULT_PRIO;
    c->cpu = -1;
    c->failsafe = RT_FAILSAFE_RELEASE;
    c->pedal_source = AB_PEDAL_TRAVEL;
    c->max_catchup_us = RT_DEFAULT_MAX_CATCHUP_US;
    c->status_msg = "HIL_Status";
    c->fault_status_msg = "HIL_FaultStatus";
    c->counter_max_delta = 1;
    c->bad_frames_failsafe = 3;
    c->rate_min_pct = 0;   /* off: see rt.h, input monitor */
    c->record_ifname = "vcan0";
    c->record_flush_ms = 20;
}

static bool ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

static long find_suffix(const dbc_message *m, const char *suffix)
{
    for (size_t i = 0; i < m->n_signals; i++)
        if (ends_with(m->signals[i].name, suffix))
            return (long)i;
    return -1;
}

/* Sum of the bytes of data[0..len) that the checksum signal does not touch. */
static unsigned checksum_of(const dbc_signal *cks, const uint8_t *data, size_t len)
{
    uint8_t mask[DBC_MAX_FRAME_BYTES] = {0};
    (void)dbc_raw_insert(cks, ~(uint64_t)0, mask, len);
    unsigned sum = 0;
    for (size_t i = 0; i < len; i++)
        if (mask[i] == 0)
            sum += data[i];
    return sum & 0xFFu;
}

static int find_tx(rt_node *n, const dbc_message *m)
{
    for (int i = 0; i < n->n_tx; i++)
        if (n->tx[i].msg == m)
            return i;
    return -1;
}

static int add_tx(rt_node *n, const dbc_message *m, char *err, size_t errlen)
{
    int i = find_tx(n, m);
    if (i >= 0)
        return i;
    if (n->n_tx >= RT_MAX_TX_MSGS) {
        snprintf(err, errlen, "more than %d output messages", RT_MAX_TX_MSGS);
        return -1;
    }
    if (m->n_signals > RT_MAX_SIGNALS || m->dlc_bytes > 8) {
        snprintf(err, errlen, "output message %s: %zu signals, %u bytes (at most %d signals, 8 bytes)", m->name,
                 m->n_signals, m->dlc_bytes, RT_MAX_SIGNALS);
        return -1;
    }
    rt_tx_msg *t = &n->tx[n->n_tx];
    memset(t, 0, sizeof *t);
    t->msg = m;
    for (size_t s = 0; s < RT_MAX_SIGNALS; s++)
        t->quantity[s] = -1;
    t->counter_sig = -1;
    t->checksum_sig = -1;
    uint64_t cyc_us = (uint64_t)(m->cycle_time_ms > 0 ? m->cycle_time_ms : 0) * 1000u;
    t->cycle_ticks = (uint32_t)((cyc_us + n->cfg.period_us / 2) / n->cfg.period_us);
    if (cyc_us > 0 && t->cycle_ticks == 0)
        t->cycle_ticks = 1;
    return n->n_tx++;
}

static int add_source(rt_node *n, const dbc_message *m, char *err, size_t errlen)
{
    for (int i = 0; i < n->n_src; i++)
        if (n->src[i].msg == m)
            return i;
    if (n->n_src >= RT_MAX_SOURCES) {
        snprintf(err, errlen, "more than %d pedal input messages", RT_MAX_SOURCES);
        return -1;
    }
    if (m->n_signals > RT_MAX_SIGNALS) {
        snprintf(err, errlen, "input message %s: %zu signals (at most %d)", m->name, m->n_signals, RT_MAX_SIGNALS);
        return -1;
    }
    rt_source *s = &n->src[n->n_src];
    memset(s, 0, sizeof *s);
    s->msg = m;
    for (int q = 0; q < RT_IN_COUNT; q++) {
        s->sig[q] = -1;
        s->value[q] = NAN;
    }
    s->counter_sig = find_suffix(m, "Counter");
    s->checksum_sig = find_suffix(m, "Checksum");
    uint64_t to_us = n->cfg.input_timeout_us;
    if (to_us == 0)
        to_us = m->cycle_time_ms > 0 ? 3u * (uint64_t)m->cycle_time_ms * 1000u : 100000u;
    s->timeout_ticks = (to_us + n->cfg.period_us - 1) / n->cfg.period_us;
    s->last_tick = -1;
    s->last_counter = -1;
    return n->n_src++;
}

/* Send on change (rt.h): the messages with a token bucket and signals with a
 * HilOnChangeDelta in the DBC. */
static int init_on_change(rt_node *n, char *err, size_t errlen)
{
    for (int i = 0; i < n->n_tx; i++) {
        rt_tx_msg *x = &n->tx[i];
        const dbc_message *m = x->msg;
        x->last_tx_tick = -1;
        if (n->cfg.cyclic_only || x->is_status || x->is_fault_status || x->cycle_ticks == 0 ||
            (m->spont_rate_per_s <= 0 && m->spont_burst <= 0))
            continue;
        for (size_t s = 0; s < m->n_signals; s++) {
            const dbc_signal *sg = &m->signals[s];
            const dbc_attr_value *d = dbc_attr_get(n->db, sg->attrs, sg->n_attrs, "HilOnChangeDelta");
            if (d == NULL || !(d->number > 0.0) || x->quantity[s] < 0)
                continue;
            if (x->n_oc >= RT_OC_MAX) {
                snprintf(err, errlen, "message %s: more than %d signals with a HilOnChangeDelta", m->name, RT_OC_MAX);
                return -1;
            }
            x->oc_sig[x->n_oc] = (int16_t)s;
            x->oc_delta[x->n_oc] = d->number;
            x->oc_last[x->n_oc] = 0.0;
            x->n_oc++;
        }
        uint64_t gap_us = (uint64_t)m->delay_time_ms * 1000u;
        x->gap_ticks = (uint32_t)((gap_us + n->cfg.period_us - 1) / n->cfg.period_us);
        if (x->gap_ticks == 0)
            x->gap_ticks = 1;
        x->tokens_cap = x->tokens = (uint64_t)(m->spont_burst > 0 ? m->spont_burst : 1) * 1000000u;
        x->refill_per_tick = (uint64_t)m->spont_rate_per_s * n->cfg.period_us;
        x->bucket_tick = 0;
    }
    return 0;
}

int rt_node_init(rt_node *n, const rt_config *cfg, const dbc_db *db, const dbc_map *map,
                 const ab_params *params, ab_mode mode, const ab_effect_inst *fx, int n_fx,
                 char *err, size_t errlen)
{
    memset(n, 0, sizeof *n);
    n->cfg = *cfg;
    n->db = db;
    n->map = map;
    if (cfg->period_us < 50 || cfg->period_us > 100000) {
        snprintf(err, errlen, "period %u us: valid 50 .. 100000 us", cfg->period_us);
        return -1;
    }
    if (cfg->max_catchup_us < cfg->period_us || cfg->max_catchup_us > RT_MAX_CATCHUP_US) {
        snprintf(err, errlen, "max catch-up %u us: valid %u .. %u us", cfg->max_catchup_us, cfg->period_us,
                 RT_MAX_CATCHUP_US);
        return -1;
    }
    if (cfg->counter_max_delta < 1 || cfg->bad_frames_failsafe < 1 || cfg->rate_min_pct > 100) {
        snprintf(err, errlen, "input monitor: counter max delta %u (valid >= 1), bad frames %u (valid >= 1), rate "
                 "minimum %u %% (valid 0 .. 100)", cfg->counter_max_delta, cfg->bad_frames_failsafe, cfg->rate_min_pct);
        return -1;
    }
    int nfx_all = 0;
    bool has_cmd = false; /* the map binds the fault command (rt.h, "Fault command") */
    for (size_t i = 0; i < map->n_bindings; i++)
        has_cmd |= map->bindings[i].dir == DBC_MAP_INPUT && map->bindings[i].quantity == RT_IN_FAULT_ID;
    n->cmd.src = n->cmd.ack_tx = n->cmd.slot0 = -1;
    if (cfg->scenario != NULL || has_cmd) {
        if (cfg->scenario != NULL)
            n->scn = *cfg->scenario;
        else
            snprintf(n->scn.file, sizeof n->scn.file, "fault command");
        if (has_cmd &&
            rt_fault_add_commands(&n->scn, mode == AB_MODE_PHYSICAL && params->compressor.enabled, n->cmd.fault) != 0) {
            snprintf(err, errlen, "the fault table is full");
            return -1;
        }
        if (rt_fault_prepare(&n->scn, fx, n_fx, n->fx_all, &nfx_all, err, errlen) != 0)
            return -1;
        fx = n->fx_all;
        n_fx = nfx_all;
    }
    if (ab_model_init(&n->model, params, mode, fx, n_fx, err, errlen) != 0)
        return -1;
    n->period_ns = (int64_t)cfg->period_us * 1000;
    n->k_last = -1;
    n->stats.pedal_source_index = -1;
    n->stats.input_timeout = true;

    for (size_t i = 0; i < map->n_bindings; i++) {
        const dbc_binding *b = &map->bindings[i];
        if (b->dir == DBC_MAP_INPUT) {
            int s = add_source(n, b->msg, err, errlen);
            if (s < 0)
                return -1;
            if (n->src[s].sig[b->quantity] < 0) {
                n->src[s].sig[b->quantity] = (long)b->signal_index;
                n->src[s].si_per_unit[b->quantity] = b->si_per_unit;
            }
        } else {
            int t = add_tx(n, b->msg, err, errlen);
            if (t < 0)
                return -1;
            n->tx[t].quantity[b->signal_index] = (int16_t)b->quantity;
            n->tx[t].si_per_unit[b->signal_index] = b->si_per_unit;
        }
    }
    if (cfg->status_msg != NULL && cfg->status_msg[0] != '\0') {
        const dbc_message *m = dbc_find_message(db, cfg->status_msg);
        if (m != NULL) {
            int t = add_tx(n, m, err, errlen);
            if (t < 0)
                return -1;
            n->tx[t].is_status = true;
            n->status = m;
            n->st = (rt_status_sigs){
                find_suffix(m, "ModelRunning"), find_suffix(m, "ModelFault"),   find_suffix(m, "InputTimeout"),
                find_suffix(m, "PedalSource"),  find_suffix(m, "OverrunCount"), find_suffix(m, "StepTimeMax"),
                find_suffix(m, "AliveCounter"), find_suffix(m, "Checksum"),     find_suffix(m, "FailSafe"),
                find_suffix(m, "InputInvalid"), find_suffix(m, "InputErrors"),  find_suffix(m, "LateCycle"),
                find_suffix(m, "Watchdog"),     find_suffix(m, "FaultsActive"), find_suffix(m, "FaultSwitched")};
        }
    }
    if (has_cmd) {
        for (int i = 0; i < n->n_src; i++)
            if (n->src[i].sig[RT_IN_FAULT_ID] >= 0)
                n->cmd.src = i;
        const rt_source *cs = &n->src[n->cmd.src];
        for (int q = 0; q < RT_IN_COUNT; q++)
            if ((q < RT_IN_FAULT_ID || q > RT_IN_FAULT_SIGNAL) && cs->sig[q] >= 0) {
                snprintf(err, errlen,
                         "input message %s carries the fault command and %s: bind them to separate messages (each "
                         "frame of the command is one command)",
                         cs->msg->name, rt_input_quantities[q].name);
                return -1;
            }
        const char *am = cfg->fault_status_msg;
        const dbc_message *m = am != NULL && am[0] != '\0' ? dbc_find_message(db, am) : NULL;
        if (m != NULL) {
            int t = add_tx(n, m, err, errlen);
            if (t < 0)
                return -1;
            n->tx[t].is_fault_status = true;
            n->cmd.ack_tx = t;
            n->cmd.mask = find_suffix(m, "ActiveMask");
            n->cmd.count = find_suffix(m, "ActiveCount");
            n->cmd.result = find_suffix(m, "LastResult");
            n->cmd.seq = find_suffix(m, "LastCmdSeq");
            n->cmd.target = find_suffix(m, "LastTarget");
            n->cmd.id = find_suffix(m, "LastId");
            n->cmd.refused = find_suffix(m, "RefusedCount");
            n->cmd.mask_hi = find_suffix(m, "ActiveMaskHigh");
            n->cmd.reason = find_suffix(m, "RefuseReason");
            n->cmd.mask_top = find_suffix(m, "ActiveMaskTop");
        }
    }
    for (int i = 0; i < n->n_tx; i++) { /* counters and checksums the node fills */
        rt_tx_msg *x = &n->tx[i];
        if (x->is_status) {
            x->counter_sig = n->st.alive;
            x->checksum_sig = n->st.checksum;
            continue;
        }
        x->counter_sig = find_suffix(x->msg, "Counter");
        x->checksum_sig = find_suffix(x->msg, "Checksum");
        if (x->counter_sig >= 0 && x->quantity[x->counter_sig] >= 0)
            x->counter_sig = -1;
        if (x->checksum_sig >= 0 && x->quantity[x->checksum_sig] >= 0)
            x->checksum_sig = -1;
    }
    if (init_on_change(n, err, errlen) != 0)
        return -1;
    if (rt_vehicle_init(n, err, errlen) != 0)
        return -1;
    for (int i = 0; i < n->n_tx; i++) {
        if (n->tx[i].cycle_ticks == 0) {
            size_t l = strlen(n->warn);
            snprintf(n->warn + l, sizeof n->warn - l, "%soutput message %s has no GenMsgCycleTime: not sent",
                     l ? "; " : "", n->tx[i].msg->name);
        }
    }
    if (has_cmd)
        rt_fault_add_msg_commands(n); /* the output messages are known now */
    if (n->scn.n_faults > 0 && rt_fault_resolve(n, err, errlen) != 0)
        return -1;
    if (cfg->record != NULL) {
        if (cfg->record_flush_ms < 1 || cfg->record_flush_ms > 10000) {
            snprintf(err, errlen, "record flush interval %u ms: valid 1 .. 10000 ms", cfg->record_flush_ms);
            rt_node_free(n);
            return -1;
        }
        n->ring = calloc(RT_RECORD_RING, sizeof *n->ring);
        n->stage = calloc(RT_RECORD_STAGE, sizeof *n->stage);
        n->rec_buf = malloc(RT_RECORD_WBUF);
        if (n->ring == NULL || n->stage == NULL || n->rec_buf == NULL) {
            snprintf(err, errlen, "out of memory for the record ring");
            rt_node_free(n);
            return -1;
        }
    }
    n->snapshot = calloc(1, sizeof *n->snapshot);
    n->snapshot2 = calloc(1, sizeof *n->snapshot2);
    if (n->snapshot == NULL || n->snapshot2 == NULL) {
        snprintf(err, errlen, "out of memory for the stats snapshot");
        rt_node_free(n);
        return -1;
    }
    atomic_init(&n->stop, false);
    atomic_init(&n->running, false);
    atomic_init(&n->started, false);
    atomic_init(&n->snapshot_req, 0);
    atomic_init(&n->ring_head, 0);
    atomic_init(&n->ring_tail, 0);
    atomic_init(&n->rec_written, 0);
    atomic_init(&n->rec_errors, 0);
    atomic_init(&n->stop_req_ns, 0);
    n->stop_to_end_ns = -1;
    return 0;
}

void rt_node_free(rt_node *n)
{
    free(n->ring);
    n->ring = NULL;
    free(n->stage);
    n->stage = NULL;
    free(n->snapshot);
    n->snapshot = NULL;
    free(n->snapshot2);
    n->snapshot2 = NULL;
    free(n->rec_buf);   /* the writer's buffer (rt_join has written it out) */
    n->rec_buf = NULL;
}

static int add_filter(struct can_filter *f, size_t max, int k, const dbc_message *m, bool inverted)
{
    for (int i = 0; i < k; i++) /* one entry per ID */
        if ((f[i].can_id & ~(canid_t)CAN_INV_FILTER) == (m->id | (m->extended ? CAN_EFF_FLAG : 0u)))
            return k;
    if ((size_t)k >= max)
        return -1;
    f[k].can_id = m->id | (m->extended ? CAN_EFF_FLAG : 0u) | (inverted ? CAN_INV_FILTER : 0u);
    f[k].can_mask = (m->extended ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    return k + 1;
}

int rt_node_input_filters(const rt_node *n, struct can_filter *f, size_t max, bool inverted)
{
    int k = 0;
    for (int i = 0; i < n->n_src && k >= 0; i++)
        k = add_filter(f, max, k, n->src[i].msg, inverted);
    for (int i = 0; i < n->n_tx && k >= 0; i++) /* impostors on our output IDs are seen too */
        k = add_filter(f, max, k, n->tx[i].msg, inverted);
    return k;
}

void rt_node_set_monitor(rt_node *n, struct can_transport *mon) { n->mon = mon; }

void rt_node_set_t0(rt_node *n, int64_t t0_ns)
{
    n->t0_ns = t0_ns;
    n->k_last = -1;
}

/* ---- record ring (producer side) ---- */

static rt_record_entry *record_slot(rt_node *n)
{
    uint64_t head = atomic_load_explicit(&n->ring_head, memory_order_relaxed);
    uint64_t tail = atomic_load_explicit(&n->ring_tail, memory_order_acquire);
    n->stats.record_pushed++;
    if (head - tail >= RT_RECORD_RING) {
        n->stats.record_dropped++;
        return NULL;
    }
    return &n->ring[head & (RT_RECORD_RING - 1)];
}

static void record_commit(rt_node *n)
{
    uint64_t head = atomic_load_explicit(&n->ring_head, memory_order_relaxed);
    atomic_store_explicit(&n->ring_head, head + 1, memory_order_release);
}

/* The staged received frames into the ring in timestamp order (insertion
 * sort, stable: two sorted runs, the inputs' and the counting socket's):
 * the record's timestamps never decrease, as replay requires. */
static void record_flush_stage(rt_node *n)
{
    rt_record_entry *st = n->stage;
    for (int i = 1; i < n->n_stage; i++) {
        rt_record_entry e = st[i];
        int j = i;
        for (; j > 0 && st[j - 1].ts_ns > e.ts_ns; j--)
            st[j] = st[j - 1];
        st[j] = e;
    }
    for (int i = 0; i < n->n_stage; i++) {
        rt_record_entry *e = record_slot(n);
        if (e == NULL)
            continue;
        *e = st[i];
        record_commit(n);
    }
    n->n_stage = 0;
}

/* A received frame waits in the stage (pushed at the end of the cycle's
 * reads); a sent one goes to the ring at once. */
static rt_record_entry *record_entry(rt_node *n, char dir)
{
    if (dir != 'R')
        return record_slot(n);
    if (n->n_stage == RT_RECORD_STAGE)
        record_flush_stage(n);
    return &n->stage[n->n_stage++];
}

static void record(rt_node *n, const struct can_frame *f, int64_t ts_ns, char dir)
{
    if (n->ring == NULL)
        return;
    rt_record_entry *e = record_entry(n, dir);
    if (e == NULL)
        return;
    e->ts_ns = ts_ns;
    memset(&e->frame, 0, sizeof e->frame);
    memcpy(&e->frame, f, sizeof *f);
    e->fd = false;
    e->dir = dir;
    if (dir != 'R')
        record_commit(n);
}

void rt_record_fd_frame(void *node, const struct canfd_frame *f, int64_t ts_ns)
{
    rt_node *n = node;
    if (n->ring == NULL)
        return;
    rt_record_entry *e = record_entry(n, 'R');
    e->ts_ns = ts_ns;
    e->frame = *f;
    e->fd = true;
    e->dir = 'R';
}

/* ---- input ---- */

/* A bad frame of source s: latched for the status, counted towards the
 * source's disqualification. */
static void bad_frame(rt_node *n, rt_source *s, int kind)
{
    n->latch_input_errors |= 1u << kind;
    if (s == NULL)
        return;
    s->bad_run++;
    if (s->bad_run >= n->cfg.bad_frames_failsafe && !s->invalid) {
        s->invalid = true;
        n->stats.input_invalid_episodes++;
    }
}

static bool is_output(const rt_node *n, const dbc_message *m)
{
    for (int i = 0; i < n->n_tx; i++)
        if (n->tx[i].msg == m)
            return true;
    return false;
}

static bool monitor_frame(rt_node *n, rt_source *s, const dbc_message *m, const struct can_rx_frame *rx, int64_t k);

static void input_frame(rt_node *n, const struct can_rx_frame *rx, int64_t k)
{
    const struct can_frame *f = &rx->frame;
    n->stats.rx_frames++;
    record(n, f, rx->ts_ns, 'R');
    if (f->can_id & CAN_ERR_FLAG) {
        return;   /* counted by the transport's error decoder (rx_err_frames) */
    }
    bool ext = (f->can_id & CAN_EFF_FLAG) != 0;
    uint32_t id = f->can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK);
    if (f->can_id & CAN_RTR_FLAG) {
        n->stats.rx_rtr++;
        return;
    }
    const dbc_message *m = dbc_find_message_by_id(n->db, id, ext);
    if (m == NULL) {
        n->stats.rx_unknown_id++;
        return;
    }
    rt_source *s = NULL;
    for (int i = 0; i < n->n_src; i++)
        if (n->src[i].msg == m)
            s = &n->src[i];
    if (s == NULL) {
        if (is_output(n, m)) {   /* never our own frame (rt.h, 2.) */
            n->stats.rx_impostor++;
            bad_frame(n, NULL, RT_MON_IMPOSTOR);
        } else {
            n->stats.rx_ignored++;
        }
        return;
    }
    bool passed = monitor_frame(n, s, m, rx, k);
    if (n->cmd.src >= 0 && s == &n->src[n->cmd.src])
        rt_fault_command(n, s, passed, k); /* one frame, one command */
}

/* The input monitor (rt.h, 2.) on a frame of source s: true when the frame
 * was used (its values are in s->value). */
static bool monitor_frame(rt_node *n, rt_source *s, const dbc_message *m, const struct can_rx_frame *rx, int64_t k)
{
    const struct can_frame *f = &rx->frame;
    bool ext = (f->can_id & CAN_EFF_FLAG) != 0;
    uint32_t id = f->can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK);
    if (f->len != m->dlc_bytes || f->len > CAN_MAX_DLEN) {
        n->stats.rx_dlc_errors++;
        bad_frame(n, s, RT_MON_DLC);
        return false;
    }
    double v[RT_MAX_SIGNALS];
    uint8_t present[RT_MAX_SIGNALS];
    if (dbc_message_decode(m, f->data, f->len, v, present) < 0) {
        n->stats.rx_dlc_errors++;
        bad_frame(n, s, RT_MON_DLC);
        return false;
    }
    if (s->checksum_sig >= 0) {
        uint64_t raw = 0;
        const dbc_signal *cs = &m->signals[s->checksum_sig];
        long want = rt_vehicle_checksum(n, id, ext, f->data, f->len); /* XBR: J1939-71's, else -1 */
        if (dbc_raw_extract(cs, f->data, f->len, &raw) != DBC_OK ||
            raw != (want >= 0 ? (uint64_t)want : checksum_of(cs, f->data, f->len))) {
            n->stats.rx_checksum_errors++;
            bad_frame(n, s, RT_MON_CHECKSUM);
            return false;
        }
    }
    for (int q = 0; q < RT_IN_COUNT; q++) {
        long si = s->sig[q];
        if (si < 0)
            continue;
        const dbc_signal *sg = &m->signals[si];
        if (!present[si] || !isfinite(v[si])) {
            n->stats.rx_dlc_errors++;
            bad_frame(n, s, RT_MON_DLC);
            return false;
        }
        if (sg->min < sg->max && (v[si] < sg->min || v[si] > sg->max)) {
            n->stats.rx_range_errors++;
            bad_frame(n, s, RT_MON_RANGE);
            return false;
        }
    }
    bool bad = false;
    if (s->counter_sig >= 0 && present[s->counter_sig]) {
        const dbc_signal *cs = &m->signals[s->counter_sig];
        uint64_t raw = 0;
        (void)dbc_raw_extract(cs, f->data, f->len, &raw);
        uint64_t mod = cs->length_bits >= 63 ? 0 : (1ull << cs->length_bits);
        if (s->last_counter >= 0 && mod != 0) {
            uint64_t d = (raw + mod - (uint64_t)s->last_counter % mod) % mod;
            if (d == 0) {   /* the same frame again: stale data */
                s->counter_repeats++;
                if (s->counter_repeats >= 2)
                    n->stats.rx_counter_stuck++;
                else
                    n->stats.rx_counter_repeated++;
                n->stats.counter_errors++;
                bad_frame(n, s, RT_MON_COUNTER);
                return false;
            }
            if (d > n->cfg.counter_max_delta) {
                n->stats.rx_counter_skipped++;
                n->stats.counter_errors++;
                bad_frame(n, s, RT_MON_COUNTER);
                bad = true;
            }
        }
        s->counter_repeats = 0;
        s->last_counter = (int64_t)raw;
    }
    /* rate: against the previous frame of this ID that passed the checks
     * above (a corrupted frame next to a good one is not two senders) */
    bool rate_bad = n->cfg.rate_min_pct > 0 && m->cycle_time_ms > 0 && s->last_rx_ns != 0 &&
                    rx->ts_ns - s->last_rx_ns < (int64_t)m->cycle_time_ms * 10000 * (int64_t)n->cfg.rate_min_pct;
    s->last_rx_ns = rx->ts_ns;
    if (rate_bad) {
        n->stats.rx_rate_errors++;
        bad_frame(n, s, RT_MON_RATE);
        bad = true;
    }
    if (!bad) {
        s->bad_run = 0;
        s->invalid = false;
    }
    for (int q = 0; q < RT_IN_COUNT; q++)
        if (s->sig[q] >= 0)
            s->value[q] = v[s->sig[q]] * s->si_per_unit[q];
    s->last_tick = k;
    n->stats.rx_accepted++;
    if (n->in_pending_ts_ns == 0 && (n->cmd.src < 0 || s != &n->src[n->cmd.src])) /* not a fault command */
        n->in_pending_ts_ns = rx->ts_ns;
    return true;
}

static void choose_input(rt_node *n, int64_t k)
{
    int active = -1;
    bool all_timed_out = true, invalid = false;
    for (int i = 0; i < n->n_src; i++) {
        const rt_source *s = &n->src[i];
        if (!rt_vehicle_is_pedal_source(n, i))
            continue; /* XBR, ABS commands: rt_vehicle_input */
        bool fresh = s->last_tick >= 0 && (uint64_t)(k - s->last_tick) <= s->timeout_ticks;
        if (fresh)
            all_timed_out = false;
        if (s->invalid)
            invalid = true;
        if (active < 0 && fresh && !s->invalid)
            active = i;
    }
    bool timeout = active < 0;   /* the fail-safe: no usable source */
    if (all_timed_out && !n->stats.input_timeout)
        n->stats.input_timeouts++;
    n->stats.input_timeout = all_timed_out;
    n->stats.input_invalid = invalid;
    n->stats.failsafe = timeout;
    n->latch_failsafe |= timeout;
    n->latch_invalid |= invalid;
    n->stats.pedal_source_index = active;
    double travel, force;
    if (timeout) {
        if (n->cfg.failsafe == RT_FAILSAFE_HOLD) {
            travel = n->pedal_hold[RT_IN_PEDAL_TRAVEL_PCT];
            force = n->pedal_hold[RT_IN_PEDAL_FORCE_N];
        } else {
            travel = 0.0;
            force = 0.0;
        }
    } else {
        const rt_source *s = &n->src[active];
        travel = s->value[RT_IN_PEDAL_TRAVEL_PCT];
        force = s->value[RT_IN_PEDAL_FORCE_N];
        if (isnan(travel))
            travel = 0.0;
        if (isnan(force))
            force = 0.0;
        n->pedal_hold[RT_IN_PEDAL_TRAVEL_PCT] = travel;
        n->pedal_hold[RT_IN_PEDAL_FORCE_N] = force;
    }
    ab_pedal_source src = n->cfg.pedal_source;
    if (!timeout) {
        const rt_source *s = &n->src[active];
        if (src == AB_PEDAL_FORCE && s->sig[RT_IN_PEDAL_FORCE_N] < 0)
            src = AB_PEDAL_TRAVEL;
        else if (src == AB_PEDAL_TRAVEL && s->sig[RT_IN_PEDAL_TRAVEL_PCT] < 0 && s->sig[RT_IN_PEDAL_FORCE_N] >= 0)
            src = AB_PEDAL_FORCE;
    }
    n->input.pedal = travel / 100.0;
    n->input.pedal_force_n = force;
    n->input.source = src;
}

/* ---- output ---- */

static void fill_status(rt_node *n, double *v)
{
    const rt_status_sigs *st = &n->st;
    if (st->running >= 0)
        v[st->running] = n->stats.model_fault ? 0.0 : 1.0;
    if (st->fault >= 0)
        v[st->fault] = n->stats.model_fault ? 1.0 : 0.0;
    if (st->timeout >= 0)
        v[st->timeout] = n->stats.input_timeout ? 1.0 : 0.0;
    if (st->failsafe >= 0)
        v[st->failsafe] = n->latch_failsafe ? 1.0 : 0.0;
    if (st->invalid >= 0)
        v[st->invalid] = n->latch_invalid ? 1.0 : 0.0;
    if (st->input_errors >= 0)
        v[st->input_errors] = (double)n->latch_input_errors;
    if (st->source >= 0)
        v[st->source] = n->stats.pedal_source_index < 0 ? 0.0 : (double)(n->stats.pedal_source_index + 1);
    if (st->overruns >= 0)
        v[st->overruns] = (double)n->stats.missed_ticks;   /* missed steps; the codec saturates */
    if (st->late >= 0)
        v[st->late] = n->latch_late ? 1.0 : 0.0;
    if (st->watchdog >= 0)
        v[st->watchdog] = n->latch_watchdog ? 1.0 : 0.0;
    if (st->faults_active >= 0)
        v[st->faults_active] = (double)rt_fault_active_count(n); /* the codec saturates */
    if (st->fault_switched >= 0)
        v[st->fault_switched] = n->latch_fault_switched ? 1.0 : 0.0;
    if (st->step_max >= 0)
        v[st->step_max] = ceil((double)n->step_max_ns / 1000.0);
}

/* J1939-71 5.1.4: the "error" indicator of a parameter: 0xFE in its most
 * significant byte (0xFExx for 16 bits), or all ones but the lowest bit for
 * a parameter shorter than a byte (0b10 for 2 bits). */
static uint64_t j1939_error_raw(unsigned bits)
{
    if (bits >= 64)
        return ~(uint64_t)0 - 1u;
    if (bits >= 8)
        return (uint64_t)0xFE << (bits - 8);
    return ((1ull << bits) - 1u) & ~1ull;
}

static uint64_t all_ones(unsigned bits) { return bits >= 64 ? ~(uint64_t)0 : (1ull << bits) - 1u; }

/* A frame leaves: 1 sent (counted, recorded), 0 busy, -1 send error. */
static int emit(rt_node *n, struct can_transport *t, const struct can_frame *f, int64_t wall_ns)
{
    int r = can_transport_send(t, f);
    if (r == 0) {
        n->stats.tx_busy++;
        return 0;
    }
    if (r < 0) {
        n->stats.tx_errors++;
        return -1;
    }
    n->stats.tx_frames++;
    record(n, f, wall_ns, 'T');
    return 1;
}

static void in_out_sample(rt_node *n, int64_t wall_ns)
{
    if (n->in_pending_ts_ns == 0)
        return;
    int64_t now = wall_ns;
    if (n->real_clock) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        now = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
    }
    int64_t d = now - n->in_pending_ts_ns;
    rt_hist *h = &n->stats.in_out;
    uint64_t us = d > 0 ? (uint64_t)d / 1000u : 0;
    h->bin[us < RT_HIST_US ? us : RT_HIST_US]++;
    h->n++;
    h->sum_ns += (double)(d > 0 ? d : 0);
    if (d > 0 && (uint64_t)d > h->max_ns)
        h->max_ns = (uint64_t)d;
    n->in_pending_ts_ns = 0;
}

/* scenario: the delay lines' frames that are due leave, in order (a busy
 * transport keeps them for the next cycle); a line whose fault is off is
 * emptied */
static void delay_drain(rt_node *n, struct can_transport *t, int64_t k, int64_t wall_ns)
{
    for (int l = 0; l < RT_MAX_DELAYS; l++) {
        struct rt_delay_line *d = &n->delay[l];
        if (d->count == 0)
            continue;
        if (!rt_fault_delay_on(n, l)) {
            d->count = 0;
            continue;
        }
        while (d->count > 0 && d->due[d->head] <= k) {
            if (emit(n, t, &d->frame[d->head], wall_ns) == 0)
                break;
            d->head = (d->head + 1) % RT_DELAY_FRAMES;
            d->count--;
        }
    }
}

/* Send on change (rt.h): refill the bucket to tick k; oc_req when a trigger
 * signal moved by more than its delta since the last frame. */
static void on_change_check(rt_tx_msg *x, const double *qv, int64_t k)
{
    if (k > x->bucket_tick) {
        uint64_t add = (uint64_t)(k - x->bucket_tick) * x->refill_per_tick;
        x->tokens = x->tokens_cap - x->tokens <= add ? x->tokens_cap : x->tokens + add;
        x->bucket_tick = k;
    }
    x->oc_req = false;
    for (int j = 0; j < x->n_oc; j++) {
        int s = x->oc_sig[j];
        x->oc_now[j] = qv[x->quantity[s]] / x->si_per_unit[s];
        if (fabs(x->oc_now[j] - x->oc_last[j]) > x->oc_delta[j])
            x->oc_req = true;
    }
}

/* A frame of x left at tick k: remember what the trigger signals were. */
static void on_change_sent(rt_tx_msg *x, int64_t k, bool spont)
{
    x->last_tx_tick = k;
    for (int j = 0; j < x->n_oc; j++)
        x->oc_last[j] = x->oc_now[j];
    if (spont)
        x->tokens -= 1000000u;
}

static void send_due(rt_node *n, struct can_transport *t, int64_t k, int64_t wall_ns)
{
    ab_output o;
    ab_model_output(&n->model, &o);
    double qv[RT_OUT_COUNT];
    for (int q = 0; q < RT_OUT_COUNT; q++)
        qv[q] = q < RT_OUT_MODEL_COUNT ? ab_output_value(&o, q) : 0.0;
    rt_vehicle_outputs(n, qv);
    for (int i = 0; i < n->n_tx; i++) /* send on change: on the model's values, before the frame faults */
        if (n->tx[i].n_oc > 0)
            on_change_check(&n->tx[i], qv, k);
    bool faults = n->scn.n_faults > 0 && rt_fault_active_count(n) > 0; /* none on: nothing to apply per signal */
    if (faults)
        rt_fault_outputs(n, qv);
    if (n->scn.n_faults > 0)
        delay_drain(n, t, k, wall_ns); /* also empties the line of a delay that went off */
    for (int i = 0; i < n->n_tx; i++) {
        rt_tx_msg *x = &n->tx[i];
        if (x->cycle_ticks == 0)
            continue;
        bool due = (uint64_t)k >= x->next_due_tick, spont = false;
        if (!due && x->oc_req) { /* send on change: the gap kept, a whole token in the bucket */
            spont = k - x->last_tx_tick >= (int64_t)x->gap_ticks && x->tokens >= 1000000u;
            if (!spont)
                n->stats.tx_on_change_held++;
        }
        if (!due && !spont)
            continue;
        const dbc_message *m = x->msg;
        double v[RT_MAX_SIGNALS];
        for (size_t s = 0; s < m->n_signals; s++) {
            int q = x->quantity[s];
            v[s] = q >= 0 ? qv[q] / x->si_per_unit[s] : 0.0;
            if (faults && q >= 0)
                v[s] = rt_fault_signal(n, i, (int)s, v[s]);
        }
        if (x->is_status)
            fill_status(n, v);
        if (x->is_fault_status)
            rt_fault_fill_ack(n, v);
        bool frozen = faults && rt_fault_msg(n, RT_FK_FREEZE_COUNTER, i);
        if (x->counter_sig >= 0) { /* +1 per frame sent; frozen: the last frame's value again */
            uint64_t c = frozen && x->counter > 0 ? x->counter - 1 : x->counter;
            unsigned bits = m->signals[x->counter_sig].length_bits;
            v[x->counter_sig] = (double)(bits >= 63 ? c : c % (1ull << bits));
        }
        struct can_frame f;
        memset(&f, 0, sizeof f);
        size_t len = 0, nsat = 0;
        dbc_status rc = dbc_message_encode(m, v, f.data, sizeof f.data, &len, &nsat);
        if (rc == DBC_EINVAL) {
            n->stats.tx_errors++;
        } else {
            if (nsat > 0)
                n->stats.tx_saturated++;
            if (x->invalid_next && !x->is_status) {   /* watchdog: J1939 "error" in every model signal */
                for (size_t si = 0; si < m->n_signals; si++)
                    if (x->quantity[si] >= 0)
                        (void)dbc_raw_insert(&m->signals[si], j1939_error_raw(m->signals[si].length_bits), f.data, len);
            }
            if (faults && !x->is_status) { /* scenario: J1939 error / not available */
                for (size_t si = 0; si < m->n_signals; si++) {
                    int raw = x->quantity[si] >= 0 ? rt_fault_raw(n, x->quantity[si], i, (int)si) : 0;
                    unsigned bits = m->signals[si].length_bits;
                    if (raw == 1)
                        (void)dbc_raw_insert(&m->signals[si], j1939_error_raw(bits), f.data, len);
                    else if (raw == 2)
                        (void)dbc_raw_insert(&m->signals[si], all_ones(bits), f.data, len);
                }
            }
            if (x->checksum_sig >= 0) {
                const dbc_signal *cs = &m->signals[x->checksum_sig];
                uint64_t sum = checksum_of(cs, f.data, len);
                if (faults && rt_fault_msg(n, RT_FK_BAD_CHECKSUM, i)) /* scenario: always wrong */
                    sum = (sum + 1u) & all_ones(cs->length_bits);
                (void)dbc_raw_insert(cs, sum, f.data, len);
            }
            f.can_id = m->id | (m->extended ? CAN_EFF_FLAG : 0u);
            f.len = (uint8_t)len;
            int64_t dticks = 0;
            int line = faults ? rt_fault_delay(n, i, &dticks) : -1;
            int r;
            if (faults && rt_fault_msg(n, RT_FK_DROP, i)) {
                r = -2;             /* scenario: message dropout (not sent, not counted as sent) */
            } else if (line >= 0) { /* scenario: into the delay line (init bounded what is in flight) */
                struct rt_delay_line *d = &n->delay[line];
                if (d->count < RT_DELAY_FRAMES) {
                    uint32_t slot = (d->head + d->count) % RT_DELAY_FRAMES;
                    d->frame[slot] = f;
                    d->due[slot] = k + dticks;
                    d->count++;
                    r = 1;
                } else {
                    n->stats.tx_errors++;
                    r = -1;
                }
            } else {
                r = emit(n, t, &f, wall_ns);
                if (r == 0)
                    continue; /* busy: retry next cycle, with fresh values */
                if (r > 0)
                    in_out_sample(n, wall_ns);
            }
            if (r > 0) {
                if (x->n_oc > 0)
                    on_change_sent(x, k, spont);
                if (spont)
                    n->stats.tx_on_change++;
                x->invalid_next = false;
                if (!frozen)
                    x->counter++;
                if (x->is_status) { /* the latches were sent: start again from now */
                    n->step_max_ns = 0;
                    n->latch_input_errors = 0;
                    n->latch_failsafe = n->stats.failsafe;
                    n->latch_invalid = n->stats.input_invalid;
                    n->latch_late = false;
                    n->latch_watchdog = false;
                    n->latch_fault_switched = false;
                }
            }
        }
        if (!due)
            continue; /* on change: the cyclic frames keep their phase */
        /* next due tick after k, keeping the message's phase: a late cycle
         * sends it once, not once per missed period */
        uint64_t c = x->cycle_ticks;
        x->next_due_tick += ((uint64_t)k - x->next_due_tick) / c * c + c;
    }
}

int rt_node_cycle(rt_node *n, struct can_transport *t, int64_t now_ns, int64_t wall_ns)
{
    int64_t k = now_ns >= n->t0_ns ? (now_ns - n->t0_ns) / n->period_ns : 0;
    if (k <= n->k_last)
        k = n->k_last + 1;
    int64_t steps = k - n->k_last;
    if (steps > 1) {   /* also a first cycle later than tick 0 */
        uint64_t missed = (uint64_t)(steps - 1);
        n->stats.overruns++;
        n->stats.missed_ticks += missed;
        n->latch_late = true;
        if (missed * n->cfg.period_us > n->stats.late_max_us)
            n->stats.late_max_us = missed * n->cfg.period_us;
        if (n->cfg.watchdog_periods > 0 && missed >= n->cfg.watchdog_periods) {
            n->stats.watchdog_trips++;
            n->latch_watchdog = true;
            for (int i = 0; i < n->n_tx; i++)
                n->tx[i].invalid_next = true;
        }
    }
    n->k_last = k;
    n->stats.cycles++;

    /* 1. every pending frame, bounded */
    for (int call = 0; call < RT_RX_CALLS; call++) {
        int r = can_transport_recv_batch(t, n->rx, RT_RX_BATCH);
        if (r < 0) {
            n->stats.rx_transport_errors++;
            break;
        }
        for (int i = 0; i < r; i++)
            input_frame(n, &n->rx[i], k);
        if (r < (int)RT_RX_BATCH)
            break;
    }
    const struct can_io_stats *ts = can_transport_stats(t);
    n->stats.rx_err_frames = ts->rx_err_frames;
    n->stats.tp_dlc_rejected = ts->dlc_rejected;
    n->stats.tp_fd_rejected = ts->fd_rejected;
    n->stats.tp_bad_size = ts->bad_size;
    n->stats.tp_kernel_drops = ts->rx_kernel_drops;
    if (n->mon != NULL) { /* 1b. every other ID, one batch: counted, never in the way of the inputs */
        int r = can_transport_recv_batch(n->mon, n->rx, RT_RX_BATCH);
        if (r < 0)
            n->stats.rx_transport_errors++;
        for (int i = 0; i < r; i++)
            input_frame(n, &n->rx[i], k);
        n->stats.mon_frames += r > 0 ? (uint64_t)r : 0u;
        const struct can_io_stats *ms = can_transport_stats(n->mon);
        n->stats.tp_dlc_rejected += ms->dlc_rejected;
        n->stats.tp_fd_rejected += ms->fd_rejected;
        n->stats.tp_bad_size += ms->bad_size;
        n->stats.mon_kernel_drops = ms->rx_kernel_drops;
    }
    if (n->ring != NULL)
        record_flush_stage(n); /* this cycle's received frames, in time order */

    /* 2. the pedal, or its fail-safe */
    choose_input(n, k);
    rt_vehicle_input(n, k);

    /* 2b. the scenario's faults due at this model time */
    rt_fault_cycle(n);

    /* 3. the model, for the time that passed (bounded: at most
     * RT_MAX_CATCHUP_US / AB_MAX_DT_S = 10 steps) */
    if (!n->stats.model_fault) {
        uint64_t max_ticks = n->cfg.catchup == RT_CATCHUP_SKIP ? 1u : n->cfg.max_catchup_us / n->cfg.period_us;
        uint64_t dt_ticks = (uint64_t)steps;
        if (dt_ticks > max_ticks) {
            n->stats.dropped_model_us += (dt_ticks - max_ticks) * n->cfg.period_us;
            dt_ticks = max_ticks;
        }
        uint64_t chunk = (uint64_t)(AB_MAX_DT_S * 1e6 + 0.5) / n->cfg.period_us;   /* ticks per model step */
        uint64_t left = dt_ticks;
        while (left > 0) {
            uint64_t d = left < chunk ? left : chunk;
            rt_vehicle_draw(n, (double)d * (double)n->cfg.period_us * 1e-6); /* EBS air out of the tanks */
            if (ab_model_step(&n->model, &n->input, (double)d * (double)n->cfg.period_us * 1e-6) != 0) {
                n->stats.model_fault = true;
                break;
            }
            rt_vehicle_step(n, (double)d * (double)n->cfg.period_us * 1e-6);
            n->stats.ticks += d;
            left -= d;
        }
        if (left == 0 && dt_ticks > 1)
            n->stats.caught_up_us += (dt_ticks - 1) * n->cfg.period_us;
    }

    /* 4. the messages that are due, once each */
    send_due(n, t, k, wall_ns);
    return (int)steps;
}

static void hist_add(rt_hist *h, int64_t ns)
{
    if (ns < 0)
        ns = 0;
    uint64_t us = (uint64_t)ns / 1000u;
    h->bin[us < RT_HIST_US ? us : RT_HIST_US]++;
    h->n++;
    h->sum_ns += (double)ns;
    if ((uint64_t)ns > h->max_ns)
        h->max_ns = (uint64_t)ns;
}

void rt_node_account(rt_node *n, int64_t latency_ns, int64_t compute_ns)
{
    hist_add(&n->stats.latency, latency_ns);
    hist_add(&n->stats.compute, compute_ns);
    if (compute_ns > 0 && (uint64_t)compute_ns > n->step_max_ns)
        n->step_max_ns = (uint64_t)compute_ns;
}

int rt_load_dbc(const char *dbc_path, const char *map_path, dbc_db **db, dbc_map **map, char *err,
                size_t errlen)
{
    dbc_error e;
    *db = dbc_path ? dbc_parse_file(dbc_path, &e)
                   : dbc_parse_string(rt_default_dbc_text, strlen(rt_default_dbc_text), "dbc/airbrake.dbc (built in)", &e);
    if (*db == NULL) {
        snprintf(err, errlen, "%s", e.text);
        return -1;
    }
    *map = map_path ? dbc_map_parse_file(map_path, *db, rt_input_quantities, RT_IN_COUNT, rt_output_quantities,
                                         RT_OUT_COUNT, &e)
                    : dbc_map_parse_string(rt_default_map_text, strlen(rt_default_map_text),
                                           "dbc/airbrake.map (built in)", *db, rt_input_quantities, RT_IN_COUNT,
                                           rt_output_quantities, RT_OUT_COUNT, &e);
    if (*map == NULL) {
        snprintf(err, errlen, "%s", e.text);
        dbc_free(*db);
        *db = NULL;
        return -1;
    }
    return 0;
}
