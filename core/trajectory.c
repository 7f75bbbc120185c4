/* Growable array of samples (owned by the trajectory). */
#include <stdlib.h>
#include <string.h>

#include "internal.h"

void ul_trajectory_init(ulTrajectory* tr, int nlink) {
  memset(tr, 0, sizeof *tr);
  tr->nlink = nlink;
}

ulStatus ul_trajectory_push(ulTrajectory* tr, const ulSample* s) {
  if (tr->count == tr->cap) {
    const size_t cap = tr->cap ? 2 * tr->cap : 256;
    ulSample* grown = (ulSample*)realloc(tr->samples, cap * sizeof *grown);
    if (!grown) return UL_ERR_NOMEM;
    tr->samples = grown;
    tr->cap = cap;
  }
  tr->samples[tr->count++] = *s;
  return UL_OK;
}

void ul_trajectory_destroy(ulTrajectory* tr) {
  free(tr->samples);
  const int n = tr->nlink;
  memset(tr, 0, sizeof *tr);
  tr->nlink = n;
}
