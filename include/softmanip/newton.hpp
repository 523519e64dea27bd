#pragma once
/// @file newton.hpp
/// Newton's method for x* = argmin_x E(x) with a backtracking (Armijo) line search, and statics
/// x*(u) = argmin_x E(x; u) on top of it.

#include "softmanip/energy.hpp"
#include "softmanip/linear_solver.hpp"

#include <string>
#include <vector>

namespace softmanip {

/// How an indefinite Hessian is made positive definite (docs/model.md, "Indefinite Hessians").
enum class Definiteness {
  /// Factor the exact Hessian; if CHOLMOD reports it indefinite, retry with H + βI, β growing
  /// ×10 from a scale-relative start. Near a stable equilibrium β = 0 and convergence is quadratic,
  /// and the last factorization is the exact Hessian (reusable for sensitivities).
  adaptive_shift,
  /// Project every element's d²Ψ/dF² onto the PSD cone before assembly (always SPD, never exact
  /// where the material is compressed).
  project_elements,
};

struct NewtonSettings {
  double tolerance = 1e-9;      ///< converged when ‖∇E‖₂ ≤ tolerance · force_scale (relative, > 0)
  int max_iterations = 100;     ///< Newton iterations, > 0
  double armijo = 1e-4;         ///< sufficient-decrease constant c in E(x + αd) ≤ E(x) + cα∇E·d
  int max_backtracks = 50;      ///< halvings of α before the line search fails
  Definiteness definiteness = Definiteness::adaptive_shift;
  /// Extra full Newton steps after convergence, each kept only if it lowers ‖∇E‖: drives x* to the
  /// round-off floor, for finite differences of x*(u). 0 for ordinary solves.
  int polish_iterations = 0;
};

struct NewtonReport {
  bool converged = false;
  int iterations = 0;           ///< Newton iterations taken (0 if x was already converged)
  double gradient_norm = 0.0;   ///< ‖∇E‖₂ at the returned x
  double energy = 0.0;          ///< E at the returned x
  double force_scale = 0.0;     ///< the scale the tolerance is relative to
  int factorizations = 0;       ///< numeric factorizations (shift retries included)
  double last_shift = 0.0;      ///< β of the last factorization (0: exact Hessian)
  std::vector<double> gradient_norms; ///< ‖∇E‖ before each iteration and at the end
  std::string message;          ///< why it stopped, in words
};

/// Minimizes E from x. On success x holds the minimizer; on failure x is left unchanged and the
/// report says why (non-finite start, line-search failure, factorization failure, iteration limit).
/// `solver` keeps the last factorization (of ∇²E at the last iterate before convergence).
NewtonReport minimize_newton(const Energy& energy, Eigen::VectorXd& x, SparseCholesky& solver,
                             Eigen::SparseMatrix<double>& hessian, const NewtonSettings& settings = {});

/// Reusable storage for repeated statics solves on one model (pattern, factorization).
struct StaticsWorkspace {
  explicit StaticsWorkspace(const Model& model);
  HessianLayout layout;
  Eigen::SparseMatrix<double> hessian;
  SparseCholesky solver;
};

/// Static equilibrium x*(u): Newton on E(x; u) warm-started from x (the previous solution).
NewtonReport solve_statics(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                           StaticsWorkspace& workspace, const NewtonSettings& settings = {});

} // namespace softmanip
