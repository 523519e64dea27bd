#include "energy/neo_hookean.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace softmanip {

namespace {
// Cofactor matrix C = J F⁻ᵀ = ∂J/∂F; in 2D it is linear in F, which keeps J > 0 checks cheap.
Eigen::Matrix2d cofactor(const Eigen::Matrix2d& F) {
  Eigen::Matrix2d C;
  C << F(1, 1), -F(1, 0), -F(0, 1), F(0, 0);
  return C;
}
} // namespace

double psi_neohookean(const Eigen::Matrix2d& F, double mu, double kappa) {
  const double J = F.determinant();
  if (!(J > 0.0)) return std::numeric_limits<double>::infinity();
  const double lnJ = std::log(J);
  // tr(FᵀF − I) = ‖F‖²_F − 2 for 2×2 F (docs/model.md).
  return 0.5 * mu * (F.squaredNorm() - 2.0) - mu * lnJ + 0.5 * kappa * lnJ * lnJ;
}

Eigen::Matrix2d dpsi_neohookean_dF(const Eigen::Matrix2d& F, double mu, double kappa) {
  const double J = F.determinant();
  const double lnJ = std::log(J);
  return mu * F + ((kappa * lnJ - mu) / J) * cofactor(F);
}

Eigen::Matrix4d d2psi_neohookean_dF2(const Eigen::Matrix2d& F, double mu, double kappa) {
  const double J = F.determinant();
  const double lnJ = std::log(J);
  const Eigen::Matrix2d C = cofactor(F);
  const Eigen::Vector4d c(C(0, 0), C(1, 0), C(0, 1), C(1, 1));
  // ∂vec(C)/∂vec(F): C11 = F22, C21 = −F12, C12 = −F21, C22 = F11.
  Eigen::Matrix4d dC;
  dC << 0, 0, 0, 1,  //
      0, 0, -1, 0,   //
      0, -1, 0, 0,   //
      1, 0, 0, 0;
  const double alpha = (kappa * (1.0 - lnJ) + mu) / (J * J);
  const double beta = (kappa * lnJ - mu) / J;
  return mu * Eigen::Matrix4d::Identity() + alpha * c * c.transpose() + beta * dC;
}

namespace {

class NeoHookean final : public MaterialModel {
public:
  // Values in parameter order (kParameters): μ, κ.
  explicit NeoHookean(const Material& m) : mu_(m.values[0]), kappa_(m.values[1]) {}
  double psi(const Eigen::Matrix2d& F) const override { return psi_neohookean(F, mu_, kappa_); }
  Eigen::Matrix2d stress(const Eigen::Matrix2d& F) const override { return dpsi_neohookean_dF(F, mu_, kappa_); }
  Eigen::Matrix4d stress_derivative(const Eigen::Matrix2d& F) const override {
    return d2psi_neohookean_dF2(F, mu_, kappa_);
  }
  LameParameters small_strain() const override { return {mu_, kappa_}; }
  // Ψ is Ψ̂(diag(F, 1)) of the 3D density Ψ̂ = μ/2 (tr(F̂ᵀF̂) − 3) − μ ln Ĵ + κ/2 (ln Ĵ)², whose
  // P̂ = μ F̂ + (κ ln J − μ) F̂⁻ᵀ has P̂_zz = κ ln J; σ_zz = P̂_zz F̂_zz / J.
  double out_of_plane_stress(const Eigen::Matrix2d& F) const override {
    const double J = F.determinant();
    return kappa_ * std::log(J) / J;
  }

private:
  double mu_, kappa_;
};

constexpr MaterialParameter kParameters[] = {
    {"mu", "energy/area", 0.0, false, 1024.0, "shear modulus (Lame mu at small strain)"},
    {"kappa", "energy/area", 0.0, false, 1024.0, "Lame lambda at small strain (not the bulk modulus lambda + mu)"},
};

} // namespace

const MaterialModelInfo& neo_hookean_material_info() {
  static const MaterialModelInfo info{
      "neo-hookean",
      "compressible neo-Hookean: mu/2 (|F|^2 - 2) - mu ln J + kappa/2 (ln J)^2",
      kParameters,
      // Ψ ≈ μ ε:ε + κ/2 (tr ε)² (docs/model.md §3): Lamé μ, λ = κ.
      [](std::span<const double> v) { return LameParameters{v[0], v[1]}; },
      [](const LameParameters& l) { return std::vector<double>{l.mu, l.lambda}; },
      [](const Material& m) -> std::shared_ptr<const MaterialModel> { return std::make_shared<NeoHookean>(m); }};
  return info;
}

} // namespace softmanip
