/* libFuzzer target: the fault scenario parser (rt.h, "Fault scenario").  A
 * rejected input must give a terminated message located as fuzz.scn:LINE:COL
 * (or naming the table's limit); an accepted one a table that holds the
 * parser's promises: times non-decreasing and in range, every event's fault
 * in the table, every fault of a known kind, values finite and in their
 * stated ranges (noise >= 0, delay 0 .. 60 s), signal and message faults
 * naming their target. */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "rt.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static rt_scenario scn;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[512];
    memset(err, 0x55, sizeof err);
    if (rt_scenario_parse((const char *)data, size, "fuzz.scn", &scn, err, sizeof err) != 0) {
        if (memchr(err, '\0', sizeof err) == NULL || strncmp(err, "fuzz.scn:", 9) != 0)
            __builtin_trap();
        return 0;
    }
    if (scn.n_events < 0 || scn.n_events > RT_SCN_MAX_EVENTS || scn.n_faults < 0 || scn.n_faults > RT_SCN_MAX_FAULTS)
        __builtin_trap();
    int64_t prev = 0;
    for (int i = 0; i < scn.n_events; i++) {
        const rt_event *e = &scn.ev[i];
        if (e->t_ns < prev || e->t_ns > (int64_t)1e16 || e->line < 1)
            __builtin_trap();
        prev = e->t_ns;
        if (e->fault < -1 || e->fault >= scn.n_faults)
            __builtin_trap();
        if (e->fault < 0 && e->op != RT_EV_CLEAR_ALL && !(e->op == RT_EV_CLEAR && e->clear_channel >= 0))
            __builtin_trap();
        if (e->op == RT_EV_RAMP && !(e->dur_ns > 0))
            __builtin_trap();
        if (e->a != e->a || e->b != e->b)
            __builtin_trap();
        if (e->clear_signal && (e->fault < 0 || !scn.fault[e->fault].on_signal))
            __builtin_trap();
        if ((e->op == RT_EV_SET || e->op == RT_EV_RAMP) && e->fault >= 0) {
            rt_fault_kind k = scn.fault[e->fault].kind;
            if (k == RT_FK_NOISE && (e->a < 0 || e->b < 0))
                __builtin_trap();
            if (k == RT_FK_DELAY && !(e->a > 0 && e->a <= 60))
                __builtin_trap();
            if ((k == RT_FK_COMPRESSOR || k == RT_FK_RESTRICT) && !(e->a >= 0 && e->a <= 1 && e->b >= 0 && e->b <= 1))
                __builtin_trap();
            if (!(e->a >= -1e9 && e->a <= 1e9 && e->b >= -1e9 && e->b <= 1e9))
                __builtin_trap();
        }
    }
    for (int i = 0; i < scn.n_faults; i++) {
        const rt_fault *f = &scn.fault[i];
        if (f->kind < 0 || f->kind >= RT_FK_KINDS || memchr(f->msg, '\0', RT_SCN_NAME) == NULL ||
            memchr(f->sig, '\0', RT_SCN_NAME) == NULL)
            __builtin_trap();
        /* a signal fault names a message and a signal; a message fault a message */
        if ((f->kind == RT_FK_LEAK || f->kind == RT_FK_LOSS || f->kind == RT_FK_RESTRICT) &&
            (f->where < 0 || f->where > 1))
            __builtin_trap();
        if (f->kind == RT_FK_LEAK_PORT && (f->where < RT_PORT_22 || f->where > RT_PORT_2))
            __builtin_trap();
        if ((f->kind == RT_FK_STUCK_CLOSED || f->kind == RT_FK_STUCK_OPEN) &&
            (f->where < 0 || f->where > RT_VALVE_RELAY))
            __builtin_trap();
        if (f->on_signal && (f->msg[0] == '\0' || f->sig[0] == '\0' || f->kind < RT_FK_OFFSET || f->kind > RT_FK_NA))
            __builtin_trap();
        if (f->kind >= RT_FK_DROP && f->kind <= RT_FK_DELAY && f->msg[0] == '\0')
            __builtin_trap();
    }
    return 0;
}
