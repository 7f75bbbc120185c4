/* undulab figures: the paper's figures 4-9 (and any figure described the same way) as
 * PNG, SVG or PDF plots with PLplot (cairo drivers).
 *
 * A preset (scenes/figures/NAME.ini, format in scenes/figures/README.md) names a base
 * scene, fixed overrides, the legend (the product of a few --vary-like axes, each value
 * with the paper's name) and up to four panels (each with its own overrides and x
 * axis). Each panel is one sweep (legend axes x the x axis, ul/sweep.h); a program runs
 * it (or reuses a cached CSV of it) and hands the plotted values to ulf_plot. An
 * overlay draws another engine's values (any engine of the registry) as markers.
 *
 * How a figure reads: colour by the first legend axis, line style and marker by the
 * second (Okabe-Ito colours, safe for colour-blind readers); reversed runs (distance
 * < 0, polychaete-like) are points of their own kind: a curve is split into runs of
 * forward and reversed points (ulf_segments) and no line joins the two. Where the
 * reversed values are negative (COT, speed) they are drawn in a grey band below the
 * panel on a log scale of their magnitude; elsewhere (efficiency) as crosses. A caption
 * line under the panels names every fixed parameter (ulf_caption) and any override of
 * the program; PNG and SVG files also carry it as metadata (PNG iTXt chunks Title,
 * Description, Software, Command; SVG <title>, <desc>, <metadata>).
 *
 * The library never prints and never exits; errors come back as a ulStatus with a
 * message naming the preset file, the line and the key. PLplot prints its own warnings
 * on stderr: ulf_plot catches them (stderr is redirected while PLplot draws) and hands
 * them back. PLplot is optional at build time: without it ulf_plot returns
 * UL_ERR_BACKEND "built without PLplot".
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
  char names[ULF_MAX_NAMES][64];         /* legend name of each value (PLplot text) */
  int nnames;
  char label[ULF_TXT];                   /* heading of the axis in the legend ("" = none) */
} ulfLegendAxis;

/* y axis of a panel. */
typedef enum ulfYAxis { ULF_Y_LINEAR = 0, ULF_Y_LOG, ULF_Y_COUNT } ulfYAxis;

typedef struct ulfPanel {
  char label[8];                         /* a, b, c, d */
  char title[ULF_TXT];
  char sets[ULF_MAX_SETS][ULF_TXT];
  int nsets;
  char x[ULF_TXT];                       /* KEY=start:stop:count */
  char xlabel[ULF_TXT];
  double ylo, yhi;                       /* fixed y range if ylo < yhi (of the forward
                                            values when reversed runs have a band) */
  ulfYAxis yaxis;                        /* linear (default) or log (forward values > 0) */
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
  int points;                            /* x points per curve (0 = the preset's; else >= 2) */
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

/* ---- output formats -------------------------------------------------------------------- */

typedef enum ulfFormat { ULF_FORMAT_PNG = 0, ULF_FORMAT_SVG, ULF_FORMAT_PDF, ULF_FORMAT_COUNT } ulfFormat;

/* The format of an output file by its extension (.png, .svg, .pdf, any case), or -1 if
 * the name has none of them. */
int ulf_format_of(const char* path);
const char* ulf_format_name(ulfFormat f); /* "png", "svg", "pdf"; "?" out of range */

/* ---- curves: forward and reversed points ---------------------------------------------- */

typedef enum ulfPointKind {
  ULF_POINT_MISSING = 0,  /* no value (failed or not run): a gap */
  ULF_POINT_FORWARD,      /* the body went forward (distance >= 0) */
  ULF_POINT_REVERSED,     /* it went backwards (distance < 0): polychaete-like */
  ULF_POINT_COUNT
} ulfPointKind;

/* The kind of one point: missing if y is not finite; else reversed if distance < 0,
 * forward if distance >= 0; with distance NAN (not known) the sign of y decides. */
ulfPointKind ulf_point_kind(double y, double distance);

/* A run of consecutive points of one kind: indices [begin, end). */
typedef struct ulfSegment {
  size_t begin, end;
  ulfPointKind kind;      /* ULF_POINT_FORWARD or ULF_POINT_REVERSED */
} ulfSegment;

/* Splits a curve of n points (y[i], distance[i]; distance may be NULL: the sign of y)
 * into its maximal runs of forward or reversed points, in order; missing points end a
 * run and belong to none. A line is drawn inside a run only, so no line crosses a
 * reversal or a gap. out has room for n segments; returns the number written. */
size_t ulf_segments(const double* y, const double* distance, size_t n, ulfSegment* out);

/* ---- drawing ------------------------------------------------------------------------- */

/* The values of one panel: its plan and, per grid point (ulw_plan_total entries, legend
 * combinations x x points), the plotted metric and the distance travelled. */
typedef struct ulfSeries {
  const ulwPlan* plan;
  const double* y;         /* the metric (before the preset's yscale); NAN = missing */
  const double* distance;  /* m; NULL: a point is reversed if y < 0 */
} ulfSeries;

/* The caption of a figure from the panels' plans (p->npanels of them): text, UTF-8,
 * without PLplot escapes. fixed gets the fixed parameters, items separated by "; "
 * ("N = 3; M = 0.35 kg (a, b); ...; k, b as legend; ...; coulomb friction; auto
 * integrator, rtol = 1e-5; native engine; 40 points per curve"); overrides gets what the
 * program changed (a->points, a->overlay_points, a->sets: "--points 8 --set
 * run.end=10"; "" if nothing). overlay_engine: the engine of the overlay markers (NULL:
 * none). Nullable: a, overlay_engine. */
void ulf_caption(const ulfPreset* p, const ulwPlan* plans, const ulfArgs* a,
                 const char* overlay_engine, char* fixed, size_t fixed_sz, char* overrides,
                 size_t overrides_sz);

/* PLplot text ("#gw#d1#u", "J kg#u-1#d") as plain UTF-8 ("ω1", "J kg-1"). */
void ulf_plain_text(const char* plplot, char* out, size_t out_sz);

/* How to draw. ulf_plot_opts_default() fills it: 1200 x 840, no overlay, no command. */
typedef struct ulfPlotOpts {
  const char* out;            /* the file; its extension chooses the format (ulf_format_of) */
  int width, height;          /* page size: pixels (PNG) or points (SVG, PDF), 200..8000 */
  const ulfSeries* overlay;   /* NULL, or p->npanels series of another engine: markers */
  const char* overlay_label;  /* its legend text (required with overlay) */
  const char* overlay_engine; /* its engine name, for the caption (nullable) */
  const ulfArgs* args;        /* the program's overrides, named in the caption (nullable) */
  const char* command;        /* the command line, for the metadata (nullable) */
  char* log;                  /* PLplot's own messages (warnings), "" if none (nullable) */
  size_t log_sz;
  /* nullable: asked before the finished file is renamed into place; nonzero (an interrupt)
     abandons it (temporary file removed, UL_ERR_ARG "cancelled") */
  int (*cancel)(void* user);
  void* cancel_user;
} ulfPlotOpts;

ulfPlotOpts ulf_plot_opts_default(void);

/* Draws the figure: panel k from panels[k] (p->npanels of them). The file is written
 * through a temporary file next to it and renamed, so it is never half-written.
 * UL_OK; UL_ERR_ARG (unknown extension, bad size, a panel with fewer than 2 x points);
 * UL_ERR_IO (the file cannot be written); UL_ERR_BACKEND (no PLplot, PLplot failed);
 * UL_ERR_NOMEM. Not thread-safe (PLplot has one global stream; stderr is redirected
 * while it draws). */
ulStatus ulf_plot(const ulfPreset* p, const ulfSeries* panels, const ulfPlotOpts* o, char* err,
                  size_t err_sz);

/* The preset names (NAME of NAME.ini, sorted, space-separated) in a directory, e.g.
 * "fig4 fig5 fig6 fig7 fig8 fig9". UL_OK or UL_ERR_IO. */
ulStatus ulf_preset_names(const char* dir, char* out, size_t out_sz, char* err, size_t err_sz);

/* The figure's whole study (every panel's native grid, nothing cached or plotted) on
 * `threads` threads: points run, failed points and wall time (s). */
typedef struct ulfBench {
  size_t points;
  size_t failed;
  double wall;                     /* s, the whole study */
  double panel_wall[ULF_MAX_PANELS]; /* s, each panel's sweep */
} ulfBench;

ulStatus ulf_bench(const ulfPreset* p, const ulfArgs* a, int threads, ulfBench* out, char* err,
                   size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_FIGURE_H */
