// The compressible Mooney–Rivlin density in plane strain, "mooney-rivlin" (softmanip/energy/material.hpp).
// With C = FᵀF (2×2), J = det F and the invariants of the 3×3 tensor Ĉ = diag(C, 1),
// I1 = tr C + 1 and I2 = det C + tr C:
//
//   Ψ(F) = c10 (I1 − 3) + c01 (I2 − 3) − (2 c10 + 4 c01) ln J + κ/2 (ln J)²
//
// The ln J term makes F = I stress-free. With ∂tr C/∂F = 2F, ∂det C/∂F = 2J K and ∂ln J/∂F = K/J
// (K = J F⁻ᵀ the cofactor matrix, linear in F):
//
//   P        = 2(c10 + c01) F + β(J) K,            β(J) = 2 c01 J + (κ ln J − 2 c10 − 4 c01) / J
//   ∂²Ψ/∂F²  = 2(c10 + c01) I₄ + β(J) ∂vec(K)/∂vec(F) + β′(J) vec(K) vec(K)ᵀ,
//              β′(J) = 2 c01 + (κ (1 − ln J) + 2 c10 + 4 c01) / J²
//
// At small strain Ψ ≈ 2(c10 + c01) ε:ε + (κ/2 + 2 c01)(tr ε)², i.e. Lamé μ = 2(c10 + c01) and
// λ = κ + 4 c01 (docs/model.md). With c01 = 0 it is the neo-Hookean density with μ = 2 c10.
// The triangle kernel projects ∂²Ψ/∂F² onto the PSD cone when asked, as for every model.

#include "softmanip/energy/material.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>
#include <span>

namespace softmanip {

namespace {

class MooneyRivlin final : public MaterialModel {
public:
  // Values in parameter order (kParameters): c10, c01, κ.
  explicit MooneyRivlin(const Material& m) : c10_(m.values[0]), c01_(m.values[1]), kappa_(m.values[2]) {}

  double psi(const Eigen::Matrix2d& F) const override {
    const double J = F.determinant();
    const double lnJ = std::log(J);
    const double trC = F.squaredNorm();
    return c10_ * (trC - 2.0) + c01_ * (J * J + trC - 3.0) - (2.0 * c10_ + 4.0 * c01_) * lnJ +
           0.5 * kappa_ * lnJ * lnJ;
  }

  Eigen::Matrix2d stress(const Eigen::Matrix2d& F) const override {
    const double J = F.determinant();
    return 2.0 * (c10_ + c01_) * F + beta(J) * cofactor(F);
  }

  Eigen::Matrix4d stress_derivative(const Eigen::Matrix2d& F) const override {
    const double J = F.determinant();
    const Eigen::Matrix2d K = cofactor(F);
    const Eigen::Vector4d k(K(0, 0), K(1, 0), K(0, 1), K(1, 1));
    // ∂vec(K)/∂vec(F): K11 = F22, K21 = −F12, K12 = −F21, K22 = F11.
    Eigen::Matrix4d dK;
    dK << 0, 0, 0, 1, //
        0, 0, -1, 0,  //
        0, -1, 0, 0,  //
        1, 0, 0, 0;
    const double dbeta = 2.0 * c01_ + (kappa_ * (1.0 - std::log(J)) + 2.0 * c10_ + 4.0 * c01_) / (J * J);
    return 2.0 * (c10_ + c01_) * Eigen::Matrix4d::Identity() + beta(J) * dK + dbeta * k * k.transpose();
  }

  LameParameters small_strain() const override {
    const double v[] = {c10_, c01_, kappa_};
    return lame(v);
  }

  // Ψ is Ψ̂(diag(F, 1)) of the 3D density with Î1 = tr Ĉ, Î2 = ½((tr Ĉ)² − tr Ĉ²): at F̂_zz = 1,
  // ∂Î1/∂F̂_zz = 2, ∂Î2/∂F̂_zz = 2(Î1 − 1), ∂ln Ĵ/∂F̂_zz = 1, so P̂_zz = 2 c01 (tr C − 2) + κ ln J and
  // σ_zz = P̂_zz F̂_zz / J.
  double out_of_plane_stress(const Eigen::Matrix2d& F) const override {
    const double J = F.determinant();
    return (2.0 * c01_ * (F.squaredNorm() - 2.0) + kappa_ * std::log(J)) / J;
  }

  /// Lamé μ = 2(c10 + c01), λ = κ + 4 c01 of the values (c10, c01, κ).
  static LameParameters lame(std::span<const double> v) { return {2.0 * (v[0] + v[1]), v[2] + 4.0 * v[1]}; }

private:
  static Eigen::Matrix2d cofactor(const Eigen::Matrix2d& F) {
    Eigen::Matrix2d K;
    K << F(1, 1), -F(1, 0), -F(0, 1), F(0, 0);
    return K;
  }
  double beta(double J) const {
    return 2.0 * c01_ * J + (kappa_ * std::log(J) - 2.0 * c10_ - 4.0 * c01_) / J;
  }

  double c10_, c01_, kappa_;
};

constexpr MaterialParameter kParameters[] = {
    {"c10", "energy/area", 0.0, false, 384.0, "coefficient of I1 - 3 (small-strain shear modulus 2 (c10 + c01))"},
    {"c01", "energy/area", 0.0, true, 128.0, "coefficient of I2 - 3 (0: neo-Hookean with mu = 2 c10)"},
    {"kappa", "energy/area", 0.0, false, 1024.0, "coefficient of (ln J)^2 / 2 (small-strain Lame lambda - 4 c01)"},
};

} // namespace

const MaterialModelInfo& mooney_rivlin_material_info() {
  static const MaterialModelInfo info{
      "mooney-rivlin",
      "compressible Mooney-Rivlin (plane strain): c10 (I1 - 3) + c01 (I2 - 3) - (2 c10 + 4 c01) ln J + "
      "kappa/2 (ln J)^2",
      kParameters,
      &MooneyRivlin::lame,
      // (μ, λ) → values: c01 = min(μ/4, λ/8) (μ split evenly between c10 and c01 unless that would
      // leave κ = λ − 4 c01 below λ/2), c10 = μ/2 − c01, κ = λ − 4 c01 > 0.
      [](const LameParameters& l) {
        const double c01 = std::min(l.mu / 4.0, l.lambda / 8.0);
        return std::vector<double>{l.mu / 2.0 - c01, c01, l.lambda - 4.0 * c01};
      },
      [](const Material& m) -> std::shared_ptr<const MaterialModel> { return std::make_shared<MooneyRivlin>(m); }};
  return info;
}

} // namespace softmanip
