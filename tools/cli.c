/* cli.c — parsing of the model options shared by subcommands. */
#include <errno.h>
#include <stdbool.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "params.h"
#include "vehicle.h"

const char cli_model_usage[] =
    "  --vehicle NAME|FILE   built-in vehicle (serial, prototype, DP1..DP5) or INI file [serial]\n"
    "  --mode physical|thesis  model convention [physical]; thesis = the thesis's M-files exactly\n"
    "  --pedal SPEC          standard | step[:at=S,level=L] | ramp[:at=S,time=S,level=L,hold=S,release=S]\n"
    "                        | repeat:n=N[,on=S,off=S,time=S,level=L] | csv:FILE   (L in % or N) [standard]\n"
    "  --set SEC.KEY=VALUE   override a parameter, units allowed (e.g. front_chamber.area=0.0142m2)\n"
    "  --effect NAME[:p=v,...] enable an effect (see 'airbrake effects'), e.g. lining_wear:circuit=front,extra_stroke=4mm\n"
    "  --dt S                fixed step [0.001]\n"
    "  --duration S          simulated time [2]\n"
    "  --json                machine-readable output\n";

void cli_model_defaults(cli_model_opts *o)
{
    memset(o, 0, sizeof *o);
    o->vehicle = AB_DEFAULT_VEHICLE;
    o->mode = AB_MODE_DEFAULT;
    o->dt_s = 1e-3;
    o->duration_s = 2.0;
}

int cli_number(const char *cmd, const char *opt, const char *s, double lo, double hi, double *v)
{
    char *end = NULL;
    errno = 0;
    /* decimal only: strtod also takes "0x10", "inf" and "nan" */
    bool decimal = s[strspn(s, "0123456789+-.eE")] == '\0';
    double x = strtod(s, &end);
    if (!decimal || end == s || *end != '\0' || errno || !isfinite(x) || x < lo || x > hi) {
        fprintf(stderr, "airbrake %s: %s '%s': expected a number in %g .. %g\n", cmd, opt, s, lo, hi);
        return -1;
    }
    *v = x;
    return 0;
}

int cli_model_option(cli_model_opts *o, int argc, char **argv, int *i, const char *cmd)
{
    const char *a = argv[*i];
    if (strcmp(a, "--json") == 0) { o->json = 1; return 1; }
    static const char *const with_value[] = {"--vehicle", "--mode", "--set", "--effect", "--dt", "--duration", "--out",
                                             "--pedal"};
    int known = 0;
    for (size_t k = 0; k < sizeof with_value / sizeof with_value[0]; k++)
        if (strcmp(a, with_value[k]) == 0) known = 1;
    if (!known) return 0;
    if (*i + 1 >= argc) { fprintf(stderr, "airbrake %s: %s needs a value\n", cmd, a); return -1; }
    const char *v = argv[++*i];
    char err[512];
    if (strcmp(a, "--vehicle") == 0) o->vehicle = v;
    else if (strcmp(a, "--out") == 0) o->out = v;
    else if (strcmp(a, "--pedal") == 0) o->pedal = v;
    else if (strcmp(a, "--mode") == 0) {
        if (strcmp(v, "both") == 0 && strcmp(cmd, "response") == 0) o->both_modes = 1;
        else if (ab_mode_parse(v, &o->mode)) {
            fprintf(stderr, "airbrake %s: --mode '%s' (valid: physical, thesis%s)\n", cmd, v,
                    strcmp(cmd, "response") == 0 ? ", both" : "");
            return -1;
        }
    } else if (strcmp(a, "--set") == 0) {
        if (o->nsets >= CLI_MAX_SETS) { fprintf(stderr, "airbrake %s: more than %d --set\n", cmd, CLI_MAX_SETS); return -1; }
        o->sets[o->nsets++] = v;
    } else if (strcmp(a, "--effect") == 0) {
        if (o->nfx >= AB_MAX_EFFECTS) { fprintf(stderr, "airbrake %s: more than %d --effect\n", cmd, AB_MAX_EFFECTS); return -1; }
        if (ab_effect_parse(v, &o->fx[o->nfx], err, sizeof err)) { fprintf(stderr, "airbrake %s: --effect: %s\n", cmd, err); return -1; }
        o->nfx++;
    } else if (strcmp(a, "--dt") == 0) {
        if (cli_number(cmd, a, v, 1e-6, AB_MAX_DT_S, &o->dt_s)) return -1;
    } else if (strcmp(a, "--duration") == 0) {
        if (cli_number(cmd, a, v, 1e-3, 3600, &o->duration_s)) return -1;
    }
    return 1;
}

int cli_model_load(cli_model_opts *o, const char *cmd)
{
    char err[1024];
    if (ab_vehicle_load(o->vehicle, &o->par, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: %s\n", cmd, err);
        return -1;
    }
    for (int i = 0; i < o->nsets; i++) {
        if (ab_param_set(&o->par, o->sets[i], err, sizeof err)) {
            fprintf(stderr, "airbrake %s: --set %s\n", cmd, err);
            return -1;
        }
    }
    if (ab_params_check(&o->par, err, sizeof err)) {
        fprintf(stderr, "airbrake %s: after --set: %s\n", cmd, err);
        return -1;
    }
    return 0;
}
