/* The native reduced model (core/, ul_run) as an engine of the registry: no options,
 * adaptive steps, and the stick/slip ledger of the dry friction law.
 */
#include <stdio.h>
#include <string.h>

#include "ul/engine.h"

#ifndef UL_VERSION
#define UL_VERSION "unknown"
#endif

static const uleKey kExtras[] = {
    {"method", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "",
     "the integrator that ran: dopri5, dop853, rodas4 or ros34pw2 (auto resolved)"},
    {"method_rtol", ULE_KEY_NUMBER, 0.0, NULL, NULL, NULL, "1",
     "relative tolerance the method ran at (run.rtol, except auto's rodas4: x 1/10 in a "
     "viscous or hybrid medium, x 100 under the tanh law)"},
};

static ulStatus native_run(const ulParams* p, const void* opts, ulTrajectory* traj,
                           ulProgressFn progress, void* user, ulResult* out, uleInfo* info,
                           char* err, size_t err_sz) {
  (void)opts;
  ulStatus st = ul_run(p, traj, progress, user, out, err, err_sz);
  snprintf(info->version, sizeof info->version, "undulab core %s", UL_VERSION);
  snprintf(info->precision, sizeof info->precision, "double");
  /* the integrator that ran (auto resolved), and the dry-friction law */
  const ulIntegrator m = (st == UL_OK) ? out->stats.method : p->integrator;
  char law[64] = "";
  if (p->env != UL_ENV_VISCOUS) {
    if (p->friction_law == UL_FRICTION_TANH) {
      snprintf(law, sizeof law, ", tanh friction (eps %g m/s)", p->friction_eps);
    } else {
      snprintf(law, sizeof law, ", %s friction", ul_friction_law_name(p->friction_law));
    }
  }
  /* the tolerance the method ran at, where auto set another than run.rtol */
  char at[48] = "";
  const double mr = ul_method_rtol(p, m);
  if (st == UL_OK && mr != p->rtol) snprintf(at, sizeof at, " (%s at rtol %g)", ul_integrator_name(m), mr);
  const int len = snprintf(info->settings, sizeof info->settings, "%s%s%s, rtol %g%s, atol %g%s",
           ul_integrator_name(p->integrator),
           (p->integrator == UL_INTEGRATOR_AUTO && st == UL_OK) ? " " : "",
           (p->integrator == UL_INTEGRATOR_AUTO && st == UL_OK) ? ul_integrator_name(m) : "",
           p->rtol, at, p->atol, law);
  if (len >= (int)sizeof info->settings) { /* (not with these fields) mark a cut line */
    memcpy(info->settings + sizeof info->settings - 4, "...", 4);
  }
  snprintf(info->text[0], sizeof info->text[0], "%s", ul_integrator_name(m));
  info->number[1] = mr;
  if (st == UL_OK) info->steps = out->stats.steps;
  return st;
}

const char ule_reference_name[] = "native";

const uleEngine ule_engine_native = {
    .name = ule_reference_name,
    .label = "native",
    .summary = "the reduced model of core/ (default)",
    .extras = kExtras,
    .n_extras = (int)(sizeof kExtras / sizeof kExtras[0]),
    .extras_note = "",
    .stick_slip = 1,
    .run = native_run,
};
