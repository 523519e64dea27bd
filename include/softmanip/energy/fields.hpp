#pragma once
/// @file energy/fields.hpp
/// Per-triangle fields of a deformed state, for output and pictures: the energy density, the
/// area ratio J, the Cauchy stress and its von Mises value. Pure functions of the rest data and
/// the positions; no I/O.
///
/// For a linear triangle F = Ds Dm⁻¹ is constant, so each field is one value per triangle:
///   energy_density  Ψ(F)                   [energy / rest area]
///   J               det F                  [-] (deformed / rest area)
///   cauchy_stress   σ = P Fᵀ / J (2×2, symmetric; P = ∂Ψ/∂F the first Piola–Kirchhoff stress),
///                   completed to 3×3 by plane strain: σ_xz = σ_yz = 0 and σ_zz from
///                   MaterialModel::out_of_plane_stress                  [force / length = energy / area]
///   von_mises       √(½[(σxx−σyy)² + (σyy−σzz)² + (σzz−σxx)²] + 3σxy²)  [same]
/// An inverted triangle (J ≤ 0 or not finite) has Ψ = +∞ (the kernels' inversion policy) and NaN
/// stresses: no material is evaluated there. docs/model.md §13 derives σ_zz for each material.

#include "softmanip/energy/material.hpp"
#include "softmanip/core/model.hpp"

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace softmanip {

/// The fields of one triangle with deformation gradient F.
struct TriangleFields {
  double energy_density = 0.0;                           ///< Ψ(F); +∞ if inverted
  double J = 1.0;                                        ///< det F
  Eigen::Matrix3d cauchy_stress = Eigen::Matrix3d::Zero(); ///< plane-strain σ; NaN if inverted
  double von_mises = 0.0;                                ///< NaN if inverted
};

/// Ψ, J, σ and σ_vm at F for `material`.
TriangleFields triangle_fields(const Eigen::Matrix2d& F, const MaterialModel& material);

/// The von Mises equivalent stress of a symmetric 3×3 stress.
double von_mises_stress(const Eigen::Matrix3d& sigma);

/// The fields of every triangle of `model` at positions x (length 2N), triangle order.
struct CellFields {
  Eigen::VectorXd energy_density;
  Eigen::VectorXd J;
  std::vector<Eigen::Matrix3d> cauchy_stress;
  Eigen::VectorXd von_mises;
  int size() const { return static_cast<int>(J.size()); }
};
CellFields cell_fields(const Model& model, const Eigen::VectorXd& x);

/// The scalar fields that can color a picture or be listed by name: "energy_density", "J",
/// "von_mises", and the stress components "sigma_xx", "sigma_yy", "sigma_xy", "sigma_zz".
const std::vector<std::string>& scalar_field_names();
/// The values of the scalar field `name` (one of scalar_field_names()); throws
/// std::invalid_argument for another name.
Eigen::VectorXd scalar_field(const CellFields& fields, std::string_view name);

} // namespace softmanip
