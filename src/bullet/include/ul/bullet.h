/* undulab Bullet twin: the reduced model's N-link body rebuilt in Bullet's
 * Featherstone multibody (btMultiBody in a btMultiBodyDynamicsWorld, double
 * precision), run on the same ulParams as the native model and reporting the same
 * ulSample ledger and ulResult metrics (through the shared ul_metrics_compute).
 *
 * Body. A fixed base carries two massless prismatic carriers (x, y) that hold the
 * joint point P_{N-1}; a revolute z joint on the second carrier is link N (the
 * driven link, whose joint angle is its absolute angle theta_N), and revolute z
 * joints run down the chain to link 1 (joint angle theta_i - theta_{i+1}). Links
 * have mass M/N, length L/N and in-plane inertia m l^2/12 about their centres.
 * Joint springs are joint torques -k q, dampers rows (below); link N follows
 * ul_drive() through a btMultiBodyJointMotor position servo that lands exactly on
 * the prescribed angle at the end of every step (tracking error reported).
 *
 * Friction. ULB_FRICTION_APPLIED: the paper's law with the native regulariser, sgn(v) ~
 * tanh(v / eps) per component, as a constraint row per link component solved at the
 * end-of-step velocity (backward Euler: impulse -mu m g dt tanh(v1 / eps)), so the
 * regularised friction is stable at any step instead of chattering once dt > 2 eps /
 * (mu_n g). ULB_FRICTION_CONTACT (dry or hybrid): every link has two Coulomb rows along its
 * own tangent and normal, velocity 0 within +-mu N dt (true stiction, independent of yaw),
 * with N = m g (normal_load = weight) or the normal impulse of Bullet's contact solver on
 * a sphere at the link centre (normal_load = ground: gravity, a ground plane, a vertical
 * slider per link). Viscous drag and the joint dampers are rows too (backward Euler); the
 * joint springs are explicit (symplectic Euler) unless 4 h sqrt(k / J) > 1 at the level's
 * step h (J = m l^2 / 12), then rows too (h^2 k added to the damper's row: backward Euler).
 *
 * Solver. The rows of a step are solved exactly (Newton; twin_rows.h), not by Bullet's
 * Gauss-Seidel sweeps; with ground contacts, by Bullet's sweeps.
 *
 * Step and error estimate. The run is repeated at h, 2h and 4h (the coarser levels over
 * the finest level's window); the result is the Richardson extrapolation 2 run(h) -
 * run(2h) of the ledger (and of the trajectory, sample by sample) when speed and power
 * converge at first order, else the run at h, and the twin reports its own estimate of
 * the relative error of speed, COT and power (bullet_levels.h). With the automatic step
 * (dt = 0) h starts at period / ULB_STEPS_PER_CYCLE and is halved, up to max_refine
 * times, until the estimate is within tol; a level that fails numerically (a coarse step
 * beyond a stability limit) also halves h, up to max_refine times.
 *
 * Ledger. Every impulse Bullet applies in a step (motor, rows, joint torques, contact
 * normals, gravity) is multiplied by the midpoint of the generalised velocities before
 * and after the step; U is the kinetic energy of Bullet's link velocities plus the joint
 * springs' elastic energy. The residual |W - Ed - dU| / W is first order in dt.
 *
 * Units. Inside Bullet everything is in body units (length L, mass M, time 1/omega),
 * because Bullet zeroes the inverse articulated inertia of a joint below 2.2e-16
 * (a C. elegans link would freeze in SI); this API is SI throughout.
 *
 * Protocols run through core's ul_run_stepper (the twin is a ulStepper), so windows,
 * the periodic settle test, sampling and the blow-up checks are those of every engine.
 *
 * The library is a shared module (libul_bullet.so): the engine registry opens it only
 * when the twin runs (its descriptor, bullet_engine.c, is plain C). It never prints or
 * exits. Every function catches C++ exceptions and returns UL_ERR_BACKEND with the
 * message in err. Built without Bullet, every function fails with UL_ERR_BACKEND and
 * "built without Bullet: ...".
 */
#ifndef UL_BULLET_H
#define UL_BULLET_H

#include <stddef.h>

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The automatic step: the finest level starts at period / ULB_STEPS_PER_CYCLE and is
 * halved up to ULB_MAX_REFINE times while the twin's error estimate of speed, COT or
 * power exceeds ULB_TOL_DEFAULT: a fifth of the 0.25% the twin is to agree with the
 * native model to (the box sample, `test_bullet box_sample`, and README.md). */
#define ULB_STEPS_PER_CYCLE 512
#define ULB_TOL_DEFAULT 5e-4
#define ULB_MAX_REFINE 4

typedef enum ulbFriction {
  ULB_FRICTION_APPLIED = 0, /* the paper's regularised law as rows (dry, viscous, hybrid) */
  ULB_FRICTION_CONTACT,     /* per-link Coulomb rows, true stiction (dry, hybrid) */
  ULB_FRICTION_COUNT
} ulbFriction;

typedef enum ulbNormalLoad {
  ULB_LOAD_WEIGHT = 0, /* contact: each link's Coulomb bound from its weight m g */
  ULB_LOAD_GROUND,     /* contact: from Bullet's contact solver (ground plane, sliders) */
  ULB_LOAD_COUNT
} ulbNormalLoad;

/* How the twin advances in time. auto (default): core with the automatic step
 * (bullet.dt = 0) and each link's weight as its normal load, in a dry or hybrid medium up
 * to ULB_CORE_MAX_LINKS links; Bullet's own step otherwise (README, "The Bullet twin":
 * why). */
typedef enum ulbStepper {
  ULB_STEPPER_AUTO = 0,
  ULB_STEPPER_BULLET,     /* Bullet's own step (stepSimulation), levels h, 2h, 4h */
  ULB_STEPPER_CORE,       /* Bullet's articulated-body dynamics integrated by core's methods
                             (ul/ode.h): applied friction, or contact's exact Coulomb law
                             with Bullet's contact Jacobians and responses */
  ULB_STEPPER_COUNT
} ulbStepper;

/* Why stepper core and ground contact do not go together (the engine's parser and
 * ulb_run say it alike). */
#define ULB_MSG_CORE_GROUND                                                                  \
  "bullet.stepper = core: takes each link's weight as its normal load (bullet.normal_load = " \
  "weight); ground contact needs Bullet's step and its contact solver"

/* auto's core stepper in dry and hybrid media up to this many links: the native model runs
 * the tanh law with RODAS4 at any N, whose finite differences of a dense Jacobian of
 * 2 N + 2 columns each cost a pass of Bullet's articulated-body algorithm (O(N)), and the
 * exact law on long straight chains meets stick sets with redundant rows (README, "The
 * Bullet twin"); in a viscous medium the methods are explicit, or ROS34PW2 with the
 * native model's O(N) W on long chains */
#define ULB_CORE_MAX_LINKS 10

/* "auto" / "bullet" / "core" ("?" if out of range). */
static inline const char* ulb_stepper_name(ulbStepper s) {
  return s == ULB_STEPPER_AUTO ? "auto" : s == ULB_STEPPER_BULLET ? "bullet" : s == ULB_STEPPER_CORE ? "core" : "?";
}

typedef struct ulbOptions {
  /* doubles first, then the ints: no padding, so that options blocks compare with memcmp
     (the scene round trip, the fuzzers) */
  double dt;               /* step of the finest level, s; 0 = automatic (see above). The run
                              lands on sample and window times by shortening steps */
  double test_scale_mu_n;  /* test-only perturbation: the twin uses mu_n * this (1 = none) */
  double tol;              /* automatic step: target of the error estimate (relative) */
  ulbFriction friction;
  int solver_iterations;   /* Gauss-Seidel sweeps when the exact solve is not used (>= 1) */
  int extrapolate;         /* 1: levels h, 2h, 4h, Richardson and the error estimate; 0: one run */
  int max_refine;          /* automatic step: halvings allowed */
  ulbNormalLoad normal_load;
  int test_explicit_springs; /* test-only: 1 keeps the joint springs explicit at any step (0) */
  ulbStepper stepper;
  int pad_;                /* always 0: keeps the block free of padding (compared bytewise) */
} ulbOptions;

/* dt = 0 (automatic), applied friction, 100 solver iterations, no perturbation, step
 * doubling on, tol ULB_TOL_DEFAULT, ULB_MAX_REFINE halvings, normal load from the weight.
 * Inline, so that the plain-C engine descriptor (bullet_engine.c) parses [bullet] keys
 * without the Bullet module. */
static inline ulbOptions ulb_options_default(void) {
  ulbOptions o;
  o.dt = 0.0;
  o.test_scale_mu_n = 1.0;
  o.tol = ULB_TOL_DEFAULT;
  o.friction = ULB_FRICTION_APPLIED;
  o.solver_iterations = 100;
  o.extrapolate = 1;
  o.max_refine = ULB_MAX_REFINE;
  o.normal_load = ULB_LOAD_WEIGHT;
  o.test_explicit_springs = 0;
  o.stepper = ULB_STEPPER_AUTO;
  o.pad_ = 0;
  return o;
}

/* The starting step of the finest level when ulbOptions.dt = 0: period /
 * ULB_STEPS_PER_CYCLE, s (0 for NULL). */
double ulb_dt_default(const ulParams* p);

/* "applied" / "contact" ("?" if out of range). */
static inline const char* ulb_friction_name(ulbFriction f) {
  return f == ULB_FRICTION_APPLIED ? "applied" : f == ULB_FRICTION_CONTACT ? "contact" : "?";
}

/* What the twin did, for reports. */
typedef struct ulbInfo {
  double dt;               /* step of the finest level, s */
  double tracking_error;   /* max |theta_N - drive| at the end of a step (finest level), rad */
  double load_min, load_max; /* contact with ground: smallest / largest normal load of a link
                              over the run, as a fraction of its weight m g (else 1, 1) */
  const char* precision;   /* "double" (float64 Bullet) */
  const char* friction;    /* ulb_friction_name() */
  char version[32];        /* Bullet version, e.g. "3.24" */
  long steps;              /* Bullet steps taken, every level */
  double wall_time;        /* s of wall-clock time spent in the run (not part of any result) */
  double error_estimate[3];/* relative error estimate of speed, COT, power (NAN: none) */
  int extrapolated;        /* 1: the result is the Richardson extrapolation */
  int runs;                /* runs made (levels, refinements included) */
  int spring_implicit;     /* the joint springs were rows (stiff, overdamped body) */
  int drag_implicit;       /* viscous drag as rows */
  long fallbacks;          /* steps whose rows Bullet's sweeps solved (exact solve failed) */
  ulbStepper stepper;      /* the stepper that ran (auto resolved) */
  ulIntegrator method;     /* stepper core: the integrator that ran */
} ulbInfo;

/* The stepper that runs p with o: o's own, or auto's choice. auto takes core, which costs
 * 5-9x native everywhere measured, where Bullet's first-order step converges irregularly
 * (stick-slip: the tanh law's crossings, the Coulomb rows' stick-slip changes) or needs
 * fine steps (stiff joint modes: up to 63x in viscous media; README, "The Bullet twin");
 * Bullet's own step with ground contact, with an explicit bullet.dt, and on dry or hybrid
 * chains longer than ULB_CORE_MAX_LINKS. */
static inline ulbStepper ulb_stepper_resolve(const ulParams* p, const ulbOptions* o) {
  if (o->stepper != ULB_STEPPER_AUTO) return o->stepper;
  const int dry_long = p->env != UL_ENV_VISCOUS && p->nlink > ULB_CORE_MAX_LINKS;
  const int ground = o->friction == ULB_FRICTION_CONTACT && o->normal_load == ULB_LOAD_GROUND;
  return (o->dt == 0.0 && !dry_long && !ground) ? ULB_STEPPER_CORE : ULB_STEPPER_BULLET;
}

/* 1 if the twin was built with Bullet; otherwise 0 and the reason in why. Nullable: why. */
int ulb_available(char* why, size_t why_sz);

/* ---- a world you step yourself ---------------------------------------------------- */
typedef struct ulbWorld ulbWorld; /* opaque: Bullet world, body, drive, ledger */

/* Validates p and o, builds the world at t = 0 in the native model's initial state
 * (body straight along the heading or as p->init_theta says, COM at the origin, free
 * links at rest, link N at its prescribed rate). NULL on failure with a message
 * (UL_ERR_RANGE-type problems, out of memory, Bullet missing). Nullable: o (defaults),
 * err. Free with ulb_world_free. */
ulbWorld* ulb_world_make(const ulParams* p, const ulbOptions* o, char* err, size_t err_sz);
void ulb_world_free(ulbWorld* w); /* NULL is a no-op */

/* One step of the nominal dt (the world's own: a world is one level, no step doubling).
 * UL_OK, or UL_ERR_NUMERIC (non-finite state, runaway
 * energy, lost energy balance) or UL_ERR_BACKEND with a message. Nullable: err. */
ulStatus ulb_step(ulbWorld* w, char* err, size_t err_sz);

/* Steps to exactly t_target (>= current time) with equal steps no longer than dt. */
ulStatus ulb_world_advance(ulbWorld* w, double t_target, char* err, size_t err_sz);

double ulb_world_time(const ulbWorld* w);                 /* s */
void ulb_get_sample(const ulbWorld* w, ulSample* out);    /* pose from Bullet + ledger */
void ulb_world_info(const ulbWorld* w, ulbInfo* out);

/* ---- whole runs -------------------------------------------------------------------- */

/* Runs p's protocol in the twin with the same semantics as ul_run (window
 * [t_start, t_end] from the initial state; periodic: cycle by cycle until per-cycle
 * speed and power settle to periodic_tol twice in a row, then measure the next
 * periodic_cycles cycles; the coarser levels measure over the finest level's window),
 * samples every sample_dt into traj if not NULL (with step doubling: the same
 * combination of the levels as the result), and fills out with ul_metrics_compute over
 * the twin's own ledger, and out->error_estimate. out->stats: steps = Bullet steps of
 * every level, fevals = steps, h_min/h_max the finest level's steps. Nullable: o, traj,
 * progress, info, err. */
ulStatus ulb_run(const ulParams* p, const ulbOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulbInfo* info, char* err, size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_BULLET_H */
