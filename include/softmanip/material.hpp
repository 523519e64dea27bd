#pragma once
/// @file material.hpp
/// Layer 1 of the energy behind one interface: a hyperelastic density Ψ(F) of the 2×2 deformation
/// gradient and its derivatives, and the registry of the available models by name.
///
/// A `Material` (scene.hpp) is plain data: a model name plus (μ, κ). `make_material_model` turns it
/// into a `MaterialModel` with the parameters baked in; `build_model` does this once per Model
/// (`Model::material_model`), and the triangle kernels (src/energy/triangle.hpp) call it through
/// the interface. Matrices over F use column-major vec(F) = [F11, F21, F12, F22].
///
/// Adding a material: a file src/energy/<name>.cpp that implements MaterialModel and defines its
/// `MaterialModelInfo`, and one line in the registry table (src/energy/material.cpp).
///
/// Inversion policy: the densities are only evaluated at J = det F > 0. The triangle kernel
/// (triangle_energy, element_density) returns Ψ = +∞ for J ≤ 0 for every material, whether or
/// not the formula itself would blow up there, so that line searches back away from inversion.

#include "softmanip/scene.hpp"

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>

namespace softmanip {

/// Small-strain (linearized at F = I) Lamé constants: P ≈ 2μ ε + λ tr(ε) I.
struct LameParameters {
  double mu = 0.0;
  double lambda = 0.0;
};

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
  /// Plane strain: the Cauchy stress σ_zz normal to the plane at the in-plane F (F_zz = 1 fixed).
  /// The 2D body is a slice of a long prism that cannot stretch along z, so σ_zz is not zero.
  /// A model whose Ψ is the restriction Ψ(F) = Ψ̂(diag(F, 1)) of a 3D density Ψ̂ overrides this
  /// with σ_zz = (1/J) ∂Ψ̂/∂F_zz at F_zz = 1 (neo-Hookean: κ ln J / J; StVK: κ tr E / J). The default,
  /// for a model without a 3D form, is the linear-elastic plane-strain relation
  /// σ_zz = ν (σ_xx + σ_yy), ν = λ / (2(λ + μ)) from small_strain(), exact at small strain only
  /// (docs/model.md §13). Requires det F > 0.
  virtual double out_of_plane_stress(const Eigen::Matrix2d& F) const;
};

/// One registry entry.
struct MaterialModelInfo {
  const char* name;        ///< the scene's "material": {"model": name}
  const char* description; ///< one line, for docs and the viewer
  /// The density with the parameters of `m` (m.model is not looked at).
  std::shared_ptr<const MaterialModel> (*make)(const Material& m);
  /// The (μ, κ) whose small-strain behaviour has the given Lamé constants (used for
  /// "youngs_modulus"/"poisson_ratio"); the inverse of MaterialModel::small_strain.
  Material (*from_lame)(const LameParameters& lame);
};

/// The registered models, the default ("neo-hookean") first.
std::span<const MaterialModelInfo> material_models();
/// The entry named `name`, or nullptr.
const MaterialModelInfo* find_material_model(const std::string& name);
/// "neo-hookean, stvk": the registered names, for messages.
std::string material_model_names();

/// The density of `m`; throws InputError at "/material/model" for an unknown m.model.
std::shared_ptr<const MaterialModel> make_material_model(const Material& m);

/// (μ, κ) of model `name` (which must be registered) with small-strain Young's modulus E and
/// Poisson ratio ν in plane strain: Lamé μ = E / (2(1+ν)), λ = E ν / ((1+ν)(1−2ν)).
Material material_from_youngs(const std::string& name, double E, double nu);

} // namespace softmanip
