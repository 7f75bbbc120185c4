/* undulab Bullet twin: the reduced model's body in Bullet's Featherstone multibody.
 *
 * This file builds the btMultiBody (carriers, chain, drive motor, colliders and
 * per-link Coulomb rows in contact mode), steps it with the paper's environment
 * forces, keeps the energy ledger from Bullet's own impulses and velocities, and
 * runs its protocols through core's ul_run_stepper (the twin is a ulStepper, so it
 * measures exactly like the native model). See ul/bullet.h for the model; the
 * traps of Debian's Bullet 3.24 it avoids are listed in dependency-notes.md
 * (float64 build, forces piling up across substeps, link damping 0.04, Bullet's
 * own anisotropic friction on multibody links, one link carrying all the weight),
 * plus four found here:
 *  - setSplitIslands(false) passes the multibody solver the number of typed
 *    constraints as the number of multibody constraints: motors and custom rows
 *    are silently dropped. Islands stay split; every link has a collider.
 *  - btMultiBodyJointMotor takes the island of its own link's collider; a motor on a
 *    link without one is never solved (and its impulse storage never allocated).
 *    DriveMotor below reports the island of the body's colliders.
 *  - a multibody constraint's rows are created only when its island reaches the
 *    solver, so with no collider at all nothing is solved.
 *  - the articulated-body algorithm sets 1/D = 0 for D < SIMD_EPSILON (2.2e-16): in SI
 *    the joints of a C. elegans-sized body (m l^2 ~ 2e-16 kg m^2) freeze. Bullet runs
 *    in body units (ulbWorld::Units).
 *
 * Index conventions. The native model numbers links 1..N from the free end to the
 * driven end. The multibody is rooted at the driven end: chain index k = 0..N-1 is
 * native link N-k (0-based native index i = N-1-k). Bullet link 0 and 1 are the x
 * and y carriers; in applied mode chain link k is Bullet link 2+k; in contact mode
 * chain link k has a massless planar frame (revolute z, Bullet link 2+2k) carrying
 * the link's mass on a vertical slider (Bullet link 3+2k). Every link has one degree
 * of freedom, so Bullet link L's velocity sits at entry 6+L of the velocity vector.
 */
#include <btBulletDynamicsCommon.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <BulletDynamics/Featherstone/btMultiBodySolverConstraint.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <stdexcept>
#include <vector>

#include "bullet_testing.h"
#include "ul/bullet.h"

#ifndef BT_USE_DOUBLE_PRECISION
#error "the Bullet twin needs the float64 build of Bullet (pkg-config bullet-float64)"
#endif
static_assert(sizeof(btScalar) == sizeof(double), "btScalar must be double");

namespace {

/* ---- small helpers --------------------------------------------------------------- */


/* Turns an exception escaping a body into UL_ERR_BACKEND with its message. */
ulStatus backend_error(char* err, size_t err_sz) {
  try {
    throw;
  } catch (const std::bad_alloc&) {
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "bullet twin: out of memory");
  } catch (const std::exception& e) {
    return ul_fail(UL_ERR_BACKEND, err, err_sz, "bullet twin: %s", e.what());
  } catch (...) {
    return ul_fail(UL_ERR_BACKEND, err, err_sz, "bullet twin: unknown C++ exception");
  }
}

constexpr double kHuge = 1e30;           /* "unbounded" impulse / velocity limits */
constexpr double kSphereFraction = 0.1;  /* contact sphere radius / link length */
constexpr int kGroupGround = 1, kGroupLinks = 2;
/* Energy-balance gap (relative, ul_sample_check) beyond which a run is lost: the twin's
 * ledger is first order in dt (residual ~3e-6 at the default step), so a gap of 5% of
 * the energy scale only comes from an unstable step. */
constexpr double kBalanceTol = 0.05;

/* ---- per-link anisotropic Coulomb rows (contact mode) ---------------------------- */

/* Two rows acting at the centre of one link: along the link's own horizontal
 * tangent and normal, target velocity 0, impulse bounded by +-mu N dt per row
 * (the per-component Coulomb law of eq 2.8 with true stiction). The bounds are set
 * before each step from the link's normal load of the previous step (Bullet's
 * contact impulses); the Jacobian of each row is kept for the energy ledger. */
class LinkFriction : public btMultiBodyConstraint {
 public:
  LinkFriction(btMultiBody* body, int link)
      : btMultiBodyConstraint(body, nullptr, link, -1, 2, false, MAX_MULTIBODY_CONSTRAINT_TYPE) {
    finalizeMultiDof();
  }

  void finalizeMultiDof() override {
    allocateJacobiansMultiDof();
    m_numDofsFinalized = m_jacSizeBoth;
    for (auto& j : jac_) j.assign(static_cast<size_t>(m_jacSizeA), 0.0);
  }

  int getIslandIdA() const override {
    const btMultiBodyLinkCollider* col = m_bodyA->getLink(m_linkA).m_collider;
    return col ? col->getIslandTag() : -1;
  }
  int getIslandIdB() const override { return -1; }

  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override {
    if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
    const btVector3 centre = m_bodyA->localPosToWorld(m_linkA, btVector3(0, 0, 0));
    btVector3 t = m_bodyA->localDirToWorld(m_linkA, btVector3(1, 0, 0));
    t.setZ(0);
    t.normalize();
    const btVector3 n(-t.y(), t.x(), 0);
    for (int r = 0; r < 2; ++r) {
      const btVector3 dir = (r == 0) ? t : n;
      m_bodyA->fillContactJacobianMultiDof(m_linkA, centre, dir, jacobianA(r), data.scratch_r,
                                           data.scratch_v, data.scratch_m);
      std::copy(jacobianA(r), jacobianA(r) + m_jacSizeA, jac_[r].begin());
      btMultiBodySolverConstraint& c = rows.expandNonInitializing();
      c.m_solverBodyIdA = data.m_fixedBodyId;
      c.m_solverBodyIdB = data.m_fixedBodyId;
      fillMultiBodyConstraint(c, data, jacobianA(r), nullptr, btVector3(0, 0, 0), dir, centre,
                              centre, 0, info, -bound_[r], bound_[r], false, 1, true, 0);
      c.m_orgConstraint = this;
      c.m_orgDofIndex = r;
    }
  }

  void debugDraw(btIDebugDraw*) override {}

  /* Impulse bounds of the tangent (0) and normal (1) rows for the next step, N s. */
  void set_bounds(double bt, double bn) {
    bound_[0] = bt;
    bound_[1] = bn;
  }
  /* Jacobian of row r from the last solve (6 + dofs entries). */
  const std::vector<double>& jac(int r) const { return jac_[r]; }

 private:
  double bound_[2] = {0.0, 0.0};
  std::vector<double> jac_[2];
};

/* The drive: Bullet's joint motor, placed in the island of the body's colliders.
 * (Bullet 3.24's motor takes the island of its own link's collider; in contact mode
 * the driven joint belongs to a massless frame without one, and a constraint in no
 * island never reaches the solver.) */
class DriveMotor : public btMultiBodyJointMotor {
 public:
  DriveMotor(btMultiBody* body, int link) : btMultiBodyJointMotor(body, link, 0.0, kHuge) {}
  int getIslandIdA() const override {
    for (int i = 0; i < m_bodyA->getNumLinks(); ++i) {
      if (m_bodyA->getLink(i).m_collider) return m_bodyA->getLink(i).m_collider->getIslandTag();
    }
    return -1;
  }
  int getIslandIdB() const override { return getIslandIdA(); }
};

/* ---- what to build ----------------------------------------------------------------- */

struct Spec {
  int n = 0;             /* links in the chain */
  bool driven = true;    /* motor on the root link (native link N) */
  double l = 0, m = 0;   /* link length m, mass kg */
  double theta[UL_MAX_LINKS] = {0};  /* absolute angles, native order (index n-1 = root), rad */
  double pivot[2] = {0, 0};          /* tail point of the root link (P_{N-1}), m */
  double v_pivot[2] = {0, 0};        /* its velocity, m/s */
  double w_root = 0;     /* angular rate of the root link, rad/s (others start at rest) */
};

}  // namespace

/* ---- the world ------------------------------------------------------------------------ */

struct ulbWorld {
  ulParams p{};          /* as given: drive, metrics */
  ulParams pf{};         /* environment forces applied in the callback (mu_n perturbed; in
                            contact mode only the viscous part of a hybrid environment) */
  bool apply_env = true; /* pf contributes forces */
  ulbOptions o{};
  bool contact = false;
  Spec s;                /* SI */
  double inertia = 0;    /* m l^2 / 12, kg m^2 */
  double mu_t = 0, mu_n = 0; /* contact rows' coefficients */
  double period = 1;     /* s */

  /* Bullet works in body units: length L, mass M, time 1/omega. Bullet 3.24's
     articulated-body algorithm sets 1/D = 0 for a joint whose articulated inertia D is
     below SIMD_EPSILON (2.2e-16), and a C. elegans link (m l^2 ~ 2e-16 kg m^2) would
     freeze in SI; contact thresholds (0.02 m breaking distance) are absolute lengths
     too. In body units every quantity Bullet sees is of order 1. Everything outside
     Bullet (params, forces from ul_link_force, the ledger, samples) stays SI. */
  struct Units {
    double len = 1, mass = 1, time = 1;       /* m, kg, s */
    double vel = 1, force = 1, energy = 1;    /* m/s, N, J (= N m, torque) */
  } un;

  /* Bullet objects: infrastructure first, bodies next; the destructor takes them out
     of the world and deletes them in reverse order. */
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btSphereShape> sphere;
  std::unique_ptr<btStaticPlaneShape> plane;
  std::unique_ptr<btRigidBody> ground;
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::unique_ptr<DriveMotor> motor;
  std::vector<std::unique_ptr<LinkFriction>> rows;

  /* state and ledger (SI) */
  double t = 0;          /* s */
  long steps = 0;
  double work = 0, diss_f = 0, diss_d = 0, push_work = 0; /* J */
  double u0 = 0, e_scale = 0;                             /* J */
  double track_err = 0, h_min = 0, h_max = 0;             /* rad, s, s */
  double load_min = 1, load_max = 1;  /* normal load / weight, extremes after the first cycle */
  double jac_check = 0;  /* largest |Q.qd - sum F.v| / sum |F.v| seen (test hook) */
  std::vector<double> load; /* normal load per chain link from the last step, body units */
  btVector3 push{0, 0, 0};  /* probe only: constant force on the root link centre, body units */

  /* scratch, sized once */
  mutable std::vector<btVector3> omega, vel;
  std::vector<double> v0, vm, q_f, q_push, jac;
  btAlignedObjectArray<btScalar> scratch_r;
  btAlignedObjectArray<btVector3> scratch_v;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_o;

  ~ulbWorld() {
    if (world) {
      for (auto& r : rows) world->removeMultiBodyConstraint(r.get());
      if (motor) world->removeMultiBodyConstraint(motor.get());
      for (auto& c : colliders) world->removeCollisionObject(c.get());
      if (mb) world->removeMultiBody(mb.get());
      if (ground) world->removeRigidBody(ground.get());
    }
    rows.clear();
    motor.reset();
    world.reset();
    colliders.clear();
    mb.reset();
    ground.reset();
    plane.reset();
    sphere.reset();
    solver.reset();
    broadphase.reset();
    dispatcher.reset();
    config.reset();
  }

  /* Bullet link index of chain link k's planar (yaw) joint and of its mass. */
  int yaw_link(int k) const { return contact ? 2 + 2 * k : 2 + k; }
  int mass_link(int k) const { return contact ? 3 + 2 * k : 2 + k; }
  int ndof() const { return 6 + mb->getNumDofs(); }
  static int dof(int link) { return 6 + link; }
  /* Native joint index (0-based, between native links j and j+1) of chain joint k >= 1. */
  int native_joint(int k) const { return s.n - 1 - k; }
};

namespace {

/* Absolute angles from Bullet's joint positions (native order), rad. */
void angles(const ulbWorld* w, double* th) {
  const int n = w->s.n;
  double a = w->mb->getJointPos(w->yaw_link(0));
  th[n - 1] = a;
  for (int k = 1; k < n; ++k) {
    a += w->mb->getJointPos(w->yaw_link(k));
    th[n - 1 - k] = a;
  }
}

/* Kinetic energy from Bullet's link masses, inertias and velocities plus the joints'
 * elastic energy, J. */
void energy_parts(const ulbWorld* w, double* kinetic, double* elastic) {
  btMultiBody* mb = w->mb.get();
  mb->compTreeLinkVelocities(w->omega.data(), w->vel.data());
  double tk = 0.0;
  for (int k = 0; k < w->s.n; ++k) {
    const int L = w->mass_link(k);
    const btVector3& v = w->vel[static_cast<size_t>(L) + 1];
    const btVector3& om = w->omega[static_cast<size_t>(L) + 1];
    const btVector3& in = mb->getLinkInertia(L);
    tk += 0.5 * mb->getLinkMass(L) * v.length2() +
          0.5 * (in.x() * om.x() * om.x() + in.y() * om.y() * om.y() + in.z() * om.z() * om.z());
  }
  double ve = 0.0;
  for (int k = 1; k < w->s.n; ++k) {
    const double q = mb->getJointPos(w->yaw_link(k));
    ve += 0.5 * w->p.stiffness[w->native_joint(k)] * q * q;
  }
  *kinetic = tk * w->un.energy;
  *elastic = ve;
}

double energy(const ulbWorld* w) {
  double tk, ve;
  energy_parts(w, &tk, &ve);
  return tk + ve;
}

/* Sum of the contact solver's normal impulses on each chain link's sphere in the
 * last step, body units. */
void normal_impulses(const ulbWorld* w, std::vector<double>& out) {
  std::fill(out.begin(), out.end(), 0.0);
  btDispatcher* d = w->world->getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* man = d->getManifoldByIndexInternal(i);
    const btMultiBodyLinkCollider* col = btMultiBodyLinkCollider::upcast(man->getBody0());
    if (!col) col = btMultiBodyLinkCollider::upcast(man->getBody1());
    if (!col || col->m_multiBody != w->mb.get()) continue;
    const int k = (col->m_link - 3) / 2;
    if (k < 0 || k >= w->s.n || w->mass_link(k) != col->m_link) continue;
    for (int c = 0; c < man->getNumContacts(); ++c) {
      out[static_cast<size_t>(k)] += man->getContactPoint(c).getAppliedImpulse();
    }
  }
}

/* The default step: ULB_DT_DEFAULT, capped at 0.5 / w_fast for bodies whose explicit
 * joint springs, joint dampers or viscous drag are fast (semi-implicit Euler is stable
 * to dt w < 2; the cap keeps a factor 4). w_fast = max_j sqrt(k_j / J) + b_j / J + c_n l / m
 * with J = m l^2 / 12 the smallest link inertia. Dry friction is not in w_fast: its
 * regularised sgn chatters at coarse steps but stays bounded (the dt study shows the
 * metrics converging through it). */
double default_dt(const ulParams& p) {
  const int n = p.nlink;
  const double l = p.length / n, m = p.mass / n, jc = m * l * l / 12.0;
  double w_fast = 0.0;
  for (int j = 0; j < n - 1; ++j) {
    w_fast = std::fmax(w_fast, std::sqrt(p.stiffness[j] / jc) + p.damping[j] / jc);
  }
  if (p.env != UL_ENV_DRY) w_fast += p.c_n * l / m;
  const double period = 2.0 * UL_PI / p.omega;
  double dt = ULB_DT_DEFAULT;
  if (w_fast > 0.0) dt = std::fmin(dt, 0.5 / w_fast);
  return std::fmin(dt, period / 16.0);
}

ulStatus check_options(const ulParams& p, const ulbOptions& o, char* err, size_t err_sz) {
  const double period = 2.0 * UL_PI / p.omega;
  if (!(std::isfinite(o.dt) && o.dt >= 0.0 && o.dt <= period / 16.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                "bullet.dt must be 0 (default) or in (0, period/16 = %g] s (got %g)", period / 16.0,
                o.dt);
  }
  if (o.friction < 0 || o.friction >= ULB_FRICTION_COUNT) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet.friction must be applied or contact");
  }
  if (o.friction == ULB_FRICTION_CONTACT && p.env == UL_ENV_VISCOUS) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                "bullet.friction = contact needs a dry or hybrid environment (got viscous): a "
                "viscous medium has no contact normal load");
  }
  if (o.solver_iterations < 1 || o.solver_iterations > 100000) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet solver iterations must be in [1, 100000] (got %d)",
                o.solver_iterations);
  }
  if (!(std::isfinite(o.test_scale_mu_n) && o.test_scale_mu_n >= 0.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "test_scale_mu_n must be finite and >= 0 (got %g)",
                o.test_scale_mu_n);
  }
  return UL_OK;
}

/* Builds the Bullet side of w from w->s (w->p, w->o, w->contact, w->un already set). */
void build(ulbWorld* w) {
  const Spec& s = w->s;
  const auto& un = w->un;
  const int n = s.n;
  w->config.reset(new btDefaultCollisionConfiguration());
  w->dispatcher.reset(new btCollisionDispatcher(w->config.get()));
  w->broadphase.reset(new btDbvtBroadphase());
  w->solver.reset(new btMultiBodyConstraintSolver());
  w->world.reset(new btMultiBodyDynamicsWorld(w->dispatcher.get(), w->broadphase.get(),
                                              w->solver.get(), w->config.get()));
  btMultiBodyDynamicsWorld* world = w->world.get();
  const double g = w->p.gravity * un.time * un.time / un.len;
  world->setGravity(w->contact ? btVector3(0, 0, -g) : btVector3(0, 0, 0));
  /* Islands stay split (Bullet's default): in 3.24 the unsplit path hands the multibody
     solver the count of typed constraints instead of multibody constraints, which drops
     the drive motor and the Coulomb rows. Every link therefore has a collider, so that
     the body forms an island that carries its multibody constraints to the solver. */
  btContactSolverInfo& si = world->getSolverInfo();
  si.m_numIterations = w->o.solver_iterations;
  /* The iterations stop early once the squared velocity corrections of a sweep fall
     below (1e-9 L omega)^2 (L omega = 1 in body units): far below what any metric sees. */
  si.m_leastSquaresResidualThreshold = 1e-18;

  /* Links: x and y carriers (massless), then the chain. Inertia in each link's frame
     (x along the link, z up): m l^2/12 in the plane, a slender rod's about its axis. */
  const double l = s.l / un.len, m = s.m / un.mass, jz = w->inertia / (un.mass * un.len * un.len);
  const double r = kSphereFraction * l;
  const double z0 = w->contact ? r : 0.0;
  const btVector3 in_link(0.5 * m * r * r, jz, jz);
  const btVector3 zero(0, 0, 0);
  const btQuaternion id = btQuaternion::getIdentity();
  const int nl = 2 + (w->contact ? 2 : 1) * n;
  w->mb.reset(new btMultiBody(nl, 0.0, zero, true, false));
  btMultiBody* mb = w->mb.get();
  mb->setBasePos(btVector3(0, 0, z0));
  mb->setWorldToBaseRot(id);
  mb->setupPrismatic(0, 0.0, zero, -1, id, btVector3(1, 0, 0), zero, zero, true);
  mb->setupPrismatic(1, 0.0, zero, 0, id, btVector3(0, 1, 0), zero, zero, true);
  for (int k = 0; k < n; ++k) {
    const int parent = (k == 0) ? 1 : w->yaw_link(k - 1);
    const btVector3 at_parent = (k == 0) ? zero : btVector3(-0.5 * l, 0, 0);
    const btVector3 to_com = (k == 0) ? btVector3(0.5 * l, 0, 0) : btVector3(-0.5 * l, 0, 0);
    if (w->contact) {
      mb->setupRevolute(w->yaw_link(k), 0.0, zero, parent, id, btVector3(0, 0, 1), at_parent, to_com, true);
      mb->setupPrismatic(w->mass_link(k), m, in_link, w->yaw_link(k), id, btVector3(0, 0, 1), zero,
                         zero, true);
    } else {
      mb->setupRevolute(w->yaw_link(k), m, in_link, parent, id, btVector3(0, 0, 1), at_parent, to_com,
                        true);
    }
  }
  mb->finalizeMultiDof();
  mb->setLinearDamping(0.0); /* Bullet's default 0.04 would dissipate energy the ledger misses */
  mb->setAngularDamping(0.0);
  mb->setMaxCoordinateVelocity(kHuge);
  mb->setMaxAppliedImpulse(kHuge);
  mb->setHasSelfCollision(false);
  mb->setCanSleep(false);

  /* Initial state. */
  mb->setJointPos(0, s.pivot[0] / un.len);
  mb->setJointPos(1, s.pivot[1] / un.len);
  mb->setJointVel(0, s.v_pivot[0] / un.vel);
  mb->setJointVel(1, s.v_pivot[1] / un.vel);
  mb->setJointPos(w->yaw_link(0), s.theta[n - 1]);
  mb->setJointVel(w->yaw_link(0), s.w_root * un.time);
  for (int k = 1; k < n; ++k) {
    mb->setJointPos(w->yaw_link(k), s.theta[n - 1 - k] - s.theta[n - k]);
    mb->setJointVel(w->yaw_link(k), (k == 1) ? -s.w_root * un.time : 0.0);
  }
  world->addMultiBody(mb);

  /* A sphere at each link centre (applied mode: colliding with nothing, only to form
     the island); contact mode adds the ground plane and the Coulomb rows. */
  w->load.assign(static_cast<size_t>(n), m * g);
  if (w->contact) {
    w->plane.reset(new btStaticPlaneShape(btVector3(0, 0, 1), 0));
    btRigidBody::btRigidBodyConstructionInfo ci(0.0, nullptr, w->plane.get(), zero);
    ci.m_friction = 0.0;
    ci.m_restitution = 0.0;
    w->ground.reset(new btRigidBody(ci));
    world->addRigidBody(w->ground.get(), kGroupGround, kGroupLinks);
  }
  w->sphere.reset(new btSphereShape(r));
  for (int k = 0; k < n; ++k) {
    const int L = w->mass_link(k);
    std::unique_ptr<btMultiBodyLinkCollider> col(new btMultiBodyLinkCollider(mb, L));
    col->setCollisionShape(w->sphere.get());
    col->setFriction(0.0); /* friction comes from the per-link rows, never from Bullet */
    col->setRollingFriction(0.0);
    col->setSpinningFriction(0.0);
    col->setRestitution(0.0);
    col->setActivationState(DISABLE_DEACTIVATION);
    world->addCollisionObject(col.get(), kGroupLinks, w->contact ? kGroupGround : 0);
    mb->getLink(L).m_collider = col.get();
    w->colliders.push_back(std::move(col));
    if (w->contact) {
      w->rows.emplace_back(new LinkFriction(mb, L));
      world->addMultiBodyConstraint(w->rows.back().get());
    }
  }
  mb->updateCollisionObjectWorldTransforms(w->scratch_q, w->scratch_o);

  /* Drive: a position servo on the root joint that lands on the target at the end of
     the step: rhs velocity = kp erp (target - q) / dt + qd + kd (0 - qd) = (target - q) / dt. */
  if (s.driven) {
    w->motor.reset(new DriveMotor(mb, w->yaw_link(0)));
    w->motor->finalizeMultiDof(); /* allocates the impulse storage read by the ledger */
    w->motor->setErp(1.0);
    w->motor->setRhsClamp(SIMD_INFINITY);
    w->motor->setVelocityTarget(0.0, 1.0);
    w->motor->setPositionTarget(s.theta[n - 1], 1.0);
    world->addMultiBodyConstraint(w->motor.get());
  }

  const size_t nd = static_cast<size_t>(w->ndof());
  w->omega.assign(static_cast<size_t>(nl) + 1, btVector3(0, 0, 0));
  w->vel.assign(static_cast<size_t>(nl) + 1, btVector3(0, 0, 0));
  w->v0.assign(nd, 0.0);
  w->vm.assign(nd, 0.0);
  w->q_f.assign(nd, 0.0);
  w->q_push.assign(nd, 0.0);
  w->jac.assign(nd, 0.0);
}

/* Contact mode, before t = 0: one step with the body held still in the plane lets
 * the contact solver find each link's normal load; then the planar state is put
 * back exactly (the vertical sliders keep their settled state). The ledger and the
 * clock do not see this step. */
void settle(ulbWorld* w) {
  btMultiBody* mb = w->mb.get();
  const int nl = mb->getNumLinks();
  const double h = w->o.dt / w->un.time;
  std::vector<double> q(static_cast<size_t>(nl)), qd(static_cast<size_t>(nl));
  for (int L = 0; L < nl; ++L) {
    q[static_cast<size_t>(L)] = mb->getJointPos(L);
    qd[static_cast<size_t>(L)] = mb->getJointVel(L);
  }
  for (int k = 0; k < w->s.n; ++k) mb->setJointVel(w->yaw_link(k), 0.0);
  mb->setJointVel(0, 0.0);
  mb->setJointVel(1, 0.0);
  for (auto& r : w->rows) r->set_bounds(0.0, 0.0);
  if (w->motor) w->motor->setPositionTarget(mb->getJointPos(w->yaw_link(0)), 1.0);
  mb->clearForcesAndTorques();
  w->world->stepSimulation(h, 0, h);
  normal_impulses(w, w->load);
  for (double& f : w->load) f /= h;
  for (int k = 0; k < w->s.n; ++k) {
    q[static_cast<size_t>(w->mass_link(k))] = mb->getJointPos(w->mass_link(k));
    qd[static_cast<size_t>(w->mass_link(k))] = mb->getJointVel(w->mass_link(k));
  }
  for (int L = 0; L < nl; ++L) {
    mb->setJointPos(L, q[static_cast<size_t>(L)]);
    mb->setJointVel(L, qd[static_cast<size_t>(L)]);
  }
  mb->clearForcesAndTorques();
  mb->updateCollisionObjectWorldTransforms(w->scratch_q, w->scratch_o);
}

/* Finishes a world: options, units, derived constants, Bullet objects, initial ledger. */
ulbWorld* make_world(const ulParams& p, const ulbOptions& o, const Spec& s, bool contact) {
  std::unique_ptr<ulbWorld> w(new ulbWorld());
  w->p = p;
  w->o = o;
  w->contact = contact;
  w->s = s;
  w->inertia = s.m * s.l * s.l / 12.0;
  w->period = 2.0 * UL_PI / p.omega;
  w->un.len = p.length;
  w->un.mass = p.mass;
  w->un.time = 1.0 / p.omega;
  w->un.vel = w->un.len / w->un.time;
  w->un.force = w->un.mass * w->un.len / (w->un.time * w->un.time);
  w->un.energy = w->un.force * w->un.len;
  w->pf = p;
  w->pf.mu_n = p.mu_n * o.test_scale_mu_n;
  /* applied friction is the regularised law (an explicit force needs a smooth one); its
     native partner is the tanh law with the same width, contact mode's the exact law */
  w->pf.friction_law = UL_FRICTION_TANH;
  w->mu_t = p.mu_t;
  w->mu_n = p.mu_n * o.test_scale_mu_n;
  if (contact) {
    w->apply_env = (p.env == UL_ENV_HYBRID);
    w->pf.env = UL_ENV_VISCOUS;
  }
  build(w.get());
  if (contact) settle(w.get());
  w->u0 = energy(w.get());
  w->e_scale = ul_energy_scale(&p);
  return w.release();
}

/* The body of p in the native model's initial state. */
Spec body_spec(const ulParams& p) {
  Spec s;
  const int n = p.nlink;
  s.n = n;
  s.driven = true;
  s.l = p.length / n;
  s.m = p.mass / n;
  for (int i = 0; i < n - 1; ++i) s.theta[i] = p.phase + p.init_theta[i];
  double thd0 = 0.0;
  ul_drive(&p, 0.0, &s.theta[n - 1], &thd0, nullptr);
  /* COM at the origin: place P_0, then read off P_{N-1}. */
  double u[2] = {0.0, 0.0}, com[2];
  ul_body_com(&p, u, s.theta, com);
  u[0] = -com[0];
  u[1] = -com[1];
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(&p, u, s.theta, pts);
  s.pivot[0] = pts[n - 1][0];
  s.pivot[1] = pts[n - 1][1];
  s.w_root = thd0; /* free links at rest, P_{N-1} at rest, link N at its prescribed rate */
  return s;
}

ulStatus world_make(const ulParams* p, const ulbOptions* o_in, int validate, ulbWorld** out, char* err,
                    size_t err_sz) {
  *out = nullptr;
  if (!p) return ul_fail(UL_ERR_ARG, err, err_sz, "params is NULL");
  ulStatus st;
  if (validate && (st = ul_params_validate(p, err, err_sz)) != UL_OK) return st;
  ulbOptions o = o_in ? *o_in : ulb_options_default();
  if ((st = check_options(*p, o, err, err_sz)) != UL_OK) return st;
  if (o.dt == 0.0) o.dt = default_dt(*p);
  *out = make_world(*p, o, body_spec(*p), o.friction == ULB_FRICTION_CONTACT);
  return UL_OK;
}

void sample(const ulbWorld* w, ulSample* out);

/* One step of h seconds. Forces are computed in SI and handed to Bullet in body
 * units; the ledger adds every impulse times the midpoint generalised velocity. */
ulStatus step(ulbWorld* w, double h_si, char* err, size_t err_sz) {
  btMultiBody* mb = w->mb.get();
  const Spec& s = w->s;
  const auto& un = w->un;
  const int n = s.n;
  const double h = h_si / un.time; /* body units */
  const size_t nd = static_cast<size_t>(w->ndof());
  const btScalar* v = mb->getVelocityVector();
  std::copy(v, v + nd, w->v0.begin());
  mb->clearForcesAndTorques(); /* never let forces pile up across steps */

  /* Environment forces from each link's Bullet velocity (link frame: x tangent,
     y normal), applied at the centre with the moment about it; their generalised
     force q_f (Bullet's Jacobian at this configuration) feeds the ledger. */
  std::fill(w->q_f.begin(), w->q_f.end(), 0.0);
  const bool pushed = w->push.length2() > 0.0;
  if (w->apply_env || pushed) {
    mb->compTreeLinkVelocities(w->omega.data(), w->vel.data());
    double p_direct = 0.0, p_abs = 0.0;
    for (int k = 0; k < n; ++k) {
      const int L = w->mass_link(k);
      const btVector3 c = mb->localPosToWorld(L, btVector3(0, 0, 0));
      if (k == 0 && pushed) {
        mb->addLinkForce(L, w->push);
        mb->fillConstraintJacobianMultiDof(L, c, btVector3(0, 0, 0), w->push, w->q_push.data(),
                                           w->scratch_r, w->scratch_v, w->scratch_m);
      }
      if (!w->apply_env) continue;
      const btVector3& vl = w->vel[static_cast<size_t>(L) + 1];
      const double wz = w->omega[static_cast<size_t>(L) + 1].z();
      double ft = 0.0, fn = 0.0, tau = 0.0;
      ul_link_force(&w->pf, s.m, s.l, vl.x() * un.vel, vl.y() * un.vel, wz / un.time, &ft, &fn, &tau);
      ft /= un.force;
      fn /= un.force;
      tau /= un.energy;
      const btVector3 f = mb->localDirToWorld(L, btVector3(ft, fn, 0));
      const btVector3 tq(0, 0, tau);
      mb->addLinkForce(L, f);
      mb->addLinkTorque(L, tq);
      mb->fillConstraintJacobianMultiDof(L, c, tq, f, w->jac.data(), w->scratch_r, w->scratch_v,
                                         w->scratch_m);
      for (size_t i = 0; i < nd; ++i) w->q_f[i] += w->jac[i];
      p_direct += ft * vl.x() + fn * vl.y() + tau * wz;
      p_abs += std::fabs(ft * vl.x()) + std::fabs(fn * vl.y()) + std::fabs(tau * wz);
    }
    if (w->apply_env && p_abs > 0.0) {
      double p_jac = 0.0;
      for (size_t i = 0; i < nd; ++i) p_jac += w->q_f[i] * w->v0[i];
      w->jac_check = std::fmax(w->jac_check, std::fabs(p_jac - p_direct) / p_abs);
    }
  }

  /* Joint springs and dampers as joint torques. */
  for (int k = 1; k < n; ++k) {
    const int L = w->yaw_link(k), j = w->native_joint(k);
    const double tq = -w->p.stiffness[j] * mb->getJointPos(L) - w->p.damping[j] * mb->getJointVel(L) / un.time;
    mb->addJointTorque(L, tq / un.energy);
  }

  /* Drive target at the end of the step; Coulomb row bounds from the last loads. */
  double target = 0.0;
  if (w->motor) {
    ul_drive(&w->p, w->t + h_si, &target, nullptr, nullptr);
    w->motor->setPositionTarget(target, 1.0);
    w->motor->setVelocityTarget(0.0, 1.0);
  }
  for (size_t k = 0; k < w->rows.size(); ++k) {
    const double nk = std::fmax(w->load[k], 0.0);
    w->rows[k]->set_bounds(w->mu_t * nk * h, w->mu_n * nk * h);
  }

  w->world->stepSimulation(h, 0, h);

  /* Ledger (body units inside, J outside). */
  v = mb->getVelocityVector();
  for (size_t i = 0; i < nd; ++i) w->vm[i] = 0.5 * (w->v0[i] + v[i]);
  double p_env = 0.0;
  for (size_t i = 0; i < nd; ++i) p_env += w->q_f[i] * w->vm[i];
  double d_env = -p_env * h; /* energy dissipated by the environment this step */
  if (pushed) {
    double pw = 0.0;
    for (size_t i = 0; i < nd; ++i) pw += w->q_push[i] * w->vm[i];
    w->push_work += h * pw * un.energy;
  }
  if (w->contact) {
    for (size_t k = 0; k < w->rows.size(); ++k) {
      for (int r = 0; r < 2; ++r) {
        const std::vector<double>& jr = w->rows[k]->jac(r);
        double vr = 0.0;
        for (size_t i = 0; i < nd; ++i) vr += jr[i] * w->vm[i];
        d_env -= w->rows[k]->getAppliedImpulse(r) * vr;
      }
    }
    std::vector<double>& ln = w->load;
    normal_impulses(w, ln);
    const double g = w->p.gravity * un.time * un.time / un.len;
    for (int k = 0; k < n; ++k) {
      const int L = w->mass_link(k);
      const double zd = w->vm[static_cast<size_t>(ulbWorld::dof(L))];
      const double mk = mb->getLinkMass(L);
      d_env -= ln[static_cast<size_t>(k)] * zd; /* contact normal impulse */
      d_env += mk * g * h * zd;                  /* gravity */
      ln[static_cast<size_t>(k)] /= h;
      const double frac = ln[static_cast<size_t>(k)] / (mk * g);
      if (w->t > w->period) { /* after the first cycle: contacts established */
        w->load_min = std::fmin(w->load_min, frac);
        w->load_max = std::fmax(w->load_max, frac);
      }
    }
  }
  w->diss_f += d_env * un.energy;
  for (int k = 1; k < n; ++k) {
    const size_t i = static_cast<size_t>(ulbWorld::dof(w->yaw_link(k)));
    w->diss_d += h_si * w->p.damping[w->native_joint(k)] * (w->v0[i] / un.time) * (w->vm[i] / un.time);
  }
  if (w->motor) {
    const size_t i = static_cast<size_t>(ulbWorld::dof(w->yaw_link(0)));
    w->work += w->motor->getAppliedImpulse(0) * w->vm[i] * un.energy;
    w->track_err = std::fmax(w->track_err, std::fabs(mb->getJointPos(w->yaw_link(0)) - target));
  }
  w->t += h_si;
  w->steps++;
  w->h_min = (w->steps == 1) ? h_si : std::fmin(w->h_min, h_si);
  w->h_max = std::fmax(w->h_max, h_si);

  /* Blow-up detection, every step: non-finite Bullet state (which dof), then the shared
     checks of every engine (ul_sample_check: finite ledger, runaway energy, energy
     balance) at the runner's threshold, so that a diverging step is caught at once and
     the message can name bullet.dt. */
  for (size_t i = 0; i < nd; ++i) {
    if (!std::isfinite(v[i])) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz, "bullet twin: non-finite velocity (dof %zu) at t = %.9g s",
                  i, w->t);
    }
  }
  for (int L = 0; L < mb->getNumLinks(); ++L) {
    if (!std::isfinite(mb->getJointPos(L))) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                  "bullet twin: non-finite joint position (link %d) at t = %.9g s", L, w->t);
    }
  }
  ulSample smp;
  sample(w, &smp);
  smp.work += w->push_work; /* a probe's push does work too */
  const ulStatus st = ul_sample_check(&w->p, &smp, w->u0, w->e_scale, kBalanceTol, "bullet twin", err,
                                      err_sz);
  if (st != UL_OK && err && err_sz > 0) {
    const size_t len = std::strlen(err);
    std::snprintf(err + len, err_sz - len, "; bullet.dt = %g s is probably too large for this body", h_si);
  }
  return st;
}

}  // namespace

namespace {

/* Steps to exactly t_target with equal steps no longer than dt (to 1e-9). */
ulStatus advance_to(ulbWorld* w, double t_target, char* err, size_t err_sz) {
  const double remaining = t_target - w->t;
  if (remaining < -1e-12 * std::fmax(1.0, std::fabs(t_target))) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "bullet twin: cannot advance backwards from t = %g to %g s", w->t,
                t_target);
  }
  if (remaining <= 1e-12 * std::fmax(1.0, std::fabs(t_target))) return UL_OK;
  const double nsteps = std::ceil(remaining / w->o.dt - 1e-9);
  if (static_cast<double>(w->steps) + nsteps > static_cast<double>(w->p.max_steps)) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                "bullet twin: step budget run.max_steps = %ld exceeded at t = %g s (bullet.dt = %g s)",
                w->p.max_steps, w->t, w->o.dt);
  }
  const long ns = static_cast<long>(nsteps);
  const double h = remaining / nsteps, t0 = w->t;
  for (long i = 0; i < ns; ++i) {
    ulStatus st = step(w, h, err, err_sz);
    if (st != UL_OK) return st;
    w->t = (i + 1 == ns) ? t_target : t0 + static_cast<double>(i + 1) * h;
  }
  return UL_OK;
}

void sample(const ulbWorld* w, ulSample* out) {
  std::memset(out, 0, sizeof *out);
  const int n = w->s.n;
  btMultiBody* mb = w->mb.get();
  out->t = w->t;
  angles(w, out->theta);
  double cx = 0.0, cy = 0.0;
  for (int k = 0; k < n; ++k) {
    const btVector3 c = mb->localPosToWorld(w->mass_link(k), btVector3(0, 0, 0));
    cx += c.x();
    cy += c.y();
  }
  out->com[0] = cx / n * w->un.len;
  out->com[1] = cy / n * w->un.len;
  const int L1 = w->mass_link(n - 1); /* native link 1 */
  const btVector3 c1 = mb->localPosToWorld(L1, btVector3(0, 0, 0));
  const btVector3 t1 = mb->localDirToWorld(L1, btVector3(1, 0, 0));
  out->u[0] = c1.x() * w->un.len - 0.5 * w->s.l * t1.x();
  out->u[1] = c1.y() * w->un.len - 0.5 * w->s.l * t1.y();
  out->work = w->work;
  out->diss_friction = w->diss_f;
  out->diss_damping = w->diss_d;
  out->energy = energy(w);
}

void info_of(const ulbWorld* w, ulbInfo* out) {
  std::memset(out, 0, sizeof *out);
  out->dt = w->o.dt;
  out->tracking_error = w->track_err;
  out->load_min = w->load_min;
  out->load_max = w->load_max;
  out->precision = (sizeof(btScalar) == sizeof(double)) ? "double" : "single";
  out->friction = ulb_friction_name(w->o.friction);
  std::snprintf(out->version, sizeof out->version, "%d.%02d", btGetVersion() / 100, btGetVersion() % 100);
  out->steps = w->steps;
}

/* The twin as a ulStepper: core's protocol runner (ul_run_stepper) drives it exactly as
 * it drives the native model. */
ulStatus stepper_advance(void* self, double t_target, char* err, size_t err_sz) {
  try {
    return advance_to(static_cast<ulbWorld*>(self), t_target, err, err_sz);
  } catch (...) {
    return backend_error(err, err_sz);
  }
}

void stepper_sample(const void* self, ulSample* out) { sample(static_cast<const ulbWorld*>(self), out); }

void stepper_stats(const void* self, ulRunStats* out) {
  const ulbWorld* w = static_cast<const ulbWorld*>(self);
  std::memset(out, 0, sizeof *out);
  out->steps = w->steps;
  out->fevals = w->steps;
  out->h_min = w->h_min;
  out->h_max = w->h_max;
}

ulStatus run(const ulParams* p, const ulbOptions* o, ulTrajectory* traj, ulProgressFn progress, void* user,
             ulResult* out, ulbInfo* info, char* err, size_t err_sz) {
  const auto wall0 = std::chrono::steady_clock::now();
  std::memset(out, 0, sizeof *out);
  if (info) std::memset(info, 0, sizeof *info);
  ulbWorld* made = nullptr;
  ulStatus st = world_make(p, o, 1, &made, err, err_sz);
  std::unique_ptr<ulbWorld> w(made);
  if (st != UL_OK) return st;
  const ulStepper stepper = {w.get(), "bullet twin", kBalanceTol, stepper_advance, stepper_sample,
                             stepper_stats};
  st = ul_run_stepper(p, &stepper, traj, progress, user, out, err, err_sz);
  if (info) {
    info_of(w.get(), info);
    info->wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  }
  return st;
}

}  // namespace

namespace {

/* Test hooks' bodies. */
void link_frames(const ulbWorld* w, double (*centre)[3], double (*tangent)[3]) {
  const int n = w->s.n;
  for (int k = 0; k < n; ++k) {
    const int L = w->mass_link(k), i = n - 1 - k;
    const btVector3 c = w->mb->localPosToWorld(L, btVector3(0, 0, 0));
    const btVector3 t = w->mb->localDirToWorld(L, btVector3(1, 0, 0));
    for (int d = 0; d < 3; ++d) {
      if (centre) centre[i][d] = c[d] * w->un.len;
      if (tangent) tangent[i][d] = t[d];
    }
  }
}

void state_of(const ulbWorld* w, double* q, double* qd) {
  const int n = w->s.n;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS];
  angles(w, th);
  const double tu = w->un.time;
  double a = w->mb->getJointVel(w->yaw_link(0)) / tu;
  thd[n - 1] = a;
  for (int k = 1; k < n; ++k) {
    a += w->mb->getJointVel(w->yaw_link(k)) / tu;
    thd[n - 1 - k] = a;
  }
  /* P_0 = P_{N-1} - l sum_{i<N-1} t_i, velocity likewise. */
  const double l = w->s.l;
  double x = w->mb->getJointPos(0) * w->un.len, y = w->mb->getJointPos(1) * w->un.len;
  double vx = w->mb->getJointVel(0) * w->un.vel, vy = w->mb->getJointVel(1) * w->un.vel;
  for (int i = 0; i < n - 1; ++i) {
    x -= l * std::cos(th[i]);
    y -= l * std::sin(th[i]);
    vx += l * std::sin(th[i]) * thd[i];
    vy -= l * std::cos(th[i]) * thd[i];
  }
  q[0] = x;
  q[1] = y;
  qd[0] = vx;
  qd[1] = vy;
  for (int i = 0; i < n - 1; ++i) {
    q[2 + i] = th[i];
    qd[2 + i] = thd[i];
  }
}

}  // namespace

/* ---- C API ------------------------------------------------------------------------------ */

extern "C" {

double ulb_dt_default(const ulParams* p) {
  try {
    return p ? default_dt(*p) : ULB_DT_DEFAULT;
  } catch (...) {
    return ULB_DT_DEFAULT;
  }
}

int ulb_available(char* why, size_t why_sz) {
  if (why && why_sz > 0) {
    std::snprintf(why, why_sz, "Bullet %d.%02d, %s precision", btGetVersion() / 100, btGetVersion() % 100,
                  sizeof(btScalar) == sizeof(double) ? "double" : "single");
  }
  return 1;
}

ulbWorld* ulb_world_make(const ulParams* p, const ulbOptions* o, char* err, size_t err_sz) {
  try {
    ulbWorld* w = nullptr;
    world_make(p, o, 1, &w, err, err_sz);
    return w;
  } catch (...) {
    backend_error(err, err_sz);
    return nullptr;
  }
}

ulbWorld* ulb_testing_world_make(const ulParams* p, const ulbOptions* o, int validate, char* err,
                                 size_t err_sz) {
  try {
    ulbWorld* w = nullptr;
    world_make(p, o, validate, &w, err, err_sz);
    return w;
  } catch (...) {
    backend_error(err, err_sz);
    return nullptr;
  }
}

void ulb_world_free(ulbWorld* w) {
  try {
    delete w;
  } catch (...) {
  }
}

ulStatus ulb_step(ulbWorld* w, char* err, size_t err_sz) {
  if (!w) return ul_fail(UL_ERR_ARG, err, err_sz, "world is NULL");
  try {
    return step(w, w->o.dt, err, err_sz);
  } catch (...) {
    return backend_error(err, err_sz);
  }
}

ulStatus ulb_world_advance(ulbWorld* w, double t_target, char* err, size_t err_sz) {
  if (!w) return ul_fail(UL_ERR_ARG, err, err_sz, "world is NULL");
  try {
    return advance_to(w, t_target, err, err_sz);
  } catch (...) {
    return backend_error(err, err_sz);
  }
}

double ulb_world_time(const ulbWorld* w) { return w ? w->t : 0.0; }

void ulb_get_sample(const ulbWorld* w, ulSample* out) {
  try {
    sample(w, out);
  } catch (...) {
    std::memset(out, 0, sizeof *out);
  }
}

void ulb_world_info(const ulbWorld* w, ulbInfo* out) {
  try {
    info_of(w, out);
  } catch (...) {
    std::memset(out, 0, sizeof *out);
  }
}

ulStatus ulb_run(const ulParams* p, const ulbOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulbInfo* info, char* err, size_t err_sz) {
  if (!p || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "params or result is NULL");
  try {
    return run(p, o, traj, progress, user, out, info, err, err_sz);
  } catch (...) {
    return backend_error(err, err_sz);
  }
}

/* ---- test hooks ----------------------------------------------------------------------- */

void ulb_testing_link_frames(const ulbWorld* w, double (*centre)[3], double (*tangent)[3]) {
  try {
    link_frames(w, centre, tangent);
  } catch (...) {
  }
}

void ulb_testing_state(const ulbWorld* w, double* q, double* qd) {
  try {
    state_of(w, q, qd);
  } catch (...) {
  }
}

double ulb_testing_jacobian_check(const ulbWorld* w) { return w->jac_check; }

ulStatus ulb_testing_probe(const ulParams* p, const ulbOptions* o_in, double yaw, const double v0[2],
                           const double push[2], double duration, ulbProbe* out, char* err,
                           size_t err_sz) {
  if (!p || !v0 || !push || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "NULL argument");
  try {
    std::memset(out, 0, sizeof *out);
    ulbOptions o = o_in ? *o_in : ulb_options_default();
    ulStatus st = check_options(*p, o, err, err_sz);
    if (st != UL_OK) return st;
    if (o.dt == 0.0) o.dt = default_dt(*p);
    Spec s;
    s.n = 1;
    s.driven = false;
    s.l = p->length / p->nlink;
    s.m = p->mass / p->nlink;
    s.theta[0] = yaw;
    s.pivot[0] = -0.5 * s.l * std::cos(yaw);
    s.pivot[1] = -0.5 * s.l * std::sin(yaw);
    s.v_pivot[0] = v0[0];
    s.v_pivot[1] = v0[1];
    s.w_root = 0.0;
    std::unique_ptr<ulbWorld> w(make_world(*p, o, s, o.friction == ULB_FRICTION_CONTACT));
    w->push = btVector3(push[0], push[1], 0) / w->un.force;
    w->e_scale = s.m * p->gravity * std::fmax(p->mu_n, p->mu_t) * s.l + s.m * (v0[0] * v0[0] + v0[1] * v0[1]) +
                 std::sqrt(push[0] * push[0] + push[1] * push[1]) * s.l;
    const double ke0 = energy(w.get());
    if ((st = advance_to(w.get(), duration, err, err_sz)) != UL_OK) return st;
    btMultiBody* mb = w->mb.get();
    const int L = w->mass_link(0);
    mb->compTreeLinkVelocities(w->omega.data(), w->vel.data());
    const btVector3 v1 = mb->localDirToWorld(L, w->vel[static_cast<size_t>(L) + 1]) * w->un.vel;
    const btVector3 c1 = mb->localPosToWorld(L, btVector3(0, 0, 0)) * w->un.len;
    out->v0[0] = v0[0];
    out->v0[1] = v0[1];
    out->v1[0] = v1.x();
    out->v1[1] = v1.y();
    out->disp[0] = c1.x();
    out->disp[1] = c1.y();
    out->force[0] = s.m * (v1.x() - v0[0]) / duration - push[0];
    out->force[1] = s.m * (v1.y() - v0[1]) / duration - push[1];
    double th[1];
    angles(w.get(), th);
    out->yaw1 = th[0];
    out->load = w->load[0] * w->un.force;
    out->diss = w->diss_f;
    out->dke = energy(w.get()) - ke0;
    out->push_work = w->push_work;
    return UL_OK;
  } catch (...) {
    return backend_error(err, err_sz);
  }
}

}  // extern "C"
