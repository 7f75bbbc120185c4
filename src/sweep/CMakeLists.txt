# ul_sweep: parameter grids over any scene key, run on threads, written as CSV
# (header ul/sweep.h). Engines are run through the registry (ul_engine): the library
# links none of them.
#   ul_mpi        the MPI transport of `mpirun -np K undulab sweep` (ul/sweep_mpi.h), a
#                 module opened by the sweep command only under a launcher
find_package(Threads REQUIRED)

add_library(ul_sweep SHARED sweep.c)
target_include_directories(ul_sweep PUBLIC include PRIVATE .)
# strdup, strtok_r, sysconf
target_compile_definitions(ul_sweep PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(ul_sweep PUBLIC ul_scene ul_engine ul_core PRIVATE Threads::Threads m)
ul_use_outfile(ul_sweep)
ul_use_text(ul_sweep)

set(UL_HAVE_MPI OFF)
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  add_library(ul_mpi MODULE sweep_mpi.c)
  target_include_directories(ul_mpi PRIVATE include)
  target_link_libraries(ul_mpi PRIVATE MPI::MPI_C)
  set(UL_HAVE_MPI ON)
  message(STATUS "undulab: MPI sweeps enabled (${MPI_C_LIBRARIES})")
else()
  message(STATUS "undulab: MPI not found; sweeps run on threads only")
endif()
set(UL_HAVE_MPI ${UL_HAVE_MPI} PARENT_SCOPE)
