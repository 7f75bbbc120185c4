# tests/install (label install): a fresh `cmake --install` into a temporary prefix, the
# installed program run from elsewhere, the examples built against it with pkg-config and
# with find_package, Debian's python3 with the installed module (install_test.sh); the
# man page against the help texts (man_check.sh).
set(_py "")
set(_pydir "")
if(UL_PYTHON_FOUND)
  execute_process(COMMAND ${UL_PYTHON} -c "import numpy"
                  RESULT_VARIABLE _ul_np OUTPUT_QUIET ERROR_QUIET)
  if(_ul_np EQUAL 0)
    set(_py ${UL_PYTHON})
    set(_pydir ${UL_PYTHON_INSTALL_DIR})
  endif()
endif()
set(_bullet 0)
if(UL_BULLET_FOUND)
  set(_bullet 1)
endif()
set(_san 0)
if(UL_SANITIZE)
  set(_san 1)
  # the interpreter is not instrumented: it gets the ASan runtime first (LD_PRELOAD), if
  # the compiler has a shared one (gcc); otherwise the Python part is left out
  execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT (IS_ABSOLUTE "${_asan}" AND EXISTS "${_asan}"))
    set(_py "")
    set(_asan "")
  endif()
endif()
add_test(NAME install.prefix
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
          "" "${_py}" "${_pydir}" ${_bullet} ${_san} $<BOOL:${UL_FRONT_STATIC}>)
set_tests_properties(install.prefix PROPERTIES LABELS "install" TIMEOUT 600
                     ENVIRONMENT "UL_ASAN_RUNTIME=${_asan}")

add_test(NAME install.man_page
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/man_check.sh $<TARGET_FILE:undulab> ${UL_MAN_PAGE})
set_tests_properties(install.man_page PROPERTIES LABELS "install;cli" TIMEOUT 120)
