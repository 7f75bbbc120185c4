/* undulab optimisation: problems (scenes, varied keys, goal, constraints), the scrambled
 * Halton starting points, one evaluation, the NLopt local searches on threads, the
 * reduction to the best point and the history CSV. See ul/optimize.h for the contract.
 */
#include "ul/optimize.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <nlopt.h>

#include "outfile.h"
#include "text.h"

/* ---- small helpers -------------------------------------------------------------------- */

static void trim_copy(char* dst, size_t dst_sz, const char* b, const char* e) {
  while (b < e && (*b == ' ' || *b == '\t')) ++b;
  while (e > b && (e[-1] == ' ' || e[-1] == '\t')) --e;
  size_t n = (size_t)(e - b);
  if (n >= dst_sz) n = dst_sz - 1;
  memcpy(dst, b, n);
  dst[n] = '\0';
}

/* ---- problems ------------------------------------------------------------------------- */

void ulo_problem_init(uloProblem* pb) {
  memset(pb, 0, sizeof *pb);
  pb->goal = ULO_MINIMIZE;
}

void ulo_problem_destroy(uloProblem* pb) {
  if (!pb) return;
  for (int i = 0; i < pb->nscenes; ++i) free(pb->scene[i]);
  pb->nscenes = 0;
}

ulStatus ulo_problem_add_scene(uloProblem* pb, const ulsScene* base, char* err, size_t err_sz) {
  if (!pb || !base) return UL_ERR_ARG;
  if (pb->nscenes == ULO_MAX_SCENES) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "at most %d scenes", ULO_MAX_SCENES);
  }
  ulsScene* sc = malloc(sizeof *sc);
  if (!sc) {
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  }
  *sc = *base;
  pb->scene[pb->nscenes++] = sc;
  return UL_OK;
}

ulStatus ulo_problem_add_var(uloProblem* pb, const char* spec, char* err, size_t err_sz) {
  if (!pb || !spec) return UL_ERR_ARG;
  if (pb->nvar == ULO_MAX_VARS) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: at most %d varied keys", spec, ULO_MAX_VARS);
  }
  const char* eq = strchr(spec, '=');
  if (!eq) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: expected KEY=LO:HI or KEY=LO:HI:log", spec);
  }
  uloVar v;
  memset(&v, 0, sizeof v);
  char key[256];
  trim_copy(key, sizeof key, spec, eq);
  const char* dot = strchr(key, '.');
  if (!dot || dot == key || dot[1] == '\0' || strlen(key) >= ULO_KEY_MAX ||
      strpbrk(key, " =,;:+\t\n\v\f\r")) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: '%s' is not a scene key (section.key)", spec, key);
  }
  memcpy(v.key, key, strlen(key) + 1); /* shorter than ULO_KEY_MAX: checked above */
  for (int i = 0; i < pb->nvar; ++i) {
    if (strcmp(pb->var[i].key, v.key) == 0) {
      return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: %s is varied twice", spec, v.key);
    }
  }
  /* LO:HI[:log|:lin] */
  char text[256];
  trim_copy(text, sizeof text, eq + 1, eq + 1 + strlen(eq + 1));
  char* parts[4] = {0};
  int np = 0;
  for (char *p = text, *c; np < 4; p = c + 1) {
    parts[np++] = p;
    c = strchr(p, ':');
    if (!c) break;
    *c = '\0';
  }
  if (np < 2 || np > 3 || strchr(parts[np - 1], ':')) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: expected KEY=LO:HI or KEY=LO:HI:log", spec);
  }
  char lo[64], hi[64], sc[16] = "lin";
  trim_copy(lo, sizeof lo, parts[0], parts[0] + strlen(parts[0]));
  trim_copy(hi, sizeof hi, parts[1], parts[1] + strlen(parts[1]));
  if (np == 3) trim_copy(sc, sizeof sc, parts[2], parts[2] + strlen(parts[2]));
  if (!ul_text_parse_double(lo, &v.lo) || !ul_text_parse_double(hi, &v.hi)) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: LO and HI must be finite numbers", spec);
  }
  if (strcmp(sc, "log") == 0) {
    v.log = 1;
  } else if (strcmp(sc, "lin") != 0) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: the scale must be 'log' or 'lin' (got '%s')", spec, sc);
  }
  if (!(v.lo < v.hi)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: LO = %.10g must be < HI = %.10g", spec, v.lo, v.hi);
  }
  if (v.log && !(v.lo > 0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: a log scale needs LO > 0 (got %.10g)", spec, v.lo);
  }
  pb->var[pb->nvar++] = v;
  return UL_OK;
}

const ulMetricDef* ulo_metric(const char* name) {
  const ulMetricDef* m = ul_metric_find(name);
  if (!m || !(m->flags & UL_METRIC_RUN)) return NULL;
  if (m->type != UL_METRIC_REAL && m->type != UL_METRIC_INT && m->type != UL_METRIC_LONG) return NULL;
  return m;
}

void ulo_metric_list(char* out, size_t out_sz) {
  ulTextBuf b = {out, out_sz, 0, 0};
  if (out_sz) out[0] = '\0';
  for (int i = 0; i < ul_metric_count(); ++i) {
    const ulMetricDef* m = ul_metric_at(i);
    if (ulo_metric(m->name) == m) ul_text_printf(&b, "%s%s", b.n ? ", " : "", m->name);
  }
}

static const char* goal_option(uloGoal g) {
  return g == ULO_MAXIMIZE ? "--maximize" : "--minimize";
}

ulStatus ulo_problem_set_metric(uloProblem* pb, uloGoal goal, const char* name, char* err,
                                size_t err_sz) {
  if (!pb || !name || (goal != ULO_MINIMIZE && goal != ULO_MAXIMIZE)) return UL_ERR_ARG;
  if (pb->ntarget > 0 || pb->metric) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "%s %s: give one goal: --minimize, --maximize or --target", goal_option(goal),
            name);
  }
  const ulMetricDef* m = ulo_metric(name);
  if (!m) {
    char list[1024];
    ulo_metric_list(list, sizeof list);
    return ul_fail(UL_ERR_PARSE, err, err_sz, "%s %s: unknown metric (numeric keys of `undulab run --json`: %s)",
            goal_option(goal), name, list);
  }
  pb->goal = goal;
  pb->metric = m;
  return UL_OK;
}

/* "NAME" of a metric at the start of spec (letters, digits, '_'), into out. */
static const char* metric_name(const char* spec, char* out, size_t sz) {
  const char* s = spec;
  while (*s == ' ' || *s == '\t') ++s;
  size_t n = 0;
  while ((*s >= 'a' && *s <= 'z') || (*s >= '0' && *s <= '9') || *s == '_') {
    if (n + 1 < sz) out[n++] = *s;
    ++s;
  }
  out[n] = '\0';
  while (*s == ' ' || *s == '\t') ++s;
  return s;
}

static ulStatus unknown_metric(const char* opt, const char* spec, const char* name, char* err,
                               size_t err_sz) {
  char list[1024];
  ulo_metric_list(list, sizeof list);
  return ul_fail(UL_ERR_PARSE, err, err_sz, "%s %s: '%s' is not a metric (numeric keys of `undulab run --json`: %s)",
          opt, spec, name, list);
}

ulStatus ulo_problem_add_target(uloProblem* pb, const char* spec, char* err, size_t err_sz) {
  if (!pb || !spec) return UL_ERR_ARG;
  if (pb->metric) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--target %s: give one goal: --minimize, --maximize or --target", spec);
  }
  if (pb->ntarget == ULO_MAX_TARGETS) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--target %s: at most %d targets", spec, ULO_MAX_TARGETS);
  }
  uloTarget t;
  memset(&t, 0, sizeof t);
  char name[ULS_NAME_MAX];
  const char* rest = metric_name(spec, name, sizeof name);
  t.metric = ulo_metric(name);
  if (!t.metric) return unknown_metric("--target", spec, name, err, err_sz);
  if (*rest == '\0') {
    snprintf(t.expect, sizeof t.expect, "%s", name); /* the scenes' [expect] value */
  } else if (*rest != '=') {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--target %s: expected METRIC=VALUE, METRIC or METRIC=expect.NAME", spec);
  } else {
    char value[128];
    trim_copy(value, sizeof value, rest + 1, rest + 1 + strlen(rest + 1));
    if (strncmp(value, "expect.", 7) == 0) {
      if (!uls_metric_known(value + 7, 0)) {
        char list[512];
        ul_metric_list(0, list, sizeof list);
        return ul_fail(UL_ERR_PARSE, err, err_sz, "--target %s: '%s' is not an [expect] metric (%s)", spec, value + 7,
                list);
      }
      snprintf(t.expect, sizeof t.expect, "%.47s", value + 7); /* a metric name: short */
    } else if (!ul_text_parse_double(value, &t.value)) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--target %s: the target must be a finite number (or expect.NAME)", spec);
    } else if (t.value == 0) {
      return ul_fail(UL_ERR_RANGE, err, err_sz, "--target %s: a relative misfit needs a target other than 0", spec);
    }
  }
  for (int i = 0; i < pb->ntarget; ++i) {
    if (pb->target[i].metric == t.metric) {
      return ul_fail(UL_ERR_RANGE, err, err_sz, "--target %s: %s is targeted twice", spec, name);
    }
  }
  pb->target[pb->ntarget++] = t;
  pb->goal = ULO_TARGET;
  return UL_OK;
}

ulStatus ulo_problem_add_constraint(uloProblem* pb, const char* spec, char* err, size_t err_sz) {
  if (!pb || !spec) return UL_ERR_ARG;
  if (pb->ncon == ULO_MAX_CONSTRAINTS) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--constraint %s: at most %d constraints", spec, ULO_MAX_CONSTRAINTS);
  }
  uloConstraint c;
  memset(&c, 0, sizeof c);
  char name[ULS_NAME_MAX];
  const char* rest = metric_name(spec, name, sizeof name);
  if (name[0] == '\0' || (strncmp(rest, ">=", 2) != 0 && strncmp(rest, "<=", 2) != 0)) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--constraint %s: expected METRIC>=VALUE or METRIC<=VALUE", spec);
  }
  c.metric = ulo_metric(name);
  if (!c.metric) return unknown_metric("--constraint", spec, name, err, err_sz);
  c.upper = rest[0] == '<';
  if (!ul_text_parse_double(rest + 2, &c.bound)) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--constraint %s: the bound must be a finite number", spec);
  }
  pb->con[pb->ncon++] = c;
  return UL_OK;
}

double ulo_var_value(const uloVar* v, double u) {
  if (u <= 0) return v->lo;
  if (u >= 1) return v->hi;
  if (v->log) return exp(log(v->lo) + (log(v->hi) - log(v->lo)) * u);
  return v->lo + (v->hi - v->lo) * u;
}

/* The scaled coordinate of x (clamped to [0, 1]). */
static double var_scaled(const uloVar* v, double x) {
  double u = v->log ? (log(x) - log(v->lo)) / (log(v->hi) - log(v->lo)) : (x - v->lo) / (v->hi - v->lo);
  return u < 0 ? 0 : (u > 1 ? 1 : u);
}

double ulo_target_value(const uloProblem* pb, int s, int t) {
  const uloTarget* tg = &pb->target[t];
  if (!tg->expect[0]) return tg->value;
  const ulsEntry* e = uls_scene_expect(pb->scene[s], tg->expect);
  return e ? e->value : NAN;
}

static const char* scene_label(const ulsScene* sc) {
  return sc->path[0] ? sc->path : "the built-in scene";
}

ulStatus ulo_problem_check(const uloProblem* pb, char* err, size_t err_sz) {
  if (!pb) return UL_ERR_ARG;
  if (pb->nscenes == 0) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "no scene");
  }
  if (pb->nvar == 0) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary: give at least one varied key (--vary KEY=LO:HI)");
  }
  if ((pb->goal == ULO_TARGET && pb->ntarget == 0) || (pb->goal != ULO_TARGET && !pb->metric)) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "no goal: give --minimize METRIC, --maximize METRIC or --target METRIC=VALUE");
  }
  /* targets from [expect]: present and non-zero in every scene */
  for (int t = 0; t < pb->ntarget; ++t) {
    const uloTarget* tg = &pb->target[t];
    if (!tg->expect[0]) continue;
    for (int s = 0; s < pb->nscenes; ++s) {
      const ulsEntry* e = uls_scene_expect(pb->scene[s], tg->expect);
      if (!e) {
        return ul_fail(UL_ERR_RANGE, err, err_sz, "--target %s%s%s: %s has no [expect] %s (give --target %s=VALUE)",
                tg->metric->name, strcmp(tg->expect, tg->metric->name) ? "=expect." : "",
                strcmp(tg->expect, tg->metric->name) ? tg->expect : "", scene_label(pb->scene[s]),
                tg->expect, tg->metric->name);
      }
      if (e->value == 0) {
        return ul_fail(UL_ERR_RANGE, err, err_sz, "--target %s: [expect] %s of %s is 0: a relative misfit needs a target other than 0",
                tg->metric->name, tg->expect, scene_label(pb->scene[s]));
      }
    }
  }
  /* every varied key must take a number in every scene: LO, a point inside (not a round
     number, so that an integer key is caught) and HI */
  ulsScene* sc = malloc(sizeof *sc);
  if (!sc) return UL_ERR_NOMEM;
  ulStatus st = UL_OK;
  for (int i = 0; i < pb->nvar && st == UL_OK; ++i) {
    const uloVar* v = &pb->var[i];
    char spec[ULO_KEY_MAX + 96];
    snprintf(spec, sizeof spec, "%s=%.10g:%.10g%s", v->key, v->lo, v->hi, v->log ? ":log" : "");
    if (strncmp(v->key, "expect.", 7) == 0 || strncmp(v->key, "tolerance.", 10) == 0 ||
        strncmp(v->key, "scene.", 6) == 0) {
      st = ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: %s is not a model key (it does not change a run)", spec,
              v->key);
      break;
    }
    for (int s = 0; s < pb->nscenes && st == UL_OK; ++s) {
      const double probe[3] = {0, 0.3819660112501051, 1};
      int accepted = 0;
      char msg[512] = "", first[512] = "";
      for (int k = 0; k < 3; ++k) {
        char val[ULO_VALUE_MAX], assign[640];
        ul_text_shortest(ulo_var_value(v, probe[k]), val, sizeof val);
        snprintf(assign, sizeof assign, "%s=%s", v->key, val);
        *sc = *pb->scene[s];
        ulStatus r = uls_scene_set(sc, assign, msg, sizeof msg);
        if (r == UL_OK) {
          accepted = 1;
        } else if (r == UL_ERR_PARSE) {
          st = ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: %s does not take a number between LO and HI: %s", spec,
                  v->key, msg);
          break;
        } else if (!first[0]) {
          snprintf(first, sizeof first, "%s", msg);
        }
      }
      if (st == UL_OK && !accepted) {
        st = ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: no value between LO and HI is accepted (%s): %s", spec,
                scene_label(pb->scene[s]), first);
      }
    }
  }
  free(sc);
  return st;
}

/* ---- scrambled Halton points ------------------------------------------------------------ */

static const int kPrimes[ULO_MAX_VARS] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53};

static uint64_t splitmix64(uint64_t* s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* Radical inverse of i in base b with every digit position k mapped through its own random
 * permutation of 0..b-1 (drawn from seed, dimension and k): a digit-scrambled Halton
 * coordinate. All digits down to the double resolution are scrambled (also the leading zeros
 * of i), so the points are spread over (0, 1) rather than pinned to 0. */
void ulo_halton(uint64_t seed, long s, int d, double* u) {
  for (int j = 0; j < d && j < ULO_MAX_VARS; ++j) {
    int b = kPrimes[j];
    unsigned long long i = (unsigned long long)s;
    double scale = 1.0 / b, x = 0;
    for (int k = 0; scale > 1e-17; ++k, scale /= b) {
      int perm[53];
      for (int q = 0; q < b; ++q) perm[q] = q;
      uint64_t st = seed ^ (0xD1B54A32D192ED03ull * (uint64_t)(j + 1)) ^
                    (0x8CB92BA72F3D8DD7ull * (uint64_t)(k + 1));
      for (int q = b - 1; q > 0; --q) {
        int r = (int)(splitmix64(&st) % (uint64_t)(q + 1));
        int tmp = perm[q];
        perm[q] = perm[r];
        perm[r] = tmp;
      }
      x += perm[i % (unsigned long long)b] * scale;
      i /= (unsigned long long)b;
    }
    u[j] = x < 1 ? x : nextafter(1.0, 0.0);
  }
}

void ulo_options_default(uloOptions* o) {
  memset(o, 0, sizeof *o);
  o->seed = 1;
  o->xtol = 1e-4;
}

int ulo_default_starts(int nvar) { return 4 + 4 * nvar; }

long ulo_default_max_evals(int nvar, int starts) { return (long)starts * 20L * (nvar + 1); }

const char* ulo_eval_status_name(uloEvalStatus s) {
  switch (s) {
    case ULO_EVAL_OK: return "ok";
    case ULO_EVAL_INFEASIBLE: return "infeasible";
    case ULO_EVAL_FAILED: return "failed";
    default: return "?";
  }
}

/* ---- history columns -------------------------------------------------------------------- */

/* Metrics of the problem outside the sweep columns (the goal's, targets', constraints'), in
 * order of appearance, without repeats. */
static int extra_metrics(const uloProblem* pb, const ulMetricDef** out) {
  const ulMetricDef* cand[1 + ULO_MAX_TARGETS + ULO_MAX_CONSTRAINTS];
  int nc = 0, n = 0;
  if (pb->metric) cand[nc++] = pb->metric;
  for (int t = 0; t < pb->ntarget; ++t) cand[nc++] = pb->target[t].metric;
  for (int c = 0; c < pb->ncon; ++c) cand[nc++] = pb->con[c].metric;
  for (int i = 0; i < nc; ++i) {
    if (cand[i]->sweep > 0) continue;
    int seen = 0;
    for (int k = 0; k < n; ++k) seen |= out[k] == cand[i];
    if (!seen) out[n++] = cand[i];
  }
  return n;
}

/* Column prefix of scene s: "" for one scene, else the file's stem (or "sK."). */
static void scene_prefix(const uloProblem* pb, int s, char* out, size_t sz) {
  out[0] = '\0';
  if (pb->nscenes == 1) return;
  char stem[ULO_MAX_SCENES][128];
  for (int i = 0; i < pb->nscenes; ++i) {
    const char* p = pb->scene[i]->path;
    const char* slash = strrchr(p, '/');
    const char* base = slash ? slash + 1 : p;
    if (!*base) base = "default";
    snprintf(stem[i], sizeof stem[i], "%.127s", base);
    char* dot = strrchr(stem[i], '.');
    if (dot && dot != stem[i]) *dot = '\0';
    for (char* c = stem[i]; *c; ++c) {
      if (*c == ',' || *c == '"' || *c == '\n' || *c == '\r') *c = '_';
    }
  }
  for (int i = 0; i < pb->nscenes; ++i) {
    if (i != s && strcmp(stem[i], stem[s]) == 0) {
      snprintf(out, sz, "s%d.", s + 1);
      return;
    }
  }
  snprintf(out, sz, "%s.", stem[s]);
}

ulStatus ulo_history_header(const uloProblem* pb, char* buf, size_t sz) {
  ulTextBuf b = {buf, sz, 0, 0};
  ul_text_printf(&b, "start,eval");
  for (int i = 0; i < pb->nvar; ++i) ul_text_printf(&b, ",%s", pb->var[i].key);
  ul_text_printf(&b, ",objective,status");
  const ulMetricDef* extra[1 + ULO_MAX_TARGETS + ULO_MAX_CONSTRAINTS];
  int nx = extra_metrics(pb, extra);
  for (int s = 0; s < pb->nscenes; ++s) {
    char pre[160];
    scene_prefix(pb, s, pre, sizeof pre);
    for (int k = 1; ul_metric_nth(UL_ORDER_SWEEP, k); ++k) {
      ul_text_printf(&b, ",%s%s", pre, ul_metric_nth(UL_ORDER_SWEEP, k)->name);
    }
    for (int k = 0; k < nx; ++k) ul_text_printf(&b, ",%s%s", pre, extra[k]->name);
  }
  ul_text_printf(&b, ",message\n");
  return b.overflow ? UL_ERR_RANGE : UL_OK;
}

/* The metric columns of one scene (each with its leading comma); empty when ran = 0. */
static void scene_columns(ulTextBuf* b, const uloProblem* pb, const ulParams* p, const ulResult* r,
                          int ran) {
  const ulMetricDef* extra[1 + ULO_MAX_TARGETS + ULO_MAX_CONSTRAINTS];
  int nx = extra_metrics(pb, extra);
  int nsweep = 0;
  while (ul_metric_nth(UL_ORDER_SWEEP, nsweep + 1)) ++nsweep;
  for (int k = 0; k < nsweep + nx; ++k) {
    const ulMetricDef* m = k < nsweep ? ul_metric_nth(UL_ORDER_SWEEP, k + 1) : extra[k - nsweep];
    ul_text_printf(b, ",");
    if (!ran) continue;
    if (m->type == UL_METRIC_NAME) {
      ul_text_printf(b, "%s", ul_metric_text(m, p, r));
    } else if (m->type == UL_METRIC_REAL) {
      ul_text_num(b, ul_metric_real(m, p, r));
    } else {
      ul_text_printf(b, "%ld", ul_metric_long(m, p, r));
    }
  }
}

/* ---- one local search ------------------------------------------------------------------- */

#define ROW_MAX 65536
#define PENALTY_NONE 1e10 /* merit of a failed point before any point of its start ran */

typedef struct Shared {
  pthread_mutex_t lock;
  const uloProblem* pb;
  const uloOptions* o;
  int next;              /* next start to run */
  int nstarts;
  long budget;
  long evaluations, failed;
  int starts_done;
  double best;           /* progress only (timing-dependent): the best feasible objective */
  ulStatus fail;         /* internal failure (memory, NLopt) */
  char fail_msg[256];
  struct StartCtx* ctx;  /* nstarts */
} Shared;

typedef struct StartCtx {
  Shared* sh;
  int s;
  uloStart st;
  nlopt_opt opt;
  /* its evaluations */
  uloEval* ev;
  long nev, cap;
  /* the last evaluation, for the constraint callback at the same point */
  double last_u[ULO_MAX_VARS];
  int have_last;
  double last_merit;
  double last_con[ULO_MAX_CONSTRAINTS * ULO_MAX_SCENES];
  /* merit scale and the range of merits seen (penalty of failed points) */
  int have_ref, have_seen;
  double ref, seen_lo, seen_hi;
  /* scratch and best-so-far results, nscenes each */
  ulsScene* cur_scene;   /* scratch while the start runs (run_start allocates and frees) */
  ulResult* cur_run;
  uleInfo* cur_info;
  ulResult* best_run;    /* the start's best so far, kept until the reduction */
  uleInfo* best_info;
  char* row;
  char* cols;
  int stop;
} StartCtx;

static double goal_sign(const uloProblem* pb) { return pb->goal == ULO_MAXIMIZE ? -1.0 : 1.0; }

/* 1 if evaluation a is better than b (see the header: status, violation, objective). */
static int eval_better(const uloProblem* pb, const uloEval* a, const uloEval* b) {
  if (a->status != b->status) return a->status < b->status;
  if (a->status == ULO_EVAL_FAILED) return 0;
  if (a->status == ULO_EVAL_INFEASIBLE && a->violation != b->violation) {
    return a->violation < b->violation;
  }
  double sg = goal_sign(pb);
  return sg * a->objective < sg * b->objective;
}

static void internal_fail(StartCtx* c, ulStatus st, const char* msg) {
  Shared* sh = c->sh;
  pthread_mutex_lock(&sh->lock);
  if (sh->fail == UL_OK) {
    sh->fail = st;
    snprintf(sh->fail_msg, sizeof sh->fail_msg, "%s", msg);
  }
  pthread_mutex_unlock(&sh->lock);
  c->stop = 1;
}

/* Scene s at the point whose values are the texts val (one per key), finished. */
static ulStatus make_scene(const uloProblem* pb, int s, char val[][ULO_VALUE_MAX], ulsScene* sc,
                           char* m, size_t m_sz) {
  *sc = *pb->scene[s];
  ulStatus st = UL_OK;
  for (int i = 0; i < pb->nvar && st == UL_OK; ++i) {
    char assign[640];
    snprintf(assign, sizeof assign, "%s=%s", pb->var[i].key, val[i]);
    st = uls_scene_set(sc, assign, m, m_sz);
  }
  if (st == UL_OK) st = uls_scene_finish(sc, m, m_sz);
  return st;
}

/* Runs the point u (scaled) on every scene, records the evaluation and sets last_merit /
 * last_con for NLopt. */
static void evaluate(StartCtx* c, const double* u) {
  const uloProblem* pb = c->sh->pb;
  int nv = pb->nvar, ns = pb->nscenes;
  uloEval e;
  memset(&e, 0, sizeof e);
  e.start = c->s + 1;
  e.index = (int)c->st.evaluations + 1;
  char val[ULO_MAX_VARS][ULO_VALUE_MAX];
  for (int i = 0; i < nv; ++i) {
    double ui = u[i] < 0 ? 0 : (u[i] > 1 ? 1 : u[i]);
    ul_text_shortest(ulo_var_value(&pb->var[i], ui), val[i], sizeof val[i]);
    e.x[i] = strtod(val[i], NULL);
  }
  char msg[ULO_MSG_MAX] = "";
  ulTextBuf cols = {c->cols, ROW_MAX, 0, 0};
  int ran = 0; /* scenes that ran */
  double objective = 0, violation = 0;
  int ncv = 0;
  double con[ULO_MAX_CONSTRAINTS * ULO_MAX_SCENES];
  for (int s = 0; s < ns; ++s) {
    ulsScene* sc = &c->cur_scene[s];
    char m[512] = "";
    ulStatus st = make_scene(pb, s, val, sc, m, sizeof m);
    if (st == UL_OK) {
      st = uls_scene_run(sc, pb->engine ? pb->engine : ule_engine_at(0), pb->variant[0] ? pb->variant : NULL,
                         NULL, NULL, NULL, NULL, &c->cur_run[s], &c->cur_info[s], m, sizeof m);
      if (st != UL_OK && !m[0]) snprintf(m, sizeof m, "%s", ul_status_str(st));
    }
    /* the goal's and the constraints' metrics must be finite */
    const ulParams* p = &sc->params;
    const ulResult* r = &c->cur_run[s];
    if (st == UL_OK) {
      if (pb->goal == ULO_TARGET) {
        for (int t = 0; t < pb->ntarget && st == UL_OK; ++t) {
          double v = ul_metric_real(pb->target[t].metric, p, r);
          double T = ulo_target_value(pb, s, t);
          double d = (v - T) / T;
          if (!isfinite(v)) {
            snprintf(m, sizeof m, "%s is not finite", pb->target[t].metric->name);
            st = UL_ERR_NUMERIC;
          }
          objective += d * d;
        }
      } else {
        double v = ul_metric_real(pb->metric, p, r);
        if (!isfinite(v)) {
          snprintf(m, sizeof m, "%s is not finite", pb->metric->name);
          st = UL_ERR_NUMERIC;
        }
        objective += v;
      }
      for (int k = 0; k < pb->ncon && st == UL_OK; ++k) {
        const uloConstraint* cn = &pb->con[k];
        double v = ul_metric_real(cn->metric, p, r);
        if (!isfinite(v)) {
          snprintf(m, sizeof m, "%s is not finite", cn->metric->name);
          st = UL_ERR_NUMERIC;
          break;
        }
        double scale = cn->bound != 0 ? fabs(cn->bound) : 1.0;
        double g = (cn->upper ? v - cn->bound : cn->bound - v) / scale; /* <= 0: met */
        con[ncv++] = g;
        if (g > 0) violation += g;
      }
    }
    if (st != UL_OK) {
      snprintf(msg, sizeof msg, "%.100s%s%.200s", ns > 1 ? scene_label(pb->scene[s]) : "",
               ns > 1 ? ": " : "", m);
      for (char* ch = msg; *ch; ++ch) {
        if (*ch == '\n' || *ch == '\r') *ch = ' ';
      }
      break;
    }
    ++ran;
    scene_columns(&cols, pb, p, r, 1);
  }
  for (int s = ran; s < ns; ++s) scene_columns(&cols, pb, NULL, NULL, 0);

  e.status = ran < ns ? ULO_EVAL_FAILED : (violation > 0 ? ULO_EVAL_INFEASIBLE : ULO_EVAL_OK);
  e.objective = e.status == ULO_EVAL_FAILED ? NAN : objective;
  e.violation = e.status == ULO_EVAL_FAILED ? INFINITY : violation;

  /* the merit NLopt sees: sign x objective / reference (the first successful |value|), a
     penalty above everything seen for a failed point */
  double sg = goal_sign(pb);
  if (e.status != ULO_EVAL_FAILED) {
    if (!c->have_ref) {
      c->ref = pb->goal == ULO_TARGET || objective == 0 ? 1.0 : fabs(objective);
      c->have_ref = 1;
    }
    double merit = sg * objective / c->ref;
    c->last_merit = merit;
    if (!c->have_seen || merit < c->seen_lo) c->seen_lo = merit;
    if (!c->have_seen || merit > c->seen_hi) c->seen_hi = merit;
    c->have_seen = 1;
    for (int k = 0; k < ncv; ++k) c->last_con[k] = con[k];
  } else {
    c->last_merit = c->have_seen ? c->seen_hi + 1.0 + (c->seen_hi - c->seen_lo) : PENALTY_NONE;
    for (int k = 0; k < pb->ncon * ns; ++k) c->last_con[k] = 1.0;
  }
  memcpy(c->last_u, u, (size_t)nv * sizeof *u);
  c->have_last = 1;

  /* the history row */
  ulTextBuf row = {c->row, ROW_MAX, 0, 0};
  ul_text_printf(&row, "%d,%d", e.start, e.index);
  for (int i = 0; i < nv; ++i) ul_text_printf(&row, ",%s", val[i]);
  ul_text_printf(&row, ",");
  if (e.status != ULO_EVAL_FAILED) ul_text_num(&row, e.objective);
  ul_text_printf(&row, ",%s%s,\"", ulo_eval_status_name(e.status), cols.overflow ? "" : c->cols);
  for (const char* ch = msg; *ch; ++ch) {
    if (*ch == '"') {
      ul_text_printf(&row, "\"\"");
    } else {
      ul_text_printf(&row, "%c", *ch);
    }
  }
  ul_text_printf(&row, "\"\n");
  if (row.overflow || cols.overflow) {
    internal_fail(c, UL_ERR_RANGE, "a history row is too long");
    return;
  }
  e.row = strdup(c->row);
  if (!e.row) {
    internal_fail(c, UL_ERR_NOMEM, "out of memory (history)");
    return;
  }
  if (e.status == ULO_EVAL_FAILED) {
    e.message = strdup(msg);
    if (!e.message) {
      free(e.row);
      internal_fail(c, UL_ERR_NOMEM, "out of memory (history)");
      return;
    }
  }
  if (c->nev == c->cap) {
    long cap = c->cap ? 2 * c->cap : 64;
    uloEval* ev = realloc(c->ev, (size_t)cap * sizeof *ev);
    if (!ev) {
      free(e.row);
      free(e.message);
      internal_fail(c, UL_ERR_NOMEM, "out of memory (evaluations)");
      return;
    }
    c->ev = ev;
    c->cap = cap;
  }
  c->ev[c->nev] = e;
  c->st.evaluations++;
  if (e.status == ULO_EVAL_FAILED) c->st.failed++;

  /* the best of this start: keep its scenes and results */
  if (c->st.best < 0 || eval_better(pb, &e, &c->ev[c->st.best])) {
    c->st.best = c->nev;
    if (e.status != ULO_EVAL_FAILED) {
      memcpy(c->best_run, c->cur_run, (size_t)ns * sizeof *c->best_run);
      memcpy(c->best_info, c->cur_info, (size_t)ns * sizeof *c->best_info);
    }
  }
  c->nev++;

  /* progress (serialised) */
  Shared* sh = c->sh;
  pthread_mutex_lock(&sh->lock);
  sh->evaluations++;
  if (e.status == ULO_EVAL_FAILED) sh->failed++;
  if (e.status == ULO_EVAL_OK && (isnan(sh->best) || sg * e.objective < sg * sh->best)) {
    sh->best = e.objective;
  }
  if (sh->o->progress) {
    uloProgress pr = {sh->evaluations, sh->budget, sh->failed, sh->starts_done, sh->nstarts, sh->best};
    sh->o->progress(&pr, sh->o->user);
  }
  if (sh->fail != UL_OK) c->stop = 1;
  pthread_mutex_unlock(&sh->lock);
}

static int same_point(const StartCtx* c, const double* u, int n) {
  return c->have_last && memcmp(c->last_u, u, (size_t)n * sizeof *u) == 0;
}

static double nl_objective(unsigned n, const double* u, double* grad, void* data) {
  (void)grad;
  StartCtx* c = data;
  if (!c->stop && !same_point(c, u, (int)n)) {
    if (c->st.evaluations >= c->st.budget) {
      c->stop = 1;
    } else {
      evaluate(c, u);
    }
  }
  if (c->stop) nlopt_force_stop(c->opt);
  return c->last_merit;
}

static void nl_constraints(unsigned m, double* out, unsigned n, const double* u, double* grad,
                           void* data) {
  (void)grad;
  StartCtx* c = data;
  if (!c->stop && !same_point(c, u, (int)n) && c->st.evaluations < c->st.budget) evaluate(c, u);
  for (unsigned k = 0; k < m; ++k) out[k] = c->last_con[k];
}

static const char* stop_name(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stopval";
    case NLOPT_FTOL_REACHED: return "ftol";
    case NLOPT_XTOL_REACHED: return "xtol";
    case NLOPT_MAXEVAL_REACHED: return "maxeval";
    case NLOPT_MAXTIME_REACHED: return "maxtime";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff";
    case NLOPT_FORCED_STOP: return "forced";
    case NLOPT_OUT_OF_MEMORY: return "nomem";
    case NLOPT_INVALID_ARGS: return "invalid-args";
    case NLOPT_FAILURE: return "failure";
    default: return "?";
  }
}

static void scratch_free(StartCtx* c) {
  free(c->cur_scene);
  free(c->cur_run);
  free(c->cur_info);
  free(c->row);
  free(c->cols);
  c->cur_scene = NULL;
  c->cur_run = NULL;
  c->cur_info = NULL;
  c->row = c->cols = NULL;
}

static void run_start(StartCtx* c) {
  Shared* sh = c->sh;
  const uloProblem* pb = sh->pb;
  const uloOptions* o = sh->o;
  int d = pb->nvar;
  double u[ULO_MAX_VARS], lb[ULO_MAX_VARS], ub[ULO_MAX_VARS], step[ULO_MAX_VARS];
  if (c->s == 0 && o->have_x0) {
    for (int i = 0; i < d; ++i) u[i] = var_scaled(&pb->var[i], o->x0[i]);
  } else {
    ulo_halton(o->seed, c->s, d, u);
  }
  for (int i = 0; i < d; ++i) c->st.x0[i] = ulo_var_value(&pb->var[i], u[i]);
  double h = 0.5 / pow((double)sh->nstarts, 1.0 / d);
  h = h < 1e-3 ? 1e-3 : (h > 0.1 ? 0.1 : h);
  for (int i = 0; i < d; ++i) {
    lb[i] = 0;
    ub[i] = 1;
    step[i] = h;
  }
  int ns = pb->nscenes;
  c->cur_scene = malloc((size_t)ns * sizeof *c->cur_scene);
  c->cur_run = calloc((size_t)ns, sizeof *c->cur_run);
  c->cur_info = calloc((size_t)ns, sizeof *c->cur_info);
  c->row = malloc(ROW_MAX);
  c->cols = malloc(ROW_MAX);
  nlopt_algorithm alg = pb->ncon > 0 ? NLOPT_LN_COBYLA : NLOPT_LN_BOBYQA;
  c->opt = c->cur_scene && c->cur_run && c->cur_info && c->row && c->cols
               ? nlopt_create(alg, (unsigned)d)
               : NULL;
  if (!c->opt) {
    internal_fail(c, UL_ERR_NOMEM, "out of memory (a start's scratch)");
    scratch_free(c);
    return;
  }
  int ok = nlopt_set_lower_bounds(c->opt, lb) > 0 && nlopt_set_upper_bounds(c->opt, ub) > 0 &&
           nlopt_set_min_objective(c->opt, nl_objective, c) > 0 &&
           nlopt_set_xtol_abs1(c->opt, o->xtol) > 0 && nlopt_set_initial_step(c->opt, step) > 0 &&
           nlopt_set_maxeval(c->opt, (int)c->st.budget) > 0;
  if (ok && pb->ncon > 0) {
    double tol[ULO_MAX_CONSTRAINTS * ULO_MAX_SCENES];
    unsigned m = (unsigned)(pb->ncon * pb->nscenes);
    for (unsigned k = 0; k < m; ++k) tol[k] = 0;
    ok = nlopt_add_inequality_mconstraint(c->opt, m, nl_constraints, c, tol) > 0;
  }
  if (!ok) {
    internal_fail(c, UL_ERR_BACKEND, "NLopt: could not set up the local search");
  } else {
    double f = 0;
    nlopt_result r = nlopt_optimize(c->opt, u, &f);
    c->st.nlopt_result = (int)r;
    c->st.stop = stop_name(r);
    c->st.converged = r == NLOPT_SUCCESS || r == NLOPT_FTOL_REACHED || r == NLOPT_XTOL_REACHED ||
                      r == NLOPT_STOPVAL_REACHED || r == NLOPT_ROUNDOFF_LIMITED;
    if (r == NLOPT_FORCED_STOP && c->st.evaluations >= c->st.budget) {
      c->st.stop = "maxeval"; /* the budget guard in nl_objective */
      c->st.nlopt_result = NLOPT_MAXEVAL_REACHED;
    }
    if (r == NLOPT_INVALID_ARGS || r == NLOPT_OUT_OF_MEMORY) {
      internal_fail(c, r == NLOPT_OUT_OF_MEMORY ? UL_ERR_NOMEM : UL_ERR_BACKEND,
                    "NLopt: the local search could not run (invalid arguments or no memory)");
    }
  }
  nlopt_destroy(c->opt);
  c->opt = NULL;
  scratch_free(c);
  pthread_mutex_lock(&sh->lock);
  sh->starts_done++;
  pthread_mutex_unlock(&sh->lock);
}

static void* worker(void* arg) {
  Shared* sh = arg;
  for (;;) {
    pthread_mutex_lock(&sh->lock);
    int s = sh->next < sh->nstarts && sh->fail == UL_OK ? sh->next++ : -1;
    pthread_mutex_unlock(&sh->lock);
    if (s < 0) break;
    run_start(&sh->ctx[s]);
  }
  return NULL;
}

static void ctx_free(StartCtx* c) {
  if (!c) return;
  for (long k = 0; k < c->nev; ++k) {
    free(c->ev[k].row);
    free(c->ev[k].message);
  }
  free(c->ev);
  free(c->cur_scene);
  free(c->cur_run);
  free(c->cur_info);
  free(c->best_run);
  free(c->best_info);
  free(c->row);
  free(c->cols);
  c->cur_scene = NULL;
  c->cur_run = NULL;
  c->cur_info = NULL;
  c->row = c->cols = NULL;
}

void ulo_result_destroy(uloResult* r) {
  if (!r) return;
  if (r->eval) {
    for (long k = 0; k < r->nevals; ++k) {
      free(r->eval[k].row);
      free(r->eval[k].message);
    }
  }
  free(r->eval);
  free(r->start);
  free(r->scene);
  free(r->run);
  free(r->info);
  memset(r, 0, sizeof *r);
  r->best = -1;
}

ulStatus ulo_solve(const uloProblem* pb, const uloOptions* o, uloResult* res, char* err,
                   size_t err_sz) {
  if (!res) return UL_ERR_ARG;
  memset(res, 0, sizeof *res);
  res->best = -1;
  if (!pb || !o || pb->nscenes < 1 || pb->nvar < 1) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "ulo_solve: no problem (scenes and varied keys)");
  }
  int d = pb->nvar, ns = pb->nscenes;
  int starts = o->starts > 0 ? o->starts : ulo_default_starts(d);
  long budget = o->max_evals > 0 ? o->max_evals : ulo_default_max_evals(d, starts);
  long min_per = 2L * d + 3;
  if (o->starts < 0 || starts > 10000) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "--starts %d: expected 1..10000", o->starts);
  }
  if (!(o->xtol > 0) || !(o->xtol < 1)) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "--xtol %g: expected a fraction of the range in (0, 1)", o->xtol);
  }
  if (budget / starts < min_per) {
    return ul_fail(UL_ERR_ARG, err, err_sz,
            "--max-evals %ld: %d starts need at least %ld evaluations each (2 x %d variables + 3): "
            "give --max-evals >= %ld or fewer --starts",
            budget, starts, min_per, d, min_per * starts);
  }
  if (o->have_x0) {
    for (int i = 0; i < d; ++i) {
      if (!(o->x0[i] >= pb->var[i].lo && o->x0[i] <= pb->var[i].hi)) {
        return ul_fail(UL_ERR_ARG, err, err_sz, "--from %s=%.10g: outside the bounds [%.10g, %.10g]", pb->var[i].key,
                o->x0[i], pb->var[i].lo, pb->var[i].hi);
      }
    }
  }
  res->nvar = d;
  res->nscenes = ns;
  res->nstarts = starts;
  res->algorithm = pb->ncon > 0 ? "LN_COBYLA" : "LN_BOBYQA";

  Shared sh;
  memset(&sh, 0, sizeof sh);
  sh.pb = pb;
  sh.o = o;
  sh.nstarts = starts;
  sh.budget = budget;
  sh.best = NAN;
  sh.fail = UL_OK;
  sh.ctx = calloc((size_t)starts, sizeof *sh.ctx);
  res->start = calloc((size_t)starts, sizeof *res->start);
  ulStatus st = UL_OK;
  if (!sh.ctx || !res->start) {
    free(sh.ctx);
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory (%d starts)", starts);
  }
  for (int s = 0; s < starts && st == UL_OK; ++s) {
    StartCtx* c = &sh.ctx[s];
    c->sh = &sh;
    c->s = s;
    c->st.budget = budget / starts + (s < budget % starts);
    c->st.best = -1;
    c->st.stop = "not run";
  }
  pthread_mutex_init(&sh.lock, NULL);

  /* the best results of every start are kept until the reduction (about 10 kB per start and
     scene); the scratch of a start lives while it runs (run_start) */
  for (int s = 0; s < starts; ++s) {
    StartCtx* c = &sh.ctx[s];
    c->best_run = calloc((size_t)ns, sizeof *c->best_run);
    c->best_info = calloc((size_t)ns, sizeof *c->best_info);
    if (!c->best_run || !c->best_info) {
      st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory (%d starts x %d scenes)", starts, ns);
      break;
    }
  }

  /* the starts, on threads */
  if (st == UL_OK) {
    int threads = o->threads;
    if (threads <= 0) {
      long np = sysconf(_SC_NPROCESSORS_ONLN);
      threads = np > 0 ? (int)np : 1;
    }
    if (threads > starts) threads = starts;
    if (threads < 1) threads = 1;
    if (threads == 1) {
      worker(&sh);
    } else {
      pthread_t* tid = calloc((size_t)threads, sizeof *tid);
      int started = 0;
      if (tid) {
        for (; started < threads; ++started) {
          if (pthread_create(&tid[started], NULL, worker, &sh) != 0) break;
        }
      }
      if (started == 0) {
        st = ul_fail(UL_ERR_BACKEND, err, err_sz, "could not start threads");
      }
      for (int t = 0; t < started; ++t) pthread_join(tid[t], NULL);
      free(tid);
    }
    if (st == UL_OK && sh.fail != UL_OK) {
      st = sh.fail;
      ul_fail(st, err, err_sz, "%s", sh.fail_msg);
    }
  }

  /* reduction in start order: evaluations concatenated, the best of the bests */
  if (st == UL_OK) {
    long total = 0;
    for (int s = 0; s < starts; ++s) total += sh.ctx[s].nev;
    res->eval = calloc((size_t)(total > 0 ? total : 1), sizeof *res->eval);
    res->scene = malloc((size_t)ns * sizeof *res->scene);
    res->run = calloc((size_t)ns, sizeof *res->run);
    res->info = calloc((size_t)ns, sizeof *res->info);
    if (!res->eval || !res->scene || !res->run || !res->info) {
      st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory (%ld evaluations)", total);
    }
  }
  if (st == UL_OK) {
    long off = 0;
    int best_s = -1; /* res->eval of the starts before s is filled when s is compared */
    for (int s = 0; s < starts; ++s) {
      StartCtx* c = &sh.ctx[s];
      res->start[s] = c->st;
      if (c->st.best >= 0) {
        res->start[s].best = off + c->st.best;
        if (best_s < 0 || eval_better(pb, &c->ev[c->st.best], &res->eval[res->best])) {
          res->best = off + c->st.best;
          best_s = s;
        }
      }
      for (long k = 0; k < c->nev; ++k) {
        res->eval[off + k] = c->ev[k];
        c->ev[k].row = NULL; /* moved */
        c->ev[k].message = NULL;
        if (c->ev[k].status == ULO_EVAL_FAILED) res->failed_runs++;
      }
      off += c->nev;
    }
    res->nevals = off;
    if (res->best >= 0 && res->eval[res->best].status == ULO_EVAL_FAILED) res->best = -1;
    if (res->best >= 0) {
      const uloEval* b = &res->eval[res->best];
      StartCtx* c = &sh.ctx[b->start - 1];
      memcpy(res->x, b->x, sizeof res->x);
      res->objective = b->objective;
      res->feasible = b->status == ULO_EVAL_OK;
      res->converged = c->st.converged;
      /* the finished scenes again from the point's texts (each reads back to x exactly) */
      char val[ULO_MAX_VARS][ULO_VALUE_MAX];
      for (int i = 0; i < d; ++i) ul_text_shortest(b->x[i], val[i], sizeof val[i]);
      for (int s = 0; s < ns && st == UL_OK; ++s) {
        char m[512] = "";
        st = make_scene(pb, s, val, &res->scene[s], m, sizeof m);
        if (st != UL_OK) ul_fail(st, err, err_sz, "internal: the best point's scene: %s", m);
      }
      memcpy(res->run, c->best_run, (size_t)ns * sizeof *res->run);
      memcpy(res->info, c->best_info, (size_t)ns * sizeof *res->info);
    }
  }
  for (int s = 0; s < starts; ++s) ctx_free(&sh.ctx[s]);
  free(sh.ctx);
  pthread_mutex_destroy(&sh.lock);
  return st;
}

double ulo_result_metric(const uloResult* r, int s, const ulMetricDef* m) {
  if (!r || r->best < 0 || s < 0 || s >= r->nscenes || !m) return NAN;
  return ul_metric_real(m, &r->scene[s].params, &r->run[s]);
}

ulStatus ulo_history_write(const uloProblem* pb, const uloResult* r, const char* path, char* err,
                           size_t err_sz) {
  char* header = malloc(ROW_MAX);
  ulOutFile* o = malloc(sizeof *o);
  ulStatus st = UL_OK;
  if (!header || !o) {
    st = ul_fail(UL_ERR_NOMEM, err, err_sz, "%s: out of memory", path);
    goto done;
  }
  if (ulo_history_header(pb, header, ROW_MAX) != UL_OK) {
    st = ul_fail(UL_ERR_RANGE, err, err_sz, "%s: too many columns for one CSV line", path);
    goto done;
  }
  /* through a temporary file and a rename: complete or not at all (outfile.h) */
  if (ul_outfile_open(o, path, "w", err, err_sz) != 0) {
    st = UL_ERR_IO;
    goto done;
  }
  fputs(header, o->f);
  for (long k = 0; k < r->nevals; ++k) {
    if (r->eval[k].row) fputs(r->eval[k].row, o->f);
  }
  if (ul_outfile_commit(o, err, err_sz) != 0) st = UL_ERR_IO;
done:
  free(o);
  free(header);
  return st;
}
