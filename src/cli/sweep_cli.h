/* undulab sweep/figure: the part of a sweep that talks to files, the terminal and MPI
 * (sweep_file.c), shared by `undulab sweep` and the figure command module (which
 * caches its sweeps as CSV files and reuses them through --resume).
 */
#ifndef UL_SWEEP_CLI_H
#define UL_SWEEP_CLI_H

#include <stddef.h>

#include "ul/sweep.h"

typedef struct ulCliSweepOpts {
  int threads;        /* per process; 0 = online processors */
  int resume;         /* 1: keep the rows already in the output file, run the rest */
  int quiet;          /* 1: no progress or summary on stderr */
  const char* label;  /* progress prefix, e.g. "undulab sweep" */
} ulCliSweepOpts;

typedef struct ulCliSweepStats {
  size_t total;       /* grid points */
  size_t resumed;     /* rows kept from the file */
  size_t computed;    /* points run now (all ranks) */
  size_t failed;      /* failed points among all rows written */
  double wall;        /* s, wall time of the run */
} ulCliSweepStats;

/* Runs the plan's grid into out_path (NULL: stdout, no resume). Under mpirun (MPI
 * started by ul_cli_mpi_begin) the grid is split across the ranks and rank 0 writes the
 * file. Returns an exit code (UL_EXIT_*); messages printed. Nullable: stats. */
int ul_cli_sweep_file(const char* cmd, const ulwPlan* plan, const char* out_path,
                      const ulCliSweepOpts* o, ulCliSweepStats* stats);

/* MPI, only under a launcher (OMPI/PMI environment): opens the MPI module (libul_mpi.so,
 * symbols global) and starts MPI. Returns UL_EXIT_OK (also outside a launcher: rank 0
 * of 1), or UL_EXIT_NUMERIC after printing why the module is missing or MPI did not
 * start. Call ul_cli_mpi_end before returning. */
int ul_cli_mpi_begin(const char* cmd, int* argc, char*** argv);
void ul_cli_mpi_end(void);
int ul_cli_mpi_rank(void); /* 0 without MPI */
int ul_cli_mpi_size(void); /* 1 without MPI */

#endif
