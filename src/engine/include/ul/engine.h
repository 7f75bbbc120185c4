/* undulab engines: the one registry of the engines a scene can run on, and the
 * loader of the shared modules that hold the heavy ones.
 *
 * An engine is described once, by a uleEngine: its name (also the name of its scene
 * section and of its CSV columns), what it is for people, the keys of its scene
 * section and the parser that turns them into its own options block, the extra keys
 * its results carry beyond ulResult, and how to run it: a function linked in (the
 * native model) or a function exported by a shared module that is opened only when
 * the engine first runs (the Bullet twin). Every engine measures through core's
 * protocol runner (ul_run_stepper), so windows, the periodic settle test, sampling,
 * progress and the blow-up checks are the same for all.
 *
 * The descriptors are plain C without the engines' own dependencies, so that a scene
 * can be checked, and the list of engines printed, without loading any of them. The
 * registry table is src/engine/registry.c: one row per engine. Everything that lists
 * engines (run, compare, render, sweep, bench, figure) iterates it.
 *
 * The library never prints and never exits. The only mutable state is the cache of
 * opened modules (guarded by a mutex; modules stay open until the process ends).
 */
#ifndef UL_ENGINE_H
#define UL_ENGINE_H

#include <stddef.h>

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULE_MAX_ENGINES 8    /* rows of the registry */
#define ULE_NAME_MAX 24      /* engine name = scene section name, with the NUL */
#define ULE_KEY_MAX 32       /* key of an engine's section, with the NUL */
#define ULE_VALUE_MAX 96     /* value text of such a key, with the NUL */
#define ULE_OPTIONS_MAX 256  /* bytes of an engine's options block */
#define ULE_MAX_EXTRAS 8     /* extra result keys of one engine */
#define ULE_TEXT_MAX 32      /* a text extra value, with the NUL */

/* The scale on which near-zero speeds are compared: a speed error counts relative to
 * max(|v|, ULE_SPEED_SCALE L f) (L body length, f = omega / 2 pi the drive frequency),
 * so that a body that hardly moves is not judged on the relative error of a residue.
 * Used by every engine that estimates its own error and by compare's verdicts. */
#define ULE_SPEED_SCALE 1e-3
static inline double ule_speed_scale(const ulParams* p) {
  return ULE_SPEED_SCALE * p->length * p->omega / (2.0 * UL_PI);
}

/* Storage for any engine's options block, aligned for any type (engines cast it to
 * their own options struct). */
typedef union uleOptionsBlock {
  max_align_t align_;
  unsigned char bytes[ULE_OPTIONS_MAX];
} uleOptionsBlock;

/* ---- keys ------------------------------------------------------------------------- */

typedef enum uleKeyType {
  ULE_KEY_NUMBER = 0, /* one finite double, > lo (the rule) */
  ULE_KEY_ENUM,       /* one word of choices */
  ULE_KEY_TEXT,       /* free text (extra result keys only) */
  ULE_KEY_TYPE_COUNT
} uleKeyType;

/* A key of an engine's scene section ("[bullet] dt = ...") or an extra key of its
 * results ("tracking_error"). The scene loader checks section keys with these rules at
 * load time, so that a bad key fails with file:line:key like any other. */
typedef struct uleKey {
  const char* name;              /* "dt" */
  uleKeyType type;
  double lo;                     /* NUMBER: the value must be > lo */
  const char* const* choices;    /* ENUM: the words, NULL-terminated */
  const char* rule;              /* the rule as printed in messages: "must be > 0 s" */
  const char* fallback;          /* section keys: the value uls_scene_write writes when the
                                    key is not set (NULL: the key is left out) */
  const char* unit;              /* extra keys: SI unit for --help ("" none) */
  const char* doc;               /* one line for --help */
} uleKey;

/* A key of an engine's section as the scene holds it: the text as written (checked
 * against the key's rule), and where it came from. */
typedef struct uleOption {
  char key[ULE_KEY_MAX];
  char value[ULE_VALUE_MAX];
  int line;                      /* > 0 line of the scene file; < 0 --set; 0 built in */
} uleOption;

/* The option of key in o[0..n-1] (the last one wins); NULL if absent. */
const uleOption* ule_option_find(const uleOption* o, int n, const char* key);

/* The value of a NUMBER key (fallback if absent); of an ENUM key its index in the key's
 * choices (fallback if absent). The scene loader has checked the texts against the keys. */
double ule_option_number(const uleOption* o, int n, const char* key, double fallback);
int ule_option_choice(const uleKey* k, const uleOption* o, int n, int fallback);

/* ---- what a run reports beyond ulResult ------------------------------------------------- */

typedef struct uleInfo {
  char version[64];          /* software and version: "undulab core 0.1.0", "Bullet 3.24" */
  char precision[16];        /* floating point type: "double" */
  char settings[128];        /* one line: integrator and tolerances, or step and friction mode */
  char line[256];            /* the engine's line under `undulab run`'s table ("" none) */
  double dt;                 /* nominal fixed step, s; 0 for an adaptive integrator */
  double tracking_error;     /* max |theta_N - drive|, rad; 0 when the drive is exact */
  long steps;                /* steps taken */
  double wall_time;          /* s of wall time; not deterministic: never part of an output */
  double number[ULE_MAX_EXTRAS];           /* values of uleEngine.extras, same order */
  char text[ULE_MAX_EXTRAS][ULE_TEXT_MAX]; /* (NUMBER keys use number[], TEXT keys text[]) */
} uleInfo;

/* ---- engines ------------------------------------------------------------------------------ */

typedef struct uleEngine uleEngine;

/* Runs p's protocol from the initial state with the engine's options block opts
 * (uleEngine.options_size bytes, filled by uleEngine.options): samples every
 * sample_dt into traj if not NULL, fills out (through ul_run_stepper) and info.
 * UL_OK or a failure status with a message. Nullable: traj, progress, err. */
typedef ulStatus (*uleRunFn)(const ulParams* p, const void* opts, ulTrajectory* traj,
                             ulProgressFn progress, void* user, ulResult* out, uleInfo* info,
                             char* err, size_t err_sz);

/* Fills the options block opts (options_size bytes) from the engine's section o[0..n-1]
 * (keys already checked against keys[]) and checks it against p (cross-key rules, e.g.
 * contact friction needs a dry medium). A failure message starts with "section.key"
 * of the key it is about, so that the scene loader can say where that key was set. */
typedef ulStatus (*uleOptionsFn)(const ulParams* p, const uleOption* o, int n, void* opts,
                                 char* err, size_t err_sz);

struct uleEngine {
  const char* name;          /* --engine NAME, scene section [NAME], CSV columns NAME.* */
  const char* label;         /* for people, in legends and captions ("Bullet twin") */
  const char* summary;       /* one line for --help */
  /* its scene section */
  const uleKey* keys;        /* section keys (NULL: the engine has no section) */
  int n_keys;
  size_t options_size;       /* bytes of its options block (<= ULE_OPTIONS_MAX) */
  uleOptionsFn options;      /* NULL: no options */
  const char* variant_key;   /* spec NAME:VALUE sets this key to VALUE ("friction"); NULL none */
  const char* step_key;      /* fixed-step engines: the key of the step ("dt"), which a dt
                                study halves; NULL for an adaptive engine */
  /* its results */
  const uleKey* extras;      /* keys beyond ulResult (values in uleInfo.number / text) */
  int n_extras;
  const char* extras_note;   /* one line for --help about its results ("" none) */
  int stick_slip;            /* 1: fills ulResult.events and stick_fraction (dry friction) */
  int error_estimate;        /* 1: fills ulResult.error_estimate (its own discretisation error) */
  /* The native model's dry-friction law that this engine, with options opts, is to be
     compared with in dry and hybrid media: an engine that applies friction as explicit
     forces uses the regularised law (UL_FRICTION_TANH, same width), one with true stiction
     the exact law (UL_FRICTION_COULOMB). NULL: the scene's own law. */
  ulFrictionLaw (*native_law)(const void* opts);
  /* running it */
  uleRunFn run;              /* linked in; NULL for an engine in a module */
  const char* module;        /* file name of its shared module (NULL: linked in) */
  const char* symbol;        /* the uleRunFn the module exports */
  const char* missing;       /* why the engine is not in this build (NULL: it is) */
};

/* The registry: engines 0 .. ule_engine_count() - 1; engine 0 is the native model, the
 * reference every other engine is compared with. ule_engine_at returns NULL out of
 * range, ule_engine_find NULL for an unknown name. */
int ule_engine_count(void);
const uleEngine* ule_engine_at(int i);
const uleEngine* ule_engine_find(const char* name);
int ule_engine_index(const uleEngine* e); /* -1 if e is not in the registry */

/* The name of engine 0, the reference (for static initialisers). */
extern const char ule_reference_name[];

/* "native, bullet, bullet:applied, bullet:contact": every engine and, with variants = 1,
 * every NAME:VALUE of its variant key. Truncated to out_sz. */
void ule_engine_names(int variants, char* out, size_t out_sz);

/* An engine spec "NAME" or "NAME:VALUE" (VALUE a choice of the engine's variant key).
 * Sets *e and copies VALUE into variant ("" without one). UL_OK or UL_ERR_RANGE with
 * "unknown engine 'SPEC' (available: ...)". Nullable: err. */
ulStatus ule_spec_parse(const char* spec, const uleEngine** e, char* variant, size_t variant_sz,
                        char* err, size_t err_sz);

/* 1 if the engine can run here (its module, if any, loads and has its entry point);
 * otherwise 0 and the reason in why ("built without Bullet: ..." or "module ... not
 * found ..."). Opens the module on first use. Thread-safe. Nullable: why. */
int ule_engine_available(const uleEngine* e, char* why, size_t why_sz);

/* The default options block of e (its options function on an empty section, for p). */
ulStatus ule_engine_defaults(const uleEngine* e, const ulParams* p, void* opts, char* err,
                             size_t err_sz);

/* Runs e (see uleRunFn); opens its module on first use (UL_ERR_BACKEND with the reason if
 * it cannot). info may be NULL. Nullable: opts (the defaults), traj, progress, info, err. */
ulStatus ule_run(const uleEngine* e, const ulParams* p, const void* opts, ulTrajectory* traj,
                 ulProgressFn progress, void* user, ulResult* out, uleInfo* info, char* err,
                 size_t err_sz);

/* ---- shared modules ------------------------------------------------------------------------ */

/* Opens the shared module `file` (a file name such as "libul_bullet.so.0"): from the
 * directories of $UL_MODULE_PATH (colon-separated) if it is set, else from the directory
 * of the library holding this registry and its undulab/ (LIBDIR and LIBDIR/undulab of an
 * install, build/lib of the build tree: so that any program linked against the library,
 * the Python module included, finds the modules of the same build), then lib/ next to
 * the running program, ../lib/undulab/ and ../lib/.
 * global = 1 makes its symbols global (MPI needs that for its own plug-ins). The handle
 * is cached per file: a second call returns the same. NULL on failure with a message
 * naming the file, the places tried and the loader's reason. Thread-safe. Nullable: err. */
void* ule_module_open(const char* file, int global, char* err, size_t err_sz);

/* A program that cannot open modules itself (the static `undulab`, README "Start-up and
 * modules") registers fn: from then on every module open, whatever asks for it (an
 * engine's first use, ule_engine_available, a command module, MPI), calls fn(file, err,
 * err_sz) instead of the loader. fn does not return when it hands the process over (it
 * replaces it with a program that can open modules); when it returns, err says why it
 * could not, and the open fails with that message. NULL: the loader again. Call it at
 * start-up, before any thread. The registry built for static programs (ULE_NO_DLOPEN)
 * has no loader: without fn every open fails. */
typedef void (*uleModuleHandoverFn)(const char* file, char* err, size_t err_sz);
void ule_module_handover(uleModuleHandoverFn fn);

/* The address of symbol in an open module; NULL with a message if it has none. */
void* ule_module_symbol(void* module, const char* file, const char* symbol, char* err,
                        size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_ENGINE_H */
