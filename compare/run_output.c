/* The outputs of one run: the run JSON of `undulab run --json` and the trajectory table
 * of `undulab run --trajectory` (ul/compare.h, "one run's outputs"). One writer for the
 * program, the Python module and programs linked against the library, so that all of
 * them give the same bytes (and, read back, the same doubles) for the same run.
 */
#include "ul/compare.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/metrics.h"

/* ---- run JSON ----------------------------------------------------------------------- */

static void json_key(FILE* f, int* first, const char* key) {
  fputs(*first ? "{\n  " : ",\n  ", f);
  *first = 0;
  ulc_json_string(f, key);
  fputs(": ", f);
}

static void json_value(FILE* f, double v) {
  if (isfinite(v)) {
    fprintf(f, "%.17g", v);
  } else {
    fputs("null", f);
  }
}

static void json_text(FILE* f, const char* v) {
  if (v) {
    ulc_json_string(f, v);
  } else {
    fputs("null", f);
  }
}

/* A row of the metrics table is written for this run: the run JSON's keys, the
 * stick/slip ones only for dry and hybrid runs of an engine that keeps that ledger. */
static int written(const ulMetricDef* m, const uleEngine* e, const ulParams* p) {
  if (!(m->flags & UL_METRIC_RUN)) return 0;
  if (m->flags & UL_METRIC_STICK_SLIP) return e->stick_slip && p->env != UL_ENV_VISCOUS;
  if (m->flags & UL_METRIC_ESTIMATED) return e->error_estimate;
  return 1;
}

static void help_row(FILE* f, const char* key, const char* unit, const char* doc) {
  char u[24] = "";
  if (unit && unit[0]) snprintf(u, sizeof u, "[%s]", unit);
  fprintf(f, "  %-17s %-10s %s\n", key, u, doc);
}

void ulc_run_json_help(FILE* f) {
  int stick_header = 0, estimate_header = 0;
  for (int i = 0; i < ul_metric_count(); ++i) {
    const ulMetricDef* m = ul_metric_at(i);
    if (!(m->flags & UL_METRIC_RUN)) continue;
    if ((m->flags & UL_METRIC_ESTIMATED) && !estimate_header) {
      char names[256] = "";
      size_t n = 0;
      for (int k = 0; k < ule_engine_count(); ++k) {
        if (!ule_engine_at(k)->error_estimate || n >= sizeof names) continue;
        int w = snprintf(names + n, sizeof names - n, "%s%s", n ? ", " : "", ule_engine_at(k)->name);
        if (w > 0) n += (size_t)w;
      }
      fprintf(f, "  with an engine that estimates its own error (%s), also (relative; near-zero\n"
                 "  speeds on %g L f):\n", names, ULE_SPEED_SCALE);
      estimate_header = 1;
    }
    if ((m->flags & UL_METRIC_STICK_SLIP) && !stick_header) {
      char names[256] = "";
      size_t n = 0;
      for (int k = 0; k < ule_engine_count(); ++k) {
        if (!ule_engine_at(k)->stick_slip || n >= sizeof names) continue;
        int w = snprintf(names + n, sizeof names - n, "%s%s", n ? ", " : "", ule_engine_at(k)->name);
        if (w > 0) n += (size_t)w;
      }
      fprintf(f, "  with a dry or hybrid environment and an engine with a stick/slip ledger\n"
                 "  (%s), also:\n", names);
      stick_header = 1;
    }
    help_row(f, m->name, m->unit, m->doc);
  }
  for (int k = 0; k < ule_engine_count(); ++k) {
    const uleEngine* e = ule_engine_at(k);
    if (e->n_extras == 0) continue;
    if (e->extras_note && e->extras_note[0]) {
      fprintf(f, "  with --engine %s, also (%s):\n", e->name, e->extras_note);
    } else {
      fprintf(f, "  with --engine %s, also:\n", e->name);
    }
    for (int x = 0; x < e->n_extras; ++x) help_row(f, e->extras[x].name, e->extras[x].unit, e->extras[x].doc);
  }
  fprintf(f, "  and last, the provenance:\n");
  help_row(f, "version", "", "undulab's version that made the result");
  help_row(f, "revision", "", "source revision of the build (git commit at configure time;\n"
           "                               -dirty: tracked files differed; unknown: not a git checkout)");
  help_row(f, "inputs", "", "the scene as run: \"keys\" every key with its value (SI, as in\n"
           "                               the scene file), \"set\" the keys that came from --set\n"
           "                               (undulab run --from FILE.json reruns it)");
}

/* ---- inputs: the scene as run -------------------------------------------------------- */

/* 1 if s[0..n) is a JSON number (RFC 8259 grammar), so it can be copied as it is. */
static int json_number_text(const char* s, size_t n) {
  size_t i = 0;
  if (i < n && s[i] == '-') ++i;
  if (i >= n) return 0;
  if (s[i] == '0') {
    ++i;
  } else if (s[i] >= '1' && s[i] <= '9') {
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i;
  } else {
    return 0;
  }
  if (i < n && s[i] == '.') {
    ++i;
    if (i >= n || s[i] < '0' || s[i] > '9') return 0;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i;
  }
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    if (i >= n || s[i] < '0' || s[i] > '9') return 0;
    while (i < n && s[i] >= '0' && s[i] <= '9') ++i;
  }
  return i == n;
}

/* One value of the INI text as JSON: a number as written (the shortest text that reads
 * back to the same double), a list of numbers ("a, b, c") as an array, anything else as
 * a string. The scene's title is always a string. */
static void inputs_value(FILE* f, const char* sec, const char* v) {
  if (strcmp(sec, "scene") != 0) {
    size_t len = strlen(v);
    if (json_number_text(v, len)) {
      fputs(v, f);
      return;
    }
    int list = strstr(v, ", ") != NULL;
    for (const char* b = v; list && *b;) {
      const char* c = strstr(b, ", ");
      size_t n = c ? (size_t)(c - b) : strlen(b);
      if (!json_number_text(b, n)) list = 0;
      b += n + (c ? 2 : 0);
    }
    if (list) {
      fputc('[', f);
      fputs(v, f); /* "a, b, c": JSON's own separator */
      fputc(']', f);
      return;
    }
  }
  ulc_json_string(f, v);
}

/* "inputs": {"keys": {"section.key": value, ...}, "set": ["section.key", ...]}: every key
 * of the scene as run (uls_scene_write's keys: body, environment, gait, initial, run,
 * [expect], [tolerance], the engines' sections), then the keys whose value came from
 * --set. undulab run --from reads it back (src/cli/run_from.c). */
typedef struct InputsWriter {
  FILE* f;
  int n;       /* keys written */
  int pass;    /* 0: "keys", 1: "set" */
} InputsWriter;

static void inputs_key(const char* key, const char* value, int from_set, void* user) {
  InputsWriter* w = user;
  if (w->pass == 0) {
    fputs(w->n++ ? ",\n      " : "\n      ", w->f);
    ulc_json_string(w->f, key);
    fputs(": ", w->f);
    inputs_value(w->f, strncmp(key, "scene.", 6) == 0 ? "scene" : "", value);
  } else if (from_set) {
    if (w->n++) fputs(", ", w->f);
    ulc_json_string(w->f, key);
  }
}

static void inputs_json(FILE* f, const ulsScene* sc) {
  InputsWriter w = {f, 0, 0};
  fputs("{\n    \"keys\": {", f);
  uls_scene_each_key(sc, inputs_key, &w);
  fputs(w.n ? "\n    },\n    \"set\": [" : "},\n    \"set\": [", f);
  w.n = 0;
  w.pass = 1;
  uls_scene_each_key(sc, inputs_key, &w);
  fputs("]\n  }", f);
}

void ulc_run_json(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                  const uleInfo* info) {
  const ulParams* p = &sc->params;
  int first = 1;
  for (int i = 0; i < ul_metric_count(); ++i) {
    const ulMetricDef* m = ul_metric_at(i);
    if (!written(m, e, p)) continue;
    json_key(f, &first, m->name);
    switch (m->type) {
      case UL_METRIC_REAL: json_value(f, ul_metric_real(m, p, r)); break;
      case UL_METRIC_INT:
      case UL_METRIC_LONG: fprintf(f, "%ld", ul_metric_long(m, p, r)); break;
      case UL_METRIC_NAME: json_text(f, ul_metric_text(m, p, r)); break;
      case UL_METRIC_FLAG: {
        const int v = ul_metric_flag(m, p, r);
        fputs(v < 0 ? "null" : (v ? "true" : "false"), f);
        break;
      }
      case UL_METRIC_ESTIMATE:
        fputc('{', f);
        for (int k = 0; ul_metric_estimate_name(k); ++k) {
          if (k) fputs(", ", f);
          ulc_json_string(f, ul_metric_estimate_name(k));
          fputs(": ", f);
          json_value(f, ul_metric_estimate(m, r, k));
        }
        fputc('}', f);
        break;
      case UL_METRIC_PAIRS:
        fputc('[', f);
        for (int k = 0; k < p->nlink; ++k) {
          fputs(k ? ", [" : "[", f);
          json_value(f, ul_metric_pair(m, r, k, 0));
          fputs(", ", f);
          json_value(f, ul_metric_pair(m, r, k, 1));
          fputc(']', f);
        }
        fputc(']', f);
        break;
      default: /* the writer's context */
        if (strcmp(m->name, "engine") == 0) {
          json_text(f, e->name);
        } else if (strcmp(m->name, "scene") == 0) {
          json_text(f, sc->path[0] ? sc->path : NULL);
        } else if (strcmp(m->name, "title") == 0) {
          json_text(f, sc->title);
        } else if (strcmp(m->name, "expect") == 0) {
          fputc('{', f);
          for (int k = 0; k < sc->n_expect; ++k) {
            if (k) fputs(", ", f);
            ulc_json_string(f, sc->expect[k].name);
            fprintf(f, ": %.17g", sc->expect[k].value);
          }
          fputc('}', f);
        } else {
          fputs("null", f);
        }
        break;
    }
  }
  for (int x = 0; info && x < e->n_extras && x < ULE_MAX_EXTRAS; ++x) {
    json_key(f, &first, e->extras[x].name);
    if (e->extras[x].type == ULE_KEY_NUMBER) {
      json_value(f, info->number[x]);
    } else {
      json_text(f, info->text[x]);
    }
  }
  /* provenance: what made this result (undulab run --from reruns it) */
  json_key(f, &first, "version");
  json_text(f, ul_version());
  json_key(f, &first, "revision");
  json_text(f, ul_source_revision());
  json_key(f, &first, "inputs");
  inputs_json(f, sc);
  fputs("\n}\n", f);
}

/* ---- trajectory table ------------------------------------------------------------------ */

/* The stick columns exist for engines with the exact law's flags on dry or hybrid ground. */
static int stick_cols(const ulParams* p, int stick_slip) {
  return stick_slip && p->env != UL_ENV_VISCOUS;
}

int ulc_trajectory_ncols(const ulParams* p, int stick_slip) {
  const int n = p->nlink;
  return 5 + n + 2 * (n + 1) + 4 + (stick_cols(p, stick_slip) ? 2 * n : 0);
}

ulStatus ulc_trajectory_column(const ulParams* p, int stick_slip, int c, char* out, size_t out_sz) {
  static const char* const kHead[] = {"t", "u1", "u2", "com_x", "com_y"};
  static const char* const kTail[] = {"work", "diss_friction", "diss_damping", "energy"};
  const int n = p->nlink, tail = 5 + n + 2 * (n + 1);
  if (!out || out_sz == 0 || c < 0 || c >= ulc_trajectory_ncols(p, stick_slip)) return UL_ERR_ARG;
  int w;
  if (c < 5) {
    w = snprintf(out, out_sz, "%s", kHead[c]);
  } else if (c < 5 + n) {
    w = snprintf(out, out_sz, "theta_%d", c - 5 + 1);
  } else if (c < tail) {
    const int k = c - 5 - n;
    w = snprintf(out, out_sz, "%c%d", k % 2 ? 'y' : 'x', k / 2);
  } else if (c < tail + 4) {
    w = snprintf(out, out_sz, "%s", kTail[c - tail]);
  } else {
    const int k = c - tail - 4;
    w = snprintf(out, out_sz, "stick_%c_%d", k % 2 ? 'n' : 't', k / 2 + 1);
  }
  return (w < 0 || (size_t)w >= out_sz) ? UL_ERR_RANGE : UL_OK;
}

void ulc_trajectory_row(const ulParams* p, int stick_slip, const ulSample* s, double* row) {
  const int n = p->nlink;
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(p, s->u, s->theta, pts);
  int c = 0;
  row[c++] = s->t;
  row[c++] = s->u[0];
  row[c++] = s->u[1];
  row[c++] = s->com[0];
  row[c++] = s->com[1];
  for (int i = 0; i < n; ++i) row[c++] = s->theta[i];
  for (int i = 0; i <= n; ++i) {
    row[c++] = pts[i][0];
    row[c++] = pts[i][1];
  }
  row[c++] = s->work;
  row[c++] = s->diss_friction;
  row[c++] = s->diss_damping;
  row[c++] = s->energy;
  if (stick_cols(p, stick_slip)) {
    for (int i = 0; i < n; ++i) {
      row[c++] = s->stuck[i][0];
      row[c++] = s->stuck[i][1];
    }
  }
}

ulStatus ulc_trajectory_csv(FILE* f, const ulParams* p, const ulTrajectory* tr, int stick_slip,
                            char* err, size_t err_sz) {
  const int ncols = ulc_trajectory_ncols(p, stick_slip);
  char name[32];
  for (int c = 0; c < ncols; ++c) {
    ulc_trajectory_column(p, stick_slip, c, name, sizeof name);
    fprintf(f, "%s%s", c ? "," : "", name);
  }
  fputc('\n', f);
  double row[ULC_TRAJECTORY_MAX_COLS];
  for (size_t k = 0; k < tr->count; ++k) {
    ulc_trajectory_row(p, stick_slip, &tr->samples[k], row);
    for (int c = 0; c < ncols; ++c) fprintf(f, c ? ",%.17g" : "%.17g", row[c]); /* flags: 0, 1 */
    fputc('\n', f);
  }
  if (fflush(f) != 0 || ferror(f)) return ul_fail(UL_ERR_IO, err, err_sz, "write error");
  return UL_OK;
}
