/* undulab fuzzing: helpers shared by the harnesses and the regression test (fuzz_common.h). */
#include "fuzz_common.h"

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

void ulz_fail_(const char* file, int line, const char* cond, const char* fmt, ...) {
  /* straight to fd 2: a harness may have silenced the stdio stream stderr */
  char buf[4096];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  dprintf(2, "%s:%d: ULZ_CHECK(%s) failed: %s\n", file, line, cond, buf);
  abort();
}

char* ulz_strndup(const uint8_t* data, size_t size) {
  char* s = malloc(size + 1);
  ULZ_CHECK(s != NULL, "out of memory (%zu bytes)", size + 1);
  if (size) memcpy(s, data, size);
  s[size] = '\0';
  return s;
}

int ulz_has_nul(const uint8_t* data, size_t size) { return size > 0 && memchr(data, 0, size) != NULL; }

FILE* ulz_mem_open(ulfMem* m, const uint8_t* data, size_t size) {
  /* fmemopen needs a non-empty buffer: an empty input is a 1-byte buffer read as empty */
  m->buf = ulz_strndup(data, size);
  m->f = fmemopen(m->buf, size ? size : 1, "r");
  ULZ_CHECK(m->f != NULL, "fmemopen: %s", strerror(errno));
  if (size == 0) (void)fgetc(m->f); /* consume the placeholder: the stream is at EOF */
  return m->f;
}

void ulz_mem_close(ulfMem* m) {
  if (m->f) fclose(m->f);
  free(m->buf);
  m->f = NULL;
  m->buf = NULL;
}

int ulz_memfd(const void* data, size_t size, char path[64]) {
  int fd = memfd_create("ulfuzz", MFD_CLOEXEC);
  ULZ_CHECK(fd >= 0, "memfd_create: %s", strerror(errno));
  const char* p = data;
  size_t done = 0;
  while (done < size) {
    ssize_t w = write(fd, p + done, size - done);
    ULZ_CHECK(w > 0, "write to memfd: %s", strerror(errno));
    done += (size_t)w;
  }
  snprintf(path, 64, "/proc/self/fd/%d", fd);
  return fd;
}

void ulz_memfd_close(int fd) {
  if (fd >= 0) close(fd);
}

int ulz_input_status(ulStatus st) {
  return st == UL_OK || st == UL_ERR_PARSE || st == UL_ERR_RANGE;
}

int ulz_huge_range(const char* spec) {
  const char* eq = strchr(spec, '=');
  if (!eq) return 0;
  /* the third ':'-separated token, empty tokens skipped (strtok, as ulw_plan_add_axis) */
  const char* s = eq + 1;
  for (int tok = 0; *s; ++tok) {
    while (*s == ':') ++s;
    if (tok == 2) return strtol(s, NULL, 10) > ULZ_MAX_COUNT;
    while (*s && *s != ':') ++s;
  }
  return 0;
}

/* ---- scenes ------------------------------------------------------------------------- */

int ulz_scenes_equal(const ulsScene* a, const ulsScene* b) {
  const ulParams* p = &a->params;
  const ulParams* q = &b->params;
#define SAME(x)                                              \
  if (memcmp(&p->x, &q->x, sizeof p->x) != 0) {              \
    dprintf(2, "scenes differ: params.%s\n", #x);            \
    return 0;                                                \
  }
  SAME(nlink) SAME(length) SAME(mass) SAME(env) SAME(mu_t) SAME(mu_n) SAME(c_t) SAME(c_n)
  SAME(gravity) SAME(friction_law) SAME(friction_eps) SAME(amplitude) SAME(omega) SAME(phase)
  SAME(inertia) SAME(protocol) SAME(t_start) SAME(t_end) SAME(periodic_tol)
  SAME(periodic_cycles) SAME(max_cycles) SAME(integrator) SAME(rtol) SAME(atol) SAME(sample_dt)
  SAME(max_steps) SAME(cookie)
#undef SAME
  for (int j = 0; j < p->nlink - 1 && j < UL_MAX_JOINTS; ++j) {
    if (memcmp(&p->stiffness[j], &q->stiffness[j], sizeof(double)) != 0 ||
        memcmp(&p->damping[j], &q->damping[j], sizeof(double)) != 0 ||
        memcmp(&p->init_theta[j], &q->init_theta[j], sizeof(double)) != 0) {
      dprintf(2, "scenes differ: joint/link list entry %d\n", j + 1);
      return 0;
    }
  }
  if (strcmp(a->title, b->title) != 0) {
    dprintf(2, "scenes differ: title\n");
    return 0;
  }
  if (a->n_expect != b->n_expect || a->n_tolerance != b->n_tolerance) {
    dprintf(2, "scenes differ: number of [expect] / [tolerance] entries\n");
    return 0;
  }
  for (int i = 0; i < a->n_expect; ++i) {
    if (strcmp(a->expect[i].name, b->expect[i].name) != 0 ||
        memcmp(&a->expect[i].value, &b->expect[i].value, sizeof(double)) != 0) {
      dprintf(2, "scenes differ: [expect] entry %d\n", i);
      return 0;
    }
  }
  for (int i = 0; i < a->n_tolerance; ++i) {
    if (strcmp(a->tolerance[i].name, b->tolerance[i].name) != 0 ||
        memcmp(&a->tolerance[i].value, &b->tolerance[i].value, sizeof(double)) != 0) {
      dprintf(2, "scenes differ: [tolerance] entry %d\n", i);
      return 0;
    }
  }
  /* engine sections ([bullet] ...): the options each engine reads from them */
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    uleOptionsBlock oa, ob;
    memset(&oa, 0, sizeof oa);
    memset(&ob, 0, sizeof ob);
    const ulStatus sa = uls_scene_engine_options(a, e, NULL, &oa, NULL, 0);
    const ulStatus sb = uls_scene_engine_options(b, e, NULL, &ob, NULL, 0);
    if (sa != sb || (sa == UL_OK && memcmp(&oa, &ob, e->options_size) != 0)) {
      dprintf(2, "scenes differ: [%s]\n", e->name);
      return 0;
    }
  }
  return 1;
}

/* uls_scene_write into a malloc'd string. */
static char* write_text(const ulsScene* sc, size_t* len) {
  char* text = NULL;
  size_t n = 0;
  FILE* f = open_memstream(&text, &n);
  ULZ_CHECK(f != NULL, "open_memstream: %s", strerror(errno));
  ulStatus st = uls_scene_write(sc, f);
  ULZ_CHECK(fclose(f) == 0, "open_memstream: close failed");
  ULZ_CHECK(st == UL_OK, "uls_scene_write of a finished scene failed: %s", ul_status_str(st));
  *len = n;
  return text;
}

void ulz_scene_roundtrip(const ulsScene* sc) {
  size_t n1 = 0, n2 = 0;
  char* text1 = write_text(sc, &n1);
  ULZ_CHECK(strlen(text1) == n1, "uls_scene_write wrote a NUL byte");
  ulsScene* back = malloc(sizeof *back);
  ULZ_CHECK(back != NULL, "out of memory");
  char err[1024] = "";
  ulStatus st = uls_scene_parse_string(text1, sc->path, back, err, sizeof err);
  if (st == UL_OK) st = uls_scene_finish(back, err, sizeof err);
  ULZ_CHECK(st == UL_OK, "the written scene does not load back: %s\n--- written:\n%s", err, text1);
  ULZ_CHECK(ulz_scenes_equal(sc, back), "the written scene loads back different\n--- written:\n%s",
            text1);
  char* text2 = write_text(back, &n2);
  ULZ_CHECK(n1 == n2 && memcmp(text1, text2, n1) == 0,
            "a second write differs\n--- first:\n%s\n--- second:\n%s", text1, text2);
  free(text2);
  free(back);
  free(text1);
}
