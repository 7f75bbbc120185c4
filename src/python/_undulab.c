/* undulab._undulab: the C side of the Python module `undulab` (src/python/undulab/).
 *
 * Each entry point does what the matching `undulab` command does after parsing its
 * options, with the same library calls in the same order and the same messages:
 *   run     -> the text `undulab run --json` prints (ulc_run_json), and the trajectory
 *              table of `--trajectory` as doubles (ulc_trajectory_row)
 *   sweep   -> the CSV header and rows `undulab sweep` prints (ulw_csv_header/_row)
 *   compare -> the document `undulab compare --format json` prints (ulc_write_*)
 *   optimize -> the document `undulab optimize --json` prints (ulo_result_json)
 * The Python layer parses these texts (json, csv): the numbers are printed with %.17g by
 * the one writer the program uses, and read back they are the same doubles. A failure
 * raises _undulab.Failure(exit_code, message): the exit code and the message (without
 * its "undulab CMD: " prefix) the program gives for the same input.
 *
 * Every call copies its arguments into C memory, then releases the GIL for all of the
 * library work (loading, running, writing into memory), so that Python threads run in
 * parallel; Python objects are made after the GIL is taken back.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ul/compare.h"
#include "ul/engine.h"
#include "ul/metrics.h"
#include "ul/optimize.h"
#include "ul/scene.h"
#include "ul/sweep.h"
#include "ul/version.h"

#define MSG_MAX 4096

static PyObject* g_failure; /* _undulab.Failure */

/* ---- results of a call made without the GIL -------------------------------------------- */

typedef struct Outcome {
  int code;          /* exit code of the program: 0 ok, 2 bad input, 3 failure */
  char msg[MSG_MAX]; /* the program's message(s) when code != 0, one per line */
} Outcome;

static void outcome_fail(Outcome* o, int code, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Sets the outcome's code (the first failure decides, as in the program) and appends a
 * message line. */
static void outcome_fail(Outcome* o, int code, const char* fmt, ...) {
  if (o->code == 0) o->code = code;
  size_t n = strlen(o->msg);
  if (n > 0 && n + 1 < sizeof o->msg) o->msg[n++] = '\n';
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(o->msg + n, sizeof o->msg - n, fmt, ap);
  va_end(ap);
}

/* The program's exit code for a library status (src/cli, ul_cli_exit_code). */
static int exit_code(ulStatus s) {
  switch (s) {
    case UL_OK: return 0;
    case UL_ERR_ARG: case UL_ERR_IO: case UL_ERR_PARSE: case UL_ERR_RANGE: return 2;
    default: return 3;
  }
}

static PyObject* raise_outcome(const Outcome* o) {
  PyObject* args = Py_BuildValue("(is)", o->code, o->msg);
  if (args) {
    PyErr_SetObject(g_failure, args);
    Py_DECREF(args);
  }
  return NULL;
}

/* ---- arguments --------------------------------------------------------------------------- */

/* C copies of Python strings, freed together. */
typedef struct Strings {
  char** v;
  int n;
} Strings;

static void strings_free(Strings* s) {
  for (int i = 0; i < s->n; ++i) free(s->v[i]);
  free(s->v);
  s->v = NULL;
  s->n = 0;
}

/* Copies a str (or None -> NULL) into *out. 0 ok, -1 with a Python error set. */
static int copy_str(PyObject* obj, char** out, const char* what) {
  *out = NULL;
  if (obj == Py_None) return 0;
  if (!PyUnicode_Check(obj)) {
    PyErr_Format(PyExc_TypeError, "%s must be a str, not %.80s", what, Py_TYPE(obj)->tp_name);
    return -1;
  }
  const char* s = PyUnicode_AsUTF8(obj);
  if (!s) return -1;
  *out = strdup(s);
  if (!*out) {
    PyErr_NoMemory();
    return -1;
  }
  return 0;
}

/* Copies a list or tuple of str (None entries stay NULL) into out. 0 ok, -1 error set. */
static int copy_strs(PyObject* seq, Strings* out, const char* what) {
  out->v = NULL;
  out->n = 0;
  PyObject* fast = PySequence_Fast(seq, "expected a list of str");
  if (!fast) return -1;
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
  out->v = calloc((size_t)(n > 0 ? n : 1), sizeof *out->v);
  if (!out->v) {
    Py_DECREF(fast);
    PyErr_NoMemory();
    return -1;
  }
  for (Py_ssize_t i = 0; i < n; ++i) {
    if (copy_str(PySequence_Fast_GET_ITEM(fast, i), &out->v[i], what) != 0) {
      out->n = (int)i;
      strings_free(out);
      Py_DECREF(fast);
      return -1;
    }
  }
  out->n = (int)n;
  Py_DECREF(fast);
  return 0;
}

/* A memory stream for the writers; the text is owned by the caller (free). */
typedef struct Text {
  char* buf;
  size_t len;
  FILE* f;
} Text;

static int text_open(Text* t) {
  t->buf = NULL;
  t->len = 0;
  t->f = open_memstream(&t->buf, &t->len);
  return t->f != NULL;
}

static int text_close(Text* t) {
  int ok = 1;
  if (t->f) ok = fclose(t->f) == 0;
  t->f = NULL;
  return ok && t->buf != NULL;
}

/* ---- run --------------------------------------------------------------------------------- */

typedef struct RunJob {
  /* in */
  const char* scene;
  const char* engine;
  const char* const* sets;
  int nsets;
  int want_traj;
  /* out */
  Outcome o;
  Text json;
  int ncols;
  char (*names)[32];
  double* table; /* count x ncols */
  size_t count;
} RunJob;

/* `undulab run --json [--trajectory]` after its options: src/cli/cmd_run.c. */
static void run_job(RunJob* j) {
  ulsScene* sc = malloc(sizeof *sc);
  ulResult* result = malloc(sizeof *result);
  uleInfo* info = malloc(sizeof *info);
  ulTrajectory traj;
  ul_trajectory_init(&traj, 1);
  char err[1024] = "";
  if (!sc || !result || !info) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  /* the engine must exist before the scene is read */
  const uleEngine* e = NULL;
  char variant[ULE_VALUE_MAX] = "";
  if (ule_spec_parse(j->engine, &e, variant, sizeof variant, err, sizeof err) != UL_OK ||
      variant[0]) {
    char names[512];
    ule_engine_names(0, names, sizeof names);
    outcome_fail(&j->o, 2, "unknown engine '%s' (available: %s)", j->engine, names);
    goto done;
  }
  ulStatus st = uls_scene_open(j->scene, (const char* const*)j->sets, j->nsets, 1, sc, err, sizeof err);
  if (st != UL_OK) {
    outcome_fail(&j->o, exit_code(st), "%s", err[0] ? err : ul_status_str(st));
    goto done;
  }
  /* and be available (its module loads) before anything runs */
  if (!ule_engine_available(e, err, sizeof err)) {
    outcome_fail(&j->o, 3, "engine '%s' is not available: %s", j->engine, err);
    goto done;
  }
  ul_trajectory_init(&traj, sc->params.nlink);
  err[0] = '\0';
  st = uls_scene_run(sc, e, NULL, NULL, j->want_traj ? &traj : NULL, NULL, NULL, result, info,
                     err, sizeof err);
  if (st != UL_OK) {
    outcome_fail(&j->o, exit_code(st), "%s: %s: %s", sc->path[0] ? sc->path : "default scene",
                 ul_status_str(st), err[0] ? err : "(no message)");
    goto done;
  }
  /* the JSON the program prints */
  if (!text_open(&j->json)) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  ulc_run_json(j->json.f, e, sc, result, info);
  if (!text_close(&j->json)) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  /* the trajectory table of --trajectory, as doubles */
  if (j->want_traj) {
    /* the table of --trajectory (the stick flags, where the engine keeps them, as 0.0 / 1.0) */
    const int stick = e->stick_slip;
    j->ncols = ulc_trajectory_ncols(&sc->params, stick);
    j->names = calloc((size_t)j->ncols, sizeof *j->names);
    j->table = malloc((traj.count ? traj.count : 1) * (size_t)j->ncols * sizeof *j->table);
    if (!j->names || !j->table) {
      outcome_fail(&j->o, 3, "out of memory");
      goto done;
    }
    for (int c = 0; c < j->ncols; ++c) {
      ulc_trajectory_column(&sc->params, stick, c, j->names[c], sizeof j->names[c]);
    }
    for (size_t k = 0; k < traj.count; ++k) {
      ulc_trajectory_row(&sc->params, stick, &traj.samples[k], j->table + k * (size_t)j->ncols);
    }
    j->count = traj.count;
  }
done:
  ul_trajectory_destroy(&traj);
  free(info);
  free(result);
  free(sc);
}

static PyObject* py_run(PyObject* self, PyObject* args) {
  (void)self;
  PyObject *scene_o, *engine_o, *sets_o;
  int want_traj = 0;
  if (!PyArg_ParseTuple(args, "OOOp:run", &scene_o, &engine_o, &sets_o, &want_traj)) return NULL;
  RunJob j;
  memset(&j, 0, sizeof j);
  char *scene = NULL, *engine = NULL;
  Strings sets = {NULL, 0};
  PyObject* ret = NULL;
  if (copy_str(scene_o, &scene, "scene") != 0 || copy_str(engine_o, &engine, "engine") != 0 ||
      copy_strs(sets_o, &sets, "an override") != 0) {
    goto done;
  }
  if (!engine) {
    PyErr_SetString(PyExc_TypeError, "engine must be a str");
    goto done;
  }
  j.scene = scene;
  j.engine = engine;
  j.sets = (const char* const*)sets.v;
  j.nsets = sets.n;
  j.want_traj = want_traj;
  Py_BEGIN_ALLOW_THREADS
  run_job(&j);
  Py_END_ALLOW_THREADS
  if (j.o.code != 0) {
    raise_outcome(&j.o);
    goto done;
  }
  PyObject* json = PyUnicode_FromStringAndSize(j.json.buf, (Py_ssize_t)j.json.len);
  if (!json) goto done;
  if (!want_traj) {
    ret = Py_BuildValue("(NO)", json, Py_None);
    goto done;
  }
  PyObject* names = PyList_New(j.ncols);
  PyObject* data = PyBytes_FromStringAndSize((const char*)j.table,
                                             (Py_ssize_t)(j.count * (size_t)j.ncols * sizeof(double)));
  for (int c = 0; names && c < j.ncols; ++c) {
    PyObject* s = PyUnicode_FromString(j.names[c]);
    if (!s) {
      Py_CLEAR(names);
      break;
    }
    PyList_SET_ITEM(names, c, s);
  }
  if (!names || !data) {
    Py_XDECREF(names);
    Py_XDECREF(data);
    Py_DECREF(json);
    goto done;
  }
  ret = Py_BuildValue("(N(NnN))", json, names, (Py_ssize_t)j.count, data);
done:
  free(j.json.buf);
  free(j.names);
  free(j.table);
  strings_free(&sets);
  free(scene);
  free(engine);
  return ret;
}

/* ---- sweep ------------------------------------------------------------------------------- */

typedef struct SweepJob {
  /* in */
  const char* scene;
  const char* const* sets;
  int nsets;
  const char* const* vary;
  int nvary;
  const char* engines;
  int threads;
  int log_default;
  /* out */
  Outcome o;
  char* header;
  char** rows; /* total, in grid order */
  size_t total;
} SweepJob;

static int keep_row(const ulwPoint* pt, const char* row, void* user) {
  SweepJob* j = user;
  if (pt->index >= j->total) return 1;
  if (!j->rows[pt->index]) j->rows[pt->index] = strdup(row);
  return j->rows[pt->index] == NULL; /* out of memory: stop */
}

/* `undulab sweep` after its options, serial or threaded, to stdout: src/cli/cmd_sweep.c,
 * sweep_file.c. */
static void sweep_job(SweepJob* j) {
  ulsScene* base = malloc(sizeof *base);
  ulwPlan* plan = malloc(sizeof *plan);
  size_t* todo = NULL;
  char err[1024] = "";
  int plan_made = 0;
  if (!base || !plan) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  /* -1 (threads=None): every online processor; else 1..1024, the program's rule */
  if (j->threads == -1) {
    j->threads = 0;
  } else if (j->threads < 1 || j->threads > 1024) {
    outcome_fail(&j->o, 2,
                 "--threads: expected an integer 1..1024 (leave it out for all processors), got '%d'",
                 j->threads);
    goto done;
  }
  /* the base scene: file + --set, not finished (each point finishes its own copy) */
  ulStatus st = uls_scene_open(j->scene, (const char* const*)j->sets, j->nsets, 0, base, err, sizeof err);
  if (st != UL_OK) {
    outcome_fail(&j->o, exit_code(st), "%s", err[0] ? err : ul_status_str(st));
    goto done;
  }
  ulw_plan_init(plan, base);
  plan_made = 1;
  for (int k = 0; st == UL_OK && k < j->nvary; ++k) {
    st = ulw_plan_add_axis(plan, j->vary[k], j->log_default, err, sizeof err);
  }
  if (st == UL_OK) st = ulw_plan_engines(plan, j->engines, err, sizeof err);
  if (st == UL_OK) st = ulw_plan_check(plan, err, sizeof err);
  if (st != UL_OK) {
    outcome_fail(&j->o, (st == UL_ERR_NOMEM || st == UL_ERR_BACKEND) ? 3 : 2, "%s", err);
    goto done;
  }
  /* every point, rows kept in grid order */
  j->total = ulw_plan_total(plan);
  j->rows = calloc(j->total ? j->total : 1, sizeof *j->rows);
  j->header = malloc(ULW_ROW_MAX);
  todo = malloc((j->total ? j->total : 1) * sizeof *todo);
  if (!j->rows || !j->header || !todo) {
    outcome_fail(&j->o, 3, "out of memory (%zu points)", j->total);
    goto done;
  }
  /* the program's text: the comment lines of the plan, then the header */
  if (ulw_csv_preamble(plan, j->header, ULW_ROW_MAX) != UL_OK ||
      ulw_csv_header(plan, j->header + strlen(j->header), ULW_ROW_MAX - strlen(j->header)) != UL_OK) {
    outcome_fail(&j->o, 2, "too many columns for one CSV line");
    goto done;
  }
  for (size_t i = 0; i < j->total; ++i) todo[i] = i;
  st = ulw_run_list(plan, todo, j->total, j->threads, keep_row, j, err, sizeof err);
  if (st != UL_OK) outcome_fail(&j->o, 3, "%s", st == UL_ERR_ARG ? "out of memory" : err);
done:
  if (plan_made) ulw_plan_destroy(plan);
  free(todo);
  free(plan);
  free(base);
}

static PyObject* py_sweep(PyObject* self, PyObject* args) {
  (void)self;
  PyObject *scene_o, *sets_o, *vary_o, *engines_o;
  int threads = 0, log_default = 0;
  if (!PyArg_ParseTuple(args, "OOOOip:sweep", &scene_o, &sets_o, &vary_o, &engines_o, &threads,
                        &log_default)) {
    return NULL;
  }
  SweepJob j;
  memset(&j, 0, sizeof j);
  char *scene = NULL, *engines = NULL;
  Strings sets = {NULL, 0}, vary = {NULL, 0};
  PyObject* ret = NULL;
  if (copy_str(scene_o, &scene, "scene") != 0 || copy_strs(sets_o, &sets, "an override") != 0 ||
      copy_strs(vary_o, &vary, "an axis") != 0 || copy_str(engines_o, &engines, "engines") != 0) {
    goto done;
  }
  j.scene = scene;
  j.sets = (const char* const*)sets.v;
  j.nsets = sets.n;
  j.vary = (const char* const*)vary.v;
  j.nvary = vary.n;
  j.engines = engines ? engines : ule_engine_at(0)->name;
  j.threads = threads;
  j.log_default = log_default;
  Py_BEGIN_ALLOW_THREADS
  sweep_job(&j);
  Py_END_ALLOW_THREADS
  if (j.o.code != 0) {
    raise_outcome(&j.o);
    goto done;
  }
  {
    PyObject* rows = PyList_New((Py_ssize_t)j.total);
    for (size_t i = 0; rows && i < j.total; ++i) {
      PyObject* s = PyUnicode_FromString(j.rows[i] ? j.rows[i] : "");
      if (!s) {
        Py_CLEAR(rows);
        break;
      }
      PyList_SET_ITEM(rows, (Py_ssize_t)i, s);
    }
    if (rows) ret = Py_BuildValue("(sN)", j.header, rows);
  }
done:
  if (j.rows) {
    for (size_t i = 0; i < j.total; ++i) free(j.rows[i]);
  }
  free(j.rows);
  free(j.header);
  strings_free(&sets);
  strings_free(&vary);
  free(scene);
  free(engines);
  return ret;
}

/* ---- compare ----------------------------------------------------------------------------- */

#define MAX_SCENES 64
#define MAX_TOLS 64

typedef struct CompareJob {
  /* in */
  const char* const* scenes; /* NULL entries: the built-in default */
  int nscenes;
  const char* const* sets;
  int nsets;
  const char* engines; /* comma-separated */
  const char* const* tols;
  int ntols;
  int dt_levels; /* 0: no dt study */
  const char* native_law; /* --native-law: paired, scene, coulomb, tanh */
  /* out */
  Outcome o;
  Text json;
  int passed, failed;
} CompareJob;

/* --engines LIST: src/cli/cmd_compare.c, parse_engines. -1 after a message. */
static int parse_engines(Outcome* o, const char* list, ulcEngineSlot* slots) {
  int n = 0;
  const char* s = list;
  while (1) {
    const char* c = strchr(s, ',');
    size_t len = c ? (size_t)(c - s) : strlen(s);
    char name[ULC_NAME_MAX];
    if (len == 0 || len >= sizeof name) {
      outcome_fail(o, 2, "--engines '%s': empty or too long engine name", list);
      return -1;
    }
    memcpy(name, s, len);
    name[len] = '\0';
    if (n >= ULC_MAX_ENGINES) {
      outcome_fail(o, 2, "--engines '%s': at most %d engines", list, ULC_MAX_ENGINES);
      return -1;
    }
    char err[1024] = "";
    if (ulc_engine_make(name, 1.0, &slots[n], err, sizeof err) != UL_OK) {
      outcome_fail(o, 2, "%s", err);
      return -1;
    }
    for (int i = 0; i < n; ++i) {
      if (strcmp(slots[i].name, name) == 0) {
        outcome_fail(o, 2, "--engines '%s': engine '%s' given twice", list, name);
        return -1;
      }
    }
    ++n;
    if (!c) break;
    s = c + 1;
  }
  return n;
}

/* `undulab compare --format json` after its options: src/cli/cmd_compare.c. */
static void compare_job(CompareJob* j) {
  ulcTolerance tols[MAX_TOLS];
  ulcEngineSlot slots[ULC_MAX_ENGINES];
  ulsScene* scenes = NULL;
  ulcReport** reports = NULL;
  const int n_scenes = j->nscenes;
  char err[1024] = "";
  /* options, checked as they are parsed */
  if (j->ntols > MAX_TOLS) {
    outcome_fail(&j->o, 2, "more than %d --tolerance options", MAX_TOLS);
    return;
  }
  for (int i = 0; i < j->ntols; ++i) {
    if (ulc_tolerance_parse(j->tols[i], &tols[i], err, sizeof err) != UL_OK) {
      outcome_fail(&j->o, 2, "--tolerance %s", err);
      return;
    }
  }
  if (j->dt_levels != 0 && (j->dt_levels < 3 || j->dt_levels > ULC_MAX_DT)) {
    outcome_fail(&j->o, 2, "--dt-levels '%d': must be an integer 3..%d", j->dt_levels, ULC_MAX_DT);
    return;
  }
  if (n_scenes > MAX_SCENES) {
    outcome_fail(&j->o, 2, "more than %d scenes", MAX_SCENES);
    return;
  }
  ulcNativeLaw native_law = ULC_NATIVE_PAIRED;
  if (ulc_native_law_parse(j->native_law, &native_law) != UL_OK) {
    outcome_fail(&j->o, 2, "--native-law must be paired, scene, coulomb or tanh (got '%s')",
                 j->native_law);
    return;
  }
  const int n_eng = parse_engines(&j->o, j->engines, slots);
  if (n_eng < 0) return;

  /* every scene is loaded and checked before anything runs */
  scenes = calloc((size_t)n_scenes, sizeof *scenes);
  reports = calloc(2 * (size_t)n_scenes, sizeof *reports); /* at most two per scene */
  if (!scenes || !reports) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  for (int s = 0; s < n_scenes; ++s) {
    err[0] = '\0';
    ulStatus st = uls_scene_open(j->scenes[s], (const char* const*)j->sets, j->nsets, 1, &scenes[s],
                                 err, sizeof err);
    if (st != UL_OK) {
      outcome_fail(&j->o, exit_code(st), "%s", err[0] ? err : ul_status_str(st));
      goto done;
    }
  }
  for (int i = 0; i < n_eng; ++i) {
    char why[512] = "";
    if (!ule_engine_available(slots[i].e, why, sizeof why)) {
      outcome_fail(&j->o, 3, "engine '%s' is not available: %s", slots[i].name, why);
      goto done;
    }
  }

  /* run */
  const ulcEngine* engines[ULC_MAX_ENGINES];
  for (int i = 0; i < n_eng; ++i) engines[i] = &slots[i].engine;
  ulcOptions opt = ulc_options_default();
  opt.tolerances = tols;
  opt.n_tolerances = j->ntols;
  opt.dt_levels = j->dt_levels;
  opt.native_law = native_law;
  int bad_input = 0, engine_failed = 0;
  for (int s = 0; s < n_scenes; ++s) {
    const char* name = scenes[s].path[0] ? scenes[s].path : "default scene";
    int group[ULC_MAX_ENGINES];
    const int ng = ulc_pair_groups(&scenes[s], native_law, engines, n_eng, group);
    for (int g = 0; g < ng; ++g) {
      const ulcEngine* sub[ULC_MAX_ENGINES];
      int m = 0;
      for (int i = 0; i < n_eng; ++i) {
        if (i == 0 || group[i] == g) sub[m++] = engines[i];
      }
      ulStatus st = UL_OK;
      err[0] = '\0';
      ulcReport* rep = ulc_compare(&scenes[s], sub, m, &opt, &st, err, sizeof err);
      reports[2 * s + g] = rep;
      if (!rep) {
        outcome_fail(&j->o, exit_code(st), "%s: %s", name, err[0] ? err : ul_status_str(st));
        if (exit_code(st) == 2) {
          bad_input = 1;
        } else {
          engine_failed = 1;
        }
        continue;
      }
      j->passed += rep->n_passed;
      j->failed += rep->n_failed;
    }
  }
  if (bad_input || engine_failed) {
    j->o.code = bad_input ? 2 : 3; /* the program's exit code: bad input wins */
    goto done;
  }

  /* the JSON document */
  if (!text_open(&j->json)) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  int io_error = ulc_write_begin(j->json.f, ULC_FORMAT_JSON) != UL_OK;
  for (int s = 0, k = 0; s < 2 * n_scenes; ++s) {
    if (reports[s]) io_error |= ulc_write_report(j->json.f, ULC_FORMAT_JSON, reports[s], k++) != UL_OK;
  }
  io_error |= ulc_write_end(j->json.f, ULC_FORMAT_JSON, j->passed, j->failed) != UL_OK;
  if (!text_close(&j->json) || io_error) outcome_fail(&j->o, 3, "cannot write the report");
done:
  if (reports) {
    for (int s = 0; s < 2 * n_scenes; ++s) ulc_report_free(reports[s]);
  }
  free(reports);
  free(scenes);
}

static PyObject* py_compare(PyObject* self, PyObject* args) {
  (void)self;
  PyObject *scenes_o, *sets_o, *engines_o, *tols_o;
  int dt_levels = 0;
  const char* native_law = "paired";
  if (!PyArg_ParseTuple(args, "OOOOi|s:compare", &scenes_o, &sets_o, &engines_o, &tols_o, &dt_levels,
                        &native_law)) {
    return NULL;
  }
  CompareJob j;
  memset(&j, 0, sizeof j);
  Strings scenes = {NULL, 0}, sets = {NULL, 0}, tols = {NULL, 0};
  char* engines = NULL;
  PyObject* ret = NULL;
  if (copy_strs(scenes_o, &scenes, "scene") != 0 || copy_strs(sets_o, &sets, "an override") != 0 ||
      copy_str(engines_o, &engines, "engines") != 0 || copy_strs(tols_o, &tols, "a tolerance") != 0) {
    goto done;
  }
  if (!engines) {
    PyErr_SetString(PyExc_TypeError, "engines must be a str");
    goto done;
  }
  if (scenes.n == 0) {
    PyErr_SetString(PyExc_ValueError, "no scene");
    goto done;
  }
  j.scenes = (const char* const*)scenes.v;
  j.nscenes = scenes.n;
  j.sets = (const char* const*)sets.v;
  j.nsets = sets.n;
  j.engines = engines;
  j.tols = (const char* const*)tols.v;
  j.ntols = tols.n;
  j.dt_levels = dt_levels;
  j.native_law = native_law;
  Py_BEGIN_ALLOW_THREADS
  compare_job(&j);
  Py_END_ALLOW_THREADS
  if (j.o.code != 0) {
    raise_outcome(&j.o);
    goto done;
  }
  ret = PyUnicode_FromStringAndSize(j.json.buf, (Py_ssize_t)j.json.len);
done:
  free(j.json.buf);
  strings_free(&scenes);
  strings_free(&sets);
  strings_free(&tols);
  free(engines);
  return ret;
}

/* ---- optimize ---------------------------------------------------------------------------- */

#define OPT_MAX_SPECS 64 /* src/cli/cmd_optimize.c, MAX_SPECS */

typedef struct OptimizeJob {
  /* in */
  const char* const* scenes; /* none: the built-in default */
  int nscenes;
  const char* const* sets;
  int nsets;
  const char* const* vary;
  int nvary;
  const char* minimize; /* Nullable */
  const char* maximize; /* Nullable */
  const char* const* targets;
  int ntargets;
  const char* const* cons;
  int ncons;
  const char* const* from;
  int nfrom;
  const char* const* opts; /* option, value, option, value, ... (--starts 4 ...) */
  int nopts;               /* entries: twice the options */
  const char* engine;
  const char* history; /* Nullable */
  /* out */
  Outcome o;
  Text json;
} OptimizeJob;

/* `undulab optimize --json --quiet` after its options: src/cli/cmd_optimize.c. The exit-1
 * outcomes (a constraint not met, a target missed) are no failure: the document says so. */
static void optimize_job(OptimizeJob* j) {
  uloProblem pb;
  ulo_problem_init(&pb);
  uloResult res;
  memset(&res, 0, sizeof res);
  int solved = 0;
  ulsScene* sc = NULL;
  char err[2048] = "";
  /* the options, checked as the program parses them */
  uloOptions o;
  ulo_options_default(&o);
  double target_tol = ULO_DEFAULT_TARGET_TOL;
  for (int k = 0; k + 1 < j->nopts; k += 2) {
    if (ulo_option_parse(j->opts[k], j->opts[k + 1], &o, &target_tol, err, sizeof err) != UL_OK) {
      outcome_fail(&j->o, 2, "%s", err);
      goto done;
    }
  }
  const struct { const char* opt; int n; } counts[] = {
      {"--vary", j->nvary}, {"--target", j->ntargets}, {"--constraint", j->ncons}, {"--from", j->nfrom}};
  for (size_t k = 0; k < sizeof counts / sizeof counts[0]; ++k) {
    if (counts[k].n > OPT_MAX_SPECS) {
      outcome_fail(&j->o, 2, "%s: given more than %d times", counts[k].opt, OPT_MAX_SPECS);
      goto done;
    }
  }
  if (j->nscenes > ULO_MAX_SCENES) {
    outcome_fail(&j->o, 2, "at most %d scenes", ULO_MAX_SCENES);
    goto done;
  }
  /* the problem: everything that can be checked before a scene is read */
  ulStatus st = ulo_problem_parse(&pb, j->vary, j->nvary, j->minimize, j->maximize, j->targets,
                                  j->ntargets, j->cons, j->ncons, err, sizeof err);
  if (st != UL_OK) {
    outcome_fail(&j->o, 2, "%s", err);
    goto done;
  }
  /* the engine must exist (usage), then the scenes, then the engine must be available */
  const uleEngine* e = NULL;
  if (ule_spec_parse(j->engine, &e, pb.variant, sizeof pb.variant, err, sizeof err) != UL_OK) {
    outcome_fail(&j->o, 2, "--engine %s: %s", j->engine, err);
    goto done;
  }
  sc = malloc(sizeof *sc);
  if (!sc) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  for (int s = 0; s < (j->nscenes ? j->nscenes : 1); ++s) {
    err[0] = '\0';
    st = uls_scene_open(j->nscenes ? j->scenes[s] : NULL, j->sets, j->nsets, 0, sc, err, sizeof err);
    if (st != UL_OK) {
      outcome_fail(&j->o, exit_code(st), "%s", err[0] ? err : ul_status_str(st));
      goto done;
    }
    if (ulo_problem_add_scene(&pb, sc, err, sizeof err) != UL_OK) {
      outcome_fail(&j->o, 3, "%s", err);
      goto done;
    }
  }
  st = ulo_problem_check(&pb, err, sizeof err);
  if (st != UL_OK) {
    outcome_fail(&j->o, exit_code(st), "%s", err);
    goto done;
  }
  if (ulo_options_from(&pb, j->from, j->nfrom, &o, err, sizeof err) != UL_OK) {
    outcome_fail(&j->o, 2, "%s", err);
    goto done;
  }
  if (!ule_engine_available(e, err, sizeof err)) {
    outcome_fail(&j->o, 3, "engine '%s' is not available: %s", j->engine, err);
    goto done;
  }
  pb.engine = e;
  /* the history file must be possible before the search, as the program checks it
     (ul_cli_output_probe: a temporary file next to it, removed) */
  if (j->history) {
    char probe[4300];
    snprintf(probe, sizeof probe, "%s.tmp.%ld.probe", j->history, (long)getpid());
    FILE* pf = j->history[0] ? fopen(probe, "w") : NULL;
    if (!pf) {
      if (!j->history[0]) {
        outcome_fail(&j->o, 2, "--history needs a file name");
      } else {
        outcome_fail(&j->o, 2, "--history %s: cannot create: %s", j->history, strerror(errno));
      }
      goto done;
    }
    fclose(pf);
    unlink(probe);
  }
  /* the search */
  st = ulo_solve(&pb, &o, &res, err, sizeof err);
  solved = 1;
  if (st != UL_OK) {
    outcome_fail(&j->o, st == UL_ERR_ARG ? 2 : 3, "%s", err);
    goto done;
  }
  if (j->history && ulo_history_write(&pb, &res, j->history, err, sizeof err) != UL_OK) {
    outcome_fail(&j->o, 3, "--history: %s", err);
    goto done;
  }
  if (res.best < 0) {
    const char* why = res.nevals > 0 && res.eval[0].message ? res.eval[0].message : "";
    outcome_fail(&j->o, 3, "every run failed (%ld runs); the first: %s", res.nevals, why);
    goto done;
  }
  if (!text_open(&j->json)) {
    outcome_fail(&j->o, 3, "out of memory");
    goto done;
  }
  ulo_result_json(j->json.f, &pb, &res, o.seed, target_tol);
  if (!text_close(&j->json)) outcome_fail(&j->o, 3, "out of memory");
done:
  if (solved) ulo_result_destroy(&res);
  ulo_problem_destroy(&pb);
  free(sc);
}

static PyObject* py_optimize(PyObject* self, PyObject* args) {
  (void)self;
  PyObject *scenes_o, *sets_o, *vary_o, *min_o, *max_o, *targets_o, *cons_o, *from_o, *opts_o,
      *engine_o, *history_o;
  if (!PyArg_ParseTuple(args, "OOOOOOOOOOO:optimize", &scenes_o, &sets_o, &vary_o, &min_o, &max_o,
                        &targets_o, &cons_o, &from_o, &opts_o, &engine_o, &history_o)) {
    return NULL;
  }
  OptimizeJob j;
  memset(&j, 0, sizeof j);
  Strings scenes = {NULL, 0}, sets = {NULL, 0}, vary = {NULL, 0}, targets = {NULL, 0},
          cons = {NULL, 0}, from = {NULL, 0}, opts = {NULL, 0};
  char *minimize = NULL, *maximize = NULL, *engine = NULL, *history = NULL;
  PyObject* ret = NULL;
  if (copy_strs(scenes_o, &scenes, "scene") != 0 || copy_strs(sets_o, &sets, "an override") != 0 ||
      copy_strs(vary_o, &vary, "a varied key") != 0 || copy_str(min_o, &minimize, "minimize") != 0 ||
      copy_str(max_o, &maximize, "maximize") != 0 || copy_strs(targets_o, &targets, "a target") != 0 ||
      copy_strs(cons_o, &cons, "a constraint") != 0 || copy_strs(from_o, &from, "a start value") != 0 ||
      copy_strs(opts_o, &opts, "an option") != 0 || copy_str(engine_o, &engine, "engine") != 0 ||
      copy_str(history_o, &history, "history") != 0) {
    goto done;
  }
  if (!engine) {
    PyErr_SetString(PyExc_TypeError, "engine must be a str");
    goto done;
  }
  for (int i = 0; i < sets.n; ++i) {
    if (!sets.v[i]) {
      PyErr_SetString(PyExc_TypeError, "an override must be a str");
      goto done;
    }
  }
  j.scenes = (const char* const*)scenes.v;
  j.nscenes = scenes.n;
  j.sets = (const char* const*)sets.v;
  j.nsets = sets.n;
  j.vary = (const char* const*)vary.v;
  j.nvary = vary.n;
  j.minimize = minimize;
  j.maximize = maximize;
  j.targets = (const char* const*)targets.v;
  j.ntargets = targets.n;
  j.cons = (const char* const*)cons.v;
  j.ncons = cons.n;
  j.from = (const char* const*)from.v;
  j.nfrom = from.n;
  j.opts = (const char* const*)opts.v;
  j.nopts = opts.n;
  j.engine = engine;
  j.history = history;
  Py_BEGIN_ALLOW_THREADS
  optimize_job(&j);
  Py_END_ALLOW_THREADS
  if (j.o.code != 0) {
    raise_outcome(&j.o);
    goto done;
  }
  ret = PyUnicode_FromStringAndSize(j.json.buf, (Py_ssize_t)j.json.len);
done:
  free(j.json.buf);
  strings_free(&scenes);
  strings_free(&sets);
  strings_free(&vary);
  strings_free(&targets);
  strings_free(&cons);
  strings_free(&from);
  strings_free(&opts);
  free(minimize);
  free(maximize);
  free(engine);
  free(history);
  return ret;
}

/* The metrics `undulab optimize` takes, comma-separated (as its --help lists them). */
static PyObject* py_optimize_metrics(PyObject* self, PyObject* noargs) {
  (void)self;
  (void)noargs;
  char list[4096];
  ulo_metric_list(list, sizeof list);
  return PyUnicode_FromString(list);
}

/* ---- what the libraries know: for the docstrings and engines() ----------------------------- */

static PyObject* py_run_json_help(PyObject* self, PyObject* noargs) {
  (void)self;
  (void)noargs;
  Text t;
  if (!text_open(&t)) return PyErr_NoMemory();
  ulc_run_json_help(t.f);
  if (!text_close(&t)) {
    free(t.buf);
    return PyErr_NoMemory();
  }
  PyObject* s = PyUnicode_FromStringAndSize(t.buf, (Py_ssize_t)t.len);
  free(t.buf);
  return s;
}

/* The per-engine metric columns of a sweep CSV, in order: (name, unit) pairs. */
static PyObject* py_sweep_columns(PyObject* self, PyObject* noargs) {
  (void)self;
  (void)noargs;
  PyObject* list = PyList_New(0);
  for (int k = 1; list; ++k) {
    const ulMetricDef* m = ul_metric_nth(UL_ORDER_SWEEP, k);
    if (!m) break;
    PyObject* item = Py_BuildValue("(ss)", m->name, m->unit);
    if (!item || PyList_Append(list, item) != 0) {
      Py_XDECREF(item);
      Py_CLEAR(list);
      break;
    }
    Py_DECREF(item);
  }
  return list;
}

/* The engines of the registry: (name, label, summary, available, why, variants).
 * probe = 0: available is None and no module is opened (for the docstrings at import). */
static PyObject* py_engines(PyObject* self, PyObject* args) {
  (void)self;
  int probe = 1;
  if (!PyArg_ParseTuple(args, "|p:engines", &probe)) return NULL;
  const int n = ule_engine_count();
  PyObject* list = PyList_New(n);
  for (int i = 0; list && i < n; ++i) {
    const uleEngine* e = ule_engine_at(i);
    char why[1024] = "";
    int ok = -1;
    if (probe) {
      Py_BEGIN_ALLOW_THREADS /* may open the engine's module */
      ok = ule_engine_available(e, why, sizeof why);
      Py_END_ALLOW_THREADS
    }
    PyObject* variants = PyList_New(0);
    for (int k = 0; variants && e->variant_key && k < e->n_keys; ++k) {
      const uleKey* key = &e->keys[k];
      if (strcmp(key->name, e->variant_key) != 0 || !key->choices) continue;
      for (int c = 0; key->choices[c]; ++c) {
        PyObject* v = PyUnicode_FromFormat("%s:%s", e->name, key->choices[c]);
        if (!v || PyList_Append(variants, v) != 0) {
          Py_XDECREF(v);
          Py_CLEAR(variants);
          break;
        }
        Py_DECREF(v);
      }
    }
    PyObject* avail = ok < 0 ? Py_None : (ok ? Py_True : Py_False);
    PyObject* item = variants ? Py_BuildValue("(sssOsN)", e->name, e->label, e->summary, avail,
                                              ok ? "" : why, variants)
                              : NULL;
    if (!item) {
      Py_CLEAR(list);
      break;
    }
    PyList_SET_ITEM(list, i, item);
  }
  return list;
}

static PyObject* py_scenes(PyObject* self, PyObject* noargs) {
  (void)self;
  (void)noargs;
  char dir[ULS_PATH_MAX], names[4096];
  uls_scenes_dir(dir, sizeof dir);
  uls_scene_names(names, sizeof names);
  return Py_BuildValue("(ss)", dir, names);
}

static PyMethodDef kMethods[] = {
    {"run", py_run, METH_VARARGS,
     "run(scene, engine, sets, trajectory) -> (json_text, None | (names, count, data))"},
    {"sweep", py_sweep, METH_VARARGS,
     "sweep(scene, sets, vary, engines, threads, log) -> (csv_header, csv_rows)"},
    {"compare", py_compare, METH_VARARGS,
     "compare(scenes, sets, engines, tolerances, dt_levels, native_law) -> json_text"},
    {"optimize", py_optimize, METH_VARARGS,
     "optimize(scenes, sets, vary, minimize, maximize, targets, constraints, from, options, engine, "
     "history) -> json_text"},
    {"optimize_metrics", py_optimize_metrics, METH_NOARGS, "the metrics of `undulab optimize`"},
    {"run_json_help", py_run_json_help, METH_NOARGS, "the keys of the run JSON, as in `undulab run --help`"},
    {"sweep_columns", py_sweep_columns, METH_NOARGS, "the per-engine metric columns of a sweep CSV"},
    {"engines", py_engines, METH_VARARGS, "engines(probe=True): the engines of the registry"},
    {"scenes", py_scenes, METH_NOARGS, "(the shipped scenes' directory, their names)"},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef kModule = {PyModuleDef_HEAD_INIT, "_undulab",
                                     "The C side of the undulab module (use `undulab`).", -1,
                                     kMethods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__undulab(void);

PyMODINIT_FUNC PyInit__undulab(void) {
  PyObject* m = PyModule_Create(&kModule);
  if (!m) return NULL;
  g_failure = PyErr_NewException("undulab._undulab.Failure", NULL, NULL);
  if (!g_failure || PyModule_AddObjectRef(m, "Failure", g_failure) != 0 ||
      PyModule_AddStringConstant(m, "version", UL_VERSION_STRING) != 0 ||
      PyModule_AddIntConstant(m, "version_number", UL_VERSION_NUMBER) != 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
