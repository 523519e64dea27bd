#pragma once
// The generic loop over the energy actuators' elements (actuator.hpp): gathers each element's
// stencil positions and the actuator's slice of u, evaluates it, and hands the result on. The
// assembly scatters it into E, ∇E and ∇²E; the sensitivities take its ∂(∇E)/∂u.

#include "softmanip/core/model.hpp"

#include <Eigen/Core>
#include <vector>

namespace softmanip {

/// Positions of the stencil's nodes, stacked (length 2s).
inline Eigen::VectorXd gather_stencil(const Eigen::VectorXd& x, const std::vector<int>& nodes) {
  Eigen::VectorXd q(2 * nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) q.segment<2>(2 * i) = node(x, nodes[i]);
  return q;
}

/// Actuator a's controls u_a (its slice of u, in its own order).
inline Eigen::VectorXd actuator_controls(const Model& model, size_t a, const Eigen::VectorXd& u) {
  const std::vector<int>& index = model.controls.actuators[a];
  Eigen::VectorXd ua(index.size());
  for (size_t k = 0; k < index.size(); ++k) ua[k] = u[index[k]];
  return ua;
}

/// Calls f(a, e, nodes, eval) for every element e of every actuator a, in a fixed order.
template <class F>
void for_each_actuator_element(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                               bool gradient, bool hessian, bool control_jacobian, const F& f) {
  ElementEval eval;
  for (size_t a = 0; a < model.actuators.size(); ++a) {
    const Actuator& act = *model.actuators[a];
    const Eigen::VectorXd ua = actuator_controls(model, a, u);
    for (int e = 0; e < act.num_elements(); ++e) {
      const std::vector<int>& nodes = act.element_nodes(e);
      act.evaluate(e, gather_stencil(x, nodes), ua, eval, gradient, hessian, control_jacobian);
      f(a, e, nodes, eval);
    }
  }
}

} // namespace softmanip
