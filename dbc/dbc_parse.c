/* DBC parser: a hand-written cursor over the text; every error names
 * file:line:column and what was expected. See dbc.h for the grammar subset. */
#include "dbc.h"
#include "dbc_internal.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The file ID of the pseudo-message that holds signals of no frame. */
#define VECTOR_INDEPENDENT_ID 0xC0000000u

typedef struct parser {
    const char *src;  /* text */
    size_t len;
    size_t pos;
    unsigned line, col;
    const char *name; /* source name for messages */
    dbc_db *db;
    dbc_error *err;
    dbc_error errbuf; /* the statement error (becomes a warning unless strict) */
    bool failed;
    bool fatal;           /* out of memory: no recovery */
    bool strict;          /* DBC_PARSE_STRICT */
    dbc_message *cur_msg; /* last BO_, for SG_ lines */
    int skip_sigs;        /* the last BO_ was dropped: drop its SG_ lines too
                             (1: count them in a warning, 2: silently, the pseudo-message) */
    size_t n_sigs_dropped;
    /* message lookup by (extended, wire ID) while parsing: open addressing,
     * key = id | extended << 31, value = index of the LAST message with it;
     * same_prev[i] = the previous message with message i's ID (SIZE_MAX: none). */
    uint32_t *h_key;
    size_t *h_val;
    size_t h_cap, h_n;
    size_t *same_prev;
    size_t same_cap;
} parser;

/* ---- small helpers ---------------------------------------------------------- */

static char *xstrndup(const char *s, size_t n)
{
    char *d = malloc(n + 1);
    if (!d) {
        return NULL;
    }
    memcpy(d, s, n);
    d[n] = '\0';
    return d;
}

static char *xstrdup(const char *s) { return xstrndup(s, strlen(s)); }

/* Grow *arr (element size `sz`) so that it can hold n+1 elements; zeroes the
 * new one. The capacity is implicit: the next power of two >= n, so the array
 * is reallocated only when n is 0 or a power of two (amortised O(1) per
 * element; a +1 realloc each time made parsing quadratic in the file size). */
static bool grow(void **arr, size_t *n, size_t sz)
{
    size_t k = *n;
    if (k == 0 || (k & (k - 1u)) == 0) {
        size_t cap = k == 0 ? 1u : 2u * k;
        if (cap > SIZE_MAX / sz) {
            return false;
        }
        void *p = realloc(*arr, cap * sz);
        if (!p) {
            return false;
        }
        *arr = p;
    }
    memset((char *)*arr + k * sz, 0, sz);
    (*n)++;
    return true;
}

char *dbc_slurp(FILE *f, size_t max_bytes, size_t *len, const char **why, char *why_buf, size_t why_len)
{
    size_t cap = 65536, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (buf && n == cap) {
            if (cap >= max_bytes) {
                free(buf);
                (void)fclose(f);
                (void)snprintf(why_buf, why_len, "file is larger than %zu bytes", max_bytes);
                *why = why_buf;
                return NULL;
            }
            char *t = realloc(buf, cap * 2);
            if (!t) {
                free(buf);
            }
            buf = t;
            cap *= 2;
        }
        if (!buf) {
            break;
        }
        size_t r = fread(&buf[n], 1, cap - n, f);
        n += r;
        if (r == 0) {
            break;
        }
    }
    bool rerr = ferror(f) != 0;
    (void)fclose(f);
    if (!buf || rerr) {
        free(buf);
        *why = rerr ? "read error" : "out of memory";
        return NULL;
    }
    *len = n;
    return buf;
}

void dbc_error_vset(dbc_error *err, const char *name, unsigned line, unsigned col, const char *fmt, va_list ap)
{
    if (!err) {
        return;
    }
    char msg[400];
    /* NOLINTNEXTLINE(clang-analyzer-valist.Uninitialized): false positive, the caller started ap */
    (void)vsnprintf(msg, sizeof msg, fmt, ap);
    err->line = line;
    err->column = col;
    if (line == 0) { /* not tied to a place in the text (cannot open, out of memory) */
        (void)snprintf(err->text, sizeof err->text, "%s: %s", name, msg);
    } else {
        (void)snprintf(err->text, sizeof err->text, "%s:%u:%u: %s", name, line, col, msg);
    }
}

static void fail_at(parser *p, unsigned line, unsigned col, const char *fmt, ...)
{
    if (p->failed) {
        return;
    }
    p->failed = true;
    va_list ap;
    va_start(ap, fmt);
    dbc_error_vset(&p->errbuf, p->name, line, col, fmt, ap);
    va_end(ap);
}

#define FAIL(p, ...) fail_at((p), (p)->line, (p)->col, __VA_ARGS__)

static void oom(parser *p)
{
    FAIL(p, "out of memory");
    p->fatal = true;
}

/* Store a complete "file:line:col: text" warning. */
static void add_warning(parser *p, const char *full)
{
    dbc_db *db = p->db;
    db->n_warnings_total++;
    if (db->n_warnings >= DBC_MAX_WARNINGS) {
        return;
    }
    char *w = xstrdup(full);
    if (!w || !grow((void **)&db->warnings, &db->n_warnings, sizeof(char *))) {
        free(w);
        oom(p);
        return;
    }
    db->warnings[db->n_warnings - 1] = w;
}

static void warn(parser *p, unsigned line, unsigned col, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    /* NOLINTNEXTLINE(clang-analyzer-valist.Uninitialized): false positive, ap is started just above */
    (void)vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (p->strict) { /* --strict: the warning is the error */
        fail_at(p, line, col, "%s", msg);
        return;
    }
    char full[512];
    if (line == 0) { /* about the whole file */
        (void)snprintf(full, sizeof full, "%s: %s", p->name, msg);
    } else {
        (void)snprintf(full, sizeof full, "%s:%u:%u: %s", p->name, line, col, msg);
    }
    add_warning(p, full);
}

static int peekc(const parser *p) { return p->pos < p->len ? (unsigned char)p->src[p->pos] : -1; }

static void advance(parser *p)
{
    if (p->pos >= p->len) {
        return;
    }
    if (p->src[p->pos] == '\n') {
        p->line++;
        p->col = 1;
    } else {
        p->col++;
    }
    p->pos++;
}

/* Skip blanks; newlines too when `lines` is true. */
static void skip_ws(parser *p, bool lines)
{
    for (;;) {
        int c = peekc(p);
        if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v' || (lines && c == '\n')) {
            advance(p);
        } else if (c == '/' && p->pos + 1 < p->len && p->src[p->pos + 1] == '/' && lines) {
            /* "//" comment lines appear in some hand-written files */
            while (peekc(p) != -1 && peekc(p) != '\n') {
                advance(p);
            }
        } else {
            return;
        }
    }
}

static bool at_eol(parser *p)
{
    skip_ws(p, false);
    int c = peekc(p);
    return c == -1 || c == '\n';
}

static bool is_ident_start(int c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
static bool is_digit(int c) { return c >= '0' && c <= '9'; }
static bool is_ident_char(int c) { return is_ident_start(c) || is_digit(c); }

/* Describe the next character for "found ..." parts of messages. */
static const char *found(const parser *p, char *buf, size_t n)
{
    int c = peekc(p);
    if (c == -1) {
        return "end of file";
    }
    if (c == '\n') {
        return "end of line";
    }
    if (c >= 0x20 && c < 0x7f) {
        (void)snprintf(buf, n, "'%c'", c);
    } else {
        (void)snprintf(buf, n, "byte 0x%02X", (unsigned)c);
    }
    return buf;
}

/* True when the text at the cursor is a name that starts with a digit
 * ("2ndGear"): digits followed by a letter or '_'. Not valid DBC, but real
 * files have them and canmatrix loads them. */
static bool at_digit_name(const parser *p)
{
    size_t e = p->pos;
    while (e < p->len && is_digit((unsigned char)p->src[e])) {
        e++;
    }
    return e > p->pos && e < p->len && is_ident_start((unsigned char)p->src[e]);
}

/* Identifier: [A-Za-z_][A-Za-z0-9_]* (or a name starting with digits, see
 * at_digit_name). Returns a view (pointer into src + length). */
static bool ident(parser *p, const char **s, size_t *n, const char *what)
{
    skip_ws(p, false);
    char fb[16];
    if (!is_ident_start(peekc(p)) && !at_digit_name(p)) {
        FAIL(p, "expected %s (a name: letter or '_', then letters, digits, '_'), found %s", what, found(p, fb, sizeof fb));
        return false;
    }
    size_t start = p->pos;
    while (is_ident_char(peekc(p))) {
        advance(p);
    }
    *s = p->src + start;
    *n = p->pos - start;
    if (*n > DBC_MAX_NAME_LEN) {
        fail_at(p, p->line, p->col - (unsigned)*n, "%s is %zu characters long; at most %u are accepted", what, *n,
                DBC_MAX_NAME_LEN);
        return false;
    }
    return true;
}

/* The name of something being defined (message, signal, node): warns when
 * it starts with a digit. */
static bool def_ident(parser *p, const char **s, size_t *n, const char *what)
{
    skip_ws(p, false);
    unsigned l = p->line, c = p->col;
    if (!ident(p, s, n, what)) {
        return false;
    }
    if (is_digit((unsigned char)(*s)[0])) {
        warn(p, l, c, "%s '%.*s' starts with a digit (not valid DBC); kept as written", what, (int)(*n > 64 ? 64 : *n),
             *s);
    }
    return !p->failed;
}

static char *name_dup(parser *p, const char *what, bool def)
{
    const char *s;
    size_t n;
    if (!(def ? def_ident(p, &s, &n, what) : ident(p, &s, &n, what))) {
        return NULL;
    }
    char *d = xstrndup(s, n);
    if (!d) {
        oom(p);
    }
    return d;
}

static bool keyword_is(const char *s, size_t n, const char *kw) { return strlen(kw) == n && memcmp(s, kw, n) == 0; }

static bool expect_char(parser *p, char c, const char *context)
{
    skip_ws(p, false);
    if (peekc(p) != (unsigned char)c) {
        char fb[16];
        FAIL(p, "expected '%c' %s, found %s", c, context, found(p, fb, sizeof fb));
        return false;
    }
    advance(p);
    return true;
}

static bool accept_char(parser *p, char c)
{
    skip_ws(p, false);
    if (peekc(p) == (unsigned char)c) {
        advance(p);
        return true;
    }
    return false;
}

/* Copy a number token ([-+0-9.eE]) into buf. */
static bool number_token(parser *p, char *buf, size_t n, const char *what)
{
    skip_ws(p, false);
    size_t start = p->pos, k = 0;
    while (p->pos < p->len) {
        int c = peekc(p);
        bool ok = (c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == 'x' || c == 'X' ||
                  (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F') ||
                  ((c == '-' || c == '+') && (k == 0 || buf[k - 1] == 'e' || buf[k - 1] == 'E'));
        if (!ok) {
            break;
        }
        if (k + 1 >= n) {
            FAIL(p, "%s: number longer than %zu characters", what, n - 1);
            return false;
        }
        buf[k++] = (char)c;
        advance(p);
    }
    buf[k] = '\0';
    if (k == 0) {
        char fb[16];
        FAIL(p, "expected %s (a number), found %s", what, found(p, fb, sizeof fb));
        return false;
    }
    (void)start;
    return true;
}

/* A decimal number.  Beyond the double range it is an error, unless
 * `limit`: a signal's minimum or maximum, where it means "no limit" (real
 * files carry e.g. 4.4E+481 for wide fields): +-inf and a warning. */
static bool parse_number(parser *p, double *out, const char *what, bool limit)
{
    unsigned l = (skip_ws(p, false), p->line), c = p->col;
    char buf[80];
    if (!number_token(p, buf, sizeof buf, what)) {
        return false;
    }
    char *end;
    errno = 0;
    double v = strtod(buf, &end);
    if (*end != '\0' || end == buf || isnan(v)) {
        fail_at(p, l, c, "expected %s (a decimal number such as 0.25 or -1e3), found '%s'", what, buf);
        return false;
    }
    if (!isfinite(v) || (errno == ERANGE && fabs(v) > 1.0)) {
        if (!limit) {
            fail_at(p, l, c, "%s '%s' is out of the range of a double", what, buf);
            return false;
        }
        v = v > 0 ? INFINITY : -INFINITY;
        warn(p, l, c, "%s '%s' is out of the range of a double; taken as %s", what, buf, v > 0 ? "+inf" : "-inf");
    }
    *out = v;
    return true;
}

static bool parse_double(parser *p, double *out, const char *what) { return parse_number(p, out, what, false); }
static bool parse_limit(parser *p, double *out, const char *what) { return parse_number(p, out, what, true); }

/* Unsigned decimal integer <= max. */
static bool parse_uint(parser *p, uint64_t *out, uint64_t max, const char *what)
{
    skip_ws(p, false);
    unsigned l = p->line, c = p->col;
    char fb[16];
    int ch = peekc(p);
    if (ch < '0' || ch > '9') {
        FAIL(p, "expected %s (an unsigned integer), found %s", what, found(p, fb, sizeof fb));
        return false;
    }
    uint64_t v = 0;
    bool over = false;
    while ((ch = peekc(p)) >= '0' && ch <= '9') {
        unsigned d = (unsigned)(ch - '0');
        if (v > (UINT64_MAX - d) / 10u) {
            over = true;
        } else {
            v = v * 10u + d;
        }
        advance(p);
    }
    if (over || v > max) {
        fail_at(p, l, c, "%s is too large (at most %llu)", what, (unsigned long long)max);
        return false;
    }
    *out = v;
    return true;
}

/* Signed decimal integer (VAL_ entries). */
static bool parse_int(parser *p, int64_t *out, const char *what)
{
    skip_ws(p, false);
    bool neg = false;
    if (peekc(p) == '-') {
        neg = true;
        advance(p);
    }
    uint64_t u;
    if (!parse_uint(p, &u, neg ? (uint64_t)INT64_MAX + 1u : UINT64_MAX, what)) {
        return false;
    }
    /* values above INT64_MAX (unsigned 64-bit VAL_) are kept as their bit pattern */
    *out = neg ? (int64_t)(0u - u) : (int64_t)u;
    return true;
}

/* Quoted string with \" and \\ escapes; may span lines. */
static char *parse_string(parser *p, const char *what)
{
    skip_ws(p, true);
    unsigned l = p->line, c = p->col;
    char fb[16];
    if (peekc(p) != '"') {
        FAIL(p, "expected %s (a \"quoted string\"), found %s", what, found(p, fb, sizeof fb));
        return NULL;
    }
    advance(p);
    size_t cap = 64, n = 0;
    char *s = malloc(cap);
    if (!s) {
        oom(p);
        return NULL;
    }
    for (;;) {
        int ch = peekc(p);
        if (ch == -1) {
            free(s);
            fail_at(p, l, c, "%s: string opened here is not closed (missing '\"')", what);
            return NULL;
        }
        advance(p);
        if (ch == '"') {
            break;
        }
        if (ch == '\\' && (peekc(p) == '"' || peekc(p) == '\\')) {
            ch = peekc(p);
            advance(p);
        }
        if (n + 2 > cap) {
            if (cap >= DBC_MAX_STRING_LEN) {
                free(s);
                fail_at(p, l, c, "%s: string longer than %u bytes", what, DBC_MAX_STRING_LEN);
                return NULL;
            }
            cap *= 2;
            char *t = realloc(s, cap);
            if (!t) {
                free(s);
                oom(p);
                return NULL;
            }
            s = t;
        }
        s[n++] = (char)ch;
    }
    s[n] = '\0';
    return s;
}

/* Skip up to and including the next ';' (outside strings), or stop before a
 * line that starts with a known keyword, whichever comes first. */
static bool known_keyword(const char *s, size_t n);

static void skip_statement(parser *p)
{
    bool line_start = false;
    while (p->pos < p->len) {
        int c = peekc(p);
        if (c == ';') {
            advance(p);
            return;
        }
        if (c == '"') {
            size_t save = p->pos;
            unsigned sl = p->line, sc = p->col;
            char *s = parse_string(p, "string");
            if (!s) { /* unterminated string in skipped text: stop at the line end */
                p->failed = false;
                p->pos = save;
                p->line = sl;
                p->col = sc;
                advance(p);
                continue;
            }
            free(s);
            continue;
        }
        if (c == '\n') {
            advance(p);
            line_start = true;
            continue;
        }
        if (line_start && (c == ' ' || c == '\t' || c == '\r')) {
            advance(p);
            continue;
        }
        if (line_start && is_ident_start(c)) {
            size_t e = p->pos;
            while (e < p->len && is_ident_char((unsigned char)p->src[e])) {
                e++;
            }
            if (known_keyword(p->src + p->pos, e - p->pos)) {
                return;
            }
        }
        line_start = false;
        advance(p);
    }
}

static void skip_line(parser *p)
{
    while (peekc(p) != -1 && peekc(p) != '\n') {
        advance(p);
    }
}

/* ---- database helpers --------------------------------------------------------- */

/* The (extended, wire ID) a file ID stands for: bit 31 marks 29-bit IDs;
 * an ID above 0x7FF without it is read as 29-bit (a warning at its BO_). */
static uint32_t id_key(uint64_t file_id)
{
    uint32_t wire = (uint32_t)(file_id & 0x1FFFFFFFu);
    bool ext = (file_id & 0x80000000u) != 0 || wire > 0x7FFu;
    return wire | (ext ? 0x80000000u : 0u);
}

static size_t h_slot(const parser *p, uint32_t key)
{
    size_t i = (size_t)((key * 2654435761u) & (p->h_cap - 1u)); /* Knuth's multiplicative hash */
    while (p->h_val[i] != SIZE_MAX && p->h_key[i] != key) {
        i = (i + 1u) & (p->h_cap - 1u);
    }
    return i;
}

/* Index of the last message with this key, SIZE_MAX if none. O(1) expected. */
static size_t h_find(const parser *p, uint32_t key) { return p->h_cap ? p->h_val[h_slot(p, key)] : SIZE_MAX; }

static bool h_put(parser *p, uint32_t key, size_t idx)
{
    if (2u * (p->h_n + 1u) > p->h_cap) { /* keep the load factor <= 1/2 */
        size_t ncap = p->h_cap ? 2u * p->h_cap : 64u;
        uint32_t *ok = p->h_key;
        size_t *ov = p->h_val, ocap = p->h_cap;
        p->h_key = malloc(ncap * sizeof *p->h_key);
        p->h_val = malloc(ncap * sizeof *p->h_val);
        if (!p->h_key || !p->h_val) {
            free(p->h_key);
            free(p->h_val);
            p->h_key = ok;
            p->h_val = ov;
            return false;
        }
        p->h_cap = ncap;
        for (size_t i = 0; i < ncap; i++) {
            p->h_val[i] = SIZE_MAX;
        }
        for (size_t i = 0; i < ocap; i++) {
            if (ov[i] != SIZE_MAX) {
                size_t sl = h_slot(p, ok[i]);
                p->h_key[sl] = ok[i];
                p->h_val[sl] = ov[i];
            }
        }
        free(ok);
        free(ov);
    }
    size_t sl = h_slot(p, key);
    if (p->h_val[sl] == SIZE_MAX) {
        p->h_n++;
    }
    p->h_key[sl] = key;
    p->h_val[sl] = idx;
    return true;
}

static dbc_message *msg_by_file_id(parser *p, uint64_t file_id)
{
    size_t i = h_find(p, id_key(file_id));
    return i == SIZE_MAX ? NULL : &p->db->messages[i];
}

static dbc_signal *sig_in(dbc_message *m, const char *s, size_t n)
{
    for (size_t i = 0; i < m->n_signals; i++) {
        if (keyword_is(s, n, m->signals[i].name)) {
            return &m->signals[i];
        }
    }
    return NULL;
}

/* Reads "<id> <signal>" and resolves both; warns (and returns false with
 * p->failed unset) when either is unknown. */
static bool msg_sig_ref(parser *p, dbc_message **m, dbc_signal **sg, bool need_sig, const char *stmt)
{
    skip_ws(p, false);
    unsigned l = p->line, c = p->col;
    uint64_t id;
    if (!parse_uint(p, &id, UINT32_MAX, "message ID")) {
        return false;
    }
    *m = msg_by_file_id(p, id);
    const char *s = NULL;
    size_t n = 0;
    if (need_sig && !ident(p, &s, &n, "signal name")) {
        return false;
    }
    if (id == VECTOR_INDEPENDENT_ID) { /* the dropped pseudo-message: nothing to attach to */
        return false;
    }
    if (!*m) {
        warn(p, l, c, "%s refers to message ID %llu, which no BO_ defines; skipped", stmt, (unsigned long long)id);
        return false;
    }
    if (need_sig) {
        *sg = sig_in(*m, s, n);
        /* several messages with this ID: the last one that has the signal */
        for (size_t i = p->same_prev[*m - p->db->messages]; !*sg && i != SIZE_MAX; i = p->same_prev[i]) {
            if ((*sg = sig_in(&p->db->messages[i], s, n)) != NULL) {
                *m = &p->db->messages[i];
            }
        }
        if (!*sg) {
            warn(p, l, c, "%s refers to signal '%.*s', which message '%s' does not have; skipped", stmt, (int)n, s,
                 (*m)->name);
            return false;
        }
    }
    return true;
}

/* ---- statements ------------------------------------------------------------------- */

static void parse_version(parser *p)
{
    char *v = parse_string(p, "VERSION text");
    if (v) {
        free(p->db->version);
        p->db->version = v;
    }
}

/* True when the next word (after blanks and newlines) is a statement keyword. */
static bool next_is_keyword(parser *p)
{
    size_t e = p->pos;
    while (e < p->len && is_ident_char((unsigned char)p->src[e])) {
        e++;
    }
    return known_keyword(p->src + p->pos, e - p->pos);
}

static void parse_bu(parser *p)
{
    if (!expect_char(p, ':', "after BU_")) {
        return;
    }
    /* the node list may continue over several lines: it ends at the next
     * statement keyword or at anything that is not a name */
    for (;;) {
        skip_ws(p, true);
        if (!(is_ident_start(peekc(p)) || at_digit_name(p)) || next_is_keyword(p)) {
            break;
        }
        char *name = name_dup(p, "node name", true);
        if (!name) {
            return;
        }
        if (!grow((void **)&p->db->nodes, &p->db->n_nodes, sizeof(dbc_node))) {
            free(name);
            oom(p);
            return;
        }
        p->db->nodes[p->db->n_nodes - 1].name = name;
        (void)accept_char(p, ',');
    }
}

static void parse_bo(parser *p)
{
    unsigned l = p->line;
    uint64_t id, dlc;
    skip_ws(p, false);
    unsigned idl = p->line, idc = p->col;
    if (!parse_uint(p, &id, UINT32_MAX, "message ID")) {
        return;
    }
    bool ext = (id & 0x80000000u) != 0;
    uint64_t wire = id & 0x7FFFFFFFu;
    if (id == VECTOR_INDEPENDENT_ID) {
        /* VECTOR__INDEPENDENT_SIG_MSG: signals that are in no frame; not a
         * frame itself. Dropped with its SG_ lines, as canmatrix does. */
        p->cur_msg = NULL;
        p->skip_sigs = 2;
        skip_line(p);
        return;
    }
    if (wire > 0x1FFFFFFFu) {
        fail_at(p, idl, idc,
                "message ID %llu is not valid: 11-bit IDs are 0..2047, 29-bit IDs are written with bit 31 set "
                "(0x80000000 + 0..0x1FFFFFFF)",
                (unsigned long long)id);
        return;
    }
    if (!ext && wire > 0x7FFu) {
        warn(p, idl, idc,
             "message ID %llu (0x%llX) is above 0x7FF without bit 31 set: read as the 29-bit ID 0x%08llX "
             "(written as %llu it would be valid)",
             (unsigned long long)id, (unsigned long long)id, (unsigned long long)wire,
             (unsigned long long)(wire | 0x80000000u));
        ext = true;
    }
    char *name = name_dup(p, "message name", true);
    if (!name) {
        return;
    }
    if (!expect_char(p, ':', "after the message name") || !parse_uint(p, &dlc, DBC_MAX_FRAME_BYTES, "message length (bytes)")) {
        free(name);
        return;
    }
    char *tx = NULL;
    if (!at_eol(p)) {
        tx = name_dup(p, "transmitter node", false);
        if (!tx) {
            free(name);
            return;
        }
    }
    uint32_t key = (uint32_t)wire | (ext ? 0x80000000u : 0u);
    size_t prev = h_find(p, key);
    if (prev != SIZE_MAX) {
        const dbc_message *o = &p->db->messages[prev];
        warn(p, idl, idc,
             "message '%s' has the same ID as message '%s' (line %u); both are kept: decoding uses the first, "
             "CM_/BA_/VAL_ by ID go to the last that has the signal",
             name, o->name, o->line);
        if (p->failed) {
            free(name);
            free(tx);
            return;
        }
    }
    size_t idx = p->db->n_messages;
    if (idx + 1u > p->same_cap) {
        size_t nc = p->same_cap ? 2u * p->same_cap : 64u;
        size_t *t = realloc(p->same_prev, nc * sizeof *t);
        if (!t) {
            free(name);
            free(tx);
            oom(p);
            return;
        }
        p->same_prev = t;
        p->same_cap = nc;
    }
    if (!h_put(p, key, idx) || !grow((void **)&p->db->messages, &p->db->n_messages, sizeof(dbc_message))) {
        free(name);
        free(tx);
        oom(p);
        return;
    }
    p->same_prev[idx] = prev;
    dbc_message *m = &p->db->messages[p->db->n_messages - 1];
    m->name = name;
    m->id = (uint32_t)wire;
    m->extended = ext;
    m->dlc_bytes = (unsigned)dlc;
    m->transmitter = tx ? tx : xstrdup("");
    m->mux_index = -1;
    m->send_type = "";
    m->line = l;
    p->cur_msg = m;
    p->skip_sigs = 0;
    if (!m->transmitter) {
        oom(p);
    }
}

/* Highest byte index touched + 1, or 0 if the layout leaves 64 bytes. */
static unsigned layout_bytes(unsigned start, unsigned len, dbc_byte_order bo)
{
    const unsigned limit = DBC_MAX_FRAME_BYTES * 8u;
    if (bo == DBC_INTEL) {
        unsigned last = start + len - 1u;
        return last < limit ? last / 8u + 1u : 0u;
    }
    unsigned pos = start, maxpos = start;
    for (unsigned i = 1; i < len; i++) {
        pos = (pos % 8u == 0u) ? pos + 15u : pos - 1u;
        if (pos >= limit) {
            return 0;
        }
        if (pos > maxpos) {
            maxpos = pos;
        }
    }
    return start < limit ? maxpos / 8u + 1u : 0u;
}

static void parse_sg(parser *p)
{
    unsigned l = p->line;
    if (!p->cur_msg) {
        if (p->skip_sigs) { /* of a dropped message (its warning said so) */
            p->n_sigs_dropped += p->skip_sigs == 1 ? 1u : 0u;
            skip_line(p);
            return;
        }
        FAIL(p, "SG_ outside a message: a signal line must follow a BO_ line");
        return;
    }
    dbc_message *m = p->cur_msg;
    skip_ws(p, false);
    unsigned nl = p->line, nc = p->col;
    const char *ns;
    size_t nn;
    if (!def_ident(p, &ns, &nn, "signal name")) {
        return;
    }
    if (sig_in(m, ns, nn)) { /* real files do this (names cut to 32 characters) */
        warn(p, nl, nc, "message '%s' already has a signal '%.*s'; this second definition is skipped", m->name,
             (int)(nn > 64 ? 64 : nn), ns);
        skip_line(p);
        return;
    }
    dbc_mux_role role = DBC_MUX_NONE;
    uint64_t muxv = 0;
    bool is_switch = false;
    skip_ws(p, false);
    if (peekc(p) == 'M') {
        advance(p);
        role = DBC_MUX_SWITCH;
        is_switch = true;
    } else if (peekc(p) == 'm') {
        advance(p);
        if (!parse_uint(p, &muxv, UINT64_MAX, "multiplexor value after 'm'")) {
            return;
        }
        role = DBC_MUX_MULTIPLEXED;
        if (peekc(p) == 'M') { /* extended multiplexing: multiplexed and itself a switch */
            advance(p);
            is_switch = true;
        }
    }
    uint64_t start, len, bo;
    double factor, offset, mn, mx;
    if (!expect_char(p, ':', "after the signal name (or after M / m<N>)") ||
        !parse_uint(p, &start, 1000000, "start bit") || !expect_char(p, '|', "between start bit and length") ||
        !parse_uint(p, &len, 1000000, "length") || !expect_char(p, '@', "between length and byte order")) {
        return;
    }
    if (!parse_uint(p, &bo, 1, "byte order (0 = Motorola, 1 = Intel)")) {
        return;
    }
    skip_ws(p, false);
    int sc = peekc(p);
    if (sc != '+' && sc != '-') {
        char fb[16];
        FAIL(p, "expected '+' (unsigned) or '-' (signed) after the byte order, found %s", found(p, fb, sizeof fb));
        return;
    }
    advance(p);
    if (!expect_char(p, '(', "before factor") || !parse_double(p, &factor, "factor") ||
        !expect_char(p, ',', "between factor and offset") || !parse_double(p, &offset, "offset") ||
        !expect_char(p, ')', "after offset") || !expect_char(p, '[', "before minimum") ||
        !parse_limit(p, &mn, "minimum") || !expect_char(p, '|', "between minimum and maximum") ||
        !parse_limit(p, &mx, "maximum") || !expect_char(p, ']', "after maximum")) {
        return;
    }
    char *unit = parse_string(p, "unit");
    if (!unit) {
        return;
    }
    /* Signals the codec cannot represent are skipped with a warning, so that a
     * real-world file with e.g. a 1600-bit text field still loads. */
    unsigned need = 0;
    char why[160] = "";
    if (len < 1 || len > DBC_MAX_SIGNAL_BITS) {
        (void)snprintf(why, sizeof why, "length %llu is not supported (1..64 bits)", (unsigned long long)len);
    } else if (factor == 0.0) {
        (void)snprintf(why, sizeof why, "factor 0 cannot be inverted for encoding (any non-zero factor is valid)");
    } else if ((need = layout_bytes((unsigned)start, (unsigned)len, bo ? DBC_INTEL : DBC_MOTOROLA)) == 0) {
        (void)snprintf(why, sizeof why, "start bit %llu with length %llu (%s) runs past byte 63 of a frame",
                       (unsigned long long)start, (unsigned long long)len, bo ? "Intel" : "Motorola");
    }
    if (why[0]) {
        warn(p, nl, nc, "signal '%.*s' of message '%s': %s; signal skipped", (int)(nn > 64 ? 64 : nn), ns, m->name, why);
        free(unit);
        skip_line(p);
        return;
    }
    if (!grow((void **)&m->signals, &m->n_signals, sizeof(dbc_signal))) {
        free(unit);
        oom(p);
        return;
    }
    dbc_signal *s = &m->signals[m->n_signals - 1];
    s->name = xstrndup(ns, nn);
    s->start_bit = (unsigned)start;
    s->length_bits = (unsigned)len;
    s->byte_order = bo ? DBC_INTEL : DBC_MOTOROLA;
    s->is_signed = sc == '-';
    s->value_type = DBC_INTEGER;
    s->factor = factor;
    s->offset = offset;
    s->min = mn;
    s->max = mx;
    s->unit = unit;
    s->mux_role = role;
    s->mux_value = muxv;
    s->is_switch = is_switch;
    s->mux_switch = -1;
    s->bytes_needed = need;
    s->line = l;
    if (!s->name) {
        oom(p);
        return;
    }
    if (role == DBC_MUX_SWITCH) { /* several M: the last selects the m<N> without SG_MUL_VAL_, as in canmatrix */
        m->mux_index = (long)(m->n_signals - 1);
    }
    if (need > m->dlc_bytes) {
        warn(p, nl, nc, "signal '%s' reaches byte %u but message '%s' is %u bytes long", s->name, need - 1u, m->name,
             m->dlc_bytes);
    }
    /* receivers: names separated by ',' (and/or blanks) up to the line end */
    while (!at_eol(p)) {
        char *r = name_dup(p, "receiver node", false);
        if (!r) {
            return;
        }
        if (!grow((void **)&s->receivers, &s->n_receivers, sizeof(char *))) {
            free(r);
            oom(p);
            return;
        }
        s->receivers[s->n_receivers - 1] = r;
        (void)accept_char(p, ',');
    }
}

static bool parse_value_list(parser *p, dbc_value_desc **vals, size_t *n)
{
    for (;;) {
        skip_ws(p, true);
        int c = peekc(p);
        if (c == ';') {
            advance(p);
            return true;
        }
        int64_t raw;
        if (!parse_int(p, &raw, "raw value (or ';' to end the list)")) {
            return false;
        }
        char *t = parse_string(p, "value description");
        if (!t) {
            return false;
        }
        if (!grow((void **)vals, n, sizeof(dbc_value_desc))) {
            free(t);
            oom(p);
            return false;
        }
        (*vals)[*n - 1].raw = raw;
        (*vals)[*n - 1].text = t;
    }
}

static void free_values(dbc_value_desc *v, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        free(v[i].text);
    }
    free(v);
}

static void parse_val_table(parser *p)
{
    char *name = name_dup(p, "value table name", false);
    if (!name) {
        return;
    }
    if (!grow((void **)&p->db->value_tables, &p->db->n_value_tables, sizeof(dbc_value_table))) {
        free(name);
        oom(p);
        return;
    }
    dbc_value_table *t = &p->db->value_tables[p->db->n_value_tables - 1];
    t->name = name;
    (void)parse_value_list(p, &t->values, &t->n_values);
}

static void parse_val(parser *p)
{
    skip_ws(p, false);
    if (is_ident_start(peekc(p))) { /* VAL_ for an environment variable */
        skip_statement(p);
        return;
    }
    dbc_message *m = NULL;
    dbc_signal *s = NULL;
    if (!msg_sig_ref(p, &m, &s, true, "VAL_")) {
        if (!p->failed) {
            skip_statement(p);
        }
        return;
    }
    dbc_value_desc *v = NULL;
    size_t n = 0;
    if (!parse_value_list(p, &v, &n)) {
        free_values(v, n);
        return;
    }
    free_values(s->values, s->n_values);
    s->values = v;
    s->n_values = n;
}

static void set_comment(char **slot, char *text)
{
    free(*slot);
    *slot = text;
}

static void parse_cm(parser *p)
{
    skip_ws(p, true);
    if (peekc(p) == '"') {
        char *t = parse_string(p, "comment");
        if (t) {
            set_comment(&p->db->comment, t);
            (void)expect_char(p, ';', "after the comment");
        }
        return;
    }
    unsigned l = p->line, c = p->col;
    const char *k;
    size_t kn;
    if (!ident(p, &k, &kn, "BU_, BO_, SG_, EV_ or a \"comment\"")) {
        return;
    }
    char **slot = NULL;
    if (keyword_is(k, kn, "BU_")) {
        const char *nm;
        size_t nn;
        if (!ident(p, &nm, &nn, "node name")) {
            return;
        }
        for (size_t i = 0; i < p->db->n_nodes; i++) {
            if (keyword_is(nm, nn, p->db->nodes[i].name)) {
                slot = &p->db->nodes[i].comment;
            }
        }
        if (!slot) {
            warn(p, l, c, "CM_ BU_ refers to node '%.*s', which BU_ does not list; skipped", (int)nn, nm);
        }
    } else if (keyword_is(k, kn, "BO_") || keyword_is(k, kn, "SG_")) {
        bool sg = k[0] == 'S';
        dbc_message *m = NULL;
        dbc_signal *s = NULL;
        if (sg) { /* "CM_ SG_ <id> \"text\";" without a signal name: real files have it */
            size_t save = p->pos;
            unsigned sl = p->line, scol = p->col;
            uint64_t id;
            skip_ws(p, false);
            unsigned il = p->line, ic = p->col;
            if (parse_uint(p, &id, UINT32_MAX, "message ID") && (skip_ws(p, true), peekc(p) == '"')) {
                warn(p, il, ic, "CM_ SG_ for message ID %llu names no signal; comment skipped", (unsigned long long)id);
                skip_statement(p);
                return;
            }
            p->failed = p->failed && p->fatal;
            p->pos = save;
            p->line = sl;
            p->col = scol;
        }
        if (msg_sig_ref(p, &m, &s, sg, sg ? "CM_ SG_" : "CM_ BO_")) {
            slot = sg ? &s->comment : &m->comment;
        } else if (p->failed) {
            return;
        }
    } else if (keyword_is(k, kn, "EV_")) {
        slot = NULL;
    } else {
        fail_at(p, l, c, "CM_ must be followed by BU_, BO_, SG_, EV_ or a \"comment\", found '%.*s'", (int)kn, k);
        return;
    }
    if (!slot) {
        skip_statement(p);
        return;
    }
    if (keyword_is(k, kn, "EV_")) {
        skip_statement(p);
        return;
    }
    char *t = parse_string(p, "comment");
    if (!t) {
        return;
    }
    set_comment(slot, t);
    (void)expect_char(p, ';', "after the comment");
}

static dbc_attr_def *find_def(dbc_db *db, const char *name, size_t *idx)
{
    for (size_t i = 0; i < db->n_attr_defs; i++) {
        if (strcmp(db->attr_defs[i].name, name) == 0) {
            if (idx) {
                *idx = i;
            }
            return &db->attr_defs[i];
        }
    }
    return NULL;
}

static void parse_ba_def(parser *p)
{
    skip_ws(p, false);
    dbc_attr_object obj = DBC_OBJ_NETWORK;
    if (is_ident_start(peekc(p))) {
        const char *k;
        size_t kn;
        unsigned l = p->line, c = p->col;
        if (!ident(p, &k, &kn, "object type")) {
            return;
        }
        if (keyword_is(k, kn, "BU_")) {
            obj = DBC_OBJ_NODE;
        } else if (keyword_is(k, kn, "BO_")) {
            obj = DBC_OBJ_MESSAGE;
        } else if (keyword_is(k, kn, "SG_")) {
            obj = DBC_OBJ_SIGNAL;
        } else if (keyword_is(k, kn, "EV_")) {
            obj = DBC_OBJ_ENVVAR;
        } else {
            fail_at(p, l, c, "BA_DEF_: expected BU_, BO_, SG_, EV_ or the \"attribute name\", found '%.*s'", (int)kn, k);
            return;
        }
    }
    char *name = parse_string(p, "attribute name");
    if (!name) {
        return;
    }
    skip_ws(p, false);
    unsigned tl = p->line, tc = p->col;
    const char *t;
    size_t tn;
    if (!ident(p, &t, &tn, "attribute type (INT, HEX, FLOAT, STRING, ENUM)")) {
        free(name);
        return;
    }
    dbc_attr_def d;
    memset(&d, 0, sizeof d);
    d.name = name;
    d.object = obj;
    if (keyword_is(t, tn, "INT") || keyword_is(t, tn, "HEX") || keyword_is(t, tn, "FLOAT")) {
        d.type = t[0] == 'I' ? DBC_ATTR_INT : t[0] == 'H' ? DBC_ATTR_HEX : DBC_ATTR_FLOAT;
        if (!parse_double(p, &d.min, "attribute minimum") || !parse_double(p, &d.max, "attribute maximum")) {
            free(name);
            return;
        }
    } else if (keyword_is(t, tn, "STRING")) {
        d.type = DBC_ATTR_STRING;
    } else if (keyword_is(t, tn, "ENUM")) {
        d.type = DBC_ATTR_ENUM;
        skip_ws(p, true);
        while (peekc(p) == '"') {
            char *e = parse_string(p, "enum entry");
            if (!e || !grow((void **)&d.enum_items, &d.n_enum_items, sizeof(char *))) {
                free(e);
                for (size_t i = 0; i < d.n_enum_items; i++) {
                    free(d.enum_items[i]);
                }
                free(d.enum_items);
                free(name);
                if (!p->failed) {
                    oom(p);
                }
                return;
            }
            d.enum_items[d.n_enum_items - 1] = e;
            skip_ws(p, true);
            if (peekc(p) == ',') {
                advance(p);
                skip_ws(p, true);
            }
        }
    } else {
        fail_at(p, tl, tc, "attribute '%s': unknown type '%.*s' (valid: INT, HEX, FLOAT, STRING, ENUM)", name, (int)tn, t);
        free(name);
        return;
    }
    dbc_attr_def *old = find_def(p->db, name, NULL);
    if (old) { /* redefinition: keep the first, as most tools do */
        warn(p, tl, tc, "attribute '%s' defined twice; the second BA_DEF_ is ignored", name);
        for (size_t i = 0; i < d.n_enum_items; i++) {
            free(d.enum_items[i]);
        }
        free(d.enum_items);
        free(name);
    } else if (!grow((void **)&p->db->attr_defs, &p->db->n_attr_defs, sizeof(dbc_attr_def))) {
        oom(p);
        free(name);
        for (size_t i = 0; i < d.n_enum_items; i++) {
            free(d.enum_items[i]);
        }
        free(d.enum_items);
        return;
    } else {
        p->db->attr_defs[p->db->n_attr_defs - 1] = d;
    }
    (void)expect_char(p, ';', "at the end of BA_DEF_");
}

/* Read an attribute value according to its definition. */
static bool parse_attr_value(parser *p, const dbc_attr_def *d, dbc_attr_value *v)
{
    skip_ws(p, true);
    unsigned l = p->line, c = p->col;
    memset(v, 0, sizeof *v);
    if (peekc(p) == '"') {
        char *s = parse_string(p, "attribute value");
        if (!s) {
            return false;
        }
        v->string = s;
        if (d->type == DBC_ATTR_ENUM) { /* some tools write the enum text */
            if (s[0] == '\0') {         /* "" : no value (Vector's own tools write it as the default) */
                v->number = -1.0;
                return true;
            }
            for (size_t i = 0; i < d->n_enum_items; i++) {
                if (strcmp(d->enum_items[i], s) == 0) {
                    v->number = (double)i;
                    return true;
                }
            }
            if (d->n_enum_items > 0) {
                fail_at(p, l, c, "attribute '%s': \"%.60s\" is not one of its ENUM entries", d->name, s);
                free(s);
                v->string = NULL;
                return false;
            }
        }
        return true;
    }
    if (!parse_double(p, &v->number, "attribute value")) {
        return false;
    }
    if (d->type == DBC_ATTR_ENUM) {
        double i = v->number;
        if (i < 0 || i >= (double)d->n_enum_items || i != floor(i)) {
            fail_at(p, l, c, "attribute '%s': enum index %g is not valid (0..%zu)", d->name, i,
                    d->n_enum_items ? d->n_enum_items - 1 : 0);
            return false;
        }
        v->string = xstrdup(d->enum_items[(size_t)i]);
        if (!v->string) {
            oom(p);
            return false;
        }
    }
    return true;
}

static void parse_ba_def_def(parser *p)
{
    skip_ws(p, false);
    unsigned l = p->line, c = p->col;
    char *name = parse_string(p, "attribute name");
    if (!name) {
        return;
    }
    dbc_attr_def *d = find_def(p->db, name, NULL);
    if (!d) {
        warn(p, l, c, "BA_DEF_DEF_ for attribute '%s', which no BA_DEF_ defines; skipped", name);
        free(name);
        skip_statement(p);
        return;
    }
    free(name);
    dbc_attr_value v;
    if (!parse_attr_value(p, d, &v)) {
        return;
    }
    free(d->default_value.string);
    d->default_value = v;
    d->has_default = true;
    (void)expect_char(p, ';', "at the end of BA_DEF_DEF_");
}

static bool add_attr(parser *p, dbc_attr **attrs, size_t *n, size_t def, dbc_attr_value v)
{
    for (size_t i = 0; i < *n; i++) {
        if ((*attrs)[i].def == def) {
            free((*attrs)[i].value.string);
            (*attrs)[i].value = v;
            return true;
        }
    }
    if (!grow((void **)attrs, n, sizeof(dbc_attr))) {
        free(v.string);
        oom(p);
        return false;
    }
    (*attrs)[*n - 1].def = def;
    (*attrs)[*n - 1].value = v;
    return true;
}

static void parse_ba(parser *p)
{
    skip_ws(p, false);
    unsigned l = p->line, c = p->col;
    char *name = parse_string(p, "attribute name");
    if (!name) {
        return;
    }
    size_t di = 0;
    dbc_attr_def *d = find_def(p->db, name, &di);
    if (!d) {
        warn(p, l, c, "BA_ for attribute '%s', which no BA_DEF_ defines; skipped", name);
        free(name);
        skip_statement(p);
        return;
    }
    free(name);
    dbc_attr **attrs = &p->db->attrs;
    size_t *n = &p->db->n_attrs;
    skip_ws(p, false);
    if (is_ident_start(peekc(p))) {
        unsigned kl = p->line, kc = p->col;
        const char *k;
        size_t kn;
        if (!ident(p, &k, &kn, "object type")) {
            return;
        }
        if (keyword_is(k, kn, "BU_")) {
            const char *nm;
            size_t nn;
            if (!ident(p, &nm, &nn, "node name")) {
                return;
            }
            attrs = NULL;
            for (size_t i = 0; i < p->db->n_nodes; i++) {
                if (keyword_is(nm, nn, p->db->nodes[i].name)) {
                    attrs = &p->db->nodes[i].attrs;
                    n = &p->db->nodes[i].n_attrs;
                }
            }
            if (!attrs) {
                warn(p, kl, kc, "BA_ refers to node '%.*s', which BU_ does not list; skipped", (int)nn, nm);
            }
        } else if (keyword_is(k, kn, "BO_") || keyword_is(k, kn, "SG_")) {
            bool sg = k[0] == 'S';
            dbc_message *m = NULL;
            dbc_signal *s = NULL;
            if (msg_sig_ref(p, &m, &s, sg, sg ? "BA_ SG_" : "BA_ BO_")) {
                attrs = sg ? &s->attrs : &m->attrs;
                n = sg ? &s->n_attrs : &m->n_attrs;
            } else if (p->failed) {
                return;
            } else {
                attrs = NULL;
            }
        } else if (keyword_is(k, kn, "EV_")) {
            attrs = NULL;
        } else {
            fail_at(p, kl, kc, "BA_: expected BU_, BO_, SG_, EV_ or a value, found '%.*s'", (int)kn, k);
            return;
        }
        if (!attrs) {
            skip_statement(p);
            return;
        }
    }
    dbc_attr_value v;
    if (!parse_attr_value(p, d, &v)) {
        return;
    }
    if (add_attr(p, attrs, n, di, v)) {
        (void)expect_char(p, ';', "at the end of BA_");
    }
}

static void parse_sig_valtype(parser *p)
{
    dbc_message *m = NULL;
    dbc_signal *s = NULL;
    if (!msg_sig_ref(p, &m, &s, true, "SIG_VALTYPE_")) {
        if (!p->failed) {
            skip_statement(p);
        }
        return;
    }
    (void)accept_char(p, ':');
    skip_ws(p, false);
    unsigned l = p->line, c = p->col;
    uint64_t t;
    if (!parse_uint(p, &t, 3, "value type (0 integer, 1 float, 2 double)")) {
        return;
    }
    if (t == 3) {
        fail_at(p, l, c, "SIG_VALTYPE_ %llu is not valid (0 integer, 1 float, 2 double)", (unsigned long long)t);
        return;
    }
    unsigned want = t == 1 ? 32u : 64u;
    if (t != 0 && s->length_bits != want) {
        fail_at(p, l, c, "signal '%s' is %u bits long; a %s signal must be %u bits", s->name, s->length_bits,
                t == 1 ? "float (SIG_VALTYPE_ 1)" : "double (SIG_VALTYPE_ 2)", want);
        return;
    }
    s->value_type = (dbc_value_type)t;
    (void)expect_char(p, ';', "at the end of SIG_VALTYPE_");
}

/* SG_MUL_VAL_ <id> <signal> <switch> <lo>-<hi>[, <lo>-<hi>]... ;
 * (extended multiplexing: `signal` is present when `switch` has a raw value
 * in one of the ranges). */
static void parse_sg_mul_val(parser *p)
{
    dbc_message *m = NULL;
    dbc_signal *s = NULL;
    if (!msg_sig_ref(p, &m, &s, true, "SG_MUL_VAL_")) {
        if (!p->failed) {
            skip_statement(p);
        }
        return;
    }
    skip_ws(p, false);
    unsigned wl = p->line, wc = p->col;
    const char *wn;
    size_t wlen;
    if (!ident(p, &wn, &wlen, "switch signal name")) {
        return;
    }
    dbc_signal *sw = sig_in(m, wn, wlen);
    if (!sw || !sw->is_switch || sw == s) {
        warn(p, wl, wc,
             "SG_MUL_VAL_: '%.*s' is not a multiplexor (M or m<N>M) of message '%s' other than '%s'; skipped",
             (int)(wlen > 64 ? 64 : wlen), wn, m->name, s->name);
        skip_statement(p);
        return;
    }
    if (s->mux_role == DBC_MUX_NONE) {
        warn(p, wl, wc, "SG_MUL_VAL_: signal '%s' of message '%s' is not marked m<N> or M; skipped", s->name, m->name);
        skip_statement(p);
        return;
    }
    dbc_mux_range *r = NULL;
    size_t n = 0;
    for (;;) {
        uint64_t lo, hi;
        if (!parse_uint(p, &lo, UINT64_MAX, "range start (lo-hi)") ||
            !expect_char(p, '-', "between range start and end") ||
            !parse_uint(p, &hi, UINT64_MAX, "range end (lo-hi)")) {
            free(r);
            return;
        }
        if (!grow((void **)&r, &n, sizeof *r)) {
            free(r);
            oom(p);
            return;
        }
        r[n - 1].lo = lo < hi ? lo : hi;
        r[n - 1].hi = lo < hi ? hi : lo;
        if (!accept_char(p, ',')) {
            break;
        }
    }
    if (!expect_char(p, ';', "at the end of SG_MUL_VAL_")) {
        free(r);
        return;
    }
    free(s->mux_ranges);
    s->mux_ranges = r;
    s->n_mux_ranges = n;
    s->mux_switch = (long)(sw - m->signals);
    if (s->mux_role == DBC_MUX_SWITCH) { /* "M" with SG_MUL_VAL_ (cantools writes m<N>M so): a switch that is
                                            itself selected, as canmatrix reads it */
        s->mux_role = DBC_MUX_MULTIPLEXED;
        s->mux_value = r[0].lo;
    }
}

static const char *const k_keywords[] = {
    "VERSION", "NS_", "BS_", "BU_", "BO_", "SG_", "CM_", "BA_DEF_", "BA_DEF_DEF_", "BA_", "VAL_", "VAL_TABLE_",
    "SIG_VALTYPE_", "BO_TX_BU_", "SIG_GROUP_", "EV_", "ENVVAR_DATA_", "SGTYPE_", "BA_DEF_REL_", "BA_REL_",
    "BA_DEF_DEF_REL_", "SIG_TYPE_REF_", "SG_MUL_VAL_", "CAT_DEF_", "CAT_", "FILTER", "BU_SG_REL_", "BU_EV_REL_",
    "BU_BO_REL_", "SGTYPE_VAL_", "VAL_TABLE_", "SIG_TYPE_REF_", "NS_DESC_", "SIGTYPE_VALTYPE_",
};

static bool known_keyword(const char *s, size_t n)
{
    for (size_t i = 0; i < sizeof k_keywords / sizeof k_keywords[0]; i++) {
        if (keyword_is(s, n, k_keywords[i])) {
            return true;
        }
    }
    return false;
}

/* NS_ : followed by indented keyword lines: skip lines until one starts in column 1. */
static void skip_ns(parser *p)
{
    skip_line(p);
    while (peekc(p) == '\n') {
        advance(p);
        int c = peekc(p);
        if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
            if (c != '\n') {
                skip_line(p);
            }
            continue;
        }
        return;
    }
}

/* Sorted message index for dbc_find_message_by_id: (extended, id), then file order. */
static const dbc_message *g_sort_msgs; /* qsort has no context argument in C11 */

static int by_id_cmp(const void *a, const void *b)
{
    size_t ia = *(const size_t *)a, ib = *(const size_t *)b;
    const dbc_message *ma = &g_sort_msgs[ia], *mb = &g_sort_msgs[ib];
    uint64_t ka = ((uint64_t)ma->extended << 32) | ma->id, kb = ((uint64_t)mb->extended << 32) | mb->id;
    if (ka != kb) {
        return ka < kb ? -1 : 1;
    }
    return ia < ib ? -1 : (ia > ib ? 1 : 0);
}

/* Resolve each m<N> signal's switch: SG_MUL_VAL_ named it, else the message's
 * mux_index (the last M). Problems leave the signal without a switch (never decoded), with a
 * warning; they do not drop the message. */
static void resolve_mux(parser *p, dbc_message *m)
{
    size_t n_switch = 0;
    for (size_t k = 0; k < m->n_signals; k++) {
        n_switch += m->signals[k].mux_role == DBC_MUX_SWITCH ? 1u : 0u; /* plain M; m<N>M need SG_MUL_VAL_ */
    }
    m->mux_index = -1; /* the last plain M (SG_MUL_VAL_ may have turned an M into a selected switch) */
    for (size_t k = 0; k < m->n_signals; k++) {
        if (m->signals[k].mux_role == DBC_MUX_SWITCH) {
            m->mux_index = (long)k;
        }
    }
    bool warned_ambiguous = false;
    for (size_t k = 0; k < m->n_signals && !p->failed; k++) {
        dbc_signal *s = &m->signals[k];
        if (s->mux_role != DBC_MUX_MULTIPLEXED || s->n_mux_ranges > 0) {
            continue;
        }
        if (m->mux_index < 0) {
            warn(p, s->line, 1,
                 "signal '%s' of message '%s' is marked m%llu but the message has no multiplexor (M); it is never "
                 "decoded",
                 s->name, m->name, (unsigned long long)s->mux_value);
            continue;
        }
        s->mux_switch = m->mux_index;
        if (n_switch > 1 && !warned_ambiguous) {
            warned_ambiguous = true;
            warn(p, s->line, 1,
                 "message '%s' has %zu multiplexors (M) and no SG_MUL_VAL_ for signal '%s': it is selected by the "
                 "last, '%s' (as canmatrix reads it)",
                 m->name, n_switch, s->name, m->signals[m->mux_index].name);
        }
    }
    /* The selection chain must end at a plain M and switches must be integers. */
    for (size_t k = 0; k < m->n_signals && !p->failed; k++) {
        dbc_signal *s = &m->signals[k];
        const dbc_signal *cur = s;
        size_t steps = 0;
        while (cur->mux_role == DBC_MUX_MULTIPLEXED && cur->mux_switch >= 0 && steps <= m->n_signals) {
            cur = &m->signals[cur->mux_switch];
            steps++;
        }
        if (steps > m->n_signals) {
            warn(p, s->line, 1, "signal '%s' of message '%s': its multiplexor chain is a cycle; it is never decoded",
                 s->name, m->name);
            s->mux_switch = -1;
        } else if (s->mux_role == DBC_MUX_MULTIPLEXED && s->mux_switch >= 0 &&
                   m->signals[s->mux_switch].value_type != DBC_INTEGER) {
            warn(p, s->line, 1, "multiplexor '%s' of message '%s' is not an integer signal; '%s' is never decoded",
                 m->signals[s->mux_switch].name, m->name, s->name);
            s->mux_switch = -1;
        }
    }
}

static void finish(parser *p)
{
    dbc_db *db = p->db;
    for (size_t i = 0; i < db->n_messages && !p->failed; i++) {
        dbc_message *m = &db->messages[i];
        const dbc_attr_value *ct = dbc_attr_get(db, m->attrs, m->n_attrs, "GenMsgCycleTime");
        if (ct && ct->number > 0 && ct->number < 1e9) {
            m->cycle_time_ms = (int)ct->number;
        }
        const dbc_attr_value *st = dbc_attr_get(db, m->attrs, m->n_attrs, "GenMsgSendType");
        if (st && st->string) {
            m->send_type = st->string;
        }
        static const char *const spont[3] = {"HilSpontRate", "HilSpontBurst", "GenMsgDelayTime"};
        int *dst[3] = {&m->spont_rate_per_s, &m->spont_burst, &m->delay_time_ms};
        for (int a = 0; a < 3; a++) {
            const dbc_attr_value *v = dbc_attr_get(db, m->attrs, m->n_attrs, spont[a]);
            if (v && v->number > 0 && v->number < 1e6) {
                *dst[a] = (int)v->number;
            }
        }
        resolve_mux(p, m);
    }
    if (p->failed) {
        return;
    }
    if (db->n_messages > 0) {
        db->by_id = malloc(db->n_messages * sizeof *db->by_id);
        if (!db->by_id) {
            oom(p);
            return;
        }
        for (size_t i = 0; i < db->n_messages; i++) {
            db->by_id[i] = i;
        }
        g_sort_msgs = db->messages;
        qsort(db->by_id, db->n_messages, sizeof *db->by_id, by_id_cmp);
        g_sort_msgs = NULL;
    }
}

static void parse_all(parser *p)
{
    for (;;) {
        if (p->failed) {
            if (p->fatal || p->strict) {
                return;
            }
            break;
        }
        skip_ws(p, true);
        if (p->pos >= p->len) {
            break;
        }
        unsigned l = p->line, c = p->col;
        size_t st_pos = p->pos;
        const char *k = "";
        size_t kn = 0;
        if (!is_ident_start(peekc(p))) {
            char fb[16];
            FAIL(p, "expected a keyword (BO_, SG_, CM_, BA_, VAL_, ...), found %s", found(p, fb, sizeof fb));
        } else if (ident(p, &k, &kn, "keyword")) {
            if (keyword_is(k, kn, "VERSION")) {
                parse_version(p);
            } else if (keyword_is(k, kn, "NS_")) {
                skip_ns(p);
            } else if (keyword_is(k, kn, "BS_")) {
                skip_line(p);
            } else if (keyword_is(k, kn, "BU_")) {
                parse_bu(p);
            } else if (keyword_is(k, kn, "BO_")) {
                parse_bo(p);
            } else if (keyword_is(k, kn, "SG_")) {
                parse_sg(p);
            } else if (keyword_is(k, kn, "CM_")) {
                parse_cm(p);
            } else if (keyword_is(k, kn, "BA_DEF_")) {
                parse_ba_def(p);
            } else if (keyword_is(k, kn, "BA_DEF_DEF_")) {
                parse_ba_def_def(p);
            } else if (keyword_is(k, kn, "BA_")) {
                parse_ba(p);
            } else if (keyword_is(k, kn, "VAL_")) {
                parse_val(p);
            } else if (keyword_is(k, kn, "VAL_TABLE_")) {
                parse_val_table(p);
            } else if (keyword_is(k, kn, "SIG_VALTYPE_")) {
                parse_sig_valtype(p);
            } else if (keyword_is(k, kn, "SG_MUL_VAL_")) {
                parse_sg_mul_val(p);
            } else {
                if (!known_keyword(k, kn)) {
                    warn(p, l, c, "unknown keyword '%.*s' skipped", (int)(kn > 64 ? 64 : kn), k);
                }
                skip_statement(p);
            }
        }
        bool is_bo = keyword_is(k, kn, "BO_"), is_sg = keyword_is(k, kn, "SG_");
        if (p->failed && !p->fatal && !p->strict) {
            /* Load what can be loaded: the statement becomes a warning and is
             * skipped from its start (to its ';' or the next keyword line). */
            char full[600];
            const char *what = is_bo   ? "; message skipped (with its signals)"
                               : is_sg ? "; signal skipped"
                               : kn    ? "; statement skipped"
                                       : "; line skipped";
            (void)snprintf(full, sizeof full, "%s%s", p->errbuf.text, what);
            p->failed = false;
            add_warning(p, full);
            p->pos = st_pos;
            p->line = l;
            p->col = c;
            if (kn == 0) {
                skip_line(p);
            } else {
                advance(p); /* past the keyword's first character, so skip_statement does not stop at it */
                skip_statement(p);
            }
            if (is_bo) {
                p->cur_msg = NULL;
                p->skip_sigs = 1;
            }
        }
        if (!(is_bo || is_sg)) {
            p->cur_msg = NULL; /* SG_ lines belong to the BO_ right above them */
            p->skip_sigs = 0;
        }
    }
    if (p->n_sigs_dropped > 0) {
        warn(p, 0, 0, "%zu SG_ line%s under dropped messages skipped", p->n_sigs_dropped,
             p->n_sigs_dropped == 1 ? "" : "s");
    }
    if (!p->failed) {
        finish(p);
    }
}

dbc_db *dbc_parse_string_ex(const char *text, size_t len, const char *source_name, unsigned flags, dbc_error *err)
{
    parser p;
    memset(&p, 0, sizeof p);
    p.name = source_name ? source_name : "<string>";
    p.err = err;
    p.strict = (flags & DBC_PARSE_STRICT) != 0;
    p.line = 1;
    p.col = 1;
    if (!text && len > 0) {
        fail_at(&p, 0, 0, "no text given (NULL)");
        if (err) {
            *err = p.errbuf;
        }
        return NULL;
    }
    p.src = text;
    p.len = len;
    const char *nul = len ? memchr(text, '\0', len) : NULL;
    if (nul) { /* a DBC is text; a NUL byte means a binary or corrupt file */
        unsigned nl = 1, nc = 1;
        for (const char *q = text; q < nul; q++) {
            nl += *q == '\n';
            nc = *q == '\n' ? 1u : nc + 1u;
        }
        fail_at(&p, nl, nc, "NUL byte: this is not a DBC text file");
        if (err) {
            *err = p.errbuf;
        }
        return NULL;
    }
    p.db = calloc(1, sizeof(dbc_db));
    if (!p.db) {
        fail_at(&p, 0, 0, "out of memory");
        if (err) {
            *err = p.errbuf;
        }
        return NULL;
    }
    p.db->source = xstrdup(p.name);
    p.db->version = xstrdup("");
    if (!p.db->source || !p.db->version) {
        oom(&p);
    }
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) { /* UTF-8 byte order mark */
        p.pos = 3;
    }
    if (!p.failed) {
        parse_all(&p);
    }
    free(p.h_key);
    free(p.h_val);
    free(p.same_prev);
    if (p.failed) {
        if (err) {
            *err = p.errbuf;
        }
        dbc_free(p.db);
        return NULL;
    }
    return p.db;
}

dbc_db *dbc_parse_string(const char *text, size_t len, const char *source_name, dbc_error *err)
{
    return dbc_parse_string_ex(text, len, source_name, 0, err);
}

dbc_db *dbc_parse_file(const char *path, dbc_error *err) { return dbc_parse_file_ex(path, 0, err); }

dbc_db *dbc_parse_file_ex(const char *path, unsigned flags, dbc_error *err)
{
    parser p;
    memset(&p, 0, sizeof p);
    p.name = path ? path : "(null)";
    p.err = err;
    if (!path) {
        fail_at(&p, 0, 0, "no file name given");
        if (err) {
            *err = p.errbuf;
        }
        return NULL;
    }
    FILE *f = fopen(path, "rb");
    if (!f) {
        fail_at(&p, 0, 0, "cannot open: %s", strerror(errno));
        if (err) {
            *err = p.errbuf;
        }
        return NULL;
    }
    size_t n = 0;
    const char *why = NULL;
    char why_buf[64];
    char *buf = dbc_slurp(f, DBC_MAX_FILE_BYTES, &n, &why, why_buf, sizeof why_buf);
    if (!buf) {
        fail_at(&p, 0, 0, "%s", why);
        if (err) {
            *err = p.errbuf;
        }
        return NULL;
    }
    dbc_db *db = dbc_parse_string_ex(buf, n, path, flags, err);
    free(buf);
    return db;
}

static void free_attrs(dbc_attr *a, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        free(a[i].value.string);
    }
    free(a);
}

void dbc_free(dbc_db *db)
{
    if (!db) {
        return;
    }
    for (size_t i = 0; i < db->n_messages; i++) {
        dbc_message *m = &db->messages[i];
        for (size_t k = 0; k < m->n_signals; k++) {
            dbc_signal *s = &m->signals[k];
            free(s->name);
            free(s->unit);
            for (size_t r = 0; r < s->n_receivers; r++) {
                free(s->receivers[r]);
            }
            free(s->receivers);
            free(s->comment);
            free_values(s->values, s->n_values);
            free_attrs(s->attrs, s->n_attrs);
            free(s->mux_ranges);
        }
        free(m->signals);
        free(m->name);
        free(m->transmitter);
        free(m->comment);
        free_attrs(m->attrs, m->n_attrs);
    }
    free(db->messages);
    for (size_t i = 0; i < db->n_nodes; i++) {
        free(db->nodes[i].name);
        free(db->nodes[i].comment);
        free_attrs(db->nodes[i].attrs, db->nodes[i].n_attrs);
    }
    free(db->nodes);
    for (size_t i = 0; i < db->n_value_tables; i++) {
        free(db->value_tables[i].name);
        free_values(db->value_tables[i].values, db->value_tables[i].n_values);
    }
    free(db->value_tables);
    for (size_t i = 0; i < db->n_attr_defs; i++) {
        dbc_attr_def *d = &db->attr_defs[i];
        free(d->name);
        for (size_t k = 0; k < d->n_enum_items; k++) {
            free(d->enum_items[k]);
        }
        free(d->enum_items);
        free(d->default_value.string);
    }
    free(db->attr_defs);
    free_attrs(db->attrs, db->n_attrs);
    for (size_t i = 0; i < db->n_warnings; i++) {
        free(db->warnings[i]);
    }
    free(db->warnings);
    free(db->by_id);
    free(db->source);
    free(db->version);
    free(db->comment);
    free(db);
}

/* ---- lookup ------------------------------------------------------------------- */

const dbc_message *dbc_find_message(const dbc_db *db, const char *name)
{
    if (!db || !name) {
        return NULL;
    }
    for (size_t i = 0; i < db->n_messages; i++) {
        if (strcmp(db->messages[i].name, name) == 0) {
            return &db->messages[i];
        }
    }
    return NULL;
}

const dbc_message *dbc_find_message_by_id(const dbc_db *db, uint32_t id, bool extended)
{
    if (!db) {
        return NULL;
    }
    uint64_t key = ((uint64_t)extended << 32) | id;
    size_t lo = 0, hi = db->by_id ? db->n_messages : 0;
    while (lo < hi) { /* first index whose key is >= key */
        size_t mid = lo + (hi - lo) / 2u;
        const dbc_message *m = &db->messages[db->by_id[mid]];
        if ((((uint64_t)m->extended << 32) | m->id) < key) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    if (lo < db->n_messages && db->by_id) {
        const dbc_message *m = &db->messages[db->by_id[lo]];
        if (m->id == id && m->extended == extended) {
            return m;
        }
    }
    return NULL;
}

long dbc_signal_index(const dbc_message *msg, const char *name)
{
    if (!msg || !name) {
        return -1;
    }
    for (size_t i = 0; i < msg->n_signals; i++) {
        if (strcmp(msg->signals[i].name, name) == 0) {
            return (long)i;
        }
    }
    return -1;
}

const dbc_signal *dbc_find_signal(const dbc_message *msg, const char *name)
{
    long i = dbc_signal_index(msg, name);
    return i < 0 ? NULL : &msg->signals[i];
}

const dbc_attr_value *dbc_attr_get(const dbc_db *db, const dbc_attr *attrs, size_t n_attrs, const char *name)
{
    if (!db || !name) {
        return NULL;
    }
    size_t di;
    const dbc_attr_def *d = find_def((dbc_db *)db, name, &di);
    if (!d) {
        return NULL;
    }
    for (size_t i = 0; i < n_attrs; i++) {
        if (attrs[i].def == di) {
            return &attrs[i].value;
        }
    }
    return d->has_default ? &d->default_value : NULL;
}

const char *dbc_value_text(const dbc_signal *sig, int64_t raw)
{
    if (!sig) {
        return NULL;
    }
    for (size_t i = 0; i < sig->n_values; i++) {
        if (sig->values[i].raw == raw) {
            return sig->values[i].text;
        }
    }
    return NULL;
}
