# ul_figure: the paper's figures from sweeps (presets, panel sweeps, PLplot drawing),
# header ul/figure.h. A shared library (libul_figure.so.0) used by the figure command
# module: PLplot and Cairo load only when a figure is drawn. Without PLplot the
# library is built all the same and ulf_plot says so.
add_library(ul_figure SHARED figure.c curve.c caption.c meta.c plot.c)
set_target_properties(ul_figure PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(ul_figure PUBLIC include PRIVATE .)
target_compile_definitions(ul_figure PRIVATE _POSIX_C_SOURCE=200809L
  UL_VERSION="${PROJECT_VERSION}")
target_link_libraries(ul_figure PUBLIC ul_sweep ul_scene ul_engine ul_core PRIVATE m)
ul_use_outfile(ul_figure)
target_link_options(ul_figure PRIVATE "LINKER:--exclude-libs,ALL")
pkg_check_modules(PLPLOT IMPORTED_TARGET plplot)
if(PLPLOT_FOUND)
  target_link_libraries(ul_figure PRIVATE PkgConfig::PLPLOT)
  target_compile_definitions(ul_figure PRIVATE UL_HAVE_PLPLOT)
  message(STATUS "undulab: figures enabled (PLplot ${PLPLOT_VERSION})")
else()
  message(STATUS "undulab: PLplot not found; `undulab figure` draws nothing (says so)")
endif()
