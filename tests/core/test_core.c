/* Tests of the native reduced model (core/): the equations of motion against an
 * independent finite-difference Lagrangian, the energy balance, symmetries,
 * isotropy, towing at COT_min, tolerance convergence, the friction regulariser,
 * protocols, blow-up detection and determinism.
 *
 * Tolerances are stated at each check with the reason. Runs use short windows
 * (a few cycles) to keep the suite fast; the README's numbers use the defaults. */
#include <math.h>
#include <string.h>

#include "internal.h" /* the integrator, for the blow-up test (private on purpose) */
#include "ul/core.h"
#include "ul_test.h"

static ulParams base(ulEnvKind env, double t_end) {
  ulParams p = ul_params_default();
  p.env = env;
  p.t_end = t_end;
  return p;
}

static ulResult run_ok(const ulParams* p) {
  ulResult r;
  char err[256] = "";
  ulStatus st = ul_run(p, NULL, NULL, NULL, &r, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  return r;
}

/* ---- independent Lagrangian (finite differences of positions only) ---------- */

/* Full coordinates Q = (u1, u2, th_1..th_N): link centre i. */
static void centre(const ulParams* p, const double* Q, int i, double c[2]) {
  const double l = p->length / p->nlink;
  double x = Q[0], y = Q[1];
  for (int k = 0; k < i; ++k) {
    x += l * cos(Q[2 + k]);
    y += l * sin(Q[2 + k]);
  }
  c[0] = x + 0.5 * l * cos(Q[2 + i]);
  c[1] = y + 0.5 * l * sin(Q[2 + i]);
}

/* Centre velocity from plain chain kinematics (independent of the mass-matrix
 * formulation in core/physics.c). */
static void centre_vel(const ulParams* p, const double* Q, const double* Qd, int i, double v[2]) {
  const double l = p->length / p->nlink;
  double x = Qd[0], y = Qd[1];
  for (int k = 0; k < i; ++k) {
    x -= l * Qd[2 + k] * sin(Q[2 + k]);
    y += l * Qd[2 + k] * cos(Q[2 + k]);
  }
  v[0] = x - 0.5 * l * Qd[2 + i] * sin(Q[2 + i]);
  v[1] = y + 0.5 * l * Qd[2 + i] * cos(Q[2 + i]);
}

static double lagrangian(const ulParams* p, const double* Q, const double* Qd) {
  const int n = p->nlink;
  const double l = p->length / n, m = p->mass / n, jc = m * l * l / 12.0;
  double t = 0.0, v = 0.0;
  for (int i = 0; i < n; ++i) {
    double vc[2];
    centre_vel(p, Q, Qd, i, vc);
    t += 0.5 * m * (vc[0] * vc[0] + vc[1] * vc[1]) + 0.5 * jc * Qd[2 + i] * Qd[2 + i];
  }
  for (int j = 0; j < n - 1; ++j) v += 0.5 * p->stiffness[j] * pow(Q[3 + j] - Q[2 + j], 2);
  return t - v;
}

static double dL_dqd(const ulParams* p, const double* Q, const double* Qd, int h) {
  double a[UL_MAX_LINKS + 2], b[UL_MAX_LINKS + 2];
  const int nQ = p->nlink + 2;
  const double d = 1.0; /* T is quadratic in Qd: a central difference is exact for any step */
  memcpy(a, Qd, sizeof(double) * nQ);
  memcpy(b, Qd, sizeof(double) * nQ);
  a[h] += d;
  b[h] -= d;
  return (lagrangian(p, Q, a) - lagrangian(p, Q, b)) / (2 * d);
}

static double dL_dq(const ulParams* p, const double* Q, const double* Qd, int h) {
  double a[UL_MAX_LINKS + 2], b[UL_MAX_LINKS + 2];
  const int nQ = p->nlink + 2;
  const double d = 1e-5;
  memcpy(a, Q, sizeof(double) * nQ);
  memcpy(b, Q, sizeof(double) * nQ);
  a[h] += d;
  b[h] -= d;
  return (lagrangian(p, a, Qd) - lagrangian(p, b, Qd)) / (2 * d);
}

/* Generalised non-conservative force on coordinate h: environment forces at the
 * centres through numerical Jacobians dc_i/dQ_h, link moments on the angle rows,
 * and -dR/dQd_h from eq 2.6. */
static double gen_force(const ulParams* p, const double* Q, const double* Qd, int h) {
  const int n = p->nlink, nQ = n + 2;
  const double l = p->length / n, m = p->mass / n;
  double g = 0.0;
  for (int i = 0; i < n; ++i) {
    double vc[2], ft, fn, tau;
    centre_vel(p, Q, Qd, i, vc);
    const double c = cos(Q[2 + i]), s = sin(Q[2 + i]);
    ul_link_force(p, m, l, vc[0] * c + vc[1] * s, -vc[0] * s + vc[1] * c, Qd[2 + i], &ft, &fn, &tau);
    const double fx = ft * c - fn * s, fy = ft * s + fn * c;
    double a[UL_MAX_LINKS + 2], b[UL_MAX_LINKS + 2], ca[2], cb[2];
    memcpy(a, Q, sizeof(double) * nQ);
    memcpy(b, Q, sizeof(double) * nQ);
    a[h] += 1e-6;
    b[h] -= 1e-6;
    centre(p, a, i, ca);
    centre(p, b, i, cb);
    g += fx * (ca[0] - cb[0]) / 2e-6 + fy * (ca[1] - cb[1]) / 2e-6;
    if (h == 2 + i) g += tau;
  }
  for (int j = 0; j < n - 1; ++j) {
    const double rel = Qd[3 + j] - Qd[2 + j];
    if (h == 3 + j) g -= p->damping[j] * rel;
    if (h == 2 + j) g += p->damping[j] * rel;
  }
  return g;
}

static void check_lagrangian(ulParams p, double t) {
  const int n = p.nlink, nq = n + 1, nQ = n + 2;
  double q[UL_MAX_Q], qd[UL_MAX_Q];
  /* A bent, moving pose. */
  q[0] = 0.03;
  q[1] = -0.02;
  qd[0] = 0.21;
  qd[1] = -0.13;
  for (int i = 0; i < n - 1; ++i) {
    q[2 + i] = 0.3 * sin(1.7 * i + 0.4);
    qd[2 + i] = 1.1 * cos(2.3 * i + 0.1);
  }
  ulDynamics d;
  UL_CHECK(ul_dynamics_eval(&p, t, q, qd, &d) == UL_OK);
  double Q[UL_MAX_LINKS + 2], Qd[UL_MAX_LINKS + 2], Qdd[UL_MAX_LINKS + 2];
  for (int i = 0; i < nq; ++i) {
    Q[i] = q[i];
    Qd[i] = qd[i];
    Qdd[i] = d.qdd[i];
  }
  ul_drive(&p, t, &Q[nQ - 1], &Qd[nQ - 1], &Qdd[nQ - 1]);
  /* d/dt dL/dQd along the motion, by a central difference in time. */
  const double dt = 1e-6; /* the joint modes are fast (k/J ~ 4e3 s^-2): keep dt^2 Q''' small */
  double Qa[UL_MAX_LINKS + 2], Qda[UL_MAX_LINKS + 2], Qb[UL_MAX_LINKS + 2], Qdb[UL_MAX_LINKS + 2];
  for (int k = 0; k < nQ; ++k) {
    Qa[k] = Q[k] + dt * Qd[k] + 0.5 * dt * dt * Qdd[k];
    Qda[k] = Qd[k] + dt * Qdd[k];
    Qb[k] = Q[k] - dt * Qd[k] + 0.5 * dt * dt * Qdd[k];
    Qdb[k] = Qd[k] - dt * Qdd[k];
  }
  for (int h = 0; h < nQ; ++h) {
    const double ddt = (dL_dqd(&p, Qa, Qda, h) - dL_dqd(&p, Qb, Qdb, h)) / (2 * dt);
    const double el = ddt - dL_dq(&p, Q, Qd, h);
    const double rhs = gen_force(&p, Q, Qd, h) + (h == nQ - 1 ? d.lambda : 0.0);
    /* Central differences: truncation and round-off both ~1e-9 of the terms. */
    if (fabs(el-rhs) > 1e-6 + 1e-5*fabs(rhs)) fprintf(stderr, "    row %d: EL %.10g rhs %.10g\n", h, el, rhs);
    UL_CHECK_NEAR(el, rhs, 1e-6, 1e-5);
  }
}

static void test_lagrangian_fd(void) {
  ulParams p = ul_params_default();
  p.env = UL_ENV_VISCOUS;
  check_lagrangian(p, 0.13);
  p.env = UL_ENV_HYBRID;
  p.friction_eps = 0.5; /* smooth enough that the finite differences resolve the law */
  p.nlink = 5;
  for (int j = 0; j < 4; ++j) {
    p.stiffness[j] = 0.5 + j;
    p.damping[j] = 0.05 * (j + 1);
  }
  check_lagrangian(p, 0.71);
  p.nlink = 2;
  check_lagrangian(p, 0.4);
}

/* ---- energy balance (eq 2.14) at default tolerances ------------------------ */
static void test_energy_balance(void) {
  for (int e = 0; e < UL_ENV_COUNT; ++e) {
    ulParams p = base((ulEnvKind)e, 3.0);
    ulResult r = run_ok(&p);
    /* The residual tracks run.rtol (1e-7): measured on this 3 s window 4.5e-8 (dry),
       8.9e-10 (viscous), 5.5e-8 (hybrid); `undulab run --set environment.kind=K
       --set run.end=3 --json`. A broken ledger or equation gives 1e-3 and worse. */
    if (!(r.metrics.residual < 3e-7)) fprintf(stderr, "    %s residual %.3g\n", ul_env_name((ulEnvKind)e), r.metrics.residual);
    UL_CHECK(r.metrics.residual < 3e-7);
    UL_CHECK(r.metrics.work > 0);
    UL_CHECK(r.metrics.diss_friction > 0 && r.metrics.diss_damping > 0);
  }
}

/* ---- mirror symmetry and rotation invariance ------------------------------- */
static void test_mirror_symmetry(void) {
  for (int e = 0; e < 2; ++e) {
    ulParams p = base((ulEnvKind)e, 3.0), q = p;
    q.amplitude = -p.amplitude;
    ulTrajectory a, b;
    ulResult ra, rb;
    char err[256];
    UL_CHECK(ul_run(&p, &a, NULL, NULL, &ra, err, sizeof err) == UL_OK);
    UL_CHECK(ul_run(&q, &b, NULL, NULL, &rb, err, sizeof err) == UL_OK);
    /* Integration error only (different rounding of mirrored arithmetic): rtol 1e-7. */
    UL_CHECK_NEAR(ra.metrics.speed, rb.metrics.speed, 1e-9, 1e-5);
    UL_CHECK_NEAR(ra.metrics.cot, rb.metrics.cot, 0, 1e-5);
    UL_CHECK_NEAR(ra.metrics.lateral, -rb.metrics.lateral, 1e-8, 1e-4);
    UL_CHECK(a.count == b.count);
    double worst = 0.0;
    for (size_t i = 0; i < a.count && i < b.count; ++i) {
      worst = fmax(worst, fabs(a.samples[i].com[0] - b.samples[i].com[0]));
      worst = fmax(worst, fabs(a.samples[i].com[1] + b.samples[i].com[1]));
    }
    /* Integration error of two runs at rtol 1e-7 (measured 8.0e-7 L dry, 1.0e-9 L viscous). */
    if (!(worst < 1e-5 * p.length)) fprintf(stderr, "    mirror path deviation %.3g m\n", worst);
    UL_CHECK(worst < 1e-5 * p.length);
    ul_trajectory_destroy(&a);
    ul_trajectory_destroy(&b);
  }
}

static void test_rotation_invariance(void) {
  for (int e = 0; e < 2; ++e) {
    ulParams p = base((ulEnvKind)e, 3.0), q = p;
    q.phase = 0.7;
    ulResult ra = run_ok(&p), rb = run_ok(&q);
    UL_CHECK_NEAR(ra.metrics.speed, rb.metrics.speed, 1e-9, 1e-5);
    UL_CHECK_NEAR(ra.metrics.cot, rb.metrics.cot, 0, 1e-5);
    UL_CHECK_NEAR(ra.metrics.power, rb.metrics.power, 0, 1e-6);
  }
}

/* ---- isotropy: no thrust without anisotropy (eq 2.3) ----------------------- */
static void test_isotropic_no_progress(void) {
  ulParams p = base(UL_ENV_VISCOUS, 6.0);
  ulResult aniso = run_ok(&p);
  p.c_t = p.c_n;
  ulResult iso = run_ok(&p);
  /* Isotropic drag is opposite to velocity: measured |speed| ~ 1e-7 of the anisotropic one. */
  UL_CHECK(fabs(iso.metrics.speed) < 1e-5 * fabs(aniso.metrics.speed));

  /* Dry: eq 2.8 applies sgn to each component, so even mu_t = mu_n is not an isotropic
     law (the force is not opposite to the velocity when sliding obliquely). The
     residual drift is small but not zero: measured -3.4 mm/s against 787 mm/s
     anisotropic (README, "What the model does with mu_t = mu_n"). */
  ulParams d = base(UL_ENV_DRY, 6.0);
  ulResult daniso = run_ok(&d);
  d.mu_t = d.mu_n;
  ulResult diso = run_ok(&d);
  UL_CHECK(fabs(diso.metrics.speed) < 0.01 * fabs(daniso.metrics.speed));
}

/* ---- towing a straight body along its axis gives COT_min (eqs 2.17-2.20) --- */
static void test_tow_cot_min(void) {
  for (int e = 0; e < UL_ENV_COUNT; ++e) {
    ulParams p = ul_params_default();
    p.env = (ulEnvKind)e;
    p.phase = 0.3;
    const int n = p.nlink;
    const double l = p.length / n, m = p.mass / n, v = 0.05, dt = 2.0;
    double power = 0.0;
    for (int i = 0; i < n; ++i) {
      double ft, fn, tau;
      ul_link_force(&p, m, l, v, 0.0, 0.0, &ft, &fn, &tau);
      UL_CHECK(fn == 0.0 && tau == 0.0);
      power -= ft * v;
    }
    ulSample a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    b.t = dt;
    b.com[0] = v * dt * cos(p.phase);
    b.com[1] = v * dt * sin(p.phase);
    b.diss_friction = power * dt;
    b.work = power * dt;
    ulMetrics mt;
    UL_CHECK(ul_metrics_compute(&p, &a, &b, &mt, NULL, 0) == UL_OK);
    const double expect = (e == UL_ENV_DRY)       ? p.gravity * p.mu_t
                          : (e == UL_ENV_VISCOUS) ? p.c_t * v * p.length / p.mass
                                                  : p.gravity * p.mu_t + p.c_t * v * p.length / p.mass;
    /* v / friction_eps = 500: tanh is 1 to the last bit. */
    UL_CHECK_NEAR(mt.cot, expect, 0, 1e-12);
    UL_CHECK_NEAR(mt.cot_min, expect, 0, 1e-12);
    UL_CHECK_NEAR(mt.efficiency, 1.0, 0, 1e-12);
    UL_CHECK_NEAR(mt.speed, v, 0, 1e-12);
  }
}

/* ---- convergence in the tolerances and agreement of the two integrators ----- */
static void test_tolerance_convergence(void) {
  for (int e = 0; e < 2; ++e) {
    ulParams p = base((ulEnvKind)e, 3.0);
    ulResult r0 = run_ok(&p);
    p.rtol = 1e-8;
    p.atol = 1e-11;
    ulResult r1 = run_ok(&p);
    /* Issue 2: speed and COT move < 0.1% as the tolerances tighten (measured < 1e-6). */
    UL_CHECK_NEAR(r0.metrics.speed, r1.metrics.speed, 0, 1e-3);
    UL_CHECK_NEAR(r0.metrics.cot, r1.metrics.cot, 0, 1e-3);
    UL_CHECK_NEAR(r0.metrics.power, r1.metrics.power, 0, 1e-3);
  }
  /* Explicit Dormand-Prince against Rosenbrock on the viscous case. */
  ulParams p = base(UL_ENV_VISCOUS, 3.0);
  ulResult ra = run_ok(&p);
  p.integrator = UL_INTEGRATOR_DOPRI5;
  ulResult rb = run_ok(&p);
  UL_CHECK_NEAR(ra.metrics.speed, rb.metrics.speed, 0, 1e-5);
  UL_CHECK_NEAR(ra.metrics.cot, rb.metrics.cot, 0, 1e-5);
  /* and DOP853 against both */
  p.integrator = UL_INTEGRATOR_DOP853;
  ulResult rc = run_ok(&p);
  UL_CHECK(rc.stats.method == UL_INTEGRATOR_DOP853);
  UL_CHECK_NEAR(rc.metrics.speed, rb.metrics.speed, 0, 1e-6);
  UL_CHECK_NEAR(rc.metrics.cot, rb.metrics.cot, 0, 1e-6);
  UL_CHECK_NEAR(rc.metrics.power, rb.metrics.power, 0, 1e-6);
}

/* ---- the friction regulariser's width ---------------------------------------- */
static void test_friction_eps_convergence(void) {
  ulParams p = base(UL_ENV_DRY, 3.0);
  ulResult r0 = run_ok(&p);
  p.friction_eps /= 4.0;
  ulResult r1 = run_ok(&p);
  /* Issue 2: the default width moves speed, COT and power by well under 1%. */
  UL_CHECK_NEAR(r0.metrics.speed, r1.metrics.speed, 0, 1e-3);
  UL_CHECK_NEAR(r0.metrics.cot, r1.metrics.cot, 0, 1e-3);
  UL_CHECK_NEAR(r0.metrics.power, r1.metrics.power, 0, 1e-3);
}

/* ---- protocols ---------------------------------------------------------------- */
static void test_periodic_protocol(void) {
  ulParams p = base(UL_ENV_VISCOUS, 3.0);
  p.protocol = UL_PROTOCOL_PERIODIC;
  p.periodic_tol = 1e-5;
  p.periodic_cycles = 2;
  ulResult r = run_ok(&p);
  UL_CHECK(r.settled == 1);
  UL_CHECK(r.cycles_run > 3);
  UL_CHECK_NEAR(r.metrics.cycles, 2.0, 1e-12, 0);
  const double period = 2 * UL_PI / p.omega;
  UL_CHECK_NEAR(fmod(r.metrics.t0 + 1e-9, period), 1e-9, 1e-8, 0);
  /* In the periodic steady state the body returns to its own shape: dU ~ 0 over cycles. */
  UL_CHECK(fabs(r.metrics.delta_u) < 1e-3 * r.metrics.dissipated);
  /* The window protocol over the same late cycles gives the same numbers. */
  ulParams w = base(UL_ENV_VISCOUS, r.metrics.t1);
  w.t_start = r.metrics.t0;
  ulResult rw = run_ok(&w);
  UL_CHECK_NEAR(rw.metrics.speed, r.metrics.speed, 0, 1e-6);
}

static void test_trajectory_samples(void) {
  ulParams p = base(UL_ENV_VISCOUS, 2.0);
  p.sample_dt = 0.05;
  ulTrajectory tr;
  ulResult r;
  UL_CHECK(ul_run(&p, &tr, NULL, NULL, &r, NULL, 0) == UL_OK);
  UL_CHECK(tr.count == 41);
  UL_CHECK(tr.samples[0].t == 0.0 && fabs(tr.samples[40].t - 2.0) < 1e-12);
  /* The last sample is the window's end sample. */
  UL_CHECK(memcmp(&tr.samples[tr.count - 1], &r.end, sizeof r.end) == 0);
  /* At t = 0 the body is straight along the heading with its COM at the origin. */
  UL_CHECK_NEAR(tr.samples[0].com[0], 0.0, 1e-15, 0);
  UL_CHECK_NEAR(tr.samples[0].theta[0], 0.0, 1e-15, 0);
  ul_trajectory_destroy(&tr);
}

/* ---- failures ---------------------------------------------------------------- */
static void test_numeric_failure(void) {
  ulParams p = base(UL_ENV_DRY, 3.0);
  p.max_steps = 50;
  ulResult r;
  char err[256] = "";
  UL_CHECK(ul_run(&p, NULL, NULL, NULL, &r, err, sizeof err) == UL_ERR_NUMERIC);
  UL_CHECK(strstr(err, "max_steps") != NULL);
  p = ul_params_default();
  p.length = -1;
  UL_CHECK(ul_run(&p, NULL, NULL, NULL, &r, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "body.length") != NULL);
  p = ul_params_default();
  p.mass = NAN;
  UL_CHECK(ul_params_validate(&p, err, sizeof err) == UL_ERR_RANGE);
  ulParams raw;
  memset(&raw, 0, sizeof raw);
  UL_CHECK(ul_params_validate(&raw, err, sizeof err) == UL_ERR_RANGE); /* no cookie */
}

/* A right-hand side that blows up in finite time (y' = y^2, y(0) = 1: y = 1/(1 - t)),
 * and one that turns non-finite: the integrator must fail with UL_ERR_NUMERIC and a
 * message, never return a number. */
static ulStatus rhs_blowup(void* ctx, double t, const double* y, double* ydot) {
  (void)t;
  (void)ctx;
  ydot[0] = y[0] * y[0];
  return UL_OK;
}

/* W = df/dy = 2 y at the start of the step (exact for this problem). */
typedef struct BlowupW {
  double shift, j;
} BlowupW;

static ulStatus w_prepare_blowup(void* ctx, double t, const double* y, const double* f0, double hg) {
  (void)t;
  (void)f0;
  BlowupW* b = (BlowupW*)ctx;
  b->shift = 1.0 / hg;
  b->j = 2.0 * y[0];
  return UL_OK;
}

static ulStatus w_solve_blowup(void* ctx, double* x) {
  const BlowupW* b = (const BlowupW*)ctx;
  x[0] /= b->shift - b->j;
  return UL_OK;
}

static ulStatus check_finite(void* ctx, double t0, double h, const double* y, char* err,
                             size_t err_sz) {
  (void)ctx;
  if (!isfinite(y[0]) || fabs(y[0]) > 1e12) {
    return ul_fail(UL_ERR_NUMERIC, err, err_sz, "non-finite state at t = %g", t0 + h);
  }
  return UL_OK;
}

static void test_integrator_blowup(void) {
  for (int m = 0; m < UL_INTEGRATOR_COUNT; ++m) {
    BlowupW bw = {0.0, 0.0};
    ulOde ode;
    memset(&ode, 0, sizeof ode);
    ode.n = 1;
    ode.ctx = &bw;
    ode.f = rhs_blowup;
    ode.w_prepare = w_prepare_blowup;
    ode.w_solve = w_solve_blowup;
    ode.accepted = check_finite;
    ulIntegratorState w;
    ul_integrator_init(&w);
    w.method = (ulIntegrator)m;
    w.rtol = 1e-8;
    w.atol[0] = 1e-10;
    w.fd_scale[0] = 1.0;
    w.fd_time_scale = 1.0;
    w.h = 1e-3;
    w.h_max = 0.1;
    w.h_min = 1e-14;
    w.max_steps = 1000000;
    double t = 0.0, y[1] = {1.0};
    char err[256] = "";
    const ulStatus st = ul_integrate(&w, &ode, &t, y, 2.0, err, sizeof err);
    UL_CHECK(st == UL_ERR_NUMERIC);
    /* stops at the singularity t = 1 (a linearly implicit method may step just past the
       pole before the state leaves the finite range) */
    if (!(t > 0.99 && t <= 1.0 + 1e-6)) fprintf(stderr, "    method %d stopped at t = %.9g: %s\n", m, t, err);
    UL_CHECK(t > 0.99 && t <= 1.0 + 1e-6 && err[0] != 0);
    /* Before the singularity the solution is right. */
    ul_integrator_destroy(&w);
    ul_integrator_init(&w);
    w.method = (ulIntegrator)m;
    w.rtol = 1e-8;
    w.atol[0] = 1e-10;
    w.fd_scale[0] = 1.0;
    w.fd_time_scale = 1.0;
    w.h = 1e-3;
    w.h_max = 0.1;
    w.h_min = 1e-14;
    w.max_steps = 1000000;
    t = 0.0;
    y[0] = 1.0;
    UL_CHECK(ul_integrate(&w, &ode, &t, y, 0.5, err, sizeof err) == UL_OK);
    UL_CHECK_NEAR(y[0], 2.0, 0, 1e-6);
    ul_integrator_destroy(&w);
  }
}

/* ---- every method on an oscillator with a known solution ------------------------
 * y'' = -y (y = cos t) over [0, 20]: the global error stays within a small multiple of the
 * tolerance for every method, and it falls as the tolerance does; DOP853 needs fewer
 * evaluations than DOPRI5 at a tight tolerance (its reason to be auto's explicit method in
 * a viscous medium). */
static ulStatus rhs_osc(void* ctx, double t, const double* y, double* f) {
  (void)ctx;
  (void)t;
  f[0] = y[1];
  f[1] = -y[0];
  return UL_OK;
}

static ulStatus w_prepare_osc(void* ctx, double t, const double* y, const double* f0, double hg) {
  (void)t;
  (void)y;
  (void)f0;
  *(double*)ctx = hg;
  return UL_OK;
}

static ulStatus w_solve_osc(void* ctx, double* u) {
  /* (I/hg - J) x = u with J = [[0, 1], [-1, 0]] */
  const double a = 1.0 / *(double*)ctx, det = a * a + 1.0;
  const double x0 = (a * u[0] + u[1]) / det, x1 = (a * u[1] - u[0]) / det;
  u[0] = x0;
  u[1] = x1;
  return UL_OK;
}

static double osc_error(ulIntegrator m, double rtol, long* fevals) {
  double hg = 0.0;
  ulOde ode;
  memset(&ode, 0, sizeof ode);
  ode.n = 2;
  ode.ctx = &hg;
  ode.f = rhs_osc;
  ode.w_prepare = w_prepare_osc;
  ode.w_solve = w_solve_osc;
  ulIntegratorState w;
  ul_integrator_init(&w);
  w.method = m;
  w.rtol = rtol;
  for (int i = 0; i < 2; ++i) {
    w.atol[i] = 1e-3 * rtol;
    w.scale[i] = 1.0;
    w.fd_scale[i] = 1.0;
  }
  w.fd_time_scale = 1.0;
  w.h = 1e-3;
  w.h_max = 1.0;
  w.h_min = 1e-14;
  w.max_steps = 10000000;
  double t = 0.0, y[2] = {1.0, 0.0};
  char err[256] = "";
  UL_CHECK(ul_integrate(&w, &ode, &t, y, 20.0, err, sizeof err) == UL_OK);
  *fevals = w.stats.fevals;
  ul_integrator_destroy(&w);
  return fmax(fabs(y[0] - cos(20.0)), fabs(y[1] + sin(20.0)));
}

static void test_integrator_oscillator(void) {
  const ulIntegrator ms[] = {UL_INTEGRATOR_DOPRI5, UL_INTEGRATOR_DOP853, UL_INTEGRATOR_RODAS4,
                             UL_INTEGRATOR_ROS34PW2};
  long f_dopri5 = 0, f_dop853 = 0;
  for (size_t k = 0; k < sizeof ms / sizeof ms[0]; ++k) {
    long f6, f9;
    const double e6 = osc_error(ms[k], 1e-6, &f6), e9 = osc_error(ms[k], 1e-9, &f9);
    fprintf(stderr, "    %-8s rtol 1e-6: error %.2e (%ld f-evals)  rtol 1e-9: error %.2e (%ld)\n",
            ul_integrator_name(ms[k]), e6, f6, e9, f9);
    UL_CHECK(e6 < 1e-4 && e9 < 1e-7); /* 20 time units: error within 100 rtol */
    UL_CHECK(e9 < 0.1 * e6);
    if (ms[k] == UL_INTEGRATOR_DOPRI5) f_dopri5 = f9;
    if (ms[k] == UL_INTEGRATOR_DOP853) f_dop853 = f9;
  }
  UL_CHECK(f_dop853 < f_dopri5);
}

/* ---- determinism --------------------------------------------------------------- */
static void test_determinism(void) {
  ulParams p = base(UL_ENV_HYBRID, 2.0);
  ulTrajectory a, b;
  ulResult ra, rb;
  UL_CHECK(ul_run(&p, &a, NULL, NULL, &ra, NULL, 0) == UL_OK);
  UL_CHECK(ul_run(&p, &b, NULL, NULL, &rb, NULL, 0) == UL_OK);
  UL_CHECK(memcmp(&ra, &rb, sizeof ra) == 0);
  UL_CHECK(a.count == b.count && memcmp(a.samples, b.samples, a.count * sizeof *a.samples) == 0);
  ul_trajectory_destroy(&a);
  ul_trajectory_destroy(&b);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_lagrangian_fd);
  UL_RUN(test_energy_balance);
  UL_RUN(test_mirror_symmetry);
  UL_RUN(test_rotation_invariance);
  UL_RUN(test_isotropic_no_progress);
  UL_RUN(test_tow_cot_min);
  UL_RUN(test_tolerance_convergence);
  UL_RUN(test_friction_eps_convergence);
  UL_RUN(test_periodic_protocol);
  UL_RUN(test_trajectory_samples);
  UL_RUN(test_numeric_failure);
  UL_RUN(test_integrator_blowup);
  UL_RUN(test_integrator_oscillator);
  UL_RUN(test_determinism);
  return ul_test_finish();
}
