/* Fuzz harness: compare's --tolerance metric=rel (compare: ulc_tolerance_parse).
 *
 * Input: the option value (up to the first NUL, as argv holds it). Checks: a refusal is
 * UL_ERR_PARSE or UL_ERR_RANGE with a message; an accepted value names a [tolerance]
 * metric (uls_metric_known) with a finite rel > 0, and "metric=%.17g" parses back to
 * the same metric and the same rel bit for bit.
 */
#include "fuzz_common.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ul/compare.h"

ulStatus ulz_tolerance_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  char* text = ulz_strndup(data, size);
  ulcTolerance t;
  memset(&t, 0, sizeof t);
  msg[0] = '\0';
  ulStatus st = ulc_tolerance_parse(text, &t, msg, msg_sz);
  ULZ_CHECK(ulz_input_status(st), "ulc_tolerance_parse('%s'): unexpected status %s: %s", text,
            ul_status_str(st), msg);
  if (st != UL_OK) {
    ULZ_CHECK(msg[0] != '\0', "ulc_tolerance_parse('%s') failed without a message", text);
  } else {
    ULZ_CHECK(memchr(t.metric, '\0', sizeof t.metric) != NULL, "metric not terminated");
    ULZ_CHECK(uls_metric_known(t.metric, 1), "accepted unknown metric '%s'", t.metric);
    ULZ_CHECK(isfinite(t.rel) && t.rel > 0, "accepted rel %g", t.rel);
    char again[128];
    snprintf(again, sizeof again, "%s=%.17g", t.metric, t.rel);
    ulcTolerance u;
    char msg2[512] = "";
    ULZ_CHECK(ulc_tolerance_parse(again, &u, msg2, sizeof msg2) == UL_OK,
              "'%s' accepted, but '%s' is not: %s", text, again, msg2);
    ULZ_CHECK(strcmp(t.metric, u.metric) == 0 && memcmp(&t.rel, &u.rel, sizeof t.rel) == 0,
              "'%s' does not read back", again);
  }
  free(text);
  return st;
}

ULZ_DEFINE_FUZZER(ulz_tolerance_one)
