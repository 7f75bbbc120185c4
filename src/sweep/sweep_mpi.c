/* The MPI transport of sweeps (ul/sweep_mpi.h): a module of its own, opened by
 * `undulab sweep` only under mpirun. Large buffers go in chunks of 2^30 bytes, so no
 * int-sized count limits the grid. */
#include <stdlib.h>
#include <string.h>

#include <mpi.h>

#include "ul/sweep_mpi.h"

#define CHUNK ((size_t)1 << 30)

static int g_started = 0; /* this module called MPI_Init */

static int begin(int* argc, char*** argv, int* rank, int* size) {
  int inited = 0;
  MPI_Initialized(&inited);
  if (!inited) {
    if (MPI_Init(argc, argv) != MPI_SUCCESS) return 0;
    g_started = 1;
  }
  MPI_Comm_rank(MPI_COMM_WORLD, rank);
  MPI_Comm_size(MPI_COMM_WORLD, size);
  return 1;
}

static void end(void) {
  if (g_started) {
    MPI_Finalize();
    g_started = 0;
  }
}

static void bcast(void* buf, size_t n) {
  for (size_t off = 0; off < n; off += CHUNK) {
    size_t m = n - off < CHUNK ? n - off : CHUNK;
    MPI_Bcast((char*)buf + off, (int)m, MPI_UNSIGNED_CHAR, 0, MPI_COMM_WORLD);
  }
}

static int max(int v) {
  int out = v;
  MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

static char* gather(const char* text, size_t n) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  long long mine = (long long)n;
  long long* lens = rank == 0 ? calloc((size_t)size, sizeof *lens) : NULL;
  long long dummy = 0;
  MPI_Gather(&mine, 1, MPI_LONG_LONG, lens ? lens : &dummy, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
  if (rank != 0) {
    for (size_t off = 0; off < n; off += CHUNK) {
      size_t m = n - off < CHUNK ? n - off : CHUNK;
      MPI_Send(text + off, (int)m, MPI_CHAR, 0, 7, MPI_COMM_WORLD);
    }
    return NULL;
  }
  /* point-to-point in rank order */
  size_t total = 0;
  for (int r = 1; lens && r < size; ++r) total += (size_t)lens[r];
  char* all = lens ? malloc(total + 1) : NULL;
  size_t at = 0;
  for (int r = 1; r < size; ++r) {
    size_t len = lens ? (size_t)lens[r] : 0;
    for (size_t off = 0; off < len; off += CHUNK) {
      size_t m = len - off < CHUNK ? len - off : CHUNK;
      char sink[1];
      MPI_Recv(all ? all + at + off : sink, all ? (int)m : 0, MPI_CHAR, r, 7, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
    }
    at += len;
  }
  if (all) all[at] = '\0';
  free(lens);
  return all;
}

#define TAG_ROW 8

static void send(const char* text, size_t n) {
  MPI_Send(n ? text : "", (int)n, MPI_CHAR, 0, TAG_ROW, MPI_COMM_WORLD);
}

static char* recv(int wait, size_t* len) {
  MPI_Status st;
  int flag = 1;
  *len = 0;
  if (wait) {
    MPI_Probe(MPI_ANY_SOURCE, TAG_ROW, MPI_COMM_WORLD, &st);
  } else {
    MPI_Iprobe(MPI_ANY_SOURCE, TAG_ROW, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return NULL;
  }
  int count = 0;
  MPI_Get_count(&st, MPI_CHAR, &count);
  char* buf = malloc((size_t)count + 1);
  char sink[1];
  MPI_Recv(buf ? buf : sink, buf ? count : 0, MPI_CHAR, st.MPI_SOURCE, TAG_ROW, MPI_COMM_WORLD,
           MPI_STATUS_IGNORE);
  if (!buf) return NULL; /* out of memory: the row is lost (the caller reports it) */
  buf[count] = '\0';
  *len = (size_t)count;
  return buf;
}

const ulwMpiOps ulw_mpi_ops = {begin, end, bcast, max, gather, send, recv};
