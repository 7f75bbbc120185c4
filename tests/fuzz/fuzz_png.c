/* Fuzz harness: PNG files read back (src/render: ulr_png_load, libpng underneath).
 *
 * The input is the file, read through an in-memory memfd by its /proc/self/fd path.
 * Checks: the status is UL_OK, UL_ERR_PARSE (not a PNG, a broken or oversized one) or
 * UL_ERR_NOMEM, with a message naming the file on failure; a loaded image has sides in
 * 1..ULR_MAX_SIZE and width*height*3 readable bytes; a failed load leaves the image empty.
 * Built only where the renderer has libpng (ulr_have_png); otherwise every input is UL_OK.
 */
#include "fuzz_common.h"

#include <stdlib.h>
#include <string.h>

#include "ul/render.h"

ulStatus ulz_png_one(const uint8_t* data, size_t size, char* msg, size_t msg_sz) {
  if (!ulr_have_png()) return UL_OK;
  char path[64];
  int fd = ulz_memfd(data, size, path);
  ulrImage im;
  memset(&im, 0, sizeof im);
  msg[0] = '\0';
  ulStatus st = ulr_png_load(path, &im, msg, msg_sz);
  ulz_memfd_close(fd);
  ULZ_CHECK(st == UL_OK || st == UL_ERR_PARSE || st == UL_ERR_NOMEM,
            "ulr_png_load: unexpected status %s: %s", ul_status_str(st), msg);
  if (st == UL_OK) {
    ULZ_CHECK(im.width >= 1 && im.width <= ULR_MAX_SIZE && im.height >= 1 &&
                  im.height <= ULR_MAX_SIZE && im.data != NULL,
              "loaded %dx%d", im.width, im.height);
    /* touch the first and last pixel: the buffer holds the whole image */
    unsigned sum = ulr_image_at(&im, 0, 0)[0] + ulr_image_at(&im, im.width - 1, im.height - 1)[2];
    (void)sum;
  } else {
    ULZ_CHECK(strncmp(msg, path, strlen(path)) == 0, "message does not name the file: '%s'", msg);
    ULZ_CHECK(im.data == NULL && im.width == 0 && im.height == 0, "a failed load left an image");
  }
  ulr_image_destroy(&im);
  return st;
}

ULZ_DEFINE_FUZZER(ulz_png_one)
