# undulab: the command-line program. One source file per subcommand; add new ones
# to UL_CLI_SOURCES (and one line to kCommands in main.c), and the libraries they
# need to target_link_libraries below.
set(UL_CLI_SOURCES
  main.c
  cli_util.c
  cmd_run.c
  cmd_bench.c
  cmd_render.c
  cmd_compare.c
  compare_engines.c)

add_executable(undulab ${UL_CLI_SOURCES})
target_include_directories(undulab PRIVATE .)
# clock_gettime, isatty, fileno (progress line on stderr)
target_compile_definitions(undulab PRIVATE _POSIX_C_SOURCE=200809L
  UL_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes")
target_link_libraries(undulab PRIVATE ul_scene ul_core)
# undulab render: the renderer, the Bullet twin (--engine bullet|both run on a thread)
find_package(Threads REQUIRED)
target_link_libraries(undulab PRIVATE ul_render ul_bullet Threads::Threads)
# undulab sweep / figure: parameter grids (threads; MPI and PLplot when found)
target_sources(undulab PRIVATE cmd_sweep.c cmd_figure.c)
target_link_libraries(undulab PRIVATE ul_sweep)
foreach(_opt ul_mpi ul_plplot)
  if(TARGET ${_opt})
    target_link_libraries(undulab PRIVATE ${_opt})
  endif()
endforeach()
# undulab compare: the comparison module
target_link_libraries(undulab PRIVATE ul_compare)
