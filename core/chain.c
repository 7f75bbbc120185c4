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
 * joint torques and the prescribed root rate. ul_chain_forward is the equations of motion:
 * the same inward pass fused with the bias forces, and the velocity-product terms; it
 * leaves the factor for linear solves with the same inertia.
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

/* Symmetric 3x3 matrices as their 6 entries: 00 01 02 11 12 22. */
enum { S00, S01, S02, S11, S12, S22 };

static void sym_of(const double a[3][3], double s[6]) {
  s[S00] = a[0][0];
  s[S01] = a[0][1];
  s[S02] = a[0][2];
  s[S11] = a[1][1];
  s[S12] = a[1][2];
  s[S22] = a[2][2];
}

static void sym_mul(const double a[6], const double x[3], double y[3]) {
  y[0] = a[S00] * x[0] + a[S01] * x[1] + a[S02] * x[2];
  y[1] = a[S01] * x[0] + a[S11] * x[1] + a[S12] * x[2];
  y[2] = a[S02] * x[0] + a[S12] * x[1] + a[S22] * x[2];
}

/* One joint of the inward pass: U = IA s, D = s.U + d, and IA becomes the articulated
 * inertia the joint passes on, IA - U U^T / D. */
static void joint_step(double ia[6], const double sj[3], double dj, double u[3], double* dout) {
  sym_mul(ia, sj, u);
  const double dd = sj[0] * u[0] + sj[1] * u[1] + sj[2] * u[2] + dj;
  const double inv = 1.0 / dd;
  ia[S00] -= u[0] * u[0] * inv;
  ia[S01] -= u[0] * u[1] * inv;
  ia[S02] -= u[0] * u[2] * inv;
  ia[S11] -= u[1] * u[1] * inv;
  ia[S12] -= u[1] * u[2] * inv;
  ia[S22] -= u[2] * u[2] * inv;
  *dout = dd;
}

static void root_close(const double ia[6], ulChainFactor* f) {
  f->IAr[0][0] = ia[S00];
  f->IAr[0][1] = f->IAr[1][0] = ia[S01];
  f->IAr[0][2] = f->IAr[2][0] = ia[S02];
  f->IAr[1][1] = ia[S11];
  f->IAr[1][2] = f->IAr[2][1] = ia[S12];
  f->IAr[2][2] = ia[S22];
  const double det = ia[S11] * ia[S22] - ia[S12] * ia[S12];
  f->root_det = det;
  f->root_inv[0][0] = ia[S22] / det;
  f->root_inv[0][1] = f->root_inv[1][0] = -ia[S12] / det;
  f->root_inv[1][1] = ia[S11] / det;
}

void ul_chain_factor(const ulChain* ch, const double (*A)[3][3], const double* dj,
                     ulChainFactor* f) {
  const int n = ch->n;
  double ia[6], ai[6];
  sym_of(A[0], ia);
  f->n = n;
  for (int j = 0; j < n - 1; ++j) {
    double s[3];
    joint_axis(ch, j, s);
    joint_step(ia, s, dj ? dj[j] : 0.0, f->U[j], &f->D[j]);
    sym_of(A[j + 1], ai);
    for (int k = 0; k < 6; ++k) ia[k] += ai[k];
  }
  root_close(ia, f);
}

void ul_chain_forward(const ulChain* ch, const double (*A)[3][3], const double (*load)[3],
                      const double* tau, double root_rate, const double (*cj)[3],
                      ulChainFactor* f, ulChainSol* out) {
  const int n = ch->n;
  double ia[6], ai[6], pa[3];
  double uj[UL_MAX_LINKS];
  sym_of(A[0], ia);
  pa[0] = -load[0][0];
  pa[1] = -load[0][1];
  pa[2] = -load[0][2];
  f->n = n;
  /* inward: articulated inertias and bias forces together */
  for (int j = 0; j < n - 1; ++j) {
    double s[3];
    joint_axis(ch, j, s);
    double* U = f->U[j];
    joint_step(ia, s, 0.0, U, &f->D[j]);
    const double uu = (tau ? tau[j] : 0.0) - (s[0] * pa[0] + s[1] * pa[1] + s[2] * pa[2]);
    uj[j] = uu;
    double ic[3];
    sym_mul(ia, cj[j], ic); /* ia is now the articulated inertia passed on */
    const double q = uu / f->D[j];
    pa[0] += ic[0] + U[0] * q - load[j + 1][0];
    pa[1] += ic[1] + U[1] * q - load[j + 1][1];
    pa[2] += ic[2] + U[2] * q - load[j + 1][2];
    sym_of(A[j + 1], ai);
    for (int k = 0; k < 6; ++k) ia[k] += ai[k];
  }
  root_close(ia, f);
  /* root and outward as in ul_chain_solve */
  const double bx = -pa[1] - f->IAr[1][0] * root_rate, by = -pa[2] - f->IAr[2][0] * root_rate;
  double a[3];
  a[0] = root_rate;
  a[1] = f->root_inv[0][0] * bx + f->root_inv[0][1] * by;
  a[2] = f->root_inv[1][0] * bx + f->root_inv[1][1] * by;
  out->lambda = f->IAr[0][0] * a[0] + f->IAr[0][1] * a[1] + f->IAr[0][2] * a[2] + pa[0];
  out->a[n - 1][0] = a[0];
  out->a[n - 1][1] = out->root_lin[0] = a[1];
  out->a[n - 1][2] = out->root_lin[1] = a[2];
  for (int j = n - 2; j >= 0; --j) {
    double s[3];
    joint_axis(ch, j, s);
    const double ap0 = a[0] + cj[j][0], ap1 = a[1] + cj[j][1], ap2 = a[2] + cj[j][2];
    const double* U = f->U[j];
    const double psi = (uj[j] - (U[0] * ap0 + U[1] * ap1 + U[2] * ap2)) / f->D[j];
    out->psi[j] = psi;
    a[0] = ap0 + s[0] * psi;
    a[1] = ap1 + s[1] * psi;
    a[2] = ap2 + s[2] * psi;
    out->a[j][0] = a[0];
    out->a[j][1] = a[1];
    out->a[j][2] = a[2];
  }
}

int ul_chain_factor_ok(const ulChainFactor* f) {
  for (int j = 0; j < f->n - 1; ++j) {
    if (!(f->D[j] > 0.0) || !isfinite(f->D[j])) return 0;
  }
  return f->root_det > 0.0 && isfinite(f->root_det);
}

void ul_chain_solve(const ulChain* ch, const ulChainFactor* f, const double (*load)[3],
                    const double* tau, double root_rate, int first, ulChainSol* out) {
  const int n = ch->n;
  double pa[3] = {0.0, 0.0, 0.0};
  double uj[UL_MAX_LINKS];
  for (int j = 0; j < first && j < n - 1; ++j) uj[j] = 0.0; /* no loads below first */
  /* inward: bias forces of the subtrees */
  for (int j = first; j < n - 1; ++j) {
    double s[3];
    joint_axis(ch, j, s);
    const double p0 = pa[0] - load[j][0], p1 = pa[1] - load[j][1], p2 = pa[2] - load[j][2];
    const double uu = (tau ? tau[j] : 0.0) - (s[0] * p0 + s[1] * p1 + s[2] * p2);
    uj[j] = uu;
    const double* U = f->U[j];
    const double q = uu / f->D[j];
    pa[0] = p0 + U[0] * q;
    pa[1] = p1 + U[1] * q;
    pa[2] = p2 + U[2] * q;
  }
  /* root: rows x, y of IA_r a_r + pA_r = (lambda, 0, 0), a_r = (root_rate, a_hat) */
  const double pr0 = pa[0] - load[n - 1][0], pr1 = pa[1] - load[n - 1][1], pr2 = pa[2] - load[n - 1][2];
  const double bx = -pr1 - f->IAr[1][0] * root_rate, by = -pr2 - f->IAr[2][0] * root_rate;
  double a[3];
  a[0] = root_rate;
  a[1] = f->root_inv[0][0] * bx + f->root_inv[0][1] * by;
  a[2] = f->root_inv[1][0] * bx + f->root_inv[1][1] * by;
  out->lambda = f->IAr[0][0] * a[0] + f->IAr[0][1] * a[1] + f->IAr[0][2] * a[2] + pr0;
  out->a[n - 1][0] = a[0];
  out->a[n - 1][1] = out->root_lin[0] = a[1];
  out->a[n - 1][2] = out->root_lin[1] = a[2];
  /* outward: joint rates and the links' spatial accelerations */
  for (int j = n - 2; j >= 0; --j) {
    double s[3];
    joint_axis(ch, j, s);
    const double* U = f->U[j];
    const double psi = (uj[j] - (U[0] * a[0] + U[1] * a[1] + U[2] * a[2])) / f->D[j];
    out->psi[j] = psi;
    a[0] += s[0] * psi;
    a[1] += s[1] * psi;
    a[2] += s[2] * psi;
    out->a[j][0] = a[0];
    out->a[j][1] = a[1];
    out->a[j][2] = a[2];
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
