# ctest suite: one folder per module, each filled by its owner. A folder joins the
# build as soon as it has a CMakeLists.txt.
#
# ul_test_support: the shared header tests/ul_test.h and the data paths, for every
# test executable:  target_link_libraries(test_xxx PRIVATE ul_test_support ...)
#   UL_SCENES_DIR     scenes/ of the source tree
#   UL_TEST_DATA_DIR  tests/data/ of the source tree
add_library(ul_test_support INTERFACE)
target_include_directories(ul_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ul_test_support INTERFACE
  UL_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes"
  UL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

foreach(dir core continuum scene engine cli bullet mujoco render compare sweep optimize figure python install docs
    hardening)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
