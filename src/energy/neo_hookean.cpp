#include "energy/neo_hookean.hpp"

#include <Eigen/Eigenvalues>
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

double psi_neohookean(const Eigen::Matrix2d& F, const Material& mat) {
  const double J = F.determinant();
  if (!(J > 0.0)) return std::numeric_limits<double>::infinity();
  const double lnJ = std::log(J);
  // tr(FᵀF − I) = ‖F‖²_F − 2 for 2×2 F (docs/model.md).
  return 0.5 * mat.mu * (F.squaredNorm() - 2.0) - mat.mu * lnJ + 0.5 * mat.kappa * lnJ * lnJ;
}

Eigen::Matrix2d dpsi_neohookean_dF(const Eigen::Matrix2d& F, const Material& mat) {
  const double J = F.determinant();
  const double lnJ = std::log(J);
  return mat.mu * F + ((mat.kappa * lnJ - mat.mu) / J) * cofactor(F);
}

Eigen::Matrix4d d2psi_neohookean_dF2(const Eigen::Matrix2d& F, const Material& mat) {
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
  const double alpha = (mat.kappa * (1.0 - lnJ) + mat.mu) / (J * J);
  const double beta = (mat.kappa * lnJ - mat.mu) / J;
  return mat.mu * Eigen::Matrix4d::Identity() + alpha * c * c.transpose() + beta * dC;
}

Eigen::Matrix4d project_psd(const Eigen::Matrix4d& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(A);
  Eigen::Vector4d lambda = eig.eigenvalues();
  if (lambda.minCoeff() >= 0.0) return A;
  lambda = lambda.cwiseMax(0.0);
  return eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
}

} // namespace softmanip
