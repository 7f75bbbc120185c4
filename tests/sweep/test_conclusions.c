/* undulab sweep tests: the paper's conclusions (Yaqoob, Porfiri & Pugno 2025, tables 2-4
 * and the text of section 4) as checks on coarse sweeps of the native model.
 *
 * Every grid runs the built-in base case (figures 4/6/8: a = 30 deg, omega = 2 pi,
 * mu_n = c_n = 3, mu_t = c_t = 0.07, k = 1, b = 0.1, L = 0.5 m, M = 0.35 kg) with the
 * figure presets' run.rtol = 1e-6 and the default window [0, 20] s, except the gait
 * grids (table 4), which use run.end = 10 s to stay fast (10 to 80 cycles).
 *
 * Where the model reproduces a statement the test asserts the statement. Where it
 * does not, the test asserts what the model does instead (marked "MODEL DIFFERS") and
 * the README's "The paper's conclusions" section gives the numbers; each test prints
 * its grid so the numbers can be checked. Every assertion compares values of the
 * sweep, so a change of the model that changes the trend fails the test.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/scene.h"
#include "ul/sweep.h"
#include "ul_test.h"

/* ---- a grid held in memory -------------------------------------------------------------- */

typedef struct Grid {
  ulwPlan plan;
  ulMetrics* m;   /* per grid index */
  int* ok;        /* 1 if the point ran */
  size_t n;
  int dims[ULW_MAX_AXES];
} Grid;

static int collect(const ulwPoint* pt, const char* row, void* user) {
  (void)row;
  Grid* g = user;
  g->ok[pt->index] = pt->status == UL_OK;
  if (pt->status == UL_OK) g->m[pt->index] = pt->eng[ULW_ENGINE_NATIVE].result.metrics;
  return 0;
}

/* sets: NULL-terminated fixed overrides; axes: NULL-terminated --vary specs. */
static int grid_run(Grid* g, const char* const* sets, const char* const* axes) {
  memset(g, 0, sizeof *g);
  ulsScene* base = malloc(sizeof *base);
  char err[512] = "";
  if (!base) return 0;
  uls_scene_default(base);
  ulStatus st = uls_scene_set(base, "run.rtol=1e-6", err, sizeof err);
  for (int i = 0; st == UL_OK && sets && sets[i]; ++i) st = uls_scene_set(base, sets[i], err, sizeof err);
  if (st == UL_OK) ulw_plan_init(&g->plan, base);
  free(base);
  for (int i = 0; st == UL_OK && axes[i]; ++i) st = ulw_plan_add_axis(&g->plan, axes[i], 0, err, sizeof err);
  if (st != UL_OK) {
    fprintf(stderr, "grid: %s\n", err);
    return 0;
  }
  for (int i = 0; i < g->plan.naxes; ++i) g->dims[i] = g->plan.axes[i].count;
  g->n = ulw_plan_total(&g->plan);
  g->m = calloc(g->n, sizeof *g->m);
  g->ok = calloc(g->n, sizeof *g->ok);
  size_t* idx = malloc(g->n * sizeof *idx);
  if (!g->m || !g->ok || !idx) return 0;
  for (size_t i = 0; i < g->n; ++i) idx[i] = i;
  st = ulw_run_list(&g->plan, idx, g->n, 0, collect, g, err, sizeof err);
  free(idx);
  if (st != UL_OK) {
    fprintf(stderr, "grid: %s\n", err);
    return 0;
  }
  for (size_t i = 0; i < g->n; ++i) {
    if (!g->ok[i]) {
      fprintf(stderr, "grid: point %zu failed\n", i);
      return 0;
    }
  }
  return 1;
}

static void grid_free(Grid* g) {
  ulw_plan_destroy(&g->plan);
  free(g->m);
  free(g->ok);
}

/* Row-major index of per-axis value indices (naxes entries). */
static size_t at(const Grid* g, const int* vi) {
  size_t k = 0;
  for (int i = 0; i < g->plan.naxes; ++i) k = k * (size_t)g->dims[i] + (size_t)vi[i];
  return k;
}
#define COT(g, ...) ((g)->m[at((g), (const int[]){__VA_ARGS__})].cot)
#define EFF(g, ...) ((g)->m[at((g), (const int[]){__VA_ARGS__})].efficiency)

/* Prints the grid: the axis values and COT / efficiency of each point. */
static void grid_print(const Grid* g, const char* title) {
  printf("  %s\n", title);
  for (size_t i = 0; i < g->n; ++i) {
    int vi[ULW_MAX_AXES];
    ulw_plan_point_index(&g->plan, i, vi);
    printf("   ");
    for (int a = 0; a < g->plan.naxes; ++a) {
      printf(" %s=%s", g->plan.axes[a].name, g->plan.axes[a].values[vi[a]]);
    }
    printf("  cot=%.5g eff=%.4g speed=%.4g\n", g->m[i].cot, g->m[i].efficiency, g->m[i].speed);
  }
}

/* ---- table 2: body properties (figures 4, 5) ---------------------------------------------- */

/* axes: stiffness {0.5, 8} x damping {0, 0.1, 1} x length {0.1, 0.3, 1} */
static const char* kBodyLen[] = {"body.stiffness=0.5,8", "body.damping=0,0.1,1",
                                 "body.length=0.1,0.3,1", NULL};

/* Dry, zero damping: COT is low for all lengths at the right (optimum) stiffness. */
static void test_t2_dry_zero_damping_low_cot_all_lengths(void) {
  Grid g;
  const char* sets[] = {"environment.kind=dry", NULL};
  UL_CHECK(grid_run(&g, sets, kBodyLen));
  grid_print(&g, "dry, M = 0.35 kg");
  /* k1 = 0.5 with b = 0: forward and below 2 J/(kg m) at every length, and lower than
     any damped body of either stiffness at the same length */
  for (int l = 0; l < 3; ++l) {
    double c = COT(&g, 0, 0, l);
    UL_CHECK(c > 0 && c < 2.0);
    for (int k = 0; k < 2; ++k) {
      for (int b = 1; b < 3; ++b) UL_CHECK(fabs(COT(&g, k, b, l)) > c);
    }
  }
  grid_free(&g);
}

/* Dry, non-zero damping: high stiffness and long bodies minimise COT. */
static void test_t2_dry_damped_stiff_long(void) {
  Grid g;
  const char* sets[] = {"environment.kind=dry", NULL};
  UL_CHECK(grid_run(&g, sets, kBodyLen));
  for (int b = 1; b < 3; ++b) {
    /* the smallest positive COT over (k, L) is at k4-like stiffness and the longest body */
    double best = INFINITY;
    int bk = -1, bl = -1;
    for (int k = 0; k < 2; ++k) {
      for (int l = 0; l < 3; ++l) {
        double c = COT(&g, k, b, l);
        if (c > 0 && c < best) {
          best = c;
          bk = k;
          bl = l;
        }
      }
    }
    printf("  dry b=%s: min COT %.4g at k=%s L=%s\n", g.plan.axes[1].values[b], best,
           bk >= 0 ? g.plan.axes[0].values[bk] : "-", bl >= 0 ? g.plan.axes[2].values[bl] : "-");
    UL_CHECK(bk == 1 && bl == 2);
  }
  grid_free(&g);
}

/* Dry: low stiffness with high damping gives polychaete-like (reversed) locomotion. */
static void test_t2_dry_polychaete_low_stiffness_high_damping(void) {
  Grid g;
  const char* sets[] = {"environment.kind=dry", NULL};
  UL_CHECK(grid_run(&g, sets, kBodyLen));
  /* k = 0.5, b = 1, L = 0.1: reversed, COT < 0 with a huge magnitude */
  UL_CHECK(COT(&g, 0, 2, 0) < 0);
  UL_CHECK(g.m[at(&g, (const int[]){0, 2, 0})].mode == UL_MODE_REVERSED);
  /* MODEL DIFFERS (in part): short STIFF bodies reverse too, whatever the damping
     (k = 8, L = 0.1: COT < 0 at b = 0, 0.1 and 1) */
  for (int b = 0; b < 3; ++b) UL_CHECK(COT(&g, 1, b, 0) < 0);
  grid_free(&g);
}

/* Viscous: low damping, low stiffness and a long body minimise COT. */
static void test_t2_viscous_low_damping_low_stiffness_long(void) {
  Grid g;
  const char* sets[] = {"environment.kind=viscous", NULL};
  UL_CHECK(grid_run(&g, sets, kBodyLen));
  grid_print(&g, "viscous, M = 0.35 kg");
  double best = INFINITY;
  size_t bi = 0;
  for (size_t i = 0; i < g.n; ++i) {
    if (g.m[i].cot > 0 && g.m[i].cot < best) {
      best = g.m[i].cot;
      bi = i;
    }
  }
  int vi[ULW_MAX_AXES];
  ulw_plan_point_index(&g.plan, bi, vi);
  UL_CHECK(vi[0] == 0 && vi[1] == 0 && vi[2] == 2);
  /* and efficiency (figure 5b) is highest there too */
  double beff = -1;
  size_t be = 0;
  for (size_t i = 0; i < g.n; ++i) {
    if (g.m[i].efficiency > beff) {
      beff = g.m[i].efficiency;
      be = i;
    }
  }
  ulw_plan_point_index(&g.plan, be, vi);
  printf("  viscous: min COT %.4g, max efficiency %.4g at k=%s b=%s L=%s\n", best, beff,
         g.plan.axes[0].values[vi[0]], g.plan.axes[1].values[vi[1]], g.plan.axes[2].values[vi[2]]);
  UL_CHECK(vi[0] == 0 && vi[2] == 2);
  grid_free(&g);
}

/* Mass: an optimum (interior) mass minimises COT (text of 4.1: "for low internal
 * damping and high stiffness, the optimum mass can minimize COT"; viscous: "flexible
 * bodies with low internal damping and optimum mass"). */
static int argmin_positive(const Grid* g, int e, int k, int n) {
  int bm = -1;
  for (int m = 0; m < n; ++m) {
    double c = COT(g, e, k, m);
    if (c > 0 && (bm < 0 || c < COT(g, e, k, bm))) bm = m;
  }
  return bm;
}

static void test_t2_optimum_mass(void) {
  Grid g;
  const char* axes[] = {"environment.kind=dry,viscous", "body.stiffness=0.5,8",
                        "body.mass=0.1,0.5,2,6,12", NULL};
  const char* sets[] = {"body.damping=0", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "b = 0, L = 0.5 m");
  int dry_soft = argmin_positive(&g, 0, 0, 5), dry_stiff = argmin_positive(&g, 0, 1, 5);
  int visc_soft = argmin_positive(&g, 1, 0, 5);
  printf("  COT minimum over M: dry k=0.5 at index %d, dry k=8 at %d, viscous k=0.5 at %d\n",
         dry_soft, dry_stiff, visc_soft);
  /* viscous, flexible, undamped: an interior optimum mass, as the paper says */
  UL_CHECK(visc_soft > 0 && visc_soft < 4);
  /* MODEL DIFFERS (dry): with high stiffness COT falls monotonically with mass (the
     heaviest body is the cheapest) and the lightest body reverses (COT < 0); the
     interior optimum appears with LOW stiffness (k = 0.5: minimum at 2 kg) */
  UL_CHECK(dry_stiff == 4);
  UL_CHECK(COT(&g, 0, 1, 0) < 0);
  for (int m = 2; m < 5; ++m) UL_CHECK(COT(&g, 0, 1, m) < COT(&g, 0, 1, m - 1));
  UL_CHECK(dry_soft > 0 && dry_soft < 4);
  grid_free(&g);
}

/* ---- table 3: frictional anisotropy (figures 6, 7) ----------------------------------------- */

static const char* kAniso = "environment.mu_n+environment.c_n=0.14,0.7,1.4,3";

/* Dry: short bodies gain from high anisotropy; at low anisotropy longer bodies are better. */
static void test_t3_dry_anisotropy_length(void) {
  Grid g;
  const char* axes[] = {kAniso, "body.length=0.1,0.3,1", NULL};
  const char* sets[] = {"environment.kind=dry", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "dry, M = 0.35 kg, k = 1, b = 0.1");
  /* short body (L = 0.1): COT at ratio 42.8 below COT at ratio 2 */
  UL_CHECK(COT(&g, 3, 0) > 0 && COT(&g, 3, 0) < fabs(COT(&g, 0, 0)));
  /* high anisotropy: the shorter the cheaper (figure 6a caption) */
  UL_CHECK(COT(&g, 3, 0) < COT(&g, 3, 1) && COT(&g, 3, 1) < COT(&g, 3, 2));
  /* lower anisotropy (ratio 10): only the long body goes forward, so longer is better */
  UL_CHECK(COT(&g, 1, 0) < 0 && COT(&g, 1, 1) < 0 && COT(&g, 1, 2) > 0);
  /* MODEL DIFFERS at the lowest ratio (2): every length reverses (polychaete-like,
     COT < 0); |COT| still falls with length */
  for (int l = 0; l < 3; ++l) UL_CHECK(COT(&g, 0, l) < 0);
  UL_CHECK(fabs(COT(&g, 0, 2)) < fabs(COT(&g, 0, 1)) && fabs(COT(&g, 0, 1)) < fabs(COT(&g, 0, 0)));
  grid_free(&g);
}

/* Dry: light bodies have low COT when the ratio is above 10 (figure 6c) and are the
 * ones sensitive to anisotropy. */
static void test_t3_dry_anisotropy_mass(void) {
  Grid g;
  const char* axes[] = {kAniso, "body.mass=0.1,1,12", NULL};
  const char* sets[] = {"environment.kind=dry", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "dry, L = 0.5 m, k = 1, b = 0.1");
  /* the light body's COT changes more across the ratios than the heavy body's */
  double lo_l = INFINITY, hi_l = -INFINITY, lo_h = INFINITY, hi_h = -INFINITY;
  for (int r = 0; r < 4; ++r) {
    lo_l = fmin(lo_l, COT(&g, r, 0));
    hi_l = fmax(hi_l, COT(&g, r, 0));
    lo_h = fmin(lo_h, COT(&g, r, 2));
    hi_h = fmax(hi_h, COT(&g, r, 2));
  }
  printf("  spread of COT over the ratios: light %.4g, heavy %.4g\n", hi_l - lo_l, hi_h - lo_h);
  UL_CHECK(hi_l - lo_l > hi_h - lo_h);
  /* ratio 42.8: the light body goes forward and is (barely) the cheapest: COT within
     1% of, or below, the heavy body's, and below the 1 kg body's */
  UL_CHECK(COT(&g, 3, 0) > 0 && COT(&g, 3, 0) < 1.01 * COT(&g, 3, 2));
  UL_CHECK(COT(&g, 3, 0) < COT(&g, 3, 1));
  /* MODEL DIFFERS at ratio 20 (> 10): the light body reverses (COT < 0) while the
     heavy one goes forward */
  UL_CHECK(COT(&g, 2, 0) < 0 && COT(&g, 2, 2) > 0);
  grid_free(&g);
}

/* Viscous: a long body with high anisotropy is cheapest; efficiency grows with the ratio. */
static void test_t3_viscous_long_high_anisotropy(void) {
  Grid g;
  const char* axes[] = {kAniso, "body.length=0.1,0.3,1", NULL};
  const char* sets[] = {"environment.kind=viscous", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "viscous, M = 0.35 kg, k = 1, b = 0.1");
  /* at L = 1 m COT falls as the ratio grows, and the minimum of the grid is there */
  for (int r = 1; r < 4; ++r) UL_CHECK(COT(&g, r, 2) < COT(&g, r - 1, 2));
  for (int r = 0; r < 4; ++r) {
    for (int l = 0; l < 3; ++l) UL_CHECK(COT(&g, r, l) >= COT(&g, 3, 2));
  }
  /* efficiency grows with the ratio at every length (figure 7b) */
  for (int l = 0; l < 3; ++l) {
    for (int r = 1; r < 4; ++r) UL_CHECK(EFF(&g, r, l) > EFF(&g, r - 1, l));
  }
  grid_free(&g);
}

/* ---- table 4: amplitude and frequency (figures 8, 9) ---------------------------------------- */

static const char* kAmp = "gait.amplitude_deg=10,20,30,40";
static const char* kOmega =
    "gait.omega=1.5707963267948966,3.1415926535897931,12.566370614359172,25.132741228718345";

/* Dry: high amplitude minimises COT at any frequency (both rows of table 4 for dry). */
static void test_t4_dry_high_amplitude(void) {
  Grid g;
  const char* axes[] = {kAmp, kOmega, NULL};
  const char* sets[] = {"environment.kind=dry", "run.end=10", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "dry, L = 0.5 m, M = 0.35 kg, window [0, 10] s");
  int nhigh = 0;
  for (int w = 0; w < 4; ++w) {
    int ba = 0;
    for (int a = 1; a < 4; ++a) {
      if (COT(&g, a, w) > 0 && (COT(&g, ba, w) <= 0 || COT(&g, a, w) < COT(&g, ba, w))) ba = a;
    }
    printf("  dry omega=%s: min COT at a=%s deg\n", g.plan.axes[1].values[w], g.plan.axes[0].values[ba]);
    nhigh += ba >= 2;
  }
  /* the cheapest amplitude is 30 or 40 deg at every frequency */
  UL_CHECK(nhigh == 4);
  grid_free(&g);
}

/* Viscous: low amplitude and low frequency with a long body minimise COT. */
static void test_t4_viscous_low_amplitude_low_frequency(void) {
  Grid g;
  const char* axes[] = {kAmp, kOmega, NULL};
  const char* sets[] = {"environment.kind=viscous", "body.length=1", "run.end=10", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "viscous, L = 1 m, M = 0.35 kg, window [0, 10] s");
  double best = INFINITY;
  int ba = -1, bw = -1;
  for (int a = 0; a < 4; ++a) {
    for (int w = 0; w < 4; ++w) {
      if (COT(&g, a, w) > 0 && COT(&g, a, w) < best) {
        best = COT(&g, a, w);
        ba = a;
        bw = w;
      }
    }
  }
  printf("  viscous: min COT %.4g at a=%s deg, omega=%s\n", best,
         ba >= 0 ? g.plan.axes[0].values[ba] : "-", bw >= 0 ? g.plan.axes[1].values[bw] : "-");
  UL_CHECK(bw == 0);      /* the lowest frequency */
  UL_CHECK(ba >= 0 && ba <= 1); /* a low amplitude (10 or 20 deg) */
  /* COT grows with frequency at every amplitude (figure 8d) */
  for (int a = 0; a < 4; ++a) {
    for (int w = 1; w < 4; ++w) UL_CHECK(COT(&g, a, w) > COT(&g, a, w - 1));
  }
  grid_free(&g);
}

/* Both media: efficient locomotion needs low frequencies (figure 9). */
static void test_t4_efficiency_low_frequency(void) {
  Grid g;
  const char* axes[] = {"environment.kind=dry,viscous", kOmega, NULL};
  const char* sets[] = {"run.end=10", NULL};
  UL_CHECK(grid_run(&g, sets, axes));
  grid_print(&g, "a = 30 deg, L = 0.5 m, window [0, 10] s");
  for (int e = 0; e < 2; ++e) {
    int bw = 0;
    for (int w = 1; w < 4; ++w) {
      if (EFF(&g, e, w) > EFF(&g, e, bw)) bw = w;
    }
    printf("  %s: max efficiency %.4g at omega=%s\n", g.plan.axes[0].values[e], EFF(&g, e, bw),
           g.plan.axes[1].values[bw]);
  }
  /* dry: efficiency falls with frequency, the lowest is the most efficient */
  for (int w = 1; w < 4; ++w) UL_CHECK(EFF(&g, 0, w) < EFF(&g, 0, w - 1));
  /* MODEL DIFFERS (viscous): efficiency RISES with frequency (viscous COT_min = c_t L v / M
     grows with the speed faster than COT does), the highest frequency is the most efficient */
  for (int w = 1; w < 4; ++w) UL_CHECK(EFF(&g, 1, w) > EFF(&g, 1, w - 1));
  grid_free(&g);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_t2_dry_zero_damping_low_cot_all_lengths);
  UL_RUN(test_t2_dry_damped_stiff_long);
  UL_RUN(test_t2_dry_polychaete_low_stiffness_high_damping);
  UL_RUN(test_t2_viscous_low_damping_low_stiffness_long);
  UL_RUN(test_t2_optimum_mass);
  UL_RUN(test_t3_dry_anisotropy_length);
  UL_RUN(test_t3_dry_anisotropy_mass);
  UL_RUN(test_t3_viscous_long_high_anisotropy);
  UL_RUN(test_t4_dry_high_amplitude);
  UL_RUN(test_t4_viscous_low_amplitude_low_frequency);
  UL_RUN(test_t4_efficiency_low_frequency);
  return ul_test_finish();
}
