/* undulab command-line program: ulcEngine adapters for `undulab compare` (see
 * compare_engines.h). */
#include "compare_engines.h"

#include <stdio.h>
#include <string.h>

#include "ul/bullet.h"

const char* ul_cli_engine_names(void) { return "native, bullet, bullet:applied, bullet:contact"; }

int ul_cli_engine_needs_bullet(const char* name) { return name && strncmp(name, "bullet", 6) == 0; }

/* The twin on the scene: bullet.dt (0 = the twin's default step), the friction treatment
 * of the slot (or the scene's), the test perturbation of the slot. */
static ulStatus bullet_run(const ulcEngine* e, const ulsScene* sc, ulTrajectory* traj,
                           ulResult* out, ulcEngineInfo* info, char* err, size_t err_sz) {
  const ulCliEngineSlot* slot = (const ulCliEngineSlot*)e->user;
  ulbOptions o = ulb_options_default();
  o.dt = sc->bullet_dt;
  if (slot->friction >= 0) {
    o.friction = (ulbFriction)slot->friction;
  } else {
    o.friction = sc->bullet_friction == ULS_BULLET_CONTACT ? ULB_FRICTION_CONTACT : ULB_FRICTION_APPLIED;
  }
  o.test_scale_mu_n = slot->test_scale_mu_n;
  ulbInfo bi;
  memset(&bi, 0, sizeof bi);
  ulStatus st = ulb_run(&sc->params, &o, traj, NULL, NULL, out, &bi, err, err_sz);
  memset(info, 0, sizeof *info);
  snprintf(info->version, sizeof info->version, "Bullet %s", bi.version[0] ? bi.version : "?");
  snprintf(info->precision, sizeof info->precision, "%s", bi.precision ? bi.precision : "?");
  if (o.test_scale_mu_n != 1.0) {
    snprintf(info->settings, sizeof info->settings,
             "friction %s, %d solver iterations, TEST PERTURBATION mu_n x %g",
             ulb_friction_name(o.friction), o.solver_iterations, o.test_scale_mu_n);
  } else {
    snprintf(info->settings, sizeof info->settings, "friction %s, %d solver iterations",
             ulb_friction_name(o.friction), o.solver_iterations);
  }
  info->dt = bi.dt;
  info->tracking_error = bi.tracking_error;
  info->steps = bi.steps;
  info->wall_time = bi.wall_time;
  return st;
}

int ul_cli_engine_make(const char* name, double test_scale_mu_n, ulCliEngineSlot* slot) {
  memset(slot, 0, sizeof *slot);
  slot->friction = -1;
  slot->test_scale_mu_n = test_scale_mu_n;
  snprintf(slot->name, sizeof slot->name, "%s", name);
  if (strcmp(name, "native") == 0) {
    slot->engine = *ulc_engine_native();
    return 1;
  }
  if (strcmp(name, "bullet") == 0) {
    slot->friction = -1;
  } else if (strcmp(name, "bullet:applied") == 0) {
    slot->friction = ULB_FRICTION_APPLIED;
  } else if (strcmp(name, "bullet:contact") == 0) {
    slot->friction = ULB_FRICTION_CONTACT;
  } else {
    return 0;
  }
  slot->engine.name = slot->name;
  slot->engine.run = bullet_run;
  slot->engine.user = slot;
  slot->engine.fixed_step = 1;
  return 1;
}
