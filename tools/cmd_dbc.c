/* airbrake dbc: inspect a DBC file, decode candump logs with it.
 *
 *   airbrake dbc show FILE.dbc [--strict]
 *   airbrake dbc decode FILE.dbc LOG [--format F] [--out CSV] [--j1939] [--strict]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canlog.h"
#include "cli.h"
#include "commands.h"
#include "dbc.h"

static const char k_dbc_usage[] =
    "usage: airbrake dbc show FILE.dbc [--strict]\n"
    "       airbrake dbc decode FILE.dbc LOG [--format F] [--out CSV] [--j1939] [--strict]\n"
    "\n"
    "The DBC is loaded as far as it can be: a line or message that cannot be\n"
    "read is skipped with a warning (file:line:column: what was wrong);\n"
    "--strict makes any warning an error (exit status 2).\n"
    "\n"
    "show    lists messages (ID, DLC, cycle time, send type), their signals\n"
    "        (position, scaling, unit, range) and the bus load at 250 and 500 kbit/s.\n"
    "decode  turns a CAN log into CSV (stdout unless --out): one row per\n"
    "        frame whose ID the DBC defines, one column per DBC signal (header\n"
    "        'MESSAGE.SIGNAL [unit]'); cells of signals not in that frame stay empty.\n"
    "        Frames with unknown IDs, RTR and error frames are counted, not written.\n";

typedef struct dbc_cli {
    int strict, j1939;
    const char *out;
    canlog_fmt fmt;
} dbc_cli;

/* The options of show and of decode, targets in o. */
static void dbc_tables(dbc_cli *o, cli_opt show[3], cli_opt decode[6])
{
    const cli_opt s[] = {
        CLI_OPT_TEXT("\nshow options:"),
        CLI_OPT_FLAG("--strict", &o->strict, "any warning is an error"),
        CLI_OPT_END,
    };
    const cli_opt d[] = {
        CLI_OPT_TEXT("\ndecode options:"),
        CLI_OPT_FN("--format", "candump|asc|csv", cli_log_format, &o->fmt,
                   "the log's format [from the extension: .log candump -L, .asc Vector ASC,\n"
                   ".csv python-can CSV]"),
        CLI_OPT_STR("--out", "CSV", &o->out, "the CSV [stdout]"),
        CLI_OPT_FLAG("--j1939", &o->j1939,
                     "a 29-bit frame without an exact ID match is matched by its PGN\n"
                     "(priority and source address ignored) when exactly one message has it"),
        CLI_OPT_FLAG("--strict", &o->strict, "any warning is an error"),
        CLI_OPT_END,
    };
    memcpy(show, s, sizeof s);
    memcpy(decode, d, sizeof d);
}

static const char *bo_name(dbc_byte_order b) { return b == DBC_INTEL ? "Intel" : "Motorola"; }

static const char *type_name(const dbc_signal *s)
{
    if (s->value_type == DBC_FLOAT32) {
        return "float";
    }
    if (s->value_type == DBC_FLOAT64) {
        return "double";
    }
    return s->is_signed ? "signed" : "unsigned";
}

static dbc_db *load(const char *path, bool strict)
{
    dbc_error err = {0};
    dbc_db *db = dbc_parse_file_ex(path, strict ? DBC_PARSE_STRICT : 0u, &err);
    if (!db) {
        fprintf(stderr, "airbrake dbc: %s%s\n", err.text, strict ? " (--strict: warnings are errors)" : "");
    }
    return db;
}

static void print_warnings(FILE *f, const dbc_db *db)
{
    for (size_t i = 0; i < db->n_warnings; i++) {
        fprintf(f, "warning: %s\n", db->warnings[i]);
    }
    if (db->n_warnings_total > db->n_warnings) {
        fprintf(f, "warning: ... %zu more warnings not shown\n", db->n_warnings_total - db->n_warnings);
    }
}

static int cmd_show(const char *path, bool strict)
{
    dbc_db *db = load(path, strict);
    if (!db) {
        return 2;
    }
    size_t nsig = 0;
    for (size_t i = 0; i < db->n_messages; i++) {
        nsig += db->messages[i].n_signals;
    }
    printf("%s: %zu messages, %zu signals, version \"%s\"\n", path, db->n_messages, nsig, db->version);
    print_warnings(stdout, db);
    for (size_t i = 0; i < db->n_messages; i++) {
        const dbc_message *m = &db->messages[i];
        printf("\n%s  ID 0x%0*X (%s", m->name, m->extended ? 8 : 3, (unsigned)m->id, m->extended ? "29-bit" : "11-bit");
        if (m->extended) {
            unsigned pf = (m->id >> 16) & 0xFFu;
            unsigned pgn = (m->id >> 8) & 0x3FFFFu;
            if (pf < 240u) {
                pgn &= 0x3FF00u; /* PDU1: the low byte is a destination address */
            }
            printf(", J1939 PGN %u (0x%04X), priority %u, source 0x%02X", pgn, pgn, (unsigned)(m->id >> 26) & 7u,
                   (unsigned)m->id & 0xFFu);
        }
        printf(")  DLC %u  ", m->dlc_bytes);
        if (m->cycle_time_ms > 0) {
            printf("cycle %d ms", m->cycle_time_ms);
        } else {
            printf("no cycle time");
        }
        printf("  send type %s  from %s\n", m->send_type[0] ? m->send_type : "-", m->transmitter[0] ? m->transmitter : "-");
        if (m->spont_rate_per_s > 0 || m->spont_burst > 0) {
            printf("  on change: bucket %d frames, refilled at %d frames/s, at least %d ms apart (counted: %d frames/s "
                   "on top of the cycle)\n",
                   m->spont_burst, m->spont_rate_per_s, m->delay_time_ms, m->spont_burst + m->spont_rate_per_s);
        }
        for (size_t k = 0; k < m->n_signals; k++) {
            const dbc_signal *s = &m->signals[k];
            char mux[160] = "";
            if (s->mux_role == DBC_MUX_SWITCH) {
                (void)snprintf(mux, sizeof mux, " [multiplexor]");
            } else if (s->mux_role == DBC_MUX_MULTIPLEXED) {
                const char *sw = s->mux_switch >= 0 ? m->signals[s->mux_switch].name : "(none: never decoded)";
                int w = 0;
                if (s->n_mux_ranges == 0) {
                    w = snprintf(mux, sizeof mux, " [when %.40s=%llu", sw, (unsigned long long)s->mux_value);
                } else {
                    w = snprintf(mux, sizeof mux, " [when %.40s in", sw);
                    for (size_t r = 0; r < s->n_mux_ranges && w > 0 && (size_t)w < sizeof mux - 48; r++) {
                        w += snprintf(mux + w, sizeof mux - (size_t)w, "%s %llu-%llu", r ? "," : "",
                                      (unsigned long long)s->mux_ranges[r].lo, (unsigned long long)s->mux_ranges[r].hi);
                    }
                }
                if (w > 0 && (size_t)w < sizeof mux - 16) {
                    (void)snprintf(mux + w, sizeof mux - (size_t)w, "%s]", s->is_switch ? "; multiplexor" : "");
                }
            }
            char pos[48];
            (void)snprintf(pos, sizeof pos, "%u|%u@%d%c", s->start_bit, s->length_bits,
                           s->byte_order == DBC_INTEL ? 1 : 0, s->is_signed ? '-' : '+');
            printf("  %-30s %-10s %-8s %-8s factor %.10g offset %.10g  range [%.10g, %.10g]", s->name, pos,
                   bo_name(s->byte_order), type_name(s), s->factor, s->offset, s->min, s->max);
            printf("  unit \"%s\"%s\n", s->unit, mux);
        }
    }
    size_t unc = 0;
    double d250 = dbc_bus_load(db, 250000.0, DBC_BITS_DAVIS, &unc);
    double d500 = dbc_bus_load(db, 500000.0, DBC_BITS_DAVIS, NULL);
    double c250 = dbc_bus_load(db, 250000.0, DBC_BITS_CANUTILS, NULL);
    double c500 = dbc_bus_load(db, 500000.0, DBC_BITS_CANUTILS, NULL);
    printf("\nbus load at 250 kbit/s: %.2f %% (worst-case stuffing, Davis et al. 2007), %.2f %% (can-utils "
           "CFL_WORSTCASE)\n",
           100.0 * d250, 100.0 * c250);
    printf("bus load at 500 kbit/s: %.2f %% (worst-case stuffing, Davis et al. 2007), %.2f %% (can-utils "
           "CFL_WORSTCASE)\n",
           100.0 * d500, 100.0 * c500);
    if (unc) {
        printf("(%zu message%s without a cycle time or with more than 8 bytes not counted)\n", unc, unc == 1 ? "" : "s");
    }
    dbc_free(db);
    return 0;
}

/* J1939 PGN of a 29-bit ID: PDU1 (PF < 240) carries a destination address in PS. */
static uint32_t j1939_pgn(uint32_t id)
{
    uint32_t pgn = (id >> 8) & 0x3FFFFu;
    return ((pgn >> 8) & 0xFFu) < 240u ? pgn & 0x3FF00u : pgn;
}

/* The one extended message with this PGN, or NULL (none, or ambiguous). */
static const dbc_message *find_by_pgn(const dbc_db *db, uint32_t id)
{
    const dbc_message *hit = NULL;
    for (size_t i = 0; i < db->n_messages; i++) {
        const dbc_message *m = &db->messages[i];
        if (m->extended && j1939_pgn(m->id) == j1939_pgn(id)) {
            if (hit) {
                return NULL;
            }
            hit = m;
        }
    }
    return hit;
}

/* CSV cell: quoted when it contains a comma, quote or newline. */
static void csv_cell(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"') {
            fputc('"', f);
        }
        fputc(*s, f);
    }
    fputc('"', f);
}

static int cmd_decode(const char *dbc_path, const char *log_path, canlog_fmt fmt, const char *out_path, bool j1939,
                      bool strict)
{
    dbc_db *db = load(dbc_path, strict);
    if (!db) {
        return 2;
    }
    print_warnings(stderr, db);
    canlog_error lerr = {0};
    canlog_reader *r = canlog_open_as(log_path, fmt, &lerr);
    if (!r) {
        fprintf(stderr, "airbrake dbc: %s\n", lerr.text);
        dbc_free(db);
        return 2;
    }
    FILE *out = stdout;
    if (out_path) {
        out = fopen(out_path, "w");
        if (!out) {
            fprintf(stderr, "airbrake dbc: cannot write %s\n", out_path);
            canlog_close(r);
            dbc_free(db);
            return 2;
        }
    }
    /* column of the first signal of each message */
    size_t *col0 = calloc(db->n_messages + 1, sizeof *col0);
    size_t maxsig = 1;
    if (!col0) {
        fprintf(stderr, "airbrake dbc: out of memory\n");
        canlog_close(r);
        dbc_free(db);
        if (out != stdout) {
            (void)fclose(out);
        }
        return 2;
    }
    fputs("time_s,interface,id,message", out);
    for (size_t i = 0; i < db->n_messages; i++) {
        const dbc_message *m = &db->messages[i];
        col0[i + 1] = col0[i] + m->n_signals;
        if (m->n_signals > maxsig) {
            maxsig = m->n_signals;
        }
        for (size_t k = 0; k < m->n_signals; k++) {
            char h[2 * DBC_MAX_NAME_LEN + 64];
            (void)snprintf(h, sizeof h, "%s.%s [%s]", m->name, m->signals[k].name, m->signals[k].unit);
            fputc(',', out);
            csv_cell(out, h);
        }
    }
    fputc('\n', out);
    const size_t ncols = col0[db->n_messages];
    double *vals = malloc(maxsig * sizeof *vals);
    uint8_t *present = malloc(maxsig);
    unsigned long rows = 0, unknown = 0, special = 0, absent = 0, by_pgn = 0;
    uint32_t unknown_ids[8];
    unsigned n_unknown_ids = 0;
    int rc = 0, st;
    canlog_frame f;
    while (vals && present && (st = canlog_next(r, &f, &lerr)) != 0) {
        if (st < 0) {
            fprintf(stderr, "airbrake dbc: %s\n", lerr.text);
            rc = 2;
            break;
        }
        if (f.frame.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) {
            special++;
            continue;
        }
        bool ext = (f.frame.can_id & CAN_EFF_FLAG) != 0;
        uint32_t id = f.frame.can_id & (ext ? CAN_EFF_MASK : CAN_SFF_MASK);
        const dbc_message *m = dbc_find_message_by_id(db, id, ext);
        if (!m && ext && j1939) {
            m = find_by_pgn(db, id);
            by_pgn += m != NULL;
        }
        if (!m) {
            unknown++;
            bool seen = false;
            for (unsigned k = 0; k < n_unknown_ids; k++) {
                seen = seen || unknown_ids[k] == f.frame.can_id;
            }
            if (!seen && n_unknown_ids < 8) {
                unknown_ids[n_unknown_ids++] = f.frame.can_id;
            }
            continue;
        }
        size_t mi = (size_t)(m - db->messages);
        (void)dbc_message_decode(m, f.frame.data, f.frame.len, vals, present);
        fprintf(out, "%llu.%06u,%s,", (unsigned long long)f.ts_sec, (unsigned)f.ts_usec, f.ifname);
        fprintf(out, ext ? "0x%08X," : "0x%03X,", (unsigned)id);
        csv_cell(out, m->name);
        for (size_t c = 0; c < ncols; c++) {
            fputc(',', out);
            if (c >= col0[mi] && c < col0[mi + 1]) {
                size_t k = c - col0[mi];
                if (present[k]) {
                    fprintf(out, "%.12g", vals[k]);
                } else {
                    absent++;
                }
            }
        }
        fputc('\n', out);
        rows++;
    }
    if (!vals || !present) {
        fprintf(stderr, "airbrake dbc: out of memory\n");
        rc = 2;
    }
    fprintf(stderr, "airbrake dbc: %lu rows (one per decoded frame", rows);
    if (j1939) {
        fprintf(stderr, "; %lu matched by J1939 PGN only", by_pgn);
    }
    fprintf(stderr, "), %lu frames with IDs not in %s skipped", unknown, dbc_path);
    for (unsigned k = 0; k < n_unknown_ids; k++) {
        bool e = (unknown_ids[k] & CAN_EFF_FLAG) != 0;
        fprintf(stderr, "%s%0*X", k ? " " : " (", e ? 8 : 3, (unsigned)(unknown_ids[k] & (e ? CAN_EFF_MASK : CAN_SFF_MASK)));
    }
    fprintf(stderr, "%s, %lu RTR/error frames skipped, %u non-frame lines ignored, %lu signal values absent "
                    "(frame shorter than the signal, or other multiplexor value)\n",
            n_unknown_ids ? (unknown > n_unknown_ids ? " ...)" : ")") : "", special, canlog_skipped(r), absent);
    free(vals);
    free(present);
    free(col0);
    canlog_close(r);
    dbc_free(db);
    if (out != stdout && fclose(out) != 0) {
        fprintf(stderr, "airbrake dbc: error writing %s\n", out_path);
        rc = 2;
    }
    return rc;
}

int airbrake_cmd_dbc(int argc, char **argv)
{
    dbc_cli o = {.fmt = CANLOG_FMT_AUTO};
    cli_opt show[3], decode[6];
    dbc_tables(&o, show, decode);
    const cli_opt *all[] = {show, decode, NULL};
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        cli_help(stdout, k_dbc_usage, all);
        return 0;
    }
    if (argc >= 3 && strcmp(argv[1], "show") == 0) {
        const cli_opt *tabs[] = {show, NULL};
        int pr = cli_parse("dbc show", k_dbc_usage, tabs, argc, argv, 3);
        return pr ? (pr > 0 ? 0 : 2) : cmd_show(argv[2], o.strict != 0);
    }
    if (argc >= 4 && strcmp(argv[1], "decode") == 0) {
        const cli_opt *tabs[] = {decode, NULL};
        int pr = cli_parse("dbc decode", k_dbc_usage, tabs, argc, argv, 4);
        return pr ? (pr > 0 ? 0 : 2) : cmd_decode(argv[2], argv[3], o.fmt, o.out, o.j1939 != 0, o.strict != 0);
    }
    if (argc >= 2) {
        fprintf(stderr, "airbrake dbc: unknown or incomplete subcommand '%s' (valid: show FILE, decode FILE LOG)\n",
                argv[1]);
    }
    cli_help(stderr, k_dbc_usage, all);
    return 2;
}
