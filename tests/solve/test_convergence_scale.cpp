// Newton's stopping test (ForceScale, energy.hpp) at every legal scale: moduli μ and κ, pin
// stiffness k and timestep h spanning many decades. Each solve with the default settings must
// converge, and its answer must agree with a reference driven to the round-off floor (polished
// Newton steps) to a small fraction of the displacement — or, where the displacement itself is at
// the level of round-off in x, to that level. An answer accepted too early (a tolerance looser
// than the forces acting) or a solve that stalls at the floor both fail here.

#include "softmanip/solve/dynamics.hpp"
#include "softmanip/solve/newton.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <tuple>

using namespace softmanip;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// Displacement accuracy asked of a converged answer: this fraction of the largest displacement…
constexpr double kRelative = 1e-6;
/// …or this many ε_mach of the largest coordinate, the precision x itself is stored with.
constexpr double kRoundoffUlps = 1e4;

enum class LoadKind { gravity, handle_move };

Scene bar_with(double mu, double kappa, double k, PinMode mode, LoadKind load) {
  BarSpec spec;
  spec.columns = 24;
  spec.rows = 3;
  Scene s = bar_scene(spec);
  s.material.set("mu", mu);
  s.material.set("kappa", kappa);
  s.pin_stiffness = k;
  s.pin_mode = mode;
  // Loads that keep the strain moderate whatever the stiffness (a soft body under the default
  // gravity folds, a legal input but a different test): weight ∝ the softest stiffness.
  const double soft = std::min({mu, kappa, mode == PinMode::penalty ? k : mu}) / 1024.0;
  s.gravity *= std::min(1.0, soft);
  if (load == LoadKind::handle_move) {
    s.gravity *= 1e-3;
    s.control[2] = 0.01;  // right handle: t_x
    s.control[3] = 0.004; // t_y
    s.control[5] = 0.02;  // θ
  }
  return s;
}

struct Comparison {
  double error = 0, displacement = 0, allowed = 0;
};

Comparison compare(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& ref) {
  Comparison c;
  c.error = (x - ref).lpNorm<Eigen::Infinity>();
  c.displacement = (ref - model.rest).lpNorm<Eigen::Infinity>();
  c.allowed = std::max(kRelative * c.displacement, kRoundoffUlps * kEps * ref.lpNorm<Eigen::Infinity>());
  return c;
}

std::string describe(double mu, double kappa, double k, PinMode mode, LoadKind load) {
  std::ostringstream o;
  o << "mu " << mu << ", kappa " << kappa << ", k " << k << ", " << to_string(mode) << " pins, "
    << (load == LoadKind::gravity ? "gravity" : "handle move");
  return o.str();
}

NewtonSettings reference_settings() {
  NewtonSettings s;
  s.tolerance = 1e-14;      // below every floor: the floor decides, then polishing goes further
  s.polish_iterations = 8;
  s.max_iterations = 200;
  s.factor_reuse = FactorReuse::never;
  return s;
}

} // namespace

class StaticsAtEveryScale
    : public ::testing::TestWithParam<std::tuple<double, double, double, PinMode, LoadKind>> {};

TEST_P(StaticsAtEveryScale, ConvergesToTheReference) {
  const auto [mu, kappa_ratio, k, mode, load] = GetParam();
  const double kappa = mu * kappa_ratio;
  const Scene scene = bar_with(mu, kappa, k, mode, load);
  const Model model = build_model(scene);
  const std::string what = describe(mu, kappa, k, mode, load);
  if (mode == PinMode::penalty && mu > 1e6 * k)
    GTEST_SKIP() << what << ": springs more than 1e6 times softer than the material hold a nearly free body; "
                 << "its rigid motion is known to (mu/k) eps |x| only (BarelyHeldStiffBody)";

  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const NewtonReport r = solve_statics(model, scene.control, x, ws);
  ASSERT_TRUE(r.converged) << what << ": " << r.message;
  EXPECT_LE(r.residual, r.threshold) << what;
  EXPECT_GE(r.iterations, 1) << what << ": the rest state is no equilibrium under these loads";

  StaticsWorkspace ref_ws(model);
  Eigen::VectorXd ref = model.rest;
  const NewtonReport rr = solve_statics(model, scene.control, ref, ref_ws, reference_settings());
  ASSERT_TRUE(rr.converged) << what << " (reference): " << rr.message;

  const Comparison c = compare(model, x, ref);
  EXPECT_LE(c.error, c.allowed) << what << ": |x - x_ref| = " << c.error << ", displacement " << c.displacement
                                << ", |grad E| " << r.gradient_norm << " (" << r.residual << " above round-off) vs threshold " << r.threshold
                                << " (loads " << r.force_scale << ", floor " << r.roundoff_floor << ")";
}

INSTANTIATE_TEST_SUITE_P(
    MuKappaPins, StaticsAtEveryScale,
    ::testing::Combine(::testing::Values(1e-3, 1.0, 1e3, 1e6, 1e9),  // μ
                       ::testing::Values(1e-3, 1.0, 1e2),            // κ / μ (ν from ≈ 0 to 0.495)
                       ::testing::Values(1e-3, 1e3, 1e6, 1e9),        // k
                       ::testing::Values(PinMode::penalty),
                       ::testing::Values(LoadKind::gravity, LoadKind::handle_move)));

INSTANTIATE_TEST_SUITE_P(
    ExactPins, StaticsAtEveryScale,
    ::testing::Combine(::testing::Values(1e-3, 1.0, 1e3, 1e6, 1e9), ::testing::Values(1e-3, 1.0, 1e2),
                       ::testing::Values(1e6), ::testing::Values(PinMode::exact),
                       ::testing::Values(LoadKind::gravity, LoadKind::handle_move)));

// A stiff body on springs 1e9 times softer: the load per node is below the elastic forces'
// round-off, so no residual test can tell the rest state from the equilibrium. Newton must still
// step (and not accept the rest state), and the answer is accurate to its conditioning.
TEST(BarelyHeldStiffBody, IsNotAcceptedAtRestAndIsAccurateToItsConditioning) {
  for (double mu : {1e6, 1e9}) {
    const double k = 1e-3;
    const Scene scene = bar_with(mu, mu, k, PinMode::penalty, LoadKind::gravity);
    const Model model = build_model(scene);
    StaticsWorkspace ws(model);
    Eigen::VectorXd x = model.rest;
    const NewtonReport r = solve_statics(model, scene.control, x, ws);
    ASSERT_TRUE(r.converged) << "mu " << mu << ": " << r.message;
    EXPECT_GE(r.iterations, 1) << "mu " << mu;
    StaticsWorkspace ref_ws(model);
    Eigen::VectorXd ref = model.rest;
    ASSERT_TRUE(solve_statics(model, scene.control, ref, ref_ws, reference_settings()).converged);
    const Comparison c = compare(model, x, ref);
    EXPECT_LE(c.error, 1e3 * kEps * (mu / k) * ref.lpNorm<Eigen::Infinity>()) << "mu " << mu;
    EXPECT_LE(c.error, 1e-3 * c.displacement) << "mu " << mu;
  }
}

class DynamicsAtEveryTimestep : public ::testing::TestWithParam<double> {};

TEST_P(DynamicsAtEveryTimestep, StepsConvergeToTheReference) {
  const double h = GetParam();
  const Scene scene = bar_with(1024.0, 1024.0, 1e6, PinMode::penalty, LoadKind::gravity);
  const Model model = build_model(scene);
  DynamicsState state = rest_state(model);
  StaticsWorkspace ws(model);
  for (int step = 1; step <= 3; ++step) {
    DynamicsState ref = state;
    StaticsWorkspace ref_ws(model);
    const NewtonReport rr = step_implicit_euler(model, scene.control, h, ref, ref_ws, reference_settings());
    ASSERT_TRUE(rr.converged) << "h = " << h << ", step " << step << " (reference): " << rr.message;
    const NewtonReport r = step_implicit_euler(model, scene.control, h, state, ws);
    ASSERT_TRUE(r.converged) << "h = " << h << ", step " << step << ": " << r.message;
    // Displacement of this step against the start of the step.
    const Eigen::VectorXd start = state.x - h * state.v;
    const double error = (state.x - ref.x).lpNorm<Eigen::Infinity>();
    const double moved = (ref.x - start).lpNorm<Eigen::Infinity>();
    EXPECT_LE(error, std::max(kRelative * moved, kRoundoffUlps * kEps * ref.x.lpNorm<Eigen::Infinity>()))
        << "h = " << h << ", step " << step << ": error " << error << ", moved " << moved;
  }
}

INSTANTIATE_TEST_SUITE_P(Timesteps, DynamicsAtEveryTimestep, ::testing::Values(1e-9, 1e-7, 1e-5, 1e-3, 1e-2, 1.0));
