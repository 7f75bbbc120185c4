/* undulab render: the OpenGL side shared by context.c and draw.c (only built
 * with OSMesa). */
#ifndef UL_RENDER_GL_INTERNAL_H
#define UL_RENDER_GL_INTERNAL_H

#ifdef UL_RENDER_HAVE_OSMESA

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include "render_internal.h"

struct ulrContext {
  int width, height;      /* pixels */
  int samples;            /* MSAA samples actually used (1 = drawing straight into buf) */
  OSMesaContext osm;      /* the off-screen context */
  unsigned char* buf;     /* width * height RGBA, bottom-up: OSMesa's colour buffer */
  GLuint fbo;             /* multisampled target (0 if samples == 1) */
  GLuint rb_color;        /* its colour renderbuffer */
  GLuint rb_stencil;      /* its depth-stencil renderbuffer */
  /* triangle batch (draw.c): everything but text is drawn as coloured triangles,
     collected on the CPU and sent in a few glDrawArrays calls */
  struct ulrVertex* verts;
  size_t nverts, capverts;
  /* text batch (overlay.c): textured quads over the glyph atlas, sent after the
     triangle batch (text lies on top of everything) */
  struct ulrTexVertex* tverts;
  size_t ntverts, captverts;
  int oom;                /* a batch allocation failed during this picture */
  /* text: the font (loaded on first use, kept for the context's life), the atlas
     texture and what of the atlas it holds */
  ulrFont* font;
  char font_key[512];     /* the style's font path the font was loaded for ("" = default) */
  GLuint atlas_tex;
  int atlas_tex_h;        /* atlas height the texture was made with (0 = none yet) */
  int atlas_gen;          /* atlas generation the texture holds */
  int text_failed;        /* a glyph could not be placed during this picture */
};

/* One vertex of the triangle batch: pixel position and RGBA colour. */
typedef struct ulrVertex {
  GLfloat x, y;
  GLfloat r, g, b, a;
} ulrVertex;

/* One vertex of the text batch: pixel position, atlas texel, RGBA colour. */
typedef struct ulrTexVertex {
  GLfloat x, y;
  GLfloat u, v;
  GLfloat r, g, b, a;
} ulrTexVertex;

/* A colour, RGBA 0..1. */
typedef struct ulrRgba {
  float r, g, b, a;
} ulrRgba;

/* ---- triangle-batch primitives (draw.c), pixel space: origin bottom-left, y up ---- */

/* Axis-aligned rectangle, crisp (no fringe). */
void ulr_batch_rect(ulrContext* c, double x0, double y0, double x1, double y1, ulrRgba k);
/* Disc with an anti-aliased rim. */
void ulr_batch_disc(ulrContext* c, double x, double y, double r, ulrRgba k);
/* Ring between radii r0 < r1, anti-aliased on both edges. */
void ulr_batch_ring(ulrContext* c, double x, double y, double r0, double r1, ulrRgba k);
/* Anti-aliased polyline of the given width through n points. */
void ulr_batch_polyline(ulrContext* c, const double (*p)[2], size_t n, double width, ulrRgba k);
/* Rectangle with rounded corners (radius rad), anti-aliased. */
void ulr_batch_round_rect(ulrContext* c, double x0, double y0, double x1, double y1, double rad,
                          ulrRgba k);
/* Sends the triangle batch, then the text batch. */
void ulr_batch_flush(ulrContext* c);

/* ---- text (overlay.c) ------------------------------------------------------------------ */

/* Loads the style's font into c if it is not loaded yet. UL_OK or the font's error. */
ulStatus ulr_text_prepare(ulrContext* c, const char* font_path, char* err, size_t err_sz);
/* Sends the text batch (uploading what changed in the atlas first). */
void ulr_text_flush(ulrContext* c);
/* Releases the font, the atlas texture and the text batch (context.c, on free). */
void ulr_text_release(ulrContext* c);

/* ---- overlays (overlay.c), drawn after the bodies ---------------------------------------- */

/* Colours of body b's centre-of-mass and driven-end trails (draw.c). */
void ulr_trail_colors(const ulrStyle* st, int body, ulrRgba* com, ulrRgba* head);

/* A frame's overlays at time t (the drawn sample's): scale bar, legend, caption and
 * time, readout. grid: the grid spacing, m. UL_OK or UL_ERR_ARG from the readout. */
ulStatus ulr_overlay_frame(ulrContext* c, const ulrView* v, const ulrStyle* st,
                           const ulrBody* bodies, int nbodies, double t, double grid, char* err,
                           size_t err_sz);

/* A strobe's overlays: scale bar, legend, caption, posture times and colour key,
 * readout line. */
ulStatus ulr_overlay_strobe(ulrContext* c, const ulrView* v, const ulrStyle* st,
                            const ulrBody* bodies, int nbodies, double t0, double t1, int nposes,
                            double grid, char* err, size_t err_sz);

/* Makes c current on this thread (if it is not) and binds its drawing target,
 * with the viewport and a pixel-space projection (0..width, 0..height, y up).
 * UL_ERR_BACKEND if OSMesa refuses. */
ulStatus ulr_gl_begin(ulrContext* c, char* err, size_t err_sz);

/* Resolves the multisampled target into OSMesa's buffer and waits for the
 * drawing to finish. UL_ERR_BACKEND on any OpenGL error since ulr_gl_begin. */
ulStatus ulr_gl_end(ulrContext* c, char* err, size_t err_sz);

#endif /* UL_RENDER_HAVE_OSMESA */

#endif
