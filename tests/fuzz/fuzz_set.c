/* Fuzz harness: --set assignments (src/scene: uls_scene_set, then uls_scene_finish and
 * the uls_scene_write round trip).
 *
 * Input: byte 0 picks the base scene (the built-in default or one of three shipped
 * scenes, as `undulab run SCENE --set ...` would load it); the rest is one assignment
 * per line, applied in order like repeated --set options, stopping at the first refused
 * one as the CLI does. Checks: every refusal is UL_ERR_PARSE or UL_ERR_RANGE with a
 * message starting "--set: "; an accepted assignment is recorded as set by --set; a
 * scene that finishes round-trips through uls_scene_write.
 */
#include "fuzz_common.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

static const char* const kBases[] = {NULL, "base_viscous.ini", "corn_snake.ini", "celegans_a.ini"};
#define N_BASES (sizeof kBases / sizeof kBases[0])

static const ulsScene* base_scene(unsigned i) {
  static ulsScene scenes[N_BASES];
  static int loaded[N_BASES];
  if (!loaded[i]) {
    char path[1024], err[1024] = "";
    if (kBases[i]) snprintf(path, sizeof path, "%s/%s", UL_SCENES_DIR, kBases[i]);
    ulStatus st = uls_scene_load(kBases[i] ? path : NULL, &scenes[i], err, sizeof err);
    ULZ_CHECK(st == UL_OK, "base scene: %s", err);
    loaded[i] = 1;
  }
  return &scenes[i];
}

ulStatus ulz_set_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  if (size == 0) return UL_OK;
  ulsScene* sc = malloc(sizeof *sc);
  ULZ_CHECK(sc != NULL, "out of memory");
  *sc = *base_scene(data[0] % N_BASES);
  char* text = ulz_strndup(data + 1, size - 1);
  /* lines (and NUL bytes, which an argv string cannot hold) separate the assignments */
  for (size_t i = 0; i + 1 < size; ++i) {
    if (text[i] == '\0') text[i] = '\n';
  }
  ulStatus st = UL_OK;
  msg[0] = '\0';
  char* save = NULL;
  for (char* line = strtok_r(text, "\n", &save); line && st == UL_OK;
       line = strtok_r(NULL, "\n", &save)) {
    st = uls_scene_set(sc, line, msg, msg_sz);
    ULZ_CHECK(ulz_input_status(st), "uls_scene_set('%s'): unexpected status %s: %s", line,
              ul_status_str(st), msg);
    if (st != UL_OK) {
      ULZ_CHECK(strncmp(msg, "--set: ", 7) == 0, "uls_scene_set('%s'): message '%s'", line, msg);
      break;
    }
    /* a scene key set by --set says so: uls_scene_key_line gives ULS_LINE_SET
       ([expect] / [tolerance] entries are not scene keys: 0) */
    const char* dot = strchr(line, '.');
    const char* eq = strchr(line, '=');
    char key[256];
    char* k = key;
    for (const char* c = line; c < dot && k < key + 100; ++c) {
      if (!isspace((unsigned char)*c)) *k++ = *c;
    }
    *k++ = '.';
    for (const char* c = dot + 1; c < eq && k < key + 200; ++c) {
      if (!isspace((unsigned char)*c)) *k++ = *c;
    }
    *k = '\0';
    if (strncmp(key, "expect.", 7) != 0 && strncmp(key, "tolerance.", 10) != 0 &&
        k < key + 200) {
      ULZ_CHECK(uls_scene_key_line(sc, key) == ULS_LINE_SET,
                "uls_scene_set('%s') accepted, but uls_scene_key_line('%s') = %d", line, key,
                uls_scene_key_line(sc, key));
    }
  }
  if (st == UL_OK) {
    st = uls_scene_finish(sc, msg, msg_sz);
    ULZ_CHECK(ulz_input_status(st), "uls_scene_finish: unexpected status %s: %s",
              ul_status_str(st), msg);
    ULZ_CHECK(st == UL_OK || msg[0] != '\0', "uls_scene_finish failed without a message");
    if (st == UL_OK) ulz_scene_roundtrip(sc);
  }
  free(text);
  free(sc);
  return st;
}

ULZ_DEFINE_FUZZER(ulz_set_one)
