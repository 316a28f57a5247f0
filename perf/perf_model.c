/* perf_model — cost of the model core.  Prints ns per 1 ms step and the
 * real-time factor of a 2 s standard application (median of repeated runs),
 * for the default sub-step and a 1 ms sub-step side by side, and the time
 * of the full thesis design study (CD + DP1..DP5).  Figures, not a test. */
#define _POSIX_C_SOURCE 200809L
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "perf_util.h"
#include "dynamics.h"
#include "j1939_xbr.h"
#include "rt.h"
#include "model.h"
#include "response.h"
#include "vehicle.h"


#define REPS 21
#define STEPS 2000 /* a 2 s application at 1 kHz */

/* Median of each of n variants over REPS runs of run(variant), interleaved
 * (every round runs each variant once), so that all see the same machine
 * load: the one timing loop of the figures below. */
static void medians(double (*run)(int variant), int n, double med[])
{
    static double t[4][REPS];
    for (int r = 0; r < REPS; r++)
        for (int v = 0; v < n; v++)
            t[v][r] = run(v);
    for (int v = 0; v < n; v++)
        med[v] = bench_median(t[v], REPS);
}

static void model_init(ab_model *m, const ab_params *p, ab_mode mode)
{
    char err[256];
    if (ab_model_init(m, p, mode, NULL, 0, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
}

/* The stepping every figure below times: STEPS steps of 1 ms of the pedal
 * profile. step_ns non-NULL: the wall time of each ab_model_step alone into it;
 * d non-NULL: the vehicle layer stepped with the model's output, its ABS
 * modulators switching (mod) or all off. */
static void run_steps(ab_model *m, const ab_pedal *pd, ab_dyn *d, bool mod, double *step_ns)
{
    ab_output o;
    ab_dyn_input in;
    for (int i = 0; i < STEPS; i++) {
        ab_input pi = ab_pedal_input(pd, i * 1e-3);
        double t0 = step_ns ? bench_now_s() : 0.0;
        ab_model_step(m, &pi, 1e-3);
        if (step_ns)
            step_ns[i] = (bench_now_s() - t0) * 1e9;
        ab_model_output(m, &o);
        if (d) {
            ab_dyn_input_from(&in, &o);
            for (int w = 0; w < AB_N_WHEELS; w++)
                in.solenoid[w] = mod ? (unsigned)((i / 40 + w) % 3) : 0u;
            ab_dyn_step(d, &in, 1e-3);
        }
    }
}

static ab_params g_p, g_p1; /* serial; serial with 0.25 ms sub-steps */

/* One 2 s application stepped at 1 kHz: physical (0), thesis (1), thesis at
 * 0.25 ms sub-steps (2); wall seconds. */
static double one_run(int variant)
{
    static ab_model m;
    static ab_pedal pd;
    const ab_params *p = variant == 2 ? &g_p1 : &g_p;
    ab_mode mode = variant == 0 ? AB_MODE_PHYSICAL : AB_MODE_THESIS;
    model_init(&m, p, mode);
    ab_pedal_standard(p, mode, &pd);
    double t0 = bench_now_s();
    run_steps(&m, &pd, NULL, false, NULL);
    double t1 = bench_now_s();
    ab_output o;
    ab_model_output(&m, &o);
    if (o.p_front_pa < 1e5) {
        fprintf(stderr, "bench: implausible result\n");
        exit(1);
    }
    return t1 - t0;
}

/* Per-step wall time of one mode over REPS runs: p50, p99, max (ns). */
static void step_distribution(const ab_params *p, ab_mode mode)
{
    static double ns[REPS * STEPS];
    static ab_model m;
    static ab_pedal pd;
    ab_pedal_standard(p, mode, &pd);
    for (int r = 0; r < REPS; r++) {
        model_init(&m, p, mode);
        run_steps(&m, &pd, NULL, false, ns + r * STEPS);
    }
    int k = REPS * STEPS;
    qsort(ns, (size_t)k, sizeof ns[0], bench_cmp_double);
    printf("  %-8s step alone, per call over %d calls: p50 %5.0f ns, p99 %5.0f ns, p99.9 %6.0f ns, max %7.0f ns"
           " (timer overhead and any preemption included)\n", ab_mode_name(mode), k, ns[k / 2], ns[(int)(k * 0.99)], ns[(int)(k * 0.999)],
           ns[k - 1]);
}

/* Thread CPU time: on a shared machine wall time counts the time the process waits for a core
 * (the figures below moved 10x between runs on wall time). */
static double cpu_now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static ab_dyn_params g_dp;

/* The vehicle layer (dynamics.h): one 2 s application from 60 km/h, the model alone (0), the
 * model + vehicle layer (1), and with the ABS modulators switching (2); CPU seconds. */
static double dyn_run(int pass)
{
    static ab_model m;
    static ab_dyn d;
    static ab_pedal pd;
    char err[256];
    ab_pedal_standard(&g_p, AB_MODE_PHYSICAL, &pd);
    model_init(&m, &g_p, AB_MODE_PHYSICAL);
    if (ab_dyn_init(&d, &g_dp, &g_p, &m, 60 / 3.6, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    d.modulators_on = pass == 2; /* ABS modulators: two orifice flows per wheel and sub-step */
    double t0 = cpu_now_s();
    run_steps(&m, &pd, pass ? &d : NULL, pass == 2, NULL);
    double cpu = cpu_now_s() - t0;
    if (pass && !(d.out.v_m_s < 60 / 3.6 - 1)) {
        fprintf(stderr, "bench: implausible dynamics\n");
        exit(1);
    }
    return cpu;
}

static void dyn_section(const ab_params *p)
{
    (void)p;
    char err[512];
    if (ab_dyn_load("serial", &g_dp, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    const ab_dyn_params dp = g_dp;
    double med[3];
    medians(dyn_run, 3, med);
    double ma = med[0], mb = med[1], mc = med[2];
    printf("vehicle layer (dynamics.h, %d sub-steps of 4 wheels per 1 ms), serial from 60 km/h, thread CPU time, median of %d runs:\n",
           (int)(1e-3 / dp.substep_s + 0.5), REPS);
    printf("  model alone %6.0f ns per step, model + vehicle layer %6.0f ns per step (layer %4.0f ns, ratio %.2f)\n",
           ma / STEPS * 1e9, mb / STEPS * 1e9, (mb - ma) / STEPS * 1e9, mb / ma);
    printf("  with the four ABS modulators switching: %6.0f ns per step (layer %4.0f ns)\n", mc / STEPS * 1e9,
           (mc - ma) / STEPS * 1e9);
}

/* The node's whole cycle (rt_node_cycle: frames in, model step, vehicle layer,
 * EBS loop and modulators, frames out) with dbc/airbrake_ecu.dbc, 2 s at 1 kHz
 * on a virtual clock over the socketpair test transport, an XBR -3 m/s^2 frame
 * every 20 ms from 80 km/h; layer = 0: the same node with the vehicle layer
 * (and so XBR/EBS) not stepped.  Thread CPU time of the cycle calls only. */
static double node_run(int layer)
{
    static rt_node n;
    static dbc_db *db;
    static dbc_map *map;
    static ab_params p;
    static ab_dyn_params dp;
    char err[512];
    if (db == NULL && (rt_load_dbc(AB_SRC_DIR "/dbc/airbrake_ecu.dbc", AB_SRC_DIR "/dbc/airbrake_ecu.map", &db, &map,
                                   err, sizeof err) ||
                       ab_vehicle_load("serial", &p, err, sizeof err) || ab_dyn_load("serial", &dp, err, sizeof err))) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    struct can_transport a, b;
    if (can_transport_pair(&a, &b, 0, false))
        exit(1);
    rt_config cfg;
    rt_config_defaults(&cfg);
    cfg.dyn = &dp;
    cfg.speed_m_s = 80 / 3.6;
    if (rt_node_init(&n, &cfg, db, map, &p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        exit(1);
    }
    n.veh.on = layer != 0;
    rt_node_set_t0(&n, 0);
    double cpu = 0.0;
    struct can_rx_frame rx[64];
    for (int k = 0; k < STEPS; k++) {
        if (k % 20 == 0) {
            uint32_t id = xbr_id(3, XBR_BRAKES_ADDRESS, 0x2A);
            xbr_msg m = {.demand_m_s2 = -3.0,
                         .control_mode = XBR_MODE_MAXIMUM,
                         .urgency_pct = 100,
                         .counter = (unsigned)(k / 20) & 15u};
            struct can_frame f = {.can_id = id | CAN_EFF_FLAG, .len = 8};
            xbr_encode(&m, id, f.data);
            can_transport_send(&b, &f);
        }
        double t0 = cpu_now_s();
        rt_node_cycle(&n, &a, (int64_t)k * 1000000, (int64_t)k * 1000000);
        cpu += cpu_now_s() - t0;
        while (can_transport_recv_batch(&b, rx, 64) > 0) {
        }
    }
    if (layer && !(n.veh.xbr_active && n.veh.dyn.out.a_m_s2 < -2.5)) {
        fprintf(stderr, "bench: XBR not executed\n");
        exit(1);
    }
    rt_node_free(&n);
    can_transport_close(&a);
    can_transport_close(&b);
    return cpu;
}

static void node_section(void)
{
    double med[2];
    medians(node_run, 2, med);
    double ma = med[0], mb = med[1];
    printf("node cycle (rt_node_cycle, dbc/airbrake_ecu.dbc, XBR -3 m/s^2 from 80 km/h), thread CPU time, median of %d "
           "runs:\n",
           REPS);
    printf(
        "  without the vehicle layer %6.0f ns per cycle, with it (layer + EBS loop + 2 modulators) %6.0f ns per cycle "
        "(+%4.0f ns, ratio %.2f)\n",
        ma / STEPS * 1e9, mb / STEPS * 1e9, (mb - ma) / STEPS * 1e9, mb / ma);
}

/* The thesis's design study: CD (prototype) and DP1..DP5, loaded and run; wall seconds. */
static double study_run(int variant)
{
    (void)variant;
    static const char *const dps[] = {"prototype", "DP1", "DP2", "DP3", "DP4", "DP5"};
    char err[512];
    double t0 = bench_now_s();
    for (int i = 0; i < 6; i++) {
        static ab_params q;
        static ab_pedal pd;
        ab_run_result res;
        if (ab_vehicle_load(dps[i], &q, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            exit(1);
        }
        ab_pedal_standard(&q, AB_MODE_THESIS, &pd);
        if (ab_run(&q, AB_MODE_THESIS, NULL, 0, &pd, 1e-3, 2.0, NULL, NULL, &res, err, sizeof err)) {
            fprintf(stderr, "%s\n", err);
            exit(1);
        }
    }
    return bench_now_s() - t0;
}

int main(void)
{
    char err[512];
    if (ab_vehicle_load("serial", &g_p, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        return 1;
    }
    const ab_params p = g_p;
    g_p1 = g_p;
    g_p1.solver_substep_s = 0.25e-3;
    double med[3];
    medians(one_run, 3, med);
    double ma = med[0], mb = med[1], mc = med[2];
    printf("model step + output, vehicle serial, 2 s standard application at 1 kHz, median of %d runs:\n", REPS);
    printf("  physical, sub-step %.2f ms : %6.0f ns per 1 ms step, real-time factor %6.0f\n", p.solver_substep_s * 1e3,
           ma / STEPS * 1e9, 2.0 / ma);
    printf("  thesis,   sub-step %.2f ms : %6.0f ns per 1 ms step, real-time factor %6.0f\n", p.solver_substep_s * 1e3,
           mb / STEPS * 1e9, 2.0 / mb);
    printf("  thesis,   sub-step 0.25 ms : %6.0f ns per 1 ms step, real-time factor %6.0f\n", mc / STEPS * 1e9,
           2.0 / mc);
    printf("  ratios: physical / thesis %.2f, thesis 0.25 ms / 1 ms sub-step %.2f\n", ma / mb, mc / mb);
    step_distribution(&p, AB_MODE_PHYSICAL);
    step_distribution(&p, AB_MODE_THESIS);
    dyn_section(&p);
    node_section();

    double st;
    medians(study_run, 1, &st);
    printf("design study (CD + DP1..DP5, 2 s each, 1 kHz, incl. loading vehicles): median %.2f ms\n", st * 1e3);
    printf("goal: real-time factor >= 10000 on one core\n");
    return 0;
}
