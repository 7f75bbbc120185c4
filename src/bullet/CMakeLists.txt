# ul_bullet: the Bullet btMultiBody twin (C header, C++17 inside). The target always
# exists: without Bullet (UL_WITH_BULLET=OFF or no bullet-float64.pc) it is a C
# fallback whose functions fail with "built without Bullet: ...".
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

if(UL_BULLET_FOUND)
  add_library(ul_bullet STATIC bullet_twin.cpp)
  target_link_libraries(ul_bullet PUBLIC ul_core PRIVATE PkgConfig::BULLET)
  target_compile_features(ul_bullet PRIVATE cxx_std_17)
  message(STATUS "undulab: Bullet twin enabled (Bullet ${BULLET_VERSION}, double precision)")
else()
  add_library(ul_bullet STATIC bullet_missing.c)
  target_link_libraries(ul_bullet PUBLIC ul_core)
  target_compile_definitions(ul_bullet PRIVATE "ULB_MISSING_REASON=\"${_ul_bullet_why}\"")
endif()
target_include_directories(ul_bullet PUBLIC include PRIVATE .)
