/* undulab figures: the paper's figures 4-9 (and any figure described the same way) as
 * PNG plots with PLplot.
 *
 * A preset (scenes/figures/NAME.ini, format in scenes/figures/README.md) names a base
 * scene, fixed overrides, the legend (the product of a few --vary-like axes, each value
 * with the paper's name) and up to four panels (each with its own overrides and x
 * axis). Each panel is one sweep (legend axes x the x axis, ul/sweep.h); a program runs
 * it (or reuses a cached CSV of it) and hands the plotted values to ulf_plot. An
 * overlay draws another engine's values (any engine of the registry) as markers.
 *
 * The library never prints and never exits; errors come back as a ulStatus with a
 * message naming the preset file, the line and the key. PLplot is optional at build
 * time: without it ulf_plot returns UL_ERR_BACKEND "built without PLplot".
 */
#ifndef UL_FIGURE_H
#define UL_FIGURE_H

#include <stddef.h>

#include "ul/core.h"
#include "ul/engine.h"
#include "ul/sweep.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULF_MAX_SETS 32
#define ULF_MAX_PANELS 4
#define ULF_MAX_LEGEND_AXES 3
#define ULF_MAX_NAMES 16
#define ULF_TXT 256

typedef struct ulfLegendAxis {
  char vary[ULF_TXT];                    /* KEY=SPEC as for --vary */
  char names[ULF_MAX_NAMES][64];         /* legend name of each value */
  int nnames;
} ulfLegendAxis;

typedef struct ulfPanel {
  char label[8];                         /* a, b, c, d */
  char title[ULF_TXT];
  char sets[ULF_MAX_SETS][ULF_TXT];
  int nsets;
  char x[ULF_TXT];                       /* KEY=start:stop:count */
  char xlabel[ULF_TXT];
  double ylo, yhi;                       /* fixed y range if ylo < yhi */
} ulfPanel;

typedef struct ulfPreset {
  char path[512];
  char title[ULF_TXT];
  char metric[64];                       /* CSV metric plotted (ENGINE.<metric>) */
  char ylabel[ULF_TXT];
  double yscale;                         /* y multiplier (100: efficiency in %) */
  char study[64];                        /* cache name shared by figures with the same runs */
  char scene[512];                       /* base scene ("" = built-in default) */
  char sets[ULF_MAX_SETS][ULF_TXT];
  int nsets;
  ulfLegendAxis legend[ULF_MAX_LEGEND_AXES];
  int nlegend;
  ulfPanel panels[ULF_MAX_PANELS];
  int npanels;
} ulfPreset;

/* What a program adds to a preset's runs. */
typedef struct ulfArgs {
  const char* scenes_dir;                /* where a preset's relative scene is */
  const char* const* sets;               /* extra "section.key=value" overrides; not kept */
  int nsets;
  int points;                            /* x points per curve (0 = the preset's) */
  int overlay_points;                    /* x points of the overlay engine's markers */
} ulfArgs;

/* Reads a preset. UL_OK, UL_ERR_IO or UL_ERR_PARSE with "file:line: what". Nullable: err. */
ulStatus ulf_preset_load(const char* path, ulfPreset* p, char* err, size_t err_sz);

/* The sweep of panel pn: the base scene + the preset's, the panel's and the program's
 * overrides; axes: the legend axes, then the x axis (with a->points, or
 * a->overlay_points for an overlay). engine: the registry engine that runs it. The plan
 * is initialised on success (ulw_plan_destroy it). UL_OK, or a failure with a message
 * naming the preset and the panel (UL_ERR_BACKEND: the engine is not available). */
ulStatus ulf_panel_plan(const ulfPreset* p, const ulfPanel* pn, const ulfArgs* a,
                        const uleEngine* engine, int overlay, ulwPlan* plan, char* err,
                        size_t err_sz);

/* FNV-1a of everything that fixes a panel's runs besides its axes (which a cached CSV's
 * header and rows carry): the overrides, the scene and its file's contents. */
unsigned long long ulf_panel_hash(const ulfPreset* p, const ulfPanel* pn, const ulfArgs* a);

/* The plotted metric of every grid point of plan from a sweep CSV at path (NAN where
 * missing or failed), for engine e of the plan; y has ulw_plan_total(plan) entries. */
ulStatus ulf_read_metric(const ulwPlan* plan, const char* path, ulwEngine e, const char* metric,
                         double* y, char* err, size_t err_sz);

/* 1 if the library was built with PLplot. */
int ulf_have_plplot(void);

/* Draws the figure into out (PNG, pngcairo): panel k from plans[k] and its values ys[k]
 * (ulw_plan_total entries, legend combinations x x points); with overlay_label (not
 * NULL) also the overlay markers from oplans[k] / oys[k], labelled so in the legend.
 * UL_OK, UL_ERR_BACKEND (no PLplot, PLplot wrote no file) or UL_ERR_NOMEM. */
ulStatus ulf_plot(const char* out, const ulfPreset* p, const ulwPlan* plans, double* const* ys,
                  const ulwPlan* oplans, double* const* oys, const char* overlay_label, char* err,
                  size_t err_sz);

/* The figure's whole study (every panel's native grid, nothing cached or plotted) on
 * `threads` threads: points run, failed points and wall time (s). */
typedef struct ulfBench {
  size_t points;
  size_t failed;
  double wall;
} ulfBench;

ulStatus ulf_bench(const ulfPreset* p, const ulfArgs* a, int threads, ulfBench* out, char* err,
                   size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_FIGURE_H */
