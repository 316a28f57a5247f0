/* transport_delay — a true dead time on the circuit's valve command: the
 * valve sees the pedal command of tau seconds ago.  A long line delays the
 * pressure front by L / c (speed of sound in air ~343 m/s at 20 C: 10 m of
 * line ~30 ms) and a valve's own actuation adds a few ms more; EC R13
 * Annex 6 allows 0.6 s from pedal to the furthest chamber for the whole
 * response, so 0 .. 0.25 s covers a tractor's lines (a trailer's up to the
 * same bound).  tau = 0 is the base model bit for bit.
 *
 * How: the step hook keeps the command history in a ring of RING segments
 * (the command is held constant within a step, ab_model_step), and the
 * valve sees, during each step [t, t + dt], the mean of the command over
 * [t - tau, t + dt - tau]: the exact dead time at the step's resolution,
 * its mean delay exactly tau and continuous in tau (a step arrives split
 * between two consecutive steps in proportion to the fraction of tau).
 * Consecutive steps closer than tau / (RING - 2) are merged into one
 * segment of their mean, so the ring spans tau for any step length; only a
 * tau raised at run time beyond what the ring holds reads the oldest
 * segment for the older past.  The dead time acts on the pedal command
 * itself (it replaces the value of any command effect listed before it). */
#include "../effect.h"

#define RING 256
#define HDR 4           /* count, newest index, end of the newest segment, delayed command */

static const ab_effect_param params[] = {
    {"tau", AB_DIM_TIME, 0.03, 0.0, 0.25,
     "dead time of the circuit's valve command, s (0 .. 0.25 s: lines at "
     "~343 m/s plus valve actuation; R13 Annex 6 response bound 0.6 s)",
     AB_FIT_BOTH},
};
/* diagnose searches it on a log scale from 0.5 ms: a delay's effect is in
 * proportion to its size (a front valve that waits for the relay anyway
 * shows only the part of a dead time beyond that wait: 8 ms of it move the
 * thesis front by 1.6 ms, a valley 1 ms wide) */
static const double fit_range[][3] = {{5e-4, 0.25, 0.03}};

static double *seg(double *mem, int head, int n, int j) { return &mem[HDR + 2 * ((head - n + 1 + j + RING) % RING)]; }

static void step(const ab_effect_inst *e, const ab_model *m, ab_step_ctx *s)
{
    (void)m;
    double *h = s->mem, tau = e->p[0], t = s->t_s, dt = s->dt_s, u = s->command;
    int n = (int)h[0], head = (int)h[1];
    double *nw = n ? seg(h, head, n, n - 1) : NULL;
    if (!nw) {
        n = 1;
        head = 0;
        nw = seg(h, head, n, 0);
        nw[0] = t;
        nw[1] = u;
    } else if (u == nw[1]) {
        /* the same command: the newest segment goes on */
    } else if (t - nw[0] < tau / (RING - 2)) {
        nw[1] = (nw[1] * (t - nw[0]) + u * dt) / (t + dt - nw[0]);      /* merged: its mean */
    } else {
        head = (head + 1) % RING;
        if (n < RING) n++;
        nw = seg(h, head, n, n - 1);
        nw[0] = t;
        nw[1] = u;
    }
    h[0] = n;
    h[1] = head;
    h[2] = t + dt;
    if (!(tau > 0.0)) { h[3] = u; return; }
    /* mean over [a, b] = [t - tau, t + dt - tau]: the segment holding a by bisection, then forward */
    double a = t - tau, b = a + dt;
    int lo = 0, hi = n - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (seg(h, head, n, mid)[0] <= a) lo = mid;
        else hi = mid - 1;
    }
    double acc = 0.0, x = a;
    for (int j = lo; j < n && x < b; j++) {
        const double *sj = seg(h, head, n, j);
        double end = j + 1 < n ? seg(h, head, n, j + 1)[0] : h[2];
        double to = end < b ? end : b;
        if (to > x) { acc += sj[1] * (to - x); x = to; }
    }
    h[3] = acc / dt;
}

static void command(const ab_effect_inst *e, const ab_model *m, ab_circuit circuit, const double *y, double *dydt,
                    double *value)
{
    (void)circuit;
    (void)y;
    (void)dydt;
    const double *h = ab_effect_mem(m, e);
    if (h[0] > 0) *value = h[3];                /* before the first step: the command as it is */
}

const ab_effect_def ab_effect_transport_delay = {
    .name = "transport_delay",
    .summary = "true dead time of the valve command: u_valve(t) = u(t - tau) (ring buffer, mean over each step)",
    .params = params,
    .n_params = 1,
    .fit_range = fit_range,
    .n_mem = HDR + 2 * RING,
    .test_spec = "transport_delay:circuit=front,tau=30ms",
    .step = step,
    .command = command,
};
