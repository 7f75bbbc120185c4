/* undulab render: off-screen pictures of runs. An OSMesa (software OpenGL, no
 * display, no GPU) context draws a pose of a trajectory -- the body as a smooth,
 * slightly tapered skin over its links and joints, the driven end marked, a ground
 * grid with a labelled scale bar, the trail of the centre of mass (and of the
 * driven end), a legend, a heads-up readout of the run's metrics, and optionally a
 * second body (the Bullet twin) overlaid as a ghost -- or a strobe figure of
 * postures at evenly spaced times. Text is set with FreeType (DejaVu Sans from
 * Debian's fonts-dejavu-core), anti-aliased, from a glyph atlas kept in one texture.
 * Colours come from the Okabe-Ito palette (safe for colour-blind readers). Images
 * are written as PNG (libpng), optionally by a pool of encoder threads, and as
 * H.264 MP4 through the FFmpeg libraries.
 *
 * Each back end is optional at build time. Without OSMesa the context and
 * drawing calls return UL_ERR_BACKEND "built without OSMesa"; without FreeType a
 * picture with text does the same; without libpng the PNG calls do; without
 * FFmpeg the video calls do. The camera maths (ulrView) and the readout's numbers
 * (ulrReadout) never need a back end, so tests can project world points to pixels
 * with exactly the transform the renderer uses and check the numbers it shows.
 *
 * Coordinates: world points are in metres (x right, y up, the core's frame).
 * Images are top-down: row 0 is the top of the picture. ulr_view_project()
 * returns (col, row) in that convention; the pixel containing a world point is
 * (floor(col), floor(row)).
 *
 * The library never prints and never exits. Functions that can fail return a
 * ulStatus and write a readable message into err (err_sz bytes; err may be NULL).
 * One ulrContext belongs to one thread at a time (OpenGL contexts are current
 * per thread); the PNG pool's workers never touch OpenGL.
 */
#ifndef UL_RENDER_H
#define UL_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "ul/core.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ULR_MIN_SIZE 16    /* smallest image side, pixels */
#define ULR_MAX_SIZE 8192  /* largest image side, pixels */

/* ---- back ends ------------------------------------------------------------------ */

/* 1 if the library was built with the back end, else 0. */
int ulr_have_gl(void);     /* OSMesa: contexts, frames, strobes */
int ulr_have_png(void);    /* libpng: ulr_png_save / ulr_png_load / the pool */
int ulr_have_video(void);  /* FFmpeg (libavformat, libavcodec, libavutil): MP4 */
int ulr_have_freetype(void); /* FreeType: text in pictures (without it, only text-free styles draw) */

/* ---- images ----------------------------------------------------------------------- */

/* An 8-bit RGB image, top-down, rows packed (stride = 3 * width bytes). */
typedef struct ulrImage {
  int width, height;  /* pixels */
  uint8_t* data;      /* width * height * 3 bytes, owned */
} ulrImage;

/* Allocates a black width x height image. UL_ERR_RANGE for sides outside
 * 1..ULR_MAX_SIZE, UL_ERR_NOMEM. On failure im is left empty. */
ulStatus ulr_image_init(ulrImage* im, int width, int height);
void ulr_image_destroy(ulrImage* im);  /* frees data, leaves it empty; NULL is a no-op */

/* Pointer to pixel (col, row) of an image (row 0 = top). No bounds check. */
static inline uint8_t* ulr_image_at(const ulrImage* im, int col, int row) {
  return im->data + ((size_t)row * (size_t)im->width + (size_t)col) * 3u;
}

/* Checks that width x height is a usable image size: both in
 * ULR_MIN_SIZE..ULR_MAX_SIZE. UL_OK or UL_ERR_RANGE with the reason. */
ulStatus ulr_size_check(int width, int height, char* err, size_t err_sz);

/* ---- camera ------------------------------------------------------------------------- */

/* Orthographic top view: the world point (cx, cy) sits at the image centre and
 * one metre is `scale` pixels. Build it with ulr_view_fit or ulr_view_follow, or
 * fill it in directly. */
typedef struct ulrView {
  int width, height;  /* image size, pixels */
  double cx, cy;      /* world point at the centre of the image, m */
  double scale;       /* pixels per metre (> 0) */
} ulrView;

/* One body to draw: its geometry and its trajectory. Neither pointer is kept
 * after the call that takes it. */
typedef struct ulrBody {
  const ulParams* params;     /* nlink, length and omega are used */
  const ulTrajectory* traj;   /* samples in increasing time; at least one */
  const char* label;          /* legend text ("native", "bullet"); Nullable */
} ulrBody;

/* World point -> image coordinates (col, row), row 0 at the top. */
void ulr_view_project(const ulrView* v, double x, double y, double* col, double* row);

/* Fixed camera: the view that fits every body point (with the body's width) of
 * every sample with time in [t0, t1] of all nbodies bodies, leaving `margin`
 * (fraction of each side, 0..0.45) free. The scale never exceeds what shows
 * one body length across the smaller image side. */
void ulr_view_fit(int width, int height, const ulrBody* bodies, int nbodies, double t0,
                  double t1, double margin, ulrView* out);

/* Following camera at time t: centred on the centre of mass of bodies[0],
 * averaged over one drive period around t (so the picture does not wobble at
 * the gait frequency; clipped to the trajectory at its ends); scale fixed by the
 * body length (about 2.2 body lengths across, 1.3 down), so speed can be judged
 * against the grid. */
void ulr_view_follow(int width, int height, const ulrBody* body, double t, ulrView* out);

/* Index of the sample of tr nearest in time to t (0 for an empty trajectory). */
size_t ulr_sample_index(const ulTrajectory* tr, double t);

/* ---- style ---------------------------------------------------------------------------- */

typedef struct ulrStyle {
  int shading;          /* 1: the body shaded like a tube; 0: flat colour */
  int outline;          /* 1: the body as a smooth skin, slightly tapered towards the tail
                           (P_0), over its links (drawn as lines) and joints (discs);
                           0: a chain of capsules, exactly the links widened by the
                           body's half-width */
  int grid;             /* ground grid */
  int scale_bar;        /* scale bar labelled in m / cm / mm, with the grid spacing */
  int com_trail;        /* trail of the centre of mass */
  int head_trail;       /* trail of the driven end P_N */
  int joints;           /* the skeleton: joint discs, and with the outline the links as
                           lines inside the skin */
  int mark_driven;      /* marker on the driven end P_N (style->driven, white ring) */
  int time_label;       /* frames: "t = 1.25 s" (in the readout when hud is on);
                           strobes: posture count, times, colour key */
  int legend;           /* legend: the bodies (when two), the driven-end marker and the
                           trails that are drawn */
  int hud;              /* frames: the heads-up readout (ulrReadout): time, drive cycle,
                           speed, power and COT over the last cycle and so far; with two
                           bodies the second's discrepancy from the first */
  int strobe_readout;   /* strobes: one line with speed, power and COT over the strobe's
                           window (ulrReadout over [t0, t1]) */
  double trail_time;    /* s of trail behind the current time (never before t_from);
                           0 = all of it from t_from */
  double body_radius;   /* largest half-width of the body as a fraction of its length
                           (default 0.035) */
  double text_scale;    /* text size relative to the default (which grows with the image:
                           about a 30th of the smaller of height and 9/16 width); 0 = 1 */
  float background[3];  /* ground colour, RGB 0..1 */
  float body[3];        /* colour of bodies[0] */
  float ghost[3];       /* colour of bodies[1] (overlaid, translucent) */
  float ghost_alpha;    /* opacity of bodies[1], 0..1 */
  float driven[3];      /* the driven-end marker */
  float ink[3];         /* text, scale bar, centre-of-mass marker */
  const char* caption;  /* text at the top left (scene title); UTF-8; Nullable, not kept */
  const char* font;     /* TrueType / OpenType file for the text; Nullable: NULL = DejaVu
                           Sans (Debian's fonts-dejavu-core, found at its Debian path or
                           through fontconfig); not kept */
} ulrStyle;

/* The default style: everything on (readout included, strobe readout off), the
 * smooth shaded skin, Okabe-Ito colours -- an orange (#E69F00) body, a blue
 * (#0072B2) ghost at 45 % opacity, a vermillion (#D55E00) driven-end marker --
 * on an off-white ground, body half-width 0.035 L, whole trails. */
ulrStyle ulr_style_default(void);

/* Colour of posture i of n in a strobe (i = 0 earliest): a ramp of falling
 * lightness from pale cream through Okabe-Ito orange (#E69F00) to a dark
 * vermillion, so early postures fade and late ones stand out, in every kind of
 * colour vision. RGB 0..1. */
void ulr_strobe_color(int i, int n, float rgb[3]);

/* ---- readout ------------------------------------------------------------------------- */

/* What the heads-up readout shows for one body at one time. Every metric is
 * ul_metrics_compute (the core's definitions) between two samples of the
 * trajectory: the one nearest to t and the one nearest to the window's start. */
typedef struct ulrReadout {
  double t;             /* time of the sample nearest to t, s */
  double cycle;         /* drive cycles since t = 0: t omega / (2 pi) */
  double com[2];        /* centre of mass at t, m */
  int have_last;        /* 1 if `last` holds values */
  ulMetrics last;       /* over the last drive cycle [t - 2 pi / omega, t] (from the first
                           sample while the run is younger than a cycle) */
  double t_from;        /* start of the "so far" window (a sample time), s */
  int have_total;       /* 1 if t > t_from and `total` holds values */
  ulMetrics total;      /* so far: over [t_from, t]; at the end of the run's measuring
                           window these are ul_run's metrics */
} ulrReadout;

/* The readout of trajectory tr (run with params p) at time t, "so far" counted
 * from t_from. Metrics without a window (have_* = 0) are NaN. UL_OK or UL_ERR_ARG
 * (NULL, an empty trajectory, non-finite times). Nullable: err. */
ulStatus ulr_readout_compute(const ulParams* p, const ulTrajectory* tr, double t_from, double t,
                             ulrReadout* out, char* err, size_t err_sz);

/* Where the frames' readout starts counting "so far": the start of p's measuring
 * window (window protocol; run.start), or the first sample. */
double ulr_readout_from(const ulParams* p, const ulTrajectory* tr);

/* The second body's running discrepancy from the first (the reference). */
typedef struct ulrDiscrepancy {
  int have;             /* 1 if both readouts have so-far values */
  double speed;         /* (v - v_ref) / |v_ref| of the so-far speeds; NaN if undefined */
  double power;         /* the same for power */
  double cot;           /* the same for COT */
  double com_gap;       /* distance between the centres of mass at t / body length L */
} ulrDiscrepancy;

void ulr_discrepancy_compute(const ulrReadout* ref, const ulrReadout* other, double length,
                             ulrDiscrepancy* out);

/* ---- context and drawing (OSMesa) -------------------------------------------------------- */

typedef struct ulrContext ulrContext;  /* opaque: OSMesa context, colour buffer, MSAA target */

/* Makes an off-screen context of width x height pixels. Edges are always
 * smoothed by a one-pixel alpha fringe; `samples` > 1 adds multisampling
 * (clamped to what the driver offers; about 6x slower in llvmpipe, so meant for
 * stills; 1 = none, recommended for frames and video). The context is
 * made current on the calling thread; draw with it from that thread only.
 * NULL on failure with a message. Free with ulr_context_free. Nullable: err. */
ulrContext* ulr_context_make(int width, int height, int samples, char* err, size_t err_sz);
void ulr_context_free(ulrContext* c);  /* NULL is a no-op */

int ulr_context_width(const ulrContext* c);
int ulr_context_height(const ulrContext* c);

/* Copies the last drawn picture into im (which must be width x height of the
 * context), flipping OpenGL's bottom-up rows to top-down. */
ulStatus ulr_context_read(const ulrContext* c, ulrImage* im, char* err, size_t err_sz);

/* Draws one frame at time t: ground, grid, trails of every body over
 * [t_from, t] (or the last style->trail_time s of it), bodies[0] in the body
 * colour, bodies[1] (if nbodies == 2) overlaid as a ghost, scale bar, legend,
 * caption and readout (style->hud: ulr_readout_compute of each body over
 * [ulr_readout_from(params, traj), t]; else the time label). Each body is drawn at
 * its sample nearest to t. nbodies is 1 or 2. UL_OK, UL_ERR_ARG (bad arguments,
 * view size differs from the context), UL_ERR_IO (no font for the text),
 * UL_ERR_BACKEND (OpenGL error, or built without OSMesa or FreeType). */
ulStatus ulr_draw_frame(ulrContext* c, const ulrView* v, const ulrStyle* style,
                        const ulrBody* bodies, int nbodies, double t_from, double t,
                        char* err, size_t err_sz);

/* Draws a strobe figure: nposes postures (2..256) of bodies[0] at the samples
 * nearest to the evenly spaced times t0 + i (t1 - t0) / (nposes - 1), coloured
 * with ulr_strobe_color (early first, so later ones lie on top), with the centre
 * of mass trail over [t0, t1]. If nbodies == 2 the second body's postures at
 * the same times are overlaid as centre lines in the ghost colour. Errors as
 * ulr_draw_frame. */
ulStatus ulr_draw_strobe(ulrContext* c, const ulrView* v, const ulrStyle* style,
                         const ulrBody* bodies, int nbodies, double t0, double t1, int nposes,
                         char* err, size_t err_sz);

/* Time of the strobe posture i: the time of the sample nearest to
 * t0 + i (t1 - t0) / (nposes - 1) in tr. */
double ulr_strobe_time(const ulTrajectory* tr, double t0, double t1, int i, int nposes);

/* ---- PNG (libpng) --------------------------------------------------------------------------- */

/* One text entry of a file's metadata (PNG tEXt chunk, MP4 metadata): the provenance
 * of a picture, e.g. {"Software", "undulab 0.1.0, revision abc"}, {"Command", "undulab
 * render ..."}. key: 1..79 Latin-1 characters (PNG's rule). Both point to the caller's
 * text, copied where kept. */
typedef struct ulrText {
  const char* key;
  const char* value;
} ulrText;

/* ulr_png_save with n text chunks (tEXt, uncompressed) before the image data.
 * Nullable: text (n = 0). */
ulStatus ulr_png_save_text(const char* path, const ulrImage* im, int level, const ulrText* text,
                           int n, char* err, size_t err_sz);

/* The text of the first tEXt / iTXt / zTXt chunk named key in the PNG at path, into out
 * (truncated to out_sz). 1 found, 0 not found, -1 not readable as PNG. */
int ulr_png_get_text(const char* path, const char* key, char* out, size_t out_sz);

/* Writes im as an 8-bit RGB PNG at zlib level `level` (0..9; 1 is fast and
 * good for these flat pictures). The file is written next to path under a
 * temporary name and renamed over path only when complete, so path never holds
 * a partial image; on failure the temporary file is removed. UL_ERR_IO. */
ulStatus ulr_png_save(const char* path, const ulrImage* im, int level, char* err, size_t err_sz);

/* Reads a PNG (any colour type / bit depth) into im as 8-bit RGB (alpha
 * dropped). im is initialised by the call; free it with ulr_image_destroy. */
ulStatus ulr_png_load(const char* path, ulrImage* im, char* err, size_t err_sz);

/* A pool of encoder threads writing PNG files (with ulr_png_save) in the
 * background while the caller draws the next frame. */
typedef struct ulrPngPool ulrPngPool;

/* threads: 1..64 workers; queue: images waiting before ulr_png_pool_submit blocks
 * (>= 1). NULL on failure with a message. */
ulrPngPool* ulr_png_pool_make(int threads, int queue, int level, char* err, size_t err_sz);

/* Queues im for writing to path (copied). The pool takes ownership of im->data
 * and leaves im empty, also on failure. Blocks while the queue is full. Returns
 * the first error of an earlier write, if any (nothing more is written then). */
ulStatus ulr_png_pool_submit(ulrPngPool* p, const char* path, ulrImage* im, char* err,
                             size_t err_sz);

/* The text chunks of every image the pool writes from now on (ulr_png_save_text;
 * copied). UL_ERR_NOMEM, UL_ERR_ARG for a bad key. Nullable: text (n = 0, none). */
ulStatus ulr_png_pool_set_text(ulrPngPool* p, const ulrText* text, int n, char* err, size_t err_sz);

/* Waits until every queued image is written. UL_OK or the first error. The
 * pool can take more work afterwards. */
ulStatus ulr_png_pool_wait(ulrPngPool* p, char* err, size_t err_sz);

/* Stops the workers (after the queued images are written) and frees the pool. */
void ulr_png_pool_free(ulrPngPool* p);  /* NULL is a no-op */

/* ---- video (FFmpeg) ------------------------------------------------------------------------------ */

typedef struct ulrVideo ulrVideo;  /* opaque: muxer, encoder, scaler, temporary file */

/* Starts an H.264 (libx264, yuv420p) MP4 of width x height pixels at fps frames
 * per second; crf is the x264 constant rate factor (0..51, 0 = default 20).
 * width and height must be even. The file is written under a temporary name next
 * to path and renamed to path by ulr_video_finish. NULL on failure with a
 * message. ulr_video_make quiets FFmpeg's own logging (av_log_set_level) since
 * the library never prints; FFmpeg's errors come back as messages instead. */
ulrVideo* ulr_video_make(const char* path, int width, int height, int fps, int crf, char* err,
                         size_t err_sz);

/* ulr_video_make with n metadata entries of the MP4 (its "udta" box: keys such as
 * "comment", "description", "title"; FFmpeg's names). Nullable: text (n = 0). */
ulrVideo* ulr_video_make_text(const char* path, int width, int height, int fps, int crf,
                              const ulrText* text, int n, char* err, size_t err_sz);

/* The metadata entry key of the video file at path (as FFmpeg reads it back), into out.
 * 1 found, 0 not found, -1 not readable (or no FFmpeg). */
int ulr_video_get_text(const char* path, const char* key, char* out, size_t out_sz);

/* Queues one frame (the next in time; im must be width x height). It is converted
 * to yuv420p (BT.709, limited range) on the calling thread, so im is free again on
 * return; a thread of the video encodes it while the caller draws the next one.
 * Blocks while 3 frames are waiting. An encoding error shows up at a later write
 * or at ulr_video_finish. */
ulStatus ulr_video_write(ulrVideo* v, const ulrImage* im, char* err, size_t err_sz);

/* Encodes what is queued, flushes the encoder, writes the trailer and renames
 * the file to path. */
ulStatus ulr_video_finish(ulrVideo* v, char* err, size_t err_sz);

/* Frees the video; if ulr_video_finish did not succeed the temporary file is
 * removed, so nothing half-written stays behind. NULL is a no-op. */
void ulr_video_free(ulrVideo* v);

/* Frames accepted by ulr_video_write so far. */
long ulr_video_frames(const ulrVideo* v);

/* ---- benchmark ---------------------------------------------------------------------------------- */

/* What ulr_bench measured (wall times, s). */
typedef struct ulrBench {
  long frames;        /* samples of the trajectory: frames of the draw-only pass and the video */
  double draw;        /* draw + read back of every frame */
  long png_frames;    /* frames of the PNG passes (at most 240) */
  double png_inline;  /* draw + PNG encoding on the drawing thread */
  double png_pool;    /* draw + PNG encoding on the encoder pool (what --frames does) */
  long png_bytes;     /* bytes of the PNG files of the inline pass */
  double video;       /* draw + H.264 encoding of every frame; -1 if not measured (no FFmpeg,
                         odd size) */
  long video_bytes;   /* bytes of the video */
} ulrBench;

/* Times the renderer on body's trajectory (every sample one frame, the following camera,
 * trails from the first sample) at width x height in style: drawing alone, PNG encoding
 * on the drawing thread and on a pool of `threads` encoders, and a video at fps. The files
 * go to the directory dir (which must exist) and are removed. UL_OK, or the failing
 * call's status and message. */
ulStatus ulr_bench(const ulrBody* body, const ulrStyle* style, int width, int height, int fps,
                   int threads, const char* dir, ulrBench* out, char* err, size_t err_sz);

#ifdef __cplusplus
}
#endif

#endif /* UL_RENDER_H */
