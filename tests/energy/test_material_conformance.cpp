// Conformance of every registered material model, with no per-model code: a model added to the
// registry (src/energy/material.cpp) is tested here by being registered. Each model is checked at
// its declared defaults and at a second set of values built from them:
//   - Ψ's gradient P and Hessian ∂P/∂F against central differences, and the triangle kernel's;
//   - stress-free rest (Ψ = 0, P = 0 at F = I and at rotations);
//   - frame indifference: Ψ(RF) = Ψ(F), P(RF) = R P(F);
//   - the small-strain limit: ∂P/∂F at I is the linear-elastic tensor of the declared Lamé
//     constants, the declared (E, ν) conversion round-trips, and σ_zz tends to ν (σ_xx + σ_yy);
//   - the scene JSON round trip of a scene with that material (body and region), built from the
//     declared parameter list, and the declared bounds refused at their JSON path;
//   - the IK gradient paths against finite differences of the objective on a small scene.

#include "softmanip/ik/ik.hpp"
#include "softmanip/energy/material.hpp"
#include "softmanip/core/model.hpp"

#include "energy/triangle.hpp"
#include "test_util.hpp"
#include "triangle_checks.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace softmanip;

namespace {

/// Every registered model, at its defaults (variant 0) and at other valid values (variant 1).
struct Case {
  std::string model;
  int variant;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.model << "/" << c.variant; }

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (const MaterialModelInfo& info : material_models())
    for (int v = 0; v < 2; ++v) cases.push_back({info.name, v});
  return cases;
}

/// Variant 1 scales each default by a different factor in [0.5, 2] (a zero default, allowed by an
/// inclusive bound, becomes a fraction of the first parameter), so that no two values coincide.
Material material_of(const Case& c) {
  Material m = Material::defaults(c.model);
  if (c.variant == 0) return m;
  const MaterialModelInfo& info = *m.info();
  for (std::size_t i = 0; i < m.values.size(); ++i) {
    const double factor = 0.5 + 1.5 * static_cast<double>((i * 7 + 3) % 5) / 4.0;
    m.values[i] = m.values[i] != 0.0 ? m.values[i] * factor : 0.3 * m.values[0];
    EXPECT_TRUE(info.parameters[i].accepts(m.values[i])) << info.parameters[i].name;
  }
  return m;
}

Eigen::Vector4d vec(const Eigen::Matrix2d& A) { return Eigen::Map<const Eigen::Vector4d>(A.data()); }

/// F near I with det F > 0: rotations and stretches up to ~30%.
Eigen::Matrix2d random_F(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-0.3, 0.3);
  Eigen::Matrix2d F;
  do {
    F << 1 + U(rng), U(rng), U(rng), 1 + U(rng);
  } while (F.determinant() < 0.4);
  return F;
}

class Conformance : public ::testing::TestWithParam<Case> {
protected:
  Material mat = material_of(GetParam());
  std::shared_ptr<const MaterialModel> model = make_material_model(mat);
  double scale = mat.stiffness_scale();
};

} // namespace

TEST_P(Conformance, GradientAndHessianMatchFiniteDifferencesOfPsi) {
  std::mt19937 rng(11);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix2d P = model->stress(F);
    const Eigen::Matrix4d H = model->stress_derivative(F);
    EXPECT_LT((H - H.transpose()).norm(), 1e-12 * H.norm());
    const double eps = 1e-6;
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix2d Fp = F, Fm = F;
      Fp.data()[i] += eps;
      Fm.data()[i] -= eps;
      const double fd = (model->psi(Fp) - model->psi(Fm)) / (2 * eps);
      EXPECT_NEAR(P.data()[i], fd, 1e-6 * scale) << "P entry " << i;
      const Eigen::Vector4d fdH = (vec(model->stress(Fp)) - vec(model->stress(Fm))) / (2 * eps);
      EXPECT_LT((H.col(i) - fdH).norm(), 1e-6 * H.norm()) << "column " << i;
    }
  }
}

TEST_P(Conformance, TriangleKernelMatchesFiniteDifferencesAndProjectsToPsd) {
  test::expect_triangle_derivatives_match(*model, 5);
}

TEST_P(Conformance, RestAndRigidRotationsAreStressFree) {
  for (const double th : {0.0, 0.4, -1.3, 2.9}) {
    const Eigen::Matrix2d R = rotation(th);
    EXPECT_NEAR(model->psi(R), 0.0, 1e-12 * scale) << th;
    EXPECT_LT(model->stress(R).norm(), 1e-12 * scale) << th;
    EXPECT_NEAR(model->out_of_plane_stress(R), 0.0, 1e-12 * scale) << th;
  }
}

TEST_P(Conformance, FrameIndifference) {
  std::mt19937 rng(12);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Matrix2d F = random_F(rng);
    const Eigen::Matrix2d R = rotation(0.7 * k - 5.0);
    EXPECT_NEAR(model->psi(R * F), model->psi(F), 1e-12 * scale);
    EXPECT_LT((model->stress(R * F) - R * model->stress(F)).norm(), 1e-11 * scale);
    EXPECT_NEAR(model->out_of_plane_stress(R * F), model->out_of_plane_stress(F), 1e-11 * scale);
  }
}

TEST_P(Conformance, SmallStrainLimitIsLinearElasticityWithTheDeclaredLameConstants) {
  const MaterialModelInfo& info = *mat.info();
  const LameParameters declared = info.small_strain(mat.values);
  const LameParameters own = model->small_strain();
  EXPECT_DOUBLE_EQ(own.mu, declared.mu);
  EXPECT_DOUBLE_EQ(own.lambda, declared.lambda);
  EXPECT_DOUBLE_EQ(mat.stiffness_scale(), declared.mu);
  EXPECT_DOUBLE_EQ(model->stiffness_scale(), declared.mu);
  ASSERT_GT(declared.mu, 0.0);
  // ∂P/∂F at I against P_lin(H) = μ (H + Hᵀ) + λ tr(H) I, for each unit H.
  const Eigen::Matrix4d C = model->stress_derivative(Eigen::Matrix2d::Identity());
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    H.data()[i] = 1.0;
    const Eigen::Matrix2d lin =
        declared.mu * (H + H.transpose()) + declared.lambda * H.trace() * Eigen::Matrix2d::Identity();
    EXPECT_LT((C * vec(H) - vec(lin)).norm(), 1e-10 * (declared.mu + declared.lambda)) << "unit " << i;
    // and the stress itself at a small strain
    const double t = 1e-7;
    const Eigen::Matrix2d P = model->stress(Eigen::Matrix2d::Identity() + t * H) / t;
    EXPECT_LT((P - lin).norm(), 1e-5 * (declared.mu + declared.lambda)) << "unit " << i;
  }
  // σ_zz → ν (σ_xx + σ_yy) with ν = λ / (2(λ + μ)), the linear plane-strain relation.
  Eigen::Matrix2d H;
  H << 0.7, 0.2, -0.1, -0.3;
  const double t = 1e-6;
  const Eigen::Matrix2d F = Eigen::Matrix2d::Identity() + t * H;
  const double linear = model->MaterialModel::out_of_plane_stress(F);
  EXPECT_NEAR(model->out_of_plane_stress(F), linear, 1e-4 * std::abs(linear) + 1e-12 * scale);
  // The declared (E, ν) relation: from_lame inverts small_strain, and material_from_youngs gives
  // the plane-strain Lamé constants of (E, ν).
  for (const auto& [E, nu] : {std::pair{3000.0, 0.3}, std::pair{50.0, 0.45}, std::pair{1e5, 0.1}}) {
    const Material m = material_from_youngs(info.name, E, nu);
    ASSERT_EQ(m.values.size(), info.parameters.size());
    for (std::size_t i = 0; i < m.values.size(); ++i)
      EXPECT_TRUE(info.parameters[i].accepts(m.values[i])) << info.parameters[i].name << " for E, nu " << E << ", " << nu;
    const LameParameters l = make_material_model(m)->small_strain();
    EXPECT_NEAR(l.mu, E / (2 * (1 + nu)), 1e-12 * E);
    EXPECT_NEAR(l.lambda, E * nu / ((1 + nu) * (1 - 2 * nu)), 1e-12 * E);
  }
}

TEST_P(Conformance, SceneJsonRoundTripFromTheDeclaredParameters) {
  const MaterialModelInfo& info = *mat.info();
  nlohmann::json material = {{"model", info.name}};
  for (std::size_t i = 0; i < info.parameters.size(); ++i) material[info.parameters[i].name] = mat.values[i];
  nlohmann::json region = material;
  region["box"] = {{0.0, 0.0}, {0.5, 1.0}};
  const nlohmann::json doc = {{"material", material}, {"materials", {region}}};
  const Scene s = parse_scene(doc.dump());
  EXPECT_EQ(s.material, mat);
  ASSERT_EQ(s.regions.size(), 1u);
  EXPECT_EQ(s.regions[0].material, mat);
  EXPECT_FALSE(s.regions[0].triangles.empty());
  const Scene t = parse_scene(scene_to_json(s));
  EXPECT_EQ(t.material, mat);
  ASSERT_EQ(t.regions.size(), 1u);
  EXPECT_EQ(t.regions[0].material, mat);
  EXPECT_EQ(t.regions[0].triangles, s.regions[0].triangles);
  // A missing parameter takes the declared default.
  for (const MaterialParameter& p : info.parameters) {
    nlohmann::json partial = material;
    partial.erase(p.name);
    EXPECT_EQ(parse_scene(nlohmann::json{{"material", partial}}.dump()).material.value(p.name), p.default_value);
  }
}

TEST_P(Conformance, DeclaredBoundsAreRefusedAtTheirJsonPath) {
  const MaterialModelInfo& info = *mat.info();
  for (const MaterialParameter& p : info.parameters) {
    const double bad = p.min_inclusive ? p.min - 1.0 : p.min;
    const nlohmann::json doc = {{"material", {{"model", info.name}, {p.name, bad}}}};
    try {
      parse_scene(doc.dump());
      ADD_FAILURE() << p.name << " = " << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.path, std::string("/material/") + p.name);
    }
    Scene s = default_scene();
    s.material = mat;
    s.material.set(p.name, bad);
    try {
      validate_scene(s);
      ADD_FAILURE() << p.name << " = " << bad << " validated";
    } catch (const InputError& e) {
      EXPECT_EQ(e.path, std::string("/material/") + p.name);
    }
  }
}

TEST_P(Conformance, IkGradientPathsAgreeWithFiniteDifferences) {
  const GradientPath paths[] = {GradientPath::fd_pieces, GradientPath::analytic_dOdx, GradientPath::solve_dxdu,
                                GradientPath::analytic, GradientPath::adjoint};
  for (const bool regions : {false, true}) {
    Scene scene = default_scene();
    if (regions) { // the model on half of the bar, neo-Hookean elsewhere
      scene.material = Material::neo_hookean(700.0, 1500.0);
      MaterialRegion r{mat, {}};
      for (int t = 0; t < scene.mesh.num_triangles(); t += 2) r.triangles.push_back(t);
      scene.regions.push_back(r);
    } else {
      scene.material = mat;
    }
    validate_scene(scene);
    const Model model = build_model(scene);
    IkTargets goal{scene.features, scene.targets};
    for (auto& t : goal.targets) t += Eigen::Vector2d(0.05, -0.08);
    const Eigen::VectorXd u = test::random_control(model.num_handles(), 7);
    StaticsWorkspace ws(model);
    const NewtonSettings newton;
    const Equilibrium eq = solve_equilibrium(model, u, model.rest, ws, newton);
    ASSERT_TRUE(eq.ok) << eq.message;
    RegularizerSettings reg;
    reg.kind = RegularizerKind::elastic;
    const GradientContext ctx{model, goal, reg, 0.5, eq, ws, newton, 1e-6};
    const Eigen::VectorXd ref = objective_gradient_u(ctx, GradientPath::fd_objective);
    ASSERT_GT(ref.norm(), 1e-6);
    for (GradientPath p : paths) {
      const Eigen::VectorXd g = objective_gradient_u(ctx, p);
      EXPECT_LT((g - ref).norm(), 2e-5 * ref.norm()) << to_string(p) << (regions ? " (regions)" : "");
    }
  }
}

INSTANTIATE_TEST_SUITE_P(EveryRegisteredModel, Conformance, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           std::string n = i.param.model + "_" + std::to_string(i.param.variant);
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });
