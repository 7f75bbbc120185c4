/* undulab Bullet twin: the reduced model's body in Bullet's Featherstone multibody.
 *
 * This file builds the btMultiBody (carriers, chain, drive motor, colliders and
 * per-link Coulomb rows in contact mode), steps it with the paper's environment
 * forces, keeps the energy ledger from Bullet's own impulses and velocities, and
 * runs its protocols through core's ul_run_stepper (the twin is a ulStepper, so it
 * measures exactly like the native model). With bullet.stepper = core (the default
 * almost everywhere: ul/bullet.h) it instead integrates Bullet's articulated-body
 * dynamics with core's methods (OdeTwin, below), in contact mode with the exact
 * Coulomb law over Bullet's contact Jacobians (coulomb_rhs). See ul/bullet.h for the model; the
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

#include "bullet_levels.h"
#include "bullet_testing.h"
#include "twin_rows.h"
#include "ul/bullet.h"
#include "ul/ode.h"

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

constexpr double kSphereFraction = 0.1;  /* contact sphere radius / link length */
constexpr int kGroupGround = 1, kGroupLinks = 2;
/* Energy-balance gap (relative, ul_sample_check) beyond which a run is lost: the twin's
 * ledger is first order in dt (residual ~3e-6 at the default step), so a gap of 5% of
 * the energy scale only comes from an unstable step. */
constexpr double kBalanceTol = 0.05;
/* A soft row whose kappa (impulse per velocity, body units) times N is below this is
 * left out and its force stays explicit: its implicit part changes nothing a double sees. */
constexpr double kKappaMin = 1e-14;

/* Slopes c <= 0 (SI) of the environment law's diagonal Jacobian at the link-frame
 * velocity v = (vt, vn, w): the tanh law's -mu m g / (eps cosh^2(v / eps)) per component,
 * viscous drag's -c l and -c_n l^3 / 12; hybrid the sum. */
void law_slopes(const ulParams& p, double m, double l, const double v[3], double c[3]) {
  c[0] = c[1] = c[2] = 0.0;
  if (p.env == UL_ENV_DRY || p.env == UL_ENV_HYBRID) {
    const double load = m * p.gravity, e = p.friction_eps;
    const double ct = std::cosh(v[0] / e), cn = std::cosh(v[1] / e);
    c[0] -= p.mu_t * load / (e * ct * ct);
    c[1] -= p.mu_n * load / (e * cn * cn);
  }
  if (p.env == UL_ENV_VISCOUS || p.env == UL_ENV_HYBRID) {
    c[0] -= p.c_t * l;
    c[1] -= p.c_n * l;
    c[2] -= p.c_n * l * l * l / 12.0;
  }
}

using ulb::DriveMotor;
using ulb::JointRows;
using ulb::LinkRows;
using ulb::RowSpec;
using ulb::TwinSolver;
using ulb::kHuge;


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
  bool contact = false;  /* ground contact: gravity, a plane, a vertical slider per link */
  bool coulomb = false;  /* Coulomb rows (friction = contact) */
  bool spring_implicit = false; /* joint springs as rows too (stiff, overdamped body) */
  double h_last = 0.0;   /* the last step, body units (warm-start scaling) */
  bool has_dry = false, has_visc = false;
  ulParams pf_dry{}, pf_visc{}; /* the dry (tanh) and viscous parts of pf */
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
  std::unique_ptr<TwinSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btSphereShape> sphere;
  std::unique_ptr<btStaticPlaneShape> plane;
  std::unique_ptr<btRigidBody> ground;
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::unique_ptr<DriveMotor> motor;
  std::vector<std::unique_ptr<LinkRows>> rows;
  std::unique_ptr<JointRows> joints;

  /* state and ledger (SI) */
  double t = 0;          /* s */
  long steps = 0;
  double work = 0, diss_f = 0, diss_d = 0, push_work = 0; /* J */
  double u0 = 0, e_scale = 0;                             /* J */
  double track_err = 0, h_min = 0, h_max = 0;             /* rad, s, s */
  double load_min = 1, load_max = 1;  /* normal load / weight, extremes after the first cycle */
  double jac_check = 0;  /* largest |Q.qd - sum F.v| / sum |F.v| seen (test hook) */
  std::vector<double> joint_kappa; /* the joint rows' h b (+ h^2 k) of this step, SI */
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
      if (joints) world->removeMultiBodyConstraint(joints.get());
      if (motor) world->removeMultiBodyConstraint(motor.get());
      for (auto& c : colliders) world->removeCollisionObject(c.get());
      if (mb) world->removeMultiBody(mb.get());
      if (ground) world->removeRigidBody(ground.get());
    }
    rows.clear();
    joints.reset();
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

/* The joint-spring rate of the chain, rad/s: max_j sqrt(k_j / J), J = m l^2 / 12 the
 * inertia of a link about its centre. Not itself a bound of the fastest joint mode, but
 * half of one: the kinetic energy is at least (J / 2) sum theta_i'^2 (the links' own
 * rotation), so by the Rayleigh quotient omega_max^2 <= lambda_max(K) / J, K the springs'
 * stiffness in the absolute angles, and by Gershgorin lambda_max(K) <= 2 max_i (k_{i-1} +
 * k_i) <= 4 k_max: omega_max <= 2 joint_rate. A long chain's zigzag mode (every link
 * turning about its fixed centre) reaches it; the driven link's motor only lowers it. */
double joint_rate(const ulParams& p) {
  const int n = p.nlink;
  const double l = p.length / n, m = p.mass / n, jc = m * l * l / 12.0;
  double w = 0.0;
  for (int j = 0; j < n - 1; ++j) w = std::fmax(w, std::sqrt(p.stiffness[j] / jc));
  return w;
}

/* The automatic finest step: period / ULB_STEPS_PER_CYCLE (bullet.h). Dry friction (tanh
 * or Coulomb rows), the dampers and viscous drag are implicit rows, stable at any step,
 * and the joint springs become rows wherever explicit springs would come within a factor
 * 2 of their stability limit at the run's coarsest level (springs_implicit), so no joint
 * mode, however fast (the light filament's are bounded by 2 joint_rate = 2.4e5 rad/s),
 * limits the step: accuracy does, through the step doubling (one level of the light
 * filament stays stable over [0, 2] s at period / 16, the largest bullet.dt allowed).
 * Following the fastest mode instead (h < 2 / omega_max) would cost the light filament
 * about 240 times the steps (h omega_max / 2 at period / 512) and gain nothing a metric
 * sees. */
double default_dt(const ulParams& p) { return 2.0 * UL_PI / p.omega / ULB_STEPS_PER_CYCLE; }

/* The joint springs are rows too (backward Euler) in a run whose coarsest step h has
 * 2 h joint_rate > 1 (world_make: one decision for all levels of a run). An explicit
 * spring then has h omega_max <= 2 h joint_rate <= 1 at every level: a margin of 2 to the
 * stability limit h omega < 2 of the explicit spring (symplectic Euler; the dampers are
 * rows). Explicit springs are the more accurate where they are safe: base_dry at
 * period/512, one level, is 0.86% off in speed with them (`test_bullet dt_study`) and was
 * 2.5% with rows (that build's dt_study, rows forced, not kept); with the margin of 4 the
 * base cases' coarsest level (4h = period/128) took rows and every level followed. */
bool springs_implicit(const ulParams& p, double h_coarsest) { return 2.0 * h_coarsest * joint_rate(p) > 1.0; }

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
  if (o.extrapolate != 0 && o.extrapolate != 1) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet extrapolate must be 0 or 1 (got %d)", o.extrapolate);
  }
  if (!(std::isfinite(o.tol) && o.tol > 0.0 && o.tol < 1.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet tol must be in (0, 1) (got %g)", o.tol);
  }
  if (o.max_refine < 0 || o.max_refine > 10) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet max_refine must be in [0, 10] (got %d)", o.max_refine);
  }
  if (o.normal_load < 0 || o.normal_load >= ULB_LOAD_COUNT) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet normal_load must be weight or ground");
  }
  if (!(std::isfinite(o.test_scale_mu_n) && o.test_scale_mu_n >= 0.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "test_scale_mu_n must be finite and >= 0 (got %g)",
                o.test_scale_mu_n);
  }
  if (o.stepper < 0 || o.stepper >= ULB_STEPPER_COUNT) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet.stepper must be auto, bullet or core");
  }
  if (o.stepper == ULB_STEPPER_CORE && o.friction == ULB_FRICTION_CONTACT && o.normal_load == ULB_LOAD_GROUND) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "%s", ULB_MSG_CORE_GROUND);
  }
  return UL_OK;
}

/* Builds the Bullet side of w from w->s (w->p, w->o, w->contact, w->un already set). */
/* A chain link's inertia in its own frame (x along the link, z up), body units: m l^2/12
 * in the plane, a slender rod's (radius kSphereFraction l) about its axis. */
btVector3 link_inertia(const ulbWorld* w) {
  const double l = w->s.l / w->un.len, m = w->s.m / w->un.mass;
  const double jz = w->inertia / (w->un.mass * w->un.len * w->un.len), r = kSphereFraction * l;
  return btVector3(0.5 * m * r * r, jz, jz);
}

void build(ulbWorld* w) {
  const Spec& s = w->s;
  const auto& un = w->un;
  const int n = s.n;
  w->config.reset(new btDefaultCollisionConfiguration());
  w->dispatcher.reset(new btCollisionDispatcher(w->config.get()));
  w->broadphase.reset(new btDbvtBroadphase());
  w->solver.reset(new TwinSolver());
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

  /* Links: x and y carriers (massless), then the chain (link_inertia). */
  const double l = s.l / un.len, m = s.m / un.mass;
  const double r = kSphereFraction * l;
  const double z0 = w->contact ? r : 0.0;
  const btVector3 in_link = link_inertia(w);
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
    w->rows.emplace_back(new LinkRows(mb, L));
    world->addMultiBodyConstraint(w->rows.back().get());
  }
  if (n > 1) {
    std::vector<int> jl;
    for (int k = 1; k < n; ++k) jl.push_back(w->yaw_link(k));
    w->joints.reset(new JointRows(mb, jl));
    world->addMultiBodyConstraint(w->joints.get());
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
  w->joint_kappa.assign(static_cast<size_t>(n), 0.0);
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
  for (auto& r : w->rows) {
    for (int i = 0; i < LinkRows::kRows; ++i) r->spec(i).active = false;
  }
  if (w->joints) {
    for (int k = 1; k < w->s.n; ++k) w->joints->spec(static_cast<size_t>(k - 1)).active = false;
  }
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
ulbWorld* make_world(const ulParams& p, const ulbOptions& o, const Spec& s, bool coulomb, bool implicit_springs) {
  std::unique_ptr<ulbWorld> w(new ulbWorld());
  w->spring_implicit = implicit_springs;
  w->p = p;
  w->o = o;
  w->coulomb = coulomb;
  w->contact = coulomb && o.normal_load == ULB_LOAD_GROUND;
  const bool contact = w->contact;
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
  if (coulomb) {
    w->apply_env = (p.env == UL_ENV_HYBRID);
    w->pf.env = UL_ENV_VISCOUS;
  }
  w->has_dry = (p.env != UL_ENV_VISCOUS);
  w->has_visc = (p.env != UL_ENV_DRY);
  w->pf_dry = w->pf;
  w->pf_dry.env = UL_ENV_DRY;
  w->pf_visc = w->pf;
  w->pf_visc.env = UL_ENV_VISCOUS;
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

/* spring_h: the coarsest step of the run the world belongs to (0: the world's own step).
   The joint springs are rows (springs_implicit) if explicit springs would not be safe at
   that step or at the coarsest level of the automatic step, 4 period / 512, whichever is
   larger: one scheme for every run of a body at steps up to the automatic one (its levels,
   its refinements, the dt study's reruns at dt/2 and dt/4, single levels), since
   Richardson's expansion and a convergence order in h hold for one scheme only.
   When each level decided for its own step, base_dry and base_viscous had explicit
   springs at h = period/512 and 2h but rows at 4h: their three levels were then far from
   the asymptotic range (estimate 0.85% on base_viscous) and the twin refined once more,
   to 38,400 steps where 17,920 suffice. */
ulStatus world_make(const ulParams* p, const ulbOptions* o_in, int validate, double spring_h, ulbWorld** out,
                    char* err, size_t err_sz) {
  *out = nullptr;
  if (!p) return ul_fail(UL_ERR_ARG, err, err_sz, "params is NULL");
  ulStatus st;
  if (validate && (st = ul_params_validate(p, err, err_sz)) != UL_OK) return st;
  ulbOptions o = o_in ? *o_in : ulb_options_default();
  if ((st = check_options(*p, o, err, err_sz)) != UL_OK) return st;
  if (o.dt == 0.0) o.dt = default_dt(*p);
  if (spring_h == 0.0) spring_h = o.dt;
  spring_h = std::fmax(spring_h, 4.0 * default_dt(*p));
  *out = make_world(*p, o, body_spec(*p), o.friction == ULB_FRICTION_CONTACT,
                    !o.test_explicit_springs && springs_implicit(*p, spring_h));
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
  bool pushed = false;
  double target = 0.0;
  mb->clearForcesAndTorques(); /* never let forces pile up across steps */

  /* Environment forces from each link's Bullet velocity (link frame: x tangent,
     y normal), applied at the centre with the moment about it; their generalised
     force q_f (Bullet's Jacobian at this configuration) feeds the ledger. */
  std::fill(w->q_f.begin(), w->q_f.end(), 0.0);
  pushed = w->push.length2() > 0.0;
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
      LinkRows& rw = *w->rows[static_cast<size_t>(k)];
      for (int r = 0; r < LinkRows::kRows; ++r) rw.spec(r).active = false;
      if (!w->apply_env) continue;
      const btVector3& vl = w->vel[static_cast<size_t>(L) + 1];
      const double wz = w->omega[static_cast<size_t>(L) + 1].z();
      const double vsi[3] = {vl.x() * un.vel, vl.y() * un.vel, wz / un.time};
      const double inv_mass[3] = {1.0 / un.mass, 1.0 / un.mass, 1.0 / (un.mass * un.len * un.len)};
      const double imp[3] = {un.force * un.time, un.force * un.time, un.energy * un.time}; /* SI per body impulse */
      double fe[3] = {0.0, 0.0, 0.0}; /* explicit force, SI */
      /* dry friction (applied: the tanh law of the native model, same width) as a tanh row
         per component: impulse -mu m g h tanh(v1 / eps) at the end-of-step velocity v1
         (backward Euler), solved exactly with every other row of the step */
      if (w->has_dry && !w->coulomb) {
        for (int i = 0; i < 2; ++i) {
          RowSpec& sp = rw.spec(i);
          const double bound = (i == 0 ? w->pf_dry.mu_t : w->pf_dry.mu_n) * s.m * w->p.gravity;
          if (!(bound > 0.0)) continue;
          sp.active = true;
          sp.target = 0.0;
          sp.s = 0.0;
          sp.eps = w->pf_dry.friction_eps / un.vel;
          sp.hi = bound * h_si / imp[i];
          sp.lo = -sp.hi;
        }
      }
      /* viscous drag, linear: backward Euler as soft rows */
      if (w->has_visc) {
        double f0[3], sl[3];
        ul_link_force(&w->pf_visc, s.m, s.l, vsi[0], vsi[1], vsi[2], &f0[0], &f0[1], &f0[2]);
        law_slopes(w->pf_visc, s.m, s.l, vsi, sl);
        for (int i = 0; i < 3; ++i) {
          const double kappa = -sl[i] * h_si * inv_mass[i];
          RowSpec& sp = rw.spec(2 + i);
          sp.eps = 0.0;
          if (kappa * n > kKappaMin) {
            sp.active = true;
            sp.target = 0.0;
            sp.s = 1.0 / kappa;
            sp.lo = -kHuge;
            sp.hi = kHuge;
            fe[i] += f0[i] - sl[i] * vsi[i];
          } else {
            fe[i] += f0[i];
          }
        }
      }
      const double ft = fe[0] / un.force, fn = fe[1] / un.force, tau = fe[2] / un.energy;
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

  /* Joint springs and dampers: torques, or backward Euler as a soft row per joint
     (torque -k q0 and the row -(h b + h^2 k) q1' = the impulse h (-k q1 - b q1')). */
  for (int k = 1; k < n; ++k) {
    const int L = w->yaw_link(k), j = w->native_joint(k);
    const double kj = w->p.stiffness[j], bj = w->p.damping[j];
    const double q = mb->getJointPos(L), qd = mb->getJointVel(L) / un.time;
    RowSpec& sp = w->joints->spec(static_cast<size_t>(k - 1));
    double kappa = 0.0; /* SI, N m s */
    kappa = h_si * bj;
    if (w->spring_implicit) kappa += h_si * h_si * kj;
    const double kb = kappa / (un.mass * un.len * un.len);
    w->joint_kappa[static_cast<size_t>(k - 1)] = kappa;
    double tq;
    if (kb * n > kKappaMin) {
      sp.active = true;
      sp.lo = -kHuge;
      sp.hi = kHuge;
      sp.target = 0.0;
      sp.s = 1.0 / kb;
      tq = -kj * q;
    } else {
      sp.active = false;
      tq = -kj * q - bj * qd;
    }
    mb->addJointTorque(L, tq / un.energy);
  }

  /* Drive target at the end of the step; Coulomb row bounds from the last loads. */
  target = 0.0;
  if (w->motor) {
    ul_drive(&w->p, w->t + h_si, &target, nullptr, nullptr);
    w->motor->setPositionTarget(target, 1.0);
    w->motor->setVelocityTarget(0.0, 1.0);
  }
  for (size_t k = 0; w->coulomb && k < w->rows.size(); ++k) {
    const double nk = std::fmax(w->load[k], 0.0);
    for (int r = 0; r < 2; ++r) {
      RowSpec& sp = w->rows[k]->spec(r);
      sp.active = true;
      sp.hi = (r == 0 ? w->mu_t : w->mu_n) * nk * h;
      sp.lo = -sp.hi;
      sp.target = 0.0;
      sp.s = 0.0;
      sp.eps = 0.0;
    }
  }
  w->solver->warm_scale = (w->h_last > 0.0) ? h / w->h_last : 1.0;
  w->h_last = h;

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
  for (size_t k = 0; k < w->rows.size(); ++k) {
    for (int r = 0; r < LinkRows::kRows; ++r) {
      const RowSpec& sp = w->rows[k]->spec(r);
      if (!sp.active) continue;
      const std::vector<double>& jr = w->rows[k]->jac(r);
      double vr = 0.0;
      for (size_t i = 0; i < nd; ++i) vr += jr[i] * w->vm[i];
      d_env -= w->rows[k]->getAppliedImpulse(r) * vr;
    }
  }
  if (w->contact) {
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
    const double bj = w->p.damping[w->native_joint(k)];
    if (w->joints->spec(static_cast<size_t>(k - 1)).active) {
      /* the damper's share h b / kappa of the row's impulse (the rest is the spring's) */
      const double kappa = w->joint_kappa[static_cast<size_t>(k - 1)];
      const double lam = w->joints->getAppliedImpulse(k - 1);
      w->diss_d -= (h_si * bj / kappa) * lam * w->vm[i] * un.energy;
    } else {
      w->diss_d += h_si * bj * (w->v0[i] / un.time) * (w->vm[i] / un.time);
    }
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
  const double hnom = w->o.dt;
  const double nsteps = std::ceil(remaining / hnom - 1e-9);
  if (static_cast<double>(w->steps) + nsteps > static_cast<double>(w->p.max_steps)) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                "bullet twin: step budget run.max_steps = %ld exceeded at t = %g s (bullet.dt = %g s)",
                w->p.max_steps, w->t, w->o.dt);
  }
  const long ns = static_cast<long>(nsteps);
  const double h = remaining / nsteps, t0 = w->t;
  for (long i = 0; i < ns; ++i) {
    const ulStatus st = step(w, h, err, err_sz);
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
  out->runs = 1;
  for (double& e : out->error_estimate) e = NAN;
  out->spring_implicit = w->spring_implicit;
  out->drag_implicit = w->has_visc;
  out->fallbacks = w->solver->fallbacks;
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

/* p, or p over the window [t0, t1] when t1 > t0 (the coarser levels and the check runs
 * measure over the window of the run they check). */
ulParams window_params(const ulParams* p, double t0, double t1) {
  ulParams pl = *p;
  if (t1 > t0) {
    pl.protocol = UL_PROTOCOL_WINDOW;
    pl.t_start = t0;
    pl.t_end = t1;
  }
  return pl;
}

/* ---- bullet.stepper = core: Bullet's dynamics, core's integrators ------------------- */

/* The twin's body integrated as an ODE by the native model's own integrators (ul/ode.h):
 * the accelerations come from Bullet's articulated-body algorithm
 * (computeAccelerationsArticulatedBodyAlgorithmMultiDof at dt = 0, which leaves the
 * velocities alone and returns the accelerations in its scratch array) at the state the
 * integrator asks for, on a copy of the chain with link N as a floating base (ode_body:
 * the world's body adds two massless carriers, which nearly double the pass), with the
 * environment forces of ul_link_force (the tanh law with the native width in dry and
 * hybrid media, RFT drag; in contact mode the exact Coulomb law instead of the tanh law,
 * coulomb_rhs below) on each link, the joint springs and dampers as joint torques,
 * and the drive as the base's torque about z that gives link N the prescribed angular
 * acceleration: tau = (theta_N'' - a0_N) / r_N with a0 the accelerations without it and r
 * Bullet's response to a unit torque there (calcAccelerationDeltasMultiDof, the inverse
 * mass matrix's column). No Bullet step, row, solver or collision runs; the world's body
 * only carries the samples (ode_sample).
 *
 * State (SI): the carriers' coordinates (the root joint P_{N-1}, m), the free links'
 * absolute angles theta_1 .. theta_{N-1} (rad; Bullet's joint angles are their
 * differences), their rates, and the ledger (actuator work, friction and damper
 * dissipation, J) as integrals of their powers. The drive's angle and rate are not state:
 * ul_drive gives them at every t. Absolute angles, as the native model's, not Bullet's
 * relative ones: with those the drive turns every link at fixed state, so the tanh law's
 * stiff forces depend on t through every link (base_dry, RODAS4 at rtol 1e-8: 73,350 steps
 * against 50,554; DOP853 on base_viscous, where nothing is stiff, took 3,225 against 7,901
 * steps with relative angles, but a viscous medium runs Bullet's step by default). */
struct OdeTwin {
  ulbWorld* w = nullptr;      /* owns nothing: the world of the run */
  int nf = 0;                 /* free coordinates: N + 1 */
  int ny = 0;
  double t = 0.0;
  double y[UL_MAX_Y] = {0};
  ulOde ode{};
  ulIntegratorState is{};
  std::vector<double> acc, unit, force;
  bool unit_valid = false;    /* unit: Bullet's response to a unit drive torque at (unit_t, unit_q) */
  double unit_t = 0.0, unit_q[UL_MAX_Q] = {0};
  btAlignedObjectArray<btScalar> r2;
  btAlignedObjectArray<btVector3> v2;
  /* the body the dynamics are evaluated on: link N as a floating base, links N-1 .. 1 on
     revolute joints (Bullet's articulated-body pass over N bodies instead of the world's
     N + 2: 0.62 against 1.19 us per call on a 3-link body) */
  std::unique_ptr<btMultiBody> fb;
  std::vector<btVector3> fb_omega, fb_vel;
  btAlignedObjectArray<btMatrix3x3> m2;

  /* friction = contact: the exact Coulomb law (coulomb_rhs and below). Components c
     (those with mu > 0) of native link cl[c], direction ck[c] (0 tangential, 1 normal);
     comp_at[2 i + d]: link i's component d (-1: none) */
  bool coulomb = false;
  int nc = 0, ns = 0;                      /* components, sticking ones */
  std::vector<int> comp_at, cl, ck, sidx;  /* sidx: the sticking components */
  std::vector<double> cbound, zs, stick_time; /* mu m g (N), sticking forces (N), s */
  std::vector<signed char> stuck, sigma;   /* sigma: a slipping component's direction */
  double v_tol = 0.0;                      /* slower than this: at rest, m/s */
  long events = 0;
  double zeno_t[UL_ZENO_N] = {0};
  int zeno_k = 0;
  std::vector<double> jac, resp, amat, work; /* constraint rows (rows_make) */
  std::vector<double> qp, du; /* coulomb_decide's matrix and velocity change: no allocation
                                 inside the integrator's callbacks */
  /* the event functions at the end of the last accepted step, and the state of the last
     complete coulomb_rhs (zs holds its forces), as core/sim.c keeps them */
  bool ev_valid = false, rc_valid = false;
  double ev_t = 0.0, rc_t = 0.0, ev_y[UL_MAX_Y] = {0}, rc_y[UL_MAX_Y] = {0};
  std::vector<double> ev_g;

  /* ROS34PW2: the native model's structured W of the same body (ode_w_prepare), and the
     angles and rates its change of layout was taken at */
  ulSim* wsim = nullptr;
  double w_c[UL_MAX_LINKS] = {0}, w_s[UL_MAX_LINKS] = {0}, w_thd[UL_MAX_LINKS] = {0};
  ~OdeTwin() {
    ul_integrator_destroy(&is);
    ul_sim_free(wsim);
  }
};

/* The floating-base body of w's chain (body units, w's link masses and inertias): link N
 * is the base, its frame at its centre with x along it; fb link j (0-based) is chain link
 * j + 1, on a revolute joint about z at its parent's tail, its centre half a link further
 * (as in build()). */
std::unique_ptr<btMultiBody> ode_body(const ulbWorld* w) {
  const Spec& s = w->s;
  const auto& un = w->un;
  const int n = s.n;
  const double l = s.l / un.len, m = s.m / un.mass;
  const btVector3 in_link = link_inertia(w), half(-0.5 * l, 0, 0);
  const btQuaternion id = btQuaternion::getIdentity();
  std::unique_ptr<btMultiBody> fb(new btMultiBody(n - 1, m, in_link, false, false));
  for (int j = 0; j < n - 1; ++j) {
    fb->setupRevolute(j, m, in_link, j - 1, id, btVector3(0, 0, 1), half, half, true);
  }
  fb->finalizeMultiDof();
  fb->setLinearDamping(0.0);
  fb->setAngularDamping(0.0);
  fb->setMaxCoordinateVelocity(kHuge);
  fb->setCanSleep(false);
  return fb;
}

/* Every link's absolute angle and rate at (t, y), native order: theta_1 .. theta_{N-1}
 * from the state, theta_N from the drive (and its acceleration into thdd, if not NULL). */
void ode_angles(const OdeTwin* o, double t, const double* y, double* th, double* thd, double* thdd) {
  const int n = o->w->s.n, nf = o->nf;
  ul_drive(&o->w->p, t, &th[n - 1], &thd[n - 1], thdd);
  for (int i = 0; i < n - 1; ++i) {
    th[i] = y[2 + i];
    thd[i] = y[nf + 2 + i];
  }
}

/* The world's body at (t, y), for the samples: the carriers, the drive, and each joint's
 * angle and rate as the difference of its two links' absolute ones. */
void ode_set(OdeTwin* o, double t, const double* y) {
  ulbWorld* w = o->w;
  btMultiBody* mb = w->mb.get();
  const auto& un = w->un;
  const int n = w->s.n, nf = o->nf;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS];
  ode_angles(o, t, y, th, thd, nullptr);
  for (int c = 0; c < 2; ++c) {
    mb->setJointPos(c, y[c] / un.len);
    mb->setJointVel(c, y[nf + c] / un.vel);
  }
  mb->setJointPos(w->yaw_link(0), th[n - 1]);
  mb->setJointVel(w->yaw_link(0), thd[n - 1] * un.time);
  for (int k = 1; k < n; ++k) {
    mb->setJointPos(w->yaw_link(k), th[n - 1 - k] - th[n - k]);
    mb->setJointVel(w->yaw_link(k), (thd[n - 1 - k] - thd[n - k]) * un.time);
  }
}

/* Puts the floating-base body at (t, y) and computes its links' velocities (fb_omega,
 * fb_vel); th, thd, thdd: every link's absolute angle and rate and the drive's
 * acceleration (ode_angles). */
void ode_pose(OdeTwin* o, double t, const double* y, double* th, double* thd, double* thdd) {
  btMultiBody* fb = o->fb.get();
  const auto& un = o->w->un;
  const int n = o->w->s.n, nf = o->nf;
  const double hl = 0.5 * o->w->s.l; /* m */
  ode_angles(o, t, y, th, thd, thdd);
  /* the base (link N) from the root joint P_{N-1} (state) and the drive */
  const double c = std::cos(th[n - 1]), sn = std::sin(th[n - 1]);
  fb->setBasePos(btVector3((y[0] + hl * c) / un.len, (y[1] + hl * sn) / un.len, 0));
  fb->setWorldToBaseRot(btQuaternion(btVector3(0, 0, 1), -th[n - 1]));
  fb->setBaseVel(btVector3((y[nf] - hl * thd[n - 1] * sn) / un.vel, (y[nf + 1] + hl * thd[n - 1] * c) / un.vel, 0));
  fb->setBaseOmega(btVector3(0, 0, thd[n - 1] * un.time));
  for (int j = 0; j < n - 1; ++j) { /* fb link j = chain link j + 1 = native link n - 2 - j */
    fb->setJointPos(j, th[n - 2 - j] - th[n - 1 - j]);
    fb->setJointVel(j, (thd[n - 2 - j] - thd[n - 1 - j]) * un.time);
  }
  fb->clearForcesAndTorques();
  fb->compTreeLinkVelocities(o->fb_omega.data(), o->fb_vel.data());
}

/* The loads on the body posed at the angles th (ode_pose): the environment's smooth laws
 * (ul_link_force with w->pf: the tanh law and RFT drag in applied mode, the drag of a
 * hybrid medium in contact mode), the slipping Coulomb components' -sigma mu m g (but
 * those skip marks), the joint springs and dampers; then Bullet's accelerations without
 * the drive into o->acc. A link force goes from the link's frame to the world's by the
 * link's angle (Bullet's localDirToWorld walks to the base for each link: O(N^2), half
 * the time of an evaluation on the light filament's 32 links). p_env: the power of the
 * link forces (W, <= 0), p_damp: the dampers' (W). */
void ode_loads(OdeTwin* o, const double* th, const signed char* skip, double* p_env_out, double* p_damp_out) {
  ulbWorld* w = o->w;
  btMultiBody* fb = o->fb.get();
  const Spec& s = w->s;
  const auto& un = w->un;
  const int n = s.n;
  double p_env = 0.0, p_damp = 0.0; /* W */
  for (int k = 0; k < n && (w->apply_env || o->coulomb); ++k) { /* chain link k: the base (k = 0) or fb link k - 1 */
    const btVector3& vl = o->fb_vel[static_cast<size_t>(k)];
    const double wz = o->fb_omega[static_cast<size_t>(k)].z();
    const double v[3] = {vl.x() * un.vel, vl.y() * un.vel, wz / un.time};
    double ft = 0.0, fn = 0.0, tau = 0.0;
    if (w->apply_env) ul_link_force(&w->pf, s.m, s.l, v[0], v[1], v[2], &ft, &fn, &tau);
    for (int d = 0; d < 2 && o->coulomb; ++d) { /* native link n - 1 - k's components */
      const int c = o->comp_at[static_cast<size_t>(2 * (n - 1 - k) + d)];
      if (c < 0 || o->stuck[static_cast<size_t>(c)] || (skip && skip[c])) continue;
      (d ? fn : ft) -= o->sigma[static_cast<size_t>(c)] * o->cbound[static_cast<size_t>(c)];
    }
    p_env += ft * v[0] + fn * v[1] + tau * v[2];
    const double c = std::cos(th[n - 1 - k]), sn = std::sin(th[n - 1 - k]);
    const btVector3 f((ft * c - fn * sn) / un.force, (ft * sn + fn * c) / un.force, 0);
    const btVector3 tq(0, 0, tau / un.energy);
    if (k == 0) {
      fb->addBaseForce(f);
      fb->addBaseTorque(tq);
    } else {
      fb->addLinkForce(k - 1, f);
      fb->addLinkTorque(k - 1, tq);
    }
  }
  for (int k = 1; k < n; ++k) {
    const int j = w->native_joint(k);
    const double q = fb->getJointPos(k - 1), qd = fb->getJointVel(k - 1) / un.time;
    p_damp += w->p.damping[j] * qd * qd;
    fb->addJointTorque(k - 1, (-w->p.stiffness[j] * q - w->p.damping[j] * qd) / un.energy);
  }
  const int ndofs = fb->getNumDofs(), nd = 6 + ndofs;
  fb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, w->scratch_r, w->scratch_v, w->scratch_m, false,
                                                            false, false);
  for (int i = 0; i < nd; ++i) o->acc[static_cast<size_t>(i)] = w->scratch_r[ndofs + i];
  *p_env_out = p_env;
  *p_damp_out = p_damp;
}

/* Bullet's response to a unit torque about z on the base (world frame; entry 2 of its
 * force vector): it depends on the configuration alone, and is kept while t and the
 * positions stay (the Jacobian's velocity columns). Returns its drive entry r (> 0). */
double ode_unit(OdeTwin* o, double t, const double* y) {
  const int nf = o->nf;
  if (!(o->unit_valid && t == o->unit_t && std::equal(y, y + nf, o->unit_q))) {
    std::fill(o->force.begin(), o->force.end(), 0.0);
    o->force[2] = 1.0;
    o->fb->calcAccelerationDeltasMultiDof(o->force.data(), o->unit.data(), o->r2, o->v2);
    o->unit_valid = true;
    o->unit_t = t;
    std::copy(y, y + nf, o->unit_q);
  }
  return o->unit[2];
}

/* The state's accelerations (yd[nf .. 2 nf - 1], SI) of Bullet's accelerations a (its
 * layout, body units) with the driven link's angular acceleration thdd_n. */
void ode_accel(const OdeTwin* o, const double* th, const double* thd, double thdd_n, const double* a, double* yd) {
  const auto& un = o->w->un;
  const int n = o->w->s.n, nf = o->nf;
  const double hl = 0.5 * o->w->s.l, t2 = un.time * un.time;
  const double c = std::cos(th[n - 1]), sn = std::sin(th[n - 1]);
  /* P_{N-1} = base centre - (l / 2) e(theta_N): its acceleration from the base's */
  const double w2 = thd[n - 1] * thd[n - 1];
  yd[nf] = a[3] * un.len / t2 - hl * (-thdd_n * sn - w2 * c);
  yd[nf + 1] = a[4] * un.len / t2 - hl * (thdd_n * c - w2 * sn);
  double abs_dd = thdd_n; /* theta_N'' */
  for (int k = 1; k < n; ++k) {
    abs_dd += a[6 + k - 1] / t2;
    yd[nf + 2 + (n - 1 - k)] = abs_dd;
  }
}

ulStatus coulomb_rhs(OdeTwin* o, double t, const double* y, double* yd);

ulStatus ode_rhs(void* ctx, double t, const double* y, double* yd) {
  OdeTwin* o = static_cast<OdeTwin*>(ctx);
  if (o->coulomb) return coulomb_rhs(o, t, y, yd);
  const auto& un = o->w->un;
  const int nf = o->nf, n = o->w->s.n;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS], thdd = 0.0, p_env = 0.0, p_damp = 0.0;
  ode_pose(o, t, y, th, thd, &thdd);
  ode_loads(o, th, nullptr, &p_env, &p_damp);
  const double r = ode_unit(o, t, y);
  if (!(r > 0.0) || !std::isfinite(r)) return UL_ERR_NUMERIC;
  const double t2 = un.time * un.time;
  const double tau = (thdd * t2 - o->acc[2]) / r; /* the drive's torque, body units */
  double a[6 + UL_MAX_LINKS];
  for (size_t i = 0; i < o->acc.size(); ++i) a[i] = o->acc[i] + tau * o->unit[i];
  for (int i = 0; i < nf; ++i) yd[i] = y[nf + i];
  ode_accel(o, th, thd, thdd, a, yd);
  yd[2 * nf] = tau * un.energy * thd[n - 1];
  yd[2 * nf + 1] = -p_env;
  yd[2 * nf + 2] = p_damp;
  for (int i = 0; i < o->ny; ++i) {
    if (!std::isfinite(yd[i])) return UL_ERR_NUMERIC;
  }
  return UL_OK;
}

/* ---- contact mode with bullet.stepper = core: the exact Coulomb law over Bullet's
 * dynamics -------------------------------------------------------------------------------
 *
 * The law the native model integrates (core/sim.c: eq 2.8 with the set-valued sign), on
 * the floating-base body. Each link has two friction components, tangential and normal,
 * each with its bound mu m g: a component slips, with the full force against its motion
 * (a load in ode_loads), or sticks, its velocity held at zero by a force inside the bound.
 * The sticking components and the drive are constraint rows: a component's row is
 * Bullet's contact Jacobian at the link's centre along its direction
 * (fillContactJacobianMultiDof), the drive's the base's rotation about z; Bullet gives
 * each row's response M^-1 J^T (calcAccelerationDeltasMultiDof), their mutual responses
 * are the Delassus matrix A, and the row forces solve A z = -rate, the rates being those
 * of the accelerations without them (the component rates from the links' kinematics,
 * comp_motion). Between events the mode is fixed and the motion smooth. Events are
 * located on the step's interpolant, as the native model's: a slipping component's
 * velocity reaching zero, a sticking one's force its bound; there the box QP (ul_boxqp)
 * with the drive's row eliminated decides the mode of every component at rest, and the
 * velocities are projected onto the new sticking set along M^-1 G^T (the drive held).
 * What is the native model's here is the law, the box QP and the integrator; the
 * dynamics, the Jacobians and the responses are Bullet's. */

/* Velocities v (SI) of the Coulomb components at (t, y) and, with yd (the state's
 * accelerations, SI) and the drive's angular acceleration thdd_n, their rates: the link
 * centres' motion from the chain's geometry (as ode_body builds it: the base's centre
 * half a link ahead of P_{N-1}, every other link's half a link behind its joint),
 * projected on each link's tangent and normal. */
void comp_motion(const OdeTwin* o, double t, const double* y, const double* yd, double thdd_n, double* v,
                 double* rate) {
  const int n = o->w->s.n, nf = o->nf;
  const double l = o->w->s.l, hl = 0.5 * l;
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS];
  ode_angles(o, t, y, th, thd, nullptr);
  double jv[2] = {y[nf], y[nf + 1]}, ja[2] = {yd ? yd[nf] : 0.0, yd ? yd[nf + 1] : 0.0}; /* the joint ahead */
  for (int i = n - 1; i >= 0; --i) {
    const double u[2] = {std::cos(th[i]), std::sin(th[i])}, up[2] = {-u[1], u[0]};
    const double w = thd[i], wd = yd ? (i == n - 1 ? thdd_n : yd[nf + 2 + i]) : 0.0;
    const double off = (i == n - 1) ? hl : -hl;
    double vc[2], ac[2];
    for (int d = 0; d < 2; ++d) {
      vc[d] = jv[d] + off * w * up[d];
      ac[d] = ja[d] + off * (wd * up[d] - w * w * u[d]);
    }
    for (int d = 0; d < 2; ++d) {
      const int c = o->comp_at[static_cast<size_t>(2 * i + d)];
      if (c < 0) continue;
      const double* e = d ? up : u;
      v[c] = e[0] * vc[0] + e[1] * vc[1];
      if (rate) { /* t' = w n, n' = -w t */
        const double ed = d ? -(u[0] * vc[0] + u[1] * vc[1]) : (up[0] * vc[0] + up[1] * vc[1]);
        rate[c] = e[0] * ac[0] + e[1] * ac[1] + w * ed;
      }
    }
    if (i < n - 1) { /* on to this link's tail, the next link's joint */
      for (int d = 0; d < 2; ++d) {
        jv[d] -= l * w * up[d];
        ja[d] -= l * (wd * up[d] - w * w * u[d]);
      }
    }
  }
}

/* The constraint rows of the posed body (ode_pose, ode_loads and ode_unit done): row 0 the
 * drive, rows 1 .. m the components of list; Bullet's Jacobians (jac) and responses (resp)
 * of the components, and the symmetric (m + 1) x (m + 1) matrix of mutual responses
 * (amat, body units). */
void rows_make(OdeTwin* o, const int* list, int m) {
  btMultiBody* fb = o->fb.get();
  const int n = o->w->s.n;
  const size_t nd = o->acc.size(), mm = static_cast<size_t>(m + 1);
  for (int k = 0; k < m; ++k) {
    const int c = list[k], i = o->cl[static_cast<size_t>(c)];
    const int link = (i == n - 1) ? -1 : n - 2 - i;
    const btVector3 at = fb->localPosToWorld(link, btVector3(0, 0, 0));
    const btVector3 dir = fb->localDirToWorld(link, o->ck[static_cast<size_t>(c)] ? btVector3(0, 1, 0) : btVector3(1, 0, 0));
    double* jk = &o->jac[static_cast<size_t>(k) * nd];
    fb->fillContactJacobianMultiDof(link, at, dir, jk, o->r2, o->v2, o->m2);
    fb->calcAccelerationDeltasMultiDof(jk, &o->resp[static_cast<size_t>(k) * nd], o->r2, o->v2);
  }
  auto dot = [nd](const double* a, const double* b) {
    double s = 0.0;
    for (size_t i = 0; i < nd; ++i) s += a[i] * b[i];
    return s;
  };
  double* A = o->amat.data();
  A[0] = o->unit[2];
  for (int k = 0; k < m; ++k) {
    const double* jk = &o->jac[static_cast<size_t>(k) * nd];
    const double* rk = &o->resp[static_cast<size_t>(k) * nd];
    A[k + 1] = A[static_cast<size_t>(k + 1) * mm] = 0.5 * (rk[2] + dot(jk, o->unit.data()));
    for (int j = 0; j <= k; ++j) {
      const double* jj = &o->jac[static_cast<size_t>(j) * nd];
      const double* rj = &o->resp[static_cast<size_t>(j) * nd];
      A[static_cast<size_t>(k + 1) * mm + j + 1] = A[static_cast<size_t>(j + 1) * mm + k + 1] =
          0.5 * (dot(jk, rj) + dot(jj, rk));
    }
  }
}

/* The rates (body units) of row 0 (the drive: theta_N'' minus its prescribed value) and of
 * the components of list, in Bullet's accelerations o->acc; v: every component's velocity
 * (SI). */
void rows_rates(const OdeTwin* o, double t, const double* y, const double* th, const double* thd, double thdd,
                const int* list, int m, double* b, double* v) {
  const auto& un = o->w->un;
  const double t2 = un.time * un.time;
  double yd[UL_MAX_Y], rate[2 * UL_MAX_LINKS];
  const double thdd_free = o->acc[2] / t2;
  ode_accel(o, th, thd, thdd_free, o->acc.data(), yd);
  comp_motion(o, t, y, yd, thdd_free, v, rate);
  b[0] = o->acc[2] - thdd * t2;
  for (int k = 0; k < m; ++k) b[k + 1] = rate[list[k]] * t2 / un.len;
}

/* The (m + 1) rows' matrix with row 0 (the drive) eliminated, into a (m x m), and, with b,
 * the rates likewise (the drive's row held at its value). */
void drive_eliminate(const OdeTwin* o, int m, double* a, double* b) {
  const size_t mm = static_cast<size_t>(m + 1);
  const double* A = o->amat.data();
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < m; ++j) {
      a[k * m + j] = A[(k + 1) * mm + j + 1] - A[(k + 1) * mm] * A[j + 1] / A[0];
    }
    if (b) b[k + 1] -= A[(k + 1) * mm] * b[0] / A[0];
  }
}

ulStatus coulomb_rhs(OdeTwin* o, double t, const double* y, double* yd) {
  const auto& un = o->w->un;
  const int nf = o->nf, n = o->w->s.n, m = o->ns;
  const size_t nd = o->acc.size();
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS], thdd = 0.0, p_env = 0.0, p_damp = 0.0;
  o->rc_valid = false;
  ode_pose(o, t, y, th, thd, &thdd);
  ode_loads(o, th, nullptr, &p_env, &p_damp);
  const double r = ode_unit(o, t, y);
  if (!(r > 0.0) || !std::isfinite(r)) return UL_ERR_NUMERIC;
  /* the row forces: the drive's torque and the sticking components' forces (body units) */
  double z[1 + 2 * UL_MAX_LINKS];
  rows_make(o, o->sidx.data(), m);
  double v[2 * UL_MAX_LINKS];
  rows_rates(o, t, y, th, thd, thdd, o->sidx.data(), m, z, v);
  for (int k = 0; k <= m; ++k) z[k] = -z[k];
  const int how = ul_chol_safe(m + 1, o->amat.data(), o->work.data());
  if (!how) return UL_ERR_NUMERIC;
  ul_chol_safe_solve(m + 1, o->amat.data(), o->work.data(), how, z);
  double a[6 + UL_MAX_LINKS];
  for (size_t i = 0; i < nd; ++i) a[i] = o->acc[i] + z[0] * o->unit[i];
  for (int k = 0; k < m; ++k) {
    const double* rk = &o->resp[static_cast<size_t>(k) * nd];
    for (size_t i = 0; i < nd; ++i) a[i] += z[k + 1] * rk[i];
  }
  for (int i = 0; i < nf; ++i) yd[i] = y[nf + i];
  ode_accel(o, th, thd, thdd, a, yd);
  for (int k = 0; k < m; ++k) {
    o->zs[static_cast<size_t>(k)] = z[k + 1] * un.force;
    p_env += o->zs[static_cast<size_t>(k)] * v[o->sidx[static_cast<size_t>(k)]];
  }
  yd[2 * nf] = z[0] * un.energy * thd[n - 1];
  yd[2 * nf + 1] = -p_env;
  yd[2 * nf + 2] = p_damp;
  for (int i = 0; i < o->ny; ++i) {
    if (!std::isfinite(yd[i])) return UL_ERR_NUMERIC;
  }
  o->rc_valid = true;
  o->rc_t = t;
  std::copy(y, y + o->ny, o->rc_y);
  return UL_OK;
}

void rebuild_sidx(OdeTwin* o) {
  o->rc_valid = false;
  o->ns = 0;
  for (int c = 0; c < o->nc; ++c) {
    if (o->stuck[static_cast<size_t>(c)]) o->sidx[static_cast<size_t>(o->ns++)] = c;
  }
}

/* Event functions at (t, y) (as core/sim.c's): a slipping component's sigma v, a sticking
 * one's bound - |z| (which needs the equations of motion: with_stuck). */
ulStatus coulomb_events(OdeTwin* o, double t, const double* y, bool with_stuck, double* g) {
  const bool cached = o->rc_valid && o->rc_t == t && std::equal(y, y + o->ny, o->rc_y);
  if (!cached && with_stuck && o->ns > 0) {
    double yd[UL_MAX_Y];
    const ulStatus st = coulomb_rhs(o, t, y, yd);
    if (st != UL_OK) return st;
  }
  if (cached || (with_stuck && o->ns > 0)) {
    for (int k = 0; k < o->ns; ++k) {
      const int c = o->sidx[static_cast<size_t>(k)];
      g[c] = o->cbound[static_cast<size_t>(c)] - std::fabs(o->zs[static_cast<size_t>(k)]);
    }
  }
  double v[2 * UL_MAX_LINKS];
  comp_motion(o, t, y, nullptr, 0.0, v, nullptr);
  for (int c = 0; c < o->nc; ++c) {
    if (!o->stuck[static_cast<size_t>(c)]) g[c] = o->sigma[static_cast<size_t>(c)] * v[c];
  }
  return UL_OK;
}

/* Component c's event function plus off at (t, y), for ul_event_root. */
struct EventOne {
  OdeTwin* o;
  int c;
  double off;
};

ulStatus event_one(void* ctx, double t, const double* y, double* g) {
  const EventOne* e = static_cast<const EventOne*>(ctx);
  double gv[2 * UL_MAX_LINKS];
  const ulStatus st = coulomb_events(e->o, t, y, e->o->stuck[static_cast<size_t>(e->c)] != 0, gv);
  if (st != UL_OK) return st;
  *g = gv[e->c] + e->off;
  return UL_OK;
}

/* ul/ode.h's event_find: the event functions at the quarters of the step (the sticking
 * forces at the ends and the middle, linear in between), as core/sim.c samples them. */
ulStatus coulomb_find(void* ctx, double t0, double h, const double* y0, const double* f0, const double* y1,
                      const double* f1, double* theta) {
  OdeTwin* o = static_cast<OdeTwin*>(ctx);
  constexpr int K = 4;
  const int ny = o->ny, nc = o->nc;
  double g[K + 1][2 * UL_MAX_LINKS], yt[UL_MAX_Y];
  ulStatus st;
  *theta = 2.0;
  if (o->ev_valid && o->ev_t == t0 && std::equal(y0, y0 + ny, o->ev_y)) {
    std::copy(o->ev_g.begin(), o->ev_g.begin() + nc, g[0]);
  } else if ((st = coulomb_events(o, t0, y0, true, g[0])) != UL_OK) {
    return st;
  }
  for (int kk = 0; kk < K; ++kk) { /* the end first: the integrator's last evaluation */
    const int k = kk ? kk : K;
    const double th = static_cast<double>(k) / K;
    const double* yk = y1;
    if (k < K) {
      ul_hermite(ny, h, y0, f0, y1, f1, th, yt);
      yk = yt;
    }
    if ((st = coulomb_events(o, t0 + th * h, yk, k == K / 2 || k == K, g[k])) != UL_OK) return st;
  }
  for (int j = 0; j < o->ns; ++j) {
    const int c = o->sidx[static_cast<size_t>(j)];
    for (int k = 1; k < K; ++k) {
      if (k == K / 2) continue;
      const int k0 = (k < K / 2) ? 0 : K / 2, k1 = k0 + K / 2;
      const double wgt = static_cast<double>(k - k0) / (k1 - k0);
      g[k][c] = (1.0 - wgt) * g[k0][c] + wgt * g[k1][c];
    }
  }
  o->ev_valid = true;
  o->ev_t = t0 + h;
  std::copy(y1, y1 + ny, o->ev_y);
  std::copy(g[K], g[K] + nc, o->ev_g.begin());
  for (int j = 0; j < o->ns; ++j) { /* a sticking force past its bound at the start */
    const int c = o->sidx[static_cast<size_t>(j)];
    if (g[0][c] < -UL_BOUND_TOL * o->cbound[static_cast<size_t>(c)]) {
      *theta = 0.0;
      return UL_OK;
    }
  }
  for (int k = 0; k < K; ++k) {
    double best = 2.0;
    for (int c = 0; c < nc; ++c) {
      for (int pass = 0; pass < (o->stuck[static_cast<size_t>(c)] ? 1 : 2); ++pass) {
        const double off = pass ? o->v_tol : 0.0;
        if (!(g[k][c] + off > 0.0 && g[k + 1][c] + off <= 0.0)) continue;
        double root;
        EventOne one = {o, c, off};
        if ((st = ul_event_root(ny, t0, h, y0, f0, y1, f1, event_one, &one, static_cast<double>(k) / K,
                                g[k][c] + off, static_cast<double>(k + 1) / K, g[k + 1][c] + off, &root)) != UL_OK) {
          return st;
        }
        best = std::fmin(best, root);
      }
    }
    if (best <= 1.0) {
      *theta = best;
      return UL_OK;
    }
  }
  return UL_OK;
}

/* Decides the mode of the components in[c] at (t, y) by the box QP over their Delassus
 * matrix with the drive held (every sticking component is among them), and projects the
 * velocities onto the new sticking set; force_slip as in core/sim.c's mode_decide. */
ulStatus coulomb_decide(OdeTwin* o, double t, double* y, const signed char* in, int force_slip, bool* changed_out,
                        char* err, size_t err_sz) {
  const auto& un = o->w->un;
  const int nf = o->nf, n = o->w->s.n, nc = o->nc;
  const size_t nd = o->acc.size();
  int list[2 * UL_MAX_LINKS], m = 0;
  o->rc_valid = false;
  o->ev_valid = false;
  for (int c = 0; c < nc; ++c) {
    if (in[c]) list[m++] = c;
  }
  if (changed_out) *changed_out = false;
  if (m == 0) return UL_OK;
  signed char old_stuck[2 * UL_MAX_LINKS], old_sigma[2 * UL_MAX_LINKS], skip[2 * UL_MAX_LINKS];
  std::copy(o->stuck.begin(), o->stuck.end(), old_stuck);
  std::copy(o->sigma.begin(), o->sigma.end(), old_sigma);
  std::copy(in, in + nc, skip);
  double th[UL_MAX_LINKS], thd[UL_MAX_LINKS], thdd = 0.0, p_env, p_damp;
  double b[1 + 2 * UL_MAX_LINKS], bound[2 * UL_MAX_LINKS], z[2 * UL_MAX_LINKS];
  int state[2 * UL_MAX_LINKS];
  double* a = o->qp.data();
  for (int attempt = 0; attempt < 2; ++attempt) {
    for (int k = 0; k < m; ++k) o->stuck[static_cast<size_t>(list[k])] = 0;
    ode_pose(o, t, y, th, thd, &thdd);
    ode_loads(o, th, skip, &p_env, &p_damp);
    if (!(ode_unit(o, t, y) > 0.0)) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz, "singular equations of motion at t = %.9g s", t);
    }
    rows_make(o, list, m);
    double v[2 * UL_MAX_LINKS];
    rows_rates(o, t, y, th, thd, thdd, list, m, b, v);
    drive_eliminate(o, m, a, b);
    for (int k = 0; k < m; ++k) bound[k] = o->cbound[static_cast<size_t>(list[k])] / un.force;
    ul_regularise(m, a);
    if (!ul_boxqp(m, a, b + 1, bound, z, state, o->work.data())) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "undecidable stick/slip mode at t = %.9g s (%d friction components at rest)", t, m);
    }
    bool changed = false;
    for (int k = 0; k < m; ++k) {
      const size_t c = static_cast<size_t>(list[k]);
      o->stuck[c] = (state[k] == 0);
      if (state[k] != 0) o->sigma[c] = static_cast<signed char>(-state[k]); /* force +bound: moving -1 */
      if (o->stuck[c] != old_stuck[c] || (!o->stuck[c] && o->sigma[c] != old_sigma[c])) changed = true;
    }
    if (changed || force_slip < 0 || attempt == 1) break;
    /* a force at its bound with the mode unchanged (a tie): the component slips */
    int fk = -1;
    for (int k = 0; k < m; ++k) {
      if (list[k] == force_slip) fk = k;
    }
    if (fk < 0) break;
    o->stuck[static_cast<size_t>(force_slip)] = 0;
    o->sigma[static_cast<size_t>(force_slip)] = static_cast<signed char>(z[fk] > 0.0 ? -1 : 1);
    skip[static_cast<size_t>(force_slip)] = 0;
    list[fk] = list[--m];
    if (m == 0) break;
  }
  rebuild_sidx(o);
  if (changed_out) {
    for (int c = 0; c < nc; ++c) {
      const size_t cc = static_cast<size_t>(c);
      if (o->stuck[cc] != old_stuck[cc] || (!o->stuck[cc] && o->sigma[cc] != old_sigma[cc])) *changed_out = true;
    }
  }
  /* the velocities onto the sticking set: u -= M^-1 G^T (G M^-1 G^T)^-1 G u, the drive held */
  const int ms = o->ns;
  if (ms == 0) return UL_OK;
  ode_pose(o, t, y, th, thd, &thdd);
  ode_loads(o, th, nullptr, &p_env, &p_damp); /* (Bullet's responses need the pass) */
  ode_unit(o, t, y);
  rows_make(o, o->sidx.data(), ms);
  double* as = o->qp.data();
  drive_eliminate(o, ms, as, nullptr);
  const int how = ul_chol_safe(ms, as, o->work.data());
  if (!how) return ul_fail(UL_ERR_NUMERIC, err, err_sz, "undecidable stick/slip mode at t = %.9g s", t);
  double v[2 * UL_MAX_LINKS], wv[2 * UL_MAX_LINKS];
  comp_motion(o, t, y, nullptr, 0.0, v, nullptr);
  for (int k = 0; k < ms; ++k) wv[k] = v[o->sidx[static_cast<size_t>(k)]] / un.vel;
  ul_chol_safe_solve(ms, as, o->work.data(), how, wv);
  /* the change of Bullet's velocities (its layout, body units), then of the state's */
  double* du = o->du.data();
  std::fill(o->du.begin(), o->du.end(), 0.0);
  for (int k = 0; k < ms; ++k) {
    const double* rk = &o->resp[static_cast<size_t>(k) * nd];
    const double dk = o->amat[static_cast<size_t>(k + 1)] / o->amat[0]; /* the drive held */
    for (size_t i = 0; i < nd; ++i) du[i] -= wv[k] * (rk[i] - dk * o->unit[i]);
  }
  const double hl = 0.5 * o->w->s.l, c = std::cos(th[n - 1]), sn = std::sin(th[n - 1]);
  const double dthn = du[2] / un.time;
  y[nf] += du[3] * un.vel + hl * dthn * sn;
  y[nf + 1] += du[4] * un.vel - hl * dthn * c;
  double cum = dthn;
  for (int k = 1; k < n; ++k) {
    cum += du[static_cast<size_t>(6 + k - 1)] / un.time;
    y[nf + 2 + (n - 1 - k)] += cum;
  }
  o->rc_valid = false;
  o->ev_valid = false;
  return UL_OK;
}

/* ul/ode.h's event_apply (as core/sim.c's): decides every sticking component and the
 * slipping ones at rest; accumulating events (Zeno) end the run. */
ulStatus coulomb_apply(void* ctx, double t, double* y, char* err, size_t err_sz) {
  OdeTwin* o = static_cast<OdeTwin*>(ctx);
  const int nc = o->nc;
  double g[2 * UL_MAX_LINKS], v[2 * UL_MAX_LINKS];
  o->ev_valid = false;
  ulStatus st = coulomb_events(o, t, y, true, g);
  if (st != UL_OK) return ul_fail(st, err, err_sz, "singular equations of motion at t = %.9g s", t);
  comp_motion(o, t, y, nullptr, 0.0, v, nullptr);
  signed char in[2 * UL_MAX_LINKS];
  int force_slip = -1;
  double worst = 0.0;
  for (int c = 0; c < nc; ++c) {
    const size_t cc = static_cast<size_t>(c);
    in[c] = o->stuck[cc] || (o->sigma[cc] * v[c] <= o->v_tol);
    if (o->stuck[cc] && g[c] <= worst) {
      worst = g[c];
      force_slip = c;
    }
  }
  if (force_slip < 0) { /* none past its bound: the one closest to it is the candidate */
    double best = INFINITY;
    for (int c = 0; c < nc; ++c) {
      if (o->stuck[static_cast<size_t>(c)] && g[c] < best) {
        best = g[c];
        force_slip = (g[c] <= UL_BOUND_TOL * o->cbound[static_cast<size_t>(c)]) ? c : -1;
      }
    }
  }
  bool changed = false;
  if ((st = coulomb_decide(o, t, y, in, force_slip, &changed, err, err_sz)) != UL_OK) return st;
  if (!changed) return UL_OK;
  o->events++;
  const double span = UL_ZENO_SPAN * 2.0 * UL_PI / o->w->p.omega;
  const double oldest = o->zeno_t[o->zeno_k];
  o->zeno_t[o->zeno_k] = t;
  o->zeno_k = (o->zeno_k + 1) % UL_ZENO_N;
  if (o->events > UL_ZENO_N && t - oldest < span) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "accumulating stick/slip events (Zeno) at t = %.9g s: %d events within %.3g s", t, UL_ZENO_N,
                   t - oldest);
  }
  return UL_OK;
}

/* ul/ode.h's accepted: the sticking components' time. */
ulStatus coulomb_accepted(void* ctx, double, double h, const double*, char*, size_t) {
  OdeTwin* o = static_cast<OdeTwin*>(ctx);
  for (int k = 0; k < o->ns; ++k) o->stick_time[static_cast<size_t>(o->sidx[static_cast<size_t>(k)])] += h;
  return UL_OK;
}

/* The components of the exact law (those with mu > 0, as core/sim.c's), and the initial
 * mode: every component at rest decided by the box QP. */
ulStatus coulomb_setup(OdeTwin* o, double rtol, char* err, size_t err_sz) {
  ulbWorld* w = o->w;
  const ulParams& p = w->p;
  const int n = p.nlink;
  const size_t nd = o->acc.size(), cmax = static_cast<size_t>(2 * n);
  o->coulomb = true;
  o->comp_at.assign(cmax, -1);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 2; ++d) {
      const double mu = d ? w->mu_n : w->mu_t;
      if (!(mu > 0.0)) continue;
      o->comp_at[static_cast<size_t>(2 * i + d)] = o->nc++;
      o->cl.push_back(i);
      o->ck.push_back(d);
      o->cbound.push_back(mu * w->s.m * p.gravity);
    }
  }
  const size_t nc = static_cast<size_t>(o->nc);
  o->sigma.assign(nc, 1);
  o->stuck.assign(nc, 0);
  o->sidx.assign(nc, 0);
  o->zs.assign(nc, 0.0);
  o->stick_time.assign(nc, 0.0);
  o->ev_g.assign(nc, 0.0);
  o->jac.assign(nc * nd, 0.0);
  o->resp.assign(nc * nd, 0.0);
  o->amat.assign((nc + 1) * (nc + 1), 0.0);
  o->work.assign((nc + 1) * (nc + 1), 0.0);
  o->qp.assign(nc * nc + 1, 0.0);
  o->du.assign(nd, 0.0);
  o->v_tol = ul_coulomb_rest_speed(&p, rtol);
  if (o->nc == 0) return UL_OK;
  o->ode.event_find = coulomb_find;
  o->ode.event_apply = coulomb_apply;
  o->ode.accepted = coulomb_accepted;
  double v[2 * UL_MAX_LINKS];
  comp_motion(o, 0.0, o->y, nullptr, 0.0, v, nullptr);
  signed char in[2 * UL_MAX_LINKS];
  for (int c = 0; c < o->nc; ++c) {
    in[c] = std::fabs(v[c]) <= o->v_tol;
    o->sigma[static_cast<size_t>(c)] = static_cast<signed char>(v[c] >= 0.0 ? 1 : -1);
  }
  return coulomb_decide(o, 0.0, o->y, in, -1, nullptr, err, err_sz);
}

/* ---- ROS34PW2's W ----------------------------------------------------------------------
 *
 * The native model's structured W of the same body (ul_sim_w_prepare: the inertia, the
 * smooth laws' and the dampers' derivatives, the springs; O(N)) in its own layout, whose
 * translation coordinates are P_0 = P_{N-1} - l sum_{j < N-1} e(theta_j) where the twin's
 * are P_{N-1}. With y_twin = Phi(y_nat), (I/hg - J_twin)^-1 = DPhi (I/hg - J_nat)^-1
 * DPhi^-1 for J_twin = DPhi J_nat DPhi^-1 (leaving out the non-stiff term of Phi's
 * curvature). DPhi adds to the translations l e_perp(theta_j) dtheta_j and to their rates
 * l e_perp(theta_j) dtheta_j' - l theta_j' e(theta_j) dtheta_j, per free link j; angles,
 * rates and the ledger pass unchanged. A W-method keeps its order with any W: W only
 * decides which stiff modes are stable, and the twin's result stays Bullet's dynamics. */
ulStatus ode_w_prepare(void* ctx, double t, const double* y, const double*, double hg) {
  OdeTwin* o = static_cast<OdeTwin*>(ctx);
  const int n = o->w->s.n, nf = o->nf;
  const double l = o->w->s.l;
  double yn[UL_MAX_Y];
  std::copy(y, y + o->ny, yn);
  for (int j = 0; j < n - 1; ++j) {
    const double c = std::cos(y[2 + j]), sn = std::sin(y[2 + j]), w = y[nf + 2 + j];
    o->w_c[j] = c;
    o->w_s[j] = sn;
    o->w_thd[j] = w;
    yn[0] -= l * c;
    yn[1] -= l * sn;
    yn[nf] += l * w * sn;
    yn[nf + 1] -= l * w * c;
  }
  return ul_sim_w_prepare(o->wsim, t, yn, hg);
}

ulStatus ode_w_solve(void* ctx, double* x) {
  OdeTwin* o = static_cast<OdeTwin*>(ctx);
  const int n = o->w->s.n, nf = o->nf;
  const double l = o->w->s.l;
  double* q = x;       /* translations, then the angles (unchanged) */
  double* v = x + nf;  /* their rates */
  for (int j = 0; j < n - 1; ++j) { /* DPhi^-1 */
    const double c = o->w_c[j], sn = o->w_s[j], w = o->w_thd[j];
    q[0] += l * sn * q[2 + j];
    q[1] -= l * c * q[2 + j];
    v[0] += l * sn * v[2 + j] + l * w * c * q[2 + j];
    v[1] += -l * c * v[2 + j] + l * w * sn * q[2 + j];
  }
  const ulStatus st = ul_sim_w_solve(o->wsim, x);
  if (st != UL_OK) return st;
  for (int j = 0; j < n - 1; ++j) { /* DPhi */
    const double c = o->w_c[j], sn = o->w_s[j], w = o->w_thd[j];
    q[0] -= l * sn * q[2 + j];
    q[1] += l * c * q[2 + j];
    v[0] += -l * sn * v[2 + j] - l * w * c * q[2 + j];
    v[1] += l * c * v[2 + j] - l * w * sn * q[2 + j];
  }
  return UL_OK;
}

/* The sample at the integrator's state: Bullet's body is put there (its state is the
 * integrator's scratch, not the twin's state) and read as Bullet-stepped runs read it. */
void ode_sample(const void* self, ulSample* out) {
  const OdeTwin* o = static_cast<const OdeTwin*>(self);
  ulbWorld* w = o->w;
  ode_set(const_cast<OdeTwin*>(o), o->t, o->y);
  w->t = o->t;
  w->work = o->y[2 * o->nf];
  w->diss_f = o->y[2 * o->nf + 1];
  w->diss_d = o->y[2 * o->nf + 2];
  sample(w, out);
  out->events = o->events; /* contact mode: the exact law's mode changes and modes */
  for (int c = 0; c < o->nc; ++c) {
    const size_t cc = static_cast<size_t>(c), i = static_cast<size_t>(o->cl[cc]), d = static_cast<size_t>(o->ck[cc]);
    out->stuck[i][d] = static_cast<unsigned char>(o->stuck[cc] != 0);
    out->stick_time[i][d] = o->stick_time[cc];
  }
}

ulStatus ode_advance(void* self, double t_target, char* err, size_t err_sz) {
  try {
    OdeTwin* o = static_cast<OdeTwin*>(self);
    const ulStatus st = ul_integrate(&o->is, &o->ode, &o->t, o->y, t_target, err, err_sz);
    if (st != UL_OK && err && err_sz > 0) {
      char tmp[512];
      std::snprintf(tmp, sizeof tmp, "bullet twin (stepper = core): %s", err);
      std::snprintf(err, err_sz, "%s", tmp);
    }
    return st;
  } catch (...) {
    return backend_error(err, err_sz);
  }
}

void ode_stats(const void* self, ulRunStats* out) { *out = static_cast<const OdeTwin*>(self)->is.stats; }

/* p with the law of the twin's native partner, whose method and settings the integrator
 * takes: the tanh law of the same width in applied mode, the exact law in contact mode;
 * mu_n perturbed as the twin's (test_scale_mu_n). */
ulParams native_partner(const ulParams* p, const ulbOptions& o) {
  ulParams q = *p;
  q.friction_law = (o.friction == ULB_FRICTION_CONTACT) ? UL_FRICTION_COULOMB : UL_FRICTION_TANH;
  q.mu_n = p->mu_n * o.test_scale_mu_n;
  return q;
}

/* The twin's state at t = 0 (read off the world's body, built in the native initial
 * state), its floating-base body, and the integrator as the native model sets it up for
 * its own state (ul_integrator_setup_body, ul_integrator_set_method: the layouts match)
 * with method (ode_method) at rtol_factor times its tolerance; in contact mode the exact
 * law's components and initial mode (coulomb_setup). */
ulStatus ode_setup(OdeTwin* o, const ulParams& p, ulIntegrator method, double rtol_factor, char* err,
                   size_t err_sz) {
  ulbWorld* w = o->w;
  const int n = p.nlink;
  o->nf = n + 1; /* carriers x, y; theta_1 .. theta_{N-1} */
  const int nf = o->nf;
  o->ny = 2 * nf + 3;
  btMultiBody* mb = w->mb.get();
  const auto& un = w->un;
  for (int c = 0; c < 2; ++c) {
    o->y[c] = mb->getJointPos(c) * un.len;
    o->y[nf + c] = mb->getJointVel(c) * un.vel;
  }
  double th = mb->getJointPos(w->yaw_link(0)), thd = mb->getJointVel(w->yaw_link(0)) / un.time;
  for (int k = 1; k < n; ++k) {
    th += mb->getJointPos(w->yaw_link(k));
    thd += mb->getJointVel(w->yaw_link(k)) / un.time;
    o->y[2 + (n - 1 - k)] = th;
    o->y[nf + 2 + (n - 1 - k)] = thd;
  }
  o->fb = ode_body(w);
  const size_t nd = static_cast<size_t>(6 + o->fb->getNumDofs());
  o->acc.assign(nd, 0.0);
  o->unit.assign(nd, 0.0);
  o->force.assign(nd, 0.0);
  o->fb_omega.assign(static_cast<size_t>(n) + 1, btVector3(0, 0, 0));
  o->fb_vel.assign(static_cast<size_t>(n) + 1, btVector3(0, 0, 0));

  /* the native model's settings for its own state, which has the twin's layout (the
     translation coordinates are P_{N-1} here, u = P_0 there: both against L) */
  ulIntegratorState* is = &o->is;
  const ulParams pl = native_partner(&p, w->o);
  ul_integrator_setup_body(is, &pl, 1);
  ul_integrator_set_method(is, &pl, method);
  is->rtol *= rtol_factor;
  o->ode.n = o->ny;
  o->ode.n_int = 3;
  o->ode.ctx = o;
  o->ode.f = ode_rhs;
  if (method == UL_INTEGRATOR_ROS34PW2) {
    /* the W of the smooth laws: the exact law's components, which would restrict it to a
       sticking set, left out */
    ulParams q = pl;
    q.inertia = 1;
    if (w->coulomb) q.mu_t = q.mu_n = 0.0;
    char e[256] = "";
    o->wsim = ul_sim_make(&q, e, sizeof e);
    if (!o->wsim) return ul_fail(UL_ERR_NUMERIC, err, err_sz, "bullet twin (stepper = core): the native W: %s", e);
    o->ode.w_prepare = ode_w_prepare;
    o->ode.w_solve = ode_w_solve;
  }
  return w->coulomb ? coulomb_setup(o, p.rtol * rtol_factor, err, err_sz) : UL_OK;
}

/* stepper = core: the check run's tolerance factor; the energy-balance gap beyond which a
 * run is lost (its ledger is the integrator's: the residual is ~1e-7, so 5% only comes
 * from a failed integration, as for the other engines) */
constexpr double kOdeCheck = 10.0;
constexpr double kOdeBalanceTol = 0.05;

/* The method the native model runs for the twin's partner p_n (run.integrator, or
 * auto's choice with its trial: core/sim.c), with inertia, as the twin has (ROS34PW2 with
 * the native model's W: ode_w_prepare). */
ulIntegrator ode_method(const ulParams& p_n) {
  ulIntegrator m = p_n.integrator;
  if (m == UL_INTEGRATOR_AUTO) {
    ulParams q = p_n;
    q.inertia = 1;
    char err[8];
    ulSim* sim = ul_sim_make(&q, err, sizeof err);
    if (sim && ul_sim_advance(sim, 0.0, err, sizeof err) == UL_OK) m = ul_sim_stats(sim)->method;
    ul_sim_free(sim);
    if (m == UL_INTEGRATOR_AUTO) m = UL_INTEGRATOR_RODAS4;
  }
  return m;
}

/* One integration of p's protocol (or the window [t0, t1] when t1 > t0) at rtol_factor
 * times the method's tolerance. */
ulStatus ode_once(const ulParams* p, const ulbOptions& o, ulIntegrator method, double rtol_factor, double t0,
                  double t1, ulTrajectory* traj, ulProgressFn progress, void* user, ulResult* out,
                  ulbInfo* info, char* err, size_t err_sz) {
  const ulParams pl = window_params(p, t0, t1);
  ulbWorld* made = nullptr;
  ulStatus st = world_make(&pl, &o, 0, 0.0, &made, err, err_sz);
  std::unique_ptr<ulbWorld> w(made);
  if (st != UL_OK) return st;
  std::unique_ptr<OdeTwin> od(new OdeTwin());
  od->w = w.get();
  if ((st = ode_setup(od.get(), pl, method, rtol_factor, err, err_sz)) != UL_OK) return st;
  const ulStepper stepper = {od.get(), "bullet twin", kOdeBalanceTol, ode_advance, ode_sample, ode_stats};
  st = ul_run_stepper(&pl, &stepper, traj, progress, user, out, err, err_sz);
  for (double& e : out->error_estimate) e = NAN;
  if (info) info_of(w.get(), info);
  return st;
}

/* The run with bullet.stepper = core (see OdeTwin; contact mode: coulomb_rhs): the run at the
 * method's tolerance and, for the error estimate, a check over the same window at
 * kOdeCheck times it; the estimate of speed, COT and power is their difference (on the
 * near-zero scale, bullet_levels.h): about the looser run's error where the error shrinks
 * with the tolerance, low where both runs share an error it does not control (README,
 * "The Bullet twin"). While it exceeds bullet.tol the tolerance is divided by kOdeCheck, up to
 * max_refine times (the looser run is then the last one). bullet.extrapolate = no: the
 * run alone, no estimate. */
ulStatus run_ode(const ulParams* p, const ulbOptions& o, ulTrajectory* traj, ulProgressFn progress, void* user,
                 ulResult* out, ulbInfo* info, char* err, size_t err_sz) {
  const auto wall0 = std::chrono::steady_clock::now();
  const ulIntegrator method = ode_method(native_partner(p, o));
  ulbInfo inf;
  std::memset(&inf, 0, sizeof inf);
  ulResult fine, check;
  std::memset(&fine, 0, sizeof fine);
  std::memset(&check, 0, sizeof check);
  double factor = 1.0, est[ULB_EST_COUNT] = {NAN, NAN, NAN};
  long steps = 0, fevals = 0;
  int runs = 0;
  ulStatus st = UL_OK;
  bool have_check = false;
  /* the trajectory of the run reported (the finest) */
  ulTrajectory tr;
  ul_trajectory_init(&tr, p->nlink);
  for (int refine = 0;; ++refine) {
    ul_trajectory_destroy(&tr);
    ul_trajectory_init(&tr, p->nlink);
    st = ode_once(p, o, method, factor, 0.0, 0.0, traj ? &tr : nullptr, progress, user, &fine, &inf, err,
                  err_sz);
    runs++;
    steps += fine.stats.steps;
    fevals += fine.stats.fevals;
    if (st != UL_OK || !o.extrapolate) break;
    if (have_check && (check.start.t != fine.start.t || check.end.t != fine.end.t)) have_check = false;
    if (!have_check) {
      st = ode_once(p, o, method, factor * kOdeCheck, fine.start.t, fine.end.t, nullptr, nullptr, nullptr, &check,
                    nullptr, err, err_sz);
      runs++;
      steps += check.stats.steps;
      fevals += check.stats.fevals;
      if (st != UL_OK) break;
    }
    double worst = 0.0;
    for (int k = 0; k < ULB_EST_COUNT; ++k) {
      const double d = ulb_key_metric(&fine.metrics, k) - ulb_key_metric(&check.metrics, k);
      est[k] = ulb_rel_size(p, &fine.metrics, k, d);
      worst = std::isnan(est[k]) ? INFINITY : std::fmax(worst, est[k]);
    }
    if (worst <= o.tol || refine >= o.max_refine) break;
    /* finer: this run becomes the check of the next one (if that measures the same window) */
    check = fine;
    have_check = true;
    factor /= kOdeCheck;
  }
  if (st == UL_OK) {
    *out = fine;
    for (int k = 0; k < ULB_EST_COUNT; ++k) out->error_estimate[k] = o.extrapolate ? est[k] : NAN;
    out->stats.steps = steps;
    out->stats.fevals = fevals;
    if (traj) {
      *traj = tr; /* handed over */
      ul_trajectory_init(&tr, p->nlink);
    }
  }
  ul_trajectory_destroy(&tr);
  if (info) {
    *info = inf;
    info->dt = 0.0;
    info->steps = steps;
    info->runs = runs;
    info->extrapolated = 0;
    info->stepper = ULB_STEPPER_CORE;
    info->method = method;
    info->tracking_error = 0.0; /* the drive is exact: its angle is not state */
    for (int k = 0; k < ULB_EST_COUNT; ++k) info->error_estimate[k] = (o.extrapolate && st == UL_OK) ? est[k] : NAN;
    info->wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  }
  return st;
}

/* Solver counters summed over the levels of a run. */
struct SolveCounts {
  long solves = 0, fallbacks = 0;
};

/* One level: p's protocol (or the window [t0, t1] when t1 > t0) at the finest step h. */
ulStatus run_level(const ulParams* p, const ulbOptions& o, double h, double spring_h, double t0, double t1,
                   ulTrajectory* traj, ulProgressFn progress, void* user, ulResult* out, ulbInfo* info,
                   SolveCounts* counts, char* err, size_t err_sz) {
  const ulParams pl = window_params(p, t0, t1);
  ulbOptions ol = o;
  ol.dt = h;
  ulbWorld* made = nullptr;
  ulStatus st = world_make(&pl, &ol, 0, spring_h, &made, err, err_sz);
  std::unique_ptr<ulbWorld> w(made);
  if (st != UL_OK) return st;
  const ulStepper stepper = {w.get(), "bullet twin", kBalanceTol, stepper_advance, stepper_sample,
                             stepper_stats};
  st = ul_run_stepper(&pl, &stepper, traj, progress, user, out, err, err_sz);
  for (double& e : out->error_estimate) e = NAN;
  if (info) {
    info_of(w.get(), info);
  }
  if (counts) {
    counts->solves += w->solver->solves;
    counts->fallbacks += w->solver->fallbacks;
  }
  return st;
}

/* The run: one level (extrapolate = 0), or the levels h, 2h, 4h combined
 * (bullet_levels.h); with the automatic step, h halved while the estimate exceeds tol,
 * up to max_refine times (the two finer runs are reused as the next 2h and 4h). The
 * coarser levels measure over the finest level's window; the trajectory is the finest
 * level's. */
ulStatus run(const ulParams* p, const ulbOptions* o_in, ulTrajectory* traj, ulProgressFn progress, void* user,
             ulResult* out, ulbInfo* info, char* err, size_t err_sz) {
  const auto wall0 = std::chrono::steady_clock::now();
  std::memset(out, 0, sizeof *out);
  ulbInfo inf;
  std::memset(&inf, 0, sizeof inf);
  ulStatus st = ul_params_validate(p, err, err_sz);
  if (st != UL_OK) return st;
  const ulbOptions o = o_in ? *o_in : ulb_options_default();
  if ((st = check_options(*p, o, err, err_sz)) != UL_OK) return st;
  if (ulb_stepper_resolve(p, &o) == ULB_STEPPER_CORE) return run_ode(p, o, traj, progress, user, out, info, err, err_sz);
  const double period = 2.0 * UL_PI / p->omega;
  if (o.extrapolate && o.dt > period / 64.0) {
    /* the coarsest level, 4 dt, must itself be a step the twin takes (<= period/16) */
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "bullet.dt must be 0 (default) or in (0, period/64 = %g] s with step doubling "
                   "(bullet.extrapolate = yes: its coarsest level runs at 4 dt <= period/16) (got %g)",
                   period / 64.0, o.dt);
  }
  const bool automatic = (o.dt == 0.0);
  double h = automatic ? default_dt(*p) : o.dt;
  SolveCounts counts;
  ulResult r[3];
  std::memset(r, 0, sizeof r);
  long steps = 0;
  ulbCombination comb;
  std::memset(&comb, 0, sizeof comb);
  int runs = 0;
  const bool periodic = (p->protocol != UL_PROTOCOL_WINDOW);
  /* trajectories of the two finest levels (combined like the ledger at the end) */
  ulTrajectory tr[2];
  ul_trajectory_init(&tr[0], p->nlink);
  ul_trajectory_init(&tr[1], p->nlink);
  struct Guard {
    ulTrajectory* t;
    ~Guard() {
      ul_trajectory_destroy(&t[0]);
      ul_trajectory_destroy(&t[1]);
    }
  } guard{tr};
  ulTrajectory* t_fine = traj ? &tr[0] : nullptr;
  ulTrajectory* t_two = traj ? &tr[1] : nullptr;
  int refine = 0, retry = 0;
  double hmin = 0.0, hmax = 0.0, t0 = 0.0, t1 = 0.0;
  /* one scheme for every level (world_make): the springs are decided by the coarsest
     level of the first three and kept through the refinements and retries (h only
     shrinks; world_make's floor covers the automatic step) */
  const double spring_h = o.extrapolate ? 4.0 * h : h;
  for (;;) {
    /* the three levels; with the automatic step a numeric failure of any of them (a
       coarse level beyond a stability limit) halves h and starts again */
    st = run_level(p, o, h, spring_h, 0.0, 0.0, t_fine, progress, user, &r[0], &inf, &counts, err, err_sz);
    runs++;
    hmin = r[0].stats.h_min;
    hmax = r[0].stats.h_max;
    steps += r[0].stats.steps;
    if (st == UL_OK && o.extrapolate) {
      t0 = r[0].start.t;
      t1 = r[0].end.t;
      for (int lv = 1; lv < 3 && st == UL_OK; ++lv, ++runs) {
        st = run_level(p, o, h * (1 << lv), spring_h, t0, t1, lv == 1 ? t_two : nullptr, nullptr, nullptr, &r[lv], nullptr,
                       &counts, err, err_sz);
        steps += r[lv].stats.steps;
      }
    }
    if (st == UL_ERR_NUMERIC && automatic && retry < o.max_refine) {
      retry++;
      h *= 0.5;
      for (ulTrajectory& t : tr) {
        ul_trajectory_destroy(&t);
        ul_trajectory_init(&t, p->nlink);
      }
      continue;
    }
    break;
  }
  if (st == UL_OK && o.extrapolate) {
    st = ulb_levels_combine(p, &r[0], &r[1], &r[2], o.tol, out, &comb, err, err_sz);
    for (; st == UL_OK && automatic && refine < o.max_refine && ulb_combination_worst(&comb) > o.tol; ++refine) {
      h *= 0.5;
      ulResult fine;
      std::memset(&fine, 0, sizeof fine);
      if (traj) { /* the finer level's trajectory in tr[0], the last finest one in tr[1] */
        ul_trajectory_destroy(&tr[1]);
        tr[1] = tr[0];
        ul_trajectory_init(&tr[0], p->nlink);
      }
      st = run_level(p, o, h, spring_h, 0.0, 0.0, t_fine, progress, user, &fine, &inf, &counts, err, err_sz);
      runs++;
      if (st != UL_OK) break;
      steps += fine.stats.steps;
      hmin = fine.stats.h_min;
      hmax = fine.stats.h_max;
      if (periodic && (fine.start.t != t0 || fine.end.t != t1)) {
        /* the finer run settled on another window: the coarser levels again over it */
        t0 = fine.start.t;
        t1 = fine.end.t;
        r[0] = fine;
        if (traj) {
          ul_trajectory_destroy(&tr[1]);
          ul_trajectory_init(&tr[1], p->nlink);
        }
        for (int lv = 1; lv < 3 && st == UL_OK; ++lv, ++runs) {
          st = run_level(p, o, h * (1 << lv), spring_h, t0, t1, lv == 1 ? t_two : nullptr, nullptr, nullptr, &r[lv], nullptr,
                         &counts, err, err_sz);
          steps += r[lv].stats.steps;
        }
      } else {
        r[2] = r[1];
        r[1] = r[0];
        r[0] = fine;
      }
      if (st == UL_OK) st = ulb_levels_combine(p, &r[0], &r[1], &r[2], o.tol, out, &comb, err, err_sz);
    }
    if (st == UL_OK) {
      for (int k = 0; k < 3; ++k) out->error_estimate[k] = comb.est[k];
    }
  } else if (st == UL_OK) {
    *out = r[0];
  }
  if (st == UL_OK && traj) {
    /* the trajectory: the same combination of the levels as the result (sample by
       sample, 2 x(h) - x(2h), when extrapolated and the samples coincide), else the
       finest level's */
    ul_trajectory_init(traj, p->nlink);
    const bool combine = comb.extrapolated && tr[0].count == tr[1].count;
    for (size_t i = 0; i < tr[0].count && st == UL_OK; ++i) {
      ulSample smp = tr[0].samples[i];
      if (combine && tr[1].samples[i].t == smp.t) ulb_sample_extrapolate(&tr[0].samples[i], &tr[1].samples[i], p->nlink, &smp);
      st = ul_trajectory_push(traj, &smp);
    }
    if (st != UL_OK) ul_fail(st, err, err_sz, "bullet twin: out of memory (trajectory)");
  }
  if (st == UL_OK) {
    out->stats.steps = steps;
    out->stats.fevals = steps;
    out->stats.h_min = hmin;
    out->stats.h_max = hmax;
  }
  if (info) {
    *info = inf;
    info->stepper = ULB_STEPPER_BULLET;
    info->method = UL_INTEGRATOR_AUTO;
    info->dt = h;
    info->steps = steps;
    info->runs = runs;
    info->extrapolated = comb.extrapolated;
    for (int k = 0; k < 3; ++k) info->error_estimate[k] = o.extrapolate && st == UL_OK ? comb.est[k] : NAN;
    info->fallbacks = counts.fallbacks;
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
    return p ? default_dt(*p) : 0.0;
  } catch (...) {
    return 0.0;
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
    world_make(p, o, 1, 0.0, &w, err, err_sz);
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
    world_make(p, o, validate, 0.0, &w, err, err_sz);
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
    std::unique_ptr<ulbWorld> w(make_world(*p, o, s, o.friction == ULB_FRICTION_CONTACT, false));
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
