/* undulab sweep: runs a grid of scenes (the product of --vary axes over any scene
 * keys) with one or more engines on threads, or across MPI ranks under mpirun, and
 * writes one CSV row per point in grid order. --resume keeps the rows already in the
 * output file. The output does not depend on threads or ranks: a serial run, a
 * threaded run and an MPI run give the same bytes (the runner: sweep_file.c).
 *
 * Exit codes: 0 every point ran (failed points are rows with status=failed, and the
 * summary counts them), 2 bad usage or input, 3 internal failure (I/O, memory), an
 * engine that is not available, or MPI missing under a launcher.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_util.h"
#include "sweep_cli.h"
#include "ul/sweep.h"

#define CMD "sweep"

static void usage(FILE* f) {
  char names[256];
  ule_engine_names(0, names, sizeof names);
  fprintf(f,
          "usage: undulab sweep [SCENE] --vary KEY=SPEC... [--set section.key=value]...\n"
          "                     [--log] [--engines LIST] [--threads N]\n"
          "                     [--out FILE.csv] [--resume] [--quiet] [--count]\n"
          "       mpirun -np K undulab sweep ...   (split the grid across K processes)\n"
          "\n"
          "Runs the scene (default: the built-in base case) at every point of the grid\n"
          "spanned by the --vary axes and writes one CSV row per point, in grid order\n"
          "(the first --vary outermost, the last fastest).\n"
          "\n"
          "options:\n"
          "  --vary KEY=start:stop:count[:log|:lin]   count values from start to stop\n"
          "  --vary KEY=v1,v2,...                     a list (any text the key accepts;\n"
          "                           a per-joint list uses blanks: \"body.stiffness=1 2,4 8\")\n"
          "  --vary K1+K2=SPEC        set several keys to the same value (e.g.\n"
          "                           environment.mu_n+environment.c_n=0.14,3)\n"
          "                           KEY is any scene key (scenes/README.md); repeatable\n"
          "  --set section.key=value  fixed override of the scene, as for `undulab run`\n"
          "  --log                    ranges without :lin/:log are log-spaced\n"
          "  --engines LIST           comma-separated engines, each run at every point\n"
          "                           (default %s; any of: %s)\n"
          "  --threads N              worker threads, 1..1024 (default: online processors; under\n"
          "                           MPI: 1 per process)\n"
          "  --out FILE.csv           write here (default: stdout)\n"
          "  --resume                 keep the rows already in --out, run only the rest;\n"
          "                           the file ends up as a fresh run would write it\n"
          "  --count                  print the number of grid points and exit\n"
          "  --bench-fig4             time the figure-4 study at 1 and 2 threads (= undulab\n"
          "                           figure fig4 --bench; takes --points, --set)\n"
          "  --quiet                  no progress (with ETA) or summary on stderr\n"
          "  -h, --help               this text\n"
          "\n"
          "CSV columns: index, one per --vary axis (its KEY text), status (ok/failed), then\n"
          "per engine E: E.status, E.speed [m/s], E.distance [m], E.lateral [m],\n"
          "E.duration [s], E.cycles, E.cot [J/(kg m)], E.cot_min [J/(kg m)], E.efficiency,\n"
          "E.power [W], E.energy_per_cycle [J], E.work [J], E.dissipated [J],\n"
          "E.diss_friction [J], E.diss_damping [J], E.delta_u [J], E.residual, E.mode,\n"
          "E.steps; last the message (why a point failed). Numbers use %%.17g; a point that\n"
          "fails is recorded and the sweep goes on. Threads and MPI ranks do not change\n"
          "a single byte of the output.\n"
          "\n"
          "A SIGINT or SIGTERM stops the sweep at a row boundary: every finished row is in\n"
          "--out (under mpirun too: rows reach rank 0's file as they finish), and --resume\n"
          "completes the file to the bytes of an uninterrupted run. At most %ld grid points.\n"
          "\n"
          "exit codes: 0 the grid ran (see the summary for failed points), 2 bad usage or\n"
          "input (also a grid over the limit, an --out that cannot be created), 3 internal\n"
          "failure (a write error, memory), an engine or MPI not available, 130/143\n"
          "interrupted (128 + SIGINT/SIGTERM)\n",
          ule_engine_at(0)->name, names, UL_CLI_MAX_POINTS);
}

typedef struct Varies {
  const char* v[ULW_MAX_AXES];
  int n;
} Varies;

static int take_vary(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  Varies* va = target;
  if (va->n == ULW_MAX_AXES) {
    ul_cli_error(cmd, "at most %d --vary axes", ULW_MAX_AXES);
    return -1;
  }
  va->v[va->n++] = v;
  return 0;
}

static int take_threads(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  long t = 0;
  if (ul_cli_parse_long(v, 1, 1024, &t) != 0) {
    ul_cli_error(cmd, "--threads: expected an integer 1..1024 (leave it out for all processors), "
                 "got '%s'", v);
    return -1;
  }
  *(int*)target = (int)t;
  return 0;
}

/* --bench-fig4: the figure-4 study timed at 1 and 2 threads, `undulab figure fig4 --bench`
 * with the other arguments. */
static int bench_fig4(int argc, char** argv) {
  char* fargv[3 + UL_CLI_MAX_SETS * 2 + 8];
  int fargc = 0;
  fargv[fargc++] = (char*)"figure";
  fargv[fargc++] = (char*)"fig4";
  fargv[fargc++] = (char*)"--bench";
  for (int k = 1; k < argc && fargc < (int)(sizeof fargv / sizeof fargv[0]) - 1; ++k) {
    if (strcmp(argv[k], "--bench-fig4") != 0) fargv[fargc++] = argv[k];
  }
  fargv[fargc] = NULL;
  return ul_cli_command(fargc, fargv);
}

static int sweep_main(int argc, char** argv) {
  /* --bench-fig4 hands every other argument to the figure command (--points, ...) */
  for (int i = 1; i < argc && strcmp(argv[i], "--") != 0; ++i) {
    if (strcmp(argv[i], "--bench-fig4") == 0) return bench_fig4(argc, argv);
  }
  ulCliSceneArgs sa;
  memset(&sa, 0, sizeof sa);
  Varies va;
  va.n = 0;
  const char* out_path = NULL;
  const char* engines = ule_engine_at(0)->name;
  int threads = -1, resume = 0, quiet = 0, log_default = 0, count_only = 0;
  const ulCliOpt opts[] = {
      {"--resume", UL_OPT_FLAG, &resume, NULL},
      {"--quiet", UL_OPT_FLAG, &quiet, NULL},
      {"--log", UL_OPT_FLAG, &log_default, NULL},
      {"--count", UL_OPT_FLAG, &count_only, NULL},
      {"--set", UL_OPT_SET, &sa, NULL},
      {"--vary", UL_OPT_CALL, &va, take_vary},
      {"--out", UL_OPT_TEXT, &out_path, NULL},
      {"--engines", UL_OPT_TEXT, &engines, NULL},
      {"--threads", UL_OPT_CALL, &threads, take_threads},
  };
  int rc = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]),
                        ul_cli_scene_path, &sa);
  if (rc == UL_CLI_HELP) {
    if (ul_cli_mpi_rank() == 0) usage(stdout);
    return UL_EXIT_OK;
  }
  if (rc != UL_EXIT_OK) return rc;
  if (resume && !out_path) {
    ul_cli_error(CMD, "--resume needs --out FILE.csv");
    return UL_EXIT_USAGE;
  }
  if (threads < 0) threads = ul_cli_mpi_size() > 1 ? 1 : 0;

  /* The base scene: file + --set, not finished (each point finishes its own copy). */
  ulsScene* base = malloc(sizeof *base);
  ulwPlan* plan = malloc(sizeof *plan);
  char err[1024] = "";
  if (!base || !plan) {
    free(base);
    free(plan);
    ul_cli_error(CMD, "out of memory");
    return UL_EXIT_NUMERIC;
  }
  rc = ul_cli_scene_load(CMD, &sa, base);
  if (rc != UL_EXIT_OK) {
    free(base);
    free(plan);
    return rc;
  }
  ulw_plan_init(plan, base);
  free(base);
  ulStatus st = UL_OK;
  for (int k = 0; st == UL_OK && k < va.n; ++k) {
    st = ulw_plan_add_axis(plan, va.v[k], log_default, err, sizeof err);
  }
  if (st == UL_OK) st = ulw_plan_engines(plan, engines, err, sizeof err);
  if (st == UL_OK) st = ulw_plan_check(plan, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    rc = (st == UL_ERR_NOMEM || st == UL_ERR_BACKEND) ? UL_EXIT_NUMERIC : UL_EXIT_USAGE;
    goto done;
  }
  if (count_only) {
    if (ul_cli_mpi_rank() == 0) printf("%zu\n", ulw_plan_total(plan));
    goto done;
  }
  {
    ulCliSweepOpts o = {threads, resume, quiet, "undulab sweep"};
    rc = ul_cli_sweep_file(CMD, plan, out_path, &o, NULL);
  }
done:
  ulw_plan_destroy(plan);
  free(plan);
  return rc;
}

int ul_cmd_sweep(int argc, char** argv) {
  int rc = ul_cli_mpi_begin(CMD, &argc, &argv);
  if (rc != UL_EXIT_OK) return rc;
  rc = sweep_main(argc, argv);
  ul_cli_mpi_end();
  return rc;
}
