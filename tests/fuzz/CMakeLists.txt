# tests/fuzz: libFuzzer harnesses for every parser of outside text (built with
# -DUL_FUZZ=ON and clang; tests/fuzz/run.sh does it in build-fuzz/) and the regression
# test of the default suite (any compiler), which replays the saved findings and the
# seed corpora through the same harness functions. See README.md.

set(ULZ_HARNESSES scene set vary tolerance resume figure)
if(TARGET ul_render)
  list(APPEND ULZ_HARNESSES png)
endif()

# The CLI links imported targets found in its own folder (Threads::Threads).
find_package(Threads REQUIRED)

# Shared helpers (memory streams, memfd files, scene equality and round trip).
add_library(ulz_common STATIC fuzz_common.c)
target_include_directories(ulz_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# memfd_create, open_memstream, fmemopen, dprintf
target_compile_definitions(ulz_common PUBLIC _GNU_SOURCE
  UL_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes" UL_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(ulz_common PUBLIC ul_scene ul_core)

# What each harness links besides ulz_common.
set(ULZ_LIBS_scene ul_scene)
set(ULZ_LIBS_set ul_scene)
set(ULZ_LIBS_vary ul_sweep)
set(ULZ_LIBS_tolerance ul_compare)
set(ULZ_LIBS_resume ul_sweep)
set(ULZ_LIBS_figure ul_figure)
set(ULZ_LIBS_png ul_render)

if(UL_FUZZ)
  # One libFuzzer binary per harness: build-fuzz/fuzz_<name>.
  foreach(_h IN LISTS ULZ_HARNESSES)
    add_executable(fuzz_${_h} fuzz_${_h}.c)
    target_compile_definitions(fuzz_${_h} PRIVATE UL_FUZZ_MAIN)
    target_link_libraries(fuzz_${_h} PRIVATE ulz_common ${ULZ_LIBS_${_h}})
    target_link_options(fuzz_${_h} PRIVATE -fsanitize=fuzzer)
    list(APPEND _fuzzers fuzz_${_h})
  endforeach()
  add_custom_target(fuzz_harnesses DEPENDS ${_fuzzers})
endif()

if(TARGET ul_test_support)
  # The regression test: the harness functions without libFuzzer, normal compiler.
  set(_srcs test_fuzz_regress.c)
  set(_libs ulz_common ul_test_support)
  foreach(_h IN LISTS ULZ_HARNESSES)
    list(APPEND _srcs fuzz_${_h}.c)
    list(APPEND _libs ${ULZ_LIBS_${_h}})
  endforeach()
  list(REMOVE_DUPLICATES _libs)
  add_executable(test_fuzz_regress ${_srcs})
  target_link_libraries(test_fuzz_regress PRIVATE ${_libs})
  if(TARGET ul_render)
    target_compile_definitions(test_fuzz_regress PRIVATE ULZ_WITH_PNG)
  endif()
  # one ctest test per module, labelled fuzz + the module's label
  add_test(NAME fuzz.scene COMMAND test_fuzz_regress scene set)
  add_test(NAME fuzz.sweep COMMAND test_fuzz_regress vary resume)
  add_test(NAME fuzz.compare COMMAND test_fuzz_regress tolerance)
  add_test(NAME fuzz.cli COMMAND test_fuzz_regress figure)
  set_tests_properties(fuzz.scene PROPERTIES LABELS "fuzz;scene" TIMEOUT 120)
  set_tests_properties(fuzz.sweep PROPERTIES LABELS "fuzz;sweep" TIMEOUT 120)
  set_tests_properties(fuzz.compare PROPERTIES LABELS "fuzz;compare" TIMEOUT 60)
  set_tests_properties(fuzz.cli PROPERTIES LABELS "fuzz;cli" TIMEOUT 120)
  if(TARGET ul_render)
    add_test(NAME fuzz.render COMMAND test_fuzz_regress png)
    set_tests_properties(fuzz.render PROPERTIES LABELS "fuzz;render" TIMEOUT 60)
  endif()
endif()
