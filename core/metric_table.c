/* The metrics table (ul/metrics.h): one row per reported quantity, in the order of
 * `undulab run --json`. The positions in the sweep CSV and among the comparison rows,
 * and the listing order of [expect] / [tolerance], are columns of the same rows.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ul/metrics.h"

static const char* env_text(const ulParams* p, const ulResult* r) {
  (void)r;
  return ul_env_name(p->env);
}
static const char* protocol_text(const ulParams* p, const ulResult* r) {
  (void)r;
  return ul_protocol_name(p->protocol);
}
static const char* integrator_text(const ulParams* p, const ulResult* r) {
  (void)r;
  return ul_integrator_name(p->integrator);
}
static const char* law_text(const ulParams* p, const ulResult* r) {
  (void)r;
  return ul_friction_law_name(p->friction_law);
}
static const char* mode_text(const ulParams* p, const ulResult* r) {
  (void)p;
  return ul_mode_name(r->metrics.mode);
}

#define RES(f) 0, offsetof(ulResult, f)
#define PAR(f) 1, offsetof(ulParams, f)
#define CTX 0, 0
#define RUN UL_METRIC_RUN
#define EXP (UL_METRIC_EXPECT | UL_METRIC_TOLERANCE)
#define MEAS UL_METRIC_MEASURED
#define TAB UL_METRIC_TABLE

/*  name, unit, doc, type, where, text, flags, scene, sweep, compare */
static const ulMetricDef kMetrics[] = {
    {"engine", "", "engine that ran (--engine)", UL_METRIC_CONTEXT, CTX, NULL, RUN, 0, 0, 0},
    {"scene", "", "scene file, null for the built-in default", UL_METRIC_CONTEXT, CTX, NULL, RUN, 0,
     0, 0},
    {"title", "", "[scene] title", UL_METRIC_CONTEXT, CTX, NULL, RUN, 0, 0, 0},
    {"env", "", "environment: dry, viscous or hybrid", UL_METRIC_NAME, CTX, env_text, RUN, 0, 0, 0},
    {"links", "", "number of links N", UL_METRIC_INT, PAR(nlink), NULL, RUN, 0, 0, 0},
    {"protocol", "", "measuring protocol: window or periodic", UL_METRIC_NAME, CTX, protocol_text,
     RUN, 0, 0, 0},
    {"integrator", "", "run.integrator: auto, dopri5, dop853, rodas4 or ros34pw2", UL_METRIC_NAME, CTX, integrator_text, RUN, 0, 0, 0},
    {"rtol", "1", "relative tolerance of the integrator", UL_METRIC_REAL, PAR(rtol), NULL, RUN, 0, 0,
     0},
    {"atol", "1", "absolute tolerance (scaled units)", UL_METRIC_REAL, PAR(atol), NULL, RUN, 0, 0, 0},
    {"t_start", "s", "start of the measuring window", UL_METRIC_REAL, RES(metrics.t0), NULL,
     RUN | MEAS, 0, 0, 0},
    {"t_end", "s", "end of the measuring window", UL_METRIC_REAL, RES(metrics.t1), NULL, RUN | MEAS,
     0, 0, 0},
    {"duration", "s", "t_end - t_start", UL_METRIC_REAL, RES(metrics.duration), NULL,
     RUN | MEAS | EXP, 3, 4, 0},
    {"cycles", "1", "gait cycles in the window", UL_METRIC_REAL, RES(metrics.cycles), NULL,
     RUN | MEAS, 0, 5, 0},
    {"distance", "m", "centre-of-mass displacement D along the heading (signed)", UL_METRIC_REAL,
     RES(metrics.distance), NULL, RUN | MEAS | EXP | TAB, 2, 2, 2},
    {"lateral", "m", "centre-of-mass displacement across the heading", UL_METRIC_REAL,
     RES(metrics.lateral), NULL, RUN | MEAS | TAB, 0, 3, 0},
    {"speed", "m/s", "D / duration (signed)", UL_METRIC_REAL, RES(metrics.speed), NULL,
     RUN | MEAS | EXP | TAB, 1, 1, 1},
    {"work", "J", "actuator work W over the window (eq 2.12)", UL_METRIC_REAL, RES(metrics.work),
     NULL, RUN | MEAS | EXP | TAB, 10, 11, 7},
    {"dissipated", "J", "Ed = diss_friction + diss_damping (eq 2.11)", UL_METRIC_REAL,
     RES(metrics.dissipated), NULL, RUN | MEAS | EXP | TAB, 9, 12, 8},
    {"diss_friction", "J", "dissipated by the environment", UL_METRIC_REAL,
     RES(metrics.diss_friction), NULL, RUN | MEAS, 0, 13, 0},
    {"diss_damping", "J", "dissipated by joint damping", UL_METRIC_REAL, RES(metrics.diss_damping),
     NULL, RUN | MEAS, 0, 14, 0},
    {"delta_u", "J", "change of kinetic + elastic energy (eq 2.15)", UL_METRIC_REAL,
     RES(metrics.delta_u), NULL, RUN | MEAS | EXP | TAB, 11, 15, 0},
    {"residual", "1", "|W - Ed - delta_u| / |W| (eq 2.14)", UL_METRIC_REAL, RES(metrics.residual),
     NULL, RUN | MEAS | EXP | TAB, 12, 16, 0},
    {"cot", "J/(kg m)", "cost of transport Ed / (M D), signed like D", UL_METRIC_REAL,
     RES(metrics.cot), NULL, RUN | MEAS | EXP | TAB, 4, 6, 3},
    {"cot_min", "J/(kg m)", "COT of the straight body towed at the same speed (eqs 2.19-2.20)",
     UL_METRIC_REAL, RES(metrics.cot_min), NULL, RUN | MEAS | EXP | TAB, 5, 7, 0},
    {"efficiency", "1", "cot_min / cot (eq 2.16)", UL_METRIC_REAL, RES(metrics.efficiency), NULL,
     RUN | MEAS | EXP | TAB, 8, 8, 6},
    {"power", "W", "Ed / duration (mean dissipated power)", UL_METRIC_REAL, RES(metrics.power), NULL,
     RUN | MEAS | EXP | TAB, 6, 9, 4},
    {"energy_per_cycle", "J", "Ed / cycles", UL_METRIC_REAL, RES(metrics.energy_per_cycle), NULL,
     RUN | MEAS | EXP | TAB, 7, 10, 5},
    {"mode", "", "undulation (D > 0) or reversed (D < 0, polychaete-like)", UL_METRIC_NAME, CTX,
     mode_text, RUN | MEAS, 0, 17, 0},
    {"steps", "", "accepted integrator steps", UL_METRIC_LONG, RES(stats.steps), NULL, RUN | TAB, 0,
     18, 0},
    {"rejected", "", "rejected integrator steps", UL_METRIC_LONG, RES(stats.rejected), NULL, RUN, 0,
     0, 0},
    {"fevals", "", "right-hand-side evaluations", UL_METRIC_LONG, RES(stats.fevals), NULL, RUN, 0, 0,
     0},
    {"jacobians", "", "Jacobian (W) evaluations (rodas4, ros34pw2)", UL_METRIC_LONG,
     RES(stats.jacobians), NULL, RUN, 0, 0, 0},
    {"h_min", "s", "smallest accepted step", UL_METRIC_REAL, RES(stats.h_min), NULL, RUN, 0, 0, 0},
    {"h_max", "s", "largest accepted step", UL_METRIC_REAL, RES(stats.h_max), NULL, RUN, 0, 0, 0},
    {"cycles_run", "", "periodic protocol: cycles integrated (window: 0)", UL_METRIC_INT,
     RES(cycles_run), NULL, RUN, 0, 0, 0},
    {"settled", "", "periodic protocol: true if the criterion was met (window: null)",
     UL_METRIC_FLAG, RES(settled), NULL, RUN, 0, 0, 0},
    {"expect", "SI", "object: the scene's [expect] values, metric -> value", UL_METRIC_CONTEXT, CTX,
     NULL, RUN, 0, 0, 0},
    {"friction_law", "", "dry friction law: coulomb or tanh (environment.friction_law)",
     UL_METRIC_NAME, CTX, law_text, RUN | UL_METRIC_STICK_SLIP, 0, 0, 0},
    {"events", "", "stick/slip events in the window (coulomb law; tanh: 0)", UL_METRIC_LONG,
     RES(events), NULL, RUN | UL_METRIC_STICK_SLIP, 0, 0, 0},
    {"stick_fraction", "1",
     "array of N [tangential, normal] pairs: fraction of the window link i stuck",
     UL_METRIC_PAIRS, RES(stick_fraction), NULL, RUN | UL_METRIC_STICK_SLIP, 0, 0, 0},
    {"error_estimate", "1",
     "object: the engine's estimate of the relative error of its speed, cot, power",
     UL_METRIC_ESTIMATE, RES(error_estimate), NULL, RUN | UL_METRIC_ESTIMATED, 0, 0, 0},
    /* discrepancies between two runs (compare/): [tolerance] only */
    {"path_rms", "1", "RMS distance of the centres of mass over the window / L", UL_METRIC_CONTEXT,
     CTX, NULL, UL_METRIC_TOLERANCE, 13, 0, 0},
    {"head_rms", "1", "RMS distance of the head points P_N over the window / L", UL_METRIC_CONTEXT,
     CTX, NULL, UL_METRIC_TOLERANCE, 14, 0, 0},
    {"amplitude", "rad", "first-harmonic amplitude of every joint angle", UL_METRIC_CONTEXT, CTX,
     NULL, UL_METRIC_TOLERANCE, 15, 0, 0},
    {"phase_lag", "rad", "first-harmonic lag of every joint angle behind the drive",
     UL_METRIC_CONTEXT, CTX, NULL, UL_METRIC_TOLERANCE, 16, 0, 0},
};

#define N_METRICS ((int)(sizeof kMetrics / sizeof kMetrics[0]))

int ul_metric_count(void) { return N_METRICS; }

const ulMetricDef* ul_metric_at(int i) { return (i >= 0 && i < N_METRICS) ? &kMetrics[i] : NULL; }

const ulMetricDef* ul_metric_find(const char* name) {
  if (!name) return NULL;
  for (int i = 0; i < N_METRICS; ++i) {
    if (strcmp(kMetrics[i].name, name) == 0) return &kMetrics[i];
  }
  return NULL;
}

static int position(const ulMetricDef* m, ulMetricOrder o) {
  switch (o) {
    case UL_ORDER_SCENE: return m->scene;
    case UL_ORDER_SWEEP: return m->sweep;
    case UL_ORDER_COMPARE: return m->compare;
    default: return 0;
  }
}

const ulMetricDef* ul_metric_nth(ulMetricOrder o, int k) {
  if (k < 1) return NULL;
  for (int i = 0; i < N_METRICS; ++i) {
    if (position(&kMetrics[i], o) == k) return &kMetrics[i];
  }
  return NULL;
}

static const void* field(const ulMetricDef* m, const ulParams* p, const ulResult* r) {
  return m->in_params ? (const void*)((const char*)p + m->offset)
                      : (const void*)((const char*)r + m->offset);
}

double ul_metric_real(const ulMetricDef* m, const ulParams* p, const ulResult* r) {
  double v = NAN;
  int i = 0;
  long l = 0;
  switch (m->type) {
    case UL_METRIC_REAL: memcpy(&v, field(m, p, r), sizeof v); return v;
    case UL_METRIC_INT: memcpy(&i, field(m, p, r), sizeof i); return (double)i;
    case UL_METRIC_LONG: memcpy(&l, field(m, p, r), sizeof l); return (double)l;
    default: return NAN;
  }
}

long ul_metric_long(const ulMetricDef* m, const ulParams* p, const ulResult* r) {
  int i = 0;
  long l = 0;
  switch (m->type) {
    case UL_METRIC_INT: memcpy(&i, field(m, p, r), sizeof i); return i;
    case UL_METRIC_LONG: memcpy(&l, field(m, p, r), sizeof l); return l;
    default: return 0;
  }
}

const char* ul_metric_text(const ulMetricDef* m, const ulParams* p, const ulResult* r) {
  return (m->type == UL_METRIC_NAME && m->text) ? m->text(p, r) : "";
}

int ul_metric_flag(const ulMetricDef* m, const ulParams* p, const ulResult* r) {
  if (m->type != UL_METRIC_FLAG) return -1;
  if (p->protocol != UL_PROTOCOL_PERIODIC) return -1; /* settled: the periodic protocol only */
  int v = 0;
  memcpy(&v, field(m, p, r), sizeof v);
  return v != 0;
}

static const char* const kEstimateNames[] = {"speed", "cot", "power", NULL};

const char* ul_metric_estimate_name(int k) { return (k >= 0 && k < 3) ? kEstimateNames[k] : NULL; }

double ul_metric_estimate(const ulMetricDef* m, const ulResult* r, int k) {
  if (m->type != UL_METRIC_ESTIMATE || m->in_params || k < 0 || k > 2) return NAN;
  const double* v = (const double*)((const char*)r + m->offset);
  return v[k];
}

double ul_metric_pair(const ulMetricDef* m, const ulResult* r, int i, int c) {
  if (m->type != UL_METRIC_PAIRS || m->in_params || i < 0 || i >= UL_MAX_LINKS || c < 0 || c > 1) {
    return NAN;
  }
  double v = NAN;
  memcpy(&v, (const char*)r + m->offset + ((size_t)i * 2 + (size_t)c) * sizeof(double), sizeof v);
  return v;
}

int ul_metric_accepted(const ulMetricDef* m, int for_tolerance) {
  if (!m) return 0;
  return for_tolerance ? (m->flags & UL_METRIC_TOLERANCE) != 0 : (m->flags & UL_METRIC_EXPECT) != 0;
}

void ul_metric_list(int for_tolerance, char* out, size_t out_sz) {
  size_t n = 0;
  if (out_sz == 0) return;
  out[0] = '\0';
  for (int k = 1;; ++k) {
    const ulMetricDef* m = ul_metric_nth(UL_ORDER_SCENE, k);
    if (!m) break;
    if (!ul_metric_accepted(m, for_tolerance)) continue;
    int w = snprintf(out + n, out_sz - n, "%s%s", n ? ", " : "", m->name);
    if (w < 0 || (size_t)w >= out_sz - n) break;
    n += (size_t)w;
  }
}
