/* undulab bench: speed figures and the studies behind the defaults.
 *
 *   undulab bench [--repeat N] [--scenes DIR]   wall time per run and steps per second of
 *                                              every engine of the registry that is
 *                                              available, on the base cases and the corn snake
 *   undulab bench --eps-study                   dry friction: metrics against the width of
 *                                              the regularised sgn (environment.friction_eps)
 *   undulab bench --window-study                how the measuring window moves the paper's
 *                                              section 3 numbers
 *   undulab bench --rtol-study                  metrics and residual against run.rtol
 * Timings go to stdout as a table; nothing here is used by tests.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "cli_util.h"
#include "ul/engine.h"
#include "ul/scene.h"

#define CMD "bench"

#ifndef UL_SCENES_DIR
#define UL_SCENES_DIR "scenes"
#endif

static int load(const char* dir, const char* name, ulsScene* sc) {
  char path[1024], err[512];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  ulStatus st = uls_scene_load(path, sc, err, sizeof err);
  if (st == UL_OK) st = uls_scene_finish(sc, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    return ul_cli_exit_code(st);
  }
  return UL_EXIT_OK;
}

static int run_native(const ulParams* p, ulResult* r) {
  char err[512];
  ulStatus st = ul_run(p, NULL, NULL, NULL, r, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    return ul_cli_exit_code(st);
  }
  return UL_EXIT_OK;
}

static const char* const kBenchScenes[] = {"base_dry.ini", "base_viscous.ini", "corn_snake.ini"};
#define NBENCH (int)(sizeof kBenchScenes / sizeof kBenchScenes[0])

static int timings(const char* dir, int repeat) {
  printf("%-18s %-8s %10s %10s %12s %12s %14s\n", "scene", "engine", "sim [s]", "wall [ms]",
         "steps", "steps/s", "wall/sim-s [ms]");
  for (int i = 0; i < NBENCH; ++i) {
    ulsScene sc;
    int code = load(dir, kBenchScenes[i], &sc);
    if (code) return code;
    const double sim = sc.params.t_end;
    for (int e = 0; e < ule_engine_count(); ++e) {
      const uleEngine* eng = ule_engine_at(e);
      if (!ule_engine_available(eng, NULL, 0)) continue;
      double best = INFINITY;
      ulResult r;
      uleInfo info;
      char err[512] = "";
      for (int k = 0; k < repeat; ++k) {
        const double t0 = ul_cli_wall();
        ulStatus st = uls_scene_run(&sc, eng, NULL, NULL, NULL, NULL, NULL, &r, &info, err, sizeof err);
        if (st != UL_OK) {
          ul_cli_error(CMD, "%s%s%s", e ? eng->name : "", e ? ": " : "", err);
          return ul_cli_exit_code(st);
        }
        best = fmin(best, ul_cli_wall() - t0);
      }
      const long steps = info.steps;
      printf("%-18s %-8s %10.3g %10.2f %12ld %12.3g %14.3g\n", kBenchScenes[i], eng->name, sim,
             1e3 * best, steps, (double)steps / best, 1e3 * best / sim);
    }
    fflush(stdout);
  }
  for (int e = 0; e < ule_engine_count(); ++e) {
    char why[512] = "";
    if (!ule_engine_available(ule_engine_at(e), why, sizeof why)) {
      printf("(%s not timed: %s)\n", ule_engine_at(e)->label, why);
    }
  }
  return UL_EXIT_OK;
}

/* Metrics of the dry scenes against friction_eps, relative to the narrowest width. */
static int eps_study(const char* dir) {
  static const double eps[] = {1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5};
  const int ne = (int)(sizeof eps / sizeof eps[0]);
  static const char* const scenes[] = {"base_dry.ini", "corn_snake.ini"};
  for (int s = 0; s < 2; ++s) {
    ulsScene sc;
    int code = load(dir, scenes[s], &sc);
    if (code) return code;
    ulResult r[16];
    for (int i = 0; i < ne; ++i) {
      ulParams p = sc.params;
      p.friction_eps = eps[i];
      if ((code = run_native(&p, &r[i])) != 0) return code;
    }
    const ulMetrics* ref = &r[ne - 1].metrics;
    printf("%s, window [%g, %g] s; changes relative to friction_eps = %g m/s\n", scenes[s],
           sc.params.t_start, sc.params.t_end, eps[ne - 1]);
    printf("  %-10s %12s %12s %12s %9s %9s %9s %9s\n", "eps [m/s]", "speed [m/s]", "COT [J/kg/m]",
           "power [W]", "d speed", "d COT", "d power", "steps");
    for (int i = 0; i < ne; ++i) {
      const ulMetrics* m = &r[i].metrics;
      printf("  %-10.0e %12.7g %12.7g %12.7g %8.3f%% %8.3f%% %8.3f%% %9ld\n", eps[i], m->speed,
             m->cot, m->power, 100 * (m->speed / ref->speed - 1), 100 * (m->cot / ref->cot - 1),
             100 * (m->power / ref->power - 1), r[i].stats.steps);
    }
    fflush(stdout);
  }
  return UL_EXIT_OK;
}

/* Speed and power of the section 3 cases for several windows from rest, and the
 * periodic steady state. */
static int window_study(const char* dir) {
  static const char* const scenes[] = {"corn_snake.ini", "celegans_a.ini", "celegans_d.ini"};
  static const double ends[] = {1, 2, 5, 10, 20, 40};
  for (int s = 0; s < 3; ++s) {
    ulsScene sc;
    int code = load(dir, scenes[s], &sc);
    if (code) return code;
    const ulsEntry* ev = uls_scene_expect(&sc, "speed");
    const ulsEntry* ep = uls_scene_expect(&sc, "power");
    printf("%s (paper: speed %g m/s, power %g W)\n", scenes[s], ev ? ev->value : NAN,
           ep ? ep->value : NAN);
    printf("  %-22s %13s %13s %13s %13s\n", "window", "speed [m/s]", "power [W]", "E/cycle [J]",
           "COT [J/kg/m]");
    for (int i = 0; i < (int)(sizeof ends / sizeof ends[0]); ++i) {
      ulParams p = sc.params;
      p.protocol = UL_PROTOCOL_WINDOW;
      p.t_start = 0;
      p.t_end = ends[i];
      ulResult r;
      if ((code = run_native(&p, &r)) != 0) return code;
      char label[64];
      snprintf(label, sizeof label, "[0, %g] s", ends[i]);
      printf("  %-22s %13.5g %13.5g %13.5g %13.5g\n", label, r.metrics.speed, r.metrics.power,
             r.metrics.energy_per_cycle, r.metrics.cot);
    }
    ulParams p = sc.params;
    p.protocol = UL_PROTOCOL_PERIODIC;
    ulResult r;
    if ((code = run_native(&p, &r)) != 0) return code;
    char label[64];
    snprintf(label, sizeof label, "periodic [%.4g, %.4g] s", r.metrics.t0, r.metrics.t1);
    printf("  %-22s %13.5g %13.5g %13.5g %13.5g\n", label, r.metrics.speed, r.metrics.power,
           r.metrics.energy_per_cycle, r.metrics.cot);
    fflush(stdout);
  }
  return UL_EXIT_OK;
}

static int rtol_study(const char* dir) {
  static const double rtol[] = {1e-5, 1e-6, 1e-7, 1e-8};
  for (int s = 0; s < NBENCH; ++s) {
    ulsScene sc;
    int code = load(dir, kBenchScenes[s], &sc);
    if (code) return code;
    printf("%s\n  %-8s %14s %14s %14s %10s %10s %10s\n", kBenchScenes[s], "rtol", "speed [m/s]",
           "COT [J/kg/m]", "power [W]", "residual", "steps", "wall [ms]");
    for (int i = 0; i < 4; ++i) {
      ulParams p = sc.params;
      p.rtol = rtol[i];
      ulResult r;
      const double t0 = ul_cli_wall();
      if ((code = run_native(&p, &r)) != 0) return code;
      printf("  %-8.0e %14.9g %14.9g %14.9g %10.2e %10ld %10.1f\n", rtol[i], r.metrics.speed,
             r.metrics.cot, r.metrics.power, r.metrics.residual, r.stats.steps,
             1e3 * (ul_cli_wall() - t0));
    }
    fflush(stdout);
  }
  return UL_EXIT_OK;
}

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab bench [--repeat N] [--scenes DIR]\n"
          "       undulab bench --eps-study | --window-study | --rtol-study [--scenes DIR]\n"
          "\n"
          "Without a study: wall time per run (best of N, default 3), steps, steps per second\n"
          "and wall time per simulated second of every engine that is available (native and\n"
          "the others of `undulab run --help`), on scenes/base_dry.ini, base_viscous.ini and\n"
          "corn_snake.ini.\n"
          "--eps-study     speed, COT and power of the dry scenes against friction_eps\n"
          "--window-study  the section 3 cases over windows [0, T] and the periodic protocol\n"
          "--rtol-study    metrics, energy-balance residual and cost against run.rtol\n"
          "--scenes DIR    where the scene files are (default: %s)\n"
          "Exit codes: 0 ok, 2 bad usage or input, 3 numeric failure.\n",
          UL_SCENES_DIR);
}

static int take_repeat(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  long n = 0;
  if (ul_cli_parse_long(v, 1, 1000, &n) != 0) {
    ul_cli_error(cmd, "--repeat must be an integer in [1, 1000] (got '%s')", v);
    return -1;
  }
  *(int*)target = (int)n;
  return 0;
}

int ul_cmd_bench(int argc, char** argv) {
  const char* dir = UL_SCENES_DIR;
  int repeat = 3, eps = 0, window = 0, rtol = 0;
  const ulCliOpt opts[] = {
      {"--eps-study", UL_OPT_FLAG, &eps, NULL},
      {"--window-study", UL_OPT_FLAG, &window, NULL},
      {"--rtol-study", UL_OPT_FLAG, &rtol, NULL},
      {"--scenes", UL_OPT_TEXT, &dir, NULL},
      {"--repeat", UL_OPT_CALL, &repeat, take_repeat},
  };
  int code = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), NULL, NULL);
  if (code == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (code != UL_EXIT_OK) return code;
  /* the last study named wins, as before */
  for (int i = argc - 1; i > 0; --i) {
    if (strcmp(argv[i], "--eps-study") == 0) return eps_study(dir);
    if (strcmp(argv[i], "--window-study") == 0) return window_study(dir);
    if (strcmp(argv[i], "--rtol-study") == 0) return rtol_study(dir);
  }
  return timings(dir, repeat);
}
