/* undulab Bullet twin, fallback: built when UL_WITH_BULLET is OFF or the float64
 * Bullet (pkg-config bullet-float64) was not found. Every entry point fails with
 * UL_ERR_BACKEND and says why, so the rest of the project builds and
 * `undulab run --engine bullet` can explain itself. */
#include <stdio.h>
#include <string.h>

#include "bullet_testing.h"
#include "ul/bullet.h"

#ifndef ULB_MISSING_REASON
#define ULB_MISSING_REASON "configured without it"
#endif

static const char kWhy[] = "built without Bullet: " ULB_MISSING_REASON
                           " (install libbullet-dev, which ships bullet-float64.pc, and reconfigure "
                           "with -DUL_WITH_BULLET=ON)";

static ulStatus missing(char* err, size_t err_sz) {
  if (err && err_sz > 0) snprintf(err, err_sz, "%s", kWhy);
  return UL_ERR_BACKEND;
}

double ulb_dt_default(const ulParams* p) {
  (void)p;
  return p ? 2.0 * UL_PI / p->omega / ULB_STEPS_PER_CYCLE : 0.0;
}

int ulb_available(char* why, size_t why_sz) {
  missing(why, why_sz);
  return 0;
}

ulbWorld* ulb_world_make(const ulParams* p, const ulbOptions* o, char* err, size_t err_sz) {
  (void)p;
  (void)o;
  missing(err, err_sz);
  return NULL;
}

ulbWorld* ulb_testing_world_make(const ulParams* p, const ulbOptions* o, int validate, char* err,
                                 size_t err_sz) {
  (void)validate;
  return ulb_world_make(p, o, err, err_sz);
}

void ulb_world_free(ulbWorld* w) { (void)w; }

ulStatus ulb_step(ulbWorld* w, char* err, size_t err_sz) {
  (void)w;
  return missing(err, err_sz);
}

ulStatus ulb_world_advance(ulbWorld* w, double t_target, char* err, size_t err_sz) {
  (void)w;
  (void)t_target;
  return missing(err, err_sz);
}

double ulb_world_time(const ulbWorld* w) {
  (void)w;
  return 0.0;
}

void ulb_get_sample(const ulbWorld* w, ulSample* out) {
  (void)w;
  memset(out, 0, sizeof *out);
}

void ulb_world_info(const ulbWorld* w, ulbInfo* out) {
  (void)w;
  memset(out, 0, sizeof *out);
  out->precision = "none";
  out->friction = "none";
}

ulStatus ulb_run(const ulParams* p, const ulbOptions* o, ulTrajectory* traj, ulProgressFn progress,
                 void* user, ulResult* out, ulbInfo* info, char* err, size_t err_sz) {
  (void)p;
  (void)o;
  (void)traj;
  (void)progress;
  (void)user;
  if (out) memset(out, 0, sizeof *out);
  if (info) ulb_world_info(NULL, info);
  return missing(err, err_sz);
}

void ulb_testing_link_frames(const ulbWorld* w, double (*centre)[3], double (*tangent)[3]) {
  (void)w;
  (void)centre;
  (void)tangent;
}

void ulb_testing_state(const ulbWorld* w, double* q, double* qd) {
  (void)w;
  (void)q;
  (void)qd;
}

double ulb_testing_jacobian_check(const ulbWorld* w) {
  (void)w;
  return 0.0;
}

ulStatus ulb_testing_probe(const ulParams* p, const ulbOptions* o, double yaw, const double v0[2],
                           const double push[2], double duration, ulbProbe* out, char* err,
                           size_t err_sz) {
  (void)p;
  (void)o;
  (void)yaw;
  (void)v0;
  (void)push;
  (void)duration;
  if (out) memset(out, 0, sizeof *out);
  return missing(err, err_sz);
}
