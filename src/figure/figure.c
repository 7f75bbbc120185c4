/* undulab figures (ul/figure.h): presets, the sweep of each panel, reading the plotted
 * metric back from a sweep CSV, the list of presets, and the benchmark of a whole
 * study. The drawing is plot.c, the caption caption.c, curves curve.c, file metadata
 * meta.c.
 */
#include "ul/figure.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <dirent.h>

/* ---- presets ------------------------------------------------------------------------- */

static char* trim(char* s) {
  while (*s == ' ' || *s == '\t') ++s;
  size_t n = strlen(s);
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\n' || s[n - 1] == '\r')) {
    s[--n] = '\0';
  }
  return s;
}

static int copy_txt(char* dst, size_t sz, const char* src) {
  if (strlen(src) >= sz) return 0;
  strcpy(dst, src);
  return 1;
}

/* Reads a preset: INI-like, [figure], [legend], [panel] sections; repeated keys
 * (set, vary, names) append. Comments: ';' or '#' at the start, " ;" inline. */
ulStatus ulf_preset_load(const char* path, ulfPreset* p, char* err, size_t err_sz) {
  memset(p, 0, sizeof *p);
  p->yscale = 1.0;
  copy_txt(p->path, sizeof p->path, path);
  FILE* f = fopen(path, "r");
  if (!f) return ul_fail(UL_ERR_IO, err, err_sz, "%s: %s", path, strerror(errno));
  char line[1024];
  int lineno = 0;
  ulStatus rc = UL_OK;
  enum { NONE, FIGURE, LEGEND, PANEL } sec = NONE;
  while (fgets(line, sizeof line, f)) {
    ++lineno;
    char* cm = strstr(line, " ;");
    if (cm) *cm = '\0';
    char* s = trim(line);
    if (*s == '\0' || *s == ';' || *s == '#') continue;
#define BAD(...)                                         \
  do {                                                   \
    char msg_[512];                                      \
    snprintf(msg_, sizeof msg_, __VA_ARGS__);            \
    rc = ul_fail(UL_ERR_PARSE, err, err_sz, "%s:%d: %s", path, lineno, msg_); \
    goto done;                                           \
  } while (0)
    if (*s == '[') {
      if (strcmp(s, "[figure]") == 0) {
        sec = FIGURE;
      } else if (strcmp(s, "[legend]") == 0) {
        sec = LEGEND;
      } else if (strcmp(s, "[panel]") == 0) {
        if (p->npanels == ULF_MAX_PANELS) BAD("at most %d panels", ULF_MAX_PANELS);
        sec = PANEL;
        p->npanels++;
      } else {
        BAD("unknown section %s (figure, legend, panel)", s);
      }
      continue;
    }
    char* eq = strchr(s, '=');
    if (!eq) BAD("expected key = value");
    *eq = '\0';
    char* k = trim(s);
    char* v = trim(eq + 1);
    if (*v == '\0') BAD("%s: empty value", k);
    int ok = 1;
    if (sec == FIGURE) {
      if (strcmp(k, "title") == 0) ok = copy_txt(p->title, sizeof p->title, v);
      else if (strcmp(k, "metric") == 0) ok = copy_txt(p->metric, sizeof p->metric, v);
      else if (strcmp(k, "ylabel") == 0) ok = copy_txt(p->ylabel, sizeof p->ylabel, v);
      else if (strcmp(k, "study") == 0) ok = copy_txt(p->study, sizeof p->study, v);
      else if (strcmp(k, "scene") == 0) ok = copy_txt(p->scene, sizeof p->scene, v);
      else if (strcmp(k, "yscale") == 0) ok = sscanf(v, "%lf", &p->yscale) == 1;
      else if (strcmp(k, "set") == 0) {
        if (p->nsets == ULF_MAX_SETS) BAD("too many set lines");
        ok = copy_txt(p->sets[p->nsets++], ULF_TXT, v);
      } else BAD("unknown key %s in [figure] (title, metric, ylabel, yscale, study, scene, set)", k);
    } else if (sec == LEGEND) {
      if (strcmp(k, "vary") == 0) {
        if (p->nlegend == ULF_MAX_LEGEND_AXES) BAD("at most %d legend axes", ULF_MAX_LEGEND_AXES);
        ok = copy_txt(p->legend[p->nlegend++].vary, ULF_TXT, v);
      } else if (strcmp(k, "names") == 0) {
        if (p->nlegend == 0) BAD("names before any vary");
        ulfLegendAxis* a = &p->legend[p->nlegend - 1];
        char* save = NULL;
        for (char* t = strtok_r(v, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
          if (a->nnames == ULF_MAX_NAMES) BAD("too many names");
          if (!copy_txt(a->names[a->nnames++], 64, trim(t))) BAD("name too long");
        }
      } else if (strcmp(k, "label") == 0) {
        if (p->nlegend == 0) BAD("label before any vary");
        ok = copy_txt(p->legend[p->nlegend - 1].label, ULF_TXT, v);
      } else BAD("unknown key %s in [legend] (vary, names, label)", k);
    } else if (sec == PANEL) {
      ulfPanel* pn = &p->panels[p->npanels - 1];
      if (strcmp(k, "label") == 0) ok = copy_txt(pn->label, sizeof pn->label, v);
      else if (strcmp(k, "title") == 0) ok = copy_txt(pn->title, sizeof pn->title, v);
      else if (strcmp(k, "x") == 0) ok = copy_txt(pn->x, sizeof pn->x, v);
      else if (strcmp(k, "xlabel") == 0) ok = copy_txt(pn->xlabel, sizeof pn->xlabel, v);
      else if (strcmp(k, "yrange") == 0) {
        char tail = 0;
        ok = sscanf(v, "%lf:%lf%c", &pn->ylo, &pn->yhi, &tail) == 2 && isfinite(pn->ylo) &&
             isfinite(pn->yhi);
        if (ok && !(pn->ylo < pn->yhi)) BAD("yrange = %s: needs LOW:HIGH with LOW < HIGH", v);
      } else if (strcmp(k, "yaxis") == 0) {
        if (strcmp(v, "linear") == 0) pn->yaxis = ULF_Y_LINEAR;
        else if (strcmp(v, "log") == 0) pn->yaxis = ULF_Y_LOG;
        else BAD("yaxis = %s: must be linear or log", v);
      }
      else if (strcmp(k, "set") == 0) {
        if (pn->nsets == ULF_MAX_SETS) BAD("too many set lines");
        ok = copy_txt(pn->sets[pn->nsets++], ULF_TXT, v);
      } else BAD("unknown key %s in [panel] (label, title, set, x, xlabel, yrange, yaxis)", k);
    } else {
      BAD("key outside a section");
    }
    if (!ok) BAD("%s = %s: value too long or not a number", k, v);
#undef BAD
  }
  if (p->metric[0] == '\0') copy_txt(p->metric, sizeof p->metric, "cot");
  if (p->study[0] == '\0') {
    rc = ul_fail(UL_ERR_PARSE, err, err_sz, "%s: [figure] study is missing", path);
  } else if (p->npanels == 0) {
    rc = ul_fail(UL_ERR_PARSE, err, err_sz, "%s: no [panel]", path);
  }
  for (int i = 0; rc == UL_OK && i < p->npanels; ++i) {
    if (p->panels[i].x[0] == '\0') {
      rc = ul_fail(UL_ERR_PARSE, err, err_sz, "%s: panel %d has no x", path, i + 1);
    } else if (p->panels[i].yaxis == ULF_Y_LOG && p->panels[i].ylo < p->panels[i].yhi &&
               p->panels[i].ylo <= 0) {
      rc = ul_fail(UL_ERR_PARSE, err, err_sz, "%s: panel %d: yaxis = log needs yrange > 0",
                   path, i + 1);
    }
    if (p->panels[i].label[0] == '\0') snprintf(p->panels[i].label, 8, "%c", 'a' + i);
  }
done:
  fclose(f);
  return rc;
}

/* ---- plans of a panel ---------------------------------------------------------------------- */

/* "KEY=lo:hi:n[:spacing]" with n replaced. */
static int x_with_count(const char* x, int n, char* out, size_t sz) {
  const char* eq = strchr(x, '=');
  if (!eq) return 0;
  char buf[ULF_TXT];
  if (!copy_txt(buf, sizeof buf, eq + 1)) return 0;
  char* parts[4] = {0};
  int np = 0;
  char* save = NULL;
  for (char* t = strtok_r(buf, ":", &save); t && np < 4; t = strtok_r(NULL, ":", &save)) {
    parts[np++] = t;
  }
  if (np < 3) return 0;
  int w = snprintf(out, sz, "%.*s=%s:%s:%d%s%s", (int)(eq - x), x, parts[0], parts[1], n,
                   np == 4 ? ":" : "", np == 4 ? parts[3] : "");
  return w > 0 && (size_t)w < sz;
}

/* Base scene + figure sets + panel sets + the program's sets; axes: legend..., x. */
ulStatus ulf_panel_plan(const ulfPreset* p, const ulfPanel* pn, const ulfArgs* a,
                        const uleEngine* engine, int overlay, ulwPlan* plan, char* err,
                        size_t err_sz) {
  char msg[1024] = "";
  ulsScene* base = malloc(sizeof *base);
  if (!base) return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  char scene_path[1024] = "";
  if (p->scene[0]) {
    if (p->scene[0] == '/') {
      snprintf(scene_path, sizeof scene_path, "%s", p->scene);
    } else {
      snprintf(scene_path, sizeof scene_path, "%s/%s", a->scenes_dir, p->scene);
    }
  }
  ulStatus st = uls_scene_load(scene_path[0] ? scene_path : NULL, base, msg, sizeof msg);
  for (int i = 0; st == UL_OK && i < p->nsets; ++i) st = uls_scene_set(base, p->sets[i], msg, sizeof msg);
  for (int i = 0; st == UL_OK && i < pn->nsets; ++i) st = uls_scene_set(base, pn->sets[i], msg, sizeof msg);
  for (int i = 0; st == UL_OK && i < a->nsets; ++i) st = uls_scene_set(base, a->sets[i], msg, sizeof msg);
  if (st != UL_OK) {
    free(base);
    return ul_fail(st, err, err_sz, "%s: panel %s: %s", p->path, pn->label, msg);
  }
  ulw_plan_init(plan, base);
  free(base);
  for (int i = 0; st == UL_OK && i < p->nlegend; ++i) {
    st = ulw_plan_add_axis(plan, p->legend[i].vary, 0, msg, sizeof msg);
  }
  char x[ULF_TXT];
  const int nx = overlay ? a->overlay_points : a->points;
  if (st == UL_OK) {
    if (nx > 0) {
      if (!x_with_count(pn->x, nx, x, sizeof x)) {
        ulw_plan_destroy(plan);
        return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: panel %s: x = %s is not KEY=start:stop:count",
                       p->path, pn->label, pn->x);
      }
    } else {
      copy_txt(x, sizeof x, pn->x);
    }
    st = ulw_plan_add_axis(plan, x, 0, msg, sizeof msg);
  }
  if (st == UL_OK && engine) st = ulw_plan_engines(plan, engine->name, msg, sizeof msg);
  if (st == UL_OK) st = ulw_plan_check(plan, msg, sizeof msg);
  if (st != UL_OK) {
    ulw_plan_destroy(plan);
    return ul_fail(st, err, err_sz, "%s: panel %s: %s", p->path, pn->label, msg);
  }
  if (!overlay && plan->axes[plan->naxes - 1].count < 2) {
    const int count = plan->axes[plan->naxes - 1].count;
    ulw_plan_destroy(plan);
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "%s: panel %s: x has %d value; a curve needs at least 2 points", p->path,
                   pn->label, count);
  }
  for (int i = 0; i < p->nlegend; ++i) {
    if (p->legend[i].nnames != plan->axes[i].count) {
      const int count = plan->axes[i].count;
      ulw_plan_destroy(plan);
      return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: legend axis %d has %d values but %d names",
                     p->path, i + 1, count, p->legend[i].nnames);
    }
  }
  return UL_OK;
}

/* FNV-1a of everything that fixes a panel's runs besides its axes (which the cached
 * file's header and rows carry): the sets, the scene and its file contents. */
unsigned long long ulf_panel_hash(const ulfPreset* p, const ulfPanel* pn, const ulfArgs* a) {
  unsigned long long h = 1469598103934665603ull;
#define MIX(s)                                            \
  do {                                                    \
    for (const char* c_ = (s); *c_; ++c_) {               \
      h ^= (unsigned char)*c_;                            \
      h *= 1099511628211ull;                              \
    }                                                     \
    h ^= 0xff;                                            \
    h *= 1099511628211ull;                                \
  } while (0)
  MIX(p->scene);
  for (int i = 0; i < p->nsets; ++i) MIX(p->sets[i]);
  for (int i = 0; i < pn->nsets; ++i) MIX(pn->sets[i]);
  for (int i = 0; i < a->nsets; ++i) MIX(a->sets[i]);
  if (p->scene[0]) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", a->scenes_dir, p->scene);
    FILE* f = fopen(p->scene[0] == '/' ? p->scene : path, "r");
    if (f) {
      char buf[512];
      while (fgets(buf, sizeof buf, f)) MIX(buf);
      fclose(f);
    }
  }
#undef MIX
  return h;
}

/* Reads the plotted metric of every grid point from a cached CSV (NAN if missing or
 * failed). y has total entries. */
ulStatus ulf_read_metric(const ulwPlan* plan, const char* path, ulwEngine e, const char* metric,
                         double* y, char* err, size_t err_sz) {
  size_t total = ulw_plan_total(plan);
  char** rows = calloc(total, sizeof *rows);
  if (!rows) return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  ulStatus st = ulw_rows_load(plan, path, rows, err, err_sz);
  if (st != UL_OK) {
    free(rows);
    return st == UL_ERR_PARSE ? UL_ERR_BACKEND : st;
  }
  int col = ulw_csv_column(plan, e, metric);
  if (col < 0) {
    ulw_rows_free(rows, total);
    free(rows);
    return ul_fail(UL_ERR_PARSE, err, err_sz, "unknown metric '%s'", metric);
  }
  for (size_t i = 0; i < total; ++i) {
    char f[64];
    y[i] = NAN;
    if (rows[i] && ulw_csv_field(rows[i], col, f, sizeof f) && f[0]) y[i] = strtod(f, NULL);
  }
  ulw_rows_free(rows, total);
  free(rows);
  return UL_OK;
}

/* ---- preset names ---------------------------------------------------------------------- */

static int cmp_str(const void* a, const void* b) {
  return strcmp(*(const char* const*)a, *(const char* const*)b);
}

ulStatus ulf_preset_names(const char* dir, char* out, size_t out_sz, char* err, size_t err_sz) {
  if (out_sz) out[0] = '\0';
  DIR* d = opendir(dir);
  if (!d) return ul_fail(UL_ERR_IO, err, err_sz, "%s: %s", dir, strerror(errno));
  char* names[256];
  int n = 0;
  for (struct dirent* e = readdir(d); e && n < 256; e = readdir(d)) {
    const size_t len = strlen(e->d_name);
    if (len > 4 && strcmp(e->d_name + len - 4, ".ini") == 0 && e->d_name[0] != '.') {
      names[n] = malloc(len - 3);
      if (!names[n]) break;
      memcpy(names[n], e->d_name, len - 4);
      names[n][len - 4] = '\0';
      ++n;
    }
  }
  closedir(d);
  qsort(names, (size_t)n, sizeof names[0], cmp_str);
  size_t at = 0;
  for (int i = 0; i < n; ++i) {
    if (at < out_sz) at += (size_t)snprintf(out + at, out_sz - at, "%s%s", i ? " " : "", names[i]);
    free(names[i]);
  }
  return UL_OK;
}

/* ---- benchmark ------------------------------------------------------------------------------- */

static double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct Count {
  size_t failed;
} Count;

static int count_row(const ulwPoint* pt, const char* row, void* user) {
  (void)row;
  if (pt->status != UL_OK) ((Count*)user)->failed++;
  return 0;
}

ulStatus ulf_bench(const ulfPreset* p, const ulfArgs* a, int threads, ulfBench* out, char* err,
                   size_t err_sz) {
  memset(out, 0, sizeof *out);
  ulwPlan* plans = calloc((size_t)p->npanels, sizeof *plans);
  if (!plans) return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  int made = 0;
  ulStatus st = UL_OK;
  for (; made < p->npanels && st == UL_OK; ++made) {
    st = ulf_panel_plan(p, &p->panels[made], a, NULL, 0, &plans[made], err, err_sz);
    if (st != UL_OK) break;
  }
  Count c = {0};
  const double w0 = wall_now();
  for (int k = 0; st == UL_OK && k < p->npanels; ++k) {
    const size_t n = ulw_plan_total(&plans[k]);
    size_t* idx = malloc((n ? n : 1) * sizeof *idx);
    if (!idx) {
      st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
      break;
    }
    for (size_t i = 0; i < n; ++i) idx[i] = i;
    const double wp = wall_now();
    st = ulw_run_list(&plans[k], idx, n, threads, count_row, &c, err, err_sz);
    out->panel_wall[k] = wall_now() - wp;
    free(idx);
    out->points += n;
  }
  out->wall = wall_now() - w0;
  out->failed = c.failed;
  for (int k = 0; k < made; ++k) ulw_plan_destroy(&plans[k]);
  free(plans);
  return st;
}
