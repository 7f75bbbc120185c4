/* Text helpers shared by the sweep and optimiser libraries (text.h). */
#include "text.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void ul_text_printf(ulTextBuf* b, const char* fmt, ...) {
  if (b->overflow) return;
  va_list ap;
  va_start(ap, fmt);
  int w = vsnprintf(b->p + b->n, b->sz - b->n, fmt, ap);
  va_end(ap);
  if (w < 0 || (size_t)w >= b->sz - b->n) {
    b->overflow = 1;
    return;
  }
  b->n += (size_t)w;
}

void ul_text_num(ulTextBuf* b, double v) {
  if (isfinite(v)) {
    ul_text_printf(b, "%.17g", v);
  } else {
    ul_text_printf(b, "%s", isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
  }
}

void ul_text_shortest(double v, char* out, size_t sz) {
  for (int prec = 15; prec <= 17; ++prec) {
    snprintf(out, sz, "%.*g", prec, v);
    if (strtod(out, NULL) == v) return;
  }
}

int ul_text_parse_double(const char* s, double* out) {
  char* end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || errno != 0 || !isfinite(v)) return 0;
  while (*end == ' ' || *end == '\t') ++end;
  if (*end != '\0') return 0;
  *out = v;
  return 1;
}
