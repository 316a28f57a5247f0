/* test_step — the 1 kHz contract of ab_model_step: no heap, bounded work,
 * deterministic, no NaN/inf over the documented parameter ranges and any
 * pedal input, no chatter at contacts. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "params.h"
#include "response.h"
#include "vehicle.h"

/* Linked with -Wl,--wrap=malloc,... : every allocation made by the model
 * code goes through these counters. */
static long n_alloc;
void *__real_malloc(size_t n);
void *__real_calloc(size_t a, size_t b);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n) { n_alloc++; return __real_malloc(n); }
void *__wrap_calloc(size_t a, size_t b) { n_alloc++; return __real_calloc(a, b); }
void *__wrap_realloc(void *p, size_t n) { n_alloc++; return __real_realloc(p, n); }

static ab_model m, m2;
static char err[512];

static void test_no_alloc_bounded(void **s)
{
    (void)s;
    /* one effect of each kind, with states and with step memory (ring
     * buffers); in the physical mode one of them changes a line */
    static const char *const specs[] = {"lining_wear:extra_stroke=2mm", "leak:area=0.1mm2", "leak_tank:area=0.5mm2",
                                        "transport_delay:tau=20ms", "sensor_lag:tau=10ms",
                                        "channel_skew:channels=ports,skew=5ms", "pipe_friction:circuit=rear,k_loss=40"};
    enum { NFX = sizeof specs / sizeof specs[0] };
    for (int mode = 0; mode <= 1; mode++) {
        ab_params p;
        assert_int_equal(ab_vehicle_load("prototype", &p, err, sizeof err), 0);
        ab_effect_inst fx[NFX];
        for (int i = 0; i < NFX; i++) assert_int_equal(ab_effect_parse(specs[i], &fx[i], err, sizeof err), 0);
        assert_int_equal(ab_model_init(&m, &p, mode ? AB_MODE_PHYSICAL : AB_MODE_THESIS, fx, NFX, err, sizeof err), 0);
        long before = n_alloc;
        uint64_t max_events = 0, sub0 = m.substeps, max_sub = 0;
        ab_output o;
        for (int i = 0; i < 3000; i++) {
            ab_input in = {.pedal = (i / 400) % 2 ? 1.0 : 0.3 * (i % 7)};
            uint64_t e0 = m.events, s0 = m.substeps;
            assert_int_equal(ab_model_step(&m, &in, 1e-3), 0);
            ab_model_output(&m, &o);
            if (m.events - e0 > max_events) max_events = m.events - e0;
            if (m.substeps - s0 > max_sub) max_sub = m.substeps - s0;
        }
        assert_int_equal(n_alloc - before, 0);
        /* the event loop is bounded per sub-step, the sub-steps per step */
        assert_true(max_events <= AB_MAX_EVENTS_PER_SUBSTEP * max_sub);
        assert_true(max_sub <= (uint64_t)ceil(1e-3 / m.h_max - 1e-9));
        printf("[step] %s: 3000 steps, 0 allocations, %llu sub-steps per step (h %.0f us), at most %llu events in one "
               "step, %llu events total, %llu sub-steps\n", mode ? "physical" : "thesis", (unsigned long long)max_sub,
               m.h_max * 1e6, (unsigned long long)max_events, (unsigned long long)m.events,
               (unsigned long long)(m.substeps - sub0));
        /* out-of-range dt is refused and leaves the state alone */
        double y0 = m.y[0];
        ab_input in = {.pedal = 1};
        assert_int_equal(ab_model_step(&m, &in, 0.0), -1);
        assert_int_equal(ab_model_step(&m, &in, 0.5), -1);
        assert_int_equal(ab_model_step(&m, &in, NAN), -1);
        assert_true(m.y[0] == y0);
    }
}

/* The pipe-flow law against an independent solution: bisection on
 * P1^2 - P2^2 = R T G^2 (f l/d + K), f = (f_lam^4 + f_Blasius^4 + f_r^4)^(1/4),
 * over the documented geometry, smooth and rough walls and the whole
 * pressure range. */
static void test_pipe_flow_law(void **s)
{
    (void)s;
    unsigned st = 12345;
    double worst = 0, rt = 287.0 * 298.0, mu = 1.8e-5;
    for (int k = 0; k < 20000; k++) {
        st = st * 1103515245u + 12345u;
        double u1 = (st >> 8) / 16777216.0;
        st = st * 1103515245u + 12345u;
        double u2 = (st >> 8) / 16777216.0;
        st = st * 1103515245u + 12345u;
        double u3 = (st >> 8) / 16777216.0;
        st = st * 1103515245u + 12345u;
        double u4 = (st >> 8) / 16777216.0;
        double d = 2e-3 * pow(10.0, u1), l = 0.1 / 8 * pow(4000.0, u2), kk = u3 < 0.2 ? 0.0 : 50.0 * u3;
        double p2 = 1e5 + 1e6 * u4, p1 = p2 + pow(10.0, 7.0 * ((st >> 4) % 1000) / 1000.0 - 1.0);
        double area = 3.14159265358979 / 4 * d * d;
        /* a rough wall in 3 of 5 pieces: e 1 um .. 1 mm, f_r of von Karman */
        double eps = u3 < 0.4 ? 0.0 : 1e-6 * pow(1000.0, (u3 - 0.4) / 0.6), fr = 0;
        if (eps > 0)
            fr = pow(2.0 * log10(3.7 * d / eps), -2.0);
        ab_pipe_piece q = {.area_m2 = area,
                           .d_m = d,
                           .l_over_d = l / d,
                           .k = kk,
                           .f_rough4 = pow(fr, 4.0),
                           .q_scale = d * d / (rt * mu * mu),
                           .w_per_re = mu * area / d};
        double w = ab_pipe_flow(&q, p1, p2, 0);
        double lo = 0, hi = 1e9, lhs = p1 * p1 - p2 * p2;
        for (int it = 0; it < 200; it++) {
            double g = 0.5 * (lo + hi), re = g * d / mu;
            double fl = 64 / re, ft = 0.3164 * pow(re, -0.25), f = pow(pow(fl, 4) + pow(ft, 4) + pow(fr, 4), 0.25);
            if (rt * g * g * (f * l / d + kk) > lhs) hi = g; else lo = g;
        }
        double w_ref = 0.5 * (lo + hi) * area;
        double e = fabs(w - w_ref) / w_ref;
        if (e > worst) worst = e;
        assert_true(ab_pipe_flow(&q, p2, p1, 0) == -w);    /* antisymmetric */
    }
    printf("[step] pipe-flow law: worst relative error %.2e against bisection over 20000 random pieces\n", worst);
    assert_true(worst < 1e-6);
}

/* The table the model steps with (ab_line_flow) against the Newton solution
 * (checked above against bisection), capped as the model uses it: random
 * lines of the documented geometry, pressure differences from 1e-4 Pa (below
 * the table: the laminar + K closed form) to 1 MPa (the turbulent end). */
static void test_pipe_flow_table(void **s)
{
    (void)s;
    static ab_line ln;
    unsigned st = 777;
    double worst = 0, worst_dp = 0, rt = 287.0 * 298.0, mu = 1.8e-5;
    int below = 0, inside = 0;
    for (int k = 0; k < 400; k++) {
        double u[4];
        for (int j = 0; j < 4; j++) {
            st = st * 1103515245u + 12345u;
            u[j] = (st >> 8) / 16777216.0;
        }
        double d = 2e-3 * pow(10.0, u[0]), l = 0.1 / 8 * pow(4000.0, u[1]), kk = u[2] < 0.2 ? 0.0 : 50.0 * u[2];
        double area = 3.14159265358979 / 4 * d * d, p_hi = 2.2e6;
        memset(&ln, 0, sizeof ln);
        ln.on = 1;
        ln.n = 1;
        double fr = u[2] < 0.5 ? 0.0 : pow(2.0 * log10(3.7 / (1e-4 * pow(100.0, u[1]))), -2.0);
        ln.piece[0] = (ab_pipe_piece){.area_m2 = area,
                                      .d_m = d,
                                      .l_over_d = l / d,
                                      .k = kk,
                                      .f_rough4 = pow(fr, 4.0),
                                      .q_scale = d * d / (rt * mu * mu),
                                      .w_per_re = mu * area / d,
                                      .cap_kg_s_pa = u[3] < 0.5 ? 1e30 : 1e-9 * pow(10.0, 4.0 * u[3])};
        ab_pipe_tab_build(&ln, 16.0 * p_hi * p_hi * ln.piece[0].q_scale);
        assert_true(ln.tab.cells > 0);
        for (int i = 0; i < 200; i++) {
            st = st * 1103515245u + 12345u;
            double p2 = 1e5 + 1e6 * ((st >> 8) / 16777216.0);
            st = st * 1103515245u + 12345u;
            double p1 = p2 + pow(10.0, 10.0 * ((st >> 8) / 16777216.0) - 4.0);
            double w = ab_line_flow(&ln, 0, p1, p2), w_ref = ab_pipe_flow(&ln.piece[0], p1, p2, 1);
            double e = fabs(w - w_ref) / fabs(w_ref);
            if (e > worst) { worst = e; worst_dp = p1 - p2; }
            assert_true(ab_line_flow(&ln, 0, p2, p1) == -w);
            double target = (p1 + p2) * (p1 - p2) * ln.piece[0].q_scale;
            if (target < ldexp(1.0, ln.tab.e0)) below++; else inside++;
        }
    }
    printf("[step] pipe-flow table: worst relative error %.2e (at dP %.3g Pa) against Newton, %d points below the "
           "table, %d in it\n", worst, worst_dp, below, inside);
    assert_true(below > 1000 && inside > 10000);
    assert_true(worst < 1e-6);
}

/* The friction factor the law gives a rough tube against Colebrook-White
 * (1/sqrt f = -2 log10(e/(3.7 d) + 2.51/(Re sqrt f)), iterated), the
 * standard of the Moody chart: e/d 1e-4 .. 1e-2, Re 4000 .. 1e6. */
static void test_pipe_rough_colebrook(void **s)
{
    (void)s;
    double rt = 287.0 * 298.0, mu = 1.8e-5, d = 8e-3, l = 5.0, area = 3.14159265358979 / 4 * d * d, worst = 0,
           above = -1;
    for (int i = 0; i <= 8; i++) {
        double rel = 1e-4 * pow(100.0, i / 8.0), fr = pow(2.0 * log10(3.7 / rel), -2.0);
        ab_pipe_piece q = {.area_m2 = area,
                           .d_m = d,
                           .l_over_d = l / d,
                           .f_rough4 = pow(fr, 4.0),
                           .q_scale = d * d / (rt * mu * mu),
                           .w_per_re = mu * area / d};
        for (int j = 0; j <= 20; j++) {
            double re = 4000.0 * pow(250.0, j / 20.0), f = 0.02;
            for (int it = 0; it < 100; it++)
                f = pow(-2.0 * log10(rel / 3.7 + 2.51 / (re * sqrt(f))), -2.0);
            /* the pressures that drive Re in Colebrook's pipe; then the law's Re */
            double g = re * mu / d, p2 = 3e5, p1 = sqrt(p2 * p2 + rt * g * g * f * l / d);
            double w = ab_pipe_flow(&q, p1, p2, 0), g_law = w / area;
            double f_law = (p1 * p1 - p2 * p2) / (rt * g_law * g_law * l / d);
            double e = fabs(f_law - f) / f;
            if (e > worst)
                worst = e;
            if (f_law / f - 1 > above)
                above = f_law / f - 1;
        }
    }
    printf("[step] rough tube: friction factor within %.1f %% of Colebrook-White (e/d 1e-4 .. 1e-2, Re 4e3 .. 1e6), "
           "at most %.1f %% above it\n",
           100 * worst, 100 * above);
    /* mostly below Colebrook: 5.9 % at Re 4e3, e/d 1e-2; smoother walls
     * at higher Re are Blasius's (-8 % at e/d 1e-5 and -14 % smooth at
     * Re 1e6, outside this claim) */
    assert_true(worst < 0.075);
}

/* A rough line through the vehicle file's key, end to end (physical mode,
 * the front line of the serial vehicle: 9 mm): commercial steel fills the
 * chambers later than the smooth tube, the port leads them more, and a
 * roughness beyond d / 30 is refused with the line named. */
static void test_rough_line_model(void **s)
{
    (void)s;
    double t_smooth = 0, t_rough = 0, lead_smooth = 0, lead_rough = 0;
    for (int k = 0; k < 2; k++) {
        ab_params p;
        assert_int_equal(ab_vehicle_load("serial", &p, err, sizeof err), 0);
        p.front_line.roughness_m = k ? 0.1e-3 : 0.0;
        assert_int_equal(ab_model_init(&m, &p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err), 0);
        double t75 = NAN, lead = 0;
        ab_output o;
        for (int i = 0; i < 2000 && isnan(t75); i++) {
            ab_input in = {.pedal = 1.0};
            assert_int_equal(ab_model_step(&m, &in, 1e-3), 0);
            ab_model_output(&m, &o);
            if (o.p_22_pa - o.p_front_pa > lead)
                lead = o.p_22_pa - o.p_front_pa;
            if (o.p_front_pa >= 0.75 * p.supply_pa)
                t75 = (i + 1) * 1e-3;
        }
        assert_false(isnan(t75));
        if (k) {
            t_rough = t75;
            lead_rough = lead;
        } else {
            t_smooth = t75;
            lead_smooth = lead;
        }
    }
    printf("[step] front line 9 mm: t75 %.0f ms smooth, %.0f ms at 0.1 mm roughness; port lead %.2f -> %.2f bar\n",
           t_smooth * 1e3, t_rough * 1e3, lead_smooth / 1e5, lead_rough / 1e5);
    assert_true(t_rough > t_smooth);
    assert_true(lead_rough > lead_smooth);
    ab_params p;
    assert_int_equal(ab_vehicle_load("serial", &p, err, sizeof err), 0);
    p.rear_line.roughness_m = 0.5e-3; /* 8 mm / 30 = 0.27 mm */
    assert_int_equal(ab_model_init(&m, &p, AB_MODE_PHYSICAL, NULL, 0, err, sizeof err), -1);
    assert_non_null(strstr(err, "rear_line.roughness"));
}

static void test_deterministic(void **s)
{
    (void)s;
    ab_params p;
    ab_params_default(&p);
    assert_int_equal(ab_model_init(&m, &p, AB_MODE_THESIS, NULL, 0, err, sizeof err), 0);
    assert_int_equal(ab_model_init(&m2, &p, AB_MODE_THESIS, NULL, 0, err, sizeof err), 0);
    for (int i = 0; i < 1500; i++) {
        ab_input in = {.pedal = i > 40 ? 1.0 : 0.0};
        ab_model_step(&m, &in, 1e-3);
        ab_model_step(&m2, &in, 1e-3);
    }
    assert_memory_equal(m.y, m2.y, sizeof m.y);
}

/* ab_model_reinit keeps a line's flow table only when the line is the same:
 * after a run with other lines (a longer rear line, an extra volume on the
 * front) a reinit must step exactly as a fresh init, bit for bit. */
static void reinit_run(ab_model *x, const ab_params *p, const ab_effect_inst *fx, int nfx, int re)
{
    assert_int_equal((re ? ab_model_reinit : ab_model_init)(x, p, AB_MODE_PHYSICAL, fx, nfx, err, sizeof err), 0);
    for (int i = 0; i < 1200; i++) {
        ab_input in = {.pedal = i > 20 ? 1.0 : 0.0};
        ab_model_step(x, &in, 1e-3);
    }
}

static void test_reinit_same_as_init(void **s)
{
    (void)s;
    ab_params a, b;
    assert_int_equal(ab_vehicle_load("serial", &a, err, sizeof err), 0);
    b = a;
    b.rear_line.length_m *= 2.5;
    b.front_line.diameter_m *= 0.8;
    ab_effect_inst fx;
    assert_int_equal(ab_effect_parse("line_volume:circuit=front,volume=0.4L", &fx, err, sizeof err), 0);
    const ab_params *seq[] = {&a, &b, &a, &b};
    const int nfx[] = {0, 1, 1, 0};
    reinit_run(&m2, &a, NULL, 0, 0);
    for (int k = 0; k < 4; k++) {
        reinit_run(&m, seq[k], &fx, nfx[k], 0);  /* fresh */
        reinit_run(&m2, seq[k], &fx, nfx[k], 1); /* reused */
        assert_int_equal(m.ny, m2.ny);
        assert_memory_equal(m.y, m2.y, sizeof m.y);
        for (int n = 0; n < AB_NODE_COUNT; n++) {
            assert_int_equal(m.line[n].tab.cells, m2.line[n].tab.cells);
            if (m.line[n].on) /* the nodes in use (beyond them a kept table may hold a longer one's) */
                assert_memory_equal(m.line[n].tab.re, m2.line[n].tab.re,
                                    (size_t)(m.line[n].tab.cells + 1) * sizeof(double));
        }
    }
}

static void test_no_chatter(void **s)
{
    (void)s;
    /* Held pedal: once at the hard stop, a chamber stays there: contacts
     * are inelastic and located, so the event count stops growing. */
    ab_params p;
    ab_params_default(&p);
    assert_int_equal(ab_model_init(&m, &p, AB_MODE_THESIS, NULL, 0, err, sizeof err), 0);
    ab_input in = {.pedal = 1.0};
    for (int i = 0; i < 1000; i++) ab_model_step(&m, &in, 1e-3);
    uint64_t e = m.events;
    for (int i = 0; i < 1000; i++) ab_model_step(&m, &in, 1e-3);
    printf("[step] events in the first second %llu, in the second %llu\n", (unsigned long long)e,
           (unsigned long long)(m.events - e));
    assert_true(m.events - e == 0);
    assert_true(e < 20);
}

static double rnd(uint64_t *st)
{
    *st ^= *st << 13;
    *st ^= *st >> 7;
    *st ^= *st << 17;
    return (double)(*st >> 11) / 9007199254740992.0;
}

static void test_sweep(void **s)
{
    (void)s;
    /* 300 random vehicles: every parameter drawn inside its documented
     * range (log-uniform where the range spans decades), random pedal. */
    uint64_t st = 0x9E3779B97F4A7C15ull;
    int ran = 0, refused = 0;
    double worst_over = 0;
    for (int k = 0; k < 300; k++) {
        ab_params p;
        ab_params_default(&p);
        for (int i = 0; i < ab_n_params; i++) {
            const ab_param_def *d = &ab_param_table[i];
            if (strcmp(d->section, "solver") == 0) continue;
            double u = rnd(&st), v;
            if (d->min > 0 && d->max / d->min > 100) v = d->min * pow(d->max / d->min, u);
            else v = d->min + u * (d->max - d->min);
            if (d->dim == AB_DIM_COUNT) v = floor(v);
            *ab_param_ptr(&p, d) = v;
        }
        /* respect the cross-field rule volume_max >= volume0 */
        if (p.front.volume_max_m3 < p.front.volume0_m3) p.front.volume_max_m3 = p.front.volume0_m3 * (1 + rnd(&st));
        if (p.rear.volume_max_m3 < p.rear.volume0_m3) p.rear.volume_max_m3 = p.rear.volume0_m3 * (1 + rnd(&st));
        /* and roughness <= diameter / 30 */
        ab_line_params *lns[3] = {&p.control_line, &p.front_line, &p.rear_line};
        for (int l = 0; l < 3; l++)
            if (lns[l]->roughness_m > lns[l]->diameter_m / 30)
                lns[l]->roughness_m = lns[l]->diameter_m / 30 * rnd(&st);
        if (p.supply_pa <= p.fbv.predominance_pa) p.fbv.predominance_pa = 0.5 * p.supply_pa;
        ab_mode mode = k % 2 ? AB_MODE_PHYSICAL : AB_MODE_THESIS;
        /* the thesis's relay threshold is a fraction of its P_st (section 5.1.1.1) */
        if (mode == AB_MODE_THESIS) p.relay.threshold_pa = rnd(&st) * ab_params_boyle_pa(&p);
        if (ab_model_init(&m, &p, mode, NULL, 0, err, sizeof err)) {
            if (refused++ < 3) printf("[sweep] refused: %s\n", err);
            /* the only reasons left: stiffness, or a thesis relay that can never open */
            assert_true(strstr(err, "too stiff") != NULL || strstr(err, "would never open") != NULL);
            continue;
        }
        ran++;
        /* Upper bound: the supply, plus what a rebounding piston can add by
         * compressing the node faster than the orifice vents it back (P
         * above supply is physical then, and brief).  Lower bound: vacuum
         * (state 0 in the thesis convention). */
        double pmax = 1.10 * m.p_boyle + 1.0;
        ab_output o;
        for (int i = 0; i < 800; i++) {
            ab_input in = {.pedal = rnd(&st) < 0.02 ? NAN : (rnd(&st) < 0.5 ? rnd(&st) * 1.2 : (i > 100))};
            ab_model_step(&m, &in, 1e-3);
            for (int j = 0; j < m.ny; j++)
                if (!isfinite(m.y[j])) fail_msg("vehicle %d: state %d not finite at step %d", k, j, i);
            ab_model_output(&m, &o);
            if (!(o.p_front_pa >= -1.0 - m.p_zero && o.p_front_pa <= pmax)) fail_msg("vehicle %d step %d: p_front %g pmax %g x %g mode %d pedal %g", k, i, o.p_front_pa, pmax, o.x_front_m, m.piston[0], m.in.pedal);
            assert_true(o.p_rear_pa >= -1.0 - m.p_zero && o.p_rear_pa <= pmax);
            double over = (fmax(o.p_front_pa, fmax(o.p_rear_pa, o.p_control_pa)) - m.p_boyle) / m.p_boyle;
            if (over > worst_over) worst_over = over;
            assert_true(o.p_control_pa >= -1.0 - m.p_zero && o.p_control_pa <= pmax);
            assert_true(o.x_front_m >= 0.0 && o.x_front_m <= p.front.stroke_max_m + 1e-12);
            assert_true(o.x_rear_m >= 0.0 && o.x_rear_m <= p.rear.stroke_max_m + 1e-12);
        }
    }
    printf("[sweep] %d random vehicles (both modes) ran 0.8 s each with random pedal; %d refused (too stiff, or a thesis relay threshold above P_st); "
           "largest transient above supply %.3f %%\n", ran, refused, 100 * worst_over);
    assert_true(ran >= 280);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_no_alloc_bounded),
        cmocka_unit_test(test_pipe_flow_law),
        cmocka_unit_test(test_pipe_flow_table),
        cmocka_unit_test(test_pipe_rough_colebrook),
        cmocka_unit_test(test_rough_line_model),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_reinit_same_as_init),
        cmocka_unit_test(test_no_chatter),
        cmocka_unit_test(test_sweep),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
