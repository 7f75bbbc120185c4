# tests/sweep: the sweep library, `undulab sweep` (threads, --resume, MPI) and the
# paper's conclusions (tables 2-4) on coarse sweeps. Label: sweep.
add_executable(test_sweep test_sweep.c)
target_link_libraries(test_sweep PRIVATE ul_test_support ul_sweep)
target_compile_definitions(test_sweep PRIVATE _POSIX_C_SOURCE=200809L)
add_test(NAME sweep.lib COMMAND test_sweep)
set_tests_properties(sweep.lib PROPERTIES LABELS "sweep" TIMEOUT 120)

# The conclusions: coarse grids, run.rtol = 1e-5 (see the file header).
add_executable(test_conclusions test_conclusions.c)
target_link_libraries(test_conclusions PRIVATE ul_test_support ul_sweep m)
add_test(NAME sweep.conclusions COMMAND test_conclusions)
set_tests_properties(sweep.conclusions PROPERTIES LABELS "sweep" TIMEOUT 600)

# The CLI: serial vs threads vs MPI vs --resume give the same bytes.
set(_mpi 0)
if(TARGET ul_mpi)
  set(_mpi 1)
endif()
add_test(NAME sweep.cli_same_csv
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/same_csv.sh $<TARGET_FILE:undulab> ${_mpi})
set_tests_properties(sweep.cli_same_csv PROPERTIES LABELS "sweep" TIMEOUT 300
  SKIP_RETURN_CODE 77
  # Under UL_SANITIZE: OpenMPI's own leaks are suppressed (lsan.supp), not all leaks.
  ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:fast_unwind_on_malloc=0:print_suppressions=0")
