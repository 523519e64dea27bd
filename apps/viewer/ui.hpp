#pragma once
/// @file ui.hpp
/// The Dear ImGui side of the viewer: fonts and style scaled by the content scale, the control
/// panel, the energy legend, the status line, and the scene overlays (pins, handles as arrows,
/// features, targets) drawn into ImGui's background draw list in window coordinates.

#include "app_state.hpp"
#include "gl_renderer.hpp"

#include <string>

namespace softmanip::viewer {

struct UiState {
  std::string scene_path; ///< the Load field
  std::string save_path = "softmanip-scene.json";
  std::string screenshot_path = "softmanip-screenshot.png";
  MeshDrawOptions mesh;
  bool draw_pins = true;
  bool draw_features = true;
  bool draw_actuators = true; ///< cables and cavities with their tension / pressure labels
  bool draw_regions = true;   ///< outlines of the material regions ("materials"), when there are any
  std::string message; ///< last file operation's result
  bool message_is_error = false;
  double frame_ms = 0.0;             ///< smoothed frame time
  double solver_ms = 0.0;            ///< smoothed solver time
  bool screenshot_requested = false; ///< main.cpp saves one at the end of this frame
  bool quit_requested = false;
};

/// (Re)builds the font atlas and the style for a content scale and framebuffer/window ratio:
/// fonts are rasterized at content_scale × their size in framebuffer pixels and displayed at
/// 1 / ratio, so text has the same physical size on Retina (ratio 2) and on a 2× X11 desktop
/// (ratio 1). Call before ImGui_ImplOpenGL3_NewFrame (which uploads the atlas if needed).
void setup_fonts_and_style(float content_scale, float framebuffer_per_window);

/// Builds this frame's panel, legend, status line and overlays. Actions change `app` directly;
/// screenshot and quit requests are left in `ui` for main.cpp.
void draw_ui(AppState& app, UiState& ui);

} // namespace softmanip::viewer
