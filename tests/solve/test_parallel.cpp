// Parallel assembly gives bitwise the same numbers for any number of threads (value, gradient,
// Hessian, a whole statics solve and a dynamics step), and Newton with a reused factorization
// (conjugate gradients preconditioned by an older factor) converges to the same equilibrium and
// reports honestly what its factorization holds.

#include "softmanip/solve/dynamics.hpp"
#include "softmanip/solve/newton.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <vector>

using namespace softmanip;

namespace {

/// A 1 × 0.1 bar of columns × rows nodes, both end columns held, gravity: big enough (> 1024
/// triangles) for the parallel, colored assembly path.
Scene bar(int columns, int rows) {
  BarSpec b;
  b.columns = columns;
  b.rows = rows;
  return bar_scene(b);
}

/// Everything computed once with a given number of threads.
struct Results {
  double value = 0.0, inertia_value = 0.0;
  Eigen::VectorXd gradient, inertia_gradient, hessian_values, statics_x, reuse_x, dynamics_x;
  int statics_iterations = 0;
};

Results compute(const Model& model, const Eigen::VectorXd& u, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  tbb::task_arena arena(threads);
  Results out;
  arena.execute([&] {
    StaticsWorkspace ws(model);
    const Energy energy(model, ws.layout, u);
    // A deformed, non-symmetric state: rest plus a smooth bend and shear.
    Eigen::VectorXd x = model.rest;
    for (int i = 0; i < model.num_nodes; ++i) {
      const double X = model.rest[2 * i], Y = model.rest[2 * i + 1];
      x[2 * i] += 0.01 * std::sin(3 * X) * (Y - 0.5);
      x[2 * i + 1] += 0.02 * std::sin(3.14159 * X) + 0.003 * X * X;
    }
    out.value = energy.value(x);
    energy.gradient(x, out.gradient);
    energy.hessian(x, ws.hessian);
    out.hessian_values = Eigen::Map<const Eigen::VectorXd>(ws.hessian.valuePtr(), ws.hessian.nonZeros());
    const Inertia inertia{model.rest, 0.01};
    const Energy with_inertia(model, ws.layout, u, &inertia);
    out.inertia_value = with_inertia.value(x);
    with_inertia.gradient(x, out.inertia_gradient);

    out.statics_x = model.rest;
    const NewtonReport r = solve_statics(model, u, out.statics_x, ws);
    EXPECT_TRUE(r.converged) << r.message;
    out.statics_iterations = r.iterations;
    // A warm start that reuses the held factorization (conjugate gradients).
    Eigen::VectorXd u2 = u;
    u2[2] = 0.02;
    out.reuse_x = out.statics_x;
    NewtonSettings reuse;
    reuse.factor_reuse = FactorReuse::always;
    EXPECT_TRUE(solve_statics(model, u2, out.reuse_x, ws, reuse).converged);

    DynamicsState st = rest_state(model);
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(step_implicit_euler(model, u, 0.01, st, ws).converged);
    out.dynamics_x = st.x;
  });
  return out;
}

bool bitwise_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}
bool bitwise_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

} // namespace

TEST(ParallelAssembly, ResultsAreBitwiseIdenticalForOneTwoAndFourThreads) {
  const Scene scene = bar(120, 12); // 2618 triangles
  const Model model = build_model(scene);
  ASSERT_GE(static_cast<int>(model.triangles.size()), kParallelAssemblyTriangles);
  const Results one = compute(model, scene.control, 1);
  ASSERT_GT(one.statics_iterations, 0);
  for (int threads : {2, 4}) {
    const Results many = compute(model, scene.control, threads);
    EXPECT_TRUE(bitwise_equal(one.value, many.value)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.inertia_value, many.inertia_value)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.gradient, many.gradient)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.inertia_gradient, many.inertia_gradient)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.hessian_values, many.hessian_values)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.statics_x, many.statics_x)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.reuse_x, many.reuse_x)) << threads << " threads";
    EXPECT_TRUE(bitwise_equal(one.dynamics_x, many.dynamics_x)) << threads << " threads";
  }
}

TEST(ParallelAssembly, ColoredHessianIsTheDerivativeOfTheColoredGradient) {
  // The colored Hessian and gradient are consistent with each other: H·v equals the central
  // difference of the gradient along v (the colored path must not drop or double an element).
  const Scene scene = bar(120, 12);
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  const Energy energy(model, ws.layout, scene.control);
  Eigen::VectorXd x = model.rest, v(model.num_dofs()), gp, gm;
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = std::sin(0.37 * i);
  energy.hessian(x, ws.hessian);
  const Eigen::VectorXd Hv = ws.hessian.selfadjointView<Eigen::Lower>() * v;
  const double eps = 1e-6;
  energy.gradient(x + eps * v, gp);
  energy.gradient(x - eps * v, gm);
  EXPECT_LT((Hv - (gp - gm) / (2 * eps)).norm(), 1e-6 * Hv.norm());
}

TEST(FactorReuse, WarmStartReusesTheFactorizationAndReachesTheSameEquilibrium) {
  const Scene scene = bar(120, 12);
  const Model model = build_model(scene);
  StaticsWorkspace fresh(model), reused(model);
  Eigen::VectorXd x1 = model.rest, x2 = model.rest;
  NewtonSettings never, always;
  never.factor_reuse = FactorReuse::never;
  always.factor_reuse = FactorReuse::always;
  ASSERT_TRUE(solve_statics(model, scene.control, x1, fresh, never).converged);
  ASSERT_TRUE(solve_statics(model, scene.control, x2, reused, always).converged);
  Eigen::VectorXd u = scene.control;
  u[2] = 0.03;
  const NewtonReport a = solve_statics(model, u, x1, fresh, never);
  const NewtonReport b = solve_statics(model, u, x2, reused, always);
  ASSERT_TRUE(a.converged) << a.message;
  ASSERT_TRUE(b.converged) << b.message;
  EXPECT_GT(b.reused_factorizations, 0);
  EXPECT_GT(b.linear_iterations, 0);
  EXPECT_LT(b.factorizations, a.factorizations);
  EXPECT_LT((x1 - x2).lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_EQ(a.factor_state, FactorState::last_iterate);
  // The factorization b holds is from the solve before: reported as such.
  if (b.factorizations == 0) {
    EXPECT_EQ(b.factor_state, FactorState::older);
  }
}

TEST(FactorReuse, FactorizeAtSolutionLeavesTheExactHessianOfTheResult) {
  const Scene scene = bar(120, 12);
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings s;
  s.factor_reuse = FactorReuse::always;
  s.factorize_at_solution = true;
  const NewtonReport r = solve_statics(model, scene.control, x, ws, s);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_EQ(r.factor_state, FactorState::solution);
  // One back-substitution with it solves H(x*) y = b to round-off.
  const Energy energy(model, ws.layout, scene.control);
  Eigen::SparseMatrix<double> H = ws.layout.matrix;
  energy.hessian(x, H);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(model.num_dofs());
  const Eigen::VectorXd y = ws.solver.solve(b);
  EXPECT_LT((H.selfadjointView<Eigen::Lower>() * y - b).norm(), 1e-9 * b.norm());
}

TEST(FactorReuse, AStaleFactorThatDoesNotConvergeFallsBackToAFreshFactorization) {
  // The rest state's factorization as preconditioner for a strongly pushed and twisted bar: exact
  // for the first iteration (at rest), useless later, where CG must give up within its budget (or
  // meet negative curvature) and Newton refactorize, still converging, as without reuse.
  const Scene scene = bar(120, 12);
  const Model model = build_model(scene);
  Eigen::VectorXd u = scene.control;
  u[0] = 0.2, u[2] = -0.2, u[4] = 1.0, u[5] = -1.0;
  NewtonSettings never, always;
  never.factor_reuse = FactorReuse::never;
  always.factor_reuse = FactorReuse::always;
  never.max_iterations = always.max_iterations = 200;
  StaticsWorkspace plain(model), ws(model);
  Eigen::VectorXd x_plain = model.rest, x = model.rest;
  const NewtonReport a = solve_statics(model, u, x_plain, plain, never);
  ASSERT_TRUE(a.converged) << a.message;
  const Energy rest_energy(model, ws.layout, scene.control);
  rest_energy.hessian(model.rest, ws.hessian);
  ASSERT_TRUE(ws.solver.factorize(ws.hessian));
  const NewtonReport r = solve_statics(model, u, x, ws, always);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.factorizations, 0) << "the stale factorization cannot carry the whole solve";
  const Energy energy(model, ws.layout, u);
  Eigen::VectorXd g;
  energy.gradient(x, g);
  { const ForceScale fs = energy.force_scale(x); EXPECT_LE(fs.residual(g), always.tolerance * fs.loads); }
  EXPECT_NEAR(r.energy, a.energy, 1e-8 * std::abs(a.energy)) << "the same buckled equilibrium";
}
