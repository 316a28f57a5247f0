/* The real-time contract: encode/decode and log formatting allocate nothing.
 * malloc/calloc/realloc are wrapped at link time (-Wl,--wrap=...) and counted;
 * parsing must be seen allocating (so the wrapper works), the codec not. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canlog.h"
#include "dbc.h"
#include "dbc_map.h"

static unsigned long g_allocs;

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t m);
void *__wrap_realloc(void *p, size_t n);

void *__wrap_malloc(size_t n)
{
    g_allocs++;
    return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t m)
{
    g_allocs++;
    return __real_calloc(n, m);
}
void *__wrap_realloc(void *p, size_t n)
{
    g_allocs++;
    return __real_realloc(p, n);
}

static void test_codec_does_not_allocate(void **state)
{
    (void)state;
    const char *top = getenv("AIRBRAKE_SOURCE_DIR");
    char path[4096];
    (void)snprintf(path, sizeof path, "%s/dbc/airbrake.dbc", top ? top : ".");
    dbc_error err = {0};
    unsigned long before = g_allocs;
    dbc_db *db = dbc_parse_file(path, &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    assert_true(g_allocs > before); /* the wrapper sees our library's allocations */
    before = g_allocs;
    uint8_t frame[8];
    double vals[16], out[16];
    uint8_t present[16];
    for (int round = 0; round < 1000; round++) {
        for (size_t i = 0; i < db->n_messages; i++) {
            const dbc_message *m = &db->messages[i];
            assert_true(m->n_signals <= 16);
            for (size_t k = 0; k < m->n_signals; k++) {
                vals[k] = (double)(round * 7 + (int)k) * 0.37;
            }
            size_t len = 0;
            assert_true(dbc_message_encode(m, vals, frame, sizeof frame, &len, NULL) >= 0);
            assert_true(dbc_message_decode(m, frame, len, out, present) >= 0);
            const dbc_signal *s = &m->signals[0];
            (void)dbc_signal_encode(s, 1.0, frame, len, NULL);
            double v;
            (void)dbc_signal_decode(s, frame, len, &v);
            assert_non_null(dbc_find_message_by_id(db, m->id, m->extended));
        }
    }
    canlog_frame f;
    memset(&f, 0, sizeof f);
    strcpy(f.ifname, "can0");
    f.frame.can_id = 0x0CFF2080u | CAN_EFF_FLAG;
    f.frame.len = 8;
    char line[CANLOG_LINE_MAX];
    for (int i = 0; i < 1000; i++) {
        f.ts_usec = (uint32_t)i;
        assert_true(canlog_format(line, sizeof line, &f) > 0);
    }
    assert_int_equal(g_allocs - before, 0);
    dbc_free(db);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_codec_does_not_allocate)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
