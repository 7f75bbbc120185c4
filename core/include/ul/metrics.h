/* undulab metrics table: every quantity a run reports, defined once.
 *
 * One row per key of `undulab run --json`, in that order (the run JSON is the master
 * list), plus the trajectory discrepancies that only a comparison of two runs has
 * (head_rms, path_rms, amplitude, phase_lag). A row says what the key is (name, SI
 * unit, one line of documentation), where its value lives (a field of ulResult or of
 * ulParams, or the writer's context: engine name, scene path, title, [expect]), and
 * which readers and writers take it: [expect] and [tolerance] of a scene, the lines
 * of `undulab run`'s table, the "metrics" object of a comparison report, the columns
 * of a sweep CSV and the scalar rows of a comparison, the last two by position (their
 * column order is part of their file format). Every writer and reader iterates this
 * table; adding a metric is one row (core/metric_table.c).
 *
 * No allocation, no globals beyond the constant table; the getters never fail.
 */
#ifndef UL_METRICS_H
#define UL_METRICS_H

#include <stddef.h>

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ulMetricType {
  UL_METRIC_REAL = 0, /* a double */
  UL_METRIC_INT,      /* an int */
  UL_METRIC_LONG,     /* a long */
  UL_METRIC_NAME,     /* a text (the name of an enum value): ul_metric_text */
  UL_METRIC_FLAG,     /* true/false, or null where it does not apply: ul_metric_flag */
  UL_METRIC_PAIRS,    /* nlink [tangential, normal] pairs of doubles (ulResult.stick_fraction) */
  UL_METRIC_CONTEXT,  /* not in ulResult or ulParams: the writer supplies it (engine, scene, ...) */
  UL_METRIC_ESTIMATE, /* an object {"speed", "cot", "power"} of doubles (ulResult.error_estimate):
                         ul_metric_estimate, ul_metric_estimate_name */
  UL_METRIC_TYPE_COUNT
} ulMetricType;

/* ulMetricDef.flags */
enum {
  UL_METRIC_RUN = 1u << 0,        /* a key of `undulab run --json` */
  UL_METRIC_EXPECT = 1u << 1,     /* a source may state it: [expect] (and [tolerance]) accept it */
  UL_METRIC_TOLERANCE = 1u << 2,  /* [tolerance] accepts it */
  UL_METRIC_MEASURED = 1u << 3,   /* a field of ulMetrics: the "metrics" object of compare's JSON */
  UL_METRIC_TABLE = 1u << 4,      /* a line of `undulab run`'s table */
  UL_METRIC_ESTIMATED = 1u << 6,  /* written only for an engine that estimates its own error
                                     (uleEngine.error_estimate) */
  UL_METRIC_STICK_SLIP = 1u << 5  /* written only for dry and hybrid runs of an engine that keeps
                                     the stick/slip ledger (uleEngine.stick_slip) */
};

typedef struct ulMetricDef {
  const char* name;   /* JSON key, CSV column, [expect] / [tolerance] key */
  const char* unit;   /* SI unit ("m/s", "J/(kg m)"); "1" dimensionless; "" none (text, counts) */
  const char* doc;    /* one line for --help texts */
  ulMetricType type;
  int in_params;      /* 1: the value is a field of ulParams; 0: of ulResult */
  size_t offset;      /* offsetof the field in ulResult or ulParams (REAL, INT, LONG, FLAG, PAIRS) */
  const char* (*text)(const ulParams* p, const ulResult* r); /* UL_METRIC_NAME */
  unsigned flags;     /* UL_METRIC_* */
  int scene;          /* position in the [expect] / [tolerance] key lists, 1-based (0: neither) */
  int sweep;          /* position among the per-engine columns of a sweep CSV, 1-based (0: none) */
  int compare;        /* position among a comparison's scalar rows, 1-based (0: none) */
} ulMetricDef;

/* The orders of ulMetricDef.scene, .sweep, .compare. */
typedef enum ulMetricOrder {
  UL_ORDER_SCENE = 0,
  UL_ORDER_SWEEP,
  UL_ORDER_COMPARE,
  UL_ORDER_COUNT
} ulMetricOrder;

/* Rows in table order (the order of `undulab run --json`): i = 0 .. ul_metric_count() - 1.
 * ul_metric_at returns NULL out of range. */
int ul_metric_count(void);
const ulMetricDef* ul_metric_at(int i);

/* The row named name; NULL if there is none. Nullable: name. */
const ulMetricDef* ul_metric_find(const char* name);

/* The k-th row (k = 1, 2, ...) in the order o; NULL past the last. */
const ulMetricDef* ul_metric_nth(ulMetricOrder o, int k);

/* Values. ul_metric_real: REAL, INT and LONG rows as a double (NAN for other types);
 * ul_metric_long: INT and LONG rows (0 otherwise); ul_metric_text: NAME rows ("" otherwise);
 * ul_metric_flag: FLAG rows: 1 true, 0 false, -1 null (the periodic protocol's settled
 * under the window protocol); ul_metric_pair: PAIRS rows, link i (0-based), component c
 * (0 tangential, 1 normal). p and r must be the run's params and result. */
double ul_metric_real(const ulMetricDef* m, const ulParams* p, const ulResult* r);
long ul_metric_long(const ulMetricDef* m, const ulParams* p, const ulResult* r);
const char* ul_metric_text(const ulMetricDef* m, const ulParams* p, const ulResult* r);
int ul_metric_flag(const ulMetricDef* m, const ulParams* p, const ulResult* r);
double ul_metric_pair(const ulMetricDef* m, const ulResult* r, int i, int c);
/* ESTIMATE rows: member k = 0 .. 2 (NAN otherwise) and its name ("speed", "cot", "power";
   NULL past the last). */
double ul_metric_estimate(const ulMetricDef* m, const ulResult* r, int k);
const char* ul_metric_estimate_name(int k);

/* 1 if a [expect] (for_tolerance = 0) or [tolerance] (for_tolerance = 1) key may name m. */
int ul_metric_accepted(const ulMetricDef* m, int for_tolerance);

/* Writes the names a [expect] (for_tolerance = 0) or [tolerance] (1) section accepts,
 * comma-separated in their listing order, into out (truncated to out_sz). */
void ul_metric_list(int for_tolerance, char* out, size_t out_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_METRICS_H */
