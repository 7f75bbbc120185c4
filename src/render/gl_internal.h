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
  /* triangle batch (draw.c): everything is drawn as coloured triangles,
     collected on the CPU and sent in a few glDrawArrays calls */
  struct ulrVertex* verts;
  size_t nverts, capverts;
  int oom;                /* a batch allocation failed during this picture */
};

/* One vertex of the triangle batch: pixel position and RGBA colour. */
typedef struct ulrVertex {
  GLfloat x, y;
  GLfloat r, g, b, a;
} ulrVertex;

/* Makes c current on this thread (if it is not) and binds its drawing target,
 * with the viewport and a pixel-space projection (0..width, 0..height, y up).
 * UL_ERR_BACKEND if OSMesa refuses. */
ulStatus ulr_gl_begin(ulrContext* c, char* err, size_t err_sz);

/* Resolves the multisampled target into OSMesa's buffer and waits for the
 * drawing to finish. UL_ERR_BACKEND on any OpenGL error since ulr_gl_begin. */
ulStatus ulr_gl_end(ulrContext* c, char* err, size_t err_sz);

#endif /* UL_RENDER_HAVE_OSMESA */

#endif
