/* Error-controlled integrators for y' = f(t, y), without allocation.
 *
 * RODAS4: the stiffly accurate, L-stable Rosenbrock method of order 4 with an
 * embedded order-3 estimate (Hairer & Wanner, Solving ODEs II, 2nd ed., sec. IV.7,
 * coefficients as tabulated there), in the form
 *   (I/(h gamma) - J) k_i = f(t + alpha_i h, y + sum_j a_ij k_j) + sum_j (c_ij/h) k_j
 *                           + h gamma_i df/dt,
 *   y1 = y + sum_i m_i k_i,   error = k_6.
 * J is a forward-difference Jacobian of the first n_stiff components; the others
 * (the ledger) must not feed back into f (their Jacobian columns are zero), which makes
 * the linear systems block triangular. L-stability lets
 * the step grow through the stiff phases of regularised dry friction (sticking
 * contacts) and of short bodies (fast internal modes).
 * DOPRI5: explicit Dormand-Prince 5(4) with FSAL, for cross-checks on non-stiff
 * cases.
 * Both use the mixed error norm sqrt(mean((e_i / (atol_i + rtol max|y_i|))^2)), with
 * |y1_i - y0_i| in place of max|y_i| for accumulated integrals (the energy ledger), so
 * that their error stays a fraction rtol of what each step adds;
 * a safety factor 0.9 and growth limits [0.2, 6], and land exactly on t_end.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "internal.h"

/* ---- RODAS4 coefficients (Hairer & Wanner) ---- */
#define RS 6
static const double kGamma = 0.25;
static const double kAlpha[RS] = {0.0, 0.386, 0.21, 0.63, 1.0, 1.0};
static const double kGammaI[RS] = {0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0};
static const double kA[RS][RS] = {
    {0},
    {1.544},
    {0.9466785280815826, 0.2557011698983284},
    {3.314825187068521, 2.896124015972201, 0.9986419139977817},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0},
};
static const double kC[RS][RS] = {
    {0},
    {-5.6688},
    {-2.430093356833875, -0.2063599157091915},
    {-0.1073529058151375, -9.594562251023355, -20.47028614809616},
    {7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160},
    {8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
     -6.058818238834054},
};
static const double kM[RS] = {1.221224509226641, 6.019134481288629, 12.53708332932087,
                              -0.6878860361058950, 1.0, 1.0};

/* ---- small dense LU with partial pivoting ---- */
static int lu_factor(int n, double (*a)[UL_MAX_Y], int* piv) {
  for (int k = 0; k < n; ++k) {
    int p = k;
    double best = fabs(a[k][k]);
    for (int i = k + 1; i < n; ++i) {
      if (fabs(a[i][k]) > best) {
        best = fabs(a[i][k]);
        p = i;
      }
    }
    if (!(best > 0.0)) return 0;
    piv[k] = p;
    if (p != k) {
      for (int j = 0; j < n; ++j) {
        const double tmp = a[k][j];
        a[k][j] = a[p][j];
        a[p][j] = tmp;
      }
    }
    for (int i = k + 1; i < n; ++i) {
      const double f = a[i][k] / a[k][k];
      a[i][k] = f;
      if (f != 0.0) {
        for (int j = k + 1; j < n; ++j) a[i][j] -= f * a[k][j];
      }
    }
  }
  return 1;
}

/* Solves A x = b with the factors of lu_factor (b in place). The row interchanges
 * are applied to b first, all of them, because the factorisation swapped whole rows
 * of L as it went (LAPACK getrs order); only then the two triangular solves. */
static void lu_solve(int n, double (*a)[UL_MAX_Y], const int* piv, double* b) {
  for (int k = 0; k < n; ++k) {
    if (piv[k] != k) {
      const double tmp = b[k];
      b[k] = b[piv[k]];
      b[piv[k]] = tmp;
    }
  }
  for (int k = 0; k < n; ++k) {
    for (int i = k + 1; i < n; ++i) b[i] -= a[i][k] * b[k];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int j = i + 1; j < n; ++j) s -= a[i][j] * b[j];
    b[i] = s / a[i][i];
  }
}

static double err_norm(const ulIntegratorWork* w, const double* y0, const double* y1, const double* e) {
  double sum = 0.0;
  for (int i = 0; i < w->n; ++i) {
    const double mag = (i < w->first_increment) ? fmax(fabs(y0[i]), fabs(y1[i])) : fabs(y1[i] - y0[i]);
    const double sc = w->atol[i] + w->rtol * mag;
    const double r = e[i] / sc;
    sum += r * r;
  }
  return sqrt(sum / w->n);
}

static int all_finite(int n, const double* v) {
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return 0;
  }
  return 1;
}

/* Forward-difference increment for a variable of size |x| on which f varies over
 * the scale s (for velocities in dry friction: the regularisation width). The
 * truncation error is ~d/s and the round-off error ~eps |x| / d (f sees x rounded
 * to its ulp); d = sqrt(eps max(|x|, s) s) balances the two. For |x| <= s this is
 * the textbook sqrt(eps) s. */
static double fd_increment(double x, double s) {
  return sqrt(DBL_EPSILON * fmax(fabs(x), s) * s);
}

/* One RODAS4 step of size h from (t, y); writes y1 and the error norm. Returns
 * UL_OK, or UL_ERR_NUMERIC when an evaluation failed (the caller shrinks h). */
static ulStatus rodas4_step(ulIntegratorWork* w, ulRhsFn f, void* ctx, double t, const double* y,
                            double h, double* y1, double* errn) {
  const int n = w->n, ns = w->n_stiff;
  double ft[UL_MAX_Y], yt[UL_MAX_Y], k[RS][UL_MAX_Y];
  double jac[UL_MAX_Y][UL_MAX_Y];
  int piv[UL_MAX_Y];
  ulStatus st;
  const double* f0 = w->jac_f0;
  const double* dfdt = w->jac_dfdt;

  /* f, df/dy and df/dt at (t, y): computed once per accepted step, kept for retries. */
  if (!w->jac_valid) {
    double (*jy)[UL_MAX_Y] = w->jac_j;
    if ((st = f(t, y, w->jac_f0, ctx)) != UL_OK) return st;
    w->stats.fevals++;
    /* Jacobian columns by forward differences (fd_increment). */
    for (int i = 0; i < n; ++i) { /* only the n x n block in use (UL_MAX_Y^2 is 38 kB) */
      for (int j = 0; j < n; ++j) jy[i][j] = 0.0;
    }
    memcpy(yt, y, sizeof(double) * n);
    for (int j = 0; j < ns; ++j) {
      if (w->fd_skip[j]) continue;
      const double d = fd_increment(y[j], w->fd_scale[j]);
      yt[j] = y[j] + d;
      const double dj = yt[j] - y[j];
      if ((st = f(t, yt, ft, ctx)) != UL_OK) return st;
      w->stats.fevals++;
      for (int i = 0; i < n; ++i) jy[i][j] = (ft[i] - f0[i]) / dj;
      yt[j] = y[j];
    }
    /* Explicit time dependence (the drive), by a central difference: a one-sided one
       leaves an error in phase with the drive that the embedded estimate cannot see
       (both solutions share df/dt), and it shows up in the energy balance. */
    const double s = w->fd_time_scale;
    const double dt = cbrt(DBL_EPSILON * fmax(fabs(t), s)) * cbrt(s * s);
    const double tp = t + dt, tm = t - dt;
    double fm[UL_MAX_Y];
    if ((st = f(tp, y, ft, ctx)) != UL_OK) return st;
    if ((st = f(tm, y, fm, ctx)) != UL_OK) return st;
    w->stats.fevals += 2;
    for (int i = 0; i < n; ++i) w->jac_dfdt[i] = (ft[i] - fm[i]) / (tp - tm);
    w->stats.jacobians++;
    w->jac_valid = 1;
  }

  /* E = I/(h gamma) - J. J is block lower triangular: the trailing components (the
     ledger) do not feed back, so only the leading ns x ns block is factored and the
     trailing rows follow by substitution, k_z = h gamma (r_z + J_zy k_y). */
  const double hg = 1.0 / (h * kGamma);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < ns; ++j) jac[i][j] = (i < ns) ? -w->jac_j[i][j] : w->jac_j[i][j];
    if (i < ns) jac[i][i] += hg;
  }
  if (!lu_factor(ns, jac, piv)) return UL_ERR_NUMERIC;

  for (int s = 0; s < RS; ++s) {
    const double* fs = f0;
    if (s > 0) {
      for (int i = 0; i < n; ++i) {
        double acc = y[i];
        for (int j = 0; j < s; ++j) acc += kA[s][j] * k[j][i];
        yt[i] = acc;
      }
      if ((st = f(t + kAlpha[s] * h, yt, ft, ctx)) != UL_OK) return st;
      w->stats.fevals++;
      fs = ft;
    }
    for (int i = 0; i < n; ++i) {
      double acc = fs[i] + h * kGammaI[s] * dfdt[i];
      for (int j = 0; j < s; ++j) acc += (kC[s][j] / h) * k[j][i];
      k[s][i] = acc;
    }
    lu_solve(ns, jac, piv, k[s]);
    for (int i = ns; i < n; ++i) {
      double acc = k[s][i];
      for (int j = 0; j < ns; ++j) acc += jac[i][j] * k[s][j];
      k[s][i] = acc / hg;
    }
  }
  for (int i = 0; i < n; ++i) {
    double acc = y[i];
    for (int s = 0; s < RS; ++s) acc += kM[s] * k[s][i];
    y1[i] = acc;
  }
  if (!all_finite(n, y1)) return UL_ERR_NUMERIC;
  *errn = err_norm(w, y, y1, k[RS - 1]);
  return UL_OK;
}

/* ---- Dormand-Prince 5(4) ---- */
static const double dpC[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
static const double dpA[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
/* b5 - b4 */
static const double dpE[7] = {71.0 / 57600, 0.0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200,
                              22.0 / 525, -1.0 / 40};

static ulStatus dopri5_step(ulIntegratorWork* w, ulRhsFn f, void* ctx, double t, const double* y,
                            double h, double* y1, double* f1, double* errn) {
  const int n = w->n;
  double k[7][UL_MAX_Y], yt[UL_MAX_Y], e[UL_MAX_Y];
  ulStatus st;
  if (!w->have_fsal) {
    if ((st = f(t, y, w->fsal, ctx)) != UL_OK) return st;
    w->stats.fevals++;
    w->have_fsal = 1;
  }
  memcpy(k[0], w->fsal, sizeof(double) * n);
  for (int s = 1; s < 7; ++s) {
    for (int i = 0; i < n; ++i) {
      double acc = y[i];
      for (int j = 0; j < s; ++j) acc += h * dpA[s][j] * k[j][i];
      yt[i] = acc;
    }
    if ((st = f(t + dpC[s] * h, yt, k[s], ctx)) != UL_OK) return st;
    w->stats.fevals++;
  }
  memcpy(y1, yt, sizeof(double) * n); /* stage 7 point is the 5th-order solution */
  memcpy(f1, k[6], sizeof(double) * n);
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int s = 0; s < 7; ++s) acc += dpE[s] * k[s][i];
    e[i] = h * acc;
  }
  if (!all_finite(n, y1)) return UL_ERR_NUMERIC;
  *errn = err_norm(w, y, y1, e);
  return UL_OK;
}

ulStatus ul_integrate(ulIntegratorWork* w, ulRhsFn f,
                      ulStatus (*check)(double, const double*, void*, char*, size_t), void* ctx,
                      double* t, double* y, double t_end, char* err, size_t err_sz) {
  const int n = w->n;
  const double order = (w->method == UL_INTEGRATOR_RODAS4) ? 4.0 : 5.0;
  double y1[UL_MAX_Y], f1[UL_MAX_Y];
  int last_rejected = 0;
  w->jac_valid = 0; /* the caller may have changed (t, y) since the last call */
  while (*t < t_end) {
    const double remaining = t_end - *t;
    if (remaining <= 4.0 * DBL_EPSILON * fmax(fabs(*t), 1.0)) {
      *t = t_end; /* round-off remainder: land exactly */
      break;
    }
    double h = fmin(w->h, w->h_max);
    int clipped = 0;
    if (h >= remaining) {
      h = remaining;
      clipped = 1;
    } else if (h > 0.5 * remaining) {
      h = 0.5 * remaining; /* avoid a sliver of a last step */
    }
    if (h < w->h_min) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "step size underflow at t = %.9g s (h = %.3g s): the state is blowing up or "
                     "the problem is too stiff for run.rtol",
                     *t, h);
    }
    if (w->stats.steps + w->stats.rejected >= w->max_steps) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "step budget run.max_steps = %ld exhausted at t = %.9g s", w->max_steps, *t);
    }
    double errn = 0.0;
    ulStatus st = (w->method == UL_INTEGRATOR_RODAS4)
                      ? rodas4_step(w, f, ctx, *t, y, h, y1, &errn)
                      : dopri5_step(w, f, ctx, *t, y, h, y1, f1, &errn);
    if (st != UL_OK || !isfinite(errn)) {
      /* A failed evaluation (singular matrix, non-finite value) inside the step:
         treat as a hard rejection. */
      w->stats.rejected++;
      w->h = 0.1 * h;
      last_rejected = 1;
      continue;
    }
    if (errn <= 1.0) {
      const double tn = clipped ? t_end : *t + h;
      w->jac_valid = 0;
      memcpy(y, y1, sizeof(double) * n);
      *t = tn;
      if (w->method == UL_INTEGRATOR_DOPRI5) memcpy(w->fsal, f1, sizeof(double) * n);
      w->stats.steps++;
      if (w->stats.steps == 1 || h < w->stats.h_min) w->stats.h_min = h;
      if (h > w->stats.h_max) w->stats.h_max = h;
      double fac = (errn > 0.0) ? 0.9 * pow(errn, -1.0 / order) : 6.0;
      fac = fmin(6.0, fmax(0.2, fac));
      if (last_rejected) fac = fmin(fac, 1.0);
      const double hn = h * fac;
      /* A step shortened to land on t_end must not shrink the next one. */
      w->h = clipped ? fmax(hn, w->h) : hn;
      last_rejected = 0;
      if (check && (st = check(*t, y, ctx, err, err_sz)) != UL_OK) return st;
    } else {
      w->stats.rejected++;
      double fac = 0.9 * pow(errn, -1.0 / order);
      fac = fmin(0.9, fmax(0.2, fac));
      w->h = h * fac;
      last_rejected = 1;
    }
  }
  return UL_OK;
}
