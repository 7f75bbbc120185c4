/* test_engine: the engine registry (src/engine, ul/engine.h), the metrics table
 * (core/metric_table.c, ul/metrics.h) and the scene's engine sections.
 *
 * - every descriptor is complete: label, summary, key rules, variant key an enum key,
 *   step key a number key, options and extras within their bounds, defaults parse;
 * - specs NAME and NAME:VALUE, and the messages of unknown ones;
 * - the metrics table: unique names, contiguous positions in every order, the listing
 *   of [expect] / [tolerance], the getters against a real run;
 * - engine sections: parsed through the descriptor, variants, written back;
 * - modules: with UL_MODULE_PATH pointing nowhere, an engine in a module is not
 *   available and says why, a missing module file is named, the native engine runs.
 * Fast: one short viscous run.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ul/core.h"
#include "ul/engine.h"
#include "ul/metrics.h"
#include "ul/scene.h"
#include "ul_test.h"

static const uleKey* key_of(const uleEngine* e, const char* name) {
  for (int k = 0; name && k < e->n_keys; ++k) {
    if (strcmp(e->keys[k].name, name) == 0) return &e->keys[k];
  }
  return NULL;
}

static void test_descriptors(void) {
  UL_CHECK(ule_engine_count() >= 1 && ule_engine_count() <= ULE_MAX_ENGINES);
  UL_CHECK(strcmp(ule_engine_at(0)->name, ule_reference_name) == 0);
  UL_CHECK(ule_engine_at(ule_engine_count()) == NULL && ule_engine_at(-1) == NULL);
  ulParams p = ul_params_default();
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    UL_CHECK(e->name && strlen(e->name) < ULE_NAME_MAX && e->label && e->summary);
    UL_CHECK(ule_engine_find(e->name) == e && ule_engine_index(e) == i);
    for (int j = 0; j < i; ++j) UL_CHECK(strcmp(ule_engine_at(j)->name, e->name) != 0);
    UL_CHECK(e->options_size <= ULE_OPTIONS_MAX && e->n_extras <= ULE_MAX_EXTRAS);
    UL_CHECK(e->n_keys <= ULS_SECTION_KEYS);
    UL_CHECK(e->run || (e->module && e->symbol) || e->missing);
    for (int k = 0; k < e->n_keys; ++k) {
      const uleKey* key = &e->keys[k];
      UL_CHECK(key->name && key->rule && strlen(key->name) < ULE_KEY_MAX);
      UL_CHECK(key->type == ULE_KEY_NUMBER || (key->type == ULE_KEY_ENUM && key->choices && key->choices[0]));
    }
    if (e->variant_key) UL_CHECK(key_of(e, e->variant_key) && key_of(e, e->variant_key)->type == ULE_KEY_ENUM);
    if (e->step_key) UL_CHECK(key_of(e, e->step_key) && key_of(e, e->step_key)->type == ULE_KEY_NUMBER);
    uleOptionsBlock opts;
    char err[256] = "";
    UL_CHECK(ule_engine_defaults(e, &p, &opts, err, sizeof err) == UL_OK);
  }
  UL_CHECK(ule_engine_find("warp") == NULL && ule_engine_find(NULL) == NULL);
}

static void test_specs(void) {
  const uleEngine* e = NULL;
  char v[64], err[512];
  UL_CHECK(ule_spec_parse(ule_reference_name, &e, v, sizeof v, err, sizeof err) == UL_OK);
  UL_CHECK(e == ule_engine_at(0) && v[0] == '\0');
  UL_CHECK(ule_spec_parse("warp", &e, v, sizeof v, err, sizeof err) == UL_ERR_RANGE && e == NULL);
  UL_CHECK(strstr(err, "unknown engine 'warp' (available: native") != NULL);
  UL_CHECK(ule_spec_parse("native:x", &e, v, sizeof v, err, sizeof err) == UL_ERR_RANGE);
  /* every variant of every engine is a spec */
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* d = ule_engine_at(i);
    const uleKey* vk = key_of(d, d->variant_key);
    for (int c = 0; vk && vk->choices[c]; ++c) {
      char spec[128];
      snprintf(spec, sizeof spec, "%s:%s", d->name, vk->choices[c]);
      UL_CHECK(ule_spec_parse(spec, &e, v, sizeof v, err, sizeof err) == UL_OK);
      UL_CHECK(e == d && strcmp(v, vk->choices[c]) == 0);
      snprintf(spec, sizeof spec, "%s:no_such_%s", d->name, vk->choices[c]);
      UL_CHECK(ule_spec_parse(spec, &e, v, sizeof v, err, sizeof err) == UL_ERR_RANGE);
    }
  }
  char names[512];
  ule_engine_names(0, names, sizeof names);
  UL_CHECK(strncmp(names, "native", 6) == 0);
}

static void test_metric_table(void) {
  const int n = ul_metric_count();
  UL_CHECK(n > 10 && ul_metric_at(n) == NULL);
  for (int i = 0; i < n; ++i) {
    const ulMetricDef* m = ul_metric_at(i);
    UL_CHECK(m->name && m->unit && m->doc && ul_metric_find(m->name) == m);
    /* a source can state only numbers of a run */
    if (m->flags & UL_METRIC_EXPECT) UL_CHECK(m->type == UL_METRIC_REAL && !m->in_params);
    if (m->flags & UL_METRIC_MEASURED) UL_CHECK(!m->in_params);
    if (m->sweep || m->compare) UL_CHECK(m->type != UL_METRIC_CONTEXT);
  }
  /* every order is 1..k without gaps or repeats */
  for (int o = 0; o < UL_ORDER_COUNT; ++o) {
    int k = 0;
    while (ul_metric_nth((ulMetricOrder)o, k + 1)) ++k;
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const ulMetricDef* m = ul_metric_at(i);
      const int pos = o == UL_ORDER_SCENE ? m->scene : o == UL_ORDER_SWEEP ? m->sweep : m->compare;
      if (pos) ++count;
      UL_CHECK(pos >= 0 && pos <= k);
    }
    UL_CHECK(count == k && k > 0);
  }
  char list[512];
  ul_metric_list(0, list, sizeof list);
  UL_CHECK(strcmp(list, "speed, distance, duration, cot, cot_min, power, energy_per_cycle, "
                        "efficiency, dissipated, work, delta_u, residual") == 0);
  ul_metric_list(1, list, sizeof list);
  UL_CHECK(strstr(list, "residual, path_rms, head_rms, amplitude, phase_lag") != NULL);
  UL_CHECK(uls_metric_known("cot", 0) && !uls_metric_known("head_rms", 0) && uls_metric_known("head_rms", 1));
  UL_CHECK(!uls_metric_known("engine", 1) && !uls_metric_known("t_start", 0));
}

static void test_metric_values(void) {
  ulParams p = ul_params_default();
  p.env = UL_ENV_VISCOUS;
  p.t_end = 0.5;
  ulResult r;
  char err[256] = "";
  UL_CHECK(ul_run(&p, NULL, NULL, NULL, &r, err, sizeof err) == UL_OK);
  UL_CHECK(ul_metric_real(ul_metric_find("speed"), &p, &r) == r.metrics.speed);
  UL_CHECK(ul_metric_real(ul_metric_find("t_end"), &p, &r) == r.metrics.t1);
  UL_CHECK(ul_metric_real(ul_metric_find("rtol"), &p, &r) == p.rtol);
  UL_CHECK(ul_metric_long(ul_metric_find("steps"), &p, &r) == r.stats.steps);
  UL_CHECK(ul_metric_long(ul_metric_find("links"), &p, &r) == p.nlink);
  UL_CHECK(strcmp(ul_metric_text(ul_metric_find("env"), &p, &r), "viscous") == 0);
  UL_CHECK(strcmp(ul_metric_text(ul_metric_find("mode"), &p, &r), ul_mode_name(r.metrics.mode)) == 0);
  UL_CHECK(ul_metric_flag(ul_metric_find("settled"), &p, &r) == -1); /* window protocol */
  UL_CHECK(ul_metric_pair(ul_metric_find("stick_fraction"), &r, 2, 1) == r.stick_fraction[2][1]);
  UL_CHECK(isnan(ul_metric_real(ul_metric_find("mode"), &p, &r)));
}

static void test_sections(void) {
  const uleEngine* b = NULL;
  for (int i = 0; i < ule_engine_count(); ++i) {
    if (ule_engine_at(i)->variant_key && ule_engine_at(i)->step_key) b = ule_engine_at(i);
  }
  if (!b) return; /* no engine with a section */
  char text[512], err[512] = "";
  const uleKey* step = key_of(b, b->step_key);
  snprintf(text, sizeof text, "[%s]\n%s = 2e-5\n", b->name, step->name);
  ulsScene sc;
  UL_CHECK(uls_scene_parse_string(text, "t.ini", &sc, err, sizeof err) == UL_OK);
  UL_CHECK(uls_scene_finish(&sc, err, sizeof err) == UL_OK);
  char key[64];
  snprintf(key, sizeof key, "%s.%s", b->name, step->name);
  const uleOption* o = uls_scene_option(&sc, key);
  UL_CHECK(o && strcmp(o->value, "2e-5") == 0 && o->line == 2);
  UL_CHECK(uls_scene_key_line(&sc, key) == 2);
  /* a --set replaces the file's value; a second --set is refused; an override is not */
  char set[128];
  snprintf(set, sizeof set, "%s=3e-5", key);
  UL_CHECK(uls_scene_set(&sc, set, err, sizeof err) == UL_OK);
  UL_CHECK(uls_scene_set(&sc, set, err, sizeof err) == UL_ERR_PARSE && strstr(err, "given twice"));
  snprintf(set, sizeof set, "%s=4e-5", key);
  UL_CHECK(uls_scene_override(&sc, set, err, sizeof err) == UL_OK);
  UL_CHECK(strcmp(uls_scene_option(&sc, key)->value, "4e-5") == 0);
  /* the written scene has the section with the canonical number and every fallback */
  FILE* f = tmpfile();
  UL_CHECK(f && uls_scene_write(&sc, f) == UL_OK);
  if (f) {
    rewind(f);
    char buf[8192];
    size_t got = fread(buf, 1, sizeof buf - 1, f);
    buf[got] = '\0';
    snprintf(text, sizeof text, "\n[%s]\n%s = 4e-05\n", b->name, step->name);
    UL_CHECK(strstr(buf, text) != NULL);
    fclose(f);
  }
  /* a variant sets the variant key of the options, over the section */
  const uleKey* vk = key_of(b, b->variant_key);
  uleOptionsBlock o1, o2;
  ulsScene dry;
  uls_scene_default(&dry);
  UL_CHECK(uls_scene_finish(&dry, err, sizeof err) == UL_OK);
  UL_CHECK(uls_scene_engine_options(&dry, b, vk->choices[1], &o1, err, sizeof err) == UL_OK);
  snprintf(set, sizeof set, "%s.%s=%s", b->name, vk->name, vk->choices[1]);
  UL_CHECK(uls_scene_set(&dry, set, err, sizeof err) == UL_OK);
  UL_CHECK(uls_scene_engine_options(&dry, b, NULL, &o2, err, sizeof err) == UL_OK);
  UL_CHECK(memcmp(&o1, &o2, b->options_size) == 0);
  /* bad keys fail at load time with file:line:key */
  snprintf(text, sizeof text, "[%s]\nnosuch = 1\n", b->name);
  UL_CHECK(uls_scene_parse_string(text, "t.ini", &sc, err, sizeof err) == UL_ERR_PARSE);
  UL_CHECK(strstr(err, "t.ini:2: ") && strstr(err, ".nosuch: unknown key in ["));
  snprintf(text, sizeof text, "[%s]\n%s = 0\n", b->name, step->name);
  UL_CHECK(uls_scene_parse_string(text, "t.ini", &sc, err, sizeof err) == UL_ERR_RANGE);
  UL_CHECK(strstr(err, "t.ini:2: ") && strstr(err, step->rule));
}

static void test_modules(void) {
  char why[1024] = "";
  /* the native engine never needs a module */
  UL_CHECK(ule_engine_available(ule_engine_at(0), why, sizeof why));
  UL_CHECK(ule_module_open("no_such_module.so", 0, why, sizeof why) == NULL);
  UL_CHECK(strstr(why, "module no_such_module.so not found") != NULL);
  for (int i = 0; i < ule_engine_count(); ++i) {
    const uleEngine* e = ule_engine_at(i);
    if (!e->module && !e->missing) continue;
    UL_CHECK(!ule_engine_available(e, why, sizeof why));
    printf("    %s: %s\n", e->name, why);
    UL_CHECK(strstr(why, e->missing ? "built without" : "not found") != NULL);
    ulParams p = ul_params_default();
    ulResult r;
    UL_CHECK(ule_run(e, &p, NULL, NULL, NULL, NULL, &r, NULL, why, sizeof why) == UL_ERR_BACKEND);
  }
}

int main(int argc, char** argv) {
  /* modules are looked for nowhere: engines in modules must say they are missing */
  setenv("UL_MODULE_PATH", "/nonexistent-undulab-modules", 1);
  ul_test_init(argc, argv);
  UL_RUN(test_descriptors);
  UL_RUN(test_specs);
  UL_RUN(test_metric_table);
  UL_RUN(test_metric_values);
  UL_RUN(test_sections);
  UL_RUN(test_modules);
  return ul_test_finish();
}
