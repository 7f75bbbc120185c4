/* undulab run: runs one scene with one engine of the registry and prints the metrics
 * (table or JSON), optionally writing the sampled trajectory as CSV.
 *
 * Exit codes: 0 ok, 2 bad usage or input (nothing runs), 3 numeric failure of the
 * run or an engine that is not available (message on stderr, nothing on stdout).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_util.h"
#include "ul/engine.h"
#include "outfile.h"
#include "ul/scene.h"

#define CMD "run"

static void usage(FILE* f) {
  char shipped[1024];
  if (uls_scene_names(shipped, sizeof shipped) == 0) snprintf(shipped, sizeof shipped, "(none found)");
  fprintf(f,
          "usage: undulab run [SCENE | --from RESULT.json] [--set section.key=value]...\n"
          "                   [--json] [--trajectory FILE.csv] [--engine NAME] [--quiet]\n"
          "\n"
          "Runs one scene (an INI file, see scenes/README.md; without SCENE the built-in\n"
          "default: the paper's base case of figures 4/6/8 in the dry environment) and\n"
          "prints speed, cost of transport, power and the energy balance.\n"
          "SCENE is a file, or the name of a shipped scene in\n"
          "%s:\n", UL_SCENES_DIR);
  ul_cli_wrap(f, "  ", shipped, 80);
  fprintf(f,
          "\n"
          "options:\n"
          "  --set section.key=value  override one scene key, checked like a line of the\n"
          "                           file (repeatable; e.g. --set body.length=0.3,\n"
          "                           --set gait.frequency=2, --set body.stiffness=1,2)\n"
          "  --from RESULT.json       rerun a saved result: the scene, the --set keys and\n"
          "                           the engine recorded in its \"inputs\" (the scene file\n"
          "                           is not read again); the same program prints the same\n"
          "                           bytes. --set and --engine still apply on top\n"
          "  --json                   print one JSON object instead of the table\n"
          "  --trajectory FILE.csv    write the sampled trajectory (every run.sample_dt):\n"
          "                           t, u1, u2, com_x, com_y, theta_1..theta_N, x0, y0 ..\n"
          "                           xN, yN (joint points), work, diss_friction,\n"
          "                           diss_damping, energy (SI units); dry and hybrid\n"
          "                           runs of the native engine add stick_t_i, stick_n_i\n"
          "                           per link (1: that component sticks)\n"
          "  --engine NAME            engine to run:");
  for (int i = 0; i < ule_engine_count(); ++i) fprintf(f, "%s %s", i ? "," : "", ule_engine_at(i)->name);
  fprintf(f,
          "\n"
          "  --quiet                  no progress line on stderr (shown only on a terminal,\n"
          "                           for runs longer than about a second)\n"
          "  -h, --help               this text\n"
          "  --                       end of options (a scene path starting with '-' follows)\n"
          "\n"
          "engines:\n");
  for (int i = 0; i < ule_engine_count(); ++i) {
    fprintf(f, "  %-24s %s\n", ule_engine_at(i)->name, ule_engine_at(i)->summary);
  }
  fprintf(f,
          "\n"
          "JSON keys (SI units; numbers printed with %%.17g, same input -> same bytes):\n");
  ul_cli_result_json_help(f);
  fprintf(f,
          "\n"
          "exit codes:\n"
          "  0  ok\n"
          "  2  bad usage or bad input (unknown option, unreadable scene, bad key or value,\n"
          "     a --trajectory that cannot be created or would hold more than %ld samples);\n"
          "     nothing runs\n"
          "  3  numeric failure of the run (non-finite state, runaway energy, step-size\n"
          "     underflow, step budget run.max_steps exceeded), or the engine is not\n"
          "     available (not built, or its module missing); nothing on stdout; or an\n"
          "     output that could not be written (full disk, closed stdout): no trajectory\n"
          "     file is left\n", UL_CLI_MAX_SAMPLES);
}

int ul_cmd_run(int argc, char** argv) {
  ulCliSceneArgs sa;
  memset(&sa, 0, sizeof sa);
  const char* traj_path = NULL;
  const char* engine_name = NULL;
  const char* from = NULL;
  int json = 0, quiet = 0;
  const ulCliOpt opts[] = {
      {"--from", UL_OPT_TEXT, &from, NULL},
      {"--json", UL_OPT_FLAG, &json, NULL},
      {"--quiet", UL_OPT_FLAG, &quiet, NULL},
      {"--set", UL_OPT_SET, &sa, NULL},
      {"--trajectory", UL_OPT_TEXT, &traj_path, NULL},
      {"--engine", UL_OPT_TEXT, &engine_name, NULL},
  };
  int code = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]),
                          ul_cli_scene_path, &sa);
  if (code == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (code != UL_EXIT_OK) return code;
  if (from && sa.path) {
    ul_cli_error(CMD, "give a SCENE or --from RESULT.json, not both");
    return UL_EXIT_USAGE;
  }

  /* --from: the saved scene and engine (the engine unless --engine says otherwise) */
  ulsScene sc;
  char saved_engine[64] = "", note[2048] = "";
  if (from) {
    code = ul_cli_scene_from_json(CMD, from, &sc, saved_engine, sizeof saved_engine, note, sizeof note);
    if (code != UL_EXIT_OK) return code;
    if (!engine_name && saved_engine[0]) engine_name = saved_engine;
  }
  if (!engine_name) engine_name = ule_engine_at(0)->name;

  /* the engine must exist (usage) before the scene is read, and be available (its
     module loads) before anything runs */
  char variant[ULE_VALUE_MAX] = "";
  const uleEngine* probe = NULL;
  char err[1024] = "";
  if (ule_spec_parse(engine_name, &probe, variant, sizeof variant, err, sizeof err) != UL_OK ||
      variant[0]) {
    char names[512];
    ule_engine_names(0, names, sizeof names);
    ul_cli_error(CMD, "unknown engine '%s' (available: %s)", engine_name, names);
    return UL_EXIT_USAGE;
  }
  if (from) {
    char msg[1024] = "";
    ulStatus fst = UL_OK;
    for (int i = 0; i < sa.nsets && fst == UL_OK; ++i) fst = uls_scene_override(&sc, sa.sets[i], msg, sizeof msg);
    if (fst == UL_OK) fst = uls_scene_finish(&sc, msg, sizeof msg);
    if (fst != UL_OK) {
      ul_cli_error(CMD, "%s", msg[0] ? msg : ul_status_str(fst));
      return ul_cli_exit_code(fst);
    }
  } else {
    code = ul_cli_scene_prepare(CMD, &sa, &sc);
    if (code != UL_EXIT_OK) return code;
  }
  /* the decision point: the engine resolved (its module opened, or the static front end
     hands over to the full program) before anything is written */
  const uleEngine* engine = ul_cli_engine(CMD, engine_name, NULL, 0, &code);
  if (!engine) return code;
  fputs(note, stderr);

  /* open the trajectory file (a temporary file next to it, renamed when complete:
     outfile.h) before running, so a bad path fails fast */
  ulOutFile tout;
  memset(&tout, 0, sizeof tout);
  FILE* tf = NULL;
  if (traj_path) {
    if (ul_outfile_open(&tout, traj_path, "w", err, sizeof err) != 0) {
      ul_cli_error(CMD, "cannot write trajectory '%s': %s", traj_path, strerror(errno));
      return UL_EXIT_USAGE;
    }
    tf = tout.f;
  }
  if (traj_path && ul_cli_trajectory_check(CMD, &sc.params) != UL_EXIT_OK) {
    ul_outfile_abort(&tout);
    return UL_EXIT_USAGE;
  }

  ulTrajectory traj;
  ul_trajectory_init(&traj, sc.params.nlink);
  ulCliProgress progress;
  ul_cli_progress_init(&progress, "undulab run", !quiet);
  ulResult result;
  uleInfo info;
  ulStatus st = uls_scene_run(&sc, engine, NULL, NULL, tf ? &traj : NULL, ul_cli_progress,
                              &progress, &result, &info, err, sizeof err);
  ul_cli_progress_end(&progress);

  if (st != UL_OK) {
    ul_cli_error(CMD, "%s: %s: %s", sc.path[0] ? sc.path : "default scene", ul_status_str(st),
                 err[0] ? err : "(no message)");
    code = ul_cli_exit_code(st);
    goto done;
  }
  if (tf) {
    errno = 0;
    st = ul_cli_trajectory_csv(tf, &sc.params, &traj, engine->stick_slip, err, sizeof err);
    const int e = errno;
    tf = NULL;
    if (st != UL_OK) {
      ul_cli_error(CMD, "cannot write trajectory '%s': %s%s%s", traj_path, err[0] ? err : "write error",
                   e ? ": " : "", e ? strerror(e) : "");
      code = UL_EXIT_NUMERIC;
      goto done;
    }
    if (ul_outfile_commit(&tout, err, sizeof err) != 0) {
      ul_cli_error(CMD, "cannot write trajectory '%s': %s", traj_path, err);
      code = UL_EXIT_NUMERIC;
      goto done;
    }
  }
  if (json) {
    ul_cli_result_json(stdout, engine, &sc, &result, &info);
  } else {
    ul_cli_result_table(stdout, engine, &sc, &result, &info);
  }
  code = ul_cli_stdout_check(CMD);

done:
  ul_outfile_abort(&tout); /* no trajectory at all after a failed run or write */
  ul_trajectory_destroy(&traj);
  return code;
}
