/* Subcommands of the airbrake CLI. Each takes argv after the command name
 * (argv[0] is the command itself) and returns the process exit status:
 * 0 ok, 1 the job ran and found a failure (e.g. R13 fail), 2 bad usage/input. */
#ifndef AIRBRAKE_TOOLS_COMMANDS_H
#define AIRBRAKE_TOOLS_COMMANDS_H

int airbrake_cmd_dbc(int argc, char **argv);      /* dbc show | dbc decode (tools/cmd_dbc.c) */

#endif
