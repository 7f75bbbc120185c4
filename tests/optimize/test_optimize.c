/* undulab optimisation tests: the optimisation library (ul/optimize.h) and the scene key
 * environment.ratio.
 *
 * The model problems run the built-in base case on dry ground with undamped joints
 * (body.damping = 0) over a short window (run.end = 5 s, run.rtol = 1e-5), varying the
 * joint stiffness on a log scale: COT and speed then have several local optima in k.
 * Every expected value comes from a fine sweep of the same problem that the test runs
 * itself (ul/sweep.h), never from a number written here, so that a change of the core
 * moves both sides together:
 *   - the global default (8 scrambled-Halton starts x BOBYQA) finds the sweep's lowest
 *     COT within 0.25%, and local-only runs (--starts 1) from the sweep's other local
 *     minima do not all find it (the problem has traps);
 *   - with speed >= S the best point is feasible and at least as good as the best
 *     feasible sweep point (to 0.25%);
 *   - a target that cannot be met leaves the best misfit: the highest speed of the box;
 *   - threads 1 and 2 give the same evaluations, bit for bit;
 *   - failed points (a rejected value, a step budget) are counted, never fatal.
 * Tolerance 0.25%: the sweep's spacing (200 log points over a factor 80: 2.2% in k) and
 * the integrator's tolerance (rtol 1e-5) both move COT by far less near a minimum.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/optimize.h"
#include "ul/scene.h"
#include "ul/sweep.h"
#include "ul_test.h"

static char g_err[2048];

/* ---- the model problem and its fine sweep -------------------------------------------------- */

#define K_LO 0.1
#define K_HI 8.0
#define N_SWEEP 200

static const char* const kSets[] = {"body.damping=0", "run.end=5", "run.rtol=1e-5", NULL};

static void base_scene(ulsScene* sc) {
  uls_scene_default(sc);
  for (int i = 0; kSets[i]; ++i) UL_CHECK(uls_scene_set(sc, kSets[i], g_err, sizeof g_err) == UL_OK);
}

typedef struct Sweep {
  double k[N_SWEEP], cot[N_SWEEP], speed[N_SWEEP];
  int ok[N_SWEEP];
  int done;
} Sweep;

static Sweep g_sweep;

static int sweep_row(const ulwPoint* pt, const char* row, void* user) {
  (void)row;
  Sweep* s = user;
  s->ok[pt->index] = pt->status == UL_OK;
  s->cot[pt->index] = pt->eng[ULW_ENGINE_NATIVE].result.metrics.cot;
  s->speed[pt->index] = pt->eng[ULW_ENGINE_NATIVE].result.metrics.speed;
  return 0;
}

/* The fine sweep, once per process (several tests read it). */
static const Sweep* sweep(void) {
  if (g_sweep.done) return &g_sweep;
  ulsScene* sc = malloc(sizeof *sc);
  ulwPlan* plan = malloc(sizeof *plan);
  UL_CHECK(sc && plan);
  base_scene(sc);
  ulw_plan_init(plan, sc);
  char spec[128];
  snprintf(spec, sizeof spec, "body.stiffness=%g:%g:%d:log", K_LO, K_HI, N_SWEEP);
  UL_CHECK(ulw_plan_add_axis(plan, spec, 0, g_err, sizeof g_err) == UL_OK);
  size_t idx[N_SWEEP];
  for (size_t i = 0; i < N_SWEEP; ++i) idx[i] = i;
  UL_CHECK(ulw_run_list(plan, idx, N_SWEEP, 0, sweep_row, &g_sweep, g_err, sizeof g_err) == UL_OK);
  for (int i = 0; i < N_SWEEP; ++i) {
    g_sweep.k[i] = plan->axes[0].numbers[i];
    UL_CHECK(g_sweep.ok[i]);
  }
  ulw_plan_destroy(plan);
  free(plan);
  free(sc);
  g_sweep.done = 1;
  return &g_sweep;
}

/* A problem on the base scene: vary stiffness over [K_LO, K_HI] (log). */
static void problem(uloProblem* pb) {
  ulo_problem_init(pb);
  ulsScene* sc = malloc(sizeof *sc);
  UL_CHECK(sc != NULL);
  base_scene(sc);
  UL_CHECK(ulo_problem_add_scene(pb, sc, g_err, sizeof g_err) == UL_OK);
  free(sc);
  char spec[96];
  snprintf(spec, sizeof spec, "body.stiffness=%g:%g:log", K_LO, K_HI);
  UL_CHECK(ulo_problem_add_var(pb, spec, g_err, sizeof g_err) == UL_OK);
}

static ulStatus solve(const uloProblem* pb, int starts, int threads, const double* x0, uloResult* r) {
  uloOptions o;
  ulo_options_default(&o);
  o.starts = starts;
  o.threads = threads;
  if (x0) {
    o.have_x0 = 1;
    o.x0[0] = *x0;
  }
  memset(r, 0, sizeof *r);
  r->best = -1;
  ulStatus st = ulo_problem_check(pb, g_err, sizeof g_err);
  if (st == UL_OK) st = ulo_solve(pb, &o, r, g_err, sizeof g_err);
  if (st != UL_OK) fprintf(stderr, "    solve: %s\n", g_err);
  return st;
}

/* ---- several local minima: global default against local-only runs ----------------------- */

static void test_global_finds_lowest(void) {
  const Sweep* s = sweep();
  /* the sweep's local minima of COT (forward runs only) and its lowest */
  int mins[N_SWEEP], nmin = 0, lowest = -1;
  for (int i = 0; i < N_SWEEP; ++i) {
    if (!(s->speed[i] > 0)) continue;
    if (lowest < 0 || s->cot[i] < s->cot[lowest]) lowest = i;
    int left = i == 0 || s->cot[i] < s->cot[i - 1];
    int right = i == N_SWEEP - 1 || s->cot[i] < s->cot[i + 1];
    if (left && right) mins[nmin++] = i;
  }
  printf("  sweep: %d local minima of COT over k in [%g, %g]; lowest %.6g at k = %.4g\n", nmin, K_LO,
         K_HI, s->cot[lowest], s->k[lowest]);
  for (int m = 0; m < nmin; ++m) printf("    k = %-10.4g cot = %.6g\n", s->k[mins[m]], s->cot[mins[m]]);
  UL_CHECK(nmin >= 3); /* the problem must have traps, or the test shows nothing */

  uloProblem pb;
  problem(&pb);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "cot", g_err, sizeof g_err) == UL_OK);
  uloResult r;
  UL_CHECK(solve(&pb, 0, 0, NULL, &r) == UL_OK);
  printf("  global (%d starts, %ld evaluations): cot %.6g at k = %.6g\n", r.nstarts, r.nevals,
         r.objective, r.x[0]);
  UL_CHECK(r.best >= 0 && r.feasible);
  UL_CHECK(r.objective <= s->cot[lowest] * (1 + 0.0025));
  UL_CHECK(r.run[0].metrics.cot == r.objective); /* the kept run is the best evaluation's */
  ulo_result_destroy(&r);

  /* local-only runs (one start, BOBYQA) from every other local minimum of the sweep far
     from the lowest: they may stay in their basin; at least one must (the trap) */
  int trapped = 0, tried = 0;
  for (int m = 0; m < nmin; ++m) {
    int i = mins[m];
    if (s->cot[i] <= s->cot[lowest] * 1.05) continue;
    double x0 = s->k[i];
    UL_CHECK(solve(&pb, 1, 1, &x0, &r) == UL_OK);
    int stuck = r.objective > s->cot[lowest] * (1 + 0.0025);
    printf("  local from k = %-8.4g: cot %.6g at k = %.6g (%s)\n", x0, r.objective, r.x[0],
           stuck ? "a local minimum" : "found the lowest");
    trapped += stuck;
    ++tried;
    ulo_result_destroy(&r);
  }
  UL_CHECK(tried >= 2);
  UL_CHECK(trapped >= 1);
  ulo_problem_destroy(&pb);
}

/* ---- constraints -------------------------------------------------------------------------- */

static void test_constraint_honoured(void) {
  const Sweep* s = sweep();
  /* a speed bound between the speed at the unconstrained lowest COT and the fastest point */
  int lowest = -1, fastest = 0;
  for (int i = 0; i < N_SWEEP; ++i) {
    if (s->speed[i] > 0 && (lowest < 0 || s->cot[i] < s->cot[lowest])) lowest = i;
    if (s->speed[i] > s->speed[fastest]) fastest = i;
  }
  double bound = s->speed[lowest] + 0.25 * (s->speed[fastest] - s->speed[lowest]);
  int best_feasible = -1;
  for (int i = 0; i < N_SWEEP; ++i) {
    if (s->speed[i] >= bound && (best_feasible < 0 || s->cot[i] < s->cot[best_feasible])) best_feasible = i;
  }
  UL_CHECK(best_feasible >= 0);
  printf("  speed >= %.6g: best feasible sweep point cot %.6g at k = %.4g (speed %.6g)\n", bound,
         s->cot[best_feasible], s->k[best_feasible], s->speed[best_feasible]);
  uloProblem pb;
  problem(&pb);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "cot", g_err, sizeof g_err) == UL_OK);
  char spec[64];
  snprintf(spec, sizeof spec, "speed>=%.17g", bound);
  UL_CHECK(ulo_problem_add_constraint(&pb, spec, g_err, sizeof g_err) == UL_OK);
  uloResult r;
  UL_CHECK(solve(&pb, 0, 0, NULL, &r) == UL_OK);
  printf("  optimiser (%s, %ld evaluations): cot %.6g at k = %.6g, speed %.8g\n", r.algorithm, r.nevals,
         r.objective, r.x[0], r.run[0].metrics.speed);
  UL_CHECK(strcmp(r.algorithm, "LN_COBYLA") == 0);
  UL_CHECK(r.best >= 0 && r.feasible);
  UL_CHECK(r.run[0].metrics.speed >= bound); /* exactly: the best point meets it */
  UL_CHECK(r.objective <= s->cot[best_feasible] * (1 + 0.0025));
  /* every evaluation's status agrees with its speed */
  for (long k = 0; k < r.nevals; ++k) {
    if (r.eval[k].status == ULO_EVAL_OK) UL_CHECK(r.eval[k].violation == 0);
    if (r.eval[k].status == ULO_EVAL_INFEASIBLE) UL_CHECK(r.eval[k].violation > 0);
  }
  ulo_result_destroy(&r);
  ulo_problem_destroy(&pb);
}

/* A target that cannot be met: the best misfit is at the highest speed of the box. */
static void test_unreachable_target(void) {
  const Sweep* s = sweep();
  int fastest = 0;
  for (int i = 0; i < N_SWEEP; ++i) {
    if (s->speed[i] > s->speed[fastest]) fastest = i;
  }
  double target = 10 * s->speed[fastest];
  uloProblem pb;
  problem(&pb);
  char spec[64];
  snprintf(spec, sizeof spec, "speed=%.17g", target);
  UL_CHECK(ulo_problem_add_target(&pb, spec, g_err, sizeof g_err) == UL_OK);
  uloResult r;
  UL_CHECK(solve(&pb, 0, 0, NULL, &r) == UL_OK);
  double v = r.run[0].metrics.speed;
  printf("  target %.6g m/s: best speed %.6g at k = %.6g (sweep's fastest %.6g at %.4g), misfit %.4f\n",
         target, v, r.x[0], s->speed[fastest], s->k[fastest], (v - target) / target);
  UL_CHECK(r.best >= 0);
  UL_CHECK(v >= s->speed[fastest] * (1 - 0.0025));
  UL_CHECK_NEAR(r.objective, pow((v - target) / target, 2), 0, 1e-12);
  ulo_result_destroy(&r);
  ulo_problem_destroy(&pb);
}

/* ---- determinism ----------------------------------------------------------------------------- */

static void test_threads_same_result(void) {
  uloProblem pb;
  problem(&pb);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MAXIMIZE, "speed", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_constraint(&pb, "cot<=3", g_err, sizeof g_err) == UL_OK);
  uloResult a, b;
  UL_CHECK(solve(&pb, 4, 1, NULL, &a) == UL_OK);
  UL_CHECK(solve(&pb, 4, 3, NULL, &b) == UL_OK);
  UL_CHECK(a.nevals == b.nevals && a.best == b.best);
  for (long k = 0; k < a.nevals && k < b.nevals; ++k) {
    UL_CHECK(strcmp(a.eval[k].row, b.eval[k].row) == 0);
  }
  UL_CHECK(memcmp(a.x, b.x, sizeof a.x) == 0 && memcmp(&a.objective, &b.objective, sizeof a.objective) == 0);
  UL_CHECK(memcmp(&a.run[0].metrics.work, &b.run[0].metrics.work, sizeof(double)) == 0);
  ulo_result_destroy(&a);
  ulo_result_destroy(&b);
  ulo_problem_destroy(&pb);
}

/* ---- failures are infeasible points --------------------------------------------------------- */

static void test_failed_points_counted(void) {
  /* amplitudes above 90 degrees are rejected by the scene: those points fail */
  uloProblem pb;
  ulo_problem_init(&pb);
  ulsScene* sc = malloc(sizeof *sc);
  uls_scene_default(sc);
  UL_CHECK(uls_scene_set(sc, "run.end=2", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(sc, "run.rtol=1e-5", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_scene(&pb, sc, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_var(&pb, "gait.amplitude_deg=10:180", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MAXIMIZE, "distance", g_err, sizeof g_err) == UL_OK);
  uloResult r;
  UL_CHECK(solve(&pb, 4, 0, NULL, &r) == UL_OK);
  printf("  amplitude 10..180 deg: %ld evaluations, %ld failed; best %.4g deg\n", r.nevals,
         r.failed_runs, r.x[0]);
  UL_CHECK(r.failed_runs > 0 && r.best >= 0);
  UL_CHECK(r.x[0] <= 90);
  long failed = 0;
  for (long k = 0; k < r.nevals; ++k) {
    if (r.eval[k].status != ULO_EVAL_FAILED) continue;
    ++failed;
    UL_CHECK(r.eval[k].x[0] > 90);
    UL_CHECK(r.eval[k].message && strstr(r.eval[k].message, "amplitude_deg"));
    UL_CHECK(strstr(r.eval[k].row, ",failed,") != NULL);
  }
  UL_CHECK(failed == r.failed_runs);
  ulo_result_destroy(&r);

  /* a step budget nothing can meet: every run fails, which is not an error of the call */
  UL_CHECK(uls_scene_set(sc, "run.max_steps=5", g_err, sizeof g_err) == UL_OK);
  ulo_problem_destroy(&pb);
  ulo_problem_init(&pb);
  UL_CHECK(ulo_problem_add_scene(&pb, sc, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_var(&pb, "body.mass=0.1:1", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "cot", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(solve(&pb, 2, 0, NULL, &r) == UL_OK);
  UL_CHECK(r.best == -1 && r.failed_runs == r.nevals && r.nevals > 0);
  ulo_result_destroy(&r);
  ulo_problem_destroy(&pb);
  free(sc);
}

/* ---- problem parsing and checking ------------------------------------------------------------- */

static void test_problem_errors(void) {
  uloProblem pb;
  ulo_problem_init(&pb);
  struct {
    const char* spec;
    ulStatus st;
    const char* msg;
  } vars[] = {
      {"body.mass=1:0.5", UL_ERR_RANGE, "--vary body.mass=1:0.5: LO = 1 must be < HI"},
      {"body.mass=1:1", UL_ERR_RANGE, "must be < HI"},
      {"body.mass=0:1:log", UL_ERR_RANGE, "a log scale needs LO > 0"},
      {"body.mass=-1:1:log", UL_ERR_RANGE, "a log scale needs LO > 0"},
      {"body.mass=1:2:cubic", UL_ERR_PARSE, "'log' or 'lin'"},
      {"body.mass=a:2", UL_ERR_PARSE, "finite numbers"},
      {"body.mass=1", UL_ERR_PARSE, "KEY=LO:HI"},
      {"mass=1:2", UL_ERR_PARSE, "not a scene key"},
      {"body.mass", UL_ERR_PARSE, "KEY=LO:HI"},
  };
  for (size_t i = 0; i < sizeof vars / sizeof vars[0]; ++i) {
    g_err[0] = '\0';
    ulStatus st = ulo_problem_add_var(&pb, vars[i].spec, g_err, sizeof g_err);
    if (st != vars[i].st || !strstr(g_err, vars[i].msg) || strncmp(g_err, "--vary ", 7) != 0) {
      fprintf(stderr, "    --vary %s: status %d, message '%s'\n", vars[i].spec, (int)st, g_err);
    }
    UL_CHECK(st == vars[i].st && strstr(g_err, vars[i].msg) && strncmp(g_err, "--vary ", 7) == 0);
  }
  UL_CHECK(ulo_problem_add_var(&pb, "body.mass=0.1:1", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_var(&pb, "body.mass=0.2:1", g_err, sizeof g_err) == UL_ERR_RANGE &&
           strstr(g_err, "varied twice"));

  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "spede", g_err, sizeof g_err) == UL_ERR_PARSE &&
           strstr(g_err, "--minimize spede: unknown metric") && strstr(g_err, "speed"));
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MAXIMIZE, "mode", g_err, sizeof g_err) == UL_ERR_PARSE);
  UL_CHECK(ulo_problem_add_target(&pb, "speed=0", g_err, sizeof g_err) == UL_ERR_RANGE &&
           strstr(g_err, "--target speed=0"));
  UL_CHECK(ulo_problem_add_target(&pb, "sped=1", g_err, sizeof g_err) == UL_ERR_PARSE &&
           strstr(g_err, "'sped' is not a metric"));
  UL_CHECK(ulo_problem_add_target(&pb, "speed=expect.nothing", g_err, sizeof g_err) == UL_ERR_PARSE);
  UL_CHECK(ulo_problem_add_constraint(&pb, "speed>0.5", g_err, sizeof g_err) == UL_ERR_PARSE &&
           strstr(g_err, "--constraint speed>0.5"));
  UL_CHECK(ulo_problem_add_constraint(&pb, "speed>=x", g_err, sizeof g_err) == UL_ERR_PARSE);
  UL_CHECK(ulo_problem_add_constraint(&pb, "sped>=1", g_err, sizeof g_err) == UL_ERR_PARSE);
  UL_CHECK(ulo_problem_add_constraint(&pb, "speed <= 2", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(pb.con[0].upper == 1 && pb.con[0].bound == 2);
  /* one goal only */
  UL_CHECK(ulo_problem_add_target(&pb, "speed=1", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "cot", g_err, sizeof g_err) == UL_ERR_PARSE);

  /* keys checked against the scene */
  ulsScene* sc = malloc(sizeof *sc);
  uls_scene_default(sc);
  UL_CHECK(ulo_problem_add_scene(&pb, sc, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_check(&pb, g_err, sizeof g_err) == UL_OK);
  struct {
    const char* spec;
    const char* msg;
  } keys[] = {
      {"body.lenght=0.1:1", "unknown key"},
      {"body.links=2:10", "does not take a number"},
      {"environment.kind=1:2", "no value between LO and HI is accepted"},
      {"expect.speed=1:2", "not a model key"},
      {"body.mass=-2:-1", "no value between LO and HI is accepted"},
  };
  for (size_t i = 0; i < sizeof keys / sizeof keys[0]; ++i) {
    uloProblem q = pb;
    q.nvar = 0;
    UL_CHECK(ulo_problem_add_var(&q, keys[i].spec, g_err, sizeof g_err) == UL_OK);
    g_err[0] = '\0';
    ulStatus st = ulo_problem_check(&q, g_err, sizeof g_err);
    if (st == UL_OK || !strstr(g_err, keys[i].msg) || strncmp(g_err, "--vary ", 7) != 0) {
      fprintf(stderr, "    --vary %s: status %d, message '%s'\n", keys[i].spec, (int)st, g_err);
    }
    UL_CHECK(st != UL_OK && strstr(g_err, keys[i].msg) && strncmp(g_err, "--vary ", 7) == 0);
  }
  /* a box partly outside a key's range is fine (those points fail when run) */
  {
    uloProblem q = pb;
    q.nvar = 0;
    UL_CHECK(ulo_problem_add_var(&q, "body.mass=-1:1", g_err, sizeof g_err) == UL_OK);
    UL_CHECK(ulo_problem_check(&q, g_err, sizeof g_err) == UL_OK);
  }
  /* a target from [expect] needs the entry in every scene */
  {
    uloProblem q = pb;
    q.ntarget = 0;
    UL_CHECK(ulo_problem_add_target(&q, "cot", g_err, sizeof g_err) == UL_OK);
    UL_CHECK(ulo_problem_check(&q, g_err, sizeof g_err) == UL_ERR_RANGE && strstr(g_err, "no [expect] cot"));
    UL_CHECK(uls_scene_set(q.scene[0], "expect.cot=2", g_err, sizeof g_err) == UL_OK);
    UL_CHECK(ulo_problem_check(&q, g_err, sizeof g_err) == UL_OK);
    UL_CHECK(ulo_target_value(&q, 0, 0) == 2);
  }
  ulo_problem_destroy(&pb);
  free(sc);

  /* options */
  uloProblem p2;
  problem(&p2);
  UL_CHECK(ulo_problem_set_metric(&p2, ULO_MINIMIZE, "cot", g_err, sizeof g_err) == UL_OK);
  uloOptions o;
  ulo_options_default(&o);
  o.starts = 4;
  o.max_evals = 12; /* 3 per start < 2 d + 3 = 5 */
  uloResult r;
  UL_CHECK(ulo_solve(&p2, &o, &r, g_err, sizeof g_err) == UL_ERR_ARG && strstr(g_err, "--max-evals 12"));
  ulo_result_destroy(&r);
  ulo_options_default(&o);
  o.have_x0 = 1;
  o.x0[0] = 100;
  UL_CHECK(ulo_solve(&p2, &o, &r, g_err, sizeof g_err) == UL_ERR_ARG && strstr(g_err, "--from"));
  ulo_result_destroy(&r);
  ulo_problem_destroy(&p2);
}

/* ---- starting points -------------------------------------------------------------------------- */

static void test_halton(void) {
  /* in (0, 1); the first 2^k points of the base-2 coordinate stratify [0, 1) into 2^k cells
     (digit scrambling keeps that), base 3 likewise for 3^k */
  for (uint64_t seed = 1; seed < 4; ++seed) {
    int cell2[16] = {0}, cell3[9] = {0};
    for (long s = 0; s < 16; ++s) {
      double u[3];
      ulo_halton(seed, s, 3, u);
      for (int j = 0; j < 3; ++j) UL_CHECK(u[j] > 0 && u[j] < 1);
      cell2[(int)(u[0] * 16)]++;
      if (s < 9) cell3[(int)(u[1] * 9)]++;
    }
    for (int c = 0; c < 16; ++c) UL_CHECK(cell2[c] == 1);
    for (int c = 0; c < 9; ++c) UL_CHECK(cell3[c] == 1);
  }
  /* the seed changes the points; the same seed gives the same bits */
  double a[2], b[2], c[2];
  ulo_halton(1, 5, 2, a);
  ulo_halton(2, 5, 2, b);
  ulo_halton(1, 5, 2, c);
  UL_CHECK(a[0] != b[0] && a[1] != b[1]);
  UL_CHECK(memcmp(a, c, sizeof a) == 0);
  /* scales */
  uloVar v = {"body.mass", 0.1, 10, 1};
  UL_CHECK(ulo_var_value(&v, 0) == 0.1 && ulo_var_value(&v, 1) == 10);
  UL_CHECK_NEAR(ulo_var_value(&v, 0.5), 1.0, 0, 1e-14);
  v.log = 0;
  UL_CHECK_NEAR(ulo_var_value(&v, 0.5), 5.05, 0, 1e-14);
}

/* ---- the history ------------------------------------------------------------------------------- */

static void test_history(void) {
  uloProblem pb;
  problem(&pb);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "h_min", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_constraint(&pb, "speed>=0.5", g_err, sizeof g_err) == UL_OK);
  char header[8192];
  UL_CHECK(ulo_history_header(&pb, header, sizeof header) == UL_OK);
  UL_CHECK(strncmp(header, "start,eval,body.stiffness,objective,status,speed,", 49) == 0);
  UL_CHECK(strstr(header, ",steps,h_min,message\n") != NULL); /* h_min: not a sweep column */
  uloResult r;
  UL_CHECK(solve(&pb, 2, 0, NULL, &r) == UL_OK);
  char path[] = "test_optimize_history.csv";
  UL_CHECK(ulo_history_write(&pb, &r, path, g_err, sizeof g_err) == UL_OK);
  FILE* f = fopen(path, "r");
  UL_CHECK(f != NULL);
  long lines = 0;
  char line[65536];
  int ncomma = -1;
  while (f && fgets(line, sizeof line, f)) {
    int n = 0;
    for (char* c = line; *c; ++c) n += *c == ',';
    if (ncomma < 0) ncomma = n;
    UL_CHECK(n == ncomma); /* no message has a comma here */
    if (lines > 0) {
      int st = 0, ev = 0;
      UL_CHECK(sscanf(line, "%d,%d,", &st, &ev) == 2 && st >= 1 && st <= 2 && ev >= 1);
    }
    ++lines;
  }
  if (f) fclose(f);
  UL_CHECK(lines == r.nevals + 1);
  FILE* t = fopen("test_optimize_history.csv.tmp", "r");
  UL_CHECK(t == NULL); /* renamed */
  if (t) fclose(t);
  remove(path);
  ulo_result_destroy(&r);
  ulo_problem_destroy(&pb);
}

/* ---- environment.ratio -------------------------------------------------------------------------- */

static ulStatus load(const char* text, ulsScene* sc, const char* const* sets) {
  ulStatus st = uls_scene_parse_string(text, "r.ini", sc, g_err, sizeof g_err);
  for (int i = 0; st == UL_OK && sets && sets[i]; ++i) st = uls_scene_set(sc, sets[i], g_err, sizeof g_err);
  if (st == UL_OK) st = uls_scene_finish(sc, g_err, sizeof g_err);
  return st;
}

static void test_ratio_key(void) {
  ulsScene sc;
  /* the ratio sets both normal coefficients */
  UL_CHECK(load("[environment]\nc_t = 0.02\nmu_t = 0.1\nratio = 4.1\n", &sc, NULL) == UL_OK);
  UL_CHECK(sc.params.c_n == 4.1 * 0.02 && sc.params.mu_n == 4.1 * 0.1);
  /* a normal coefficient that agrees (to 1e-9) is fine and kept as written */
  UL_CHECK(load("[environment]\nc_t = 2.1979648416e-3\nc_n = 9.0116558504e-3\nratio = 4.1\n", &sc, NULL) == UL_OK);
  UL_CHECK(sc.params.c_n == 9.0116558504e-3);
  /* one that disagrees is an error naming both keys */
  g_err[0] = '\0';
  UL_CHECK(load("[environment]\nc_t = 0.02\nc_n = 0.1\nratio = 4.1\n", &sc, NULL) == UL_ERR_RANGE);
  UL_CHECK(strstr(g_err, "r.ini:3: environment.c_n = 0.1 contradicts environment.ratio = 4.1 (line 4)") != NULL);
  UL_CHECK(load("[environment]\nmu_n = 3\nratio = 4.1\n", &sc, NULL) == UL_ERR_RANGE &&
           strstr(g_err, "environment.mu_n = 3 contradicts environment.ratio"));
  /* --set of the tangential coefficient keeps the ratio (the file's c_n is replaced) */
  const char* set_ct[] = {"environment.c_t=0.05", NULL};
  UL_CHECK(load("[environment]\nc_t = 0.02\nc_n = 0.082\nratio = 4.1\n", &sc, set_ct) == UL_OK);
  UL_CHECK(sc.params.c_n == 4.1 * 0.05);
  /* --set of the ratio replaces the file's normal coefficients */
  const char* set_r[] = {"environment.ratio=10", NULL};
  UL_CHECK(load("[environment]\nc_t = 0.02\nc_n = 3\nmu_n = 3\n", &sc, set_r) == UL_OK);
  UL_CHECK(sc.params.c_n == 10 * 0.02 && sc.params.mu_n == 10 * 0.07);
  /* --set of a normal coefficient against a ratio is checked */
  const char* set_cn[] = {"environment.c_n=1", NULL};
  UL_CHECK(load("[environment]\nc_t = 0.02\nratio = 4.1\n", &sc, set_cn) == UL_ERR_RANGE &&
           strstr(g_err, "--set: environment.c_n = 1 contradicts environment.ratio = 4.1 (line 3)"));
  /* the range rule */
  UL_CHECK(load("[environment]\nratio = 0\n", &sc, NULL) == UL_ERR_RANGE &&
           strstr(g_err, "environment.ratio = 0: must be > 0"));
  /* written back (ratio and both coefficients), it loads to the same parameters */
  UL_CHECK(load("[environment]\nc_t = 0.0493\nratio = 4.1\n", &sc, set_ct) == UL_OK);
  FILE* f = tmpfile();
  UL_CHECK(f && uls_scene_write(&sc, f) == UL_OK);
  ulsScene back;
  rewind(f);
  UL_CHECK(uls_scene_read(f, "back.ini", &back, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_finish(&back, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(back.ratio == 4.1 && back.params.c_n == sc.params.c_n && back.params.c_t == 0.05);
  if (f) fclose(f);
}

/* ---- slow: a two-dimensional constrained problem against its own grid -------------------- */

/* Stiffness x damping of the base dry body (window [0, 10] s, rtol 1e-5), minimum COT with a
 * speed bound that binds on the grid: the optimiser's point is feasible and at least as good
 * as the best feasible point of a 24 x 16 grid (to 0.25%). Label slow (about 600 runs). */
typedef struct Grid2 {
  double cot[24 * 16], speed[24 * 16];
  int ok[24 * 16];
} Grid2;

static int grid2_row(const ulwPoint* pt, const char* row, void* user) {
  (void)row;
  Grid2* g = user;
  g->ok[pt->index] = pt->status == UL_OK;
  g->cot[pt->index] = pt->eng[ULW_ENGINE_NATIVE].result.metrics.cot;
  g->speed[pt->index] = pt->eng[ULW_ENGINE_NATIVE].result.metrics.speed;
  return 0;
}

static void test_slow_design_2d(void) {
  static const char* const sets[] = {"run.end=10", "run.rtol=1e-5", NULL};
  ulsScene* sc = malloc(sizeof *sc);
  ulwPlan* plan = malloc(sizeof *plan);
  Grid2* g = calloc(1, sizeof *g);
  UL_CHECK(sc && plan && g);
  uls_scene_default(sc);
  for (int i = 0; sets[i]; ++i) UL_CHECK(uls_scene_set(sc, sets[i], g_err, sizeof g_err) == UL_OK);
  ulw_plan_init(plan, sc);
  UL_CHECK(ulw_plan_add_axis(plan, "body.stiffness=0.1:20:24:log", 0, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulw_plan_add_axis(plan, "body.damping=0:1:16", 0, g_err, sizeof g_err) == UL_OK);
  size_t n = ulw_plan_total(plan), idx[24 * 16];
  for (size_t i = 0; i < n; ++i) idx[i] = i;
  UL_CHECK(ulw_run_list(plan, idx, n, 0, grid2_row, g, g_err, sizeof g_err) == UL_OK);
  /* the bound: halfway between the speed at the unconstrained (forward) grid optimum and
     the fastest grid point */
  int lowest = -1, fastest = 0;
  for (size_t i = 0; i < n; ++i) {
    UL_CHECK(g->ok[i]);
    if (g->speed[i] > 0 && (lowest < 0 || g->cot[i] < g->cot[lowest])) lowest = (int)i;
    if (g->speed[i] > g->speed[fastest]) fastest = (int)i;
  }
  double bound = 0.5 * (g->speed[lowest] + g->speed[fastest]);
  int best = -1;
  for (size_t i = 0; i < n; ++i) {
    if (g->speed[i] >= bound && (best < 0 || g->cot[i] < g->cot[best])) best = (int)i;
  }
  int vi[2];
  ulw_plan_point_index(plan, (size_t)best, vi);
  printf("  grid: speed >= %.6g: best cot %.6g at k = %.4g, b = %.4g\n", bound, g->cot[best],
         plan->axes[0].numbers[vi[0]], plan->axes[1].numbers[vi[1]]);

  uloProblem pb;
  ulo_problem_init(&pb);
  UL_CHECK(ulo_problem_add_scene(&pb, sc, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_var(&pb, "body.stiffness=0.1:20:log", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_add_var(&pb, "body.damping=0:1", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(ulo_problem_set_metric(&pb, ULO_MINIMIZE, "cot", g_err, sizeof g_err) == UL_OK);
  char spec[64];
  snprintf(spec, sizeof spec, "speed>=%.17g", bound);
  UL_CHECK(ulo_problem_add_constraint(&pb, spec, g_err, sizeof g_err) == UL_OK);
  uloResult r;
  UL_CHECK(solve(&pb, 0, 0, NULL, &r) == UL_OK);
  printf("  optimiser (%d starts, %ld evaluations): cot %.6g at k = %.4g, b = %.4g, speed %.8g\n",
         r.nstarts, r.nevals, r.objective, r.x[0], r.x[1], r.run[0].metrics.speed);
  UL_CHECK(r.best >= 0 && r.feasible && r.run[0].metrics.speed >= bound);
  UL_CHECK(r.objective <= g->cot[best] * (1 + 0.0025));
  ulo_result_destroy(&r);
  ulo_problem_destroy(&pb);
  ulw_plan_destroy(plan);
  free(plan);
  free(sc);
  free(g);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_halton);
  UL_RUN(test_ratio_key);
  UL_RUN(test_problem_errors);
  UL_RUN(test_history);
  UL_RUN(test_failed_points_counted);
  UL_RUN(test_threads_same_result);
  UL_RUN(test_global_finds_lowest);
  UL_RUN(test_constraint_honoured);
  UL_RUN(test_unreachable_target);
  /* only on request (ctest optimize.slow): `test_optimize slow` */
  if (argc > 1 && strstr(argv[1], "slow")) UL_RUN(test_slow_design_2d);
  return ul_test_finish();
}
