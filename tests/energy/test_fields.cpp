// Per-triangle output fields (softmanip/energy/fields.hpp): P against finite differences of Ψ for every
// material, σ symmetric and zero at rest, σ_zz against the derivative of each model's 3D density,
// closed-form hydrostatic and uniaxial states, the linear plane-strain fallback, and cell_fields
// on a deformed mesh against the triangle kernels.

#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/fields.hpp"
#include "softmanip/energy/material.hpp"
#include "softmanip/core/model.hpp"

#include "energy/triangle.hpp"
#include "test_util.hpp"

#include <Eigen/LU>
#include <gtest/gtest.h>
#include <cmath>
#include <random>
#include <string>

using namespace softmanip;

namespace {

Material material(const std::string& model, double mu, double kappa) {
  return Material{model, {mu, kappa}};
}

Eigen::Matrix2d random_F(std::mt19937& rng, double spread = 0.5) {
  std::uniform_real_distribution<double> U(-spread, spread);
  for (;;) {
    Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
    for (int i = 0; i < 4; ++i) F.data()[i] += U(rng);
    if (F.determinant() > 0.3) return F;
  }
}

/// The 3D densities whose plane-strain restrictions are the registered 2D models, written out
/// here independently of the library (F̂ a 3×3 deformation gradient).
double psi3_neohookean(const Eigen::Matrix3d& F, double mu, double kappa) {
  const double lnJ = std::log(F.determinant());
  return 0.5 * mu * (F.squaredNorm() - 3.0) - mu * lnJ + 0.5 * kappa * lnJ * lnJ;
}
double psi3_stvk(const Eigen::Matrix3d& F, double mu, double kappa) {
  const Eigen::Matrix3d E = 0.5 * (F.transpose() * F - Eigen::Matrix3d::Identity());
  return mu * (E * E).trace() + 0.5 * kappa * E.trace() * E.trace();
}

Eigen::Matrix3d embed(const Eigen::Matrix2d& F, double Fzz = 1.0) {
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  G.topLeftCorner<2, 2>() = F;
  G(2, 2) = Fzz;
  return G;
}

struct Case {
  std::string model;
  double (*psi3)(const Eigen::Matrix3d&, double, double);
};
const Case kCases[] = {{"neo-hookean", psi3_neohookean}, {"stvk", psi3_stvk}};

/// The full 3D Cauchy stress of Ψ̂ at F̂ = diag(F, 1) by central differences: σ̂ = P̂ F̂ᵀ / J.
Eigen::Matrix3d fd_cauchy3(const Case& c, const Eigen::Matrix2d& F, double mu, double kappa) {
  const Eigen::Matrix3d G = embed(F);
  Eigen::Matrix3d P;
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Eigen::Matrix3d Gp = G, Gm = G;
      Gp(i, j) += h;
      Gm(i, j) -= h;
      P(i, j) = (c.psi3(Gp, mu, kappa) - c.psi3(Gm, mu, kappa)) / (2 * h);
    }
  return P * G.transpose() / G.determinant();
}

} // namespace

TEST(Fields, RestStateHasZeroStressUnitJAndZeroDensity) {
  for (const Case& c : kCases) {
    const auto mat = make_material_model(material(c.model, 700.0, 1900.0));
    const TriangleFields f = triangle_fields(Eigen::Matrix2d::Identity(), *mat);
    EXPECT_DOUBLE_EQ(f.J, 1.0) << c.model;
    EXPECT_NEAR(f.energy_density, 0.0, 1e-12) << c.model;
    EXPECT_LT(f.cauchy_stress.cwiseAbs().maxCoeff(), 1e-12) << c.model;
    EXPECT_NEAR(f.von_mises, 0.0, 1e-12) << c.model;
    // A rotation is stress-free too (frame indifference).
    const TriangleFields r = triangle_fields(rotation(0.8), *mat);
    EXPECT_LT(r.cauchy_stress.cwiseAbs().maxCoeff(), 1e-9) << c.model;
  }
}

TEST(Fields, CauchyStressMatchesTheFiniteDifferenceOfEachModels3DDensity) {
  // The whole 3×3 σ: the in-plane block checks P = ∂Ψ/∂F and σ = P Fᵀ / J; σ_zz checks that the
  // model's out_of_plane_stress is the derivative of its 3D density at F_zz = 1, and σ_xz = σ_yz = 0.
  std::mt19937 rng(11);
  const double mu = 700.0, kappa = 1900.0;
  for (const Case& c : kCases) {
    const auto mat = make_material_model(material(c.model, mu, kappa));
    for (int k = 0; k < 20; ++k) {
      const Eigen::Matrix2d F = random_F(rng);
      // The 2D density is the restriction of the 3D one.
      EXPECT_NEAR(mat->psi(F), c.psi3(embed(F), mu, kappa), 1e-9 * std::max(1.0, std::abs(mat->psi(F))));
      const TriangleFields f = triangle_fields(F, *mat);
      const Eigen::Matrix3d fd = fd_cauchy3(c, F, mu, kappa);
      const double scale = std::max(1.0, fd.norm());
      EXPECT_LT((f.cauchy_stress - fd).cwiseAbs().maxCoeff(), 1e-6 * scale) << c.model << "\n" << f.cauchy_stress
                                                                             << "\nfd:\n" << fd;
      EXPECT_EQ(f.cauchy_stress(0, 1), f.cauchy_stress(1, 0));
      EXPECT_EQ(f.cauchy_stress(0, 2), 0.0);
      EXPECT_EQ(f.cauchy_stress(1, 2), 0.0);
      EXPECT_DOUBLE_EQ(f.J, F.determinant());
      EXPECT_DOUBLE_EQ(f.energy_density, mat->psi(F));
      // P itself against central differences of Ψ (the interface the fields go through).
      const Eigen::Matrix2d P = mat->stress(F);
      for (int i = 0; i < 4; ++i) {
        Eigen::Matrix2d Fp = F, Fm = F;
        Fp.data()[i] += 1e-6;
        Fm.data()[i] -= 1e-6;
        EXPECT_NEAR(P.data()[i], (mat->psi(Fp) - mat->psi(Fm)) / 2e-6, 1e-6 * std::max(1.0, P.norm()));
      }
    }
  }
}

TEST(Fields, HydrostaticStretchHasTheClosedFormStress) {
  // F = s I: neo-Hookean σ_xx = σ_yy = μ (s² − 1)/J + κ ln J / J, σ_zz = κ ln J / J with J = s²;
  // von Mises = |σ_xx − σ_zz| = μ |s² − 1| / J.
  const double mu = 300.0, kappa = 2000.0;
  const auto nh = make_material_model(material("neo-hookean", mu, kappa));
  for (double s : {0.8, 1.1, 1.5}) {
    const double J = s * s, lnJ = std::log(J);
    const TriangleFields f = triangle_fields(s * Eigen::Matrix2d::Identity(), *nh);
    EXPECT_NEAR(f.cauchy_stress(0, 0), mu * (J - 1.0) / J + kappa * lnJ / J, 1e-9 * kappa);
    EXPECT_NEAR(f.cauchy_stress(1, 1), f.cauchy_stress(0, 0), 1e-9 * kappa);
    EXPECT_NEAR(f.cauchy_stress(0, 1), 0.0, 1e-9 * kappa);
    EXPECT_NEAR(f.cauchy_stress(2, 2), kappa * lnJ / J, 1e-9 * kappa);
    EXPECT_NEAR(f.von_mises, mu * std::abs(J - 1.0) / J, 1e-9 * kappa);
  }
  // StVK: S = (2μ + 2κ) e I with e = (s² − 1)/2; σ = s² S / J = S in plane, σ_zz = κ tr E / J = 2κ e / s².
  const auto stvk = make_material_model(material("stvk", mu, kappa));
  for (double s : {0.9, 1.2}) {
    const double e = 0.5 * (s * s - 1.0);
    const TriangleFields f = triangle_fields(s * Eigen::Matrix2d::Identity(), *stvk);
    EXPECT_NEAR(f.cauchy_stress(0, 0), (2 * mu + 2 * kappa) * e, 1e-9 * kappa);
    EXPECT_NEAR(f.cauchy_stress(2, 2), 2 * kappa * e / (s * s), 1e-9 * kappa);
  }
}

TEST(Fields, UniaxialStretchHasTheClosedFormStress) {
  // F = diag(λ, 1) (stretch along x, held along y and z): neo-Hookean
  // σ_xx = μ(λ² − 1)/λ + κ ln λ / λ, σ_yy = σ_zz = κ ln λ / λ, σ_vm = |σ_xx − σ_yy| = μ(λ² − 1)/λ.
  const double mu = 500.0, kappa = 1500.0;
  const auto nh = make_material_model(material("neo-hookean", mu, kappa));
  for (double l : {0.7, 1.05, 2.0}) {
    Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
    F(0, 0) = l;
    const TriangleFields f = triangle_fields(F, *nh);
    EXPECT_NEAR(f.cauchy_stress(0, 0), mu * (l * l - 1.0) / l + kappa * std::log(l) / l, 1e-9 * kappa);
    EXPECT_NEAR(f.cauchy_stress(1, 1), kappa * std::log(l) / l, 1e-9 * kappa);
    EXPECT_NEAR(f.cauchy_stress(2, 2), kappa * std::log(l) / l, 1e-9 * kappa);
    EXPECT_NEAR(f.von_mises, mu * std::abs(l * l - 1.0) / l, 1e-9 * kappa);
  }
}

TEST(Fields, VonMisesOfPureShearAndOfAHydrostaticStress) {
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  s(0, 1) = s(1, 0) = 2.0;
  EXPECT_NEAR(von_mises_stress(s), 2.0 * std::sqrt(3.0), 1e-14);
  EXPECT_NEAR(von_mises_stress(-7.0 * Eigen::Matrix3d::Identity()), 0.0, 1e-14);
  s.setZero();
  s(0, 0) = 5.0; // uniaxial stress: σ_vm = |σ|
  EXPECT_NEAR(von_mises_stress(s), 5.0, 1e-14);
}

namespace {
/// A model that only implements the required methods: linear elasticity in terms of F
/// (Ψ = μ ε:ε + λ/2 (tr ε)², ε = sym(F) − I), to exercise the default out_of_plane_stress.
class LinearOnly final : public MaterialModel {
public:
  LinearOnly(double mu, double lambda) : mu_(mu), lambda_(lambda) {}
  double psi(const Eigen::Matrix2d& F) const override {
    const Eigen::Matrix2d e = 0.5 * (F + F.transpose()) - Eigen::Matrix2d::Identity();
    return mu_ * e.squaredNorm() + 0.5 * lambda_ * e.trace() * e.trace();
  }
  Eigen::Matrix2d stress(const Eigen::Matrix2d& F) const override {
    const Eigen::Matrix2d e = 0.5 * (F + F.transpose()) - Eigen::Matrix2d::Identity();
    return 2 * mu_ * e + lambda_ * e.trace() * Eigen::Matrix2d::Identity();
  }
  Eigen::Matrix4d stress_derivative(const Eigen::Matrix2d&) const override { return Eigen::Matrix4d::Zero(); }
  LameParameters small_strain() const override { return {mu_, lambda_}; }

private:
  double mu_, lambda_;
};
} // namespace

TEST(Fields, DefaultOutOfPlaneStressIsTheLinearPlaneStrainRelation) {
  // Linear plane strain: σ_zz = λ tr ε, and σ_xx + σ_yy = 2(μ + λ) tr ε, so σ_zz = ν (σ_xx + σ_yy).
  const double mu = 400.0, lambda = 1200.0;
  const LinearOnly lin(mu, lambda);
  Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
  F(0, 0) += 1e-5;
  F(1, 1) -= 3e-6;
  F(0, 1) += 2e-6;
  F(1, 0) += 2e-6;
  const double tr = 1e-5 - 3e-6;
  EXPECT_NEAR(lin.out_of_plane_stress(F), lambda * tr, 1e-6 * lambda * std::abs(tr));
  // At small strain the default agrees with the exact 3D forms of the registered models.
  for (const Case& c : kCases) {
    const auto mat = make_material_model(material(c.model, mu, lambda));
    const double exact = mat->out_of_plane_stress(F);
    EXPECT_NEAR(mat->MaterialModel::out_of_plane_stress(F), exact, 1e-3 * std::abs(exact)) << c.model;
  }
}

TEST(Fields, CellFieldsOfADeformedBarMatchTheKernelsAndInvertedTrianglesAreFlagged) {
  Scene scene = default_scene();
  const Model model = build_model(scene);
  Eigen::VectorXd x = test::perturbed(model.rest, 0.004, 5);
  for (int i = 0; i < model.num_nodes; ++i) x[2 * i] *= 1.2; // stretch along x as well
  const CellFields c = cell_fields(model, x);
  ASSERT_EQ(c.size(), static_cast<int>(model.triangles.size()));
  const Eigen::VectorXd psi = energy_densities(model, x);
  for (int t = 0; t < c.size(); ++t) {
    EXPECT_DOUBLE_EQ(c.energy_density[t], psi[t]);
    EXPECT_NEAR(c.J[t], signed_area(x, model.triangles[static_cast<std::size_t>(t)]) / model.area[t], 1e-12);
    EXPECT_GT(c.von_mises[t], 0.0);
  }
  EXPECT_EQ(scalar_field(c, "sigma_xx")[3], c.cauchy_stress[3](0, 0));
  EXPECT_EQ(scalar_field(c, "sigma_zz")[3], c.cauchy_stress[3](2, 2));
  EXPECT_THROW(scalar_field(c, "sigma"), std::invalid_argument);
  // Fold triangle 0 over: its node c through the opposite edge.
  const auto& tri = model.triangles[0];
  const Eigen::Vector2d a = x.segment<2>(2 * tri[0]), b = x.segment<2>(2 * tri[1]);
  Eigen::Vector2d p = x.segment<2>(2 * tri[2]);
  const Eigen::Vector2d mid = 0.5 * (a + b);
  x.segment<2>(2 * tri[2]) = mid - (p - mid);
  const CellFields inv = cell_fields(model, x);
  EXPECT_LT(inv.J[0], 0.0);
  EXPECT_TRUE(std::isinf(inv.energy_density[0]));
  EXPECT_TRUE(std::isnan(inv.von_mises[0]));
  EXPECT_TRUE(std::isnan(inv.cauchy_stress[0](0, 0)));
}
