/* undulab render: the OSMesa off-screen context. OSMesa renders with Mesa's
 * software rasteriser (llvmpipe) into a buffer we own, with no display or GPU.
 * Anti-aliasing goes through a multisampled framebuffer object that is resolved
 * into OSMesa's buffer at the end of each picture. Without OSMesa at build time
 * every call here fails with UL_ERR_BACKEND, so the rest of undulab still builds. */
#include <stdlib.h>
#include <string.h>

#include "gl_internal.h"
#include "render_internal.h"

#ifdef UL_RENDER_HAVE_OSMESA

int ulr_have_gl(void) { return 1; }

static const char* gl_error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_STACK_OVERFLOW: return "GL_STACK_OVERFLOW";
    case GL_STACK_UNDERFLOW: return "GL_STACK_UNDERFLOW";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    default: return "unknown OpenGL error";
  }
}

static int make_current(ulrContext* c) {
  if (OSMesaGetCurrentContext() == c->osm) {
    return 1;
  }
  return OSMesaMakeCurrent(c->osm, c->buf, GL_UNSIGNED_BYTE, c->width, c->height) == GL_TRUE;
}

/* Multisampled colour + stencil target; on any failure falls back to drawing
 * directly into OSMesa's buffer (samples = 1). */
static void make_msaa_target(ulrContext* c, int samples) {
  GLint max_samples = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  if (samples > max_samples) {
    samples = max_samples;
  }
  if (samples <= 1) {
    c->samples = 1;
    return;
  }
  glGenFramebuffers(1, &c->fbo);
  glGenRenderbuffers(1, &c->rb_color);
  glGenRenderbuffers(1, &c->rb_stencil);
  glBindRenderbuffer(GL_RENDERBUFFER, c->rb_color);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, c->width, c->height);
  glBindRenderbuffer(GL_RENDERBUFFER, c->rb_stencil);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH24_STENCIL8, c->width,
                                   c->height);
  glBindFramebuffer(GL_FRAMEBUFFER, c->fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, c->rb_color);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                            c->rb_stencil);
  GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE || glGetError() != GL_NO_ERROR) {
    glDeleteFramebuffers(1, &c->fbo);
    glDeleteRenderbuffers(1, &c->rb_color);
    glDeleteRenderbuffers(1, &c->rb_stencil);
    c->fbo = c->rb_color = c->rb_stencil = 0;
    while (glGetError() != GL_NO_ERROR) {
    }
    c->samples = 1;
    return;
  }
  c->samples = samples;
}

ulrContext* ulr_context_make(int width, int height, int samples, char* err, size_t err_sz) {
  if (ulr_size_check(width, height, err, err_sz) != UL_OK) {
    return NULL;
  }
  ulrContext* c = calloc(1, sizeof *c);
  if (!c) {
    ulr_set_err(err, err_sz, "out of memory");
    return NULL;
  }
  c->width = width;
  c->height = height;
  c->buf = malloc((size_t)width * (size_t)height * 4u);
  if (!c->buf) {
    ulr_set_err(err, err_sz, "out of memory for a %dx%d colour buffer", width, height);
    goto fail;
  }
  /* RGBA, no depth (pictures are painted back to front), 8 stencil bits (used to
   * draw translucent bodies without darker overlaps), no accumulation buffer. */
  c->osm = OSMesaCreateContextExt(OSMESA_RGBA, 0, 8, 0, NULL);
  if (!c->osm) {
    ulr_set_err(err, err_sz, "OSMesaCreateContextExt failed (no software OpenGL available)");
    goto fail;
  }
  if (!make_current(c)) {
    ulr_set_err(err, err_sz, "OSMesaMakeCurrent failed for a %dx%d buffer", width, height);
    goto fail;
  }
  {
    GLint max_dims[2] = {0, 0};
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_dims);
    if (max_dims[0] < width || max_dims[1] < height) {
      ulr_set_err(err, err_sz, "image size %dx%d exceeds the driver's limit %dx%d", width, height,
                  (int)max_dims[0], (int)max_dims[1]);
      goto fail;
    }
  }
  make_msaa_target(c, samples);
  return c;
fail:
  ulr_context_free(c);
  return NULL;
}

void ulr_context_free(ulrContext* c) {
  if (!c) {
    return;
  }
  if (c->osm) {
    int current = make_current(c);
    if (c->fbo && current) {
      glDeleteFramebuffers(1, &c->fbo);
      glDeleteRenderbuffers(1, &c->rb_color);
      glDeleteRenderbuffers(1, &c->rb_stencil);
    }
    if (!current) {
      c->atlas_tex = 0; /* cannot delete it; it goes with the context */
    }
    ulr_text_release(c);
    if (OSMesaGetCurrentContext() == c->osm) {
      OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
    }
    OSMesaDestroyContext(c->osm);
  } else {
    ulr_text_release(c);
  }
  free(c->verts);
  free(c->buf);
  free(c);
}

int ulr_context_width(const ulrContext* c) { return c->width; }
int ulr_context_height(const ulrContext* c) { return c->height; }

ulStatus ulr_context_read(const ulrContext* c, ulrImage* im, char* err, size_t err_sz) {
  if (!c || !im || !im->data || im->width != c->width || im->height != c->height) {
    ulr_set_err(err, err_sz, "ulr_context_read: image must be %dx%d", c ? c->width : 0,
                c ? c->height : 0);
    return UL_ERR_ARG;
  }
  /* OSMesa's rows run bottom-up; images run top-down. Each pixel is copied as one
     4-byte word whose fourth byte the next pixel overwrites (three times faster than
     byte by byte); the last pixel of a row is copied byte by byte. */
  const int w = c->width;
  for (int row = 0; row < c->height; ++row) {
    const unsigned char* src = c->buf + (size_t)(c->height - 1 - row) * (size_t)w * 4u;
    uint8_t* dst = im->data + (size_t)row * (size_t)w * 3u;
    for (int col = 0; col + 1 < w; ++col) {
      memcpy(dst + 3 * col, src + 4 * col, 4);
    }
    memcpy(dst + 3 * (w - 1), src + 4 * (w - 1), 3);
  }
  return UL_OK;
}

ulStatus ulr_gl_begin(ulrContext* c, char* err, size_t err_sz) {
  if (!make_current(c)) {
    ulr_set_err(err, err_sz, "OSMesaMakeCurrent failed");
    return UL_ERR_BACKEND;
  }
  while (glGetError() != GL_NO_ERROR) {
  }
  glBindFramebuffer(GL_FRAMEBUFFER, c->fbo);
  glViewport(0, 0, c->width, c->height);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0.0, (double)c->width, 0.0, (double)c->height, -1.0, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_STENCIL_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  if (c->samples > 1) {
    glEnable(GL_MULTISAMPLE);
  } else {
    glDisable(GL_MULTISAMPLE);
  }
  return UL_OK;
}

ulStatus ulr_gl_end(ulrContext* c, char* err, size_t err_sz) {
  if (c->fbo) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, c->fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, c->width, c->height, 0, 0, c->width, c->height,
                      GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  glFinish();
  GLenum e = glGetError();
  if (e != GL_NO_ERROR) {
    ulr_set_err(err, err_sz, "OpenGL error while drawing: %s (0x%04x)", gl_error_name(e),
                (unsigned)e);
    while (glGetError() != GL_NO_ERROR) {
    }
    return UL_ERR_BACKEND;
  }
  return UL_OK;
}

#else /* !UL_RENDER_HAVE_OSMESA */

int ulr_have_gl(void) { return 0; }

ulrContext* ulr_context_make(int width, int height, int samples, char* err, size_t err_sz) {
  (void)width, (void)height, (void)samples;
  ulr_set_err(err, err_sz, "built without OSMesa: rendering is not available");
  return NULL;
}

void ulr_context_free(ulrContext* c) { (void)c; }
int ulr_context_width(const ulrContext* c) { (void)c; return 0; }
int ulr_context_height(const ulrContext* c) { (void)c; return 0; }

ulStatus ulr_context_read(const ulrContext* c, ulrImage* im, char* err, size_t err_sz) {
  (void)c, (void)im;
  ulr_set_err(err, err_sz, "built without OSMesa: rendering is not available");
  return UL_ERR_BACKEND;
}

#endif
