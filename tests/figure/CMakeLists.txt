# tests/figure: the figure library on synthetic data (curves cut at reversals, captions,
# formats, metadata, the band of reversed runs in the pixels) and `undulab figure` end
# to end on tiny sweeps (refusals, PNG/SVG/PDF, no PLplot warnings). Label: figure.
add_executable(test_figure test_figure.c)
target_link_libraries(test_figure PRIVATE ul_test_support ul_figure m)
# private helpers of ul_figure (metadata, ranges), on purpose
target_include_directories(test_figure PRIVATE ${CMAKE_SOURCE_DIR}/src/figure)
target_compile_definitions(test_figure PRIVATE _POSIX_C_SOURCE=200809L)
find_package(PNG)
if(PNG_FOUND)
  target_compile_definitions(test_figure PRIVATE UL_TEST_HAVE_PNG)
  target_link_libraries(test_figure PRIVATE PNG::PNG)
endif()
# Under UL_SANITIZE: the font and driver loaders' own leaks are suppressed (lsan.supp).
set(UL_FIGURE_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
add_test(NAME figure.lib COMMAND test_figure)
set_tests_properties(figure.lib PROPERTIES LABELS "figure" TIMEOUT 120
  ENVIRONMENT "${UL_FIGURE_TEST_ENV}")

add_test(NAME figure.cli
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_figure_cli.sh $<TARGET_FILE:undulab>
          ${CMAKE_CURRENT_BINARY_DIR}/figure_cli_work)
set_tests_properties(figure.cli PROPERTIES LABELS "figure" TIMEOUT 300 SKIP_RETURN_CODE 77
  ENVIRONMENT "${UL_FIGURE_TEST_ENV}")
