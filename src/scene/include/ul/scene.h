/* undulab scenes: INI scene files (parsed with Debian's libinih) -> one ulsScene,
 * the single source of truth every engine runs from. Every key of a file and of
 * --set overrides is checked: unknown section or key, missing or unparsable value,
 * NaN/inf, out of range and contradictory keys are errors naming the file, the
 * line, the key, the value and the rule. scenes/README.md documents every key.
 *
 * Engine sections ([bullet] ...) belong to the engines of the registry (ul/engine.h):
 * the loader checks their keys against each engine's key table at load time and keeps
 * them as text; uls_scene_engine_options is the one place that turns a scene into an
 * engine's options block, and uls_scene_run the one place that runs an engine on a
 * scene. The scene knows no engine's options.
 */
#ifndef UL_SCENE_H
#define UL_SCENE_H

#include <stddef.h>
#include <stdio.h>

#include "ul/core.h"
#include "ul/engine.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULS_MAX_ENTRIES 32   /* [expect] and [tolerance] entries per scene */
#define ULS_NAME_MAX 48
#define ULS_MAX_KEYS 48      /* capacity of ulsProvenance.line (the scene key table is smaller) */
#define ULS_LINE_SET (-1)    /* ulsProvenance.line value of a key set by uls_scene_set (--set) */
#define ULS_SECTION_KEYS 8   /* keys of one engine section */

/* Where the keys of a scene came from, and list lengths that uls_scene_finish()
 * resolves against the final body.links. Bookkeeping of the loader: read it
 * through uls_scene_key_line(); do not write it. */
typedef struct ulsProvenance {
  int line[ULS_MAX_KEYS]; /* per scene key (the loader's table order): 0 = not set (default),
                             > 0 = line in ulsScene.path, ULS_LINE_SET = --set */
  int n_stiffness;        /* body.stiffness values given: 0 = none (default), 1 = all joints,
                             N-1 = one per joint (any other count fails in uls_scene_finish) */
  int n_damping;          /* body.damping values given, same rules */
  int n_theta;            /* initial.theta / theta_deg values given: 0 or exactly N-1 */
} ulsProvenance;

/* An engine's section as given: its keys in the order first set, each checked against
 * the engine's key table (uleOption.line: > 0 file line, ULS_LINE_SET for --set). */
typedef struct ulsSection {
  uleOption opt[ULS_SECTION_KEYS];
  int n;
} ulsSection;

/* A named number: [expect] speed = 0.027, [tolerance] cot = 0.01. */
typedef struct ulsEntry {
  char name[ULS_NAME_MAX];  /* metric name as in `undulab run --json` (speed, cot, power, ...) */
  double value;             /* [expect]: SI value; [tolerance]: relative tolerance */
  int line;                 /* line in the scene file (0 = built-in or --set) */
} ulsEntry;

typedef struct ulsScene {
  ulParams params;                   /* body, environment, gait, run: what the engines get */
  char path[512];                    /* file it came from, "" for the built-in default */
  char title[128];                   /* [scene] title, optional */
  ulsEntry expect[ULS_MAX_ENTRIES];  /* [expect]: values the source (the paper) reports */
  int n_expect;
  ulsEntry tolerance[ULS_MAX_ENTRIES]; /* [tolerance]: relative tolerance per metric */
  int n_tolerance;
  ulsSection engine[ULE_MAX_ENGINES]; /* engine sections, by registry index (ule_engine_at) */
  double ratio;                      /* environment.ratio, the paper's "frictional coefficient
                                        ratio" (dimensionless): where set (> 0), uls_scene_finish
                                        makes mu_n = ratio mu_t and c_n = ratio c_t; 0 = not set */
  ulsProvenance src;                 /* where each key came from (loader bookkeeping) */
} ulsScene;

/* The built-in default scene (the paper's base case, ul_params_default()). */
void uls_scene_default(ulsScene* out);

/* Loads a scene file on top of the default. path NULL -> the built-in default.
 * UL_OK, UL_ERR_IO, UL_ERR_PARSE or UL_ERR_RANGE with "file:line: key = value: rule".
 * Call uls_scene_finish() after any uls_scene_set() overrides. Nullable: err. */
ulStatus uls_scene_load(const char* path, ulsScene* out, char* err, size_t err_sz);

/* ---- shipped scenes, scenes by name (scene_find.c) ------------------------------------
 * The scene files that come with undulab live in DATADIR/undulab/scenes of an install
 * (build/share/undulab/scenes in the build tree), found at run time relative to this
 * library; $UL_SCENE_PATH (colon-separated directories) replaces that search. */

#define ULS_PATH_MAX 512 /* a scene path, with the NUL (sizeof ulsScene.path) */

/* The scene directories searched, in order, canonical (at most max). Returns how many. */
int uls_scene_dirs(char (*dirs)[ULS_PATH_MAX], int max);

/* The first existing scene directory into out ("" if none); returns out. */
const char* uls_scenes_dir(char* out, size_t out_sz);

/* A scene argument as the programs take it: a path, or the name of a shipped scene.
 * arg is used as given if it contains '/' or names an existing file; otherwise the
 * first DIR/arg or DIR/arg.ini among uls_scene_dirs() that is a file; otherwise as
 * given (loading it then fails with the usual message). arg NULL gives "". UL_OK, or
 * UL_ERR_RANGE if the result does not fit path_sz. */
ulStatus uls_scene_locate(const char* arg, char* path, size_t path_sz);

/* The names of the shipped scenes (files *.ini of uls_scenes_dir() without the
 * extension), sorted, comma-separated into out (truncated to out_sz). Returns how many.
 * Nullable: out. */
size_t uls_scene_names(char* out, size_t out_sz);

/* The scene a program runs: scene (a path or a shipped scene's name, uls_scene_locate;
 * NULL: the built-in default) loaded, the "section.key=value" overrides sets[0..nsets-1]
 * applied in order (uls_scene_set), then, if finish, uls_scene_finish. A bare name that
 * matches no file and no shipped scene fails with the loader's message followed by the
 * list of shipped scenes. The one path of the undulab command, the Python module and
 * the examples, so that all give the same result and the same message. Nullable: sets
 * (nsets 0), err. */
ulStatus uls_scene_open(const char* scene, const char* const* sets, int nsets, int finish,
                        ulsScene* out, char* err, size_t err_sz);

/* Same as uls_scene_load, from an open stream; name is used in messages and stored
 * as ulsScene.path (may be NULL: "<stream>"). The stream is not closed. Nullable: name, err. */
ulStatus uls_scene_read(FILE* f, const char* name, ulsScene* out, char* err, size_t err_sz);

/* Same as uls_scene_load, from a NUL-terminated INI text (tests, generated scenes).
 * Nullable: name (default "<string>"), err. */
ulStatus uls_scene_parse_string(const char* text, const char* name, ulsScene* out, char* err,
                                size_t err_sz);

/* Applies one "section.key=value" override (the --set syntax), checked like a line
 * of the file. Nullable: err. */
ulStatus uls_scene_set(ulsScene* sc, const char* assignment, char* err, size_t err_sz);

/* Like uls_scene_set, but replaces the key's value wherever it came from (also an
 * earlier --set): for programs that derive scenes (a dt study halving bullet.dt). */
ulStatus uls_scene_override(ulsScene* sc, const char* assignment, char* err, size_t err_sz);

/* Resolves cross-key rules (amplitude vs amplitude_deg, frequency vs omega, ...)
 * and validates the result with ul_params_validate(). Must be called once after
 * loading and overriding, before running. Nullable: err. */
ulStatus uls_scene_finish(ulsScene* sc, char* err, size_t err_sz);

/* Looks up an [expect] / [tolerance] entry by metric name; NULL if absent. */
const ulsEntry* uls_scene_expect(const ulsScene* sc, const char* name);
const ulsEntry* uls_scene_tolerance(const ulsScene* sc, const char* name);

/* The key "engine.key" of an engine section as given ("bullet.dt"); NULL if it is not
 * set (the engine's default applies) or not an engine key. */
const uleOption* uls_scene_option(const ulsScene* sc, const char* key);

/* The one conversion of a scene into an engine's options block: e's parser
 * (uleEngine.options) over the scene's [e] section, with variant (the VALUE of a spec NAME:VALUE,
 * NULL or "" for none) setting e's variant key. opts: e->options_size bytes (a
 * uleOptionsBlock holds any engine's). UL_OK or
 * the parser's status and message. Nullable: variant, err. */
ulStatus uls_scene_engine_options(const ulsScene* sc, const uleEngine* e, const char* variant,
                                  void* opts, char* err, size_t err_sz);

/* The one way to run an engine on a finished scene: its options from the scene
 * (uls_scene_engine_options) and ule_run with p (NULL: sc->params; a caller may adjust
 * sampling or the window in a copy). Nullable: variant, p, traj, progress, info, err. */
ulStatus uls_scene_run(const ulsScene* sc, const uleEngine* e, const char* variant,
                       const ulParams* p, ulTrajectory* traj, ulProgressFn progress, void* user,
                       ulResult* out, uleInfo* info, char* err, size_t err_sz);

/* Where "section.key" (e.g. "body.length") was set: > 0 line in sc->path,
 * ULS_LINE_SET for --set, 0 if not set (default) or not a scene key. [expect] and
 * [tolerance] entries carry their own ulsEntry.line. */
int uls_scene_key_line(const ulsScene* sc, const char* key);

/* 1 if the value of "section.key" came from an override (--set, uls_scene_set,
 * uls_scene_override): a key of the table in any of its spellings (gait.omega also
 * when gait.frequency was set), an engine key, an [expect] or [tolerance] entry;
 * else 0 (the file, the default, or not a key). For the inputs of a run's JSON. */
int uls_scene_key_from_set(const ulsScene* sc, const char* key);

/* 1 if name is a metric allowed in [expect] (for_tolerance = 0) or in [tolerance]
 * (for_tolerance = 1), else 0: the metrics table of ul/metrics.h. */
int uls_metric_known(const char* name, int for_tolerance);

/* Writes the scene as an INI file that loads back to the same ulsScene (all keys,
 * explicit values, each the shortest %.15g-%.17g text that reads back to the same
 * double). For reports ("the scene as run"). UL_ERR_IO on failure;
 * UL_ERR_ARG if sc or f is NULL or the title cannot be written as an INI value
 * (control characters, surrounding blanks, a leading ';' or a blank followed by ';'). */
ulStatus uls_scene_write(const ulsScene* sc, FILE* f);

/* Every key of the scene as run, in the order uls_scene_write writes them: fn(key
 * "section.key", value as written there (a list as "a, b, c"), from_set
 * (uls_scene_key_from_set), user) once per key. For the provenance of outputs (the run
 * JSON's inputs, the sweep CSV's comment lines). UL_OK, or uls_scene_write's status /
 * UL_ERR_NOMEM (fn not called). */
typedef void (*ulsKeyFn)(const char* key, const char* value, int from_set, void* user);
ulStatus uls_scene_each_key(const ulsScene* sc, ulsKeyFn fn, void* user);

#ifdef __cplusplus
}
#endif

#endif /* UL_SCENE_H */
