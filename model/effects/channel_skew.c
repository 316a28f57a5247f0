/* channel_skew — the channels it reads are recorded late against the
 * others: r(t) = p(t - skew).  Separate DAQ modules or CAN sensor modules
 * without a common clock are typically off by one sample period or bus
 * cycle (1-20 ms) and by buffer latency (up to tens of ms): range
 * 0 .. 0.1 s.  Choose the late group with circuit= and channels= (e.g.
 * channels=ports: the valve-port module behind the chamber module); a
 * group that is early is the others being late.  skew = 0 is the base.
 *
 * How: the step hook records the readings reaching it at the start of each
 * step into a ring of RING samples (thinned to one per skew / (RING - 2),
 * so the ring spans the skew for any step length); the reading at t is the
 * linear interpolation at t - skew between the recorded samples and the
 * present value (before the first sample: the oldest, the resting state).
 * It changes what is measured, not the physics. */
#include "../effect.h"

#define RING 64
#define HDR 2                   /* count, newest index */
#define REC (1 + AB_CH_COUNT)   /* t, then the channels */

static const ab_effect_param params[] = {
    {"skew", AB_DIM_TIME, 0.01, 0.0, 0.1, "how late the channels are recorded against the others, s (0 .. 0.1 s: "
     "a sample period or bus cycle up to buffer latency)", 1},
};

static const double *rec(const double *mem, int n, int j)
{
    int head = (int)mem[1];
    return &mem[HDR + REC * ((head - n + 1 + j + RING) % RING)];
}

static void step(const ab_effect_inst *e, const ab_model *m, ab_step_ctx *s)
{
    (void)m;
    double *h = s->mem;
    int n = (int)h[0], head = (int)h[1];
    if (n && s->t_s - rec(h, n, n - 1)[0] < e->p[0] / (RING - 2)) return;     /* thinned */
    head = n ? (head + 1) % RING : 0;
    if (n < RING) n++;
    double *r = &h[HDR + REC * head];
    r[0] = s->t_s;
    for (int c = 0; c < AB_CH_COUNT; c++) r[1 + c] = s->channel[c];
    h[0] = n;
    h[1] = head;
}

static void measure(const ab_effect_inst *e, const ab_model *m, int ch, double t_s, const double *y, double *dydt,
                    double *value)
{
    (void)y;
    (void)dydt;
    const double *h = ab_effect_mem(m, e);
    int n = (int)h[0];
    double tau = t_s - e->p[0];
    if (!(e->p[0] > 0.0) || n == 0) return;
    const double *nw = rec(h, n, n - 1);
    if (tau >= nw[0]) {                      /* between the newest sample and now */
        if (t_s > nw[0]) *value = nw[1 + ch] + (*value - nw[1 + ch]) * (tau - nw[0]) / (t_s - nw[0]);
        return;
    }
    int lo = 0, hi = n - 1;                  /* the last sample at or before tau */
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (rec(h, n, mid)[0] <= tau) lo = mid;
        else hi = mid - 1;
    }
    const double *r0 = rec(h, n, lo), *r1 = rec(h, n, lo + 1);
    if (tau <= r0[0]) { *value = r0[1 + ch]; return; }   /* before the first sample */
    *value = r0[1 + ch] + (r1[1 + ch] - r0[1 + ch]) * (tau - r0[0]) / (r1[0] - r0[0]);
}

const ab_effect_def ab_effect_channel_skew = {
    .name = "channel_skew",
    .summary = "channels recorded late against the others: r(t) = p(t - skew) (ring buffer, interpolated)",
    .params = params,
    .n_params = 1,
    .n_mem = HDR + REC * RING,
    .test_spec = "channel_skew:circuit=both,channels=ports,skew=10ms",
    .step = step,
    .measure = measure,
};
