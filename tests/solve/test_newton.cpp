// Statics by Newton's method: convergence (quadratic at the end), residuals, warm starts, reuse of
// the symbolic analysis, the two ways of handling indefinite Hessians, and failures reported as such.

#include "softmanip/solve/linear_solver.hpp"
#include "softmanip/solve/newton.hpp"

#include "test_util.hpp"

#include <gtest/gtest.h>
#include <cmath>

using namespace softmanip;

TEST(Newton, DefaultSceneWithGravityConvergesQuadratically) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const NewtonReport r = solve_statics(model, scene.control, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_GE(r.iterations, 2);
  EXPECT_LE(r.iterations, 15);
  // The residual is below tolerance, recomputed independently of the solver.
  const Energy energy(model, ws.layout, scene.control);
  Eigen::VectorXd g;
  energy.gradient(x, g);
  const ForceScale fs = energy.force_scale(x);
  EXPECT_LE(fs.residual(g), NewtonSettings{}.tolerance * fs.loads);
  EXPECT_EQ(r.threshold, NewtonSettings{}.tolerance * fs.loads);
  EXPECT_NEAR(g.norm(), r.gradient_norm, 1e-12 * fs.loads);
  // Quadratic convergence: once in the asymptotic regime, ‖g_{k+1}‖ ≤ C ‖g_k‖² — the number of
  // correct digits at least roughly doubles in the last step that starts from a small residual.
  const auto& gn = r.gradient_norms;
  ASSERT_GE(gn.size(), 3u);
  const double scale = fs.loads;
  const double before = gn[gn.size() - 2] / scale, last = gn.back() / scale;
  EXPECT_LT(before, 1e-2);
  EXPECT_LT(std::log10(last), 1.6 * std::log10(before)) << "before " << before << ", last " << last;
  // The bar sags under gravity: the middle moves down.
  EXPECT_LT(x[2 * (15 * 3 + 1) + 1], 0.5 - 1e-4);
}

TEST(Newton, WarmStartFromTheSolutionTakesNoIterationAndAnalysisIsReused) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  ASSERT_TRUE(solve_statics(model, scene.control, x, ws).converged);
  const NewtonReport again = solve_statics(model, scene.control, x, ws);
  EXPECT_TRUE(again.converged);
  EXPECT_EQ(again.iterations, 0);
  Eigen::VectorXd u = scene.control;
  u[2] = 0.05; // move the right handle a little
  const NewtonReport moved = solve_statics(model, u, x, ws);
  ASSERT_TRUE(moved.converged) << moved.message;
  EXPECT_EQ(ws.solver.symbolic_analyses(), 1);
  EXPECT_GE(ws.solver.numeric_factorizations(), 3);
}

TEST(Newton, RotatedHandlesMoveTheEndsRigidly) {
  const Scene scene = default_scene();
  Scene flat = scene;
  flat.gravity.setZero();
  const Model model = build_model(flat);
  StaticsWorkspace ws(model);
  Eigen::VectorXd u = flat.control;
  u[4] = 0.4; // left handle angle
  Eigen::VectorXd x = model.rest;
  const NewtonReport r = solve_statics(model, u, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  const Eigen::VectorXd p = pin_anchors(model, u);
  for (size_t j = 0; j < model.pins.size(); ++j)
    EXPECT_LT((node(x, model.pins[j].node) - p.segment<2>(2 * j)).norm(), 1e-3); // stiff pins hold
}

namespace {
// Both handles pushed toward each other: a buckled, compressed bar whose Hessian is indefinite
// along the way.
Eigen::VectorXd crumpling_control() {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(6);
  u[0] = 0.3;
  u[2] = -0.3;
  u[4] = 0.8;
  u[5] = -0.8;
  return u;
}
} // namespace

TEST(Newton, BothDefinitenessStrategiesReachTheSameBuckledEquilibrium) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  NewtonSettings shift, project;
  project.definiteness = Definiteness::project_elements;
  StaticsWorkspace ws1(model), ws2(model);
  Eigen::VectorXd x1 = model.rest, x2 = model.rest;
  const NewtonReport r1 = solve_statics(model, crumpling_control(), x1, ws1, shift);
  const NewtonReport r2 = solve_statics(model, crumpling_control(), x2, ws2, project);
  ASSERT_TRUE(r1.converged) << r1.message;
  ASSERT_TRUE(r2.converged) << r2.message;
  EXPECT_NEAR(r1.energy, r2.energy, 1e-8 * std::abs(r1.energy) + 1e-9);
  EXPECT_EQ(r1.last_shift, 0.0) << "at a stable equilibrium the exact Hessian is SPD";
}

TEST(Newton, FailedSolveIsReportedAndLeavesTheStateUntouched) {
  // A free body under gravity has no equilibrium: Newton must say so and keep x.
  Scene scene = test::free_bar();
  scene.gravity = Eigen::Vector2d(0, -10);
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings s;
  s.max_iterations = 20;
  const NewtonReport r = solve_statics(model, scene.control, x, ws, s);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.message.empty());
  EXPECT_EQ(x, model.rest);
  EXPECT_TRUE(std::isfinite(r.gradient_norm));
}

TEST(Newton, InvertedStartIsRejectedWithAMessage) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) x[2 * i + 1] = 1.0 - x[2 * i + 1]; // mirror: all inverted
  const Eigen::VectorXd before = x;
  const NewtonReport r = solve_statics(model, scene.control, x, ws);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("inverted"), std::string::npos) << r.message;
  EXPECT_EQ(x, before);
}

TEST(SparseCholesky, ReportsIndefiniteMatricesAndSolvesManyRightHandSides) {
  Eigen::SparseMatrix<double> A(3, 3);
  A.insert(0, 0) = 4;
  A.insert(1, 0) = 1;
  A.insert(1, 1) = 3;
  A.insert(2, 2) = -1; // indefinite
  A.makeCompressed();
  SparseCholesky chol;
  EXPECT_FALSE(chol.factorize(A));
  EXPECT_FALSE(chol.factorized());
  EXPECT_TRUE(chol.factorize(A, 2.0)); // A + 2I is SPD
  Eigen::MatrixXd B(3, 2);
  B << 1, 0, 0, 1, 1, 1;
  const Eigen::MatrixXd X = chol.solve(B);
  Eigen::Matrix3d Af;
  Af << 6, 1, 0, 1, 5, 0, 0, 0, 1;
  EXPECT_LT((Af * X - B).norm(), 1e-12);
  EXPECT_EQ(chol.symbolic_analyses(), 1);
  EXPECT_THROW(solve_AX_equals_B(A, B), std::runtime_error);
}

TEST(LoadSteps, ReachTheSameEquilibriumAndReportTheFailingStep) {
  Scene scene = default_scene();
  scene.loads.push_back({88, Eigen::Vector2d(0.0, -20.0)});
  scene.control << 0.05, 0.0, -0.05, 0.0, 0.3, -0.3;
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd direct = model.rest;
  const NewtonReport r = solve_statics(model, scene.control, direct, ws);
  ASSERT_TRUE(r.converged) << r.message;

  Eigen::VectorXd x = model.rest;
  const SteppedStatics one = solve_statics_in_steps(model, scene.control, x, ws, 1);
  ASSERT_TRUE(one.converged);
  ASSERT_EQ(one.steps.size(), 1u);
  EXPECT_EQ(x, direct) << "one step is solve_statics";

  x = model.rest;
  const SteppedStatics four = solve_statics_in_steps(model, scene.control, x, ws, 4);
  ASSERT_TRUE(four.converged) << four.steps.back().message;
  ASSERT_EQ(four.steps.size(), 4u);
  int total = 0;
  for (const NewtonReport& step : four.steps) total += step.iterations;
  EXPECT_EQ(four.iterations, total);
  EXPECT_LT((x - direct).cwiseAbs().maxCoeff(), 1e-7) << "the same equilibrium";

  // A load no step sequence can carry: the failure is reported at its step, x is left unchanged.
  scene.loads.back().force = Eigen::Vector2d(0.0, -1e12);
  const Model overloaded = build_model(scene);
  StaticsWorkspace ws2(overloaded);
  x = overloaded.rest;
  NewtonSettings settings;
  settings.max_iterations = 20;
  const SteppedStatics failed = solve_statics_in_steps(overloaded, scene.control, x, ws2, 3, settings);
  EXPECT_FALSE(failed.converged);
  ASSERT_GE(failed.steps.size(), 1u);
  EXPECT_LE(failed.steps.size(), 3u);
  EXPECT_FALSE(failed.steps.back().converged);
  EXPECT_EQ(x, overloaded.rest);

  EXPECT_THROW(solve_statics_in_steps(model, scene.control, x, ws, 0), std::invalid_argument);
}
