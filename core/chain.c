/* The link chain in O(N): kinematics, and the solution of every linear system the model
 * needs with the chain's structure, by the articulated-body recursion (Featherstone,
 * Rigid Body Dynamics Algorithms, 2008, ch. 7) on a tree rooted at the driven link.
 *
 * Tree. The root is link N (0-based n-1, the driven link): it hangs from two massless
 * sliders (x, y of its joint point P_{N-1}) and turns with its prescribed absolute angle;
 * revolute joints run from it down to link 1, joint j (0-based, between links j and j+1)
 * at the point P_{j+1} with the relative angle psi_j = theta_j - theta_{j+1}. In these
 * coordinates the joint springs and dampers are diagonal, which is what the recursion
 * needs; results are mapped back to the coordinates of eq 2.5 (u = P_0, absolute angles).
 *
 * Planar spatial vectors (Featherstone's planar convention): motion (omega, vx, vy),
 * force (moment, fx, fy), all expressed at one reference point R = P_{N-1} with world
 * axes; R is a point fixed in space at the instant of evaluation. A link's "inertia" at R
 * is any symmetric 3x3 operator: the mass and rotational inertia for the equations of
 * motion, plus h*gamma times the derivative of the link's drag or regularised friction for
 * the linear systems of the implicit integrator, or the drag tensor alone for the
 * inertialess model. The joints add a scalar d_j each (h gamma b_j + (h gamma)^2 k_j in
 * the integrator, b_j in the inertialess model).
 *
 * ul_chain_factor runs the inward pass over the operator (articulated inertias), once per
 * operator; ul_chain_solve then solves for any loads in O(N): link forces (spatial, at R),
 * joint torques and the prescribed root rate, with or without the velocity-product terms
 * of the equations of motion.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

/* ---- kinematics ---------------------------------------------------------------- */

void ul_chain_kinematics(const ulParams* p, double t, const double* q, const double* qd,
                         ulChain* ch) {
  const int n = p->nlink;
  const double l = p->length / n;
  ch->n = n;
  ch->l = l;
  ch->m = p->mass / n;
  ch->J = ch->m * l * l / 12.0;
  for (int i = 0; i < n - 1; ++i) {
    ch->th[i] = q[2 + i];
    ch->thd[i] = qd ? qd[2 + i] : 0.0;
  }
  ul_drive(p, t, &ch->th[n - 1], &ch->thd[n - 1], &ch->thdd_drive);
  for (int i = 0; i < n; ++i) {
    ch->c[i] = cos(ch->th[i]);
    ch->s[i] = sin(ch->th[i]);
  }
  /* Joint points relative to P_0 first, then shifted to R = P_{N-1}. */
  double px = 0.0, py = 0.0, vx = qd ? qd[0] : 0.0, vy = qd ? qd[1] : 0.0;
  for (int i = 0; i <= n; ++i) {
    ch->P[i][0] = px;
    ch->P[i][1] = py;
    ch->Pd[i][0] = vx;
    ch->Pd[i][1] = vy;
    if (i == n) break;
    ch->vc[i][0] = vx - 0.5 * l * ch->thd[i] * ch->s[i];
    ch->vc[i][1] = vy + 0.5 * l * ch->thd[i] * ch->c[i];
    px += l * ch->c[i];
    py += l * ch->s[i];
    vx -= l * ch->thd[i] * ch->s[i];
    vy += l * ch->thd[i] * ch->c[i];
  }
  const double rx = ch->P[n - 1][0], ry = ch->P[n - 1][1];
  ch->R[0] = q[0] + rx;
  ch->R[1] = q[1] + ry;
  for (int i = 0; i <= n; ++i) {
    ch->P[i][0] -= rx;
    ch->P[i][1] -= ry;
  }
  for (int i = 0; i < n; ++i) {
    ch->d[i][0] = ch->P[i][0] + 0.5 * l * ch->c[i];
    ch->d[i][1] = ch->P[i][1] + 0.5 * l * ch->s[i];
  }
}

/* ---- spatial helpers --------------------------------------------------------------- */

/* A_R = X^T A_c X: a link operator given at its centre (offset d from R) moved to R;
 * X maps motion at R to motion at the centre: omega' = omega, v_c = v_R + omega perp(d). */
void ul_spatial_at(const double ac[3][3], const double d[2], double out[3][3]) {
  const double x[3][3] = {{1.0, 0.0, 0.0}, {-d[1], 1.0, 0.0}, {d[0], 0.0, 1.0}};
  double ax[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) ax[i][j] = ac[i][0] * x[0][j] + ac[i][1] * x[1][j] + ac[i][2] * x[2][j];
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[i][j] = x[0][i] * ax[0][j] + x[1][i] * ax[1][j] + x[2][i] * ax[2][j];
  }
}

/* Rigid link of mass m and central inertia J at offset d: the closed form of ul_spatial_at. */
void ul_spatial_inertia(double m, double J, const double d[2], double out[3][3]) {
  out[0][0] = J + m * (d[0] * d[0] + d[1] * d[1]);
  out[0][1] = out[1][0] = -m * d[1];
  out[0][2] = out[2][0] = m * d[0];
  out[1][1] = out[2][2] = m;
  out[1][2] = out[2][1] = 0.0;
}

/* Twist of link i at R from its centre velocity vc and rate w: (w, vc - w perp(d)). */
static void twist_at_r(const double vc[2], double w, const double d[2], double out[3]) {
  out[0] = w;
  out[1] = vc[0] + w * d[1];
  out[2] = vc[1] - w * d[0];
}

/* ---- articulated-body recursion -------------------------------------------------- */

/* Motion subspace of joint j (revolute at P_{j+1}), at R: (1, P_y, -P_x). */
static void joint_axis(const ulChain* ch, int j, double s[3]) {
  s[0] = 1.0;
  s[1] = ch->P[j + 1][1];
  s[2] = -ch->P[j + 1][0];
}

void ul_chain_factor(const ulChain* ch, const double (*A)[3][3], const double* dj,
                     ulChainFactor* f) {
  const int n = ch->n;
  double ia[3][3];
  memcpy(ia, A[0], sizeof ia);
  f->n = n;
  for (int j = 0; j < n - 1; ++j) {
    double s[3];
    joint_axis(ch, j, s);
    double* u = f->U[j];
    for (int r = 0; r < 3; ++r) u[r] = ia[r][0] * s[0] + ia[r][1] * s[1] + ia[r][2] * s[2];
    const double dd = s[0] * u[0] + s[1] * u[1] + s[2] * u[2] + (dj ? dj[j] : 0.0);
    f->D[j] = dd;
    /* articulated inertia passed to the parent, plus the parent's own */
    double (*pa)[3] = f->Ia[j];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pa[r][c] = ia[r][c] - u[r] * u[c] / dd;
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) ia[r][c] = pa[r][c] + A[j + 1][r][c];
    }
  }
  memcpy(f->IAr, ia, sizeof ia);
  const double det = ia[1][1] * ia[2][2] - ia[1][2] * ia[2][1];
  f->root_det = det;
  f->root_inv[0][0] = ia[2][2] / det;
  f->root_inv[0][1] = -ia[1][2] / det;
  f->root_inv[1][0] = -ia[2][1] / det;
  f->root_inv[1][1] = ia[1][1] / det;
}

int ul_chain_factor_ok(const ulChainFactor* f) {
  for (int j = 0; j < f->n - 1; ++j) {
    if (!(f->D[j] > 0.0) || !isfinite(f->D[j])) return 0;
  }
  return f->root_det > 0.0 && isfinite(f->root_det);
}

void ul_chain_solve(const ulChain* ch, const ulChainFactor* f, const double (*load)[3],
                    const double* tau, double root_rate, const double (*cj)[3], int first,
                    ulChainSol* out) {
  const int n = ch->n;
  double pa[3] = {0.0, 0.0, 0.0};
  double uj[UL_MAX_LINKS];
  for (int j = 0; j < first && j < n - 1; ++j) uj[j] = 0.0; /* no loads below first */
  /* inward: bias forces of the subtrees */
  for (int j = first; j < n - 1; ++j) {
    double s[3], pA[3];
    joint_axis(ch, j, s);
    for (int r = 0; r < 3; ++r) pA[r] = -load[j][r] + pa[r];
    const double uu = (tau ? tau[j] : 0.0) - (s[0] * pA[0] + s[1] * pA[1] + s[2] * pA[2]);
    uj[j] = uu;
    const double* U = f->U[j];
    for (int r = 0; r < 3; ++r) pa[r] = pA[r] + U[r] * uu / f->D[j];
    if (cj) {
      const double (*Ia)[3] = f->Ia[j];
      for (int r = 0; r < 3; ++r) pa[r] += Ia[r][0] * cj[j][0] + Ia[r][1] * cj[j][1] + Ia[r][2] * cj[j][2];
    }
  }
  /* root: rows x, y of IA_r a_r + pA_r = (lambda, 0, 0), a_r = (root_rate, a_hat) */
  double pr[3];
  for (int r = 0; r < 3; ++r) pr[r] = -load[n - 1][r] + pa[r];
  const double bx = -pr[1] - f->IAr[1][0] * root_rate, by = -pr[2] - f->IAr[2][0] * root_rate;
  double a[3];
  a[0] = root_rate;
  a[1] = f->root_inv[0][0] * bx + f->root_inv[0][1] * by;
  a[2] = f->root_inv[1][0] * bx + f->root_inv[1][1] * by;
  out->lambda = f->IAr[0][0] * a[0] + f->IAr[0][1] * a[1] + f->IAr[0][2] * a[2] + pr[0];
  memcpy(out->a[n - 1], a, sizeof a);
  out->root_lin[0] = a[1];
  out->root_lin[1] = a[2];
  /* outward: joint rates and the links' spatial accelerations */
  for (int j = n - 2; j >= 0; --j) {
    double s[3], ap[3];
    joint_axis(ch, j, s);
    for (int r = 0; r < 3; ++r) ap[r] = a[r] + (cj ? cj[j][r] : 0.0);
    const double* U = f->U[j];
    const double psi = (uj[j] - (U[0] * ap[0] + U[1] * ap[1] + U[2] * ap[2])) / f->D[j];
    out->psi[j] = psi;
    for (int r = 0; r < 3; ++r) a[r] = ap[r] + s[r] * psi;
    memcpy(out->a[j], a, sizeof a);
  }
}

/* ---- coordinates of eq 2.5 ----------------------------------------------------------- */

void ul_chain_to_q(const ulChain* ch, const ulChainSol* sol, const double root_point[2],
                   int with_centripetal, double* x) {
  const int n = ch->n;
  const double l = ch->l;
  double th = 0.0; /* rate (or acceleration) of link j, from the root down */
  double rdd[UL_MAX_LINKS];
  rdd[n - 1] = sol->a[n - 1][0];
  th = rdd[n - 1];
  for (int j = n - 2; j >= 0; --j) {
    th += sol->psi[j];
    rdd[j] = th;
  }
  /* P_0 = P_{N-1} - sum_{k<N-1} l t_k */
  double ax = root_point[0], ay = root_point[1];
  for (int k = 0; k < n - 1; ++k) {
    ax += l * rdd[k] * ch->s[k];
    ay -= l * rdd[k] * ch->c[k];
    if (with_centripetal) {
      const double w2 = ch->thd[k] * ch->thd[k];
      ax += l * w2 * ch->c[k];
      ay += l * w2 * ch->s[k];
    }
  }
  x[0] = ax;
  x[1] = ay;
  for (int k = 0; k < n - 1; ++k) x[2 + k] = rdd[k];
}

void ul_chain_twists(const ulChain* ch, const double* x, double xn, double (*tw)[3]) {
  const int n = ch->n;
  const double l = ch->l;
  double vx = x[0], vy = x[1];
  for (int i = 0; i < n; ++i) {
    const double w = (i < n - 1) ? x[2 + i] : xn;
    const double vc[2] = {vx - 0.5 * l * w * ch->s[i], vy + 0.5 * l * w * ch->c[i]};
    twist_at_r(vc, w, ch->d[i], tw[i]);
    vx -= l * w * ch->s[i];
    vy += l * w * ch->c[i];
  }
}

void ul_chain_load_q(const ulChain* ch, const double* g, double (*load)[3]) {
  const int n = ch->n;
  for (int i = 0; i < n; ++i) load[i][0] = load[i][1] = load[i][2] = 0.0;
  /* a force (g_u1, g_u2) at P_0 on link 1, a pure torque g_theta_k on each free link */
  const double* p0 = ch->P[0];
  load[0][0] = p0[0] * g[1] - p0[1] * g[0];
  load[0][1] = g[0];
  load[0][2] = g[1];
  for (int k = 0; k < n - 1; ++k) load[k][0] += g[2 + k];
}

void ul_chain_centre_twist(const ulChain* ch, int i, double out[3]) {
  twist_at_r(ch->vc[i], ch->thd[i], ch->d[i], out);
}
