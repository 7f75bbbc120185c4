/* The protocol runner: whole runs of any engine through a ulStepper.
 *
 * Protocols: the window protocol (measure over [t_start, t_end] of a run from rest)
 * and the periodic-steady-state protocol (integrate cycle by cycle until the per-cycle
 * speed and power change by less than periodic_tol between consecutive cycles, twice
 * in a row, then measure the next periodic_cycles cycles). Trajectory samples are
 * taken every sample_dt by landing the engine exactly on the sample times (no
 * interpolation). Every sample the runner takes passes ul_sample_check, so every
 * engine's blow-up detection uses the same rules. ul_run is this runner over the
 * native model's stepper.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

typedef struct Runner {
  const ulParams* p;
  const ulStepper* st;
  ulTrajectory* traj;
  double sample_dt;
  long next_k;          /* index of the next trajectory sample time */
  ulProgressFn progress;
  void* user;
  double t_now;         /* time of the last advance, s */
  double t_final;       /* for progress reports */
  double last_report;   /* simulated time of the last progress call */
  double u0, e_scale;   /* J: U at t = 0, the energy scale of the checks */
} Runner;

/* Samples the engine and checks the sample. */
static ulStatus take(Runner* r, ulSample* smp, char* err, size_t err_sz) {
  r->st->sample(r->st->self, smp);
  return ul_sample_check(r->p, smp, r->u0, r->e_scale, r->st->balance_tol, r->st->label, err, err_sz);
}

static ulStatus push(Runner* r, char* err, size_t err_sz) {
  ulSample smp;
  ulStatus st = take(r, &smp, err, err_sz);
  if (st != UL_OK || !r->traj) return st;
  if (ul_trajectory_push(r->traj, &smp) != UL_OK) {
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory storing the trajectory");
  }
  return UL_OK;
}

static ulStatus step_to(Runner* r, double t, char* err, size_t err_sz) {
  ulStatus st = r->st->advance(r->st->self, t, err, err_sz);
  if (st == UL_OK) r->t_now = t;
  return st;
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
      if ((st = step_to(r, to, err, err_sz)) != UL_OK) return st;
      if ((st = push(r, err, err_sz)) != UL_OK) return st;
      r->next_k++;
    }
  }
  if ((st = step_to(r, t_target, err, err_sz)) != UL_OK) return st;
  if (r->progress && t_target - r->last_report >= 2.0 * UL_PI / r->p->omega) {
    r->progress(t_target, r->t_final, r->user);
    r->last_report = t_target;
  }
  return UL_OK;
}

/* Advances in chunks of at most one cycle, so that progress is reported and the
 * state is checked at least once a cycle. */
static ulStatus advance_chunked(Runner* r, double t_target, char* err, size_t err_sz) {
  const double period = 2.0 * UL_PI / r->p->omega;
  ulStatus st;
  while (r->t_now + period < t_target) {
    if ((st = advance(r, r->t_now + period, err, err_sz)) != UL_OK) return st;
    ulSample smp;
    if (!r->traj && (st = take(r, &smp, err, err_sz)) != UL_OK) return st;
  }
  return advance(r, t_target, err, err_sz);
}

static int settled(double prev, double cur, double tol, double floor) {
  return fabs(cur - prev) <= tol * fmax(fabs(cur), floor);
}

double ul_energy_scale(const ulParams* p) {
  const double v = p->length * p->omega * fabs(p->amplitude);
  double f_scale = 0.0, k_max = 0.0;
  if (p->env != UL_ENV_VISCOUS) f_scale += fmax(p->mu_n, p->mu_t) * p->mass * p->gravity;
  if (p->env != UL_ENV_DRY) f_scale += fmax(p->c_n, p->c_t) * p->length * v;
  for (int j = 0; j < p->nlink - 1; ++j) {
    k_max = fmax(k_max, fmax(p->stiffness[j], p->damping[j] * p->omega));
  }
  return f_scale * p->length * fabs(p->amplitude) + k_max * p->amplitude * p->amplitude +
         p->mass * v * v;
}

ulStatus ul_sample_check(const ulParams* p, const ulSample* s, double u0, double e_scale,
                         double balance_tol, const char* label, char* err, size_t err_sz) {
  const char* pre = (label && label[0]) ? label : "";
  const char* sep = (label && label[0]) ? ": " : "";
  int finite = isfinite(s->t) && isfinite(s->u[0]) && isfinite(s->u[1]) && isfinite(s->com[0]) &&
               isfinite(s->com[1]);
  for (int i = 0; finite && i < p->nlink; ++i) finite = isfinite(s->theta[i]);
  if (!finite) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz, "%s%snon-finite state at t = %.9g s", pre, sep, s->t);
  }
  const double w = s->work, ed = s->diss_friction + s->diss_damping, u = s->energy;
  if (!isfinite(w) || !isfinite(ed) || !isfinite(u)) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz, "%s%snon-finite energy ledger at t = %.9g s", pre,
                   sep, s->t);
  }
  if (u > 1e6 * (e_scale + fabs(w))) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "%s%srunaway energy at t = %.9g s: U = %.3g J against a scale of %.3g J", pre,
                   sep, s->t, u, e_scale);
  }
  const double gap = w - ed - (u - u0);
  const double scale = fabs(w) + fabs(ed) + fabs(u) + fabs(u0) + e_scale;
  if (fabs(gap) > balance_tol * scale) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "%s%senergy balance lost at t = %.9g s: W - Ed - dU = %.3g J against a scale of "
                   "%.3g J (runaway energy or a diverging integration)",
                   pre, sep, s->t, gap, scale);
  }
  return UL_OK;
}

ulStatus ul_run_stepper(const ulParams* p, const ulStepper* stp, ulTrajectory* traj,
                        ulProgressFn progress, void* user, ulResult* out, char* err, size_t err_sz) {
  ulStatus st = ul_params_validate(p, err, err_sz);
  if (st != UL_OK) return st;
  memset(out, 0, sizeof *out);
  Runner r;
  memset(&r, 0, sizeof r);
  r.p = p;
  r.st = stp;
  r.traj = traj;
  r.progress = progress;
  r.user = user;
  const double period = 2.0 * UL_PI / p->omega;
  r.sample_dt = (p->sample_dt > 0.0) ? p->sample_dt : period / 64.0;
  r.e_scale = ul_energy_scale(p);
  ulSample s0;
  stp->sample(stp->self, &s0);
  r.u0 = s0.energy;
  r.t_now = s0.t;
  if (traj) {
    ul_trajectory_init(traj, p->nlink);
    if ((st = push(&r, err, err_sz)) != UL_OK) return st;
    r.next_k = 1;
  }

  if (p->protocol == UL_PROTOCOL_WINDOW) {
    r.t_final = p->t_end;
    if ((st = advance_chunked(&r, p->t_start, err, err_sz)) != UL_OK) return st;
    if ((st = take(&r, &out->start, err, err_sz)) != UL_OK) return st;
    if ((st = advance_chunked(&r, p->t_end, err, err_sz)) != UL_OK) return st;
    if ((st = take(&r, &out->end, err, err_sz)) != UL_OK) return st;
  } else {
    /* Periodic steady state: per-cycle speed v_k and power P_k. */
    const double hx = cos(p->phase), hy = sin(p->phase);
    const double v_floor = 1e-6 * p->length / period; /* below this a speed counts as zero */
    ulSample prev = s0, cur = s0;
    double v_prev = 0.0, p_prev = 0.0;
    int calm = 0, k = 0;
    r.t_final = 20.0 * period;
    for (k = 1; k <= p->max_cycles - p->periodic_cycles; ++k) {
      if ((st = advance(&r, k * period, err, err_sz)) != UL_OK) return st;
      if ((st = take(&r, &cur, err, err_sz)) != UL_OK) return st;
      const double v = ((cur.com[0] - prev.com[0]) * hx + (cur.com[1] - prev.com[1]) * hy) / period;
      const double pw =
          (cur.diss_friction + cur.diss_damping - prev.diss_friction - prev.diss_damping) / period;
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
      const char* pre = (stp->label && stp->label[0]) ? stp->label : "";
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "%s%speriodic protocol: per-cycle speed and power did not settle to "
                     "run.periodic_tol = %g within run.max_cycles = %d cycles (last speed %.6g m/s, "
                     "power %.6g W)",
                     pre, pre[0] ? ", " : "", p->periodic_tol, p->max_cycles, v_prev, p_prev);
    }
    out->settled = 1;
    out->start = cur;
    r.t_final = (k + p->periodic_cycles) * period;
    if ((st = advance(&r, (k + p->periodic_cycles) * period, err, err_sz)) != UL_OK) return st;
    if ((st = take(&r, &out->end, err, err_sz)) != UL_OK) return st;
    out->cycles_run = k + p->periodic_cycles;
  }
  st = ul_metrics_compute(p, &out->start, &out->end, &out->metrics, err, err_sz);
  out->events = out->end.events - out->start.events;
  for (int i = 0; i < p->nlink; ++i) {
    for (int c = 0; c < 2; ++c) {
      out->stick_fraction[i][c] =
          (out->end.stick_time[i][c] - out->start.stick_time[i][c]) / (out->end.t - out->start.t);
    }
  }
  if (stp->stats) stp->stats(stp->self, &out->stats);
  if (progress) progress(r.t_final, r.t_final, user);
  return st;
}

/* ---- the native model as a stepper ---- */

static ulStatus native_advance(void* self, double t, char* err, size_t err_sz) {
  return ul_sim_advance((ulSim*)self, t, err, err_sz);
}

static void native_sample(const void* self, ulSample* out) { ul_sim_sample((const ulSim*)self, out); }

static void native_stats(const void* self, ulRunStats* out) { *out = *ul_sim_stats((const ulSim*)self); }

ulStatus ul_run(const ulParams* p, ulTrajectory* traj, ulProgressFn progress, void* user,
                ulResult* out, char* err, size_t err_sz) {
  ulStatus st = ul_params_validate(p, err, err_sz);
  if (st != UL_OK) return st;
  ulSim* sim = ul_sim_make(p, err, err_sz);
  if (!sim) return UL_ERR_NOMEM;
  /* The native integrator checks the balance after every step (sim.c) at a tolerance
     tied to run.rtol; the runner's check of the samples is the same, per sample. */
  const ulStepper stp = {sim, "", fmax(1e-3, 1e3 * p->rtol), native_advance, native_sample, native_stats};
  st = ul_run_stepper(p, &stp, traj, progress, user, out, err, err_sz);
  ul_sim_free(sim);
  return st;
}
