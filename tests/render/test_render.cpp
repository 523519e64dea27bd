// Rendering: pictures are checked by loading them back and probing pixels, not by comparing with
// stored reference images (which would break on any font or anti-aliasing change).

#include "softmanip/render/colormap.hpp"
#include "softmanip/actuators/actuator.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/render/render.hpp"
#include "softmanip/core/scene.hpp"

#include <cairo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace softmanip;

namespace {

/// A fresh directory per test, removed afterwards.
class RenderTest : public ::testing::Test {
protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() / ("softmanip-render-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(dir_);
    scene_ = default_scene();
    model_ = build_model(scene_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    return names;
  }
  Eigen::VectorXd zero_controls() const { return Eigen::VectorXd::Zero(model_.num_controls()); }

  fs::path dir_;
  Scene scene_;
  Model model_;
};

/// A PNG loaded back into memory, pixels as cairo's native-endian ARGB32 / RGB24 words.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint32_t> pixels;
  std::uint32_t at(int x, int y) const { return pixels[static_cast<size_t>(y) * width + x] & 0xFFFFFFu; }
  bool white(int x, int y) const { return at(x, y) == 0xFFFFFFu; }
};

Image load_png(const std::string& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  Image img;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    cairo_surface_flush(s);
    img.width = cairo_image_surface_get_width(s);
    img.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    img.pixels.resize(static_cast<size_t>(img.width) * img.height);
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        img.pixels[static_cast<size_t>(y) * img.width + x] =
            reinterpret_cast<const std::uint32_t*>(data + static_cast<size_t>(y) * stride)[x];
  }
  cairo_surface_destroy(s);
  return img;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The non-white run of a column closest to the picture's vertical middle: [first, last] rows.
std::pair<int, int> non_white_run(const Image& img, int x) {
  int best_first = -1, best_last = -1;
  for (int y = 0; y < img.height; ++y) {
    if (img.white(x, y)) continue;
    int last = y;
    while (last + 1 < img.height && !img.white(x, last + 1)) ++last;
    if (best_first < 0 || std::abs((y + last) / 2 - img.height / 2) < std::abs((best_first + best_last) / 2 - img.height / 2)) {
      best_first = y;
      best_last = last;
    }
    y = last;
  }
  return {best_first, best_last};
}

int channel_distance(std::uint32_t a, std::uint32_t b) {
  int d = 0;
  for (int shift : {0, 8, 16}) d = std::max(d, std::abs(static_cast<int>((a >> shift) & 0xFF) - static_cast<int>((b >> shift) & 0xFF)));
  return d;
}

std::uint32_t packed(const render_detail::Rgb& c) {
  auto byte = [](double v) { return static_cast<std::uint32_t>(std::lround(v * 255.0)); };
  return byte(c.r) << 16 | byte(c.g) << 8 | byte(c.b);
}

/// A smooth downward bend of the bar (no inversion): y −= 0.1 sin(π X).
Eigen::VectorXd bent(const Model& model) {
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) x[2 * i + 1] -= 0.1 * std::sin(std::numbers::pi * (model.rest[2 * i] - model.rest[0]));
  return x;
}

} // namespace

TEST_F(RenderTest, RestPictureShowsTheBarOnWhite) {
  const RenderOptions options; // 1200 × 700, everything on, no title
  const std::string path = file("rest.png");
  render_scene(scene_, model_, model_.rest, zero_controls(), path, options);

  const Image img = load_png(path);
  ASSERT_EQ(img.width, options.width);
  ASSERT_EQ(img.height, options.height);
  for (auto [x, y] : {std::pair{1, 1}, {img.width - 2, 1}, {1, img.height - 2}, {img.width - 2, img.height - 2}})
    EXPECT_TRUE(img.white(x, y)) << "corner (" << x << ", " << y << ")";

  // The bar is centered horizontally in the area left of the color bar; the column through its
  // middle crosses it somewhere near the vertical middle of the picture.
  const int mid_x = (img.width - 150) / 2;
  const auto [first, last] = non_white_run(img, mid_x);
  ASSERT_GE(first, 0) << "no mesh in the middle column";
  EXPECT_GT(last - first, 30) << "the bar (0.1 tall, ~1000 px wide view) should be ~90 px tall";
  EXPECT_GT(first, img.height / 4);
  EXPECT_LT(last, 3 * img.height / 4);
  // At rest Ψ = 0: the inside of the bar shows the bottom of the colormap.
  const int center_y = (first + last) / 2;
  EXPECT_LE(channel_distance(img.at(mid_x + 7, center_y + 5), packed(render_detail::viridis(0.0))), 40);

  // Fill, edges and their anti-aliased blends: many distinct colors in the mesh region.
  std::set<std::uint32_t> colors;
  for (int y = first; y <= last; ++y)
    for (int x = mid_x - 100; x <= mid_x + 100; ++x) colors.insert(img.at(x, y));
  EXPECT_GE(colors.size(), 3u);

  // Nothing but the picture is left in the directory (the temporary was renamed).
  EXPECT_EQ(listing(), std::vector<std::string>{"rest.png"});
}

TEST_F(RenderTest, DeformedAndRotatedPictureDiffers) {
  RenderOptions options;
  options.title = "bent, right handle rotated 0.5 rad";
  const std::string rest = file("rest.png"), moved = file("moved.png");
  render_scene(scene_, model_, model_.rest, zero_controls(), rest, options);
  Eigen::VectorXd u = zero_controls();
  u[model_.controls.handles[1].angle] = 0.5; // θ of the second handle
  render_scene(scene_, model_, bent(model_), u, moved, options);

  const Image a = load_png(rest), b = load_png(moved);
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  int differing = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) differing += (a.pixels[i] & 0xFFFFFF) != (b.pixels[i] & 0xFFFFFF);
  EXPECT_GT(differing, 2000);

  // Bending stores energy: some mesh pixel is far from the colormap's bottom.
  const std::uint32_t bottom = packed(render_detail::viridis(0.0));
  bool energetic = false;
  for (int y = 0; y < b.height && !energetic; ++y)
    for (int x = 0; x < b.width - 160 && !energetic; ++x) {
      const std::uint32_t p = b.at(x, y);
      const auto hi = packed(render_detail::viridis(0.6));
      energetic = channel_distance(p, hi) < 30 && channel_distance(p, bottom) > 100;
    }
  EXPECT_TRUE(energetic);
}

TEST_F(RenderTest, OverwritesAnExistingPicture) {
  const std::string path = file("a.png");
  { std::ofstream(path) << "old"; }
  render_scene(scene_, model_, model_.rest, zero_controls(), path);
  EXPECT_EQ(load_png(path).width, RenderOptions{}.width);
  EXPECT_EQ(listing(), std::vector<std::string>{"a.png"});
}

TEST_F(RenderTest, CustomSizeAndPlainColoring) {
  RenderOptions options;
  options.width = 400;
  options.height = 300;
  options.color_by_energy = false;
  options.draw_edges = false;
  const std::string path = file("small.png");
  render_scene(scene_, model_, bent(model_), zero_controls(), path, options);
  const Image img = load_png(path);
  EXPECT_EQ(img.width, 400);
  EXPECT_EQ(img.height, 300);
  // Without a color bar the mesh is centered in the whole width.
  const auto [first, last] = non_white_run(img, img.width / 2);
  EXPECT_GE(first, 0);
  EXPECT_GT(last, first);
}

TEST_F(RenderTest, WritesSvg) {
  const std::string path = file("scene.svg");
  RenderOptions options;
  options.title = "svg";
  render_scene(scene_, model_, model_.rest, zero_controls(), path, options);
  ASSERT_TRUE(fs::exists(path));
  const std::string text = read_text(path);
  EXPECT_TRUE(text.rfind("<?xml", 0) == 0 || text.find("<svg") != std::string::npos);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_EQ(listing(), std::vector<std::string>{"scene.svg"});
}

TEST_F(RenderTest, RejectsOtherFormatsWithoutCreatingAnything) {
  const std::string path = file("a.jpg");
  try {
    render_scene(scene_, model_, model_.rest, zero_controls(), path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "--output");
    EXPECT_NE(std::string(e.what()).find("'.jpg'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(render_scene(scene_, model_, model_.rest, zero_controls(), file("noextension")), InputError);
  EXPECT_THROW(plot_convergence({{"a", {1.0}}}, file("plot.jpg"), "t"), InputError);
  EXPECT_TRUE(listing().empty());
}

TEST_F(RenderTest, UnwritableLocationThrowsAndLeavesNothing) {
  const std::string path = "/nonexistent/dir/a.png";
  try {
    render_scene(scene_, model_, model_.rest, zero_controls(), path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "--output");
    EXPECT_NE(std::string(e.what()).find("cannot write '/nonexistent/dir/a.png'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_THROW(plot_convergence({{"a", {1.0}}}, "/nonexistent/dir/p.svg", "t"), InputError);
  EXPECT_FALSE(fs::exists("/nonexistent/dir"));
}

TEST_F(RenderTest, DestinationIsADirectoryThrowsAndLeavesNoTemporary) {
  fs::create_directory(dir_ / "taken.png");
  EXPECT_THROW(render_scene(scene_, model_, model_.rest, zero_controls(), file("taken.png")), InputError);
  EXPECT_EQ(listing(), std::vector<std::string>{"taken.png"});
}

TEST_F(RenderTest, RejectsWrongSizes) {
  EXPECT_THROW(render_scene(scene_, model_, Eigen::VectorXd::Zero(4), zero_controls(), file("a.png")),
               std::invalid_argument);
  RenderOptions options;
  options.width = 0;
  EXPECT_THROW(render_scene(scene_, model_, model_.rest, zero_controls(), file("a.png"), options), InputError);
  EXPECT_TRUE(listing().empty());
}

TEST_F(RenderTest, InvertedTrianglesDoNotBreakTheRange) {
  Eigen::VectorXd x = model_.rest;
  x[2 * 40 + 1] += 0.2; // fold a node over its neighbours
  const std::string path = file("inverted.png");
  render_scene(scene_, model_, x, zero_controls(), path);
  const Image img = load_png(path);
  bool magenta = false;
  for (std::uint32_t p : img.pixels) magenta |= (p & 0xFFFFFF) == 0xFF00FFu;
  EXPECT_TRUE(magenta);
}

TEST_F(RenderTest, ConvergencePlot) {
  std::vector<PlotSeries> series(2);
  series[0].label = "gauss-newton";
  series[1].label = "gradient descent";
  for (int i = 0; i < 10; ++i) series[0].values.push_back(std::pow(10.0, -1.5 * i));
  for (int i = 0; i < 30; ++i) series[1].values.push_back(std::pow(0.8, i));
  series[0].values.push_back(0.0);                                     // drawn on the floor
  series[1].values.push_back(std::numeric_limits<double>::quiet_NaN()); // skipped
  const std::string path = file("plot.png");
  plot_convergence(series, path, "convergence");

  const Image img = load_png(path);
  ASSERT_EQ(img.width, 900);
  ASSERT_EQ(img.height, 600);
  EXPECT_TRUE(img.white(1, 1));
  // Both series colors appear.
  int first_color = 0, second_color = 0;
  for (std::uint32_t p : img.pixels) {
    first_color += channel_distance(p & 0xFFFFFF, packed(render_detail::series_color(0))) < 20;
    second_color += channel_distance(p & 0xFFFFFF, packed(render_detail::series_color(1))) < 20;
  }
  EXPECT_GT(first_color, 100);
  EXPECT_GT(second_color, 100);

  plot_convergence(series, file("plot.svg"), "convergence", "residual");
  EXPECT_NE(read_text(file("plot.svg")).find("<svg"), std::string::npos);
  // Degenerate inputs still give a picture.
  plot_convergence({}, file("empty.png"), "nothing");
  plot_convergence({{"", {0.0, -1.0}}}, file("zeros.png"), "zeros");
  EXPECT_EQ(load_png(file("zeros.png")).width, 900);
}

TEST(Colormap, ViridisEndsAndMonotoneLightness) {
  using render_detail::viridis;
  EXPECT_EQ(packed(viridis(0.0)), 0x440154u);
  EXPECT_EQ(packed(viridis(1.0)), 0xFDE725u);
  EXPECT_EQ(packed(viridis(-3.0)), packed(viridis(0.0)));
  EXPECT_EQ(packed(viridis(std::nan(""))), packed(viridis(0.0)));
  double previous = -1.0;
  for (int i = 0; i <= 100; ++i) {
    const auto c = viridis(i / 100.0);
    const double luma = 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
    EXPECT_GT(luma, previous) << "at " << i;
    previous = luma;
  }
}

namespace {

/// The bar clamped at its left end (a fixed handle), a cable along its lower side from a pull point
/// off the body, and a cavity over the middle of its inner rows; u = [T, p].
Scene actuator_scene(bool fixed = true) {
  std::string loop;
  for (int c = 8; c <= 22; ++c) loop += std::to_string(c * 4 + 1) + ", ";
  for (int c = 22; c >= 8; --c) loop += std::to_string(c * 4 + 2) + (c > 8 ? ", " : "");
  return parse_scene(std::string(R"({"mesh": {"bar": {"columns": 30, "rows": 4}},
    "handles": [{"box": [[0, 0.4], [0.001, 0.6]], "fixed": )") + (fixed ? "true" : "false") + R"(}],
    "cables": [{"points": [{"point": [0.05, 0.46]}, {"point": [0.5, 0.46]}, {"point": [0.95, 0.46]}],
                "pull": [-0.1, 0.3], "tension_range": [0, 5]}],
    "cavities": [{"nodes": [)" + loop + R"(]}]})");
}

/// The cable's and the cavity's colors: their kinds' draw styles (actuator.hpp).
render_detail::Rgb kind_color(const ActuatorKind& k) { return {k.style.color[0], k.style.color[1], k.style.color[2]}; }
const render_detail::Rgb kCableColor = kind_color(Cable::actuator_kind());
const render_detail::Rgb kCavityColor = kind_color(Cavity::actuator_kind());

int pixels_near(const Image& img, const render_detail::Rgb& c, int tolerance = 12) {
  int n = 0;
  for (std::uint32_t p : img.pixels) n += channel_distance(p & 0xFFFFFF, packed(c)) <= tolerance;
  return n;
}

/// u with the cable's tension T and the cavity's pressure p, set through the layout.
Eigen::VectorXd actuator_controls(const Model& model, double T, double p) {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(model.num_controls());
  for (size_t a = 0; a < model.actuators.size(); ++a)
    u[model.controls.actuators[a][0]] = std::string(model.actuators[a]->kind()) == "cable" ? T : p;
  return u;
}

} // namespace

TEST_F(RenderTest, CablesAndCavitiesAreDrawnInTheirColors) {
  const Scene scene = actuator_scene();
  const Model model = build_model(scene);
  ASSERT_EQ(model.actuators.size(), 2u);
  const std::string path = file("actuators.png");
  render_scene(scene, model, model.rest, actuator_controls(model, 3.2, 120.0), path);
  const Image img = load_png(path);
  ASSERT_EQ(img.width, 1200);
  // The cable (polyline, dots, label "T = 3.2" and legend sample) and the cavity outline.
  EXPECT_GT(pixels_near(img, kCableColor), 1500);
  EXPECT_GT(pixels_near(img, kCavityColor), 800);
  // No arrow: the only handle is fixed.
  EXPECT_LT(pixels_near(img, render_detail::kHandle), 5);

  // Without actuators drawn neither color appears.
  RenderOptions off;
  off.draw_actuators = false;
  render_scene(scene, model, model.rest, actuator_controls(model, 3.2, 120.0), file("off.png"), off);
  const Image none = load_png(file("off.png"));
  EXPECT_LT(pixels_near(none, kCableColor), 5);
  EXPECT_LT(pixels_near(none, kCavityColor), 5);

  // The SVG picture renders too.
  render_scene(scene, model, model.rest, actuator_controls(model, 3.2, 120.0), file("actuators.svg"));
  EXPECT_NE(read_text(file("actuators.svg")).find("<svg"), std::string::npos);
}

TEST_F(RenderTest, CableWidthGrowsWithTension) {
  const Scene scene = actuator_scene();
  const Model model = build_model(scene);
  RenderOptions options;
  options.color_by_energy = false; // no legend (its samples have a fixed width), plain fill
  render_scene(scene, model, model.rest, actuator_controls(model, 0.0, 0.0), file("slack.png"), options);
  render_scene(scene, model, model.rest, actuator_controls(model, 5.0, 0.0), file("taut.png"), options);
  const int slack = pixels_near(load_png(file("slack.png")), kCableColor);
  const int taut = pixels_near(load_png(file("taut.png")), kCableColor);
  EXPECT_GT(slack, 500);
  EXPECT_GT(taut, 1.3 * slack) << "slack " << slack << ", taut " << taut;
  // Mildly: at most the width rule's 5 / 2.
  EXPECT_LT(taut, 3.0 * slack);
  EXPECT_DOUBLE_EQ(render_detail::cable_line_width(0.0, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(render_detail::cable_line_width(1.0, 1.0), 3.5);
  EXPECT_LT(render_detail::cable_line_width(1e12, 1.0), 5.0 + 1e-9);
}

TEST_F(RenderTest, FixedHandlesAreGrayClampsWithoutArrows) {
  RenderOptions options;
  options.color_by_energy = false;
  options.draw_legend = false; // its anti-aliased text has every gray
  options.draw_edges = false;
  options.draw_pins = false;
  options.draw_actuators = false;
  const Scene fixed = actuator_scene(true), movable = actuator_scene(false);
  const Model mf = build_model(fixed), mm = build_model(movable);
  ASSERT_EQ(mf.num_controls(), 2);
  ASSERT_EQ(mm.num_controls(), 5); // t_x, t_y, θ, T, p
  render_scene(fixed, mf, mf.rest, Eigen::VectorXd::Zero(2), file("fixed.png"), options);
  render_scene(movable, mm, mm.rest, Eigen::VectorXd::Zero(5), file("movable.png"), options);
  const Image f = load_png(file("fixed.png")), m = load_png(file("movable.png"));
  EXPECT_GT(pixels_near(f, render_detail::kFixedHandle), 40);
  EXPECT_LT(pixels_near(f, render_detail::kHandle), 5);
  EXPECT_LT(pixels_near(m, render_detail::kFixedHandle), 5);
  EXPECT_GT(pixels_near(m, render_detail::kHandle), 100);
}

// ───────────────────────────── figure options ─────────────────────────────

namespace {

bool near_viridis(std::uint32_t p, int tolerance = 10) {
  for (int k = 0; k <= 100; ++k)
    if (channel_distance(p, packed(render_detail::viridis(k / 100.0))) < tolerance) return true;
  return false;
}

/// The color bar's x extent: columns holding a long unbroken run of colormap pixels, yellow at its
/// top and purple at its bottom (the mesh's runs are broken by its gray edges).
std::pair<int, int> color_bar_columns(const Image& img) {
  int first = -1, last = -1;
  const std::uint32_t top = packed(render_detail::viridis(1.0)), bottom = packed(render_detail::viridis(0.0));
  for (int x = 0; x < img.width; ++x) {
    for (int y = 0; y < img.height; ++y) {
      if (!near_viridis(img.at(x, y))) continue;
      int end = y;
      while (end + 1 < img.height && near_viridis(img.at(x, end + 1))) ++end;
      if (end - y >= img.height / 5 && channel_distance(img.at(x, y), top) < 25 &&
          channel_distance(img.at(x, end), bottom) < 25) {
        if (first < 0) first = x;
        last = x;
        break;
      }
      y = end;
    }
  }
  return {first, last};
}

/// The rightmost column with a non-white pixel left of x_limit.
int rightmost_ink(const Image& img, int x_limit) {
  for (int x = x_limit - 1; x >= 0; --x)
    for (int y = 0; y < img.height; ++y)
      if (!img.white(x, y)) return x;
  return -1;
}

} // namespace

TEST(ColorRange, RobustDefaultIsTheNinetyEighthPercentileAndZeroAtRest) {
  const Material material;
  // 100 triangles at Ψ = 1 … 100 and one at 1e6: the outlier no longer sets the range.
  Eigen::VectorXd psi(101);
  for (int i = 0; i < 100; ++i) psi[i] = i + 1.0;
  psi[100] = 1e6;
  const EnergyColorRange r = energy_color_range(psi, material);
  EXPECT_EQ(r.lo, 0.0);
  EXPECT_NEAR(r.hi, 99.0, 1.0); // the 98th percentile of 101 values
  EXPECT_TRUE(r.clipped_high);
  EXPECT_DOUBLE_EQ(r.max, 1e6);
  EXPECT_DOUBLE_EQ(r.fraction(1e6), 1.0);
  EXPECT_NEAR(r.fraction(0.5 * r.hi), 0.5, 1e-12);

  // At rest Ψ is round-off: the range says so, and everything maps to 0 (no "4.3e-6" top).
  Eigen::VectorXd noise = Eigen::VectorXd::Constant(50, 4.3e-12);
  noise[3] = -1e-13;
  const EnergyColorRange rest = energy_color_range(noise, material);
  EXPECT_TRUE(rest.at_rest);
  EXPECT_FALSE(rest.clipped_high);
  EXPECT_EQ(rest.fraction(4.3e-12), 0.0);
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  EXPECT_TRUE(energy_color_range(energy_densities(model, model.rest), model.material).at_rest);

  // Inverted triangles are reported and do not break the range.
  psi[5] = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(energy_color_range(psi, material).any_inverted);
}

TEST(ColorRange, ValuesPercentilesAndLog) {
  const Material material;
  Eigen::VectorXd psi(1001);
  for (int i = 0; i <= 1000; ++i) psi[i] = std::pow(10.0, -3.0 + 6.0 * i / 1000.0); // 1e-3 … 1e3
  // Values.
  EnergyColorRange r = energy_color_range(psi, material, parse_color_range("1, 10"));
  EXPECT_EQ(r.lo, 1.0);
  EXPECT_EQ(r.hi, 10.0);
  EXPECT_TRUE(r.clipped_low);
  EXPECT_TRUE(r.clipped_high);
  // Percentiles.
  r = energy_color_range(psi, material, parse_color_range("p0,p50"));
  EXPECT_NEAR(r.lo, 1e-3, 1e-12);
  EXPECT_NEAR(r.hi, 1.0, 1e-9);
  // Log: decades are evenly spaced on the colormap; the default range is [p2, p98].
  r = energy_color_range(psi, material, parse_color_range("", true));
  EXPECT_TRUE(r.log);
  EXPECT_NEAR(std::log10(r.lo), -3.0 + 0.02 * 6.0, 1e-6);
  EXPECT_NEAR(std::log10(r.hi), -3.0 + 0.98 * 6.0, 1e-6);
  r = energy_color_range(psi, material, parse_color_range("1e-2,1e2", true));
  EXPECT_NEAR(r.fraction(1e-1) - r.fraction(1e-2), r.fraction(1e2) - r.fraction(1e1), 1e-12);
  EXPECT_NEAR(r.fraction(1.0), 0.5, 1e-12);

  // Bad ranges name --range.
  for (const char* bad : {"1", "1,2,3", "2,1", "p2,98", "p-1,p50", "p10,p101", "a,b", "0,1e400"}) {
    try {
      (void)parse_color_range(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.path, "--range") << bad;
    }
  }
  EXPECT_THROW((void)parse_color_range("0,10", true), InputError); // log needs positive values
  EXPECT_EQ(parse_color_range("auto").mode, ColorScale::Mode::automatic);
}

TEST_F(RenderTest, AnOutlierNoLongerLeavesTheBodyDark) {
  // The bent bar plus one node pulled far: one very strained triangle pair.
  Eigen::VectorXd x = bent(model_);
  x[2 * 45] += 0.05;
  const std::string path = file("outlier.png");
  render_scene(scene_, model_, x, zero_controls(), path);
  const Image img = load_png(path);
  // The mesh's pixels: most are well above the bottom of the colormap (with the maximum as the
  // top they would nearly all be dark purple).
  const auto [bar_first, bar_last] = color_bar_columns(img);
  ASSERT_GT(bar_first, 0);
  const std::uint32_t bottom = packed(render_detail::viridis(0.0)), low = packed(render_detail::viridis(0.15));
  int mesh = 0, dark = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x0 = 0; x0 < bar_first - 20; ++x0) {
      const std::uint32_t p = img.at(x0, y);
      if (img.white(x0, y)) continue;
      ++mesh;
      dark += channel_distance(p, bottom) < 25 || channel_distance(p, low) < 25;
    }
  ASSERT_GT(mesh, 10000);
  EXPECT_LT(dark, mesh / 2) << dark << " dark of " << mesh;
}

TEST_F(RenderTest, ColorBarSitsNextToATallBody) {
  // A tall narrow body (0.1 wide, 1 tall): the bar is beside it, not at the picture's right edge.
  const Scene scene = parse_scene(R"({"mesh": {"bar": {"columns": 3, "rows": 30, "length": 0.1, "height": 1.0,
                                      "origin": [0, 0]}}})");
  const Model model = build_model(scene);
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) x[2 * i] += 0.02 * x[2 * i + 1] * x[2 * i + 1]; // bend it
  const std::string path = file("tall.png");
  render_scene(scene, model, x, Eigen::VectorXd::Zero(model.num_controls()), path);
  const Image img = load_png(path);
  const auto [bar_first, bar_last] = color_bar_columns(img);
  ASSERT_GT(bar_first, 0);
  const int body_right = rightmost_ink(img, bar_first - 30);
  ASSERT_GT(body_right, 0);
  EXPECT_LT(bar_first - body_right, 140) << "bar at " << bar_first << ", body ends at " << body_right;
  EXPECT_LT(bar_last, img.width - 300) << "the bar should not be pinned at the right edge";
}

TEST_F(RenderTest, WritesPdf) {
  const std::string path = file("scene.pdf");
  RenderOptions options;
  options.title = "pdf";
  render_scene(scene_, model_, bent(model_), zero_controls(), path, options);
  const std::string text = read_text(path);
  EXPECT_EQ(text.rfind("%PDF-", 0), 0u);
  EXPECT_NE(text.find("%%EOF"), std::string::npos);
  plot_convergence({{"a", {1.0, 0.1, 0.01}}}, file("plot.pdf"), "t");
  EXPECT_EQ(read_text(file("plot.pdf")).rfind("%PDF-", 0), 0u);
  std::vector<std::string> names = listing();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"plot.pdf", "scene.pdf"}));
}

TEST_F(RenderTest, LoadsAreArrows) {
  Scene scene = scene_;
  scene.loads.push_back({model_.num_nodes - 2, {0.0, -5.0}});
  const Model model = build_model(scene);
  RenderOptions on, off;
  off.draw_loads = false;
  render_scene(scene, model, model.rest, zero_controls(), file("load.png"), on);
  render_scene(scene, model, model.rest, zero_controls(), file("noload.png"), off);
  const int with = pixels_near(load_png(file("load.png")), render_detail::kLoad, 20);
  const int without = pixels_near(load_png(file("noload.png")), render_detail::kLoad, 20);
  // The arrow (kLoadArrowFraction × ~1.1 ≈ 0.13 long, ~130 px at this scale) and its legend sample.
  EXPECT_GT(with - without, 120) << with << " vs " << without;
}

TEST_F(RenderTest, LegendNamesHandlesPinsFeaturesAndTargets) {
  RenderOptions with, without;
  without.draw_legend = false;
  render_scene(scene_, model_, model_.rest, zero_controls(), file("legend.png"), with);
  render_scene(scene_, model_, model_.rest, zero_controls(), file("nolegend.png"), without);
  const Image a = load_png(file("legend.png")), b = load_png(file("nolegend.png"));
  // The legend sits under the color bar: its samples in the handle, feature and target colors.
  const auto [bar_first, bar_last] = color_bar_columns(a);
  ASSERT_GT(bar_first, 0);
  auto count_right = [&](const Image& img, const render_detail::Rgb& c) {
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = bar_first - 20; x < img.width; ++x) n += channel_distance(img.at(x, y), packed(c)) <= 12;
    return n;
  };
  for (const auto& c : {render_detail::kHandle, render_detail::kFeature, render_detail::kTarget, render_detail::kPin}) {
    EXPECT_GT(count_right(a, c), 8);
    EXPECT_LT(count_right(b, c), 3);
  }
}

TEST_F(RenderTest, ArrowsKeepTheirSizeOnLargeMotions) {
  // The body stretched 8× along x about its left end (and the right handle moved along): with
  // arrows fixed in world units they would shrink 8× on the picture.
  RenderOptions options;
  options.color_by_energy = false;
  options.draw_legend = false;
  render_scene(scene_, model_, model_.rest, zero_controls(), file("rest.png"), options);
  Eigen::VectorXd x = model_.rest, u = zero_controls();
  for (int i = 0; i < model_.num_nodes; ++i) x[2 * i] *= 8.0;
  u[model_.controls.handles[1].translation] = 7.0;
  render_scene(scene_, model_, x, u, file("stretched.png"), options);
  const int rest = pixels_near(load_png(file("rest.png")), render_detail::kHandle);
  const int stretched = pixels_near(load_png(file("stretched.png")), render_detail::kHandle);
  EXPECT_GT(rest, 300);
  EXPECT_GT(stretched, 0.6 * rest) << "rest " << rest << ", stretched " << stretched;
}

TEST_F(RenderTest, RestOverlayAxesAndScaleBar) {
  RenderOptions plain;
  plain.draw_legend = false;
  RenderOptions rest = plain, axes = plain;
  rest.draw_rest = true;
  axes.draw_axes = true;
  axes.draw_scale_bar = true;
  Eigen::VectorXd x = bent(model_);
  for (int i = 0; i < model_.num_nodes; ++i) x[2 * i + 1] -= 0.2; // well below the rest shape
  render_scene(scene_, model_, x, zero_controls(), file("plain.png"), plain);
  render_scene(scene_, model_, x, zero_controls(), file("rest.png"), rest);
  render_scene(scene_, model_, x, zero_controls(), file("axes.png"), axes);
  const Image a = load_png(file("plain.png")), r = load_png(file("rest.png")), b = load_png(file("axes.png"));
  // Gray (r = g = b), not white: the dashed outline, the frame, ticks and labels.
  auto gray = [](std::uint32_t p) {
    const int cr = (p >> 16) & 0xFF, cg = (p >> 8) & 0xFF, cb = p & 0xFF;
    return std::max({cr, cg, cb}) - std::min({cr, cg, cb}) < 8 && cr < 230;
  };
  auto count_gray = [&](const Image& img, int x0, int x1) {
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int xx = x0; xx < x1; ++xx) n += gray(img.at(xx, y));
    return n;
  };
  // The rest outline: ~2000 px of dashed line where the plain picture has white.
  EXPECT_GT(count_gray(r, 0, 1000) - count_gray(a, 0, 1000), 600);
  // The axes' frame: a column near the left edge that is gray almost from top to bottom.
  int best_b = 0, best_a = 0;
  for (int xx = 40; xx < 90; ++xx) {
    best_b = std::max(best_b, count_gray(b, xx, xx + 1));
    best_a = std::max(best_a, count_gray(a, xx, xx + 1));
  }
  EXPECT_GT(best_b, b.height / 2);
  EXPECT_LT(best_a, b.height / 4);
}

TEST(ColorRange, ASignedFieldOfNegativeValuesIsNotAtRest) {
  // A compressive stress: every value < 0. Its maximum is ≤ 0, but it is not round-off.
  Eigen::VectorXd sigma(5);
  sigma << -40.0, -30.0, -20.0, -10.0, -5.0;
  const EnergyColorRange r = color_range(sigma, parse_color_range("p0,p100"), 1e-6);
  EXPECT_FALSE(r.at_rest);
  EXPECT_DOUBLE_EQ(r.lo, -40.0);
  EXPECT_DOUBLE_EQ(r.hi, -5.0);
  EXPECT_FALSE(r.clipped_low); // the ends themselves are inside the range
  EXPECT_FALSE(r.clipped_high);
  EXPECT_NEAR(r.fraction(-22.5), 0.5, 1e-12);
  // Values within the round-off of zero on both sides are at rest.
  Eigen::VectorXd noise(3);
  noise << -1e-8, 2e-8, 0.0;
  EXPECT_TRUE(color_range(noise, parse_color_range("p2,p98"), 1e-6).at_rest);
}

TEST(ColorRange, LogOfASignedFieldIsASymmetricLogWhoseTicksReadBack) {
  // A stress component from −80 (compression) to +40 (tension) and zeros: under log, the negative
  // values are no longer all the bottom color.
  Eigen::VectorXd sigma(121);
  for (int i = 0; i < 121; ++i) sigma[i] = i - 80.0;
  const EnergyColorRange r = color_range(sigma, parse_color_range("", true), 1e-6);
  ASSERT_TRUE(r.symlog);
  EXPECT_FALSE(r.at_rest);
  // Symmetric about 0 (the larger |end| of the [2nd, 98th] percentile range), 0 at the middle.
  EXPECT_DOUBLE_EQ(r.lo, -r.hi);
  EXPECT_NEAR(r.hi, 77.6, 1e-9);
  EXPECT_DOUBLE_EQ(r.fraction(0.0), 0.5);
  EXPECT_NEAR(r.fraction(-10.0), 1.0 - r.fraction(10.0), 1e-12);
  EXPECT_LT(r.fraction(-40.0), r.fraction(-10.0));
  EXPECT_LT(r.fraction(-10.0), r.fraction(-1.0));
  EXPECT_LT(r.fraction(-1.0), 0.5);
  // The linear threshold: within [10⁻³, 10⁻¹] of the range's end (here the 2nd percentile of |v|, 2).
  EXPECT_NEAR(r.linear_threshold, 2.0, 1e-9);
  EXPECT_TRUE(r.clipped_low);
  // The legend's ticks: 0 and ±decades, and each reads back its own signed value.
  const std::vector<double> ticks = color_bar_ticks(r);
  EXPECT_EQ(ticks, (std::vector<double>{-10.0, 0.0, 10.0}));
  double last = -1.0;
  for (double v : ticks) {
    const double t = r.fraction(v);
    EXPECT_GT(t, last) << v;
    last = t;
    EXPECT_NEAR(r.value_at(t), v, 1e-9 * std::max(1.0, std::abs(v))) << v;
  }
  EXPECT_NEAR(r.value_at(0.0), r.lo, 1e-9);
  EXPECT_NEAR(r.value_at(1.0), r.hi, 1e-9);
  // A values range straddling 0 is a symmetric log too (each side on its half of the map); a
  // positive field under log stays log10.
  const EnergyColorRange v = color_range(sigma, parse_color_range("-100,10", true), 1e-6);
  EXPECT_TRUE(v.symlog);
  EXPECT_DOUBLE_EQ(v.fraction(-100.0), 0.0);
  EXPECT_DOUBLE_EQ(v.fraction(10.0), 1.0);
  EXPECT_DOUBLE_EQ(v.fraction(0.0), 0.5);
  EXPECT_TRUE(v.clipped_high);
  EXPECT_FALSE(v.clipped_low);
  Eigen::VectorXd psi(3);
  psi << 1.0, 10.0, 100.0;
  EXPECT_FALSE(color_range(psi, parse_color_range("", true), 1e-6).symlog);
  EXPECT_THROW((void)parse_color_range("-5,-1", true), InputError);
  EXPECT_NO_THROW((void)parse_color_range("-5,5", true));
}

TEST_F(RenderTest, LogOfASignedFieldShowsCompressionApartFromZero) {
  // Compressed (−50) on the left third of the bar, unloaded (0) in the middle, stretched (+50) on
  // the right; colored by that field under --log.
  Eigen::VectorXd field(static_cast<Eigen::Index>(model_.triangles.size()));
  for (size_t t = 0; t < model_.triangles.size(); ++t) {
    double cx = 0.0;
    for (int k = 0; k < 3; ++k) cx += model_.rest[2 * model_.triangles[t][k]] / 3.0;
    field[static_cast<Eigen::Index>(t)] = cx < 1.0 / 3.0 ? -50.0 : cx < 2.0 / 3.0 ? 0.0 : 50.0;
  }
  RenderOptions options;
  options.field = field;
  options.field_label = "Cauchy stress \u03C3_xx";
  options.field_unit = "[force/length]";
  options.field_round_off = 1e-6;
  options.color_scale = parse_color_range("", true);
  options.draw_edges = false;
  const std::string path = file("symlog.png");
  render_scene(scene_, model_, model_.rest, zero_controls(), path, options);
  const Image img = load_png(path);
  const EnergyColorRange r = color_range(field, options.color_scale, options.field_round_off);
  ASSERT_TRUE(r.symlog);
  const std::uint32_t compressed = packed(render_detail::cool_warm(r.fraction(-50.0)));
  const std::uint32_t zero = packed(render_detail::cool_warm(r.fraction(0.0)));
  const std::uint32_t stretched = packed(render_detail::cool_warm(r.fraction(50.0)));
  EXPECT_GT(channel_distance(compressed, zero), 100);
  EXPECT_GT(channel_distance(stretched, zero), 100);
  EXPECT_GT(channel_distance(compressed, stretched), 100);
  // Each of the three colors covers a good part of the mesh (the bar is ~1000 × 90 px).
  int n_compressed = 0, n_zero = 0, n_stretched = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width - 200; ++x) {
      const std::uint32_t p = img.at(x, y);
      n_compressed += channel_distance(p, compressed) < 6;
      n_zero += channel_distance(p, zero) < 6;
      n_stretched += channel_distance(p, stretched) < 6;
    }
  EXPECT_GT(n_compressed, 10000);
  EXPECT_GT(n_zero, 10000);
  EXPECT_GT(n_stretched, 10000);
}
