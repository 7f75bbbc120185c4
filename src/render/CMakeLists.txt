# ul_render: off-screen drawing (OSMesa), text (FreeType, fontconfig), PNG files
# (libpng), MP4 video (FFmpeg). Each back end is optional: a missing one (or
# UL_WITH_RENDER=OFF) leaves the library in place with the affected calls returning
# UL_ERR_BACKEND, so the rest of undulab builds and `undulab render` says what is
# missing. The font itself is Debian's fonts-dejavu-core, found at run time. A shared
# library (libul_render.so.0), used by the render command module: OSMesa/LLVM, FreeType
# and FFmpeg load only for `undulab render`.
add_library(ul_render SHARED
  view.c
  hud.c
  font.c
  context.c
  draw.c
  overlay.c
  png_io.c
  png_pool.c
  video.c
  bench.c)
set_target_properties(ul_render PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0)
# any static library linked in stays private to the library (core is shared: one copy)
target_link_options(ul_render PRIVATE "LINKER:--exclude-libs,ALL")
target_include_directories(ul_render PUBLIC include PRIVATE .)
target_compile_definitions(ul_render PRIVATE _XOPEN_SOURCE=700)
find_package(Threads REQUIRED)
target_link_libraries(ul_render PUBLIC ul_core PRIVATE Threads::Threads m)
ul_use_outfile(ul_render)

set(UL_RENDER_GL OFF)
set(UL_RENDER_TEXT OFF)
set(UL_RENDER_PNG OFF)
set(UL_RENDER_VIDEO OFF)
if(UL_WITH_RENDER)
  # OSMesa exports the gl* entry points itself: link only -lOSMesa.
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
  if(OSMESA_FOUND)
    target_compile_definitions(ul_render PRIVATE UL_RENDER_HAVE_OSMESA GL_GLEXT_PROTOTYPES)
    target_link_libraries(ul_render PRIVATE PkgConfig::OSMESA)
    set(UL_RENDER_GL ON)
  else()
    message(WARNING "ul_render: OSMesa (libosmesa6-dev) not found: rendering disabled")
  endif()
  # Text: FreeType rasterises the glyphs; fontconfig (optional) finds DejaVu Sans
  # where Debian's fixed path does not hold it.
  pkg_check_modules(FREETYPE IMPORTED_TARGET freetype2)
  if(FREETYPE_FOUND)
    target_compile_definitions(ul_render PRIVATE UL_RENDER_HAVE_FREETYPE)
    target_link_libraries(ul_render PRIVATE PkgConfig::FREETYPE)
    set(UL_RENDER_TEXT ON)
    pkg_check_modules(FONTCONFIG IMPORTED_TARGET fontconfig)
    if(FONTCONFIG_FOUND)
      target_compile_definitions(ul_render PRIVATE UL_RENDER_HAVE_FONTCONFIG)
      target_link_libraries(ul_render PRIVATE PkgConfig::FONTCONFIG)
    endif()
  else()
    message(WARNING "ul_render: FreeType (libfreetype-dev) not found: pictures with text disabled")
  endif()
  find_package(PNG)
  if(PNG_FOUND)
    target_compile_definitions(ul_render PRIVATE UL_RENDER_HAVE_PNG)
    target_link_libraries(ul_render PRIVATE PNG::PNG)
    set(UL_RENDER_PNG ON)
  else()
    message(WARNING "ul_render: libpng not found: PNG output disabled")
  endif()
  # UL_RENDER_WITH_VIDEO=OFF builds without FFmpeg even where it is installed
  # (to exercise the frames-instead-of-video fallback).
  option(UL_RENDER_WITH_VIDEO "Video output through the FFmpeg libraries" ON)
  if(UL_RENDER_WITH_VIDEO)
    pkg_check_modules(FFMPEG IMPORTED_TARGET libavformat libavcodec libavutil)
  endif()
  if(UL_RENDER_WITH_VIDEO AND FFMPEG_FOUND)
    target_compile_definitions(ul_render PRIVATE UL_RENDER_HAVE_FFMPEG)
    target_link_libraries(ul_render PRIVATE PkgConfig::FFMPEG)
    set(UL_RENDER_VIDEO ON)
  elseif(UL_RENDER_WITH_VIDEO)
    message(WARNING "ul_render: FFmpeg libraries not found: `undulab render --video` will write frames instead")
  else()
    message(STATUS "ul_render: UL_RENDER_WITH_VIDEO=OFF: `undulab render --video` will write frames instead")
  endif()
else()
  message(STATUS "ul_render: UL_WITH_RENDER=OFF: rendering disabled")
endif()
message(STATUS "ul_render: OpenGL (OSMesa) ${UL_RENDER_GL}, text (FreeType) ${UL_RENDER_TEXT}, PNG ${UL_RENDER_PNG}, video (FFmpeg) ${UL_RENDER_VIDEO}")
# Visible to tests/render, which skips (exit 77) what is not built.
set(UL_RENDER_GL ${UL_RENDER_GL} PARENT_SCOPE)
set(UL_RENDER_TEXT ${UL_RENDER_TEXT} PARENT_SCOPE)
set(UL_RENDER_PNG ${UL_RENDER_PNG} PARENT_SCOPE)
set(UL_RENDER_VIDEO ${UL_RENDER_VIDEO} PARENT_SCOPE)
