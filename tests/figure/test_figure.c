/* tests/figure: the figure library (ul/figure.h) without running a sweep.
 *
 * - curves: point kinds and the runs a curve is cut into (no run mixes forward and
 *   reversed points, so no line is drawn across a reversal or a gap);
 * - the caption of the paper's presets (fixed parameters, "as legend", per-panel
 *   values, overrides);
 * - small pure helpers (format by extension, numbers, PLplot text, decade ranges);
 * - drawing synthetic data at a small size: PNG, SVG and PDF files of their type
 *   (magic bytes), with the caption in their metadata, no PLplot warnings, bad
 *   arguments refused; the PNG's pixels show the grey band of reversed runs (with the
 *   reversed curve's colour in it, under the forward part) exactly when there are
 *   reversed runs.
 * Drawing tests skip themselves (not the whole binary) without PLplot; the pixel test
 * needs libpng (UL_TEST_HAVE_PNG).
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifdef UL_TEST_HAVE_PNG
#include <png.h>
#endif

#include "figure_internal.h"
#include "ul/figure.h"
#include "ul_test.h"

/* ---- curves --------------------------------------------------------------------------- */

static void test_point_kind(void) {
  UL_CHECK(ulf_point_kind(NAN, 1.0) == ULF_POINT_MISSING);
  UL_CHECK(ulf_point_kind(INFINITY, 1.0) == ULF_POINT_MISSING);
  UL_CHECK(ulf_point_kind(2.0, 0.5) == ULF_POINT_FORWARD);
  UL_CHECK(ulf_point_kind(-2.0, -0.5) == ULF_POINT_REVERSED);
  /* efficiency stays >= 0 for a reversed run: the distance decides */
  UL_CHECK(ulf_point_kind(0.01, -0.5) == ULF_POINT_REVERSED);
  /* distance unknown: the sign of the value */
  UL_CHECK(ulf_point_kind(-3.0, NAN) == ULF_POINT_REVERSED);
  UL_CHECK(ulf_point_kind(3.0, NAN) == ULF_POINT_FORWARD);
  UL_CHECK(ulf_point_kind(0.0, 0.0) == ULF_POINT_FORWARD);
}

static void test_segments_split_at_reversal(void) {
  /* COT of one curve: forward, diverging near the reversal, reversed, a gap, forward */
  const double y[] = {2, 40, 9000, -1e5, -300, NAN, 5, 6, -7, 8};
  ulfSegment s[10];
  const size_t n = ulf_segments(y, NULL, 10, s);
  UL_CHECK(n == 5);
  const size_t want[5][2] = {{0, 3}, {3, 5}, {6, 8}, {8, 9}, {9, 10}};
  const ulfPointKind kind[5] = {ULF_POINT_FORWARD, ULF_POINT_REVERSED, ULF_POINT_FORWARD,
                                ULF_POINT_REVERSED, ULF_POINT_FORWARD};
  for (size_t i = 0; i < n && i < 5; ++i) {
    UL_CHECK(s[i].begin == want[i][0] && s[i].end == want[i][1]);
    UL_CHECK(s[i].kind == kind[i]);
  }
  /* every run has one kind only, and no run contains a missing point */
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = s[i].begin; j < s[i].end; ++j) {
      UL_CHECK(ulf_point_kind(y[j], NAN) == s[i].kind);
    }
  }
}

static void test_segments_by_distance(void) {
  /* efficiency (always >= 0) with the distance telling the reversed runs */
  const double eff[] = {0.3, 0.2, 1e-4, 2e-4, 0.25};
  const double dist[] = {1.0, 0.5, -0.01, -0.02, 0.8};
  ulfSegment s[5];
  const size_t n = ulf_segments(eff, dist, 5, s);
  UL_CHECK(n == 3);
  UL_CHECK(s[0].kind == ULF_POINT_FORWARD && s[0].end == 2);
  UL_CHECK(s[1].kind == ULF_POINT_REVERSED && s[1].begin == 2 && s[1].end == 4);
  UL_CHECK(s[2].kind == ULF_POINT_FORWARD && s[2].begin == 4);
  /* all missing, and empty */
  const double none[] = {NAN, NAN};
  UL_CHECK(ulf_segments(none, NULL, 2, s) == 0);
  UL_CHECK(ulf_segments(none, NULL, 0, s) == 0);
}

/* ---- helpers -------------------------------------------------------------------------- */

static void test_format_of(void) {
  UL_CHECK(ulf_format_of("a/fig4.png") == ULF_FORMAT_PNG);
  UL_CHECK(ulf_format_of("FIG.PNG") == ULF_FORMAT_PNG);
  UL_CHECK(ulf_format_of("x.svg") == ULF_FORMAT_SVG);
  UL_CHECK(ulf_format_of("x.Pdf") == ULF_FORMAT_PDF);
  UL_CHECK(ulf_format_of("x.svgz") == -1);
  UL_CHECK(ulf_format_of("x.jpg") == -1);
  UL_CHECK(ulf_format_of("png") == -1);
  UL_CHECK(ulf_format_of(".png") == -1);
  UL_CHECK(ulf_format_of("") == -1);
  UL_CHECK(strcmp(ulf_format_name(ULF_FORMAT_SVG), "svg") == 0);
}

static void test_num_and_text(void) {
  char b[64];
  ulf_num(1e-5, b, sizeof b);
  UL_CHECK(strcmp(b, "1e-5") == 0);
  ulf_num(0.35, b, sizeof b);
  UL_CHECK(strcmp(b, "0.35") == 0);
  ulf_num(2e6, b, sizeof b);
  UL_CHECK(strcmp(b, "2e6") == 0);
  ulf_num(-0.0, b, sizeof b);
  UL_CHECK(strcmp(b, "0") == 0);
  ulf_plain_text("#gw#d1#u = #gp/2", b, sizeof b);
  UL_CHECK(strcmp(b, "\xcf\x89" "1 = \xcf\x80/2") == 0);
  ulf_plain_text("COT [J kg#u-1#d m#u-1#d] ## x", b, sizeof b);
  UL_CHECK(strcmp(b, "COT [J kg-1 m-1] # x") == 0);
  int lo = 0, hi = 0;
  const double v[] = {0.7, 12, 7500, -3, NAN};
  UL_CHECK(ulf_range_decades(v, 5, 8, &lo, &hi) == 1);
  UL_CHECK(lo == -1 && hi == 4);
  UL_CHECK(ulf_range_decades(v, 5, 2, &lo, &hi) == 1);
  UL_CHECK(lo == 2 && hi == 4);
  const double neg[] = {-1, NAN};
  UL_CHECK(ulf_range_decades(neg, 2, 8, &lo, &hi) == 0);
}

static void test_png_chunks(void) {
  /* a 1x1 PNG (IHDR, IDAT, IEND) with text chunks added and read back */
  static const unsigned char png[] = {
      0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44,
      0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0x1f,
      0x15, 0xc4, 0x89, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8,
      0xff, 0xff, 0x3f, 0x00, 0x05, 0xfe, 0x02, 0xfe, 0xa7, 0x35, 0x81, 0x84, 0x00, 0x00, 0x00,
      0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  /* the CRC of the IHDR above, computed the PNG way */
  UL_CHECK(ulf_crc32(0, png + 12, 17) == 0x1f15c489ul);
  char path[] = "/tmp/ul_test_png_XXXXXX";
  int fd = mkstemp(path);
  UL_CHECK(fd >= 0);
  if (fd < 0) return;
  UL_CHECK(write(fd, png, sizeof png) == (ssize_t)sizeof png);
  close(fd);
  const char* keys[2] = {"Title", "Description"};
  const char* vals[2] = {"t", "Fixed: \xce\xbcn = 3; a = 30\xc2\xb0"};
  char err[256] = "";
  UL_CHECK(ulf_png_add_text(path, keys, vals, 2, err, sizeof err) == UL_OK);
  char got[256] = "";
  UL_CHECK(ulf_png_get_text(path, "Description", got, sizeof got) == 1);
  UL_CHECK(strcmp(got, vals[1]) == 0);
  UL_CHECK(ulf_png_get_text(path, "Title", got, sizeof got) == 1 && strcmp(got, "t") == 0);
  UL_CHECK(ulf_png_get_text(path, "Nope", got, sizeof got) == 0);
  /* not a PNG */
  FILE* f = fopen(path, "wb");
  if (f) {
    fputs("hello", f);
    fclose(f);
  }
  UL_CHECK(ulf_png_add_text(path, keys, vals, 2, err, sizeof err) == UL_ERR_PARSE);
  remove(path);
}

/* ---- captions of the paper's presets ---------------------------------------------------- */

typedef struct Fig {
  ulfPreset p;
  ulwPlan plans[ULF_MAX_PANELS];
  int nplans;
} Fig;

static const char* const kSets[] = {"run.end=2"};

static ulfArgs test_args(int points) {
  ulfArgs a;
  memset(&a, 0, sizeof a);
  a.scenes_dir = UL_SCENES_DIR;
  a.sets = kSets;
  a.nsets = 1;
  a.points = points;
  return a;
}

static int fig_load(Fig* f, const char* path, const ulfArgs* a) {
  char err[1024] = "";
  memset(f, 0, sizeof *f);
  if (ulf_preset_load(path, &f->p, err, sizeof err) != UL_OK) {
    fprintf(stderr, "    %s\n", err);
    return 0;
  }
  for (int k = 0; k < f->p.npanels; ++k) {
    if (ulf_panel_plan(&f->p, &f->p.panels[k], a, NULL, 0, &f->plans[k], err, sizeof err) != UL_OK) {
      fprintf(stderr, "    %s\n", err);
      return 0;
    }
    f->nplans++;
  }
  return 1;
}

static void fig_free(Fig* f) {
  for (int k = 0; k < f->nplans; ++k) ulw_plan_destroy(&f->plans[k]);
}

#define HAS(text, sub)                                                              \
  do {                                                                              \
    UL_CHECK(strstr((text), (sub)) != NULL);                                        \
    if (!strstr((text), (sub))) fprintf(stderr, "    missing '%s' in: %s\n", (sub), (text)); \
  } while (0)

static void test_caption_fig4(void) {
  Fig* f = malloc(sizeof *f);
  ulfArgs a = test_args(3);
  if (!f || !fig_load(f, UL_SCENES_DIR "/figures/fig4.ini", &a)) {
    UL_CHECK(0);
    free(f);
    return;
  }
  char fixed[4096], ov[1024];
  ulf_caption(&f->p, f->plans, &a, NULL, fixed, sizeof fixed, ov, sizeof ov);
  HAS(fixed, "N = 3");
  HAS(fixed, "M = 0.35 kg (a, b)");
  HAS(fixed, "L = 0.5 m (c, d)");
  HAS(fixed, "k, b as legend");
  HAS(fixed, "\xce\xbcn = 3, \xce\xbct = 0.07 (ratio 42.9)");
  HAS(fixed, "Cn = 3, Ct = 0.07 N s m");
  HAS(fixed, "a = 30\xc2\xb0");
  HAS(fixed, "\xcf\x89 = 2\xcf\x80 rad/s");
  HAS(fixed, "window [0, 2] s");
  HAS(fixed, "coulomb friction");
  HAS(fixed, "rtol = 1e-6");
  HAS(fixed, "native engine");
  HAS(fixed, "3 points per curve");
  UL_CHECK(strstr(fixed, "k = ") == NULL); /* k and b are the legend's */
  UL_CHECK(strstr(fixed, "g = ") == NULL); /* defaults that rarely change are left out */
  UL_CHECK(strcmp(ov, "--points 3 --set run.end=2") == 0);
  /* no overrides: an empty second line */
  ulfArgs none = test_args(0);
  none.nsets = 0;
  ulf_caption(&f->p, f->plans, &none, "bullet", fixed, sizeof fixed, ov, sizeof ov);
  UL_CHECK(ov[0] == '\0');
  HAS(fixed, "native engine (markers: bullet)");
  fig_free(f);
  free(f);
}

static void test_caption_fig6_fig8(void) {
  Fig* f = malloc(sizeof *f);
  ulfArgs a = test_args(2);
  char fixed[4096], ov[1024];
  if (f && fig_load(f, UL_SCENES_DIR "/figures/fig6.ini", &a)) {
    ulf_caption(&f->p, f->plans, &a, NULL, fixed, sizeof fixed, ov, sizeof ov);
    HAS(fixed, "\xce\xbcn, Cn as legend");
    HAS(fixed, "\xce\xbct = 0.07");
    HAS(fixed, "Ct = 0.07 N s m");
    HAS(fixed, "k = 1 N m/rad");
    HAS(fixed, "b = 0.1 N m s/rad");
    UL_CHECK(strstr(fixed, "\xce\xbcn = ") == NULL);
  } else {
    UL_CHECK(0);
  }
  if (f) fig_free(f);
  if (f && fig_load(f, UL_SCENES_DIR "/figures/fig8.ini", &a)) {
    ulf_caption(&f->p, f->plans, &a, NULL, fixed, sizeof fixed, ov, sizeof ov);
    HAS(fixed, "a, \xcf\x89 as legend");
    UL_CHECK(strstr(fixed, "a = ") == NULL);
  } else {
    UL_CHECK(0);
  }
  if (f) fig_free(f);
  free(f);
}

static void test_points_at_least_two(void) {
  ulfPreset* p = malloc(sizeof *p);
  char err[1024] = "";
  UL_CHECK(p && ulf_preset_load(UL_SCENES_DIR "/figures/fig6.ini", p, err, sizeof err) == UL_OK);
  if (!p) return;
  ulfArgs a = test_args(1);
  ulwPlan plan;
  UL_CHECK(ulf_panel_plan(p, &p->panels[0], &a, NULL, 0, &plan, err, sizeof err) == UL_ERR_RANGE);
  HAS(err, "at least 2");
  free(p);
}

static void test_preset_names(void) {
  char names[1024] = "", err[256] = "";
  UL_CHECK(ulf_preset_names(UL_SCENES_DIR "/figures", names, sizeof names, err, sizeof err) == UL_OK);
  HAS(names, "fig4 fig5 fig6 fig7 fig8 fig9");
  UL_CHECK(ulf_preset_names("/nonexistent/dir", names, sizeof names, err, sizeof err) == UL_ERR_IO);
}

static void test_preset_keys(void) {
  /* yaxis, label, yrange checks of the reader */
  static const char* const bad[] = {
      "[figure]\nstudy = t\n[panel]\nx = body.length=0.1:1:3\nyaxis = cubic\n",
      "[figure]\nstudy = t\n[panel]\nx = body.length=0.1:1:3\nyrange = 5:1\n",
      "[figure]\nstudy = t\n[panel]\nx = body.length=0.1:1:3\nyaxis = log\nyrange = -1:10\n",
      "[figure]\nstudy = t\n[legend]\nlabel = k\n[panel]\nx = body.length=0.1:1:3\n",
  };
  char path[] = "/tmp/ul_test_preset_XXXXXX";
  int fd = mkstemp(path);
  UL_CHECK(fd >= 0);
  if (fd < 0) return;
  close(fd);
  ulfPreset* p = malloc(sizeof *p);
  for (size_t i = 0; p && i < sizeof bad / sizeof bad[0]; ++i) {
    FILE* f = fopen(path, "w");
    if (!f) break;
    fputs(bad[i], f);
    fclose(f);
    char err[512] = "";
    UL_CHECK(ulf_preset_load(path, p, err, sizeof err) == UL_ERR_PARSE);
    UL_CHECK(strstr(err, path) != NULL);
  }
  FILE* f = fopen(path, "w");
  if (f && p) {
    fputs("[figure]\nstudy = t\n[legend]\nvary = body.stiffness=1,2\nnames = k1,k2\nlabel = k [N m/rad]\n"
          "[panel]\nx = body.length=0.1:1:3\nyaxis = log\n",
          f);
    fclose(f);
    char err[512] = "";
    UL_CHECK(ulf_preset_load(path, p, err, sizeof err) == UL_OK);
    UL_CHECK(p->panels[0].yaxis == ULF_Y_LOG);
    UL_CHECK(strcmp(p->legend[0].label, "k [N m/rad]") == 0);
  }
  free(p);
  remove(path);
}

/* ---- drawing synthetic data --------------------------------------------------------------- */

static const char* const kPreset =
    "[figure]\n"
    "title = Test figure: COT #gw\n"
    "metric = cot\n"
    "ylabel = COT [J kg#u-1#d m#u-1#d]\n"
    "study = test\n"
    "[legend]\n"
    "vary = body.stiffness=1,2\n"
    "names = k1 = 1,k2 = 2\n"
    "label = stiffness k\n"
    "vary = body.damping=0,0.1\n"
    "names = b1 = 0,b2 = 0.1\n"
    "label = damping b\n"
    "[panel]\n"
    "label = a\n"
    "title = dry\n"
    "set = environment.kind=dry\n"
    "x = body.length=0.1:1:6\n"
    "xlabel = L [m]\n"
    "yaxis = log\n"
    "[panel]\n"
    "label = b\n"
    "title = viscous\n"
    "set = environment.kind=viscous\n"
    "x = body.length=0.1:1:6\n"
    "xlabel = L [m]\n";

typedef struct Synth {
  char dir[64];
  char preset[128];
  ulfPreset p;
  ulwPlan plans[2];
  double y[2][24], d[2][24];
  ulfSeries s[2];
} Synth;

/* reversed: curve 0 of panel a reverses at x points 2..3 (COT -1e4, -300) */
static int synth_make(Synth* z, int reversed) {
  memset(z, 0, sizeof *z);
  snprintf(z->dir, sizeof z->dir, "/tmp/ul_test_fig_XXXXXX");
  if (!mkdtemp(z->dir)) return 0;
  snprintf(z->preset, sizeof z->preset, "%s/test.ini", z->dir);
  FILE* f = fopen(z->preset, "w");
  if (!f) return 0;
  fputs(kPreset, f);
  fclose(f);
  char err[1024] = "";
  if (ulf_preset_load(z->preset, &z->p, err, sizeof err) != UL_OK) {
    fprintf(stderr, "    %s\n", err);
    return 0;
  }
  ulfArgs a = test_args(0);
  a.nsets = 0;
  for (int k = 0; k < 2; ++k) {
    if (ulf_panel_plan(&z->p, &z->p.panels[k], &a, NULL, 0, &z->plans[k], err, sizeof err) != UL_OK) {
      fprintf(stderr, "    %s\n", err);
      return 0;
    }
    for (int c = 0; c < 4; ++c) {
      for (int i = 0; i < 6; ++i) {
        z->y[k][c * 6 + i] = (1.0 + c) * (1.0 + 0.3 * i);
        z->d[k][c * 6 + i] = 1.0;
      }
    }
    z->s[k] = (ulfSeries){&z->plans[k], z->y[k], z->d[k]};
  }
  z->y[0][4] = NAN; /* a failed point: a gap */
  if (reversed) {
    z->y[0][1] = 9000; /* diverging before the reversal */
    z->y[0][2] = -1e4;
    z->d[0][2] = -1e-4;
    z->y[0][3] = -300;
    z->d[0][3] = -0.01;
  }
  return 1;
}

static void synth_free(Synth* z) {
  ulw_plan_destroy(&z->plans[0]);
  ulw_plan_destroy(&z->plans[1]);
  remove(z->preset);
  rmdir(z->dir);
}

/* Entries of a directory besides . and .. */
static int dir_entries(const char* dir) {
  DIR* d = opendir(dir);
  if (!d) return -1;
  int n = 0;
  for (struct dirent* e = readdir(d); e; e = readdir(d)) {
    if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) ++n;
  }
  closedir(d);
  return n;
}

static int file_starts(const char* path, const char* magic, size_t n) {
  FILE* f = fopen(path, "rb");
  if (!f) return 0;
  char b[16] = {0};
  const size_t r = fread(b, 1, n, f);
  fclose(f);
  return r == n && memcmp(b, magic, n) == 0;
}

static int file_contains(const char* path, const char* text) {
  FILE* f = fopen(path, "rb");
  if (!f) return 0;
  static char buf[1 << 20];
  const size_t r = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  const size_t n = strlen(text);
  for (size_t i = 0; i + n <= r; ++i) {
    if (memcmp(buf + i, text, n) == 0) return 1;
  }
  return 0;
}

static void test_plot_formats(void) {
  if (!ulf_have_plplot()) {
    printf("     (skipped: built without PLplot)\n");
    return;
  }
  Synth* z = malloc(sizeof *z);
  if (!z || !synth_make(z, 1)) {
    UL_CHECK(0);
    free(z);
    return;
  }
  const char* const sets[] = {"run.end=5"};
  ulfArgs a = test_args(6);
  a.sets = sets;
  static const char* const ext[3] = {"png", "svg", "pdf"};
  for (int fmt = 0; fmt < 3; ++fmt) {
    char out[128], log[1024] = "x", err[1024] = "";
    snprintf(out, sizeof out, "%s/fig.%s", z->dir, ext[fmt]);
    ulfPlotOpts o = ulf_plot_opts_default();
    o.out = out;
    o.width = 600;
    o.height = 420;
    o.args = &a;
    o.command = "undulab figure test --points 6";
    o.log = log;
    o.log_sz = sizeof log;
    const ulStatus st = ulf_plot(&z->p, z->s, &o, err, sizeof err);
    UL_CHECK(st == UL_OK);
    if (st != UL_OK) fprintf(stderr, "    %s\n", err);
    UL_CHECK(log[0] == '\0'); /* PLplot said nothing */
    if (log[0]) fprintf(stderr, "    PLplot: %s\n", log);
    if (fmt == 0) {
      UL_CHECK(file_starts(out, "\x89PNG\r\n\x1a\n", 8));
      char desc[4096] = "";
      UL_CHECK(ulf_png_get_text(out, "Description", desc, sizeof desc) == 1);
      HAS(desc, "Fixed: N = 3");
      HAS(desc, "k, b as legend");
      HAS(desc, "--points 6 --set run.end=5");
      UL_CHECK(ulf_png_get_text(out, "Command", desc, sizeof desc) == 1);
      UL_CHECK(strcmp(desc, "undulab figure test --points 6") == 0);
      UL_CHECK(ulf_png_get_text(out, "Title", desc, sizeof desc) == 1);
      UL_CHECK(strcmp(desc, "Test figure: COT \xcf\x89") == 0);
      UL_CHECK(ulf_png_get_text(out, "Software", desc, sizeof desc) == 1 &&
               strncmp(desc, "undulab ", 8) == 0);
    } else if (fmt == 1) {
      UL_CHECK(file_starts(out, "<?xml", 5));
      UL_CHECK(file_contains(out, "<svg"));
      UL_CHECK(file_contains(out, "<desc>Fixed: N = 3"));
      UL_CHECK(file_contains(out, "</svg>"));
    } else {
      UL_CHECK(file_starts(out, "%PDF-", 5));
      UL_CHECK(file_contains(out, "/Subject <FEFF"));
      UL_CHECK(file_contains(out, "%%EOF"));
    }
    remove(out);
    UL_CHECK(dir_entries(z->dir) == 1); /* the preset only: no temporary file left */
  }
  /* refused: unknown extension, bad size; nothing written */
  char out[128], err[1024] = "";
  snprintf(out, sizeof out, "%s/fig.svgz", z->dir);
  ulfPlotOpts o = ulf_plot_opts_default();
  o.out = out;
  UL_CHECK(ulf_plot(&z->p, z->s, &o, err, sizeof err) == UL_ERR_ARG);
  HAS(err, "unknown format");
  snprintf(out, sizeof out, "%s/fig.png", z->dir);
  o.width = 50;
  UL_CHECK(ulf_plot(&z->p, z->s, &o, err, sizeof err) == UL_ERR_ARG);
  /* a directory that does not exist: an I/O error, not an exit inside PLplot */
  o.width = 400;
  o.height = 300;
  snprintf(out, sizeof out, "%s/no/such/dir/fig.png", z->dir);
  UL_CHECK(ulf_plot(&z->p, z->s, &o, err, sizeof err) == UL_ERR_IO);
  synth_free(z);
  free(z);
}

static void test_plot_empty_data_no_warnings(void) {
  if (!ulf_have_plplot()) return;
  Synth* z = malloc(sizeof *z);
  if (!z || !synth_make(z, 0)) {
    UL_CHECK(0);
    free(z);
    return;
  }
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < 24; ++i) z->y[k][i] = NAN; /* every point failed */
  }
  char out[128], log[1024] = "", err[1024] = "";
  snprintf(out, sizeof out, "%s/empty.png", z->dir);
  ulfPlotOpts o = ulf_plot_opts_default();
  o.out = out;
  o.width = 400;
  o.height = 300;
  o.log = log;
  o.log_sz = sizeof log;
  UL_CHECK(ulf_plot(&z->p, z->s, &o, err, sizeof err) == UL_OK);
  UL_CHECK(log[0] == '\0');
  if (log[0]) fprintf(stderr, "    PLplot: %s\n", log);
  remove(out);
  synth_free(z);
  free(z);
}

#ifdef UL_TEST_HAVE_PNG
/* Pixels of colour rgb (exact) in the PNG, and their bounding box. */
typedef struct Count {
  long n;
  int x0, y0, x1, y1;
} Count;

static unsigned char* read_rgb(const char* path, int* w, int* h) {
  png_image im;
  memset(&im, 0, sizeof im);
  im.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&im, path)) return NULL;
  im.format = PNG_FORMAT_RGB;
  unsigned char* buf = malloc(PNG_IMAGE_SIZE(im));
  if (!buf || !png_image_finish_read(&im, NULL, buf, 0, NULL)) {
    free(buf);
    png_image_free(&im);
    return NULL;
  }
  *w = (int)im.width;
  *h = (int)im.height;
  return buf;
}

static Count count_color(const unsigned char* px, int w, int h, unsigned rgb, int bx0, int by0,
                         int bx1, int by1, int tol) {
  Count c = {0, w, h, -1, -1};
  for (int y = by0; y <= by1 && y < h; ++y) {
    for (int x = bx0; x <= bx1 && x < w; ++x) {
      const unsigned char* p = px + 3 * ((size_t)y * (size_t)w + (size_t)x);
      if (abs(p[0] - (int)((rgb >> 16) & 0xff)) <= tol && abs(p[1] - (int)((rgb >> 8) & 0xff)) <= tol &&
          abs(p[2] - (int)(rgb & 0xff)) <= tol) {
        c.n++;
        if (x < c.x0) c.x0 = x;
        if (y < c.y0) c.y0 = y;
        if (x > c.x1) c.x1 = x;
        if (y > c.y1) c.y1 = y;
      }
    }
  }
  return c;
}

static void test_plot_reversed_band_pixels(void) {
  if (!ulf_have_plplot()) return;
  for (int reversed = 0; reversed <= 1; ++reversed) {
    Synth* z = malloc(sizeof *z);
    if (!z || !synth_make(z, reversed)) {
      UL_CHECK(0);
      free(z);
      return;
    }
    char out[128], err[1024] = "";
    snprintf(out, sizeof out, "%s/band.png", z->dir);
    ulfPlotOpts o = ulf_plot_opts_default();
    o.out = out;
    o.width = 800;
    o.height = 560;
    UL_CHECK(ulf_plot(&z->p, z->s, &o, err, sizeof err) == UL_OK);
    const char* keep = getenv("UL_TEST_FIGURE_KEEP"); /* a directory: keep the picture */
    if (keep) {
      char cmd[512];
      snprintf(cmd, sizeof cmd, "cp %s %s/band%d.png", out, keep, reversed);
      if (system(cmd) != 0) fprintf(stderr, "    could not keep %s\n", out);
    }
    int w = 0, h = 0;
    unsigned char* px = read_rgb(out, &w, &h);
    UL_CHECK(px != NULL && w == 800 && h == 560);
    if (px) {
      /* the band's grey (#ebeef2), in the left half (panel a) only */
      const Count band = count_color(px, w, h, 0xebeef2, 0, 0, w - 1, h - 1, 0);
      if (!reversed) {
        UL_CHECK(band.n == 0);
      } else {
        UL_CHECK(band.n > 2000);
        UL_CHECK(band.x1 < w / 2);
        /* the reversed curve (k1 b1: Okabe-Ito blue #0072B2) is drawn inside the band */
        const Count blue = count_color(px, w, h, 0x0072b2, band.x0, band.y0, band.x1, band.y1, 40);
        UL_CHECK(blue.n > 10);
        /* and the band sits under the forward part: forward blue above its top */
        const Count above = count_color(px, w, h, 0x0072b2, band.x0, 0, band.x1, band.y0 - 8, 40);
        UL_CHECK(above.n > 10);
      }
      free(px);
    }
    remove(out);
    synth_free(z);
    free(z);
  }
}
#endif

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_point_kind);
  UL_RUN(test_segments_split_at_reversal);
  UL_RUN(test_segments_by_distance);
  UL_RUN(test_format_of);
  UL_RUN(test_num_and_text);
  UL_RUN(test_png_chunks);
  UL_RUN(test_caption_fig4);
  UL_RUN(test_caption_fig6_fig8);
  UL_RUN(test_points_at_least_two);
  UL_RUN(test_preset_names);
  UL_RUN(test_preset_keys);
  UL_RUN(test_plot_formats);
  UL_RUN(test_plot_empty_data_no_warnings);
#ifdef UL_TEST_HAVE_PNG
  UL_RUN(test_plot_reversed_band_pixels);
#endif
  return ul_test_finish();
}
