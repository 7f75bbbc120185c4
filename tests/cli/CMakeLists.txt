# tests/cli: the undulab program as a user runs it: exit codes, messages on stderr,
# JSON and CSV outputs, determinism. The drivers are POSIX sh scripts:
#   expect.sh [-o ERE]... [-n] CODE ERE -- CMD...   exit code + stderr (+ stdout) patterns
#   json_keys.sh JSON_CHECK "KEYS" -- CMD...        JSON syntax, keys, keys documented in --help
#   same_output.sh CMD...                           two runs give identical bytes
#   csv_check.sh NLINK -- CMD... --trajectory F     trajectory CSV shape
# Runs of the model use short windows or the viscous base case, to stay fast.
add_executable(json_check json_check.c)

set(UL_EXPECT sh ${CMAKE_CURRENT_SOURCE_DIR}/expect.sh)
set(UL_BAD_DIR ${CMAKE_SOURCE_DIR}/tests/data/bad)
set(UL_SCENES ${CMAKE_SOURCE_DIR}/scenes)
set(UNDULAB $<TARGET_FILE:undulab>)

# ul_cli_test(NAME CODE ERE [-o ERE]... [-n] ARGS...): `undulab ARGS...` must exit CODE
# with stderr matching ERE (and stdout matching each -o ERE, or empty with -n).
function(ul_cli_test name code ere)
  set(opts)
  set(args ${ARGN})
  while(args)
    list(GET args 0 a)
    if(a STREQUAL "-o")
      list(GET args 1 re)
      list(APPEND opts -o "${re}")
      list(REMOVE_AT args 0 1)
    elseif(a STREQUAL "-n")
      list(APPEND opts -n)
      list(REMOVE_AT args 0)
    else()
      break()
    endif()
  endwhile()
  add_test(NAME cli.${name} COMMAND ${UL_EXPECT} ${opts} ${code} "${ere}" -- ${UNDULAB} ${args})
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli" TIMEOUT 60)
endfunction()

# One test per bad-input file: exit 2, nothing on stdout, and stderr names the file,
# the line and the key as the file's "; expect-stderr: ERE" line says.
file(GLOB UL_BAD_FILES CONFIGURE_DEPENDS ${UL_BAD_DIR}/*.ini)
foreach(f ${UL_BAD_FILES})
  get_filename_component(name ${f} NAME_WE)
  file(STRINGS ${f} ere_line REGEX "^; expect-stderr: ")
  if(NOT ere_line)
    message(FATAL_ERROR "${f}: no '; expect-stderr: ERE' line")
  endif()
  string(REGEX REPLACE "^.*expect-stderr: " "" ere "${ere_line}")
  add_test(NAME cli.bad.${name}
           COMMAND ${UL_EXPECT} -n 2 "^undulab run: .*${name}\\.ini${ere}" -- ${UNDULAB} run ${f})
  set_tests_properties(cli.bad.${name} PROPERTIES LABELS "cli" TIMEOUT 60)
endforeach()

# --- usage -----------------------------------------------------------------------------------
ul_cli_test(help 0 "" -o "--set section\\.key=value" -o "--json" -o "--trajectory FILE" -o "--engine NAME"
            -o "exit codes" -o "^  3  numeric failure" -o "speed +\\[m/s\\]" -o "cot +\\[J/\\(kg m\\)\\]"
            run --help)
ul_cli_test(help_short 0 "" -o "usage: undulab run" run -h)
ul_cli_test(main_help 0 "" -o "run +run one scene" --help)
ul_cli_test(unknown_option 2 "unknown option '--bogus'" -n run --bogus)
ul_cli_test(unknown_option_single_dash 2 "unknown option '-x'" -n run -x)
ul_cli_test(set_missing_value 2 "option --set needs a value" -n run --set)
ul_cli_test(set_empty_value 2 "option --set needs a value" -n run --set=)
ul_cli_test(trajectory_missing_value 2 "option --trajectory needs a value" -n run --trajectory)
ul_cli_test(engine_missing_value 2 "option --engine needs a value" -n run --engine)
ul_cli_test(unknown_engine 2 "unknown engine 'warp' \\(available: native" -n run --engine warp)
ul_cli_test(two_scenes 2 "two scene files given" -n run ${UL_SCENES}/base_dry.ini ${UL_SCENES}/base_viscous.ini)
ul_cli_test(missing_scene 2 "no/such/scene\\.ini: cannot open: No such file" -n run /no/such/scene.ini)
ul_cli_test(directory_scene 2 "scenes: read error" -n run ${UL_SCENES})
ul_cli_test(trajectory_unwritable 2 "cannot write trajectory '/no/such/dir/t\\.csv'" -n
            run ${UL_SCENES}/base_viscous.ini --trajectory /no/such/dir/t.csv)

# --- bad --set values: exit 2, the message says --set and names the key ------------------------
ul_cli_test(set_negative_length 2 "^undulab run: --set: body\\.length = -1: must be > 0 m" -n
            run --set body.length=-1)
ul_cli_test(set_unknown_key 2 "--set: body\\.lenght: unknown key in \\[body\\]" -n run --set body.lenght=1)
ul_cli_test(set_unknown_section 2 "--set: 'nosuch\\.x=1': unknown section \\[nosuch\\]" -n run --set nosuch.x=1)
ul_cli_test(set_no_equals 2 "--set: 'body\\.length': expected section\\.key=value" -n run --set body.length)
ul_cli_test(set_not_a_number 2 "--set: body\\.links = abc: not a number" -n run --set body.links=abc)
ul_cli_test(set_nan 2 "--set: gait\\.omega = nan: must be a finite number" -n run --set=gait.omega=nan)
ul_cli_test(set_contradiction 2 "--set: gait\\.amplitude_deg contradicts gait\\.amplitude \\(--set\\)" -n
            run --set gait.amplitude=0.5 --set gait.amplitude_deg=30)
ul_cli_test(set_twice 2 "--set: body\\.mass: given twice with --set" -n run --set body.mass=1 --set body.mass=2)
ul_cli_test(set_list_length 2 "--set: body\\.stiffness: 2 values given, but body\\.links = 4 \\(--set\\)" -n
            run --set body.stiffness=1,2 --set body.links=4)
ul_cli_test(set_list_against_file 2 "--set: body\\.damping: 3 values given, but body\\.links = 3 \\(line [0-9]+\\)" -n
            run ${UL_SCENES}/base_dry.ini --set "body.damping=0.1 0.2 0.3")
ul_cli_test(set_window 2 "--set: run\\.end = 1: must be > run\\.start = 2 s" -n
            run --set run.start=2 --set run.end=1)

# --- runs ---------------------------------------------------------------------------------------
# numeric failure: a step budget of 10 steps cannot reach the end; exit 3, stdout empty
ul_cli_test(numeric_failure 3 "numeric failure" -n
            run ${UL_SCENES}/base_viscous.ini --set run.max_steps=10 --json)
# the default table: units and the scene's [expect] comparison
ul_cli_test(table 0 "" -o "^  speed +-?[0-9.e+-]+ m/s" -o "^  cot +-?[0-9.e+-]+ J/\\(kg m\\)" -o "^  residual"
            -o "^scene +.*base_viscous\\.ini"
            run ${UL_SCENES}/base_viscous.ini --set run.end=2)
ul_cli_test(table_expect 0 "" -o "^expected" -o "^  speed +0\\.5 +m/s +got"
            run ${UL_SCENES}/base_viscous.ini --set run.end=1 --set expect.speed=0.5)
# '--' ends the options
ul_cli_test(double_dash 0 "" -o "^  speed" run --set run.end=1 -- ${UL_SCENES}/base_viscous.ini)

# --json on the built-in default scene (short window): strict JSON, the documented keys
set(UL_JSON_KEYS "engine speed distance duration cot power energy_per_cycle efficiency dissipated work delta_u residual mode steps rejected cot_min diss_friction diss_damping t_start t_end cycles protocol integrator rtol scene expect")
add_test(NAME cli.json_default
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/json_keys.sh $<TARGET_FILE:json_check> "${UL_JSON_KEYS}"
                 -- ${UNDULAB} run --json --quiet --set run.end=0.25)
add_test(NAME cli.json_viscous_expect
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/json_keys.sh $<TARGET_FILE:json_check> "${UL_JSON_KEYS}"
                 -- ${UNDULAB} run ${UL_SCENES}/base_viscous.ini --json --set expect.speed=0.1 --set expect.cot=2)
ul_cli_test(json_values 0 "" -o "\"engine\": \"native\"" -o "\"expect\": \\{\"speed\": 0\\.10000000000000001, \"cot\": 2\\}"
            -o "\"scene\": \".*base_viscous\\.ini\"" -o "\"mode\": \"(undulation|reversed)\""
            run ${UL_SCENES}/base_viscous.ini --json --set run.end=1 --set expect.speed=0.1 --set expect.cot=2)
set_tests_properties(cli.json_default cli.json_viscous_expect PROPERTIES LABELS "cli" TIMEOUT 120)

# determinism: the same run twice gives byte-identical JSON (and trajectory)
add_test(NAME cli.deterministic_viscous
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/same_output.sh ${UNDULAB} run ${UL_SCENES}/base_viscous.ini --json
                 --trajectory ${CMAKE_CURRENT_BINARY_DIR}/det_viscous.csv)
add_test(NAME cli.deterministic_dry
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/same_output.sh ${UNDULAB} run --json --quiet --set run.end=0.25)
add_test(NAME cli.trajectory_csv
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/csv_check.sh 4 -- ${UNDULAB} run ${UL_SCENES}/base_viscous.ini
                 --set body.links=4 --set run.end=1 --trajectory ${CMAKE_CURRENT_BINARY_DIR}/traj4.csv)
add_test(NAME cli.trajectory_csv_stick
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/csv_check.sh 3 stick -- ${UNDULAB} run --set run.end=2
                 --quiet --trajectory ${CMAKE_CURRENT_BINARY_DIR}/traj_stick.csv)
set_tests_properties(cli.deterministic_viscous cli.deterministic_dry cli.trajectory_csv
                     cli.trajectory_csv_stick
                     PROPERTIES LABELS "cli" TIMEOUT 120)

# --- the stick/slip keys of dry runs (after every other key), not in viscous runs --------------
add_test(NAME cli.json_stick_slip
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/json_keys.sh $<TARGET_FILE:json_check>
                 "friction_law events stick_fraction expect speed"
                 -- ${UNDULAB} run --json --quiet --set run.end=0.25)
ul_cli_test(json_stick_slip_values 0 "" -o "^  \"friction_law\": \"(tanh|coulomb)\",$" -o "^  \"events\": [0-9]+,$"
            -o "^  \"stick_fraction\": \\[(\\[[0-9.e-]+, [0-9.e-]+\\](, )?){3}\\],?$"
            -o "^  \"expect\": \\{\\},$"
            run --json --quiet --set run.end=0.25)
add_test(NAME cli.json_viscous_no_stick_slip
         COMMAND sh -c "\"$0\" run \"$1\" --json --set run.end=0.5 > \"$2\" && ! grep -q -E '^  \"(friction_law|stick_fraction)\"' \"$2\""
                 ${UNDULAB} ${UL_SCENES}/base_viscous.ini ${CMAKE_CURRENT_BINARY_DIR}/viscous_keys.json)
set_tests_properties(cli.json_stick_slip cli.json_viscous_no_stick_slip PROPERTIES LABELS "cli" TIMEOUT 60)

# provenance (issue 17): a saved run JSON reruns to the same bytes (run --from), with the
# --set keys (one an alias: gait.frequency -> gait.omega) and [expect] entries recorded
add_test(NAME cli.run_from
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_from.sh ${UNDULAB} ${UL_SCENES}/corn_snake.ini
                 --set run.end=1 --set gait.frequency=1.2 --set expect.speed=0.1 --set body.mass=0.8)
add_test(NAME cli.run_from_default
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_from.sh ${UNDULAB} --set run.end=0.3)
add_test(NAME cli.run_from_ratio
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_from.sh ${UNDULAB} ${UL_SCENES}/celegans_a.ini
                 --set run.end=0.5 --set environment.c_t=2)
set_tests_properties(cli.run_from cli.run_from_default cli.run_from_ratio PROPERTIES LABELS "cli" TIMEOUT 60)
ul_cli_test(run_from_and_scene 2 "give a SCENE or --from RESULT.json, not both" run corn_snake --from x.json)
ul_cli_test(run_from_missing 2 "--from .*nonexistent.json: cannot read" run --from ${CMAKE_CURRENT_BINARY_DIR}/nonexistent.json)
ul_cli_test(run_from_not_json 2 "not a run JSON" run --from ${UL_SCENES}/corn_snake.ini)

# small checks of issue 17: --threads >= 1, near-miss keys name the key meant, "1 point"
ul_cli_test(sweep_threads_zero 2 "--threads: expected an integer 1\\.\\.1024" -n sweep --threads 0 --vary body.length=0.3)
ul_cli_test(optimize_threads_zero 2 "--threads: expected an integer 1\\.\\.1024" -n optimize --threads 0
            --minimize cot --vary body.length=0.2:0.6)
ul_cli_test(set_bare_key 2 "'mass=1': expected section\\.key=value .*; did you mean body\\.mass=1\\?" -n run --set mass=1)
ul_cli_test(set_wrong_section 2 "gait\\.mass: unknown key in \\[gait\\] .*; did you mean body\\.mass\\?" -n run --set gait.mass=1)
ul_cli_test(set_typo 2 "body\\.lenght: unknown key .*; did you mean body\\.length\\?" -n run --set body.lenght=1)
ul_cli_test(sweep_one_point 0 "undulab sweep: 1 point \\(" sweep --set run.end=0.1 --vary body.length=0.3)

# the static front end and the full program it hands over to (README "Start-up and
# modules"): static, the same help texts, who runs which command (strace), no full program
add_test(NAME cli.front_end
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/front_end.sh ${UNDULAB} $<TARGET_FILE:undulab_full>
                 ${UL_SCENES} $<BOOL:${UL_FRONT_STATIC}>)
set_tests_properties(cli.front_end PROPERTIES LABELS "cli;engine" TIMEOUT 120)
