/* undulab core: the integrators, for engines that integrate their own dynamics with the
 * native model's methods (the Bullet twin's `bullet.stepper = core`).
 *
 * ul_integrate advances y' = f(t, y) with the method of ulIntegratorState.method (DOPRI5,
 * DOP853, RODAS4 with a finite-difference Jacobian, ROS34PW2 with a W the problem
 * supplies), error control per component against rtol max(|y_i|, scale_i) + atol_i, and
 * optional event location and handling (the exact Coulomb law). Everything here is what
 * the native model itself runs (core/integrate.c); core/sim.c shows how it is set up.
 */
#ifndef UL_ODE_H
#define UL_ODE_H

#include <stddef.h>

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif


/* The problem an integrator advances: y' = f(t, y) with n components, the last n_int of
 * which are accumulated integrals (the ledger: their error is measured against the
 * step's increment, and nothing depends on them). */
typedef struct ulOde {
  int n, n_int;
  void* ctx;
  ulStatus (*f)(void* ctx, double t, const double* y, double* ydot);
  /* W-methods: factor the structured W at (t, y) for the shift 1/(h gamma)... */
  ulStatus (*w_prepare)(void* ctx, double t, const double* y, const double* f0, double hg);
  /* ... and solve (I/hg - W) x = r in place (x = r on entry) */
  ulStatus (*w_solve)(void* ctx, double* x);
  /* After each accepted step: the step is y0 -> y1 over [t0, t0 + h] with f0 = f(t0, y0)
     and f1 = f(t1, y1); returns the fraction theta in (0, 1] of the step at which the
     first event occurs (> 1: none). Nullable. */
  ulStatus (*event_find)(void* ctx, double t0, double h, const double* y0, const double* f0,
                         const double* y1, const double* f1, double* theta);
  /* At an event at time t (the step has been retaken to land on it): switch the mode,
     adjust y in place. Nullable when event_find is. */
  ulStatus (*event_apply)(void* ctx, double t, double* y, char* err, size_t err_sz);
  /* After every accepted step (blow-up checks, stick times). Nullable. */
  ulStatus (*accepted)(void* ctx, double t0, double h, const double* y, char* err, size_t err_sz);
} ulOde;

#define UL_MAX_Y (2 * UL_MAX_Q + 3)

/* Integrator state: tolerances, step size, counters, workspace (no allocation per step). */
typedef struct ulIntegratorState {
  ulIntegrator method;
  double rtol;
  double atol[UL_MAX_Y];      /* absolute tolerance per component */
  double scale[UL_MAX_Y];     /* natural magnitude of each state component: its error is measured
                                 against rtol max(|y|, scale); a negative scale: against rtol
                                 |scale| alone (a position that only matters relative to others) */
  int rate_of[UL_MAX_Y];      /* j + 1 if component i is the rate of component j (0: none) */
  int ledger_free;            /* 1: the ledger (the last n_int components) is integrated with
                                 the step's stages but left out of the error norm, so that the
                                 state alone sets the step (auto's rodas4 under the tanh law:
                                 sim.c, method_ledger_free) */
  double rate_tau;            /* s, > 0: every rate relaxes within rate_tau (a viscous medium);
                                 a rate's error then counts by the displacement e_i rate_tau
                                 it causes before it has died out, against j's tolerance,
                                 where that is the less strict (integrate.c, comp_tol); 0: no */
  double fd_scale[UL_MAX_Y];  /* rodas4: magnitude used for finite-difference increments */
  int fd_skip[UL_MAX_Y];      /* rodas4: 1 if f does not depend on this component */
  double fd_time_scale;       /* rodas4: time scale of the explicit time dependence, s */
  int fd_central;             /* rodas4: central differences for the Jacobian. The inertialess
                                 model needs them: its ledger rows are quadratic in velocities
                                 that depend stiffly on the positions (b psi'^2 with
                                 d psi' / d theta ~ k / (c l^3)), and a forward difference errs
                                 there by b (d psi'/d theta)^2 d, orders of magnitude more than
                                 the derivative itself where psi' is near 0 */
  double h;                   /* next step size to try, s */
  double h_max, h_min;        /* s */
  double err_prev;            /* error norm of the last accepted step (PI controller) */
  long max_steps;
  int have_f0;                /* f0 holds f(t, y) of the current state */
  double f0[UL_MAX_Y];
  double* jac;                /* rodas4: n x n Jacobian (owned, allocated on first use) */
  double* lu;                 /* rodas4: factored matrix (owned) */
  int* piv;                   /* rodas4 */
  ulRunStats stats;
} ulIntegratorState;

void ul_integrator_init(ulIntegratorState* w);
void ul_integrator_destroy(ulIntegratorState* w);
/* Integrates from *t to exactly t_end. */
ulStatus ul_integrate(ulIntegratorState* w, const ulOde* ode, double* t, double* y, double t_end,
                      char* err, size_t err_sz);

/* The settings the native model integrates a body of p with (core/sim.c): absolute
 * tolerances in natural scales, relative ones against the body's own, finite-difference
 * scales that resolve the tanh law's width, the viscous rate relaxation, the first and
 * largest steps and the step budget, for the state (u1, u2, theta_1 .. theta_{N-1}), their
 * rates if inertia, then the ledger (work, friction and damper dissipation). rtol is
 * p->rtol and the method is left as ul_integrator_init makes it: set both after. */
void ul_integrator_setup_body(ulIntegratorState* w, const ulParams* p, int inertia);

/* Sets method and the settings that go with it under p: the tolerance (ul_method_rtol)
 * and whether the ledger leaves the error norm (auto's RODAS4 under the tanh law). */
void ul_integrator_set_method(ulIntegratorState* w, const ulParams* p, ulIntegrator method);

/* The native model's structured W of ROS34PW2 (core/sim.c) for a simulation s of the body
 * (ul_sim_make, with inertia): the inertia, h gamma times the derivatives of the smooth
 * laws' forces and of the dampers, (h gamma)^2 times the joint springs (with sticking
 * components of the exact law, restricted to their tangent space; make s without them),
 * factored in O(N) at (t, y) in the native state layout for the shift hg = h gamma, and
 * the solve of ulOde.w_solve with it. For an engine that integrates the same body's
 * equations with its own dynamics in another layout: a W-method keeps its order with any
 * W, and the structured one keeps the stiff modes stable. UL_ERR_ARG without inertia. */
ulStatus ul_sim_w_prepare(ulSim* s, double t, const double* y, double hg);
ulStatus ul_sim_w_solve(ulSim* s, double* x);

/* Cubic Hermite interpolation of the step y0 -> y1 (f0, f1 the derivatives) at theta: the
 * interpolant events are located on (core/integrate.c). */
void ul_hermite(int n, double h, const double* y0, const double* f0, const double* y1,
                const double* f1, double theta, double* out);

/* The exact Coulomb law's event rules (core/sim.c): UL_ZENO_N events within UL_ZENO_SPAN
 * periods end a run (accumulating events, Zeno); a sticking force within UL_BOUND_TOL of
 * its bound is at it. */
#define UL_ZENO_N 32
#define UL_ZENO_SPAN 1e-7
#define UL_BOUND_TOL 1e-6
/* The speed below which a friction component of a body of p counts as at rest at the
 * relative tolerance rtol, m/s: twice the error the integrator allows a link-tip velocity. */
double ul_coulomb_rest_speed(const ulParams* p, double rtol);

/* An event function's value *g at (t, y) (y on a step's interpolant). */
typedef ulStatus (*ulEventFn)(void* ctx, double t, const double* y, double* g);
/* The Illinois iteration for the root of g on the step y0 -> y1 over [t0, t0 + h] (its
 * Hermite interpolant) between the fractions a and b, g(a) = ga > 0 >= g(b) = gb, to 1e-13
 * of the step or 60 iterations: *root is the end b of the final bracket, where the event
 * has happened (core/integrate.c). */
ulStatus ul_event_root(int n, double t0, double h, const double* y0, const double* f0, const double* y1,
                       const double* f1, ulEventFn g, void* ctx, double a, double ga, double b, double gb,
                       double* root);

/* ---- the exact Coulomb law's dense helpers (core/contact.c): the stick/slip decisions of
 * an engine that integrates the law with its own dynamics (the Bullet twin's contact
 * mode with bullet.stepper = core) ------------------------------------------------------ */

int ul_chol(int n, double* a);                       /* in place, lower; 0 if not SPD */
void ul_chol_solve(int n, const double* a, double* b);
void ul_regularise(int n, double* a);                /* a += 1e-12 max(diag) I */
/* Cholesky of a in place, exact if it is well conditioned (pivot ratio above 1e-5):
 * returns 1; else of the regularised a: returns 2; 0 if even that fails. work (n*n) keeps
 * the original matrix for ul_chol_safe_solve. */
int ul_chol_safe(int n, double* a, double* work);
/* Solves with the factor l of ul_chol_safe (how = its return value; a = the original
 * matrix): regularised systems are refined to the least-norm exact solution. */
void ul_chol_safe_solve(int n, const double* l, const double* a, int how, double* b);
/* min 1/2 z^T A z + b^T z over |z_i| <= bound_i (A n x n SPD, row-major); state[i] = -1, 0,
 * +1 for z at -bound, inside, at +bound. work: n*n doubles. 1 on success, 0 if A is not
 * positive definite or the iteration did not end (an undecidable mode). */
int ul_boxqp(int n, const double* a, const double* b, const double* bound, double* z, int* state,
             double* work);

#ifdef __cplusplus
}
#endif

#endif /* UL_ODE_H */
