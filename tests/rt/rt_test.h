/* Helpers shared by the rt tests: the default database, pedal frames as the
 * bench sends them, decoding of the node's frames, the fixtures (group
 * setup, the node on a socketpair transport, a pedal log). Header-only;
 * include it after cmocka.h. */
#ifndef AIRBRAKE_TESTS_RT_TEST_H
#define AIRBRAKE_TESTS_RT_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "canlog.h"
#include "rt.h"
#include "vehicle.h"

static dbc_db *t_db;
static dbc_map *t_map;

/* Default DBC, optionally with one message's GenMsgCycleTime replaced. */
static inline void t_load(const char *msg_id_dec, int cycle_ms)
{
    char err[512];
    if (msg_id_dec == NULL) {
        if (rt_load_dbc(NULL, NULL, &t_db, &t_map, err, sizeof err) != 0) {
            fprintf(stderr, "%s\n", err);
            abort();
        }
        return;
    }
    size_t len = strlen(rt_default_dbc_text);
    char *text = malloc(len + 64);
    char key[96];
    snprintf(key, sizeof key, "BA_ \"GenMsgCycleTime\" BO_ %s ", msg_id_dec);
    const char *p = strstr(rt_default_dbc_text, key);
    if (text == NULL || p == NULL)
        abort();
    const char *semi = strchr(p, ';');
    size_t head = (size_t)(p - rt_default_dbc_text) + strlen(key);
    snprintf(text, len + 64, "%.*s%d%s", (int)head, rt_default_dbc_text, cycle_ms, semi);
    dbc_error e;
    t_db = dbc_parse_string(text, strlen(text), "test.dbc", &e);
    free(text);
    if (t_db == NULL) {
        fprintf(stderr, "%s\n", e.text);
        abort();
    }
    t_map = dbc_map_parse_string(rt_default_map_text, strlen(rt_default_map_text), "map", t_db, rt_input_quantities,
                                 RT_IN_COUNT, rt_output_quantities, RT_OUT_COUNT, &e);
    if (t_map == NULL) {
        fprintf(stderr, "%s\n", e.text);
        abort();
    }
}

static inline void t_unload(void)
{
    dbc_map_free(t_map);
    dbc_free(t_db);
    t_map = NULL;
    t_db = NULL;
}

static inline const dbc_message *t_msg(const char *name)
{
    const dbc_message *m = dbc_find_message(t_db, name);
    if (m == NULL)
        abort();
    return m;
}

static inline struct can_frame t_frame_of(const dbc_message *m)
{
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = m->id | (m->extended ? CAN_EFF_FLAG : 0u);
    f.len = (uint8_t)m->dlc_bytes;
    return f;
}

/* The input messages' checksum: byte 8 = the sum of bytes 1-7, mod 256. */
static inline void t_checksum(struct can_frame *f)
{
    unsigned sum = 0;
    for (int i = 0; i < 7; i++)
        sum += f->data[i];
    f->data[7] = (uint8_t)(sum & 0xFFu);
}

/* HIL_PedalCmd with travel %, force N, rolling counter and its checksum. */
static inline struct can_frame t_pedal(double travel_pct, double force_n, unsigned counter)
{
    const dbc_message *m = t_msg("HIL_PedalCmd");
    struct can_frame f = t_frame_of(m);
    dbc_signal_encode(dbc_find_signal(m, "PedalTravel"), travel_pct, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "PedalForce"), force_n, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "PedalCmd_Counter"), (double)(counter & 15u), f.data, 8, NULL);
    t_checksum(&f);
    return f;
}

/* HIL_FaultCmd (rt.h, "Fault command") with its rolling counter and checksum. */
static inline struct can_frame t_fault_cmd(int id, int target, int enable, double value, double ramp_s,
                                           unsigned counter)
{
    const dbc_message *m = t_msg("HIL_FaultCmd");
    struct can_frame f = t_frame_of(m);
    dbc_signal_encode(dbc_find_signal(m, "FaultCmd_Id"), id, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "FaultCmd_Target"), target, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "FaultCmd_Enable"), enable, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "FaultCmd_Value"), value, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "FaultCmd_RampTime"), ramp_s, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "FaultCmd_Counter"), (double)(counter & 15u), f.data, 8, NULL);
    t_checksum(&f);
    return f;
}

/* the same for ids 20-26: the signal's index in the target message (FaultCmd_Signal) */
static inline struct can_frame t_fault_cmd_signal(int id, int target, int signal, int enable, double value,
                                                  double ramp_s, unsigned counter)
{
    struct can_frame f = t_fault_cmd(id, target, enable, value, ramp_s, counter);
    dbc_signal_encode(dbc_find_signal(t_msg("HIL_FaultCmd"), "FaultCmd_Signal"), signal, f.data, 8, NULL);
    t_checksum(&f);
    return f;
}

static inline bool t_is(const struct can_frame *f, const char *msg)
{
    const dbc_message *m = t_msg(msg);
    return (f->can_id & CAN_EFF_MASK) == m->id && (f->can_id & CAN_EFF_FLAG);
}

/* Physical value of MSG.SIG in a frame (NAN if not that message). */
static inline double t_sig(const struct can_frame *f, const char *msg, const char *sig)
{
    if (!t_is(f, msg))
        return NAN;
    double v = NAN;
    dbc_signal_decode(dbc_find_signal(t_msg(msg), sig), f->data, f->len, &v);
    return v;
}

static inline int64_t t_now_ns(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static inline void t_sleep_ns(int64_t ns)
{
    struct timespec d = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
    nanosleep(&d, NULL);
}

/* rt_node_init on the loaded DBC and map in the default mode, failing the test with its message. */
static inline void t_node_init(rt_node *n, const rt_config *cfg, const ab_params *par)
{
    char err[256];
    if (rt_node_init(n, cfg, t_db, t_map, par, AB_MODE_DEFAULT, NULL, 0, err, sizeof err) != 0)
        fail_msg("%s", err);
}

static inline void t_node_start(rt_node *n, struct can_transport *loop_end)
{
    char err[256];
    if (rt_start(n, loop_end, err, sizeof err) != 0)
        fail_msg("%s", err);
}

static inline void t_params(ab_params *p)
{
    char err[256];
    if (ab_vehicle_load(AB_DEFAULT_VEHICLE, p, err, sizeof err) != 0)
        abort();
}

/* ---- fixtures ------------------------------------------------------------------ */

/* The usual group setup: the default DBC and map (t_load), the default
 * vehicle into *par. 0 (cmocka: set up). */
static inline int t_setup(ab_params *par)
{
    t_load(NULL, 0);
    t_params(par);
    return 0;
}

/* The usual group teardown (a cmocka group teardown). */
static inline int t_teardown(void **state)
{
    (void)state;
    t_unload();
    return 0;
}

/* Defines the usual cmocka group setup and teardown, `setup` and `teardown`,
 * on the test's own ab_params `par`. */
#define T_GROUP_FIXTURE(par)                                                                                           \
    static int setup(void **state)                                                                                     \
    {                                                                                                                  \
        (void)state;                                                                                                   \
        return t_setup(&(par));                                                                                        \
    }                                                                                                                  \
    static int teardown(void **state) { return t_teardown(state); }

/* The pair fixture: the node under test on loop_end of a socketpair test
 * transport (can/transport.h), the test playing the bench on bench_end; the
 * node on a virtual clock from t0_ns (the test calls rt_node_cycle). */
static inline void t_pair_start(rt_node *n, const rt_config *cfg, const ab_params *par, struct can_transport *loop_end,
                                struct can_transport *bench_end, int64_t t0_ns)
{
    assert_int_equal(can_transport_pair(loop_end, bench_end, 0, false), 0);
    t_node_init(n, cfg, par);
    rt_node_set_t0(n, t0_ns);
}

static inline void t_pair_stop(rt_node *n, struct can_transport *loop_end, struct can_transport *bench_end)
{
    rt_node_free(n);
    can_transport_close(loop_end);
    can_transport_close(bench_end);
}

/* The bench sends one frame; the transport must take it. */
static inline void t_send(struct can_transport *bench_end, struct can_frame f)
{
    assert_int_equal(can_transport_send(bench_end, &f), 1);
}

/* A pedal log for the replays: n HIL_PedalCmd frames (t_pedal; travel(i) %,
 * force 5 N per %, counter i), one every 10 ms from 1700000000 s + us_offset,
 * as a candump log into a new temporary file (`path`: a mkstemp template,
 * filled in). `tweak`, if not NULL, may change frame i before it is written,
 * and write frames of its own before it. 0, or -1. */
static inline int t_pedal_log(char *path, int n, double (*travel)(double t_s), uint32_t us_offset,
                              void (*tweak)(FILE *f, int i, canlog_frame *lf))
{
    int fd = mkstemp(path);
    if (fd < 0)
        return -1;
    FILE *f = fdopen(fd, "w");
    if (f == NULL)
        return -1;
    canlog_frame lf;
    memset(&lf, 0, sizeof lf);
    strcpy(lf.ifname, "vcan0");
    for (int i = 0; i < n; i++) {
        double tr = travel(i * 0.01);
        struct can_frame c = t_pedal(tr, tr * 5.0, (unsigned)i);
        lf.ts_sec = 1700000000 + (uint64_t)(i / 100);
        lf.ts_usec = (uint32_t)((i % 100) * 10000) + us_offset;
        lf.frame.can_id = c.can_id;
        lf.frame.len = c.len;
        memcpy(lf.frame.data, c.data, 8);
        if (tweak)
            tweak(f, i, &lf);
        canlog_write(f, &lf);
    }
    return fclose(f) == 0 ? 0 : -1;
}

#endif
