// The viewer's session, view and their App without a window (apps/viewer/app.hpp): picking at 1× and
// 2× content scale, drags that translate / rotate handles and move targets by the expected
// amounts, fit-to-view, zoom around the cursor, a failing solve that keeps the last good state,
// IK following a dragged target, dynamics stepping, shortcuts, scene save, derivative checks.

#include "app.hpp"
#include "benchmark.hpp"
#include "softmanip/energy/material.hpp"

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

struct TestApp {
  explicit TestApp(const Geometry& g, Scene scene = default_scene()) : app(std::move(scene), "test") {
    app.view.set_geometry(g);
  }
  App app;
};

/// Drags with the left button from `from` to `to` (window coordinates) in `steps` moves.
void drag(App& app, const Vector2d& from, const Vector2d& to, int steps = 8) {
  app.view.mouse_down(MouseButton::left, from);
  for (int k = 1; k <= steps; ++k)
    app.view.mouse_move(from + (to - from) * (static_cast<double>(k) / steps));
  app.view.mouse_up(MouseButton::left, to);
}

/// Converges statics (or IK) with a generous budget.
void settle(App& app, int frames = 30) {
  app.session.set_frame_budget(1.0);
  for (int k = 0; k < frames; ++k)
    app.session.update(1.0 / 60.0);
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
  TestApp a(geometry());
  const Vector2d w(500.25, 321.5);
  EXPECT_LT((a.app.view.world_to_window(a.app.view.window_to_world(w)) - w).norm(), 1e-9);
  const Vector2d ratio = a.app.view.geometry().framebuffer_per_window();
  EXPECT_LT((a.app.view.window_to_framebuffer(w) - w.cwiseProduct(ratio)).norm(), 1e-12);
  // The UI scale: window units per logical pixel.
  EXPECT_DOUBLE_EQ(a.app.view.geometry().ui_scale(), a.app.view.geometry().content_scale.x() / ratio.x());
}

TEST_P(Scales, PicksHandleCentersAndArrowTips) {
  TestApp a(geometry());
  App& app = a.app;
  const double px =
      app.view.geometry().pixel_scale() / app.view.geometry().framebuffer_per_window().x(); // window units per logical px
  for (int h = 0; h < app.session.model().num_handles(); ++h) {
    const Vector2d c = app.view.world_to_window(app.session.handle_center(h)), t = app.view.world_to_window(app.session.handle_tip(h));
    Pick p = app.view.pick(c + Vector2d(4.0, -3.0) * px);
    EXPECT_EQ(p.kind, PickKind::handle_center);
    EXPECT_EQ(p.index, h);
    p = app.view.pick(t + Vector2d(-5.0, 6.0) * px);
    EXPECT_EQ(p.kind, PickKind::handle_tip);
    EXPECT_EQ(p.index, h);
    // Outside the pick radius (12 logical pixels) nothing is picked.
    EXPECT_EQ(app.view.pick(c + Vector2d(kPickRadius + 3.0, 0.0) * px).kind, PickKind::none);
    EXPECT_EQ(app.view.pick(t + Vector2d(0.0, -(kPickRadius + 3.0)) * px).kind, PickKind::none);
  }
  // The tip is L = 0.15 × the rest extent above the center (render.hpp's convention).
  EXPECT_DOUBLE_EQ(app.session.arrow_length(), 0.15);
  EXPECT_LT((app.session.handle_tip(1) - Vector2d(1.0, 0.65)).norm(), 1e-12);
  // Targets are picked in both modes, handles only in simulate mode.
  const Vector2d target = app.view.world_to_window(app.session.targets()[0]);
  EXPECT_EQ(app.view.pick(target).kind, PickKind::target);
  app.session.set_mode(Mode::manipulate);
  EXPECT_EQ(app.view.pick(app.view.world_to_window(app.session.handle_center(1))).kind, PickKind::none);
  EXPECT_EQ(app.view.pick(target).kind, PickKind::target);
}

TEST_P(Scales, DraggingTheCenterTranslatesTheHandle) {
  TestApp a(geometry());
  App& app = a.app;
  const Vector2d c = app.view.world_to_window(app.session.handle_center(1));
  const Vector2d grab = c + Vector2d(2.0, -1.0); // off center: the grab offset is kept
  const Vector2d delta(-70.0, -90.0);            // window units, y down
  drag(app, grab, grab + delta);
  const double ppu = app.view.window_pixels_per_unit();
  const Vector2d expected(delta.x() / ppu, -delta.y() / ppu);
  EXPECT_LT((app.session.handle_translation(1) - expected).norm(), 1e-12);
  EXPECT_LT(app.session.handle_translation(0).norm(), 1e-15); // the other handle did not move
  EXPECT_DOUBLE_EQ(app.session.handle_angle(1), 0.0);
  // The solve follows: the right end nodes moved with the handle.
  settle(app, 3);
  ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
  for (int n : app.session.scene().handles[1].nodes)
    EXPECT_LT((node(app.session.x(), n) - node(app.session.model().rest, n) - expected).norm(), 1e-3);
}

TEST_P(Scales, DraggingTheTipRotatesTheHandle) {
  TestApp a(geometry());
  App& app = a.app;
  const Vector2d c = app.view.world_to_window(app.session.handle_center(1)), t = app.view.world_to_window(app.session.handle_tip(1));
  const double r = (t - c).norm();
  // Along an arc of −50° (clockwise on screen means negative θ, since window y points down).
  const double phi0 = std::atan2(-(t.y() - c.y()), t.x() - c.x());
  const double turn = -50.0 * std::numbers::pi / 180.0;
  app.view.mouse_down(MouseButton::left, t);
  for (int k = 1; k <= 10; ++k) {
    const double phi = phi0 + turn * k / 10.0;
    app.view.mouse_move(c + r * Vector2d(std::cos(phi), -std::sin(phi)));
  }
  app.view.mouse_up(MouseButton::left, c + r * Vector2d(std::cos(phi0 + turn), -std::sin(phi0 + turn)));
  EXPECT_NEAR(app.session.handle_angle(1), turn, 1e-9);
  EXPECT_LT(app.session.handle_translation(1).norm(), 1e-15); // rotation only
}

TEST(ViewerLogic, RotationAccumulatesPastHalfATurn) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  const Vector2d c = app.view.world_to_window(app.session.handle_center(0)), t = app.view.world_to_window(app.session.handle_tip(0));
  const double r = (t - c).norm();
  app.view.mouse_down(MouseButton::left, t);
  const double total = 1.5 * std::numbers::pi; // through ±π without a jump
  for (int k = 1; k <= 30; ++k) {
    const double phi = std::numbers::pi / 2 + total * k / 30.0;
    app.view.mouse_move(c + r * Vector2d(std::cos(phi), -std::sin(phi)));
  }
  app.view.mouse_up(MouseButton::left,
               c + r * Vector2d(std::cos(std::numbers::pi / 2 + total), -std::sin(std::numbers::pi / 2 + total)));
  EXPECT_NEAR(app.session.handle_angle(0), total, 1e-9);
}

TEST_P(Scales, FitToViewFramesTheContent) {
  TestApp a(geometry());
  App& app = a.app;
  app.view.zoom(5.0, {700.0, 300.0});
  app.view.pan({-123.0, 45.0});
  app.view.fit_view();
  const Rect r = app.view.scene_rect_window();
  // Everything drawn is inside the scene rectangle...
  std::vector<Vector2d> points;
  for (int i = 0; i < app.session.model().num_nodes; ++i)
    points.push_back(node(app.session.x(), i));
  for (int h = 0; h < app.session.model().num_handles(); ++h) {
    points.push_back(app.session.handle_center(h));
    points.push_back(app.session.handle_tip(h));
  }
  for (const Vector2d& p : app.session.targets())
    points.push_back(p);
  Vector2d lo = Vector2d::Constant(1e300), hi = -lo;
  for (const Vector2d& p : points) {
    const Vector2d w = app.view.world_to_window(p);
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
  const double ppu = app.view.window_pixels_per_unit();
  const double fill_x = size.x() * ppu / (r.hi.x() - r.lo.x()), fill_y = size.y() * ppu / (r.hi.y() - r.lo.y());
  EXPECT_NEAR(std::max(fill_x, fill_y), 1.0, 1e-9);
  // Centered.
  const Vector2d mid = app.view.world_to_window(0.5 * (lo + hi));
  EXPECT_LT((mid - 0.5 * (r.lo + r.hi)).norm(), 1e-6);
  // The scene rectangle leaves the panel, legend and status line out, in UI-scaled units.
  EXPECT_NEAR(r.lo.x(), app.view.panel_width() * app.view.geometry().ui_scale(), 1e-12);
  EXPECT_NEAR(app.view.panel_width(), kPanelWidth, 1e-12); // 1280 logical pixels wide: the full panel
}

TEST_P(Scales, ZoomKeepsThePointUnderTheCursor) {
  TestApp a(geometry());
  App& app = a.app;
  const Vector2d cursor(800.0, 250.0);
  const Vector2d w = app.view.window_to_world(cursor);
  const double s0 = app.view.transform().scale;
  app.view.zoom(3.0, cursor);
  EXPECT_NEAR(app.view.transform().scale, s0 * std::pow(1.15, 3.0), 1e-9 * s0);
  EXPECT_LT((app.view.window_to_world(cursor) - w).norm(), 1e-12);
  // Pan by a window offset moves the content by exactly that offset.
  const Vector2d p = app.view.world_to_window(Vector2d(0.3, 0.5));
  app.view.pan({10.0, -20.0});
  EXPECT_LT((app.view.world_to_window(Vector2d(0.3, 0.5)) - p - Vector2d(10.0, -20.0)).norm(), 1e-9);
  // Right-drag pans too.
  const Vector2d q = app.view.world_to_window(Vector2d(0.3, 0.5));
  app.view.mouse_down(MouseButton::right, {600.0, 400.0});
  app.view.mouse_move({650.0, 380.0});
  app.view.mouse_up(MouseButton::right, {650.0, 380.0});
  EXPECT_LT((app.view.world_to_window(Vector2d(0.3, 0.5)) - q - Vector2d(50.0, -20.0)).norm(), 1e-9);
}

TEST_P(Scales, DraggingATargetUpdatesTheIkTargetsAndTheOptimizerFollows) {
  TestApp a(geometry());
  App& app = a.app;
  app.session.set_mode(Mode::manipulate);
  settle(app, 2);
  const Vector2d t0 = app.session.targets()[0];
  const Vector2d from = app.view.world_to_window(t0);
  const double ppu = app.view.window_pixels_per_unit();
  const Vector2d delta(0.0, -40.0 * app.view.geometry().ui_scale());
  drag(app, from, from + delta);
  EXPECT_LT((app.session.targets()[0] - t0 - Vector2d(0.0, -delta.y() / ppu)).norm(), 1e-12);
  EXPECT_LT((app.session.goal().targets[0] - app.session.targets()[0]).norm(), 0.0 + 1e-15);
  settle(app, 40);
  ASSERT_FALSE(app.session.ik_status().error) << app.session.ik_status().message;
  const std::vector<Vector2d> f = app.session.feature_positions();
  for (size_t k = 0; k < f.size(); ++k)
    EXPECT_LT((f[k] - app.session.targets()[k]).norm(), 1e-3) << "feature " << k;
  EXPECT_GE(app.session.ik_status().restarts, 1);
  EXPECT_FALSE(app.session.objective_log().empty());
  // The handles moved: the optimizer drives the control.
  EXPECT_GT(app.session.control().norm(), 1e-4);
}

TEST(ViewerLogic, MovingATargetMidOptimizationWarmStartsFromTheCurrentState) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  app.session.set_mode(Mode::manipulate);
  app.session.set_target(0, app.session.targets()[0] + Vector2d(0.0, 0.08));
  app.session.set_frame_budget(1e-9); // one iteration per frame
  app.session.update(1.0 / 60.0);
  app.session.update(1.0 / 60.0);
  const Eigen::VectorXd u_mid = app.session.control();
  const int restarts = app.session.ik_status().restarts;
  app.session.set_target(1, app.session.targets()[1] + Vector2d(0.0, -0.02));
  app.session.update(1.0 / 60.0); // restart: ik_start at the current u and x, then one iteration
  EXPECT_EQ(app.session.ik_status().restarts, restarts + 1);
  EXPECT_EQ(app.session.ik_status().iterations, 1);
  // The restart began where the last iterate was (its first logged O is at u_mid, not at u = 0).
  EXPECT_GT(u_mid.norm(), 0.0);
}

TEST(ViewerLogic, AFailingSolveKeepsTheLastGoodState) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  settle(app, 2);
  ASSERT_TRUE(app.session.status().ok);
  const Eigen::VectorXd good = app.session.x();
  const std::uint64_t version = app.session.x_version();
  // One Newton iteration cannot reach a big rotation: the solve fails.
  app.session.approach_on_failure = false;
  app.session.newton_settings().max_iterations = 1;
  const ControlLayout::HandleSlots right = app.session.model().controls.handles[1];
  Eigen::VectorXd u = app.session.control();
  u.segment<2>(right.translation) = Vector2d(-0.3, 0.2);
  u[right.angle] = 1.5;
  app.session.set_control(u);
  app.session.update(1.0 / 60.0);
  EXPECT_FALSE(app.session.status().ok);
  EXPECT_NE(app.session.status().failure.find("statics failed"), std::string::npos) << app.session.status().failure;
  EXPECT_EQ(app.session.x(), good);            // the last good state is still what is drawn
  EXPECT_EQ(app.session.x_version(), version); // and nothing was re-uploaded
  EXPECT_EQ(app.session.control(), u);         // the handle stays where the user put it
  EXPECT_EQ(app.session.status().failures, 1);
  app.session.update(1.0 / 60.0); // keeps running, keeps failing, never throws
  EXPECT_EQ(app.session.x(), good);
  EXPECT_TRUE(state_json(app.session, app.view)["solve"]["failure"].get<std::string>().size() > 0);

  // Part of the way: with approach_on_failure, a smaller step converges and is shown.
  app.session.approach_on_failure = true;
  app.session.newton_settings().max_iterations = 3;
  for (int k = 0; k < 20 && !app.session.status().ok; ++k)
    app.session.update(1.0 / 60.0);
  EXPECT_TRUE(app.session.x().allFinite());

  // With the solver's limit back, the requested control is reached.
  app.session.newton_settings().max_iterations = 100;
  settle(app, 3);
  EXPECT_TRUE(app.session.status().ok) << app.session.status().failure;
  EXPECT_TRUE(app.session.status().failure.empty());
  EXPECT_EQ(app.session.solved_control(), u);
  EXPECT_NE(app.session.x(), good);
}

TEST(ViewerLogic, StaticsOnADearFactorizationRunsLiveAndReachesTheEquilibrium) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  app.session.update(1.0 / 60.0); // an ordinary solve measures what a factorization costs
  ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
  app.session.set_frame_budget(1e-9); // now every factorization is "dear": chord steps, the worker thread
  const ControlLayout::HandleSlots right = app.session.model().controls.handles[1];
  Eigen::VectorXd u = app.session.control();
  u[right.angle] = 0.4;
  app.session.set_control(u);
  int frames = 0;
  for (app.session.update(1.0 / 60.0); frames < 300 && app.session.status().partial; ++frames) {
    ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
    EXPECT_NE(app.session.status().message.find("live statics"), std::string::npos) << app.session.status().message;
    app.session.update(1.0 / 60.0);
  }
  ASSERT_LT(frames, 300);
  EXPECT_GT(frames, 0); // chord steps take frames (an ordinary solve would converge in one)
  EXPECT_NE(app.session.status().message.find("converged (live statics)"), std::string::npos) << app.session.status().message;
  EXPECT_EQ(app.session.solved_control(), u);
  StaticsWorkspace ws(app.session.model());
  Eigen::VectorXd x = app.session.model().rest;
  ASSERT_TRUE(solve_statics(app.session.model(), u, x, ws).converged);
  EXPECT_LT((app.session.x() - x).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(ViewerLogic, TheViewPicksAndDragsThroughTheAppsPublicActions) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  View& view = app.view;
  view.fit_view();
  const Rect c = view.content_rect_window(), r = view.scene_rect_window();
  EXPECT_GE(c.lo.x(), r.lo.x());
  EXPECT_LE(c.hi.x(), r.hi.x());
  EXPECT_GE(c.lo.y(), r.lo.y());
  EXPECT_LE(c.hi.y(), r.hi.y());
  // The last handle's center picks as a handle center; a drag translates it by the cursor's motion.
  const int h = app.session.model().num_handles() - 1;
  ASSERT_TRUE(app.session.handle_movable(h));
  const Vector2d at = view.world_to_window(app.session.handle_center(h));
  const Pick p = view.pick(at);
  EXPECT_EQ(p.kind, PickKind::handle_center);
  EXPECT_EQ(p.index, h);
  const Vector2d before = app.session.handle_translation(h);
  view.mouse_down(MouseButton::left, at);
  view.mouse_move(at + Vector2d(20.0, 0.0));
  EXPECT_EQ(view.drag().kind, DragKind::translate_handle);
  view.mouse_up(MouseButton::left, at + Vector2d(20.0, 0.0));
  EXPECT_NEAR((app.session.handle_translation(h) - before).x(), 20.0 / view.window_pixels_per_unit(), 1e-9);
  EXPECT_NEAR((app.session.handle_translation(h) - before).y(), 0.0, 1e-9);
  // A mode change ends a drag in progress (the View is told by the app).
  view.mouse_down(MouseButton::left, view.world_to_window(app.session.handle_center(h)));
  ASSERT_EQ(view.drag().kind, DragKind::translate_handle);
  app.session.set_mode(Mode::manipulate);
  EXPECT_EQ(view.drag().kind, DragKind::none);
  // The panel layout is the View's: collapsing it gives the scene the whole width.
  view.set_panel(300.0, true);
  EXPECT_TRUE(view.panel().collapsed);
  EXPECT_EQ(view.scene_rect_window().lo.x(), 0.0);
}

TEST(ViewerLogic, BenchmarkDriverScriptsTheSwingAndHoldsTheTargetsAfterTheDrag) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  BenchmarkDriver& bench = app.benchmark;
  // Simulate mode: the last movable handle swings, starting from the scene's control.
  EXPECT_EQ(bench.swing(0), app.session.model().controls.project(app.session.scene().control));
  EXPECT_GT((bench.swing(30) - bench.swing(0)).norm(), 0.1);
  bench.drive(30);
  EXPECT_EQ(app.session.control(), bench.swing(30));
  // Manipulate mode: the targets follow the features of the swing's equilibria, then hold.
  app.session.set_mode(Mode::manipulate);
  const std::vector<Vector2d> start = app.session.targets();
  bench.drive(10, 20);
  const std::vector<Vector2d> at10 = app.session.targets();
  ASSERT_EQ(at10.size(), start.size());
  EXPECT_GT((at10[0] - start[0]).norm(), 1e-6);
  bench.drive(19, 20);
  const std::vector<Vector2d> last = app.session.targets();
  bench.drive(40, 20); // the settle phase: held at the drag's last frame
  EXPECT_EQ(app.session.targets(), last);
  // A rebuilt model (new physics) makes the driver solve its path again, on the new model.
  const std::uint64_t model_before = app.session.model_version();
  app.session.set_gravity(!app.session.parameters().gravity);
  ASSERT_NE(app.session.model_version(), model_before);
  bench.drive(10, 20);
  EXPECT_TRUE(app.session.targets()[0].allFinite());
  EXPECT_GT((app.session.targets()[0] - at10[0]).norm(), 1e-9); // gravity switched: other equilibria
}

TEST(ViewerLogic, ContinuousTargetDragNeverLeavesTheOptimizerStuck) {
  // A target dragged round a circle with one IK iteration per frame (deterministic): the plain
  // objective walks the bar onto stability limits, where a warm restart finds a saddle; the app
  // lets it snap to a stable equilibrium instead of failing on every later frame.
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  app.session.set_mode(Mode::manipulate);
  app.session.set_frame_budget(1e-9);
  BenchmarkDriver& bench = app.benchmark;
  for (int frame = 0; frame < 300; ++frame) {
    bench.drive(frame);
    app.session.update(1.0 / 60.0);
    ASSERT_FALSE(app.session.ik_status().error) << "frame " << frame << ": " << app.session.ik_status().message;
  }
  EXPECT_EQ(app.session.status().failures, 0);
  EXPECT_EQ(app.session.ik_status().restarts, 300);
  EXPECT_TRUE(app.session.x().allFinite());
  std::printf("unstable restarts that snapped: %d\n", app.session.ik_status().snaps);
}

TEST(ViewerLogic, AnIkThatCannotStartReportsAndKeepsTheState) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  settle(app, 2);
  const Eigen::VectorXd good = app.session.x();
  IkSettings s = app.session.ik_settings();
  s.method = IkMethod::gauss_newton;
  s.regularizer.kind = RegularizerKind::elastic; // not least squares: ik_start refuses
  s.regularizer.weight = 1.0;
  app.session.set_ik_settings(s);
  app.session.set_mode(Mode::manipulate);
  app.session.update(1.0 / 60.0);
  EXPECT_TRUE(app.session.ik_status().error);
  EXPECT_NE(app.session.ik_status().message.find("IK could not start"), std::string::npos);
  EXPECT_EQ(app.session.x(), good);
  // Choosing a method that works restarts the optimization.
  s.method = IkMethod::lbfgs;
  app.session.set_ik_settings(s);
  app.session.update(1.0 / 60.0);
  EXPECT_FALSE(app.session.ik_status().error) << app.session.ik_status().message;
  EXPECT_TRUE(app.session.ik_status().running);
}

TEST(ViewerLogic, DynamicsStepsPauseAndSingleStep) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  // The stepping logic, not the frame budget: a loaded machine or a sanitizer build must not spread
  // the first step (its symbolic analysis) over two frames.
  app.session.set_frame_budget(1.0);
  app.session.set_dynamics(true);
  const double h = app.session.parameters().timestep;
  app.session.update(h); // exactly one implicit-Euler step
  ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
  EXPECT_GT(app.session.velocity().norm(), 0.0); // gravity pulls
  const Eigen::VectorXd x1 = app.session.x();
  app.session.set_paused(true);
  app.session.update(h);
  EXPECT_EQ(app.session.x(), x1);
  app.session.single_step();
  app.session.update(0.0);
  EXPECT_NE(app.session.x(), x1);
  // Slow motion: a fifth of the time, so one frame of h takes no step, five frames take one.
  app.session.set_paused(false);
  app.session.set_slow_motion(true);
  const Eigen::VectorXd x2 = app.session.x();
  app.session.update(h);
  EXPECT_EQ(app.session.x(), x2);
  for (int k = 0; k < 4; ++k)
    app.session.update(h);
  EXPECT_NE(app.session.x(), x2);
}

TEST(ViewerLogic, ShortcutsAndParameters) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  settle(app, 2);
  EXPECT_TRUE(apply_shortcut(app, ' '));
  EXPECT_EQ(app.session.mode(), Mode::manipulate);
  EXPECT_TRUE(apply_shortcut(app, ' '));
  EXPECT_EQ(app.session.mode(), Mode::simulate);
  EXPECT_TRUE(apply_shortcut(app, 'd'));
  EXPECT_TRUE(app.session.dynamics());
  EXPECT_TRUE(apply_shortcut(app, 's'));
  EXPECT_TRUE(app.session.slow_motion());
  EXPECT_TRUE(apply_shortcut(app, 'p'));
  EXPECT_TRUE(app.session.paused());
  EXPECT_FALSE(apply_shortcut(app, 'z'));
  // Gravity off rebuilds the model and keeps x.
  const Eigen::VectorXd x = app.session.x();
  EXPECT_GT(app.session.model().external_force.norm(), 0.0);
  EXPECT_TRUE(apply_shortcut(app, 'g'));
  EXPECT_FALSE(app.session.parameters().gravity);
  EXPECT_EQ(app.session.model().external_force.norm(), 0.0);
  EXPECT_EQ(app.session.x(), x);
  // A material change takes effect at once (new model, same x).
  Parameters p = app.session.parameters();
  p.material.set("mu", 2.0 * p.material.mu());
  p.pin_stiffness = 1e5;
  app.session.set_parameters(p);
  EXPECT_DOUBLE_EQ(app.session.model().material.mu(), 2048.0);
  EXPECT_DOUBLE_EQ(app.session.model().pin_stiffness, 1e5);
  EXPECT_EQ(app.session.x(), x);
  // Invalid values are ignored.
  p.material.set("kappa", -1.0);
  app.session.set_parameters(p);
  EXPECT_DOUBLE_EQ(app.session.model().material.kappa(), 1024.0);
  // The material model switches the density (a new model); an unknown name is ignored.
  p = app.session.parameters();
  p.material.model = "stvk";
  app.session.set_parameters(p);
  EXPECT_EQ(app.session.model().material.model, "stvk");
  EXPECT_EQ(app.session.model().material_model->small_strain().mu, 2048.0);
  p.material.model = "no-such-material";
  app.session.set_parameters(p);
  EXPECT_EQ(app.session.model().material.model, "stvk");
  // Reset: rest positions, the scene's control and targets.
  Eigen::VectorXd u = app.session.control();
  u[app.session.model().controls.handles[1].angle] = 0.3;
  app.session.set_control(u);
  app.session.set_target(0, {0.1, 0.9});
  EXPECT_TRUE(apply_shortcut(app, 'r'));
  EXPECT_EQ(app.session.x(), app.session.model().rest);
  EXPECT_EQ(app.session.control(), app.session.scene().control);
  EXPECT_EQ(app.session.targets()[0], app.session.scene().targets[0]);
}

TEST(ViewerLogic, StateJsonAndSceneSave) {
  TestApp a(x11_geometry(2.0));
  App& app = a.app;
  settle(app, 2);
  const ControlLayout::HandleSlots right = app.session.model().controls.handles[1];
  Eigen::VectorXd u = app.session.control();
  u.segment<2>(right.translation) = Vector2d(-0.05, 0.1);
  u[right.angle] = 0.25;
  app.session.set_control(u);
  app.session.set_target(1, {0.7, 0.6});
  settle(app, 3);
  const auto j = state_json(app.session, app.view);
  EXPECT_EQ(j["mode"], "simulate");
  EXPECT_EQ(j["content_scale"][0].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["handle_angles"][1].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(j["handles"][1]["translation"][0].get<double>(), -0.05);
  const Vector2d cw = app.view.world_to_window(app.session.handle_center(1)), tw = app.view.world_to_window(app.session.handle_tip(1));
  EXPECT_DOUBLE_EQ(j["handles"][1]["center_window"][0].get<double>(), cw.x());
  EXPECT_DOUBLE_EQ(j["handles"][1]["tip_window"][1].get<double>(), tw.y());
  EXPECT_EQ(j["positions"].size(), 90u);
  EXPECT_DOUBLE_EQ(j["targets"][1][0].get<double>(), 0.7);
  EXPECT_EQ(j["handles"][1]["nodes"].size(), 3u);

  const std::string path = (std::filesystem::temp_directory_path() / "softmanip-viewer-test-scene.json").string();
  ASSERT_EQ(app.session.save_scene(path), "");
  const Scene back = load_scene(path);
  std::remove(path.c_str());
  EXPECT_LT((back.control - u).norm(), 1e-15);
  EXPECT_EQ(back.targets[1], Vector2d(0.7, 0.6));
  EXPECT_EQ(back.mesh.num_triangles(), app.session.scene().mesh.num_triangles());
  EXPECT_NE(app.session.save_scene("/nonexistent-dir/x.json"), "");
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
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  settle(app, 2);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "softmanip-viewer-test-result";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Simulate mode: the equilibrium with the solve's summary.
  ASSERT_EQ(app.session.save_result((dir / "s.json").string()), "");
  const nlohmann::json s = nlohmann::json::parse(read_file((dir / "s.json").string()));
  ASSERT_EQ(s["positions"].size(), static_cast<std::size_t>(app.session.model().num_nodes));
  EXPECT_EQ(s["positions"][3][0].get<double>(), app.session.x()[6]);
  EXPECT_EQ(s["converged"].get<bool>(), app.session.status().ok);
  EXPECT_TRUE(s.contains("scene"));
  ASSERT_EQ(app.session.save_result((dir / "s.vtu").string()), "");
  EXPECT_EQ(read_file((dir / "s.vtu").string()).rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\"", 0), 0u);
  // Manipulate mode: the IK result record, the CLI's members.
  app.session.set_mode(Mode::manipulate);
  settle(app, 40);
  ASSERT_EQ(app.session.save_result((dir / "ik.json").string()), "");
  const nlohmann::json ik = nlohmann::json::parse(read_file((dir / "ik.json").string()));
  for (const char* key : {"control", "positions", "objective", "outcome", "history", "method", "targets", "scene"})
    EXPECT_TRUE(ik.contains(key)) << key;
  EXPECT_EQ(ik["iterations"].get<int>(), app.session.ik_status().iterations);
  EXPECT_NEAR(ik["objective"].get<double>(), app.session.target_objective(), 1e-15);
  // Refused: an extension outside the table, a missing folder; nothing is left behind.
  EXPECT_NE(app.session.save_result((dir / "r.txt").string()).find("unsupported extension \".txt\""), std::string::npos);
  EXPECT_NE(app.session.save_result((dir / "missing" / "r.json").string()).find("cannot write"), std::string::npos);
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"ik.json", "s.json", "s.vtu"}));
  std::filesystem::remove_all(dir);
}

TEST(ViewerLogic, DerivativeChecksRunInTheBackground) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  // Away from the optimum (targets moved in simulate mode, no optimizer): dO/du is not ~0.
  app.session.set_target(0, app.session.targets()[0] + Vector2d(0.0, 0.05));
  Eigen::VectorXd u = app.session.control();
  u[app.session.model().controls.handles[1].angle] = 0.2;
  app.session.set_control(u);
  settle(app, 2);
  app.session.start_energy_check();
  app.session.start_gradient_check();
  app.session.wait_for_checks();
  ASSERT_TRUE(app.session.energy_check().has_value());
  EXPECT_EQ(app.session.energy_check()->error, "");
  ASSERT_FALSE(app.session.energy_check()->checks.empty());
  EXPECT_EQ(app.session.energy_check()->checks.back().term, "total");
  for (const DerivativeCheck& c : app.session.energy_check()->checks)
    EXPECT_TRUE(c.passed) << c.term;
  ASSERT_TRUE(app.session.gradient_check().has_value());
  EXPECT_EQ(app.session.gradient_check()->error, "");
  ASSERT_EQ(app.session.gradient_check()->paths.size(), 6u);
  for (const GradientPathCheck& c : app.session.gradient_check()->paths) {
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
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  settle(app, 2);
  Parameters p = app.session.parameters();
  p.exact_pins = true;
  app.session.set_parameters(p);
  EXPECT_TRUE(app.session.parameter_notice().empty()) << app.session.parameter_notice();
  EXPECT_EQ(app.session.model().pin_mode, PinMode::exact);
  EXPECT_EQ(app.session.current_scene().pin_mode, PinMode::exact);
  Eigen::VectorXd u = app.session.control();
  u[app.session.model().controls.handles[1].angle] = 0.3; // turn the right handle
  app.session.set_control(u);
  settle(app, 5);
  ASSERT_TRUE(app.session.status().ok) << app.session.status().message;
  const Eigen::VectorXd anchors = pin_anchors(app.session.model(), app.session.control());
  for (size_t j = 0; j < app.session.model().pins.size(); ++j)
    EXPECT_EQ(node(app.session.x(), app.session.model().pins[j].node), Eigen::Vector2d(anchors.segment<2>(2 * j))) << "pin " << j;

  // A node on two handles has no single place to be: the switch is refused and says why.
  Scene shared = default_scene();
  shared.handles[1].nodes.push_back(shared.handles[0].nodes[0]);
  app.session.load(shared, "shared");
  settle(app, 2);
  p = app.session.parameters();
  EXPECT_FALSE(p.exact_pins);
  p.exact_pins = true;
  app.session.set_parameters(p);
  EXPECT_FALSE(app.session.parameters().exact_pins);
  EXPECT_EQ(app.session.model().pin_mode, PinMode::penalty);
  EXPECT_NE(app.session.parameter_notice().find("one handle only"), std::string::npos) << app.session.parameter_notice();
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

TEST(ViewerLogic, CableTensionThroughTheSessionChangesTheEquilibriumWithinItsRange) {
  TestApp a(x11_geometry(1.0), cable_scene());
  App& app = a.app;
  ASSERT_EQ(app.session.num_actuators(), 1);
  EXPECT_EQ(app.session.model().num_controls(), 1); // a fixed handle owns no controls
  EXPECT_DOUBLE_EQ(app.session.actuator_value(0), 1.0);
  settle(app, 3);
  ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
  const Vector2d tip1 = node(app.session.x(), 119);
  // A taut cable along the lower side bends the free end down, more with more tension.
  app.session.set_actuator_value(0, 4.0);
  EXPECT_DOUBLE_EQ(app.session.actuator_value(0), 4.0);
  EXPECT_DOUBLE_EQ(app.session.control()[app.session.model().controls.actuators[0][0]], 4.0);
  settle(app, 5);
  ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
  EXPECT_DOUBLE_EQ(app.session.solved_control()[0], 4.0);
  const Vector2d tip4 = node(app.session.x(), 119);
  EXPECT_LT(tip4.y(), tip1.y() - 1e-3) << "tip " << tip1.transpose() << " -> " << tip4.transpose();
  // Clamped to the range [0, 5]; the slider spans exactly that range.
  app.session.set_actuator_value(0, 100.0);
  EXPECT_DOUBLE_EQ(app.session.actuator_value(0), 5.0);
  app.session.set_actuator_value(0, -3.0);
  EXPECT_DOUBLE_EQ(app.session.actuator_value(0), 0.0);
  const Range r = app.session.actuator_slider_range(0);
  EXPECT_DOUBLE_EQ(r.lower, 0.0);
  EXPECT_DOUBLE_EQ(r.upper, 5.0);
  // set_control honours the bounds too.
  app.session.set_control(Eigen::VectorXd::Constant(1, 7.0));
  EXPECT_DOUBLE_EQ(app.session.actuator_value(0), 5.0);
  // The state dump carries the tension and its range.
  const auto j = state_json(app.session, app.view);
  ASSERT_EQ(j["cables"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["cables"][0]["tension"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(j["cables"][0]["range"][1].get<double>(), 5.0);
  EXPECT_EQ(j["cables"][0]["points"].size(), 3u);
  EXPECT_TRUE(j["cavities"].empty());
}

TEST(ViewerLogic, UnboundedActuatorSlidersSpanTenBodyWeights) {
  TestApp a(x11_geometry(1.0), cable_scene("[0, null]", true));
  App& app = a.app;
  ASSERT_EQ(app.session.num_actuators(), 2);
  // W = Σ m |g| = (1 × 0.1 × ρ = 1) × 10.
  EXPECT_NEAR(app.session.force_scale(), 1.0, 1e-12);
  Range r = app.session.actuator_slider_range(0);
  EXPECT_DOUBLE_EQ(r.lower, 0.0);
  EXPECT_NEAR(r.upper, 10.0, 1e-12);
  // A pressure: the same force over the cavity's size √A, both ways. The loop spans columns
  // 8…22 (14/29 of the length) and one row spacing (0.1/3) in height.
  const double size = std::sqrt((14.0 / 29.0) * (0.1 / 3.0));
  r = app.session.actuator_slider_range(1);
  EXPECT_NEAR(r.upper, 10.0 / size, 1e-9);
  EXPECT_NEAR(r.lower, -10.0 / size, 1e-9);
  app.session.set_actuator_span_factor(2.0);
  EXPECT_NEAR(app.session.actuator_slider_range(0).upper, 2.0, 1e-12);
  // The slider always reaches the current value.
  app.session.set_actuator_value(0, 30.0);
  EXPECT_DOUBLE_EQ(app.session.actuator_slider_range(0).upper, 30.0);
  // A pressure re-solves like a tension; the dump lists it under "cavities".
  app.session.set_actuator_value(0, 2.0);
  app.session.set_actuator_value(1, 50.0);
  settle(app, 5);
  ASSERT_TRUE(app.session.status().ok) << app.session.status().failure;
  const auto j = state_json(app.session, app.view);
  ASSERT_EQ(j["cavities"].size(), 1u);
  EXPECT_DOUBLE_EQ(j["cavities"][0]["pressure"].get<double>(), 50.0);
  EXPECT_TRUE(j["cavities"][0]["range"][0].is_null()); // −∞
  EXPECT_DOUBLE_EQ(j["cables"][0]["tension"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["cavities"][0]["solved"].get<double>(), 50.0);
}

TEST(ViewerLogic, FixedHandleIsNeitherPickedNorDragged) {
  TestApp a(x11_geometry(1.0), cable_scene());
  App& app = a.app;
  settle(app, 2);
  ASSERT_FALSE(app.session.handle_movable(0));
  EXPECT_EQ(app.session.handle_translation(0), Vector2d::Zero());
  EXPECT_EQ(app.session.handle_angle(0), 0.0);
  EXPECT_EQ(app.session.handle_tip(0), app.session.handle_center(0)); // no arrow
  const Vector2d c = app.view.world_to_window(app.session.handle_center(0));
  EXPECT_EQ(app.view.pick(c).kind, PickKind::none);
  const Eigen::VectorXd u = app.session.control();
  drag(app, c, c + Vector2d(80.0, -60.0));
  EXPECT_EQ(app.view.drag().kind, DragKind::none);
  EXPECT_EQ(app.session.control(), u);
  settle(app, 2);
  for (int n : app.session.scene().handles[0].nodes)
    EXPECT_LT((node(app.session.x(), n) - node(app.session.model().rest, n)).norm(), 1e-4);
  const auto j = state_json(app.session, app.view);
  EXPECT_TRUE(j["handles"][0]["fixed"].get<bool>());
  EXPECT_DOUBLE_EQ(j["handle_angles"][0].get<double>(), 0.0);
  // A movable handle of the default scene is not fixed.
  TestApp b(x11_geometry(1.0));
  EXPECT_FALSE(state_json(b.app.session, b.app.view)["handles"][0]["fixed"].get<bool>());
}

TEST(ViewerLogic, AnUnreachableTargetSaysSoInTheStatusAsTheCommandLineDoes) {
  // The cable finger's only control is its tension (≥ 0): a cable pulls, so a target above the
  // tip is out of reach, and the optimizer settles at T = 0, the best fit.
  TestApp a(x11_geometry(1.0), cable_scene());
  App& app = a.app;
  app.session.set_mode(Mode::manipulate);
  EXPECT_EQ(app.session.ik_outcome(), ""); // not settled yet
  app.session.set_target(0, app.session.feature_positions()[0] + Vector2d(0.0, 0.2));
  for (int k = 0; k < 300 && !app.session.ik_settled(); ++k) settle(app, 1);
  ASSERT_TRUE(app.session.ik_settled()) << app.session.ik_status().message;
  EXPECT_GT(app.session.target_objective(), 1e-3);
  EXPECT_EQ(app.session.ik_outcome(), "stationary: the targets are not reachable; best fit found");
  EXPECT_EQ(app.session.status().message, app.session.ik_outcome()); // not just "equilibrium"
  EXPECT_NE(app.session.ik_status().message.find("not reachable; best fit found (O_targets "), std::string::npos)
      << app.session.ik_status().message;
  // Simulate mode has no outcome.
  app.session.set_mode(Mode::simulate);
  EXPECT_EQ(app.session.ik_outcome(), "");

  // Reachable targets (the default scene's features lifted a little) read "targets reached".
  TestApp b(x11_geometry(1.0));
  App& reach = b.app;
  reach.session.set_mode(Mode::manipulate);
  reach.session.set_target(0, reach.session.targets()[0] + Vector2d(0.0, 0.02));
  for (int k = 0; k < 300 && !reach.session.ik_settled(); ++k) settle(reach, 1);
  ASSERT_TRUE(reach.session.ik_settled()) << reach.session.ik_status().message;
  EXPECT_EQ(reach.session.ik_outcome(), "targets reached") << reach.session.ik_status().message;
  EXPECT_EQ(reach.session.status().message, "targets reached");
  EXPECT_NE(reach.session.ik_status().message.find("targets reached (O_targets "), std::string::npos)
      << reach.session.ik_status().message;
}

TEST(ViewerLogic, ManipulationOptimizesTheTensionWithinItsRange) {
  TestApp a(x11_geometry(1.0), cable_scene());
  App& app = a.app;
  settle(app, 2);
  app.session.set_mode(Mode::manipulate);
  const double before = app.session.actuator_value(0);
  app.session.set_actuator_value(0, 3.0); // the optimizer owns u here: ignored
  EXPECT_DOUBLE_EQ(app.session.actuator_value(0), before);
  settle(app, 40);
  EXPECT_FALSE(app.session.ik_status().error) << app.session.ik_status().message;
  // The only control is the tension: the optimizer moved it (the target is below the tip) and
  // kept it within [0, 5].
  EXPECT_NE(app.session.actuator_value(0), before);
  EXPECT_GE(app.session.actuator_value(0), 0.0);
  EXPECT_LE(app.session.actuator_value(0), 5.0);
  EXPECT_DOUBLE_EQ(state_json(app.session, app.view)["cables"][0]["tension"].get<double>(), app.session.actuator_value(0));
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
  TestApp a(small_window());
  App& app = a.app;
  // 800 × 500: the panel takes 300 px (not 380, half the window), the status line the whole width.
  EXPECT_NEAR(app.view.panel_width(), 300.0, 1e-9);
  const Rect panel = app.view.panel_rect_window(), status = app.view.status_rect_window(), scene = app.view.scene_rect_window();
  EXPECT_NEAR(status.lo.x(), 0.0, 1e-12);
  EXPECT_NEAR(status.hi.x(), 800.0, 1e-12);
  EXPECT_NEAR(status.hi.y(), 500.0, 1e-12);
  EXPECT_LE(panel.hi.y(), status.lo.y() + 1e-9) << "the panel ends above the status line";
  EXPECT_NEAR(scene.lo.x(), panel.hi.x(), 1e-9);
  EXPECT_GT(scene.hi.x() - scene.lo.x(), 300.0);
  // Dragged wider: clamped at 70% of the window; the view refits into what is left.
  const double scale_before = app.view.transform().scale;
  app.view.set_panel(420.0, false);
  EXPECT_NEAR(app.view.panel_width(), 420.0, 1e-9);
  EXPECT_LT(app.view.transform().scale, scale_before);
  EXPECT_NEAR(app.view.scene_rect_window().lo.x(), 420.0, 1e-9);
  app.view.set_panel(1000.0, false);
  EXPECT_NEAR(app.view.panel_width(), 0.7 * 800.0, 1e-9);
  app.view.set_panel(100.0, false);
  EXPECT_NEAR(app.view.panel_width(), kMinPanelWidth, 1e-9);
  // Collapsed: the scene gets the whole width (below the panel's title bar).
  app.view.set_panel(300.0, true);
  EXPECT_TRUE(app.view.panel().collapsed);
  EXPECT_NEAR(app.view.scene_rect_window().lo.x(), 0.0, 1e-12);
  EXPECT_GT(app.view.transform().scale, scale_before);
  const Rect c = app.view.content_rect_window();
  EXPECT_TRUE(inside(app.view.scene_rect_window(), c.lo) && inside(app.view.scene_rect_window(), c.hi));
  // Reopened: the width it had.
  app.view.set_panel(0.0, false);
  EXPECT_FALSE(app.view.panel().collapsed);
}

TEST(ViewerLogic, KeepInViewBringsAHandleDraggedUnderThePanelBack) {
  TestApp a(small_window());
  App& app = a.app;
  settle(app, 2);
  ASSERT_TRUE(app.view.panel().keep_in_view);
  // Drag the left handle's center onto the panel and release it there.
  const Vector2d from = app.view.world_to_window(app.session.handle_center(0));
  const Vector2d to(60.0, from.y());
  drag(app, from, to);
  EXPECT_LT(app.session.handle_translation(0).x(), -0.1) << "the handle moved left";
  settle(app, 3);
  const Rect scene = app.view.scene_rect_window();
  for (int h = 0; h < app.session.model().num_handles(); ++h) {
    EXPECT_TRUE(inside(scene, app.view.world_to_window(app.session.handle_center(h)))) << "handle " << h;
    EXPECT_TRUE(inside(scene, app.view.world_to_window(app.session.handle_tip(h)))) << "tip " << h;
  }
  // Off: the view stays where it is.
  TestApp b(small_window());
  b.app.view.set_keep_in_view(false);
  settle(b.app, 2);
  drag(b.app, b.app.view.world_to_window(b.app.session.handle_center(0)), to);
  settle(b.app, 3);
  EXPECT_FALSE(inside(b.app.view.scene_rect_window(), b.app.view.world_to_window(b.app.session.handle_center(0))));
  // While the user has zoomed, keep in view does not fight them.
  TestApp c(small_window());
  c.app.view.zoom(8.0, {550.0, 250.0});
  const ViewTransform zoomed = c.app.view.transform();
  settle(c.app, 3);
  EXPECT_EQ(c.app.view.transform().scale, zoomed.scale);
  EXPECT_EQ(c.app.view.transform().origin, zoomed.origin);
}

TEST(ViewerLogic, LoadByNameAndAFailedLoadKeepsTheScene) {
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  const int nodes = app.session.model().num_nodes;
  const std::string err = app.session.load_file("/nonexistent/scene.json");
  EXPECT_NE(err.find("/nonexistent/scene.json"), std::string::npos) << err;
  EXPECT_EQ(app.session.model().num_nodes, nodes);
  EXPECT_EQ(app.session.scene_name(), "test");
  // The name --scene-bar shows in the Files field loads that bar back.
  EXPECT_EQ(app.session.load_file("bar 20x4"), "");
  EXPECT_EQ(app.session.model().num_nodes, 80);
  EXPECT_EQ(app.session.scene_name(), "bar 20x4");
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
  TestApp a(x11_geometry(1.0));
  App& app = a.app;
  app.session.set_target(0, app.session.targets()[0] + Vector2d(0.0, 0.05));
  settle(app, 2);
  app.session.start_gradient_check();
  app.session.wait_for_checks();
  ASSERT_TRUE(app.session.gradient_check().has_value());
  EXPECT_FALSE(app.session.gradient_check()->too_small);
  EXPECT_TRUE(app.session.gradient_check()->all_passed());
  for (size_t k = 1; k < app.session.gradient_check()->paths.size(); ++k)
    EXPECT_TRUE(app.session.gradient_check()->paths[k].passed) << to_string(app.session.gradient_check()->paths[k].path);

  app.session.set_mode(Mode::manipulate);
  settle(app, 60);
  ASSERT_TRUE(app.session.ik_status().done) << app.session.ik_status().message;
  app.session.start_gradient_check();
  app.session.wait_for_checks();
  ASSERT_TRUE(app.session.gradient_check().has_value());
  EXPECT_TRUE(app.session.gradient_check()->too_small) << "|dO/du| " << app.session.gradient_check()->reference_norm << " floor "
                                               << app.session.gradient_check()->noise_floor;
}

// ───────────────────────────── the seams: Session, View, App ─────────────────────────────

namespace {

/// Counts what a Session tells its observer.
struct CountingObserver : SessionObserver {
  int scenes = 0, resets = 0, steps = 0;
  void scene_replaced() override { ++scenes; }
  void state_reset() override { ++resets; }
  void stepped() override { ++steps; }
};

} // namespace

TEST(ViewerSession, StepsTheStaticsWithoutAView) {
  Session session(default_scene(), "test");
  ASSERT_EQ(session.model().num_handles(), 2);
  ASSERT_TRUE(session.handle_movable(1));
  Eigen::VectorXd u = session.control();
  const int k = session.model().controls.handles[1].translation;
  ASSERT_GE(k, 0);
  u[k + 1] += 0.1; // lift the right handle by 0.1
  session.set_control(u);
  session.set_frame_budget(1.0);
  const std::uint64_t version = session.x_version();
  for (int f = 0; f < 5; ++f) session.update(1.0 / 60.0);
  ASSERT_TRUE(session.status().ok) << session.status().failure;
  EXPECT_GT(session.x_version(), version);
  EXPECT_EQ(session.frame_count(), 5);
  EXPECT_LT((session.solved_control() - u).norm(), 1e-12);
  for (int n : session.scene().handles[1].nodes)
    EXPECT_NEAR(node(session.x(), n).y() - node(session.model().rest, n).y(), 0.1, 1e-3);
}

TEST(ViewerSession, TellsItsObserverOfScenesResetsAndSteps) {
  Session session(default_scene(), "test");
  CountingObserver o;
  session.set_observer(&o);
  session.update(1.0 / 60.0);
  session.update(1.0 / 60.0);
  EXPECT_EQ(o.steps, 2);
  session.set_mode(Mode::manipulate);
  EXPECT_EQ(o.resets, 1);
  session.set_mode(Mode::manipulate); // no change, nothing to tell
  EXPECT_EQ(o.resets, 1);
  session.reset();
  EXPECT_EQ(o.resets, 2);
  EXPECT_EQ(o.scenes, 0);
  session.load(parse_bar_scene("8x3"), "bar 8x3");
  EXPECT_EQ(o.scenes, 1);
  EXPECT_EQ(o.resets, 3); // a new scene starts from its rest state
  session.set_observer(nullptr);
  session.update(1.0 / 60.0);
  EXPECT_EQ(o.steps, 2);
}

TEST(ViewerSession, AViewPicksAndDragsAgainstASession) {
  Session session(default_scene(), "test");
  {
    View view(session);
    view.set_geometry(x11_geometry(1.0)); // the first geometry fits the view
    const Vector2d c = view.world_to_window(session.handle_center(1));
    const Pick p = view.pick(c);
    EXPECT_EQ(p.kind, PickKind::handle_center);
    EXPECT_EQ(p.index, 1);
    const Vector2d delta(40.0, 0.0);
    view.mouse_down(MouseButton::left, c);
    view.mouse_move(c + delta);
    EXPECT_EQ(view.drag().kind, DragKind::translate_handle);
    // A reset on the session drops the drag in the view (its observer).
    session.reset();
    EXPECT_EQ(view.drag().kind, DragKind::none);
    EXPECT_LT(session.handle_translation(1).norm(), 1e-15);
    view.mouse_down(MouseButton::left, c);
    view.mouse_move(c + delta);
    view.mouse_up(MouseButton::left, c + delta);
    EXPECT_NEAR(session.handle_translation(1).x(), delta.x() / view.window_pixels_per_unit(), 1e-12);
    // A new scene refits the view: the bar's handles are in the scene area again.
    session.load(parse_bar_scene("20x4"), "bar 20x4");
    const Rect r = view.scene_rect_window();
    for (int h = 0; h < session.model().num_handles(); ++h) {
      const Vector2d w = view.world_to_window(session.handle_center(h));
      EXPECT_TRUE(w.x() >= r.lo.x() && w.x() <= r.hi.x() && w.y() >= r.lo.y() && w.y() <= r.hi.y()) << h;
    }
  }
  // The view is gone and unregistered: the session steps on without it.
  session.set_frame_budget(1.0);
  session.update(1.0 / 60.0);
  EXPECT_TRUE(session.status().ok) << session.status().failure;
}

TEST(ViewerSession, TheStateDumpTakesWindowCoordinatesFromTheView) {
  TestApp a(retina_geometry());
  App& app = a.app;
  const nlohmann::ordered_json j = state_json(app.session, app.view);
  EXPECT_EQ(j["scene"], "test");
  ASSERT_EQ(j["handles"].size(), 2u);
  for (int h = 0; h < 2; ++h) {
    const Vector2d w = app.view.world_to_window(app.session.handle_center(h));
    EXPECT_DOUBLE_EQ(j["handles"][h]["center_window"][0].get<double>(), w.x());
    EXPECT_DOUBLE_EQ(j["handles"][h]["center_window"][1].get<double>(), w.y());
  }
  EXPECT_DOUBLE_EQ(j["view"]["framebuffer_pixels_per_unit"].get<double>(), app.view.transform().scale);
  EXPECT_DOUBLE_EQ(j["content_scale"][0].get<double>(), 2.0);
  // The benchmark driver in the App drives the App's session.
  const Eigen::VectorXd u0 = app.session.control();
  app.benchmark.drive(30);
  EXPECT_EQ(app.session.control(), app.benchmark.swing(30));
  EXPECT_GT((app.session.control() - u0).norm(), 0.1);
}
