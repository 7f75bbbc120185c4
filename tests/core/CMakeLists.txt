add_executable(test_core test_core.c)
target_link_libraries(test_core PRIVATE ul_core ul_test_support m)
# Special access to the core's internals (the integrator) for the blow-up test.
target_include_directories(test_core PRIVATE ${CMAKE_SOURCE_DIR}/core)
add_test(NAME core COMMAND test_core)
set_tests_properties(core PROPERTIES LABELS core TIMEOUT 300)

# The exact Coulomb law against closed forms (uses the simulation's test probe).
add_executable(test_coulomb test_coulomb.c)
target_link_libraries(test_coulomb PRIVATE ul_core ul_test_support m)
target_include_directories(test_coulomb PRIVATE ${CMAKE_SOURCE_DIR}/core)
add_test(NAME core.coulomb COMMAND test_coulomb)
set_tests_properties(core.coulomb PROPERTIES LABELS core TIMEOUT 300)

# The analytic derivatives of the implicit integrators against finite differences.
add_executable(test_jacobian test_jacobian.c)
target_link_libraries(test_jacobian PRIVATE ul_core ul_test_support m)
target_include_directories(test_jacobian PRIVATE ${CMAKE_SOURCE_DIR}/core)
add_test(NAME core.jacobian COMMAND test_jacobian)
set_tests_properties(core.jacobian PROPERTIES LABELS core TIMEOUT 300)

# The accuracy contract of the defaults over the shipped scenes, the figure presets and a
# seeded box sample (long: label slow).
add_executable(test_contract test_contract.c)
target_link_libraries(test_contract PRIVATE ul_scene ul_core ul_test_support m)
target_compile_definitions(test_contract PRIVATE UL_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes")
add_test(NAME core.contract COMMAND test_contract)
set_tests_properties(core.contract PROPERTIES LABELS "core;slow" TIMEOUT 5400)

# The exact law against the regularised law's limit eps -> 0 (long: label slow).
add_executable(test_coulomb_limit test_coulomb_limit.c)
target_link_libraries(test_coulomb_limit PRIVATE ul_scene ul_core ul_test_support m)
target_compile_definitions(test_coulomb_limit PRIVATE UL_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes")
add_test(NAME core.coulomb_limit COMMAND test_coulomb_limit)
set_tests_properties(core.coulomb_limit PROPERTIES LABELS "core;slow" TIMEOUT 5400)
