/* Fuzz harness: `undulab figure` presets (src/cli/cmd_figure.c: preset_load, and
 * panel_plan, which turns a panel into a sweep plan through uls_scene_set and
 * ulw_plan_add_axis).
 *
 * The preset reader is static in cmd_figure.c, so this file includes that source (its
 * one public function renamed so that it does not clash with the CLI objects linked
 * in). The input is the preset text, read through an in-memory memfd by its
 * /proc/self/fd path. Checks: the reader returns 0 or 2 (bad preset); an accepted preset
 * has 1..4 panels, each with an x axis and a label, at most 3 legend axes of at most 16
 * names; each panel's plan is built (or refused with exit code 2), also with the x count
 * overridden as --points does. A preset's base scene is looked up only if it is a plain
 * file name (letters, digits, '_', ending in ".ini"), so that a fuzzed name cannot make
 * the harness read /dev/stdin or a device (the scene loader has its own harness), and
 * only if no axis is a range of more than ULF_MAX_COUNT values (see ulf_huge_range).
 * Messages go to stderr through ul_cli_error; the libFuzzer binary silences that stream.
 */
#define ul_cmd_figure ulf_cmd_figure_unused
#include "../../src/cli/cmd_figure.c"
#undef ul_cmd_figure

#include "fuzz_common.h"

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

ulStatus ulf_figure_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  char path[64];
  int fd = ulf_memfd(data, size, path);
  Preset* p = malloc(sizeof *p);
  ULF_CHECK(p != NULL, "out of memory");
  int rc = preset_load(path, p);
  ulf_memfd_close(fd);
  ULF_CHECK(rc == UL_EXIT_OK || rc == UL_EXIT_USAGE, "preset_load returned %d", rc);
  snprintf(msg, msg_sz, "preset_load: exit %d", rc);
  if (rc == UL_EXIT_OK) {
    ULF_CHECK(p->npanels >= 1 && p->npanels <= MAX_PANELS, "%d panels", p->npanels);
    ULF_CHECK(p->nlegend >= 0 && p->nlegend <= MAX_LEGEND_AXES, "%d legend axes", p->nlegend);
    ULF_CHECK(p->study[0] != '\0' && p->metric[0] != '\0', "no study or metric");
    for (int i = 0; i < p->nlegend; ++i) {
      ULF_CHECK(p->legend[i].nnames >= 0 && p->legend[i].nnames <= MAX_NAMES, "%d names",
                p->legend[i].nnames);
    }
    for (int k = 0; k < p->npanels; ++k) {
      const Panel* pn = &p->panels[k];
      ULF_CHECK(pn->x[0] != '\0' && pn->label[0] != '\0', "panel %d without x or label", k);
      ULF_CHECK(pn->nsets >= 0 && pn->nsets <= MAX_SETS, "panel %d: %d sets", k, pn->nsets);
      if (!plain_scene_name(p->scene) || ulf_huge_range(pn->x)) continue;
      int huge = 0;
      for (int i = 0; i < p->nlegend; ++i) huge |= ulf_huge_range(p->legend[i].vary);
      if (huge) continue;
      for (int points = 0; points <= 3; points += 3) {
        FigArgs fa;
        memset(&fa, 0, sizeof fa);
        fa.points = points;
        ulwPlan* plan = calloc(1, sizeof *plan);
        ULF_CHECK(plan != NULL, "out of memory");
        int prc = panel_plan(p, pn, &fa, 0, plan);
        ULF_CHECK(prc == UL_EXIT_OK || prc == UL_EXIT_USAGE, "panel_plan returned %d", prc);
        if (prc == UL_EXIT_OK) {
          ULF_CHECK(plan->naxes == p->nlegend + 1, "panel plan has %d axes", plan->naxes);
          ULF_CHECK(points == 0 || plan->axes[plan->naxes - 1].count == points,
                    "--points %d gives %d x values", points, plan->axes[plan->naxes - 1].count);
        }
        ulw_plan_destroy(plan);
        free(plan);
      }
    }
  }
  free(p);
  return rc == UL_EXIT_OK ? UL_OK : UL_ERR_PARSE;
}

#ifdef UL_FUZZ_MAIN
int LLVMFuzzerInitialize(int* argc, char*** argv);
int LLVMFuzzerInitialize(int* argc, char*** argv) {
  (void)argc;
  (void)argv;
  /* ul_cli_error prints every refusal: silence the stdio stream only (libFuzzer and the
     sanitizers report on file descriptor 2 directly, ULF_CHECK too) */
  FILE* devnull = fopen("/dev/null", "w");
  if (devnull) stderr = devnull;
  return 0;
}
#endif

ULF_DEFINE_FUZZER(ulf_figure_one)
