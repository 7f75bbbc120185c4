/* The MuJoCo engine as an engine of the registry (ul/engine.h): its [mujoco] scene keys,
 * their parser into ulmOptions, its extra result keys, and where its code lives (the
 * shared module libul_mujoco.so, opened only when the engine runs). Plain C with no
 * MuJoCo header: checking a scene or listing the engines never loads MuJoCo.
 */
#include <stdio.h>
#include <string.h>

#include "ul/engine.h"
#include "ul/mujoco.h"

static const char* const kIntegrator[ULM_INTEGRATOR_COUNT + 1] = {"euler", "rk4", "implicit", NULL};
static const char* const kFriction[ULM_FRICTION_COUNT + 1] = {"applied", "frictionloss", NULL};

/* [mujoco] keys, in the order uls_scene_write writes them. No fallbacks: a scene that does
 * not set a key is written without it, so every existing scene's dump is unchanged. */
static const uleKey kKeys[] = {
    {"dt", ULE_KEY_NUMBER, 0.0, NULL, "must be > 0 s", NULL, "s",
     "time step of MuJoCo (default: from the body's fastest rates and the integrator)"},
    {"integrator", ULE_KEY_ENUM, 0.0, kIntegrator, "must be one of euler, rk4, implicit", NULL, "",
     "MuJoCo's integrator: euler (semi-implicit), rk4, implicit (in velocity); default rk4 "
     "(euler with friction = frictionloss)"},
    {"friction", ULE_KEY_ENUM, 0.0, kFriction, "must be one of applied, frictionloss", NULL, "",
     "dry friction: applied (ul_link_force, tanh law) or frictionloss (MuJoCo's own, dry media)"},
};

/* What `undulab run --engine mujoco --json` adds to the native keys. */
static const uleKey kExtras[] = {
    {"dt", ULE_KEY_NUMBER, 0.0, NULL, NULL, NULL, "s", "time step of MuJoCo ([mujoco] dt; its default)"},
    {"tracking_error", ULE_KEY_NUMBER, 0.0, NULL, NULL, NULL, "rad",
     "largest |theta_N - drive| at the end of a step, before the landing impulse"},
    {"mujoco_integrator", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "",
     "MuJoCo's integrator: euler, rk4 or implicit ([mujoco] integrator; \"integrator\" is native's)"},
    {"friction", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "", "applied or frictionloss ([mujoco] friction)"},
};

static ulStatus options(const ulParams* p, const uleOption* o, int n, void* out, char* err,
                        size_t err_sz) {
  ulmOptions m = ulm_options_default();
  m.dt = ule_option_number(o, n, "dt", 0.0);
  m.friction = (ulmFriction)ule_option_choice(&kKeys[2], o, n, ULM_FRICTION_APPLIED);
  const int fl = (m.friction == ULM_FRICTION_FRICTIONLOSS);
  m.integrator = (ulmIntegrator)ule_option_choice(&kKeys[1], o, n,
                                                  fl ? ULM_INTEGRATOR_EULER : ULM_INTEGRATOR_DEFAULT);
  /* MuJoCo's frictionloss replaces dry friction: a viscous or hybrid medium is not that */
  if (fl && p->env != UL_ENV_DRY) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "mujoco.friction = frictionloss: needs environment.kind = dry (got %s)",
                   ul_env_name(p->env));
  }
  if (fl && m.integrator != ULM_INTEGRATOR_EULER) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "mujoco.integrator = %s: mujoco.friction = frictionloss runs with euler",
                   ulm_integrator_name(m.integrator));
  }
  memcpy(out, &m, sizeof m);
  return UL_OK;
}

/* forces applied explicitly in the passive callback: the regularised law, same width;
   MuJoCo's frictionloss rows hold true stiction: the exact law */
static ulFrictionLaw native_law(const void* opts) {
  const ulmOptions* m = (const ulmOptions*)opts;
  return m->friction == ULM_FRICTION_FRICTIONLOSS ? UL_FRICTION_COULOMB : UL_FRICTION_TANH;
}

#ifdef ULM_MISSING_REASON
#define MISSING                                                                          \
  "built without MuJoCo: " ULM_MISSING_REASON " (install libmujoco-dev, which ships "    \
  "MuJoCo 2.2.2 and its CMake package, and reconfigure with -DUL_WITH_MUJOCO=ON)"
#define MODULE NULL
#else
#define MISSING NULL
#define MODULE ULM_MODULE
#endif

const uleEngine ulm_engine = {
    .name = "mujoco",
    .label = "MuJoCo",
    .summary = "MuJoCo 2.2.2, the third engine of src/mujoco/ ([mujoco] dt, integrator, friction)",
    .keys = kKeys,
    .n_keys = (int)(sizeof kKeys / sizeof kKeys[0]),
    .options_size = sizeof(ulmOptions),
    .options = options,
    .variant_key = "friction",
    .step_key = "dt",
    .extras = kExtras,
    .n_extras = (int)(sizeof kExtras / sizeof kExtras[0]),
    .extras_note = "steps, h_min, h_max: MuJoCo's fixed steps; fevals: evaluations of the dynamics",
    .stick_slip = 0,
    .native_law = native_law,
    .module = MODULE,
    .symbol = "ulm_engine_run",
    .missing = MISSING,
};
