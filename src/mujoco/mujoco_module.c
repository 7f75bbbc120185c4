/* The entry point the engine registry looks up in the MuJoCo module (ul/engine.h):
 * ulm_run with the engine's options block, and ulmInfo turned into uleInfo (the extra
 * result keys, the line under `undulab run`'s table, the settings for reports). */
#include <stdio.h>
#include <string.h>

#include "ul/engine.h"
#include "ul/mujoco.h"

ulStatus ulm_engine_run(const ulParams* p, const void* opts, ulTrajectory* traj,
                        ulProgressFn progress, void* user, ulResult* out, uleInfo* info, char* err,
                        size_t err_sz);

ulStatus ulm_engine_run(const ulParams* p, const void* opts, ulTrajectory* traj,
                        ulProgressFn progress, void* user, ulResult* out, uleInfo* info, char* err,
                        size_t err_sz) {
  const ulmOptions* o = (const ulmOptions*)opts;
  ulmInfo mi;
  memset(&mi, 0, sizeof mi);
  ulStatus st = ulm_run(p, o, traj, progress, user, out, &mi, err, err_sz);
  const char* version = mi.version[0] ? mi.version : "?";
  const char* integ = mi.integrator ? mi.integrator : ulm_integrator_name(o->integrator);
  const char* friction = mi.friction ? mi.friction : ulm_friction_name(o->friction);
  snprintf(info->version, sizeof info->version, "MuJoCo %s", version);
  snprintf(info->precision, sizeof info->precision, "double");
  snprintf(info->settings, sizeof info->settings, "integrator %s, friction %s", integ, friction);
  snprintf(info->line, sizeof info->line,
           "MuJoCo %s, double precision, integrator %s, friction %s, dt %g s, %ld steps, "
           "tracking error %.3g rad",
           version, integ, friction, mi.dt, mi.steps, mi.tracking_error);
  info->dt = mi.dt;
  info->tracking_error = mi.tracking_error;
  info->steps = mi.steps;
  info->wall_time = mi.wall_time;
  /* extras, in the order of the descriptor's keys: dt, tracking_error, mujoco_integrator, friction */
  info->number[0] = mi.dt;
  info->number[1] = mi.tracking_error;
  snprintf(info->text[2], sizeof info->text[2], "%s", integ);
  snprintf(info->text[3], sizeof info->text[3], "%s", friction);
  return st;
}
