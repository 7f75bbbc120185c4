/* undulab fuzzing: what the libFuzzer harnesses and their regression test share.
 *
 * Every harness is one function
 *     ulStatus ulf_<name>_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz)
 * that feeds the bytes through one parser of outside text, checks the parser's contract
 * (a status out of a known set, a message on failure, round trips where they exist) with
 * ULF_CHECK, and returns the parser's status and message. Built with UL_FUZZ_MAIN the file
 * also defines LLVMFuzzerTestOneInput around it (the libFuzzer binaries fuzz_<name>);
 * without it the same function is linked into test_fuzz_regress, which replays the saved
 * inputs of tests/fuzz/regress/ with the normal compiler (see tests/fuzz/README.md).
 *
 * ULF_CHECK prints the broken rule on file descriptor 2 and aborts, so that libFuzzer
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
void ulf_fail_(const char* file, int line, const char* cond, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5), noreturn))
#endif
    ;

#define ULF_CHECK(cond, ...)                                        \
  do {                                                              \
    if (!(cond)) ulf_fail_(__FILE__, __LINE__, #cond, __VA_ARGS__); \
  } while (0)

/* A NUL-terminated malloc'd copy of data (size bytes; embedded NULs kept). */
char* ulf_strndup(const uint8_t* data, size_t size);

/* 1 if data holds a NUL byte. */
int ulf_has_nul(const uint8_t* data, size_t size);

/* A read-only stream over the bytes (fmemopen on a private copy, NULs included);
 * close with ulf_mem_close. NULL only if out of memory. */
typedef struct ulfMem {
  FILE* f;
  char* buf;
} ulfMem;
FILE* ulf_mem_open(ulfMem* m, const uint8_t* data, size_t size);
void ulf_mem_close(ulfMem* m);

/* An anonymous in-memory file (memfd) holding the bytes, reachable by name as
 * /proc/self/fd/N for the readers that take a path (ulw_rows_load, ulr_png_load, the
 * figure presets): nothing is ever written to a disk, so nothing is left behind.
 * Returns the descriptor (close with ulf_memfd_close) and the path in path[64]. */
int ulf_memfd(const void* data, size_t size, char path[64]);
void ulf_memfd_close(int fd);

/* 1 if st is one of the statuses a parser of outside text may return for bad input
 * read from memory (UL_ERR_PARSE or UL_ERR_RANGE), or UL_OK. */
int ulf_input_status(ulStatus st);

/* Everything a run depends on, field by field (doubles bitwise), plus title, [expect],
 * [tolerance] and [bullet]. Prints the first difference on fd 2; 1 if equal. */
int ulf_scenes_equal(const ulsScene* a, const ulsScene* b);

/* A finished scene must write (uls_scene_write), load back from that text, finish, and
 * give an identical scene; a second write gives the same bytes. ULF_CHECK on failure. */
void ulf_scene_roundtrip(const ulsScene* sc);

/* Axis specs: 1 if "KEY=start:stop:count..." asks for more than ULF_MAX_COUNT values.
 * The sweep accepts up to 10^6 values per axis (and 16 axes) by design; building such
 * axes only costs seconds and memory, which a fuzzer would report as timeouts or
 * out-of-memory, so the harnesses skip them (tests/fuzz/README.md). */
#define ULF_MAX_COUNT 5000
int ulf_huge_range(const char* spec);

/* The harnesses (one per parser). */
ulStatus ulf_scene_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulf_set_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulf_vary_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulf_tolerance_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulf_resume_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulf_figure_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);
ulStatus ulf_png_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz);

#ifdef __cplusplus
}
#endif

/* libFuzzer entry point of one harness (only in the fuzz_<name> binaries). */
#ifdef UL_FUZZ_MAIN
#define ULF_DEFINE_FUZZER(one)                                        \
  int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);       \
  int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {      \
    char msg_[2048];                                                  \
    msg_[0] = '\0';                                                   \
    (void)one(data, size, msg_, sizeof msg_);                         \
    return 0;                                                         \
  }
#else
#define ULF_DEFINE_FUZZER(one)
#endif

#endif /* UL_FUZZ_COMMON_H */
