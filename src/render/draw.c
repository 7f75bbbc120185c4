/* undulab render: drawing frames and strobe figures with legacy OpenGL.
 *
 * Everything is drawn in pixel space (the world -> pixel transform of ulrView is
 * done here in double precision, so millimetre bodies far from the origin do
 * not lose precision in OpenGL's floats), painted back to front:
 * ground, grid, trails, bodies, markers, then the text overlays. A body is a
 * chain of capsules: a disc at every joint point and a rectangle along every
 * link, shaded across its width like a tube (or flat). A second body is drawn
 * translucent with the stencil buffer, so each pixel is blended once and the
 * overlaps at joints do not show. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl_internal.h"
#include "render_internal.h"

#ifdef UL_RENDER_HAVE_OSMESA

/* ---- colours -------------------------------------------------------------------------- */

typedef struct Rgba {
  float r, g, b, a;
} Rgba;

static Rgba rgba(const float c[3], float a) {
  Rgba o = {c[0], c[1], c[2], a};
  return o;
}

static Rgba mix(Rgba x, Rgba y, float w) {
  Rgba o = {x.r + (y.r - x.r) * w, x.g + (y.g - x.g) * w, x.b + (y.b - x.b) * w,
            x.a + (y.a - x.a) * w};
  return o;
}

static Rgba scaled(Rgba x, float f) {
  Rgba o = {x.r * f, x.g * f, x.b * f, x.a};
  return o;
}

static Rgba with_alpha(Rgba x, float a) {
  x.a = a;
  return x;
}

static const Rgba kInk = {0.12f, 0.12f, 0.14f, 1.0f};

/* World (m) -> OpenGL pixel space (origin bottom-left, y up). */
static void to_px(const ulrView* v, double x, double y, double* px, double* py) {
  *px = (x - v->cx) * v->scale + 0.5 * v->width;
  *py = (y - v->cy) * v->scale + 0.5 * v->height;
}

static int font_scale(int height) {
  int s = (int)lround(height / 320.0);
  return s < 1 ? 1 : s;
}

/* ---- triangle batch ------------------------------------------------------------------------
 * llvmpipe pays per draw call, so shapes are appended to one CPU-side list of
 * coloured triangles (in painting order) and sent with glDrawArrays. Edges are
 * anti-aliased by a one-pixel fringe whose alpha falls to zero ("feathering"),
 * which is far cheaper than multisampling in a software rasteriser. */

#define FEATHER 0.5 /* half-width of the anti-aliasing fringe, pixels */

static void vtx(ulrContext* c, double x, double y, Rgba k) {
  if (c->nverts == c->capverts) {
    size_t cap = c->capverts ? 2 * c->capverts : 4096;
    ulrVertex* nv = realloc(c->verts, cap * sizeof *nv);
    if (!nv) {
      c->oom = 1;
      return;
    }
    c->verts = nv;
    c->capverts = cap;
  }
  ulrVertex* v = &c->verts[c->nverts++];
  v->x = (GLfloat)x;
  v->y = (GLfloat)y;
  v->r = k.r;
  v->g = k.g;
  v->b = k.b;
  v->a = k.a;
}

/* Quadrilateral a-b-c-d (in order around it) as two triangles. */
static void quad(ulrContext* c, double ax, double ay, Rgba ka, double bx, double by, Rgba kb,
                 double cx, double cy, Rgba kc, double dx, double dy, Rgba kd) {
  if (c->oom) {
    return;
  }
  vtx(c, ax, ay, ka);
  vtx(c, bx, by, kb);
  vtx(c, cx, cy, kc);
  vtx(c, ax, ay, ka);
  vtx(c, cx, cy, kc);
  vtx(c, dx, dy, kd);
  if (c->oom) { /* keep whole triangles only */
    c->nverts -= c->nverts % 3;
  }
}

static void flush(ulrContext* c) {
  if (c->nverts == 0) {
    return;
  }
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(2, GL_FLOAT, (GLsizei)sizeof(ulrVertex), &c->verts[0].x);
  glColorPointer(4, GL_FLOAT, (GLsizei)sizeof(ulrVertex), &c->verts[0].r);
  glDrawArrays(GL_TRIANGLES, 0, (GLsizei)c->nverts);
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
  c->nverts = 0;
}

/* Axis-aligned rectangle (pixel space), crisp. */
static void rect(ulrContext* c, double x0, double y0, double x1, double y1, Rgba k) {
  quad(c, x0, y0, k, x1, y0, k, x1, y1, k, x0, y1, k);
}

/* ---- round shapes ---------------------------------------------------------------------- */

/* Radial shading profile of a tube of radius 1 seen from above: sample radii,
 * and the brightness relative to the base colour plus a white highlight. */
static const double kProfile[] = {0.0, 0.22, 0.42, 0.6, 0.75, 0.88, 1.0};
#define NPROFILE ((int)(sizeof kProfile / sizeof kProfile[0]))

static Rgba shade(Rgba base, double d) {
  double f = 0.6 + 0.4 * sqrt(fmax(0.0, 1.0 - d * d));
  double spec = (d < 0.5) ? 0.2 * (1.0 - d / 0.5) * (1.0 - d / 0.5) : 0.0;
  Rgba o = {(float)fmin(1.0, base.r * f + spec), (float)fmin(1.0, base.g * f + spec),
            (float)fmin(1.0, base.b * f + spec), base.a};
  return o;
}

static int disc_segments(double r) {
  int n = (int)ceil(r * 0.9) + 12;
  return n > 128 ? 128 : n;
}

/* Annulus between radii r0 < r1 around (x, y) in n segments, colour k0 inside,
 * k1 outside. Concentric annuli of one shape share n, so their vertices meet
 * exactly (no T-junction cracks). */
static void annulus(ulrContext* c, double x, double y, double r0, double r1, int n, Rgba k0,
                    Rgba k1) {
  for (int i = 0; i < n; ++i) {
    double a0 = 2.0 * UL_PI * i / n, a1 = 2.0 * UL_PI * (i + 1) / n;
    double c0 = cos(a0), s0 = sin(a0), c1 = cos(a1), s1 = sin(a1);
    quad(c, x + r0 * c0, y + r0 * s0, k0, x + r1 * c0, y + r1 * s0, k1, x + r1 * c1, y + r1 * s1,
         k1, x + r0 * c1, y + r0 * s1, k0);
  }
}

/* Filled disc; feather adds the anti-aliased rim (0 for stencil passes). */
static void disc(ulrContext* c, double x, double y, double r, Rgba k, int feather) {
  double ri = feather ? fmax(0.0, r - FEATHER) : r;
  int n = disc_segments(r);
  if (ri > 0.0) {
    annulus(c, x, y, 0.0, ri, n, k, k);
  }
  if (feather) {
    annulus(c, x, y, ri, r + FEATHER, n, k, with_alpha(k, 0.0f));
  }
}

static void disc_shaded(ulrContext* c, double x, double y, double r, Rgba k) {
  double ri = fmax(0.0, r - FEATHER);
  int n = disc_segments(r);
  for (int j = 0; j + 1 < NPROFILE; ++j) {
    annulus(c, x, y, ri * kProfile[j], ri * kProfile[j + 1], n, shade(k, kProfile[j]),
            shade(k, kProfile[j + 1]));
  }
  Rgba edge = shade(k, 1.0);
  annulus(c, x, y, ri, r + FEATHER, n, edge, with_alpha(edge, 0.0f));
}

/* Ring between radii r0 and r1 (r1 - r0 >= 1 pixel), anti-aliased on both edges. */
static void ring(ulrContext* c, double x, double y, double r0, double r1, Rgba k) {
  Rgba clear = with_alpha(k, 0.0f);
  if (r1 - r0 < 2.0 * FEATHER) {
    r1 = r0 + 2.0 * FEATHER;
  }
  int n = disc_segments(r1);
  annulus(c, x, y, fmax(0.0, r0 - FEATHER), r0 + FEATHER, n, clear, k);
  if (r1 - r0 > 2.0 * FEATHER) {
    annulus(c, x, y, r0 + FEATHER, r1 - FEATHER, n, k, k);
  }
  annulus(c, x, y, r1 - FEATHER, r1 + FEATHER, n, k, clear);
}

/* Band of half-width r along the segment a -> b (no end caps): flat colour,
 * with anti-aliased sides if feather. */
static void tube(ulrContext* c, double ax, double ay, double bx, double by, double r, Rgba k,
                 int feather) {
  double dx = bx - ax, dy = by - ay, len = hypot(dx, dy);
  if (len <= 0.0) {
    return;
  }
  double nx = -dy / len, ny = dx / len;
  double ri = feather ? fmax(0.0, r - FEATHER) : r, ro = r + FEATHER;
  quad(c, ax + nx * ri, ay + ny * ri, k, bx + nx * ri, by + ny * ri, k, bx - nx * ri,
       by - ny * ri, k, ax - nx * ri, ay - ny * ri, k);
  if (feather) {
    Rgba z = with_alpha(k, 0.0f);
    for (int side = -1; side <= 1; side += 2) {
      double sx = nx * side, sy = ny * side;
      quad(c, ax + sx * ri, ay + sy * ri, k, bx + sx * ri, by + sy * ri, k, bx + sx * ro,
           by + sy * ro, z, ax + sx * ro, ay + sy * ro, z);
    }
  }
}

/* The same band shaded across its width like a tube lit from above. */
static void tube_shaded(ulrContext* c, double ax, double ay, double bx, double by, double r,
                        Rgba k) {
  double dx = bx - ax, dy = by - ay, len = hypot(dx, dy);
  if (len <= 0.0) {
    return;
  }
  double nx = -dy / len, ny = dx / len;
  double ri = fmax(0.0, r - FEATHER), ro = r + FEATHER;
  for (int side = -1; side <= 1; side += 2) {
    double sx = nx * side, sy = ny * side;
    for (int j = 0; j + 1 < NPROFILE; ++j) {
      double d0 = kProfile[j] * ri, d1 = kProfile[j + 1] * ri;
      Rgba k0 = shade(k, kProfile[j]), k1 = shade(k, kProfile[j + 1]);
      quad(c, ax + sx * d0, ay + sy * d0, k0, bx + sx * d0, by + sy * d0, k0, bx + sx * d1,
           by + sy * d1, k1, ax + sx * d1, ay + sy * d1, k1);
    }
    Rgba e = shade(k, 1.0), z = with_alpha(e, 0.0f);
    quad(c, ax + sx * ri, ay + sy * ri, e, bx + sx * ri, by + sy * ri, e, bx + sx * ro,
         by + sy * ro, z, ax + sx * ro, ay + sy * ro, z);
  }
}

/* Anti-aliased polyline of the given width through n pixel points, with mitred
 * joins (so a translucent line does not darken where segments meet). */
static void polyline(ulrContext* c, const double (*p)[2], size_t n, double width, Rgba k) {
  if (n < 2) {
    return;
  }
  double hw = fmax(0.0, 0.5 * width - FEATHER), ho = 0.5 * width + FEATHER;
  if (width < 2.0 * FEATHER) { /* thinner than the fringe: fade instead */
    k.a *= (float)(width / (2.0 * FEATHER));
  }
  Rgba z = with_alpha(k, 0.0f);
  double prev_x = 0.0, prev_y = 0.0, prev_mx = 0.0, prev_my = 0.0;
  int have_prev = 0;
  for (size_t i = 0; i < n; ++i) {
    /* normals of the segments before and after point i (skip repeated points) */
    size_t ib = i, ia = i;
    while (ib > 0 && p[ib - 1][0] == p[i][0] && p[ib - 1][1] == p[i][1]) {
      --ib;
    }
    while (ia + 1 < n && p[ia + 1][0] == p[i][0] && p[ia + 1][1] == p[i][1]) {
      ++ia;
    }
    if (ia != i) {
      continue; /* a later copy of this point carries it */
    }
    double n0x = 0.0, n0y = 0.0, n1x = 0.0, n1y = 0.0;
    if (ib > 0) {
      double dx = p[i][0] - p[ib - 1][0], dy = p[i][1] - p[ib - 1][1], l = hypot(dx, dy);
      n0x = -dy / l, n0y = dx / l;
    }
    if (i + 1 < n) {
      double dx = p[i + 1][0] - p[i][0], dy = p[i + 1][1] - p[i][1], l = hypot(dx, dy);
      n1x = -dy / l, n1y = dx / l;
    }
    if (ib == 0) {
      n0x = n1x, n0y = n1y;
    }
    if (i + 1 == n) {
      n1x = n0x, n1y = n0y;
    }
    double mx = n0x + n1x, my = n0y + n1y, ml = hypot(mx, my);
    if (ml < 1e-9) { /* the line doubles back: square it off */
      mx = n1x, my = n1y;
    } else {
      mx /= ml, my /= ml;
      double cosa = mx * n1x + my * n1y;
      double f = 1.0 / fmax(cosa, 1.0 / 3.0); /* miter length, limited to 3x */
      mx *= f, my *= f;
    }
    if (n0x == 0.0 && n0y == 0.0 && n1x == 0.0 && n1y == 0.0) {
      continue; /* a single point so far */
    }
    double x = p[i][0], y = p[i][1];
    if (have_prev) {
      quad(c, prev_x + prev_mx * hw, prev_y + prev_my * hw, k, x + mx * hw, y + my * hw, k,
           x - mx * hw, y - my * hw, k, prev_x - prev_mx * hw, prev_y - prev_my * hw, k);
      for (int side = -1; side <= 1; side += 2) {
        quad(c, prev_x + side * prev_mx * hw, prev_y + side * prev_my * hw, k, x + side * mx * hw,
             y + side * my * hw, k, x + side * mx * ho, y + side * my * ho, z,
             prev_x + side * prev_mx * ho, prev_y + side * prev_my * ho, z);
      }
    }
    prev_x = x, prev_y = y, prev_mx = mx, prev_my = my;
    have_prev = 1;
  }
}

static void segment(ulrContext* c, double ax, double ay, double bx, double by, double width,
                    Rgba k) {
  const double p[2][2] = {{ax, ay}, {bx, by}};
  polyline(c, p, 2, width, k);
}

/* ---- text (built-in 5x7 font, one rectangle per inked cell) ---------------------------- */

/* Draws s with its top-left corner at pixel (x, row_top) counted from the top of
 * the image, sc pixels per font cell. */
static void text(ulrContext* c, double x, double row_top, int sc, const char* s, Rgba k) {
  for (int i = 0; s[i]; ++i) {
    unsigned char ch = (unsigned char)s[i];
    for (int row = 0; row < ULR_GLYPH_H; ++row) {
      for (int col = 0; col < ULR_GLYPH_W; ++col) {
        if (!ulr_font_pixel(ch, col, row)) {
          continue;
        }
        double x0 = floor(x) + (double)(i * ULR_GLYPH_ADVANCE + col) * sc;
        double y1 = c->height - floor(row_top) - (double)row * sc;
        rect(c, x0, y1 - sc, x0 + sc, y1, k);
      }
    }
  }
}

/* A translucent panel behind text, placed in top-down pixel rows. */
static void panel(ulrContext* c, double x, double row_top, double w, double h) {
  Rgba bg = {1.0f, 1.0f, 1.0f, 0.8f};
  rect(c, floor(x), c->height - floor(row_top) - ceil(h), floor(x) + ceil(w),
       c->height - floor(row_top), bg);
}

/* ---- scene parts ---------------------------------------------------------------------------- */

static void clear(const ulrStyle* st) {
  glClearColor(st->background[0], st->background[1], st->background[2], 1.0f);
  glClearStencil(0);
  glClear(GL_COLOR_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
}

/* Grid spacing: from the 1-2-5 series, 40..100 pixels apart. */
static double grid_spacing(const ulrView* v) { return ulr_nice_floor(100.0 / v->scale); }

/* Grid lines every g metres; the lines through the world origin (where the
 * centre of mass starts) are darker. */
static void draw_grid(ulrContext* c, const ulrView* v, const ulrStyle* st, double g) {
  Rgba base = rgba(st->background, 1.0f);
  Rgba minor = scaled(base, 0.87f), axis = scaled(base, 0.70f);
  double half_w = 0.5 * v->width / v->scale, half_h = 0.5 * v->height / v->scale;
  double i0 = ceil((v->cx - half_w) / g), i1 = floor((v->cx + half_w) / g);
  double j0 = ceil((v->cy - half_h) / g), j1 = floor((v->cy + half_h) / g);
  for (double i = i0; i <= i1; i += 1.0) {
    double px, py;
    to_px(v, i * g, 0.0, &px, &py);
    rect(c, floor(px), 0.0, floor(px) + 1.0, (double)v->height, i == 0.0 ? axis : minor);
  }
  for (double j = j0; j <= j1; j += 1.0) {
    double px, py;
    to_px(v, 0.0, j * g, &px, &py);
    rect(c, 0.0, floor(py), (double)v->width, floor(py) + 1.0, j == 0.0 ? axis : minor);
  }
}

/* Pixel positions of the joint points of sample s. */
static void body_px(const ulrView* v, const ulParams* p, const ulSample* s, double (*px)[2]) {
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(p, s->u, s->theta, pts);
  for (int k = 0; k <= p->nlink; ++k) {
    to_px(v, pts[k][0], pts[k][1], &px[k][0], &px[k][1]);
  }
}

static double body_radius_px(const ulrView* v, const ulrStyle* st, const ulParams* p) {
  double r = st->body_radius * p->length * v->scale;
  return r < 1.5 ? 1.5 : r;
}

static void silhouette(ulrContext* c, double (*px)[2], int n, double r, Rgba k, int feather) {
  for (int i = 0; i <= n; ++i) {
    disc(c, px[i][0], px[i][1], r, k, feather);
  }
  for (int i = 0; i < n; ++i) {
    tube(c, px[i][0], px[i][1], px[i + 1][0], px[i + 1][1], r, k, feather);
  }
}

/* The body itself: outline, links (shaded tubes or flat), joints, driven end. */
static void draw_body(ulrContext* c, const ulrView* v, const ulrStyle* st, const ulParams* p,
                      const ulSample* s, Rgba k, double mark_scale) {
  double px[UL_MAX_LINKS + 1][2];
  body_px(v, p, s, px);
  double r = body_radius_px(v, st, p);
  int n = p->nlink;
  if (st->shading) {
    silhouette(c, px, n, r + fmax(1.5, 0.12 * r), scaled(k, 0.38f), 1);
    for (int i = 0; i <= n; ++i) {
      disc_shaded(c, px[i][0], px[i][1], r, k);
    }
    for (int i = 0; i < n; ++i) {
      tube_shaded(c, px[i][0], px[i][1], px[i + 1][0], px[i + 1][1], r, k);
    }
  } else {
    silhouette(c, px, n, r, k, 1);
  }
  if (st->joints) {
    Rgba jc = {0.22f, 0.18f, 0.16f, 1.0f};
    for (int i = 1; i < n; ++i) {
      disc(c, px[i][0], px[i][1], fmax(1.0, 0.42 * r * mark_scale), jc, 1);
    }
  }
  if (st->mark_driven) {
    Rgba red = {0.84f, 0.06f, 0.06f, 1.0f}, white = {1.0f, 1.0f, 1.0f, 1.0f};
    double rm = fmax(1.5, 0.62 * r * mark_scale);
    disc(c, px[n][0], px[n][1], rm, red, 1);
    if (rm >= 4.0) {
      ring(c, px[n][0], px[n][1], 0.42 * rm, 0.62 * rm, white);
    }
  }
}

/* A second body overlaid: translucent (each pixel blended once through the
 * stencil buffer) if fill, with its centre line and joints drawn crisply on top
 * (thicker when there is no fill). */
static void draw_ghost(ulrContext* c, const ulrView* v, const ulrStyle* st, const ulParams* p,
                       const ulSample* s, Rgba k, int fill) {
  double px[UL_MAX_LINKS + 1][2];
  body_px(v, p, s, px);
  double r = body_radius_px(v, st, p);
  int n = p->nlink;
  if (fill) {
    flush(c);
    glClear(GL_STENCIL_BUFFER_BIT);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_EQUAL, 0, 0xff);
    glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
    silhouette(c, px, n, r, k, 0);
    flush(c);
    glDisable(GL_STENCIL_TEST);
  }
  Rgba line = with_alpha(scaled(k, 0.7f), 1.0f);
  polyline(c, (const double(*)[2])px, (size_t)n + 1, fmax(1.0, (fill ? 0.18 : 0.4) * r), line);
  if (st->joints) {
    for (int i = 1; i < n; ++i) {
      disc(c, px[i][0], px[i][1], fmax(1.0, 0.3 * r), line, 1);
    }
  }
  if (st->mark_driven) {
    double rm = fmax(2.0, 0.62 * r);
    ring(c, px[n][0], px[n][1], 0.55 * rm, rm, line);
  }
}

/* Trail decimation: pts[m] was just written; keeps it (returns m + 1) if it is at
 * least 0.7 pixel from the last kept point, or is the last point. Long trails of
 * finely sampled runs then cost what their length in pixels costs, not their
 * sample count. */
static size_t keep_point(double (*pts)[2], size_t m, int last) {
  if (m == 0 || last) {
    return m + 1;
  }
  double dx = pts[m][0] - pts[m - 1][0], dy = pts[m][1] - pts[m - 1][1];
  return (dx * dx + dy * dy >= 0.49) ? m + 1 : m;
}

/* Trails over samples [i0, i1]: centre of mass (solid) and driven end (thin). */
static void draw_trails(ulrContext* c, const ulrView* v, const ulrStyle* st, const ulParams* p,
                        const ulTrajectory* tr, size_t i0, size_t i1, Rgba com_k, Rgba head_k,
                        int head) {
  if (i1 <= i0) {
    return;
  }
  size_t n = i1 - i0 + 1;
  double (*pts)[2] = malloc(n * sizeof *pts);
  if (!pts) {
    c->oom = 1;
    return;
  }
  double lw = fmax(1.5, v->height / 400.0);
  if (head && st->head_trail) {
    size_t m = 0;
    for (size_t i = i0; i <= i1; ++i) {
      double bp[UL_MAX_LINKS + 1][2];
      ul_body_points(p, tr->samples[i].u, tr->samples[i].theta, bp);
      to_px(v, bp[p->nlink][0], bp[p->nlink][1], &pts[m][0], &pts[m][1]);
      m = keep_point(pts, m, i == i1);
    }
    polyline(c, (const double(*)[2])pts, m, fmax(1.0, 0.6 * lw), head_k);
  }
  if (st->com_trail) {
    size_t m = 0;
    for (size_t i = i0; i <= i1; ++i) {
      to_px(v, tr->samples[i].com[0], tr->samples[i].com[1], &pts[m][0], &pts[m][1]);
      m = keep_point(pts, m, i == i1);
    }
    polyline(c, (const double(*)[2])pts, m, lw, com_k);
  }
  free(pts);
}

/* Cross at the current centre of mass. */
static void draw_com_marker(ulrContext* c, const ulrView* v, const ulSample* s, double r,
                            Rgba k) {
  double x, y;
  to_px(v, s->com[0], s->com[1], &x, &y);
  double a = fmax(4.0, 0.9 * r), w = fmax(1.2, v->height / 500.0);
  segment(c, x - a, y, x + a, y, w, k);
  segment(c, x, y - a, x, y + a, w, k);
}

/* Scale bar at the bottom left: a bar of a nice length (about a fifth of the
 * width), labelled in m / cm / mm, with the grid spacing under it. */
static void draw_scale_bar(ulrContext* c, const ulrView* v, double grid) {
  int sc = font_scale(v->height);
  double bar_m = ulr_nice_floor(0.2 * v->width / v->scale);
  double bar_px = bar_m * v->scale;
  char label[32], glabel[48], gl[32];
  ulr_length_label(bar_m, label, sizeof label);
  ulr_length_label(grid, gl, sizeof gl);
  snprintf(glabel, sizeof glabel, "grid %s", gl);
  double m = 8.0 * sc, pad = 4.0 * sc, lh = (ULR_GLYPH_H + 3) * sc;
  double text_w = fmax(ulr_font_text_cells(label), ulr_font_text_cells(glabel)) * sc;
  double pw = fmax(bar_px, text_w) + 2.0 * pad;
  double ph = 2.0 * lh + 6.0 * sc + 2.0 * pad;
  double x = m, top = v->height - m - ph; /* rows counted from the top */
  panel(c, x, top, pw, ph);
  text(c, x + pad, top + pad, sc, label, kInk);
  double bar_row = top + pad + lh + 3.0 * sc; /* centre of the bar, from the top */
  double y = floor(c->height - bar_row), th = (double)sc;
  rect(c, floor(x + pad), y - th, floor(x + pad + bar_px), y + th, kInk);
  rect(c, floor(x + pad), y - 3.0 * th, floor(x + pad) + th, y + 3.0 * th, kInk);
  rect(c, floor(x + pad + bar_px) - th, y - 3.0 * th, floor(x + pad + bar_px), y + 3.0 * th,
       kInk);
  text(c, x + pad, bar_row + 3.0 * sc + 3.0 * sc, sc, glabel, kInk);
}

/* Lines of text in a panel at the top left; lines too long for the image (or for
 * `reserve` pixels kept free on the right, for the legend) end in "...". */
static void draw_text_block(ulrContext* c, const char* const* lines, int nlines, double reserve) {
  int sc = font_scale(c->height);
  double m = 8.0 * sc, pad = 4.0 * sc, lh = (ULR_GLYPH_H + 3) * sc;
  int max_chars = (int)((c->width - reserve - 2.0 * m - 2.0 * pad) / (ULR_GLYPH_ADVANCE * sc));
  char fit[4][256];
  double w = 0.0;
  int shown = 0;
  for (int i = 0; i < nlines && shown < 4; ++i) {
    if (!lines[i] || !lines[i][0] || max_chars < 4) {
      continue;
    }
    snprintf(fit[shown], sizeof fit[shown], "%s", lines[i]);
    if ((int)strlen(fit[shown]) > max_chars) {
      int cut = max_chars - 3 < (int)sizeof fit[shown] - 4 ? max_chars - 3 : (int)sizeof fit[shown] - 4;
      memcpy(fit[shown] + cut, "...", 4);
    }
    w = fmax(w, ulr_font_text_cells(fit[shown]) * (double)sc);
    shown++;
  }
  if (!shown) {
    return;
  }
  panel(c, m, m, w + 2.0 * pad, shown * lh - 3.0 * sc + 2.0 * pad);
  for (int i = 0; i < shown; ++i) {
    text(c, m + pad, m + pad + i * lh, sc, fit[i], kInk);
  }
}

/* Width of the legend panel (draw_legend), pixels. */
static double legend_width(const ulrContext* c, const ulrBody* bodies, int n) {
  int sc = font_scale(c->height);
  double w = 0.0;
  for (int i = 0; i < n; ++i) {
    const char* l = bodies[i].label ? bodies[i].label : "";
    w = fmax(w, (ulr_font_text_cells(l) + ULR_GLYPH_H + 3) * (double)sc);
  }
  return w + 8.0 * sc + 16.0 * sc; /* panel padding and margins */
}

/* Legend at the top right: a colour swatch and the label of each body. */
static void draw_legend(ulrContext* c, const ulrBody* bodies, const Rgba* cols, int n) {
  int sc = font_scale(c->height);
  double m = 8.0 * sc, pad = 4.0 * sc, lh = (ULR_GLYPH_H + 3) * sc;
  double w = 0.0;
  for (int i = 0; i < n; ++i) {
    const char* l = bodies[i].label ? bodies[i].label : "";
    w = fmax(w, (ulr_font_text_cells(l) + ULR_GLYPH_H + 3) * (double)sc);
  }
  double x = c->width - m - w - 2.0 * pad;
  panel(c, x, m, w + 2.0 * pad, n * lh - 3.0 * sc + 2.0 * pad);
  for (int i = 0; i < n; ++i) {
    double row = m + pad + i * lh;
    rect(c, floor(x + pad), c->height - floor(row) - ULR_GLYPH_H * sc,
         floor(x + pad) + ULR_GLYPH_H * sc, c->height - floor(row), with_alpha(cols[i], 1.0f));
    text(c, x + pad + (ULR_GLYPH_H + 3) * sc, row, sc, bodies[i].label ? bodies[i].label : "",
         kInk);
  }
}

/* Colour key of a strobe at the bottom right: one chip per posture, early to
 * late, with the first and last times underneath. */
static void draw_strobe_key(ulrContext* c, int nposes, double t0, double t1) {
  int sc = font_scale(c->height);
  double m = 8.0 * sc, pad = 4.0 * sc;
  char a[32], b[32];
  snprintf(a, sizeof a, "%.2f s", t0);
  snprintf(b, sizeof b, "%.2f s", t1);
  double kw = fmax(0.18 * c->width, (ulr_font_text_cells(a) + ulr_font_text_cells(b) + 6) * sc);
  double chip_h = 6.0 * sc, ph = chip_h + (ULR_GLYPH_H + 3) * sc + 2.0 * pad;
  double x = c->width - m - kw - 2.0 * pad, top = c->height - m - ph;
  panel(c, x, top, kw + 2.0 * pad, ph);
  for (int i = 0; i < nposes; ++i) {
    float rgb[3];
    ulr_strobe_color(i, nposes, rgb);
    double x0 = floor(x + pad + kw * i / nposes), x1 = floor(x + pad + kw * (i + 1) / nposes);
    rect(c, x0, floor(c->height - top - pad - chip_h), x1, floor(c->height - top - pad),
         rgba(rgb, 1.0f));
  }
  double row = top + pad + chip_h + 3.0 * sc;
  text(c, x + pad, row, sc, a, kInk);
  text(c, x + pad + kw - ulr_font_text_cells(b) * sc, row, sc, b, kInk);
}

/* ---- argument checks ------------------------------------------------------------------------ */

static ulStatus check_args(const ulrContext* c, const ulrView* v, const ulrStyle* st,
                           const ulrBody* bodies, int nbodies, char* err, size_t err_sz) {
  if (!c || !v || !st || !bodies || nbodies < 1 || nbodies > 2) {
    ulr_set_err(err, err_sz, "render: NULL argument or nbodies not 1 or 2");
    return UL_ERR_ARG;
  }
  if (v->width != c->width || v->height != c->height || !(v->scale > 0.0) ||
      !isfinite(v->scale) || !isfinite(v->cx) || !isfinite(v->cy)) {
    ulr_set_err(err, err_sz, "render: view %dx%d (scale %g) does not fit the %dx%d context",
                v->width, v->height, v->scale, c->width, c->height);
    return UL_ERR_ARG;
  }
  for (int b = 0; b < nbodies; ++b) {
    const ulrBody* bd = &bodies[b];
    if (!bd->params || !bd->traj || bd->traj->count == 0) {
      ulr_set_err(err, err_sz, "render: body %d has no params or an empty trajectory", b);
      return UL_ERR_ARG;
    }
    if (bd->params->nlink < 1 || bd->params->nlink > UL_MAX_LINKS ||
        bd->traj->nlink != bd->params->nlink) {
      ulr_set_err(err, err_sz, "render: body %d: trajectory has %d links, params %d", b,
                  bd->traj->nlink, bd->params->nlink);
      return UL_ERR_ARG;
    }
  }
  return UL_OK;
}

/* Trail colours: opaque mixes with the ground (no alpha, so crossings of a
 * trail with itself do not darken). */
static Rgba com_trail_color(const ulrStyle* st, const float body[3]) {
  return mix(scaled(rgba(body, 1.0f), 0.45f), rgba(st->background, 1.0f), 0.15f);
}

static Rgba head_trail_color(const ulrStyle* st, const float body[3]) {
  return mix(rgba(body, 1.0f), rgba(st->background, 1.0f), 0.45f);
}

/* Sends what is left of the batch and finishes the picture. */
static ulStatus finish(ulrContext* c, char* err, size_t err_sz) {
  flush(c);
  int oom = c->oom;
  c->oom = 0;
  ulStatus s = ulr_gl_end(c, err, err_sz);
  if (s == UL_OK && oom) {
    ulr_set_err(err, err_sz, "render: out of memory for the triangle batch");
    return UL_ERR_NOMEM;
  }
  return s;
}

static ulStatus begin(ulrContext* c, const ulrStyle* st, char* err, size_t err_sz) {
  ulStatus s = ulr_gl_begin(c, err, err_sz);
  if (s != UL_OK) {
    return s;
  }
  c->nverts = 0;
  c->oom = 0;
  clear(st);
  return UL_OK;
}

/* ---- frames and strobes ------------------------------------------------------------------------ */

ulStatus ulr_draw_frame(ulrContext* c, const ulrView* v, const ulrStyle* st,
                        const ulrBody* bodies, int nbodies, double t_from, double t,
                        char* err, size_t err_sz) {
  ulStatus s = check_args(c, v, st, bodies, nbodies, err, err_sz);
  if (s == UL_OK) {
    s = begin(c, st, err, err_sz);
  }
  if (s != UL_OK) {
    return s;
  }
  double grid = grid_spacing(v);
  if (st->grid) {
    draw_grid(c, v, st, grid);
  }
  Rgba cols[2] = {rgba(st->body, 1.0f), rgba(st->ghost, st->ghost_alpha)};
  double t_trail = (st->trail_time > 0.0) ? fmax(t_from, t - st->trail_time) : t_from;
  /* trails first, under every body */
  for (int b = nbodies - 1; b >= 0; --b) {
    const ulTrajectory* tr = bodies[b].traj;
    const float* bc = (b == 0) ? st->body : st->ghost;
    draw_trails(c, v, st, bodies[b].params, tr, ulr_sample_index(tr, t_trail),
                ulr_sample_index(tr, t), com_trail_color(st, bc), head_trail_color(st, bc), 1);
  }
  const ulSample* s0 = &bodies[0].traj->samples[ulr_sample_index(bodies[0].traj, t)];
  draw_body(c, v, st, bodies[0].params, s0, cols[0], 1.0);
  if (nbodies == 2) {
    const ulSample* s1 = &bodies[1].traj->samples[ulr_sample_index(bodies[1].traj, t)];
    draw_ghost(c, v, st, bodies[1].params, s1, cols[1], 1);
  }
  for (int b = 0; b < nbodies && st->com_trail; ++b) {
    const ulTrajectory* tr = bodies[b].traj;
    draw_com_marker(c, v, &tr->samples[ulr_sample_index(tr, t)],
                    body_radius_px(v, st, bodies[b].params),
                    b == 0 ? kInk : with_alpha(scaled(cols[1], 0.7f), 1.0f));
  }

  /* overlays */
  if (st->scale_bar) {
    draw_scale_bar(c, v, grid);
  }
  char tl[48] = "";
  if (st->time_label) {
    snprintf(tl, sizeof tl, "t = %.2f s", s0->t);
  }
  const char* lines[2] = {st->caption, tl};
  int legend = st->legend && nbodies == 2;
  draw_text_block(c, lines, 2, legend ? legend_width(c, bodies, nbodies) : 0.0);
  if (legend) {
    draw_legend(c, bodies, cols, nbodies);
  }
  return finish(c, err, err_sz);
}

ulStatus ulr_draw_strobe(ulrContext* c, const ulrView* v, const ulrStyle* st,
                         const ulrBody* bodies, int nbodies, double t0, double t1, int nposes,
                         char* err, size_t err_sz) {
  ulStatus s = check_args(c, v, st, bodies, nbodies, err, err_sz);
  if (s != UL_OK) {
    return s;
  }
  if (nposes < 2 || nposes > 256 || !(t1 > t0)) {
    ulr_set_err(err, err_sz, "strobe: need 2..256 postures over t1 > t0 (got %d over %g..%g s)",
                nposes, t0, t1);
    return UL_ERR_ARG;
  }
  s = begin(c, st, err, err_sz);
  if (s != UL_OK) {
    return s;
  }
  double grid = grid_spacing(v);
  if (st->grid) {
    draw_grid(c, v, st, grid);
  }
  for (int b = nbodies - 1; b >= 0; --b) {
    const ulTrajectory* tr = bodies[b].traj;
    const float* bc = (b == 0) ? st->body : st->ghost;
    draw_trails(c, v, st, bodies[b].params, tr, ulr_sample_index(tr, t0),
                ulr_sample_index(tr, t1), com_trail_color(st, bc), head_trail_color(st, bc), 0);
  }
  /* postures early to late, so the latest lies on top */
  const ulTrajectory* tr0 = bodies[0].traj;
  for (int i = 0; i < nposes; ++i) {
    float rgb[3];
    ulr_strobe_color(i, nposes, rgb);
    double ti = ulr_strobe_time(tr0, t0, t1, i, nposes);
    draw_body(c, v, st, bodies[0].params, &tr0->samples[ulr_sample_index(tr0, ti)],
              rgba(rgb, 1.0f), 0.75);
  }
  if (nbodies == 2) {
    const ulTrajectory* tr1 = bodies[1].traj;
    for (int i = 0; i < nposes; ++i) {
      double ti = ulr_strobe_time(tr0, t0, t1, i, nposes);
      draw_ghost(c, v, st, bodies[1].params, &tr1->samples[ulr_sample_index(tr1, ti)],
                 rgba(st->ghost, 1.0f), 0);
    }
  }

  double ta = ulr_strobe_time(tr0, t0, t1, 0, nposes);
  double tb = ulr_strobe_time(tr0, t0, t1, nposes - 1, nposes);
  if (st->scale_bar) {
    draw_scale_bar(c, v, grid);
  }
  char tl[96] = "";
  if (st->time_label) {
    snprintf(tl, sizeof tl, "%d postures, t = %.2f - %.2f s", nposes, ta, tb);
    draw_strobe_key(c, nposes, ta, tb);
  }
  const char* lines[2] = {st->caption, tl};
  draw_text_block(c, lines, 2,
                  (st->legend && nbodies == 2) ? legend_width(c, bodies, nbodies) : 0.0);
  if (st->legend && nbodies == 2) {
    /* the first body's swatch shows its latest posture colour */
    float late[3];
    ulr_strobe_color(nposes - 1, nposes, late);
    Rgba cols[2] = {rgba(late, 1.0f), rgba(st->ghost, st->ghost_alpha)};
    draw_legend(c, bodies, cols, nbodies);
  }
  return finish(c, err, err_sz);
}

#else /* !UL_RENDER_HAVE_OSMESA */

ulStatus ulr_draw_frame(ulrContext* c, const ulrView* v, const ulrStyle* style,
                        const ulrBody* bodies, int nbodies, double t_from, double t,
                        char* err, size_t err_sz) {
  (void)c, (void)v, (void)style, (void)bodies, (void)nbodies, (void)t_from, (void)t;
  ulr_set_err(err, err_sz, "built without OSMesa: rendering is not available");
  return UL_ERR_BACKEND;
}

ulStatus ulr_draw_strobe(ulrContext* c, const ulrView* v, const ulrStyle* style,
                         const ulrBody* bodies, int nbodies, double t0, double t1, int nposes,
                         char* err, size_t err_sz) {
  (void)c, (void)v, (void)style, (void)bodies, (void)nbodies, (void)t0, (void)t1, (void)nposes;
  ulr_set_err(err, err_sz, "built without OSMesa: rendering is not available");
  return UL_ERR_BACKEND;
}

#endif
