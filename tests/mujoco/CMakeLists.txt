# test_mujoco: the MuJoCo engine against the native model on the same scenes.
# Built in every configuration; without MuJoCo it exits 77 (skipped).
add_executable(test_mujoco test_mujoco.c)
find_package(Threads REQUIRED)
target_link_libraries(test_mujoco PRIVATE ul_mujoco ul_scene ul_engine ul_core ul_test_support Threads::Threads m)
# private test hooks of the engine (mujoco_testing.h), on purpose
target_include_directories(test_mujoco PRIVATE ${CMAKE_SOURCE_DIR}/src/mujoco)
# three groups of the default suite, so that they run in parallel and each stays well
# inside its timeout under ASan/UBSan (Debug)
add_test(NAME mujoco COMMAND test_mujoco unit_)
add_test(NAME mujoco_scenes COMMAND test_mujoco scene_)
add_test(NAME mujoco_frictionloss COMMAND test_mujoco fl_)
set_tests_properties(mujoco mujoco_scenes mujoco_frictionloss PROPERTIES LABELS "mujoco"
                     SKIP_RETURN_CODE 77 TIMEOUT 600)

# Longer runs, by name: base_dry and the C. elegans scenes over their full windows, the periodic
# protocol, MuJoCo's own dry friction against the exact law (dt sequence), the seeded
# sample of the paper's parameter box, the dt study behind the default steps, the bench.
foreach(t periodic mjfriction_study)
  add_test(NAME mujoco_${t} COMMAND test_mujoco ${t})
  set_tests_properties(mujoco_${t} PROPERTIES LABELS "mujoco;slow" SKIP_RETURN_CODE 77 TIMEOUT 1800)
endforeach()
# the full windows take 15-40 min of CPU (RK4 at the friction-limited step on base_dry):
# label long, outside CI's time (bash .ci/test -L long)
add_test(NAME mujoco_full_windows COMMAND test_mujoco full_windows)
set_tests_properties(mujoco_full_windows PROPERTIES LABELS "mujoco;slow;long" SKIP_RETURN_CODE 77
                     TIMEOUT 3600)
foreach(t box_sample dt_study)
  add_test(NAME mujoco_${t} COMMAND test_mujoco ${t})
  set_tests_properties(mujoco_${t} PROPERTIES LABELS "mujoco;slow;long" SKIP_RETURN_CODE 77 TIMEOUT 3600)
endforeach()
add_test(NAME mujoco_bench COMMAND test_mujoco bench)
set_tests_properties(mujoco_bench PROPERTIES LABELS "mujoco;slow;bench" SKIP_RETURN_CODE 77 TIMEOUT 1800)

# `undulab run --engine mujoco` and `undulab compare` as a user runs them (the drivers of
# tests/cli): the native JSON keys plus dt, tracking_error, integrator, friction; the
# table line; exit 3 with a message naming mujoco.dt on a blow-up; a bad [mujoco] key
# fails at load time; the three-way comparison table; MuJoCo loaded only when it runs.
# Without MuJoCo, exit 3 saying why.
set(UL_MUJOCO_EXPECT sh ${CMAKE_SOURCE_DIR}/tests/cli/expect.sh)
set(UL_MUJOCO_SCENES ${CMAKE_SOURCE_DIR}/scenes)
if(UL_MUJOCO_FOUND)
  if(TARGET json_check)
    add_test(NAME mujoco.cli.json
             COMMAND sh ${CMAKE_SOURCE_DIR}/tests/cli/json_keys.sh $<TARGET_FILE:json_check>
                     "engine speed cot power residual work dissipated delta_u steps dt tracking_error mujoco_integrator friction"
                     -- $<TARGET_FILE:undulab> run ${UL_MUJOCO_SCENES}/base_viscous.ini --engine mujoco
                     --json --set run.end=1)
    set_tests_properties(mujoco.cli.json PROPERTIES LABELS "mujoco;cli" TIMEOUT 120)
  endif()
  add_test(NAME mujoco.cli.json_values
           COMMAND ${UL_MUJOCO_EXPECT} -o "\"engine\": \"mujoco\"" -o "\"dt\": 5\\.0000000000000002e-05,"
                   -o "\"mujoco_integrator\": \"euler\"" -o "\"friction\": \"frictionloss\""
                   0 "" -- $<TARGET_FILE:undulab> run ${UL_MUJOCO_SCENES}/base_dry.ini --engine mujoco
                   --json --set run.end=0.5 --set mujoco.friction=frictionloss)
  add_test(NAME mujoco.cli.table
           COMMAND ${UL_MUJOCO_EXPECT} -o "^mujoco +MuJoCo 2\\.2\\.2, double precision, integrator rk4, friction applied, dt 0\\.001 s"
                   0 "" -- $<TARGET_FILE:undulab> run ${UL_MUJOCO_SCENES}/base_viscous.ini --engine mujoco --set run.end=1)
  add_test(NAME mujoco.cli.blowup
           COMMAND ${UL_MUJOCO_EXPECT} -n 3 "numeric failure: mujoco: .*mujoco\\.dt = 0\\.002 s"
                   -- $<TARGET_FILE:undulab> run --engine mujoco --set run.end=1 --set mujoco.dt=0.002
                   --set body.stiffness=1e6)
  add_test(NAME mujoco.cli.bad_key
           COMMAND ${UL_MUJOCO_EXPECT} -n 2 "mujoco\\.integrator.*(euler, rk4, implicit)"
                   -- $<TARGET_FILE:undulab> run --engine mujoco --set mujoco.integrator=leapfrog)
  add_test(NAME mujoco.cli.compare3
           COMMAND ${UL_MUJOCO_EXPECT} -o "rel\\(bullet\\).*rel\\(mujoco\\)" -o "^  mujoco +MuJoCo 2\\.2\\.2"
                   -o "passed, 0 failed$"
                   0 "" -- $<TARGET_FILE:undulab> compare ${UL_MUJOCO_SCENES}/base_viscous.ini
                   --engines native,bullet,mujoco --set run.end=1 --min-checks 28)
  add_test(NAME mujoco.cli.lean_start
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/lean_start.sh $<TARGET_FILE:undulab> ${UL_MUJOCO_SCENES}
                   $<TARGET_FILE:undulab_full>)
  set_tests_properties(mujoco.cli.json_values mujoco.cli.table mujoco.cli.blowup mujoco.cli.bad_key
                       mujoco.cli.compare3 mujoco.cli.lean_start
                       PROPERTIES LABELS "mujoco;cli" TIMEOUT 120)
  if(NOT UL_BULLET_FOUND)
    set_tests_properties(mujoco.cli.compare3 PROPERTIES DISABLED TRUE)
  endif()
else()
  add_test(NAME mujoco.cli.unavailable
           COMMAND ${UL_MUJOCO_EXPECT} -n 3 "built without MuJoCo"
                   -- $<TARGET_FILE:undulab> run --engine mujoco --set run.end=1)
  set_tests_properties(mujoco.cli.unavailable PROPERTIES LABELS "mujoco;cli" TIMEOUT 60)
endif()
