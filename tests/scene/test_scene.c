/* test_scene: the scene loader (src/scene). Every shipped scene loads and finishes
 * with the paper's numbers; --set overrides and is checked like a file line; lists
 * resolve against the final body.links; uls_scene_write round-trips bit for bit;
 * errors carry file:line, key and rule. Fast: nothing here runs the model. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/core.h"
#include "ul/scene.h"
#include "ul_test.h"

static char g_err[2048];

/* Loads and finishes an inline INI text named "t.ini". */
static ulStatus load_text(const char* text, ulsScene* sc) {
  g_err[0] = '\0';
  ulStatus st = uls_scene_parse_string(text, "t.ini", sc, g_err, sizeof g_err);
  if (st == UL_OK) st = uls_scene_finish(sc, g_err, sizeof g_err);
  return st;
}

static ulStatus load_file(const char* name, ulsScene* sc) {
  char path[1024];
  snprintf(path, sizeof path, "%s/%s", UL_SCENES_DIR, name);
  g_err[0] = '\0';
  ulStatus st = uls_scene_load(path, sc, g_err, sizeof g_err);
  if (st == UL_OK) st = uls_scene_finish(sc, g_err, sizeof g_err);
  if (st != UL_OK) fprintf(stderr, "    %s: %s\n", name, g_err);
  return st;
}

static int contains(const char* hay, const char* needle) {
  if (!strstr(hay, needle)) {
    fprintf(stderr, "    message '%s' lacks '%s'\n", hay, needle);
    return 0;
  }
  return 1;
}

/* Field-by-field equality (bitwise for doubles) of everything a run depends on. */
static int params_equal(const ulParams* a, const ulParams* b) {
  int ok = 1;
#define SAME(x) \
  if (memcmp(&a->x, &b->x, sizeof a->x) != 0) { fprintf(stderr, "    params differ: %s\n", #x); ok = 0; }
  SAME(nlink) SAME(length) SAME(mass) SAME(env) SAME(mu_t) SAME(mu_n) SAME(c_t) SAME(c_n)
  SAME(gravity) SAME(friction_eps) SAME(amplitude) SAME(omega) SAME(phase) SAME(protocol)
  SAME(t_start) SAME(t_end) SAME(periodic_tol) SAME(periodic_cycles) SAME(max_cycles)
  SAME(integrator) SAME(rtol) SAME(atol) SAME(sample_dt) SAME(max_steps) SAME(cookie)
#undef SAME
  if (a->nlink == b->nlink) {
    for (int j = 0; j < a->nlink - 1; ++j) {
      if (memcmp(&a->stiffness[j], &b->stiffness[j], sizeof(double)) != 0 ||
          memcmp(&a->damping[j], &b->damping[j], sizeof(double)) != 0 ||
          memcmp(&a->init_theta[j], &b->init_theta[j], sizeof(double)) != 0) {
        fprintf(stderr, "    params differ at joint/link %d\n", j + 1);
        ok = 0;
      }
    }
  }
  return ok;
}

static int entries_equal(const ulsEntry* a, int na, const ulsEntry* b, int nb) {
  if (na != nb) return 0;
  for (int i = 0; i < na; ++i) {
    if (strcmp(a[i].name, b[i].name) != 0 || memcmp(&a[i].value, &b[i].value, sizeof(double)) != 0) {
      return 0;
    }
  }
  return 1;
}

static int scenes_equal(const ulsScene* a, const ulsScene* b) {
  int ok = params_equal(&a->params, &b->params);
  if (strcmp(a->title, b->title) != 0) { fprintf(stderr, "    titles differ\n"); ok = 0; }
  if (!entries_equal(a->expect, a->n_expect, b->expect, b->n_expect)) {
    fprintf(stderr, "    [expect] differs\n");
    ok = 0;
  }
  if (!entries_equal(a->tolerance, a->n_tolerance, b->tolerance, b->n_tolerance)) {
    fprintf(stderr, "    [tolerance] differs\n");
    ok = 0;
  }
  /* engine sections ([bullet] ...): the options each engine reads from them */
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    uleOptionsBlock oa, ob;
    if (uls_scene_engine_options(a, e, NULL, &oa, NULL, 0) != UL_OK ||
        uls_scene_engine_options(b, e, NULL, &ob, NULL, 0) != UL_OK ||
        memcmp(&oa, &ob, e->options_size) != 0) {
      fprintf(stderr, "    [%s] differs\n", e->name);
      ok = 0;
    }
  }
  return ok;
}

static const char* const kShipped[] = {
    "base_dry.ini",   "base_viscous.ini", "corn_snake.ini", "celegans_a.ini", "celegans_b.ini",
    "celegans_c.ini", "celegans_d.ini",   "celegans_e.ini", "celegans_f.ini",
};
#define N_SHIPPED (int)(sizeof kShipped / sizeof kShipped[0])

/* ---- defaults and shipped scenes ------------------------------------------------------ */

static void test_default_is_core_default(void) {
  ulsScene sc;
  uls_scene_default(&sc);
  ulParams d = ul_params_default();
  UL_CHECK(params_equal(&sc.params, &d));
  UL_CHECK(sc.path[0] == '\0' && sc.title[0] == '\0');
  UL_CHECK(sc.n_expect == 0 && sc.n_tolerance == 0);
  UL_CHECK(!uls_scene_option(&sc, "bullet.dt") && !uls_scene_option(&sc, "bullet.friction"));
  /* NULL path: the built-in default, which finishes as is */
  ulsScene sc2;
  UL_CHECK(uls_scene_load(NULL, &sc2, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_finish(&sc2, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(params_equal(&sc2.params, &d));
}

static void test_shipped_scenes_load(void) {
  for (int i = 0; i < N_SHIPPED; ++i) {
    ulsScene sc;
    UL_CHECK(load_file(kShipped[i], &sc) == UL_OK);
    UL_CHECK(sc.title[0] != '\0');
    UL_CHECK(strstr(sc.path, kShipped[i]) != NULL);
  }
  /* and any other .ini file that lands in scenes/ later */
  DIR* d = opendir(UL_SCENES_DIR);
  UL_CHECK(d != NULL);
  if (!d) return;
  int n = 0;
  for (struct dirent* e; (e = readdir(d)) != NULL;) {
    size_t len = strlen(e->d_name);
    if (len < 5 || strcmp(e->d_name + len - 4, ".ini") != 0) continue;
    ulsScene sc;
    UL_CHECK(load_file(e->d_name, &sc) == UL_OK);
    ++n;
  }
  closedir(d);
  UL_CHECK(n >= N_SHIPPED);
}

static void test_base_dry_is_the_default(void) {
  ulsScene sc;
  UL_CHECK(load_file("base_dry.ini", &sc) == UL_OK);
  ulParams d = ul_params_default();
  UL_CHECK(params_equal(&sc.params, &d));
}

static void test_base_viscous(void) {
  ulsScene sc;
  UL_CHECK(load_file("base_viscous.ini", &sc) == UL_OK);
  const ulParams* p = &sc.params;
  UL_CHECK(p->env == UL_ENV_VISCOUS);
  UL_CHECK(p->nlink == 3 && p->length == 0.5 && p->mass == 0.35);
  UL_CHECK(p->c_t == 0.07 && p->c_n == 3.0);
  UL_CHECK(p->stiffness[0] == 1.0 && p->stiffness[1] == 1.0);
  UL_CHECK(p->damping[0] == 0.1 && p->damping[1] == 0.1);
  UL_CHECK_NEAR(p->amplitude, UL_PI / 6, 0, 1e-15);
  UL_CHECK_NEAR(p->omega, 2 * UL_PI, 0, 1e-15);
}

static void test_corn_snake(void) {
  ulsScene sc;
  UL_CHECK(load_file("corn_snake.ini", &sc) == UL_OK);
  const ulParams* p = &sc.params;
  UL_CHECK(p->env == UL_ENV_DRY);
  UL_CHECK(p->mass == 0.73 && p->length == 1.313);
  UL_CHECK(p->stiffness[0] == 0.01196 && p->stiffness[1] == 0.01196);
  UL_CHECK(p->damping[0] == 0.15 && p->damping[1] == 0.15);
  UL_CHECK(p->mu_n == 0.2 && p->mu_t == 0.05);
  UL_CHECK_NEAR(p->amplitude, 7 * UL_PI / 37, 0, 1e-15);
  UL_CHECK_NEAR(p->omega, 2 * UL_PI * 1.5, 0, 1e-15); /* frequency = 1.5 Hz */
  const ulsEntry* e = uls_scene_expect(&sc, "power");
  UL_CHECK(e && e->value == 3.17 && e->line > 0);
  e = uls_scene_expect(&sc, "speed");
  UL_CHECK(e && e->value == 0.027);
  UL_CHECK(uls_scene_expect(&sc, "cot") == NULL);
}

static void test_celegans_rows(void) {
  static const struct {
    char row;
    double k, speed, power;
  } rows[] = {
      {'a', 2.45e-10, 0.198e-3, 72.63e-12}, {'b', 2.45e-9, 0.17e-3, 583.26e-12},
      {'c', 1.92e-10, 0.1943e-3, 58.16e-12}, {'d', 2.27e-8, 0.024e-3, 713.12e-12},
      {'e', 5.96e-13, 0.0024e-3, 11.86e-12}, {'f', 4.42e-13, 0.00166e-3, 11.86e-12},
  };
  /* c_t fitted from table 1 (README "Optimisation", `undulab optimize`), c_n by the ratio */
  double ct = 0.04927;
  for (size_t i = 0; i < sizeof rows / sizeof rows[0]; ++i) {
    char name[32];
    snprintf(name, sizeof name, "celegans_%c.ini", rows[i].row);
    ulsScene sc;
    UL_CHECK(load_file(name, &sc) == UL_OK);
    const ulParams* p = &sc.params;
    UL_CHECK(p->env == UL_ENV_VISCOUS && p->nlink == 3);
    UL_CHECK(p->length == 1.15e-3);
    UL_CHECK_NEAR(p->mass, 1150.0 * 80.0 * 80.0 / 1.6e6 * 1e-9, 0, 1e-12); /* 4.6 ug */
    UL_CHECK(p->stiffness[0] == rows[i].k && p->stiffness[1] == rows[i].k);
    UL_CHECK(p->damping[0] == 4.34e-13);
    UL_CHECK_NEAR(p->omega, 4 * UL_PI, 0, 1e-15);
    UL_CHECK_NEAR(p->amplitude, 11 * UL_PI / 100, 0, 1e-15);
    UL_CHECK(p->c_t == ct && sc.ratio == 4.1);
    UL_CHECK_NEAR(p->c_n / p->c_t, 4.1, 0, 1e-15);
    const ulsEntry* s = uls_scene_expect(&sc, "speed");
    const ulsEntry* w = uls_scene_expect(&sc, "power");
    const ulsEntry* j = uls_scene_expect(&sc, "energy_per_cycle"); /* the same number in J */
    UL_CHECK(s && w && j);
    if (s) UL_CHECK_NEAR(s->value, rows[i].speed, 0, 1e-12);
    if (w) UL_CHECK_NEAR(w->value, rows[i].power, 0, 1e-12);
    if (j) UL_CHECK_NEAR(j->value, rows[i].power, 0, 1e-12);
  }
}

/* ---- --set --------------------------------------------------------------------------- */

static void test_set_overrides(void) {
  ulsScene sc;
  char path[1024];
  snprintf(path, sizeof path, "%s/corn_snake.ini", UL_SCENES_DIR);
  UL_CHECK(uls_scene_load(path, &sc, g_err, sizeof g_err) == UL_OK);
  int amp_line = uls_scene_key_line(&sc, "gait.amplitude");
  UL_CHECK(amp_line > 0);
  UL_CHECK(uls_scene_set(&sc, "body.length=0.7", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, " body.mass = 2 ", g_err, sizeof g_err) == UL_OK);
  /* the other spelling of a quantity the file set: replaces it */
  UL_CHECK(uls_scene_set(&sc, "gait.amplitude_deg=20", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "gait.omega=3", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "environment.kind=hybrid", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "body.damping=0.1, 0.2", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "expect.speed=0.05", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "expect.cot=10", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "tolerance.path_rms=0.02", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "bullet.dt=0.001", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "run.protocol=periodic", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "scene.title=overridden", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_finish(&sc, g_err, sizeof g_err) == UL_OK);
  const ulParams* p = &sc.params;
  UL_CHECK(p->length == 0.7 && p->mass == 2.0);
  UL_CHECK_NEAR(p->amplitude, 20 * UL_PI / 180, 0, 1e-15);
  UL_CHECK(p->omega == 3.0 && p->env == UL_ENV_HYBRID && p->protocol == UL_PROTOCOL_PERIODIC);
  UL_CHECK(p->damping[0] == 0.1 && p->damping[1] == 0.2);
  UL_CHECK(p->stiffness[0] == 0.01196); /* untouched keys keep the file's values */
  UL_CHECK(strcmp(sc.title, "overridden") == 0);
  UL_CHECK(uls_scene_key_line(&sc, "gait.amplitude") == 0);
  UL_CHECK(uls_scene_key_line(&sc, "gait.amplitude_deg") == ULS_LINE_SET);
  UL_CHECK(uls_scene_key_line(&sc, "body.stiffness") > 0);
  UL_CHECK(uls_scene_key_line(&sc, "body.nosuch") == 0);
  const ulsEntry* e = uls_scene_expect(&sc, "speed");
  UL_CHECK(e && e->value == 0.05 && e->line == 0);
  e = uls_scene_expect(&sc, "power");
  UL_CHECK(e && e->value == 3.17 && e->line > 0);
  UL_CHECK(sc.n_expect == 3);
  e = uls_scene_tolerance(&sc, "path_rms");
  UL_CHECK(e && e->value == 0.02);
  UL_CHECK(uls_scene_option(&sc, "bullet.dt") &&
           strtod(uls_scene_option(&sc, "bullet.dt")->value, NULL) == 0.001);
}

static void test_set_errors(void) {
  static const struct {
    const char* set;
    ulStatus status;
    const char* msg;
  } cases[] = {
      {"body.length=-0.5", UL_ERR_RANGE, "--set: body.length = -0.5: must be > 0 m"},
      {"body.length", UL_ERR_PARSE, "--set: 'body.length': expected section.key=value"},
      {"length=0.5", UL_ERR_PARSE, "expected section.key=value"},
      {"bdy.length=0.5", UL_ERR_PARSE, "unknown section [bdy]"},
      {"body.lenght=0.5", UL_ERR_PARSE, "body.lenght: unknown key in [body]"},
      {"body.length=", UL_ERR_PARSE, "body.length: empty value"},
      {"body.length=0.5m", UL_ERR_PARSE, "body.length = 0.5m: not a number"},
      {"body.mass=nan", UL_ERR_RANGE, "body.mass = nan: must be a finite number"},
      {"body.mass=inf", UL_ERR_RANGE, "body.mass = inf: must be a finite number"},
      {"body.mass=1e999", UL_ERR_RANGE, "must be a finite number"},
      {"body.links=1", UL_ERR_RANGE, "body.links = 1: must be an integer in [2, 128]"},
      {"body.links=129", UL_ERR_RANGE, "body.links = 129"},
      {"body.links=3.5", UL_ERR_PARSE, "body.links = 3.5: not an integer"},
      {"body.stiffness=1,-2", UL_ERR_RANGE, "item 2 (-2) must be >= 0"},
      {"gait.amplitude=0", UL_ERR_RANGE, "gait.amplitude = 0: must be in (0, pi/2] rad"},
      {"gait.amplitude=1.6", UL_ERR_RANGE, "must be in (0, pi/2] rad"},
      {"gait.amplitude_deg=91", UL_ERR_RANGE, "must be in (0, 90] degrees"},
      {"environment.kind=wet", UL_ERR_RANGE, "environment.kind = wet: must be one of dry"},
      {"environment.mu_n=-1", UL_ERR_RANGE, "environment.mu_n = -1: must be >= 0"},
      {"run.rtol=0", UL_ERR_RANGE, "run.rtol = 0: must be > 0"},
      {"run.integrator=euler", UL_ERR_RANGE, "run.integrator = euler"},
      {"expect.sped=1", UL_ERR_PARSE, "expect.sped = 1: unknown metric"},
      {"expect.path_rms=1", UL_ERR_PARSE, "belongs in [tolerance] only"},
      {"tolerance.cot=-0.1", UL_ERR_RANGE, "tolerance.cot = -0.1: a relative tolerance must be > 0"},
      {"bullet.friction=sticky", UL_ERR_RANGE, "bullet.friction = sticky"},
      {"scene.title=a ; b", UL_ERR_RANGE, "scene.title"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    ulsScene sc;
    uls_scene_default(&sc);
    g_err[0] = '\0';
    ulStatus st = uls_scene_set(&sc, cases[i].set, g_err, sizeof g_err);
    if (st != cases[i].status) fprintf(stderr, "    --set %s: status %d\n", cases[i].set, (int)st);
    UL_CHECK(st == cases[i].status);
    UL_CHECK(strncmp(g_err, "--set: ", 7) == 0);
    UL_CHECK(contains(g_err, cases[i].msg));
  }
}

static void test_set_twice_and_contradictions(void) {
  ulsScene sc;
  uls_scene_default(&sc);
  UL_CHECK(uls_scene_set(&sc, "body.length=0.3", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "body.length=0.4", g_err, sizeof g_err) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "body.length: given twice with --set"));

  uls_scene_default(&sc);
  UL_CHECK(uls_scene_set(&sc, "gait.omega=3", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "gait.frequency=2", g_err, sizeof g_err) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "gait.frequency contradicts gait.omega (--set)"));

  uls_scene_default(&sc);
  UL_CHECK(uls_scene_set(&sc, "expect.speed=1", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, "expect.speed=2", g_err, sizeof g_err) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "expect.speed: given twice with --set"));

  /* a --set list length is checked against the final links, like a file's */
  uls_scene_default(&sc);
  UL_CHECK(uls_scene_set(&sc, "body.stiffness=1 2 3", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_finish(&sc, g_err, sizeof g_err) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "--set: body.stiffness: 3 values given, but body.links = 3 (default)"));
  UL_CHECK(uls_scene_set(&sc, "body.links=4", g_err, sizeof g_err) == UL_OK);
  UL_CHECK(uls_scene_finish(&sc, g_err, sizeof g_err) == UL_OK);
  UL_CHECK(sc.params.stiffness[2] == 3.0);
}

/* ---- lists ------------------------------------------------------------------------------ */

static void test_lists(void) {
  ulsScene sc;
  /* per-joint list before the links key it depends on */
  UL_CHECK(load_text("[body]\n"
                     "stiffness = 1, 2, 3, 4\n"
                     "damping = 0.5 0.25  0.125\t0.0625\n"
                     "links = 5\n"
                     "[initial]\n"
                     "theta_deg = 10, -10, 0, 90\n",
                     &sc) == UL_OK);
  const ulParams* p = &sc.params;
  UL_CHECK(p->nlink == 5);
  for (int j = 0; j < 4; ++j) {
    UL_CHECK(p->stiffness[j] == j + 1.0);
    UL_CHECK(p->damping[j] == 0.5 / (1 << j));
  }
  UL_CHECK_NEAR(p->init_theta[0], 10 * UL_PI / 180, 0, 1e-15);
  UL_CHECK_NEAR(p->init_theta[1], -10 * UL_PI / 180, 0, 1e-15);
  UL_CHECK(p->init_theta[2] == 0.0);
  UL_CHECK_NEAR(p->init_theta[3], UL_PI / 2, 0, 1e-15);

  /* one value: every joint */
  UL_CHECK(load_text("[body]\nlinks = 6\nstiffness = 2.5\n", &sc) == UL_OK);
  for (int j = 0; j < 5; ++j) UL_CHECK(sc.params.stiffness[j] == 2.5);

  /* a list continues on indented lines (libinih multi-line values) */
  UL_CHECK(load_text("[body]\nlinks = 7\nstiffness = 1, 2,\n"
                     "    3 ; comment\n"
                     "\n"
                     "  ; an indented comment line\n"
                     "    4, 5, 6\n"
                     "mass = 1\n",
                     &sc) == UL_OK);
  for (int j = 0; j < 6; ++j) UL_CHECK(sc.params.stiffness[j] == j + 1.0);
  UL_CHECK(sc.params.mass == 1.0);

  /* wrong lengths */
  UL_CHECK(load_text("[body]\nlinks = 4\nstiffness = 1, 2\n", &sc) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "t.ini:3: body.stiffness: 2 values given, but body.links = 4 (line 2) "
                           "needs 1 (all joints) or 3 (one per joint)"));
  UL_CHECK(load_text("[body]\ndamping = 1, 2, 3\n", &sc) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "t.ini:2: body.damping: 3 values given, but body.links = 3 (default)"));
  UL_CHECK(load_text("[initial]\ntheta = 0.1\n", &sc) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "t.ini:2: initial.theta: 1 values given, but body.links = 3 (default) "
                           "needs exactly 2"));
  UL_CHECK(load_text("[body]\nlinks = 2\n[initial]\ntheta = 0.1\n", &sc) == UL_OK);
  UL_CHECK(sc.params.init_theta[0] == 0.1);

  /* bad items */
  UL_CHECK(load_text("[body]\nstiffness = 1,,2\n", &sc) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "t.ini:2: body.stiffness = 1,,2: empty list item"));
  UL_CHECK(load_text("[body]\nstiffness = 1, 2,\n", &sc) == UL_OK); /* trailing comma */
  UL_CHECK(load_text("[body]\nstiffness = ,1, 2\n", &sc) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "t.ini:2: body.stiffness = ,1, 2: empty list item"));
  UL_CHECK(load_text("[body]\nstiffness = 1, x\n", &sc) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "item 2 (x) is not a number"));
  UL_CHECK(load_text("[initial]\ntheta = 0, 4\n", &sc) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "item 2 (4) must be in [-pi, pi] rad"));
  {
    /* one value more than the joints of the longest body: UL_MAX_LINKS values */
    char text[1024] = "[body]\nstiffness =";
    for (int i = 1; i <= UL_MAX_LINKS; ++i) { /* indented continuation lines of 16 values */
      snprintf(text + strlen(text), sizeof text - strlen(text), "%s %d", (i % 16 == 1 && i > 1) ? "\n " : "", i);
    }
    strcat(text, "\n");
    UL_CHECK(load_text(text, &sc) == UL_ERR_RANGE);
    char want[64];
    snprintf(want, sizeof want, "more than %d values", UL_MAX_JOINTS);
    UL_CHECK(contains(g_err, want));
  }

  /* an indented line after a scalar key is a continuation: an error, not a new key */
  UL_CHECK(load_text("[body]\nlength = 0.5\n  mass = 0.3\n", &sc) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "t.ini:3: body.length: this line is indented"));
}

/* ---- errors with places --------------------------------------------------------------------- */

static void test_file_errors(void) {
  static const struct {
    const char* text;
    ulStatus status;
    const char* msg;
  } cases[] = {
      {"[body]\nlength = -0.5\n", UL_ERR_RANGE, "t.ini:2: body.length = -0.5: must be > 0 m"},
      {"; c\n[bodyy]\nlength = 1\n", UL_ERR_PARSE, "t.ini:2: unknown section [bodyy]"},
      {"[body]\n\n\nlenght = 1\n", UL_ERR_PARSE, "t.ini:4: body.lenght: unknown key in [body] (keys: links"},
      {"[body]\nmass = 1\nmass = 2\n", UL_ERR_PARSE, "t.ini:3: body.mass: duplicate key (first set at line 2)"},
      {"[body]\nmass = 1\n[gait]\nomega = 1\n[body]\nmass = 2\n", UL_ERR_PARSE, "t.ini:6: body.mass: duplicate key"},
      {"[body]\nmass =\n", UL_ERR_PARSE, "t.ini:2: body.mass: empty value"},
      {"[body]\nmass = 0.35 # kg\n", UL_ERR_PARSE, "comments after a value start with ' ;'"},
      {"[body]\nmass = 0.35 ; kg\nlength = 0x1p-1\n", UL_OK, ""},
      {"[gait]\namplitude = 0.5\namplitude_deg = 30\n", UL_ERR_RANGE,
       "t.ini:3: gait.amplitude_deg contradicts gait.amplitude (line 2): give only one of them"},
      {"[gait]\nfrequency = 1\nomega = 1\n", UL_ERR_RANGE, "t.ini:3: gait.omega contradicts gait.frequency"},
      {"[gait]\nphase_deg = 1\nphase = 1\n", UL_ERR_RANGE, "gait.phase contradicts gait.phase_deg"},
      {"[initial]\ntheta = 0, 0\ntheta_deg = 0, 0\n", UL_ERR_RANGE, "initial.theta_deg contradicts initial.theta"},
      {"length = 1\n", UL_ERR_PARSE, "t.ini:1: length: key outside any [section]"},
      {"[body]\nlength\n", UL_ERR_PARSE, "t.ini:2: 'length': expected 'key = value'"},
      {"[body\nlength = 1\n", UL_ERR_PARSE, "t.ini:1: section header without closing ']'"},
      {"[body] x\n", UL_ERR_PARSE, "t.ini:1: unexpected text after [body]"},
      {"[body]\nlength = 1\n  [gait]\n", UL_ERR_PARSE, "t.ini:3: indented section header"},
      {"[run]\nstart = 2\nend = 1\n", UL_ERR_RANGE, "t.ini:3: run.end = 1: must be > run.start = 2 s"},
      /* end from the core's default, start from the file: placed at start's line */
      {"[run]\nstart = 1e6\n", UL_ERR_RANGE, "t.ini:2: run.end = "},
      {"[run]\nstart = 1e6\n", UL_ERR_RANGE, ": must be > run.start = 1000000 s"},
      /* rules the core owns: ul_params_validate's message, placed at the key's line */
      {"[run]\n\nrtol = 0.5\n", UL_ERR_RANGE, "t.ini:3: run.rtol must be in"},
      {"[run]\nperiodic_tol = 2\n", UL_ERR_RANGE, "t.ini:2: run.periodic_tol must be in (0, 1)"},
      {"[gait]\nfrequency = 1e-300\n", UL_OK, ""},
      {"[bullet]\ndt = 0\n", UL_ERR_RANGE, "t.ini:2: bullet.dt = 0: must be > 0 s"},
      {"[environment]\nkind = viscous\n[bullet]\nfriction = contact\n", UL_ERR_RANGE,
       "t.ini:4: bullet.friction = contact: needs dry friction"},
      {"[expect]\nspeed = 1\nspeed = 2\n", UL_ERR_PARSE, "t.ini:3: expect.speed: duplicate key (first set at line 2)"},
      {"[expect]\nspeed = fast\n", UL_ERR_PARSE, "t.ini:2: expect.speed = fast: not a number"},
      {"[tolerance]\nphase_lag = 0\n", UL_ERR_RANGE, "tolerance.phase_lag = 0: a relative tolerance must be > 0"},
      {"[run]\nmax_steps = 1e6\n", UL_ERR_PARSE, "t.ini:2: run.max_steps = 1e6: not an integer"},
      {"[run]\nmax_steps = 99999999999999999999\n", UL_ERR_RANGE, "run.max_steps"},
      {"[scene]\ntitle = a\x01" "b\n", UL_ERR_RANGE, "scene.title"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    ulsScene sc;
    ulStatus st = load_text(cases[i].text, &sc);
    if (st != cases[i].status) {
      fprintf(stderr, "    case %zu: status %d (%s), message '%s'\n", i, (int)st, ul_status_str(st), g_err);
    }
    UL_CHECK(st == cases[i].status);
    if (cases[i].status != UL_OK) UL_CHECK(contains(g_err, cases[i].msg));
  }
}

static void test_long_line_and_binary(void) {
  char text[512];
  memset(text, 0, sizeof text);
  strcpy(text, "[scene]\ntitle = ");
  size_t n = strlen(text);
  memset(text + n, 'x', 300);
  strcat(text, "\n");
  ulsScene sc;
  UL_CHECK(load_text(text, &sc) == UL_ERR_PARSE);
  UL_CHECK(contains(g_err, "t.ini:2: line longer than"));
  /* a title of 150 characters fits a line but not ulsScene.title */
  memset(text, 0, sizeof text);
  strcpy(text, "[scene]\ntitle = ");
  memset(text + strlen(text), 'y', 150);
  strcat(text, "\n");
  UL_CHECK(load_text(text, &sc) == UL_ERR_RANGE);
  UL_CHECK(contains(g_err, "scene.title: longer than 127"));
}

static void test_missing_file(void) {
  ulsScene sc;
  g_err[0] = '\0';
  UL_CHECK(uls_scene_load("/nonexistent/dir/x.ini", &sc, g_err, sizeof g_err) == UL_ERR_IO);
  UL_CHECK(contains(g_err, "/nonexistent/dir/x.ini: cannot open"));
}

/* ---- writing ----------------------------------------------------------------------------------- */

/* Writes sc, reads it back as "rt.ini", finishes; the two must be equal, and a second
 * write must give the same bytes. */
static void round_trip(const ulsScene* sc) {
  FILE* f = tmpfile();
  UL_CHECK(f != NULL);
  if (!f) return;
  UL_CHECK(uls_scene_write(sc, f) == UL_OK);
  long size1 = ftell(f);
  rewind(f);
  char* text1 = calloc((size_t)size1 + 1, 1);
  UL_CHECK(text1 && fread(text1, 1, (size_t)size1, f) == (size_t)size1);
  rewind(f);
  ulsScene back;
  g_err[0] = '\0';
  ulStatus st = uls_scene_read(f, sc->path, &back, g_err, sizeof g_err);
  if (st == UL_OK) st = uls_scene_finish(&back, g_err, sizeof g_err);
  if (st != UL_OK) fprintf(stderr, "    reading back: %s\n%s", g_err, text1 ? text1 : "");
  UL_CHECK(st == UL_OK);
  UL_CHECK(scenes_equal(sc, &back));
  fclose(f);
  /* second generation: same text */
  f = tmpfile();
  UL_CHECK(f != NULL);
  if (f && text1) {
    UL_CHECK(uls_scene_write(&back, f) == UL_OK);
    long size2 = ftell(f);
    rewind(f);
    char* text2 = calloc((size_t)size2 + 1, 1);
    UL_CHECK(text2 && fread(text2, 1, (size_t)size2, f) == (size_t)size2);
    UL_CHECK(size1 == size2 && text2 && strcmp(text1, text2) == 0);
    free(text2);
  }
  if (f) fclose(f);
  free(text1);
}

static void test_round_trip_shipped(void) {
  for (int i = 0; i < N_SHIPPED; ++i) {
    ulsScene sc;
    UL_CHECK(load_file(kShipped[i], &sc) == UL_OK);
    round_trip(&sc);
  }
  ulsScene d;
  uls_scene_default(&d);
  round_trip(&d);
}

static void test_round_trip_everything(void) {
  /* every key away from its default; 32 links with distinct per-joint values, so the
     lists need continuation lines */
  ulsScene sc;
  uls_scene_default(&sc);
  char v[4096];
  UL_CHECK(uls_scene_set(&sc, "body.links=32", g_err, sizeof g_err) == UL_OK);
  size_t n = 0;
  for (int j = 0; j < 31; ++j) n += (size_t)snprintf(v + n, sizeof v - n, "%s%.17g", j ? "," : "body.stiffness=", 0.1 + j / 7.0);
  UL_CHECK(uls_scene_set(&sc, v, g_err, sizeof g_err) == UL_OK);
  n = 0;
  for (int j = 0; j < 31; ++j) n += (size_t)snprintf(v + n, sizeof v - n, "%s%.17g", j ? " " : "body.damping=", 1.0 / (j + 3.0));
  UL_CHECK(uls_scene_set(&sc, v, g_err, sizeof g_err) == UL_OK);
  n = 0;
  for (int j = 0; j < 31; ++j) n += (size_t)snprintf(v + n, sizeof v - n, "%s%.17g", j ? ", " : "initial.theta=", sin(j) / 3.0);
  UL_CHECK(uls_scene_set(&sc, v, g_err, sizeof g_err) == UL_OK);
  static const char* const sets[] = {
      "scene.title=Everything; set (round-trip test) #1",
      "body.length=0.123456789", "body.mass=1e-3",
      "environment.kind=hybrid", "environment.mu_t=0.1", "environment.mu_n=0.7",
      "environment.c_t=0.3", "environment.c_n=1.1", "environment.gravity=1.62",
      "environment.friction_law=tanh", "environment.friction_eps=3e-5",
      "gait.amplitude_deg=33.3", "gait.frequency=0.7", "gait.phase_deg=-45",
      "run.start=1.5", "run.end=7.25", "run.protocol=periodic", "run.integrator=dopri5",
      "run.rtol=1e-7", "run.atol=1e-9", "run.sample_dt=0.01", "run.max_steps=123456",
      "run.periodic_tol=1e-3", "run.periodic_cycles=3", "run.max_cycles=77",
      "expect.speed=-0.1", "expect.cot=1e-300", "expect.residual=0",
      "tolerance.speed=0.05", "tolerance.head_rms=0.2",
      "bullet.dt=0.0005", "bullet.friction=contact",
  };
  for (size_t i = 0; i < sizeof sets / sizeof sets[0]; ++i) {
    g_err[0] = '\0';
    ulStatus st = uls_scene_set(&sc, sets[i], g_err, sizeof g_err);
    if (st != UL_OK) fprintf(stderr, "    %s: %s\n", sets[i], g_err);
    UL_CHECK(st == UL_OK);
  }
  UL_CHECK(uls_scene_finish(&sc, g_err, sizeof g_err) == UL_OK);
  round_trip(&sc);
}

static void test_write_rejects_unwritable_title(void) {
  ulsScene sc;
  uls_scene_default(&sc);
  strcpy(sc.title, "two\nlines");
  FILE* f = tmpfile();
  UL_CHECK(f != NULL);
  if (!f) return;
  UL_CHECK(uls_scene_write(&sc, f) == UL_ERR_ARG);
  strcpy(sc.title, "comment ; inside");
  UL_CHECK(uls_scene_write(&sc, f) == UL_ERR_ARG);
  strcpy(sc.title, "fine;really");
  UL_CHECK(uls_scene_write(&sc, f) == UL_OK);
  UL_CHECK(uls_scene_write(NULL, f) == UL_ERR_ARG);
  fclose(f);
}

static void test_metric_names(void) {
  UL_CHECK(uls_metric_known("speed", 0) && uls_metric_known("speed", 1));
  UL_CHECK(uls_metric_known("residual", 0));
  UL_CHECK(!uls_metric_known("path_rms", 0) && uls_metric_known("path_rms", 1));
  UL_CHECK(!uls_metric_known("sped", 1) && !uls_metric_known(NULL, 1));
  const uleEngine* b = ule_engine_find("bullet");
  UL_CHECK(b && b->n_keys == 6 && strcmp(b->keys[1].name, "friction") == 0);
  UL_CHECK(b && strcmp(b->keys[2].name, "normal_load") == 0 && strcmp(b->keys[4].name, "tol") == 0);
  UL_CHECK(b && strcmp(b->keys[5].name, "stepper") == 0 && strcmp(b->keys[5].choices[0], "auto") == 0);
  UL_CHECK(b && strcmp(b->keys[1].choices[1], "contact") == 0 && b->keys[1].choices[2] == NULL);
}

int main(int argc, char** argv) {
  ul_test_init(argc, argv);
  UL_RUN(test_default_is_core_default);
  UL_RUN(test_shipped_scenes_load);
  UL_RUN(test_base_dry_is_the_default);
  UL_RUN(test_base_viscous);
  UL_RUN(test_corn_snake);
  UL_RUN(test_celegans_rows);
  UL_RUN(test_set_overrides);
  UL_RUN(test_set_errors);
  UL_RUN(test_set_twice_and_contradictions);
  UL_RUN(test_lists);
  UL_RUN(test_file_errors);
  UL_RUN(test_long_line_and_binary);
  UL_RUN(test_missing_file);
  UL_RUN(test_round_trip_shipped);
  UL_RUN(test_round_trip_everything);
  UL_RUN(test_write_rejects_unwritable_title);
  UL_RUN(test_metric_names);
  return ul_test_finish();
}
