/* Fuzz harness: `undulab figure` presets (src/figure: ulf_preset_load, and
 * ulf_panel_plan, which turns a panel into a sweep plan through uls_scene_set and
 * ulw_plan_add_axis).
 *
 * The input is the preset text, read through an in-memory memfd by its /proc/self/fd
 * path. Checks: the reader returns UL_OK or a parse/io error with a message; an accepted
 * preset has 1..4 panels, each with an x axis and a label, at most 3 legend axes of at
 * most 16 names; each panel's plan is built (or refused as bad input), also with the x
 * count overridden as --points does. A preset's base scene is looked up only if it is a
 * plain file name (letters, digits, '_', ending in ".ini"), so that a fuzzed name cannot
 * make the harness read /dev/stdin or a device (the scene loader has its own harness),
 * and only if no axis is a range of more than ULZ_MAX_COUNT values (see ulz_huge_range).
 */
#include <stdlib.h>
#include <string.h>

#include "fuzz_common.h"
#include "ul/figure.h"

static int plain_scene_name(const char* s) {
  if (s[0] == '\0') return 1; /* the built-in default */
  size_t n = strlen(s);
  if (n < 5 || strcmp(s + n - 4, ".ini") != 0) return 0;
  for (size_t i = 0; i + 4 < n; ++i) {
    char c = s[i];
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) {
      return 0;
    }
  }
  return 1;
}

ulStatus ulz_figure_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  char path[64], err[1024] = "";
  int fd = ulz_memfd(data, size, path);
  ulfPreset* p = malloc(sizeof *p);
  ULZ_CHECK(p != NULL, "out of memory");
  ulStatus st = ulf_preset_load(path, p, err, sizeof err);
  ulz_memfd_close(fd);
  ULZ_CHECK(st == UL_OK || st == UL_ERR_PARSE || st == UL_ERR_IO, "ulf_preset_load returned %s",
            ul_status_str(st));
  ULZ_CHECK(st == UL_OK || err[0] != '\0', "a refused preset without a message");
  snprintf(msg, msg_sz, "ulf_preset_load: %s", st == UL_OK ? "ok" : err);
  if (st == UL_OK) {
    ULZ_CHECK(p->npanels >= 1 && p->npanels <= ULF_MAX_PANELS, "%d panels", p->npanels);
    ULZ_CHECK(p->nlegend >= 0 && p->nlegend <= ULF_MAX_LEGEND_AXES, "%d legend axes", p->nlegend);
    ULZ_CHECK(p->study[0] != '\0' && p->metric[0] != '\0', "no study or metric");
    for (int i = 0; i < p->nlegend; ++i) {
      ULZ_CHECK(p->legend[i].nnames >= 0 && p->legend[i].nnames <= ULF_MAX_NAMES, "%d names",
                p->legend[i].nnames);
    }
    for (int k = 0; k < p->npanels; ++k) {
      const ulfPanel* pn = &p->panels[k];
      ULZ_CHECK(pn->x[0] != '\0' && pn->label[0] != '\0', "panel %d without x or label", k);
      ULZ_CHECK(pn->nsets >= 0 && pn->nsets <= ULF_MAX_SETS, "panel %d: %d sets", k, pn->nsets);
      if (!plain_scene_name(p->scene) || ulz_huge_range(pn->x)) continue;
      int huge = 0;
      for (int i = 0; i < p->nlegend; ++i) huge |= ulz_huge_range(p->legend[i].vary);
      if (huge) continue;
      for (int points = 0; points <= 3; points += 3) {
        ulfArgs fa;
        memset(&fa, 0, sizeof fa);
        fa.scenes_dir = UL_SCENES_DIR;
        fa.points = points;
        ulwPlan* plan = calloc(1, sizeof *plan);
        ULZ_CHECK(plan != NULL, "out of memory");
        char perr[1024] = "";
        ulStatus ps = ulf_panel_plan(p, pn, &fa, ule_engine_at(0), 0, plan, perr, sizeof perr);
        ULZ_CHECK(ps == UL_OK || ps == UL_ERR_PARSE || ps == UL_ERR_RANGE || ps == UL_ERR_IO,
                  "ulf_panel_plan returned %s", ul_status_str(ps));
        if (ps == UL_OK) {
          ULZ_CHECK(plan->naxes == p->nlegend + 1, "panel plan has %d axes", plan->naxes);
          ULZ_CHECK(points == 0 || plan->axes[plan->naxes - 1].count == points,
                    "--points %d gives %d x values", points, plan->axes[plan->naxes - 1].count);
          ulw_plan_destroy(plan);
        }
        free(plan);
      }
    }
  }
  free(p);
  return st == UL_OK ? UL_OK : UL_ERR_PARSE;
}

#ifdef UL_FUZZ_MAIN
int LLVMFuzzerInitialize(int* argc, char*** argv);
int LLVMFuzzerInitialize(int* argc, char*** argv) {
  (void)argc;
  (void)argv;
  /* ul_cli_error prints every refusal: silence the stdio stream only (libFuzzer and the
     sanitizers report on file descriptor 2 directly, ULZ_CHECK too) */
  FILE* devnull = fopen("/dev/null", "w");
  if (devnull) stderr = devnull;
  return 0;
}
#endif

ULZ_DEFINE_FUZZER(ulz_figure_one)
