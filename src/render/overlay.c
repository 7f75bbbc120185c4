/* undulab render: the overlays of frames and strobes -- caption, scale bar,
 * legend, heads-up readout, strobe colour key -- and the text they are set in.
 *
 * Text: glyphs come from the context's ulrFont (FreeType, font.c), rasterised
 * once into its atlas; the atlas lives in one OpenGL texture (alpha only) that is
 * updated when new glyphs appear, and each string is a run of textured quads at
 * whole-pixel positions (nearest-texel sampling, so the font's anti-aliased
 * coverage reaches the picture unchanged), collected in a batch and drawn after
 * everything else with one glDrawArrays.
 *
 * Layout: every size is a multiple of the text size u (pixels), which grows with
 * the image (about a 30th of the smaller of height and 9/16 width, at least 9 px),
 * so the overlays keep their proportions from 640x360 to 1920x1080 and beyond.
 * Panels are translucent white with rounded corners: caption top left, legend top
 * right, scale bar bottom left, readout (frames) or colour key (strobes) bottom
 * right. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl_internal.h"
#include "render_internal.h"

#ifdef UL_RENDER_HAVE_OSMESA

typedef ulrRgba Rgba;

static Rgba rgb3(const float c[3], float a) {
  Rgba o = {c[0], c[1], c[2], a};
  return o;
}

/* ---- the font and its texture ----------------------------------------------------------- */

ulStatus ulr_text_prepare(ulrContext* c, const char* font_path, char* err, size_t err_sz) {
  const char* key = font_path ? font_path : "";
  if (c->font && strcmp(key, c->font_key) == 0) {
    return UL_OK;
  }
  if (!ulr_have_freetype()) {
    ulr_set_err(err, err_sz, "built without FreeType: pictures with text are not available "
                             "(install libfreetype-dev and rebuild)");
    return UL_ERR_BACKEND;
  }
  if (strlen(key) >= sizeof c->font_key) {
    ulr_set_err(err, err_sz, "font path too long: %s", key);
    return UL_ERR_ARG;
  }
  ulrFont* f = ulr_font_make(key[0] ? key : NULL, err, err_sz);
  if (!f) {
    return UL_ERR_IO;
  }
  ulr_font_free(c->font);
  c->font = f;
  snprintf(c->font_key, sizeof c->font_key, "%s", key);
  c->atlas_tex_h = 0; /* the texture must be made again for the new atlas */
  c->ntverts = 0;
  return UL_OK;
}

void ulr_text_release(ulrContext* c) {
  if (c->atlas_tex) {
    glDeleteTextures(1, &c->atlas_tex);
    c->atlas_tex = 0;
  }
  ulr_font_free(c->font);
  c->font = NULL;
  free(c->tverts);
  c->tverts = NULL;
  c->ntverts = c->captverts = 0;
}

/* Sends what changed in the atlas: the whole texture when it is new or the atlas
 * grew, else the changed rows. */
static void upload_atlas(ulrContext* c) {
  int w = 0, h = 0, y0 = 0, y1 = 0, gen = 0;
  const uint8_t* px = ulr_font_atlas(c->font, &w, &h);
  int dirty = ulr_font_atlas_dirty(c->font, &y0, &y1, &gen);
  if (!c->atlas_tex) {
    glGenTextures(1, &c->atlas_tex);
  }
  glBindTexture(GL_TEXTURE_2D, c->atlas_tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (c->atlas_tex_h != h || c->atlas_gen != gen) {
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_ALPHA8, w, h, 0, GL_ALPHA, GL_UNSIGNED_BYTE, px);
    c->atlas_tex_h = h;
    c->atlas_gen = gen;
  } else if (dirty) {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, y0, w, y1 - y0, GL_ALPHA, GL_UNSIGNED_BYTE,
                    px + (size_t)y0 * (size_t)w);
  }
  ulr_font_atlas_clean(c->font);
}

void ulr_text_flush(ulrContext* c) {
  if (c->ntverts == 0 || !c->font) {
    c->ntverts = 0;
    return;
  }
  upload_atlas(c);
  int w = 0, h = 0;
  (void)ulr_font_atlas(c->font, &w, &h);
  glEnable(GL_TEXTURE_2D);
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
  /* texel coordinates in the batch; the texture matrix normalises them */
  glMatrixMode(GL_TEXTURE);
  glLoadIdentity();
  glScaled(1.0 / w, 1.0 / h, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_TEXTURE_COORD_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(2, GL_FLOAT, (GLsizei)sizeof(ulrTexVertex), &c->tverts[0].x);
  glTexCoordPointer(2, GL_FLOAT, (GLsizei)sizeof(ulrTexVertex), &c->tverts[0].u);
  glColorPointer(4, GL_FLOAT, (GLsizei)sizeof(ulrTexVertex), &c->tverts[0].r);
  glDrawArrays(GL_TRIANGLES, 0, (GLsizei)c->ntverts);
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_TEXTURE_COORD_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
  glMatrixMode(GL_TEXTURE);
  glLoadIdentity();
  glMatrixMode(GL_MODELVIEW);
  glDisable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, 0);
  c->ntverts = 0;
}

static void tvtx(ulrContext* c, double x, double y, double u, double v, Rgba k) {
  if (c->ntverts == c->captverts) {
    size_t cap = c->captverts ? 2 * c->captverts : 1536;
    ulrTexVertex* nv = realloc(c->tverts, cap * sizeof *nv);
    if (!nv) {
      c->oom = 1;
      return;
    }
    c->tverts = nv;
    c->captverts = cap;
  }
  ulrTexVertex* t = &c->tverts[c->ntverts++];
  t->x = (GLfloat)x, t->y = (GLfloat)y;
  t->u = (GLfloat)u, t->v = (GLfloat)v;
  t->r = k.r, t->g = k.g, t->b = k.b, t->a = k.a;
}

/* Sets s with its pen starting at column x and its baseline on row `baseline`
 * (both from the top-left of the image). Returns the advance width, pixels. */
static double text_at(ulrContext* c, int face, int px, double x, double baseline, const char* s,
                      Rgba k) {
  if (!c->font || !s) {
    return 0.0;
  }
  long pen = 0;
  const ulrGlyph* prev = NULL;
  ulrGlyph pg;
  double x0 = floor(x + 0.5), base = floor(baseline + 0.5);
  uint32_t cp;
  while ((cp = ulr_utf8_next(&s)) != 0) {
    const ulrGlyph* g = ulr_font_glyph(c->font, face, px, cp);
    if (!g) {
      c->text_failed = 1;
      break;
    }
    pen += ulr_font_kern(c->font, face, px, prev, g);
    if (g->w > 0 && g->h > 0) {
      double gx = x0 + floor(pen / 64.0 + 0.5) + g->left;
      double top = c->height - (base - g->top); /* OpenGL rows run bottom-up */
      double bot = top - g->h;
      double u0 = g->x, u1 = g->x + g->w, v0 = g->y, v1 = g->y + g->h;
      tvtx(c, gx, top, u0, v0, k);
      tvtx(c, gx + g->w, top, u1, v0, k);
      tvtx(c, gx + g->w, bot, u1, v1, k);
      tvtx(c, gx, top, u0, v0, k);
      tvtx(c, gx + g->w, bot, u1, v1, k);
      tvtx(c, gx, bot, u0, v1, k);
      if (c->oom) {
        c->ntverts -= c->ntverts % 3;
      }
    }
    pen += g->advance;
    pg = *g; /* the next glyph look-up may move the cache */
    prev = &pg;
  }
  return pen / 64.0;
}

static double text_w(ulrContext* c, int face, int px, const char* s) {
  return c->font ? ulr_font_text_width(c->font, face, px, s) : 0.0;
}

/* s shortened to fit max_w pixels, ending in an ellipsis if cut. */
static void fit_text(ulrContext* c, int face, int px, const char* s, double max_w, char* out,
                     size_t n) {
  snprintf(out, n, "%s", s);
  if (text_w(c, face, px, out) <= max_w) {
    return;
  }
  static const char kEllipsis[] = "\xE2\x80\xA6"; /* U+2026 */
  size_t len = strlen(out);
  while (len > 0) {
    /* drop one code point (and trailing spaces) */
    do {
      len--;
    } while (len > 0 && ((unsigned char)out[len] & 0xC0) == 0x80);
    while (len > 0 && out[len - 1] == ' ') {
      len--;
    }
    if (len + sizeof kEllipsis > n) {
      continue;
    }
    memcpy(out + len, kEllipsis, sizeof kEllipsis);
    if (text_w(c, face, px, out) <= max_w) {
      return;
    }
  }
  out[0] = '\0';
}

/* ---- layout ------------------------------------------------------------------------------------ */

typedef struct Lay {
  ulrContext* c;
  const ulrStyle* st;
  int px, px_small;   /* text sizes, pixels (em) */
  double u;           /* the layout unit: the text size */
  double margin, pad; /* from the image edge to a panel, inside a panel */
  double lh, lh_small;/* line heights */
  int asc, asc_small; /* ascenders (baseline below a line's top) */
  Rgba ink, muted, panel;
} Lay;

static Lay layout(ulrContext* c, const ulrStyle* st) {
  Lay L;
  L.c = c;
  L.st = st;
  double side = fmin((double)c->height, 0.5625 * c->width);
  double scale = st->text_scale > 0.0 ? st->text_scale : 1.0;
  int px = (int)lround(scale * side / 30.0);
  L.px = px < 9 ? 9 : (px > 400 ? 400 : px);
  L.px_small = (int)lround(0.84 * L.px);
  if (L.px_small < 8) {
    L.px_small = 8;
  }
  L.u = L.px;
  L.margin = round(0.6 * L.u);
  L.pad = round(0.5 * L.u);
  L.lh = round(1.3 * L.px);
  L.lh_small = round(1.3 * L.px_small);
  L.asc = (int)lround(0.98 * L.px);
  L.asc_small = (int)lround(0.98 * L.px_small);
  L.ink = rgb3(st->ink, 1.0f);
  L.muted = rgb3(st->ink, 0.66f);
  Rgba p = {1.0f, 1.0f, 1.0f, 0.84f};
  L.panel = p;
  return L;
}

/* A panel at (x, top) in top-down pixel coordinates, w x h pixels. */
static void panel(const Lay* L, double x, double top, double w, double h) {
  ulrContext* c = L->c;
  double x0 = floor(x), x1 = floor(x + w), y1 = c->height - floor(top), y0 = y1 - ceil(h);
  ulr_batch_round_rect(c, x0, y0, x1, y1, 0.35 * L->u, L->panel);
}

/* ---- caption block (top left) ------------------------------------------------------------------ */

/* Up to four lines in one panel at the top left, the first in bold if `bold_first`;
 * lines too long for the space (the image minus `reserve` pixels on the right) end in
 * an ellipsis. Returns the panel's height. */
static double caption_block(const Lay* L, const char* const* lines, int nlines, int bold_first,
                            double reserve) {
  ulrContext* c = L->c;
  double max_w = c->width - reserve - 2.0 * L->margin - 2.0 * L->pad;
  char fit[4][512];
  int face[4], px[4], shown = 0;
  double w = 0.0;
  for (int i = 0; i < nlines && shown < 4; ++i) {
    if (!lines[i] || !lines[i][0] || max_w < 2.0 * L->u) {
      continue;
    }
    face[shown] = (bold_first && i == 0) ? ULR_FACE_BOLD : ULR_FACE_REGULAR;
    px[shown] = (bold_first && i == 0) ? L->px : L->px_small;
    fit_text(c, face[shown], px[shown], lines[i], max_w, fit[shown], sizeof fit[shown]);
    if (!fit[shown][0]) {
      continue;
    }
    w = fmax(w, text_w(c, face[shown], px[shown], fit[shown]));
    shown++;
  }
  if (!shown) {
    return 0.0;
  }
  double h = 2.0 * L->pad;
  for (int i = 0; i < shown; ++i) {
    h += (px[i] == L->px) ? L->lh : L->lh_small;
  }
  h -= 0.25 * L->px; /* the last line needs no leading below it */
  panel(L, L->margin, L->margin, w + 2.0 * L->pad, h);
  double top = L->margin + L->pad;
  for (int i = 0; i < shown; ++i) {
    int big = px[i] == L->px;
    text_at(c, face[i], px[i], L->margin + L->pad, top + (big ? L->asc : L->asc_small), fit[i],
            L->ink);
    top += big ? L->lh : L->lh_small;
  }
  return h;
}

/* ---- scale bar (bottom left) ------------------------------------------------------------------- */

/* Draws the scale bar; returns the right edge of its panel (pixels from the left). */
static double scale_bar(const Lay* L, const ulrView* v, double grid) {
  ulrContext* c = L->c;
  double bar_m = ulr_nice_floor(0.2 * v->width / v->scale);
  double bar_px = floor(bar_m * v->scale + 0.5);
  char label[32], gl[32], glabel[48];
  ulr_length_label(bar_m, label, sizeof label);
  ulr_length_label(grid, gl, sizeof gl);
  snprintf(glabel, sizeof glabel, "grid %s", gl);
  double th = fmax(1.0, round(L->u / 9.0)); /* bar half-thickness */
  double tick = 3.0 * th;
  double text1 = text_w(c, ULR_FACE_BOLD, L->px, label);
  double text2 = text_w(c, ULR_FACE_REGULAR, L->px_small, glabel);
  double pw = fmax(bar_px, fmax(text1, text2)) + 2.0 * L->pad;
  double ph = 2.0 * L->pad + L->lh + 2.0 * tick + L->lh_small - 0.2 * L->px;
  double x = L->margin, top = c->height - L->margin - ph;
  panel(L, x, top, pw, ph);
  double x0 = floor(x + L->pad), row = top + L->pad;
  text_at(c, ULR_FACE_BOLD, L->px, x0, row + L->asc, label, L->ink);
  row += L->lh;
  double yc = floor(c->height - (row + tick)); /* bar centre, OpenGL rows */
  ulr_batch_rect(c, x0, yc - th, x0 + bar_px, yc + th, L->ink);
  ulr_batch_rect(c, x0, yc - tick, x0 + 2.0 * th, yc + tick, L->ink);
  ulr_batch_rect(c, x0 + bar_px - 2.0 * th, yc - tick, x0 + bar_px, yc + tick, L->ink);
  row += 2.0 * tick;
  text_at(c, ULR_FACE_REGULAR, L->px_small, x0, row + L->asc_small, glabel, L->muted);
  return x + pw;
}

/* ---- legend (top right) ---------------------------------------------------------------------- */

typedef enum Sym { SYM_BODY, SYM_GHOST, SYM_DRIVEN, SYM_LINE, SYM_THIN_LINE } Sym;

typedef struct Entry {
  Sym sym;
  Rgba k;
  char text[96];
} Entry;

/* A legend symbol in a box of w x h pixels whose left centre is at (x, y) (OpenGL). */
static void symbol(const Lay* L, const Entry* e, double x, double y, double w) {
  ulrContext* c = L->c;
  double r = 0.3 * L->u;
  switch (e->sym) {
    case SYM_BODY:
    case SYM_GHOST: {
      const double p[2][2] = {{x + r, y}, {x + w - r, y}};
      if (e->sym == SYM_GHOST) { /* translucent band with the centre line */
        ulr_batch_polyline(c, p, 2, 2.0 * r, e->k);
        Rgba line = {e->k.r * 0.8f, e->k.g * 0.8f, e->k.b * 0.8f, 1.0f};
        ulr_batch_polyline(c, p, 2, fmax(1.0, 0.4 * r), line);
      } else {
        Rgba rim = {e->k.r * 0.42f, e->k.g * 0.42f, e->k.b * 0.42f, 1.0f};
        ulr_batch_polyline(c, p, 2, 2.0 * r + 2.0, rim);
        ulr_batch_disc(c, x + r, y, r + 1.0, rim);
        ulr_batch_disc(c, x + w - r, y, r + 1.0, rim);
        ulr_batch_polyline(c, p, 2, 2.0 * r, e->k);
        ulr_batch_disc(c, x + r, y, r, e->k);
        ulr_batch_disc(c, x + w - r, y, r, e->k);
      }
      break;
    }
    case SYM_DRIVEN: {
      Rgba white = {1.0f, 1.0f, 1.0f, 1.0f}, rim = {0.3f, 0.3f, 0.3f, 1.0f};
      double xc = x + 0.5 * w;
      ulr_batch_disc(c, xc, y, 1.3 * r + 1.0, rim); /* so the white halo shows on white */
      ulr_batch_disc(c, xc, y, 1.3 * r, white);
      ulr_batch_disc(c, xc, y, r, e->k);
      break;
    }
    case SYM_LINE:
    case SYM_THIN_LINE: {
      const double p[2][2] = {{x, y}, {x + w, y}};
      double lw = fmax(1.5, c->height / 400.0);
      ulr_batch_polyline(c, p, 2, e->sym == SYM_LINE ? lw : fmax(1.0, 0.6 * lw), e->k);
      break;
    }
  }
}

/* Draws the legend; returns its width (0 if empty) and its bottom edge in *bottom. */
static double legend(const Lay* L, const Entry* e, int n, double* bottom) {
  ulrContext* c = L->c;
  if (n == 0) {
    return 0.0;
  }
  double sw = 1.9 * L->u, gap = 0.45 * L->u, w = 0.0;
  for (int i = 0; i < n; ++i) {
    w = fmax(w, text_w(c, ULR_FACE_REGULAR, L->px_small, e[i].text));
  }
  double pw = sw + gap + w + 2.0 * L->pad;
  double ph = 2.0 * L->pad + n * L->lh_small - 0.2 * L->px_small;
  double x = c->width - L->margin - pw, top = L->margin;
  if (x < L->margin) {
    return 0.0; /* no room */
  }
  *bottom = top + ph;
  panel(L, x, top, pw, ph);
  for (int i = 0; i < n; ++i) {
    double row = top + L->pad + i * L->lh_small;
    double base = row + L->asc_small;
    double mid = c->height - (base - 0.33 * L->px_small); /* x-height centre, OpenGL rows */
    symbol(L, &e[i], x + L->pad, mid, sw);
    text_at(c, ULR_FACE_REGULAR, L->px_small, x + L->pad + sw + gap, base, e[i].text, L->ink);
  }
  return pw;
}

static const char* body_label(const ulrBody* b, int i) {
  if (b[i].label && b[i].label[0]) {
    return b[i].label;
  }
  return i == 0 ? "body" : "second body";
}

/* The legend's entries: bodies (when two), driven end, trails (if drawn). */
static int legend_entries(const ulrStyle* st, const ulrBody* bodies, int nbodies, Rgba first,
                          int head_trail, Entry* e) {
  int n = 0;
  if (nbodies == 2) {
    e[n].sym = SYM_BODY;
    e[n].k = first;
    snprintf(e[n].text, sizeof e[n].text, "%s", body_label(bodies, 0));
    n++;
    e[n].sym = SYM_GHOST;
    e[n].k = rgb3(st->ghost, st->ghost_alpha);
    snprintf(e[n].text, sizeof e[n].text, "%s", body_label(bodies, 1));
    n++;
  }
  if (st->mark_driven) {
    e[n].sym = SYM_DRIVEN;
    e[n].k = rgb3(st->driven, 1.0f);
    snprintf(e[n].text, sizeof e[n].text, "driven end (link %d)", bodies[0].params->nlink);
    n++;
  }
  Rgba com, head;
  ulr_trail_colors(st, 0, &com, &head);
  if (st->com_trail) {
    e[n].sym = SYM_LINE;
    e[n].k = com;
    snprintf(e[n].text, sizeof e[n].text, "centre of mass");
    n++;
  }
  if (st->head_trail && head_trail) {
    e[n].sym = SYM_THIN_LINE;
    e[n].k = head;
    snprintf(e[n].text, sizeof e[n].text, "driven-end path");
    n++;
  }
  return n;
}

/* ---- readout (bottom right of frames) ---------------------------------------------------------- */

#define HUD_COLS 4

/* The readout table: a header line (time, cycle), column heads, speed / power / COT
 * over the last cycle and so far, and with two bodies the second's discrepancy
 * (so-far values) and the gap between the centres of mass. Left out if it does not
 * fit right of min_x and below min_top (the other panels). */
static ulStatus readout_panel(const Lay* L, const ulrBody* bodies, int nbodies, double t,
                              double min_x, double min_top, char* err, size_t err_sz) {
  ulrContext* c = L->c;
  ulrReadout ro[2];
  for (int b = 0; b < nbodies; ++b) {
    const ulrBody* bd = &bodies[b];
    ulStatus s = ulr_readout_compute(bd->params, bd->traj, ulr_readout_from(bd->params, bd->traj),
                                     t, &ro[b], err, err_sz);
    if (s != UL_OK) {
      return s;
    }
  }
  ulrDiscrepancy d;
  if (nbodies == 2) {
    ulr_discrepancy_compute(&ro[0], &ro[1], bodies[0].params->length, &d);
  }
  int ncol = nbodies == 2 ? 4 : 3;
  char cell[4][HUD_COLS][64]; /* rows: head, speed, power, COT */
  memset(cell, 0, sizeof cell);
  snprintf(cell[0][1], sizeof cell[0][1], "last cycle");
  snprintf(cell[0][2], sizeof cell[0][2], "so far");
  if (nbodies == 2) {
    snprintf(cell[0][3], sizeof cell[0][3], "%s \xE2\x88\x92 %s", body_label(bodies, 1),
             body_label(bodies, 0));
  }
  snprintf(cell[1][0], sizeof cell[1][0], "speed");
  snprintf(cell[2][0], sizeof cell[2][0], "power");
  snprintf(cell[3][0], sizeof cell[3][0], "COT, J/(kg\xC2\xB7m)");
  const ulrReadout* r0 = &ro[0];
  ulr_format_si(r0->have_last ? r0->last.speed : NAN, "m/s", cell[1][1], sizeof cell[1][1]);
  ulr_format_si(r0->have_total ? r0->total.speed : NAN, "m/s", cell[1][2], sizeof cell[1][2]);
  ulr_format_si(r0->have_last ? r0->last.power : NAN, "W", cell[2][1], sizeof cell[2][1]);
  ulr_format_si(r0->have_total ? r0->total.power : NAN, "W", cell[2][2], sizeof cell[2][2]);
  ulr_format_number(r0->have_last ? r0->last.cot : NAN, cell[3][1], sizeof cell[3][1]);
  ulr_format_number(r0->have_total ? r0->total.cot : NAN, cell[3][2], sizeof cell[3][2]);
  if (nbodies == 2) {
    ulr_format_percent(d.speed, cell[1][3], sizeof cell[1][3]);
    ulr_format_percent(d.power, cell[2][3], sizeof cell[2][3]);
    ulr_format_percent(d.cot, cell[3][3], sizeof cell[3][3]);
  }
  char head_l[64], head_r[64], foot[128] = "";
  snprintf(head_l, sizeof head_l, "t = %.2f s", r0->t);
  snprintf(head_r, sizeof head_r, "cycle %.1f", r0->cycle);
  if (nbodies == 2) {
    char pc[32];
    ulr_format_percent(d.com_gap, pc, sizeof pc);
    snprintf(foot, sizeof foot, "centres of mass %s of L apart", pc[0] == '+' ? pc + 1 : pc);
  }

  /* column widths: the widest cell or a template, so the panel does not jitter */
  double colw[HUD_COLS] = {0, 0, 0, 0};
  double tmpl = text_w(c, ULR_FACE_REGULAR, L->px_small, "\xE2\x88\x92" "88.8 mm/s");
  for (int j = 0; j < ncol; ++j) {
    for (int i = 0; i < 4; ++i) {
      colw[j] = fmax(colw[j], text_w(c, ULR_FACE_REGULAR, L->px_small, cell[i][j]));
    }
    if (j > 0) {
      colw[j] = fmax(colw[j], tmpl);
    }
  }
  double gap = 0.9 * L->u, tw = 0.0;
  for (int j = 0; j < ncol; ++j) {
    tw += colw[j] + (j ? gap : 0.0);
  }
  double hw = text_w(c, ULR_FACE_BOLD, L->px, head_l) + gap +
              text_w(c, ULR_FACE_REGULAR, L->px_small, head_r);
  double fw = text_w(c, ULR_FACE_REGULAR, L->px_small, foot);
  tw = fmax(tw, fmax(hw, fw));
  double pw = tw + 2.0 * L->pad;
  int nrows = 4 + (foot[0] ? 1 : 0);
  double ph = 2.0 * L->pad + L->lh + (nrows - 0) * L->lh_small - 0.2 * L->px_small;
  double x = c->width - L->margin - pw, top = c->height - L->margin - ph;
  if (x < min_x + L->margin || top < min_top + L->margin) {
    return UL_OK; /* the image is too small for it */
  }
  panel(L, x, top, pw, ph);
  double x0 = x + L->pad, row = top + L->pad;
  text_at(c, ULR_FACE_BOLD, L->px, x0, row + L->asc, head_l, L->ink);
  double wr = text_w(c, ULR_FACE_REGULAR, L->px_small, head_r);
  text_at(c, ULR_FACE_REGULAR, L->px_small, x0 + tw - wr, row + L->asc, head_r, L->muted);
  row += L->lh;
  for (int i = 0; i < 4; ++i) {
    double cx = x0;
    for (int j = 0; j < ncol; ++j) {
      const char* s = cell[i][j];
      Rgba k = (i == 0 || j == 0) ? L->muted : L->ink;
      double w = text_w(c, ULR_FACE_REGULAR, L->px_small, s);
      double at = (j == 0) ? cx : cx + colw[j] - w; /* labels left, numbers right */
      text_at(c, ULR_FACE_REGULAR, L->px_small, at, row + L->asc_small, s, k);
      cx += colw[j] + gap;
    }
    row += L->lh_small;
  }
  if (foot[0]) {
    text_at(c, ULR_FACE_REGULAR, L->px_small, x0, row + L->asc_small, foot, L->muted);
  }
  return UL_OK;
}

/* ---- strobe colour key (bottom right) ---------------------------------------------------------- */

static void strobe_key(const Lay* L, int nposes, double t0, double t1) {
  ulrContext* c = L->c;
  char a[32], b[32];
  snprintf(a, sizeof a, "%.2f s", t0);
  snprintf(b, sizeof b, "%.2f s", t1);
  double wa = text_w(c, ULR_FACE_REGULAR, L->px_small, a);
  double wb = text_w(c, ULR_FACE_REGULAR, L->px_small, b);
  double kw = fmax(0.18 * c->width, wa + wb + 2.0 * L->u);
  double chip_h = round(0.6 * L->u);
  double ph = 2.0 * L->pad + chip_h + 0.3 * L->u + L->lh_small - 0.2 * L->px_small;
  double x = c->width - L->margin - kw - 2.0 * L->pad, top = c->height - L->margin - ph;
  panel(L, x, top, kw + 2.0 * L->pad, ph);
  double y1 = floor(c->height - top - L->pad), y0 = y1 - chip_h;
  for (int i = 0; i < nposes; ++i) {
    float rgb[3];
    ulr_strobe_color(i, nposes, rgb);
    double x0 = floor(x + L->pad + kw * i / nposes), x1 = floor(x + L->pad + kw * (i + 1) / nposes);
    ulr_batch_rect(c, x0, y0, x1, y1, rgb3(rgb, 1.0f));
  }
  double base = top + L->pad + chip_h + 0.3 * L->u + L->asc_small;
  text_at(c, ULR_FACE_REGULAR, L->px_small, x + L->pad, base, a, L->ink);
  text_at(c, ULR_FACE_REGULAR, L->px_small, x + L->pad + kw - wb, base, b, L->ink);
}

/* ---- frames and strobes -------------------------------------------------------------------------- */

ulStatus ulr_overlay_frame(ulrContext* c, const ulrView* v, const ulrStyle* st,
                           const ulrBody* bodies, int nbodies, double t, double grid, char* err,
                           size_t err_sz) {
  Lay L = layout(c, st);
  double bar_right = 0.0, legend_bottom = 0.0;
  if (st->scale_bar) {
    bar_right = scale_bar(&L, v, grid);
  }
  double reserve = 0.0;
  if (st->legend) {
    Entry e[6];
    int n = legend_entries(st, bodies, nbodies, rgb3(st->body, 1.0f), 1, e);
    double w = legend(&L, e, n, &legend_bottom);
    reserve = w > 0.0 ? w + L.margin : 0.0;
  }
  char tl[48] = "";
  if (st->time_label && !st->hud) {
    snprintf(tl, sizeof tl, "t = %.2f s", t);
  }
  const char* lines[2] = {st->caption, tl};
  caption_block(&L, lines, 2, st->caption && st->caption[0], reserve);
  if (st->hud) {
    return readout_panel(&L, bodies, nbodies, t, bar_right, legend_bottom, err, err_sz);
  }
  return UL_OK;
}

ulStatus ulr_overlay_strobe(ulrContext* c, const ulrView* v, const ulrStyle* st,
                            const ulrBody* bodies, int nbodies, double t0, double t1, int nposes,
                            double grid, char* err, size_t err_sz) {
  Lay L = layout(c, st);
  const ulTrajectory* tr0 = bodies[0].traj;
  double ta = ulr_strobe_time(tr0, t0, t1, 0, nposes);
  double tb = ulr_strobe_time(tr0, t0, t1, nposes - 1, nposes);
  if (st->scale_bar) {
    scale_bar(&L, v, grid);
  }
  double reserve = 0.0;
  if (st->legend) {
    float late[3];
    ulr_strobe_color(nposes - 1, nposes, late);
    Entry e[6];
    int n = legend_entries(st, bodies, nbodies, rgb3(late, 1.0f), 0, e);
    double bottom = 0.0;
    double w = legend(&L, e, n, &bottom);
    reserve = w > 0.0 ? w + L.margin : 0.0;
  }
  char tl[96] = "", rl[256] = "";
  if (st->time_label) {
    snprintf(tl, sizeof tl, "%d postures, t = %.2f\xE2\x80\x93%.2f s", nposes, ta, tb);
    strobe_key(&L, nposes, ta, tb);
  }
  if (st->strobe_readout) {
    ulrReadout ro;
    ulStatus s = ulr_readout_compute(bodies[0].params, tr0, ta, tb, &ro, err, err_sz);
    if (s != UL_OK) {
      return s;
    }
    char sp[48], pw[48], cot[48];
    ulr_format_si(ro.have_total ? ro.total.speed : NAN, "m/s", sp, sizeof sp);
    ulr_format_si(ro.have_total ? ro.total.power : NAN, "W", pw, sizeof pw);
    ulr_format_number(ro.have_total ? ro.total.cot : NAN, cot, sizeof cot);
    snprintf(rl, sizeof rl, "speed %s \xC2\xB7 power %s \xC2\xB7 COT %s J/(kg\xC2\xB7m)", sp, pw,
             cot);
  }
  const char* lines[3] = {st->caption, tl, rl};
  caption_block(&L, lines, 3, st->caption && st->caption[0], reserve);
  return UL_OK;
}

#endif /* UL_RENDER_HAVE_OSMESA */
