// Live manipulation (live_ik.hpp): one factorization per sub-step, the state settles at an
// equilibrium that reaches reachable targets, follows a moving target frame by frame, and
// respects control bounds.

#include "softmanip/ik/live_ik.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

namespace {

using namespace softmanip;

LiveIkSettings one_substep() {
  LiveIkSettings s;
  s.seconds = std::numeric_limits<double>::infinity();
  s.max_substeps = 1;
  return s;
}

Eigen::VectorXd equilibrium(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd x) {
  StaticsWorkspace ws(model);
  const NewtonReport r = solve_statics(model, u, x, ws);
  EXPECT_TRUE(r.converged) << r.message;
  return x;
}

/// Sub-steps (one per call) until settled; returns the calls taken (limit + 1 if never).
int settle(const Model& model, const IkTargets& goal, const IkSettings& s, LiveIkState& st, int limit) {
  for (int k = 1; k <= limit; ++k) {
    const LiveIkFrame f = live_ik_step(model, goal, s, st, one_substep());
    EXPECT_FALSE(f.failed) << f.message;
    if (f.failed) return limit + 1;
    EXPECT_EQ(f.substeps, 1);
    EXPECT_LE(f.factorizations, 1 + (st.equilibrium ? 1 : 0) + 8); // shift retries at most
    if (std::getenv("LIVE_IK_TRACE")) std::fprintf(stderr, "call %d: O %.3e u0 %.4f lambda %.2e %s\n", k, st.target_objective, st.u[0], st.damping, st.message.c_str());
    if (st.settled) return k;
  }
  return limit + 1;
}

/// The settled state is a converged equilibrium of its controls: statics from it takes no step.
void expect_equilibrium(const Model& model, const LiveIkState& st) {
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = st.x;
  const NewtonReport r = solve_statics(model, st.u, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_LE(r.iterations, 1);
  const double size = model.rest.maxCoeff() - model.rest.minCoeff();
  EXPECT_LT((x - st.x).lpNorm<Eigen::Infinity>(), 1e-8 * size);
}

TEST(LiveIk, ReachesTheDefaultScenesTargetsAtAnEquilibrium) {
  for (PinMode pins : {PinMode::penalty, PinMode::exact}) {
    Scene scene = default_scene();
    scene.pin_mode = pins;
    const Model model = build_model(scene);
    const IkTargets goal{scene.features, scene.targets};
    const IkSettings s;
    const Eigen::VectorXd x0 = equilibrium(model, scene.control, model.rest);
    LiveIkState st = live_ik_start(model, s, scene.control, x0);
    const int calls = settle(model, goal, s, st, 200);
    ASSERT_LE(calls, 200) << st.message;
    EXPECT_TRUE(st.reached) << st.message;
    EXPECT_LT(st.target_objective, 1e-10);
    EXPECT_LT(0.5 * feature_residuals(goal, st.x).squaredNorm(), 1e-10);
    expect_equilibrium(model, st);
    // Settled: further calls do nothing until the targets move.
    const LiveIkFrame idle = live_ik_step(model, goal, s, st, one_substep());
    EXPECT_EQ(idle.substeps, 0);
    EXPECT_EQ(idle.factorizations, 0);
  }
}

TEST(LiveIk, FollowsATargetMovingAlongReachableEquilibriaAndSettles) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkSettings s;
  IkTargets goal{scene.features, {}};
  // Targets: the features of the equilibria along a path of controls (reachable by construction).
  const int frames = 40;
  std::vector<std::vector<Eigen::Vector2d>> path;
  Eigen::VectorXd x = equilibrium(model, scene.control, model.rest);
  const Eigen::VectorXd x0 = x;
  for (int k = 0; k <= frames; ++k) {
    const double t = static_cast<double>(k) / frames;
    Eigen::VectorXd u = scene.control;
    const int last = model.num_controls() - 3; // the last handle's (tx, ty, angle)
    u[last] += 0.3 * t;
    u[last + 1] += 0.2 * std::sin(std::numbers::pi * t);
    u[last + 2] += 0.4 * t;
    x = equilibrium(model, u, x);
    std::vector<Eigen::Vector2d> targets;
    for (const Feature& f : scene.features) targets.push_back(f.position(x));
    path.push_back(targets);
  }
  LiveIkState st = live_ik_start(model, s, scene.control, x0);
  double worst = 0.0;
  for (int k = 0; k <= frames; ++k) {
    goal.targets = path[static_cast<std::size_t>(k)];
    const LiveIkFrame f = live_ik_step(model, goal, s, st, one_substep());
    ASSERT_FALSE(f.failed) << f.message;
    worst = std::max(worst, std::sqrt(2.0 * st.target_objective));
  }
  // One sub-step per frame keeps the feature near its moving target (the target moves
  // 0.3·|Δ| per frame, about 1e-2 of the bar; the lag stays of that order).
  const double size = model.rest.maxCoeff() - model.rest.minCoeff();
  EXPECT_LT(worst, 0.05 * size);
  const int calls = settle(model, goal, s, st, 60);
  ASSERT_LE(calls, 60) << st.message;
  EXPECT_TRUE(st.reached);
  EXPECT_LT(st.target_objective, 1e-10);
  expect_equilibrium(model, st);
}

TEST(LiveIk, HoldsControlsInTheirBoundsAndSettlesStationaryWhenABoundBlocksTheTarget) {
  Scene scene = default_scene();
  const int last = static_cast<int>(scene.handles.size()) - 1;
  // Only the last handle moves, vertically within a narrow range; the target is far above.
  for (int h = 0; h < last; ++h) scene.handles[static_cast<std::size_t>(h)].fixed = true;
  scene.handles.back().y_range = {-0.05, 0.05};
  scene.handles.back().x_range = {-0.0, 0.0};
  scene.handles.back().angle_range = {0.0, 0.0};
  scene.control = Eigen::VectorXd::Zero(3);
  const Model model = build_model(scene);
  ASSERT_EQ(model.num_controls(), 3);
  IkTargets goal{scene.features, scene.targets};
  for (auto& t : goal.targets) t += Eigen::Vector2d(0.0, 1.0);
  const IkSettings s;
  LiveIkState st = live_ik_start(model, s, scene.control, equilibrium(model, scene.control, model.rest));
  const int calls = settle(model, goal, s, st, 200);
  ASSERT_LE(calls, 200) << st.message;
  EXPECT_FALSE(st.reached);
  EXPECT_NE(st.message.find("stationary"), std::string::npos) << st.message;
  EXPECT_DOUBLE_EQ(st.u[1], 0.05); // pushed up to the bound
  EXPECT_GE(st.u[0], 0.0);
  EXPECT_LE(st.u[0], 0.0);
  expect_equilibrium(model, st);
}

TEST(LiveIk, TheTimeBudgetBoundsTheSubstepsPerCall) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, scene.targets};
  const IkSettings s;
  LiveIkState st = live_ik_start(model, s, scene.control, model.rest);
  LiveIkSettings zero;
  zero.seconds = 0.0; // the first sub-step always runs, no second
  const LiveIkFrame f = live_ik_step(model, goal, s, st, zero);
  EXPECT_EQ(f.substeps, 1);
  LiveIkSettings three;
  three.seconds = std::numeric_limits<double>::infinity();
  three.max_substeps = 3;
  const LiveIkFrame g = live_ik_step(model, goal, s, st, three);
  EXPECT_TRUE(g.substeps == 3 || st.settled);
}

TEST(LiveIk, RejectsAStateOfAnotherModelAndMismatchedTargets) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkSettings s;
  EXPECT_THROW(live_ik_start(model, s, Eigen::VectorXd::Zero(1), model.rest), std::invalid_argument);
  LiveIkState st = live_ik_start(model, s, scene.control, model.rest);
  IkTargets goal{scene.features, {}};
  EXPECT_THROW(live_ik_step(model, goal, s, st), std::invalid_argument);
}

TEST(LiveIk, RefactorizingOnAWorkerThreadFollowsTheDragAndSettlesAtAnEquilibrium) {
  // A 100x9 bar: chord steps between refactorizations made on the worker (a tiny budget makes
  // every factorization "dear"); the state settles where statics holds and the targets are met.
  BarSpec bar;
  bar.columns = 100;
  bar.rows = 9;
  const Scene scene = bar_scene(bar);
  const Model model = build_model(scene);
  const IkSettings s;
  IkTargets goal{scene.features, {}};
  Eigen::VectorXd x = equilibrium(model, scene.control, model.rest);
  LiveIkState st = live_ik_start(model, s, scene.control, x);
  LiveIkSettings live;
  live.seconds = 1e-9;
  live.background = true;
  int taken_over = 0, factorized_in_call = 0;
  const int last = model.num_controls() - 3;
  for (int k = 0; k <= 40; ++k) {
    Eigen::VectorXd u = scene.control;
    u[last + 1] += 0.1 * std::sin(std::numbers::pi * k / 40.0);
    u[last + 2] += 0.3 * k / 40.0;
    x = equilibrium(model, u, x);
    goal.targets.clear();
    for (const Feature& f : scene.features) goal.targets.push_back(f.position(x));
    const LiveIkFrame f = live_ik_step(model, goal, s, st, live);
    ASSERT_FALSE(f.failed) << f.message;
    EXPECT_EQ(f.substeps, 1);
    taken_over += f.background_factorizations;
    if (k > 0) factorized_in_call += f.factorizations;
  }
  EXPECT_GT(taken_over, 0); // the worker's factorizations were used
  int calls = 0;
  for (; calls < 400 && !st.settled; ++calls) {
    const LiveIkFrame f = live_ik_step(model, goal, s, st, live);
    ASSERT_FALSE(f.failed) << f.message;
  }
  ASSERT_TRUE(st.settled) << st.message;
  EXPECT_TRUE(st.reached) << st.message;
  EXPECT_LT(st.target_objective, 1e-10);
  expect_equilibrium(model, st);
  std::printf("worker factorizations taken over: %d; in-call factorizations while dragging: %d; settled after %d\n",
              taken_over, factorized_in_call, calls);
}

TEST(LiveIk, WithoutFeaturesItIsLiveStaticsThatFollowsControlsSetFromOutside) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkSettings s;
  const IkTargets none;
  LiveIkState st = live_ik_start(model, s, scene.control, equilibrium(model, scene.control, model.rest));
  LiveIkSettings live;
  live.seconds = 1e-9; // one sub-step per call
  live.background = true;
  Eigen::VectorXd u = scene.control;
  const int last = model.num_controls() - 3;
  for (int k = 1; k <= 20; ++k) { // a handle dragged by hand, a frame at a time
    u[last + 2] = 0.02 * k;
    live_ik_set_controls(model, st, u);
    EXPECT_FALSE(st.settled);
    const LiveIkFrame f = live_ik_step(model, none, s, st, live);
    ASSERT_FALSE(f.failed) << f.message;
    EXPECT_EQ(f.substeps, 1);
  }
  int calls = 0;
  for (; calls < 200 && !st.settled; ++calls) ASSERT_FALSE(live_ik_step(model, none, s, st, live).failed);
  ASSERT_TRUE(st.settled) << st.message;
  EXPECT_EQ(st.u, u); // statics only: the controls are the caller's
  const Eigen::VectorXd reference = equilibrium(model, u, model.rest);
  const double size = model.rest.maxCoeff() - model.rest.minCoeff();
  EXPECT_LT((st.x - reference).lpNorm<Eigen::Infinity>(), 1e-8 * size);
  EXPECT_THROW(live_ik_set_controls(model, st, Eigen::VectorXd::Zero(1)), std::invalid_argument);
}

} // namespace
