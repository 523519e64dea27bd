#pragma once
// Layer 2 of the energy: one linear triangle. The element's 6 dofs are [x_a, x_b, x_c] (node
// 2-vectors in the triangle's order). F = Ds Dm⁻¹ with Ds = [x_b − x_a, x_c − x_a], so vec(F) = B q
// for a constant 4×6 matrix B built from Dm⁻¹; then
//   e(q) = A Ψ(F),  ∂e/∂q = A Bᵀ vec(P),  ∂²e/∂q² = A Bᵀ (∂²Ψ/∂F²) B.
// The density is any MaterialModel (softmanip/energy/material.hpp). Inversion policy, applied here for
// every material: J = det F ≤ 0 (or NaN) gives e = +∞ (the density is never evaluated there), so
// line searches back away from inversion; the gradient and Hessian require J > 0.

#include "softmanip/energy/material.hpp"
#include "softmanip/core/mesh.hpp"

#include <Eigen/Core>

namespace softmanip {

using Matrix46d = Eigen::Matrix<double, 4, 6>;

/// B with vec(F) = B q (column-major vec, q = [x_a; x_b; x_c]).
Matrix46d deformation_gradient_map(const Eigen::Matrix2d& Dm_inv);

/// F = Ds Dm⁻¹ of the element at q.
Eigen::Matrix2d deformation_gradient(const Vector6d& q, const Eigen::Matrix2d& Dm_inv);

/// Ψ(F) under the inversion policy: +∞ unless det F > 0, else mat.psi(F).
double element_density(const Eigen::Matrix2d& F, const MaterialModel& mat);

/// A Ψ(F); +∞ if inverted.
double triangle_energy(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const MaterialModel& mat);
/// ∂(A Ψ)/∂q. Precondition: not inverted.
Vector6d triangle_gradient(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const MaterialModel& mat);
/// ∂²(A Ψ)/∂q²; with project_psd, ∂²Ψ/∂F² is first projected onto the PSD cone (so the result is PSD).
Matrix6d triangle_hessian(const Vector6d& q, const Eigen::Matrix2d& Dm_inv, double area, const MaterialModel& mat,
                          bool project_psd = false);

/// Replaces a symmetric matrix by its projection onto the PSD cone (negative eigenvalues → 0).
Eigen::Matrix4d project_psd(const Eigen::Matrix4d& A);

} // namespace softmanip
