/* Whole runs: the window protocol (measure over [t_start, t_end] of a run from
 * rest) and the periodic-steady-state protocol (integrate cycle by cycle until the
 * per-cycle speed and power change by less than periodic_tol between consecutive
 * cycles, twice in a row, then measure the next periodic_cycles cycles).
 * Trajectory samples are taken every sample_dt by landing the integrator exactly
 * on the sample times (no interpolation). */
#include <math.h>
#include <string.h>

#include "internal.h"

typedef struct Runner {
  const ulParams* p;
  ulSim* sim;
  ulTrajectory* traj;
  double sample_dt;
  long next_k;          /* index of the next trajectory sample time */
  ulProgressFn progress;
  void* user;
  double t_final;       /* for progress reports */
  double last_report;   /* simulated time of the last progress call */
} Runner;

static ulStatus push(Runner* r) {
  if (!r->traj) return UL_OK;
  ulSample smp;
  ul_sim_sample(r->sim, &smp);
  return ul_trajectory_push(r->traj, &smp);
}

/* Advances to t_target, taking the trajectory samples that fall on the way. */
static ulStatus advance(Runner* r, double t_target, char* err, size_t err_sz) {
  ulStatus st;
  const double snap = 1e-9 * r->sample_dt; /* a sample time this close to the target is the target */
  if (r->traj) {
    for (;;) {
      const double ts = (double)r->next_k * r->sample_dt;
      if (ts > t_target + snap) break;
      const double to = (fabs(ts - t_target) <= snap) ? t_target : ts;
      if ((st = ul_sim_advance(r->sim, to, err, err_sz)) != UL_OK) return st;
      if ((st = push(r)) != UL_OK) return ul_fail(st, err, err_sz, "out of memory storing the trajectory");
      r->next_k++;
    }
  }
  if ((st = ul_sim_advance(r->sim, t_target, err, err_sz)) != UL_OK) return st;
  if (r->progress && t_target - r->last_report >= 2.0 * UL_PI / r->p->omega) {
    r->progress(t_target, r->t_final, r->user);
    r->last_report = t_target;
  }
  return UL_OK;
}

/* Advances in chunks of at most one cycle so that progress is reported. */
static ulStatus advance_chunked(Runner* r, double t_target, char* err, size_t err_sz) {
  const double period = 2.0 * UL_PI / r->p->omega;
  ulStatus st;
  while (ul_sim_time(r->sim) + period < t_target) {
    if ((st = advance(r, ul_sim_time(r->sim) + period, err, err_sz)) != UL_OK) return st;
  }
  return advance(r, t_target, err, err_sz);
}

static int settled(double prev, double cur, double tol, double floor) {
  return fabs(cur - prev) <= tol * fmax(fabs(cur), floor);
}

ulStatus ul_run(const ulParams* p, ulTrajectory* traj, ulProgressFn progress, void* user,
                ulResult* out, char* err, size_t err_sz) {
  ulStatus st = ul_params_validate(p, err, err_sz);
  if (st != UL_OK) return st;
  memset(out, 0, sizeof *out);
  Runner r;
  memset(&r, 0, sizeof r);
  r.p = p;
  r.traj = traj;
  r.progress = progress;
  r.user = user;
  const double period = 2.0 * UL_PI / p->omega;
  r.sample_dt = (p->sample_dt > 0.0) ? p->sample_dt : period / 64.0;
  r.sim = ul_sim_make(p, err, err_sz);
  if (!r.sim) return UL_ERR_NOMEM;
  if (traj) {
    ul_trajectory_init(traj, p->nlink);
    if ((st = push(&r)) != UL_OK) {
      st = ul_fail(st, err, err_sz, "out of memory storing the trajectory");
      goto done;
    }
    r.next_k = 1;
  }

  if (p->protocol == UL_PROTOCOL_WINDOW) {
    r.t_final = p->t_end;
    if ((st = advance_chunked(&r, p->t_start, err, err_sz)) != UL_OK) goto done;
    ul_sim_sample(r.sim, &out->start);
    if ((st = advance_chunked(&r, p->t_end, err, err_sz)) != UL_OK) goto done;
    ul_sim_sample(r.sim, &out->end);
  } else {
    /* Periodic steady state: per-cycle speed v_k and power P_k. */
    const double hx = cos(p->phase), hy = sin(p->phase);
    const double v_floor = 1e-6 * p->length / period; /* below this a speed counts as zero */
    ulSample prev, cur;
    ul_sim_sample(r.sim, &prev);
    double v_prev = 0.0, p_prev = 0.0;
    int calm = 0, k = 0;
    r.t_final = 20.0 * period;
    for (k = 1; k <= p->max_cycles - p->periodic_cycles; ++k) {
      if ((st = advance(&r, k * period, err, err_sz)) != UL_OK) goto done;
      ul_sim_sample(r.sim, &cur);
      const double v = ((cur.com[0] - prev.com[0]) * hx + (cur.com[1] - prev.com[1]) * hy) / period;
      const double pw = (cur.diss_friction + cur.diss_damping - prev.diss_friction - prev.diss_damping) / period;
      if (k > 1 && settled(v_prev, v, p->periodic_tol, v_floor) &&
          settled(p_prev, pw, p->periodic_tol, 0.0)) {
        calm++;
      } else {
        calm = 0;
      }
      v_prev = v;
      p_prev = pw;
      prev = cur;
      if (calm >= 2) break;
      if (r.t_final < (k + p->periodic_cycles + 2) * period) r.t_final = 2.0 * r.t_final;
    }
    if (calm < 2) {
      st = ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "periodic protocol: per-cycle speed and power did not settle to run.periodic_tol = "
                   "%g within run.max_cycles = %d cycles (last speed %.6g m/s, power %.6g W)",
                   p->periodic_tol, p->max_cycles, v_prev, p_prev);
      goto done;
    }
    out->settled = 1;
    out->start = cur;
    r.t_final = (k + p->periodic_cycles) * period;
    if ((st = advance(&r, (k + p->periodic_cycles) * period, err, err_sz)) != UL_OK) goto done;
    ul_sim_sample(r.sim, &out->end);
    out->cycles_run = k + p->periodic_cycles;
  }
  st = ul_metrics_compute(p, &out->start, &out->end, &out->metrics, err, err_sz);
  out->stats = *ul_sim_stats(r.sim);
  if (progress) progress(r.t_final, r.t_final, user);
done:
  ul_sim_free(r.sim);
  return st;
}
