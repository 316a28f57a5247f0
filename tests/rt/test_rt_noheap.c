/* Zero heap allocations after rt_start while frames flow: the cycle thread,
 * the record writer and the bench (this thread) together. malloc, calloc,
 * realloc and free of the whole process (glibc included) are counted by tests/common/alloc_count. Not built with ASan, which brings its own
 * malloc. */
#define _GNU_SOURCE
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdlib.h>

#include "alloc_count.h"

#include <unistd.h>

#include "dynamics.h"
#include "j1939_xbr.h"
#include "rt_test.h"


static rt_node node;

/* The counter itself must work, or the test below proves nothing. */
static void test_counter_sees_allocations(void **state)
{
    (void)state;
    assert_true(alloc_count_works());
}

/* scn: faults switched while the loop runs (NULL: none); ecu: the vehicle
 * layer from 80 km/h with dbc/airbrake_ecu.dbc, XBR and ABS commands flowing */
/* cmds: HIL_FaultCmd frames switch faults on, ramp and off (rt.h, "Fault command"), one
 * per 10 ms round, some refused or rejected */
static void run_loop(const rt_scenario *scn, bool ecu, bool cmds)
{
    static ab_dyn_params dyn;
    char err[512];
    if (!ecu) {
        t_load(NULL, 0);
    } else if (rt_load_dbc(AB_SRC_DIR "/dbc/airbrake_ecu.dbc", AB_SRC_DIR "/dbc/airbrake_ecu.map", &t_db, &t_map, err,
                           sizeof err) != 0 ||
               ab_dyn_load(AB_DEFAULT_VEHICLE, &dyn, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    ab_params par;
    t_params(&par);
    par.compressor.enabled = scn != NULL || cmds; /* the scenario / a command fails it */
    FILE *rec = tmpfile();
    assert_non_null(rec);
    struct can_transport loop_end, bench_end;
    assert_int_equal(can_transport_pair(&loop_end, &bench_end, 0, false), 0);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.record = rec;
    cfg.scenario = scn;
    if (ecu) {
        cfg.dyn = &dyn;
        cfg.speed_m_s = 80.0 / 3.6;
    }
    t_node_init(&node, &cfg, &par);
    t_node_start(&node, &loop_end);

    struct can_frame bad = t_pedal(50.0, 0, 0);
    bad.len = 3;
    struct can_frame e;
    can_err_frame_build(CAN_ERRK_PASSIVE, 0, &e);
    struct can_rx_frame rx[64];
    uint64_t got = 0;
    alloc_count_arm(1);
    unsigned ctr = 0, cmd_ctr = 0;
    const unsigned n_pedal = 40;
    static const struct {
        int id, target, enable, signal; /* signal: ids 20-26 */
        double value, ramp_s;
    } cmd[] = {
        {RT_CMD_LOSS, 0, 1, 0, 0, 0},
        {RT_CMD_LEAK, 1, 1, 0, 1.0, 0.05},
        {RT_CMD_LEAK_TANK, 0, 1, 0, 2.0, 0},
        {RT_CMD_STUCK, 2, 1, 0, 0, 0},
        {RT_CMD_NOISE, 3, 1, 0, 5.0, 0},
        {RT_CMD_DRIFT, 4, 1, 0, 10.0, 0.02},
        {RT_CMD_ERROR, 6, 1, 0, 0, 0},
        {RT_CMD_NA, 1, 1, 0, 0, 0},
        {RT_CMD_COMPRESSOR, 0, 1, 0, 0.5, 0.02},
        {RT_CMD_STUCK_CLOSED, 2, 1, 0, 0, 0},
        {RT_CMD_STUCK_OPEN, 0, 1, 0, 0, 0},
        {RT_CMD_OFFSET, 3, 1, 0, 20.0, 0.02},
        {RT_CMD_GAIN, 4, 1, 0, 1.2, 0},
        {RT_CMD_LEAK_CONTROL, 0, 1, 0, 0.2, 0.02},
        {RT_CMD_RESTRICT, 0, 1, 0, 0.3, 0.02},
        {RT_CMD_RESTRICT, 1, 1, 0, 0, 0},
        {RT_CMD_IDS, 0, 1, 0, 0, 0},
        {RT_CMD_DROP, 2, 1, 0, 0, 0},
        {RT_CMD_FREEZE_COUNTER, 3, 1, 0, 0, 0},
        {RT_CMD_BAD_CHECKSUM, 3, 1, 0, 0, 0},
        {RT_CMD_DELAY, 0, 1, 0, 20.0, 0},
        {RT_CMD_DELAY, 1, 1, 0, 40.0, 0},
        {RT_CMD_DELAY, 0, 0, 0, 0, 0},
        {RT_CMD_LEAK, 0, 1, 0, 99.0, 0},
        {RT_CMD_LOSS, 0, 0, 0, 0, 0},
        {RT_CMD_STUCK, 2, 0, 0, 0, 0},
        {RT_CMD_SIG_OFFSET, 2, 1, 0, 5.0, 0.02}, /* the signal pool: HIL_Strokes.PushRodStrokeFront */
        {RT_CMD_SIG_GAIN, 0, 1, 1, 1.2, 0},
        {RT_CMD_SIG_NOISE, 0, 1, 2, 3.0, 0},
        {RT_CMD_SIG_DRIFT, 1, 1, 0, 5.0, 0.02},
        {RT_CMD_SIG_STUCK, 0, 1, 3, 0, 0},
        {RT_CMD_SIG_ERROR, 5, 1, 0, 0, 0},
        {RT_CMD_SIG_NA, 6, 1, 1, 0, 0},       /* AIR1.ServiceBrakeCircuit1AirPress (0 is not bound) */
        {RT_CMD_SIG_OFFSET, 3, 1, 0, 1.0, 0}, /* HIL_Status: refused */
        {RT_CMD_SIG_OFFSET, 2, 0, 0, 0, 0},   /* off: its slot back */
        {RT_CMD_LEAK_PORT, RT_PORT_21, 1, 0, 0.5, 0.02},
        {RT_CMD_CLEAR_ALL, 0, 0, 0, 0, 0},
    };
    const unsigned n_cmd = sizeof cmd / sizeof cmd[0];
    for (unsigned i = 0; i < n_pedal; i++) {   /* ~10 ms per round: at least 400 cycles */
        struct can_frame f = t_pedal(ctr & 8 ? 100.0 : 0.0, 0, ctr);
        ctr++;
        can_transport_send(&bench_end, &f);
        can_transport_send(&bench_end, &bad);
        can_transport_send(&bench_end, &e);
        if (cmds && i < n_cmd + 1) { /* the last one repeats the counter: rejected */
            unsigned c = i < n_cmd ? i : n_cmd - 1;
            struct can_frame fc = t_fault_cmd_signal(cmd[c].id, cmd[c].target, cmd[c].signal, cmd[c].enable,
                                                     cmd[c].value, cmd[c].ramp_s, i < n_cmd ? cmd_ctr++ : cmd_ctr - 1);
            can_transport_send(&bench_end, &fc);
        }
        if (ecu) { /* XBR -3 m/s^2 and an ABS command (hold / dump the front left wheel) */
            uint32_t id = xbr_id(3, XBR_BRAKES_ADDRESS, 0x2A);
            xbr_msg xm = {
                .demand_m_s2 = -3.0, .control_mode = XBR_MODE_MAXIMUM, .urgency_pct = 100, .counter = ctr & 15u};
            struct can_frame x = {.can_id = id | CAN_EFF_FLAG, .len = 8};
            assert_int_equal(xbr_encode(&xm, id, x.data), XBR_OK);
            can_transport_send(&bench_end, &x);
            const dbc_message *am = t_msg("HIL_AbsCmd");
            struct can_frame a = t_frame_of(am);
            dbc_signal_encode(dbc_find_signal(am, "AbsCmd_FL"), (double)(ctr % 4u), a.data, 8, NULL);
            dbc_signal_encode(dbc_find_signal(am, "AbsCmd_Counter"), (double)(ctr & 15u), a.data, 8, NULL);
            unsigned sum = 0;
            for (int b = 0; b < 7; b++)
                sum += a.data[b];
            a.data[7] = (uint8_t)sum;
            can_transport_send(&bench_end, &a);
        }
        for (int k = 0; k < 10; k++) {
            int r = can_transport_recv_batch(&bench_end, rx, 64);
            if (r > 0)
                got += (uint64_t)r;
            t_sleep_ns(1000000);
        }
    }
    t_sleep_ns(20000000);   /* the loop takes the last frames */
    rt_stats snap;
    rt_stats_snapshot(&node, &snap);   /* SIGUSR1's path: no heap either */
    alloc_count_arm(0);
    rt_stop(&node);
    rt_join(&node);
    const rt_stats *st = &node.stats;
    print_message("%lu allocations; %llu frames in (%llu accepted), %llu out, %llu received by the bench, "
                  "%llu recorded\n", alloc_count(), (unsigned long long)st->rx_frames,
                  (unsigned long long)st->rx_accepted, (unsigned long long)st->tx_frames, (unsigned long long)got,
                  (unsigned long long)st->record_written);
    assert_int_equal(alloc_count(), 0);
    assert_int_equal(st->rx_accepted, (ecu ? 3 * n_pedal : n_pedal) + (cmds ? n_cmd : 0));
    if (cmds) { /* all switched (the compressor too: the run has one) but 3 refused, 1 rejected */
        assert_int_equal(st->cmd_accepted, n_cmd - 3);
        assert_int_equal(st->cmd_refused, 3);
        assert_int_equal(st->cmd_rejected, 1);
    }
    assert_int_equal(st->rx_dlc_errors, n_pedal);
    assert_int_equal(st->rx_err_frames, n_pedal);
    /* the loop ran over the whole window (>= 400 ticks), each tick in a cycle
     * of its own or missed while the machine held the thread (a loaded CI
     * machine: a stall of ~100 ms is caught up in one late cycle) */
    assert_true(st->cycles + st->missed_ticks >= 400);
    /* 400 ms: 80 Pressures1, 20 Pressures2, 8 Strokes, 20 Status; ecu: 40 WheelSpeeds, 8 Vehicle, 20 Status,
     * 12 EBC -- in the share of the ticks that had a cycle of their own */
    double ran = (double)st->cycles / (double)(st->cycles + st->missed_ticks);
    assert_true((double)st->tx_frames >= (ecu ? 80.0 : 120.0) * ran);
    assert_true((double)got >= (ecu ? 60.0 : 100.0) * ran);
    assert_true(snap.cycles > 0);
    assert_int_equal(st->record_written, st->record_pushed);
    if (!ecu) /* the pedal steps sent HIL_Pressures1 on change (rt.h, "Send on change") inside the armed window */
        assert_true(st->tx_on_change > 0);
    if (ecu) { /* the layer ran and XBR was executed */
        print_message("vehicle layer: %.2f km/h after the run, %llu XBR checksum errors; wheel modulators' air "
                      "%.3f g in, %.3f g dumped, %.3e g drawn from the tanks\n",
                      3.6 * node.veh.dyn.out.v_m_s, (unsigned long long)st->rx_checksum_errors,
                      1e3 * (node.veh.dyn.mod_in_kg[0] + node.veh.dyn.mod_in_kg[1]),
                      1e3 * (node.veh.dyn.mod_dump_kg[0] + node.veh.dyn.mod_dump_kg[1]), 1e3 * node.veh.m_abs_drawn_kg);
        assert_true(node.veh.on && node.veh.dyn.out.v_m_s < 80.0 / 3.6 - 0.5);
        /* the wheel modulators ran, with their air account and draw (rt_vehicle_step) */
        assert_true(node.veh.dyn.modulators_on && node.veh.dyn.mod_in_kg[0] > 0.0);
        assert_int_equal(st->rx_checksum_errors, 0);
    }
    if (scn != NULL || cmds) /* every fault switched inside the armed window (the loop ran >= 400 ms) */
        assert_int_equal(st->fault_switches, (uint64_t)(scn ? scn->n_events : 0) + (cmds ? n_cmd - 3 : 0));
    fclose(rec);          /* before rt_node_free: the record's stdio buffer is the node's */
    rt_node_free(&node);
    can_transport_close(&loop_end);
    can_transport_close(&bench_end);
    t_unload();
}

static void test_loop_allocates_nothing(void **state)
{
    (void)state;
    run_loop(NULL, false, false);
}

/* The vehicle layer, the EBS loop, XBR and ABS commands in the cycle: no heap. */
static void test_vehicle_allocates_nothing(void **state)
{
    (void)state;
    run_loop(NULL, true, false);
}

/* Every kind of fault switched on, ramped and off by the cycle: still no heap. */
static void test_faults_allocate_nothing(void **state)
{
    (void)state;
    static rt_scenario scn;
    static const char text[] =
        "20 ms loss front\n30 ms sensor p22 stuck\n40 ms sensor p21 offset=0.1bar\n"
        "50 ms sensor control gain=1.2\n60 ms sensor tank_rear error\n70 ms sensor rear na\n"
        "80 ms drop HIL_Strokes\n90 ms ramp leak rear area=0..1mm2 over 100 ms\n"
        "100 ms leak_tank rear area=1mm2\n110 ms leak_control area=0.2mm2\n"
        "150 ms ramp sensor front offset=0..0.2bar over 50 ms\n"
        "160 ms sensor p22 noise=0.1bar seed=3\n160 ms ramp sensor rear drift=0..1bar/s over 50 ms\n"
        "170 ms signal HIL_Strokes.PushRodStrokeFront noise=0.2\n"
        "170 ms signal HIL_Pressures2.TankPressRear drift=5/s\n"
        "170 ms signal HIL_Pressures1.ChamberPressRear offset=3\n"
        "170 ms signal HIL_Pressures1.ChamberPressFront gain=1.1\n"
        "170 ms signal HIL_Pressures2.TankPressFront stuck\n170 ms signal B.BrakePrimaryPressure na\n"
        "180 ms freeze_counter HIL_Status\n180 ms bad_checksum HIL_Status\n"
        "180 ms delay HIL_Pressures1 by=12ms\n200 ms clear sensor p21\n220 ms clear signal "
        "HIL_Strokes.PushRodStrokeFront\n"
        "250 ms clear leak rear\n260 ms clear delay HIL_Pressures1\n300 ms clear all\n";
    char err[256];
    if (rt_scenario_parse(text, sizeof text - 1, "noheap.scn", &scn, err, sizeof err) != 0)
        fail_msg("%s", err);
    run_loop(&scn, false, false);
}

/* The stuck valve seats, the compressor failure and the port leaks (effects
 * of their own, in a run of their own). */
static void test_physical_faults_allocate_nothing(void **state)
{
    (void)state;
    static rt_scenario scn;
    static const char text[] = "30 ms stuck_closed relay\n30 ms stuck_open fbv_rear\n40 ms stuck_closed fbv_front\n"
                               "50 ms compressor fail\n100 ms ramp compressor delivery=0..1 over 50 ms\n"
                               "150 ms clear stuck_closed relay\n160 ms stuck_open relay\n"
                               "170 ms leak_port p22 area=1mm2\n170 ms ramp leak_port p2 area=0..2mm2 over 20 ms\n"
                               "190 ms clear leak_port p22\n200 ms clear all\n";
    char err[256];
    if (rt_scenario_parse(text, sizeof text - 1, "noheap.scn", &scn, err, sizeof err) != 0)
        fail_msg("%s", err);
    run_loop(&scn, false, false);
}

/* Faults switched by HIL_FaultCmd frames while the loop runs: no heap. */
static void test_fault_commands_allocate_nothing(void **state)
{
    (void)state;
    run_loop(NULL, false, true);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counter_sees_allocations),  cmocka_unit_test(test_loop_allocates_nothing),
        cmocka_unit_test(test_faults_allocate_nothing),   cmocka_unit_test(test_physical_faults_allocate_nothing),
        cmocka_unit_test(test_vehicle_allocates_nothing), cmocka_unit_test(test_fault_commands_allocate_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
