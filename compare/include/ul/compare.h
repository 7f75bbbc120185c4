/* undulab compare: runs several engines on one parsed scene and says how far apart
 * they are.
 *
 * Every engine runs the same ulsScene (one struct: "identical inputs"), sampled at the
 * same times (params.sample_dt is fixed before the first run, 1/64 of a cycle when the
 * scene leaves it at 0). For each metric the report holds every engine's value, the
 * absolute and relative discrepancy against the reference engine (native by default),
 * the tolerance that applies and pass/fail, and the scene's [expect] value:
 *
 *   scalar metrics  speed, distance, cot, power, energy_per_cycle, efficiency, work,
 *                   dissipated (ul_metrics_compute over each engine's own ledger);
 *                   relative discrepancy |v - v_ref| / |v_ref|.
 *   head_rms        RMS over the measuring window of the distance between the engines'
 *                   head points, divided by the body length L. The head is the leading
 *                   end P_N (the end of the driven link N): the body travels from link 1
 *                   towards link N, so the driven end leads the motion.
 *   path_rms        the same for the centre of mass.
 *                   Both are already relative (a fraction of L): the value of the
 *                   reference engine is 0, abs = RMS in m, rel = RMS / L.
 *   amplitude_J     joint J's angle phi_J = theta_J - theta_{J+1} (J = 1..N-1, joint J
 *                   between links J and J+1): first harmonic fitted by least squares
 *                   over the window, phi ~ c + A sin(omega t - lag); amplitude A in rad,
 *                   relative discrepancy |A - A_ref| / |A_ref|.
 *   phase_lag_J     lag in rad, in (-pi, pi], relative to the drive a sin(omega t);
 *                   abs = the lag difference wrapped to (-pi, pi], rel = |abs| / (2 pi)
 *                   (a fraction of a cycle).
 * [tolerance] keys: each scalar metric by name; head_rms, path_rms; amplitude and
 * phase_lag apply to every joint. A tolerance applies to every non-reference engine.
 *
 * Engines are reached through ulcEngine only (compare never sees an engine's own
 * types): ulc_engine_make turns any engine of the registry (ul/engine.h), "NAME" or
 * "NAME:VARIANT", into one; ulc_engine_native() is the reference. Tests may write
 * their own adapters. Scalar rows come from the metrics table (ul/metrics.h).
 *
 * The library never prints and never exits: functions return a ulStatus (with a message
 * in err), and the report writers write to a stream the caller owns. Outputs do not
 * depend on the wall clock: the same binary on the same input gives the same bytes.
 */
#ifndef UL_COMPARE_H
#define UL_COMPARE_H

#include <stddef.h>
#include <stdio.h>

#include "ul/core.h"
#include "ul/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULC_MAX_ENGINES 4                      /* engines per comparison (reference included) */
#define ULC_MAX_ROWS (10 + 2 + 2 * UL_MAX_JOINTS) /* metric rows of one report */
#define ULC_MAX_DT 6                           /* levels of a dt study */
#define ULC_NAME_MAX 32

/* ---- engines ----------------------------------------------------------------------- */

/* What an engine reports about itself and its run (for reports). */
typedef struct ulcEngineInfo {
  char version[64];      /* software and version, e.g. "undulab core 0.1.0", "Bullet 3.24" */
  char precision[16];    /* floating point precision, e.g. "double" */
  char settings[128];    /* one line: integrator and tolerances, or step and friction mode */
  double dt;             /* nominal fixed step, s; 0 for an adaptive integrator */
  double tracking_error; /* max |theta_N - drive|, rad; 0 when the drive is exact */
  long steps;            /* steps taken */
  double wall_time;      /* s of wall time; never written to a report (not deterministic) */
} ulcEngineInfo;

typedef struct ulcEngine ulcEngine;

/* Runs the finished scene sc exactly like ul_run runs its params: samples every
 * sc->params.sample_dt from t = 0 into traj (never NULL here), fills out and info.
 * UL_OK, or a failure status with a message. */
typedef ulStatus (*ulcEngineRunFn)(const ulcEngine* e, const ulsScene* sc, ulTrajectory* traj,
                                   ulResult* out, ulcEngineInfo* info, char* err, size_t err_sz);

/* The native dry-friction law engine e is to be compared with on scene sc (see
 * uleEngine.native_law): UL_OK with *law set, or UL_OK with *law = UL_FRICTION_LAW_COUNT
 * for no preference, or a failure of the engine's options. */
typedef ulStatus (*ulcNativeLawFn)(const ulcEngine* e, const ulsScene* sc, ulFrictionLaw* law,
                                   char* err, size_t err_sz);

struct ulcEngine {
  const char* name;    /* "native", "bullet", "bullet:contact"; shown in reports */
  ulcEngineRunFn run;
  void* user;          /* adapter data, owned by whoever made the engine; may be NULL */
  int fixed_step;      /* 1: the engine steps at the scene key step_key (unset = its
                          default), so a dt study can vary it; 0: adaptive (left alone) */
  const char* step_key; /* fixed_step: "section.key" of the step ("bullet.dt") */
  ulcNativeLawFn native_law; /* NULL: no preference */
};

/* The reference engine of the registry (the native reduced model). Static storage;
 * never NULL. */
const ulcEngine* ulc_engine_native(void);

/* Storage of an engine of the registry as a ulcEngine. engine.name and engine.user
 * point into the slot: keep it in place (do not copy it) while the engine is used. */
typedef struct ulcEngineSlot {
  ulcEngine engine;
  const uleEngine* e;                   /* the registry's descriptor */
  char name[ULC_NAME_MAX];              /* the spec, "bullet:contact" */
  char variant[ULE_VALUE_MAX];          /* "contact" ("" none) */
  char step_key[ULE_NAME_MAX + ULE_KEY_MAX]; /* "bullet.dt" for a fixed-step engine */
  double test_scale_mu_n;               /* tests only: the engine runs with mu_n x this (1 none) */
} ulcEngineSlot;

/* Fills slot for the engine spec "NAME" or "NAME:VARIANT" of the registry (the variant
 * sets the engine's variant key, e.g. bullet:contact = bullet with bullet.friction =
 * contact). test_scale_mu_n != 1 perturbs mu_n of every engine but the reference (a
 * tolerance gate must be able to fail); the settings line says so. UL_OK, or
 * UL_ERR_RANGE "unknown engine ..." with the available names. Nullable: err. */
ulStatus ulc_engine_make(const char* spec, double test_scale_mu_n, ulcEngineSlot* slot, char* err,
                         size_t err_sz);

/* ---- options ------------------------------------------------------------------------ */

/* A tolerance given outside the scene (command line). Wins over the scene's value. */
typedef struct ulcTolerance {
  char metric[ULS_NAME_MAX]; /* a [tolerance] key: uls_metric_known(metric, 1) */
  double rel;                /* relative tolerance (> 0) */
} ulcTolerance;

/* Which dry-friction law the reference (native) engine runs with in dry and hybrid media. */
typedef enum ulcNativeLaw {
  ULC_NATIVE_PAIRED = 0, /* default: the law the other engines pair with (explicit applied
                            friction: tanh with the same width; true stiction: the exact
                            Coulomb law), unless the scene file sets environment.friction_law;
                            engines that pair with different laws cannot share one report */
  ULC_NATIVE_SCENE,      /* the scene's law (its default: coulomb) */
  ULC_NATIVE_COULOMB,    /* force the exact law */
  ULC_NATIVE_TANH,       /* force the regularised law */
  ULC_NATIVE_COUNT
} ulcNativeLaw;

/* "paired", "scene", "coulomb", "tanh" -> law; UL_ERR_RANGE if unknown. */
ulStatus ulc_native_law_parse(const char* name, ulcNativeLaw* out);

/* The law the reference runs with when the non-reference engines engines[0..n-1] are
 * compared on sc under choice c: UL_OK with *law, or UL_ERR_RANGE when they pair with
 * different laws (the message names them). Nullable: err. */
ulStatus ulc_native_law_for(const ulsScene* sc, ulcNativeLaw c, const ulcEngine* const* engines,
                            int n, ulFrictionLaw* law, char* err, size_t err_sz);

/* The reports of one scene: engines[0] is the reference, engines[1..n-1] the others. With
 * the default pairing, engines that pair with different laws (bullet and bullet:contact on
 * dry ground) make one report each: returns the number of reports (1 or 2) and group[i]
 * (0 or 1) for each engine (the reference, group[0] = 0, belongs to both). */
int ulc_pair_groups(const ulsScene* sc, ulcNativeLaw c, const ulcEngine* const* engines, int n,
                    int* group);

typedef struct ulcOptions {
  int reference;                    /* index of the reference engine (default 0) */
  ulcNativeLaw native_law;          /* the reference's dry-friction law (default paired) */
  const ulcTolerance* tolerances;   /* overrides, may be NULL; not kept after the call */
  int n_tolerances;
  int dt_levels;                    /* 0: no dt study; otherwise 3..ULC_MAX_DT: every
                                       fixed-step engine also runs at dt/2 ... dt/2^(levels-1) */
} ulcOptions;

/* reference 0, no overrides, no dt study. */
ulcOptions ulc_options_default(void);

/* Checks a command-line tolerance "metric=rel". UL_OK or UL_ERR_RANGE / UL_ERR_PARSE with
 * a message. Nullable: err. */
ulStatus ulc_tolerance_parse(const char* text, ulcTolerance* out, char* err, size_t err_sz);

/* ---- report ------------------------------------------------------------------------- */

typedef enum ulcRowKind {
  ULC_ROW_METRIC = 0, /* scalar metric of ul_metrics_compute */
  ULC_ROW_PATH,       /* head_rms, path_rms */
  ULC_ROW_AMPLITUDE,  /* amplitude_J */
  ULC_ROW_PHASE,      /* phase_lag_J */
  ULC_ROW_KIND_COUNT
} ulcRowKind;

typedef enum ulcTolSource {
  ULC_TOL_NONE = 0,   /* no tolerance: reported, not checked */
  ULC_TOL_SCENE,      /* the scene's [tolerance] section (tol_line) */
  ULC_TOL_OPTION,     /* ulcOptions.tolerances (command line) */
  ULC_TOL_SOURCE_COUNT
} ulcTolSource;

typedef enum ulcCheck { ULC_CHECK_NONE = -1, ULC_CHECK_FAIL = 0, ULC_CHECK_PASS = 1 } ulcCheck;

typedef struct ulcRow {
  char name[ULS_NAME_MAX];          /* "speed", "head_rms", "amplitude_1", ... */
  char tol_key[ULS_NAME_MAX];       /* the [tolerance] key that governs it ("amplitude") */
  const char* unit;                 /* of value and abs_diff: "m/s", "rad", "1", ... */
  ulcRowKind kind;
  double value[ULC_MAX_ENGINES];    /* per engine; path rows: RMS deviation / L (ref: 0) */
  double abs_diff[ULC_MAX_ENGINES]; /* value - value_ref (path: RMS deviation, m;
                                       phase: wrapped lag difference, rad); ref: 0 */
  double rel_diff[ULC_MAX_ENGINES]; /* see the header comment; ref: 0; inf if the reference
                                       is 0 and the engine is not */
  ulcTolSource tol_source;
  double tol;                       /* relative tolerance, when tol_source != NONE */
  int tol_line;                     /* scene line of the tolerance (0 if not from a file) */
  ulcCheck check[ULC_MAX_ENGINES];  /* per non-reference engine; NONE for the reference */
  int has_expect;                   /* scalar rows: the scene's [expect] value exists */
  double expect;
} ulcRow;

/* One engine's run in a report. */
typedef struct ulcEngineRun {
  char name[ULC_NAME_MAX];
  ulcEngineInfo info;
  ulResult result;
  /* An engine that estimates its own discretisation error (result.error_estimate finite
     and > 0, the Bullet twin): per key metric speed [0], cot [1], power [2] the relative
     discrepancy to the reference on the estimate's scale (near-zero speeds on
     ule_speed_scale) over the estimate, and the verdict: ULC_VERDICT_AGREE below
     ULC_ESTIMATE_AGREE, else ULC_VERDICT_NUMERICAL when within ULC_ESTIMATE_FACTOR times
     the estimate (the engine's own step error explains it), ULC_VERDICT_MODEL beyond; -1
     for the reference or an engine without an estimate. */
  double est_ratio[3];
  int est_verdict[3];
} ulcEngineRun;

#define ULC_ESTIMATE_FACTOR 3.0
#define ULC_ESTIMATE_AGREE 1e-4 /* relative: below the Bullet twin's default target (5e-4) */

/* dt study of one fixed-step engine against the reference. Per row: observed order p and
 * the Richardson-extrapolated value from the last three steps, d_inf its relative
 * discrepancy, d_fine and d_prev the discrepancies at the finest and the next step,
 * q = |d_prev| / |d_fine|. AGREE: every |d| < 1e-5. NUMERICAL: 0.3 < p < 8 and
 * |d_inf| <= 0.2 |d_fine|, or q >= 1.5 (still shrinking, no plateau in sight). MODEL:
 * 1/1.15 <= q <= 1.15 (levels off), or the discrepancy grows while the engine's own values
 * stand still. MIXED: 1.15 < q < 1.5 (shrinks slowly towards a remainder). IRREGULAR:
 * anything else. */
typedef enum ulcVerdict {
  ULC_VERDICT_AGREE = 0,  /* every discrepancy below 1e-5 relative: nothing to resolve */
  ULC_VERDICT_NUMERICAL,  /* the discrepancy shrinks with dt towards 0 (time-step error) */
  ULC_VERDICT_MODEL,      /* the discrepancy levels off: a difference between the models */
  ULC_VERDICT_MIXED,      /* shrinks, but extrapolates to a non-zero remainder */
  ULC_VERDICT_IRREGULAR,  /* not in the asymptotic range (non-monotone differences) */
  ULC_VERDICT_COUNT
} ulcVerdict;

typedef struct ulcDtRow {
  char name[ULS_NAME_MAX];   /* scalar metric or amplitude_J */
  double value[ULC_MAX_DT];  /* the engine's value at each dt */
  double rel_diff[ULC_MAX_DT]; /* (value - ref) / |ref|, signed */
  double order;              /* observed order p from the last three levels (NaN if none) */
  double extrapolated;       /* Richardson: v_last + (v_last - v_prev) / (2^p - 1) (NaN if none) */
  double rel_extrapolated;   /* (extrapolated - ref) / |ref| */
  ulcVerdict verdict;
} ulcDtRow;

typedef struct ulcDtStudy {
  int engine;                /* index into ulcReport.engine */
  int levels;
  double dt[ULC_MAX_DT];     /* s, dt, dt/2, ... */
  long steps[ULC_MAX_DT];
  int n_rows;
  ulcDtRow rows[ULC_MAX_ROWS];
} ulcDtStudy;

typedef struct ulcReport {
  int native_law_changed;    /* 1: the reference ran with another friction law than the
                                scene's (scene.params holds the law it ran with) */
  ulsScene scene;            /* the scene as run (sample_dt fixed) */
  int n_engines;
  int reference;
  ulcEngineRun engine[ULC_MAX_ENGINES];
  double window[2];          /* s, window of the path and joint comparison */
  int n_rows;
  ulcRow rows[ULC_MAX_ROWS];
  int n_passed, n_failed;    /* checks (row x non-reference engine) with a tolerance */
  int n_dt;                  /* dt studies held (one per fixed-step non-reference engine) */
  ulcDtStudy dt[ULC_MAX_ENGINES];
} ulcReport;

/* Runs engines[0..n-1] on sc (a finished scene; copied) and fills a new report.
 * Returns NULL on failure with *status and a message naming the engine: UL_ERR_ARG /
 * UL_ERR_RANGE for bad options, the engine's status when a run fails, UL_ERR_NOMEM.
 * Free with ulc_report_free. Nullable: opt (defaults), status, err. */
ulcReport* ulc_compare(const ulsScene* sc, const ulcEngine* const* engines, int n,
                       const ulcOptions* opt, ulStatus* status, char* err, size_t err_sz);
void ulc_report_free(ulcReport* r); /* NULL is a no-op */

/* Row by name; NULL if absent. */
const ulcRow* ulc_report_row(const ulcReport* r, const char* name);

/* Names for reports: "agree", "numerical", "model", "mixed", "irregular". */
const char* ulc_verdict_name(ulcVerdict v);

/* ---- pure helpers (exposed for tests) --------------------------------------------------- */

/* Least-squares fit of y(t) ~ c + A sin(omega t - lag) to n >= 3 samples: amplitude A >= 0
 * and lag in (-pi, pi]. UL_ERR_RANGE if the system is singular (fewer than 3 distinct
 * phases). */
ulStatus ulc_fit_harmonic(const double* t, const double* y, size_t n, double omega, double* amp,
                          double* lag);

/* Richardson analysis of values v[0..2] at steps h, h/2, h/4: observed order
 * p = log2((v0 - v1) / (v1 - v2)) and extrapolated v2 + (v2 - v1) / (2^p - 1). Returns 0
 * (outputs NaN) if the differences are zero or change sign, else 1. */
int ulc_richardson(const double v[3], double* order, double* extrapolated);

/* ---- writers ---------------------------------------------------------------------------- */

typedef enum ulcFormat {
  ULC_FORMAT_TABLE = 0, /* aligned text with units */
  ULC_FORMAT_MARKDOWN,  /* for a PR comment or README */
  ULC_FORMAT_CSV,       /* one row per metric x engine */
  ULC_FORMAT_JSON,      /* everything, including the scene as run and versions */
  ULC_FORMAT_COUNT
} ulcFormat;

/* "table" / "markdown" / "csv" / "json" -> format; UL_ERR_RANGE if unknown. */
ulStatus ulc_format_parse(const char* name, ulcFormat* out);

/* Writers for several reports in one document (one per scene). begin/end frame the
 * document (CSV header, JSON array, markdown title); report writes one scene. The
 * summary "N passed, N failed" is not written here (the program prints it last).
 * UL_ERR_IO if a write fails. */
/* Writes s as a JSON string literal (quotes and escapes; NULL as ""). Shared with the
 * CLI's JSON output so there is one escaper. */
void ulc_json_string(FILE* f, const char* s);

ulStatus ulc_write_begin(FILE* f, ulcFormat fmt);
/* ulc_write_begin with the provenance header naming the command that made the report
 * (table: "undulab compare: undulab VERSION, revision REV" and "command: ..." lines;
 * markdown: a "Made by" line; csv: the same as "# " comment lines before the header
 * row; json: "undulab" and "revision" keys, not the command). ulc_write_begin writes
 * the same without the command. Nullable: command. */
ulStatus ulc_write_begin_command(FILE* f, ulcFormat fmt, const char* command);
ulStatus ulc_write_report(FILE* f, ulcFormat fmt, const ulcReport* r, int index);
ulStatus ulc_write_end(FILE* f, ulcFormat fmt, int n_passed, int n_failed);

/* ---- one run's outputs (run_output.c) ------------------------------------------------
 * The run JSON of `undulab run --json` and the trajectory table of `undulab run
 * --trajectory`: one writer for the program, the Python module and other programs, so
 * that the same run gives the same bytes everywhere. */

/* One JSON object (with a trailing newline) describing a run of engine e on scene sc:
 * the keys of the metrics table in its order (ulc_run_json_help), then e's extra keys
 * from info. Numbers are printed with %.17g (non-finite as null), so that reading them
 * back gives the same doubles; nothing depends on the wall clock, so the same run gives
 * the same bytes. Nullable: info (no extra keys). */
void ulc_run_json(FILE* f, const uleEngine* e, const ulsScene* sc, const ulResult* r,
                  const uleInfo* info);

/* The keys of ulc_run_json with their SI units, one per line, for help texts: every key
 * of the metrics table, then every engine's extra keys. */
void ulc_run_json_help(FILE* f);

/* The trajectory table of a run of p: ulc_trajectory_ncols(p, stick_slip) columns named
 * (column c) t, u1, u2, com_x, com_y, theta_1..theta_N, x0, y0 .. xN, yN (joint points
 * P_0..P_N), work, diss_friction, diss_damping, energy (SI units; the ledger columns are
 * totals since t = 0, not the window metrics of the same names), then, with stick_slip set
 * (an engine whose samples carry the exact Coulomb law's stick flags: uleEngine.stick_slip)
 * on dry or hybrid ground, stick_t_1, stick_n_1 .. stick_t_N, stick_n_N (1 while link i's
 * tangential / normal velocity component sticks, else 0). ulc_trajectory_column: UL_OK,
 * UL_ERR_ARG for c out of range, UL_ERR_RANGE if the name does not fit. */
#define ULC_TRAJECTORY_MAX_COLS (5 + UL_MAX_LINKS + 2 * (UL_MAX_LINKS + 1) + 4 + 2 * UL_MAX_LINKS)
int ulc_trajectory_ncols(const ulParams* p, int stick_slip);
ulStatus ulc_trajectory_column(const ulParams* p, int stick_slip, int c, char* out, size_t out_sz);

/* The row of sample s: ulc_trajectory_ncols(p, stick_slip) doubles into row. */
void ulc_trajectory_row(const ulParams* p, int stick_slip, const ulSample* s, double* row);

/* The table as CSV: a header line, then one row per sample (%.17g; the stick flags print as
 * 0 and 1). UL_ERR_IO if a write fails (the stream is flushed, not closed). Nullable: err. */
ulStatus ulc_trajectory_csv(FILE* f, const ulParams* p, const ulTrajectory* tr, int stick_slip,
                            char* err, size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_COMPARE_H */
