/* undulab command-line program: helpers shared by the subcommands (see cli_util.h). */
#define _XOPEN_SOURCE 700 /* realpath */
#include "cli_util.h"
#include "ul/compare.h" /* ulc_json_string */
#include "ul/metrics.h"

#include <errno.h>
#include <signal.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "outfile.h"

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

void ul_cli_wrap(FILE* f, const char* indent, const char* list, int width) {
  int col = 0;
  const char* s = list;
  while (*s) {
    const char* c = strstr(s, ", ");
    int len = c ? (int)(c - s) + 1 : (int)strlen(s); /* the item with its comma */
    if (col > 0 && col + 1 + len > width) {
      fputc('\n', f);
      col = 0;
    }
    col += fprintf(f, "%s%.*s", col ? " " : indent, len, s);
    s += len;
    while (*s == ' ') ++s;
  }
  fputc('\n', f);
}

double ul_cli_wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void ul_cli_command_text(int argc, char** argv, char* out, size_t sz) {
  size_t n = (size_t)snprintf(out, sz, "undulab");
  for (int i = 0; i < argc && n < sz; ++i) {
    const char* a = argv[i];
    int plain = a[0] != '\0';
    for (const char* c = a; *c; ++c) {
      plain &= (*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
               strchr("-_./=:,+@%", *c) != NULL;
    }
    if (plain) {
      n += (size_t)snprintf(out + n, sz - n, " %s", a);
    } else {
      n += (size_t)snprintf(out + n, sz - n, " '");
      for (const char* c = a; *c && n < sz; ++c) {
        n += (size_t)snprintf(out + n, sz - n, *c == '\'' ? "'\\''" : "%c", *c);
      }
      if (n < sz) n += (size_t)snprintf(out + n, sz - n, "'");
    }
  }
}

void ul_cli_software_text(char* out, size_t sz) {
  snprintf(out, sz, "undulab %s, revision %s", ul_version(), ul_source_revision());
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
  /* a path or a shipped scene's name, then the overrides: the library's one path */
  ulStatus st = uls_scene_open(a->path, a->sets, a->nsets, 0, out, err, sizeof err);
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

const char* ul_cli_scenes_dir(void) {
  static char dir[ULS_PATH_MAX]; /* found once; the same for the whole process */
  static int done = 0;
  if (!done) {
    uls_scenes_dir(dir, sizeof dir);
    if (!dir[0]) snprintf(dir, sizeof dir, "scenes");
    done = 1;
  }
  return dir;
}

/* ---- the two programs ------------------------------------------------------------------------- */

#ifndef UL_FULL_PROGRAM
#define UL_FULL_PROGRAM "undulab-full"
#endif
#ifndef UL_REL_FRONT_TO_FULL
#define UL_REL_FRONT_TO_FULL "lib", "../lib/undulab"
#endif
#ifndef UL_REL_FULL_TO_FRONT
#define UL_REL_FULL_TO_FRONT "..", "../../bin"
#endif

/* The running program's directory into dir and its file name into base; 0 if unknown. */
static int self_path(char* dir, size_t dir_sz, const char** base) {
  const ssize_t n = readlink("/proc/self/exe", dir, dir_sz - 1);
  if (n <= 0) return 0;
  dir[n] = '\0';
  char* slash = strrchr(dir, '/');
  if (!slash) return 0;
  *slash = '\0';
  *base = slash + 1;
  return 1;
}

/* The first of dir/rel[i]/file that is an executable file, into out: 0; else -1 with the
 * paths tried ("A nor B") in out. */
static int find_program(const char* dir, const char* const* rel, int nrel, const char* file,
                        char* out, size_t sz) {
  char tried[4096] = "", path[PATH_MAX + 256];
  size_t n = 0;
  for (int i = 0; i < nrel; ++i) {
    char canon[PATH_MAX];
    snprintf(path, sizeof path, "%s/%s", dir, rel[i]);
    if (realpath(path, canon)) snprintf(path, sizeof path, "%s", canon); /* a canonical dir */
    snprintf(path + strlen(path), sizeof path - strlen(path), "/%s", file);
    if (access(path, X_OK) == 0) {
      snprintf(out, sz, "%s", path);
      return 0;
    }
    int w = snprintf(tried + n, sizeof tried - n, "%s%s", i ? " nor " : "no ", path);
    if (w > 0 && (size_t)w < sizeof tried - n) n += (size_t)w;
  }
  snprintf(out, sz, "%s", tried);
  return -1;
}

int ul_cli_full_program(char* out, size_t sz) {
  static const char* const kRel[] = {UL_REL_FRONT_TO_FULL};
  char dir[PATH_MAX];
  const char* base = NULL;
  if (!self_path(dir, sizeof dir, &base)) {
    snprintf(out, sz, "the program's own path (/proc/self/exe) is unknown");
    return -1;
  }
  return find_program(dir, kRel, (int)(sizeof kRel / sizeof kRel[0]), UL_FULL_PROGRAM, out, sz);
}

void ul_cli_front_end(char* out, size_t sz) {
  static const char* const kRel[] = {UL_REL_FULL_TO_FRONT};
  char dir[PATH_MAX];
  const char* base = NULL;
  out[0] = '\0';
  if (!self_path(dir, sizeof dir, &base)) return;
  if (strcmp(base, UL_FULL_PROGRAM) == 0 &&
      find_program(dir, kRel, (int)(sizeof kRel / sizeof kRel[0]), "undulab", out, sz) == 0) {
    return;
  }
  snprintf(out, sz, "%s/%s", dir, base); /* the front end itself, or no front end found */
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

/* ---- JSON (the one writer: ulc_run_json, compare/run_output.c) ----------------------- */

void ul_cli_result_json_help(FILE* f) { ulc_run_json_help(f); }

void ul_cli_result_json(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                        const uleInfo* info) {
  ulc_run_json(f, e, sc, r, info);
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

/* Joint values: one number if all joints share it, else "v1, v2, ..." in brackets. */
static void joint_values(FILE* f, const double* v, int nj) {
  int uniform = 1;
  for (int j = 1; j < nj; ++j) uniform = uniform && v[j] == v[0];
  if (uniform || nj < 1) {
    fprintf(f, "%g", nj >= 1 ? v[0] : 0.0);
    return;
  }
  fputc('[', f);
  for (int j = 0; j < nj; ++j) fprintf(f, j ? ", %g" : "%g", v[j]);
  fputc(']', f);
}

void ul_cli_result_table(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                         const uleInfo* info) {
  const ulParams* p = &sc->params;
  const ulMetrics* m = &r->metrics;
  fprintf(f, "scene        %s%s%s%s\n", sc->path[0] ? sc->path : "(built-in default)",
          sc->title[0] ? "  \"" : "", sc->title, sc->title[0] ? "\"" : "");
  if (e->step_key && info && info->dt > 0) {
    /* a fixed-step engine: its step and settings, not the native integrator's */
    fprintf(f, "engine       %s (dt %g s, %s)\n", e->name, info->dt, info->settings);
  } else {
    /* where auto ran the native method at another tolerance than run.rtol, say so */
    char at[64] = "";
    const double mr = ul_method_rtol(p, r->stats.method);
    if (strcmp(e->name, ule_reference_name) == 0 && mr != p->rtol) {
      snprintf(at, sizeof at, "; %s ran at rtol %g", ul_integrator_name(r->stats.method), mr);
    }
    fprintf(f, "engine       %s (%s, rtol %g, atol %g%s)\n", e->name, ul_integrator_name(p->integrator),
            p->rtol, p->atol, at);
  }
  fprintf(f, "body         N = %d, L = %g m, M = %g kg, k = ", p->nlink, p->length, p->mass);
  joint_values(f, p->stiffness, p->nlink - 1);
  fputs(" N m/rad, b = ", f);
  joint_values(f, p->damping, p->nlink - 1);
  fputs(" N m s/rad\n", f);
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

/* ---- trajectory CSV (the one writer: ulc_trajectory_csv) ---------------------------------- */

ulStatus ul_cli_trajectory_csv(FILE* f, const ulParams* p, const ulTrajectory* tr, int stick_slip,
                               char* err, size_t err_sz) {
  return ulc_trajectory_csv(f, p, tr, stick_slip, err, err_sz);
}

/* ---- outputs and interrupts ------------------------------------------------------------------ */

int ul_cli_output_probe(const char* cmd, const char* opt, const char* path) {
  char tmp[UL_OUTFILE_PATH_MAX + 64], err[UL_OUTFILE_PATH_MAX + 200] = "";
  if (!path || !path[0]) {
    ul_cli_error(cmd, "%s needs a file name", opt);
    return -1;
  }
  if (ul_outfile_tmpname(path, tmp, sizeof tmp, err, sizeof err) != 0) {
    ul_cli_error(cmd, "%s %s", opt, err);
    return -1;
  }
  unlink(tmp);
  return 0;
}

int ul_cli_stdout_check(const char* cmd) {
  int e = ul_outfile_stream_error(stdout);
  if (!e) return UL_EXIT_OK;
  ul_cli_error(cmd, "cannot write to stdout: %s", strerror(e));
  return UL_EXIT_NUMERIC;
}

static volatile sig_atomic_t g_signal = 0;
static int g_catch_depth = 0, g_reported = 0;
static struct sigaction g_old_int, g_old_term;

static void on_signal(int sig) { g_signal = sig; }

void ul_cli_signals_catch(void) {
  if (g_catch_depth++ > 0) return;
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

void ul_cli_signals_restore(void) {
  if (g_catch_depth == 0 || --g_catch_depth > 0) return;
  sigaction(SIGINT, &g_old_int, NULL);
  sigaction(SIGTERM, &g_old_term, NULL);
}

int ul_cli_interrupted(void) { return (int)g_signal; }

int ul_cli_interrupt_exit(const char* cmd) {
  int sig = (int)g_signal;
  if (sig == 0) sig = SIGINT;
  if (!g_reported) {
    ul_cli_error(cmd, "interrupted by %s", sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "a signal");
    g_reported = 1;
  }
  return 128 + sig;
}

/* ---- bounded resources --------------------------------------------------------------------- */

double ul_cli_trajectory_samples(const ulParams* p) {
  const double period = p->omega > 0 ? 2.0 * UL_PI / p->omega : 0.0;
  const double dt = p->sample_dt > 0 ? p->sample_dt : period / 64.0;
  const double t = p->protocol == UL_PROTOCOL_WINDOW ? p->t_end : (double)p->max_cycles * period;
  if (!(dt > 0) || !isfinite(t)) return HUGE_VAL;
  return floor(t / dt) + 2.0; /* t = 0 and the end */
}

int ul_cli_trajectory_check(const char* cmd, const ulParams* p) {
  const double n = ul_cli_trajectory_samples(p);
  if (n <= (double)UL_CLI_MAX_SAMPLES) return UL_EXIT_OK;
  const double period = p->omega > 0 ? 2.0 * UL_PI / p->omega : 0.0;
  ul_cli_error(cmd,
               "the trajectory would hold %.4g samples (%.3g GB: one every %g s to %g s); the "
               "limit is %ld samples (%.3g GB): raise run.sample_dt or shorten the run",
               n, n * (double)sizeof(ulSample) / 1e9,
               p->sample_dt > 0 ? p->sample_dt : period / 64.0,
               p->protocol == UL_PROTOCOL_WINDOW ? p->t_end : p->max_cycles * period,
               UL_CLI_MAX_SAMPLES, (double)UL_CLI_MAX_SAMPLES * (double)sizeof(ulSample) / 1e9);
  return UL_EXIT_USAGE;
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
