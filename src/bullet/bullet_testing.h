/* Private test hooks of the Bullet twin, for tests/bullet only (the test target
 * adds this folder to its include path on purpose). Not part of the public API. */
#ifndef UL_BULLET_TESTING_H
#define UL_BULLET_TESTING_H

#include "ul/bullet.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ulb_world_make with the parameter check optional (validate = 0 lets a test build
 * the mirror image of a body, amplitude -a, which ul_params_validate rejects). */
ulbWorld* ulb_testing_world_make(const ulParams* p, const ulbOptions* o, int validate, char* err,
                                 size_t err_sz);

/* Bullet's own world frame of every link (index 0 = link 1, the free end):
 * centre (x, y, z) in m and unit tangent (x, y, z), from localPosToWorld /
 * localDirToWorld. Either output may be NULL. */
void ulb_testing_link_frames(const ulbWorld* w, double (*centre)[3], double (*tangent)[3]);

/* Generalised state of the twin in the native layout (q = u1, u2, theta_1..theta_{N-1};
 * qd likewise), computed from Bullet's joint positions and velocities. */
void ulb_testing_state(const ulbWorld* w, double* q, double* qd);

/* Largest relative mismatch seen between the environment power from Bullet's Jacobian
 * (Q . qd) and from the link velocities (sum F . v + tau w): a check of the ledger. */
double ulb_testing_jacobian_check(const ulbWorld* w);

/* Result of a single-link probe. */
typedef struct ulbProbe {
  double force[2];   /* mean horizontal force of the ground on the link over the probe, world
                        frame, N: m (v1 - v0) / duration - push */
  double v0[2], v1[2]; /* centre velocity at the start and end, m/s */
  double disp[2];    /* displacement of the centre, m */
  double yaw1;       /* link yaw at the end, rad */
  double load;       /* normal load at the end, N (applied mode: m g) */
  double diss;       /* energy dissipated by friction over the probe (twin's ledger), J */
  double dke;        /* change of kinetic energy, J */
  double push_work;  /* work of the push, J */
} ulbProbe;

/* One free link of p's body (mass M/N, length L/N, not driven, no joints) lying at
 * yaw (rad) in p's environment with the twin's friction treatment o, centre
 * velocity v0 (world, m/s) and a constant horizontal push (world, N) at its centre,
 * run for duration s. Nullable: o, err. */
ulStatus ulb_testing_probe(const ulParams* p, const ulbOptions* o, double yaw, const double v0[2],
                           const double push[2], double duration, ulbProbe* out, char* err,
                           size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_BULLET_TESTING_H */
