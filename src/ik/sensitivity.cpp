// Gradients through the static equilibrium: ∂F/∂u of the pins on rotating handles and of the
// energy actuators (cables, cavities), dx/du by sparse solves, the adjoint, and every
// finite-difference path of the course for checking them.

#include "softmanip/ik/ik.hpp"

#include "energy/actuator_terms.hpp"
#include "energy/triangle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace softmanip {

namespace {

void require_equilibrium(const Model& model, const Eigen::VectorXd& x) {
  if (x.size() != model.num_dofs())
    throw std::invalid_argument("force_control_jacobian: exact pins and energy actuators need the equilibrium x* "
                                "(length 2N)");
}

/// The 6 × 6 Hessian of triangle e at x (exact, unprojected: what K holds at a strict minimum).
Matrix6d element_hessian(const Model& model, const Eigen::VectorXd& x, int e) {
  const auto& t = model.triangles[e];
  Vector6d q;
  for (int a = 0; a < 3; ++a) q.segment<2>(2 * a) = node(x, t[a]);
  return triangle_hessian(q, model.Dm_inv[e], model.area[e], model.triangle_material(static_cast<std::size_t>(e)), false);
}

/// Calls f(free node, pin index, 2 × 2 block of H(x)) for every coupling of a free node to a pinned
/// one, from the elements that touch pinned nodes (exact pins: the H_fp of the lifting): the
/// triangles and the energy actuators' elements.
template <class F>
void for_each_pin_coupling(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const F& f) {
  for (int e : model.pin_triangles) {
    const auto& t = model.triangles[e];
    const Matrix6d He = element_hessian(model, x, e);
    for (int b = 0; b < 3; ++b) {
      const int pin = model.node_pin[t[b]];
      if (pin < 0) continue;
      for (int a = 0; a < 3; ++a)
        if (model.node_pin[t[a]] < 0) f(t[a], pin, He.block<2, 2>(2 * a, 2 * b));
    }
  }
  for_each_actuator_element(model, x, u, false, true, false,
                            [&](size_t, int, const std::vector<int>& nodes, const ElementEval& ev) {
                              for (size_t b = 0; b < nodes.size(); ++b) {
                                const int pin = model.node_pin[nodes[b]];
                                if (pin < 0) continue;
                                for (size_t a = 0; a < nodes.size(); ++a)
                                  if (model.node_pin[nodes[a]] < 0)
                                    f(nodes[a], pin, ev.hessian.block<2, 2>(2 * a, 2 * b));
                              }
                            });
}

/// Whether dof rows of node i carry actuator forces in G (with exact pins a pinned node's rows
/// are μ ∂p′/∂u only: it sits on its anchor whatever the other controls do).
bool free_node(const Model& model, int i) { return model.pin_mode == PinMode::penalty || model.node_pin[i] < 0; }

/// Calls f(node i, control k, ∂F_i/∂u_k) for the energy actuators' entries of G = ∂F/∂u =
/// −∂(∇E_a)/∂u_a, element by element, on the rows that carry them (free_node).
template <class F>
void for_each_actuator_force(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const F& f) {
  for_each_actuator_element(model, x, u, false, false, true,
                            [&](size_t a, int, const std::vector<int>& nodes, const ElementEval& ev) {
                              const std::vector<int>& index = model.controls.actuators[a];
                              for (size_t i = 0; i < nodes.size(); ++i) {
                                if (!free_node(model, nodes[i])) continue;
                                for (size_t k = 0; k < index.size(); ++k)
                                  f(nodes[i], index[k], Eigen::Vector2d(-ev.control_jacobian.block<2, 1>(2 * i, k)));
                              }
                            });
}

} // namespace

Eigen::MatrixXd force_control_jacobian(const Model& model, const Eigen::VectorXd& u, const Eigen::VectorXd& x) {
  const Eigen::MatrixXd dp = pin_anchors_jacobian(model, u);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(model.num_dofs(), model.num_controls());
  if (!model.actuators.empty()) {
    // F = −∇E, so an actuator's columns are −∂(∇E_a)/∂u_a, element by element.
    require_equilibrium(model, x);
    for_each_actuator_force(model, x, u, [&](int i, int k, const Eigen::Vector2d& f) { G.block<2, 1>(2 * i, k) += f; });
  }
  if (model.pin_mode == PinMode::penalty) {
    // ∇_{x_i} E_pin = k (x_i − p′_j(u)), so ∂F_i/∂u = k ∂p′_j/∂u.
    for (size_t j = 0; j < model.pins.size(); ++j)
      G.middleRows<2>(2 * model.pins[j].node) += model.pin_stiffness * dp.middleRows<2>(2 * j);
    return G;
  }
  require_equilibrium(model, x);
  for (size_t j = 0; j < model.pins.size(); ++j)
    G.middleRows<2>(2 * model.pins[j].node) = model.stiffness_scale() * dp.middleRows<2>(2 * j);
  // The pinned rows keep μ ∂p′/∂u (μ: the stiffness scale of the exact pins' diagonal, as in the assembly); the free rows get −H_fp ∂p′/∂u.
  for_each_pin_coupling(model, x, u, [&](int a, int pin, const Eigen::Matrix2d& block) {
    G.middleRows<2>(2 * a) -= block * dp.middleRows<2>(2 * pin);
  });
  return G;
}

Eigen::VectorXd force_control_jacobian_transpose_times(const Model& model, const Eigen::VectorXd& u,
                                                       const Eigen::VectorXd& lambda, const Eigen::VectorXd& x) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(model.num_controls());
  // Adds lᵀ ∂p′/∂u of one pin for a 2-vector l: l on the translation, l·R′(θ)(X − c) on the angle.
  auto add = [&](const Pin& pin, const Eigen::Vector2d& l) {
    const auto& slots = model.controls.handles[pin.handle];
    if (!slots.movable()) return;
    const double th = u[slots.angle];
    const Eigen::Vector2d dR_offset(-std::sin(th) * pin.offset.x() - std::cos(th) * pin.offset.y(),
                                    std::cos(th) * pin.offset.x() - std::sin(th) * pin.offset.y());
    out.segment<2>(slots.translation) += l;
    out[slots.angle] += l.dot(dR_offset);
  };
  if (!model.actuators.empty()) {
    require_equilibrium(model, x);
    for_each_actuator_force(model, x, u, [&](int i, int k, const Eigen::Vector2d& f) { out[k] += f.dot(node(lambda, i)); });
  }
  if (model.pin_mode == PinMode::penalty) {
    for (const Pin& pin : model.pins) add(pin, model.pin_stiffness * node(lambda, pin.node));
    return out;
  }
  require_equilibrium(model, x);
  const double mu = model.stiffness_scale();
  for (const Pin& pin : model.pins) add(pin, mu * node(lambda, pin.node));
  // −(H_fp ∂p′/∂u)ᵀ λ_f, block by block.
  for_each_pin_coupling(model, x, u, [&](int a, int pin, const Eigen::Matrix2d& block) {
    add(model.pins[pin], -block.transpose() * node(lambda, a));
  });
  return out;
}

bool gradient_path_supported(const Model& model, GradientPath path) {
  return !(model.pin_mode == PinMode::exact && path == GradientPath::solve_dxdu);
}

Equilibrium solve_equilibrium(const Model& model, const Eigen::VectorXd& u, const Eigen::VectorXd& x_start,
                              StaticsWorkspace& ws, const NewtonSettings& newton) {
  Equilibrium eq;
  eq.u = u;
  eq.x = x_start;
  Eigen::VectorXd x = x_start;
  // Sensitivities solve with H(x*) itself: one back-substitution per right-hand side (the adjoint:
  // one in all). Newton factorizes H(x*) once at the end unless its last factorization was
  // already at x* — part of establishing the equilibrium, never of a gradient.
  NewtonSettings settings = newton;
  settings.factorize_at_solution = true;
  eq.report = solve_statics(model, u, x, ws, settings);
  if (!eq.report.converged) {
    eq.message = "statics failed: " + eq.report.message;
    return eq;
  }
  if (eq.report.factor_state != FactorState::solution || !ws.solver.factorized()) {
    eq.message = "the equilibrium is not a strict minimum (Hessian not positive definite)";
    return eq;
  }
  eq.factor_at_solution = true;
  eq.x = x;
  eq.ok = true;
  return eq;
}

namespace {

/// x*(u') for the finite-difference paths: warm-started from the equilibrium, driven to round-off.
Eigen::VectorXd resolve(const GradientContext& c, StaticsWorkspace& scratch, const Eigen::VectorXd& u) {
  NewtonSettings tight = c.newton;
  tight.polish_iterations = 3;
  Eigen::VectorXd x = c.eq.x;
  const NewtonReport r = solve_statics(c.model, u, x, scratch, tight);
  if (!r.converged) throw std::runtime_error("finite-difference statics solve failed: " + r.message);
  return x;
}

/// Central differences of x*(u): a 2N × 3H matrix.
Eigen::MatrixXd fd_dxdu(const GradientContext& c) {
  StaticsWorkspace scratch(c.model);
  const Eigen::Index n = c.eq.u.size();
  Eigen::MatrixXd D(c.eq.x.size(), n);
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::VectorXd up = c.eq.u, um = c.eq.u;
    up[k] += c.fd_step;
    um[k] -= c.fd_step;
    D.col(k) = (resolve(c, scratch, up) - resolve(c, scratch, um)) / (2 * c.fd_step);
  }
  return D;
}

/// Central differences of O(x) per dof.
Eigen::VectorXd fd_dOdx(const GradientContext& c) {
  const double eps = 1e-6;
  Eigen::VectorXd x = c.eq.x, g(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    x[i] = c.eq.x[i] + eps;
    const double Op = objective_value(c.model, c.goal, c.regularizer, c.weight, x);
    x[i] = c.eq.x[i] - eps;
    const double Om = objective_value(c.model, c.goal, c.regularizer, c.weight, x);
    x[i] = c.eq.x[i];
    g[i] = (Op - Om) / (2 * eps);
  }
  return g;
}

/// Central differences of F(x*; u) = −∇E in u at fixed x*.
Eigen::MatrixXd fd_dFdu(const GradientContext& c) {
  const Eigen::Index n = c.eq.u.size();
  Eigen::MatrixXd G(c.eq.x.size(), n);
  Eigen::VectorXd gp, gm;
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::VectorXd up = c.eq.u, um = c.eq.u;
    up[k] += c.fd_step;
    um[k] -= c.fd_step;
    Energy(c.model, c.ws.layout, up).gradient(c.eq.x, gp);
    Energy(c.model, c.ws.layout, um).gradient(c.eq.x, gm);
    G.col(k) = -(gp - gm) / (2 * c.fd_step);
  }
  return G;
}

Eigen::VectorXd dOdx(const GradientContext& c) {
  return objective_gradient_x(c.model, c.goal, c.regularizer, c.weight, c.eq.x);
}

} // namespace

Eigen::MatrixXd solve_with_hessian(const GradientContext& c, const Eigen::MatrixXd& B) {
  if (!c.eq.ok || !c.eq.factor_at_solution || !c.ws.solver.factorized())
    throw std::logic_error("solve_with_hessian: the workspace does not hold the factorization of H(x*)");
  return c.ws.solver.solve(B);
}

Eigen::MatrixXd equilibrium_jacobian(const GradientContext& c) {
  return solve_with_hessian(c, force_control_jacobian(c.model, c.eq.u, c.eq.x));
}

Eigen::VectorXd objective_gradient_u(const GradientContext& c, GradientPath path) {
  if (c.eq.u.size() == 0) return Eigen::VectorXd(0);
  switch (path) {
  case GradientPath::fd_objective: {
    StaticsWorkspace scratch(c.model);
    Eigen::VectorXd g(c.eq.u.size());
    for (Eigen::Index k = 0; k < g.size(); ++k) {
      Eigen::VectorXd up = c.eq.u, um = c.eq.u;
      up[k] += c.fd_step;
      um[k] -= c.fd_step;
      const double Op = objective_value(c.model, c.goal, c.regularizer, c.weight, resolve(c, scratch, up));
      const double Om = objective_value(c.model, c.goal, c.regularizer, c.weight, resolve(c, scratch, um));
      g[k] = (Op - Om) / (2 * c.fd_step);
    }
    return g;
  }
  case GradientPath::fd_pieces: return fd_dxdu(c).transpose() * fd_dOdx(c);
  case GradientPath::analytic_dOdx: return fd_dxdu(c).transpose() * dOdx(c);
  case GradientPath::solve_dxdu:
    if (!gradient_path_supported(c.model, path))
      throw InputError("/pin_mode", "the gradient path solve-dxdu differentiates the pin springs' forces in u; with "
                                    "exact pins use analytic, adjoint or a finite-difference path");
    return solve_with_hessian(c, fd_dFdu(c)).transpose() * dOdx(c);
  case GradientPath::analytic: return equilibrium_jacobian(c).transpose() * dOdx(c);
  case GradientPath::adjoint: {
    const Eigen::VectorXd lambda = solve_with_hessian(c, dOdx(c));
    return force_control_jacobian_transpose_times(c.model, c.eq.u, lambda, c.eq.x);
  }
  }
  throw std::logic_error("unknown gradient path");
}

GradientAgreement gradient_agreement(const Eigen::VectorXd& g, const Eigen::VectorXd& reference, double tolerance,
                                     double noise_floor) {
  GradientAgreement a;
  if (g.size() != reference.size()) {
    a.rel_error = a.abs_error = std::numeric_limits<double>::infinity();
    return a;
  }
  const Eigen::VectorXd diff = g - reference;
  const double scale = std::max(reference.norm(), 1e-12);
  a.rel_error = diff.norm() / scale;
  a.abs_error = diff.size() ? diff.cwiseAbs().maxCoeff() : 0.0;
  a.passed = g.allFinite() && reference.allFinite() && std::isfinite(a.rel_error) && a.rel_error <= tolerance;
  a.too_small = reference.allFinite() && reference.norm() <= noise_floor;
  return a;
}

double fd_gradient_noise(const GradientContext& ctx, const Eigen::VectorXd& fd_gradient) {
  const GradientContext doubled{ctx.model, ctx.goal, ctx.regularizer, ctx.weight, ctx.eq, ctx.ws, ctx.newton,
                                2.0 * ctx.fd_step};
  const Eigen::VectorXd g2 = objective_gradient_u(doubled, GradientPath::fd_objective);
  return g2.size() == fd_gradient.size() ? (g2 - fd_gradient).norm() : std::numeric_limits<double>::infinity();
}

} // namespace softmanip
