# ul_engine: the engine registry (src/engine/registry.c), the native engine's
# descriptor and the loader of shared modules. Each engine folder adds its own plain-C
# descriptor to this target (target_sources) and builds its heavy part as a module.
find_package(Threads REQUIRED)
add_library(ul_engine SHARED
  engine.c
  registry.c
  native.c)
target_include_directories(ul_engine PUBLIC include PRIVATE .)
# readlink, dlopen
target_compile_definitions(ul_engine PRIVATE _POSIX_C_SOURCE=200809L UL_VERSION="${PROJECT_VERSION}"
  "UL_REL_BIN_TO_LIB=\"${UL_REL_BIN_TO_LIB}\"")
target_link_libraries(ul_engine PUBLIC ul_core PRIVATE Threads::Threads ${CMAKE_DL_LIBS})
