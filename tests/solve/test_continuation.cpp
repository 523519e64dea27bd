// Automatic continuation (solve_statics_continued): one solve when that converges, adaptive load
// steps when it stalls far from equilibrium, a bounded failure naming the load factor reached,
// and a deterministic result.

#include "softmanip/solve/newton.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace softmanip;

namespace {

/// A soft, nearly incompressible bar (μ = 1, κ = 1e4, ν ≈ 0.4999) folding under its own weight:
/// one Newton solve from rest needs about 150 iterations, more than the default 100.
Scene folding_bar() {
  Scene s = default_scene();
  s.material.set("mu", 1.0);
  s.material.set("kappa", 1e4);
  return s;
}

bool is_equilibrium(const Model& model, const Eigen::VectorXd& u, const Eigen::VectorXd& x) {
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, u);
  Eigen::VectorXd g;
  energy.gradient(x, g);
  const ForceScale fs = energy.force_scale(x);
  return fs.residual(g) <= NewtonSettings{}.tolerance * fs.loads;
}

} // namespace

TEST(Continuation, OneSolveThatConvergesIsReturnedAsItIs) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace a(model), b(model);
  Eigen::VectorXd xa = model.rest, xb = model.rest;
  const NewtonReport plain = solve_statics(model, scene.control, xa, a);
  const SteppedStatics continued = solve_statics_continued(model, scene.control, xb, b);
  ASSERT_TRUE(plain.converged);
  ASSERT_TRUE(continued.converged);
  EXPECT_FALSE(continued.automatic);
  ASSERT_EQ(continued.steps.size(), 1u);
  EXPECT_EQ(continued.iterations, plain.iterations);
  EXPECT_EQ(continued.load_factor, 1.0);
  EXPECT_TRUE(xa == xb) << "the same solve, bit for bit";
}

TEST(Continuation, ASoftNearlyIncompressibleBarConvergesThroughAutomaticLoadSteps) {
  const Scene scene = folding_bar();
  const Model model = build_model(scene);
  {
    StaticsWorkspace ws(model);
    Eigen::VectorXd x = model.rest;
    const NewtonReport one = solve_statics(model, scene.control, x, ws);
    ASSERT_FALSE(one.converged) << "the case no longer needs load steps: " << one.message;
    EXPECT_EQ(one.failure, NewtonFailure::iteration_limit);
    EXPECT_TRUE(stalled_far_from_equilibrium(one)) << one.message;
    EXPECT_TRUE(x == model.rest) << "a failed solve leaves x unchanged";
  }
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const SteppedStatics r = solve_statics_continued(model, scene.control, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_TRUE(r.automatic);
  EXPECT_GE(r.steps.size(), 2u);
  EXPECT_GE(r.rejected_steps, 1);
  ASSERT_EQ(r.load_factors.size(), r.steps.size());
  for (std::size_t k = 1; k < r.load_factors.size(); ++k) EXPECT_GT(r.load_factors[k], r.load_factors[k - 1]);
  EXPECT_EQ(r.load_factors.back(), 1.0);
  EXPECT_NE(r.message.find("automatic load steps"), std::string::npos) << r.message;
  EXPECT_TRUE(is_equilibrium(model, scene.control, x));

  // Deterministic: counts decide every step, never clocks.
  StaticsWorkspace ws2(model);
  Eigen::VectorXd x2 = model.rest;
  const SteppedStatics again = solve_statics_continued(model, scene.control, x2, ws2);
  EXPECT_TRUE(x2 == x);
  EXPECT_EQ(again.load_factors, r.load_factors);
  EXPECT_EQ(again.iterations, r.iterations);
}

TEST(Continuation, GivesUpAtItsMinimumIncrementNamingTheLoadFactorAndLeavesXUnchanged) {
  const Scene scene = folding_bar();
  const Model model = build_model(scene);
  NewtonSettings few;
  few.max_iterations = 3; // no step of more than a sliver of the load converges in 3 iterations
  ContinuationSettings bounds;
  bounds.min_increment = 0.1;
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const SteppedStatics r = solve_statics_continued(model, scene.control, x, ws, few, bounds);
  ASSERT_FALSE(r.converged);
  EXPECT_TRUE(r.automatic);
  EXPECT_LT(r.load_factor, 1.0);
  EXPECT_NE(r.message.find("reached load factor"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("below the minimum"), std::string::npos) << r.message;
  EXPECT_TRUE(x == model.rest);
  bounds.min_increment = 1e-4;
  bounds.max_attempts = 5;
  const SteppedStatics capped = solve_statics_continued(model, scene.control, x, ws, few, bounds);
  ASSERT_FALSE(capped.converged);
  EXPECT_NE(capped.message.find("gave up after 5 steps"), std::string::npos) << capped.message;
  EXPECT_THROW(solve_statics_continued(model, scene.control, x, ws, few, ContinuationSettings{0.0}),
               std::invalid_argument);
}

TEST(Continuation, AFailureNearEquilibriumIsNotContinued) {
  // Two Newton iterations leave the default bar within 1e-3 of its forces: not far, so load steps
  // are not tried (they cannot help), and the failure is returned as it is.
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  NewtonSettings two;
  two.max_iterations = 2;
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const SteppedStatics r = solve_statics_continued(model, scene.control, x, ws, two);
  ASSERT_FALSE(r.converged);
  EXPECT_FALSE(r.automatic);
  ASSERT_EQ(r.steps.size(), 1u);
  EXPECT_EQ(r.steps[0].failure, NewtonFailure::iteration_limit);
  EXPECT_FALSE(stalled_far_from_equilibrium(r.steps[0]));
  EXPECT_GT(r.steps[0].residual, r.steps[0].threshold);
}

TEST(Continuation, FixedLoadStepsReportTheirLoadFactors) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const SteppedStatics r = solve_statics_in_steps(model, scene.control, x, ws, 4);
  ASSERT_TRUE(r.converged);
  EXPECT_FALSE(r.automatic);
  EXPECT_EQ(r.load_factors, (std::vector<double>{0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(r.load_factor, 1.0);
}
