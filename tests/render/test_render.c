/* test_render: the off-screen renderer (src/render/). A short native run of the
 * base case is drawn and the pictures are checked against the trajectory: body
 * pixels lie within the body's half-width of the links and nowhere else (the
 * same world -> pixel transform, ulr_view_project, but an independent distance
 * computation), the smooth tapered skin stays on its links and narrows towards
 * the tail, the driven end is marked, a ghost body sits where its own trajectory
 * says, consecutive frames differ, a strobe holds one colour per posture, the
 * scale bar is as long as its label says. Text: FreeType glyphs have
 * anti-aliased coverage (values strictly between 0 and 255) and descenders, and a
 * caption drawn into a frame leaves ink and partial coverage where it should. The
 * readout's numbers at the end of a window are ul_run's metrics for that window.
 * PNG files are read back with libpng; videos are probed with libavformat. No
 * byte-for-byte comparison with stored images (Mesa versions differ).
 *
 * Exits 77 (skipped) if the library was built without OSMesa, libpng or FreeType.
 * Usage: test_render [NAME-FILTER]
 */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "render_internal.h" /* private helpers (nice numbers, labels, font), on purpose */
#include "ul/core.h"
#include "ul/render.h"
#include "ul_test.h"

#ifdef UL_TEST_HAVE_FFMPEG
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#endif

/* ---- fixtures ------------------------------------------------------------------------------ */

#define W 480
#define H 270
#define FPS 30

static ulParams g_params;
static ulTrajectory g_traj; /* base case, 0..2 s at 30 fps */
static ulrContext* g_ctx;   /* W x H, no multisampling */
static char g_tmp[256];     /* scratch directory, removed at the end */

static void make_fixtures(void) {
  g_params = ul_params_default();
  g_params.t_end = 2.0;
  g_params.sample_dt = 1.0 / FPS;
  ul_trajectory_init(&g_traj, g_params.nlink);
  ulResult res;
  char err[512] = "";
  ulStatus s = ul_run(&g_params, &g_traj, NULL, NULL, &res, err, sizeof err);
  if (s != UL_OK || g_traj.count != 2 * FPS + 1) {
    fprintf(stderr, "fixture run failed: %s (%zu samples)\n", err, g_traj.count);
    exit(1);
  }
  g_ctx = ulr_context_make(W, H, 1, err, sizeof err);
  if (!g_ctx) {
    fprintf(stderr, "ulr_context_make: %s\n", err);
    exit(1);
  }
  snprintf(g_tmp, sizeof g_tmp, "%s", "/tmp/test_render_XXXXXX");
  if (!mkdtemp(g_tmp)) {
    fprintf(stderr, "mkdtemp: %s\n", strerror(errno));
    exit(1);
  }
}

/* Names of the entries of a directory (not . and ..), joined by spaces. */
static int list_dir(const char* dir, char* buf, size_t n) {
  DIR* d = opendir(dir);
  int count = 0;
  buf[0] = '\0';
  if (!d) return -1;
  struct dirent* e;
  while ((e = readdir(d)) != NULL) {
    if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
    size_t len = strlen(buf);
    snprintf(buf + len, n - len, "%s%s", count ? " " : "", e->d_name);
    count++;
  }
  closedir(d);
  return count;
}

static void clear_dir(const char* dir) {
  DIR* d = opendir(dir);
  if (!d) return;
  struct dirent* e;
  char path[512];
  while ((e = readdir(d)) != NULL) {
    if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    unlink(path);
  }
  closedir(d);
}

/* Only the bodies: no grid, trails, markers or text; flat colour. */
static ulrStyle bare_style(void) {
  ulrStyle s = ulr_style_default();
  s.shading = 0;
  s.grid = 0;
  s.scale_bar = 0;
  s.com_trail = 0;
  s.head_trail = 0;
  s.joints = 0;
  s.mark_driven = 0;
  s.time_label = 0;
  s.legend = 0;
  s.hud = 0;
  s.strobe_readout = 0;
  s.outline = 0; /* the links' exact outline (capsules); the skin has its own test */
  s.caption = NULL;
  return s;
}

static int q8(float c) { return (int)lround(c * 255.0); }

static int px_is(const ulrImage* im, int col, int row, int r, int g, int b, int tol) {
  if (col < 0 || row < 0 || col >= im->width || row >= im->height) return 0;
  const uint8_t* p = ulr_image_at(im, col, row);
  return abs(p[0] - r) <= tol && abs(p[1] - g) <= tol && abs(p[2] - b) <= tol;
}

static int px_is_rgb(const ulrImage* im, int col, int row, const float rgb[3], int tol) {
  return px_is(im, col, row, q8(rgb[0]), q8(rgb[1]), q8(rgb[2]), tol);
}

/* Distance (m) from (x, y) to the segment a-b. */
static double seg_dist(double x, double y, const double a[2], const double b[2]) {
  double dx = b[0] - a[0], dy = b[1] - a[1];
  double l2 = dx * dx + dy * dy;
  double u = l2 > 0 ? ((x - a[0]) * dx + (y - a[1]) * dy) / l2 : 0.0;
  u = u < 0 ? 0 : (u > 1 ? 1 : u);
  return hypot(x - a[0] - u * dx, y - a[1] - u * dy);
}

/* Distance (m) from (x, y) to the body polyline of a sample. */
static double body_dist(const ulParams* p, const ulSample* s, double x, double y) {
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(p, s->u, s->theta, pts);
  double d = INFINITY;
  for (int i = 0; i < p->nlink; ++i) d = fmin(d, seg_dist(x, y, pts[i], pts[i + 1]));
  return d;
}

/* World point at the centre of pixel (col, row): the inverse of ulr_view_project. */
static void pixel_world(const ulrView* v, int col, int row, double* x, double* y) {
  *x = v->cx + (col + 0.5 - 0.5 * v->width) / v->scale;
  *y = v->cy - (row + 0.5 - 0.5 * v->height) / v->scale;
}

static ulStatus draw(const ulrView* v, const ulrStyle* st, const ulrBody* b, int nb, double t,
                     ulrImage* im) {
  char err[512] = "";
  ulStatus s = ulr_draw_frame(g_ctx, v, st, b, nb, 0.0, t, err, sizeof err);
  if (s == UL_OK) s = ulr_context_read(g_ctx, im, err, sizeof err);
  if (s != UL_OK) fprintf(stderr, "    draw: %s\n", err);
  return s;
}

/* ---- pure maths ------------------------------------------------------------------------------ */

static void test_view_maths(void) {
  ulrBody b = {&g_params, &g_traj, "native"};
  ulrView v;
  ulr_view_follow(W, H, &b, 1.0, &v);
  /* the view centre maps to the image centre, one metre to `scale` pixels */
  double col, row;
  ulr_view_project(&v, v.cx, v.cy, &col, &row);
  UL_CHECK_NEAR(col, W / 2.0, 1e-9, 0);
  UL_CHECK_NEAR(row, H / 2.0, 1e-9, 0);
  ulr_view_project(&v, v.cx + 1.0, v.cy + 1.0, &col, &row);
  UL_CHECK_NEAR(col - W / 2.0, v.scale, 1e-9, 0);
  UL_CHECK_NEAR(H / 2.0 - row, v.scale, 1e-9, 0); /* y up in the world, rows down */
  /* follow: centred on the centre of mass averaged over one period (30 samples) */
  double sx = 0, sy = 0;
  size_t i0 = ulr_sample_index(&g_traj, 0.5), i1 = ulr_sample_index(&g_traj, 1.5);
  UL_CHECK(i0 == 15 && i1 == 45);
  for (size_t i = i0; i <= i1; ++i) sx += g_traj.samples[i].com[0], sy += g_traj.samples[i].com[1];
  UL_CHECK_NEAR(v.cx, sx / (double)(i1 - i0 + 1), 1e-12, 0);
  UL_CHECK_NEAR(v.cy, sy / (double)(i1 - i0 + 1), 1e-12, 0);
  /* the scale shows at least 2.2 body lengths across and 1.3 down */
  UL_CHECK(v.scale * 2.2 * g_params.length <= W + 1e-9);
  UL_CHECK(v.scale * 1.3 * g_params.length <= H + 1e-9);

  /* fit: every joint point of every sample of the window is inside the margin */
  ulr_view_fit(W, H, &b, 1, 0.0, 2.0, 0.1, &v);
  int touches = 0;
  for (size_t i = 0; i < g_traj.count; ++i) {
    double pts[UL_MAX_LINKS + 1][2];
    ul_body_points(&g_params, g_traj.samples[i].u, g_traj.samples[i].theta, pts);
    for (int k = 0; k <= g_params.nlink; ++k) {
      ulr_view_project(&v, pts[k][0], pts[k][1], &col, &row);
      UL_CHECK(col >= 0.1 * W - 1e-6 && col <= 0.9 * W + 1e-6);
      UL_CHECK(row >= 0.1 * H - 1e-6 && row <= 0.9 * H + 1e-6);
      if (col < 0.15 * W || col > 0.85 * W || row < 0.15 * H || row > 0.85 * H) touches = 1;
    }
  }
  UL_CHECK(touches); /* and it is a tight fit, not a tiny picture */

  /* sample look-up */
  UL_CHECK(ulr_sample_index(&g_traj, -1.0) == 0);
  UL_CHECK(ulr_sample_index(&g_traj, 99.0) == g_traj.count - 1);
  UL_CHECK(ulr_sample_index(&g_traj, 1.0 / FPS * 7.4) == 7);
  UL_CHECK(ulr_sample_index(&g_traj, 1.0 / FPS * 7.6) == 8);
  UL_CHECK_NEAR(ulr_strobe_time(&g_traj, 0.0, 2.0, 0, 5), 0.0, 1e-12, 0);
  UL_CHECK_NEAR(ulr_strobe_time(&g_traj, 0.0, 2.0, 2, 5), 1.0, 1e-12, 0);
  UL_CHECK_NEAR(ulr_strobe_time(&g_traj, 0.0, 2.0, 4, 5), 2.0, 1e-12, 0);
}

static void test_labels(void) {
  UL_CHECK_NEAR(ulr_nice_floor(0.37), 0.2, 1e-15, 0);
  UL_CHECK_NEAR(ulr_nice_floor(7.0), 5.0, 1e-12, 0);
  UL_CHECK_NEAR(ulr_nice_floor(1.0), 1.0, 1e-12, 0);
  UL_CHECK_NEAR(ulr_nice_floor(0.00123), 0.001, 1e-15, 0);
  char buf[32];
  ulr_length_label(0.2, buf, sizeof buf);
  UL_CHECK(strcmp(buf, "20 cm") == 0);
  ulr_length_label(2.0, buf, sizeof buf);
  UL_CHECK(strcmp(buf, "2 m") == 0);
  ulr_length_label(0.0005, buf, sizeof buf);
  UL_CHECK(strcmp(buf, "0.5 mm") == 0);
  ulr_length_label(0.05, buf, sizeof buf);
  UL_CHECK(strcmp(buf, "5 cm") == 0);
  /* strobe colours: distinct from one posture to the next, pale first */
  float a[3], b[3];
  ulr_strobe_color(0, 8, a);
  ulr_strobe_color(7, 8, b);
  UL_CHECK(a[0] + a[1] + a[2] > b[0] + b[1] + b[2]);
  for (int i = 0; i + 1 < 8; ++i) {
    ulr_strobe_color(i, 8, a);
    ulr_strobe_color(i + 1, 8, b);
    UL_CHECK(fabs(a[0] - b[0]) + fabs(a[1] - b[1]) + fabs(a[2] - b[2]) > 0.05);
  }
}

/* ---- frames ------------------------------------------------------------------------------------ */

/* Body pixels are exactly those within the body's half-width of the links. */
static void test_frame_coverage(void) {
  ulrStyle st = bare_style();
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  const size_t samples[] = {0, 17, 45, 60};
  for (size_t k = 0; k < sizeof samples / sizeof samples[0]; ++k) {
    const ulSample* s = &g_traj.samples[samples[k]];
    ulrBody b = {&g_params, &g_traj, NULL};
    ulrView v;
    ulr_view_follow(W, H, &b, s->t, &v);
    if (draw(&v, &st, &b, 1, s->t, &im) != UL_OK) {
      UL_CHECK(0);
      break;
    }
    double r_px = st.body_radius * g_params.length * v.scale;
    UL_CHECK(r_px > 4.0); /* the test needs a body several pixels wide */
    long inside = 0, outside = 0, bad_in = 0, bad_out = 0;
    for (int row = 0; row < H; ++row) {
      for (int col = 0; col < W; ++col) {
        double x, y;
        pixel_world(&v, col, row, &x, &y);
        double d = body_dist(&g_params, s, x, y) * v.scale; /* pixels */
        if (d < r_px - 1.5) {
          inside++;
          bad_in += !px_is_rgb(&im, col, row, st.body, 1);
        } else if (d > r_px + 1.5) {
          outside++;
          bad_out += !px_is_rgb(&im, col, row, st.background, 1);
        }
      }
    }
    /* the inner region's area: a band of half-width r_px - 1.5 along the links plus
       the two end caps (bends shift it by a few per cent) */
    double ri = r_px - 1.5;
    double area = 2.0 * ri * g_params.length * v.scale + UL_PI * ri * ri;
    UL_CHECK(inside > 0.9 * area && inside < 1.1 * area);
    if (!(inside > 0.9 * area && inside < 1.1 * area)) {
      fprintf(stderr, "    inside %ld pixels, expected about %.0f\n", inside, area);
    }
    UL_CHECK(outside > 0);
    UL_CHECK(bad_in == 0);
    UL_CHECK(bad_out == 0);
    if (bad_in || bad_out) {
      fprintf(stderr, "    sample %zu: %ld of %ld inside and %ld of %ld outside wrong\n",
              samples[k], bad_in, inside, bad_out, outside);
    }
    /* and each link midpoint, projected, is a body pixel */
    double pts[UL_MAX_LINKS + 1][2];
    ul_body_points(&g_params, s->u, s->theta, pts);
    for (int i = 0; i < g_params.nlink; ++i) {
      double col, row;
      ulr_view_project(&v, 0.5 * (pts[i][0] + pts[i + 1][0]), 0.5 * (pts[i][1] + pts[i + 1][1]),
                       &col, &row);
      UL_CHECK(px_is_rgb(&im, (int)floor(col), (int)floor(row), st.body, 1));
    }
  }
  ulr_image_destroy(&im);
}

/* A multisampled context (used for stills) draws the same picture: body pixels
 * well inside the links, ground well outside. */
static void test_multisample_context(void) {
  char err[256] = "";
  ulrContext* c4 = ulr_context_make(W, H, 4, err, sizeof err);
  UL_CHECK(c4 != NULL);
  if (!c4) return;
  ulrStyle st = bare_style();
  const ulSample* s = &g_traj.samples[20];
  ulrBody b = {&g_params, &g_traj, NULL};
  ulrView v;
  ulr_view_follow(W, H, &b, s->t, &v);
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  UL_CHECK(ulr_draw_frame(c4, &v, &st, &b, 1, 0.0, s->t, err, sizeof err) == UL_OK);
  UL_CHECK(ulr_context_read(c4, &im, err, sizeof err) == UL_OK);
  double r_px = st.body_radius * g_params.length * v.scale;
  long bad = 0, checked = 0;
  for (int row = 0; row < H; row += 3) {
    for (int col = 0; col < W; col += 3) {
      double x, y;
      pixel_world(&v, col, row, &x, &y);
      double d = body_dist(&g_params, s, x, y) * v.scale;
      if (d < r_px - 2.0) {
        bad += !px_is_rgb(&im, col, row, st.body, 1), checked++;
      } else if (d > r_px + 2.0) {
        bad += !px_is_rgb(&im, col, row, st.background, 1), checked++;
      }
    }
  }
  UL_CHECK(checked > 1000);
  UL_CHECK(bad == 0);
  ulr_image_destroy(&im);
  ulr_context_free(c4);
}

/* The full default style (skin, readout, legend): links in the body's hue, the
 * driven end (P_N) marked, and the picture deterministic within a process. */
static void test_frame_default_style(void) {
  ulrStyle st = ulr_style_default();
  st.caption = "test";
  ulrImage im, im2;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  UL_CHECK(ulr_image_init(&im2, W, H) == UL_OK);
  const ulSample* s = &g_traj.samples[40];
  ulrBody b = {&g_params, &g_traj, "native"};
  ulrView v;
  ulr_view_follow(W, H, &b, s->t, &v);
  UL_CHECK(draw(&v, &st, &b, 1, s->t, &im) == UL_OK);
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(&g_params, s->u, s->theta, pts);
  for (int i = 0; i < g_params.nlink; ++i) {
    /* a quarter along each link, clear of the joint discs */
    double col, row;
    ulr_view_project(&v, 0.75 * pts[i][0] + 0.25 * pts[i + 1][0],
                     0.75 * pts[i][1] + 0.25 * pts[i + 1][1], &col, &row);
    const uint8_t* p = ulr_image_at(&im, (int)floor(col), (int)floor(row));
    UL_CHECK(p[0] > p[1] && p[1] > p[2] && p[0] - p[2] > 80); /* orange */
  }
  double col, row;
  int n = g_params.nlink;
  ulr_view_project(&v, pts[n][0], pts[n][1], &col, &row);
  /* the driven end is marked in the marker colour (Okabe-Ito vermillion; it was pure red
     before the colour-blind-safe palette) */
  UL_CHECK(px_is_rgb(&im, (int)floor(col), (int)floor(row), st.driven, 2));
  ulr_view_project(&v, pts[0][0], pts[0][1], &col, &row);
  UL_CHECK(!px_is_rgb(&im, (int)floor(col), (int)floor(row), st.driven, 40)); /* the free end is not */

  UL_CHECK(draw(&v, &st, &b, 1, s->t, &im2) == UL_OK);
  UL_CHECK(memcmp(im.data, im2.data, (size_t)W * H * 3) == 0);
  ulr_image_destroy(&im);
  ulr_image_destroy(&im2);
}

static void test_consecutive_frames_differ(void) {
  ulrStyle st = ulr_style_default();
  ulrImage a, b2;
  UL_CHECK(ulr_image_init(&a, W, H) == UL_OK);
  UL_CHECK(ulr_image_init(&b2, W, H) == UL_OK);
  ulrBody b = {&g_params, &g_traj, NULL};
  for (size_t i = 30; i < 33; ++i) {
    ulrView v;
    ulr_view_follow(W, H, &b, g_traj.samples[i].t, &v);
    UL_CHECK(draw(&v, &st, &b, 1, g_traj.samples[i].t, &a) == UL_OK);
    ulr_view_follow(W, H, &b, g_traj.samples[i + 1].t, &v);
    UL_CHECK(draw(&v, &st, &b, 1, g_traj.samples[i + 1].t, &b2) == UL_OK);
    long diff = 0;
    for (size_t k = 0; k < (size_t)W * H * 3; k += 3) {
      diff += memcmp(a.data + k, b2.data + k, 3) != 0;
    }
    UL_CHECK(diff > 200);
  }
  ulr_image_destroy(&a);
  ulr_image_destroy(&b2);
}

/* A second body, drawn as a translucent ghost, sits where its trajectory says. */
static void test_ghost_overlay(void) {
  ulTrajectory tr2;
  ul_trajectory_init(&tr2, g_params.nlink);
  const double shift = 0.6 * g_params.length; /* m, across the heading */
  for (size_t i = 0; i < g_traj.count; ++i) {
    ulSample s = g_traj.samples[i];
    s.u[1] += shift;
    s.com[1] += shift;
    UL_CHECK(ul_trajectory_push(&tr2, &s) == UL_OK);
  }
  ulrStyle st = bare_style();
  ulrBody bodies[2] = {{&g_params, &g_traj, "native"}, {&g_params, &tr2, "bullet"}};
  const size_t k = 50;
  double t = g_traj.samples[k].t;
  ulrView v;
  ulr_view_fit(W, H, bodies, 2, t, t, 0.1, &v);
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  UL_CHECK(draw(&v, &st, bodies, 2, t, &im) == UL_OK);
  /* ghost over the ground: alpha blend of the two colours */
  int expect[3];
  for (int c = 0; c < 3; ++c) {
    double bg = q8(st.background[c]) / 255.0;
    expect[c] = (int)lround(255.0 * (st.ghost_alpha * st.ghost[c] + (1 - st.ghost_alpha) * bg));
  }
  const ulSample* s1 = &g_traj.samples[k];
  const ulSample* s2 = &tr2.samples[k];
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(&g_params, s2->u, s2->theta, pts);
  double r = st.body_radius * g_params.length; /* m */
  int checked = 0;
  for (int i = 0; i < g_params.nlink; ++i) {
    /* beside the ghost's centre line, within its half-width */
    double dx = pts[i + 1][0] - pts[i][0], dy = pts[i + 1][1] - pts[i][1], l = hypot(dx, dy);
    double x = 0.5 * (pts[i][0] + pts[i + 1][0]) - dy / l * 0.6 * r;
    double y = 0.5 * (pts[i][1] + pts[i + 1][1]) + dx / l * 0.6 * r;
    if (body_dist(&g_params, s1, x, y) < 2.0 * r) continue; /* over the native body */
    double col, row;
    ulr_view_project(&v, x, y, &col, &row);
    UL_CHECK(px_is(&im, (int)floor(col), (int)floor(row), expect[0], expect[1], expect[2], 2));
    checked++;
  }
  UL_CHECK(checked >= 2);
  /* the native body is drawn in its own colour where it is */
  ul_body_points(&g_params, s1->u, s1->theta, pts);
  for (int i = 0; i < g_params.nlink; ++i) {
    double col, row;
    ulr_view_project(&v, 0.5 * (pts[i][0] + pts[i + 1][0]), 0.5 * (pts[i][1] + pts[i + 1][1]),
                     &col, &row);
    UL_CHECK(px_is_rgb(&im, (int)floor(col), (int)floor(row), st.body, 1));
  }
  ulr_image_destroy(&im);
  ul_trajectory_destroy(&tr2);
}

/* The scale bar is as long as its 1-2-5 label says, at the view's scale. */
static void test_scale_bar(void) {
  ulrStyle st = bare_style();
  st.scale_bar = 1;
  ulrBody b = {&g_params, &g_traj, NULL};
  ulrView v;
  ulr_view_follow(W, H, &b, 1.0, &v);
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  UL_CHECK(draw(&v, &st, &b, 1, 1.0, &im) == UL_OK);
  /* longest horizontal run of ink in the bottom-left quarter */
  int best = 0;
  for (int row = H / 2; row < H; ++row) {
    int run = 0;
    for (int col = 0; col < W / 2; ++col) {
      const uint8_t* p = ulr_image_at(&im, col, row);
      run = (p[0] < 70 && p[1] < 70 && p[2] < 80) ? run + 1 : 0;
      if (run > best) best = run;
    }
  }
  double metres = best / v.scale;
  double nice = ulr_nice_floor(metres * 1.02);
  UL_CHECK_NEAR(metres, nice, 1.5 / v.scale, 0); /* a 1-2-5 length, to a pixel or so */
  UL_CHECK(best >= 0.08 * W && best <= 0.2 * W + 1);
  ulr_image_destroy(&im);
}

static void test_bad_arguments(void) {
  char err[256] = "";
  ulrStyle st = ulr_style_default();
  ulrBody b = {&g_params, &g_traj, NULL};
  ulrView v;
  ulr_view_follow(W + 2, H, &b, 0.0, &v); /* wrong size for the context */
  UL_CHECK(ulr_draw_frame(g_ctx, &v, &st, &b, 1, 0, 0, err, sizeof err) == UL_ERR_ARG);
  UL_CHECK(strstr(err, "context") != NULL);
  ulr_view_follow(W, H, &b, 0.0, &v);
  UL_CHECK(ulr_draw_frame(g_ctx, &v, &st, &b, 3, 0, 0, err, sizeof err) == UL_ERR_ARG);
  ulTrajectory empty;
  ul_trajectory_init(&empty, g_params.nlink);
  ulrBody e = {&g_params, &empty, NULL};
  UL_CHECK(ulr_draw_frame(g_ctx, &v, &st, &e, 1, 0, 0, err, sizeof err) == UL_ERR_ARG);
  UL_CHECK(ulr_draw_strobe(g_ctx, &v, &st, &b, 1, 0, 1, 1, err, sizeof err) == UL_ERR_ARG);
  UL_CHECK(ulr_draw_strobe(g_ctx, &v, &st, &b, 1, 1, 1, 4, err, sizeof err) == UL_ERR_ARG);
  UL_CHECK(ulr_context_make(8, 100, 1, err, sizeof err) == NULL);
  UL_CHECK(strstr(err, "8x100") != NULL);
  UL_CHECK(ulr_context_make(100, ULR_MAX_SIZE + 1, 1, err, sizeof err) == NULL);
  UL_CHECK(ulr_size_check(ULR_MIN_SIZE, ULR_MAX_SIZE, err, sizeof err) == UL_OK);
  UL_CHECK(ulr_size_check(ULR_MIN_SIZE - 1, 100, err, sizeof err) == UL_ERR_RANGE);
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, 10, 10) == UL_OK);
  UL_CHECK(ulr_context_read(g_ctx, &im, err, sizeof err) == UL_ERR_ARG);
  ulr_image_destroy(&im);
  ulr_image_destroy(&im); /* twice is harmless */
  ulr_context_free(NULL);
  ulr_png_pool_free(NULL);
  ulr_video_free(NULL);
}


/* ---- the skin ---------------------------------------------------------------------------------- */

/* Pixels of the body's colour along the line through (x, y) (world) in direction
 * (dx, dy), within +-range m: the body's width there, in pixels. */
static int width_across(const ulrImage* im, const ulrView* v, const float rgb[3], double x,
                        double y, double dx, double dy, double range) {
  int count = 0, last_col = -1, last_row = -1;
  for (double s = -range; s <= range; s += 0.25 / v->scale) {
    double col, row;
    ulr_view_project(v, x + s * dx, y + s * dy, &col, &row);
    int c = (int)floor(col), r = (int)floor(row);
    if (c == last_col && r == last_row) continue;
    last_col = c, last_row = r;
    count += px_is_rgb(im, c, r, rgb, 2);
  }
  return count;
}

/* The smooth skin (flat colour): it lies on the links -- never farther from them
 * than its half-width plus the fillets' offset at the joints --, covers the links'
 * midpoints and joints, and is narrower at the tail (P_0) than mid-body. */
static void test_skin_outline(void) {
  ulrStyle st = bare_style();
  st.outline = 1;
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  const size_t samples[] = {17, 45};
  for (size_t k = 0; k < sizeof samples / sizeof samples[0]; ++k) {
    const ulSample* s = &g_traj.samples[samples[k]];
    ulrBody b = {&g_params, &g_traj, NULL};
    ulrView v;
    ulr_view_follow(W, H, &b, s->t, &v);
    if (draw(&v, &st, &b, 1, s->t, &im) != UL_OK) {
      UL_CHECK(0);
      break;
    }
    double pts[UL_MAX_LINKS + 1][2];
    ul_body_points(&g_params, s->u, s->theta, pts);
    /* the fillet at a joint with bend a lies within 0.15 sin(a/2) of the shorter
       link's length of the links (draw.c); take the largest bend */
    double slack = 0.0;
    for (int i = 1; i < g_params.nlink; ++i) {
      double a = fabs(s->theta[i] - s->theta[i - 1]);
      double l = fmin((g_params.length / g_params.nlink), (g_params.length / g_params.nlink));
      slack = fmax(slack, 0.15 * sin(0.5 * a) * l * v.scale);
    }
    double r_px = st.body_radius * g_params.length * v.scale;
    long off = 0, body = 0;
    for (int row = 0; row < H; ++row) {
      for (int col = 0; col < W; ++col) {
        if (px_is_rgb(&im, col, row, st.background, 1)) continue;
        double x, y;
        pixel_world(&v, col, row, &x, &y);
        double d = body_dist(&g_params, s, x, y) * v.scale;
        body++;
        if (d > r_px + slack + 1.5) off++;
      }
    }
    UL_CHECK(body > 0.5 * 2.0 * r_px * g_params.length * v.scale); /* a body, not a line */
    UL_CHECK(off == 0);
    if (off) fprintf(stderr, "    sample %zu: %ld of %ld skin pixels off the links\n", samples[k], off, body);
    for (int i = 0; i <= g_params.nlink; ++i) { /* joints, ends */
      double col, row;
      ulr_view_project(&v, pts[i][0], pts[i][1], &col, &row);
      UL_CHECK(px_is_rgb(&im, (int)floor(col), (int)floor(row), st.body, 1));
    }
    for (int i = 0; i < g_params.nlink; ++i) { /* link midpoints */
      double col, row;
      ulr_view_project(&v, 0.5 * (pts[i][0] + pts[i + 1][0]), 0.5 * (pts[i][1] + pts[i + 1][1]),
                       &col, &row);
      UL_CHECK(px_is_rgb(&im, (int)floor(col), (int)floor(row), st.body, 1));
    }
    /* tapered: across link 1 near the tail vs across the middle link */
    double l1 = (g_params.length / g_params.nlink);
    double ux = (pts[1][0] - pts[0][0]) / l1, uy = (pts[1][1] - pts[0][1]) / l1;
    int w_tail = width_across(&im, &v, st.body, pts[0][0] + 0.05 * l1 * ux,
                              pts[0][1] + 0.05 * l1 * uy, -uy, ux, 2.0 * st.body_radius * g_params.length);
    int m = g_params.nlink / 2;
    double lm = (g_params.length / g_params.nlink);
    double mx = (pts[m + 1][0] - pts[m][0]) / lm, my = (pts[m + 1][1] - pts[m][1]) / lm;
    int w_mid = width_across(&im, &v, st.body, 0.5 * (pts[m][0] + pts[m + 1][0]),
                             0.5 * (pts[m][1] + pts[m + 1][1]), -my, mx,
                             2.0 * st.body_radius * g_params.length);
    UL_CHECK(w_mid >= 2.0 * r_px - 3.0 && w_mid <= 2.0 * r_px + 3.0); /* full width mid-body */
    UL_CHECK(w_tail < 0.8 * w_mid && w_tail > 0.3 * w_mid);
    if (!(w_tail < 0.8 * w_mid)) fprintf(stderr, "    tail %d px, middle %d px\n", w_tail, w_mid);
  }
  ulr_image_destroy(&im);
}

/* ---- text ------------------------------------------------------------------------------------------ */

/* FreeType glyphs: found in Debian's DejaVu Sans, anti-aliased (partial coverage),
 * with descenders, kerning, cached once, and UTF-8 decoded. */
static void test_font_glyphs(void) {
  char err[512] = "", path[512] = "";
  UL_CHECK(ulr_font_find(ULR_FACE_REGULAR, path, sizeof path, err, sizeof err) == UL_OK);
  UL_CHECK(strstr(path, "DejaVuSans") != NULL);
  ulrFont* f = ulr_font_make(NULL, err, sizeof err);
  UL_CHECK(f != NULL);
  if (!f) {
    fprintf(stderr, "    %s\n", err);
    return;
  }
  const int px = 24;
  int aw = 0, ah = 0;
  /* 'g' descends below the baseline, 'H' sits on it */
  ulrGlyph g = *ulr_font_glyph(f, ULR_FACE_REGULAR, px, 'g');
  ulrGlyph hh = *ulr_font_glyph(f, ULR_FACE_REGULAR, px, 'H');
  UL_CHECK(g.w > 0 && g.h > 0 && hh.w > 0 && hh.h > 0);
  UL_CHECK(g.top - g.h <= -4);                      /* descender, px below the baseline */
  UL_CHECK(abs(hh.top - hh.h) <= 1);                /* cap on the baseline */
  UL_CHECK(hh.top >= 16 && hh.top <= 19);           /* cap height ~0.73 em */
  /* coverage: some full, some partial (anti-aliased), background zero */
  const uint8_t* atlas = ulr_font_atlas(f, &aw, &ah);
  long full = 0, partial = 0;
  for (int r = 0; r < g.h; ++r) {
    for (int c = 0; c < g.w; ++c) {
      uint8_t v = atlas[(size_t)(g.y + r) * (size_t)aw + (size_t)(g.x + c)];
      full += v == 255;
      partial += v > 0 && v < 255;
    }
  }
  UL_CHECK(full > 10);
  UL_CHECK(partial > 10);
  UL_CHECK(atlas[(size_t)(g.y - 1) * (size_t)aw + (size_t)g.x] == 0); /* padding */
  /* cached: the same place the second time, nothing new in the atlas */
  int y0, y1, gen;
  ulr_font_atlas_clean(f);
  const ulrGlyph* g2 = ulr_font_glyph(f, ULR_FACE_REGULAR, px, 'g');
  UL_CHECK(g2->x == g.x && g2->y == g.y);
  UL_CHECK(!ulr_font_atlas_dirty(f, &y0, &y1, &gen));
  /* bold is another face, a larger size another glyph */
  const ulrGlyph* gb = ulr_font_glyph(f, ULR_FACE_BOLD, px, 'H');
  UL_CHECK(gb && gb->w > hh.w);
  UL_CHECK(strstr(ulr_font_path(f, ULR_FACE_BOLD), "Bold") != NULL);
  const ulrGlyph* big = ulr_font_glyph(f, ULR_FACE_REGULAR, 2 * px, 'H');
  UL_CHECK(big && big->h >= 2 * hh.h - 2);
  /* digits differ pairwise (bitmaps), and share one advance (tabular figures) */
  ulrGlyph d[10];
  for (int i = 0; i < 10; ++i) d[i] = *ulr_font_glyph(f, ULR_FACE_REGULAR, px, (uint32_t)('0' + i));
  for (int i = 0; i < 10; ++i) {
    UL_CHECK(d[i].advance == d[0].advance);
    for (int j = i + 1; j < 10; ++j) {
      long diff = 0;
      for (int r = 0; r < px; ++r)
        for (int c = 0; c < px; ++c) {
          int vi = (r < d[i].h && c < d[i].w) ? atlas[(size_t)(d[i].y + r) * aw + d[i].x + c] : 0;
          int vj = (r < d[j].h && c < d[j].w) ? atlas[(size_t)(d[j].y + r) * aw + d[j].x + c] : 0;
          diff += abs(vi - vj);
        }
      UL_CHECK(diff > 2000);
    }
  }
  /* kerning: "AV" is tighter than its two advances; widths add up */
  ulrGlyph A = *ulr_font_glyph(f, ULR_FACE_REGULAR, px, 'A');
  ulrGlyph V = *ulr_font_glyph(f, ULR_FACE_REGULAR, px, 'V');
  long kern = ulr_font_kern(f, ULR_FACE_REGULAR, px, &A, &V);
  UL_CHECK(kern < 0);
  UL_CHECK_NEAR(ulr_font_text_width(f, ULR_FACE_REGULAR, px, "AV"), (A.advance + V.advance + kern) / 64.0, 1e-9, 0);
  /* glyphs beyond ASCII: micro, minus, superscript minus */
  const ulrGlyph* mu = ulr_font_glyph(f, ULR_FACE_REGULAR, px, 0xB5);
  UL_CHECK(mu && mu->index != 0 && mu->w > 0);
  const ulrGlyph* minus = ulr_font_glyph(f, ULR_FACE_REGULAR, px, 0x2212);
  UL_CHECK(minus && minus->index != 0);
  ulr_font_free(f);
  ulr_font_free(NULL);

  /* UTF-8 */
  const char* u = "a\xC2\xB5\xE2\x88\x92\xF0\x9F\x90\x8D\xFF" "b\xE2\x88";
  UL_CHECK(ulr_utf8_next(&u) == 'a');
  UL_CHECK(ulr_utf8_next(&u) == 0xB5);
  UL_CHECK(ulr_utf8_next(&u) == 0x2212);
  UL_CHECK(ulr_utf8_next(&u) == 0x1F40D);
  UL_CHECK(ulr_utf8_next(&u) == 0xFFFD); /* invalid lead byte */
  UL_CHECK(ulr_utf8_next(&u) == 'b');
  UL_CHECK(ulr_utf8_next(&u) == 0xFFFD); /* truncated */
  UL_CHECK(ulr_utf8_next(&u) == 0);

  /* a font that is not there: a message naming it, from the library and from drawing */
  UL_CHECK(ulr_font_make("/no/such/font.ttf", err, sizeof err) == NULL);
  UL_CHECK(strstr(err, "/no/such/font.ttf") != NULL);
  ulrStyle st = bare_style();
  st.caption = "text";
  st.font = "/no/such/font.ttf";
  ulrBody b = {&g_params, &g_traj, NULL};
  ulrView v;
  ulr_view_follow(W, H, &b, 0.0, &v);
  UL_CHECK(ulr_draw_frame(g_ctx, &v, &st, &b, 1, 0.0, 0.0, err, sizeof err) == UL_ERR_IO);
  UL_CHECK(strstr(err, "/no/such/font.ttf") != NULL);
}

/* Bounding box and counts of the pixels in a rectangle that differ from a colour. */
typedef struct Ink {
  long ink, partial;      /* pixels near the ink colour; strictly between ink and paper */
  int c0, r0, c1, r1;     /* bounding box of everything that is not paper */
} Ink;

static Ink ink_in(const ulrImage* im, int c0, int r0, int c1, int r1, const float paper[3],
                  const float ink[3]) {
  Ink k = {0, 0, 1 << 30, 1 << 30, -1, -1};
  for (int row = r0; row < r1; ++row) {
    for (int col = c0; col < c1; ++col) {
      if (px_is_rgb(im, col, row, paper, 2)) continue;
      const uint8_t* p = ulr_image_at(im, col, row);
      if (px_is_rgb(im, col, row, ink, 12)) {
        k.ink++;
      } else if (p[0] < q8(paper[0]) - 2 && p[0] > q8(ink[0]) + 12) {
        k.partial++;
      }
      if (col < k.c0) k.c0 = col;
      if (row < k.r0) k.r0 = row;
      if (col > k.c1) k.c1 = col;
      if (row > k.r1) k.r1 = row;
    }
  }
  return k;
}

/* A caption drawn into a frame: ink and anti-aliased edges inside its panel at the
 * top left, descenders below the baseline, nothing elsewhere; a longer caption is
 * wider; the readout adds text at the bottom right. */
static void test_text_drawn(void) {
  ulrStyle st = bare_style();
  st.grid = 0;
  const float white[3] = {1.0f, 1.0f, 1.0f};
  ulrBody b = {&g_params, &g_traj, NULL};
  ulrView v;
  ulr_view_follow(W, H, &b, 1.0, &v);
  v.cx += 10.0; /* the body far off-picture: only the overlays are drawn */
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
  /* the panel is translucent white over the ground; find its colour at its corner area */
  st.caption = "HHHH";
  UL_CHECK(draw(&v, &st, &b, 1, 1.0, &im) == UL_OK);
  const uint8_t* pp = ulr_image_at(&im, 12, 9);
  float paper[3] = {pp[0] / 255.0f, pp[1] / 255.0f, pp[2] / 255.0f};
  UL_CHECK(pp[0] > 240 && !px_is_rgb(&im, 12, 9, st.background, 1)); /* a light panel */
  (void)white;
  Ink hk = ink_in(&im, 0, 0, W / 2, H / 3, paper, st.ink);
  UL_CHECK(hk.ink > 20);
  UL_CHECK(hk.partial > 10); /* anti-aliased: coverage between 0 and 255 */
  /* the rest of the picture is ground */
  long stray = 0;
  for (int row = H / 3; row < H; ++row)
    for (int col = 0; col < W; ++col) stray += !px_is_rgb(&im, col, row, st.background, 1);
  UL_CHECK(stray == 0);
  /* "gggg" reaches lower than "HHHH" (descenders), at the same left edge */
  st.caption = "gggg";
  UL_CHECK(draw(&v, &st, &b, 1, 1.0, &im) == UL_OK);
  Ink gk = ink_in(&im, 0, 0, W / 2, H / 3, paper, st.ink);
  /* the panel grows with the descender too, so compare the ink only */
  int h_bottom = -1, g_bottom = -1;
  ulrImage im_h;
  UL_CHECK(ulr_image_init(&im_h, W, H) == UL_OK);
  st.caption = "HHHH";
  UL_CHECK(draw(&v, &st, &b, 1, 1.0, &im_h) == UL_OK);
  for (int row = 0; row < H / 3; ++row)
    for (int col = 0; col < W / 2; ++col) {
      if (px_is_rgb(&im_h, col, row, st.ink, 60)) h_bottom = row;
      if (px_is_rgb(&im, col, row, st.ink, 60)) g_bottom = row;
    }
  UL_CHECK(g_bottom >= h_bottom + 2);
  UL_CHECK(gk.partial > 10);
  /* a longer caption sets wider */
  st.caption = "HHHHHHHH";
  UL_CHECK(draw(&v, &st, &b, 1, 1.0, &im) == UL_OK);
  Ink lk = ink_in(&im, 0, 0, W, H / 3, paper, st.ink);
  UL_CHECK(lk.c1 - lk.c0 > hk.c1 - hk.c0 + 20);
  /* the readout: text in the bottom-right quarter */
  st.caption = NULL;
  st.hud = 1;
  UL_CHECK(draw(&v, &st, &b, 1, 1.5, &im) == UL_OK);
  Ink rk = ink_in(&im, W / 2, H / 2, W, H, paper, st.ink);
  UL_CHECK(rk.ink + rk.partial > 200);
  ulr_image_destroy(&im_h);
  ulr_image_destroy(&im);
}

/* ---- readout -------------------------------------------------------------------------------------- */

static void test_readout_format(void) {
  char b[64];
  ulr_format_si(0.026992, "m/s", b, sizeof b);
  UL_CHECK(strcmp(b, "27.0 mm/s") == 0);
  ulr_format_si(3.1753, "W", b, sizeof b);
  UL_CHECK(strcmp(b, "3.18 W") == 0);
  ulr_format_si(1.708e-5, "m/s", b, sizeof b);
  UL_CHECK(strcmp(b, "17.1 \xC2\xB5m/s") == 0);
  ulr_format_si(-0.154, "m/s", b, sizeof b);
  UL_CHECK(strcmp(b, "\xE2\x88\x92" "154 mm/s") == 0);
  ulr_format_si(1.074e-11, "W", b, sizeof b);
  UL_CHECK(strcmp(b, "10.7 pW") == 0);
  ulr_format_si(0.99996, "W", b, sizeof b);
  UL_CHECK(strcmp(b, "1.00 W") == 0);
  ulr_format_si(0.0009996, "W", b, sizeof b);
  UL_CHECK(strcmp(b, "1.00 mW") == 0);
  ulr_format_si(0.0, "W", b, sizeof b);
  UL_CHECK(strcmp(b, "0 W") == 0);
  ulr_format_si(NAN, "W", b, sizeof b);
  UL_CHECK(strcmp(b, "\xE2\x80\x94") == 0);
  ulr_format_number(161.4, b, sizeof b);
  UL_CHECK(strcmp(b, "161") == 0);
  ulr_format_number(5.0449, b, sizeof b);
  UL_CHECK(strcmp(b, "5.04") == 0);
  ulr_format_number(0.5624, b, sizeof b);
  UL_CHECK(strcmp(b, "0.562") == 0);
  ulr_format_number(-2450.0, b, sizeof b);
  UL_CHECK(strcmp(b, "\xE2\x88\x92" "2450") == 0);
  ulr_format_number(1.2e-5, b, sizeof b);
  UL_CHECK(strcmp(b, "1.20\xC3\x97" "10\xE2\x81\xBB\xE2\x81\xB5") == 0);
  ulr_format_number(3.4e5, b, sizeof b);
  UL_CHECK(strcmp(b, "3.40\xC3\x97" "10\xE2\x81\xB5") == 0);
  ulr_format_percent(0.00005, b, sizeof b);
  UL_CHECK(strcmp(b, "+0.005 %") == 0);
  ulr_format_percent(-0.0231, b, sizeof b);
  UL_CHECK(strcmp(b, "\xE2\x88\x92" "2.31 %") == 0);
  ulr_format_percent(0.0, b, sizeof b);
  UL_CHECK(strcmp(b, "0.000 %") == 0);
}

/* The readout's numbers at the end of a window are ul_run's metrics for that window,
 * and the last-cycle numbers follow the metric definitions from the samples. */
static void test_readout_matches_run(void) {
  ulParams p = ul_params_default();
  p.t_start = 0.5;
  p.t_end = 2.0;
  p.sample_dt = 1.0 / FPS;
  ulTrajectory tr;
  ul_trajectory_init(&tr, p.nlink);
  ulResult res;
  char err[512] = "";
  UL_CHECK(ul_run(&p, &tr, NULL, NULL, &res, err, sizeof err) == UL_OK);
  if (tr.count < 10) {
    ul_trajectory_destroy(&tr);
    return;
  }
  double from = ulr_readout_from(&p, &tr);
  UL_CHECK_NEAR(from, 0.5, 1e-12, 0);
  ulrReadout ro;
  UL_CHECK(ulr_readout_compute(&p, &tr, from, p.t_end, &ro, err, sizeof err) == UL_OK);
  UL_CHECK(ro.have_total && ro.have_last);
  UL_CHECK_NEAR(ro.t, res.metrics.t1, 1e-9, 0);
  UL_CHECK_NEAR(ro.t_from, res.metrics.t0, 1e-9, 0);
  /* the same window and samples: equal to round-off (the trajectory's samples are the
     states ul_run measured; times k/30 s against 0.5 s and 2 s exactly) */
  UL_CHECK_NEAR(ro.total.speed, res.metrics.speed, 0, 1e-9);
  UL_CHECK_NEAR(ro.total.distance, res.metrics.distance, 0, 1e-9);
  UL_CHECK_NEAR(ro.total.power, res.metrics.power, 0, 1e-9);
  UL_CHECK_NEAR(ro.total.cot, res.metrics.cot, 0, 1e-9);
  UL_CHECK_NEAR(ro.total.dissipated, res.metrics.dissipated, 0, 1e-9);
  UL_CHECK_NEAR(ro.cycle, p.t_end * p.omega / (2.0 * UL_PI), 1e-9, 0);
  /* the last cycle, from the definitions: displacement of the centre of mass along
     the heading / time, dissipated energy / time, dissipated / (mass x distance) */
  double period = 2.0 * UL_PI / p.omega;
  const ulSample* e = &tr.samples[tr.count - 1];
  const ulSample* a = &tr.samples[ulr_sample_index(&tr, e->t - period)];
  UL_CHECK_NEAR(e->t - a->t, period, 0.5 / FPS, 0);
  double dist = (e->com[0] - a->com[0]) * cos(p.phase) + (e->com[1] - a->com[1]) * sin(p.phase);
  double ed = (e->diss_friction + e->diss_damping) - (a->diss_friction + a->diss_damping);
  UL_CHECK_NEAR(ro.last.speed, dist / (e->t - a->t), 0, 1e-12);
  UL_CHECK_NEAR(ro.last.power, ed / (e->t - a->t), 0, 1e-12);
  UL_CHECK_NEAR(ro.last.cot, ed / (p.mass * dist), 0, 1e-12);
  /* before the window starts there is nothing "so far"; the last cycle is partial */
  UL_CHECK(ulr_readout_compute(&p, &tr, from, 0.3, &ro, err, sizeof err) == UL_OK);
  UL_CHECK(!ro.have_total && isnan(ro.total.speed));
  UL_CHECK(ro.have_last && ro.last.t0 == tr.samples[0].t);
  UL_CHECK(ulr_readout_compute(&p, &tr, from, 0.0, &ro, err, sizeof err) == UL_OK);
  UL_CHECK(!ro.have_last && !ro.have_total);
  /* the periodic protocol counts from the first sample */
  ulParams pp = p;
  pp.protocol = UL_PROTOCOL_PERIODIC;
  UL_CHECK(ulr_readout_from(&pp, &tr) == tr.samples[0].t);
  UL_CHECK(ulr_readout_compute(NULL, &tr, 0, 1, &ro, err, sizeof err) == UL_ERR_ARG);

  /* discrepancy: a copy shifted across the heading (same speed, a known gap) and
     with 1 % more dissipation (power and COT +1 %) */
  ulTrajectory t2;
  ul_trajectory_init(&t2, p.nlink);
  const double shift = 0.05 * p.length;
  for (size_t i = 0; i < tr.count; ++i) {
    ulSample s = tr.samples[i];
    s.u[1] += shift;
    s.com[1] += shift;
    s.diss_friction *= 1.01;
    s.diss_damping *= 1.01;
    UL_CHECK(ul_trajectory_push(&t2, &s) == UL_OK);
  }
  ulrReadout r1, r2;
  UL_CHECK(ulr_readout_compute(&p, &tr, from, 2.0, &r1, err, sizeof err) == UL_OK);
  UL_CHECK(ulr_readout_compute(&p, &t2, from, 2.0, &r2, err, sizeof err) == UL_OK);
  ulrDiscrepancy d;
  ulr_discrepancy_compute(&r1, &r2, p.length, &d);
  UL_CHECK(d.have);
  UL_CHECK_NEAR(d.speed, 0.0, 1e-12, 0);
  UL_CHECK_NEAR(d.power, 0.01, 1e-12, 0);
  UL_CHECK_NEAR(d.cot, 0.01, 1e-12, 0);
  UL_CHECK_NEAR(d.com_gap, 0.05, 1e-12, 0);
  ul_trajectory_destroy(&t2);
  ul_trajectory_destroy(&tr);
}

/* ---- strobe ------------------------------------------------------------------------------------- */

/* One colour per posture: with flat colours, each posture's colour covers a good
 * patch of pixels and no other colour does (edge blends are thin lines). */
static void test_strobe_postures(void) {
  ulrStyle st = bare_style();
  ulrBody b = {&g_params, &g_traj, NULL};
  for (int nposes = 3; nposes <= 6; nposes += 3) {
    ulrView v;
    ulr_view_fit(W, H, &b, 1, 1.0, 2.0, 0.05, &v);
    char err[256] = "";
    ulrImage im;
    UL_CHECK(ulr_image_init(&im, W, H) == UL_OK);
    UL_CHECK(ulr_draw_strobe(g_ctx, &v, &st, &b, 1, 1.0, 2.0, nposes, err, sizeof err) == UL_OK);
    UL_CHECK(ulr_context_read(g_ctx, &im, err, sizeof err) == UL_OK);
    /* histogram of exact colours (15 bits is enough to tell them apart) */
    static long hist[1 << 15];
    memset(hist, 0, sizeof hist);
    for (size_t k = 0; k < (size_t)W * H * 3; k += 3) {
      const uint8_t* p = im.data + k;
      hist[((p[0] >> 3) << 10) | ((p[1] >> 3) << 5) | (p[2] >> 3)]++;
    }
    int big = 0;
    for (int c = 0; c < (1 << 15); ++c) big += hist[c] >= 150;
    UL_CHECK(big == nposes + 1); /* the postures and the ground */
    for (int i = 0; i < nposes; ++i) {
      float rgb[3];
      ulr_strobe_color(i, nposes, rgb);
      long count = 0;
      for (int row = 0; row < H; ++row)
        for (int col = 0; col < W; ++col) count += px_is_rgb(&im, col, row, rgb, 1);
      UL_CHECK(count >= 150);
    }
    /* the latest posture lies on top: its link midpoints have its colour */
    float last[3];
    ulr_strobe_color(nposes - 1, nposes, last);
    const ulSample* s = &g_traj.samples[ulr_sample_index(&g_traj, 2.0)];
    double pts[UL_MAX_LINKS + 1][2];
    ul_body_points(&g_params, s->u, s->theta, pts);
    for (int i = 0; i < g_params.nlink; ++i) {
      double col, row;
      ulr_view_project(&v, 0.5 * (pts[i][0] + pts[i + 1][0]), 0.5 * (pts[i][1] + pts[i + 1][1]),
                       &col, &row);
      UL_CHECK(px_is_rgb(&im, (int)floor(col), (int)floor(row), last, 1));
    }
    ulr_image_destroy(&im);
  }
}

/* ---- files -------------------------------------------------------------------------------------- */

static void test_png_roundtrip(void) {
  ulrImage im, back;
  UL_CHECK(ulr_image_init(&im, 37, 23) == UL_OK); /* odd sizes */
  for (int row = 0; row < 23; ++row)
    for (int col = 0; col < 37; ++col) {
      uint8_t* p = ulr_image_at(&im, col, row);
      p[0] = (uint8_t)(col * 7), p[1] = (uint8_t)(row * 11), p[2] = (uint8_t)((col ^ row) * 5);
    }
  char path[512], err[512] = "", names[1024];
  snprintf(path, sizeof path, "%s/a.png", g_tmp);
  for (int level = 0; level <= 9; level += 3) {
    UL_CHECK(ulr_png_save(path, &im, level, err, sizeof err) == UL_OK);
    UL_CHECK(ulr_png_load(path, &back, err, sizeof err) == UL_OK);
    UL_CHECK(back.width == 37 && back.height == 23);
    UL_CHECK(back.data && memcmp(back.data, im.data, 37 * 23 * 3) == 0); /* lossless */
    ulr_image_destroy(&back);
    UL_CHECK(list_dir(g_tmp, names, sizeof names) == 1 && strcmp(names, "a.png") == 0);
  }
  /* a rendered frame survives the trip too */
  ulrImage fr;
  UL_CHECK(ulr_image_init(&fr, W, H) == UL_OK);
  ulrStyle st = ulr_style_default();
  ulrBody b = {&g_params, &g_traj, NULL};
  ulrView v;
  ulr_view_follow(W, H, &b, 1.0, &v);
  UL_CHECK(draw(&v, &st, &b, 1, 1.0, &fr) == UL_OK);
  UL_CHECK(ulr_png_save(path, &fr, 3, err, sizeof err) == UL_OK);
  UL_CHECK(ulr_png_load(path, &back, err, sizeof err) == UL_OK);
  UL_CHECK(back.width == W && back.height == H);
  UL_CHECK(back.data && memcmp(back.data, fr.data, (size_t)W * H * 3) == 0);
  ulr_image_destroy(&back);
  ulr_image_destroy(&fr);

  /* failures: no partial or temporary files */
  char bad[512];
  snprintf(bad, sizeof bad, "%s/no/such/dir/b.png", g_tmp);
  UL_CHECK(ulr_png_save(bad, &im, 3, err, sizeof err) == UL_ERR_IO);
  UL_CHECK(strstr(err, "b.png") != NULL);
  UL_CHECK(list_dir(g_tmp, names, sizeof names) == 1);
  FILE* f = fopen(path, "w");
  if (f) {
    fputs("not a png", f);
    fclose(f);
  }
  UL_CHECK(ulr_png_load(path, &back, err, sizeof err) == UL_ERR_PARSE);
  UL_CHECK(back.data == NULL);
  snprintf(bad, sizeof bad, "%s/missing.png", g_tmp);
  UL_CHECK(ulr_png_load(bad, &back, err, sizeof err) == UL_ERR_IO);
  /* a truncated PNG is a parse error, not a crash */
  UL_CHECK(ulr_png_save(path, &im, 3, err, sizeof err) == UL_OK);
  UL_CHECK(truncate(path, 60) == 0);
  UL_CHECK(ulr_png_load(path, &back, err, sizeof err) == UL_ERR_PARSE);
  UL_CHECK(back.data == NULL);
  ulr_image_destroy(&im);
  clear_dir(g_tmp);
}

static void test_png_pool(void) {
  char err[512] = "", path[512], names[4096];
  ulrPngPool* pool = ulr_png_pool_make(2, 3, 3, err, sizeof err);
  UL_CHECK(pool != NULL);
  if (!pool) return;
  const int n = 12;
  for (int i = 0; i < n; ++i) {
    ulrImage im;
    UL_CHECK(ulr_image_init(&im, 40 + i, 30) == UL_OK);
    memset(im.data, i * 20, (size_t)im.width * 30 * 3);
    snprintf(path, sizeof path, "%s/f%02d.png", g_tmp, i);
    UL_CHECK(ulr_png_pool_submit(pool, path, &im, err, sizeof err) == UL_OK);
    UL_CHECK(im.data == NULL); /* the pool took the pixels */
  }
  UL_CHECK(ulr_png_pool_wait(pool, err, sizeof err) == UL_OK);
  UL_CHECK(list_dir(g_tmp, names, sizeof names) == n);
  for (int i = 0; i < n; ++i) {
    ulrImage back;
    snprintf(path, sizeof path, "%s/f%02d.png", g_tmp, i);
    UL_CHECK(ulr_png_load(path, &back, err, sizeof err) == UL_OK);
    UL_CHECK(back.width == 40 + i && back.height == 30);
    UL_CHECK(back.data && back.data[0] == (uint8_t)(i * 20) && back.data[back.width * 90 - 1] == (uint8_t)(i * 20));
    ulr_image_destroy(&back);
  }
  /* a failed write is reported and stops further writes */
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, 20, 20) == UL_OK);
  snprintf(path, sizeof path, "%s/no/dir/x.png", g_tmp);
  UL_CHECK(ulr_png_pool_submit(pool, path, &im, err, sizeof err) == UL_OK);
  UL_CHECK(ulr_png_pool_wait(pool, err, sizeof err) == UL_ERR_IO);
  UL_CHECK(strstr(err, "x.png") != NULL);
  UL_CHECK(ulr_image_init(&im, 20, 20) == UL_OK);
  snprintf(path, sizeof path, "%s/after.png", g_tmp);
  UL_CHECK(ulr_png_pool_submit(pool, path, &im, err, sizeof err) == UL_ERR_IO);
  UL_CHECK(im.data == NULL);
  ulr_png_pool_free(pool);
  UL_CHECK(access(path, F_OK) != 0);
  UL_CHECK(ulr_png_pool_make(0, 1, 3, err, sizeof err) == NULL);
  clear_dir(g_tmp);
}

static void test_video(void) {
  char err[512] = "", path[512], names[1024];
  snprintf(path, sizeof path, "%s/v.mp4", g_tmp);
  if (!ulr_have_video()) {
    UL_CHECK(ulr_video_make(path, 64, 48, 10, 0, err, sizeof err) == NULL);
    UL_CHECK(strstr(err, "FFmpeg") != NULL);
    return;
  }
  /* odd sizes are refused, with the reason */
  UL_CHECK(ulr_video_make(path, 65, 48, 10, 0, err, sizeof err) == NULL);
  UL_CHECK(strstr(err, "even") != NULL);
  UL_CHECK(ulr_video_make(path, 64, 48, 0, 0, err, sizeof err) == NULL);
  UL_CHECK(list_dir(g_tmp, names, sizeof names) == 0);
  /* an abandoned video leaves nothing behind */
  ulrImage im;
  UL_CHECK(ulr_image_init(&im, 64, 48) == UL_OK);
  ulrVideo* v = ulr_video_make(path, 64, 48, 10, 0, err, sizeof err);
  UL_CHECK(v != NULL);
  if (!v) return;
  UL_CHECK(ulr_video_write(v, &im, err, sizeof err) == UL_OK);
  ulr_video_free(v);
  UL_CHECK(list_dir(g_tmp, names, sizeof names) == 0);
  /* a finished one has the frames, size and rate asked for */
  v = ulr_video_make(path, 64, 48, 10, 0, err, sizeof err);
  UL_CHECK(v != NULL);
  if (!v) return;
  ulrImage wrong;
  UL_CHECK(ulr_image_init(&wrong, 62, 48) == UL_OK);
  UL_CHECK(ulr_video_write(v, &wrong, err, sizeof err) == UL_ERR_ARG);
  ulr_image_destroy(&wrong);
  for (int i = 0; i < 12; ++i) {
    memset(im.data, 10 * i, 64 * 48 * 3);
    UL_CHECK(ulr_video_write(v, &im, err, sizeof err) == UL_OK);
  }
  UL_CHECK(ulr_video_frames(v) == 12);
  UL_CHECK(list_dir(g_tmp, names, sizeof names) == 1 && strstr(names, "v.mp4.tmp.") == names);
  UL_CHECK(ulr_video_finish(v, err, sizeof err) == UL_OK);
  ulr_video_free(v);
  UL_CHECK(list_dir(g_tmp, names, sizeof names) == 1 && strcmp(names, "v.mp4") == 0);
  ulr_image_destroy(&im);
#ifdef UL_TEST_HAVE_FFMPEG
  AVFormatContext* fc = NULL;
  UL_CHECK(avformat_open_input(&fc, path, NULL, NULL) == 0);
  if (fc) {
    UL_CHECK(avformat_find_stream_info(fc, NULL) >= 0);
    UL_CHECK(fc->nb_streams == 1);
    AVStream* s = fc->streams[0];
    UL_CHECK(s->codecpar->codec_id == AV_CODEC_ID_H264);
    UL_CHECK(s->codecpar->width == 64 && s->codecpar->height == 48);
    UL_CHECK(s->codecpar->format == AV_PIX_FMT_YUV420P);
    UL_CHECK(s->nb_frames == 12);
    UL_CHECK(s->r_frame_rate.num == 10 * s->r_frame_rate.den);
    UL_CHECK_NEAR((double)s->duration * av_q2d(s->time_base), 1.2, 0.11, 0);
    if (s->r_frame_rate.num != 10 * s->r_frame_rate.den) {
      fprintf(stderr, "    frame rate %d/%d\n", s->r_frame_rate.num, s->r_frame_rate.den);
    }
    avformat_close_input(&fc);
  }
  /* the colours survive the trip: a solid Okabe-Ito orange decodes to its BT.709
     (limited range) Y, Cb, Cr within 2 */
  {
    const int R = 230, G = 159, B = 0;
    double yy = 16.0 + 219.0 * (0.2126 * R + 0.7152 * G + 0.0722 * B) / 255.0;
    double cb = 128.0 + 224.0 * (B - (0.2126 * R + 0.7152 * G + 0.0722 * B)) / (1.8556 * 255.0);
    double cr = 128.0 + 224.0 * (R - (0.2126 * R + 0.7152 * G + 0.0722 * B)) / (1.5748 * 255.0);
    ulrImage o;
    UL_CHECK(ulr_image_init(&o, 64, 48) == UL_OK);
    for (size_t k = 0; k < 64 * 48; ++k) {
      o.data[3 * k] = R, o.data[3 * k + 1] = G, o.data[3 * k + 2] = B;
    }
    v = ulr_video_make(path, 64, 48, 10, 0, err, sizeof err);
    UL_CHECK(v != NULL);
    for (int i = 0; v && i < 3; ++i) UL_CHECK(ulr_video_write(v, &o, err, sizeof err) == UL_OK);
    UL_CHECK(v && ulr_video_finish(v, err, sizeof err) == UL_OK);
    ulr_video_free(v);
    ulr_image_destroy(&o);
    AVFormatContext* ic = NULL;
    AVCodecContext* dc = NULL;
    AVPacket* pkt = av_packet_alloc();
    AVFrame* fr = av_frame_alloc();
    int got = 0;
    if (avformat_open_input(&ic, path, NULL, NULL) == 0 && avformat_find_stream_info(ic, NULL) >= 0) {
      const AVCodec* dec = avcodec_find_decoder(ic->streams[0]->codecpar->codec_id);
      dc = dec ? avcodec_alloc_context3(dec) : NULL;
      if (dc && avcodec_parameters_to_context(dc, ic->streams[0]->codecpar) >= 0 &&
          avcodec_open2(dc, dec, NULL) == 0) {
        while (!got && av_read_frame(ic, pkt) >= 0) {
          if (avcodec_send_packet(dc, pkt) >= 0 && avcodec_receive_frame(dc, fr) == 0) got = 1;
          av_packet_unref(pkt);
        }
        if (!got && avcodec_send_packet(dc, NULL) >= 0 && avcodec_receive_frame(dc, fr) == 0) got = 1;
      }
    }
    UL_CHECK(got);
    if (got) {
      UL_CHECK_NEAR(fr->data[0][20 * fr->linesize[0] + 30], yy, 2.0, 0);
      UL_CHECK_NEAR(fr->data[1][10 * fr->linesize[1] + 15], cb, 2.0, 0);
      UL_CHECK_NEAR(fr->data[2][10 * fr->linesize[2] + 15], cr, 2.0, 0);
    }
    av_frame_free(&fr);
    av_packet_free(&pkt);
    avcodec_free_context(&dc);
    avformat_close_input(&ic);
  }
#endif
  clear_dir(g_tmp);
}

int main(int argc, char** argv) {
  if (!ulr_have_gl() || !ulr_have_png() || !ulr_have_freetype()) {
    printf("skipped: ul_render built without %s\n",
           !ulr_have_gl() ? "OSMesa" : (!ulr_have_png() ? "libpng" : "FreeType"));
    return UL_TEST_SKIP;
  }
  ul_test_init(argc, argv);
  make_fixtures();
  UL_RUN(test_view_maths);
  UL_RUN(test_labels);
  UL_RUN(test_readout_format);
  UL_RUN(test_readout_matches_run);
  UL_RUN(test_font_glyphs);
  UL_RUN(test_frame_coverage);
  UL_RUN(test_skin_outline);
  UL_RUN(test_text_drawn);
  UL_RUN(test_multisample_context);
  UL_RUN(test_frame_default_style);
  UL_RUN(test_consecutive_frames_differ);
  UL_RUN(test_ghost_overlay);
  UL_RUN(test_scale_bar);
  UL_RUN(test_bad_arguments);
  UL_RUN(test_strobe_postures);
  UL_RUN(test_png_roundtrip);
  UL_RUN(test_png_pool);
  UL_RUN(test_video);
  clear_dir(g_tmp);
  rmdir(g_tmp);
  ulr_context_free(g_ctx);
  ul_trajectory_destroy(&g_traj);
  return ul_test_finish();
}
