/* undulab render: the heads-up readout's numbers and their formatting. Pure
 * functions of a trajectory (no OpenGL): time, drive cycle, speed / power / COT
 * over the last drive cycle and "so far" (from the start of the measuring window),
 * and the running discrepancy between two bodies. The metrics come from the
 * trajectory's own samples through the core's ul_metrics_compute, so they carry
 * the core's definitions (speed = centre-of-mass displacement along the heading /
 * time, power = dissipated energy / time, COT = dissipated / (mass x distance)), and
 * the "so far" values at the end of a window are `ul_run`'s metrics for it. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "render_internal.h"

double ulr_readout_from(const ulParams* p, const ulTrajectory* tr) {
  double t_first = (tr && tr->count) ? tr->samples[0].t : 0.0;
  if (p && p->protocol == UL_PROTOCOL_WINDOW && p->t_start > t_first) {
    return p->t_start;
  }
  return t_first;
}

static void clear_metrics(ulMetrics* m) {
  memset(m, 0, sizeof *m);
  m->speed = m->power = m->cot = m->distance = NAN;
}

ulStatus ulr_readout_compute(const ulParams* p, const ulTrajectory* tr, double t_from, double t,
                             ulrReadout* out, char* err, size_t err_sz) {
  if (!p || !tr || !out || tr->count == 0 || !isfinite(t) || !isfinite(t_from) ||
      !(p->omega > 0.0) || !(p->mass > 0.0)) {
    ulr_set_err(err, err_sz, "readout: NULL argument, empty trajectory or bad params");
    return UL_ERR_ARG;
  }
  memset(out, 0, sizeof *out);
  clear_metrics(&out->last);
  clear_metrics(&out->total);
  const ulSample* end = &tr->samples[ulr_sample_index(tr, t)];
  out->t = end->t;
  out->cycle = end->t * p->omega / (2.0 * UL_PI);
  out->com[0] = end->com[0];
  out->com[1] = end->com[1];

  /* the last drive cycle, or what there is of it after the first sample */
  const double period = 2.0 * UL_PI / p->omega;
  const ulSample* a = &tr->samples[ulr_sample_index(tr, end->t - period)];
  if (end->t > a->t) {
    if (ul_metrics_compute(p, a, end, &out->last, err, err_sz) != UL_OK) {
      return UL_ERR_ARG;
    }
    out->have_last = 1;
  }
  /* so far: from the sample nearest to t_from */
  const ulSample* f = &tr->samples[ulr_sample_index(tr, t_from)];
  out->t_from = f->t;
  if (end->t > f->t) {
    if (ul_metrics_compute(p, f, end, &out->total, err, err_sz) != UL_OK) {
      return UL_ERR_ARG;
    }
    out->have_total = 1;
  }
  return UL_OK;
}

static double rel_diff(double v, double ref) {
  if (!isfinite(v) || !isfinite(ref) || ref == 0.0) {
    return NAN;
  }
  return (v - ref) / fabs(ref);
}

void ulr_discrepancy_compute(const ulrReadout* ref, const ulrReadout* other, double length,
                             ulrDiscrepancy* out) {
  memset(out, 0, sizeof *out);
  out->speed = out->power = out->cot = NAN;
  out->com_gap = (length > 0.0)
                     ? hypot(other->com[0] - ref->com[0], other->com[1] - ref->com[1]) / length
                     : NAN;
  if (ref->have_total && other->have_total) {
    out->have = 1;
    out->speed = rel_diff(other->total.speed, ref->total.speed);
    out->power = rel_diff(other->total.power, ref->total.power);
    out->cot = rel_diff(other->total.cot, ref->total.cot);
  }
}

/* ---- number formatting --------------------------------------------------------------- */

static const char kMinus[] = "\xE2\x88\x92"; /* U+2212 MINUS SIGN */
static const char kDash[] = "\xE2\x80\x94";  /* U+2014 EM DASH: no value */

/* Three significant digits of m (1 <= m < 1000 after rounding). */
static void mantissa3(double m, char* buf, size_t n) {
  if (m >= 99.95) {
    snprintf(buf, n, "%.0f", m);
  } else if (m >= 9.995) {
    snprintf(buf, n, "%.1f", m);
  } else {
    snprintf(buf, n, "%.2f", m);
  }
}

void ulr_format_si(double v, const char* unit, char* buf, size_t n) {
  static const char* const prefix[] = {"p", "n", "\xC2\xB5", "m", "", "k", "M", "G"};
  if (!isfinite(v)) {
    snprintf(buf, n, "%s", kDash);
    return;
  }
  if (v == 0.0) {
    snprintf(buf, n, "0 %s", unit);
    return;
  }
  double a = fabs(v);
  int e3 = (int)floor(log10(a) / 3.0);
  if (e3 < -4) {
    e3 = -4;
  }
  if (e3 > 3) {
    e3 = 3;
  }
  double m = a / pow(10.0, 3.0 * e3);
  if (m >= 999.5 && e3 < 3) { /* rounds up into the next prefix */
    e3++;
    m /= 1000.0;
  }
  char mb[32];
  mantissa3(m, mb, sizeof mb);
  snprintf(buf, n, "%s%s %s%s", v < 0.0 ? kMinus : "", mb, prefix[e3 + 4], unit);
}

/* Superscript digits and minus (U+2070.., U+00B9, U+00B2, U+00B3, U+207B). */
static void superscript_int(int e, char* buf, size_t n) {
  static const char* const sup[10] = {"\xE2\x81\xB0", "\xC2\xB9",     "\xC2\xB2",
                                      "\xC2\xB3",     "\xE2\x81\xB4", "\xE2\x81\xB5",
                                      "\xE2\x81\xB6", "\xE2\x81\xB7", "\xE2\x81\xB8",
                                      "\xE2\x81\xB9"};
  char digits[16];
  snprintf(digits, sizeof digits, "%d", e < 0 ? -e : e);
  size_t len = 0;
  buf[0] = '\0';
  if (e < 0) {
    len += (size_t)snprintf(buf + len, n - len, "\xE2\x81\xBB");
  }
  for (const char* d = digits; *d && len < n; ++d) {
    len += (size_t)snprintf(buf + len, n - len, "%s", sup[*d - '0']);
  }
}

void ulr_format_number(double v, char* buf, size_t n) {
  if (!isfinite(v)) {
    snprintf(buf, n, "%s", kDash);
    return;
  }
  if (v == 0.0) {
    snprintf(buf, n, "0");
    return;
  }
  double a = fabs(v);
  const char* sign = v < 0.0 ? kMinus : "";
  if (a >= 0.01 && a < 9999.5) {
    char mb[32];
    if (a >= 999.5) {
      snprintf(mb, sizeof mb, "%.0f", a);
    } else if (a >= 0.9995) {
      mantissa3(a, mb, sizeof mb);
    } else if (a >= 0.09995) {
      snprintf(mb, sizeof mb, "%.3f", a);
    } else {
      snprintf(mb, sizeof mb, "%.4f", a);
    }
    snprintf(buf, n, "%s%s", sign, mb);
    return;
  }
  int e = (int)floor(log10(a));
  double m = a / pow(10.0, e);
  if (m >= 9.995) {
    m /= 10.0;
    e++;
  }
  char sup[48];
  superscript_int(e, sup, sizeof sup);
  snprintf(buf, n, "%s%.2f\xC3\x97" "10%s", sign, m, sup); /* U+00D7 MULTIPLICATION SIGN */
}

void ulr_format_percent(double fraction, char* buf, size_t n) {
  if (!isfinite(fraction)) {
    snprintf(buf, n, "%s", kDash);
    return;
  }
  double pc = 100.0 * fraction, a = fabs(pc);
  const char* sign = pc < 0.0 ? kMinus : "+";
  if (a >= 99.95) {
    snprintf(buf, n, "%s%.0f %%", sign, a);
  } else if (a >= 9.995) {
    snprintf(buf, n, "%s%.1f %%", sign, a);
  } else if (a >= 0.9995) {
    snprintf(buf, n, "%s%.2f %%", sign, a);
  } else {
    snprintf(buf, n, "%s%.3f %%", sign, a);
  }
  if (strcmp(buf, "+0.000 %") == 0 || strcmp(buf, "\xE2\x88\x92" "0.000 %") == 0) {
    snprintf(buf, n, "0.000 %%");
  }
}
