#pragma once
/// @file render/colormap.hpp
/// A small perceptual colormap (viridis) for the energy coloring, plus the categorical palette of
/// the convergence plots. Header-only: a table and a linear interpolation, nothing to link.
/// Public so that every front end that draws (the Cairo renderer, the viewer's OpenGL shader and
/// panel) shows the same colors for the same things; the namespace keeps the renderer's name.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace softmanip::render_detail {

struct Rgb {
  double r = 0.0, g = 0.0, b = 0.0; ///< components in [0, 1]
};

/// The scene palette shared by the pictures (render.cpp) and the viewer, so both show the same
/// colors for the same things.
inline constexpr Rgb kWhite{1.0, 1.0, 1.0};
inline constexpr Rgb kText{0.13, 0.13, 0.13};
inline constexpr Rgb kInverted{1.0, 0.0, 1.0};       ///< magenta: outside any colormap, impossible to miss
inline constexpr Rgb kPin{0.08, 0.08, 0.08};
inline constexpr Rgb kHandle{0.84, 0.33, 0.05};      ///< vermillion: apart from viridis, features and targets
inline constexpr Rgb kFeature{0.10, 0.68, 0.20};
inline constexpr Rgb kFeatureOutline{0.02, 0.30, 0.06};
inline constexpr Rgb kTarget{0.86, 0.08, 0.10};
inline constexpr Rgb kCorrespondence{0.30, 0.30, 0.30};
/// Actuators take their color from their kind's draw style (ActuatorKind::style, from the Okabe–Ito
/// palette: cables blue, cavities reddish purple); a closed one's fill is that color at this opacity.
inline constexpr double kCavityFillAlpha = 0.28;
/// A darker shade of c (labels in an actuator's color that read on white).
inline constexpr Rgb darker(const Rgb& c, double f = 0.7) { return {f * c.r, f * c.g, f * c.b}; }
/// A fixed handle (a clamp with no controls): a gray hatched square, no arrow.
inline constexpr Rgb kFixedHandle{0.42, 0.42, 0.42};
/// Nodal loads: near-black arrows (thinner than the handles' arrows).
inline constexpr Rgb kLoad{0.10, 0.10, 0.10};
/// The rest shape's outline (dashed).
inline constexpr Rgb kRestShape{0.30, 0.30, 0.30};

/// Cable stroke width in reference pixels: 2 at zero tension, growing mildly and saturating at 5
/// (3 pixels more at T = ∞, half of that at T = force_scale), so a taut cable reads as heavier
/// without hiding the mesh under it. force_scale: the body weight (render.hpp, body_weight).
inline double cable_line_width(double tension, double force_scale) {
  const double t = std::max(tension, 0.0), f = force_scale > 0.0 ? force_scale : 1.0;
  return 2.0 + 3.0 * t / (t + f);
}

/// Viridis (matplotlib's default map by van der Walt & Smith) sampled at 11 evenly spaced points.
/// Its lightness rises monotonically, so the picture reads correctly in grayscale and for
/// color-blind viewers; piecewise-linear interpolation between these samples is visually
/// indistinguishable from the full 256-entry table at the sizes we draw.
inline constexpr std::array<Rgb, 11> kViridis = {{
    {68 / 255.0, 1 / 255.0, 84 / 255.0},
    {72 / 255.0, 36 / 255.0, 117 / 255.0},
    {65 / 255.0, 68 / 255.0, 135 / 255.0},
    {53 / 255.0, 95 / 255.0, 141 / 255.0},
    {42 / 255.0, 120 / 255.0, 142 / 255.0},
    {33 / 255.0, 145 / 255.0, 140 / 255.0},
    {34 / 255.0, 168 / 255.0, 132 / 255.0},
    {68 / 255.0, 191 / 255.0, 112 / 255.0},
    {122 / 255.0, 209 / 255.0, 81 / 255.0},
    {189 / 255.0, 223 / 255.0, 38 / 255.0},
    {253 / 255.0, 231 / 255.0, 37 / 255.0},
}};

/// Viridis at t ∈ [0, 1] (clamped; NaN maps to 0).
inline Rgb viridis(double t) {
  if (!(t > 0.0)) return kViridis.front(); // also catches NaN
  if (t >= 1.0) return kViridis.back();
  const double s = t * static_cast<double>(kViridis.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(s));
  const double f = s - static_cast<double>(i);
  const Rgb& a = kViridis[i];
  const Rgb& b = kViridis[std::min(i + 1, kViridis.size() - 1)];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

/// Moreland's diverging "cool to warm" map (as matplotlib's coolwarm) at 17 evenly spaced points:
/// blue below the middle, a light gray at it, red above, equally light at equal distances from the
/// middle. For signed fields on a symmetric log scale (compression blue, tension red, zero gray,
/// which stays apart from the white background).
inline constexpr std::array<Rgb, 17> kCoolWarm = {{
    {59 / 255.0, 76 / 255.0, 192 / 255.0},   {78 / 255.0, 104 / 255.0, 216 / 255.0},
    {98 / 255.0, 130 / 255.0, 234 / 255.0},  {119 / 255.0, 154 / 255.0, 247 / 255.0},
    {141 / 255.0, 176 / 255.0, 254 / 255.0}, {163 / 255.0, 194 / 255.0, 254 / 255.0},
    {185 / 255.0, 208 / 255.0, 249 / 255.0}, {204 / 255.0, 217 / 255.0, 237 / 255.0},
    {221 / 255.0, 220 / 255.0, 220 / 255.0}, {236 / 255.0, 211 / 255.0, 197 / 255.0},
    {245 / 255.0, 196 / 255.0, 172 / 255.0}, {247 / 255.0, 176 / 255.0, 147 / 255.0},
    {244 / 255.0, 152 / 255.0, 122 / 255.0}, {235 / 255.0, 125 / 255.0, 98 / 255.0},
    {221 / 255.0, 95 / 255.0, 75 / 255.0},   {202 / 255.0, 59 / 255.0, 55 / 255.0},
    {180 / 255.0, 4 / 255.0, 38 / 255.0},
}};

/// A sampled map at t ∈ [0, 1] (clamped; NaN maps to the first sample), piecewise linear.
template <std::size_t N> Rgb sample_map(const std::array<Rgb, N>& table, double t) {
  if (!(t > 0.0)) return table.front(); // also catches NaN
  if (t >= 1.0) return table.back();
  const double s = t * static_cast<double>(N - 1);
  const auto i = static_cast<std::size_t>(std::floor(s));
  const double f = s - static_cast<double>(i);
  const Rgb& a = table[i];
  const Rgb& b = table[std::min(i + 1, N - 1)];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

inline Rgb cool_warm(double t) { return sample_map(kCoolWarm, t); }

/// Matplotlib's "tab10" palette: ten well-separated hues for plot series (cycled beyond ten).
inline constexpr std::array<Rgb, 10> kSeriesPalette = {{
    {0.122, 0.467, 0.706},
    {1.000, 0.498, 0.055},
    {0.173, 0.627, 0.173},
    {0.839, 0.153, 0.157},
    {0.580, 0.404, 0.741},
    {0.549, 0.337, 0.294},
    {0.890, 0.467, 0.761},
    {0.498, 0.498, 0.498},
    {0.737, 0.741, 0.133},
    {0.090, 0.745, 0.812},
}};

inline Rgb series_color(std::size_t i) { return kSeriesPalette[i % kSeriesPalette.size()]; }

} // namespace softmanip::render_detail
