/* undulab run: runs one scene with one engine and prints the metrics (table or JSON),
 * optionally writing the sampled trajectory as CSV.
 *
 * Exit codes: 0 ok, 2 bad usage or input (nothing runs), 3 numeric failure of the
 * run (message on stderr, nothing on stdout).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_util.h"
#include "ul/bullet.h"
#include "ul/core.h"
#include "ul/scene.h"

#define CMD "run"

/* ---- engines ------------------------------------------------------------------------------ */

/* An engine runs a finished scene exactly like ul_run runs its params. */
typedef ulStatus (*EngineRunFn)(const ulsScene* sc, ulTrajectory* traj, ulProgressFn progress,
                                void* user, ulResult* out, char* err, size_t err_sz);

static ulStatus run_native(const ulsScene* sc, ulTrajectory* traj, ulProgressFn progress,
                           void* user, ulResult* out, char* err, size_t err_sz) {
  return ul_run(&sc->params, traj, progress, user, out, err, err_sz);
}

/* The Bullet twin with the scene's [bullet] options (dt 0 = the twin's default step,
 * friction applied/contact); what it reports beyond ulResult lands in s_bullet_info. */
static ulbInfo s_bullet_info;

static ulStatus run_bullet(const ulsScene* sc, ulTrajectory* traj, ulProgressFn progress,
                           void* user, ulResult* out, char* err, size_t err_sz) {
  ulbOptions o = ulb_options_default();
  o.dt = sc->bullet_dt;
  o.friction = (sc->bullet_friction == ULS_BULLET_CONTACT) ? ULB_FRICTION_CONTACT : ULB_FRICTION_APPLIED;
  return ulb_run(&sc->params, &o, traj, progress, user, out, &s_bullet_info, err, err_sz);
}

/* The twin's extra keys: the native JSON object, reopened before its closing brace. */
static void bullet_json(FILE* f, const char* engine, const ulsScene* sc, const ulResult* r) {
  char* buf = NULL;
  size_t len = 0;
  FILE* mem = open_memstream(&buf, &len);
  if (mem) {
    ul_cli_result_json(mem, engine, sc, r);
    fclose(mem);
  }
  if (!mem || !buf || len < 3 || strcmp(buf + len - 3, "\n}\n") != 0) {
    free(buf);
    ul_cli_result_json(f, engine, sc, r); /* cannot happen; print the plain object */
    return;
  }
  buf[len - 3] = '\0';
  const ulbInfo* in = &s_bullet_info;
  fprintf(f, "%s,\n  \"dt\": %.17g,\n  \"tracking_error\": %.17g,\n  \"precision\": \"%s\",\n"
             "  \"friction\": \"%s\"\n}\n",
          buf, in->dt, in->tracking_error, in->precision, in->friction);
  free(buf);
}

static void bullet_table(FILE* f) {
  const ulbInfo* in = &s_bullet_info;
  fprintf(f, "bullet       Bullet %s, %s precision, friction %s, dt %g s, %ld steps, tracking error %.3g rad\n",
          in->version, in->precision, in->friction, in->dt, in->steps, in->tracking_error);
}

/* The engines --engine accepts, the default first. To add one, write an adapter like
 * run_native above and add a row here (help text and dispatch follow from this table). */
typedef struct Engine {
  const char* name;
  EngineRunFn run;
  const char* summary;
} Engine;

static const Engine kEngines[] = {
    {"native", run_native, "the reduced model of core/ (default)"},
    {"bullet", run_bullet, "the Bullet btMultiBody twin of src/bullet/ ([bullet] dt, friction)"},
};
#define N_ENGINES (sizeof kEngines / sizeof kEngines[0])

static const Engine* find_engine(const char* name) {
  for (size_t i = 0; i < N_ENGINES; ++i) {
    if (strcmp(kEngines[i].name, name) == 0) return &kEngines[i];
  }
  return NULL;
}

/* ---- help ------------------------------------------------------------------------------------ */

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab run [SCENE] [--set section.key=value]... [--json]\n"
          "                   [--trajectory FILE.csv] [--engine NAME] [--quiet]\n"
          "\n"
          "Runs one scene (an INI file, see scenes/README.md; without SCENE the built-in\n"
          "default: the paper's base case of figures 4/6/8 in the dry environment) and\n"
          "prints speed, cost of transport, power and the energy balance.\n"
          "\n"
          "options:\n"
          "  --set section.key=value  override one scene key, checked like a line of the\n"
          "                           file (repeatable; e.g. --set body.length=0.3,\n"
          "                           --set gait.frequency=2, --set body.stiffness=1,2)\n"
          "  --json                   print one JSON object instead of the table\n"
          "  --trajectory FILE.csv    write the sampled trajectory (every run.sample_dt):\n"
          "                           t, u1, u2, com_x, com_y, theta_1..theta_N, x0, y0 ..\n"
          "                           xN, yN (joint points), work, diss_friction,\n"
          "                           diss_damping, energy (SI units)\n"
          "  --engine NAME            engine to run:");
  for (size_t i = 0; i < N_ENGINES; ++i) fprintf(f, "%s %s", i ? "," : "", kEngines[i].name);
  fprintf(f,
          "\n"
          "  --quiet                  no progress line on stderr (shown only on a terminal,\n"
          "                           for runs longer than about a second)\n"
          "  -h, --help               this text\n"
          "  --                       end of options (a scene path starting with '-' follows)\n"
          "\n"
          "JSON keys (SI units; numbers printed with %%.17g, same input -> same bytes):\n");
  ul_cli_result_json_help(f);
  fprintf(f,
          "  with --engine bullet, also (steps, h_min, h_max: the twin's fixed steps):\n"
          "  dt                [s]        time step of the twin ([bullet] dt; 0 = its default)\n"
          "  tracking_error    [rad]      largest |theta_N - drive| at the end of a step\n"
          "  precision                    Bullet's scalar type (double)\n"
          "  friction                     applied or contact ([bullet] friction)\n");
  fprintf(f,
          "\n"
          "exit codes:\n"
          "  0  ok\n"
          "  2  bad usage or bad input (unknown option, unreadable scene, bad key or value);\n"
          "     nothing runs\n"
          "  3  numeric failure of the run (non-finite state, runaway energy, step-size\n"
          "     underflow, step budget run.max_steps exceeded), or the engine is not\n"
          "     available (built without Bullet); nothing on stdout\n");
}

/* ---- the command ------------------------------------------------------------------------------ */

int ul_cmd_run(int argc, char** argv) {
  ulCliSceneArgs sa;
  memset(&sa, 0, sizeof sa);
  const char* traj_path = NULL;
  const char* engine_name = kEngines[0].name;
  int json = 0, quiet = 0, options_done = 0;

  for (int i = 1; i < argc; ++i) {
    const char* arg = argv[i];
    const char* v = NULL;
    int rc = 0;
    if (!options_done && arg[0] == '-' && arg[1] != '\0') {
      if (strcmp(arg, "--") == 0) {
        options_done = 1;
        continue;
      }
      if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
        usage(stdout);
        return UL_EXIT_OK;
      }
      if (strcmp(arg, "--json") == 0) {
        json = 1;
        continue;
      }
      if (strcmp(arg, "--quiet") == 0) {
        quiet = 1;
        continue;
      }
      if ((rc = ul_cli_scene_option(CMD, &sa, argc, argv, &i)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--trajectory", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        traj_path = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--engine", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        engine_name = v;
        continue;
      }
      ul_cli_error(CMD, "unknown option '%s' (try 'undulab run --help')", arg);
      return UL_EXIT_USAGE;
    }
    if (ul_cli_scene_path(CMD, &sa, arg) < 0) return UL_EXIT_USAGE;
  }

  const Engine* engine = find_engine(engine_name);
  if (!engine) {
    char names[256] = "";
    size_t n = 0;
    for (size_t i = 0; i < N_ENGINES && n < sizeof names; ++i) {
      int w = snprintf(names + n, sizeof names - n, "%s%s", i ? ", " : "", kEngines[i].name);
      if (w > 0) n += (size_t)w;
    }
    ul_cli_error(CMD, "unknown engine '%s' (available: %s)", engine_name, names);
    return UL_EXIT_USAGE;
  }

  ulsScene sc;
  int code = ul_cli_scene_prepare(CMD, &sa, &sc);
  if (code != UL_EXIT_OK) return code;

  /* open the trajectory file before running, so a bad path fails fast */
  FILE* tf = NULL;
  if (traj_path) {
    tf = fopen(traj_path, "w");
    if (!tf) {
      ul_cli_error(CMD, "cannot write trajectory '%s': %s", traj_path, strerror(errno));
      return UL_EXIT_USAGE;
    }
  }

  ulTrajectory traj;
  ul_trajectory_init(&traj, sc.params.nlink);
  ulCliProgress progress;
  ul_cli_progress_init(&progress, "undulab run", !quiet);
  ulResult result;
  memset(&result, 0, sizeof result);
  char err[1024] = "";
  ulStatus st = engine->run(&sc, tf ? &traj : NULL, ul_cli_progress, &progress, &result, err,
                            sizeof err);
  ul_cli_progress_end(&progress);

  if (st != UL_OK) {
    ul_cli_error(CMD, "%s: %s: %s", sc.path[0] ? sc.path : "default scene", ul_status_str(st),
                 err[0] ? err : "(no message)");
    code = ul_cli_exit_code(st);
    goto done;
  }
  if (tf) {
    st = ul_cli_trajectory_csv(tf, &sc.params, &traj, err, sizeof err);
    int close_rc = fclose(tf);
    tf = NULL;
    if (st != UL_OK || close_rc != 0) {
      ul_cli_error(CMD, "cannot write trajectory '%s'", traj_path);
      code = UL_EXIT_USAGE;
      goto done;
    }
  }
  if (json) {
    if (engine->run == run_bullet) {
      bullet_json(stdout, engine->name, &sc, &result);
    } else {
      ul_cli_result_json(stdout, engine->name, &sc, &result);
    }
  } else {
    ul_cli_result_table(stdout, engine->name, &sc, &result);
    if (engine->run == run_bullet) bullet_table(stdout);
  }
  if (fflush(stdout) != 0) code = UL_EXIT_NUMERIC;

done:
  if (tf) {
    fclose(tf);
    remove(traj_path); /* no half-written trajectory after a failed run */
  }
  ul_trajectory_destroy(&traj);
  return code;
}
