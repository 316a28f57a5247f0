/* Subcommands of the airbrake CLI. Each takes argv after the command name
 * (argv[0] is the command itself) and returns the process exit status:
 * 0 ok, 1 the job ran and found a failure (e.g. R13 fail), 2 bad usage/input. */
#ifndef AIRBRAKE_TOOLS_COMMANDS_H
#define AIRBRAKE_TOOLS_COMMANDS_H

int airbrake_cmd_sim(int argc, char **argv);       /* tools/cmd_model.c */
int airbrake_cmd_response(int argc, char **argv);
int airbrake_cmd_study(int argc, char **argv);
int airbrake_cmd_thesis(int argc, char **argv);
int airbrake_cmd_params(int argc, char **argv);
int airbrake_cmd_effects(int argc, char **argv);
int airbrake_cmd_dbc(int argc, char **argv);      /* dbc show | dbc decode (tools/cmd_dbc.c) */
int airbrake_cmd_hil(int argc, char **argv);      /* real-time HIL node (tools/cmd_rt.c) */
int airbrake_cmd_replay(int argc, char **argv);   /* offline replay of the node (tools/cmd_rt.c) */
int airbrake_cmd_pedal(int argc, char **argv);    /* pedal frames of a profile to a log (tools/cmd_pedal.c) */
int airbrake_cmd_drive(int argc, char **argv);    /* the same, sent live on an interface */
int airbrake_cmd_compare(int argc, char **argv);  /* tools/cmd_diag.c */
int airbrake_cmd_diagnose(int argc, char **argv);
int airbrake_cmd_fit(int argc, char **argv);
int airbrake_cmd_synth(int argc, char **argv);
int airbrake_cmd_stop(int argc, char **argv);     /* tools/cmd_stop.c */

#endif
