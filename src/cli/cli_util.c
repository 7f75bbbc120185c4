/* undulab command-line program: helpers shared by the subcommands (see cli_util.h). */
#include "cli_util.h"
#include "ul/compare.h" /* ulc_json_string */
#include "ul/metrics.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

void ul_cli_error(const char* cmd, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fprintf(stderr, "undulab %s: ", cmd);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

int ul_cli_exit_code(ulStatus s) {
  switch (s) {
    case UL_OK: return UL_EXIT_OK;
    case UL_ERR_ARG: case UL_ERR_IO: case UL_ERR_PARSE: case UL_ERR_RANGE: return UL_EXIT_USAGE;
    default: return UL_EXIT_NUMERIC;
  }
}

double ul_cli_wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- options -------------------------------------------------------------------------- */

/* Matches option `name` at argv[*i], as "--name VALUE" or "--name=VALUE". 1 (value set,
 * *i past it), 0 (another argument), -1 (no value; message printed). */
static int option_value(const char* cmd, int argc, char** argv, int* i, const char* name,
                        const char** value) {
  const char* arg = argv[*i];
  size_t n = strlen(name);
  if (strncmp(arg, name, n) != 0) return 0;
  if (arg[n] == '=') {
    *value = arg + n + 1;
    if (**value == '\0') {
      ul_cli_error(cmd, "option %s needs a value", name);
      return -1;
    }
    return 1;
  }
  if (arg[n] != '\0') return 0; /* a longer option name */
  if (*i + 1 >= argc) {
    ul_cli_error(cmd, "option %s needs a value", name);
    return -1;
  }
  *i += 1;
  *value = argv[*i];
  return 1;
}

int ul_cli_parse(const char* cmd, int argc, char** argv, const ulCliOpt* opts, int nopts,
                 ulCliPositionalFn positional, void* user) {
  int options_done = 0;
  for (int i = 1; i < argc; ++i) {
    const char* arg = argv[i];
    if (options_done || arg[0] != '-' || arg[1] == '\0') {
      if (!positional) {
        ul_cli_error(cmd, "unknown argument '%s' (try 'undulab %s --help')", arg, cmd);
        return UL_EXIT_USAGE;
      }
      if (positional(cmd, arg, user) < 0) return UL_EXIT_USAGE;
      continue;
    }
    if (strcmp(arg, "--") == 0) {
      options_done = 1;
      continue;
    }
    if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) return UL_CLI_HELP;
    int matched = 0;
    for (int k = 0; k < nopts && !matched; ++k) {
      const ulCliOpt* o = &opts[k];
      if (o->kind == UL_OPT_FLAG) {
        if (strcmp(arg, o->name) == 0) {
          *(int*)o->target = 1;
          matched = 1;
        }
        continue;
      }
      const char* v = NULL;
      int rc = option_value(cmd, argc, argv, &i, o->name, &v);
      if (rc < 0) return UL_EXIT_USAGE;
      if (rc == 0) continue;
      matched = 1;
      if (o->kind == UL_OPT_TEXT) {
        *(const char**)o->target = v;
      } else if (o->kind == UL_OPT_SET) {
        ulCliSceneArgs* a = o->target;
        if (a->nsets >= UL_CLI_MAX_SETS) {
          ul_cli_error(cmd, "more than %d --set overrides", UL_CLI_MAX_SETS);
          return UL_EXIT_USAGE;
        }
        a->sets[a->nsets++] = v;
      } else if (o->fn(cmd, o->name, v, o->target) < 0) {
        return UL_EXIT_USAGE;
      }
    }
    if (!matched) {
      ul_cli_error(cmd, "unknown option '%s' (try 'undulab %s --help')", arg, cmd);
      return UL_EXIT_USAGE;
    }
  }
  return UL_EXIT_OK;
}

int ul_cli_parse_double(const char* s, double* out) {
  char* end = NULL;
  double v = strtod(s, &end);
  if (end == s || *end != '\0' || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

int ul_cli_parse_long(const char* s, long lo, long hi, long* out) {
  char* end = NULL;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi) return -1;
  *out = v;
  return 0;
}

/* ---- scenes --------------------------------------------------------------------------------- */

int ul_cli_scene_path(const char* cmd, const char* arg, void* user) {
  ulCliSceneArgs* a = user;
  if (a->path) {
    ul_cli_error(cmd, "two scene files given ('%s' and '%s'); give one", a->path, arg);
    return -1;
  }
  a->path = arg;
  return 0;
}

int ul_cli_scene_load(const char* cmd, const ulCliSceneArgs* a, ulsScene* out) {
  char err[1024];
  err[0] = '\0';
  ulStatus st = uls_scene_load(a->path, out, err, sizeof err);
  for (int i = 0; st == UL_OK && i < a->nsets; ++i) st = uls_scene_set(out, a->sets[i], err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(cmd, "%s", err[0] ? err : ul_status_str(st));
    return ul_cli_exit_code(st);
  }
  return UL_EXIT_OK;
}

int ul_cli_scene_prepare(const char* cmd, const ulCliSceneArgs* a, ulsScene* out) {
  int code = ul_cli_scene_load(cmd, a, out);
  if (code != UL_EXIT_OK) return code;
  char err[1024];
  err[0] = '\0';
  ulStatus st = uls_scene_finish(out, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(cmd, "%s", err[0] ? err : ul_status_str(st));
    return ul_cli_exit_code(st);
  }
  return UL_EXIT_OK;
}

/* ---- engines ----------------------------------------------------------------------------------- */

const uleEngine* ul_cli_engine(const char* cmd, const char* spec, char* variant, size_t variant_sz,
                               int* code) {
  char err[1024] = "", buf[ULE_VALUE_MAX];
  const uleEngine* e = NULL;
  if (!variant) {
    variant = buf;
    variant_sz = sizeof buf;
  }
  if (ule_spec_parse(spec, &e, variant, variant_sz, err, sizeof err) != UL_OK) {
    ul_cli_error(cmd, "%s", err);
    *code = UL_EXIT_USAGE;
    return NULL;
  }
  if (!ule_engine_available(e, err, sizeof err)) {
    ul_cli_error(cmd, "engine '%s' is not available: %s", spec, err);
    *code = UL_EXIT_NUMERIC;
    return NULL;
  }
  *code = UL_EXIT_OK;
  return e;
}

/* ---- JSON ---------------------------------------------------------------------------------- */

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

void ul_cli_result_json_help(FILE* f) {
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
}

void ul_cli_result_json(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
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
  fputs("\n}\n", f);
}

/* ---- table -------------------------------------------------------------------------------- */

static const char* shown_unit(const ulMetricDef* m) { return strcmp(m->unit, "1") ? m->unit : ""; }

/* What follows a table line's value: notes for a few rows, the precision of the value. */
static int table_note(const ulMetricDef* m, const ulResult* r, char* note, size_t sz) {
  const ulMetrics* mt = &r->metrics;
  note[0] = '\0';
  if (strcmp(m->name, "distance") == 0) {
    snprintf(note, sz, "(%s)", ul_mode_name(mt->mode));
  } else if (strcmp(m->name, "dissipated") == 0) {
    snprintf(note, sz, "(friction %.6g J, damping %.6g J)", mt->diss_friction, mt->diss_damping);
  } else if (strcmp(m->name, "residual") == 0) {
    snprintf(note, sz, "|W - Ed - dU| / |W|");
    return 3;
  } else if (strcmp(m->name, "steps") == 0) {
    snprintf(note, sz, "(%ld rejected, %ld f-evals)", r->stats.rejected, r->stats.fevals);
  }
  return 6;
}

void ul_cli_result_table(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                         const uleInfo* info) {
  const ulParams* p = &sc->params;
  const ulMetrics* m = &r->metrics;
  fprintf(f, "scene        %s%s%s%s\n", sc->path[0] ? sc->path : "(built-in default)",
          sc->title[0] ? "  \"" : "", sc->title, sc->title[0] ? "\"" : "");
  fprintf(f, "engine       %s (%s, rtol %g, atol %g)\n", e->name, ul_integrator_name(p->integrator),
          p->rtol, p->atol);
  fprintf(f, "body         N = %d, L = %g m, M = %g kg\n", p->nlink, p->length, p->mass);
  if (p->env == UL_ENV_DRY) {
    fprintf(f, "environment  dry: mu_t = %g, mu_n = %g\n", p->mu_t, p->mu_n);
  } else if (p->env == UL_ENV_VISCOUS) {
    fprintf(f, "environment  viscous: c_t = %g, c_n = %g N s/m^2\n", p->c_t, p->c_n);
  } else {
    fprintf(f, "environment  hybrid: mu_t = %g, mu_n = %g; c_t = %g, c_n = %g N s/m^2\n", p->mu_t,
            p->mu_n, p->c_t, p->c_n);
  }
  fprintf(f, "gait         a = %g rad (%g deg), omega = %g rad/s (%g Hz)\n", p->amplitude,
          p->amplitude * 180.0 / UL_PI, p->omega, p->omega / (2.0 * UL_PI));
  fprintf(f, "window       %g .. %g s (%s protocol), %g cycles", m->t0, m->t1,
          ul_protocol_name(p->protocol), m->cycles);
  if (p->protocol == UL_PROTOCOL_PERIODIC) {
    fprintf(f, "; %d cycles run, %s", r->cycles_run, r->settled ? "settled" : "NOT settled");
  }
  fputc('\n', f);
  fputc('\n', f);
  /* the table lines of the metrics table */
  for (int i = 0; i < ul_metric_count(); ++i) {
    const ulMetricDef* md = ul_metric_at(i);
    if (!(md->flags & UL_METRIC_TABLE)) continue;
    char note[160];
    const int prec = table_note(md, r, note, sizeof note);
    if (md->type == UL_METRIC_REAL) {
      fprintf(f, "  %-18s %14.*g", md->name, prec, ul_metric_real(md, p, r));
    } else {
      fprintf(f, "  %-18s %14ld", md->name, ul_metric_long(md, p, r));
    }
    if (note[0]) {
      fprintf(f, " %-5s %s\n", shown_unit(md), note);
    } else if (shown_unit(md)[0]) {
      fprintf(f, " %s\n", shown_unit(md));
    } else {
      fputc('\n', f);
    }
  }
  if (sc->n_expect > 0) {
    fprintf(f, "\nexpected ([expect] of the scene):\n");
    for (int i = 0; i < sc->n_expect; ++i) {
      const ulsEntry* ex = &sc->expect[i];
      const ulMetricDef* md = ul_metric_find(ex->name);
      if (!md || !(md->flags & UL_METRIC_EXPECT)) continue;
      const double got = ul_metric_real(md, p, r);
      if (ex->value != 0) {
        fprintf(f, "  %-18s %14.6g %-8s got %.6g (%+.1f%%)\n", ex->name, ex->value, shown_unit(md),
                got, 100.0 * (got - ex->value) / fabs(ex->value));
      } else {
        fprintf(f, "  %-18s %14.6g %-8s got %.6g\n", ex->name, ex->value, shown_unit(md), got);
      }
    }
  }
  if (info && info->line[0]) fprintf(f, "%-12s %s\n", e->name, info->line);
}

/* ---- trajectory CSV ------------------------------------------------------------------------ */

ulStatus ul_cli_trajectory_csv(FILE* f, const ulParams* p, const ulTrajectory* tr, char* err,
                               size_t err_sz) {
  int n = p->nlink;
  fputs("t,u1,u2,com_x,com_y", f);
  for (int i = 1; i <= n; ++i) fprintf(f, ",theta_%d", i);
  for (int i = 0; i <= n; ++i) fprintf(f, ",x%d,y%d", i, i);
  fputs(",work,diss_friction,diss_damping,energy\n", f);
  double pts[UL_MAX_LINKS + 1][2];
  for (size_t k = 0; k < tr->count; ++k) {
    const ulSample* s = &tr->samples[k];
    ul_body_points(p, s->u, s->theta, pts);
    fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g", s->t, s->u[0], s->u[1], s->com[0], s->com[1]);
    for (int i = 0; i < n; ++i) fprintf(f, ",%.17g", s->theta[i]);
    for (int i = 0; i <= n; ++i) fprintf(f, ",%.17g,%.17g", pts[i][0], pts[i][1]);
    fprintf(f, ",%.17g,%.17g,%.17g,%.17g\n", s->work, s->diss_friction, s->diss_damping, s->energy);
  }
  if (fflush(f) != 0 || ferror(f)) {
    if (err && err_sz) snprintf(err, err_sz, "write error");
    return UL_ERR_IO;
  }
  return UL_OK;
}

/* ---- progress ------------------------------------------------------------------------------ */

void ul_cli_progress_init(ulCliProgress* pr, const char* label, int enabled) {
  memset(pr, 0, sizeof *pr);
  pr->label = label;
  pr->enabled = enabled && isatty(fileno(stderr));
  if (pr->enabled) pr->wall_start = pr->wall_last = ul_cli_wall();
}

void ul_cli_progress(double t, double t_final, void* user) {
  ulCliProgress* pr = (ulCliProgress*)user;
  if (!pr || !pr->enabled) return;
  double now = ul_cli_wall();
  if (now - pr->wall_start < 1.0 || now - pr->wall_last < 0.2) return;
  pr->wall_last = now;
  double pct = t_final > 0 ? 100.0 * t / t_final : 0.0;
  fprintf(stderr, "\r%s: t = %.4g / %.4g s (%3.0f%%)   ", pr->label, t, t_final, pct);
  fflush(stderr);
  pr->shown = 1;
}

void ul_cli_progress_end(ulCliProgress* pr) {
  if (pr && pr->shown) {
    fputs("\r\033[K", stderr);
    fflush(stderr);
    pr->shown = 0;
  }
}
