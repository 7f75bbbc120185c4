/* undulab figure: the paper's figures 4-9 (and any figure described the same way) as
 * PNG plots with PLplot. A preset in scenes/figures/NAME.ini names a base scene,
 * fixed overrides, the legend (the product of a few --vary-like axes, each value with
 * the paper's name) and up to four panels (each with its own overrides and x axis).
 * Each panel is one sweep (legend axes x the x axis), cached as a CSV file in the
 * data directory and reused through --resume, so figures that share a study (4 and 5,
 * 6 and 7, 8 and 9) share the runs. scenes/figures/README.md documents the format.
 *
 * Exit codes: 0 ok, 2 bad usage or preset, 3 failure (I/O, PLplot, no PLplot).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifdef UL_HAVE_PLPLOT
#include <plplot.h>
#endif

#include "cli.h"
#include "cli_util.h"
#include "sweep_cli.h"
#include "ul/sweep.h"

#define CMD "figure"
#define MAX_SETS 32
#define MAX_PANELS 4
#define MAX_LEGEND_AXES 3
#define MAX_NAMES 16
#define TXT 256

/* ---- presets ------------------------------------------------------------------------- */

typedef struct LegendAxis {
  char vary[TXT];                 /* KEY=SPEC as for --vary */
  char names[MAX_NAMES][64];      /* legend name of each value */
  int nnames;
} LegendAxis;

typedef struct Panel {
  char label[8];                  /* a, b, c, d */
  char title[TXT];
  char sets[MAX_SETS][TXT];
  int nsets;
  char x[TXT];                    /* KEY=start:stop:count */
  char xlabel[TXT];
  double ylo, yhi;                /* fixed y range if ylo < yhi */
} Panel;

typedef struct Preset {
  char path[512];
  char title[TXT];
  char metric[64];                /* CSV metric plotted (native.<metric>) */
  char ylabel[TXT];
  double yscale;                  /* y multiplier (100: efficiency in %) */
  char study[64];                 /* cache name shared by figures with the same runs */
  char scene[512];                /* base scene ("" = built-in default) */
  char sets[MAX_SETS][TXT];
  int nsets;
  LegendAxis legend[MAX_LEGEND_AXES];
  int nlegend;
  Panel panels[MAX_PANELS];
  int npanels;
} Preset;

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
static int preset_load(const char* path, Preset* p) {
  memset(p, 0, sizeof *p);
  p->yscale = 1.0;
  copy_txt(p->path, sizeof p->path, path);
  FILE* f = fopen(path, "r");
  if (!f) {
    ul_cli_error(CMD, "%s: %s", path, strerror(errno));
    return UL_EXIT_USAGE;
  }
  char line[1024];
  int lineno = 0, rc = UL_EXIT_OK;
  enum { NONE, FIGURE, LEGEND, PANEL } sec = NONE;
  while (fgets(line, sizeof line, f)) {
    ++lineno;
    char* cm = strstr(line, " ;");
    if (cm) *cm = '\0';
    char* s = trim(line);
    if (*s == '\0' || *s == ';' || *s == '#') continue;
#define BAD(...)                                   \
  do {                                             \
    ul_cli_error(CMD, "%s:%d: ", path, lineno);    \
    fprintf(stderr, "  " __VA_ARGS__);             \
    fputc('\n', stderr);                           \
    rc = UL_EXIT_USAGE;                            \
    goto done;                                     \
  } while (0)
    if (*s == '[') {
      if (strcmp(s, "[figure]") == 0) {
        sec = FIGURE;
      } else if (strcmp(s, "[legend]") == 0) {
        sec = LEGEND;
      } else if (strcmp(s, "[panel]") == 0) {
        if (p->npanels == MAX_PANELS) BAD("at most %d panels", MAX_PANELS);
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
        if (p->nsets == MAX_SETS) BAD("too many set lines");
        ok = copy_txt(p->sets[p->nsets++], TXT, v);
      } else BAD("unknown key %s in [figure] (title, metric, ylabel, yscale, study, scene, set)", k);
    } else if (sec == LEGEND) {
      if (strcmp(k, "vary") == 0) {
        if (p->nlegend == MAX_LEGEND_AXES) BAD("at most %d legend axes", MAX_LEGEND_AXES);
        ok = copy_txt(p->legend[p->nlegend++].vary, TXT, v);
      } else if (strcmp(k, "names") == 0) {
        if (p->nlegend == 0) BAD("names before any vary");
        LegendAxis* a = &p->legend[p->nlegend - 1];
        char* save = NULL;
        for (char* t = strtok_r(v, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
          if (a->nnames == MAX_NAMES) BAD("too many names");
          if (!copy_txt(a->names[a->nnames++], 64, trim(t))) BAD("name too long");
        }
      } else BAD("unknown key %s in [legend] (vary, names)", k);
    } else if (sec == PANEL) {
      Panel* pn = &p->panels[p->npanels - 1];
      if (strcmp(k, "label") == 0) ok = copy_txt(pn->label, sizeof pn->label, v);
      else if (strcmp(k, "title") == 0) ok = copy_txt(pn->title, sizeof pn->title, v);
      else if (strcmp(k, "x") == 0) ok = copy_txt(pn->x, sizeof pn->x, v);
      else if (strcmp(k, "xlabel") == 0) ok = copy_txt(pn->xlabel, sizeof pn->xlabel, v);
      else if (strcmp(k, "yrange") == 0) ok = sscanf(v, "%lf:%lf", &pn->ylo, &pn->yhi) == 2;
      else if (strcmp(k, "set") == 0) {
        if (pn->nsets == MAX_SETS) BAD("too many set lines");
        ok = copy_txt(pn->sets[pn->nsets++], TXT, v);
      } else BAD("unknown key %s in [panel] (label, title, set, x, xlabel, yrange)", k);
    } else {
      BAD("key outside a section");
    }
    if (!ok) BAD("%s = %s: value too long or not a number", k, v);
#undef BAD
  }
  if (p->metric[0] == '\0') copy_txt(p->metric, sizeof p->metric, "cot");
  if (p->study[0] == '\0') {
    ul_cli_error(CMD, "%s: [figure] study is missing", path);
    rc = UL_EXIT_USAGE;
  } else if (p->npanels == 0) {
    ul_cli_error(CMD, "%s: no [panel]", path);
    rc = UL_EXIT_USAGE;
  }
  for (int i = 0; rc == UL_EXIT_OK && i < p->npanels; ++i) {
    if (p->panels[i].x[0] == '\0') {
      ul_cli_error(CMD, "%s: panel %d has no x", path, i + 1);
      rc = UL_EXIT_USAGE;
    }
    if (p->panels[i].label[0] == '\0') snprintf(p->panels[i].label, 8, "%c", 'a' + i);
  }
done:
  fclose(f);
  return rc;
}

/* ---- plans of a panel ---------------------------------------------------------------------- */

typedef struct FigArgs {
  const char* sets[UL_CLI_MAX_SETS]; /* extra --set from the command line */
  int nsets;
  int points;                        /* x points override (0 = preset's) */
  int overlay_points;                /* Bullet overlay: x points (0 = no overlay) */
} FigArgs;

/* "KEY=lo:hi:n[:spacing]" with n replaced. */
static int x_with_count(const char* x, int n, char* out, size_t sz) {
  const char* eq = strchr(x, '=');
  if (!eq) return 0;
  char buf[TXT];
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

/* Base scene + figure sets + panel sets + command-line sets; axes: legend..., x. */
static int panel_plan(const Preset* p, const Panel* pn, const FigArgs* fa, int bullet,
                      ulwPlan* plan) {
  char err[1024] = "";
  ulsScene* base = malloc(sizeof *base);
  if (!base) return UL_EXIT_NUMERIC;
  char scene_path[1024] = "";
  if (p->scene[0]) {
    if (p->scene[0] == '/') {
      snprintf(scene_path, sizeof scene_path, "%s", p->scene);
    } else {
      snprintf(scene_path, sizeof scene_path, "%s/%s", UL_SCENES_DIR, p->scene);
    }
  }
  ulStatus st = uls_scene_load(scene_path[0] ? scene_path : NULL, base, err, sizeof err);
  for (int i = 0; st == UL_OK && i < p->nsets; ++i) st = uls_scene_set(base, p->sets[i], err, sizeof err);
  for (int i = 0; st == UL_OK && i < pn->nsets; ++i) st = uls_scene_set(base, pn->sets[i], err, sizeof err);
  for (int i = 0; st == UL_OK && i < fa->nsets; ++i) st = uls_scene_set(base, fa->sets[i], err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s: panel %s: %s", p->path, pn->label, err);
    free(base);
    return UL_EXIT_USAGE;
  }
  ulw_plan_init(plan, base);
  free(base);
  for (int i = 0; st == UL_OK && i < p->nlegend; ++i) {
    st = ulw_plan_add_axis(plan, p->legend[i].vary, 0, err, sizeof err);
  }
  char x[TXT];
  int nx = bullet ? fa->overlay_points : fa->points;
  if (st == UL_OK) {
    if (nx > 0) {
      if (!x_with_count(pn->x, nx, x, sizeof x)) {
        ul_cli_error(CMD, "%s: panel %s: x = %s is not KEY=start:stop:count", p->path, pn->label,
                     pn->x);
        return UL_EXIT_USAGE;
      }
    } else {
      copy_txt(x, sizeof x, pn->x);
    }
    st = ulw_plan_add_axis(plan, x, 0, err, sizeof err);
  }
  if (st == UL_OK && bullet) st = ulw_plan_engines(plan, "bullet", err, sizeof err);
  if (st == UL_OK) st = ulw_plan_check(plan, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s: panel %s: %s", p->path, pn->label, err);
    return st == UL_ERR_BACKEND ? UL_EXIT_NUMERIC : UL_EXIT_USAGE;
  }
  for (int i = 0; i < p->nlegend; ++i) {
    if (p->legend[i].nnames != plan->axes[i].count) {
      ul_cli_error(CMD, "%s: legend axis %d has %d values but %d names", p->path, i + 1,
                   plan->axes[i].count, p->legend[i].nnames);
      return UL_EXIT_USAGE;
    }
  }
  return UL_EXIT_OK;
}

/* FNV-1a of everything that fixes a panel's runs besides its axes (which the cached
 * file's header and rows carry): the sets, the scene and its file contents. */
static unsigned long long panel_hash(const Preset* p, const Panel* pn, const FigArgs* fa) {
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
  for (int i = 0; i < fa->nsets; ++i) MIX(fa->sets[i]);
  if (p->scene[0]) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", UL_SCENES_DIR, p->scene);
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
static int read_metric(const ulwPlan* plan, const char* path, ulwEngine e, const char* metric,
                       double* y) {
  size_t total = ulw_plan_total(plan);
  char** rows = calloc(total, sizeof *rows);
  char err[1024] = "";
  if (!rows) return UL_EXIT_NUMERIC;
  ulStatus st = ulw_rows_load(plan, path, rows, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    free(rows);
    return UL_EXIT_NUMERIC;
  }
  int col = ulw_csv_column(plan, e, metric);
  if (col < 0) {
    ul_cli_error(CMD, "unknown metric '%s'", metric);
    ulw_rows_free(rows, total);
    free(rows);
    return UL_EXIT_USAGE;
  }
  for (size_t i = 0; i < total; ++i) {
    char f[64];
    y[i] = NAN;
    if (rows[i] && ulw_csv_field(rows[i], col, f, sizeof f) && f[0]) y[i] = strtod(f, NULL);
  }
  ulw_rows_free(rows, total);
  free(rows);
  return UL_EXIT_OK;
}

static int ensure_dir(const char* dir) {
  char buf[1024];
  if (!copy_txt(buf, sizeof buf, dir)) return 0;
  for (char* c = buf + 1; *c; ++c) {
    if (*c == '/') {
      *c = '\0';
      mkdir(buf, 0777);
      *c = '/';
    }
  }
  return mkdir(buf, 0777) == 0 || errno == EEXIST;
}

/* Runs (or reuses) the sweep of one panel and returns the plotted values. */
static int panel_data(const char* data_dir, const Preset* p, const Panel* pn, const FigArgs* fa,
                      int bullet, int threads, int quiet, ulwPlan* plan, double** y) {
  int rc = panel_plan(p, pn, fa, bullet, plan);
  if (rc != UL_EXIT_OK) return rc;
  char path[1200];
  snprintf(path, sizeof path, "%s/%s_%s%s_%016llx.csv", data_dir, p->study, pn->label,
           bullet ? "_bullet" : "", panel_hash(p, pn, fa));
  /* A cache of another grid (other resolution) cannot be resumed: start it afresh. */
  {
    size_t total = ulw_plan_total(plan);
    char** rows = calloc(total, sizeof *rows);
    if (!rows) return UL_EXIT_NUMERIC;
    if (ulw_rows_load(plan, path, rows, NULL, 0) != UL_OK) remove(path);
    ulw_rows_free(rows, total);
    free(rows);
  }
  char label[160];
  snprintf(label, sizeof label, "undulab figure: %s panel %s%s", p->study, pn->label,
           bullet ? " (bullet)" : "");
  ulCliSweepOpts o = {threads, 1, quiet, label};
  rc = ul_cli_sweep_file(CMD, plan, path, &o, NULL);
  if (rc != UL_EXIT_OK) return rc;
  *y = malloc(ulw_plan_total(plan) * sizeof **y);
  if (!*y) return UL_EXIT_NUMERIC;
  return read_metric(plan, path, bullet ? ULW_ENGINE_BULLET : ULW_ENGINE_NATIVE, p->metric, *y);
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

static int plot_figure(const char* out, const Preset* p, ulwPlan* plans, double** ys,
                       ulwPlan* bplans, double** bys, int overlay) {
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
    const Panel* pn = &p->panels[k];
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
      return UL_EXIT_NUMERIC;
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
    char title[TXT + 16];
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
        snprintf(texts[c], sizeof texts[c], "Bullet twin");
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
  if (!f) {
    ul_cli_error(CMD, "%s: PLplot did not write the file", out);
    return UL_EXIT_NUMERIC;
  }
  fclose(f);
  return UL_EXIT_OK;
}
#endif

/* ---- benchmark ------------------------------------------------------------------------------- */

/* Wall time of the whole study of a preset (every panel) at each thread count. */
static int bench(const Preset* p, const FigArgs* fa, const char* thread_list) {
  char buf[128];
  if (!copy_txt(buf, sizeof buf, thread_list)) return UL_EXIT_USAGE;
  ulwPlan* plans = calloc((size_t)p->npanels, sizeof *plans);
  if (!plans) return UL_EXIT_NUMERIC;
  int rc = UL_EXIT_OK;
  size_t points = 0;
  for (int k = 0; k < p->npanels && rc == UL_EXIT_OK; ++k) {
    rc = panel_plan(p, &p->panels[k], fa, 0, &plans[k]);
    if (rc == UL_EXIT_OK) points += ulw_plan_total(&plans[k]);
  }
  double t1 = 0;
  printf("benchmark: %s, %d panels, %zu runs (native)\n", p->title, p->npanels, points);
  for (int i = 0; i < fa->nsets; ++i) printf("  --set %s\n", fa->sets[i]);
  printf("%8s %12s %12s %10s\n", "threads", "wall [s]", "runs/s", "speed-up");
  char* save = NULL;
  for (char* t = strtok_r(buf, ",", &save); t && rc == UL_EXIT_OK; t = strtok_r(NULL, ",", &save)) {
    int threads = atoi(t);
    if (threads < 1) {
      ul_cli_error(CMD, "--bench-threads: bad thread count '%s'", t);
      rc = UL_EXIT_USAGE;
      break;
    }
    double w0 = ul_cli_wall();
    size_t failed = 0;
    for (int k = 0; k < p->npanels && rc == UL_EXIT_OK; ++k) {
      ulCliSweepOpts o = {threads, 0, 1, "bench"};
      ulCliSweepStats s;
      char path[64];
      snprintf(path, sizeof path, "/dev/null");
      rc = ul_cli_sweep_file(CMD, &plans[k], path, &o, &s);
      failed += s.failed;
    }
    double w = ul_cli_wall() - w0;
    if (t1 == 0) t1 = w;
    printf("%8d %12.2f %12.1f %10.2f   (%zu failed points)\n", threads, w, (double)points / w,
           t1 / w, failed);
    fflush(stdout);
  }
  for (int k = 0; k < p->npanels; ++k) ulw_plan_destroy(&plans[k]);
  free(plans);
  return rc;
}

/* ---- the command ----------------------------------------------------------------------------- */

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab figure NAME [--out FILE.png] [--points N] [--overlay N]\n"
          "                      [--set section.key=value]... [--threads N] [--data DIR]\n"
          "                      [--quiet]\n"
          "       undulab figure NAME --bench [--bench-threads 1,2] [--points N] [--set ...]\n"
          "       undulab figure --list\n"
          "\n"
          "Plots a figure preset (scenes/figures/NAME.ini, or a path to a preset file): the\n"
          "paper's fig4 .. fig9 (COT and efficiency against body length and mass, dry and\n"
          "viscous, for each legend combination of the captions). Each panel is a sweep,\n"
          "cached as CSV in the data directory; figures with the same study (4/5, 6/7, 8/9)\n"
          "share the runs, and an interrupted figure resumes where it stopped.\n"
          "\n"
          "options:\n"
          "  --out FILE.png      output (default: renders/figures/NAME.png of the source tree)\n"
          "  --points N          x points per curve instead of the preset's (coarser = faster)\n"
          "  --overlay N         also run the Bullet twin at N x points per curve and draw its\n"
          "                      values as markers on the native curves\n"
          "  --set k=v           extra scene override for every run (e.g. run.end=10)\n"
          "  --threads N         worker threads (default: online processors)\n"
          "  --data DIR          cache directory (default: data/ next to the output)\n"
          "  --bench             time the whole study (every panel, no cache, nothing plotted)\n"
          "                      at each of --bench-threads (default 1,2) and print speed-ups\n"
          "  --list              list the presets\n"
          "  --quiet             no progress on stderr\n"
          "\n"
          "exit codes: 0 ok, 2 bad usage or preset, 3 failure (I/O, PLplot missing)\n");
}

int ul_cmd_figure(int argc, char** argv) {
  const char* name = NULL;
  const char* out = NULL;
  const char* data_dir = NULL;
  const char* bench_threads = "1,2";
  FigArgs fa;
  memset(&fa, 0, sizeof fa);
  int threads = 0, quiet = 0, do_bench = 0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = NULL;
    int rc = 0;
    if (a[0] == '-' && a[1]) {
      if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
        usage(stdout);
        return UL_EXIT_OK;
      }
      if (strcmp(a, "--list") == 0) {
        printf("presets in %s/figures: fig4 fig5 fig6 fig7 fig8 fig9\n", UL_SCENES_DIR);
        return UL_EXIT_OK;
      }
      if (strcmp(a, "--quiet") == 0) {
        quiet = 1;
        continue;
      }
      if (strcmp(a, "--bench") == 0) {
        do_bench = 1;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--out", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        out = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--data", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        data_dir = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--bench-threads", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        bench_threads = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--set", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        if (fa.nsets == UL_CLI_MAX_SETS) return UL_EXIT_USAGE;
        fa.sets[fa.nsets++] = v;
        continue;
      }
      int* target = NULL;
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--points", &v)) != 0) target = &fa.points;
      else if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--overlay", &v)) != 0) target = &fa.overlay_points;
      else if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--threads", &v)) != 0) target = &threads;
      if (rc < 0) return UL_EXIT_USAGE;
      if (target) {
        char* end = NULL;
        long n = strtol(v, &end, 10);
        if (end == v || *end || n < (target == &threads ? 0 : 1) || n > 100000) {
          ul_cli_error(CMD, "%s: expected a positive integer, got '%s'", a, v);
          return UL_EXIT_USAGE;
        }
        *target = (int)n;
        continue;
      }
      ul_cli_error(CMD, "unknown option '%s' (try 'undulab figure --help')", a);
      return UL_EXIT_USAGE;
    }
    if (name) {
      ul_cli_error(CMD, "one figure at a time (got '%s' and '%s')", name, a);
      return UL_EXIT_USAGE;
    }
    name = a;
  }
  if (!name) {
    ul_cli_error(CMD, "which figure? (fig4 .. fig9; try 'undulab figure --help')");
    return UL_EXIT_USAGE;
  }
  char preset_path[1024];
  if (strchr(name, '/') || strstr(name, ".ini")) {
    snprintf(preset_path, sizeof preset_path, "%s", name);
  } else {
    snprintf(preset_path, sizeof preset_path, "%s/figures/%s.ini", UL_SCENES_DIR, name);
  }
  Preset* p = malloc(sizeof *p);
  if (!p) return UL_EXIT_NUMERIC;
  int rc = preset_load(preset_path, p);
  if (rc != UL_EXIT_OK) {
    free(p);
    return rc;
  }
  if (do_bench) {
    rc = bench(p, &fa, bench_threads);
    free(p);
    return rc;
  }
#ifndef UL_HAVE_PLPLOT
  (void)out;
  (void)data_dir;
  (void)threads;
  (void)quiet;
  ul_cli_error(CMD, "built without PLplot (install libplplot-dev plplot-driver-cairo and reconfigure)");
  free(p);
  return UL_EXIT_NUMERIC;
#else
  const char* base = strrchr(name, '/') ? strrchr(name, '/') + 1 : name;
  char stem[256];
  snprintf(stem, sizeof stem, "%s", base);
  char* dot = strstr(stem, ".ini");
  if (dot) *dot = '\0';
  char out_buf[1200], dir_buf[1200];
  if (!out) {
    snprintf(out_buf, sizeof out_buf, "%s/../renders/figures/%s.png", UL_SCENES_DIR, stem);
    out = out_buf;
  }
  {
    snprintf(dir_buf, sizeof dir_buf, "%s", out);
    char* slash = strrchr(dir_buf, '/');
    if (slash) {
      *slash = '\0';
    } else {
      snprintf(dir_buf, sizeof dir_buf, ".");
    }
    if (!ensure_dir(dir_buf)) {
      ul_cli_error(CMD, "%s: cannot create the directory: %s", dir_buf, strerror(errno));
      free(p);
      return UL_EXIT_USAGE;
    }
    if (!data_dir) {
      size_t n = strlen(dir_buf);
      snprintf(dir_buf + n, sizeof dir_buf - n, "/data");
      data_dir = dir_buf;
    }
    if (!ensure_dir(data_dir)) {
      ul_cli_error(CMD, "%s: cannot create the directory: %s", data_dir, strerror(errno));
      free(p);
      return UL_EXIT_USAGE;
    }
  }
  ulwPlan* plans = calloc(MAX_PANELS, sizeof *plans);
  ulwPlan* bplans = calloc(MAX_PANELS, sizeof *bplans);
  double* ys[MAX_PANELS] = {0};
  double* bys[MAX_PANELS] = {0};
  if (!plans || !bplans) rc = UL_EXIT_NUMERIC;
  for (int k = 0; rc == UL_EXIT_OK && k < p->npanels; ++k) {
    rc = panel_data(data_dir, p, &p->panels[k], &fa, 0, threads, quiet, &plans[k], &ys[k]);
    if (rc == UL_EXIT_OK && fa.overlay_points > 0) {
      rc = panel_data(data_dir, p, &p->panels[k], &fa, 1, threads, quiet, &bplans[k], &bys[k]);
    }
  }
  if (rc == UL_EXIT_OK) {
    rc = plot_figure(out, p, plans, ys, bplans, bys, fa.overlay_points > 0);
    if (rc == UL_EXIT_OK && !quiet) fprintf(stderr, "undulab figure: wrote %s\n", out);
  }
  for (int k = 0; k < MAX_PANELS; ++k) {
    if (plans) ulw_plan_destroy(&plans[k]);
    if (bplans) ulw_plan_destroy(&bplans[k]);
    free(ys[k]);
    free(bys[k]);
  }
  free(plans);
  free(bplans);
  free(p);
  return rc;
#endif
}
