// The material interface and its registry, and the St. Venant–Kirchhoff density: finite-difference
// checks of every layer (density, triangle kernel, assembled energy), the small-strain moduli of
// both materials, the inversion policy, the scene's "model" key and a statics solve.

#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/material.hpp"
#include "softmanip/solve/newton.hpp"

#include "energy/neo_hookean.hpp"
#include "energy/stvk.hpp"
#include "energy/triangle.hpp"
#include "test_util.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include "energy/triangle_checks.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <limits>
#include <random>
#include <string>

using namespace softmanip;

namespace {

Eigen::Matrix2d random_F(std::mt19937& rng, double spread = 0.6) {
  std::uniform_real_distribution<double> U(-spread, spread);
  for (;;) {
    Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
    for (int i = 0; i < 4; ++i) F.data()[i] += U(rng);
    if (F.determinant() > 0.2) return F;
  }
}

Material material(const std::string& model, double mu = 1024.0, double kappa = 1024.0) {
  return Material{model, {mu, kappa}};
}

const Material kStvk = material("stvk", 700.0, 1900.0);

/// The linear-elastic tensor C_iJkL = μ(δ_ik δ_JL + δ_iL δ_kJ) + λ δ_iJ δ_kL over vec(F).
Eigen::Matrix4d linear_elastic_tensor(double mu, double lambda) {
  auto d = [](int a, int b) { return a == b ? 1.0 : 0.0; };
  Eigen::Matrix4d C;
  for (int i = 0; i < 2; ++i)
    for (int J = 0; J < 2; ++J)
      for (int k = 0; k < 2; ++k)
        for (int L = 0; L < 2; ++L)
          C(i + 2 * J, k + 2 * L) = mu * (d(i, k) * d(J, L) + d(i, L) * d(k, J)) + lambda * d(i, J) * d(k, L);
  return C;
}

Scene stvk_bar() {
  Scene s = default_scene();
  s.material.model = "stvk";
  return s;
}

} // namespace

// ---- the registry ------------------------------------------------------------------------------

TEST(MaterialRegistry, ListsNeoHookeanFirstAndStvk) {
  const auto models = material_models();
  ASSERT_GE(models.size(), 2u);
  EXPECT_STREQ(models[0].name, "neo-hookean");
  EXPECT_EQ(Material{}.model, "neo-hookean");
  ASSERT_NE(find_material_model("stvk"), nullptr);
  EXPECT_STREQ(find_material_model("stvk")->name, "stvk");
  EXPECT_EQ(find_material_model("StVK"), nullptr);
  // The names in registry order (a model registered later is appended).
  EXPECT_EQ(material_model_names().rfind("neo-hookean, stvk", 0), 0u) << material_model_names();
}

TEST(MaterialRegistry, UnknownModelIsAnInputErrorListingTheNames) {
  try {
    make_material_model(material("mooney"));
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/material/model");
    EXPECT_NE(std::string(e.what()).find("neo-hookean, stvk"), std::string::npos) << e.what();
  }
}

TEST(MaterialRegistry, ModelsWrapTheirFreeFunctions) {
  std::mt19937 rng(11);
  const Material nh_params = material("neo-hookean", 800.0, 1500.0);
  const auto nh = make_material_model(nh_params);
  const auto sv = make_material_model(kStvk);
  for (int k = 0; k < 10; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    EXPECT_EQ(nh->psi(F), psi_neohookean(F, nh_params));
    EXPECT_EQ(nh->stress(F), dpsi_neohookean_dF(F, nh_params));
    EXPECT_EQ(nh->stress_derivative(F), d2psi_neohookean_dF2(F, nh_params));
    EXPECT_EQ(sv->psi(F), psi_stvk(F, kStvk));
    EXPECT_EQ(sv->stress(F), dpsi_stvk_dF(F, kStvk));
    EXPECT_EQ(sv->stress_derivative(F), d2psi_stvk_dF2(F, kStvk));
  }
}

// ---- St. Venant–Kirchhoff density --------------------------------------------------------------

TEST(Stvk, DensityMatchesItsDefinition) {
  std::mt19937 rng(12);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix2d E = 0.5 * (F.transpose() * F - Eigen::Matrix2d::Identity());
    const double expected = kStvk.mu() * (E * E).trace() + 0.5 * kStvk.kappa() * E.trace() * E.trace();
    EXPECT_NEAR(psi_stvk(F, kStvk), expected, 1e-12 * std::max(1.0, expected));
    const Eigen::Matrix2d S = 2 * kStvk.mu() * E + kStvk.kappa() * E.trace() * Eigen::Matrix2d::Identity();
    EXPECT_LT((dpsi_stvk_dF(F, kStvk) - F * S).norm(), 1e-12 * std::max(1.0, S.norm()));
  }
}

TEST(Stvk, StressMatchesFiniteDifferencesOfDensity) {
  std::mt19937 rng(13);
  const double eps = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    ASSERT_GT(F.determinant(), 0.0);
    const Eigen::Matrix2d P = dpsi_stvk_dF(F, kStvk);
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix2d Fp = F, Fm = F;
      Fp.data()[i] += eps;
      Fm.data()[i] -= eps;
      const double fd = (psi_stvk(Fp, kStvk) - psi_stvk(Fm, kStvk)) / (2 * eps);
      EXPECT_NEAR(P.data()[i], fd, 1e-6 * std::max(1.0, std::abs(fd)));
    }
  }
}

TEST(Stvk, TangentMatchesFiniteDifferencesOfStressAndIsSymmetric) {
  std::mt19937 rng(14);
  const double eps = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix4d H = d2psi_stvk_dF2(F, kStvk);
    EXPECT_EQ(H, H.transpose()); // exactly: each term of the formula is symmetric
    for (int j = 0; j < 4; ++j) {
      Eigen::Matrix2d Fp = F, Fm = F;
      Fp.data()[j] += eps;
      Fm.data()[j] -= eps;
      const Eigen::Matrix2d fd = (dpsi_stvk_dF(Fp, kStvk) - dpsi_stvk_dF(Fm, kStvk)) / (2 * eps);
      for (int i = 0; i < 4; ++i) EXPECT_NEAR(H(i, j), fd.data()[i], 1e-6 * std::max(1.0, H.norm()));
    }
  }
}

TEST(Stvk, ZeroAtIdentityAndRotations) {
  for (double th : {0.0, 0.3, -1.2, 3.0}) {
    EXPECT_NEAR(psi_stvk(rotation(th), kStvk), 0.0, 1e-9);
    EXPECT_LT(dpsi_stvk_dF(rotation(th), kStvk).norm(), 1e-9);
  }
}

TEST(Stvk, ProjectionIsPSDAndCompressionMakesTheTangentIndefinite) {
  std::mt19937 rng(15);
  int indefinite = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix4d A = d2psi_stvk_dF2(F, kStvk);
    const Eigen::Matrix4d P = project_psd(A);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(P).eigenvalues().minCoeff(), -1e-9 * A.norm());
    if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(A).eigenvalues().minCoeff() < 0) ++indefinite;
    else EXPECT_LT((P - A).norm(), 1e-12 * A.norm());
  }
  EXPECT_GT(indefinite, 0) << "the sample should contain compressed states with an indefinite tangent";
  // Uniform compression F = s I: vec(I)ᵀ (∂²Ψ/∂F²) vec(I) = 2(μ + κ)(3s² − 1) < 0 below s = 1/√3
  // (the energy of s ↦ Ψ(s I) is not convex there: StVK softens under strong compression).
  const Eigen::Matrix4d C = d2psi_stvk_dF2(0.5 * Eigen::Matrix2d::Identity(), kStvk);
  const Eigen::Vector4d vecI(1, 0, 0, 1);
  EXPECT_LT(vecI.dot(C * vecI), 0.0);
}

// ---- small-strain moduli -----------------------------------------------------------------------

TEST(Materials, BothLinearizeToTheSameHookeTensorWithLambdaEqualKappa) {
  for (const auto& [mu, kappa] : {std::pair{1024.0, 1024.0}, {700.0, 1900.0}, {3.0, 0.5}}) {
    const auto nh = make_material_model(material("neo-hookean", mu, kappa));
    const auto sv = make_material_model(material("stvk", mu, kappa));
    const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
    const Eigen::Matrix4d Cnh = nh->stress_derivative(I), Csv = sv->stress_derivative(I);
    const Eigen::Matrix4d C = linear_elastic_tensor(mu, kappa);
    EXPECT_LT((Cnh - Csv).norm(), 1e-12 * C.norm()) << "mu " << mu << " kappa " << kappa;
    EXPECT_LT((Cnh - C).norm(), 1e-12 * C.norm());
    EXPECT_LT((Csv - C).norm(), 1e-12 * C.norm());
    for (const auto& m : {nh, sv}) {
      EXPECT_EQ(m->small_strain().mu, mu);
      EXPECT_EQ(m->small_strain().lambda, kappa);
      EXPECT_EQ(m->stress(I).norm(), 0.0);
    }
  }
}

TEST(Materials, FromLameInvertsSmallStrain) {
  for (const MaterialModelInfo& info : material_models()) {
    const Material m = info.material(info.from_lame({300.0, 450.0}));
    EXPECT_EQ(m.model, info.name);
    const LameParameters l = info.make(m)->small_strain();
    EXPECT_DOUBLE_EQ(l.mu, 300.0) << info.name;
    EXPECT_DOUBLE_EQ(l.lambda, 450.0) << info.name;
  }
}

// ---- triangle kernel ---------------------------------------------------------------------------

TEST(StvkTriangle, GradientAndHessianMatchFiniteDifferences) {
  const auto mat = make_material_model(kStvk);
  test::expect_triangle_derivatives_match(*mat, 16);
}

TEST(StvkTriangle, InvertedOrDegenerateIsInfiniteByTheKernelsPolicy) {
  const auto mat = make_material_model(kStvk);
  Eigen::Matrix2d F;
  F << -1, 0, 0, 1; // a reflection: StVK's own formula gives Ψ = 0 there
  EXPECT_EQ(psi_stvk(F, kStvk), 0.0);
  EXPECT_EQ(element_density(F, *mat), std::numeric_limits<double>::infinity());
  F << 1, 2, 0.5, 1; // J = 0
  EXPECT_EQ(element_density(F, *mat), std::numeric_limits<double>::infinity());
  EXPECT_EQ(element_density(Eigen::Matrix2d::Zero(), *mat), std::numeric_limits<double>::infinity());
  F << std::nan(""), 0, 0, 1;
  EXPECT_EQ(element_density(F, *mat), std::numeric_limits<double>::infinity());
  // Through the element: the unit right triangle mirrored across the y axis.
  Eigen::Matrix2d Dm = Eigen::Matrix2d::Identity();
  Vector6d q;
  q << 0, 0, -1, 0, 0, 1;
  EXPECT_EQ(triangle_energy(q, Dm, 0.5, *mat), std::numeric_limits<double>::infinity());
}

// ---- assembled energy and the scene ------------------------------------------------------------

TEST(StvkEnergy, EveryTermPassesFiniteDifferenceChecks) {
  const Scene scene = stvk_bar();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Eigen::VectorXd u = test::random_control(model.num_handles(), 4);
  const Energy energy(model, layout, u); // the controls (the pins follow pin_anchors(model, u))
  const Eigen::VectorXd x = test::perturbed(model.rest, 0.005, 5);
  ASSERT_TRUE(std::isfinite(energy.value(x)));
  for (const auto& c : check_derivatives(energy, x))
    EXPECT_TRUE(c.passed) << c.term << ": grad rel " << c.gradient_rel_error << ", hess rel " << c.hessian_rel_error;
}

TEST(StvkEnergy, InvertedTriangleGivesInfiniteEnergyAndDensity) {
  const Scene scene = stvk_bar();
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, scene.control);
  Eigen::VectorXd x = model.rest;
  const auto& t = model.triangles[10];
  // Reflect the apex across the opposite edge: the triangle keeps its shape, mirrored.
  const Eigen::Vector2d b = node(x, t[1]), c = node(x, t[2]), n = (c - b).unitOrthogonal();
  node(x, t[0]) -= 2.0 * n.dot(node(x, t[0]) - b) * n;
  ASSERT_LT(signed_area(x, t), 0);
  EXPECT_EQ(energy.value(x), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isinf(energy_densities(model, x)[10]));
}

TEST(StvkScene, ModelRoundTripsThroughJson) {
  const Scene s = parse_scene(R"({"material": {"model": "stvk", "mu": 500, "kappa": 2000}})");
  EXPECT_EQ(s.material.model, "stvk");
  EXPECT_EQ(s.material.mu(), 500.0);
  EXPECT_EQ(s.material.kappa(), 2000.0);
  const std::string text = scene_to_json(s);
  EXPECT_NE(text.find("\"model\": \"stvk\""), std::string::npos) << text.substr(0, 200);
  const Scene t = parse_scene(text);
  EXPECT_EQ(t.material.model, "stvk");
  EXPECT_EQ(t.material.mu(), 500.0);
  EXPECT_EQ(t.material.kappa(), 2000.0);
  EXPECT_EQ(scene_to_json(t), text);
  EXPECT_EQ(parse_scene("{}").material.model, "neo-hookean");
  EXPECT_EQ(parse_scene(R"({"material": {"mu": 3}})").material.model, "neo-hookean");
}

TEST(StvkScene, YoungsModulusGivesTheModelsSmallStrainLameConstants) {
  const Scene s = parse_scene(R"({"material": {"model": "stvk", "youngs_modulus": 3000, "poisson_ratio": 0.3}})");
  EXPECT_EQ(s.material.model, "stvk");
  EXPECT_NEAR(s.material.mu(), 3000 / 2.6, 1e-12);           // E / (2(1+ν))
  EXPECT_NEAR(s.material.kappa(), 900 / (1.3 * 0.4), 1e-12); // λ = Eν / ((1+ν)(1−2ν))
}

TEST(StvkScene, UnknownModelIsAnErrorAtTheModelKey) {
  auto error_of = [](const std::string& text) -> InputError {
    try {
      parse_scene(text);
    } catch (const InputError& e) {
      return e;
    }
    ADD_FAILURE() << "no InputError for " << text;
    return InputError("", "");
  };
  const InputError close = error_of(R"({"material": {"model": "stkv"}})");
  EXPECT_EQ(close.path, "/material/model");
  const std::string what = close.what();
  EXPECT_NE(what.find("unknown material model 'stkv'"), std::string::npos) << what;
  EXPECT_NE(what.find("did you mean 'stvk'?"), std::string::npos) << what;
  EXPECT_NE(what.find("expected one of: neo-hookean, stvk"), std::string::npos) << what;
  const InputError far = error_of(R"({"material": {"model": "hypothetical-foam"}})");
  EXPECT_EQ(far.path, "/material/model");
  EXPECT_EQ(std::string(far.what()).find("did you mean"), std::string::npos) << far.what();
  EXPECT_NE(std::string(far.what()).find("expected one of: neo-hookean, stvk"), std::string::npos) << far.what();
  EXPECT_EQ(error_of(R"({"material": {"model": 3}})").path, "/material/model");
  // A scene built in code is checked by validate_scene.
  Scene s = default_scene();
  s.material.model = "linear";
  try {
    validate_scene(s);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/material/model");
  }
}

TEST(StvkStatics, BarUnderGravityConvergesCloseToNeoHookean) {
  // Small strains: the two materials have the same linearization, so the sag nearly agrees.
  Scene scene = stvk_bar();
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const NewtonReport r = solve_statics(model, scene.control, x, ws);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_LT(r.iterations, 30);

  scene.material.model = "neo-hookean";
  const Model nh_model = build_model(scene);
  StaticsWorkspace nh_ws(nh_model);
  Eigen::VectorXd y = nh_model.rest;
  ASSERT_TRUE(solve_statics(nh_model, scene.control, y, nh_ws).converged);
  const double sag_stvk = (x - model.rest).lpNorm<Eigen::Infinity>();
  const double sag_nh = (y - nh_model.rest).lpNorm<Eigen::Infinity>();
  EXPECT_GT(sag_stvk, 0.0);
  EXPECT_NEAR(sag_stvk, sag_nh, 0.05 * sag_nh);
  EXPECT_GT((x - y).norm(), 0.0); // but they are different materials

  // A handle move that stretches and bends the bar: still converges.
  Eigen::VectorXd u = scene.control;
  u[2] = 0.05;
  u[5] = 0.3;
  const NewtonReport r2 = solve_statics(model, u, x, ws);
  EXPECT_TRUE(r2.converged) << r2.message;
}
