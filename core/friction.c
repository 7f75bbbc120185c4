/* The resistance laws of the ground and the medium, one descriptor each (ulLaw), in one
 * table. An environment is a set of laws: dry = the dry-friction law of
 * environment.friction_law, viscous = RFT drag, hybrid = both (forces add). Everything
 * that needs a law's force, its derivative (the implicit integrator's Jacobian), the
 * energy to tow the straight body (COT_min, eqs 2.17-2.18) or the velocity scale on
 * which it varies goes through this table; a new law is one entry plus its tests.
 *
 * Forces act on one link at its centre, in the link's frame (tangent t, normal n):
 *   coulomb  eq 2.8 as written: -g mu m sgn(v) per component. The set-valued sign (with
 *            stiction) is integrated event by event by the simulation (contact.c); the
 *            force here is the slip force with sgn(0) = 0, for callers outside it.
 *   tanh     eq 2.8 with sgn(v) regularised as tanh(v / friction_eps).
 *   viscous  eq 2.10 integrated exactly over the link: with the centre velocity (vt, vn)
 *            and the rate w, the normal velocity along the link is vn + s w for s in
 *            [-l/2, l/2], so the force is -c l v and the moment -c_n w l^3 / 12.
 */
#include <math.h>
#include <string.h>

#include "internal.h"

double ul_sgn_reg(double v, double eps) { return tanh(v / eps); }

static double sgn(double v) { return (v > 0.0) - (v < 0.0); }

/* ---- coulomb ---- */
static void coulomb_force(const ulParams* p, double m, double l, const double v[3], double f[3]) {
  (void)l;
  const double load = m * p->gravity;
  f[0] = -p->mu_t * load * sgn(v[0]);
  f[1] = -p->mu_n * load * sgn(v[1]);
  f[2] = 0.0;
}

static double dry_tow_power(const ulParams* p, double v) {
  return p->mass * p->gravity * p->mu_t * fabs(v);
}

/* ---- tanh ---- */
static void tanh_force(const ulParams* p, double m, double l, const double v[3], double f[3]) {
  (void)l;
  const double load = m * p->gravity;
  f[0] = -p->mu_t * load * ul_sgn_reg(v[0], p->friction_eps);
  f[1] = -p->mu_n * load * ul_sgn_reg(v[1], p->friction_eps);
  f[2] = 0.0;
}

static void tanh_jacobian(const ulParams* p, double m, double l, const double v[3], double j[3][3]) {
  (void)l;
  const double load = m * p->gravity, e = p->friction_eps;
  memset(j, 0, 9 * sizeof(double));
  const double ct = cosh(v[0] / e), cn = cosh(v[1] / e);
  j[0][0] = -p->mu_t * load / (e * ct * ct);
  j[1][1] = -p->mu_n * load / (e * cn * cn);
}

static double tanh_scale(const ulParams* p) { return p->friction_eps; }

/* ---- viscous ---- */
static void viscous_force(const ulParams* p, double m, double l, const double v[3], double f[3]) {
  (void)m;
  f[0] = -p->c_t * l * v[0];
  f[1] = -p->c_n * l * v[1];
  f[2] = -p->c_n * v[2] * l * l * l / 12.0;
}

static void viscous_jacobian(const ulParams* p, double m, double l, const double v[3],
                             double j[3][3]) {
  (void)m;
  (void)v;
  memset(j, 0, 9 * sizeof(double));
  j[0][0] = -p->c_t * l;
  j[1][1] = -p->c_n * l;
  j[2][2] = -p->c_n * l * l * l / 12.0;
}

static double viscous_tow_power(const ulParams* p, double v) { return p->c_t * v * v * p->length; }

/* The table. */
static const ulLaw kLaws[] = {
    {"coulomb", 1, 1, coulomb_force, NULL, dry_tow_power, NULL},
    {"tanh", 0, 1, tanh_force, tanh_jacobian, dry_tow_power, tanh_scale},
    {"viscous", 0, 0, viscous_force, viscous_jacobian, viscous_tow_power, NULL},
};
enum { LAW_COULOMB = 0, LAW_TANH = 1, LAW_VISCOUS = 2 };

int ul_env_laws(const ulParams* p, const ulLaw** laws) {
  int k = 0;
  if (p->env == UL_ENV_DRY || p->env == UL_ENV_HYBRID) {
    laws[k++] = &kLaws[p->friction_law == UL_FRICTION_COULOMB ? LAW_COULOMB : LAW_TANH];
  }
  if (p->env == UL_ENV_VISCOUS || p->env == UL_ENV_HYBRID) laws[k++] = &kLaws[LAW_VISCOUS];
  return k;
}

int ul_env_coulomb(const ulParams* p) {
  return p->env != UL_ENV_VISCOUS && p->friction_law == UL_FRICTION_COULOMB;
}

int ul_env_tanh(const ulParams* p) {
  return p->env != UL_ENV_VISCOUS && p->friction_law == UL_FRICTION_TANH;
}

void ul_link_smooth_force(const ulParams* p, double m, double l, const double v[3], double f[3]) {
  const ulLaw* laws[2];
  const int k = ul_env_laws(p, laws);
  f[0] = f[1] = f[2] = 0.0;
  for (int i = 0; i < k; ++i) {
    if (laws[i]->set_valued) continue;
    double g[3];
    laws[i]->force(p, m, l, v, g);
    f[0] += g[0];
    f[1] += g[1];
    f[2] += g[2];
  }
}

void ul_link_smooth_jacobian(const ulParams* p, double m, double l, const double v[3],
                             double j[3][3]) {
  const ulLaw* laws[2];
  const int k = ul_env_laws(p, laws);
  memset(j, 0, 9 * sizeof(double));
  for (int i = 0; i < k; ++i) {
    if (!laws[i]->jacobian) continue;
    double g[3][3];
    laws[i]->jacobian(p, m, l, v, g);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) j[r][c] += g[r][c];
    }
  }
}

void ul_link_force(const ulParams* p, double m_link, double l_link, double vt, double vn,
                   double w, double* ft, double* fn, double* tau) {
  const ulLaw* laws[2];
  const int k = ul_env_laws(p, laws);
  const double v[3] = {vt, vn, w};
  double f[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < k; ++i) {
    double g[3];
    laws[i]->force(p, m_link, l_link, v, g);
    f[0] += g[0];
    f[1] += g[1];
    f[2] += g[2];
  }
  *ft = f[0];
  *fn = f[1];
  *tau = f[2];
}

double ul_tow_energy(const ulParams* p, double v, double dt) {
  const ulLaw* laws[2];
  const int k = ul_env_laws(p, laws);
  double e = 0.0;
  for (int i = 0; i < k; ++i) e += laws[i]->tow_power(p, v) * dt;
  return e;
}

double ul_env_velocity_scale(const ulParams* p) {
  const ulLaw* laws[2];
  const int k = ul_env_laws(p, laws);
  double s = 0.0;
  for (int i = 0; i < k; ++i) {
    if (!laws[i]->velocity_scale) continue;
    const double si = laws[i]->velocity_scale(p);
    s = (s == 0.0) ? si : fmin(s, si);
  }
  return s;
}
