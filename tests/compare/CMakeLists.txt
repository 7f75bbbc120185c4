# tests/compare: the compare module and `undulab compare`.
#
#   compare                 test_compare: fit, Richardson, tolerances, self-comparison, a
#                           perturbed native copy failing its gate, dt-study verdicts, writers
#                           (native only, viscous, short windows: no Bullet needed)
#   compare.cli.*           usage and bad input of `undulab compare` (exit 2)
#   compare.gate.SCENE      every scene in scenes/ with a [tolerance] section, native against
#                           the Bullet twin (applied), must hold its tolerances (exit 0). The
#                           base cases, the corn snake and the light filament (N = 32, issue
#                           11; ~10 s CPU) run their full default window; the
#                           C. elegans rows run [0, 2] s (the twin's discrepancies over
#                           [0, 2] s and [0, 20] s agree to 2 digits, see compare/REPORT.md,
#                           although the speeds themselves settle over a few cycles: row a
#                           0.000187 m/s over [0, 2] s, 0.000198 periodic, bench
#                           --window-study), each 20 s window takes ~15 s in the twin.
#   compare.gate_fails      the gate can fail: the twin alone gets mu_n x 1.5
#                           (--test-scale-mu-n) on base_dry over [0, 2] s; exit 1 with speed
#                           flagged FAIL
#   compare.json / .csv / .markdown / .deterministic   output formats
#   compare.dt_study_short  --dt-study on base_viscous over [0, 1] s: discrepancy "numerical"
# Label slow: the C. elegans gates over the full window, the contact twin on the dry
# scenes, the full dt studies of the base cases (what compare/REPORT.md shows).
# Tests that need the twin are labelled bullet and skipped when it is not built.
add_executable(test_compare test_compare.c)
target_link_libraries(test_compare PRIVATE ul_compare ul_scene ul_core ul_test_support m)
add_test(NAME compare COMMAND test_compare)
set_tests_properties(compare PROPERTIES LABELS "compare" TIMEOUT 120)

set(UL_EXPECT sh ${CMAKE_SOURCE_DIR}/tests/cli/expect.sh)
set(UL_SCENES ${CMAKE_SOURCE_DIR}/scenes)
set(UNDULAB $<TARGET_FILE:undulab>)
set(UL_NO_BULLET "is not available: built without Bullet")
# every gate asserts its number of checks (issue 17): each shipped scene's [tolerance]
# gives at least 14 checks against one twin (speed, cot, ..., head_rms, path_rms, amplitude
# and phase_lag per joint: 14 for 3 links, 72 for the light filament's 32); a gate with
# fewer exits 1
set(UL_GATE_CHECKS 14)

# ul_compare_test(NAME LABELS TIMEOUT CODE ERE [-o ERE]... ARGS...): `undulab compare ARGS`
# exits CODE, stderr matches ERE, stdout each -o ERE.
function(ul_compare_test name labels timeout code ere)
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
  add_test(NAME compare.${name} COMMAND ${UL_EXPECT} ${opts} ${code} "${ere}" -- ${UNDULAB} compare ${args})
  set_tests_properties(compare.${name} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout}
                       SKIP_REGULAR_EXPRESSION "${UL_NO_BULLET}")
endfunction()

# --- usage and bad input: exit 2, nothing runs ----------------------------------------------------
ul_compare_test(cli.help "compare" 30 0 "" -o "usage: undulab compare" -o "--dt-study" -o "head_rms"
                -o "^  1  at least one tolerance" --help)
ul_compare_test(cli.unknown_engine "compare" 30 2 "unknown engine 'warp'" -n --engines native,warp)
ul_compare_test(cli.engine_twice "compare" 30 2 "engine 'native' given twice" -n --engines native,native)
ul_compare_test(cli.bad_tolerance "compare" 30 2 "--tolerance 'sped=0.1': unknown metric 'sped'" -n
                --tolerance sped=0.1)
ul_compare_test(cli.negative_tolerance "compare" 30 2 "must be a finite number > 0" -n --tolerance speed=-1)
ul_compare_test(cli.bad_format "compare" 30 2 "unknown format 'xml'" -n --format xml)
ul_compare_test(cli.bad_dt_levels "compare" 30 2 "--dt-levels '2': must be an integer 3\\.\\." -n --dt-levels 2)
ul_compare_test(cli.missing_scene "compare" 30 2 "no/such\\.ini: cannot open" -n
                ${UL_SCENES}/base_viscous.ini /no/such.ini)
ul_compare_test(cli.bad_set "compare" 30 2 "--set: body\\.lenght: unknown key" -n --set body.lenght=1)
ul_compare_test(cli.unwritable_report "compare" 30 2 "cannot write report '/no/such/dir/r\\.md'" -n
                --report /no/such/dir/r.md)
# native alone: nothing to check, which is no pass (issue 17): exit 2, nothing on stdout
ul_compare_test(cli.native_only "compare" 60 2 "nothing was checked \\(0 checks.*--no-gates" -n
                ${UL_SCENES}/base_viscous.ini --engines native --set run.end=1)
# the built-in default scene has no tolerances: the same (it used to print "0 passed, 0 failed", exit 0)
ul_compare_test(cli.default_no_tolerance "compare;bullet" 120 2 "nothing was checked" -n --set run.end=0.5)
# ... unless a report without gates is asked for: exit 0, the summary is the last line
ul_compare_test(cli.native_only_no_gates "compare" 60 0 "" -o "^0 passed, 0 failed$" -o "^  speed +m/s"
                -o "^undulab compare: undulab [0-9.]+, revision " -o "^command: undulab compare .*--no-gates"
                ${UL_SCENES}/base_viscous.ini --engines native --set run.end=1 --no-gates)
# a scene the engine refuses (contact friction needs dry ground): exit 2, nothing on stdout
ul_compare_test(cli.contact_viscous "compare;bullet" 60 2 "contact" -n
                ${UL_SCENES}/base_viscous.ini --engines native,bullet:contact --set run.end=0.5)
# fewer checks than --min-checks: the gate is incomplete, exit 1 (the report is printed)
ul_compare_test(cli.min_checks "compare;bullet" 120 1 "only 14 checks, fewer than --min-checks 15"
                -o "^14 passed, 0 failed$"
                ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=0.5 --min-checks 15)
ul_compare_test(cli.bad_min_checks "compare" 30 2 "--min-checks '0': must be an integer >= 1" -n --min-checks 0)

# --- the gates: every scene that declares tolerances ------------------------------------------------
file(GLOB UL_GATE_SCENES CONFIGURE_DEPENDS ${UL_SCENES}/*.ini)
foreach(f ${UL_GATE_SCENES})
  file(STRINGS ${f} tol_line REGEX "^\\[tolerance\\]")
  if(NOT tol_line)
    continue()
  endif()
  get_filename_component(name ${f} NAME_WE)
  if(name MATCHES "^celegans")
    ul_compare_test(gate.${name} "compare;bullet" 300 0 "" -o "^[1-9][0-9]* passed, 0 failed$"
                    ${f} --engines native,bullet --set run.end=2 --min-checks ${UL_GATE_CHECKS})
    ul_compare_test(gate_full.${name} "compare;bullet;slow" 900 0 "" -o "^[1-9][0-9]* passed, 0 failed$"
                    ${f} --engines native,bullet --min-checks ${UL_GATE_CHECKS})
  else()
    ul_compare_test(gate.${name} "compare;bullet" 300 0 "" -o "^[1-9][0-9]* passed, 0 failed$"
                    ${f} --engines native,bullet --min-checks ${UL_GATE_CHECKS})
  endif()
endforeach()

# --- the gate can fail: perturb the twin only --------------------------------------------------------
ul_compare_test(gate_fails "compare;bullet" 300 1 ""
                -o "^  speed +m/s .* FAIL" -o "^[0-9]+ passed, [1-9][0-9]* failed$"
                -o "TEST PERTURBATION mu_n x 1\\.5"
                ${UL_SCENES}/base_dry.ini --engines native,bullet --set run.end=2 --test-scale-mu-n 1.5
                --min-checks ${UL_GATE_CHECKS})
# ... and the same short run without the perturbation holds
ul_compare_test(gate_short_base_dry "compare;bullet" 300 0 "" -o "^[1-9][0-9]* passed, 0 failed$"
                ${UL_SCENES}/base_dry.ini --engines native,bullet --set run.end=2 --min-checks ${UL_GATE_CHECKS})
# a tolerance from the command line overrides the scene's and is printed as such
ul_compare_test(tolerance_option "compare;bullet" 300 1 "" -o "^  speed .*FAIL +1e-07% \\(option\\)"
                -o "^  power .*pass +1% \\(line [0-9]+\\)"
                ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=1 --tolerance speed=1e-9
                --set bullet.stepper=bullet)

# --- formats ------------------------------------------------------------------------------------------
add_test(NAME compare.json
         COMMAND sh ${CMAKE_SOURCE_DIR}/tests/cli/json_keys.sh $<TARGET_FILE:json_check> "undulab revision reports passed failed"
                 -- ${UNDULAB} compare ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=1 --format json)
ul_compare_test(json_content "compare;bullet" 120 0 "^[0-9]+ passed, 0 failed$"
                -o "\"scene_as_run\": \"..undulab scene, all keys" -o "\"version\": \"Bullet [0-9.]+\"" -o "\"precision\": \"double\""
                -o "\"tolerance_source\": \"scene\"" -o "\"name\": \"phase_lag_2\""
                ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=1 --format json
                --min-checks ${UL_GATE_CHECKS})
ul_compare_test(csv "compare;bullet" 120 0 "^[0-9]+ passed, 0 failed$"
                -o "^scene,section,metric,unit,kind,engine,reference,dt,value" -o "^# undulab compare: undulab [0-9.]+, revision " -o ",compare,speed,m/s,metric,bullet,native,"
                ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=1 --format csv
                --min-checks ${UL_GATE_CHECKS})
ul_compare_test(markdown "compare;bullet" 120 0 "" -o "^\\| metric \\| unit \\| native \\| bullet \\|"
                -o "^Made by undulab [0-9.]+, revision [^:]*: `undulab compare .*--format markdown"
                -o "^[0-9]+ passed, 0 failed$"
                ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=1 --format markdown
                --min-checks ${UL_GATE_CHECKS})
add_test(NAME compare.deterministic
         COMMAND sh ${CMAKE_SOURCE_DIR}/tests/cli/same_output.sh ${UNDULAB} compare ${UL_SCENES}/base_viscous.ini
                 --engines native,bullet --set run.end=1 --format json)
set_tests_properties(compare.json compare.deterministic PROPERTIES LABELS "compare;bullet" TIMEOUT 120
                     SKIP_REGULAR_EXPRESSION "${UL_NO_BULLET}")

# --- dt study ----------------------------------------------------------------------------------------------
ul_compare_test(dt_study_short "compare;bullet" 300 0 ""
                -o "^dt study: bullet against native" -o "^  speed .* numerical$"
                ${UL_SCENES}/base_viscous.ini --engines native,bullet --set run.end=1 --dt-study
                --set bullet.stepper=bullet --min-checks ${UL_GATE_CHECKS})
# (Bullet's step: the twin's default stepper is core, which has no step to halve)
foreach(s base_dry base_viscous)
  ul_compare_test(dt_study.${s} "compare;bullet;slow" 1800 0 "" -o "^  speed .* numerical$"
                  ${UL_SCENES}/${s}.ini --engines native,bullet --dt-study --set bullet.stepper=bullet
                  --min-checks ${UL_GATE_CHECKS})
endforeach()
# a core run has no fixed step: the dt study says so and what to set, and exits 3
ul_compare_test(dt_study_core "compare;bullet" 120 3
                "ran without a fixed step .* --set bullet.stepper=bullet"
                ${UL_SCENES}/base_dry.ini --engines native,bullet --set run.end=0.5 --dt-study)
# the contact twin (true Coulomb stiction) on the dry scenes holds the same tolerances
# (compare/REPORT_contact.md)
foreach(s base_dry corn_snake)
  ul_compare_test(contact.${s} "compare;bullet;slow" 1800 0 "" -o "^[1-9][0-9]* passed, 0 failed$"
                  ${UL_SCENES}/${s}.ini --engines native,bullet:contact --min-checks ${UL_GATE_CHECKS})
endforeach()
