// Finite-difference checks of every derivative layer (density, triangle kernel, assembled terms)
// and the energy's physical invariants.

#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/material.hpp"

#include "energy/neo_hookean.hpp"
#include "energy/triangle.hpp"
#include "test_util.hpp"

#include <Eigen/Eigenvalues>
#include "energy/triangle_checks.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <random>

using namespace softmanip;

namespace {

Eigen::Matrix2d random_F(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-0.6, 0.6);
  for (;;) {
    Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
    for (int i = 0; i < 4; ++i) F.data()[i] += U(rng);
    if (F.determinant() > 0.2) return F;
  }
}

const Material kMat = Material::neo_hookean(1024.0, 1024.0);
const std::shared_ptr<const MaterialModel> kNH = make_material_model(kMat);

} // namespace

TEST(NeoHookean, TraceIdentityMatchesFrobeniusForm) {
  std::mt19937 rng(1);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    EXPECT_NEAR((F.transpose() * F - Eigen::Matrix2d::Identity()).trace(), F.squaredNorm() - 2.0, 1e-12);
  }
}

TEST(NeoHookean, StressMatchesFiniteDifferencesOfDensity) {
  std::mt19937 rng(2);
  const double eps = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix2d P = dpsi_neohookean_dF(F, kMat);
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix2d Fp = F, Fm = F;
      Fp.data()[i] += eps;
      Fm.data()[i] -= eps;
      const double fd = (psi_neohookean(Fp, kMat) - psi_neohookean(Fm, kMat)) / (2 * eps);
      EXPECT_NEAR(P.data()[i], fd, 1e-6 * std::max(1.0, std::abs(fd)));
    }
  }
}

TEST(NeoHookean, TangentMatchesFiniteDifferencesOfStress) {
  std::mt19937 rng(3);
  const double eps = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix4d Hpsi = d2psi_neohookean_dF2(F, kMat);
    EXPECT_LT((Hpsi - Hpsi.transpose()).norm(), 1e-9 * Hpsi.norm());
    for (int j = 0; j < 4; ++j) {
      Eigen::Matrix2d Fp = F, Fm = F;
      Fp.data()[j] += eps;
      Fm.data()[j] -= eps;
      const Eigen::Matrix2d fd = (dpsi_neohookean_dF(Fp, kMat) - dpsi_neohookean_dF(Fm, kMat)) / (2 * eps);
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(Hpsi(i, j), fd.data()[i], 1e-5 * std::max(1.0, Hpsi.norm()));
    }
  }
}

TEST(NeoHookean, InvertedOrDegenerateIsInfiniteNeverNaN) {
  Eigen::Matrix2d F;
  F << -1, 0, 0, 1;  // reflection, J = −1
  EXPECT_EQ(psi_neohookean(F, kMat), std::numeric_limits<double>::infinity());
  F << 1, 2, 0.5, 1; // J = 0
  EXPECT_EQ(psi_neohookean(F, kMat), std::numeric_limits<double>::infinity());
  F.setZero();
  EXPECT_EQ(psi_neohookean(F, kMat), std::numeric_limits<double>::infinity());
}

TEST(NeoHookean, ZeroAtIdentityAndRotations) {
  for (double th : {0.0, 0.3, -1.2, 3.0}) {
    EXPECT_NEAR(psi_neohookean(rotation(th), kMat), 0.0, 1e-10);
    EXPECT_LT(dpsi_neohookean_dF(rotation(th), kMat).norm(), 1e-9);
  }
}

TEST(NeoHookean, ProjectionIsPSDAndKeepsPSDInputs) {
  std::mt19937 rng(4);
  int indefinite = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix4d A = d2psi_neohookean_dF2(F, kMat);
    const Eigen::Matrix4d P = project_psd(A);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(P).eigenvalues().minCoeff(), -1e-9 * A.norm());
    if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(A).eigenvalues().minCoeff() < 0) ++indefinite;
    else EXPECT_LT((P - A).norm(), 1e-12 * A.norm());
  }
  EXPECT_GT(indefinite, 0) << "the sample should contain compressed states with an indefinite tangent";
}

TEST(TriangleKernel, GradientAndHessianMatchFiniteDifferences) {
  test::expect_triangle_derivatives_match(*kNH, 5);
}

TEST(TriangleKernel, DeformationGradientMapReproducesF) {
  Eigen::Matrix2d Dm;
  Dm << 0.1, 0.03, -0.01, 0.08;
  const Eigen::Matrix2d Dm_inv = Dm.inverse();
  Vector6d q;
  q << 0.3, 0.1, 0.45, 0.12, 0.33, 0.2;
  const Eigen::Matrix2d F = deformation_gradient(q, Dm_inv);
  const Eigen::Vector4d vecF = deformation_gradient_map(Dm_inv) * q;
  EXPECT_LT((Eigen::Map<const Eigen::Vector4d>(F.data()) - vecF).norm(), 1e-14);
}

TEST(TriangleKernel, StructuredProductsEqualTheExplicitMap) {
  // The kernels use B = W ⊗ I₂ without forming B; the definitions are A Bᵀ vec P and A Bᵀ Ψ'' B.
  Eigen::Matrix2d Dm;
  Dm << 0.1, 0.03, -0.01, 0.08;
  const Eigen::Matrix2d Dm_inv = Dm.inverse();
  const double A = 0.5 * std::abs(Dm.determinant());
  Vector6d q;
  q << 0.3, 0.1, 0.45, 0.12, 0.33, 0.2;
  const Eigen::Matrix2d F = deformation_gradient(q, Dm_inv);
  const Matrix46d B = deformation_gradient_map(Dm_inv);
  const Eigen::Matrix2d P = dpsi_neohookean_dF(F, kMat);
  const Vector6d g_ref = A * B.transpose() * Eigen::Map<const Eigen::Vector4d>(P.data());
  const Matrix6d H_ref = A * B.transpose() * d2psi_neohookean_dF2(F, kMat) * B;
  EXPECT_LT((triangle_gradient(q, Dm_inv, A, *kNH) - g_ref).norm(), 1e-13 * g_ref.norm());
  EXPECT_LT((triangle_hessian(q, Dm_inv, A, *kNH, false) - H_ref).norm(), 1e-13 * H_ref.norm());
}

class AssembledTerms : public ::testing::TestWithParam<unsigned> {};

TEST_P(AssembledTerms, EveryTermPassesFiniteDifferenceChecksAtRandomStates) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const unsigned seed = GetParam();
  const Eigen::VectorXd u = test::random_control(model.num_handles(), seed);
  const Inertia inertia{test::perturbed(model.rest, 0.01, seed + 100), 0.01};
  const Energy energy(model, layout, u, &inertia);
  const Eigen::VectorXd x = test::perturbed(model.rest, 0.005, seed);
  ASSERT_TRUE(std::isfinite(energy.value(x)));
  const auto checks = check_derivatives(energy, x);
  ASSERT_EQ(checks.size(), 5u); // elastic, pins, external, inertia, total
  for (const auto& c : checks) {
    EXPECT_TRUE(c.passed) << c.term << ": grad rel " << c.gradient_rel_error << ", hess rel " << c.hessian_rel_error;
    EXPECT_LT(c.gradient_rel_error, 1e-6) << c.term;
    EXPECT_LT(c.hessian_rel_error, 1e-6) << c.term;
  }
}
INSTANTIATE_TEST_SUITE_P(Seeds, AssembledTerms, ::testing::Values(1u, 2u, 3u));

TEST(DerivativeCheck, HasTeethWhenTheDifferenceIsInaccurate) {
  // A coarse step makes the central difference of a nonlinear term wrong by O(ε²): the same check
  // that passes with ε = 1e-6 must then report failure, with the error in the report.
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy elastic(model, layout, scene.control, nullptr, term_elastic);
  const Eigen::VectorXd x = test::perturbed(model.rest, 0.005);
  DerivativeCheckSettings coarse;
  coarse.step = 2e-3;
  const auto fine = check_derivatives(elastic, x);
  const auto bad = check_derivatives(elastic, x, coarse);
  EXPECT_TRUE(fine.back().passed);
  EXPECT_FALSE(bad.back().passed);
  EXPECT_GT(bad.back().hessian_rel_error, coarse.tolerance);
}

namespace {

/// A material whose stress (or stress derivative) is off by a factor: a wrong model with a plausible
/// look, for checking that the derivative check catches a 1 % error.
class Miscalibrated : public MaterialModel {
public:
  Miscalibrated(std::shared_ptr<const MaterialModel> base, double stress_factor, double tangent_factor)
      : base_(std::move(base)), stress_factor_(stress_factor), tangent_factor_(tangent_factor) {}
  double psi(const Eigen::Matrix2d& F) const override { return base_->psi(F); }
  Eigen::Matrix2d stress(const Eigen::Matrix2d& F) const override { return stress_factor_ * base_->stress(F); }
  Eigen::Matrix4d stress_derivative(const Eigen::Matrix2d& F) const override {
    return tangent_factor_ * base_->stress_derivative(F);
  }
  LameParameters small_strain() const override { return base_->small_strain(); }

private:
  std::shared_ptr<const MaterialModel> base_;
  double stress_factor_, tangent_factor_;
};

/// Scenes on which a correct model used to fail the check: a soft body with stiff pins, a nearly
/// incompressible one (κ ≫ μ), very stiff pins, a very stiff and a very soft material.
std::vector<std::string> hard_scenes() {
  return {R"({"material": {"mu": 10}})", R"({"material": {"youngs_modulus": 3000, "poisson_ratio": 0.49}})",
          R"({"pin_stiffness": 1e10})", R"({"material": {"mu": 1e9, "kappa": 1e9}})",
          R"({"material": {"mu": 1e-3, "kappa": 1e-3}})", R"({"material": {"mu": 1, "kappa": 1e4}})"};
}

} // namespace

TEST(DerivativeCheck, CorrectModelsPassAtEveryScaleAndAOnePercentErrorFails) {
  for (const std::string& text : hard_scenes()) {
    const Scene scene = parse_scene(text);
    Model model = build_model(scene);
    const HessianLayout layout = make_hessian_layout(model);
    const Eigen::VectorXd perturbed = test::perturbed(model.rest, 0.005);
    const Eigen::VectorXd rest = model.rest;
    for (const Eigen::VectorXd* x : {&rest, &perturbed}) {
      const Energy energy(model, layout, scene.control);
      for (const auto& c : check_derivatives(energy, *x))
        EXPECT_TRUE(c.passed) << text << (x == &rest ? " at rest, " : " perturbed, ") << c.term
                              << ": grad rel " << c.gradient_rel_error << ", hess rel " << c.hessian_rel_error;
    }
    // 1 % too much stress (a wrong gradient), then 1 % too much tangent (a wrong Hessian): the
    // elastic term must fail at the perturbed state, whatever the stiffness of the pins.
    const std::shared_ptr<const MaterialModel> right = model.material_model;
    for (const auto& [stress, tangent] : {std::pair{1.01, 1.0}, std::pair{1.0, 1.01}}) {
      model.material_model = std::make_shared<Miscalibrated>(right, stress, tangent);
      const Energy energy(model, layout, scene.control);
      const auto checks = check_derivatives(energy, perturbed);
      ASSERT_EQ(checks.front().term, "elastic");
      EXPECT_FALSE(checks.front().passed) << text << ": stress x" << stress << ", tangent x" << tangent
                                          << ": grad rel " << checks.front().gradient_rel_error << ", hess rel "
                                          << checks.front().hessian_rel_error;
    }
    model.material_model = right;
  }
}

TEST(DerivativeCheck, StepScalesWithTheMesh) {
  // The same bar in millimetres and in kilometres: the automatic step follows the element size,
  // and both pass.
  for (double scale : {1e-3, 1e3}) {
    Scene scene = default_scene();
    scene.mesh.rest *= scale;
    for (Handle& h : scene.handles) h.center *= scale;
    const Model model = build_model(scene);
    const HessianLayout layout = make_hessian_layout(model);
    const Energy energy(model, layout, scene.control);
    const auto checks = check_derivatives(energy, test::perturbed(model.rest, 0.005 * scale));
    EXPECT_NEAR(checks.front().step, 1e-4 * model.element_size, 1e-18);
    for (const auto& c : checks)
      EXPECT_TRUE(c.passed) << "scale " << scale << ", " << c.term << ": grad rel " << c.gradient_rel_error
                            << ", hess rel " << c.hessian_rel_error;
  }
}

TEST(Energy, ZeroElasticEnergyAndForceAtRestAndUnderRigidMotion) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy elastic(model, layout, scene.control, nullptr, term_elastic);
  Eigen::VectorXd g;
  EXPECT_NEAR(elastic.value(model.rest), 0.0, 1e-10);
  elastic.gradient(model.rest, g);
  EXPECT_LT(g.lpNorm<Eigen::Infinity>(), 1e-9);
  // Rigid motion of the rest shape.
  const Eigen::Matrix2d R = rotation(0.8);
  const Eigen::Vector2d t(0.3, -0.2);
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) node(x, i) = R * node(model.rest, i) + t;
  EXPECT_NEAR(elastic.value(x), 0.0, 1e-9);
  elastic.gradient(x, g);
  EXPECT_LT(g.lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(Energy, InvariantUnderRigidMotionOfADeformedState) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy elastic(model, layout, scene.control, nullptr, term_elastic);
  const Eigen::VectorXd x = test::perturbed(model.rest, 0.004);
  const Eigen::Matrix2d R = rotation(-2.1);
  const Eigen::Vector2d t(1.5, 0.7);
  Eigen::VectorXd y = x;
  for (int i = 0; i < model.num_nodes; ++i) node(y, i) = R * node(x, i) + t;
  EXPECT_NEAR(elastic.value(y), elastic.value(x), 1e-9 * elastic.value(x));
  Eigen::VectorXd gx, gy;
  elastic.gradient(x, gx);
  elastic.gradient(y, gy);
  for (int i = 0; i < model.num_nodes; ++i)
    EXPECT_LT((node(gy, i) - R * node(gx, i)).norm(), 1e-8 * gx.norm()); // forces rotate with the body
}

TEST(Energy, InvertedTriangleGivesInfiniteTotalEnergy) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, scene.control);
  Eigen::VectorXd x = model.rest;
  const auto& t = model.triangles[10];
  node(x, t[0]) = 0.5 * (node(x, t[1]) + node(x, t[2])) + 0.01 * (node(x, t[1]) - node(x, t[2])).unitOrthogonal();
  // Moving the apex across the opposite edge flips orientation of that triangle.
  if (signed_area(x, t) > 0) node(x, t[0]) -= 0.02 * (node(x, t[1]) - node(x, t[2])).unitOrthogonal();
  ASSERT_LT(signed_area(x, t), 0);
  EXPECT_EQ(energy.value(x), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isinf(energy_densities(model, x)[10]));
}

TEST(Energy, PinAndExternalTermsHaveClosedForms) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  Eigen::VectorXd u = scene.control;
  u[0] = 0.1; // shift the left handle by 0.1 in x: each of its 3 pins stretches by 0.1 at rest
  const Energy pins(model, layout, u, nullptr, term_pins);
  EXPECT_NEAR(pins.value(model.rest), 3 * 0.5 * scene.pin_stiffness * 0.01, 1e-6);
  const Energy ext(model, layout, u, nullptr, term_external);
  // −Σ m_i g·x_i with total mass 0.1 (area 0.1, ρ = 1): for a uniform lift by d the energy rises by m g d.
  Eigen::VectorXd lifted = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) lifted[2 * i + 1] += 0.25;
  EXPECT_NEAR(ext.value(lifted) - ext.value(model.rest), 0.1 * 10.0 * 0.25, 1e-12);
}
