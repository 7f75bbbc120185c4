/* Small dense linear algebra for the exact Coulomb law: the Cholesky factorisation of the
 * (regularised) Delassus matrices and the box-constrained quadratic programme that decides
 * which friction components stick.
 *
 * Stick/slip as a box QP. For the components Z whose velocity is zero, with A the
 * Delassus matrix (A_cd = response of component c's acceleration to a unit friction force
 * on component d: G M^-1 G^T, symmetric positive semi-definite) and b their accelerations
 * without friction forces, the per-component Coulomb law of eq 2.8 asks for forces z with
 * -mu_c N_c <= z_c <= mu_c N_c and accelerations a = A z + b such that a_c = 0 where z_c is
 * inside the box (the component sticks), a_c >= 0 where z_c = -mu_c N_c (it slips forward:
 * the force opposes it) and a_c <= 0 where z_c = +mu_c N_c. These are exactly the
 * optimality conditions of min 1/2 z^T A z + b^T z over the box, a convex problem; with a
 * positive-definite A (regularised by delta I, delta = 1e-12 of its largest diagonal, which
 * picks the least-norm forces when more components stick than the body has freedoms) the
 * solution is unique, and the primal active-set method below finds it in finitely many
 * steps (Nocedal & Wright, Numerical Optimization, sec. 16.5).
 */
#include <math.h>
#include <string.h>

#include "internal.h"

int ul_chol(int n, double* a) {
  for (int j = 0; j < n; ++j) {
    double d = a[j * n + j];
    for (int k = 0; k < j; ++k) d -= a[j * n + k] * a[j * n + k];
    if (!(d > 0.0)) return 0;
    d = sqrt(d);
    a[j * n + j] = d;
    for (int i = j + 1; i < n; ++i) {
      double s = a[i * n + j];
      for (int k = 0; k < j; ++k) s -= a[i * n + k] * a[j * n + k];
      a[i * n + j] = s / d;
    }
  }
  return 1;
}

void ul_chol_solve(int n, const double* a, double* b) {
  for (int i = 0; i < n; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= a[i * n + k] * b[k];
    b[i] = s / a[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= a[k * n + i] * b[k];
    b[i] = s / a[i * n + i];
  }
}

int ul_chol_safe(int n, double* a, double* work) {
  /* exact when the matrix is comfortably positive definite (the common case), else
     regularised; work keeps the matrix for ul_chol_safe_solve's refinement */
  memcpy(work, a, sizeof(double) * (size_t)n * (size_t)n);
  if (ul_chol(n, a)) {
    double dmin = INFINITY, dmax = 0.0;
    for (int i = 0; i < n; ++i) {
      dmin = fmin(dmin, a[i * n + i]);
      dmax = fmax(dmax, a[i * n + i]);
    }
    if (dmin * dmin > 1e-10 * dmax * dmax) return 1;
  }
  memcpy(a, work, sizeof(double) * (size_t)n * (size_t)n);
  ul_regularise(n, a);
  return ul_chol(n, a) ? 2 : 0;
}

void ul_chol_safe_solve(int n, const double* l, const double* a, int how, double* b) {
  double rhs[2 * UL_MAX_LINKS], r[2 * UL_MAX_LINKS];
  memcpy(rhs, b, sizeof(double) * (size_t)n);
  ul_chol_solve(n, l, b);
  /* regularised: iterated Tikhonov refinement towards the least-norm exact solution, so
     that a consistent system (more sticking components than freedoms) is solved to
     round-off (without it the sticking velocities would drift by delta / lambda) */
  for (int it = 0; how == 2 && it < 3; ++it) {
    for (int i = 0; i < n; ++i) {
      double acc = rhs[i];
      for (int j = 0; j < n; ++j) acc -= a[i * n + j] * b[j];
      r[i] = acc;
    }
    ul_chol_solve(n, l, r);
    for (int i = 0; i < n; ++i) b[i] += r[i];
  }
}

void ul_regularise(int n, double* a) {
  double dmax = 0.0;
  for (int i = 0; i < n; ++i) dmax = fmax(dmax, a[i * n + i]);
  const double delta = 1e-12 * dmax;
  for (int i = 0; i < n; ++i) a[i * n + i] += delta;
}

/* Solves A_FF p_F = -g_F over the free indices (state 0) into p (0 elsewhere). */
static int free_step(int n, const double* a, const double* g, const int* state, double* p,
                     double* work) {
  int idx[2 * UL_MAX_LINKS], nf = 0;
  for (int i = 0; i < n; ++i) {
    p[i] = 0.0;
    if (state[i] == 0) idx[nf++] = i;
  }
  if (nf == 0) return 1;
  double rhs[2 * UL_MAX_LINKS];
  for (int r = 0; r < nf; ++r) {
    rhs[r] = -g[idx[r]];
    for (int c = 0; c < nf; ++c) work[r * nf + c] = a[idx[r] * n + idx[c]];
  }
  if (!ul_chol(nf, work)) return 0;
  ul_chol_solve(nf, work, rhs);
  for (int r = 0; r < nf; ++r) p[idx[r]] = rhs[r];
  return 1;
}

int ul_boxqp(int n, const double* a, const double* b, const double* bound, double* z, int* state,
             double* work) {
  /* start at z = 0 (feasible), every index free */
  for (int i = 0; i < n; ++i) {
    z[i] = 0.0;
    state[i] = 0;
  }
  double g[2 * UL_MAX_LINKS], p[2 * UL_MAX_LINKS];
  /* multipliers below this count as zero (round-off), so that no bound cycles */
  double scale = 0.0;
  for (int i = 0; i < n; ++i) scale = fmax(scale, fabs(b[i]) + a[i * n + i] * bound[i]);
  const double tol = 1e-12 * scale;
  for (int iter = 0; iter < 20 * n + 50; ++iter) {
    for (int i = 0; i < n; ++i) {
      double s = b[i];
      for (int j = 0; j < n; ++j) s += a[i * n + j] * z[j];
      g[i] = s;
    }
    if (!free_step(n, a, g, state, p, work)) return 0;
    /* longest feasible fraction of the step, and the index that blocks it */
    double alpha = 1.0;
    int block = -1;
    for (int i = 0; i < n; ++i) {
      if (state[i] != 0 || p[i] == 0.0) continue;
      const double lim = (p[i] > 0.0) ? (bound[i] - z[i]) / p[i] : (-bound[i] - z[i]) / p[i];
      if (lim < alpha) {
        alpha = fmax(lim, 0.0);
        block = i;
      }
    }
    for (int i = 0; i < n; ++i) z[i] += alpha * p[i];
    if (block >= 0) {
      state[block] = (p[block] > 0.0) ? 1 : -1;
      z[block] = state[block] * bound[block];
      continue;
    }
    /* a minimiser on the current face: release the bound with the worst multiplier */
    for (int i = 0; i < n; ++i) {
      double s = b[i];
      for (int j = 0; j < n; ++j) s += a[i * n + j] * z[j];
      g[i] = s;
    }
    int worst = -1;
    double wv = tol;
    for (int i = 0; i < n; ++i) {
      /* upper bound active needs g <= 0, lower bound g >= 0 */
      const double viol = (state[i] == 1) ? g[i] : (state[i] == -1) ? -g[i] : 0.0;
      if (viol > wv) {
        wv = viol;
        worst = i;
      }
    }
    if (worst < 0) return 1;
    state[worst] = 0;
  }
  return 0;
}
