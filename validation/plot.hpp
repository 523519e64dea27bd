#pragma once
/// @file plot.hpp
/// Minimal x–y plots for the validation report (Cairo, PNG): lines and/or markers, linear or
/// logarithmic axes, a legend. The library's plot_convergence only plots against iteration index.

#include <string>
#include <utility>
#include <vector>

namespace softmanip::validation {

struct Series {
  Series() = default;
  explicit Series(std::string label_, std::vector<double> x_ = {}, std::vector<double> y_ = {})
      : label(std::move(label_)), x(std::move(x_)), y(std::move(y_)) {}
  std::string label;          ///< legend text (empty: not in the legend)
  std::vector<double> x, y;
  bool line = true;
  bool markers = false;
  bool dashed = false;
  int color = -1;             ///< palette index; −1: the series' position
};

enum class LegendPosition { top_left, top_right, bottom_left, bottom_right };

struct PlotSpec {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  bool equal_aspect = false;  ///< same scale on both axes (shapes)
  LegendPosition legend = LegendPosition::top_right;
  int width = 900, height = 560;
};

/// Writes the plot as a PNG; throws std::runtime_error if the file cannot be written.
void plot_xy(const std::vector<Series>& series, const PlotSpec& spec, const std::string& path);

} // namespace softmanip::validation
