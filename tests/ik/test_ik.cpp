// Manipulation: every gradient path against finite differences of O(u), the Gauss–Newton
// Jacobian, the optimizers on reachable and unreachable targets, and the regularized vertical case.

#include "softmanip/ik/ik.hpp"

#include "ik/least_squares.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <numbers>

using namespace softmanip;

namespace {

Scene three_handle_scene() { return load_scene(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/three-handles.json"); }

const GradientPath kPaths[] = {GradientPath::fd_pieces, GradientPath::analytic_dOdx, GradientPath::solve_dxdu,
                               GradientPath::analytic, GradientPath::adjoint};

struct PathCase {
  const char* scene;
  RegularizerKind kind;
  double weight;
  unsigned seed;
};

void PrintTo(const PathCase& c, std::ostream* os) {
  *os << c.scene << "/" << to_string(c.kind) << "/w=" << c.weight << "/seed=" << c.seed;
}

class GradientPaths : public ::testing::TestWithParam<PathCase> {};

} // namespace

TEST_P(GradientPaths, AgreeWithFiniteDifferencesOfTheObjective) {
  const PathCase pc = GetParam();
  const Scene scene = std::string(pc.scene) == "default" ? default_scene() : three_handle_scene();
  const Model model = build_model(scene);
  IkTargets goal{scene.features, scene.targets};
  for (auto& t : goal.targets) t += Eigen::Vector2d(0.05, -0.08); // a non-trivial objective
  const Eigen::VectorXd u = test::random_control(model.num_handles(), pc.seed);
  StaticsWorkspace ws(model);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(model, u, model.rest, ws, newton);
  ASSERT_TRUE(eq.ok) << eq.message;
  RegularizerSettings reg;
  reg.kind = pc.kind;
  const GradientContext ctx{model, goal, reg, pc.weight, eq, ws, newton, 1e-6};
  const Eigen::VectorXd ref = objective_gradient_u(ctx, GradientPath::fd_objective);
  ASSERT_GT(ref.norm(), 1e-6);
  for (GradientPath p : kPaths) {
    const Eigen::VectorXd g = objective_gradient_u(ctx, p);
    EXPECT_LT((g - ref).norm(), 2e-5 * ref.norm()) << to_string(p) << "\n g   = " << g.transpose()
                                                   << "\n ref = " << ref.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, GradientPaths,
                         ::testing::Values(PathCase{"default", RegularizerKind::rigidity, 0.0, 1},
                                           PathCase{"default", RegularizerKind::rigidity, 0.0, 2},
                                           PathCase{"default", RegularizerKind::rigidity, 1.0, 3},
                                           PathCase{"default", RegularizerKind::elastic, 0.5, 4},
                                           PathCase{"three-handles", RegularizerKind::rigidity, 0.0, 5},
                                           PathCase{"three-handles", RegularizerKind::rigidity, 1.0, 6},
                                           PathCase{"three-handles", RegularizerKind::elastic, 0.5, 7}));

TEST(Sensitivity, EquilibriumHoldsTheFactorizationAtTheSolutionSoTheAdjointIsOneSolve) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  IkTargets goal{scene.features, scene.targets};
  for (auto& t : goal.targets) t += Eigen::Vector2d(0.05, -0.08);
  StaticsWorkspace ws(model);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(model, test::random_control(model.num_handles(), 11), model.rest, ws, newton);
  ASSERT_TRUE(eq.ok) << eq.message;
  EXPECT_TRUE(eq.factor_at_solution);
  // The held factorization is H(x*): solving H λ = b with it leaves a residual at round-off
  // against a freshly assembled H(x*).
  const Energy energy(model, ws.layout, eq.u);
  Eigen::SparseMatrix<double> H = ws.layout.matrix;
  energy.hessian(eq.x, H);
  RegularizerSettings reg;
  const GradientContext ctx{model, goal, reg, 0.0, eq, ws, newton, 1e-6};
  const Eigen::VectorXd b = objective_gradient_x(model, goal, reg, 0.0, eq.x);
  const Eigen::MatrixXd lambda = solve_with_hessian(ctx, b);
  const Eigen::VectorXd r = b - H.selfadjointView<Eigen::Lower>() * lambda.col(0);
  EXPECT_LT(r.norm(), 1e-10 * b.norm());
  const int before = ws.solver.numeric_factorizations();
  (void)objective_gradient_u(ctx, GradientPath::adjoint);
  (void)equilibrium_jacobian(ctx);
  EXPECT_EQ(ws.solver.numeric_factorizations(), before); // gradients never factorize

  Equilibrium failed = eq;
  failed.factor_at_solution = false;
  const GradientContext bad{model, goal, reg, 0.0, failed, ws, newton, 1e-6};
  EXPECT_THROW(solve_with_hessian(bad, b), std::logic_error);
}

TEST(Sensitivity, ForceControlJacobianMatchesFiniteDifferencesAndItsTransposeProduct) {
  const Scene scene = three_handle_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Eigen::VectorXd u = test::random_control(model.num_handles(), 9);
  const Eigen::VectorXd x = test::perturbed(model.rest, 0.003);
  const Eigen::MatrixXd G = force_control_jacobian(model, u);
  const double eps = 1e-6;
  Eigen::VectorXd gp, gm;
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    Eigen::VectorXd up = u, um = u;
    up[k] += eps;
    um[k] -= eps;
    Energy(model, layout, up).gradient(x, gp);
    Energy(model, layout, um).gradient(x, gm);
    const Eigen::VectorXd fd = -(gp - gm) / (2 * eps);
    EXPECT_LT((G.col(k) - fd).norm(), 1e-6 * G.norm()) << "control " << k;
  }
  const Eigen::VectorXd lambda = test::perturbed(Eigen::VectorXd::Zero(model.num_dofs()), 1.0, 4);
  EXPECT_LT((force_control_jacobian_transpose_times(model, u, lambda) - G.transpose() * lambda).norm(),
            1e-10 * G.norm() * lambda.norm());
}

TEST(RigidFit, RecoversARigidMotionExactly) {
  const Model model = build_model(default_scene());
  const Eigen::Matrix2d R = rotation(-1.1);
  const Eigen::Vector2d t(0.4, -0.3);
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) node(x, i) = R * node(model.rest, i) + t;
  const RigidFit fit = rigid_fit(model, x);
  EXPECT_NEAR(fit.angle, -1.1, 1e-12);
  EXPECT_LT((fit.translation - t).norm(), 1e-12);
  EXPECT_LT(fit.mean_square, 1e-24);
}

TEST(GaussNewton, LeastSquaresJacobianMatchesFiniteDifferencesOfTheResiduals) {
  const Scene scene = three_handle_scene();
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, scene.targets};
  RegularizerSettings reg; // rigidity
  const double w = 2.0;
  const Eigen::VectorXd u = test::random_control(model.num_handles(), 12);
  StaticsWorkspace ws(model), scratch(model);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(model, u, model.rest, ws, newton);
  ASSERT_TRUE(eq.ok);
  const GradientContext ctx{model, goal, reg, w, eq, ws, newton, 1e-6};
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  least_squares_system(model, goal, reg, w, eq.x, equilibrium_jacobian(ctx), r, J);
  EXPECT_NEAR(0.5 * r.squaredNorm(), objective_value(model, goal, reg, w, eq.x), 1e-14);
  NewtonSettings tight;
  tight.polish_iterations = 3;
  const double eps = 1e-6;
  Eigen::VectorXd rp, rm;
  Eigen::MatrixXd unused;
  const Eigen::MatrixXd D0 = Eigen::MatrixXd::Zero(model.num_dofs(), u.size());
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    Eigen::VectorXd up = u, um = u, xp = eq.x, xm = eq.x;
    up[k] += eps;
    um[k] -= eps;
    ASSERT_TRUE(solve_statics(model, up, xp, scratch, tight).converged);
    ASSERT_TRUE(solve_statics(model, um, xm, scratch, tight).converged);
    least_squares_system(model, goal, reg, w, xp, D0, rp, unused);
    least_squares_system(model, goal, reg, w, xm, D0, rm, unused);
    EXPECT_LT((J.col(k) - (rp - rm) / (2 * eps)).norm(), 1e-5 * J.norm()) << "control " << k;
  }
}

namespace {
// Targets that some control reaches exactly: the features' positions at a known u_true.
IkTargets reachable_targets(const Model& model, const Scene& scene, const Eigen::VectorXd& u_true) {
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  EXPECT_TRUE(solve_statics(model, u_true, x, ws).converged);
  IkTargets goal{scene.features, {}};
  for (const Feature& f : scene.features) goal.targets.push_back(f.position(x));
  return goal;
}
} // namespace

TEST(Optimizers, GaussNewtonReachesReachableTargetsInAHandfulOfIterationsGradientDescentNeedsMany) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  // Ends pulled slightly apart: the bar stays in tension on the way (pushing the ends together
  // leads first-order methods onto a buckling point where the equilibrium branch snaps).
  Eigen::VectorXd u_true(6);
  u_true << -0.05, 0.08, 0.03, 0.1, 0.2, -0.3;
  const IkTargets goal = reachable_targets(model, scene, u_true);
  IkSettings gn;
  const IkResult a = solve_ik(model, goal, gn, scene.control, model.rest);
  EXPECT_TRUE(a.converged) << a.message;
  EXPECT_TRUE(a.reachable);
  EXPECT_LT(a.objective, 1e-12);
  EXPECT_LE(a.iterations, 10);
  for (size_t k = 1; k < a.history.size(); ++k) EXPECT_LE(a.history[k].objective, a.history[k - 1].objective);
  IkSettings gd;
  gd.method = IkMethod::gradient_descent;
  gd.max_iterations = 2000;
  const IkResult b = solve_ik(model, goal, gd, scene.control, model.rest);
  EXPECT_TRUE(b.reachable) << b.message;
  EXPECT_GE(b.iterations, 10) << "gradient descent is not expected to be this fast";
  EXPECT_GT(b.iterations, 3 * a.iterations);
  IkSettings lb;
  lb.method = IkMethod::lbfgs;
  const IkResult c = solve_ik(model, goal, lb, scene.control, model.rest);
  EXPECT_TRUE(c.reachable) << c.message;
}

TEST(Optimizers, UnreachableTargetsEndAtTheBestFitWithoutFailure) {
  // One handle only: the bar hangs from its left end, and no rigid motion of the handle can pull
  // the two features 1.6 apart (they are 0.52 apart along the bar).
  Scene scene = default_scene();
  scene.handles.resize(1);
  scene.control = Eigen::VectorXd::Zero(3);
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, {Eigen::Vector2d(0.1, 0.5), Eigen::Vector2d(1.7, 0.5)}};
  for (IkMethod m : {IkMethod::gauss_newton, IkMethod::lbfgs}) {
    SCOPED_TRACE(to_string(m));
    IkSettings s;
    s.method = m;
    const IkResult r = solve_ik(model, goal, s, scene.control, model.rest);
    EXPECT_TRUE(r.converged) << r.message;
    EXPECT_FALSE(r.reachable);
    EXPECT_GT(r.objective, 0.1);
    EXPECT_TRUE(r.x.allFinite());
    EXPECT_NE(r.message.find("not reachable"), std::string::npos) << r.message;
    // Best fit: the bar held horizontally along the target line, features centered on the targets.
    const Eigen::Vector2d s0 = goal.features[0].position(r.x), s1 = goal.features[1].position(r.x);
    EXPECT_NEAR(s0.y(), 0.5, 0.02);
    EXPECT_NEAR(s1.y(), 0.5, 0.02);
    EXPECT_NEAR(0.5 * (s0.x() + s1.x()), 0.9, 0.02);
  }
}

TEST(Optimizers, StaticsFailuresRejectTrialsAndKeepTheStateConsistent) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, {Eigen::Vector2d(0.5, 0.75), Eigen::Vector2d(0.5, 0.25)}};
  NewtonSettings fragile;
  fragile.max_iterations = 4; // large control steps then fail statics and must be rejected
  IkSettings s;
  IkState st = ik_start(model, goal, s, scene.control, model.rest, fragile);
  int failed_trials = 0;
  for (int k = 0; k < 40 && !st.done; ++k) {
    const double before = st.objective;
    ik_iterate(model, goal, s, st, fragile);
    failed_trials += st.history.back().statics_solves - 1;
    ASSERT_TRUE(st.eq.ok);
    ASSERT_TRUE(st.eq.x.allFinite());
    EXPECT_LE(st.objective, before);
    // The state's equilibrium is what statics gives at its controls.
    Eigen::VectorXd x = st.eq.x;
    StaticsWorkspace check(model);
    ASSERT_TRUE(solve_statics(model, st.eq.u, x, check).converged);
    EXPECT_LT((x - st.eq.x).lpNorm<Eigen::Infinity>(), 1e-6);
  }
  EXPECT_GT(failed_trials, 0) << "the scenario should exercise rejected trials";
}

TEST(Regularizer, PlainObjectiveCrumplesTheBarOnVerticalTargets) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, {Eigen::Vector2d(0.5, 0.75), Eigen::Vector2d(0.5, 0.25)}};
  IkSettings gd;
  gd.method = IkMethod::gradient_descent;
  gd.max_iterations = 1000;
  const IkResult r = solve_ik(model, goal, gd, scene.control, model.rest);
  EXPECT_TRUE(r.reachable) << r.message;
  const double theta_L = r.u[4], theta_R = r.u[5];
  EXPECT_LT(std::abs(theta_L), 0.5) << "handles barely rotate";
  EXPECT_LT(std::abs(theta_R), 0.5);
  EXPECT_GT(std::sqrt(rigid_fit(model, r.x).mean_square), 0.04) << "the bar is crumpled";
}

TEST(Regularizer, VerticalTargetsEndAtTheQuarterTurnWithTheDefaultWeight) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, {Eigen::Vector2d(0.5, 0.75), Eigen::Vector2d(0.5, 0.25)}};
  for (IkMethod m : {IkMethod::gauss_newton, IkMethod::lbfgs}) {
    IkSettings s;
    s.method = m;
    s.regularizer.weight = kDefaultRegularizerWeight;
    const IkResult r = solve_ik(model, goal, s, scene.control, model.rest);
    SCOPED_TRACE(to_string(m));
    EXPECT_TRUE(r.converged) << r.message;
    EXPECT_LT(r.max_feature_error, 1e-4) << "targets reached within 1e-4 of the bar length";
    EXPECT_NEAR(r.u[4], -std::numbers::pi / 2, 0.05);
    EXPECT_NEAR(r.u[5], -std::numbers::pi / 2, 0.05);
    const RigidFit fit = rigid_fit(model, r.x);
    EXPECT_LT(std::sqrt(fit.mean_square), 0.015) << "close to a rigid motion of the rest shape";
    EXPECT_NEAR(fit.angle, -std::numbers::pi / 2, 0.02);
  }
}

TEST(Optimizers, RejectsTheElasticRegularizerForGaussNewton) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, scene.targets};
  IkSettings s;
  s.regularizer.kind = RegularizerKind::elastic;
  s.regularizer.weight = 1.0;
  EXPECT_THROW(solve_ik(model, goal, s, scene.control, model.rest), std::invalid_argument);
  s.method = IkMethod::lbfgs;
  EXPECT_NO_THROW(solve_ik(model, goal, s, scene.control, model.rest));
}
