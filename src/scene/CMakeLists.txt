# ul_scene: INI scene files -> ulsScene (libinih does the INI syntax).
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

add_library(ul_scene STATIC
  scene.c)
target_include_directories(ul_scene PUBLIC include PRIVATE .)
target_link_libraries(ul_scene PUBLIC ul_core PRIVATE PkgConfig::INIH)
