#include "softmanip/solve/dynamics.hpp"

#include <cmath>

namespace softmanip {

DynamicsState rest_state(const Model& model) {
  return {model.rest, Eigen::VectorXd::Zero(model.num_dofs())};
}

NewtonReport step_implicit_euler(const Model& model, const Eigen::VectorXd& u, double h, DynamicsState& state,
                                 StaticsWorkspace& ws, const NewtonSettings& settings, Eigen::VectorXd* pending) {
  const Inertia inertia{state.x + h * state.v, h};
  const Energy energy(model, ws.layout, u, &inertia);
  // Warm start at the unfinished iterate of this step, else at the inertial prediction x̂ unless
  // it inverts a triangle.
  Eigen::VectorXd x;
  if (pending && pending->size() == state.x.size() && std::isfinite(energy.value(*pending))) {
    x = *pending;
  } else {
    x = inertia.predicted;
    if (!std::isfinite(energy.value(x))) x = state.x;
  }
  NewtonReport r = minimize_newton(energy, x, ws.solver, ws.hessian, settings);
  if (pending) {
    if (r.interrupted)
      *pending = x;
    else
      pending->resize(0);
  }
  if (r.converged) {
    state.v = (x - state.x) / h;
    state.x = x;
  }
  return r;
}

double kinetic_energy(const Model& model, const Eigen::VectorXd& v) {
  double K = 0.0;
  for (int i = 0; i < model.num_nodes; ++i) K += 0.5 * model.mass[i] * node(v, i).squaredNorm();
  return K;
}

} // namespace softmanip
