/* undulab fuzzing: what the libFuzzer harnesses and their regression test share.
 *
 * Every harness is one function
 *     ulStatus ulz_<name>_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz)
 * that feeds the bytes through one parser of outside text, checks the parser's contract
 * (a status out of a known set, a message on failure, round trips where they exist) with
 * ULZ_CHECK, and returns the parser's status and message. Built with UL_FUZZ_MAIN the file
 * also defines LLVMFuzzerTestOneInput around it (the libFuzzer binaries fuzz_<name>);
 * without it the same function is linked into test_fuzz_regress, which replays the saved
 * inputs of tests/fuzz/regress/ with the normal compiler (see tests/fuzz/README.md).
 *
 * ULZ_CHECK prints the broken rule on file descriptor 2 and aborts, so that libFuzzer
 * saves the input as a crash and the regression test fails loudly.
 */
#ifndef UL_FUZZ_COMMON_H
#define UL_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "ul/core.h"
#include "ul/scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Aborts with file:line, the condition and a printf-style explanation. */
void ulz_fail_(const char* file, int line, const char* cond, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5), noreturn))
#endif
    ;

#define ULZ_CHECK(cond, ...)                                        \
  do {                                                              \
    if (!(cond)) ulz_fail_(__FILE__, __LINE__, #cond, __VA_ARGS__); \
  } while (0)

/* A NUL-terminated malloc'd copy of data (size bytes; embedded NULs kept). */
char* ulz_strndup(const uint8_t* data, size_t size);

/* 1 if data holds a NUL byte. */
int ulz_has_nul(const uint8_t* data, size_t size);

/* A read-only stream over the bytes (fmemopen on a private copy, NULs included);
 * close with ulz_mem_close. NULL only if out of memory. */
typedef struct ulfMem {
  FILE* f;
  char* buf;
} ulfMem;
FILE* ulz_mem_open(ulfMem* m, const uint8_t* data, size_t size);
void ulz_mem_close(ulfMem* m);

/* An anonymous in-memory file (memfd) holding the bytes, reachable by name as
 * /proc/self/fd/N for the readers that take a path (ulw_rows_load, ulr_png_load, the
 * figure presets): nothing is ever written to a disk, so nothing is left behind.
 * Returns the descriptor (close with ulz_memfd_close) and the path in path[64]. */
int ulz_memfd(const void* data, size_t size, char path[64]);
void ulz_memfd_close(int fd);

/* 1 if st is one of the statuses a parser of outside text may return for bad input
 * read from memory (UL_ERR_PARSE or UL_ERR_RANGE), or UL_OK. */
int ulz_input_status(ulStatus st);

/* Everything a run depends on, field by field (doubles bitwise), plus title, [expect],
 * [tolerance] and [bullet]. Prints the first difference on fd 2; 1 if equal. */
int ulz_scenes_equal(const ulsScene* a, const ulsScene* b);

/* A finished scene must write (uls_scene_write), load back from that text, finish, and
 * give an identical scene; a second write gives the same bytes. ULZ_CHECK on failure. */
void ulz_scene_roundtrip(const ulsScene* sc);

/* Axis specs: 1 if "KEY=start:stop:count..." asks for more than ULZ_MAX_COUNT values.
 * The sweep accepts up to 10^6 values per axis (and 16 axes) by design; building such
 * axes only costs seconds and memory, which a fuzzer would report as timeouts or
 * out-of-memory, so the harnesses skip them (tests/fuzz/README.md). */
#define ULZ_MAX_COUNT 5000
int ulz_huge_range(const char* spec);

/* The harnesses (one per parser). */
ulStatus ulz_scene_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulz_set_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulz_vary_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulz_tolerance_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulz_resume_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulz_figure_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulz_png_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);

#ifdef __cplusplus
}
#endif

/* libFuzzer entry point of one harness (only in the fuzz_<name> binaries). */
#ifdef UL_FUZZ_MAIN
#define ULZ_DEFINE_FUZZER(one)                                        \
  int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);       \
  int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {      \
    char msg_[2048];                                                  \
    msg_[0] = '\0';                                                   \
    (void)one(data, size, msg_, sizeof msg_);                         \
    return 0;                                                         \
  }
#else
#define ULZ_DEFINE_FUZZER(one)
#endif

#endif /* UL_FUZZ_COMMON_H */
