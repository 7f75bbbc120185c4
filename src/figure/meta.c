/* undulab figures: text metadata in the written files, so that a figure says what it
 * shows and how it was made even when it travels alone: PNG iTXt chunks (UTF-8),
 * SVG <title>/<desc>/<metadata>, PDF document information (an incremental update
 * of the file cairo wrote: a new /Info dictionary, a cross-reference section and a
 * trailer appended after %%EOF, which every PDF reader honours). Byte-level edits of
 * the files PLplot's cairo drivers wrote; no image library involved.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "outfile.h"
#include "figure_internal.h"

unsigned long ulf_crc32(unsigned long crc, const unsigned char* buf, size_t len) {
  static unsigned long table[256];
  static int have = 0;
  if (!have) {
    for (unsigned long n = 0; n < 256; ++n) {
      unsigned long c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320ul ^ (c >> 1) : c >> 1;
      table[n] = c;
    }
    have = 1;
  }
  crc = crc ^ 0xfffffffful;
  for (size_t i = 0; i < len; ++i) crc = table[(crc ^ buf[i]) & 0xff] ^ (crc >> 8);
  return (crc ^ 0xfffffffful) & 0xfffffffful;
}

/* The whole file in memory (NUL-terminated, for the text formats). */
static unsigned char* slurp(const char* path, size_t* n) {
  FILE* f = fopen(path, "rb");
  if (!f) return NULL;
  unsigned char* buf = NULL;
  size_t cap = 0, len = 0;
  for (;;) {
    if (len + 65536 + 1 > cap) {
      cap = cap ? 2 * cap : 262144;
      unsigned char* nb = realloc(buf, cap);
      if (!nb) {
        free(buf);
        fclose(f);
        return NULL;
      }
      buf = nb;
    }
    const size_t r = fread(buf + len, 1, cap - len - 1, f);
    len += r;
    if (r == 0) break;
  }
  const int bad = ferror(f);
  fclose(f);
  if (bad) {
    free(buf);
    return NULL;
  }
  buf[len] = '\0';
  *n = len;
  return buf;
}

/* Writes parts to path through a temporary file and a rename (outfile.h). */
static ulStatus write_parts(const char* path, const unsigned char* const* parts,
                            const size_t* sizes, int nparts, char* err, size_t err_sz) {
  ulOutFile* o = malloc(sizeof *o);
  if (!o) return ul_fail(UL_ERR_NOMEM, err, err_sz, "%s: out of memory", path);
  ulStatus st = UL_OK;
  if (ul_outfile_open(o, path, "wb", err, err_sz) != 0) {
    st = UL_ERR_IO;
  } else {
    for (int i = 0; i < nparts; ++i) fwrite(parts[i], 1, sizes[i], o->f);
    if (ul_outfile_commit(o, err, err_sz) != 0) st = UL_ERR_IO;
  }
  free(o);
  return st;
}

static void put32(unsigned char* p, unsigned long v) {
  p[0] = (unsigned char)(v >> 24);
  p[1] = (unsigned char)(v >> 16);
  p[2] = (unsigned char)(v >> 8);
  p[3] = (unsigned char)v;
}

static unsigned long get32(const unsigned char* p) {
  return ((unsigned long)p[0] << 24) | ((unsigned long)p[1] << 16) | ((unsigned long)p[2] << 8) |
         (unsigned long)p[3];
}

static const unsigned char kPngSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

ulStatus ulf_png_add_text(const char* path, const char* const* keys, const char* const* values,
                          int n, char* err, size_t err_sz) {
  size_t len = 0;
  unsigned char* png = slurp(path, &len);
  if (!png) return ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot read: %s", path, strerror(errno));
  /* signature, then IHDR (length 13) */
  if (len < 33 || memcmp(png, kPngSig, 8) != 0 || memcmp(png + 12, "IHDR", 4) != 0 ||
      get32(png + 8) != 13) {
    free(png);
    return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: not a PNG file", path);
  }
  size_t total = 0;
  for (int i = 0; i < n; ++i) {
    const size_t kl = strlen(keys[i]);
    if (kl < 1 || kl > 79) {
      free(png);
      return ul_fail(UL_ERR_ARG, err, err_sz, "PNG text keyword '%s': 1 to 79 characters", keys[i]);
    }
    total += 12 + kl + 5 + strlen(values[i] ? values[i] : "");
  }
  unsigned char* chunks = malloc(total ? total : 1);
  if (!chunks) {
    free(png);
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  }
  /* iTXt: keyword NUL, compression flag 0, method 0, language "" NUL, translated "" NUL, text */
  size_t at = 0;
  for (int i = 0; i < n; ++i) {
    const char* v = values[i] ? values[i] : "";
    const size_t kl = strlen(keys[i]), vl = strlen(v), dl = kl + 5 + vl;
    unsigned char* c = chunks + at;
    put32(c, (unsigned long)dl);
    memcpy(c + 4, "iTXt", 4);
    memcpy(c + 8, keys[i], kl);
    memset(c + 8 + kl, 0, 5);
    memcpy(c + 8 + kl + 5, v, vl);
    put32(c + 8 + dl, ulf_crc32(0, c + 4, dl + 4));
    at += 12 + dl;
  }
  const unsigned char* parts[3] = {png, chunks, png + 33};
  const size_t sizes[3] = {33, total, len - 33};
  ulStatus st = write_parts(path, parts, sizes, 3, err, err_sz);
  free(chunks);
  free(png);
  return st;
}

int ulf_png_get_text(const char* path, const char* key, char* out, size_t out_sz) {
  size_t len = 0;
  unsigned char* png = slurp(path, &len);
  if (!png) return 0;
  int found = 0;
  size_t at = 8;
  if (len < 8 || memcmp(png, kPngSig, 8) != 0) at = len;
  const size_t kl = strlen(key);
  while (!found && at + 12 <= len) {
    const size_t dl = get32(png + at);
    if (dl > len - at - 12) break;
    const unsigned char* d = png + at + 8;
    const int text = memcmp(png + at + 4, "tEXt", 4) == 0;
    const int itxt = memcmp(png + at + 4, "iTXt", 4) == 0;
    if ((text || itxt) && dl > kl && memcmp(d, key, kl) == 0 && d[kl] == 0) {
      size_t off = kl + 1;
      if (itxt) {
        /* flag, method, language NUL, translated keyword NUL; compressed text not read */
        if (off + 2 > dl || d[off] != 0) break;
        off += 2;
        for (int z = 0; z < 2 && off < dl; ++z) {
          while (off < dl && d[off]) ++off;
          ++off;
        }
        if (off > dl) break;
      }
      const size_t tl = dl - off;
      if (out_sz) {
        const size_t m = tl < out_sz - 1 ? tl : out_sz - 1;
        memcpy(out, d + off, m);
        out[m] = '\0';
      }
      found = 1;
    }
    if (memcmp(png + at + 4, "IEND", 4) == 0) break;
    at += 12 + dl;
  }
  free(png);
  return found;
}

/* XML text with &, <, > and " escaped; NULL -> "". Caller frees. */
static char* xml_escape(const char* s) {
  if (!s) s = "";
  char* out = malloc(6 * strlen(s) + 1);
  if (!out) return NULL;
  char* o = out;
  for (; *s; ++s) {
    const char* r = NULL;
    if (*s == '&') r = "&amp;";
    else if (*s == '<') r = "&lt;";
    else if (*s == '>') r = "&gt;";
    else if (*s == '"') r = "&quot;";
    if (r) {
      memcpy(o, r, strlen(r));
      o += strlen(r);
    } else if ((unsigned char)*s >= 0x20 || *s == '\n' || *s == '\t') {
      *o++ = *s;
    }
  }
  *o = '\0';
  return out;
}

ulStatus ulf_svg_add_text(const char* path, const char* title, const char* desc,
                          const char* command, char* err, size_t err_sz) {
  size_t len = 0;
  unsigned char* svg = slurp(path, &len);
  if (!svg) return ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot read: %s", path, strerror(errno));
  char* open = strstr((char*)svg, "<svg");
  char* end = open ? strchr(open, '>') : NULL;
  if (!end) {
    free(svg);
    return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: no <svg> element", path);
  }
  char* t = xml_escape(title);
  char* d = xml_escape(desc);
  char* c = xml_escape(command);
  const size_t need = (t ? strlen(t) : 0) + (d ? strlen(d) : 0) + (c ? strlen(c) : 0) + 128;
  char* ins = malloc(need);
  ulStatus st = UL_OK;
  if (!t || !d || !c || !ins) {
    st = ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  } else {
    snprintf(ins, need, "\n<title>%s</title>\n<desc>%s</desc>\n<metadata>%s</metadata>", t, d, c);
    const size_t head = (size_t)(end + 1 - (char*)svg);
    const unsigned char* parts[3] = {svg, (const unsigned char*)ins, svg + head};
    const size_t sizes[3] = {head, strlen(ins), len - head};
    st = write_parts(path, parts, sizes, 3, err, err_sz);
  }
  free(ins);
  free(c);
  free(d);
  free(t);
  free(svg);
  return st;
}

/* A PDF text string: UTF-8 -> <FEFF...> (UTF-16BE hex, with the byte-order mark). */
static void pdf_string(const char* s, char* out, size_t out_sz) {
  size_t n = 0;
  n += (size_t)snprintf(out + n, out_sz - n, "<FEFF");
  const unsigned char* u = (const unsigned char*)(s ? s : "");
  while (*u && n + 16 < out_sz) {
    unsigned long cp = *u++;
    if (cp >= 0xF0 && u[0] && u[1] && u[2]) {
      cp = ((cp & 0x07) << 18) | ((u[0] & 0x3Ful) << 12) | ((u[1] & 0x3Ful) << 6) | (u[2] & 0x3Ful);
      u += 3;
    } else if (cp >= 0xE0 && u[0] && u[1]) {
      cp = ((cp & 0x0F) << 12) | ((u[0] & 0x3Ful) << 6) | (u[1] & 0x3Ful);
      u += 2;
    } else if (cp >= 0xC0 && u[0]) {
      cp = ((cp & 0x1F) << 6) | (u[0] & 0x3Ful);
      u += 1;
    } else if (cp >= 0x80) {
      cp = 0xFFFD;
    }
    if (cp >= 0x10000) {
      cp -= 0x10000;
      n += (size_t)snprintf(out + n, out_sz - n, "%04lX%04lX", 0xD800 + (cp >> 10), 0xDC00 + (cp & 0x3FF));
    } else {
      n += (size_t)snprintf(out + n, out_sz - n, "%04lX", cp);
    }
  }
  snprintf(out + n, out_sz - n, ">");
}

ulStatus ulf_pdf_add_info(const char* path, const char* title, const char* subject,
                          const char* creator, const char* command, char* err, size_t err_sz) {
  size_t len = 0;
  unsigned char* pdf = slurp(path, &len);
  if (!pdf) return ul_fail(UL_ERR_IO, err, err_sz, "%s: cannot read: %s", path, strerror(errno));
  /* the last trailer: /Size, /Root, and the startxref after it */
  /* binary streams hold NUL bytes: search the last "trailer" from the end */
  const char* s = (const char*)pdf;
  const char* tr = NULL;
  for (size_t i = len >= 7 ? len - 7 : 0; len >= 7; --i) {
    if (memcmp(s + i, "trailer", 7) == 0) {
      tr = s + i;
      break;
    }
    if (i == 0) break;
  }
  long size = -1, root = -1, root_gen = 0, prev = -1;
  if (tr) {
    const char* v = strstr(tr, "/Size");
    if (v) size = strtol(v + 5, NULL, 10);
    v = strstr(tr, "/Root");
    if (v) {
      char* e = NULL;
      root = strtol(v + 5, &e, 10);
      root_gen = strtol(e, NULL, 10);
    }
    v = strstr(tr, "startxref");
    if (v) prev = strtol(v + 9, NULL, 10);
  }
  if (len < 5 || memcmp(s, "%PDF-", 5) != 0 || size < 1 || root < 0 || prev < 0) {
    free(pdf);
    return ul_fail(UL_ERR_PARSE, err, err_sz, "%s: not a PDF file with a classic trailer", path);
  }
  const size_t cap = 8 * (strlen(title ? title : "") + strlen(subject ? subject : "") +
                          strlen(creator ? creator : "") + strlen(command ? command : "")) +
                     1024;
  char* add = malloc(cap);
  char* str = malloc(cap);
  if (!add || !str) {
    free(add);
    free(str);
    free(pdf);
    return ul_fail(UL_ERR_NOMEM, err, err_sz, "out of memory");
  }
  /* the new /Info object, numbered size; the file may lack a final newline */
  size_t n = 0;
  const int nl = len > 0 && pdf[len - 1] != '\n';
  n += (size_t)snprintf(add + n, cap - n, "%s", nl ? "\n" : "");
  const size_t obj_at = len + n;
  n += (size_t)snprintf(add + n, cap - n, "%ld 0 obj\n<<", size);
  const char* const keys[4] = {"/Title", "/Subject", "/Creator", "/Command"};
  const char* const vals[4] = {title, subject, creator, command};
  for (int i = 0; i < 4; ++i) {
    if (!vals[i]) continue;
    pdf_string(vals[i], str, cap);
    n += (size_t)snprintf(add + n, cap - n, " %s %s", keys[i], str);
  }
  n += (size_t)snprintf(add + n, cap - n, " /Producer (PLplot, cairo) >>\nendobj\n");
  const size_t xref_at = len + n;
  n += (size_t)snprintf(add + n, cap - n,
                        "xref\n%ld 1\n%010lu 00000 n \ntrailer\n<< /Size %ld /Root %ld %ld R "
                        "/Info %ld 0 R /Prev %ld >>\nstartxref\n%lu\n%%%%EOF\n",
                        size, (unsigned long)obj_at, size + 1, root, root_gen, size, prev,
                        (unsigned long)xref_at);
  const unsigned char* parts[2] = {pdf, (const unsigned char*)add};
  const size_t sizes[2] = {len, n};
  ulStatus st = write_parts(path, parts, sizes, 2, err, err_sz);
  free(str);
  free(add);
  free(pdf);
  return st;
}
