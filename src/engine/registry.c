/* The engine registry: one row per engine, the reference (native) first. Everything
 * that lists engines iterates this table (ul/engine.h). An engine adds its descriptor
 * (plain C, in its own folder) and one row here; see "Adding an engine" in README.md.
 */
#include "engine_internal.h"

/* One row per engine: the name of its uleEngine descriptor. */
#define UL_ENGINES(X) \
  X(ule_engine_native) /* src/engine/native.c: the reduced model of core/ */ \
  X(ulb_engine)        /* src/bullet/bullet_engine.c: the Bullet btMultiBody twin */ \
  X(ulm_engine)        /* src/mujoco/mujoco_engine.c: MuJoCo 2.2.2 */

#define DECLARE(d) extern const uleEngine d;
#define ROW(d) &d,
UL_ENGINES(DECLARE)

const uleEngine* const ule_registry[] = {UL_ENGINES(ROW)};
const int ule_registry_count = (int)(sizeof ule_registry / sizeof ule_registry[0]);

_Static_assert(sizeof ule_registry / sizeof ule_registry[0] <= ULE_MAX_ENGINES,
               "ULE_MAX_ENGINES is smaller than the registry");
