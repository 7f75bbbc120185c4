/* undulab render: drawing frames and strobe figures with legacy OpenGL.
 *
 * Everything is drawn in pixel space (the world -> pixel transform of ulrView is
 * done here in double precision, so millimetre bodies far from the origin do
 * not lose precision in OpenGL's floats), painted back to front:
 * ground, grid, trails, bodies, markers, then the overlays (overlay.c: text,
 * scale bar, legend, readout). A body is a smooth skin: its centre line follows
 * the links, with each joint's corner replaced by a short quadratic fillet, and
 * its half-width tapers from the head (the driven end P_N) to a narrower tail
 * (P_0); it is shaded across its width like a tube, with a darker rim, and the
 * rigid links (lines), joints (discs) and the driven end (a marker) are drawn on
 * top. Without the outline style a body is a chain of capsules (a disc at every
 * joint point, a band along every link). A second body is drawn translucent with
 * the stencil buffer, so each pixel is blended once and overlaps do not show. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl_internal.h"
#include "render_internal.h"

#ifdef UL_RENDER_HAVE_OSMESA

/* ---- colours -------------------------------------------------------------------------- */

typedef ulrRgba Rgba;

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

/* World (m) -> OpenGL pixel space (origin bottom-left, y up). */
static void to_px(const ulrView* v, double x, double y, double* px, double* py) {
  *px = (x - v->cx) * v->scale + 0.5 * v->width;
  *py = (y - v->cy) * v->scale + 0.5 * v->height;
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
  double lw = fmax(1.0, floor(fmin(v->height, 0.5625 * v->width) / 600.0)); /* pixels */
  for (double i = i0; i <= i1; i += 1.0) {
    double px, py;
    to_px(v, i * g, 0.0, &px, &py);
    rect(c, floor(px), 0.0, floor(px) + lw, (double)v->height, i == 0.0 ? axis : minor);
  }
  for (double j = j0; j <= j1; j += 1.0) {
    double px, py;
    to_px(v, 0.0, j * g, &px, &py);
    rect(c, 0.0, floor(py), (double)v->width, floor(py) + lw, j == 0.0 ? axis : minor);
  }
}

/* ---- the body --------------------------------------------------------------------------------- */

/* A body's skin: its centre line (pixel points, with each joint's corner replaced
 * by a quadratic fillet), the unit normal and the half-width at each point. */
#define FILLET_MAX 12 /* segments per fillet */
#define SKIN_MAX ((UL_MAX_LINKS - 1) * (FILLET_MAX + 1) + 2)

typedef struct Skin {
  int n;                   /* points */
  double c[SKIN_MAX][2];   /* centre line, P_0 (tail) first */
  double nrm[SKIN_MAX][2]; /* unit normal (left of the direction of travel along it) */
  double w[SKIN_MAX];      /* half-width, pixels */
} Skin;

static double smooth01(double x) {
  x = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
  return x * x * (3.0 - 2.0 * x);
}

/* Half-width profile along the body, u = arc length / total from the tail P_0 to
 * the head P_N: half the full width at the tail tip, full from 40 % of the
 * length on, easing to 90 % at the head. */
static double taper(double u) {
  return (0.5 + 0.5 * smooth01(u / 0.4)) * (1.0 - 0.1 * smooth01((u - 0.86) / 0.14));
}

static void skin_push(Skin* sk, double x, double y) {
  if (sk->n > 0) {
    double dx = x - sk->c[sk->n - 1][0], dy = y - sk->c[sk->n - 1][1];
    if (dx * dx + dy * dy < 1e-12) {
      return; /* repeated point */
    }
  }
  if (sk->n < SKIN_MAX) {
    sk->c[sk->n][0] = x;
    sk->c[sk->n][1] = y;
    sk->n++;
  }
}

/* The skin over joint points px[0..n] (pixels) with largest half-width r. Each
 * fillet spans 30 % of the shorter neighbouring link on either side of its joint:
 * it stays within 0.15 sin(a/2) of a link length of the joint for a bend a, and
 * its radius of curvature stays above the half-width for bends up to about 1.5 rad. */
static void skin_build(const double (*px)[2], int n, double r, Skin* sk) {
  sk->n = 0;
  skin_push(sk, px[0][0], px[0][1]);
  for (int i = 1; i < n; ++i) {
    double ax = px[i][0] - px[i - 1][0], ay = px[i][1] - px[i - 1][1];
    double bx = px[i + 1][0] - px[i][0], by = px[i + 1][1] - px[i][1];
    double la = hypot(ax, ay), lb = hypot(bx, by);
    if (la < 1e-9 || lb < 1e-9) {
      skin_push(sk, px[i][0], px[i][1]);
      continue;
    }
    ax /= la, ay /= la, bx /= lb, by /= lb;
    double bend = fabs(atan2(ax * by - ay * bx, ax * bx + ay * by));
    double d = 0.3 * fmin(la, lb);
    int m = 2 + (int)ceil(bend * 6.0);
    if (m > FILLET_MAX) {
      m = FILLET_MAX;
    }
    if (bend < 1e-3 || d < 0.5) {
      skin_push(sk, px[i][0], px[i][1]);
      continue;
    }
    double p0x = px[i][0] - d * ax, p0y = px[i][1] - d * ay;
    double p2x = px[i][0] + d * bx, p2y = px[i][1] + d * by;
    for (int k = 0; k <= m; ++k) {
      double t = (double)k / m, u = 1.0 - t;
      skin_push(sk, u * u * p0x + 2.0 * t * u * px[i][0] + t * t * p2x,
                u * u * p0y + 2.0 * t * u * px[i][1] + t * t * p2y);
    }
  }
  skin_push(sk, px[n][0], px[n][1]);
  /* arc length -> half-width; central-difference normals */
  double s[SKIN_MAX], total = 0.0;
  s[0] = 0.0;
  for (int k = 1; k < sk->n; ++k) {
    total += hypot(sk->c[k][0] - sk->c[k - 1][0], sk->c[k][1] - sk->c[k - 1][1]);
    s[k] = total;
  }
  for (int k = 0; k < sk->n; ++k) {
    int k0 = k > 0 ? k - 1 : k, k1 = k + 1 < sk->n ? k + 1 : k;
    double tx = sk->c[k1][0] - sk->c[k0][0], ty = sk->c[k1][1] - sk->c[k0][1];
    double tl = hypot(tx, ty);
    if (tl > 0.0) {
      tx /= tl, ty /= tl;
    } else {
      tx = 1.0, ty = 0.0;
    }
    sk->nrm[k][0] = -ty;
    sk->nrm[k][1] = tx;
    sk->w[k] = r * (total > 0.0 ? taper(s[k] / total) : 1.0);
  }
}

/* The band between fractions f0 < f1 of the half-width on both sides of the
 * centre line, colours k0 at f0 and k1 at f1 (outside: `extra` pixels added to
 * both, for rims and fringes), with round caps of the same band at both ends. */
static void skin_band(ulrContext* c, const Skin* sk, double f0, double e0, double f1, double e1,
                      Rgba k0, Rgba k1) {
  for (int side = -1; side <= 1; side += 2) {
    for (int k = 0; k + 1 < sk->n; ++k) {
      const double* ca = sk->c[k];
      const double* cb = sk->c[k + 1];
      const double* na = sk->nrm[k];
      const double* nb = sk->nrm[k + 1];
      double a0 = side * (f0 * sk->w[k] + e0), a1 = side * (f1 * sk->w[k] + e1);
      double b0 = side * (f0 * sk->w[k + 1] + e0), b1 = side * (f1 * sk->w[k + 1] + e1);
      quad(c, ca[0] + na[0] * a0, ca[1] + na[1] * a0, k0, cb[0] + nb[0] * b0, cb[1] + nb[1] * b0,
           k0, cb[0] + nb[0] * b1, cb[1] + nb[1] * b1, k1, ca[0] + na[0] * a1, ca[1] + na[1] * a1,
           k1);
    }
  }
  /* caps: half annuli around the tail (facing back) and the head (facing forward) */
  for (int end = 0; end < 2; ++end) {
    int k = end ? sk->n - 1 : 0;
    double nx = sk->nrm[k][0], ny = sk->nrm[k][1];
    double tx = ny, ty = -nx; /* forward along the body (tail to head) */
    if (!end) {
      tx = -tx, ty = -ty; /* the tail cap faces backwards */
    }
    double r0 = f0 * sk->w[k] + e0, r1 = f1 * sk->w[k] + e1;
    int segs = disc_segments(r1) / 2 + 2;
    for (int i = 0; i < segs; ++i) {
      double p0 = UL_PI * i / segs, p1 = UL_PI * (i + 1) / segs;
      /* from +normal through the outward tangent to -normal */
      double d0x = nx * cos(p0) + tx * sin(p0), d0y = ny * cos(p0) + ty * sin(p0);
      double d1x = nx * cos(p1) + tx * sin(p1), d1y = ny * cos(p1) + ty * sin(p1);
      const double* o = sk->c[k];
      quad(c, o[0] + r0 * d0x, o[1] + r0 * d0y, k0, o[0] + r1 * d0x, o[1] + r1 * d0y, k1,
           o[0] + r1 * d1x, o[1] + r1 * d1y, k1, o[0] + r0 * d1x, o[1] + r0 * d1y, k0);
    }
  }
}

/* The skin filled: shaded across its width (shading) or flat, with an
 * anti-aliased edge, `grow` pixels wider than its half-width (rims). feather 0
 * leaves the fringe out (stencil passes). */
static void skin_fill(ulrContext* c, const Skin* sk, double grow, Rgba k, int shading, int feather) {
  double in = feather ? -FEATHER : 0.0;
  if (shading) {
    for (int j = 0; j + 1 < NPROFILE; ++j) {
      /* bands at fractions of the inner radius (w - FEATHER + grow) */
      double f0 = kProfile[j], f1 = kProfile[j + 1];
      skin_band(c, sk, f0, f0 * (grow + in), f1, f1 * (grow + in), shade(k, f0), shade(k, f1));
    }
  } else {
    skin_band(c, sk, 0.0, 0.0, 1.0, grow + in, k, k);
  }
  if (feather) {
    Rgba e = shading ? shade(k, 1.0) : k;
    skin_band(c, sk, 1.0, grow - FEATHER, 1.0, grow + FEATHER, e, with_alpha(e, 0.0f));
  }
}

/* Joint points of a body as pixels, and its largest half-width in pixels. */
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

/* The union of capsules along the links (outline style off). */
static void silhouette(ulrContext* c, double (*px)[2], int n, double r, Rgba k, int feather) {
  for (int i = 0; i <= n; ++i) {
    disc(c, px[i][0], px[i][1], r, k, feather);
  }
  for (int i = 0; i < n; ++i) {
    tube(c, px[i][0], px[i][1], px[i + 1][0], px[i + 1][1], r, k, feather);
  }
}

/* The marker of the driven end: a disc in the marker colour inside a white halo. */
static void driven_marker(ulrContext* c, double x, double y, double rm, Rgba k) {
  Rgba white = {1.0f, 1.0f, 1.0f, 1.0f};
  if (rm >= 3.0) {
    disc(c, x, y, rm * 1.3, white, 1);
  }
  disc(c, x, y, rm, k, 1);
}

/* The body itself: skin (or capsules), links, joints, driven end. */
static void draw_body(ulrContext* c, const ulrView* v, const ulrStyle* st, const ulParams* p,
                      const ulSample* s, Rgba k, double mark_scale) {
  double px[UL_MAX_LINKS + 1][2];
  body_px(v, p, s, px);
  double r = body_radius_px(v, st, p);
  int n = p->nlink;
  Rgba rim = scaled(k, 0.42f);
  if (st->outline) {
    Skin sk;
    skin_build((const double(*)[2])px, n, r, &sk);
    if (st->shading) {
      skin_fill(c, &sk, fmax(1.2, 0.1 * r), rim, 0, 1);
    }
    skin_fill(c, &sk, 0.0, k, st->shading, 1);
    if (st->joints) { /* the rigid links inside the skin */
      Rgba link = with_alpha(scaled(k, 0.55f), 0.9f);
      double lw = fmax(1.0, 0.2 * r * mark_scale);
      for (int i = 0; i < n; ++i) {
        segment(c, px[i][0], px[i][1], px[i + 1][0], px[i + 1][1], lw, link);
      }
    }
  } else if (st->shading) {
    silhouette(c, px, n, r + fmax(1.5, 0.12 * r), rim, 1);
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
    Rgba jc = {0.16f, 0.14f, 0.13f, 1.0f};
    Rgba jl = mix(k, (Rgba){1.0f, 1.0f, 1.0f, 1.0f}, 0.55f);
    double rj = fmax(1.0, 0.36 * r * mark_scale);
    for (int i = 1; i < n; ++i) {
      disc(c, px[i][0], px[i][1], rj, jc, 1);
      if (rj >= 3.0) {
        disc(c, px[i][0], px[i][1], 0.45 * rj, jl, 1);
      }
    }
  }
  if (st->mark_driven) {
    driven_marker(c, px[n][0], px[n][1], fmax(1.5, 0.5 * r * mark_scale), rgba(st->driven, 1.0f));
  }
}

/* A second body overlaid: translucent if fill, with its links as a line and its
 * joints drawn crisply on top (thicker when there is no fill). The skin's
 * triangles do not overlap (its two sides meet at the centre line, its caps lie
 * beyond its ends, and the fillets bend less tightly than the half-width), so it
 * is blended directly, with an anti-aliased edge; the capsules overlap at every
 * joint, so they go through the stencil buffer (each pixel blended once, the
 * stencil cleared only around the body). */
static void draw_ghost(ulrContext* c, const ulrView* v, const ulrStyle* st, const ulParams* p,
                       const ulSample* s, Rgba k, int fill) {
  double px[UL_MAX_LINKS + 1][2];
  body_px(v, p, s, px);
  double r = body_radius_px(v, st, p);
  int n = p->nlink;
  if (fill && st->outline) {
    Skin sk;
    skin_build((const double(*)[2])px, n, r, &sk);
    skin_fill(c, &sk, 0.0, k, 0, 1);
  } else if (fill) {
    double x0 = px[0][0], x1 = x0, y0 = px[0][1], y1 = y0;
    for (int i = 1; i <= n; ++i) {
      x0 = fmin(x0, px[i][0]), x1 = fmax(x1, px[i][0]);
      y0 = fmin(y0, px[i][1]), y1 = fmax(y1, px[i][1]);
    }
    double m = r + 2.0;
    int sx = (int)floor(fmax(0.0, x0 - m)), sy = (int)floor(fmax(0.0, y0 - m));
    int sx1 = (int)ceil(fmin((double)c->width, x1 + m)), sy1 = (int)ceil(fmin((double)c->height, y1 + m));
    ulr_batch_flush(c);
    if (sx1 > sx && sy1 > sy) {
      glEnable(GL_SCISSOR_TEST);
      glScissor(sx, sy, sx1 - sx, sy1 - sy);
      glClear(GL_STENCIL_BUFFER_BIT);
      glDisable(GL_SCISSOR_TEST);
    }
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_EQUAL, 0, 0xff);
    glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
    silhouette(c, px, n, r, k, 0);
    ulr_batch_flush(c);
    glDisable(GL_STENCIL_TEST);
  }
  Rgba line = with_alpha(scaled(k, 0.8f), 1.0f);
  polyline(c, (const double(*)[2])px, (size_t)n + 1, fmax(1.0, (fill ? 0.2 : 0.4) * r), line);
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

/* A trail through m pixel points, only where it is in the picture: runs of
 * consecutive segments that reach into the image (grown by the line width) are
 * drawn as polylines, the rest is skipped. A following camera sees a few per cent
 * of a long run's trail; this keeps the triangle count to what shows. */
static void trail_polyline(ulrContext* c, const ulrView* v, const double (*pts)[2], size_t m,
                           double width, Rgba k) {
  double pad = width + 2.0, x1 = v->width + pad, y1 = v->height + pad;
  size_t start = 0;
  int in_run = 0;
  for (size_t j = 0; j + 1 < m; ++j) {
    double ax = pts[j][0], ay = pts[j][1], bx = pts[j + 1][0], by = pts[j + 1][1];
    int seen = !(fmax(ax, bx) < -pad || fmin(ax, bx) > x1 || fmax(ay, by) < -pad ||
                 fmin(ay, by) > y1);
    if (seen && !in_run) {
      start = j;
      in_run = 1;
    } else if (!seen && in_run) {
      polyline(c, pts + start, j - start + 1, width, k);
      in_run = 0;
    }
  }
  if (in_run) {
    polyline(c, pts + start, m - start, width, k);
  }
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
    trail_polyline(c, v, (const double(*)[2])pts, m, fmax(1.0, 0.6 * lw), head_k);
  }
  if (st->com_trail) {
    size_t m = 0;
    for (size_t i = i0; i <= i1; ++i) {
      to_px(v, tr->samples[i].com[0], tr->samples[i].com[1], &pts[m][0], &pts[m][1]);
      m = keep_point(pts, m, i == i1);
    }
    trail_polyline(c, v, (const double(*)[2])pts, m, lw, com_k);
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

void ulr_trail_colors(const ulrStyle* st, int body, ulrRgba* com, ulrRgba* head) {
  const float* bc = body == 0 ? st->body : st->ghost;
  *com = com_trail_color(st, bc);
  *head = head_trail_color(st, bc);
}

/* Sends what is left of the batches and finishes the picture. */
static ulStatus finish(ulrContext* c, char* err, size_t err_sz) {
  ulr_batch_flush(c);
  int oom = c->oom, text_failed = c->text_failed;
  c->oom = 0;
  c->text_failed = 0;
  ulStatus s = ulr_gl_end(c, err, err_sz);
  if (s == UL_OK && oom) {
    ulr_set_err(err, err_sz, "render: out of memory for the triangle batch");
    return UL_ERR_NOMEM;
  }
  if (s == UL_OK && text_failed) {
    ulr_set_err(err, err_sz, "render: the glyph atlas is full (text too large for the image?)");
    return UL_ERR_NOMEM;
  }
  return s;
}

/* 1 if the style draws any text (then a font is needed). */
static int style_has_text(const ulrStyle* st) {
  return st->scale_bar || st->time_label || st->legend || st->hud || st->strobe_readout ||
         (st->caption && st->caption[0]);
}

static ulStatus begin(ulrContext* c, const ulrStyle* st, char* err, size_t err_sz) {
  ulStatus s = ulr_gl_begin(c, err, err_sz);
  if (s != UL_OK) {
    return s;
  }
  if (style_has_text(st) && (s = ulr_text_prepare(c, st->font, err, err_sz)) != UL_OK) {
    return s;
  }
  c->nverts = 0;
  c->ntverts = 0;
  c->oom = 0;
  c->text_failed = 0;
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
                    b == 0 ? rgba(st->ink, 1.0f) : with_alpha(scaled(cols[1], 0.7f), 1.0f));
  }
  s = ulr_overlay_frame(c, v, st, bodies, nbodies, s0->t, grid, err, err_sz);
  ulStatus f = finish(c, err, err_sz);
  return s != UL_OK ? s : f;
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
  s = ulr_overlay_strobe(c, v, st, bodies, nbodies, t0, t1, nposes, grid, err, err_sz);
  ulStatus f = finish(c, err, err_sz);
  return s != UL_OK ? s : f;
}

/* ---- primitives for the overlays ----------------------------------------------------------------- */

void ulr_batch_rect(ulrContext* c, double x0, double y0, double x1, double y1, ulrRgba k) {
  rect(c, x0, y0, x1, y1, k);
}

void ulr_batch_disc(ulrContext* c, double x, double y, double r, ulrRgba k) {
  disc(c, x, y, r, k, 1);
}

void ulr_batch_ring(ulrContext* c, double x, double y, double r0, double r1, ulrRgba k) {
  ring(c, x, y, r0, r1, k);
}

void ulr_batch_polyline(ulrContext* c, const double (*p)[2], size_t n, double width, ulrRgba k) {
  polyline(c, p, n, width, k);
}

/* A rounded rectangle: the inner cross crisp, quarter discs at the corners with
 * an anti-aliased rim, and feathered outer edges. */
void ulr_batch_round_rect(ulrContext* c, double x0, double y0, double x1, double y1, double rad,
                          ulrRgba k) {
  rad = fmin(rad, 0.5 * fmin(x1 - x0, y1 - y0));
  if (rad < 1.0) {
    rect(c, x0, y0, x1, y1, k);
    return;
  }
  rect(c, x0 + rad, y0, x1 - rad, y1, k);
  rect(c, x0, y0 + rad, x0 + rad, y1 - rad, k);
  rect(c, x1 - rad, y0 + rad, x1, y1 - rad, k);
  const double cx[4] = {x0 + rad, x1 - rad, x1 - rad, x0 + rad};
  const double cy[4] = {y0 + rad, y0 + rad, y1 - rad, y1 - rad};
  int n = disc_segments(rad) / 4 + 2;
  Rgba z = with_alpha(k, 0.0f);
  for (int q = 0; q < 4; ++q) {
    double a0 = UL_PI + 0.5 * UL_PI * q; /* quarter q: lower-left first, counter-clockwise */
    for (int i = 0; i < n; ++i) {
      double p0 = a0 + 0.5 * UL_PI * i / n, p1 = a0 + 0.5 * UL_PI * (i + 1) / n;
      double c0 = cos(p0), s0 = sin(p0), c1 = cos(p1), s1 = sin(p1);
      double ri = rad - FEATHER, ro = rad + FEATHER;
      quad(c, cx[q], cy[q], k, cx[q] + ri * c0, cy[q] + ri * s0, k, cx[q] + ri * c1,
           cy[q] + ri * s1, k, cx[q], cy[q], k);
      quad(c, cx[q] + ri * c0, cy[q] + ri * s0, k, cx[q] + ro * c0, cy[q] + ro * s0, z,
           cx[q] + ro * c1, cy[q] + ro * s1, z, cx[q] + ri * c1, cy[q] + ri * s1, k);
    }
  }
}

void ulr_batch_flush(ulrContext* c) {
  flush(c);
  ulr_text_flush(c);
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
