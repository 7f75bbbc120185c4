/* Fuzz harness: sweep axis specs, --vary KEY=SPEC (src/sweep: ulw_plan_add_axis,
 * ulw_plan_check), the --engines list of a sweep (ulw_plan_engines), and the CSV
 * columns the axes become (ulw_csv_header, ulw_csv_row, ulw_csv_row_match, ulw_csv_field).
 *
 * Input: byte 0 bit 0 is the log_default argument (--log); the rest is one spec per line,
 * added to one plan over the built-in default scene like repeated --vary options (a line
 * "--engines=LIST" goes to ulw_plan_engines instead), stopping at the first refusal as
 * the CLI does. Checks:
 *   - a refusal is UL_ERR_PARSE or UL_ERR_RANGE (UL_ERR_BACKEND for an unavailable engine)
 *     with a message starting "--vary " / "--engines";
 *   - an accepted axis has 1..ULW_MAX_LINKED keys joined into its name with '+', and its
 *     values read back: a range's value texts are finite numbers that strtod reads back to
 *     exactly axis.numbers (the endpoints as given); a list's texts hold no quote or line
 *     break, and axis.numbers is strtod of the text or NAN;
 *   - once ulw_plan_check accepts the plan (as the CLI requires before writing anything),
 *     the CSV header is one line whose fields are "index", the axis names, ...; and for a
 *     sample of grid points a CSV row reads back: ulw_csv_row_match finds its index and
 *     ulw_csv_field returns each axis value text.
 * Ranges of more than ULZ_MAX_COUNT values are skipped (see ulz_huge_range).
 */
#include "fuzz_common.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ul/sweep.h"

static void check_axis(const ulwAxis* a, const char* spec) {
  ULZ_CHECK(a->nkeys >= 1 && a->nkeys <= ULW_MAX_LINKED, "%s: %d keys", spec, a->nkeys);
  ULZ_CHECK(a->count >= 1 && a->values && a->numbers, "%s: count %d", spec, a->count);
  char name[sizeof a->name];
  name[0] = '\0';
  for (int k = 0; k < a->nkeys; ++k) {
    ULZ_CHECK(strlen(a->keys[k]) > 0 && strlen(a->keys[k]) < ULW_KEY_MAX, "%s: key %d", spec, k);
    if (k) strcat(name, "+");
    strcat(name, a->keys[k]);
  }
  ULZ_CHECK(strcmp(name, a->name) == 0, "%s: axis name '%s', keys give '%s'", spec, a->name, name);
  const char* text = strchr(spec, '=') + 1;
  int range = strchr(text, ':') != NULL;
  for (int i = 0; i < a->count; ++i) {
    const char* v = a->values[i];
    ULZ_CHECK(strlen(v) > 0 && strlen(v) < ULW_VALUE_MAX, "%s: value %d empty or too long", spec, i);
    ULZ_CHECK(strpbrk(v, "\"\n\r") == NULL, "%s: value %d '%s' has a quote or line break", spec, i, v);
    char* end = NULL;
    double d = strtod(v, &end);
    if (range) {
      ULZ_CHECK(end != v && *end == '\0', "%s: range value %d '%s' is not a number", spec, i, v);
      ULZ_CHECK(isfinite(a->numbers[i]), "%s: range value %d is %g", spec, i, a->numbers[i]);
      ULZ_CHECK(memcmp(&d, &a->numbers[i], sizeof d) == 0,
                "%s: value %d '%s' reads back as %.17g, not %.17g", spec, i, v, d, a->numbers[i]);
    } else if (!isnan(a->numbers[i])) {
      ULZ_CHECK(d == a->numbers[i], "%s: list value %d '%s' is %.17g, numbers says %.17g", spec,
                i, v, d, a->numbers[i]);
    }
  }
}

/* ulw_plan_total, or 0 if the product of the counts overflows size_t */
static size_t safe_total(const ulwPlan* plan) {
  size_t n = 1;
  for (int i = 0; i < plan->naxes; ++i) {
    if (__builtin_mul_overflow(n, (size_t)plan->axes[i].count, &n)) return 0;
  }
  return n;
}

static void check_csv(const ulwPlan* plan) {
  char* buf = malloc(ULW_ROW_MAX);
  char* field = malloc(ULW_ROW_MAX);
  ULZ_CHECK(buf && field, "out of memory");
  if (ulw_csv_header(plan, buf, ULW_ROW_MAX) == UL_OK) {
    size_t len = strlen(buf);
    ULZ_CHECK(len > 0 && buf[len - 1] == '\n' && strpbrk(buf, "\r\n") == buf + len - 1,
              "the CSV header is not one line: '%s'", buf);
    ULZ_CHECK(ulw_csv_field(buf, 0, field, ULW_ROW_MAX) && strcmp(field, "index") == 0,
              "header field 0");
    for (int i = 0; i < plan->naxes; ++i) {
      ULZ_CHECK(ulw_csv_field(buf, 1 + i, field, ULW_ROW_MAX), "header field %d missing", 1 + i);
      ULZ_CHECK(strcmp(field, plan->axes[i].name) == 0,
                "header field %d reads back '%s', the axis is '%s'", 1 + i, field,
                plan->axes[i].name);
    }
  }
  size_t total = safe_total(plan);
  if (total > 0) {
    ulwPoint* pt = malloc(sizeof *pt);
    ULZ_CHECK(pt != NULL, "out of memory");
    /* the first and last point and up to 63 between */
    size_t step = total / 64 + 1;
    for (size_t k = 0; k <= 64; ++k) {
      size_t idx = k == 64 ? total - 1 : k * step;
      if (idx >= total || (k == 64 && idx % step == 0)) continue;
      memset(pt, 0, sizeof *pt);
      pt->index = idx;
      pt->status = UL_ERR_RANGE;
      snprintf(pt->message, sizeof pt->message, "scene: \"quoted\", with, commas");
      if (ulw_csv_row(plan, pt, buf, ULW_ROW_MAX) != UL_OK) continue;
      size_t back = (size_t)-1;
      ULZ_CHECK(ulw_csv_row_match(plan, buf, &back) == 1 && back == idx,
                "row of point %zu does not read back (match %zu): '%s'", idx, back, buf);
      int vi[ULW_MAX_AXES] = {0};
      ulw_plan_point_index(plan, idx, vi);
      for (int i = 0; i < plan->naxes; ++i) {
        ULZ_CHECK(ulw_csv_field(buf, 1 + i, field, ULW_ROW_MAX) &&
                      strcmp(field, plan->axes[i].values[vi[i]]) == 0,
                  "row %zu field %d reads back '%s', the value is '%s'", idx, 1 + i, field,
                  plan->axes[i].values[vi[i]]);
      }
    }
    free(pt);
  }
  free(field);
  free(buf);
}

ulStatus ulz_vary_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  if (size == 0) return UL_OK;
  int log_default = data[0] & 1;
  static ulsScene base;
  static int have_base;
  if (!have_base) {
    uls_scene_default(&base);
    have_base = 1;
  }
  ulwPlan* plan = malloc(sizeof *plan);
  ULZ_CHECK(plan != NULL, "out of memory");
  ulw_plan_init(plan, &base);
  char* text = ulz_strndup(data + 1, size - 1);
  for (size_t i = 0; i + 1 < size; ++i) {
    if (text[i] == '\0') text[i] = '\n';
  }
  ulStatus st = UL_OK;
  msg[0] = '\0';
  char* save = NULL;
  for (char* line = strtok_r(text, "\n", &save); line && st == UL_OK;
       line = strtok_r(NULL, "\n", &save)) {
    if (strncmp(line, "--engines=", 10) == 0) {
      st = ulw_plan_engines(plan, line + 10, msg, msg_sz);
      ULZ_CHECK(ulz_input_status(st) || st == UL_ERR_BACKEND, "ulw_plan_engines('%s'): %s: %s",
                line + 10, ul_status_str(st), msg);
      ULZ_CHECK(st == UL_OK || strncmp(msg, "--engines", 9) == 0, "message '%s'", msg);
      ULZ_CHECK(plan->engines != 0, "no engine selected");
      continue;
    }
    if (ulz_huge_range(line)) continue;
    int before = plan->naxes;
    st = ulw_plan_add_axis(plan, line, log_default, msg, msg_sz);
    ULZ_CHECK(ulz_input_status(st), "ulw_plan_add_axis('%s'): unexpected status %s: %s", line,
              ul_status_str(st), msg);
    if (st != UL_OK) {
      ULZ_CHECK(plan->naxes == before, "a refused axis was added");
      ULZ_CHECK(strncmp(msg, "--vary ", 7) == 0, "ulw_plan_add_axis('%s'): message '%s'", line, msg);
      break;
    }
    ULZ_CHECK(plan->naxes == before + 1, "an accepted axis was not added");
    check_axis(&plan->axes[before], line);
  }
  if (st == UL_OK && plan->naxes > 0) {
    char cmsg[1024] = "";
    ulStatus cst = ulw_plan_check(plan, cmsg, sizeof cmsg);
    ULZ_CHECK(cst == UL_OK || cst == UL_ERR_RANGE, "ulw_plan_check: %s: %s", ul_status_str(cst),
              cmsg);
    ULZ_CHECK(cst == UL_OK || strncmp(cmsg, "--vary ", 7) == 0, "ulw_plan_check message '%s'", cmsg);
    if (cst == UL_OK) check_csv(plan);
  }
  free(text);
  ulw_plan_destroy(plan);
  free(plan);
  return st;
}

ULZ_DEFINE_FUZZER(ulz_vary_one)
