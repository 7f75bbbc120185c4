# test_scene: the scene loader (no model runs; fast).
add_executable(test_scene test_scene.c)
target_link_libraries(test_scene PRIVATE ul_scene ul_core ul_test_support m)
# dirent.h / readdir (walking scenes/)
target_compile_definitions(test_scene PRIVATE _POSIX_C_SOURCE=200809L)
add_test(NAME scene COMMAND test_scene)
set_tests_properties(scene PROPERTIES LABELS "scene" TIMEOUT 60)
