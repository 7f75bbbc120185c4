/* undulab: entry point. Dispatches to the subcommands listed in kCommands. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

typedef struct Command {
  const char* name;
  int (*fn)(int argc, char** argv);
  const char* summary;
} Command;

/* One line per subcommand; keep in the order shown by --help. */
static const Command kCommands[] = {
  {"run", ul_cmd_run, "run one scene with one engine and print speed, COT, power, energy balance"},
  {"bench", ul_cmd_bench, "time the native engine (and others when built) on the reference scenes"},
  {"render", ul_cmd_render, "draw a run off-screen: PNG frames, an MP4 video, a strobe figure"},
  {"compare", ul_cmd_compare, "run engines on the same scene(s), report discrepancies, check tolerances"},
  {"sweep", ul_cmd_sweep, "run a grid of scenes (any keys, threads, MPI) into one CSV"},
  {"figure", ul_cmd_figure, "plot the paper's figures 4-9 (COT, efficiency vs length and mass)"},
};

int ul_cli_exit_code(ulStatus s) {
  switch (s) {
    case UL_OK: return UL_EXIT_OK;
    case UL_ERR_ARG: case UL_ERR_IO: case UL_ERR_PARSE: case UL_ERR_RANGE: return UL_EXIT_USAGE;
    default: return UL_EXIT_NUMERIC;
  }
}

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab COMMAND [ARGS...]\n"
          "\n"
          "undulab runs the reduced model of lateral undulatory locomotion of Yaqoob, Porfiri\n"
          "& Pugno (2025) natively and (where built) in a Bullet btMultiBody twin.\n"
          "\n"
          "commands:\n");
  for (size_t i = 0; i < sizeof kCommands / sizeof kCommands[0]; ++i) {
    fprintf(f, "  %-8s %s\n", kCommands[i].name, kCommands[i].summary);
  }
  fprintf(f,
          "\n"
          "'undulab COMMAND --help' describes a command. Exit codes: 0 ok, 1 outside\n"
          "tolerance, 2 bad usage or input, 3 numeric or internal failure.\n");
}

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return UL_EXIT_USAGE;
  }
  if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (strcmp(argv[1], "--version") == 0) {
    printf("undulab 0.1.0\n");
    return UL_EXIT_OK;
  }
  for (size_t i = 0; i < sizeof kCommands / sizeof kCommands[0]; ++i) {
    if (strcmp(argv[1], kCommands[i].name) == 0) return kCommands[i].fn(argc - 1, argv + 1);
  }
  fprintf(stderr, "undulab: unknown command '%s' (try 'undulab --help')\n", argv[1]);
  return UL_EXIT_USAGE;
}
