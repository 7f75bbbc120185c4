/* The reduced model's physics: the drive, the pose, the full nonlinear Euler-Lagrange
 * equations (eq 2.4) with the actuator torque of the driven row (eq 2.13), and the energy
 * U = T + V of eq 2.15.
 *
 * The equations of motion are solved in O(N) by the articulated-body recursion of
 * chain.c (the chain rooted at the driven link), which gives the same accelerations as
 * assembling the mass matrix of eq 2.4 in the coordinates of eq 2.5,
 *   M_uu = M I,  M_u,k = a_k n_k,  a_k = m l (N - k - 1/2),
 *   M_jk = B_jk cos(th_j - th_k) + J delta_jk,  B_jk = m l^2 (N - max(j,k) - 1/2) (j != k),
 *   m l^2 (N - j - 3/4) (j = k),
 * and solving for the free accelerations (the test suite checks both against an
 * independent finite-difference Lagrangian). lambda, the torque that keeps link N on its
 * prescribed angle, is the moment the root of the recursion needs about P_{N-1}: an
 * external torque on link N alone, which is the generalised force of eq 2.13 (varying
 * theta_N with u and theta_1..theta_{N-1} fixed moves link N only).
 */
#include <math.h>
#include <string.h>

#include "internal.h"

void ul_drive(const ulParams* p, double t, double* th, double* thd, double* thdd) {
  const double s = sin(p->omega * t), c = cos(p->omega * t);
  if (th) *th = p->phase + p->amplitude * s;
  if (thd) *thd = p->amplitude * p->omega * c;
  if (thdd) *thdd = -p->amplitude * p->omega * p->omega * s;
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

void ul_joint_torques(const ulParams* p, const ulChain* ch, double* tau) {
  for (int j = 0; j < ch->n - 1; ++j) {
    const double psi = ch->th[j] - ch->th[j + 1], psid = ch->thd[j] - ch->thd[j + 1];
    tau[j] = -p->stiffness[j] * psi - p->damping[j] * psid;
  }
}

double ul_damping_power(const ulParams* p, const ulChain* ch) {
  double pw = 0.0;
  for (int j = 0; j < ch->n - 1; ++j) {
    const double psid = ch->thd[j] - ch->thd[j + 1];
    pw += p->damping[j] * psid * psid;
  }
  return pw;
}

ulStatus ul_forward(const ulParams* p, const ulChain* ch, const double (*fext)[3], ulChainFactor* fac,
                    ulChainSol* sol_out, double* qdd, double* lambda) {
  const int n = ch->n;
  double A[UL_MAX_LINKS][3][3], load[UL_MAX_LINKS][3], cj[UL_MAX_LINKS][3], tau[UL_MAX_LINKS];
  ulChainSol sol_local;
  ulChainSol* sol = sol_out ? sol_out : &sol_local;
  for (int i = 0; i < n; ++i) {
    ul_spatial_inertia(ch->m, ch->J, ch->d[i], A[i]);
    /* external force at R minus the velocity-product (gyroscopic) force v x* (I v) */
    double v[3], h[3];
    ul_chain_centre_twist(ch, i, v);
    for (int r = 0; r < 3; ++r) h[r] = A[i][r][0] * v[0] + A[i][r][1] * v[1] + A[i][r][2] * v[2];
    const double gyro[3] = {-v[2] * h[1] + v[1] * h[2], -v[0] * h[2], v[0] * h[1]};
    const double* d = ch->d[i];
    load[i][0] = fext[i][2] + d[0] * fext[i][1] - d[1] * fext[i][0] - gyro[0];
    load[i][1] = fext[i][0] - gyro[1];
    load[i][2] = fext[i][1] - gyro[2];
  }
  /* velocity-product accelerations of the joints: (0, Pd_y, -Pd_x) psi' at P_{j+1} */
  for (int j = 0; j < n - 1; ++j) {
    const double psid = ch->thd[j] - ch->thd[j + 1];
    cj[j][0] = 0.0;
    cj[j][1] = ch->Pd[j + 1][1] * psid;
    cj[j][2] = -ch->Pd[j + 1][0] * psid;
  }
  ul_joint_torques(p, ch, tau);
  ul_chain_forward(ch, (const double (*)[3][3])A, (const double (*)[3])load, tau, ch->thdd_drive,
                   (const double (*)[3])cj, fac, sol);
  if (!ul_chain_factor_ok(fac)) return UL_ERR_NUMERIC;
  /* classical acceleration of P_{N-1}: the spatial one minus omega x (0, Pd) terms */
  const double w = ch->thd[n - 1];
  const double* vp = ch->Pd[n - 1];
  const double ap[2] = {sol->root_lin[0] - w * vp[1], sol->root_lin[1] + w * vp[0]};
  ul_chain_to_q(ch, sol, ap, 1, qdd);
  *lambda = sol->lambda;
  for (int i = 0; i < n + 1; ++i) {
    if (!isfinite(qdd[i])) return UL_ERR_NUMERIC;
  }
  return isfinite(*lambda) ? UL_OK : UL_ERR_NUMERIC;
}

/* Link forces of all laws (world frame, at the centres), and their power. */
static double link_forces(const ulParams* p, const ulChain* ch, double (*fext)[3]) {
  double pw = 0.0;
  for (int i = 0; i < ch->n; ++i) {
    const double c = ch->c[i], s = ch->s[i];
    const double* vc = ch->vc[i];
    double ft, fn, tq;
    ul_link_force(p, ch->m, ch->l, vc[0] * c + vc[1] * s, -vc[0] * s + vc[1] * c, ch->thd[i], &ft,
                  &fn, &tq);
    fext[i][0] = ft * c - fn * s;
    fext[i][1] = ft * s + fn * c;
    fext[i][2] = tq;
    pw -= fext[i][0] * vc[0] + fext[i][1] * vc[1] + tq * ch->thd[i];
  }
  return pw;
}

ulStatus ul_dynamics_eval(const ulParams* p, double t, const double* q, const double* qd,
                          ulDynamics* out) {
  const int n = p->nlink;
  if (n < 2 || n > UL_MAX_LINKS) return UL_ERR_ARG; /* params are validated; this tells the compiler */
  ulChain ch;
  ulChainFactor fac;
  double fext[UL_MAX_LINKS][3], lam = 0.0;
  ul_chain_kinematics(p, t, q, qd, &ch);
  const double p_fric = link_forces(p, &ch, fext);
  ulStatus st = ul_forward(p, &ch, (const double (*)[3])fext, &fac, NULL, out->qdd, &lam);
  if (st != UL_OK) return st;
  out->lambda = lam;
  out->p_actuator = lam * ch.thd[n - 1];
  out->p_friction = p_fric;
  out->p_damping = ul_damping_power(p, &ch);
  return isfinite(p_fric) ? UL_OK : UL_ERR_NUMERIC;
}

/* T from the link-centre velocities directly (independent of the recursion above, which
 * the Lagrangian finite-difference test relies on); V from the joint angles. */
void ul_energy_parts(const ulParams* p, double t, const double* q, const double* qd,
                     double* kinetic, double* elastic) {
  const int n = p->nlink;
  const double l = p->length / n, m = p->mass / n, jc = m * l * l / 12.0;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS];
  for (int i = 0; i < n - 1; ++i) {
    th[i] = q[2 + i];
    thd[i] = qd[2 + i];
  }
  ul_drive(p, t, &th[n - 1], &thd[n - 1], NULL);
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
