/* undulab command-line program: shared declarations of the subcommands.
 * Only this folder decides exit codes (UL_EXIT_*); libraries return ulStatus.
 *
 * Commands that run the native engine (run, bench, compare, sweep) are linked into
 * both programs, the static front end `undulab` and the full program `undulab-full`
 * (optimize into the full program only); the heavy ones (render, figure) are command
 * modules, shared objects that the full program opens with dlopen when they are asked
 * for (ul_cli_command), and that the front end hands over for (main.c). */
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

/* Subcommands linked into undulab: argv[0] is the subcommand name. Each prints its own
 * --help. */
int ul_cmd_run(int argc, char** argv);
int ul_cmd_bench(int argc, char** argv);
int ul_cmd_compare(int argc, char** argv);
int ul_cmd_sweep(int argc, char** argv);
int ul_cmd_optimize(int argc, char** argv);

/* Runs subcommand argv[0] by name, whether linked in or a command module (main.c).
 * A command module that cannot be opened: message, UL_EXIT_NUMERIC. */
int ul_cli_command(int argc, char** argv);

/* The entry point every command module exports (UL_CLI_MODULE_SYMBOL). */
typedef int (*ulCliCommandFn)(int argc, char** argv);
#define UL_CLI_MODULE_SYMBOL "undulab_command"

#endif
