/* undulab render: PNG files through libpng. Writing goes to a temporary file
 * in the same directory that is renamed over the target only when complete, so
 * a target never holds half an image; libpng's errors and warnings are caught
 * (its default handlers would print) and come back as messages. */
#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "outfile.h"
#include "render_internal.h"

#ifdef UL_RENDER_HAVE_PNG
#include <png.h>

int ulr_have_png(void) { return 1; }

/* Error context handed to libpng: its message, and for reading the buffers to
 * free if libpng jumps out. */
typedef struct PngCtx {
  char msg[200];
  png_bytep* rows;
} PngCtx;

static void on_png_error(png_structp png, png_const_charp msg) {
  PngCtx* ctx = (PngCtx*)png_get_error_ptr(png);
  snprintf(ctx->msg, sizeof ctx->msg, "%s", msg ? msg : "libpng error");
  png_longjmp(png, 1);
}

static void on_png_warning(png_structp png, png_const_charp msg) {
  (void)png, (void)msg; /* the library never prints; warnings are not errors */
}

/* Encodes im to f. 0 on success, else -1 with ctx->msg set. */
static int write_stream(FILE* f, const ulrImage* im, int level, const ulrText* text, int ntext,
                        PngCtx* ctx) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, ctx, on_png_error,
                                            on_png_warning);
  if (!png) {
    snprintf(ctx->msg, sizeof ctx->msg, "png_create_write_struct failed");
    return -1;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, NULL);
    snprintf(ctx->msg, sizeof ctx->msg, "png_create_info_struct failed");
    return -1;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return -1;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, (png_uint_32)im->width, (png_uint_32)im->height, 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  /* At the fast levels one fixed filter: "up" suits these flat pictures (at
   * 1280x720 level 3: about 9 ms and 118 kB, against 30 ms for libpng's adaptive
   * choice, which is kept for the slower, smaller levels). */
  png_set_compression_level(png, level);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, level <= 3 ? PNG_FILTER_UP : PNG_ALL_FILTERS);
  /* provenance (tEXt): libpng copies the texts */
  for (int i = 0; text && i < ntext; ++i) {
    png_text t;
    memset(&t, 0, sizeof t);
    t.compression = PNG_TEXT_COMPRESSION_NONE;
    t.key = (png_charp)text[i].key;
    t.text = (png_charp)(text[i].value ? text[i].value : "");
    t.text_length = strlen(t.text);
    png_set_text(png, info, &t, 1);
  }
  png_write_info(png, info);
  for (int row = 0; row < im->height; ++row) {
    png_write_row(png, im->data + (size_t)row * (size_t)im->width * 3u);
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return 0;
}

ulStatus ulr_png_save(const char* path, const ulrImage* im, int level, char* err, size_t err_sz) {
  return ulr_png_save_text(path, im, level, NULL, 0, err, err_sz);
}

int ulr_png_get_text(const char* path, const char* key, char* out, size_t out_sz) {
  if (!path || !key || !out || out_sz == 0) return -1;
  out[0] = '\0';
  FILE* f = fopen(path, "rb");
  if (!f) return -1;
  PngCtx ctx;
  memset(&ctx, 0, sizeof ctx);
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error, on_png_warning);
  png_infop info = png ? png_create_info_struct(png) : NULL;
  int found = -1;
  if (!png || !info) goto done;
  if (setjmp(png_jmpbuf(png))) {
    found = -1;
    goto done;
  }
  png_init_io(png, f);
  png_read_info(png, info); /* the chunks before the image data: where ours are */
  png_textp t = NULL;
  int n = png_get_text(png, info, &t, NULL);
  found = 0;
  for (int i = 0; i < n; ++i) {
    if (strcmp(t[i].key, key) == 0) {
      snprintf(out, out_sz, "%s", t[i].text ? t[i].text : "");
      found = 1;
      break;
    }
  }
done:
  if (png) png_destroy_read_struct(&png, info ? &info : NULL, NULL);
  fclose(f);
  return found;
}

ulStatus ulr_png_save_text(const char* path, const ulrImage* im, int level, const ulrText* text,
                           int ntext, char* err, size_t err_sz) {
  for (int i = 0; text && i < ntext; ++i) {
    size_t kl = text[i].key ? strlen(text[i].key) : 0;
    if (kl < 1 || kl > 79) {
      ulr_set_err(err, err_sz, "PNG text key '%s': 1 to 79 characters", text[i].key ? text[i].key : "");
      return UL_ERR_ARG;
    }
  }
  if (!path || !path[0] || !im || !im->data || im->width < 1 || im->height < 1) {
    ulr_set_err(err, err_sz, "ulr_png_save: no path or an empty image");
    return UL_ERR_ARG;
  }
  if (level < 0) {
    level = 0;
  }
  if (level > 9) {
    level = 9;
  }
  /* a temporary file next to path, renamed when complete (outfile.h) */
  ulOutFile* o = malloc(sizeof *o);
  if (!o) {
    ulr_set_err(err, err_sz, "out of memory");
    return UL_ERR_NOMEM;
  }
  if (ul_outfile_open(o, path, "wb", err, err_sz) != 0) {
    free(o);
    return UL_ERR_IO;
  }
  PngCtx ctx;
  memset(&ctx, 0, sizeof ctx);
  ulStatus st = UL_OK;
  errno = 0;
  if (write_stream(o->f, im, level, text, ntext, &ctx) != 0) {
    const int e = errno;
    ulr_set_err(err, err_sz, "%s: write failed: %s%s%s%s", path, ctx.msg, e ? " (" : "",
                e ? strerror(e) : "", e ? ")" : "");
    ul_outfile_abort(o);
    st = UL_ERR_IO;
  } else if (ul_outfile_commit(o, err, err_sz) != 0) {
    st = UL_ERR_IO;
  }
  free(o);
  return st;
}

/* Decodes f into im as RGB8. 0 on success, else -1 with ctx->msg set. */
static int read_stream(FILE* f, ulrImage* im, PngCtx* ctx) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, ctx, on_png_error,
                                           on_png_warning);
  if (!png) {
    snprintf(ctx->msg, sizeof ctx->msg, "png_create_read_struct failed");
    return -1;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, NULL, NULL);
    snprintf(ctx->msg, sizeof ctx->msg, "png_create_info_struct failed");
    return -1;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, NULL);
    free(ctx->rows);
    ctx->rows = NULL;
    ulr_image_destroy(im);
    return -1;
  }
  png_init_io(png, f);
  png_set_user_limits(png, ULR_MAX_SIZE, ULR_MAX_SIZE);
  png_read_info(png, info);
  /* whatever was stored, hand back 8-bit RGB */
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_strip_alpha(png);
  png_set_gray_to_rgb(png);
  (void)png_set_interlace_handling(png);
  png_read_update_info(png, info);
  png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (png_get_rowbytes(png, info) != (size_t)w * 3u) {
    png_error(png, "unexpected row layout after conversion to RGB8");
  }
  if (ulr_image_init(im, (int)w, (int)h) != UL_OK) {
    png_error(png, "out of memory for the image");
  }
  ctx->rows = malloc(sizeof(png_bytep) * h);
  if (!ctx->rows) {
    png_error(png, "out of memory for row pointers");
  }
  for (png_uint_32 r = 0; r < h; ++r) {
    ctx->rows[r] = im->data + (size_t)r * (size_t)w * 3u;
  }
  png_read_image(png, ctx->rows);
  png_read_end(png, NULL);
  png_destroy_read_struct(&png, &info, NULL);
  free(ctx->rows);
  ctx->rows = NULL;
  return 0;
}

ulStatus ulr_png_load(const char* path, ulrImage* im, char* err, size_t err_sz) {
  if (!im) {
    ulr_set_err(err, err_sz, "ulr_png_load: NULL image");
    return UL_ERR_ARG;
  }
  im->width = im->height = 0;
  im->data = NULL;
  if (!path) {
    ulr_set_err(err, err_sz, "ulr_png_load: NULL path");
    return UL_ERR_ARG;
  }
  FILE* f = fopen(path, "rb");
  if (!f) {
    ulr_set_err(err, err_sz, "%s: cannot open: %s", path, strerror(errno));
    return UL_ERR_IO;
  }
  unsigned char sig[8];
  if (fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
    fclose(f);
    ulr_set_err(err, err_sz, "%s: not a PNG file", path);
    return UL_ERR_PARSE;
  }
  rewind(f);
  PngCtx ctx;
  memset(&ctx, 0, sizeof ctx);
  int rc = read_stream(f, im, &ctx);
  fclose(f);
  if (rc != 0) {
    ulr_set_err(err, err_sz, "%s: %s", path, ctx.msg);
    return UL_ERR_PARSE;
  }
  return UL_OK;
}

#else /* !UL_RENDER_HAVE_PNG */

int ulr_have_png(void) { return 0; }

ulStatus ulr_png_save_text(const char* path, const ulrImage* im, int level, const ulrText* text,
                           int n, char* err, size_t err_sz) {
  (void)text, (void)n;
  return ulr_png_save(path, im, level, err, err_sz);
}

int ulr_png_get_text(const char* path, const char* key, char* out, size_t out_sz) {
  (void)path, (void)key, (void)out, (void)out_sz;
  return -1;
}

ulStatus ulr_png_save(const char* path, const ulrImage* im, int level, char* err, size_t err_sz) {
  (void)path, (void)im, (void)level;
  ulr_set_err(err, err_sz, "built without libpng: PNG output is not available");
  return UL_ERR_BACKEND;
}

ulStatus ulr_png_load(const char* path, ulrImage* im, char* err, size_t err_sz) {
  (void)path;
  if (im) {
    im->width = im->height = 0;
    im->data = NULL;
  }
  ulr_set_err(err, err_sz, "built without libpng: PNG input is not available");
  return UL_ERR_BACKEND;
}

#endif
