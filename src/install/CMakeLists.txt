# Install rules of the whole tree (README "Install"): `cmake --install build --prefix P`
#
#   P/bin/undulab                             the program: the static front end
#   P/lib/libul_NAME.so.0.1.0 (.so.0, .so)    the libraries (SONAME libul_NAME.so.0), RUNPATH $ORIGIN
#   P/lib/undulab/                            the full program undulab-full (run by the front
#                                             end), the command modules and the MPI transport
#                                             (dlopen'd, not linked), RUNPATH $ORIGIN/..
#   P/include/ul/*.h                          the public headers, ul/version.h
#   P/lib/pkgconfig/undulab.pc                the light libraries; undulab-NAME.pc the others
#   P/lib/cmake/undulab/                      find_package(undulab): undulab::core, ...
#   P/share/undulab/scenes/                   the shipped scenes (and figures/ presets)
#   P/share/man/man1/undulab.1                generated from the --help texts
#   P/lib/python3.11/dist-packages/undulab/   the Python module (src/python)
#
# Nothing absolute is compiled in or written into these files: the program and the
# libraries find their modules and scenes relative to themselves, the .pc files start
# from ${pcfiledir}, the CMake package from its own directory. An install can be moved.
#
# A new library: one word in UL_INSTALL_LIBRARIES (and in UL_PC_MAIN if it belongs in
# undulab.pc); it must be a SHARED library with public headers in include/ul/ of its
# folder (target_include_directories(NAME PUBLIC include)). Engine modules listed in the
# global property UL_MODULES are installed as libraries too.

include(CMakePackageConfigHelpers)

set(UL_INSTALL_LIBRARIES ul_core ul_engine ul_scene ul_compare ul_sweep ul_optimize
    ul_render ul_figure)
get_property(_ul_engine_modules GLOBAL PROPERTY UL_MODULES)
list(APPEND UL_INSTALL_LIBRARIES ${_ul_engine_modules})
list(REMOVE_DUPLICATES UL_INSTALL_LIBRARIES)
# undulab.pc / undulab::undulab: the light libraries, in link order
set(UL_PC_MAIN ul_optimize ul_sweep ul_compare ul_scene ul_engine ul_core)
# headers of public include/ul/ folders that are interfaces between the program and its
# own modules, not API
set(UL_PRIVATE_HEADERS sweep_mpi.h)
# dlopen'd by the program only: LIBDIR/undulab
set(UL_INSTALL_PLUGINS undulab_render undulab_figure ul_mpi)

set(UL_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/undulab)
set(UL_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/undulab)
set(UL_SCENES_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/undulab/scenes)

# <ul/version.h> for everyone who uses ul_core
target_include_directories(ul_core PUBLIC $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/include>)
install(FILES ${CMAKE_BINARY_DIR}/include/ul/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ul)

# ---- libraries ---------------------------------------------------------------------------
set(_ul_libs)
foreach(t IN LISTS UL_INSTALL_LIBRARIES)
  if(NOT TARGET ${t})
    continue()
  endif()
  get_target_property(_type ${t} TYPE)
  if(NOT _type STREQUAL "SHARED_LIBRARY")
    if(NOT t STREQUAL "ul_bullet") # ul_bullet is a static stub when built without Bullet
      message(WARNING "undulab: ${t} is a ${_type}, not installed (installed libraries are SHARED)")
    endif()
    continue()
  endif()
  string(REGEX REPLACE "^ul_" "" _name ${t})
  # RUNPATH $ORIGIN in the build tree too (build/lib holds them all, as LIBDIR does): no
  # absolute path, and no install-time rewrite, whose padding (a trailing ':', an empty
  # entry = the current directory) would make the loader look for libc & co. in cwd
  set_target_properties(${t} PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    EXPORT_NAME ${_name}
    INSTALL_RPATH "$ORIGIN"
    BUILD_WITH_INSTALL_RPATH ON)
  add_library(undulab::${_name} ALIAS ${t})
  # include directories: the folders' include/ in the build tree, INCLUDEDIR installed;
  # the headers of those folders go to INCLUDEDIR/ul
  get_target_property(_inc ${t} INTERFACE_INCLUDE_DIRECTORIES)
  set(_new)
  foreach(d IN LISTS _inc)
    if(d MATCHES "^\\$<")
      list(APPEND _new "${d}")
    elseif(IS_ABSOLUTE "${d}")
      list(APPEND _new "$<BUILD_INTERFACE:${d}>")
      if(IS_DIRECTORY ${d}/ul AND NOT d STREQUAL "${CMAKE_BINARY_DIR}/include")
        set(_excl)
        foreach(h IN LISTS UL_PRIVATE_HEADERS)
          list(APPEND _excl PATTERN ${h} EXCLUDE)
        endforeach()
        install(DIRECTORY ${d}/ul DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
                FILES_MATCHING PATTERN "*.h" ${_excl})
      endif()
    endif()
  endforeach()
  list(APPEND _new "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  set_property(TARGET ${t} PROPERTY INTERFACE_INCLUDE_DIRECTORIES "${_new}")
  list(APPEND _ul_libs ${t})
endforeach()

# undulab::undulab: the light libraries at once (as undulab.pc)
add_library(ul_undulab INTERFACE)
set(_ul_pc_libs)
foreach(t IN LISTS UL_PC_MAIN)
  if(t IN_LIST _ul_libs)
    target_link_libraries(ul_undulab INTERFACE ${t})
    string(REGEX REPLACE "^ul_" "" _name ${t})
    string(APPEND _ul_pc_libs " -lul_${_name}")
  endif()
endforeach()
set_target_properties(ul_undulab PROPERTIES EXPORT_NAME undulab)
add_library(undulab::undulab ALIAS ul_undulab)

install(TARGETS ${_ul_libs} ul_undulab EXPORT undulabTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# ---- the program and its modules ---------------------------------------------------------
# the front end (static: no RUNPATH) and the full program it hands over to, with the modules
install(TARGETS undulab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS undulab_full RUNTIME DESTINATION ${UL_PLUGIN_INSTALL_DIR})
foreach(t IN LISTS UL_INSTALL_PLUGINS)
  if(TARGET ${t})
    # LIBDIR from LIBDIR/undulab installed, from build/lib in the build tree: both, no rewrite
    set_target_properties(${t} PROPERTIES INSTALL_RPATH "$ORIGIN/..;$ORIGIN"
                                          BUILD_WITH_INSTALL_RPATH ON)
    install(TARGETS ${t} LIBRARY DESTINATION ${UL_PLUGIN_INSTALL_DIR})
  endif()
endforeach()

# ---- scenes: installed, and mirrored in the build tree -------------------------------------
# The build tree has the layout of an install (build/lib, build/share/undulab/scenes), so
# that `build/undulab run corn_snake` finds the scene the same way: a link to scenes/.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/undulab)
if(NOT EXISTS ${CMAKE_BINARY_DIR}/share/undulab/scenes)
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/scenes ${CMAKE_BINARY_DIR}/share/undulab/scenes SYMBOLIC)
endif()
install(DIRECTORY ${CMAKE_SOURCE_DIR}/scenes/ DESTINATION ${UL_SCENES_INSTALL_DIR})

# ---- pkg-config ------------------------------------------------------------------------------
# prefix from the .pc file's own place, so that `cmake --install --prefix P` (or moving
# the tree) needs no rewrite
file(RELATIVE_PATH _pc_up ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" _pc_up "${_pc_up}")
set(_pc_head "prefix=\${pcfiledir}/${_pc_up}
libdir=\${prefix}/${CMAKE_INSTALL_LIBDIR}
includedir=\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}
scenesdir=\${prefix}/${UL_SCENES_INSTALL_DIR}
moduledir=\${prefix}/${UL_PLUGIN_INSTALL_DIR}
")
set(_pc_dir ${CMAKE_BINARY_DIR}/pkgconfig)
file(WRITE ${_pc_dir}/undulab.pc "${_pc_head}
Name: undulab
Description: reduced models of lateral undulatory locomotion: core, engine registry, scenes, comparison, sweeps
Version: ${PROJECT_VERSION}
Libs: -L\${libdir}${_ul_pc_libs} -lm
Cflags: -I\${includedir}
")
set(_pc_files ${_pc_dir}/undulab.pc)
foreach(t IN LISTS _ul_libs)
  if(NOT t IN_LIST UL_PC_MAIN)
    string(REGEX REPLACE "^ul_" "" _name ${t})
    file(WRITE ${_pc_dir}/undulab-${_name}.pc "${_pc_head}
Name: undulab-${_name}
Description: undulab ${_name} library (ul_${_name})
Version: ${PROJECT_VERSION}
Requires: undulab = ${PROJECT_VERSION}
Libs: -L\${libdir} -lul_${_name}
Cflags: -I\${includedir}
")
    list(APPEND _pc_files ${_pc_dir}/undulab-${_name}.pc)
  endif()
endforeach()
install(FILES ${_pc_files} DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# ---- CMake package ---------------------------------------------------------------------------
set(UL_PACKAGE_COMPONENTS)
foreach(t IN LISTS _ul_libs)
  string(REGEX REPLACE "^ul_" "" _name ${t})
  list(APPEND UL_PACKAGE_COMPONENTS ${_name})
endforeach()
install(EXPORT undulabTargets NAMESPACE undulab:: DESTINATION ${UL_CMAKE_INSTALL_DIR}
        FILE undulabTargets.cmake)
configure_package_config_file(undulabConfig.cmake.in ${CMAKE_BINARY_DIR}/cmake/undulabConfig.cmake
  INSTALL_DESTINATION ${UL_CMAKE_INSTALL_DIR}
  PATH_VARS UL_SCENES_INSTALL_DIR UL_PLUGIN_INSTALL_DIR CMAKE_INSTALL_INCLUDEDIR)
# 0.x: a new minor version may change the API
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cmake/undulabConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cmake/undulabConfig.cmake
              ${CMAKE_BINARY_DIR}/cmake/undulabConfigVersion.cmake
        DESTINATION ${UL_CMAKE_INSTALL_DIR})

# ---- man page: generated from the help texts of the program just built ---------------------
set(UL_MAN_PAGE ${CMAKE_BINARY_DIR}/share/man/man1/undulab.1)
set(_man_deps undulab)
foreach(t undulab_render undulab_figure)
  if(TARGET ${t})
    list(APPEND _man_deps ${t})
  endif()
endforeach()
add_custom_command(OUTPUT ${UL_MAN_PAGE}
  COMMAND ${CMAKE_COMMAND} -DUNDULAB=$<TARGET_FILE:undulab> -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/undulab.1.in
          -DOUT=${UL_MAN_PAGE} -DVERSION=${PROJECT_VERSION}
          -DSCENES_INSTALL_DIR=${UL_SCENES_INSTALL_DIR} -DPLUGIN_INSTALL_DIR=${UL_PLUGIN_INSTALL_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/gen_man.cmake
  DEPENDS ${_man_deps} ${CMAKE_CURRENT_SOURCE_DIR}/undulab.1.in ${CMAKE_CURRENT_SOURCE_DIR}/gen_man.cmake
  COMMENT "Generating undulab.1 from the --help texts"
  VERBATIM)
add_custom_target(undulab_man ALL DEPENDS ${UL_MAN_PAGE})
install(FILES ${UL_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
set(UL_MAN_PAGE ${UL_MAN_PAGE} PARENT_SCOPE)
