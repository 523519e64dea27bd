// Implicit Euler: momentum conservation of a free body and the method's energy behaviour.

#include "softmanip/solve/dynamics.hpp"

#include "test_util.hpp"

#include <gtest/gtest.h>

using namespace softmanip;

namespace {
Eigen::Vector2d linear_momentum(const Model& m, const Eigen::VectorXd& v) {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int i = 0; i < m.num_nodes; ++i) p += m.mass[i] * node(v, i);
  return p;
}
} // namespace

TEST(Dynamics, FreeBodyConservesLinearMomentumAndNeverGainsEnergy) {
  const Scene scene = test::free_bar();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  DynamicsState s = rest_state(model);
  // Start stretched and moving: elastic energy plus a drift velocity and a spin.
  s.x = test::perturbed(model.rest, 0.003, 11);
  for (int i = 0; i < model.num_nodes; ++i) {
    const Eigen::Vector2d r = node(model.rest, i) - Eigen::Vector2d(0.5, 0.5);
    node(s.v, i) = Eigen::Vector2d(0.3, -0.2) + 0.5 * Eigen::Vector2d(-r.y(), r.x());
  }
  const Energy elastic(model, ws.layout, Eigen::VectorXd(0), nullptr, term_elastic);
  const Eigen::Vector2d p0 = linear_momentum(model, s.v);
  double total_prev = elastic.value(s.x) + kinetic_energy(model, s.v);
  for (int k = 0; k < 50; ++k) {
    const NewtonReport r = step_implicit_euler(model, scene.control, scene.timestep, s, ws);
    ASSERT_TRUE(r.converged) << "step " << k << ": " << r.message;
    EXPECT_LT((linear_momentum(model, s.v) - p0).norm(), 1e-9 * (1 + p0.norm())) << "step " << k;
    const double total = elastic.value(s.x) + kinetic_energy(model, s.v);
    EXPECT_LE(total, total_prev * (1 + 1e-9)) << "implicit Euler never adds energy (step " << k << ")";
    total_prev = total;
  }
}

TEST(Dynamics, HangingBarSettlesToTheStaticEquilibrium) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x_static = model.rest;
  ASSERT_TRUE(solve_statics(model, scene.control, x_static, ws).converged);
  DynamicsState s = rest_state(model);
  for (int k = 0; k < 400; ++k) ASSERT_TRUE(step_implicit_euler(model, scene.control, 0.01, s, ws).converged);
  EXPECT_LT((s.x - x_static).lpNorm<Eigen::Infinity>(), 1e-4);
}

TEST(Dynamics, FailedStepLeavesTheStateUnchanged) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  DynamicsState s = rest_state(model);
  NewtonSettings s1;
  s1.max_iterations = 1;
  s1.tolerance = 1e-300; // unreachable: the step must fail
  const DynamicsState before = s;
  const NewtonReport r = step_implicit_euler(model, scene.control, 0.01, s, ws, s1);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(s.x, before.x);
  EXPECT_EQ(s.v, before.v);
}

TEST(Dynamics, AStepInterruptedByItsBudgetResumesFromItsPendingIterate) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const double h = 0.05;
  // The reference: one uninterrupted step from rest.
  DynamicsState reference = rest_state(model);
  StaticsWorkspace ws_ref(model);
  ASSERT_TRUE(step_implicit_euler(model, scene.control, h, reference, ws_ref).converged);
  // The same step one Newton iteration per call.
  DynamicsState state = rest_state(model);
  StaticsWorkspace ws(model);
  NewtonSettings one;
  one.budget.iterations = 1;
  Eigen::VectorXd pending;
  int calls = 0, interrupted = 0;
  for (; calls < 50; ++calls) {
    const NewtonReport r = step_implicit_euler(model, scene.control, h, state, ws, one, &pending);
    ASSERT_TRUE(r.converged || r.interrupted) << r.message;
    if (r.converged) break;
    ++interrupted;
    EXPECT_EQ(state.x, model.rest);          // the state waits for the step to finish
    EXPECT_EQ(pending.size(), state.x.size()); // the iterate is kept for the next call
  }
  ASSERT_LT(calls, 50);
  EXPECT_GT(interrupted, 0);
  EXPECT_EQ(pending.size(), 0); // a finished step empties it
  const double size = model.rest.maxCoeff() - model.rest.minCoeff();
  EXPECT_LT((state.x - reference.x).lpNorm<Eigen::Infinity>(), 1e-8 * size);
  EXPECT_LT((state.v - reference.v).lpNorm<Eigen::Infinity>(), 1e-8 * size / h);
}
