/* libFuzzer target: candump log line parser; every parsed frame must format
 * and re-parse to the same frame (round trip). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "canlog.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *s = (const char *)data;
    size_t pos = 0;
    unsigned line = 0;
    while (pos <= size) {
        const char *nl = memchr(s + pos, '\n', size - pos);
        size_t len = nl ? (size_t)(nl - (s + pos)) : size - pos;
        line++;
        canlog_frame f, g;
        canlog_error err = {0};
        if (canlog_parse_line(s + pos, len, "fuzz.log", line, &f, &err) == 1) {
            char buf[CANLOG_LINE_MAX];
            int n = canlog_format(buf, sizeof buf, &f);
            if (n <= 0) {
                __builtin_trap(); /* a frame we read must be writable */
            }
            if (canlog_parse_line(buf, (size_t)n, "re", 1, &g, &err) != 1 || memcmp(&f, &g, sizeof f) != 0) {
                __builtin_trap(); /* and read back as the same frame */
            }
        }
        if (!nl) {
            break;
        }
        pos += len + 1;
    }
    return 0;
}
