/* Internal to the Bullet twin (bullet_twin.cpp): its constraint rows and the solver that
 * solves them. C++ only; no Bullet type leaves src/bullet/.
 *
 * Every force of the twin that is stiff at the twin's step is a constraint row solved at
 * the end-of-step velocities (backward Euler), never an explicit force:
 *  - LinkRows, per link, in the link's own horizontal frame (tangent, normal) and about z:
 *    rows 0, 1 the dry friction: a "tanh row" (applied mode: impulse -B tanh(v1 / eps),
 *    B = mu m g dt, the regularised law of the native model evaluated at the end of the
 *    step) or a Coulomb row (contact mode: velocity 0 within the bounds +-B, true
 *    stiction); rows 2, 3, 4 the viscous drag -c v1 as soft rows.
 *  - JointRows, per joint: the damper -b q1' (and, for stiff overdamped bodies, the
 *    spring) as a soft row on the joint velocity.
 *  - DriveMotor: Bullet's joint motor that puts the driven link on its prescribed angle.
 * TwinSolver solves all rows of a step exactly (Newton on the same equations Bullet's
 * Gauss-Seidel sweeps iterate) and falls back to Bullet's own sweeps only when that
 * fails; with ground contacts (bullet.normal_load = ground) it is Bullet's solver. */
#ifndef UL_TWIN_ROWS_H
#define UL_TWIN_ROWS_H

#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <BulletDynamics/Featherstone/btMultiBodySolverConstraint.h>

#include <vector>

namespace ulb {

constexpr double kHuge = 1e30; /* "unbounded" impulse / velocity limits */

/* What a row asks of the solver this step (body units). A linear row drives its
 * velocity J u1 + s lambda to target within the impulse bounds [lo, hi]: s = 0 is a hard
 * row (a Coulomb row: target 0, bounds -+mu N dt), s > 0 a soft one, lambda = (target -
 * J u1) / s, which with s = 1 / (h c) is the impulse of a force -c v evaluated at the end
 * of the step. eps > 0 makes it a tanh row: lambda = -hi tanh(J u1 / eps). */
struct RowSpec {
  bool active = false;
  double lo = -kHuge, hi = kHuge;
  double target = 0.0;
  double s = 0.0;
  double eps = 0.0;
};

/* Rows at the centre of one link: 0 tangent and 1 normal (dry friction: tanh or Coulomb),
 * 2 tangent, 3 normal, 4 rotation (viscous drag). The row frame is the link's own at the
 * start of the step. The twin sets each row's spec before every step; the Jacobian of
 * each row of the last solve is kept for the energy ledger. */
class LinkRows : public btMultiBodyConstraint {
 public:
  static constexpr int kRows = 5;
  LinkRows(btMultiBody* body, int link);
  void finalizeMultiDof() override;
  int getIslandIdA() const override;
  int getIslandIdB() const override { return -1; }
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;
  void debugDraw(btIDebugDraw*) override {}

  RowSpec& spec(int r) { return spec_[r]; }
  const RowSpec& spec(int r) const { return spec_[r]; }
  const std::vector<double>& jac(int r) const { return jac_[r]; } /* 6 + dofs entries */

 private:
  RowSpec spec_[kRows];
  std::vector<double> jac_[kRows];
};

/* One soft row per joint of the chain, on the joint velocity of Bullet link links[j]. */
class JointRows : public btMultiBodyConstraint {
 public:
  JointRows(btMultiBody* body, std::vector<int> links);
  void finalizeMultiDof() override;
  int getIslandIdA() const override;
  int getIslandIdB() const override { return getIslandIdA(); }
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;
  void debugDraw(btIDebugDraw*) override {}

  RowSpec& spec(size_t r) { return spec_[r]; }
  const RowSpec& spec(size_t r) const { return spec_[r]; }
  size_t size() const { return links_.size(); }

 private:
  std::vector<int> links_;
  std::vector<RowSpec> spec_;
};

/* The drive: Bullet's joint motor, placed in the island of the body's colliders
 * (Bullet 3.24's motor takes the island of its own link's collider; the driven joint's
 * link may have none, and a constraint in no island never reaches the solver). */
class DriveMotor : public btMultiBodyJointMotor {
 public:
  DriveMotor(btMultiBody* body, int link) : btMultiBodyJointMotor(body, link, 0.0, kHuge) {}
  int getIslandIdA() const override;
  int getIslandIdB() const override { return getIslandIdA(); }
};

/* Bullet's multibody constraint solver, with the twin's rows solved exactly.
 *
 * Without contact rows, the first sweep of every solve is replaced by solve_direct():
 * the rows r = 0..m-1 of the body have velocities v = v_free + A lambda, A = J M^-1 J^T
 * from Bullet's Jacobians and unit-impulse responses; a linear row satisfies the box
 * complementarity problem of (A lambda)_r + s_r lambda_r = e_r within [lo, hi] (the fixed
 * point of Bullet's resolveSingleConstraintRowGeneric: s = cfm / D, e = rhs / D), a tanh
 * row v_r = eps_r z_r with lambda_r = -B_r tanh(z_r). A semismooth Newton iteration on
 * (lambda of the linear rows, z of the tanh rows) with a backtracking line search on the
 * squared residual solves it to 1e-13 of the body's velocity scale, or to the rounding
 * error of each row's own terms where that is larger (a stiff explicit force, such as
 * the joint spring's -k q0 at h sqrt(k / J) >> 1, puts free velocities far above the
 * body's scale into e, and 1e-13 is then below what a double resolves: Newton stalled
 * at 1.1e-13 on the light filament and handed the step to the sweeps, which diverged);
 * it is warm-started
 * from the last step's impulses, so a step takes one to three iterations. Hard rows get a
 * compliance of 1e-11 of their own response, so that redundant rows (every link stuck
 * and the drive) leave the system regular. If Newton fails, or there are contact rows,
 * Bullet's Gauss-Seidel sweeps run instead, with tanh rows solved exactly per row. */
class TwinSolver : public btMultiBodyConstraintSolver {
 public:
  double warm_scale = 1.0; /* warm starts: last impulse times this (this step / the last) */
  long solves = 0, sweeps = 0, newton = 0, fallbacks = 0;

 protected:
  btScalar solveSingleIteration(int iteration, btCollisionObject** bodies, int numBodies,
                                btPersistentManifold** manifoldPtr, int numManifolds,
                                btTypedConstraint** constraints, int numConstraints,
                                const btContactSolverInfo& info, btIDebugDraw* debugDrawer) override;

 private:
  bool solve_direct();
  double residual(const std::vector<double>& x, std::vector<double>& F, int m);
  void warm();
  btScalar resolve_tanh(btMultiBodySolverConstraint& c);
  void apply(btMultiBodySolverConstraint& c, double dl, int nd);

  std::vector<double> jac_, unit_, A_, lam_, z_, F_, Fn_, J_, dx_, x0_;
  std::vector<double> s_, e_, rel_, eps_, B_, lo_, hi_;
  std::vector<int> kind_, piv_, active_;
};

/* Marks a row filled by fillMultiBodyConstraint as a tanh row for TwinSolver (free
 * velocity in m_rhs, width in m_friction > 0, warm start of z in m_rhsPenetration). */
void make_tanh(btMultiBodySolverConstraint& c, double rel_vel, double eps);
/* Gives a row filled by fillMultiBodyConstraint the compliance s (velocity per impulse). */
void make_soft(btMultiBodySolverConstraint& c, double rel_vel, double target, double s);

}  // namespace ulb

#endif /* UL_TWIN_ROWS_H */
