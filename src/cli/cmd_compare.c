/* undulab compare: runs several engines on the same scene(s) and reports, per metric,
 * every engine's value, the discrepancy against the reference engine (the first one),
 * the tolerance and pass/fail (compare/, ul/compare.h); optionally a dt study of the
 * fixed-step engines.
 *
 * Exit codes: 0 all tolerances hold, 1 at least one is exceeded, 2 bad usage or input
 * (nothing runs), 3 an engine failed (or is unavailable). The last line on stdout is
 * "N passed, N failed" (on stderr instead when stdout carries JSON or CSV).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "outfile.h"
#include "cli_util.h"
#include "ul/compare.h"
#include "ul/core.h"
#include "ul/scene.h"

#define CMD "compare"
#define MAX_SCENES 64
#define MAX_TOLS 64

static void usage(FILE* f) {
  char names[512], fixed[256] = "", example[160] = "";
  ule_engine_names(1, names, sizeof names);
  for (int i = 0; i < ule_engine_count() && !example[0]; ++i) {
    const uleEngine* e = ule_engine_at(i);
    for (int k = 0; e->variant_key && k < e->n_keys; ++k) {
      const uleKey* key = &e->keys[k];
      if (strcmp(key->name, e->variant_key) == 0 && key->choices && key->choices[0] && key->choices[1]) {
        snprintf(example, sizeof example, "%s:%s = %s.%s = %s", e->name, key->choices[1], e->name,
                 key->name, key->choices[1]);
      }
    }
  }
  for (int i = 0, n = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    if (!e->step_key) continue;
    n += snprintf(fixed + n, sizeof fixed - (size_t)n, "%s%s.%s", n ? ", " : "", e->name,
                  e->step_key);
    if (n >= (int)sizeof fixed) break;
  }
  fprintf(f,
          "usage: undulab compare [SCENE...] [--engines LIST] [--set section.key=value]...\n"
          "                       [--tolerance metric=rel]... [--format table|json|csv|markdown]\n"
          "                       [--report FILE] [--dt-study] [--dt-levels N] [--quiet]\n"
          "\n"
          "Runs every engine of LIST on the same parsed scene (each SCENE in turn; without\n"
          "one, the built-in default), sampled at the same times, and prints per metric each\n"
          "engine's value, the absolute and relative discrepancy against the first engine\n"
          "(the reference), the tolerance (from the scene's [tolerance] section or\n"
          "--tolerance), pass/fail, and the scene's [expect] value.\n"
          "\n"
          "metrics:\n"
          "  speed, distance, cot, power, energy_per_cycle, efficiency, work, dissipated\n"
          "      relative discrepancy |v - v_ref| / |v_ref|\n"
          "  head_rms   RMS distance over the window between the engines' head points P_N\n"
          "             (the end of the driven link N, which leads the motion), / body length\n"
          "  path_rms   the same for the centres of mass\n"
          "  amplitude_J, phase_lag_J   joint J's angle theta_J - theta_{J+1}, first harmonic\n"
          "             fitted over the window: amplitude (rad; relative discrepancy) and lag\n"
          "             behind the drive a sin(omega t) (rad; discrepancy as a fraction of a\n"
          "             cycle, |d lag| / 2 pi). [tolerance] amplitude / phase_lag cover all joints.\n"
          "\n"
          "options:\n"
          "  --engines LIST          comma-separated, reference first (default %s,%s):\n"
          "                          %s\n"
          "                          NAME uses the scene's [NAME] section; NAME:VALUE sets\n"
          "                          the engine's variant key\n"
          "                          (%s)\n"
          "  --native-law L          the reference's friction law on dry ground: paired (default:\n"
          "                          the law an engine pairs with - tanh, same width, for applied\n"
          "                          friction, the exact coulomb law for contact; one report per\n"
          "                          law when the engines differ; a scene that sets\n"
          "                          environment.friction_law keeps it), scene, coulomb, tanh\n"
          "  --set section.key=value override one scene key in every scene (repeatable)\n"
          "  --tolerance metric=rel  set or override a relative tolerance (repeatable); it\n"
          "                          applies to every non-reference engine\n"
          "  --format FMT            table (default), markdown, csv, json (json: everything,\n"
          "                          including the scene as run and the software versions)\n"
          "  --report FILE           write the report in FMT to FILE; stdout gets the table\n"
          "  --dt-study              also run each fixed-step engine at dt/2, dt/4 (dt = its\n"
          "                          step key, %s, or its default) and classify each metric's\n"
          "                          discrepancy: numerical (shrinks with dt; observed order,\n"
          "                          Richardson-extrapolated value) or model (levels off)\n"
          "  --dt-levels N           number of steps in the dt study, 3..%d (default 3)\n"
          "  --min-checks N          the gate needs at least N checks (default 1; fewer: exit\n"
          "                          1). A compare that checks nothing is never a pass: it\n"
          "                          exits 2 with nothing on stdout\n"
          "  --no-gates              a report without gates: no tolerance needed, exit 0\n"
          "                          whatever the checks (engine failures still exit 3)\n"
          "  --quiet                 no progress lines on stderr (shown only on a terminal)\n"
          "  --test-scale-mu-n X     TESTS ONLY: every engine but the reference uses mu_n * X\n"
          "                          (shows that a tolerance gate can fail)\n"
          "  -h, --help              this text\n"
          "\n",
          ule_engine_at(0)->name, ule_engine_count() > 1 ? ule_engine_at(1)->name : "", names,
          example[0] ? example : "none", fixed, ULC_MAX_DT);
  fprintf(f,
          "Every format starts with a header naming the version, the revision of the\n"
          "build and (but json) the command line.\n"
          "json: {\"undulab\": version, \"revision\": source revision, \"reports\": [one\n"
          "  object per scene: scene, title,\n"
          "  scene_as_run (the INI text of the scene as run), env, links, protocol, sample_dt,\n"
          "  window, reference, engines (name, version, precision, settings, dt,\n"
          "  tracking_error, steps, rejected, metrics), rows (name, kind, unit,\n"
          "  tolerance_key, tolerance, tolerance_source, tolerance_line, expect, value,\n"
          "  abs_diff, rel_diff, check), dt_study (engine, dt, steps, rows: value, rel_diff,\n"
          "  order, extrapolated, rel_extrapolated, verdict), passed, failed],\n"
          "  \"passed\": N, \"failed\": N}\n"
          "csv: one row per metric and engine (section compare) and per dt (section dt_study).\n"
          "The summary line \"N passed, N failed\" comes last on stdout (on stderr when stdout\n"
          "carries json or csv).\n"
          "\n"
          "exit codes:\n"
          "  0  every tolerance holds (at least --min-checks of them), or --no-gates\n"
          "  1  at least one tolerance is exceeded (flagged FAIL), or fewer checks than\n"
          "     --min-checks\n"
          "  2  bad usage or bad input (also a --report that cannot be created, a\n"
          "     trajectory over the sample limit), or nothing checked (without --no-gates);\n"
          "     nothing on stdout\n"
          "  3  an engine failed or is not available, or a write failed (full disk, closed\n"
          "     stdout: no report file is left)\n");
}

/* Splits LIST at commas into slots. Returns the number of engines, or -1 (message printed). */
static int parse_engines(const char* list, double scale, ulcEngineSlot* slots) {
  int n = 0;
  const char* s = list;
  while (1) {
    const char* c = strchr(s, ',');
    size_t len = c ? (size_t)(c - s) : strlen(s);
    char name[ULC_NAME_MAX];
    if (len == 0 || len >= sizeof name) {
      ul_cli_error(CMD, "--engines '%s': empty or too long engine name", list);
      return -1;
    }
    memcpy(name, s, len);
    name[len] = '\0';
    if (n >= ULC_MAX_ENGINES) {
      ul_cli_error(CMD, "--engines '%s': at most %d engines", list, ULC_MAX_ENGINES);
      return -1;
    }
    char err[1024] = "";
    if (ulc_engine_make(name, scale, &slots[n], err, sizeof err) != UL_OK) {
      ul_cli_error(CMD, "%s", err);
      return -1;
    }
    for (int i = 0; i < n; ++i) {
      if (strcmp(slots[i].name, name) == 0) {
        ul_cli_error(CMD, "--engines '%s': engine '%s' given twice", list, name);
        return -1;
      }
    }
    ++n;
    if (!c) break;
    s = c + 1;
  }
  return n;
}

typedef struct Paths {
  const char* paths[MAX_SCENES];
  int n;
} Paths;

static int take_path(const char* cmd, const char* arg, void* user) {
  Paths* p = user;
  if (p->n >= MAX_SCENES) {
    ul_cli_error(cmd, "more than %d scenes", MAX_SCENES);
    return -1;
  }
  p->paths[p->n++] = arg;
  return 0;
}

typedef struct Tols {
  ulcTolerance tols[MAX_TOLS];
  int n;
} Tols;

static int take_tolerance(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  Tols* t = target;
  if (t->n >= MAX_TOLS) {
    ul_cli_error(cmd, "more than %d --tolerance options", MAX_TOLS);
    return -1;
  }
  char err[1024] = "";
  if (ulc_tolerance_parse(v, &t->tols[t->n], err, sizeof err) != UL_OK) {
    ul_cli_error(cmd, "--tolerance %s", err);
    return -1;
  }
  t->n++;
  return 0;
}

static int take_levels(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  long lv = 0;
  if (ul_cli_parse_long(v, 3, ULC_MAX_DT, &lv) != 0) {
    ul_cli_error(cmd, "--dt-levels '%s': must be an integer 3..%d", v, ULC_MAX_DT);
    return -1;
  }
  *(int*)target = (int)lv;
  return 0;
}

static int take_min_checks(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  long n = 0;
  if (ul_cli_parse_long(v, 1, 1000000, &n) != 0) {
    ul_cli_error(cmd, "--min-checks '%s': must be an integer >= 1", v);
    return -1;
  }
  *(int*)target = (int)n;
  return 0;
}

static int take_scale(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  double x = 0;
  if (ul_cli_parse_double(v, &x) != 0 || !(x > 0.0)) {
    ul_cli_error(cmd, "--test-scale-mu-n '%s': must be a number > 0", v);
    return -1;
  }
  *(double*)target = x;
  return 0;
}

static int take_native_law(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  if (ulc_native_law_parse(v, (ulcNativeLaw*)target) != UL_OK) {
    ul_cli_error(cmd, "--native-law must be paired, scene, coulomb or tanh (got '%s')", v);
    return -1;
  }
  return 0;
}

int ul_cmd_compare(int argc, char** argv) {
  Paths ps;
  ps.n = 0;
  ulCliSceneArgs sa;
  memset(&sa, 0, sizeof sa);
  Tols tl;
  tl.n = 0;
  char default_engines[2 * ULE_NAME_MAX + 2];
  snprintf(default_engines, sizeof default_engines, "%s%s%s", ule_engine_at(0)->name,
           ule_engine_count() > 1 ? "," : "", ule_engine_count() > 1 ? ule_engine_at(1)->name : "");
  const char* engines_arg = default_engines;
  const char* format_arg = "table";
  const char* report_path = NULL;
  int dt_study = 0, dt_levels = 3, quiet = 0, no_gates = 0, min_checks = 1;
  double scale = 1.0;
  ulcNativeLaw native_law = ULC_NATIVE_PAIRED;
  const ulCliOpt opts[] = {
      {"--dt-study", UL_OPT_FLAG, &dt_study, NULL},
      {"--no-gates", UL_OPT_FLAG, &no_gates, NULL},
      {"--min-checks", UL_OPT_CALL, &min_checks, take_min_checks},
      {"--quiet", UL_OPT_FLAG, &quiet, NULL},
      {"--set", UL_OPT_SET, &sa, NULL},
      {"--engines", UL_OPT_TEXT, &engines_arg, NULL},
      {"--format", UL_OPT_TEXT, &format_arg, NULL},
      {"--report", UL_OPT_TEXT, &report_path, NULL},
      {"--tolerance", UL_OPT_CALL, &tl, take_tolerance},
      {"--dt-levels", UL_OPT_CALL, &dt_levels, take_levels},
      {"--test-scale-mu-n", UL_OPT_CALL, &scale, take_scale},
      {"--native-law", UL_OPT_CALL, &native_law, take_native_law},
  };
  int rc = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), take_path, &ps);
  if (rc == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (rc != UL_EXIT_OK) return rc;
  const char* const* paths = ps.paths;
  const int n_paths = ps.n;
  const ulcTolerance* tols = tl.tols;
  const int n_tols = tl.n;

  /* engines and format */
  ulcEngineSlot slots[ULC_MAX_ENGINES];
  const int n_eng = parse_engines(engines_arg, scale, slots);
  if (n_eng < 0) return UL_EXIT_USAGE;
  ulcFormat fmt;
  if (ulc_format_parse(format_arg, &fmt) != UL_OK) {
    ul_cli_error(CMD, "unknown format '%s' (table, markdown, csv, json)", format_arg);
    return UL_EXIT_USAGE;
  }

  /* every scene is loaded and checked before anything runs */
  const int n_scenes = n_paths > 0 ? n_paths : 1;
  ulsScene* scenes = calloc((size_t)n_scenes, sizeof *scenes);
  /* at most two reports per scene (engines paired with the two friction laws) */
  const int n_reports = 2 * n_scenes;
  ulcReport** reports = calloc((size_t)n_reports, sizeof *reports);
  FILE* rf = NULL;
  ulOutFile rout; /* the report: a temporary file renamed when complete (outfile.h) */
  memset(&rout, 0, sizeof rout);
  char oerr[UL_OUTFILE_PATH_MAX + 200] = "";
  int code = UL_EXIT_OK;
  if (!scenes || !reports) {
    ul_cli_error(CMD, "out of memory");
    code = UL_EXIT_NUMERIC;
    goto done;
  }
  for (int s = 0; s < n_scenes; ++s) {
    sa.path = n_paths > 0 ? paths[s] : NULL;
    code = ul_cli_scene_prepare(CMD, &sa, &scenes[s]);
    if (code != UL_EXIT_OK) goto done;
    code = ul_cli_trajectory_check(CMD, &scenes[s].params);
    if (code != UL_EXIT_OK) goto done;
  }
  /* every engine resolved (its module opened; the static front end hands over to the
     full program here) before any file is created */
  for (int i = 0; i < n_eng; ++i) {
    char why[512] = "";
    if (!ule_engine_available(slots[i].e, why, sizeof why)) {
      ul_cli_error(CMD, "engine '%s' is not available: %s", slots[i].name, why);
      code = UL_EXIT_NUMERIC;
      goto done;
    }
  }
  if (report_path) {
    rf = ul_outfile_open(&rout, report_path, "w", oerr, sizeof oerr) == 0 ? rout.f : NULL;
    if (!rf) {
      ul_cli_error(CMD, "cannot write report '%s': %s", report_path, strerror(errno));
      code = UL_EXIT_USAGE;
      goto done;
    }
  }

  /* run */
  const ulcEngine* engines[ULC_MAX_ENGINES];
  for (int i = 0; i < n_eng; ++i) engines[i] = &slots[i].engine;
  ulcOptions opt = ulc_options_default();
  opt.tolerances = tols;
  opt.n_tolerances = n_tols;
  opt.dt_levels = dt_study ? dt_levels : 0;
  opt.native_law = native_law;
  const int progress = !quiet && isatty(fileno(stderr));
  int passed = 0, failed = 0, engine_failed = 0, bad_input = 0;
  for (int s = 0; s < n_scenes; ++s) {
    const char* name = scenes[s].path[0] ? scenes[s].path : "default scene";
    if (progress) fprintf(stderr, "undulab compare: [%d/%d] %s ...\n", s + 1, n_scenes, name);
    int group[ULC_MAX_ENGINES];
    const int ng = ulc_pair_groups(&scenes[s], native_law, engines, n_eng, group);
    for (int g = 0; g < ng; ++g) {
      const ulcEngine* sub[ULC_MAX_ENGINES];
      int m = 0;
      for (int i = 0; i < n_eng; ++i) {
        if (i == 0 || group[i] == g) sub[m++] = engines[i];
      }
      char err[1024] = "";
      ulStatus st = UL_OK;
      ulcReport* rep = ulc_compare(&scenes[s], sub, m, &opt, &st, err, sizeof err);
      reports[2 * s + g] = rep;
      if (!rep) {
        ul_cli_error(CMD, "%s: %s", name, err[0] ? err : ul_status_str(st));
        if (ul_cli_exit_code(st) == UL_EXIT_USAGE) {
          bad_input = 1;
        } else {
          engine_failed = 1;
        }
        continue;
      }
      passed += rep->n_passed;
      failed += rep->n_failed;
    }
  }

  /* a gate that checks nothing is not a pass (issue 17): bad input, or no tolerance at
     all, exits 2 with nothing on stdout, unless a report without gates was asked for */
  const int checks = passed + failed;
  if (bad_input || (!engine_failed && checks == 0 && !no_gates)) {
    if (!bad_input) {
      ul_cli_error(CMD, "nothing was checked (0 checks: no [tolerance] in the scene%s and no "
                   "--tolerance, or a single engine); that is not a pass. Give tolerances, or "
                   "--no-gates for a report without gates", n_scenes > 1 ? "s" : "");
    }
    rf = NULL; /* the report's temporary file is removed at done: (outfile.h) */
    code = UL_EXIT_USAGE;
    goto done;
  }

  /* write: the chosen format to the report file or stdout; the table to stdout with a file */
  FILE* main_out = rf ? rf : stdout;
  /* the errno of the first failed write into the report, for its message */
  int io_error = 0, e = 0;
#define REPORT_WRITE(call)                            \
  do {                                                \
    errno = 0;                                        \
    if ((call) != UL_OK && !io_error) {               \
      io_error = 1;                                   \
      e = rf && ferror(rf) ? errno : 0;               \
    }                                                 \
  } while (0)
  char command[4096];
  ul_cli_command_text(argc, argv, command, sizeof command);
  REPORT_WRITE(ulc_write_begin_command(main_out, fmt, command));
  for (int s = 0, k = 0; s < n_reports; ++s) {
    if (!reports[s]) continue;
    REPORT_WRITE(ulc_write_report(main_out, fmt, reports[s], k++));
  }
  REPORT_WRITE(ulc_write_end(main_out, fmt, passed, failed));
#undef REPORT_WRITE
  int table_error = 0; /* the table on stdout next to a report file */
  if (rf) {
    for (int s = 0, k = 0; s < n_reports; ++s) {
      if (reports[s]) table_error |= ulc_write_report(stdout, ULC_FORMAT_TABLE, reports[s], k++) != UL_OK;
    }
    if (io_error && e == 0 && ferror(rf)) e = ul_outfile_stream_error(rf);
    if (io_error && e != 0) {
      ul_cli_error(CMD, "cannot write the report: %s: write error: %s", report_path, strerror(e));
      io_error = 2;
    }
    rf = NULL;
    if (io_error) {
      ul_outfile_abort(&rout); /* all or nothing */
    } else if (ul_outfile_commit(&rout, oerr, sizeof oerr) != 0) {
      ul_cli_error(CMD, "cannot write the report: %s", oerr);
      io_error = 2;
    }
  }
  const int machine = !report_path && (fmt == ULC_FORMAT_JSON || fmt == ULC_FORMAT_CSV);
  fprintf(machine ? stderr : stdout, "%d passed, %d failed\n", passed, failed);
  if (ul_cli_stdout_check(CMD) != UL_EXIT_OK) {
    io_error = 2;
  } else if (table_error) {
    ul_cli_error(CMD, "cannot write the table to stdout");
    io_error = 2;
  }
  if (io_error) {
    if (io_error == 1) {
      ul_cli_error(CMD, "cannot write the report%s%s", report_path ? " to " : "",
                   report_path ? report_path : "");
    }
    code = UL_EXIT_NUMERIC;
  } else if (bad_input) {
    code = UL_EXIT_USAGE;
  } else if (engine_failed) {
    code = UL_EXIT_NUMERIC;
  } else if (no_gates) {
    code = UL_EXIT_OK; /* a report, not a gate */
  } else if (checks < min_checks) {
    ul_cli_error(CMD, "only %d checks, fewer than --min-checks %d: the gate is not complete",
                 checks, min_checks);
    code = UL_EXIT_TOLERANCE;
  } else {
    code = failed > 0 ? UL_EXIT_TOLERANCE : UL_EXIT_OK;
  }

done:
  ul_outfile_abort(&rout); /* no report after a failure */
  if (reports) {
    for (int s = 0; s < n_reports; ++s) ulc_report_free(reports[s]);
  }
  free(reports);
  free(scenes);
  return code;
}
