/* Version and source revision of the libraries, for the provenance every output
 * carries (run JSON, sweep CSV comments, PNG text chunks, video metadata, reports). */
#include "ul/core.h"
#include "ul/version.h"
#include "ul_revision.h"

const char* ul_version(void) { return UL_VERSION_STRING; }

const char* ul_source_revision(void) { return UL_SOURCE_REVISION; }
