/* The analytic derivatives behind the implicit integrators, against finite differences.
 *
 * - Each resistance law's Jacobian d(force)/d(velocity) (friction.c) against central
 *   differences of its force, at random velocities (the regularised law also near 0, where
 *   it is stiffest).
 * - The structured W of the Rosenbrock-W method (sim.c): with the body straight and at rest
 *   and the drive switched off, the terms W leaves out (velocity products, the change of the
 *   mass matrix times the acceleration, the dependence of the forces on the links' angles
 *   at nonzero velocity) vanish, so (I/(h gamma) - W)^-1 must
 *   invert (I/(h gamma) - J) for the finite-difference Jacobian J of the whole right-hand
 *   side: W-solve applied to (I/hg - J) e_k gives e_k back, for every direction, in both
 *   media, with inertia and without, for N = 2, 3, 5 and 17.
 * - Away from rest, the part W keeps (inertia, drag, dampers, springs) is checked the same
 *   way against the velocity columns of J, whose leftover is the velocity-product terms.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "ul_test.h"

static double rnd(unsigned* s) {
  *s = *s * 1664525u + 1013904223u;
  return (double)(*s >> 8) / 16777216.0 * 2.0 - 1.0;
}

static void test_law_jacobians(void) {
  unsigned seed = 7u;
  for (int law = 0; law < 3; ++law) {
    ulParams p = ul_params_default();
    p.env = (law == 2) ? UL_ENV_VISCOUS : UL_ENV_DRY;
    p.friction_law = (law == 1) ? UL_FRICTION_TANH : UL_FRICTION_COULOMB;
    if (law == 0) continue; /* the exact law has no derivative (set-valued) */
    double worst = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
      const double scale = (trial % 2) ? 3.0 * p.friction_eps : 0.5;
      double v[3] = {scale * rnd(&seed), scale * rnd(&seed), 5.0 * rnd(&seed)};
      double j[3][3], f0[3];
      ul_link_smooth_jacobian(&p, 0.1, 0.2, v, j);
      ul_link_smooth_force(&p, 0.1, 0.2, v, f0);
      for (int c = 0; c < 3; ++c) {
        const double d = 1e-6 * fmax(fabs(v[c]), (law == 1) ? p.friction_eps : 1.0);
        double vp[3] = {v[0], v[1], v[2]}, vm[3] = {v[0], v[1], v[2]}, fp[3], fm[3];
        vp[c] += d;
        vm[c] -= d;
        ul_link_smooth_force(&p, 0.1, 0.2, vp, fp);
        ul_link_smooth_force(&p, 0.1, 0.2, vm, fm);
        for (int r = 0; r < 3; ++r) {
          const double fd = (fp[r] - fm[r]) / (2.0 * d);
          /* against the largest the entries can be (at v = 0 for the regularised law) */
          const double sc = (law == 1) ? p.mu_n * 0.1 * p.gravity / p.friction_eps
                                       : p.c_n * 0.2;
          worst = fmax(worst, fabs(fd - j[r][c]) / sc);
        }
      }
    }
    printf("    %s: largest |J - J_fd| / max|J| = %.2g\n", law == 1 ? "tanh" : "viscous", worst);
    UL_CHECK(worst < 1e-6);
  }
}

/* (I/hg - J) e_k through the W-solve, for the finite-difference J of the full problem. */
static double w_inverse_error(ulSim* s, double t, double hg, int first_col, int last_col) {
  const ulOde* o = ul_sim_ode(s);
  double* y = ul_sim_y(s);
  const int n = o->n, ns = n - o->n_int;
  static double J[UL_MAX_Y][UL_MAX_Y];
  double f0[UL_MAX_Y], yt[UL_MAX_Y], fp[UL_MAX_Y], fm[UL_MAX_Y];
  UL_CHECK(o->f(o->ctx, t, y, f0) == UL_OK);
  for (int j = 0; j < ns; ++j) {
    memcpy(yt, y, sizeof(double) * n);
    /* velocities near 0 vary the regularised friction on the scale eps = 1e-4 m/s */
    const double d = (j >= ns / 2 && ns > 2) ? 1e-9 : 1e-6 * fmax(1.0, fabs(y[j]));
    yt[j] = y[j] + d;
    o->f(o->ctx, t, yt, fp);
    yt[j] = y[j] - d;
    o->f(o->ctx, t, yt, fm);
    for (int i = 0; i < n; ++i) J[i][j] = (fp[i] - fm[i]) / (2.0 * d);
  }
  UL_CHECK(o->w_prepare(o->ctx, t, y, f0, hg) == UL_OK);
  double worst = 0.0;
  for (int k = first_col; k <= last_col; ++k) {
    double x[UL_MAX_Y];
    for (int i = 0; i < n; ++i) {
      double acc = (i == k) ? 1.0 / hg : 0.0;
      if (i < ns) acc -= J[i][k]; /* the ledger rows of W are zero (a W-method) */
      x[i] = acc;
    }
    UL_CHECK(o->w_solve(o->ctx, x) == UL_OK);
    for (int i = 0; i < ns; ++i) worst = fmax(worst, fabs(x[i] - (i == k ? 1.0 : 0.0)));
  }
  return worst;
}

static ulParams still(int n, ulEnvKind env, int inertia) {
  ulParams p = ul_params_default();
  p.nlink = n;
  p.env = env;
  p.inertia = inertia;
  p.amplitude = 1e-12; /* the drive off: nothing moves */
  p.omega = 1.0;
  for (int j = 0; j < n - 1; ++j) {
    p.stiffness[j] = 0.5 + 0.1 * j;
    p.damping[j] = 0.05 + 0.02 * j;
  }
  return p;
}

static void test_structured_w_at_rest(void) {
  const int ns[] = {2, 3, 5, 17};
  for (size_t a = 0; a < sizeof ns / sizeof ns[0]; ++a) {
    for (int mode = 0; mode < 3; ++mode) {
      const ulEnvKind env = (mode == 0) ? UL_ENV_DRY : UL_ENV_VISCOUS;
      const int inertia = (mode != 2);
      ulParams p = still(ns[a], env, inertia);
      if (env == UL_ENV_DRY) p.friction_law = UL_FRICTION_TANH; /* smooth and stiffest at rest */
      char err[256];
      ulSim* s = ul_sim_make(&p, err, sizeof err);
      UL_CHECK(s != NULL);
      if (!s) continue;
      const int nq = ns[a] + 1, nstate = inertia ? 2 * nq : nq;
      double worst = 0.0;
      for (int e = 0; e < 3; ++e) {
        const double hg = pow(10.0, -5.0 + 2.0 * e); /* 1e-5, 1e-3, 1e-1 s */
        /* positions u do not matter (translation invariance): from theta on */
        worst = fmax(worst, w_inverse_error(s, 0.0, hg, 2, nstate - 1));
      }
      printf("    N = %d, %s%s: largest error of W^-1 (I/hg - J) e_k = %.2g\n", ns[a],
             env == UL_ENV_DRY ? "dry (tanh)" : "viscous", inertia ? "" : ", inertialess", worst);
      UL_CHECK(worst < 1e-5);
      ul_sim_free(s);
    }
  }
}

static void test_structured_w_velocity_columns(void) {
  /* away from rest: the velocity columns (inertia, drag, dampers) are in W; what is left
     is the velocity-product terms, of the order of the rates times h gamma */
  ulParams p = ul_params_default();
  p.env = UL_ENV_VISCOUS;
  char err[256];
  ulSim* s = ul_sim_make(&p, err, sizeof err);
  UL_CHECK(s != NULL);
  if (!s) return;
  UL_CHECK(ul_sim_advance(s, 0.37, err, sizeof err) == UL_OK);
  const int nq = p.nlink + 1;
  for (int e = 0; e < 3; ++e) {
    const double hg = pow(10.0, -5.0 + e);
    const double worst = w_inverse_error(s, 0.37, hg, nq + 2, 2 * nq - 1);
    const double bound = 50.0 * hg * p.omega; /* rates ~ a omega, products ~ their size * h */
    printf("    velocity columns, h gamma = %g s: error %.2g (bound %.2g)\n", hg, worst, bound);
    UL_CHECK(worst < bound);
  }
  ul_sim_free(s);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_law_jacobians);
  UL_RUN(test_structured_w_at_rest);
  UL_RUN(test_structured_w_velocity_columns);
  return ul_test_finish();
}
