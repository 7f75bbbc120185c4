/* undulab command-line program: helpers shared by the subcommands.
 *
 * - options: one table-driven parser for every subcommand (ul_cli_parse), with
 *   values in both forms "--name VALUE" and "--name=VALUE", "--" ending the options;
 * - scene arguments: [SCENE] [--set section.key=value]..., loaded, overridden and
 *   finished in one call that prints the error and returns the exit code;
 * - a ulResult as one JSON object (bit-deterministic, %.17g, no wall clock) or as a
 *   readable table with units, both from the metrics table (ul/metrics.h) plus the
 *   engine's extra keys (ul/engine.h);
 * - a trajectory as CSV;
 * - a progress line on stderr for runs that take more than about a second;
 * - the monotonic wall clock.
 * Messages go to stderr as "undulab CMD: ...", results to stdout or files.
 */
#ifndef UL_CLI_UTIL_H
#define UL_CLI_UTIL_H

#include <stdio.h>

#include "ul/core.h"
#include "ul/engine.h"
#include "ul/scene.h"

#define UL_CLI_MAX_SETS 256 /* --set overrides per command line */
#define UL_CLI_HELP (-1)    /* ul_cli_parse: --help or -h was given */

/* Prints "undulab CMD: message\n" on stderr. */
void ul_cli_error(const char* cmd, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Writes a comma-separated list ("a, b, c") on lines of at most width columns, each
 * starting with indent, breaking after the commas; ends with a newline. */
void ul_cli_wrap(FILE* f, const char* indent, const char* list, int width);

/* Monotonic wall clock, s. */
double ul_cli_wall(void);

/* The command line "undulab ARGV..." as one shell-quoted text, into out (truncated):
 * argv[0] is the subcommand. For the provenance in a file's metadata. */
void ul_cli_command_text(int argc, char** argv, char* out, size_t sz);

/* "undulab VERSION, revision REV" (the provenance's software line) into out. */
void ul_cli_software_text(char* out, size_t sz);

/* ---- options -------------------------------------------------------------------------- */

typedef enum ulCliOptKind {
  UL_OPT_FLAG = 0, /* --name: *(int*)target = 1 */
  UL_OPT_TEXT,     /* --name VALUE: *(const char**)target = VALUE (points into argv) */
  UL_OPT_SET,      /* --set section.key=value: appended to (ulCliSceneArgs*)target */
  UL_OPT_CALL      /* --name VALUE: fn checks and stores VALUE */
} ulCliOptKind;

/* One option of a subcommand. */
typedef struct ulCliOpt {
  const char* name;    /* "--json" */
  ulCliOptKind kind;
  void* target;
  /* UL_OPT_CALL: stores value into target; returns 0, or -1 after printing why */
  int (*fn)(const char* cmd, const char* opt, const char* value, void* target);
} ulCliOpt;

/* A non-option argument; returns 0, or -1 after printing why. */
typedef int (*ulCliPositionalFn)(const char* cmd, const char* arg, void* user);

/* Parses argv[1..argc-1] against opts[0..nopts-1] in order: options start with '-'
 * (a lone "-" is an argument), "--" ends them, -h and --help stop the parse. Returns
 * UL_EXIT_OK, UL_CLI_HELP, or UL_EXIT_USAGE after printing the problem ("unknown option
 * '--x' (try 'undulab CMD --help')", "option --name needs a value", the fn's message).
 * positional NULL: any argument is "unknown argument". */
int ul_cli_parse(const char* cmd, int argc, char** argv, const ulCliOpt* opts, int nopts,
                 ulCliPositionalFn positional, void* user);

/* Number parsers for UL_OPT_CALL functions: the whole string, finite. 0 ok, -1 not. */
int ul_cli_parse_double(const char* s, double* out);
int ul_cli_parse_long(const char* s, long lo, long hi, long* out);

/* ---- scenes ------------------------------------------------------------------------------- */

/* The scene a subcommand runs: a file (or the built-in default) plus --set overrides. */
typedef struct ulCliSceneArgs {
  const char* path;                  /* scene file; NULL = the built-in default. Points into argv. */
  const char* sets[UL_CLI_MAX_SETS]; /* --set assignments in command-line order; point into argv */
  int nsets;
} ulCliSceneArgs;

/* ulCliPositionalFn taking the argument as the scene path (user: ulCliSceneArgs*);
 * -1 (message printed) if a scene was given already. */
int ul_cli_scene_path(const char* cmd, const char* arg, void* user);

/* Loads a->path (NULL: the built-in default) and applies a->sets in order, not finished.
 * Returns UL_EXIT_OK, or prints the loader's message and returns the exit code of its
 * status (UL_EXIT_USAGE for bad input). */
int ul_cli_scene_load(const char* cmd, const ulCliSceneArgs* a, ulsScene* out);

/* ul_cli_scene_load, then uls_scene_finish. */
int ul_cli_scene_prepare(const char* cmd, const ulCliSceneArgs* a, ulsScene* out);

/* The scene of a saved run JSON (`undulab run --json`, its "inputs"), not finished, for
 * `undulab run --from FILE.json`: every saved key, loaded under the saved scene's name,
 * the keys of inputs.set applied again as overrides; the saved engine's name is copied
 * into engine. If the JSON was made by another version or revision, a note for stderr
 * ("undulab CMD: note: ...\n") into note, else "" (the caller prints it once it is sure
 * to run: after the hand-over point of the static front end). Returns UL_EXIT_OK, or
 * prints why and returns UL_EXIT_USAGE (unreadable, not a run JSON, no inputs, a bad
 * key). Nullable: engine, note. */
int ul_cli_scene_from_json(const char* cmd, const char* path, ulsScene* out, char* engine,
                           size_t engine_sz, char* note, size_t note_sz);

/* The directory of the shipped scenes, found at run time (uls_scenes_dir: DATADIR/
 * undulab/scenes of an install, build/share/undulab/scenes -> scenes/ in the build tree;
 * $UL_SCENE_PATH replaces it), "scenes" if there is none. UL_SCENES_DIR, which the
 * commands use for their reference scenes and presets, is this call, not a path compiled
 * into the program. */
const char* ul_cli_scenes_dir(void);
#undef UL_SCENES_DIR
#define UL_SCENES_DIR ul_cli_scenes_dir()

/* ---- the two programs ---------------------------------------------------------------------- */

/* `undulab` is a static front end: it runs the commands that need no module itself and
 * hands every other over to the full program, `undulab-full` (dynamic, opens the
 * modules), with execv, the same argv and environment (main.c; README "Start-up and
 * modules"). The full program sits with the command modules: lib/ next to the front
 * end in the build tree, LIBDIR/undulab of an install. */

/* The full program's path, found relative to the running front end (/proc/self/exe),
 * into out: 0; or -1 with the paths looked for in out ("no A nor B"). */
int ul_cli_full_program(char* out, size_t sz);

/* The front end's path from either program: the running program unless it is the full
 * program and the front end is found next to it (bench times `undulab run` processes). */
void ul_cli_front_end(char* out, size_t sz);

/* ---- engines ------------------------------------------------------------------------------ */

/* The engine of spec NAME (or NAME:VARIANT, variant copied out) that must be able to run:
 * NULL after printing "unknown engine ..." (*code = UL_EXIT_USAGE) or why it is not
 * available (*code = UL_EXIT_NUMERIC). Nullable: variant. */
const uleEngine* ul_cli_engine(const char* cmd, const char* spec, char* variant, size_t variant_sz,
                               int* code);

/* ---- results ------------------------------------------------------------------------------ */

/* One JSON object (with a trailing newline) describing a run of engine e: the keys of
 * the metrics table in its order (ul_cli_result_json_help), then e's extra keys from
 * info. Numbers are printed with %.17g (non-finite as null); nothing depends on the wall
 * clock, so the same run gives the same bytes. */
void ul_cli_result_json(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                        const uleInfo* info);

/* The keys of ul_cli_result_json with their SI units, for --help texts: every key of the
 * metrics table, then every engine's extra keys. */
void ul_cli_result_json_help(FILE* f);

/* The same result as a readable table with units, followed by the scene's [expect]
 * values and their relative deviations, and the engine's own line (info->line). */
void ul_cli_result_table(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                         const uleInfo* info);

/* Writes a trajectory as CSV: a header line, then one row per sample with
 * t, u1, u2, com_x, com_y, theta_1..theta_N, x0, y0 .. xN, yN (joint points P_0..P_N),
 * work, diss_friction, diss_damping, energy (SI units, %.17g; the ledger columns are
 * totals since t = 0, not the window metrics of the same names); with stick_slip (an engine
 * with the stick/slip ledger) on dry or hybrid ground also stick_t_i, stick_n_i per link
 * (1: that component sticks at t). UL_ERR_IO if a write fails (the stream is flushed, not
 * closed). Nullable: err. */
ulStatus ul_cli_trajectory_csv(FILE* f, const ulParams* p, const ulTrajectory* tr, int stick_slip,
                               char* err, size_t err_sz);

/* ---- outputs and interrupts ------------------------------------------------------------------ */

/* Output files are written through outfile.h (a temporary file in the same folder, renamed
 * when complete). Exit codes: an output that cannot be created (no such folder, a parent
 * that is a file, a folder that is not writable) is bad usage, UL_EXIT_USAGE, found before
 * anything runs where possible; a write that fails (full disk, closed stdout) is an I/O
 * failure, UL_EXIT_NUMERIC; an interrupt (SIGINT, SIGTERM) is 128 + the signal. */

/* Checks before a long run that path can be created (a temporary file is made and
 * removed): 0, or -1 after printing "undulab CMD: OPT PATH: cannot create: reason". */
int ul_cli_output_probe(const char* cmd, const char* opt, const char* path);

/* stdout flushed and checked: UL_EXIT_OK, or UL_EXIT_NUMERIC after printing
 * "undulab CMD: cannot write to stdout: reason". */
int ul_cli_stdout_check(const char* cmd);

/* SIGINT and SIGTERM: ul_cli_signals_catch installs a handler that only records the
 * signal (async-signal-safe: a volatile sig_atomic_t); long loops poll ul_cli_interrupted()
 * between points and frames, stop, clean up, and return ul_cli_interrupt_exit(cmd).
 * ul_cli_signals_restore puts the previous handlers back (nesting is counted). */
void ul_cli_signals_catch(void);
void ul_cli_signals_restore(void);
int ul_cli_interrupted(void); /* the signal caught (SIGINT, SIGTERM) or 0 */
/* Prints "undulab CMD: interrupted by SIGTERM" (once) and returns 128 + the signal. */
int ul_cli_interrupt_exit(const char* cmd);

/* ---- bounded resources --------------------------------------------------------------------- */

/* Limits checked before anything runs (README "Limits"): a run that keeps its trajectory
 * (run --trajectory, render, compare) holds at most UL_CLI_MAX_SAMPLES samples (each a
 * ulSample, about 3.4 kB: about 0.85 GB); render draws at most UL_CLI_MAX_FRAMES frames; a
 * sweep has at most UL_CLI_MAX_POINTS grid points (every row is kept in memory for the
 * final file in grid order). */
#define UL_CLI_MAX_SAMPLES 250000L
#define UL_CLI_MAX_FRAMES 100000L
#define UL_CLI_MAX_POINTS 1000000L

/* The number of trajectory samples a run of p can take: every run.sample_dt (0: 1/64 of a
 * cycle) from t = 0 to run.t_end (window protocol) or to run.max_cycles cycles (periodic). */
double ul_cli_trajectory_samples(const ulParams* p);

/* UL_EXIT_OK, or UL_EXIT_USAGE after printing the number of samples, their size and the
 * limit (UL_CLI_MAX_SAMPLES) when a run of p would keep too many. */
int ul_cli_trajectory_check(const char* cmd, const ulParams* p);

/* ---- progress ------------------------------------------------------------------------------ */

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
