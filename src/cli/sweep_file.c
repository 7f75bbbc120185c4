/* undulab sweep/figure: running a sweep into a CSV file or stdout, with progress and
 * --resume, serially, on threads, or across MPI ranks (sweep_cli.h). MPI comes from its
 * own module (libul_mpi.so, ul/sweep_mpi.h), opened only under a launcher.
 */
#include <errno.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include "cli.h"
#include "cli_util.h"
#include "outfile.h"
#include "sweep_cli.h"
#include "ul/engine.h"
#include "ul/sweep_mpi.h"

/* ---- MPI ----------------------------------------------------------------------------- */

static int g_rank = 0, g_size = 1;
static const ulwMpiOps* g_mpi = NULL; /* the module's table while MPI runs */

int ul_cli_mpi_begin(const char* cmd, int* argc, char*** argv) {
  /* Only under a launcher: a plain `undulab sweep` must not start an MPI runtime. */
  if (!getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMI_SIZE") && !getenv("PMIX_RANK")) {
    return UL_EXIT_OK;
  }
#ifdef UL_MODULE_MPI
  char err[1024] = "";
  void* h = ule_module_open(UL_MODULE_MPI, 1, err, sizeof err);
  const ulwMpiOps* ops = h ? ule_module_symbol(h, UL_MODULE_MPI, ULW_MPI_SYMBOL, err, sizeof err) : NULL;
  if (!ops) {
    ul_cli_error(cmd, "running under an MPI launcher, but MPI is not available: %s", err);
    return UL_EXIT_NUMERIC;
  }
  if (!ops->begin(argc, argv, &g_rank, &g_size)) {
    ul_cli_error(cmd, "running under an MPI launcher, but MPI_Init failed");
    return UL_EXIT_NUMERIC;
  }
  g_mpi = ops;
  return UL_EXIT_OK;
#else
  /* built without MPI: every process runs the whole grid, as a plain sweep would */
  (void)cmd;
  (void)argc;
  (void)argv;
  return UL_EXIT_OK;
#endif
}

void ul_cli_mpi_end(void) {
  if (g_mpi) g_mpi->end();
  g_mpi = NULL;
}

int ul_cli_mpi_rank(void) { return g_rank; }
int ul_cli_mpi_size(void) { return g_size; }

/* ---- progress with ETA ----------------------------------------------------------------- */

typedef struct Progress {
  const char* label;
  int enabled, tty, shown;
  size_t todo, done, failed;  /* points of this process */
  double start, last;
} Progress;

static void fmt_time(double s, char* out, size_t sz) {
  if (s < 0) s = 0;
  long t = (long)(s + 0.5);
  if (t >= 3600) {
    snprintf(out, sz, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    snprintf(out, sz, "%02ld:%02ld", t / 60, t % 60);
  }
}

static void progress_show(Progress* p, int force) {
  if (!p->enabled) return;
  double now = ul_cli_wall();
  double min_gap = p->tty ? 0.2 : 10.0;
  if (!force && now - p->last < min_gap) return;
  p->last = now;
  double el = now - p->start;
  char e1[32], e2[32];
  fmt_time(el, e1, sizeof e1);
  if (p->done > 0) {
    fmt_time(el / (double)p->done * (double)(p->todo - p->done), e2, sizeof e2);
  } else {
    snprintf(e2, sizeof e2, "?");
  }
  fprintf(stderr, "%s%s: %zu/%zu points (%zu failed), %s elapsed, ETA %s%s", p->tty ? "\r" : "",
          p->label, p->done, p->todo, p->failed, e1, e2, p->tty ? "   " : "\n");
  fflush(stderr);
  p->shown = p->tty;
}

static void progress_end(Progress* p) {
  if (p->shown) {
    fputs("\r\033[K", stderr);
    fflush(stderr);
    p->shown = 0;
  }
}

/* ---- running into a file ----------------------------------------------------------------- */

/* Where the rows go. The output file is the sweep's journal: rows are appended and flushed
 * as they finish (on rank 0, also the rows the other ranks send), so an interrupted or
 * killed sweep leaves every finished row on disk for --resume; a row that cannot be written
 * whole is cut off again (ftruncate), and at the end the file is rewritten in grid order
 * through a temporary file (ulw_rows_write) when the rows came out of order. */
typedef struct Sink {
  FILE* f;           /* the journal or stdout (NULL: rows only kept, or sent) */
  const char* name;  /* f's name for messages */
  off_t good;        /* journal: size after the last complete row (-1: not a regular file) */
  char** rows;       /* rank 0: every row by grid index (NULL: not kept) */
  const ulwPlan* plan;
  int send;          /* rank > 0 under MPI: rows go to rank 0 */
  int collect;       /* rank 0 under MPI: receive the others' rows */
  int ranks_done;    /* rank 0: ranks that sent their last row */
  int io_error, io_errno;
  Progress* prog;
} Sink;

static void sink_fail(Sink* s, int e) {
  if (!s->io_error) s->io_errno = e;
  s->io_error = 1;
}

/* One finished row: to the journal (flushed) and/or kept by index. */
static void sink_put(Sink* s, size_t idx, const char* row, int ok) {
  if (s->f && !s->io_error) {
    errno = 0;
    if (fputs(row, s->f) == EOF || fflush(s->f) != 0) {
      sink_fail(s, errno ? errno : EIO);
      clearerr(s->f);
      /* no half row under the final name: back to the last complete one */
      if (s->good >= 0 && ftruncate(fileno(s->f), s->good) == 0) fseeko(s->f, s->good, SEEK_SET);
    } else if (s->good >= 0) {
      s->good += (off_t)strlen(row);
    }
  }
  if (s->rows && !s->rows[idx]) {
    s->rows[idx] = strdup(row);
    if (!s->rows[idx]) sink_fail(s, ENOMEM);
  }
  s->prog->done++;
  if (!ok) s->prog->failed++;
}

/* Rank 0 under MPI: takes the rows the other ranks have sent (all of them, waiting for
 * each rank's last, if wait). */
static void sink_collect(Sink* s, int wait) {
  int col = 1 + s->plan->naxes;
  for (;;) {
    if (wait && s->ranks_done >= g_size - 1) return;
    size_t len = 0;
    char* text = g_mpi->recv(wait, &len);
    if (!text) {
      if (!wait) return;
      sink_fail(s, ENOMEM);
      continue;
    }
    size_t idx = 0;
    if (len == 0) {
      s->ranks_done++;
    } else if (ulw_csv_row_match(s->plan, text, &idx)) {
      char f[16];
      sink_put(s, idx, text, ulw_csv_field(text, col, f, sizeof f) && strcmp(f, "ok") == 0);
    }
    free(text);
  }
}

static int sink_row(const ulwPoint* pt, const char* row, void* user) {
  Sink* s = user;
  if (s->send) {
    g_mpi->send(row, strlen(row));
    s->prog->done++;
    if (pt->status != UL_OK) s->prog->failed++;
  } else {
    sink_put(s, pt->index, row, pt->status == UL_OK);
  }
  if (s->collect) sink_collect(s, 0);
  progress_show(s->prog, 0);
  /* stop at a row boundary: the rows so far are on disk */
  return s->io_error || ul_cli_interrupted() ? 1 : 0;
}

static size_t count_failed(const ulwPlan* plan, char* const* rows, size_t total) {
  int col = 1 + plan->naxes;
  size_t n = 0;
  char f[16];
  for (size_t i = 0; i < total; ++i) {
    if (rows[i] && ulw_csv_field(rows[i], col, f, sizeof f) && strcmp(f, "ok") != 0) ++n;
  }
  return n;
}

/* 1 if the file at path holds exactly header + the non-NULL rows in grid order (what
 * ulw_rows_write would write), so a resumed file needs no rewrite. */
static int file_matches(const char* path, const char* header, char* const* rows, size_t total) {
  FILE* f = fopen(path, "r");
  if (!f) return 0;
  int same = 1;
  for (size_t i = 0; same && i <= total; ++i) {
    const char* want = i == 0 ? header : rows[i - 1];
    if (!want) continue;
    for (const char* c = want; same && *c; ++c) same = fgetc(f) == (unsigned char)*c;
  }
  if (same) same = fgetc(f) == EOF;
  fclose(f);
  return same;
}

/* Rank 0 with --out: the journal, opened for appending after the rows kept by --resume
 * were rewritten clean (an interrupted last line dropped), or created with the header. */
static int open_journal(const char* cmd, const ulwPlan* plan, const char* out_path,
                        char* const* rows, size_t resumed, const char* header, Sink* s) {
  char err[UL_OUTFILE_PATH_MAX + 200] = "";
  FILE* f = NULL;
  if (resumed > 0) {
    if (!file_matches(out_path, header, rows, ulw_plan_total(plan)) &&
        ulw_rows_write(plan, out_path, rows, err, sizeof err) != UL_OK) {
      ul_cli_error(cmd, "%s", err);
      return errno == ENOSPC || errno == EIO || errno == EBADF ? UL_EXIT_NUMERIC : UL_EXIT_USAGE;
    }
    f = fopen(out_path, "a");
  } else {
    f = fopen(out_path, "w");
  }
  if (!f) {
    ul_cli_error(cmd, "%s: cannot create: %s", out_path, strerror(errno));
    return UL_EXIT_USAGE;
  }
  /* the size after the last complete row, to cut a half-written one off again (an "a"
     stream's position is only at the end after a seek) */
  struct stat st;
  s->good = fstat(fileno(f), &st) == 0 && S_ISREG(st.st_mode) && fseeko(f, 0, SEEK_END) == 0
                ? ftello(f)
                : -1;
  if (resumed == 0) {
    errno = 0;
    if (fputs(header, f) == EOF || fflush(f) != 0) {
      ul_cli_error(cmd, "%s: write error: %s", out_path, strerror(errno ? errno : EIO));
      fclose(f);
      if (s->good >= 0) remove(out_path); /* not even the header: no file */
      return UL_EXIT_NUMERIC;
    }
    if (s->good >= 0) s->good = (off_t)strlen(header);
  }
  s->f = f;
  s->name = out_path;
  return UL_EXIT_OK;
}

int ul_cli_sweep_file(const char* cmd, const ulwPlan* plan, const char* out_path,
                      const ulCliSweepOpts* o, ulCliSweepStats* stats) {
  size_t total = ulw_plan_total(plan);
  char err[UL_OUTFILE_PATH_MAX + 200] = "";
  int rc = UL_EXIT_OK;
  char** rows = NULL;
  size_t* todo = NULL;
  char* header = NULL;
  unsigned char* have = NULL;
  Sink sink;
  memset(&sink, 0, sizeof sink);
  sink.plan = plan;
  sink.good = -1;
  Progress prog;
  memset(&prog, 0, sizeof prog);
  double t0 = ul_cli_wall();
  size_t resumed = 0;
  if (total == SIZE_MAX || total > (size_t)UL_CLI_MAX_POINTS) {
    if (g_rank == 0) {
      ul_cli_error(cmd, "the grid has %s%zu points; the limit is %ld (split the sweep into "
                   "several --out files)", total == SIZE_MAX ? "more than " : "", total,
                   UL_CLI_MAX_POINTS);
    }
    return UL_EXIT_USAGE;
  }
  rows = calloc(total, sizeof *rows);
  todo = malloc(total * sizeof *todo);
  header = malloc(ULW_ROW_MAX);
  have = calloc(total, 1);
  ul_cli_signals_catch();
  if (!rows || !todo || !header || !have) {
    ul_cli_error(cmd, "out of memory (%zu points)", total);
    rc = UL_EXIT_NUMERIC;
    goto done;
  }
  if (ulw_csv_preamble(plan, header, ULW_ROW_MAX) != UL_OK ||
      ulw_csv_header(plan, header + strlen(header), ULW_ROW_MAX - strlen(header)) != UL_OK) {
    ul_cli_error(cmd, "too many columns for one CSV line");
    rc = UL_EXIT_USAGE;
    goto done;
  }

  /* Rank 0 reads what a previous run left (--resume) and tells the others. */
  {
    ulStatus st = UL_OK;
    if (g_rank == 0 && o->resume && out_path) {
      st = ulw_rows_load(plan, out_path, rows, err, sizeof err);
      if (st != UL_OK) ul_cli_error(cmd, "--resume: %s", err);
      for (size_t i = 0; i < total; ++i) have[i] = rows[i] != NULL;
    }
    if (g_mpi) {
      int s = (int)st;
      g_mpi->bcast(&s, sizeof s);
      st = (ulStatus)s;
      if (st == UL_OK) g_mpi->bcast(have, total);
    }
    if (st != UL_OK) {
      rc = ul_cli_exit_code(st);
      goto done;
    }
  }
  size_t ntodo_all = 0;
  for (size_t i = 0; i < total; ++i) {
    if (have[i]) {
      ++resumed;
    } else {
      /* the k-th missing point goes to rank k % size (cyclic: costs vary along axes) */
      if (ntodo_all % (size_t)g_size == (size_t)g_rank) todo[ntodo_all / (size_t)g_size] = i;
      ++ntodo_all;
    }
  }
  size_t ntodo = ntodo_all / (size_t)g_size + (ntodo_all % (size_t)g_size > (size_t)g_rank);

  /* Rank 0 writes: rows go to the journal (--out) as they finish, or to stdout as they
   * finish (serial; under MPI at the end, in grid order). The other ranks send theirs. */
  if (g_rank == 0) {
    if (out_path && ntodo_all == 0) {
      /* nothing to run: the file only needs its rows in grid order */
      if (!file_matches(out_path, header, rows, total) &&
          ulw_rows_write(plan, out_path, rows, err, sizeof err) != UL_OK) {
        ul_cli_error(cmd, "%s", err);
        rc = UL_EXIT_NUMERIC;
      }
      sink.rows = rows;
    } else if (out_path) {
      rc = open_journal(cmd, plan, out_path, rows, resumed, header, &sink);
      sink.rows = rows;
    } else if (g_size == 1) {
      sink.f = stdout;
      sink.name = "stdout";
      fputs(header, stdout);
    } else {
      sink.rows = rows;
    }
    sink.collect = g_size > 1;
  } else {
    sink.send = 1;
  }
  if (g_mpi && g_size > 1) rc = g_mpi->max(rc); /* a rank 0 that cannot write stops all */
  if (rc != UL_EXIT_OK) goto done;

  prog.label = o->label ? o->label : "undulab sweep";
  prog.enabled = !o->quiet && g_rank == 0;
  prog.tty = isatty(fileno(stderr));
  prog.todo = g_rank == 0 ? ntodo_all : ntodo; /* rank 0 counts the others' rows too */
  prog.start = prog.last = ul_cli_wall();
  sink.prog = &prog;

  {
    ulStatus st = UL_OK;
    if (!ul_cli_interrupted()) {
      st = ulw_run_list(plan, todo, ntodo, o->threads, sink_row, &sink, err, sizeof err);
    }
    if (sink.send) g_mpi->send("", 0);      /* this rank is done */
    if (sink.collect) sink_collect(&sink, 1); /* every rank's rows, until all are done */
    progress_end(&prog);
    const int sig = ul_cli_interrupted();
    if (sink.io_error) {
      ul_cli_error(cmd, "%s: %s: %s", sink.name ? sink.name : "sweep",
                   sink.io_errno == ENOMEM ? "out of memory" : "write error",
                   strerror(sink.io_errno));
      rc = UL_EXIT_NUMERIC;
    } else if (sig) {
      rc = g_rank == 0 ? ul_cli_interrupt_exit(cmd) : 128 + sig;
    } else if (st != UL_OK) {
      ul_cli_error(cmd, "%s", err);
      rc = UL_EXIT_NUMERIC;
    }
  }
  if (g_mpi && g_size > 1) rc = g_mpi->max(rc);

  /* The journal closed; the file in grid order, and stdout under MPI. */
  if (g_rank == 0) {
    if (sink.f && sink.f != stdout) {
      errno = 0;
      if (fclose(sink.f) != 0 && rc == UL_EXIT_OK) {
        ul_cli_error(cmd, "%s: write error: %s", out_path, strerror(errno ? errno : EIO));
        rc = UL_EXIT_NUMERIC;
      }
      sink.f = NULL;
    }
    const int reorder = g_size > 1 ? ntodo_all > 0 : resumed > 0 && ntodo > 0;
    if (rc == UL_EXIT_OK && out_path && reorder) {
      if (ulw_rows_write(plan, out_path, rows, err, sizeof err) != UL_OK) {
        ul_cli_error(cmd, "%s", err);
        rc = UL_EXIT_NUMERIC;
      }
    }
    if (rc == UL_EXIT_OK && !out_path && g_size > 1) {
      fputs(header, stdout);
      for (size_t i = 0; i < total; ++i) {
        if (rows[i]) fputs(rows[i], stdout);
      }
    }
    if (!out_path && rc == UL_EXIT_OK) rc = ul_cli_stdout_check(cmd);
  }
  if (g_mpi && g_size > 1) {
    int r0 = rc;
    g_mpi->bcast(&r0, sizeof r0);
    rc = r0;
  }

  {
    size_t failed = g_rank == 0 && (out_path || g_size > 1) ? count_failed(plan, rows, total)
                                                             : prog.failed;
    double wall = ul_cli_wall() - t0;
    if (stats) {
      stats->total = total;
      stats->resumed = resumed;
      stats->computed = ntodo_all;
      stats->failed = failed;
      stats->wall = wall;
    }
    if (!o->quiet && g_rank == 0 && rc == UL_EXIT_OK) {
      fprintf(stderr, "%s: %zu point%s (%zu run now, %zu resumed, %zu failed) in %.1f s%s%s\n",
              prog.label, total, total == 1 ? "" : "s", ntodo_all, resumed, failed, wall, out_path ? " -> " : "",
              out_path ? out_path : "");
    }
  }

done:
  if (sink.f && sink.f != stdout) fclose(sink.f);
  ul_cli_signals_restore();
  if (rows) ulw_rows_free(rows, total);
  free(rows);
  free(todo);
  free(header);
  free(have);
  return rc;
}
