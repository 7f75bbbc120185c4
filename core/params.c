/* Parameters: the default (the paper's base case) and validation of every field. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"

ulStatus ul_fail(ulStatus s, char* err, size_t err_sz, const char* fmt, ...) {
  if (err && err_sz > 0) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, err_sz, fmt, ap);
    va_end(ap);
  }
  return s;
}

ulParams ul_params_default(void) {
  ulParams p;
  memset(&p, 0, sizeof p);
  /* Body of figures 4/6/8: three links, L = 0.5 m, M = 0.35 kg, k = 1 N m/rad, b = 0.1 N m s/rad. */
  p.nlink = 3;
  p.length = 0.5;
  p.mass = 0.35;
  for (int j = 0; j < UL_MAX_JOINTS; ++j) {
    p.stiffness[j] = 1.0;
    p.damping[j] = 0.1;
  }
  /* Environment: mu_n = C_n = 3, mu_t = C_t = 0.07 (ratio 42.8), dry. */
  p.env = UL_ENV_DRY;
  p.mu_t = 0.07;
  p.mu_n = 3.0;
  p.c_t = 0.07;
  p.c_n = 3.0;
  p.gravity = UL_G_STANDARD;
  p.friction_law = UL_FRICTION_COULOMB; /* eq 2.8 as written (README, "Dry friction") */
  p.inertia = 1;
  p.friction_eps = 1e-4; /* m/s; moves the metrics by < 0.03% (README, "Convergence studies") */
  /* Gait: a = pi/6, omega = 2 pi rad/s, heading 0. */
  p.amplitude = UL_PI / 6.0;
  p.omega = 2.0 * UL_PI;
  p.phase = 0.0;
  /* Run: window protocol from rest (README.md, "Measuring window"). */
  p.protocol = UL_PROTOCOL_WINDOW;
  p.t_start = 0.0;
  p.t_end = 20.0; /* s: [0, 20] s from rest reproduces section 3.1 (README, "Measuring window") */
  p.periodic_tol = 1e-4;
  p.periodic_cycles = 4;
  p.max_cycles = 400;
  p.integrator = UL_INTEGRATOR_AUTO;
  p.rtol = 1e-8; /* the accuracy contract (README, "Accuracy") */
  p.atol = 1e-10;
  p.sample_dt = 0.0;
  p.max_steps = 50000000L;
  p.cookie = UL_PARAMS_COOKIE;
  return p;
}

#define CHECK(cond, ...)                                   \
  do {                                                     \
    if (!(cond)) return ul_fail(UL_ERR_RANGE, err, err_sz, __VA_ARGS__); \
  } while (0)

ulStatus ul_params_validate(const ulParams* p, char* err, size_t err_sz) {
  if (!p) return ul_fail(UL_ERR_ARG, err, err_sz, "params is NULL");
  CHECK(p->cookie == UL_PARAMS_COOKIE, "params were not made by ul_params_default()");
  CHECK(p->nlink >= 2 && p->nlink <= UL_MAX_LINKS, "body.links must be in [2, %d] (got %d)",
        UL_MAX_LINKS, p->nlink);
  CHECK(isfinite(p->length) && p->length > 0, "body.length must be > 0 m (got %g)", p->length);
  CHECK(isfinite(p->mass) && p->mass > 0, "body.mass must be > 0 kg (got %g)", p->mass);
  for (int j = 0; j < p->nlink - 1; ++j) {
    CHECK(isfinite(p->stiffness[j]) && p->stiffness[j] >= 0,
          "body.stiffness of joint %d must be >= 0 N m/rad (got %g)", j + 1, p->stiffness[j]);
    CHECK(isfinite(p->damping[j]) && p->damping[j] >= 0,
          "body.damping of joint %d must be >= 0 N m s/rad (got %g)", j + 1, p->damping[j]);
  }
  CHECK(p->env >= 0 && p->env < UL_ENV_COUNT, "environment.kind is not dry, viscous or hybrid");
  CHECK(isfinite(p->mu_t) && p->mu_t >= 0, "environment.mu_t must be >= 0 (got %g)", p->mu_t);
  CHECK(isfinite(p->mu_n) && p->mu_n >= 0, "environment.mu_n must be >= 0 (got %g)", p->mu_n);
  CHECK(isfinite(p->c_t) && p->c_t >= 0, "environment.c_t must be >= 0 N s/m^2 (got %g)", p->c_t);
  CHECK(isfinite(p->c_n) && p->c_n >= 0, "environment.c_n must be >= 0 N s/m^2 (got %g)", p->c_n);
  CHECK(isfinite(p->gravity) && p->gravity > 0, "environment.gravity must be > 0 m/s^2 (got %g)",
        p->gravity);
  CHECK(p->friction_law >= 0 && p->friction_law < UL_FRICTION_LAW_COUNT,
        "environment.friction_law is not coulomb or tanh");
  CHECK(p->inertia == 0 || p->inertia == 1, "body.inertia must be on or off (got %d)", p->inertia);
  CHECK(p->inertia == 1 || p->env == UL_ENV_VISCOUS,
        "body.inertia = off needs environment.kind = viscous (dry friction needs inertia)");
  CHECK(p->inertia == 1 || (p->c_t > 0 && p->c_n > 0),
        "body.inertia = off needs environment.c_t > 0 and c_n > 0 (got %g, %g)", p->c_t, p->c_n);
  CHECK(isfinite(p->friction_eps) && p->friction_eps > 0,
        "environment.friction_eps must be > 0 m/s (got %g)", p->friction_eps);
  /* The scene format asks for a in (0, pi/2]; the core also takes -a (the mirror image
     of the gait), which the symmetry tests use. */
  CHECK(isfinite(p->amplitude) && p->amplitude != 0 && fabs(p->amplitude) <= UL_PI / 2 + 1e-15,
        "gait.amplitude must be in (0, pi/2] rad (got %g)", p->amplitude);
  CHECK(isfinite(p->omega) && p->omega > 0, "gait.omega must be > 0 rad/s (got %g)", p->omega);
  CHECK(isfinite(p->phase), "gait.phase must be finite (got %g)", p->phase);
  for (int i = 0; i < p->nlink - 1; ++i) {
    CHECK(isfinite(p->init_theta[i]) && fabs(p->init_theta[i]) <= UL_PI,
          "initial.theta of link %d must be in [-pi, pi] rad (got %g)", i + 1, p->init_theta[i]);
  }
  CHECK(p->protocol >= 0 && p->protocol < UL_PROTOCOL_COUNT, "run.protocol is not window or periodic");
  CHECK(isfinite(p->t_start) && p->t_start >= 0, "run.start must be >= 0 s (got %g)", p->t_start);
  CHECK(isfinite(p->t_end) && p->t_end > p->t_start, "run.end must be > run.start = %g s (got %g)",
        p->t_start, p->t_end);
  CHECK(isfinite(p->periodic_tol) && p->periodic_tol > 0 && p->periodic_tol < 1,
        "run.periodic_tol must be in (0, 1) (got %g)", p->periodic_tol);
  CHECK(p->periodic_cycles >= 1, "run.periodic_cycles must be >= 1 (got %d)", p->periodic_cycles);
  CHECK(p->max_cycles > p->periodic_cycles + 2,
        "run.max_cycles must be > run.periodic_cycles + 2 = %d (got %d)", p->periodic_cycles + 2,
        p->max_cycles);
  CHECK(p->integrator >= 0 && p->integrator < UL_INTEGRATOR_COUNT,
        "run.integrator is not auto, ros34pw2, rodas4, dopri5 or dop853");
  CHECK(isfinite(p->rtol) && p->rtol >= 1e-14 && p->rtol <= 1e-2,
        "run.rtol must be in [1e-14, 1e-2] (got %g)", p->rtol);
  CHECK(isfinite(p->atol) && p->atol > 0 && p->atol <= 1e-2, "run.atol must be in (0, 1e-2] (got %g)",
        p->atol);
  CHECK(isfinite(p->sample_dt) && p->sample_dt >= 0, "run.sample_dt must be >= 0 s (got %g)",
        p->sample_dt);
  CHECK(p->max_steps > 0, "run.max_steps must be > 0 (got %ld)", p->max_steps);
  return UL_OK;
}
