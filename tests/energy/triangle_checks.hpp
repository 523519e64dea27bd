#pragma once
// The finite-difference check of one triangle's gradient and Hessian for any material, shared by
// the neo-Hookean and St. Venant–Kirchhoff tests.

#include "energy/triangle.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <gtest/gtest.h>
#include <random>

namespace softmanip::test {

/// 20 random states near a rest triangle: ∂(AΨ)/∂q against central differences of AΨ,
/// ∂²(AΨ)/∂q² against central differences of the gradient, and the projected Hessian PSD.
inline void expect_triangle_derivatives_match(const MaterialModel& mat, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.02, 0.02);
  Eigen::Matrix2d Dm;
  Dm << 0.1, 0.03, -0.01, 0.08;
  const Eigen::Matrix2d Dm_inv = Dm.inverse();
  const double A = 0.5 * Dm.determinant();
  for (int k = 0; k < 20; ++k) {
    Vector6d q;
    q << 0, 0, Dm.col(0), Dm.col(1);
    for (int i = 0; i < 6; ++i) q[i] += U(rng);
    const Vector6d g = triangle_gradient(q, Dm_inv, A, mat);
    const Matrix6d H = triangle_hessian(q, Dm_inv, A, mat);
    const double eps = 1e-7;
    for (int i = 0; i < 6; ++i) {
      Vector6d qp = q, qm = q;
      qp[i] += eps;
      qm[i] -= eps;
      const double fd = (triangle_energy(qp, Dm_inv, A, mat) - triangle_energy(qm, Dm_inv, A, mat)) / (2 * eps);
      EXPECT_NEAR(g[i], fd, 1e-5 * std::max(1.0, g.norm()));
      const Vector6d fdH = (triangle_gradient(qp, Dm_inv, A, mat) - triangle_gradient(qm, Dm_inv, A, mat)) / (2 * eps);
      EXPECT_LT((H.col(i) - fdH).norm(), 1e-5 * H.norm());
    }
    const Matrix6d Hp = triangle_hessian(q, Dm_inv, A, mat, true);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Matrix6d>(Hp).eigenvalues().minCoeff(), -1e-9 * H.norm());
  }
}

} // namespace softmanip::test
