# tests/python: the Python module (build/python/undulab) against the program: the same
# bytes, values, messages and exit codes; the GIL released; the docstrings against
# --help. One ctest test per file (labels python and the module it exercises), run with
# the interpreter the module was built for (UL_PYTHON: Debian's /usr/bin/python3).
#
# Under UL_SANITIZE the extension and the libraries carry AddressSanitizer, which must be
# the first library of the process: the interpreter (not instrumented) gets the ASan
# runtime through LD_PRELOAD, and leak checking is off for it (CPython does not free
# everything at exit; the C suites check the libraries for leaks).
if(NOT UL_PYTHON_FOUND)
  return()
endif()
execute_process(COMMAND ${UL_PYTHON} -c "import numpy, pytest"
                RESULT_VARIABLE _ul_py_deps OUTPUT_QUIET ERROR_QUIET)
set(_env
  "PYTHONPATH=${CMAKE_BINARY_DIR}/python"
  "PYTHONDONTWRITEBYTECODE=1"
  "UL_UNDULAB=$<TARGET_FILE:undulab>"
  "UL_SCENES_DIR=${CMAKE_SOURCE_DIR}/scenes"
  "UL_TEST_DATA_DIR=${CMAKE_SOURCE_DIR}/tests/data")
set(_skip_why "")
if(UL_SANITIZE)
  execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(IS_ABSOLUTE "${_asan}" AND EXISTS "${_asan}")
    list(APPEND _env "LD_PRELOAD=${_asan}" "ASAN_OPTIONS=detect_leaks=0")
  else()
    # (clang links its ASan runtime statically into programs: no runtime to preload)
    set(_skip_why "no shared ASan runtime of ${CMAKE_C_COMPILER} to preload into ${UL_PYTHON}")
  endif()
endif()
if(NOT _ul_py_deps EQUAL 0)
  set(_skip_why "python3-numpy / python3-pytest missing for ${UL_PYTHON}")
endif()
foreach(t run errors sweep compare optimize threads docs)
  if(_skip_why STREQUAL "")
    add_test(NAME python.${t}
      COMMAND ${UL_PYTHON} -m pytest -q -p no:cacheprovider --rootdir=${CMAKE_CURRENT_SOURCE_DIR}
              ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py)
  else()
    # skipped, saying why
    add_test(NAME python.${t} COMMAND sh -c "echo '${_skip_why}'; exit 77")
  endif()
  set_tests_properties(python.${t} PROPERTIES LABELS "python" TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "${_env}")
endforeach()

# the README's session (run, sweep, matplotlib plot) still runs: python3-matplotlib
execute_process(COMMAND ${UL_PYTHON} -c "import matplotlib, numpy"
                RESULT_VARIABLE _ul_mpl OUTPUT_QUIET ERROR_QUIET)
if(_ul_mpl EQUAL 0 AND _skip_why STREQUAL "")
  add_test(NAME python.session
    COMMAND ${UL_PYTHON} ${CMAKE_SOURCE_DIR}/src/examples/python_session.py
            ${CMAKE_CURRENT_BINARY_DIR}/python_session.png)
else()
  add_test(NAME python.session COMMAND sh -c "echo 'python3-matplotlib missing'; exit 77")
endif()
set_tests_properties(python.session PROPERTIES LABELS "python" TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT "${_env}")
