/* undulab figures (ul/figure.h): presets, the sweep of each panel, reading the plotted
 * metric back from a sweep CSV, the PLplot drawing, and the benchmark of a whole study.
 */
#include "ul/figure.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef UL_HAVE_PLPLOT
#include <plplot.h>
#endif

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
      } else BAD("unknown key %s in [legend] (vary, names)", k);
    } else if (sec == PANEL) {
      ulfPanel* pn = &p->panels[p->npanels - 1];
      if (strcmp(k, "label") == 0) ok = copy_txt(pn->label, sizeof pn->label, v);
      else if (strcmp(k, "title") == 0) ok = copy_txt(pn->title, sizeof pn->title, v);
      else if (strcmp(k, "x") == 0) ok = copy_txt(pn->x, sizeof pn->x, v);
      else if (strcmp(k, "xlabel") == 0) ok = copy_txt(pn->xlabel, sizeof pn->xlabel, v);
      else if (strcmp(k, "yrange") == 0) ok = sscanf(v, "%lf:%lf", &pn->ylo, &pn->yhi) == 2;
      else if (strcmp(k, "set") == 0) {
        if (pn->nsets == ULF_MAX_SETS) BAD("too many set lines");
        ok = copy_txt(pn->sets[pn->nsets++], ULF_TXT, v);
      } else BAD("unknown key %s in [panel] (label, title, set, x, xlabel, yrange)", k);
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

/* ---- plotting ---------------------------------------------------------------------------- */

#ifdef UL_HAVE_PLPLOT
static int cmp_double(const void* a, const void* b) {
  double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

/* Automatic y range: [0, max] for non-negative data; otherwise the 5th..95th
 * percentile of the finite values (reversed runs reach COT ~ -1e5), padded. */
static void auto_range(const double* y, size_t n, double* lo, double* hi) {
  double* v = malloc((n ? n : 1) * sizeof *v);
  size_t m = 0;
  for (size_t i = 0; v && i < n; ++i) {
    if (isfinite(y[i])) v[m++] = y[i];
  }
  if (m == 0) {
    *lo = 0;
    *hi = 1;
    free(v);
    return;
  }
  qsort(v, m, sizeof *v, cmp_double);
  if (v[0] >= 0) {
    /* non-negative data (efficiency): show all of it, from zero */
    *lo = 0;
    *hi = v[m - 1] > 0 ? 1.05 * v[m - 1] : 1.0;
    free(v);
    return;
  }
  double a = v[(size_t)(0.05 * (double)(m - 1))], b = v[(size_t)(0.95 * (double)(m - 1))];
  free(v);
  if (a > 0 && a < 0.2 * b) a = 0; /* keep zero in view when the data start near it */
  if (b <= a) b = a + (a != 0 ? fabs(a) * 0.1 : 1.0);
  double pad = 0.05 * (b - a);
  *lo = a - pad;
  *hi = b + pad;
}

static const unsigned char kPalette[][3] = {
    {31, 119, 180}, {214, 39, 40}, {44, 160, 44}, {148, 103, 189},
    {255, 127, 14}, {23, 190, 207}, {140, 86, 75}, {127, 127, 127},
};
#define NPAL ((int)(sizeof kPalette / sizeof kPalette[0]))

typedef struct Curve {
  int color, style;
} Curve;

/* Colour by the first legend axis, line style by the second. */
static Curve curve_of(const ulwPlan* plan, int nlegend, size_t combo) {
  Curve c = {2, 1};
  int vi[ULW_MAX_AXES] = {0};
  /* combo enumerates the legend axes row-major like the grid */
  size_t rest = combo;
  for (int i = nlegend - 1; i >= 0; --i) {
    vi[i] = (int)(rest % (size_t)plan->axes[i].count);
    rest /= (size_t)plan->axes[i].count;
  }
  if (nlegend >= 1) c.color = 2 + vi[0] % NPAL;
  if (nlegend >= 2) c.style = 1 + vi[1] % 8;
  return c;
}

static ulStatus plot_figure(const char* out, const ulfPreset* p, const ulwPlan* plans,
                            double* const* ys, const ulwPlan* bplans, double* const* bys,
                            const char* overlay_label, char* err, size_t err_sz) {
  const int overlay = overlay_label != NULL;
  plsdev("pngcairo");
  plsfnam(out);
  plsetopt("geometry", "1200x840");
  /* background before plinit: white page, black text */
  plscolbg(255, 255, 255);
  plscmap0n(2 + NPAL);
  plinit();
  plscol0(1, 0, 0, 0);
  for (int i = 0; i < NPAL; ++i) plscol0(2 + i, kPalette[i][0], kPalette[i][1], kPalette[i][2]);
  pladv(0);
  plschr(0.0, 0.75);

  /* panels on a 2x2 grid on the left 78% of the page, legend on the right */
  const double vx[2][2] = {{0.085, 0.40}, {0.50, 0.815}};
  const double vy[2][2] = {{0.555, 0.865}, {0.085, 0.395}};
  for (int k = 0; k < p->npanels; ++k) {
    const ulfPanel* pn = &p->panels[k];
    const ulwPlan* plan = &plans[k];
    int nleg = p->nlegend;
    const ulwAxis* xa = &plan->axes[nleg];
    size_t nx = (size_t)xa->count;
    size_t total = ulw_plan_total(plan);
    size_t ncombo = total / nx;
    double* y = ys[k];
    double* ysc = malloc(total * sizeof *ysc);
    double* xs = malloc(nx * sizeof *xs);
    double* yy = malloc(nx * sizeof *yy);
    if (!ysc || !xs || !yy) {
      free(ysc);
      free(xs);
      free(yy);
      plend();
      return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
    }
    for (size_t i = 0; i < total; ++i) ysc[i] = y[i] * p->yscale;
    double lo, hi;
    if (pn->ylo < pn->yhi) {
      lo = pn->ylo;
      hi = pn->yhi;
    } else {
      auto_range(ysc, total, &lo, &hi);
    }
    int row = k / 2, col = k % 2;
    plvpor(vx[col][0], vx[col][1], vy[row][0], vy[row][1]);
    double x0 = xa->numbers[0], x1 = xa->numbers[nx - 1];
    plwind(x0, x1, lo, hi);
    plcol0(1);
    plwidth(1.0);
    pllsty(1);
    plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
    if (lo < 0 && hi > 0) {
      pllsty(2);
      pljoin(x0, 0.0, x1, 0.0);
      pllsty(1);
    }
    char title[ULF_TXT + 16];
    snprintf(title, sizeof title, "(%s) %s", pn->label, pn->title);
    pllab(pn->xlabel, p->ylabel, title);
    for (size_t c = 0; c < ncombo; ++c) {
      Curve cv = curve_of(plan, nleg, c);
      plcol0(cv.color);
      pllsty(cv.style);
      plwidth(1.6);
      /* draw runs of finite points; failed points leave gaps */
      size_t m = 0;
      for (size_t i = 0; i <= nx; ++i) {
        double v = i < nx ? ysc[c * nx + i] : NAN;
        if (isfinite(v)) {
          xs[m] = xa->numbers[i];
          yy[m] = v;
          ++m;
        } else {
          if (m > 1) plline((PLINT)m, xs, yy);
          m = 0;
        }
      }
      if (overlay && bplans && bys && bys[k]) {
        const ulwPlan* bp = &bplans[k];
        const ulwAxis* bx = &bp->axes[nleg];
        pllsty(1);
        plwidth(1.2);
        for (int i = 0; i < bx->count; ++i) {
          double v = bys[k][c * (size_t)bx->count + (size_t)i] * p->yscale;
          if (!isfinite(v) || v < lo || v > hi) continue;
          PLFLT px = bx->numbers[i], py = v;
          plstring(1, &px, &py, "#(225)"); /* the legend's marker */
        }
      }
    }
    pllsty(1);
    plwidth(1.0);
    free(ysc);
    free(xs);
    free(yy);
  }

  /* title and legend */
  plvpor(0.0, 1.0, 0.0, 1.0);
  plwind(0, 1, 0, 1);
  plcol0(1);
  plschr(0.0, 1.0);
  plmtex("t", -1.5, 0.5, 0.5, p->title);
  plschr(0.0, 0.85);

  {
    const ulwPlan* plan = &plans[0];
    size_t ncombo = ulw_plan_total(plan) / (size_t)plan->axes[p->nlegend].count;
    int n = (int)ncombo + (overlay ? 1 : 0);
    PLINT* opts = calloc((size_t)n, sizeof *opts);
    PLINT* colors = calloc((size_t)n, sizeof *colors);
    PLINT* styles = calloc((size_t)n, sizeof *styles);
    PLFLT* widths = calloc((size_t)n, sizeof *widths);
    PLFLT* sscales = calloc((size_t)n, sizeof *sscales);
    PLINT* snums = calloc((size_t)n, sizeof *snums);
    PLINT* tcolors = calloc((size_t)n, sizeof *tcolors);
    char(*texts)[160] = calloc((size_t)n, sizeof *texts);
    const char** tptr = calloc((size_t)n, sizeof *tptr);
    const char** syms = calloc((size_t)n, sizeof *syms);
    if (opts && colors && styles && widths && sscales && snums && tcolors && texts && tptr && syms) {
      for (size_t c = 0; c < ncombo; ++c) {
        Curve cv = curve_of(plan, p->nlegend, c);
        opts[c] = PL_LEGEND_LINE;
        colors[c] = cv.color;
        styles[c] = cv.style;
        widths[c] = 1.6;
        tcolors[c] = 1;
        int vi[ULW_MAX_AXES] = {0};
        size_t rest = c;
        for (int i = p->nlegend - 1; i >= 0; --i) {
          vi[i] = (int)(rest % (size_t)plan->axes[i].count);
          rest /= (size_t)plan->axes[i].count;
        }
        texts[c][0] = '\0';
        for (int i = 0; i < p->nlegend; ++i) {
          size_t len = strlen(texts[c]);
          snprintf(texts[c] + len, sizeof texts[c] - len, "%s%s", i ? " " : "",
                   p->legend[i].names[vi[i]]);
        }
        tptr[c] = texts[c];
        syms[c] = "";
      }
      if (overlay) {
        int c = n - 1;
        opts[c] = PL_LEGEND_SYMBOL;
        colors[c] = 1;
        tcolors[c] = 1;
        sscales[c] = 1.0;
        snums[c] = 1;
        syms[c] = "#(225)"; /* Hershey marker, drawn with plstring like the points */
        snprintf(texts[c], sizeof texts[c], "%s", overlay_label);
        tptr[c] = texts[c];
      }
      PLFLT lw, lh;
      plvpor(0.83, 0.99, 0.08, 0.90);
      plwind(0, 1, 0, 1);
      pllegend(&lw, &lh, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
               PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE | PL_POSITION_VIEWPORT,
               0.0, 0.0, 0.25, 0, 1, 1, 0, 0, n, opts, 1.0, 0.8, 2.0, 0.0, tcolors, tptr, NULL,
               NULL, NULL, NULL, colors, styles, widths, colors, sscales, snums, syms);
    }
    free(opts);
    free(colors);
    free(styles);
    free(widths);
    free(sscales);
    free(snums);
    free(tcolors);
    free(texts);
    free(tptr);
    free(syms);
  }
  plend();
  FILE* f = fopen(out, "rb");
  if (!f) return ul_fail(UL_ERR_BACKEND, err, err_sz, "%s: PLplot did not write the file", out);
  fclose(f);
  return UL_OK;
}
#endif


int ulf_have_plplot(void) {
#ifdef UL_HAVE_PLPLOT
  return 1;
#else
  return 0;
#endif
}

ulStatus ulf_plot(const char* out, const ulfPreset* p, const ulwPlan* plans, double* const* ys,
                  const ulwPlan* oplans, double* const* oys, const char* overlay_label, char* err,
                  size_t err_sz) {
#ifdef UL_HAVE_PLPLOT
  return plot_figure(out, p, plans, ys, oplans, oys, overlay_label, err, err_sz);
#else
  (void)out;
  (void)p;
  (void)plans;
  (void)ys;
  (void)oplans;
  (void)oys;
  (void)overlay_label;
  return ul_fail(UL_ERR_BACKEND, err, err_sz,
                 "built without PLplot (install libplplot-dev plplot-driver-cairo and reconfigure)");
#endif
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
    st = ulw_run_list(&plans[k], idx, n, threads, count_row, &c, err, err_sz);
    free(idx);
    out->points += n;
  }
  out->wall = wall_now() - w0;
  out->failed = c.failed;
  for (int k = 0; k < made; ++k) ulw_plan_destroy(&plans[k]);
  free(plans);
  return st;
}
