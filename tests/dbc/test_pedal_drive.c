/* airbrake drive's real-time sender (tools/cmd_pedal.c) through the test
 * transport (can/transport.h: a connected pair, this kernel has no CAN):
 * every frame arrives, equal to the frame `airbrake pedal` writes for the
 * same k, each sent at its absolute deadline start + k * period, and the
 * sending loop allocates nothing (alloc_count, when not under ASan). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmd_pedal.h"
#include "params.h"
#include "rt.h"
#include "vehicle.h"
#ifdef AIRBRAKE_ALLOC_COUNT
#include "alloc_count.h"
#endif

#define N_FRAMES 120

typedef struct clock_rec {
    int64_t deadlines[N_FRAMES + 1];
    int n;
} clock_rec;

static void fake_wait(void *ctx, int64_t deadline_ns)
{
    clock_rec *c = ctx;
    if (c->n <= N_FRAMES) {
        c->deadlines[c->n++] = deadline_ns;
    }
}

static void test_drive_sends_the_profile(void **state)
{
    (void)state;
    char err[512];
    dbc_db *db = NULL;
    dbc_map *map = NULL;
    assert_int_equal(rt_load_dbc(NULL, NULL, &db, &map, err, sizeof err), 0);
    static ab_pedal pd;
    static ab_params par;
    assert_int_equal(ab_vehicle_load("serial", &par, err, sizeof err), 0);
    assert_int_equal(ab_pedal_parse("ramp:at=0.1,time=0.5,level=80,hold=0.2,release=0.3", &par, AB_MODE_PHYSICAL, &pd,
                                    err, sizeof err),
                     0);
    pedal_gen g;
    assert_int_equal(pedal_gen_init(&g, &pd, db, map, 0, err, sizeof err), 0);
    assert_int_equal(g.period_us, 10000); /* HIL_PedalCmd's GenMsgCycleTime */
    struct can_transport loop, bench;
    assert_int_equal(can_transport_pair(&loop, &bench, 0, false), 0);
    clock_rec clk = {.n = 0};
    unsigned long busy = 0;
    const int64_t start = 5000000000;
#ifdef AIRBRAKE_ALLOC_COUNT
    assert_true(alloc_count_works());
    alloc_count_arm(1);
#endif
    long sent = pedal_drive(&loop, &g, N_FRAMES, start, fake_wait, &clk, &busy);
#ifdef AIRBRAKE_ALLOC_COUNT
    unsigned long allocs = alloc_count();
    alloc_count_arm(0);
    assert_int_equal(allocs, 0);
#endif
    assert_int_equal(sent, N_FRAMES);
    assert_int_equal(busy, 0);
    assert_int_equal(clk.n, N_FRAMES);
    struct can_rx_frame rx[N_FRAMES + 8];
    int got = 0;
    for (int tries = 0; tries < 100 && got < N_FRAMES; tries++) {
        int r = can_transport_recv_batch(&bench, rx + got, (size_t)(N_FRAMES - got));
        assert_true(r >= 0);
        got += r;
    }
    assert_int_equal(got, N_FRAMES);
    const dbc_message *m = dbc_find_message(db, "HIL_PedalCmd");
    assert_non_null(m);
    double v[16];
    uint8_t pr[16];
    for (int k = 0; k < N_FRAMES; k++) {
        assert_int_equal(clk.deadlines[k], start + (int64_t)k * 10000000);
        struct can_frame want;
        assert_int_equal(pedal_gen_frame(&g, (uint64_t)k, &want), 0);
        assert_int_equal(rx[k].frame.can_id, want.can_id);
        assert_int_equal(rx[k].frame.len, 8);
        assert_memory_equal(rx[k].frame.data, want.data, 8);
        /* and the frame says what the profile says: travel, counter, checksum */
        dbc_message_decode(m, rx[k].frame.data, 8, v, pr);
        double pct = 100.0 * ab_pedal_at(&pd, k * 0.01);
        assert_true(fabs(v[dbc_signal_index(m, "PedalTravel")] - pct) <= 0.00125 + 1e-9);
        assert_int_equal((int)v[dbc_signal_index(m, "PedalCmd_Counter")], k % 16);
        unsigned sum = 0;
        for (int b = 0; b < 7; b++) {
            sum += rx[k].frame.data[b];
        }
        assert_int_equal(rx[k].frame.data[7], sum & 0xFFu);
    }
    assert_true(v[dbc_signal_index(m, "PedalTravel")] < 80.0); /* the run went through the release */
    can_transport_close(&loop);
    can_transport_close(&bench);
    dbc_map_free(map);
    dbc_free(db);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_drive_sends_the_profile)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
