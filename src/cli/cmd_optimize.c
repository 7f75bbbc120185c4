/* undulab optimize: minimises or maximises a metric of `undulab run --json`, or fits
 * metrics to targets, over scene keys (the optimisation library, ul/optimize.h: NLopt's
 * BOBYQA / COBYLA from scrambled-Halton starting points, the starts on threads), and
 * prints the best point with the run at it (table, or one JSON object). --history writes
 * every evaluation as CSV. The output does not depend on --threads.
 *
 * Exit codes: 0 done; 1 a constraint is not met or a target is missed by more than
 * --target-tol; 2 bad usage or input (nothing runs); 3 every run failed, an engine that
 * is not available, or an internal failure.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_util.h"
#include "ul/optimize.h"

#define CMD "optimize"

/* Prints text wrapped at about 88 columns, continuation lines indented by indent. */
static void wrapped(FILE* f, const char* text, int col, const char* indent) {
  int first = 1;
  for (const char* p = text; *p;) {
    while (*p == ' ') ++p;
    int n = 0;
    while (p[n] && p[n] != ' ') ++n;
    if (n == 0) break;
    if (!first && col + 1 + n > 88) {
      fprintf(f, "\n%s", indent);
      col = (int)strlen(indent);
      first = 1;
    }
    if (!first) {
      fputc(' ', f);
      ++col;
    }
    fprintf(f, "%.*s", n, p);
    col += n;
    first = 0;
    p += n;
  }
  fputc('\n', f);
}

static void usage(FILE* f) {
  char list[1024];
  ulo_metric_list(list, sizeof list);
  fprintf(f,
          "usage: undulab optimize [SCENE...] --vary KEY=LO:HI[:log]...\n"
          "                        (--minimize METRIC | --maximize METRIC | --target METRIC[=VALUE]...)\n"
          "                        [--constraint METRIC>=V | METRIC<=V]... [--target-tol REL]\n"
          "                        [--starts N] [--seed S] [--threads N] [--max-evals N]\n"
          "                        [--xtol REL] [--from KEY=VALUE]... [--history FILE.csv]\n"
          "                        [--set section.key=value]... [--engine NAME] [--json] [--quiet]\n"
          "\n"
          "Searches the box of the --vary keys for the point that minimises or maximises a\n"
          "metric, or fits metrics to targets, running the scene (default: the built-in base\n"
          "case) at every point. With several scenes every point runs each of them: the\n"
          "objective is summed over the scenes and a constraint must hold in each.\n"
          "\n"
          "options:\n"
          "  --vary KEY=LO:HI[:log]   a varied scene key (any key that takes a number,\n"
          "                           scenes/README.md) between LO and HI, searched on a\n"
          "                           linear (default) or log scale; repeatable\n"
          "  --minimize METRIC        minimise METRIC (summed over the scenes)\n"
          "  --maximize METRIC        maximise METRIC\n"
          "  --target METRIC=VALUE    fit: minimise the sum of squared relative misfits\n"
          "                           ((m - VALUE) / VALUE)^2; repeatable. METRIC alone takes\n"
          "                           each scene's [expect] METRIC, METRIC=expect.NAME each\n"
          "                           scene's [expect] NAME (a reported number in another unit)\n"
          "  --target-tol REL         a target is met within REL (default 0.01)\n"
          "  --constraint M>=V, M<=V  keep metric M above / below V; repeatable\n"
          "  --starts N               starting points of the local searches (default 4 + 4 x\n"
          "                           the number of --vary keys); 1 = one local search\n"
          "  --seed S                 scrambles the starting points (default 1)\n"
          "  --threads N              worker threads 1..1024, one start each (default: online\n"
          "                           processors); the result does not depend on it\n"
          "  --max-evals N            evaluation budget, shared evenly by the starts (default\n"
          "                           20 x (keys + 1) per start)\n"
          "  --xtol REL               a local search ends when a step moves every variable by\n"
          "                           less than REL of its range (log scale: of its log range;\n"
          "                           default 1e-4)\n"
          "  --from KEY=VALUE         start 0 begins here instead of at the first sequence\n"
          "                           point (keys not given: the middle of their range);\n"
          "                           with --starts 1, a local search from this point\n"
          "  --history FILE.csv       write every evaluation: start, eval, the varied values,\n"
          "                           objective, status (ok, infeasible, failed), the metrics,\n"
          "                           message (written to FILE.csv.tmp, renamed when complete)\n"
          "  --set section.key=value  fixed override of every scene, as for `undulab run`\n"
          "  --engine NAME            engine of every run (default native)\n"
          "  --json                   one JSON object instead of the table\n"
          "  --quiet                  no progress (with ETA) or summary on stderr\n"
          "  -h, --help               this text\n");
  fputs("\nMETRIC (a numeric key of `undulab run --json`): ", f);
  wrapped(f, list, 47, "  ");
  fprintf(f,
          "\n"
          "Method: the box is mapped onto [0,1]^d (log keys through log x). Start s begins at\n"
          "point s of a Halton sequence with digits scrambled by the seed, and is refined by\n"
          "NLopt's LN_BOBYQA (LN_COBYLA with constraints). The best evaluation of all starts\n"
          "wins (ties: the earlier start). A point whose scene is rejected or whose run fails\n"
          "is infeasible: counted (failed_runs), recorded, never fatal.\n"
          "\n"
          "JSON keys: algorithm, goal, metric (minimize/maximize), best (key -> value),\n"
          "objective (the metric, or the sum of squared misfits), feasible, misfits (per scene\n"
          "and target: target, value, misfit), constraints (per scene: bound, value, met),\n"
          "evaluations, starts, converged, failed_runs, seed, local (per start: x0, x,\n"
          "objective, evaluations, failed, stop), metrics (the run JSON of `undulab run` at\n"
          "the best point; an array of them with several scenes).\n"
          "\n"
          "exit codes:\n"
          "  0  done\n"
          "  1  a constraint is not met, or a target missed by more than --target-tol\n"
          "  2  bad usage or input (unknown metric or key, LO >= HI, log scale with LO <= 0,\n"
          "     a --history that cannot be created: checked before the search)\n"
          "  3  every run failed, the engine is not available, an internal failure, or a\n"
          "     write failed (full disk, closed stdout; no history file is left)\n");
}

/* ---- options ---------------------------------------------------------------------------- */

#define MAX_SPECS 64

typedef struct Specs {
  const char* v[MAX_SPECS];
  int n;
} Specs;

typedef struct Scenes {
  const char* path[ULO_MAX_SCENES];
  int n;
} Scenes;

static int take_spec(const char* cmd, const char* opt, const char* v, void* target) {
  Specs* s = target;
  if (s->n == MAX_SPECS) {
    ul_cli_error(cmd, "%s: given more than %d times", opt, MAX_SPECS);
    return -1;
  }
  s->v[s->n++] = v;
  return 0;
}

static int take_scene(const char* cmd, const char* arg, void* user) {
  Scenes* s = user;
  if (s->n == ULO_MAX_SCENES) {
    ul_cli_error(cmd, "at most %d scenes", ULO_MAX_SCENES);
    return -1;
  }
  s->path[s->n++] = arg;
  return 0;
}

/* --starts, --seed, --threads, --max-evals, --xtol, --target-tol: checked by the library
 * (ulo_option_parse), as the Python module checks them. */
typedef struct Search {
  uloOptions o;
  double target_tol;
} Search;

static int take_option(const char* cmd, const char* opt, const char* v, void* target) {
  Search* s = target;
  char err[512] = "";
  if (ulo_option_parse(opt, v, &s->o, &s->target_tol, err, sizeof err) != UL_OK) {
    ul_cli_error(cmd, "%s", err);
    return -1;
  }
  return 0;
}

/* ---- progress on stderr (as for sweeps: redrawn on a terminal, a line every 10 s
 * otherwise, with ETA) ----------------------------------------------------------------- */

typedef struct Progress {
  int enabled, tty, shown;
  double start, last;
  const char* metric; /* shown with the best value */
} Progress;

static void fmt_time(double s, char* out, size_t sz) {
  if (s < 0) s = 0;
  long t = (long)(s + 0.5);
  if (t >= 3600) {
    snprintf(out, sz, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    snprintf(out, sz, "%02ld:%02ld", t / 60, t % 60);
  }
}

static void on_progress(const uloProgress* pr, void* user) {
  Progress* p = user;
  if (!p->enabled) return;
  double now = ul_cli_wall();
  if (now - p->last < (p->tty ? 0.2 : 10.0) && pr->starts_done < pr->starts) return;
  p->last = now;
  double el = now - p->start;
  char e1[32], e2[32], best[64] = "-";
  fmt_time(el, e1, sizeof e1);
  /* the budget is an upper bound: converged starts end early */
  fmt_time(pr->evaluations > 0 ? el / (double)pr->evaluations * (double)(pr->budget - pr->evaluations) : 0,
           e2, sizeof e2);
  if (!isnan(pr->best)) snprintf(best, sizeof best, "%.6g", pr->best);
  fprintf(stderr, "%sundulab optimize: %ld/%ld evaluations (%ld failed), %d/%d starts done, best %s %s, %s elapsed, ETA <= %s%s",
          p->tty ? "\r" : "", pr->evaluations, pr->budget, pr->failed, pr->starts_done, pr->starts,
          p->metric, best, e1, e2, p->tty ? "   " : "\n");
  fflush(stderr);
  p->shown = p->tty;
}

static void progress_end(Progress* p) {
  if (p->shown) {
    fputs("\r\033[K", stderr);
    fflush(stderr);
    p->shown = 0;
  }
}

/* ---- output --------------------------------------------------------------------------------- */

static const char* goal_name(uloGoal g) {
  return g == ULO_MAXIMIZE ? "maximize" : (g == ULO_TARGET ? "target" : "minimize");
}

static const char* scene_name(const ulsScene* sc) { return sc->path[0] ? sc->path : "(built-in default)"; }

static void write_table(FILE* f, const uloProblem* pb, const uloResult* r, uint64_t seed, double tol) {
  const char* unit = pb->metric && strcmp(pb->metric->unit, "1") ? pb->metric->unit : "";
  if (pb->goal == ULO_TARGET) {
    fprintf(f, "fit of %d target%s", pb->ntarget * pb->nscenes, pb->ntarget * pb->nscenes > 1 ? "s" : "");
  } else {
    fprintf(f, "%s %s", goal_name(pb->goal), pb->metric->name);
  }
  for (int k = 0; k < pb->ncon; ++k) {
    fprintf(f, "%s %s %s %.10g", k ? "," : " subject to", pb->con[k].metric->name,
            pb->con[k].upper ? "<=" : ">=", pb->con[k].bound);
  }
  fprintf(f, "\n\nbest point%s:\n", r->feasible ? "" : " (INFEASIBLE: a constraint is not met)");
  for (int i = 0; i < pb->nvar; ++i) {
    const uloVar* v = &pb->var[i];
    fprintf(f, "  %-24s %-16.10g in [%.10g, %.10g]%s\n", v->key, r->x[i], v->lo, v->hi,
            v->log ? " (log)" : "");
  }
  if (pb->goal == ULO_TARGET) {
    fprintf(f, "  %-24s %-16.6g sum of squared relative misfits\n", "objective", r->objective);
    fprintf(f, "\nmisfits (tolerance %g):\n", tol);
    for (int s = 0; s < pb->nscenes; ++s) {
      for (int t = 0; t < pb->ntarget; ++t) {
        const ulMetricDef* m = pb->target[t].metric;
        double T = ulo_target_value(pb, s, t);
        double v = ulo_result_metric(r, s, m);
        fprintf(f, "  %-24s %-18s %-13.6g target %-13.6g %+8.3f%%  %s\n",
                pb->nscenes > 1 ? scene_name(pb->scene[s]) : "", m->name, v, T, 100 * (v - T) / T,
                fabs((v - T) / T) <= tol ? "met" : "MISSED");
      }
    }
  } else {
    fprintf(f, "  %-24s %-16.10g %s\n", pb->metric->name, r->objective, unit);
  }
  if (pb->ncon > 0) {
    fprintf(f, "\nconstraints:\n");
    for (int s = 0; s < pb->nscenes; ++s) {
      for (int k = 0; k < pb->ncon; ++k) {
        const uloConstraint* c = &pb->con[k];
        double v = ulo_result_metric(r, s, c->metric);
        int met = c->upper ? v <= c->bound : v >= c->bound;
        fprintf(f, "  %-24s %-18s %-13.10g %s %-10.6g %s\n",
                pb->nscenes > 1 ? scene_name(pb->scene[s]) : "", c->metric->name, v,
                c->upper ? "<=" : ">=", c->bound, met ? "met" : "NOT MET");
      }
    }
  }
  fprintf(f, "\nsearch: %d start%s (scrambled Halton, seed %llu) x NLopt %s; %ld evaluations, %ld failed runs; the best start %s\n",
          r->nstarts, r->nstarts > 1 ? "s" : "", (unsigned long long)seed, r->algorithm, r->nevals,
          r->failed_runs, r->converged ? "converged" : "did NOT converge (budget spent: raise --max-evals)");
  fprintf(f, "  %-5s %-14s %-6s %-8s", "start", "objective", "evals", "stop");
  for (int i = 0; i < pb->nvar; ++i) fprintf(f, " %-14s", pb->var[i].key);
  fputc('\n', f);
  for (int s = 0; s < r->nstarts; ++s) {
    const uloStart* st = &r->start[s];
    const uloEval* b = st->best >= 0 ? &r->eval[st->best] : NULL;
    fprintf(f, "  %-5d %-14.8g %-6ld %-8s", s + 1, b ? b->objective : NAN, st->evaluations, st->stop);
    for (int i = 0; i < pb->nvar; ++i) fprintf(f, " %-14.8g", b ? b->x[i] : NAN);
    fprintf(f, "%s%s\n", b && b->status == ULO_EVAL_INFEASIBLE ? "  infeasible" : "",
            b && r->best >= 0 && b == &r->eval[r->best] ? "  <- best" : "");
  }
  const uleEngine* e = pb->engine ? pb->engine : ule_engine_at(0);
  for (int s = 0; s < pb->nscenes; ++s) {
    fprintf(f, "\nrun at the best point:\n");
    ul_cli_result_table(f, e, &r->scene[s], &r->run[s], &r->info[s]);
  }
}

/* ---- the command ---------------------------------------------------------------------------- */

int ul_cmd_optimize(int argc, char** argv) {
  ulCliSceneArgs sa;
  memset(&sa, 0, sizeof sa);
  Scenes scenes;
  memset(&scenes, 0, sizeof scenes);
  Specs vary = {{0}, 0}, target = {{0}, 0}, cons = {{0}, 0}, from = {{0}, 0};
  Search search;
  ulo_options_default(&search.o);
  search.target_tol = ULO_DEFAULT_TARGET_TOL;
  const char* minimize = NULL;
  const char* maximize = NULL;
  const char* history = NULL;
  const char* engine_name = ule_engine_at(0)->name;
  int json = 0, quiet = 0;
  const ulCliOpt opts[] = {
      {"--json", UL_OPT_FLAG, &json, NULL},
      {"--quiet", UL_OPT_FLAG, &quiet, NULL},
      {"--set", UL_OPT_SET, &sa, NULL},
      {"--vary", UL_OPT_CALL, &vary, take_spec},
      {"--minimize", UL_OPT_TEXT, &minimize, NULL},
      {"--maximize", UL_OPT_TEXT, &maximize, NULL},
      {"--target-tol", UL_OPT_CALL, &search, take_option},
      {"--target", UL_OPT_CALL, &target, take_spec},
      {"--constraint", UL_OPT_CALL, &cons, take_spec},
      {"--starts", UL_OPT_CALL, &search, take_option},
      {"--seed", UL_OPT_CALL, &search, take_option},
      {"--threads", UL_OPT_CALL, &search, take_option},
      {"--max-evals", UL_OPT_CALL, &search, take_option},
      {"--xtol", UL_OPT_CALL, &search, take_option},
      {"--from", UL_OPT_CALL, &from, take_spec},
      {"--history", UL_OPT_TEXT, &history, NULL},
      {"--engine", UL_OPT_TEXT, &engine_name, NULL},
  };
  int rc = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), take_scene,
                        &scenes);
  if (rc == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (rc != UL_EXIT_OK) return rc;

  /* the problem: everything that can be checked before a scene is read */
  uloProblem pb;
  ulo_problem_init(&pb);
  char err[2048] = "";
  ulStatus st = ulo_problem_parse(&pb, vary.v, vary.n, minimize, maximize, target.v, target.n,
                                  cons.v, cons.n, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    ulo_problem_destroy(&pb);
    return UL_EXIT_USAGE;
  }

  /* the engine must exist (usage), then the scenes, then the engine must be available */
  {
    const uleEngine* probe = NULL;
    if (ule_spec_parse(engine_name, &probe, pb.variant, sizeof pb.variant, err, sizeof err) != UL_OK) {
      ul_cli_error(CMD, "--engine %s: %s", engine_name, err);
      ulo_problem_destroy(&pb);
      return UL_EXIT_USAGE;
    }
  }
  ulsScene* sc = malloc(sizeof *sc);
  if (!sc) {
    ul_cli_error(CMD, "out of memory");
    ulo_problem_destroy(&pb);
    return UL_EXIT_NUMERIC;
  }
  for (int s = 0; s < (scenes.n ? scenes.n : 1) && rc == UL_EXIT_OK; ++s) {
    sa.path = scenes.n ? scenes.path[s] : NULL;
    rc = ul_cli_scene_load(CMD, &sa, sc);
    if (rc == UL_EXIT_OK && ulo_problem_add_scene(&pb, sc, err, sizeof err) != UL_OK) {
      ul_cli_error(CMD, "%s", err);
      rc = UL_EXIT_NUMERIC;
    }
  }
  free(sc);
  if (rc == UL_EXIT_OK) {
    st = ulo_problem_check(&pb, err, sizeof err);
    if (st != UL_OK) {
      ul_cli_error(CMD, "%s", err);
      rc = ul_cli_exit_code(st);
    }
  }
  uloOptions o = search.o;
  if (rc == UL_EXIT_OK && ulo_options_from(&pb, from.v, from.n, &o, err, sizeof err) != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    rc = UL_EXIT_USAGE;
  }
  if (rc == UL_EXIT_OK) {
    int code = UL_EXIT_OK;
    pb.engine = ul_cli_engine(CMD, engine_name, NULL, 0, &code);
    if (!pb.engine) rc = code;
  }
  if (rc != UL_EXIT_OK) {
    ulo_problem_destroy(&pb);
    return rc;
  }

  /* the history file must be possible before the search (written after it) */
  if (history && ul_cli_output_probe(CMD, "--history", history) != 0) {
    ulo_problem_destroy(&pb);
    return UL_EXIT_USAGE;
  }

  /* the search */
  Progress prog;
  memset(&prog, 0, sizeof prog);
  prog.enabled = !quiet;
  prog.tty = isatty(fileno(stderr));
  prog.start = prog.last = ul_cli_wall();
  prog.metric = pb.metric ? pb.metric->name : "misfit";
  o.progress = on_progress;
  o.user = &prog;
  uloResult res;
  st = ulo_solve(&pb, &o, &res, err, sizeof err);
  progress_end(&prog);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    rc = st == UL_ERR_ARG ? UL_EXIT_USAGE : UL_EXIT_NUMERIC;
    goto done;
  }
  if (history && ulo_history_write(&pb, &res, history, err, sizeof err) != UL_OK) {
    ul_cli_error(CMD, "--history: %s", err);
    rc = UL_EXIT_NUMERIC;
    goto done;
  }
  if (!quiet) {
    fprintf(stderr, "undulab optimize: %ld evaluations in %d starts (%ld failed runs) in %.1f s%s%s\n",
            res.nevals, res.nstarts, res.failed_runs, ul_cli_wall() - prog.start,
            history ? " -> " : "", history ? history : "");
  }
  if (res.best < 0) {
    const char* why = res.nevals > 0 && res.eval[0].message ? res.eval[0].message : "";
    ul_cli_error(CMD, "every run failed (%ld runs); the first: %s", res.nevals, why);
    rc = UL_EXIT_NUMERIC;
    goto done;
  }
  if (json) {
    ulo_result_json(stdout, &pb, &res, o.seed, search.target_tol);
  } else {
    write_table(stdout, &pb, &res, o.seed, search.target_tol);
  }
  if (ul_cli_stdout_check(CMD) != UL_EXIT_OK) rc = UL_EXIT_NUMERIC;
  if (rc == UL_EXIT_OK) {
    const int verdict = ulo_result_verdict(&pb, &res, search.target_tol);
    if (verdict != 0) {
      ul_cli_error(CMD, "%s", verdict == 1 ? "a constraint is not met at the best point"
                                           : "a target is missed by more than --target-tol");
      rc = UL_EXIT_TOLERANCE;
    }
  }
done:
  ulo_result_destroy(&res);
  ulo_problem_destroy(&pb);
  return rc;
}
