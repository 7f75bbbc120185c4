# undulab: the command-line program. One source file per subcommand: parse (one
# table-driven parser, cli_util.c), call a library, print. The commands that run the
# native engine (run, bench, compare, sweep) are linked into `undulab` and load no heavy
# library; render and figure are command modules (undulab-render.so, undulab-figure.so
# in lib/) that main.c opens on demand, as the engine registry opens engine modules and
# the sweep command the MPI module (README "Start-up and modules"). A new subcommand:
# a cmd_NAME.c, one line in kCommands (main.c), one line below.
find_package(Threads REQUIRED)

# helpers shared by the program and its command modules
add_library(ul_cli_util STATIC cli_util.c sweep_file.c run_from.c)
target_include_directories(ul_cli_util PUBLIC .)
# clock_gettime, isatty, fileno (progress line on stderr)
# (the shipped scenes are found at run time: UL_SCENES_DIR in cli_util.h)
target_compile_definitions(ul_cli_util PUBLIC _POSIX_C_SOURCE=200809L)
target_link_libraries(ul_cli_util PUBLIC ul_sweep ul_compare ul_scene ul_engine ul_core)
ul_use_outfile(ul_cli_util)
target_include_directories(ul_cli_util PUBLIC ${PROJECT_SOURCE_DIR}/src/common)
target_include_directories(ul_cli_util PRIVATE ${CMAKE_SOURCE_DIR}/src/sweep/include)
if(TARGET ul_mpi)
  target_compile_definitions(ul_cli_util PRIVATE "UL_MODULE_MPI=\"$<TARGET_FILE_NAME:ul_mpi>\"")
endif()

# the command modules
add_library(undulab_render MODULE cmd_render.c)
target_link_libraries(undulab_render PRIVATE ul_cli_util ul_render Threads::Threads m)
add_library(undulab_figure MODULE cmd_figure.c)
target_link_libraries(undulab_figure PRIVATE ul_cli_util ul_figure)
foreach(_m undulab_render undulab_figure)
  string(REPLACE "_" "-" _file ${_m})
  set_target_properties(${_m} PROPERTIES PREFIX "" OUTPUT_NAME ${_file})
  # the static helpers linked in (ul_cli_util) stay private to the module
  target_link_options(${_m} PRIVATE "LINKER:--exclude-libs,ALL")
endforeach()

# the program
add_executable(undulab main.c cmd_run.c cmd_bench.c cmd_compare.c cmd_sweep.c cmd_optimize.c)
target_link_libraries(undulab PRIVATE ul_cli_util ul_optimize)
target_compile_definitions(undulab PRIVATE
  "UL_MODULE_RENDER=\"$<TARGET_FILE_NAME:undulab_render>\""
  "UL_MODULE_FIGURE=\"$<TARGET_FILE_NAME:undulab_figure>\"")
# building the program builds what it opens
add_dependencies(undulab undulab_render undulab_figure)
# (engine folders list their modules in the global property UL_MODULES)
get_property(_modules GLOBAL PROPERTY UL_MODULES)
foreach(_m ${_modules} ul_mpi)
  if(TARGET ${_m})
    add_dependencies(undulab ${_m})
  endif()
endforeach()
