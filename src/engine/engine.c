/* undulab engines: registry look-ups, section keys, running an engine, and the loader
 * of shared modules (ul/engine.h). The table itself is registry.c.
 *
 * Compiled twice: into libul_engine.so with the loader (dlopen), and with ULE_NO_DLOPEN
 * into the static `undulab` front end, which has no loader (no dlopen or dladdr in a
 * static program): there every module open goes to the hand-over function the program
 * registered (ule_module_handover), which runs the full program instead.
 */
#define _GNU_SOURCE /* dladdr */
#include "ul/engine.h"

#ifndef ULE_NO_DLOPEN
#include <dlfcn.h>
#endif
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "engine_internal.h"

/* ---- registry ---------------------------------------------------------------------- */

int ule_engine_count(void) { return ule_registry_count; }

const uleEngine* ule_engine_at(int i) {
  return (i >= 0 && i < ule_registry_count) ? ule_registry[i] : NULL;
}

const uleEngine* ule_engine_find(const char* name) {
  if (!name) return NULL;
  for (int i = 0; i < ule_registry_count; ++i) {
    if (strcmp(ule_registry[i]->name, name) == 0) return ule_registry[i];
  }
  return NULL;
}

int ule_engine_index(const uleEngine* e) {
  for (int i = 0; i < ule_registry_count; ++i) {
    if (ule_registry[i] == e) return i;
  }
  return -1;
}

static const uleKey* find_key(const uleEngine* e, const char* name) {
  for (int k = 0; name && k < e->n_keys; ++k) {
    if (strcmp(e->keys[k].name, name) == 0) return &e->keys[k];
  }
  return NULL;
}

static void append(char* out, size_t out_sz, size_t* n, const char* a, const char* b,
                   const char* c) {
  if (*n >= out_sz) return;
  int w = snprintf(out + *n, out_sz - *n, "%s%s%s%s", *n ? ", " : "", a, b, c);
  if (w > 0) *n += (size_t)w < out_sz - *n ? (size_t)w : out_sz - *n - 1;
}

void ule_engine_names(int variants, char* out, size_t out_sz) {
  size_t n = 0;
  if (out_sz == 0) return;
  out[0] = '\0';
  for (int i = 0; i < ule_registry_count; ++i) {
    const uleEngine* e = ule_registry[i];
    append(out, out_sz, &n, e->name, "", "");
    const uleKey* vk = variants ? find_key(e, e->variant_key) : NULL;
    for (int c = 0; vk && vk->choices && vk->choices[c]; ++c) {
      append(out, out_sz, &n, e->name, ":", vk->choices[c]);
    }
  }
}

ulStatus ule_spec_parse(const char* spec, const uleEngine** e, char* variant, size_t variant_sz,
                        char* err, size_t err_sz) {
  char names[512];
  if (variant && variant_sz) variant[0] = '\0';
  *e = NULL;
  const char* colon = spec ? strchr(spec, ':') : NULL;
  size_t len = spec ? (colon ? (size_t)(colon - spec) : strlen(spec)) : 0;
  char name[ULE_NAME_MAX];
  const uleEngine* found = NULL;
  if (len > 0 && len < sizeof name) {
    memcpy(name, spec, len);
    name[len] = '\0';
    found = ule_engine_find(name);
  }
  if (found && colon) {
    const uleKey* vk = find_key(found, found->variant_key);
    int ok = 0;
    for (int c = 0; vk && vk->type == ULE_KEY_ENUM && vk->choices[c]; ++c) {
      if (strcmp(vk->choices[c], colon + 1) == 0) ok = 1;
    }
    if (!ok || strlen(colon + 1) >= variant_sz) found = NULL;
  }
  if (!found) {
    ule_engine_names(1, names, sizeof names);
    return ul_fail(UL_ERR_RANGE, err, err_sz, "unknown engine '%s' (available: %s)",
                   spec ? spec : "", names);
  }
  if (colon && variant) snprintf(variant, variant_sz, "%s", colon + 1);
  *e = found;
  return UL_OK;
}

/* ---- section keys ------------------------------------------------------------------------ */

const uleOption* ule_option_find(const uleOption* o, int n, const char* key) {
  const uleOption* found = NULL;
  for (int i = 0; o && key && i < n; ++i) {
    if (strcmp(o[i].key, key) == 0) found = &o[i];
  }
  return found;
}

double ule_option_number(const uleOption* o, int n, const char* key, double fallback) {
  const uleOption* op = ule_option_find(o, n, key);
  return op ? strtod(op->value, NULL) : fallback;
}

int ule_option_choice(const uleKey* k, const uleOption* o, int n, int fallback) {
  const uleOption* op = ule_option_find(o, n, k->name);
  for (int c = 0; op && k->choices && k->choices[c]; ++c) {
    if (strcmp(k->choices[c], op->value) == 0) return c;
  }
  return fallback;
}

/* ---- modules -------------------------------------------------------------------------------- */

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static uleRunFn g_run[ULE_MAX_ENGINES]; /* resolved entry points, by registry index */
static uleModuleHandoverFn g_handover;  /* set once at start-up (ule_module_handover) */

void ule_module_handover(uleModuleHandoverFn fn) { g_handover = fn; }

#ifndef ULE_NO_DLOPEN
#define MAX_MODULES 16

typedef struct Module {
  char file[128];
  void* handle;
} Module;

static Module g_modules[MAX_MODULES];
static int g_nmodules;


/* The directory of the running program ("" if unknown). */
static void exe_dir(char* out, size_t sz) {
  out[0] = '\0';
  ssize_t n = readlink("/proc/self/exe", out, sz - 1);
  if (n <= 0) {
    out[0] = '\0';
    return;
  }
  out[n] = '\0';
  char* slash = strrchr(out, '/');
  if (slash) {
    *slash = '\0';
  } else {
    out[0] = '\0';
  }
}

/* an address inside this library, for dladdr */
static const char kAnchor = 0;

/* The directory of the file holding this code ("" if unknown): LIBDIR of an install or
 * build/lib for the shared library, the program's directory if linked in statically. */
static void code_dir(char* out, size_t sz) {
  Dl_info info;
  memset(&info, 0, sizeof info);
  out[0] = '\0';
  if (!dladdr(&kAnchor, &info) || !info.dli_fname || info.dli_fname[0] != '/') {
    return;
  }
  snprintf(out, sz, "%s", info.dli_fname);
  char* slash = strrchr(out, '/');
  if (slash) {
    *slash = '\0';
  } else {
    out[0] = '\0';
  }
}

#ifndef UL_REL_BIN_TO_LIB
#define UL_REL_BIN_TO_LIB "../lib" /* LIBDIR relative to BINDIR of an install */
#endif

/* The directories searched without $UL_MODULE_PATH, in order, canonical and each once:
 * next to this library (LIBDIR and LIBDIR/undulab of an install, build/lib), then
 * relative to the program (lib/ next to it, then BINDIR/../lib/undulab and ../lib).
 * Returns how many. */
static int module_dirs(char (*dirs)[PATH_MAX], int max) {
  char code[PATH_MAX], exe[PATH_MAX], cand[PATH_MAX + 64];
  int n = 0;
  code_dir(code, sizeof code);
  exe_dir(exe, sizeof exe);
  const char* const kCode[] = {"", "/undulab"};
  const char* const kExe[] = {"/lib", "/" UL_REL_BIN_TO_LIB "/undulab", "/" UL_REL_BIN_TO_LIB};
  for (int pass = 0; pass < 2; ++pass) {
    const char* base = pass == 0 ? code : exe;
    const char* const* rel = pass == 0 ? kCode : kExe;
    const int nrel = pass == 0 ? 2 : 3;
    for (int i = 0; base[0] && i < nrel && n < max; ++i) {
      snprintf(cand, sizeof cand, "%s%s", base, rel[i]);
      char canon[PATH_MAX];
      if (!realpath(cand, canon)) continue; /* no such directory */
      int dup = 0;
      for (int k = 0; k < n; ++k) dup |= strcmp(dirs[k], canon) == 0;
      if (!dup) snprintf(dirs[n++], PATH_MAX, "%s", canon);
    }
  }
  return n;
}

/* Tries dir/file; on failure appends the loader's reason to why. */
static void* try_open(const char* dir, const char* file, int flags, char* tried, size_t tried_sz,
                      char* why, size_t why_sz) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", dir, file);
  size_t n = strlen(tried);
  snprintf(tried + n, tried_sz - n, "%s%s", n ? ", " : "", dir);
  if (access(path, F_OK) != 0) return NULL;
  void* h = dlopen(path, flags);
  if (!h) {
    const char* e = dlerror();
    snprintf(why, why_sz, "%s", e ? e : "unknown error");
  }
  return h;
}

#endif /* !ULE_NO_DLOPEN */

void* ule_module_open(const char* file, int global, char* err, size_t err_sz) {
  if (!file) {
    ul_fail(UL_ERR_ARG, err, err_sz, "no module file given");
    return NULL;
  }
  if (g_handover) {
    char why[1024] = "";
    g_handover(file, why, sizeof why); /* returns only if it could not hand over */
    ul_fail(UL_ERR_BACKEND, err, err_sz, "module %s: %s", file, why[0] ? why : "cannot hand over");
    return NULL;
  }
#ifdef ULE_NO_DLOPEN
  (void)global;
  ul_fail(UL_ERR_BACKEND, err, err_sz, "module %s: this program is linked statically and opens no modules",
          file);
  return NULL;
#else
  pthread_mutex_lock(&g_lock);
  for (int i = 0; i < g_nmodules; ++i) {
    if (strcmp(g_modules[i].file, file) == 0) {
      void* h = g_modules[i].handle;
      pthread_mutex_unlock(&g_lock);
      return h;
    }
  }
  const int flags = RTLD_NOW | (global ? RTLD_GLOBAL : RTLD_LOCAL);
  char tried[2048] = "", why[1024] = "";
  void* h = NULL;
  const char* env = getenv("UL_MODULE_PATH");
  if (env) {
    const char* s = env;
    while (!h && *s) {
      const char* c = strchr(s, ':');
      size_t len = c ? (size_t)(c - s) : strlen(s);
      char dir[2048];
      if (len > 0 && len < sizeof dir) {
        memcpy(dir, s, len);
        dir[len] = '\0';
        h = try_open(dir, file, flags, tried, sizeof tried, why, sizeof why);
      }
      if (!c) break;
      s = c + 1;
    }
  } else {
    static char dirs[8][PATH_MAX]; /* under g_lock */
    const int n = module_dirs(dirs, 8);
    for (int i = 0; !h && i < n; ++i) h = try_open(dirs[i], file, flags, tried, sizeof tried, why, sizeof why);
  }
  if (h && g_nmodules < MAX_MODULES) {
    snprintf(g_modules[g_nmodules].file, sizeof g_modules[g_nmodules].file, "%s", file);
    g_modules[g_nmodules].handle = h;
    g_nmodules++;
  }
  pthread_mutex_unlock(&g_lock);
  if (!h) {
    if (why[0]) {
      ul_fail(UL_ERR_BACKEND, err, err_sz, "module %s does not load: %s", file, why);
    } else {
      ul_fail(UL_ERR_BACKEND, err, err_sz, "module %s not found (looked in %s%s)", file,
              tried[0] ? tried : "no directory", env ? ", from UL_MODULE_PATH" : "");
    }
  }
  return h;
#endif /* ULE_NO_DLOPEN */
}

void* ule_module_symbol(void* module, const char* file, const char* symbol, char* err,
                        size_t err_sz) {
#ifdef ULE_NO_DLOPEN
  void* p = NULL; /* no module is ever open */
  (void)module;
#else
  void* p = module ? dlsym(module, symbol) : NULL;
#endif
  if (!p) ul_fail(UL_ERR_BACKEND, err, err_sz, "module %s has no %s", file ? file : "?", symbol);
  return p;
}

/* The run function of e, opening its module on first use. */
static uleRunFn resolve(const uleEngine* e, char* err, size_t err_sz) {
  if (e->missing) {
    ul_fail(UL_ERR_BACKEND, err, err_sz, "%s", e->missing);
    return NULL;
  }
  if (e->run) return e->run;
  const int i = ule_engine_index(e);
  if (i < 0 || i >= ULE_MAX_ENGINES || !e->module || !e->symbol) {
    ul_fail(UL_ERR_ARG, err, err_sz, "engine %s: no run function", e->name);
    return NULL;
  }
  pthread_mutex_lock(&g_lock);
  uleRunFn fn = g_run[i];
  pthread_mutex_unlock(&g_lock);
  if (fn) return fn;
  void* h = ule_module_open(e->module, 0, err, err_sz);
  if (!h) return NULL;
  void* sym = ule_module_symbol(h, e->module, e->symbol, err, err_sz);
  if (!sym) return NULL;
  memcpy(&fn, &sym, sizeof fn); /* dlsym returns data pointers; POSIX allows this */
  pthread_mutex_lock(&g_lock);
  g_run[i] = fn;
  pthread_mutex_unlock(&g_lock);
  return fn;
}

int ule_engine_available(const uleEngine* e, char* why, size_t why_sz) {
  if (!e) return 0;
  return resolve(e, why, why_sz) != NULL;
}

ulStatus ule_engine_defaults(const uleEngine* e, const ulParams* p, void* opts, char* err,
                             size_t err_sz) {
  if (e->options_size > ULE_OPTIONS_MAX) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "engine %s: options block too large", e->name);
  }
  memset(opts, 0, e->options_size);
  return e->options ? e->options(p, NULL, 0, opts, err, err_sz) : UL_OK;
}

ulStatus ule_run(const uleEngine* e, const ulParams* p, const void* opts, ulTrajectory* traj,
                 ulProgressFn progress, void* user, ulResult* out, uleInfo* info, char* err,
                 size_t err_sz) {
  if (!e || !p || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "ule_run: NULL argument");
  uleInfo scratch;
  if (!info) info = &scratch;
  memset(info, 0, sizeof *info);
  memset(out, 0, sizeof *out);
  uleRunFn fn = resolve(e, err, err_sz);
  if (!fn) return UL_ERR_BACKEND;
  uleOptionsBlock defaults;
  if (!opts && e->options_size > 0) {
    ulStatus st = ule_engine_defaults(e, p, &defaults, err, err_sz);
    if (st != UL_OK) return st;
    opts = &defaults;
  }
  return fn(p, opts, traj, progress, user, out, info, err, err_sz);
}
