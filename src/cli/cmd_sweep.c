/* undulab sweep: runs a grid of scenes (the product of --vary axes over any scene
 * keys) with one or more engines on threads, or across MPI ranks under mpirun, and
 * writes one CSV row per point in grid order. --resume keeps the rows already in the
 * output file. The output does not depend on threads or ranks: a serial run, a
 * threaded run and an MPI run give the same bytes.
 *
 * Exit codes: 0 every point ran (failed points are rows with status=failed, and the
 * summary counts them), 2 bad usage or input, 3 internal failure (I/O, memory).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#ifdef UL_HAVE_MPI
#include <mpi.h>
#endif

#include "cli.h"
#include "cli_util.h"
#include "sweep_cli.h"
#include "ul/sweep.h"

#define CMD "sweep"

/* ---- MPI ----------------------------------------------------------------------------- */

static int g_rank = 0, g_size = 1, g_mpi = 0;

void ul_cli_mpi_begin(int* argc, char*** argv) {
#ifdef UL_HAVE_MPI
  /* Only under a launcher: a plain `undulab sweep` must not start an MPI runtime. */
  if (getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK")) {
    int inited = 0;
    MPI_Initialized(&inited);
    if (!inited && MPI_Init(argc, argv) == MPI_SUCCESS) g_mpi = 1;
    if (g_mpi) {
      MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
      MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    }
  }
#else
  (void)argc;
  (void)argv;
#endif
}

void ul_cli_mpi_end(void) {
#ifdef UL_HAVE_MPI
  if (g_mpi) {
    MPI_Finalize();
    g_mpi = 0;
  }
#endif
}

int ul_cli_mpi_rank(void) { return g_rank; }
int ul_cli_mpi_size(void) { return g_size; }

double ul_cli_wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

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
  if (ulw_csv_header(plan, header, ULW_ROW_MAX) != UL_OK) {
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
#ifdef UL_HAVE_MPI
    if (g_mpi) {
      int s = (int)st;
      MPI_Bcast(&s, 1, MPI_INT, 0, MPI_COMM_WORLD);
      st = (ulStatus)s;
      if (st == UL_OK) {
        for (size_t off = 0; off < total; off += 1u << 30) {
          size_t n = total - off < (1u << 30) ? total - off : (1u << 30);
          MPI_Bcast(have + off, (int)n, MPI_UNSIGNED_CHAR, 0, MPI_COMM_WORLD);
        }
      }
    }
#endif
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

#ifdef UL_HAVE_MPI
  /* MPI: every rank sends its rows to rank 0, which puts them in grid order. */
  if (g_mpi && g_size > 1) {
    int myrc = rc;
    MPI_Allreduce(&myrc, &rc, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rc == UL_EXIT_OK) {
      long long n = (long long)sink.gather_n;
      long long* lens = g_rank == 0 ? calloc((size_t)g_size, sizeof *lens) : NULL;
      MPI_Gather(&n, 1, MPI_LONG_LONG, lens, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
      /* point-to-point in rank order, so no int-sized displacement limits */
      if (g_rank == 0) {
        for (int r = 1; r < g_size; ++r) {
          char* buf = malloc((size_t)lens[r] + 1);
          if (!buf) {
            rc = UL_EXIT_NUMERIC;
            continue;
          }
          long long got = 0;
          while (got < lens[r]) {
            long long chunk = lens[r] - got > (1 << 30) ? (1 << 30) : lens[r] - got;
            MPI_Recv(buf + got, (int)chunk, MPI_CHAR, r, 7, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            got += chunk;
          }
          buf[lens[r]] = '\0';
          for (char* line = buf; *line;) {
            char* nl = strchr(line, '\n');
            size_t len = nl ? (size_t)(nl - line) + 1 : strlen(line);
            char save = line[len];
            line[len] = '\0';
            size_t idx = 0;
            if (ulw_csv_row_match(plan, line, &idx) && !rows[idx]) rows[idx] = strdup(line);
            line[len] = save;
            line += len;
          }
          free(buf);
        }
        free(lens);
      } else {
        long long sent = 0;
        while (sent < n) {
          long long chunk = n - sent > (1 << 30) ? (1 << 30) : n - sent;
          MPI_Send(sink.gather + sent, (int)chunk, MPI_CHAR, 0, 7, MPI_COMM_WORLD);
          sent += chunk;
        }
      }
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
      MPI_Bcast(&r0, 1, MPI_INT, 0, MPI_COMM_WORLD);
      rc = r0;
    }
  }
#endif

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
      fprintf(stderr, "%s: %zu points (%zu run now, %zu resumed, %zu failed) in %.1f s%s%s\n",
              prog.label, total, ntodo_all, resumed, failed, wall, out_path ? " -> " : "",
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

/* ---- the command ----------------------------------------------------------------------- */

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab sweep [SCENE] --vary KEY=SPEC... [--set section.key=value]...\n"
          "                     [--log] [--engines native,bullet] [--threads N]\n"
          "                     [--out FILE.csv] [--resume] [--quiet] [--count]\n"
          "       mpirun -np K undulab sweep ...   (split the grid across K processes)\n"
          "\n"
          "Runs the scene (default: the built-in base case) at every point of the grid\n"
          "spanned by the --vary axes and writes one CSV row per point, in grid order\n"
          "(the first --vary outermost, the last fastest).\n"
          "\n"
          "options:\n"
          "  --vary KEY=start:stop:count[:log|:lin]   count values from start to stop\n"
          "  --vary KEY=v1,v2,...                     a list (any text the key accepts;\n"
          "                           a per-joint list uses blanks: \"body.stiffness=1 2,4 8\")\n"
          "  --vary K1+K2=SPEC        set several keys to the same value (e.g.\n"
          "                           environment.mu_n+environment.c_n=0.14,3)\n"
          "                           KEY is any scene key (scenes/README.md); repeatable\n"
          "  --set section.key=value  fixed override of the scene, as for `undulab run`\n"
          "  --log                    ranges without :lin/:log are log-spaced\n"
          "  --engines LIST           native (default), bullet, or native,bullet\n"
          "  --threads N              worker threads (default: online processors; under\n"
          "                           MPI: 1 per process)\n"
          "  --out FILE.csv           write here (default: stdout)\n"
          "  --resume                 keep the rows already in --out, run only the rest;\n"
          "                           the file ends up as a fresh run would write it\n"
          "  --count                  print the number of grid points and exit\n"
          "  --bench-fig4             time the figure-4 study at 1 and 2 threads (= undulab\n"
          "                           figure fig4 --bench; takes --points, --set)\n"
          "  --quiet                  no progress (with ETA) or summary on stderr\n"
          "  -h, --help               this text\n"
          "\n"
          "CSV columns: index, one per --vary axis (its KEY text), status (ok/failed), then\n"
          "per engine E: E.status, E.speed [m/s], E.distance [m], E.lateral [m],\n"
          "E.duration [s], E.cycles, E.cot [J/(kg m)], E.cot_min [J/(kg m)], E.efficiency,\n"
          "E.power [W], E.energy_per_cycle [J], E.work [J], E.dissipated [J],\n"
          "E.diss_friction [J], E.diss_damping [J], E.delta_u [J], E.residual, E.mode,\n"
          "E.steps; last the message (why a point failed). Numbers use %%.17g; a point that\n"
          "fails is recorded and the sweep goes on. Threads and MPI ranks do not change\n"
          "a single byte of the output.\n"
          "\n"
          "exit codes: 0 the grid ran (see the summary for failed points), 2 bad usage or\n"
          "input, 3 internal failure (I/O, memory)\n");
}

static int sweep_main(int argc, char** argv) {
  ulCliSceneArgs sa;
  memset(&sa, 0, sizeof sa);
  const char* varies[ULW_MAX_AXES];
  int nvary = 0;
  const char* out_path = NULL;
  const char* engines = "native";
  int threads = -1, resume = 0, quiet = 0, log_default = 0, count_only = 0, options_done = 0;

  for (int i = 1; i < argc; ++i) {
    const char* arg = argv[i];
    const char* v = NULL;
    int rc = 0;
    if (!options_done && arg[0] == '-' && arg[1] != '\0') {
      if (strcmp(arg, "--") == 0) {
        options_done = 1;
        continue;
      }
      if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
        if (g_rank == 0) usage(stdout);
        return UL_EXIT_OK;
      }
      if (strcmp(arg, "--bench-fig4") == 0) {
        /* the figure-4 study timed at 1 and 2 threads: `undulab figure fig4 --bench` */
        char* fargv[2 + UL_CLI_MAX_SETS * 2 + 8];
        int fargc = 0;
        fargv[fargc++] = (char*)"figure";
        fargv[fargc++] = (char*)"fig4";
        fargv[fargc++] = (char*)"--bench";
        for (int k = 1; k < argc && fargc < (int)(sizeof fargv / sizeof fargv[0]) - 1; ++k) {
          if (k != i) fargv[fargc++] = argv[k];
        }
        fargv[fargc] = NULL;
        return ul_cmd_figure(fargc, fargv);
      }
      if (strcmp(arg, "--resume") == 0) {
        resume = 1;
        continue;
      }
      if (strcmp(arg, "--quiet") == 0) {
        quiet = 1;
        continue;
      }
      if (strcmp(arg, "--log") == 0) {
        log_default = 1;
        continue;
      }
      if (strcmp(arg, "--count") == 0) {
        count_only = 1;
        continue;
      }
      if ((rc = ul_cli_scene_option(CMD, &sa, argc, argv, &i)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--vary", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        if (nvary == ULW_MAX_AXES) {
          ul_cli_error(CMD, "at most %d --vary axes", ULW_MAX_AXES);
          return UL_EXIT_USAGE;
        }
        varies[nvary++] = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--out", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        out_path = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--engines", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        engines = v;
        continue;
      }
      if ((rc = ul_cli_option_value(CMD, argc, argv, &i, "--threads", &v)) != 0) {
        if (rc < 0) return UL_EXIT_USAGE;
        char* end = NULL;
        long t = strtol(v, &end, 10);
        if (end == v || *end != '\0' || t < 0 || t > 1024) {
          ul_cli_error(CMD, "--threads: expected an integer 0..1024 (0 = all processors), got '%s'",
                       v);
          return UL_EXIT_USAGE;
        }
        threads = (int)t;
        continue;
      }
      ul_cli_error(CMD, "unknown option '%s' (try 'undulab sweep --help')", arg);
      return UL_EXIT_USAGE;
    }
    if (ul_cli_scene_path(CMD, &sa, arg) < 0) return UL_EXIT_USAGE;
  }
  if (resume && !out_path) {
    ul_cli_error(CMD, "--resume needs --out FILE.csv");
    return UL_EXIT_USAGE;
  }
  if (threads < 0) threads = g_size > 1 ? 1 : 0;

  /* The base scene: file + --set, not finished (each point finishes its own copy). */
  ulsScene* base = malloc(sizeof *base);
  ulwPlan* plan = malloc(sizeof *plan);
  int rc = UL_EXIT_OK;
  char err[1024] = "";
  if (!base || !plan) {
    free(base);
    free(plan);
    ul_cli_error(CMD, "out of memory");
    return UL_EXIT_NUMERIC;
  }
  ulStatus st = uls_scene_load(sa.path, base, err, sizeof err);
  for (int k = 0; st == UL_OK && k < sa.nsets; ++k) st = uls_scene_set(base, sa.sets[k], err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    free(base);
    free(plan);
    return ul_cli_exit_code(st);
  }
  ulw_plan_init(plan, base);
  free(base);
  for (int k = 0; st == UL_OK && k < nvary; ++k) {
    st = ulw_plan_add_axis(plan, varies[k], log_default, err, sizeof err);
  }
  if (st == UL_OK) st = ulw_plan_engines(plan, engines, err, sizeof err);
  if (st == UL_OK) st = ulw_plan_check(plan, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    rc = st == UL_ERR_NOMEM ? UL_EXIT_NUMERIC : UL_EXIT_USAGE;
    goto done;
  }
  if (count_only) {
    if (g_rank == 0) printf("%zu\n", ulw_plan_total(plan));
    goto done;
  }
  {
    ulCliSweepOpts o = {threads, resume, quiet, "undulab sweep"};
    rc = ul_cli_sweep_file(CMD, plan, out_path, &o, NULL);
  }
done:
  ulw_plan_destroy(plan);
  free(plan);
  return rc;
}

int ul_cmd_sweep(int argc, char** argv) {
  ul_cli_mpi_begin(&argc, &argv);
  int rc = sweep_main(argc, argv);
  ul_cli_mpi_end();
  return rc;
}
