/* undulab sweep tests: the sweep library (ul/sweep.h): axis specs, grid order, CSV
 * rows and fields, failed points, the threaded runner's determinism and resume files.
 * Runs use the viscous base case (milliseconds per run).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <stddef.h>
#include <string.h>

#include "ul/scene.h"
#include "ul/sweep.h"
#include "ul_test.h"

static void plan_base(ulwPlan* plan, const char* kind) {
  ulsScene* sc = malloc(sizeof *sc);
  uls_scene_default(sc);
  char set[64];
  snprintf(set, sizeof set, "environment.kind=%s", kind);
  UL_CHECK(uls_scene_set(sc, set, NULL, 0) == UL_OK);
  ulw_plan_init(plan, sc);
  free(sc);
}

static void test_axis_range_linear_and_log(void) {
  ulwPlan p;
  plan_base(&p, "viscous");
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=0.05:1:40", 0, NULL, 0) == UL_OK);
  UL_CHECK(p.axes[0].count == 40);
  UL_CHECK(p.axes[0].numbers[0] == 0.05 && p.axes[0].numbers[39] == 1.0); /* exact endpoints */
  UL_CHECK(strcmp(p.axes[0].values[0], "0.05") == 0 && strcmp(p.axes[0].values[39], "1") == 0);
  UL_CHECK_NEAR(p.axes[0].numbers[1], 0.05 + 0.95 / 39.0, 1e-15, 0);
  for (int i = 0; i < 40; ++i) UL_CHECK(strtod(p.axes[0].values[i], NULL) == p.axes[0].numbers[i]);
  UL_CHECK(ulw_plan_add_axis(&p, "body.mass=0.1:12:3:log", 0, NULL, 0) == UL_OK);
  UL_CHECK(p.axes[1].log == 1);
  UL_CHECK_NEAR(p.axes[1].numbers[1], sqrt(0.1 * 12.0), 1e-12, 0);
  /* --log makes ranges log-spaced unless they say :lin */
  UL_CHECK(ulw_plan_add_axis(&p, "gait.omega=1:100:3", 1, NULL, 0) == UL_OK);
  UL_CHECK_NEAR(p.axes[2].numbers[1], 10.0, 1e-12, 0);
  UL_CHECK(ulw_plan_add_axis(&p, "environment.c_t=1:3:3:lin", 1, NULL, 0) == UL_OK);
  UL_CHECK(p.axes[3].numbers[1] == 2.0);
  UL_CHECK(ulw_plan_total(&p) == 40u * 3u * 3u * 3u);
  ulw_plan_destroy(&p);
}

static void test_axis_errors(void) {
  ulwPlan p;
  plan_base(&p, "viscous");
  char err[256];
  UL_CHECK(ulw_plan_add_axis(&p, "body.length", 0, err, sizeof err) != UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=1:2", 0, err, sizeof err) != UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=1:2:0", 0, err, sizeof err) != UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=0:2:3:log", 0, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "log") != NULL);
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=1,,2", 0, err, sizeof err) != UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "length=1,2", 0, err, sizeof err) != UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=1,2", 0, err, sizeof err) == UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.mass+body.length=1,2", 0, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "twice") != NULL);
  /* a misspelt key is caught by the check, a single bad value is not */
  UL_CHECK(ulw_plan_add_axis(&p, "body.lenght=1,2", 0, err, sizeof err) == UL_OK);
  UL_CHECK(ulw_plan_check(&p, err, sizeof err) != UL_OK);
  UL_CHECK(strstr(err, "lenght") != NULL);
  ulw_plan_destroy(&p);
  plan_base(&p, "viscous");
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=-1,0.5", 0, err, sizeof err) == UL_OK);
  UL_CHECK(ulw_plan_check(&p, err, sizeof err) == UL_OK);
  UL_CHECK(ulw_plan_engines(&p, "native,warp", err, sizeof err) == UL_ERR_RANGE);
  ulw_plan_destroy(&p);
}

static void test_grid_order_and_linked_keys(void) {
  ulwPlan p;
  plan_base(&p, "viscous");
  UL_CHECK(ulw_plan_add_axis(&p, "body.stiffness=1 2,4 8", 0, NULL, 0) == UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "environment.mu_n+environment.c_n=0.7,3", 0, NULL, 0) == UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=0.2,0.4,0.6", 0, NULL, 0) == UL_OK);
  UL_CHECK(ulw_plan_total(&p) == 12);
  /* row-major, the last axis fastest */
  int vi[ULW_MAX_AXES];
  ulw_plan_point_index(&p, 7, vi); /* 7 = 1*6 + 0*3 + 1 */
  UL_CHECK(vi[0] == 1 && vi[1] == 0 && vi[2] == 1);
  ulsScene sc;
  UL_CHECK(ulw_plan_point_scene(&p, 7, &sc, NULL, 0) == UL_OK);
  UL_CHECK(sc.params.stiffness[0] == 4 && sc.params.stiffness[1] == 8); /* per-joint list */
  UL_CHECK(sc.params.mu_n == 0.7 && sc.params.c_n == 0.7);              /* linked keys */
  UL_CHECK(sc.params.length == 0.4);
  ulw_plan_destroy(&p);
}

typedef struct Rows {
  char* row[64];
  ulwPoint pt[64];
  size_t order[64];
  size_t n;
} Rows;

static int keep(const ulwPoint* pt, const char* row, void* user) {
  Rows* r = user;
  r->row[r->n] = strdup(row);
  r->pt[r->n] = *pt;
  r->order[r->n] = pt->index;
  r->n++;
  return 0;
}

static void rows_free(Rows* r) {
  for (size_t i = 0; i < r->n; ++i) free(r->row[i]);
  r->n = 0;
}

static void test_threads_bit_identical_and_in_order(void) {
  ulwPlan p;
  plan_base(&p, "viscous");
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=0.1:1:6", 0, NULL, 0) == UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "body.damping=0,0.5", 0, NULL, 0) == UL_OK);
  size_t idx[12];
  for (size_t i = 0; i < 12; ++i) idx[i] = 11 - i; /* any list order is kept */
  static Rows a, b;
  UL_CHECK(ulw_run_list(&p, idx, 12, 1, keep, &a, NULL, 0) == UL_OK);
  UL_CHECK(ulw_run_list(&p, idx, 12, 3, keep, &b, NULL, 0) == UL_OK);
  UL_CHECK(a.n == 12 && b.n == 12);
  for (size_t i = 0; i < a.n && i < b.n; ++i) {
    UL_CHECK(a.order[i] == idx[i] && b.order[i] == idx[i]);
    UL_CHECK(strcmp(a.row[i], b.row[i]) == 0);
    /* the fields bit for bit (not the struct's tail padding, whose bytes are whatever
       the memory held: they differ between threads under ASan) */
    UL_CHECK(memcmp(&a.pt[i].eng[0].result.metrics, &b.pt[i].eng[0].result.metrics,
                    offsetof(ulMetrics, mode)) == 0);
    UL_CHECK(a.pt[i].eng[0].result.metrics.mode == b.pt[i].eng[0].result.metrics.mode);
  }
  /* the CSV fields read back to the metrics bit for bit */
  int col = ulw_csv_column(&p, ULW_ENGINE_NATIVE, "cot");
  char f[64];
  UL_CHECK(col > 0 && ulw_csv_field(a.row[0], col, f, sizeof f));
  UL_CHECK(strtod(f, NULL) == a.pt[0].eng[0].result.metrics.cot);
  size_t got = 99;
  UL_CHECK(ulw_csv_row_match(&p, a.row[0], &got) && got == 11);
  rows_free(&a);
  rows_free(&b);
  ulw_plan_destroy(&p);
}

static void test_failed_point_recorded(void) {
  ulwPlan p;
  plan_base(&p, "viscous");
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=-0.5,0.5", 0, NULL, 0) == UL_OK);
  UL_CHECK(ulw_plan_add_axis(&p, "run.max_steps=3,50000000", 0, NULL, 0) == UL_OK);
  size_t idx[4] = {0, 1, 2, 3};
  static Rows r;
  UL_CHECK(ulw_run_list(&p, idx, 4, 2, keep, &r, NULL, 0) == UL_OK);
  UL_CHECK(r.n == 4);
  if (r.n == 4) {
    char f[ULW_MSG_MAX];
    int status_col = 1 + p.naxes;
    /* bad scene value: failed, with the loader's message */
    UL_CHECK(r.pt[0].status != UL_OK && strstr(r.pt[0].message, "body.length") != NULL);
    UL_CHECK(ulw_csv_field(r.row[0], status_col, f, sizeof f) && strcmp(f, "failed") == 0);
    /* step budget: a numeric failure of the engine */
    UL_CHECK(r.pt[2].status == UL_ERR_NUMERIC && strstr(r.pt[2].message, "native") != NULL);
    UL_CHECK(ulw_csv_field(r.row[2], status_col, f, sizeof f) && strcmp(f, "failed") == 0);
    UL_CHECK(ulw_csv_field(r.row[2], ulw_csv_column(&p, ULW_ENGINE_NATIVE, "cot"), f, sizeof f) &&
             f[0] == '\0');
    /* and the sweep went on */
    UL_CHECK(r.pt[3].status == UL_OK);
    UL_CHECK(ulw_csv_field(r.row[3], status_col, f, sizeof f) && strcmp(f, "ok") == 0);
  }
  rows_free(&r);
  ulw_plan_destroy(&p);
}

static void test_rows_load_write(void) {
  ulwPlan p;
  plan_base(&p, "viscous");
  UL_CHECK(ulw_plan_add_axis(&p, "body.length=0.2,0.4,0.6", 0, NULL, 0) == UL_OK);
  size_t idx[3] = {0, 1, 2};
  static Rows r;
  UL_CHECK(ulw_run_list(&p, idx, 3, 1, keep, &r, NULL, 0) == UL_OK);
  char path[] = "test_sweep_rows.csv";
  char* rows[3] = {r.row[2], NULL, r.row[0]};
  UL_CHECK(ulw_rows_write(&p, path, rows, NULL, 0) == UL_OK);
  /* append a half-written line, as a killed run leaves it */
  FILE* f = fopen(path, "a");
  fputs("1,0.4,ok,ok,0.1", f);
  fclose(f);
  char* back[3];
  UL_CHECK(ulw_rows_load(&p, path, back, NULL, 0) == UL_OK);
  UL_CHECK(back[0] && strcmp(back[0], r.row[0]) == 0);
  UL_CHECK(back[1] == NULL);
  UL_CHECK(back[2] && strcmp(back[2], r.row[2]) == 0);
  ulw_rows_free(back, 3);
  /* another sweep's file is refused */
  ulwPlan q;
  plan_base(&q, "viscous");
  UL_CHECK(ulw_plan_add_axis(&q, "body.mass=1,2,3", 0, NULL, 0) == UL_OK);
  char err[256] = "";
  UL_CHECK(ulw_rows_load(&q, path, back, err, sizeof err) == UL_ERR_PARSE);
  UL_CHECK(strstr(err, "header") != NULL);
  ulw_plan_destroy(&q);
  remove(path);
  rows_free(&r);
  ulw_plan_destroy(&p);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_axis_range_linear_and_log);
  UL_RUN(test_axis_errors);
  UL_RUN(test_grid_order_and_linked_keys);
  UL_RUN(test_threads_bit_identical_and_in_order);
  UL_RUN(test_failed_point_recorded);
  UL_RUN(test_rows_load_write);
  return ul_test_finish();
}
