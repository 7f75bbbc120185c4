/* undulab MuJoCo engine: the reduced model's N-link body rebuilt in MuJoCo 2.2.2
 * (Debian libmujoco-dev), run on the same ulParams as the native model and reporting
 * the same ulSample ledger and ulResult metrics (through the shared ul_metrics_compute).
 *
 * Body. An MJCF model generated in memory from ulParams (a virtual file system, no file
 * written): the driven link N is the root body, with two slide joints (world x, y) and
 * a hinge z about its tail point P_{N-1} (the hinge angle is the absolute angle
 * theta_N); links N-1 .. 1 hang below it, each on a hinge z at its joint point (joint
 * angle theta_i - theta_{i+1}) with MuJoCo's own joint stiffness k_j and damping b_j
 * (springref 0). Links have mass M/N, length L/N and in-plane inertia m l^2/12 about
 * their centres (the body frame sits at the link centre, x along the link towards the
 * driven end). No gravity, no geoms, no contacts: the ground acts through forces.
 *
 * Drive. A motor actuator on the driven hinge. Its torque is computed in MuJoCo's
 * control callback at every evaluation of the dynamics (every Runge-Kutta stage) so
 * that the driven joint's acceleration is exactly d2/dt2 [a sin(omega t)] at that
 * time; after each step a generalised impulse on the driven joint (propagated to every
 * joint through the integrator's own matrix: M, M + h B for Euler, M - h dF/dv for
 * implicit) lands theta_N exactly on ul_drive(t + h). The actuator work counts both.
 *
 * Forces. ULM_FRICTION_APPLIED: the environment's force on each link, ul_link_force()
 * (the function the native model uses) evaluated from MuJoCo's link velocity at every
 * evaluation of the dynamics, added to qfrc_passive in MuJoCo's passive-force callback
 * (mjcb_passive) at the link centre with its moment. Dry friction uses the regularised
 * law (UL_FRICTION_TANH, same width): explicit forces need a smooth law.
 * ULM_FRICTION_FRICTIONLOSS (dry media, Euler): MuJoCo's own dry friction, compared with
 * the native exact Coulomb law. Every link is its own root body with a hinge (its
 * absolute angle) and two slides along its own tangent and normal carrying
 * frictionloss = mu_t m g and mu_n m g (eq 2.8 with the load m g, true stiction from
 * MuJoCo's constraint solver); before each step the body frames are put back on the
 * slides' origin, so the slides' velocities are the link centre's tangential and normal
 * velocities. The chain is closed by connect equalities at the joint points, the joint
 * springs and dampers are fixed tendons on the relative angles, the drive is a joint
 * equality on link N's hinge; every constraint reference is deadbeat for the step
 * (B = 1/h, K = 1/h^2, MuJoCo's hardest impedance), so theta_N lands to ~1e-9 rad.
 *
 * Ledger. RK4: the actuator, environment and damper powers at each of the four stages,
 * summed with the Runge-Kutta weights (the ledger is integrated with the state, fourth
 * order). Euler and implicit: force at the start of the step (dampers: the implicit
 * force -b qd at the end of the step, as MuJoCo integrates them) times the midpoint of
 * the generalised velocities before and after the step. Frictionloss: MuJoCo's
 * constraint forces (efc_force) times their rows' midpoint velocities: friction rows
 * dissipate, the drive's equality does the actuator work. U = kinetic + elastic energy
 * from MuJoCo's mj_energyPos / mj_energyVel at the current state.
 *
 * Units. Inside MuJoCo everything is in body units (length L, mass M, time 1/omega):
 * MuJoCo clamps inertias and pivots below mjMINVAL = 1e-15, and a C. elegans link
 * (m l^2 / 12 ~ 1e-17 kg m^2) would be distorted in SI. This API is SI throughout.
 *
 * Determinism and threads. A run depends only on its params and options. MuJoCo's
 * callbacks (mjcb_passive, mjcb_control) and its error and warning handlers
 * (mju_user_error, mju_user_warning) are process globals: the module installs them
 * once (pthread_once) as trampolines that dispatch on a thread-local pointer to the
 * world being stepped by the calling thread (none: they do nothing), so worlds step
 * concurrently on different threads. MuJoCo errors are turned into UL_ERR_BACKEND with
 * MuJoCo's text (a thread-local jump buffer around every MuJoCo call); warnings are kept
 * as text and a bad-state warning fails the run. Nothing is printed, no file is written.
 *
 * Protocols run through core's ul_run_stepper (the engine is a ulStepper), so windows,
 * the periodic settle test, sampling and the blow-up checks are those of every engine.
 *
 * The library is a shared module (libul_mujoco.so): the engine registry opens it only
 * when the engine runs (its descriptor, mujoco_engine.c, is plain C). It never prints or
 * exits. Built without MuJoCo, every function fails with UL_ERR_BACKEND and "built
 * without MuJoCo: ...".
 */
#ifndef UL_MUJOCO_H
#define UL_MUJOCO_H

#include <stddef.h>

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The default steps (ulm_dt_default()), chosen by the dt study of tests/mujoco (README
 * "The MuJoCo engine"). RK4: a thousandth of the drive's period, capped for accuracy on
 * the body's fastest explicit mode (ULM_RK4_RATE / (lambda_b + omega_k + c_n l/m)) and by
 * RK4's stability for the slope of the regularised friction on dry ground
 * (ULM_RK4_FRICTION eps / (mu g)). Euler, implicit: ULM_DT_DEFAULT or a 20000th of the
 * period, capped at 0.5 / (omega_k + c_n l / m). s. */
#define ULM_DT_DEFAULT 5e-5
#define ULM_EULER_PERIOD_FRACTION (1.0 / 20000.0)
#define ULM_RK4_PERIOD_FRACTION (1.0 / 1000.0)
#define ULM_RK4_RATE 1.0      /* rate x step of the fastest damper/spring mode (stable to 2.785) */
#define ULM_RK4_FRICTION 2.5  /* of RK4's 2.785 eps / (mu g) */

typedef enum ulmIntegrator {
  ULM_INTEGRATOR_EULER = 0, /* mjINT_EULER: semi-implicit Euler (joint dampers implicit) */
  ULM_INTEGRATOR_RK4,       /* mjINT_RK4: classical 4th-order Runge-Kutta, all explicit */
  ULM_INTEGRATOR_IMPLICIT,  /* mjINT_IMPLICIT: implicit in velocity (dampers, Coriolis) */
  ULM_INTEGRATOR_COUNT
} ulmIntegrator;

typedef enum ulmFriction {
  ULM_FRICTION_APPLIED = 0,  /* ul_link_force as forces in the passive callback (every medium) */
  ULM_FRICTION_FRICTIONLOSS, /* dry, Euler: MuJoCo's frictionloss on link-aligned slides */
  ULM_FRICTION_COUNT
} ulmFriction;

typedef struct ulmOptions {
  double dt;                /* time step, s; 0 = ulm_dt_default(p, integrator). The run lands on
                               sample and window times by shortening steps, never lengthening */
  ulmIntegrator integrator;
  ulmFriction friction;
  double test_scale_mu_n;   /* test-only perturbation: the engine uses mu_n * this (1 = none) */
} ulmOptions;

/* dt = 0 (the default step), the default integrator, applied friction, no perturbation.
 * Inline, so that the plain-C engine descriptor (mujoco_engine.c) parses [mujoco] keys
 * without the MuJoCo module. */
#define ULM_INTEGRATOR_DEFAULT ULM_INTEGRATOR_RK4
static inline ulmOptions ulm_options_default(void) {
  ulmOptions o = {0.0, ULM_INTEGRATOR_DEFAULT, ULM_FRICTION_APPLIED, 1.0};
  return o;
}

/* "euler" / "rk4" / "implicit" ("?" if out of range). */
static inline const char* ulm_integrator_name(ulmIntegrator i) {
  return i == ULM_INTEGRATOR_EULER ? "euler" : i == ULM_INTEGRATOR_RK4 ? "rk4"
         : i == ULM_INTEGRATOR_IMPLICIT ? "implicit" : "?";
}

/* "applied" / "frictionloss" ("?" if out of range). */
static inline const char* ulm_friction_name(ulmFriction f) {
  return f == ULM_FRICTION_APPLIED ? "applied" : f == ULM_FRICTION_FRICTIONLOSS ? "frictionloss" : "?";
}

/* The step used when ulmOptions.dt = 0 for integrator i, s. From the body's fastest
 * rates in MuJoCo's own mass matrix M over the free degrees of freedom (straight and
 * bent at the amplitude): lambda_b = largest eigenvalue of M^-1 B (joint dampers),
 * omega_k = sqrt(largest eigenvalue of M^-1 K) (joint springs); c_n l / m (viscous drag,
 * per link). See the constants above. Makes (and frees) a world; ULM_DT_DEFAULT if p is
 * invalid or MuJoCo is missing. */
double ulm_dt_default(const ulParams* p, ulmIntegrator i);

/* What the engine did, for reports. */
typedef struct ulmInfo {
  double dt;               /* nominal time step, s */
  double tracking_error;   /* max |theta_N - drive| at the end of a step before the landing
                              impulse, rad (the drive's own integration error) */
  const char* integrator;  /* ulm_integrator_name() */
  const char* friction;    /* ulm_friction_name() */
  char version[32];        /* MuJoCo version, e.g. "2.2.2" */
  long steps;              /* MuJoCo steps taken */
  double wall_time;        /* s of wall-clock time spent in the run (not part of any result) */
} ulmInfo;

/* 1 if the engine was built with MuJoCo; otherwise 0 and the reason in why. Nullable: why. */
int ulm_available(char* why, size_t why_sz);

/* ---- a world you step yourself ---------------------------------------------------- */
typedef struct ulmWorld ulmWorld; /* opaque: MuJoCo model and data, drive, ledger */

/* Validates p and o, builds the model at t = 0 in the native model's initial state
 * (body straight along the heading or as p->init_theta says, COM at the origin, free
 * links at rest, link N at its prescribed rate). NULL on failure with a message.
 * Nullable: o (defaults), err. Free with ulm_world_free. */
ulmWorld* ulm_world_make(const ulParams* p, const ulmOptions* o, char* err, size_t err_sz);
void ulm_world_free(ulmWorld* w); /* NULL is a no-op */

/* Steps to exactly t_target (>= current time) with equal steps no longer than dt.
 * UL_OK, UL_ERR_NUMERIC (non-finite state, a MuJoCo bad-state warning, lost energy
 * balance, step budget) or UL_ERR_BACKEND (a MuJoCo error) with a message. */
ulStatus ulm_world_advance(ulmWorld* w, double t_target, char* err, size_t err_sz);

double ulm_world_time(const ulmWorld* w);                 /* s */
void ulm_get_sample(const ulmWorld* w, ulSample* out);    /* pose from MuJoCo + ledger */
void ulm_world_info(const ulmWorld* w, ulmInfo* out);

/* ---- whole runs -------------------------------------------------------------------- */

/* Runs p's protocol through ul_run_stepper (same semantics as ul_run), samples every
 * sample_dt into traj if not NULL, and fills out with ul_metrics_compute over the
 * engine's own ledger. out->stats: steps = MuJoCo steps, fevals = evaluations of the
 * dynamics, h_min/h_max the step sizes used. Nullable: o, traj, progress, info, err. */
ulStatus ulm_run(const ulParams* p, const ulmOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulmInfo* info, char* err, size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_MUJOCO_H */
