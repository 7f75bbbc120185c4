/* The Bullet twin as an engine of the registry (ul/engine.h): its [bullet] scene keys,
 * their parser into ulbOptions, its extra result keys, and where its code lives (the
 * shared module libul_bullet.so, opened only when the twin runs). Plain C with no
 * Bullet header: checking a scene or listing the engines never loads Bullet.
 */
#include <stdio.h>
#include <string.h>

#include "ul/bullet.h"
#include "ul/engine.h"

static const char* const kFriction[ULB_FRICTION_COUNT + 1] = {"applied", "contact", NULL};
static const char* const kLoad[ULB_LOAD_COUNT + 1] = {"weight", "ground", NULL};
static const char* const kYesNo[3] = {"no", "yes", NULL};
static const char* const kStepper[ULB_STEPPER_COUNT + 1] = {"auto", "bullet", "core", NULL};

/* [bullet] keys, in the order uls_scene_write writes them. */
static const uleKey kKeys[] = {
    {"dt", ULE_KEY_NUMBER, 0.0, NULL, "must be > 0 s", NULL, "s",
     "Bullet's step of the finest level (default 0: period / 512, halved while the error "
     "estimate exceeds tol); at most period / 64 with step doubling, period / 16 without; "
     "> 0 makes stepper auto take Bullet's step"},
    {"friction", ULE_KEY_ENUM, 0.0, kFriction, "must be one of applied, contact", "applied", "",
     "friction: applied (the tanh law as implicit rows) or contact (Coulomb rows, dry media)"},
    {"normal_load", ULE_KEY_ENUM, 0.0, kLoad, "must be one of weight, ground", NULL, "",
     "contact: Coulomb bounds from each link's weight (default) or Bullet's ground contacts"},
    {"extrapolate", ULE_KEY_ENUM, 0.0, kYesNo, "must be one of no, yes", NULL, "",
     "step doubling h, 2h, 4h with Richardson extrapolation and an error estimate (default yes)"},
    {"tol", ULE_KEY_NUMBER, 0.0, NULL, "must be > 0", NULL, "",
     "automatic step: target of the relative error estimate (default 5e-4)"},
    {"stepper", ULE_KEY_ENUM, 0.0, kStepper, "must be one of auto, bullet, core", "auto", "",
     "core: Bullet's articulated-body dynamics integrated by the native model's methods "
     "(applied friction, or contact's exact Coulomb law; normal_load = weight); bullet: "
     "Bullet's own step; auto (default): core with bullet.dt = 0 and normal_load = weight, "
     "in dry and hybrid media up to 10 links; else bullet"},
};

/* What `undulab run --engine bullet --json` adds to the native keys. */
static const uleKey kExtras[] = {
    {"dt", ULE_KEY_NUMBER, 0.0, NULL, NULL, NULL, "s",
     "Bullet's step, finest level ([bullet] dt); 0 with stepper core (adaptive)"},
    {"tracking_error", ULE_KEY_NUMBER, 0.0, NULL, NULL, NULL, "rad",
     "largest |theta_N - drive| at the end of a step"},
    {"precision", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "", "Bullet's scalar type (double)"},
    {"friction", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "", "applied or contact ([bullet] friction)"},
    {"stepper", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "",
     "bullet or core: the stepper that ran ([bullet] stepper, auto resolved)"},
    {"stepper_method", ULE_KEY_TEXT, 0.0, NULL, NULL, NULL, "",
     "stepper core: the integrator that ran (dopri5, dop853, rodas4); bullet: none"},
};

/* no padding in the options block (it is compared bytewise): ulbOptions in ul/bullet.h */
_Static_assert(sizeof(ulbOptions) == 3 * sizeof(double) + 8 * sizeof(int),
               "ulbOptions has padding");

static ulStatus options(const ulParams* p, const uleOption* o, int n, void* out, char* err,
                        size_t err_sz) {
  ulbOptions b = ulb_options_default();
  b.dt = ule_option_number(o, n, "dt", 0.0);
  b.friction = (ulbFriction)ule_option_choice(&kKeys[1], o, n, ULB_FRICTION_APPLIED);
  b.normal_load = (ulbNormalLoad)ule_option_choice(&kKeys[2], o, n, ULB_LOAD_WEIGHT);
  b.extrapolate = ule_option_choice(&kKeys[3], o, n, 1);
  b.tol = ule_option_number(o, n, "tol", ULB_TOL_DEFAULT);
  b.stepper = (ulbStepper)ule_option_choice(&kKeys[5], o, n, ULB_STEPPER_AUTO);
  if (b.stepper == ULB_STEPPER_CORE && b.friction == ULB_FRICTION_CONTACT && b.normal_load == ULB_LOAD_GROUND) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "%s", ULB_MSG_CORE_GROUND);
  }
  if (!(b.tol < 1.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "bullet.tol must be in (0, 1) (got %g)", b.tol);
  }
  /* the contact treatment replaces dry friction; a viscous medium has none */
  if (b.friction == ULB_FRICTION_CONTACT && p->env == UL_ENV_VISCOUS) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "bullet.friction = contact: needs dry friction (environment.kind = dry or "
                   "hybrid, not viscous)");
  }
  memcpy(out, &b, sizeof b);
  return UL_OK;
}

/* applied friction is the regularised law as forces; contact rows hold true stiction */
static ulFrictionLaw native_law(const void* opts) {
  const ulbOptions* b = (const ulbOptions*)opts;
  return b->friction == ULB_FRICTION_CONTACT ? UL_FRICTION_COULOMB : UL_FRICTION_TANH;
}

#ifdef ULB_MISSING_REASON
#define MISSING                                                                          \
  "built without Bullet: " ULB_MISSING_REASON " (install libbullet-dev, which ships "    \
  "bullet-float64.pc, and reconfigure with -DUL_WITH_BULLET=ON)"
#define MODULE NULL
#else
#define MISSING NULL
#define MODULE ULB_MODULE
#endif

const uleEngine ulb_engine = {
    .name = "bullet",
    .label = "Bullet twin",
    .summary = "the Bullet btMultiBody twin of src/bullet/ ([bullet] dt, friction, ...)",
    .keys = kKeys,
    .n_keys = (int)(sizeof kKeys / sizeof kKeys[0]),
    .options_size = sizeof(ulbOptions),
    .options = options,
    .variant_key = "friction",
    .step_key = "dt",
    .extras = kExtras,
    .n_extras = (int)(sizeof kExtras / sizeof kExtras[0]),
    .extras_note = "steps, h_min, h_max: the twin's steps, every run of it",
    .stick_slip = 0,
    .error_estimate = 1,
    .native_law = native_law,
    .module = MODULE,
    .symbol = "ulb_engine_run",
    .missing = MISSING,
};
