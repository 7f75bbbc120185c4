# ul_compare: runs engines on one scene, computes discrepancies, checks tolerances,
# writes reports. Engines are reached through ulcEngine only (never a Bullet type).
add_library(ul_compare SHARED
  compare.c
  report.c
  run_output.c)
target_include_directories(ul_compare PUBLIC include PRIVATE .)
target_compile_definitions(ul_compare PRIVATE UL_VERSION="${PROJECT_VERSION}")
target_link_libraries(ul_compare PUBLIC ul_scene ul_core)
