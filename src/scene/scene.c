/* Scene files: INI text (parsed by Debian's libinih) -> ulsScene.
 *
 * libinih splits the text into sections, keys and values; this file checks every
 * key against one table (kKeys; the metrics table of ul/metrics.h for [expect] and
 * [tolerance]; the engines' key tables of ul/engine.h for their sections, [bullet] ...)
 * and turns it into ulParams fields with SI units. An engine's section is kept as
 * checked text (ulsScene.engine); the engine's own parser reads it
 * (uls_scene_engine_options), so this file knows no engine's options. A reader
 * callback counts lines and classifies each raw line (section header, key, indented
 * continuation, comment) before libinih sees it, so that every message names
 * file:line, the key, the value and the rule broken. Keys whose meaning depends on
 * other keys (a list of N-1 stiffness values against body.links, run.end against
 * run.start) are resolved in uls_scene_finish(), which then hands the result to
 * ul_params_validate() and the engines' parsers, and maps their messages back to the
 * line of the key they name.
 *
 * The loader never prints and never exits; it keeps no mutable globals (libinih's
 * run-time options are left at their defaults).
 */
#include "ul/scene.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ini.h>

#include "ul/metrics.h"

/* ---- sections and keys --------------------------------------------------------- */

typedef enum SectionId {
  S_SCENE = 0,
  S_BODY,
  S_ENVIRONMENT,
  S_GAIT,
  S_INITIAL,
  S_RUN,
  S_EXPECT,
  S_TOLERANCE,
  S_COUNT
} SectionId;

static const char* const kSections[S_COUNT] = {
    "scene", "body", "environment", "gait", "initial", "run", "expect", "tolerance"};

/* Engine sections come after the scene's own: section ids S_COUNT + registry index. */
#define S_ENGINE(i) (S_COUNT + (i))

typedef enum KeyId {
  K_TITLE = 0,
  K_LINKS,
  K_LENGTH,
  K_MASS,
  K_STIFFNESS,
  K_DAMPING,
  K_KIND,
  K_MU_T,
  K_MU_N,
  K_C_T,
  K_C_N,
  K_RATIO,
  K_GRAVITY,
  K_FRICTION_EPS,
  K_FRICTION_LAW,
  K_INERTIA,
  K_AMPLITUDE,
  K_AMPLITUDE_DEG,
  K_OMEGA,
  K_FREQUENCY,
  K_PHASE,
  K_PHASE_DEG,
  K_THETA,
  K_THETA_DEG,
  K_START,
  K_END,
  K_PROTOCOL,
  K_INTEGRATOR,
  K_RTOL,
  K_ATOL,
  K_SAMPLE_DT,
  K_MAX_STEPS,
  K_PERIODIC_TOL,
  K_PERIODIC_CYCLES,
  K_MAX_CYCLES,
  K_COUNT
} KeyId;

_Static_assert(K_COUNT <= ULS_MAX_KEYS, "ULS_MAX_KEYS too small for the key table");

typedef enum KeyType {
  KT_STRING = 0, /* free text */
  KT_NUMBER,     /* one double */
  KT_INT,        /* one integer (int or long field) */
  KT_LIST,       /* comma/space separated doubles, may continue on indented lines */
  KT_ENUM        /* one word out of a fixed set */
} KeyType;

typedef enum RuleKind {
  R_NONE = 0,  /* any finite value */
  R_GT,        /* v > lo */
  R_GE,        /* v >= lo */
  R_OC,        /* lo < v <= hi */
  R_CC         /* lo <= v <= hi */
} RuleKind;

/* Groups of keys that set one quantity in different units: at most one per source. */
enum { G_NONE = 0, G_AMPLITUDE, G_OMEGA, G_PHASE, G_THETA };

#define DEG (UL_PI / 180.0)
#define STR_(x) #x
#define STR(x) STR_(x)

typedef struct KeyDef {
  SectionId section;
  const char* name;
  KeyType type;
  int group;         /* G_*: keys of one group are alternative spellings */
  double scale;      /* stored value = scale * written value (deg -> rad, Hz -> rad/s) */
  RuleKind rule;
  double lo, hi;     /* bounds of the rule, in the written unit */
  const char* rule_text; /* the rule as printed in messages: "must be > 0 m" */
} KeyDef;

static const KeyDef kKeys[K_COUNT] = {
    [K_TITLE] = {S_SCENE, "title", KT_STRING, G_NONE, 1, R_NONE, 0, 0, ""},
    [K_LINKS] = {S_BODY, "links", KT_INT, G_NONE, 1, R_CC, 2, UL_MAX_LINKS,
                 "must be an integer in [2, " STR(UL_MAX_LINKS) "]"},
    [K_LENGTH] = {S_BODY, "length", KT_NUMBER, G_NONE, 1, R_GT, 0, 0, "must be > 0 m"},
    [K_MASS] = {S_BODY, "mass", KT_NUMBER, G_NONE, 1, R_GT, 0, 0, "must be > 0 kg"},
    [K_STIFFNESS] = {S_BODY, "stiffness", KT_LIST, G_NONE, 1, R_GE, 0, 0, "must be >= 0 N m/rad"},
    [K_DAMPING] = {S_BODY, "damping", KT_LIST, G_NONE, 1, R_GE, 0, 0, "must be >= 0 N m s/rad"},
    [K_KIND] = {S_ENVIRONMENT, "kind", KT_ENUM, G_NONE, 1, R_NONE, 0, 0,
                "must be one of dry, viscous, hybrid"},
    [K_MU_T] = {S_ENVIRONMENT, "mu_t", KT_NUMBER, G_NONE, 1, R_GE, 0, 0,
                "must be >= 0 (dimensionless)"},
    [K_MU_N] = {S_ENVIRONMENT, "mu_n", KT_NUMBER, G_NONE, 1, R_GE, 0, 0,
                "must be >= 0 (dimensionless)"},
    [K_C_T] = {S_ENVIRONMENT, "c_t", KT_NUMBER, G_NONE, 1, R_GE, 0, 0, "must be >= 0 N s/m^2"},
    [K_C_N] = {S_ENVIRONMENT, "c_n", KT_NUMBER, G_NONE, 1, R_GE, 0, 0, "must be >= 0 N s/m^2"},
    [K_RATIO] = {S_ENVIRONMENT, "ratio", KT_NUMBER, G_NONE, 1, R_GT, 0, 0,
                 "must be > 0 (dimensionless)"},
    [K_GRAVITY] = {S_ENVIRONMENT, "gravity", KT_NUMBER, G_NONE, 1, R_GT, 0, 0,
                   "must be > 0 m/s^2"},
    [K_FRICTION_EPS] = {S_ENVIRONMENT, "friction_eps", KT_NUMBER, G_NONE, 1, R_GT, 0, 0,
                        "must be > 0 m/s"},
    [K_FRICTION_LAW] = {S_ENVIRONMENT, "friction_law", KT_ENUM, G_NONE, 1, R_NONE, 0, 0,
                        "must be one of coulomb, tanh"},
    [K_INERTIA] = {S_BODY, "inertia", KT_ENUM, G_NONE, 1, R_NONE, 0, 0, "must be one of on, off"},
    [K_AMPLITUDE] = {S_GAIT, "amplitude", KT_NUMBER, G_AMPLITUDE, 1, R_OC, 0, UL_PI / 2,
                     "must be in (0, pi/2] rad"},
    [K_AMPLITUDE_DEG] = {S_GAIT, "amplitude_deg", KT_NUMBER, G_AMPLITUDE, DEG, R_OC, 0, 90,
                         "must be in (0, 90] degrees"},
    [K_OMEGA] = {S_GAIT, "omega", KT_NUMBER, G_OMEGA, 1, R_GT, 0, 0, "must be > 0 rad/s"},
    [K_FREQUENCY] = {S_GAIT, "frequency", KT_NUMBER, G_OMEGA, 2 * UL_PI, R_GT, 0, 0,
                     "must be > 0 Hz"},
    [K_PHASE] = {S_GAIT, "phase", KT_NUMBER, G_PHASE, 1, R_NONE, 0, 0, "must be finite (rad)"},
    [K_PHASE_DEG] = {S_GAIT, "phase_deg", KT_NUMBER, G_PHASE, DEG, R_NONE, 0, 0,
                     "must be finite (degrees)"},
    [K_THETA] = {S_INITIAL, "theta", KT_LIST, G_THETA, 1, R_CC, -UL_PI, UL_PI,
                 "must be in [-pi, pi] rad"},
    [K_THETA_DEG] = {S_INITIAL, "theta_deg", KT_LIST, G_THETA, DEG, R_CC, -180, 180,
                     "must be in [-180, 180] degrees"},
    [K_START] = {S_RUN, "start", KT_NUMBER, G_NONE, 1, R_GE, 0, 0, "must be >= 0 s"},
    [K_END] = {S_RUN, "end", KT_NUMBER, G_NONE, 1, R_GT, 0, 0, "must be > 0 s"},
    [K_PROTOCOL] = {S_RUN, "protocol", KT_ENUM, G_NONE, 1, R_NONE, 0, 0,
                    "must be one of window, periodic"},
    [K_INTEGRATOR] = {S_RUN, "integrator", KT_ENUM, G_NONE, 1, R_NONE, 0, 0,
                      "must be one of auto, ros34pw2, rodas4, dopri5, dop853"},
    [K_RTOL] = {S_RUN, "rtol", KT_NUMBER, G_NONE, 1, R_GT, 0, 0, "must be > 0"},
    [K_ATOL] = {S_RUN, "atol", KT_NUMBER, G_NONE, 1, R_GT, 0, 0, "must be > 0"},
    [K_SAMPLE_DT] = {S_RUN, "sample_dt", KT_NUMBER, G_NONE, 1, R_GE, 0, 0,
                     "must be >= 0 s (0 = 1/64 of a cycle)"},
    [K_MAX_STEPS] = {S_RUN, "max_steps", KT_INT, G_NONE, 1, R_GE, 1, 0,
                     "must be an integer >= 1"},
    [K_PERIODIC_TOL] = {S_RUN, "periodic_tol", KT_NUMBER, G_NONE, 1, R_GT, 0, 0,
                        "must be > 0 (relative)"},
    [K_PERIODIC_CYCLES] = {S_RUN, "periodic_cycles", KT_INT, G_NONE, 1, R_CC, 1, 1000000,
                           "must be an integer in [1, 1000000]"},
    [K_MAX_CYCLES] = {S_RUN, "max_cycles", KT_INT, G_NONE, 1, R_CC, 1, 100000000,
                      "must be an integer in [1, 100000000]"},
};

/* ---- parser state ------------------------------------------------------------------- */

typedef enum LineKind { L_COMMENT = 0, L_SECTION, L_KEY, L_CONTINUATION } LineKind;

typedef struct Parser {
  ulsScene* sc;
  const char* name;      /* file name for messages; NULL = a --set override */
  /* input: exactly one of f / text */
  FILE* f;
  const char* text;
  size_t pos;
  /* position */
  int line;              /* current line, 1-based; ULS_LINE_SET for --set */
  LineKind kind;         /* what the current raw line is */
  int in_section;        /* a valid [section] header has been seen */
  int key_in_section;    /* a key line followed the last header: indented lines continue it */
  int stop;              /* first error recorded: feed libinih no more lines */
  int replace;           /* uls_scene_override: a key set before is replaced, never an error */
  /* result */
  ulStatus status;
  char* err;
  size_t err_sz;
} Parser;

static int is_set_override(const Parser* ps) { return ps->name == NULL; }

/* Writes "where: message" into err. where is "file:line" or "--set". */
static ulStatus fail_at(Parser* ps, ulStatus s, const char* fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static ulStatus fail_at(Parser* ps, ulStatus s, const char* fmt, ...) {
  if (ps->status == UL_OK) {
    ps->status = s;
    if (ps->err && ps->err_sz > 0) {
      char msg[768];
      va_list ap;
      va_start(ap, fmt);
      vsnprintf(msg, sizeof msg, fmt, ap);
      va_end(ap);
      if (is_set_override(ps)) {
        snprintf(ps->err, ps->err_sz, "--set: %s", msg);
      } else {
        snprintf(ps->err, ps->err_sz, "%s:%d: %s", ps->name, ps->line, msg);
      }
    }
  }
  ps->stop = 1;
  return s;
}


/* ---- small helpers ------------------------------------------------------------------- */

/* The registry engine of section id sec, or NULL for the scene's own sections. */
static const uleEngine* section_engine(int sec) {
  return sec >= S_COUNT ? ule_engine_at(sec - S_COUNT) : NULL;
}

static const char* section_name(int sec) {
  return sec < S_COUNT ? kSections[sec] : section_engine(sec)->name;
}

/* Own sections, then the section of every engine with keys. */
static int section_id(const char* s) {
  for (int i = 0; i < S_COUNT; ++i) {
    if (strcmp(s, kSections[i]) == 0) return i;
  }
  const uleEngine* e = ule_engine_find(s);
  if (e && e->n_keys > 0) return S_ENGINE(ule_engine_index(e));
  return -1;
}

/* "scene, body, ..., tolerance, bullet" for unknown-section messages. */
static const char* section_list(char* out, size_t out_sz) {
  size_t n = 0;
  out[0] = '\0';
  for (int i = 0; i < S_COUNT + ule_engine_count(); ++i) {
    if (i >= S_COUNT && section_engine(i)->n_keys == 0) continue;
    int w = snprintf(out + n, out_sz - n, "%s%s", n ? ", " : "", section_name(i));
    if (w < 0 || (size_t)w >= out_sz - n) break;
    n += (size_t)w;
  }
  return out;
}

static int key_id(int section, const char* name) {
  for (int k = 0; k < K_COUNT; ++k) {
    if ((int)kKeys[k].section == section && strcmp(kKeys[k].name, name) == 0) return k;
  }
  return -1;
}

/* "body.links, length, mass, ..." for unknown-key messages. */
static void section_keys(int section, char* out, size_t out_sz) {
  size_t n = 0;
  out[0] = '\0';
  const uleEngine* e = section_engine(section);
  for (int k = 0; e && k < e->n_keys; ++k) {
    int w = snprintf(out + n, out_sz - n, "%s%s", n ? ", " : "", e->keys[k].name);
    if (w < 0 || (size_t)w >= out_sz - n) break;
    n += (size_t)w;
  }
  for (int k = 0; !e && k < K_COUNT; ++k) {
    if ((int)kKeys[k].section != section) continue;
    int w = snprintf(out + n, out_sz - n, "%s%s", n ? ", " : "", kKeys[k].name);
    if (w < 0 || (size_t)w >= out_sz - n) break;
    n += (size_t)w;
  }
}

/* Edit distance (Levenshtein, capped at 9) between two short names. */
static int edit_distance(const char* a, const char* b) {
  size_t na = strlen(a), nb = strlen(b);
  if (na > 63 || nb > 63) return 9;
  int row[64];
  for (size_t j = 0; j <= nb; ++j) row[j] = (int)j;
  for (size_t i = 1; i <= na; ++i) {
    int diag = row[0];
    row[0] = (int)i;
    for (size_t j = 1; j <= nb; ++j) {
      int up = row[j];
      int best = diag + (a[i - 1] != b[j - 1]);
      if (up + 1 < best) best = up + 1;
      if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
      row[j] = best;
      diag = up;
    }
  }
  return row[nb] > 9 ? 9 : row[nb];
}

/* "; did you mean body.mass?" for a near-miss key name (the same name in another
 * section, or a small typo), preferring section prefer (-1: none); "" if nothing is
 * close. Scene keys and the engines' keys are candidates. */
static const char* key_suggestion(const char* name, int prefer, char* out, size_t out_sz) {
  int best = 99;
  char pick[128] = "";
  const int limit = strlen(name) >= 6 ? 2 : 1;
  for (int k = 0; k < K_COUNT; ++k) {
    int d = edit_distance(name, kKeys[k].name) * 2 + ((int)kKeys[k].section != prefer);
    if (d < best && d <= 2 * limit + 1) {
      best = d;
      snprintf(pick, sizeof pick, "%s.%s", kSections[kKeys[k].section], kKeys[k].name);
    }
  }
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    for (int k = 0; k < e->n_keys; ++k) {
      int d = edit_distance(name, e->keys[k].name) * 2 + (S_ENGINE(i) != prefer);
      if (d < best && d <= 2 * limit + 1) {
        best = d;
        snprintf(pick, sizeof pick, "%s.%s", e->name, e->keys[k].name);
      }
    }
  }
  if (pick[0]) {
    snprintf(out, out_sz, "; did you mean %s?", pick);
  } else if (out_sz) {
    out[0] = '\0';
  }
  return out;
}

/* Parses one double that must fill the whole string. 0 ok, 1 not a number,
 * 2 not finite (nan, inf, overflow). */
static int parse_double(const char* s, double* out) {
  char* end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s) return 1;
  while (isspace((unsigned char)*end)) ++end;
  if (*end != '\0') return 1;
  if (!isfinite(v)) return 2;
  *out = v;
  return 0;
}

/* Parses one decimal integer that must fill the whole string. 0 ok, 1 not an integer, 2 overflow. */
static int parse_integer(const char* s, long long* out) {
  char* end = NULL;
  errno = 0;
  long long v = strtoll(s, &end, 10);
  if (end == s) return 1;
  while (isspace((unsigned char)*end)) ++end;
  if (*end != '\0') return 1;
  if (errno == ERANGE) return 2;
  *out = v;
  return 0;
}

static int rule_ok(const KeyDef* kd, double v) {
  switch (kd->rule) {
    case R_NONE: return 1;
    case R_GT: return v > kd->lo;
    case R_GE: return v >= kd->lo;
    case R_OC: return v > kd->lo && v <= kd->hi;
    case R_CC: return v >= kd->lo && v <= kd->hi;
  }
  return 0;
}

/* Hint for values that look like a '#' comment after the value (libinih only strips ' ;'). */
static const char* comment_hint(const char* v) {
  return strchr(v, '#') ? " (comments after a value start with ' ;', not '#')" : "";
}

/* ---- provenance: duplicates, contradictions, overrides ------------------------------ */

/* Two settings come from the same source if both are file lines or both are --set. */
static int same_source(int a, int b) { return (a > 0) == (b > 0); }

static void describe_source(int line, char* out, size_t out_sz) {
  if (line > 0) {
    snprintf(out, out_sz, "line %d", line);
  } else {
    snprintf(out, out_sz, "--set");
  }
}

/* Records that key is set by the current source. Within one source a key may be set
 * once and one spelling per group (amplitude or amplitude_deg); a --set replaces
 * what the file said, in either spelling. */
static ulStatus claim_key(Parser* ps, int key) {
  int* lines = ps->sc->src.line;
  int here = ps->line;
  char where[32];
  const KeyDef* kd = &kKeys[key];
  if (lines[key] != 0 && same_source(lines[key], here) && !ps->replace) {
    describe_source(lines[key], where, sizeof where);
    if (is_set_override(ps)) {
      return fail_at(ps, UL_ERR_PARSE, "%s.%s: given twice with --set", kSections[kd->section],
                     kd->name);
    }
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: duplicate key (first set at %s)",
                   kSections[kd->section], kd->name, where);
  }
  if (kd->group != G_NONE) {
    for (int k = 0; k < K_COUNT; ++k) {
      if (k == key || kKeys[k].group != kd->group || lines[k] == 0) continue;
      if (same_source(lines[k], here) && !ps->replace) {
        describe_source(lines[k], where, sizeof where);
        return fail_at(ps, UL_ERR_RANGE, "%s.%s contradicts %s.%s (%s): give only one of them",
                       kSections[kd->section], kd->name, kSections[kKeys[k].section],
                       kKeys[k].name, where);
      }
      lines[k] = 0; /* a --set replaces the file's other spelling */
    }
  }
  lines[key] = here;
  return UL_OK;
}

/* ---- applying one key ------------------------------------------------------------------ */

static double* number_field(ulsScene* sc, int key) {
  ulParams* p = &sc->params;
  switch (key) {
    case K_LENGTH: return &p->length;
    case K_MASS: return &p->mass;
    case K_MU_T: return &p->mu_t;
    case K_MU_N: return &p->mu_n;
    case K_C_T: return &p->c_t;
    case K_C_N: return &p->c_n;
    case K_RATIO: return &sc->ratio;
    case K_GRAVITY: return &p->gravity;
    case K_FRICTION_EPS: return &p->friction_eps;
    case K_AMPLITUDE: case K_AMPLITUDE_DEG: return &p->amplitude;
    case K_OMEGA: case K_FREQUENCY: return &p->omega;
    case K_PHASE: case K_PHASE_DEG: return &p->phase;
    case K_START: return &p->t_start;
    case K_END: return &p->t_end;
    case K_RTOL: return &p->rtol;
    case K_ATOL: return &p->atol;
    case K_SAMPLE_DT: return &p->sample_dt;
    case K_PERIODIC_TOL: return &p->periodic_tol;
    default: return NULL;
  }
}

static ulStatus apply_number(Parser* ps, int key, const char* value) {
  const KeyDef* kd = &kKeys[key];
  const char* sec = kSections[kd->section];
  double v = 0;
  int rc = parse_double(value, &v);
  if (rc == 1) {
    return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: not a number%s", sec, kd->name, value,
                   comment_hint(value));
  }
  if (rc == 2) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: must be a finite number", sec, kd->name, value);
  }
  if (!rule_ok(kd, v)) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: %s", sec, kd->name, value, kd->rule_text);
  }
  double* field = number_field(ps->sc, key);
  if (!field) return fail_at(ps, UL_ERR_ARG, "%s.%s: internal error (no field)", sec, kd->name);
  *field = kd->scale * v;
  return UL_OK;
}

static ulStatus apply_integer(Parser* ps, int key, const char* value) {
  const KeyDef* kd = &kKeys[key];
  const char* sec = kSections[kd->section];
  long long v = 0;
  int rc = parse_integer(value, &v);
  if (rc == 1) {
    double d = 0;
    const char* what = parse_double(value, &d) == 0 ? "not an integer" : "not a number";
    return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: %s%s", sec, kd->name, value, what,
                   comment_hint(value));
  }
  if (rc == 2 || !rule_ok(kd, (double)v) || v > 4000000000000000000LL) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: %s", sec, kd->name, value, kd->rule_text);
  }
  ulParams* p = &ps->sc->params;
  switch (key) {
    case K_LINKS: p->nlink = (int)v; break;
    case K_PERIODIC_CYCLES: p->periodic_cycles = (int)v; break;
    case K_MAX_CYCLES: p->max_cycles = (int)v; break;
    case K_MAX_STEPS: p->max_steps = (long)v; break;
    default: return fail_at(ps, UL_ERR_ARG, "%s.%s: internal error (no field)", sec, kd->name);
  }
  return UL_OK;
}

static ulStatus apply_enum(Parser* ps, int key, const char* value) {
  const KeyDef* kd = &kKeys[key];
  ulParams* p = &ps->sc->params;
  switch (key) {
    case K_KIND:
      for (int i = 0; i < UL_ENV_COUNT; ++i) {
        if (strcmp(value, ul_env_name((ulEnvKind)i)) == 0) {
          p->env = (ulEnvKind)i;
          return UL_OK;
        }
      }
      break;
    case K_PROTOCOL:
      for (int i = 0; i < UL_PROTOCOL_COUNT; ++i) {
        if (strcmp(value, ul_protocol_name((ulProtocol)i)) == 0) {
          p->protocol = (ulProtocol)i;
          return UL_OK;
        }
      }
      break;
    case K_INTEGRATOR:
      for (int i = 0; i < UL_INTEGRATOR_COUNT; ++i) {
        if (strcmp(value, ul_integrator_name((ulIntegrator)i)) == 0) {
          p->integrator = (ulIntegrator)i;
          return UL_OK;
        }
      }
      break;
    case K_FRICTION_LAW:
      for (int i = 0; i < UL_FRICTION_LAW_COUNT; ++i) {
        if (strcmp(value, ul_friction_law_name((ulFrictionLaw)i)) == 0) {
          p->friction_law = (ulFrictionLaw)i;
          return UL_OK;
        }
      }
      break;
    case K_INERTIA:
      if (strcmp(value, "on") == 0 || strcmp(value, "off") == 0) {
        p->inertia = strcmp(value, "on") == 0;
        return UL_OK;
      }
      break;
    default: break;
  }
  return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: %s", kSections[kd->section], kd->name, value,
                 kd->rule_text);
}

/* Title: printable text that survives uls_scene_write (libinih would read " ;" as a comment). */
static int title_writable(const char* s, size_t* len_out) {
  size_t n = strlen(s);
  if (len_out) *len_out = n;
  if (n == 0) return 1;
  if (isspace((unsigned char)s[0]) || isspace((unsigned char)s[n - 1])) return 0;
  for (size_t i = 0; i < n; ++i) {
    unsigned char c = (unsigned char)s[i];
    if (c < 0x20 || c == 0x7f) return 0;
    /* fuzz finding (tests/fuzz/regress/set/title_leading_semicolon): a leading ';' follows
       the blank of "title = " when written, so libinih reads it as a comment too */
    if (c == ';' && (i == 0 || isspace((unsigned char)s[i - 1]))) return 0;
  }
  return 1;
}

static ulStatus apply_title(Parser* ps, const char* value) {
  size_t n = 0;
  if (!title_writable(value, &n)) {
    return fail_at(ps, UL_ERR_RANGE,
                   "scene.title = %s: must be printable text without a blank before ';' (or a "
                   "leading ';')",
                   value);
  }
  if (n >= sizeof ps->sc->title) {
    return fail_at(ps, UL_ERR_RANGE, "scene.title: longer than %d characters",
                   (int)sizeof ps->sc->title - 1);
  }
  memcpy(ps->sc->title, value, n + 1);
  return UL_OK;
}

/* List of doubles separated by commas and/or blanks. append: an indented continuation
 * line adds to the values given so far. */
static ulStatus apply_list(Parser* ps, int key, const char* value, int append) {
  const KeyDef* kd = &kKeys[key];
  const char* sec = kSections[kd->section];
  ulsScene* sc = ps->sc;
  double* dst = NULL;
  int* count = NULL;
  switch (key) {
    case K_STIFFNESS: dst = sc->params.stiffness; count = &sc->src.n_stiffness; break;
    case K_DAMPING: dst = sc->params.damping; count = &sc->src.n_damping; break;
    case K_THETA: case K_THETA_DEG: dst = sc->params.init_theta; count = &sc->src.n_theta; break;
    default: return fail_at(ps, UL_ERR_ARG, "%s.%s: internal error (not a list)", sec, kd->name);
  }
  if (!append) *count = 0;

  const char* s = value;
  int item = 0;
  for (;;) {
    while (*s == ' ' || *s == '\t') ++s;
    /* one item: up to the next comma or blank */
    const char* b = s;
    while (*s && *s != ',' && *s != ' ' && *s != '\t') ++s;
    size_t n = (size_t)(s - b);
    while (*s == ' ' || *s == '\t') ++s;
    if (n == 0) {
      if (*s == '\0' && item > 0) break; /* trailing blanks after the last item */
      return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: empty list item", sec, kd->name, value);
    }
    ++item;
    char buf[64];
    if (n >= sizeof buf) {
      return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: item %d is not a number", sec, kd->name,
                     value, item);
    }
    memcpy(buf, b, n);
    buf[n] = '\0';
    double v = 0;
    int rc = parse_double(buf, &v);
    if (rc == 1) {
      return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: item %d (%s) is not a number%s", sec,
                     kd->name, value, item, buf, comment_hint(buf));
    }
    if (rc == 2) {
      return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: item %d (%s) must be a finite number", sec,
                     kd->name, value, item, buf);
    }
    if (!rule_ok(kd, v)) {
      return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: item %d (%s) %s", sec, kd->name, value, item,
                     buf, kd->rule_text);
    }
    if (*count >= UL_MAX_JOINTS) {
      return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: more than %d values (at most one per joint)",
                     sec, kd->name, value, UL_MAX_JOINTS);
    }
    dst[(*count)++] = kd->scale * v;
    if (*s == ',') {
      ++s;
      while (*s == ' ' || *s == '\t') ++s;
      if (*s == '\0') break; /* a trailing comma ends a line that an indented line may continue */
    } else if (*s == '\0') {
      break;
    }
  }
  return UL_OK;
}

/* [expect] / [tolerance] metric = number. */
static ulStatus apply_entry(Parser* ps, int section, const char* name, const char* value, int cont) {
  const char* sec = kSections[section];
  int for_tol = (section == S_TOLERANCE);
  char list[512];
  if (cont) {
    return fail_at(ps, UL_ERR_PARSE,
                   "%s.%s: this line is indented, so INI reads it as a continuation of %s.%s; "
                   "remove the indentation",
                   sec, name, sec, name);
  }
  const ulMetricDef* m = ul_metric_find(name);
  if (!ul_metric_accepted(m, for_tol)) {
    ul_metric_list(for_tol, list, sizeof list);
    if (ul_metric_accepted(m, 1)) {
      return fail_at(ps, UL_ERR_PARSE,
                     "%s.%s = %s: %s compares two runs, so it belongs in [tolerance] only "
                     "(expect metrics: %s)",
                     sec, name, value, name, list);
    }
    return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: unknown metric (%s metrics: %s)", sec, name,
                   value, sec, list);
  }
  if (*value == '\0') {
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: empty value (a number is required)", sec, name);
  }
  double v = 0;
  int rc = parse_double(value, &v);
  if (rc == 1) {
    return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: not a number%s", sec, name, value,
                   comment_hint(value));
  }
  if (rc == 2) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: must be a finite number", sec, name, value);
  }
  if (for_tol && !(v > 0)) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: a relative tolerance must be > 0", sec, name,
                   value);
  }
  ulsEntry* entries = for_tol ? ps->sc->tolerance : ps->sc->expect;
  int* n = for_tol ? &ps->sc->n_tolerance : &ps->sc->n_expect;
  int line = is_set_override(ps) ? 0 : ps->line;
  for (int i = 0; i < *n; ++i) {
    if (strcmp(entries[i].name, name) != 0) continue;
    if ((entries[i].line > 0) == (line > 0) && !ps->replace) {
      if (line == 0) return fail_at(ps, UL_ERR_PARSE, "%s.%s: given twice with --set", sec, name);
      return fail_at(ps, UL_ERR_PARSE, "%s.%s: duplicate key (first set at line %d)", sec, name,
                     entries[i].line);
    }
    entries[i].value = v;
    entries[i].line = line;
    return UL_OK;
  }
  if (*n >= ULS_MAX_ENTRIES) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s: more than %d entries in [%s]", sec, name,
                   ULS_MAX_ENTRIES, sec);
  }
  ulsEntry* e = &entries[(*n)++];
  memset(e, 0, sizeof *e);
  snprintf(e->name, sizeof e->name, "%s", name);
  e->value = v;
  e->line = line;
  return UL_OK;
}

/* A key of an engine's section ([bullet] dt = ...): checked against the engine's key
 * table with the same rules and messages as the scene's own keys, then kept as text. */
static ulStatus apply_engine_key(Parser* ps, int sec, const char* name, const char* value,
                                 int cont) {
  const uleEngine* e = section_engine(sec);
  const char* section = e->name;
  const uleKey* k = NULL;
  for (int i = 0; i < e->n_keys; ++i) {
    if (strcmp(e->keys[i].name, name) == 0) k = &e->keys[i];
  }
  if (!k) {
    char list[512], hint[160];
    section_keys(sec, list, sizeof list);
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: unknown key in [%s] (keys: %s)%s", section, name,
                   section, list, key_suggestion(name, sec, hint, sizeof hint));
  }
  if (cont) {
    return fail_at(ps, UL_ERR_PARSE,
                   "%s.%s: this line is indented, so INI reads it as a continuation of %s.%s "
                   "(only lists continue on indented lines); remove the indentation",
                   section, name, section, name);
  }
  if (*value == '\0') return fail_at(ps, UL_ERR_PARSE, "%s.%s: empty value (%s)", section, name, k->rule);
  ulsSection* sn = &ps->sc->engine[sec - S_COUNT];
  uleOption* o = NULL;
  for (int i = 0; i < sn->n; ++i) {
    if (strcmp(sn->opt[i].key, name) == 0) o = &sn->opt[i];
  }
  if (o && same_source(o->line, ps->line) && !ps->replace) {
    if (is_set_override(ps)) {
      return fail_at(ps, UL_ERR_PARSE, "%s.%s: given twice with --set", section, name);
    }
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: duplicate key (first set at line %d)", section, name,
                   o->line);
  }
  if (k->type == ULE_KEY_NUMBER) {
    double v = 0;
    int rc = parse_double(value, &v);
    if (rc == 1) {
      return fail_at(ps, UL_ERR_PARSE, "%s.%s = %s: not a number%s", section, name, value,
                     comment_hint(value));
    }
    if (rc == 2) {
      return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: must be a finite number", section, name, value);
    }
    if (!(v > k->lo)) return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: %s", section, name, value, k->rule);
  } else {
    int ok = 0;
    for (int c = 0; k->choices && k->choices[c]; ++c) ok |= strcmp(k->choices[c], value) == 0;
    if (!ok) return fail_at(ps, UL_ERR_RANGE, "%s.%s = %s: %s", section, name, value, k->rule);
  }
  if (strlen(value) >= sizeof sn->opt[0].value) {
    return fail_at(ps, UL_ERR_RANGE, "%s.%s: value longer than %d characters", section, name,
                   (int)sizeof sn->opt[0].value - 1);
  }
  if (!o) {
    if (sn->n >= ULS_SECTION_KEYS) {
      return fail_at(ps, UL_ERR_RANGE, "%s.%s: more than %d keys in [%s]", section, name,
                     ULS_SECTION_KEYS, section);
    }
    o = &sn->opt[sn->n++];
  }
  snprintf(o->key, sizeof o->key, "%s", name);
  snprintf(o->value, sizeof o->value, "%s", value);
  o->line = ps->line;
  return UL_OK;
}

/* One key = value of the file (or of --set). cont: the line is an indented continuation. */
static ulStatus apply(Parser* ps, const char* section, const char* name, const char* value,
                      int cont) {
  char list[512];
  int sec = section_id(section);
  if (sec < 0) {
    if (*section == '\0') {
      return fail_at(ps, UL_ERR_PARSE, "%s = %s: key outside any [section]", name, value);
    }
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: unknown section [%s] (sections: %s)", section, name,
                   section, section_list(list, sizeof list));
  }
  if (sec == S_EXPECT || sec == S_TOLERANCE) return apply_entry(ps, sec, name, value, cont);
  if (sec >= S_COUNT) return apply_engine_key(ps, sec, name, value, cont);

  int key = key_id(sec, name);
  if (key < 0) {
    char hint[160];
    section_keys(sec, list, sizeof list);
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: unknown key in [%s] (keys: %s)%s", section, name,
                   section, list, key_suggestion(name, sec, hint, sizeof hint));
  }
  const KeyDef* kd = &kKeys[key];
  if (cont) {
    if (kd->type != KT_LIST) {
      return fail_at(ps, UL_ERR_PARSE,
                     "%s.%s: this line is indented, so INI reads it as a continuation of %s.%s "
                     "(only lists continue on indented lines); remove the indentation",
                     section, name, section, name);
    }
    return apply_list(ps, key, value, 1);
  }
  if (*value == '\0') {
    return fail_at(ps, UL_ERR_PARSE, "%s.%s: empty value (%s)", section, name,
                   kd->type == KT_STRING ? "remove the key for no title" : kd->rule_text);
  }
  ulStatus st = claim_key(ps, key);
  if (st != UL_OK) return st;
  switch (kd->type) {
    case KT_STRING: return apply_title(ps, value);
    case KT_NUMBER: return apply_number(ps, key, value);
    case KT_INT: return apply_integer(ps, key, value);
    case KT_LIST: return apply_list(ps, key, value, 0);
    case KT_ENUM: return apply_enum(ps, key, value);
  }
  return fail_at(ps, UL_ERR_ARG, "%s.%s: internal error (key type)", section, name);
}

/* ---- libinih callbacks -------------------------------------------------------------- */

static int next_char(Parser* ps) {
  if (ps->f) return getc(ps->f);
  if (ps->text[ps->pos] == '\0') return EOF;
  return (unsigned char)ps->text[ps->pos++];
}

/* Looks at a raw line the way libinih will, so that syntax errors get precise
 * messages and indented continuation lines are known to the handler. */
static void classify_line(Parser* ps, const char* raw) {
  const char* s = raw;
  if (ps->line == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
      (unsigned char)s[2] == 0xBF) {
    s += 3; /* UTF-8 byte order mark: libinih skips it */
  }
  int indented = isspace((unsigned char)*s) != 0;
  while (isspace((unsigned char)*s)) ++s;
  if (*s == '\0' || *s == ';' || *s == '#') {
    ps->kind = L_COMMENT;
    return;
  }
  /* libinih: an indented line after a key continues that key's value */
  if (indented && ps->key_in_section) {
    ps->kind = L_CONTINUATION;
    if (*s == '[') {
      fail_at(ps, UL_ERR_PARSE,
              "indented section header: INI reads an indented line after a key as a "
              "continuation of that key; start '[' in the first column");
    }
    return;
  }
  if (*s == '[') {
    ps->kind = L_SECTION;
    const char* close = strchr(s, ']');
    if (!close) {
      fail_at(ps, UL_ERR_PARSE, "section header without closing ']'");
      return;
    }
    char name[64];
    size_t n = (size_t)(close - s - 1);
    if (n >= sizeof name) n = sizeof name - 1;
    memcpy(name, s + 1, n);
    name[n] = '\0';
    const char* rest = close + 1;
    while (isspace((unsigned char)*rest)) ++rest;
    if (*rest != '\0' && *rest != ';' && *rest != '#') {
      fail_at(ps, UL_ERR_PARSE, "unexpected text after [%s]", name);
      return;
    }
    if (section_id(name) < 0) {
      char list[512];
      fail_at(ps, UL_ERR_PARSE, "unknown section [%s] (sections: %s)", name,
              section_list(list, sizeof list));
      return;
    }
    ps->in_section = 1;
    ps->key_in_section = 0;
    return;
  }
  ps->kind = L_KEY;
  /* libinih: the name ends at the first '=' or ':' (before an inline " ;" comment) */
  const char* sep = NULL;
  for (const char* c = s; *c; ++c) {
    if (*c == '=' || *c == ':') {
      sep = c;
      break;
    }
    if (*c == ';' && c > s && isspace((unsigned char)c[-1])) break;
  }
  if (!sep) {
    char shown[64];
    snprintf(shown, sizeof shown, "%s", s);
    size_t m = strlen(shown);
    while (m > 0 && isspace((unsigned char)shown[m - 1])) shown[--m] = '\0';
    fail_at(ps, UL_ERR_PARSE, "'%s': expected 'key = value', a [section] header or a comment",
            shown);
    return;
  }
  if (!ps->in_section) {
    char key[64];
    size_t n = (size_t)(sep - s);
    if (n >= sizeof key) n = sizeof key - 1;
    memcpy(key, s, n);
    key[n] = '\0';
    while (n > 0 && isspace((unsigned char)key[n - 1])) key[--n] = '\0';
    fail_at(ps, UL_ERR_PARSE, "%s: key outside any [section]", key);
    return;
  }
  ps->key_in_section = 1;
}

/* ini_reader: one line per call (like fgets), counting lines; stops feeding
 * libinih after the first error. */
static char* read_line(char* str, int num, void* stream) {
  Parser* ps = (Parser*)stream;
  if (ps->stop || num < 2) return NULL;
  size_t cap = (size_t)num - 1, n = 0;
  int got = 0, too_long = 0, nul = 0;
  for (;;) {
    int c = next_char(ps);
    if (c == EOF) break;
    got = 1;
    if (c == '\0') nul = 1;
    if (c == '\n') {
      if (n < cap) str[n++] = '\n';
      break;
    }
    if (n < cap) {
      str[n++] = (char)c;
    } else {
      too_long = 1; /* keep reading to the end of the line, then fail */
    }
  }
  if (!got) return NULL;
  str[n] = '\0';
  ps->line++;
  if (nul) {
    fail_at(ps, UL_ERR_PARSE, "NUL byte in the line (not a text file?)");
    return NULL;
  }
  if (too_long) {
    fail_at(ps, UL_ERR_PARSE, "line longer than %d characters (continue lists on indented lines)",
            num - 1);
    return NULL;
  }
  classify_line(ps, str);
  return ps->stop ? NULL : str;
}

static int on_key(void* user, const char* section, const char* name, const char* value) {
  Parser* ps = (Parser*)user;
  if (ps->status != UL_OK) return 0;
  if (!value) value = "";
  if (ps->kind != L_CONTINUATION) return apply(ps, section, name, value, 0) == UL_OK;
  /* libinih 55 keeps inline " ;" comments on continuation lines: strip them here */
  char buf[512];
  snprintf(buf, sizeof buf, "%s", value);
  for (char* c = buf; *c; ++c) {
    if (*c == ';' && c > buf && isspace((unsigned char)c[-1])) {
      *c = '\0';
      break;
    }
  }
  size_t n = strlen(buf);
  while (n > 0 && isspace((unsigned char)buf[n - 1])) buf[--n] = '\0';
  return apply(ps, section, name, buf, 1) == UL_OK;
}

static ulStatus parse(Parser* ps) {
  int rc = ini_parse_stream(read_line, ps, on_key, ps);
  if (ps->status != UL_OK) return ps->status;
  if (ps->f && ferror(ps->f)) {
    return ul_fail(UL_ERR_IO, ps->err, ps->err_sz, "%s: read error: %s", ps->name,
                    strerror(errno));
  }
  if (rc == -2) return ul_fail(UL_ERR_NOMEM, ps->err, ps->err_sz, "%s: out of memory", ps->name);
  if (rc != 0) {
    /* libinih found an error the line classifier did not (should not happen) */
    ps->line = rc;
    return fail_at(ps, UL_ERR_PARSE, "syntax error");
  }
  return UL_OK;
}

/* ---- public: loading ---------------------------------------------------------------- */

void uls_scene_default(ulsScene* out) {
  if (!out) return;
  memset(out, 0, sizeof *out);
  out->params = ul_params_default();
}

static ulStatus load_common(Parser* ps, const char* name, ulsScene* out) {
  uls_scene_default(out);
  snprintf(out->path, sizeof out->path, "%s", name);
  ps->sc = out;
  ps->name = name;
  return parse(ps);
}

ulStatus uls_scene_read(FILE* f, const char* name, ulsScene* out, char* err, size_t err_sz) {
  if (!f || !out) return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_read: NULL argument");
  Parser ps;
  memset(&ps, 0, sizeof ps);
  ps.f = f;
  ps.err = err;
  ps.err_sz = err_sz;
  return load_common(&ps, name ? name : "<stream>", out);
}

ulStatus uls_scene_parse_string(const char* text, const char* name, ulsScene* out, char* err,
                                size_t err_sz) {
  if (!text || !out) {
    return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_parse_string: NULL argument");
  }
  Parser ps;
  memset(&ps, 0, sizeof ps);
  ps.text = text;
  ps.err = err;
  ps.err_sz = err_sz;
  return load_common(&ps, name ? name : "<string>", out);
}

ulStatus uls_scene_load(const char* path, ulsScene* out, char* err, size_t err_sz) {
  if (!out) return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_load: out is NULL");
  if (!path) {
    uls_scene_default(out);
    return UL_OK;
  }
  FILE* f = fopen(path, "r");
  if (!f) {
    int e = errno;
    uls_scene_default(out);
    return ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot open: %s", path, strerror(e));
  }
  ulStatus st = uls_scene_read(f, path, out, err, err_sz);
  fclose(f);
  return st;
}

/* ---- public: --set ---------------------------------------------------------------- */

static void trim_copy(char* dst, size_t dst_sz, const char* b, const char* e) {
  while (b < e && isspace((unsigned char)*b)) ++b;
  while (e > b && isspace((unsigned char)e[-1])) --e;
  size_t n = (size_t)(e - b);
  if (n >= dst_sz) n = dst_sz - 1;
  memcpy(dst, b, n);
  dst[n] = '\0';
}

static ulStatus set_key(ulsScene* sc, const char* assignment, int replace, char* err,
                       size_t err_sz) {
  if (!sc || !assignment) return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_set: NULL argument");
  Parser ps;
  memset(&ps, 0, sizeof ps);
  ps.replace = replace;
  ps.sc = sc;
  ps.name = NULL; /* messages say "--set" */
  ps.line = ULS_LINE_SET;
  ps.err = err;
  ps.err_sz = err_sz;

  const char* eq = strchr(assignment, '=');
  const char* dot = strchr(assignment, '.');
  if (!eq || !dot || dot > eq) {
    /* a bare key ("mass=1"): name the section.key it most likely means */
    char bare[64], hint[160] = "";
    trim_copy(bare, sizeof bare, assignment, eq ? eq : assignment + strlen(assignment));
    key_suggestion(bare, -1, hint, sizeof hint);
    if (hint[0] && eq) {
      size_t n = strlen(hint);
      hint[n - 1] = '\0'; /* "; did you mean body.mass" + "=1?" */
      return fail_at(&ps, UL_ERR_PARSE, "'%s': expected section.key=value (e.g. body.length=0.5)%s=%s?",
                     assignment, hint, eq + 1);
    }
    return fail_at(&ps, UL_ERR_PARSE, "'%s': expected section.key=value (e.g. body.length=0.5)%s",
                   assignment, hint);
  }
  char section[64], name[64], value[1024];
  trim_copy(section, sizeof section, assignment, dot);
  trim_copy(name, sizeof name, dot + 1, eq);
  size_t vlen = strlen(eq + 1);
  if (vlen >= sizeof value) {
    return fail_at(&ps, UL_ERR_PARSE, "%s.%s: value longer than %d characters", section, name,
                   (int)sizeof value - 1);
  }
  trim_copy(value, sizeof value, eq + 1, eq + 1 + vlen);
  if (section_id(section) < 0) {
    char list[512];
    return fail_at(&ps, UL_ERR_PARSE, "'%s': unknown section [%s] (sections: %s)", assignment,
                   section, section_list(list, sizeof list));
  }
  return apply(&ps, section, name, value, 0);
}

ulStatus uls_scene_set(ulsScene* sc, const char* assignment, char* err, size_t err_sz) {
  return set_key(sc, assignment, 0, err, err_sz);
}

ulStatus uls_scene_override(ulsScene* sc, const char* assignment, char* err, size_t err_sz) {
  return set_key(sc, assignment, 1, err, err_sz);
}

/* ---- public: cross-key rules and validation --------------------------------------------- */

/* Where a key was set, for finish messages: "file:line: ", "--set: " or "file: ". */
static void key_place(const ulsScene* sc, int key, char* out, size_t out_sz) {
  int line = sc->src.line[key];
  /* a group member (amplitude_deg for amplitude) may have set the quantity */
  if (line == 0 && kKeys[key].group != G_NONE) {
    for (int k = 0; k < K_COUNT; ++k) {
      if (kKeys[k].group == kKeys[key].group && sc->src.line[k] != 0) line = sc->src.line[k];
    }
  }
  if (line > 0) {
    snprintf(out, out_sz, "%s:%d: ", sc->path, line);
  } else if (line == ULS_LINE_SET) {
    snprintf(out, out_sz, "--set: ");
  } else if (sc->path[0]) {
    snprintf(out, out_sz, "%s: ", sc->path);
  } else {
    out[0] = '\0';
  }
}

static void links_place(const ulsScene* sc, char* out, size_t out_sz) {
  int line = sc->src.line[K_LINKS];
  if (line > 0) {
    snprintf(out, out_sz, " (line %d)", line);
  } else if (line == ULS_LINE_SET) {
    snprintf(out, out_sz, " (--set)");
  } else {
    snprintf(out, out_sz, " (default)");
  }
}

/* A joint list: 1 value -> every joint; N-1 values -> one per joint; else an error. */
static ulStatus resolve_joint_list(const ulsScene* sc, int key, double* values, int given,
                                   int allow_one, char* err, size_t err_sz) {
  int nj = sc->params.nlink - 1;
  if (given == 0 || given == nj) return UL_OK;
  if (given == 1 && allow_one) {
    for (int j = 1; j < UL_MAX_JOINTS; ++j) values[j] = values[0];
    return UL_OK;
  }
  char place[600], lp[32];
  key_place(sc, key, place, sizeof place);
  links_place(sc, lp, sizeof lp);
  const KeyDef* kd = &kKeys[key];
  if (allow_one) {
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                    "%s%s.%s: %d values given, but body.links = %d%s needs 1 (all joints) or "
                    "%d (one per joint)",
                    place, kSections[kd->section], kd->name, given, sc->params.nlink, lp, nj);
  }
  return ul_fail(UL_ERR_RANGE, err, err_sz,
                  "%s%s.%s: %d values given, but body.links = %d%s needs exactly %d "
                  "(links 1..N-1, relative to the heading)",
                  place, kSections[kd->section], kd->name, given, sc->params.nlink, lp, nj);
}

/* environment.ratio R for one pair of coefficients (tangential t, normal n): n = R t.
 * A normal coefficient given explicitly must agree with R t (relative 1e-9: a file may
 * print R t to 10 digits), unless it comes from an older source than R or t (the file,
 * when R or t is set by --set): then it is replaced, as any --set replaces the file's
 * value. So `--set environment.c_t=...` (or `--vary`) on a scene with a ratio keeps the
 * ratio. Every key is (re)set when a scene is made from its text and overrides, so this
 * runs once per finished scene. */
static ulStatus resolve_ratio(ulsScene* sc, int kt, int kn, const double* t, double* n, char* err,
                              size_t err_sz) {
  const int* line = sc->src.line;
  if (line[K_RATIO] == 0) return UL_OK;
  double want = sc->ratio * *t;
  int older = line[kn] > 0 && (line[K_RATIO] == ULS_LINE_SET || line[kt] == ULS_LINE_SET);
  if (line[kn] == 0 || older) {
    *n = want;
    return UL_OK;
  }
  if (fabs(*n - want) <= 1e-9 * fmax(fabs(*n), fabs(want))) return UL_OK;
  char place[600], where_r[32], where_t[32];
  key_place(sc, kn, place, sizeof place);
  describe_source(line[K_RATIO], where_r, sizeof where_r);
  if (line[kt] != 0) {
    describe_source(line[kt], where_t, sizeof where_t);
  } else {
    snprintf(where_t, sizeof where_t, "default");
  }
  return ul_fail(UL_ERR_RANGE, err, err_sz,
                 "%senvironment.%s = %.10g contradicts environment.ratio = %.10g (%s): with "
                 "environment.%s = %.10g (%s) the ratio gives %s = %.10g; give the ratio or "
                 "%s, not both",
                 place, kKeys[kn].name, *n, sc->ratio, where_r, kKeys[kt].name, *t, where_t,
                 kKeys[kn].name, want, kKeys[kn].name);
}

ulStatus uls_scene_finish(ulsScene* sc, char* err, size_t err_sz) {
  if (!sc) return ul_fail(UL_ERR_ARG, err, err_sz, "uls_scene_finish: sc is NULL");
  ulParams* p = &sc->params;
  char place[600];
  ulStatus st;

  /* lists against the final body.links (which may come after them in the file) */
  st = resolve_joint_list(sc, K_STIFFNESS, p->stiffness, sc->src.n_stiffness, 1, err, err_sz);
  if (st != UL_OK) return st;
  st = resolve_joint_list(sc, K_DAMPING, p->damping, sc->src.n_damping, 1, err, err_sz);
  if (st != UL_OK) return st;
  int theta_key = sc->src.line[K_THETA_DEG] != 0 ? K_THETA_DEG : K_THETA;
  st = resolve_joint_list(sc, theta_key, p->init_theta, sc->src.n_theta, 0, err, err_sz);
  if (st != UL_OK) return st;

  /* environment.ratio: the normal coefficients follow the tangential ones */
  st = resolve_ratio(sc, K_MU_T, K_MU_N, &p->mu_t, &p->mu_n, err, err_sz);
  if (st != UL_OK) return st;
  st = resolve_ratio(sc, K_C_T, K_C_N, &p->c_t, &p->c_n, err, err_sz);
  if (st != UL_OK) return st;

  /* measuring window */
  if (!(p->t_end > p->t_start)) {
    int key = sc->src.line[K_END] != 0 ? K_END : K_START;
    key_place(sc, key, place, sizeof place);
    return ul_fail(UL_ERR_RANGE, err, err_sz, "%srun.end = %.10g: must be > run.start = %.10g s",
                    place, p->t_end, p->t_start);
  }

  /* the regulariser's width belongs to the tanh law */
  if (sc->src.line[K_FRICTION_EPS] != 0 && p->friction_law != UL_FRICTION_TANH) {
    key_place(sc, K_FRICTION_EPS, place, sizeof place);
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "%senvironment.friction_eps = %.10g: applies to the tanh law only, but "
                   "environment.friction_law = %s (set environment.friction_law = tanh, or drop "
                   "friction_eps)",
                   place, p->friction_eps, ul_friction_law_name(p->friction_law));
  }
  if (!p->inertia && p->env != UL_ENV_VISCOUS) {
    key_place(sc, K_INERTIA, place, sizeof place);
    return ul_fail(UL_ERR_RANGE, err, err_sz,
                   "%sbody.inertia = off: needs environment.kind = viscous (dry friction needs "
                   "inertia; got %s)",
                   place, ul_env_name(p->env));
  }

  /* every engine's own rules on its section (contact friction needs a dry medium, ...);
     the message names "section.key" first, which says where that key was set */
  for (int i = 0; i < ule_engine_count(); ++i) {
    uleOptionsBlock opts;
    char msg[512];
    const uleEngine* e = ule_engine_at(i);
    if (!e->options) continue;
    st = uls_scene_engine_options(sc, e, NULL, &opts, msg, sizeof msg);
    if (st != UL_OK) {
      const uleOption* o = NULL;
      size_t m = strlen(e->name);
      if (strncmp(msg, e->name, m) == 0 && msg[m] == '.') {
        char key[ULE_KEY_MAX];
        size_t n = 0;
        while (n + 1 < sizeof key && (isalnum((unsigned char)msg[m + 1 + n]) || msg[m + 1 + n] == '_')) {
          key[n] = msg[m + 1 + n];
          ++n;
        }
        key[n] = '\0';
        o = ule_option_find(sc->engine[i].opt, sc->engine[i].n, key);
      }
      if (o && o->line > 0) {
        snprintf(place, sizeof place, "%s:%d: ", sc->path, o->line);
      } else if (o) {
        snprintf(place, sizeof place, "--set: ");
      } else if (sc->path[0]) {
        snprintf(place, sizeof place, "%s: ", sc->path);
      } else {
        place[0] = '\0';
      }
      return ul_fail(st, err, err_sz, "%s%s", place, msg);
    }
  }

  /* everything else: the core's rules; the message names "section.key" first */
  char msg[512];
  st = ul_params_validate(p, msg, sizeof msg);
  if (st != UL_OK) {
    char token[64];
    size_t n = 0;
    while (n + 1 < sizeof token && (islower((unsigned char)msg[n]) || isdigit((unsigned char)msg[n]) ||
                                    msg[n] == '_' || msg[n] == '.')) {
      token[n] = msg[n];
      ++n;
    }
    token[n] = '\0';
    int key = -1;
    const char* dot = strchr(token, '.');
    if (dot) {
      char sec[32];
      size_t m = (size_t)(dot - token);
      if (m < sizeof sec) {
        memcpy(sec, token, m);
        sec[m] = '\0';
        int s = section_id(sec);
        if (s >= 0) key = key_id(s, dot + 1);
      }
    }
    if (key >= 0) {
      key_place(sc, key, place, sizeof place);
    } else if (sc->path[0]) {
      snprintf(place, sizeof place, "%s: ", sc->path);
    } else {
      place[0] = '\0';
    }
    return ul_fail(st, err, err_sz, "%s%s", place, msg);
  }
  return UL_OK;
}

/* ---- public: lookups ------------------------------------------------------------------- */

static const ulsEntry* find_entry(const ulsEntry* e, int n, const char* name) {
  if (!name) return NULL;
  for (int i = 0; i < n; ++i) {
    if (strcmp(e[i].name, name) == 0) return &e[i];
  }
  return NULL;
}

const ulsEntry* uls_scene_expect(const ulsScene* sc, const char* name) {
  return sc ? find_entry(sc->expect, sc->n_expect, name) : NULL;
}

const ulsEntry* uls_scene_tolerance(const ulsScene* sc, const char* name) {
  return sc ? find_entry(sc->tolerance, sc->n_tolerance, name) : NULL;
}

int uls_scene_key_line(const ulsScene* sc, const char* key) {
  if (!sc || !key) return 0;
  const char* dot = strchr(key, '.');
  if (!dot) return 0;
  const uleOption* o = uls_scene_option(sc, key);
  if (o) return o->line;
  for (int k = 0; k < K_COUNT; ++k) {
    const char* sec = kSections[kKeys[k].section];
    size_t m = strlen(sec);
    if ((size_t)(dot - key) == m && strncmp(key, sec, m) == 0 && strcmp(dot + 1, kKeys[k].name) == 0) {
      return sc->src.line[k];
    }
  }
  return 0;
}

int uls_scene_key_from_set(const ulsScene* sc, const char* key) {
  const char* dot = key ? strchr(key, '.') : NULL;
  if (!sc || !dot) return 0;
  char sec[64];
  size_t m = (size_t)(dot - key);
  if (m >= sizeof sec) return 0;
  memcpy(sec, key, m);
  sec[m] = '\0';
  const int s = section_id(sec);
  if (s < 0) return 0;
  if (s == S_EXPECT || s == S_TOLERANCE) {
    /* entries of a file carry their line; an override's line is 0 */
    const ulsEntry* e = s == S_EXPECT ? uls_scene_expect(sc, dot + 1) : uls_scene_tolerance(sc, dot + 1);
    return e && e->line <= 0;
  }
  if (s >= S_COUNT) {
    const uleOption* o = uls_scene_option(sc, key);
    return o && o->line == ULS_LINE_SET;
  }
  const int k = key_id(s, dot + 1);
  if (k < 0) return 0;
  if (sc->src.line[k] == ULS_LINE_SET) return 1;
  for (int j = 0; kKeys[k].group != G_NONE && j < K_COUNT; ++j) {
    if (kKeys[j].group == kKeys[k].group && sc->src.line[j] == ULS_LINE_SET) return 1;
  }
  return 0;
}

int uls_metric_known(const char* name, int for_tolerance) {
  return ul_metric_accepted(ul_metric_find(name), for_tolerance);
}

const uleOption* uls_scene_option(const ulsScene* sc, const char* key) {
  const char* dot = key ? strchr(key, '.') : NULL;
  if (!sc || !dot) return NULL;
  for (int i = 0; i < ule_engine_count(); ++i) {
    const char* name = ule_engine_at(i)->name;
    size_t m = strlen(name);
    if ((size_t)(dot - key) == m && strncmp(key, name, m) == 0) {
      return ule_option_find(sc->engine[i].opt, sc->engine[i].n, dot + 1);
    }
  }
  return NULL;
}

/* ---- public: writing ------------------------------------------------------------------- */

/* Shortest %.{15,16,17}g text that strtod reads back to exactly v. */
static const char* num(char buf[32], double v) {
  for (int prec = 15; prec <= 17; ++prec) {
    snprintf(buf, 32, "%.*g", prec, v);
    if (strtod(buf, NULL) == v) break;
  }
  return buf;
}

/* "key = v1, v2, ..." with at most 4 values per line; further lines are indented
 * continuations (libinih's multi-line values), so no line exceeds libinih's limit. */
static void write_list(FILE* f, const char* key, const double* v, int n) {
  char b[32];
  fprintf(f, "%s = ", key);
  for (int i = 0; i < n; ++i) {
    if (i > 0) fputs(i % 4 == 0 ? "\n    " : ", ", f);
    fputs(num(b, v[i]), f);
  }
  fputc('\n', f);
}

static void write_joint_list(FILE* f, const char* key, const double* v, int nj) {
  int uniform = 1;
  for (int j = 1; j < nj; ++j) {
    if (memcmp(&v[j], &v[0], sizeof v[0]) != 0) uniform = 0;
  }
  write_list(f, key, v, uniform ? 1 : nj);
}

ulStatus uls_scene_write(const ulsScene* sc, FILE* f) {
  if (!sc || !f) return UL_ERR_ARG;
  if (!title_writable(sc->title, NULL)) return UL_ERR_ARG;
  const ulParams* p = &sc->params;
  int nj = p->nlink - 1;
  if (nj < 1 || nj > UL_MAX_JOINTS) return UL_ERR_ARG;
  char a[32], b[32], c[32], d[32];

  fputs("; undulab scene, all keys explicit (uls_scene_write); loads back to the same scene\n", f);
  if (sc->path[0]) {
    /* fuzz finding (tests/fuzz/regress/scene/long_path): this line, too, must stay within
       libinih's INI_MAX_LINE (200), so a long path shows only its last 160 characters */
    const char* shown = sc->path;
    size_t plen = strlen(shown);
    fputs("; source: ", f);
    if (plen > 160) {
      fputs("...", f);
      shown += plen - 160;
    }
    for (const char* ch = shown; *ch; ++ch) fputc((unsigned char)*ch < 0x20 ? '?' : *ch, f);
    fputc('\n', f);
  }
  if (sc->title[0]) fprintf(f, "\n[scene]\ntitle = %s\n", sc->title);

  fprintf(f, "\n[body]\nlinks = %d\nlength = %s\nmass = %s\n", p->nlink, num(a, p->length),
          num(b, p->mass));
  write_joint_list(f, "stiffness", p->stiffness, nj);
  write_joint_list(f, "damping", p->damping, nj);
  if (!p->inertia) fputs("inertia = off\n", f);

  fprintf(f, "\n[environment]\nkind = %s\nmu_t = %s\nmu_n = %s\nc_t = %s\nc_n = %s\n",
          ul_env_name(p->env), num(a, p->mu_t), num(b, p->mu_n), num(c, p->c_t), num(d, p->c_n));
  if (sc->src.line[K_RATIO] != 0) fprintf(f, "ratio = %s\n", num(a, sc->ratio));
  fprintf(f, "gravity = %s\nfriction_law = %s\n", num(a, p->gravity),
          ul_friction_law_name(p->friction_law));
  if (p->friction_law == UL_FRICTION_TANH) fprintf(f, "friction_eps = %s\n", num(b, p->friction_eps));

  fprintf(f, "\n[gait]\namplitude = %s\nomega = %s\nphase = %s\n", num(a, p->amplitude),
          num(b, p->omega), num(c, p->phase));

  fputs("\n[initial]\n", f);
  write_list(f, "theta", p->init_theta, nj);

  fprintf(f, "\n[run]\nstart = %s\nend = %s\nprotocol = %s\nintegrator = %s\n", num(a, p->t_start),
          num(b, p->t_end), ul_protocol_name(p->protocol), ul_integrator_name(p->integrator));
  fprintf(f, "rtol = %s\natol = %s\nsample_dt = %s\nmax_steps = %ld\n", num(a, p->rtol),
          num(b, p->atol), num(c, p->sample_dt), p->max_steps);
  fprintf(f, "periodic_tol = %s\nperiodic_cycles = %d\nmax_cycles = %d\n", num(a, p->periodic_tol),
          p->periodic_cycles, p->max_cycles);

  if (sc->n_expect > 0) {
    fputs("\n[expect]\n", f);
    for (int i = 0; i < sc->n_expect; ++i) {
      fprintf(f, "%s = %s\n", sc->expect[i].name, num(a, sc->expect[i].value));
    }
  }
  if (sc->n_tolerance > 0) {
    fputs("\n[tolerance]\n", f);
    for (int i = 0; i < sc->n_tolerance; ++i) {
      fprintf(f, "%s = %s\n", sc->tolerance[i].name, num(a, sc->tolerance[i].value));
    }
  }

  /* engine sections: every key that is set, or has a value to write when it is not */
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    int header = 0;
    for (int k = 0; k < e->n_keys; ++k) {
      const uleKey* key = &e->keys[k];
      const uleOption* o = ule_option_find(sc->engine[i].opt, sc->engine[i].n, key->name);
      const char* v = o ? o->value : key->fallback;
      if (!v) continue;
      if (!header) fprintf(f, "\n[%s]\n", e->name);
      header = 1;
      if (o && key->type == ULE_KEY_NUMBER) v = num(a, strtod(o->value, NULL));
      fprintf(f, "%s = %s\n", key->name, v);
    }
  }

  if (fflush(f) != 0 || ferror(f)) return UL_ERR_IO;
  return UL_OK;
}

/* ---- public: every key ------------------------------------------------------------------- */

ulStatus uls_scene_each_key(const ulsScene* sc, ulsKeyFn fn, void* user) {
  if (!sc || !fn) return UL_ERR_ARG;
  /* the writer's text is the one list of "every key explicit": split it */
  FILE* t = tmpfile();
  if (!t) return UL_ERR_IO;
  char* ini = NULL;
  ulStatus st = uls_scene_write(sc, t);
  long len = st == UL_OK && fflush(t) == 0 ? ftell(t) : -1;
  if (st == UL_OK && (len < 0 || fseek(t, 0, SEEK_SET) != 0)) st = UL_ERR_IO;
  if (st == UL_OK && !(ini = malloc((size_t)len + 1))) st = UL_ERR_NOMEM;
  if (st == UL_OK && fread(ini, 1, (size_t)len, t) != (size_t)len) st = UL_ERR_IO;
  fclose(t);
  if (st != UL_OK) {
    free(ini);
    return st;
  }
  ini[len] = '\0';
  /* "section.key" = value pairs; an indented continuation joins its list with ", " */
  enum { CAP = ULS_MAX_KEYS + 2 * ULS_MAX_ENTRIES + ULE_MAX_ENGINES * ULS_SECTION_KEYS };
  char sec[64] = "";
  char(*key)[128] = malloc(CAP * sizeof *key);
  char** val = malloc(CAP * sizeof *val);
  int* owned = calloc(CAP, sizeof *owned);
  int n = 0;
  if (!key || !val || !owned) st = UL_ERR_NOMEM;
  for (char *line = ini, *next = NULL; st == UL_OK && line && *line; line = next) {
    next = strchr(line, '\n');
    if (next) *next++ = '\0';
    if (line[0] == ';' || line[0] == '\0') continue;
    if (line[0] == '[') {
      char* end = strchr(line, ']');
      if (end) *end = '\0';
      snprintf(sec, sizeof sec, "%s", line + 1);
      continue;
    }
    if (line[0] == ' ') {
      if (n == 0) continue;
      char* cont = line;
      while (*cont == ' ') ++cont;
      size_t la = strlen(val[n - 1]), lb = strlen(cont);
      char* joined = malloc(la + 2 + lb + 1);
      if (!joined) {
        st = UL_ERR_NOMEM;
        break;
      }
      memcpy(joined, val[n - 1], la);
      memcpy(joined + la, ", ", 2);
      memcpy(joined + la + 2, cont, lb + 1);
      if (owned[n - 1]) free(val[n - 1]);
      val[n - 1] = joined;
      owned[n - 1] = 1;
      continue;
    }
    char* eq = strstr(line, " = ");
    if (!eq || n >= CAP) continue;
    *eq = '\0';
    snprintf(key[n], sizeof key[n], "%s.%s", sec, line);
    val[n] = eq + 3;
    owned[n] = 0;
    ++n;
  }
  for (int i = 0; st == UL_OK && i < n; ++i) fn(key[i], val[i], uls_scene_key_from_set(sc, key[i]), user);
  for (int i = 0; owned && i < n; ++i) {
    if (owned[i]) free(val[i]);
  }
  free(owned);
  free(val);
  free(key);
  free(ini);
  return st;
}
