# softmanip-viewer: GLFW + Dear ImGui (GLFW and OpenGL3 backends compiled from Debian's sources)
# + OpenGL 3.3 core through libepoxy. GUI libraries stay in these targets: the core library
# softmanip is GUI-free. Skips itself (with a message) when a dependency is missing.

find_package(glfw3 3.3 QUIET)
find_package(CLI11 QUIET)
pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
# Debian's libimgui-dev ships the backends as example sources (dpkg -L libimgui-dev).
find_path(SOFTMANIP_IMGUI_BACKENDS_DIR imgui_impl_glfw.cpp
  PATHS /usr/share/doc/libimgui-dev/examples/backends /usr/share/imgui/backends /usr/src/imgui/backends
  NO_DEFAULT_PATH)

set(_missing "")
if(NOT glfw3_FOUND)
  list(APPEND _missing "GLFW 3.3 (libglfw3-dev)")
endif()
if(NOT EPOXY_FOUND)
  list(APPEND _missing "libepoxy (libepoxy-dev)")
endif()
if(NOT IMGUI_FOUND)
  list(APPEND _missing "Dear ImGui (libimgui-dev)")
endif()
if(NOT CLI11_FOUND)
  list(APPEND _missing "CLI11 (libcli11-dev)")
endif()
if(_missing)
  string(JOIN ", " _missing_text ${_missing})
  message(STATUS "softmanip-viewer: skipped, missing ${_missing_text} (scripts/setup.sh installs them)")
  return()
endif()

# The session, view, benchmark driver and their App: no GL, GLFW or ImGui, so tests/gui/test_viewer_logic.cpp links it alone.
add_library(softmanip_viewer_logic STATIC session.cpp view.cpp benchmark.cpp app.cpp)
# Only the library's public headers (include/softmanip): no src/ include path.
target_include_directories(softmanip_viewer_logic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(softmanip_viewer_logic PUBLIC softmanip::softmanip)
softmanip_warnings(softmanip_viewer_logic)
softmanip_third_party_maybe_uninitialized(softmanip_viewer_logic) # <regex>

# Dear ImGui's GLFW and OpenGL3 backends, from Debian's sources. The OpenGL3 backend gets its GL
# declarations from libepoxy (instead of its bundled loader). Without the sources, the prebuilt
# backends inside Debian's libimgui.a are used.
set(_backend_sources "")
if(SOFTMANIP_IMGUI_BACKENDS_DIR)
  set(_backend_sources
    ${SOFTMANIP_IMGUI_BACKENDS_DIR}/imgui_impl_glfw.cpp
    ${SOFTMANIP_IMGUI_BACKENDS_DIR}/imgui_impl_opengl3.cpp)
  set_source_files_properties(${SOFTMANIP_IMGUI_BACKENDS_DIR}/imgui_impl_opengl3.cpp PROPERTIES
    COMPILE_DEFINITIONS IMGUI_IMPL_OPENGL_LOADER_CUSTOM
    COMPILE_OPTIONS "-include;epoxy/gl.h")
  message(STATUS "softmanip-viewer: ImGui backends from ${SOFTMANIP_IMGUI_BACKENDS_DIR}")
else()
  message(STATUS "softmanip-viewer: ImGui backend sources not found; using the prebuilt ones in libimgui.a")
endif()

add_executable(softmanip_viewer main.cpp gl_renderer.cpp ui.cpp ${_backend_sources})
set_target_properties(softmanip_viewer PROPERTIES OUTPUT_NAME softmanip-viewer)
# The backend sources include "imgui_impl_glfw.h" and friends from Debian's <imgui/backends/>.
target_include_directories(softmanip_viewer SYSTEM PRIVATE ${IMGUI_INCLUDEDIR}/backends) # third-party headers
target_link_libraries(softmanip_viewer PRIVATE
  softmanip_viewer_logic softmanip::app_solver glfw PkgConfig::EPOXY PkgConfig::IMGUI PkgConfig::CAIRO CLI11::CLI11)
softmanip_warnings(softmanip_viewer)
