/* rt_fault.h — internal to rt/: the fault scenario's hooks in the node
 * (rt_fault.c; the manual is rt.h, "Fault scenario"). */
#ifndef AIRBRAKE_RT_FAULT_H
#define AIRBRAKE_RT_FAULT_H

#include "rt.h"

/* At init, before ab_model_init: fx = the vehicle's effects + the
 * instances the scenario needs (neutral size); resolves the faults'
 * instance indices.  0, or -1 with a message. */
int rt_fault_prepare(rt_scenario *s, const ab_effect_inst *fx_user, int n_user, ab_effect_inst *fx, int *nfx, char *err,
                     size_t errlen);
/* At init, after the model and the tx messages: message names, ticks,
 * value ranges.  0, or -1 with FILE:LINE and what is valid. */
int rt_fault_resolve(rt_node *n, char *err, size_t errlen);
/* In the cycle, before the model step: applies the events that are due. */
void rt_fault_cycle(rt_node *n);
/* Faults on now. */
int rt_fault_active_count(const rt_node *n);
/* Is a message fault of this kind (drop, freeze_counter, bad_checksum) on for tx message `tx` now? */
bool rt_fault_msg(const rt_node *n, rt_fault_kind kind, int tx);
/* delay: the delay line of tx message `tx` and its delay in ticks, or -1 when not delayed now. */
int rt_fault_delay(const rt_node *n, int tx, int64_t *ticks);
/* Is the fault of delay line `line` on now (off: the line is emptied)? */
bool rt_fault_delay_on(const rt_node *n, int line);
/* Once per cycle before encoding: drift integrated to now; channel drift,
 * noise and stuck applied to qv[RT_OUT_*] (SI). */
void rt_fault_outputs(rt_node *n, double *qv);
/* Signal faults of signal `sig` of tx message `tx` on its physical value v
 * (the DBC unit): the value to encode. */
double rt_fault_signal(rt_node *n, int tx, int sig, double v);
/* 0, or the raw value kind forced into signal `sig` of tx message `tx`
 * carrying quantity q: 1 J1939 error, 2 not available. */
int rt_fault_raw(const rt_node *n, int q, int tx, int sig);

/* At init, before rt_fault_prepare: the faults a command can switch (rt.h,
 * "Fault command") added to s (sharing the scenario's own entries);
 * table[id][target] = index in s->fault, -1 none.  compressor: the model has
 * one to fail.  0, or -1 if the table is full (not reached). */
int rt_fault_add_commands(rt_scenario *s, bool compressor, int table[RT_CMD_IDS][RT_CMD_TARGETS]);
/* At init, after the tx messages, their counters and checksums, before
 * rt_fault_resolve: the message faults a command can switch (ids 16-19),
 * target k = the node's k-th output message in the DBC's order, each kind
 * where the message has what it acts on (sharing the scenario's entries). */
void rt_fault_add_msg_commands(rt_node *n);
/* A frame of the command source: passed = it passed the input monitor
 * (values in src->value); applies it or refuses it, at tick k. */
void rt_fault_command(rt_node *n, const rt_source *src, bool passed, int64_t k);
/* The acknowledgement message's signals into v. */
void rt_fault_fill_ack(const rt_node *n, double *v);

#endif
