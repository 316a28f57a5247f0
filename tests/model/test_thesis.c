/* test_thesis — the thesis's published numbers (issue 2 acceptance):
 * all 14 response times of Tables 5.2, 5.4, 5.6 within 0.010 s, the
 * vehicle-1 choked flows within 0.5 %, hard-stop times within 0.01 s. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <cmocka.h>

#include "thesis.h"

static void test_numbers(void **state)
{
    (void)state;
    thesis_row rows[THESIS_MAX_ROWS];
    char err[256];
    int n = thesis_compute(1e-3, rows, THESIS_MAX_ROWS, err, sizeof err);
    assert_true(n > 0);
    int nresp = 0, nflow = 0, nstop = 0;
    double worst = 0, sum2 = 0;
    for (int i = 0; i < n; i++) {
        const thesis_row *r = &rows[i];
        assert_false(isnan(r->model));
        switch (r->kind) {
        case TK_RESPONSE:
            nresp++;
            sum2 += (r->model - r->thesis) * (r->model - r->thesis);
            if (fabs(r->model - r->thesis) > worst) worst = fabs(r->model - r->thesis);
            if (fabs(r->model - r->thesis) > 0.010) fail_msg("%s %s: %.4f s vs thesis %.2f s", r->vehicle, r->what, r->model, r->thesis);
            break;
        case TK_FLOW:
            nflow++;
            if (fabs(r->model / r->thesis - 1.0) > 0.005) fail_msg("%s: %.6f vs %.6f kg/s", r->what, r->model, r->thesis);
            break;
        case TK_STOP:
            nstop++;
            if (fabs(r->model - r->thesis) > 0.01) fail_msg("%s: %.4f vs %.2f s", r->what, r->model, r->thesis);
            break;
        default:
            break;   /* read off plots: shown by `airbrake thesis`, not asserted */
        }
    }
    printf("[thesis] %d response times: rms error %.2f ms, worst %.2f ms\n", nresp, 1e3 * sqrt(sum2 / nresp), 1e3 * worst);
    assert_int_equal(nresp, 14);
    assert_int_equal(nflow, 3);
    assert_int_equal(nstop, 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_numbers)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
