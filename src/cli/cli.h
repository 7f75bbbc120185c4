/* undulab command-line program: shared declarations of the subcommands.
 * Only this folder decides exit codes (UL_EXIT_*); libraries return ulStatus. */
#ifndef UL_CLI_H
#define UL_CLI_H

#include "ul/core.h"

enum {
  UL_EXIT_OK = 0,        /* success */
  UL_EXIT_TOLERANCE = 1, /* a comparison is outside tolerance */
  UL_EXIT_USAGE = 2,     /* bad usage or bad input */
  UL_EXIT_NUMERIC = 3    /* numeric or internal failure */
};

/* Maps a library status to the program's exit code. */
int ul_cli_exit_code(ulStatus s);

/* Subcommands: argv[0] is the subcommand name. Each prints its own --help. */
int ul_cmd_run(int argc, char** argv);
int ul_cmd_bench(int argc, char** argv);
int ul_cmd_render(int argc, char** argv);
int ul_cmd_compare(int argc, char** argv);
int ul_cmd_sweep(int argc, char** argv);
int ul_cmd_figure(int argc, char** argv);

#endif
