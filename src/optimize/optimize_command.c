/* undulab optimisation: what the command `undulab optimize` and the Python module
 * (undulab.optimize) share beyond the problem and the search (ul/optimize.h): the
 * parsing and checks of the command's options, the verdict of exit code 1, and the JSON
 * document of `undulab optimize --json`. The run JSON at the best point is the one
 * writer of `undulab run --json` (ulc_run_json, ul_compare). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/compare.h" /* ulc_json_string, ulc_run_json */
#include "ul/optimize.h"

/* ---- options ------------------------------------------------------------------------------ */

ulStatus ulo_problem_parse(uloProblem* pb, const char* const* vary, int nvary,
                           const char* minimize, const char* maximize,
                           const char* const* target, int ntarget,
                           const char* const* constraint, int ncon, char* err, size_t err_sz) {
  if ((minimize != NULL) + (maximize != NULL) + (ntarget > 0) != 1) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "give one goal: --minimize METRIC, --maximize METRIC or --target METRIC=VALUE");
  }
  if (nvary <= 0) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary: give at least one varied key (--vary KEY=LO:HI[:log])");
  }
  ulStatus st = UL_OK;
  for (int k = 0; st == UL_OK && k < nvary; ++k) st = ulo_problem_add_var(pb, vary[k], err, err_sz);
  if (st == UL_OK && minimize) st = ulo_problem_set_metric(pb, ULO_MINIMIZE, minimize, err, err_sz);
  if (st == UL_OK && maximize) st = ulo_problem_set_metric(pb, ULO_MAXIMIZE, maximize, err, err_sz);
  for (int k = 0; st == UL_OK && k < ntarget; ++k) st = ulo_problem_add_target(pb, target[k], err, err_sz);
  for (int k = 0; st == UL_OK && k < ncon; ++k) {
    st = ulo_problem_add_constraint(pb, constraint[k], err, err_sz);
  }
  return st;
}

/* The whole string as a long in lo..hi. 0 ok, -1 not. */
static int parse_long(const char* s, long lo, long hi, long* out) {
  char* end = NULL;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi) return -1;
  *out = v;
  return 0;
}

/* The whole string as a finite double. 0 ok, -1 not. */
static int parse_double(const char* s, double* out) {
  char* end = NULL;
  double v = strtod(s, &end);
  if (end == s || *end != '\0' || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

ulStatus ulo_option_parse(const char* opt, const char* v, uloOptions* o, double* target_tol,
                          char* err, size_t err_sz) {
  long n = 0;
  double x = 0;
  if (!opt || !v || !o) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "ulo_option_parse: NULL argument");
  }
  if (strcmp(opt, "--starts") == 0) {
    if (parse_long(v, 1, 10000, &n) != 0) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: expected an integer 1..10000, got '%s'", opt, v);
    }
    o->starts = (int)n;
  } else if (strcmp(opt, "--threads") == 0) {
    if (parse_long(v, 1, 1024, &n) != 0) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: expected an integer 1..1024 (leave it out for all processors), got '%s'",
              opt, v);
    }
    o->threads = (int)n;
  } else if (strcmp(opt, "--max-evals") == 0) {
    if (parse_long(v, 1, 100000000, &n) != 0) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: expected an integer 1..100000000, got '%s'", opt, v);
    }
    o->max_evals = n;
  } else if (strcmp(opt, "--seed") == 0) {
    char* end = NULL;
    unsigned long long seed = 0;
    if (v[0] < '0' || v[0] > '9' || (seed = strtoull(v, &end, 10), *end != '\0')) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: expected a non-negative integer, got '%s'", opt, v);
    }
    o->seed = (uint64_t)seed;
  } else if (strcmp(opt, "--xtol") == 0) {
    if (parse_double(v, &x) != 0 || !(x > 0) || !(x < 1)) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: expected a fraction of the range in (0, 1), got '%s'", opt, v);
    }
    o->xtol = x;
  } else if (strcmp(opt, "--target-tol") == 0 && target_tol) {
    if (parse_double(v, &x) != 0 || !(x > 0)) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: expected a relative tolerance > 0, got '%s'", opt, v);
    }
    *target_tol = x;
  } else {
    return ul_fail(UL_ERR_ARG, err, err_sz, "%s: not an option of the search", opt);
  }
  return UL_OK;
}

ulStatus ulo_options_from(const uloProblem* pb, const char* const* from, int nfrom, uloOptions* o,
                          char* err, size_t err_sz) {
  if (nfrom <= 0) return UL_OK;
  for (int i = 0; i < pb->nvar; ++i) o->x0[i] = ulo_var_value(&pb->var[i], 0.5);
  for (int k = 0; k < nfrom; ++k) {
    const char* eq = strchr(from[k], '=');
    int found = -1;
    for (int i = 0; eq && i < pb->nvar; ++i) {
      size_t n = strlen(pb->var[i].key);
      if ((size_t)(eq - from[k]) == n && strncmp(from[k], pb->var[i].key, n) == 0) found = i;
    }
    double x = 0;
    if (!eq || found < 0) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--from %s: expected KEY=VALUE with KEY one of the --vary keys", from[k]);
    }
    if (parse_double(eq + 1, &x) != 0 || !(x >= pb->var[found].lo && x <= pb->var[found].hi)) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--from %s: VALUE must be a number in [%.10g, %.10g]", from[k],
              pb->var[found].lo, pb->var[found].hi);
    }
    o->x0[found] = x;
  }
  o->have_x0 = 1;
  return UL_OK;
}

/* ---- outcome ------------------------------------------------------------------------------ */

int ulo_result_verdict(const uloProblem* pb, const uloResult* r, double tol) {
  if (!r->feasible) return 1;
  if (pb->goal != ULO_TARGET) return 0;
  for (int s = 0; s < pb->nscenes; ++s) {
    for (int t = 0; t < pb->ntarget; ++t) {
      double T = ulo_target_value(pb, s, t);
      double v = ulo_result_metric(r, s, pb->target[t].metric);
      if (!(fabs((v - T) / T) <= tol)) return 2;
    }
  }
  return 0;
}

/* ---- JSON --------------------------------------------------------------------------------- */

static const char* goal_name(uloGoal g) {
  return g == ULO_MAXIMIZE ? "maximize" : (g == ULO_TARGET ? "target" : "minimize");
}

static void json_num(FILE* f, double v) {
  if (isfinite(v)) {
    fprintf(f, "%.17g", v);
  } else {
    fputs("null", f);
  }
}

static void json_point(FILE* f, const uloProblem* pb, const double* x) {
  fputc('{', f);
  for (int i = 0; i < pb->nvar; ++i) {
    if (i) fputs(", ", f);
    ulc_json_string(f, pb->var[i].key);
    fputs(": ", f);
    json_num(f, x[i]);
  }
  fputc('}', f);
}

/* The run JSON of scene s at the best point, indented by `indent` more spaces. */
static void json_run(FILE* f, const uloProblem* pb, const uloResult* r, int s, const char* indent) {
  char* buf = NULL;
  size_t n = 0;
  FILE* m = open_memstream(&buf, &n);
  const uleEngine* e = pb->engine ? pb->engine : ule_engine_at(0);
  if (m) {
    ulc_run_json(m, e, &r->scene[s], &r->run[s], &r->info[s]);
    fclose(m);
  }
  if (!buf) {
    ulc_run_json(f, e, &r->scene[s], &r->run[s], &r->info[s]);
    return;
  }
  while (n > 0 && buf[n - 1] == '\n') buf[--n] = '\0';
  for (size_t k = 0; k < n; ++k) {
    fputc(buf[k], f);
    if (buf[k] == '\n') fputs(indent, f);
  }
  free(buf);
}

static void json_scene(FILE* f, const ulsScene* sc) {
  if (sc->path[0]) {
    ulc_json_string(f, sc->path);
  } else {
    fputs("null", f);
  }
}

void ulo_result_json(FILE* f, const uloProblem* pb, const uloResult* r, uint64_t seed, double tol) {
  fprintf(f, "{\n  \"algorithm\": \"%s\",\n  \"start_points\": \"scrambled Halton\",\n", r->algorithm);
  fprintf(f, "  \"goal\": \"%s\",\n", goal_name(pb->goal));
  if (pb->metric) fprintf(f, "  \"metric\": \"%s\",\n", pb->metric->name);
  fputs("  \"best\": ", f);
  json_point(f, pb, r->x);
  fputs(",\n  \"objective\": ", f);
  json_num(f, r->objective);
  fprintf(f, ",\n  \"feasible\": %s,\n", r->feasible ? "true" : "false");
  if (pb->goal == ULO_TARGET) {
    fprintf(f, "  \"target_tol\": %.17g,\n  \"misfits\": [", tol);
    int first = 1;
    for (int s = 0; s < pb->nscenes; ++s) {
      for (int t = 0; t < pb->ntarget; ++t) {
        double T = ulo_target_value(pb, s, t);
        double v = ulo_result_metric(r, s, pb->target[t].metric);
        fputs(first ? "\n    {\"scene\": " : ",\n    {\"scene\": ", f);
        first = 0;
        json_scene(f, pb->scene[s]);
        fprintf(f, ", \"metric\": \"%s\", \"target\": ", pb->target[t].metric->name);
        json_num(f, T);
        fputs(", \"value\": ", f);
        json_num(f, v);
        fputs(", \"misfit\": ", f);
        json_num(f, (v - T) / T);
        fprintf(f, ", \"met\": %s}", fabs((v - T) / T) <= tol ? "true" : "false");
      }
    }
    fputs("\n  ],\n", f);
  }
  if (pb->ncon > 0) {
    fputs("  \"constraints\": [", f);
    int first = 1;
    for (int s = 0; s < pb->nscenes; ++s) {
      for (int k = 0; k < pb->ncon; ++k) {
        const uloConstraint* c = &pb->con[k];
        double v = ulo_result_metric(r, s, c->metric);
        int met = c->upper ? v <= c->bound : v >= c->bound;
        fputs(first ? "\n    {\"scene\": " : ",\n    {\"scene\": ", f);
        first = 0;
        json_scene(f, pb->scene[s]);
        fprintf(f, ", \"metric\": \"%s\", \"op\": \"%s\", \"bound\": ", c->metric->name,
                c->upper ? "<=" : ">=");
        json_num(f, c->bound);
        fputs(", \"value\": ", f);
        json_num(f, v);
        fprintf(f, ", \"met\": %s}", met ? "true" : "false");
      }
    }
    fputs("\n  ],\n", f);
  }
  fprintf(f, "  \"evaluations\": %ld,\n  \"starts\": %d,\n  \"converged\": %s,\n", r->nevals,
          r->nstarts, r->converged ? "true" : "false");
  fprintf(f, "  \"failed_runs\": %ld,\n  \"seed\": %llu,\n  \"local\": [", r->failed_runs,
          (unsigned long long)seed);
  for (int s = 0; s < r->nstarts; ++s) {
    const uloStart* st = &r->start[s];
    fprintf(f, "%s\n    {\"start\": %d, \"x0\": ", s ? "," : "", s + 1);
    json_point(f, pb, st->x0);
    fputs(", \"x\": ", f);
    if (st->best >= 0) {
      json_point(f, pb, r->eval[st->best].x);
    } else {
      fputs("null", f);
    }
    fputs(", \"objective\": ", f);
    json_num(f, st->best >= 0 ? r->eval[st->best].objective : NAN);
    fprintf(f, ", \"status\": \"%s\", \"evaluations\": %ld, \"failed\": %ld, \"stop\": \"%s\"}",
            st->best >= 0 ? ulo_eval_status_name(r->eval[st->best].status) : "failed",
            st->evaluations, st->failed, st->stop);
  }
  fputs("\n  ],\n  \"metrics\": ", f);
  if (pb->nscenes == 1) {
    json_run(f, pb, r, 0, "  ");
  } else {
    fputs("[\n    ", f);
    for (int s = 0; s < pb->nscenes; ++s) {
      if (s) fputs(",\n    ", f);
      json_run(f, pb, r, s, "    ");
    }
    fputs("\n  ]", f);
  }
  fputs("\n}\n", f);
}
