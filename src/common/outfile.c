/* undulab: output files that are complete or absent (outfile.h). */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "outfile.h"

#include "ul/core.h" /* ul_fail */

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* 1 if path exists and is not a regular file (a device, FIFO or socket): written in
 * place, never replaced; -1 (errno EISDIR) if it is a folder; 0 otherwise. */
static int in_place(const char* path) {
  struct stat st;
  if (stat(path, &st) != 0 || S_ISREG(st.st_mode)) return 0;
  if (S_ISDIR(st.st_mode)) {
    errno = EISDIR;
    return -1;
  }
  return 1;
}

/* Creates "path.tmp.PID.N" exclusively; returns the descriptor or -1 (errno set). */
static int make_tmp(const char* path, char* tmp, size_t tmp_sz) {
  static unsigned long counter = 0; /* with the pid: unique among threads and processes */
  for (int attempt = 0; attempt < 100; ++attempt) {
    unsigned long n = __atomic_fetch_add(&counter, 1, __ATOMIC_RELAXED);
    if ((size_t)snprintf(tmp, tmp_sz, "%s.tmp.%ld.%lu", path, (long)getpid(), n) >= tmp_sz) {
      errno = ENAMETOOLONG;
      return -1;
    }
    int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

int ul_outfile_open(ulOutFile* o, const char* path, const char* mode, char* err, size_t err_sz) {
  memset(o, 0, sizeof *o);
  if (!path || !path[0] || strlen(path) >= sizeof o->path) {
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot create: %s", path ? path : "(null)",
            path && path[0] ? strerror(ENAMETOOLONG) : "empty file name");
    errno = path && path[0] ? ENAMETOOLONG : ENOENT;
    return -1;
  }
  snprintf(o->path, sizeof o->path, "%s", path);
  const int where = in_place(path);
  if (where < 0) {
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot create: %s", path, strerror(EISDIR));
    errno = EISDIR;
    return -1;
  }
  if (where > 0) {
    o->f = fopen(path, mode);
    if (!o->f) {
      int e = errno;
      ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot open: %s", path, strerror(e));
      errno = e;
      return -1;
    }
    return 0;
  }
  int fd = make_tmp(path, o->tmp, sizeof o->tmp);
  if (fd < 0) {
    int e = errno;
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot create: %s", path, strerror(e));
    o->tmp[0] = '\0';
    errno = e;
    return -1;
  }
  o->f = fdopen(fd, mode);
  if (!o->f) {
    int e = errno;
    close(fd);
    unlink(o->tmp);
    o->tmp[0] = '\0';
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot create: %s", path, strerror(e));
    errno = e;
    return -1;
  }
  return 0;
}

int ul_outfile_stream_error(FILE* f) {
  errno = 0;
  if (fflush(f) != 0) return errno ? errno : EIO;
  if (ferror(f)) return errno ? errno : EIO;
  return 0;
}

int ul_outfile_commit(ulOutFile* o, char* err, size_t err_sz) {
  if (!o->f) {
    ul_fail(UL_ERR_IO, err, err_sz, "%s: not open", o->path);
    ul_outfile_abort(o);
    return -1;
  }
  int e = ul_outfile_stream_error(o->f);
  if (fclose(o->f) != 0 && !e) e = errno ? errno : EIO;
  o->f = NULL;
  if (e) {
    ul_fail(UL_ERR_IO, err, err_sz, "%s: write error: %s", o->path, strerror(e));
    ul_outfile_abort(o);
    errno = e;
    return -1;
  }
  if (o->tmp[0] && ul_outfile_rename(o->tmp, o->path, err, err_sz) != 0) {
    o->tmp[0] = '\0';
    return -1;
  }
  o->tmp[0] = '\0';
  return 0;
}

void ul_outfile_abort(ulOutFile* o) {
  if (o->f) fclose(o->f);
  o->f = NULL;
  if (o->tmp[0]) unlink(o->tmp);
  o->tmp[0] = '\0';
}

int ul_outfile_tmpname(const char* path, char* tmp, size_t tmp_sz, char* err, size_t err_sz) {
  const int where = in_place(path);
  if (where < 0) {
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot create: %s", path, strerror(EISDIR));
    tmp[0] = '\0';
    errno = EISDIR;
    return -1;
  }
  char base[UL_OUTFILE_PATH_MAX];
  if (where > 0) {
    /* a device or FIFO: the writer gets a regular file in the temporary folder, copied
       into the target by ul_outfile_rename */
    const char* dir = getenv("TMPDIR");
    snprintf(base, sizeof base, "%s/undulab", dir && dir[0] ? dir : "/tmp");
  } else {
    snprintf(base, sizeof base, "%s", path);
  }
  int fd = make_tmp(base, tmp, tmp_sz);
  if (fd < 0) {
    int e = errno;
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot create: %s", path, strerror(e));
    tmp[0] = '\0';
    errno = e;
    return -1;
  }
  close(fd);
  return 0;
}

/* Copies the bytes of file src into the existing non-regular target path. 0 or errno. */
static int copy_into(const char* src, const char* path) {
  FILE* in = fopen(src, "rb");
  if (!in) return errno ? errno : EIO;
  FILE* out = fopen(path, "wb");
  if (!out) {
    int e = errno ? errno : EIO;
    fclose(in);
    return e;
  }
  char buf[65536];
  size_t n;
  int e = 0;
  while (!e && (n = fread(buf, 1, sizeof buf, in)) > 0) {
    if (fwrite(buf, 1, n, out) != n) e = errno ? errno : EIO;
  }
  if (!e && ferror(in)) e = EIO;
  if (!e) e = ul_outfile_stream_error(out);
  if (fclose(out) != 0 && !e) e = errno ? errno : EIO;
  fclose(in);
  return e;
}

int ul_outfile_rename(const char* tmp, const char* path, char* err, size_t err_sz) {
  if (strcmp(tmp, path) == 0) return 0;
  if (in_place(path) > 0) {
    int e = copy_into(tmp, path);
    unlink(tmp);
    if (e) {
      ul_fail(UL_ERR_IO, err, err_sz, "%s: write error: %s", path, strerror(e));
      errno = e;
      return -1;
    }
    return 0;
  }
  if (rename(tmp, path) != 0) {
    int e = errno;
    ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot rename the finished file into place: %s", path, strerror(e));
    unlink(tmp);
    errno = e;
    return -1;
  }
  return 0;
}
