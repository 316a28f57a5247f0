/* libFuzzer target: the DBC parser, then the codec and bus load on whatever
 * parsed (every signal encoded and decoded on random bytes from the input). */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "dbc.h"
#include "dbc_map.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dbc_error err = {0};
    dbc_db *db = dbc_parse_string((const char *)data, size, "fuzz.dbc", &err);
    if (!db) {
        /* the message must be terminated and located */
        if (memchr(err.text, '\0', sizeof err.text) == NULL) {
            __builtin_trap();
        }
        return 0;
    }
    uint8_t frame[DBC_MAX_FRAME_BYTES];
    for (size_t i = 0; i < sizeof frame; i++) {
        frame[i] = size ? data[i % size] : 0;
    }
    for (size_t i = 0; i < db->n_messages; i++) {
        const dbc_message *m = &db->messages[i];
        double vals[64];
        uint8_t present[64];
        if (m->n_signals <= 64) {
            (void)dbc_message_decode(m, frame, m->dlc_bytes, vals, present);
            for (size_t k = 0; k < m->n_signals; k++) {
                vals[k] = present[k] ? vals[k] : 1e300;
            }
            uint8_t out[DBC_MAX_FRAME_BYTES];
            (void)dbc_message_encode(m, vals, out, sizeof out, NULL, NULL);
        }
        for (size_t k = 0; k < m->n_signals; k++) {
            double v;
            (void)dbc_signal_decode(&m->signals[k], frame, sizeof frame, &v);
            (void)dbc_signal_encode(&m->signals[k], -v, frame, sizeof frame, NULL);
            (void)dbc_value_text(&m->signals[k], 1);
        }
        (void)dbc_attr_get(db, m->attrs, m->n_attrs, "GenMsgCycleTime");
    }
    (void)dbc_bus_load(db, 500000.0, DBC_BITS_DAVIS, NULL);
    if (db->n_messages > 0 && db->messages[0].n_signals > 0) {
        char map[2 * DBC_MAX_NAME_LEN + 64];
        int n = snprintf(map, sizeof map, "[outputs]\nq = %s.%s\n", db->messages[0].name, db->messages[0].signals[0].name);
        static const dbc_quantity q[] = {{"q", "Pa"}};
        if (n > 0 && (size_t)n < sizeof map) {
            dbc_map_free(dbc_map_parse_string(map, (size_t)n, "f.map", db, q, 1, q, 1, &err));
        }
    }
    dbc_free(db);
    return 0;
}
