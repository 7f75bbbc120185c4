# tests/hardening: outputs that fail on purpose, interrupts, bounded resources (issue 14;
# README "Hardening"). Label: hardening. Shell drivers like tests/cli:
#   outputs.sh   every output under /dev/full, an unwritable folder (a parent that is a
#                regular file: unwritable for root too), a closed stdout and a file-size
#                limit (ulimit -f: the final name keeps its old bytes)
#   signals.sh   SIGTERM mid-sweep (serial, --threads 2, mpirun -np 2) then --resume: the
#                same bytes as an uninterrupted run; SIGTERM mid-render and mid-figure: no
#                file under the final name
#   limits       refused up front, exit 2, with the size and the limit
set(_u $<TARGET_FILE:undulab>)
set(_s ${CMAKE_SOURCE_DIR}/scenes)
set(_w ${CMAKE_CURRENT_BINARY_DIR})
set(_mpi 0)
if(TARGET ul_mpi)
  set(_mpi 1)
endif()

# Under UL_SANITIZE: the suppressions of the module a test loads (Mesa, PLplot, Open MPI
# leak on their own; tests/*/lsan.supp), nothing else.
# (as those folders set them: the slow unwinder only for Open MPI's leaks, since under
# Mesa and LLVM it makes every allocation crawl)
function(ul_hardening_lsan test supp_dir)
  set(_opts "suppressions=${CMAKE_SOURCE_DIR}/tests/${supp_dir}/lsan.supp:print_suppressions=0")
  if(supp_dir STREQUAL "sweep")
    set(_opts "${_opts}:fast_unwind_on_malloc=0")
  endif()
  set_tests_properties(${test} PROPERTIES ENVIRONMENT "LSAN_OPTIONS=${_opts}")
endfunction()

foreach(cmd run sweep compare optimize render figure)
  add_test(NAME hardening.outputs_${cmd}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/outputs.sh ${_u} ${_s} ${_w} ${cmd})
  set_tests_properties(hardening.outputs_${cmd} PROPERTIES LABELS "hardening;cli" TIMEOUT 300)
endforeach()
ul_hardening_lsan(hardening.outputs_render render)
ul_hardening_lsan(hardening.outputs_figure figure)

foreach(mode sweep_serial sweep_threads sweep_mpi render figure)
  add_test(NAME hardening.sigterm_${mode}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/signals.sh ${_u} ${_s} ${_w} ${mode} ${_mpi})
  set_tests_properties(hardening.sigterm_${mode} PROPERTIES LABELS "hardening;cli" TIMEOUT 300
    SKIP_RETURN_CODE 77)
endforeach()
foreach(mode sweep_serial sweep_threads sweep_mpi)
  ul_hardening_lsan(hardening.sigterm_${mode} sweep)
endforeach()
ul_hardening_lsan(hardening.sigterm_render render)
ul_hardening_lsan(hardening.sigterm_figure figure)

# bounded resources: refused before anything runs
set(_expect sh ${CMAKE_SOURCE_DIR}/tests/cli/expect.sh)
function(ul_limit_test name ere)
  add_test(NAME hardening.limit_${name} COMMAND ${_expect} -n 2 "${ere}" -- ${_u} ${ARGN})
  set_tests_properties(hardening.limit_${name} PROPERTIES LABELS "hardening;cli" TIMEOUT 30)
endfunction()
ul_limit_test(trajectory
  "the trajectory would hold 1e\\+07 samples .*; the limit is 250000 samples"
  run ${_s}/base_viscous.ini --set run.end=1000 --set run.sample_dt=1e-4 --trajectory ${_w}/never.csv)
ul_limit_test(render_frames "1\\.44e\\+06 frames .*the limit is 100000 frames"
  render ${_s}/base_viscous.ini --set run.end=6000 --fps 240 --frames ${_w}/never_frames)
ul_limit_test(sweep_grid "the grid has 1000000000 points; the limit is 1000000"
  sweep --vary body.length=0.1:1:1000 --vary body.mass=0.1:1:1000 --vary gait.frequency=0.5:2:1000
  --out ${_w}/never_sweep.csv)
ul_limit_test(sweep_overflow "the grid has more than .* points; the limit is 1000000"
  sweep --vary body.length=0.1:1:1000 --vary body.mass=0.1:1:1000 --vary gait.frequency=0.5:2:1000
  --vary body.damping=0:1:1000 --vary body.stiffness=0.1:10:1000 --vary run.rtol=1e-8:1e-6:1000
  --vary run.atol=1e-12:1e-10:1000)
ul_limit_test(compare_trajectory "the trajectory would hold .* samples"
  compare ${_s}/base_viscous.ini --engines native --set run.end=1000 --set run.sample_dt=1e-5)
