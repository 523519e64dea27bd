#include "softmanip/solve/derivative_check.hpp"

#include <algorithm>
#include <numeric>
#include <random>

namespace softmanip {

namespace {

std::vector<int> checked_dofs(int n, int max_dofs) {
  std::vector<int> dofs(n);
  std::iota(dofs.begin(), dofs.end(), 0);
  if (n > max_dofs) {
    std::mt19937 rng(12345);
    std::shuffle(dofs.begin(), dofs.end(), rng);
    dofs.resize(max_dofs);
    std::sort(dofs.begin(), dofs.end());
  }
  return dofs;
}

DerivativeCheck check_one(const Energy& E, const Eigen::VectorXd& x, const std::vector<int>& dofs, double eps,
                          const DerivativeCheckSettings& s, const char* name) {
  DerivativeCheck c;
  c.term = name;
  c.step = eps;
  // Reference magnitudes below which errors count as absolute (see check_derivatives).
  const ForceScale scale = E.force_scale(x);
  const double floor = std::max(1e-4 * (scale.loads + scale.stiffness), 1e-300);
  const double hessian_floor = floor / std::max(E.model().element_size, 1e-300);
  c.reference_floor = floor;
  Eigen::VectorXd g, gp, gm, xp = x;
  E.gradient(x, g);
  Eigen::SparseMatrix<double> Hl = E.layout().matrix;
  E.hessian(x, Hl);
  const Eigen::SparseMatrix<double> Hlt = Hl.transpose();
  // Full symmetric H = L + Lᵀ − diag(L).
  Eigen::SparseMatrix<double> H = Hl + Hlt;
  H.diagonal() -= Hl.diagonal();

  double g_max = 0, h_max = 0;
  for (int i : dofs) {
    xp[i] = x[i] + eps;
    const double Ep = E.value(xp);
    E.gradient(xp, gp);
    xp[i] = x[i] - eps;
    const double Em = E.value(xp);
    E.gradient(xp, gm);
    xp[i] = x[i];
    c.gradient_abs_error = std::max(c.gradient_abs_error, std::abs(g[i] - (Ep - Em) / (2 * eps)));
    g_max = std::max(g_max, std::abs(g[i]));
    const Eigen::VectorXd fd_col = (gp - gm) / (2 * eps);
    const Eigen::VectorXd col = H.col(i);
    c.hessian_abs_error = std::max(c.hessian_abs_error, (col - fd_col).lpNorm<Eigen::Infinity>());
    h_max = std::max(h_max, col.lpNorm<Eigen::Infinity>());
  }
  c.gradient_rel_error = c.gradient_abs_error / std::max(g_max, floor);
  c.hessian_rel_error = c.hessian_abs_error / std::max(h_max, hessian_floor);
  c.passed = c.gradient_rel_error <= s.tolerance && c.hessian_rel_error <= s.tolerance;
  const bool depends_on_u = (E.terms() & term_actuators) || ((E.terms() & term_pins) && !E.exact_pins());
  if (depends_on_u && E.model().num_controls() > 0) {
    c.control_checked = true;
    const Eigen::MatrixXd D = E.gradient_control_jacobian(x);
    double d_max = 0;
    for (Eigen::Index k = 0; k < D.cols(); ++k) {
      const Eigen::VectorXd& u = E.control();
      const double delta = eps * std::max(1.0, std::abs(u[k]));
      Eigen::VectorXd up = u, um = u;
      up[k] += delta;
      um[k] -= delta;
      Energy(E.model(), E.layout(), up, E.inertia(), E.terms()).gradient(x, gp);
      Energy(E.model(), E.layout(), um, E.inertia(), E.terms()).gradient(x, gm);
      const Eigen::VectorXd fd = (gp - gm) / (2 * delta);
      for (int i : dofs) {
        c.control_abs_error = std::max(c.control_abs_error, std::abs(D(i, k) - fd[i]));
        d_max = std::max(d_max, std::abs(D(i, k)));
      }
    }
    c.control_rel_error = c.control_abs_error / std::max(d_max, floor);
    c.passed = c.passed && c.control_rel_error <= s.tolerance;
  }
  return c;
}

} // namespace

std::vector<DerivativeCheck> check_derivatives(const Energy& energy, const Eigen::VectorXd& x,
                                               const DerivativeCheckSettings& s) {
  std::vector<int> dofs = checked_dofs(static_cast<int>(x.size()), s.max_dofs);
  // Exact pins: E lives on the constraint set x_p = p′, so only free directions are checked (the
  // pinned dofs' gradient rows are 0 and their Hessian rows decoupled on both sides), and the pin
  // term, which has no energy then, is not listed.
  const bool exact = energy.exact_pins();
  if (exact) std::erase_if(dofs, [&](int i) { return energy.model().node_pin[i / 2] >= 0; });
  const double step = s.step > 0.0 ? s.step : 1e-4 * (energy.model().element_size > 0 ? energy.model().element_size : 1e-2);
  std::vector<DerivativeCheck> out;
  for (EnergyTerm t : {term_elastic, term_pins, term_external, term_actuators, term_inertia})
    if ((energy.terms() & t) && !(exact && t == term_pins)) out.push_back(check_one(energy.restricted(t), x, dofs, step, s, term_name(t)));
  out.push_back(check_one(energy, x, dofs, step, s, "total"));
  return out;
}

} // namespace softmanip
