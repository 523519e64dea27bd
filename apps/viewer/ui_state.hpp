#pragma once
/// @file ui_state.hpp
/// The panel's state, apart from the physics and the view: the panel layout (its width as the
/// user dragged it, collapsed, keep in view), the mesh drawing options, the file fields and the
/// requests the panel leaves for main.cpp. Plain data, no GL or ImGui.

#include <string>

namespace softmanip::viewer {

/// The control panel's layout. View turns it into the screen areas (View::scene_rect_window).
struct PanelLayout {
  double width = -1.0;     ///< logical pixels as dragged; < 0: the default width
  bool collapsed = false;  ///< a title bar only: the scene gets the whole width
  bool keep_in_view = true; ///< the view follows the content (View::follow_content)
};

struct MeshDrawOptions {
  bool color_by_energy = true; ///< viridis over [0, max Ψ] (render.cpp's convention); plain fill otherwise
  bool edges = true;           ///< drawn while the mean edge is at least edge_min_pixels long on screen
  double edge_min_pixels = 4.0; ///< logical pixels; denser edges would hide the colors (0: always)
  bool operator==(const MeshDrawOptions&) const = default;
};

struct UiState {
  std::string scene_path; ///< the Load field
  std::string save_path = "softmanip-scene.json";
  std::string screenshot_path = "softmanip-screenshot.png";
  std::string result_path = "softmanip-result.json"; ///< AppState::save_result: the format by its extension
  MeshDrawOptions mesh;
  bool draw_pins = true;
  bool draw_features = true;
  bool draw_actuators = true; ///< the actuators with their control labels (each kind in its draw style)
  bool draw_regions = true;   ///< outlines of the material regions ("materials"), when there are any
  std::string message; ///< last file operation's result
  bool message_is_error = false;
  double frame_ms = 0.0;             ///< smoothed frame time
  double solver_ms = 0.0;            ///< smoothed solver time
  bool screenshot_requested = false; ///< main.cpp saves one at the end of this frame
  bool quit_requested = false;
};

} // namespace softmanip::viewer
