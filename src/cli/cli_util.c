/* undulab command-line program: helpers shared by the subcommands (see cli_util.h). */
#include "cli_util.h"
#include "ul/compare.h" /* ulc_json_string */

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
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

/* ---- arguments -------------------------------------------------------------------------- */

int ul_cli_option_value(const char* cmd, int argc, char** argv, int* i, const char* name,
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

int ul_cli_scene_option(const char* cmd, ulCliSceneArgs* a, int argc, char** argv, int* i) {
  const char* v = NULL;
  int rc = ul_cli_option_value(cmd, argc, argv, i, "--set", &v);
  if (rc <= 0) return rc;
  if (a->nsets >= UL_CLI_MAX_SETS) {
    ul_cli_error(cmd, "more than %d --set overrides", UL_CLI_MAX_SETS);
    return -1;
  }
  a->sets[a->nsets++] = v;
  return 1;
}

int ul_cli_scene_path(const char* cmd, ulCliSceneArgs* a, const char* arg) {
  if (a->path) {
    ul_cli_error(cmd, "two scene files given ('%s' and '%s'); give one", a->path, arg);
    return -1;
  }
  a->path = arg;
  return 0;
}

int ul_cli_scene_prepare(const char* cmd, const ulCliSceneArgs* a, ulsScene* out) {
  char err[1024];
  err[0] = '\0';
  ulStatus st = uls_scene_load(a->path, out, err, sizeof err);
  for (int i = 0; st == UL_OK && i < a->nsets; ++i) st = uls_scene_set(out, a->sets[i], err, sizeof err);
  if (st == UL_OK) st = uls_scene_finish(out, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(cmd, "%s", err[0] ? err : ul_status_str(st));
    return ul_cli_exit_code(st);
  }
  return UL_EXIT_OK;
}

/* ---- JSON ---------------------------------------------------------------------------------- */

static void json_key(FILE* f, int* first, const char* key) {
  fputs(*first ? "{\n  " : ",\n  ", f);
  *first = 0;
  ulc_json_string(f, key);
  fputs(": ", f);
}

static void json_num(FILE* f, int* first, const char* key, double v) {
  json_key(f, first, key);
  if (isfinite(v)) {
    fprintf(f, "%.17g", v);
  } else {
    fputs("null", f);
  }
}

static void json_long(FILE* f, int* first, const char* key, long v) {
  json_key(f, first, key);
  fprintf(f, "%ld", v);
}

static void json_str(FILE* f, int* first, const char* key, const char* v) {
  json_key(f, first, key);
  if (v) {
    ulc_json_string(f, v);
  } else {
    fputs("null", f);
  }
}

/* One row per key: the --help text. Keep in the order ul_cli_result_json prints. */
typedef struct JsonDoc {
  const char* key;
  const char* unit;
  const char* what;
} JsonDoc;

static const JsonDoc kJsonDoc[] = {
    {"engine", "", "engine that ran (--engine)"},
    {"scene", "", "scene file, null for the built-in default"},
    {"title", "", "[scene] title"},
    {"env", "", "environment: dry, viscous or hybrid"},
    {"links", "", "number of links N"},
    {"protocol", "", "measuring protocol: window or periodic"},
    {"integrator", "", "rodas4 or dopri5"},
    {"rtol", "1", "relative tolerance of the integrator"},
    {"atol", "1", "absolute tolerance (scaled units)"},
    {"t_start", "s", "start of the measuring window"},
    {"t_end", "s", "end of the measuring window"},
    {"duration", "s", "t_end - t_start"},
    {"cycles", "1", "gait cycles in the window"},
    {"distance", "m", "centre-of-mass displacement D along the heading (signed)"},
    {"lateral", "m", "centre-of-mass displacement across the heading"},
    {"speed", "m/s", "D / duration (signed)"},
    {"work", "J", "actuator work W over the window (eq 2.12)"},
    {"dissipated", "J", "Ed = diss_friction + diss_damping (eq 2.11)"},
    {"diss_friction", "J", "dissipated by the environment"},
    {"diss_damping", "J", "dissipated by joint damping"},
    {"delta_u", "J", "change of kinetic + elastic energy (eq 2.15)"},
    {"residual", "1", "|W - Ed - delta_u| / |W| (eq 2.14)"},
    {"cot", "J/(kg m)", "cost of transport Ed / (M D), signed like D"},
    {"cot_min", "J/(kg m)", "COT of the straight body towed at the same speed (eqs 2.19-2.20)"},
    {"efficiency", "1", "cot_min / cot (eq 2.16)"},
    {"power", "W", "Ed / duration (mean dissipated power)"},
    {"energy_per_cycle", "J", "Ed / cycles"},
    {"mode", "", "undulation (D > 0) or reversed (D < 0, polychaete-like)"},
    {"steps", "", "accepted integrator steps"},
    {"rejected", "", "rejected integrator steps"},
    {"fevals", "", "right-hand-side evaluations"},
    {"jacobians", "", "Jacobian evaluations (rodas4)"},
    {"h_min", "s", "smallest accepted step"},
    {"h_max", "s", "largest accepted step"},
    {"cycles_run", "", "periodic protocol: cycles integrated (window: 0)"},
    {"settled", "", "periodic protocol: true if the criterion was met (window: null)"},
    {"expect", "SI", "object: the scene's [expect] values, metric -> value"},
};

void ul_cli_result_json_help(FILE* f) {
  for (size_t i = 0; i < sizeof kJsonDoc / sizeof kJsonDoc[0]; ++i) {
    char unit[24] = "";
    if (kJsonDoc[i].unit[0]) snprintf(unit, sizeof unit, "[%s]", kJsonDoc[i].unit);
    fprintf(f, "  %-17s %-10s %s\n", kJsonDoc[i].key, unit, kJsonDoc[i].what);
  }
}

void ul_cli_result_json(FILE* f, const char* engine, const ulsScene* sc, const ulResult* r) {
  const ulParams* p = &sc->params;
  const ulMetrics* m = &r->metrics;
  int first = 1;
  json_str(f, &first, "engine", engine);
  json_str(f, &first, "scene", sc->path[0] ? sc->path : NULL);
  json_str(f, &first, "title", sc->title);
  json_str(f, &first, "env", ul_env_name(p->env));
  json_long(f, &first, "links", p->nlink);
  json_str(f, &first, "protocol", ul_protocol_name(p->protocol));
  json_str(f, &first, "integrator", ul_integrator_name(p->integrator));
  json_num(f, &first, "rtol", p->rtol);
  json_num(f, &first, "atol", p->atol);
  json_num(f, &first, "t_start", m->t0);
  json_num(f, &first, "t_end", m->t1);
  json_num(f, &first, "duration", m->duration);
  json_num(f, &first, "cycles", m->cycles);
  json_num(f, &first, "distance", m->distance);
  json_num(f, &first, "lateral", m->lateral);
  json_num(f, &first, "speed", m->speed);
  json_num(f, &first, "work", m->work);
  json_num(f, &first, "dissipated", m->dissipated);
  json_num(f, &first, "diss_friction", m->diss_friction);
  json_num(f, &first, "diss_damping", m->diss_damping);
  json_num(f, &first, "delta_u", m->delta_u);
  json_num(f, &first, "residual", m->residual);
  json_num(f, &first, "cot", m->cot);
  json_num(f, &first, "cot_min", m->cot_min);
  json_num(f, &first, "efficiency", m->efficiency);
  json_num(f, &first, "power", m->power);
  json_num(f, &first, "energy_per_cycle", m->energy_per_cycle);
  json_str(f, &first, "mode", ul_mode_name(m->mode));
  json_long(f, &first, "steps", r->stats.steps);
  json_long(f, &first, "rejected", r->stats.rejected);
  json_long(f, &first, "fevals", r->stats.fevals);
  json_long(f, &first, "jacobians", r->stats.jacobians);
  json_num(f, &first, "h_min", r->stats.h_min);
  json_num(f, &first, "h_max", r->stats.h_max);
  json_long(f, &first, "cycles_run", r->cycles_run);
  json_key(f, &first, "settled");
  if (p->protocol == UL_PROTOCOL_PERIODIC) {
    fputs(r->settled ? "true" : "false", f);
  } else {
    fputs("null", f);
  }
  json_key(f, &first, "expect");
  if (sc->n_expect == 0) {
    fputs("{}", f);
  } else {
    int efirst = 1;
    for (int i = 0; i < sc->n_expect; ++i) {
      fputs(efirst ? "{" : ", ", f);
      efirst = 0;
      ulc_json_string(f, sc->expect[i].name);
      fprintf(f, ": %.17g", sc->expect[i].value);
    }
    fputs("}", f);
  }
  fputs("\n}\n", f);
}

/* ---- table -------------------------------------------------------------------------------- */

/* Value of an [expect] metric in a result; 0 if the name is not one. */
static int metric_value(const ulMetrics* m, const char* name, double* out) {
  static const struct {
    const char* name;
    size_t off;
  } kMap[] = {
      {"speed", offsetof(ulMetrics, speed)},       {"distance", offsetof(ulMetrics, distance)},
      {"duration", offsetof(ulMetrics, duration)}, {"cot", offsetof(ulMetrics, cot)},
      {"cot_min", offsetof(ulMetrics, cot_min)},   {"power", offsetof(ulMetrics, power)},
      {"energy_per_cycle", offsetof(ulMetrics, energy_per_cycle)},
      {"efficiency", offsetof(ulMetrics, efficiency)},
      {"dissipated", offsetof(ulMetrics, dissipated)},
      {"work", offsetof(ulMetrics, work)},         {"delta_u", offsetof(ulMetrics, delta_u)},
      {"residual", offsetof(ulMetrics, residual)},
  };
  for (size_t i = 0; i < sizeof kMap / sizeof kMap[0]; ++i) {
    if (strcmp(kMap[i].name, name) == 0) {
      memcpy(out, (const char*)m + kMap[i].off, sizeof *out);
      return 1;
    }
  }
  return 0;
}

static const char* metric_unit(const char* name) {
  for (size_t i = 0; i < sizeof kJsonDoc / sizeof kJsonDoc[0]; ++i) {
    if (strcmp(kJsonDoc[i].key, name) == 0) return strcmp(kJsonDoc[i].unit, "1") ? kJsonDoc[i].unit : "";
  }
  return "";
}

void ul_cli_result_table(FILE* f, const char* engine, const ulsScene* sc, const ulResult* r) {
  const ulParams* p = &sc->params;
  const ulMetrics* m = &r->metrics;
  fprintf(f, "scene        %s%s%s%s\n", sc->path[0] ? sc->path : "(built-in default)",
          sc->title[0] ? "  \"" : "", sc->title, sc->title[0] ? "\"" : "");
  fprintf(f, "engine       %s (%s, rtol %g, atol %g)\n", engine, ul_integrator_name(p->integrator),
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
  fprintf(f, "  %-18s %14.6g m     (%s)\n", "distance", m->distance, ul_mode_name(m->mode));
  fprintf(f, "  %-18s %14.6g m\n", "lateral", m->lateral);
  fprintf(f, "  %-18s %14.6g m/s\n", "speed", m->speed);
  fprintf(f, "  %-18s %14.6g J\n", "work", m->work);
  fprintf(f, "  %-18s %14.6g J     (friction %.6g J, damping %.6g J)\n", "dissipated",
          m->dissipated, m->diss_friction, m->diss_damping);
  fprintf(f, "  %-18s %14.6g J\n", "delta_u", m->delta_u);
  fprintf(f, "  %-18s %14.3g       |W - Ed - dU| / |W|\n", "residual", m->residual);
  fprintf(f, "  %-18s %14.6g J/(kg m)\n", "cot", m->cot);
  fprintf(f, "  %-18s %14.6g J/(kg m)\n", "cot_min", m->cot_min);
  fprintf(f, "  %-18s %14.6g\n", "efficiency", m->efficiency);
  fprintf(f, "  %-18s %14.6g W\n", "power", m->power);
  fprintf(f, "  %-18s %14.6g J\n", "energy_per_cycle", m->energy_per_cycle);
  fprintf(f, "  %-18s %14ld       (%ld rejected, %ld f-evals)\n", "steps", r->stats.steps,
          r->stats.rejected, r->stats.fevals);
  if (sc->n_expect > 0) {
    fprintf(f, "\nexpected ([expect] of the scene):\n");
    for (int i = 0; i < sc->n_expect; ++i) {
      const ulsEntry* e = &sc->expect[i];
      double got = 0;
      if (!metric_value(m, e->name, &got)) continue;
      const char* unit = metric_unit(e->name);
      if (e->value != 0) {
        fprintf(f, "  %-18s %14.6g %-8s got %.6g (%+.1f%%)\n", e->name, e->value, unit, got,
                100.0 * (got - e->value) / fabs(e->value));
      } else {
        fprintf(f, "  %-18s %14.6g %-8s got %.6g\n", e->name, e->value, unit, got);
      }
    }
  }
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

static double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void ul_cli_progress_init(ulCliProgress* pr, const char* label, int enabled) {
  memset(pr, 0, sizeof *pr);
  pr->label = label;
  pr->enabled = enabled && isatty(fileno(stderr));
  if (pr->enabled) pr->wall_start = pr->wall_last = wall_now();
}

void ul_cli_progress(double t, double t_final, void* user) {
  ulCliProgress* pr = (ulCliProgress*)user;
  if (!pr || !pr->enabled) return;
  double now = wall_now();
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
