/* Inertia on and off (issue 18): the inertialess model (body.inertia = off) against the
 * paper's equations on the viscous scenes, and inertia on with M -> 0 converging to it.
 *
 *   celegans_on_off   rows a-d: speed, COT and power agree to better than 0.1% (measured
 *                     over [0.5, 1.0] s: one cycle of the periodic state, which every row
 *                     reaches within its first cycle; the default [0, 20] s window gives the
 *                     same to 2 digits, `undulab bench --inertia-study`). Rows e and f: the
 *                     power agrees to 0.03%, but speed and COT differ by 4.5-6.3%: their
 *                     speed is a small residue of a nearly reciprocal stroke (floppy joints,
 *                     k ~ b omega / 10), and the O(m omega / c_n l) ~ 0.5% that inertia
 *                     changes in the stroke moves it by that much. That this is inertia and
 *                     not a defect of either model is mass_to_zero's first case.
 *   light_filament    issue 18's light filament (N = 32, M = 1 g): 0.2% apart in the
 *                     periodic state (m omega / c_n l = 2e-3)
 *   mass_to_zero      inertia on with M = M0 10^-k against inertia off: the difference falls
 *                     by 10 per decade (first order in M) on celegans_e, the light filament
 *                     and base_viscous (whose heavy body, m omega / c_n l = 1.5, reaches the
 *                     asymptotic rate from M0 / 1e4 on)
 * Tolerances are stated at each check with the measured values.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ul/core.h"
#include "ul/scene.h"
#include "ul_test.h"

static ulParams scene(const char* name) {
  char path[1024], err[512] = "";
  snprintf(path, sizeof path, "%s/%s", UL_SCENES_DIR, name);
  ulsScene sc;
  ulStatus st = uls_scene_load(path, &sc, err, sizeof err);
  if (st == UL_OK) st = uls_scene_finish(&sc, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    %s: %s\n", name, err);
  UL_CHECK(st == UL_OK);
  return sc.params;
}

static ulMetrics run(ulParams p, int inertia, double mass_scale) {
  p.inertia = inertia;
  p.mass *= mass_scale;
  ulResult r;
  char err[512] = "";
  const ulStatus st = ul_run(&p, NULL, NULL, NULL, &r, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "    run failed: %s\n", err);
  UL_CHECK(st == UL_OK);
  if (st != UL_OK) memset(&r, 0, sizeof r);
  return r.metrics;
}

static double rel(double off, double on) { return off / on - 1.0; }

static void celegans_on_off(void) {
  static const char* const rows = "abcdef";
  for (int i = 0; i < 6; ++i) {
    char name[32];
    snprintf(name, sizeof name, "celegans_%c.ini", rows[i]);
    ulParams p = scene(name);
    p.t_start = 0.5;
    p.t_end = 1.0;
    const ulMetrics on = run(p, 1, 1.0), off = run(p, 0, 1.0);
    const double dv = rel(off.speed, on.speed), dc = rel(off.cot, on.cot);
    const double dp = rel(off.power, on.power);
    printf("    %s: off/on - 1: speed %+.2e, COT %+.2e, power %+.2e\n", name, dv, dc, dp);
    if (i < 4) {
      /* measured: at most 6.7e-4 (row c, speed) */
      UL_CHECK(fabs(dv) < 1e-3 && fabs(dc) < 1e-3 && fabs(dp) < 1e-3);
    } else {
      /* measured (c_t fitted from table 1): power -2.5e-6 / -1.9e-6; speed -1.18e-3 /
         -1.59e-3, inertia (mass_to_zero): the floppy rows' speed, a small residue of a
         nearly reciprocal stroke, feels it 500x more than their power */
      UL_CHECK(fabs(dp) < 1e-4);
      UL_CHECK(fabs(dv) > 5e-4 && fabs(dv) < 5e-3);
    }
  }
}

static void light_filament(void) {
  ulParams p = scene("light_filament.ini");
  p.t_start = 1.0; /* the periodic state from the second cycle on (slowest mode: e^-12 per cycle) */
  p.t_end = 2.0;
  const ulMetrics on = run(p, 1, 1.0), off = run(p, 0, 1.0);
  const double dv = rel(off.speed, on.speed), dp = rel(off.power, on.power);
  printf("    light filament: off/on - 1: speed %+.2e, power %+.2e\n", dv, dp);
  /* measured -1.8e-3 and -1.7e-3: m omega / (c_n l) = 2.1e-3 */
  UL_CHECK(fabs(dv) < 3e-3 && fabs(dp) < 3e-3);
}

/* Mean power from the energy balance, (W - dU) / duration: the inertialess model's
 * integrated dissipation carries a bias of its own at many links (4e-6 of the power at
 * N = 32, README "Many links and the low-Reynolds limit"), which would show in the
 * differences below at M0 1e-2; the work and the positions do not. */
static double balance_power(const ulMetrics* m) { return (m->work - m->delta_u) / m->duration; }

/* The difference on - off at M0 10^-k for k = k0 .. k1: its decay per decade. */
static void mass_sequence(const char* name, double t_start, double t_end, int k0, int k1) {
  ulParams p = scene(name);
  p.t_start = t_start;
  p.t_end = t_end;
  const ulMetrics off = run(p, 0, 1.0);
  double dv_prev = 0.0, dp_prev = 0.0;
  for (int k = k0; k <= k1; ++k) {
    const ulMetrics on = run(p, 1, pow(10.0, -k));
    const double dv = on.speed - off.speed, dp = balance_power(&on) - balance_power(&off);
    if (k > k0) {
      const double ov = log10(dv_prev / dv), op = log10(dp_prev / dp);
      printf("    %s, M = M0 1e-%d: on/off - 1: speed %+.3e, power %+.3e; orders %.3f %.3f\n",
             name, k, dv / off.speed, dp / off.power, ov, op);
      /* first order in M; the last decade of each case measured within 0.002 of 1 */
      if (k == k1) UL_CHECK(fabs(ov - 1.0) < 0.02 && fabs(op - 1.0) < 0.02);
      UL_CHECK(fabs(ov - 1.0) < 0.15 && fabs(op - 1.0) < 0.15);
    } else {
      printf("    %s, M = M0 1e-%d: on/off - 1: speed %+.3e, power %+.3e\n", name, k,
             dv / off.speed, dp / off.power);
    }
    dv_prev = dv;
    dp_prev = dp;
  }
}

static void mass_to_zero(void) {
  mass_sequence("celegans_e.ini", 0.5, 1.0, 0, 2); /* at 1e-3 the power difference, 3e-9, is at the integrator's level */
  mass_sequence("light_filament.ini", 1.0, 2.0, 0, 2);
  mass_sequence("base_viscous.ini", 0.0, 2.0, 4, 6);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(celegans_on_off);
  UL_RUN(light_filament);
  UL_RUN(mass_to_zero);
  return ul_test_finish();
}
