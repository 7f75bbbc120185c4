/* Fuzz harness: the sweep resume file, --resume (src/sweep: ulw_rows_load,
 * ulw_csv_row_match, ulw_csv_field).
 *
 * Input: byte 0 picks one of four fixed plans (bits 0-1: no axis; a list axis; a range
 * and a list axis; linked keys and a range with both engines) and, with bit 7 clear,
 * puts that plan's CSV header in front of the rest, so that the fuzzer works on rows
 * (bit 7 set: the bytes are the whole file, header included). The file is an in-memory
 * memfd opened by its /proc/self/fd path (ulw_rows_load takes a path; nothing touches the
 * disk). Checks:
 *   - the status is UL_OK or UL_ERR_PARSE (another sweep's header, a foreign row) with a
 *     message naming the file; on failure no row is handed back;
 *   - every row handed back is one line ending in '\n' that ulw_csv_row_match accepts for
 *     the same index, and its fields can be read with any buffer size;
 *   - the file that ulw_rows_write would make of them (header, rows in grid order) loads
 *     back to the same rows.
 */
#include "fuzz_common.h"

#include <stdlib.h>
#include <string.h>

#include "ul/sweep.h"

#define N_PLANS 4

static const ulwPlan* fixed_plan(int which) {
  static ulwPlan plans[N_PLANS];
  static int made;
  if (!made) {
    static const char* const kAxes[N_PLANS][2] = {
        {NULL, NULL},
        {"body.length=0.3,0.5,0.7", NULL},
        {"body.mass=0.1:1:5", "environment.kind=dry,viscous"},
        {"environment.mu_n+environment.c_n=1,3", "gait.amplitude_deg=10:40:4:lin"},
    };
    ulsScene base;
    uls_scene_default(&base);
    for (int p = 0; p < N_PLANS; ++p) {
      ulw_plan_init(&plans[p], &base);
      for (int a = 0; a < 2 && kAxes[p][a]; ++a) {
        char err[512] = "";
        ULZ_CHECK(ulw_plan_add_axis(&plans[p], kAxes[p][a], 0, err, sizeof err) == UL_OK, "%s",
                  err);
      }
    }
    /* both engines without asking ulw_plan_engines (the twin may not be built) */
    plans[3].engines = (1u << ULW_ENGINE_NATIVE) | (1u << ule_engine_index(ule_engine_find("bullet")));
    made = 1;
  }
  return &plans[which];
}

/* ulw_csv_field into a buffer of sz bytes: the byte after it stays untouched and a
 * present field comes back terminated. Returns what ulw_csv_field returned. */
static int field_in(const char* line, int col, char* out, size_t sz) {
  out[0] = 'x';
  out[sz] = '#';
  int got = ulw_csv_field(line, col, out, sz);
  ULZ_CHECK(out[sz] == '#', "ulw_csv_field wrote past a buffer of %zu", sz);
  if (got && sz > 0) ULZ_CHECK(memchr(out, '\0', sz) != NULL, "field %d not terminated", col);
  return got;
}

/* Every field of line with a large buffer; the first two and the last with tiny ones. */
static void check_fields(const char* line) {
  static const size_t kTiny[] = {0, 1, 7};
  char* out = malloc(ULW_ROW_MAX + 1);
  ULZ_CHECK(out != NULL, "out of memory");
  int col = 0;
  while (col < 64 && field_in(line, col, out, ULW_ROW_MAX)) ++col;
  int cols[3] = {0, 1, col > 0 ? col - 1 : 0};
  for (int c = 0; c < 3; ++c) {
    for (size_t s = 0; s < sizeof kTiny / sizeof kTiny[0]; ++s) {
      int got = field_in(line, cols[c], out, kTiny[s]);
      ULZ_CHECK(got == (cols[c] < col), "ulw_csv_field(col %d) depends on the buffer size",
                cols[c]);
    }
  }
  free(out);
}

/* Loads a file image; rows must have total entries. */
static ulStatus load_image(const ulwPlan* plan, const void* bytes, size_t n, char** rows,
                           char* msg, size_t msg_sz, char path[64]) {
  int fd = ulz_memfd(bytes, n, path);
  ulStatus st = ulw_rows_load(plan, path, rows, msg, msg_sz);
  ulz_memfd_close(fd);
  return st;
}

ulStatus ulz_resume_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  if (size == 0) return UL_OK;
  const ulwPlan* plan = fixed_plan(data[0] & 3);
  int raw = (data[0] & 0x80) != 0;
  char* header = malloc(ULW_ROW_MAX);
  ULZ_CHECK(header != NULL, "out of memory");
  ULZ_CHECK(ulw_csv_header(plan, header, ULW_ROW_MAX) == UL_OK, "header");
  size_t hlen = raw ? 0 : strlen(header);
  size_t n = hlen + size - 1;
  char* file = malloc(n + 1);
  ULZ_CHECK(file != NULL, "out of memory");
  memcpy(file, header, hlen);
  memcpy(file + hlen, data + 1, size - 1);
  file[n] = '\0';

  size_t total = ulw_plan_total(plan);
  char** rows = calloc(total, sizeof *rows);
  char** again = calloc(total, sizeof *again);
  ULZ_CHECK(rows && again, "out of memory");
  char path[64];
  msg[0] = '\0';
  ulStatus st = load_image(plan, file, n, rows, msg, msg_sz, path);
  ULZ_CHECK(st == UL_OK || st == UL_ERR_PARSE, "ulw_rows_load: unexpected status %s: %s",
            ul_status_str(st), msg);
  if (st != UL_OK) {
    ULZ_CHECK(strncmp(msg, path, strlen(path)) == 0, "message does not name the file: '%s'", msg);
    for (size_t i = 0; i < total; ++i) ULZ_CHECK(rows[i] == NULL, "a failed load left row %zu", i);
  } else {
    /* the rows, and the file ulw_rows_write would write of them */
    size_t cap = strlen(header) + 1, len = 0;
    for (size_t i = 0; i < total; ++i) cap += rows[i] ? strlen(rows[i]) : 0;
    char* image = malloc(cap);
    ULZ_CHECK(image != NULL, "out of memory");
    memcpy(image, header, strlen(header));
    len = strlen(header);
    for (size_t i = 0; i < total; ++i) {
      if (!rows[i]) continue;
      size_t rl = strlen(rows[i]);
      ULZ_CHECK(rl > 0 && rl < ULW_ROW_MAX && rows[i][rl - 1] == '\n' &&
                    memchr(rows[i], '\n', rl) == rows[i] + rl - 1,
                "row %zu is not one line: '%s'", i, rows[i]);
      size_t idx = (size_t)-1;
      ULZ_CHECK(ulw_csv_row_match(plan, rows[i], &idx) == 1 && idx == i,
                "row %zu does not match its own index (%zu): '%s'", i, idx, rows[i]);
      memcpy(image + len, rows[i], rl);
      len += rl;
    }
    char msg2[1024] = "";
    ulStatus st2 = load_image(plan, image, len, again, msg2, sizeof msg2, path);
    ULZ_CHECK(st2 == UL_OK, "the rewritten file does not load: %s", msg2);
    for (size_t i = 0; i < total; ++i) {
      ULZ_CHECK((rows[i] == NULL) == (again[i] == NULL) &&
                    (!rows[i] || strcmp(rows[i], again[i]) == 0),
                "row %zu differs after a rewrite", i);
    }
    free(image);
  }
  /* the field reader on every raw line, accepted or not (the rows among them) */
  for (char* line = file; *line;) {
    char* nl = strchr(line, '\n');
    char save = 0;
    if (nl) {
      save = nl[1];
      nl[1] = '\0';
    }
    check_fields(line);
    if (!nl) break;
    nl[1] = save;
    line = nl + 1;
  }
  ulw_rows_free(rows, total);
  ulw_rows_free(again, total);
  free(again);
  free(rows);
  free(file);
  free(header);
  return st;
}

ULZ_DEFINE_FUZZER(ulz_resume_one)
