/// @file render.cpp
/// Cairo pictures of scenes and convergence plots. Drawing happens in pixel coordinates through an
/// explicit world→pixel View (instead of a cairo transform) so line widths, dots and text keep their
/// pixel size whatever the scene's scale.

#include "softmanip/render.hpp"

#include "render/colormap.hpp"
#include "softmanip/energy.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace softmanip {
namespace {

using render_detail::Rgb;
// The scene palette shared with the viewer (colormap.hpp).
using render_detail::kCable;
using render_detail::kCavity;
using render_detail::kCavityFillAlpha;
using render_detail::kCorrespondence;
using render_detail::kFixedHandle;
using render_detail::kFeature;
using render_detail::kFeatureOutline;
using render_detail::kHandle;
using render_detail::kInverted;
using render_detail::kPin;
using render_detail::kTarget;
using render_detail::kText;
using render_detail::kWhite;
using Eigen::Vector2d;

// ───────────────────────────── output: format, atomic write ─────────────────────────────

enum class PictureFormat { png, svg };

/// The format named by the path's extension (case-insensitive). Checked before anything is created.
PictureFormat picture_format(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::string lower = ext;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == ".png") return PictureFormat::png;
  if (lower == ".svg") return PictureFormat::svg;
  throw InputError("--output", "unsupported picture format '" + ext + "': use .png or .svg");
}

InputError cannot_write(const std::string& path, const std::string& reason) {
  return InputError("--output", "cannot write '" + path + "': " + reason);
}

/// Where cairo's stream callbacks write; remembers the first errno so the message says why.
struct Sink {
  std::FILE* file = nullptr;
  int error = 0;
};

cairo_status_t write_to_sink(void* closure, const unsigned char* data, unsigned int length) {
  auto* sink = static_cast<Sink*>(closure);
  if (sink->error != 0) return CAIRO_STATUS_WRITE_ERROR;
  if (std::fwrite(data, 1, length, sink->file) != length) {
    sink->error = errno != 0 ? errno : EIO;
    return CAIRO_STATUS_WRITE_ERROR;
  }
  return CAIRO_STATUS_SUCCESS;
}

/// A uniquely named sibling "<dest>.tmp-XXXXXX" of the destination. It is renamed onto the
/// destination by commit(); if anything throws first, the destructor removes it, so a failed
/// render never leaves a partial picture (nor a stray temporary) behind. Same directory as the
/// destination so that the rename is atomic (same file system).
class TempFile {
public:
  explicit TempFile(std::string dest) : dest_(std::move(dest)) {
    std::string name = dest_ + ".tmp-XXXXXX";
    const int fd = ::mkstemp(name.data());
    if (fd < 0) throw cannot_write(dest_, std::strerror(errno));
    name_ = name;
    // mkstemp creates the file private (0600); a picture is ordinary output, readable by others.
    ::fchmod(fd, 0644);
    file_ = ::fdopen(fd, "wb");
    if (file_ == nullptr) {
      const int err = errno;
      ::close(fd);
      throw cannot_write(dest_, std::strerror(err)); // the destructor removes name_
    }
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (file_ != nullptr) std::fclose(file_);
    if (!name_.empty()) std::remove(name_.c_str());
  }

  std::FILE* file() const { return file_; }

  void commit() {
    const bool flushed = std::fflush(file_) == 0 && std::ferror(file_) == 0;
    const int flush_err = errno;
    const bool closed = std::fclose(file_) == 0;
    const int close_err = errno;
    file_ = nullptr;
    if (!flushed) throw cannot_write(dest_, std::strerror(flush_err != 0 ? flush_err : EIO));
    if (!closed) throw cannot_write(dest_, std::strerror(close_err));
    if (std::rename(name_.c_str(), dest_.c_str()) != 0) throw cannot_write(dest_, std::strerror(errno));
    name_.clear();
  }

private:
  std::string dest_;
  std::string name_;
  std::FILE* file_ = nullptr;
};

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

using DrawFn = std::function<void(cairo_t*)>;

/// Runs `draw` on a fresh context of `surface`; returns the first cairo error, if any.
cairo_status_t draw_on(cairo_surface_t* surface, const DrawFn& draw) {
  ContextPtr cr(cairo_create(surface));
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS) return cairo_status(cr.get());
  draw(cr.get());
  return cairo_status(cr.get());
}

/// Draws a width × height picture (pixels for PNG, points for SVG) and writes it atomically.
void write_picture(const std::string& path, PictureFormat format, int width, int height, const DrawFn& draw) {
  TempFile tmp(path);
  Sink sink{tmp.file()};
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  {
    // The surface dies before tmp: an SVG surface flushes into the stream when finished.
    SurfacePtr surface;
    if (format == PictureFormat::png) {
      surface.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height));
      status = cairo_surface_status(surface.get());
      if (status == CAIRO_STATUS_SUCCESS) status = draw_on(surface.get(), draw);
      if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_write_to_png_stream(surface.get(), write_to_sink, &sink);
    } else {
      surface.reset(cairo_svg_surface_create_for_stream(write_to_sink, &sink, width, height));
      status = cairo_surface_status(surface.get());
      if (status == CAIRO_STATUS_SUCCESS) status = draw_on(surface.get(), draw);
      cairo_surface_finish(surface.get());
      if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_status(surface.get());
    }
  }
  if (status != CAIRO_STATUS_SUCCESS)
    throw cannot_write(path, sink.error != 0 ? std::strerror(sink.error) : cairo_status_to_string(status));
  tmp.commit();
}

void check_size(int width, int height) {
  // Cairo's limit for image surfaces is 32767 pixels per side.
  constexpr int kMaxSide = 32767;
  if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide)
    throw InputError("--size", "picture size must be between 1 and " + std::to_string(kMaxSide) + " per side, got " +
                                   std::to_string(width) + " x " + std::to_string(height));
}

// ───────────────────────────── drawing helpers ─────────────────────────────

void set_color(cairo_t* cr, const Rgb& c, double alpha = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

/// Triangle edges: a mid-dark gray, drawn semi-transparent, is the one shade that still reads on
/// both ends of viridis (near-black purple and light yellow).
constexpr Rgb kEdge{0.45, 0.45, 0.45};
constexpr Rgb kPlainFill{0.70, 0.78, 0.88};   ///< triangles when not colored by energy
constexpr Rgb kAxis{0.20, 0.20, 0.20};
constexpr Rgb kGrid{0.88, 0.88, 0.88};
constexpr Rgb kMinorGrid{0.94, 0.94, 0.94};

void select_font(cairo_t* cr, double size, bool bold = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double text_width(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  return e.x_advance;
}

/// Draws text with its anchor at (x, y): ax = 0 / 0.5 / 1 for left / center / right, and y is the
/// vertical center of the font's capital height when centered_y, else the baseline.
void draw_text(cairo_t* cr, const std::string& text, double x, double y, double ax, bool centered_y = true) {
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double w = text_width(cr, text);
  // Ascent includes accents; ~0.72 of it is the capital height of common sans fonts.
  const double baseline = centered_y ? y + 0.36 * fe.ascent : y;
  cairo_move_to(cr, x - ax * w, baseline);
  cairo_show_text(cr, text.c_str());
}

/// A number for a tick label: "0" for zero, else 3 significant digits with a compact exponent
/// ("5.36e3", "1.02e-6" rather than printf's "5.36e+03").
std::string format_number(double v) {
  if (v == 0.0) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  std::string text = buf;
  const size_t e = text.find('e');
  if (e == std::string::npos) return text;
  std::string mantissa = text.substr(0, e), exponent = text.substr(e + 1);
  const bool negative = exponent[0] == '-';
  if (exponent[0] == '-' || exponent[0] == '+') exponent.erase(0, 1);
  exponent.erase(0, std::min(exponent.find_first_not_of('0'), exponent.size() - 1));
  return mantissa + "e" + (negative ? "-" : "") + exponent;
}

void circle(cairo_t* cr, const Vector2d& p, double radius) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, p.x(), p.y(), radius, 0.0, 2.0 * std::numbers::pi);
}

// ───────────────────────────── scene view ─────────────────────────────

/// Reference picture size: pixel constants below are for 1200 × 700 and scale with the picture.
constexpr double kReferenceWidth = 1200.0, kReferenceHeight = 700.0;

/// Pixel sizes scaled with the picture so a 2400 × 1400 render looks like a sharper 1200 × 700.
struct Style {
  double ui = 1.0;
  double px(double v) const { return v * ui; }
};

Style style_for(int width, int height) {
  return {std::clamp(std::min(width / kReferenceWidth, height / kReferenceHeight), 0.4, 4.0)};
}

struct Box {
  Vector2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vector2d hi = -lo;
  void extend(const Vector2d& p) {
    if (!p.allFinite()) return; // a diverged node must not blow up the view of everything else
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool empty() const { return !(lo.x() <= hi.x()); }
  double extent() const { return empty() ? 0.0 : (hi - lo).maxCoeff(); }
};

/// World (y up) → pixel (y down) map with uniform scale.
struct View {
  double scale = 1.0;
  Vector2d world_center = Vector2d::Zero();
  Vector2d pixel_center = Vector2d::Zero();
  Vector2d operator()(const Vector2d& p) const {
    return {pixel_center.x() + scale * (p.x() - world_center.x()), pixel_center.y() - scale * (p.y() - world_center.y())};
  }
};

/// Fits `box` plus margin into the pixel rectangle [left, right] × [top, bottom], centered.
View fit_view(const Box& box, double left, double top, double right, double bottom) {
  View view;
  view.pixel_center = {0.5 * (left + right), 0.5 * (top + bottom)};
  if (box.empty()) return view;
  double extent = box.extent();
  if (!(extent > 0.0)) extent = 1.0; // a single point: any scale works
  const Vector2d size = (box.hi - box.lo).array() + 2.0 * kViewMargin * extent;
  view.scale = std::min((right - left) / size.x(), (bottom - top) / size.y());
  view.world_center = 0.5 * (box.lo + box.hi);
  return view;
}

Vector2d point(const Eigen::VectorXd& stacked, int i) { return stacked.segment<2>(2 * i); }

/// One movable handle drawn as an arrow from its deformed center c + t along its rotated "up"
/// R(θ)(0, 1); a fixed handle as a clamp marker at its rest center (no arrow).
struct HandleArrow {
  Vector2d base;
  Vector2d tip;
};

/// The arrows of the movable handles: tip = c + t + R(θ)(0, L), t and θ read from u through
/// model.controls. The viewer lets users drag the tip to rotate a handle, so this is the one
/// definition of where the tip is: L = kArrowLengthFraction × the larger extent of the rest mesh's
/// bounding box. It is taken from the rest mesh, not the current view, so the arrow keeps its
/// length from frame to frame while the body deforms.
std::vector<HandleArrow> handle_arrows(const Model& model, const Eigen::VectorXd& u) {
  Box rest;
  for (int i = 0; i < model.num_nodes; ++i) rest.extend(point(model.rest, i));
  const double length = kArrowLengthFraction * (rest.extent() > 0.0 ? rest.extent() : 1.0);
  std::vector<HandleArrow> arrows;
  for (int h = 0; h < model.num_handles(); ++h) {
    const ControlLayout::HandleSlots& slots = model.controls.handles[h];
    if (!slots.movable()) continue;
    const Vector2d base = model.handle_centers[h] + u.segment<2>(slots.translation);
    arrows.push_back({base, base + rotation(u[slots.angle]) * Vector2d(0.0, length)});
  }
  return arrows;
}

/// A cable or cavity as drawn: its polyline at x, the value of its control and the label.
struct ActuatorShape {
  bool cable = true;            ///< else a cavity
  bool closed = false;
  std::vector<Vector2d> points; ///< world
  double value = 0.0;           ///< tension or pressure
  std::string label;            ///< "T = 3.2", "p = 120"
};

/// Everything the scene picture shows, in world coordinates, computed before any drawing.
struct SceneContent {
  const Model* model = nullptr;
  const Eigen::VectorXd* x = nullptr;
  Eigen::VectorXd anchors;             ///< p′ per pin (pin_anchors)
  std::vector<HandleArrow> arrows;     ///< movable handles
  std::vector<Vector2d> clamps;        ///< rest centers of the fixed handles
  std::vector<ActuatorShape> actuators;
  double force_scale = 1.0;            ///< body weight: the tension at which a cable is half as heavy as it gets
  std::vector<Vector2d> features;      ///< s_f(x)
  std::vector<Vector2d> targets;
  Eigen::VectorXd psi;                 ///< Ψ per triangle; empty when not colored by energy
};

SceneContent scene_content(const Scene& scene, const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                           const RenderOptions& options) {
  if (x.size() != model.num_dofs())
    throw std::invalid_argument("render_scene: x has " + std::to_string(x.size()) + " entries, expected " +
                                std::to_string(model.num_dofs()));
  if (u.size() != model.num_controls())
    throw std::invalid_argument("render_scene: u has " + std::to_string(u.size()) + " entries, expected " +
                                std::to_string(model.num_controls()));
  SceneContent c;
  c.model = &model;
  c.x = &x;
  c.anchors = pin_anchors(model, u);
  c.arrows = handle_arrows(model, u);
  for (int h = 0; h < model.num_handles(); ++h)
    if (!model.controls.handles[h].movable()) c.clamps.push_back(model.handle_centers[h]);
  c.force_scale = body_weight(model, scene.gravity);
  for (size_t a = 0; a < model.actuators.size(); ++a) {
    const Actuator& act = *model.actuators[a];
    ActuatorShape shape;
    shape.cable = std::string(act.kind()) == "cable";
    shape.closed = act.closed();
    shape.points = act.polyline(x);
    // Cables and cavities own one control each (their tension / pressure), read through the layout.
    const std::vector<int>& slots = model.controls.actuators[a];
    shape.value = slots.empty() ? 0.0 : u[slots.front()];
    shape.label = std::string(shape.cable ? "T = " : "p = ") + format_number(shape.value);
    c.actuators.push_back(std::move(shape));
  }
  const size_t F = std::min(scene.features.size(), scene.targets.size());
  for (size_t f = 0; f < F; ++f) {
    c.features.push_back(scene.features[f].position(x));
    c.targets.push_back(scene.targets[f]);
  }
  if (options.color_by_energy) c.psi = energy_densities(model, x);
  return c;
}

/// What the view must fit: nodes always, the rest only when drawn.
Box content_box(const SceneContent& c, const RenderOptions& options) {
  Box box;
  for (int i = 0; i < c.model->num_nodes; ++i) box.extend(point(*c.x, i));
  if (options.draw_pins)
    for (int j = 0; j < static_cast<int>(c.anchors.size() / 2); ++j) box.extend(point(c.anchors, j));
  if (options.draw_handles) {
    for (const HandleArrow& a : c.arrows) {
      box.extend(a.base);
      box.extend(a.tip);
    }
    for (const Vector2d& p : c.clamps) box.extend(p);
  }
  if (options.draw_actuators)
    for (const ActuatorShape& a : c.actuators)
      for (const Vector2d& p : a.points) box.extend(p); // a cable's pull point may lie off the body
  if (options.draw_features) {
    for (const Vector2d& p : c.features) box.extend(p);
    for (const Vector2d& p : c.targets) box.extend(p);
  }
  return box;
}

/// Color scale of Ψ: [0, max finite Ψ]. Ψ ≥ 0 for neo-Hookean, so 0 is the natural floor (tiny
/// negative values are rounding). At rest Ψ is pure rounding noise of size ~μ·ε, so the top is
/// at least kMinEnergyRangeFactor · max(μ, κ) — otherwise noise would be stretched over the whole
/// colormap and the rest shape would look like confetti.
constexpr double kMinEnergyRangeFactor = 1e-9;

struct EnergyRange {
  double lo = 0.0, hi = 1.0;
  bool any_inverted = false;
};

EnergyRange energy_range(const Eigen::VectorXd& psi, const Material& material) {
  EnergyRange r;
  double top = 0.0;
  for (double v : psi) {
    if (std::isfinite(v)) top = std::max(top, v);
    else r.any_inverted = true;
  }
  r.hi = std::max(top, kMinEnergyRangeFactor * std::max({material.mu, material.kappa, 1.0}));
  return r;
}

Rgb triangle_color(double psi, const EnergyRange& range) {
  if (!std::isfinite(psi)) return kInverted;
  return render_detail::viridis((psi - range.lo) / (range.hi - range.lo));
}

void triangle_path(cairo_t* cr, const View& view, const Eigen::VectorXd& x, const std::array<int, 3>& t) {
  const Vector2d a = view(point(x, t[0])), b = view(point(x, t[1])), c = view(point(x, t[2]));
  cairo_move_to(cr, a.x(), a.y());
  cairo_line_to(cr, b.x(), b.y());
  cairo_line_to(cr, c.x(), c.y());
  cairo_close_path(cr);
}

bool finite_triangle(const Eigen::VectorXd& x, const std::array<int, 3>& t) {
  return point(x, t[0]).allFinite() && point(x, t[1]).allFinite() && point(x, t[2]).allFinite();
}

void draw_triangles(cairo_t* cr, const View& view, const SceneContent& c, const EnergyRange& range, const Style& s) {
  const Model& m = *c.model;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (!finite_triangle(*c.x, m.triangles[t])) continue;
    triangle_path(cr, view, *c.x, m.triangles[t]);
    set_color(cr, c.psi.size() > 0 ? triangle_color(c.psi[static_cast<Eigen::Index>(t)], range) : kPlainFill);
    // Stroking each triangle in its own color covers the hairline seams anti-aliasing leaves
    // between separately filled neighbours (visible when edges are off).
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, s.px(0.6));
    cairo_stroke(cr);
  }
}

void draw_edges(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  // One path, one stroke: shared edges are drawn once, so they do not get darker than the others.
  for (const auto& t : c.model->triangles)
    if (finite_triangle(*c.x, t)) triangle_path(cr, view, *c.x, t);
  set_color(cr, kEdge, 0.8);
  cairo_set_line_width(cr, s.px(0.7));
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_stroke(cr);
}

void draw_pins(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  const auto& pins = c.model->pins;
  set_color(cr, kPin, 0.8);
  cairo_set_line_width(cr, s.px(1.0));
  for (size_t j = 0; j < pins.size(); ++j) {
    const Vector2d a = view(point(c.anchors, static_cast<int>(j))), n = view(point(*c.x, pins[j].node));
    if (!a.allFinite() || !n.allFinite()) continue;
    cairo_move_to(cr, a.x(), a.y());
    cairo_line_to(cr, n.x(), n.y());
  }
  cairo_stroke(cr);
  set_color(cr, kPin);
  for (size_t j = 0; j < pins.size(); ++j) {
    const Vector2d a = view(point(c.anchors, static_cast<int>(j)));
    if (a.allFinite()) circle(cr, a, s.px(2.6));
  }
  cairo_fill(cr);
}

void draw_arrow(cairo_t* cr, const Vector2d& base, const Vector2d& tip, const Style& s) {
  const Vector2d d = tip - base;
  const double len = d.norm();
  if (!(len > 0.0)) return;
  const Vector2d dir = d / len, normal(-dir.y(), dir.x());
  const double head = std::min(s.px(16.0), 0.5 * len); // short arrows keep a visible shaft
  const Vector2d neck = tip - head * dir;
  set_color(cr, kHandle);
  cairo_set_line_width(cr, s.px(3.0));
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_move_to(cr, base.x(), base.y());
  cairo_line_to(cr, neck.x(), neck.y());
  cairo_stroke(cr);
  const Vector2d l = neck + 0.45 * head * normal, r = neck - 0.45 * head * normal;
  cairo_move_to(cr, tip.x(), tip.y());
  cairo_line_to(cr, l.x(), l.y());
  cairo_line_to(cr, r.x(), r.y());
  cairo_close_path(cr);
  cairo_fill(cr);
}

void draw_handles(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const HandleArrow& a : c.arrows) {
    const Vector2d base = view(a.base), tip = view(a.tip);
    if (!base.allFinite() || !tip.allFinite()) continue;
    draw_arrow(cr, base, tip, s);
    circle(cr, base, s.px(6.0));
    set_color(cr, kWhite);
    cairo_fill_preserve(cr);
    set_color(cr, kHandle);
    cairo_set_line_width(cr, s.px(2.5));
    cairo_stroke(cr);
  }
}

/// Fixed handles: a gray square with diagonal hatching at the rest center (a clamp: no arrow,
/// nothing to drag).
void draw_clamps(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  const double r = s.px(7.0);
  for (const Vector2d& w : c.clamps) {
    const Vector2d p = view(w);
    if (!p.allFinite()) continue;
    cairo_rectangle(cr, p.x() - r, p.y() - r, 2.0 * r, 2.0 * r);
    set_color(cr, kWhite);
    cairo_fill(cr);
    // Hatching at 45°, clipped to the square.
    cairo_save(cr);
    cairo_rectangle(cr, p.x() - r, p.y() - r, 2.0 * r, 2.0 * r);
    cairo_clip(cr);
    for (int k = -3; k <= 3; ++k) {
      const double o = k * 0.6 * r;
      cairo_move_to(cr, p.x() - r + o, p.y() + r);
      cairo_line_to(cr, p.x() + r + o, p.y() - r);
    }
    set_color(cr, kFixedHandle);
    cairo_set_line_width(cr, s.px(1.3));
    cairo_stroke(cr);
    cairo_restore(cr);
    cairo_rectangle(cr, p.x() - r, p.y() - r, 2.0 * r, 2.0 * r);
    set_color(cr, kFixedHandle);
    cairo_set_line_width(cr, s.px(2.2));
    cairo_stroke(cr);
  }
}

bool finite_points(const std::vector<Vector2d>& points) {
  for (const Vector2d& p : points)
    if (!p.allFinite()) return false;
  return !points.empty();
}

void actuator_path(cairo_t* cr, const View& view, const ActuatorShape& a) {
  for (size_t k = 0; k < a.points.size(); ++k) {
    const Vector2d p = view(a.points[k]);
    if (k == 0) cairo_move_to(cr, p.x(), p.y());
    else cairo_line_to(cr, p.x(), p.y());
  }
  if (a.closed) cairo_close_path(cr);
}

/// Cavities under the pins and cables: translucent fill, solid outline.
void draw_cavities(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const ActuatorShape& a : c.actuators) {
    if (a.cable || !finite_points(a.points)) continue;
    actuator_path(cr, view, a);
    set_color(cr, kCavity, kCavityFillAlpha);
    cairo_fill_preserve(cr);
    set_color(cr, kCavity);
    cairo_set_line_width(cr, s.px(2.2));
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
  }
}

/// Cables: a polyline from the pull point (when there is one) through the body points, wider with
/// tension (cable_line_width), the body points marked with small dots.
void draw_cables(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const ActuatorShape& a : c.actuators) {
    if (!a.cable || !finite_points(a.points)) continue;
    actuator_path(cr, view, a);
    set_color(cr, kCable);
    cairo_set_line_width(cr, s.px(render_detail::cable_line_width(a.value, c.force_scale)));
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_stroke(cr);
    for (const Vector2d& w : a.points) circle(cr, view(w), s.px(3.0));
    cairo_fill(cr);
  }
}

/// Where an actuator's label goes (pixels): a cable's above the middle of its polyline (by arc
/// length), a cavity's at the centroid of its loop.
Vector2d label_anchor(const View& view, const ActuatorShape& a, const Style& s) {
  std::vector<Vector2d> p;
  for (const Vector2d& w : a.points) p.push_back(view(w));
  if (!a.cable) {
    Vector2d sum = Vector2d::Zero();
    for (const Vector2d& q : p) sum += q;
    return sum / static_cast<double>(p.size());
  }
  double total = 0.0;
  for (size_t k = 0; k + 1 < p.size(); ++k) total += (p[k + 1] - p[k]).norm();
  double walked = 0.0;
  for (size_t k = 0; k + 1 < p.size(); ++k) {
    const double len = (p[k + 1] - p[k]).norm();
    if (walked + len >= 0.5 * total && len > 0.0) {
      const Vector2d mid = p[k] + (0.5 * total - walked) / len * (p[k + 1] - p[k]);
      return mid - Vector2d(0.0, s.px(14.0));
    }
    walked += len;
  }
  return p.front() - Vector2d(0.0, s.px(14.0));
}

/// The labels "T = …" and "p = …": tags (white boxes outlined in the actuator's color, text in a
/// darker shade of it) over everything else, so they read on any mesh color.
void draw_actuator_labels(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  select_font(cr, s.px(14.0), true);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  for (const ActuatorShape& a : c.actuators) {
    if (!finite_points(a.points)) continue;
    const Vector2d p = label_anchor(view, a, s);
    const double w = text_width(cr, a.label), h = 0.72 * fe.ascent, pad = s.px(4.0);
    cairo_rectangle(cr, p.x() - 0.5 * w - pad, p.y() - 0.5 * h - pad, w + 2.0 * pad, h + 2.0 * pad);
    set_color(cr, kWhite, 0.88);
    cairo_fill_preserve(cr);
    const Rgb color = a.cable ? kCable : kCavity;
    set_color(cr, color);
    cairo_set_line_width(cr, s.px(1.2));
    cairo_stroke(cr);
    set_color(cr, render_detail::darker(color));
    draw_text(cr, a.label, p.x(), p.y(), 0.5);
  }
}

void draw_features(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  // Dashed correspondence lines under the markers.
  const double dash[] = {s.px(5.0), s.px(4.0)};
  cairo_set_dash(cr, dash, 2, 0.0);
  cairo_set_line_width(cr, s.px(1.2));
  set_color(cr, kCorrespondence);
  for (size_t f = 0; f < c.features.size(); ++f) {
    const Vector2d a = view(c.features[f]), b = view(c.targets[f]);
    if (!a.allFinite() || !b.allFinite()) continue;
    cairo_move_to(cr, a.x(), a.y());
    cairo_line_to(cr, b.x(), b.y());
  }
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
  // Targets are rings and features filled dots inside them, so both stay visible when they coincide.
  for (const Vector2d& t : c.targets) {
    const Vector2d p = view(t);
    if (!p.allFinite()) continue;
    circle(cr, p, s.px(7.5));
    set_color(cr, kTarget);
    cairo_set_line_width(cr, s.px(2.2));
    cairo_stroke(cr);
  }
  for (const Vector2d& f : c.features) {
    const Vector2d p = view(f);
    if (!p.allFinite()) continue;
    circle(cr, p, s.px(4.2));
    set_color(cr, kFeature);
    cairo_fill_preserve(cr);
    set_color(cr, kFeatureOutline);
    cairo_set_line_width(cr, s.px(1.0));
    cairo_stroke(cr);
  }
}

/// Pixel width reserved at the right for the color bar, and height at the top for the title.
constexpr double kColorBarStrip = 150.0;
constexpr double kTitleStrip = 44.0;

/// Vertical viridis bar with min/max labels; a magenta swatch below it when triangles are inverted.
void draw_color_bar(cairo_t* cr, const EnergyRange& range, double width, double height, const Style& s) {
  const double x0 = width - s.px(kColorBarStrip) + s.px(44.0), bar_w = s.px(18.0);
  const double top = 0.2 * height, bottom = 0.8 * height;
  cairo_pattern_t* gradient = cairo_pattern_create_linear(0.0, bottom, 0.0, top);
  const auto& table = render_detail::kViridis;
  for (size_t i = 0; i < table.size(); ++i)
    cairo_pattern_add_color_stop_rgb(gradient, static_cast<double>(i) / static_cast<double>(table.size() - 1),
                                     table[i].r, table[i].g, table[i].b);
  cairo_rectangle(cr, x0, top, bar_w, bottom - top);
  cairo_set_source(cr, gradient);
  cairo_fill_preserve(cr);
  cairo_pattern_destroy(gradient);
  set_color(cr, kAxis);
  cairo_set_line_width(cr, s.px(1.0));
  cairo_stroke(cr);

  select_font(cr, s.px(13.0));
  for (const auto& [value, y] : {std::pair{range.hi, top}, std::pair{range.lo, bottom}}) {
    cairo_move_to(cr, x0 + bar_w, y);
    cairo_line_to(cr, x0 + bar_w + s.px(5.0), y);
    set_color(cr, kAxis);
    cairo_stroke(cr);
    set_color(cr, kText);
    draw_text(cr, format_number(value), x0 + bar_w + s.px(8.0), y, 0.0);
  }

  // The label runs upward along the bar's left side.
  cairo_save(cr);
  cairo_translate(cr, x0 - s.px(14.0), 0.5 * (top + bottom));
  cairo_rotate(cr, -std::numbers::pi / 2.0);
  select_font(cr, s.px(14.0));
  set_color(cr, kText);
  draw_text(cr, "energy density \u03A8", 0.0, 0.0, 0.5);
  cairo_restore(cr);

  if (range.any_inverted) {
    const double y = bottom + s.px(26.0);
    cairo_rectangle(cr, x0, y - s.px(7.0), bar_w, s.px(14.0));
    set_color(cr, kInverted);
    cairo_fill(cr);
    select_font(cr, s.px(13.0));
    set_color(cr, kText);
    draw_text(cr, "inverted", x0 + bar_w + s.px(8.0), y, 0.0);
  }
}

/// Legend entries under the color bar for what else the picture shows: cables, cavities, clamps.
void draw_actuator_legend(cairo_t* cr, const SceneContent& c, const RenderOptions& options, double width,
                          double height, const Style& s) {
  bool cables = false, cavities = false;
  for (const ActuatorShape& a : c.actuators) (a.cable ? cables : cavities) = true;
  const bool clamps = options.draw_handles && !c.clamps.empty();
  if (!options.draw_actuators) cables = cavities = false;
  const double x0 = width - s.px(kColorBarStrip) + s.px(20.0), sample = s.px(26.0);
  double y = 0.8 * height + s.px(56.0);
  select_font(cr, s.px(13.0));
  auto label = [&](const char* text) {
    set_color(cr, kText);
    draw_text(cr, text, x0 + sample + s.px(8.0), y, 0.0);
    y += s.px(22.0);
  };
  if (cables) {
    cairo_move_to(cr, x0, y);
    cairo_line_to(cr, x0 + sample, y);
    set_color(cr, kCable);
    cairo_set_line_width(cr, s.px(3.0));
    cairo_stroke(cr);
    label("cable, T");
  }
  if (cavities) {
    cairo_rectangle(cr, x0, y - s.px(7.0), sample, s.px(14.0));
    set_color(cr, kCavity, kCavityFillAlpha);
    cairo_fill_preserve(cr);
    set_color(cr, kCavity);
    cairo_set_line_width(cr, s.px(2.0));
    cairo_stroke(cr);
    label("cavity, p");
  }
  if (clamps) {
    const double r = s.px(7.0);
    cairo_rectangle(cr, x0 + 0.5 * sample - r, y - r, 2.0 * r, 2.0 * r);
    set_color(cr, kFixedHandle);
    cairo_set_line_width(cr, s.px(2.2));
    cairo_stroke(cr);
    label("fixed");
  }
}

void draw_title(cairo_t* cr, const std::string& title, const Style& s) {
  select_font(cr, s.px(19.0), true);
  set_color(cr, kText);
  draw_text(cr, title, s.px(16.0), s.px(28.0), 0.0, false);
}

void draw_scene(cairo_t* cr, const SceneContent& c, const RenderOptions& options) {
  const double W = options.width, H = options.height;
  const Style s = style_for(options.width, options.height);
  set_color(cr, kWhite);
  cairo_paint(cr);

  const bool color_bar = c.psi.size() > 0;
  const double right = color_bar ? W - s.px(kColorBarStrip) : W;
  const double top = options.title.empty() ? 0.0 : s.px(kTitleStrip);
  const View view = fit_view(content_box(c, options), 0.0, top, right, H);
  const EnergyRange range = color_bar ? energy_range(c.psi, c.model->material) : EnergyRange{};

  draw_triangles(cr, view, c, range, s);
  if (options.draw_edges) draw_edges(cr, view, c, s);
  if (options.draw_actuators) draw_cavities(cr, view, c, s);
  if (options.draw_pins) draw_pins(cr, view, c, s);
  if (options.draw_actuators) draw_cables(cr, view, c, s);
  if (options.draw_features) draw_features(cr, view, c, s);
  if (options.draw_handles) {
    draw_handles(cr, view, c, s);
    draw_clamps(cr, view, c, s);
  }
  if (options.draw_actuators) draw_actuator_labels(cr, view, c, s);
  if (color_bar) draw_color_bar(cr, range, W, H, s);
  if (color_bar) draw_actuator_legend(cr, c, options, W, H, s);
  if (!options.title.empty()) draw_title(cr, options.title, s);
}

// ───────────────────────────── convergence plot ─────────────────────────────

constexpr int kPlotWidth = 900, kPlotHeight = 600;
/// Plot frame inside the picture (pixels): room for tick labels, axis labels and the title.
constexpr double kPlotLeft = 96.0, kPlotRight = kPlotWidth - 28.0, kPlotTop = 56.0, kPlotBottom = kPlotHeight - 66.0;
/// Above this many decades, only every k-th decade is labeled so labels do not collide.
constexpr int kMaxDecadeLabels = 10;
constexpr int kMaxXTicks = 10;
constexpr double kMarkerRadius = 3.0;

/// The y axis spans whole decades [10^lo, 10^hi] around all positive finite values.
struct DecadeRange {
  int lo = 0, hi = 1;
};

DecadeRange decade_range(const std::vector<PlotSeries>& series) {
  double vmin = std::numeric_limits<double>::infinity(), vmax = 0.0;
  for (const PlotSeries& s : series)
    for (double v : s.values)
      if (std::isfinite(v) && v > 0.0) {
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
  if (!(vmax > 0.0)) return {};
  DecadeRange r{static_cast<int>(std::floor(std::log10(vmin))), static_cast<int>(std::ceil(std::log10(vmax)))};
  if (r.hi <= r.lo) r.hi = r.lo + 1;
  return r;
}

/// A 1-2-5 step giving at most max_ticks integer ticks over [0, span].
int nice_step(int span, int max_ticks) {
  for (int mag = 1;; mag *= 10)
    for (int m : {1, 2, 5})
      if (span / (m * mag) < max_ticks) return m * mag;
}

/// Data sit this far inside the frame so markers at the first/last iteration and on the top and
/// bottom decades are not cut in half by it.
constexpr double kDataPad = 8.0;

struct PlotFrame {
  double x_max = 1.0; ///< iteration at the right edge
  DecadeRange decades;
  double px(double it) const { return kPlotLeft + kDataPad + (kPlotRight - kPlotLeft - 2.0 * kDataPad) * it / x_max; }
  /// Values ≤ 0 land on the floor 10^lo (see draw_series).
  double py(double v) const {
    const double l = v > 0.0 ? std::max(std::log10(v), static_cast<double>(decades.lo)) : decades.lo;
    return kPlotBottom - kDataPad - (kPlotBottom - kPlotTop - 2.0 * kDataPad) * (l - decades.lo) / (decades.hi - decades.lo);
  }
};

/// "10" with a superscript exponent, right-aligned at x and vertically centered at y.
void draw_power_of_ten(cairo_t* cr, int exponent, double x, double y) {
  const std::string base = "10", sup = std::to_string(exponent);
  select_font(cr, 9.5);
  const double sup_w = text_width(cr, sup);
  select_font(cr, 13.0);
  const double base_w = text_width(cr, base);
  draw_text(cr, base, x - sup_w - base_w - 1.0, y + 1.5, 0.0);
  select_font(cr, 9.5);
  draw_text(cr, sup, x - sup_w, y - 3.5, 0.0);
}

void draw_plot_grid(cairo_t* cr, const PlotFrame& f, int num_iterations) {
  const DecadeRange& d = f.decades;
  const int span = d.hi - d.lo;
  const int label_step = (span + kMaxDecadeLabels - 1) / kMaxDecadeLabels;
  cairo_set_line_width(cr, 1.0);
  // Minor grid at 2·10^k … 9·10^k, only while decades are tall enough to show them apart.
  if (span <= 6) {
    for (int k = d.lo; k < d.hi; ++k)
      for (int m = 2; m <= 9; ++m) {
        const double y = f.py(m * std::pow(10.0, k));
        cairo_move_to(cr, kPlotLeft, y);
        cairo_line_to(cr, kPlotRight, y);
      }
    set_color(cr, kMinorGrid);
    cairo_stroke(cr);
  }
  for (int k = d.lo; k <= d.hi; ++k) {
    const double y = f.py(std::pow(10.0, k));
    cairo_move_to(cr, kPlotLeft, y);
    cairo_line_to(cr, kPlotRight, y);
  }
  const int step = nice_step(std::max(num_iterations - 1, 1), kMaxXTicks);
  for (int it = 0; it <= static_cast<int>(f.x_max); it += step) {
    cairo_move_to(cr, f.px(it), kPlotTop);
    cairo_line_to(cr, f.px(it), kPlotBottom);
  }
  set_color(cr, kGrid);
  cairo_stroke(cr);

  // Frame, ticks and labels.
  set_color(cr, kAxis);
  cairo_rectangle(cr, kPlotLeft, kPlotTop, kPlotRight - kPlotLeft, kPlotBottom - kPlotTop);
  cairo_stroke(cr);
  for (int k = d.lo; k <= d.hi; ++k) {
    const double y = f.py(std::pow(10.0, k));
    const bool labeled = (k - d.lo) % label_step == 0;
    cairo_move_to(cr, kPlotLeft - (labeled ? 6.0 : 3.0), y);
    cairo_line_to(cr, kPlotLeft, y);
    cairo_stroke(cr);
    if (labeled) draw_power_of_ten(cr, k, kPlotLeft - 9.0, y);
  }
  select_font(cr, 13.0);
  for (int it = 0; it <= static_cast<int>(f.x_max); it += step) {
    cairo_move_to(cr, f.px(it), kPlotBottom);
    cairo_line_to(cr, f.px(it), kPlotBottom + 5.0);
    cairo_stroke(cr);
    draw_text(cr, std::to_string(it), f.px(it), kPlotBottom + 17.0, 0.5);
  }
}

void draw_plot_labels(cairo_t* cr, const std::string& title, const std::string& y_label) {
  set_color(cr, kText);
  select_font(cr, 18.0, true);
  draw_text(cr, title, 0.5 * (kPlotLeft + kPlotRight), 30.0, 0.5);
  select_font(cr, 14.0);
  draw_text(cr, "iteration", 0.5 * (kPlotLeft + kPlotRight), kPlotHeight - 22.0, 0.5);
  cairo_save(cr);
  cairo_translate(cr, 24.0, 0.5 * (kPlotTop + kPlotBottom));
  cairo_rotate(cr, -std::numbers::pi / 2.0);
  draw_text(cr, y_label, 0.0, 0.0, 0.5);
  cairo_restore(cr);
}

/// One series as a polyline with markers. Non-finite values (a diverged step) are skipped and
/// break the line. Values ≤ 0 cannot sit on a log axis; they are drawn on the plot floor 10^lo,
/// since an exact 0 usually means "converged to below anything representable", worth showing.
void draw_series(cairo_t* cr, const PlotFrame& f, const PlotSeries& series, const Rgb& color) {
  cairo_set_line_width(cr, 2.0);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  bool pen_down = false;
  for (size_t i = 0; i < series.values.size(); ++i) {
    const double v = series.values[i];
    if (std::isnan(v) || std::isinf(v)) {
      pen_down = false;
      continue;
    }
    const double x = f.px(static_cast<double>(i)), y = f.py(v);
    if (pen_down) cairo_line_to(cr, x, y);
    else cairo_move_to(cr, x, y);
    pen_down = true;
  }
  set_color(cr, color);
  cairo_stroke(cr);
  for (size_t i = 0; i < series.values.size(); ++i)
    if (std::isfinite(series.values[i])) circle(cr, {f.px(static_cast<double>(i)), f.py(series.values[i])}, kMarkerRadius);
  cairo_fill(cr);
}

std::string series_label(const std::vector<PlotSeries>& series, size_t i) {
  return series[i].label.empty() ? "series " + std::to_string(i + 1) : series[i].label;
}

/// How many sampled points of the drawn series fall inside the rectangle (for legend placement).
int data_inside(const PlotFrame& f, const std::vector<PlotSeries>& series, double x0, double y0, double w, double h) {
  constexpr int kSamplesPerSegment = 8;
  int count = 0;
  auto inside = [&](double x, double y) { return x >= x0 && x <= x0 + w && y >= y0 && y <= y0 + h; };
  for (const PlotSeries& s : series)
    for (size_t i = 0; i < s.values.size(); ++i) {
      if (!std::isfinite(s.values[i])) continue;
      const double xa = f.px(static_cast<double>(i)), ya = f.py(s.values[i]);
      count += inside(xa, ya);
      if (i + 1 >= s.values.size() || !std::isfinite(s.values[i + 1])) continue;
      const double xb = f.px(static_cast<double>(i + 1)), yb = f.py(s.values[i + 1]);
      for (int k = 1; k < kSamplesPerSegment; ++k) {
        const double t = static_cast<double>(k) / kSamplesPerSegment;
        count += inside(xa + t * (xb - xa), ya + t * (yb - ya));
      }
    }
  return count;
}

/// Legend box, one line sample + marker + label per series, in the frame corner that hides the
/// least data (convergence curves usually leave the top right or bottom left free).
void draw_legend(cairo_t* cr, const PlotFrame& f, const std::vector<PlotSeries>& series) {
  if (series.empty()) return;
  constexpr double kRow = 22.0, kSample = 28.0, kPad = 10.0, kInset = 12.0;
  select_font(cr, 13.0);
  double label_w = 0.0;
  for (size_t i = 0; i < series.size(); ++i) label_w = std::max(label_w, text_width(cr, series_label(series, i)));
  const double w = kPad + kSample + 8.0 + label_w + kPad, h = kPad + kRow * series.size() + kPad - 6.0;
  const double left = kPlotLeft + kInset, right = kPlotRight - kInset - w;
  const double top = kPlotTop + kInset, bottom = kPlotBottom - kInset - h;
  const std::pair<double, double> corners[] = {{right, top}, {left, bottom}, {right, bottom}, {left, top}};
  double x0 = right, y0 = top;
  int best = std::numeric_limits<int>::max();
  for (const auto& [cx, cy] : corners) {
    const int hidden = data_inside(f, series, cx, cy, w, h);
    if (hidden < best) {
      best = hidden;
      x0 = cx;
      y0 = cy;
    }
  }
  cairo_rectangle(cr, x0, y0, w, h);
  set_color(cr, kWhite, 0.92);
  cairo_fill_preserve(cr);
  set_color(cr, kGrid);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (size_t i = 0; i < series.size(); ++i) {
    const double y = y0 + kPad + kRow * (i + 0.5) - 3.0, xs = x0 + kPad;
    const Rgb color = render_detail::series_color(i);
    set_color(cr, color);
    cairo_set_line_width(cr, 2.0);
    cairo_move_to(cr, xs, y);
    cairo_line_to(cr, xs + kSample, y);
    cairo_stroke(cr);
    circle(cr, {xs + 0.5 * kSample, y}, kMarkerRadius);
    cairo_fill(cr);
    set_color(cr, kText);
    draw_text(cr, series_label(series, i), xs + kSample + 8.0, y, 0.0);
  }
}

void draw_plot(cairo_t* cr, const std::vector<PlotSeries>& series, const std::string& title, const std::string& y_label) {
  set_color(cr, kWhite);
  cairo_paint(cr);
  size_t n = 0;
  for (const PlotSeries& s : series) n = std::max(n, s.values.size());
  PlotFrame frame;
  frame.x_max = n > 1 ? static_cast<double>(n - 1) : 1.0;
  frame.decades = decade_range(series);
  draw_plot_grid(cr, frame, static_cast<int>(std::max<size_t>(n, 2)));
  // Data stay inside the frame (kDataPad leaves room for markers on its edges).
  cairo_save(cr);
  cairo_rectangle(cr, kPlotLeft, kPlotTop, kPlotRight - kPlotLeft, kPlotBottom - kPlotTop);
  cairo_clip(cr);
  for (size_t i = 0; i < series.size(); ++i) draw_series(cr, frame, series[i], render_detail::series_color(i));
  cairo_restore(cr);
  draw_legend(cr, frame, series);
  draw_plot_labels(cr, title, y_label);
}

} // namespace

void render_scene(const Scene& scene, const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                  const std::string& path, const RenderOptions& options) {
  const PictureFormat format = picture_format(path);
  check_size(options.width, options.height);
  const SceneContent content = scene_content(scene, model, x, u, options);
  write_picture(path, format, options.width, options.height,
                [&](cairo_t* cr) { draw_scene(cr, content, options); });
}

void plot_convergence(const std::vector<PlotSeries>& series, const std::string& path, const std::string& title,
                      const std::string& y_label) {
  const PictureFormat format = picture_format(path);
  write_picture(path, format, kPlotWidth, kPlotHeight,
                [&](cairo_t* cr) { draw_plot(cr, series, title, y_label); });
}

} // namespace softmanip
