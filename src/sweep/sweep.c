/* undulab sweeps: plans (base scene + axes), grid points, running a point on the
 * engines, CSV rows and the threaded runner. See ul/sweep.h for the contract.
 */
#include "ul/sweep.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "outfile.h"
#include "text.h"
#include "ul/metrics.h"

/* ---- small helpers ------------------------------------------------------------------ */

static char* trim(char* s) {
  while (*s == ' ' || *s == '\t') ++s;
  size_t n = strlen(s);
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = '\0';
  return s;
}

static int parse_count(const char* s, int* out) {
  char* end = NULL;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || errno != 0 || v < 1 || v > 1000000) return 0;
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0') return 0;
  *out = (int)v;
  return 1;
}

const char* ulw_engine_name(ulwEngine e) {
  const uleEngine* d = ule_engine_at(e);
  return d ? d->name : "?";
}

/* ---- plans and axes ------------------------------------------------------------------ */

void ulw_plan_init(ulwPlan* plan, const ulsScene* base) {
  memset(plan, 0, sizeof *plan);
  plan->base = *base;
  plan->engines = 1u << ULW_ENGINE_NATIVE;
}

static void axis_free(ulwAxis* a) {
  free(a->values);
  free(a->numbers);
  a->values = NULL;
  a->numbers = NULL;
  a->count = 0;
}

void ulw_plan_destroy(ulwPlan* plan) {
  if (!plan) return;
  for (int i = 0; i < plan->naxes; ++i) axis_free(&plan->axes[i]);
  plan->naxes = 0;
}

static int axis_alloc(ulwAxis* a, int count) {
  a->values = calloc((size_t)count, sizeof *a->values);
  a->numbers = calloc((size_t)count, sizeof *a->numbers);
  if (!a->values || !a->numbers) {
    axis_free(a);
    return 0;
  }
  a->count = count;
  return 1;
}

/* Splits "k1+k2" into keys; each must look like section.key. */
static ulStatus parse_keys(ulwAxis* a, const char* keys, const char* spec, char* err,
                           size_t err_sz) {
  char buf[ULW_MAX_LINKED * ULW_KEY_MAX];
  if (strlen(keys) >= sizeof buf) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: key list too long", spec);
  }
  strcpy(buf, keys);
  a->nkeys = 0;
  a->name[0] = '\0';
  char* save = NULL;
  for (char* k = strtok_r(buf, "+", &save); k; k = strtok_r(NULL, "+", &save)) {
    k = trim(k);
    const char* dot = strchr(k, '.');
    /* fuzz finding (tests/fuzz/regress/vary/key_carriage_return): uls_scene_set trims
       any isspace() around a key, so "body.mass\r" was accepted and put a line break
       into the CSV header; no blank of any kind in a key */
    if (!dot || dot == k || dot[1] == '\0' || strlen(k) >= ULW_KEY_MAX ||
        strpbrk(k, " =,;\t\n\v\f\r")) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: '%s' is not a scene key (section.key)", spec, k);
    }
    if (a->nkeys == ULW_MAX_LINKED) {
      return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: at most %d linked keys", spec, ULW_MAX_LINKED);
    }
    strcpy(a->keys[a->nkeys], k);
    if (a->nkeys) strcat(a->name, "+");
    strcat(a->name, k);
    a->nkeys++;
  }
  if (a->nkeys == 0) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: no key before '='", spec);
  }
  return UL_OK;
}

/* start:stop:count[:log|:lin] */
static ulStatus parse_range(ulwAxis* a, char* text, int log_default, const char* spec,
                            char* err, size_t err_sz) {
  char* parts[5] = {0};
  int np = 0;
  char* save = NULL;
  for (char* t = strtok_r(text, ":", &save); t; t = strtok_r(NULL, ":", &save)) {
    if (np == 5) break;
    parts[np++] = trim(t);
  }
  if (np < 3 || np > 4) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: a range is start:stop:count[:log|:lin]", spec);
  }
  double lo = 0, hi = 0;
  int count = 0;
  if (!ul_text_parse_double(parts[0], &lo) || !ul_text_parse_double(parts[1], &hi)) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: start and stop must be finite numbers", spec);
  }
  if (!parse_count(parts[2], &count)) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: count must be an integer in 1..1000000 (got '%s')", spec,
            parts[2]);
  }
  int lg = log_default != 0;
  if (np == 4) {
    if (strcmp(parts[3], "log") == 0) {
      lg = 1;
    } else if (strcmp(parts[3], "lin") == 0) {
      lg = 0;
    } else {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: spacing must be 'log' or 'lin' (got '%s')", spec,
              parts[3]);
    }
  }
  if (lg && (lo <= 0 || hi <= 0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: a log range needs start and stop > 0", spec);
  }
  if (!axis_alloc(a, count)) {
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "--vary %s: out of memory", spec);
  }
  a->log = lg;
  for (int i = 0; i < count; ++i) {
    double v;
    if (count == 1 || i == 0) {
      v = lo;
    } else if (i == count - 1) {
      v = hi; /* endpoints exactly as given */
    } else {
      double f = (double)i / (double)(count - 1);
      v = lg ? exp(log(lo) + (log(hi) - log(lo)) * f) : lo + (hi - lo) * f;
      /* found with tests/fuzz (regress/vary/range_span_overflow): hi - lo overflows for
         ranges such as -1e308:1e308, giving inf; interpolate without the difference then
         (only there, so that every other range keeps its values bit for bit) */
      if (!lg && !isfinite(v)) v = lo * (1.0 - f) + hi * f;
    }
    a->numbers[i] = v;
    ul_text_shortest(v, a->values[i], ULW_VALUE_MAX);
  }
  return UL_OK;
}

static ulStatus parse_list(ulwAxis* a, char* text, const char* spec, char* err, size_t err_sz) {
  int count = 1;
  for (const char* c = text; *c; ++c) count += (*c == ',');
  if (!axis_alloc(a, count)) {
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "--vary %s: out of memory", spec);
  }
  char* p = text;
  for (int i = 0; i < count; ++i) {
    char* comma = strchr(p, ',');
    if (comma) *comma = '\0';
    char* v = trim(p);
    if (*v == '\0') {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: empty value in the list (value %d)", spec, i + 1);
    }
    if (strlen(v) >= ULW_VALUE_MAX || strpbrk(v, "\"\n\r")) {
      return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: value '%s' too long or has quotes/newlines", spec, v);
    }
    strcpy(a->values[i], v);
    double d;
    a->numbers[i] = ul_text_parse_double(v, &d) ? d : NAN;
    p = comma ? comma + 1 : p + strlen(p);
  }
  return UL_OK;
}

ulStatus ulw_plan_add_axis(ulwPlan* plan, const char* spec, int log_default, char* err,
                           size_t err_sz) {
  if (!plan || !spec) return UL_ERR_ARG;
  if (plan->naxes == ULW_MAX_AXES) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: at most %d axes", spec, ULW_MAX_AXES);
  }
  const char* eq = strchr(spec, '=');
  if (!eq) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: expected KEY=start:stop:count or KEY=v1,v2,...", spec);
  }
  ulwAxis a;
  memset(&a, 0, sizeof a);
  char keys[ULW_MAX_LINKED * ULW_KEY_MAX + 1];
  size_t nk = (size_t)(eq - spec);
  if (nk >= sizeof keys) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: key list too long", spec);
  }
  memcpy(keys, spec, nk);
  keys[nk] = '\0';
  ulStatus st = parse_keys(&a, keys, spec, err, err_sz);
  if (st != UL_OK) return st;
  for (int i = 0; i < plan->naxes; ++i) {
    for (int k = 0; k < plan->axes[i].nkeys; ++k) {
      for (int j = 0; j < a.nkeys; ++j) {
        if (strcmp(plan->axes[i].keys[k], a.keys[j]) == 0) {
          return ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: %s is varied twice", spec, a.keys[j]);
        }
      }
    }
  }
  char* text = strdup(eq + 1);
  if (!text) return UL_ERR_NOMEM;
  char* t = trim(text);
  if (*t == '\0') {
    st = ul_fail(UL_ERR_PARSE, err, err_sz, "--vary %s: no values after '='", spec);
  } else if (strchr(t, ':')) {
    st = parse_range(&a, t, log_default, spec, err, err_sz);
  } else {
    st = parse_list(&a, t, spec, err, err_sz);
  }
  free(text);
  if (st != UL_OK) {
    axis_free(&a);
    return st;
  }
  plan->axes[plan->naxes++] = a;
  return UL_OK;
}

ulStatus ulw_plan_engines(ulwPlan* plan, const char* list, char* err, size_t err_sz) {
  char buf[128], names[256];
  ule_engine_names(0, names, sizeof names);
  if (!list || strlen(list) >= sizeof buf) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--engines: expected a comma-separated list of %s", names);
  }
  strcpy(buf, list);
  unsigned mask = 0;
  char* save = NULL;
  for (char* e = strtok_r(buf, ",", &save); e; e = strtok_r(NULL, ",", &save)) {
    e = trim(e);
    int found = 0;
    for (int i = 0; i < ule_engine_count(); ++i) {
      if (strcmp(e, ulw_engine_name(i)) == 0) {
        mask |= 1u << i;
        found = 1;
      }
    }
    if (!found) {
      return ul_fail(UL_ERR_RANGE, err, err_sz, "--engines: unknown engine '%s' (available: %s)", e, names);
    }
  }
  if (mask == 0) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "--engines: no engine given");
  }
  for (int i = 0; i < ule_engine_count(); ++i) {
    char why[512] = "";
    const uleEngine* d = ule_engine_at(i);
    if ((mask & (1u << i)) && !ule_engine_available(d, why, sizeof why)) {
      return ul_fail(UL_ERR_BACKEND, err, err_sz, "--engines %s: the %s is not available: %s", d->name, d->label, why);
    }
  }
  plan->engines = mask;
  return UL_OK;
}

size_t ulw_plan_total(const ulwPlan* plan) {
  size_t n = 1;
  for (int i = 0; i < plan->naxes; ++i) {
    const size_t c = (size_t)plan->axes[i].count;
    if (c > 0 && n > SIZE_MAX / c) return SIZE_MAX; /* saturated: more than SIZE_MAX points */
    n *= c;
  }
  return n;
}

void ulw_plan_point_index(const ulwPlan* plan, size_t idx, int* value_idx) {
  for (int i = plan->naxes - 1; i >= 0; --i) {
    size_t c = (size_t)plan->axes[i].count;
    value_idx[i] = (int)(idx % c);
    idx /= c;
  }
}

/* Applies the given per-axis value indices to a copy of the base and finishes it. */
static ulStatus make_scene(const ulwPlan* plan, const int* vi, ulsScene* out, char* err,
                           size_t err_sz) {
  *out = plan->base;
  char msg[512] = "";
  char assign[ULW_KEY_MAX + ULW_VALUE_MAX + 2];
  for (int i = 0; i < plan->naxes; ++i) {
    const ulwAxis* a = &plan->axes[i];
    for (int k = 0; k < a->nkeys; ++k) {
      snprintf(assign, sizeof assign, "%s=%s", a->keys[k], a->values[vi[i]]);
      ulStatus st = uls_scene_set(out, assign, msg, sizeof msg);
      if (st != UL_OK) {
        return ul_fail(st, err, err_sz, "%s", msg);
      }
    }
  }
  ulStatus st = uls_scene_finish(out, msg, sizeof msg);
  if (st != UL_OK) return ul_fail(st, err, err_sz, "%s", msg);
  return UL_OK;
}

ulStatus ulw_plan_point_scene(const ulwPlan* plan, size_t idx, ulsScene* out, char* err,
                              size_t err_sz) {
  int vi[ULW_MAX_AXES] = {0};
  ulw_plan_point_index(plan, idx, vi);
  return make_scene(plan, vi, out, err, err_sz);
}

ulStatus ulw_plan_check(const ulwPlan* plan, char* err, size_t err_sz) {
  /* An axis none of whose values the scene accepts (a misspelt key, a value of the
   * wrong kind everywhere) is a usage error. Single bad values are not: those points
   * are recorded as failed and the sweep goes on. */
  ulsScene* sc = malloc(sizeof *sc);
  if (!sc) return UL_ERR_NOMEM;
  ulStatus st = UL_OK;
  char msg[512] = "";
  char first[512] = "";
  for (int i = 0; i < plan->naxes && st == UL_OK; ++i) {
    const ulwAxis* a = &plan->axes[i];
    for (int k = 0; k < a->nkeys && st == UL_OK; ++k) {
      int accepted = 0;
      for (int v = 0; v < a->count && !accepted; ++v) {
        char assign[ULW_KEY_MAX + ULW_VALUE_MAX + 2];
        snprintf(assign, sizeof assign, "%s=%s", a->keys[k], a->values[v]);
        *sc = plan->base;
        if (uls_scene_set(sc, assign, msg, sizeof msg) == UL_OK) {
          accepted = 1;
        } else if (v == 0) {
          snprintf(first, sizeof first, "%s", msg);
        }
      }
      if (!accepted) {
        st = ul_fail(UL_ERR_RANGE, err, err_sz, "--vary %s: no value accepted: %s", a->name, first);
      }
    }
  }
  free(sc);
  return st;
}

/* ---- one point ------------------------------------------------------------------------ */

static void append_msg(ulwPoint* out, const char* who, const char* msg) {
  size_t n = strlen(out->message);
  snprintf(out->message + n, sizeof out->message - n, "%s%s: %s", n ? "; " : "", who, msg);
  /* a message never breaks a CSV line */
  for (char* c = out->message; *c; ++c) {
    if (*c == '\n' || *c == '\r') *c = ' ';
  }
}

ulStatus ulw_point_run(const ulwPlan* plan, size_t idx, ulwPoint* out) {
  memset(out, 0, sizeof *out);
  out->index = idx;
  ulsScene* sc = malloc(sizeof *sc);
  if (!sc) {
    out->status = UL_ERR_NOMEM;
    append_msg(out, "point", "out of memory");
    return out->status;
  }
  char msg[512] = "";
  ulStatus st = ulw_plan_point_scene(plan, idx, sc, msg, sizeof msg);
  if (st != UL_OK) {
    out->status = st;
    append_msg(out, "scene", msg);
    free(sc);
    return st;
  }
  out->status = UL_OK;
  for (int e = 0; e < ule_engine_count(); ++e) {
    if (!(plan->engines & (1u << e))) continue;
    ulwEngineResult* r = &out->eng[e];
    r->ran = 1;
    msg[0] = '\0';
    r->status = uls_scene_run(sc, ule_engine_at(e), NULL, NULL, NULL, NULL, NULL, &r->result,
                              NULL, msg, sizeof msg);
    if (r->status != UL_OK) {
      if (out->status == UL_OK) out->status = r->status;
      append_msg(out, ulw_engine_name(e), msg[0] ? msg : ul_status_str(r->status));
    }
  }
  free(sc);
  return out->status;
}

/* ---- CSV ---------------------------------------------------------------------------- */

/* Per engine: status, then the sweep columns of the metrics table (the metrics, mode,
 * steps) in their order. */
static int n_metric_cols(void) {
  int n = 0;
  while (ul_metric_nth(UL_ORDER_SWEEP, n + 1)) ++n;
  return n;
}
#define ENGINE_COLS (1 + n_metric_cols())

/* The base scene's --set keys for the preamble: "key=value" joined by "; ". */
static void preamble_set(const char* key, const char* value, int from_set, void* user) {
  ulTextBuf* b = user;
  if (!from_set) return;
  ul_text_printf(b, "%s%s=%s", b->n > 0 && b->p[b->n - 1] != ' ' ? "; " : "", key, value);
}

ulStatus ulw_csv_preamble(const ulwPlan* plan, char* buf, size_t sz) {
  ulTextBuf b = {buf, sz, 0, 0};
  ul_text_printf(&b, "# undulab sweep: undulab %s, revision %s\n", ul_version(), ul_source_revision());
  ul_text_printf(&b, "# scene: %s\n", plan->base.path[0] ? plan->base.path : "(built-in default)");
  /* the --set keys of the base with their values as run (a finished copy, if it finishes:
     a list given once is then every joint's) */
  ulsScene* fin = malloc(sizeof *fin);
  const ulsScene* shown = &plan->base;
  if (fin) {
    *fin = plan->base;
    if (uls_scene_finish(fin, NULL, 0) == UL_OK) shown = fin;
  }
  ul_text_printf(&b, "# set: ");
  size_t before = b.n;
  if (uls_scene_each_key(shown, preamble_set, &b) != UL_OK) ul_text_printf(&b, "?");
  if (b.n == before) ul_text_printf(&b, "(none)");
  ul_text_printf(&b, "\n");
  free(fin);
  for (int i = 0; i < plan->naxes; ++i) {
    const ulwAxis* a = &plan->axes[i];
    ul_text_printf(&b, "# vary: %s = ", a->name);
    for (int k = 0; k < a->count; ++k) ul_text_printf(&b, "%s%s", k ? ", " : "", a->values[k]);
    ul_text_printf(&b, " (%d value%s%s)\n", a->count, a->count == 1 ? "" : "s", a->log ? ", log-spaced" : "");
  }
  ul_text_printf(&b, "# engines:");
  for (int e = 0; e < ule_engine_count(); ++e) {
    if (plan->engines & (1u << e)) ul_text_printf(&b, " %s", ulw_engine_name(e));
  }
  ul_text_printf(&b, "\n");
  return b.overflow ? UL_ERR_RANGE : UL_OK;
}

ulStatus ulw_csv_header(const ulwPlan* plan, char* buf, size_t sz) {
  ulTextBuf b = {buf, sz, 0, 0};
  ul_text_printf(&b, "index");
  for (int i = 0; i < plan->naxes; ++i) ul_text_printf(&b, ",%s", plan->axes[i].name);
  ul_text_printf(&b, ",status");
  for (int e = 0; e < ule_engine_count(); ++e) {
    if (!(plan->engines & (1u << e))) continue;
    const char* en = ulw_engine_name(e);
    ul_text_printf(&b, ",%s.status", en);
    for (int k = 1; ul_metric_nth(UL_ORDER_SWEEP, k); ++k) {
      ul_text_printf(&b, ",%s.%s", en, ul_metric_nth(UL_ORDER_SWEEP, k)->name);
    }
  }
  ul_text_printf(&b, ",message\n");
  return b.overflow ? UL_ERR_RANGE : UL_OK;
}

static void print_num(ulTextBuf* b, double v) { /* a CSV field: ",value" */
  ul_text_printf(b, ",");
  ul_text_num(b, v);
}

ulStatus ulw_csv_row(const ulwPlan* plan, const ulwPoint* pt, char* buf, size_t sz) {
  ulTextBuf b = {buf, sz, 0, 0};
  int vi[ULW_MAX_AXES] = {0};
  ulw_plan_point_index(plan, pt->index, vi);
  ul_text_printf(&b, "%zu", pt->index);
  for (int i = 0; i < plan->naxes; ++i) ul_text_printf(&b, ",%s", plan->axes[i].values[vi[i]]);
  ul_text_printf(&b, ",%s", pt->status == UL_OK ? "ok" : "failed");
  for (int e = 0; e < ule_engine_count(); ++e) {
    if (!(plan->engines & (1u << e))) continue;
    const ulwEngineResult* r = &pt->eng[e];
    int ok = r->ran && r->status == UL_OK;
    ul_text_printf(&b, ",%s", ok ? "ok" : (r->ran ? "failed" : "skipped"));
    for (int k = 1; ul_metric_nth(UL_ORDER_SWEEP, k); ++k) {
      const ulMetricDef* m = ul_metric_nth(UL_ORDER_SWEEP, k);
      if (!ok) {
        ul_text_printf(&b, ",");
      } else if (m->type == UL_METRIC_NAME) {
        ul_text_printf(&b, ",%s", ul_metric_text(m, &plan->base.params, &r->result));
      } else if (m->type == UL_METRIC_REAL) {
        print_num(&b, ul_metric_real(m, &plan->base.params, &r->result));
      } else {
        ul_text_printf(&b, ",%ld", ul_metric_long(m, &plan->base.params, &r->result));
      }
    }
  }
  /* message, quoted with "" doubled */
  ul_text_printf(&b, ",\"");
  for (const char* c = pt->message; *c; ++c) {
    if (*c == '"') {
      ul_text_printf(&b, "\"\"");
    } else {
      ul_text_printf(&b, "%c", *c);
    }
  }
  ul_text_printf(&b, "\"\n");
  return b.overflow ? UL_ERR_RANGE : UL_OK;
}

int ulw_csv_column(const ulwPlan* plan, ulwEngine e, const char* metric) {
  if (!(plan->engines & (1u << e))) return -1;
  int col = 1 + plan->naxes + 1; /* index, axes, status */
  for (int k = 0; k < (int)e; ++k) {
    if (plan->engines & (1u << k)) col += ENGINE_COLS;
  }
  if (strcmp(metric, "status") == 0) return col;
  for (int k = 1; ul_metric_nth(UL_ORDER_SWEEP, k); ++k) {
    if (strcmp(metric, ul_metric_nth(UL_ORDER_SWEEP, k)->name) == 0) return col + k;
  }
  return -1;
}

int ulw_csv_field(const char* line, int col, char* out, size_t out_sz) {
  const char* p = line;
  for (int c = 0;; ++c) {
    size_t n = 0;
    int quoted = (*p == '"');
    if (quoted) ++p;
    while (*p) {
      if (quoted) {
        if (*p == '"') {
          if (p[1] == '"') {
            if (c == col && n + 1 < out_sz) out[n++] = '"';
            p += 2;
            continue;
          }
          ++p;
          quoted = 0;
          continue;
        }
      } else if (*p == ',' || *p == '\n' || *p == '\r') {
        break;
      }
      if (c == col && n + 1 < out_sz) out[n++] = *p;
      ++p;
    }
    if (c == col) {
      if (out_sz) out[n < out_sz ? n : out_sz - 1] = '\0';
      return 1;
    }
    if (*p != ',') return 0;
    ++p;
  }
}

int ulw_csv_row_match(const ulwPlan* plan, const char* line, size_t* idx) {
  char f[ULW_VALUE_MAX + 32];
  size_t len = strlen(line);
  if (len == 0 || line[len - 1] != '\n') return 0;
  if (!ulw_csv_field(line, 0, f, sizeof f)) return 0;
  char* end = NULL;
  errno = 0;
  unsigned long long v = strtoull(f, &end, 10);
  if (end == f || *end != '\0' || errno != 0 || f[0] == '-') return 0;
  if (v >= (unsigned long long)ulw_plan_total(plan)) return 0;
  int vi[ULW_MAX_AXES] = {0};
  ulw_plan_point_index(plan, (size_t)v, vi);
  for (int i = 0; i < plan->naxes; ++i) {
    if (!ulw_csv_field(line, 1 + i, f, sizeof f)) return 0;
    if (strcmp(f, plan->axes[i].values[vi[i]]) != 0) return 0;
  }
  /* a complete row has the message as its last field */
  int ncols = 1 + plan->naxes + 1 + 1;
  for (int e = 0; e < ule_engine_count(); ++e) {
    if (plan->engines & (1u << e)) ncols += ENGINE_COLS;
  }
  if (!ulw_csv_field(line, ncols - 1, f, sizeof f)) return 0;
  if (ulw_csv_field(line, ncols, f, sizeof f)) return 0;
  *idx = (size_t)v;
  return 1;
}

/* ---- the threaded runner ---------------------------------------------------------------
 * Workers take the next list position under a mutex, run the point outside it and
 * store the formatted row in its slot. Whoever completes the slot at the emit cursor
 * hands every consecutive finished slot to the callback (under a second mutex that
 * serialises the callback), so rows come out in list order and memory holds only the
 * rows finished ahead of the cursor. */

typedef struct Slot {
  ulwPoint* pt;
  char* row;
  int done;
} Slot;

typedef struct Runner {
  const ulwPlan* plan;
  const size_t* idx;
  size_t n;
  ulwRowFn fn;
  void* user;
  Slot* slots;
  size_t next;      /* next list position to run */
  size_t emit;      /* next list position to hand to fn */
  int stop;         /* fn asked to stop, or a failure */
  ulStatus fail;    /* internal failure (no memory) */
  pthread_mutex_t lock;
} Runner;

static void runner_emit(Runner* r) {
  /* called with r->lock held */
  while (r->emit < r->n && r->slots[r->emit].done) {
    Slot* s = &r->slots[r->emit];
    if (!r->stop && r->fn && r->fn(s->pt, s->row, r->user) != 0) r->stop = 1;
    free(s->pt);
    free(s->row);
    s->pt = NULL;
    s->row = NULL;
    r->emit++;
  }
}

static void* runner_worker(void* arg) {
  Runner* r = arg;
  for (;;) {
    pthread_mutex_lock(&r->lock);
    if (r->stop || r->next >= r->n) {
      pthread_mutex_unlock(&r->lock);
      break;
    }
    size_t k = r->next++;
    pthread_mutex_unlock(&r->lock);

    ulwPoint* pt = malloc(sizeof *pt);
    char* row = malloc(ULW_ROW_MAX);
    ulStatus st = UL_OK;
    if (!pt || !row) {
      st = UL_ERR_NOMEM;
    } else {
      ulw_point_run(r->plan, r->idx[k], pt);
      if (ulw_csv_row(r->plan, pt, row, ULW_ROW_MAX) != UL_OK) st = UL_ERR_RANGE;
    }
    pthread_mutex_lock(&r->lock);
    if (st != UL_OK) {
      free(pt);
      free(row);
      r->fail = st;
      r->stop = 1;
      pthread_mutex_unlock(&r->lock);
      break;
    }
    r->slots[k].pt = pt;
    r->slots[k].row = row;
    r->slots[k].done = 1;
    runner_emit(r);
    pthread_mutex_unlock(&r->lock);
  }
  return NULL;
}

ulStatus ulw_run_list(const ulwPlan* plan, const size_t* idx, size_t n, int threads,
                      ulwRowFn fn, void* user, char* err, size_t err_sz) {
  if (!plan || (n > 0 && !idx)) return UL_ERR_ARG;
  if (threads <= 0) {
    long np = sysconf(_SC_NPROCESSORS_ONLN);
    threads = np > 0 ? (int)np : 1;
  }
  if ((size_t)threads > n) threads = n > 0 ? (int)n : 1;
  Runner r;
  memset(&r, 0, sizeof r);
  r.plan = plan;
  r.idx = idx;
  r.n = n;
  r.fn = fn;
  r.user = user;
  r.fail = UL_OK;
  r.slots = calloc(n > 0 ? n : 1, sizeof *r.slots);
  if (!r.slots) {
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "sweep: out of memory (%zu points)", n);
  }
  pthread_mutex_init(&r.lock, NULL);
  ulStatus st = UL_OK;
  if (threads == 1) {
    runner_worker(&r);
  } else {
    pthread_t* tid = calloc((size_t)threads, sizeof *tid);
    int started = 0;
    if (tid) {
      for (; started < threads; ++started) {
        if (pthread_create(&tid[started], NULL, runner_worker, &r) != 0) break;
      }
    }
    if (started == 0) {
      st = ul_fail(UL_ERR_BACKEND, err, err_sz, "sweep: could not start threads");
    }
    for (int t = 0; t < started; ++t) pthread_join(tid[t], NULL);
    free(tid);
  }
  if (st == UL_OK && r.fail != UL_OK) {
    st = r.fail;
    ul_fail(st, err, err_sz, "sweep: %s while running points",
            r.fail == UL_ERR_NOMEM ? "out of memory" : "a CSV row too long");
  } else if (st == UL_OK && r.stop) {
    st = ul_fail(UL_ERR_ARG, err, err_sz, "sweep: stopped");
  }
  for (size_t k = 0; k < n; ++k) {
    free(r.slots[k].pt);
    free(r.slots[k].row);
  }
  free(r.slots);
  pthread_mutex_destroy(&r.lock);
  return st;
}

/* ---- files ----------------------------------------------------------------------------- */

void ulw_rows_free(char** rows, size_t n) {
  if (!rows) return;
  for (size_t i = 0; i < n; ++i) {
    free(rows[i]);
    rows[i] = NULL;
  }
}

ulStatus ulw_rows_load(const ulwPlan* plan, const char* path, char** rows, char* err,
                       size_t err_sz) {
  size_t total = ulw_plan_total(plan);
  for (size_t i = 0; i < total; ++i) rows[i] = NULL;
  FILE* f = fopen(path, "r");
  if (!f) {
    if (errno == ENOENT) return UL_OK;
    return ul_fail(UL_ERR_IO, err, err_sz, "%s: %s", path, strerror(errno));
  }
  char* line = malloc(ULW_ROW_MAX);
  char* header = malloc(ULW_ROW_MAX);
  ulStatus st = UL_OK;
  if (!line || !header) {
    st = UL_ERR_NOMEM;
    goto done;
  }
  if ((st = ulw_csv_header(plan, header, ULW_ROW_MAX)) != UL_OK) goto done;
  long lineno = 1;
  if (!fgets(line, ULW_ROW_MAX, f)) goto done; /* empty file: nothing to resume */
  /* the comment lines of the preamble (plan, version) come before the header */
  while (line[0] == '#') {
    if (!fgets(line, ULW_ROW_MAX, f)) goto done; /* only comments: nothing to resume */
    ++lineno;
  }
  if (strcmp(line, header) != 0) {
    st = ul_fail(UL_ERR_PARSE, err, err_sz,
            "%s: its header is not this sweep's (other --vary keys or engines); use another "
            "--out or delete it",
            path);
    goto done;
  }
  while (fgets(line, ULW_ROW_MAX, f)) {
    ++lineno;
    size_t idx = 0;
    if (!ulw_csv_row_match(plan, line, &idx)) {
      size_t len = strlen(line);
      if (len > 0 && line[len - 1] != '\n' && feof(f)) break; /* killed mid-write */
      st = ul_fail(UL_ERR_PARSE, err, err_sz,
              "%s:%ld: not a row of this sweep (its values differ from the grid's); use "
              "another --out or delete it",
              path, lineno);
      goto done;
    }
    if (!rows[idx]) {
      rows[idx] = strdup(line);
      if (!rows[idx]) {
        st = UL_ERR_NOMEM;
        goto done;
      }
    }
  }
  if (ferror(f)) {
    st = ul_fail(UL_ERR_IO, err, err_sz, "%s: read error", path);
  }
done:
  if (st == UL_ERR_NOMEM) ul_fail(st, err, err_sz, "%s: out of memory", path);
  if (st != UL_OK) ulw_rows_free(rows, total);
  free(line);
  free(header);
  fclose(f);
  return st;
}

ulStatus ulw_rows_write(const ulwPlan* plan, const char* path, char* const* rows, char* err,
                        size_t err_sz) {
  size_t total = ulw_plan_total(plan);
  char* header = malloc(ULW_ROW_MAX);
  ulStatus st = UL_OK;
  ulOutFile* o = malloc(sizeof *o);
  if (!header || !o) {
    free(header);
    free(o);
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "%s: out of memory", path);
  }
  if ((st = ulw_csv_preamble(plan, header, ULW_ROW_MAX)) != UL_OK) goto done;
  {
    size_t pl = strlen(header);
    if ((st = ulw_csv_header(plan, header + pl, ULW_ROW_MAX - pl)) != UL_OK) goto done;
  }
  /* through a temporary file and a rename: complete or not at all (outfile.h) */
  if (ul_outfile_open(o, path, "w", err, err_sz) != 0) {
    st = UL_ERR_IO;
    goto done;
  }
  fputs(header, o->f);
  for (size_t i = 0; i < total; ++i) {
    if (rows[i]) fputs(rows[i], o->f);
  }
  if (ul_outfile_commit(o, err, err_sz) != 0) st = UL_ERR_IO;
done:
  free(o);
  free(header);
  return st;
}
