/* thesis.c — reproduces the thesis's numbers with the thesis convention. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "response.h"
#include "thesis.h"
#include "vehicle.h"

typedef struct expect {
    const char *vehicle;
    double front, rear;            /* response times, thesis */
    double meas_front, meas_rear;  /* response times, vehicle test */
} expect;

/* Tables 5.2, 5.4, 5.6. */
static const expect responses[] = {
    {"serial", 0.59, 0.49, 0.58, 0.48},
    {"prototype", 0.74, 0.50, 0.85, 0.52},
    {"DP1", 0.70, 0.46, NAN, NAN},
    {"DP2", 0.68, 0.50, NAN, NAN},
    {"DP3", 0.65, 0.46, NAN, NAN},
    {"DP4", 0.60, 0.50, NAN, NAN},
    {"DP5", 0.57, 0.46, NAN, NAN},
};

static int add(thesis_row *rows, int n, int max, const char *what, const char *veh, thesis_kind k, double th,
               double meas, double model)
{
    if (n >= max) return n;
    rows[n] = (thesis_row){what, veh, k, th, meas, model};
    return n + 1;
}

int thesis_compute(double dt_s, thesis_row *rows, int max, char *err, unsigned long errlen)
{
    int n = 0;
    for (size_t i = 0; i < sizeof responses / sizeof responses[0]; i++) {
        const expect *e = &responses[i];
        ab_params p;
        if (ab_vehicle_load(e->vehicle, &p, err, errlen)) return -1;
        static ab_pedal pd;
        ab_pedal_standard(&p, AB_MODE_THESIS, &pd);
        ab_run_result r;
        if (ab_run(&p, AB_MODE_THESIS, NULL, 0, &pd, dt_s, 2.0, NULL, NULL, &r, err, errlen)) return -1;
        n = add(rows, n, max, "response time front", e->vehicle, TK_RESPONSE, e->front, e->meas_front, r.front.response_s);
        n = add(rows, n, max, "response time rear", e->vehicle, TK_RESPONSE, e->rear, e->meas_rear, r.rear.response_s);
        if (strcmp(e->vehicle, "serial") == 0) {
            /* Section 5.1.1.2 (Figures 5.2-5.4). */
            n = add(rows, n, max, "push rod at hard stop front", "serial", TK_STOP, 0.18, NAN, r.front.stop_s);
            n = add(rows, n, max, "push rod at hard stop rear", "serial", TK_STOP, 0.27, NAN, r.rear.stop_s);
            n = add(rows, n, max, "choked flow w_f (per front chamber)", "serial", TK_FLOW, 0.004106, NAN, r.front.choked_w_kg_s);
            n = add(rows, n, max, "choked flow w_rv (per rear chamber)", "serial", TK_FLOW, 0.007665, NAN, r.rear.choked_w_kg_s);
            n = add(rows, n, max, "choked flow w_r (FBV port 21)", "serial", TK_FLOW, 0.01643, NAN, r.control.choked_w_kg_s);
            n = add(rows, n, max, "flow unchokes front (P = 0.528 P_st)", "serial", TK_UNCHOKE, 0.37, NAN, r.front.unchoke_s);
            n = add(rows, n, max, "flow unchokes rear", "serial", TK_UNCHOKE, 0.37, NAN, r.rear.unchoke_s);
            n = add(rows, n, max, "flow unchokes relay control", "serial", TK_UNCHOKE, 0.11, NAN, r.control.unchoke_s);
            n = add(rows, n, max, "front reaches P_st (99.9 %)", "serial", TK_SETTLE, 0.84, NAN, r.front.settle_s);
            n = add(rows, n, max, "rear reaches P_st (99.9 %)", "serial", TK_SETTLE, 0.62, NAN, r.rear.settle_s);
            n = add(rows, n, max, "relay control reaches P_st (99.9 %)", "serial", TK_SETTLE, 0.21, NAN, r.control.settle_s);
        }
    }
    return n;
}
