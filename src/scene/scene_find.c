/* Shipped scenes: where the scene files that come with undulab are, and scene arguments
 * given by name ("corn_snake" for .../scenes/corn_snake.ini), for every program that
 * takes a scene (the undulab command, the Python module, programs built against the
 * library).
 *
 * The directory is found at run time relative to this library (dladdr), never from a
 * path compiled in: an install keeps the scenes in DATADIR/undulab/scenes
 * (UL_REL_LIB_TO_SCENES from LIBDIR, e.g. ../share/undulab/scenes), and the build tree
 * mirrors that layout with build/share/undulab/scenes, a link to scenes/ of the source
 * tree. $UL_SCENE_PATH (colon-separated directories) replaces the search.
 * Compiled with ULS_NO_DLADDR into the static `undulab` front end, which has no dladdr:
 * there the code is in the program itself, and the scenes are found relative to it
 * (/proc/self/exe: BINDIR/UL_REL_BIN_TO_SCENES of an install, build/share/undulab/scenes),
 * the same directory the library finds.
 */
#define _GNU_SOURCE /* dladdr */
#include "ul/scene.h"

#include <dirent.h>
#ifndef ULS_NO_DLADDR
#include <dlfcn.h>
#endif
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef UL_REL_LIB_TO_SCENES
#define UL_REL_LIB_TO_SCENES "../share/undulab/scenes"
#endif
#ifndef UL_REL_BIN_TO_SCENES
#define UL_REL_BIN_TO_SCENES "../share/undulab/scenes"
#endif

#ifdef ULS_NO_DLADDR
#include <unistd.h>

/* The file holding this code: the program itself. 0 if unknown. */
static int code_file(char* out, size_t sz) {
  const ssize_t n = readlink("/proc/self/exe", out, sz - 1);
  if (n <= 0) return 0;
  out[n] = '\0';
  return out[0] == '/';
}
#define UL_REL_CODE_TO_SCENES UL_REL_BIN_TO_SCENES
#else
/* an address inside this library, for dladdr */
static const char kAnchor = 0;

/* The file holding this code: this library (or the program it is linked into). 0 if
 * unknown. */
static int code_file(char* out, size_t sz) {
  Dl_info info;
  memset(&info, 0, sizeof info);
  if (!dladdr(&kAnchor, &info) || !info.dli_fname || info.dli_fname[0] != '/') return 0;
  snprintf(out, sz, "%s", info.dli_fname);
  return 1;
}
#define UL_REL_CODE_TO_SCENES UL_REL_LIB_TO_SCENES
#endif

static int is_dir(const char* path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static int is_file(const char* path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* Appends dir (made absolute and canonical if it exists) to dirs unless present. */
static void add_dir(char (*dirs)[ULS_PATH_MAX], int* n, int max, const char* dir) {
  char canon[PATH_MAX];
  if (*n >= max || !dir[0]) return;
  if (!realpath(dir, canon)) snprintf(canon, sizeof canon, "%s", dir);
  const size_t len = strlen(canon);
  if (len >= ULS_PATH_MAX) return;
  for (int i = 0; i < *n; ++i) {
    if (strcmp(dirs[i], canon) == 0) return;
  }
  memcpy(dirs[(*n)++], canon, len + 1);
}

int uls_scene_dirs(char (*dirs)[ULS_PATH_MAX], int max) {
  int n = 0;
  const char* env = getenv("UL_SCENE_PATH");
  if (env) {
    const char* s = env;
    while (*s) {
      const char* c = strchr(s, ':');
      size_t len = c ? (size_t)(c - s) : strlen(s);
      char dir[ULS_PATH_MAX];
      if (len > 0 && len < sizeof dir) {
        memcpy(dir, s, len);
        dir[len] = '\0';
        add_dir(dirs, &n, max, dir);
      }
      if (!c) break;
      s = c + 1;
    }
    return n;
  }
  /* relative to the file holding this code: LIBDIR of an install or build/lib (the
     library), BINDIR or build/ (the static program) */
  char base[PATH_MAX];
  if (code_file(base, sizeof base)) {
    char dir[PATH_MAX + 64];
    char* slash = strrchr(base, '/');
    if (slash) *slash = '\0';
    static const char* const kRel[] = {UL_REL_CODE_TO_SCENES, "../share/undulab/scenes",
                                       "share/undulab/scenes"};
    for (size_t i = 0; i < sizeof kRel / sizeof kRel[0]; ++i) {
      snprintf(dir, sizeof dir, "%s/%s", base, kRel[i]);
      if (is_dir(dir)) add_dir(dirs, &n, max, dir);
    }
  }
  return n;
}

const char* uls_scenes_dir(char* out, size_t out_sz) {
  char dirs[4][ULS_PATH_MAX];
  const int n = uls_scene_dirs(dirs, 4);
  if (!out || out_sz == 0) return "";
  out[0] = '\0';
  for (int i = 0; i < n; ++i) {
    if (is_dir(dirs[i])) {
      snprintf(out, out_sz, "%s", dirs[i]);
      break;
    }
  }
  return out;
}

/* 1 if arg is a name to look up among the shipped scenes: no '/', not a file here. */
static int is_bare_name(const char* arg) {
  struct stat st;
  return arg && arg[0] && !strchr(arg, '/') && stat(arg, &st) != 0;
}

static int ends_with(const char* s, const char* tail) {
  size_t n = strlen(s), m = strlen(tail);
  return n >= m && strcmp(s + n - m, tail) == 0;
}

ulStatus uls_scene_locate(const char* arg, char* path, size_t path_sz) {
  if (!path || path_sz == 0) return UL_ERR_ARG;
  path[0] = '\0';
  if (!arg) return UL_OK;
  if (is_bare_name(arg)) {
    char dirs[8][ULS_PATH_MAX];
    const int n = uls_scene_dirs(dirs, 8);
    for (int i = 0; i < n; ++i) {
      char cand[2 * ULS_PATH_MAX];
      int w = snprintf(cand, sizeof cand, "%s/%s", dirs[i], arg);
      if (w > 0 && (size_t)w < sizeof cand && !is_file(cand) && !ends_with(arg, ".ini")) {
        w = snprintf(cand, sizeof cand, "%s/%s.ini", dirs[i], arg);
      }
      if (w > 0 && (size_t)w < sizeof cand && is_file(cand)) {
        if (strlen(cand) >= path_sz) return UL_ERR_RANGE;
        snprintf(path, path_sz, "%s", cand);
        return UL_OK;
      }
    }
  }
  if (strlen(arg) >= path_sz) return UL_ERR_RANGE;
  snprintf(path, path_sz, "%s", arg);
  return UL_OK;
}

static int name_cmp(const void* a, const void* b) {
  return strcmp((const char*)a, (const char*)b);
}

size_t uls_scene_names(char* out, size_t out_sz) {
  char dir[ULS_PATH_MAX];
  char names[64][ULS_NAME_MAX];
  int n = 0;
  if (out && out_sz) out[0] = '\0';
  uls_scenes_dir(dir, sizeof dir);
  DIR* d = dir[0] ? opendir(dir) : NULL;
  if (!d) return 0;
  struct dirent* e;
  while ((e = readdir(d)) != NULL && n < 64) {
    size_t len = strlen(e->d_name);
    if (len <= 4 || len - 4 >= ULS_NAME_MAX || !ends_with(e->d_name, ".ini")) continue;
    memcpy(names[n], e->d_name, len - 4);
    names[n][len - 4] = '\0';
    ++n;
  }
  closedir(d);
  qsort(names, (size_t)n, sizeof names[0], name_cmp);
  size_t used = 0;
  for (int i = 0; out && i < n && used < out_sz; ++i) {
    int w = snprintf(out + used, out_sz - used, "%s%s", i ? ", " : "", names[i]);
    if (w < 0) break;
    used += (size_t)w < out_sz - used ? (size_t)w : out_sz - used - 1;
  }
  return (size_t)n;
}

ulStatus uls_scene_open(const char* scene, const char* const* sets, int nsets, int finish,
                        ulsScene* out, char* err, size_t err_sz) {
  char path[sizeof out->path];
  if (uls_scene_locate(scene, path, sizeof path) != UL_OK) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "scene path too long: '%.64s...'", scene);
  }
  ulStatus st = uls_scene_load(scene ? path : NULL, out, err, err_sz);
  if (st == UL_ERR_IO && is_bare_name(scene) && err && err_sz) {
    /* a bare name that is neither a file here nor a shipped scene: say what is shipped */
    char names[1024];
    if (uls_scene_names(names, sizeof names) > 0) {
      size_t len = strlen(err);
      if (len < err_sz) {
        snprintf(err + len, err_sz - len, " (and no shipped scene of that name: %s)", names);
      }
    }
  }
  for (int i = 0; st == UL_OK && i < nsets; ++i) st = uls_scene_set(out, sets[i], err, err_sz);
  if (st == UL_OK && finish) st = uls_scene_finish(out, err, err_sz);
  return st;
}
