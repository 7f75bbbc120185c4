/* Private to src/engine: the registry table (registry.c). */
#ifndef UL_ENGINE_INTERNAL_H
#define UL_ENGINE_INTERNAL_H

#include "ul/engine.h"

extern const uleEngine* const ule_registry[];
extern const int ule_registry_count;

#endif
