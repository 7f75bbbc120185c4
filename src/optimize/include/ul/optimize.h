/* undulab optimisation: minimise or maximise a metric, or fit metrics to targets, over
 * scene keys, with NLopt's derivative-free local methods started from a seeded
 * low-discrepancy set of points.
 *
 * A problem is one or more base scenes (loaded, --set overrides applied, NOT finished),
 * one engine, the varied keys with their bounds (linear or log scale), a goal and
 * optional constraints. A point x is evaluated by copying each base scene, setting every
 * varied key to its value through uls_scene_set() (so any key a scene file accepts as a
 * number can be varied, with the loader's checks), finishing it and running the engine
 * on it (uls_scene_run, the one scene -> engine path). The goal is
 *   ULO_MINIMIZE / ULO_MAXIMIZE  the metric, summed over the scenes;
 *   ULO_TARGET                   the sum over scenes and targets of ((m - T) / T)^2, the
 *                                squared relative misfits.
 * A constraint (metric >= bound or metric <= bound) holds at a point when it holds for
 * every scene.
 *
 * The search (ulo_solve): the box is mapped onto the unit cube (u in [0,1]^d, x = lo +
 * u (hi - lo), or on a log scale x = lo (hi/lo)^u). Start s (s = 0 .. starts-1) begins at
 * point s of a Halton sequence whose digits are scrambled by random permutations drawn
 * from the seed (start 0 may be given instead: uloOptions.x0), and is refined by NLopt's
 * LN_BOBYQA (bound constraints only) or LN_COBYLA (with constraints), in u, with an
 * initial step of 0.5 / starts^(1/d) (clamped to [0.001, 0.1]), until a step moves every
 * u by less than xtol or the start's share of the evaluation budget is spent. The best
 * point is taken over every evaluation of every start: a successful run before a failed
 * one, one that meets every constraint before one that does not (then the smaller total
 * relative violation), then the lower objective; ties go to the earlier start and
 * evaluation.
 *
 * Failures: a point whose scene is rejected (a value outside a key's range, a cross-key
 * rule) or whose run fails (blow-up, step budget) is an infeasible point: it is counted
 * and recorded with its message, the local method sees a penalty (above every objective
 * its start has seen) and, with constraints, a violated constraint. Nothing stops.
 *
 * Determinism: a start depends only on the problem, the options and its index (its own
 * NLopt object, its own evaluations, no shared state); starts run on threads, but the
 * result is reduced in start order, so it depends on the seed and never on the number of
 * threads. Numbers in the history are printed with %.17g.
 *
 * The library never prints (ulo_result_json writes to the caller's stream) and never
 * exits; errors come back as ulStatus with a message in a caller-owned buffer (err may be
 * NULL). Messages about the problem start with the option of `undulab optimize` they
 * concern ("--vary body.mass=1:0: ...").
 */
#ifndef UL_OPTIMIZE_H
#define UL_OPTIMIZE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "ul/core.h"
#include "ul/engine.h"
#include "ul/metrics.h"
#include "ul/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULO_MAX_VARS 16         /* varied keys */
#define ULO_MAX_SCENES 16       /* scenes of one problem */
#define ULO_MAX_TARGETS 16      /* --target terms */
#define ULO_MAX_CONSTRAINTS 16  /* --constraint terms */
#define ULO_KEY_MAX 64          /* "section.key", with the NUL */
#define ULO_VALUE_MAX 32        /* a value as set: the shortest %.15g..%.17g text, with the NUL */
#define ULO_MSG_MAX 320         /* failure message of one evaluation */

typedef enum uloGoal {
  ULO_MINIMIZE = 0, /* the metric (summed over the scenes) */
  ULO_MAXIMIZE,     /* the metric (summed over the scenes) */
  ULO_TARGET,       /* the sum of squared relative misfits to the targets */
  ULO_GOAL_COUNT
} uloGoal;

/* One varied scene key. */
typedef struct uloVar {
  char key[ULO_KEY_MAX]; /* "body.stiffness" */
  double lo, hi;         /* bounds in the key's own unit, lo < hi */
  int log;               /* 1: log scale (lo > 0) */
} uloVar;

/* One term of a fit: metric -> target. */
typedef struct uloTarget {
  const ulMetricDef* metric;
  double value;              /* the target (SI), when expect is "" */
  char expect[ULS_NAME_MAX]; /* "": value; else each scene's [expect] entry of this name */
} uloTarget;

/* metric >= bound (upper = 0) or metric <= bound (upper = 1), in every scene. */
typedef struct uloConstraint {
  const ulMetricDef* metric;
  int upper;
  double bound;
} uloConstraint;

typedef struct uloProblem {
  ulsScene* scene[ULO_MAX_SCENES]; /* base scenes, owned (ulo_problem_add_scene copies) */
  int nscenes;
  const uleEngine* engine;         /* registry engine; NULL = the native one (ule_engine_at(0)) */
  char variant[ULE_VALUE_MAX];     /* engine variant ("contact" of bullet:contact), "" none */
  uloVar var[ULO_MAX_VARS];
  int nvar;
  uloGoal goal;
  const ulMetricDef* metric;       /* ULO_MINIMIZE / ULO_MAXIMIZE */
  uloTarget target[ULO_MAX_TARGETS];
  int ntarget;
  uloConstraint con[ULO_MAX_CONSTRAINTS];
  int ncon;
} uloProblem;

/* An empty problem (no scenes, native engine, ULO_MINIMIZE with no metric). */
void ulo_problem_init(uloProblem* pb);
void ulo_problem_destroy(uloProblem* pb); /* frees the scenes; NULL is a no-op */

/* Adds a copy of base (loaded, overridden, not finished). UL_ERR_RANGE past
 * ULO_MAX_SCENES, UL_ERR_NOMEM. */
ulStatus ulo_problem_add_scene(uloProblem* pb, const ulsScene* base, char* err, size_t err_sz);

/* Adds a varied key from "KEY=LO:HI" or "KEY=LO:HI:log" (":lin" is the default).
 * UL_ERR_PARSE (syntax), UL_ERR_RANGE (LO >= HI, a log scale with LO <= 0, a key varied
 * twice, too many). The key is checked against the scenes by ulo_problem_check. */
ulStatus ulo_problem_add_var(uloProblem* pb, const char* spec, char* err, size_t err_sz);

/* The numeric metric of `undulab run --json` called name (REAL, INT or LONG rows of the
 * metrics table with UL_METRIC_RUN); NULL if there is none. */
const ulMetricDef* ulo_metric(const char* name);

/* The names ulo_metric accepts, comma-separated, into out (truncated to out_sz). */
void ulo_metric_list(char* out, size_t out_sz);

/* Sets the goal to minimise (ULO_MINIMIZE) or maximise (ULO_MAXIMIZE) metric name.
 * UL_ERR_PARSE for an unknown or non-numeric metric. */
ulStatus ulo_problem_set_metric(uloProblem* pb, uloGoal goal, const char* name, char* err,
                                size_t err_sz);

/* Adds a fit term and sets the goal to ULO_TARGET: "METRIC=VALUE" (a non-zero number),
 * "METRIC" (each scene's [expect] METRIC) or "METRIC=expect.NAME" (each scene's [expect]
 * NAME, e.g. energy_per_cycle=expect.power to read a reported number in another unit).
 * UL_ERR_PARSE / UL_ERR_RANGE with a message. */
ulStatus ulo_problem_add_target(uloProblem* pb, const char* spec, char* err, size_t err_sz);

/* Adds "METRIC>=VALUE" or "METRIC<=VALUE". UL_ERR_PARSE / UL_ERR_RANGE. */
ulStatus ulo_problem_add_constraint(uloProblem* pb, const char* spec, char* err, size_t err_sz);

/* Checks the whole problem before anything runs: at least one scene and one varied key;
 * a goal (a metric, or targets); every [expect] target present and non-zero in every
 * scene; every varied key a scene key (not [expect] / [tolerance]) that takes a number:
 * each scene must accept at least one of LO, the midpoint and HI, and reject none of
 * them as unparsable (a misspelt key, a word key, an integer key); a value outside a
 * key's range is not an error here (such points fail when run). UL_OK or UL_ERR_PARSE /
 * UL_ERR_RANGE with a message naming the option. */
ulStatus ulo_problem_check(const uloProblem* pb, char* err, size_t err_sz);

/* The target of term t in scene s (the given value, or the scene's [expect] entry). */
double ulo_target_value(const uloProblem* pb, int s, int t);

/* Value of varied key i at scaled coordinate u in [0, 1]. */
double ulo_var_value(const uloVar* v, double u);

/* ---- solving ------------------------------------------------------------------------- */

/* Progress after an evaluation (calls are serialised, from the worker threads). */
typedef struct uloProgress {
  long evaluations;  /* done so far, all starts */
  long budget;       /* the evaluation budget (an upper bound: starts stop when converged) */
  long failed;       /* failed runs so far */
  int starts_done;
  int starts;
  double best;       /* best objective so far (goal value, see uloResult.objective); NAN none */
} uloProgress;
typedef void (*uloProgressFn)(const uloProgress* pr, void* user);

typedef struct uloOptions {
  int starts;         /* starting points, >= 1; 0 = the default ulo_default_starts(nvar) */
  uint64_t seed;      /* scrambles the starting points */
  int threads;        /* worker threads; 0 = online processors; the result does not depend on it */
  long max_evals;     /* evaluation budget, split evenly among the starts (the first ones get
                         the remainder); 0 = the default ulo_default_max_evals */
  double xtol;        /* a local search ends when a step moves every scaled variable by less
                         than xtol (a fraction of its range, > 0) */
  int have_x0;        /* 1: start 0 begins at x0 instead of the first sequence point */
  double x0[ULO_MAX_VARS]; /* variable units, inside the bounds */
  uloProgressFn progress;  /* Nullable */
  void* user;
} uloOptions;

/* starts 0 (default), seed 1, threads 0, max_evals 0 (default), xtol 1e-4, no x0. */
void ulo_options_default(uloOptions* o);
int ulo_default_starts(int nvar);                     /* 4 + 4 nvar */
long ulo_default_max_evals(int nvar, int starts);     /* starts x 20 (nvar + 1) */

/* Point s of the scrambled Halton sequence of seed in [0,1)^d (d <= ULO_MAX_VARS). */
void ulo_halton(uint64_t seed, long s, int d, double* u);

typedef enum uloEvalStatus {
  ULO_EVAL_OK = 0,     /* every scene ran and every constraint holds */
  ULO_EVAL_INFEASIBLE, /* every scene ran, a constraint does not hold */
  ULO_EVAL_FAILED,     /* a scene was rejected or a run failed (message) */
  ULO_EVAL_STATUS_COUNT
} uloEvalStatus;

const char* ulo_eval_status_name(uloEvalStatus s); /* "ok", "infeasible", "failed" */

/* One evaluation. */
typedef struct uloEval {
  int start;                 /* 1-based start */
  int index;                 /* 1-based evaluation within its start */
  double x[ULO_MAX_VARS];    /* the values set (exactly: x reads back from its text) */
  uloEvalStatus status;
  double objective;          /* goal value (uloResult.objective); NAN when failed */
  double violation;          /* sum of relative constraint violations; 0 when met */
  char* message;             /* why it failed (owned); NULL unless failed */
  char* row;                 /* its history CSV row with newline (owned) */
} uloEval;

/* One local search. */
typedef struct uloStart {
  double x0[ULO_MAX_VARS];   /* starting point */
  long budget;               /* its share of max_evals */
  long evaluations;
  long failed;
  int nlopt_result;          /* nlopt_result of nlopt_optimize */
  const char* stop;          /* "xtol", "ftol", "maxeval", "forced", "failure", ... */
  int converged;             /* 1: stopped by its tolerance, not by the budget or a failure */
  long best;                 /* index into uloResult.eval of its best evaluation; -1 none */
} uloStart;

typedef struct uloResult {
  int nvar, nscenes;
  const char* algorithm;     /* "LN_BOBYQA" or "LN_COBYLA" (NLopt) */
  int nstarts;
  uloStart* start;           /* nstarts */
  uloEval* eval;             /* every evaluation, start by start in order */
  long nevals;
  long failed_runs;
  long best;                 /* index into eval of the best evaluation; -1: every run failed */
  int feasible;              /* the best point meets every constraint */
  int converged;             /* the best point's start converged */
  double objective;          /* at the best point: ULO_MINIMIZE/ULO_MAXIMIZE the metric summed
                                over the scenes, ULO_TARGET the sum of squared misfits */
  double x[ULO_MAX_VARS];    /* the best point */
  /* at the best point, per scene (nscenes each; valid if best >= 0): */
  ulsScene* scene;           /* the finished scenes */
  ulResult* run;             /* their results */
  uleInfo* info;             /* their engine information */
} uloResult;

/* Runs the search. pb must have passed ulo_problem_check. Every run failing is not an
 * error of the call (result->best = -1); UL_OK, UL_ERR_ARG (bad options: starts < 1 after
 * defaults, xtol <= 0, x0 outside the bounds, a budget below 2 nvar + 3 evaluations per
 * start), UL_ERR_NOMEM, UL_ERR_BACKEND (threads, NLopt) with a message. Free the result
 * with ulo_result_destroy (also after a failure). Nullable: err. */
ulStatus ulo_solve(const uloProblem* pb, const uloOptions* o, uloResult* result, char* err,
                   size_t err_sz);
void ulo_result_destroy(uloResult* r); /* NULL is a no-op */

/* Metric m of scene s at the best point (NAN if there is none). */
double ulo_result_metric(const uloResult* r, int s, const ulMetricDef* m);

/* ---- history ------------------------------------------------------------------------- */

/* The history CSV: start, eval, one column per varied key, objective, status (ok,
 * infeasible, failed), then per scene the sweep columns of the metrics table (speed,
 * distance, ..., mode, steps; ul/metrics.h) followed by any metric of the goal, targets
 * or constraints that is not one of them, prefixed "NAME." with NAME the scene file's
 * stem when there are several scenes (scene index "sK." if stems repeat), and last the
 * message (quoted). Empty metric fields for a failed evaluation. */
ulStatus ulo_history_header(const uloProblem* pb, char* buf, size_t sz);

/* Writes the header and every evaluation's row, in start and evaluation order, to path
 * through path.tmp and a rename, so a reader never sees half a file. UL_ERR_IO. */
ulStatus ulo_history_write(const uloProblem* pb, const uloResult* r, const char* path, char* err,
                           size_t err_sz);

/* ---- the command `undulab optimize` (optimize_command.c) ------------------------------
 * What the program and the Python module (undulab.optimize) share beyond the problem and
 * the search: the parsing and checks of the command's options, with the program's
 * messages ("--starts: expected an integer 1..10000, got '0'"; the program prints them
 * after "undulab optimize: "), and the JSON document of `undulab optimize --json`. */

#define ULO_DEFAULT_TARGET_TOL 0.01 /* --target-tol */

/* Fills pb (initialised, no scenes needed) from the command's specs: exactly one goal
 * (minimize, maximize, or ntarget >= 1 targets), at least one varied key; then every
 * --vary, the metric, every --target and every --constraint in that order. Nullable:
 * minimize, maximize (and the arrays when their count is 0). UL_OK, or the first error
 * (UL_ERR_PARSE / UL_ERR_RANGE: the program's exit code 2) with its message. */
ulStatus ulo_problem_parse(uloProblem* pb, const char* const* vary, int nvary,
                           const char* minimize, const char* maximize,
                           const char* const* target, int ntarget,
                           const char* const* constraint, int ncon, char* err, size_t err_sz);

/* Parses the value of one option of the command into o (initialised by
 * ulo_options_default) or *target_tol (ULO_DEFAULT_TARGET_TOL unless given):
 *   --starts N       an integer 1..10000          --seed S       a non-negative integer
 *   --threads N      an integer 0..1024 (0: all)  --max-evals N  an integer 1..100000000
 *   --xtol REL       in (0, 1)                    --target-tol REL  > 0
 * UL_OK; UL_ERR_PARSE with the message; UL_ERR_ARG for another option name. Nullable:
 * target_tol (then --target-tol is UL_ERR_ARG). */
ulStatus ulo_option_parse(const char* opt, const char* value, uloOptions* o, double* target_tol,
                          char* err, size_t err_sz);

/* --from KEY=VALUE...: start 0 begins at these values of the varied keys (the others at
 * the middle of their range; o->have_x0 = 1). n = 0 leaves o as it is. UL_OK or
 * UL_ERR_PARSE (not a --vary key, a value outside its bounds) with the message. */
ulStatus ulo_options_from(const uloProblem* pb, const char* const* from, int n, uloOptions* o,
                          char* err, size_t err_sz);

/* The outcome that gives the program's exit code 1 (r->best >= 0): 0 every constraint
 * met and every target within target_tol; 1 a constraint is not met at the best point;
 * 2 a target is missed by more than target_tol. */
int ulo_result_verdict(const uloProblem* pb, const uloResult* r, double target_tol);

/* Writes the document of `undulab optimize --json` (r->best >= 0): algorithm,
 * start_points, goal, metric (minimize/maximize), best, objective, feasible, target_tol and
 * misfits (targets), constraints, evaluations, starts, converged, failed_runs, seed,
 * local (per start), metrics (the run JSON of `undulab run --json` at the best point,
 * ulc_run_json; an array with several scenes). Numbers %.17g, non-finite as null; ends
 * with a newline. seed: the seed of the search (o->seed). */
void ulo_result_json(FILE* f, const uloProblem* pb, const uloResult* r, uint64_t seed,
                     double target_tol);

#ifdef __cplusplus
}
#endif

#endif /* UL_OPTIMIZE_H */
