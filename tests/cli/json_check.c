/* json_check: validates that a file holds exactly one JSON object (strict RFC 8259
 * syntax) and checks its top-level keys.
 *
 *   json_check FILE [--doc HELPFILE] [KEY...]
 *
 * Every KEY must be a top-level key. With --doc, every top-level key must also
 * appear as a word in HELPFILE (so `undulab run --help` documents each JSON key).
 * Exit 0 if all holds, 1 otherwise (with a message), 2 on bad usage.
 */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_KEYS 256

typedef struct P {
  const char* s;
  size_t i, n;
  const char* why;
  int depth;
  char keys[MAX_KEYS][64]; /* top-level keys */
  int nkeys;
} P;

static void ws(P* p) {
  while (p->i < p->n && (p->s[p->i] == ' ' || p->s[p->i] == '\t' || p->s[p->i] == '\n' || p->s[p->i] == '\r')) p->i++;
}

static int fail(P* p, const char* why) {
  if (!p->why) p->why = why;
  return 0;
}

static int value(P* p);

/* string; if out != NULL, copies up to out_sz-1 raw characters */
static int string(P* p, char* out, size_t out_sz) {
  if (p->i >= p->n || p->s[p->i] != '"') return fail(p, "expected '\"'");
  p->i++;
  size_t k = 0;
  while (p->i < p->n) {
    unsigned char c = (unsigned char)p->s[p->i++];
    if (c == '"') {
      if (out) out[k] = '\0';
      return 1;
    }
    if (c < 0x20) return fail(p, "control character in string");
    if (c == '\\') {
      if (p->i >= p->n) break;
      char e = p->s[p->i++];
      if (e == 'u') {
        for (int j = 0; j < 4; ++j) {
          if (p->i >= p->n || !isxdigit((unsigned char)p->s[p->i])) return fail(p, "bad \\u escape");
          p->i++;
        }
      } else if (!strchr("\"\\/bfnrt", e)) {
        return fail(p, "bad escape");
      }
      continue;
    }
    if (out && k + 1 < out_sz) out[k++] = (char)c;
  }
  return fail(p, "unterminated string");
}

static int number(P* p) {
  size_t b = p->i;
  if (p->i < p->n && p->s[p->i] == '-') p->i++;
  if (p->i >= p->n) return fail(p, "bad number");
  if (p->s[p->i] == '0') {
    p->i++;
  } else if (isdigit((unsigned char)p->s[p->i])) {
    while (p->i < p->n && isdigit((unsigned char)p->s[p->i])) p->i++;
  } else {
    return fail(p, "bad number");
  }
  if (p->i < p->n && p->s[p->i] == '.') {
    p->i++;
    if (p->i >= p->n || !isdigit((unsigned char)p->s[p->i])) return fail(p, "bad fraction");
    while (p->i < p->n && isdigit((unsigned char)p->s[p->i])) p->i++;
  }
  if (p->i < p->n && (p->s[p->i] == 'e' || p->s[p->i] == 'E')) {
    p->i++;
    if (p->i < p->n && (p->s[p->i] == '+' || p->s[p->i] == '-')) p->i++;
    if (p->i >= p->n || !isdigit((unsigned char)p->s[p->i])) return fail(p, "bad exponent");
    while (p->i < p->n && isdigit((unsigned char)p->s[p->i])) p->i++;
  }
  return p->i > b;
}

static int literal(P* p, const char* w) {
  size_t n = strlen(w);
  if (p->n - p->i < n || strncmp(p->s + p->i, w, n) != 0) return fail(p, "bad literal");
  p->i += n;
  return 1;
}

static int object(P* p) {
  int top = (p->depth == 0);
  p->depth++;
  p->i++; /* '{' */
  ws(p);
  if (p->i < p->n && p->s[p->i] == '}') {
    p->i++;
    p->depth--;
    return 1;
  }
  for (;;) {
    ws(p);
    char key[64];
    if (!string(p, key, sizeof key)) return 0;
    if (top) {
      for (int k = 0; k < p->nkeys; ++k) {
        if (strcmp(p->keys[k], key) == 0) return fail(p, "duplicate top-level key");
      }
      if (p->nkeys < MAX_KEYS) snprintf(p->keys[p->nkeys++], sizeof p->keys[0], "%s", key);
    }
    ws(p);
    if (p->i >= p->n || p->s[p->i] != ':') return fail(p, "expected ':'");
    p->i++;
    ws(p);
    if (!value(p)) return 0;
    ws(p);
    if (p->i < p->n && p->s[p->i] == ',') {
      p->i++;
      continue;
    }
    if (p->i < p->n && p->s[p->i] == '}') {
      p->i++;
      p->depth--;
      return 1;
    }
    return fail(p, "expected ',' or '}'");
  }
}

static int array(P* p) {
  p->depth++;
  p->i++;
  ws(p);
  if (p->i < p->n && p->s[p->i] == ']') {
    p->i++;
    p->depth--;
    return 1;
  }
  for (;;) {
    ws(p);
    if (!value(p)) return 0;
    ws(p);
    if (p->i < p->n && p->s[p->i] == ',') {
      p->i++;
      continue;
    }
    if (p->i < p->n && p->s[p->i] == ']') {
      p->i++;
      p->depth--;
      return 1;
    }
    return fail(p, "expected ',' or ']'");
  }
}

static int value(P* p) {
  if (p->depth > 64) return fail(p, "nested too deeply");
  if (p->i >= p->n) return fail(p, "unexpected end");
  char c = p->s[p->i];
  if (c == '{') return object(p);
  if (c == '[') return array(p);
  if (c == '"') return string(p, NULL, 0);
  if (c == 't') return literal(p, "true");
  if (c == 'f') return literal(p, "false");
  if (c == 'n') return literal(p, "null");
  return number(p);
}

static char* slurp(const char* path, size_t* n) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  size_t cap = 1 << 16, len = 0;
  char* buf = malloc(cap);
  for (size_t r; buf && (r = fread(buf + len, 1, cap - len, f)) > 0;) {
    len += r;
    if (len == cap) {
      char* nb = realloc(buf, cap *= 2);
      if (!nb) {
        free(buf);
        buf = NULL;
      }
      buf = nb;
    }
  }
  fclose(f);
  if (buf) buf[len < cap ? len : cap - 1] = '\0';
  *n = len;
  return buf;
}

/* key appears in text delimited by non-identifier characters */
static int has_word(const char* text, const char* key) {
  size_t k = strlen(key);
  for (const char* s = strstr(text, key); s; s = strstr(s + 1, key)) {
    int left = (s == text) || !(isalnum((unsigned char)s[-1]) || s[-1] == '_');
    int right = !(isalnum((unsigned char)s[k]) || s[k] == '_');
    if (left && right) return 1;
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: json_check FILE [--doc HELPFILE] [KEY...]\n");
    return 2;
  }
  P p;
  memset(&p, 0, sizeof p);
  size_t n = 0;
  char* text = slurp(argv[1], &n);
  if (!text) {
    fprintf(stderr, "json_check: cannot read %s\n", argv[1]);
    return 2;
  }
  p.s = text;
  p.n = n;
  ws(&p);
  int ok = 1;
  if (p.i >= p.n || p.s[p.i] != '{') {
    fprintf(stderr, "json_check: %s: not a JSON object\n", argv[1]);
    ok = 0;
  } else if (!object(&p)) {
    fprintf(stderr, "json_check: %s: offset %zu: %s\n", argv[1], p.i, p.why ? p.why : "syntax error");
    ok = 0;
  } else {
    ws(&p);
    if (p.i != p.n) {
      fprintf(stderr, "json_check: %s: text after the object at offset %zu\n", argv[1], p.i);
      ok = 0;
    }
  }
  char* doc = NULL;
  for (int a = 2; ok && a < argc; ++a) {
    if (strcmp(argv[a], "--doc") == 0 && a + 1 < argc) {
      size_t dn = 0;
      doc = slurp(argv[++a], &dn);
      if (!doc) {
        fprintf(stderr, "json_check: cannot read %s\n", argv[a]);
        ok = 0;
      }
      continue;
    }
    int found = 0;
    for (int k = 0; k < p.nkeys; ++k) found |= strcmp(p.keys[k], argv[a]) == 0;
    if (!found) {
      fprintf(stderr, "json_check: key '%s' missing\n", argv[a]);
      ok = 0;
    }
  }
  if (ok && doc) {
    for (int k = 0; k < p.nkeys; ++k) {
      if (!has_word(doc, p.keys[k])) {
        fprintf(stderr, "json_check: key '%s' is not documented in the help text\n", p.keys[k]);
        ok = 0;
      }
    }
  }
  if (ok) printf("json_check: %d top-level keys, ok\n", p.nkeys);
  free(doc);
  free(text);
  return ok ? 0 : 1;
}
