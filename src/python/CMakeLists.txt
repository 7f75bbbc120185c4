# The Python module `undulab` (src/python/undulab/ and the C extension _undulab.c), for
# Debian's interpreter /usr/bin/python3 (3.11, python3-numpy at run time; nothing from
# pip). The `python3` first on PATH on these machines is another interpreter without
# numpy, so the build asks for /usr/bin/python3 by path (UL_PYTHON, a cache variable).
#
#   build/python/undulab/            usable from the build tree: PYTHONPATH=build/python
#   LIBDIR/python3.11/dist-packages/undulab/   installed (UL_PYTHON_INSTALL_DIR); on a
#                                    /usr/local prefix Debian's python3 finds it as is
#
# The extension links the shared libraries (RUNPATH $ORIGIN/../../.. installed), so it
# runs the same code as the program; it finds the engine modules and the scenes relative
# to those libraries.
# (not in fuzzing builds: their instrumentation is for the libFuzzer harnesses)
if(UL_FUZZ)
  set(_ul_py_default OFF)
else()
  set(_ul_py_default ON)
endif()
option(UL_WITH_PYTHON "Build the Python module (needs python3-dev)" ${_ul_py_default})
set(UL_PYTHON_FOUND OFF)
if(UL_WITH_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 3.10 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    set(UL_PYTHON_FOUND ON)
  else()
    message(STATUS "undulab: Python 3 headers not found (python3-dev); the Python module is disabled")
  endif()
endif()
set(UL_PYTHON_FOUND ${UL_PYTHON_FOUND} PARENT_SCOPE)
if(NOT UL_PYTHON_FOUND)
  return()
endif()
set(UL_PYTHON ${Python3_EXECUTABLE} CACHE FILEPATH "The interpreter of the Python module and its tests")
set(UL_PYTHON ${UL_PYTHON} PARENT_SCOPE)

set(UL_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the Python module `undulab` is installed, relative to the prefix")
set(UL_PYTHON_INSTALL_DIR ${UL_PYTHON_INSTALL_DIR} PARENT_SCOPE)
set(_pkg ${CMAKE_BINARY_DIR}/python/undulab)

Python3_add_library(ul_python MODULE WITH_SOABI _undulab.c)
set_target_properties(ul_python PROPERTIES
  OUTPUT_NAME _undulab
  LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_link_libraries(ul_python PRIVATE ul_optimize ul_compare ul_sweep ul_scene ul_engine ul_core)
# (Python.h defines the POSIX level; open_memstream is POSIX 2008)
file(RELATIVE_PATH _rel ${CMAKE_INSTALL_PREFIX}/${UL_PYTHON_INSTALL_DIR}/undulab
     ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(ul_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_rel}")

# the pure-Python part next to the extension, copied whenever it changes
set(_py_sources undulab/__init__.py)
set(_py_outputs)
foreach(f IN LISTS _py_sources)
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f}
    COMMENT "Copying python/${f}")
  list(APPEND _py_outputs ${CMAKE_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(ul_python_files ALL DEPENDS ${_py_outputs})
add_dependencies(ul_python ul_python_files)

install(TARGETS ul_python LIBRARY DESTINATION ${UL_PYTHON_INSTALL_DIR}/undulab)
install(FILES ${_py_sources} DESTINATION ${UL_PYTHON_INSTALL_DIR}/undulab)
