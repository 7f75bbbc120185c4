/* Tests of the Bullet twin (src/bullet/): the same body as the native model in
 * Bullet's Featherstone multibody, run on the same parsed scenes.
 *
 * Default suite (label bullet, a few tens of seconds):
 *   frames          the mapping of the native pose into Bullet's 3-D frames and back
 *   drive           link N lands on ul_drive() at the end of every step
 *   agreement_*     applied mode vs native tanh within 0.25% on speed, COT and power on
 *                   scenes/base_dry.ini, base_viscous.ini, corn_snake.ini (defaults)
 *   contact_*       contact mode (the exact law over Bullet's dynamics with core; per-link
 *                   Coulomb rows with Bullet's step; weight and ground loads) vs native
 *                   Coulomb and applied (first 4 s of the base case; full windows by name)
 *   stepper_auto    auto's choice of stepper
 *   core_*          core's dynamics against native at rtol 1e-10 (both modes), its
 *                   error estimate
 *   dt_shrinks      one level's discrepancy shrinks as bullet.dt shrinks (base dry)
 *   issue_*         the three points of issue 11, both modes, within 0.25%
 *   box_small       three points of the box sample, both modes, within 0.25%
 *   light_filament* scenes/light_filament.ini (N = 32, M = 1 g; issue 11): every step of
 *                   Bullet's default levels solved exactly, and core (the default) and
 *                   Bullet's step within 0.25% of native (about 15-25 s)
 *   energy_balance  the twin's ledger closes (residual stated below)
 *   probe_*         a single link sliding at yaw 0..90 deg in 15 deg steps in many
 *                   directions feels the per-component law in both modes; in contact
 *                   mode a resting link holds under a push below mu N, slides above
 *   mirror          a -> -a mirrors the whole run (both modes)
 *   sensitivity     the 1% gate is not vacuous: mu_n + 10% moves the metrics past it
 *   blowup, errors  numeric failure and bad options give the right status and message
 *   determinism     two runs are bit-identical
 * Explicit only (label slow / bench; run as `test_bullet NAME`):
 *   contact_full_*  contact mode on the full windows of base_dry and corn_snake
 *   periodic        the periodic protocol in both engines
 *   dt_study        one level against h (order, Richardson pairs) and the defaults
 *   box_sample      the seeded box sample of issue 11 (tests/bullet/box_points.txt)
 *   bench           wall time per simulated second, Bullet vs native, same scenes
 *
 * Built without Bullet, the program exits 77 (skip).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bullet_levels.h"
#include "bullet_testing.h"
#include "ul/bullet.h"
#include "ul/core.h"
#include "ul/scene.h"
#include "ul_test.h"

/* Runs a test only when named explicitly on the command line (slow studies). */
#define UL_RUN_EXPLICIT(test)                                                   \
  do {                                                                          \
    const char* f_ = ul_test_state_()->filter;                                  \
    if (f_ && strstr(#test, f_)) ul_test_run_(#test, test);                     \
  } while (0)

/* ---- helpers ------------------------------------------------------------------- */

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double rel(double a, double b) { return (a - b) / fabs(b); }

/* Loads scenes/NAME.ini (the same struct both engines run from). */
static ulsScene load_scene(const char* name) {
  ulsScene sc;
  char path[512], err[512] = "";
  snprintf(path, sizeof path, "%s/%s.ini", UL_SCENES_DIR, name);
  ulStatus st = uls_scene_load(path, &sc, err, sizeof err);
  if (st == UL_OK) st = uls_scene_finish(&sc, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    cannot load %s: %s\n", path, err);
  UL_CHECK(st == UL_OK);
  return sc;
}

/* The twin's options from the scene's [bullet] section: the registry's one conversion. */
static ulbOptions scene_options(const ulsScene* sc) {
  ulbOptions o = ulb_options_default();
  UL_CHECK(uls_scene_engine_options(sc, ule_engine_find("bullet"), NULL, &o, NULL, 0) == UL_OK);
  return o;
}

static ulResult native_run(const ulParams* p) {
  ulResult r;
  char err[512] = "";
  const ulStatus st = ul_run(p, NULL, NULL, NULL, &r, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    native run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  return r;
}

static ulResult twin_run(const ulParams* p, const ulbOptions* o, ulbInfo* info) {
  ulResult r;
  ulbInfo inf;
  char err[512] = "";
  const ulStatus st = ulb_run(p, o, NULL, NULL, NULL, &r, &inf, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    twin run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  if (info) *info = inf;
  return r;
}

/* Native results of the three reference scenes, computed once per process. */
typedef struct Ref {
  const char* name;
  int done;
  ulsScene sc;
  ulResult native;      /* the scene's law (dry: the exact Coulomb law, contact mode's partner) */
  ulResult native_tanh; /* the tanh law of the same width (applied mode's partner) */
  double native_wall;
} Ref;
static Ref g_refs[3];
static const char* const kRefNames[3] = {"base_dry", "base_viscous", "corn_snake"};

static Ref* ref(const char* name) {
  for (size_t i = 0; i < 3; ++i) {
    Ref* r = &g_refs[i];
    if (strcmp(kRefNames[i], name) != 0) continue;
    r->name = kRefNames[i];
    if (!r->done) {
      r->sc = load_scene(name);
      const double t0 = now_s();
      r->native = native_run(&r->sc.params);
      r->native_wall = now_s() - t0;
      ulParams pt = r->sc.params;
      pt.friction_law = UL_FRICTION_TANH;
      r->native_tanh = (pt.env == UL_ENV_VISCOUS) ? r->native : native_run(&pt);
      r->done = 1;
    }
    return r;
  }
  return NULL;
}

static void print_row(const char* label, const ulMetrics* n, const ulMetrics* b, const ulbInfo* info) {
  printf("    %-28s speed %+.3e  cot %+.3e  power %+.3e  (residual %.2e, dt %.3g s, track %.1e rad)\n",
         label, rel(b->speed, n->speed), rel(b->cot, n->cot), rel(b->power, n->power), b->residual,
         info->dt, info->tracking_error);
}

/* ---- the frame mapping ------------------------------------------------------------ */

/* The native initial pose (with a heading and a bent body, N = 5) mapped into
 * Bullet's frames: Bullet's own link centres and tangents (localPosToWorld /
 * localDirToWorld) must match ul_body_points; COM at the origin; the twin's sample,
 * generalised state and energy equal the native initial sample. Round-off only. */
static void test_frames(void) {
  for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
    ulParams p = ul_params_default();
    p.nlink = 5;
    p.phase = 0.7;
    const double bend[4] = {0.3, -0.2, 0.5, 0.1};
    for (int i = 0; i < 4; ++i) p.init_theta[i] = bend[i];
    ulbOptions o = ulb_options_default();
    o.friction = (ulbFriction)mode;
    o.normal_load = ULB_LOAD_GROUND; /* contact: the spheres on the ground plane */
    char err[512] = "";
    ulbWorld* w = ulb_world_make(&p, &o, err, sizeof err);
    UL_CHECK(w != NULL);
    if (!w) {
      fprintf(stderr, "    %s\n", err);
      return;
    }
    ulSim* sim = ul_sim_make(&p, err, sizeof err);
    UL_CHECK(sim != NULL);
    ulSample sn, sb;
    ul_sim_sample(sim, &sn);
    ulb_get_sample(w, &sb);
    double pts[UL_MAX_LINKS + 1][2], c[UL_MAX_LINKS][3], t[UL_MAX_LINKS][3];
    ul_body_points(&p, sn.u, sn.theta, pts);
    ulb_testing_link_frames(w, c, t);
    const double l = p.length / p.nlink;
    for (int i = 0; i < p.nlink; ++i) {
      UL_CHECK_NEAR(c[i][0], 0.5 * (pts[i][0] + pts[i + 1][0]), 1e-14, 0);
      UL_CHECK_NEAR(c[i][1], 0.5 * (pts[i][1] + pts[i + 1][1]), 1e-14, 0);
      UL_CHECK_NEAR(t[i][0], (pts[i + 1][0] - pts[i][0]) / l, 1e-14, 0);
      UL_CHECK_NEAR(t[i][1], (pts[i + 1][1] - pts[i][1]) / l, 1e-14, 0);
      UL_CHECK_NEAR(t[i][2], 0.0, 1e-15, 0);
      UL_CHECK_NEAR(sb.theta[i], sn.theta[i], 1e-15, 0);
    }
    /* contact mode: the spheres rest on the ground (centre at the sphere radius) */
    for (int i = 0; i < p.nlink; ++i) UL_CHECK(mode == ULB_FRICTION_CONTACT ? c[i][2] > 0.0 : c[i][2] == 0.0);
    UL_CHECK_NEAR(sb.u[0], sn.u[0], 1e-14, 0);
    UL_CHECK_NEAR(sb.u[1], sn.u[1], 1e-14, 0);
    UL_CHECK_NEAR(sb.com[0], 0.0, 1e-14, 0);
    UL_CHECK_NEAR(sb.com[1], 0.0, 1e-14, 0);
    /* initial velocities: free coordinates at rest, link N at a omega */
    double qn[UL_MAX_Q], qdn[UL_MAX_Q], qb[UL_MAX_Q], qdb[UL_MAX_Q];
    ul_sim_state(sim, qn, qdn);
    ulb_testing_state(w, qb, qdb);
    for (int i = 0; i < p.nlink + 1; ++i) {
      UL_CHECK_NEAR(qb[i], qn[i], 1e-14, 0);
      UL_CHECK_NEAR(qdb[i], qdn[i], 1e-14, 0);
    }
    /* kinetic + elastic energy from Bullet's link velocities = the native U */
    UL_CHECK_NEAR(sb.energy, sn.energy, 0, 1e-12);
    UL_CHECK(sb.work == 0.0 && sb.diss_friction == 0.0 && sb.diss_damping == 0.0);
    ul_sim_free(sim);
    ulb_world_free(w);
  }
}

/* ---- the drive -------------------------------------------------------------------- */

/* The joint motor lands on theta_N(t) exactly at every step end (the servo's velocity
 * target is (target - q)/dt and nothing competes with it in applied mode); in contact
 * mode the constraint solver's iterations leave ~1e-11 rad. */
static void test_drive(void) {
  for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
    ulParams p = ul_params_default();
    p.t_end = 1.0;
    ulbOptions o = ulb_options_default();
    o.friction = (ulbFriction)mode;
    char err[512] = "";
    ulbWorld* w = ulb_world_make(&p, &o, err, sizeof err);
    UL_CHECK(w != NULL);
    if (!w) return;
    for (int k = 1; k <= 8; ++k) {
      const double tk = 0.1 * k;
      UL_CHECK(ulb_world_advance(w, tk, err, sizeof err) == UL_OK);
      ulSample s;
      ulb_get_sample(w, &s);
      double th;
      ul_drive(&p, tk, &th, NULL, NULL);
      UL_CHECK_NEAR(s.t, tk, 1e-15, 0);
      UL_CHECK_NEAR(s.theta[p.nlink - 1], th, mode == ULB_FRICTION_APPLIED ? 1e-13 : 1e-9, 0);
    }
    ulbInfo info;
    ulb_world_info(w, &info);
    printf("    %s: tracking error %.2e rad over %ld steps\n", info.friction, info.tracking_error, info.steps);
    UL_CHECK(info.tracking_error < (mode == ULB_FRICTION_APPLIED ? 1e-13 : 1e-9));
    UL_CHECK(strcmp(info.precision, "double") == 0);
    ulb_world_free(w);
  }
}

/* ---- agreement with native (issue 3: within 1%, applied mode) ---------------------- */

/* Applied mode at its defaults (automatic step, step doubling) against native with the
 * tanh law of the same width on one reference scene: within the 0.25% of issue 11 on
 * speed, COT and power (the discrepancies are printed), and within 4x the twin's own
 * error estimate or 0.05% (the estimate is not vacuous). The twin's energy balance:
 * residual |W - Ed - dU| / W below 1e-4 (the extrapolated ledger: ~1e-6). */
static void agreement(const char* name) {
  Ref* r = ref(name);
  ulbOptions o = scene_options(&r->sc);
  o.friction = ULB_FRICTION_APPLIED;
  ulbInfo info;
  const ulResult b = twin_run(&r->sc.params, &o, &info);
  const ulMetrics* n = &r->native_tanh.metrics;
  print_row(name, n, &b.metrics, &info);
  printf("    %-28s error estimate speed %.1e  cot %.1e  power %.1e  (%d runs)\n", "", b.error_estimate[0],
         b.error_estimate[1], b.error_estimate[2], info.runs);
  UL_CHECK_NEAR(b.metrics.speed, n->speed, 0, 0.0025);
  UL_CHECK_NEAR(b.metrics.cot, n->cot, 0, 0.0025);
  UL_CHECK_NEAR(b.metrics.power, n->power, 0, 0.0025);
  UL_CHECK(fabs(rel(b.metrics.speed, n->speed)) < fmax(4.0 * b.error_estimate[0], 5e-4));
  UL_CHECK(fabs(rel(b.metrics.cot, n->cot)) < fmax(4.0 * b.error_estimate[1], 5e-4));
  UL_CHECK(fabs(rel(b.metrics.power, n->power)) < fmax(4.0 * b.error_estimate[2], 5e-4));
  UL_CHECK(b.metrics.residual < 1e-4);
  UL_CHECK(b.metrics.mode == n->mode);
  UL_CHECK(info.tracking_error < 1e-12);
  /* same measuring window */
  UL_CHECK(b.start.t == r->native.start.t && b.end.t == r->native.end.t);
}

static void test_agreement_base_dry(void) { agreement("base_dry"); }
static void test_agreement_base_viscous(void) { agreement("base_viscous"); }
static void test_agreement_corn_snake(void) { agreement("corn_snake"); }

/* Contact mode on a dry scene: true Coulomb stiction, against native with the exact
 * Coulomb law (the scene's law): within 0.25% (issue 11). The normal loads: each link's
 * weight (bullet.normal_load = weight, the default; with the default stepper, core, and
 * with Bullet's step and its Coulomb rows) and then Bullet's contact solver (ground, on
 * Bullet's step), where each link carries its own weight (the loads stay at m g to 1e-6
 * once settled; the vertical dynamics is decoupled from the plane). The difference
 * contact - applied (the width of the regularisation) is printed with the one against
 * native. */
static void contact_load(const char* name, double t_end, ulbNormalLoad load, ulbStepper stepper) {
  Ref* r = ref(name);
  ulParams p = r->sc.params;
  ulResult nat = r->native;
  if (t_end > 0.0) { /* a shorter window, native rerun on the same one */
    p.t_end = t_end;
    nat = native_run(&p);
  }
  ulbOptions o = scene_options(&r->sc);
  o.friction = ULB_FRICTION_CONTACT;
  o.normal_load = load;
  o.stepper = stepper;
  ulbInfo info;
  const ulResult c = twin_run(&p, &o, &info);
  o.stepper = ULB_STEPPER_AUTO;
  o.friction = ULB_FRICTION_APPLIED;
  ulbInfo info_a;
  const ulResult a = twin_run(&p, &o, &info_a);
  const ulMetrics* n = &nat.metrics;
  char label[64];
  snprintf(label, sizeof label, "%s [%g, %g] s %s %s", name, p.t_start, p.t_end,
           load == ULB_LOAD_GROUND ? "ground" : "weight", ulb_stepper_name(info.stepper));
  print_row(label, n, &c.metrics, &info);
  printf("    %-28s speed %+.3e  cot %+.3e  power %+.3e  (contact vs applied)\n", "",
         rel(c.metrics.speed, a.metrics.speed), rel(c.metrics.cot, a.metrics.cot),
         rel(c.metrics.power, a.metrics.power));
  printf("    %-28s normal load / weight in [%.9f, %.9f]\n", "", info.load_min, info.load_max);
  UL_CHECK_NEAR(c.metrics.speed, n->speed, 0, 0.0025);
  UL_CHECK_NEAR(c.metrics.cot, n->cot, 0, 0.0025);
  UL_CHECK_NEAR(c.metrics.power, n->power, 0, 0.0025);
  UL_CHECK(c.metrics.residual < 1e-4);
  /* the drive lands on its target: with the ground's contact rows in the same solve the
     motor row keeps a residual of the iterative solver, 4.8e-9 rad at the automatic step
     period/512 (6.9e-14 with the weight as the load), against an amplitude of 0.52 rad */
  UL_CHECK(info.tracking_error < (load == ULB_LOAD_GROUND ? 2e-8 : 1e-9));
  UL_CHECK_NEAR(info.load_min, 1.0, 1e-6, 0);
  UL_CHECK_NEAR(info.load_max, 1.0, 1e-6, 0);
}

static void contact(const char* name, double t_end) {
  contact_load(name, t_end, ULB_LOAD_WEIGHT, ULB_STEPPER_AUTO);
  contact_load(name, t_end, ULB_LOAD_WEIGHT, ULB_STEPPER_BULLET);
  contact_load(name, t_end, ULB_LOAD_GROUND, ULB_STEPPER_AUTO);
}

/* default suite: the first 4 s of the base case; full windows: by name (slow) */
static void test_contact_base_dry(void) { contact("base_dry", 4.0); }
static void test_contact_full_base_dry(void) { contact("base_dry", 0.0); }
static void test_contact_full_corn_snake(void) { contact("corn_snake", 0.0); }

/* The discrepancy of one level (no step doubling) shrinks as dt shrinks (base dry,
 * applied, against native tanh): each halving must reduce the largest of the three
 * relative discrepancies (the full sequence: dt_study). */
static void test_dt_shrinks(void) {
  Ref* r = ref("base_dry");
  ulParams p = r->sc.params;
  p.t_end = 4.0; /* a shorter window keeps the default suite fast; dt_study: full window */
  p.friction_law = UL_FRICTION_TANH;
  const ulResult nat = native_run(&p);
  const double dts[3] = {4e-3, 2e-3, 1e-3};
  double prev = INFINITY;
  for (int i = 0; i < 3; ++i) {
    ulbOptions o = scene_options(&r->sc);
    o.friction = ULB_FRICTION_APPLIED;
    o.dt = dts[i];
    o.extrapolate = 0;
    ulbInfo info;
    const ulResult b = twin_run(&p, &o, &info);
    char label[64];
    snprintf(label, sizeof label, "base_dry [0, 4] s dt=%g", dts[i]);
    print_row(label, &nat.metrics, &b.metrics, &info);
    const double d = fmax(fabs(rel(b.metrics.speed, nat.metrics.speed)),
                          fmax(fabs(rel(b.metrics.cot, nat.metrics.cot)),
                               fabs(rel(b.metrics.power, nat.metrics.power))));
    UL_CHECK(d < prev);
    prev = d;
  }
}

/* ---- energy balance -------------------------------------------------------------- */

/* One world of p and o run over [0, p->t_end] in a single advance, with its metrics in
 * m; the world for the caller's checks (free it), or NULL after a failed check. */
static ulbWorld* world_span(const ulParams* p, const ulbOptions* o, ulMetrics* m) {
  char err[512] = "";
  ulbWorld* w = ulb_world_make(p, o, err, sizeof err);
  UL_CHECK(w != NULL);
  if (!w) return NULL;
  ulSample a, b;
  ulb_get_sample(w, &a);
  const ulStatus st = ulb_world_advance(w, p->t_end, err, sizeof err);
  if (st != UL_OK) printf("    %s\n", err);
  UL_CHECK(st == UL_OK);
  ulb_get_sample(w, &b);
  UL_CHECK(ul_metrics_compute(p, &a, &b, m, err, sizeof err) == UL_OK);
  return w;
}

/* The ledger closes: W - Ed - dU over the run, relative to W. Every impulse of a step
 * is multiplied by the midpoint of the generalised velocities before and after it,
 * which is exact for the kinetic energy of one step with a frozen mass matrix; what
 * is left is the change of the mass matrix over the step and the explicit
 * (start-of-step) forces: first order in dt. One level at the automatic step (period /
 * 512; ulb_run's extrapolated ledger is ~100x closer), 2 s windows: measured 3.2e-4 dry,
 * 7.5e-5 viscous, 6e-6 corn snake, halving with dt. Bound 1e-3.
 * Also: the environment power from Bullet's Jacobian (Q . qd, used by the ledger)
 * equals sum F . v + tau w from Bullet's link velocities to round-off. */
static void test_energy_balance(void) {
  const char* names[3] = {"base_dry", "base_viscous", "corn_snake"};
  for (int s = 0; s < 3; ++s) {
    Ref* r = ref(names[s]);
    ulParams p = r->sc.params;
    p.t_end = 2.0;
    for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
      if (mode == ULB_FRICTION_CONTACT && p.env == UL_ENV_VISCOUS) continue;
      ulbOptions o = scene_options(&r->sc);
      o.friction = (ulbFriction)mode;
      ulMetrics m;
      ulbWorld* w = world_span(&p, &o, &m);
      if (!w) continue;
      const double jc = ulb_testing_jacobian_check(w);
      printf("    %-14s %-8s residual %.2e (W %.6g J, Ed %.6g J, dU %.3g J), jacobian check %.1e\n",
             names[s], ulb_friction_name(o.friction), m.residual, m.work, m.dissipated, m.delta_u, jc);
      UL_CHECK(m.residual < 1e-3);
      UL_CHECK(m.work > 0.0 && m.diss_friction > 0.0 && m.diss_damping > 0.0);
      if (mode == ULB_FRICTION_APPLIED) UL_CHECK(jc < 1e-12);
      ulb_world_free(w);
    }
  }
}

/* ---- one link sliding: the friction law at any yaw -------------------------------- */

/* Expected ground force on a link of mass m sliding with centre velocity v at yaw psi
 * (eq 2.8 per component, |v| >> friction_eps so the regularised sgn is +-1): */
static void expected_force(const ulParams* p, double m, double psi, const double v[2], double f[2]) {
  const double tx = cos(psi), ty = sin(psi), nx = -ty, ny = tx;
  const double vt = v[0] * tx + v[1] * ty, vn = v[0] * nx + v[1] * ny;
  const double sg_t = (fabs(vt) < 1e-9) ? 0.0 : (vt > 0 ? 1.0 : -1.0);
  const double sg_n = (fabs(vn) < 1e-9) ? 0.0 : (vn > 0 ? 1.0 : -1.0);
  const double ft = -p->mu_t * m * p->gravity * sg_t, fn = -p->mu_n * m * p->gravity * sg_n;
  f[0] = ft * tx + fn * nx;
  f[1] = ft * ty + fn * ny;
}

/* A single free link of the base body (m = M/N, l = L/N) sliding at 0.5 m/s at yaw
 * 0..90 deg in 15 deg steps, for 20 steps: the mean force from its momentum change must
 * be the per-component law. Directions relative to the link: 10, 40, ..., 340 deg (both
 * velocity components away from 0), tolerance 1e-9 mu_n m g: in 1 ms the components
 * change by < 0.03 m/s and keep their signs, and tanh(v/eps) = +-1 to round-off for
 * |v| >= 0.08 m/s >> eps = 1e-4 m/s. Then pure tangent and pure normal sliding (0, 90,
 * 180, 270 deg): no force across. Contact mode: the row across sticks with zero impulse.
 * Applied mode: the tanh row is solved at the end-of-step velocity (backward Euler), so
 * the cross velocity stays at 0 at any step (an explicit tanh chattered once dt > 2 eps /
 * (mu_n g) = 6.8e-6 s). Steps of 5e-5 s over 1 ms (at the automatic step the link would
 * stop within the probe). The link never turns (the force acts at its centre). */
static void probe_case(const ulParams* p, const ulbOptions* o, double psi, double rel_dir, double dur,
                       double tol, double* worst) {
  const double m = p->mass / p->nlink, scale = p->mu_n * m * p->gravity;
  const double phi = psi + rel_dir;
  const double v0[2] = {0.5 * cos(phi), 0.5 * sin(phi)}, push[2] = {0.0, 0.0};
  ulbProbe pr;
  char err[512] = "";
  const ulStatus st = ulb_testing_probe(p, o, psi, v0, push, dur, &pr, err, sizeof err);
  UL_CHECK(st == UL_OK);
  if (st != UL_OK) {
    fprintf(stderr, "    %s\n", err);
    return;
  }
  double f[2];
  expected_force(p, m, psi, v0, f);
  const double e = fmax(fabs(pr.force[0] - f[0]), fabs(pr.force[1] - f[1])) / scale;
  *worst = fmax(*worst, e);
  if (tol > 0.0) {
    UL_CHECK_NEAR(pr.force[0], f[0], tol * scale, 0);
    UL_CHECK_NEAR(pr.force[1], f[1], tol * scale, 0);
    /* the ledger: friction dissipation = kinetic energy lost */
    UL_CHECK_NEAR(pr.diss, -pr.dke, 1e-9 * fabs(pr.dke), 0);
  }
  UL_CHECK_NEAR(pr.yaw1, psi, 1e-12, 0);
  if (o->friction == ULB_FRICTION_CONTACT) UL_CHECK_NEAR(pr.load, m * p->gravity, 1e-9 * m * p->gravity, 0);
}

static void probe_sliding(ulbFriction mode) {
  ulParams p = ul_params_default();
  ulbOptions o = ulb_options_default();
  o.friction = mode;
  o.dt = 5e-5;
  const double deg = UL_PI / 180.0, dur = 20.0 * o.dt;
  double worst = 0.0, worst_pure = 0.0;
  for (int iy = 0; iy <= 6; ++iy) {
    const double psi = iy * 15.0 * deg;
    for (int id = 0; id < 12; ++id) probe_case(&p, &o, psi, (10.0 + 30.0 * id) * deg, dur, 1e-9, &worst);
    for (int id = 0; id < 4; ++id) probe_case(&p, &o, psi, 90.0 * id * deg, dur, 1e-9, &worst_pure);
  }
  printf("    %s: 7 yaws x 12 directions, largest force error %.1e mu_n m g; pure tangent/normal "
         "sliding %.1e\n",
         ulb_friction_name(mode), worst, worst_pure);
}

static void test_probe_applied(void) { probe_sliding(ULB_FRICTION_APPLIED); }
static void test_probe_contact(void) { probe_sliding(ULB_FRICTION_CONTACT); }

/* Contact mode, stiction: a link at rest at yaw 0..90 deg, pushed at its centre along
 * its tangent, along its normal, and obliquely (30 deg off the tangent), for 0.1 s.
 * Below the bound (0.9 mu N per component) it holds: displacement < 1e-12 m. Above
 * (1.1 mu N on a component) it slides along that component with acceleration
 * (F - mu N) / m and holds across if that component is below its bound. The applied
 * (regularised) law creeps instead: v = eps atanh(0.9), printed for comparison. */
static void test_probe_stiction(void) {
  ulParams p = ul_params_default();
  const double m = p.mass / p.nlink, wgt = m * p.gravity, dur = 0.1;
  ulbOptions o = ulb_options_default();
  o.friction = ULB_FRICTION_CONTACT;
  for (int iy = 0; iy <= 6; ++iy) {
    const double psi = iy * 15.0 * UL_PI / 180.0;
    const double t[2] = {cos(psi), sin(psi)}, n[2] = {-sin(psi), cos(psi)};
    for (int dir = 0; dir < 3; ++dir) {
      for (int over = 0; over < 2; ++over) {
        const double k = over ? 1.1 : 0.9;
        /* push components along tangent / normal */
        double pt = 0.0, pn = 0.0;
        if (dir == 0) pt = k * p.mu_t * wgt;
        if (dir == 1) pn = k * p.mu_n * wgt;
        if (dir == 2) {
          pt = k * p.mu_t * wgt; /* the tangent component is the critical one */
          pn = pt * tan(30.0 * UL_PI / 180.0);
        }
        const double push[2] = {pt * t[0] + pn * n[0], pt * t[1] + pn * n[1]}, v0[2] = {0.0, 0.0};
        ulbProbe pr;
        char err[512] = "";
        UL_CHECK(ulb_testing_probe(&p, &o, psi, v0, push, dur, &pr, err, sizeof err) == UL_OK);
        const double dt_ = pr.v1[0] * t[0] + pr.v1[1] * t[1], dn_ = pr.v1[0] * n[0] + pr.v1[1] * n[1];
        const double disp = hypot(pr.disp[0], pr.disp[1]);
        if (!over) {
          UL_CHECK(disp < 1e-12);
          UL_CHECK(hypot(pr.v1[0], pr.v1[1]) < 1e-12);
        } else {
          const double at = (dir == 1) ? 0.0 : (pt - p.mu_t * wgt) / m;
          const double an = (dir == 1) ? (pn - p.mu_n * wgt) / m : 0.0;
          UL_CHECK_NEAR(dt_, at * dur, 1e-9, 1e-6);
          UL_CHECK_NEAR(dn_, an * dur, 1e-9, 1e-6);
          UL_CHECK(disp > 1e-6);
        }
      }
    }
  }
  /* the regularised law under 0.9 mu_t N along the tangent: steady creep */
  ulbOptions oa = ulb_options_default();
  const double push[2] = {0.9 * p.mu_t * wgt, 0.0}, v0[2] = {0.0, 0.0};
  ulbProbe pr;
  char err[512] = "";
  UL_CHECK(ulb_testing_probe(&p, &oa, 0.0, v0, push, 0.1, &pr, err, sizeof err) == UL_OK);
  printf("    applied (regularised) law under 0.9 mu_t N: creeps at %.3e m/s (eps atanh(0.9) = %.3e)\n",
         pr.v1[0], p.friction_eps * atanh(0.9));
  UL_CHECK_NEAR(pr.v1[0], p.friction_eps * atanh(0.9), 0, 1e-3);
}

/* ---- mirror symmetry ---------------------------------------------------------------- */

/* a -> -a (with heading 0) reflects the run in the x axis: theta -> -theta, y -> -y,
 * x and the whole ledger unchanged. Round-off differs between the two runs (Bullet's
 * arithmetic is not symmetric), so the tolerance is 1e-9 relative over 2 s. */
static void test_mirror(void) {
  for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
    ulParams p = ul_params_default();
    p.init_theta[0] = 0.2; /* an asymmetric start, mirrored too */
    ulParams q = p;
    q.amplitude = -p.amplitude;
    q.init_theta[0] = -p.init_theta[0];
    ulbOptions o = ulb_options_default();
    o.friction = (ulbFriction)mode;
    char err[512] = "";
    ulbWorld* a = ulb_testing_world_make(&p, &o, 1, err, sizeof err);
    ulbWorld* b = ulb_testing_world_make(&q, &o, 0, err, sizeof err);
    UL_CHECK(a && b);
    if (!a || !b) return;
    UL_CHECK(ulb_world_advance(a, 2.0, err, sizeof err) == UL_OK);
    UL_CHECK(ulb_world_advance(b, 2.0, err, sizeof err) == UL_OK);
    ulSample sa, sb;
    ulb_get_sample(a, &sa);
    ulb_get_sample(b, &sb);
    for (int i = 0; i < p.nlink; ++i) UL_CHECK_NEAR(sb.theta[i], -sa.theta[i], 1e-9, 0);
    UL_CHECK_NEAR(sb.com[0], sa.com[0], 1e-9, 1e-9);
    UL_CHECK_NEAR(sb.com[1], -sa.com[1], 1e-9, 1e-9);
    UL_CHECK_NEAR(sb.u[1], -sa.u[1], 1e-9, 1e-9);
    UL_CHECK_NEAR(sb.work, sa.work, 0, 1e-9);
    UL_CHECK_NEAR(sb.diss_friction, sa.diss_friction, 0, 1e-9);
    UL_CHECK_NEAR(sb.diss_damping, sa.diss_damping, 0, 1e-9);
    UL_CHECK_NEAR(sb.energy, sa.energy, 0, 1e-9);
    printf("    %s: com (%.9f, %+.9f) vs (%.9f, %+.9f)\n", ulb_friction_name(o.friction), sa.com[0],
           sa.com[1], sb.com[0], sb.com[1]);
    ulb_world_free(a);
    ulb_world_free(b);
  }
}

/* ---- the gate is not vacuous -------------------------------------------------------- */

/* A 10% error in the twin's mu_n (test-only perturbation) must move at least one of
 * speed, COT, power past the 1% gate on base dry: the agreement tests can fail. */
static void test_sensitivity(void) {
  Ref* r = ref("base_dry");
  ulParams p = r->sc.params;
  p.t_end = 4.0;
  const ulResult nat = native_run(&p);
  ulbOptions o = scene_options(&r->sc);
  o.test_scale_mu_n = 1.1;
  ulbInfo info;
  const ulResult b = twin_run(&p, &o, &info);
  print_row("base_dry [0, 4] s, mu_n x 1.1", &nat.metrics, &b.metrics, &info);
  const double d = fmax(fabs(rel(b.metrics.speed, nat.metrics.speed)),
                        fmax(fabs(rel(b.metrics.cot, nat.metrics.cot)),
                             fabs(rel(b.metrics.power, nat.metrics.power))));
  UL_CHECK(d > 0.01);
}

/* ---- bullet.stepper = core ------------------------------------------------------------ */

/* auto picks core with the automatic step and the weights as normal loads, in both modes,
 * in a viscous medium at any N and in dry and hybrid media up to 10 links; Bullet's own
 * step otherwise; an explicit choice stands. */
static void test_stepper_auto(void) {
  ulParams p = ul_params_default();
  ulbOptions o = ulb_options_default();
  UL_CHECK(o.stepper == ULB_STEPPER_AUTO);
  p.env = UL_ENV_DRY;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_CORE);
  p.env = UL_ENV_HYBRID;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_CORE);
  p.env = UL_ENV_VISCOUS;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_CORE);
  p.nlink = ULB_CORE_MAX_LINKS + 1; /* ROS34PW2 with the native W on a long chain */
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_CORE);
  p.nlink = 3;
  p.env = UL_ENV_DRY;
  o.friction = ULB_FRICTION_CONTACT; /* the exact law over Bullet's dynamics */
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_CORE);
  p.nlink = ULB_CORE_MAX_LINKS + 1;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_BULLET);
  p.nlink = 3;
  o.normal_load = ULB_LOAD_GROUND; /* Bullet's contact solver gives the loads */
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_BULLET);
  o.normal_load = ULB_LOAD_WEIGHT;
  o.friction = ULB_FRICTION_APPLIED;
  o.dt = 1e-4;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_BULLET);
  o.dt = 0.0;
  p.nlink = ULB_CORE_MAX_LINKS + 1; /* the tanh law: RODAS4's dense Jacobian */
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_BULLET);
  o.stepper = ULB_STEPPER_CORE;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_CORE);
  p.nlink = 3;
  p.env = UL_ENV_DRY;
  o.stepper = ULB_STEPPER_BULLET;
  UL_CHECK(ulb_stepper_resolve(&p, &o) == ULB_STEPPER_BULLET);
}

/* The core stepper integrates Bullet's articulated-body dynamics with the native model's
 * own methods, so at a tight tolerance the two agree to the integration error: what is
 * left is any difference between Bullet's equations of motion (Featherstone, in the
 * multibody's coordinates: carriers, relative joint angles) and the native model's
 * (eqs 2.1-2.13, core/physics.c). On base_dry (tanh law) and base_viscous over [0, 2] s,
 * both with RODAS4 at rtol 1e-10, the metrics agree within 1e-8 and every sampled angle
 * within 1e-8 rad (measured: 1.1e-10 and 2.5e-11 rad). In contact mode the law is the
 * exact Coulomb law, its sticking forces from Bullet's contact Jacobians and responses:
 * on base_dry and the corn snake, both with DOPRI5 at rtol 1e-10, the same bounds hold,
 * and every link's stick fraction agrees within 1e-6 (the modes switch at the same
 * events). */
static void core_dynamics(const char* name, ulbFriction mode) {
  Ref* r = ref(name);
  ulParams p = r->sc.params;
  p.t_end = 2.0;
  p.rtol = 1e-10;
  p.atol = 1e-12;
  /* at rtol itself (auto's RODAS4 scales it: ul_method_rtol) */
  p.integrator = mode == ULB_FRICTION_CONTACT ? UL_INTEGRATOR_DOPRI5 : UL_INTEGRATOR_RODAS4;
  p.friction_law = mode == ULB_FRICTION_CONTACT ? UL_FRICTION_COULOMB : UL_FRICTION_TANH;
  ulTrajectory tn, tb;
  ulResult rn, rb;
  ulbInfo info;
  char err[512] = "";
  UL_CHECK(ul_run(&p, &tn, NULL, NULL, &rn, err, sizeof err) == UL_OK);
  ulbOptions o = scene_options(&r->sc);
  o.stepper = ULB_STEPPER_CORE;
  o.friction = mode;
  o.extrapolate = 0;
  UL_CHECK(ulb_run(&p, &o, &tb, NULL, NULL, &rb, &info, err, sizeof err) == UL_OK);
  UL_CHECK(info.stepper == ULB_STEPPER_CORE && info.runs == 1);
  const double d[3] = {fabs(rel(rb.metrics.speed, rn.metrics.speed)), fabs(rel(rb.metrics.cot, rn.metrics.cot)),
                       fabs(rel(rb.metrics.power, rn.metrics.power))};
  double dth = 0.0, dstick = 0.0, stick = 0.0;
  UL_CHECK(tn.count == tb.count && tn.count > 10);
  for (size_t i = 0; i < tn.count && i < tb.count; ++i) {
    UL_CHECK(tn.samples[i].t == tb.samples[i].t);
    for (int k = 0; k < p.nlink; ++k) dth = fmax(dth, fabs(tn.samples[i].theta[k] - tb.samples[i].theta[k]));
  }
  for (int k = 0; k < p.nlink; ++k) {
    for (int c = 0; c < 2; ++c) {
      dstick = fmax(dstick, fabs(rn.stick_fraction[k][c] - rb.stick_fraction[k][c]));
      stick = fmax(stick, rn.stick_fraction[k][c]);
    }
  }
  printf("    %-12s %-7s core vs native at rtol 1e-10: speed %.1e  cot %.1e  power %.1e  angles %.1e rad  "
         "stick fractions %.1e (%s)\n",
         name, ulb_friction_name(mode), d[0], d[1], d[2], dth, dstick, ul_integrator_name(info.method));
  for (int k = 0; k < 3; ++k) UL_CHECK(d[k] < 1e-8);
  UL_CHECK(dth < 1e-8);
  UL_CHECK(dstick < 1e-6);
  if (mode == ULB_FRICTION_CONTACT) UL_CHECK(stick > 0.0); /* some component does stick */
  ul_trajectory_destroy(&tn);
  ul_trajectory_destroy(&tb);
}
static void test_core_dynamics(void) {
  core_dynamics("base_dry", ULB_FRICTION_APPLIED);
  core_dynamics("base_viscous", ULB_FRICTION_APPLIED);
  core_dynamics("base_dry", ULB_FRICTION_CONTACT);
  core_dynamics("corn_snake", ULB_FRICTION_CONTACT);
}

/* The core stepper's error estimate (a check run at 10 times its tolerance) is finite,
 * within bullet.tol at the defaults, and within a factor 5 of the run's actual error
 * against a converged native tanh run (RODAS4 at rtol 1e-10) where that error is above
 * 1e-5, on base_dry and the corn snake over [0, 4] s; bullet.extrapolate
 * = no runs once and reports none (the first run's result, where no refinement ran). */
static void test_core_estimate(void) {
  const char* names[2] = {"base_dry", "corn_snake"};
  for (int s = 0; s < 2; ++s) {
    Ref* r = ref(names[s]);
    ulParams p = r->sc.params;
    p.friction_law = UL_FRICTION_TANH;
    p.t_end = 4.0; /* the reference's cost (rtol 1e-10) grows fast with the window */
    ulParams q = p;
    q.rtol = 1e-10;
    q.atol = 1e-12;
    q.integrator = UL_INTEGRATOR_RODAS4;
    const ulResult conv = native_run(&q);
    ulbOptions o = scene_options(&r->sc);
    ulbInfo info;
    const ulResult b = twin_run(&p, &o, &info);
    /* two runs, or more where the first estimate is above bullet.tol (the corn snake's) */
    UL_CHECK(info.stepper == ULB_STEPPER_CORE && info.runs >= 2);
    const int runs = info.runs;
    const double got[3] = {b.metrics.speed, b.metrics.cot, b.metrics.power};
    const double want[3] = {conv.metrics.speed, conv.metrics.cot, conv.metrics.power};
    for (int k = 0; k < 3; ++k) {
      const double actual = ulb_rel_size(&p, &conv.metrics, k, got[k] - want[k]);
      printf("    %-10s metric %d: actual %.1e, estimate %.1e\n", names[s], k, actual, b.error_estimate[k]);
      UL_CHECK(isfinite(b.error_estimate[k]) && b.error_estimate[k] <= o.tol);
      /* the estimate's size, not a bound: it can read about 4x low where both runs share
         an error that the tolerance does not control (the corn snake's speed over [0, 4]
         s once read 1.4e-4 against 3.2e-5, where the native run at the same tolerance is
         1.1e-4 off; a round-off change of the link forces' rotation moved it to 4.5e-6
         against 2.4e-4, after one refinement: README, "The Bullet twin"); errors below
         1e-5 (a tenth of compare's "agree") need no estimate */
      UL_CHECK(actual <= 5.0 * fmax(b.error_estimate[k], 1e-5));
    }
    o.extrapolate = 0;
    const ulResult one = twin_run(&p, &o, &info);
    UL_CHECK(info.runs == 1 && isnan(one.error_estimate[0]));
    if (runs == 2) UL_CHECK(one.metrics.speed == b.metrics.speed); /* the same run */
  }
}

/* ---- failures ------------------------------------------------------------------------ */

/* A blow-up is UL_ERR_NUMERIC with a message naming bullet.dt: a stiff joint with a
 * coarse step and the springs kept explicit (test option; dt w ~ 120 > 2) diverges
 * within a few steps. At its defaults the twin makes such springs rows (backward
 * Euler: 4 h w > 1 at the automatic step) and the run completes. */
static void test_blowup(void) {
  ulParams p = ul_params_default();
  for (int j = 0; j < UL_MAX_JOINTS; ++j) p.stiffness[j] = 1e6;
  p.t_end = 1.0;
  ulbOptions o = ulb_options_default();
  o.dt = 2e-3;
  o.extrapolate = 0;
  o.test_explicit_springs = 1;
  ulResult r;
  char err[512] = "";
  const ulStatus st = ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err);
  printf("    %s: %s\n", ul_status_str(st), err);
  UL_CHECK(st == UL_ERR_NUMERIC);
  UL_CHECK(strstr(err, "bullet.dt") != NULL);
  /* at the defaults the springs are implicit and the run completes */
  o = ulb_options_default();
  ulbInfo info;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, &info, err, sizeof err) == UL_OK);
  printf("    defaults for k = 1e6 N m/rad: dt %.3g s, springs %s\n", info.dt,
         info.spring_implicit ? "implicit" : "explicit");
  UL_CHECK(info.spring_implicit == 1);
}

static void test_errors(void) {
  ulParams p = ul_params_default();
  ulbOptions o = ulb_options_default();
  ulResult r;
  char err[512] = "";
  /* contact friction needs a normal load */
  p.env = UL_ENV_VISCOUS;
  o.friction = ULB_FRICTION_CONTACT;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "contact") != NULL);
  /* the core stepper takes the normal loads from the weights, not from ground contact */
  p = ul_params_default();
  o = ulb_options_default();
  o.friction = ULB_FRICTION_CONTACT;
  o.normal_load = ULB_LOAD_GROUND;
  o.stepper = ULB_STEPPER_CORE;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "bullet.stepper = core") != NULL);
  /* bad step */
  p = ul_params_default();
  o = ulb_options_default();
  o.dt = -1.0;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "bullet.dt") != NULL);
  o.dt = NAN;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  /* bad params are caught by ul_params_validate */
  o = ulb_options_default();
  p.mass = -1.0;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "mass") != NULL);
  UL_CHECK(ulb_world_make(&p, &o, err, sizeof err) == NULL);
  /* NULLs */
  UL_CHECK(ulb_run(NULL, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_ARG);
  UL_CHECK(ulb_step(NULL, err, sizeof err) == UL_ERR_ARG);
  ulb_world_free(NULL);
  /* a step budget too small is a numeric failure, not a hang */
  p = ul_params_default();
  p.max_steps = 1000;
  UL_CHECK(ulb_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_NUMERIC);
  UL_CHECK(strstr(err, "max_steps") != NULL);
}

/* Two runs in one process are bit-identical (fixed steps, no wall clock, no pointer
 * order), trajectories included; samples land on the same times as native's. */
static void test_determinism(void) {
  for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
    ulParams p = ul_params_default();
    p.t_end = 1.0;
    ulbOptions o = ulb_options_default();
    o.friction = (ulbFriction)mode;
    ulTrajectory ta, tb, tn;
    ulResult ra, rb, rn;
    char err[512] = "";
    UL_CHECK(ulb_run(&p, &o, &ta, NULL, NULL, &ra, NULL, err, sizeof err) == UL_OK);
    UL_CHECK(ulb_run(&p, &o, &tb, NULL, NULL, &rb, NULL, err, sizeof err) == UL_OK);
    UL_CHECK(ul_run(&p, &tn, NULL, NULL, &rn, err, sizeof err) == UL_OK);
    UL_CHECK(memcmp(&ra.metrics, &rb.metrics, sizeof ra.metrics) == 0);
    UL_CHECK(ta.count == tb.count && ta.count == tn.count);
    if (ta.count == tb.count) {
      UL_CHECK(memcmp(ta.samples, tb.samples, ta.count * sizeof *ta.samples) == 0);
    }
    for (size_t i = 0; i < ta.count && i < tn.count; ++i) UL_CHECK(ta.samples[i].t == tn.samples[i].t);
    ul_trajectory_destroy(&ta);
    ul_trajectory_destroy(&tb);
    ul_trajectory_destroy(&tn);
  }
}

/* The periodic protocol runs with ul_run's semantics: it settles and the metrics of the
 * measured cycles agree with native's like the window protocol's. */
static void test_periodic(void) {
  ulParams p = ul_params_default();
  p.protocol = UL_PROTOCOL_PERIODIC;
  p.periodic_tol = 1e-3;
  const ulResult n = native_run(&p);
  ulbOptions o = ulb_options_default();
  ulbInfo info;
  const ulResult b = twin_run(&p, &o, &info);
  print_row("base_dry periodic", &n.metrics, &b.metrics, &info);
  printf("    cycles run: native %d, twin %d\n", n.cycles_run, b.cycles_run);
  UL_CHECK(b.settled == 1);
  UL_CHECK_NEAR(b.metrics.speed, n.metrics.speed, 0, 0.01);
  UL_CHECK_NEAR(b.metrics.cot, n.metrics.cot, 0, 0.01);
  UL_CHECK_NEAR(b.metrics.power, n.metrics.power, 0, 0.01);
}


/* ---- the parameter box (issue 11) ---------------------------------------------------- */

/* One point of the paper's box: body, gait, environment (tangential / normal coefficient:
 * mu for dry, c in N s/m^2 for viscous, both for hybrid). */
typedef struct BoxPoint {
  char name[32], env[16];
  double L, M, k, b, a, w, tang, norm;
} BoxPoint;

static ulParams box_params(const BoxPoint* bp) {
  ulParams p = ul_params_default();
  p.length = bp->L;
  p.mass = bp->M;
  for (int j = 0; j < UL_MAX_JOINTS; ++j) {
    p.stiffness[j] = bp->k;
    p.damping[j] = bp->b;
  }
  p.amplitude = bp->a;
  p.omega = bp->w;
  p.env = strcmp(bp->env, "viscous") == 0 ? UL_ENV_VISCOUS : strcmp(bp->env, "hybrid") == 0 ? UL_ENV_HYBRID : UL_ENV_DRY;
  p.mu_t = p.c_t = bp->tang;
  p.mu_n = p.c_n = bp->norm;
  return p;
}

/* Worst discrepancies over a set of points: [mode][speed, cot, power], and the cost. */
typedef struct BoxWorst {
  double d[ULB_FRICTION_COUNT][3];
  char at[ULB_FRICTION_COUNT][3][32];
  double cost_max[ULB_FRICTION_COUNT], cost_sum[ULB_FRICTION_COUNT];
  char cost_at[ULB_FRICTION_COUNT][32];
  int n[ULB_FRICTION_COUNT];
} BoxWorst;

/* The twin at its defaults against native on point p: applied mode against the tanh law
 * of the same width, contact mode (dry, hybrid) against the exact Coulomb law. The
 * discrepancies are relative, near-zero speeds on the scale 1e-3 L f (ulb_rel_size: the
 * speed against max(|v|, 1e-3 L f), COT against |COT| max(1, 1e-3 L f / |v|), power
 * against |P|); each must be within tol. Cost: twin wall / native wall (this process,
 * the native run timed as it runs). Prints one line per mode. */
static void box_check(const char* name, const ulParams* p0, double tol, BoxWorst* worst) {
  for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
    if (mode == ULB_FRICTION_CONTACT && p0->env == UL_ENV_VISCOUS) continue;
    ulParams pn = *p0;
    pn.friction_law = mode == ULB_FRICTION_CONTACT ? UL_FRICTION_COULOMB : UL_FRICTION_TANH;
    const double t0 = now_s();
    const ulResult n = native_run(&pn);
    const double wall_n = now_s() - t0;
    ulbOptions o = ulb_options_default();
    o.friction = (ulbFriction)mode;
    /* UL_BULLET_TOL=x: the sample at another bullet.tol (studies only) */
    if (getenv("UL_BULLET_TOL")) o.tol = atof(getenv("UL_BULLET_TOL"));
    /* UL_BULLET_STEPPER=bullet|core: that stepper in both modes (studies only) */
    if (getenv("UL_BULLET_STEPPER")) {
      o.stepper = strcmp(getenv("UL_BULLET_STEPPER"), "core") == 0 ? ULB_STEPPER_CORE : ULB_STEPPER_BULLET;
    }
    ulbInfo info;
    const double t1 = now_s();
    const ulResult b = twin_run(p0, &o, &info);
    const double wall_b = now_s() - t1;
    const double got[3] = {b.metrics.speed, b.metrics.cot, b.metrics.power};
    const double want[3] = {n.metrics.speed, n.metrics.cot, n.metrics.power};
    double d[3];
    for (int k = 0; k < 3; ++k) d[k] = ulb_rel_size(p0, &n.metrics, k, got[k] - want[k]);
    const double cost = wall_b / fmax(wall_n, 1e-6);
    printf("    %-10s %-7s %-7s speed %.1e  cot %.1e  power %.1e  est %.0e/%.0e/%.0e  v %+.2e m/s  "
           "dt %.2e s x%d  wall %.2f s / %.3f s = %.1fx\n",
           name, ulb_friction_name((ulbFriction)mode), ul_env_name(p0->env), d[0], d[1], d[2],
           b.error_estimate[0], b.error_estimate[1], b.error_estimate[2], n.metrics.speed, info.dt, info.runs,
           wall_b, wall_n, cost);
    fflush(stdout);
    for (int k = 0; k < 3; ++k) {
      UL_CHECK(d[k] <= tol);
      if (worst && d[k] > worst->d[mode][k]) {
        worst->d[mode][k] = d[k];
        snprintf(worst->at[mode][k], sizeof worst->at[mode][k], "%.31s", name);
      }
    }
    if (worst) {
      if (cost > worst->cost_max[mode]) {
        worst->cost_max[mode] = cost;
        snprintf(worst->cost_at[mode], sizeof worst->cost_at[mode], "%.31s", name);
      }
      worst->cost_sum[mode] += cost;
      worst->n[mode]++;
    }
  }
}

static void box_summary(const BoxWorst* w) {
  static const char* const kMetric[3] = {"speed", "cot", "power"};
  for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
    if (!w->n[mode]) continue;
    for (int k = 0; k < 3; ++k) {
      printf("    worst %-7s %-5s %.2e (%s)\n", ulb_friction_name((ulbFriction)mode), kMetric[k], w->d[mode][k],
             w->at[mode][k]);
    }
    printf("    cost  %-7s twin/native wall: mean %.1fx, worst %.1fx (%s), %d runs\n",
           ulb_friction_name((ulbFriction)mode), w->cost_sum[mode] / w->n[mode], w->cost_max[mode],
           w->cost_at[mode], w->n[mode]);
  }
}

/* Reads tests/bullet/box_points.txt (written by box_points.py): up to max points. */
static int box_points_load(BoxPoint* pts, int max) {
  char path[512];
  snprintf(path, sizeof path, "%s/box_points.txt", UL_BULLET_TEST_DIR);
  /* UL_BULLET_BOX_POINTS=FILE: another sample (studies) */
  if (getenv("UL_BULLET_BOX_POINTS")) snprintf(path, sizeof path, "%s", getenv("UL_BULLET_BOX_POINTS"));
  FILE* f = fopen(path, "r");
  UL_CHECK(f != NULL);
  if (!f) return 0;
  char line[512];
  int n = 0;
  while (n < max && fgets(line, sizeof line, f)) {
    if (line[0] == '#' || line[0] == '\n') continue;
    BoxPoint* bp = &pts[n];
    if (sscanf(line, "%31s %15s %lf %lf %lf %lf %lf %lf %lf %lf", bp->name, bp->env, &bp->L, &bp->M, &bp->k,
               &bp->b, &bp->a, &bp->w, &bp->tang, &bp->norm) == 10) {
      ++n;
    }
  }
  fclose(f);
  return n;
}

/* The seeded box sample (24 points, every environment, both modes where they apply):
 * every point within 0.25% (issue 11); the worst case per mode and metric and the cost
 * are printed (README's table comes from here). Slow: `test_bullet box_sample`. */
static void test_box_sample(void) {
  BoxPoint pts[64];
  const int n = box_points_load(pts, 64);
  UL_CHECK(n >= (getenv("UL_BULLET_BOX_POINTS") ? 1 : 24));
  BoxWorst w;
  memset(&w, 0, sizeof w);
  for (int i = 0; i < n; ++i) {
    const ulParams p = box_params(&pts[i]);
    box_check(pts[i].name, &p, 0.0025, &w);
  }
  box_summary(&w);
}

/* The default suite's share of the sample: three of its cheaper points, one per
 * environment (viscous box04, hybrid box08, dry box15), both modes where they apply. */
static void test_box_small(void) {
  BoxPoint pts[64];
  const int n = box_points_load(pts, 64);
  static const char* const kPick[3] = {"box04", "box08", "box15"};
  int found = 0;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (strcmp(pts[i].name, kPick[k]) != 0) continue;
      const ulParams p = box_params(&pts[i]);
      box_check(pts[i].name, &p, 0.0025, NULL);
      found++;
    }
  }
  UL_CHECK(found == 3);
}

/* The three points measured in issue 11 (dry; before: applied -9.7% speed at the first,
 * from explicit friction that chatters), as named regressions, both modes. */
static void issue_point(const char* name, double L, double M, double k, double b, double a, double w, double mu_t,
                        double mu_n) {
  const BoxPoint bp = {"", "dry", L, M, k, b, a, w, mu_t, mu_n};
  const ulParams p = box_params(&bp);
  box_check(name, &p, 0.0025, NULL);
}
static void test_issue_heavy_slow(void) { issue_point("heavy_slow", 0.286, 10.222, 4, 0, 0.189, 1.855, 0.3, 3); }
static void test_issue_long_stiff(void) { issue_point("long_stiff", 1, 12, 8, 0.5, 10 * UL_PI / 180, UL_PI, 0.07, 3); }
static void test_issue_low_aniso(void) { issue_point("low_aniso", 0.906, 0.842, 4, 0.3, 0.408, 3.69, 0.75, 3); }

/* ---- the light filament (issue 11) --------------------------------------------------- */

/* scenes/light_filament.ini (N = 32, M = 1 g, k = 37.7 N m/rad, b = 0, viscous): at the
 * automatic step the joint springs are rows (h sqrt(k / J) ~ 240) and the explicit part
 * -k q0 of each spring puts free velocities of ~600 L omega into the rows; the exact
 * solve used to stall at 1.1e-13 against its 1e-13, fall back to Gauss-Seidel sweeps,
 * and diverge (energy balance lost at t = 0.04 s). One world per level step of the
 * first refinement (the finest default step h and its 2h, 4h), over [0, 1] s: every
 * step solved exactly (no fallback), and the ledger's residual that of a first-order
 * scheme (measured 7.9e-3, 1.6e-2, 3.1e-2: over the first second, the backward-Euler
 * springs damp the joint modes the start from rest excites), not of a diverging one
 * (the runner gives up at 5e-2 of the energy scale). */
static void test_light_filament_solve(void) {
  ulsScene sc = load_scene("light_filament");
  ulParams p = sc.params;
  p.t_end = 1.0;
  const double h = ulb_dt_default(&p);
  double res[3] = {0.0, 0.0, 0.0};
  for (int lv = 0; lv < 3; ++lv) {
    ulbOptions o = scene_options(&sc);
    o.dt = h * (double)(1 << lv);
    ulMetrics m;
    ulbWorld* w = world_span(&p, &o, &m);
    if (!w) continue;
    ulbInfo info;
    ulb_world_info(w, &info);
    printf("    dt %.4g s: %ld steps, %ld fallbacks, springs %s, residual %.2e\n", o.dt, info.steps,
           info.fallbacks, info.spring_implicit ? "implicit" : "explicit", m.residual);
    UL_CHECK(info.spring_implicit == 1);
    UL_CHECK(info.fallbacks == 0);
    res[lv] = m.residual;
    ulb_world_free(w);
  }
  UL_CHECK(res[0] < 0.01);
  for (int lv = 1; lv < 3; ++lv) UL_CHECK(res[lv] > 1.5 * res[lv - 1] && res[lv] < 2.5 * res[lv - 1]);
}

/* The light filament over the scene's window, against native, with Bullet's step and with
 * core (the default): within 0.25% on speed, COT and power like the reference scenes
 * (measured: Bullet's step 0.013%, 0.0077%, 0.0049%; core 1.5e-6, 1.6e-6, 2.6e-8), within
 * 4x the twin's own estimate. Bullet's step wastes no level: the first three runs (h =
 * period / 512, 2h, 4h) meet tol, no retry, no refinement. core runs ROS34PW2 with the
 * native model's W, a run and its check. */
static void test_light_filament(void) {
  ulsScene sc = load_scene("light_filament");
  const ulResult n = native_run(&sc.params);
  ulbOptions o = scene_options(&sc);
  ulbInfo info;
  {
    const ulResult b = twin_run(&sc.params, &o, &info);
    print_row("light_filament (core)", &n.metrics, &b.metrics, &info);
    const double got[3] = {b.metrics.speed, b.metrics.cot, b.metrics.power};
    const double want[3] = {n.metrics.speed, n.metrics.cot, n.metrics.power};
    for (int k = 0; k < 3; ++k) {
      UL_CHECK_NEAR(got[k], want[k], 0, 0.0025);
      UL_CHECK(fabs(rel(got[k], want[k])) < fmax(4.0 * b.error_estimate[k], 5e-4));
    }
    UL_CHECK(info.stepper == ULB_STEPPER_CORE && info.method == UL_INTEGRATOR_ROS34PW2 && info.runs == 2);
  }
  o.stepper = ULB_STEPPER_BULLET;
  const double t0 = now_s();
  const ulResult b = twin_run(&sc.params, &o, &info);
  const double wall = now_s() - t0;
  print_row("light_filament", &n.metrics, &b.metrics, &info);
  printf("    %-28s error estimate speed %.1e  cot %.1e  power %.1e  (%d runs, %ld steps, %.1f s)\n", "",
         b.error_estimate[0], b.error_estimate[1], b.error_estimate[2], info.runs, info.steps, wall);
  UL_CHECK_NEAR(b.metrics.speed, n.metrics.speed, 0, 0.0025);
  UL_CHECK_NEAR(b.metrics.cot, n.metrics.cot, 0, 0.0025);
  UL_CHECK_NEAR(b.metrics.power, n.metrics.power, 0, 0.0025);
  UL_CHECK(fabs(rel(b.metrics.speed, n.metrics.speed)) < fmax(4.0 * b.error_estimate[0], 5e-4));
  UL_CHECK(fabs(rel(b.metrics.cot, n.metrics.cot)) < fmax(4.0 * b.error_estimate[1], 5e-4));
  UL_CHECK(fabs(rel(b.metrics.power, n.metrics.power)) < fmax(4.0 * b.error_estimate[2], 5e-4));
  UL_CHECK(info.runs == 3);
  UL_CHECK(info.dt == ulb_dt_default(&sc.params));
  UL_CHECK(info.fallbacks == 0);
  UL_CHECK(b.start.t == n.start.t && b.end.t == n.end.t);
}

/* ---- explicit studies ---------------------------------------------------------------- */

/* The dt study of the scheme: one level (no step doubling) at h = period / 128 ...
 * period / 2048 on the three reference scenes (applied mode against native tanh, contact
 * mode against native Coulomb): the relative discrepancy of speed, COT, power, the
 * observed order of the largest from the last three levels, and the discrepancy of the
 * Richardson extrapolation 2 run(h) - run(2h) of each pair; then the twin at its
 * defaults (automatic step, step doubling) with its wall time. Checks that the
 * discrepancy of one level at the finest step is below that at the coarsest, and the
 * defaults within 0.25%. */
static void test_dt_study(void) {
  const char* names[3] = {"base_dry", "base_viscous", "corn_snake"};
  const int per[5] = {128, 256, 512, 1024, 2048};
  printf("    %-13s %-8s %-10s %-11s %-11s %-11s %-11s %s\n", "scene", "friction", "h [s]", "d speed", "d cot",
         "d power", "R(h) max|d|", "wall [s]");
  for (int s = 0; s < 3; ++s) {
    Ref* r = ref(names[s]);
    for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
      if (mode == ULB_FRICTION_CONTACT && r->sc.params.env == UL_ENV_VISCOUS) continue;
      const ulMetrics* n = mode == ULB_FRICTION_CONTACT ? &r->native.metrics : &r->native_tanh.metrics;
      double first = 0.0, last = 0.0, dm[5] = {0}, prev[3] = {0};
      const double period = 2.0 * UL_PI / r->sc.params.omega;
      for (int i = 0; i < 5; ++i) {
        ulbOptions o = scene_options(&r->sc);
        o.friction = (ulbFriction)mode;
        o.dt = period / per[i];
        o.extrapolate = 0;
        ulbInfo info;
        const ulResult b = twin_run(&r->sc.params, &o, &info);
        const double v[3] = {b.metrics.speed, b.metrics.cot, b.metrics.power};
        const double d[3] = {rel(v[0], n->speed), rel(v[1], n->cot), rel(v[2], n->power)};
        double rx = NAN;
        if (i > 0) {
          rx = fmax(fabs(rel(2.0 * v[0] - prev[0], n->speed)),
                    fmax(fabs(rel(2.0 * v[1] - prev[1], n->cot)), fabs(rel(2.0 * v[2] - prev[2], n->power))));
        }
        printf("    %-13s %-8s %-10.3g %+.3e %+.3e %+.3e %.3e   %.2f\n", names[s], ulb_friction_name(o.friction),
               o.dt, d[0], d[1], d[2], rx, info.wall_time);
        fflush(stdout);
        for (int k = 0; k < 3; ++k) prev[k] = v[k];
        dm[i] = fmax(fabs(d[0]), fmax(fabs(d[1]), fabs(d[2])));
        if (i == 0) first = dm[i];
        last = dm[i];
      }
      const double order = log2(fabs(dm[2] - dm[3]) / fabs(dm[3] - dm[4]));
      ulbOptions o = scene_options(&r->sc);
      o.friction = (ulbFriction)mode;
      ulbInfo info;
      const ulResult b = twin_run(&r->sc.params, &o, &info);
      const double d[3] = {rel(b.metrics.speed, n->speed), rel(b.metrics.cot, n->cot),
                           rel(b.metrics.power, n->power)};
      printf("    %-13s %-8s observed order %.2f; defaults: h %.3g s x%d runs %+.3e %+.3e %+.3e  est %.1e  "
             "wall %.2f s (native %.3f s)\n",
             names[s], ulb_friction_name(o.friction), order, info.dt, info.runs, d[0], d[1], d[2],
             fmax(b.error_estimate[0], fmax(b.error_estimate[1], b.error_estimate[2])), info.wall_time,
             r->native_wall);
      UL_CHECK(last < first);
      for (int k = 0; k < 3; ++k) UL_CHECK(fabs(d[k]) < 0.0025);
    }
  }
}

/* Wall time per simulated second, Bullet (applied, contact) vs native, on the same
 * scenes and windows (default steps). Timings are of this machine and load. */
static void test_bench(void) {
  const char* names[3] = {"base_dry", "base_viscous", "corn_snake"};
  printf("    %-13s %-24s %-24s %-24s\n", "scene", "native [s/s] (steps)", "bullet applied [s/s]",
         "bullet contact [s/s]");
  for (int s = 0; s < 3; ++s) {
    Ref* r = ref(names[s]);
    const double sim = r->sc.params.t_end;
    double wall[2] = {NAN, NAN};
    long steps[2] = {0, 0};
    for (int mode = 0; mode < ULB_FRICTION_COUNT; ++mode) {
      if (mode == ULB_FRICTION_CONTACT && r->sc.params.env == UL_ENV_VISCOUS) continue;
      ulbOptions o = scene_options(&r->sc);
      o.friction = (ulbFriction)mode;
      ulbInfo info;
      twin_run(&r->sc.params, &o, &info);
      wall[mode] = info.wall_time / sim;
      steps[mode] = info.steps;
    }
    /* native timed again (the cached run was the first, cold) */
    const double t0 = now_s();
    const ulResult n = native_run(&r->sc.params);
    const double wn = (now_s() - t0) / sim;
    printf("    %-13s %.4f (%8ld)        %.4f (%7ld)        %.4f (%7ld)\n", names[s], wn, n.stats.steps,
           wall[0], steps[0], wall[1], steps[1]);
  }
}

int main(int argc, char** argv) {
  char why[256] = "";
  if (!ulb_available(why, sizeof why)) {
    printf("skip: %s\n", why);
    return UL_TEST_SKIP;
  }
  printf("twin: %s\n", why);
  ul_test_init(argc, argv);
  UL_RUN(test_frames);
  UL_RUN(test_drive);
  UL_RUN(test_errors);
  UL_RUN(test_blowup);
  UL_RUN(test_probe_applied);
  UL_RUN(test_probe_contact);
  UL_RUN(test_probe_stiction);
  UL_RUN(test_mirror);
  UL_RUN(test_determinism);
  UL_RUN(test_energy_balance);
  UL_RUN(test_agreement_base_dry);
  UL_RUN(test_agreement_base_viscous);
  UL_RUN(test_agreement_corn_snake);
  UL_RUN(test_contact_base_dry);
  UL_RUN(test_dt_shrinks);
  UL_RUN(test_sensitivity);
  UL_RUN(test_issue_heavy_slow);
  UL_RUN(test_issue_long_stiff);
  UL_RUN(test_issue_low_aniso);
  UL_RUN(test_box_small);
  UL_RUN(test_stepper_auto);
  UL_RUN(test_core_dynamics);
  UL_RUN(test_core_estimate);
  UL_RUN(test_light_filament_solve);
  UL_RUN(test_light_filament);
  UL_RUN_EXPLICIT(test_box_sample);
  UL_RUN_EXPLICIT(test_contact_full_base_dry);
  UL_RUN_EXPLICIT(test_contact_full_corn_snake);
  UL_RUN_EXPLICIT(test_periodic);
  UL_RUN_EXPLICIT(test_dt_study);
  UL_RUN_EXPLICIT(test_bench);
  return ul_test_finish();
}
