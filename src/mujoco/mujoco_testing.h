/* Private test hooks of the MuJoCo engine, for tests/mujoco only (the test target adds
 * this folder to its include path on purpose). Not part of the public API. */
#ifndef UL_MUJOCO_TESTING_H
#define UL_MUJOCO_TESTING_H

#include "ul/mujoco.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ulm_world_make with the parameter check optional (validate = 0 lets a test build the
 * mirror image of a body, amplitude -a, which ul_params_validate rejects). */
ulmWorld* ulm_testing_world_make(const ulParams* p, const ulmOptions* o, int validate, char* err,
                                 size_t err_sz);

/* MuJoCo's own frame of every link at the current state (index 0 = link 1, the free
 * end): centre (x, y) in m and unit tangent (x, y), from MuJoCo's forward kinematics.
 * Either output may be NULL. */
void ulm_testing_link_frames(const ulmWorld* w, double (*centre)[2], double (*tangent)[2]);

/* MuJoCo's velocity of link i's centre (world x, y, m/s) and its angular velocity (rad/s). */
void ulm_testing_link_velocity(const ulmWorld* w, int i, double v[3]);

/* The MJCF text the engine compiles for p and o (dt 0: the default step), truncated to
 * out_sz. UL_OK or UL_ERR_NOMEM. */
ulStatus ulm_testing_mjcf(const ulParams* p, const ulmOptions* o, char* out, size_t out_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_MUJOCO_TESTING_H */
