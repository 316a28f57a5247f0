/* canlog formats beside candump -L: Vector ASC and python-can CSV (reading
 * and writing), the format names, and the writer (see canlog.h). */
#include "canlog.h"
#include "canlog_internal.h"

#include <linux/can/error.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ---- names ------------------------------------------------------------------ */

canlog_fmt canlog_fmt_parse(const char *name)
{
    if (!name) {
        return CANLOG_FMT_UNKNOWN;
    }
    if (strcasecmp(name, "candump") == 0 || strcasecmp(name, "log") == 0) {
        return CANLOG_FMT_CANDUMP;
    }
    if (strcasecmp(name, "asc") == 0) {
        return CANLOG_FMT_ASC;
    }
    if (strcasecmp(name, "csv") == 0) {
        return CANLOG_FMT_CSV;
    }
    return CANLOG_FMT_UNKNOWN;
}

const char *canlog_fmt_name(canlog_fmt f)
{
    switch (f) {
    case CANLOG_FMT_CANDUMP:
        return "candump -L";
    case CANLOG_FMT_ASC:
        return "Vector ASC";
    case CANLOG_FMT_CSV:
        return "python-can CSV";
    default:
        return "unknown";
    }
}

canlog_fmt canlog_fmt_of_path(const char *path, canlog_error *err)
{
    if (!path) {
        canlog_set_error(err, "(null)", 0, 0, "no file name");
        return CANLOG_FMT_UNKNOWN;
    }
    if (strcmp(path, "-") == 0) {
        return CANLOG_FMT_CANDUMP;
    }
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(slash ? slash : path, '.');
    const char *ext = dot ? dot + 1 : "";
    canlog_fmt f = canlog_fmt_parse(ext);
    if (f != CANLOG_FMT_UNKNOWN) {
        return f;
    }
    const char *hint = "";
    if (strcasecmp(ext, "blf") == 0 || strcasecmp(ext, "trc") == 0) {
        hint = "; BLF and TRC are not read or written here: python-can converts them (python3 -m can.logconvert IN "
               "OUT.asc)";
    }
    canlog_set_error(err, path, 0, 0,
                     "unknown log format '%s%s' (valid: .log candump -L, .asc Vector ASC, .csv python-can CSV; or "
                     "give --format " CANLOG_FMT_NAMES ")%s",
                     dot ? "." : "", dot ? ext : "no extension", hint);
    return CANLOG_FMT_UNKNOWN;
}

/* ---- small parsing helpers ---------------------------------------------------- */

typedef struct tok {
    const char *s;
    size_t n;
    size_t col0; /* offset in the line */
} tok;

/* Split on blanks into at most `max` tokens; returns the count. */
static size_t split(const char *l, size_t n, tok *t, size_t max)
{
    size_t k = 0, i = 0;
    while (i < n && k < max) {
        while (i < n && (l[i] == ' ' || l[i] == '\t')) {
            i++;
        }
        if (i >= n) {
            break;
        }
        t[k].s = l + i;
        t[k].col0 = i;
        while (i < n && l[i] != ' ' && l[i] != '\t') {
            i++;
        }
        t[k].n = (size_t)(l + i - t[k].s);
        k++;
    }
    return k;
}

static bool tok_is(const tok *t, const char *w) { return strlen(w) == t->n && strncasecmp(t->s, w, t->n) == 0; }

/* Unsigned number in base 10 or 16, the whole token; false when not. */
static bool tok_uint(const tok *t, unsigned base, uint64_t max, uint64_t *out)
{
    if (t->n == 0 || t->n > 20) {
        return false;
    }
    uint64_t v = 0;
    for (size_t i = 0; i < t->n; i++) {
        int c = (unsigned char)t->s[i], d;
        if (c >= '0' && c <= '9') {
            d = c - '0';
        } else if (base == 16 && c >= 'a' && c <= 'f') {
            d = c - 'a' + 10;
        } else if (base == 16 && c >= 'A' && c <= 'F') {
            d = c - 'A' + 10;
        } else {
            return false;
        }
        if (v > (max - (uint64_t)d) / base) {
            return false;
        }
        v = v * base + (uint64_t)d;
    }
    *out = v;
    return true;
}

/* "123.456789" (seconds, any number of decimals) -> microseconds, rounded
 * to the nearest (half up). False when not such a number. */
static bool tok_time_us(const char *s, size_t n, uint64_t *us)
{
    size_t i = 0;
    uint64_t sec = 0;
    while (i < n && s[i] >= '0' && s[i] <= '9') {
        if (sec > 1000000000000ull) {
            return false;
        }
        sec = sec * 10u + (uint64_t)(s[i] - '0');
        i++;
    }
    if (i == 0) {
        return false;
    }
    uint64_t frac = 0;
    unsigned nd = 0;
    bool round_up = false;
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && s[i] >= '0' && s[i] <= '9') {
            if (nd < 6u) {
                frac = frac * 10u + (uint64_t)(s[i] - '0');
            } else if (nd == 6u) {
                round_up = s[i] >= '5';
            }
            nd++;
            i++;
        }
    }
    if (i != n) {
        return false;
    }
    for (; nd < 6u; nd++) {
        frac *= 10u;
    }
    *us = sec * 1000000u + frac + (round_up ? 1u : 0u);
    return true;
}

static void set_time(canlog_frame *f, uint64_t us)
{
    f->ts_sec = us / 1000000u;
    f->ts_usec = (uint32_t)(us % 1000000u);
}

/* Days since 1970-01-01 of a civil date (Howard Hinnant's days_from_civil). */
static int64_t days_from_civil(int64_t y, unsigned m, unsigned d)
{
    y -= m <= 2u;
    const int64_t era = (y >= 0 ? y : y - 399) / 400;
    const unsigned yoe = (unsigned)(y - era * 400);
    const unsigned doy = (153u * (m + (m > 2u ? (unsigned)-3 : 9u)) + 2u) / 5u + d - 1u;
    const unsigned doe = yoe * 365u + yoe / 4u - yoe / 100u + doy;
    return era * 146097 + (int64_t)doe - 719468;
}

static const char *const k_months[] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                       "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
static const char *const k_days[] = {"Thu", "Fri", "Sat", "Sun", "Mon", "Tue", "Wed"}; /* 1970-01-01 was a Thursday */

/* "<weekday> <month> <day> <h:m:s[.frac]> [am|pm] <year>" (tokens t[0..n))
 * -> microseconds since the epoch, the date taken as UTC. */
static bool asc_date(const tok *t, size_t n, uint64_t *us)
{
    if (n < 5) {
        return false;
    }
    unsigned mon = 0;
    for (unsigned i = 0; i < 12u; i++) {
        if (t[1].n >= 3 && strncasecmp(t[1].s, k_months[i], 3) == 0) {
            mon = i + 1u;
        }
    }
    uint64_t day, year, h = 0, mi = 0, sec_us = 0;
    char hms[40];
    if (mon == 0 || !tok_uint(&t[2], 10, 31, &day) || t[3].n >= sizeof hms) {
        return false;
    }
    memcpy(hms, t[3].s, t[3].n);
    hms[t[3].n] = '\0';
    char *c1 = strchr(hms, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c1 || !c2) {
        return false;
    }
    tok th = {hms, (size_t)(c1 - hms), 0}, tm = {c1 + 1, (size_t)(c2 - c1 - 1), 0};
    if (!tok_uint(&th, 10, 23, &h) || !tok_uint(&tm, 10, 59, &mi) || !tok_time_us(c2 + 1, strlen(c2 + 1), &sec_us)) {
        return false;
    }
    size_t yi = 4;
    if (tok_is(&t[4], "am") || tok_is(&t[4], "pm")) {
        if (h < 1 || h > 12) {
            return false;
        }
        h = (h % 12u) + (tok_is(&t[4], "pm") ? 12u : 0u);
        yi = 5;
    }
    if (yi >= n || !tok_uint(&t[yi], 10, 9999, &year) || year < 1970) {
        return false;
    }
    int64_t days = days_from_civil((int64_t)year, mon, (unsigned)day);
    *us = ((uint64_t)days * 86400u + h * 3600u + mi * 60u) * 1000000u + sec_us;
    return true;
}

/* ---- Vector ASC ------------------------------------------------------------------ */

/* "<id>[x]": extended when followed by 'x'. */
static bool asc_id(const canlog_reader *r, const tok *t, canid_t *id)
{
    tok v = *t;
    bool ext = v.n > 1 && (v.s[v.n - 1] == 'x' || v.s[v.n - 1] == 'X');
    v.n -= ext ? 1u : 0u;
    uint64_t x;
    if (!tok_uint(&v, r->asc_dec ? 10u : 16u, ext ? CAN_EFF_MASK : CAN_SFF_MASK, &x)) {
        return false;
    }
    *id = (canid_t)x | (ext ? CAN_EFF_FLAG : 0u);
    return true;
}

static bool asc_channel(const tok *t, canlog_frame *f)
{
    uint64_t ch;
    if (!tok_uint(t, 10, 9999, &ch) || ch < 1) {
        return false;
    }
    (void)snprintf(f->ifname, sizeof f->ifname, "can%u", (unsigned)(ch - 1u));
    return true;
}

static int asc_bytes(const canlog_reader *r, const tok *t, size_t nt, size_t first, unsigned len, canlog_frame *f,
                     canlog_error *err)
{
    if (first + len > nt) {
        canlog_set_error(err, r->name, r->line, nt ? t[nt - 1].col0 + t[nt - 1].n : 0,
                         "expected %u data bytes, found %zu", len, nt > first ? nt - first : 0);
        return -1;
    }
    for (unsigned k = 0; k < len; k++) {
        uint64_t b;
        if (!tok_uint(&t[first + k], r->asc_dec ? 10u : 16u, 255, &b) || (!r->asc_dec && t[first + k].n != 2)) {
            canlog_set_error(err, r->name, r->line, t[first + k].col0, "data byte %u: expected %s, found '%.*s'", k,
                             r->asc_dec ? "0..255" : "two hex digits", (int)(t[first + k].n > 20 ? 20 : t[first + k].n),
                             t[first + k].s);
            return -1;
        }
        f->frame.data[k] = (uint8_t)b;
    }
    return 1;
}

static const unsigned k_fd_dlc_len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

int canlog_asc_line(canlog_reader *r, const char *l, size_t n, canlog_frame *out, canlog_error *err)
{
    tok t[80];
    size_t nt = split(l, n, t, sizeof t / sizeof t[0]);
    if (nt == 0) {
        return 0;
    }
    if (tok_is(&t[0], "date")) {
        uint64_t us;
        if (asc_date(t + 1, nt - 1, &us)) {
            r->asc_start_us = us;
        }
        return 0;
    }
    if (tok_is(&t[0], "base")) {
        if (nt >= 2 && !tok_is(&t[1], "hex") && !tok_is(&t[1], "dec")) {
            canlog_set_error(err, r->name, r->line, t[1].col0, "base '%.*s' is not valid (hex or dec)",
                             (int)(t[1].n > 20 ? 20 : t[1].n), t[1].s);
            return -1;
        }
        r->asc_dec = nt >= 2 && tok_is(&t[1], "dec");
        return 0;
    }
    if (tok_is(&t[0], "Begin") && nt >= 2 && tok_is(&t[1], "Triggerblock")) {
        uint64_t us;
        if (nt > 2 && asc_date(t + 2, nt - 2, &us)) {
            r->asc_start_us = us;
        }
        return 0;
    }
    if (tok_is(&t[0], "End") || (t[0].n >= 2 && t[0].s[0] == '/' && t[0].s[1] == '/') || tok_is(&t[0], "no") ||
        tok_is(&t[0], "internal")) {
        return 0;
    }
    uint64_t rel;
    if (!tok_time_us(t[0].s, t[0].n, &rel)) {
        return 2; /* not an ASC line */
    }
    if (nt < 3) {
        return 0; /* an event without a frame */
    }
    memset(out, 0, sizeof *out);
    set_time(out, r->asc_start_us + rel);
    out->sec_width = 10;
    if (tok_is(&t[1], "CANFD")) {
        /* <t> CANFD <ch> Rx|Tx <id>[x] [name] <brs> <esi> <dlc> <len> <bytes> ... */
        if (nt < 9 || !asc_channel(&t[2], out) || !(tok_is(&t[3], "Rx") || tok_is(&t[3], "Tx"))) {
            return 0; /* CANFD event lines other than frames (ErrorFrame, statistics) */
        }
        out->dir = tok_is(&t[3], "Tx") ? 'T' : 'R';
        if (!asc_id(r, &t[4], &out->frame.can_id)) {
            canlog_set_error(err, r->name, r->line, t[4].col0,
                             "expected a CAN ID (hex, 'x' after 29-bit IDs), found '%.*s'",
                             (int)(t[4].n > 20 ? 20 : t[4].n), t[4].s);
            return -1;
        }
        size_t k = 5;
        uint64_t brs, esi, dlc, len;
        if (!(t[k].n == 1 && (t[k].s[0] == '0' || t[k].s[0] == '1'))) {
            k++; /* the symbolic name */
        }
        if (k + 4 > nt || !tok_uint(&t[k], 10, 1, &brs) || !tok_uint(&t[k + 1], 10, 1, &esi) ||
            !tok_uint(&t[k + 2], 16, 15, &dlc) || !tok_uint(&t[k + 3], 10, 64, &len)) {
            canlog_set_error(err, r->name, r->line, k < nt ? t[k].col0 : n,
                             "CAN FD frame: expected <BRS 0|1> <ESI 0|1> <DLC 0..F> <data length 0..64>");
            return -1;
        }
        if (len != k_fd_dlc_len[dlc] && len != 0) {
            canlog_set_error(err, r->name, r->line, t[k + 3].col0,
                             "CAN FD data length %u does not match DLC %X (%u bytes)", (unsigned)len, (unsigned)dlc,
                             k_fd_dlc_len[dlc]);
            return -1;
        }
        out->fd = true;
        out->frame.flags = (uint8_t)((brs ? CANFD_BRS : 0u) | (esi ? CANFD_ESI : 0u));
        out->frame.len = (uint8_t)len;
        return asc_bytes(r, t, nt, k + 4, (unsigned)len, out, err);
    }
    if (!asc_channel(&t[1], out)) {
        return 0; /* "CAN 1 Status", "SV:", "J1939TP", ...: events */
    }
    if (tok_is(&t[2], "ErrorFrame")) { /* as asc2log: CAN_ERR_FLAG | CAN_ERR_BUSERROR, 8 zero bytes */
        out->frame.can_id = CAN_ERR_FLAG | CAN_ERR_BUSERROR;
        out->frame.len = 8;
        return 1;
    }
    if (nt < 5 || !(tok_is(&t[3], "Rx") || tok_is(&t[3], "Tx"))) {
        return 0; /* statistics, status lines of a channel */
    }
    if (!asc_id(r, &t[2], &out->frame.can_id)) {
        canlog_set_error(err, r->name, r->line, t[2].col0,
                         "expected a CAN ID (hex, 'x' after 29-bit IDs), found '%.*s'",
                         (int)(t[2].n > 20 ? 20 : t[2].n), t[2].s);
        return -1;
    }
    out->dir = tok_is(&t[3], "Tx") ? 'T' : 'R';
    uint64_t dlc = 0;
    if (tok_is(&t[4], "r")) {
        out->frame.can_id |= CAN_RTR_FLAG;
        if (nt > 5 && tok_uint(&t[5], 16, 15, &dlc)) {
            out->frame.len = (uint8_t)(dlc > 8 ? 8 : dlc);
        }
        return 1;
    }
    if (!tok_is(&t[4], "d") || nt < 6 || !tok_uint(&t[5], 16, 15, &dlc)) {
        canlog_set_error(err, r->name, r->line, t[4].col0, "expected 'd <DLC 0..F>' (data) or 'r' (remote frame)");
        return -1;
    }
    unsigned len = dlc > 8 ? 8u : (unsigned)dlc;
    out->frame.len = (uint8_t)len;
    out->len8_dlc = dlc > 8 ? (uint8_t)dlc : 0u;
    return asc_bytes(r, t, nt, 6, len, out, err);
}

/* ---- python-can CSV ----------------------------------------------------------------- */

static const char k_b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

static int b64val(int c)
{
    const char *p = c ? strchr(k_b64, c) : NULL;
    return p ? (int)(p - k_b64) : -1;
}

/* Base64 (RFC 4648, '=' padding) -> bytes; -1 when malformed or > cap. */
static int b64_decode(const char *s, size_t n, uint8_t *out, size_t cap)
{
    if (n % 4u != 0) {
        return -1;
    }
    size_t k = 0;
    for (size_t i = 0; i < n; i += 4) {
        int v[4];
        unsigned pad = 0;
        for (int j = 0; j < 4; j++) {
            if (s[i + (size_t)j] == '=' && i + 4 == n && j >= 2) {
                v[j] = 0;
                pad++;
            } else if (pad || (v[j] = b64val((unsigned char)s[i + (size_t)j])) < 0) {
                return -1;
            }
        }
        uint32_t w = (uint32_t)v[0] << 18 | (uint32_t)v[1] << 12 | (uint32_t)v[2] << 6 | (uint32_t)v[3];
        for (unsigned j = 0; j < 3u - pad; j++) {
            if (k >= cap) {
                return -1;
            }
            out[k++] = (uint8_t)(w >> (16 - 8 * j));
        }
    }
    return (int)k;
}

static size_t b64_encode(const uint8_t *d, size_t n, char *out)
{
    size_t k = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t w = (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0u) | (i + 2 < n ? d[i + 2] : 0u);
        out[k++] = k_b64[(w >> 18) & 63u];
        out[k++] = k_b64[(w >> 12) & 63u];
        out[k++] = i + 1 < n ? k_b64[(w >> 6) & 63u] : '=';
        out[k++] = i + 2 < n ? k_b64[w & 63u] : '=';
    }
    out[k] = '\0';
    return k;
}

#define CSV_HEADER "timestamp,arbitration_id,extended,remote,error,dlc,data"

int canlog_csv_line(canlog_reader *r, const char *l, size_t n, canlog_frame *out, canlog_error *err)
{
    if (!r->csv_header) {
        if (n == strlen(CSV_HEADER) && memcmp(l, CSV_HEADER, n) == 0) {
            r->csv_header = true;
            return 0;
        }
        canlog_set_error(err, r->name, r->line, 0, "expected python-can's CSV header '" CSV_HEADER "'");
        return -1;
    }
    if (n == 0) {
        return 0;
    }
    tok f[8];
    size_t nf = 0, s0 = 0;
    for (size_t i = 0; i <= n && nf < 8; i++) {
        if (i == n || l[i] == ',') {
            f[nf].s = l + s0;
            f[nf].n = i - s0;
            f[nf].col0 = s0;
            nf++;
            s0 = i + 1;
        }
    }
    if (nf != 7 || s0 <= n) {
        canlog_set_error(err, r->name, r->line, 0, "expected 7 comma-separated fields (" CSV_HEADER ")");
        return -1;
    }
    memset(out, 0, sizeof *out);
    uint64_t us, id, ext, rtr, efr, dlc;
    if (!tok_time_us(f[0].s, f[0].n, &us)) {
        canlog_set_error(err, r->name, r->line, 0, "timestamp: expected seconds such as 1700000000.25, found '%.*s'",
                         (int)(f[0].n > 30 ? 30 : f[0].n), f[0].s);
        return -1;
    }
    tok idt = f[1];
    if (idt.n > 2 && idt.s[0] == '0' && (idt.s[1] == 'x' || idt.s[1] == 'X')) {
        idt.s += 2;
        idt.n -= 2;
    }
    bool ok = tok_uint(&f[2], 10, 1, &ext) && tok_uint(&f[3], 10, 1, &rtr) && tok_uint(&f[4], 10, 1, &efr) &&
              tok_uint(&idt, 16, ext ? CAN_EFF_MASK : (efr ? CAN_ERR_MASK : CAN_SFF_MASK), &id) &&
              tok_uint(&f[5], 10, 64, &dlc);
    if (!ok) {
        canlog_set_error(err, r->name, r->line, f[1].col0,
                         "expected arbitration_id 0x<hex> (11-bit up to 0x7ff unless extended), extended/remote/error "
                         "0 or 1, dlc 0..64");
        return -1;
    }
    set_time(out, us);
    out->sec_width = 10;
    (void)snprintf(out->ifname, sizeof out->ifname, "can0");
    if (efr) {
        out->frame.can_id = CAN_ERR_FLAG | (canid_t)id;
    } else {
        out->frame.can_id = (canid_t)id | (ext ? CAN_EFF_FLAG : 0u) | (rtr ? CAN_RTR_FLAG : 0u);
    }
    int got = b64_decode(f[6].s, f[6].n, out->frame.data, sizeof out->frame.data);
    if (got < 0 || (!rtr && (uint64_t)got != dlc) || (rtr && got != 0)) {
        canlog_set_error(err, r->name, r->line, f[6].col0, "data: expected base64 of %u bytes (dlc)%s", (unsigned)dlc,
                         rtr ? " or nothing for a remote frame" : "");
        return -1;
    }
    out->frame.len = (uint8_t)(dlc > 8 && (rtr || efr) ? 8 : dlc);
    if (dlc > 8) {
        if (!canlog_fd_len_valid((unsigned)dlc) || rtr || efr) {
            canlog_set_error(err, r->name, r->line, f[5].col0, "dlc %u is not a CAN FD length", (unsigned)dlc);
            return -1;
        }
        out->fd = true;
    }
    return 1;
}

/* ---- writer ---------------------------------------------------------------------- */

#define ASC_MAX_CHANNELS 32u

struct canlog_writer {
    FILE *f;
    bool close_f;
    canlog_fmt fmt;
    char *name;
    bool started;
    uint64_t start_us;
    char channels[ASC_MAX_CHANNELS][CANLOG_IFNAME_MAX + 1];
    unsigned n_channels;
};

canlog_writer *canlog_create(const char *path, canlog_fmt fmt, canlog_error *err)
{
    if (!path) {
        canlog_set_error(err, "(null)", 0, 0, "no file name");
        return NULL;
    }
    if (fmt == CANLOG_FMT_AUTO) {
        fmt = canlog_fmt_of_path(path, err);
        if (fmt == CANLOG_FMT_UNKNOWN) {
            return NULL;
        }
    }
    if (fmt != CANLOG_FMT_CANDUMP && fmt != CANLOG_FMT_ASC && fmt != CANLOG_FMT_CSV) {
        canlog_set_error(err, path, 0, 0, "unknown log format (valid: " CANLOG_FMT_NAMES ")");
        return NULL;
    }
    canlog_writer *w = calloc(1, sizeof *w);
    size_t pl = strlen(path);
    char *name = malloc(pl + 1);
    if (!w || !name) {
        free(w);
        free(name);
        canlog_set_error(err, path, 0, 0, "out of memory");
        return NULL;
    }
    memcpy(name, path, pl + 1);
    w->name = name;
    w->fmt = fmt;
    if (strcmp(path, "-") == 0) {
        w->f = stdout;
    } else {
        w->f = fopen(path, "wb");
        w->close_f = true;
    }
    if (!w->f) {
        canlog_set_error(err, path, 0, 0, "cannot write: %s", strerror(errno));
        free(w->name);
        free(w);
        return NULL;
    }
    if (fmt == CANLOG_FMT_CSV && fputs(CSV_HEADER "\n", w->f) == EOF) {
        canlog_set_error(err, path, 0, 0, "write error");
    }
    return w;
}

/* "Tue Nov 14 22:13:20.100 2023" (UTC) */
static void asc_date_text(uint64_t us, char *buf, size_t cap)
{
    uint64_t s = us / 1000000u;
    int64_t days = (int64_t)(s / 86400u);
    unsigned sod = (unsigned)(s % 86400u);
    /* civil_from_days (Hinnant) */
    int64_t z = days + 719468;
    int64_t era = (z >= 0 ? z : z - 146096) / 146097;
    unsigned doe = (unsigned)(z - era * 146097);
    unsigned yoe = (doe - doe / 1460u + doe / 36524u - doe / 146096u) / 365u;
    int64_t y = (int64_t)yoe + era * 400;
    unsigned doy = doe - (365u * yoe + yoe / 4u - yoe / 100u);
    unsigned mp = (5u * doy + 2u) / 153u;
    unsigned d = doy - (153u * mp + 2u) / 5u + 1u;
    unsigned m = mp < 10u ? mp + 3u : mp - 9u;
    y += m <= 2u;
    (void)snprintf(buf, cap, "%s %s %02u %02u:%02u:%02u.%03u %lld", k_days[days % 7], k_months[m - 1u], d, sod / 3600u,
                   sod / 60u % 60u, sod % 60u, (unsigned)(us % 1000000u / 1000u), (long long)y);
}

static unsigned asc_channel_of(canlog_writer *w, const char *ifname)
{
    for (unsigned i = 0; i < w->n_channels; i++) {
        if (strcmp(w->channels[i], ifname) == 0) {
            return i + 1u;
        }
    }
    if (w->n_channels >= ASC_MAX_CHANNELS) {
        return 0;
    }
    (void)snprintf(w->channels[w->n_channels], sizeof w->channels[0], "%s", ifname);
    return ++w->n_channels;
}

static unsigned fd_dlc(unsigned len)
{
    for (unsigned d = 0; d < 16u; d++) {
        if (k_fd_dlc_len[d] >= len) {
            return d;
        }
    }
    return 15u;
}

int canlog_put(canlog_writer *w, const canlog_frame *f, canlog_error *err)
{
    if (!w || !f) {
        canlog_set_error(err, "(null)", 0, 0, "missing argument");
        return -1;
    }
    uint64_t us = f->ts_sec * 1000000u + f->ts_usec;
    const canid_t id = f->frame.can_id;
    const bool efr = (id & CAN_ERR_FLAG) != 0, rtr = (id & CAN_RTR_FLAG) != 0, ext = (id & CAN_EFF_FLAG) != 0;
    int rc = 0;
    if (w->fmt == CANLOG_FMT_CANDUMP) {
        rc = canlog_write(w->f, f);
        if (rc != 0) {
            canlog_set_error(err, w->name, 0, 0,
                             "frame not writable as candump -L (bad length, ID or interface), or write error");
        }
        return rc;
    }
    if (f->frame.len > (f->fd ? 64u : 8u) || (f->fd && !canlog_fd_len_valid(f->frame.len))) {
        canlog_set_error(err, w->name, 0, 0, "frame length %u is not valid", (unsigned)f->frame.len);
        return -1;
    }
    if (w->fmt == CANLOG_FMT_CSV) {
        if (f->fd && (f->frame.len <= 8u || f->frame.flags != 0)) {
            canlog_set_error(err, w->name, 0, 0,
                             "python-can's CSV has no CAN FD column: an FD frame of %u bytes%s cannot be written (use "
                             ".asc or .log)",
                             (unsigned)f->frame.len, f->frame.flags ? " with BRS/ESI" : "");
            return -1;
        }
        char b64[96];
        (void)b64_encode(f->frame.data, rtr ? 0u : f->frame.len, b64);
        canid_t aid = efr ? (id & CAN_ERR_MASK) : (id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK));
        rc = fprintf(w->f, "%llu.%06u,0x%x,%d,%d,%d,%u,%s\n", (unsigned long long)f->ts_sec, (unsigned)f->ts_usec,
                     (unsigned)aid, ext && !efr, rtr && !efr, efr, (unsigned)f->frame.len, b64) < 0
                 ? -1
                 : 0;
    } else {
        if (!w->started) {
            /* the date line carries milliseconds: times are relative to the first
             * frame's time cut to the millisecond, so the absolute times survive */
            char date[64];
            w->started = true;
            w->start_us = us - us % 1000u;
            asc_date_text(w->start_us, date, sizeof date);
            if (fprintf(w->f,
                        "date %s\nbase hex  timestamps absolute\nno internal events logged\nBegin Triggerblock %s\n",
                        date, date) < 0) {
                rc = -1;
            }
        }
        if (us < w->start_us) {
            canlog_set_error(err, w->name, 0, 0,
                             "frame at %llu.%06u s is before the first frame: ASC times are relative to it",
                             (unsigned long long)f->ts_sec, (unsigned)f->ts_usec);
            return -1;
        }
        uint64_t rel = us - w->start_us;
        unsigned ch = asc_channel_of(w, f->ifname);
        if (ch == 0) {
            canlog_set_error(err, w->name, 0, 0, "more than %u interfaces", ASC_MAX_CHANNELS);
            return -1;
        }
        char idt[16];
        (void)snprintf(idt, sizeof idt, ext ? "%Xx" : "%X", (unsigned)(id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK)));
        const char *dir = f->dir == 'T' ? "Tx" : "Rx";
        char data[64 * 3 + 1];
        size_t k = 0;
        for (unsigned i = 0; i < f->frame.len && !rtr; i++) {
            k += (size_t)snprintf(data + k, sizeof data - k, "%s%02X", i ? " " : "", f->frame.data[i]);
        }
        data[k] = '\0';
        int pr;
        if (efr) {
            pr = fprintf(w->f, "%4llu.%06u %u  ErrorFrame\n", (unsigned long long)(rel / 1000000u),
                         (unsigned)(rel % 1000000u), ch);
        } else if (f->fd) {
            /* python-can's / log2asc's CAN FD line: flags bit 12 = FD, 13 = BRS, 14 = ESI */
            unsigned flags = (1u << 12) | ((f->frame.flags & CANFD_BRS) ? 1u << 13 : 0u) |
                             ((f->frame.flags & CANFD_ESI) ? 1u << 14 : 0u);
            pr = fprintf(w->f, "%4llu.%06u CANFD %3u %-4s %8s %32s %d %d %x %2u %s %8d %4d %8X %8d %8d %8d %8d %8d\n",
                         (unsigned long long)(rel / 1000000u), (unsigned)(rel % 1000000u), ch, dir, idt, "",
                         (f->frame.flags & CANFD_BRS) != 0, (f->frame.flags & CANFD_ESI) != 0, fd_dlc(f->frame.len),
                         (unsigned)f->frame.len, data, 0, 0, flags, 0, 0, 0, 0, 0);
        } else if (rtr) {
            pr = fprintf(w->f, "%4llu.%06u %u  %-15s %-4s r %x\n", (unsigned long long)(rel / 1000000u),
                         (unsigned)(rel % 1000000u), ch, idt, dir, (unsigned)f->frame.len);
        } else {
            /* a classic DLC 9..15 is written as 8 (as log2asc does: asc2log skips "d c"
             * lines and python-can reads them as 24 bytes) */
            pr = fprintf(w->f, "%4llu.%06u %u  %-15s %-4s d %x%s%s\n", (unsigned long long)(rel / 1000000u),
                         (unsigned)(rel % 1000000u), ch, idt, dir, (unsigned)f->frame.len, k ? " " : "", data);
        }
        rc = pr < 0 || rc < 0 ? -1 : 0;
    }
    if (rc != 0) {
        canlog_set_error(err, w->name, 0, 0, "write error: %s", strerror(errno));
    }
    return rc;
}

int canlog_finish(canlog_writer *w, canlog_error *err)
{
    if (!w) {
        return 0;
    }
    int rc = 0;
    if (w->fmt == CANLOG_FMT_ASC) {
        if (!w->started) { /* no frames: a valid empty ASC */
            rc = fprintf(w->f, "date %s\nbase hex  timestamps absolute\nno internal events logged\n",
                         "Thu Jan 01 00:00:00.000 1970") < 0;
        }
        rc |= fputs("End TriggerBlock\n", w->f) == EOF;
    }
    rc |= fflush(w->f) != 0;
    if (w->close_f) {
        rc |= fclose(w->f) != 0;
    }
    if (rc) {
        canlog_set_error(err, w->name, 0, 0, "write error");
    }
    free(w->name);
    free(w);
    return rc ? -1 : 0;
}
