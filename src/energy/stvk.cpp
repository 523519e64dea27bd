#include "energy/stvk.hpp"

#include <Eigen/LU>
#include <memory>

namespace softmanip {

namespace {
/// Green–Lagrange strain E = ½(FᵀF − I).
Eigen::Matrix2d green_strain(const Eigen::Matrix2d& F) {
  return 0.5 * (F.transpose() * F - Eigen::Matrix2d::Identity());
}

/// S = 2μ E + κ tr(E) I.
Eigen::Matrix2d second_piola(const Eigen::Matrix2d& E, double mu, double kappa) {
  return 2.0 * mu * E + (kappa * E.trace()) * Eigen::Matrix2d::Identity();
}
} // namespace

double psi_stvk(const Eigen::Matrix2d& F, double mu, double kappa) {
  const Eigen::Matrix2d E = green_strain(F);
  const double trE = E.trace();
  return mu * E.squaredNorm() + 0.5 * kappa * trE * trE; // tr(E²) = ‖E‖²_F (E symmetric)
}

Eigen::Matrix2d dpsi_stvk_dF(const Eigen::Matrix2d& F, double mu, double kappa) {
  return F * second_piola(green_strain(F), mu, kappa);
}

Eigen::Matrix4d d2psi_stvk_dF2(const Eigen::Matrix2d& F, double mu, double kappa) {
  const Eigen::Matrix2d S = second_piola(green_strain(F), mu, kappa);
  const Eigen::Matrix2d FFt = F * F.transpose();
  // Entry (r, c) = (i + 2J, k + 2L) is ∂P_iJ/∂F_kL. The formula is symmetric under (i, J) ↔ (k, L);
  // the upper triangle is copied from the lower one so that the result is symmetric to the bit.
  Eigen::Matrix4d H;
  for (int c = 0; c < 4; ++c)
    for (int r = c; r < 4; ++r) {
      const int i = r % 2, J = r / 2, k = c % 2, L = c / 2;
      double h = mu * F(i, L) * F(k, J) + kappa * F(i, J) * F(k, L);
      if (i == k) h += S(L, J);
      if (J == L) h += mu * FFt(i, k);
      H(r, c) = H(c, r) = h;
    }
  return H;
}

namespace {

class StVenantKirchhoff final : public MaterialModel {
public:
  // Values in parameter order (kParameters): μ, κ.
  explicit StVenantKirchhoff(const Material& m) : mu_(m.values[0]), kappa_(m.values[1]) {}
  double psi(const Eigen::Matrix2d& F) const override { return psi_stvk(F, mu_, kappa_); }
  Eigen::Matrix2d stress(const Eigen::Matrix2d& F) const override { return dpsi_stvk_dF(F, mu_, kappa_); }
  Eigen::Matrix4d stress_derivative(const Eigen::Matrix2d& F) const override { return d2psi_stvk_dF2(F, mu_, kappa_); }
  LameParameters small_strain() const override { return {mu_, kappa_}; }
  // Ψ is Ψ̂(diag(F, 1)) of the 3D StVK density (Ê_zz = 0, tr Ê = tr E), whose Ŝ_zz = κ tr E;
  // σ_zz = F̂_zz Ŝ_zz F̂_zz / J.
  double out_of_plane_stress(const Eigen::Matrix2d& F) const override {
    return kappa_ * green_strain(F).trace() / F.determinant();
  }

private:
  double mu_, kappa_;
};

constexpr MaterialParameter kParameters[] = {
    {"mu", "energy/area", 0.0, false, 1024.0, "shear modulus (Lame mu at small strain)"},
    {"kappa", "energy/area", 0.0, false, 1024.0, "Lame lambda at small strain (not the bulk modulus lambda + mu)"},
};

} // namespace

const MaterialModelInfo& stvk_material_info() {
  static const MaterialModelInfo info{
      "stvk",
      "St. Venant-Kirchhoff: mu tr(E^2) + kappa/2 (tr E)^2, E = (F^T F - I)/2",
      kParameters,
      // S ≈ 2μ ε + κ tr(ε) I at small strain: Lamé μ, λ = κ.
      [](std::span<const double> v) { return LameParameters{v[0], v[1]}; },
      [](const LameParameters& l) { return std::vector<double>{l.mu, l.lambda}; },
      [](const Material& m) -> std::shared_ptr<const MaterialModel> { return std::make_shared<StVenantKirchhoff>(m); }};
  return info;
}

} // namespace softmanip
