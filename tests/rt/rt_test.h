/* Helpers shared by the rt tests: the default database, pedal frames as the
 * bench sends them, decoding of the node's frames. Header-only. */
#ifndef AIRBRAKE_TESTS_RT_TEST_H
#define AIRBRAKE_TESTS_RT_TEST_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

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

/* HIL_PedalCmd with travel %, force N, rolling counter and its checksum. */
static inline struct can_frame t_pedal(double travel_pct, double force_n, unsigned counter)
{
    const dbc_message *m = t_msg("HIL_PedalCmd");
    struct can_frame f = t_frame_of(m);
    dbc_signal_encode(dbc_find_signal(m, "PedalTravel"), travel_pct, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "PedalForce"), force_n, f.data, 8, NULL);
    dbc_signal_encode(dbc_find_signal(m, "PedalCmd_Counter"), (double)(counter & 15u), f.data, 8, NULL);
    unsigned sum = 0;
    for (int i = 0; i < 7; i++)
        sum += f.data[i];
    f.data[7] = (uint8_t)(sum & 0xFFu);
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
    unsigned sum = 0;
    for (int i = 0; i < 7; i++)
        sum += f.data[i];
    f.data[7] = (uint8_t)(sum & 0xFFu);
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

#endif
