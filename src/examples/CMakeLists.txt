# The examples, built against an installed undulab with its CMake package:
#   cmake -S src/examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build-examples
# (the pkg-config way: Makefile). CI builds both against a fresh install
# (tests/install/install_test.sh).
cmake_minimum_required(VERSION 3.20)
project(undulab_examples LANGUAGES C)

find_package(undulab 0.1 REQUIRED)
message(STATUS "undulab ${undulab_VERSION}: libraries ${undulab_COMPONENTS}, scenes in ${undulab_SCENES_DIR}")

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)

add_executable(run_scene run_scene.c)
target_link_libraries(run_scene PRIVATE undulab::scene)  # and what it needs: engine, core

add_executable(sweep_key sweep_key.c)
target_link_libraries(sweep_key PRIVATE undulab::sweep)

add_executable(two_engines two_engines.c)
target_link_libraries(two_engines PRIVATE undulab::undulab m)  # all the light libraries
