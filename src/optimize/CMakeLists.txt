# ul_optimize: minimise / maximise a metric or fit targets over scene keys (header
# ul/optimize.h), with NLopt's derivative-free local methods (BOBYQA, COBYLA) from seeded
# low-discrepancy starting points, the starts on threads. Scenes are run through the one
# scene -> engine path (uls_scene_run), as sweeps run them. NLopt is linked here only.
# optimize_command.c: what `undulab optimize` and the Python module share (option checks,
# the --json document, whose run JSON is ul_compare's ulc_run_json: ul_compare must not
# depend on ul_optimize).
find_package(Threads REQUIRED)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)

add_library(ul_optimize SHARED optimize.c optimize_command.c)
target_include_directories(ul_optimize PUBLIC include PRIVATE .)
# strdup, sysconf, open_memstream
target_compile_definitions(ul_optimize PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(ul_optimize PUBLIC ul_scene ul_engine ul_core
  PRIVATE ul_compare PkgConfig::NLOPT Threads::Threads m)
ul_use_outfile(ul_optimize)
ul_use_text(ul_optimize)
