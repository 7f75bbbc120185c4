/* undulab sweep/figure: the part of a sweep that talks to files, the terminal and MPI,
 * shared by `undulab sweep` and `undulab figure` (which caches its sweeps as CSV files
 * and reuses them through --resume).
 */
#ifndef UL_SWEEP_CLI_H
#define UL_SWEEP_CLI_H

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

/* Runs the plan's grid into out_path (NULL: stdout, no resume). Under mpirun (when
 * built with MPI) the grid is split across the ranks and rank 0 writes the file.
 * Returns an exit code (UL_EXIT_*); messages printed. Nullable: stats. */
int ul_cli_sweep_file(const char* cmd, const ulwPlan* plan, const char* out_path,
                      const ulCliSweepOpts* o, ulCliSweepStats* stats);

/* MPI: rank and size of this process (0, 1 without MPI or outside mpirun). Call
 * ul_cli_mpi_begin first thing and ul_cli_mpi_end before returning. */
void ul_cli_mpi_begin(int* argc, char*** argv);
void ul_cli_mpi_end(void);
int ul_cli_mpi_rank(void);
int ul_cli_mpi_size(void);

/* Monotonic wall clock, s. */
double ul_cli_wall(void);

#endif
