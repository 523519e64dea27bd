#pragma once
/// @file render/render.hpp
/// Anti-aliased pictures (Cairo, no GUI; PNG, SVG or PDF): the deformed mesh colored by energy
/// density with a color bar (robust default range, percentiles or values, linear or log), edges,
/// pins, handles as arrows (fixed ones as gray clamps), loads as arrows, cables and cavities with
/// their tension / pressure, features and targets, a legend, optional axes, scale bar and rest
/// shape; and convergence plots.

#include "softmanip/core/model.hpp"
#include "softmanip/core/scene.hpp"

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace softmanip {

/// Picture conventions shared by the Cairo renderer and the interactive viewer, so both show a
/// scene alike: empty space around the fitted content as a fraction of its larger extent (every
/// side), and the handle arrow's length as a fraction of the larger extent of what is shown (the
/// viewer: of the rest mesh, so a dragged arrow keeps its length; the pictures: of the drawn
/// content, so arrows stay visible however far the body moved or stretched).
inline constexpr double kViewMargin = 0.08;
inline constexpr double kArrowLengthFraction = 0.15;
/// The longest load arrow in the pictures, as a fraction of the drawn content's larger extent
/// (the others scale with |f|).
inline constexpr double kLoadArrowFraction = 0.12;

/// The pictures' styles, for other front ends that draw the same things (the Python module's
/// matplotlib plot reads them, so its colors cannot drift from the pictures').
struct RenderStyle {
  /// Named RGB colors in [0, 1]: "cable", "cavity", "handle", "fixed_handle", "pin", "feature",
  /// "feature_outline", "target", "correspondence", "load", "rest_shape", "text", "inverted".
  std::vector<std::pair<std::string, std::array<double, 3>>> colors;
  double cavity_fill_alpha = 0.0; ///< a cavity's fill: its outline color at this opacity
  /// A cable's "T = …" tag sits this far above the middle (by arc length) of its polyline, in
  /// points of a 1200 × 700 picture; a cavity's "p = …" at the centroid of its loop. Tags are white
  /// boxes outlined in the actuator's color, the text in label_shade × that color.
  double cable_label_offset = 0.0;
  double label_shade = 0.0;
};
RenderStyle render_style();

/// How energy densities Ψ map onto the colormap.
struct ColorScale {
  enum class Mode {
    automatic,   ///< [0, 98th percentile of Ψ] (log: [2nd, 98th] percentile of the positive Ψ)
    values,      ///< [lo, hi] as given
    percentiles, ///< [lo-th, hi-th] percentile of Ψ (lo, hi in [0, 100])
  };
  Mode mode = Mode::automatic;
  double lo = 0.0, hi = 0.0;
  /// Color by log10 Ψ (ticks at decades). A signed field (some values below −round-off, e.g. a
  /// stress component), or a values range LO < 0 < HI, gets the symmetric log of EnergyColorRange
  /// instead, so compression is not painted as the bottom color.
  bool log = false;
};

/// Parses the text of `--range`: "LO,HI" (values, LO < HI) or "pLO,pHI" (percentiles such as
/// "p2,p98", 0 ≤ LO < HI ≤ 100); "auto" or "" gives the automatic range. With log, values must be
/// positive, or LO < 0 < HI (a symmetric log). Throws InputError("--range", …).
ColorScale parse_color_range(const std::string& text, bool log = false);

/// The color range of one picture, from the triangles' Ψ (render_scene and the viewer's legend).
struct EnergyColorRange {
  double lo = 0.0, hi = 1.0; ///< Ψ at the bottom and the top of the colormap
  bool log = false;
  /// A symmetric log for a signed field under log (lo < 0 < hi, a diverging colormap, 0 at its
  /// middle): g(v) = sign(v) log10(1 + |v|/c), and v sits at 1/2 − g(v)/(2 g(lo)) below 0 and at
  /// 1/2 + g(v)/(2 g(hi)) above, so equal |v| get equally strong colors on the two sides when the
  /// range is symmetric (the automatic and percentile ranges are: [−M, M] with M the larger |end|).
  /// Linear within |v| ≲ c, logarithmic beyond.
  bool symlog = false;
  /// The symmetric log's linear threshold c (0 otherwise): the 2nd percentile of the |v| above
  /// round-off, at least 10⁻³ of max(|lo|, |hi|) (each side spans at most about three decades) and
  /// at most a tenth of it.
  double linear_threshold = 0.0;
  bool at_rest = false;      ///< every finite Ψ is round-off (≤ 1e-9 max(μ, κ, 1)): drawn as 0, the bar says "at rest"
  double max = 0.0;          ///< the largest finite Ψ
  double min = 0.0;          ///< the smallest finite Ψ (named under the bar when clipped_low)
  bool clipped_high = false; ///< some Ψ lie above hi (drawn in the top color)
  bool clipped_low = false;  ///< some Ψ lie below lo (drawn in the bottom color)
  bool any_inverted = false; ///< some Ψ are not finite (inverted triangles, drawn magenta)
  /// Where Ψ sits on the colormap, in [0, 1] (clamped; 0 at rest).
  double fraction(double psi) const;
  /// The value at colormap position t ∈ [0, 1]: the inverse of fraction inside the range.
  double value_at(double t) const;
};

/// The values the color bar labels: nice values (linear), decades (log), or 0 and ±10^k on both
/// sides (symmetric log; the range's ends where a side holds no decade); {0} at rest.
std::vector<double> color_bar_ticks(const EnergyColorRange& range);

/// The color range of the finite Ψ under `scale`. A few highly strained triangles (a pinned corner,
/// a hole's rim) no longer set the range alone: by default the top is the 98th percentile.
EnergyColorRange energy_color_range(const Eigen::VectorXd& psi, const Material& material, const ColorScale& scale = {});
/// The same rule for any per-triangle quantity: values ≤ round_off count as zero (at_rest when all
/// are). energy_color_range is color_range(psi, scale, 1e-9 max(μ, κ, 1)).
EnergyColorRange color_range(const Eigen::VectorXd& values, const ColorScale& scale, double round_off);

/// The body's weight Σ m_i |g| under gravity g, the force scale of the pictures (cable widths) and
/// of the viewer's actuator sliders; 10 × the mass when g = 0 (the default |g|), so it is never 0
/// for a body with mass.
inline double body_weight(const Model& model, const Eigen::Vector2d& gravity) {
  const double g = gravity.norm();
  return model.mass.sum() * (g > 0.0 ? g : 10.0);
}

struct RenderOptions {
  int width = 1200;          ///< pixels (PNG) or points (SVG, PDF)
  int height = 700;
  bool color_by_energy = true;
  ColorScale color_scale;    ///< the colormap's range (automatic, values or percentiles; linear or log)
  /// Another per-triangle quantity to color by instead of Ψ (one value per triangle, ≥ 0; not
  /// finite: magenta), named on the color bar by field_label and field_unit. Empty: Ψ.
  Eigen::VectorXd field;
  std::string field_label = "energy density \u03A8";
  std::string field_unit = "[energy/area]";
  /// With `field`: values with |v| ≤ field_round_off count as 0 (all of them: "all 0"), as Ψ's
  /// round-off does; e.g. 1e-9 max(μ, κ, 1) for a stress, so a body at rest shows no noise.
  double field_round_off = 0.0;
  bool draw_edges = true;
  bool draw_pins = true;
  bool draw_handles = true;
  bool draw_features = true; ///< features green, targets red, with correspondence lines
  bool draw_actuators = true; ///< cables (polyline, "T = …") and cavities (translucent loop, "p = …")
  bool draw_loads = true;    ///< the scene's nodal loads as arrows (length ∝ |f|)
  bool draw_legend = true;   ///< one entry per kind of marker shown, under the color bar
  bool draw_rest = false;    ///< the rest shape's outline, dashed gray
  bool draw_axes = false;    ///< a frame with world-coordinate ticks
  bool draw_scale_bar = false; ///< a bar of a round length at the bottom left
  std::string title;         ///< drawn top-left when non-empty
};

/// Draws the scene at configuration x under controls u to `path`; the format follows the extension
/// (.png, .svg or .pdf). Throws InputError("--output", …) for another extension or an unwritable path.
void render_scene(const Scene& scene, const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                  const std::string& path, const RenderOptions& options = {});

/// One series of a convergence plot.
struct PlotSeries {
  std::string label;
  std::vector<double> values; ///< one value per iteration (> 0 for the log axis)
};

/// Plots series against iteration index on a logarithmic y axis (PNG, SVG or PDF by extension).
void plot_convergence(const std::vector<PlotSeries>& series, const std::string& path, const std::string& title,
                      const std::string& y_label = "objective O");

} // namespace softmanip
