# tests/continuum: many links and the low-Reynolds limit (issue 18).
#
#   continuum          test_continuum: the small-amplitude theory of the driven elastic filament
#                      (filament.c, independent of core/) checks itself (closed form, the PDE in
#                      the time domain, the limits Sp -> 0 and Sp -> inf, the linearised
#                      discrete chain), and two short inertialess chains match their
#                      linearisation (~3 s)
#   continuum.study    the convergence study in n at Sp = 2, 4, 8 against the theory (slow,
#                      ~5 min; prints the README's continuum table)
#   continuum.inertia  test_inertia: inertia on/off on the C. elegans rows and the light
#                      filament, and M -> 0 converging to the inertialess model (~10 s)
add_executable(test_continuum test_continuum.c filament.c)
target_link_libraries(test_continuum PRIVATE ul_core ul_test_support m)
add_test(NAME continuum COMMAND test_continuum)
set_tests_properties(continuum PROPERTIES LABELS "core;continuum" TIMEOUT 300)
add_test(NAME continuum.study COMMAND test_continuum slow_study)
set_tests_properties(continuum.study PROPERTIES LABELS "core;continuum;slow" TIMEOUT 3600)

add_executable(test_inertia test_inertia.c)
target_link_libraries(test_inertia PRIVATE ul_scene ul_core ul_test_support m)
add_test(NAME continuum.inertia COMMAND test_inertia)
set_tests_properties(continuum.inertia PROPERTIES LABELS "core;continuum" TIMEOUT 300)
