#pragma once
/// @file solve/dynamics.hpp
/// Implicit Euler: x_k = argmin_x E(x; u) + 1/(2h²) ‖x − x_{k−1} − h v_{k−1}‖²_M,
/// v_k = (x_k − x_{k−1}) / h.

#include "softmanip/solve/newton.hpp"

namespace softmanip {

struct DynamicsState {
  Eigen::VectorXd x; ///< positions, length 2N
  Eigen::VectorXd v; ///< velocities, length 2N
};

/// Rest positions, zero velocity.
DynamicsState rest_state(const Model& model);

/// Advances one step of length h under controls u. On failure the state is unchanged.
/// A step may span several calls (NewtonSettings::budget, for interactive frames): with `pending`
/// given, an interrupted solve leaves the state unchanged and its last iterate in *pending, and
/// the next call for the same state starts from there instead of the inertial prediction; a
/// finished or failed step empties it.
NewtonReport step_implicit_euler(const Model& model, const Eigen::VectorXd& u, double h, DynamicsState& state,
                                 StaticsWorkspace& workspace, const NewtonSettings& settings = {},
                                 Eigen::VectorXd* pending = nullptr);

/// Kinetic energy ½ vᵀ M v with the lumped masses.
double kinetic_energy(const Model& model, const Eigen::VectorXd& v);

} // namespace softmanip
