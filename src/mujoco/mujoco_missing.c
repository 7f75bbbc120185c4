/* undulab MuJoCo engine, fallback: built when UL_WITH_MUJOCO is OFF or MuJoCo's CMake
 * package (libmujoco-dev) was not found. Every entry point fails with UL_ERR_BACKEND and
 * says why, so the rest of the project builds and `undulab run --engine mujoco` can
 * explain itself. */
#include <stdio.h>
#include <string.h>

#include "mujoco_testing.h"
#include "ul/mujoco.h"

#ifndef ULM_MISSING_REASON
#define ULM_MISSING_REASON "configured without it"
#endif

static const char kWhy[] = "built without MuJoCo: " ULM_MISSING_REASON
                           " (install libmujoco-dev and reconfigure with -DUL_WITH_MUJOCO=ON)";

static ulStatus missing(char* err, size_t err_sz) {
  if (err && err_sz > 0) snprintf(err, err_sz, "%s", kWhy);
  return UL_ERR_BACKEND;
}

double ulm_dt_default(const ulParams* p, ulmIntegrator i) {
  (void)p;
  (void)i;
  return ULM_DT_DEFAULT;
}

int ulm_available(char* why, size_t why_sz) {
  missing(why, why_sz);
  return 0;
}

ulmWorld* ulm_world_make(const ulParams* p, const ulmOptions* o, char* err, size_t err_sz) {
  (void)p;
  (void)o;
  missing(err, err_sz);
  return NULL;
}

ulmWorld* ulm_testing_world_make(const ulParams* p, const ulmOptions* o, int validate, char* err,
                                 size_t err_sz) {
  (void)validate;
  return ulm_world_make(p, o, err, err_sz);
}

void ulm_world_free(ulmWorld* w) { (void)w; }

ulStatus ulm_world_advance(ulmWorld* w, double t_target, char* err, size_t err_sz) {
  (void)w;
  (void)t_target;
  return missing(err, err_sz);
}

double ulm_world_time(const ulmWorld* w) {
  (void)w;
  return 0.0;
}

void ulm_get_sample(const ulmWorld* w, ulSample* out) {
  (void)w;
  memset(out, 0, sizeof *out);
}

void ulm_world_info(const ulmWorld* w, ulmInfo* out) {
  (void)w;
  memset(out, 0, sizeof *out);
  out->integrator = "none";
  out->friction = "none";
}

ulStatus ulm_run(const ulParams* p, const ulmOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulmInfo* info, char* err, size_t err_sz) {
  (void)p;
  (void)o;
  (void)traj;
  (void)progress;
  (void)user;
  if (out) memset(out, 0, sizeof *out);
  if (info) ulm_world_info(NULL, info);
  return missing(err, err_sz);
}

void ulm_testing_link_frames(const ulmWorld* w, double (*centre)[2], double (*tangent)[2]) {
  (void)w;
  (void)centre;
  (void)tangent;
}

void ulm_testing_link_velocity(const ulmWorld* w, int i, double v[3]) {
  (void)w;
  (void)i;
  v[0] = v[1] = v[2] = 0.0;
}

ulStatus ulm_testing_mjcf(const ulParams* p, const ulmOptions* o, char* out, size_t out_sz) {
  (void)p;
  (void)o;
  if (out && out_sz > 0) out[0] = '\0';
  return missing(NULL, 0);
}
