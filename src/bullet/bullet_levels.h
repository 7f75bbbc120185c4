/* Step doubling for the Bullet twin: runs at h, 2h and 4h combined into one result and
 * the twin's own estimate of its discretisation error. Plain C over core's types (no
 * Bullet), so that tests/bullet can check it on made-up sequences. Internal to the
 * twin (tests include it on purpose).
 *
 * The twin's scheme is first order in its step h. With m(h) a metric of the run at h:
 *   d1 = m(h) - m(2h), d2 = m(2h) - m(4h); in the asymptotic range d2 = 2 d1.
 * If the ledger's key metrics speed and power are asymptotic (|2 d1 - d2| <= |d1|, i.e. the
 * observed ratio d2 / d1 within [1, 3], or both differences negligible against tol / 4;
 * COT = Ed / (M D) follows from them and near a zero speed is far from linear in h),
 * the result is the Richardson extrapolation R(h) = 2 run(h) - run(2h), taken on the
 * ledger samples that bound the window (positions, work, dissipation, energy), so every
 * metric (COT = Ed / (M D), efficiency, residual) is that of one extrapolated ledger; its
 * error estimate is |R(h) - R(2h)| / 3 (the size of the next term of the expansion), but
 * at least 1% of the first-order correction |m(h) - m(2h)| (coarse levels outside the
 * asymptotic range can make R(h) and R(2h) agree by chance).
 * Otherwise the result is the run at h as it is, with the estimate max(|d1|, |d2| / 2)
 * (the error of a first-order result).
 *
 * Relative sizes use the scale of near-zero speeds, s = ULE_SPEED_SCALE L f (ul/engine.h):
 * speed relative to max(|v|, s), COT relative to |COT| max(1, s / |v|) (the COT of a body
 * that hardly moves is compared through the dissipated energy per length at speed s),
 * power relative to |P|. */
#ifndef UL_BULLET_LEVELS_H
#define UL_BULLET_LEVELS_H

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { ULB_EST_SPEED = 0, ULB_EST_COT, ULB_EST_POWER, ULB_EST_COUNT };

/* Relative size of a difference d of key metric k (ULB_EST_*) against the metrics m of
 * params p, on the near-zero scale. */
double ulb_rel_size(const ulParams* p, const ulMetrics* m, int k, double d);

/* Key metric k (ULB_EST_*) of m: its speed, COT or power. */
double ulb_key_metric(const ulMetrics* m, int k);

/* out = 2 a - b for every quantity of a sample that a ledger adds up or a pose holds
 * (positions, angles, work, dissipation, energy); t and the stick/slip counters are a's. */
void ulb_sample_extrapolate(const ulSample* a, const ulSample* b, int nlink, ulSample* out);

/* What ulb_levels_combine decided. */
typedef struct ulbCombination {
  double est[ULB_EST_COUNT];  /* relative error estimate of the result's speed, COT, power */
  double ratio[ULB_EST_COUNT];/* observed d2 / d1 per key metric (NAN if d1 = 0) */
  int extrapolated;           /* 1: Richardson (asymptotic), 0: the run at h as it is */
} ulbCombination;

/* Combines the runs at h (r0), 2h (r1) and 4h (r2) over the same window into out
 * (metrics, start and end samples; the other fields are r0's) as described above, with
 * tol the target relative error (for "negligible"). UL_OK, or a failure of
 * ul_metrics_compute. Nullable: err. */
ulStatus ulb_levels_combine(const ulParams* p, const ulResult* r0, const ulResult* r1,
                            const ulResult* r2, double tol, ulResult* out, ulbCombination* c,
                            char* err, size_t err_sz);

/* The largest of c's estimates. */
double ulb_combination_worst(const ulbCombination* c);

#ifdef __cplusplus
}
#endif

#endif /* UL_BULLET_LEVELS_H */
