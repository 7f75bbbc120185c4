# undulab: a validation testbed for reduced models of lateral undulatory locomotion.
cmake_minimum_required(VERSION 3.20)
project(undulab VERSION 0.1.0 LANGUAGES C CXX)

option(UL_WITH_BULLET "Build the Bullet btMultiBody twin (needs bullet-float64)" ON)
option(UL_WITH_RENDER "Build the OSMesa/libpng renderer" ON)
option(UL_BUILD_TESTS "Build the ctest suite" ON)
option(UL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(UL_WERROR "Treat warnings as errors" OFF)
option(UL_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; everything gets ASan+UBSan)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Warnings and determinism (no FMA contraction, never -ffast-math).
set(UL_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wvla -Wimplicit-fallthrough)
set(UL_C_WARNINGS -Wmissing-prototypes -Wstrict-prototypes)
if(UL_WERROR)
  list(APPEND UL_WARNINGS -Werror)
endif()
add_compile_options(-ffp-contract=off
  "$<$<COMPILE_LANGUAGE:C>:${UL_WARNINGS};${UL_C_WARNINGS}>"
  "$<$<COMPILE_LANGUAGE:CXX>:${UL_WARNINGS}>")
# Asserts stay on in every build type (the RelWithDebInfo default drops -DNDEBUG).
string(REPLACE "-DNDEBUG" "" CMAKE_C_FLAGS_RELWITHDEBINFO "${CMAKE_C_FLAGS_RELWITHDEBINFO}")
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
string(REPLACE "-DNDEBUG" "" CMAKE_C_FLAGS_RELEASE "${CMAKE_C_FLAGS_RELEASE}")
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")

if(UL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Fuzzing (tests/fuzz, driven by tests/fuzz/run.sh in build-fuzz/): the whole project
# gets coverage instrumentation plus ASan/UBSan, the harnesses link libFuzzer.
if(UL_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "UL_FUZZ needs clang (configure with CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
include(GNUInstallDirs)

# The version: UL_VERSION_MAJOR/MINOR/PATCH/STRING in <ul/version.h>, generated here,
# seen by every target that uses ul_core and installed with the headers.
configure_file(src/install/version.h.in ${CMAKE_BINARY_DIR}/include/ul/version.h @ONLY)

# The source revision (provenance of every result: run --json, sweep CSVs, PNGs, videos,
# reports): the git commit of the source tree at configure time, "-dirty" when tracked
# files differ from it, "unknown" outside a git checkout (a tarball) or without git.
# Private to ul_core (ul_source_revision()); refreshed when HEAD, the branch or the index
# changes (a commit, checkout, merge or `git add`: CMake configures again), not by edits
# that are not staged.
set(UL_SOURCE_REVISION "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${CMAKE_SOURCE_DIR} rev-parse --show-toplevel
                  OUTPUT_VARIABLE _ul_git_top OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _ul_git_rc ERROR_QUIET)
  if(_ul_git_rc EQUAL 0)
    get_filename_component(_ul_git_top "${_ul_git_top}" REALPATH)
    get_filename_component(_ul_src_top "${CMAKE_SOURCE_DIR}" REALPATH)
  endif()
  # only this project's own checkout (not a tarball unpacked inside another repository)
  if(_ul_git_rc EQUAL 0 AND _ul_git_top STREQUAL _ul_src_top)
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${CMAKE_SOURCE_DIR} rev-parse --short=12 HEAD
                    OUTPUT_VARIABLE _ul_rev OUTPUT_STRIP_TRAILING_WHITESPACE
                    RESULT_VARIABLE _ul_git_rc ERROR_QUIET)
    if(_ul_git_rc EQUAL 0 AND _ul_rev)
      set(UL_SOURCE_REVISION "${_ul_rev}")
      execute_process(COMMAND ${GIT_EXECUTABLE} -C ${CMAKE_SOURCE_DIR} status --porcelain
                              --untracked-files=no
                      OUTPUT_VARIABLE _ul_dirty OUTPUT_STRIP_TRAILING_WHITESPACE
                      RESULT_VARIABLE _ul_git_rc ERROR_QUIET)
      if(_ul_git_rc EQUAL 0 AND NOT _ul_dirty STREQUAL "")
        set(UL_SOURCE_REVISION "${UL_SOURCE_REVISION}-dirty")
      endif()
      # configure again (and so refresh the revision) when HEAD moves: a commit, a
      # checkout, a merge, or staging (the index); edits not yet staged are not seen
      execute_process(COMMAND ${GIT_EXECUTABLE} -C ${CMAKE_SOURCE_DIR} rev-parse
                              --absolute-git-dir --git-common-dir --symbolic-full-name HEAD
                      OUTPUT_VARIABLE _ul_git_paths OUTPUT_STRIP_TRAILING_WHITESPACE
                      RESULT_VARIABLE _ul_git_rc ERROR_QUIET)
      if(_ul_git_rc EQUAL 0)
        string(REPLACE "\n" ";" _ul_git_paths "${_ul_git_paths}")
        list(LENGTH _ul_git_paths _ul_n)
        if(_ul_n GREATER_EQUAL 2)
          list(GET _ul_git_paths 0 _ul_git_dir)
          list(GET _ul_git_paths 1 _ul_common)
          if(NOT IS_ABSOLUTE "${_ul_common}")
            set(_ul_common "${CMAKE_SOURCE_DIR}/${_ul_common}")
          endif()
          set(_ul_deps "${_ul_git_dir}/HEAD" "${_ul_git_dir}/index" "${_ul_common}/packed-refs")
          if(_ul_n GREATER_EQUAL 3)
            list(GET _ul_git_paths 2 _ul_ref)
            list(APPEND _ul_deps "${_ul_common}/${_ul_ref}")
          endif()
          foreach(_f ${_ul_deps})
            if(EXISTS "${_f}")
              set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_f}")
            endif()
          endforeach()
        endif()
      endif()
    endif()
  endif()
endif()
message(STATUS "undulab ${PROJECT_VERSION}, source revision ${UL_SOURCE_REVISION}")
configure_file(core/revision.h.in ${CMAKE_BINARY_DIR}/core/ul_revision.h @ONLY)

# Where an install puts things relative to each other (the program and the libraries
# find the modules and the scenes through these at run time; nothing absolute is
# compiled in, so an install can be moved): LIBDIR from BINDIR, the scenes from LIBDIR.
file(RELATIVE_PATH UL_REL_BIN_TO_LIB ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
file(RELATIVE_PATH UL_REL_LIB_TO_SCENES ${CMAKE_INSTALL_FULL_LIBDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/undulab/scenes)
# the static front end (BINDIR/undulab) finds the scenes and the full program
# (LIBDIR/undulab/undulab-full) from its own place, and the full program the front end
file(RELATIVE_PATH UL_REL_BIN_TO_SCENES ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/undulab/scenes)
file(RELATIVE_PATH UL_REL_PLUGIN_TO_BIN ${CMAKE_INSTALL_FULL_LIBDIR}/undulab ${CMAKE_INSTALL_FULL_BINDIR})

# Libraries and modules. Every library is a shared library with a SONAME in lib/ of the
# build tree (LIBDIR of an install): the light ones (core, engine registry, scene,
# compare, sweep) are linked by `undulab`, the Python module and programs built against
# an install; the heavy parts (the Bullet twin, the renderer, the figures, MPI) are
# opened with dlopen only by the commands that need them (README "Start-up and
# modules"). Every object is position independent (the CLI's own static helpers are
# linked into the command modules).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
# installed RUNPATHs are relative ($ORIGIN, set in src/install), plus the directories of
# dependencies outside the system's default ones
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

# The one writer of complete-or-absent output files (src/common/outfile.h): its source
# is compiled into each target that writes files, hidden, so none exports it.
function(ul_use_outfile target)
  target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/common/outfile.c)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/common)
endfunction()
# src/common/text.c (text buffer, shortest double text, whole-string doubles), compiled
# into the libraries that write CSV rows (hidden, as outfile.c)
function(ul_use_text target)
  target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/common/text.c)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src/common)
endfunction()

add_subdirectory(core)
add_subdirectory(src/engine)

# Engines: each folder adds its descriptor to ul_engine and builds its module (one line
# per engine here, one row in src/engine/registry.c).
add_subdirectory(src/bullet)
add_subdirectory(src/mujoco)

add_subdirectory(src/scene)
add_subdirectory(compare)
add_subdirectory(src/sweep)
add_subdirectory(src/optimize)
# Outputs: each folder decides whether its dependency is present.
add_subdirectory(src/render)
add_subdirectory(src/figure)

add_subdirectory(src/cli)

# The Python module `undulab` (Debian's /usr/bin/python3), then the install rules of
# everything above: libraries, headers, pkg-config, CMake package, scenes, man page.
add_subdirectory(src/python)
add_subdirectory(src/install)

if(UL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Fuzz harnesses (UL_FUZZ) and their regression test (default suite, labels fuzz + module).
if(UL_BUILD_TESTS OR UL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
