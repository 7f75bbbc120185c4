/* The Bullet twin's constraint rows and their solver (twin_rows.h). */
#include "twin_rows.h"

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace ulb {

namespace {

/* The exact solve's residual target, velocity in body units (L omega = 1): far below
   anything a metric sees. */
constexpr double kTol = 1e-13;

/* The island of the body's colliders (every link of the twin has one). */
int body_island(const btMultiBody* mb) {
  for (int i = 0; i < mb->getNumLinks(); ++i) {
    if (mb->getLink(i).m_collider) return mb->getLink(i).m_collider->getIslandTag();
  }
  return -1;
}

/* The root z of z + K tanh(z) = A (K >= 0): increasing in z and concave for z > 0, so
 * Newton from a start left of the root (A >= 0; the other sign by symmetry) climbs to it
 * monotonically. z_warm is used when it is such a start. */
double tanh_root(double A, double K, double z_warm) {
  const double sa = A < 0.0 ? -1.0 : 1.0;
  A = std::fabs(A);
  if (A == 0.0) return 0.0;
  double z = std::fmax(A - K, A / (1.0 + K));
  const double zw = sa * z_warm;
  if (zw > z && zw + K * std::tanh(zw) - A <= 0.0) z = zw;
  for (int it = 0; it < 60; ++it) {
    const double t = std::tanh(z);
    const double dz = (A - z - K * t) / (1.0 + K * (1.0 - t * t));
    z += dz;
    if (std::fabs(dz) <= 1e-12 * (1.0 + std::fabs(z))) break;
  }
  return sa * z;
}

/* Solves M x = b in place (M row-major m x m, destroyed; partial pivoting). */
void lu_solve(std::vector<double>& M, std::vector<int>& piv, std::vector<double>& b, int m) {
  const size_t n = static_cast<size_t>(m);
  for (size_t k = 0; k < n; ++k) {
    size_t p = k;
    double best = std::fabs(M[k * n + k]);
    for (size_t i = k + 1; i < n; ++i) {
      const double a = std::fabs(M[i * n + k]);
      if (a > best) {
        best = a;
        p = i;
      }
    }
    piv[k] = static_cast<int>(p);
    if (p != k) {
      for (size_t j = 0; j < n; ++j) std::swap(M[k * n + j], M[p * n + j]);
      std::swap(b[k], b[p]);
    }
    const double d = M[k * n + k];
    if (d == 0.0) continue;
    for (size_t i = k + 1; i < n; ++i) {
      const double f = M[i * n + k] / d;
      if (f == 0.0) continue;
      for (size_t j = k + 1; j < n; ++j) M[i * n + j] -= f * M[k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (size_t ii = n; ii-- > 0;) {
    double acc = b[ii];
    for (size_t j = ii + 1; j < n; ++j) acc -= M[ii * n + j] * b[j];
    const double d = M[ii * n + ii];
    b[ii] = (d != 0.0) ? acc / d : 0.0;
  }
}

}  // namespace

void make_tanh(btMultiBodySolverConstraint& c, double rel_vel, double eps) {
  c.m_rhs = rel_vel;
  c.m_friction = eps;
  c.m_cfm = 0.0;
  c.m_rhsPenetration = 0.0;
}

/* In btMultiBodyConstraintSolver a row's update is d lambda = rhs - lambda cfm - (J du) D,
 * so with D = 1 / (J M^-1 J^T + s), rhs = (target - J u) D and cfm = s D the fixed point
 * is J u1 + s lambda = target and each Gauss-Seidel update is exact for its own row
 * (fillMultiBodyConstraint leaves cfm = 0 and D = 1 / (J M^-1 J^T)). */
void make_soft(btMultiBodySolverConstraint& c, double rel_vel, double target, double s) {
  if (s <= 0.0 || c.m_jacDiagABInv <= 0.0) return;
  const double d = 1.0 / c.m_jacDiagABInv;
  const double D = 1.0 / (d + s);
  c.m_jacDiagABInv = D;
  c.m_rhs = (target - rel_vel) * D;
  c.m_cfm = s * D;
}

/* ---- LinkRows ---------------------------------------------------------------------- */

LinkRows::LinkRows(btMultiBody* body, int link)
    : btMultiBodyConstraint(body, nullptr, link, -1, kRows, false, MAX_MULTIBODY_CONSTRAINT_TYPE) {
  finalizeMultiDof();
}

void LinkRows::finalizeMultiDof() {
  allocateJacobiansMultiDof();
  m_numDofsFinalized = m_jacSizeBoth;
  for (auto& j : jac_) j.assign(static_cast<size_t>(m_jacSizeA), 0.0);
}

int LinkRows::getIslandIdA() const {
  const btMultiBodyLinkCollider* col = m_bodyA->getLink(m_linkA).m_collider;
  return col ? col->getIslandTag() : -1;
}

void LinkRows::createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                                    const btContactSolverInfo& info) {
  if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
  const btVector3 centre = m_bodyA->localPosToWorld(m_linkA, btVector3(0, 0, 0));
  btVector3 t = m_bodyA->localDirToWorld(m_linkA, btVector3(1, 0, 0));
  t.setZ(0);
  t.normalize();
  const btVector3 n(-t.y(), t.x(), 0);
  const btVector3 zero(0, 0, 0), up(0, 0, 1);
  for (int r = 0; r < kRows; ++r) {
    const RowSpec& sp = spec_[r];
    if (!sp.active) {
      internalSetAppliedImpulse(r, 0.0); /* no warm start from a row not used last step */
      continue;
    }
    const bool ang = (r == 4);
    const btVector3 lin = ang ? zero : ((r == 0 || r == 2) ? t : n);
    const btVector3 angv = ang ? up : zero;
    m_bodyA->fillConstraintJacobianMultiDof(m_linkA, centre, angv, lin, jacobianA(r), data.scratch_r,
                                            data.scratch_v, data.scratch_m);
    std::copy(jacobianA(r), jacobianA(r) + m_jacSizeA, jac_[r].begin());
    btMultiBodySolverConstraint& c = rows.expandNonInitializing();
    c.m_solverBodyIdA = data.m_fixedBodyId;
    c.m_solverBodyIdB = data.m_fixedBodyId;
    const double rel = fillMultiBodyConstraint(c, data, jacobianA(r), nullptr, angv, lin, centre, centre, 0,
                                               info, sp.lo, sp.hi, ang, 1, true, sp.target);
    if (sp.eps > 0.0) {
      make_tanh(c, rel, sp.eps);
    } else {
      make_soft(c, rel, sp.target, sp.s);
    }
    c.m_orgConstraint = this;
    c.m_orgDofIndex = r;
  }
}

/* ---- JointRows --------------------------------------------------------------------- */

JointRows::JointRows(btMultiBody* body, std::vector<int> links)
    : btMultiBodyConstraint(body, nullptr, links.empty() ? 0 : links[0], -1, static_cast<int>(links.size()),
                            false, MAX_MULTIBODY_CONSTRAINT_TYPE),
      links_(std::move(links)),
      spec_(links_.size()) {
  finalizeMultiDof();
}

void JointRows::finalizeMultiDof() {
  allocateJacobiansMultiDof();
  m_numDofsFinalized = m_jacSizeBoth;
}

int JointRows::getIslandIdA() const { return body_island(m_bodyA); }

void JointRows::createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                                     const btContactSolverInfo& info) {
  if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
  const btVector3 zero(0, 0, 0);
  for (size_t r = 0; r < links_.size(); ++r) {
    const RowSpec& sp = spec_[r];
    const int ri = static_cast<int>(r);
    if (!sp.active) {
      internalSetAppliedImpulse(ri, 0.0);
      continue;
    }
    btScalar* jac = jacobianA(ri);
    std::fill(jac, jac + m_jacSizeA, 0.0);
    jac[6 + links_[r]] = 1.0;
    btMultiBodySolverConstraint& c = rows.expandNonInitializing();
    c.m_solverBodyIdA = data.m_fixedBodyId;
    c.m_solverBodyIdB = data.m_fixedBodyId;
    const double rel = fillMultiBodyConstraint(c, data, jac, nullptr, zero, zero, zero, zero, 0, info, sp.lo,
                                               sp.hi, true, 1, true, sp.target);
    make_soft(c, rel, sp.target, sp.s);
    c.m_orgConstraint = this;
    c.m_orgDofIndex = ri;
  }
}

int DriveMotor::getIslandIdA() const { return body_island(m_bodyA); }

/* ---- TwinSolver -------------------------------------------------------------------- */

btScalar TwinSolver::solveSingleIteration(int iteration, btCollisionObject** bodies, int numBodies,
                                          btPersistentManifold** manifoldPtr, int numManifolds,
                                          btTypedConstraint** constraints, int numConstraints,
                                          const btContactSolverInfo& info, btIDebugDraw* debugDrawer) {
  sweeps++;
  const bool contacts = m_multiBodyNormalContactConstraints.size() > 0;
  if (iteration == 0) {
    solves++;
    if (!contacts) {
      if (solve_direct()) return 0; /* exact: the iterations stop here */
      fallbacks++;
      /* the direct solve leaves every row at zero impulse and the velocities untouched */
    }
    warm();
  }
  bool tanh_rows = false;
  for (int j = 0; j < m_multiBodyNonContactConstraints.size() && !tanh_rows; ++j) {
    tanh_rows = m_multiBodyNonContactConstraints[j].m_friction > 0;
  }
  if (!tanh_rows) {
    return btMultiBodyConstraintSolver::solveSingleIteration(iteration, bodies, numBodies, manifoldPtr,
                                                             numManifolds, constraints, numConstraints, info,
                                                             debugDrawer);
  }
  /* Bullet's sweep over the non-contact rows with the tanh rows solved exactly per row
     (tanh rows come only from applied friction, which has no contact rows) */
  btScalar resid = btSequentialImpulseConstraintSolver::solveSingleIteration(
      iteration, bodies, numBodies, manifoldPtr, numManifolds, constraints, numConstraints, info, debugDrawer);
  btScalar nc = 0;
  const int nr = m_multiBodyNonContactConstraints.size();
  for (int i = 0; i < info.m_numNonContactInnerIterations; ++i) {
    nc = 0;
    for (int j = 0; j < nr; ++j) {
      const int index = (iteration & 1) ? j : nr - 1 - j;
      btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[index];
      const btScalar r = (c.m_friction > 0) ? resolve_tanh(c) : resolveSingleConstraintRowGeneric(c);
      nc = btMax(nc, r * r);
      if (c.m_multiBodyA) c.m_multiBodyA->setPosUpdated(false);
      if (c.m_multiBodyB) c.m_multiBodyB->setPosUpdated(false);
    }
  }
  return btMax(resid, nc);
}

/* The velocity change of an impulse dl on row c, as resolveSingleConstraintRowGeneric
 * makes it: into the solver's delta velocities and (btMultiBodyConstraintSolver.h defines
 * DIRECTLY_UPDATE_VELOCITY_DURING_SOLVER_ITERATIONS) into the body's velocities. */
void TwinSolver::apply(btMultiBodySolverConstraint& c, double dl, int nd) {
  applyDeltaVee(&m_data.m_deltaVelocitiesUnitImpulse[c.m_jacAindex], dl, c.m_deltaVelAindex, nd);
  c.m_multiBodyA->applyDeltaVeeMultiDof2(&m_data.m_deltaVelocitiesUnitImpulse[c.m_jacAindex], dl);
  if (c.m_multiBodyB) {
    applyDeltaVee(&m_data.m_deltaVelocitiesUnitImpulse[c.m_jacBindex], dl, c.m_deltaVelBindex, nd);
    c.m_multiBodyB->applyDeltaVeeMultiDof2(&m_data.m_deltaVelocitiesUnitImpulse[c.m_jacBindex], dl);
  }
}

/* Every non-contact row starts at its constraint's impulse of the last step (a row a
 * constraint did not use holds 0). */
void TwinSolver::warm() {
  for (int j = 0; j < m_multiBodyNonContactConstraints.size(); ++j) {
    btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[j];
    if (!c.m_orgConstraint || !c.m_multiBodyA) continue;
    double lam = c.m_orgConstraint->getAppliedImpulse(c.m_orgDofIndex) * warm_scale;
    lam = std::fmin(std::fmax(lam, c.m_lowerLimit), c.m_upperLimit);
    if (!(lam != 0.0) || !std::isfinite(lam)) continue;
    c.m_appliedImpulse = lam;
    apply(c, lam, c.m_multiBodyA->getNumDofs() + 6);
    if (c.m_friction > 0) {
      const double x = std::fmin(std::fmax(-lam / c.m_upperLimit, -1.0 + 1e-15), 1.0 - 1e-15);
      c.m_rhsPenetration = std::atanh(x);
    }
  }
}

/* One tanh row in a sweep: its own impulse exactly, the others held. */
btScalar TwinSolver::resolve_tanh(btMultiBodySolverConstraint& c) {
  if (!(c.m_jacDiagABInv > 0) || !c.m_multiBodyA) return 0;
  const int ndof = c.m_multiBodyA->getNumDofs() + 6;
  const btScalar* jac = &m_data.m_jacobians[c.m_jacAindex];
  const btScalar* dv = &m_data.m_deltaVelocities[c.m_deltaVelAindex];
  double jdv = 0.0;
  for (int i = 0; i < ndof; ++i) jdv += jac[i] * dv[i];
  const double d = 1.0 / c.m_jacDiagABInv, lam = c.m_appliedImpulse;
  const double B = c.m_upperLimit, eps = c.m_friction;
  const double a = c.m_rhs + jdv - d * lam; /* the row's velocity without its own impulse */
  const double z = tanh_root(a / eps, d * B / eps, c.m_rhsPenetration);
  c.m_rhsPenetration = z;
  const double lam1 = -B * std::tanh(z);
  const double dl = lam1 - lam;
  c.m_appliedImpulse = lam1;
  apply(c, dl, ndof);
  return dl * d;
}

/* The residuals F(x) of the rows at the unknowns x (lambda of linear rows, z of tanh
 * rows), in velocity units; fills lam_ (every row's impulse) and active_ (linear rows at
 * a bound). A linear row with bounds [lo, hi] is written as F = A_ii (lambda - mid(lo,
 * lambda - w / A_ii, hi)), w = (A lambda)_i + s_i lambda_i - e_i, which is w inside the
 * bounds. Returns max_i |F_i| / tol_i, the test of convergence (<= 1), with tol_i =
 * max(kTol, gamma_n sum_i), where sum_i is the sum of the magnitudes of the n = m + 2
 * terms that make up F_i and gamma_n = n u / (1 - n u) (u the unit roundoff) bounds the
 * rounding error of such a sum (Higham, Accuracy and Stability of Numerical Algorithms,
 * eq. 3.5): below it F_i is rounding noise. */
double TwinSolver::residual(const std::vector<double>& x, std::vector<double>& F, int m) {
  const size_t M = static_cast<size_t>(m);
  for (size_t i = 0; i < M; ++i) lam_[i] = (kind_[i] == 2) ? -B_[i] * std::tanh(x[i]) : (kind_[i] == 1 ? x[i] : 0.0);
  const double u = 0.5 * DBL_EPSILON, gamma = (m + 2) * u / (1.0 - (m + 2) * u);
  double over = 0.0;
  for (size_t i = 0; i < M; ++i) {
    if (kind_[i] == 0) {
      F[i] = 0.0;
      continue;
    }
    const double* a = &A_[i * M];
    double v = 0.0, va = 0.0;
    for (size_t c = 0; c < M; ++c) {
      v += a[c] * lam_[c];
      va += std::fabs(a[c] * lam_[c]);
    }
    double terms; /* sum of the magnitudes of F_i's terms */
    if (kind_[i] == 2) {
      F[i] = rel_[i] + v - eps_[i] * x[i];
      terms = std::fabs(rel_[i]) + va + std::fabs(eps_[i] * x[i]);
    } else {
      const double w = v + s_[i] * lam_[i] - e_[i];
      const double aii = a[i];
      const double trial = lam_[i] - w / aii;
      if (trial <= lo_[i]) {
        F[i] = aii * (lam_[i] - lo_[i]);
        terms = aii * (std::fabs(lam_[i]) + std::fabs(lo_[i]));
        active_[i] = 1;
      } else if (trial >= hi_[i]) {
        F[i] = aii * (lam_[i] - hi_[i]);
        terms = aii * (std::fabs(lam_[i]) + std::fabs(hi_[i]));
        active_[i] = 1;
      } else {
        F[i] = w;
        terms = va + std::fabs(s_[i] * lam_[i]) + std::fabs(e_[i]);
        active_[i] = 0;
      }
    }
    over = std::fmax(over, std::fabs(F[i]) / std::fmax(kTol, gamma * terms));
  }
  return over;
}

bool TwinSolver::solve_direct() {
  const int m = m_multiBodyNonContactConstraints.size();
  if (m == 0) return true;
  btMultiBody* mb = m_multiBodyNonContactConstraints[0].m_multiBodyA;
  if (!mb) return false;
  const int nd = mb->getNumDofs() + 6;
  const size_t M = static_cast<size_t>(m), ND = static_cast<size_t>(nd);
  jac_.assign(M * ND, 0.0);
  unit_.assign(M * ND, 0.0);
  A_.resize(M * M);
  lam_.assign(M, 0.0);
  z_.assign(M, 0.0);
  F_.resize(M);
  Fn_.resize(M);
  J_.resize(M * M);
  dx_.resize(M);
  x0_.resize(M);
  kind_.assign(M, 0);
  active_.assign(M, 0);
  piv_.resize(M);
  s_.assign(M, 0.0);
  e_.assign(M, 0.0);
  rel_.assign(M, 0.0);
  eps_.assign(M, 0.0);
  B_.assign(M, 0.0);
  lo_.assign(M, 0.0);
  hi_.assign(M, 0.0);
  int dv_index = -1;
  for (size_t i = 0; i < M; ++i) {
    const btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[static_cast<int>(i)];
    if (c.m_multiBodyA != mb || (c.m_multiBodyB && c.m_multiBodyB != mb)) return false;
    if (dv_index < 0) dv_index = c.m_deltaVelAindex;
    if (c.m_deltaVelAindex != dv_index || (c.m_multiBodyB && c.m_deltaVelBindex != dv_index)) return false;
    for (size_t k = 0; k < ND; ++k) {
      jac_[i * ND + k] = m_data.m_jacobians[static_cast<int>(static_cast<size_t>(c.m_jacAindex) + k)];
      unit_[i * ND + k] = m_data.m_deltaVelocitiesUnitImpulse[static_cast<int>(static_cast<size_t>(c.m_jacAindex) + k)];
      if (c.m_multiBodyB) {
        jac_[i * ND + k] += m_data.m_jacobians[static_cast<int>(static_cast<size_t>(c.m_jacBindex) + k)];
        unit_[i * ND + k] +=
            m_data.m_deltaVelocitiesUnitImpulse[static_cast<int>(static_cast<size_t>(c.m_jacBindex) + k)];
      }
    }
  }
  for (size_t r = 0; r < M; ++r) {
    for (size_t c = 0; c <= r; ++c) {
      double a = 0.0;
      for (size_t k = 0; k < ND; ++k) a += jac_[r * ND + k] * unit_[c * ND + k];
      A_[r * M + c] = a;
      A_[c * M + r] = a;
    }
  }
  for (size_t i = 0; i < M; ++i) {
    const btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[static_cast<int>(i)];
    if (!(c.m_jacDiagABInv > 0) || !(A_[i * M + i] > 0)) continue; /* a degenerate row: impulse 0 */
    double warm0 = c.m_orgConstraint ? c.m_orgConstraint->getAppliedImpulse(c.m_orgDofIndex) * warm_scale : 0.0;
    if (!std::isfinite(warm0)) warm0 = 0.0;
    if (c.m_friction > 0) {
      kind_[i] = 2;
      rel_[i] = c.m_rhs;
      eps_[i] = c.m_friction;
      B_[i] = c.m_upperLimit;
      const double x = std::fmin(std::fmax(-warm0 / B_[i], -1.0 + 1e-15), 1.0 - 1e-15);
      z_[i] = std::atanh(x);
    } else {
      kind_[i] = 1;
      s_[i] = c.m_cfm / c.m_jacDiagABInv;
      e_[i] = c.m_rhs / c.m_jacDiagABInv;
      lo_[i] = c.m_lowerLimit;
      hi_[i] = c.m_upperLimit;
      if (s_[i] <= 0.0) s_[i] = 1e-11 * A_[i * M + i];
      z_[i] = std::fmin(std::fmax(warm0, lo_[i]), hi_[i]);
    }
  }
  double over = residual(z_, F_, m);
  bool ok = over <= 1.0;
  for (int it = 0; it < 60 && !ok; ++it) {
    newton++;
    for (size_t r = 0; r < M; ++r) {
      const bool clamped = kind_[r] == 1 && active_[r];
      for (size_t c = 0; c < M; ++c) {
        double jv;
        if (kind_[r] == 0 || clamped) {
          jv = (r == c) ? (kind_[r] == 0 ? 1.0 : A_[r * M + r]) : 0.0;
        } else if (kind_[c] == 0) {
          jv = 0.0;
        } else if (kind_[c] == 2) {
          const double ch = std::cosh(z_[c]);
          jv = -A_[r * M + c] * B_[c] / (ch * ch);
          if (r == c) jv -= eps_[r];
        } else {
          jv = A_[r * M + c];
          if (r == c) jv += s_[r];
        }
        J_[r * M + c] = jv;
      }
      dx_[r] = -F_[r];
    }
    lu_solve(J_, piv_, dx_, m);
    double f0 = 0.0;
    for (size_t r = 0; r < M; ++r) f0 += F_[r] * F_[r];
    x0_ = z_;
    double t = 1.0, on = over;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      for (size_t r = 0; r < M; ++r) z_[r] = x0_[r] + t * dx_[r];
      on = residual(z_, Fn_, m);
      double f1 = 0.0;
      for (size_t r = 0; r < M; ++r) f1 += Fn_[r] * Fn_[r];
      if (std::isfinite(f1) && f1 <= (1.0 - 1e-4 * t) * f0) {
        accepted = true;
        break;
      }
      t *= 0.5;
    }
    if (!accepted) break;
    std::swap(F_, Fn_);
    over = on;
    ok = over <= 1.0;
  }
  if (!ok) return false;
  residual(z_, F_, m); /* lam_ at the solution */
  for (size_t i = 0; i < M; ++i) {
    btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[static_cast<int>(i)];
    const double lam = lam_[i];
    c.m_appliedImpulse = lam;
    if (c.m_friction > 0) c.m_rhsPenetration = z_[i];
    if (lam != 0.0) apply(c, lam, nd);
  }
  return true;
}

}  // namespace ulb
