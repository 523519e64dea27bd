#pragma once
/// @file actuators/force.hpp
/// The force actuator (src/actuators/force.cpp; the scene's "forces"): a force of controlled
/// magnitude f along a fixed direction d̂ = d/|d| acting on a body point x̄ = Σ_i w_i x_{n_i}, with
///
///   E_f(x; f) = −f d̂·x̄,   ∂E/∂x_i = −f w_i d̂,   ∂²E/∂x² = 0,   ∂(∂E/∂x_i)/∂f = −w_i d̂.
///
/// The point is a node (weight 1), a rest-space point (the barycentric weights of the triangle
/// holding it, like features and cable points) or a selection such as a group, over whose boundary
/// edges the force is spread by rest length like a traction (w_i = Σ_{edges e ∋ i} ℓ_e/2 / Σ_e ℓ_e),
/// so that f is the total force. Its one control f (unit "force") follows the cavity pressures in u.

#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <vector>

namespace softmanip {

struct Force {
  std::vector<int> nodes;          ///< ≥ 1 node
  std::vector<double> weights;     ///< one per node, summing to 1
  Eigen::Vector2d direction{0.0, 1.0}; ///< d (nonzero; used normalized, written as given)
  Range range;                     ///< bounds of f [force] (default unbounded)
  static const ActuatorKind& actuator_kind(); ///< "force"
};

} // namespace softmanip
