/* airbrake: command-line front end.  One subcommand per job. */
#include <stdio.h>
#include <string.h>

#include "commands.h"

typedef struct command { const char *name; int (*run)(int, char **); const char *what; } command;

static const command commands[] = {
    {"sim", airbrake_cmd_sim, "simulate the standard application; trace CSV of all outputs"},
    {"response", airbrake_cmd_response, "UNECE R13 response times per circuit"},
    {"study", airbrake_cmd_study, "design study: response times of design points against a base vehicle"},
    {"thesis", airbrake_cmd_thesis, "the thesis's numbers beside this model's"},
    {"params", airbrake_cmd_params, "a vehicle's parameters with units and valid ranges"},
    {"effects", airbrake_cmd_effects, "the physical effects that can be enabled"},
    {"compare", airbrake_cmd_compare, "model against a measurement: errors per channel and phase, HTML report"},
    {"diagnose", airbrake_cmd_diagnose, "which missing effect explains a measurement, fitted and ranked"},
    {"fit", airbrake_cmd_fit, "fit vehicle parameters (e.g. fbv.orifice_area) to a measurement"},
    {"synth", airbrake_cmd_synth, "measurement-like CSV from the model with hidden effects, noise, DAQ sampling"},
    {"dbc", airbrake_cmd_dbc, "dbc show FILE | dbc decode FILE LOG: messages, bus load, decoded logs"},
    {"hil", airbrake_cmd_hil, "real-time HIL node: pedal from CAN, pressures to CAN at 1 kHz"},
    {"stop", airbrake_cmd_stop, "a stop from 60 km/h with the vehicle layer against R13 (MFDD, distance; --abs, --fail-circuit)"},
    {"replay", airbrake_cmd_replay, "the HIL node on a virtual clock over a candump log (--expect golden)"},
    {"pedal", airbrake_cmd_pedal, "the pedal frames of a --pedal profile into a CAN log (.log, .asc, .csv)"},
    {"drive", airbrake_cmd_drive, "the pedal frames of a --pedal profile sent live on an interface, every period"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: airbrake COMMAND [options]   (airbrake COMMAND --help)\n\ncommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-10s %s\n", commands[i].name, commands[i].what);
}

int main(int argc, char **argv)
{
    if (argc < 2) { usage(stderr); return 2; }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0) { usage(stdout); return 0; }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(argv[1], commands[i].name) == 0) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "airbrake: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return 2;
}
