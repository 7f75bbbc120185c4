/* undulab: entry point. Dispatches to the subcommands listed in kCommands: the ones
 * linked in, or a command module opened on demand (render, figure: OSMesa, FFmpeg,
 * PLplot stay out of every other command's process).
 *
 * Built twice (README "Start-up and modules"): as the full program (undulab-full,
 * dynamic, opens the modules), and with UL_FRONT_END as `undulab`, a static front end
 * that runs the commands needing no module itself and hands the process over to the
 * full program (execv, the same argv and environment) at the first module open: the
 * one decision point is the registry's module loader (ule_module_handover), reached
 * when a command resolves its engines after parsing its options and loading its scenes,
 * before it writes anything; at dispatch for the command modules and optimize (NLopt
 * has no static library); at the start of sweep under an MPI launcher. */
#define _GNU_SOURCE /* realpath */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_util.h" /* UL_SCENES_DIR */
#include "ul/engine.h"
#include "ul/version.h"

typedef struct Command {
  const char* name;
  int (*fn)(int argc, char** argv); /* linked in, or NULL: */
  const char* module;               /* the command module exporting UL_CLI_MODULE_SYMBOL */
  const char* summary;
} Command;

#ifdef UL_FRONT_END
/* optimize needs NLopt, which has no static library: the full program runs it */
#define OPTIMIZE_FN NULL
#define OPTIMIZE_MODULE UL_MODULE_OPTIMIZE
#else
#define OPTIMIZE_FN ul_cmd_optimize
#define OPTIMIZE_MODULE NULL
#endif

/* One line per subcommand; keep in the order shown by --help. */
static const Command kCommands[] = {
  {"run", ul_cmd_run, NULL, "run one scene with one engine and print speed, COT, power, energy balance"},
  {"bench", ul_cmd_bench, NULL, "time the native engine (and others when built) on the reference scenes"},
  {"render", NULL, UL_MODULE_RENDER, "draw a run off-screen: PNG frames, an MP4 video, a strobe figure"},
  {"compare", ul_cmd_compare, NULL, "run engines on the same scene(s), report discrepancies, check tolerances"},
  {"sweep", ul_cmd_sweep, NULL, "run a grid of scenes (any keys, threads, MPI) into one CSV"},
  {"optimize", OPTIMIZE_FN, OPTIMIZE_MODULE, "minimise a metric or fit targets over scene keys (NLopt)"},
  {"figure", NULL, UL_MODULE_FIGURE, "plot the paper's figures 4-9 (COT, efficiency vs length and mass)"},
};

int ul_cli_command(int argc, char** argv) {
  for (size_t i = 0; i < sizeof kCommands / sizeof kCommands[0]; ++i) {
    const Command* c = &kCommands[i];
    if (strcmp(argv[0], c->name) != 0) continue;
    if (c->fn) return c->fn(argc, argv);
    char err[1024] = "";
    void* h = ule_module_open(c->module, 0, err, sizeof err);
    void* sym = h ? ule_module_symbol(h, c->module, UL_CLI_MODULE_SYMBOL, err, sizeof err) : NULL;
    if (!sym) {
      fprintf(stderr, "undulab %s: this command is not available: %s\n", c->name, err);
      return UL_EXIT_NUMERIC;
    }
    ulCliCommandFn fn;
    memcpy(&fn, &sym, sizeof fn); /* dlsym returns data pointers; POSIX allows this */
    return fn(argc, argv);
  }
  fprintf(stderr, "undulab: unknown command '%s' (try 'undulab --help')\n", argv[0]);
  return UL_EXIT_USAGE;
}

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab COMMAND [ARGS...]\n"
          "\n"
          "undulab runs the reduced model of lateral undulatory locomotion of Yaqoob, Porfiri\n"
          "& Pugno (2025) natively and (where built) in other engines:");
  for (int i = 1; i < ule_engine_count(); ++i) {
    fprintf(f, "%s %s", i > 1 ? "," : "", ule_engine_at(i)->label);
  }
  fprintf(f,
          ".\n"
          "\n"
          "commands:\n");
  for (size_t i = 0; i < sizeof kCommands / sizeof kCommands[0]; ++i) {
    fprintf(f, "  %-8s %s\n", kCommands[i].name, kCommands[i].summary);
  }
  fprintf(f,
          "\n"
          "'undulab COMMAND --help' describes a command, 'undulab --version' prints the\n"
          "version. A SCENE is a scene file or the name of a shipped scene (corn_snake for\n"
          "corn_snake.ini in %s).\n"
          "Exit codes: 0 ok, 1 outside tolerance, 2 bad usage or input, 3 numeric or\n"
          "internal failure.\n", UL_SCENES_DIR);
}

/* A closed standard descriptor (`>&-`) is reopened on /dev/null for reading, so that the
 * first file the command opens cannot become "stdout", and writes to it fail (EBADF) and are
 * reported instead of going nowhere. */
static void guard_std_fds(void) {
  for (int fd = 0; fd <= 2; ++fd) {
    if (fcntl(fd, F_GETFD) != -1 || errno != EBADF) continue;
    int n = open("/dev/null", O_RDONLY);
    if (n >= 0 && n != fd) {
      dup2(n, fd);
      close(n);
    }
  }
}

/* The command's exit code, or UL_EXIT_NUMERIC if its stdout could not be written (a full
 * disk, a closed descriptor): every command's output is checked here, once. */
static int finish(const char* cmd, int rc) {
  return rc == UL_EXIT_OK ? ul_cli_stdout_check(cmd) : rc;
}

#ifdef UL_FRONT_END
static char** g_argv; /* main's, for the hand-over */

/* ule_module_handover: replaces this process by the full program with the same argv
 * (argv[0] as given) and environment. Returns only if it cannot, with the reason in err. */
static void hand_over(const char* module, char* err, size_t err_sz) {
  (void)module;
  char full[3 * PATH_MAX];
  if (ul_cli_full_program(full, sizeof full) != 0) {
    snprintf(err, err_sz, "this undulab (the static front end) opens no modules, and the full "
             "program that does is missing: %s", full);
    return;
  }
  char self[PATH_MAX], target[PATH_MAX];
  if (realpath("/proc/self/exe", self) && realpath(full, target) && strcmp(self, target) == 0) {
    snprintf(err, err_sz, "%s is this program, not the full program", full);
    return;
  }
  execv(full, g_argv);
  snprintf(err, err_sz, "cannot run the full program %s: %s", full, strerror(errno));
}
#endif

int main(int argc, char** argv) {
  guard_std_fds();
#ifdef UL_FRONT_END
  g_argv = argv;
  ule_module_handover(hand_over);
#endif
  if (argc < 2) {
    usage(stderr);
    return UL_EXIT_USAGE;
  }
  if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
    usage(stdout);
    return finish("help", UL_EXIT_OK);
  }
  if (strcmp(argv[1], "--version") == 0) {
    printf("undulab %s\n", UL_VERSION_STRING);
    return finish("version", UL_EXIT_OK);
  }
  int rc = ul_cli_command(argc - 1, argv + 1);
  return finish(argv[1], rc);
}
