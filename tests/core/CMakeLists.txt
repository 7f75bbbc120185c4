add_executable(test_core test_core.c)
target_link_libraries(test_core PRIVATE ul_core ul_test_support m)
# Special access to the core's internals (the integrator) for the blow-up test.
target_include_directories(test_core PRIVATE ${CMAKE_SOURCE_DIR}/core)
add_test(NAME core COMMAND test_core)
set_tests_properties(core PROPERTIES LABELS core TIMEOUT 300)
