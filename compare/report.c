/* undulab compare: report writers (table, markdown, csv, json) for ulcReport.
 * Every number is formatted from the report alone: nothing depends on the wall clock,
 * so the same runs give the same bytes. JSON numbers use %.17g (non-finite: null).
 */
#include "ul/compare.h"
#include "ul/metrics.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef UL_VERSION
#define UL_VERSION "unknown"
#endif

/* ---- small formatting helpers ------------------------------------------------------------ */

static const char* pct(char* buf, size_t sz, double x) {
  if (isnan(x)) {
    snprintf(buf, sz, "nan");
  } else if (isinf(x)) {
    snprintf(buf, sz, "inf");
  } else {
    snprintf(buf, sz, "%.3g%%", 100.0 * x);
  }
  return buf;
}

static const char* spct(char* buf, size_t sz, double x) {
  if (!isfinite(x)) return pct(buf, sz, x);
  snprintf(buf, sz, "%+.3g%%", 100.0 * x);
  return buf;
}

static const char* num(char* buf, size_t sz, double x) {
  snprintf(buf, sz, "%.6g", x);
  return buf;
}

static const char* check_name(ulcCheck c) {
  return c == ULC_CHECK_PASS ? "pass" : c == ULC_CHECK_FAIL ? "FAIL" : "-";
}

static const char* tol_text(char* buf, size_t sz, const ulcRow* row) {
  char p[32];
  switch (row->tol_source) {
    case ULC_TOL_SCENE:
      snprintf(buf, sz, "%s (line %d)", pct(p, sizeof p, row->tol), row->tol_line);
      break;
    case ULC_TOL_OPTION:
      snprintf(buf, sz, "%s (option)", pct(p, sizeof p, row->tol));
      break;
    default:
      snprintf(buf, sz, "-");
      break;
  }
  return buf;
}

static const char* kind_name(ulcRowKind k) {
  static const char* const kNames[ULC_ROW_KIND_COUNT] = {"metric", "path", "amplitude", "phase"};
  return (k >= 0 && k < ULC_ROW_KIND_COUNT) ? kNames[k] : "?";
}

void ulc_json_string(FILE* f, const char* s) {
  fputc('"', f);
  for (const unsigned char* c = (const unsigned char*)(s ? s : ""); *c; ++c) {
    switch (*c) {
      case '"': fputs("\\\"", f); break;
      case '\\': fputs("\\\\", f); break;
      case '\n': fputs("\\n", f); break;
      case '\r': fputs("\\r", f); break;
      case '\t': fputs("\\t", f); break;
      default:
        if (*c < 0x20) {
          fprintf(f, "\\u%04x", *c);
        } else {
          fputc(*c, f);
        }
    }
  }
  fputc('"', f);
}

static void json_num(FILE* f, double x) {
  if (isfinite(x)) {
    fprintf(f, "%.17g", x);
  } else {
    fputs("null", f);
  }
}

/* The scene as an INI text (uls_scene_write) in a malloc'd string; NULL on failure. */
static char* scene_text(const ulsScene* sc) {
  FILE* t = tmpfile();
  if (!t) return NULL;
  char* buf = NULL;
  if (uls_scene_write(sc, t) != UL_OK || fflush(t) != 0) goto done;
  long n = ftell(t);
  if (n < 0 || fseek(t, 0, SEEK_SET) != 0) goto done;
  buf = malloc((size_t)n + 1);
  if (!buf) goto done;
  if (fread(buf, 1, (size_t)n, t) != (size_t)n) {
    free(buf);
    buf = NULL;
    goto done;
  }
  buf[n] = '\0';
done:
  fclose(t);
  return buf;
}

static const char* scene_name(const ulcReport* r) {
  return r->scene.path[0] ? r->scene.path : "(built-in default)";
}

/* ---- table and markdown --------------------------------------------------------------------- */

static void engines_text(FILE* f, const ulcReport* r, int md) {
  for (int i = 0; i < r->n_engines; ++i) {
    const ulcEngineRun* e = &r->engine[i];
    char dt[48] = "", name[64];
    if (e->info.dt > 0.0) snprintf(dt, sizeof dt, ", dt %g s", e->info.dt);
    if (md) {
      snprintf(name, sizeof name, "- `%s`:", e->name);
    } else {
      snprintf(name, sizeof name, "  %-15s", e->name);
    }
    fprintf(f, "%s %s, %s; %s%s; %ld steps; tracking error %.3g rad; energy residual %.3g%s\n",
            name, e->info.version, e->info.precision, e->info.settings, dt, e->info.steps,
            e->info.tracking_error, e->result.metrics.residual,
            i == r->reference ? " (reference)" : "");
  }
}

static void table_header(FILE* f, const ulcReport* r, int md) {
  const int ref = r->reference;
  if (md) {
    fprintf(f, "| metric | unit |");
    for (int i = 0; i < r->n_engines; ++i) fprintf(f, " %s |", r->engine[i].name);
    for (int i = 0; i < r->n_engines; ++i) {
      if (i == ref) continue;
      fprintf(f, " %s − %s | rel | check |", r->engine[i].name, r->engine[ref].name);
    }
    fprintf(f, " tolerance | expect |\n|---|---|");
    for (int i = 0; i < r->n_engines; ++i) fprintf(f, "---:|");
    for (int i = 0; i < r->n_engines; ++i) {
      if (i != ref) fprintf(f, "---:|---:|---|");
    }
    fprintf(f, "---|---:|\n");
    return;
  }
  fprintf(f, "  %-16s %-9s", "metric", "unit");
  for (int i = 0; i < r->n_engines; ++i) fprintf(f, " %14s", r->engine[i].name);
  for (int i = 0; i < r->n_engines; ++i) {
    if (i == ref) continue;
    char h[64];
    snprintf(h, sizeof h, "abs(%s)", r->engine[i].name);
    fprintf(f, " %14s", h);
    snprintf(h, sizeof h, "rel(%s)", r->engine[i].name);
    fprintf(f, " %14s %5s", h, "check");
  }
  fprintf(f, "  %-18s %s\n", "tolerance", "expect");
}

static void table_row(FILE* f, const ulcReport* r, const ulcRow* row, int md) {
  const int ref = r->reference;
  char b[64], t[64], ex[64] = "-";
  if (row->has_expect) num(ex, sizeof ex, row->expect);
  /* a path row's value is RMS / body length (1) but its difference column the RMS
     distance in m: the unit column says both */
  const char* unit = row->kind == ULC_ROW_PATH ? "1; abs m" : row->unit;
  if (md) {
    fprintf(f, "| %s | %s |", row->name, unit);
  } else {
    fprintf(f, "  %-16s %-9s", row->name, unit);
  }
  for (int i = 0; i < r->n_engines; ++i) {
    num(b, sizeof b, row->value[i]);
    if (row->kind == ULC_ROW_PATH && i == ref) snprintf(b, sizeof b, "0");
    fprintf(f, md ? " %s |" : " %14s", b);
  }
  for (int i = 0; i < r->n_engines; ++i) {
    if (i == ref) continue;
    num(b, sizeof b, row->abs_diff[i]);
    fprintf(f, md ? " %s |" : " %14s", b);
    pct(b, sizeof b, row->rel_diff[i]);
    if (md) {
      fprintf(f, " %s | %s |", b, row->check[i] == ULC_CHECK_FAIL ? "**FAIL**" : check_name(row->check[i]));
    } else {
      fprintf(f, " %14s %5s", b, check_name(row->check[i]));
    }
  }
  tol_text(t, sizeof t, row);
  if (md) {
    fprintf(f, " %s | %s |\n", t, ex);
  } else {
    fprintf(f, "  %-18s %s\n", t, ex);
  }
}

static void dt_text(FILE* f, const ulcReport* r, const ulcDtStudy* d, int md) {
  const ulcEngineRun* e = &r->engine[d->engine];
  char b[64];
  if (md) {
    fprintf(f, "\n**dt study: %s against %s** (signed relative discrepancy at each step; "
               "order and extrapolation by Richardson over the last three steps)\n\n| metric |",
            e->name, r->engine[r->reference].name);
    for (int lv = 0; lv < d->levels; ++lv) fprintf(f, " dt = %g s |", d->dt[lv]);
    fprintf(f, " order | extrapolated | rel (extrap.) | verdict |\n|---|");
    for (int lv = 0; lv < d->levels; ++lv) fprintf(f, "---:|");
    fprintf(f, "---:|---:|---:|---|\n");
  } else {
    fprintf(f, "\ndt study: %s against %s (signed relative discrepancy at each step; order and\n"
               "extrapolation by Richardson over the last three steps)\n  %-16s",
            e->name, r->engine[r->reference].name, "metric");
    for (int lv = 0; lv < d->levels; ++lv) {
      char h[48];
      snprintf(h, sizeof h, "dt=%g", d->dt[lv]);
      fprintf(f, " %12s", h);
    }
    fprintf(f, " %7s %14s %13s  %s\n", "order", "extrapolated", "rel(extrap)", "verdict");
  }
  for (int k = 0; k < d->n_rows; ++k) {
    const ulcDtRow* dr = &d->rows[k];
    fprintf(f, md ? "| %s |" : "  %-16s", dr->name);
    for (int lv = 0; lv < d->levels; ++lv) fprintf(f, md ? " %s |" : " %12s", spct(b, sizeof b, dr->rel_diff[lv]));
    char o[32], x[32], rx[32];
    if (isfinite(dr->order)) {
      snprintf(o, sizeof o, "%.2f", dr->order);
    } else {
      snprintf(o, sizeof o, "-");
    }
    if (isfinite(dr->extrapolated)) {
      num(x, sizeof x, dr->extrapolated);
      spct(rx, sizeof rx, dr->rel_extrapolated);
    } else {
      snprintf(x, sizeof x, "-");
      snprintf(rx, sizeof rx, "-");
    }
    if (md) {
      fprintf(f, " %s | %s | %s | %s |\n", o, x, rx, ulc_verdict_name(dr->verdict));
    } else {
      fprintf(f, " %7s %14s %13s  %s\n", o, x, rx, ulc_verdict_name(dr->verdict));
    }
  }
  fprintf(f, md ? "\nsteps:" : "  steps:");
  for (int lv = 0; lv < d->levels; ++lv) fprintf(f, " %ld", d->steps[lv]);
  fputc('\n', f);
}

/* Engines with their own error estimate: the estimate and whether each key discrepancy is
 * within it (nothing for engines without one). */
static void estimates_text(FILE* f, const ulcReport* r, int md) {
  static const char* const kKey[3] = {"speed", "cot", "power"};
  for (int i = 0; i < r->n_engines; ++i) {
    const ulcEngineRun* e = &r->engine[i];
    if (e->est_verdict[0] < 0) continue;
    fprintf(f, md ? "\n- `%s` error estimate (relative):" : "\n  %s error estimate (relative):", e->name);
    for (int k = 0; k < 3; ++k) fprintf(f, " %s %.2g%s", kKey[k], e->result.error_estimate[k], k < 2 ? "," : ";");
    fputs(" discrepancy / estimate:", f);
    for (int k = 0; k < 3; ++k) {
      fprintf(f, " %s %.2g (%s)%s", kKey[k], e->est_ratio[k], ulc_verdict_name((ulcVerdict)e->est_verdict[k]),
              k < 2 ? "," : "\n");
    }
  }
}

static void write_text(FILE* f, const ulcReport* r, int md) {
  const ulParams* p = &r->scene.params;
  if (md) {
    fprintf(f, "\n## %s\n\n", r->scene.title[0] ? r->scene.title : scene_name(r));
    fprintf(f, "`%s`: %s, %d links, window [%g, %g] s (%s protocol), sampled every %g s; "
               "reference engine `%s`.\n\n",
            scene_name(r), ul_env_name(p->env), p->nlink, r->window[0], r->window[1],
            ul_protocol_name(p->protocol), p->sample_dt, r->engine[r->reference].name);
  } else {
    fprintf(f, "scene     %s%s%s%s\n", scene_name(r), r->scene.title[0] ? " (" : "", r->scene.title,
            r->scene.title[0] ? ")" : "");
    fprintf(f, "window    [%g, %g] s (%s protocol), %s, %d links, sampled every %g s\n", r->window[0],
            r->window[1], ul_protocol_name(p->protocol), ul_env_name(p->env), p->nlink, p->sample_dt);
    fprintf(f, "engines\n");
  }
  engines_text(f, r, md);
  fputc('\n', f);
  table_header(f, r, md);
  for (int k = 0; k < r->n_rows; ++k) table_row(f, r, &r->rows[k], md);
  estimates_text(f, r, md);
  for (int k = 0; k < r->n_dt; ++k) dt_text(f, r, &r->dt[k], md);
  if (md) {
    fprintf(f, "\n%d passed, %d failed (this scene)\n", r->n_passed, r->n_failed);
  } else {
    fprintf(f, "  %d passed, %d failed (this scene)\n\n", r->n_passed, r->n_failed);
  }
}

/* ---- csv ------------------------------------------------------------------------------------ */

static void csv_field(FILE* f, const char* s) {
  int quote = strpbrk(s, ",\"\n") != NULL;
  if (!quote) {
    fputs(s, f);
    return;
  }
  fputc('"', f);
  for (; *s; ++s) {
    if (*s == '"') fputc('"', f);
    fputc(*s, f);
  }
  fputc('"', f);
}

static void csv_num(FILE* f, double x) {
  fputc(',', f);
  if (isfinite(x)) fprintf(f, "%.17g", x);
  else if (!isnan(x)) fputs(x > 0 ? "inf" : "-inf", f);
}

static void write_csv(FILE* f, const ulcReport* r) {
  const int ref = r->reference;
  for (int k = 0; k < r->n_rows; ++k) {
    const ulcRow* row = &r->rows[k];
    for (int i = 0; i < r->n_engines; ++i) {
      csv_field(f, scene_name(r));
      fprintf(f, ",compare,%s,%s,%s,", row->name, row->unit, kind_name(row->kind));
      csv_field(f, r->engine[i].name);
      fputc(',', f);
      csv_field(f, r->engine[ref].name);
      fputc(',', f); /* dt: empty for the main comparison */
      if (r->engine[i].info.dt > 0.0) fprintf(f, "%.17g", r->engine[i].info.dt);
      csv_num(f, row->value[i]);
      csv_num(f, row->value[ref]);
      csv_num(f, row->abs_diff[i]);
      csv_num(f, row->rel_diff[i]);
      if (row->tol_source != ULC_TOL_NONE) {
        csv_num(f, row->tol);
      } else {
        fputc(',', f);
      }
      fprintf(f, ",%s", i == ref ? "reference" : row->check[i] == ULC_CHECK_PASS ? "pass"
                                             : row->check[i] == ULC_CHECK_FAIL ? "fail" : "");
      if (row->has_expect) {
        csv_num(f, row->expect);
      } else {
        fputc(',', f);
      }
      fputs(",,,\n", f); /* order, extrapolated, verdict: dt study only */
    }
  }
  for (int k = 0; k < r->n_dt; ++k) {
    const ulcDtStudy* d = &r->dt[k];
    for (int m = 0; m < d->n_rows; ++m) {
      const ulcDtRow* dr = &d->rows[m];
      const ulcRow* row = ulc_report_row(r, dr->name);
      for (int lv = 0; lv < d->levels; ++lv) {
        csv_field(f, scene_name(r));
        fprintf(f, ",dt_study,%s,%s,%s,", dr->name, row ? row->unit : "", row ? kind_name(row->kind) : "");
        csv_field(f, r->engine[d->engine].name);
        fputc(',', f);
        csv_field(f, r->engine[ref].name);
        fprintf(f, ",%.17g", d->dt[lv]);
        csv_num(f, dr->value[lv]);
        csv_num(f, row ? row->value[ref] : NAN);
        csv_num(f, row ? dr->value[lv] - row->value[ref] : NAN);
        csv_num(f, dr->rel_diff[lv]);
        fputs(",,,", f); /* tolerance, check, expect */
        csv_num(f, dr->order);
        csv_num(f, dr->extrapolated);
        fprintf(f, ",%s\n", ulc_verdict_name(dr->verdict));
      }
    }
  }
}

/* ---- json ------------------------------------------------------------------------------------ */

/* The "metrics" object: every field of ulMetrics, in the order of the metrics table. */
static void json_metrics(FILE* f, const ulParams* p, const ulResult* res) {
  int first = 1;
  fputc('{', f);
  for (int i = 0; i < ul_metric_count(); ++i) {
    const ulMetricDef* m = ul_metric_at(i);
    if (!(m->flags & UL_METRIC_MEASURED)) continue;
    fprintf(f, "%s\"%s\": ", first ? "" : ", ", m->name);
    first = 0;
    if (m->type == UL_METRIC_NAME) {
      fprintf(f, "\"%s\"", ul_metric_text(m, p, res));
    } else {
      json_num(f, ul_metric_real(m, p, res));
    }
  }
  fputc('}', f);
}

static void json_engine_map(FILE* f, const ulcReport* r, const double* v, int skip_ref) {
  fputc('{', f);
  int first = 1;
  for (int i = 0; i < r->n_engines; ++i) {
    if (skip_ref && i == r->reference) continue;
    if (!first) fputs(", ", f);
    first = 0;
    ulc_json_string(f, r->engine[i].name);
    fputs(": ", f);
    json_num(f, v[i]);
  }
  fputc('}', f);
}

static ulStatus write_json(FILE* f, const ulcReport* r, int index) {
  const ulParams* p = &r->scene.params;
  char* ini = scene_text(&r->scene);
  if (!ini) return UL_ERR_IO;
  fprintf(f, "%s\n    {\"scene\": ", index ? "," : "");
  ulc_json_string(f, r->scene.path[0] ? r->scene.path : NULL);
  fputs(", \"title\": ", f);
  ulc_json_string(f, r->scene.title);
  fputs(",\n     \"scene_as_run\": ", f);
  ulc_json_string(f, ini);
  free(ini);
  fprintf(f, ",\n     \"env\": \"%s\", \"links\": %d, \"protocol\": \"%s\", \"sample_dt\": ", ul_env_name(p->env),
          p->nlink, ul_protocol_name(p->protocol));
  json_num(f, p->sample_dt);
  fputs(", \"window\": [", f);
  json_num(f, r->window[0]);
  fputs(", ", f);
  json_num(f, r->window[1]);
  fputs("], \"reference\": ", f);
  ulc_json_string(f, r->engine[r->reference].name);
  fputs(",\n     \"engines\": [", f);
  for (int i = 0; i < r->n_engines; ++i) {
    const ulcEngineRun* e = &r->engine[i];
    fprintf(f, "%s\n       {\"name\": ", i ? "," : "");
    ulc_json_string(f, e->name);
    fputs(", \"version\": ", f);
    ulc_json_string(f, e->info.version);
    fputs(", \"precision\": ", f);
    ulc_json_string(f, e->info.precision);
    fputs(", \"settings\": ", f);
    ulc_json_string(f, e->info.settings);
    fputs(", \"dt\": ", f);
    json_num(f, e->info.dt);
    fputs(", \"tracking_error\": ", f);
    json_num(f, e->info.tracking_error);
    fprintf(f, ", \"steps\": %ld, \"rejected\": %ld,\n        \"metrics\": ", e->info.steps, e->result.stats.rejected);
    json_metrics(f, &r->scene.params, &e->result);
    if (e->est_verdict[0] >= 0) {
      static const char* const kKey[3] = {"speed", "cot", "power"};
      fputs(",\n        \"error_estimate\": {", f);
      for (int k = 0; k < 3; ++k) {
        fprintf(f, "%s\"%s\": ", k ? ", " : "", kKey[k]);
        json_num(f, e->result.error_estimate[k]);
      }
      fputs("}, \"estimate_verdict\": {", f);
      for (int k = 0; k < 3; ++k) {
        fprintf(f, "%s\"%s\": ", k ? ", " : "", kKey[k]);
        ulc_json_string(f, ulc_verdict_name((ulcVerdict)e->est_verdict[k]));
      }
      fputc('}', f);
    }
    fputc('}', f);
  }
  fputs("],\n     \"rows\": [", f);
  for (int k = 0; k < r->n_rows; ++k) {
    const ulcRow* row = &r->rows[k];
    fprintf(f, "%s\n       {\"name\": ", k ? "," : "");
    ulc_json_string(f, row->name);
    fprintf(f, ", \"kind\": \"%s\", \"unit\": ", kind_name(row->kind));
    ulc_json_string(f, row->unit);
    fputs(", \"tolerance_key\": ", f);
    ulc_json_string(f, row->tol_key);
    fputs(", \"tolerance\": ", f);
    if (row->tol_source != ULC_TOL_NONE) {
      json_num(f, row->tol);
    } else {
      fputs("null", f);
    }
    fprintf(f, ", \"tolerance_source\": %s, \"tolerance_line\": %d, \"expect\": ",
            row->tol_source == ULC_TOL_SCENE ? "\"scene\"" : row->tol_source == ULC_TOL_OPTION ? "\"option\"" : "null",
            row->tol_line);
    if (row->has_expect) {
      json_num(f, row->expect);
    } else {
      fputs("null", f);
    }
    fputs(",\n        \"value\": ", f);
    json_engine_map(f, r, row->value, 0);
    fputs(", \"abs_diff\": ", f);
    json_engine_map(f, r, row->abs_diff, 1);
    fputs(", \"rel_diff\": ", f);
    json_engine_map(f, r, row->rel_diff, 1);
    fputs(", \"check\": {", f);
    int first = 1;
    for (int i = 0; i < r->n_engines; ++i) {
      if (i == r->reference) continue;
      fprintf(f, "%s", first ? "" : ", ");
      first = 0;
      ulc_json_string(f, r->engine[i].name);
      fprintf(f, ": %s", row->check[i] == ULC_CHECK_PASS ? "\"pass\"" : row->check[i] == ULC_CHECK_FAIL ? "\"fail\"" : "null");
    }
    fputs("}}", f);
  }
  fputs("],\n     \"dt_study\": [", f);
  for (int k = 0; k < r->n_dt; ++k) {
    const ulcDtStudy* d = &r->dt[k];
    fprintf(f, "%s\n       {\"engine\": ", k ? "," : "");
    ulc_json_string(f, r->engine[d->engine].name);
    fputs(", \"dt\": [", f);
    for (int lv = 0; lv < d->levels; ++lv) {
      if (lv) fputs(", ", f);
      json_num(f, d->dt[lv]);
    }
    fputs("], \"steps\": [", f);
    for (int lv = 0; lv < d->levels; ++lv) fprintf(f, "%s%ld", lv ? ", " : "", d->steps[lv]);
    fputs("], \"rows\": [", f);
    for (int m = 0; m < d->n_rows; ++m) {
      const ulcDtRow* dr = &d->rows[m];
      fprintf(f, "%s\n         {\"name\": ", m ? "," : "");
      ulc_json_string(f, dr->name);
      fputs(", \"value\": [", f);
      for (int lv = 0; lv < d->levels; ++lv) {
        if (lv) fputs(", ", f);
        json_num(f, dr->value[lv]);
      }
      fputs("], \"rel_diff\": [", f);
      for (int lv = 0; lv < d->levels; ++lv) {
        if (lv) fputs(", ", f);
        json_num(f, dr->rel_diff[lv]);
      }
      fputs("], \"order\": ", f);
      json_num(f, dr->order);
      fputs(", \"extrapolated\": ", f);
      json_num(f, dr->extrapolated);
      fputs(", \"rel_extrapolated\": ", f);
      json_num(f, dr->rel_extrapolated);
      fprintf(f, ", \"verdict\": \"%s\"}", ulc_verdict_name(dr->verdict));
    }
    fputs("]}", f);
  }
  fprintf(f, "],\n     \"passed\": %d, \"failed\": %d}", r->n_passed, r->n_failed);
  return UL_OK;
}

/* ---- public writers ---------------------------------------------------------------------------- */

ulStatus ulc_format_parse(const char* name, ulcFormat* out) {
  static const char* const kNames[ULC_FORMAT_COUNT] = {"table", "markdown", "csv", "json"};
  for (int i = 0; i < ULC_FORMAT_COUNT; ++i) {
    if (name && strcmp(name, kNames[i]) == 0) {
      *out = (ulcFormat)i;
      return UL_OK;
    }
  }
  return UL_ERR_RANGE;
}

ulStatus ulc_write_begin(FILE* f, ulcFormat fmt) { return ulc_write_begin_command(f, fmt, NULL); }

ulStatus ulc_write_begin_command(FILE* f, ulcFormat fmt, const char* command) {
  if (!f) return UL_ERR_ARG;
  /* the header: what made the report (version, revision, the command) */
  switch (fmt) {
    case ULC_FORMAT_TABLE:
      fprintf(f, "undulab compare: undulab %s, revision %s\n", UL_VERSION, ul_source_revision());
      if (command) fprintf(f, "command: %s\n", command);
      break;
    case ULC_FORMAT_CSV:
      fprintf(f, "# undulab compare: undulab %s, revision %s\n", UL_VERSION, ul_source_revision());
      if (command) fprintf(f, "# command: %s\n", command);
      break;
    default:
      break;
  }
  switch (fmt) {
    case ULC_FORMAT_CSV:
      fputs("scene,section,metric,unit,kind,engine,reference,dt,value,reference_value,abs_diff,"
            "rel_diff,tolerance,check,expect,order,extrapolated,verdict\n",
            f);
      break;
    case ULC_FORMAT_JSON:
      fprintf(f, "{\"undulab\": \"%s\", \"revision\": ", UL_VERSION);
      ulc_json_string(f, ul_source_revision());
      fputs(", \"reports\": [", f);
      break;
    case ULC_FORMAT_MARKDOWN:
      fputs("# undulab compare\n\n", f);
      fprintf(f, "Made by undulab %s, revision %s", UL_VERSION, ul_source_revision());
      if (command) {
        fputs(": `", f);
        fputs(command, f);
        fputc('`', f);
      }
      fputs(".\n\n", f);
      fputs(
            "Columns: each engine's value; the difference to the reference engine and its relative\n"
            "size; the check against the tolerance (relative, from the scene's `[tolerance]` line or\n"
            "an option); the scene's `[expect]` value. `head_rms` (head = P_N, the leading end of the\n"
            "driven link) and `path_rms` (centre of mass): value = RMS distance between the engines'\n"
            "paths over the window / body length, difference column = the RMS distance in m.\n"
            "`amplitude_J`, `phase_lag_J`: first harmonic of joint J's angle theta_J - theta_{J+1};\n"
            "the lag is behind the drive a sin(omega t), its relative size a fraction of a cycle.\n",
            f);
      break;
    default:
      break;
  }
  return ferror(f) ? UL_ERR_IO : UL_OK;
}

ulStatus ulc_write_report(FILE* f, ulcFormat fmt, const ulcReport* r, int index) {
  if (!f || !r) return UL_ERR_ARG;
  ulStatus st = UL_OK;
  switch (fmt) {
    case ULC_FORMAT_TABLE: write_text(f, r, 0); break;
    case ULC_FORMAT_MARKDOWN: write_text(f, r, 1); break;
    case ULC_FORMAT_CSV: write_csv(f, r); break;
    case ULC_FORMAT_JSON: st = write_json(f, r, index); break;
    default: return UL_ERR_ARG;
  }
  if (st != UL_OK) return st;
  return ferror(f) ? UL_ERR_IO : UL_OK;
}

ulStatus ulc_write_end(FILE* f, ulcFormat fmt, int n_passed, int n_failed) {
  if (!f) return UL_ERR_ARG;
  if (fmt == ULC_FORMAT_JSON) {
    fprintf(f, "\n  ],\n \"passed\": %d, \"failed\": %d}\n", n_passed, n_failed);
  } else if (fmt == ULC_FORMAT_MARKDOWN) {
    fprintf(f, "\n**Total: %d passed, %d failed**\n", n_passed, n_failed);
  }
  if (fflush(f) != 0) return UL_ERR_IO;
  return ferror(f) ? UL_ERR_IO : UL_OK;
}
