/* undulab command-line program: the engines `undulab compare` can run, as ulcEngine
 * adapters (ul/compare.h). This is the one place where compare meets the Bullet twin:
 * the adapter turns a scene's [bullet] settings into ulbOptions and ulbInfo into
 * ulcEngineInfo, so compare/ never sees a Bullet type.
 *
 * Names: native (core/), bullet (the twin with the scene's bullet.friction, applied by
 * default), bullet:applied, bullet:contact (the twin with that friction treatment).
 */
#ifndef UL_CLI_COMPARE_ENGINES_H
#define UL_CLI_COMPARE_ENGINES_H

#include <stddef.h>

#include "ul/compare.h"

/* Storage for one engine adapter (owned by the caller, must outlive the ulcEngine). */
typedef struct ulCliEngineSlot {
  ulcEngine engine;
  char name[ULC_NAME_MAX];  /* engine.name points here */
  int friction;          /* bullet adapters: -1 = the scene's bullet.friction, else ulbFriction */
  double test_scale_mu_n; /* bullet adapters: test-only perturbation of mu_n (1 = none) */
} ulCliEngineSlot;

/* Fills slot for engine `name`. test_scale_mu_n is applied to the Bullet adapters only.
 * Returns 1, or 0 if the name is unknown. */
int ul_cli_engine_make(const char* name, double test_scale_mu_n, ulCliEngineSlot* slot);

/* 1 if the engine needs the Bullet twin. */
int ul_cli_engine_needs_bullet(const char* name);

/* Comma-separated list of the names, for messages and --help. */
const char* ul_cli_engine_names(void);

#endif
