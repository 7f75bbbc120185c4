# ul_core: the reduced model in C11 (libm only).
add_library(ul_core SHARED
  status.c
  version.c
  params.c
  chain.c
  friction.c
  contact.c
  physics.c
  integrate.c
  sim.c
  metrics.c
  metric_table.c
  run.c
  trajectory.c)
target_include_directories(ul_core PUBLIC include PRIVATE . ${CMAKE_BINARY_DIR}/core)
target_compile_definitions(ul_core PRIVATE _XOPEN_SOURCE=700)
target_link_libraries(ul_core PUBLIC m)
