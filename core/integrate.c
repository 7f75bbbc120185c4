/* Error-controlled integrators for y' = f(t, y), without allocation per step, with event
 * location for piecewise-smooth problems (the exact Coulomb law).
 *
 * ROS34PW2 (default): the four-stage, order-3 Rosenbrock-W method of Rang & Angermann
 * (BIT 45, 2005), L-stable and stiffly accurate, with an embedded order-2 estimate. A
 * W-method keeps its order with any approximation W of the Jacobian, so the model supplies
 * the structured one it can factor in O(N) (the chain's inertia, the derivatives of drag
 * and regularised friction, the joint springs and dampers: sim.c), and the method never
 * needs the dense Jacobian. The explicit time dependence (the drive) enters through a
 * forward difference of f in t (any approximation keeps the order, too).
 * RODAS4: the stiffly accurate, L-stable Rosenbrock method of order 4(3) of Hairer &
 * Wanner (Solving ODEs II, sec. IV.7), with a finite-difference Jacobian of the whole
 * problem (dense, O(N^3) per step): a cross-check of the W-method.
 * DOPRI5: explicit Dormand-Prince 5(4), for cross-checks on non-stiff cases.
 *
 * Both Rosenbrock methods are used in the transformed form of Hairer & Wanner (IV.7.11):
 *   (I/(h gamma) - W) u_i = f(t + alpha_i h, y + sum_j a_ij u_j) + sum_j (c_ij/h) u_j
 *                          + h gamma_i f_t,      y1 = y + sum_i m_i u_i,
 * error sum_i e_i u_i. The last n_int components (the energy ledger) are integrals: W has
 * zero rows for them (W-method), their error is measured against the step's increment.
 * Error norm sqrt(mean((e_i / (atol_i + rtol max|y_i|))^2)); step control by the PI
 * controller of Gustafsson (exponents 0.7/q and 0.4/q, safety 0.9, growth in [0.2, 6]);
 * steps land exactly on t_end.
 *
 * Events: after each accepted step the problem may report, from the cubic Hermite
 * interpolant of the step, the first point theta in (0, 1) where its mode must change;
 * the step is then retaken from its start to end exactly there, the problem switches
 * its mode and the integration restarts from the new state (f is re-evaluated).
 */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

/* ---- Rosenbrock tableaus (transformed form) ---- */
#define RMAX 6
typedef struct Tableau {
  int s;                    /* stages */
  double gamma;
  double q;                 /* order of the error estimate's leading term (for control) */
  double alpha[RMAX], gi[RMAX];
  double a[RMAX][RMAX], c[RMAX][RMAX];
  double m[RMAX], e[RMAX];
} Tableau;

/* Rang & Angermann's ROS34PW2 (coefficients as in their paper; transformed with the
   inverse of the Gamma matrix: a = A Gamma^-1, c = diag(1/gamma) - Gamma^-1,
   m = b Gamma^-1, e = (b - b_hat) Gamma^-1). */
static const Tableau kRos34pw2 = {
    4, 4.3586652150845900e-01, 3.0,
    {0.0, 8.7173304301691801e-01, 7.3157995778885238e-01, 1.0},
    {4.3586652150845900e-01, -4.3586652150845900e-01, -4.1333337623388650e-01, 0.0},
    {{0.0},
     {2.0},
     {1.4192173174557647e+00, -2.5923221167296973e-01},
     {4.1847604823191604e+00, -2.8519201735549599e-01, 2.2942803602790418e+00}},
    {{0.0},
     {-4.5885607205580836e+00},
     {-4.1847604823191604e+00, 2.8519201735549599e-01},
     {-6.3681792001283597e+00, -6.7956209444668367e+00, 2.8700986043310555e+00}},
    {4.1847604823191604e+00, -2.8519201735549599e-01, 2.2942803602790418e+00, 1.0},
    {2.7774994764796810e-01, -1.4032398951759992e+00, 1.7726301276675507e+00, 0.5},
};

/* RODAS4 (Hairer & Wanner); error = u_6. */
static const Tableau kRodas4 = {
    6, 0.25, 4.0,
    {0.0, 0.386, 0.21, 0.63, 1.0, 1.0},
    {0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0},
    {{0},
     {1.544},
     {0.9466785280815826, 0.2557011698983284},
     {3.314825187068521, 2.896124015972201, 0.9986419139977817},
     {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950},
     {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0}},
    {{0},
     {-5.6688},
     {-2.430093356833875, -0.2063599157091915},
     {-0.1073529058151375, -9.594562251023355, -20.47028614809616},
     {7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160},
     {8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
      -6.058818238834054}},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0, 1.0},
    {0.0, 0.0, 0.0, 0.0, 0.0, 1.0},
};

/* ---- small dense LU with partial pivoting (rodas4) ---- */
static int lu_factor(int n, int ld, double* a, int* piv) {
  for (int k = 0; k < n; ++k) {
    int p = k;
    double best = fabs(a[k * ld + k]);
    for (int i = k + 1; i < n; ++i) {
      if (fabs(a[i * ld + k]) > best) {
        best = fabs(a[i * ld + k]);
        p = i;
      }
    }
    if (!(best > 0.0)) return 0;
    piv[k] = p;
    if (p != k) {
      for (int j = 0; j < n; ++j) {
        const double tmp = a[k * ld + j];
        a[k * ld + j] = a[p * ld + j];
        a[p * ld + j] = tmp;
      }
    }
    for (int i = k + 1; i < n; ++i) {
      const double f = a[i * ld + k] / a[k * ld + k];
      a[i * ld + k] = f;
      if (f != 0.0) {
        for (int j = k + 1; j < n; ++j) a[i * ld + j] -= f * a[k * ld + j];
      }
    }
  }
  return 1;
}

/* Solves A x = b with the factors of lu_factor (b in place). The row interchanges are
 * applied to b first, all of them, because the factorisation swapped whole rows of L as it
 * went (LAPACK getrs order); only then the two triangular solves. */
static void lu_solve(int n, int ld, const double* a, const int* piv, double* b) {
  for (int k = 0; k < n; ++k) {
    if (piv[k] != k) {
      const double tmp = b[k];
      b[k] = b[piv[k]];
      b[piv[k]] = tmp;
    }
  }
  for (int k = 0; k < n; ++k) {
    for (int i = k + 1; i < n; ++i) b[i] -= a[i * ld + k] * b[k];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int j = i + 1; j < n; ++j) s -= a[i * ld + j] * b[j];
    b[i] = s / a[i * ld + i];
  }
}

/* The tolerance of state component i over the step y0 -> y1. */
static double state_tol(const ulIntegratorState* w, int i, const double* y0, const double* y1) {
  /* relative to the larger of the value and its natural scale; scale < 0 marks a position
     whose value is arbitrary (translation invariance) */
  const double mag = (w->scale[i] < 0.0) ? -w->scale[i]
                                         : fmax(fmax(fabs(y0[i]), fabs(y1[i])), w->scale[i]);
  return w->atol[i] + w->rtol * mag;
}

/* The tolerance of component i over the step y0 -> y1 (flow: the ledger's energy flow over
 * the step). */
static double comp_tol(const ulIntegratorState* w, int n, int n_int, int i, const double* y0,
                       const double* y1, double flow) {
  if (i >= n - n_int) return w->atol[i] + w->rtol * flow;
  double tol = state_tol(w, i, y0, y1);
  /* a rate that relaxes within rate_tau: its error counts by the displacement e_i rate_tau
     it causes before it has died out, against the tolerance of the coordinate it is the
     rate of, where that is the less strict */
  const int j = w->rate_of[i] - 1;
  if (j >= 0 && w->rate_tau > 0.0) tol = fmax(tol, state_tol(w, j, y0, y1) / w->rate_tau);
  return tol;
}

/* the ledger: each entry's error against the step's whole energy flow (the sum of the
   entries' increments), so that a small entry (damping in a nearly undamped body) is as
   accurate as the metrics need, not more */
static double ledger_flow(int n, int n_int, const double* y0, const double* y1) {
  double flow = 0.0;
  for (int i = n - n_int; i < n; ++i) flow += fabs(y1[i] - y0[i]);
  return flow;
}

/* The RMS of the components' errors against their tolerances; with ledger_free the ledger's
 * count as 0 (the mean is still over all n, so that the state's components are held to the
 * same tolerance as with the ledger in the norm). */
static double err_norm(const ulIntegratorState* w, int n, int n_int, const double* y0,
                       const double* y1, const double* e) {
  const double flow = ledger_flow(n, n_int, y0, y1);
  const int m = w->ledger_free ? n - n_int : n;
  double sum = 0.0;
  for (int i = 0; i < m; ++i) {
    const double r = e[i] / comp_tol(w, n, n_int, i, y0, y1, flow);
    sum += r * r;
  }
  return sqrt(sum / n);
}

static int all_finite(int n, const double* v) {
  for (int i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return 0;
  }
  return 1;
}

/* Forward-difference increment for a variable of size |x| on which f varies over the scale
 * s: the truncation error is ~d/s and the round-off error ~eps |x| / d; d = sqrt(eps max(|x|,
 * s) s) balances the two. */
static double fd_increment(double x, double s) { return sqrt(DBL_EPSILON * fmax(fabs(x), s) * s); }

/* rodas4: (I/(h gamma) - J) from a finite-difference Jacobian of the leading n - n_int
 * components (the ledger's columns are zero), factored in w->lu. */
static ulStatus rodas4_jacobian(ulIntegratorState* w, const ulOde* ode, double t, const double* y,
                                const double* f0, double* dfdt) {
  const int n = ode->n, ns = n - ode->n_int;
  if (!w->jac) {
    w->jac = (double*)malloc(sizeof(double) * (size_t)n * (size_t)n);
    w->lu = (double*)malloc(sizeof(double) * (size_t)n * (size_t)n);
    w->piv = (int*)malloc(sizeof(int) * (size_t)n);
    if (!w->jac || !w->lu || !w->piv) return UL_ERR_NOMEM;
  }
  double yt[UL_MAX_Y], ft[UL_MAX_Y], fm[UL_MAX_Y];
  ulStatus st;
  memcpy(yt, y, sizeof(double) * n);
  for (int j = 0; j < ns; ++j) {
    if (w->fd_skip[j]) {
      for (int i = 0; i < n; ++i) w->jac[i * n + j] = 0.0;
      continue;
    }
    if (w->fd_central) {
      /* central differences: exact for the quadratic ledger rows (see ulIntegratorState) */
      const double d = cbrt(DBL_EPSILON * fmax(fabs(y[j]), w->fd_scale[j])) *
                       cbrt(w->fd_scale[j] * w->fd_scale[j]);
      yt[j] = y[j] + d;
      const double yp = yt[j];
      if ((st = ode->f(ode->ctx, t, yt, ft)) != UL_OK) return st;
      yt[j] = y[j] - d;
      const double ym = yt[j];
      if ((st = ode->f(ode->ctx, t, yt, fm)) != UL_OK) return st;
      w->stats.fevals += 2;
      for (int i = 0; i < n; ++i) w->jac[i * n + j] = (ft[i] - fm[i]) / (yp - ym);
      yt[j] = y[j];
      continue;
    }
    const double d = fd_increment(y[j], w->fd_scale[j]);
    yt[j] = y[j] + d;
    const double dj = yt[j] - y[j];
    if ((st = ode->f(ode->ctx, t, yt, ft)) != UL_OK) return st;
    w->stats.fevals++;
    for (int i = 0; i < n; ++i) w->jac[i * n + j] = (ft[i] - f0[i]) / dj;
    yt[j] = y[j];
  }
  /* explicit time dependence by a central difference (a one-sided one leaves an error in
     phase with the drive that the embedded estimate cannot see) */
  const double s = w->fd_time_scale;
  const double dt = cbrt(DBL_EPSILON * fmax(fabs(t), s)) * cbrt(s * s);
  const double tp = t + dt, tm = t - dt;
  if ((st = ode->f(ode->ctx, tp, y, ft)) != UL_OK) return st;
  if ((st = ode->f(ode->ctx, tm, y, fm)) != UL_OK) return st;
  w->stats.fevals += 2;
  for (int i = 0; i < n; ++i) dfdt[i] = (ft[i] - fm[i]) / (tp - tm);
  w->stats.jacobians++;
  return UL_OK;
}

/* One Rosenbrock step of size h from (t, y) with f0 = f(t, y): y1 and the error norm.
 * UL_OK, or a failure of an evaluation or of the linear algebra (the caller shrinks h). */
static ulStatus rosenbrock_step(ulIntegratorState* w, const ulOde* ode, const Tableau* tb,
                                double t, const double* y, const double* f0, double h, double* y1,
                                double* errn) {
  const int n = ode->n, ns = n - ode->n_int;
  const int structured = (w->method == UL_INTEGRATOR_ROS34PW2);
  double u[RMAX][UL_MAX_Y], yt[UL_MAX_Y], ft[UL_MAX_Y], dfdt[UL_MAX_Y];
  const double hg = h * tb->gamma;
  ulStatus st;

  /* W (or J) and f_t at (t, y) */
  if (structured) {
    const double dt = sqrt(DBL_EPSILON) * fmax(w->fd_time_scale, fabs(t) * 1e-3);
    if ((st = ode->f(ode->ctx, t + dt, y, ft)) != UL_OK) return st;
    w->stats.fevals++;
    for (int i = 0; i < n; ++i) dfdt[i] = (ft[i] - f0[i]) / dt;
    if ((st = ode->w_prepare(ode->ctx, t, y, f0, hg)) != UL_OK) return st;
    w->stats.jacobians++;
  } else {
    if ((st = rodas4_jacobian(w, ode, t, y, f0, dfdt)) != UL_OK) return st;
    /* E = I/(h gamma) - J, factored over the leading ns x ns block; the ledger rows
       follow by substitution, u_z = h gamma (r_z + J_zy u_y). */
    for (int i = 0; i < ns; ++i) {
      for (int j = 0; j < ns; ++j) w->lu[i * n + j] = -w->jac[i * n + j];
      w->lu[i * n + i] += 1.0 / hg;
    }
    if (!lu_factor(ns, n, w->lu, w->piv)) return UL_ERR_NUMERIC;
  }

  for (int s = 0; s < tb->s; ++s) {
    const double* fs = f0;
    if (s > 0) {
      for (int i = 0; i < n; ++i) {
        double acc = y[i];
        for (int j = 0; j < s; ++j) acc += tb->a[s][j] * u[j][i];
        yt[i] = acc;
      }
      if ((st = ode->f(ode->ctx, t + tb->alpha[s] * h, yt, ft)) != UL_OK) return st;
      w->stats.fevals++;
      fs = ft;
    }
    double* us = u[s];
    for (int i = 0; i < n; ++i) {
      double acc = fs[i] + h * tb->gi[s] * dfdt[i];
      for (int j = 0; j < s; ++j) acc += (tb->c[s][j] / h) * u[j][i];
      us[i] = acc;
    }
    if (structured) {
      if ((st = ode->w_solve(ode->ctx, us)) != UL_OK) return st;
    } else {
      lu_solve(ns, n, w->lu, w->piv, us);
      for (int i = ns; i < n; ++i) {
        double acc = us[i];
        for (int j = 0; j < ns; ++j) acc += w->jac[i * n + j] * us[j];
        us[i] = acc * hg;
      }
    }
  }
  double e[UL_MAX_Y];
  for (int i = 0; i < n; ++i) {
    double acc = y[i], er = 0.0;
    for (int s = 0; s < tb->s; ++s) {
      acc += tb->m[s] * u[s][i];
      er += tb->e[s] * u[s][i];
    }
    y1[i] = acc;
    e[i] = er;
  }
  if (!all_finite(n, y1)) return UL_ERR_NUMERIC;
  *errn = err_norm(w, n, ode->n_int, y, y1, e);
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

static ulStatus dopri5_step(ulIntegratorState* w, const ulOde* ode, double t, const double* y,
                            const double* f0, double h, double* y1, double* f1, double* errn) {
  const int n = ode->n;
  double k[7][UL_MAX_Y], yt[UL_MAX_Y], e[UL_MAX_Y];
  ulStatus st;
  memcpy(k[0], f0, sizeof(double) * n);
  for (int s = 1; s < 7; ++s) {
    for (int i = 0; i < n; ++i) {
      double acc = y[i];
      for (int j = 0; j < s; ++j) acc += h * dpA[s][j] * k[j][i];
      yt[i] = acc;
    }
    if (s == 6) break; /* stage 7 is f at the solution: the next step's f0 */
    if ((st = ode->f(ode->ctx, t + dpC[s] * h, yt, k[s])) != UL_OK) return st;
    w->stats.fevals++;
  }
  memcpy(y1, yt, sizeof(double) * n);
  if (!all_finite(n, y1)) return UL_ERR_NUMERIC;
  if ((st = ode->f(ode->ctx, t + h, y1, k[6])) != UL_OK) return st;
  w->stats.fevals++;
  memcpy(f1, k[6], sizeof(double) * n);
  for (int i = 0; i < n; ++i) {
    double acc = 0.0;
    for (int s = 0; s < 7; ++s) acc += dpE[s] * k[s][i];
    e[i] = h * acc;
  }
  *errn = err_norm(w, n, ode->n_int, y, y1, e);
  return UL_OK;
}

/* ---- Dormand-Prince 8(5,3) (DOP853) ----
 * The coefficients of Hairer, Norsett & Wanner, Solving ODEs I (2nd ed.), sec. II.10 and
 * their code DOP853: 12 stages, the 13th is f at the solution (FSAL). The error estimate
 * combines the fifth- and third-order ones as that code does,
 *   err = err5^2 / sqrt(err5^2 + 0.01 err3^2)   (norms), which behaves as O(h^8). */
#define D8S 12
static const double d8C[D8S] = {0.0, 0.526001519587677318785587544488e-01,
                                0.789002279381515978178381316732e-01,
                                0.118350341907227396726757197510, 0.281649658092772603273242802490,
                                0.333333333333333333333333333333, 0.25,
                                0.307692307692307692307692307692, 0.651282051282051282051282051282,
                                0.6, 0.857142857142857142857142857142, 1.0};
static const double d8A[D8S + 1][D8S] = {
    {0},
    {5.26001519587677318785587544488e-2},
    {1.97250569845378994544595329183e-2, 5.91751709536136983633785987549e-2},
    {2.95875854768068491816892993775e-2, 0.0, 8.87627564304205475450678981324e-2},
    {2.41365134159266685502369798665e-1, 0.0, -8.84549479328286085344864962717e-1,
     9.24834003261792003115737966543e-1},
    {3.7037037037037037037037037037e-2, 0.0, 0.0, 1.70828608729473871279604482173e-1,
     1.25467687566822425016691814123e-1},
    {3.7109375e-2, 0.0, 0.0, 1.70252211019544039314978060272e-1,
     6.02165389804559606850219397283e-2, -1.7578125e-2},
    {3.70920001185047927108779319836e-2, 0.0, 0.0, 1.70383925712239993810214054705e-1,
     1.07262030446373284651809199168e-1, -1.53194377486244017527936158236e-2,
     8.27378916381402288758473766002e-3},
    {6.24110958716075717114429577812e-1, 0.0, 0.0, -3.36089262944694129406857109825,
     -8.68219346841726006818189891453e-1, 2.75920996994467083049415600797e1,
     2.01540675504778934086186788979e1, -4.34898841810699588477366255144e1},
    {4.77662536438264365890433908527e-1, 0.0, 0.0, -2.48811461997166764192642586468,
     -5.90290826836842996371446475743e-1, 2.12300514481811942347288949897e1,
     1.52792336328824235832596922938e1, -3.32882109689848629194453265587e1,
     -2.03312017085086261358222928593e-2},
    {-9.3714243008598732571704021658e-1, 0.0, 0.0, 5.18637242884406370830023853209,
     1.09143734899672957818500254654, -8.14978701074692612513997267357,
     -1.85200656599969598641566180701e1, 2.27394870993505042818970056734e1,
     2.49360555267965238987089396762, -3.0467644718982195003823669022},
    {2.27331014751653820792359768449, 0.0, 0.0, -1.05344954667372501984066689879e1,
     -2.00087205822486249909675718444, -1.79589318631187989172765950534e1,
     2.79488845294199600508499808837e1, -2.85899827713502369474065508674,
     -8.87285693353062954433549289258, 1.23605671757943030647266201528e1,
     6.43392746015763530355970484046e-1},
    /* the weights b */
    {5.42937341165687622380535766363e-2, 0.0, 0.0, 0.0, 0.0, 4.45031289275240888144113950566,
     1.89151789931450038304281599044, -5.8012039600105847814672114227,
     3.1116436695781989440891606237e-1, -1.52160949662516078556178806805e-1,
     2.01365400804030348374776537501e-1, 4.47106157277725905176885569043e-2},
};
/* the fifth-order error (stages 1..12) and the third-order one (b - bhat3, stages 1..12, and
   the FSAL stage) */
static const double d8E5[D8S] = {0.1312004499419488073250102996e-1, 0.0, 0.0, 0.0, 0.0,
                                 -0.1225156446376204440720569753e1, -0.4957589496572501915214079952,
                                 0.1664377182454986536961530415e1, -0.3503288487499736816886487290,
                                 0.3341791187130174790297318841, 0.8192320648511571246570742613e-1,
                                 -0.2235530786388629525884427845e-1};
static const double d8BH0 = 0.244094488188976377952755905512, d8BH8 = 0.733846688281611857341361741547,
                    d8BH11 = 0.220588235294117647058823529412e-1;

static ulStatus dop853_step(ulIntegratorState* w, const ulOde* ode, double t, const double* y,
                            const double* f0, double h, double* y1, double* f1, double* errn) {
  const int n = ode->n;
  double k[D8S][UL_MAX_Y], yt[UL_MAX_Y];
  ulStatus st;
  memcpy(k[0], f0, sizeof(double) * n);
  for (int s = 1; s <= D8S; ++s) {
    for (int i = 0; i < n; ++i) {
      double acc = 0.0;
      for (int j = 0; j < s; ++j) acc += d8A[s][j] * k[j][i];
      yt[i] = y[i] + h * acc;
    }
    if (s == D8S) break;
    if ((st = ode->f(ode->ctx, t + d8C[s] * h, yt, k[s])) != UL_OK) return st;
    w->stats.fevals++;
  }
  memcpy(y1, yt, sizeof(double) * n);
  if (!all_finite(n, y1)) return UL_ERR_NUMERIC;
  if ((st = ode->f(ode->ctx, t + h, y1, f1)) != UL_OK) return st;
  w->stats.fevals++;
  const int n_int = ode->n_int;
  const double flow = ledger_flow(n, n_int, y, y1);
  double s5 = 0.0, s3 = 0.0;
  for (int i = 0; i < n; ++i) {
    double e5 = 0.0, e3 = 0.0;
    for (int s = 0; s < D8S; ++s) {
      e5 += d8E5[s] * k[s][i];
      e3 += d8A[D8S][s] * k[s][i];
    }
    e3 -= d8BH0 * k[0][i] + d8BH8 * k[8][i] + d8BH11 * f1[i];
    const double tol = comp_tol(w, n, n_int, i, y, y1, flow);
    s5 += (e5 / tol) * (e5 / tol);
    s3 += (e3 / tol) * (e3 / tol);
  }
  const double den = s5 + 0.01 * s3;
  *errn = den > 0.0 ? fabs(h) * s5 / sqrt(den * n) : 0.0;
  return UL_OK;
}

/* One step; f1 receives f(t + h, y1) when the method computes it (dopri5, FSAL): *have_f1. */
static ulStatus take_step(ulIntegratorState* w, const ulOde* ode, double t, const double* y,
                          const double* f0, double h, double* y1, double* f1, int* have_f1,
                          double* errn) {
  *have_f1 = 0;
  switch (w->method) {
    case UL_INTEGRATOR_ROS34PW2: return rosenbrock_step(w, ode, &kRos34pw2, t, y, f0, h, y1, errn);
    case UL_INTEGRATOR_RODAS4: return rosenbrock_step(w, ode, &kRodas4, t, y, f0, h, y1, errn);
    case UL_INTEGRATOR_DOP853: *have_f1 = 1; return dop853_step(w, ode, t, y, f0, h, y1, f1, errn);
    default: *have_f1 = 1; return dopri5_step(w, ode, t, y, f0, h, y1, f1, errn);
  }
}

static double method_order(ulIntegrator m) {
  switch (m) {
    case UL_INTEGRATOR_ROS34PW2: return kRos34pw2.q;
    case UL_INTEGRATOR_RODAS4: return kRodas4.q;
    case UL_INTEGRATOR_DOP853: return 8.0;
    default: return 5.0;
  }
}

void ul_hermite(int n, double h, const double* y0, const double* f0, const double* y1,
                const double* f1, double th, double* out) {
  const double t2 = th * th, t3 = t2 * th;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + th, h01 = -2 * t3 + 3 * t2,
               h11 = t3 - t2;
  for (int i = 0; i < n; ++i) out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
}

ulStatus ul_event_root(int n, double t0, double h, const double* y0, const double* f0, const double* y1,
                       const double* f1, ulEventFn g, void* ctx, double a, double ga, double b, double gb,
                       double* root) {
  double yt[UL_MAX_Y];
  int side = 0;
  for (int it = 0; it < 60 && b - a > 1e-13; ++it) {
    double m = b - gb * (b - a) / (gb - ga);
    if (!(m > a && m < b)) m = 0.5 * (a + b);
    ul_hermite(n, h, y0, f0, y1, f1, m, yt);
    double gm;
    const ulStatus st = g(ctx, t0 + m * h, yt, &gm);
    if (st != UL_OK) return st;
    if (gm > 0.0) {
      a = m;
      ga = gm;
      if (side == -1) gb *= 0.5;
      side = -1;
    } else {
      b = m;
      gb = gm;
      if (side == 1) ga *= 0.5;
      side = 1;
    }
  }
  *root = b;
  return UL_OK;
}

void ul_integrator_init(ulIntegratorState* w) { memset(w, 0, sizeof *w); }

void ul_integrator_destroy(ulIntegratorState* w) {
  free(w->jac);
  free(w->lu);
  free(w->piv);
  w->jac = w->lu = NULL;
  w->piv = NULL;
}

ulStatus ul_integrate(ulIntegratorState* w, const ulOde* ode, double* t, double* y, double t_end,
                      char* err, size_t err_sz) {
  const int n = ode->n;
  const double q = method_order(w->method);
  double y1[UL_MAX_Y], f1[UL_MAX_Y];
  int last_rejected = 0;
  ulStatus st;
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
    if (!w->have_f0) {
      if ((st = ode->f(ode->ctx, *t, y, w->f0)) != UL_OK) {
        return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                       "the equations of motion cannot be evaluated at t = %.9g s (%s)", *t,
                       ul_status_str(st));
      }
      w->stats.fevals++;
      w->have_f0 = 1;
    }
    double errn = 0.0;
    int have_f1 = 0;
    st = take_step(w, ode, *t, y, w->f0, h, y1, f1, &have_f1, &errn);
    if (st == UL_ERR_NOMEM) return ul_fail(st, err, err_sz, "out of memory in the integrator");
    if (st != UL_OK || !isfinite(errn)) {
      /* a failed evaluation (singular matrix, non-finite value) inside the step: a hard
         rejection */
      w->stats.rejected++;
      w->h = 0.1 * h;
      last_rejected = 1;
      continue;
    }
    if (errn > 1.0) {
      w->stats.rejected++;
      w->h = h * fmin(0.9, fmax(0.2, 0.9 * pow(errn, -1.0 / q)));
      last_rejected = 1;
      continue;
    }
    /* accepted: f at the end (the interpolant, and the next step's f0) */
    if (!have_f1) {
      if ((st = ode->f(ode->ctx, *t + h, y1, f1)) != UL_OK) {
        w->stats.rejected++;
        w->h = 0.5 * h;
        last_rejected = 1;
        continue;
      }
      w->stats.fevals++;
    }
    double theta = 2.0;
    if (ode->event_find) {
      if ((st = ode->event_find(ode->ctx, *t, h, y, w->f0, y1, f1, &theta)) != UL_OK) {
        return ul_fail(st, err, err_sz, "event location failed at t = %.9g s", *t);
      }
    }
    int event = 0;
    if (theta < 1.0) {
      /* retake the step to land on the event */
      const double he = fmax(theta * h, 1e-6 * h);
      double ee = 0.0;
      st = take_step(w, ode, *t, y, w->f0, he, y1, f1, &have_f1, &ee);
      if (st != UL_OK || !isfinite(ee) || ee > 1.0) {
        w->stats.rejected++;
        w->h = he * ((st == UL_OK && isfinite(ee)) ? fmin(0.9, fmax(0.2, 0.9 * pow(ee, -1.0 / q))) : 0.1);
        last_rejected = 1;
        continue;
      }
      h = he;
      errn = ee;
      clipped = 0;
      event = 1;
    }
    const double t0 = *t;
    memcpy(y, y1, sizeof(double) * n);
    *t = (clipped && !event) ? t_end : t0 + h;
    w->stats.steps++;
    if (w->stats.steps == 1 || h < w->stats.h_min) w->stats.h_min = h;
    if (h > w->stats.h_max) w->stats.h_max = h;
    if (ode->accepted && (st = ode->accepted(ode->ctx, t0, h, y, err, err_sz)) != UL_OK) return st;
    if (event) {
      if ((st = ode->event_apply(ode->ctx, *t, y, err, err_sz)) != UL_OK) return st;
      w->have_f0 = 0; /* the mode (and f) changed */
      last_rejected = 0;
      continue;       /* keep the step size: the solution is C1 across the event */
    }
    memcpy(w->f0, f1, sizeof(double) * n); /* FSAL: f at the new state */
    /* PI step-size controller (Gustafsson), I-controller after a rejection */
    const double e = fmax(errn, 1e-10);
    double fac = 0.9 * pow(e, -0.7 / q) * pow(fmax(w->err_prev, 1e-4), 0.4 / q);
    if (last_rejected || w->err_prev == 0.0) fac = 0.9 * pow(e, -1.0 / q);
    fac = fmin(6.0, fmax(0.2, fac));
    if (last_rejected) fac = fmin(fac, 1.0);
    w->err_prev = e;
    const double hn = h * fac;
    /* a step shortened to land on t_end must not shrink the next one */
    w->h = clipped ? fmax(hn, w->h) : hn;
    last_rejected = 0;
  }
  return UL_OK;
}
