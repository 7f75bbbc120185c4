# test_bullet: the Bullet twin against the native model on the same scenes.
# Built in every configuration; without Bullet it exits 77 (skipped).
add_executable(test_bullet test_bullet.c)
target_link_libraries(test_bullet PRIVATE ul_bullet ul_scene ul_core ul_test_support m)
# private test hooks of the twin (bullet_testing.h), on purpose
target_include_directories(test_bullet PRIVATE ${CMAKE_SOURCE_DIR}/src/bullet)
# the box sample's points (box_points.txt, written by box_points.py)
target_compile_definitions(test_bullet PRIVATE UL_BULLET_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_test(NAME bullet COMMAND test_bullet)
set_tests_properties(bullet PROPERTIES LABELS "bullet" SKIP_RETURN_CODE 77 TIMEOUT 900)

# Longer runs, by name: the full contact windows, the periodic protocol, the seeded
# box sample of issue 11 (24 points, ~5 min), the dt convergence study and the benchmark.
foreach(t contact_full_base_dry contact_full_corn_snake periodic)
  add_test(NAME bullet_${t} COMMAND test_bullet ${t})
  set_tests_properties(bullet_${t} PROPERTIES LABELS "bullet;slow" SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()
add_test(NAME bullet_box_sample COMMAND test_bullet box_sample)
set_tests_properties(bullet_box_sample PROPERTIES LABELS "bullet;slow" SKIP_RETURN_CODE 77 TIMEOUT 1800)
add_test(NAME bullet_dt_study COMMAND test_bullet dt_study)
set_tests_properties(bullet_dt_study PROPERTIES LABELS "bullet;slow" SKIP_RETURN_CODE 77 TIMEOUT 1800)
add_test(NAME bullet_bench COMMAND test_bullet bench)
set_tests_properties(bullet_bench PROPERTIES LABELS "bullet;slow;bench" SKIP_RETURN_CODE 77 TIMEOUT 1800)

# `undulab run --engine bullet` as a user runs it (the drivers of tests/cli):
# the native JSON keys plus dt, tracking_error, precision, friction; the table line;
# exit 3 with a message on a blow-up; without Bullet, exit 3 saying why.
set(UL_BULLET_EXPECT sh ${CMAKE_SOURCE_DIR}/tests/cli/expect.sh)
set(UL_BULLET_SCENES ${CMAKE_SOURCE_DIR}/scenes)
if(UL_BULLET_FOUND)
  if(TARGET json_check)
    add_test(NAME bullet.cli.json
             COMMAND sh ${CMAKE_SOURCE_DIR}/tests/cli/json_keys.sh $<TARGET_FILE:json_check>
                     "engine speed cot power residual work dissipated delta_u steps dt tracking_error precision friction"
                     -- $<TARGET_FILE:undulab> run ${UL_BULLET_SCENES}/base_viscous.ini --engine bullet
                     --json --set run.end=1)
    set_tests_properties(bullet.cli.json PROPERTIES LABELS "bullet;cli" TIMEOUT 120)
  endif()
  add_test(NAME bullet.cli.json_values
           COMMAND ${UL_BULLET_EXPECT} -o "\"engine\": \"bullet\"" -o "\"dt\": 5\\.0000000000000002e-05,"
                   -o "\"precision\": \"double\"" -o "\"friction\": \"contact\""
                   -o "\"error_estimate\": \\{\"speed\": [0-9.e+-]+, \"cot\": [0-9.e+-]+, \"power\": [0-9.e+-]+\\}"
                   0 "" -- $<TARGET_FILE:undulab> run ${UL_BULLET_SCENES}/base_dry.ini --engine bullet
                   --json --set run.end=0.5 --set bullet.friction=contact --set bullet.dt=5e-5)
  add_test(NAME bullet.cli.table
           COMMAND ${UL_BULLET_EXPECT} -o "^bullet +Bullet 3\\.[0-9]+, double precision, friction applied, dt 0\\.0001 s"
                   0 "" -- $<TARGET_FILE:undulab> run --engine bullet --set run.end=1 --set bullet.dt=1e-4)
  # a numeric failure: at bullet.dt = period/16 with k = 1e9 N m/rad (h sqrt(k/J) ~ 1e5) the
  # exact solve of the first step fails, Bullet's sweeps take over and the energy balance is
  # lost at once. (k = 1e6 at dt = 0.01 s, used before, failed the same way only because the
  # exact solve's tolerance was below rounding; it runs now, the springs being rows.)
  add_test(NAME bullet.cli.blowup
           COMMAND ${UL_BULLET_EXPECT} -n 3 "numeric failure: bullet twin: .*bullet\\.dt = 0\\.0625 s"
                   -- $<TARGET_FILE:undulab> run --engine bullet --set run.end=1 --set bullet.dt=0.0625
                   --set bullet.extrapolate=no --set body.stiffness=1e9)
  # step doubling runs 4 dt: a dt above period/64 is refused by name, before any run
  add_test(NAME bullet.cli.dt_doubling
           COMMAND ${UL_BULLET_EXPECT} -n 2 "bullet\.dt must be .* period/64 = 0\.015625\] s with step doubling.*\(got 0\.05\)"
                   -- $<TARGET_FILE:undulab> run --engine bullet --set bullet.dt=0.05)
  # the default stepper on a dry scene is core (Bullet's dynamics, core's RODAS4), and says so
  add_test(NAME bullet.cli.stepper_core
           COMMAND ${UL_BULLET_EXPECT} -o "\"stepper\": \"core\"" -o "\"stepper_method\": \"rodas4\""
                   -o "\"error_estimate\": \\{\"speed\": [0-9.e+-]+, \"cot\": [0-9.e+-]+, \"power\": [0-9.e+-]+\\}"
                   0 "" -- $<TARGET_FILE:undulab> run ${UL_BULLET_SCENES}/base_dry.ini --engine bullet
                   --json --set run.end=0.5)
  add_test(NAME bullet.cli.stepper_contact
           COMMAND ${UL_BULLET_EXPECT} -n 2 "bullet\.stepper = core: takes each link's weight as its normal load"
                   -- $<TARGET_FILE:undulab> run --engine bullet --set bullet.friction=contact
                   --set bullet.normal_load=ground --set bullet.stepper=core)
  add_test(NAME bullet.cli.stepper_unknown
           COMMAND ${UL_BULLET_EXPECT} -n 2 "bullet\.stepper.*must be one of auto, bullet, core"
                   -- $<TARGET_FILE:undulab> run --engine bullet --set bullet.stepper=rk4)
  set_tests_properties(bullet.cli.json_values bullet.cli.table bullet.cli.blowup bullet.cli.dt_doubling
                       bullet.cli.stepper_core bullet.cli.stepper_contact bullet.cli.stepper_unknown
                       PROPERTIES LABELS "bullet;cli" TIMEOUT 120)
else()
  add_test(NAME bullet.cli.unavailable
           COMMAND ${UL_BULLET_EXPECT} -n 3 "built without Bullet"
                   -- $<TARGET_FILE:undulab> run --engine bullet --set run.end=1)
  set_tests_properties(bullet.cli.unavailable PROPERTIES LABELS "bullet;cli" TIMEOUT 60)
endif()
