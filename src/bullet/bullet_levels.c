/* Step doubling for the Bullet twin (bullet_levels.h). */
#include "bullet_levels.h"

#include <math.h>
#include <string.h>

#include "ul/engine.h"

/* The error estimate of an extrapolated result is at least this fraction of the
   first-order correction |m(h) - m(2h)| (relative). */
static const double kFloor = 0.01;

double ulb_key_metric(const ulMetrics* m, int k) {
  return k == ULB_EST_SPEED ? m->speed : k == ULB_EST_COT ? m->cot : m->power;
}

double ulb_rel_size(const ulParams* p, const ulMetrics* m, int k, double d) {
  const double s = ule_speed_scale(p), v = fabs(m->speed);
  double scale;
  if (k == ULB_EST_SPEED) {
    scale = fmax(v, s);
  } else if (k == ULB_EST_COT) {
    scale = fabs(m->cot) * (v > 0.0 ? fmax(1.0, s / v) : INFINITY);
  } else {
    scale = fabs(m->power);
  }
  if (!(scale > 0.0)) return d == 0.0 ? 0.0 : INFINITY;
  return fabs(d) / scale;
}

void ulb_sample_extrapolate(const ulSample* a, const ulSample* b, int nlink, ulSample* out) {
  ulSample r = *a;
  r.u[0] = 2.0 * a->u[0] - b->u[0];
  r.u[1] = 2.0 * a->u[1] - b->u[1];
  for (int i = 0; i < nlink && i < UL_MAX_LINKS; ++i) r.theta[i] = 2.0 * a->theta[i] - b->theta[i];
  r.com[0] = 2.0 * a->com[0] - b->com[0];
  r.com[1] = 2.0 * a->com[1] - b->com[1];
  r.work = 2.0 * a->work - b->work;
  r.diss_friction = 2.0 * a->diss_friction - b->diss_friction;
  r.diss_damping = 2.0 * a->diss_damping - b->diss_damping;
  r.energy = 2.0 * a->energy - b->energy;
  *out = r;
}

static ulStatus extrapolated(const ulParams* p, const ulResult* fine, const ulResult* coarse, ulSample* a,
                             ulSample* b, ulMetrics* m, char* err, size_t err_sz) {
  ulb_sample_extrapolate(&fine->start, &coarse->start, p->nlink, a);
  ulb_sample_extrapolate(&fine->end, &coarse->end, p->nlink, b);
  return ul_metrics_compute(p, a, b, m, err, err_sz);
}

ulStatus ulb_levels_combine(const ulParams* p, const ulResult* r0, const ulResult* r1,
                            const ulResult* r2, double tol, ulResult* out, ulbCombination* c,
                            char* err, size_t err_sz) {
  ulSample a1, b1, a2, b2;
  ulMetrics R1, R2;
  ulStatus st = extrapolated(p, r0, r1, &a1, &b1, &R1, err, err_sz);
  if (st == UL_OK) st = extrapolated(p, r1, r2, &a2, &b2, &R2, err, err_sz);
  if (st != UL_OK) return st;
  ulbCombination cc;
  memset(&cc, 0, sizeof cc);
  int asymptotic = 1;
  double raw[ULB_EST_COUNT];
  for (int k = 0; k < ULB_EST_COUNT; ++k) {
    const double m0 = ulb_key_metric(&r0->metrics, k), m1 = ulb_key_metric(&r1->metrics, k);
    const double m2 = ulb_key_metric(&r2->metrics, k);
    const double d1 = m0 - m1, d2 = m1 - m2;
    const double e1 = ulb_rel_size(p, &r0->metrics, k, d1), e2 = ulb_rel_size(p, &r0->metrics, k, d2);
    cc.ratio[k] = (d1 != 0.0) ? d2 / d1 : NAN;
    const int ok = fabs(2.0 * d1 - d2) <= fabs(d1) || fmax(e1, e2) <= 0.25 * tol;
    /* COT = Ed / (M D) follows from the ledger's distance and dissipation: judged through
       speed and power (near a zero speed COT ~ 1 / D is far from linear in h even when
       D and Ed are asymptotic) */
    if (k != ULB_EST_COT) asymptotic = asymptotic && ok;
    raw[k] = fmax(e1, 0.5 * e2);
    /* the next term of the expansion, but no less than 1% of the first-order correction:
       with coarse levels outside the asymptotic range R(h) and R(2h) can agree by chance
       (seen in the box sample: 0.4% off with |R(h) - R(2h)| / 3 = 1e-4) */
    cc.est[k] = fmax(ulb_rel_size(p, &R1, k, ulb_key_metric(&R1, k) - ulb_key_metric(&R2, k)) / 3.0, kFloor * e1);
  }
  *out = *r0;
  if (asymptotic) {
    out->metrics = R1;
    out->start = a1;
    out->end = b1;
    cc.extrapolated = 1;
  } else {
    for (int k = 0; k < ULB_EST_COUNT; ++k) cc.est[k] = raw[k];
    cc.extrapolated = 0;
  }
  if (c) *c = cc;
  return UL_OK;
}

double ulb_combination_worst(const ulbCombination* c) {
  double w = 0.0;
  for (int k = 0; k < ULB_EST_COUNT; ++k) w = isnan(c->est[k]) ? INFINITY : fmax(w, c->est[k]);
  return w;
}
