/* The small-amplitude theory of the driven elastic filament (filament.h): its closed form,
 * its two limits, a direct numerical solution of the linear PDE in the time domain, and the
 * linearised discrete chain. Plain C11 with <complex.h>; nothing from core/.
 *
 * Closed form. w'''' = -i Sp^4 w has the solutions exp(k xi) with k^4 = -i Sp^4,
 * k_m = Sp exp(i (-pi/8 + m pi/2)), m = 0..3; the four boundary conditions fix the four
 * coefficients (a 4x4 complex system). The means u and p are sums over pairs of terms of
 * int_0^1 exp((k_i + conj k_j) xi) dxi, in closed form.
 *
 * Sp -> 0 (derivation of u ~ Sp^4 / 576). Write w = w0 + Sp^4 w1 + O(Sp^8). At zeroth
 * order w0'''' = 0 with the four conditions: w0 = -i (xi - 1/2) (zero net lateral force,
 * int w = 0, holds at every order since int w'''' = [w''']_0^1 = 0). First order:
 * w1'''' = -i w0 = -(xi - 1/2), w1''(0) = w1'''(0) = w1'(1) = w1'''(1) = 0, int w1 = 0:
 *     w1 = -xi^5/120 + xi^4/48 - xi/24 + 13/720      (real),
 * and -(1/2) int Im[w conj w'] = -(Sp^4/2) int [w1 - (xi - 1/2) w1'] dxi
 *                              = (Sp^4/4) (w1(0) + w1(1)) = (Sp^4/4)(13 - 8)/720 = Sp^4/576.
 * p -> (1/2) int (xi - 1/2)^2 = 1/24: P -> zeta_perp omega^2 a^2 L^3 / 24, the power of a rigid
 * rod of length L turning by a sin(omega t) about its middle.
 *
 * Shifted driving point (ulfil_means_shifted): the slope prescribed at xi = 1 - lambda, with a
 * rigid piece [1 - lambda, 1] at the driven angle beyond it, to first order in lambda: its
 * drag -i lambda w(1 - lambda) (units L = omega = zeta_perp = 1) is the shear force the
 * filament carries there, A w''' = i lambda Sp^4 w (the force balance of the piece: the
 * filament's internal force on the part beyond s is A y_sss(s), the piece feels no other
 * lateral force), and it adds lambda/2 Im[-i conj w] to u and lambda/2 |w|^2 to p. A chain
 * of n links is this with lambda = 1/(2n) at first order in 1/n: its driven link's angle
 * is the slope at the link's midpoint, as every link angle is (test_continuum checks the
 * coefficient).
 *
 * Sp -> infinity. With eta = Sp (1 - xi) (distance from the driven end in units of L / Sp)
 * and w = W(eta) / Sp: W'''' = -i W, W'(0) = i, W'''(0) = 0, W decaying; W = c1 exp(-q1 eta)
 * + c2 exp(-q2 eta), q^4 = -i with Re q > 0: q1 = exp(-i pi/8), q2 = exp(3 i pi/8). Then
 * u = Sp^-2 (1/2) int_0^inf Im[W conj W'] d eta and p = Sp^-3 (1/2) int_0^inf |W|^2 d eta,
 * again sums of 1 / (q_i + conj q_j).
 */
#include "filament.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

/* ---- dense complex LU with partial pivoting (row-major a, n x n; b in place) ---- */
static int csolve(int n, double complex* a, double complex* b) {
  for (int k = 0; k < n; ++k) {
    int p = k;
    double best = cabs(a[(size_t)k * n + k]);
    for (int i = k + 1; i < n; ++i) {
      const double v = cabs(a[(size_t)i * n + k]);
      if (v > best) {
        best = v;
        p = i;
      }
    }
    if (!(best > 0.0)) return -1;
    if (p != k) {
      for (int j = 0; j < n; ++j) {
        const double complex t = a[(size_t)k * n + j];
        a[(size_t)k * n + j] = a[(size_t)p * n + j];
        a[(size_t)p * n + j] = t;
      }
      const double complex t = b[k];
      b[k] = b[p];
      b[p] = t;
    }
    const double complex piv = a[(size_t)k * n + k];
    for (int i = k + 1; i < n; ++i) {
      const double complex f = a[(size_t)i * n + k] / piv;
      if (f == 0.0) continue;
      for (int j = k + 1; j < n; ++j) a[(size_t)i * n + j] -= f * a[(size_t)k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (int i = n - 1; i >= 0; --i) {
    double complex s = b[i];
    for (int j = i + 1; j < n; ++j) s -= a[(size_t)i * n + j] * b[j];
    b[i] = s / a[(size_t)i * n + i];
  }
  return 0;
}

/* ---- closed form ------------------------------------------------------------------------ */

int ulfil_solve(double sp, double lambda, ulfilShape* out) {
  memset(out, 0, sizeof *out);
  out->sp = sp;
  out->lambda = lambda;
  const double e = 1.0 - lambda; /* where the slope is prescribed */
  for (int m = 0; m < 4; ++m) {
    out->k[m] = sp * cexp(I * (-PI / 8.0 + m * PI / 2.0));
    out->x0[m] = creal(out->k[m]) > 0.0 ? e : 0.0;
  }
  /* rows: w''(0) = 0, w'''(0) = 0, w'(e) = -i, w'''(e) - i lambda Sp^4 w(e) = 0 */
  const double sp4 = sp * sp * sp * sp;
  double complex a[16], b[4] = {0.0, 0.0, -I, 0.0};
  for (int m = 0; m < 4; ++m) {
    const double complex k = out->k[m];
    const double complex e0 = cexp(k * (0.0 - out->x0[m])), e1 = cexp(k * (e - out->x0[m]));
    a[0 * 4 + m] = k * k * e0;
    a[1 * 4 + m] = k * k * k * e0;
    a[2 * 4 + m] = k * e1;
    a[3 * 4 + m] = (k * k * k - I * lambda * sp4) * e1;
  }
  if (csolve(4, a, b) != 0) return -1;
  for (int m = 0; m < 4; ++m) out->c[m] = b[m];
  return 0;
}

double complex ulfil_w(const ulfilShape* sh, double xi, int deriv) {
  double complex s = 0.0;
  for (int m = 0; m < 4; ++m) {
    double complex kd = 1.0;
    for (int d = 0; d < deriv; ++d) kd *= sh->k[m];
    s += sh->c[m] * kd * cexp(sh->k[m] * (xi - sh->x0[m]));
  }
  return s;
}

void ulfil_means_shifted(double sp, double lambda, double* u, double* p) {
  ulfilShape sh;
  if (ulfil_solve(sp, lambda, &sh) != 0) {
    *u = *p = NAN;
    return;
  }
  const double e = 1.0 - lambda;
  double complex swd = 0.0, sww = 0.0; /* int_0^e w conj(w'), int_0^e |w|^2 */
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const double complex kk = sh.k[i] + conj(sh.k[j]);
      const double complex off = -sh.k[i] * sh.x0[i] - conj(sh.k[j]) * sh.x0[j];
      const double complex integral = (cexp(kk * e + off) - cexp(off)) / kk;
      const double complex cc = sh.c[i] * conj(sh.c[j]);
      sww += cc * integral;
      swd += cc * conj(sh.k[j]) * integral;
    }
  }
  /* the rigid end piece, at first order in lambda: angle -i, lateral velocity that of w(e) */
  const double complex we = ulfil_w(&sh, e, 0);
  *u = -0.5 * cimag(swd) + 0.5 * lambda * cimag(-I * conj(we));
  *p = 0.5 * creal(sww) + 0.5 * lambda * creal(we * conj(we));
}

void ulfil_means(double sp, double* u, double* p) { ulfil_means_shifted(sp, 0.0, u, p); }

void ulfil_semi_infinite(double* u_inf, double* p_inf) {
  const double complex q1 = cexp(-I * PI / 8.0), q2 = cexp(3.0 * I * PI / 8.0);
  /* W'(0) = -q1 c1 - q2 c2 = i, W'''(0) = -q1^3 c1 - q2^3 c2 = 0 */
  const double complex c1 = -I * q2 * q2 / (q1 * (q2 * q2 - q1 * q1));
  const double complex c2 = -q1 * q1 * q1 * c1 / (q2 * q2 * q2);
  const double complex q[2] = {q1, q2}, c[2] = {c1, c2};
  double complex sww = 0.0, swd = 0.0; /* int W conj W', int |W|^2 over [0, inf) */
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const double complex integral = 1.0 / (q[i] + conj(q[j]));
      sww += c[i] * conj(c[j]) * integral;
      swd += c[i] * conj(c[j]) * (-conj(q[j])) * integral;
    }
  }
  *u_inf = 0.5 * cimag(swd);
  *p_inf = 0.5 * creal(sww);
}

/* ---- the linear PDE in the time domain ------------------------------------------------------ */

/* Banded LU without pivoting, bandwidth 2 each side: rows stored as band[i][0..4] for
 * columns i-2..i+2. The matrices here (c I + D4 with its ghost-point rows, c > 0) factor
 * stably without pivoting; the caller checks the result by its convergence. */
typedef struct Band {
  int n;
  double (*b)[5];
} Band;

static void band_factor(Band* m) {
  for (int k = 0; k < m->n; ++k) {
    const double piv = m->b[k][2];
    for (int i = k + 1; i <= k + 2 && i < m->n; ++i) {
      const int off = k - i + 2; /* column k in row i */
      const double f = m->b[i][off] / piv;
      m->b[i][off] = f;
      for (int j = k + 1; j <= k + 2 && j < m->n; ++j) m->b[i][j - i + 2] -= f * m->b[k][j - k + 2];
    }
  }
}

static void band_solve(const Band* m, double* x) {
  for (int i = 0; i < m->n; ++i) {
    for (int k = i - 2; k < i; ++k) {
      if (k >= 0) x[i] -= m->b[i][k - i + 2] * x[k];
    }
  }
  for (int i = m->n - 1; i >= 0; --i) {
    for (int j = i + 1; j <= i + 2 && j < m->n; ++j) x[i] -= m->b[i][j - i + 2] * x[j];
    x[i] /= m->b[i][2];
  }
}

/* c I + D4 / h^4 (times the hyperdiffusivity dd) with the ghost-point rows:
 *   y_-1 = 2 y_0 - y_1, y_-2 = 4 y_0 - 4 y_1 + y_2         (y'' = y''' = 0 at xi = 0)
 *   y_M+1 = y_M-1 + 2 h g, y_M+2 = y_M-2 + 4 h g          (y' = g, y''' = 0 at xi = 1)
 * The g terms go to the right-hand side: rows M-1 and M get +2 h g and -4 h g. */
static void pde_matrix(Band* m, int M, double c, double dd, double h) {
  const double s = dd / (h * h * h * h);
  for (int i = 0; i <= M; ++i) {
    double r[5] = {1.0, -4.0, 6.0, -4.0, 1.0};
    if (i == 0) {
      r[0] = r[1] = 0.0;
      r[2] = 2.0;
      r[3] = -4.0;
      r[4] = 2.0;
    } else if (i == 1) {
      r[0] = 0.0;
      r[1] = -2.0;
      r[2] = 5.0;
      r[3] = -4.0;
      r[4] = 1.0;
    } else if (i == M - 1) {
      r[2] = 7.0;
      r[3] = -4.0;
      r[4] = 0.0;
    } else if (i == M) {
      r[0] = 2.0;
      r[1] = -8.0;
      r[2] = 6.0;
      r[3] = r[4] = 0.0;
    }
    for (int j = 0; j < 5; ++j) m->b[i][j] = s * r[j];
    m->b[i][2] += c;
  }
}

int ulfil_pde_means(double sp, int M, int K, int periods, double* u, double* p) {
  if (M < 8 || K < 8 || periods < 2) return -1;
  const int n = M + 1;
  const double h = 1.0 / M, dt = 2.0 * PI / K, dd = pow(sp, -4.0);
  const double s = dd / (h * h * h * h);
  Band be = {n, malloc(sizeof(double[5]) * (size_t)n)};
  Band b2 = {n, malloc(sizeof(double[5]) * (size_t)n)};
  double* y0 = calloc((size_t)n, sizeof(double)); /* y^{n-1} */
  double* y1 = calloc((size_t)n, sizeof(double)); /* y^n */
  double* y2 = calloc((size_t)n, sizeof(double)); /* y^{n+1} */
  int rc = -1;
  if (!be.b || !b2.b || !y0 || !y1 || !y2) goto done;
  pde_matrix(&be, M, 1.0 / dt, dd, h);       /* backward Euler, the first step */
  pde_matrix(&b2, M, 1.5 / dt, dd, h);       /* BDF2 */
  band_factor(&be);
  band_factor(&b2);
  double su = 0.0, sp2 = 0.0;
  const int steps = K * periods;
  for (int st = 1; st <= steps; ++st) {
    const double g = sin(st * dt);
    if (st == 1) {
      for (int i = 0; i < n; ++i) y2[i] = y1[i] / dt;
    } else {
      for (int i = 0; i < n; ++i) y2[i] = (4.0 * y1[i] - y0[i]) / (2.0 * dt);
    }
    y2[M - 1] -= s * 2.0 * h * g;
    y2[M] -= s * (-4.0 * h * g);
    band_solve(st == 1 ? &be : &b2, y2);
    if (st > steps - K) {
      /* the last period: y_t by the BDF2 formula, y_xi by differences (one-sided at the
         free end, second order there because y'' = 0; the prescribed slope at the driven
         end), trapezoid in xi, periodic sum in t */
      double iu = 0.0, ip = 0.0;
      for (int i = 0; i <= M; ++i) {
        const double yt = (3.0 * y2[i] - 4.0 * y1[i] + y0[i]) / (2.0 * dt);
        const double yx = (i == 0) ? (y2[1] - y2[0]) / h
                          : (i == M) ? g
                                     : (y2[i + 1] - y2[i - 1]) / (2.0 * h);
        const double wgt = (i == 0 || i == M) ? 0.5 * h : h;
        iu += wgt * yt * yx;
        ip += wgt * yt * yt;
      }
      su += iu / K;
      sp2 += ip / K;
    }
    double* t = y0;
    y0 = y1;
    y1 = y2;
    y2 = t;
  }
  *u = su;
  *p = sp2;
  rc = 0;
done:
  free(be.b);
  free(b2.b);
  free(y0);
  free(y1);
  free(y2);
  return rc;
}

/* ---- the linearised discrete chain ------------------------------------------------------- */

/* Units L = omega = c_n = a = 1, A = Sp^-4, l = 1/n, k = A n. Links along x, link i
 * (1-based) from x = (i-1) l to i l; lateral position of its free end Y0, small angles
 * Theta_i, Theta_n = -i (theta_n = sin t). Centre of link i: Yc_i = Y0 + l sum_{q<i} Theta_q
 * + (l/2) Theta_i. Quasi-static balance, time factor exp(i t):
 *   lateral force on the whole chain:     sum_i Yc_i = 0
 *   moments about joint point P_j of links 1..j (j = 1..n-1): the drag force -i l Yc_i at
 *   x = (i - 1/2) l has the moment (j - i + 1/2) l^2 i Yc_i, the drag moment -i l^3/12 Theta_i,
 *   the spring of joint j acts on link j with +k (Theta_{j+1} - Theta_j):
 *     i sum_{i<=j} [(j - i + 1/2) l^2 Yc_i - (l^3/12) Theta_i] + k (Theta_{j+1} - Theta_j) = 0.
 * Unknowns x = (Y0, Theta_1..Theta_{n-1}). Means: u = (1/2) sum_i l Im[Theta_i conj Yc_i]
 * (the discrete <int y_t y_s ds>: the second-order axial force on link i is
 * (c_n - c_t) l theta_i y_ci'), p = (1/2) sum_i (l |Yc_i|^2 + l^3/12 |Theta_i|^2). */
int ulfil_chain_means(int n, double sp, double* u, double* p) {
  if (n < 2 || n > 1024) return -1;
  const double l = 1.0 / n, kj = pow(sp, -4.0) * n;
  /* Yc_i = yc[i][.] . x + yc0[i] */
  const size_t nn = (size_t)n;
  double complex* yc = calloc(nn * nn, sizeof(double complex));
  double complex* yc0 = calloc(nn, sizeof(double complex));
  double complex* a = calloc(nn * nn, sizeof(double complex));
  double complex* b = calloc(nn, sizeof(double complex));
  double complex* s0 = calloc(nn, sizeof(double complex)); /* running sum of Yc_i */
  double complex* s1 = calloc(nn, sizeof(double complex)); /* running sum of i Yc_i */
  double complex* sthv = calloc(nn, sizeof(double complex)); /* running sum of Theta_i */
  int rc = -1;
  if (!yc || !yc0 || !a || !b || !s0 || !s1 || !sthv) goto done;
  const double complex theta_n = -I;
  for (int i = 1; i <= n; ++i) {
    double complex* row = yc + (size_t)(i - 1) * nn;
    row[0] = 1.0;
    for (int q = 1; q < i && q <= n - 1; ++q) row[q] = l;
    if (i <= n - 1) {
      row[i] = 0.5 * l;
    } else {
      yc0[i - 1] = 0.5 * l * theta_n;
    }
  }
  /* row 0: sum Yc_i = 0 */
  double complex c0 = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int q = 0; q < n; ++q) a[q] += yc[(size_t)i * nn + q];
    c0 += yc0[i];
  }
  b[0] = -c0;
  /* rows j = 1..n-1 */
  double complex s0c = 0.0, s1c = 0.0; /* constants of the running sums */
  for (int j = 1; j <= n - 1; ++j) {
    const double complex* row = yc + (size_t)(j - 1) * nn;
    for (int q = 0; q < n; ++q) {
      s0[q] += row[q];
      s1[q] += j * row[q];
    }
    s0c += yc0[j - 1];
    s1c += j * yc0[j - 1];
    sthv[j] += 1.0; /* Theta_j enters sum_{i<=j} Theta_i from here on */
    double complex* arow = a + (size_t)j * nn;
    /* i [ (j + 1/2) l^2 S0 - l^2 S1 - l^3/12 sum Theta ] */
    for (int q = 0; q < n; ++q) {
      arow[q] = I * ((j + 0.5) * l * l * s0[q] - l * l * s1[q] - (l * l * l / 12.0) * sthv[q]);
    }
    double complex rhs = -I * ((j + 0.5) * l * l * s0c - l * l * s1c);
    /* + k (Theta_{j+1} - Theta_j) */
    arow[j] -= kj;
    if (j + 1 <= n - 1) {
      arow[j + 1] += kj;
    } else {
      rhs -= kj * theta_n;
    }
    b[j] = rhs;
  }
  if (csolve(n, a, b) != 0) goto done;
  double su = 0.0, sp2 = 0.0;
  for (int i = 1; i <= n; ++i) {
    const double complex* row = yc + (size_t)(i - 1) * nn;
    double complex y = yc0[i - 1];
    for (int q = 0; q < n; ++q) y += row[q] * b[q];
    const double complex th = (i <= n - 1) ? b[i] : theta_n;
    su += 0.5 * l * cimag(th * conj(y));
    sp2 += 0.5 * (l * creal(y * conj(y)) + l * l * l / 12.0 * creal(th * conj(th)));
  }
  *u = su;
  *p = sp2;
  rc = 0;
done:
  free(yc);
  free(yc0);
  free(a);
  free(b);
  free(s0);
  free(s1);
  free(sthv);
  return rc;
}
