/* undulab render: runs a scene with one or both engines and turns the trajectory
 * into pictures -- PNG frames, an H.264 MP4 video and/or a strobe figure -- with
 * the off-screen renderer of src/render/. Frames are the simulation's own samples:
 * the run is sampled every 1/fps s (run.sample_dt), nothing is re-integrated or
 * interpolated at render time.
 *
 * Outputs are checked before the (possibly long) run and written so that nothing
 * half-written is left behind: every file goes to a temporary name and is renamed
 * when complete; after a failure or an interrupt the frames written so far, the
 * unfinished video and a frames directory the command created are removed.
 *
 * A command module (undulab-render.so): OSMesa, LLVM and FFmpeg load only for this
 * command. The engines come from the registry (ul/engine.h); the benchmark is the
 * render library's (ulr_bench).
 *
 * Exit codes: 0 ok, 2 bad usage or input (nothing runs or is written), 3 numeric
 * failure of a run, a missing back end (OSMesa, an engine's module) or a failed write.
 */
#include <errno.h>
#include <libgen.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "outfile.h"
#include "cli_util.h"
#include "ul/core.h"
#include "ul/engine.h"
#include "ul/render.h"
#include "ul/scene.h"

#define CMD "render"
#define ULC_SPEC_MAX 48 /* an engine spec, NAME or NAME:VARIANT */

/* ---- options ------------------------------------------------------------------------------ */

typedef struct Opts {
  ulCliSceneArgs sa;
  const char* engines;     /* --engine: NAME, NAME,NAME (the second overlaid) or both */
  const char* frames_dir;  /* --frames */
  const char* video;       /* --video */
  const char* strobe;      /* --strobe */
  int width, height;       /* --size */
  int fps;                 /* --fps */
  double from, to;         /* --from, --to (s) */
  int have_from, have_to;
  int camera_fixed;        /* --camera fixed */
  int poses;               /* --poses */
  double trail;            /* --trail (s), 0 = whole window */
  int hud;                 /* --hud: 1 on, 0 off, -1 default (frames/video on, strobe off) */
  int threads;             /* --threads: PNG encoder threads */
  int quiet;
  int bench;
} Opts;

static int ncpus(void) {
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return (n < 1) ? 1 : (n > 64 ? 64 : (int)n);
}

static void usage(FILE* f) {
  char names[512];
  ule_engine_names(0, names, sizeof names);
  fprintf(f,
          "usage: undulab render [SCENE] [--set section.key=value]...\n"
          "                      [--frames DIR] [--video FILE.mp4] [--strobe FILE.png]\n"
          "                      [--engine E] [--size WxH] [--fps N]\n"
          "                      [--from T0] [--to T1] [--camera follow|fixed]\n"
          "                      [--poses N] [--trail S] [--hud on|off] [--threads N] [--quiet]\n"
          "       undulab render --bench [SCENE] [--set ...] [--size WxH] [--threads N]\n"
          "\n"
          "Runs one scene (an INI file, see scenes/README.md; without SCENE the built-in\n"
          "default, the paper's dry base case) and draws it off-screen (OSMesa, no display\n"
          "needed): the body over its links, the driven end (link N) marked, a grid with\n"
          "a scale bar in m / cm / mm, the trails of the centre of mass and of the driven\n"
          "end, a legend and a readout. At least one output is required.\n"
          "\n"
          "outputs:\n"
          "  --frames DIR        one PNG per frame, DIR/frame_000000.png ... (DIR is created if\n"
          "                      its parent exists; files of the same names are replaced), and\n"
          "                      DIR/frames.csv with the simulation time of each frame\n"
          "  --video FILE.mp4    H.264 (yuv420p) MP4 video; needs an even width and height.\n"
          "                      Built without FFmpeg, the command says so and writes the\n"
          "                      frames instead (to --frames DIR, or FILE_frames/)\n"
          "  --strobe FILE.png   one picture of --poses postures at evenly spaced times over\n"
          "                      the window, from pale (early) to dark orange (late),\n"
          "                      with a fixed camera; the strobe's window ends at the end of\n"
          "                      the window and starts at --from, or without --from two\n"
          "                      drive cycles earlier\n"
          "\n"
          "options:\n"
          "  --set section.key=value  override one scene key (repeatable), as for 'run'\n"
          "  --engine E          an engine (%s; default %s), or two of them\n"
          "                      A,B: the second body is overlaid on the first as a\n"
          "                      translucent blue ghost, run in parallel with it; both =\n"
          "                      %s,%s\n"
          "  --size WxH          image size in pixels, %d..%d per side (default 1280x720)\n"
          "  --fps N             frames per second of simulated time, 1..240 (default 30);\n"
          "                      the run is sampled every 1/N s and every sample in the\n"
          "                      window is one frame, so the video plays in real time\n"
          "  --from T0, --to T1  window to draw, s (default: the whole run, 0 to run.end);\n"
          "                      T0 = T1 draws one frame. With --to the run is made to end\n"
          "                      at T1 (window protocol)\n"
          "  --camera C          follow (default): centred on the centre of mass averaged over\n"
          "                      one drive cycle, fixed scale; fixed: fits the whole window\n"
          "  --poses N           postures in the strobe, 2..256 (default 12)\n"
          "  --trail S           trails cover the S seconds before each frame, reaching back\n"
          "                      before --from if need be (default: from the window start)\n"
          "  --hud on|off        readout of speed, power, COT (and the twin's discrepancy);\n"
          "                      default on in frames and videos; on adds it to the strobe\n"
          "  --threads N         PNG encoder threads, 1..64 (default: %d, the cores online)\n"
          "  --quiet             no progress on stderr (shown on a terminal after 1 s, or\n"
          "                      a line every 10 s when stderr is not a terminal)\n"
          "  --bench             time the renderer: frames/s at --size (default 1280x720)\n"
          "                      with and without PNG encoding, and a 20 s video at 30 fps\n"
          "                      (written to a temporary directory and removed)\n"
          "  -h, --help          this text\n"
          "\n"
          "exit codes:\n"
          "  0  ok (a line per file written goes to stdout)\n"
          "  2  bad usage or input: unknown option, bad size, fps or window, an output whose\n"
          "     directory does not exist or is not writable, a bad scene; nothing is written\n"
          "  3  numeric failure of a run, a back end missing from this build (OSMesa, an\n"
          "     engine) or a failed write (full disk, closed stdout); partial outputs are\n"
          "     removed\n"
          "  130, 143  interrupted (128 + SIGINT, SIGTERM); partial outputs are removed\n",
          names, ule_engine_at(0)->name, ule_engine_at(0)->name,
          ule_engine_count() > 1 ? ule_engine_at(1)->name : ule_engine_at(0)->name, ULR_MIN_SIZE,
          ULR_MAX_SIZE, ncpus());
}

/* Whole-string number parsers; 0 on success. */
static int parse_double(const char* s, double* out) {
  char* end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || *end != '\0' || errno != 0 || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

static int parse_int(const char* s, long lo, long hi, int* out) {
  char* end = NULL;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi) return -1;
  *out = (int)v;
  return 0;
}

/* "WxH" with decimal W and H. */
static int parse_size(const char* s, int* w, int* h) {
  const char* x = strchr(s, 'x');
  if (!x || x == s || !x[1]) return -1;
  char wbuf[16];
  size_t n = (size_t)(x - s);
  if (n >= sizeof wbuf) return -1;
  memcpy(wbuf, s, n);
  wbuf[n] = '\0';
  for (const char* c = s; c < x; ++c) {
    if (*c < '0' || *c > '9') return -1;
  }
  for (const char* c = x + 1; *c; ++c) {
    if (*c < '0' || *c > '9') return -1;
  }
  if (parse_int(wbuf, 0, 1000000, w) != 0 || parse_int(x + 1, 0, 1000000, h) != 0) return -1;
  return 0;
}

/* The engines of --engine: NAME, A,B or both. Returns the number (1 or 2) and the specs,
 * or 0 if it is not one of those. */
static int engine_specs(const char* v, char specs[2][ULC_SPEC_MAX]) {
  if (strcmp(v, "both") == 0) {
    if (ule_engine_count() < 2) return 0;
    snprintf(specs[0], ULC_SPEC_MAX, "%s", ule_engine_at(0)->name);
    snprintf(specs[1], ULC_SPEC_MAX, "%s", ule_engine_at(1)->name);
    return 2;
  }
  const char* comma = strchr(v, ',');
  int n = 0;
  for (const char* s = v; n < 2; s = comma + 1, comma = strchr(s, ',')) {
    size_t len = comma ? (size_t)(comma - s) : strlen(s);
    if (len == 0 || len >= ULC_SPEC_MAX) return 0;
    memcpy(specs[n], s, len);
    specs[n][len] = '\0';
    const uleEngine* e = NULL;
    if (ule_spec_parse(specs[n], &e, NULL, 0, NULL, 0) != UL_OK) return 0;
    ++n;
    if (!comma) return n;
  }
  return 0;
}

static int take_engine(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  char specs[2][ULC_SPEC_MAX];
  if (engine_specs(v, specs) == 0) {
    char names[512];
    ule_engine_names(0, names, sizeof names);
    ul_cli_error(cmd, "--engine must be an engine (%s), two of them A,B, or both (got '%s')",
                 names, v);
    return -1;
  }
  ((Opts*)target)->engines = v;
  return 0;
}

static int take_size(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  Opts* o = target;
  if (parse_size(v, &o->width, &o->height) != 0) {
    ul_cli_error(cmd, "--size must be WIDTHxHEIGHT in pixels, e.g. 1280x720 (got '%s')", v);
    return -1;
  }
  char err[256];
  if (ulr_size_check(o->width, o->height, err, sizeof err) != UL_OK) {
    ul_cli_error(cmd, "--size %s: %s", v, err);
    return -1;
  }
  return 0;
}

/* --fps, --poses, --threads: an integer in a range */
static int take_int(const char* cmd, const char* opt, const char* v, void* target) {
  Opts* o = target;
  int* out = &o->threads;
  long lo = 1, hi = 64;
  if (strcmp(opt, "--fps") == 0) {
    out = &o->fps;
    hi = 240;
  } else if (strcmp(opt, "--poses") == 0) {
    out = &o->poses;
    lo = 2;
    hi = 256;
  }
  if (parse_int(v, lo, hi, out) != 0) {
    ul_cli_error(cmd, "%s must be an integer %ld..%ld (got '%s')", opt, lo, hi, v);
    return -1;
  }
  return 0;
}

/* --from, --to, --trail: a time */
static int take_time(const char* cmd, const char* opt, const char* v, void* target) {
  Opts* o = target;
  double x = 0;
  if (strcmp(opt, "--from") == 0) {
    if (parse_double(v, &x) != 0 || x < 0.0) {
      ul_cli_error(cmd, "--from must be a time >= 0 s (got '%s')", v);
      return -1;
    }
    o->from = x;
    o->have_from = 1;
  } else if (strcmp(opt, "--to") == 0) {
    if (parse_double(v, &x) != 0 || !(x > 0.0)) {
      ul_cli_error(cmd, "--to must be a time > 0 s (got '%s')", v);
      return -1;
    }
    o->to = x;
    o->have_to = 1;
  } else {
    if (parse_double(v, &x) != 0 || x < 0.0) {
      ul_cli_error(cmd, "--trail must be a duration >= 0 s (got '%s')", v);
      return -1;
    }
    o->trail = x;
  }
  return 0;
}

static int take_camera(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  Opts* o = target;
  if (strcmp(v, "follow") == 0) {
    o->camera_fixed = 0;
  } else if (strcmp(v, "fixed") == 0) {
    o->camera_fixed = 1;
  } else {
    ul_cli_error(cmd, "--camera must be follow or fixed (got '%s')", v);
    return -1;
  }
  return 0;
}

static int take_hud(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  Opts* o = target;
  if (strcmp(v, "on") == 0 || strcmp(v, "off") == 0) {
    o->hud = strcmp(v, "on") == 0;
    return 0;
  }
  ul_cli_error(cmd, "--hud must be on or off (got '%s')", v);
  return -1;
}

/* Returns UL_EXIT_OK, UL_CLI_HELP, or UL_EXIT_USAGE after printing the problem. */
static int parse_args(int argc, char** argv, Opts* o) {
  memset(o, 0, sizeof *o);
  o->engines = ule_engine_at(0)->name;
  o->width = 1280;
  o->height = 720;
  o->fps = 30;
  o->poses = 12;
  o->threads = ncpus();
  o->hud = -1;
  const ulCliOpt opts[] = {
      {"--quiet", UL_OPT_FLAG, &o->quiet, NULL},
      {"--bench", UL_OPT_FLAG, &o->bench, NULL},
      {"--set", UL_OPT_SET, &o->sa, NULL},
      {"--frames", UL_OPT_TEXT, &o->frames_dir, NULL},
      {"--video", UL_OPT_TEXT, &o->video, NULL},
      {"--strobe", UL_OPT_TEXT, &o->strobe, NULL},
      {"--engine", UL_OPT_CALL, o, take_engine},
      {"--size", UL_OPT_CALL, o, take_size},
      {"--fps", UL_OPT_CALL, o, take_int},
      {"--from", UL_OPT_CALL, o, take_time},
      {"--to", UL_OPT_CALL, o, take_time},
      {"--camera", UL_OPT_CALL, o, take_camera},
      {"--poses", UL_OPT_CALL, o, take_int},
      {"--trail", UL_OPT_CALL, o, take_time},
      {"--hud", UL_OPT_CALL, o, take_hud},
      {"--threads", UL_OPT_CALL, o, take_int},
  };
  int code = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]),
                          ul_cli_scene_path, &o->sa);
  if (code != UL_EXIT_OK) return code;
  if (o->have_from && o->have_to && o->to < o->from) {
    ul_cli_error(CMD, "--to (%g s) must not be earlier than --from (%g s)", o->to, o->from);
    return UL_EXIT_USAGE;
  }
  if (!o->bench && !o->frames_dir && !o->video && !o->strobe) {
    ul_cli_error(CMD, "nothing to write: give --frames DIR, --video FILE.mp4 and/or "
                      "--strobe FILE.png (try 'undulab render --help')");
    return UL_EXIT_USAGE;
  }
  if (o->bench && (o->frames_dir || o->video || o->strobe)) {
    ul_cli_error(CMD, "--bench writes to a temporary directory; leave out --frames, --video "
                      "and --strobe");
    return UL_EXIT_USAGE;
  }
  return UL_EXIT_OK;
}

/* ---- output paths ------------------------------------------------------------------------------ */

static int is_dir(const char* path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* The directory a file would be written in must exist and be writable, and the
 * file must not be a directory. 0 or -1 with the reason printed. */
static int check_out_file(const char* opt, const char* path) {
  if (!path[0]) {
    ul_cli_error(CMD, "%s needs a file name", opt);
    return -1;
  }
  if (is_dir(path)) {
    ul_cli_error(CMD, "%s %s: is a directory", opt, path);
    return -1;
  }
  char* copy = strdup(path);
  if (!copy) return -1;
  const char* dir = dirname(copy);
  int ok = is_dir(dir) && access(dir, W_OK | X_OK) == 0;
  if (!ok) {
    ul_cli_error(CMD, "%s %s: directory '%s' %s", opt, path, dir,
                 is_dir(dir) ? "is not writable" : "does not exist");
  }
  free(copy);
  return ok ? 0 : -1;
}

/* A frames directory must be a writable directory, or not exist with a writable
 * parent (it is created when rendering starts). */
static int check_frames_dir(const char* opt, const char* path) {
  struct stat st;
  if (!path[0]) {
    ul_cli_error(CMD, "%s needs a directory name", opt);
    return -1;
  }
  if (stat(path, &st) == 0) {
    if (!S_ISDIR(st.st_mode)) {
      ul_cli_error(CMD, "%s %s: exists and is not a directory", opt, path);
      return -1;
    }
    if (access(path, W_OK | X_OK) != 0) {
      ul_cli_error(CMD, "%s %s: directory is not writable", opt, path);
      return -1;
    }
    return 0;
  }
  return check_out_file(opt, path);
}

static int has_suffix(const char* s, const char* suffix) {
  size_t n = strlen(s), m = strlen(suffix);
  return n >= m && strcmp(s + n - m, suffix) == 0;
}

/* ---- engines ------------------------------------------------------------------------------------ */

typedef struct EngineRun {
  char name[ULC_SPEC_MAX]; /* the spec, "native", "bullet" */
  const uleEngine* e;
  char variant[ULE_VALUE_MAX];
  const ulsScene* sc;
  ulParams params;        /* the scene's params with the render's sampling and window */
  ulTrajectory traj;
  ulResult result;
  ulStatus status;
  char err[1024];
  ulCliProgress* progress; /* Nullable */
} EngineRun;

static void* engine_thread(void* arg) {
  EngineRun* r = arg;
  memset(&r->result, 0, sizeof r->result);
  r->status = uls_scene_run(r->sc, r->e, r->variant, &r->params, &r->traj,
                            r->progress ? ul_cli_progress : NULL, r->progress, &r->result, NULL,
                            r->err, sizeof r->err);
  return NULL;
}

/* Runs the engines (both at once, on two threads, for --engine both). Prints the
 * failure and returns its exit code, or UL_EXIT_OK. */
static int run_engines(EngineRun* runs, int n, int quiet) {
  ulCliProgress progress;
  ul_cli_progress_init(&progress, "undulab render: simulating", !quiet);
  /* the overlaid engine (a twin) is the slower one: it reports progress */
  runs[n - 1].progress = &progress;
  pthread_t th;
  int threaded = 0;
  if (n == 2) {
    threaded = pthread_create(&th, NULL, engine_thread, &runs[1]) == 0;
    engine_thread(&runs[0]);
    if (threaded) {
      pthread_join(th, NULL);
    } else {
      engine_thread(&runs[1]);
    }
  } else {
    engine_thread(&runs[0]);
  }
  ul_cli_progress_end(&progress);
  for (int i = 0; i < n; ++i) {
    runs[i].progress = NULL;
    if (runs[i].status != UL_OK) {
      ul_cli_error(CMD, "%s: %s engine: %s: %s",
                   runs[i].sc->path[0] ? runs[i].sc->path : "default scene", runs[i].name,
                   ul_status_str(runs[i].status), runs[i].err[0] ? runs[i].err : "(no message)");
      return ul_cli_exit_code(runs[i].status);
    }
    if (runs[i].traj.count == 0) {
      ul_cli_error(CMD, "%s engine returned an empty trajectory", runs[i].name);
      return UL_EXIT_NUMERIC;
    }
  }
  return UL_EXIT_OK;
}

/* ---- progress of the drawing ------------------------------------------------------------------ */

typedef struct Meter {
  int enabled, tty, shown;
  double start, last;
} Meter;

static void meter_init(Meter* m, int enabled) {
  memset(m, 0, sizeof *m);
  m->enabled = enabled;
  m->tty = isatty(fileno(stderr));
  m->start = m->last = ul_cli_wall();
}

static void meter_update(Meter* m, const char* what, long done, long total) {
  if (!m->enabled) return;
  double now = ul_cli_wall(), el = now - m->start;
  if (el < 1.0 || now - m->last < (m->tty ? 0.2 : 10.0)) return;
  m->last = now;
  double rate = done / el, eta = rate > 0 ? (total - done) / rate : 0.0;
  fprintf(stderr, "%sundulab render: %s %ld/%ld (%3.0f%%), %.1f frames/s, %.0f s left%s",
          m->tty ? "\r" : "", what, done, total, 100.0 * done / (total > 0 ? total : 1), rate,
          eta, m->tty ? "   " : "\n");
  fflush(stderr);
  m->shown = m->tty;
}

static void meter_end(Meter* m) {
  if (m->shown) {
    fputs("\r\033[K", stderr);
    fflush(stderr);
    m->shown = 0;
  }
}

/* Ctrl-C / SIGTERM during the drawing: stop, clean up, exit 128 + signal (cli_util.h). */
#define g_interrupted ul_cli_interrupted()

/* ---- drawing ------------------------------------------------------------------------------------ */

/* Everything the drawing needs, shared by the outputs. */
typedef struct Render {
  ulrBody bodies[2];
  int nbodies;
  ulrStyle style;
  double t0, t1;          /* window, s (sample times) */
  double trail_from;      /* trails start here: t0, or the run's start with --trail */
  size_t i0, i1;          /* its samples in bodies[0] */
  int width, height, fps;
  int camera_fixed;
  ulrView fixed_view;
} Render;

/* The provenance every file of this command carries: PNG text chunks (Software,
 * Command) and the MP4's metadata (description, comment). Set once in render_main. */
static char g_software[160], g_command[4096];
static const ulrText g_png_text[2] = {{"Software", g_software}, {"Command", g_command}};
static const ulrText g_video_text[2] = {{"description", g_software}, {"comment", g_command}};

/* Files written so far, for clean-up after a failure. */
typedef struct Outputs {
  const char* frames_dir;  /* NULL if no frames */
  int created_dir;         /* 1 if this command made frames_dir */
  long frames_submitted;   /* frame_%06d.png for 0 .. frames_submitted-1 may exist */
  int wrote_csv;
  const char* video;       /* the finished video (renamed into place), or NULL */
} Outputs;

static void frame_path(char* buf, size_t n, const char* dir, long i) {
  snprintf(buf, n, "%s/frame_%06ld.png", dir, i);
}

static void remove_outputs(const Outputs* out) {
  if (out->video) unlink(out->video);
  if (!out->frames_dir) return;
  char path[4096];
  for (long i = 0; i < out->frames_submitted; ++i) {
    frame_path(path, sizeof path, out->frames_dir, i);
    unlink(path);
  }
  if (out->wrote_csv) {
    snprintf(path, sizeof path, "%s/frames.csv", out->frames_dir);
    unlink(path);
  }
  if (out->created_dir) rmdir(out->frames_dir);
}

static void view_at(const Render* r, double t, ulrView* v) {
  if (r->camera_fixed) {
    *v = r->fixed_view;
  } else {
    ulr_view_follow(r->width, r->height, &r->bodies[0], t, v);
  }
}

/* frames.csv: frame index and simulation time, written atomically (outfile.h). */
static int write_frames_csv(const Render* r, const char* dir) {
  char path[4096], err[4400] = "";
  snprintf(path, sizeof path, "%s/frames.csv", dir);
  ulOutFile o;
  if (ul_outfile_open(&o, path, "w", err, sizeof err) != 0) {
    ul_cli_error(CMD, "%s", err);
    return -1;
  }
  fprintf(o.f, "frame,t\n");
  const ulTrajectory* tr = r->bodies[0].traj;
  for (size_t i = r->i0; i <= r->i1; ++i) {
    fprintf(o.f, "%zu,%.17g\n", i - r->i0, tr->samples[i].t);
  }
  if (ul_outfile_commit(&o, err, sizeof err) != 0) {
    ul_cli_error(CMD, "%s", err);
    return -1;
  }
  return 0;
}

/* Draws every sample of the window and hands it to the PNG pool (frames_dir) and/or
 * the video encoder. Returns UL_EXIT_OK or the exit code after printing the error. */
static int render_sequence(const Render* r, const char* frames_dir, const char* video_path,
                           int threads, int quiet, Outputs* out, long* nframes) {
  char err[1024] = "";
  int code = UL_EXIT_OK;
  ulStatus st = UL_OK;
  ulrContext* ctx = NULL;
  ulrPngPool* pool = NULL;
  ulrVideo* video = NULL;
  ulrImage im = {0, 0, NULL};
  long total = (long)(r->i1 - r->i0 + 1);
  *nframes = 0;

  ctx = ulr_context_make(r->width, r->height, 1, err, sizeof err);
  if (!ctx) {
    ul_cli_error(CMD, "cannot render: %s", err);
    return UL_EXIT_NUMERIC;
  }
  if (frames_dir) {
    if (!is_dir(frames_dir)) {
      if (mkdir(frames_dir, 0777) != 0) {
        ul_cli_error(CMD, "--frames %s: cannot create: %s", frames_dir, strerror(errno));
        code = UL_EXIT_USAGE;
        goto done;
      }
      out->created_dir = 1;
    }
    out->frames_dir = frames_dir;
    pool = ulr_png_pool_make(threads, 2 * threads, 3, err, sizeof err);
    if (pool && ulr_png_pool_set_text(pool, g_png_text, 2, err, sizeof err) != UL_OK) {
      ulr_png_pool_free(pool);
      pool = NULL;
    }
    if (!pool) {
      ul_cli_error(CMD, "cannot write PNG frames: %s", err);
      code = UL_EXIT_NUMERIC;
      goto done;
    }
  }
  if (video_path) {
    video = ulr_video_make_text(video_path, r->width, r->height, r->fps, 0, g_video_text, 2, err,
                                sizeof err);
    if (!video) {
      ul_cli_error(CMD, "--video %s", err);
      code = UL_EXIT_NUMERIC;
      goto done;
    }
  }

  Meter meter;
  meter_init(&meter, !quiet);
  for (size_t i = r->i0; i <= r->i1 && !g_interrupted; ++i) {
    double t = r->bodies[0].traj->samples[i].t;
    ulrView v;
    view_at(r, t, &v);
    st = ulr_draw_frame(ctx, &v, &r->style, r->bodies, r->nbodies, r->trail_from, t, err,
                        sizeof err);
    if (st == UL_OK && !im.data) st = ulr_image_init(&im, r->width, r->height);
    if (st == UL_OK) st = ulr_context_read(ctx, &im, err, sizeof err);
    if (st == UL_OK && video) st = ulr_video_write(video, &im, err, sizeof err);
    if (st == UL_OK && pool) {
      char path[4096];
      frame_path(path, sizeof path, frames_dir, *nframes);
      out->frames_submitted = *nframes + 1;
      st = ulr_png_pool_submit(pool, path, &im, err, sizeof err); /* takes im's pixels */
    }
    if (st != UL_OK) {
      meter_end(&meter);
      ul_cli_error(CMD, "frame %ld (t = %g s): %s", *nframes, t, err[0] ? err : ul_status_str(st));
      code = UL_EXIT_NUMERIC;
      goto done;
    }
    ++*nframes;
    meter_update(&meter, "frame", *nframes, total);
  }
  if (g_interrupted) {
    meter_end(&meter);
    code = ul_cli_interrupt_exit(CMD);
    ul_cli_error(CMD, "removing partial outputs");
    goto done;
  }
  if (pool && (st = ulr_png_pool_wait(pool, err, sizeof err)) != UL_OK) {
    meter_end(&meter);
    ul_cli_error(CMD, "--frames %s: %s", frames_dir, err);
    code = UL_EXIT_NUMERIC;
    goto done;
  }
  if (video && (st = ulr_video_finish(video, err, sizeof err)) != UL_OK) {
    meter_end(&meter);
    ul_cli_error(CMD, "--video %s", err);
    code = UL_EXIT_NUMERIC;
    goto done;
  }
  if (video) out->video = video_path;
  meter_end(&meter);
  if (frames_dir) {
    out->wrote_csv = 1;
    if (write_frames_csv(r, frames_dir) != 0) {
      code = UL_EXIT_NUMERIC;
      goto done;
    }
  }

done:
  ulr_png_pool_free(pool); /* waits for queued writes, so clean-up sees every file */
  ulr_video_free(video);   /* removes an unfinished video */
  ulr_image_destroy(&im);
  ulr_context_free(ctx);
  return code;
}

static int render_strobe(const Render* r, const char* path, int poses, double t0, double t1) {
  char err[1024] = "";
  /* a still: 4x multisampling on top of the edge smoothing (up to 4 Mpixel, where
     its 4x memory stays modest), thinner bodies */
  int samples = ((double)r->width * r->height <= 4e6) ? 4 : 1;
  ulrContext* ctx = ulr_context_make(r->width, r->height, samples, err, sizeof err);
  if (!ctx) {
    ul_cli_error(CMD, "cannot render: %s", err);
    return UL_EXIT_NUMERIC;
  }
  ulrStyle style = r->style;
  style.body_radius = 0.025;
  style.head_trail = 0;
  ulrView v;
  ulr_view_fit(r->width, r->height, r->bodies, r->nbodies, t0, t1, 0.08, &v);
  ulrImage im = {0, 0, NULL};
  ulStatus st = ulr_draw_strobe(ctx, &v, &style, r->bodies, r->nbodies, t0, t1, poses, err,
                                sizeof err);
  if (st == UL_OK) st = ulr_image_init(&im, r->width, r->height);
  if (st == UL_OK) st = ulr_context_read(ctx, &im, err, sizeof err);
  const int stop = st == UL_OK && g_interrupted; /* no strobe after an interrupt */
  if (st == UL_OK && !stop) st = ulr_png_save_text(path, &im, 9, g_png_text, 2, err, sizeof err);
  ulr_image_destroy(&im);
  ulr_context_free(ctx);
  if (stop) return UL_EXIT_OK; /* the caller sees the interrupt and cleans up */
  if (st != UL_OK) {
    ul_cli_error(CMD, "--strobe %s", err[0] ? err : ul_status_str(st));
    return UL_EXIT_NUMERIC;
  }
  return UL_EXIT_OK;
}

/* ---- set-up shared by rendering and the benchmark ------------------------------------------------ */

/* The engines to run and their params: the scene's, sampled every 1/fps s, ending
 * at --to if given. Returns the number of runs (1 or 2) or -1 after printing. */
static int setup_runs(const Opts* o, const ulsScene* sc, EngineRun* runs, double sample_dt) {
  ulParams p = sc->params;
  if (sample_dt > 0.0) p.sample_dt = sample_dt;
  if (o->have_to) {
    p.protocol = UL_PROTOCOL_WINDOW;
    p.t_end = o->to;
    if (p.t_start >= p.t_end) p.t_start = 0.0;
  }
  char err[1024] = "";
  if (ul_params_validate(&p, err, sizeof err) != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    return -1;
  }
  char specs[2][ULC_SPEC_MAX];
  const int n = engine_specs(o->engines, specs);
  for (int i = 0; i < n; ++i) {
    memcpy(runs[i].name, specs[i], sizeof runs[i].name); /* both ULC_SPEC_MAX, NUL-terminated */
    ule_spec_parse(specs[i], &runs[i].e, runs[i].variant, sizeof runs[i].variant, NULL, 0);
    runs[i].sc = sc;
    runs[i].params = p;
    runs[i].status = UL_OK;
    runs[i].err[0] = '\0';
    runs[i].progress = NULL;
    ul_trajectory_init(&runs[i].traj, p.nlink);
  }
  return n;
}

static void setup_style(const Opts* o, const ulsScene* sc, Render* r, char* caption, size_t n) {
  r->style = ulr_style_default();
  r->style.trail_time = o->trail;
  if (o->hud >= 0) r->style.hud = r->style.strobe_readout = o->hud;
  char specs[2][ULC_SPEC_MAX];
  const int ne = engine_specs(o->engines, specs);
  const uleEngine* e[2] = {NULL, NULL};
  for (int i = 0; i < ne; ++i) ule_spec_parse(specs[i], &e[i], NULL, 0, NULL, 0);
  if (ne == 1 && ule_engine_index(e[0]) != 0) {
    /* a twin alone is drawn in the colour it has as a ghost */
    memcpy(r->style.body, r->style.ghost, sizeof r->style.body);
  }
  const char* title = sc->title[0] ? sc->title : (sc->path[0] ? sc->path : "default scene");
  if (ne == 2) {
    snprintf(caption, n, "%s \xE2\x80\x94 %s vs %s", title, e[0]->label, e[1]->label); /* em dash */
  } else {
    snprintf(caption, n, "%s \xE2\x80\x94 %s", title, e[0]->label);
  }
  r->style.caption = caption;
}

/* ---- the benchmark ------------------------------------------------------------------------------- */

static int bench(const Opts* o) {
  ulsScene sc;
  int code = ul_cli_scene_prepare(CMD, &o->sa, &sc);
  if (code != UL_EXIT_OK) return code;
  if (!ulr_have_gl()) {
    ul_cli_error(CMD, "built without OSMesa: nothing to benchmark");
    return UL_EXIT_NUMERIC;
  }
  Opts bo = *o;
  bo.engines = ule_engine_at(0)->name;
  bo.have_to = 1;
  bo.to = 20.0;
  const int fps = 30;
  EngineRun run;
  memset(&run, 0, sizeof run);
  if (setup_runs(&bo, &sc, &run, 1.0 / fps) < 0) return UL_EXIT_USAGE;
  double w0 = ul_cli_wall();
  code = run_engines(&run, 1, o->quiet);
  double t_sim = ul_cli_wall() - w0;
  if (code != UL_EXIT_OK) {
    ul_trajectory_destroy(&run.traj);
    return code;
  }
  Render r;
  memset(&r, 0, sizeof r);
  char caption[800];
  setup_style(&bo, &sc, &r, caption, sizeof caption);
  const ulrBody body = {&run.params, &run.traj, run.name};

  char tmpl[] = "/tmp/undulab-render-bench-XXXXXX";
  const char* tmpdir = mkdtemp(tmpl);
  if (!tmpdir) {
    ul_cli_error(CMD, "cannot make a temporary directory: %s", strerror(errno));
    ul_trajectory_destroy(&run.traj);
    return UL_EXIT_NUMERIC;
  }
  ulrBench b;
  char err[1024] = "";
  ulStatus st = ulr_bench(&body, &r.style, o->width, o->height, fps, o->threads, tmpdir, &b, err,
                          sizeof err);
  rmdir(tmpdir);
  ul_trajectory_destroy(&run.traj);
  if (st != UL_OK) {
    ul_cli_error(CMD, "benchmark failed: %s", err);
    return UL_EXIT_NUMERIC;
  }
  const long nframes = b.frames, npng = b.png_frames;
  printf("undulab render --bench: %s, %dx%d, %d PNG encoder thread%s, %d core%s online\n",
         caption, o->width, o->height, o->threads, o->threads == 1 ? "" : "s", ncpus(),
         ncpus() == 1 ? "" : "s");
  printf("  simulation, 20 s sampled at %d fps (%ld samples):  %8.2f s\n", fps, nframes, t_sim);
  printf("  draw + read back only (%ld frames):                 %8.1f frames/s\n", nframes,
         nframes / b.draw);
  printf("  draw + PNG, encoded on the drawing thread (%ld):   %8.1f frames/s\n", npng,
         npng / b.png_inline);
  printf("  draw + PNG, %d encoder thread%s (%ld frames):        %8.1f frames/s  (%.0f kB/frame)\n",
         o->threads, o->threads == 1 ? " " : "s", npng, npng / b.png_pool,
         b.png_bytes / 1024.0 / (double)npng);
  if (b.video >= 0.0) {
    printf("  20 s video at %d fps (%ld frames, H.264 MP4):       %8.2f s  (%.1f frames/s, %.2f MB)\n",
           fps, nframes, b.video, nframes / b.video, b.video_bytes / 1e6);
    printf("  20 s video including the simulation:               %8.2f s\n", b.video + t_sim);
  } else {
    printf("  video: not measured (%s)\n",
           ulr_have_video() ? "odd --size" : "built without FFmpeg");
  }
  return UL_EXIT_OK;
}

/* ---- the command -------------------------------------------------------------------------------- */

static int render_main(int argc, char** argv) {
  Opts o;
  int code = parse_args(argc, argv, &o);
  if (code == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (code != UL_EXIT_OK) return code;
  if (o.bench) return bench(&o);
  ul_cli_software_text(g_software, sizeof g_software);
  ul_cli_command_text(argc, argv, g_command, sizeof g_command);

  /* outputs first: a bad path fails before the run */
  const char* frames_dir = o.frames_dir;
  char derived_dir[4096] = "";
  if (o.video) {
    if (!has_suffix(o.video, ".mp4")) {
      ul_cli_error(CMD, "--video %s: the file name must end in .mp4", o.video);
      return UL_EXIT_USAGE;
    }
    if (check_out_file("--video", o.video) != 0) return UL_EXIT_USAGE;
    if (ulr_have_video() && (o.width % 2 || o.height % 2)) {
      ul_cli_error(CMD, "--video needs an even width and height (H.264 yuv420p); got --size %dx%d",
                   o.width, o.height);
      return UL_EXIT_USAGE;
    }
  }
  if (o.strobe && !has_suffix(o.strobe, ".png")) {
    /* the strobe is a PNG: a name that says otherwise would mislead (issue 17) */
    ul_cli_error(CMD, "--strobe %s: the file name must end in .png (the picture is a PNG)", o.strobe);
    return UL_EXIT_USAGE;
  }
  if (o.strobe && check_out_file("--strobe", o.strobe) != 0) return UL_EXIT_USAGE;
  if (frames_dir && check_frames_dir("--frames", frames_dir) != 0) return UL_EXIT_USAGE;
  if (o.video && !ulr_have_video()) {
    if (!frames_dir) {
      snprintf(derived_dir, sizeof derived_dir, "%.*s_frames", (int)(strlen(o.video) - 4),
               o.video);
      frames_dir = derived_dir;
      if (check_frames_dir("--video (frames instead)", frames_dir) != 0) return UL_EXIT_USAGE;
    }
    ul_cli_error(CMD, "built without FFmpeg: no video; writing the frames to %s/ instead "
                      "(e.g. ffmpeg -framerate %d -i %s/frame_%%06d.png -pix_fmt yuv420p %s)",
                 frames_dir, o.fps, frames_dir, o.video);
  }
  const char* video = ulr_have_video() ? o.video : NULL;
  if (!ulr_have_gl()) {
    ul_cli_error(CMD, "built without OSMesa: rendering is not available in this build");
    return UL_EXIT_NUMERIC;
  }
  {
    char specs[2][ULC_SPEC_MAX];
    const int ne = engine_specs(o.engines, specs);
    for (int i = 0; i < ne; ++i) {
      char why[512] = "";
      const uleEngine* e = NULL;
      ule_spec_parse(specs[i], &e, NULL, 0, NULL, 0);
      if (!ule_engine_available(e, why, sizeof why)) {
        ul_cli_error(CMD, "--engine %s: %s not built (%s)", o.engines, e->label, why);
        return UL_EXIT_NUMERIC;
      }
    }
  }

  ulsScene sc;
  code = ul_cli_scene_prepare(CMD, &o.sa, &sc);
  if (code != UL_EXIT_OK) return code;

  /* run: sampled at the frame rate when frames or a video are wanted */
  EngineRun runs[2];
  memset(runs, 0, sizeof runs);
  int need_frames = frames_dir || video;
  int nruns = setup_runs(&o, &sc, runs, need_frames ? 1.0 / o.fps : 0.0);
  if (nruns < 0) return UL_EXIT_USAGE;
  if (o.have_from && runs[0].params.protocol == UL_PROTOCOL_WINDOW &&
      o.from > runs[0].params.t_end) { /* known before running */
    ul_cli_error(CMD, "--from %g s is after the end of the run (%g s)", o.from,
                 runs[0].params.t_end);
    code = UL_EXIT_USAGE;
    goto done;
  }
  /* bounded: the frames drawn and the trajectories held, known before running */
  if (need_frames) {
    const ulParams* rp = &runs[0].params;
    const double t_last = rp->protocol == UL_PROTOCOL_WINDOW
                              ? rp->t_end
                              : rp->max_cycles * 2.0 * UL_PI / rp->omega;
    const double span = (o.have_to ? fmin(o.to, t_last) : t_last) - (o.have_from ? o.from : 0.0);
    const double frames = floor(span * o.fps) + 1.0;
    if (frames > (double)UL_CLI_MAX_FRAMES) {
      ul_cli_error(CMD, "%.4g frames (%g s at %d fps); the limit is %ld frames: shorten the "
                        "window (--from, --to, run.t_end) or lower --fps",
                   frames, span, o.fps, UL_CLI_MAX_FRAMES);
      code = UL_EXIT_USAGE;
    }
  }
  for (int i = 0; i < nruns && code == UL_EXIT_OK; ++i) {
    code = ul_cli_trajectory_check(CMD, &runs[i].params);
  }
  if (code != UL_EXIT_OK) goto done;
  code = run_engines(runs, nruns, o.quiet);
  if (code != UL_EXIT_OK) goto done;

  /* window: sample times of the primary trajectory */
  Render r;
  memset(&r, 0, sizeof r);
  char caption[800];
  setup_style(&o, &sc, &r, caption, sizeof caption);
  r.nbodies = nruns;
  for (int i = 0; i < nruns; ++i) {
    r.bodies[i] = (ulrBody){&runs[i].params, &runs[i].traj, runs[i].name};
  }
  const ulTrajectory* tr = &runs[0].traj;
  double t_end = tr->samples[tr->count - 1].t;
  double from = o.have_from ? o.from : 0.0;
  double to = o.have_to ? fmin(o.to, t_end) : t_end;
  if (from > t_end + 1e-9 * fmax(1.0, t_end)) { /* sample times are k / fps, rounded */
    ul_cli_error(CMD, "--from %g s is after the end of the run (%g s)", from, t_end);
    code = UL_EXIT_USAGE;
    goto done;
  }
  /* first and last samples inside [from, to] (to within a nanosecond) */
  r.i0 = ulr_sample_index(tr, from);
  if (tr->samples[r.i0].t < from - 1e-9 && r.i0 + 1 < tr->count) r.i0++;
  r.i1 = ulr_sample_index(tr, to);
  if (tr->samples[r.i1].t > to + 1e-9 && r.i1 > r.i0) r.i1--;
  r.t0 = tr->samples[r.i0].t;
  r.t1 = tr->samples[r.i1].t;
  r.trail_from = (o.trail > 0.0) ? tr->samples[0].t : r.t0;
  r.width = o.width;
  r.height = o.height;
  r.fps = o.fps;
  r.camera_fixed = o.camera_fixed;
  ulr_view_fit(r.width, r.height, r.bodies, r.nbodies, r.t0, r.t1, 0.06, &r.fixed_view);

  /* strobe window: from --from (default: two drive cycles before the end) to the end */
  double s0 = r.t0, s1 = r.t1;
  if (!o.have_from) {
    double period = 2.0 * UL_PI / sc.params.omega;
    s0 = fmax(r.t0, r.t1 - 2.0 * period);
  }
  if (o.strobe && !(s1 > s0)) {
    ul_cli_error(CMD, "--strobe: the window %g..%g s holds a single sample", s0, s1);
    code = UL_EXIT_USAGE;
    goto done;
  }

  /* draw: the signal handlers only cover the part that writes files */
  ul_cli_signals_catch();
  Outputs out;
  memset(&out, 0, sizeof out);
  long nframes = 0;
  if (need_frames) {
    code = render_sequence(&r, frames_dir, video, o.threads, o.quiet, &out, &nframes);
  }
  if (code == UL_EXIT_OK && o.strobe) {
    code = render_strobe(&r, o.strobe, o.poses, s0, s1);
  }
  if (code == UL_EXIT_OK && g_interrupted) {
    code = ul_cli_interrupt_exit(CMD);
    ul_cli_error(CMD, "removing partial outputs");
  }
  if (code != UL_EXIT_OK) {
    /* all or nothing: also the outputs finished before the failure (the strobe,
       written last and atomically, is never partial) */
    remove_outputs(&out);
  }
  ul_cli_signals_restore();
  if (code != UL_EXIT_OK) goto done;

  if (frames_dir) {
    printf("wrote %ld frame%s (%dx%d, t = %.4g..%.4g s at %d fps) to %s/\n", nframes,
           nframes == 1 ? "" : "s", r.width, r.height, r.t0, r.t1, r.fps, frames_dir);
  }
  if (video) {
    printf("wrote %s (%ld frames, %.2f s at %d fps, %dx%d H.264)\n", video, nframes,
           nframes / (double)r.fps, r.fps, r.width, r.height);
  }
  if (o.strobe) {
    printf("wrote %s (%d postures, t = %.4g..%.4g s, %dx%d)\n", o.strobe, o.poses,
           ulr_strobe_time(tr, s0, s1, 0, o.poses), ulr_strobe_time(tr, s0, s1, o.poses - 1, o.poses),
           r.width, r.height);
  }
  code = ul_cli_stdout_check(CMD);

done:
  for (int i = 0; i < nruns; ++i) ul_trajectory_destroy(&runs[i].traj);
  return code;
}

/* The command module's entry point (cli.h). */
int undulab_command(int argc, char** argv);

int undulab_command(int argc, char** argv) { return render_main(argc, argv); }
