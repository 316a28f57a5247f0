/* cli.h — the one option parser of the airbrake subcommands, and the model
 * options they share.
 *
 * A subcommand describes its options in tables of cli_opt (name, what the
 * value is — a flag, a string, a decimal number in a range, one of a list,
 * or a value handed to a function —, the help line, and where the value
 * goes); cli_parse reads argv with them and `--help` prints them, so the
 * help cannot drift from what is accepted. Errors name the option, what was
 * given and what would be valid:
 *
 *   airbrake hil: --prio '0x10': expected a number in 0 .. 99 (an integer)
 *   airbrake hil: --failsafe 'keep' (valid: release, hold)
 *   airbrake stop: --speed needs a value (KMH)
 *   airbrake sim: unknown option '--sped' (see airbrake sim --help)
 *
 * Numbers are strictly decimal ("0x10", "inf" and "nan" are refused).
 */
#ifndef AIRBRAKE_TOOLS_CLI_H
#define AIRBRAKE_TOOLS_CLI_H

#include <stddef.h>
#include <stdio.h>

#include "effect.h"
#include "model.h"

typedef enum cli_kind {
    CLI_END = 0, /* ends a table */
    CLI_TEXT,    /* not an option: `help` is printed as it is (a heading, a note) */
    CLI_FLAG,    /* no value: *(int *)target = 1 */
    CLI_STR,     /* *(const char **)target = value */
    CLI_NUM,     /* a decimal number in lo .. hi: *(double *)target */
    CLI_INT,     /* a whole decimal number in lo .. hi: *(double *)target */
    CLI_CHOICE,  /* one of `choices` ("release|hold"): *(int *)target = its index */
    CLI_FN,      /* the value goes to fn(target, value, err, errlen); 0 or -1 with err */
    CLI_REFUSED, /* accepted by other commands, not this one: `help` says why (not in --help) */
} cli_kind;

typedef int (*cli_fn)(void *target, const char *value, char *err, size_t errlen);

typedef struct cli_opt {
    const char *name; /* "--speed" */
    const char *arg;  /* the value's name in the help ("KMH"); a CLI_CHOICE without one shows `choices` */
    cli_kind kind;
    double lo, hi;       /* CLI_NUM, CLI_INT */
    const char *choices; /* CLI_CHOICE */
    void *target;
    cli_fn fn;        /* CLI_FN */
    const char *help; /* one line; a '\n' continues it under the help column */
} cli_opt;

/* clang-format off: one entry a line */
#define CLI_OPT_FLAG(n, t, h)                                                                                          \
    {                                                                                                                  \
        .name = (n), .kind = CLI_FLAG, .target = (t), .help = (h)                                                      \
    }
#define CLI_OPT_STR(n, a, t, h)                                                                                        \
    {                                                                                                                  \
        .name = (n), .arg = (a), .kind = CLI_STR, .target = (t), .help = (h)                                           \
    }
#define CLI_OPT_NUM(n, a, l, u, t, h)                                                                                  \
    {                                                                                                                  \
        .name = (n), .arg = (a), .kind = CLI_NUM, .lo = (l), .hi = (u), .target = (t), .help = (h)                     \
    }
#define CLI_OPT_INT(n, a, l, u, t, h)                                                                                  \
    {                                                                                                                  \
        .name = (n), .arg = (a), .kind = CLI_INT, .lo = (l), .hi = (u), .target = (t), .help = (h)                     \
    }
#define CLI_OPT_CHOICE(n, c, t, h)                                                                                     \
    {                                                                                                                  \
        .name = (n), .kind = CLI_CHOICE, .choices = (c), .target = (t), .help = (h)                                    \
    }
#define CLI_OPT_FN(n, a, f, t, h)                                                                                      \
    {                                                                                                                  \
        .name = (n), .arg = (a), .kind = CLI_FN, .fn = (f), .target = (t), .help = (h)                                 \
    }
#define CLI_OPT_REFUSED(n, why)                                                                                        \
    {                                                                                                                  \
        .name = (n), .kind = CLI_REFUSED, .help = (why)                                                                \
    }
#define CLI_OPT_TEXT(h)                                                                                                \
    {                                                                                                                  \
        .kind = CLI_TEXT, .help = (h)                                                                                  \
    }
#define CLI_OPT_END                                                                                                    \
    {                                                                                                                  \
        .kind = CLI_END                                                                                                \
    }
/* --dbc FILE and --map FILE of the commands that read or write CAN (two entries) */
#define CLI_OPT_DBC_MAP(dbc, map)                                                                                      \
    CLI_OPT_STR("--dbc", "FILE", (dbc), "CAN database [dbc/airbrake.dbc, built in]"),                                  \
        CLI_OPT_STR("--map", "FILE", (map), "map of DBC signals to model quantities [dbc/airbrake.map, built in]")
/* clang-format on */

/* Reads argv[first .. argc-1] with the tables (`tabs`: NULL-terminated list of
 * CLI_END-terminated tables; an option given twice keeps the last value, a
 * CLI_FN sees every one). `usage` is the head of the help ("usage: ...\n").
 * Returns 0; 1 when --help/-h printed the help to stdout (the command exits 0);
 * -1 on an error, printed to stderr as "airbrake CMD: ..." (exit 2). */
int cli_parse(const char *cmd, const char *usage, const cli_opt *const *tabs, int argc, char **argv, int first);

/* The help: `usage`, then one line per option of the tables. */
void cli_help(FILE *f, const char *usage, const cli_opt *const *tabs);

/* Parses a number option value in [lo, hi]; prints
 * "airbrake CMD: OPT 'S': expected a number in LO .. HI" and returns -1 if not. */
int cli_number(const char *cmd, const char *opt, const char *s, double lo, double hi, double *v);

/* For a repeatable option's CLI_FN: appends value to list[*n] (at most max
 * entries); 0, or -1 with "more than MAX OPT" in err. */
int cli_append(const char **list, int *n, int max, const char *value, const char *opt, char *err, size_t errlen);

/* A CLI_FN for --format: a CAN log format name (can/canlog.h canlog_fmt_parse)
 * into *(canlog_fmt *)target. */
int cli_log_format(void *target, const char *value, char *err, size_t errlen);

/* ---- the model options ---------------------------------------------------------- */

#define CLI_MAX_SETS 64

typedef struct cli_model_opts {
    const char *vehicle;            /* --vehicle NAME|FILE */
    ab_mode mode;                   /* --mode */
    const char *sets[CLI_MAX_SETS]; /* --set section.key=value */
    int nsets;
    ab_effect_inst fx[AB_MAX_EFFECTS];  /* --effect NAME:param=value */
    int nfx;
    double dt_s;                    /* --dt */
    double duration_s;              /* --duration */
    int json;                       /* --json */
    const char *out;                /* --out FILE */
    const char *pedal;              /* --pedal SPEC (response.h ab_pedal_parse) */
    int both_modes;                 /* --mode both (response) */
    ab_params par;                  /* loaded and --set applied */
} cli_model_opts;

/* Which model options a command takes (cli_model_table). */
enum {
    CLI_M_VEHICLE = 1u << 0,
    CLI_M_MODE = 1u << 1,
    CLI_M_MODE_BOTH = 1u << 2, /* --mode also takes 'both' (response) */
    CLI_M_PEDAL = 1u << 3,
    CLI_M_SET = 1u << 4,
    CLI_M_EFFECT = 1u << 5,
    CLI_M_DT = 1u << 6,
    CLI_M_DURATION = 1u << 7,
    CLI_M_JSON = 1u << 8,
    CLI_M_OUT = 1u << 9,
    /* what the offline simulations take */
    CLI_M_MODEL = CLI_M_VEHICLE | CLI_M_MODE | CLI_M_PEDAL | CLI_M_SET | CLI_M_EFFECT | CLI_M_DT | CLI_M_DURATION,
};
#define CLI_MODEL_MAX 10 /* entries cli_model_table may fill, without the end */

/* Fills tab with the entries of the model options in `which` (targets in o),
 * followed by CLI_OPT_END. `out_help` is the --out help line (CLI_M_OUT). */
void cli_model_table(cli_model_opts *o, unsigned which, const char *out_help, cli_opt tab[CLI_MODEL_MAX + 1]);

void cli_model_defaults(cli_model_opts *o);

/* Loads the vehicle and applies --set.  0, or -1 (error printed). */
int cli_model_load(cli_model_opts *o, const char *cmd);

#endif
