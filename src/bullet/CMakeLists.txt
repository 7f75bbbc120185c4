# The Bullet btMultiBody twin (C header ul/bullet.h, C++17 inside).
#   bullet_engine.c  its descriptor in the engine registry (plain C, no Bullet header):
#                    compiled into ul_engine, so that [bullet] keys are checked and the
#                    engine listed without loading Bullet
#   ul_bullet        the twin itself: a shared module libul_bullet.so.0 (SONAME), opened
#                    by the registry when the twin runs and linked directly by its tests.
#                    Without Bullet (UL_WITH_BULLET=OFF or no bullet-float64.pc) it is a
#                    static stub whose functions fail with "built without Bullet: ..." and
#                    the descriptor says why the engine is missing.
set(UL_BULLET_FOUND OFF)
set(_ul_bullet_why "configured with UL_WITH_BULLET=OFF")
if(UL_WITH_BULLET)
  # Debian ships two builds; only bullet-float64.pc carries -DBT_USE_DOUBLE_PRECISION
  # and the -float64 libraries (float headers with float64 libraries link and then crash).
  pkg_check_modules(BULLET IMPORTED_TARGET bullet-float64)
  if(BULLET_FOUND)
    set(UL_BULLET_FOUND ON)
  else()
    set(_ul_bullet_why "pkg-config found no bullet-float64 when undulab was configured")
    message(STATUS "undulab: bullet-float64 not found; the Bullet twin is disabled")
  endif()
endif()
set(UL_BULLET_FOUND ${UL_BULLET_FOUND} PARENT_SCOPE)

target_sources(ul_engine PRIVATE bullet_engine.c)
target_include_directories(ul_engine PRIVATE include)

if(UL_BULLET_FOUND)
  add_library(ul_bullet SHARED bullet_twin.cpp twin_rows.cpp bullet_levels.c bullet_module.c)
  set_target_properties(ul_bullet PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
  target_link_libraries(ul_bullet PUBLIC ul_core PRIVATE PkgConfig::BULLET)
  # ul/engine.h (uleInfo) for the registry's entry point; the registry is not linked in
  target_include_directories(ul_bullet PRIVATE $<TARGET_PROPERTY:ul_engine,INTERFACE_INCLUDE_DIRECTORIES>)
  # any static library linked in stays private to the module (core is shared: one copy)
  target_link_options(ul_bullet PRIVATE "LINKER:--exclude-libs,ALL")
  target_compile_features(ul_bullet PRIVATE cxx_std_17)
  target_compile_definitions(ul_engine PRIVATE "ULB_MODULE=\"$<TARGET_SONAME_FILE_NAME:ul_bullet>\"")
  set_property(GLOBAL APPEND PROPERTY UL_MODULES ul_bullet)
  message(STATUS "undulab: Bullet twin enabled (Bullet ${BULLET_VERSION}, double precision)")
else()
  add_library(ul_bullet STATIC bullet_missing.c)
  target_link_libraries(ul_bullet PUBLIC ul_core)
  target_compile_definitions(ul_bullet PRIVATE "ULB_MISSING_REASON=\"${_ul_bullet_why}\"")
  target_compile_definitions(ul_engine PRIVATE "ULB_MISSING_REASON=\"${_ul_bullet_why}\"")
endif()
target_include_directories(ul_bullet PUBLIC include PRIVATE .)
