#pragma once
/// @file energy/material.hpp
/// Layer 1 of the energy behind one interface: a hyperelastic density Ψ(F) of the 2×2 deformation
/// gradient and its derivatives, and the registry of the available models by name.
///
/// A `Material` (material_info.hpp) is plain data: a model name plus its parameter values. `make_material_model` turns it
/// into a `MaterialModel` with the parameters baked in; `build_model` does this once per Model
/// (`Model::material_model`), and the triangle kernels (src/energy/triangle.hpp) call it through
/// the interface. Matrices over F use column-major vec(F) = [F11, F21, F12, F22].
///
/// Adding a material: a file src/energy/<name>.cpp that implements MaterialModel and defines its
/// `MaterialModelInfo` (parameters, small-strain relation, make), and one line in the registry
/// table (src/energy/material.cpp); docs/extending.md walks through Mooney–Rivlin.
///
/// Inversion policy: the densities are only evaluated at J = det F > 0. The triangle kernel
/// (triangle_energy, element_density) returns Ψ = +∞ for J ≤ 0 for every material, whether or
/// not the formula itself would blow up there, so that line searches back away from inversion.

#include "softmanip/core/material_info.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>

namespace softmanip {

/// A hyperelastic density with its parameters. Every method requires det F > 0.
class MaterialModel {
public:
  virtual ~MaterialModel() = default;
  /// Ψ(F) [energy / area].
  virtual double psi(const Eigen::Matrix2d& F) const = 0;
  /// First Piola–Kirchhoff stress P = ∂Ψ/∂F.
  virtual Eigen::Matrix2d stress(const Eigen::Matrix2d& F) const = 0;
  /// ∂P/∂F = ∂²Ψ/∂F² as a 4×4 matrix over vec(F) (symmetric; not necessarily PSD).
  virtual Eigen::Matrix4d stress_derivative(const Eigen::Matrix2d& F) const = 0;
  /// The Lamé constants of the linearization at F = I.
  virtual LameParameters small_strain() const = 0;
  /// The small-strain shear modulus small_strain().mu: the scale of the elastic forces.
  double stiffness_scale() const { return small_strain().mu; }
  /// Plane strain: the Cauchy stress σ_zz normal to the plane at the in-plane F (F_zz = 1 fixed).
  /// The 2D body is a slice of a long prism that cannot stretch along z, so σ_zz is not zero.
  /// A model whose Ψ is the restriction Ψ(F) = Ψ̂(diag(F, 1)) of a 3D density Ψ̂ overrides this
  /// with σ_zz = (1/J) ∂Ψ̂/∂F_zz at F_zz = 1 (neo-Hookean: κ ln J / J; StVK: κ tr E / J). The default,
  /// for a model without a 3D form, is the linear-elastic plane-strain relation
  /// σ_zz = ν (σ_xx + σ_yy), ν = λ / (2(λ + μ)) from small_strain(), exact at small strain only
  /// (docs/model.md §13). Requires det F > 0.
  virtual double out_of_plane_stress(const Eigen::Matrix2d& F) const;
};

/// The density of `m`; throws InputError at "/material/model" for an unknown m.model.
std::shared_ptr<const MaterialModel> make_material_model(const Material& m);

} // namespace softmanip
