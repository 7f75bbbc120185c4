/* The entry point the engine registry looks up in the Bullet module (ul/engine.h):
 * ulb_run with the engine's options block, and ulbInfo turned into uleInfo (the
 * twin's extra result keys, its line under `undulab run`'s table, its settings for
 * comparison reports). */
#include <stdio.h>
#include <string.h>

#include "ul/bullet.h"
#include "ul/engine.h"

ulStatus ulb_engine_run(const ulParams* p, const void* opts, ulTrajectory* traj,
                        ulProgressFn progress, void* user, ulResult* out, uleInfo* info, char* err,
                        size_t err_sz);

ulStatus ulb_engine_run(const ulParams* p, const void* opts, ulTrajectory* traj,
                        ulProgressFn progress, void* user, ulResult* out, uleInfo* info, char* err,
                        size_t err_sz) {
  const ulbOptions* o = (const ulbOptions*)opts;
  ulbInfo bi;
  memset(&bi, 0, sizeof bi);
  ulStatus st = ulb_run(p, o, traj, progress, user, out, &bi, err, err_sz);
  const char* version = bi.version[0] ? bi.version : "?";
  const char* precision = bi.precision ? bi.precision : "?";
  const char* friction = bi.friction ? bi.friction : "?";
  snprintf(info->version, sizeof info->version, "Bullet %s", version);
  snprintf(info->precision, sizeof info->precision, "%s", precision);
  const int core = bi.stepper == ULB_STEPPER_CORE;
  char how[64];
  if (core) {
    snprintf(how, sizeof how, "core stepper (%s)%s", ul_integrator_name(bi.method),
             o->extrapolate ? ", check run" : "");
  } else {
    snprintf(how, sizeof how, "%s", o->extrapolate ? "step doubling" : "one level");
  }
  snprintf(info->settings, sizeof info->settings, "friction %s%s, %s", ulb_friction_name(o->friction),
           o->friction == ULB_FRICTION_CONTACT
               ? (o->normal_load == ULB_LOAD_GROUND ? " (ground load)" : " (weight load)")
               : "",
           how);
  if (core) {
    snprintf(info->line, sizeof info->line,
             "Bullet %s, %s precision, friction %s, core stepper: %s (%d runs), %ld steps, error "
             "estimate %.2g/%.2g/%.2g (speed/cot/power)",
             bi.version, precision, friction, ul_integrator_name(bi.method), bi.runs, bi.steps,
             bi.error_estimate[0], bi.error_estimate[1], bi.error_estimate[2]);
  } else {
    snprintf(info->line, sizeof info->line,
             "Bullet %s, %s precision, friction %s, dt %g s (%d runs, %s), %ld steps, tracking error "
             "%.3g rad, error estimate %.2g/%.2g/%.2g (speed/cot/power)",
             bi.version, precision, friction, bi.dt, bi.runs,
             bi.extrapolated ? "extrapolated" : "finest level", bi.steps, bi.tracking_error,
             bi.error_estimate[0], bi.error_estimate[1], bi.error_estimate[2]);
  }
  info->dt = bi.dt;
  info->tracking_error = bi.tracking_error;
  info->steps = bi.steps;
  info->wall_time = bi.wall_time;
  /* extras, in the order of the descriptor's keys: dt, tracking_error, precision, friction,
     stepper, stepper_method */
  info->number[0] = bi.dt;
  info->number[1] = bi.tracking_error;
  snprintf(info->text[2], sizeof info->text[2], "%s", precision);
  snprintf(info->text[3], sizeof info->text[3], "%s", friction);
  snprintf(info->text[4], sizeof info->text[4], "%s", core ? "core" : "bullet");
  snprintf(info->text[5], sizeof info->text[5], "%s", core ? ul_integrator_name(bi.method) : "none");
  return st;
}
