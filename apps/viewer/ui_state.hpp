#pragma once
/// @file ui_state.hpp
/// The panel's state, apart from the physics and the view: the legend's layout, the panel layout
/// (its width as the user dragged it, collapsed, keep in view), the mesh drawing options, the file
/// fields and the requests the panel leaves for main.cpp. Plain data, no GL or ImGui.

#include <algorithm>
#include <string>

namespace softmanip::viewer {

/// The legend's vertical layout (window units from the legend's top): the heading's two lines
/// above the color bar [bar_top, bar_bottom], under it the "max"/"at rest" line and the inverted
/// swatch, then `rows` rows (cable, cavity, fixed) from rows_top, each kLegendRow fonts apart,
/// ending at `end`. The bar spans the middle 60% of a tall legend and shrinks in a short one, so
/// the rows stay inside `height` (an 800 × 500 window included) as long as a bar of 2 fonts fits.
struct LegendLayout {
  double bar_top = 0.0, bar_bottom = 0.0, rows_top = 0.0, end = 0.0;
};
inline constexpr double kLegendRow = 1.6; ///< row pitch under the bar, in fonts
inline LegendLayout legend_layout(double height, double font, int rows) {
  const double head = 3.6 * font, below_bar = 4.0 * font, pad = 0.4 * font;
  const double rows_h = kLegendRow * font * rows;
  LegendLayout l;
  l.bar_top = std::max(0.2 * height, head);
  l.bar_bottom = std::max(l.bar_top + 2.0 * font, std::min(0.8 * height, height - pad - rows_h - below_bar));
  l.rows_top = l.bar_bottom + below_bar;
  l.end = l.rows_top + rows_h;
  return l;
}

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
  std::string result_path = "softmanip-result.json"; ///< Session::save_result: the format by its extension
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
