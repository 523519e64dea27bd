#pragma once
// Layer 1 of the energy: the compressible neo-Hookean density and its derivatives with respect to
// the deformation gradient F (2×2). Matrices over F use column-major vec(F) = [F11, F21, F12, F22].
//
//   Ψ(F)       = μ/2 (‖F‖²_F − 2) − μ ln J + κ/2 (ln J)²,   J = det F
//   P = ∂Ψ/∂F  = μ F + (κ ln J − μ) F⁻ᵀ
//   ∂²Ψ/∂F²    = μ I₄ + (κ(1 − ln J) + μ)/J² vec(C)vec(C)ᵀ + (κ ln J − μ)/J ∂vec(C)/∂vec(F)
// with C = J F⁻ᵀ the cofactor matrix (∂J/∂F = C). docs/model.md derives these.
//
// The registered material "neo-hookean" (the default; softmanip/energy/material.hpp) wraps these
// functions; the element kernels reach them only through that interface.

#include "softmanip/energy/material.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>

namespace softmanip {

/// Ψ(F); +∞ when J ≤ 0 (inverted or degenerate), so line searches back away from inversion.
double psi_neohookean(const Eigen::Matrix2d& F, double mu, double kappa);
/// P = ∂Ψ/∂F. Precondition: det F > 0.
Eigen::Matrix2d dpsi_neohookean_dF(const Eigen::Matrix2d& F, double mu, double kappa);
/// ∂²Ψ/∂F² as a 4×4 matrix over vec(F). Precondition: det F > 0.
Eigen::Matrix4d d2psi_neohookean_dF2(const Eigen::Matrix2d& F, double mu, double kappa);
/// The same with (μ, κ) of a neo-Hookean `mat`.
inline double psi_neohookean(const Eigen::Matrix2d& F, const Material& mat) {
  return psi_neohookean(F, mat.mu(), mat.kappa());
}
inline Eigen::Matrix2d dpsi_neohookean_dF(const Eigen::Matrix2d& F, const Material& mat) {
  return dpsi_neohookean_dF(F, mat.mu(), mat.kappa());
}
inline Eigen::Matrix4d d2psi_neohookean_dF2(const Eigen::Matrix2d& F, const Material& mat) {
  return d2psi_neohookean_dF2(F, mat.mu(), mat.kappa());
}

/// The registry entry of "neo-hookean" (small strain: Lamé μ, λ = κ).
const MaterialModelInfo& neo_hookean_material_info();

} // namespace softmanip
