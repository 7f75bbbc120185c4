# tests/engine: the engine registry, the metrics table, scene engine sections and the
# module loader (label engine), and the CLI's lean start-up and missing modules.
add_executable(test_engine test_engine.c)
target_link_libraries(test_engine PRIVATE ul_test_support ul_scene ul_engine ul_core m)
add_test(NAME engine COMMAND test_engine)
set_tests_properties(engine PROPERTIES LABELS "engine" TIMEOUT 60)

# `undulab run`, `--help`, `sweep`, `compare` and `bench --help` with the native engine
# load no heavy library (ld.so's own list of what it loads)
add_test(NAME engine.lean_start
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/lean_start.sh $<TARGET_FILE:undulab> ${CMAKE_SOURCE_DIR}/scenes
                 $<TARGET_FILE:undulab_full>)
# modules missing (UL_MODULE_PATH pointing nowhere): exit 3 with a clear message for the
# commands that need one, everything else works
add_test(NAME engine.missing_modules
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/missing_modules.sh $<TARGET_FILE:undulab> ${CMAKE_SOURCE_DIR}/scenes)
set_tests_properties(engine.lean_start engine.missing_modules PROPERTIES LABELS "engine;cli" TIMEOUT 120)
