/* undulab run --from FILE.json: the scene of a saved run JSON, rebuilt from its
 * "inputs" (ulc_run_json, compare/run_output.c): every key with its value as INI text,
 * loaded under the saved scene's name, then the keys that came from --set applied again
 * as overrides. The rebuilt scene equals the one that ran (the values are the shortest
 * text that reads back to the same double), so the rerun prints the same bytes.
 *
 * A small reader of RFC 8259 JSON: it walks the object and keeps only "scene",
 * "engine", "version", "revision" and "inputs"; everything else is skipped (checked).
 */
#include "cli.h"
#include "cli_util.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FROM_MAX_KEYS 256
#define FROM_TEXT_MAX 4096

typedef struct Reader {
  const char* s;
  size_t i, n;
  const char* why; /* first problem */
} Reader;

typedef struct FromKey {
  char name[128];            /* "section.key" */
  char value[FROM_TEXT_MAX]; /* INI text: a number as written, "a, b" for a list, text */
  int set;                   /* listed in inputs.set */
} FromKey;

typedef struct From {
  char scene[ULS_PATH_MAX]; /* "" for the built-in default (null) */
  char engine[64];
  char version[64], revision[64];
  int has_inputs;
  FromKey* keys; /* FROM_MAX_KEYS */
  int nkeys;
  char set[FROM_MAX_KEYS][128];
  int nset;
} From;

static int bad(Reader* r, const char* why) {
  if (!r->why) r->why = why;
  return 0;
}

static void ws(Reader* r) {
  while (r->i < r->n && strchr(" \t\r\n", r->s[r->i]) && r->s[r->i]) r->i++;
}

static int peek(Reader* r) {
  ws(r);
  return r->i < r->n ? (unsigned char)r->s[r->i] : -1;
}

static int expect_char(Reader* r, char c) {
  if (peek(r) != (unsigned char)c) return bad(r, "unexpected character");
  r->i++;
  return 1;
}

/* A string into out (UTF-8; \uXXXX below 0x80 only, else '?'); out NULL: skipped. */
static int string(Reader* r, char* out, size_t out_sz) {
  if (!expect_char(r, '"')) return 0;
  size_t k = 0;
  while (r->i < r->n) {
    char c = r->s[r->i++];
    if (c == '"') {
      if (out) out[k < out_sz ? k : out_sz - 1] = '\0';
      return 1;
    }
    if ((unsigned char)c < 0x20) return bad(r, "control character in a string");
    if (c == '\\') {
      if (r->i >= r->n) break;
      char e = r->s[r->i++];
      switch (e) {
        case 'n': c = '\n'; break;
        case 't': c = '\t'; break;
        case 'r': c = '\r'; break;
        case 'b': c = '\b'; break;
        case 'f': c = '\f'; break;
        case 'u': {
          if (r->i + 4 > r->n) return bad(r, "bad \\u escape");
          char hex[5];
          memcpy(hex, r->s + r->i, 4);
          hex[4] = '\0';
          r->i += 4;
          long v = strtol(hex, NULL, 16);
          c = v < 0x80 ? (char)v : '?';
          break;
        }
        case '"': case '\\': case '/': c = e; break;
        default: return bad(r, "bad escape in a string");
      }
    }
    if (out && k + 1 < out_sz) out[k++] = c;
  }
  return bad(r, "unterminated string");
}

/* A number token, copied as written. */
static int number(Reader* r, char* out, size_t out_sz) {
  ws(r);
  size_t b = r->i;
  while (r->i < r->n && strchr("+-.0123456789eE", r->s[r->i]) && r->s[r->i]) r->i++;
  size_t len = r->i - b;
  if (len == 0) return bad(r, "expected a value");
  char tmp[64];
  if (len >= sizeof tmp) return bad(r, "number too long");
  memcpy(tmp, r->s + b, len);
  tmp[len] = '\0';
  char* end = NULL;
  (void)strtod(tmp, &end);
  if (*end != '\0') return bad(r, "bad number");
  if (out) snprintf(out, out_sz, "%s", tmp);
  return 1;
}

static int literal(Reader* r, const char* word) {
  ws(r);
  size_t m = strlen(word);
  if (r->i + m > r->n || strncmp(r->s + r->i, word, m) != 0) return bad(r, "expected a value");
  r->i += m;
  return 1;
}

static int skip_value(Reader* r, int depth) {
  if (depth > 64) return bad(r, "nested too deeply");
  int c = peek(r);
  if (c == '"') return string(r, NULL, 0);
  if (c == 't') return literal(r, "true");
  if (c == 'f') return literal(r, "false");
  if (c == 'n') return literal(r, "null");
  if (c == '[' || c == '{') {
    const char close = c == '[' ? ']' : '}';
    r->i++;
    if (peek(r) == close) {
      r->i++;
      return 1;
    }
    for (;;) {
      if (close == '}') {
        if (!string(r, NULL, 0) || !expect_char(r, ':')) return 0;
      }
      if (!skip_value(r, depth + 1)) return 0;
      if (peek(r) == ',') {
        r->i++;
        continue;
      }
      return expect_char(r, close);
    }
  }
  return number(r, NULL, 0);
}

/* One value of inputs.keys as INI text: a number, a string, or an array of numbers. */
static int key_value(Reader* r, char* out, size_t out_sz) {
  int c = peek(r);
  if (c == '"') return string(r, out, out_sz);
  if (c != '[') return number(r, out, out_sz);
  r->i++;
  size_t k = 0;
  out[0] = '\0';
  if (peek(r) == ']') return bad(r, "empty list in inputs.keys");
  for (;;) {
    char item[64];
    if (!number(r, item, sizeof item)) return 0;
    int w = snprintf(out + k, out_sz - k, "%s%s", k ? ", " : "", item);
    if (w < 0 || (size_t)w >= out_sz - k) return bad(r, "list too long");
    k += (size_t)w;
    if (peek(r) == ',') {
      r->i++;
      continue;
    }
    return expect_char(r, ']');
  }
}

static int inputs(Reader* r, From* fr) {
  if (!expect_char(r, '{')) return 0;
  fr->has_inputs = 1;
  if (peek(r) == '}') {
    r->i++;
    return 1;
  }
  for (;;) {
    char name[64];
    if (!string(r, name, sizeof name) || !expect_char(r, ':')) return 0;
    if (strcmp(name, "keys") == 0) {
      if (!expect_char(r, '{')) return 0;
      while (peek(r) != '}') {
        if (fr->nkeys >= FROM_MAX_KEYS) return bad(r, "too many keys in inputs.keys");
        FromKey* k = &fr->keys[fr->nkeys];
        if (!string(r, k->name, sizeof k->name) || !expect_char(r, ':') ||
            !key_value(r, k->value, sizeof k->value)) {
          return 0;
        }
        if (!strchr(k->name, '.')) return bad(r, "a key of inputs.keys is not section.key");
        fr->nkeys++;
        if (peek(r) != ',') break;
        r->i++;
      }
      if (!expect_char(r, '}')) return 0;
    } else if (strcmp(name, "set") == 0) {
      if (!expect_char(r, '[')) return 0;
      while (peek(r) != ']') {
        if (fr->nset >= FROM_MAX_KEYS) return bad(r, "too many keys in inputs.set");
        if (!string(r, fr->set[fr->nset], sizeof fr->set[0])) return 0;
        fr->nset++;
        if (peek(r) != ',') break;
        r->i++;
      }
      if (!expect_char(r, ']')) return 0;
    } else if (!skip_value(r, 1)) {
      return 0;
    }
    if (peek(r) == ',') {
      r->i++;
      continue;
    }
    return expect_char(r, '}');
  }
}

static int top(Reader* r, From* fr) {
  if (!expect_char(r, '{')) return 0;
  if (peek(r) == '}') {
    r->i++;
    return 1;
  }
  for (;;) {
    char name[64];
    if (!string(r, name, sizeof name) || !expect_char(r, ':')) return 0;
    int ok = 1;
    if (strcmp(name, "inputs") == 0) {
      ok = inputs(r, fr);
    } else if (strcmp(name, "scene") == 0 && peek(r) == '"') {
      ok = string(r, fr->scene, sizeof fr->scene);
    } else if (strcmp(name, "engine") == 0 && peek(r) == '"') {
      ok = string(r, fr->engine, sizeof fr->engine);
    } else if (strcmp(name, "version") == 0 && peek(r) == '"') {
      ok = string(r, fr->version, sizeof fr->version);
    } else if (strcmp(name, "revision") == 0 && peek(r) == '"') {
      ok = string(r, fr->revision, sizeof fr->revision);
    } else {
      ok = skip_value(r, 1);
    }
    if (!ok) return 0;
    if (peek(r) == ',') {
      r->i++;
      continue;
    }
    if (!expect_char(r, '}')) return 0;
    if (peek(r) != -1) return bad(r, "text after the JSON object");
    return 1;
  }
}

static char* read_all(const char* path, size_t* len) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  char* buf = NULL;
  size_t n = 0, cap = 0;
  for (;;) {
    if (n + 4096 + 1 > cap) {
      cap = (cap ? 2 * cap : 65536);
      char* b = realloc(buf, cap);
      if (!b) {
        free(buf);
        fclose(f);
        return NULL;
      }
      buf = b;
    }
    size_t got = fread(buf + n, 1, 4096, f);
    n += got;
    if (got < 4096) break;
  }
  int err = ferror(f);
  fclose(f);
  if (err) {
    free(buf);
    return NULL;
  }
  buf[n] = '\0';
  *len = n;
  return buf;
}

/* Appends text to the growing INI buffer; -1 when out of memory. */
static int put(char** buf, size_t* n, size_t* cap, const char* text) {
  size_t m = strlen(text);
  if (*n + m + 1 > *cap) {
    size_t c = *cap ? *cap : 4096;
    while (*n + m + 1 > c) c *= 2;
    char* b = realloc(*buf, c);
    if (!b) return -1;
    *buf = b;
    *cap = c;
  }
  memcpy(*buf + *n, text, m + 1);
  *n += m;
  return 0;
}

int ul_cli_scene_from_json(const char* cmd, const char* path, ulsScene* out, char* engine,
                           size_t engine_sz, char* note, size_t note_sz) {
  if (note && note_sz) note[0] = '\0';
  int code = UL_EXIT_USAGE;
  size_t len = 0;
  char* text = read_all(path, &len);
  From* fr = calloc(1, sizeof *fr);
  FromKey* keys = calloc(FROM_MAX_KEYS, sizeof *keys);
  char* ini = NULL;
  size_t n = 0, cap = 0;
  char err[1024] = "";
  if (!fr || !keys) {
    ul_cli_error(cmd, "out of memory");
    code = UL_EXIT_NUMERIC;
    goto done;
  }
  if (!text) {
    ul_cli_error(cmd, "--from %s: cannot read: %s", path, strerror(errno));
    goto done;
  }
  fr->keys = keys;
  Reader r = {text, 0, len, NULL};
  if (!top(&r, fr)) {
    ul_cli_error(cmd, "--from %s: not a run JSON: %s at byte %zu", path, r.why ? r.why : "bad JSON",
                 r.i);
    goto done;
  }
  if (!fr->has_inputs || fr->nkeys == 0) {
    ul_cli_error(cmd, "--from %s: no \"inputs\" (made by undulab run --json before version "
                 "0.1.0 recorded them?); nothing to rerun", path);
    goto done;
  }
  if (fr->version[0] && (strcmp(fr->version, ul_version()) != 0 ||
                         strcmp(fr->revision, ul_source_revision()) != 0) && note && note_sz) {
    snprintf(note, note_sz, "undulab %s: note: %s was made by undulab %s (revision %s), this is %s "
             "(revision %s); the numbers may differ\n", cmd, path, fr->version,
             fr->revision[0] ? fr->revision : "?", ul_version(), ul_source_revision());
  }

  /* every key as INI text, section by section in the saved order */
  char section[64] = "";
  for (int i = 0; i < fr->nkeys; ++i) {
    const FromKey* k = &fr->keys[i];
    const char* dot = strchr(k->name, '.');
    size_t m = (size_t)(dot - k->name);
    char line[FROM_TEXT_MAX + 256];
    if (m >= sizeof section || strncmp(section, k->name, m) != 0 || section[m] != '\0') {
      snprintf(section, sizeof section, "%.*s", (int)m, k->name);
      snprintf(line, sizeof line, "\n[%s]\n", section);
      if (put(&ini, &n, &cap, line)) goto nomem;
    }
    /* lists: four values a line, indented continuations (libinih's line limit) */
    snprintf(line, sizeof line, "%s = ", dot + 1);
    if (put(&ini, &n, &cap, line)) goto nomem;
    int item = 0;
    for (const char* b = k->value; *b;) {
      const char* c = strstr(b, ", ");
      size_t w = c ? (size_t)(c - b) : strlen(b);
      if (strcmp(section, "scene") == 0) w = strlen(b), c = NULL; /* a title: as it is */
      snprintf(line, sizeof line, "%s%.*s", item == 0 ? "" : (item % 4 == 0 ? "\n    " : ", "),
               (int)w, b);
      if (put(&ini, &n, &cap, line)) goto nomem;
      ++item;
      b += w + (c ? 2 : 0);
    }
    if (put(&ini, &n, &cap, "\n")) goto nomem;
  }
  ulStatus st = uls_scene_parse_string(ini, fr->scene, out, err, sizeof err);
  /* the keys that came from --set, again as overrides (provenance as before) */
  for (int i = 0; st == UL_OK && i < fr->nset; ++i) {
    const FromKey* k = NULL;
    for (int j = 0; j < fr->nkeys && !k; ++j) {
      if (strcmp(fr->keys[j].name, fr->set[i]) == 0) k = &fr->keys[j];
    }
    if (!k) {
      snprintf(err, sizeof err, "inputs.set names %s, which is not in inputs.keys", fr->set[i]);
      st = UL_ERR_PARSE;
      break;
    }
    char assignment[FROM_TEXT_MAX + 160];
    snprintf(assignment, sizeof assignment, "%s=%s", k->name, k->value);
    st = uls_scene_override(out, assignment, err, sizeof err);
  }
  if (st != UL_OK) {
    ul_cli_error(cmd, "--from %s: inputs: %s", path, err[0] ? err : ul_status_str(st));
    code = ul_cli_exit_code(st);
    goto done;
  }
  if (engine && engine_sz) snprintf(engine, engine_sz, "%s", fr->engine);
  code = UL_EXIT_OK;
  goto done;
nomem:
  ul_cli_error(cmd, "out of memory");
  code = UL_EXIT_NUMERIC;
done:
  free(ini);
  free(keys);
  free(fr);
  free(text);
  return code;
}
