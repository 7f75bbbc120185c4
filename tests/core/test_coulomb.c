/* The exact Coulomb law (eq 2.8 with the set-valued sign), checked against closed forms.
 *
 * A straight two-link body with its driven link held still (amplitude 1e-15 rad at
 * omega = 1e-3 rad/s: the drive moves it by less than 1e-17 rad over a test) is pushed by a
 * uniform force field (the same acceleration on each link, through the simulation's test
 * probe), so that it translates without bending and each friction component acts on its own:
 * - below the static bound the body stays exactly at rest (no creep; the tanh law creeps at
 *   eps atanh(F / F_max), which is shown too);
 * - above it the body slides with the exact acceleration (F - mu m g) / m;
 * - pushed obliquely and released, the tangential and the normal components slow down at
 *   mu_t g and mu_n g and stop at their own analytic times and places, one after the other;
 * - all of it at any heading.
 * Whole runs: the mirror image of the gait gives the same speed and a mirrored path, a
 * rotated heading changes nothing, and the energy balance closes.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "ul_test.h"

#define G 9.81

/* Two links, L = 1 m, M = 1 kg, mu_t = 0.3, mu_n = 3, heading phase, drive held still. */
static ulParams still_body(ulFrictionLaw law, double phase) {
  ulParams p = ul_params_default();
  p.nlink = 2;
  p.length = 1.0;
  p.mass = 1.0;
  p.stiffness[0] = 1.0;
  p.damping[0] = 0.1;
  p.env = UL_ENV_DRY;
  p.friction_law = law;
  p.mu_t = 0.3;
  p.mu_n = 3.0;
  p.gravity = G;
  p.amplitude = 1e-15;
  p.omega = 1e-3;
  p.phase = phase;
  p.rtol = 1e-10;
  p.atol = 1e-12;
  p.integrator = UL_INTEGRATOR_DOPRI5; /* the sliding body is not stiff */
  return p;
}

/* A uniform push: acceleration (at, an) along the body's tangent and normal on each link. */
static void push(ulSim* s, const ulParams* p, double at, double an) {
  const double m = p->mass / p->nlink, c = cos(p->phase), sn = sin(p->phase);
  double f[UL_MAX_LINKS][2];
  for (int i = 0; i < p->nlink; ++i) {
    f[i][0] = m * (at * c - an * sn);
    f[i][1] = m * (at * sn + an * c);
  }
  ul_sim_set_probe(s, (const double (*)[2])f);
  char err[256];
  UL_CHECK(ul_sim_decide_mode(s, err, sizeof err) == UL_OK);
}

/* Centre of mass displacement along the body's tangent and normal since s0. */
static void com_tn(const ulParams* p, const ulSample* s0, const ulSample* s1, double* dt, double* dn) {
  const double dx = s1->com[0] - s0->com[0], dy = s1->com[1] - s0->com[1];
  const double c = cos(p->phase), sn = sin(p->phase);
  *dt = dx * c + dy * sn;
  *dn = -dx * sn + dy * c;
}

static void test_rest_below_threshold(void) {
  for (int h = 0; h < 3; ++h) {
    const double phase = 1.1 * h;
    ulParams p = still_body(UL_FRICTION_COULOMB, phase);
    char err[256];
    ulSim* s = ul_sim_make(&p, err, sizeof err);
    UL_CHECK(s != NULL);
    if (!s) return;
    ulSample a, b;
    ul_sim_sample(s, &a);
    push(s, &p, 0.9 * p.mu_t * G, 0.0);
    UL_CHECK(ul_sim_advance(s, 1.0, err, sizeof err) == UL_OK);
    ul_sim_sample(s, &b);
    double dt, dn;
    com_tn(&p, &a, &b, &dt, &dn);
    UL_CHECK_NEAR(dt, 0.0, 1e-14, 0.0); /* exactly at rest: no creep */
    UL_CHECK_NEAR(dn, 0.0, 1e-14, 0.0);
    UL_CHECK(b.stuck[0][0] && b.stuck[0][1]);
    UL_CHECK_NEAR(b.stick_time[0][0], 1.0, 1e-12, 0.0);
    ul_sim_free(s);
  }
  /* the regularised law creeps at eps atanh(0.9) under the same push */
  ulParams p = still_body(UL_FRICTION_TANH, 0.0);
  p.integrator = UL_INTEGRATOR_RODAS4;
  p.rtol = 1e-8;
  ulSim* s = ul_sim_make(&p, NULL, 0);
  UL_CHECK(s != NULL);
  if (!s) return;
  push(s, &p, 0.9 * p.mu_t * G, 0.0);
  ulSample a, b;
  UL_CHECK(ul_sim_advance(s, 1.0, NULL, 0) == UL_OK);
  ul_sim_sample(s, &a);
  UL_CHECK(ul_sim_advance(s, 2.0, NULL, 0) == UL_OK);
  ul_sim_sample(s, &b);
  double dt, dn;
  com_tn(&p, &a, &b, &dt, &dn);
  printf("    tanh creep %.6g m/s (eps atanh(0.9) = %.6g m/s)\n", dt, p.friction_eps * atanh(0.9));
  UL_CHECK_NEAR(dt, p.friction_eps * atanh(0.9), 0.0, 1e-3);
  ul_sim_free(s);
}

static void test_slide_above_threshold(void) {
  for (int h = 0; h < 3; ++h) {
    ulParams p = still_body(UL_FRICTION_COULOMB, 0.7 * h);
    char err[256];
    ulSim* s = ul_sim_make(&p, err, sizeof err);
    UL_CHECK(s != NULL);
    if (!s) return;
    ulSample a, b;
    ul_sim_sample(s, &a);
    const double push_a = 1.5 * p.mu_t * G, acc = push_a - p.mu_t * G;
    push(s, &p, push_a, 0.0);
    UL_CHECK(ul_sim_advance(s, 1.0, err, sizeof err) == UL_OK);
    ul_sim_sample(s, &b);
    double dt, dn;
    com_tn(&p, &a, &b, &dt, &dn);
    UL_CHECK_NEAR(dt, 0.5 * acc * 1.0 * 1.0, 0.0, 1e-9);
    UL_CHECK_NEAR(dn, 0.0, 1e-12, 0.0);
    UL_CHECK(!b.stuck[0][0] && b.stuck[0][1]); /* tangent slips, normal sticks */
    UL_CHECK_NEAR(b.stick_time[0][1], 1.0, 1e-12, 0.0);
    UL_CHECK_NEAR(b.stick_time[0][0], 0.0, 1e-12, 0.0);
    ul_sim_free(s);
  }
}

/* Pushed at 30 degrees for T, then released: each component stops on its own. */
static void test_oblique_stop(void) {
  for (int h = 0; h < 3; ++h) {
    ulParams p = still_body(UL_FRICTION_COULOMB, -0.4 + 0.9 * h);
    char err[256];
    ulSim* s = ul_sim_make(&p, err, sizeof err);
    UL_CHECK(s != NULL);
    if (!s) return;
    const double T = 0.2, F = 8.0 * G, phi = UL_PI / 6.0;
    const double at = F * cos(phi) - p.mu_t * G, an = F * sin(phi) - p.mu_n * G;
    UL_CHECK(at > 0.0 && an > 0.0);
    ulSample s0, s1, s2;
    ul_sim_sample(s, &s0);
    push(s, &p, F * cos(phi), F * sin(phi));
    UL_CHECK(ul_sim_advance(s, T, err, sizeof err) == UL_OK);
    ul_sim_set_probe(s, NULL);
    UL_CHECK(ul_sim_decide_mode(s, err, sizeof err) == UL_OK);
    /* closed form after the release */
    const double vt = at * T, vn = an * T;
    const double tt = vt / (p.mu_t * G), tn = vn / (p.mu_n * G);
    const double xt = 0.5 * at * T * T + 0.5 * vt * tt, xn = 0.5 * an * T * T + 0.5 * vn * tn;
    UL_CHECK(tn < tt); /* the normal component stops first */
    /* just before and after the normal stop */
    UL_CHECK(ul_sim_advance(s, T + tn * (1.0 - 1e-6), err, sizeof err) == UL_OK);
    ul_sim_sample(s, &s1);
    UL_CHECK(!s1.stuck[0][1] && !s1.stuck[0][0]);
    UL_CHECK(ul_sim_advance(s, T + tn * (1.0 + 1e-6), err, sizeof err) == UL_OK);
    ul_sim_sample(s, &s1);
    UL_CHECK(s1.stuck[0][1] && !s1.stuck[0][0]);
    /* and the tangential stop */
    UL_CHECK(ul_sim_advance(s, T + tt * (1.0 - 1e-6), err, sizeof err) == UL_OK);
    ul_sim_sample(s, &s1);
    UL_CHECK(!s1.stuck[0][0]);
    UL_CHECK(ul_sim_advance(s, T + tt * 1.5, err, sizeof err) == UL_OK);
    ul_sim_sample(s, &s2);
    UL_CHECK(s2.stuck[0][0] && s2.stuck[0][1]);
    double dt, dn;
    com_tn(&p, &s0, &s2, &dt, &dn);
    UL_CHECK_NEAR(dt, xt, 0.0, 1e-9);
    UL_CHECK_NEAR(dn, xn, 0.0, 1e-9);
    /* at rest afterwards, exactly */
    ul_sim_sample(s, &s1);
    UL_CHECK(ul_sim_advance(s, T + tt * 3.0, err, sizeof err) == UL_OK);
    ul_sim_sample(s, &s2);
    com_tn(&p, &s1, &s2, &dt, &dn);
    UL_CHECK_NEAR(dt, 0.0, 1e-14, 0.0);
    UL_CHECK_NEAR(dn, 0.0, 1e-14, 0.0);
    /* the energy the push put in is what friction took out (the body ends at rest) */
    UL_CHECK_NEAR(s2.work, s2.diss_friction + s2.diss_damping, 0.0, 1e-9);
    ul_sim_free(s);
  }
}

static ulResult run_ok(const ulParams* p) {
  ulResult r;
  char err[256] = "";
  const ulStatus st = ul_run(p, NULL, NULL, NULL, &r, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  return r;
}

/* Whole runs of the base case (and a hybrid one) with the exact law. */
static void test_symmetries_and_balance(void) {
  for (int env = 0; env < 2; ++env) {
    ulParams p = ul_params_default();
    p.friction_law = UL_FRICTION_COULOMB;
    p.env = env ? UL_ENV_HYBRID : UL_ENV_DRY;
    p.t_end = 4.0;
    const ulResult r = run_ok(&p);
    printf("    %s: speed %.9g m/s, residual %.2g, %ld events\n", ul_env_name(p.env),
           r.metrics.speed, r.metrics.residual, r.events);
    UL_CHECK(r.metrics.residual < 1e-7);
    UL_CHECK(r.events > 10);
    /* mirror image of the gait */
    ulParams q = p;
    q.amplitude = -p.amplitude;
    const ulResult m = run_ok(&q);
    UL_CHECK_NEAR(m.metrics.speed, r.metrics.speed, 0.0, 1e-6);
    UL_CHECK_NEAR(m.metrics.lateral, -r.metrics.lateral, 1e-9, 1e-6);
    UL_CHECK(m.events == r.events);
    /* rotated heading */
    q = p;
    q.phase = 2.0;
    const ulResult h = run_ok(&q);
    UL_CHECK_NEAR(h.metrics.speed, r.metrics.speed, 0.0, 1e-6);
    UL_CHECK_NEAR(h.metrics.power, r.metrics.power, 0.0, 1e-6);
    if (h.events != r.events) fprintf(stderr, "    events %ld (heading 0) vs %ld (heading 2)\n", r.events, h.events);
    UL_CHECK(h.events == r.events);
  }
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_rest_below_threshold);
  UL_RUN(test_slide_above_threshold);
  UL_RUN(test_oblique_stop);
  UL_RUN(test_symmetries_and_balance);
  return ul_test_finish();
}
