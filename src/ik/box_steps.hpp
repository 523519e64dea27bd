#pragma once
// Steps of the control optimizers within the box of control bounds (ControlLayout::lower/upper):
// the active set and the Newton-type step on the free controls. Shared by the batch optimizers
// (optimizers.cpp) and live manipulation (live_ik.cpp).

#include "softmanip/actuators/controls.hpp"

#include <Eigen/Core>
#include <vector>

namespace softmanip {

/// Controls held at a bound: at the lower bound with the gradient pushing down (g_i > 0, descent
/// −g_i < 0), or at the upper bound with g_i < 0.
std::vector<bool> active_set(const ControlLayout& box, const Eigen::VectorXd& u, const Eigen::VectorXd& g);

/// Whether any entry is true.
bool any_active(const std::vector<bool>& v);

/// v with the entries of the active set zeroed.
Eigen::VectorXd free_part(const Eigen::VectorXd& v, const std::vector<bool>& active);

/// Solves A_ff du_f = −b_f on the free controls, du = 0 on the active ones (A symmetric positive
/// definite on the free block).
Eigen::VectorXd solve_free(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<bool>& active);

} // namespace softmanip
