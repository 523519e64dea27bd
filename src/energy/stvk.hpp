#pragma once
// Layer 1 of the energy: the St. Venant–Kirchhoff density and its derivatives with respect to the
// deformation gradient F (2×2). Matrices over F use column-major vec(F) = [F11, F21, F12, F22].
//
//   E = ½(FᵀF − I),   S = 2μ E + κ tr(E) I   (second Piola–Kirchhoff stress)
//   Ψ(F)      = μ tr(E²) + κ/2 (tr E)²
//   P = ∂Ψ/∂F = F S
//   ∂P_iJ/∂F_kL = δ_ik S_LJ + μ (F_iL F_kJ + δ_JL (F Fᵀ)_ik) + κ F_iJ F_kL
// Small strain: Lamé μ and λ = κ, the same as neo-Hookean. docs/model.md derives these and
// discusses StVK's weakness under compression (Ψ is finite, and P vanishes, at F = 0).
//
// These formulas are finite for every F; the J ≤ 0 → +∞ rule is the triangle kernel's policy
// (energy/triangle.hpp), applied to every material.

#include "softmanip/energy/material.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>

namespace softmanip {

/// Ψ(F) = μ tr(E²) + κ/2 (tr E)² (finite for every F).
double psi_stvk(const Eigen::Matrix2d& F, double mu, double kappa);
inline double psi_stvk(const Eigen::Matrix2d& F, const Material& mat) {
  return psi_stvk(F, mat.mu(), mat.kappa());
}
/// P = F S.
Eigen::Matrix2d dpsi_stvk_dF(const Eigen::Matrix2d& F, double mu, double kappa);
inline Eigen::Matrix2d dpsi_stvk_dF(const Eigen::Matrix2d& F, const Material& mat) {
  return dpsi_stvk_dF(F, mat.mu(), mat.kappa());
}
/// ∂²Ψ/∂F² as a 4×4 matrix over vec(F) (exactly symmetric).
Eigen::Matrix4d d2psi_stvk_dF2(const Eigen::Matrix2d& F, double mu, double kappa);
inline Eigen::Matrix4d d2psi_stvk_dF2(const Eigen::Matrix2d& F, const Material& mat) {
  return d2psi_stvk_dF2(F, mat.mu(), mat.kappa());
}

/// The registry entry of "stvk" (small strain: Lamé μ, λ = κ).
const MaterialModelInfo& stvk_material_info();

} // namespace softmanip
