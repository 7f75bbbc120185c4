/* undulab core: the reduced model of lateral undulatory locomotion of
 * Yaqoob, Porfiri & Pugno (J. R. Soc. Interface 22:20240440, 2025), sections 2-3.
 *
 * A planar chain of N rigid links (equal length l = L/N, mass m = M/N, moment of
 * inertia m l^2/12 about the link centre) with viscoelastic joints. The absolute
 * angle of link N is prescribed, theta_N(t) = phase + a sin(omega t); the rest of
 * the body follows passively. The generalised coordinates are those of eq 2.5:
 *   q = (u1, u2, theta_1 ... theta_{N-1})        (N+1 entries)
 * where (u1, u2) is the free end point of link 1. Link i runs from joint point
 * P_{i-1} to P_i, P_0 = (u1, u2), P_i = P_{i-1} + l (cos theta_i, sin theta_i).
 * Forward is the heading (cos phase, sin phase), from link 1 towards link N.
 *
 * The ground acts through anisotropic dry (Coulomb) friction at the link
 * midpoints (eqs 2.7-2.8, sgn regularised by tanh(v/eps)), anisotropic viscous
 * drag integrated exactly along each link (eqs 2.9-2.10), or both (hybrid).
 * Alongside the state the integrator carries an energy ledger: actuator work W
 * (eq 2.12 with lambda from eq 2.13), friction and damping dissipation Ed and
 * the kinetic + elastic energy U (eq 2.15), so that every run reports the
 * balance residual |W - Ed - dU| / |W| (eq 2.14).
 *
 * Units are SI throughout: m, kg, s, N, N m, rad, J, W. The library never
 * prints and never exits: it returns a ulStatus and, where it takes one, writes
 * a readable message into a caller-owned buffer (err, err_sz; err may be NULL).
 */
#ifndef UL_CORE_H
#define UL_CORE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- constants (units in comments) ---------------------------------------- */
#define UL_PI 3.14159265358979323846
#define UL_MAX_LINKS 128                  /* largest N supported */
#define UL_MAX_JOINTS (UL_MAX_LINKS - 1)  /* joints between links */
#define UL_MAX_Q (UL_MAX_LINKS + 1)       /* generalised coordinates: u1, u2, theta_1..theta_{N-1} */
#define UL_G_STANDARD 9.81                /* m/s^2, default gravitational acceleration */

/* ---- status ----------------------------------------------------------------- */
typedef enum ulStatus {
  UL_OK = 0,
  UL_ERR_ARG,      /* bad argument (programmer error caught at run time) */
  UL_ERR_IO,       /* file could not be read or written */
  UL_ERR_PARSE,    /* unparsable input */
  UL_ERR_RANGE,    /* value out of range or contradictory input */
  UL_ERR_NOMEM,    /* allocation failed */
  UL_ERR_NUMERIC,  /* blow-up: non-finite state, runaway energy, step size underflow */
  UL_ERR_BACKEND,  /* an engine (e.g. Bullet) failed or is unavailable */
  UL_STATUS_COUNT
} ulStatus;

/* Short English name of a status ("ok", "numeric failure", ...). Never NULL. */
const char* ul_status_str(ulStatus s);

/* The libraries' version ("0.1.0", UL_VERSION_STRING of the build) and the source
 * revision they were built from (the git commit at configure time, "-dirty" if tracked
 * files differed; "unknown" outside a git checkout). Static strings, never NULL: the
 * provenance that every output (run JSON, sweep CSV, PNG, video, report) carries. */
const char* ul_version(void);
const char* ul_source_revision(void);

/* Formats a message (printf-style) into err, if err is not NULL, and returns s: the one
 * error-reporting helper of every module. Nullable: err. */
ulStatus ul_fail(ulStatus s, char* err, size_t err_sz, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* ---- parameters --------------------------------------------------------------- */
typedef enum ulEnvKind {
  UL_ENV_DRY = 0,  /* Coulomb friction at link midpoints, eqs 2.7-2.8 */
  UL_ENV_VISCOUS,  /* resistive-force-theory drag along the links, eqs 2.9-2.10 */
  UL_ENV_HYBRID,   /* both at once (forces add) */
  UL_ENV_COUNT
} ulEnvKind;

/* Dry friction law (environment.friction_law), for dry and hybrid media. */
typedef enum ulFrictionLaw {
  UL_FRICTION_COULOMB = 0, /* eq 2.8 as written: set-valued sgn per component, with stiction,
                              integrated event by event (no regulariser) */
  UL_FRICTION_TANH,        /* sgn(v) regularised as tanh(v / friction_eps) */
  UL_FRICTION_LAW_COUNT
} ulFrictionLaw;

typedef enum ulProtocol {
  UL_PROTOCOL_WINDOW = 0, /* measure over [t_start, t_end] of a run started from rest */
  UL_PROTOCOL_PERIODIC,   /* run cycle by cycle until per-cycle speed and power settle,
                             then measure the last periodic_cycles cycles */
  UL_PROTOCOL_COUNT
} ulProtocol;

typedef enum ulIntegrator {
  UL_INTEGRATOR_RODAS4 = 0, /* L-stable Rosenbrock 4(3) with a finite-difference Jacobian
                               (dense, O(N^3) per step): a cross-check */
  UL_INTEGRATOR_DOPRI5,     /* explicit Dormand-Prince 5(4): a cross-check on non-stiff cases */
  UL_INTEGRATOR_ROS34PW2,   /* L-stable Rosenbrock-W 3(2) of Rang & Angermann with the chain's
                               structured analytic Jacobian, O(N) per step */
  UL_INTEGRATOR_AUTO,       /* chosen per run from the body's stiffness (default): explicit
                               when the fastest mode allows it (dop853 in a viscous medium,
                               dopri5 with dry friction), else rodas4 (N <= 10) or ros34pw2
                               (ul_sim_method reports the choice) */
  UL_INTEGRATOR_DOP853,     /* explicit Dormand-Prince 8(5,3) of Hairer's DOP853 (after AUTO:
                               the earlier values stay as they were) */
  UL_INTEGRATOR_COUNT
} ulIntegrator;

typedef enum ulMode {
  UL_MODE_UNDULATION = 0, /* net progress along the heading (D > 0) */
  UL_MODE_REVERSED,       /* net progress against the heading (D < 0): polychaete-like */
  UL_MODE_COUNT
} ulMode;

/* Everything that determines a run. Fill it with ul_params_default() and
 * override fields; check it with ul_params_validate(). Constant during a run. */
typedef struct ulParams {
  /* body */
  int nlink;                        /* N, number of links, 2..UL_MAX_LINKS */
  double length;                    /* L, total body length, m (> 0) */
  double mass;                      /* M, total body mass, kg (> 0) */
  double stiffness[UL_MAX_JOINTS];  /* k_j, joint j between links j+1 and j+2 (0-based j), N m/rad (>= 0) */
  double damping[UL_MAX_JOINTS];    /* b_j, same joints, N m s/rad (>= 0) */

  /* environment */
  ulEnvKind env;
  double mu_t, mu_n;     /* dry friction coefficients, tangential / normal, dimensionless (>= 0) */
  double c_t, c_n;       /* viscous (RFT) drag coefficients per unit length, N s/m^2 (>= 0) */
  double gravity;        /* g, m/s^2 (> 0); normal load of link i is m_i g */
  ulFrictionLaw friction_law; /* dry and hybrid: the exact Coulomb law or tanh */
  double friction_eps;   /* tanh law only: regularisation width of sgn, m/s (> 0):
                            sgn(v) ~ tanh(v / friction_eps) */

  /* gait: theta_N(t) = phase + amplitude sin(omega t) */
  double amplitude;      /* a, rad, in (0, pi/2] */
  double omega;          /* angular frequency, rad/s (> 0) */
  double phase;          /* heading of the body and mean angle of link N, rad */

  /* initial state: free links' absolute angles relative to the heading, rad
     (theta_i(0) = phase + init_theta[i-1], i = 1..N-1; default 0: straight body).
     All generalised velocities start at zero; link N starts at its prescribed
     rate a omega. The centre of mass starts at the origin. */
  double init_theta[UL_MAX_LINKS];

  /* inertia: 1 = the paper's equations (eq 2.4, with the links' mass and inertia);
     0 = the inertialess (low-Reynolds, RFT) limit of postulate iv: velocities follow
     from the balance of drag, elastic, damping and actuator forces at every instant.
     Inertialess needs a viscous medium (dry friction needs inertia). */
  int inertia;

  /* run */
  ulProtocol protocol;
  double t_start, t_end;   /* s, measuring window of the window protocol, 0 <= t_start < t_end */
  double periodic_tol;     /* periodic protocol: relative change of per-cycle speed and power
                              between consecutive cycles that counts as settled (> 0) */
  int periodic_cycles;     /* periodic protocol: cycles measured once settled (>= 1) */
  int max_cycles;          /* periodic protocol: give up (numeric failure) after this many cycles */
  ulIntegrator integrator;
  double rtol;             /* relative tolerance of the error-controlled integrator (> 0) */
  double atol;             /* absolute tolerance in units of the natural scales (link length,
                              1 rad, l*omega, omega, energy scale), dimensionless (> 0) */
  double sample_dt;        /* s, trajectory sampling interval; 0 = 1/64 of a cycle */
  long max_steps;          /* step budget of one run (> 0); exceeding it is a numeric failure */

  int cookie;              /* set by ul_params_default(); do not touch */
} ulParams;

/* The paper's base case (figures 4/6/8): N = 3, L = 0.5 m, M = 0.35 kg, k = 1 N m/rad,
 * b = 0.1 N m s/rad, dry, mu_n = c_n = 3, mu_t = c_t = 0.07, a = pi/6, omega = 2 pi,
 * phase 0, window protocol over the default window. */
ulParams ul_params_default(void);

/* Checks every field (range, finiteness, the cookie). UL_OK or UL_ERR_RANGE with a
 * message naming the field, the rule and the value. Nullable: err. */
ulStatus ul_params_validate(const ulParams* p, char* err, size_t err_sz);

/* Names of enum values as used in scene files and reports ("dry", "window", ...). */
const char* ul_env_name(ulEnvKind e);
const char* ul_protocol_name(ulProtocol p);
const char* ul_integrator_name(ulIntegrator i);
const char* ul_mode_name(ulMode m);
const char* ul_friction_law_name(ulFrictionLaw f); /* "coulomb", "tanh" */

/* The relative tolerance method runs at under p: run.rtol, except auto's RODAS4 (x 1/10 in
 * a viscous or hybrid medium, x 100 under the tanh law; core/sim.c says why). */
double ul_method_rtol(const ulParams* p, ulIntegrator method);

/* ---- physics building blocks (shared with the Bullet twin) -------------------- */

/* Regularised sign used for dry friction: tanh(v / eps). */
double ul_sgn_reg(double v, double eps);

/* Prescribed angle of link N and its first two time derivatives at time t (s):
 * rad, rad/s, rad/s^2. Any output pointer may be NULL. */
void ul_drive(const ulParams* p, double t, double* th, double* thd, double* thdd);

/* Force of the environment on one link, in the link's own frame, at its centre:
 *   vt, vn  velocity of the link centre along the tangent / normal, m/s
 *   w       angular velocity of the link, rad/s
 * Outputs: ft, fn force components along tangent / normal, N; tau moment about
 * the centre, N m. Dry: -g mu m sgn(v) per component at the midpoint (eq 2.8);
 * viscous: eq 2.10 integrated exactly over the link (force -c l v, moment
 * -c_n w l^3 / 12). Hybrid: the sum. m_link kg, l_link m. */
void ul_link_force(const ulParams* p, double m_link, double l_link, double vt, double vn,
                   double w, double* ft, double* fn, double* tau);

/* ---- state, kinematics, dynamics ----------------------------------------------- */

/* One snapshot of a run: pose, centre of mass and the energy ledger since t = 0.
 * A trajectory is an array of these; metrics are computed from two of them. */
typedef struct ulSample {
  double t;                      /* s */
  double u[2];                   /* free end point of link 1, m */
  double theta[UL_MAX_LINKS];    /* absolute link angles theta_1..theta_N, rad (first nlink used) */
  double com[2];                 /* centre of mass, m */
  double work;                   /* actuator work W since t = 0, J (eq 2.12) */
  double diss_friction;          /* energy dissipated by the environment since t = 0, J */
  double diss_damping;           /* energy dissipated by joint damping since t = 0, J */
  double energy;                 /* kinetic + elastic energy U at t, J (eq 2.15) */
  /* Dry friction, Coulomb law (all zero otherwise): */
  long events;                   /* stick/slip events since t = 0 */
  double stick_time[UL_MAX_LINKS][2]; /* s each link's tangential [0] and normal [1] velocity
                                         component has stuck since t = 0 */
  unsigned char stuck[UL_MAX_LINKS][2]; /* 1 if that component sticks at t */
} ulSample;

/* Joint points P_0..P_N (nlink+1 rows of x, y in m) of a pose. */
void ul_body_points(const ulParams* p, const double u[2], const double* theta, double (*pts)[2]);

/* Centre of mass (m) of a pose. */
void ul_body_com(const ulParams* p, const double u[2], const double* theta, double com[2]);

/* Result of one evaluation of the equations of motion (eq 2.4). */
typedef struct ulDynamics {
  double qdd[UL_MAX_Q];  /* generalised accelerations (u1'', u2'' m/s^2; theta_i'' rad/s^2) */
  double lambda;         /* actuator torque on the theta_N row, N m (eq 2.13) */
  double p_actuator;     /* lambda * theta_N', W */
  double p_friction;     /* power dissipated by the environment (>= 0), W */
  double p_damping;      /* power dissipated by joint damping (>= 0), W */
} ulDynamics;

/* Evaluates the full nonlinear Euler-Lagrange equations at time t for
 * q, qd (nlink+1 entries each, layout of eq 2.5). UL_OK, or UL_ERR_NUMERIC if
 * the mass matrix is singular or a result is not finite. */
ulStatus ul_dynamics_eval(const ulParams* p, double t, const double* q, const double* qd,
                          ulDynamics* out);

/* Kinetic + elastic energy U (J) at time t (eq 2.15; the body is planar, gravity
 * does no work). */
double ul_energy(const ulParams* p, double t, const double* q, const double* qd);

/* Kinetic and elastic parts separately (J). Either output may be NULL. */
void ul_energy_parts(const ulParams* p, double t, const double* q, const double* qd,
                     double* kinetic, double* elastic);

/* ---- integration -------------------------------------------------------------- */

typedef struct ulRunStats {
  ulIntegrator method; /* the method that ran (run.integrator = auto resolved) */
  long steps;        /* accepted steps */
  long rejected;     /* rejected steps (error too large) */
  long fevals;       /* right-hand-side evaluations */
  long jacobians;    /* Jacobian evaluations (Rosenbrock only) */
  double h_min;      /* smallest accepted step, s */
  double h_max;      /* largest accepted step, s */
} ulRunStats;

typedef struct ulSim ulSim;  /* opaque: params, state, ledger, integrator workspace */

/* Makes a simulation at t = 0 in the initial state. Returns NULL on failure with
 * a message (invalid params, no memory). Free with ul_sim_free. Nullable: err. */
ulSim* ul_sim_make(const ulParams* p, char* err, size_t err_sz);
void ul_sim_free(ulSim* s);  /* NULL is a no-op */

/* Integrates to exactly t_target (>= current time). UL_OK, or UL_ERR_NUMERIC with a
 * message (non-finite state, runaway energy, step underflow, step budget). */
ulStatus ul_sim_advance(ulSim* s, double t_target, char* err, size_t err_sz);

double ul_sim_time(const ulSim* s);
void ul_sim_sample(const ulSim* s, ulSample* out);
const ulRunStats* ul_sim_stats(const ulSim* s);
/* Current generalised coordinates and velocities (nlink+1 entries each). */
void ul_sim_state(const ulSim* s, double* q, double* qd);

/* ---- trajectory ---------------------------------------------------------------- */
typedef struct ulTrajectory {
  int nlink;
  size_t count;        /* samples held */
  size_t cap;          /* allocated */
  ulSample* samples;   /* owned */
} ulTrajectory;

void ul_trajectory_init(ulTrajectory* tr, int nlink);     /* empty, no allocation */
ulStatus ul_trajectory_push(ulTrajectory* tr, const ulSample* s);  /* UL_ERR_NOMEM on failure */
void ul_trajectory_destroy(ulTrajectory* tr);             /* frees samples, leaves it empty */

/* ---- metrics (shared by every engine) ------------------------------------------ */
typedef struct ulMetrics {
  double t0, t1;             /* measuring window, s */
  double duration;           /* t1 - t0, s */
  double cycles;             /* duration * omega / (2 pi) */
  double distance;           /* D: centre-of-mass displacement along the heading, m (signed) */
  double lateral;            /* centre-of-mass displacement across the heading, m */
  double speed;              /* D / duration, m/s (signed) */
  double work;               /* W, actuator work over the window, J */
  double dissipated;         /* Ed = friction + damping dissipation over the window, J */
  double diss_friction;      /* J */
  double diss_damping;       /* J */
  double delta_u;            /* change of kinetic + elastic energy, J */
  double residual;           /* |W - Ed - dU| / |W| (eq 2.14) */
  double cot;                /* Ed / (M D), J/(kg m), signed like D */
  double cot_min;            /* eq 2.19/2.20 (hybrid: sum of both terms), J/(kg m) */
  double efficiency;         /* cot_min / cot (eq 2.16), dimensionless */
  double power;              /* Ed / duration, W */
  double energy_per_cycle;   /* Ed / cycles, J */
  ulMode mode;
} ulMetrics;

/* Metrics over the window from sample a to sample b (b.t > a.t). */
ulStatus ul_metrics_compute(const ulParams* p, const ulSample* a, const ulSample* b,
                            ulMetrics* out, char* err, size_t err_sz);

/* ---- whole runs ---------------------------------------------------------------- */

/* Optional progress report for long runs: called now and then with the current
 * and final simulated time (s). t_final is an estimate for the periodic protocol. */
typedef void (*ulProgressFn)(double t, double t_final, void* user);

typedef struct ulResult {
  ulMetrics metrics;
  ulRunStats stats;
  ulSample start, end;       /* samples bounding the measuring window */
  int cycles_run;            /* periodic protocol: cycles integrated; window: 0 */
  int settled;               /* periodic protocol: 1 if the criterion was met */
  long events;               /* stick/slip events in the window (Coulomb law; else 0) */
  double stick_fraction[UL_MAX_LINKS][2]; /* fraction of the window each link's tangential [0]
                                             and normal [1] component stuck (first nlink rows) */
  /* Engines that estimate their own discretisation error (the Bullet twin): the relative
     error of speed [0], COT [1] and power [2], near-zero speeds on the scale of
     ule_speed_scale (ul/engine.h); NAN when not estimated. The native model: 0, unused. */
  double error_estimate[3];
} ulResult;

/* Runs the protocol of p from the initial state with the native model. If traj is not
 * NULL it receives samples every sample_dt from t = 0 to the end of the run.
 * Nullable: traj, progress, err. */
ulStatus ul_run(const ulParams* p, ulTrajectory* traj, ulProgressFn progress, void* user,
                ulResult* out, char* err, size_t err_sz);

/* ---- the protocol runner: any engine, measured the same way -------------------- */

/* What the protocol runner needs of an engine: a time-stepper it can advance to any
 * time and sample. Every engine (native, Bullet, ...) runs its protocols through
 * ul_run_stepper, so windows, the periodic settle test, trajectory sampling, progress
 * and the blow-up checks are the same for all. */
typedef struct ulStepper {
  void* self;         /* the engine's state, passed to every call */
  const char* label;  /* prefix of messages ("bullet twin"); NULL or "" for none */
  /* relative energy-balance gap |W - Ed - dU| / scale beyond which the run is lost
     (scale = |W| + Ed + |U| + |U0| + ul_energy_scale); engines with a first-order
     ledger need a looser value than the native integrator */
  double balance_tol;
  /* Integrates to exactly t_target (>= the current time). UL_OK or a failure with a
     message (numeric: UL_ERR_NUMERIC). */
  ulStatus (*advance)(void* self, double t_target, char* err, size_t err_sz);
  /* The pose and ledger now (t = the time of the last advance). */
  void (*sample)(const void* self, ulSample* out);
  /* Work counters so far (steps, evaluations...). Nullable: the runner then reports 0. */
  void (*stats)(const void* self, ulRunStats* out);
} ulStepper;

/* Runs p's protocol (window or periodic) with stepper st, which must be at t = 0 in the
 * initial state: samples every sample_dt into traj (if not NULL), checks every sample
 * (finite, energy balance, runaway energy: ul_sample_check), reports progress, and
 * fills out with ul_metrics_compute over the engine's own ledger. Nullable: traj,
 * progress, err. */
ulStatus ul_run_stepper(const ulParams* p, const ulStepper* st, ulTrajectory* traj,
                        ulProgressFn progress, void* user, ulResult* out, char* err, size_t err_sz);

/* Characteristic energy of one cycle of p, J: environment work at the body's speed scale
 * over the amplitude, plus elastic and kinetic energy scales. Used by every engine's
 * blow-up checks and the ledger tolerances. */
double ul_energy_scale(const ulParams* p);

/* The blow-up checks every engine shares: s must be finite, its energy balance
 * |W - Ed - (U - U0)| within balance_tol of the scale |W| + Ed + |U| + |U0| + e_scale,
 * and U below 1e6 (e_scale + |W|). u0 is U at t = 0. UL_OK or UL_ERR_NUMERIC with a
 * message that starts with label (if any). Nullable: label, err. */
ulStatus ul_sample_check(const ulParams* p, const ulSample* s, double u0, double e_scale,
                         double balance_tol, const char* label, char* err, size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_CORE_H */
