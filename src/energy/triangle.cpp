#include "energy/triangle.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <limits>

namespace softmanip {

Matrix46d deformation_gradient_map(const Eigen::Matrix2d& D) {
  // F(:, j) = Σ_a w_aj x_a with w_0j = −D(0,j) − D(1,j), w_1j = D(0,j), w_2j = D(1,j).
  Matrix46d B = Matrix46d::Zero();
  for (int j = 0; j < 2; ++j) {
    const double w[3] = {-D(0, j) - D(1, j), D(0, j), D(1, j)};
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < 2; ++i) B(i + 2 * j, 2 * a + i) = w[a];
  }
  return B;
}

Eigen::Matrix2d deformation_gradient(const Vector6d& q, const Eigen::Matrix2d& Dm_inv) {
  Eigen::Matrix2d Ds;
  Ds.col(0) = q.segment<2>(2) - q.segment<2>(0);
  Ds.col(1) = q.segment<2>(4) - q.segment<2>(0);
  return Ds * Dm_inv;
}

double element_density(const Eigen::Matrix2d& F, const MaterialModel& mat) {
  // The inversion policy of every material (triangle.hpp); `!(J > 0)` also catches a NaN J.
  if (!(F.determinant() > 0.0)) return std::numeric_limits<double>::infinity();
  return mat.psi(F);
}

double triangle_energy(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const MaterialModel& mat) {
  return area * element_density(deformation_gradient(q, Dm_inv), mat);
}

namespace {

/// The weights w_aj = ∂F(:, j)/∂x_a of the three vertices (F(:, j) = Σ_a w_aj x_a): the 4 × 6 map
/// B = deformation_gradient_map(D) is W ⊗ I₂ in this form, so products with B need no 4 × 6 matrix.
struct VertexWeights {
  double w[3][2];
  explicit VertexWeights(const Eigen::Matrix2d& D) {
    for (int j = 0; j < 2; ++j) {
      w[0][j] = -D(0, j) - D(1, j);
      w[1][j] = D(0, j);
      w[2][j] = D(1, j);
    }
  }
};

} // namespace

Vector6d triangle_gradient(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const MaterialModel& mat) {
  const Eigen::Matrix2d P = mat.stress(deformation_gradient(q, Dm_inv));
  // g_a = A Σ_j w_aj P(:, j)  (= A Bᵀ vec P)
  const VertexWeights W(Dm_inv);
  Vector6d g;
  for (int a = 0; a < 3; ++a) g.segment<2>(2 * a) = area * (W.w[a][0] * P.col(0) + W.w[a][1] * P.col(1));
  return g;
}

Matrix6d triangle_hessian(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const MaterialModel& mat,
                          bool project) {
  Eigen::Matrix4d d2 = mat.stress_derivative(deformation_gradient(q, Dm_inv));
  if (project) d2 = project_psd(d2);
  // H = A Bᵀ (∂²Ψ/∂F²) B with B = W ⊗ I₂: the 2 × 2 block of vertices (a, b) is
  // A Σ_{j,l} w_aj w_bl D_jl, D_jl the 2 × 2 block of ∂²Ψ/∂F² for columns j, l of F.
  const VertexWeights W(Dm_inv);
  Eigen::Matrix2d T[3][2]; // T_al = Σ_j w_aj D_jl
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < 2; ++l)
      T[a][l] = W.w[a][0] * d2.block<2, 2>(0, 2 * l) + W.w[a][1] * d2.block<2, 2>(2, 2 * l);
  Matrix6d H;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b <= a; ++b) {
      const Eigen::Matrix2d Hab = area * (W.w[b][0] * T[a][0] + W.w[b][1] * T[a][1]);
      H.block<2, 2>(2 * a, 2 * b) = Hab;
      H.block<2, 2>(2 * b, 2 * a) = Hab.transpose();
    }
  return H;
}

Eigen::Matrix4d project_psd(const Eigen::Matrix4d& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(A);
  Eigen::Vector4d lambda = eig.eigenvalues();
  if (lambda.minCoeff() >= 0.0) return A;
  lambda = lambda.cwiseMax(0.0);
  return eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
}

} // namespace softmanip
