/* undulab: output files that are complete or absent (internal; not installed).
 *
 * One helper for every program and library that writes a file (the CLI's trajectory,
 * report and sweep files, the sweep and optimiser libraries' CSVs, the renderer's PNGs
 * and MP4s, the figure library's plots): the bytes go to a temporary file in the target's
 * folder ("PATH.tmp.PID.N", created with O_EXCL, mode 0666 & ~umask), which is flushed,
 * checked for write errors and closed, and renamed over PATH only when complete. After a
 * failure (full disk, closed descriptor, an interrupt) the temporary file is removed and
 * PATH is untouched, so PATH never holds half a file.
 *
 * A target that exists and is not a regular file (/dev/full, /dev/stdout, a FIFO) is
 * written in place: it cannot be replaced by a rename, and must not be.
 *
 * The source is compiled into each library that writes files, with hidden visibility, so
 * no library exports it and none depends on another for it. Messages name PATH (never
 * the temporary name) and say why: "PATH: cannot create: No such file or directory",
 * "PATH: write error: No space left on device".
 */
#ifndef UL_OUTFILE_H
#define UL_OUTFILE_H

#include <stddef.h>
#include <stdio.h>

#if defined(__GNUC__)
#define UL_OUTFILE_API __attribute__((visibility("hidden")))
#else
#define UL_OUTFILE_API
#endif

#define UL_OUTFILE_PATH_MAX 4096

typedef struct ulOutFile {
  FILE* f;                          /* write here between open and commit/abort */
  char path[UL_OUTFILE_PATH_MAX];   /* the final name */
  char tmp[UL_OUTFILE_PATH_MAX + 48]; /* the temporary name; "" when written in place */
} ulOutFile;

/* Creates the temporary file next to path and opens it as o->f (mode "w" or "wb").
 * 0, or -1 with "PATH: cannot create: reason" in err (errno kept). */
UL_OUTFILE_API int ul_outfile_open(ulOutFile* o, const char* path, const char* mode, char* err,
                                   size_t err_sz);

/* Flushes, checks for write errors, closes and renames the file into place. 0, or -1
 * with "PATH: write error: reason" in err, the temporary file removed. o->f is NULL
 * afterwards either way. */
UL_OUTFILE_API int ul_outfile_commit(ulOutFile* o, char* err, size_t err_sz);

/* Closes and removes the temporary file (PATH untouched). Safe after commit and on a
 * zeroed ulOutFile. */
UL_OUTFILE_API void ul_outfile_abort(ulOutFile* o);

/* For writers that open the file by name themselves (PLplot, FFmpeg): creates an empty
 * temporary file next to path and puts its name in tmp (tmp_sz >= strlen(path) + 48);
 * when path exists and is not a regular file, the temporary file is made in $TMPDIR (or
 * /tmp) instead and ul_outfile_rename copies it into path. 0, or -1 with
 * "PATH: cannot create: reason" in err. */
UL_OUTFILE_API int ul_outfile_tmpname(const char* path, char* tmp, size_t tmp_sz, char* err,
                                      size_t err_sz);

/* Renames the finished tmp (from ul_outfile_tmpname) over path (a target that is not a
 * regular file: copies tmp into it). 0, or -1 with a message; tmp is gone either way. */
UL_OUTFILE_API int ul_outfile_rename(const char* tmp, const char* path, char* err, size_t err_sz);

/* Flushes f and reports whether any write to it failed: 0 ok, else the errno of the
 * failure (EIO if unknown). For streams that are not files of this module (stdout). */
UL_OUTFILE_API int ul_outfile_stream_error(FILE* f);

#endif
