#pragma once
/// @file render.hpp
/// Anti-aliased pictures (Cairo, no GUI): the deformed mesh colored by energy density with a color
/// bar, edges, pins, handles as arrows (fixed ones as gray clamps), cables and cavities with their
/// tension / pressure, features and targets; and convergence plots.

#include "softmanip/model.hpp"
#include "softmanip/scene.hpp"

#include <string>
#include <vector>

namespace softmanip {

/// Picture conventions shared by the Cairo renderer and the interactive viewer, so both show a
/// scene alike: empty space around the fitted content as a fraction of its larger extent (every
/// side), and the handle arrow's length as a fraction of the rest mesh's larger extent.
inline constexpr double kViewMargin = 0.08;
inline constexpr double kArrowLengthFraction = 0.15;

/// The body's weight Σ m_i |g| under gravity g, the force scale of the pictures (cable widths) and
/// of the viewer's actuator sliders; 10 × the mass when g = 0 (the default |g|), so it is never 0
/// for a body with mass.
inline double body_weight(const Model& model, const Eigen::Vector2d& gravity) {
  const double g = gravity.norm();
  return model.mass.sum() * (g > 0.0 ? g : 10.0);
}

struct RenderOptions {
  int width = 1200;          ///< pixels (PNG) or points (SVG)
  int height = 700;
  bool color_by_energy = true;
  bool draw_edges = true;
  bool draw_pins = true;
  bool draw_handles = true;
  bool draw_features = true; ///< features green, targets red, with correspondence lines
  bool draw_actuators = true; ///< cables (polyline, "T = …") and cavities (translucent loop, "p = …")
  std::string title;         ///< drawn top-left when non-empty
};

/// Draws the scene at configuration x under controls u to `path`; the format follows the extension
/// (.png or .svg). Throws InputError("--output", …) for another extension or an unwritable path.
void render_scene(const Scene& scene, const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                  const std::string& path, const RenderOptions& options = {});

/// One series of a convergence plot.
struct PlotSeries {
  std::string label;
  std::vector<double> values; ///< one value per iteration (> 0 for the log axis)
};

/// Plots series against iteration index on a logarithmic y axis (PNG or SVG by extension).
void plot_convergence(const std::vector<PlotSeries>& series, const std::string& path, const std::string& title,
                      const std::string& y_label = "objective O");

} // namespace softmanip
