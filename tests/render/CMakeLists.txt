# Renderer tests (label render): test_render checks pictures against trajectories,
# PNG files, the encoder pool and MP4 output; render_cli checks `undulab render`
# (exit codes, outputs, nothing left behind). Both skip (77) what the build lacks.
# Under UL_SANITIZE, Mesa's own leaks are suppressed by lsan.supp (not all leaks).
add_executable(test_render test_render.c)
target_link_libraries(test_render PRIVATE ul_test_support ul_render ul_core m)
# private helpers of ul_render (nice numbers, labels, font), on purpose
target_include_directories(test_render PRIVATE ${CMAKE_SOURCE_DIR}/src/render)
target_compile_definitions(test_render PRIVATE _XOPEN_SOURCE=700)
if(UL_RENDER_VIDEO)
  pkg_check_modules(UL_TEST_FFMPEG IMPORTED_TARGET libavformat libavcodec libavutil)
  if(UL_TEST_FFMPEG_FOUND)
    target_compile_definitions(test_render PRIVATE UL_TEST_HAVE_FFMPEG)
    target_link_libraries(test_render PRIVATE PkgConfig::UL_TEST_FFMPEG)
  endif()
endif()

set(UL_RENDER_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")

add_test(NAME render COMMAND test_render)
set_tests_properties(render PROPERTIES LABELS render SKIP_RETURN_CODE 77
  ENVIRONMENT "${UL_RENDER_TEST_ENV}")

add_test(NAME render_cli
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_render_cli.sh $<TARGET_FILE:undulab>
          ${CMAKE_CURRENT_BINARY_DIR}/render_cli_work)
set_tests_properties(render_cli PROPERTIES LABELS render SKIP_RETURN_CODE 77
  ENVIRONMENT "${UL_RENDER_TEST_ENV}")

# Benchmark (about a minute): frames/s at 1280x720 with PNG encoding and the time of
# a 20 s video at 30 fps. Not part of the default suite; run it with
#   ctest -C bench -L bench --verbose
add_test(NAME render_bench COMMAND undulab render --bench CONFIGURATIONS bench)
set_tests_properties(render_bench PROPERTIES LABELS "bench;render" SKIP_RETURN_CODE 77
  ENVIRONMENT "${UL_RENDER_TEST_ENV}")

# Provenance (issue 17): a sweep CSV, a strobe PNG, an MP4 and a figure PNG carry the
# version, the revision and the command, read back by provenance_get.
add_executable(provenance_get provenance_get.c)
target_link_libraries(provenance_get PRIVATE ul_render)
add_test(NAME render.provenance
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/provenance.sh $<TARGET_FILE:undulab> $<TARGET_FILE:provenance_get>
          ${CMAKE_CURRENT_BINARY_DIR}/provenance_work)
set_tests_properties(render.provenance PROPERTIES LABELS "render;cli" SKIP_RETURN_CODE 77 TIMEOUT 120
  ENVIRONMENT "${UL_RENDER_TEST_ENV}")
