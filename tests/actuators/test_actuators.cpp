// Actuators: the control layout, cable and cavity energies against their definitions, every
// derivative (∇E, ∇²E, ∂(∇E)/∂u) against finite differences, every gradient path on scenes with
// handles, cables and cavities (penalty and exact pins), IK within bounds, and the scene format.

#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/ik/ik.hpp"

#include "test_util.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <limits>

using namespace softmanip;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Feature node_point(int i) { return Feature{{i, i, i}, {1.0, 0.0, 0.0}}; }

/// The default bar (30 × 3 nodes, x ∈ [0, 1], y ∈ [0.45, 0.55]) with its left handle fixed, its
/// right handle movable, a cable along the lower side (node points, one barycentric point, a pull
/// point) and a cavity around an interior patch; the nodes of column c, row r are 3c + r.
Scene actuated_bar(PinMode mode = PinMode::penalty) {
  Scene s = default_scene();
  s.pin_mode = mode;
  s.handles[0].fixed = true;
  Cable c;
  c.has_pull = true;
  c.pull = Eigen::Vector2d(-0.1, 0.46);
  c.points = {node_point(3 * 2), node_point(3 * 10), Feature{{3 * 15, 3 * 16, 3 * 16 + 1}, {0.5, 0.3, 0.2}},
              node_point(3 * 27)};
  c.tension_range = {0.0, 8.0};
  s.actuators.push_back(c);
  Cavity v;
  v.nodes = {3 * 18 + 1, 3 * 19 + 1, 3 * 20 + 1, 3 * 20 + 2, 3 * 19 + 2, 3 * 18 + 2}; // counter-clockwise
  v.pressure_range = {-50.0, 200.0};
  s.actuators.push_back(v);
  // u = [t_x, t_y, θ of the right handle, tension, pressure]
  s.control = Eigen::VectorXd(5);
  s.control << 0.02, -0.03, 0.2, 3.0, 40.0;
  validate_scene(s);
  return s;
}

double cable_length(const Cable& c, const Eigen::VectorXd& x) {
  double L = c.has_pull ? (c.points[0].position(x) - c.pull).norm() : 0.0;
  for (size_t k = 0; k + 1 < c.points.size(); ++k) L += (c.points[k + 1].position(x) - c.points[k].position(x)).norm();
  return L;
}

} // namespace

TEST(ControlLayout, OrdersTranslationsAnglesTensionsPressures) {
  Scene s = actuated_bar();
  s.handles[0].fixed = false;
  s.control = Eigen::VectorXd::Zero(make_control_layout(s).size());
  const ControlLayout L = make_control_layout(s);
  ASSERT_EQ(L.size(), 8);
  EXPECT_EQ(L.handles[0].translation, 0);
  EXPECT_EQ(L.handles[1].translation, 2);
  EXPECT_EQ(L.handles[0].angle, 4);
  EXPECT_EQ(L.handles[1].angle, 5);
  ASSERT_EQ(L.actuators.size(), 2u);
  EXPECT_EQ(L.actuators[0], std::vector<int>{6});
  EXPECT_EQ(L.actuators[1], std::vector<int>{7});
  EXPECT_EQ(L.specs[6].name, "cable 0 tension");
  EXPECT_EQ(L.lower[6], 0.0);
  EXPECT_EQ(L.upper[6], 8.0);
  EXPECT_EQ(L.lower[0], -kInf);
}

TEST(ControlLayout, FixedHandleOwnsNoControlsAndHoldsItsNodesAtRest) {
  const Scene s = actuated_bar();
  const Model m = build_model(s);
  EXPECT_EQ(m.num_controls(), 5);
  EXPECT_FALSE(m.controls.handles[0].movable());
  const Eigen::VectorXd p = pin_anchors(m, s.control);
  for (size_t j = 0; j < m.pins.size(); ++j)
    if (m.pins[j].handle == 0) {
      EXPECT_EQ((p.segment<2>(2 * j) - node(m.rest, m.pins[j].node)).norm(), 0.0);
    }
  // Statics with exact pins keeps them exactly there while the cable pulls.
  const Scene exact = actuated_bar(PinMode::exact);
  const Model me = build_model(exact);
  StaticsWorkspace ws(me);
  Eigen::VectorXd x = me.rest;
  const NewtonReport r = solve_statics(me, exact.control, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  for (int i : exact.handles[0].nodes) EXPECT_EQ((node(x, i) - node(me.rest, i)).norm(), 0.0);
}

TEST(Actuators, EnergiesMatchTheirDefinitions) {
  const Scene s = actuated_bar();
  const Model m = build_model(s);
  const HessianLayout layout = make_hessian_layout(m);
  const Eigen::VectorXd x = test::perturbed(m.rest, 0.004);
  const double E = Energy(m, layout, s.control, nullptr, term_actuators).value(x);
  const double area = cavity_area((*s.actuators_of<Cavity>()[0]), x);
  EXPECT_GT(cavity_area((*s.actuators_of<Cavity>()[0]), m.rest), 0.0);
  const double expected = s.control[3] * cable_length((*s.actuators_of<Cable>()[0]), x) - s.control[4] * area;
  EXPECT_NEAR(E, expected, 1e-13 * std::abs(expected));
}

TEST(Actuators, CavityPressureInflatesWhateverTheLoopDirection) {
  Scene s = actuated_bar();
  std::erase_if(s.actuators, [](const ActuatorSpec& a) { return a.is<Cable>(); });
  s.control = Eigen::VectorXd(4);
  s.control << 0, 0, 0, 100.0;
  s.gravity.setZero();
  Scene reversed = s;
  std::reverse(reversed.actuators[0].as<Cavity>().nodes.begin(), reversed.actuators[0].as<Cavity>().nodes.end());
  for (const Scene* sc : {&s, &reversed}) {
    const Model m = build_model(*sc);
    StaticsWorkspace ws(m);
    Eigen::VectorXd x = m.rest;
    ASSERT_TRUE(solve_statics(m, sc->control, x, ws).converged);
    EXPECT_GT(std::abs(cavity_area((*sc->actuators_of<Cavity>()[0]), x)), 1.001 * std::abs(cavity_area((*sc->actuators_of<Cavity>()[0]), m.rest)));
  }
}

TEST(Actuators, CableTensionShortensTheCable) {
  Scene s = actuated_bar();
  s.gravity.setZero();
  s.control << 0, 0, 0, 5.0, 0.0;
  const Model m = build_model(s);
  StaticsWorkspace ws(m);
  Eigen::VectorXd x = m.rest;
  ASSERT_TRUE(solve_statics(m, s.control, x, ws).converged);
  EXPECT_LT(cable_length((*s.actuators_of<Cable>()[0]), x), cable_length((*s.actuators_of<Cable>()[0]), m.rest) - 1e-4);
}

class ActuatorDerivatives : public ::testing::TestWithParam<PinMode> {};

TEST_P(ActuatorDerivatives, GradientHessianAndControlJacobianMatchFiniteDifferences) {
  const Scene s = actuated_bar(GetParam());
  const Model m = build_model(s);
  const HessianLayout layout = make_hessian_layout(m);
  const Energy energy(m, layout, s.control);
  Eigen::VectorXd x = test::perturbed(m.rest, 0.004);
  energy.place_pinned(x);
  const std::vector<DerivativeCheck> checks = check_derivatives(energy, x);
  bool saw_actuators = false;
  for (const DerivativeCheck& c : checks) {
    EXPECT_TRUE(c.passed) << c.term << ": grad " << c.gradient_rel_error << " hess " << c.hessian_rel_error
                          << " d/du " << c.control_rel_error;
    if (c.term == "actuators") {
      saw_actuators = true;
      EXPECT_TRUE(c.control_checked);
      EXPECT_LT(c.control_rel_error, 1e-6);
      EXPECT_LT(c.hessian_rel_error, 1e-6);
    }
  }
  EXPECT_TRUE(saw_actuators);
}

TEST(ActuatorDerivatives, AWrongMixedDerivativeIsCaught) {
  // The check can fail: compare ∂(∇E)/∂u against differences taken at a wrong pressure.
  const Scene s = actuated_bar();
  const Model m = build_model(s);
  const HessianLayout layout = make_hessian_layout(m);
  const Eigen::VectorXd x = test::perturbed(m.rest, 0.004);
  const Eigen::MatrixXd D = Energy(m, layout, s.control, nullptr, term_actuators).gradient_control_jacobian(x);
  Eigen::VectorXd gp, gm, up = s.control, um = s.control;
  up[3] += 1e-6;
  um[3] -= 1e-6;
  Energy(m, layout, up, nullptr, term_actuators).gradient(x, gp);
  Energy(m, layout, um, nullptr, term_actuators).gradient(x, gm);
  const Eigen::VectorXd fd = (gp - gm) / 2e-6;
  EXPECT_LT((D.col(3) - fd).norm(), 1e-7 * fd.norm());
  EXPECT_GT((1.01 * D.col(3) - fd).norm(), 1e-3 * fd.norm());
}

INSTANTIATE_TEST_SUITE_P(PinModes, ActuatorDerivatives, ::testing::Values(PinMode::penalty, PinMode::exact));

class ActuatorGradientPaths : public ::testing::TestWithParam<PinMode> {};

TEST_P(ActuatorGradientPaths, EveryPathAgreesWithFiniteDifferencesOfTheObjective) {
  const Scene s = actuated_bar(GetParam());
  const Model m = build_model(s);
  IkTargets goal{s.features, s.targets};
  for (auto& t : goal.targets) t += Eigen::Vector2d(0.03, -0.06);
  StaticsWorkspace ws(m);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(m, s.control, m.rest, ws, newton);
  ASSERT_TRUE(eq.ok) << eq.message;
  const RegularizerSettings reg;
  const GradientContext ctx{m, goal, reg, 0.0, eq, ws, newton, 1e-6};
  const Eigen::VectorXd ref = objective_gradient_u(ctx, GradientPath::fd_objective);
  ASSERT_GT(std::abs(ref[3]), 1e-8); // the tension and the pressure matter
  ASSERT_GT(std::abs(ref[4]), 1e-10);
  for (GradientPath p : {GradientPath::fd_pieces, GradientPath::analytic_dOdx, GradientPath::solve_dxdu,
                         GradientPath::analytic, GradientPath::adjoint}) {
    if (!gradient_path_supported(m, p)) continue;
    const Eigen::VectorXd g = objective_gradient_u(ctx, p);
    for (Eigen::Index k = 0; k < g.size(); ++k)
      EXPECT_NEAR(g[k], ref[k], 1e-4 * std::abs(ref[k]) + 1e-9 * ref.norm()) << to_string(p) << " control " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(PinModes, ActuatorGradientPaths, ::testing::Values(PinMode::penalty, PinMode::exact));

namespace {

/// The cable finger of scenes/: one control, the tension in [0, 30].
struct Finger {
  Scene scene = load_scene(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/cable-finger.json");
  Model model = build_model(scene);
  IkResult reach(const Eigen::Vector2d& target, IkMethod method) const {
    IkSettings settings;
    settings.method = method;
    settings.max_iterations = 400;
    return solve_ik(model, IkTargets{scene.features, {target}}, settings, scene.control, model.rest);
  }
};

} // namespace

class BoundedIk : public ::testing::TestWithParam<IkMethod> {};

TEST_P(BoundedIk, ATargetNeedingAPushingCableEndsAtZeroTension) {
  const Finger f;
  const IkResult r = f.reach({1.0, 0.4}, GetParam()); // above the straight finger: only a push gets there
  EXPECT_EQ(r.u[0], 0.0);
  ASSERT_EQ(r.active_bounds.size(), 1u);
  EXPECT_EQ(r.active_bounds[0].side, -1);
  EXPECT_FALSE(r.reachable);
}

TEST_P(BoundedIk, ATargetBeyondTheMaximumTensionEndsExactlyAtTheMaximum) {
  const Finger f;
  // Far along the tip's path, beyond where tension 30 takes it.
  const IkResult r = f.reach({0.3, -0.7}, GetParam());
  EXPECT_EQ(r.u[0], 30.0);
  ASSERT_EQ(r.active_bounds.size(), 1u);
  EXPECT_EQ(r.active_bounds[0].side, 1);
  EXPECT_EQ(r.active_bounds[0].value, 30.0);
}

INSTANTIATE_TEST_SUITE_P(Methods, BoundedIk, ::testing::Values(IkMethod::gauss_newton, IkMethod::lbfgs));

TEST(BoundedIk, GradientDescentKeepsTheTensionInItsRange) {
  // The course's gradient descent (steps from α = 1) is slow in tension units; it must still
  // never leave the range, and it stops at zero for a target only a push could reach.
  const Finger f;
  EXPECT_EQ(f.reach({1.0, 0.4}, IkMethod::gradient_descent).u[0], 0.0);
  const IkResult far = f.reach({0.3, -0.7}, IkMethod::gradient_descent);
  EXPECT_GT(far.u[0], 1.0);
  EXPECT_LE(far.u[0], 30.0);
}

TEST(BoundedIk, AReachableTargetIsReachedWithinTheBounds) {
  const Finger f;
  const IkResult r = f.reach(f.scene.targets[0], IkMethod::gauss_newton);
  EXPECT_TRUE(r.reachable) << r.message;
  EXPECT_NEAR(r.u[0], 15.0, 1e-4);
  EXPECT_TRUE(r.active_bounds.empty());
}

TEST(BoundedIk, PressuresOfThePneumaticActuatorStayInTheirRange) {
  const Scene s = load_scene(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/pneumatic-actuator.json");
  const Model m = build_model(s);
  for (IkMethod method : {IkMethod::gauss_newton, IkMethod::lbfgs}) {
    IkSettings settings;
    settings.method = method;
    const IkResult r = solve_ik(m, IkTargets{s.features, s.targets}, settings, s.control, m.rest);
    EXPECT_TRUE(r.reachable) << to_string(method) << ": " << r.message;
    for (Eigen::Index k = 0; k < r.u.size(); ++k) {
      EXPECT_GE(r.u[k], 0.0);
      EXPECT_LE(r.u[k], 400.0);
    }
  }
}

TEST(ActuatorScenes, ParseValidateAndRoundTrip) {
  const Scene s = actuated_bar();
  const Scene back = parse_scene(scene_to_json(s));
  ASSERT_EQ(back.actuators_of<Cable>().size(), 1u);
  ASSERT_EQ(back.actuators_of<Cavity>().size(), 1u);
  EXPECT_TRUE(back.handles[0].fixed);
  EXPECT_EQ((*back.actuators_of<Cable>()[0]).points.size(), 4u);
  EXPECT_TRUE((*back.actuators_of<Cable>()[0]).has_pull);
  EXPECT_EQ((*back.actuators_of<Cable>()[0]).tension_range.upper, 8.0);
  EXPECT_EQ((*back.actuators_of<Cavity>()[0]).nodes, (*s.actuators_of<Cavity>()[0]).nodes);
  EXPECT_EQ((*back.actuators_of<Cavity>()[0]).pressure_range.lower, -50.0);
  EXPECT_EQ(back.control, s.control);
  EXPECT_EQ(scene_to_json(back), scene_to_json(s));
}

TEST(ActuatorScenes, BadInputNamesItsPath) {
  const std::string bar = R"("mesh": {"bar": {"columns": 10, "rows": 3}}, )";
  const struct {
    std::string json, path, words;
  } cases[] = {
      {"{" + bar + R"("cables": [{"points": [{"node": 3}]}]})", "/cables/0/points", "at least 2 points"},
      {"{" + bar + R"("cables": [{"points": [{"node": 3}, {"node": 6}], "tension_range": [-1, 2]}]})",
       "/cables/0/tension_range", "not push"},
      {"{" + bar + R"("cables": [{"points": [{"node": 3}, {"node": 6}], "tension_range": [3, 2]}]})",
       "/cables/0/tension_range", "exceeds"},
      {"{" + bar + R"("cables": [{"points": [{"node": 3}, {"node": 3}]}]})", "/cables/0/points/1", "zero rest length"},
      {"{" + bar + R"("cavities": [{"nodes": [3, 6]}]})", "/cavities/0/nodes", "at least 3 nodes"},
      {"{" + bar + R"("cavities": [{"nodes": [3, 6, 9]}]})", "/cavities/0/nodes", "zero rest area"},
      {"{" + bar + R"("cavities": [{"nodes": [4, 7, 8, 4]}]})", "/cavities/0/nodes/3", "listed twice"},
      {"{" + bar + R"("handles": [{"nodes": [0, 1, 2], "fixed": true}, {"nodes": [2, 5]}]})", "/handles/1/nodes/0",
       "clamped and moved"},
      {"{" + bar + R"("handles": [{"nodes": [0], "fixed": true, "angle_range": [0, 1]}]})",
       "/handles/0/angle_range", "no controls"},
      {"{" + bar + R"("cables": [{"points": [{"node": 3}, {"node": 6}], "tension_range": [0, 2]}], "control": [6, 0, 0, 0, 0, 0, 3]})",
       "/control/6", "outside its range"},
  };
  for (const auto& c : cases) {
    try {
      parse_scene(c.json);
      ADD_FAILURE() << "accepted: " << c.json;
    } catch (const InputError& e) {
      EXPECT_EQ(e.path, c.path) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << e.what();
    }
  }
}

TEST(ActuatorScenes, DefaultControlStartsInsideTheBounds) {
  const Scene s = parse_scene(R"({"mesh": {"bar": {"columns": 10, "rows": 3}},
    "cables": [{"points": [{"node": 3}, {"node": 27}], "tension_range": [1.5, 4]}]})");
  ASSERT_EQ(s.control.size(), 7);
  EXPECT_EQ(s.control[6], 1.5);
}
