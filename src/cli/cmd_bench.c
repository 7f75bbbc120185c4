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

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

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

/* The timed cases: a scene, and the overrides that make the variant. */
typedef struct BenchCase {
  const char* scene;
  const char* label;
  const char* sets[2];   /* --set overrides ("" none) */
} BenchCase;

static const BenchCase kCases[] = {
    {"base_dry.ini", "base_dry", {"", ""}},
    {"base_dry.ini", "base_dry (tanh)", {"environment.friction_law=tanh", ""}},
    {"base_viscous.ini", "base_viscous", {"", ""}},
    {"corn_snake.ini", "corn_snake", {"", ""}},
    {"corn_snake.ini", "corn_snake (tanh)", {"environment.friction_law=tanh", ""}},
    {"celegans_d.ini", "celegans_d", {"", ""}},
    {"celegans_d.ini", "celegans_d (inertia off)", {"body.inertia=off", ""}},
};
#define NCASES (int)(sizeof kCases / sizeof kCases[0])

static const char* const kBenchScenes[] = {"base_dry.ini", "base_viscous.ini", "corn_snake.ini"};
#define NBENCH (int)(sizeof kBenchScenes / sizeof kBenchScenes[0])

static int load_case(const char* dir, const BenchCase* c, ulsScene* sc) {
  int code = load(dir, c->scene, sc);
  if (code) return code;
  char err[512];
  for (int k = 0; k < 2; ++k) {
    if (!c->sets[k][0]) continue;
    ulStatus st = uls_scene_set(sc, c->sets[k], err, sizeof err);
    if (st == UL_OK) st = uls_scene_finish(sc, err, sizeof err);
    if (st != UL_OK) {
      ul_cli_error(CMD, "%s", err);
      return ul_cli_exit_code(st);
    }
  }
  return UL_EXIT_OK;
}

/* Wall time of `undulab run SCENE --quiet [--set ...] [--engine E]` as a whole process (this
 * program, start-up included), best of repeat; NAN if it cannot be started. */
static double process_wall(const char* dir, const BenchCase* c, const char* engine, int repeat) {
  char exe[4096], scene[1024];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) return NAN;
  exe[n] = '\0';
  snprintf(scene, sizeof scene, "%s/%s", dir, c->scene);
  const char* args[12];
  int na = 0;
  args[na++] = exe;
  args[na++] = "run";
  args[na++] = scene;
  args[na++] = "--quiet";
  for (int k = 0; k < 2; ++k) {
    if (!c->sets[k][0]) continue;
    args[na++] = "--set";
    args[na++] = c->sets[k];
  }
  if (engine) {
    args[na++] = "--engine";
    args[na++] = engine;
  }
  args[na] = NULL;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  double best = INFINITY;
  for (int r = 0; r < repeat; ++r) {
    const double t0 = ul_cli_wall();
    pid_t pid;
    if (posix_spawn(&pid, exe, &fa, NULL, (char* const*)args, environ) != 0) {
      best = NAN;
      break;
    }
    int status = 0;
    if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      best = NAN;
      break;
    }
    best = fmin(best, ul_cli_wall() - t0);
  }
  posix_spawn_file_actions_destroy(&fa);
  return best;
}

static int timings(const char* dir, int repeat) {
  printf("%-26s %-8s %-9s %11s %11s %9s %10s %10s %10s\n", "case", "engine", "method",
         "process[ms]", "in-proc[ms]", "sim [s]", "steps", "f-evals", "jacobians");
  for (int i = 0; i < NCASES; ++i) {
    ulsScene sc;
    int code = load_case(dir, &kCases[i], &sc);
    if (code) return code;
    for (int e = 0; e < ule_engine_count(); ++e) {
      const uleEngine* eng = ule_engine_at(e);
      if (!ule_engine_available(eng, NULL, 0)) continue;
      /* the twins on the base cases only (their cost is in the README's twin sections) */
      if (e > 0 && strstr(kCases[i].label, "celegans")) continue;
      double best = INFINITY;
      ulResult r;
      uleInfo info;
      char err[512] = "";
      for (int k = 0; k < repeat; ++k) {
        const double t0 = ul_cli_wall();
        ulStatus st = uls_scene_run(&sc, eng, NULL, NULL, NULL, NULL, NULL, &r, &info, err, sizeof err);
        if (st != UL_OK) {
          ul_cli_error(CMD, "%s: %s%s%s", kCases[i].label, e ? eng->name : "", e ? ": " : "", err);
          return ul_cli_exit_code(st);
        }
        best = fmin(best, ul_cli_wall() - t0);
      }
      const double proc = process_wall(dir, &kCases[i], e ? eng->name : NULL, repeat);
      printf("%-26s %-8s %-9s %11.2f %11.2f %9.3g %10ld %10ld %10ld\n", kCases[i].label,
             eng->name, e ? "fixed dt" : ul_integrator_name(r.stats.method), 1e3 * proc,
             1e3 * best, sc.params.t_end - 0.0, info.steps, e ? info.steps : r.stats.fevals,
             e ? 0L : r.stats.jacobians);
      fflush(stdout);
    }
  }
  for (int e = 0; e < ule_engine_count(); ++e) {
    char why[512] = "";
    if (!ule_engine_available(ule_engine_at(e), why, sizeof why)) {
      printf("(%s not timed: %s)\n", ule_engine_at(e)->label, why);
    }
  }
  return UL_EXIT_OK;
}

/* The dry scenes: the regularised law against its width, its limit eps -> 0 (Richardson
 * from the two narrowest widths, assuming an error linear in eps, checked by the third),
 * and the exact Coulomb law against that limit. */
static int eps_study(const char* dir) {
  static const double eps[] = {1e-3, 3e-4, 1e-4, 4e-5, 2e-5, 1e-5};
  const int ne = (int)(sizeof eps / sizeof eps[0]);
  static const char* const scenes[] = {"base_dry.ini", "corn_snake.ini"};
  for (int s = 0; s < 2; ++s) {
    ulsScene sc;
    int code = load(dir, scenes[s], &sc);
    if (code) return code;
    ulResult r[16], rc;
    for (int i = 0; i < ne; ++i) {
      ulParams p = sc.params;
      p.friction_law = UL_FRICTION_TANH;
      p.friction_eps = eps[i];
      if ((code = run_native(&p, &r[i])) != 0) return code;
    }
    ulParams p = sc.params;
    p.friction_law = UL_FRICTION_COULOMB;
    if ((code = run_native(&p, &rc)) != 0) return code;
    /* v(eps) = v0 + c eps: v0 from the two narrowest; the same from the next pair */
    double lim[3], chk[3];
    for (int m = 0; m < 3; ++m) {
      const double* v1 = m == 0 ? &r[ne - 2].metrics.speed : m == 1 ? &r[ne - 2].metrics.cot : &r[ne - 2].metrics.power;
      const double* v2 = m == 0 ? &r[ne - 1].metrics.speed : m == 1 ? &r[ne - 1].metrics.cot : &r[ne - 1].metrics.power;
      const double* v3 = m == 0 ? &r[ne - 3].metrics.speed : m == 1 ? &r[ne - 3].metrics.cot : &r[ne - 3].metrics.power;
      const double e1 = eps[ne - 2], e2 = eps[ne - 1], e3 = eps[ne - 3];
      lim[m] = *v2 - (*v1 - *v2) * e2 / (e1 - e2);
      chk[m] = *v1 - (*v3 - *v1) * e1 / (e3 - e1);
    }
    const ulMetrics* c = &rc.metrics;
    printf("%s, window [%g, %g] s, rtol %g: the tanh law against its width, its limit and "
           "the exact law\n", scenes[s], sc.params.t_start, sc.params.t_end, sc.params.rtol);
    printf("  %-22s %14s %14s %14s %9s %9s %9s %9s %9s\n", "law", "speed [m/s]", "COT [J/kg/m]",
           "power [W]", "d speed", "d COT", "d power", "steps", "events");
    for (int i = 0; i < ne; ++i) {
      const ulMetrics* m = &r[i].metrics;
      char label[40];
      snprintf(label, sizeof label, "tanh, eps %.0e m/s", eps[i]);
      printf("  %-22s %14.8g %14.8g %14.8g %8.3f%% %8.3f%% %8.3f%% %9ld %9s\n", label, m->speed,
             m->cot, m->power, 100 * (m->speed / lim[0] - 1), 100 * (m->cot / lim[1] - 1),
             100 * (m->power / lim[2] - 1), r[i].stats.steps, "-");
    }
    printf("  %-22s %14.8g %14.8g %14.8g %8.4f%% %8.4f%% %8.4f%%\n", "tanh, eps -> 0", lim[0],
           lim[1], lim[2], 0.0, 0.0, 0.0);
    printf("  %-22s %14.8g %14.8g %14.8g %8.4f%% %8.4f%% %8.4f%%   (the limit from the next pair)\n",
           "  check", chk[0], chk[1], chk[2], 100 * (chk[0] / lim[0] - 1), 100 * (chk[1] / lim[1] - 1),
           100 * (chk[2] / lim[2] - 1));
    printf("  %-22s %14.8g %14.8g %14.8g %8.4f%% %8.4f%% %8.4f%% %9ld %9ld\n", "coulomb (exact)",
           c->speed, c->cot, c->power, 100 * (c->speed / lim[0] - 1), 100 * (c->cot / lim[1] - 1),
           100 * (c->power / lim[2] - 1), rc.stats.steps, rc.events);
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
          "Without a study: wall time per run (best of N, default 3) as a whole process\n"
          "(`undulab run SCENE --quiet`, start-up included) and in this process, the method\n"
          "that ran, steps, f-evaluations and Jacobians, of every engine that is available\n"
          "(native and the others of `undulab run --help`; the twins on the base cases), on\n"
          "base_dry and corn_snake with both friction laws, base_viscous, and celegans_d with\n"
          "inertia on and off.\n"
          "--eps-study     the dry scenes with the tanh law against its width friction_eps, its\n"
          "                limit eps -> 0 (Richardson, checked by a third width) and the exact\n"
          "                Coulomb law against that limit\n"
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
