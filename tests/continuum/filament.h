/* Small-amplitude theory of a free elastic filament in a viscous (resistive-force) medium
 * whose end slope is driven: the reference of the continuum check (tests/continuum). It
 * is written from the physics alone and uses nothing of core/ (no ul/core.h), so that the
 * model and its reference cannot share a mistake.
 *
 * The filament. Arc length s in [0, L]; s = 0 is the free end (link 1's free end P_0 of the
 * chain), s = L the driven end (the tip P_N of the driven link N). Lateral displacement
 * y(s, t) << L, bending stiffness A (N m^2), drag per unit length zeta_par = c_t along and
 * zeta_perp = c_n across the filament (N s/m^2), no inertia. Lateral force balance at first
 * order in the amplitude (Wiggins & Goldstein, PRL 80:3879, 1998; Lauga, PRE 75:041916,
 * 2007):
 *     zeta_perp y_t = -A y_ssss
 * with four boundary conditions:
 *     s = 0 (free end):    y_ss = 0 (no moment),  y_sss = 0 (no shear force)
 *     s = L (driven end):  y_s = a sin(omega t)  (slope prescribed: the driven link's
 *                          absolute angle),  y_sss = 0 (no shear force: the driven end's
 *                          position is free, the actuator applies a torque only)
 * Complex amplitude y = Re[Y(s) e^{i omega t}], Y'(L) = -i a. In xi = s / L,
 * Y = a L w(xi) with
 *     w'''' = -i Sp^4 w,   w''(0) = w'''(0) = 0,   w'(1) = -i,   w'''(1) = 0,
 * the sperm number Sp = L (zeta_perp omega / A)^{1/4}.
 *
 * Mean speed. The force balance along x at second order: per unit length
 * f_x = -zeta_par v_x + (zeta_perp - zeta_par) y_t y_s (v_x: the axial velocity of the
 * material point, itself of second order); no external force along x, so
 *     zeta_par L <v_cx> = (zeta_perp - zeta_par) < int_0^L y_t y_s ds >,
 * and the mean velocity of the centre of mass along +x (from the free end towards the
 * driven end, the chain's "forward") is
 *     U = (zeta_perp - zeta_par) / zeta_par * omega a^2 L * u(Sp),
 *     u = < int y_t y_s ds > / (omega a^2 L^2) = -(1/2) int_0^1 Im[w conj(w')] dxi.
 * Mean dissipated power (the tangential part is of fourth order):
 *     P = < int zeta_perp y_t^2 ds > = zeta_perp omega^2 a^2 L^3 * p(Sp),
 *     p = (1/2) int_0^1 |w|^2 dxi.
 * Limits: Sp -> 0, a rigid rod turning about its middle, w = -i (xi - 1/2): p -> 1/24 and
 * u -> Sp^4 / 576 (first order of the expansion in Sp^4, derived in filament.c); Sp -> inf,
 * a wave confined within L / Sp of the driven end: u -> u_inf / Sp^2, p -> p_inf / Sp^3
 * (semi-infinite filament, ulfil_semi_infinite).
 */
#ifndef UL_FILAMENT_H
#define UL_FILAMENT_H

#include <complex.h>

/* The continuum solution at one sperm number: w(xi) = sum_m c[m] exp(k[m] (xi - x0[m])),
 * x0 = 1 for the roots growing along xi and 0 for the decaying ones (every term <= 1 in
 * modulus on [0, 1], so the 4x4 system is well conditioned at large Sp). */
typedef struct ulfilShape {
  double sp, lambda;
  double complex k[4], c[4];
  double x0[4];
} ulfilShape;

/* Solves the boundary-value problem in closed form; lambda = 0 is the problem of the header
 * (lambda > 0: ulfil_means_shifted). 0 on success, -1 if singular. */
int ulfil_solve(double sp, double lambda, ulfilShape* out);

/* d^deriv w / dxi^deriv at xi (deriv 0..4). */
double complex ulfil_w(const ulfilShape* sh, double xi, int deriv);

/* u(Sp) and p(Sp) of the header, from the closed-form integrals of the exponentials. */
void ulfil_means(double sp, double* u, double* p);

/* The slope prescribed at xi = 1 - lambda instead of the tip, the piece beyond it rigid,
 * to first order in lambda (filament.c): what a chain's driven link of length l does to the
 * continuum at first order in l (lambda = l / 2L). */
void ulfil_means_shifted(double sp, double lambda, double* u, double* p);

/* Sp -> infinity: u ~ u_inf Sp^-2, p ~ p_inf Sp^-3 (semi-infinite filament, closed form). */
void ulfil_semi_infinite(double* u_inf, double* p_inf);

/* The same problem solved numerically in the time domain: y_t = -Sp^-4 y_xixixi (units
 * L = omega = zeta_perp = a = 1), second-order finite differences on m intervals with ghost
 * points for the boundary conditions, BDF2 with k steps per period, from rest, for
 * `periods` periods; u and p are the averages over the last period. 0 on success. */
int ulfil_pde_means(double sp, int m, int k, int periods, double* u, double* p);

/* The linearised discrete chain: n rigid links of length l = L / n, joint stiffness
 * k = A / l (A from Sp), link n's angle a sin(omega t), drag integrated over each link
 * (force -c_n l v_centre, moment -c_n omega l^3 / 12), no inertia; u and p as above
 * (the ratio c_t / c_n drops out at this order, as in the continuum). It converges to
 * ulfil_means as n -> infinity. 0 on success. n <= 1024. */
int ulfil_chain_means(int n, double sp, double* u, double* p);

#endif /* UL_FILAMENT_H */
