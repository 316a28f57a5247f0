/* libFuzzer target: the Vector ASC and python-can CSV readers (canlog_fmt.c).
 * The input is read as both formats; nothing may crash, every frame read
 * must be one the candump writer accepts, and writing it in the format it
 * came from must succeed when its time does not go backwards. */
#define _POSIX_C_SOURCE 200809L
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "canlog.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const ext[2] = {"asc", "csv"};
    for (int k = 0; k < 2; k++) {
        char in[64], out[64];
        (void)snprintf(in, sizeof in, "/tmp/fuzz_canlog_fmt_%ld.%s", (long)getpid(), ext[k]);
        (void)snprintf(out, sizeof out, "/tmp/fuzz_canlog_fmt_%ld_out.%s", (long)getpid(), ext[k]);
        FILE *f = fopen(in, "wb");
        if (!f) {
            return 0;
        }
        (void)fwrite(data, 1, size, f);
        (void)fclose(f);
        canlog_error err;
        canlog_reader *r = canlog_open_as(in, CANLOG_FMT_AUTO, &err);
        canlog_writer *w = canlog_create(out, CANLOG_FMT_AUTO, &err);
        canlog_frame fr;
        int rc, n = 0;
        uint64_t last = 0;
        while (r && w && (rc = canlog_next(r, &fr, &err)) != 0 && n < 10000) {
            n++;
            if (rc != 1) {
                continue;
            }
            char buf[CANLOG_LINE_MAX];
            if (canlog_format(buf, sizeof buf, &fr) <= 0) {
                __builtin_trap(); /* every frame read is a valid frame */
            }
            uint64_t t = fr.ts_sec * 1000000u + fr.ts_usec;
            bool csv_fd = k == 1 && fr.fd && (fr.frame.len <= 8 || fr.frame.flags);
            if (t >= last && !csv_fd && canlog_put(w, &fr, &err) != 0) {
                __builtin_trap(); /* and writable in its own format */
            }
            last = t > last ? t : last;
        }
        canlog_close(r);
        (void)canlog_finish(w, NULL);
        (void)remove(in);
        (void)remove(out);
    }
    return 0;
}
