/* undulab figure: the paper's figures 4-9 (and any figure described the same way) as
 * PNG, SVG or PDF plots: parse, then the figure library (ul/figure.h) for the preset,
 * each panel's sweep (run or reused from its cached CSV through --resume,
 * sweep_file.c) and the drawing. `--all` redraws every preset into renders/figures/
 * (the one command that regenerates the README's figures). A command module
 * (undulab-figure.so): PLplot loads only for this command.
 *
 * Exit codes: 0 ok, 2 bad usage or preset, 3 failure (I/O, PLplot, no PLplot).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_util.h"
#include "sweep_cli.h"
#include "ul/figure.h"

#define CMD "figure"

static int copy_txt(char* dst, size_t sz, const char* src) {
  if (strlen(src) >= sz) return 0;
  strcpy(dst, src);
  return 1;
}

static int ensure_dir(const char* dir) {
  char buf[1024];
  if (!copy_txt(buf, sizeof buf, dir)) return 0;
  for (char* c = buf + 1; *c; ++c) {
    if (*c == '/') {
      *c = '\0';
      mkdir(buf, 0777);
      *c = '/';
    }
  }
  return mkdir(buf, 0777) == 0 || errno == EEXIST;
}

static int fail(ulStatus st, const char* err) {
  ul_cli_error(CMD, "%s", err);
  return st == UL_ERR_BACKEND || st == UL_ERR_NOMEM || st == UL_ERR_IO ? UL_EXIT_NUMERIC
                                                                         : UL_EXIT_USAGE;
}

/* Runs (or reuses) the sweep of one panel with engine e and returns the plotted values
 * and the distance of every point (reversed runs have distance < 0). */
static int panel_data(const char* data_dir, const ulfPreset* p, const ulfPanel* pn,
                      const ulfArgs* a, const uleEngine* e, int overlay, int threads, int quiet,
                      ulwPlan* plan, double** y, double** dist) {
  char err[1024] = "";
  ulStatus st = ulf_panel_plan(p, pn, a, overlay ? e : NULL, overlay, plan, err, sizeof err);
  if (st != UL_OK) return fail(st, err);
  char path[1200], suffix[ULE_NAME_MAX + 1] = "";
  if (overlay) snprintf(suffix, sizeof suffix, "_%s", e->name);
  snprintf(path, sizeof path, "%s/%s_%s%s_%016llx.csv", data_dir, p->study, pn->label, suffix,
           ulf_panel_hash(p, pn, a));
  /* A cache of another grid (other resolution) cannot be resumed: start it afresh. */
  {
    size_t total = ulw_plan_total(plan);
    char** rows = calloc(total, sizeof *rows);
    if (!rows) return UL_EXIT_NUMERIC;
    if (ulw_rows_load(plan, path, rows, NULL, 0) != UL_OK) remove(path);
    ulw_rows_free(rows, total);
    free(rows);
  }
  char label[160];
  snprintf(label, sizeof label, "undulab figure: %s panel %s%s%s%s", p->study, pn->label,
           overlay ? " (" : "", overlay ? e->name : "", overlay ? ")" : "");
  ulCliSweepOpts o = {threads, 1, quiet, label};
  int rc = ul_cli_sweep_file(CMD, plan, path, &o, NULL);
  if (rc != UL_EXIT_OK) return rc;
  *y = malloc(ulw_plan_total(plan) * sizeof **y);
  *dist = malloc(ulw_plan_total(plan) * sizeof **dist);
  if (!*y || !*dist) return UL_EXIT_NUMERIC;
  const ulwEngine ei = overlay ? ule_engine_index(e) : ULW_ENGINE_NATIVE;
  st = ulf_read_metric(plan, path, ei, p->metric, *y, err, sizeof err);
  if (st == UL_OK) st = ulf_read_metric(plan, path, ei, "distance", *dist, err, sizeof err);
  return st == UL_OK ? UL_EXIT_OK : fail(st, err);
}

/* Wall time of the whole study of a preset (every panel) at each thread count. */
static int bench(const ulfPreset* p, const ulfArgs* a, const char* thread_list) {
  char buf[128];
  if (!copy_txt(buf, sizeof buf, thread_list)) return UL_EXIT_USAGE;
  /* every count is checked before anything runs */
  {
    char check[128];
    char* save = NULL;
    copy_txt(check, sizeof check, thread_list);
    for (char* t = strtok_r(check, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
      long n = 0;
      if (ul_cli_parse_long(t, 1, 1024, &n) != 0) {
        ul_cli_error(CMD, "--bench-threads: bad thread count '%s' (each an integer 1..1024)", t);
        return UL_EXIT_USAGE;
      }
    }
  }
  size_t points = 0;
  for (int k = 0; k < p->npanels; ++k) {
    char err[1024] = "";
    ulwPlan plan;
    ulStatus st = ulf_panel_plan(p, &p->panels[k], a, NULL, 0, &plan, err, sizeof err);
    if (st != UL_OK) return fail(st, err);
    points += ulw_plan_total(&plan);
    ulw_plan_destroy(&plan);
  }
  double t1 = 0;
  printf("benchmark: %s, %d panels, %zu runs (native)\n", p->title, p->npanels, points);
  for (int i = 0; i < a->nsets; ++i) printf("  --set %s\n", a->sets[i]);
  printf("%8s %12s %12s %10s\n", "threads", "wall [s]", "runs/s", "speed-up");
  char* save = NULL;
  for (char* t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
    long threads = 0;
    if (ul_cli_parse_long(t, 1, 1024, &threads) != 0) {
      ul_cli_error(CMD, "--bench-threads: bad thread count '%s' (each an integer 1..1024)", t);
      return UL_EXIT_USAGE;
    }
    ulfBench b;
    char err[1024] = "";
    ulStatus st = ulf_bench(p, a, (int)threads, &b, err, sizeof err);
    if (st != UL_OK) return fail(st, err);
    if (t1 == 0) t1 = b.wall;
    printf("%8ld %12.2f %12.1f %10.2f   (%zu failed points)\n", threads, b.wall,
           (double)points / b.wall, t1 / b.wall, b.failed);
    for (int k = 0; k < p->npanels; ++k) {
      printf("%8s panel %s (%s): %.2f s\n", "", p->panels[k].label, p->panels[k].title,
             b.panel_wall[k]);
    }
    fflush(stdout);
  }
  return UL_EXIT_OK;
}

typedef struct Sets {
  const char* v[UL_CLI_MAX_SETS];
  int n;
} Sets;

static int take_set(const char* cmd, const char* opt, const char* v, void* target) {
  (void)opt;
  Sets* s = target;
  if (s->n == UL_CLI_MAX_SETS) {
    ul_cli_error(cmd, "more than %d --set overrides", UL_CLI_MAX_SETS);
    return -1;
  }
  s->v[s->n++] = v;
  return 0;
}

static int take_count(const char* cmd, const char* opt, const char* v, void* target) {
  long n = 0;
  if (ul_cli_parse_long(v, 1, 100000, &n) != 0) {
    ul_cli_error(cmd, "%s: expected a positive integer, got '%s'", opt, v);
    return -1;
  }
  if (strcmp(opt, "--points") == 0 && n < 2) {
    ul_cli_error(cmd, "--points %s: a curve needs at least 2 points", v);
    return -1;
  }
  *(int*)target = (int)n;
  return 0;
}

typedef struct Size {
  int w, h;
} Size;

static int take_size(const char* cmd, const char* opt, const char* v, void* target) {
  Size* sz = target;
  char tail = 0;
  (void)opt;
  if (sscanf(v, "%dx%d%c", &sz->w, &sz->h, &tail) != 2 || sz->w < 200 || sz->w > 8000 ||
      sz->h < 200 || sz->h > 8000) {
    ul_cli_error(cmd, "--size must be WIDTHxHEIGHT, each 200..8000 (got '%s')", v);
    return -1;
  }
  return 0;
}

static int take_name(const char* cmd, const char* arg, void* user) {
  const char** name = user;
  if (*name) {
    ul_cli_error(cmd, "one figure at a time (got '%s' and '%s')", *name, arg);
    return -1;
  }
  *name = arg;
  return 0;
}

static void usage(FILE* f) {
  fprintf(f,
          "usage: undulab figure NAME [--out FILE.png|.svg|.pdf] [--size WxH] [--points N]\n"
          "                      [--overlay N] [--overlay-engine NAME]\n"
          "                      [--set section.key=value]... [--threads N] [--data DIR] [--quiet]\n"
          "       undulab figure --all [--dir DIR] [--points N] [--set ...] [...]\n"
          "       undulab figure NAME --bench [--bench-threads 1,2] [--points N] [--set ...]\n"
          "       undulab figure --list\n"
          "\n"
          "Plots a figure preset (scenes/figures/NAME.ini, or a path to a preset file): the\n"
          "paper's fig4 .. fig9 (COT and efficiency against body length and mass, dry and\n"
          "viscous, for each legend combination of the captions). Each panel is a sweep,\n"
          "cached as CSV in the data directory; figures with the same study (4/5, 6/7, 8/9)\n"
          "share the runs, and an interrupted figure resumes where it stopped. Reversed runs\n"
          "(distance < 0) are drawn apart from forward ones (a band under the panel on a log\n"
          "scale of |COT|, or crosses); a caption names the fixed parameters and any\n"
          "--points/--set/--overlay override, and the file carries it as metadata.\n"
          "\n"
          "options:\n"
          "  --out FILE          output; the extension chooses the format: .png, .svg or .pdf\n"
          "                      (default: renders/figures/NAME.png of the source tree from\n"
          "                      the build tree, NAME.png here from an install)\n"
          "  --all               every preset (--list) as renders/figures/NAME.png (or in --dir)\n"
          "  --dir DIR           with --all: the output directory\n"
          "  --size WxH          page size in pixels (PNG) or points (SVG, PDF), default 1200x840\n"
          "  --points N          x points per curve instead of the preset's, N >= 2 (coarser =\n"
          "                      faster; named on the figure)\n"
          "  --overlay N         also run another engine at N x points per curve and draw its\n"
          "                      values as markers on the native curves\n"
          "  --overlay-engine E  the engine of the overlay (default: %s)\n"
          "  --set k=v           extra scene override for every run (e.g. run.end=10)\n"
          "  --threads N         worker threads (default: online processors)\n"
          "  --data DIR          cache directory (default: data/ next to the output)\n"
          "  --bench             time the whole study (every panel, no cache, nothing plotted)\n"
          "                      at each of --bench-threads (default 1,2) and print speed-ups\n"
          "  --list              list the presets\n"
          "  --quiet             no progress on stderr\n"
          "\n"
          "exit codes: 0 ok, 2 bad usage or preset (unknown figure or extension, --points 1),\n"
          "3 failure (I/O, PLplot missing), 130/143 interrupted (128 + SIGINT/SIGTERM: the\n"
          "finished sweep rows stay cached, no figure file is left half-written)\n",
          ule_engine_count() > 1 ? ule_engine_at(1)->name : ule_engine_at(0)->name);
}

/* What every figure of one command shares. */
typedef struct Common {
  ulfArgs fa;
  const char* data_dir;       /* NULL: data/ next to the output */
  const uleEngine* overlay;   /* NULL: no overlay */
  int threads, quiet;
  Size size;
  const char* command;        /* the command line, for the file's metadata */
} Common;

/* The command line as one shell-quoted text (for the metadata of the file). */
static void command_text(int argc, char** argv, char* out, size_t sz) {
  ul_cli_command_text(argc, argv, out, sz);
}

/* The preset file of NAME (a name in scenes/figures or a path). 0, or exit code 2 with
 * the list of presets when NAME is not one of them. */
static int preset_path(const char* name, char* path, size_t sz) {
  if (strchr(name, '/') || strstr(name, ".ini")) {
    snprintf(path, sz, "%s", name);
    return 0;
  }
  snprintf(path, sz, "%s/figures/%s.ini", UL_SCENES_DIR, name);
  struct stat stt;
  if (stat(path, &stt) == 0) return 0;
  char names[1024] = "", dir[1024], err[1024] = "";
  snprintf(dir, sizeof dir, "%s/figures", UL_SCENES_DIR);
  ulf_preset_names(dir, names, sizeof names, err, sizeof err);
  ul_cli_error(CMD, "unknown figure '%s' (available: %s; or a path to a preset file)", name,
               names[0] ? names : "none");
  return UL_EXIT_USAGE;
}

/* One figure: the preset at preset_path, every panel's sweep, the file out. */
/* renders/figures of the source tree if the scenes are the source tree's (the build tree
   links them), 0 otherwise (an install) */
static int renders_dir(char* buf, size_t sz) {
  struct stat rst;
  snprintf(buf, sz, "%s/../renders", UL_SCENES_DIR);
  if (stat(buf, &rst) != 0 || !S_ISDIR(rst.st_mode)) return 0;
  snprintf(buf, sz, "%s/../renders/figures", UL_SCENES_DIR);
  return 1;
}

/* ulfPlotOpts.cancel: an interrupt abandons the finished figure before it is put in place */
static int plot_cancel(void* user) {
  (void)user;
  return ul_cli_interrupted();
}

static int draw_one(const char* preset_file, const char* out, const Common* cm) {
  ulfPreset* p = malloc(sizeof *p);
  if (!p) return UL_EXIT_NUMERIC;
  char err[1024] = "";
  ulStatus st = ulf_preset_load(preset_file, p, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    free(p);
    return UL_EXIT_USAGE;
  }
  char dir_buf[1200];
  const char* data_dir = cm->data_dir;
  snprintf(dir_buf, sizeof dir_buf, "%s", out);
  char* slash = strrchr(dir_buf, '/');
  if (slash) {
    *slash = '\0';
  } else {
    snprintf(dir_buf, sizeof dir_buf, ".");
  }
  if (!ensure_dir(dir_buf)) {
    ul_cli_error(CMD, "%s: cannot create the directory: %s", dir_buf, strerror(errno));
    free(p);
    return UL_EXIT_USAGE;
  }
  if (ul_cli_output_probe(CMD, "--out", out) != 0) { /* before the runs */
    free(p);
    return UL_EXIT_USAGE;
  }
  if (!data_dir) {
    size_t n = strlen(dir_buf);
    snprintf(dir_buf + n, sizeof dir_buf - n, "/data");
    data_dir = dir_buf;
  }
  if (!ensure_dir(data_dir)) {
    ul_cli_error(CMD, "%s: cannot create the directory: %s", data_dir, strerror(errno));
    free(p);
    return UL_EXIT_USAGE;
  }
  ulwPlan* plans = calloc(ULF_MAX_PANELS, sizeof *plans);
  ulwPlan* oplans = calloc(ULF_MAX_PANELS, sizeof *oplans);
  double* ys[ULF_MAX_PANELS] = {0};
  double* ds[ULF_MAX_PANELS] = {0};
  double* oys[ULF_MAX_PANELS] = {0};
  double* ods[ULF_MAX_PANELS] = {0};
  int rc = UL_EXIT_OK;
  if (!plans || !oplans) rc = UL_EXIT_NUMERIC;
  for (int k = 0; rc == UL_EXIT_OK && k < p->npanels; ++k) {
    rc = panel_data(data_dir, p, &p->panels[k], &cm->fa, NULL, 0, cm->threads, cm->quiet,
                    &plans[k], &ys[k], &ds[k]);
    if (rc == UL_EXIT_OK && cm->overlay) {
      rc = panel_data(data_dir, p, &p->panels[k], &cm->fa, cm->overlay, 1, cm->threads, cm->quiet,
                      &oplans[k], &oys[k], &ods[k]);
    }
  }
  if (rc == UL_EXIT_OK) {
    ulfSeries series[ULF_MAX_PANELS], oseries[ULF_MAX_PANELS];
    for (int k = 0; k < p->npanels; ++k) {
      series[k] = (ulfSeries){&plans[k], ys[k], ds[k]};
      oseries[k] = (ulfSeries){&oplans[k], oys[k], ods[k]};
    }
    char log[2048] = "";
    ulfPlotOpts po = ulf_plot_opts_default();
    po.out = out;
    if (cm->size.w > 0) {
      po.width = cm->size.w;
      po.height = cm->size.h;
    }
    if (cm->overlay) {
      po.overlay = oseries;
      po.overlay_label = cm->overlay->label;
      po.overlay_engine = cm->overlay->name;
    }
    po.args = &cm->fa;
    po.command = cm->command;
    po.log = log;
    po.log_sz = sizeof log;
    po.cancel = plot_cancel;
    st = ul_cli_interrupted() ? UL_ERR_ARG : ulf_plot(p, series, &po, err, sizeof err);
    if (log[0]) ul_cli_error(CMD, "%s: PLplot said: %s", out, log);
    rc = ul_cli_interrupted() ? ul_cli_interrupt_exit(CMD) : st == UL_OK ? UL_EXIT_OK : fail(st, err);
    if (rc == UL_EXIT_OK && !cm->quiet) fprintf(stderr, "undulab figure: wrote %s\n", out);
  }
  for (int k = 0; k < ULF_MAX_PANELS; ++k) {
    if (plans) ulw_plan_destroy(&plans[k]);
    if (oplans) ulw_plan_destroy(&oplans[k]);
    free(ys[k]);
    free(ds[k]);
    free(oys[k]);
    free(ods[k]);
  }
  free(plans);
  free(oplans);
  free(p);
  return rc;
}

static int figure_main(int argc, char** argv) {
  const char* name = NULL;
  const char* out = NULL;
  const char* out_dir = NULL;
  const char* data_dir = NULL;
  const char* bench_threads = "1,2";
  const char* overlay_name = ule_engine_count() > 1 ? ule_engine_at(1)->name : ule_engine_at(0)->name;
  Sets sets;
  sets.n = 0;
  Common cm;
  memset(&cm, 0, sizeof cm);
  cm.fa.scenes_dir = UL_SCENES_DIR;
  int do_bench = 0, list = 0, all = 0;
  const ulCliOpt opts[] = {
      {"--list", UL_OPT_FLAG, &list, NULL},
      {"--all", UL_OPT_FLAG, &all, NULL},
      {"--quiet", UL_OPT_FLAG, &cm.quiet, NULL},
      {"--bench", UL_OPT_FLAG, &do_bench, NULL},
      {"--out", UL_OPT_TEXT, &out, NULL},
      {"--dir", UL_OPT_TEXT, &out_dir, NULL},
      {"--data", UL_OPT_TEXT, &data_dir, NULL},
      {"--bench-threads", UL_OPT_TEXT, &bench_threads, NULL},
      {"--overlay-engine", UL_OPT_TEXT, &overlay_name, NULL},
      {"--set", UL_OPT_CALL, &sets, take_set},
      {"--size", UL_OPT_CALL, &cm.size, take_size},
      {"--points", UL_OPT_CALL, &cm.fa.points, take_count},
      {"--overlay", UL_OPT_CALL, &cm.fa.overlay_points, take_count},
      {"--threads", UL_OPT_CALL, &cm.threads, take_count},
  };
  int rc = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), take_name, &name);
  if (rc == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (rc != UL_EXIT_OK) return rc;
  char presets_dir[1024], names[1024] = "", err[1024] = "";
  snprintf(presets_dir, sizeof presets_dir, "%s/figures", UL_SCENES_DIR);
  if (list) {
    if (ulf_preset_names(presets_dir, names, sizeof names, err, sizeof err) != UL_OK) {
      ul_cli_error(CMD, "%s", err);
      return UL_EXIT_NUMERIC;
    }
    printf("presets in %s: %s\n", presets_dir, names);
    return UL_EXIT_OK;
  }
  cm.fa.sets = sets.v;
  cm.fa.nsets = sets.n;
  cm.data_dir = data_dir;
  if (all && (name || out || do_bench)) {
    ul_cli_error(CMD, "--all draws every preset: no NAME, --out or --bench with it (--dir DIR "
                      "chooses where)");
    return UL_EXIT_USAGE;
  }
  if (out_dir && !all) {
    ul_cli_error(CMD, "--dir goes with --all (one figure: --out FILE)");
    return UL_EXIT_USAGE;
  }
  if (!all && !name) {
    ul_cli_error(CMD, "which figure? (--list, or --all; try 'undulab figure --help')");
    return UL_EXIT_USAGE;
  }
  if (out && ulf_format_of(out) < 0) {
    ul_cli_error(CMD, "--out %s: unknown format (the name must end in .png, .svg or .pdf)", out);
    return UL_EXIT_USAGE;
  }
  char preset_file[1024] = "";
  if (name && (rc = preset_path(name, preset_file, sizeof preset_file)) != 0) return rc;
  if (cm.fa.overlay_points > 0) {
    cm.overlay = ul_cli_engine(CMD, overlay_name, NULL, 0, &rc);
    if (!cm.overlay) return rc;
  }
  if (do_bench) {
    ulfPreset* p = malloc(sizeof *p);
    if (!p) return UL_EXIT_NUMERIC;
    ulStatus st = ulf_preset_load(preset_file, p, err, sizeof err);
    if (st != UL_OK) {
      ul_cli_error(CMD, "%s", err);
      free(p);
      return UL_EXIT_USAGE;
    }
    rc = bench(p, &cm.fa, bench_threads);
    free(p);
    return rc;
  }
  if (!ulf_have_plplot()) {
    ul_cli_error(CMD, "built without PLplot (install libplplot-dev plplot-driver-cairo and reconfigure)");
    return UL_EXIT_NUMERIC;
  }
  char command[4096];
  command_text(argc, argv, command, sizeof command);
  cm.command = command;
  if (!all) {
    const char* base = strrchr(name, '/') ? strrchr(name, '/') + 1 : name;
    char stem[256], out_buf[1200];
    snprintf(stem, sizeof stem, "%s", base);
    char* dot = strstr(stem, ".ini");
    if (dot) *dot = '\0';
    if (!out) {
      /* renders/figures/ of the source tree (from the build tree, whose scenes are a link
         to the source tree's), else (an install) the current directory */
      if (renders_dir(out_buf, sizeof out_buf)) {
        size_t n = strlen(out_buf);
        snprintf(out_buf + n, sizeof out_buf - n, "/%s.png", stem);
      } else {
        snprintf(out_buf, sizeof out_buf, "%s.png", stem);
      }
      out = out_buf;
    }
    return draw_one(preset_file, out, &cm);
  }
  /* every preset, in name order: 4/5, 6/7, 8/9 share their runs through the cache */
  if (ulf_preset_names(presets_dir, names, sizeof names, err, sizeof err) != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    return UL_EXIT_NUMERIC;
  }
  char dir[1024];
  if (out_dir) {
    snprintf(dir, sizeof dir, "%s", out_dir);
  } else if (!renders_dir(dir, sizeof dir)) {
    snprintf(dir, sizeof dir, ".");
  }
  char* save = NULL;
  for (char* t = strtok_r(names, " ", &save); t && rc == UL_EXIT_OK; t = strtok_r(NULL, " ", &save)) {
    char file[1200], out_file[1200];
    snprintf(file, sizeof file, "%s/%s.ini", presets_dir, t);
    snprintf(out_file, sizeof out_file, "%s/%s.png", dir, t);
    rc = draw_one(file, out_file, &cm);
  }
  return rc;
}

/* The command module's entry point (cli.h). */
int undulab_command(int argc, char** argv);

int undulab_command(int argc, char** argv) {
  ul_cli_signals_catch(); /* SIGINT, SIGTERM: stop between points and before renames */
  int rc = figure_main(argc, argv);
  ul_cli_signals_restore();
  return rc;
}
