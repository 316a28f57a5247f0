/* rt_replay.c — the node on a virtual clock over a candump log, and the
 * signal-by-signal comparison of two logs (rt.h). Offline code: it may
 * allocate (before the cycles) and write files from the transport. */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE /* qsort_r */
#endif
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "rt.h"

typedef struct log_frames {
    canlog_frame *f;
    unsigned *line;   /* line number of each frame in its file */
    size_t n, cap;
} log_frames;

static void free_log(log_frames *l)
{
    free(l->f);
    free(l->line);
    l->f = NULL;
    l->line = NULL;
}

/* Timestamps stay below this (s) so that ns fit an int64 with room for the
 * tail (INT64_MAX ns = 9.22e9 s). */
#define RT_REPLAY_MAX_TS_S 9000000000ull

static int64_t frame_ns(const canlog_frame *f)
{
    return (int64_t)f->ts_sec * 1000000000 + (int64_t)f->ts_usec * 1000;
}

/* A log is a regular file: a device or a FIFO never ends (/dev/zero). */
static int regular_file(const char *path, char *err, size_t errlen)
{
    struct stat sb;
    if (stat(path, &sb) != 0) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    if (!S_ISREG(sb.st_mode)) {
        snprintf(err, errlen, "%s: not a regular file (a candump log file is needed)", path);
        return -1;
    }
    return 0;
}

static int read_log(const char *path, log_frames *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (regular_file(path, err, errlen) != 0)
        return -1;
    canlog_error e;
    canlog_fmt fmt = canlog_fmt_of_path(path, NULL); /* .asc / .csv by extension, anything else candump -L */
    canlog_reader *r = canlog_open_as(path, fmt == CANLOG_FMT_UNKNOWN ? CANLOG_FMT_CANDUMP : fmt, &e);
    if (r == NULL) {
        snprintf(err, errlen, "%s", e.text);
        return -1;
    }
    for (;;) {
        canlog_frame f;
        int rc = canlog_next(r, &f, &e);
        if (rc == 0)
            break;
        if (rc < 0) {
            snprintf(err, errlen, "%s", e.text);
            canlog_close(r);
            free_log(out);
            return -1;
        }
        if (f.ts_sec >= RT_REPLAY_MAX_TS_S) {
            snprintf(err, errlen, "%s:%u: timestamp %" PRIu64 ".%06u s: valid below %llu s (ns in a signed 64-bit integer)",
                     path, canlog_line(r), f.ts_sec, f.ts_usec, (unsigned long long)RT_REPLAY_MAX_TS_S);
            canlog_close(r);
            free_log(out);
            return -1;
        }
        if (out->n == out->cap) {
            size_t nc = out->cap ? out->cap * 2 : 1024;
            canlog_frame *p = realloc(out->f, nc * sizeof *p);
            if (p != NULL)
                out->f = p;
            unsigned *q = p ? realloc(out->line, nc * sizeof *q) : NULL;
            if (q != NULL)
                out->line = q;
            if (p == NULL || q == NULL) {
                snprintf(err, errlen, "%s: out of memory", path);
                canlog_close(r);
                free_log(out);
                return -1;
            }
            out->cap = nc;
        }
        out->line[out->n] = canlog_line(r);
        out->f[out->n++] = f;
    }
    canlog_close(r);
    if (out->f == NULL) {   /* an empty log: still a valid (empty) array */
        out->f = malloc(sizeof *out->f);
        out->line = malloc(sizeof *out->line);
        if (out->f == NULL || out->line == NULL) {
            snprintf(err, errlen, "%s: out of memory", path);
            free_log(out);
            return -1;
        }
        out->cap = 1;
    }
    return 0;
}

void rt_replay_opts_defaults(rt_replay_opts *o)
{
    memset(o, 0, sizeof *o);
    o->max_gap_us = RT_REPLAY_MAX_GAP_US;
    o->max_out_bytes = RT_REPLAY_MAX_OUT_BYTES;
}

/* Order of a stable sort by timestamp: the line number breaks ties. */
static int cmp_ts(const void *a, const void *b, void *ctx)
{
    const log_frames *l = ctx;
    size_t i = *(const size_t *)a, j = *(const size_t *)b;
    int64_t ta = frame_ns(&l->f[i]), tb = frame_ns(&l->f[j]);
    if (ta != tb)
        return ta < tb ? -1 : 1;
    return l->line[i] < l->line[j] ? -1 : l->line[i] > l->line[j];
}

/* The frames replay uses (not ' T', of the chosen interface), in time order,
 * checked: one interface unless o->iface, non-decreasing timestamps unless
 * o->sort, no gap longer than o->max_gap_us. Compacts `l` in place. */
static int select_frames(const char *path, log_frames *l, const rt_replay_opts *o, char *err, size_t errlen)
{
    size_t m = 0;
    char first_if[CANLOG_IFNAME_MAX + 1] = "";
    unsigned first_if_line = 0;
    for (size_t i = 0; i < l->n; i++) {
        const canlog_frame *f = &l->f[i];
        if (f->dir == 'T')
            continue;   /* frames a node sent, in a record of a run */
        if (o->iface != NULL) {
            if (strcmp(f->ifname, o->iface) != 0)
                continue;
        } else if (first_if_line == 0) {
            memcpy(first_if, f->ifname, sizeof first_if);
            first_if_line = l->line[i];
        } else if (strcmp(f->ifname, first_if) != 0) {
            snprintf(err, errlen, "%s:%u: a frame of interface '%s' after frames of '%s' (line %u): choose one with --iface NAME",
                     path, l->line[i], f->ifname, first_if, first_if_line);
            return -1;
        }
        l->f[m] = l->f[i];
        l->line[m] = l->line[i];
        m++;
    }
    l->n = m;
    if (m == 0) {
        snprintf(err, errlen, o->iface ? "%s: no frames of interface '%s' to replay" : "%s: no frames to replay%s", path,
                 o->iface ? o->iface : "");
        return -1;
    }
    if (o->sort) {
        size_t *idx = malloc(m * sizeof *idx);
        canlog_frame *f = malloc(m * sizeof *f);
        unsigned *ln = malloc(m * sizeof *ln);
        if (idx == NULL || f == NULL || ln == NULL) {
            free(idx);
            free(f);
            free(ln);
            snprintf(err, errlen, "%s: out of memory", path);
            return -1;
        }
        for (size_t i = 0; i < m; i++)
            idx[i] = i;
        qsort_r(idx, m, sizeof *idx, cmp_ts, l);
        for (size_t i = 0; i < m; i++) {
            f[i] = l->f[idx[i]];
            ln[i] = l->line[idx[i]];
        }
        free(idx);
        free(l->f);
        free(l->line);
        l->f = f;
        l->line = ln;
    }
    for (size_t i = 1; i < m; i++) {
        int64_t a = frame_ns(&l->f[i - 1]), b = frame_ns(&l->f[i]);
        if (b < a) {
            snprintf(err, errlen, "%s:%u: timestamp %.6f s is %.6f s earlier than that of line %u (timestamps must not "
                     "decrease on an interface; --sort orders them)",
                     path, l->line[i], (double)b / 1e9, (double)(a - b) / 1e9, l->line[i - 1]);
            return -1;
        }
    }
    for (size_t i = 1; i < m; i++) {   /* after the order: a stray frame is named as out of order, not as a gap */
        int64_t a = frame_ns(&l->f[i - 1]), b = frame_ns(&l->f[i]);
        if ((uint64_t)(b - a) > o->max_gap_us * 1000u) {
            snprintf(err, errlen, "%s:%u: timestamp jumps %.6f s after line %u: more than the limit of %.6g s (--max-gap S)",
                     path, l->line[i], (double)(b - a) / 1e9, l->line[i - 1], (double)o->max_gap_us / 1e6);
            return -1;
        }
    }
    return 0;
}

/* ---- the replay transport: frames of a log up to the virtual now ---- */

typedef struct replay_tp {
    const log_frames *in;
    size_t next;
    int64_t now_ns;
    FILE *out;
    char ifname[CANLOG_IFNAME_MAX + 1];
    uint64_t written;
    int write_failed;
} replay_tp;

static int replay_recv(struct can_transport *t, struct can_rx_frame *out, size_t max)
{
    replay_tp *r = t->impl;
    size_t got = 0;
    while (got < max && r->next < r->in->n && frame_ns(&r->in->f[r->next]) <= r->now_ns) {
        const canlog_frame *lf = &r->in->f[r->next++];
        if (lf->fd) {
            t->sock.stats.fd_rejected++;
            continue;
        }
        struct can_frame f;
        memset(&f, 0, sizeof f);
        f.can_id = lf->frame.can_id;
        f.len = lf->frame.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : lf->frame.len;
        memcpy(f.data, lf->frame.data, f.len);
        if (f.can_id & CAN_ERR_FLAG) {
            t->sock.stats.rx_err_frames++;
            (void)can_err_decode(&f, &t->sock.stats.err);
            continue;
        }
        t->sock.stats.rx_frames++;
        out[got].frame = f;
        out[got].ts_ns = frame_ns(lf);
        got++;
    }
    return (int)got;
}

static int replay_send(struct can_transport *t, const struct can_frame *frame)
{
    replay_tp *r = t->impl;
    t->sock.stats.tx_frames++;
    if (r->out == NULL)
        return 1;
    canlog_frame lf;
    memset(&lf, 0, sizeof lf);
    int64_t ns = r->now_ns < 0 ? 0 : r->now_ns;
    lf.ts_sec = (uint64_t)(ns / 1000000000);
    lf.ts_usec = (uint32_t)((ns % 1000000000) / 1000);
    memcpy(lf.ifname, r->ifname, sizeof lf.ifname);
    lf.frame.can_id = frame->can_id;
    lf.frame.len = frame->len;
    memcpy(lf.frame.data, frame->data, frame->len);
    if (canlog_write(r->out, &lf) != 0)
        r->write_failed = 1;
    r->written++;
    return 1;
}

static void replay_close(struct can_transport *t)
{
    (void)t;
}

static const struct can_transport_ops replay_ops = {replay_recv, replay_send, replay_close};

/* Longest line replay_send writes for interface `ifname`: "(" 10 digits "."
 * 6 digits ") " ifname " " 8-digit ID "#" 16 hex digits "\n". */
static uint64_t out_line_max(const char *ifname)
{
    return 19u + 1u + strlen(ifname) + 1u + 8u + 1u + 16u + 1u;
}

int rt_replay(rt_node *n, const char *in, FILE *out, const rt_replay_opts *opts, rt_replay_result *res, char *err,
              size_t errlen)
{
    rt_replay_opts defaults;
    if (opts == NULL) {
        rt_replay_opts_defaults(&defaults);
        opts = &defaults;
    }
    log_frames lf;
    if (read_log(in, &lf, err, errlen) != 0)
        return -1;
    size_t frames_read = lf.n;
    if (select_frames(in, &lf, opts, err, errlen) != 0) {
        free_log(&lf);
        return -1;
    }
    replay_tp r;
    memset(&r, 0, sizeof r);
    r.in = &lf;
    r.out = out;
    memcpy(r.ifname, lf.f[0].ifname, sizeof r.ifname);
    struct can_transport t;
    memset(&t, 0, sizeof t);
    t.ops = &replay_ops;
    t.kind = "replay";
    t.sock.fd = -1;
    t.impl = &r;

    int64_t t0 = frame_ns(&lf.f[0]);
    int64_t last = frame_ns(&lf.f[lf.n - 1]);   /* in time order (select_frames) */
    int64_t end = last + (int64_t)opts->tail_us * 1000;
    /* the output's size bound: each due message once per cycle time */
    uint64_t ticks_total = (uint64_t)((end - t0) / n->period_ns) + 1u;
    uint64_t frames_max = 0;
    for (int i = 0; i < n->n_tx; i++)
        if (n->tx[i].cycle_ticks > 0)
            frames_max += ticks_total / n->tx[i].cycle_ticks + 1u;
    uint64_t bytes_max = out ? frames_max * out_line_max(r.ifname) : 0;
    if (bytes_max > opts->max_out_bytes) {
        snprintf(err, errlen, "%s: %.3f s of frames (line %u to %u)%s would write up to %.1f MB: more than the limit of "
                 "%.1f MB (--max-out-mb N)",
                 in, (double)(last - t0) / 1e9, lf.line[0], lf.line[lf.n - 1], opts->tail_us ? " plus the tail" : "",
                 (double)bytes_max / 1e6, (double)opts->max_out_bytes / 1e6);
        free_log(&lf);
        return -1;
    }
    rt_node_set_t0(n, t0);
    n->real_clock = false;
    uint64_t ticks = 0;
    for (int64_t now = t0; now <= end || r.next < lf.n; now += n->period_ns) {
        r.now_ns = now;
        rt_node_cycle(n, &t, now, now);
        rt_node_account(n, 0, 0);   /* virtual clock: no latency, no compute time (StepTimeMax 0) */
        ticks++;
    }
    if (res) {
        res->frames_in = frames_read;
        res->frames_out = r.written;
        res->ticks = ticks;
    }
    free_log(&lf);
    if (r.write_failed || (out && ferror(out))) {
        snprintf(err, errlen, "error writing the output log: %s", strerror(errno));
        return -1;
    }
    return 0;
}

/* ---- comparison ---- */

typedef struct tol_entry {
    char name[128];
    double v;
} tol_entry;

typedef struct tol_spec {
    tol_entry e[64];
    int n;
    double def;
} tol_spec;

static int parse_tol(const char *spec, tol_spec *t, char *err, size_t errlen)
{
    memset(t, 0, sizeof *t);
    if (spec == NULL || spec[0] == '\0')
        return 0;
    const char *p = spec;
    while (*p) {
        const char *end = strchr(p, ',');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        char tok[192];
        if (len == 0 || len >= sizeof tok) {
            snprintf(err, errlen, "--tolerance '%s': empty or too long entry (valid: VALUE or SIGNAL=VALUE,...)", spec);
            return -1;
        }
        memcpy(tok, p, len);
        tok[len] = '\0';
        char *eq = strchr(tok, '=');
        const char *num = eq ? eq + 1 : tok;
        char *e = NULL;
        errno = 0;
        double v = strtod(num, &e);
        if (e == num || *e != '\0' || errno || !isfinite(v) || v < 0) {
            snprintf(err, errlen, "--tolerance '%s': '%s' is not a number >= 0 (valid: VALUE or SIGNAL=VALUE,...)",
                     spec, num);
            return -1;
        }
        if (eq) {
            *eq = '\0';
            if (t->n >= (int)(sizeof t->e / sizeof t->e[0]) || strlen(tok) >= sizeof t->e[0].name) {
                snprintf(err, errlen, "--tolerance: too many entries or name too long");
                return -1;
            }
            snprintf(t->e[t->n].name, sizeof t->e[t->n].name, "%s", tok);
            t->e[t->n].v = v;
            t->n++;
        } else {
            t->def = v;
        }
        p += len;
        if (*p == ',')
            p++;
    }
    return 0;
}

static double tol_for(const tol_spec *t, const dbc_message *m, const dbc_signal *s)
{
    char full[256];
    snprintf(full, sizeof full, "%s.%s", m->name, s->name);
    for (int i = 0; i < t->n; i++)
        if (strcmp(t->e[i].name, full) == 0)
            return t->e[i].v;
    for (int i = 0; i < t->n; i++)
        if (strcmp(t->e[i].name, s->name) == 0)
            return t->e[i].v;
    return t->def;
}

/* indices of frames per message of db; index n_messages collects unknown IDs */
static size_t **group(const dbc_db *db, const log_frames *l, size_t **counts)
{
    size_t nm = db->n_messages + 1;
    size_t **idx = calloc(nm, sizeof *idx);
    *counts = calloc(nm, sizeof **counts);
    if (idx == NULL || *counts == NULL) {
        free(idx);
        free(*counts);
        *counts = NULL;
        return NULL;
    }
    for (size_t m = 0; m < nm; m++) {
        idx[m] = calloc(l->n ? l->n : 1, sizeof **idx);
        if (idx[m] == NULL) {
            for (size_t j = 0; j < m; j++)
                free(idx[j]);
            free(idx);
            free(*counts);
            *counts = NULL;
            return NULL;
        }
    }
    for (size_t i = 0; i < l->n; i++) {
        const canlog_frame *f = &l->f[i];
        bool ext = (f->frame.can_id & CAN_EFF_FLAG) != 0;
        const dbc_message *m = dbc_find_message_by_id(db, f->frame.can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK), ext);
        size_t k = m ? (size_t)(m - db->messages) : db->n_messages;
        idx[k][(*counts)[k]++] = i;
    }
    return idx;
}

static void free_group(size_t **idx, size_t *counts, size_t nm)
{
    if (idx)
        for (size_t m = 0; m < nm; m++)
            free(idx[m]);
    free(idx);
    free(counts);
}

int rt_compare_logs(const dbc_db *db, const char *got, const char *expected, const char *tolerance_spec,
                    uint64_t time_tol_us, FILE *report, char *err, size_t errlen)
{
    tol_spec tol;
    if (parse_tol(tolerance_spec, &tol, err, errlen) != 0)
        return -1;
    log_frames g, e;
    if (read_log(got, &g, err, errlen) != 0)
        return -1;
    if (read_log(expected, &e, err, errlen) != 0) {
        free_log(&g);
        return -1;
    }
    size_t *gc = NULL, *ec = NULL;
    size_t **gi = group(db, &g, &gc), **ei = group(db, &e, &ec);
    size_t nm = db->n_messages + 1;
    int rc = -1;
    if (gi == NULL || ei == NULL) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    /* first deviation: earliest expected timestamp; largest: biggest |diff|
     * relative to the tolerance (or to one bit of the signal when 0) */
    uint64_t deviations = 0, compared = 0, values = 0;
    int64_t first_t = INT64_MAX;
    char first[512] = "", largest[512] = "";
    double largest_score = -1.0;
    for (size_t m = 0; m < nm; m++) {
        const dbc_message *msg = m < db->n_messages ? &db->messages[m] : NULL;
        const char *mname = msg ? msg->name : "(IDs not in the DBC)";
        if (gc[m] != ec[m]) {
            deviations++;
            int64_t t = INT64_MAX;
            size_t k = gc[m] < ec[m] ? gc[m] : ec[m];
            if (k < ec[m])
                t = frame_ns(&e.f[ei[m][k]]);
            else if (k < gc[m])
                t = frame_ns(&g.f[gi[m][k]]);
            if (t < first_t) {
                first_t = t;
                snprintf(first, sizeof first, "%s: %zu frames expected, %zu got (the %zu-th is the first missing or extra one, t=%.6f s)",
                         mname, ec[m], gc[m], k + 1, (double)t / 1e9);
            }
            if (largest_score < INFINITY) {
                largest_score = INFINITY;
                snprintf(largest, sizeof largest, "%s: %zu frames expected, %zu got", mname, ec[m], gc[m]);
            }
        }
        size_t k_n = gc[m] < ec[m] ? gc[m] : ec[m];
        for (size_t k = 0; k < k_n; k++) {
            const canlog_frame *fg = &g.f[gi[m][k]], *fe = &e.f[ei[m][k]];
            compared++;
            int64_t te = frame_ns(fe), tg = frame_ns(fg);
            int64_t dt = tg - te;
            if ((uint64_t)(dt < 0 ? -dt : dt) > time_tol_us * 1000u) {
                deviations++;
                if (te < first_t) {
                    first_t = te;
                    snprintf(first, sizeof first, "%s frame %zu: at t=%.6f s expected, t=%.6f s got", mname, k + 1,
                             (double)te / 1e9, (double)tg / 1e9);
                }
            }
            if (msg == NULL) {
                if (fg->frame.can_id != fe->frame.can_id || fg->frame.len != fe->frame.len ||
                    memcmp(fg->frame.data, fe->frame.data, fg->frame.len) != 0) {
                    deviations++;
                    if (te < first_t) {
                        first_t = te;
                        snprintf(first, sizeof first, "frame %zu of IDs not in the DBC differs at t=%.6f s", k + 1,
                                 (double)te / 1e9);
                    }
                }
                continue;
            }
            double vg[256], ve[256];
            uint8_t pg[256], pe[256];
            if (msg->n_signals > 256)
                continue;
            (void)dbc_message_decode(msg, fg->frame.data, fg->frame.len, vg, pg);
            (void)dbc_message_decode(msg, fe->frame.data, fe->frame.len, ve, pe);
            for (size_t s = 0; s < msg->n_signals; s++) {
                const dbc_signal *sg = &msg->signals[s];
                values++;
                if (pg[s] != pe[s]) {
                    deviations++;
                    if (te < first_t) {
                        first_t = te;
                        snprintf(first, sizeof first, "t=%.6f s %s.%s: present in one log only", (double)te / 1e9,
                                 mname, sg->name);
                    }
                    continue;
                }
                if (!pg[s])
                    continue;
                double d = fabs(vg[s] - ve[s]);
                double tl = tol_for(&tol, msg, sg);
                double unit = tl > 0 ? tl : (sg->factor != 0 ? fabs(sg->factor) : 1.0);
                double score = d / unit;
                if (d > 0 && score > largest_score) {
                    largest_score = score;
                    snprintf(largest, sizeof largest, "t=%.6f s %s.%s: expected %.9g %s, got %.9g (|diff| %.6g, tolerance %.6g)",
                             (double)te / 1e9, mname, sg->name, ve[s], sg->unit, vg[s], d, tl);
                }
                if (d > tl * (1 + 1e-12)) {
                    deviations++;
                    if (te < first_t) {
                        first_t = te;
                        snprintf(first, sizeof first, "t=%.6f s %s.%s: expected %.9g %s, got %.9g (|diff| %.6g > tolerance %.6g)",
                                 (double)te / 1e9, mname, sg->name, ve[s], sg->unit, vg[s], d, tl);
                    }
                }
            }
        }
    }
    if (deviations == 0) {
        fprintf(report, "replay: %s matches %s: %" PRIu64 " frames, %" PRIu64 " signal values compared; largest deviation: %s\n",
                got, expected, compared, values, largest[0] ? largest : "none (identical)");
        rc = 0;
    } else {
        fprintf(report, "replay: %s differs from %s: %" PRIu64 " deviations in %" PRIu64 " frames compared\n", got,
                expected, deviations, compared);
        fprintf(report, "  first:   %s\n", first[0] ? first : "(none within tolerance; see largest)");
        fprintf(report, "  largest: %s\n", largest[0] ? largest : "(timing only)");
        rc = 1;
    }
out:
    free_group(gi, gc, nm);
    free_group(ei, ec, nm);
    free_log(&g);
    free_log(&e);
    return rc;
}
