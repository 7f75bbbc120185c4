/* A simulation of the reduced model: state y = (q, qd, ledger) integrated by an
 * error-controlled method, with blow-up detection after every accepted step.
 * The ledger holds the actuator work W (eq 2.12), the energy dissipated by the
 * environment and by joint damping; U = T + V is computed from the state, so the
 * balance W - Ed - dU (eq 2.14) checks the integration itself.
 *
 * Note on eq 2.11: the paper sums the dissipated power over the N+1 free
 * coordinates only, but the environment and the joint damper also act on the
 * prescribed coordinate theta_N; that power is part of what the actuator pays
 * for. The ledger therefore sums the dissipation over the whole body, which is
 * what makes W = Ed + dU close (README.md, "Energy balance").
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

struct ulSim {
  ulParams p;
  int nq;                 /* N + 1 */
  double t;               /* s */
  double y[UL_MAX_Y];     /* q, qd, W, E_friction, E_damping */
  double u0;              /* U at t = 0, J */
  double e_scale;         /* characteristic energy of one cycle, J */
  ulIntegratorWork w;
};

static ulStatus rhs(double t, const double* y, double* ydot, void* ctx) {
  const ulSim* s = (const ulSim*)ctx;
  const int nq = s->nq;
  ulDynamics d;
  ulStatus st = ul_dynamics_eval(&s->p, t, y, y + nq, &d);
  if (st != UL_OK) return st;
  memcpy(ydot, y + nq, sizeof(double) * nq);
  memcpy(ydot + nq, d.qdd, sizeof(double) * nq);
  ydot[2 * nq + 0] = d.p_actuator;
  ydot[2 * nq + 1] = d.p_friction;
  ydot[2 * nq + 2] = d.p_damping;
  return UL_OK;
}

/* Blow-up detection: a non-finite state, or an energy balance that has stopped
 * closing (the integrator has lost the solution), or runaway energy. */
static ulStatus check(double t, const double* y, void* ctx, char* err, size_t err_sz) {
  const ulSim* s = (const ulSim*)ctx;
  const int nq = s->nq;
  for (int i = 0; i < 2 * nq + UL_LEDGER_N; ++i) {
    if (!isfinite(y[i])) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz, "non-finite state (component %d) at t = %.9g s", i,
                     t);
    }
  }
  const double u = ul_energy(&s->p, t, y, y + nq);
  const double w = y[2 * nq], ed = y[2 * nq + 1] + y[2 * nq + 2];
  const double gap = fabs(w - ed - (u - s->u0));
  const double scale = fabs(w) + ed + fabs(u) + fabs(s->u0) + s->e_scale;
  if (!isfinite(u) || gap > fmax(1e-3, 1e3 * s->p.rtol) * scale) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "energy balance lost at t = %.9g s: W - Ed - dU = %.3g J against a scale of "
                   "%.3g J (runaway energy or a diverging integration)",
                   t, w - ed - (u - s->u0), scale);
  }
  if (u > 1e6 * (s->e_scale + fabs(w))) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz, "runaway energy at t = %.9g s: U = %.3g J", t, u);
  }
  return UL_OK;
}

ulSim* ul_sim_make(const ulParams* p, char* err, size_t err_sz) {
  if (ul_params_validate(p, err, err_sz) != UL_OK) return NULL;
  ulSim* s = (ulSim*)calloc(1, sizeof *s);
  if (!s) {
    ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory making a simulation");
    return NULL;
  }
  s->p = *p;
  const int n = p->nlink, nq = n + 1;
  s->nq = nq;
  const double l = p->length / n;

  /* Initial state: straight (or as [initial] says) along the heading, COM at the
     origin, free coordinates at rest; link N moves at its prescribed rate. */
  double th[UL_MAX_LINKS], u[2] = {0.0, 0.0}, com[2];
  for (int i = 0; i < n - 1; ++i) th[i] = p->phase + p->init_theta[i];
  ul_drive(p, 0.0, &th[n - 1], NULL, NULL);
  ul_body_com(p, u, th, com);
  s->y[0] = -com[0];
  s->y[1] = -com[1];
  for (int i = 0; i < n - 1; ++i) s->y[2 + i] = th[i];
  s->t = 0.0;
  s->u0 = ul_energy(p, 0.0, s->y, s->y + nq);

  /* Natural scales: link length, 1 rad, l omega, omega, and the energy of one
     cycle (ul_energy_scale, shared with every engine's blow-up checks). */
  s->e_scale = ul_energy_scale(p);

  ulIntegratorWork* w = &s->w;
  memset(w, 0, sizeof *w);
  w->method = p->integrator;
  w->n = 2 * nq + UL_LEDGER_N;
  w->n_stiff = 2 * nq;
  w->first_increment = 2 * nq;
  w->rtol = p->rtol;
  for (int i = 0; i < nq; ++i) {
    const double pos = (i < 2) ? l : 1.0, vel = (i < 2) ? l * p->omega : p->omega;
    w->atol[i] = p->atol * pos;
    w->atol[nq + i] = p->atol * vel;
    w->fd_scale[i] = pos;
    /* Dry friction varies on the scale friction_eps (m/s; per unit link length for
       angular rates): finite differences must resolve it. */
    const double eps_v = (i < 2) ? p->friction_eps : p->friction_eps / l;
    w->fd_scale[nq + i] = (p->env == UL_ENV_VISCOUS) ? vel : fmin(vel, eps_v);
  }
  /* The model is translation invariant: nothing depends on (u1, u2) themselves. */
  w->fd_skip[0] = w->fd_skip[1] = 1;
  for (int i = 0; i < UL_LEDGER_N; ++i) {
    w->atol[2 * nq + i] = p->atol * s->e_scale;
    w->fd_scale[2 * nq + i] = s->e_scale;
  }
  const double period = 2.0 * UL_PI / p->omega;
  /* The drive moves link N's velocity by friction_eps in about this time. */
  w->fd_time_scale = period;
  if (p->env != UL_ENV_VISCOUS) {
    w->fd_time_scale = fmin(period, p->friction_eps / (l * fabs(p->amplitude) * p->omega * p->omega));
  }
  w->h = 1e-4 * period;
  w->h_max = period / 8.0;
  w->h_min = 1e-14 * period;
  w->max_steps = p->max_steps;
  return s;
}

void ul_sim_free(ulSim* s) { free(s); }

ulStatus ul_sim_advance(ulSim* s, double t_target, char* err, size_t err_sz) {
  if (!(t_target >= s->t)) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "cannot advance backwards from t = %g to %g s", s->t,
                   t_target);
  }
  return ul_integrate(&s->w, rhs, check, s, &s->t, s->y, t_target, err, err_sz);
}

double ul_sim_time(const ulSim* s) { return s->t; }

const ulRunStats* ul_sim_stats(const ulSim* s) { return &s->w.stats; }

void ul_sim_state(const ulSim* s, double* q, double* qd) {
  memcpy(q, s->y, sizeof(double) * s->nq);
  memcpy(qd, s->y + s->nq, sizeof(double) * s->nq);
}

void ul_sim_sample(const ulSim* s, ulSample* out) {
  const ulParams* p = &s->p;
  const int n = p->nlink, nq = s->nq;
  memset(out, 0, sizeof *out);
  out->t = s->t;
  out->u[0] = s->y[0];
  out->u[1] = s->y[1];
  for (int i = 0; i < n - 1; ++i) out->theta[i] = s->y[2 + i];
  ul_drive(p, s->t, &out->theta[n - 1], NULL, NULL);
  ul_body_com(p, out->u, out->theta, out->com);
  out->work = s->y[2 * nq];
  out->diss_friction = s->y[2 * nq + 1];
  out->diss_damping = s->y[2 * nq + 2];
  out->energy = ul_energy(p, s->t, s->y, s->y + nq);
}
