/* Metrics from two ledger samples, shared by every engine (paper eqs 2.11-2.20).
 *   D = (com_b - com_a) . heading (signed), speed = D / dt, Ed = friction + damping
 *   dissipation, COT = Ed / (M D), power = Ed / dt, energy per cycle = Ed / cycles.
 *   COT_min = E_min / (M D) with E_min the energy to tow the straight body along its
 *   axis at the same mean speed |v| for dt: dry M g mu_t |v| dt (eq 2.18), viscous
 *   C_t v^2 L dt (eq 2.17), hybrid the sum. For D > 0 this is eqs 2.19-2.20; for a
 *   reversed run COT and COT_min are both negative, so efficiency = COT_min / COT
 *   = E_min / Ed (eq 2.16) stays the quasi-propulsive efficiency, >= 0.
 */
#include <math.h>

#include "internal.h"

ulStatus ul_metrics_compute(const ulParams* p, const ulSample* a, const ulSample* b, ulMetrics* out,
                            char* err, size_t err_sz) {
  const double dt = b->t - a->t;
  if (!(dt > 0.0)) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "measuring window must have t1 > t0 (got %g, %g)", a->t,
                   b->t);
  }
  const double hx = cos(p->phase), hy = sin(p->phase);
  const double dx = b->com[0] - a->com[0], dy = b->com[1] - a->com[1];
  ulMetrics m;
  m.t0 = a->t;
  m.t1 = b->t;
  m.duration = dt;
  m.cycles = dt * p->omega / (2.0 * UL_PI);
  m.distance = dx * hx + dy * hy;
  m.lateral = -dx * hy + dy * hx;
  m.speed = m.distance / dt;
  m.work = b->work - a->work;
  m.diss_friction = b->diss_friction - a->diss_friction;
  m.diss_damping = b->diss_damping - a->diss_damping;
  m.dissipated = m.diss_friction + m.diss_damping;
  m.delta_u = b->energy - a->energy;
  m.residual = fabs(m.work - m.dissipated - m.delta_u) / fabs(m.work);
  m.cot = m.dissipated / (p->mass * m.distance);
  double e_min = 0.0;
  const double v = m.speed;
  if (p->env != UL_ENV_VISCOUS) e_min += p->mass * p->gravity * p->mu_t * fabs(v) * dt;
  if (p->env != UL_ENV_DRY) e_min += p->c_t * v * v * p->length * dt;
  m.cot_min = e_min / (p->mass * m.distance);
  m.efficiency = e_min / m.dissipated;
  m.power = m.dissipated / dt;
  m.energy_per_cycle = m.dissipated / m.cycles;
  m.mode = (m.distance >= 0.0) ? UL_MODE_UNDULATION : UL_MODE_REVERSED;
  *out = m;
  return UL_OK;
}
