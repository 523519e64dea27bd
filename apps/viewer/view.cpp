// The viewer's view: transform, screen areas, picking and dragging (see view.hpp).

#include "view.hpp"
#include "box.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace softmanip::viewer {

namespace {

/// Zoom factor per wheel step, and the zoom range relative to the fitted view.
constexpr double kZoomStep = 1.15;

Vector2d node(const Eigen::VectorXd& x, int i) { return x.segment<2>(2 * i); }

/// An angle difference wrapped to [−π, π) (a drag across ±π turns the short way).
double wrap_angle(double a) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, two_pi);
  if (a < 0) a += two_pi;
  return a - std::numbers::pi;
}

} // namespace

Vector2d Geometry::framebuffer_per_window() const {
  if (!(window_size.x() > 0.0 && window_size.y() > 0.0 && framebuffer_size.x() > 0.0 && framebuffer_size.y() > 0.0))
    return {1.0, 1.0};
  return framebuffer_size.cwiseQuotient(window_size);
}

// ───────────────────────────── geometry and view ─────────────────────────────

void View::set_geometry(const Geometry& g) {
  if (have_geometry_ && g == geometry_) return;
  // A minimized window has no size: keep the view for when it comes back.
  if (!(g.window_size.minCoeff() > 0.0 && g.framebuffer_size.minCoeff() > 0.0)) return;
  const bool scale_changed = !have_geometry_ || g.content_scale != geometry_.content_scale ||
                             g.framebuffer_per_window() != geometry_.framebuffer_per_window();
  const Vector2d old_fb = geometry_.framebuffer_size;
  geometry_ = g;
  have_geometry_ = true;
  if (!view_fitted_ || !view_user_ || scale_changed) {
    fit_view();
  } else {
    // The user moved the view: keep the scale, keep the content where it was relative to the center.
    transform_.origin += 0.5 * (g.framebuffer_size - old_fb);
  }
}

double View::default_panel_width() const {
  const double ui = geometry_.ui_scale();
  const double window_logical = geometry_.window_size.x() / (ui > 0.0 ? ui : 1.0);
  return std::max(kMinPanelWidth, std::min(kPanelWidth, 0.375 * window_logical));
}

double View::panel_width() const {
  const double ui = geometry_.ui_scale();
  const double window_logical = geometry_.window_size.x() / (ui > 0.0 ? ui : 1.0);
  const double w = panel_.width > 0.0 ? panel_.width : default_panel_width();
  return std::max(std::min(kMinPanelWidth, window_logical), std::min(w, kMaxPanelFraction * window_logical));
}

void View::set_panel(double width_logical, bool collapsed) {
  if (!std::isfinite(width_logical)) return;
  const double before = panel_.collapsed ? 0.0 : panel_width();
  if (!collapsed) panel_.width = width_logical; // a collapsed panel keeps its width for when it opens
  panel_.collapsed = collapsed;
  const double after = panel_.collapsed ? 0.0 : panel_width();
  if (std::abs(after - before) > 0.5 && have_geometry_ && !view_user_) fit_view();
}

void View::set_keep_in_view(bool on) {
  panel_.keep_in_view = on;
  if (on) follow_content();
}

Rect View::panel_rect_window() const {
  const double ui = geometry_.ui_scale();
  const Vector2d W = geometry_.window_size;
  const double w = (panel_.collapsed ? kCollapsedPanelWidth : panel_width()) * ui;
  const double h = panel_.collapsed ? kCollapsedPanelHeight * ui : W.y() - kStatusHeight * ui;
  return {{0.0, 0.0}, {std::min(w, W.x()), std::max(0.0, h)}};
}

Rect View::status_rect_window() const {
  const double ui = geometry_.ui_scale();
  const Vector2d W = geometry_.window_size;
  return {{0.0, std::max(0.0, W.y() - kStatusHeight * ui)}, W};
}

Rect View::scene_rect_window() const {
  const double ui = geometry_.ui_scale();
  const Vector2d W = geometry_.window_size;
  const double left = panel_.collapsed ? 0.0 : panel_width() * ui;
  const double top = panel_.collapsed ? kCollapsedPanelHeight * ui : 0.0;
  Rect r{{left, top}, {W.x() - kLegendWidth * ui, W.y() - kStatusHeight * ui}};
  if (r.hi.x() - r.lo.x() < 0.2 * W.x()) r.lo.x() = 0.0, r.hi.x() = W.x(); // a tiny window: use all of it
  if (r.hi.y() - r.lo.y() < 0.2 * W.y()) r.lo.y() = 0.0, r.hi.y() = W.y();
  return r;
}

void View::follow_content() {
  if (!panel_.keep_in_view || view_user_ || !have_geometry_ || drag_.kind != DragKind::none) return;
  const Rect c = content_rect_window();
  if (!(c.lo.x() <= c.hi.x()) || !c.lo.allFinite() || !c.hi.allFinite()) return;
  const Rect r = scene_rect_window();
  const double m = kKeepInViewMargin * geometry_.ui_scale();
  const Vector2d lo = r.lo.array() + m, hi = r.hi.array() - m;
  if ((c.hi - c.lo).x() > (hi - lo).x() || (c.hi - c.lo).y() > (hi - lo).y()) {
    fit_view(); // it no longer fits: zoom out
    return;
  }
  Vector2d shift = Vector2d::Zero(); // window units
  for (int k = 0; k < 2; ++k) {
    if (c.lo[k] < lo[k]) shift[k] = lo[k] - c.lo[k];
    else if (c.hi[k] > hi[k]) shift[k] = hi[k] - c.hi[k];
  }
  if (shift.squaredNorm() > 0.0) transform_.origin += window_to_framebuffer(shift);
}

Vector2d View::window_to_framebuffer(const Vector2d& p) const {
  return p.cwiseProduct(geometry_.framebuffer_per_window());
}

Vector2d View::framebuffer_to_window(const Vector2d& p) const {
  return p.cwiseQuotient(geometry_.framebuffer_per_window());
}

Rect View::content_world() const {
  Box box;
  for (int i = 0; i < app_.model().num_nodes; ++i)
    box.extend(node(app_.x(), i));
  for (int h = 0; h < app_.model().num_handles(); ++h) {
    box.extend(app_.handle_center(h));
    box.extend(app_.handle_tip(h));
  }
  for (const auto& a : app_.model().actuators) // a cable's pull point may lie off the body
    for (const Vector2d& p : a->polyline(app_.x()))
      box.extend(p);
  for (const Vector2d& p : app_.feature_positions())
    box.extend(p);
  for (const Vector2d& p : app_.targets())
    box.extend(p);
  return {box.lo, box.hi};
}

Rect View::content_rect_window() const {
  const Rect w = content_world();
  if (!(w.lo.x() <= w.hi.x())) return w;
  const Vector2d a = world_to_window({w.lo.x(), w.hi.y()}), b = world_to_window({w.hi.x(), w.lo.y()});
  return {a.cwiseMin(b), a.cwiseMax(b)};
}

void View::fit_view() {
  Box box;
  {
    const Rect w = content_world();
    box.extend(w.lo);
    box.extend(w.hi);
  }
  const Rect rw = scene_rect_window();
  const Vector2d lo = window_to_framebuffer(rw.lo), hi = window_to_framebuffer(rw.hi);
  const Vector2d center_fb = 0.5 * (lo + hi);
  if (box.empty()) {
    transform_.scale = 1.0;
    transform_.origin = center_fb;
  } else {
    double extent = box.extent();
    if (!(extent > 0.0)) extent = 1.0;
    const Vector2d size = (box.hi - box.lo).array() + 2.0 * kViewMargin * extent;
    transform_.scale = std::max(1e-12, std::min((hi.x() - lo.x()) / size.x(), (hi.y() - lo.y()) / size.y()));
    const Vector2d c = 0.5 * (box.lo + box.hi);
    transform_.origin = center_fb - transform_.scale * Vector2d(c.x(), -c.y());
  }
  view_fitted_ = true;
  view_user_ = false;
}

void View::zoom(double steps, const Vector2d& window_pos) {
  const Vector2d p = window_to_framebuffer(window_pos);
  const Vector2d w = transform_.framebuffer_to_world(p);
  transform_.scale = std::clamp(transform_.scale * std::pow(kZoomStep, steps), 1e-9, 1e12);
  transform_.origin = p - transform_.scale * Vector2d(w.x(), -w.y());
  view_user_ = true;
}

void View::pan(const Vector2d& window_delta) {
  transform_.origin += window_to_framebuffer(window_delta);
  view_user_ = true;
}

Pick View::pick(const Vector2d& window_pos) const {
  const Vector2d p = window_to_framebuffer(window_pos);
  Pick best;
  best.distance = kPickRadius * geometry_.pixel_scale();
  bool found = false;
  auto consider = [&](PickKind kind, int index, const Vector2d& world) {
    const double d = (transform_.world_to_framebuffer(world) - p).norm();
    if (d <= best.distance) {
      best = {kind, index, d};
      found = true;
    }
  };
  if (app_.mode() == Mode::simulate)
    for (int h = 0; h < app_.model().num_handles(); ++h) {
      if (!app_.handle_movable(h)) continue; // a clamp: nothing to drag
      consider(PickKind::handle_tip, h, app_.handle_tip(h));
      consider(PickKind::handle_center, h, app_.handle_center(h));
    }
  for (int f = 0; f < static_cast<int>(app_.targets().size()); ++f)
    consider(PickKind::target, f, app_.targets()[f]);
  return found ? best : Pick{};
}

void View::mouse_down(MouseButton b, const Vector2d& window_pos) {
  drag_ = {};
  if (b != MouseButton::left) {
    drag_.kind = DragKind::pan;
    drag_.last_window = window_pos;
    return;
  }
  const Pick pk = pick(window_pos);
  const Vector2d w = window_to_world(window_pos);
  drag_.index = pk.index;
  switch (pk.kind) {
  case PickKind::handle_center:
    drag_.kind = DragKind::translate_handle;
    drag_.grab_offset = app_.handle_center(pk.index) - w;
    break;
  case PickKind::handle_tip: {
    drag_.kind = DragKind::rotate_handle;
    const Vector2d d = w - app_.handle_center(pk.index);
    drag_.cursor_angle = std::atan2(d.y(), d.x());
    break;
  }
  case PickKind::target:
    drag_.kind = DragKind::move_target;
    drag_.grab_offset = app_.targets()[pk.index] - w;
    break;
  case PickKind::none: drag_.index = -1; break;
  }
  hover_ = pk;
}

void View::mouse_move(const Vector2d& window_pos) {
  if (drag_.kind == DragKind::none) {
    hover_ = pick(window_pos);
    return;
  }
  const Vector2d w = window_to_world(window_pos);
  const ControlLayout& layout = app_.model().controls;
  switch (drag_.kind) {
  case DragKind::translate_handle: {
    const int k = layout.handles[drag_.index].translation;
    if (k < 0) break;
    Eigen::VectorXd u = app_.control();
    u.segment<2>(k) = w + drag_.grab_offset - app_.model().handle_centers[drag_.index];
    app_.set_control(u); // projected: a bounded handle stops at its range
    break;
  }
  case DragKind::rotate_handle: {
    const Vector2d d = w - app_.handle_center(drag_.index);
    if (d.norm() <= 1e-9 * app_.arrow_length()) break; // on the center the angle is undefined
    const double a = std::atan2(d.y(), d.x());
    const int k = layout.handles[drag_.index].angle;
    if (k < 0) break;
    Eigen::VectorXd u = app_.control();
    u[k] = std::clamp(u[k] + wrap_angle(a - drag_.cursor_angle), layout.lower[k], layout.upper[k]);
    app_.set_control(u);
    drag_.cursor_angle = a;
    break;
  }
  case DragKind::move_target:
    app_.set_target(drag_.index, w + drag_.grab_offset);
    break;
  case DragKind::pan:
    pan(window_pos - drag_.last_window);
    drag_.last_window = window_pos;
    break;
  case DragKind::none: break;
  }
}

void View::mouse_up(MouseButton, const Vector2d& window_pos) {
  if (drag_.kind != DragKind::none && drag_.kind != DragKind::pan) mouse_move(window_pos);
  drag_ = {};
  hover_ = pick(window_pos);
  follow_content(); // a handle or target released over the panel comes back into sight
}

void View::content_replaced() {
  view_fitted_ = false;
  if (have_geometry_) fit_view();
}

} // namespace softmanip::viewer
