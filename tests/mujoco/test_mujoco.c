/* Tests of the MuJoCo engine (src/mujoco/): the same body as the native model in
 * MuJoCo 2.2.2, run on the same parsed scenes.
 *
 * Every comparison is against the native model with the law the engine's descriptor
 * names (native_law: the tanh law, same width, for forces applied explicitly; the exact
 * Coulomb law for MuJoCo's frictionloss). Speeds near zero are compared on a scale:
 * |d speed| / max(|speed|, 1e-3 L f), and COT's relative difference is weighted by
 * min(1, |D| / D_floor) with D_floor = 1e-3 L f dt (COT = Ed / (M D) is as sensitive as
 * D itself: this is D's own scaled difference).
 *
 * Default suite (label mujoco; three ctest entries, by group):
 *   unit_frames     the initial pose and velocities in MuJoCo's frames = native's (both models)
 *   unit_drive      link N lands on ul_drive() at the end of every step (every integrator)
 *   unit_integrators  Euler and implicit at their default steps on the base cases
 *   unit_energy_balance  the engine's own ledger closes (stated residuals)
 *   unit_mirror     a -> -a mirrors the run
 *   unit_sensitivity  the 0.25% gate is not vacuous: mu_n x 1.02 moves the metrics past it
 *   unit_threads    runs on four threads at once are bit-identical to serial runs
 *   unit_quiet      MuJoCo's warnings and errors become messages: nothing printed, no log file
 *   unit_blowup, unit_errors  numeric failure and bad options: the right status and message
 *   unit_determinism  two runs are bit-identical, trajectories included
 *   scene_*         speed, COT and power within 0.25% of native on every shipped scene
 *                   (scenes/ *.ini, default step and integrator; full windows except
 *                   base_dry [0, 4] s and C. elegans [0, 2] s, whose full windows are slow)
 *   fl_dry_scenes   MuJoCo's own dry friction within 0.25% of the exact Coulomb law (dry scenes)
 * Explicit only (labels slow / bench; run as `test_mujoco NAME`):
 *   full_windows    base_dry and the C. elegans scenes over their full windows
 *   box_sample      a seeded sample of the paper's parameter box, dry and viscous
 *   periodic        the periodic protocol in both engines
 *   dt_study        the convergence study behind the default steps (order, Richardson)
 *   mjfriction_study  the dry-friction experiment's dt sequence against both native laws
 *   bench           wall time per simulated second, MuJoCo vs native vs Bullet, same scenes
 *   steps           the default steps on the shipped scenes and the box sample
 * Environment overrides for studies by hand: ULM_DT, ULM_INTEGRATOR, ULM_BOX_POINTS,
 * ULM_BOX_FIRST, ULM_T_END.
 *
 * Built without MuJoCo, the program exits 77 (skip).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "mujoco_testing.h"
#include "ul/core.h"
#include "ul/engine.h"
#include "ul/mujoco.h"
#include "ul/scene.h"
#include "ul_test.h"

/* Runs a test only when named explicitly on the command line (slow studies). */
#define UL_RUN_EXPLICIT(test)                                                   \
  do {                                                                          \
    const char* f_ = ul_test_state_()->filter;                                  \
    if (f_ && strstr(#test, f_)) ul_test_run_(#test, test);                     \
  } while (0)

/* The gate on speed, COT and power against native. */
#define TOL 0.0025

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

/* Overrides of the engine's options from the environment, for studies by hand:
 * ULM_DT (s), ULM_INTEGRATOR (euler, rk4, implicit). */
static ulmOptions options_env(ulmOptions o) {
  const char* dt = getenv("ULM_DT");
  const char* in = getenv("ULM_INTEGRATOR");
  if (dt) o.dt = atof(dt);
  for (int i = 0; in && i < ULM_INTEGRATOR_COUNT; ++i) {
    if (strcmp(in, ulm_integrator_name((ulmIntegrator)i)) == 0) o.integrator = (ulmIntegrator)i;
  }
  return o;
}

/* The engine's options from the scene's [mujoco] section: the registry's one conversion. */
static ulmOptions scene_options(const ulsScene* sc) {
  ulmOptions o = ulm_options_default();
  UL_CHECK(uls_scene_engine_options(sc, ule_engine_find("mujoco"), NULL, &o, NULL, 0) == UL_OK);
  return options_env(o);
}

/* The native law the descriptor pairs with these options. */
static ulParams native_params(const ulParams* p, const ulmOptions* o) {
  ulParams q = *p;
  const uleEngine* e = ule_engine_find("mujoco");
  if (e && e->native_law && q.env != UL_ENV_VISCOUS) q.friction_law = e->native_law(o);
  return q;
}

static ulResult native_run(const ulParams* p) {
  ulResult r;
  char err[512] = "";
  const ulStatus st = ul_run(p, NULL, NULL, NULL, &r, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    native run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  return r;
}

static ulResult mj_run(const ulParams* p, const ulmOptions* o, ulmInfo* info) {
  ulResult r;
  ulmInfo inf;
  char err[512] = "";
  const ulStatus st = ulm_run(p, o, NULL, NULL, NULL, &r, &inf, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    mujoco run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  if (info) *info = inf;
  return r;
}

/* Scaled discrepancies of speed, COT and power (see the file comment). */
typedef struct Diff {
  double speed, cot, power, worst;
} Diff;

static Diff diff_of(const ulParams* p, const ulMetrics* n, const ulMetrics* m) {
  Diff d;
  const double f = p->omega / (2.0 * UL_PI);
  const double v_floor = 1e-3 * p->length * f, d_floor = v_floor * n->duration;
  d.speed = (m->speed - n->speed) / fmax(fabs(n->speed), v_floor);
  d.cot = rel(m->cot, n->cot) * fmin(1.0, fabs(n->distance) / d_floor);
  d.power = rel(m->power, n->power);
  d.worst = fmax(fabs(d.speed), fmax(fabs(d.cot), fabs(d.power)));
  return d;
}

static void print_row(const char* label, const Diff* d, const ulMetrics* m, const ulmInfo* info) {
  printf("    %-24s speed %+.3e  cot %+.3e  power %+.3e  (residual %.2e, %s, dt %.3g s, %.2f s)\n",
         label, d->speed, d->cot, d->power, m->residual, info->integrator, info->dt, info->wall_time);
  fflush(stdout);
}

/* ---- the frame mapping ------------------------------------------------------------ */

/* The native initial pose (a heading and a bent body, N = 5) in MuJoCo's frames:
 * MuJoCo's own link centres and tangents match ul_body_points; COM at the origin; the
 * velocities of the link centres are native's (free links at rest, link N rotating at
 * a omega about P_{N-1}); the engine's initial sample and energy equal native's. */
static void test_unit_frames(void) {
  for (int mode = 0; mode < ULM_FRICTION_COUNT; ++mode) {
    ulParams p = ul_params_default();
    p.nlink = 5;
    p.phase = 0.7;
    const double bend[4] = {0.3, -0.2, 0.5, 0.1};
    for (int i = 0; i < 4; ++i) p.init_theta[i] = bend[i];
    ulmOptions o = ulm_options_default();
    o.friction = (ulmFriction)mode;
    if (mode == ULM_FRICTION_FRICTIONLOSS) o.integrator = ULM_INTEGRATOR_EULER;
    char err[512] = "";
    ulmWorld* w = ulm_world_make(&p, &o, err, sizeof err);
    UL_CHECK(w != NULL);
    if (!w) {
      fprintf(stderr, "    %s\n", err);
      return;
    }
    ulSim* sim = ul_sim_make(&p, err, sizeof err);
    UL_CHECK(sim != NULL);
    ulSample sn, sm;
    ul_sim_sample(sim, &sn);
    ulm_get_sample(w, &sm);
    double pts[UL_MAX_LINKS + 1][2], c[UL_MAX_LINKS][2], t[UL_MAX_LINKS][2];
    ul_body_points(&p, sn.u, sn.theta, pts);
    ulm_testing_link_frames(w, c, t);
    const double l = p.length / p.nlink;
    for (int i = 0; i < p.nlink; ++i) {
      UL_CHECK_NEAR(c[i][0], 0.5 * (pts[i][0] + pts[i + 1][0]), 1e-14, 0);
      UL_CHECK_NEAR(c[i][1], 0.5 * (pts[i][1] + pts[i + 1][1]), 1e-14, 0);
      UL_CHECK_NEAR(t[i][0], (pts[i + 1][0] - pts[i][0]) / l, 1e-14, 0);
      UL_CHECK_NEAR(t[i][1], (pts[i + 1][1] - pts[i][1]) / l, 1e-14, 0);
      UL_CHECK_NEAR(sm.theta[i], sn.theta[i], 1e-15, 0);
      /* velocities: links 1..N-1 at rest, link N about P_{N-1} at a omega */
      double v[3];
      ulm_testing_link_velocity(w, i, v);
      const double wn = (i == p.nlink - 1) ? p.amplitude * p.omega : 0.0;
      UL_CHECK_NEAR(v[2], wn, 1e-14, 0);
      UL_CHECK_NEAR(v[0], -0.5 * l * wn * sin(sn.theta[i]), 1e-14, 0);
      UL_CHECK_NEAR(v[1], 0.5 * l * wn * cos(sn.theta[i]), 1e-14, 0);
    }
    UL_CHECK_NEAR(sm.u[0], sn.u[0], 1e-14, 0);
    UL_CHECK_NEAR(sm.u[1], sn.u[1], 1e-14, 0);
    UL_CHECK_NEAR(sm.com[0], 0.0, 1e-14, 0);
    UL_CHECK_NEAR(sm.com[1], 0.0, 1e-14, 0);
    /* MuJoCo's kinetic + elastic energy (mj_energyPos / mj_energyVel) = the native U */
    UL_CHECK_NEAR(sm.energy, sn.energy, 0, 1e-12);
    UL_CHECK(sm.work == 0.0 && sm.diss_friction == 0.0 && sm.diss_damping == 0.0);
    /* the model: body units, no gravity, no contacts; springs and dampers MuJoCo's own */
    char xml[16384];
    UL_CHECK(ulm_testing_mjcf(&p, &o, xml, sizeof xml) == UL_OK);
    UL_CHECK(strstr(xml, "stiffness=") && strstr(xml, "damping="));
    UL_CHECK(strstr(xml, "gravity=\"0 0 0\"") && strstr(xml, "contact=\"disable\""));
    if (mode == ULM_FRICTION_APPLIED) {
      UL_CHECK(strstr(xml, "<motor") != NULL && strstr(xml, "frictionloss") == NULL);
    } else {
      UL_CHECK(strstr(xml, "frictionloss=") && strstr(xml, "<connect") && strstr(xml, "<fixed"));
    }
    ul_sim_free(sim);
    ulm_world_free(w);
  }
}

/* ---- the drive -------------------------------------------------------------------- */

/* Link N is on theta_N(t) at every step end, for every integrator: RK4's stages carry
 * the exact acceleration (its own error, before the landing impulse, ~1e-15 rad);
 * Euler's and implicit's landing impulse absorbs their O(h^2) miss. */
static void test_unit_drive(void) {
  for (int in = 0; in <= ULM_INTEGRATOR_COUNT; ++in) {
    ulParams p = ul_params_default();
    ulmOptions o = ulm_options_default();
    const int fl = (in == ULM_INTEGRATOR_COUNT); /* last: the frictionloss model */
    o.integrator = fl ? ULM_INTEGRATOR_EULER : (ulmIntegrator)in;
    o.friction = fl ? ULM_FRICTION_FRICTIONLOSS : ULM_FRICTION_APPLIED;
    char err[512] = "";
    ulmWorld* w = ulm_world_make(&p, &o, err, sizeof err);
    UL_CHECK(w != NULL);
    if (!w) return;
    for (int k = 1; k <= 8; ++k) {
      const double tk = 0.1 * k;
      UL_CHECK(ulm_world_advance(w, tk, err, sizeof err) == UL_OK);
      ulSample s;
      ulm_get_sample(w, &s);
      double th;
      ul_drive(&p, tk, &th, NULL, NULL);
      UL_CHECK_NEAR(s.t, tk, 1e-15, 0);
      if (fl) {
        UL_CHECK_NEAR(s.theta[p.nlink - 1], th, 1e-8, 0); /* a deadbeat joint equality */
      } else {
        UL_CHECK(s.theta[p.nlink - 1] == th);
      }
    }
    ulmInfo info;
    ulm_world_info(w, &info);
    printf("    %-8s %-12s: miss %.2e rad over %ld steps\n", info.integrator, info.friction,
           info.tracking_error, info.steps);
    UL_CHECK(info.tracking_error < (in == ULM_INTEGRATOR_RK4 ? 1e-12 : fl ? 1e-8 : 1e-6));
    UL_CHECK(strcmp(info.version, "2.2.2") == 0);
    ulm_world_free(w);
  }
}

/* ---- agreement with native ------------------------------------------------------------- */

/* One scene at the default step and integrator against native (the descriptor's law);
 * t_end > 0 shortens the window. Returns the scaled discrepancies. */
static Diff scene_agreement(const char* name, double t_end) {
  ulsScene sc = load_scene(name);
  if (t_end > 0.0) {
    sc.params.t_end = t_end;
    if (sc.params.t_start >= t_end) sc.params.t_start = 0.0;
  }
  const ulmOptions o = scene_options(&sc);
  const ulParams pn = native_params(&sc.params, &o);
  const ulResult n = native_run(&pn);
  ulmInfo info;
  const ulResult m = mj_run(&sc.params, &o, &info);
  const Diff d = diff_of(&sc.params, &n.metrics, &m.metrics);
  print_row(name, &d, &m.metrics, &info);
  UL_CHECK(fabs(d.speed) <= TOL);
  UL_CHECK(fabs(d.cot) <= TOL);
  UL_CHECK(fabs(d.power) <= TOL);
  UL_CHECK(m.metrics.mode == n.metrics.mode || fabs(n.metrics.speed) < 1e-3 * sc.params.length);
  UL_CHECK(m.metrics.residual < 1e-4);
  UL_CHECK(m.start.t == n.start.t && m.end.t == n.end.t);
  return d;
}

/* base_dry over [0, 4] s here (RK4 at its friction-limited step, 8.5e-6 s: the full
 * window takes ~20 s of CPU, in full_windows) */
static void test_scene_base_dry(void) { scene_agreement("base_dry", 4.0); }
static void test_scene_base_viscous(void) { scene_agreement("base_viscous", 0.0); }
static void test_scene_corn_snake(void) { scene_agreement("corn_snake", 0.0); }
static const char* const kCelegans[6] = {"celegans_a", "celegans_b", "celegans_c",
                                         "celegans_d", "celegans_e", "celegans_f"};
static void test_scene_celegans(void) {
  for (int i = 0; i < 6; ++i) scene_agreement(kCelegans[i], 2.0);
}
static void test_full_windows(void) {
  scene_agreement("base_dry", 0.0);
  for (int i = 0; i < 6; ++i) scene_agreement(kCelegans[i], 0.0);
}

/* MuJoCo's own dry friction (frictionloss on link-aligned slides) against the native
 * exact Coulomb law, default step (Euler, 5e-5 s): first order in dt (frictionloss_study),
 * measured ~0.04% on base_dry, within the same 0.25% gate. */
static void frictionloss_agreement(const char* name) {
  ulsScene sc = load_scene(name);
  ulmOptions o = scene_options(&sc);
  o.friction = ULM_FRICTION_FRICTIONLOSS;
  o.integrator = ULM_INTEGRATOR_EULER;
  const ulParams pn = native_params(&sc.params, &o);
  UL_CHECK(pn.friction_law == UL_FRICTION_COULOMB);
  const ulResult n = native_run(&pn);
  ulmInfo info;
  const ulResult m = mj_run(&sc.params, &o, &info);
  const Diff d = diff_of(&sc.params, &n.metrics, &m.metrics);
  char label[64];
  snprintf(label, sizeof label, "%s frictionloss", name);
  print_row(label, &d, &m.metrics, &info);
  UL_CHECK(d.worst <= TOL);
  UL_CHECK(m.metrics.residual < 1e-4);
  UL_CHECK(strcmp(info.friction, "frictionloss") == 0);
}
static void test_fl_dry_scenes(void) {
  frictionloss_agreement("base_dry");
  frictionloss_agreement("corn_snake");
}

/* Euler and implicit at their default steps on the base cases: first order, within the
 * gate here (they are not on near-zero speeds: box_sample uses RK4, see README). */
static void test_unit_integrators(void) {
  const char* names[2] = {"base_dry", "base_viscous"};
  for (int s = 0; s < 2; ++s) {
    ulsScene sc = load_scene(names[s]);
    for (int in = 0; in < ULM_INTEGRATOR_COUNT; ++in) {
      if (in == ULM_INTEGRATOR_RK4) continue; /* the scene_ tests */
      ulmOptions o = ulm_options_default();
      o.integrator = (ulmIntegrator)in;
      const ulParams pn = native_params(&sc.params, &o);
      const ulResult n = native_run(&pn);
      ulmInfo info;
      const ulResult m = mj_run(&sc.params, &o, &info);
      const Diff d = diff_of(&sc.params, &n.metrics, &m.metrics);
      print_row(names[s], &d, &m.metrics, &info);
      UL_CHECK(d.worst <= TOL);
      UL_CHECK(m.metrics.residual < 1e-4);
    }
  }
}

/* The ledger (actuator work, friction and damper dissipation from MuJoCo's forces and
 * velocities; U from mj_energyPos / mj_energyVel) closes: RK4 sums the stage powers with
 * the Runge-Kutta weights (fourth order: residual ~8e-7 viscous at dt = 1 ms, ~2e-10 dry);
 * Euler and implicit are first order (~1e-6 at 5e-5 s). Over [0, 2] s. */
static void test_unit_energy_balance(void) {
  for (int env = 0; env < 2; ++env) {
    for (int in = 0; in < ULM_INTEGRATOR_COUNT; ++in) {
      ulParams p = ul_params_default();
      p.env = env ? UL_ENV_VISCOUS : UL_ENV_DRY;
      p.t_end = 2.0;
      ulmOptions o = ulm_options_default();
      o.integrator = (ulmIntegrator)in;
      ulmInfo info;
      const ulResult m = mj_run(&p, &o, &info);
      const ulMetrics* x = &m.metrics;
      printf("    %-8s %-8s residual %.2e (W %.6g J, Ed %.6g J, dU %.3g J)\n", ul_env_name(p.env),
             info.integrator, x->residual, x->work, x->dissipated, x->delta_u);
      UL_CHECK(x->residual < (in == ULM_INTEGRATOR_RK4 ? 1e-5 : 3e-5));
      UL_CHECK(x->diss_friction > 0.0 && x->diss_damping > 0.0 && x->work > 0.0);
    }
  }
}

/* a -> -a mirrors the run: same distance along the heading, lateral and angles negated. */
static void test_unit_mirror(void) {
  for (int env = 0; env < 2; ++env) {
    ulParams p = ul_params_default();
    p.env = env ? UL_ENV_VISCOUS : UL_ENV_DRY;
    ulParams q = p;
    q.amplitude = -p.amplitude;
    char err[512] = "";
    ulmWorld* a = ulm_testing_world_make(&p, NULL, 0, err, sizeof err);
    ulmWorld* b = ulm_testing_world_make(&q, NULL, 0, err, sizeof err);
    UL_CHECK(a && b);
    if (a && b) {
      UL_CHECK(ulm_world_advance(a, 1.0, err, sizeof err) == UL_OK);
      UL_CHECK(ulm_world_advance(b, 1.0, err, sizeof err) == UL_OK);
      ulSample sa, sb;
      ulm_get_sample(a, &sa);
      ulm_get_sample(b, &sb);
      printf("    %-8s com (%.9g, %.3g) m vs (%.9g, %.3g) m\n", ul_env_name(p.env), sa.com[0], sa.com[1],
             sb.com[0], sb.com[1]);
      UL_CHECK_NEAR(sa.com[0], sb.com[0], 1e-12, 1e-9);
      UL_CHECK_NEAR(sa.com[1], -sb.com[1], 1e-12, 1e-9);
      for (int i = 0; i < p.nlink; ++i) UL_CHECK_NEAR(sa.theta[i], -sb.theta[i], 1e-11, 0);
      UL_CHECK_NEAR(sa.work, sb.work, 0, 1e-9);
    }
    ulm_world_free(a);
    ulm_world_free(b);
  }
}

/* The 0.25% gate is not vacuous: mu_n x 1.02 in MuJoCo alone (over [0, 4] s) moves the
 * metrics past it. */
static void test_unit_sensitivity(void) {
  ulParams p = ul_params_default();
  p.t_end = 4.0;
  ulmOptions o = ulm_options_default();
  const ulParams pn = native_params(&p, &o);
  const ulResult n = native_run(&pn);
  o.test_scale_mu_n = 1.02;
  ulmInfo info;
  const ulResult m = mj_run(&p, &o, &info);
  const Diff d = diff_of(&p, &n.metrics, &m.metrics);
  print_row("base_dry, mu_n x 1.02", &d, &m.metrics, &info);
  UL_CHECK(d.worst > TOL);
}

/* Runs on two threads at once (the passive and control callbacks and the error handlers
 * are process globals, dispatched per thread) are bit-identical to serial runs. */
typedef struct Job {
  ulParams p;
  ulmOptions o;
  ulResult r;
  ulTrajectory tr;
  ulStatus st;
} Job;

static void* job_run(void* arg) {
  Job* j = (Job*)arg;
  char err[256];
  j->st = ulm_run(&j->p, &j->o, &j->tr, NULL, NULL, &j->r, NULL, err, sizeof err);
  return NULL;
}

static void test_unit_threads(void) {
  Job jobs[4];
  for (int k = 0; k < 4; ++k) {
    memset(&jobs[k], 0, sizeof jobs[k]);
    jobs[k].p = ul_params_default();
    jobs[k].p.env = (k % 2) ? UL_ENV_VISCOUS : UL_ENV_DRY;
    jobs[k].p.t_end = (k % 2) ? 2.0 : 0.5;
    jobs[k].o = ulm_options_default();
    if (k >= 2) { /* the other models: Euler, and frictionloss on dry ground */
      jobs[k].o.integrator = ULM_INTEGRATOR_EULER;
      if (k == 2) jobs[k].o.friction = ULM_FRICTION_FRICTIONLOSS;
    }
    ul_trajectory_init(&jobs[k].tr, jobs[k].p.nlink);
  }
  /* serial references */
  Job ref[4];
  for (int k = 0; k < 4; ++k) {
    ref[k] = jobs[k];
    ul_trajectory_init(&ref[k].tr, ref[k].p.nlink);
    job_run(&ref[k]);
    UL_CHECK(ref[k].st == UL_OK);
  }
  pthread_t th[4];
  for (int k = 0; k < 4; ++k) UL_CHECK(pthread_create(&th[k], NULL, job_run, &jobs[k]) == 0);
  for (int k = 0; k < 4; ++k) pthread_join(th[k], NULL);
  for (int k = 0; k < 4; ++k) {
    UL_CHECK(jobs[k].st == UL_OK);
    UL_CHECK(memcmp(&jobs[k].r.metrics, &ref[k].r.metrics, sizeof ref[k].r.metrics) == 0);
    UL_CHECK(jobs[k].tr.count == ref[k].tr.count && jobs[k].tr.count > 0);
    if (jobs[k].tr.count == ref[k].tr.count) {
      UL_CHECK(memcmp(jobs[k].tr.samples, ref[k].tr.samples, ref[k].tr.count * sizeof(ulSample)) == 0);
    }
    ul_trajectory_destroy(&jobs[k].tr);
    ul_trajectory_destroy(&ref[k].tr);
  }
  printf("    4 runs on 4 threads bit-identical to serial runs\n");
}

/* MuJoCo's warnings (a diverging step: "Nan, Inf or huge value in QACC") come back as a
 * status and a message: nothing on stdout, no MUJOCO_LOG.TXT in the working directory. */
static void test_unit_quiet(void) {
  char dir[] = "/tmp/ulm_quiet_XXXXXX";
  UL_CHECK(mkdtemp(dir) != NULL);
  char cwd[1024];
  UL_CHECK(getcwd(cwd, sizeof cwd) != NULL);
  UL_CHECK(chdir(dir) == 0);
  fflush(stdout);
  const long before = ftell(stdout);
  ulParams p = ul_params_default();
  for (int j = 0; j < UL_MAX_JOINTS; ++j) p.stiffness[j] = 1e8;
  p.t_end = 1.0;
  ulmOptions o = ulm_options_default();
  o.integrator = ULM_INTEGRATOR_EULER;
  o.dt = 1e-3;
  ulResult r;
  char err[512] = "";
  const ulStatus st = ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err);
  fflush(stdout);
  const long after = ftell(stdout);
  FILE* log = fopen("MUJOCO_LOG.TXT", "r");
  UL_CHECK(log == NULL);
  if (log) fclose(log);
  UL_CHECK(chdir(cwd) == 0);
  rmdir(dir);
  printf("    %s: %s\n", ul_status_str(st), err);
  UL_CHECK(st == UL_ERR_NUMERIC);
  UL_CHECK(strstr(err, "mujoco") != NULL);
  UL_CHECK(before < 0 || after == before); /* when stdout is a file: no bytes from MuJoCo */
}

static void test_unit_blowup(void) {
  ulParams p = ul_params_default();
  for (int j = 0; j < UL_MAX_JOINTS; ++j) p.stiffness[j] = 1e6;
  p.t_end = 1.0;
  for (int in = 0; in < ULM_INTEGRATOR_COUNT; ++in) {
    ulmOptions o = ulm_options_default();
    o.integrator = (ulmIntegrator)in;
    o.dt = 2e-3;
    ulResult r;
    char err[512] = "";
    const ulStatus st = ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err);
    printf("    %-8s %s: %s\n", ulm_integrator_name(o.integrator), ul_status_str(st), err);
    UL_CHECK(st == UL_ERR_NUMERIC);
    UL_CHECK(strstr(err, "mujoco.dt") != NULL);
  }
  /* the default step is capped for such a body and runs */
  ulmOptions o = ulm_options_default();
  p.env = UL_ENV_VISCOUS;
  p.t_end = 0.2;
  printf("    default rk4 dt for k = 1e6 N m/rad: %.3g s\n", ulm_dt_default(&p, ULM_INTEGRATOR_RK4));
  UL_CHECK(ulm_dt_default(&p, ULM_INTEGRATOR_RK4) < 2e-5); /* 1 ms for the base body */
  ulResult r;
  char err[512] = "";
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_OK);
}

static void test_unit_errors(void) {
  ulParams p = ul_params_default();
  ulmOptions o = ulm_options_default();
  ulResult r;
  char err[512] = "";
  /* frictionloss replaces dry friction, with Euler */
  p.env = UL_ENV_VISCOUS;
  o.friction = ULM_FRICTION_FRICTIONLOSS;
  o.integrator = ULM_INTEGRATOR_EULER;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "frictionloss") != NULL);
  p = ul_params_default();
  o.integrator = ULM_INTEGRATOR_RK4;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "euler") != NULL);
  /* bad step */
  o = ulm_options_default();
  o.dt = -1.0;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "mujoco.dt") != NULL);
  o.dt = NAN;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  o.dt = 1.0; /* > period / 16 */
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  o = ulm_options_default();
  o.integrator = (ulmIntegrator)7;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  /* the inertialess limit is not a MuJoCo model */
  o = ulm_options_default();
  p.env = UL_ENV_VISCOUS;
  p.inertia = 0;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "inertia") != NULL);
  /* bad params are caught by ul_params_validate */
  p = ul_params_default();
  p.mass = -1.0;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "mass") != NULL);
  UL_CHECK(ulm_world_make(&p, &o, err, sizeof err) == NULL);
  /* NULLs */
  UL_CHECK(ulm_run(NULL, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_ARG);
  UL_CHECK(ulm_world_advance(NULL, 1.0, err, sizeof err) == UL_ERR_ARG);
  ulm_world_free(NULL);
  /* a step budget too small is a numeric failure, not a hang */
  p = ul_params_default();
  p.max_steps = 1000;
  UL_CHECK(ulm_run(&p, &o, NULL, NULL, NULL, &r, NULL, err, sizeof err) == UL_ERR_NUMERIC);
  UL_CHECK(strstr(err, "max_steps") != NULL);
  /* the scene keys through the registry: a bad value fails at load time, with the key */
  const uleEngine* e = ule_engine_find("mujoco");
  UL_CHECK(e && e->step_key && strcmp(e->step_key, "dt") == 0 && e->native_law);
  ulsScene sc;
  UL_CHECK(uls_scene_parse_string("[mujoco]\nintegrator = leapfrog\n", "mem.ini", &sc, err, sizeof err) != UL_OK);
  UL_CHECK(strstr(err, "mujoco") && strstr(err, "integrator"));
}

/* Two runs in one process are bit-identical (fixed steps, no wall clock, no pointer
 * order), trajectories included; samples land on the same times as native's. */
static void test_unit_determinism(void) {
  for (int mode = 0; mode < ULM_FRICTION_COUNT; ++mode) {
    ulParams p = ul_params_default();
    p.t_end = 0.5;
    ulmOptions o = ulm_options_default();
    o.friction = (ulmFriction)mode;
    if (mode == ULM_FRICTION_FRICTIONLOSS) o.integrator = ULM_INTEGRATOR_EULER;
    ulTrajectory ta, tb, tn;
    ul_trajectory_init(&ta, p.nlink);
    ul_trajectory_init(&tb, p.nlink);
    ul_trajectory_init(&tn, p.nlink);
    ulResult ra, rb, rn;
    char err[512] = "";
    UL_CHECK(ulm_run(&p, &o, &ta, NULL, NULL, &ra, NULL, err, sizeof err) == UL_OK);
    UL_CHECK(ulm_run(&p, &o, &tb, NULL, NULL, &rb, NULL, err, sizeof err) == UL_OK);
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

/* The periodic protocol runs with ul_run's semantics: it settles, and the metrics of the
 * measured cycles agree with native's like the window protocol's. */
static void test_periodic(void) {
  for (int env = 0; env < 2; ++env) {
    ulParams p = ul_params_default();
    p.env = env ? UL_ENV_VISCOUS : UL_ENV_DRY;
    p.protocol = UL_PROTOCOL_PERIODIC;
    p.periodic_tol = 1e-3;
    ulmOptions o = ulm_options_default();
    const ulParams pn = native_params(&p, &o);
    const ulResult n = native_run(&pn);
    ulmInfo info;
    const ulResult m = mj_run(&p, &o, &info);
    const Diff d = diff_of(&p, &n.metrics, &m.metrics);
    print_row(env ? "base_viscous periodic" : "base_dry periodic", &d, &m.metrics, &info);
    printf("      cycles run: native %d, mujoco %d\n", n.cycles_run, m.cycles_run);
    UL_CHECK(m.settled == 1);
    UL_CHECK(d.worst <= TOL);
  }
}

/* Wall time per simulated second on the reference scenes (default settings of every
 * engine, through the registry; native also with the tanh law MuJoCo's applied friction
 * is compared with; MuJoCo's frictionloss on the dry scenes). Timings are of this machine
 * and its load. */
static void test_bench(void) {
  const char* names[3] = {"base_dry", "base_viscous", "corn_snake"};
  enum { NCOL = 6 };
  const char* engines[NCOL] = {"native", "native", "bullet", "mujoco", "mujoco", "mujoco"};
  const char* heads[NCOL] = {"native", "native tanh", "bullet", "mujoco rk4", "mujoco euler",
                             "mujoco frictionloss"};
  printf("    wall per simulated second [s/s] (steps)\n    %-13s", "scene");
  for (int k = 0; k < NCOL; ++k) printf(" %-20s", heads[k]);
  printf("\n");
  for (int s = 0; s < 3; ++s) {
    ulsScene sc = load_scene(names[s]);
    printf("    %-13s", names[s]);
    for (int k = 0; k < NCOL; ++k) {
      const uleEngine* e = ule_engine_find(engines[k]);
      char why[256] = "";
      ulParams p = sc.params;
      if (k == 1) p.friction_law = UL_FRICTION_TANH;
      if ((k == 1 || k == 5) && p.env == UL_ENV_VISCOUS) {
        printf(" %-20s", "-");
        continue;
      }
      if (!e || !ule_engine_available(e, why, sizeof why)) {
        printf(" %-20s", "(not available)");
        continue;
      }
      uleOptionsBlock opts;
      char err[512] = "";
      UL_CHECK(uls_scene_engine_options(&sc, e, NULL, &opts, err, sizeof err) == UL_OK);
      ulmOptions* mo = (ulmOptions*)(void*)&opts;
      if (k == 4) mo->integrator = ULM_INTEGRATOR_EULER;
      if (k == 5) {
        mo->integrator = ULM_INTEGRATOR_EULER;
        mo->friction = ULM_FRICTION_FRICTIONLOSS;
      }
      ulResult r;
      uleInfo info;
      memset(&info, 0, sizeof info);
      const double t0 = now_s();
      const ulStatus st = ule_run(e, &p, &opts, NULL, NULL, NULL, &r, &info, err, sizeof err);
      const double wall = now_s() - t0;
      UL_CHECK(st == UL_OK);
      char cell[64];
      snprintf(cell, sizeof cell, "%.4f (%ld)", wall / p.t_end, info.steps ? info.steps : r.stats.steps);
      printf(" %-20s", cell);
      fflush(stdout);
    }
    printf("\n");
  }
}

/* ---- the seeded box sample ------------------------------------------------------------ */

/* splitmix64: a fixed, portable sequence. */
static uint64_t g_rng = 0;
static double uniform(void) {
  uint64_t z = (g_rng += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}
static double log_uniform(double a, double b) { return a * pow(b / a, uniform()); }

/* Point i of the sample (seed 16): L 0.05-1 m, M 0.1-12 kg, k 0.5-8 N m/rad (log
 * uniform), b 0-1 N m s/rad, amplitude 10-40 deg, omega pi/2-8 pi rad/s (log), ratio
 * mu_n/mu_t = c_n/c_t 2-42.8 (log) with mu_t = c_t = 0.07; even points dry, odd viscous.
 * The default window [0, 20] s. */
static ulParams box_point(int i) {
  ulParams p = ul_params_default();
  g_rng = 16u * 1000003u + (uint64_t)i * 7919u;
  p.length = log_uniform(0.05, 1.0);
  p.mass = log_uniform(0.1, 12.0);
  const double k = log_uniform(0.5, 8.0), b = uniform();
  for (int j = 0; j < p.nlink - 1; ++j) {
    p.stiffness[j] = k;
    p.damping[j] = b;
  }
  p.amplitude = (10.0 + 30.0 * uniform()) * UL_PI / 180.0;
  p.omega = log_uniform(0.5 * UL_PI, 8.0 * UL_PI);
  const double ratio = log_uniform(2.0, 42.8);
  p.mu_t = p.c_t = 0.07;
  p.mu_n = p.c_n = 0.07 * ratio;
  p.env = (i % 2 == 0) ? UL_ENV_DRY : UL_ENV_VISCOUS;
  return p;
}

#define BOX_POINTS 24

static void test_box_sample(void) {
  const int npts = getenv("ULM_BOX_POINTS") ? atoi(getenv("ULM_BOX_POINTS")) : BOX_POINTS;
  Diff worst[2] = {{0, 0, 0, 0}, {0, 0, 0, 0}};
  double wall_m = 0.0, wall_n = 0.0, sim = 0.0;
  printf("    %3s %-7s %6s %6s %5s %5s %5s %6s %5s %11s %10s %10s %10s %8s %6s\n", "i", "env", "L",
         "M", "k", "b", "a", "omega", "ratio", "speed", "d speed", "d cot", "d power", "resid",
         "wall");
  const int first = getenv("ULM_BOX_FIRST") ? atoi(getenv("ULM_BOX_FIRST")) : 0;
  for (int i = first; i < npts; ++i) {
    const ulParams p = box_point(i);
    const ulmOptions o = options_env(ulm_options_default());
    const ulParams pn = native_params(&p, &o);
    double t0 = now_s();
    const ulResult n = native_run(&pn);
    wall_n += now_s() - t0;
    ulmInfo info;
    const ulResult m = mj_run(&p, &o, &info);
    wall_m += info.wall_time;
    sim += p.t_end;
    const Diff d = diff_of(&p, &n.metrics, &m.metrics);
    printf("    %3d %-7s %6.3f %6.3f %5.2f %5.2f %5.1f %6.2f %5.1f %+11.4e %+.3e %+.3e %+.3e %.1e %6.2f\n",
           i, ul_env_name(p.env), p.length, p.mass, p.stiffness[0], p.damping[0],
           p.amplitude * 180.0 / UL_PI, p.omega, p.mu_n / p.mu_t, n.metrics.speed, d.speed, d.cot,
           d.power, m.metrics.residual, info.wall_time);
    fflush(stdout);
    Diff* w = &worst[p.env == UL_ENV_DRY ? 0 : 1];
    if (fabs(d.speed) > fabs(w->speed)) w->speed = d.speed;
    if (fabs(d.cot) > fabs(w->cot)) w->cot = d.cot;
    if (fabs(d.power) > fabs(w->power)) w->power = d.power;
    UL_CHECK(d.worst <= TOL);
    UL_CHECK(m.metrics.residual < 1e-4);
  }
  for (int e = 0; e < 2; ++e) {
    printf("    worst %-7s speed %+.3e  cot %+.3e  power %+.3e\n", e ? "viscous" : "dry",
           worst[e].speed, worst[e].cot, worst[e].power);
  }
  printf("    wall per simulated second: mujoco %.4f s, native %.4f s\n", wall_m / sim, wall_n / sim);
}

/* Exploration: every box point with each integrator at its default step (RK4 skipped
 * below ULM_RK4_MIN s). */
static void test_box_by_integrator(void) {
  const int npts = getenv("ULM_BOX_POINTS") ? atoi(getenv("ULM_BOX_POINTS")) : BOX_POINTS;
  const int first = getenv("ULM_BOX_FIRST") ? atoi(getenv("ULM_BOX_FIRST")) : 0;
  const double rk4_min = getenv("ULM_RK4_MIN") ? atof(getenv("ULM_RK4_MIN")) : 2e-6;
  for (int i = first; i < npts; ++i) {
    const ulParams p = box_point(i);
    ulmOptions o = ulm_options_default();
    const ulParams pn = native_params(&p, &o);
    const ulResult n = native_run(&pn);
    printf("    %3d %-7s L %6.3f M %6.3f k %5.2f b %5.2f a %5.1f w %6.2f r %5.1f speed %+11.4e\n", i,
           ul_env_name(p.env), p.length, p.mass, p.stiffness[0], p.damping[0],
           p.amplitude * 180.0 / UL_PI, p.omega, p.mu_n / p.mu_t, n.metrics.speed);
    for (int in = 0; in < ULM_INTEGRATOR_COUNT; ++in) {
      o.integrator = (ulmIntegrator)in;
      o.dt = 0.0;
      if (ulm_dt_default(&p, o.integrator) < rk4_min) {
        printf("      %-8s dt %.3g: skipped\n", ulm_integrator_name(o.integrator), ulm_dt_default(&p, o.integrator));
        continue;
      }
      ulmInfo info;
      const ulResult m = mj_run(&p, &o, &info);
      const Diff d = diff_of(&p, &n.metrics, &m.metrics);
      print_row(ulm_integrator_name(o.integrator), &d, &m.metrics, &info);
    }
  }
}

/* The default steps of every integrator on the shipped scenes and the box sample. */
static void test_steps(void) {
  static const char* const kScenes[9] = {"base_dry", "base_viscous", "corn_snake", "celegans_a",
                                         "celegans_b", "celegans_c", "celegans_d", "celegans_e",
                                         "celegans_f"};
  for (int i = 0; i < 9 + BOX_POINTS; ++i) {
    ulParams p;
    char name[32];
    if (i < 9) {
      ulsScene sc = load_scene(kScenes[i]);
      p = sc.params;
      snprintf(name, sizeof name, "%s", kScenes[i]);
    } else {
      p = box_point(i - 9);
      snprintf(name, sizeof name, "box %d (%s)", i - 9, ul_env_name(p.env));
    }
    printf("    %-20s euler %.3g  rk4 %.3g  implicit %.3g s\n", name,
           ulm_dt_default(&p, ULM_INTEGRATOR_EULER), ulm_dt_default(&p, ULM_INTEGRATOR_RK4),
           ulm_dt_default(&p, ULM_INTEGRATOR_IMPLICIT));
  }
}

/* The dry-friction experiment: MuJoCo's own frictionloss (mujoco.friction =
 * frictionloss) against the native exact Coulomb law and the tanh law, for a sequence of
 * steps (ULM_DT: the largest; halved three times), on the dry scenes. */
static void test_mjfriction_study(void) {
  const char* names[2] = {"base_dry", "corn_snake"};
  const double t_end = getenv("ULM_T_END") ? atof(getenv("ULM_T_END")) : 0.0;
  for (int s = 0; s < 2; ++s) {
    ulsScene sc = load_scene(names[s]);
    if (t_end > 0.0) sc.params.t_end = t_end;
    ulParams pc = sc.params, pt = sc.params;
    pc.friction_law = UL_FRICTION_COULOMB;
    pt.friction_law = UL_FRICTION_TANH;
    const ulResult nc = native_run(&pc), nt = native_run(&pt);
    const double dt0 = getenv("ULM_DT") ? atof(getenv("ULM_DT")) : 1e-4;
    for (int k = 0; k < 4; ++k) {
      ulmOptions o = ulm_options_default();
      o.friction = ULM_FRICTION_FRICTIONLOSS;
      o.integrator = ULM_INTEGRATOR_EULER;
      o.dt = dt0 / pow(2.0, k);
      ulmInfo info;
      const ulResult m = mj_run(&sc.params, &o, &info);
      const Diff dc = diff_of(&sc.params, &nc.metrics, &m.metrics);
      const Diff dt = diff_of(&sc.params, &nt.metrics, &m.metrics);
      char label[64];
      snprintf(label, sizeof label, "%s vs coulomb", names[s]);
      print_row(label, &dc, &m.metrics, &info);
      snprintf(label, sizeof label, "%s vs tanh", names[s]);
      print_row(label, &dt, &m.metrics, &info);
      printf("      tracking error %.2e rad\n", info.tracking_error);
    }
  }
}

/* ---- explicit studies ---------------------------------------------------------------- */

/* Convergence in dt: the signed scaled discrepancy of speed, COT and power against
 * native at 2, 1, 1/2 and 1/4 times each integrator's default step, the observed order
 * p = log2(|e1 - e2| / |e2 - e3|) over the last three and the Richardson-extrapolated
 * discrepancy e3 - (e2 - e3) / (2^p - 1). (RK4 at twice its default step on dry ground is
 * past its stability limit for the friction: that row shows the cliff.) Checks that the
 * discrepancy at the finest step is within the gate. */
static void test_dt_study(void) {
  const char* names[3] = {"base_dry", "base_viscous", "corn_snake"};
  const char* only = getenv("ULM_INTEGRATOR");
  for (int s = 0; s < 3; ++s) {
    ulsScene sc = load_scene(names[s]);
    for (int in = 0; in < ULM_INTEGRATOR_COUNT; ++in) {
      if (only && strcmp(only, ulm_integrator_name((ulmIntegrator)in)) != 0) continue;
      ulmOptions o = ulm_options_default();
      o.integrator = (ulmIntegrator)in;
      const ulParams pn = native_params(&sc.params, &o);
      const ulResult n = native_run(&pn);
      const double dt1 = ulm_dt_default(&sc.params, o.integrator);
      double e[4][3];
      for (int k = 0; k < 4; ++k) {
        o.dt = 2.0 * dt1 / pow(2.0, k);
        ulmInfo info;
        const ulResult m = mj_run(&sc.params, &o, &info);
        const Diff d = diff_of(&sc.params, &n.metrics, &m.metrics);
        e[k][0] = d.speed;
        e[k][1] = d.cot;
        e[k][2] = d.power;
        char label[64];
        snprintf(label, sizeof label, "%s dt x %g", names[s], 2.0 / pow(2.0, k));
        print_row(label, &d, &m.metrics, &info);
        if (k == 3) UL_CHECK(d.worst <= TOL);
      }
      static const char* const kMetric[3] = {"speed", "cot", "power"};
      for (int q = 0; q < 3; ++q) {
        const double a = e[1][q], b = e[2][q], c = e[3][q];
        const double order = log2(fabs(a - b) / fabs(b - c));
        const double extra = c - (b - c) / (pow(2.0, order) - 1.0);
        printf("      %-8s %-6s order %5.2f  extrapolated %+.3e\n", ulm_integrator_name(o.integrator),
               kMetric[q], order, extra);
      }
      fflush(stdout);
    }
  }
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  char why[256] = "";
  if (!ulm_available(why, sizeof why)) {
    printf("skipped: %s\n", why);
    return UL_TEST_SKIP;
  }
  /* groups (the first argument filters by substring): unit_, scene_, fl_ */
  UL_RUN(test_unit_frames);
  UL_RUN(test_unit_drive);
  UL_RUN(test_unit_integrators);
  UL_RUN(test_unit_energy_balance);
  UL_RUN(test_unit_mirror);
  UL_RUN(test_unit_sensitivity);
  UL_RUN(test_unit_threads);
  UL_RUN(test_unit_quiet);
  UL_RUN(test_unit_blowup);
  UL_RUN(test_unit_errors);
  UL_RUN(test_unit_determinism);
  UL_RUN(test_scene_base_dry);
  UL_RUN(test_scene_base_viscous);
  UL_RUN(test_scene_corn_snake);
  UL_RUN(test_scene_celegans);
  UL_RUN(test_fl_dry_scenes);
  UL_RUN_EXPLICIT(test_full_windows);
  UL_RUN_EXPLICIT(test_periodic);
  UL_RUN_EXPLICIT(test_box_sample);
  UL_RUN_EXPLICIT(test_box_by_integrator);
  UL_RUN_EXPLICIT(test_steps);
  UL_RUN_EXPLICIT(test_mjfriction_study);
  UL_RUN_EXPLICIT(test_dt_study);
  UL_RUN_EXPLICIT(test_bench);
  return ul_test_finish();
}
