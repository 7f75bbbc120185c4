/* The seeded sample of the paper's parameter box shared by the slow core studies
 * (test_contract.c, test_coulomb_limit.c): L 0.05-1 m, M 0.1-12 kg (log-uniform),
 * k 0.5-8 N m/rad (log), b 0 or 0-1 N m s/rad, amplitude 10-40 deg, omega pi/2-8 pi rad/s
 * (log), anisotropy mu_n/mu_t = c_n/c_t 2-42.8 with mu_t = c_t = 0.07. xorshift64: the same
 * seed gives the same points on every machine. */
#ifndef UL_TESTS_BOX_SAMPLE_H
#define UL_TESTS_BOX_SAMPLE_H

#include <math.h>

#include "ul/core.h"

static inline double ul_box_urand(unsigned long long* s) {
  *s ^= *s << 13;
  *s ^= *s >> 7;
  *s ^= *s << 17;
  return (double)(*s >> 11) / 9007199254740992.0;
}

static inline double ul_box_logu(unsigned long long* s, double a, double b) {
  return exp(log(a) + (log(b) - log(a)) * ul_box_urand(s));
}

/* The next point of the sample drawn from state s, in environment env (the default body
 * otherwise). */
static inline ulParams ul_box_point(unsigned long long* s, ulEnvKind env) {
  ulParams p = ul_params_default();
  p.env = env;
  p.length = ul_box_logu(s, 0.05, 1.0);
  p.mass = ul_box_logu(s, 0.1, 12.0);
  const double k = ul_box_logu(s, 0.5, 8.0);
  const double b = (ul_box_urand(s) < 0.5) ? 0.0 : ul_box_urand(s);
  for (int j = 0; j < UL_MAX_JOINTS; ++j) {
    p.stiffness[j] = k;
    p.damping[j] = b;
  }
  p.amplitude = (10.0 + 30.0 * ul_box_urand(s)) * UL_PI / 180.0;
  p.omega = ul_box_logu(s, UL_PI / 2, 8 * UL_PI);
  const double ratio = 2.0 + 40.8 * ul_box_urand(s);
  p.mu_t = p.c_t = 0.07;
  p.mu_n = p.c_n = 0.07 * ratio;
  return p;
}

#endif
