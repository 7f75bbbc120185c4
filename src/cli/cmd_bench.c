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
 *   undulab bench --links-study [--repeat N]    cost against the number of links (N = 3 ... 128)
 *                                              on the base viscous scene, with the default method
 *                                              and with ros34pw2 throughout; the light filament
 *   undulab bench --inertia-study               body.inertia on/off on every viscous scene, and
 *                                              inertia on with M -> 0 against inertia off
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
  const char* twin;      /* the engines besides native that run it: NULL every one, "" none,
                            else one engine's name */
} BenchCase;

/* The twins on the base cases; the Bullet twin, whose cost targets cover every shipped
 * scene (issue 11), also on celegans_d and the light filament (the stiff viscous bodies;
 * with inertia, as the twin has) */
static const BenchCase kCases[] = {
    {"base_dry.ini", "base_dry", {"", ""}, NULL},
    {"base_dry.ini", "base_dry (tanh)", {"environment.friction_law=tanh", ""}, NULL},
    {"base_viscous.ini", "base_viscous", {"", ""}, NULL},
    {"corn_snake.ini", "corn_snake", {"", ""}, NULL},
    {"corn_snake.ini", "corn_snake (tanh)", {"environment.friction_law=tanh", ""}, NULL},
    {"celegans_d.ini", "celegans_d", {"", ""}, "bullet"},
    {"celegans_d.ini", "celegans_d (inertia off)", {"body.inertia=off", ""}, ""},
    {"light_filament.ini", "light_filament", {"", ""}, "bullet"},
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

/* Wall time of `undulab run SCENE --quiet [--set ...] [--engine E]` as a whole process (the
 * program people run, the front end, start-up and any hand-over included), best of repeat;
 * NAN if it cannot be started. */
static double process_wall(const char* dir, const BenchCase* c, const char* engine, const char* extra_set,
                           int repeat) {
  char exe[4096], scene[1024];
  ul_cli_front_end(exe, sizeof exe);
  if (!exe[0]) return NAN;
  snprintf(scene, sizeof scene, "%s/%s", dir, c->scene);
  const char* args[14];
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
  if (extra_set && extra_set[0]) {
    args[na++] = "--set";
    args[na++] = extra_set;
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

/* The variant of engine eng whose native partner is the case's own dry law (the Bullet
 * twin's contact mode on an exact-law case: its true stiction is compared with the exact
 * law, applied friction with the tanh law): the value of its variant key into variant,
 * and the assignment NAME.KEY=VALUE into set; both "" where the scene's own options
 * already pair with its law, the medium is viscous or the engine has no variants. */
static void partner_variant(const ulsScene* sc, const uleEngine* eng, char* variant, size_t variant_sz,
                            char* set, size_t set_sz) {
  variant[0] = set[0] = '\0';
  if (!eng->variant_key || !eng->native_law || sc->params.env == UL_ENV_VISCOUS) return;
  uleOptionsBlock opts;
  if (uls_scene_engine_options(sc, eng, NULL, &opts, NULL, 0) != UL_OK) return;
  if (eng->native_law(&opts) == sc->params.friction_law) return;
  for (int k = 0; k < eng->n_keys; ++k) {
    const uleKey* key = &eng->keys[k];
    if (strcmp(key->name, eng->variant_key) != 0 || !key->choices) continue;
    for (int c = 0; key->choices[c]; ++c) {
      if (uls_scene_engine_options(sc, eng, key->choices[c], &opts, NULL, 0) == UL_OK &&
          eng->native_law(&opts) == sc->params.friction_law) {
        snprintf(variant, variant_sz, "%s", key->choices[c]);
        snprintf(set, set_sz, "%s.%s=%s", eng->name, key->name, key->choices[c]);
        return;
      }
    }
  }
}

static int timings(const char* dir, int repeat) {
  /* every engine resolved before anything is printed: the static front end hands over
     to the full program here as soon as one needs a module */
  for (int e = 0; e < ule_engine_count(); ++e) (void)ule_engine_available(ule_engine_at(e), NULL, 0);
  printf("%-26s %-15s %-9s %11s %11s %9s %10s %10s %10s %9s\n", "case", "engine", "method",
         "process[ms]", "in-proc[ms]", "sim [s]", "steps", "f-evals", "jacobians", "x native");
  for (int i = 0; i < NCASES; ++i) {
    ulsScene sc;
    int code = load_case(dir, &kCases[i], &sc);
    if (code) return code;
    double native_best = NAN; /* in process: the ratios of the twins' column "x native" */
    for (int e = 0; e < ule_engine_count(); ++e) {
      const uleEngine* eng = ule_engine_at(e);
      if (!ule_engine_available(eng, NULL, 0)) continue;
      if (e > 0 && kCases[i].twin && strcmp(kCases[i].twin, eng->name) != 0) continue;
      double best = INFINITY;
      ulResult r;
      uleInfo info;
      char err[512] = "", variant[64], set[160], label[96];
      partner_variant(&sc, eng, variant, sizeof variant, set, sizeof set);
      snprintf(label, sizeof label, "%s%s%s", eng->name, variant[0] ? ":" : "", variant);
      for (int k = 0; k < repeat; ++k) {
        const double t0 = ul_cli_wall();
        ulStatus st = uls_scene_run(&sc, eng, variant[0] ? variant : NULL, NULL, NULL, NULL, NULL, &r, &info, err,
                                    sizeof err);
        if (st != UL_OK) {
          ul_cli_error(CMD, "%s: %s%s%s", kCases[i].label, e ? eng->name : "", e ? ": " : "", err);
          return ul_cli_exit_code(st);
        }
        best = fmin(best, ul_cli_wall() - t0);
      }
      const double proc = process_wall(dir, &kCases[i], e ? eng->name : NULL, set, repeat);
      if (e == 0) native_best = best;
      /* a twin's method: its fixed step, or an adaptive integrator (the Bullet twin's core
         stepper reports dt 0) */
      const char* method = e ? (info.dt > 0.0 ? "fixed dt" : "adaptive") : ul_integrator_name(r.stats.method);
      printf("%-26s %-15s %-9s %11.2f %11.2f %9.3g %10ld %10ld %10ld %9.3g\n", kCases[i].label,
             label, method, 1e3 * proc, 1e3 * best, sc.params.t_end - 0.0, info.steps,
             e ? (r.stats.fevals > 0 ? r.stats.fevals : info.steps) : r.stats.fevals,
             e ? 0L : r.stats.jacobians, best / native_best);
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
      /* RODAS4 at run.rtol itself, not auto's 100 run.rtol: the limit is extrapolated
         from differences of ~1e-5 */
      p.integrator = UL_INTEGRATOR_RODAS4;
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

/* ---- the links study (issue 18) ------------------------------------------------------ */

/* Best of `repeat` runs of p: the result of the last, the shortest wall time and the
 * shortest processor time (s; clock(): on a shared machine the processor time of the run
 * is the steadier measure, the wall time counts the other processes too). cpu may be NULL. */
static int run_best(const ulParams* p, int repeat, ulResult* r, double* wall, double* cpu) {
  *wall = INFINITY;
  if (cpu) *cpu = INFINITY;
  for (int k = 0; k < repeat; ++k) {
    const double t0 = ul_cli_wall();
    const clock_t c0 = clock();
    const int code = run_native(p, r);
    if (code) return code;
    const clock_t c1 = clock();
    *wall = fmin(*wall, ul_cli_wall() - t0);
    if (cpu) *cpu = fmin(*cpu, (double)(c1 - c0) / CLOCKS_PER_SEC);
  }
  return UL_EXIT_OK;
}

static const int kLinks[] = {3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128};
#define NLINKS (int)(sizeof kLinks / sizeof kLinks[0])

/* Steps, evaluations, W factorisations and wall time of base_viscous over [0, 2] s for
 * N = 3 ... 128, with run.integrator as the scene says (auto) and with ros34pw2 forced at
 * every N (one method throughout: the fair measure of the cost per step); the ratio of the
 * time per step to that at N = 3 against the target 2 N / 3 of issue 18. Then the light
 * filament of issue 18 over its [0, 15] s, with inertia on (target < 10 s) and off. */
static int links_study(const char* dir, int repeat) {
  ulsScene sc;
  int code = load(dir, "base_viscous.ini", &sc);
  if (code) return code;
  for (int m = 0; m < 2; ++m) {
    const int forced = (m == 1);
    printf("base_viscous.ini, window [0, 2] s, run.integrator = %s, best of %d\n",
           forced ? "ros34pw2 at every N" : "the scene's (auto: the method chosen per run)",
           repeat);
    printf("| N | method | steps | rejected | f-evals | W / Jacobians | wall per run [ms] | "
           "cpu per run [ms] | cpu per step [us] | per step / N = 3 | target 2N/3 |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    double per_step3 = 0.0;
    for (int i = 0; i < NLINKS; ++i) {
      ulParams p = sc.params;
      p.nlink = kLinks[i];
      p.protocol = UL_PROTOCOL_WINDOW;
      p.t_start = 0.0;
      p.t_end = 2.0;
      if (forced) p.integrator = UL_INTEGRATOR_ROS34PW2;
      ulResult r;
      double wall, cpu;
      if ((code = run_best(&p, repeat, &r, &wall, &cpu)) != 0) return code;
      /* per attempted step: a rejected step costs what an accepted one does */
      const double per_step = cpu / (double)(r.stats.steps + r.stats.rejected);
      if (i == 0) per_step3 = per_step;
      const double ratio = per_step / per_step3, target = 2.0 * kLinks[i] / 3.0;
      printf("| %d | %s | %ld | %ld | %ld | %ld | %.1f | %.1f | %.2f | %.2f | %.1f%s |\n",
             kLinks[i], ul_integrator_name(r.stats.method), r.stats.steps, r.stats.rejected,
             r.stats.fevals, r.stats.jacobians, 1e3 * wall, 1e3 * cpu, 1e6 * per_step, ratio,
             target, (forced && ratio > target) ? " (missed)" : "");
      fflush(stdout);
    }
    printf("\n");
  }
  ulsScene lf;
  if ((code = load(dir, "light_filament.ini", &lf)) != 0) return code;
  printf("light_filament.ini (N = %d, M = %g kg, window [%g, %g] s; issue 18: under 10 s with "
         "inertia on), best of %d\n", lf.params.nlink, lf.params.mass, lf.params.t_start,
         lf.params.t_end, repeat);
  printf("| inertia | method | steps | rejected | f-evals | W / Jacobians | wall [s] | cpu [s] | "
         "speed [m/s] | power [W] |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (int in = 1; in >= 0; --in) {
    ulParams p = lf.params;
    p.inertia = in;
    ulResult r;
    double wall, cpu;
    if ((code = run_best(&p, repeat, &r, &wall, &cpu)) != 0) return code;
    printf("| %s | %s | %ld | %ld | %ld | %ld | %.2f | %.2f | %.7g | %.7g |\n", in ? "on" : "off",
           ul_integrator_name(r.stats.method), r.stats.steps, r.stats.rejected, r.stats.fevals,
           r.stats.jacobians, wall, cpu, r.metrics.speed, r.metrics.power);
    fflush(stdout);
  }
  return UL_EXIT_OK;
}

/* ---- inertia on / off (issue 18) ------------------------------------------------------ */

static const char* const kViscous[] = {"base_viscous.ini", "celegans_a.ini", "celegans_b.ini",
                                       "celegans_c.ini",   "celegans_d.ini", "celegans_e.ini",
                                       "celegans_f.ini",   "light_filament.ini"};
#define NVISCOUS (int)(sizeof kViscous / sizeof kViscous[0])

/* Mean power from the energy balance, (W - dU) / duration, W. */
static double balance_power(const ulMetrics* m) { return (m->work - m->delta_u) / m->duration; }

/* Speed, COT, power and cost of every viscous scene (its own window) with body.inertia on
 * (the paper's equations) and off (the inertialess limit); then inertia on with the mass
 * scaled down by 10^-k against inertia off: the differences and their order in M. The
 * sequences take the power from the energy balance, (W - dU) / duration: the inertialess
 * model's integrated dissipation drifts from it by a few 1e-6 at N = 32 (README, "Many
 * links and the low-Reynolds limit"), which would show in the last differences. */
static int inertia_study(const char* dir) {
  printf("Every viscous scene over its own window: inertia on / off (relative difference "
         "off/on - 1)\n");
  printf("| scene | window [s] | inertia | speed [m/s] | COT [J/(kg m)] | power [W] | steps | "
         "wall [s] |\n");
  printf("|---|---|---|---|---|---|---|---|\n");
  for (int s = 0; s < NVISCOUS; ++s) {
    ulsScene sc;
    int code = load(dir, kViscous[s], &sc);
    if (code) return code;
    ulResult r[2];
    double wall[2];
    for (int in = 1; in >= 0; --in) {
      ulParams p = sc.params;
      p.inertia = in;
      if ((code = run_best(&p, 1, &r[in], &wall[in], NULL)) != 0) return code;
    }
    char win[64];
    snprintf(win, sizeof win, "[%g, %g]", sc.params.t_start, sc.params.t_end);
    for (int in = 1; in >= 0; --in) {
      const ulMetrics* m = &r[in].metrics;
      printf("| %s | %s | %s | %.7g | %.7g | %.7g | %ld | %.2f |\n", in ? kViscous[s] : "",
             in ? win : "", in ? "on" : "off", m->speed, m->cot, m->power, r[in].stats.steps,
             wall[in]);
    }
    const ulMetrics *on = &r[1].metrics, *off = &r[0].metrics;
    printf("| | | off/on - 1 | %+.2e | %+.2e | %+.2e | %.2fx | %.2fx |\n",
           off->speed / on->speed - 1, off->cot / on->cot - 1, off->power / on->power - 1,
           (double)r[0].stats.steps / (double)r[1].stats.steps, wall[0] / wall[1]);
    fflush(stdout);
  }
  /* M -> 0 */
  static const char* const seq[] = {"base_viscous.ini", "celegans_e.ini", "light_filament.ini"};
  static const int kmax[] = {6, 3, 3};
  for (int s = 0; s < 3; ++s) {
    ulsScene sc;
    int code = load(dir, seq[s], &sc);
    if (code) return code;
    ulParams p = sc.params;
    p.inertia = 0;
    ulResult off;
    if ((code = run_native(&p, &off)) != 0) return code;
    printf("\n%s over [%g, %g] s: inertia on with M = M0 10^-k against inertia off (speed %.9g "
           "m/s, power (W - dU)/duration %.9g W)\n", seq[s], p.t_start, p.t_end, off.metrics.speed,
           balance_power(&off.metrics));
    printf("| M [kg] | speed [m/s] | on - off | order | power [W] | on - off | order | steps |\n");
    printf("|---|---|---|---|---|---|---|---|\n");
    double dv_prev = NAN, dp_prev = NAN;
    for (int k = 0; k <= kmax[s]; ++k) {
      p = sc.params;
      p.mass = sc.params.mass * pow(10.0, -k);
      ulResult r;
      if ((code = run_native(&p, &r)) != 0) return code;
      const double dv = r.metrics.speed - off.metrics.speed;
      const double dp = balance_power(&r.metrics) - balance_power(&off.metrics);
      char ov[32] = "", op[32] = "";
      if (k > 0) {
        snprintf(ov, sizeof ov, "%.2f", log10(fabs(dv_prev / dv)));
        snprintf(op, sizeof op, "%.2f", log10(fabs(dp_prev / dp)));
      }
      printf("| %.3g | %.9g | %+.3e | %s | %.9g | %+.3e | %s | %ld |\n", p.mass, r.metrics.speed,
             dv, ov, balance_power(&r.metrics), dp, op, r.stats.steps);
      fflush(stdout);
      dv_prev = dv;
      dp_prev = dp;
    }
  }
  return UL_EXIT_OK;
}

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab bench [--repeat N] [--scenes DIR]\n"
          "       undulab bench --eps-study | --window-study | --rtol-study [--scenes DIR]\n"
          "       undulab bench --links-study [--repeat N] | --inertia-study [--scenes DIR]\n"
          "\n"
          "Without a study: wall time per run (best of N, default 3) as a whole process\n"
          "(`undulab run SCENE --quiet`, start-up included) and in this process, the method\n"
          "that ran, steps, f-evaluations and Jacobians, and a twin's in-process time over the\n"
          "native model's on the same case (x native), of every engine that is available\n"
          "(native and the others of `undulab run --help`; the twins on the base cases, each\n"
          "in the variant paired with the case's friction law, e.g. bullet:contact with the\n"
          "exact law, and the Bullet twin also on celegans_d and the light filament), on\n"
          "base_dry and corn_snake with both friction laws, base_viscous, celegans_d with\n"
          "inertia on and off, and light_filament.\n"
          "--eps-study     the dry scenes with the tanh law against its width friction_eps, its\n"
          "                limit eps -> 0 (Richardson, checked by a third width) and the exact\n"
          "                Coulomb law against that limit\n"
          "--window-study  the section 3 cases over windows [0, T] and the periodic protocol\n"
          "--rtol-study    metrics, energy-balance residual and cost against run.rtol\n"
          "--links-study   steps, evaluations, W factorisations, time per step and per run of\n"
          "                base_viscous.ini over [0, 2] s for N = 3 ... 128, with the default\n"
          "                method and with ros34pw2 at every N, against the target of issue 18\n"
          "                (time per step at most 2 N/3 times that at N = 3); the light filament\n"
          "                (light_filament.ini) with inertia on and off (best of --repeat, 3)\n"
          "--inertia-study speed, COT, power and cost of every viscous scene with body.inertia\n"
          "                on and off; inertia on with M -> 0 against inertia off\n"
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
  int repeat = 3, eps = 0, window = 0, rtol = 0, links = 0, inertia = 0;
  const ulCliOpt opts[] = {
      {"--eps-study", UL_OPT_FLAG, &eps, NULL},
      {"--window-study", UL_OPT_FLAG, &window, NULL},
      {"--rtol-study", UL_OPT_FLAG, &rtol, NULL},
      {"--links-study", UL_OPT_FLAG, &links, NULL},
      {"--inertia-study", UL_OPT_FLAG, &inertia, NULL},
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
    if (strcmp(argv[i], "--links-study") == 0) return links_study(dir, repeat);
    if (strcmp(argv[i], "--inertia-study") == 0) return inertia_study(dir);
  }
  return timings(dir, repeat);
}
