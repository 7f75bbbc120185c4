/* undulab render: camera maths and other pieces that need no back end -- the
 * world-to-image transform shared by the renderer and the tests, the fixed
 * (fit the window) and following (track the centre of mass) cameras, sample
 * look-up by time, image storage, the default style and the strobe colours. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

/* ---- images ------------------------------------------------------------------- */

ulStatus ulr_image_init(ulrImage* im, int width, int height) {
  im->width = 0;
  im->height = 0;
  im->data = NULL;
  if (width < 1 || height < 1 || width > ULR_MAX_SIZE || height > ULR_MAX_SIZE) {
    return UL_ERR_RANGE;
  }
  im->data = calloc((size_t)width * (size_t)height, 3u);
  if (!im->data) {
    return UL_ERR_NOMEM;
  }
  im->width = width;
  im->height = height;
  return UL_OK;
}

void ulr_image_destroy(ulrImage* im) {
  if (!im) {
    return;
  }
  free(im->data);
  im->data = NULL;
  im->width = 0;
  im->height = 0;
}

ulStatus ulr_size_check(int width, int height, char* err, size_t err_sz) {
  if (width < ULR_MIN_SIZE || height < ULR_MIN_SIZE || width > ULR_MAX_SIZE ||
      height > ULR_MAX_SIZE) {
    ulr_set_err(err, err_sz, "image size %dx%d out of range: each side must be %d..%d pixels",
                width, height, ULR_MIN_SIZE, ULR_MAX_SIZE);
    return UL_ERR_RANGE;
  }
  return UL_OK;
}

void ulr_set_err(char* err, size_t err_sz, const char* fmt, ...) {
  if (!err || err_sz == 0) {
    return;
  }
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, err_sz, fmt, ap);
  va_end(ap);
}

/* ---- style -------------------------------------------------------------------- */

/* Okabe & Ito (2008), "Color universal design": colours that stay apart for
 * protan, deutan and tritan readers. */
static void set_rgb(float dst[3], int hex) {
  dst[0] = ((hex >> 16) & 0xFF) / 255.0f;
  dst[1] = ((hex >> 8) & 0xFF) / 255.0f;
  dst[2] = (hex & 0xFF) / 255.0f;
}

ulrStyle ulr_style_default(void) {
  ulrStyle s;
  memset(&s, 0, sizeof s);
  s.shading = 1;
  s.outline = 1;
  s.grid = 1;
  s.scale_bar = 1;
  s.com_trail = 1;
  s.head_trail = 1;
  s.joints = 1;
  s.mark_driven = 1;
  s.time_label = 1;
  s.legend = 1;
  s.hud = 1;
  s.strobe_readout = 0;
  s.trail_time = 0.0;
  s.body_radius = 0.035;
  s.text_scale = 1.0;
  s.background[0] = 0.965f, s.background[1] = 0.957f, s.background[2] = 0.925f;
  set_rgb(s.body, 0xE69F00);   /* Okabe-Ito orange */
  set_rgb(s.ghost, 0x0072B2);  /* Okabe-Ito blue */
  set_rgb(s.driven, 0xD55E00); /* Okabe-Ito vermillion */
  s.ghost_alpha = 0.45f;
  s.ink[0] = 0.11f, s.ink[1] = 0.11f, s.ink[2] = 0.13f;
  s.caption = NULL;
  s.font = NULL;
  return s;
}

/* Three stops of falling lightness (CIE L* about 90, 70, 45): pale cream, Okabe-Ito
 * orange, dark vermillion. A lightness ramp reads the same in every kind of colour
 * vision and in grey. */
void ulr_strobe_color(int i, int n, float rgb[3]) {
  static const float stops[3][3] = {
      {0.98f, 0.88f, 0.66f}, {0.902f, 0.624f, 0.0f}, {0.66f, 0.27f, 0.0f}};
  double f = (n > 1) ? (double)i / (double)(n - 1) : 1.0;
  if (f < 0.0) {
    f = 0.0;
  }
  if (f > 1.0) {
    f = 1.0;
  }
  int k = (f < 0.5) ? 0 : 1;
  double w = (f < 0.5) ? f * 2.0 : (f - 0.5) * 2.0;
  for (int c = 0; c < 3; ++c) {
    rgb[c] = (float)((1.0 - w) * stops[k][c] + w * stops[k + 1][c]);
  }
}

/* ---- samples ------------------------------------------------------------------ */

size_t ulr_sample_index(const ulTrajectory* tr, double t) {
  if (!tr || tr->count == 0) {
    return 0;
  }
  size_t lo = 0, hi = tr->count - 1;
  if (t <= tr->samples[0].t) {
    return 0;
  }
  if (t >= tr->samples[hi].t) {
    return hi;
  }
  /* invariant: samples[lo].t <= t < samples[hi].t */
  while (hi - lo > 1) {
    size_t mid = lo + (hi - lo) / 2;
    if (tr->samples[mid].t <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return (t - tr->samples[lo].t <= tr->samples[hi].t - t) ? lo : hi;
}

double ulr_strobe_time(const ulTrajectory* tr, double t0, double t1, int i, int nposes) {
  double f = (nposes > 1) ? (double)i / (double)(nposes - 1) : 0.0;
  double t = t0 + f * (t1 - t0);
  if (!tr || tr->count == 0) {
    return t;
  }
  return tr->samples[ulr_sample_index(tr, t)].t;
}

/* ---- camera ------------------------------------------------------------------- */

void ulr_view_project(const ulrView* v, double x, double y, double* col, double* row) {
  *col = (x - v->cx) * v->scale + 0.5 * v->width;
  *row = 0.5 * v->height - (y - v->cy) * v->scale;
}

void ulr_view_fit(int width, int height, const ulrBody* bodies, int nbodies, double t0,
                  double t1, double margin, ulrView* out) {
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  double len = 0.0;
  if (margin < 0.0) {
    margin = 0.0;
  }
  if (margin > 0.45) {
    margin = 0.45;
  }
  for (int b = 0; b < nbodies; ++b) {
    const ulParams* p = bodies[b].params;
    const ulTrajectory* tr = bodies[b].traj;
    if (!p || !tr || tr->count == 0) {
      continue;
    }
    if (p->length > len) {
      len = p->length;
    }
    double pad = 0.05 * p->length; /* a little more than the default body half-width */
    size_t i0 = ulr_sample_index(tr, t0), i1 = ulr_sample_index(tr, t1);
    for (size_t i = i0; i <= i1; ++i) {
      double pts[UL_MAX_LINKS + 1][2];
      ul_body_points(p, tr->samples[i].u, tr->samples[i].theta, pts);
      for (int k = 0; k <= p->nlink; ++k) {
        xmin = fmin(xmin, pts[k][0] - pad);
        xmax = fmax(xmax, pts[k][0] + pad);
        ymin = fmin(ymin, pts[k][1] - pad);
        ymax = fmax(ymax, pts[k][1] + pad);
      }
    }
  }
  out->width = width;
  out->height = height;
  if (!(len > 0.0) || !isfinite(xmin) || !isfinite(ymin)) {
    out->cx = 0.0;
    out->cy = 0.0;
    out->scale = 1.0;
    return;
  }
  /* never zoom in beyond one body length across the smaller side */
  double bw = fmax(xmax - xmin, 1e-12), bh = fmax(ymax - ymin, 1e-12);
  double avail_w = width * (1.0 - 2.0 * margin), avail_h = height * (1.0 - 2.0 * margin);
  double s = fmin(avail_w / bw, avail_h / bh);
  double s_max = fmin(width, height) / len;
  out->scale = fmin(s, s_max);
  out->cx = 0.5 * (xmin + xmax);
  out->cy = 0.5 * (ymin + ymax);
}

void ulr_view_follow(int width, int height, const ulrBody* body, double t, ulrView* out) {
  const ulParams* p = body->params;
  const ulTrajectory* tr = body->traj;
  out->width = width;
  out->height = height;
  out->scale = fmin(width / (2.2 * p->length), height / (1.3 * p->length));
  out->cx = 0.0;
  out->cy = 0.0;
  if (!tr || tr->count == 0) {
    return;
  }
  double period = (p->omega > 0.0) ? 2.0 * UL_PI / p->omega : 0.0;
  size_t i0 = ulr_sample_index(tr, t - 0.5 * period);
  size_t i1 = ulr_sample_index(tr, t + 0.5 * period);
  double sx = 0.0, sy = 0.0;
  for (size_t i = i0; i <= i1; ++i) {
    sx += tr->samples[i].com[0];
    sy += tr->samples[i].com[1];
  }
  double n = (double)(i1 - i0 + 1);
  out->cx = sx / n;
  out->cy = sy / n;
}

/* ---- scale bar and grid helpers ------------------------------------------------ */

double ulr_nice_floor(double x) {
  double e = pow(10.0, floor(log10(x)));
  double m = x / e; /* 1 <= m < 10 (up to rounding) */
  if (m >= 5.0) {
    return 5.0 * e;
  }
  if (m >= 2.0) {
    return 2.0 * e;
  }
  if (m >= 1.0) {
    return e;
  }
  return 0.5 * e; /* rounding put m just below 1 */
}

void ulr_length_label(double metres, char* buf, size_t n) {
  if (metres >= 1.0 - 1e-9) {
    snprintf(buf, n, "%g m", metres);
  } else if (metres >= 0.01 - 1e-12) {
    snprintf(buf, n, "%g cm", metres * 100.0);
  } else {
    snprintf(buf, n, "%g mm", metres * 1000.0);
  }
}
