/* sweep_key: sweeps one scene key and prints speed and cost of transport at every value,
 * as a program built against an installed undulab (src/examples/README.md).
 *
 *   sweep_key [SCENE] KEY=SPEC [section.key=value]... [THREADS]
 *
 * SPEC as `undulab sweep --vary`: start:stop:count[:log], or v1,v2,... (e.g.
 * body.length=0.1:0.9:5); the assignments after it override the scene (`--set`). The
 * points run on THREADS threads (default: every processor); the rows come back in grid
 * order whatever the number of threads.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/sweep.h"

static int print_row(const ulwPoint* pt, const char* row, void* user) {
  const ulwPlan* plan = user;
  (void)row; /* the CSV row of `undulab sweep`; here the numbers themselves */
  const ulwEngineResult* e = &pt->eng[ULW_ENGINE_NATIVE];
  if (pt->status == UL_OK) {
    printf("%-12s %.17g %.17g\n", plan->axes[0].values[pt->index], e->result.metrics.speed,
           e->result.metrics.cot);
  } else {
    printf("%-12s failed: %s\n", plan->axes[0].values[pt->index], pt->message);
  }
  return 0; /* go on */
}

int main(int argc, char** argv) {
  const char* scene = NULL;
  const char* spec = NULL;
  const char* sets[64];
  int nsets = 0, threads = 0;
  for (int i = 1; i < argc; ++i) {
    if (strchr(argv[i], '=') && !spec) {
      spec = argv[i];
    } else if (strchr(argv[i], '=') && nsets < 64) {
      sets[nsets++] = argv[i];
    } else if (spec) {
      threads = atoi(argv[i]);
    } else {
      scene = argv[i];
    }
  }
  if (!spec) {
    fprintf(stderr, "usage: sweep_key [SCENE] KEY=SPEC [section.key=value]... [THREADS]\n");
    return 2;
  }

  /* the base scene (not finished: each point finishes its own copy), one axis */
  static ulsScene base;
  static ulwPlan plan;
  char err[1024] = "";
  ulStatus st = uls_scene_open(scene, sets, nsets, 0, &base, err, sizeof err);
  if (st == UL_OK) {
    ulw_plan_init(&plan, &base);
    st = ulw_plan_add_axis(&plan, spec, 0, err, sizeof err);
    if (st == UL_OK) st = ulw_plan_check(&plan, err, sizeof err);
  }
  if (st != UL_OK) {
    fprintf(stderr, "sweep_key: %s\n", err);
    ulw_plan_destroy(&plan);
    return 2;
  }

  /* every point of the grid, in order */
  const size_t n = ulw_plan_total(&plan);
  size_t* idx = malloc(n * sizeof *idx);
  if (!idx) return 3;
  for (size_t i = 0; i < n; ++i) idx[i] = i;
  printf("# %s  speed [m/s]  cot [J/(kg m)]\n", plan.axes[0].name);
  st = ulw_run_list(&plan, idx, n, threads, print_row, &plan, err, sizeof err);
  free(idx);
  ulw_plan_destroy(&plan);
  if (st != UL_OK) {
    fprintf(stderr, "sweep_key: %s\n", err);
    return 3;
  }
  return 0;
}
