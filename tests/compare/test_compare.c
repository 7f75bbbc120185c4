/* test_compare: the compare module (ul/compare.h) without the Bullet twin.
 *
 * - the first-harmonic fit and the Richardson helper against hand-made data;
 * - command-line tolerance parsing;
 * - native against itself: every discrepancy exactly 0, every tolerance holds;
 * - a perturbed copy of the native model (viscous c_n scaled) fails the gate on the
 *   metrics it moves, and only where a tolerance is set;
 * - tolerances: scene [tolerance] vs options (options win), [expect] carried into rows;
 * - the dt study's classification on synthetic fixed-step engines whose error is
 *   c dt (numerical) or c dt + a constant (model);
 * - writers: every format writes, JSON is one object, output is deterministic.
 * Runs of the model use the viscous base case over short windows (milliseconds).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/compare.h"
#include "ul/core.h"
#include "ul/scene.h"
#include "ul_test.h"

static void load_scene(const char* text, ulsScene* sc) {
  char err[512] = "";
  ulStatus st = uls_scene_parse_string(text, "test", sc, err, sizeof err);
  if (st == UL_OK) st = uls_scene_finish(sc, err, sizeof err);
  if (st != UL_OK) fprintf(stderr, "scene: %s\n", err);
  UL_CHECK(st == UL_OK);
}

static const char* kViscous =
    "[environment]\nkind = viscous\n"
    "[run]\nend = 2\n";

/* ---- helpers ------------------------------------------------------------------------------ */

static void test_fit_harmonic(void) {
  const double w = 2.0 * UL_PI * 1.5;
  enum { N = 300 };
  double t[N], y[N];
  const double lags[] = {0.3, -2.9, 3.1, 1.2};
  for (size_t k = 0; k < sizeof lags / sizeof lags[0]; ++k) {
    for (int i = 0; i < N; ++i) {
      t[i] = 3.0 + 0.0137 * i; /* a window that is not a whole number of cycles */
      y[i] = 0.2 + 0.7 * sin(w * t[i] - lags[k]);
    }
    double a = 0, l = 0;
    UL_CHECK(ulc_fit_harmonic(t, y, N, w, &a, &l) == UL_OK);
    UL_CHECK_NEAR(a, 0.7, 1e-12, 0);
    UL_CHECK_NEAR(l, lags[k], 1e-12, 0);
  }
  /* a second harmonic does not leak into the first over whole cycles */
  for (int i = 0; i < N; ++i) {
    t[i] = i * (2.0 * UL_PI / w) / 100.0;
    y[i] = 0.5 * sin(w * t[i]) + 0.1 * sin(2 * w * t[i] + 0.4);
  }
  double a = 0, l = 0;
  UL_CHECK(ulc_fit_harmonic(t, y, N, w, &a, &l) == UL_OK);
  UL_CHECK_NEAR(a, 0.5, 1e-12, 0);
  UL_CHECK_NEAR(l, 0.0, 1e-12, 0);
  UL_CHECK(ulc_fit_harmonic(t, y, 2, w, &a, &l) == UL_ERR_RANGE);
}

static void test_richardson(void) {
  /* v(h) = 2 + 3 h^p */
  for (double p = 1.0; p <= 4.0; p += 1.0) {
    const double h = 0.1;
    double v[3] = {2 + 3 * pow(h, p), 2 + 3 * pow(h / 2, p), 2 + 3 * pow(h / 4, p)};
    double o = 0, x = 0;
    UL_CHECK(ulc_richardson(v, &o, &x) == 1);
    UL_CHECK_NEAR(o, p, 1e-9, 0);
    UL_CHECK_NEAR(x, 2.0, 1e-12, 0);
  }
  double bad[3] = {1.0, 1.1, 1.0}; /* differences change sign */
  double o = 0, x = 0;
  UL_CHECK(ulc_richardson(bad, &o, &x) == 0);
  UL_CHECK(isnan(o) && isnan(x));
}

static void test_tolerance_parse(void) {
  ulcTolerance t;
  char err[256];
  UL_CHECK(ulc_tolerance_parse("speed=0.01", &t, err, sizeof err) == UL_OK);
  UL_CHECK(strcmp(t.metric, "speed") == 0 && t.rel == 0.01);
  UL_CHECK(ulc_tolerance_parse("phase_lag=1e-3", &t, err, sizeof err) == UL_OK);
  UL_CHECK(ulc_tolerance_parse("sped=0.01", &t, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "unknown metric 'sped'") != NULL);
  UL_CHECK(ulc_tolerance_parse("speed=-1", &t, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(ulc_tolerance_parse("speed=0", &t, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(ulc_tolerance_parse("speed=abc", &t, err, sizeof err) == UL_ERR_PARSE);
  UL_CHECK(ulc_tolerance_parse("speed=nan", &t, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(ulc_tolerance_parse("speed", &t, err, sizeof err) == UL_ERR_PARSE);
  UL_CHECK(ulc_tolerance_parse("=1", &t, err, sizeof err) == UL_ERR_PARSE);
}

/* ---- engines for the tests --------------------------------------------------------------- */

/* The native model with c_n scaled by *(double*)user. */
static ulStatus perturbed_run(const ulcEngine* e, const ulsScene* sc, ulTrajectory* traj,
                              ulResult* out, ulcEngineInfo* info, char* err, size_t err_sz) {
  ulsScene s = *sc;
  s.params.c_n *= *(const double*)e->user;
  memset(info, 0, sizeof *info);
  snprintf(info->version, sizeof info->version, "perturbed native");
  return ul_run(&s.params, traj, NULL, NULL, out, err, err_sz);
}

/* A fixed-step engine: native, with speed (and distance) off by c1 dt + c0. */
typedef struct FakeStep {
  double c1, c0;
} FakeStep;

static ulStatus fake_step_run(const ulcEngine* e, const ulsScene* sc, ulTrajectory* traj,
                              ulResult* out, ulcEngineInfo* info, char* err, size_t err_sz) {
  const FakeStep* f = (const FakeStep*)e->user;
  const uleOption* o = uls_scene_option(sc, "bullet.dt");
  const double dt = o ? strtod(o->value, NULL) : 1e-3;
  ulStatus st = ul_run(&sc->params, traj, NULL, NULL, out, err, err_sz);
  const double s = 1.0 + f->c1 * dt + f->c0;
  out->metrics.speed *= s;
  out->metrics.distance *= s;
  memset(info, 0, sizeof *info);
  info->dt = dt;
  info->steps = (long)(sc->params.t_end / dt);
  return st;
}

/* ---- comparisons ---------------------------------------------------------------------------- */

static void test_self(void) {
  ulsScene sc;
  load_scene("[environment]\nkind = viscous\n[run]\nend = 2\n"
             "[tolerance]\nspeed = 1e-12\nhead_rms = 1e-12\namplitude = 1e-12\nphase_lag = 1e-12\n"
             "[expect]\nspeed = 0.05\n",
             &sc);
  const ulcEngine* e[2] = {ulc_engine_native(), ulc_engine_native()};
  ulStatus st = UL_ERR_ARG;
  char err[512] = "";
  ulcReport* r = ulc_compare(&sc, e, 2, NULL, &st, err, sizeof err);
  UL_CHECK(r != NULL && st == UL_OK);
  if (!r) return;
  UL_CHECK(r->n_rows == 8 + 2 + 2 * 2);
  for (int k = 0; k < r->n_rows; ++k) {
    UL_CHECK(r->rows[k].abs_diff[1] == 0.0);
    UL_CHECK(r->rows[k].rel_diff[1] == 0.0);
  }
  /* speed, head_rms, amplitude_1/2, phase_lag_1/2 */
  UL_CHECK(r->n_passed == 6 && r->n_failed == 0);
  const ulcRow* sp = ulc_report_row(r, "speed");
  UL_CHECK(sp && sp->has_expect && sp->expect == 0.05 && sp->tol_source == ULC_TOL_SCENE);
  UL_CHECK(sp && sp->check[0] == ULC_CHECK_NONE && sp->check[1] == ULC_CHECK_PASS);
  UL_CHECK(sp && sp->value[0] > 0.0);
  const ulcRow* ph = ulc_report_row(r, "phase_lag_2");
  UL_CHECK(ph && ph->tol_source == ULC_TOL_SCENE && strcmp(ph->tol_key, "phase_lag") == 0);
  UL_CHECK(ulc_report_row(r, "path_rms")->tol_source == ULC_TOL_NONE);
  /* one sampling grid was fixed for both: 1/64 of a cycle */
  UL_CHECK_NEAR(r->scene.params.sample_dt, 1.0 / 64.0, 1e-15, 0);
  UL_CHECK(r->window[0] == 0.0 && r->window[1] == 2.0);
  ulc_report_free(r);
}

static void test_perturbed_fails(void) {
  ulsScene sc;
  load_scene("[environment]\nkind = viscous\n[run]\nend = 2\n[tolerance]\nspeed = 0.01\n"
             "power = 0.01\n",
             &sc);
  double scale = 1.5;
  ulcEngine pert = {"perturbed", perturbed_run, &scale, 0, NULL, NULL};
  const ulcEngine* e[2] = {ulc_engine_native(), &pert};
  ulcTolerance over = {"power", 10.0}; /* the option wins over the scene's 1% */
  ulcOptions o = ulc_options_default();
  o.tolerances = &over;
  o.n_tolerances = 1;
  ulStatus st;
  char err[512] = "";
  ulcReport* r = ulc_compare(&sc, e, 2, &o, &st, err, sizeof err);
  UL_CHECK(r != NULL);
  if (!r) return;
  const ulcRow* sp = ulc_report_row(r, "speed");
  const ulcRow* pw = ulc_report_row(r, "power");
  UL_CHECK(sp->rel_diff[1] > 0.01 && sp->check[1] == ULC_CHECK_FAIL);
  UL_CHECK(pw->tol_source == ULC_TOL_OPTION && pw->tol == 10.0 && pw->check[1] == ULC_CHECK_PASS);
  UL_CHECK(r->n_failed == 1 && r->n_passed == 1);
  UL_CHECK(ulc_report_row(r, "head_rms")->value[1] > 0.0);
  UL_CHECK_NEAR(sp->abs_diff[1], sp->value[1] - sp->value[0], 0, 1e-15);
  ulc_report_free(r);
}

static void test_errors(void) {
  ulsScene sc;
  load_scene(kViscous, &sc);
  const ulcEngine* e[2] = {ulc_engine_native(), ulc_engine_native()};
  ulStatus st = UL_OK;
  char err[512] = "";
  ulcOptions o = ulc_options_default();
  o.reference = 2;
  UL_CHECK(ulc_compare(&sc, e, 2, &o, &st, err, sizeof err) == NULL && st == UL_ERR_RANGE);
  o.reference = 0;
  o.dt_levels = 2;
  UL_CHECK(ulc_compare(&sc, e, 2, &o, &st, err, sizeof err) == NULL && st == UL_ERR_RANGE);
  UL_CHECK(ulc_compare(&sc, e, 0, NULL, &st, err, sizeof err) == NULL && st == UL_ERR_RANGE);
  /* an engine that fails: its status and name come back */
  ulsScene bad = sc;
  bad.params.max_steps = 3;
  UL_CHECK(ulc_compare(&bad, e, 2, NULL, &st, err, sizeof err) == NULL && st == UL_ERR_NUMERIC);
  UL_CHECK(strncmp(err, "native: ", 8) == 0);
}

static void test_dt_study(void) {
  ulsScene sc;
  load_scene("[environment]\nkind = viscous\n[run]\nend = 1\n[bullet]\ndt = 1e-3\n", &sc);
  FakeStep numerical = {20.0, 0.0}, model = {20.0, 0.05};
  ulcEngine en = {"numerical", fake_step_run, &numerical, 1, "bullet.dt", NULL};
  ulcEngine em = {"model", fake_step_run, &model, 1, "bullet.dt", NULL};
  const ulcEngine* e[3] = {ulc_engine_native(), &en, &em};
  ulcOptions o = ulc_options_default();
  o.dt_levels = 4;
  ulStatus st;
  char err[512] = "";
  ulcReport* r = ulc_compare(&sc, e, 3, &o, &st, err, sizeof err);
  UL_CHECK(r != NULL);
  if (!r) return;
  UL_CHECK(r->n_dt == 2);
  for (int k = 0; k < r->n_dt; ++k) {
    const ulcDtStudy* d = &r->dt[k];
    UL_CHECK(d->levels == 4 && d->dt[0] == 1e-3 && d->dt[3] == 1.25e-4);
    for (int m = 0; m < d->n_rows; ++m) {
      const ulcDtRow* dr = &d->rows[m];
      if (strcmp(dr->name, "speed") == 0) {
        UL_CHECK_NEAR(dr->order, 1.0, 1e-6, 0);
        if (d->engine == 1) {
          UL_CHECK(dr->verdict == ULC_VERDICT_NUMERICAL);
          UL_CHECK_NEAR(dr->rel_extrapolated, 0.0, 1e-9, 0);
        } else {
          UL_CHECK(dr->verdict == ULC_VERDICT_MODEL);
          UL_CHECK_NEAR(dr->rel_extrapolated, 0.05, 1e-9, 0);
        }
      } else if (strcmp(dr->name, "power") == 0) {
        UL_CHECK(dr->verdict == ULC_VERDICT_AGREE);
      }
    }
  }
  ulc_report_free(r);
}

/* Writes every format for a report to a memory file; JSON must be deterministic. */
static char* write_all(const ulcReport* r, ulcFormat fmt) {
  FILE* f = tmpfile();
  if (!f) return NULL;
  UL_CHECK(ulc_write_begin(f, fmt) == UL_OK);
  UL_CHECK(ulc_write_report(f, fmt, r, 0) == UL_OK);
  UL_CHECK(ulc_write_end(f, fmt, r->n_passed, r->n_failed) == UL_OK);
  long n = ftell(f);
  char* buf = malloc((size_t)n + 1);
  rewind(f);
  if (buf && fread(buf, 1, (size_t)n, f) == (size_t)n) {
    buf[n] = '\0';
  } else {
    free(buf);
    buf = NULL;
  }
  fclose(f);
  return buf;
}

static void test_writers(void) {
  ulsScene sc;
  load_scene("[scene]\ntitle = writer test\n[environment]\nkind = viscous\n[run]\nend = 1\n"
             "[tolerance]\ncot = 0.5\n",
             &sc);
  const ulcEngine* e[2] = {ulc_engine_native(), ulc_engine_native()};
  ulStatus st;
  ulcReport* r = ulc_compare(&sc, e, 2, NULL, &st, NULL, 0);
  ulcReport* r2 = ulc_compare(&sc, e, 2, NULL, &st, NULL, 0);
  UL_CHECK(r && r2);
  if (!r || !r2) return;
  for (int f = 0; f < ULC_FORMAT_COUNT; ++f) {
    char* a = write_all(r, (ulcFormat)f);
    char* b = write_all(r2, (ulcFormat)f);
    UL_CHECK(a && b && strcmp(a, b) == 0);
    if (a && f == ULC_FORMAT_JSON) {
      UL_CHECK(a[0] == '{' && strstr(a, "\"scene_as_run\": \"; undulab scene") != NULL);
      UL_CHECK(strstr(a, "\"version\": \"undulab core ") != NULL);
      UL_CHECK(strstr(a, "\"precision\": \"double\"") != NULL);
      UL_CHECK(strstr(a, "\"passed\": 1, \"failed\": 0}") != NULL);
    }
    /* the CSV starts with its provenance comment, then the header row */
    if (a && f == ULC_FORMAT_CSV) {
      UL_CHECK(strncmp(a, "# undulab compare: undulab ", 27) == 0);
      UL_CHECK(strstr(a, "\nscene,section,metric,") != NULL);
    }
    if (a && f == ULC_FORMAT_JSON) UL_CHECK(strstr(a, "\"revision\": \"") != NULL);
    if (a && f == ULC_FORMAT_MARKDOWN) UL_CHECK(strstr(a, "## writer test") != NULL);
    if (a && f == ULC_FORMAT_TABLE) UL_CHECK(strstr(a, "  cot ") != NULL);
    free(a);
    free(b);
  }
  ulcFormat fm;
  UL_CHECK(ulc_format_parse("markdown", &fm) == UL_OK && fm == ULC_FORMAT_MARKDOWN);
  UL_CHECK(ulc_format_parse("xml", &fm) == UL_ERR_RANGE);
  ulc_report_free(r);
  ulc_report_free(r2);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_fit_harmonic);
  UL_RUN(test_richardson);
  UL_RUN(test_tolerance_parse);
  UL_RUN(test_self);
  UL_RUN(test_perturbed_fails);
  UL_RUN(test_errors);
  UL_RUN(test_dt_study);
  UL_RUN(test_writers);
  return ul_test_finish();
}
