# The MuJoCo engine (C header ul/mujoco.h, C11 inside, MuJoCo 2.2.2 from libmujoco-dev).
#   mujoco_engine.c  its descriptor in the engine registry (plain C, no MuJoCo header):
#                    compiled into ul_engine, so that [mujoco] keys are checked and the
#                    engine listed without loading MuJoCo
#   ul_mujoco        the engine itself: a shared module libul_mujoco.so.0 (SONAME), opened
#                    by the registry when the engine runs and linked directly by its tests.
#                    Without MuJoCo (UL_WITH_MUJOCO=OFF or no mujoco CMake package) it is a
#                    static stub whose functions fail with "built without MuJoCo: ..." and
#                    the descriptor says why the engine is missing.
option(UL_WITH_MUJOCO "Build the MuJoCo engine (needs libmujoco-dev, MuJoCo 2.2.2)" ON)
set(UL_MUJOCO_FOUND OFF)
set(_ul_mujoco_why "configured with UL_WITH_MUJOCO=OFF")
if(UL_WITH_MUJOCO)
  # Debian's package: /usr/lib/<triplet>/cmake/mujoco, target mujoco::mujoco (no pkg-config)
  find_package(mujoco 2.2 QUIET)
  if(mujoco_FOUND AND TARGET mujoco::mujoco)
    set(UL_MUJOCO_FOUND ON)
  else()
    set(_ul_mujoco_why "CMake found no mujoco package (libmujoco-dev) when undulab was configured")
    message(STATUS "undulab: MuJoCo not found; the MuJoCo engine is disabled")
  endif()
endif()
set(UL_MUJOCO_FOUND ${UL_MUJOCO_FOUND} PARENT_SCOPE)

target_sources(ul_engine PRIVATE mujoco_engine.c)
target_include_directories(ul_engine PRIVATE include)

if(UL_MUJOCO_FOUND)
  add_library(ul_mujoco SHARED mujoco_twin.c mujoco_module.c)
  set_target_properties(ul_mujoco PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
  find_package(Threads REQUIRED)
  target_link_libraries(ul_mujoco PUBLIC ul_core PRIVATE mujoco::mujoco Threads::Threads m)
  # ul/engine.h (uleInfo) for the registry's entry point; the registry is not linked in
  target_include_directories(ul_mujoco PRIVATE $<TARGET_PROPERTY:ul_engine,INTERFACE_INCLUDE_DIRECTORIES>)
  # the static libraries linked in (core) stay private to the module
  target_link_options(ul_mujoco PRIVATE "LINKER:--exclude-libs,ALL")
  target_compile_definitions(ul_engine PRIVATE "ULM_MODULE=\"$<TARGET_SONAME_FILE_NAME:ul_mujoco>\"")
  set_property(GLOBAL APPEND PROPERTY UL_MODULES ul_mujoco)
  message(STATUS "undulab: MuJoCo engine enabled (MuJoCo ${mujoco_VERSION})")
else()
  add_library(ul_mujoco STATIC mujoco_missing.c)
  target_link_libraries(ul_mujoco PUBLIC ul_core)
  target_compile_definitions(ul_mujoco PRIVATE "ULM_MISSING_REASON=\"${_ul_mujoco_why}\"")
  target_compile_definitions(ul_engine PRIVATE "ULM_MISSING_REASON=\"${_ul_mujoco_why}\"")
endif()
target_include_directories(ul_mujoco PUBLIC include PRIVATE .)
