/* undulab figures: what a curve is made of. A point is forward, reversed (the body went
 * backwards: polychaete-like locomotion, distance < 0, COT < 0) or missing; a curve is
 * cut into runs of one kind so that a line never joins a forward to a reversed point
 * (the old figures drew a vertical line through every reversal, COT jumping from
 * +1e4 to -1e5). Also the automatic y ranges and the number text of captions.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figure_internal.h"
#include "ul/figure.h"

ulfPointKind ulf_point_kind(double y, double distance) {
  if (!isfinite(y)) return ULF_POINT_MISSING;
  if (!isnan(distance)) return distance < 0 ? ULF_POINT_REVERSED : ULF_POINT_FORWARD;
  return y < 0 ? ULF_POINT_REVERSED : ULF_POINT_FORWARD;
}

size_t ulf_segments(const double* y, const double* distance, size_t n, ulfSegment* out) {
  size_t ns = 0;
  size_t i = 0;
  while (i < n) {
    const ulfPointKind k = ulf_point_kind(y[i], distance ? distance[i] : NAN);
    if (k == ULF_POINT_MISSING) {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < n && ulf_point_kind(y[j], distance ? distance[j] : NAN) == k) ++j;
    out[ns].begin = i;
    out[ns].end = j;
    out[ns].kind = k;
    ++ns;
    i = j;
  }
  return ns;
}

/* ---- ranges ---------------------------------------------------------------------------- */

static int cmp_double(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

void ulf_range_linear(const double* y, size_t n, double* lo, double* hi) {
  double* v = malloc((n ? n : 1) * sizeof *v);
  size_t m = 0;
  for (size_t i = 0; v && i < n; ++i) {
    if (isfinite(y[i])) v[m++] = y[i];
  }
  *lo = 0;
  *hi = 1;
  if (m == 0) {
    free(v);
    return;
  }
  qsort(v, m, sizeof *v, cmp_double);
  if (v[0] >= 0) {
    /* non-negative data (efficiency, forward COT): all of it, from zero */
    *hi = v[m - 1] > 0 ? 1.05 * v[m - 1] : 1.0;
    free(v);
    return;
  }
  double a = v[(size_t)(0.05 * (double)(m - 1))], b = v[(size_t)(0.95 * (double)(m - 1))];
  free(v);
  if (a > 0 && a < 0.2 * b) a = 0; /* keep zero in view when the data start near it */
  if (b <= a) b = a + (a != 0 ? fabs(a) * 0.1 : 1.0);
  const double pad = 0.05 * (b - a);
  *lo = a - pad;
  *hi = b + pad;
}

int ulf_range_decades(const double* v, size_t n, int max_decades, int* lo10, int* hi10) {
  double mn = INFINITY, mx = -INFINITY;
  for (size_t i = 0; i < n; ++i) {
    if (isfinite(v[i]) && v[i] > 0) {
      if (v[i] < mn) mn = v[i];
      if (v[i] > mx) mx = v[i];
    }
  }
  if (!(mn <= mx)) {
    *lo10 = 0;
    *hi10 = 1;
    return 0;
  }
  /* a whisker of slack so that a value on a decade does not sit on the frame */
  int a = (int)floor(log10(mn) - 1e-9), b = (int)ceil(log10(mx) + 1e-9);
  if (b <= a) b = a + 1;
  if (max_decades > 0 && b - a > max_decades) a = b - max_decades;
  *lo10 = a;
  *hi10 = b;
  return 1;
}

void ulf_num(double v, char* out, size_t out_sz) {
  char buf[64];
  if (v == 0) v = 0; /* no "-0" */
  snprintf(buf, sizeof buf, "%.4g", v);
  /* "1e-05" -> "1e-5", "1e+06" -> "1e6" */
  char* e = strchr(buf, 'e');
  if (e) {
    char* d = e + 1;
    char sign = 0;
    if (*d == '+' || *d == '-') sign = *d++;
    while (*d == '0' && d[1]) ++d;
    char tail[32];
    snprintf(tail, sizeof tail, "%s%s", sign == '-' ? "-" : "", d);
    snprintf(e + 1, sizeof buf - (size_t)(e + 1 - buf), "%s", tail);
  }
  snprintf(out, out_sz, "%s", buf);
}
