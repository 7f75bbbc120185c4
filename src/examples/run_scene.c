/* run_scene: runs one scene with the native engine and prints its metrics, as a program
 * built against an installed undulab (src/examples/README.md).
 *
 *   run_scene [SCENE] [section.key=value]...
 *
 * SCENE is a scene file or the name of a shipped scene (corn_snake); without it, the
 * built-in default. Each section.key=value overrides one key, as `undulab run --set`.
 * Prints one "name value unit" line per metric of `undulab run`'s table (the metrics
 * table of ul/metrics.h), numbers with %.17g. Exit codes as the program's: 2 bad input,
 * 3 the run failed.
 */
#include <stdio.h>
#include <string.h>

#include "ul/engine.h"
#include "ul/metrics.h"
#include "ul/scene.h"
#include "ul/version.h"

int main(int argc, char** argv) {
  const char* scene = NULL;
  const char* sets[64];
  int nsets = 0;
  for (int i = 1; i < argc; ++i) {
    if (strchr(argv[i], '=') && nsets < 64) {
      sets[nsets++] = argv[i];
    } else {
      scene = argv[i];
    }
  }

  /* the scene: a file or a shipped scene's name, the overrides, finished */
  static ulsScene sc; /* large (every engine's section): not on the stack */
  char err[1024] = "";
  ulStatus st = uls_scene_open(scene, sets, nsets, 1, &sc, err, sizeof err);
  if (st != UL_OK) {
    fprintf(stderr, "run_scene: %s\n", err);
    return 2;
  }

  /* the native engine of the registry, through the one scene -> engine path */
  const uleEngine* native = ule_engine_find("native");
  static ulResult r;
  uleInfo info;
  st = uls_scene_run(&sc, native, NULL, NULL, NULL, NULL, NULL, &r, &info, err, sizeof err);
  if (st != UL_OK) {
    fprintf(stderr, "run_scene: %s: %s\n", ul_status_str(st), err);
    return 3;
  }

  printf("# headers undulab %s, library %s; scene %s; engine %s (%s)\n", UL_VERSION_STRING,
         info.version, sc.path[0] ? sc.path : "(built-in default)", native->name, info.settings);
  for (int i = 0; i < ul_metric_count(); ++i) {
    const ulMetricDef* m = ul_metric_at(i);
    if (!(m->flags & UL_METRIC_TABLE)) continue;
    printf("%-18s %.17g %s\n", m->name, ul_metric_real(m, &sc.params, &r), m->unit);
  }
  return 0;
}
