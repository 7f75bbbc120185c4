/* Scenes and engines: the one conversion of a scene's engine section into the engine's
 * options block, and the one way to run an engine on a scene (ul/scene.h). */
#include <stdio.h>
#include <string.h>

#include "ul/scene.h"

ulStatus uls_scene_engine_options(const ulsScene* sc, const uleEngine* e, const char* variant,
                                  void* opts, char* err, size_t err_sz) {
  if (!sc || !e || !opts) return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_engine_options: NULL argument");
  const int i = ule_engine_index(e);
  if (i < 0) return ul_fail(UL_ERR_ARG, err, err_sz, "engine %s is not in the registry", e->name);
  if (e->options_size > ULE_OPTIONS_MAX) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "engine %s: options block too large", e->name);
  }
  memset(opts, 0, e->options_size);
  if (!e->options) return UL_OK;
  /* the section, then the variant (the last setting of a key wins) */
  uleOption o[ULS_SECTION_KEYS + 1];
  int n = sc->engine[i].n;
  memcpy(o, sc->engine[i].opt, (size_t)n * sizeof o[0]);
  if (variant && variant[0] && e->variant_key) {
    memset(&o[n], 0, sizeof o[n]);
    snprintf(o[n].key, sizeof o[n].key, "%s", e->variant_key);
    snprintf(o[n].value, sizeof o[n].value, "%s", variant);
    ++n;
  }
  return e->options(&sc->params, o, n, opts, err, err_sz);
}

ulStatus uls_scene_run(const ulsScene* sc, const uleEngine* e, const char* variant,
                       const ulParams* p, ulTrajectory* traj, ulProgressFn progress, void* user,
                       ulResult* out, uleInfo* info, char* err, size_t err_sz) {
  uleOptionsBlock opts;
  if (!sc || !e || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_run: NULL argument");
  memset(out, 0, sizeof *out);
  ulStatus st = uls_scene_engine_options(sc, e, variant, &opts, err, err_sz);
  if (st != UL_OK) return st;
  return ule_run(e, p ? p : &sc->params, &opts, traj, progress, user, out, info, err, err_sz);
}
