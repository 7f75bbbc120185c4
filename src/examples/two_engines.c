/* two_engines: runs one scene with the native reduced model and with the Bullet twin
 * and prints each metric of both and their relative discrepancy, as a program built
 * against an installed undulab (src/examples/README.md).
 *
 *   two_engines [SCENE] [section.key=value]...
 *
 * Both engines run the same parsed scene (identical inputs: the same struct). The twin
 * is a module the registry opens on first use; without it (a build without Bullet, or
 * the module missing) the program says why and exits 3.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ul/engine.h"
#include "ul/metrics.h"
#include "ul/scene.h"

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
  static ulsScene sc;
  char err[1024] = "";
  if (uls_scene_open(scene, sets, nsets, 1, &sc, err, sizeof err) != UL_OK) {
    fprintf(stderr, "two_engines: %s\n", err);
    return 2;
  }

  const char* names[2] = {"native", "bullet"};
  static ulResult r[2];
  for (int k = 0; k < 2; ++k) {
    const uleEngine* e = ule_engine_find(names[k]);
    if (!e || !ule_engine_available(e, err, sizeof err)) {
      fprintf(stderr, "two_engines: engine '%s' is not available: %s\n", names[k],
              e ? err : "not in the registry");
      return 3;
    }
    ulStatus st = uls_scene_run(&sc, e, NULL, NULL, NULL, NULL, NULL, &r[k], NULL, err, sizeof err);
    if (st != UL_OK) {
      fprintf(stderr, "two_engines: %s: %s: %s\n", names[k], ul_status_str(st), err);
      return 3;
    }
  }

  printf("%-18s %24s %24s %12s\n", "# metric", names[0], names[1], "rel. diff");
  const char* const metrics[] = {"speed", "cot", "power", "efficiency", "work", "dissipated"};
  for (size_t i = 0; i < sizeof metrics / sizeof metrics[0]; ++i) {
    const ulMetricDef* m = ul_metric_find(metrics[i]);
    const double a = ul_metric_real(m, &sc.params, &r[0]);
    const double b = ul_metric_real(m, &sc.params, &r[1]);
    printf("%-18s %24.17g %24.17g %+12.3e\n", m->name, a, b, (b - a) / fabs(a));
  }
  return 0;
}
