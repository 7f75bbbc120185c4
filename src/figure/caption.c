/* undulab figures: the caption line. Every figure names its fixed parameters, read from
 * the scene each panel runs (the preset's scene and sets, the panel's sets, the
 * program's --set): a parameter the legend varies reads "as legend", one that a panel
 * puts on its x axis is left out for that panel, one that differs between panels is
 * given per panel ("M = 0.35 kg (a, b)"). Parameters that rarely change (gravity,
 * phase, initial shape, inertia, atol) appear only when they are not the defaults.
 * The program's overrides (--points, --set, --overlay) go on a line of their own, so
 * a figure made with them cannot pass for a committed one.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figure_internal.h"
#include "ul/figure.h"

#define CAP_MAX_PARAMS 2
#define CAP_MAX_KEYS 5

/* One parameter of an item: the scene keys that set it and its symbol. */
typedef struct CapParam {
  const char* keys[CAP_MAX_KEYS];
  const char* sym;
} CapParam;

/* Environments an item is about. */
enum { ENV_ALL = 0, ENV_DRY = 1, ENV_VISCOUS = 2 };

/* Text of an item for params q, without the parameters in skip (bit per param). */
typedef void (*CapFmt)(const ulParams* q, unsigned skip, char* out, size_t sz);

typedef struct CapItem {
  CapParam param[CAP_MAX_PARAMS];
  int env;            /* ENV_*: the panels it applies to */
  int nondefault;     /* 1: shown only where it differs from ul_params_default() */
  CapFmt fmt;
} CapItem;

static void cat(char* out, size_t sz, const char* fmt, const char* a, const char* b) {
  size_t n = strlen(out);
  if (n < sz) snprintf(out + n, sz - n, fmt, a, b);
}

static void num(double v, char* out, size_t sz) { ulf_num(v, out, sz); }

/* A per-joint list: one value if all joints agree, else all of them. */
static void joint_list(const double* v, int nj, char* out, size_t sz) {
  out[0] = '\0';
  int same = 1;
  for (int j = 1; j < nj; ++j) same &= v[j] == v[0];
  for (int j = 0; j < (same ? 1 : nj); ++j) {
    char b[32];
    num(v[j], b, sizeof b);
    cat(out, sz, "%s%s", j ? ", " : "", b);
  }
}

static void fmt_links(const ulParams* q, unsigned skip, char* out, size_t sz) {
  (void)skip;
  snprintf(out, sz, "N = %d", q->nlink);
}
static void fmt_mass(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  (void)skip;
  num(q->mass, b, sizeof b);
  snprintf(out, sz, "M = %s kg", b);
}
static void fmt_length(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  (void)skip;
  num(q->length, b, sizeof b);
  snprintf(out, sz, "L = %s m", b);
}
static void fmt_stiffness(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[128];
  (void)skip;
  joint_list(q->stiffness, q->nlink - 1, b, sizeof b);
  snprintf(out, sz, "k = %s N m/rad", b);
}
static void fmt_damping(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[128];
  (void)skip;
  joint_list(q->damping, q->nlink - 1, b, sizeof b);
  snprintf(out, sz, "b = %s N m s/rad", b);
}
static void fmt_inertia(const ulParams* q, unsigned skip, char* out, size_t sz) {
  (void)skip;
  snprintf(out, sz, "%s", q->inertia ? "with inertia" : "inertialess");
}
/* normal and tangential coefficients: "μn = 3, μt = 0.07 (ratio 42.9)", or the one that
 * is not varied */
static void pair(double n, double t, const char* sn, const char* st, const char* unit,
                 unsigned skip, char* out, size_t sz) {
  char a[32], b[32];
  num(n, a, sizeof a);
  num(t, b, sizeof b);
  const char* sp = unit[0] ? " " : "";
  out[0] = '\0';
  if (!(skip & 1u) && !(skip & 2u)) {
    if (t > 0) {
      snprintf(out, sz, "%s = %s, %s = %s%s%s (ratio %.3g)", sn, a, st, b, sp, unit, n / t);
    } else {
      snprintf(out, sz, "%s = %s, %s = %s%s%s", sn, a, st, b, sp, unit);
    }
  } else if (!(skip & 1u)) {
    snprintf(out, sz, "%s = %s%s%s", sn, a, sp, unit);
  } else if (!(skip & 2u)) {
    snprintf(out, sz, "%s = %s%s%s", st, b, sp, unit);
  }
}
static void fmt_mu(const ulParams* q, unsigned skip, char* out, size_t sz) {
  pair(q->mu_n, q->mu_t, "\xce\xbcn", "\xce\xbct", "", skip, out, sz);
}
static void fmt_c(const ulParams* q, unsigned skip, char* out, size_t sz) {
  pair(q->c_n, q->c_t, "Cn", "Ct", "N s m\xe2\x81\xbb\xc2\xb2", skip, out, sz);
}
static void fmt_gravity(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  (void)skip;
  num(q->gravity, b, sizeof b);
  snprintf(out, sz, "g = %s m s\xe2\x81\xbb\xc2\xb2", b);
}
static void fmt_friction(const ulParams* q, unsigned skip, char* out, size_t sz) {
  (void)skip;
  if (q->friction_law == UL_FRICTION_TANH) {
    char b[32];
    num(q->friction_eps, b, sizeof b);
    snprintf(out, sz, "tanh friction (\xce\xb5 = %s m/s)", b);
  } else {
    snprintf(out, sz, "%s friction", ul_friction_law_name(q->friction_law));
  }
}
static void fmt_amplitude(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  (void)skip;
  num(q->amplitude * 180.0 / UL_PI, b, sizeof b);
  snprintf(out, sz, "a = %s\xc2\xb0", b);
}
/* omega as a multiple of pi where it is one (2 pi, pi/2, 8 pi) */
static void fmt_omega(const ulParams* q, unsigned skip, char* out, size_t sz) {
  (void)skip;
  const double r = q->omega / UL_PI;
  static const int dens[] = {1, 2, 3, 4, 6};
  for (size_t i = 0; i < sizeof dens / sizeof dens[0]; ++i) {
    const double nd = r * dens[i];
    const long n = lround(nd);
    if (n > 0 && n < 1000 && fabs(nd - (double)n) < 1e-9 * fmax(1.0, nd)) {
      char numer[24] = "";
      if (n != 1) snprintf(numer, sizeof numer, "%ld", n);
      if (dens[i] == 1) {
        snprintf(out, sz, "\xcf\x89 = %s\xcf\x80 rad/s", numer);
      } else {
        snprintf(out, sz, "\xcf\x89 = %s\xcf\x80/%d rad/s", numer, dens[i]);
      }
      return;
    }
  }
  char b[32];
  num(q->omega, b, sizeof b);
  snprintf(out, sz, "\xcf\x89 = %s rad/s", b);
}
static void fmt_phase(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  (void)skip;
  num(q->phase * 180.0 / UL_PI, b, sizeof b);
  snprintf(out, sz, "phase = %s\xc2\xb0", b);
}
static void fmt_theta(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[160] = "";
  (void)skip;
  for (int i = 0; i < q->nlink - 1; ++i) {
    char v[32];
    num(q->init_theta[i] * 180.0 / UL_PI, v, sizeof v);
    cat(b, sizeof b, "%s%s", i ? ", " : "", v);
  }
  snprintf(out, sz, "\xce\xb8(0) = %s\xc2\xb0", b);
}
static void fmt_window(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char a[32], b[32];
  (void)skip;
  if (q->protocol == UL_PROTOCOL_PERIODIC) {
    num(q->periodic_tol, a, sizeof a);
    snprintf(out, sz, "periodic protocol (settled to %s, %d cycles)", a, q->periodic_cycles);
  } else {
    num(q->t_start, a, sizeof a);
    num(q->t_end, b, sizeof b);
    snprintf(out, sz, "window [%s, %s] s from rest", a, b);
  }
}
static void fmt_solver(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  num(q->rtol, b, sizeof b);
  out[0] = '\0';
  if (!(skip & 1u)) cat(out, sz, "%s integrator%s", ul_integrator_name(q->integrator), "");
  if (!(skip & 2u)) cat(out, sz, "%srtol = %s", out[0] ? ", " : "", b);
}
static void fmt_atol(const ulParams* q, unsigned skip, char* out, size_t sz) {
  char b[32];
  (void)skip;
  num(q->atol, b, sizeof b);
  snprintf(out, sz, "atol = %s", b);
}

static const CapItem kItems[] = {
    {{{{"body.links"}, "N"}}, ENV_ALL, 0, fmt_links},
    {{{{"body.mass"}, "M"}}, ENV_ALL, 0, fmt_mass},
    {{{{"body.length"}, "L"}}, ENV_ALL, 0, fmt_length},
    {{{{"body.stiffness"}, "k"}}, ENV_ALL, 0, fmt_stiffness},
    {{{{"body.damping"}, "b"}}, ENV_ALL, 0, fmt_damping},
    {{{{"body.inertia"}, "inertia"}}, ENV_ALL, 1, fmt_inertia},
    {{{{"environment.mu_n"}, "\xce\xbcn"}, {{"environment.mu_t"}, "\xce\xbct"}}, ENV_DRY, 0, fmt_mu},
    {{{{"environment.c_n"}, "Cn"}, {{"environment.c_t"}, "Ct"}}, ENV_VISCOUS, 0, fmt_c},
    {{{{"environment.gravity"}, "g"}}, ENV_DRY, 1, fmt_gravity},
    {{{{"gait.amplitude", "gait.amplitude_deg"}, "a"}}, ENV_ALL, 0, fmt_amplitude},
    {{{{"gait.omega", "gait.frequency"}, "\xcf\x89"}}, ENV_ALL, 0, fmt_omega},
    {{{{"gait.phase", "gait.phase_deg"}, "phase"}}, ENV_ALL, 1, fmt_phase},
    {{{{"initial.theta", "initial.theta_deg"}, "\xce\xb8(0)"}}, ENV_ALL, 1, fmt_theta},
    {{{{"run.start", "run.end", "run.protocol", "run.periodic_tol", "run.periodic_cycles"},
       "window"}},
     ENV_ALL, 0, fmt_window},
    {{{{"environment.friction_law", "environment.friction_eps"}, "friction"}}, ENV_DRY, 0,
     fmt_friction},
    {{{{"run.integrator"}, "integrator"}, {{"run.rtol"}, "rtol"}}, ENV_ALL, 0, fmt_solver},
    {{{{"run.atol"}, "atol"}}, ENV_ALL, 1, fmt_atol},
};
#define NITEMS ((int)(sizeof kItems / sizeof kItems[0]))

/* 1 if key is one of the keys of param cp. */
static int key_in_param(const char* key, const CapParam* cp) {
  for (int i = 0; i < CAP_MAX_KEYS && cp->keys[i]; ++i) {
    if (strcmp(key, cp->keys[i]) == 0) return 1;
  }
  return 0;
}

/* 1 if axis ax sets one of the keys of param cp. */
static int axis_sets(const ulwAxis* ax, const CapParam* cp) {
  for (int k = 0; k < ax->nkeys; ++k) {
    if (key_in_param(ax->keys[k], cp)) return 1;
  }
  return 0;
}

/* 1 if sym is one of the ", "-separated tokens of list. */
static int has_token(const char* list, const char* sym) {
  const size_t n = strlen(sym);
  for (const char* t = list; *t;) {
    const char* e = strstr(t, ", ");
    const size_t len = e ? (size_t)(e - t) : strlen(t);
    if (len == n && strncmp(t, sym, n) == 0) return 1;
    if (!e) break;
    t = e + 2;
  }
  return 0;
}

/* Appends item text s to out with the "; " separator. */
static void add(char* out, size_t sz, const char* s) {
  if (!s[0]) return;
  cat(out, sz, "%s%s", out[0] ? "; " : "", s);
}

static int env_applies(int env, ulEnvKind k) {
  if (env == ENV_DRY) return k == UL_ENV_DRY || k == UL_ENV_HYBRID;
  if (env == ENV_VISCOUS) return k == UL_ENV_VISCOUS || k == UL_ENV_HYBRID;
  return 1;
}

void ulf_caption(const ulfPreset* p, const ulwPlan* plans, const ulfArgs* a,
                 const char* overlay_engine, char* fixed, size_t fixed_sz, char* overrides,
                 size_t overrides_sz) {
  if (fixed_sz) fixed[0] = '\0';
  if (overrides_sz) overrides[0] = '\0';
  const int np = p->npanels;
  const int nleg = p->nlegend;
  ulParams* q = calloc((size_t)(np > 0 ? np : 1), sizeof *q);
  ulsScene* sc = malloc(sizeof *sc);
  if (!q || !sc || np == 0) {
    free(q);
    free(sc);
    return;
  }
  /* the scene of each panel as its runs see it (finished; the raw params if that fails) */
  for (int k = 0; k < np; ++k) {
    memcpy(sc, &plans[k].base, sizeof *sc);
    q[k] = uls_scene_finish(sc, NULL, 0) == UL_OK ? sc->params : plans[k].base.params;
  }
  free(sc);
  const ulParams def = ul_params_default();
  const ulwAxis* legend_axes = plans[0].axes;

  /* the legend's parameters: "k, b as legend", placed at the first item they belong to */
  char legend_txt[256] = "";
  int legend_at = -1;
  for (int i = 0; i < nleg && i < plans[0].naxes; ++i) {
    const ulwAxis* ax = &legend_axes[i];
    for (int k = 0; k < ax->nkeys; ++k) {
      const char* sym = ax->keys[k];
      for (int it = 0; it < NITEMS; ++it) {
        for (int pi = 0; pi < CAP_MAX_PARAMS && kItems[it].param[pi].sym; ++pi) {
          if (key_in_param(ax->keys[k], &kItems[it].param[pi])) {
            sym = kItems[it].param[pi].sym;
            if (legend_at < 0 || it < legend_at) legend_at = it;
          }
        }
      }
      if (!has_token(legend_txt, sym)) {
        cat(legend_txt, sizeof legend_txt, "%s%s", legend_txt[0] ? ", " : "", sym);
      }
    }
  }
  if (legend_txt[0]) cat(legend_txt, sizeof legend_txt, "%s%s", " as legend", "");
  if (legend_at < 0 && legend_txt[0]) add(fixed, fixed_sz, legend_txt);

  char (*txt)[256] = calloc((size_t)np, sizeof *txt);
  if (!txt) {
    free(q);
    return;
  }
  for (int it = 0; it < NITEMS; ++it) {
    const CapItem* item = &kItems[it];
    if (it == legend_at) add(fixed, fixed_sz, legend_txt);
    unsigned legend_mask = 0;
    int nparam = 0;
    for (int pi = 0; pi < CAP_MAX_PARAMS && item->param[pi].sym; ++pi, ++nparam) {
      for (int i = 0; i < nleg; ++i) {
        if (axis_sets(&legend_axes[i], &item->param[pi])) legend_mask |= 1u << pi;
      }
    }
    const unsigned all = (1u << nparam) - 1u;
    if (legend_mask == all) continue;
    /* the text in each panel it applies to ("" where the panel varies it on x) */
    int napply = 0, shown = 0;
    for (int k = 0; k < np; ++k) {
      txt[k][0] = '\0';
      if (!env_applies(item->env, q[k].env)) continue;
      ++napply;
      unsigned skip = legend_mask;
      const ulwAxis* xa = &plans[k].axes[plans[k].naxes - 1];
      for (int pi = 0; pi < nparam; ++pi) {
        if (axis_sets(xa, &item->param[pi])) skip |= 1u << pi;
      }
      if (skip == all) continue;
      item->fmt(&q[k], skip, txt[k], sizeof txt[k]);
      if (item->nondefault) {
        char d[256] = "";
        item->fmt(&def, skip, d, sizeof d);
        if (strcmp(d, txt[k]) == 0) {
          txt[k][0] = '\0';
          continue;
        }
      }
      if (txt[k][0]) ++shown;
    }
    if (shown == 0) continue;
    /* group the panels by text: one text for all, else "text (a, b)" per group */
    for (int k = 0; k < np; ++k) {
      if (!txt[k][0]) continue;
      int first = 1;
      for (int j = 0; j < k; ++j) first &= strcmp(txt[j], txt[k]) != 0 || !txt[j][0];
      if (!first) continue;
      int count = 0;
      char labels[64] = "";
      for (int j = k; j < np; ++j) {
        if (strcmp(txt[j], txt[k]) == 0) {
          ++count;
          cat(labels, sizeof labels, "%s%s", labels[0] ? ", " : "", p->panels[j].label);
        }
      }
      char one[400];
      if (count == napply) {
        snprintf(one, sizeof one, "%s", txt[k]);
      } else {
        snprintf(one, sizeof one, "%s (%s)", txt[k], labels);
      }
      add(fixed, fixed_sz, one);
    }
  }
  free(txt);

  /* engine and resolution */
  {
    char b[160];
    snprintf(b, sizeof b, "native engine%s%s%s", overlay_engine ? " (markers: " : "",
             overlay_engine ? overlay_engine : "", overlay_engine ? ")" : "");
    add(fixed, fixed_sz, b);
    int nx = plans[0].axes[plans[0].naxes - 1].count;
    for (int k = 1; k < np; ++k) {
      if (plans[k].axes[plans[k].naxes - 1].count != nx) nx = -1;
    }
    if (nx > 0) {
      snprintf(b, sizeof b, "%d points per curve", nx);
      add(fixed, fixed_sz, b);
    }
  }
  free(q);

  /* the program's overrides */
  if (a && overrides_sz) {
    char b[ULF_TXT + 16];
    if (a->points > 0) {
      snprintf(b, sizeof b, "--points %d", a->points);
      cat(overrides, overrides_sz, "%s%s", overrides[0] ? " " : "", b);
    }
    if (a->overlay_points > 0) {
      snprintf(b, sizeof b, "--overlay %d", a->overlay_points);
      cat(overrides, overrides_sz, "%s%s", overrides[0] ? " " : "", b);
    }
    for (int i = 0; i < a->nsets; ++i) {
      snprintf(b, sizeof b, "--set %s", a->sets[i]);
      cat(overrides, overrides_sz, "%s%s", overrides[0] ? " " : "", b);
    }
  }
}

/* ---- PLplot text -> plain text ---------------------------------------------------------- */

/* PLplot's #g Greek letters: Latin key -> UTF-8 (the PLplot manual's table). */
static const char* greek(char c) {
  static const char* const lower[26] = {
      "\xce\xb1", "\xce\xb2", "\xcf\x87", "\xce\xb4", "\xce\xb5", "\xcf\x86", "\xce\xb3",
      "\xce\xb7", "\xce\xb9", NULL,       "\xce\xba", "\xce\xbb", "\xce\xbc", "\xce\xbd",
      "\xce\xbf", "\xcf\x80", NULL,       "\xcf\x81", "\xcf\x83", "\xcf\x84", "\xcf\x85",
      NULL,       "\xcf\x89", "\xce\xbe", "\xcf\x88", "\xce\xb6"};
  static const char* const upper[26] = {
      "\xce\x91", "\xce\x92", "\xce\xa7", "\xce\x94", "\xce\x95", "\xce\xa6", "\xce\x93",
      "\xce\x97", "\xce\x99", NULL,       "\xce\x9a", "\xce\x9b", "\xce\x9c", "\xce\x9d",
      "\xce\x9f", "\xce\xa0", NULL,       "\xce\xa1", "\xce\xa3", "\xce\xa4", "\xce\xa5",
      NULL,       "\xce\xa9", "\xce\x9e", "\xce\xa8", "\xce\x96"};
  if (c >= 'a' && c <= 'z') return lower[c - 'a'];
  if (c >= 'A' && c <= 'Z') return upper[c - 'A'];
  return NULL;
}

void ulf_plain_text(const char* s, char* out, size_t out_sz) {
  size_t n = 0;
  if (out_sz == 0) return;
  for (; *s && n + 1 < out_sz; ++s) {
    const char* put = NULL;
    char one[2] = {0, 0};
    if (s[0] == '#' && s[1]) {
      const char c = s[1];
      if (c == '#') {
        put = "#";
        ++s;
      } else if (c == 'g' && s[2] && greek(s[2])) {
        put = greek(s[2]);
        s += 2;
      } else if (c == 'u' || c == 'd' || c == 'b' || c == '+' || c == '-') {
        ++s; /* super/subscript, backspace, overline, underline: no plain form */
        continue;
      } else if (c == '(' || c == '[') {
        const char close = c == '(' ? ')' : ']';
        const char* e = strchr(s, close);
        if (e) {
          s = e;
          continue;
        }
        one[0] = *s;
        put = one;
      } else if (c == 'f' && s[2]) {
        s += 2; /* font change: #fn, #fr, #fi, #fs */
        continue;
      } else {
        one[0] = *s;
        put = one;
      }
    } else {
      one[0] = *s;
      put = one;
    }
    const size_t len = strlen(put);
    if (n + len >= out_sz) break;
    memcpy(out + n, put, len);
    n += len;
  }
  out[n] = '\0';
}
