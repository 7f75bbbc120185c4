/* undulab sweep/figure: running a sweep into a CSV file or stdout, with progress and
 * --resume, serially, on threads, or across MPI ranks (sweep_cli.h). MPI comes from its
 * own module (libul_mpi.so, ul/sweep_mpi.h), opened only under a launcher.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_util.h"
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

typedef struct Sink {
  FILE* f;          /* rows are appended here as they come (NULL under MPI) */
  char** rows;      /* every row by grid index (kept for the final ordered rewrite) */
  char* gather;     /* MPI: this rank's rows, concatenated */
  size_t gather_n, gather_cap;
  int io_error;
  Progress* prog;
} Sink;

static int sink_row(const ulwPoint* pt, const char* row, void* user) {
  Sink* s = user;
  if (s->f) {
    if (fputs(row, s->f) == EOF || fflush(s->f) != 0) {
      s->io_error = 1;
      return 1;
    }
  }
  if (s->rows) {
    s->rows[pt->index] = strdup(row);
    if (!s->rows[pt->index]) {
      s->io_error = 1;
      return 1;
    }
  }
  if (!s->f && !s->rows) {
    size_t n = strlen(row);
    if (s->gather_n + n + 1 > s->gather_cap) {
      size_t cap = s->gather_cap ? s->gather_cap * 2 : 65536;
      while (cap < s->gather_n + n + 1) cap *= 2;
      char* g = realloc(s->gather, cap);
      if (!g) {
        s->io_error = 1;
        return 1;
      }
      s->gather = g;
      s->gather_cap = cap;
    }
    memcpy(s->gather + s->gather_n, row, n + 1);
    s->gather_n += n;
  }
  s->prog->done++;
  if (pt->status != UL_OK) s->prog->failed++;
  progress_show(s->prog, 0);
  return 0;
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

int ul_cli_sweep_file(const char* cmd, const ulwPlan* plan, const char* out_path,
                      const ulCliSweepOpts* o, ulCliSweepStats* stats) {
  size_t total = ulw_plan_total(plan);
  char err[1024] = "";
  int rc = UL_EXIT_OK;
  char** rows = calloc(total, sizeof *rows);
  size_t* todo = malloc(total * sizeof *todo);
  char* header = malloc(ULW_ROW_MAX);
  unsigned char* have = calloc(total, 1);
  FILE* f = NULL;
  Sink sink;
  memset(&sink, 0, sizeof sink);
  Progress prog;
  memset(&prog, 0, sizeof prog);
  double t0 = ul_cli_wall();
  size_t resumed = 0;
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

  /* Serial / threaded: rows go to the file as they come, in grid order of the points
   * still missing; a resumed file is first rewritten clean (an interrupted last line
   * dropped) and at the end rewritten in grid order. */
  if (g_size == 1) {
    if (out_path) {
      if (resumed > 0) {
        if (ulw_rows_write(plan, out_path, rows, err, sizeof err) != UL_OK) {
          ul_cli_error(cmd, "%s", err);
          rc = UL_EXIT_NUMERIC;
          goto done;
        }
        f = fopen(out_path, "a");
      } else {
        f = fopen(out_path, "w");
        if (f && fputs(header, f) == EOF) {
          fclose(f);
          f = NULL;
        }
      }
      if (!f) {
        ul_cli_error(cmd, "%s: %s", out_path, strerror(errno));
        rc = UL_EXIT_USAGE;
        goto done;
      }
      sink.rows = rows;
    } else {
      f = stdout;
      fputs(header, f);
    }
    sink.f = f;
  } else if (g_rank == 0) {
    sink.rows = rows; /* rank 0 keeps its own rows by index */
  }

  prog.label = o->label ? o->label : "undulab sweep";
  prog.enabled = !o->quiet && g_rank == 0;
  prog.tty = isatty(fileno(stderr));
  prog.todo = ntodo;
  prog.start = prog.last = ul_cli_wall();
  sink.prog = &prog;

  {
    ulStatus st = ulw_run_list(plan, todo, ntodo, o->threads, sink_row, &sink, err, sizeof err);
    progress_end(&prog);
    if (sink.io_error) {
      ul_cli_error(cmd, "%s: write error or out of memory", out_path ? out_path : "stdout");
      rc = UL_EXIT_NUMERIC;
    } else if (st != UL_OK) {
      ul_cli_error(cmd, "%s", err);
      rc = UL_EXIT_NUMERIC;
    }
  }

  /* MPI: every rank sends its rows to rank 0, which puts them in grid order. */
  if (g_mpi && g_size > 1) {
    rc = g_mpi->max(rc);
    if (rc == UL_EXIT_OK) {
      char* all = g_mpi->gather(sink.gather ? sink.gather : "", sink.gather_n);
      if (g_rank == 0 && !all) rc = UL_EXIT_NUMERIC;
      for (char* line = all; line && *line;) {
        char* nl = strchr(line, '\n');
        size_t len = nl ? (size_t)(nl - line) + 1 : strlen(line);
        char save = line[len];
        line[len] = '\0';
        size_t idx = 0;
        if (ulw_csv_row_match(plan, line, &idx) && !rows[idx]) rows[idx] = strdup(line);
        line[len] = save;
        line += len;
      }
      free(all);
      if (g_rank == 0 && rc == UL_EXIT_OK) {
        if (out_path) {
          if (ulw_rows_write(plan, out_path, rows, err, sizeof err) != UL_OK) {
            ul_cli_error(cmd, "%s", err);
            rc = UL_EXIT_NUMERIC;
          }
        } else {
          fputs(header, stdout);
          for (size_t i = 0; i < total; ++i) {
            if (rows[i]) fputs(rows[i], stdout);
          }
        }
      }
      int r0 = rc;
      g_mpi->bcast(&r0, sizeof r0);
      rc = r0;
    }
  }

  /* Serial: a resumed file gets its rows back in grid order. */
  if (g_size == 1 && out_path && f) {
    if (fclose(f) != 0 && rc == UL_EXIT_OK) {
      ul_cli_error(cmd, "%s: write error", out_path);
      rc = UL_EXIT_NUMERIC;
    }
    f = NULL;
    if (rc == UL_EXIT_OK && resumed > 0 && ntodo > 0) {
      if (ulw_rows_write(plan, out_path, rows, err, sizeof err) != UL_OK) {
        ul_cli_error(cmd, "%s", err);
        rc = UL_EXIT_NUMERIC;
      }
    }
  } else if (f == stdout) {
    fflush(stdout);
    f = NULL;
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
  if (f && f != stdout) fclose(f);
  if (rows) ulw_rows_free(rows, total);
  free(rows);
  free(todo);
  free(header);
  free(have);
  free(sink.gather);
  return rc;
}

