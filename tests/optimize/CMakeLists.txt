# tests/optimize: the optimisation library (ul/optimize.h), the scene key environment.ratio
# and `undulab optimize` (exit codes, messages, the same bytes at any thread count).
# Label: optimize. Each problem is checked against a fine sweep the test runs itself.
add_executable(test_optimize test_optimize.c)
target_link_libraries(test_optimize PRIVATE ul_test_support ul_optimize ul_sweep m)
add_test(NAME optimize.lib COMMAND test_optimize)
set_tests_properties(optimize.lib PROPERTIES LABELS "optimize" TIMEOUT 300)
# a two-dimensional constrained problem against its own 24 x 16 grid (about 600 runs)
add_test(NAME optimize.slow_design COMMAND test_optimize slow)
set_tests_properties(optimize.slow_design PROPERTIES LABELS "optimize;slow" TIMEOUT 1200)

# The command: bad input (exit 2 naming the option), an unreachable target (exit 1),
# every run failing (exit 3), --threads 1 and 2 giving the same stdout and history.
add_test(NAME optimize.cli
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh $<TARGET_FILE:undulab> $<TARGET_FILE:json_check>
          ${CMAKE_SOURCE_DIR}/tests/cli/expect.sh ${CMAKE_SOURCE_DIR}/scenes)
set_tests_properties(optimize.cli PROPERTIES LABELS "optimize;cli" TIMEOUT 300)
