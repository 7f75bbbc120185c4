/* undulab figure: the paper's figures 4-9 (and any figure described the same way) as
 * PNG plots: parse, then the figure library (ul/figure.h) for the preset, each panel's
 * sweep (run or reused from its cached CSV through --resume, sweep_file.c) and the
 * drawing. A command module (undulab-figure.so): PLplot loads only for this command.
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

/* Runs (or reuses) the sweep of one panel with engine e and returns the plotted values. */
static int panel_data(const char* data_dir, const ulfPreset* p, const ulfPanel* pn,
                      const ulfArgs* a, const uleEngine* e, int overlay, int threads, int quiet,
                      ulwPlan* plan, double** y) {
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
  if (!*y) return UL_EXIT_NUMERIC;
  st = ulf_read_metric(plan, path, overlay ? ule_engine_index(e) : ULW_ENGINE_NATIVE, p->metric,
                       *y, err, sizeof err);
  return st == UL_OK ? UL_EXIT_OK : fail(st, err);
}

/* Wall time of the whole study of a preset (every panel) at each thread count. */
static int bench(const ulfPreset* p, const ulfArgs* a, const char* thread_list) {
  char buf[128];
  if (!copy_txt(buf, sizeof buf, thread_list)) return UL_EXIT_USAGE;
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
    int threads = atoi(t);
    if (threads < 1) {
      ul_cli_error(CMD, "--bench-threads: bad thread count '%s'", t);
      return UL_EXIT_USAGE;
    }
    ulfBench b;
    char err[1024] = "";
    ulStatus st = ulf_bench(p, a, threads, &b, err, sizeof err);
    if (st != UL_OK) return fail(st, err);
    if (t1 == 0) t1 = b.wall;
    printf("%8d %12.2f %12.1f %10.2f   (%zu failed points)\n", threads, b.wall,
           (double)points / b.wall, t1 / b.wall, b.failed);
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
  const long lo = strcmp(opt, "--threads") == 0 ? 0 : 1;
  if (ul_cli_parse_long(v, lo, 100000, &n) != 0) {
    ul_cli_error(cmd, "%s: expected a positive integer, got '%s'", opt, v);
    return -1;
  }
  *(int*)target = (int)n;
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
          "usage: undulab figure NAME [--out FILE.png] [--points N] [--overlay N]\n"
          "                      [--overlay-engine NAME] [--set section.key=value]...\n"
          "                      [--threads N] [--data DIR] [--quiet]\n"
          "       undulab figure NAME --bench [--bench-threads 1,2] [--points N] [--set ...]\n"
          "       undulab figure --list\n"
          "\n"
          "Plots a figure preset (scenes/figures/NAME.ini, or a path to a preset file): the\n"
          "paper's fig4 .. fig9 (COT and efficiency against body length and mass, dry and\n"
          "viscous, for each legend combination of the captions). Each panel is a sweep,\n"
          "cached as CSV in the data directory; figures with the same study (4/5, 6/7, 8/9)\n"
          "share the runs, and an interrupted figure resumes where it stopped.\n"
          "\n"
          "options:\n"
          "  --out FILE.png      output (default: renders/figures/NAME.png of the source tree\n"
          "                      from the build tree, NAME.png here from an install)\n"
          "  --points N          x points per curve instead of the preset's (coarser = faster)\n"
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
          "exit codes: 0 ok, 2 bad usage or preset, 3 failure (I/O, PLplot missing)\n",
          ule_engine_count() > 1 ? ule_engine_at(1)->name : ule_engine_at(0)->name);
}

static int figure_main(int argc, char** argv) {
  const char* name = NULL;
  const char* out = NULL;
  const char* data_dir = NULL;
  const char* bench_threads = "1,2";
  const char* overlay_name = ule_engine_count() > 1 ? ule_engine_at(1)->name : ule_engine_at(0)->name;
  Sets sets;
  sets.n = 0;
  ulfArgs fa;
  memset(&fa, 0, sizeof fa);
  fa.scenes_dir = UL_SCENES_DIR;
  int threads = 0, quiet = 0, do_bench = 0, list = 0;
  const ulCliOpt opts[] = {
      {"--list", UL_OPT_FLAG, &list, NULL},
      {"--quiet", UL_OPT_FLAG, &quiet, NULL},
      {"--bench", UL_OPT_FLAG, &do_bench, NULL},
      {"--out", UL_OPT_TEXT, &out, NULL},
      {"--data", UL_OPT_TEXT, &data_dir, NULL},
      {"--bench-threads", UL_OPT_TEXT, &bench_threads, NULL},
      {"--overlay-engine", UL_OPT_TEXT, &overlay_name, NULL},
      {"--set", UL_OPT_CALL, &sets, take_set},
      {"--points", UL_OPT_CALL, &fa.points, take_count},
      {"--overlay", UL_OPT_CALL, &fa.overlay_points, take_count},
      {"--threads", UL_OPT_CALL, &threads, take_count},
  };
  int rc = ul_cli_parse(CMD, argc, argv, opts, (int)(sizeof opts / sizeof opts[0]), take_name, &name);
  if (rc == UL_CLI_HELP) {
    usage(stdout);
    return UL_EXIT_OK;
  }
  if (rc != UL_EXIT_OK) return rc;
  if (list) {
    printf("presets in %s/figures: fig4 fig5 fig6 fig7 fig8 fig9\n", UL_SCENES_DIR);
    return UL_EXIT_OK;
  }
  fa.sets = sets.v;
  fa.nsets = sets.n;
  if (!name) {
    ul_cli_error(CMD, "which figure? (fig4 .. fig9; try 'undulab figure --help')");
    return UL_EXIT_USAGE;
  }
  const uleEngine* overlay = NULL;
  if (fa.overlay_points > 0) {
    overlay = ul_cli_engine(CMD, overlay_name, NULL, 0, &rc);
    if (!overlay) return rc;
  }
  char preset_path[1024];
  if (strchr(name, '/') || strstr(name, ".ini")) {
    snprintf(preset_path, sizeof preset_path, "%s", name);
  } else {
    snprintf(preset_path, sizeof preset_path, "%s/figures/%s.ini", UL_SCENES_DIR, name);
  }
  ulfPreset* p = malloc(sizeof *p);
  if (!p) return UL_EXIT_NUMERIC;
  char err[1024] = "";
  ulStatus st = ulf_preset_load(preset_path, p, err, sizeof err);
  if (st != UL_OK) {
    ul_cli_error(CMD, "%s", err);
    free(p);
    return UL_EXIT_USAGE;
  }
  if (do_bench) {
    rc = bench(p, &fa, bench_threads);
    free(p);
    return rc;
  }
  if (!ulf_have_plplot()) {
    ul_cli_error(CMD, "built without PLplot (install libplplot-dev plplot-driver-cairo and reconfigure)");
    free(p);
    return UL_EXIT_NUMERIC;
  }
  const char* base = strrchr(name, '/') ? strrchr(name, '/') + 1 : name;
  char stem[256];
  snprintf(stem, sizeof stem, "%s", base);
  char* dot = strstr(stem, ".ini");
  if (dot) *dot = '\0';
  char out_buf[1200], dir_buf[1200];
  if (!out) {
    /* renders/figures/ of the source tree (from the build tree, whose scenes are a link
       to the source tree's), else (an install) the current directory */
    struct stat rst;
    snprintf(out_buf, sizeof out_buf, "%s/../renders", UL_SCENES_DIR);
    if (stat(out_buf, &rst) == 0 && S_ISDIR(rst.st_mode)) {
      snprintf(out_buf, sizeof out_buf, "%s/../renders/figures/%s.png", UL_SCENES_DIR, stem);
    } else {
      snprintf(out_buf, sizeof out_buf, "%s.png", stem);
    }
    out = out_buf;
  }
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
  double* oys[ULF_MAX_PANELS] = {0};
  if (!plans || !oplans) rc = UL_EXIT_NUMERIC;
  for (int k = 0; rc == UL_EXIT_OK && k < p->npanels; ++k) {
    rc = panel_data(data_dir, p, &p->panels[k], &fa, NULL, 0, threads, quiet, &plans[k], &ys[k]);
    if (rc == UL_EXIT_OK && overlay) {
      rc = panel_data(data_dir, p, &p->panels[k], &fa, overlay, 1, threads, quiet, &oplans[k], &oys[k]);
    }
  }
  if (rc == UL_EXIT_OK) {
    st = ulf_plot(out, p, plans, ys, oplans, oys, overlay ? overlay->label : NULL, err, sizeof err);
    rc = st == UL_OK ? UL_EXIT_OK : fail(st, err);
    if (rc == UL_EXIT_OK && !quiet) fprintf(stderr, "undulab figure: wrote %s\n", out);
  }
  for (int k = 0; k < ULF_MAX_PANELS; ++k) {
    if (plans) ulw_plan_destroy(&plans[k]);
    if (oplans) ulw_plan_destroy(&oplans[k]);
    free(ys[k]);
    free(oys[k]);
  }
  free(plans);
  free(oplans);
  free(p);
  return rc;
}

/* The command module's entry point (cli.h). */
int undulab_command(int argc, char** argv);

int undulab_command(int argc, char** argv) { return figure_main(argc, argv); }
