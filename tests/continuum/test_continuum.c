/* The continuum check (issue 18): a light viscous chain of n links with joint stiffness
 * k = A n / L tends, as n grows, to a free elastic filament of bending stiffness A whose end
 * slope is driven, for which the small-amplitude theory (filament.h: Wiggins & Goldstein
 * 1998; Lauga 2007) gives the mean speed and power in closed form.
 *
 *   theory_*   the theory checks itself: the closed form satisfies its equation and boundary
 *              conditions; a direct time-domain solution of the linear PDE (finite
 *              differences, BDF2, from rest) gives the same means; the limits Sp -> 0 (rigid
 *              rod: p -> 1/24, u -> Sp^4/576) and Sp -> inf (semi-infinite filament); the
 *              linearised discrete chain converges to it at first order in 1/n.
 *   model_*    the native model (inertialess, body.inertia = off) against the linearised
 *              discrete chain at the same n: what is left is the O(a^2) of finite amplitude.
 *   slow_study the convergence study (label slow, ~5 min): Sp = 2, 4, 8; n = 8 ... 128; two
 *              amplitudes (0.02, 0.04) to remove the O(a^2) term; observed order in n,
 *              Richardson extrapolation, against the theory. Prints the README's table.
 *
 * The body: L = 1 m, c_n = 3, c_t = 0.07 N s/m^2, omega = 2 pi, b = 0, A = c_n omega L^4 /
 * Sp^4 (Sp = 2 is the light filament of issue 18: k = 37.7 N m/rad at n = 32), measured
 * in the periodic steady state (run.protocol = periodic, run.periodic_tol = 1e-6: the
 * slowest elastic mode of a floppy filament decays over ~20 cycles at Sp = 8, and the
 * default 1e-4 leaves 5e-5 of its transient in the speed).
 *
 * Units of the comparison: U = (c_n - c_t)/c_t omega a^2 L u, P = c_n omega^2 a^2 L^3 p.
 * Usage: test_continuum [FILTER]; the slow study only when FILTER contains "slow".
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "filament.h"
#include "ul/core.h"
#include "ul_test.h"

#define CN 3.0
#define CT 0.07
#define OMEGA (2.0 * UL_PI)

/* ---- the theory checks itself --------------------------------------------------------------- */

static void theory_closed_form_solves_its_problem(void) {
  static const double sps[] = {0.5, 2.0, 8.0, 40.0};
  for (int s = 0; s < 4; ++s) {
    ulfilShape sh;
    UL_CHECK(ulfil_solve(sps[s], 0.0, &sh) == 0);
    const double sp4 = pow(sps[s], 4.0);
    /* boundary conditions, relative to the size of the terms (|w'(1)| = 1) */
    UL_CHECK(cabs(ulfil_w(&sh, 0.0, 2)) < 1e-12 * sps[s] * sps[s]);
    UL_CHECK(cabs(ulfil_w(&sh, 0.0, 3)) < 1e-12 * pow(sps[s], 3.0));
    UL_CHECK(cabs(ulfil_w(&sh, 1.0, 1) + I) < 1e-12);
    UL_CHECK(cabs(ulfil_w(&sh, 1.0, 3)) < 1e-12 * pow(sps[s], 3.0));
    /* two exact identities of the linear problem (multiply zeta y_t = -A y_ssss by y_s or
       y_t and integrate by parts with the four conditions): zeta int y_t y_s = (A/2)
       y_ss(L)^2, the propulsion is set by the bending moment at the driven end alone;
       zeta int y_t^2 = A y_ss(L) y_st(L) - d/dt (A/2) int y_ss^2, the mean power is the
       actuator's. In the units of filament.h: u = |w''(1)|^2 / (4 Sp^4), p = Re w''(1) /
       (2 Sp^4). */
    double u, p;
    ulfil_means(sps[s], &u, &p);
    const double complex m1 = ulfil_w(&sh, 1.0, 2);
    UL_CHECK_NEAR(u, creal(m1 * conj(m1)) / (4.0 * sp4), 0.0, 1e-10);
    UL_CHECK_NEAR(p, creal(m1) / (2.0 * sp4), 0.0, 1e-10);
    /* the equation w'''' = -i Sp^4 w at a few points */
    for (double xi = 0.0; xi <= 1.0; xi += 0.125) {
      const double complex r = ulfil_w(&sh, xi, 4) + I * sp4 * ulfil_w(&sh, xi, 0);
      UL_CHECK(cabs(r) <= 1e-10 * (cabs(ulfil_w(&sh, xi, 4)) + 1e-300) + 1e-12 * sp4);
    }
  }
}

/* The time-domain solution at (m, 20 m) and (2m, 40m) (both errors second order),
 * Richardson-combined, against the closed form. Sp = 4 needs 30 periods (its slowest
 * elastic mode decays by exp(-2 pi 0.122) per period). */
static void theory_against_the_pde(void) {
  static const double sps[] = {1.0, 2.0, 4.0};
  static const int periods[] = {6, 8, 30};
  for (int s = 0; s < 3; ++s) {
    double u, p, u1, p1, u2, p2;
    ulfil_means(sps[s], &u, &p);
    UL_CHECK(ulfil_pde_means(sps[s], 100, 2000, periods[s], &u1, &p1) == 0);
    UL_CHECK(ulfil_pde_means(sps[s], 200, 4000, periods[s], &u2, &p2) == 0);
    const double ue = u2 + (u2 - u1) / 3.0, pe = p2 + (p2 - p1) / 3.0;
    printf("    Sp %g: closed form u %.9g p %.9g; PDE 200 cells: %+.1e %+.1e, extrapolated "
           "%+.1e %+.1e\n", sps[s], u, p, u2 / u - 1, p2 / p - 1, ue / u - 1, pe / p - 1);
    /* the finest grid within 3e-4 (observed 1.0e-4 .. 1.6e-4: second order in h and dt), the
       extrapolation within 1e-5 (observed 2e-6 at Sp = 1, 5e-8 at Sp = 2 and 4) */
    UL_CHECK_NEAR(u2, u, 0.0, 3e-4);
    UL_CHECK_NEAR(p2, p, 0.0, 3e-4);
    UL_CHECK_NEAR(ue, u, 0.0, 1e-5);
    UL_CHECK_NEAR(pe, p, 0.0, 1e-5);
  }
}

static void theory_limits(void) {
  /* Sp -> 0: rigid rod; the next terms are O(Sp^8) relative (observed: 4e-6 at 0.5) */
  double u, p;
  ulfil_means(0.25, &u, &p);
  UL_CHECK_NEAR(u * 576.0 / pow(0.25, 4.0), 1.0, 1e-7, 0.0);
  UL_CHECK_NEAR(p * 24.0, 1.0, 1e-7, 0.0);
  ulfil_means(0.5, &u, &p);
  UL_CHECK_NEAR(u * 576.0 / pow(0.5, 4.0), 1.0, 1e-5, 0.0);
  UL_CHECK_NEAR(p * 24.0, 1.0, 1e-5, 0.0);
  /* Sp -> inf: the free end sees exp(-Sp cos(3 pi / 8)) of the wave: 2e-7 at Sp = 40 */
  double ui, pi;
  ulfil_semi_infinite(&ui, &pi);
  printf("    semi-infinite: u_inf %.12g, p_inf %.12g\n", ui, pi);
  ulfil_means(40.0, &u, &p);
  UL_CHECK_NEAR(u * 40.0 * 40.0, ui, 0.0, 1e-6);
  UL_CHECK_NEAR(p * pow(40.0, 3.0), pi, 0.0, 1e-6);
  ulfil_means(16.0, &u, &p);
  UL_CHECK_NEAR(u * 16.0 * 16.0, ui, 0.0, 1e-4);
  UL_CHECK_NEAR(p * pow(16.0, 3.0), pi, 0.0, 1e-4);
  UL_CHECK(ui > 0.0 && pi > 0.0);
}

/* Two Richardson levels for x_n = x (1 + c1/n + c2/n^2 + ...) from n, 2n, 4n. */
static double richardson2(double xn, double x2n, double x4n) {
  const double r1a = 2.0 * x2n - xn, r1b = 2.0 * x4n - x2n;
  return (4.0 * r1b - r1a) / 3.0;
}

/* The linearised discrete chain converges to the continuum at first order in 1/n, and the
 * coefficient is that of the driven link: c1 = lim n (u_n / u - 1) = (1/2) d ln u / d lambda
 * (ulfil_means_shifted), the same for p. */
static void theory_discrete_chain_converges(void) {
  static const double sps[] = {2.0, 4.0, 8.0};
  for (int s = 0; s < 3; ++s) {
    double u, p, un[3], pn[3];
    ulfil_means(sps[s], &u, &p);
    for (int i = 0; i < 3; ++i) UL_CHECK(ulfil_chain_means(128 << i, sps[s], &un[i], &pn[i]) == 0);
    const double ou = log2((un[0] - un[1]) / (un[1] - un[2]));
    const double op = log2((pn[0] - pn[1]) / (pn[1] - pn[2]));
    const double ue = richardson2(un[0], un[1], un[2]), pe = richardson2(pn[0], pn[1], pn[2]);
    /* c1 from n e_n = c1 + c2 / n at n = 256, 512 */
    const double cu = 2.0 * 512.0 * (un[2] / u - 1) - 256.0 * (un[1] / u - 1);
    const double cp = 2.0 * 512.0 * (pn[2] / p - 1) - 256.0 * (pn[1] / p - 1);
    const double h = 1e-5;
    double up, pp, um, pm;
    ulfil_means_shifted(sps[s], h, &up, &pp);
    ulfil_means_shifted(sps[s], -h, &um, &pm);
    const double du = 0.5 * (up - um) / (2.0 * h) / u, dp = 0.5 * (pp - pm) / (2.0 * h) / p;
    printf("    Sp %g: n = 512: u %+.3e p %+.3e relative to the continuum; orders %.3f %.3f; "
           "extrapolated %+.1e %+.1e; c1 %.5f %.5f, driven link at its midpoint %.5f %.5f\n",
           sps[s], un[2] / u - 1, pn[2] / p - 1, ou, op, ue / u - 1, pe / p - 1, cu, cp, du, dp);
    UL_CHECK(fabs(ou - 1.0) < 0.05 && fabs(op - 1.0) < 0.05);
    UL_CHECK_NEAR(ue, u, 0.0, 1e-5); /* observed 5e-8 (Sp 2) .. 4e-6 (Sp 8) */
    UL_CHECK_NEAR(pe, p, 0.0, 1e-5);
    UL_CHECK_NEAR(cu, du, 0.0, 2e-3); /* the estimate of c1 carries O(1/n^2) */
    UL_CHECK_NEAR(cp, dp, 0.0, 2e-3);
  }
}

/* ---- the model ------------------------------------------------------------------------------- */

typedef struct Run {
  double u, p;     /* speed and power in the units of the theory */
  double speed, power; /* m/s, W; power = (W - dU) / duration, the dissipation the energy
                          balance implies (see ledger) */
  double ledger;   /* the ledger's own dissipation against it, Ed / (W - dU) - 1 */
  long steps;
  int cycles;
  double wall;     /* s (printed only) */
  int ok;
} Run;

static double wall_now(void) {
  struct timespec ts;
  timespec_get(&ts, TIME_UTC);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static ulParams filament(int n, double sp, double a) {
  ulParams p = ul_params_default();
  p.nlink = n;
  p.length = 1.0;
  p.mass = 1e-3;
  p.env = UL_ENV_VISCOUS;
  p.c_t = CT;
  p.c_n = CN;
  p.omega = OMEGA;
  p.amplitude = a;
  const double bend = CN * OMEGA / pow(sp, 4.0); /* A, N m^2 (L = 1) */
  for (int j = 0; j < n - 1; ++j) {
    p.stiffness[j] = bend * n; /* k = A n / L */
    p.damping[j] = 0.0;
  }
  p.inertia = 0;
  p.protocol = UL_PROTOCOL_PERIODIC;
  p.periodic_tol = 1e-6;
  return p;
}

static Run model(int n, double sp, double a) {
  Run r;
  memset(&r, 0, sizeof r);
  const ulParams p = filament(n, sp, a);
  ulResult res;
  char err[256] = "";
  const double t0 = wall_now();
  const ulStatus st = ul_run(&p, NULL, NULL, NULL, &res, err, sizeof err);
  r.wall = wall_now() - t0;
  if (st != UL_OK) {
    fprintf(stderr, "    run n = %d Sp = %g a = %g failed: %s\n", n, sp, a, err);
    return r;
  }
  r.ok = res.settled;
  r.speed = res.metrics.speed;
  /* The power from the actuator work: in the inertialess model the integrated dissipation
     drifts from the balance at large n (README, "Many links": 5e-4 at n = 128 whatever
     run.rtol), while the work and the positions do not; in the periodic state dU ~ 1e-6 W. */
  const ulMetrics* m = &res.metrics;
  r.power = (m->work - m->delta_u) / m->duration;
  r.ledger = m->dissipated / (m->work - m->delta_u) - 1.0;
  r.u = r.speed * CT / ((CN - CT) * OMEGA * a * a);
  r.p = r.power / (CN * OMEGA * OMEGA * a * a);
  r.steps = res.stats.steps;
  r.cycles = res.cycles_run;
  return r;
}

/* A short chain against its own linearisation: the difference is the O(a^2) of finite
 * amplitude, ~1e-3 at a = 0.02 (measured: speed -7e-4, power -3e-4 at n = 8, Sp = 2; it
 * scales with a^2: halving a quarters it). */
static void model_matches_linear_chain(void) {
  static const int ns[] = {8, 16};
  for (int i = 0; i < 2; ++i) {
    const Run r1 = model(ns[i], 2.0, 0.02), r2 = model(ns[i], 2.0, 0.01);
    UL_CHECK(r1.ok && r2.ok);
    double ul, pl;
    UL_CHECK(ulfil_chain_means(ns[i], 2.0, &ul, &pl) == 0);
    const double u0 = (4.0 * r2.u - r1.u) / 3.0, p0 = (4.0 * r2.p - r1.p) / 3.0;
    printf("    n = %d, Sp 2: a = 0.02: u %+.2e p %+.2e; a = 0.01: u %+.2e p %+.2e; a -> 0: "
           "u %+.1e p %+.1e relative to the linear chain\n", ns[i], r1.u / ul - 1, r1.p / pl - 1,
           r2.u / ul - 1, r2.p / pl - 1, u0 / ul - 1, p0 / pl - 1);
    UL_CHECK_NEAR(r1.u, ul, 0.0, 3e-3);
    UL_CHECK_NEAR(r1.p, pl, 0.0, 3e-3);
    /* the finite-amplitude part is O(a^2): the a -> 0 extrapolation agrees to 1e-5 */
    UL_CHECK_NEAR(u0, ul, 0.0, 1e-5);
    UL_CHECK_NEAR(p0, pl, 0.0, 1e-5);
  }
}

/* ---- the convergence study (slow) ------------------------------------------------------------- */

#define NN 5
#define NSP 3

static void slow_study(void) {
  static const int ns[NN] = {8, 16, 32, 64, 128};
  static const double sps[NSP] = {2.0, 4.0, 8.0};
  const double a1 = 0.02, a2 = 0.04;
  for (int s = 0; s < NSP; ++s) {
    const double sp = sps[s];
    double ut, pt;
    ulfil_means(sp, &ut, &pt);
    const double uscale = (CN - CT) / CT * OMEGA; /* U / a^2 = uscale u (L = 1) */
    const double pscale = CN * OMEGA * OMEGA;     /* P / a^2 = pscale p */
    double u0[NN], p0[NN], ulin[NN], plin[NN];
    printf("\nSp = %g (k = %.6g N m/rad x n/32; theory: U/a^2 = %.7g m/s, P/a^2 = %.7g W)\n\n", sp,
           CN * OMEGA / pow(sp, 4.0) * 32.0, uscale * ut, pscale * pt);
    printf("| n | U/a^2 [m/s] | vs theory | vs linear chain | P/a^2 [W] | vs theory | vs linear "
           "chain | a = 0.04 vs 0.02: U, P | ledger | steps | cycles | wall [s] |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; i < NN; ++i) {
      const Run r1 = model(ns[i], sp, a1), r2 = model(ns[i], sp, a2);
      UL_CHECK(r1.ok && r2.ok);
      double ul, pl;
      UL_CHECK(ulfil_chain_means(ns[i], sp, &ul, &pl) == 0);
      ulin[i] = ul;
      plin[i] = pl;
      /* U/a^2 = u0 + c a^2: remove c with the two amplitudes */
      u0[i] = (r1.u * a2 * a2 - r2.u * a1 * a1) / (a2 * a2 - a1 * a1);
      p0[i] = (r1.p * a2 * a2 - r2.p * a1 * a1) / (a2 * a2 - a1 * a1);
      printf("| %d | %.7g | %+.3e | %+.1e | %.7g | %+.3e | %+.1e | %+.2e, %+.2e | %+.0e | %ld | %d "
             "| %.1f |\n", ns[i], uscale * u0[i], u0[i] / ut - 1, u0[i] / ul - 1, pscale * p0[i],
             p0[i] / pt - 1, p0[i] / pl - 1, r2.u / r1.u - 1, r2.p / r1.p - 1, r1.ledger,
             r1.steps + r2.steps, r1.cycles + r2.cycles, r1.wall + r2.wall);
      fflush(stdout);
      /* each n: the chain is its linearisation up to the integration (and transient) error */
      UL_CHECK_NEAR(u0[i], ul, 0.0, 1e-4);
      UL_CHECK_NEAR(p0[i], pl, 0.0, 1e-4);
    }
    /* observed order from the three finest; Richardson with the expansion of the linear
       chain (theory_discrete_chain_converges): x_n = x (1 + c1/n + c2/n^2 + ...), two
       levels from n = 32, 64, 128, and one level (order 1) from 64, 128 */
    const double ou = log2((u0[2] - u0[3]) / (u0[3] - u0[4]));
    const double op = log2((p0[2] - p0[3]) / (p0[3] - p0[4]));
    const double ue = richardson2(u0[2], u0[3], u0[4]), pe = richardson2(p0[2], p0[3], p0[4]);
    const double ue1 = 2.0 * u0[4] - u0[3], pe1 = 2.0 * p0[4] - p0[3];
    printf("| observed order (32, 64, 128) | %.3f | | | %.3f | | | | | | | |\n", ou, op);
    printf("| Richardson, order 1 (64, 128) | %.7g | %+.1e | | %.7g | %+.1e | | | | | | |\n",
           uscale * ue1, ue1 / ut - 1, pscale * pe1, pe1 / pt - 1);
    printf("| Richardson, orders 1 + 2 (32, 64, 128) | %.7g | **%+.1e** | | %.7g | **%+.1e** | | | | "
           "| | |\n", uscale * ue, ue / ut - 1, pscale * pe, pe / pt - 1);
    const double uel = richardson2(ulin[2], ulin[3], ulin[4]);
    const double pel = richardson2(plin[2], plin[3], plin[4]);
    printf("| linear chain, orders 1 + 2 (32, 64, 128) | %.7g | %+.1e | | %.7g | %+.1e | | | | | | |\n",
           uscale * uel, uel / ut - 1, pscale * pel, pel / pt - 1);
    printf("| theory | %.7g | | | %.7g | | | | | | | |\n", uscale * ut, pscale * pt);
    fflush(stdout);
    /* first order in 1/n; at Sp = 8 the 1/n^2 term still shows at n = 32 (the linear
       chain: orders 1.08 and 1.14 there) */
    UL_CHECK(fabs(ou - 1.0) < 0.2 && fabs(op - 1.0) < 0.2);
    /* the extrapolation against the theory: what is left is the chain's 1/n^3 term, the
       same in the linear chain (its extrapolation from the same n, printed: off by 5e-6 at
       Sp 2 .. 2.5e-4 at Sp 8 (power); from n = 128 ... 512 by < 4e-6, see
       theory_discrete_chain_converges): the model's extrapolation within 5e-5 of the linear
       chain's, and both within 4e-4 of the theory */
    UL_CHECK_NEAR(ue, uel, 0.0, 5e-5);
    UL_CHECK_NEAR(pe, pel, 0.0, 5e-5);
    UL_CHECK_NEAR(ue, ut, 0.0, 4e-4);
    UL_CHECK_NEAR(pe, pt, 0.0, 4e-4);
  }
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(theory_closed_form_solves_its_problem);
  UL_RUN(theory_against_the_pde);
  UL_RUN(theory_limits);
  UL_RUN(theory_discrete_chain_converges);
  UL_RUN(model_matches_linear_chain);
  if (argc > 1 && strstr(argv[1], "slow")) UL_RUN(slow_study);
  return ul_test_finish();
}
