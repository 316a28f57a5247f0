/* airbrake: command-line front end. One subcommand per job. */
#include <stdio.h>
#include <string.h>

#include "commands.h"

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0) {
        printf("usage: airbrake COMMAND [options]\n");
        return argc < 2 ? 2 : 0;
    }
    if (strcmp(argv[1], "dbc") == 0) {
        return airbrake_cmd_dbc(argc - 1, argv + 1);
    }
    fprintf(stderr, "airbrake: unknown command '%s'\n", argv[1]);
    return 2;
}
