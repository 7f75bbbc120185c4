# ul_sweep: parameter grids over any scene key, run on threads, written as CSV
# (header ul/sweep.h). Also defines two optional interface targets for the CLI:
#   ul_mpi     MPI (OpenMPI) for `mpirun -np K undulab sweep`, with -DUL_HAVE_MPI
#   ul_plplot  PLplot for `undulab figure`, with -DUL_HAVE_PLPLOT
find_package(Threads REQUIRED)

add_library(ul_sweep STATIC sweep.c)
target_include_directories(ul_sweep PUBLIC include PRIVATE .)
# strdup, strtok_r, sysconf
target_compile_definitions(ul_sweep PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(ul_sweep PUBLIC ul_scene ul_core PRIVATE ul_bullet Threads::Threads m)

find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  add_library(ul_mpi INTERFACE)
  target_link_libraries(ul_mpi INTERFACE MPI::MPI_C)
  target_compile_definitions(ul_mpi INTERFACE UL_HAVE_MPI)
  message(STATUS "undulab: MPI sweeps enabled (${MPI_C_LIBRARIES})")
else()
  message(STATUS "undulab: MPI not found; sweeps run on threads only")
endif()

pkg_check_modules(PLPLOT IMPORTED_TARGET plplot)
if(PLPLOT_FOUND)
  add_library(ul_plplot INTERFACE)
  target_link_libraries(ul_plplot INTERFACE PkgConfig::PLPLOT)
  target_compile_definitions(ul_plplot INTERFACE UL_HAVE_PLPLOT)
  message(STATUS "undulab: figures enabled (PLplot ${PLPLOT_VERSION})")
else()
  message(STATUS "undulab: PLplot not found; `undulab figure` is disabled")
endif()
