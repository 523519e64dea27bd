#include "energy/triangle.hpp"

#include "energy/neo_hookean.hpp"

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

double triangle_energy(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const Material& mat) {
  return area * psi_neohookean(deformation_gradient(q, Dm_inv), mat);
}

Vector6d triangle_gradient(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const Material& mat) {
  const Eigen::Matrix2d P = dpsi_neohookean_dF(deformation_gradient(q, Dm_inv), mat);
  const Eigen::Map<const Eigen::Vector4d> vecP(P.data());
  return area * deformation_gradient_map(Dm_inv).transpose() * vecP;
}

Matrix6d triangle_hessian(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const Material& mat,
                          bool project) {
  Eigen::Matrix4d d2 = d2psi_neohookean_dF2(deformation_gradient(q, Dm_inv), mat);
  if (project) d2 = project_psd(d2);
  const Matrix46d B = deformation_gradient_map(Dm_inv);
  return area * B.transpose() * d2 * B;
}

} // namespace softmanip
