/* libFuzzer target: the fault command (rt.h, "Fault command") through the
 * node's input monitor.  The input is a sequence of 10-byte records: a
 * selector (bit 0: fix the checksum so that the frame reaches the command
 * logic; bits 1-3: DLC 8 or shorter; bits 4-7: cycles to run after it), a
 * counter nibble, and 8 data bytes.  Invariants after every cycle: each
 * command frame got exactly one result (accepted + refused + rejected =
 * frames delivered), the active count is within the table, every fault's
 * value is finite, every delay on a line of its own, every signal fault on
 * a model signal and once, the model's pressures are finite. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "rt.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static dbc_db *db;
static dbc_map *map;
static ab_params par;
static rt_node node;

typedef struct feed {
    struct can_rx_frame f;
    int pending;
} feed;
static feed fd_in;

static int f_recv(struct can_transport *t, struct can_rx_frame *out, size_t max)
{
    feed *s = t->impl;
    if (!s->pending || max == 0)
        return 0;
    out[0] = s->f;
    s->pending = 0;
    return 1;
}
static int f_send(struct can_transport *t, const struct can_frame *f)
{
    (void)t;
    (void)f;
    return 1;
}
static void f_close(struct can_transport *t) { (void)t; }
static const struct can_transport_ops f_ops = {f_recv, f_send, f_close};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[512];
    if (db == NULL) {
        if (rt_load_dbc(NULL, NULL, &db, &map, err, sizeof err) != 0)
            __builtin_trap();
        ab_params_default(&par);
    }
    rt_config cfg;
    rt_config_defaults(&cfg);
    if (rt_node_init(&node, &cfg, db, map, &par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err) != 0)
        __builtin_trap();
    const dbc_message *m = dbc_find_message(db, "HIL_FaultCmd");
    if (m == NULL || node.cmd.src < 0)
        __builtin_trap();
    struct can_transport tp;
    memset(&tp, 0, sizeof tp);
    tp.ops = &f_ops;
    tp.kind = "fuzz";
    tp.sock.fd = -1;
    tp.impl = &fd_in;
    rt_node_set_t0(&node, 0);
    int64_t k = 0;
    uint64_t sent = 0;
    for (size_t o = 0; o + 10 <= size && k < 20000; o += 10) {
        uint8_t sel = data[o];
        struct can_frame f;
        memset(&f, 0, sizeof f);
        f.can_id = m->id | CAN_EFF_FLAG;
        f.len = (uint8_t)(((sel >> 1) & 7u) == 0 ? 8u : ((sel >> 1) & 7u));
        memcpy(f.data, data + o + 2, 8);
        f.data[5] = (uint8_t)((f.data[5] & 0xF0u) | (data[o + 1] & 0x0Fu)); /* FaultCmd_Counter */
        if (sel & 1u) {
            unsigned sum = 0;
            for (int i = 0; i < 7; i++)
                sum += f.data[i];
            f.data[7] = (uint8_t)sum;
        }
        fd_in.f.frame = f;
        fd_in.f.ts_ns = k * 1000000;
        fd_in.pending = 1;
        sent++;
        int cycles = 1 + (sel >> 4);
        for (int c = 0; c < cycles; c++, k++) {
            rt_node_cycle(&node, &tp, k * 1000000, k * 1000000);
            const rt_stats *st = &node.stats;
            if (st->cmd_accepted + st->cmd_refused + st->cmd_rejected != sent)
                __builtin_trap();
            int active = 0;
            for (int i = 0; i < node.scn.n_faults; i++) {
                active += node.scn.fault[i].active;
                if (!isfinite(node.scn.fault[i].value))
                    __builtin_trap();
            }
            if (active > node.scn.n_faults)
                __builtin_trap();
            /* delays (id 19): each on a line of its own, within RT_MAX_DELAYS */
            unsigned lines = 0;
            for (int i = 0; i < node.scn.n_faults; i++) {
                const rt_fault *f = &node.scn.fault[i];
                if (f->kind != RT_FK_DELAY || !f->active)
                    continue;
                if (f->dline < 0 || f->dline >= RT_MAX_DELAYS || (lines & (1u << f->dline)))
                    __builtin_trap();
                lines |= 1u << f->dline;
            }
            for (int l = 0; l < RT_MAX_DELAYS; l++)
                if (node.delay[l].count > RT_DELAY_FRAMES)
                    __builtin_trap();
            /* signal faults (ids 20-26): on a model signal of an output message, one entry per (kind, signal) */
            for (int i = 0; i < node.scn.n_faults; i++) {
                const rt_fault *f = &node.scn.fault[i];
                if (!f->on_signal || !f->active)
                    continue;
                if (f->tx < 0 || f->tx >= node.n_tx || f->sig_index < 0 ||
                    (size_t)f->sig_index >= node.tx[f->tx].msg->n_signals || node.tx[f->tx].quantity[f->sig_index] < 0)
                    __builtin_trap();
                for (int j = i + 1; j < node.scn.n_faults; j++) {
                    const rt_fault *g = &node.scn.fault[j];
                    if (g->on_signal && g->active && g->kind == f->kind && g->tx == f->tx &&
                        g->sig_index == f->sig_index)
                        __builtin_trap();
                }
            }
            ab_output out;
            ab_model_output(&node.model, &out);
            if (!st->model_fault && !(isfinite(out.p_front_pa) && isfinite(out.p_rear_pa)))
                __builtin_trap();
        }
    }
    rt_node_free(&node);
    return 0;
}
