// Small Cairo x–y plots for docs/validation (see plot.hpp).

#include "plot.hpp"

#include <cairo.h>

#include <algorithm>
#include <numbers>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace softmanip::validation {
namespace {

struct Rgb {
  double r, g, b;
};
// Okabe–Ito colour-blind-safe palette.
const Rgb kPalette[] = {{0.00, 0.45, 0.70}, {0.84, 0.37, 0.00}, {0.00, 0.62, 0.45}, {0.80, 0.47, 0.65},
                        {0.90, 0.62, 0.00}, {0.34, 0.71, 0.91}, {0.00, 0.00, 0.00}, {0.60, 0.60, 0.60}};

struct Axis {
  bool log = false;
  double lo = 0, hi = 1; // in transformed units (log10 if log)
  double t(double v) const { return log ? std::log10(v) : v; }
};

bool usable(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

/// Tick positions (transformed units) for a linear axis: 1-2-5 steps, about `target` ticks.
std::vector<double> linear_ticks(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) {
      step = m * p;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

std::string format_tick(double v, bool log) {
  char buf[64];
  if (log) {
    const double e = std::round(v);
    if (std::abs(v - e) < 1e-9) {
      if (e == 0) return "1";
      if (e == 1) return "10";
      std::snprintf(buf, sizeof buf, "1e%d", static_cast<int>(e));
      return buf;
    }
    std::snprintf(buf, sizeof buf, "%g", std::pow(10.0, v));
    return buf;
  }
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void set_color(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

void text(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay, double size, bool bold = false,
          double angle = 0.0) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -ax * e.width - e.x_bearing, -ay * e.height - e.y_bearing);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

} // namespace

void plot_xy(const std::vector<Series>& series, const PlotSpec& spec, const std::string& path) {
  Axis ax{spec.log_x}, ay{spec.log_y};
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const Series& s : series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!usable(s.x[i], ax.log) || !usable(s.y[i], ay.log)) continue;
      xmin = std::min(xmin, ax.t(s.x[i]));
      xmax = std::max(xmax, ax.t(s.x[i]));
      ymin = std::min(ymin, ay.t(s.y[i]));
      ymax = std::max(ymax, ay.t(s.y[i]));
    }
  if (!(xmin <= xmax)) xmin = 0, xmax = 1;
  if (!(ymin <= ymax)) ymin = 0, ymax = 1;
  auto pad = [](double& lo, double& hi, bool log) {
    if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
      lo -= log ? 0.5 : 0.5 * std::max(1e-3, std::abs(lo));
      hi += log ? 0.5 : 0.5 * std::max(1e-3, std::abs(hi));
    }
    const double m = log ? 0.05 : 0.04;
    const double d = hi - lo;
    lo -= m * d;
    hi += m * d;
  };
  pad(xmin, xmax, ax.log);
  pad(ymin, ymax, ay.log);

  const int W = spec.width, H = spec.height;
  const double left = 92, right = 24, top = spec.title.empty() ? 20 : 46, bottom = 62;
  double pw = W - left - right, ph = H - top - bottom;
  if (spec.equal_aspect) { // widen the smaller range so one unit has the same length on both axes
    const double sx = pw / (xmax - xmin), sy = ph / (ymax - ymin);
    if (sx > sy) {
      const double c = 0.5 * (xmin + xmax), half = 0.5 * pw / sy;
      xmin = c - half, xmax = c + half;
    } else {
      const double c = 0.5 * (ymin + ymax), half = 0.5 * ph / sx;
      ymin = c - half, ymax = c + half;
    }
  }
  ax.lo = xmin, ax.hi = xmax, ay.lo = ymin, ay.hi = ymax;
  auto px = [&](double v) { return left + (ax.t(v) - ax.lo) / (ax.hi - ax.lo) * pw; };
  auto py = [&](double v) { return top + ph - (ay.t(v) - ay.lo) / (ay.hi - ay.lo) * ph; };
  auto pxt = [&](double t) { return left + (t - ax.lo) / (ax.hi - ax.lo) * pw; };
  auto pyt = [&](double t) { return top + ph - (t - ay.lo) / (ay.hi - ay.lo) * ph; };

  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  // Grid and ticks.
  auto ticks = [](const Axis& a, int target) {
    if (!a.log) return linear_ticks(a.lo, a.hi, target);
    std::vector<double> t;
    if (a.hi - a.lo < 1.5) { // short log range: 1, 2, 5 × 10^e
      for (double e = std::floor(a.lo) - 1; e <= std::ceil(a.hi); e += 1)
        for (double m : {1.0, 2.0, 5.0}) {
          const double v = e + std::log10(m);
          if (v >= a.lo && v <= a.hi) t.push_back(v);
        }
      return t;
    }
    const int step = std::max(1, static_cast<int>(std::ceil((a.hi - a.lo) / target)));
    for (double e = std::ceil(a.lo); e <= a.hi; e += step) t.push_back(e);
    return t;
  };
  const auto xt = ticks(ax, 8), yt = ticks(ay, 7);
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
  for (double t : xt) {
    cairo_move_to(cr, pxt(t), top);
    cairo_line_to(cr, pxt(t), top + ph);
  }
  for (double t : yt) {
    cairo_move_to(cr, left, pyt(t));
    cairo_line_to(cr, left + pw, pyt(t));
  }
  cairo_stroke(cr);
  if (ax.log || ay.log) { // minor grid at 2..9 × 10^k
    cairo_set_source_rgb(cr, 0.96, 0.96, 0.96);
    auto minor = [&](const Axis& a, bool is_x) {
      if (!a.log) return;
      for (double e = std::floor(a.lo); e <= a.hi; e += 1)
        for (int m = 2; m <= 9; ++m) {
          const double t = e + std::log10(m);
          if (t < a.lo || t > a.hi) continue;
          if (is_x) cairo_move_to(cr, pxt(t), top), cairo_line_to(cr, pxt(t), top + ph);
          else cairo_move_to(cr, left, pyt(t)), cairo_line_to(cr, left + pw, pyt(t));
        }
    };
    minor(ax, true);
    minor(ay, false);
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_stroke(cr);
  const bool fine_log_x = ax.log && ax.hi - ax.lo < 1.5, fine_log_y = ay.log && ay.hi - ay.lo < 1.5;
  for (double t : xt) {
    const std::string s = fine_log_x ? format_tick(std::pow(10.0, t), false) : format_tick(t, ax.log);
    text(cr, s, pxt(t), top + ph + 8, 0.5, 0.0, 13);
  }
  for (double t : yt) {
    const std::string s = fine_log_y ? format_tick(std::pow(10.0, t), false) : format_tick(t, ay.log);
    text(cr, s, left - 8, pyt(t), 1.0, 0.5, 13);
  }
  if (!spec.title.empty()) text(cr, spec.title, left + pw / 2, 14, 0.5, 0.0, 17, true);
  text(cr, spec.x_label, left + pw / 2, H - 22, 0.5, 0.0, 14);
  text(cr, spec.y_label, 20, top + ph / 2, 0.5, 0.5, 14, false, -std::numbers::pi / 2);

  // Series, clipped to the plot area.
  cairo_save(cr);
  cairo_rectangle(cr, left, top, pw, ph);
  cairo_clip(cr);
  for (size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const Rgb c = kPalette[(s.color >= 0 ? s.color : static_cast<int>(k)) % 8];
    set_color(cr, c);
    if (s.line) {
      cairo_set_line_width(cr, 2.0);
      if (s.dashed) {
        const double dash[] = {7.0, 5.0};
        cairo_set_dash(cr, dash, 2, 0);
      }
      bool pen = false;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!usable(s.x[i], ax.log) || !usable(s.y[i], ay.log)) {
          pen = false;
          continue;
        }
        if (pen) cairo_line_to(cr, px(s.x[i]), py(s.y[i]));
        else cairo_move_to(cr, px(s.x[i]), py(s.y[i]));
        pen = true;
      }
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    }
    if (s.markers)
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!usable(s.x[i], ax.log) || !usable(s.y[i], ay.log)) continue;
        cairo_arc(cr, px(s.x[i]), py(s.y[i]), 4.5, 0, 2 * std::numbers::pi);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_set_line_width(cr, 1.0);
        cairo_stroke(cr);
        set_color(cr, c);
      }
  }
  cairo_restore(cr);

  // Legend.
  std::vector<size_t> shown;
  for (size_t k = 0; k < series.size(); ++k)
    if (!series[k].label.empty()) shown.push_back(k);
  if (!shown.empty()) {
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 13);
    double wmax = 0;
    for (size_t k : shown) {
      cairo_text_extents_t e;
      cairo_text_extents(cr, series[k].label.c_str(), &e);
      wmax = std::max(wmax, e.x_advance);
    }
    const double row = 19, bw = wmax + 52, bh = row * shown.size() + 10;
    const bool right_side = spec.legend == LegendPosition::top_right || spec.legend == LegendPosition::bottom_right;
    const bool top_side = spec.legend == LegendPosition::top_left || spec.legend == LegendPosition::top_right;
    const double bx = right_side ? left + pw - bw - 10 : left + 10, by = top_side ? top + 10 : top + ph - bh - 10;
    cairo_set_source_rgba(cr, 1, 1, 1, 0.9);
    cairo_rectangle(cr, bx, by, bw, bh);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, 1.0);
    cairo_stroke(cr);
    for (size_t j = 0; j < shown.size(); ++j) {
      const Series& s = series[shown[j]];
      const Rgb c = kPalette[(s.color >= 0 ? s.color : static_cast<int>(shown[j])) % 8];
      const double yy = by + 5 + row * (j + 0.5);
      set_color(cr, c);
      if (s.line) {
        cairo_set_line_width(cr, 2.0);
        if (s.dashed) {
          const double dash[] = {7.0, 5.0};
          cairo_set_dash(cr, dash, 2, 0);
        }
        cairo_move_to(cr, bx + 8, yy);
        cairo_line_to(cr, bx + 38, yy);
        cairo_stroke(cr);
        cairo_set_dash(cr, nullptr, 0, 0);
      }
      if (s.markers) {
        cairo_arc(cr, bx + 23, yy, 4.5, 0, 2 * std::numbers::pi);
        cairo_fill(cr);
      }
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      text(cr, s.label, bx + 46, yy, 0.0, 0.5, 13);
    }
  }

  cairo_destroy(cr);
  cairo_surface_flush(surface);
  const cairo_status_t status = cairo_surface_write_to_png(surface, path.c_str());
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("cannot write '" + path + "': " + cairo_status_to_string(status));
}

} // namespace softmanip::validation
