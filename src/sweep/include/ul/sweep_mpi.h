/* undulab sweeps across MPI ranks: the transport `mpirun -np K undulab sweep` needs,
 * in a module of its own (ul_mpi, libul_mpi.so) that the sweep command opens, with its symbols
 * global (Open MPI's own plug-ins need libmpi's), only when it runs under a launcher.
 * A plain `undulab sweep` never loads MPI. The module exports one table, ulw_mpi_ops.
 *
 * Library code: no printing, no exit. All calls are collective over MPI_COMM_WORLD
 * unless said otherwise.
 */
#ifndef UL_SWEEP_MPI_H
#define UL_SWEEP_MPI_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ulwMpiOps {
  /* Starts MPI (if not started) and returns 1 with this process's rank and the number
     of ranks; 0 if it cannot. Not collective before it succeeds. */
  int (*begin)(int* argc, char*** argv, int* rank, int* size);
  void (*end)(void);                  /* MPI_Finalize, if begin started MPI */
  void (*bcast)(void* buf, size_t n); /* n bytes from rank 0 to every rank */
  int (*max)(int v);                  /* the largest v over the ranks, on every rank */
  /* Every rank but 0 sends its n bytes of text; rank 0 gets them concatenated in rank
     order, NUL-terminated, in a malloc'd buffer (free it), others get NULL. NULL on rank
     0 too if memory runs out (the others' texts are still received and dropped). */
  char* (*gather)(const char* text, size_t n);
  /* Rows as they finish, not collective: a rank but 0 sends n bytes of text to rank 0
     (n == 0: this rank sends no more). */
  void (*send)(const char* text, size_t n);
  /* Rank 0: the next text any rank sent, malloc'd and NUL-terminated, its length in *len
     (0: that rank is done); waits for one if wait, else NULL when none has arrived. */
  char* (*recv)(int wait, size_t* len);
} ulwMpiOps;

/* The name of the table the module exports. */
#define ULW_MPI_SYMBOL "ulw_mpi_ops"

#ifdef __cplusplus
}
#endif

#endif /* UL_SWEEP_MPI_H */
