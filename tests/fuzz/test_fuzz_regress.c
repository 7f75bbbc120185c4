/* test_fuzz_regress: the fuzzers' findings and seed corpora, replayed with the normal
 * compiler in the default ctest suite.
 *
 *   test_fuzz_regress HARNESS...     (scene, set, vary, tolerance, resume, figure, png)
 *
 * For each named harness:
 *   1. every input listed for it in tests/fuzz/regress/MANIFEST goes through the harness
 *      function (the same code the libFuzzer binary runs, with all its ULZ_CHECK rules);
 *      the status must be the expected one and the message must hold the expected text,
 *      so a saved crash now fails cleanly with a status and a message;
 *   2. every file in tests/fuzz/regress/HARNESS/ must be listed in the MANIFEST;
 *   3. every seed of tests/fuzz/corpus/HARNESS/ goes through the harness (no expectation
 *      beyond the harness' own checks).
 * A broken rule aborts (ULZ_CHECK), which ctest reports as a failure.
 *
 * ULZ_VERBOSE=1 prints the status and message of every input.
 *
 * MANIFEST lines: "harness file status message", status one of ok, parse, range, nomem,
 * fail (any failure); message the rest of the line ("-": no check); '#' starts a comment.
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_common.h"
#include "ul_test.h"

typedef struct Harness {
  const char* name;
  ulStatus (*one)(const uint8_t*, size_t, char*, size_t);
} Harness;

static const Harness kHarnesses[] = {
    {"scene", ulz_scene_one},   {"set", ulz_set_one},       {"vary", ulz_vary_one},
    {"tolerance", ulz_tolerance_one}, {"resume", ulz_resume_one}, {"figure", ulz_figure_one},
#ifdef ULZ_WITH_PNG
    {"png", ulz_png_one},
#endif
};
#define N_HARNESSES ((int)(sizeof kHarnesses / sizeof kHarnesses[0]))

static const Harness* find_harness(const char* name) {
  for (int i = 0; i < N_HARNESSES; ++i) {
    if (strcmp(kHarnesses[i].name, name) == 0) return &kHarnesses[i];
  }
  return NULL;
}

static uint8_t* read_all(const char* path, size_t* n) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 4096, len = 0;
  uint8_t* buf = malloc(cap);
  for (;;) {
    if (len == cap) buf = realloc(buf, cap *= 2);
    size_t got = fread(buf + len, 1, cap - len, f);
    len += got;
    if (got == 0) break;
  }
  fclose(f);
  *n = len;
  return buf;
}

static int status_matches(const char* want, ulStatus st) {
  if (strcmp(want, "ok") == 0) return st == UL_OK;
  if (strcmp(want, "parse") == 0) return st == UL_ERR_PARSE;
  if (strcmp(want, "range") == 0) return st == UL_ERR_RANGE;
  if (strcmp(want, "nomem") == 0) return st == UL_ERR_NOMEM;
  if (strcmp(want, "fail") == 0) return st != UL_OK;
  return 0;
}

/* Runs one input; 0 if it could not be read. */
static int run_file(const Harness* h, const char* path, ulStatus* st, char* msg, size_t msg_sz) {
  size_t n = 0;
  uint8_t* data = read_all(path, &n);
  if (!data) return 0;
  msg[0] = '\0';
  *st = h->one(data, n, msg, msg_sz);
  free(data);
  if (getenv("ULZ_VERBOSE")) printf("    %s: %s: %s\n", path, ul_status_str(*st), msg);
  return 1;
}

/* ---- 1 + 2: the MANIFEST --------------------------------------------------------------- */

#define MAX_LISTED 512
static char g_listed[MAX_LISTED][256]; /* "harness/file" of every MANIFEST line */
static int g_nlisted;
static const char* g_harness; /* the harness of the running test */

static void test_manifest(void) {
  char path[1024];
  snprintf(path, sizeof path, "%s/regress/MANIFEST", UL_FUZZ_DIR);
  FILE* f = fopen(path, "r");
  UL_CHECK(f != NULL);
  if (!f) return;
  char line[1024];
  int lineno = 0, ran = 0;
  while (fgets(line, sizeof line, f)) {
    ++lineno;
    line[strcspn(line, "\r\n")] = '\0';
    char* s = line + strspn(line, " \t");
    if (*s == '\0' || *s == '#') continue;
    char hname[64], file[256], want[16];
    int used = 0;
    if (sscanf(s, "%63s %255s %15s %n", hname, file, want, &used) != 3) {
      fprintf(stderr, "    %s:%d: expected 'harness file status message'\n", path, lineno);
      UL_CHECK(0);
      continue;
    }
    const char* expect_msg = s + used;
    if (g_nlisted < MAX_LISTED) {
      snprintf(g_listed[g_nlisted++], sizeof g_listed[0], "%s", file);
    }
    if (strcmp(hname, g_harness) != 0) continue;
    const Harness* h = find_harness(hname);
    if (!h) continue; /* png without libpng */
    char fpath[1400], msg[2048];
    snprintf(fpath, sizeof fpath, "%s/regress/%s", UL_FUZZ_DIR, file);
    ulStatus st = UL_OK;
    int ok = run_file(h, fpath, &st, msg, sizeof msg);
    if (!ok) fprintf(stderr, "    %s: cannot read\n", fpath);
    UL_CHECK(ok);
    if (!ok) continue;
    ++ran;
    int st_ok = status_matches(want, st);
    int msg_ok = strcmp(expect_msg, "-") == 0 || strstr(msg, expect_msg) != NULL;
    if (!st_ok || !msg_ok) {
      fprintf(stderr, "    %s: status %s, message '%s'; expected %s with '%s'\n", file,
              ul_status_str(st), msg, want, expect_msg);
    }
    UL_CHECK(st_ok);
    UL_CHECK(msg_ok);
    if (st != UL_OK) UL_CHECK(msg[0] != '\0');
  }
  fclose(f);
  printf("  %s: %d saved inputs replayed\n", g_harness, ran);
}

static void test_every_regression_listed(void) {
  char dir[1024];
  snprintf(dir, sizeof dir, "%s/regress/%s", UL_FUZZ_DIR, g_harness);
  DIR* d = opendir(dir);
  if (!d) return; /* no findings for this harness */
  struct dirent* e;
  while ((e = readdir(d)) != NULL) {
    if (e->d_name[0] == '.') continue;
    char rel[600];
    snprintf(rel, sizeof rel, "%s/%s", g_harness, e->d_name);
    int found = 0;
    for (int i = 0; i < g_nlisted; ++i) found |= strcmp(g_listed[i], rel) == 0;
    if (!found) fprintf(stderr, "    regress/%s is not in regress/MANIFEST\n", rel);
    UL_CHECK(found);
  }
  closedir(d);
}

/* ---- 3: the seed corpus ------------------------------------------------------------------ */

static void test_corpus(void) {
  const Harness* h = find_harness(g_harness);
  if (!h) return;
  char dir[1024];
  snprintf(dir, sizeof dir, "%s/corpus/%s", UL_FUZZ_DIR, g_harness);
  DIR* d = opendir(dir);
  UL_CHECK(d != NULL);
  if (!d) return;
  int n = 0;
  struct dirent* e;
  while ((e = readdir(d)) != NULL) {
    if (e->d_name[0] == '.') continue;
    char path[1400], msg[2048];
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    ulStatus st = UL_OK;
    UL_CHECK(run_file(h, path, &st, msg, sizeof msg));
    ++n;
  }
  closedir(d);
  UL_CHECK(n > 0);
  printf("  %s: %d seeds replayed\n", g_harness, n);
}

int main(int argc, char** argv) {
  ul_test_init(1, argv);
  for (int i = 1; i < argc; ++i) {
    g_harness = argv[i];
    if (!find_harness(argv[i]) && strcmp(argv[i], "png") != 0) {
      fprintf(stderr, "unknown harness '%s'\n", argv[i]);
      return 1;
    }
    g_nlisted = 0;
    UL_RUN(test_manifest);
    UL_RUN(test_every_regression_listed);
    UL_RUN(test_corpus);
  }
  return ul_test_finish();
}
