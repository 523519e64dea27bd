#pragma once
/// @file solve/derivative_check.hpp
/// Central finite-difference checks of ∇E against E and of ∇²E against ∇E (the course's
/// CHECK_dEdx / CHECK_d2Edx2), per energy term and in total, at any state.

#include "softmanip/energy/energy.hpp"

#include <string>
#include <vector>

namespace softmanip {

struct DerivativeCheck {
  std::string term;             ///< "elastic", "pins", "external", "inertia", "actuators" or "total"
  double gradient_abs_error = 0; ///< max_i |g_i − (E(x+εe_i) − E(x−εe_i))/2ε|
  double gradient_rel_error = 0; ///< gradient_abs_error / reference magnitude (see check_derivatives)
  double hessian_abs_error = 0;  ///< max_ij |H_ij − (g_j(x+εe_i) − g_j(x−εe_i))/2ε|
  double hessian_rel_error = 0;
  /// The mixed derivative ∂(∇E)/∂u against central differences of ∇E in each control (step
  /// ε·max(1, |u_k|)); only for terms that depend on u (penalty pins, actuators, and the total).
  bool control_checked = false;
  double control_abs_error = 0;  ///< max_ik |D_ik − (∇E_i(u+δe_k) − ∇E_i(u−δe_k))/2δ|
  double control_rel_error = 0;
  bool passed = false;          ///< every relative error ≤ tolerance
  double step = 0;               ///< the ε used [length]
  double reference_floor = 0;    ///< the floor of the gradient's reference magnitude (check_derivatives)
};

struct DerivativeCheckSettings {
  /// ε [length units]: central differences at x ± ε e_i. 0 (the default): 10⁻⁴ ℓ, ℓ the mean
  /// element size — small against the length over which the strain varies, large against the
  /// spacing of doubles at x, on a millimetre part as on a 100 m one.
  double step = 0.0;
  double tolerance = 1e-5;  ///< allowed relative error
  int max_dofs = 400;       ///< check at most this many dofs (a fixed-seed random subset on big meshes)
};

/// Checks every term selected in `energy.terms()` separately, then their sum ("total"). With exact
/// pins only the free dofs are perturbed and the (empty) pin term is left out.
/// Relative errors divide by max(‖exact‖_∞, floor), so a derivative that vanishes (the elastic
/// gradient at rest) is judged against the term's own force scale, not against zero: for the
/// gradient floor = 10⁻⁴ (loads + stiffness) of the checked term at x (ForceScale, energy.hpp: the
/// forces acting, and the force of a one-element strain with every modulus and stiffness, κ and
/// the pins' k included), for the Hessian floor / ℓ. Each term gets the floor of its own
/// stiffness, so stiff pins do not hide an error in a soft body's elastic term.
std::vector<DerivativeCheck> check_derivatives(const Energy& energy, const Eigen::VectorXd& x,
                                               const DerivativeCheckSettings& settings = {});

} // namespace softmanip
