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

# Libraries and modules. The light libraries (core, engine registry, scene, compare,
# sweep) are linked into `undulab`; the heavy parts (the Bullet twin, the renderer, the
# figures, MPI) are shared libraries with a SONAME, or command modules, in lib/ of the
# build tree, opened with dlopen only by the commands that need them (README "Start-up
# and modules"). Every object is position independent, so that the static libraries
# can be linked into those shared objects (and kept private there).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_subdirectory(core)
add_subdirectory(src/engine)

# Engines: each folder adds its descriptor to ul_engine and builds its module (one line
# per engine here, one row in src/engine/registry.c).
add_subdirectory(src/bullet)
add_subdirectory(src/mujoco)

add_subdirectory(src/scene)
add_subdirectory(compare)
add_subdirectory(src/sweep)
# Outputs: each folder decides whether its dependency is present.
add_subdirectory(src/render)
add_subdirectory(src/figure)

add_subdirectory(src/cli)

if(UL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Fuzz harnesses (UL_FUZZ) and their regression test (default suite, labels fuzz + module).
if(UL_BUILD_TESTS OR UL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
