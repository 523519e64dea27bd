// Log-log plot of time against problem size from the benchmark suite's JSON output
// (--benchmark_format=json): docs/performance/scaling.png. Uses the minimum over repetitions.
//   softmanip_plot_scaling bench.json scaling.png

#include <cairo.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

namespace {

struct Series {
  std::string prefix, suffix, label; // benchmark name = prefix + size + suffix
  double r, g, b;
  bool dashed = false;
  std::vector<std::pair<double, double>> points{}; // (triangles, ms); filled from the suite's JSON
};

/// "Statics/FromRest/10k/iterations:2/repeats:3/real_time" → "Statics/FromRest/10k".
std::string base_name(const std::string& run_name) {
  std::string out;
  size_t start = 0;
  while (start <= run_name.size()) {
    size_t end = run_name.find('/', start);
    if (end == std::string::npos) end = run_name.size();
    const std::string part = run_name.substr(start, end - start);
    if (part.find(':') == std::string::npos && part != "real_time") out += (out.empty() ? "" : "/") + part;
    start = end + 1;
  }
  return out;
}

} // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s bench.json scaling.png\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1]);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Google Benchmark writes NaN/inf unquoted (e.g. the cv of a constant counter), which is not
  // JSON; those are statistics the plot does not use: read them as null.
  for (const std::string bad : {"-nan", "nan", "NaN", "-inf", "inf", "Infinity", "-Infinity"})
    for (size_t at = 0; (at = text.find(": " + bad, at)) != std::string::npos;) {
      const char next = at + 2 + bad.size() < text.size() ? text[at + 2 + bad.size()] : ',';
      if (next == ',' || next == '\n' || next == '}' || next == ' ') text.replace(at + 2, bad.size(), "null");
      else at += 2;
    }
  const nlohmann::json j = nlohmann::json::parse(text);
  std::map<std::string, std::pair<double, double>> best; // name → (triangles, ms)
  for (const auto& b : j.at("benchmarks")) {
    if (b.value("aggregate_name", "") != "min") continue;
    const double scale = b.value("time_unit", "ms") == "ms" ? 1.0 : b.value("time_unit", "") == "us" ? 1e-3 : 1e-6;
    best[base_name(b.at("run_name").get<std::string>())] = {b["triangles"].is_number() ? b["triangles"].get<double>() : 0.0, b.at("real_time").get<double>() * scale};
  }
  std::vector<Series> series = {
      {"Statics/FromRest/", "", "statics from rest (this work)", 0.80, 0.10, 0.10},
      {"Statics/FromRest/", "/cholmod_openmp", "statics from rest, before (CHOLMOD OpenMP, no reuse)", 0.80, 0.10, 0.10, true},
      {"Statics/FromRest/", "/eigen_ldlt", "statics from rest, Eigen SimplicialLDLT (course)", 0.45, 0.45, 0.45, true},
      {"Statics/Warm/", "", "statics, warm start after a small move", 0.95, 0.55, 0.10},
      {"Dynamics/Step/", "", "one implicit-Euler step", 0.15, 0.45, 0.80},
      {"Kernel/factorize/", "", "one numeric factorization", 0.20, 0.60, 0.25},
      {"Kernel/hessian/", "", "one Hessian assembly", 0.55, 0.25, 0.70},
  };
  double xmin = 1e30, xmax = 0, ymin = 1e30, ymax = 0;
  for (Series& s : series) {
    for (const char* size : {"1k", "10k", "17k", "100k", "200k", "400k"}) {
      auto it = best.find(s.prefix + size + s.suffix);
      if (it == best.end() || it->second.first <= 0 || it->second.second <= 0) continue;
      s.points.push_back(it->second);
      xmin = std::min(xmin, it->second.first), xmax = std::max(xmax, it->second.first);
      ymin = std::min(ymin, it->second.second), ymax = std::max(ymax, it->second.second);
    }
    std::sort(s.points.begin(), s.points.end());
  }
  if (xmax <= 0) {
    std::fprintf(stderr, "plot_scaling: no scaling benchmarks in %s\n", argv[1]);
    return 1;
  }
  // The axes span the data with a small margin (a fifteenth of the span in log units on each side),
  // not whole decades: whole decades around 980 … 4e5 triangles would leave the first decade empty.
  auto padded = [](double lo, double hi, double& a, double& b) {
    a = std::log10(lo), b = std::log10(hi);
    const double pad = std::max(b - a, 0.5) / 15.0;
    a -= pad, b += pad;
  };
  double lx0, lx1, ly0, ly1;
  padded(xmin, xmax, lx0, lx1);
  padded(ymin, ymax, ly0, ly1);
  const int W = 900, H = 620, left = 80, right = 20, top = 40, bottom = 190;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, W, H);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  auto px = [&](double x) { return left + (std::log10(x) - lx0) / (lx1 - lx0) * (W - left - right); };
  auto py = [&](double y) { return H - bottom - (std::log10(y) - ly0) / (ly1 - ly0) * (H - top - bottom); };
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 12);
  // Ticks at 1, 2, 5 × 10^k inside the range (labeled), minor grid at the other multiples.
  auto ticks = [](double l0, double l1, bool& labeled_major, auto&& emit) {
    (void)labeled_major;
    for (int d = static_cast<int>(std::floor(l0)); d <= static_cast<int>(std::ceil(l1)); ++d)
      for (int m = 1; m <= 9; ++m) {
        const double v = m * std::pow(10.0, d), l = std::log10(v);
        if (l < l0 - 1e-12 || l > l1 + 1e-12) continue;
        emit(v, m == 1, m == 1 || m == 2 || m == 5);
      }
  };
  auto size_label = [](double v) {
    char t[32];
    if (v >= 1e6) std::snprintf(t, sizeof t, "%gM", v / 1e6);
    else if (v >= 1e3) std::snprintf(t, sizeof t, "%gk", v / 1e3);
    else std::snprintf(t, sizeof t, "%g", v);
    return std::string(t);
  };
  bool unused = false;
  cairo_set_line_width(cr, 1);
  ticks(lx0, lx1, unused, [&](double v, bool major, bool label) {
    const double g = major ? 0.84 : 0.93;
    cairo_set_source_rgb(cr, g, g, g);
    cairo_move_to(cr, px(v), top), cairo_line_to(cr, px(v), H - bottom), cairo_stroke(cr);
    if (!label) return;
    cairo_set_source_rgb(cr, 0, 0, 0);
    const std::string t = size_label(v);
    cairo_text_extents_t e;
    cairo_text_extents(cr, t.c_str(), &e);
    cairo_move_to(cr, px(v) - 0.5 * e.x_advance, H - bottom + 18), cairo_show_text(cr, t.c_str());
  });
  // The time axis spans several decades: label the decades only (2 and 5 get minor lines too).
  const bool many_decades = ly1 - ly0 > 3.0;
  ticks(ly0, ly1, unused, [&](double v, bool major, bool label) {
    const double g = major ? 0.84 : 0.94;
    if (!major && many_decades && !label) return;
    cairo_set_source_rgb(cr, g, g, g);
    cairo_move_to(cr, left, py(v)), cairo_line_to(cr, W - right, py(v)), cairo_stroke(cr);
    if (!(major || (label && !many_decades))) return;
    cairo_set_source_rgb(cr, 0, 0, 0);
    char t[32];
    std::snprintf(t, sizeof t, "%g ms", v);
    cairo_text_extents_t e;
    cairo_text_extents(cr, t, &e);
    cairo_move_to(cr, left - 6 - e.x_advance, py(v) + 4), cairo_show_text(cr, t);
  });
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, left, top, W - left - right, H - top - bottom), cairo_stroke(cr);
  cairo_move_to(cr, left + (W - left - right) / 2 - 40, H - bottom + 38), cairo_show_text(cr, "triangles");
  cairo_set_font_size(cr, 15);
  cairo_move_to(cr, left, 25), cairo_show_text(cr, "softmanip: wall time against bar size (min of 3 runs, 2 cores)");
  cairo_set_font_size(cr, 12);
  // Series and legend.
  int row = 0;
  for (const Series& s : series) {
    if (s.points.empty()) continue;
    cairo_set_source_rgb(cr, s.r, s.g, s.b);
    cairo_set_line_width(cr, 2);
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, s.dashed ? 2 : 0, 0);
    for (size_t k = 0; k < s.points.size(); ++k)
      (k ? cairo_line_to : cairo_move_to)(cr, px(s.points[k].first), py(s.points[k].second));
    cairo_stroke(cr);
    for (const auto& p : s.points) cairo_arc(cr, px(p.first), py(p.second), 3.5, 0, 2 * M_PI), cairo_fill(cr);
    const double ly = H - bottom + 60 + 17 * row++;
    cairo_move_to(cr, left, ly - 4), cairo_line_to(cr, left + 40, ly - 4), cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, left + 50, ly), cairo_show_text(cr, s.label.c_str());
  }
  const cairo_status_t status = cairo_surface_write_to_png(surface, argv[2]);
  cairo_destroy(cr);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    std::fprintf(stderr, "plot_scaling: cannot write %s\n", argv[2]);
    return 1;
  }
  return 0;
}
