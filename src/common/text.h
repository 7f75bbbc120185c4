/* Small text helpers shared by the libraries that write CSV rows and read numbers back
 * (src/sweep, src/optimize): a bounded text buffer, the shortest exact text of a double,
 * a whole-string finite double. Compiled into each of them with hidden visibility
 * (CMake ul_use_text), like outfile.c: no library exports them. */
#ifndef UL_TEXT_H
#define UL_TEXT_H

#include <stddef.h>

#if defined(__GNUC__)
#define UL_TEXT_API __attribute__((visibility("hidden")))
#define UL_TEXT_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define UL_TEXT_API
#define UL_TEXT_PRINTF(a, b)
#endif

/* A text buffer of fixed size that records overflow instead of writing past its end. */
typedef struct ulTextBuf {
  char* p;
  size_t sz, n;
  int overflow;
} ulTextBuf;

/* Appends printf-style text (nothing once overflow is set). */
UL_TEXT_API void ul_text_printf(ulTextBuf* b, const char* fmt, ...) UL_TEXT_PRINTF(2, 3);

/* Appends v as %.17g, or nan / inf / -inf. */
UL_TEXT_API void ul_text_num(ulTextBuf* b, double v);

/* The shortest %.15g..%.17g text of v that strtod reads back to exactly v. */
UL_TEXT_API void ul_text_shortest(double v, char* out, size_t sz);

/* s as a whole-string finite double (trailing blanks allowed): 1 and *out, else 0. */
UL_TEXT_API int ul_text_parse_double(const char* s, double* out);

#endif
