# ul_scene: INI scene files -> ulsScene (libinih does the INI syntax). Engine sections
# are checked against the engine registry's key tables (ul_engine).
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

add_library(ul_scene SHARED
  scene.c
  scene_engines.c
  scene_find.c)
target_include_directories(ul_scene PUBLIC include PRIVATE .)
target_link_libraries(ul_scene PUBLIC ul_engine ul_core PRIVATE PkgConfig::INIH ${CMAKE_DL_LIBS})
# shipped scenes relative to the library (scene_find.c)
target_compile_definitions(ul_scene PRIVATE "UL_REL_LIB_TO_SCENES=\"${UL_REL_LIB_TO_SCENES}\"")
