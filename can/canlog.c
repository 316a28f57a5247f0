/* candump log reader/writer (see canlog.h). */
#include "canlog.h"
#include "canlog_internal.h"

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

bool canlog_fd_len_valid(unsigned len)
{
    return len <= 8u || len == 12u || len == 16u || len == 20u || len == 24u || len == 32u || len == 48u ||
           len == 64u;
}

void canlog_set_error(canlog_error *err, const char *src, unsigned line, size_t col0, const char *fmt, ...)
{
    if (!err) {
        return;
    }
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(msg, sizeof msg, fmt, ap); // NOLINT(clang-analyzer-valist.Uninitialized): va_start is two lines up
    va_end(ap);
    err->line = line;
    err->column = (unsigned)col0 + 1u;
    if (line == 0) {
        (void)snprintf(err->text, sizeof err->text, "%s: %s", src ? src : "<line>", msg);
    } else {
        (void)snprintf(err->text, sizeof err->text, "%s:%u:%u: %s", src ? src : "<line>", line, err->column, msg);
    }
}

#define lerr canlog_set_error

static int hexval(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

static const char *show(const char *l, size_t n, size_t i, char *buf, size_t cap)
{
    if (i >= n) {
        return "end of line";
    }
    unsigned char c = (unsigned char)l[i];
    if (c >= 0x20 && c < 0x7f) {
        (void)snprintf(buf, cap, "'%c'", c);
    } else {
        (void)snprintf(buf, cap, "byte 0x%02X", c);
    }
    return buf;
}

int canlog_parse_line(const char *l, size_t n, const char *src, unsigned ln, canlog_frame *out, canlog_error *err)
{
    char sb[16];
    if (!l || !out) {
        lerr(err, src, ln, 0, "missing argument");
        return -1;
    }
    if (n > 0 && l[n - 1] == '\n') {
        n--;
    }
    if (n > 0 && l[n - 1] == '\r') {
        n--;
    }
    if (n == 0 || l[0] != '(') {
        return 0;
    }
    memset(out, 0, sizeof *out);
    size_t i = 1;
    /* seconds */
    size_t s0 = i;
    uint64_t sec = 0;
    while (i < n && l[i] >= '0' && l[i] <= '9') {
        unsigned d = (unsigned)(l[i] - '0');
        if (sec > (UINT64_MAX - d) / 10u) {
            lerr(err, src, ln, s0, "timestamp seconds overflow 64 bits");
            return -1;
        }
        sec = sec * 10u + d;
        i++;
    }
    if (i == s0 || i - s0 > 20u) {
        lerr(err, src, ln, i, "expected the timestamp's seconds (1..20 decimal digits) after '(', found %s",
             show(l, n, i, sb, sizeof sb));
        return -1;
    }
    out->ts_sec = sec;
    out->sec_width = (uint8_t)(i - s0);
    if (i >= n || l[i] != '.') {
        lerr(err, src, ln, i, "expected '.' in the timestamp, found %s", show(l, n, i, sb, sizeof sb));
        return -1;
    }
    i++;
    size_t u0 = i;
    uint32_t usec = 0;
    while (i < n && l[i] >= '0' && l[i] <= '9' && i - u0 < 7u) {
        usec = usec * 10u + (uint32_t)(l[i] - '0');
        i++;
    }
    if (i - u0 != 6u) {
        lerr(err, src, ln, u0, "expected exactly 6 decimals in the timestamp (microseconds), found %zu", i - u0);
        return -1;
    }
    out->ts_usec = usec;
    if (i >= n || l[i] != ')') {
        lerr(err, src, ln, i, "expected ')' after the timestamp, found %s", show(l, n, i, sb, sizeof sb));
        return -1;
    }
    i++;
    if (i >= n || l[i] != ' ') {
        lerr(err, src, ln, i, "expected one space after the timestamp, found %s", show(l, n, i, sb, sizeof sb));
        return -1;
    }
    i++;
    size_t f0 = i;
    while (i < n && l[i] != ' ' && l[i] != '\t' && (unsigned char)l[i] > 0x20) {
        i++;
    }
    if (i == f0 || i - f0 > CANLOG_IFNAME_MAX) {
        lerr(err, src, ln, f0, "expected an interface name of 1..%u characters, found %s", CANLOG_IFNAME_MAX,
             i == f0 ? show(l, n, i, sb, sizeof sb) : "a longer one");
        return -1;
    }
    memcpy(out->ifname, l + f0, i - f0);
    out->ifname[i - f0] = '\0';
    if (i >= n || l[i] != ' ') {
        lerr(err, src, ln, i, "expected one space after the interface name, found %s", show(l, n, i, sb, sizeof sb));
        return -1;
    }
    i++;
    /* ID */
    size_t id0 = i;
    uint32_t id = 0;
    while (i < n && hexval(l[i]) >= 0 && i - id0 < 9u) {
        id = (id << 4) | (uint32_t)hexval(l[i]);
        i++;
    }
    size_t idn = i - id0;
    if ((idn != 3u && idn != 8u) || i >= n || l[i] != '#') {
        lerr(err, src, ln, id0, "expected a CAN ID of 3 hex digits (11-bit) or 8 hex digits (29-bit or error frame) "
             "followed by '#'");
        return -1;
    }
    if (idn == 3u) {
        if (id > CAN_SFF_MASK) {
            lerr(err, src, ln, id0, "11-bit ID %03X is larger than 7FF", (unsigned)id);
            return -1;
        }
        out->frame.can_id = id;
    } else if (id & CAN_ERR_FLAG) {
        if (id & ~(CAN_ERR_FLAG | CAN_ERR_MASK)) {
            lerr(err, src, ln, id0, "error frame ID %08X has bits above 0x3FFFFFFF", (unsigned)id);
            return -1;
        }
        out->frame.can_id = id;
    } else {
        if (id > CAN_EFF_MASK) {
            lerr(err, src, ln, id0, "29-bit ID %08X is larger than 1FFFFFFF (20000000 marks an error frame)",
                 (unsigned)id);
            return -1;
        }
        out->frame.can_id = id | CAN_EFF_FLAG;
    }
    i++; /* '#' */
    unsigned maxlen = 8u;
    if (i < n && l[i] == '#') {
        if (id & CAN_ERR_FLAG) {
            lerr(err, src, ln, i, "an error frame cannot be a CAN FD frame ('##')");
            return -1;
        }
        out->fd = true;
        maxlen = 64u;
        i++;
        int fl = i < n ? hexval(l[i]) : -1;
        if (fl < 0) {
            lerr(err, src, ln, i, "expected one hex digit of CAN FD flags after '##', found %s",
                 show(l, n, i, sb, sizeof sb));
            return -1;
        }
        out->frame.flags = (uint8_t)fl;
        i++;
    } else if (i < n && (l[i] == 'R' || l[i] == 'r')) {
        if (id & CAN_ERR_FLAG) {
            lerr(err, src, ln, i, "an error frame cannot be a remote frame");
            return -1;
        }
        out->frame.can_id |= CAN_RTR_FLAG;
        i++;
        if (i < n && l[i] >= '0' && l[i] <= '9') {
            if (l[i] > '8') {
                lerr(err, src, ln, i, "RTR length %c is larger than 8", l[i]);
                return -1;
            }
            out->frame.len = (uint8_t)(l[i] - '0');
            i++;
        }
        maxlen = 0;
    }
    unsigned len = 0;
    if (maxlen > 0) {
        size_t d0 = i;
        while (i < n && hexval(l[i]) >= 0) {
            if (i + 1 >= n || hexval(l[i + 1]) < 0) {
                lerr(err, src, ln, i, "expected two hex digits per data byte (odd number of digits)");
                return -1;
            }
            if (len >= maxlen) {
                lerr(err, src, ln, d0, "more than %u data bytes", maxlen);
                return -1;
            }
            out->frame.data[len++] = (uint8_t)(hexval(l[i]) << 4 | hexval(l[i + 1]));
            i += 2;
        }
        if (out->fd && !canlog_fd_len_valid(len)) {
            lerr(err, src, ln, d0, "CAN FD payload of %u bytes is not valid (0..8, 12, 16, 20, 24, 32, 48, 64)", len);
            return -1;
        }
        out->frame.len = (uint8_t)len;
        if (!out->fd && len == 8u && i < n && l[i] == '_') {
            int d = i + 1 < n ? hexval(l[i + 1]) : -1;
            if (d < 9) {
                lerr(err, src, ln, i + 1, "expected a DLC 9..F after '_'");
                return -1;
            }
            out->len8_dlc = (uint8_t)d;
            i += 2;
        }
    }
    if (i + 2 == n && l[i] == ' ' && (l[i + 1] == 'R' || l[i + 1] == 'T')) {
        out->dir = l[i + 1];
        i += 2;
    }
    if (i != n) {
        lerr(err, src, ln, i, "unexpected %s after the frame (expected the end of the line, or \" R\"/\" T\")",
             show(l, n, i, sb, sizeof sb));
        return -1;
    }
    return 1;
}

static const char k_hex[] = "0123456789ABCDEF";

int canlog_format(char *buf, size_t cap, const canlog_frame *f)
{
    if (!buf || !f || cap < CANLOG_LINE_MAX) {
        /* every valid line fits in CANLOG_LINE_MAX; require it so no length checks are needed below */
        if (buf && cap) {
            buf[0] = '\0';
        }
        return -1;
    }
    const struct canfd_frame *cf = &f->frame;
    size_t ifl = 0;
    while (ifl < sizeof f->ifname && f->ifname[ifl] != '\0') {
        ifl++;
    }
    bool err_frame = (cf->can_id & CAN_ERR_FLAG) != 0;
    bool rtr = (cf->can_id & CAN_RTR_FLAG) != 0;
    if (ifl == 0 || ifl > CANLOG_IFNAME_MAX || f->ts_usec > 999999u || (f->fd && (!canlog_fd_len_valid(cf->len) || rtr || err_frame)) ||
        (!f->fd && cf->len > 8u) || f->sec_width > 20u) {
        buf[0] = '\0';
        return -1;
    }
    for (size_t k = 0; k < ifl; k++) {
        if ((unsigned char)f->ifname[k] <= 0x20) {
            buf[0] = '\0';
            return -1;
        }
    }
    /* "(" seconds "." usec ") " */
    size_t i = 0;
    buf[i++] = '(';
    char digits[21];
    unsigned nd = 0;
    uint64_t s = f->ts_sec;
    do {
        digits[nd++] = (char)('0' + s % 10u);
        s /= 10u;
    } while (s);
    unsigned width = f->sec_width ? f->sec_width : 10u;
    for (unsigned k = nd; k < width; k++) {
        buf[i++] = '0';
    }
    while (nd) {
        buf[i++] = digits[--nd];
    }
    buf[i++] = '.';
    uint32_t u = f->ts_usec;
    for (int k = 5; k >= 0; k--) {
        buf[i + (size_t)k] = (char)('0' + u % 10u);
        u /= 10u;
    }
    i += 6;
    buf[i++] = ')';
    buf[i++] = ' ';
    memcpy(buf + i, f->ifname, ifl);
    i += ifl;
    buf[i++] = ' ';
    uint32_t id;
    unsigned idd;
    if (err_frame) {
        id = cf->can_id & (CAN_ERR_FLAG | CAN_ERR_MASK);
        idd = 8;
    } else if (cf->can_id & CAN_EFF_FLAG) {
        id = cf->can_id & CAN_EFF_MASK;
        idd = 8;
    } else {
        id = cf->can_id & CAN_SFF_MASK;
        idd = 3;
    }
    for (unsigned k = idd; k-- > 0;) {
        buf[i++] = k_hex[(id >> (4u * k)) & 0xFu];
    }
    buf[i++] = '#';
    if (f->fd) {
        buf[i++] = '#';
        buf[i++] = k_hex[cf->flags & 0xFu];
    } else if (rtr) {
        buf[i++] = 'R';
        if (cf->len > 0) {
            buf[i++] = (char)('0' + cf->len);
        }
    }
    if (!rtr) {
        for (unsigned k = 0; k < cf->len; k++) {
            buf[i++] = k_hex[cf->data[k] >> 4];
            buf[i++] = k_hex[cf->data[k] & 0xFu];
        }
        if (!f->fd && cf->len == 8u && f->len8_dlc > 8u && f->len8_dlc <= 15u) {
            buf[i++] = '_';
            buf[i++] = k_hex[f->len8_dlc];
        }
    }
    if (f->dir == 'R' || f->dir == 'T') {
        buf[i++] = ' ';
        buf[i++] = f->dir;
    }
    buf[i++] = '\n';
    buf[i] = '\0';
    return (int)i;
}

int canlog_write(FILE *out, const canlog_frame *f)
{
    char line[CANLOG_LINE_MAX];
    int n = canlog_format(line, sizeof line, f);
    if (n < 0 || !out) {
        return -1;
    }
    return fwrite(line, 1, (size_t)n, out) == (size_t)n ? 0 : -1;
}

canlog_reader *canlog_open(const char *path, canlog_error *err)
{
    return canlog_open_as(path, CANLOG_FMT_CANDUMP, err);
}

canlog_reader *canlog_open_as(const char *path, canlog_fmt fmt, canlog_error *err)
{
    if (!path) {
        lerr(err, "(null)", 0, 0, "no file name");
        return NULL;
    }
    if (fmt == CANLOG_FMT_AUTO) {
        fmt = canlog_fmt_of_path(path, err);
    }
    if (fmt != CANLOG_FMT_CANDUMP && fmt != CANLOG_FMT_ASC && fmt != CANLOG_FMT_CSV) {
        if (fmt != CANLOG_FMT_UNKNOWN) { /* canlog_fmt_of_path filled *err for UNKNOWN */
            lerr(err, path, 0, 0, "unknown log format (valid: " CANLOG_FMT_NAMES ")");
        }
        return NULL;
    }
    canlog_reader *r = calloc(1, sizeof *r);
    if (!r) {
        lerr(err, path, 0, 0, "out of memory");
        return NULL;
    }
    if (strcmp(path, "-") == 0) {
        r->f = stdin;
    } else {
        r->f = fopen(path, "rb");
        r->close_f = true;
    }
    size_t pl = strlen(path);
    r->name = malloc(pl + 1);
    if (!r->f || !r->name) {
        lerr(err, path, 0, 0, "cannot open: %s", r->f ? "out of memory" : strerror(errno));
        if (r->f && r->close_f) {
            (void)fclose(r->f);
        }
        free(r->name);
        free(r);
        return NULL;
    }
    memcpy(r->name, path, pl + 1);
    r->fmt = fmt;
    return r;
}

canlog_fmt canlog_reader_fmt(const canlog_reader *r) { return r ? r->fmt : CANLOG_FMT_UNKNOWN; }
unsigned long canlog_frames(const canlog_reader *r) { return r ? r->frames : 0; }

int canlog_next(canlog_reader *r, canlog_frame *out, canlog_error *err)
{
    if (!r || !out) {
        lerr(err, "(null)", 0, 0, "missing argument");
        return -1;
    }
    char buf[CANLOG_READ_LINE_MAX + 2];
    for (;;) {
        size_t n = 0;
        int c = 0;
        bool any = false, overlong = false;
        while ((c = fgetc(r->f)) != EOF) {
            any = true;
            if (c == '\n') {
                break;
            }
            if (n < sizeof buf - 1) {
                buf[n++] = (char)c;
            } else {
                overlong = true;
            }
        }
        if (!any) {
            if (r->frames == 0 && r->unrecognised > 0 && !r->eof_reported) {
                r->eof_reported = true;
                lerr(err, r->name, 0, 0,
                     "no %s frame in %u line%s: not a %s log (formats: .log candump -L, .asc Vector ASC, .csv "
                     "python-can CSV; or give the format)",
                     canlog_fmt_name(r->fmt), r->line, r->line == 1 ? "" : "s", canlog_fmt_name(r->fmt));
                return -1;
            }
            return 0;
        }
        r->line++;
        if (overlong) {
            lerr(err, r->name, r->line, sizeof buf - 1, "line longer than %u characters", CANLOG_READ_LINE_MAX);
            return -1;
        }
        if (n > 0 && buf[n - 1] == '\r') { /* CRLF line ends (can-utils reads them too) */
            n--;
        }
        if (memchr(buf, '\0', n)) {
            lerr(err, r->name, r->line, (size_t)((char *)memchr(buf, '\0', n) - buf), "NUL byte in the line");
            return -1;
        }
        int rc;
        if (r->fmt == CANLOG_FMT_ASC) {
            rc = canlog_asc_line(r, buf, n, out, err);
        } else if (r->fmt == CANLOG_FMT_CSV) {
            rc = canlog_csv_line(r, buf, n, out, err);
        } else {
            rc = canlog_parse_line(buf, n, r->name, r->line, out, err);
            size_t k = 0;
            while (k < n && (buf[k] == ' ' || buf[k] == '\t')) {
                k++;
            }
            if (rc == 0 && k < n) {
                rc = 2; /* a non-blank line that is no candump frame */
            }
        }
        if (rc == 1) {
            r->frames++;
            return 1;
        }
        if (rc < 0) {
            return rc;
        }
        r->skipped++;
        r->unrecognised += rc == 2 ? 1u : 0u;
    }
}

unsigned canlog_line(const canlog_reader *r) { return r ? r->line : 0; }
unsigned canlog_skipped(const canlog_reader *r) { return r ? r->skipped : 0; }

void canlog_close(canlog_reader *r)
{
    if (!r) {
        return;
    }
    if (r->close_f) {
        (void)fclose(r->f);
    }
    free(r->name);
    free(r);
}
