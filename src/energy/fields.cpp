// Per-triangle output fields (softmanip/energy/fields.hpp): Ψ, J, the plane-strain Cauchy stress and
// its von Mises value, all through the MaterialModel interface so every material has them.

#include "softmanip/energy/fields.hpp"

#include "energy/triangle.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace softmanip {

double von_mises_stress(const Eigen::Matrix3d& s) {
  const double a = s(0, 0) - s(1, 1), b = s(1, 1) - s(2, 2), c = s(2, 2) - s(0, 0);
  const double shear = s(0, 1) * s(0, 1) + s(1, 2) * s(1, 2) + s(0, 2) * s(0, 2);
  return std::sqrt(0.5 * (a * a + b * b + c * c) + 3.0 * shear);
}

TriangleFields triangle_fields(const Eigen::Matrix2d& F, const MaterialModel& material) {
  TriangleFields f;
  f.J = F.determinant();
  f.energy_density = element_density(F, material); // +∞ unless J > 0
  if (!(f.J > 0.0) || !std::isfinite(f.J)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    f.cauchy_stress.setConstant(nan);
    f.von_mises = nan;
    return f;
  }
  const Eigen::Matrix2d P = material.stress(F);
  Eigen::Matrix2d sigma = P * F.transpose() / f.J;
  // σ is symmetric in exact arithmetic (P Fᵀ is, for any frame-indifferent Ψ); average the two
  // rounded off-diagonal entries so the written tensor is symmetric to the bit.
  const double shear = 0.5 * (sigma(0, 1) + sigma(1, 0));
  sigma(0, 1) = sigma(1, 0) = shear;
  f.cauchy_stress.topLeftCorner<2, 2>() = sigma;
  f.cauchy_stress(2, 2) = material.out_of_plane_stress(F);
  f.von_mises = von_mises_stress(f.cauchy_stress);
  return f;
}

CellFields cell_fields(const Model& model, const Eigen::VectorXd& x) {
  const int T = static_cast<int>(model.triangles.size());
  CellFields c;
  c.energy_density.resize(T);
  c.J.resize(T);
  c.von_mises.resize(T);
  c.cauchy_stress.resize(static_cast<std::size_t>(T));
  for (int t = 0; t < T; ++t) {
    const auto& tri = model.triangles[static_cast<std::size_t>(t)];
    Vector6d q;
    for (int a = 0; a < 3; ++a) q.segment<2>(2 * a) = x.segment<2>(2 * tri[static_cast<std::size_t>(a)]);
    const TriangleFields f = triangle_fields(deformation_gradient(q, model.Dm_inv[static_cast<std::size_t>(t)]),
                                             model.triangle_material(static_cast<std::size_t>(t)));
    c.energy_density[t] = f.energy_density;
    c.J[t] = f.J;
    c.cauchy_stress[static_cast<std::size_t>(t)] = f.cauchy_stress;
    c.von_mises[t] = f.von_mises;
  }
  return c;
}

const std::vector<std::string>& scalar_field_names() {
  static const std::vector<std::string> names{"energy_density", "J",        "von_mises", "sigma_xx",
                                              "sigma_yy",       "sigma_xy", "sigma_zz"};
  return names;
}

Eigen::VectorXd scalar_field(const CellFields& fields, std::string_view name) {
  if (name == "energy_density") return fields.energy_density;
  if (name == "J") return fields.J;
  if (name == "von_mises") return fields.von_mises;
  int i = -1, j = -1;
  if (name == "sigma_xx") i = 0, j = 0;
  else if (name == "sigma_yy") i = 1, j = 1;
  else if (name == "sigma_xy") i = 0, j = 1;
  else if (name == "sigma_zz") i = 2, j = 2;
  else throw std::invalid_argument("scalar_field: unknown field \"" + std::string(name) + "\"");
  Eigen::VectorXd v(fields.size());
  for (int t = 0; t < fields.size(); ++t) v[t] = fields.cauchy_stress[static_cast<std::size_t>(t)](i, j);
  return v;
}

} // namespace softmanip
