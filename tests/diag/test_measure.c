#define _POSIX_C_SOURCE 200809L
/* test_measure — reading measurements: CSV variants a DAQ writes, every
 * bad-input error naming file, line and column, a candump log through the
 * DBC; and the figures compare reports (fit %, whiteness). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "canlog.h"
#include "dbc.h"
#include "diag.h"

static int rd(const char *text, const meas_map *map, measurement *m, char *err)
{
    return meas_read_csv_buf(text, strlen(text), "m.csv", map, m, err, 512);
}

static void test_csv_ok(void **s)
{
    (void)s;
    measurement m;
    char err[512];
    assert_int_equal(rd("# DAQ export\n\nt,P_f_bar,P_r_bar,P_21_bar,P_22_bar,P_tank_f_bar,P_tank_r_bar\n0,0,0,0,0,8,8\n0.0005,0.1,0.2,0.3,0.4,7.9,7.8\n",
                        NULL, &m, err), 0);
    for (int k = 0; k < MEAS_NCH; k++) assert_true(m.ch[k].present && m.ch[k].n == 2);
    assert_float_equal(m.ch[MEAS_22].p_pa[1], 0.4e5, 1e-6);
    assert_float_equal(m.ch[MEAS_TANK_R].p_pa[1], 7.8e5, 1e-6);
    meas_free(&m);
    /* ';' with decimal comma, bracketed units, ms time, absolute, psi, subset, extra columns */
    assert_int_equal(rd("time [ms];P_f [kPa];P_r_psi;speed;P_22 [bar(a)]\n0;0;0;3;1,01325\n1,5;50,0;14,5038;3;2,01325\n", NULL, &m, err), 0);
    assert_true(m.ch[MEAS_FRONT].present && m.ch[MEAS_REAR].present && m.ch[MEAS_22].present && !m.ch[MEAS_21].present);
    assert_float_equal(m.ch[MEAS_FRONT].t_s[1], 1.5e-3, 1e-12);
    assert_float_equal(m.ch[MEAS_FRONT].p_pa[1], 50e3, 1e-6);
    assert_float_equal(m.ch[MEAS_REAR].p_pa[1], 14.5038 * 6894.757293168361, 1e-3);
    assert_float_equal(m.ch[MEAS_22].p_pa[1], 1e5, 1e-6);
    meas_free(&m);
    /* --channel front=COLUMN; no unit = bar */
    meas_map map = {{0}};
    assert_int_equal(meas_map_add(&map, "front=Kanal 3", err, sizeof err), 0);
    assert_int_equal(rd("t_s,Kanal 3\n0,0\n0.001,1.5\n", &map, &m, err), 0);
    assert_float_equal(m.ch[MEAS_FRONT].p_pa[1], 1.5e5, 1e-6);
    meas_free(&m);
    assert_int_equal(meas_map_add(&map, "middle=X", err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown channel 'middle'"));
}

static void bad(const char *text, const char *want)
{
    measurement m;
    char err[512] = "";
    int rc = rd(text, NULL, &m, err);
    if (rc != -1 || !strstr(err, want)) fail_msg("want '%s', got rc %d '%s'", want, rc, err);
}

static void test_csv_errors(void **s)
{
    (void)s;
    bad("t,P_f_bar\n0,0\n0.1\n", "m.csv:3: 1 fields, the header has 2");
    bad("t,P_f_bar\n0,0\n0.1,nan\n", "m.csv:3: column 2 'P_f_bar': not a finite number (NaN/inf) 'nan'");
    bad("t,P_f_bar\n0,0\n0.1,abc\n", "m.csv:3: column 2 'P_f_bar': not a number 'abc'");
    bad("t,P_f_bar\n0,0\n0.1,\n", "m.csv:3: column 2 'P_f_bar': not a number ''");
    bad("t,P_f_bar\n0,0\n0.2,1\n0.1,2\n", "m.csv:4: column 1 't': time 0.1 s does not increase (previous 0.2 s)");
    bad("t,P_f [bra]\n0,0\n", "m.csv:1: column 2 'P_f [bra]': unknown pressure unit (valid: bar,");
    bad("t,speed,rpm\n0,0,0\n0.1,1,1\n", "m.csv:1: no usable pressure channel");
    bad("x,P_f_bar\n0,0\n", "m.csv:1: no time column");
    bad("# only a comment\n", "m.csv:1: no header row");
    bad("t,P_f_bar\n0,0\n", "m.csv:2: 1 data rows; at least 2");
    bad("t,P_f_bar,P_f_kPa\n0,0,0\n", "column 3 'P_f_kPa': channel P_f already read from column 2");
    measurement m;
    char err[512];
    meas_map map = {{0}};
    assert_int_equal(meas_map_add(&map, "rear=Druck", err, sizeof err), 0);
    assert_int_equal(rd("t,P_f_bar\n0,0\n1,1\n", &map, &m, err), -1);
    assert_non_null(strstr(err, "--channel rear=Druck: no such column"));
}

static void test_candump(void **s)
{
    (void)s;
    const char *src = getenv("AIRBRAKE_SOURCE_DIR");
    assert_non_null(src);
    char dbcp[512], mapp[512], logp[] = "/tmp/test_measure_XXXXXX";
    snprintf(dbcp, sizeof dbcp, "%s/dbc/airbrake.dbc", src);
    snprintf(mapp, sizeof mapp, "%s/dbc/airbrake.map", src);
    dbc_error de;
    dbc_db *db = dbc_parse_file(dbcp, &de);
    assert_non_null(db);
    const dbc_message *msg = dbc_find_message(db, "HIL_Pressures1");
    assert_non_null(msg);
    int fd = mkstemp(logp);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    for (int i = 0; i < 50; i++) {
        double v[16] = {0};
        for (size_t k = 0; k < msg->n_signals; k++) v[k] = 10.0 * i;   /* kPa */
        canlog_frame fr;
        memset(&fr, 0, sizeof fr);
        fr.ts_sec = 1700000000;
        fr.ts_usec = (uint32_t)(i * 2000);
        strcpy(fr.ifname, "can0");
        fr.frame.can_id = msg->id | (msg->extended ? CAN_EFF_FLAG : 0);
        fr.frame.len = 8;
        size_t len = 0;
        assert_int_equal(dbc_message_encode(msg, v, fr.frame.data, 8, &len, NULL), DBC_OK);
        assert_int_equal(canlog_write(f, &fr), 0);
    }
    fclose(f);
    measurement m;
    char err[512];
    if (meas_read(logp, NULL, dbcp, mapp, &m, err, sizeof err)) fail_msg("%s", err);
    assert_true(m.ch[MEAS_FRONT].present && m.ch[MEAS_22].present && !m.ch[MEAS_TANK_F].present);
    assert_int_equal(m.ch[MEAS_FRONT].n, 50);
    assert_float_equal(m.ch[MEAS_FRONT].t_s[10], 0.02, 1e-9);
    assert_float_equal(m.ch[MEAS_REAR].p_pa[10], 100e3, 1.0);
    assert_string_equal(m.ch[MEAS_FRONT].column, "HIL_Pressures1.ChamberPressFront");
    meas_free(&m);
    remove(logp);
    dbc_free(db);
}

/* fit % and whiteness as defined in diag.h, on constructed signals */
static void test_metrics(void **s)
{
    (void)s;
    enum { N = 2000 };
    static double t[N], y[N], yh[N], e[N];
    uint64_t st = 1;
    for (int i = 0; i < N; i++) {
        t[i] = i * 1e-3;
        y[i] = 1e5 * sin(6.0 * t[i]);
        st = st * 6364136223846793005ull + 1442695040888963407ull;
        e[i] = ((double)(st >> 11) / 9007199254740992.0 - 0.5);
    }
    double r[21];
    diag_autocorr(e, N, 20, r);
    double q = 0;
    for (int l = 1; l <= 20; l++) q += r[l] * r[l] / (N - l);
    assert_true(N * (N + 2.0) * q < 37.566);           /* white noise passes */
    for (int i = 0; i < N; i++) e[i] = sin(0.05 * i);
    diag_autocorr(e, N, 20, r);
    assert_true(r[1] > 0.9);                            /* structure does not */
    measurement m;
    memset(&m, 0, sizeof m);
    assert_int_equal(meas_set_channel(&m, MEAS_FRONT, "P_f_bar", t, y, N), 0);
    diag_problem P;
    memset(&P, 0, sizeof P);
    P.m = &m;
    P.par.supply_pa = 8e5;
    double ss = 0, sd = 0, mean = 0;
    for (int i = 0; i < N; i++) mean += y[i] / N;
    for (int i = 0; i < N; i++) {
        yh[i] = 0.9 * y[i];
        ss += (y[i] - yh[i]) * (y[i] - yh[i]);
        sd += (y[i] - mean) * (y[i] - mean);
    }
    diag_metrics dm;
    diag_channel_metrics(&P, MEAS_FRONT, yh, 0.0, &dm);
    assert_float_equal(dm.fit_pct, 100 * (1 - sqrt(ss) / sqrt(sd)), 1e-9);
    assert_float_equal(dm.rmse_pa, sqrt(ss / N), 1e-9);
    assert_false(dm.white);
    meas_free(&m);
}

int main(void)
{
    const struct CMUnitTest t[] = {cmocka_unit_test(test_csv_ok), cmocka_unit_test(test_csv_errors),
                                   cmocka_unit_test(test_candump), cmocka_unit_test(test_metrics)};
    return cmocka_run_group_tests(t, NULL, NULL);
}
