/// @file render.cpp
/// Cairo pictures of scenes and convergence plots. Drawing happens in pixel coordinates through an
/// explicit world→pixel View (instead of a cairo transform) so line widths, dots and text keep their
/// pixel size whatever the scene's scale.

#include "softmanip/render/render.hpp"

#include "softmanip/render/colormap.hpp"
#include "softmanip/actuators/actuator.hpp"
#include "softmanip/energy/energy.hpp"

#include <cairo-pdf.h>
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
#include <initializer_list>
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

enum class PictureFormat { png, svg, pdf };

/// The format named by the path's extension (case-insensitive). Checked before anything is created.
PictureFormat picture_format(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::string lower = ext;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == ".png") return PictureFormat::png;
  if (lower == ".svg") return PictureFormat::svg;
  if (lower == ".pdf") return PictureFormat::pdf;
  throw InputError("--output", "unsupported picture format '" + ext + "': use .png, .svg or .pdf");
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

/// Draws a width × height picture (pixels for PNG, points for SVG and PDF) and writes it atomically.
void write_picture(const std::string& path, PictureFormat format, int width, int height, const DrawFn& draw) {
  TempFile tmp(path);
  Sink sink{tmp.file()};
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  {
    // The surface dies before tmp: a vector surface flushes into the stream when finished.
    SurfacePtr surface;
    if (format == PictureFormat::png) {
      surface.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height));
      status = cairo_surface_status(surface.get());
      if (status == CAIRO_STATUS_SUCCESS) status = draw_on(surface.get(), draw);
      if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_write_to_png_stream(surface.get(), write_to_sink, &sink);
    } else {
      surface.reset(format == PictureFormat::svg ? cairo_svg_surface_create_for_stream(write_to_sink, &sink, width, height)
                                                 : cairo_pdf_surface_create_for_stream(write_to_sink, &sink, width, height));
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
/// model.controls. L is `length` in world units: kArrowLengthFraction × the larger extent of the
/// drawn content without the arrows (scene_content), so the arrows keep their size relative to the
/// picture however far the body moved or stretched (a rest-mesh length would vanish on large motions).
std::vector<HandleArrow> handle_arrows(const Model& model, const Eigen::VectorXd& u, double length) {
  std::vector<HandleArrow> arrows;
  for (int h = 0; h < model.num_handles(); ++h) {
    const ControlLayout::HandleSlots& slots = model.controls.handles[h];
    if (!slots.movable()) continue;
    const Vector2d base = model.handle_centers[h] + u.segment<2>(slots.translation);
    arrows.push_back({base, base + rotation(u[slots.angle]) * Vector2d(0.0, length)});
  }
  return arrows;
}

/// An energy actuator as drawn: its polyline at x, the value of its control and the label; how,
/// its kind's draw style says (an open polyline like a cable, a closed loop like a cavity).
struct ActuatorShape {
  const ActuatorKind* kind = nullptr;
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
  std::vector<HandleArrow> loads;      ///< from the loaded node along f, length ∝ |f|
  std::vector<std::array<Vector2d, 2>> rest_outline; ///< boundary edges of the rest mesh (draw_rest)
  Eigen::VectorXd psi;                 ///< Ψ per triangle; empty when not colored by energy
};

/// Edges of exactly one triangle: the outline of the mesh (outer boundary and holes).
std::vector<std::array<int, 2>> boundary_edges(const Model& model) {
  std::vector<std::array<int, 2>> edges;
  for (const auto& t : model.triangles)
    for (int k = 0; k < 3; ++k) edges.push_back({std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])});
  std::sort(edges.begin(), edges.end());
  std::vector<std::array<int, 2>> once;
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) once.push_back(edges[i]);
    i = j;
  }
  return once;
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
  if (options.draw_loads)
    for (const HandleArrow& a : c.loads) box.extend(a.tip);
  for (const auto& e : c.rest_outline) box.extend(e[0]);
  return box;
}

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
  for (int h = 0; h < model.num_handles(); ++h)
    if (!model.controls.handles[h].movable()) c.clamps.push_back(model.handle_centers[h]);
  c.force_scale = body_weight(model, scene.gravity);
  for (size_t a = 0; a < model.actuators.size(); ++a) {
    const Actuator& act = *model.actuators[a];
    ActuatorShape shape;
    shape.kind = &act.kind_info();
    shape.closed = shape.kind->style.closed;
    shape.points = act.polyline(x);
    // Its controls through the layout: the first sets an open actuator's width, the tag lists all.
    const std::vector<int>& slots = model.controls.actuators[a];
    shape.value = slots.empty() ? 0.0 : u[slots.front()];
    shape.label = std::string(shape.kind->style.label) + " = ";
    for (size_t k = 0; k < slots.size(); ++k) shape.label += (k ? ", " : "") + format_number(u[slots[k]]);
    c.actuators.push_back(std::move(shape));
  }
  const size_t F = std::min(scene.features.size(), scene.targets.size());
  for (size_t f = 0; f < F; ++f) {
    c.features.push_back(scene.features[f].position(x));
    c.targets.push_back(scene.targets[f]);
  }
  if (options.color_by_energy) {
    if (options.field.size() == 0) {
      c.psi = energy_densities(model, x);
    } else {
      if (options.field.size() != static_cast<Eigen::Index>(model.triangles.size()))
        throw std::invalid_argument("render_scene: field has " + std::to_string(options.field.size()) +
                                    " entries, expected one per triangle (" + std::to_string(model.triangles.size()) + ")");
      c.psi = options.field;
    }
  }
  if (options.draw_rest)
    for (const auto& e : boundary_edges(model)) c.rest_outline.push_back({point(model.rest, e[0]), point(model.rest, e[1])});

  // Arrow lengths relative to what is drawn: the content without the arrows sets the scale.
  const Box box = content_box(c, options);
  const double extent = box.extent() > 0.0 ? box.extent() : 1.0;
  c.arrows = handle_arrows(model, u, kArrowLengthFraction * extent);
  double max_load = 0.0;
  for (const Load& l : scene.loads)
    if (l.node >= 0 && l.node < model.num_nodes && l.force.allFinite()) max_load = std::max(max_load, l.force.norm());
  if (max_load > 0.0)
    for (const Load& l : scene.loads) {
      if (l.node < 0 || l.node >= model.num_nodes || !l.force.allFinite() || !(l.force.norm() > 0.0)) continue;
      const Vector2d base = point(x, l.node);
      c.loads.push_back({base, base + kLoadArrowFraction * extent / max_load * l.force});
    }
  return c;
}

/// The colormap of a range: diverging for a symmetric log, else viridis.
Rgb colormap_at(const EnergyColorRange& range, double t) {
  return range.symlog ? render_detail::cool_warm(t) : render_detail::viridis(t);
}

Rgb triangle_color(double psi, const EnergyColorRange& range) {
  if (!std::isfinite(psi)) return kInverted;
  return colormap_at(range, range.fraction(psi));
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

void draw_triangles(cairo_t* cr, const View& view, const SceneContent& c, const EnergyColorRange& range, const Style& s) {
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

Rgb kind_color(const ActuatorKind& kind) { return {kind.style.color[0], kind.style.color[1], kind.style.color[2]}; }

/// Closed actuators (cavities) under the pins and open ones: translucent fill, solid outline.
void draw_closed_actuators(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const ActuatorShape& a : c.actuators) {
    if (!a.closed || !finite_points(a.points)) continue;
    actuator_path(cr, view, a);
    set_color(cr, kind_color(*a.kind), kCavityFillAlpha);
    cairo_fill_preserve(cr);
    set_color(cr, kind_color(*a.kind));
    cairo_set_line_width(cr, s.px(2.2));
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
  }
}

/// Open actuators (cables): a polyline (a cable's from its pull point, when it has one, through the
/// body points), wider with its control (cable_line_width), the points marked with small dots.
void draw_open_actuators(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const ActuatorShape& a : c.actuators) {
    if (a.closed || !finite_points(a.points)) continue;
    actuator_path(cr, view, a);
    set_color(cr, kind_color(*a.kind));
    cairo_set_line_width(cr, s.px(render_detail::cable_line_width(a.value, c.force_scale)));
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_stroke(cr);
    for (const Vector2d& w : a.points) circle(cr, view(w), s.px(3.0));
    cairo_fill(cr);
  }
}

/// A cable's label: this many reference pixels above the middle of its polyline; labels' text in
/// this shade of the actuator's color (render_style shares both).
constexpr double kCableLabelOffset = 14.0;
constexpr double kLabelShade = 0.7;

/// Where an actuator's label goes (pixels): a cable's above the middle of its polyline (by arc
/// length), a cavity's at the centroid of its loop.
Vector2d label_anchor(const View& view, const ActuatorShape& a, const Style& s) {
  std::vector<Vector2d> p;
  for (const Vector2d& w : a.points) p.push_back(view(w));
  if (a.closed) {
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
      return mid - Vector2d(0.0, s.px(kCableLabelOffset));
    }
    walked += len;
  }
  return p.front() - Vector2d(0.0, s.px(kCableLabelOffset));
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
    const Rgb color = kind_color(*a.kind);
    set_color(cr, color);
    cairo_set_line_width(cr, s.px(1.2));
    cairo_stroke(cr);
    set_color(cr, render_detail::darker(color, kLabelShade));
    draw_text(cr, a.label, p.x(), p.y(), 0.5);
  }
}

/// Pixel width of the color bar's column, and height at the top for the title.
constexpr double kColorBarStrip = 150.0;
constexpr double kTitleStrip = 44.0;
/// Gap between the body and the column of the color bar and legend.
constexpr double kColumnGap = 18.0;
/// Room for the axes' tick labels (left, bottom) when drawn.
constexpr double kAxesLeft = 66.0, kAxesBottom = 46.0;
constexpr double kLegendRow = 22.0, kLegendSample = 26.0;

/// Nice tick values (1-2-5 steps) inside [lo, hi], at most about max_ticks of them.
std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
  std::vector<double> ticks;
  const double span = hi - lo;
  if (!(span > 0.0) || !std::isfinite(span)) return ticks;
  const double raw = span / std::max(max_ticks, 1), mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10.0 * mag;
  for (double m : {1.0, 2.0, 5.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * span; k += 1.0)
    ticks.push_back(std::abs(k) < 1e-9 ? 0.0 : k * step);
  return ticks;
}

/// The largest 1-2-5 length not above `limit`.
double nice_length_below(double limit) {
  if (!(limit > 0.0) || !std::isfinite(limit)) return 0.0;
  const double mag = std::pow(10.0, std::floor(std::log10(limit)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * mag <= limit * (1.0 + 1e-12)) return m * mag;
  return mag;
}

void draw_arrow(cairo_t* cr, const Vector2d& base, const Vector2d& tip, const Style& s, const Rgb& color,
                double width, double head_size) {
  const Vector2d d = tip - base;
  const double len = d.norm();
  if (!(len > 0.0)) return;
  const Vector2d dir = d / len, normal(-dir.y(), dir.x());
  const double head = std::min(s.px(head_size), 0.5 * len); // short arrows keep a visible shaft
  const Vector2d neck = tip - head * dir;
  set_color(cr, color);
  cairo_set_line_width(cr, s.px(width));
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

void handle_marker(cairo_t* cr, const Vector2d& base, const Vector2d& tip, const Style& s) {
  draw_arrow(cr, base, tip, s, kHandle, 3.0, 16.0);
  circle(cr, base, s.px(6.0));
  set_color(cr, kWhite);
  cairo_fill_preserve(cr);
  set_color(cr, kHandle);
  cairo_set_line_width(cr, s.px(2.5));
  cairo_stroke(cr);
}

void draw_handles(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const HandleArrow& a : c.arrows) {
    const Vector2d base = view(a.base), tip = view(a.tip);
    if (!base.allFinite() || !tip.allFinite()) continue;
    handle_marker(cr, base, tip, s);
  }
}

/// Loads: thinner dark arrows from the loaded node along f.
void draw_loads(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const HandleArrow& a : c.loads) {
    const Vector2d base = view(a.base), tip = view(a.tip);
    if (!base.allFinite() || !tip.allFinite()) continue;
    draw_arrow(cr, base, tip, s, render_detail::kLoad, 2.2, 11.0);
  }
}

void dashed(cairo_t* cr, const Style& s) {
  const double dash[] = {s.px(6.0), s.px(4.0)};
  cairo_set_dash(cr, dash, 2, 0.0);
}

/// The rest shape's outline, dashed gray over the mesh.
void draw_rest_outline(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const auto& e : c.rest_outline) {
    const Vector2d a = view(e[0]), b = view(e[1]);
    cairo_move_to(cr, a.x(), a.y());
    cairo_line_to(cr, b.x(), b.y());
  }
  dashed(cr, s);
  set_color(cr, render_detail::kRestShape);
  cairo_set_line_width(cr, s.px(1.4));
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
}

/// Clamp marker: a gray square with diagonal hatching (a fixed handle: no arrow, nothing to drag).
void clamp_marker(cairo_t* cr, const Vector2d& p, const Style& s) {
  const double r = s.px(7.0);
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

/// Fixed handles at their rest centers.
void draw_clamps(cairo_t* cr, const View& view, const SceneContent& c, const Style& s) {
  for (const Vector2d& w : c.clamps) {
    const Vector2d p = view(w);
    if (p.allFinite()) clamp_marker(cr, p, s);
  }
}

void target_marker(cairo_t* cr, const Vector2d& p, const Style& s) {
  circle(cr, p, s.px(7.5));
  set_color(cr, kTarget);
  cairo_set_line_width(cr, s.px(2.2));
  cairo_stroke(cr);
}

void feature_marker(cairo_t* cr, const Vector2d& p, const Style& s) {
  circle(cr, p, s.px(4.2));
  set_color(cr, kFeature);
  cairo_fill_preserve(cr);
  set_color(cr, kFeatureOutline);
  cairo_set_line_width(cr, s.px(1.0));
  cairo_stroke(cr);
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
    if (p.allFinite()) target_marker(cr, p, s);
  }
  for (const Vector2d& f : c.features) {
    const Vector2d p = view(f);
    if (p.allFinite()) feature_marker(cr, p, s);
  }
}

// ───────────────────────────── color bar, legend, axes, scale bar ─────────────────────────────

/// One legend row: a sample drawn in [x, x + w] around height y, and its text.
struct LegendEntry {
  std::string text;
  std::function<void(cairo_t*, double x, double y, double w, const Style&)> sample;
};

/// One entry per kind of thing the picture shows, in drawing order.
std::vector<LegendEntry> legend_entries(const SceneContent& c, const RenderOptions& o) {
  std::vector<LegendEntry> e;
  if (o.draw_handles && !c.arrows.empty())
    e.push_back({"handle", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   handle_marker(cr, {x + s.px(6.0), y}, {x + w + s.px(4.0), y}, s);
                 }});
  if (o.draw_handles && !c.clamps.empty())
    e.push_back({"fixed handle", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   clamp_marker(cr, {x + 0.5 * w, y}, s);
                 }});
  if (o.draw_pins && !c.model->pins.empty())
    e.push_back({"pin anchor", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   circle(cr, {x + 0.5 * w, y}, s.px(2.6));
                   set_color(cr, kPin);
                   cairo_fill(cr);
                 }});
  if (o.draw_features && !c.features.empty()) {
    e.push_back({"feature", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   feature_marker(cr, {x + 0.5 * w, y}, s);
                 }});
    e.push_back({"target", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   target_marker(cr, {x + 0.5 * w, y}, s);
                 }});
  }
  if (o.draw_loads && !c.loads.empty())
    e.push_back({"load", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   draw_arrow(cr, {x, y}, {x + w, y}, s, render_detail::kLoad, 2.2, 11.0);
                 }});
  // One entry per kind shown ("cable, T"), in table order: open ones as a line, closed as a box.
  for (const ActuatorKind* kind : actuator_kinds()) {
    if (!o.draw_actuators) break;
    const bool shown = std::any_of(c.actuators.begin(), c.actuators.end(),
                                   [&](const ActuatorShape& a) { return a.kind == kind; });
    if (!shown) continue;
    const Rgb color = kind_color(*kind);
    const std::string text = std::string(kind->name) + ", " + kind->style.label;
    if (!kind->style.closed)
      e.push_back({text, [color](cairo_t* cr, double x, double y, double w, const Style& s) {
                     cairo_move_to(cr, x, y);
                     cairo_line_to(cr, x + w, y);
                     set_color(cr, color);
                     cairo_set_line_width(cr, s.px(3.0));
                     cairo_stroke(cr);
                   }});
    else
      e.push_back({text, [color](cairo_t* cr, double x, double y, double w, const Style& s) {
                     cairo_rectangle(cr, x, y - s.px(7.0), w, s.px(14.0));
                     set_color(cr, color, kCavityFillAlpha);
                     cairo_fill_preserve(cr);
                     set_color(cr, color);
                     cairo_set_line_width(cr, s.px(2.0));
                     cairo_stroke(cr);
                   }});
  }
  if (!c.rest_outline.empty())
    e.push_back({"rest shape", [](cairo_t* cr, double x, double y, double w, const Style& s) {
                   cairo_move_to(cr, x, y);
                   cairo_line_to(cr, x + w, y);
                   dashed(cr, s);
                   set_color(cr, render_detail::kRestShape);
                   cairo_set_line_width(cr, s.px(1.4));
                   cairo_stroke(cr);
                   cairo_set_dash(cr, nullptr, 0, 0.0);
                 }});
  return e;
}

void draw_legend_entries(cairo_t* cr, const std::vector<LegendEntry>& entries, double x0, double y, const Style& s) {
  select_font(cr, s.px(13.0));
  for (const LegendEntry& e : entries) {
    e.sample(cr, x0, y, s.px(kLegendSample), s);
    set_color(cr, kText);
    select_font(cr, s.px(13.0));
    draw_text(cr, e.text, x0 + s.px(kLegendSample + 8.0), y, 0.0);
    y += s.px(kLegendRow);
  }
}

} // namespace

/// Tick values of the color bar: nice values for a linear scale, decades (and 2, 5 between them
/// when the range spans less than two decades) for a log scale, 0 and ±decades for a symmetric log.
std::vector<double> color_bar_ticks(const EnergyColorRange& r) {
  if (r.at_rest) return {0.0};
  if (r.symlog) {
    // Decades above the linear threshold on each side, at most about four per side.
    std::vector<double> t{0.0};
    for (const double end : {r.lo, r.hi}) {
      const double m = std::abs(end), sign = end < 0.0 ? -1.0 : 1.0;
      const double a = std::ceil(std::log10(r.linear_threshold) - 1e-9), b = std::floor(std::log10(m) + 1e-9);
      const double step = std::max(1.0, std::ceil((b - a + 1.0) / 4.0));
      bool any = false;
      for (double k = b; k >= a; k -= step) {
        t.push_back(sign * std::pow(10.0, k));
        any = true;
      }
      if (!any) t.push_back(end);
    }
    std::sort(t.begin(), t.end());
    return t;
  }
  if (!r.log) {
    std::vector<double> t = nice_ticks(r.lo, r.hi, 5);
    if (t.size() < 2) t = {r.lo, r.hi};
    return t;
  }
  const double a = std::log10(r.lo), b = std::log10(r.hi);
  std::vector<double> t;
  const double step = b - a > 12.0 ? 2.0 : 1.0;
  for (double k = std::ceil(a - 1e-9); k <= b + 1e-9; k += step) t.push_back(std::pow(10.0, k));
  if (t.size() < 3)
    for (double k = std::floor(a); k <= b; k += 1.0)
      for (double m : {2.0, 5.0}) {
        const double v = m * std::pow(10.0, k);
        if (v >= r.lo * (1 - 1e-9) && v <= r.hi * (1 + 1e-9)) t.push_back(v);
      }
  std::sort(t.begin(), t.end());
  if (t.size() < 2) t = {r.lo, r.hi};
  return t;
}

namespace {

/// The second line of the color bar's heading: the unit, and "log" on a log scale.
std::string color_bar_unit(const RenderOptions& o, const EnergyColorRange& r) {
  if (r.symlog) return o.field_unit + (o.field_unit.empty() ? "symmetric log" : " (symmetric log)");
  return o.field_unit + (r.log ? (o.field_unit.empty() ? "log scale" : " (log)") : "");
}

/// The symmetric log's note under the bar: where it is linear.
std::string symlog_note(const EnergyColorRange& r) {
  return "linear for |v| < " + format_number(r.linear_threshold);
}

/// The height of the color bar's block above the bar (heading and the clipped-top marker) and below it.
double color_bar_head(const Style& s) { return s.px(58.0); }
double color_bar_foot(const EnergyColorRange& r, const Style& s) {
  return s.px(r.clipped_low ? 18.0 : 6.0) + (r.any_inverted ? s.px(26.0) : 0.0) + (r.at_rest ? s.px(24.0) : 0.0) +
         (r.symlog ? s.px(24.0) : 0.0);
}

/// Vertical viridis bar from `top` to `bottom` with nice ticks, a heading with the unit, a
/// pointed end where values are clipped (with the maximum), a magenta swatch when triangles are
/// inverted, and "at rest" when Ψ is round-off only. Returns the y below it.
double draw_color_bar(cairo_t* cr, const EnergyColorRange& range, const RenderOptions& o, double x0, double head_top,
                      double bar_h, const Style& s) {
  const double bar_w = s.px(18.0);
  const double top = head_top + color_bar_head(s), bottom = top + bar_h;
  select_font(cr, s.px(14.0));
  set_color(cr, kText);
  draw_text(cr, o.field_label, x0, head_top + s.px(10.0), 0.0);
  select_font(cr, s.px(12.0));
  const std::string unit = color_bar_unit(o, range);
  draw_text(cr, unit, x0, head_top + s.px(28.0), 0.0);

  cairo_pattern_t* gradient = cairo_pattern_create_linear(0.0, bottom, 0.0, top);
  constexpr int kStops = 80; // a multiple of both tables' intervals (10, 16): the bar is the map exactly
  for (int i = 0; i <= kStops; ++i) {
    const double t = static_cast<double>(i) / kStops;
    const Rgb c = colormap_at(range, t);
    cairo_pattern_add_color_stop_rgb(gradient, t, c.r, c.g, c.b);
  }
  cairo_rectangle(cr, x0, top, bar_w, bottom - top);
  cairo_set_source(cr, gradient);
  cairo_fill_preserve(cr);
  cairo_pattern_destroy(gradient);
  set_color(cr, kAxis);
  cairo_set_line_width(cr, s.px(1.0));
  cairo_stroke(cr);

  // A triangle beyond a clipped end, in that end's color: values continue past the bar.
  auto extension = [&](double y_base, double dir, const Rgb& color) {
    cairo_move_to(cr, x0, y_base);
    cairo_line_to(cr, x0 + bar_w, y_base);
    cairo_line_to(cr, x0 + 0.5 * bar_w, y_base + dir * s.px(12.0));
    cairo_close_path(cr);
    set_color(cr, color);
    cairo_fill_preserve(cr);
    set_color(cr, kAxis);
    cairo_stroke(cr);
  };
  select_font(cr, s.px(12.0));
  if (range.clipped_high) {
    extension(top, -1.0, colormap_at(range, 1.0));
    set_color(cr, kText);
    draw_text(cr, "max " + format_number(range.max), x0 + bar_w + s.px(8.0), top - s.px(15.0), 0.0);
  }
  if (range.clipped_low) {
    extension(bottom, 1.0, colormap_at(range, 0.0));
    set_color(cr, kText);
    draw_text(cr, "min " + format_number(range.min), x0 + bar_w + s.px(8.0), bottom + s.px(15.0), 0.0);
  }

  select_font(cr, s.px(13.0));
  double last_y = std::numeric_limits<double>::infinity();
  for (double v : color_bar_ticks(range)) {
    const double y = bottom - range.fraction(v) * bar_h;
    if (std::abs(y - last_y) < s.px(15.0)) continue; // labels would touch
    last_y = y;
    cairo_move_to(cr, x0 + bar_w, y);
    cairo_line_to(cr, x0 + bar_w + s.px(5.0), y);
    set_color(cr, kAxis);
    cairo_set_line_width(cr, s.px(1.0));
    cairo_stroke(cr);
    set_color(cr, kText);
    draw_text(cr, format_number(v), x0 + bar_w + s.px(8.0), y, 0.0);
  }

  double y = bottom + s.px(range.clipped_low ? 18.0 : 6.0);
  select_font(cr, s.px(13.0));
  if (range.any_inverted) {
    y += s.px(13.0);
    cairo_rectangle(cr, x0, y - s.px(7.0), bar_w, s.px(14.0));
    set_color(cr, kInverted);
    cairo_fill(cr);
    set_color(cr, kText);
    draw_text(cr, "inverted", x0 + bar_w + s.px(8.0), y, 0.0);
    y += s.px(13.0);
  }
  if (range.at_rest) {
    y += s.px(12.0);
    set_color(cr, kText);
    draw_text(cr, o.field.size() ? "all 0" : "at rest: \u03A8 = 0", x0, y, 0.0);
    y += s.px(12.0);
  }
  if (range.symlog) {
    y += s.px(12.0);
    set_color(cr, kText);
    select_font(cr, s.px(12.0));
    draw_text(cr, symlog_note(range), x0, y, 0.0);
    y += s.px(12.0);
  }
  return y;
}

/// A frame around the view's area with world-coordinate ticks on its left and bottom sides.
void draw_axes(cairo_t* cr, const View& view, double left, double top, double right, double bottom, const Style& s) {
  auto world_x = [&](double px) { return view.world_center.x() + (px - view.pixel_center.x()) / view.scale; };
  auto world_y = [&](double py) { return view.world_center.y() - (py - view.pixel_center.y()) / view.scale; };
  set_color(cr, kAxis);
  cairo_set_line_width(cr, s.px(1.0));
  cairo_rectangle(cr, left, top, right - left, bottom - top);
  cairo_stroke(cr);
  select_font(cr, s.px(12.0));
  const int nx = std::max(2, static_cast<int>((right - left) / s.px(110.0)));
  const int ny = std::max(2, static_cast<int>((bottom - top) / s.px(70.0)));
  for (double v : nice_ticks(world_x(left), world_x(right), nx)) {
    const double px = view({v, 0.0}).x();
    cairo_move_to(cr, px, bottom);
    cairo_line_to(cr, px, bottom + s.px(5.0));
    set_color(cr, kAxis);
    cairo_stroke(cr);
    set_color(cr, kText);
    draw_text(cr, format_number(v), px, bottom + s.px(16.0), 0.5);
  }
  for (double v : nice_ticks(world_y(bottom), world_y(top), ny)) {
    const double py = view({0.0, v}).y();
    cairo_move_to(cr, left, py);
    cairo_line_to(cr, left - s.px(5.0), py);
    set_color(cr, kAxis);
    cairo_stroke(cr);
    set_color(cr, kText);
    draw_text(cr, format_number(v), left - s.px(8.0), py, 1.0);
  }
  select_font(cr, s.px(13.0));
  draw_text(cr, "x", 0.5 * (left + right), bottom + s.px(36.0), 0.5);
  cairo_save(cr);
  cairo_translate(cr, left - s.px(52.0), 0.5 * (top + bottom));
  cairo_rotate(cr, -std::numbers::pi / 2.0);
  draw_text(cr, "y", 0.0, 0.0, 0.5);
  cairo_restore(cr);
}

/// A bar of a round length (about a fifth of the content's width) at the bottom left of the area.
void draw_scale_bar(cairo_t* cr, const View& view, const Box& box, double left, double bottom, const Style& s) {
  const double width = box.empty() ? 0.0 : box.hi.x() - box.lo.x();
  const double length = nice_length_below(0.2 * std::max(width, box.extent()));
  if (!(length > 0.0) || !(view.scale > 0.0)) return;
  const double x0 = left + s.px(18.0), x1 = x0 + length * view.scale, y = bottom - s.px(16.0);
  set_color(cr, kText);
  cairo_set_line_width(cr, s.px(3.0));
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_move_to(cr, x0, y);
  cairo_line_to(cr, x1, y);
  cairo_stroke(cr);
  cairo_set_line_width(cr, s.px(1.5));
  for (double x : {x0, x1}) {
    cairo_move_to(cr, x, y - s.px(6.0));
    cairo_line_to(cr, x, y + s.px(6.0));
  }
  cairo_stroke(cr);
  select_font(cr, s.px(13.0));
  draw_text(cr, format_number(length), 0.5 * (x0 + x1), y - s.px(14.0), 0.5);
}

void draw_title(cairo_t* cr, const std::string& title, const Style& s) {
  select_font(cr, s.px(19.0), true);
  set_color(cr, kText);
  draw_text(cr, title, s.px(16.0), s.px(28.0), 0.0, false);
}

/// The picture: the view is fitted into the area left of the column (color bar and legend), and
/// the column is then placed right next to the body and centered on it vertically, so a tall or
/// narrow body does not leave its color bar far away at the picture's edge.
void draw_scene(cairo_t* cr, const SceneContent& c, const RenderOptions& options) {
  const double W = options.width, H = options.height;
  const Style s = style_for(options.width, options.height);
  set_color(cr, kWhite);
  cairo_paint(cr);

  const bool color_bar = c.psi.size() > 0;
  const EnergyColorRange range =
      !color_bar                 ? EnergyColorRange{}
      : options.field.size() > 0 ? color_range(c.psi, options.color_scale, options.field_round_off)
                                 : energy_color_range(c.psi, c.model->material, options.color_scale);
  const std::vector<LegendEntry> legend = options.draw_legend ? legend_entries(c, options) : std::vector<LegendEntry>{};
  select_font(cr, s.px(13.0));
  double legend_w = 0.0;
  for (const LegendEntry& e : legend) legend_w = std::max(legend_w, s.px(kLegendSample + 8.0) + text_width(cr, e.text));
  double column_w = 0.0;
  if (color_bar) {
    select_font(cr, s.px(14.0));
    const double label_w = text_width(cr, options.field_label);
    select_font(cr, s.px(12.0));
    const double unit_w = std::max(text_width(cr, color_bar_unit(options, range)),
                                   range.symlog ? text_width(cr, symlog_note(range)) : 0.0);
    column_w = std::max({s.px(kColorBarStrip), s.px(28.0) + legend_w, s.px(24.0) + std::max(label_w, unit_w)});
  }
  else if (!legend.empty()) column_w = s.px(kColumnGap + 12.0) + legend_w;

  double left = 0.0, top = options.title.empty() ? 0.0 : s.px(kTitleStrip), right = W - column_w, bottom = H;
  if (options.draw_axes) {
    left += s.px(kAxesLeft);
    bottom -= s.px(kAxesBottom);
    right -= s.px(10.0);
    top += options.title.empty() ? s.px(12.0) : 0.0;
  }
  const Box box = content_box(c, options);
  const View view = fit_view(box, left, top, right, bottom);

  if (options.draw_axes) draw_axes(cr, view, left, top, right, bottom, s);
  draw_triangles(cr, view, c, range, s);
  if (options.draw_edges) draw_edges(cr, view, c, s);
  if (!c.rest_outline.empty()) draw_rest_outline(cr, view, c, s);
  if (options.draw_actuators) draw_closed_actuators(cr, view, c, s);
  if (options.draw_pins) draw_pins(cr, view, c, s);
  if (options.draw_actuators) draw_open_actuators(cr, view, c, s);
  if (options.draw_loads) draw_loads(cr, view, c, s);
  if (options.draw_features) draw_features(cr, view, c, s);
  if (options.draw_handles) {
    draw_handles(cr, view, c, s);
    draw_clamps(cr, view, c, s);
  }
  if (options.draw_actuators) draw_actuator_labels(cr, view, c, s);
  if (options.draw_scale_bar) draw_scale_bar(cr, view, box, left, bottom, s);

  if (column_w > 0.0) {
    // The body's extent on the picture.
    double body_right = right, center_y = 0.5 * (top + bottom), body_h = 0.0;
    if (!box.empty()) {
      const Vector2d lo = view({box.lo.x(), box.hi.y()}), hi = view({box.hi.x(), box.lo.y()});
      body_right = hi.x();
      center_y = 0.5 * (lo.y() + hi.y());
      body_h = hi.y() - lo.y();
    }
    const double column_x = options.draw_axes ? W - column_w + s.px(6.0)
                                              : std::clamp(body_right + s.px(kColumnGap), 0.0, W - column_w);
    const double legend_h = legend.size() * s.px(kLegendRow);
    const double legend_gap = color_bar && !legend.empty() ? s.px(22.0) : 0.0;
    const double fixed_h = color_bar ? color_bar_head(s) + color_bar_foot(range, s) : 0.0;
    const double avail = H - top - s.px(20.0);
    double bar_h = color_bar ? std::clamp(body_h, 0.3 * H, 0.6 * H) : 0.0;
    if (color_bar && fixed_h + bar_h + legend_gap + legend_h > avail)
      bar_h = std::max(s.px(60.0), avail - fixed_h - legend_gap - legend_h);
    const double total = fixed_h + bar_h + legend_gap + legend_h;
    const double column_top = std::max(top + s.px(10.0), std::min(center_y - 0.5 * total, H - s.px(10.0) - total));
    double y = column_top;
    const double x0 = column_x + s.px(12.0);
    if (color_bar) y = draw_color_bar(cr, range, options, x0, column_top, bar_h, s) + legend_gap;
    draw_legend_entries(cr, legend, x0, y + 0.5 * s.px(kLegendRow) - s.px(4.0), s);
  }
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

// ───────────────────────────── energy color range ─────────────────────────────

namespace {

/// At rest Ψ is pure rounding noise of size ~μ·ε: below this fraction of max(μ, κ, 1) it counts as 0,
/// so the color bar does not show a round-off maximum such as 4.3e-6.
constexpr double kRoundOffFactor = 1e-9;
constexpr double kDefaultLowPercentile = 2.0, kDefaultHighPercentile = 98.0;
/// The automatic log range spans at most this many decades below its top.
constexpr double kMaxLogDecades = 8.0;
/// The symmetric log's linear threshold is at least this fraction of the range's larger |end|.
constexpr double kSymlogMinThreshold = 1e-3;

/// The p-th percentile (0 … 100) of sorted values, linearly interpolated.
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<size_t>(std::floor(pos));
  const size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (pos - static_cast<double>(i)) * (sorted[j] - sorted[i]);
}

} // namespace

namespace {
/// The symmetric log g(v) = sign(v) log10(1 + |v|/c) and its inverse.
double symlog_of(double v, double c) { return std::copysign(std::log10(1.0 + std::abs(v) / c), v); }
double symlog_inverse(double g, double c) { return std::copysign(c * (std::pow(10.0, std::abs(g)) - 1.0), g); }
} // namespace

double EnergyColorRange::fraction(double psi) const {
  if (at_rest || !std::isfinite(psi)) return 0.0;
  double t = 0.0;
  if (symlog) {
    // Each side of 0 on its own half of the diverging map, so 0 sits at the middle color.
    const double c = linear_threshold, g = symlog_of(psi, c);
    t = psi < 0.0 ? 0.5 - 0.5 * g / symlog_of(lo, c) : 0.5 + 0.5 * g / symlog_of(hi, c);
  } else if (log) {
    const double l = std::log10(std::max(psi, lo * 1e-3)); // Ψ ≤ 0 lands below the bottom: clamped
    t = (l - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
  } else {
    t = (psi - lo) / (hi - lo);
  }
  return std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
}

double EnergyColorRange::value_at(double t) const {
  t = std::clamp(t, 0.0, 1.0);
  if (at_rest) return 0.0;
  if (symlog) {
    const double c = linear_threshold;
    return t < 0.5 ? symlog_inverse((1.0 - 2.0 * t) * symlog_of(lo, c), c)
                   : symlog_inverse((2.0 * t - 1.0) * symlog_of(hi, c), c);
  }
  if (log) return std::pow(10.0, std::log10(lo) + t * (std::log10(hi) - std::log10(lo)));
  return lo + t * (hi - lo);
}

EnergyColorRange energy_color_range(const Eigen::VectorXd& psi, const Material& material, const ColorScale& scale) {
  const LameParameters lame = material.small_strain(); // the moduli's scale (μ, κ for neo-Hookean and StVK)
  return color_range(psi, scale, kRoundOffFactor * std::max({lame.mu, lame.lambda, 1.0}));
}

EnergyColorRange color_range(const Eigen::VectorXd& psi, const ColorScale& scale, double noise) {
  EnergyColorRange r;
  r.log = scale.log;
  std::vector<double> finite, positive;
  double max_abs = 0.0;
  for (double v : psi) {
    if (!std::isfinite(v)) {
      r.any_inverted = true;
      continue;
    }
    finite.push_back(v);
    r.min = finite.size() == 1 ? v : std::min(r.min, v);
    r.max = std::max(r.max, v);
    max_abs = std::max(max_abs, std::abs(v));
  }
  noise = std::max(noise, 0.0);
  for (double v : finite)
    if (v > noise) positive.push_back(v);
  std::sort(finite.begin(), finite.end());
  std::sort(positive.begin(), positive.end());
  // "At rest" means every value is round-off in size: a field of negative values (a compressive
  // stress) is not at rest, though its maximum is ≤ 0.
  r.at_rest = max_abs <= noise;
  // log10 of a signed field would paint every negative value in the bottom color, so compression
  // looked like no stress: a signed field (or a range LO < 0 < HI) gets a symmetric log instead.
  r.symlog = r.log && (scale.mode == ColorScale::Mode::values ? scale.lo < 0.0 && scale.hi > 0.0
                                                               : !r.at_rest && finite.front() < -noise);
  if (r.symlog) {
    if (scale.mode == ColorScale::Mode::values) {
      r.lo = scale.lo;
      r.hi = scale.hi;
      r.at_rest = false; // the user's range is drawn as asked
    } else {
      // Symmetric about 0: M, the larger |end| of the percentile range (by default [2nd, 98th]).
      const bool automatic = scale.mode == ColorScale::Mode::automatic;
      const double a = percentile(finite, automatic ? kDefaultLowPercentile : scale.lo);
      const double b = percentile(finite, automatic ? kDefaultHighPercentile : scale.hi);
      double m = std::max(std::abs(a), std::abs(b));
      if (!(m > noise)) m = max_abs;
      r.lo = -m;
      r.hi = m;
    }
    std::vector<double> magnitudes;
    for (double v : finite)
      if (std::abs(v) > noise) magnitudes.push_back(std::abs(v));
    std::sort(magnitudes.begin(), magnitudes.end());
    const double m = std::max(std::abs(r.lo), std::abs(r.hi));
    r.linear_threshold = std::clamp(percentile(magnitudes, kDefaultLowPercentile), kSymlogMinThreshold * m, 0.1 * m);
    if (!(r.linear_threshold > 0.0)) r.linear_threshold = std::max(noise, std::numeric_limits<double>::min());
    for (double v : finite) {
      r.clipped_high = r.clipped_high || v > r.hi + 1e-12 * std::abs(r.hi);
      r.clipped_low = r.clipped_low || v < r.lo - 1e-12 * std::abs(r.lo);
    }
    return r;
  }

  if (scale.mode == ColorScale::Mode::values) {
    r.lo = scale.lo;
    r.hi = scale.hi;
    r.at_rest = false; // the user's range is drawn as asked
  } else if (r.at_rest) {
    r.lo = r.log ? 1.0 : 0.0;
    r.hi = r.log ? 10.0 : 1.0;
  } else if (r.log) {
    // Over the Ψ above round-off: the percentiles asked, by default [2nd, 98th].
    const bool automatic = scale.mode == ColorScale::Mode::automatic;
    r.lo = percentile(positive, automatic ? kDefaultLowPercentile : scale.lo);
    r.hi = percentile(positive, automatic ? kDefaultHighPercentile : scale.hi);
    if (!(r.hi > 0.0)) r.hi = r.max;
    r.lo = std::max(r.lo, r.hi * std::pow(10.0, -kMaxLogDecades));
    if (!(r.lo < r.hi)) r.lo = r.hi / 10.0;
  } else if (scale.mode == ColorScale::Mode::percentiles) {
    r.lo = percentile(finite, scale.lo);
    r.hi = percentile(finite, scale.hi);
  } else {
    // 0 is the natural floor (Ψ ≥ 0; tiny negative values are rounding), the top the 98th
    // percentile, so a few highly strained triangles do not leave the rest of the body dark.
    r.lo = 0.0;
    r.hi = percentile(finite, kDefaultHighPercentile);
    if (!(r.hi > noise)) r.hi = r.max; // a few strained triangles in a body at rest
  }
  if (!(r.hi > r.lo)) r.hi = r.lo + std::max({noise, std::abs(r.lo) * 1e-6, std::numeric_limits<double>::min()});
  for (double v : finite) {
    // Relative slack by |hi|, |lo|: the ends of a signed field's range may be negative.
    r.clipped_high = r.clipped_high || v > r.hi + 1e-12 * std::abs(r.hi);
    r.clipped_low = r.clipped_low || v < r.lo - 1e-12 * std::abs(r.lo) - (r.log ? 0.0 : noise);
  }
  if (r.at_rest) r.clipped_high = r.clipped_low = false;
  return r;
}

RenderStyle render_style() {
  using namespace render_detail;
  RenderStyle style;
  for (const auto& [name, c] : std::initializer_list<std::pair<const char*, Rgb>>{
           {"handle", kHandle}, {"fixed_handle", kFixedHandle},
           {"pin", kPin}, {"feature", kFeature}, {"feature_outline", kFeatureOutline}, {"target", kTarget},
           {"correspondence", kCorrespondence}, {"load", kLoad}, {"rest_shape", kRestShape}, {"text", kText},
           {"inverted", kInverted}})
    style.colors.emplace_back(name, std::array<double, 3>{c.r, c.g, c.b});
  for (const ActuatorKind* kind : actuator_kinds()) // "cable", "cavity", …: each kind's draw style
    style.colors.emplace_back(kind->name, std::array<double, 3>{kind->style.color[0], kind->style.color[1],
                                                                kind->style.color[2]});  style.cavity_fill_alpha = kCavityFillAlpha;
  style.cable_label_offset = kCableLabelOffset;
  style.label_shade = kLabelShade;
  return style;
}

ColorScale parse_color_range(const std::string& text, bool log) {
  ColorScale scale;
  scale.log = log;
  std::string t;
  for (char ch : text)
    if (!std::isspace(static_cast<unsigned char>(ch))) t += ch;
  if (t.empty() || t == "auto") return scale;
  const size_t comma = t.find(',');
  auto fail = [&](const std::string& why) -> InputError {
    return InputError("--range", why + " in \"" + text + "\" (expected LO,HI such as 0,500, or percentiles such as p2,p98)");
  };
  if (comma == std::string::npos || t.find(',', comma + 1) != std::string::npos) throw fail("need two values");
  const std::string a = t.substr(0, comma), b = t.substr(comma + 1);
  const bool pa = !a.empty() && (a[0] == 'p' || a[0] == 'P'), pb = !b.empty() && (b[0] == 'p' || b[0] == 'P');
  if (pa != pb) throw fail("both ends must be values or both percentiles");
  auto number = [&](const std::string& s) {
    const std::string digits = pa ? s.substr(1) : s;
    char* end = nullptr;
    const double v = digits.empty() ? std::nan("") : std::strtod(digits.c_str(), &end);
    if (digits.empty() || end != digits.c_str() + digits.size() || !std::isfinite(v))
      throw fail("\"" + s + "\" is not a " + std::string(pa ? "percentile" : "finite number"));
    return v;
  };
  scale.lo = number(a);
  scale.hi = number(b);
  scale.mode = pa ? ColorScale::Mode::percentiles : ColorScale::Mode::values;
  if (!(scale.lo < scale.hi)) throw fail("LO must be less than HI");
  if (pa && (scale.lo < 0.0 || scale.hi > 100.0)) throw fail("percentiles lie between 0 and 100");
  if (!pa && log && !(scale.lo > 0.0) && !(scale.lo < 0.0 && scale.hi > 0.0))
    throw fail("with --log both values must be positive, or LO < 0 < HI for a symmetric log of a signed field");
  return scale;
}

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
