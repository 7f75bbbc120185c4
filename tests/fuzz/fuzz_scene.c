/* Fuzz harness: scene files (src/scene: uls_scene_parse_string, uls_scene_read,
 * uls_scene_finish, uls_scene_write).
 *
 * The input is the text of a scene file. If it starts with "#!", the rest of that first
 * line is used as the file name (a path comes from the command line, so it is outside
 * text too; the line is a comment for the loader). Checks:
 *   - the string and the stream readers agree (status, message, scene) on NUL-free text,
 *     and the stream reader refuses text with a NUL byte;
 *   - every failure is UL_ERR_PARSE or UL_ERR_RANGE with a message "NAME:...";
 *   - a scene that loads and finishes writes with uls_scene_write, loads back to an
 *     identical ulsScene, and writes the same bytes again.
 */
#include "fuzz_common.h"

#include <stdlib.h>
#include <string.h>

ulStatus ulz_scene_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  char name[640] = "fuzz.ini";
  if (size >= 2 && data[0] == '#' && data[1] == '!') {
    size_t n = 0;
    while (2 + n < size && data[2 + n] != '\n' && data[2 + n] != '\0' && n + 1 < sizeof name) {
      name[n] = (char)data[2 + n];
      ++n;
    }
    name[n] = '\0';
  }
  ulsScene* a = malloc(sizeof *a);
  ulsScene* b = malloc(sizeof *b);
  ULZ_CHECK(a && b, "out of memory");

  /* the string reader sees the text up to the first NUL */
  char* text = ulz_strndup(data, size);
  msg[0] = '\0';
  ulStatus st = uls_scene_parse_string(text, name, a, msg, msg_sz);
  ULZ_CHECK(ulz_input_status(st), "uls_scene_parse_string: unexpected status %s: %s",
            ul_status_str(st), msg);
  if (st != UL_OK) {
    ULZ_CHECK(strncmp(msg, name, strlen(name)) == 0 && msg[strlen(name)] == ':',
              "message does not start with the file name: '%s'", msg);
  }

  /* the stream reader sees every byte */
  char msg2[2048] = "";
  ulfMem m;
  ulStatus st2 = uls_scene_read(ulz_mem_open(&m, data, size), name, b, msg2, sizeof msg2);
  ulz_mem_close(&m);
  ULZ_CHECK(ulz_input_status(st2), "uls_scene_read: unexpected status %s: %s",
            ul_status_str(st2), msg2);
  if (ulz_has_nul(data, size)) {
    ULZ_CHECK(st2 != UL_OK, "uls_scene_read accepted a NUL byte");
  } else {
    ULZ_CHECK(st == st2, "string and stream readers disagree: %s (%s) vs %s (%s)",
              ul_status_str(st), msg, ul_status_str(st2), msg2);
    ULZ_CHECK(strcmp(msg, msg2) == 0, "string and stream messages differ: '%s' vs '%s'", msg,
              msg2);
    if (st == UL_OK) {
      ULZ_CHECK(ulz_scenes_equal(a, b), "string and stream readers give different scenes");
    }
  }

  if (st == UL_OK) {
    st = uls_scene_finish(a, msg, msg_sz);
    ULZ_CHECK(ulz_input_status(st), "uls_scene_finish: unexpected status %s: %s",
              ul_status_str(st), msg);
    ULZ_CHECK(st == UL_OK || msg[0] != '\0', "uls_scene_finish failed without a message");
    if (st == UL_OK) ulz_scene_roundtrip(a);
  }
  free(text);
  free(b);
  free(a);
  return st;
}

ULZ_DEFINE_FUZZER(ulz_scene_one)
