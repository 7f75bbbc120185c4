/* undulab render: a pool of PNG encoder threads. Encoding a 1280x720 PNG costs
 * several times more than drawing it, so the drawing thread hands finished
 * images to workers through a bounded queue and goes on with the next frame.
 * Workers only call ulr_png_save (no OpenGL). After the first failed write the
 * pool writes nothing more and reports that error. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

typedef struct Job {
  char* path;    /* owned */
  ulrImage im;   /* owned */
} Job;

struct ulrPngPool {
  pthread_mutex_t mu;
  pthread_cond_t not_empty;  /* a job was queued, or stop was set */
  pthread_cond_t not_full;   /* a queue slot became free */
  pthread_cond_t idle;       /* queue empty and no worker busy */
  Job* ring;                 /* queue of cap jobs */
  int cap, head, count;
  int busy;                  /* jobs being written */
  int stop;
  int level;                 /* zlib level */
  ulrText* text;             /* text chunks of every image (owned copies) */
  int ntext;
  ulStatus status;           /* first error, UL_OK if none */
  char msg[512];
  pthread_t* threads;
  int nthreads;              /* threads started */
};

static void job_free(Job* j) {
  free(j->path);
  j->path = NULL;
  ulr_image_destroy(&j->im);
}

static void* worker(void* arg) {
  ulrPngPool* p = arg;
  for (;;) {
    pthread_mutex_lock(&p->mu);
    while (p->count == 0 && !p->stop) {
      pthread_cond_wait(&p->not_empty, &p->mu);
    }
    if (p->count == 0) { /* stop, and nothing left to write */
      pthread_mutex_unlock(&p->mu);
      return NULL;
    }
    Job job = p->ring[p->head];
    p->head = (p->head + 1) % p->cap;
    p->count--;
    p->busy++;
    int skip = (p->status != UL_OK);
    pthread_cond_signal(&p->not_full);
    pthread_mutex_unlock(&p->mu);

    char msg[512] = "";
    ulStatus s = skip ? UL_OK : ulr_png_save_text(job.path, &job.im, p->level, p->text, p->ntext, msg, sizeof msg);
    job_free(&job);

    pthread_mutex_lock(&p->mu);
    if (s != UL_OK && p->status == UL_OK) {
      p->status = s;
      memcpy(p->msg, msg, sizeof p->msg);
    }
    p->busy--;
    if (p->count == 0 && p->busy == 0) {
      pthread_cond_broadcast(&p->idle);
    }
    pthread_mutex_unlock(&p->mu);
  }
}

static void free_text(ulrText* t, int n) {
  for (int i = 0; t && i < n; ++i) {
    free((char*)t[i].key);
    free((char*)t[i].value);
  }
  free(t);
}

static char* copy_str(const char* s) {
  size_t n = strlen(s ? s : "") + 1;
  char* d = malloc(n);
  if (d) memcpy(d, s ? s : "", n);
  return d;
}

ulStatus ulr_png_pool_set_text(ulrPngPool* p, const ulrText* text, int n, char* err, size_t err_sz) {
  if (!p || n < 0 || (n > 0 && !text)) {
    ulr_set_err(err, err_sz, "ulr_png_pool_set_text: bad arguments");
    return UL_ERR_ARG;
  }
  ulrText* t = n ? calloc((size_t)n, sizeof *t) : NULL;
  if (n && !t) {
    ulr_set_err(err, err_sz, "out of memory");
    return UL_ERR_NOMEM;
  }
  for (int i = 0; i < n; ++i) {
    t[i].key = copy_str(text[i].key);
    t[i].value = copy_str(text[i].value);
    if (!t[i].key || !t[i].value) {
      free_text(t, n);
      ulr_set_err(err, err_sz, "out of memory");
      return UL_ERR_NOMEM;
    }
  }
  pthread_mutex_lock(&p->mu);
  /* no worker reads the old texts while the queue is drained first */
  while (p->count > 0 || p->busy > 0) pthread_cond_wait(&p->idle, &p->mu);
  free_text(p->text, p->ntext);
  p->text = t;
  p->ntext = n;
  pthread_mutex_unlock(&p->mu);
  return UL_OK;
}

ulrPngPool* ulr_png_pool_make(int threads, int queue, int level, char* err, size_t err_sz) {
  if (!ulr_have_png()) {
    ulr_set_err(err, err_sz, "built without libpng: PNG output is not available");
    return NULL;
  }
  if (threads < 1 || threads > 64 || queue < 1) {
    ulr_set_err(err, err_sz, "PNG pool: need 1..64 threads and a queue >= 1 (got %d, %d)",
                threads, queue);
    return NULL;
  }
  ulrPngPool* p = calloc(1, sizeof *p);
  if (!p) {
    ulr_set_err(err, err_sz, "out of memory");
    return NULL;
  }
  p->ring = calloc((size_t)queue, sizeof *p->ring);
  p->threads = calloc((size_t)threads, sizeof *p->threads);
  if (!p->ring || !p->threads) {
    free(p->ring);
    free(p->threads);
    free(p);
    ulr_set_err(err, err_sz, "out of memory");
    return NULL;
  }
  p->cap = queue;
  p->level = level;
  p->status = UL_OK;
  pthread_mutex_init(&p->mu, NULL);
  pthread_cond_init(&p->not_empty, NULL);
  pthread_cond_init(&p->not_full, NULL);
  pthread_cond_init(&p->idle, NULL);
  for (int i = 0; i < threads; ++i) {
    if (pthread_create(&p->threads[i], NULL, worker, p) != 0) {
      ulr_png_pool_free(p);
      ulr_set_err(err, err_sz, "PNG pool: cannot start thread %d of %d", i + 1, threads);
      return NULL;
    }
    p->nthreads++;
  }
  return p;
}

ulStatus ulr_png_pool_submit(ulrPngPool* p, const char* path, ulrImage* im, char* err,
                             size_t err_sz) {
  Job job = {NULL, *im};
  im->data = NULL;
  im->width = im->height = 0;
  if (!p || !path || !job.im.data) {
    ulr_image_destroy(&job.im);
    ulr_set_err(err, err_sz, "ulr_png_pool_submit: NULL pool, path or image");
    return UL_ERR_ARG;
  }
  size_t n = strlen(path) + 1;
  job.path = malloc(n);
  if (!job.path) {
    ulr_image_destroy(&job.im);
    ulr_set_err(err, err_sz, "out of memory");
    return UL_ERR_NOMEM;
  }
  memcpy(job.path, path, n);

  pthread_mutex_lock(&p->mu);
  while (p->count == p->cap && p->status == UL_OK) {
    pthread_cond_wait(&p->not_full, &p->mu);
  }
  if (p->status != UL_OK) {
    ulStatus s = p->status;
    ulr_set_err(err, err_sz, "%s", p->msg);
    pthread_mutex_unlock(&p->mu);
    job_free(&job);
    return s;
  }
  p->ring[(p->head + p->count) % p->cap] = job;
  p->count++;
  pthread_cond_signal(&p->not_empty);
  pthread_mutex_unlock(&p->mu);
  return UL_OK;
}

ulStatus ulr_png_pool_wait(ulrPngPool* p, char* err, size_t err_sz) {
  pthread_mutex_lock(&p->mu);
  while (p->count > 0 || p->busy > 0) {
    pthread_cond_wait(&p->idle, &p->mu);
  }
  ulStatus s = p->status;
  if (s != UL_OK) {
    ulr_set_err(err, err_sz, "%s", p->msg);
  }
  pthread_mutex_unlock(&p->mu);
  return s;
}

void ulr_png_pool_free(ulrPngPool* p) {
  if (!p) {
    return;
  }
  pthread_mutex_lock(&p->mu);
  p->stop = 1;
  pthread_cond_broadcast(&p->not_empty);
  pthread_mutex_unlock(&p->mu);
  for (int i = 0; i < p->nthreads; ++i) {
    pthread_join(p->threads[i], NULL);
  }
  for (int i = 0; i < p->count; ++i) { /* only if no thread ever started */
    job_free(&p->ring[(p->head + i) % p->cap]);
  }
  pthread_cond_destroy(&p->idle);
  pthread_cond_destroy(&p->not_full);
  pthread_cond_destroy(&p->not_empty);
  pthread_mutex_destroy(&p->mu);
  free(p->threads);
  free(p->ring);
  free_text(p->text, p->ntext);
  free(p);
}
