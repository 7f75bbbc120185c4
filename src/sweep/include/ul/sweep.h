/* undulab sweeps: grids of runs over any scene key, run on threads, written as CSV.
 *
 * A plan is a base scene (loaded, --set overrides applied, NOT finished) plus axes.
 * An axis varies one scene key, or several keys linked to the same value
 * ("environment.mu_n+environment.c_n=..."), over a range (start:stop:count, linear
 * or log-spaced) or a list (v1,v2,...). The grid is the product of the axes in the
 * order they were added; point index i enumerates it row-major, the LAST axis
 * fastest, so the order is fixed by the command line alone.
 *
 * A point is run by copying the base scene, applying "key=value" for every axis
 * through uls_scene_set() (so any key a scene file accepts can be swept, with the
 * loader's checks), finishing it, and running every selected engine on it. A point
 * that fails (bad combination, numeric blow-up) is recorded with its reason; it
 * never stops a sweep.
 *
 * Determinism: each point depends only on the plan and its index (no shared state,
 * no wall clock, no seeds), and rows are formatted with %.17g, so a row's bytes do
 * not depend on the thread or process that computed it. ulw_run_list() hands rows
 * to its callback in list order whatever the number of threads.
 *
 * The library never prints and never exits; errors come back as ulStatus with a
 * message in a caller-owned buffer (err may be NULL).
 */
#ifndef UL_SWEEP_H
#define UL_SWEEP_H

#include <stddef.h>

#include "ul/core.h"
#include "ul/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULW_MAX_AXES 16      /* axes per plan */
#define ULW_MAX_LINKED 4     /* scene keys one axis may set together */
#define ULW_KEY_MAX 64       /* "section.key" text, including the NUL */
#define ULW_VALUE_MAX 96     /* one value text, including the NUL */
#define ULW_MSG_MAX 320      /* failure message of one point */
#define ULW_ROW_MAX 16384    /* longest CSV row (with newline and NUL) */

/* An engine of a sweep: its index in the engine registry (ul/engine.h), which runs it
 * through the one scene -> engine path (uls_scene_run); the library links no engine of
 * its own. */
typedef int ulwEngine;
#define ULW_ENGINE_NATIVE 0                /* registry engine 0: the reference (native) */
#define ULW_ENGINE_COUNT ULE_MAX_ENGINES   /* capacity of ulwPoint.eng */

/* The engine's name ("native", "bullet"; "?" if out of range). */
const char* ulw_engine_name(ulwEngine e);

/* One axis of the grid. */
typedef struct ulwAxis {
  char name[ULW_MAX_LINKED * ULW_KEY_MAX]; /* the CSV column: keys joined by '+' */
  char keys[ULW_MAX_LINKED][ULW_KEY_MAX];  /* scene keys set to each value ("body.length") */
  int nkeys;
  int count;                               /* values (>= 1) */
  char (*values)[ULW_VALUE_MAX];           /* count value texts, owned; numbers print as the
                                              shortest text that reads back to the same double */
  double* numbers;                         /* count numeric values (NAN for a non-numeric text) */
  int log;                                 /* 1: range was log-spaced */
} ulwAxis;

typedef struct ulwPlan {
  ulsScene base;                 /* loaded + overridden, not finished */
  ulwAxis axes[ULW_MAX_AXES];
  int naxes;
  unsigned engines;              /* bit (1u << registry index) per engine to run */
} ulwPlan;

/* Starts a plan on a copy of base (which must not have been finished), with the
 * native engine selected and no axes. */
void ulw_plan_init(ulwPlan* plan, const ulsScene* base);
void ulw_plan_destroy(ulwPlan* plan); /* frees the axes; NULL is a no-op */

/* Adds an axis from "KEY[+KEY...]=SPEC", SPEC one of
 *   start:stop:count        count values, linear (or log if log_default != 0)
 *   start:stop:count:log    log-spaced (start, stop > 0); ":lin" forces linear
 *   v1,v2,...               a list of value texts, passed to the scene as given
 *                           (a per-joint list uses blanks: "body.stiffness=1 2,4 8")
 * count >= 1 (count 1 gives start). Keys must be "section.key" and appear in no other
 * axis. UL_OK, UL_ERR_RANGE / UL_ERR_PARSE / UL_ERR_NOMEM with a message. The keys are
 * checked against the scene only when points are made (ulw_plan_check). */
ulStatus ulw_plan_add_axis(ulwPlan* plan, const char* spec, int log_default, char* err,
                           size_t err_sz);

/* Selects the engines from a comma-separated list of registry names ("native",
 * "native,bullet"). UL_ERR_RANGE for an unknown name, UL_ERR_BACKEND if an engine is not
 * available (its module missing; the message says why). */
ulStatus ulw_plan_engines(ulwPlan* plan, const char* list, char* err, size_t err_sz);

/* Number of grid points (product of the axis counts; 1 with no axes); SIZE_MAX if the
 * product does not fit in a size_t. */
size_t ulw_plan_total(const ulwPlan* plan);

/* Per-axis value indices of grid point idx (naxes entries). */
void ulw_plan_point_index(const ulwPlan* plan, size_t idx, int* value_idx);

/* The finished scene of point idx: base + every axis' value, then uls_scene_finish.
 * UL_OK or the loader's status with its message prefixed by the point's values. */
ulStatus ulw_plan_point_scene(const ulwPlan* plan, size_t idx, ulsScene* out, char* err,
                              size_t err_sz);

/* Checks that every axis key is a scene key that accepts at least one of the axis'
 * values, so that a misspelt key is a usage error, not a grid of failed points.
 * Single values the scene rejects are not errors: their points fail with the
 * loader's message. */
ulStatus ulw_plan_check(const ulwPlan* plan, char* err, size_t err_sz);

/* ---- one point -------------------------------------------------------------------- */

typedef struct ulwEngineResult {
  int ran;                   /* 1 if the engine was selected */
  ulStatus status;           /* UL_OK, or why it failed */
  ulResult result;           /* valid if status == UL_OK */
} ulwEngineResult;

typedef struct ulwPoint {
  size_t index;                          /* grid index */
  ulStatus status;                       /* UL_OK if the scene was valid and every engine ran */
  char message[ULW_MSG_MAX];             /* "" or the reason(s) it failed */
  ulwEngineResult eng[ULW_ENGINE_COUNT];
} ulwPoint;

/* Runs grid point idx with every selected engine. Always fills out; returns its
 * status (a failure of the point, not of the call). Thread-safe: points share nothing. */
ulStatus ulw_point_run(const ulwPlan* plan, size_t idx, ulwPoint* out);

/* ---- CSV ----------------------------------------------------------------------------
 * Columns: index, one per axis (axis name), status ("ok" / "failed"), then for each
 * selected engine E (in registry order, native first) E.status and the sweep columns
 * of the metrics table (ul/metrics.h, ulMetricDef.sweep): E.speed [m/s],
 * E.distance [m], E.lateral [m], E.duration [s], E.cycles [1], E.cot [J/(kg m)],
 * E.cot_min [J/(kg m)], E.efficiency [1], E.power [W], E.energy_per_cycle [J],
 * E.work [J], E.dissipated [J], E.diss_friction [J], E.diss_damping [J],
 * E.delta_u [J], E.residual [1], E.mode (undulation / reversed), E.steps, and last
 * message (quoted; empty when ok). Metrics of a failed engine are empty. Numbers
 * print with %.17g. Nothing depends on the wall clock. */

/* The comment lines a sweep file starts with (each "# ...\n"), its provenance: the
 * version and source revision, the base scene (path, its --set keys with values), every
 * axis with its values, the engines. Readers skip lines starting with '#' before the
 * header (ulw_rows_load does). UL_ERR_RANGE if they do not fit. */
ulStatus ulw_csv_preamble(const ulwPlan* plan, char* buf, size_t sz);

/* Header line (with newline). UL_ERR_RANGE if it does not fit. */
ulStatus ulw_csv_header(const ulwPlan* plan, char* buf, size_t sz);

/* One row (with newline). UL_ERR_RANGE if it does not fit. */
ulStatus ulw_csv_row(const ulwPlan* plan, const ulwPoint* pt, char* buf, size_t sz);

/* Index of the metric columns: the number of columns before the first engine metric
 * for engine e, or -1 if e is not selected. Use with ulw_csv_field(). */
int ulw_csv_column(const ulwPlan* plan, ulwEngine e, const char* metric);

/* Copies field number col (0-based) of a CSV line into out (unquoted). 1 if present,
 * 0 if the line has fewer fields. */
int ulw_csv_field(const char* line, int col, char* out, size_t out_sz);

/* If line is a complete row of this plan (index in range, and the axis values in it
 * equal the grid's values for that index), stores its index in *idx and returns 1;
 * else 0. */
int ulw_csv_row_match(const ulwPlan* plan, const char* line, size_t* idx);

/* ---- running many points ------------------------------------------------------------ */

/* Called once per point, in the order of the list, never concurrently. row is the CSV
 * row of pt (with newline). Return nonzero to stop the sweep early (ulw_run_list then
 * returns UL_ERR_ARG after the running points finish). */
typedef int (*ulwRowFn)(const ulwPoint* pt, const char* row, void* user);

/* Runs the points idx[0..n-1] on `threads` threads (1 = in the calling thread; 0 = the
 * number of online processors), calling fn for each in list order. Results do not
 * depend on threads. UL_OK, UL_ERR_NOMEM, UL_ERR_BACKEND (thread creation) or
 * UL_ERR_ARG (stopped by fn). Nullable: err. */
ulStatus ulw_run_list(const ulwPlan* plan, const size_t* idx, size_t n, int threads,
                      ulwRowFn fn, void* user, char* err, size_t err_sz);

/* ---- CSV files and --resume --------------------------------------------------------- */

/* Reads an existing sweep file of this plan: rows[i] (total entries, owned by the
 * caller, free with ulw_rows_free) receives a copy of the row of grid point i if the
 * file has one, else NULL. A missing file gives all NULL and UL_OK. An incomplete
 * last line (a run killed while writing) is ignored. UL_ERR_PARSE if the file's
 * header differs from this plan's (another sweep), UL_ERR_IO if unreadable. */
ulStatus ulw_rows_load(const ulwPlan* plan, const char* path, char** rows, char* err,
                       size_t err_sz);
void ulw_rows_free(char** rows, size_t n); /* frees the strings, not the array */

/* Writes the preamble, the header and the non-NULL rows in grid order to path (through path.tmp and a
 * rename, so a reader never sees half a file). UL_ERR_IO on failure. */
ulStatus ulw_rows_write(const ulwPlan* plan, const char* path, char* const* rows, char* err,
                        size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_SWEEP_H */
