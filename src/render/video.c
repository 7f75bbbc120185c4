/* undulab render: H.264 MP4 video through the FFmpeg libraries (libavformat
 * muxer, libavcodec's libx264 encoder); RGB -> yuv420p in BT.709 (limited range,
 * chroma averaged over 2x2 pixels) is done here, about twice as fast as libswscale,
 * by ulr_video_write straight into a queued frame (no copy of the RGB picture).
 * Encoding runs on a thread of its own, fed through that short queue, so it
 * overlaps the drawing of the next frame.
 * The file is written under a temporary name in the target's directory and
 * renamed into place by ulr_video_finish; ulr_video_free removes an unfinished
 * one. Without FFmpeg at build time every call fails with UL_ERR_BACKEND. */
#include <errno.h>
#include <sys/stat.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "outfile.h"
#include "render_internal.h"

#ifdef UL_RENDER_HAVE_FFMPEG
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <pthread.h>

int ulr_have_video(void) { return 1; }

#define VIDEO_QUEUE 3 /* frames waiting for the encoder thread */

struct ulrVideo {
  AVFormatContext* oc;  /* MP4 muxer */
  AVCodecContext* cc;   /* H.264 encoder */
  AVStream* st;
  AVPacket* pkt;
  char* path;           /* target, owned */
  char* tmp;            /* temporary file written until finish, owned */
  int width, height;
  long frames;          /* frames accepted by ulr_video_write */
  long encoded;         /* frames the encoder thread has sent (its pts counter) */
  int finished;         /* 1 once renamed into place */

  /* encoder thread: encodes queued frames while the caller draws the next one.
     The queue holds yuv420p frames in preallocated slots. */
  pthread_t thread;
  int thread_started;
  pthread_mutex_t mu;
  pthread_cond_t have_work, have_room;
  AVFrame* slots[VIDEO_QUEUE];
  int head, count;
  int stop;             /* no more frames: drain the queue and exit */
  ulStatus status;      /* first error of the thread */
  char msg[512];
};

static void av_err(char* err, size_t err_sz, const char* what, const char* path, int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = "";
  av_strerror(code, buf, sizeof buf);
  ulr_set_err(err, err_sz, "%s: %s: %s", path, what, buf);
}

static char* dup_str(const char* s) {
  size_t n = strlen(s) + 1;
  char* d = malloc(n);
  if (d) {
    memcpy(d, s, n);
  }
  return d;
}

static void* encoder_thread(void* arg);

ulrVideo* ulr_video_make(const char* path, int width, int height, int fps, int crf, char* err,
                         size_t err_sz) {
  return ulr_video_make_text(path, width, height, fps, crf, NULL, 0, err, err_sz);
}

int ulr_video_get_text(const char* path, const char* key, char* out, size_t out_sz) {
  if (!path || !key || !out || out_sz == 0) return -1;
  out[0] = '\0';
  AVFormatContext* ic = NULL;
  if (avformat_open_input(&ic, path, NULL, NULL) < 0) return -1;
  const AVDictionaryEntry* e = av_dict_get(ic->metadata, key, NULL, 0);
  int found = e != NULL;
  if (e) snprintf(out, out_sz, "%s", e->value);
  avformat_close_input(&ic);
  return found;
}

ulrVideo* ulr_video_make_text(const char* path, int width, int height, int fps, int crf,
                              const ulrText* text, int ntext, char* err, size_t err_sz) {
  if (!path || !path[0]) {
    ulr_set_err(err, err_sz, "video: no output path");
    return NULL;
  }
  if (ulr_size_check(width, height, err, err_sz) != UL_OK) {
    return NULL;
  }
  if ((width % 2) || (height % 2)) {
    ulr_set_err(err, err_sz, "video: H.264 yuv420p needs an even width and height (got %dx%d)",
                width, height);
    return NULL;
  }
  if (fps < 1 || fps > 240) {
    ulr_set_err(err, err_sz, "video: fps must be 1..240 (got %d)", fps);
    return NULL;
  }
  if (crf < 0 || crf > 51) {
    ulr_set_err(err, err_sz, "video: crf must be 0..51 (got %d)", crf);
    return NULL;
  }
  if (crf == 0) {
    crf = 20;
  }
  ulrVideo* v = calloc(1, sizeof *v);
  if (!v) {
    ulr_set_err(err, err_sz, "out of memory");
    return NULL;
  }
  v->width = width;
  v->height = height;
  v->path = dup_str(path);
  size_t n = strlen(path) + UL_OUTFILE_PATH_MAX;
  v->tmp = malloc(n);
  if (!v->path || !v->tmp) {
    ulr_set_err(err, err_sz, "out of memory");
    goto fail;
  }
  /* a temporary file next to path, renamed when the MP4 is finalised (outfile.h) */
  if (ul_outfile_tmpname(path, v->tmp, n, err, err_sz) != 0) {
    free(v->tmp);
    v->tmp = NULL;
    goto fail;
  }

  av_log_set_level(AV_LOG_QUIET); /* the library never prints */
  int rc = avformat_alloc_output_context2(&v->oc, NULL, "mp4", v->tmp);
  if (rc < 0 || !v->oc) {
    av_err(err, err_sz, "cannot set up the MP4 muxer", path, rc);
    goto fail;
  }
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  int is_x264 = codec != NULL;
  if (!codec) {
    codec = avcodec_find_encoder(AV_CODEC_ID_H264);
  }
  if (!codec) {
    ulr_set_err(err, err_sz, "%s: FFmpeg has no H.264 encoder (libx264)", path);
    goto fail;
  }
  v->st = avformat_new_stream(v->oc, NULL);
  v->cc = avcodec_alloc_context3(codec);
  v->pkt = av_packet_alloc();
  if (!v->st || !v->cc || !v->pkt) {
    ulr_set_err(err, err_sz, "out of memory setting up the video encoder");
    goto fail;
  }
  v->cc->width = width;
  v->cc->height = height;
  v->cc->time_base = (AVRational){1, fps};
  v->cc->framerate = (AVRational){fps, 1};
  v->cc->pix_fmt = AV_PIX_FMT_YUV420P;
  v->cc->gop_size = 2 * fps;
  v->cc->thread_count = 0; /* as many encoder threads as cores */
  v->cc->color_range = AVCOL_RANGE_MPEG;
  v->cc->colorspace = AVCOL_SPC_BT709;
  v->cc->color_primaries = AVCOL_PRI_BT709;
  v->cc->color_trc = AVCOL_TRC_BT709;
  if (v->oc->oformat->flags & AVFMT_GLOBALHEADER) {
    v->cc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  }
  if (is_x264) {
    char crf_s[16];
    snprintf(crf_s, sizeof crf_s, "%d", crf);
    /* veryfast with the cheapest motion search (diamond, subpixel refinement 1), no
       B-frames and a short look-ahead: about 40 % less encoding time than veryfast +
       tune animation on these pictures (flat colour, smooth motion), for the same file
       size at the same crf */
    av_opt_set(v->cc->priv_data, "preset", "veryfast", 0);
    av_opt_set(v->cc->priv_data, "crf", crf_s, 0);
    av_opt_set(v->cc->priv_data, "x264-params", "me=dia:subme=1:bframes=0:rc-lookahead=5", 0);
  }
  rc = avcodec_open2(v->cc, codec, NULL);
  if (rc < 0) {
    av_err(err, err_sz, "cannot open the H.264 encoder", path, rc);
    goto fail;
  }
  rc = avcodec_parameters_from_context(v->st->codecpar, v->cc);
  if (rc < 0) {
    av_err(err, err_sz, "cannot copy encoder parameters", path, rc);
    goto fail;
  }
  v->st->time_base = v->cc->time_base;
  rc = avio_open(&v->oc->pb, v->tmp, AVIO_FLAG_WRITE);
  if (rc < 0) {
    av_err(err, err_sz, "cannot open for writing", path, rc);
    goto fail;
  }
  /* provenance: the MP4's metadata (udta) */
  for (int i = 0; text && i < ntext; ++i) {
    if (text[i].key && text[i].key[0]) av_dict_set(&v->oc->metadata, text[i].key, text[i].value ? text[i].value : "", 0);
  }
  {
    AVDictionary* opts = NULL;
    av_dict_set(&opts, "movflags", "+faststart", 0); /* index first: plays while loading */
    rc = avformat_write_header(v->oc, &opts);
    av_dict_free(&opts);
  }
  if (rc < 0) {
    av_err(err, err_sz, "cannot write the MP4 header", path, rc);
    goto fail;
  }
  for (int i = 0; i < VIDEO_QUEUE; ++i) {
    AVFrame* f = v->slots[i] = av_frame_alloc();
    if (!f) {
      ulr_set_err(err, err_sz, "out of memory for the video frame queue");
      goto fail;
    }
    f->format = AV_PIX_FMT_YUV420P;
    f->width = width;
    f->height = height;
    rc = av_frame_get_buffer(f, 0);
    if (rc < 0) {
      av_err(err, err_sz, "cannot allocate a video frame", path, rc);
      goto fail;
    }
  }
  v->status = UL_OK;
  pthread_mutex_init(&v->mu, NULL);
  pthread_cond_init(&v->have_work, NULL);
  pthread_cond_init(&v->have_room, NULL);
  if (pthread_create(&v->thread, NULL, encoder_thread, v) != 0) {
    pthread_cond_destroy(&v->have_room);
    pthread_cond_destroy(&v->have_work);
    pthread_mutex_destroy(&v->mu);
    ulr_set_err(err, err_sz, "%s: cannot start the encoder thread", path);
    goto fail;
  }
  v->thread_started = 1;
  return v;
fail:
  ulr_video_free(v);
  return NULL;
}

/* Sends f (NULL = flush) to the encoder and writes every packet it returns. */
static ulStatus encode(ulrVideo* v, AVFrame* f, char* err, size_t err_sz) {
  int rc = avcodec_send_frame(v->cc, f);
  if (rc < 0) {
    av_err(err, err_sz, "encoding failed", v->path, rc);
    return UL_ERR_BACKEND;
  }
  for (;;) {
    rc = avcodec_receive_packet(v->cc, v->pkt);
    if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) {
      return UL_OK;
    }
    if (rc < 0) {
      av_err(err, err_sz, "encoding failed", v->path, rc);
      return UL_ERR_BACKEND;
    }
    av_packet_rescale_ts(v->pkt, v->cc->time_base, v->st->time_base);
    v->pkt->stream_index = v->st->index;
    rc = av_interleaved_write_frame(v->oc, v->pkt);
    if (rc < 0) {
      av_err(err, err_sz, "write failed", v->path, rc);
      return UL_ERR_IO;
    }
  }
}

/* Full-range RGB to limited-range BT.709 yuv420p (the stream's tags): Y per pixel,
 * Cb and Cr from the mean of each 2x2 block, 16.16 fixed point, rounded. Width and
 * height are even. */
#define FIX16(x) ((int32_t)((x) * 65536.0 + 0.5))
static void rgb_to_yuv420(const ulrImage* im, AVFrame* f) {
  const double kr = 0.2126, kb = 0.0722, kg = 1.0 - kr - kb;
  const int32_t yr = FIX16(219.0 / 255.0 * kr), yg = FIX16(219.0 / 255.0 * kg),
                yb = FIX16(219.0 / 255.0 * kb);
  /* chroma from sums of 4 pixels: a quarter of the scale */
  const double cs = 224.0 / 255.0 / 4.0;
  const int32_t ur = FIX16(-cs * 0.5 * kr / (1.0 - kb)), ug = FIX16(-cs * 0.5 * kg / (1.0 - kb)),
                ub = FIX16(cs * 0.5);
  const int32_t vr = FIX16(cs * 0.5), vg = FIX16(-cs * 0.5 * kg / (1.0 - kr)),
                vb = FIX16(-cs * 0.5 * kb / (1.0 - kr));
  const int32_t y_off = (16 << 16) + (1 << 15), c_off = (128 << 16) + (1 << 15);
  const int w = im->width, h = im->height;
  for (int r = 0; r < h; r += 2) {
    const uint8_t* a = im->data + (size_t)r * (size_t)w * 3u;
    const uint8_t* b = a + (size_t)w * 3u;
    uint8_t* y0 = f->data[0] + (ptrdiff_t)r * f->linesize[0];
    uint8_t* y1 = y0 + f->linesize[0];
    uint8_t* u = f->data[1] + (ptrdiff_t)(r / 2) * f->linesize[1];
    uint8_t* v = f->data[2] + (ptrdiff_t)(r / 2) * f->linesize[2];
    for (int c = 0; c < w / 2; ++c) { /* one 2x2 block: four Y, one Cb, one Cr */
      const uint8_t* p = a + 6 * c;
      const uint8_t* q = b + 6 * c;
      const int32_t r0 = p[0], g0 = p[1], b0 = p[2], r1 = p[3], g1 = p[4], b1 = p[5];
      const int32_t r2 = q[0], g2 = q[1], b2 = q[2], r3 = q[3], g3 = q[4], b3 = q[5];
      y0[2 * c] = (uint8_t)((yr * r0 + yg * g0 + yb * b0 + y_off) >> 16);
      y0[2 * c + 1] = (uint8_t)((yr * r1 + yg * g1 + yb * b1 + y_off) >> 16);
      y1[2 * c] = (uint8_t)((yr * r2 + yg * g2 + yb * b2 + y_off) >> 16);
      y1[2 * c + 1] = (uint8_t)((yr * r3 + yg * g3 + yb * b3 + y_off) >> 16);
      const int32_t R = r0 + r1 + r2 + r3, G = g0 + g1 + g2 + g3, B = b0 + b1 + b2 + b3;
      u[c] = (uint8_t)((ur * R + ug * G + ub * B + c_off) >> 16);
      v[c] = (uint8_t)((vr * R + vg * G + vb * B + c_off) >> 16);
    }
  }
}

/* Encoder thread: takes queued frames in order, encodes them (the encoder copies
 * the picture) and frees the slot. After an error it only drains the queue. */
static void* encoder_thread(void* arg) {
  ulrVideo* v = arg;
  for (;;) {
    pthread_mutex_lock(&v->mu);
    while (v->count == 0 && !v->stop) {
      pthread_cond_wait(&v->have_work, &v->mu);
    }
    if (v->count == 0) {
      pthread_mutex_unlock(&v->mu);
      return NULL;
    }
    AVFrame* f = v->slots[v->head];
    int failed = (v->status != UL_OK);
    pthread_mutex_unlock(&v->mu);

    char msg[512] = "";
    ulStatus s = UL_OK;
    if (!failed) {
      f->pts = v->encoded++;
      s = encode(v, f, msg, sizeof msg);
    }
    pthread_mutex_lock(&v->mu); /* the slot is free again */
    v->head = (v->head + 1) % VIDEO_QUEUE;
    v->count--;
    pthread_cond_signal(&v->have_room);
    pthread_mutex_unlock(&v->mu);
    if (s != UL_OK) {
      pthread_mutex_lock(&v->mu);
      if (v->status == UL_OK) {
        v->status = s;
        memcpy(v->msg, msg, sizeof v->msg);
      }
      pthread_cond_broadcast(&v->have_room);
      pthread_mutex_unlock(&v->mu);
    }
  }
}

/* Stops the encoder thread after it has drained the queue. */
static void stop_thread(ulrVideo* v) {
  if (!v->thread_started) {
    return;
  }
  pthread_mutex_lock(&v->mu);
  v->stop = 1;
  pthread_cond_broadcast(&v->have_work);
  pthread_mutex_unlock(&v->mu);
  pthread_join(v->thread, NULL);
  v->thread_started = 0;
  pthread_cond_destroy(&v->have_room);
  pthread_cond_destroy(&v->have_work);
  pthread_mutex_destroy(&v->mu);
}

ulStatus ulr_video_write(ulrVideo* v, const ulrImage* im, char* err, size_t err_sz) {
  if (!v || !im || !im->data || im->width != v->width || im->height != v->height) {
    ulr_set_err(err, err_sz, "video: frame must be %dx%d", v ? v->width : 0, v ? v->height : 0);
    return UL_ERR_ARG;
  }
  if (v->finished || !v->thread_started) {
    ulr_set_err(err, err_sz, "video: already finished");
    return UL_ERR_ARG;
  }
  pthread_mutex_lock(&v->mu);
  while (v->count == VIDEO_QUEUE && v->status == UL_OK) {
    pthread_cond_wait(&v->have_room, &v->mu);
  }
  ulStatus s = v->status;
  if (s != UL_OK) {
    ulr_set_err(err, err_sz, "%s", v->msg);
    pthread_mutex_unlock(&v->mu);
    return s;
  }
  int slot = (v->head + v->count) % VIDEO_QUEUE;
  pthread_mutex_unlock(&v->mu);
  /* only this thread fills free slots, so the conversion needs no lock; the
     encoder let go of the slot's picture when it freed the slot */
  AVFrame* f = v->slots[slot];
  int rc = av_frame_make_writable(f);
  if (rc < 0) {
    av_err(err, err_sz, "cannot reuse a video frame", v->path, rc);
    return UL_ERR_BACKEND;
  }
  rgb_to_yuv420(im, f);
  pthread_mutex_lock(&v->mu);
  v->count++;
  pthread_cond_signal(&v->have_work);
  pthread_mutex_unlock(&v->mu);
  v->frames++;
  return UL_OK;
}

ulStatus ulr_video_finish(ulrVideo* v, char* err, size_t err_sz) {
  if (!v || v->finished || !v->thread_started) {
    ulr_set_err(err, err_sz, "video: nothing to finish");
    return UL_ERR_ARG;
  }
  stop_thread(v); /* every queued frame is encoded (or the first error kept) */
  if (v->status != UL_OK) {
    ulr_set_err(err, err_sz, "%s", v->msg);
    return v->status;
  }
  ulStatus s = encode(v, NULL, err, err_sz);
  if (s != UL_OK) {
    return s;
  }
  int rc = av_write_trailer(v->oc);
  if (rc < 0) {
    av_err(err, err_sz, "cannot write the MP4 index", v->path, rc);
    return UL_ERR_IO;
  }
  rc = avio_closep(&v->oc->pb);
  if (rc < 0) {
    av_err(err, err_sz, "close failed", v->path, rc);
    return UL_ERR_IO;
  }
  if (ul_outfile_rename(v->tmp, v->path, err, err_sz) != 0) {
    v->finished = 1; /* the temporary file is gone */
    return UL_ERR_IO;
  }
  v->finished = 1;
  return UL_OK;
}

void ulr_video_free(ulrVideo* v) {
  if (!v) {
    return;
  }
  stop_thread(v);
  if (v->oc && v->oc->pb) {
    avio_closep(&v->oc->pb);
  }
  if (v->tmp && !v->finished) {
    unlink(v->tmp);
  }
  for (int i = 0; i < VIDEO_QUEUE; ++i) {
    av_frame_free(&v->slots[i]);
  }
  av_packet_free(&v->pkt);
  avcodec_free_context(&v->cc);
  avformat_free_context(v->oc);
  free(v->tmp);
  free(v->path);
  free(v);
}

long ulr_video_frames(const ulrVideo* v) { return v ? v->frames : 0; }

#else /* !UL_RENDER_HAVE_FFMPEG */

int ulr_have_video(void) { return 0; }

ulrVideo* ulr_video_make_text(const char* path, int width, int height, int fps, int crf,
                              const ulrText* text, int n, char* err, size_t err_sz) {
  (void)text, (void)n;
  return ulr_video_make(path, width, height, fps, crf, err, err_sz);
}

int ulr_video_get_text(const char* path, const char* key, char* out, size_t out_sz) {
  (void)path, (void)key, (void)out, (void)out_sz;
  return -1;
}

ulrVideo* ulr_video_make(const char* path, int width, int height, int fps, int crf, char* err,
                         size_t err_sz) {
  (void)path, (void)width, (void)height, (void)fps, (void)crf;
  ulr_set_err(err, err_sz, "built without FFmpeg: video output is not available");
  return NULL;
}

ulStatus ulr_video_write(ulrVideo* v, const ulrImage* im, char* err, size_t err_sz) {
  (void)v, (void)im;
  ulr_set_err(err, err_sz, "built without FFmpeg: video output is not available");
  return UL_ERR_BACKEND;
}

ulStatus ulr_video_finish(ulrVideo* v, char* err, size_t err_sz) {
  (void)v;
  ulr_set_err(err, err_sz, "built without FFmpeg: video output is not available");
  return UL_ERR_BACKEND;
}

void ulr_video_free(ulrVideo* v) { (void)v; }
long ulr_video_frames(const ulrVideo* v) { (void)v; return 0; }

#endif
