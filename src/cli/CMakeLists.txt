# undulab: the command-line program. One source file per subcommand: parse (one
# table-driven parser, cli_util.c), call a library, print. The commands that run the
# native engine (run, bench, compare, sweep) are linked into the program and load no heavy
# library; render and figure are command modules (undulab-render.so, undulab-figure.so
# in lib/) that main.c opens on demand, as the engine registry opens engine modules and
# the sweep command the MPI module (README "Start-up and modules"). A new subcommand:
# a cmd_NAME.c, one line in kCommands (main.c), one line in undulab_cmds below.
#
# Two programs of the same sources:
#   undulab_full  build/lib/undulab-full (LIBDIR/undulab/undulab-full installed): the
#                 whole program, dynamic, linked to the shared libraries, opens modules;
#   undulab       build/undulab (BINDIR/undulab): a static front end holding the light
#                 libraries' code (the same object files, the registry and the scene
#                 finder compiled without dlopen/dladdr) and libinih.a; it runs what needs
#                 no module and hands the rest over to undulab-full (execv, main.c).
# Under the sanitizers (UL_SANITIZE, UL_FUZZ: no static ASan runtime) or without static
# libc/libinih the front end is linked dynamically (same code, same hand-over).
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

# where each program finds the other (cli_util.c): the build tree first, then an install
target_compile_definitions(ul_cli_util PRIVATE
  "UL_FULL_PROGRAM=\"undulab-full\""
  "UL_REL_FRONT_TO_FULL=\"lib\", \"${UL_REL_BIN_TO_LIB}/undulab\""
  "UL_REL_FULL_TO_FRONT=\"..\", \"${UL_REL_PLUGIN_TO_BIN}\"")

# the commands both programs run, compiled once (optimize: the full program only)
add_library(undulab_cmds OBJECT cmd_run.c cmd_bench.c cmd_compare.c cmd_sweep.c)
target_link_libraries(undulab_cmds PRIVATE ul_cli_util) # (its include paths)
set(_ul_module_defs
  "UL_MODULE_RENDER=\"$<TARGET_FILE_NAME:undulab_render>\""
  "UL_MODULE_FIGURE=\"$<TARGET_FILE_NAME:undulab_figure>\"")

# the full program
add_executable(undulab_full main.c cmd_optimize.c)
target_link_libraries(undulab_full PRIVATE undulab_cmds ul_cli_util ul_optimize)
target_compile_definitions(undulab_full PRIVATE ${_ul_module_defs})
# next to the command modules (build/lib, LIBDIR/undulab): RUNPATH to the libraries from
# both, no install-time rewrite (as the modules, src/install)
set_target_properties(undulab_full PROPERTIES OUTPUT_NAME undulab-full
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
  INSTALL_RPATH "$ORIGIN/..;$ORIGIN" BUILD_WITH_INSTALL_RPATH ON)
# building the program builds what it opens
add_dependencies(undulab_full undulab_render undulab_figure)
# (engine folders list their modules in the global property UL_MODULES)
get_property(_modules GLOBAL PROPERTY UL_MODULES)
foreach(_m ${_modules} ul_mpi)
  if(TARGET ${_m})
    add_dependencies(undulab_full ${_m})
  endif()
endforeach()

# the static front end: the light libraries as archives of their own object files, but
# the registry's loader (engine.c) and the scene finder (scene_find.c) compiled again
# without dlopen/dladdr
set(UL_FRONT_STATIC OFF)
if(NOT UL_SANITIZE AND NOT UL_FUZZ)
  find_library(UL_INIH_STATIC NAMES libinih.a)
  include(CheckCSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -static)
  set(CMAKE_REQUIRED_LIBRARIES m)
  check_c_source_compiles("#include <math.h>\n#include <stdio.h>\nint main(int c, char** v) { (void)v; printf(\"%g\", sqrt((double)c)); return 0; }"
                          UL_HAVE_STATIC_LIBC)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  unset(CMAKE_REQUIRED_LIBRARIES)
  if(UL_INIH_STATIC AND UL_HAVE_STATIC_LIBC)
    set(UL_FRONT_STATIC ON)
  else()
    message(STATUS "undulab: no static libc or libinih.a: the front end is linked dynamically")
  endif()
endif()
set(UL_FRONT_STATIC ${UL_FRONT_STATIC} PARENT_SCOPE)

set(_src ${PROJECT_SOURCE_DIR}/src)
add_library(ul_engine_nodl OBJECT ${_src}/engine/engine.c)
target_include_directories(ul_engine_nodl PRIVATE ${_src}/engine ${_src}/engine/include)
target_link_libraries(ul_engine_nodl PRIVATE ul_core)
target_compile_definitions(ul_engine_nodl PRIVATE $<TARGET_PROPERTY:ul_engine,COMPILE_DEFINITIONS> ULE_NO_DLOPEN)
add_library(ul_scene_nodl OBJECT ${_src}/scene/scene_find.c)
target_include_directories(ul_scene_nodl PRIVATE ${_src}/scene ${_src}/scene/include)
target_link_libraries(ul_scene_nodl PRIVATE ul_engine ul_core)
target_compile_definitions(ul_scene_nodl PRIVATE $<TARGET_PROPERTY:ul_scene,COMPILE_DEFINITIONS>
  ULS_NO_DLADDR "UL_REL_BIN_TO_SCENES=\"${UL_REL_BIN_TO_SCENES}\"")
foreach(_t ul_core ul_compare ul_sweep ul_cli_util)
  add_library(${_t}_static STATIC $<TARGET_OBJECTS:${_t}>)
endforeach()
add_library(ul_engine_static STATIC $<FILTER:$<TARGET_OBJECTS:ul_engine>,EXCLUDE,/engine[.]c[.]o>
                                    $<TARGET_OBJECTS:ul_engine_nodl>)
add_library(ul_scene_static STATIC $<FILTER:$<TARGET_OBJECTS:ul_scene>,EXCLUDE,/scene_find[.]c[.]o>
                                   $<TARGET_OBJECTS:ul_scene_nodl>)

add_library(undulab_front_main OBJECT main.c)
target_link_libraries(undulab_front_main PRIVATE ul_cli_util) # (its include paths)
target_compile_definitions(undulab_front_main PRIVATE ${_ul_module_defs} UL_FRONT_END
  "UL_MODULE_OPTIMIZE=\"$<TARGET_SONAME_FILE_NAME:ul_optimize>\"")
add_executable(undulab $<TARGET_OBJECTS:undulab_front_main> $<TARGET_OBJECTS:undulab_cmds>)
set_target_properties(undulab PROPERTIES LINKER_LANGUAGE C)
target_link_libraries(undulab PRIVATE
  "$<LINK_GROUP:RESCAN,ul_cli_util_static,ul_sweep_static,ul_compare_static,ul_scene_static,ul_engine_static,ul_core_static>"
  Threads::Threads m)
if(UL_FRONT_STATIC)
  target_link_libraries(undulab PRIVATE ${UL_INIH_STATIC})
  target_link_options(undulab PRIVATE -static)
else()
  pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
  target_link_libraries(undulab PRIVATE PkgConfig::INIH)
endif()
# the front end is nothing without the full program
add_dependencies(undulab undulab_full)
