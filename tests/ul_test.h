/* undulab tests: a minimal harness shared by every test executable (header only).
 *
 *   static void test_energy_balance(void) {
 *     UL_CHECK(status == UL_OK);
 *     UL_CHECK_NEAR(residual, 0.0, 1e-8, 0.0);   // abs tol, rel tol
 *   }
 *   int main(int argc, char** argv) {
 *     ul_test_init(argc, argv);                  // argv[1]: optional name filter (substring)
 *     UL_RUN(test_energy_balance);
 *     return ul_test_finish();                   // "N passed, N failed"; exit 1 on failure
 *   }
 *
 * A check that fails prints file:line, the expression and (UL_CHECK_NEAR) both values,
 * their difference and the tolerance, and marks the running test failed; the test goes
 * on so that one run shows every failed check. ul_test_finish() also fails when the
 * filter matched no test, so a mistyped filter cannot pass silently.
 * Exit code 77 (UL_TEST_SKIP) is the skip code registered with SKIP_RETURN_CODE.
 */
#ifndef UL_TEST_H
#define UL_TEST_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#define UL_TEST_SKIP 77

typedef struct ulTestState {
  const char* filter;  /* run only tests whose name contains this; NULL = all */
  const char* current; /* name of the running test */
  int current_failed;  /* checks failed in the running test */
  int passed, failed;  /* tests */
} ulTestState;

static inline ulTestState* ul_test_state_(void) {
  static ulTestState s;
  return &s;
}

static inline void ul_test_init(int argc, char** argv) {
  ulTestState* s = ul_test_state_();
  memset(s, 0, sizeof *s);
  s->filter = argc > 1 ? argv[1] : NULL;
}

static inline void ul_test_fail_(const char* file, int line) {
  ulTestState* s = ul_test_state_();
  s->current_failed++;
  fprintf(stderr, "%s:%d: [%s] check failed\n", file, line, s->current ? s->current : "?");
}

#define UL_CHECK(cond)                                          \
  do {                                                          \
    if (!(cond)) {                                              \
      ul_test_fail_(__FILE__, __LINE__);                        \
      fprintf(stderr, "    UL_CHECK(%s)\n", #cond);             \
    }                                                           \
  } while (0)

/* |a - b| <= max(abs_tol, rel_tol * max(|a|, |b|)); NaN always fails. */
#define UL_CHECK_NEAR(a, b, abs_tol, rel_tol)                                              \
  do {                                                                                     \
    double ul_a_ = (double)(a), ul_b_ = (double)(b);                                       \
    double ul_d_ = fabs(ul_a_ - ul_b_);                                                    \
    double ul_tol_ = fmax((double)(abs_tol), (double)(rel_tol) * fmax(fabs(ul_a_), fabs(ul_b_))); \
    if (!(ul_d_ <= ul_tol_)) {                                                             \
      ul_test_fail_(__FILE__, __LINE__);                                                   \
      fprintf(stderr,                                                                      \
              "    UL_CHECK_NEAR(%s, %s)\n    %.17g vs %.17g: diff %.3g > tol %.3g "       \
              "(abs %.3g, rel %.3g)\n",                                                    \
              #a, #b, ul_a_, ul_b_, ul_d_, ul_tol_, (double)(abs_tol), (double)(rel_tol)); \
    }                                                                                      \
  } while (0)

static inline void ul_test_run_(const char* name, void (*fn)(void)) {
  ulTestState* s = ul_test_state_();
  if (s->filter && !strstr(name, s->filter)) return;
  s->current = name;
  s->current_failed = 0;
  fn();
  if (s->current_failed) {
    s->failed++;
    fprintf(stderr, "FAIL %s\n", name);
  } else {
    s->passed++;
    printf("ok   %s\n", name);
  }
  fflush(stdout);
  s->current = NULL;
}

#define UL_RUN(test) ul_test_run_(#test, test)

static inline int ul_test_finish(void) {
  ulTestState* s = ul_test_state_();
  printf("%d passed, %d failed\n", s->passed, s->failed);
  if (s->passed + s->failed == 0) {
    fprintf(stderr, "no test matched the filter '%s'\n", s->filter ? s->filter : "");
    return 1;
  }
  return s->failed ? 1 : 0;
}

#endif /* UL_TEST_H */
