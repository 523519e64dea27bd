// NewtonSettings::progress: called once before each iteration with its number and ‖∇E‖, never
// printing anything itself; an exception it throws ends the solve and leaves x unchanged.
// OutOfMemoryError: what the solver reports when memory runs out (a std::bad_alloc).

#include "softmanip/solve/linear_solver.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <stdexcept>
#include <vector>

namespace {

using namespace softmanip;

TEST(NewtonProgress, CalledBeforeEachIterationWithItsGradientNorm) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  std::vector<NewtonProgress> seen;
  NewtonSettings s;
  s.progress = [&](const NewtonProgress& p) { seen.push_back(p); };
  const NewtonReport r = solve_statics(model, scene.control, x, ws, s);
  ASSERT_TRUE(r.converged) << r.message;
  ASSERT_EQ(static_cast<int>(seen.size()), r.iterations);
  ASSERT_GE(r.gradient_norms.size(), seen.size());
  for (size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].iteration, static_cast<int>(k) + 1);
    EXPECT_EQ(seen[k].max_iterations, s.max_iterations);
    EXPECT_DOUBLE_EQ(seen[k].gradient_norm, r.gradient_norms[k]);
    EXPECT_GT(seen[k].gradient_norm, seen[k].threshold); // only iterations that run are reported
    EXPECT_GT(seen[k].threshold, 0.0); // tolerance × the forces acting at that iterate
    EXPECT_EQ(seen[k].first_analysis, k == 0); // the workspace analyzes its pattern once
  }
  // A second solve on the same workspace reuses the analysis.
  seen.clear();
  Eigen::VectorXd u = scene.control;
  u[0] += 0.01;
  ASSERT_TRUE(solve_statics(model, u, x, ws, s).converged);
  ASSERT_FALSE(seen.empty());
  EXPECT_FALSE(seen.front().first_analysis);
}

TEST(NewtonProgress, AnExceptionFromTheCallbackEndsTheSolveAndLeavesXUnchanged) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings s;
  s.progress = [](const NewtonProgress& p) {
    if (p.iteration == 2) throw std::runtime_error("cancelled");
  };
  EXPECT_THROW(solve_statics(model, scene.control, x, ws, s), std::runtime_error);
  EXPECT_EQ(x, model.rest);
}

TEST(OutOfMemoryError, IsABadAllocWithItsMessageAndSize) {
  try {
    throw OutOfMemoryError("out of memory: the factorization needs about 2 GB", 2e9);
  } catch (const std::bad_alloc& e) {
    EXPECT_STREQ(e.what(), "out of memory: the factorization needs about 2 GB");
    const auto* oom = dynamic_cast<const OutOfMemoryError*>(&e);
    ASSERT_NE(oom, nullptr);
    EXPECT_DOUBLE_EQ(oom->bytes_needed(), 2e9);
  }
}

TEST(OutOfMemoryError, FactorEstimateFollowsTheBandOfThinMeshesAndTheNestedDissectionBound) {
  // w rows: ≈ 2w + 2 per column; wide or unknown meshes: 5 log2 N.
  EXPECT_DOUBLE_EQ(estimate_factor_nonzeros(6e5, 3), 6e5 * 8.0);
  EXPECT_DOUBLE_EQ(estimate_factor_nonzeros(2e6, 0), 2e6 * 5.0 * std::log2(1e6));
  EXPECT_DOUBLE_EQ(estimate_factor_nonzeros(2e6, 1000), estimate_factor_nonzeros(2e6, 0));
}

// NewtonSettings::budget: a solve may stop early (interrupted, x = the last accepted iterate) and
// a call from that x continues it to the solution of an uninterrupted solve.

Eigen::VectorXd solved_without_budget(const Model& model, const Eigen::VectorXd& u) {
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const NewtonReport r = solve_statics(model, u, x, ws);
  EXPECT_TRUE(r.converged) << r.message;
  return x;
}

void expect_resumable(const Model& model, const Eigen::VectorXd& u) {
  const Eigen::VectorXd reference = solved_without_budget(model, u);
  StaticsWorkspace ws(model);
  const Energy energy(model, ws.layout, u);
  Eigen::VectorXd x = model.rest;
  NewtonSettings s;
  s.budget.iterations = 1;
  int calls = 0, interrupted = 0;
  for (; calls < 60; ++calls) {
    const Eigen::VectorXd before = x;
    const NewtonReport r = solve_statics(model, u, x, ws, s);
    ASSERT_TRUE(r.converged || r.interrupted) << r.message;
    if (r.converged) break;
    ++interrupted;
    EXPECT_LE(r.iterations, 2); // one, plus one of the springs' approach to exact pins at most
    EXPECT_NE(x, before);        // the accepted iterate is kept, not the start
    EXPECT_NE(r.message.find("interrupted"), std::string::npos) << r.message;
    EXPECT_FALSE(r.converged);
  }
  EXPECT_GT(interrupted, 0);
  ASSERT_LT(calls, 60);
  const double size = (model.rest.maxCoeff() - model.rest.minCoeff());
  EXPECT_LT((x - reference).lpNorm<Eigen::Infinity>(), 1e-7 * size);
}

TEST(NewtonBudget, AnIterationBudgetInterruptsAndTheNextCallResumes) {
  Scene scene = default_scene();
  const Model model = build_model(scene);
  Eigen::VectorXd u = scene.control;
  u[0] += 0.1; // the handle moves: several iterations from rest
  expect_resumable(model, u);
}

TEST(NewtonBudget, ResumesWithExactPinsThroughTheSpringApproach) {
  Scene scene = default_scene();
  scene.pin_mode = PinMode::exact;
  const Model model = build_model(scene);
  Eigen::VectorXd u = scene.control;
  u[2] += 1.5; // a large turn of the first handle: the jump to the pins inverts triangles
  expect_resumable(model, u);
}

TEST(NewtonBudget, AZeroTimeBudgetRunsExactlyOneIterationPerCall) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings s;
  s.budget.seconds = 0.0;
  const NewtonReport r = solve_statics(model, scene.control, x, ws, s);
  ASSERT_TRUE(r.interrupted) << r.message;
  EXPECT_EQ(r.iterations, 1);
  // The default budget never interrupts.
  x = model.rest;
  const NewtonReport full = solve_statics(model, scene.control, x, ws, NewtonSettings{});
  EXPECT_TRUE(full.converged);
  EXPECT_FALSE(full.interrupted);
  EXPECT_GT(full.iterations, 1);
}

TEST(NewtonChord, ChordStepsWithAHeldFactorizationReachTheSameEquilibrium) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  Eigen::VectorXd u = scene.control;
  u[0] += 0.05;
  const Eigen::VectorXd reference = solved_without_budget(model, u);
  // Factorize at rest (u = scene.control), then solve at u with that factorization only.
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  ASSERT_TRUE(solve_statics(model, scene.control, x, ws).converged);
  const int factorizations = ws.solver.numeric_factorizations();
  NewtonSettings chord;
  chord.factor_reuse = FactorReuse::chord;
  const NewtonReport r = solve_statics(model, u, x, ws, chord);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_EQ(ws.solver.numeric_factorizations(), factorizations); // no factorization at all
  EXPECT_EQ(r.factorizations, 0);
  EXPECT_EQ(r.reused_factorizations, r.iterations);
  EXPECT_GT(r.iterations, 2); // linear convergence: more iterations than Newton's
  const double size = model.rest.maxCoeff() - model.rest.minCoeff();
  EXPECT_LT((x - reference).lpNorm<Eigen::Infinity>(), 1e-7 * size);
}

} // namespace
