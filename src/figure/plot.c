/* undulab figures: drawing a figure with PLplot's cairo drivers (pngcairo, svgcairo,
 * pdfcairo), chosen by the output's extension.
 *
 * Page: the title on top, up to four panels (a) (b) / (c) (d), the legend on the
 * right, the caption under the panels (fixed parameters; the program's overrides on a
 * line of their own, in vermillion). Curves: colour by the first legend axis, line
 * style and marker by the second (third: marker), Okabe-Ito colours. Each curve is
 * drawn run by run (ulf_segments): forward runs as lines with markers every few
 * points; reversed runs never joined to forward ones. A panel whose reversed values
 * are negative (COT, speed, distance) gets a grey band under it where they are drawn
 * on a log scale of their magnitude (-10, -100, ... downwards); in other panels
 * (efficiency) reversed points are crosses. A panel may put its forward values on a
 * log axis (preset yaxis = log), which keeps the divergence of COT near a reversal
 * (distance -> 0) in view instead of a spike off the top.
 *
 * PLplot prints warnings on stderr and calls exit() on fatal errors: while it draws,
 * file descriptor 2 goes to a temporary file whose text comes back in o->log, and an
 * exit handler jumps back here (PLplot's stream is then not reusable; the call returns
 * UL_ERR_BACKEND). Nothing is printed; the process never exits.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "outfile.h"
#include "figure_internal.h"
#include "ul/figure.h"

#ifdef UL_HAVE_PLPLOT
#include <setjmp.h>
#include <plplot.h>
#endif

#ifndef UL_VERSION
#define UL_VERSION "unknown"
#endif

int ulf_format_of(const char* path) {
  static const char* const ext[ULF_FORMAT_COUNT] = {".png", ".svg", ".pdf"};
  const size_t n = path ? strlen(path) : 0;
  for (int f = 0; f < ULF_FORMAT_COUNT; ++f) {
    if (n > 4 && strcasecmp(path + n - 4, ext[f]) == 0) return f;
  }
  return -1;
}

const char* ulf_format_name(ulfFormat f) {
  static const char* const names[ULF_FORMAT_COUNT] = {"png", "svg", "pdf"};
  return (f >= 0 && f < ULF_FORMAT_COUNT) ? names[f] : "?";
}

ulfPlotOpts ulf_plot_opts_default(void) {
  ulfPlotOpts o;
  memset(&o, 0, sizeof o);
  o.width = 1200;
  o.height = 840;
  return o;
}

int ulf_have_plplot(void) {
#ifdef UL_HAVE_PLPLOT
  return 1;
#else
  return 0;
#endif
}

#ifdef UL_HAVE_PLPLOT

/* ---- colours, styles, markers ------------------------------------------------------------ */

enum {
  COL_BG = 0,
  COL_INK,
  COL_GRID,
  COL_BAND,
  COL_ZERO,
  COL_WARN,
  COL_PAL /* first palette entry */
};

/* Okabe & Ito (2008), "Color universal design", in an order that keeps the first four
 * far apart (yellow last: weak on white). */
static const unsigned kPalette[] = {0x0072B2, 0xD55E00, 0x009E73, 0xCC79A7,
                                    0xE69F00, 0x56B4E9, 0x000000, 0xF0E442};
#define NPAL ((int)(sizeof kPalette / sizeof kPalette[0]))

/* PLplot scales its characters with the square root of the page area; line widths and
 * dash lengths are absolute (pixels, micrometres): scale them the same way, so that a
 * small figure looks like a large one scaled down. 1 at 1200 x 840. */
static double g_page = 1.0;

static void chr_size(double s) { plschr(0.0, s); }
static void line_width(double w) { plwidth(w * g_page); }

static void set_col(int i, unsigned rgb) {
  plscol0(i, (PLINT)((rgb >> 16) & 0xff), (PLINT)((rgb >> 8) & 0xff), (PLINT)(rgb & 0xff));
}

/* line styles (PLplot plstyl: mark and space lengths in micrometres) */
#define NSTYLE 4
static void set_style(int s) {
  static const PLINT mark[NSTYLE][2] = {{0, 0}, {4200, 0}, {600, 0}, {4200, 700}};
  static const PLINT space[NSTYLE][2] = {{0, 0}, {2100, 0}, {1300, 0}, {1300, 1300}};
  static const PLINT nels[NSTYLE] = {0, 1, 1, 2};
  s %= NSTYLE;
  if (nels[s] == 0) {
    pllsty(1);
  } else {
    PLINT m[2], sp[2];
    for (int i = 0; i < nels[s]; ++i) {
      m[i] = (PLINT)lround(mark[s][i] * g_page);
      sp[i] = (PLINT)lround(space[s][i] * g_page);
    }
    plstyl(nels[s], m, sp);
  }
}

/* markers: filled circle, square, triangle, diamond; reversed: a cross; overlay: ring */
#define NMARK 4
static const char* const kMarker[NMARK] = {"\xe2\x97\x8f", "\xe2\x96\xa0", "\xe2\x96\xb2",
                                           "\xe2\x97\x86"};
static const double kMarkerScale[NMARK] = {0.62, 0.62, 0.62, 0.80};
#define MARK_REVERSED "\xc3\x97"
#define MARK_OVERLAY "\xe2\x97\x8b"

typedef struct Curve {
  int color;   /* colour index (cmap0) */
  int style;   /* 0..NSTYLE-1 */
  int marker;  /* 0..NMARK-1 */
} Curve;

/* The value index of each legend axis for combination c (row-major, last fastest). */
static void combo_index(const ulwPlan* plan, int nlegend, size_t c, int* vi) {
  for (int i = nlegend - 1; i >= 0; --i) {
    vi[i] = (int)(c % (size_t)plan->axes[i].count);
    c /= (size_t)plan->axes[i].count;
  }
}

static Curve curve_of(const ulwPlan* plan, int nlegend, size_t c) {
  int vi[ULW_MAX_AXES] = {0};
  combo_index(plan, nlegend, c, vi);
  Curve cv = {COL_PAL, 0, 0};
  if (nlegend == 1) {
    cv.color = COL_PAL + vi[0] % NPAL;
    cv.style = vi[0] % NSTYLE;
    cv.marker = vi[0] % NMARK;
  } else if (nlegend >= 2) {
    cv.color = COL_PAL + vi[0] % NPAL;
    cv.style = vi[1] % NSTYLE;
    cv.marker = (nlegend >= 3 ? vi[2] : vi[1]) % NMARK;
  }
  return cv;
}

/* PLplot text: '#' is its escape character */
static void pl_escape(const char* s, char* out, size_t sz) {
  size_t n = 0;
  for (; *s && n + 2 < sz; ++s) {
    if (*s == '#') out[n++] = '#';
    out[n++] = *s;
  }
  out[n] = '\0';
}

static void mark(double x, double y, const char* glyph, double scale) {
  PLFLT px = x, py = y;
  chr_size(scale);
  plstring(1, &px, &py, glyph);
}

/* ---- axis labels ---------------------------------------------------------------------- */

/* a decade 10^k as text: 0.01 ... 100 written out, else 10^k; sign: -1 for the band */
static void decade_text(int k, int sign, char* out, size_t sz) {
  const char* minus = sign < 0 ? "\xe2\x88\x92" : "";
  if (k >= -2 && k <= 2) {
    char b[16];
    ulf_num(pow(10.0, k), b, sizeof b);
    snprintf(out, sz, "%s%s", minus, b);
  } else {
    snprintf(out, sz, "%s10#u%d#d", minus, k);
  }
}

/* label callback of log axes (PLplot hands the log10 of the value) */
static void label_log(PLINT axis, PLFLT v, char* out, PLINT len, PLPointer data) {
  (void)axis;
  (void)data;
  decade_text((int)lround(v), 1, out, (size_t)len);
}

/* the reversed band: window value w = -log10|y|; the top decade (nearest zero) is not
 * labelled, so that its label cannot run into the lowest one of the panel above */
static void label_band(PLINT axis, PLFLT v, char* out, PLINT len, PLPointer data) {
  const double top = data ? *(const double*)data : INFINITY;
  (void)axis;
  if (fabs(v - top) < 1e-9) {
    out[0] = '\0';
    return;
  }
  decade_text((int)lround(-v), -1, out, (size_t)len);
}

/* ---- one panel --------------------------------------------------------------------------- */

/* Scratch space, allocated before PLplot starts (an exit of PLplot jumps past frees). */
typedef struct Scratch {
  double* ysc;        /* scaled values of a panel (total) */
  double* dist;       /* distances (total; NAN = unknown) */
  double* pick;       /* values that set a range (total) */
  ulfSegment* segs;   /* a curve's runs (nx) */
  double *xs, *ys, *tx, *ty; /* one run's points and polyline pieces (nx) */
} Scratch;

typedef struct Box {
  double x0, x1, y0, y1; /* normalised device coordinates */
} Box;

static double to_log(double v) { return v > 0 ? log10(v) : NAN; }

/* Draws a polyline of the finite (x, y) pairs, broken at non-finite y. */
static void polyline(const double* x, const double* y, size_t n, double* xs, double* ys) {
  size_t m = 0;
  for (size_t i = 0; i <= n; ++i) {
    const double v = i < n ? y[i] : NAN;
    if (isfinite(v)) {
      xs[m] = x[i];
      ys[m] = v;
      ++m;
    } else {
      if (m > 1) plline((PLINT)m, xs, ys);
      m = 0;
    }
  }
}

static void fill_box(double x0, double x1, double y0, double y1, int col) {
  PLFLT bx[4] = {x0, x1, x1, x0}, by[4] = {y0, y0, y1, y1};
  plcol0(col);
  plfill(4, bx, by);
}

static void draw_panel(const ulfPreset* p, int k, const ulfSeries* s, const ulfSeries* ov,
                       Box box, Scratch* w) {
  const ulfPanel* pn = &p->panels[k];
  const ulwPlan* plan = s->plan;
  const int nleg = p->nlegend;
  const ulwAxis* xa = &plan->axes[plan->naxes - 1];
  const size_t nx = (size_t)xa->count;
  const size_t total = ulw_plan_total(plan);
  const size_t ncombo = total / nx;
  const int xlog = xa->log != 0;
  const int ylog = pn->yaxis == ULF_Y_LOG;

  /* values, kinds and whether reversed runs get the band */
  int band = 0;
  for (size_t i = 0; i < total; ++i) {
    w->ysc[i] = s->y[i] * p->yscale;
    w->dist[i] = s->distance ? s->distance[i] : NAN;
    if (ulf_point_kind(w->ysc[i], w->dist[i]) == ULF_POINT_REVERSED && w->ysc[i] < 0) band = 1;
  }
  /* x: the grid's numbers (log10 for a log-spaced axis) */
  double x0 = xa->numbers[0], x1 = xa->numbers[nx - 1];
  if (x1 < x0) {
    const double t = x0;
    x0 = x1;
    x1 = t;
  }
  if (xlog && x0 > 0) {
    x0 = log10(x0);
    x1 = log10(x1);
  }
  if (!(x1 > x0)) x1 = x0 + 1;

  /* y range of the main part: the forward values when reversed runs have the band */
  double lo = 0, hi = 1;
  {
    double* pick = w->pick;
    size_t m = 0;
    for (size_t i = 0; i < total; ++i) {
      const ulfPointKind kd = ulf_point_kind(w->ysc[i], w->dist[i]);
      if (kd == ULF_POINT_MISSING) continue;
      if (band && kd == ULF_POINT_REVERSED && w->ysc[i] < 0) continue;
      pick[m++] = w->ysc[i];
    }
    if (pn->ylo < pn->yhi) {
      lo = ylog ? log10(pn->ylo) : pn->ylo;
      hi = ylog ? log10(pn->yhi) : pn->yhi;
    } else if (ylog) {
      int a = 0, b = 1;
      ulf_range_decades(pick, m, 8, &a, &b);
      lo = a;
      hi = b;
    } else {
      ulf_range_linear(pick, m, &lo, &hi);
    }
    if (!(hi > lo)) hi = lo + 1;
  }
  /* decades of the band: |y| of the negative reversed values */
  int blo = 0, bhi = 1;
  if (band) {
    double* mag = w->pick;
    size_t m = 0;
    for (size_t i = 0; i < total; ++i) {
      if (ulf_point_kind(w->ysc[i], w->dist[i]) == ULF_POINT_REVERSED && w->ysc[i] < 0) {
        mag[m++] = -w->ysc[i];
      }
    }
    ulf_range_decades(mag, m, 7, &blo, &bhi);
    if (bhi - blo < 2) blo = bhi - 2; /* two decades at least: one labelled inside */
  }

  Box mainb = box, bandb = box;
  const double gap = 0.022;
  if (band) {
    const double h = box.y1 - box.y0;
    bandb.y1 = box.y0 + 0.34 * h;
    mainb.y0 = bandb.y1 + gap;
  }

  /* ---- main part: frame, grid, zero line ---- */
  const double tick_scale = 0.70;
  chr_size(tick_scale);
  plvpor(mainb.x0, mainb.x1, mainb.y0, mainb.y1);
  plwind(x0, x1, lo, hi);
  char xopt[16], yopt[16];
  snprintf(xopt, sizeof xopt, "bcst%s%s", band ? "" : "n", xlog ? "l" : "");
  snprintf(yopt, sizeof yopt, "bcnstv%s", ylog ? "lo" : "");
  line_width(0.6);
  plcol0(COL_GRID);
  pllsty(1);
  plbox(xlog ? "gl" : "g", 0.0, 0, ylog ? "gl" : "g", ylog ? 1.0 : 0.0, 0);
  if (!ylog && lo < 0 && hi > 0) {
    plcol0(COL_ZERO);
    line_width(1.0);
    set_style(1);
    pljoin(x0, 0.0, x1, 0.0);
    pllsty(1);
  }
  plcol0(COL_INK);
  line_width(1.0);
  if (ylog) plslabelfunc(label_log, NULL);
  plbox(xopt, 0.0, 0, yopt, ylog ? 1.0 : 0.0, 0);
  if (ylog) plslabelfunc(NULL, NULL);

  /* ---- curves in the main part ---- */
  const size_t step = nx >= 12 ? (nx + 5) / 6 : 1; /* markers every few points */
  for (size_t c = 0; c < ncombo; ++c) {
    const Curve cv = curve_of(plan, nleg, c);
    const double* yc = w->ysc + c * nx;
    const double* dc = w->dist + c * nx;
    const size_t ns = ulf_segments(yc, dc, nx, w->segs);
    for (size_t g = 0; g < ns; ++g) {
      const ulfSegment sg = w->segs[g];
      if (sg.kind == ULF_POINT_REVERSED && band) continue;
      const size_t len = sg.end - sg.begin;
      double *xs = w->xs, *ys = w->ys, *tx = w->tx, *ty = w->ty;
      for (size_t i = 0; i < len; ++i) {
        const double xv0 = xa->numbers[sg.begin + i];
        xs[i] = xlog ? to_log(xv0) : xv0;
        ys[i] = ylog ? to_log(yc[sg.begin + i]) : yc[sg.begin + i];
      }
      plcol0(cv.color);
      if (sg.kind == ULF_POINT_FORWARD) {
        line_width(2.0);
        set_style(cv.style);
        polyline(xs, ys, len, tx, ty);
        pllsty(1);
        for (size_t i = 0; i < len; ++i) {
          const size_t gi = sg.begin + i;
          const int due = (gi + (size_t)cv.style * (step / 2 + 1) + (size_t)(cv.color - COL_PAL)) %
                              step == 0;
          if ((due || len == 1) && isfinite(ys[i]) && ys[i] >= lo && ys[i] <= hi) {
            mark(xs[i], ys[i], kMarker[cv.marker], kMarkerScale[cv.marker]);
          }
        }
      } else {
        /* reversed, no band (efficiency): crosses, no line */
        for (size_t i = 0; i < len; ++i) {
          if (isfinite(ys[i]) && ys[i] >= lo && ys[i] <= hi) mark(xs[i], ys[i], MARK_REVERSED, 0.75);
        }
      }
    }
  }
  /* the overlay engine's values: rings */
  if (ov && ov->plan && ov->y) {
    const ulwAxis* ox = &ov->plan->axes[ov->plan->naxes - 1];
    plcol0(COL_INK);
    for (size_t c = 0; c < ncombo; ++c) {
      for (int i = 0; i < ox->count; ++i) {
        const size_t gi = c * (size_t)ox->count + (size_t)i;
        double v = ov->y[gi] * p->yscale;
        const ulfPointKind kd = ulf_point_kind(v, ov->distance ? ov->distance[gi] : NAN);
        if (kd == ULF_POINT_MISSING || (band && kd == ULF_POINT_REVERSED && v < 0)) continue;
        if (ylog) v = to_log(v);
        const double xv0 = xlog ? to_log(ox->numbers[i]) : ox->numbers[i];
        if (isfinite(v) && v >= lo && v <= hi) mark(xv0, v, MARK_OVERLAY, 0.8);
      }
    }
  }

  /* ---- the band of reversed runs ---- */
  if (band) {
    plvpor(bandb.x0, bandb.x1, bandb.y0, bandb.y1);
    plwind(x0, x1, -(double)bhi, -(double)blo);
    fill_box(x0, x1, -(double)bhi, -(double)blo, COL_BAND);
    chr_size(tick_scale);
    plcol0(COL_INK);
    line_width(1.0);
    pllsty(1);
    double band_top = -(double)blo;
    plslabelfunc(label_band, &band_top);
    const int span = bhi - blo;
    snprintf(xopt, sizeof xopt, "bcnst%s", xlog ? "l" : "");
    plbox(xopt, 0.0, 0, "bcnstvo", span <= 3 ? 1.0 : (double)((span + 2) / 3), 1);
    plslabelfunc(NULL, NULL);
    for (size_t c = 0; c < ncombo; ++c) {
      const Curve cv = curve_of(plan, nleg, c);
      const double* yc = w->ysc + c * nx;
      const double* dc = w->dist + c * nx;
      const size_t ns = ulf_segments(yc, dc, nx, w->segs);
      for (size_t g = 0; g < ns; ++g) {
        const ulfSegment sg = w->segs[g];
        if (sg.kind != ULF_POINT_REVERSED) continue;
        const size_t len = sg.end - sg.begin;
        double *xs = w->xs, *ys = w->ys, *tx = w->tx, *ty = w->ty;
        for (size_t i = 0; i < len; ++i) {
          const double xv0 = xa->numbers[sg.begin + i];
          const double v = yc[sg.begin + i];
          xs[i] = xlog ? to_log(xv0) : xv0;
          ys[i] = v < 0 ? -log10(-v) : NAN;
        }
        plcol0(cv.color);
        line_width(1.4);
        set_style(cv.style);
        polyline(xs, ys, len, tx, ty);
        pllsty(1);
        for (size_t i = 0; i < len; ++i) {
          if (isfinite(ys[i])) mark(xs[i], ys[i], MARK_REVERSED, 0.75);
        }
      }
    }
    if (ov && ov->plan && ov->y) {
      const ulwAxis* ox = &ov->plan->axes[ov->plan->naxes - 1];
      plcol0(COL_INK);
      for (size_t c = 0; c < ncombo; ++c) {
        for (int i = 0; i < ox->count; ++i) {
          const size_t gi = c * (size_t)ox->count + (size_t)i;
          const double v = ov->y[gi] * p->yscale;
          const ulfPointKind kd = ulf_point_kind(v, ov->distance ? ov->distance[gi] : NAN);
          if (kd != ULF_POINT_REVERSED || !(v < 0)) continue;
          const double wv = -log10(-v);
          const double xv0 = xlog ? to_log(ox->numbers[i]) : ox->numbers[i];
          if (wv >= -(double)bhi && wv <= -(double)blo) mark(xv0, wv, MARK_OVERLAY, 0.8);
        }
      }
    }
    plcol0(COL_INK);
    chr_size(0.62);
    plmtex("r", 1.2, 0.5, 0.5, "reversed");
  }

  /* ---- title and axis labels over the whole panel ---- */
  plvpor(box.x0, box.x1, box.y0, box.y1);
  plcol0(COL_INK);
  chr_size(0.80);
  char title[ULF_TXT + 16];
  snprintf(title, sizeof title, "(%s) %s", pn->label, pn->title);
  plmtex("t", 1.2, 0.5, 0.5, title);
  chr_size(0.75);
  plmtex("b", 3.0, 0.5, 0.5, pn->xlabel);
  plmtex("l", 4.6, 0.5, 0.5, p->ylabel);
}

/* ---- legend -------------------------------------------------------------------------------- */

typedef struct Entry {
  int kind;           /* 0 heading, 1 line (+marker), 2 marker only, 3 blank */
  int color, style;   /* style < 0: no line */
  const char* glyph;  /* marker (NULL: none) */
  double gscale;
  char text[ULF_TXT + 64];
} Entry;

static void draw_legend(const ulfPreset* p, const ulwPlan* plan, const char* overlay_label,
                        int any_reversed, Box box) {
  Entry e[64];
  int n = 0;
  const int nleg = p->nlegend;
#define PUSH(K, C, S, G, GS, ...)                                       \
  do {                                                                  \
    if (n < 64) {                                                       \
      e[n].kind = (K);                                                  \
      e[n].color = (C);                                                 \
      e[n].style = (S);                                                 \
      e[n].glyph = (G);                                                 \
      e[n].gscale = (GS);                                               \
      snprintf(e[n].text, sizeof e[n].text, __VA_ARGS__);               \
      ++n;                                                              \
    }                                                                   \
  } while (0)
  if (nleg == 1) {
    if (p->legend[0].label[0]) PUSH(0, COL_INK, -1, NULL, 0, "%s", p->legend[0].label);
    for (int v = 0; v < plan->axes[0].count && v < ULF_MAX_NAMES; ++v) {
      PUSH(1, COL_PAL + v % NPAL, v % NSTYLE, kMarker[v % NMARK], kMarkerScale[v % NMARK], "%s",
           p->legend[0].names[v]);
    }
  } else if (nleg >= 2) {
    /* one block per axis: colours, then line styles with markers (then markers) */
    for (int a = 0; a < nleg; ++a) {
      if (a) PUSH(3, COL_INK, -1, NULL, 0, "%s", "");
      PUSH(0, COL_INK, -1, NULL, 0, "%s", p->legend[a].label[0] ? p->legend[a].label : "");
      for (int v = 0; v < plan->axes[a].count && v < ULF_MAX_NAMES; ++v) {
        if (a == 0) {
          PUSH(1, COL_PAL + v % NPAL, 0, NULL, 0, "%s", p->legend[a].names[v]);
        } else if (a == 1) {
          PUSH(1, COL_INK, v % NSTYLE, nleg >= 3 ? NULL : kMarker[v % NMARK],
               kMarkerScale[v % NMARK], "%s", p->legend[a].names[v]);
        } else {
          PUSH(2, COL_INK, -1, kMarker[v % NMARK], kMarkerScale[v % NMARK], "%s",
               p->legend[a].names[v]);
        }
      }
    }
  }
  if (any_reversed || overlay_label) PUSH(3, COL_INK, -1, NULL, 0, "%s", "");
  if (any_reversed) PUSH(2, COL_INK, -1, MARK_REVERSED, 0.75, "%s", "reversed (D < 0)");
  if (overlay_label) {
    char t[ULF_TXT];
    pl_escape(overlay_label, t, sizeof t);
    PUSH(2, COL_INK, -1, MARK_OVERLAY, 0.8, "%s", t);
  }
#undef PUSH
  if (n == 0) return;
  /* rows of fixed height from the top of the box; the frame fits the rows */
  const double row = 0.034;
  double h = row * (n + 0.6);
  if (h > box.y1 - box.y0) h = box.y1 - box.y0;
  const double dy = h / (n + 0.6);
  plvpor(box.x0, box.x1, box.y1 - h, box.y1);
  plwind(0, 1, 0, 1);
  fill_box(0, 1, 0, 1, COL_BG);
  plcol0(COL_INK);
  line_width(0.8);
  pllsty(1);
  plbox("bc", 0, 0, "bc", 0, 0);
  for (int i = 0; i < n; ++i) {
    const double y = 1.0 - (0.3 + i + 0.5) * dy / h;
    chr_size(0.64);
    if (e[i].kind == 0) {
      plcol0(COL_INK);
      plptex(0.04, y, 1.0, 0.0, 0.0, e[i].text);
      continue;
    }
    if (e[i].kind == 3) continue;
    plcol0(e[i].color);
    if (e[i].kind == 1 && e[i].style >= 0) {
      line_width(2.0);
      set_style(e[i].style);
      pljoin(0.04, y, 0.25, y);
      pllsty(1);
    }
    if (e[i].glyph) mark(0.145, y, e[i].glyph, e[i].gscale);
    chr_size(0.64);
    plcol0(COL_INK);
    plptex(0.30, y, 1.0, 0.0, 0.0, e[i].text);
  }
}

/* ---- caption ------------------------------------------------------------------------------ */

/* Wraps text at "; " into lines of at most width characters (UTF-8 aware count). */
static int wrap(const char* text, int width, char lines[][600], int max_lines) {
  int nl = 0;
  const char* s = text;
  while (*s && nl < max_lines) {
    /* take items while they fit */
    const char* end = s;
    const char* best = NULL;
    int count = 0;
    for (const char* c = s; *c; ++c) {
      if (((unsigned char)*c & 0xC0) != 0x80) ++count;
      if (count > width) break;
      end = c + 1;
      if (c[0] == ';' && c[1] == ' ') best = c + 1;
    }
    const char* cut = (*end == '\0') ? end : (best ? best : end);
    size_t len = (size_t)(cut - s);
    if (len >= 599) len = 599;
    memcpy(lines[nl], s, len);
    lines[nl][len] = '\0';
    ++nl;
    s = cut;
    while (*s == ' ') ++s;
  }
  return nl;
}

/* ---- the page --------------------------------------------------------------------------- */

typedef struct Job {
  const ulfPreset* p;
  const ulfSeries* panels;
  const ulfPlotOpts* o;
  const char* tmp;       /* the file PLplot writes */
  int format;
  Scratch* w;
  const char* fixed;     /* caption texts (plain UTF-8) */
  const char* overrides;
} Job;

static jmp_buf g_exit_jump;
static char g_exit_msg[512];

static int on_plplot_exit(PLCHAR_VECTOR msg) {
  snprintf(g_exit_msg, sizeof g_exit_msg, "%s", msg ? msg : "");
  longjmp(g_exit_jump, 1);
  return 1; /* not reached */
}

static void draw(const Job* j) {
  static const char* const devs[ULF_FORMAT_COUNT] = {"pngcairo", "svgcairo", "pdfcairo"};
  const ulfPreset* p = j->p;
  char geom[64];
  snprintf(geom, sizeof geom, "%dx%d", j->o->width, j->o->height);
  g_page = sqrt((double)j->o->width * (double)j->o->height / (1200.0 * 840.0));
  plsdev(devs[j->format]);
  plsfnam(j->tmp);
  plsetopt("geometry", geom);
  plscolbg(255, 255, 255); /* before plinit: white page */
  plscmap0n(COL_PAL + NPAL);
  plinit();
  set_col(COL_INK, 0x1f1f24);
  set_col(COL_GRID, 0xe4e4e4);
  set_col(COL_BAND, 0xebeef2); /* a cool light grey: no blend of the inks gives it */
  set_col(COL_ZERO, 0x8c8c8c);
  set_col(COL_WARN, 0xD55E00);
  for (int i = 0; i < NPAL; ++i) set_col(COL_PAL + i, kPalette[i]);
  pladv(0);

  /* caption lines first: they fix how low the panels may go */
  double chr_def = 0, chr_ht = 0;
  chr_size(0.62);
  plgchr(&chr_def, &chr_ht);
  double sx0 = 0, sx1 = 0, sy0 = 0, sy1 = 0;
  plgspa(&sx0, &sx1, &sy0, &sy1); /* the page in mm */
  const double page_w = sx1 - sx0 > 0 ? sx1 - sx0 : 300;
  const double page_h = sy1 - sy0 > 0 ? sy1 - sy0 : 210;
  int width = (int)(0.97 * page_w / (0.66 * (chr_ht > 0 ? chr_ht : 2.5)));
  if (width < 40) width = 40;
  char text[2400];
  snprintf(text, sizeof text, "Fixed: %s.", j->fixed);
  char lines[8][600];
  int nl = wrap(text, width, lines, 6);
  int nov = 0;
  char olines[3][600];
  if (j->overrides[0]) {
    snprintf(text, sizeof text, "Made with overrides (not the committed settings): %s",
             j->overrides);
    nov = wrap(text, width, olines, 2);
  }
  const double line_h = 1.55 * (chr_ht > 0 ? chr_ht : 2.5) / page_h; /* in page fractions */
  const double cap_h = (nl + nov) * line_h + 0.012;

  /* panels 2x2 on the left, legend on the right */
  const double top = 0.885, bottom = cap_h + 0.075, vgap = 0.135;
  const double ph = (top - bottom - vgap) / 2;
  const Box grid[4] = {{0.070, 0.372, top - ph, top},
                       {0.476, 0.778, top - ph, top},
                       {0.070, 0.372, bottom, bottom + ph},
                       {0.476, 0.778, bottom, bottom + ph}};
  int any_reversed = 0;
  for (int k = 0; k < p->npanels; ++k) {
    const ulfSeries* s = &j->panels[k];
    const size_t total = ulw_plan_total(s->plan);
    for (size_t i = 0; i < total; ++i) {
      if (ulf_point_kind(s->y[i], s->distance ? s->distance[i] : NAN) == ULF_POINT_REVERSED) {
        any_reversed = 1;
      }
    }
    Box b = grid[k];
    if (p->npanels == 1) b = (Box){0.085, 0.778, bottom, top};
    if (p->npanels == 2) b = (Box){grid[k].x0, grid[k].x1, bottom, top};
    draw_panel(p, k, s, j->o->overlay ? &j->o->overlay[k] : NULL, b, j->w);
  }

  /* title, legend, caption */
  plvpor(0.0, 1.0, 0.0, 1.0);
  plwind(0, 1, 0, 1);
  plcol0(COL_INK);
  chr_size(1.0);
  plmtex("t", -1.6, 0.5, 0.5, p->title);
  draw_legend(p, j->panels[0].plan, j->o->overlay ? j->o->overlay_label : NULL, any_reversed,
              (Box){0.808, 0.995, bottom, top});
  plvpor(0.0, 1.0, 0.0, 1.0);
  plwind(0, 1, 0, 1);
  chr_size(0.62);
  double y = cap_h - 0.006 - 0.5 * line_h;
  for (int i = 0; i < nl; ++i, y -= line_h) {
    char esc[1300];
    pl_escape(lines[i], esc, sizeof esc);
    plcol0(COL_INK);
    plptex(0.015, y, 1.0, 0.0, 0.0, esc);
  }
  for (int i = 0; i < nov; ++i, y -= line_h) {
    char esc[1300];
    pl_escape(olines[i], esc, sizeof esc);
    plcol0(COL_WARN);
    plptex(0.015, y, 1.0, 0.0, 0.0, esc);
  }
  plend();
}

/* stderr into a temporary file while PLplot draws */
typedef struct Capture {
  int saved;
  FILE* tmp;
} Capture;

static void capture_begin(Capture* c) {
  fflush(stderr);
  c->saved = -1;
  c->tmp = tmpfile();
  if (!c->tmp) return;
  c->saved = dup(2);
  if (c->saved < 0 || dup2(fileno(c->tmp), 2) < 0) {
    if (c->saved >= 0) close(c->saved);
    c->saved = -1;
  }
}

static void capture_end(Capture* c, char* log, size_t log_sz) {
  fflush(stderr);
  if (c->saved >= 0) {
    dup2(c->saved, 2);
    close(c->saved);
  }
  if (log && log_sz) log[0] = '\0';
  if (c->tmp) {
    if (log && log_sz) {
      rewind(c->tmp);
      const size_t r = fread(log, 1, log_sz - 1, c->tmp);
      log[r] = '\0';
      /* drop PLplot's blank lines */
      char* s = log;
      while (*s == '\n') ++s;
      memmove(log, s, strlen(s) + 1);
      size_t n = strlen(log);
      while (n && log[n - 1] == '\n') log[--n] = '\0';
    }
    fclose(c->tmp);
  }
}

static ulStatus plot_figure(const ulfPreset* p, const ulfSeries* panels, const ulfPlotOpts* o,
                            int format, char* err, size_t err_sz) {
  /* the scratch space, the caption and the temporary file, before PLplot starts */
  size_t cap_total = 1, cap_nx = 1;
  ulwPlan* plans = calloc((size_t)p->npanels, sizeof *plans);
  if (!plans) return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  for (int k = 0; k < p->npanels; ++k) {
    const size_t t = ulw_plan_total(panels[k].plan);
    const size_t nx = (size_t)panels[k].plan->axes[panels[k].plan->naxes - 1].count;
    if (t > cap_total) cap_total = t;
    if (nx > cap_nx) cap_nx = nx;
    memcpy(&plans[k], panels[k].plan, sizeof plans[k]); /* shallow: read only */
  }
  char* fixed = malloc(4096);
  char* overrides = malloc(2048);
  Scratch w;
  w.ysc = malloc(cap_total * sizeof *w.ysc);
  w.dist = malloc(cap_total * sizeof *w.dist);
  w.pick = malloc(cap_total * sizeof *w.pick);
  w.segs = malloc(cap_nx * sizeof *w.segs);
  w.xs = malloc(cap_nx * sizeof *w.xs);
  w.ys = malloc(cap_nx * sizeof *w.ys);
  w.tx = malloc(cap_nx * sizeof *w.tx);
  w.ty = malloc(cap_nx * sizeof *w.ty);
  ulStatus st = UL_OK;
  char tmp[UL_OUTFILE_PATH_MAX + 64] = "";
  if (!fixed || !overrides || !w.ysc || !w.dist || !w.pick || !w.segs || !w.xs || !w.ys ||
      !w.tx || !w.ty) {
    st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
    goto done;
  }
  ulf_caption(p, plans, o->args, o->overlay ? o->overlay_engine : NULL, fixed, 4096, overrides,
              2048);
  {
    /* PLplot exits if it cannot open its file: make it here first, next to the target
       (outfile.h), renamed into place when complete */
    if (ul_outfile_tmpname(o->out, tmp, sizeof tmp, err, err_sz) != 0) {
      st = UL_ERR_IO;
      tmp[0] = '\0';
      goto done;
    }
  }
  {
    Job job = {p, panels, o, tmp, format, &w, fixed, overrides};
    Capture cap;
    capture_begin(&cap);
    volatile int failed = 0;
    g_exit_msg[0] = '\0';
    plsexit(on_plplot_exit);
    if (setjmp(g_exit_jump) == 0) {
      draw(&job);
    } else {
      failed = 1;
    }
    plsexit(NULL);
    capture_end(&cap, o->log, o->log_sz);
    if (failed) {
      st = ul_fail(UL_ERR_BACKEND, err, err_sz, "%s: PLplot failed: %s", o->out, g_exit_msg);
      goto done;
    }
  }
  {
    /* metadata, then the file in its place */
    char title[ULF_TXT], desc[6200], software[128];
    ulf_plain_text(p->title, title, sizeof title);
    snprintf(desc, sizeof desc, "Fixed: %s.%s%s", fixed, overrides[0] ? " Overrides: " : "",
             overrides);
    snprintf(software, sizeof software, "undulab %s, revision %s (PLplot, cairo)", UL_VERSION,
             ul_source_revision());
    FILE* f = fopen(tmp, "rb");
    long size = -1;
    if (f) {
      if (fseek(f, 0, SEEK_END) == 0) size = ftell(f);
      fclose(f);
    }
    if (size <= 0) {
      st = ul_fail(UL_ERR_BACKEND, err, err_sz, "%s: PLplot wrote nothing", o->out);
      goto done;
    }
    if (format == ULF_FORMAT_PNG) {
      const char* keys[4] = {"Title", "Description", "Software", "Command"};
      const char* vals[4] = {title, desc, software, o->command ? o->command : ""};
      st = ulf_png_add_text(tmp, keys, vals, o->command ? 4 : 3, err, err_sz);
    } else if (format == ULF_FORMAT_SVG) {
      char meta[2200];
      snprintf(meta, sizeof meta, "%s%s%s", software, o->command ? "; command: " : "",
               o->command ? o->command : "");
      st = ulf_svg_add_text(tmp, title, desc, meta, err, err_sz);
    } else {
      st = ulf_pdf_add_info(tmp, title, desc, software, o->command, err, err_sz);
    }
    if (st != UL_OK) {
      /* PLplot's file unreadable or the metadata not written: a write failure (a full
         disk truncates what PLplot writes without telling), named by the target */
      char inner[1200];
      const size_t n = strlen(tmp);
      snprintf(inner, sizeof inner, "%s", err && strncmp(err, tmp, n) == 0 ? err + n : err ? err : "");
      st = ul_fail(UL_ERR_IO, err, err_sz, "%s%s%s", o->out, inner[0] == ':' ? "" : ": ", inner);
      goto done;
    }
    if (o->cancel && o->cancel(o->cancel_user)) {
      st = ul_fail(UL_ERR_ARG, err, err_sz, "%s: cancelled", o->out);
      goto done;
    }
    const int rn = ul_outfile_rename(tmp, o->out, err, err_sz);
    tmp[0] = '\0';
    if (rn != 0) {
      st = UL_ERR_IO;
      goto done;
    }
  }
done:
  if (tmp[0]) remove(tmp);
  free(w.ysc);
  free(w.dist);
  free(w.pick);
  free(w.segs);
  free(w.xs);
  free(w.ys);
  free(w.tx);
  free(w.ty);
  free(fixed);
  free(overrides);
  free(plans);
  return st;
}
#endif /* UL_HAVE_PLPLOT */

ulStatus ulf_plot(const ulfPreset* p, const ulfSeries* panels, const ulfPlotOpts* o, char* err,
                  size_t err_sz) {
  if (o && o->log && o->log_sz) o->log[0] = '\0';
  if (!p || !panels || !o || !o->out) return ul_fail(UL_ERR_ARG, err, err_sz, "ulf_plot: NULL argument");
  const int format = ulf_format_of(o->out);
  if (format < 0) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "%s: unknown format (the name must end in .png, .svg or .pdf)",
                   o->out);
  }
  if (o->width < 200 || o->width > 8000 || o->height < 200 || o->height > 8000) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "size %dx%d: each side must be 200..8000", o->width,
                   o->height);
  }
  if (p->npanels < 1 || p->npanels > ULF_MAX_PANELS) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "%s: %d panels", p->path, p->npanels);
  }
  for (int k = 0; k < p->npanels; ++k) {
    const ulwPlan* pl = panels[k].plan;
    if (!pl || !panels[k].y || pl->naxes != p->nlegend + 1) {
      return ul_fail(UL_ERR_ARG, err, err_sz, "panel %s: no data or not the preset's grid",
                     p->panels[k].label);
    }
    if (pl->axes[pl->naxes - 1].count < 2) {
      return ul_fail(UL_ERR_ARG, err, err_sz, "panel %s: a curve needs at least 2 points (got %d)",
                     p->panels[k].label, pl->axes[pl->naxes - 1].count);
    }
    const ulwAxis* xa = &pl->axes[pl->naxes - 1];
    for (int i = 0; i < xa->count; ++i) {
      if (!isfinite(xa->numbers[i]) || (xa->log && !(xa->numbers[i] > 0))) {
        return ul_fail(UL_ERR_ARG, err, err_sz, "panel %s: x value '%s' is not a number to plot",
                       p->panels[k].label, xa->values[i]);
      }
    }
    if (o->overlay && (!o->overlay[k].plan || !o->overlay[k].y ||
                       o->overlay[k].plan->naxes != p->nlegend + 1)) {
      return ul_fail(UL_ERR_ARG, err, err_sz, "panel %s: overlay without data", p->panels[k].label);
    }
  }
#ifdef UL_HAVE_PLPLOT
  return plot_figure(p, panels, o, format, err, err_sz);
#else
  return ul_fail(UL_ERR_BACKEND, err, err_sz,
                 "built without PLplot (install libplplot-dev plplot-driver-cairo and reconfigure)");
#endif
}
