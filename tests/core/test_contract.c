/* The accuracy contract of the default settings (README, "Accuracy"): every reported metric
 * within 1e-4 relative of the converged value of the same model, and the energy residual
 * at most 1e-6 (1e-8 on the shipped dry scenes, the exact Coulomb law's own target), on
 *   - every shipped scene (the .ini files of scenes/),
 *   - points of every panel of the figure presets (their scenes at the default settings; the
 *     presets themselves draw with run.rtol = 1e-6, a plot's accuracy: the error of that is
 *     printed, relative to each value itself, not checked),
 *   - a seeded sample of the paper's parameter box: L 0.05-1 m, M 0.1-12 kg (log-uniform),
 *     k 0.5-8 N m/rad (log), b 0 or 0-1 N m s/rad, amplitude 10-40 deg, omega pi/2-8 pi
 *     rad/s (log), anisotropy mu_n/mu_t = c_n/c_t 2-42.8 with mu_t = c_t = 0.07; dry and
 *     viscous, half each,
 *   - the tanh law (the Bullet twin's applied-mode reference, environment.friction_law =
 *     tanh, its default width): the shipped dry scenes and a seeded sample of dry and hybrid
 *     points of the same box (their own stream of the seed; 8 unless SAMPLES says fewer).
 * The converged value is the same run (the method that ran) at rtol 1e-10 (atol 1e-13); a point counts only if
 * that agrees with rtol 1e-11 to 1e-6 (otherwise it is listed as not converged: a
 * sensitive, e.g. chaotic, stick-slip history). Near-zero speeds: speed, COT and
 * efficiency are compared on the scale max(|v|, 1e-3 L f) (f = omega / 2 pi).
 *
 *   test_contract [SAMPLES [SEED [RTOL [TEST]]]]    (defaults 40, 1, the default run.rtol, every
 *   test; label slow)
 *   (SAMPLES also caps the tanh sample)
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

#define N_METRICS 8 /* speed cot power energy_per_cycle efficiency work dissipated residual */
static const char* const kNames[N_METRICS] = {"speed", "cot", "power", "energy_per_cycle",
                                              "efficiency", "work", "dissipated", "residual"};

typedef struct Worst {
  double v[N_METRICS];
  char where[N_METRICS][96];
  int points, excluded, failed;
} Worst;

static Worst g_worst;
static double g_plot_worst[2]; /* speed, COT at the presets' rtol, relative to their own value */
static char g_plot_where[2][96];

#define PLOT_RTOL 1e-6 /* the figure presets: set = run.rtol=1e-6 */

static double g_rtol = 0.0; /* > 0: run.rtol of the runs checked (argv[3]), not the default */

static ulStatus run(const ulParams* p, ulResult* r, char* err, size_t n) {
  return ul_run(p, NULL, NULL, NULL, r, err, n);
}

/* Relative errors of the default run d against the reference r, with the near-zero scale. */
static void errors(const ulParams* p, const ulResult* d, const ulResult* r, double* e) {
  const ulMetrics* a = &d->metrics;
  const ulMetrics* b = &r->metrics;
  const double f = p->omega / (2.0 * UL_PI), floor_v = 1e-3 * p->length * f;
  const double v = fmax(fabs(b->speed), floor_v);
  e[0] = fabs(a->speed - b->speed) / v;
  /* COT = Ed / (M D): on the scale of Ed / (M v dt) */
  e[1] = fabs(a->cot - b->cot) / (fabs(b->dissipated) / (p->mass * v * b->duration));
  e[2] = fabs(a->power - b->power) / fabs(b->power);
  e[3] = fabs(a->energy_per_cycle - b->energy_per_cycle) / fabs(b->energy_per_cycle);
  /* efficiency = E_min / Ed, E_min ~ |v| (dry) or v^2 (viscous): on the scale at v */
  const double vs = fabs(b->speed) > floor_v ? 1.0 : (floor_v / fmax(fabs(b->speed), 1e-300));
  const double eff_scale = fabs(b->efficiency) * ((p->env == UL_ENV_DRY) ? vs : vs * vs);
  e[4] = fabs(a->efficiency - b->efficiency) / fmax(eff_scale, 1e-300);
  e[5] = fabs(a->work - b->work) / fabs(b->work);
  e[6] = fabs(a->dissipated - b->dissipated) / fabs(b->dissipated);
  e[7] = a->residual;
}

static void check_point(const char* label, const ulParams* p, double residual_max,
                        double plot_rtol) {
  ulResult d, r, r2;
  char err[512] = "";
  ulParams pd = *p;
  if (g_rtol > 0.0) pd.rtol = g_rtol; /* a probe of another default (argv[3]) */
  if (run(&pd, &d, err, sizeof err) != UL_OK) {
    fprintf(stderr, "    %s: the default run failed: %s\n", label, err);
    UL_CHECK(0);
    return;
  }
  /* the reference: the method that ran, at rtol 1e-10 as given (auto would tighten its
     RODAS4 by another 10 in viscous media) */
  ulParams q = *p;
  q.integrator = d.stats.method;
  q.rtol = 1e-10;
  q.atol = 1e-13;
  q.max_steps = 200000000L;
  if (run(&q, &r, err, sizeof err) != UL_OK) {
    fprintf(stderr, "    %s: the reference run failed: %s\n", label, err);
    UL_CHECK(0);
    return;
  }
  q.rtol = 1e-11;
  q.atol = 1e-14;
  if (run(&q, &r2, err, sizeof err) != UL_OK) {
    fprintf(stderr, "    %s: the second reference run failed: %s\n", label, err);
    UL_CHECK(0);
    return;
  }
  double e[N_METRICS], ec[N_METRICS];
  errors(p, &r2, &r, ec);
  double conv = 0.0;
  for (int k = 0; k < N_METRICS - 1; ++k) conv = fmax(conv, ec[k]);
  if (conv > 1e-6) {
    printf("    %-34s NOT CONVERGED (rtol 1e-10 vs 1e-11 differ by %.1e): excluded\n", label, conv);
    g_worst.excluded++;
    return;
  }
  errors(p, &d, &r, e);
  g_worst.points++;
  double worst = 0.0;
  for (int k = 0; k < N_METRICS - 1; ++k) worst = fmax(worst, e[k]);
  const int ok = worst <= 1e-4 && e[7] <= residual_max;
  printf("    %-34s %-8s steps %8ld  worst metric %.1e  residual %.1e%s\n", label,
         ul_integrator_name(d.stats.method), d.stats.steps, worst, e[7], ok ? "" : "  <-- FAIL");
  if (!ok) g_worst.failed++;
  UL_CHECK(ok);
  if (plot_rtol > 0.0) {
    ulParams pp = *p;
    pp.rtol = plot_rtol;
    ulResult pr;
    if (run(&pp, &pr, err, sizeof err) != UL_OK) {
      fprintf(stderr, "    %s: the run at rtol %g failed: %s\n", label, plot_rtol, err);
      UL_CHECK(0);
      return;
    }
    const double es = fabs(pr.metrics.speed - r.metrics.speed) / fabs(r.metrics.speed);
    const double ec2 = fabs(pr.metrics.cot - r.metrics.cot) / fabs(r.metrics.cot);
    printf("    %-34s at rtol %g: speed %.1e COT %.1e of their values (steps %ld)\n", "", plot_rtol,
           es, ec2, pr.stats.steps);
    const double pe[2] = {es, ec2};
    for (int k = 0; k < 2; ++k) {
      if (pe[k] > g_plot_worst[k]) {
        g_plot_worst[k] = pe[k];
        snprintf(g_plot_where[k], sizeof g_plot_where[k], "%s", label);
      }
    }
  }
  for (int k = 0; k < N_METRICS; ++k) {
    if (e[k] > g_worst.v[k]) {
      g_worst.v[k] = e[k];
      snprintf(g_worst.where[k], sizeof g_worst.where[k], "%s", label);
    }
  }
}

/* scenes/NAME.ini, loaded and finished (a failure is a failed check) */
static void load_scene(const char* name, ulsScene* sc) {
  char path[512], err[512];
  snprintf(path, sizeof path, "%s/%s.ini", UL_SCENES_DIR, name);
  UL_CHECK(uls_scene_load(path, sc, err, sizeof err) == UL_OK);
  UL_CHECK(uls_scene_finish(sc, err, sizeof err) == UL_OK);
}

static void test_shipped_scenes(void) {
  static const char* const kScenes[] = {"base_dry", "base_viscous", "corn_snake", "celegans_a",
                                        "celegans_b", "celegans_c", "celegans_d", "celegans_e",
                                        "celegans_f"};
  for (size_t i = 0; i < sizeof kScenes / sizeof kScenes[0]; ++i) {
    ulsScene sc;
    load_scene(kScenes[i], &sc);
    const int dry = sc.params.env != UL_ENV_VISCOUS;
    check_point(kScenes[i], &sc.params, dry ? 1e-8 : 1e-6, 0.0);
  }
}

/* Points of the figure presets' panels (scenes/figures/README.md) at the default settings:
   length panels at M = 0.35 kg, mass panels at L = 0.5 m, the extremes of each legend axis. */
static void test_figure_points(void) {
  const double ks[] = {0.5, 8.0}, bs[] = {0.0, 1.0}, ratios[] = {2.0, 42.86};
  const double amps[] = {10.0, 40.0}, omegas[] = {UL_PI / 2, 8 * UL_PI};
  for (int fig = 0; fig < 3; ++fig) {
    for (int env = 0; env < 2; ++env) {
      for (int axis = 0; axis < 2; ++axis) {
        for (int c = 0; c < 2; ++c) {
          ulParams p = ul_params_default();
          p.env = env ? UL_ENV_VISCOUS : UL_ENV_DRY;
          if (axis == 0) {
            p.length = c ? 1.0 : 0.05;
          } else {
            p.mass = c ? 12.0 : 0.1;
          }
          char label[96];
          if (fig == 0) {
            for (int j = 0; j < UL_MAX_JOINTS; ++j) {
              p.stiffness[j] = ks[c];
              p.damping[j] = bs[1 - c];
            }
            snprintf(label, sizeof label, "fig4 %s %s k=%g b=%g", env ? "visc" : "dry",
                     axis ? "M" : "L", ks[c], bs[1 - c]);
          } else if (fig == 1) {
            p.mu_n = p.c_n = 0.07 * ratios[c];
            snprintf(label, sizeof label, "fig6 %s %s ratio %g", env ? "visc" : "dry",
                     axis ? "M" : "L", ratios[c]);
          } else {
            p.amplitude = amps[c] * UL_PI / 180.0;
            p.omega = omegas[1 - c];
            snprintf(label, sizeof label, "fig8 %s %s a=%g w=%.3g", env ? "visc" : "dry",
                     axis ? "M" : "L", amps[c], omegas[1 - c]);
          }
          check_point(label, &p, 1e-6, PLOT_RTOL);
        }
      }
    }
  }
}

static int g_samples = 40;
static unsigned long long g_seed = 1;

static void test_box_sample(void) {
  unsigned long long s = 0x9E3779B97F4A7C15ull ^ g_seed;
  for (int i = 0; i < g_samples; ++i) {
    const ulParams p = ul_box_point(&s, (i % 2) ? UL_ENV_VISCOUS : UL_ENV_DRY);
    const double k = p.stiffness[0], b = p.damping[0];
    char label[96];
    snprintf(label, sizeof label, "box %2d %s L=%.3g M=%.3g k=%.3g b=%.2g", i,
             ul_env_name(p.env), p.length, p.mass, k, b);
    check_point(label, &p, 1e-6, 0.0);
  }
}

/* The tanh law: its steep friction near zero velocity is what RODAS4 steps through on
   dry ground (the Jacobian's accuracy there decides its cost: sim.c, fd_scale). */
static void test_tanh_points(void) {
  static const char* const kScenes[] = {"base_dry", "corn_snake"};
  for (size_t i = 0; i < sizeof kScenes / sizeof kScenes[0]; ++i) {
    char label[96];
    ulsScene sc;
    load_scene(kScenes[i], &sc);
    sc.params.friction_law = UL_FRICTION_TANH;
    snprintf(label, sizeof label, "%s tanh", kScenes[i]);
    check_point(label, &sc.params, 1e-6, 0.0);
  }
  unsigned long long s = 0xD1B54A32D192ED03ull ^ g_seed;
  const int n = g_samples < 8 ? g_samples : 8;
  for (int i = 0; i < n; ++i) {
    ulParams p = ul_box_point(&s, (i % 2) ? UL_ENV_HYBRID : UL_ENV_DRY);
    p.friction_law = UL_FRICTION_TANH;
    char label[96];
    snprintf(label, sizeof label, "tanh %d %s L=%.3g M=%.3g k=%.3g b=%.2g", i,
             ul_env_name(p.env), p.length, p.mass, p.stiffness[0], p.damping[0]);
    check_point(label, &p, 1e-6, 0.0);
  }
}

int main(int argc, char** argv) {
  /* argv[1], argv[2], argv[3]: sample count, seed and a run.rtol to probe instead of the
     default, then a test-name filter (a filter alone otherwise) */
  if (argc > 1 && atoi(argv[1]) > 0) {
    g_samples = atoi(argv[1]);
    if (argc > 2) g_seed = strtoull(argv[2], NULL, 10);
    if (argc > 3) g_rtol = strtod(argv[3], NULL);
    if (argc > 4) argv[1] = argv[4];
    argc = argc > 4 ? 2 : 1;
  }
  setvbuf(stdout, NULL, _IOLBF, 0); /* progress of a long test, line by line */
  ul_test_init(argc, argv);
  UL_RUN(test_shipped_scenes);
  UL_RUN(test_figure_points);
  UL_RUN(test_box_sample);
  UL_RUN(test_tanh_points);
  printf("contract: %d points checked, %d failed, %d not converged (excluded)\n", g_worst.points,
         g_worst.failed, g_worst.excluded);
  for (int k = 0; k < N_METRICS; ++k) {
    printf("  worst %-16s %.2e  (%s)\n", kNames[k], g_worst.v[k], g_worst.where[k]);
  }
  printf("figure presets at rtol %g (relative to the values): worst speed %.2e (%s), COT %.2e (%s)\n",
         PLOT_RTOL, g_plot_worst[0], g_plot_where[0], g_plot_worst[1], g_plot_where[1]);
  return ul_test_finish();
}
