// Exact pins (PinMode::exact): handle nodes placed on their anchors as Dirichlet conditions.
// Statics and dynamics keep them there exactly, the free dofs balance to a residual without the
// penalty's round-off floor, large handle moves are reached through a spring solution, the
// derivatives are checked on the constraint set, and the analytic IK gradients refuse them with a clear error.

#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/solve/dynamics.hpp"
#include "softmanip/ik/ik.hpp"
#include "softmanip/solve/newton.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace softmanip;

namespace {

Scene bar(int columns, int rows, PinMode mode) {
  BarSpec spec;
  spec.columns = columns;
  spec.rows = rows;
  Scene s = bar_scene(spec);
  s.pin_mode = mode;
  return s;
}

/// Largest |x_p − p′| over the pinned dofs.
double pin_gap(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& anchors) {
  double gap = 0.0;
  for (size_t j = 0; j < model.pins.size(); ++j)
    gap = std::max(gap, (node(x, model.pins[j].node) - anchors.segment<2>(2 * j)).lpNorm<Eigen::Infinity>());
  return gap;
}

} // namespace

TEST(ExactPins, StaticsHoldsTheAnchorsExactlyAndAgreesWithStiffSprings) {
  Scene scene = bar(30, 4, PinMode::exact);
  scene.control << 0.0, 0.0, -0.05, 0.02, 0.0, 0.2; // right handle moved and turned
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings settings;
  settings.tolerance = 1e-12;
  const NewtonReport r = solve_statics(model, scene.control, x, ws, settings);
  ASSERT_TRUE(r.converged) << r.message;
  const Eigen::VectorXd anchors = pin_anchors(model, scene.control);
  EXPECT_EQ(pin_gap(model, x, anchors), 0.0);
  // The free dofs balance: the full gradient without the pin springs vanishes off the pins.
  const Energy energy(model, ws.layout, scene.control); // the controls, not the anchors they give
  Eigen::VectorXd g;
  energy.gradient(x, g);
  { const ForceScale fs = energy.force_scale(x); EXPECT_LE(fs.residual(g), 1e-12 * fs.loads); }
  const Energy elastic_and_gravity = energy.restricted(term_elastic | term_external);
  Eigen::VectorXd g_full;
  elastic_and_gravity.gradient(x, g_full);
  double reaction = 0.0;
  for (const Pin& pin : model.pins) {
    reaction = std::max(reaction, node(g_full, pin.node).norm());
    node(g_full, pin.node).setZero();
  }
  { const ForceScale fs = energy.force_scale(x); EXPECT_LE(g_full.norm(), 1e-12 * fs.loads + fs.roundoff.norm()); }
  EXPECT_GT(reaction, 0.0); // the pins do carry load

  // Penalty pins of growing stiffness approach the exact solution as O(reaction / k).
  double previous = 1e300;
  for (double k : {1e5, 1e6, 1e7}) {
    Scene penalty = scene;
    penalty.pin_mode = PinMode::penalty;
    penalty.pin_stiffness = k;
    const Model pm = build_model(penalty);
    StaticsWorkspace pws(pm);
    Eigen::VectorXd xp = pm.rest;
    ASSERT_TRUE(solve_statics(pm, penalty.control, xp, pws).converged);
    const double difference = (xp - x).lpNorm<Eigen::Infinity>();
    EXPECT_LT(difference, 20.0 * reaction / k) << "k = " << k;
    EXPECT_LT(difference, 0.2 * previous) << "k = " << k; // ≈ 10× closer per decade
    previous = difference;
  }
}

TEST(ExactPins, ResidualReachesFarBelowThePenaltyFloor) {
  // With k = 1e6 springs ‖∇E‖ cannot go below ≈ k·ε·|x| per pinned dof; exact pins have no such
  // floor. Newton knows both floors (ForceScale::roundoff) and stops at them, not before.
  const Scene scene = bar(120, 12, PinMode::exact);
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings tight;
  tight.tolerance = 1e-13;
  const NewtonReport exact = solve_statics(model, scene.control, x, ws, tight);
  ASSERT_TRUE(exact.converged) << exact.message << " " << exact.gradient_norm / exact.force_scale;
  EXPECT_LE(exact.residual, exact.threshold);

  Scene penalty = scene;
  penalty.pin_mode = PinMode::penalty;
  const Model pm = build_model(penalty);
  StaticsWorkspace pws(pm);
  Eigen::VectorXd xp = pm.rest;
  const NewtonReport floor = solve_statics(pm, penalty.control, xp, pws, tight);
  ASSERT_TRUE(floor.converged) << floor.message;
  // The springs' floor, not the tolerance, was the bar, and it is far above the exact pins' one.
  EXPECT_GT(floor.roundoff_floor, 10.0 * tight.tolerance * floor.force_scale);
  EXPECT_GT(floor.roundoff_floor, 5.0 * exact.roundoff_floor);
  EXPECT_LT(exact.gradient_norm, 0.1 * floor.gradient_norm)
      << "exact " << exact.gradient_norm << ", penalty " << floor.gradient_norm;
}

TEST(ExactPins, LargeHandleMoveIsReachedThroughSprings) {
  Scene scene = bar(30, 4, PinMode::exact);
  scene.control << 0.0, 0.0, 0.0, 0.0, 0.0, 2.5; // right end turned by 2.5 rad in one go
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  // Jumping the pins to their anchors would invert triangles next to the handle.
  {
    const Energy energy(model, ws.layout, scene.control);
    Eigen::VectorXd jumped = x;
    energy.place_pinned(jumped);
    ASSERT_FALSE(std::isfinite(energy.value(jumped)));
  }
  const NewtonReport r = solve_statics(model, scene.control, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_TRUE(r.penalty_approach);
  EXPECT_EQ(pin_gap(model, x, pin_anchors(model, scene.control)), 0.0);
  EXPECT_TRUE(std::isfinite(elastic_energy(model, x)));
}

TEST(ExactPins, FailedPlacementIsReportedAndLeavesTheStateUnchanged) {
  Scene scene = bar(30, 4, PinMode::exact);
  scene.control << 0.0, 0.0, -1.2, 0.0, 0.0, 0.0; // right end pushed past the left one: no valid body
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings settings;
  settings.max_iterations = 40;
  const NewtonReport r = solve_statics(model, scene.control, x, ws, settings);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.message.empty());
  EXPECT_EQ((x - model.rest).norm(), 0.0);
}

TEST(ExactPins, DerivativesCheckOnTheConstraintSet) {
  Scene scene = bar(12, 3, PinMode::exact);
  scene.control << 0.0, 0.0, -0.02, 0.01, 0.0, 0.1;
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, scene.control);
  Eigen::VectorXd x = model.rest;
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 1e-3 * std::sin(7.0 * i);
  energy.place_pinned(x);
  const auto checks = check_derivatives(energy, x);
  for (const auto& c : checks) {
    EXPECT_NE(c.term, "pins");
    EXPECT_TRUE(c.passed) << c.term << ": gradient " << c.gradient_rel_error << ", Hessian " << c.hessian_rel_error;
  }
  // Pinned rows: zero gradient, decoupled Hessian with μ on the diagonal.
  Eigen::VectorXd g;
  energy.gradient(x, g);
  Eigen::SparseMatrix<double> H = layout.matrix;
  energy.hessian(x, H);
  const Eigen::MatrixXd dense = Eigen::MatrixXd(H).selfadjointView<Eigen::Lower>();
  for (const Pin& pin : model.pins)
    for (int d = 0; d < 2; ++d) {
      const int i = 2 * pin.node + d;
      EXPECT_EQ(g[i], 0.0);
      EXPECT_EQ(dense(i, i), model.material.mu());
      EXPECT_EQ(dense.row(i).cwiseAbs().sum(), model.material.mu());
    }
}

TEST(ExactPins, DynamicsCarriesThePinsWithTheHandles) {
  Scene scene = bar(30, 4, PinMode::exact);
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  DynamicsState state = rest_state(model);
  Eigen::VectorXd u = scene.control;
  for (int k = 1; k <= 5; ++k) {
    u[1] = 0.01 * k; // the left handle rises
    const NewtonReport r = step_implicit_euler(model, u, scene.timestep, state, ws);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_EQ(pin_gap(model, state.x, pin_anchors(model, u)), 0.0);
  }
  // The pinned nodes move with the handle: v = Δp′ / h = (0, 1) on the left handle's nodes.
  for (const Pin& pin : model.pins)
    EXPECT_NEAR((node(state.v, pin.node) - Eigen::Vector2d(0.0, pin.handle == 0 ? 1.0 : 0.0)).norm(), 0.0, 1e-9);
}

TEST(ExactPins, IkGradientPathsAgreeWithFiniteDifferences) {
  Scene scene = bar(30, 4, PinMode::exact);
  scene.control << 0.01, 0.0, -0.04, 0.02, 0.15, 0.3; // both handles moved and turned
  const Model model = build_model(scene);
  IkTargets goal;
  goal.features = scene.features;
  goal.targets = {Eigen::Vector2d(0.25, 0.55), Eigen::Vector2d(0.75, 0.45)};
  RegularizerSettings reg;
  reg.kind = RegularizerKind::rigidity;
  StaticsWorkspace ws(model);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(model, scene.control, model.rest, ws, newton);
  ASSERT_TRUE(eq.ok) << eq.message;
  for (double weight : {0.0, 1.0}) {
    const GradientContext ctx{model, goal, reg, weight, eq, ws, newton};
    const Eigen::VectorXd fd = objective_gradient_u(ctx, GradientPath::fd_objective);
    ASSERT_GT(fd.norm(), 1e-3);
    for (GradientPath p : {GradientPath::fd_pieces, GradientPath::analytic_dOdx, GradientPath::analytic,
                           GradientPath::adjoint}) {
      ASSERT_TRUE(gradient_path_supported(model, p));
      EXPECT_LT((objective_gradient_u(ctx, p) - fd).norm(), 1e-6 * fd.norm()) << to_string(p) << " w = " << weight;
    }
    // solve-dxdu differentiates the springs' forces in u, which exact pins do not have.
    EXPECT_FALSE(gradient_path_supported(model, GradientPath::solve_dxdu));
    try {
      (void)objective_gradient_u(ctx, GradientPath::solve_dxdu);
      ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(e.path, "/pin_mode");
    }
  }
  // dx*/du on the pinned dofs is ∂p′/∂u itself; elsewhere it matches central differences of x*(u).
  const GradientContext ctx{model, goal, reg, 0.0, eq, ws, newton};
  const Eigen::MatrixXd J = equilibrium_jacobian(ctx);
  const Eigen::MatrixXd dp = pin_anchors_jacobian(model, scene.control);
  for (size_t j = 0; j < model.pins.size(); ++j)
    EXPECT_LT((J.middleRows<2>(2 * model.pins[j].node) - dp.middleRows<2>(2 * j)).norm(), 1e-12);
  StaticsWorkspace scratch(model);
  NewtonSettings tight;
  tight.tolerance = 1e-13;
  for (int k = 0; k < model.num_controls(); ++k) {
    const double h = 1e-6;
    Eigen::VectorXd up = scene.control, um = scene.control;
    up[k] += h;
    um[k] -= h;
    Eigen::VectorXd xp = eq.x, xm = eq.x;
    ASSERT_TRUE(solve_statics(model, up, xp, scratch, tight).converged);
    ASSERT_TRUE(solve_statics(model, um, xm, scratch, tight).converged);
    const Eigen::VectorXd column = (xp - xm) / (2 * h);
    EXPECT_LT((J.col(k) - column).norm(), 1e-6 * std::max(column.norm(), 1.0)) << "control " << k;
  }
}

TEST(ExactPins, GaussNewtonReachesTargets) {
  const Scene scene = bar(30, 4, PinMode::exact);
  const Model model = build_model(scene);
  IkTargets goal;
  goal.features = scene.features;
  goal.targets = {Eigen::Vector2d(0.2, 0.55), Eigen::Vector2d(0.8, 0.5)};
  IkSettings s;
  s.method = IkMethod::gauss_newton;
  s.gradient = GradientPath::adjoint;
  const IkResult r = solve_ik(model, goal, s, scene.control, model.rest);
  EXPECT_TRUE(r.reachable) << r.message;
  EXPECT_LT(r.max_feature_error, 1e-6);
}
