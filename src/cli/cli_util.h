/* undulab command-line program: helpers shared by the subcommands.
 *
 * - scene arguments: [SCENE] [--set section.key=value]..., loaded, overridden and
 *   finished in one call that prints the error and returns the exit code;
 * - option values in both forms "--name VALUE" and "--name=VALUE";
 * - a ulResult as one JSON object (bit-deterministic, %.17g, no wall clock) or as a
 *   readable table with units;
 * - a trajectory as CSV;
 * - a progress line on stderr for runs that take more than about a second.
 * Messages go to stderr as "undulab CMD: ...", results to stdout or files.
 */
#ifndef UL_CLI_UTIL_H
#define UL_CLI_UTIL_H

#include <stdio.h>

#include "ul/core.h"
#include "ul/scene.h"

#define UL_CLI_MAX_SETS 256 /* --set overrides per command line */

/* Prints "undulab CMD: message\n" on stderr. */
void ul_cli_error(const char* cmd, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The scene a subcommand runs: a file (or the built-in default) plus --set overrides. */
typedef struct ulCliSceneArgs {
  const char* path;                  /* scene file; NULL = the built-in default. Points into argv. */
  const char* sets[UL_CLI_MAX_SETS]; /* --set assignments in command-line order; point into argv */
  int nsets;
} ulCliSceneArgs;

/* Matches the option `name` ("--trajectory") at argv[*i], in either form
 * "--name VALUE" or "--name=VALUE". Returns 1 (value set, *i advanced past a separate
 * value), 0 (argv[*i] is another argument), or -1 (the value is missing; message printed). */
int ul_cli_option_value(const char* cmd, int argc, char** argv, int* i, const char* name,
                        const char** value);

/* Takes argv[*i] if it is --set (either form) into a->sets. Returns 1 taken, 0 not
 * --set, -1 error printed (missing value, too many overrides). */
int ul_cli_scene_option(const char* cmd, ulCliSceneArgs* a, int argc, char** argv, int* i);

/* Takes a positional argument as the scene path. Returns 0, or -1 (message printed)
 * if a scene was given already. */
int ul_cli_scene_path(const char* cmd, ulCliSceneArgs* a, const char* arg);

/* Loads a->path (NULL: the built-in default), applies a->sets in order and finishes
 * the scene. Returns UL_EXIT_OK, or prints the loader's message and returns the exit
 * code of its status (UL_EXIT_USAGE for bad input). */
int ul_cli_scene_prepare(const char* cmd, const ulCliSceneArgs* a, ulsScene* out);

/* One JSON object (with a trailing newline) describing a run: see ul_cli_result_json_help
 * for the keys. Numbers are printed with %.17g (non-finite as null); nothing depends on
 * the wall clock, so the same run gives the same bytes. */
void ul_cli_result_json(FILE* f, const char* engine, const ulsScene* sc, const ulResult* r);

/* The keys of ul_cli_result_json with their SI units, for --help texts. */
void ul_cli_result_json_help(FILE* f);

/* The same result as a readable table with units, followed by the scene's [expect]
 * values and their relative deviations. */
void ul_cli_result_table(FILE* f, const char* engine, const ulsScene* sc, const ulResult* r);

/* Writes a trajectory as CSV: a header line, then one row per sample with
 * t, u1, u2, com_x, com_y, theta_1..theta_N, x0, y0 .. xN, yN (joint points P_0..P_N),
 * work, diss_friction, diss_damping, energy (SI units, %.17g). UL_ERR_IO if a write
 * fails (the stream is flushed, not closed). Nullable: err. */
ulStatus ul_cli_trajectory_csv(FILE* f, const ulParams* p, const ulTrajectory* tr, char* err,
                               size_t err_sz);

/* Progress on stderr: after about 1 s of wall time, a line "label: t = ... / ... s"
 * is redrawn at most 5 times a second (only if stderr is a terminal and enabled).
 * Pass ul_cli_progress as the ulProgressFn and the ulCliProgress as its user pointer. */
typedef struct ulCliProgress {
  const char* label; /* e.g. "undulab run" */
  int enabled;       /* 0: never print */
  double wall_start; /* s, monotonic clock */
  double wall_last;  /* s, last redraw */
  int shown;         /* a line is on screen and must be cleared */
} ulCliProgress;

void ul_cli_progress_init(ulCliProgress* pr, const char* label, int enabled);
void ul_cli_progress(double t, double t_final, void* user);
void ul_cli_progress_end(ulCliProgress* pr); /* clears the progress line, if any */

#endif
