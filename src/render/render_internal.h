/* undulab render: private declarations shared by the files of ul_render. */
#ifndef UL_RENDER_INTERNAL_H
#define UL_RENDER_INTERNAL_H

#include <stdarg.h>

#include "ul/render.h"

#if defined(__GNUC__)
#define ULR_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define ULR_PRINTF(a, b)
#endif

/* snprintf into a caller's error buffer; err may be NULL. */
void ulr_set_err(char* err, size_t err_sz, const char* fmt, ...) ULR_PRINTF(3, 4);

/* ---- built-in 5x7 bitmap font (font.c) ------------------------------------------ */
#define ULR_GLYPH_W 5
#define ULR_GLYPH_H 7
#define ULR_GLYPH_ADVANCE 6 /* cells from one character to the next */

/* 1 if cell (col, row) of the glyph of character ch is inked (row 0 = top).
 * Characters outside printable ASCII are drawn as a hollow box. */
int ulr_font_pixel(int ch, int col, int row);

/* Width of a string in font cells (ULR_GLYPH_ADVANCE per character, minus the
 * trailing gap). */
int ulr_font_text_cells(const char* s);

/* ---- scale bar and grid spacing (view.c) ---------------------------------------- */

/* Largest "nice" length 1, 2 or 5 x 10^k metres not above x (x > 0). */
double ulr_nice_floor(double x);

/* Human label of a length in metres, in m, cm or mm ("10 cm", "0.5 mm"). */
void ulr_length_label(double metres, char* buf, size_t n);

#endif
