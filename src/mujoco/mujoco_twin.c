/* undulab MuJoCo engine: the reduced model's body in MuJoCo 2.2.2.
 *
 * This file writes the MJCF model of a scene (in memory, through a virtual file
 * system), steps it with the paper's environment forces and the prescribed drive,
 * keeps the energy ledger from MuJoCo's own quantities, and runs the protocols through
 * core's ul_run_stepper (the engine is a ulStepper, so it measures exactly like the
 * native model). See ul/mujoco.h for the model. What it has to work around in
 * Debian's MuJoCo 2.2.2:
 *  - the default error handler prints and calls exit(); the default warning handler
 *    prints and appends to MUJOCO_LOG.TXT in the working directory. Both are replaced
 *    once by handlers that keep the text (errors jump back to the guarded call).
 *  - mjcb_passive and mjcb_control are process globals: one trampoline each, installed
 *    once, dispatching on a thread-local pointer to the world the calling thread steps.
 *  - mj_step checks qpos/qvel/qacc and, on a bad value, warns and silently resets the
 *    data to the model's rest state: the warning counters are read after every step.
 *  - inertias and pivots below mjMINVAL (1e-15) are clamped: body units (ul/mujoco.h).
 *  - mjINT_EULER integrates joint damping implicitly (M + h B); mjINT_IMPLICIT uses
 *    M - h dF/dv with dF/dv of the dampers and of the Coriolis forces; forces added in
 *    the passive callback are explicit in all three.
 *
 * Index conventions. The native model numbers links 1..N from the free end to the
 * driven end (0-based i = 0..N-1 here). Applied model: MuJoCo body 0 is the world,
 * body 1 the driven link (0-based N-1), body 1 + k the 0-based link N-1-k. Degrees of
 * freedom (nq = nv = N + 2): 0, 1 the slides (x, y) of the driven link's tail point,
 * 2 the driven hinge (theta_N), 2 + k (k >= 1) the hinge of body 1 + k on its parent,
 * angle theta_{N-1-k} - theta_{N-k} (0-based), which carries the spring and damper of
 * the native joint j = N-1-k (joint_of()). Frictionloss model: body 1 + i is link i;
 * dofs 3i, 3i + 1, 3i + 2 its hinge (theta_i), tangential and normal slides (nv = 3N).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

#include "mujoco_testing.h"
#include "ul/mujoco.h"

/* Energy-balance gap (relative, ul_sample_check) beyond which a run is lost: the
 * explicit ledgers are first order in dt (residual ~1e-6 at the default step), so a gap
 * of 5% of the energy scale only comes from an unstable step. Same as the Bullet twin. */
#define BALANCE_TOL 0.05
/* Steps between two full checks of the state (ul_sample_check) inside an advance;
 * every step checks that the state is finite and that MuJoCo did not warn. */
#define CHECK_EVERY 256
#define MSG_MAX 512

/* ---- errors, warnings and callbacks: process globals made per thread ------------- */

/* A MuJoCo call that may raise an error: the error handler copies the text and jumps
 * back here. One per thread at a time (guards nest through prev). */
typedef struct Guard {
  jmp_buf jb;
  char msg[MSG_MAX];
  struct Guard* prev;
} Guard;

static _Thread_local Guard* tls_guard = NULL;
static _Thread_local ulmWorld* tls_world = NULL;   /* the world this thread is stepping */
static _Thread_local char tls_warning[MSG_MAX];    /* first MuJoCo warning since cleared */

/* What was installed before the module's handlers (called for anything not ours). */
static void (*g_prev_error)(const char*) = NULL;
static void (*g_prev_warning)(const char*) = NULL;
static mjfGeneric g_prev_passive = NULL;
static mjfGeneric g_prev_control = NULL;
static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void on_error(const char* msg) {
  Guard* g = tls_guard;
  if (g) {
    snprintf(g->msg, sizeof g->msg, "%s", msg ? msg : "(no text)");
    longjmp(g->jb, 1);
  }
  /* not inside a call of this module: whoever else uses MuJoCo in this process */
  if (g_prev_error) g_prev_error(msg);
}

static void on_warning(const char* msg) {
  if (tls_guard) {
    if (!tls_warning[0]) {
      snprintf(tls_warning, sizeof tls_warning, "%s", msg ? msg : "");
      /* MuJoCo appends its own clock, which runs in body units here: drop it */
      char* at = strstr(tls_warning, " Time = ");
      if (at) *at = '\0';
    }
    return;
  }
  if (g_prev_warning) g_prev_warning(msg);
}

static void passive_forces(ulmWorld* w);
static void drive_torque(ulmWorld* w);

static void cb_passive(const mjModel* m, mjData* d);
static void cb_control(const mjModel* m, mjData* d);

static void install_handlers(void) {
  g_prev_error = mju_user_error;
  g_prev_warning = mju_user_warning;
  g_prev_passive = mjcb_passive;
  g_prev_control = mjcb_control;
  mju_user_error = on_error;
  mju_user_warning = on_warning;
  mjcb_passive = cb_passive;
  mjcb_control = cb_control;
}

/* ---- the world --------------------------------------------------------------------- */

struct ulmWorld {
  ulParams p;            /* as given: drive, metrics */
  ulParams pf;           /* environment forces: the tanh law, mu_n perturbed (tests) */
  ulmOptions o;          /* dt resolved */
  int n, nv;             /* links, degrees of freedom */
  double l, mass;        /* link length m, link mass kg (SI) */
  struct {
    double len, mass, time;       /* m, kg, s */
    double vel, force, energy;    /* m/s, N, J (= N m) */
  } un;
  mjModel* m;
  mjData* d;
  mjData* aux;           /* scratch data for samples (kinematics, energy at the state) */
  int body[UL_MAX_LINKS];         /* MuJoCo body of native link i (0-based) */
  int dof_drive;                  /* the driven hinge */
  int fl;                /* ULM_FRICTION_FRICTIONLOSS: links are root bodies (hinge, slides
                            along the link's tangent and normal with MuJoCo's frictionloss)
                            joined by connect constraints; the drive is a joint equality */
  int eq_drive;          /* frictionloss: index of the drive's equality */
  double w_constraint;   /* frictionloss: work of the connect constraints, J (not in the
                            ledger: it shows in the residual) */

  /* state and ledger (SI) */
  double t;              /* s */
  long steps, fevals;
  double work, diss_f, diss_d;    /* J */
  double u0, e_scale;             /* J */
  double track_err, h_min, h_max; /* rad, s, s */

  /* one step's evaluations of the dynamics (body units): stage k of the integrator */
  int stage;
  int stage_overflow;
  double st_lam[4], st_vdrive[4], st_penv[4], st_pdamp[4];

  /* scratch (body units), sized once */
  mjtNum* v0;            /* qvel at the start of the step (nv) */
  mjtNum* q_env;         /* generalised environment force of the first evaluation (nv) */
  mjtNum* vec;           /* nv */
  mjtNum* vec2;          /* nv */
  mjtNum* dense;         /* nv x nv */
  mjtNum* dense2;        /* nv x nv */
  double lambda_b, omega_k; /* the body's fastest damper rate (1/s) and spring frequency (rad/s) */
};

static void cb_passive(const mjModel* m, mjData* d) {
  ulmWorld* w = tls_world;
  if (w && w->m == m && w->d == d) {
    passive_forces(w);
  } else if (g_prev_passive) {
    g_prev_passive(m, d);
  }
}

static void cb_control(const mjModel* m, mjData* d) {
  ulmWorld* w = tls_world;
  if (w && w->m == m && w->d == d) {
    drive_torque(w);
  } else if (g_prev_control) {
    g_prev_control(m, d);
  }
}

/* ---- small helpers ------------------------------------------------------------------ */

/* Appends printf-style text to a growing buffer (the MJCF text). 0 on out of memory. */
typedef struct Text {
  char* s;
  size_t len, cap;
} Text;

static int text_add(Text* t, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static int text_add(Text* t, const char* fmt, ...) {
  for (;;) {
    va_list ap;
    va_start(ap, fmt);
    const size_t room = t->cap - t->len;
    const int k = vsnprintf(t->s ? t->s + t->len : NULL, t->s ? room : 0, fmt, ap);
    va_end(ap);
    if (k < 0) return 0;
    if (t->s && (size_t)k < room) {
      t->len += (size_t)k;
      return 1;
    }
    size_t cap = t->cap ? 2 * t->cap : 4096;
    while (cap < t->len + (size_t)k + 1) cap *= 2;
    char* s = (char*)realloc(t->s, cap);
    if (!s) return 0;
    t->s = s;
    t->cap = cap;
  }
}

/* Solves a x = b in place (b becomes x) for a dense n x n matrix a (row-major,
 * destroyed) by Gaussian elimination with partial pivoting. 0 if singular. */
static int solve_dense(int n, mjtNum* a, mjtNum* b) {
  for (int c = 0; c < n; ++c) {
    int piv = c;
    for (int r = c + 1; r < n; ++r) {
      if (fabs(a[r * n + c]) > fabs(a[piv * n + c])) piv = r;
    }
    if (!(fabs(a[piv * n + c]) > 0.0)) return 0;
    if (piv != c) {
      for (int k = 0; k < n; ++k) {
        const mjtNum t = a[c * n + k];
        a[c * n + k] = a[piv * n + k];
        a[piv * n + k] = t;
      }
      const mjtNum t = b[c];
      b[c] = b[piv];
      b[piv] = t;
    }
    for (int r = c + 1; r < n; ++r) {
      const mjtNum f = a[r * n + c] / a[c * n + c];
      if (f == 0.0) continue;
      for (int k = c; k < n; ++k) a[r * n + k] -= f * a[c * n + k];
      b[r] -= f * b[c];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    mjtNum s = b[r];
    for (int k = r + 1; k < n; ++k) s -= a[r * n + k] * b[k];
    b[r] = s / a[r * n + r];
  }
  return 1;
}

static double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- options ------------------------------------------------------------------------------ */

static ulStatus check_options(const ulParams* p, const ulmOptions* o, char* err, size_t err_sz) {
  const double period = 2.0 * UL_PI / p->omega;
  if (!(isfinite(o->dt) && o->dt >= 0.0 && o->dt <= period / 16.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "mujoco.dt must be 0 (default) or in (0, period/16 = %g] s (got %g)",
                   period / 16.0, o->dt);
  }
  if ((int)o->integrator < 0 || o->integrator >= ULM_INTEGRATOR_COUNT) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "mujoco.integrator must be euler, rk4 or implicit");
  }
  if ((int)o->friction < 0 || o->friction >= ULM_FRICTION_COUNT) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "mujoco.friction must be applied or frictionloss");
  }
  if (o->friction == ULM_FRICTION_FRICTIONLOSS && p->env != UL_ENV_DRY) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "mujoco.friction = frictionloss needs a dry environment (got %s)",
                   ul_env_name(p->env));
  }
  if (o->friction == ULM_FRICTION_FRICTIONLOSS && o->integrator != ULM_INTEGRATOR_EULER) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "mujoco.friction = frictionloss runs with mujoco.integrator = euler (its "
                   "constraint references are deadbeat for semi-implicit Euler; got %s)",
                   ulm_integrator_name(o->integrator));
  }
  if (!(isfinite(o->test_scale_mu_n) && o->test_scale_mu_n >= 0.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "test_scale_mu_n must be finite and >= 0 (got %g)",
                   o->test_scale_mu_n);
  }
  if (!p->inertia) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "mujoco: body.inertia = 0 (the inertialess limit) is not a MuJoCo model: "
                   "MuJoCo integrates the equations of motion with inertia");
  }
  return UL_OK;
}

/* ---- the model -------------------------------------------------------------------------- */

/* Native 0-based joint j (between links j and j+1, stiffness[j], damping[j]) of the hinge
 * of MuJoCo body 1 + k, k >= 1 (native link N-1-k, whose parent is link N-k): j = N-1-k. */
static int joint_of(int n, int k) { return n - 1 - k; }

/* The MJCF text of p's body in body units (length L, mass M, time 1/omega), at its rest
 * configuration (qpos0 = 0: straight along +x); the initial state is set afterwards. */
static int write_mjcf(const ulParams* p, const ulmOptions* o, double h, Text* t) {
  const int n = p->nlink;
  const double l = 1.0 / n, m = 1.0 / n;  /* body units */
  const double jz = m * l * l / 12.0;
  const double e_unit = p->mass * p->length * p->length * p->omega * p->omega; /* J */
  static const char* const kInteg[ULM_INTEGRATOR_COUNT] = {"Euler", "RK4", "implicit"};
  int ok = text_add(t,
                    "<mujoco model=\"undulab\">\n"
                    "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n"
                    "  <option timestep=\"%.17g\" integrator=\"%s\" gravity=\"0 0 0\">\n"
                    "    <flag contact=\"disable\" energy=\"enable\"/>\n"
                    "  </option>\n"
                    "  <worldbody>\n",
                    h, kInteg[o->integrator]);
  /* the driven link: slides x, y, then the hinge about its tail point P_{N-1} */
  ok = ok && text_add(t,
                      "    <body name=\"link%d\" pos=\"0 0 0\">\n"
                      "      <joint name=\"x\" type=\"slide\" axis=\"1 0 0\"/>\n"
                      "      <joint name=\"y\" type=\"slide\" axis=\"0 1 0\"/>\n"
                      "      <joint name=\"drive\" type=\"hinge\" axis=\"0 0 1\" pos=\"%.17g 0 0\"/>\n"
                      "      <inertial pos=\"0 0 0\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n",
                      n, -0.5 * l, m, 0.01 * jz, jz, jz);
  /* the rest of the chain, each on a hinge at its head point (the parent's tail) */
  for (int k = 1; k < n; ++k) {
    const int j = joint_of(n, k);
    const double kj = p->stiffness[j] / e_unit, bj = p->damping[j] / (e_unit / p->omega);
    ok = ok && text_add(t,
                        "%*s<body name=\"link%d\" pos=\"%.17g 0 0\">\n"
                        "%*s  <joint name=\"j%d\" type=\"hinge\" axis=\"0 0 1\" pos=\"%.17g 0 0\" "
                        "stiffness=\"%.17g\" damping=\"%.17g\"/>\n"
                        "%*s  <inertial pos=\"0 0 0\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n",
                        4 + 2 * k, "", n - k, -l, 4 + 2 * k, "", j + 1, 0.5 * l, kj, bj, 4 + 2 * k,
                        "", m, 0.01 * jz, jz, jz);
  }
  for (int k = n - 1; k >= 0; --k) ok = ok && text_add(t, "%*s</body>\n", 4 + 2 * k, "");
  ok = ok && text_add(t,
                      "  </worldbody>\n"
                      "  <actuator>\n"
                      "    <motor name=\"drive\" joint=\"drive\" gear=\"1\"/>\n"
                      "  </actuator>\n"
                      "</mujoco>\n");
  return ok;
}

/* Solver impedance of every constraint of the frictionloss model: MuJoCo's hardest. */
#define FL_SOLIMP "0.9999 0.9999 0.001 0.5 2"

/* The MJCF text of the frictionloss experiment (body units, rest configuration straight
 * along +x): every link a root body with a hinge (its absolute angle) and two slides
 * along its own tangent and normal (the hinge comes first, so the slides turn with it),
 * frictionloss mu m g on each slide (the paper's per-component law with the load m g);
 * connect equalities at the joint points; the joint springs and dampers as fixed tendons
 * on the relative angles; the drive as a joint equality on link N's hinge. The solver
 * references are set per step (direct format, deadbeat: FL_SOLIMP with B = 1/h, K = 1/h^2). */
static int write_mjcf_fl(const ulParams* p, double h, Text* t) {
  const int n = p->nlink;
  const double l = 1.0 / n, m = 1.0 / n, jz = m * l * l / 12.0;
  const double g = p->gravity / (p->length * p->omega * p->omega); /* body units */
  const double e_unit = p->mass * p->length * p->length * p->omega * p->omega;
  int ok = text_add(t,
                    "<mujoco model=\"undulab-frictionloss\">\n"
                    "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n"
                    "  <option timestep=\"%.17g\" integrator=\"Euler\" gravity=\"0 0 0\" "
                    "iterations=\"200\" tolerance=\"1e-14\">\n"
                    "    <flag contact=\"disable\" energy=\"enable\"/>\n"
                    "  </option>\n"
                    "  <worldbody>\n",
                    h);
  for (int i = 0; i < n; ++i) {
    ok = ok && text_add(t,
                        "    <body name=\"link%d\" pos=\"%.17g 0 0\">\n"
                        "      <joint name=\"h%d\" type=\"hinge\" axis=\"0 0 1\"/>\n"
                        "      <joint name=\"t%d\" type=\"slide\" axis=\"1 0 0\" frictionloss=\"%.17g\" "
                        "solreffriction=\"-1 -1\" solimpfriction=\"" FL_SOLIMP "\"/>\n"
                        "      <joint name=\"n%d\" type=\"slide\" axis=\"0 1 0\" frictionloss=\"%.17g\" "
                        "solreffriction=\"-1 -1\" solimpfriction=\"" FL_SOLIMP "\"/>\n"
                        "      <inertial pos=\"0 0 0\" mass=\"%.17g\" diaginertia=\"%.17g %.17g %.17g\"/>\n"
                        "    </body>\n",
                        i + 1, (i + 0.5) * l - 0.5, i + 1, i + 1, p->mu_t * m * g, i + 1, p->mu_n * m * g,
                        m, 0.01 * jz, jz, jz);
  }
  ok = ok && text_add(t, "  </worldbody>\n  <equality>\n");
  for (int i = 0; i + 1 < n; ++i) {
    ok = ok && text_add(t,
                        "    <connect body1=\"link%d\" body2=\"link%d\" anchor=\"%.17g 0 0\" "
                        "solref=\"-1 -1\" solimp=\"" FL_SOLIMP "\"/>\n",
                        i + 1, i + 2, 0.5 * l);
  }
  ok = ok && text_add(t,
                      "    <joint joint1=\"h%d\" polycoef=\"0 0 0 0 0\" solref=\"-1 -1\" "
                      "solimp=\"" FL_SOLIMP "\"/>\n"
                      "  </equality>\n  <tendon>\n",
                      n);
  for (int j = 0; j + 1 < n; ++j) {
    const double kj = p->stiffness[j] / e_unit, bj = p->damping[j] / (e_unit / p->omega);
    ok = ok && text_add(t,
                        "    <fixed stiffness=\"%.17g\" damping=\"%.17g\" springlength=\"0\">"
                        "<joint joint=\"h%d\" coef=\"1\"/><joint joint=\"h%d\" coef=\"-1\"/></fixed>\n",
                        kj, bj, j + 2, j + 1);
  }
  ok = ok && text_add(t, "  </tendon>\n</mujoco>\n");
  return ok;
}

/* Compiles the MJCF text through a virtual file system. NULL with MuJoCo's message. */
static mjModel* compile(const Text* t, char* err, size_t err_sz) {
  static const char kName[] = "undulab.xml";
  mjVFS* vfs = (mjVFS*)malloc(sizeof *vfs);
  if (!vfs) {
    ul_fail(UL_ERR_NOMEM, err, err_sz, "mujoco: out of memory");
    return NULL;
  }
  mjModel* m = NULL;
  char msg[MSG_MAX] = "";
  Guard g;
  g.msg[0] = '\0';
  g.prev = tls_guard;
  mj_defaultVFS(vfs);
  if (setjmp(g.jb) != 0) {
    tls_guard = g.prev;
    ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: MuJoCo error while loading the model: %s", g.msg);
    mj_deleteVFS(vfs);
    free(vfs);
    return NULL;
  }
  tls_guard = &g;
  if (mj_makeEmptyFileVFS(vfs, kName, (int)t->len) != 0) {
    snprintf(msg, sizeof msg, "cannot make the in-memory model file");
  } else {
    const int id = mj_findFileVFS(vfs, kName);
    memcpy(vfs->filedata[id], t->s, t->len);
    m = mj_loadXML(kName, vfs, msg, (int)sizeof msg);
  }
  tls_guard = g.prev;
  mj_deleteVFS(vfs);
  free(vfs);
  if (!m) {
    ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: MuJoCo could not compile the model: %s", msg);
  } else if (msg[0]) {
    /* a warning of the compiler (its test step): the model is not what was meant */
    mj_deleteModel(m);
    m = NULL;
    ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: MuJoCo warned while compiling the model: %s", msg);
  }
  return m;
}

/* fn(w) with MuJoCo's errors caught, and w as this thread's world for the callbacks:
 * 1 on success, 0 with MuJoCo's error text in msg (the data is then left as MuJoCo left it
 * and the world must not be stepped again). */
static int guarded(void (*fn)(ulmWorld*), ulmWorld* w, char* msg, size_t msg_sz) {
  Guard g;
  g.msg[0] = '\0';
  g.prev = tls_guard;
  ulmWorld* volatile prev_world = tls_world;
  if (setjmp(g.jb) != 0) {
    tls_guard = g.prev;
    tls_world = prev_world;
    if (msg && msg_sz > 0) snprintf(msg, msg_sz, "%s", g.msg);
    return 0;
  }
  tls_guard = &g;
  tls_world = w;
  fn(w);
  tls_world = prev_world;
  tls_guard = g.prev;
  return 1;
}

/* ---- forces and drive (inside MuJoCo's evaluations of the dynamics) ----------------------- */

/* mjcb_passive: the environment's force on each link (ul_link_force at the link centre,
 * from MuJoCo's velocity of the link frame), added to qfrc_passive; the powers of the
 * environment and of MuJoCo's joint dampers at this evaluation. */
static void passive_forces(ulmWorld* w) {
  if (w->fl) return; /* the environment is MuJoCo's own frictionloss */
  const mjModel* m = w->m;
  mjData* d = w->d;
  const int s = w->stage;
  double pd = 0.0;
  for (int i = 0; i < w->nv; ++i) pd += m->dof_damping[i] * d->qvel[i] * d->qvel[i];
  if (s == 0) memcpy(w->vec2, d->qfrc_passive, sizeof(mjtNum) * (size_t)w->nv);
  double pe = 0.0;
  for (int i = 0; i < w->n; ++i) {
    const int b = w->body[i];
    mjtNum vel[6];
    mj_objectVelocity(m, d, mjOBJ_XBODY, b, vel, 1); /* [rot; lin] in the link frame */
    const double vt = vel[3], vn = vel[4], wz = vel[2];
    double ft = 0.0, fn = 0.0, tau = 0.0;
    ul_link_force(&w->pf, w->mass, w->l, vt * w->un.vel, vn * w->un.vel, wz / w->un.time, &ft, &fn,
                  &tau);
    ft /= w->un.force;
    fn /= w->un.force;
    tau /= w->un.energy;
    const mjtNum* r = d->xmat + 9 * b; /* rows of the rotation, world = r local */
    mjtNum f[3] = {r[0] * ft + r[1] * fn, r[3] * ft + r[4] * fn, r[6] * ft + r[7] * fn};
    mjtNum tq[3] = {0.0, 0.0, tau};
    mj_applyFT(m, d, f, tq, d->xpos + 3 * b, b, d->qfrc_passive);
    pe += ft * vt + fn * vn + tau * wz;
  }
  if (s == 0) {
    for (int i = 0; i < w->nv; ++i) w->q_env[i] = d->qfrc_passive[i] - w->vec2[i];
  }
  if (s < 4) {
    w->st_penv[s] = pe;
    w->st_pdamp[s] = pd;
  }
}

/* mjcb_control: the drive torque that gives the driven hinge the prescribed acceleration
 * at this evaluation: qacc = M^-1 (f + lambda e_N) with f = qfrc_passive - qfrc_bias
 * (nothing else acts), so lambda = (thdd - (M^-1 f)_N) / (M^-1)_NN. Exact for RK4's
 * stages; Euler and implicit are landed exactly after the step (step()). */
static void drive_torque(ulmWorld* w) {
  if (w->fl) { /* the drive is a joint equality */
    w->stage++;
    w->fevals++;
    return;
  }
  const mjModel* m = w->m;
  mjData* d = w->d;
  const int nv = w->nv, dn = w->dof_drive;
  for (int i = 0; i < nv; ++i) w->vec[i] = d->qfrc_passive[i] - d->qfrc_bias[i];
  mj_solveM(m, d, w->vec, w->vec, 1);
  memset(w->vec2, 0, sizeof(mjtNum) * (size_t)nv);
  w->vec2[dn] = 1.0;
  mj_solveM(m, d, w->vec2, w->vec2, 1);
  double thdd = 0.0;
  ul_drive(&w->p, d->time * w->un.time, NULL, NULL, &thdd);
  thdd *= w->un.time * w->un.time;
  const double lam = (thdd - w->vec[dn]) / w->vec2[dn];
  d->ctrl[0] = lam;
  const int s = w->stage;
  if (s < 4) {
    w->st_lam[s] = lam;
    w->st_vdrive[s] = d->qvel[dn];
  } else {
    w->stage_overflow = 1;
  }
  w->stage++;
  w->fevals++;
}

/* ---- the default step ------------------------------------------------------------------ */

/* Cholesky factor of the dense symmetric positive definite n x n matrix a (row-major,
 * lower triangle replaced by L). 0 if not positive definite. */
static int cholesky(int n, double* a) {
  for (int j = 0; j < n; ++j) {
    double s = a[j * n + j];
    for (int k = 0; k < j; ++k) s -= a[j * n + k] * a[j * n + k];
    if (!(s > 0.0)) return 0;
    a[j * n + j] = sqrt(s);
    for (int i = j + 1; i < n; ++i) {
      double t = a[i * n + j];
      for (int k = 0; k < j; ++k) t -= a[i * n + k] * a[j * n + k];
      a[i * n + j] = t / a[j * n + j];
    }
  }
  return 1;
}

/* x <- (L L^T)^-1 x */
static void cholesky_solve(int n, const double* l, double* x) {
  for (int i = 0; i < n; ++i) {
    double s = x[i];
    for (int k = 0; k < i; ++k) s -= l[i * n + k] * x[k];
    x[i] = s / l[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = x[i];
    for (int k = i + 1; k < n; ++k) s -= l[k * n + i] * x[k];
    x[i] = s / l[i * n + i];
  }
}

/* Largest eigenvalue of M^-1 X for the Cholesky factor l of M and a diagonal X >= 0
 * (n entries): power iteration on the symmetric X^1/2 M^-1 X^1/2, 0 if X = 0. */
static double max_rate(int n, const double* l, const double* x, double* v, double* u) {
  double lam = 0.0;
  int any = 0;
  for (int i = 0; i < n; ++i) {
    v[i] = sqrt(x[i]) * (1.0 + 0.01 * i);
    any |= x[i] > 0.0;
  }
  if (!any) return 0.0;
  for (int it = 0; it < 300; ++it) {
    for (int i = 0; i < n; ++i) u[i] = sqrt(x[i]) * v[i];
    cholesky_solve(n, l, u);
    double norm = 0.0, dot = 0.0;
    for (int i = 0; i < n; ++i) {
      u[i] *= sqrt(x[i]);
      dot += u[i] * v[i];
      norm += u[i] * u[i];
    }
    norm = sqrt(norm);
    if (!(norm > 0.0)) return 0.0;
    double vv = 0.0;
    for (int i = 0; i < n; ++i) vv += v[i] * v[i];
    const double next = dot / vv; /* Rayleigh quotient of the symmetric form */
    for (int i = 0; i < n; ++i) v[i] = u[i] / norm;
    if (it > 20 && fabs(next - lam) <= 1e-6 * next) return next;
    lam = next;
  }
  return lam;
}

/* The fastest explicit rates of the body (SI): lambda_b = largest eigenvalue of
 * M^-1 B (joint dampers, 1/s) and omega_k = sqrt of the largest eigenvalue of M^-1 K
 * (joint springs, rad/s) over the free degrees of freedom (the driven hinge is
 * prescribed), the largest over the straight body and two bent ones (every joint at
 * the amplitude; alternating signs), from MuJoCo's mass matrix. */
static void body_rates(ulmWorld* w, double* lambda_b, double* omega_k) {
  const mjModel* m = w->m;
  mjData* a = w->aux;
  const int nv = w->nv, nf = nv - 1, dn = w->dof_drive;
  double* mf = w->dense;   /* nf x nf (the free block of M) */
  double* full = w->dense2; /* nv x nv */
  double b[UL_MAX_LINKS + 2], k[UL_MAX_LINKS + 2], v[UL_MAX_LINKS + 2], u[UL_MAX_LINKS + 2];
  /* the free dofs' dampers and springs (the hinges below the driven link) */
  for (int i = 0, r = 0; i < nv; ++i) {
    if (i == dn) continue;
    b[r] = m->dof_damping[i];
    k[r] = 0.0;
    ++r;
  }
  for (int j = 0; j < m->njnt; ++j) {
    const int i = m->jnt_dofadr[j];
    if (i != dn) k[i > dn ? i - 1 : i] = m->jnt_stiffness[j];
  }
  double lb = 0.0, lk = 0.0;
  for (int shape = 0; shape < 3; ++shape) {
    memset(a->qpos, 0, sizeof(mjtNum) * (size_t)nv);
    for (int j = dn + 1; j < nv; ++j) {
      const double s = (shape == 2 && (j % 2)) ? -1.0 : 1.0;
      a->qpos[j] = shape == 0 ? 0.0 : s * w->p.amplitude;
    }
    mj_fwdPosition(m, a);
    mj_fullM(m, full, a->qM);
    for (int i = 0, r = 0; i < nv; ++i) {
      if (i == dn) continue;
      for (int j = 0, c = 0; j < nv; ++j) {
        if (j == dn) continue;
        mf[r * nf + c] = full[i * nv + j];
        ++c;
      }
      ++r;
    }
    if (!cholesky(nf, mf)) continue;
    lb = fmax(lb, max_rate(nf, mf, b, v, u));
    lk = fmax(lk, max_rate(nf, mf, k, v, u));
  }
  *lambda_b = lb / w->un.time;
  *omega_k = sqrt(lk) / w->un.time;
}

static void do_rates(ulmWorld* w) { body_rates(w, &w->lambda_b, &w->omega_k); }

static void do_make_data(ulmWorld* w) {
  w->d = mj_makeData(w->m);
  w->aux = mj_makeData(w->m);
}

/* The default step of integrator integ for a body with rates lambda_b, omega_k (SI):
 * see ulm_dt_default() in ul/mujoco.h. */
static double dt_of(const ulParams* p, ulmIntegrator integ, double lambda_b, double omega_k) {
  const int n = p->nlink;
  const double l = p->length / n, m = p->mass / n;
  const double period = 2.0 * UL_PI / p->omega;
  const double drag = (p->env != UL_ENV_DRY) ? p->c_n * l / m : 0.0;
  if (integ == ULM_INTEGRATOR_RK4) {
    /* every force is explicit: the step is within RK4's stability region for the
       dampers, springs, drag and the regularised friction, whose slope mu m g / eps
       on a link of effective mass >= m makes RK4 unstable beyond 2.785 eps / (mu g) */
    double dt = period * ULM_RK4_PERIOD_FRACTION;
    const double rate = lambda_b + omega_k + drag;
    if (rate > 0.0) dt = fmin(dt, ULM_RK4_RATE / rate);
    if (p->env != UL_ENV_VISCOUS) {
      dt = fmin(dt, ULM_RK4_FRICTION * p->friction_eps / (fmax(p->mu_n, p->mu_t) * p->gravity));
    }
    return dt;
  }
  /* Euler and implicit integrate the dampers implicitly; springs and drag explicit */
  double dt = fmin(ULM_DT_DEFAULT, period * ULM_EULER_PERIOD_FRACTION);
  const double rate = omega_k + drag;
  if (rate > 0.0) dt = fmin(dt, 0.5 / rate);
  return dt;
}

/* ---- making a world ------------------------------------------------------------------ */

static void world_free(ulmWorld* w) {
  if (!w) return;
  if (w->aux) mj_deleteData(w->aux);
  if (w->d) mj_deleteData(w->d);
  if (w->m) mj_deleteModel(w->m);
  free(w->v0);
  free(w->q_env);
  free(w->vec);
  free(w->vec2);
  free(w->dense);
  free(w->dense2);
  free(w);
}

static double energy_now(const ulmWorld* w);

/* Sets MuJoCo's state to the native model's initial state (body straight along the
 * heading or bent as p->init_theta says, COM at the origin, free links and P_{N-1} at
 * rest, link N at its prescribed rate). */
static void set_initial_state(ulmWorld* w) {
  const ulParams* p = &w->p;
  const int n = w->n;
  double th[UL_MAX_LINKS], thd0 = 0.0;
  for (int i = 0; i < n - 1; ++i) th[i] = p->phase + p->init_theta[i];
  ul_drive(p, 0.0, &th[n - 1], &thd0, NULL);
  double u[2] = {0.0, 0.0}, com[2];
  ul_body_com(p, u, th, com);
  u[0] = -com[0];
  u[1] = -com[1];
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(p, u, th, pts);
  mjData* d = w->d;
  mj_resetData(w->m, d);
  /* the slides hold the hinge point P_{N-1} (pos -l/2 in the body frame at qpos0) */
  d->qpos[0] = pts[n - 1][0] / w->un.len + 0.5 / n;
  d->qpos[1] = pts[n - 1][1] / w->un.len;
  d->qpos[2] = th[n - 1];
  for (int k = 1; k < n; ++k) d->qpos[2 + k] = th[n - 1 - k] - th[n - k];
  d->qvel[2] = thd0 * w->un.time;
  if (n > 1) d->qvel[3] = -thd0 * w->un.time; /* link N-1 at rest: relative rate -theta_N' */
  d->time = 0.0;
}

/* The frictionloss model's initial state: each link's body placed at its centre
 * (body_pos, slides at 0), hinges at the absolute angles, link N rotating about P_{N-1}. */
static void set_initial_state_fl(ulmWorld* w) {
  const ulParams* p = &w->p;
  const int n = w->n;
  double th[UL_MAX_LINKS], thd0 = 0.0;
  for (int i = 0; i < n - 1; ++i) th[i] = p->phase + p->init_theta[i];
  ul_drive(p, 0.0, &th[n - 1], &thd0, NULL);
  double u[2] = {0.0, 0.0}, com[2];
  ul_body_com(p, u, th, com);
  u[0] = -com[0];
  u[1] = -com[1];
  double pts[UL_MAX_LINKS + 1][2];
  ul_body_points(p, u, th, pts);
  mjData* d = w->d;
  mj_resetData(w->m, d);
  for (int i = 0; i < n; ++i) {
    mjtNum* bp = w->m->body_pos + 3 * w->body[i];
    bp[0] = 0.5 * (pts[i][0] + pts[i + 1][0]) / w->un.len;
    bp[1] = 0.5 * (pts[i][1] + pts[i + 1][1]) / w->un.len;
    d->qpos[3 * i] = th[i];
  }
  /* link N: centre velocity (l/2) a omega along its normal */
  d->qvel[3 * (n - 1)] = thd0 * w->un.time;
  d->qvel[3 * (n - 1) + 2] = 0.5 * w->l * thd0 / w->un.vel;
  d->time = 0.0;
}

/* Frictionloss model, before each step: each body's frame is put back on its slides'
 * origin (body_pos = the link centre, slides at 0, their velocities turned into the
 * link's own frame), so that the slides' velocities are the centre's tangential and
 * normal velocities, on which MuJoCo's frictionloss acts. The physical state does not
 * change. */
static void reanchor(ulmWorld* w) {
  mjData* d = w->d;
  for (int i = 0; i < w->n; ++i) {
    mjtNum* q = d->qpos + 3 * i;
    mjtNum* v = d->qvel + 3 * i;
    mjtNum* bp = w->m->body_pos + 3 * w->body[i];
    const double c = cos(q[0]), s = sin(q[0]), st = q[1], sn = q[2];
    bp[0] += c * st - s * sn;
    bp[1] += s * st + c * sn;
    q[1] = q[2] = 0.0;
    v[1] -= v[0] * sn;
    v[2] += v[0] * st;
  }
}

/* Frictionloss model: deadbeat references for the step h (body units): friction rows
 * B = 1/h (stick within the step), equalities B = 1/h, K I = 1/h^2 (land the position
 * error within the step); the drive's target theta_N(t + h). */
static void set_references(ulmWorld* w, double h, double target) {
  mjModel* m = w->m;
  const double dmax = 0.9999;
  for (int i = 0; i < m->nv; ++i) {
    m->dof_solref[2 * i] = -1.0;
    m->dof_solref[2 * i + 1] = -dmax / h;
  }
  for (int e = 0; e < m->neq; ++e) {
    m->eq_solref[2 * e] = -dmax / (h * h);
    m->eq_solref[2 * e + 1] = -dmax / h;
  }
  m->eq_data[mjNEQDATA * w->eq_drive] = target;
}

static ulStatus world_make(const ulParams* p, const ulmOptions* o_in, int validate, ulmWorld** out,
                           char* err, size_t err_sz) {
  *out = NULL;
  if (!p) return ul_fail(UL_ERR_ARG, err, err_sz, "params is NULL");
  ulStatus st;
  if (validate && (st = ul_params_validate(p, err, err_sz)) != UL_OK) return st;
  ulmOptions o = o_in ? *o_in : ulm_options_default();
  if ((st = check_options(p, &o, err, err_sz)) != UL_OK) return st;
  pthread_once(&g_once, install_handlers);

  ulmWorld* w = (ulmWorld*)calloc(1, sizeof *w);
  if (!w) return ul_fail(UL_ERR_NOMEM, err, err_sz, "mujoco: out of memory");
  w->p = *p;
  w->o = o;
  w->n = p->nlink;
  w->nv = p->nlink + 2;
  w->l = p->length / p->nlink;
  w->mass = p->mass / p->nlink;
  w->un.len = p->length;
  w->un.mass = p->mass;
  w->un.time = 1.0 / p->omega;
  w->un.vel = w->un.len / w->un.time;
  w->un.force = w->un.mass * w->un.len / (w->un.time * w->un.time);
  w->un.energy = w->un.force * w->un.len;
  /* applied friction is the regularised law (an explicit force needs a smooth one): its
     native partner is the tanh law with the same width */
  w->pf = *p;
  w->pf.friction_law = UL_FRICTION_TANH;
  w->pf.mu_n = p->mu_n * o.test_scale_mu_n;
  w->fl = (o.friction == ULM_FRICTION_FRICTIONLOSS);
  if (w->fl) {
    w->nv = 3 * p->nlink;
    w->dof_drive = 3 * (p->nlink - 1);
    w->eq_drive = p->nlink - 1;
    for (int i = 0; i < w->n; ++i) w->body[i] = 1 + i;
  } else {
    w->dof_drive = 2;
    for (int k = 0; k < w->n; ++k) w->body[w->n - 1 - k] = 1 + k;
  }

  const size_t nv = (size_t)w->nv;
  w->v0 = (mjtNum*)calloc(nv, sizeof(mjtNum));
  w->q_env = (mjtNum*)calloc(nv, sizeof(mjtNum));
  w->vec = (mjtNum*)calloc(nv, sizeof(mjtNum));
  w->vec2 = (mjtNum*)calloc(nv, sizeof(mjtNum));
  w->dense = (mjtNum*)calloc(nv * nv, sizeof(mjtNum));
  w->dense2 = (mjtNum*)calloc(nv * nv, sizeof(mjtNum));
  Text t = {NULL, 0, 0};
  const double h_xml = (o.dt > 0.0 ? o.dt : 2.0 * UL_PI / p->omega * ULM_RK4_PERIOD_FRACTION) / w->un.time;
  if (!w->v0 || !w->q_env || !w->vec || !w->vec2 || !w->dense || !w->dense2 ||
      !(w->fl ? write_mjcf_fl(&w->pf, h_xml, &t) : write_mjcf(p, &o, h_xml, &t))) {
    free(t.s);
    world_free(w);
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "mujoco: out of memory");
  }
  w->m = compile(&t, err, err_sz);
  free(t.s);
  if (!w->m) {
    world_free(w);
    return UL_ERR_BACKEND;
  }
  if (w->m->nv != w->nv || w->m->nq != w->nv || w->m->nu != (w->fl ? 0 : 1) ||
      w->m->nbody != w->n + 1) {
    world_free(w);
    return ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: the compiled model has an unexpected layout");
  }
  /* data (mj_makeData raises a MuJoCo error when out of memory) */
  char msg[MSG_MAX] = "";
  if (!guarded(do_make_data, w, msg, sizeof msg) || !w->d || !w->aux) {
    world_free(w);
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "mujoco: MuJoCo could not allocate its data%s%s",
                   msg[0] ? ": " : "", msg);
  }
  if (w->fl) {
    /* redundant coordinates: the rates of a single link (Euler; tendon dampers explicit) */
    const double jc = w->mass * w->l * w->l / 12.0;
    for (int j = 0; j < w->n - 1; ++j) {
      w->omega_k = fmax(w->omega_k, sqrt(p->stiffness[j] / jc) + p->damping[j] / jc);
    }
    if (w->o.dt == 0.0) w->o.dt = dt_of(p, ULM_INTEGRATOR_EULER, 0.0, w->omega_k);
    set_initial_state_fl(w);
  } else {
    if (!guarded(do_rates, w, msg, sizeof msg)) {
      world_free(w);
      return ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: MuJoCo error: %s", msg);
    }
    if (w->o.dt == 0.0) w->o.dt = dt_of(p, w->o.integrator, w->lambda_b, w->omega_k);
    set_initial_state(w);
  }
  w->u0 = energy_now(w);
  w->e_scale = ul_energy_scale(p);
  *out = w;
  return UL_OK;
}

/* ---- stepping ---------------------------------------------------------------------------- */

static void do_step(ulmWorld* w) { mj_step(w->m, w->d); }

/* x = A^-1 e_N for the matrix A through which the integrator turned the last step's
 * generalised forces into velocity changes (M for RK4, M + h B for Euler with dampers,
 * M - h dF/dv for implicit; M and dF/dv as MuJoCo computed them at the start of the
 * step). 0 if singular. */
static int drive_response(ulmWorld* w, double h, mjtNum* x) {
  const mjModel* m = w->m;
  mjData* d = w->d;
  const int nv = w->nv, dn = w->dof_drive;
  memset(x, 0, sizeof(mjtNum) * (size_t)nv);
  x[dn] = 1.0;
  if (w->o.integrator == ULM_INTEGRATOR_RK4) {
    mj_solveM(m, d, x, x, 1);
    return 1;
  }
  mjtNum* a = w->dense;
  mj_fullM(m, a, d->qM);
  if (w->o.integrator == ULM_INTEGRATOR_EULER) {
    for (int i = 0; i < nv; ++i) a[i * nv + i] += h * m->dof_damping[i];
  } else {
    for (int i = 0; i < nv; ++i) {
      for (int k = 0; k < d->D_rownnz[i]; ++k) {
        const int adr = d->D_rowadr[i] + k;
        a[i * nv + d->D_colind[adr]] -= h * d->qDeriv[adr];
      }
    }
  }
  return solve_dense(nv, a, x);
}

static void sample(const ulmWorld* w, ulSample* out);

static void count_step(ulmWorld* w, double h_si) {
  w->steps++;
  w->h_min = (w->steps == 1) ? h_si : fmin(w->h_min, h_si);
  w->h_max = fmax(w->h_max, h_si);
}

/* Frictionloss model, after MuJoCo's step: the ledger from the constraint forces of the
 * step (MuJoCo's efc_force, from the solve at the start of the step) times their rows'
 * velocities at the midpoint of the step: friction rows -> environment, the drive's
 * equality -> actuator work, connect rows -> w_constraint (ideally 0); the tendon dampers
 * (explicit in Euler) at the start of the step. The drive's miss is the equality's. */
static ulStatus ledger_fl(ulmWorld* w, double h, double h_si, double target, char* err,
                          size_t err_sz) {
  const mjModel* m = w->m;
  mjData* d = w->d;
  const int nv = w->nv, nefc = d->nefc;
  w->track_err = fmax(w->track_err, fabs(target - d->qpos[w->dof_drive]));
  mjtNum* vbar = w->vec;
  for (int i = 0; i < nv; ++i) vbar[i] = 0.5 * (w->v0[i] + d->qvel[i]);
  mjtNum* jv = w->dense; /* nefc <= nv x nv rows here: 2N friction + 2(N-1) + 1 equality */
  if (nefc > nv * nv) return ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: %d constraint rows", nefc);
  mj_mulJacVec(m, d, jv, vbar);
  double work = 0.0, diss_f = 0.0, w_c = 0.0, diss_d = 0.0;
  for (int r = 0; r < nefc; ++r) {
    const double pw = h * d->efc_force[r] * jv[r];
    if (d->efc_type[r] == mjCNSTR_FRICTION_DOF) {
      diss_f -= pw;
    } else if (d->efc_type[r] == mjCNSTR_EQUALITY && d->efc_id[r] == w->eq_drive) {
      work += pw;
    } else {
      w_c += pw;
    }
  }
  for (int j = 0; j + 1 < w->n; ++j) {
    const double b = m->tendon_damping[j];
    const double r0 = w->v0[3 * (j + 1)] - w->v0[3 * j];
    const double rb = vbar[3 * (j + 1)] - vbar[3 * j];
    diss_d += h * b * r0 * rb;
  }
  w->work += work * w->un.energy;
  w->diss_f += diss_f * w->un.energy;
  w->diss_d += diss_d * w->un.energy;
  w->w_constraint += w_c * w->un.energy;
  count_step(w, h_si);
  return UL_OK;
}

/* One step of h seconds: MuJoCo's step (forces and drive torque in the callbacks), the
 * landing impulse on the driven joint, the ledger. */
static ulStatus step(ulmWorld* w, double h_si, char* err, size_t err_sz) {
  mjModel* m = w->m;
  mjData* d = w->d;
  const int nv = w->nv, dn = w->dof_drive;
  const double h = h_si / w->un.time;
  m->opt.timestep = h;
  d->time = w->t / w->un.time;
  double target = 0.0;
  ul_drive(&w->p, w->t + h_si, &target, NULL, NULL);
  if (w->fl) {
    reanchor(w);
    set_references(w, h, target);
  }
  memcpy(w->v0, d->qvel, sizeof(mjtNum) * (size_t)nv);
  w->stage = 0;
  w->stage_overflow = 0;
  tls_warning[0] = '\0';
  char msg[MSG_MAX];
  if (!guarded(do_step, w, msg, sizeof msg)) {
    return ul_fail(UL_ERR_BACKEND, err, err_sz, "mujoco: MuJoCo error at t = %.9g s: %s", w->t, msg);
  }
  static const int kBad[] = {mjWARN_INERTIA, mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC,
                             mjWARN_BADCTRL};
  for (size_t i = 0; i < sizeof kBad / sizeof kBad[0]; ++i) {
    if (d->warning[kBad[i]].number > 0) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "mujoco: MuJoCo reported a bad state at t = %.9g s (%s); mujoco.dt = %g s is "
                     "probably too large for this body",
                     w->t, tls_warning[0] ? tls_warning : "no text", w->o.dt);
    }
  }
  const int expect = (w->o.integrator == ULM_INTEGRATOR_RK4) ? 4 : 1;
  if (w->stage != expect || w->stage_overflow) {
    return ul_fail(UL_ERR_BACKEND, err, err_sz,
                   "mujoco: %d evaluations of the dynamics in one %s step (expected %d): the "
                   "callbacks are not this module's",
                   w->stage, ulm_integrator_name(w->o.integrator), expect);
  }
  for (int i = 0; i < nv; ++i) {
    if (!isfinite(d->qpos[i]) || !isfinite(d->qvel[i])) {
      return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                     "mujoco: non-finite state (dof %d) at t = %.9g s; mujoco.dt = %g s is probably "
                     "too large for this body",
                     i, w->t, w->o.dt);
    }
  }

  if (w->fl) return ledger_fl(w, h, h_si, target, err, err_sz);

  /* Landing: a generalised impulse on the driven joint, propagated through the
     integrator's matrix, puts theta_N exactly on the drive at the end of the step. For
     Euler and implicit this is the same as a constant extra torque dl during the step
     (the step is affine in the forces); for RK4 the stages already had the exact
     acceleration and the correction is round-off. */
  const double miss = target - d->qpos[dn];
  w->track_err = fmax(w->track_err, fabs(miss));
  mjtNum* x = w->vec;
  if (!drive_response(w, h, x) || !(x[dn] > 0.0)) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz, "mujoco: singular drive response at t = %.9g s", w->t);
  }
  const double dl = miss / (h * h * x[dn]);
  for (int i = 0; i < nv; ++i) {
    d->qvel[i] += h * x[i] * dl;
    d->qpos[i] += h * h * x[i] * dl;
  }
  d->qpos[dn] = target;

  /* Ledger, body units: energy = h * power. */
  double work, diss_f, diss_d;
  const double vbar_n = 0.5 * (w->v0[dn] + d->qvel[dn]);
  if (w->o.integrator == ULM_INTEGRATOR_RK4) {
    static const double kB[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
    work = h * dl * vbar_n;
    diss_f = 0.0;
    diss_d = 0.0;
    for (int s = 0; s < 4; ++s) {
      work += h * kB[s] * w->st_lam[s] * w->st_vdrive[s];
      diss_f -= h * kB[s] * w->st_penv[s];
      diss_d += h * kB[s] * w->st_pdamp[s];
    }
  } else {
    work = h * (w->st_lam[0] + dl) * vbar_n;
    diss_f = 0.0;
    diss_d = 0.0;
    for (int i = 0; i < nv; ++i) {
      const double vbar = 0.5 * (w->v0[i] + d->qvel[i]);
      diss_f -= h * w->q_env[i] * vbar;
      diss_d += h * m->dof_damping[i] * d->qvel[i] * vbar; /* -b qd(t + h): implicit dampers */
    }
  }
  w->work += work * w->un.energy;
  w->diss_f += diss_f * w->un.energy;
  w->diss_d += diss_d * w->un.energy;
  count_step(w, h_si);
  return UL_OK;
}

/* The shared checks (finite, energy balance, runaway energy) with the step named. */
static ulStatus check_state(const ulmWorld* w, char* err, size_t err_sz) {
  ulSample smp;
  sample(w, &smp);
  const ulStatus st = ul_sample_check(&w->p, &smp, w->u0, w->e_scale, BALANCE_TOL, "mujoco", err,
                                      err_sz);
  if (st != UL_OK && err && err_sz > 0) {
    const size_t len = strlen(err);
    snprintf(err + len, err_sz - len, "; mujoco.dt = %g s is probably too large for this body",
             w->o.dt);
  }
  return st;
}

/* Steps to exactly t_target with equal steps no longer than dt (to 1e-9). */
static ulStatus advance_to(ulmWorld* w, double t_target, char* err, size_t err_sz) {
  const double remaining = t_target - w->t;
  if (remaining < -1e-12 * fmax(1.0, fabs(t_target))) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "mujoco: cannot advance backwards from t = %g to %g s",
                   w->t, t_target);
  }
  if (remaining <= 1e-12 * fmax(1.0, fabs(t_target))) return UL_OK;
  const double nsteps = ceil(remaining / w->o.dt - 1e-9);
  if ((double)w->steps + nsteps > (double)w->p.max_steps) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz,
                   "mujoco: step budget run.max_steps = %ld exceeded at t = %g s (mujoco.dt = %g s)",
                   w->p.max_steps, w->t, w->o.dt);
  }
  const long ns = (long)nsteps;
  const double h = remaining / nsteps, t0 = w->t;
  for (long i = 0; i < ns; ++i) {
    ulStatus st = step(w, h, err, err_sz);
    if (st != UL_OK) return st;
    w->t = (i + 1 == ns) ? t_target : t0 + (double)(i + 1) * h;
    if ((w->steps % CHECK_EVERY) == 0 && (st = check_state(w, err, err_sz)) != UL_OK) return st;
  }
  return check_state(w, err, err_sz);
}

static void do_aux(ulmWorld* w) {
  mj_fwdPosition(w->m, w->aux);
  mj_energyPos(w->m, w->aux);
  mj_energyVel(w->m, w->aux);
}

/* Kinematics and energy of the current state, in the scratch data (the stepping data
 * keeps what MuJoCo computed at the start of the last step). Body units. The world is
 * const to its callers: only the scratch data changes. */
static void aux_forward(const ulmWorld* w) {
  mjData* a = w->aux;
  memcpy(a->qpos, w->d->qpos, sizeof(mjtNum) * (size_t)w->nv);
  memcpy(a->qvel, w->d->qvel, sizeof(mjtNum) * (size_t)w->nv);
  a->time = w->d->time;
  if (!guarded(do_aux, (ulmWorld*)w, NULL, 0)) {
    a->energy[0] = a->energy[1] = NAN; /* caught by the checks of the sample */
  }
}

static double energy_now(const ulmWorld* w) {
  aux_forward(w);
  return (w->aux->energy[0] + w->aux->energy[1]) * w->un.energy;
}

static void sample(const ulmWorld* w, ulSample* out) {
  memset(out, 0, sizeof *out);
  const int n = w->n;
  const mjData* d = w->d;
  aux_forward(w);
  const mjData* a = w->aux;
  out->t = w->t;
  if (w->fl) {
    for (int i = 0; i < n; ++i) out->theta[i] = d->qpos[3 * i];
  } else {
    double th = d->qpos[w->dof_drive];
    out->theta[n - 1] = th;
    for (int k = 1; k < n; ++k) {
      th += d->qpos[2 + k];
      out->theta[n - 1 - k] = th;
    }
  }
  double cx = 0.0, cy = 0.0;
  for (int i = 0; i < n; ++i) {
    cx += a->xpos[3 * w->body[i]];
    cy += a->xpos[3 * w->body[i] + 1];
  }
  out->com[0] = cx / n * w->un.len;
  out->com[1] = cy / n * w->un.len;
  const int b1 = w->body[0]; /* native link 1: P_0 = centre - l/2 tangent */
  out->u[0] = a->xpos[3 * b1] * w->un.len - 0.5 * w->l * a->xmat[9 * b1 + 0];
  out->u[1] = a->xpos[3 * b1 + 1] * w->un.len - 0.5 * w->l * a->xmat[9 * b1 + 3];
  out->work = w->work;
  out->diss_friction = w->diss_f;
  out->diss_damping = w->diss_d;
  out->energy = (a->energy[0] + a->energy[1]) * w->un.energy;
}

static void info_of(const ulmWorld* w, ulmInfo* out) {
  memset(out, 0, sizeof *out);
  out->dt = w->o.dt;
  out->tracking_error = w->track_err;
  out->integrator = ulm_integrator_name(w->o.integrator);
  out->friction = ulm_friction_name(w->o.friction);
  snprintf(out->version, sizeof out->version, "%s", mj_versionString());
  out->steps = w->steps;
}

/* ---- the engine as a ulStepper ----------------------------------------------------------- */

static ulStatus stepper_advance(void* self, double t_target, char* err, size_t err_sz) {
  return advance_to((ulmWorld*)self, t_target, err, err_sz);
}

static void stepper_sample(const void* self, ulSample* out) { sample((const ulmWorld*)self, out); }

static void stepper_stats(const void* self, ulRunStats* out) {
  const ulmWorld* w = (const ulmWorld*)self;
  memset(out, 0, sizeof *out);
  out->steps = w->steps;
  out->fevals = w->fevals;
  out->h_min = w->h_min;
  out->h_max = w->h_max;
}

/* ---- C API ---------------------------------------------------------------------------------- */

int ulm_available(char* why, size_t why_sz) {
  if (why && why_sz > 0) snprintf(why, why_sz, "MuJoCo %s, double precision", mj_versionString());
  return 1;
}

double ulm_dt_default(const ulParams* p, ulmIntegrator integ) {
  ulmOptions o = ulm_options_default();
  o.integrator = integ;
  ulmWorld* w = NULL;
  if (!p || world_make(p, &o, 1, &w, NULL, 0) != UL_OK) return ULM_DT_DEFAULT;
  const double dt = w->o.dt;
  world_free(w);
  return dt;
}

ulmWorld* ulm_world_make(const ulParams* p, const ulmOptions* o, char* err, size_t err_sz) {
  ulmWorld* w = NULL;
  world_make(p, o, 1, &w, err, err_sz);
  return w;
}

ulmWorld* ulm_testing_world_make(const ulParams* p, const ulmOptions* o, int validate, char* err,
                                 size_t err_sz) {
  ulmWorld* w = NULL;
  world_make(p, o, validate, &w, err, err_sz);
  return w;
}

void ulm_world_free(ulmWorld* w) { world_free(w); }

ulStatus ulm_world_advance(ulmWorld* w, double t_target, char* err, size_t err_sz) {
  if (!w) return ul_fail(UL_ERR_ARG, err, err_sz, "world is NULL");
  return advance_to(w, t_target, err, err_sz);
}

double ulm_world_time(const ulmWorld* w) { return w ? w->t : 0.0; }

void ulm_get_sample(const ulmWorld* w, ulSample* out) { sample(w, out); }

void ulm_world_info(const ulmWorld* w, ulmInfo* out) { info_of(w, out); }

ulStatus ulm_run(const ulParams* p, const ulmOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulmInfo* info, char* err, size_t err_sz) {
  if (!p || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "params or result is NULL");
  const double wall0 = wall_now();
  memset(out, 0, sizeof *out);
  if (info) memset(info, 0, sizeof *info);
  ulmWorld* w = NULL;
  ulStatus st = world_make(p, o, 1, &w, err, err_sz);
  if (st != UL_OK) return st;
  const ulStepper stepper = {w, "mujoco", BALANCE_TOL, stepper_advance, stepper_sample,
                             stepper_stats};
  st = ul_run_stepper(p, &stepper, traj, progress, user, out, err, err_sz);
  if (info) {
    info_of(w, info);
    info->wall_time = wall_now() - wall0;
  }
  world_free(w);
  return st;
}

/* ---- test hooks -------------------------------------------------------------------------- */

void ulm_testing_link_frames(const ulmWorld* w, double (*centre)[2], double (*tangent)[2]) {
  aux_forward(w);
  for (int i = 0; i < w->n; ++i) {
    const int b = w->body[i];
    if (centre) {
      centre[i][0] = w->aux->xpos[3 * b] * w->un.len;
      centre[i][1] = w->aux->xpos[3 * b + 1] * w->un.len;
    }
    if (tangent) {
      tangent[i][0] = w->aux->xmat[9 * b + 0];
      tangent[i][1] = w->aux->xmat[9 * b + 3];
    }
  }
}

void ulm_testing_link_velocity(const ulmWorld* w, int i, double v[3]) {
  aux_forward(w);
  mjData* a = w->aux;
  mj_comVel(w->m, a);
  mjtNum vel[6];
  mj_objectVelocity(w->m, a, mjOBJ_XBODY, w->body[i], vel, 0);
  v[0] = vel[3] * w->un.vel;
  v[1] = vel[4] * w->un.vel;
  v[2] = vel[2] / w->un.time;
}

ulStatus ulm_testing_mjcf(const ulParams* p, const ulmOptions* o, char* out, size_t out_sz) {
  ulmOptions oo = o ? *o : ulm_options_default();
  if (oo.dt == 0.0) oo.dt = 2.0 * UL_PI / p->omega * ULM_RK4_PERIOD_FRACTION;
  Text t = {NULL, 0, 0};
  const int ok = (oo.friction == ULM_FRICTION_FRICTIONLOSS) ? write_mjcf_fl(p, oo.dt * p->omega, &t)
                                                           : write_mjcf(p, &oo, oo.dt * p->omega, &t);
  if (!ok) {
    free(t.s);
    return UL_ERR_NOMEM;
  }
  snprintf(out, out_sz, "%s", t.s);
  free(t.s);
  return UL_OK;
}
