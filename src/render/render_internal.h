/* undulab render: private declarations shared by the files of ul_render. */
#ifndef UL_RENDER_INTERNAL_H
#define UL_RENDER_INTERNAL_H

#include <stdarg.h>
#include <stdint.h>

#include "ul/render.h"

#if defined(__GNUC__)
#define ULR_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define ULR_PRINTF(a, b)
#endif

/* snprintf into a caller's error buffer; err may be NULL. */
void ulr_set_err(char* err, size_t err_sz, const char* fmt, ...) ULR_PRINTF(3, 4);

/* ---- text: FreeType faces and the glyph atlas (font.c) ----------------------------- */

typedef enum ulrFace { ULR_FACE_REGULAR = 0, ULR_FACE_BOLD, ULR_FACE_COUNT } ulrFace;

/* One glyph at one pixel size: where its coverage sits in the atlas and how to
 * place it. A glyph with no ink (space) has w = h = 0. */
typedef struct ulrGlyph {
  int x, y, w, h;   /* atlas rectangle, texels (row 0 = top of the atlas) */
  int left, top;    /* bitmap offset from the pen: left of it, top above the baseline, px */
  long advance;     /* pen advance, 26.6 fixed-point pixels */
  unsigned index;   /* the font's glyph index (0 = the font's missing-glyph box) */
} ulrGlyph;

typedef struct ulrFont ulrFont; /* opaque: FreeType library, faces, glyph cache, atlas */

/* Decodes the next code point of a UTF-8 string and advances *s past it; 0 at the
 * end; U+FFFD for a malformed sequence. */
uint32_t ulr_utf8_next(const char** s);

/* Path of the font file for a face: Debian's DejaVu Sans (fonts-dejavu-core) at its
 * fixed path, else fontconfig's "DejaVu Sans" match. UL_ERR_IO with a message naming
 * the package if there is none. */
ulStatus ulr_font_find(int face, char* path, size_t n, char* err, size_t err_sz);

/* Loads the faces: path (one file for regular and bold) or, if NULL or "", the
 * ones ulr_font_find names (regular falls in for a missing bold). NULL on failure
 * with a message. Free with ulr_font_free (NULL is a no-op). */
ulrFont* ulr_font_make(const char* path, char* err, size_t err_sz);
void ulr_font_free(ulrFont* f);
const char* ulr_font_path(const ulrFont* f, int face);

/* The glyph of code point cp at px pixels (em size), rasterised into the atlas on
 * first use. NULL if the atlas cannot grow (ulr_font_failed then says so). The
 * pointer stays valid until the next ulr_font_glyph call. */
const ulrGlyph* ulr_font_glyph(ulrFont* f, int face, int px, uint32_t cp);

/* Kerning between two glyphs of the same face and size, 26.6 pixels. */
long ulr_font_kern(const ulrFont* f, int face, int px, const ulrGlyph* a, const ulrGlyph* b);

/* Ascender (above the baseline) and descender (below it, positive), whole pixels. */
void ulr_font_metrics(const ulrFont* f, int face, int px, int* ascender, int* descender);

/* Width of a UTF-8 string, pixels (advances and kerning). */
double ulr_font_text_width(ulrFont* f, int face, int px, const char* s);

/* The atlas: top-down rows of width 8-bit coverage values (0 = none, 255 = full). */
const uint8_t* ulr_font_atlas(const ulrFont* f, int* width, int* height);

/* Rows [y0, y1) changed since the last ulr_font_atlas_clean; generation changes
 * when the atlas grew (the whole texture must be sent again). 1 if any. */
int ulr_font_atlas_dirty(const ulrFont* f, int* y0, int* y1, int* generation);
void ulr_font_atlas_clean(ulrFont* f);

/* 1 (and resets the flag) if a glyph could not be placed since the last call. */
int ulr_font_failed(ulrFont* f);

/* ---- readout formatting (hud.c) ----------------------------------------------------- */

/* v with three significant digits and an SI prefix (p n µ m - k M G) on unit:
 * "27.0 mm/s", "3.18 W", "−1.71 µm/s" (U+2212 minus); "—" if not finite. UTF-8. */
void ulr_format_si(double v, const char* unit, char* buf, size_t n);
/* A plain number, three or four significant digits; below 0.01 or from 10^4 on as
 * "1.23×10⁻⁵". "—" if not finite. */
void ulr_format_number(double v, char* buf, size_t n);
/* A signed fraction as a percentage: "+0.105 %", "−2.31 %"; "—" if not finite. */
void ulr_format_percent(double fraction, char* buf, size_t n);

/* ---- scale bar and grid spacing (view.c) ---------------------------------------- */

/* Largest "nice" length 1, 2 or 5 x 10^k metres not above x (x > 0). */
double ulr_nice_floor(double x);

/* Human label of a length in metres, in m, cm or mm ("10 cm", "0.5 mm"). */
void ulr_length_label(double metres, char* buf, size_t n);

#endif
