/* undulab compare: runs the engines on one scene and computes the discrepancies
 * (see ul/compare.h for the definitions of every row). The report writers are in
 * report.c. No printing, no exit, no mutable globals.
 */
#include "ul/compare.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/metrics.h"

/* ---- engines of the registry ------------------------------------------------------------------ */

/* Runs the slot's engine on the scene through the one scene -> engine path
 * (uls_scene_run); user NULL is the registry's reference engine. */
static ulStatus registry_run(const ulcEngine* ce, const ulsScene* sc, ulTrajectory* traj,
                             ulResult* out, ulcEngineInfo* info, char* err, size_t err_sz) {
  const ulcEngineSlot* slot = (const ulcEngineSlot*)ce->user;
  const uleEngine* e = slot ? slot->e : ule_engine_at(0);
  ulParams p = sc->params;
  const double scale = slot ? slot->test_scale_mu_n : 1.0;
  if (scale != 1.0) p.mu_n *= scale;
  uleInfo ui;
  memset(&ui, 0, sizeof ui);
  ulStatus st = uls_scene_run(sc, e, slot ? slot->variant : NULL, &p, traj, NULL, NULL, out, &ui,
                              err, err_sz);
  memset(info, 0, sizeof *info);
  snprintf(info->version, sizeof info->version, "%s", ui.version);
  snprintf(info->precision, sizeof info->precision, "%s", ui.precision);
  if (scale != 1.0) {
    snprintf(info->settings, sizeof info->settings, "%.80s, TEST PERTURBATION mu_n x %g",
             ui.settings, scale);
  } else {
    snprintf(info->settings, sizeof info->settings, "%s", ui.settings);
  }
  info->dt = ui.dt;
  info->tracking_error = ui.tracking_error;
  info->steps = ui.steps;
  info->wall_time = ui.wall_time;
  return st;
}

static ulStatus registry_native_law(const ulcEngine* ce, const ulsScene* sc, ulFrictionLaw* law,
                                    char* err, size_t err_sz) {
  const ulcEngineSlot* slot = (const ulcEngineSlot*)ce->user;
  *law = UL_FRICTION_LAW_COUNT;
  if (!slot || !slot->e->native_law) return UL_OK;
  uleOptionsBlock opts;
  ulStatus st = uls_scene_engine_options(sc, slot->e, slot->variant, &opts, err, err_sz);
  if (st != UL_OK) return st;
  *law = slot->e->native_law(&opts);
  return UL_OK;
}

static const ulcEngine kNative = {ule_reference_name, registry_run, NULL, 0, NULL, NULL};

const ulcEngine* ulc_engine_native(void) { return &kNative; }

ulStatus ulc_engine_make(const char* spec, double test_scale_mu_n, ulcEngineSlot* slot, char* err,
                         size_t err_sz) {
  if (!slot) return ul_fail(UL_ERR_ARG, err, err_sz, "ulc_engine_make: slot is NULL");
  memset(slot, 0, sizeof *slot);
  const uleEngine* e = NULL;
  ulStatus st = ule_spec_parse(spec, &e, slot->variant, sizeof slot->variant, err, err_sz);
  if (st != UL_OK) return st;
  if (strlen(spec) >= sizeof slot->name) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "engine '%s': name too long", spec);
  }
  snprintf(slot->name, sizeof slot->name, "%s", spec);
  slot->e = e;
  slot->test_scale_mu_n = ule_engine_index(e) == 0 ? 1.0 : test_scale_mu_n;
  slot->engine.name = slot->name;
  slot->engine.run = registry_run;
  slot->engine.user = slot;
  slot->engine.native_law = registry_native_law;
  if (e->step_key) {
    snprintf(slot->step_key, sizeof slot->step_key, "%s.%s", e->name, e->step_key);
    slot->engine.fixed_step = 1;
    slot->engine.step_key = slot->step_key;
  }
  return UL_OK;
}

/* ---- options ------------------------------------------------------------------------------- */

ulcOptions ulc_options_default(void) {
  ulcOptions o;
  memset(&o, 0, sizeof o);
  return o;
}

ulStatus ulc_tolerance_parse(const char* text, ulcTolerance* out, char* err, size_t err_sz) {
  if (!text || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "NULL argument");
  const char* eq = strchr(text, '=');
  if (!eq || eq == text) {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "'%s': expected metric=relative_tolerance", text);
  }
  size_t n = (size_t)(eq - text);
  if (n >= sizeof out->metric) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "'%s': metric name too long", text);
  }
  memcpy(out->metric, text, n);
  out->metric[n] = '\0';
  if (!uls_metric_known(out->metric, 1)) {
    char list[512];
    ul_metric_list(1, list, sizeof list);
    return ul_fail(UL_ERR_RANGE, err, err_sz, "'%s': unknown metric '%s' (%s)", text, out->metric,
                   list);
  }
  const char* v = eq + 1;
  char* end = NULL;
  double x = strtod(v, &end);
  if (*v == '\0' || !end || *end != '\0') {
    return ul_fail(UL_ERR_PARSE, err, err_sz, "'%s': '%s' is not a number", text, v);
  }
  if (!isfinite(x) || !(x > 0.0)) {
    return ul_fail(UL_ERR_RANGE, err, err_sz, "'%s': the tolerance must be a finite number > 0",
                text);
  }
  out->rel = x;
  return UL_OK;
}

ulStatus ulc_native_law_parse(const char* name, ulcNativeLaw* out) {
  static const char* const kNames[ULC_NATIVE_COUNT] = {"paired", "scene", "coulomb", "tanh"};
  for (int i = 0; name && i < ULC_NATIVE_COUNT; ++i) {
    if (strcmp(name, kNames[i]) == 0) {
      *out = (ulcNativeLaw)i;
      return UL_OK;
    }
  }
  return UL_ERR_RANGE;
}

int ulc_pair_groups(const ulsScene* sc, ulcNativeLaw c, const ulcEngine* const* engines, int n,
                    int* group) {
  for (int i = 0; i < n; ++i) group[i] = 0;
  ulFrictionLaw whole;
  if (c != ULC_NATIVE_PAIRED ||
      ulc_native_law_for(sc, c, engines + 1, n - 1, &whole, NULL, 0) == UL_OK) {
    return 1;
  }
  ulFrictionLaw first = UL_FRICTION_LAW_COUNT;
  for (int i = 1; i < n; ++i) {
    ulFrictionLaw l = UL_FRICTION_LAW_COUNT;
    if (engines[i]->native_law) engines[i]->native_law(engines[i], sc, &l, NULL, 0);
    if (l == UL_FRICTION_LAW_COUNT) continue;
    if (first == UL_FRICTION_LAW_COUNT) first = l;
    group[i] = (l == first) ? 0 : 1;
  }
  return 2;
}

ulStatus ulc_native_law_for(const ulsScene* sc, ulcNativeLaw c, const ulcEngine* const* engines,
                            int n, ulFrictionLaw* law, char* err, size_t err_sz) {
  *law = sc->params.friction_law;
  if (sc->params.env == UL_ENV_VISCOUS || c == ULC_NATIVE_SCENE) return UL_OK;
  if (c == ULC_NATIVE_COULOMB || c == ULC_NATIVE_TANH) {
    *law = (c == ULC_NATIVE_COULOMB) ? UL_FRICTION_COULOMB : UL_FRICTION_TANH;
    return UL_OK;
  }
  /* paired, unless the scene file chose its law */
  if (uls_scene_key_line(sc, "environment.friction_law") != 0) return UL_OK;
  const char* first = NULL;
  ulFrictionLaw want = UL_FRICTION_LAW_COUNT;
  for (int i = 0; i < n; ++i) {
    if (!engines[i] || !engines[i]->native_law) continue;
    ulFrictionLaw l = UL_FRICTION_LAW_COUNT;
    ulStatus st = engines[i]->native_law(engines[i], sc, &l, err, err_sz);
    if (st != UL_OK) return st;
    if (l == UL_FRICTION_LAW_COUNT) continue;
    if (want != UL_FRICTION_LAW_COUNT && l != want) {
      return ul_fail(UL_ERR_RANGE, err, err_sz,
                     "engines '%s' and '%s' are compared with different native friction laws "
                     "(%s, %s): compare them separately, or give the law (--native-law)",
                     first, engines[i]->name, ul_friction_law_name(want), ul_friction_law_name(l));
    }
    want = l;
    first = engines[i]->name;
  }
  if (want != UL_FRICTION_LAW_COUNT) *law = want;
  return UL_OK;
}

const char* ulc_verdict_name(ulcVerdict v) {
  static const char* const kNames[ULC_VERDICT_COUNT] = {"agree", "numerical", "model", "mixed",
                                                        "irregular"};
  return (v >= 0 && v < ULC_VERDICT_COUNT) ? kNames[v] : "?";
}

/* ---- pure helpers --------------------------------------------------------------------------- */

/* Solves the 3x3 system a x = b by Gaussian elimination with partial pivoting.
 * Returns 0 if singular. */
static int solve3(double a[3][3], double b[3], double x[3]) {
  for (int c = 0; c < 3; ++c) {
    int piv = c;
    for (int r = c + 1; r < 3; ++r) {
      if (fabs(a[r][c]) > fabs(a[piv][c])) piv = r;
    }
    if (piv != c) {
      for (int k = 0; k < 3; ++k) {
        double t = a[c][k];
        a[c][k] = a[piv][k];
        a[piv][k] = t;
      }
      double t = b[c];
      b[c] = b[piv];
      b[piv] = t;
    }
    if (!(fabs(a[c][c]) > 1e-300)) return 0;
    for (int r = c + 1; r < 3; ++r) {
      double f = a[r][c] / a[c][c];
      for (int k = c; k < 3; ++k) a[r][k] -= f * a[c][k];
      b[r] -= f * b[c];
    }
  }
  for (int r = 2; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < 3; ++k) s -= a[r][k] * x[k];
    x[r] = s / a[r][r];
  }
  return 1;
}

ulStatus ulc_fit_harmonic(const double* t, const double* y, size_t n, double omega, double* amp,
                          double* lag) {
  if (!t || !y || !amp || !lag || n < 3) return UL_ERR_RANGE;
  /* y ~ c + s sin(wt) + k cos(wt) = c + A sin(wt - lag): s = A cos(lag), k = -A sin(lag).
     Normal equations of the least-squares problem; times shifted to the first sample
     (a pure phase shift of the basis, undone below) for conditioning. */
  double a[3][3] = {{0}}, b[3] = {0}, x[3] = {0};
  const double t0 = t[0];
  for (size_t i = 0; i < n; ++i) {
    double ph = omega * (t[i] - t0);
    double f[3] = {1.0, sin(ph), cos(ph)};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) a[r][c] += f[r] * f[c];
      b[r] += f[r] * y[i];
    }
  }
  /* scale check: singular if the basis is degenerate relative to n */
  if (!solve3(a, b, x)) return UL_ERR_RANGE;
  double s = x[1], k = x[2];
  *amp = sqrt(s * s + k * k);
  /* with the shifted origin the fitted phase is lag' = lag - omega t0 */
  double l = atan2(-k, s) + omega * t0;
  l = fmod(l, 2.0 * UL_PI);
  if (l > UL_PI) l -= 2.0 * UL_PI;
  if (l <= -UL_PI) l += 2.0 * UL_PI;
  *lag = l;
  if (!isfinite(*amp) || !isfinite(*lag)) return UL_ERR_RANGE;
  return UL_OK;
}

int ulc_richardson(const double v[3], double* order, double* extrapolated) {
  *order = NAN;
  *extrapolated = NAN;
  double d1 = v[0] - v[1], d2 = v[1] - v[2];
  if (d2 == 0.0 || d1 == 0.0) return 0;
  double r = d1 / d2;
  if (!(r > 0.0) || fabs(r - 1.0) < 1e-12 || !isfinite(r)) return 0;
  *order = log2(r);
  *extrapolated = v[2] - d2 / (r - 1.0);
  return 1;
}

static double wrap_pi(double x) {
  x = fmod(x, 2.0 * UL_PI);
  if (x > UL_PI) x -= 2.0 * UL_PI;
  if (x <= -UL_PI) x += 2.0 * UL_PI;
  return x;
}

/* ---- metrics ---------------------------------------------------------------------------------- */

/* The value of a scalar row (a metric of the table) in a result. */
static double metric_value(const ulParams* p, const ulResult* r, const char* name) {
  const ulMetricDef* m = ul_metric_find(name);
  return m ? ul_metric_real(m, p, r) : NAN;
}

static const char* metric_unit(const char* name) {
  const ulMetricDef* m = ul_metric_find(name);
  return m ? m->unit : "";
}

static double rel_of(double v, double ref) {
  double d = fabs(v - ref);
  if (ref != 0.0) return d / fabs(ref);
  return d == 0.0 ? 0.0 : INFINITY;
}

/* ---- trajectories ------------------------------------------------------------------------------ */

/* Pose of trajectory tr at time t, linear between the bracketing samples (*hint: search
 * start, advanced monotonically). Returns 0 if t is outside the trajectory. */
static int pose_at(const ulTrajectory* tr, double t, size_t* hint, ulSample* out) {
  const double eps = 1e-9 * (1.0 + fabs(t));
  if (tr->count == 0) return 0;
  if (t < tr->samples[0].t - eps || t > tr->samples[tr->count - 1].t + eps) return 0;
  size_t i = *hint;
  if (i >= tr->count) i = 0;
  if (tr->samples[i].t > t + eps) i = 0;
  while (i + 1 < tr->count && tr->samples[i + 1].t <= t + eps) ++i;
  *hint = i;
  const ulSample* a = &tr->samples[i];
  if (fabs(a->t - t) <= eps || i + 1 >= tr->count) {
    *out = *a;
    return 1;
  }
  const ulSample* b = &tr->samples[i + 1];
  double w = (t - a->t) / (b->t - a->t);
  *out = *a;
  out->t = t;
  for (int k = 0; k < 2; ++k) {
    out->u[k] = a->u[k] + w * (b->u[k] - a->u[k]);
    out->com[k] = a->com[k] + w * (b->com[k] - a->com[k]);
  }
  for (int k = 0; k < tr->nlink; ++k) out->theta[k] = a->theta[k] + w * (b->theta[k] - a->theta[k]);
  return 1;
}

static int in_window(double t, const double win[2]) {
  const double eps = 1e-9 * (1.0 + fabs(t));
  return t >= win[0] - eps && t <= win[1] + eps;
}

/* RMS distances (m) between the head points P_N and between the centres of mass of two
 * trajectories over the window, at the reference's sample times. */
static ulStatus path_rms(const ulParams* p, const ulTrajectory* ref, const ulTrajectory* tr,
                         const double win[2], double* head, double* com, char* err,
                         size_t err_sz) {
  double sh = 0.0, sc = 0.0;
  size_t n = 0, hint = 0;
  double pa[UL_MAX_LINKS + 1][2], pb[UL_MAX_LINKS + 1][2];
  for (size_t i = 0; i < ref->count; ++i) {
    const ulSample* a = &ref->samples[i];
    if (!in_window(a->t, win)) continue;
    ulSample b;
    if (!pose_at(tr, a->t, &hint, &b)) {
      return ul_fail(UL_ERR_BACKEND, err, err_sz, "trajectory does not cover t = %.17g s", a->t);
    }
    ul_body_points(p, a->u, a->theta, pa);
    ul_body_points(p, b.u, b.theta, pb);
    const int N = p->nlink;
    double dx = pa[N][0] - pb[N][0], dy = pa[N][1] - pb[N][1];
    sh += dx * dx + dy * dy;
    dx = a->com[0] - b.com[0];
    dy = a->com[1] - b.com[1];
    sc += dx * dx + dy * dy;
    ++n;
  }
  if (n == 0) return ul_fail(UL_ERR_BACKEND, err, err_sz, "no trajectory samples in the window");
  *head = sqrt(sh / (double)n);
  *com = sqrt(sc / (double)n);
  return UL_OK;
}

/* First-harmonic amplitude and lag of every joint angle over the window. */
static ulStatus joint_fits(const ulParams* p, const ulTrajectory* tr, const double win[2],
                           double* amp, double* lag, char* err, size_t err_sz) {
  size_t n = 0;
  for (size_t i = 0; i < tr->count; ++i) n += in_window(tr->samples[i].t, win) ? 1u : 0u;
  if (n < 3) return ul_fail(UL_ERR_BACKEND, err, err_sz, "fewer than 3 trajectory samples in the window");
  double* t = malloc(n * sizeof *t);
  double* y = malloc(n * sizeof *y);
  ulStatus st = UL_OK;
  if (!t || !y) {
    st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
    goto done;
  }
  for (int j = 0; j + 1 < p->nlink; ++j) {
    size_t k = 0;
    for (size_t i = 0; i < tr->count; ++i) {
      const ulSample* s = &tr->samples[i];
      if (!in_window(s->t, win)) continue;
      t[k] = s->t;
      y[k] = s->theta[j] - s->theta[j + 1];
      ++k;
    }
    if (ulc_fit_harmonic(t, y, n, p->omega, &amp[j], &lag[j]) != UL_OK) {
      st = ul_fail(UL_ERR_NUMERIC, err, err_sz, "joint %d: harmonic fit failed", j + 1);
      goto done;
    }
  }
done:
  free(t);
  free(y);
  return st;
}

/* ---- one set of runs ---------------------------------------------------------------------------- */

static ulStatus run_engine(const ulcEngine* e, const ulsScene* sc, ulTrajectory* tr,
                           ulResult* res, ulcEngineInfo* info, char* err, size_t err_sz) {
  char msg[768] = "";
  memset(res, 0, sizeof *res);
  memset(info, 0, sizeof *info);
  ul_trajectory_init(tr, sc->params.nlink);
  ulStatus st = e->run(e, sc, tr, res, info, msg, sizeof msg);
  if (st != UL_OK) {
    return ul_fail(st, err, err_sz, "%s: %s: %s", e->name, ul_status_str(st),
                msg[0] ? msg : "(no message)");
  }
  if (tr->count == 0) return ul_fail(UL_ERR_BACKEND, err, err_sz, "%s: no trajectory samples", e->name);
  return UL_OK;
}

static void set_tolerance(ulcRow* row, const ulsScene* sc, const ulcOptions* o) {
  row->tol_source = ULC_TOL_NONE;
  row->tol = 0.0;
  row->tol_line = 0;
  const ulsEntry* te = uls_scene_tolerance(sc, row->tol_key);
  if (te) {
    row->tol_source = ULC_TOL_SCENE;
    row->tol = te->value;
    row->tol_line = te->line;
  }
  for (int i = 0; i < o->n_tolerances; ++i) {
    if (strcmp(o->tolerances[i].metric, row->tol_key) == 0) {
      row->tol_source = ULC_TOL_OPTION;
      row->tol = o->tolerances[i].rel;
      row->tol_line = 0;
    }
  }
}

static void init_row(ulcRow* row, const char* name, const char* tol_key, const char* unit,
                     ulcRowKind kind) {
  memset(row, 0, sizeof *row);
  snprintf(row->name, sizeof row->name, "%s", name);
  snprintf(row->tol_key, sizeof row->tol_key, "%s", tol_key);
  row->unit = unit;
  row->kind = kind;
  for (int e = 0; e < ULC_MAX_ENGINES; ++e) row->check[e] = ULC_CHECK_NONE;
}

/* ---- dt study ----------------------------------------------------------------------------------- */

static void dt_verdict(ulcDtRow* row, int levels, double ref) {
  double dmax = 0.0;
  for (int k = 0; k < levels; ++k) dmax = fmax(dmax, fabs(row->rel_diff[k]));
  const double dl = fabs(row->rel_diff[levels - 1]), dp = fabs(row->rel_diff[levels - 2]);
  const double scale = ref != 0.0 ? fabs(ref) : 1.0;
  int ok = ulc_richardson(&row->value[levels - 3], &row->order, &row->extrapolated);
  row->rel_extrapolated = ok ? (row->extrapolated - ref) / scale : NAN;
  if (dmax < 1e-5) {
    row->verdict = ULC_VERDICT_AGREE;
    return;
  }
  /* 1. a clean asymptotic sequence that extrapolates to (nearly) no discrepancy */
  if (ok && row->order > 0.3 && row->order < 8.0 && fabs(row->rel_extrapolated) <= 0.2 * dl) {
    row->verdict = ULC_VERDICT_NUMERICAL;
    return;
  }
  /* 2. otherwise judge by the last halving of dt: q = |d(2 dt)| / |d(dt)| */
  const double q = dl > 0.0 ? dp / dl : INFINITY;
  if (q >= 1.5) {
    row->verdict = ULC_VERDICT_NUMERICAL; /* still shrinking at order >= 0.58: no plateau seen */
  } else if (q >= 1.0 / 1.15 && q <= 1.15) {
    row->verdict = ULC_VERDICT_MODEL; /* levels off */
  } else if (q > 1.15) {
    row->verdict = ULC_VERDICT_MIXED; /* shrinks slowly: a step error on top of a remainder */
  } else {
    /* grows as dt shrinks: a model difference only if the engine's own values stand still */
    double spread = 0.0;
    for (int k = 0; k + 1 < levels; ++k) {
      spread = fmax(spread, fabs(row->value[k] - row->value[levels - 1]) / scale);
    }
    row->verdict = spread < 0.1 * dl ? ULC_VERDICT_MODEL : ULC_VERDICT_IRREGULAR;
  }
}

/* ---- the engine's own error estimate ------------------------------------------------------------ */

/* The discrepancy of speed, cot, power on the scale of the estimate (ulResult.error_estimate:
 * speed against max(|v|, ule_speed_scale), COT against |COT| max(1, scale / |v|), power
 * against |P|, all of the reference) over the estimate. */
static void estimate_verdicts(const ulParams* p, const ulResult* ref, ulcEngineRun* e, int is_ref) {
  const double* est = e->result.error_estimate;
  int has = !is_ref;
  for (int k = 0; k < 3; ++k) has = has && isfinite(est[k]) && est[k] > 0.0;
  const double s = ule_speed_scale(p), v = fabs(ref->metrics.speed);
  const double got[3] = {e->result.metrics.speed, e->result.metrics.cot, e->result.metrics.power};
  const double want[3] = {ref->metrics.speed, ref->metrics.cot, ref->metrics.power};
  const double scale[3] = {fmax(v, s), fabs(want[1]) * (v > 0.0 ? fmax(1.0, s / v) : INFINITY), fabs(want[2])};
  for (int k = 0; k < 3; ++k) {
    e->est_ratio[k] = NAN;
    e->est_verdict[k] = -1;
    if (!has) continue;
    const double d = scale[k] > 0.0 ? fabs(got[k] - want[k]) / scale[k] : NAN;
    e->est_ratio[k] = d / est[k];
    e->est_verdict[k] = d < ULC_ESTIMATE_AGREE                       ? ULC_VERDICT_AGREE
                        : e->est_ratio[k] <= ULC_ESTIMATE_FACTOR ? ULC_VERDICT_NUMERICAL
                                                                 : ULC_VERDICT_MODEL;
  }
}

/* ---- the comparison ----------------------------------------------------------------------------- */

ulcReport* ulc_compare(const ulsScene* sc_in, const ulcEngine* const* engines, int n,
                       const ulcOptions* opt, ulStatus* status, char* err, size_t err_sz) {
  ulcOptions o = opt ? *opt : ulc_options_default();
  ulStatus st = UL_OK;
  ulcReport* r = NULL;
  ulTrajectory tr[ULC_MAX_ENGINES];
  int n_tr = 0;
  double* amp = NULL; /* [engine][joint] */
  double* lag = NULL;

  if (!sc_in || !engines) {
    st = ul_fail(UL_ERR_ARG, err, err_sz, "NULL scene or engine list");
    goto done;
  }
  if (n < 1 || n > ULC_MAX_ENGINES) {
    st = ul_fail(UL_ERR_RANGE, err, err_sz, "%d engines given (1..%d)", n, ULC_MAX_ENGINES);
    goto done;
  }
  if (o.reference < 0 || o.reference >= n) {
    st = ul_fail(UL_ERR_RANGE, err, err_sz, "reference engine %d out of range", o.reference);
    goto done;
  }
  if (o.dt_levels != 0 && (o.dt_levels < 3 || o.dt_levels > ULC_MAX_DT)) {
    st = ul_fail(UL_ERR_RANGE, err, err_sz, "dt study levels %d (3..%d)", o.dt_levels, ULC_MAX_DT);
    goto done;
  }
  for (int i = 0; i < n; ++i) {
    if (!engines[i] || !engines[i]->run || !engines[i]->name) {
      st = ul_fail(UL_ERR_ARG, err, err_sz, "engine %d is incomplete", i);
      goto done;
    }
  }
  r = calloc(1, sizeof *r);
  if (!r) {
    st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
    goto done;
  }
  r->scene = *sc_in;
  ulParams* p = &r->scene.params;
  /* the reference's friction law: the one the other engines pair with (by default) */
  {
    const ulcEngine* others[ULC_MAX_ENGINES];
    int no = 0;
    for (int i = 0; i < n; ++i) {
      if (i != o.reference) others[no++] = engines[i];
    }
    ulFrictionLaw law;
    st = ulc_native_law_for(sc_in, o.native_law, others, no, &law, err, err_sz);
    if (st != UL_OK) goto done;
    if (law != p->friction_law) {
      p->friction_law = law;
      r->native_law_changed = 1;
    }
  }
  /* one sampling grid for every engine */
  if (p->sample_dt == 0.0) p->sample_dt = 2.0 * UL_PI / p->omega / 64.0;
  r->n_engines = n;
  r->reference = o.reference;

  /* run every engine */
  for (int i = 0; i < n; ++i) {
    snprintf(r->engine[i].name, sizeof r->engine[i].name, "%s", engines[i]->name);
    st = run_engine(engines[i], &r->scene, &tr[i], &r->engine[i].result, &r->engine[i].info, err,
                    err_sz);
    n_tr = i + 1;
    if (st != UL_OK) goto done;
  }

  /* the common window */
  r->window[0] = r->engine[0].result.start.t;
  r->window[1] = r->engine[0].result.end.t;
  for (int i = 1; i < n; ++i) {
    r->window[0] = fmax(r->window[0], r->engine[i].result.start.t);
    r->window[1] = fmin(r->window[1], r->engine[i].result.end.t);
  }
  if (!(r->window[1] > r->window[0])) {
    st = ul_fail(UL_ERR_BACKEND, err, err_sz, "the engines' measuring windows do not overlap");
    goto done;
  }

  const int ref = o.reference;
  const int nj = p->nlink - 1;
  /* scalar metrics: the comparison rows of the metrics table, in their order */
  for (int k = 1; ul_metric_nth(UL_ORDER_COMPARE, k); ++k) {
    const ulMetricDef* m = ul_metric_nth(UL_ORDER_COMPARE, k);
    ulcRow* row = &r->rows[r->n_rows++];
    init_row(row, m->name, m->name, m->unit, ULC_ROW_METRIC);
    const ulsEntry* ex = uls_scene_expect(&r->scene, m->name);
    if (ex) {
      row->has_expect = 1;
      row->expect = ex->value;
    }
    for (int i = 0; i < n; ++i) row->value[i] = ul_metric_real(m, p, &r->engine[i].result);
    for (int i = 0; i < n; ++i) {
      row->abs_diff[i] = row->value[i] - row->value[ref];
      row->rel_diff[i] = rel_of(row->value[i], row->value[ref]);
    }
  }
  /* paths */
  {
    ulcRow* head = &r->rows[r->n_rows++];
    ulcRow* com = &r->rows[r->n_rows++];
    init_row(head, "head_rms", "head_rms", metric_unit("head_rms"), ULC_ROW_PATH);
    init_row(com, "path_rms", "path_rms", metric_unit("path_rms"), ULC_ROW_PATH);
    for (int i = 0; i < n; ++i) {
      double h = 0.0, c = 0.0;
      if (i != ref) {
        char msg[256] = "";
        st = path_rms(p, &tr[ref], &tr[i], r->window, &h, &c, msg, sizeof msg);
        if (st != UL_OK) {
          ul_fail(st, err, err_sz, "%s: %s", r->engine[i].name, msg);
          goto done;
        }
      }
      head->abs_diff[i] = h;
      com->abs_diff[i] = c;
      head->value[i] = head->rel_diff[i] = h / p->length;
      com->value[i] = com->rel_diff[i] = c / p->length;
    }
  }
  /* joints */
  amp = calloc((size_t)n * UL_MAX_JOINTS, sizeof *amp);
  lag = calloc((size_t)n * UL_MAX_JOINTS, sizeof *lag);
  if (!amp || !lag) {
    st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
    goto done;
  }
  for (int i = 0; i < n; ++i) {
    char msg[256] = "";
    st = joint_fits(p, &tr[i], r->window, &amp[i * UL_MAX_JOINTS], &lag[i * UL_MAX_JOINTS], msg,
                    sizeof msg);
    if (st != UL_OK) {
      ul_fail(st, err, err_sz, "%s: %s", r->engine[i].name, msg);
      goto done;
    }
  }
  for (int j = 0; j < nj; ++j) {
    char name[ULS_NAME_MAX];
    ulcRow* ra = &r->rows[r->n_rows++];
    snprintf(name, sizeof name, "amplitude_%d", j + 1);
    init_row(ra, name, "amplitude", metric_unit("amplitude"), ULC_ROW_AMPLITUDE);
    ulcRow* rl = &r->rows[r->n_rows++];
    snprintf(name, sizeof name, "phase_lag_%d", j + 1);
    init_row(rl, name, "phase_lag", metric_unit("phase_lag"), ULC_ROW_PHASE);
    for (int i = 0; i < n; ++i) {
      ra->value[i] = amp[i * UL_MAX_JOINTS + j];
      rl->value[i] = lag[i * UL_MAX_JOINTS + j];
    }
    for (int i = 0; i < n; ++i) {
      ra->abs_diff[i] = ra->value[i] - ra->value[ref];
      ra->rel_diff[i] = rel_of(ra->value[i], ra->value[ref]);
      rl->abs_diff[i] = wrap_pi(rl->value[i] - rl->value[ref]);
      rl->rel_diff[i] = fabs(rl->abs_diff[i]) / (2.0 * UL_PI);
    }
  }
  /* tolerances and checks */
  for (int k = 0; k < r->n_rows; ++k) {
    ulcRow* row = &r->rows[k];
    set_tolerance(row, &r->scene, &o);
    if (row->tol_source == ULC_TOL_NONE) continue;
    for (int i = 0; i < n; ++i) {
      if (i == ref) continue;
      int pass = row->rel_diff[i] <= row->tol; /* NaN fails */
      row->check[i] = pass ? ULC_CHECK_PASS : ULC_CHECK_FAIL;
      if (pass) {
        r->n_passed++;
      } else {
        r->n_failed++;
      }
    }
  }

  /* engines with their own error estimate: is the discrepancy within it? */
  for (int i = 0; i < n; ++i) estimate_verdicts(p, &r->engine[ref].result, &r->engine[i], i == ref);

  /* dt study: every fixed-step engine again at dt/2, dt/4, ... */
  if (o.dt_levels > 0) {
    for (int i = 0; i < n; ++i) {
      if (i == ref || !engines[i]->fixed_step) continue;
      ulcDtStudy* d = &r->dt[r->n_dt++];
      d->engine = i;
      d->levels = o.dt_levels;
      const double dt0 = r->engine[i].info.dt;
      if (!(dt0 > 0.0)) {
        st = ul_fail(UL_ERR_BACKEND, err, err_sz,
                     "%s: ran without a fixed step (an adaptive stepper), which a dt study cannot "
                     "halve; for the Bullet twin add --set bullet.stepper=bullet",
                     engines[i]->name);
        goto done;
      }
      /* the rows studied: scalar metrics and joint amplitudes */
      d->n_rows = 0;
      for (int k = 0; k < r->n_rows; ++k) {
        const ulcRow* row = &r->rows[k];
        if (row->kind != ULC_ROW_METRIC && row->kind != ULC_ROW_AMPLITUDE) continue;
        ulcDtRow* dr = &d->rows[d->n_rows++];
        snprintf(dr->name, sizeof dr->name, "%s", row->name);
        dr->value[0] = row->value[i];
      }
      d->dt[0] = dt0;
      d->steps[0] = r->engine[i].info.steps;
      for (int lv = 1; lv < d->levels; ++lv) {
        /* the engine's step key set to dt / 2^lv (%.17g reads back to the same double) */
        ulsScene s2 = r->scene;
        char assign[160], why[512] = "";
        snprintf(assign, sizeof assign, "%s=%.17g", engines[i]->step_key ? engines[i]->step_key : "",
                 dt0 / (double)(1 << lv));
        st = uls_scene_override(&s2, assign, why, sizeof why);
        if (st != UL_OK) {
          ul_fail(st, err, err_sz, "%s: dt study: %s", engines[i]->name, why);
          goto done;
        }
        ulTrajectory t2;
        ulResult res2;
        ulcEngineInfo info2;
        st = run_engine(engines[i], &s2, &t2, &res2, &info2, err, err_sz);
        double a2[UL_MAX_JOINTS], l2[UL_MAX_JOINTS];
        if (st == UL_OK) {
          char msg[256] = "";
          st = joint_fits(&s2.params, &t2, r->window, a2, l2, msg, sizeof msg);
          if (st != UL_OK) ul_fail(st, err, err_sz, "%s: %s", engines[i]->name, msg);
        }
        ul_trajectory_destroy(&t2);
        if (st != UL_OK) goto done;
        d->dt[lv] = info2.dt;
        d->steps[lv] = info2.steps;
        for (int k = 0; k < d->n_rows; ++k) {
          ulcDtRow* dr = &d->rows[k];
          int jn = 0;
          if (sscanf(dr->name, "amplitude_%d", &jn) == 1 && jn >= 1 && jn <= nj) {
            dr->value[lv] = a2[jn - 1];
          } else {
            dr->value[lv] = metric_value(&s2.params, &res2, dr->name);
          }
        }
      }
      for (int k = 0; k < d->n_rows; ++k) {
        ulcDtRow* dr = &d->rows[k];
        const ulcRow* row = ulc_report_row(r, dr->name);
        const double vref = row->value[ref];
        const double scale = vref != 0.0 ? fabs(vref) : 1.0;
        for (int lv = 0; lv < d->levels; ++lv) dr->rel_diff[lv] = (dr->value[lv] - vref) / scale;
        dt_verdict(dr, d->levels, vref);
      }
    }
  }

done:
  for (int i = 0; i < n_tr; ++i) ul_trajectory_destroy(&tr[i]);
  free(amp);
  free(lag);
  if (status) *status = st;
  if (st != UL_OK) {
    free(r);
    return NULL;
  }
  return r;
}

void ulc_report_free(ulcReport* r) { free(r); }

const ulcRow* ulc_report_row(const ulcReport* r, const char* name) {
  if (!r || !name) return NULL;
  for (int k = 0; k < r->n_rows; ++k) {
    if (strcmp(r->rows[k].name, name) == 0) return &r->rows[k];
  }
  return NULL;
}
