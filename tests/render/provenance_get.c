/* provenance_get: prints the text a file carries under KEY (issue 17's read-back of
 * provenance), through the renderer's own readers.
 *
 *   provenance_get png FILE KEY     a tEXt/iTXt chunk (ulr_png_get_text)
 *   provenance_get mp4 FILE KEY     MP4 metadata as FFmpeg reads it (ulr_video_get_text)
 *
 * Exit 0 (found, value on stdout), 1 not found, 2 unreadable or bad usage, 77 if the
 * build cannot read that kind of file.
 */
#include <stdio.h>
#include <string.h>

#include "ul/render.h"

int main(int argc, char** argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: provenance_get png|mp4 FILE KEY\n");
    return 2;
  }
  char out[8192];
  int rc;
  if (strcmp(argv[1], "png") == 0) {
    if (!ulr_have_png()) return 77;
    rc = ulr_png_get_text(argv[2], argv[3], out, sizeof out);
  } else if (strcmp(argv[1], "mp4") == 0) {
    if (!ulr_have_video()) return 77;
    rc = ulr_video_get_text(argv[2], argv[3], out, sizeof out);
  } else {
    fprintf(stderr, "provenance_get: unknown kind '%s'\n", argv[1]);
    return 2;
  }
  if (rc < 0) {
    fprintf(stderr, "provenance_get: %s: not readable as %s\n", argv[2], argv[1]);
    return 2;
  }
  if (rc == 0) return 1;
  printf("%s\n", out);
  return 0;
}
