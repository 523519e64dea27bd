// The viewer's state and logic without a window (apps/viewer/app_state.hpp): picking at 1× and
// 2× content scale, drags that translate / rotate handles and move targets by the expected
// amounts, fit-to-view, zoom around the cursor, a failing solve that keeps the last good state,
// IK following a dragged target, dynamics stepping, shortcuts, scene save, derivative checks.

#include "app_state.hpp"
#include "benchmark.hpp"
#include "softmanip/material.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>
#include <numbers>
#include <string>

using namespace softmanip;
using namespace softmanip::viewer;

namespace {

/// An X11-like geometry (window = framebuffer) at `scale` × a 1280 × 760 logical window.
Geometry x11_geometry(double scale) {
  Geometry g;
  g.window_size = {1280.0 * scale, 760.0 * scale};
  g.framebuffer_size = g.window_size;
  g.content_scale = {scale, scale};
  return g;
}

/// A Retina-like geometry: window in points, framebuffer in pixels (2×).
Geometry retina_geometry() {
  Geometry g;
  g.window_size = {1280.0, 760.0};
  g.framebuffer_size = {2560.0, 1520.0};
  g.content_scale = {2.0, 2.0};
  return g;
}

struct App {
  explicit App(const Geometry& g, Scene scene = default_scene()) : app(std::move(scene), "test") {
    app.set_geometry(g);
  }
  AppState app;
};

/// Drags with the left button from `from` to `to` (window coordinates) in `steps` moves.
void drag(AppState& app, const Vector2d& from, const Vector2d& to, int steps = 8) {
  app.mouse_down(MouseButton::left, from);
  for (int k = 1; k <= steps; ++k)
    app.mouse_move(from + (to - from) * (static_cast<double>(k) / steps));
  app.mouse_up(MouseButton::left, to);
}

/// Converges statics (or IK) with a generous budget.
void settle(AppState& app, int frames = 30) {
  app.set_frame_budget(1.0);
  for (int k = 0; k < frames; ++k)
    app.update(1.0 / 60.0);
}

class Scales : public ::testing::TestWithParam<int> {
protected:
  Geometry geometry() const {
    return GetParam() == 0 ? x11_geometry(1.0) : GetParam() == 1 ? x11_geometry(2.0) : retina_geometry();
  }
};

INSTANTIATE_TEST_SUITE_P(Geometries, Scales, ::testing::Values(0, 1, 2), [](const auto& info) {
  return std::string(info.param == 0 ? "X11_1x" : info.param == 1 ? "X11_2x" : "Retina_2x");
});

} // namespace

TEST_P(Scales, WindowFramebufferWorldRoundTrip) {
  App a(geometry());
  const Vector2d w(500.25, 321.5);
  EXPECT_LT((a.app.world_to_window(a.app.window_to_world(w)) - w).norm(), 1e-9);
  const Vector2d ratio = a.app.geometry().framebuffer_per_window();
  EXPECT_LT((a.app.window_to_framebuffer(w) - w.cwiseProduct(ratio)).norm(), 1e-12);
  // The UI scale: window units per logical pixel.
  EXPECT_DOUBLE_EQ(a.app.geometry().ui_scale(), a.app.geometry().content_scale.x() / ratio.x());
}

TEST_P(Scales, PicksHandleCentersAndArrowTips) {
  App a(geometry());
  AppState& app = a.app;
  const double px =
      app.geometry().pixel_scale() / app.geometry().framebuffer_per_window().x(); // window units per logical px
  for (int h = 0; h < app.model().num_handles(); ++h) {
    const Vector2d c = app.world_to_window(app.handle_center(h)), t = app.world_to_window(app.handle_tip(h));
    Pick p = app.pick(c + Vector2d(4.0, -3.0) * px);
    EXPECT_EQ(p.kind, PickKind::handle_center);
    EXPECT_EQ(p.index, h);
    p = app.pick(t + Vector2d(-5.0, 6.0) * px);
    EXPECT_EQ(p.kind, PickKind::handle_tip);
    EXPECT_EQ(p.index, h);
    // Outside the pick radius (12 logical pixels) nothing is picked.
    EXPECT_EQ(app.pick(c + Vector2d(kPickRadius + 3.0, 0.0) * px).kind, PickKind::none);
    EXPECT_EQ(app.pick(t + Vector2d(0.0, -(kPickRadius + 3.0)) * px).kind, PickKind::none);
  }
  // The tip is L = 0.15 × the rest extent above the center (render.hpp's convention).
  EXPECT_DOUBLE_EQ(app.arrow_length(), 0.15);
  EXPECT_LT((app.handle_tip(1) - Vector2d(1.0, 0.65)).norm(), 1e-12);
  // Targets are picked in both modes, handles only in simulate mode.
  const Vector2d target = app.world_to_window(app.targets()[0]);
  EXPECT_EQ(app.pick(target).kind, PickKind::target);
  app.set_mode(Mode::manipulate);
  EXPECT_EQ(app.pick(app.world_to_window(app.handle_center(1))).kind, PickKind::none);
  EXPECT_EQ(app.pick(target).kind, PickKind::target);
}

TEST_P(Scales, DraggingTheCenterTranslatesTheHandle) {
  App a(geometry());
  AppState& app = a.app;
  const Vector2d c = app.world_to_window(app.handle_center(1));
  const Vector2d grab = c + Vector2d(2.0, -1.0); // off center: the grab offset is kept
  const Vector2d delta(-70.0, -90.0);            // window units, y down
  drag(app, grab, grab + delta);
  const double ppu = app.window_pixels_per_unit();
  const Vector2d expected(delta.x() / ppu, -delta.y() / ppu);
  EXPECT_LT((app.handle_translation(1) - expected).norm(), 1e-12);
  EXPECT_LT(app.handle_translation(0).norm(), 1e-15); // the other handle did not move
  EXPECT_DOUBLE_EQ(app.handle_angle(1), 0.0);
  // The solve follows: the right end nodes moved with the handle.
  settle(app, 3);
  ASSERT_TRUE(app.status().ok) << app.status().failure;
  for (int n : app.scene().handles[1].nodes)
    EXPECT_LT((node(app.x(), n) - node(app.model().rest, n) - expected).norm(), 1e-3);
}

TEST_P(Scales, DraggingTheTipRotatesTheHandle) {
  App a(geometry());
  AppState& app = a.app;
  const Vector2d c = app.world_to_window(app.handle_center(1)), t = app.world_to_window(app.handle_tip(1));
  const double r = (t - c).norm();
  // Along an arc of −50° (clockwise on screen means negative θ, since window y points down).
  const double phi0 = std::atan2(-(t.y() - c.y()), t.x() - c.x());
  const double turn = -50.0 * std::numbers::pi / 180.0;
  app.mouse_down(MouseButton::left, t);
  for (int k = 1; k <= 10; ++k) {
    const double phi = phi0 + turn * k / 10.0;
    app.mouse_move(c + r * Vector2d(std::cos(phi), -std::sin(phi)));
  }
  app.mouse_up(MouseButton::left, c + r * Vector2d(std::cos(phi0 + turn), -std::sin(phi0 + turn)));
  EXPECT_NEAR(app.handle_angle(1), turn, 1e-9);
  EXPECT_LT(app.handle_translation(1).norm(), 1e-15); // rotation only
}

TEST(ViewerLogic, RotationAccumulatesPastHalfATurn) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  const Vector2d c = app.world_to_window(app.handle_center(0)), t = app.world_to_window(app.handle_tip(0));
  const double r = (t - c).norm();
  app.mouse_down(MouseButton::left, t);
  const double total = 1.5 * std::numbers::pi; // through ±π without a jump
  for (int k = 1; k <= 30; ++k) {
    const double phi = std::numbers::pi / 2 + total * k / 30.0;
    app.mouse_move(c + r * Vector2d(std::cos(phi), -std::sin(phi)));
  }
  app.mouse_up(MouseButton::left,
               c + r * Vector2d(std::cos(std::numbers::pi / 2 + total), -std::sin(std::numbers::pi / 2 + total)));
  EXPECT_NEAR(app.handle_angle(0), total, 1e-9);
}

TEST_P(Scales, FitToViewFramesTheContent) {
  App a(geometry());
  AppState& app = a.app;
  app.zoom(5.0, {700.0, 300.0});
  app.pan({-123.0, 45.0});
  app.fit_view();
  const Rect r = app.scene_rect_window();
  // Everything drawn is inside the scene rectangle...
  std::vector<Vector2d> points;
  for (int i = 0; i < app.model().num_nodes; ++i)
    points.push_back(node(app.x(), i));
  for (int h = 0; h < app.model().num_handles(); ++h) {
    points.push_back(app.handle_center(h));
    points.push_back(app.handle_tip(h));
  }
  for (const Vector2d& p : app.targets())
    points.push_back(p);
  Vector2d lo = Vector2d::Constant(1e300), hi = -lo;
  for (const Vector2d& p : points) {
    const Vector2d w = app.world_to_window(p);
    EXPECT_GE(w.x(), r.lo.x() - 1e-9);
    EXPECT_LE(w.x(), r.hi.x() + 1e-9);
    EXPECT_GE(w.y(), r.lo.y() - 1e-9);
    EXPECT_LE(w.y(), r.hi.y() + 1e-9);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // ...and fills it along the limiting axis, with the 8% margin on each side.
  const double extent = (hi - lo).maxCoeff();
  const Vector2d size = (hi - lo).array() + 2.0 * kViewMargin * extent;
  const double ppu = app.window_pixels_per_unit();
  const double fill_x = size.x() * ppu / (r.hi.x() - r.lo.x()), fill_y = size.y() * ppu / (r.hi.y() - r.lo.y());
  EXPECT_NEAR(std::max(fill_x, fill_y), 1.0, 1e-9);
  // Centered.
  const Vector2d mid = app.world_to_window(0.5 * (lo + hi));
  EXPECT_LT((mid - 0.5 * (r.lo + r.hi)).norm(), 1e-6);
  // The scene rectangle leaves the panel, legend and status line out, in UI-scaled units.
  EXPECT_NEAR(r.lo.x(), app.panel_width() * app.geometry().ui_scale(), 1e-12);
  EXPECT_NEAR(app.panel_width(), kPanelWidth, 1e-12); // 1280 logical pixels wide: the full panel
}

TEST_P(Scales, ZoomKeepsThePointUnderTheCursor) {
  App a(geometry());
  AppState& app = a.app;
  const Vector2d cursor(800.0, 250.0);
  const Vector2d w = app.window_to_world(cursor);
  const double s0 = app.view().scale;
  app.zoom(3.0, cursor);
  EXPECT_NEAR(app.view().scale, s0 * std::pow(1.15, 3.0), 1e-9 * s0);
  EXPECT_LT((app.window_to_world(cursor) - w).norm(), 1e-12);
  // Pan by a window offset moves the content by exactly that offset.
  const Vector2d p = app.world_to_window(Vector2d(0.3, 0.5));
  app.pan({10.0, -20.0});
  EXPECT_LT((app.world_to_window(Vector2d(0.3, 0.5)) - p - Vector2d(10.0, -20.0)).norm(), 1e-9);
  // Right-drag pans too.
  const Vector2d q = app.world_to_window(Vector2d(0.3, 0.5));
  app.mouse_down(MouseButton::right, {600.0, 400.0});
  app.mouse_move({650.0, 380.0});
  app.mouse_up(MouseButton::right, {650.0, 380.0});
  EXPECT_LT((app.world_to_window(Vector2d(0.3, 0.5)) - q - Vector2d(50.0, -20.0)).norm(), 1e-9);
}

TEST_P(Scales, DraggingATargetUpdatesTheIkTargetsAndTheOptimizerFollows) {
  App a(geometry());
  AppState& app = a.app;
  app.set_mode(Mode::manipulate);
  settle(app, 2);
  const Vector2d t0 = app.targets()[0];
  const Vector2d from = app.world_to_window(t0);
  const double ppu = app.window_pixels_per_unit();
  const Vector2d delta(0.0, -40.0 * app.geometry().ui_scale());
  drag(app, from, from + delta);
  EXPECT_LT((app.targets()[0] - t0 - Vector2d(0.0, -delta.y() / ppu)).norm(), 1e-12);
  EXPECT_LT((app.goal().targets[0] - app.targets()[0]).norm(), 0.0 + 1e-15);
  settle(app, 40);
  ASSERT_FALSE(app.ik_status().error) << app.ik_status().message;
  const std::vector<Vector2d> f = app.feature_positions();
  for (size_t k = 0; k < f.size(); ++k)
    EXPECT_LT((f[k] - app.targets()[k]).norm(), 1e-3) << "feature " << k;
  EXPECT_GE(app.ik_status().restarts, 1);
  EXPECT_FALSE(app.objective_log().empty());
  // The handles moved: the optimizer drives the control.
  EXPECT_GT(app.control().norm(), 1e-4);
}

TEST(ViewerLogic, MovingATargetMidOptimizationWarmStartsFromTheCurrentState) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  app.set_mode(Mode::manipulate);
  app.set_target(0, app.targets()[0] + Vector2d(0.0, 0.08));
  app.set_frame_budget(1e-9); // one iteration per frame
  app.update(1.0 / 60.0);
  app.update(1.0 / 60.0);
  const Eigen::VectorXd u_mid = app.control();
  const int restarts = app.ik_status().restarts;
  app.set_target(1, app.targets()[1] + Vector2d(0.0, -0.02));
  app.update(1.0 / 60.0); // restart: ik_start at the current u and x, then one iteration
  EXPECT_EQ(app.ik_status().restarts, restarts + 1);
  EXPECT_EQ(app.ik_status().iterations, 1);
  // The restart began where the last iterate was (its first logged O is at u_mid, not at u = 0).
  EXPECT_GT(u_mid.norm(), 0.0);
}

TEST(ViewerLogic, AFailingSolveKeepsTheLastGoodState) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  settle(app, 2);
  ASSERT_TRUE(app.status().ok);
  const Eigen::VectorXd good = app.x();
  const std::uint64_t version = app.x_version();
  // One Newton iteration cannot reach a big rotation: the solve fails.
  app.approach_on_failure = false;
  app.newton_settings().max_iterations = 1;
  const ControlLayout::HandleSlots right = app.model().controls.handles[1];
  Eigen::VectorXd u = app.control();
  u.segment<2>(right.translation) = Vector2d(-0.3, 0.2);
  u[right.angle] = 1.5;
  app.set_control(u);
  app.update(1.0 / 60.0);
  EXPECT_FALSE(app.status().ok);
  EXPECT_NE(app.status().failure.find("statics failed"), std::string::npos) << app.status().failure;
  EXPECT_EQ(app.x(), good);            // the last good state is still what is drawn
  EXPECT_EQ(app.x_version(), version); // and nothing was re-uploaded
  EXPECT_EQ(app.control(), u);         // the handle stays where the user put it
  EXPECT_EQ(app.status().failures, 1);
  app.update(1.0 / 60.0); // keeps running, keeps failing, never throws
  EXPECT_EQ(app.x(), good);
  EXPECT_TRUE(app.state_json()["solve"]["failure"].get<std::string>().size() > 0);

  // Part of the way: with approach_on_failure, a smaller step converges and is shown.
  app.approach_on_failure = true;
  app.newton_settings().max_iterations = 3;
  for (int k = 0; k < 20 && !app.status().ok; ++k)
    app.update(1.0 / 60.0);
  EXPECT_TRUE(app.x().allFinite());

  // With the solver's limit back, the requested control is reached.
  app.newton_settings().max_iterations = 100;
  settle(app, 3);
  EXPECT_TRUE(app.status().ok) << app.status().failure;
  EXPECT_TRUE(app.status().failure.empty());
  EXPECT_EQ(app.solved_control(), u);
  EXPECT_NE(app.x(), good);
}

TEST(ViewerLogic, StaticsOnADearFactorizationRunsLiveAndReachesTheEquilibrium) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  app.update(1.0 / 60.0); // an ordinary solve measures what a factorization costs
  ASSERT_TRUE(app.status().ok) << app.status().failure;
  app.set_frame_budget(1e-9); // now every factorization is "dear": chord steps, the worker thread
  const ControlLayout::HandleSlots right = app.model().controls.handles[1];
  Eigen::VectorXd u = app.control();
  u[right.angle] = 0.4;
  app.set_control(u);
  int frames = 0;
  for (app.update(1.0 / 60.0); frames < 300 && app.status().partial; ++frames) {
    ASSERT_TRUE(app.status().ok) << app.status().failure;
    EXPECT_NE(app.status().message.find("live statics"), std::string::npos) << app.status().message;
    app.update(1.0 / 60.0);
  }
  ASSERT_LT(frames, 300);
  EXPECT_GT(frames, 0); // chord steps take frames (an ordinary solve would converge in one)
  EXPECT_NE(app.status().message.find("converged (live statics)"), std::string::npos) << app.status().message;
  EXPECT_EQ(app.solved_control(), u);
  StaticsWorkspace ws(app.model());
  Eigen::VectorXd x = app.model().rest;
  ASSERT_TRUE(solve_statics(app.model(), u, x, ws).converged);
  EXPECT_LT((app.x() - x).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(ViewerLogic, TheViewPicksAndDragsThroughTheAppsPublicActions) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  View& view = app.view_controller();
  view.fit_view();
  const Rect c = view.content_rect_window(), r = view.scene_rect_window();
  EXPECT_GE(c.lo.x(), r.lo.x());
  EXPECT_LE(c.hi.x(), r.hi.x());
  EXPECT_GE(c.lo.y(), r.lo.y());
  EXPECT_LE(c.hi.y(), r.hi.y());
  // The last handle's center picks as a handle center; a drag translates it by the cursor's motion.
  const int h = app.model().num_handles() - 1;
  ASSERT_TRUE(app.handle_movable(h));
  const Vector2d at = view.world_to_window(app.handle_center(h));
  const Pick p = view.pick(at);
  EXPECT_EQ(p.kind, PickKind::handle_center);
  EXPECT_EQ(p.index, h);
  const Vector2d before = app.handle_translation(h);
  view.mouse_down(MouseButton::left, at);
  view.mouse_move(at + Vector2d(20.0, 0.0));
  EXPECT_EQ(view.drag().kind, DragKind::translate_handle);
  view.mouse_up(MouseButton::left, at + Vector2d(20.0, 0.0));
  EXPECT_NEAR((app.handle_translation(h) - before).x(), 20.0 / view.window_pixels_per_unit(), 1e-9);
  EXPECT_NEAR((app.handle_translation(h) - before).y(), 0.0, 1e-9);
  // A mode change ends a drag in progress (the View is told by the app).
  view.mouse_down(MouseButton::left, view.world_to_window(app.handle_center(h)));
  ASSERT_EQ(view.drag().kind, DragKind::translate_handle);
  app.set_mode(Mode::manipulate);
  EXPECT_EQ(view.drag().kind, DragKind::none);
  // The panel layout is the View's: collapsing it gives the scene the whole width.
  view.set_panel(300.0, true);
  EXPECT_TRUE(view.panel().collapsed);
  EXPECT_EQ(view.scene_rect_window().lo.x(), 0.0);
}

TEST(ViewerLogic, BenchmarkDriverScriptsTheSwingAndHoldsTheTargetsAfterTheDrag) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  BenchmarkDriver bench(app);
  // Simulate mode: the last movable handle swings, starting from the scene's control.
  EXPECT_EQ(bench.swing(0), app.model().controls.project(app.scene().control));
  EXPECT_GT((bench.swing(30) - bench.swing(0)).norm(), 0.1);
  bench.drive(30);
  EXPECT_EQ(app.control(), bench.swing(30));
  // Manipulate mode: the targets follow the features of the swing's equilibria, then hold.
  app.set_mode(Mode::manipulate);
  const std::vector<Vector2d> start = app.targets();
  bench.drive(10, 20);
  const std::vector<Vector2d> at10 = app.targets();
  ASSERT_EQ(at10.size(), start.size());
  EXPECT_GT((at10[0] - start[0]).norm(), 1e-6);
  bench.drive(19, 20);
  const std::vector<Vector2d> last = app.targets();
  bench.drive(40, 20); // the settle phase: held at the drag's last frame
  EXPECT_EQ(app.targets(), last);
  // A rebuilt model (new physics) makes the driver solve its path again, on the new model.
  const std::uint64_t model_before = app.model_version();
  app.set_gravity(!app.parameters().gravity);
  ASSERT_NE(app.model_version(), model_before);
  bench.drive(10, 20);
  EXPECT_TRUE(app.targets()[0].allFinite());
  EXPECT_GT((app.targets()[0] - at10[0]).norm(), 1e-9); // gravity switched: other equilibria
}

TEST(ViewerLogic, ContinuousTargetDragNeverLeavesTheOptimizerStuck) {
  // A target dragged round a circle with one IK iteration per frame (deterministic): the plain
  // objective walks the bar onto stability limits, where a warm restart finds a saddle; the app
  // lets it snap to a stable equilibrium instead of failing on every later frame.
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  app.set_mode(Mode::manipulate);
  app.set_frame_budget(1e-9);
  BenchmarkDriver bench(app);
  for (int frame = 0; frame < 300; ++frame) {
    bench.drive(frame);
    app.update(1.0 / 60.0);
    ASSERT_FALSE(app.ik_status().error) << "frame " << frame << ": " << app.ik_status().message;
  }
  EXPECT_EQ(app.status().failures, 0);
  EXPECT_EQ(app.ik_status().restarts, 300);
  EXPECT_TRUE(app.x().allFinite());
  std::printf("unstable restarts that snapped: %d\n", app.ik_status().snaps);
}

TEST(ViewerLogic, AnIkThatCannotStartReportsAndKeepsTheState) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  settle(app, 2);
  const Eigen::VectorXd good = app.x();
  IkSettings s = app.ik_settings();
  s.method = IkMethod::gauss_newton;
  s.regularizer.kind = RegularizerKind::elastic; // not least squares: ik_start refuses
  s.regularizer.weight = 1.0;
  app.set_ik_settings(s);
  app.set_mode(Mode::manipulate);
  app.update(1.0 / 60.0);
  EXPECT_TRUE(app.ik_status().error);
  EXPECT_NE(app.ik_status().message.find("IK could not start"), std::string::npos);
  EXPECT_EQ(app.x(), good);
  // Choosing a method that works restarts the optimization.
  s.method = IkMethod::lbfgs;
  app.set_ik_settings(s);
  app.update(1.0 / 60.0);
  EXPECT_FALSE(app.ik_status().error) << app.ik_status().message;
  EXPECT_TRUE(app.ik_status().running);
}

TEST(ViewerLogic, DynamicsStepsPauseAndSingleStep) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  // The stepping logic, not the frame budget: a loaded machine or a sanitizer build must not spread
  // the first step (its symbolic analysis) over two frames.
  app.set_frame_budget(1.0);
  app.set_dynamics(true);
  const double h = app.parameters().timestep;
  app.update(h); // exactly one implicit-Euler step
  ASSERT_TRUE(app.status().ok) << app.status().failure;
  EXPECT_GT(app.velocity().norm(), 0.0); // gravity pulls
  const Eigen::VectorXd x1 = app.x();
  app.set_paused(true);
  app.update(h);
  EXPECT_EQ(app.x(), x1);
  app.single_step();
  app.update(0.0);
  EXPECT_NE(app.x(), x1);
  // Slow motion: a fifth of the time, so one frame of h takes no step, five frames take one.
  app.set_paused(false);
  app.set_slow_motion(true);
  const Eigen::VectorXd x2 = app.x();
  app.update(h);
  EXPECT_EQ(app.x(), x2);
  for (int k = 0; k < 4; ++k)
    app.update(h);
  EXPECT_NE(app.x(), x2);
}

TEST(ViewerLogic, ShortcutsAndParameters) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  settle(app, 2);
  EXPECT_TRUE(apply_shortcut(app, ' '));
  EXPECT_EQ(app.mode(), Mode::manipulate);
  EXPECT_TRUE(apply_shortcut(app, ' '));
  EXPECT_EQ(app.mode(), Mode::simulate);
  EXPECT_TRUE(apply_shortcut(app, 'd'));
  EXPECT_TRUE(app.dynamics());
  EXPECT_TRUE(apply_shortcut(app, 's'));
  EXPECT_TRUE(app.slow_motion());
  EXPECT_TRUE(apply_shortcut(app, 'p'));
  EXPECT_TRUE(app.paused());
  EXPECT_FALSE(apply_shortcut(app, 'z'));
  // Gravity off rebuilds the model and keeps x.
  const Eigen::VectorXd x = app.x();
  EXPECT_GT(app.model().external_force.norm(), 0.0);
  EXPECT_TRUE(apply_shortcut(app, 'g'));
  EXPECT_FALSE(app.parameters().gravity);
  EXPECT_EQ(app.model().external_force.norm(), 0.0);
  EXPECT_EQ(app.x(), x);
  // A material change takes effect at once (new model, same x).
  Parameters p = app.parameters();
  p.material.set("mu", 2.0 * p.material.mu());
  p.pin_stiffness = 1e5;
  app.set_parameters(p);
  EXPECT_DOUBLE_EQ(app.model().material.mu(), 2048.0);
  EXPECT_DOUBLE_EQ(app.model().pin_stiffness, 1e5);
  EXPECT_EQ(app.x(), x);
  // Invalid values are ignored.
  p.material.set("kappa", -1.0);
  app.set_parameters(p);
  EXPECT_DOUBLE_EQ(app.model().material.kappa(), 1024.0);
  // The material model switches the density (a new model); an unknown name is ignored.
  p = app.parameters();
  p.material.model = "stvk";
  app.set_parameters(p);
  EXPECT_EQ(app.model().material.model, "stvk");
  EXPECT_EQ(app.model().material_model->small_strain().mu, 2048.0);
  p.material.model = "no-such-material";
  app.set_parameters(p);
  EXPECT_EQ(app.model().material.model, "stvk");
  // Reset: rest positions, the scene's control and targets.
  Eigen::VectorXd u = app.control();
  u[app.model().controls.handles[1].angle] = 0.3;
  app.set_control(u);
  app.set_target(0, {0.1, 0.9});
  EXPECT_TRUE(apply_shortcut(app, 'r'));
  EXPECT_EQ(app.x(), app.model().rest);
  EXPECT_EQ(app.control(), app.scene().control);
  EXPECT_EQ(app.targets()[0], app.scene().targets[0]);
}

TEST(ViewerLogic, StateJsonAndSceneSave) {
  App a(x11_geometry(2.0));
  AppState& app = a.app;
  settle(app, 2);
  const ControlLayout::HandleSlots right = app.model().controls.handles[1];
  Eigen::VectorXd u = app.control();
  u.segment<2>(right.translation) = Vector2d(-0.05, 0.1);
  u[right.angle] = 0.25;
  app.set_control(u);
  app.set_target(1, {0.7, 0.6});
  settle(app, 3);
  const auto j = app.state_json();
  EXPECT_EQ(j["mode"], "simulate");
  EXPECT_EQ(j["content_scale"][0].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["handle_angles"][1].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(j["handles"][1]["translation"][0].get<double>(), -0.05);
  const Vector2d cw = app.world_to_window(app.handle_center(1)), tw = app.world_to_window(app.handle_tip(1));
  EXPECT_DOUBLE_EQ(j["handles"][1]["center_window"][0].get<double>(), cw.x());
  EXPECT_DOUBLE_EQ(j["handles"][1]["tip_window"][1].get<double>(), tw.y());
  EXPECT_EQ(j["positions"].size(), 90u);
  EXPECT_DOUBLE_EQ(j["targets"][1][0].get<double>(), 0.7);
  EXPECT_EQ(j["handles"][1]["nodes"].size(), 3u);

  const std::string path = (std::filesystem::temp_directory_path() / "softmanip-viewer-test-scene.json").string();
  ASSERT_EQ(app.save_scene(path), "");
  const Scene back = load_scene(path);
  std::remove(path.c_str());
  EXPECT_LT((back.control - u).norm(), 1e-15);
  EXPECT_EQ(back.targets[1], Vector2d(0.7, 0.6));
  EXPECT_EQ(back.mesh.num_triangles(), app.scene().mesh.num_triangles());
  EXPECT_NE(app.save_scene("/nonexistent-dir/x.json"), "");
}

namespace {
std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}
} // namespace

TEST(ViewerLogic, SaveResultGoesThroughTheLibrarysOutputTable) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  settle(app, 2);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "softmanip-viewer-test-result";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Simulate mode: the equilibrium with the solve's summary.
  ASSERT_EQ(app.save_result((dir / "s.json").string()), "");
  const nlohmann::json s = nlohmann::json::parse(read_file((dir / "s.json").string()));
  ASSERT_EQ(s["positions"].size(), static_cast<std::size_t>(app.model().num_nodes));
  EXPECT_EQ(s["positions"][3][0].get<double>(), app.x()[6]);
  EXPECT_EQ(s["converged"].get<bool>(), app.status().ok);
  EXPECT_TRUE(s.contains("scene"));
  ASSERT_EQ(app.save_result((dir / "s.vtu").string()), "");
  EXPECT_EQ(read_file((dir / "s.vtu").string()).rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"", 0), 0u);
  // Manipulate mode: the IK result record, the CLI's members.
  app.set_mode(Mode::manipulate);
  settle(app, 40);
  ASSERT_EQ(app.save_result((dir / "ik.json").string()), "");
  const nlohmann::json ik = nlohmann::json::parse(read_file((dir / "ik.json").string()));
  for (const char* key : {"control", "positions", "objective", "outcome", "history", "method", "targets", "scene"})
    EXPECT_TRUE(ik.contains(key)) << key;
  EXPECT_EQ(ik["iterations"].get<int>(), app.ik_status().iterations);
  EXPECT_NEAR(ik["objective"].get<double>(), app.target_objective(), 1e-15);
  // Refused: an extension outside the table, a missing folder; nothing is left behind.
  EXPECT_NE(app.save_result((dir / "r.txt").string()).find("unsupported extension \".txt\""), std::string::npos);
  EXPECT_NE(app.save_result((dir / "missing" / "r.json").string()).find("cannot write"), std::string::npos);
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"ik.json", "s.json", "s.vtu"}));
  std::filesystem::remove_all(dir);
}

TEST(ViewerLogic, DerivativeChecksRunInTheBackground) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  // Away from the optimum (targets moved in simulate mode, no optimizer): dO/du is not ~0.
  app.set_target(0, app.targets()[0] + Vector2d(0.0, 0.05));
  Eigen::VectorXd u = app.control();
  u[app.model().controls.handles[1].angle] = 0.2;
  app.set_control(u);
  settle(app, 2);
  app.start_energy_check();
  app.start_gradient_check();
  app.wait_for_checks();
  ASSERT_TRUE(app.energy_check().has_value());
  EXPECT_EQ(app.energy_check()->error, "");
  ASSERT_FALSE(app.energy_check()->checks.empty());
  EXPECT_EQ(app.energy_check()->checks.back().term, "total");
  for (const DerivativeCheck& c : app.energy_check()->checks)
    EXPECT_TRUE(c.passed) << c.term;
  ASSERT_TRUE(app.gradient_check().has_value());
  EXPECT_EQ(app.gradient_check()->error, "");
  ASSERT_EQ(app.gradient_check()->paths.size(), 6u);
  for (const GradientPathCheck& c : app.gradient_check()->paths) {
    EXPECT_EQ(c.error, "") << to_string(c.path);
    EXPECT_LT(c.rel_error, 1e-4) << to_string(c.path);
  }
}

TEST(ViewerLogic, BarScene) {
  const Scene s = parse_bar_scene("250x21");
  EXPECT_EQ(s.mesh.num_triangles(), 2 * 249 * 20);
  EXPECT_EQ(s.num_handles(), 2);
  EXPECT_THROW(parse_bar_scene("250"), InputError);
  EXPECT_THROW(parse_bar_scene("1x5"), InputError);
  const TimingStats t = timing_stats({4.0, 1.0, 3.0, 2.0});
  EXPECT_DOUBLE_EQ(t.mean, 2.5);
  EXPECT_DOUBLE_EQ(t.median, 2.5);
  EXPECT_DOUBLE_EQ(t.max, 4.0);
  EXPECT_DOUBLE_EQ(t.p95, 4.0);
}

TEST(ViewerLogic, ExactPinsCheckbox) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  settle(app, 2);
  Parameters p = app.parameters();
  p.exact_pins = true;
  app.set_parameters(p);
  EXPECT_TRUE(app.parameter_notice().empty()) << app.parameter_notice();
  EXPECT_EQ(app.model().pin_mode, PinMode::exact);
  EXPECT_EQ(app.current_scene().pin_mode, PinMode::exact);
  Eigen::VectorXd u = app.control();
  u[app.model().controls.handles[1].angle] = 0.3; // turn the right handle
  app.set_control(u);
  settle(app, 5);
  ASSERT_TRUE(app.status().ok) << app.status().message;
  const Eigen::VectorXd anchors = pin_anchors(app.model(), app.control());
  for (size_t j = 0; j < app.model().pins.size(); ++j)
    EXPECT_EQ(node(app.x(), app.model().pins[j].node), Eigen::Vector2d(anchors.segment<2>(2 * j))) << "pin " << j;

  // A node on two handles has no single place to be: the switch is refused and says why.
  Scene shared = default_scene();
  shared.handles[1].nodes.push_back(shared.handles[0].nodes[0]);
  app.load(shared, "shared");
  settle(app, 2);
  p = app.parameters();
  EXPECT_FALSE(p.exact_pins);
  p.exact_pins = true;
  app.set_parameters(p);
  EXPECT_FALSE(app.parameters().exact_pins);
  EXPECT_EQ(app.model().pin_mode, PinMode::penalty);
  EXPECT_NE(app.parameter_notice().find("one handle only"), std::string::npos) << app.parameter_notice();
}

namespace {

/// The course's bar (30 × 4 nodes) clamped at its left end by a fixed handle, with a cable along
/// its lower side (tension range `tension_range`, "[0, 5]" or "[0, null]") and, optionally, a
/// cavity over the middle third of its two inner rows (pressure unbounded).
Scene cable_scene(const std::string& tension_range = "[0, 5]", bool cavity = false) {
  std::string cavities;
  if (cavity) {
    std::string loop;
    for (int c = 8; c <= 22; ++c)
      loop += std::to_string(c * 4 + 1) + ", ";
    for (int c = 22; c >= 8; --c)
      loop += std::to_string(c * 4 + 2) + (c > 8 ? ", " : "");
    cavities = R"(, "cavities": [{"nodes": [)" + loop + "]}]";
  }
  return parse_scene(R"({"mesh": {"bar": {"columns": 30, "rows": 4}},
    "handles": [{"box": [[0, 0.4], [0.001, 0.6]], "fixed": true}],
    "cables": [{"points": [{"point": [0.05, 0.46]}, {"point": [0.5, 0.46]}, {"point": [0.95, 0.46]}],
                "tension_range": )" +
                     tension_range + "}]" + cavities + R"(,
    "features": [{"node": 119}], "targets": [[0.9, 0.4]],
    "control": [1.0)" + (cavity ? ", 0.0" : "") + "]}");
}

} // namespace

TEST(ViewerLogic, CableTensionThroughTheAppStateChangesTheEquilibriumWithinItsRange) {
  App a(x11_geometry(1.0), cable_scene());
  AppState& app = a.app;
  ASSERT_EQ(app.num_actuators(), 1);
  EXPECT_EQ(app.model().num_controls(), 1); // a fixed handle owns no controls
  EXPECT_DOUBLE_EQ(app.actuator_value(0), 1.0);
  settle(app, 3);
  ASSERT_TRUE(app.status().ok) << app.status().failure;
  const Vector2d tip1 = node(app.x(), 119);
  // A taut cable along the lower side bends the free end down, more with more tension.
  app.set_actuator_value(0, 4.0);
  EXPECT_DOUBLE_EQ(app.actuator_value(0), 4.0);
  EXPECT_DOUBLE_EQ(app.control()[app.model().controls.actuators[0][0]], 4.0);
  settle(app, 5);
  ASSERT_TRUE(app.status().ok) << app.status().failure;
  EXPECT_DOUBLE_EQ(app.solved_control()[0], 4.0);
  const Vector2d tip4 = node(app.x(), 119);
  EXPECT_LT(tip4.y(), tip1.y() - 1e-3) << "tip " << tip1.transpose() << " -> " << tip4.transpose();
  // Clamped to the range [0, 5]; the slider spans exactly that range.
  app.set_actuator_value(0, 100.0);
  EXPECT_DOUBLE_EQ(app.actuator_value(0), 5.0);
  app.set_actuator_value(0, -3.0);
  EXPECT_DOUBLE_EQ(app.actuator_value(0), 0.0);
  const Range r = app.actuator_slider_range(0);
  EXPECT_DOUBLE_EQ(r.lower, 0.0);
  EXPECT_DOUBLE_EQ(r.upper, 5.0);
  // set_control honours the bounds too.
  app.set_control(Eigen::VectorXd::Constant(1, 7.0));
  EXPECT_DOUBLE_EQ(app.actuator_value(0), 5.0);
  // The state dump carries the tension and its range.
  const auto j = app.state_json();
  ASSERT_EQ(j["cables"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["cables"][0]["tension"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(j["cables"][0]["range"][1].get<double>(), 5.0);
  EXPECT_EQ(j["cables"][0]["points"].size(), 3u);
  EXPECT_TRUE(j["cavities"].empty());
}

TEST(ViewerLogic, UnboundedActuatorSlidersSpanTenBodyWeights) {
  App a(x11_geometry(1.0), cable_scene("[0, null]", true));
  AppState& app = a.app;
  ASSERT_EQ(app.num_actuators(), 2);
  // W = Σ m |g| = (1 × 0.1 × ρ = 1) × 10.
  EXPECT_NEAR(app.force_scale(), 1.0, 1e-12);
  Range r = app.actuator_slider_range(0);
  EXPECT_DOUBLE_EQ(r.lower, 0.0);
  EXPECT_NEAR(r.upper, 10.0, 1e-12);
  // A pressure: the same force over the cavity's size √A, both ways. The loop spans columns
  // 8…22 (14/29 of the length) and one row spacing (0.1/3) in height.
  const double size = std::sqrt((14.0 / 29.0) * (0.1 / 3.0));
  r = app.actuator_slider_range(1);
  EXPECT_NEAR(r.upper, 10.0 / size, 1e-9);
  EXPECT_NEAR(r.lower, -10.0 / size, 1e-9);
  app.set_actuator_span_factor(2.0);
  EXPECT_NEAR(app.actuator_slider_range(0).upper, 2.0, 1e-12);
  // The slider always reaches the current value.
  app.set_actuator_value(0, 30.0);
  EXPECT_DOUBLE_EQ(app.actuator_slider_range(0).upper, 30.0);
  // A pressure re-solves like a tension; the dump lists it under "cavities".
  app.set_actuator_value(0, 2.0);
  app.set_actuator_value(1, 50.0);
  settle(app, 5);
  ASSERT_TRUE(app.status().ok) << app.status().failure;
  const auto j = app.state_json();
  ASSERT_EQ(j["cavities"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["cavities"][0]["pressure"].get<double>(), 50.0);
  EXPECT_TRUE(j["cavities"][0]["range"][0].is_null()); // −∞
  EXPECT_DOUBLE_EQ(j["cables"][0]["tension"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["cavities"][0]["solved"].get<double>(), 50.0);
}

TEST(ViewerLogic, FixedHandleIsNeitherPickedNorDragged) {
  App a(x11_geometry(1.0), cable_scene());
  AppState& app = a.app;
  settle(app, 2);
  ASSERT_FALSE(app.handle_movable(0));
  EXPECT_EQ(app.handle_translation(0), Vector2d::Zero());
  EXPECT_EQ(app.handle_angle(0), 0.0);
  EXPECT_EQ(app.handle_tip(0), app.handle_center(0)); // no arrow
  const Vector2d c = app.world_to_window(app.handle_center(0));
  EXPECT_EQ(app.pick(c).kind, PickKind::none);
  const Eigen::VectorXd u = app.control();
  drag(app, c, c + Vector2d(80.0, -60.0));
  EXPECT_EQ(app.drag().kind, DragKind::none);
  EXPECT_EQ(app.control(), u);
  settle(app, 2);
  for (int n : app.scene().handles[0].nodes)
    EXPECT_LT((node(app.x(), n) - node(app.model().rest, n)).norm(), 1e-4);
  const auto j = app.state_json();
  EXPECT_TRUE(j["handles"][0]["fixed"].get<bool>());
  EXPECT_DOUBLE_EQ(j["handle_angles"][0].get<double>(), 0.0);
  // A movable handle of the default scene is not fixed.
  App b(x11_geometry(1.0));
  EXPECT_FALSE(b.app.state_json()["handles"][0]["fixed"].get<bool>());
}

TEST(ViewerLogic, AnUnreachableTargetSaysSoInTheStatusAsTheCommandLineDoes) {
  // The cable finger's only control is its tension (≥ 0): a cable pulls, so a target above the
  // tip is out of reach, and the optimizer settles at T = 0, the best fit.
  App a(x11_geometry(1.0), cable_scene());
  AppState& app = a.app;
  app.set_mode(Mode::manipulate);
  EXPECT_EQ(app.ik_outcome(), ""); // not settled yet
  app.set_target(0, app.feature_positions()[0] + Vector2d(0.0, 0.2));
  for (int k = 0; k < 300 && !app.ik_settled(); ++k) settle(app, 1);
  ASSERT_TRUE(app.ik_settled()) << app.ik_status().message;
  EXPECT_GT(app.target_objective(), 1e-3);
  EXPECT_EQ(app.ik_outcome(), "stationary: the targets are not reachable; best fit found");
  EXPECT_EQ(app.status().message, app.ik_outcome()); // not just "equilibrium"
  EXPECT_NE(app.ik_status().message.find("not reachable; best fit found (O_targets "), std::string::npos)
      << app.ik_status().message;
  // Simulate mode has no outcome.
  app.set_mode(Mode::simulate);
  EXPECT_EQ(app.ik_outcome(), "");

  // Reachable targets (the default scene's features lifted a little) read "targets reached".
  App b(x11_geometry(1.0));
  AppState& reach = b.app;
  reach.set_mode(Mode::manipulate);
  reach.set_target(0, reach.targets()[0] + Vector2d(0.0, 0.02));
  for (int k = 0; k < 300 && !reach.ik_settled(); ++k) settle(reach, 1);
  ASSERT_TRUE(reach.ik_settled()) << reach.ik_status().message;
  EXPECT_EQ(reach.ik_outcome(), "targets reached") << reach.ik_status().message;
  EXPECT_EQ(reach.status().message, "targets reached");
  EXPECT_NE(reach.ik_status().message.find("targets reached (O_targets "), std::string::npos)
      << reach.ik_status().message;
}

TEST(ViewerLogic, ManipulationOptimizesTheTensionWithinItsRange) {
  App a(x11_geometry(1.0), cable_scene());
  AppState& app = a.app;
  settle(app, 2);
  app.set_mode(Mode::manipulate);
  const double before = app.actuator_value(0);
  app.set_actuator_value(0, 3.0); // the optimizer owns u here: ignored
  EXPECT_DOUBLE_EQ(app.actuator_value(0), before);
  settle(app, 40);
  EXPECT_FALSE(app.ik_status().error) << app.ik_status().message;
  // The only control is the tension: the optimizer moved it (the target is below the tip) and
  // kept it within [0, 5].
  EXPECT_NE(app.actuator_value(0), before);
  EXPECT_GE(app.actuator_value(0), 0.0);
  EXPECT_LE(app.actuator_value(0), 5.0);
  EXPECT_DOUBLE_EQ(app.state_json()["cables"][0]["tension"].get<double>(), app.actuator_value(0));
}

// ───────────────────────────── panel, status line, keep in view ─────────────────────────────

namespace {

Geometry small_window() {
  Geometry g;
  g.window_size = {800.0, 500.0};
  g.framebuffer_size = g.window_size;
  return g;
}

bool inside(const Rect& r, const Vector2d& p) {
  return p.x() >= r.lo.x() - 1e-9 && p.x() <= r.hi.x() + 1e-9 && p.y() >= r.lo.y() - 1e-9 && p.y() <= r.hi.y() + 1e-9;
}

} // namespace

TEST(ViewerLogic, TheLegendFitsAnEightHundredByFiveHundredWindowAndLarger) {
  // The legend spans the window's height above the status line; the font is 15 px per UI unit.
  for (const double scale : {1.0, 2.0})
    for (const Vector2d& size : {Vector2d(800.0, 500.0), Vector2d(1240.0, 760.0), Vector2d(1920.0, 1080.0)}) {
      const double h = scale * (size.y() - kStatusHeight), font = 15.0 * scale; // window pixels
      for (int rows = 0; rows <= 3; ++rows) {
        const LegendLayout l = legend_layout(h, font, rows);
        const std::string what = std::to_string(size.x()) + " x " + std::to_string(size.y()) + " at scale " +
                                 std::to_string(scale) + ", " + std::to_string(rows) + " rows";
        EXPECT_GE(l.bar_top, 3.6 * font - 1e-9) << what << ": the heading fits above the bar";
        EXPECT_GE(l.bar_bottom - l.bar_top, 0.3 * h) << what << ": a readable bar";
        EXPECT_LE(l.end + 0.4 * font, h + 1e-9) << what << ": the last row is inside the legend";
        EXPECT_NEAR(l.end - l.rows_top, kLegendRow * font * rows, 1e-9) << what;
      }
    }
  // A tall window keeps the bar in the middle 60%.
  const LegendLayout tall = legend_layout(1050.0, 15.0, 3);
  EXPECT_NEAR(tall.bar_top, 210.0, 1e-9);
  EXPECT_NEAR(tall.bar_bottom, 840.0, 1e-9);
}

TEST(ViewerLogic, PanelFitsASmallWindowIsResizableAndCollapsible) {
  App a(small_window());
  AppState& app = a.app;
  // 800 × 500: the panel takes 300 px (not 380, half the window), the status line the whole width.
  EXPECT_NEAR(app.panel_width(), 300.0, 1e-9);
  const Rect panel = app.panel_rect_window(), status = app.status_rect_window(), scene = app.scene_rect_window();
  EXPECT_NEAR(status.lo.x(), 0.0, 1e-12);
  EXPECT_NEAR(status.hi.x(), 800.0, 1e-12);
  EXPECT_NEAR(status.hi.y(), 500.0, 1e-12);
  EXPECT_LE(panel.hi.y(), status.lo.y() + 1e-9) << "the panel ends above the status line";
  EXPECT_NEAR(scene.lo.x(), panel.hi.x(), 1e-9);
  EXPECT_GT(scene.hi.x() - scene.lo.x(), 300.0);
  // Dragged wider: clamped at 70% of the window; the view refits into what is left.
  const double scale_before = app.view().scale;
  app.set_panel(420.0, false);
  EXPECT_NEAR(app.panel_width(), 420.0, 1e-9);
  EXPECT_LT(app.view().scale, scale_before);
  EXPECT_NEAR(app.scene_rect_window().lo.x(), 420.0, 1e-9);
  app.set_panel(1000.0, false);
  EXPECT_NEAR(app.panel_width(), 0.7 * 800.0, 1e-9);
  app.set_panel(100.0, false);
  EXPECT_NEAR(app.panel_width(), kMinPanelWidth, 1e-9);
  // Collapsed: the scene gets the whole width (below the panel's title bar).
  app.set_panel(300.0, true);
  EXPECT_TRUE(app.panel_collapsed());
  EXPECT_NEAR(app.scene_rect_window().lo.x(), 0.0, 1e-12);
  EXPECT_GT(app.view().scale, scale_before);
  const Rect c = app.content_rect_window();
  EXPECT_TRUE(inside(app.scene_rect_window(), c.lo) && inside(app.scene_rect_window(), c.hi));
  // Reopened: the width it had.
  app.set_panel(0.0, false);
  EXPECT_FALSE(app.panel_collapsed());
}

TEST(ViewerLogic, KeepInViewBringsAHandleDraggedUnderThePanelBack) {
  App a(small_window());
  AppState& app = a.app;
  settle(app, 2);
  ASSERT_TRUE(app.keep_in_view());
  // Drag the left handle's center onto the panel and release it there.
  const Vector2d from = app.world_to_window(app.handle_center(0));
  const Vector2d to(60.0, from.y());
  drag(app, from, to);
  EXPECT_LT(app.handle_translation(0).x(), -0.1) << "the handle moved left";
  settle(app, 3);
  const Rect scene = app.scene_rect_window();
  for (int h = 0; h < app.model().num_handles(); ++h) {
    EXPECT_TRUE(inside(scene, app.world_to_window(app.handle_center(h)))) << "handle " << h;
    EXPECT_TRUE(inside(scene, app.world_to_window(app.handle_tip(h)))) << "tip " << h;
  }
  // Off: the view stays where it is.
  App b(small_window());
  b.app.set_keep_in_view(false);
  settle(b.app, 2);
  drag(b.app, b.app.world_to_window(b.app.handle_center(0)), to);
  settle(b.app, 3);
  EXPECT_FALSE(inside(b.app.scene_rect_window(), b.app.world_to_window(b.app.handle_center(0))));
  // While the user has zoomed, keep in view does not fight them.
  App c(small_window());
  c.app.zoom(8.0, {550.0, 250.0});
  const ViewTransform zoomed = c.app.view();
  settle(c.app, 3);
  EXPECT_EQ(c.app.view().scale, zoomed.scale);
  EXPECT_EQ(c.app.view().origin, zoomed.origin);
}

TEST(ViewerLogic, LoadByNameAndAFailedLoadKeepsTheScene) {
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  const int nodes = app.model().num_nodes;
  const std::string err = app.load_file("/nonexistent/scene.json");
  EXPECT_NE(err.find("/nonexistent/scene.json"), std::string::npos) << err;
  EXPECT_EQ(app.model().num_nodes, nodes);
  EXPECT_EQ(app.scene_name(), "test");
  // The name --scene-bar shows in the Files field loads that bar back.
  EXPECT_EQ(app.load_file("bar 20x4"), "");
  EXPECT_EQ(app.model().num_nodes, 80);
  EXPECT_EQ(app.scene_name(), "bar 20x4");
  EXPECT_EQ(load_named_scene("bar 250x21").mesh.num_triangles(), 2 * 249 * 20);
  EXPECT_EQ(load_named_scene("default").mesh.num_triangles(), default_scene().mesh.num_triangles());
  EXPECT_THROW(load_named_scene("bar 1x1"), InputError);
}

TEST(ViewerLogic, OutputPathsAreCheckedUpFront) {
  EXPECT_EQ(check_output_path("shot.png", ".png"), "");
  EXPECT_NE(check_output_path("/nonexistent-folder/shot.png", ".png").find("does not exist"), std::string::npos);
  EXPECT_NE(check_output_path("shot.jpg", ".png").find("unsupported extension"), std::string::npos);
  EXPECT_NE(check_output_path(std::filesystem::temp_directory_path().string(), "").find("is a directory"),
            std::string::npos);
}

TEST(ViewerLogic, ObjectivePlotAxes) {
  const ObjectivePlotAxes a = objective_plot_axes({1.0, 1e-3, 2e-7, 3e-12});
  EXPECT_EQ(a.decade_lo, -12);
  EXPECT_EQ(a.decade_hi, 0);
  ASSERT_FALSE(a.y_ticks.empty());
  EXPECT_LE(a.y_ticks.size(), 5u);
  EXPECT_EQ(a.y_ticks.front(), -12);
  EXPECT_EQ(a.x_max, 3);
  EXPECT_EQ(a.x_ticks, (std::vector<int>{0, 1, 2, 3}));
  const ObjectivePlotAxes b = objective_plot_axes(std::vector<double>(251, 0.5));
  EXPECT_EQ(b.decade_lo, -1);
  EXPECT_EQ(b.decade_hi, 0);
  EXPECT_EQ(b.x_max, 250);
  EXPECT_LE(b.x_ticks.size(), 6u);
  EXPECT_EQ(b.x_ticks.back() % 50, 0);
  const ObjectivePlotAxes empty = objective_plot_axes({});
  EXPECT_LT(empty.decade_lo, empty.decade_hi);
}

TEST(ViewerLogic, GradientCheckUsesTheSharedCriterionAndSaysWhenTooSmall) {
  // The one criterion of check-gradient and the viewer.
  Eigen::VectorXd ref(2), g(2);
  ref << 1.0, 0.0;
  g << 1.0, 5e-5;
  GradientAgreement s = gradient_agreement(g, ref, 1e-4);
  EXPECT_NEAR(s.rel_error, 5e-5, 1e-15);
  EXPECT_TRUE(s.passed);
  g << 1.0, 2e-4;
  EXPECT_FALSE(gradient_agreement(g, ref, 1e-4).passed);
  EXPECT_TRUE(gradient_agreement(1e-9 * ref, 1e-9 * ref, 1e-4, 1e-8).too_small);
  g << std::nan(""), 0.0;
  EXPECT_FALSE(gradient_agreement(g, ref, 1e-4).passed);

  // Away from the optimum: every path passes; at the optimum: too small to judge.
  App a(x11_geometry(1.0));
  AppState& app = a.app;
  app.set_target(0, app.targets()[0] + Vector2d(0.0, 0.05));
  settle(app, 2);
  app.start_gradient_check();
  app.wait_for_checks();
  ASSERT_TRUE(app.gradient_check().has_value());
  EXPECT_FALSE(app.gradient_check()->too_small);
  EXPECT_TRUE(app.gradient_check()->all_passed());
  for (size_t k = 1; k < app.gradient_check()->paths.size(); ++k)
    EXPECT_TRUE(app.gradient_check()->paths[k].passed) << to_string(app.gradient_check()->paths[k].path);

  app.set_mode(Mode::manipulate);
  settle(app, 60);
  ASSERT_TRUE(app.ik_status().done) << app.ik_status().message;
  app.start_gradient_check();
  app.wait_for_checks();
  ASSERT_TRUE(app.gradient_check().has_value());
  EXPECT_TRUE(app.gradient_check()->too_small) << "|dO/du| " << app.gradient_check()->reference_norm << " floor "
                                               << app.gradient_check()->noise_floor;
}
