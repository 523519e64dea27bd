#pragma once
/// @file view.hpp
/// The viewer's view: the window geometry, the world ↔ framebuffer ↔ window transform (pan, zoom,
/// fit, keep-in-view), the screen areas the panel layout leaves to the scene, and picking and
/// dragging of handles and targets. It reads what it shows (nodes, handles, targets, mode) from
/// a Session and changes it only through the Session's public actions (set_control,
/// set_target), so it holds no physics; as the Session's observer it refits on a new scene, drops a
/// drag on a reset and follows the content after each step. Free of GL, GLFW and ImGui, it is
/// unit-tested without a window (tests/gui/test_viewer_logic.cpp).
///
/// Coordinates:
///   window       — GLFW screen coordinates of the cursor (origin top left, y down);
///   framebuffer  — pixels of the drawable = window × (framebuffer size / window size)
///                  (2 on a Retina display, 1 under X11 whatever the DPI);
///   world        — scene units, y up.
///   A "logical pixel" (the unit of every size constant below) is content_scale framebuffer pixels
///   (glfwGetWindowContentScale: 2 on Retina, Xft.dpi / 96 under X11).

#include "session.hpp"
#include "ui_state.hpp"

#include <Eigen/Core>

namespace softmanip::viewer {

using Eigen::Vector2d;

// ───────────────────────────── window geometry and view ─────────────────────────────

/// Sizes in logical pixels of the screen areas the UI reserves around the scene (ui.cpp draws them
/// at exactly these sizes, the view is fitted into what remains).
inline constexpr double kPanelWidth = 380.0;  ///< control panel on the left, at most (see default_panel_width)
inline constexpr double kMinPanelWidth = 220.0; ///< the narrowest the panel can be dragged
inline constexpr double kMaxPanelFraction = 0.7; ///< the widest, as a fraction of the window
inline constexpr double kCollapsedPanelWidth = 160.0; ///< a collapsed panel: its title bar only
inline constexpr double kCollapsedPanelHeight = 24.0;
inline constexpr double kLegendWidth = 120.0; ///< energy color bar on the right
inline constexpr double kStatusHeight = 30.0; ///< status line at the bottom
/// Margin kept between the content and the scene rectangle's edges by "keep in view".
inline constexpr double kKeepInViewMargin = 12.0;
/// Pick radius around handle centers, arrow tips and targets.
inline constexpr double kPickRadius = 12.0;
// kViewMargin and kArrowLengthFraction: softmanip/render/render.hpp, shared with the Cairo pictures.

struct Geometry {
  Vector2d window_size{1280.0, 720.0};      ///< glfwGetWindowSize
  Vector2d framebuffer_size{1280.0, 720.0}; ///< glfwGetFramebufferSize
  Vector2d content_scale{1.0, 1.0};         ///< glfwGetWindowContentScale
  /// Framebuffer pixels per window unit, per axis (1 when the window has no size yet).
  Vector2d framebuffer_per_window() const;
  /// Framebuffer pixels per logical pixel.
  double pixel_scale() const { return content_scale.x() > 0.0 ? content_scale.x() : 1.0; }
  /// Window units per logical pixel: what ImGui sizes (in window units) scale by.
  double ui_scale() const { return pixel_scale() / framebuffer_per_window().x(); }
  bool operator==(const Geometry&) const = default;
};

/// World (y up) → framebuffer pixels (y down), uniform scale.
struct ViewTransform {
  double scale = 1.0;                 ///< framebuffer pixels per world unit
  Vector2d origin = Vector2d::Zero(); ///< framebuffer position of the world origin
  Vector2d world_to_framebuffer(const Vector2d& w) const {
    return {origin.x() + scale * w.x(), origin.y() - scale * w.y()};
  }
  Vector2d framebuffer_to_world(const Vector2d& p) const {
    return {(p.x() - origin.x()) / scale, (origin.y() - p.y()) / scale};
  }
};

/// An axis-aligned rectangle (lo = top left in screen spaces).
struct Rect {
  Vector2d lo = Vector2d::Zero(), hi = Vector2d::Zero();
};

enum class MouseButton { left, right, middle };

enum class PickKind { none, handle_center, handle_tip, target };
struct Pick {
  PickKind kind = PickKind::none;
  int index = -1;
  double distance = 0.0; ///< framebuffer pixels from the cursor
};

enum class DragKind { none, translate_handle, rotate_handle, move_target, pan };
struct Drag {
  DragKind kind = DragKind::none;
  int index = -1;
  Vector2d grab_offset = Vector2d::Zero(); ///< world: grabbed point − cursor at press (translate, target)
  double cursor_angle = 0.0;               ///< last angle of cursor − handle center (rotate)
  Vector2d last_window = Vector2d::Zero(); ///< last cursor position (pan)
};

class View : private SessionObserver {
public:
  /// The view of `session`'s content, registered as its observer until destroyed (the session
  /// outlives it: the App declares it first).
  explicit View(Session& session) : app_(session) { app_.set_observer(this); }
  ~View() { app_.set_observer(nullptr); }
  View(const View&) = delete;
  View& operator=(const View&) = delete;

  void set_geometry(const Geometry& g);
  const Geometry& geometry() const { return geometry_; }
  bool has_geometry() const { return have_geometry_; }
  const ViewTransform& transform() const { return transform_; }

  /// The panel layout (its width as dragged, collapsed, keep in view).
  const PanelLayout& panel() const { return panel_; }
  double panel_width() const;
  double default_panel_width() const;
  void set_panel(double width_logical, bool collapsed);
  void set_keep_in_view(bool on);
  Rect scene_rect_window() const;
  Rect panel_rect_window() const;
  Rect status_rect_window() const;
  Rect content_rect_window() const;
  /// What fit_view fits, world coordinates (lo.x > hi.x when there is nothing).
  Rect content_world() const;

  Vector2d window_to_framebuffer(const Vector2d& p) const;
  Vector2d framebuffer_to_window(const Vector2d& p) const;
  Vector2d window_to_world(const Vector2d& p) const { return transform_.framebuffer_to_world(window_to_framebuffer(p)); }
  Vector2d world_to_window(const Vector2d& w) const { return framebuffer_to_window(transform_.world_to_framebuffer(w)); }
  double window_pixels_per_unit() const { return transform_.scale / geometry_.framebuffer_per_window().x(); }

  void fit_view();
  void zoom(double steps, const Vector2d& window_pos);
  void pan(const Vector2d& window_delta);
  /// Keep-in-view now (after a frame, a release): pans or refits so the content stays in sight.
  void follow_content();
  /// A new scene: the next geometry (or now, if known) fits the view.
  void content_replaced();

  Pick pick(const Vector2d& window_pos) const;
  void mouse_down(MouseButton b, const Vector2d& window_pos);
  void mouse_move(const Vector2d& window_pos);
  void mouse_up(MouseButton b, const Vector2d& window_pos);
  /// Ends a drag without applying it (a mode change).
  void cancel_drag() { drag_ = {}; }
  const Drag& drag() const { return drag_; }
  const Pick& hover() const { return hover_; }

private:
  void scene_replaced() override { content_replaced(); }
  void state_reset() override { cancel_drag(); }
  void stepped() override { follow_content(); }

  Session& app_; // the session shown
  Geometry geometry_;
  bool have_geometry_ = false;
  bool view_fitted_ = false;
  bool view_user_ = false; // panned or zoomed since the last fit
  ViewTransform transform_;
  PanelLayout panel_;
  Drag drag_;
  Pick hover_;
};

} // namespace softmanip::viewer
