#pragma once
/// @file derivative_check.hpp
/// Central finite-difference checks of ∇E against E and of ∇²E against ∇E (the course's
/// CHECK_dEdx / CHECK_d2Edx2), per energy term and in total, at any state.

#include "softmanip/energy.hpp"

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
};

struct DerivativeCheckSettings {
  double step = 1e-6;       ///< ε [length units]: central differences at x ± ε e_i
  double tolerance = 1e-5;  ///< allowed relative error
  int max_dofs = 400;       ///< check at most this many dofs (a fixed-seed random subset on big meshes)
};

/// Checks every term selected in `energy.terms()` separately, then their sum ("total"). With exact
/// pins only the free dofs are perturbed and the (empty) pin term is left out.
/// Relative errors divide by max(‖exact‖_∞, 1e-4 · force_scale), so a derivative that vanishes
/// (the elastic gradient at rest) is judged against the problem's force scale, not against zero.
std::vector<DerivativeCheck> check_derivatives(const Energy& energy, const Eigen::VectorXd& x,
                                               const DerivativeCheckSettings& settings = {});

} // namespace softmanip
