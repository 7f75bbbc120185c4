/* The reduced model's physics: kinematics of the link chain, the environment's
 * forces on a link (eqs 2.7-2.10), the full nonlinear Euler-Lagrange equations
 * (eq 2.4) with the actuator torque of the driven row (eq 2.13), and the energy
 * U = T + V of eq 2.15.
 *
 * Notation (0-based link index i = 0..N-1, joint j between links j and j+1):
 *   l = L/N, m = M/N, J = m l^2/12, t_i = (cos th_i, sin th_i), n_i = (-sin th_i, cos th_i).
 *   Link centre c_i = P_0 + sum_{k<i} l t_k + (l/2) t_i, so dc_i/dth_k = A_ik n_k with
 *   A_ik = l (k < i), l/2 (k = i), 0 (k > i).
 * Kinetic energy T = 1/2 sum_i (m |c_i'|^2 + J th_i'^2) gives the mass matrix
 *   M_uu = M I,  M_u,k = a_k n_k,  a_k = m sum_i A_ik = m l (N - k - 1/2),
 *   M_jk = B_jk cos(th_j - th_k) + J delta_jk,  B_jk = m sum_i A_ij A_ik
 *        = m l^2 (N - max(j,k) - 1/2) (j != k),  m l^2 (N - j - 3/4) (j = k),
 * and the Euler-Lagrange rows
 *   u:    M u'' + sum_k a_k (n_k th_k'' - t_k th_k'^2)                  = Q_u
 *   th_j: a_j n_j . u'' + sum_k M_jk th_k'' + sum_k B_jk sin(th_j - th_k) th_k'^2
 *                                                                     = Q_j - dV/dth_j - dR/dth_j'
 * with V = sum_j k_j (th_{j+1} - th_j)^2 / 2 and R from eq 2.6. The rows of the
 * free coordinates (u, th_0..th_{N-2}) are solved for the accelerations with the
 * prescribed th_{N-1}'' moved to the right-hand side; the th_{N-1} row then gives
 * the actuator torque lambda (eq 2.13).
 */
#include <math.h>
#include <string.h>

#include "internal.h"

double ul_sgn_reg(double v, double eps) { return tanh(v / eps); }

void ul_drive(const ulParams* p, double t, double* th, double* thd, double* thdd) {
  const double s = sin(p->omega * t), c = cos(p->omega * t);
  if (th) *th = p->phase + p->amplitude * s;
  if (thd) *thd = p->amplitude * p->omega * c;
  if (thdd) *thdd = -p->amplitude * p->omega * p->omega * s;
}

/* Eq 2.8 (dry, one contact at the midpoint with normal load m g, sgn regularised)
 * and eq 2.10 integrated exactly over the link (viscous): with the centre velocity
 * (vt, vn) and angular velocity w, the normal velocity along the link is vn + s w
 * for s in [-l/2, l/2], so the force is -c l v and the moment about the centre is
 * -c_n w l^3 / 12. */
void ul_link_force(const ulParams* p, double m_link, double l_link, double vt, double vn,
                   double w, double* ft, double* fn, double* tau) {
  double f_t = 0.0, f_n = 0.0, m_z = 0.0;
  if (p->env == UL_ENV_DRY || p->env == UL_ENV_HYBRID) {
    const double load = m_link * p->gravity;
    f_t -= p->mu_t * load * ul_sgn_reg(vt, p->friction_eps);
    f_n -= p->mu_n * load * ul_sgn_reg(vn, p->friction_eps);
  }
  if (p->env == UL_ENV_VISCOUS || p->env == UL_ENV_HYBRID) {
    f_t -= p->c_t * l_link * vt;
    f_n -= p->c_n * l_link * vn;
    m_z -= p->c_n * w * l_link * l_link * l_link / 12.0;
  }
  *ft = f_t;
  *fn = f_n;
  *tau = m_z;
}

/* All absolute angles and rates (free ones from q, qd; the last from the drive). */
static void angles(const ulParams* p, double t, const double* q, const double* qd, double* th,
                   double* thd, double* thdd_last) {
  const int n = p->nlink;
  for (int i = 0; i < n - 1; ++i) {
    th[i] = q[2 + i];
    thd[i] = qd ? qd[2 + i] : 0.0;
  }
  ul_drive(p, t, &th[n - 1], &thd[n - 1], thdd_last);
}

void ul_body_points(const ulParams* p, const double u[2], const double* theta, double (*pts)[2]) {
  const double l = p->length / p->nlink;
  pts[0][0] = u[0];
  pts[0][1] = u[1];
  for (int i = 0; i < p->nlink; ++i) {
    pts[i + 1][0] = pts[i][0] + l * cos(theta[i]);
    pts[i + 1][1] = pts[i][1] + l * sin(theta[i]);
  }
}

void ul_body_com(const ulParams* p, const double u[2], const double* theta, double com[2]) {
  const double l = p->length / p->nlink;
  double x = u[0], y = u[1], sx = 0.0, sy = 0.0;
  for (int i = 0; i < p->nlink; ++i) {
    const double c = cos(theta[i]), s = sin(theta[i]);
    sx += x + 0.5 * l * c;
    sy += y + 0.5 * l * s;
    x += l * c;
    y += l * s;
  }
  com[0] = sx / p->nlink;
  com[1] = sy / p->nlink;
}

/* Cholesky solve of the symmetric positive definite n x n system A x = b (in place). */
static int chol_solve(int n, double (*a)[UL_MAX_Q], double* b) {
  for (int j = 0; j < n; ++j) {
    double d = a[j][j];
    for (int k = 0; k < j; ++k) d -= a[j][k] * a[j][k];
    if (!(d > 0.0)) return 0;
    d = sqrt(d);
    a[j][j] = d;
    for (int i = j + 1; i < n; ++i) {
      double s = a[i][j];
      for (int k = 0; k < j; ++k) s -= a[i][k] * a[j][k];
      a[i][j] = s / d;
    }
  }
  for (int i = 0; i < n; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= a[i][k] * b[k];
    b[i] = s / a[i][i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < n; ++k) s -= a[k][i] * b[k];
    b[i] = s / a[i][i];
  }
  return 1;
}

ulStatus ul_dynamics_eval(const ulParams* p, double t, const double* q, const double* qd,
                          ulDynamics* out) {
  const int n = p->nlink, nq = n + 1;
  if (n < 2 || n > UL_MAX_LINKS) return UL_ERR_ARG; /* params are validated; this tells the compiler */
  const double l = p->length / n, m = p->mass / n, jc = m * l * l / 12.0;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS], thdd_last;
  double c[UL_MAX_LINKS], s[UL_MAX_LINKS];
  double fx[UL_MAX_LINKS], fy[UL_MAX_LINKS], tau[UL_MAX_LINKS];
  double gen[UL_MAX_LINKS]; /* generalised non-conservative + elastic force on each th_i row */
  angles(p, t, q, qd, th, thd, &thdd_last);
  for (int i = 0; i < n; ++i) {
    c[i] = cos(th[i]);
    s[i] = sin(th[i]);
  }

  /* Environment forces at the link centres (and moments about them); their power. */
  double vpx = qd[0], vpy = qd[1], p_fric = 0.0;
  for (int i = 0; i < n; ++i) {
    const double vcx = vpx - 0.5 * l * thd[i] * s[i], vcy = vpy + 0.5 * l * thd[i] * c[i];
    const double vt = vcx * c[i] + vcy * s[i], vn = -vcx * s[i] + vcy * c[i];
    double ft, fn;
    ul_link_force(p, m, l, vt, vn, thd[i], &ft, &fn, &tau[i]);
    fx[i] = ft * c[i] - fn * s[i];
    fy[i] = ft * s[i] + fn * c[i];
    p_fric -= fx[i] * vcx + fy[i] * vcy + tau[i] * thd[i];
    vpx -= l * thd[i] * s[i];
    vpy += l * thd[i] * c[i];
  }

  /* Generalised forces (eqs 2.7, 2.9): Q_u = sum F_i, Q_j = n_j . (l/2 F_j + l sum_{i>j} F_i) + tau_j;
     minus the elastic and damping terms of the joints on either side. */
  double qux = 0.0, quy = 0.0, sfx = 0.0, sfy = 0.0, p_damp = 0.0;
  for (int i = n - 1; i >= 0; --i) {
    const double ax = 0.5 * l * fx[i] + l * sfx, ay = 0.5 * l * fy[i] + l * sfy;
    gen[i] = -s[i] * ax + c[i] * ay + tau[i];
    sfx += fx[i];
    sfy += fy[i];
  }
  qux = sfx;
  quy = sfy;
  for (int j = 0; j < n - 1; ++j) {
    const double phi = th[j + 1] - th[j], phid = thd[j + 1] - thd[j];
    const double torque = p->stiffness[j] * phi + p->damping[j] * phid; /* joint j acts on both links */
    gen[j] += torque;
    gen[j + 1] -= torque;
    p_damp += p->damping[j] * phid * phid;
  }

  /* Mass matrix of the free coordinates and the right-hand side. */
  double a[UL_MAX_Q][UL_MAX_Q], rhs[UL_MAX_Q];
  double ak[UL_MAX_LINKS];
  for (int k = 0; k < n; ++k) ak[k] = m * l * (n - k - 0.5);
  for (int i = 0; i < nq; ++i) { /* only the nq x nq block in use (UL_MAX_Q^2 is 8.7 kB) */
    for (int j = 0; j < nq; ++j) a[i][j] = 0.0;
  }
  a[0][0] = a[1][1] = p->mass;
  rhs[0] = qux;
  rhs[1] = quy;
  for (int k = 0; k < n; ++k) {
    rhs[0] += ak[k] * thd[k] * thd[k] * c[k];
    rhs[1] += ak[k] * thd[k] * thd[k] * s[k];
  }
  rhs[0] -= ak[n - 1] * (-s[n - 1]) * thdd_last;
  rhs[1] -= ak[n - 1] * c[n - 1] * thdd_last;
  for (int j = 0; j < n - 1; ++j) {
    a[0][2 + j] = a[2 + j][0] = -ak[j] * s[j];
    a[1][2 + j] = a[2 + j][1] = ak[j] * c[j];
  }
  /* B_jk sin(th_j - th_k) th_k'^2 and M_jk for all rows (the last one for lambda),
     over the pairs k >= j only: B and cos are symmetric, sin antisymmetric. */
  double cor[UL_MAX_LINKS], mlast[UL_MAX_LINKS];
  const double ml2 = m * l * l;
  for (int j = 0; j < n; ++j) cor[j] = mlast[j] = 0.0; /* only the n entries in use */
  for (int j = 0; j < n; ++j) {
    const double mjj = ml2 * (n - j - 0.75) + jc;
    if (j < n - 1) a[2 + j][2 + j] = mjj;
    if (j == n - 1) mlast[j] = mjj;
    for (int k = j + 1; k < n; ++k) {
      const double b = ml2 * (n - k - 0.5); /* max(j, k) = k */
      const double cjk = c[j] * c[k] + s[j] * s[k], sjk = s[j] * c[k] - c[j] * s[k];
      const double mjk = b * cjk;
      cor[j] += b * sjk * thd[k] * thd[k];
      cor[k] -= b * sjk * thd[j] * thd[j];
      if (k < n - 1) {
        a[2 + j][2 + k] = a[2 + k][2 + j] = mjk;
      } else {
        mlast[j] = mjk; /* column of the prescribed angle */
      }
    }
  }
  for (int j = 0; j < n - 1; ++j) rhs[2 + j] = gen[j] - cor[j] - mlast[j] * thdd_last;

  double x[UL_MAX_Q];
  memcpy(x, rhs, sizeof(double) * nq);
  if (!chol_solve(nq, a, x)) return UL_ERR_NUMERIC;

  /* Actuator torque from the theta_N row (eq 2.13). */
  double lam = ak[n - 1] * (-s[n - 1] * x[0] + c[n - 1] * x[1]) + cor[n - 1] - gen[n - 1] +
               mlast[n - 1] * thdd_last;
  for (int k = 0; k < n - 1; ++k) lam += mlast[k] * x[2 + k]; /* M symmetric: M_{N-1,k} = M_{k,N-1} */

  for (int i = 0; i < nq; ++i) {
    if (!isfinite(x[i])) return UL_ERR_NUMERIC;
    out->qdd[i] = x[i];
  }
  out->lambda = lam;
  out->p_actuator = lam * thd[n - 1];
  out->p_friction = p_fric;
  out->p_damping = p_damp;
  if (!isfinite(lam) || !isfinite(p_fric)) return UL_ERR_NUMERIC;
  return UL_OK;
}

/* T from the link-centre velocities directly (independent of the mass matrix above,
 * which the Lagrangian finite-difference test relies on); V from the joint angles. */
void ul_energy_parts(const ulParams* p, double t, const double* q, const double* qd,
                     double* kinetic, double* elastic) {
  const int n = p->nlink;
  const double l = p->length / n, m = p->mass / n, jc = m * l * l / 12.0;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS];
  angles(p, t, q, qd, th, thd, NULL);
  double vpx = qd[0], vpy = qd[1], tk = 0.0, ve = 0.0;
  for (int i = 0; i < n; ++i) {
    const double si = sin(th[i]), ci = cos(th[i]);
    const double vcx = vpx - 0.5 * l * thd[i] * si, vcy = vpy + 0.5 * l * thd[i] * ci;
    tk += 0.5 * m * (vcx * vcx + vcy * vcy) + 0.5 * jc * thd[i] * thd[i];
    vpx -= l * thd[i] * si;
    vpy += l * thd[i] * ci;
  }
  for (int j = 0; j < n - 1; ++j) {
    const double phi = th[j + 1] - th[j];
    ve += 0.5 * p->stiffness[j] * phi * phi;
  }
  if (kinetic) *kinetic = tk;
  if (elastic) *elastic = ve;
}

double ul_energy(const ulParams* p, double t, const double* q, const double* qd) {
  double tk, ve;
  ul_energy_parts(p, t, q, qd, &tk, &ve);
  return tk + ve;
}
