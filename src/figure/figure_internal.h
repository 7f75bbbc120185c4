/* undulab figures: helpers shared by the files of ul_figure (not installed). Tests
 * include this header on purpose (tests/figure). Pure functions: no PLplot, no
 * printing.
 */
#ifndef UL_FIGURE_INTERNAL_H
#define UL_FIGURE_INTERNAL_H

#include <stddef.h>

#include "ul/core.h"

/* ---- ranges (curve.c) ---------------------------------------------------------------- */

/* A linear y range for the finite values v[0..n-1]: [0, 1.05 max] for non-negative
 * data; else the 5th..95th percentile, padded by 5%. [0, 1] if there is none. */
void ulf_range_linear(const double* v, size_t n, double* lo, double* hi);

/* A log range for the finite values > 0 of v[0..n-1]: whole decades *lo10 < *hi10
 * (log10 of the limits) around them, at most max_decades wide (the upper ones kept).
 * 0 if there is no value > 0 (then [0, 1]). */
int ulf_range_decades(const double* v, size_t n, int max_decades, int* lo10, int* hi10);

/* Shortest readable text of a number: up to 4 significant digits (%.4g), exponents
 * without padding ("1e-5", not "1e-05"). */
void ulf_num(double v, char* out, size_t out_sz);

/* ---- metadata (meta.c) ----------------------------------------------------------------- */

/* Inserts n uncompressed iTXt chunks (keyword keys[i], UTF-8 text values[i]) right
 * after the IHDR chunk of the PNG file at path, rewriting it in place. Keywords: 1..79
 * printable Latin-1 characters. UL_OK, UL_ERR_IO, UL_ERR_PARSE (not a PNG), UL_ERR_ARG. */
ulStatus ulf_png_add_text(const char* path, const char* const* keys, const char* const* values,
                          int n, char* err, size_t err_sz);

/* Reads the text of the first tEXt or iTXt chunk with this keyword from a PNG file
 * into out. 1 if found, 0 if not (or not a PNG). */
int ulf_png_get_text(const char* path, const char* key, char* out, size_t out_sz);

/* Inserts <title>, <desc> and a <metadata> element (the command) right after the
 * opening <svg ...> tag of the SVG file at path (text XML-escaped). Nullable: any text. */
ulStatus ulf_svg_add_text(const char* path, const char* title, const char* desc,
                          const char* command, char* err, size_t err_sz);

/* Sets the document information of the PDF file at path (Title, Subject, Creator and a
 * Command key) by an incremental update appended to the file. UL_OK, UL_ERR_IO,
 * UL_ERR_PARSE (not a PDF with a classic trailer). Nullable: any text. */
ulStatus ulf_pdf_add_info(const char* path, const char* title, const char* subject,
                          const char* creator, const char* command, char* err, size_t err_sz);

/* CRC-32 of PNG chunks (ISO 3309), over len bytes, continuing from crc (start: 0). */
unsigned long ulf_crc32(unsigned long crc, const unsigned char* buf, size_t len);

#endif /* UL_FIGURE_INTERNAL_H */
