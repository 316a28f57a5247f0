/* ref_cvode.c — CVODE reference integrator for the model (see header). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "ref_cvode.h"

static int rhs(sunrealtype t, N_Vector y, N_Vector yd, void *user)
{
    ab_model_rhs(user, t, N_VGetArrayPointer(y), N_VGetArrayPointer(yd));
    return 0;
}

static int roots(sunrealtype t, N_Vector y, sunrealtype *g, void *user)
{
    ab_model *m = user;
    m->t_s = t;
    ab_model_events(m, N_VGetArrayPointer(y), g);
    return 0;
}

/* Applies every transition that is due (g < 0) right now; bounded. */
static void settle_modes(ab_model *m, double *y)
{
    double g[AB_N_EVENTS];
    for (int guard = 0; guard < 16; guard++) {
        ab_model_events(m, y, g);
        int k = -1;
        for (int i = 0; i < AB_N_EVENTS; i++)
            if (g[i] < 0.0) { k = i; break; }
        if (k < 0) return;
        ab_model_apply_event(m, k, y);
    }
}

int ref_cvode_run(const ab_params *p, ab_mode mode, const ab_effect_inst *fx, int nfx, const ab_pedal *pd, double sample_s,
                  double duration_s, ab_output *out, int max, char *err, size_t errlen)
{
    static ab_model m;
    if (ab_model_init(&m, p, mode, fx, nfx, err, errlen)) return -1;
    for (int i = 1; i < pd->n; i++)
        if (pd->t_s[i] > pd->t_s[i - 1] && pd->v[i] != pd->v[i - 1]) {
            snprintf(err, errlen, "reference handles piecewise-constant (step) pedals only");
            return -1;
        }
    SUNContext ctx;
    if (SUNContext_Create(NULL, &ctx)) { snprintf(err, errlen, "SUNContext_Create failed"); return -1; }
    int ny = m.ny;
    N_Vector y = N_VNew_Serial(ny, ctx), atol = N_VNew_Serial(ny, ctx);
    double *yv = N_VGetArrayPointer(y), *av = N_VGetArrayPointer(atol);
    memcpy(yv, m.y, sizeof(double) * (size_t)ny);
    for (int i = 0; i < ny; i++) av[i] = 1e-4;                     /* Pa */
    for (int n = 0; n < AB_NODE_COUNT; n++) {
        av[n * AB_Y_PER_NODE + AB_Y_X] = 1e-11;                    /* m */
        av[n * AB_Y_PER_NODE + AB_Y_V] = 1e-9;                     /* m/s */
    }
    void *mem = CVodeCreate(CV_BDF, ctx);
    SUNMatrix A = SUNDenseMatrix(ny, ny, ctx);
    SUNLinearSolver LS = SUNLinSol_Dense(y, A, ctx);
    int n = 0, ok = 1;
    if (CVodeInit(mem, rhs, 0.0, y) || CVodeSVtolerances(mem, 1e-10, atol) || CVodeSetLinearSolver(mem, LS, A)
        || CVodeSetUserData(mem, &m) || CVodeRootInit(mem, AB_N_EVENTS, roots) || CVodeSetMaxNumSteps(mem, 1000000)
        || CVodeSetMaxStep(mem, 1e-3)) {
        snprintf(err, errlen, "CVODE setup failed");
        ok = 0;
    }
    int dir[AB_N_EVENTS], found[AB_N_EVENTS];
    for (int i = 0; i < AB_N_EVENTS; i++) dir[i] = -1;
    if (ok) CVodeSetRootDirection(mem, dir);
    m.in = ab_pedal_input(pd, 0.0);
    double t = 0.0;
    int nsamples = (int)lround(duration_s / sample_s) + 1;
    if (nsamples > max) nsamples = max;
    for (int i = 0; ok && i < nsamples; i++) {
        double tout = (double)i * sample_s;
        while (ok && t < tout - 1e-15) {
            /* stop exactly at the pedal steps: the input changes there */
            double tstop = tout;
            for (int b = 0; b < pd->n; b++)
                if (pd->t_s[b] > t + 1e-15 && pd->t_s[b] < tstop) tstop = pd->t_s[b];
            CVodeSetStopTime(mem, tstop);
            int rc = CVode(mem, tstop, y, &t, CV_NORMAL);
            if (rc < 0) { snprintf(err, errlen, "CVode failed (%d) at t = %g", rc, t); ok = 0; break; }
            int reinit = 0;
            if (rc == CV_ROOT_RETURN) {
                CVodeGetRootInfo(mem, found);
                for (int k = 0; k < AB_N_EVENTS; k++)
                    if (found[k]) ab_model_apply_event(&m, k, yv);
                reinit = 1;
            }
            ab_input now = ab_pedal_input(pd, t);
            if (now.pedal != m.in.pedal || now.pedal_force_n != m.in.pedal_force_n) {
                m.in = now;
                reinit = 1;
            }
            if (reinit) {
                m.t_s = t;
                settle_modes(&m, yv);
                CVodeReInit(mem, t, y);
            }
        }
        if (!ok) break;
        memcpy(m.y, yv, sizeof(double) * (size_t)ny);
        m.t_s = tout;
        ab_model_output(&m, &out[i]);
        n = i + 1;
    }
    CVodeFree(&mem);
    SUNLinSolFree(LS);
    SUNMatDestroy(A);
    N_VDestroy(y);
    N_VDestroy(atol);
    SUNContext_Free(&ctx);
    return ok ? n : -1;
}
