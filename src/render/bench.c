/* The renderer's benchmark (ul/render.h, ulr_bench): frames per second of drawing,
 * of drawing + PNG encoding (on the drawing thread and on the encoder pool) and the
 * time of a whole H.264 video, on a trajectory the caller provides. Files go to a
 * directory the caller names and are removed. */
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "ul/render.h"

static double wall_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void frame_path(char* buf, size_t n, const char* dir, long i) {
  snprintf(buf, n, "%s/frame_%06ld.png", dir, i);
}

/* Draws frame i (following camera, trails from the first sample) into im. */
static ulStatus draw(ulrContext* ctx, const ulrBody* body, const ulrStyle* style, int w, int h,
                     size_t i, ulrImage* im, char* err, size_t err_sz) {
  const ulTrajectory* tr = body->traj;
  const double t = tr->samples[i].t;
  ulrView v;
  ulr_view_follow(w, h, body, t, &v);
  ulStatus st = ulr_draw_frame(ctx, &v, style, body, 1, tr->samples[0].t, t, err, err_sz);
  if (st == UL_OK && !im->data) st = ulr_image_init(im, w, h);
  if (st == UL_OK) st = ulr_context_read(ctx, im, err, err_sz);
  return st;
}

ulStatus ulr_bench(const ulrBody* body, const ulrStyle* style, int width, int height, int fps,
                   int threads, const char* dir, ulrBench* out, char* err, size_t err_sz) {
  memset(out, 0, sizeof *out);
  out->video = -1.0;
  if (!body || !body->traj || body->traj->count == 0 || !dir) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "ulr_bench: no trajectory or directory");
  }
  ulrContext* ctx = ulr_context_make(width, height, 1, err, err_sz);
  if (!ctx) return UL_ERR_BACKEND;
  ulrImage im = {0, 0, NULL};
  ulrPngPool* pool = NULL;
  ulrVideo* video = NULL;
  ulStatus st = UL_OK;
  const long nframes = (long)body->traj->count;
  const long npng = nframes < 240 ? nframes : 240;
  char path[4096];
  out->frames = nframes;
  out->png_frames = npng;

  /* 1. drawing (and reading back) only; pass 0 warms up */
  for (int pass = 0; pass < 2 && st == UL_OK; ++pass) {
    const long n = pass ? nframes : (nframes < 10 ? nframes : 10);
    const double a = wall_now();
    for (long i = 0; i < n && st == UL_OK; ++i) {
      st = draw(ctx, body, style, width, height, (size_t)i, &im, err, err_sz);
    }
    out->draw = wall_now() - a;
  }
  /* 2. drawing + PNG encoding on the drawing thread */
  double a = wall_now();
  for (long i = 0; i < npng && st == UL_OK; ++i) {
    frame_path(path, sizeof path, dir, i);
    st = draw(ctx, body, style, width, height, (size_t)i, &im, err, err_sz);
    if (st == UL_OK) st = ulr_png_save(path, &im, 3, err, err_sz);
  }
  out->png_inline = wall_now() - a;
  for (long i = 0; i < npng; ++i) {
    struct stat s;
    frame_path(path, sizeof path, dir, i);
    if (stat(path, &s) == 0) out->png_bytes += (long)s.st_size;
    unlink(path);
  }
  /* 3. drawing + PNG encoding by the pool (what `undulab render --frames` does) */
  if (st == UL_OK) {
    a = wall_now();
    pool = ulr_png_pool_make(threads, 2 * threads, 3, err, err_sz);
    if (!pool) st = UL_ERR_BACKEND;
    for (long i = 0; i < npng && st == UL_OK; ++i) {
      frame_path(path, sizeof path, dir, i);
      st = draw(ctx, body, style, width, height, (size_t)i, &im, err, err_sz);
      if (st == UL_OK) st = ulr_png_pool_submit(pool, path, &im, err, err_sz); /* takes im's pixels */
    }
    if (st == UL_OK) st = ulr_png_pool_wait(pool, err, err_sz);
    out->png_pool = wall_now() - a;
    ulr_png_pool_free(pool);
    for (long i = 0; i < npng; ++i) {
      frame_path(path, sizeof path, dir, i);
      unlink(path);
    }
  }
  /* 4. the whole video */
  if (st == UL_OK && ulr_have_video() && width % 2 == 0 && height % 2 == 0) {
    snprintf(path, sizeof path, "%s/bench.mp4", dir);
    a = wall_now();
    video = ulr_video_make(path, width, height, fps, 0, err, err_sz);
    if (!video) st = UL_ERR_BACKEND;
    for (long i = 0; i < nframes && st == UL_OK; ++i) {
      st = draw(ctx, body, style, width, height, (size_t)i, &im, err, err_sz);
      if (st == UL_OK) st = ulr_video_write(video, &im, err, err_sz);
    }
    if (st == UL_OK) st = ulr_video_finish(video, err, err_sz);
    out->video = wall_now() - a;
    ulr_video_free(video);
    struct stat s;
    if (stat(path, &s) == 0) out->video_bytes = (long)s.st_size;
    unlink(path);
  }
  ulr_image_destroy(&im);
  ulr_context_free(ctx);
  return st;
}
