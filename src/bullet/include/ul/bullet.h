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
 * Joint springs and dampers are joint torques -k q - b q' each step; link N follows
 * ul_drive() through a btMultiBodyJointMotor position servo that lands exactly on
 * the prescribed angle at the end of every step (tracking error reported).
 *
 * Friction. ULB_FRICTION_APPLIED: each step the paper's law (ul_link_force, with
 * the native regulariser) is evaluated from each link's Bullet velocity and
 * applied as a force at the link centre plus a moment. ULB_FRICTION_CONTACT (dry
 * or hybrid): gravity and a ground plane; each link's mass hangs on its own
 * vertical slider with a sphere at the link centre, so each link carries exactly
 * its own weight and the normal load comes from Bullet's contact solver; the
 * links' own contact friction is 0 and a custom btMultiBodyConstraint gives every
 * link two rows, along its own tangent and normal, bounded by mu_t N dt and
 * mu_n N dt (true Coulomb stiction, independent of yaw). Any viscous part of a
 * hybrid environment is applied as forces.
 *
 * Ledger. Every impulse Bullet applies in a step (motor, friction forces or rows,
 * joint damping, contact normals, gravity) is multiplied by the midpoint of the
 * generalised velocities before and after the step; U is the kinetic energy of
 * Bullet's link velocities plus the joint springs' elastic energy. The residual
 * |W - Ed - dU| / W is first order in dt (~3e-6 on the base case at the default step).
 *
 * Units. Inside Bullet everything is in body units (length L, mass M, time 1/omega),
 * because Bullet zeroes the inverse articulated inertia of a joint below 2.2e-16
 * (a C. elegans link would freeze in SI); this API is SI throughout.
 *
 * Steps are fixed: semi-implicit Euler (Bullet's), with the drive, springs, dampers
 * and applied friction explicit. Contact mode uses Bullet's iterative constraint
 * solver (solver_iterations).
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

/* Default time step of the twin, s. The convergence study `test_bullet dt_study`
 * (tests/bullet/test_bullet.c): at this step the applied-mode discrepancies to native
 * on speed, COT and power are at most 0.1% on the base case (dry; 0.03% viscous) and
 * 0.04% on the corn snake, a tenth of the 1% gate; they fall first order in dt (about
 * 2x per halving), and the energy residual is ~3e-6. Halving it doubles the wall time.
 * ulb_dt_default() caps it for bodies with fast explicit modes. */
#define ULB_DT_DEFAULT 5e-5

typedef enum ulbFriction {
  ULB_FRICTION_APPLIED = 0, /* the paper's law as forces from each link's velocity */
  ULB_FRICTION_CONTACT,     /* ground contact + per-link Coulomb constraint rows (dry, hybrid) */
  ULB_FRICTION_COUNT
} ulbFriction;

typedef struct ulbOptions {
  double dt;               /* time step, s; 0 = ulb_dt_default(p). The run lands on sample
                              and window times by shortening steps, never lengthening them */
  ulbFriction friction;
  int solver_iterations;   /* constraint solver iterations per step (>= 1) */
  double test_scale_mu_n;  /* test-only perturbation: the twin uses mu_n * this (1 = none) */
} ulbOptions;

/* dt = 0 (the default step), applied friction, 100 solver iterations (stopping early
 * once converged), no perturbation. Inline, so that the plain-C engine descriptor
 * (bullet_engine.c) parses [bullet] keys without the Bullet module. */
static inline ulbOptions ulb_options_default(void) {
  ulbOptions o = {0.0, ULB_FRICTION_APPLIED, 100, 1.0};
  return o;
}

/* The step used when ulbOptions.dt = 0: ULB_DT_DEFAULT, capped at 0.5 / w_fast where
 * w_fast = max_j (sqrt(k_j / J) + b_j / J) + c_n l / m (J = m l^2 / 12; the viscous term
 * only in viscous and hybrid media): the joint springs, dampers and viscous drag are
 * explicit forces, stable for dt w < 2. Also capped at period / 16. s. */
double ulb_dt_default(const ulParams* p);

/* "applied" / "contact" ("?" if out of range). */
static inline const char* ulb_friction_name(ulbFriction f) {
  return f == ULB_FRICTION_APPLIED ? "applied" : f == ULB_FRICTION_CONTACT ? "contact" : "?";
}

/* What the twin did, for reports. */
typedef struct ulbInfo {
  double dt;               /* nominal time step, s */
  double tracking_error;   /* max |theta_N - drive| at the end of a step, rad */
  double load_min, load_max; /* contact: smallest / largest normal load of a link over the run,
                              as a fraction of its weight m g (1, 1 in applied mode) */
  const char* precision;   /* "double" (float64 Bullet) */
  const char* friction;    /* ulb_friction_name() */
  char version[32];        /* Bullet version, e.g. "3.24" */
  long steps;              /* Bullet steps taken */
  double wall_time;        /* s of wall-clock time spent in the run (not part of any result) */
} ulbInfo;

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

/* One step of the nominal dt. UL_OK, or UL_ERR_NUMERIC (non-finite state, runaway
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
 * periodic_cycles cycles), samples every sample_dt into traj if not NULL, and fills
 * out with ul_metrics_compute over the twin's own ledger. out->stats: steps = Bullet
 * steps, fevals = steps, h_min/h_max the step sizes used. Nullable: o, traj,
 * progress, info, err. */
ulStatus ulb_run(const ulParams* p, const ulbOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulbInfo* info, char* err, size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_BULLET_H */
