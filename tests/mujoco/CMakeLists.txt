# test_mujoco: the MuJoCo engine against the native model on the same scenes.
# Built in every configuration; without MuJoCo it exits 77 (skipped).
add_executable(test_mujoco test_mujoco.c)
target_link_libraries(test_mujoco PRIVATE ul_mujoco ul_scene ul_core ul_test_support m)
# private test hooks of the engine (mujoco_testing.h), on purpose
target_include_directories(test_mujoco PRIVATE ${CMAKE_SOURCE_DIR}/src/mujoco)
add_test(NAME mujoco COMMAND test_mujoco)
set_tests_properties(mujoco PROPERTIES LABELS "mujoco" SKIP_RETURN_CODE 77 TIMEOUT 300)
