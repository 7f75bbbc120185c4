/* undulab render: text set with FreeType. A ulrFont holds two faces of one family
 * (regular and bold; DejaVu Sans from Debian's fonts-dejavu-core unless the style
 * names another file) and a glyph atlas: one 8-bit coverage image into which every
 * glyph is rasterised once, anti-aliased (FreeType's grey-level renderer, light
 * hinting), the first time it is asked for at a given pixel size. The drawing side
 * (overlay.c) uploads the atlas as one texture and draws text as textured quads, so
 * no text is rasterised per frame.
 *
 * Finding the font: the fixed Debian path first (deterministic pictures), then
 * fontconfig's match for "DejaVu Sans" (other layouts), else a clear error naming
 * the package. Nothing here depends on OpenGL, so tests can inspect glyph coverage
 * on the CPU. Without FreeType at build time ulr_font_make fails with
 * UL_ERR_BACKEND. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

/* ---- UTF-8 ------------------------------------------------------------------------ */

uint32_t ulr_utf8_next(const char** s) {
  const unsigned char* p = (const unsigned char*)*s;
  uint32_t c = p[0];
  int n = 0;
  if (c == 0) {
    return 0;
  }
  if (c < 0x80) {
    n = 0;
  } else if ((c & 0xE0) == 0xC0) {
    c &= 0x1F, n = 1;
  } else if ((c & 0xF0) == 0xE0) {
    c &= 0x0F, n = 2;
  } else if ((c & 0xF8) == 0xF0) {
    c &= 0x07, n = 3;
  } else {
    *s += 1;
    return 0xFFFD; /* stray continuation or invalid lead byte */
  }
  for (int i = 1; i <= n; ++i) {
    if ((p[i] & 0xC0) != 0x80) { /* truncated sequence: replace, resume at p[i] */
      *s += i;
      return 0xFFFD;
    }
    c = (c << 6) | (p[i] & 0x3F);
  }
  *s += n + 1;
  return c;
}

#ifdef UL_RENDER_HAVE_FREETYPE

#include <ft2build.h>
#include FT_FREETYPE_H
#ifdef UL_RENDER_HAVE_FONTCONFIG
#include <fontconfig/fontconfig.h>
#endif

int ulr_have_freetype(void) { return 1; }

/* The Debian files of fonts-dejavu-core. */
static const char* const kDebianFont[ULR_FACE_COUNT] = {
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf"};
static const char* const kFcPattern[ULR_FACE_COUNT] = {"DejaVu Sans:style=Book",
                                                       "DejaVu Sans:style=Bold"};

#define ATLAS_W 2048      /* atlas width, texels (fixed: glyph rects stay valid) */
#define ATLAS_H0 256      /* first height; doubles when full */
#define ATLAS_HMAX 16384  /* OpenGL texture size limit of llvmpipe */
#define GLYPH_PAD 1       /* empty texels around each glyph (no bleeding) */

typedef struct Slot {
  uint32_t cp;           /* code point; 0 = empty slot */
  unsigned short px;     /* pixel size */
  unsigned char face;
  ulrGlyph g;
} Slot;

struct ulrFont {
  FT_Library lib;
  FT_Face face[ULR_FACE_COUNT];
  int cur_px[ULR_FACE_COUNT];  /* size last set on each face */
  char path[ULR_FACE_COUNT][512];
  /* glyph cache: open addressing on (face, px, cp) */
  Slot* slots;
  size_t nslots, used;
  /* atlas: top-down rows of ATLAS_W coverage bytes */
  uint8_t* atlas;
  int atlas_h;
  int shelf_x, shelf_y, shelf_h;  /* shelf packer: current row */
  int dirty_y0, dirty_y1;         /* rows changed since ulr_font_atlas_clean */
  int generation;                 /* bumped when the atlas grows */
  int oom;
};

static int file_readable(const char* path) {
  FILE* f = fopen(path, "rb");
  if (!f) {
    return 0;
  }
  fclose(f);
  return 1;
}

ulStatus ulr_font_find(int face, char* path, size_t n, char* err, size_t err_sz) {
  if (face < 0 || face >= ULR_FACE_COUNT || !path || n == 0) {
    ulr_set_err(err, err_sz, "font: bad arguments");
    return UL_ERR_ARG;
  }
  if (file_readable(kDebianFont[face])) {
    snprintf(path, n, "%s", kDebianFont[face]);
    return UL_OK;
  }
#ifdef UL_RENDER_HAVE_FONTCONFIG
  {
    int found = 0;
    FcConfig* cfg = FcInitLoadConfigAndFonts();
    FcPattern* pat = cfg ? FcNameParse((const FcChar8*)kFcPattern[face]) : NULL;
    if (pat) {
      FcConfigSubstitute(cfg, pat, FcMatchPattern);
      FcDefaultSubstitute(pat);
      FcResult res = FcResultNoMatch;
      FcPattern* m = FcFontMatch(cfg, pat, &res);
      FcChar8* file = NULL;
      FcChar8* family = NULL;
      if (m && FcPatternGetString(m, FC_FILE, 0, &file) == FcResultMatch &&
          FcPatternGetString(m, FC_FAMILY, 0, &family) == FcResultMatch &&
          strstr((const char*)family, "DejaVu") && file_readable((const char*)file)) {
        snprintf(path, n, "%s", (const char*)file);
        found = 1;
      }
      if (m) {
        FcPatternDestroy(m);
      }
      FcPatternDestroy(pat);
    }
    if (cfg) {
      FcConfigDestroy(cfg);
    }
    if (found) {
      return UL_OK;
    }
  }
#endif
  ulr_set_err(err, err_sz,
              "no font for the text: %s is missing%s (install Debian's fonts-dejavu-core)",
              kDebianFont[face],
#ifdef UL_RENDER_HAVE_FONTCONFIG
              " and fontconfig knows no 'DejaVu Sans'"
#else
              ""
#endif
  );
  return UL_ERR_IO;
}

static const char* ft_error_string(FT_Error e) {
#if FREETYPE_MAJOR > 2 || (FREETYPE_MAJOR == 2 && FREETYPE_MINOR >= 10)
  const char* s = FT_Error_String(e);
  return s ? s : "FreeType error";
#else
  (void)e;
  return "FreeType error";
#endif
}

ulrFont* ulr_font_make(const char* path, char* err, size_t err_sz) {
  ulrFont* f = calloc(1, sizeof *f);
  if (!f) {
    ulr_set_err(err, err_sz, "font: out of memory");
    return NULL;
  }
  FT_Error e = FT_Init_FreeType(&f->lib);
  if (e) {
    ulr_set_err(err, err_sz, "font: FreeType initialisation failed: %s", ft_error_string(e));
    free(f);
    return NULL;
  }
  for (int k = 0; k < ULR_FACE_COUNT; ++k) {
    if (path && path[0]) {
      snprintf(f->path[k], sizeof f->path[k], "%s", path); /* one file for both faces */
    } else if (ulr_font_find(k, f->path[k], sizeof f->path[k], err, err_sz) != UL_OK) {
      if (k == 0) {
        goto fail;
      }
      snprintf(f->path[k], sizeof f->path[k], "%s", f->path[0]); /* no bold: regular */
    }
    e = FT_New_Face(f->lib, f->path[k], 0, &f->face[k]);
    if (e) {
      ulr_set_err(err, err_sz, "font %s: cannot load: %s", f->path[k], ft_error_string(e));
      goto fail;
    }
    if (!FT_IS_SCALABLE(f->face[k])) {
      ulr_set_err(err, err_sz, "font %s: not a scalable (outline) font", f->path[k]);
      goto fail;
    }
  }
  f->nslots = 1024;
  f->slots = calloc(f->nslots, sizeof *f->slots);
  f->atlas_h = ATLAS_H0;
  f->atlas = calloc((size_t)ATLAS_W * (size_t)f->atlas_h, 1);
  if (!f->slots || !f->atlas) {
    ulr_set_err(err, err_sz, "font: out of memory");
    goto fail;
  }
  f->shelf_x = f->shelf_y = GLYPH_PAD;
  f->dirty_y0 = 0;
  f->dirty_y1 = f->atlas_h;
  return f;
fail:
  ulr_font_free(f);
  return NULL;
}

void ulr_font_free(ulrFont* f) {
  if (!f) {
    return;
  }
  for (int k = 0; k < ULR_FACE_COUNT; ++k) {
    if (f->face[k]) {
      FT_Done_Face(f->face[k]);
    }
  }
  if (f->lib) {
    FT_Done_FreeType(f->lib);
  }
  free(f->slots);
  free(f->atlas);
  free(f);
}

const char* ulr_font_path(const ulrFont* f, int face) {
  return (face >= 0 && face < ULR_FACE_COUNT) ? f->path[face] : "";
}

static int set_size(ulrFont* f, int face, int px) {
  if (f->cur_px[face] == px) {
    return 1;
  }
  if (FT_Set_Pixel_Sizes(f->face[face], 0, (FT_UInt)px) != 0) {
    return 0;
  }
  f->cur_px[face] = px;
  return 1;
}

static size_t slot_hash(int face, int px, uint32_t cp, size_t n) {
  uint64_t h = ((uint64_t)cp * 0x9E3779B97F4A7C15ull) ^ ((uint64_t)px << 40) ^
               ((uint64_t)face << 56);
  h ^= h >> 29;
  return (size_t)(h % n);
}

static Slot* slot_find(ulrFont* f, int face, int px, uint32_t cp) {
  size_t i = slot_hash(face, px, cp, f->nslots);
  while (f->slots[i].cp != 0) {
    Slot* s = &f->slots[i];
    if (s->cp == cp && s->px == px && s->face == face) {
      return s;
    }
    i = (i + 1) % f->nslots;
  }
  return &f->slots[i]; /* the empty slot where it would go */
}

static int slots_grow(ulrFont* f) {
  size_t n = 2 * f->nslots;
  Slot* ns = calloc(n, sizeof *ns);
  if (!ns) {
    return 0;
  }
  Slot* old = f->slots;
  size_t on = f->nslots;
  f->slots = ns;
  f->nslots = n;
  for (size_t i = 0; i < on; ++i) {
    if (old[i].cp != 0) {
      *slot_find(f, old[i].face, old[i].px, old[i].cp) = old[i];
    }
  }
  free(old);
  return 1;
}

/* Room for a w x h glyph: (x, y) of its top-left texel, growing the atlas if
 * needed. 0 if it cannot grow further or memory runs out. */
static int atlas_place(ulrFont* f, int w, int h, int* x, int* y) {
  if (w + 2 * GLYPH_PAD > ATLAS_W) {
    return 0;
  }
  if (f->shelf_x + w + GLYPH_PAD > ATLAS_W) { /* next shelf */
    f->shelf_y += f->shelf_h + GLYPH_PAD;
    f->shelf_x = GLYPH_PAD;
    f->shelf_h = 0;
  }
  while (f->shelf_y + h + GLYPH_PAD > f->atlas_h) {
    int nh = 2 * f->atlas_h;
    if (nh > ATLAS_HMAX) {
      return 0;
    }
    uint8_t* na = realloc(f->atlas, (size_t)ATLAS_W * (size_t)nh);
    if (!na) {
      return 0;
    }
    memset(na + (size_t)ATLAS_W * (size_t)f->atlas_h, 0,
           (size_t)ATLAS_W * (size_t)(nh - f->atlas_h));
    f->atlas = na;
    f->atlas_h = nh;
    f->generation++;
    f->dirty_y0 = 0;
    f->dirty_y1 = nh;
  }
  *x = f->shelf_x;
  *y = f->shelf_y;
  f->shelf_x += w + GLYPH_PAD;
  if (h > f->shelf_h) {
    f->shelf_h = h;
  }
  return 1;
}

const ulrGlyph* ulr_font_glyph(ulrFont* f, int face, int px, uint32_t cp) {
  if (face < 0 || face >= ULR_FACE_COUNT || px < 1 || px > 4096) {
    return NULL;
  }
  if (cp == 0) {
    cp = 0xFFFD;
  }
  Slot* s = slot_find(f, face, px, cp);
  if (s->cp != 0) {
    return &s->g;
  }
  if (2 * (f->used + 1) > f->nslots) {
    if (!slots_grow(f)) {
      f->oom = 1;
      return NULL;
    }
    s = slot_find(f, face, px, cp);
  }
  FT_Face fc = f->face[face];
  ulrGlyph g;
  memset(&g, 0, sizeof g);
  g.index = FT_Get_Char_Index(fc, cp); /* 0: the font's "missing glyph" box */
  if (!set_size(f, face, px) ||
      FT_Load_Glyph(fc, g.index, FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT) != 0) {
    /* an unrenderable glyph keeps its place as an empty advance */
    g.advance = (long)px * 32;
  } else {
    FT_GlyphSlot gs = fc->glyph;
    const FT_Bitmap* b = &gs->bitmap;
    g.advance = gs->advance.x;
    g.left = gs->bitmap_left;
    g.top = gs->bitmap_top;
    if (b->width > 0 && b->rows > 0 && b->pixel_mode == FT_PIXEL_MODE_GRAY) {
      int x = 0, y = 0;
      if (!atlas_place(f, (int)b->width, (int)b->rows, &x, &y)) {
        f->oom = 1;
        return NULL;
      }
      for (unsigned r = 0; r < b->rows; ++r) {
        const unsigned char* src = b->buffer + (ptrdiff_t)r * b->pitch;
        memcpy(f->atlas + (size_t)(y + (int)r) * ATLAS_W + (size_t)x, src, b->width);
      }
      g.x = x;
      g.y = y;
      g.w = (int)b->width;
      g.h = (int)b->rows;
      if (y < f->dirty_y0) {
        f->dirty_y0 = y;
      }
      if (y + g.h > f->dirty_y1) {
        f->dirty_y1 = y + g.h;
      }
    }
  }
  s->cp = cp;
  s->px = (unsigned short)px;
  s->face = (unsigned char)face;
  s->g = g;
  f->used++;
  return &s->g;
}

long ulr_font_kern(const ulrFont* f, int face, int px, const ulrGlyph* a, const ulrGlyph* b) {
  FT_Face fc = f->face[face];
  if (!a || !b || !FT_HAS_KERNING(fc) || a->index == 0 || b->index == 0) {
    return 0;
  }
  FT_Vector d = {0, 0};
  if (FT_Get_Kerning(fc, a->index, b->index, FT_KERNING_UNSCALED, &d) != 0 || d.x == 0) {
    return 0;
  }
  /* font units -> 26.6 pixels, rounded to whole pixels like the hinted advances */
  double k = (double)d.x * px / fc->units_per_EM;
  return (long)((k >= 0 ? (long)(k + 0.5) : -(long)(-k + 0.5)) * 64);
}

void ulr_font_metrics(const ulrFont* f, int face, int px, int* ascender, int* descender) {
  FT_Face fc = f->face[face];
  double s = (double)px / fc->units_per_EM;
  if (ascender) {
    *ascender = (int)(fc->ascender * s + 0.999);
  }
  if (descender) {
    *descender = (int)(-fc->descender * s + 0.999); /* positive: below the baseline */
  }
}

double ulr_font_text_width(ulrFont* f, int face, int px, const char* s) {
  long pen = 0;
  ulrGlyph prev;
  int have_prev = 0;
  uint32_t cp;
  while ((cp = ulr_utf8_next(&s)) != 0) {
    const ulrGlyph* g = ulr_font_glyph(f, face, px, cp);
    if (!g) {
      break;
    }
    pen += ulr_font_kern(f, face, px, have_prev ? &prev : NULL, g) + g->advance;
    prev = *g; /* a copy: the next look-up may move the cache */
    have_prev = 1;
  }
  return pen / 64.0;
}

const uint8_t* ulr_font_atlas(const ulrFont* f, int* width, int* height) {
  *width = ATLAS_W;
  *height = f->atlas_h;
  return f->atlas;
}

int ulr_font_atlas_dirty(const ulrFont* f, int* y0, int* y1, int* generation) {
  *y0 = f->dirty_y0;
  *y1 = f->dirty_y1;
  *generation = f->generation;
  return f->dirty_y1 > f->dirty_y0;
}

void ulr_font_atlas_clean(ulrFont* f) {
  f->dirty_y0 = f->atlas_h;
  f->dirty_y1 = 0;
}

int ulr_font_failed(ulrFont* f) {
  int o = f->oom;
  f->oom = 0;
  return o;
}

#else /* !UL_RENDER_HAVE_FREETYPE */

int ulr_have_freetype(void) { return 0; }

ulStatus ulr_font_find(int face, char* path, size_t n, char* err, size_t err_sz) {
  (void)face, (void)path, (void)n;
  ulr_set_err(err, err_sz, "built without FreeType: text needs libfreetype-dev");
  return UL_ERR_BACKEND;
}

ulrFont* ulr_font_make(const char* path, char* err, size_t err_sz) {
  (void)path;
  ulr_set_err(err, err_sz, "built without FreeType: text needs libfreetype-dev");
  return NULL;
}

void ulr_font_free(ulrFont* f) { (void)f; }

const char* ulr_font_path(const ulrFont* f, int face) {
  (void)f, (void)face;
  return "";
}

const ulrGlyph* ulr_font_glyph(ulrFont* f, int face, int px, uint32_t cp) {
  (void)f, (void)face, (void)px, (void)cp;
  return NULL;
}

long ulr_font_kern(const ulrFont* f, int face, int px, const ulrGlyph* a, const ulrGlyph* b) {
  (void)f, (void)face, (void)px, (void)a, (void)b;
  return 0;
}

void ulr_font_metrics(const ulrFont* f, int face, int px, int* ascender, int* descender) {
  (void)f, (void)face;
  if (ascender) {
    *ascender = px;
  }
  if (descender) {
    *descender = 0;
  }
}

double ulr_font_text_width(ulrFont* f, int face, int px, const char* s) {
  (void)f, (void)face, (void)px, (void)s;
  return 0.0;
}

const uint8_t* ulr_font_atlas(const ulrFont* f, int* width, int* height) {
  (void)f;
  *width = *height = 0;
  return NULL;
}

int ulr_font_atlas_dirty(const ulrFont* f, int* y0, int* y1, int* generation) {
  (void)f;
  *y0 = *y1 = *generation = 0;
  return 0;
}

void ulr_font_atlas_clean(ulrFont* f) { (void)f; }

int ulr_font_failed(ulrFont* f) {
  (void)f;
  return 0;
}

#endif
