/* cli.h — options shared by the model subcommands of airbrake. */
#ifndef AIRBRAKE_TOOLS_CLI_H
#define AIRBRAKE_TOOLS_CLI_H

#include "effect.h"
#include "model.h"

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

/* Consumes one model option at argv[*i] (advancing *i past its value).
 * Returns 1 if consumed, 0 if not a model option, -1 on error (printed). */
int cli_model_option(cli_model_opts *o, int argc, char **argv, int *i, const char *cmd);

void cli_model_defaults(cli_model_opts *o);

/* Loads the vehicle and applies --set.  0, or -1 (error printed). */
int cli_model_load(cli_model_opts *o, const char *cmd);

/* Parses a number option value in [lo, hi]; prints
 * "airbrake CMD: OPT 'S': expected a number in LO .. HI" and returns -1 if not. */
int cli_number(const char *cmd, const char *opt, const char *s, double lo, double hi, double *v);

/* The common options' help text. */
extern const char cli_model_usage[];

#endif
