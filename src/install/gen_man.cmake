# gen_man.cmake: writes the man page undulab.1 from the help texts of the program just
# built (`undulab --help` and `undulab COMMAND --help` for every command it lists), into
# the fixed sections of undulab.1.in. Run by the build (src/install/CMakeLists.txt):
#   cmake -DUNDULAB=build/undulab -DTEMPLATE=undulab.1.in -DOUT=undulab.1 -DVERSION=0.1.0
#         -DSCENES_INSTALL_DIR=share/undulab/scenes -DPLUGIN_INSTALL_DIR=lib/undulab
#         -P gen_man.cmake
# The help texts name the scenes directory the program found (the build tree's); the
# page names the installed one instead.
cmake_minimum_required(VERSION 3.20)
foreach(v UNDULAB TEMPLATE OUT VERSION SCENES_INSTALL_DIR PLUGIN_INSTALL_DIR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "gen_man.cmake: -D${v}=... missing")
  endif()
endforeach()

# the program's leak checker (ASan builds) has nothing to say about a help text
set(ENV{ASAN_OPTIONS} "detect_leaks=0")
unset(ENV{UL_SCENE_PATH})
unset(ENV{UL_MODULE_PATH})

function(ul_help var)
  execute_process(COMMAND ${UNDULAB} ${ARGN} OUTPUT_VARIABLE out ERROR_VARIABLE err
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "gen_man.cmake: `undulab ${ARGN}` failed (${rc}): ${err}")
  endif()
  set(${var} "${out}" PARENT_SCOPE)
endfunction()

# the scenes directory the build tree's program reports (first line after "shipped scene in")
ul_help(run_help run --help)
string(REGEX MATCH "shipped scene in\n([^\n]*):\n" _m "${run_help}")
set(found_scenes "${CMAKE_MATCH_1}")

# text -> roff lines shown as they are (in an .EX block)
function(ul_roff var text)
  if(found_scenes)
    string(REPLACE "${found_scenes}" "PREFIX/${SCENES_INSTALL_DIR}" text "${text}")
  endif()
  string(REPLACE "\\" "\\e" text "${text}")
  string(REPLACE "-" "\\-" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  string(REGEX REPLACE "\n$" "" text "${text}")
  set(${var} "${text}" PARENT_SCOPE)
endfunction()

ul_help(main_help --help)
ul_roff(MAIN_HELP "${main_help}")

# the commands: the lines "  NAME  summary" after "commands:"
string(REGEX MATCH "commands:\n(  [^\n]+\n)+" _block "${main_help}")
string(REGEX MATCHALL "  [a-z][a-z0-9_-]* +[^\n]*" _lines "${_block}")
set(COMMANDS "")
foreach(line IN LISTS _lines)
  string(REGEX REPLACE "^  ([a-z][a-z0-9_-]*) +(.*)$" "\\1" name "${line}")
  string(REGEX REPLACE "^  ([a-z][a-z0-9_-]*) +(.*)$" "\\2" summary "${line}")
  ul_help(text ${name} --help)
  ul_roff(text "${text}")
  ul_roff(summary "${summary}")
  string(APPEND COMMANDS ".SS \"undulab ${name}\"\n${summary}.\n.PP\n.EX\n${text}\n.EE\n")
endforeach()
if(COMMANDS STREQUAL "")
  message(FATAL_ERROR "gen_man.cmake: no commands found in `undulab --help`")
endif()

file(READ ${TEMPLATE} page)
string(REPLACE "@VERSION@" "${VERSION}" page "${page}")
string(REPLACE "@SCENES_INSTALL_DIR@" "${SCENES_INSTALL_DIR}" page "${page}")
string(REPLACE "@PLUGIN_INSTALL_DIR@" "${PLUGIN_INSTALL_DIR}" page "${page}")
string(REPLACE "@MAIN_HELP@" "${MAIN_HELP}" page "${page}")
string(REPLACE "@COMMANDS@" "${COMMANDS}" page "${page}")
file(WRITE ${OUT}.tmp "${page}")
file(RENAME ${OUT}.tmp ${OUT})
