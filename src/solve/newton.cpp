#include "softmanip/newton.hpp"

#include <cmath>
#include <sstream>

namespace softmanip {

namespace {

/// Relative size below which an energy difference is indistinguishable from round-off.
constexpr double kRoundoff = 1e-10;

/// Factorizes H, or H + βI when H is indefinite (inertia correction as in IPOPT): the exact H is
/// always tried first so that β returns to 0 near a stable equilibrium; on failure β starts at
/// max(β_min, β_prev/3) — the last shift is a good guess within one solve — and grows ×8.
/// β_min is relative to the diagonal's magnitude. Returns false only for non-finite entries.
bool factorize_definite(const Eigen::SparseMatrix<double>& H, SparseCholesky& solver, const HessianLayout& layout,
                        double& previous_shift, NewtonReport& report) {
  ++report.factorizations;
  if (solver.factorize(H, 0.0)) {
    report.last_shift = 0.0;
    return true;
  }
  double max_diag = 0.0;
  for (int slot : layout.diagonal_slots) max_diag = std::max(max_diag, std::abs(H.valuePtr()[slot]));
  if (!std::isfinite(max_diag)) return false;
  const double beta_min = 1e-8 * std::max(max_diag, 1e-300);
  for (double beta = std::max(beta_min, previous_shift / 3.0); beta < 1e3 * max_diag + 1.0; beta *= 8.0) {
    ++report.factorizations;
    if (solver.factorize(H, beta)) {
      report.last_shift = previous_shift = beta;
      return true;
    }
  }
  return false;
}

struct LineSearchResult {
  bool ok = false;
  double alpha = 0.0;
  double energy = 0.0;
};

/// Backtracking on α ∈ {1, ½, ¼, …} until E(x + αd) ≤ E(x) + c α ∇E·d (Armijo). +∞ (inversion)
/// simply fails the test, so the search backs away from inverted triangles.
LineSearchResult backtrack(const Energy& energy, const Eigen::VectorXd& x, const Eigen::VectorXd& d, double E0,
                           double slope, const NewtonSettings& s, Eigen::VectorXd& trial) {
  double alpha = 1.0;
  for (int k = 0; k <= s.max_backtracks; ++k, alpha *= 0.5) {
    trial = x + alpha * d;
    const double E = energy.value(trial);
    if (E <= E0 + s.armijo * alpha * slope) return {true, alpha, E};
  }
  return {};
}

} // namespace

NewtonReport minimize_newton(const Energy& energy, Eigen::VectorXd& x, SparseCholesky& solver,
                             Eigen::SparseMatrix<double>& H, const NewtonSettings& s) {
  NewtonReport r;
  r.force_scale = energy.force_scale();
  const double threshold = s.tolerance * r.force_scale;
  if (!x.allFinite()) {
    r.message = "start state is not finite";
    return r;
  }
  Eigen::VectorXd xk = x, g, d, trial, g_trial;
  double E = energy.value(xk);
  if (!std::isfinite(E)) {
    r.message = "start state has an inverted triangle (energy is infinite)";
    return r;
  }
  energy.gradient(xk, g);
  double previous_shift = 0.0;
  for (;;) {
    r.gradient_norms.push_back(g.norm());
    r.gradient_norm = r.gradient_norms.back();
    r.energy = E;
    if (!std::isfinite(r.gradient_norm)) {
      r.message = "gradient became non-finite";
      return r;
    }
    if (r.gradient_norm <= threshold) break;
    if (r.iterations >= s.max_iterations) {
      std::ostringstream m;
      m << "no convergence in " << s.max_iterations << " Newton iterations (|grad E| = " << r.gradient_norm
        << " > " << threshold << ")";
      r.message = m.str();
      return r;
    }
    ++r.iterations;
    energy.hessian(xk, H, s.definiteness == Definiteness::project_elements);
    if (!factorize_definite(H, solver, energy.layout(), previous_shift, r)) {
      r.message = "Hessian could not be made positive definite (non-finite entries or shift limit)";
      return r;
    }
    d = solver.solve(Eigen::VectorXd(-g));
    const double slope = g.dot(d);
    // Near the solution the predicted decrease −∇E·d falls below the round-off of E itself, and
    // comparing energies becomes noise. There the full Newton step is judged by the gradient norm,
    // the meaningful measure of progress; elsewhere by the Armijo condition on E.
    if (std::abs(slope) <= kRoundoff * (std::abs(E) + 1.0)) {
      trial = xk + d;
      const double E_trial = energy.value(trial);
      if (std::isfinite(E_trial)) {
        energy.gradient(trial, g_trial);
        if (g_trial.norm() < r.gradient_norm) {
          xk = trial;
          E = E_trial;
          g = g_trial;
          continue;
        }
      }
    }
    const LineSearchResult ls = backtrack(energy, xk, d, E, slope, s, trial);
    if (!ls.ok) {
      std::ostringstream m;
      m << "line search failed after " << s.max_backtracks << " halvings at iteration " << r.iterations
        << " (|grad E| = " << r.gradient_norm << ")";
      r.message = m.str();
      return r;
    }
    xk = trial;
    E = ls.energy;
    energy.gradient(xk, g);
  }
  for (int k = 0; k < s.polish_iterations; ++k) {
    energy.hessian(xk, H, false);
    ++r.factorizations;
    if (!solver.factorize(H)) break; // the caller sees !solver.factorized()
    r.last_shift = 0.0;
    trial = xk - solver.solve(g);
    if (!std::isfinite(energy.value(trial))) break;
    energy.gradient(trial, g_trial);
    if (!(g_trial.norm() < r.gradient_norm)) break;
    xk = trial;
    g = g_trial;
    r.gradient_norm = g.norm();
    r.energy = energy.value(xk);
    r.gradient_norms.push_back(r.gradient_norm);
  }
  r.converged = true;
  std::ostringstream m;
  m << "converged in " << r.iterations << " iterations";
  r.message = m.str();
  x = xk;
  return r;
}

StaticsWorkspace::StaticsWorkspace(const Model& model) : layout(make_hessian_layout(model)), hessian(layout.matrix) {}

NewtonReport solve_statics(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                           StaticsWorkspace& ws, const NewtonSettings& settings) {
  const Energy energy(model, ws.layout, pin_anchors(model, u));
  return minimize_newton(energy, x, ws.solver, ws.hessian, settings);
}

} // namespace softmanip
