/* The exact Coulomb law against the regularised law's limit eps -> 0 (label slow).
 *
 * For every shipped dry scene and a seeded sample of dry points of the paper's box, the
 * tanh law runs at eps = 4e-5, 2e-5, 1e-5 m/s; its error is linear in eps, so the limit is
 * v0 = v(e2) - (v(e1) - v(e2)) e2 / (e1 - e2) from the two narrowest widths, and the same
 * from the next pair checks it. The exact law must agree with the limit to 0.05% in speed,
 * COT and power (speeds near zero on the scale 1e-3 L f), wherever the check agrees with
 * the limit to a fifth of that; points where it does not (the regulariser not yet in its
 * linear regime) are listed and not counted, and the sample is drawn on until SAMPLES box
 * points are counted (at most 3 x SAMPLES drawn).
 *
 *   test_coulomb_limit [SAMPLES [SEED]]    (defaults 30, 3)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/core.h"
#include "ul/scene.h"
#include "box_sample.h"
#include "ul_test.h"

#ifndef UL_SCENES_DIR
#define UL_SCENES_DIR "scenes"
#endif

static double g_worst[3];
static int g_counted, g_skipped;

static double metric(const ulResult* r, int m) {
  return m == 0 ? r->metrics.speed : m == 1 ? r->metrics.cot : r->metrics.power;
}

static void check_point(const char* label, const ulParams* p0) {
  static const double eps[3] = {4e-5, 2e-5, 1e-5};
  ulResult t[3], c;
  char err[512] = "";
  for (int i = 0; i < 3; ++i) {
    ulParams p = *p0;
    p.friction_law = UL_FRICTION_TANH;
    p.friction_eps = eps[i];
    p.max_steps = 500000000L;
    /* RODAS4 at run.rtol itself (auto would loosen it 100 times, to the contract's
       accuracy): the limit eps -> 0 is extrapolated from differences of ~1e-5 */
    p.integrator = UL_INTEGRATOR_RODAS4;
    if (ul_run(&p, NULL, NULL, NULL, &t[i], err, sizeof err) != UL_OK) {
      fprintf(stderr, "    %s: tanh run at eps %g failed: %s\n", label, eps[i], err);
      UL_CHECK(0);
      return;
    }
  }
  ulParams p = *p0;
  p.friction_law = UL_FRICTION_COULOMB;
  if (ul_run(&p, NULL, NULL, NULL, &c, err, sizeof err) != UL_OK) {
    fprintf(stderr, "    %s: coulomb run failed: %s\n", label, err);
    UL_CHECK(0);
    return;
  }
  const double floor_v = 1e-3 * p.length * p.omega / (2.0 * UL_PI);
  double dev[3], chk[3];
  for (int m = 0; m < 3; ++m) {
    const double v1 = metric(&t[1], m), v2 = metric(&t[2], m), v0 = metric(&t[0], m);
    const double lim = v2 - (v1 - v2) * eps[2] / (eps[1] - eps[2]);
    const double lim2 = v1 - (v0 - v1) * eps[1] / (eps[0] - eps[1]);
    double scale = fabs(lim);
    if (m == 0) scale = fmax(scale, floor_v);
    if (m == 1) scale = fabs(c.metrics.dissipated) / (p.mass * fmax(fabs(c.metrics.speed), floor_v) * c.metrics.duration);
    dev[m] = fabs(metric(&c, m) - lim) / scale;
    chk[m] = fabs(lim2 - lim) / scale;
  }
  const double dmax = fmax(dev[0], fmax(dev[1], dev[2]));
  const double cmax = fmax(chk[0], fmax(chk[1], chk[2]));
  if (cmax > 1e-4) {
    printf("    %-40s extrapolation unsettled (check %.1e): not counted\n", label, cmax);
    g_skipped++;
    return;
  }
  g_counted++;
  for (int m = 0; m < 3; ++m) g_worst[m] = fmax(g_worst[m], dev[m]);
  printf("    %-40s coulomb vs limit: speed %.1e COT %.1e power %.1e (check %.1e; tanh 1e-5: %.1e)%s\n",
         label, dev[0], dev[1], dev[2], cmax,
         fabs(t[2].metrics.speed - c.metrics.speed) / fmax(fabs(c.metrics.speed), floor_v),
         dmax <= 5e-4 ? "" : "  <-- FAIL");
  UL_CHECK(dmax <= 5e-4);
}

static void test_shipped_dry_scenes(void) {
  static const char* const kScenes[] = {"base_dry", "corn_snake"};
  for (size_t i = 0; i < sizeof kScenes / sizeof kScenes[0]; ++i) {
    char path[512], err[512];
    snprintf(path, sizeof path, "%s/%s.ini", UL_SCENES_DIR, kScenes[i]);
    ulsScene sc;
    UL_CHECK(uls_scene_load(path, &sc, err, sizeof err) == UL_OK);
    UL_CHECK(uls_scene_finish(&sc, err, sizeof err) == UL_OK);
    check_point(kScenes[i], &sc.params);
  }
  /* the heavy, slow, undamped body of the issue: 1.7% off at the old default width */
  ulParams p = ul_params_default();
  p.length = 0.286;
  p.mass = 10.222;
  for (int j = 0; j < UL_MAX_JOINTS; ++j) {
    p.stiffness[j] = 4.0;
    p.damping[j] = 0.0;
  }
  p.amplitude = 0.189;
  p.omega = 1.855;
  p.mu_t = 0.3;
  p.mu_n = 3.0;
  check_point("heavy slow undamped (L 0.286, M 10.2)", &p);
}

static int g_samples = 30;
static unsigned long long g_seed = 3;

static void test_box_sample(void) {
  unsigned long long s = 0x2545F4914F6CDD1Dull ^ g_seed;
  const int counted0 = g_counted;
  for (int i = 0; g_counted - counted0 < g_samples && i < 3 * g_samples; ++i) {
    const ulParams p = ul_box_point(&s, UL_ENV_DRY);
    const double k = p.stiffness[0], b = p.damping[0];
    char label[96];
    snprintf(label, sizeof label, "box %2d L=%.3g M=%.3g k=%.3g b=%.2g", i, p.length, p.mass, k, b);
    check_point(label, &p);
  }
  printf("    box sample: %d points counted (%d wanted)\n", g_counted - counted0, g_samples);
  UL_CHECK(g_counted - counted0 >= g_samples);
}

int main(int argc, char** argv) {
  if (argc > 1 && atoi(argv[1]) > 0) {
    g_samples = atoi(argv[1]);
    if (argc > 2) g_seed = strtoull(argv[2], NULL, 10);
    argc = 1;
  }
  setvbuf(stdout, NULL, _IOLBF, 0);
  ul_test_init(argc, argv);
  UL_RUN(test_shipped_dry_scenes);
  UL_RUN(test_box_sample);
  printf("coulomb limit: %d points counted, %d not counted; worst speed %.2e COT %.2e power %.2e\n",
         g_counted, g_skipped, g_worst[0], g_worst[1], g_worst[2]);
  return ul_test_finish();
}
