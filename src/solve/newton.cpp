#include "softmanip/solve/newton.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace softmanip {

const char* to_string(FactorState s) {
  switch (s) {
  case FactorState::none: return "none";
  case FactorState::solution: return "solution";
  case FactorState::last_iterate: return "last iterate";
  case FactorState::older: return "older";
  }
  return "?";
}

const char* to_string(NewtonFailure f) {
  switch (f) {
  case NewtonFailure::none: return "none";
  case NewtonFailure::start_not_finite: return "start not finite";
  case NewtonFailure::start_inverted: return "start inverted";
  case NewtonFailure::gradient_not_finite: return "gradient not finite";
  case NewtonFailure::hessian: return "Hessian";
  case NewtonFailure::line_search: return "line search";
  case NewtonFailure::iteration_limit: return "iteration limit";
  case NewtonFailure::pins_invert: return "exact pins invert";
  }
  return "?";
}

bool stalled_far_from_equilibrium(const NewtonReport& r) {
  if (r.converged || r.interrupted) return false;
  switch (r.failure) {
  case NewtonFailure::gradient_not_finite: return true; // ∇E overflowed: as far as it gets
  case NewtonFailure::hessian:
  case NewtonFailure::line_search:
  case NewtonFailure::iteration_limit:
  case NewtonFailure::pins_invert: break;
  default: return false;
  }
  // An unbalanced force of more than 0.1 % of the forces acting, and above round-off.
  return !(r.residual <= std::max(1e-3 * r.force_scale, r.roundoff_floor));
}

namespace {

/// Relative size below which an energy difference is indistinguishable from round-off.
constexpr double kRoundoff = 1e-10;

using Clock = std::chrono::steady_clock;

/// Adds the wall time of its scope to a counter.
class Timer {
public:
  explicit Timer(double& total) : total_(total), start_(Clock::now()) {}
  ~Timer() { total_ += std::chrono::duration<double>(Clock::now() - start_).count(); }
  Timer(const Timer&) = delete;
  Timer& operator=(const Timer&) = delete;

private:
  double& total_;
  Clock::time_point start_;
};

/// Factorizes H, or H + βI when H is indefinite (inertia correction as in IPOPT): the exact H is
/// always tried first so that β returns to 0 near a stable equilibrium; on failure β starts at
/// max(β_min, β_prev/3) — the last shift is a good guess within one solve — and grows ×8.
/// β_min is relative to the diagonal's magnitude. Returns false only for non-finite entries.
bool factorize_definite(const Eigen::SparseMatrix<double>& H, SparseCholesky& solver, const HessianLayout& layout,
                        double& previous_shift, NewtonReport& report) {
  Timer timer(report.timings.factorization);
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

// ---- conjugate gradients preconditioned with an older factorization --------------------------

/// y = A v for a symmetric A stored as its lower triangle (CSC). Fixed summation order.
void symmetric_lower_times(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& v, Eigen::VectorXd& y) {
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* val = A.valuePtr();
  y.setZero(A.rows());
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    double yj = 0.0;
    const double vj = v[j];
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      const int i = inner[k];
      y[i] += val[k] * vj;
      if (i != j) yj += val[k] * v[i];
    }
    y[j] += yj;
  }
}

/// Cost model of one reuse decision, in seconds of a nominal machine, from counts only (so that
/// the iterates never depend on timing). Fitted on the development machine (Kernel benchmarks,
/// docs/performance.md): a supernodal factorization costs ≈ flops / 16 GFlop/s (BLAS-3, one
/// thread) plus ≈ 2 µs per supernode, a simplicial one flops / 2.5 GFlop/s; a CG iteration is
/// memory bound: the two triangular solves stream L twice (16 bytes per nonzero) at ≈ 13 GB/s
/// while that fits in the last-level cache (≤ 32 MB) and ≈ 7 GB/s beyond, the product streams H
/// (12 bytes per nonzero) and the vector updates ≈ 80 bytes per row at ≈ 7 GB/s. At 17k triangles:
/// factorization 7.2 ms (model 6.9), CG iteration 1.35 ms (model 1.45); at 200k 154 ms (195) and
/// 42 ms (40).
struct ReuseBudget {
  int max_iterations = 0; ///< CG iterations allowed per Newton iteration; 0: do not try
};

ReuseBudget reuse_budget(const SparseCholesky& solver, const Eigen::SparseMatrix<double>& H, FactorReuse reuse) {
  if (reuse == FactorReuse::never) return {};
  if (reuse == FactorReuse::always) return {25};
  const double factor_seconds = solver.supernodal()
                                    ? solver.factorization_flops() / 16e9 + 2e-6 * solver.supernodes()
                                    : solver.factorization_flops() / 2.5e9;
  // Two passes over L per solve: 8 bytes per nonzero each in double, 4 with the single-precision
  // preconditioner (SparseCholesky::precondition).
  const double factor_bytes = (solver.single_precision_preconditioner() ? 8.0 : 16.0) * solver.factor_nonzeros();
  // A split solve (two subtrees on two threads, SparseCholesky::split_solve) streams ≈ 1.8× faster.
  const double bandwidth = (factor_bytes <= 32e6 ? 13e9 : 7e9) * (solver.split_solve() ? 1.8 : 1.0);
  const double iteration_seconds = factor_bytes / bandwidth + (12.0 * H.nonZeros() + 80.0 * H.rows()) / 7e9;
  // Spend at most one factorization's worth on an attempt; CG gives up early when its observed
  // rate says it will not make it (preconditioned_cg), so a failed attempt usually costs less.
  // Fewer than 2 iterations never pay.
  const int m = static_cast<int>(factor_seconds / std::max(iteration_seconds, 1e-300));
  return {m >= 2 ? std::min(m, 25) : 0};
}

struct CgWork {
  Eigen::VectorXd r, z, p, q;
};

/// Solves H d = b (H the current Hessian, lower CSC) by conjugate gradients preconditioned with
/// `solver`'s factorization, from d = 0, until ‖r‖ ≤ tolerance. Returns the iterations taken, or
/// −1 if it did not converge within max_iterations, predicts from its observed contraction rate
/// that it will not (checked from the second iteration on), or met non-positive curvature (H not
/// SPD along a search direction) — the caller then refactorizes.
int preconditioned_cg(const Eigen::SparseMatrix<double>& H, const SparseCholesky& solver, const Eigen::VectorXd& b,
                      double tolerance, int max_iterations, Eigen::VectorXd& d, CgWork& w) {
  d.setZero(b.size());
  w.r = b;
  const double r0 = w.r.norm();
  solver.precondition(w.r, w.z);
  w.p = w.z;
  double rz = w.r.dot(w.z);
  for (int k = 1; k <= max_iterations; ++k) {
    symmetric_lower_times(H, w.p, w.q);
    const double curvature = w.p.dot(w.q);
    if (!(curvature > 0.0) || !(rz > 0.0)) return -1;
    const double alpha = rz / curvature;
    d += alpha * w.p;
    w.r -= alpha * w.q;
    const double rnorm = w.r.norm();
    if (rnorm <= tolerance) return k;
    if (k >= 2) { // geometric extrapolation of the residual history
      const double rate = std::pow(rnorm / r0, 1.0 / k);
      if (!(rate < 1.0) || k + std::log(tolerance / rnorm) / std::log(rate) > max_iterations) return -1;
    }
    solver.precondition(w.r, w.z);
    const double rz_next = w.r.dot(w.z);
    w.p = w.z + (rz_next / rz) * w.p;
    rz = rz_next;
  }
  return -1;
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

/// Everything one minimize_newton call keeps between iterations (allocated once per call).
struct NewtonState {
  Eigen::VectorXd x, g, d, rhs, trial, g_trial;
  ForceScale scale; ///< at x (its round-off floors also judge trial points: they vary only with |x|)
  CgWork cg;
  double E = 0.0;
  double previous_shift = 0.0;
  int factor_iteration = -1; ///< Newton iteration whose Hessian `solver` holds; 0: from before this call
};

/// Whether this iteration is a chord step (FactorReuse::chord with a factorization held). It takes
/// the held factorization even when shifted: H + βI is positive definite, so its step descends,
/// and the caller chose to refresh it on its own schedule. It needs no Hessian.
bool chord_step(const NewtonSettings& s, const NewtonState& st, const SparseCholesky& solver) {
  return s.factor_reuse == FactorReuse::chord && st.factor_iteration >= 0 && solver.factorized();
}

/// The Newton direction of iteration r.iterations: a chord step, or by CG on the held
/// factorization when that pays and converges, otherwise by a new factorization. False when H
/// cannot be made definite.
bool newton_direction(const Energy& energy, SparseCholesky& solver, const Eigen::SparseMatrix<double>& H,
                      const NewtonSettings& s, double threshold, NewtonState& st, NewtonReport& r) {
  st.rhs = -st.g;
  if (chord_step(s, st, solver)) {
    Timer timer(r.timings.solve);
    solver.solve(st.rhs, st.d);
    ++r.reused_factorizations;
    return true;
  }
  // Only an unshifted factorization is reused by CG: it says the Hessian was positive definite
  // where it was made, so nearby Hessians likely are too. After a shifted one (indefinite Hessian,
  // far from equilibrium) CG could return the huge Newton step of an indefinite matrix; the shift
  // is the safer regularization there, so Newton refactorizes until β is back to 0.
  const bool reusable = st.factor_iteration >= 0 && solver.factorized() && solver.shift() == 0.0;
  const ReuseBudget budget = reusable ? reuse_budget(solver, H, s.factor_reuse) : ReuseBudget{};
  if (budget.max_iterations > 0) {
    // Inexact Newton with forcing term η = min(0.01, ‖g‖/s_F) (s_F the force scale): quadratic
    // convergence, and no more Newton iterations than with exact solves (each costs an assembly
    // and a line search, about as much as a CG iteration here); never tighter than needed to land
    // below the convergence threshold.
    const double gnorm = r.gradient_norm;
    const double eta = std::min(0.01, gnorm / std::max(r.force_scale, threshold));
    const double tolerance = std::max(eta * gnorm, 0.5 * threshold);
    Timer timer(r.timings.solve);
    const int k = preconditioned_cg(H, solver, st.rhs, tolerance, budget.max_iterations, st.d, st.cg);
    if (k > 0) {
      r.linear_iterations += k;
      ++r.reused_factorizations;
      return true;
    }
  }
  if (!factorize_definite(H, solver, energy.layout(), st.previous_shift, r)) return false;
  st.factor_iteration = r.iterations;
  Timer timer(r.timings.solve);
  solver.solve(st.rhs, st.d);
  return true;
}

/// Whether a residual g_new is progress over g: less of it above round-off (ForceScale::residual)
/// or, where both are at the floor, a smaller norm.
bool lowers_residual(const ForceScale& scale, const Eigen::VectorXd& g_new, const Eigen::VectorXd& g) {
  const double a = scale.residual(g_new), b = scale.residual(g);
  return a < b || (a <= b && g_new.norm() < g.norm());
}

/// The round-off switch (docs/model.md §7): near the solution the predicted decrease −∇E·d falls
/// below the round-off of E itself, and comparing energies becomes noise. There the full step is
/// judged by the gradient norm. Returns true if it took the step.
bool try_full_step_by_gradient(const Energy& energy, double slope, NewtonState& st, NewtonReport& r) {
  if (std::abs(slope) > kRoundoff * (std::abs(st.E) + 1.0 + st.scale.energy)) return false;
  Timer timer(r.timings.line_search);
  st.trial = st.x + st.d;
  const double E_trial = energy.value(st.trial);
  if (!std::isfinite(E_trial)) return false;
  energy.gradient(st.trial, st.g_trial);
  if (!lowers_residual(st.scale, st.g_trial, st.g)) return false;
  st.x.swap(st.trial);
  st.g.swap(st.g_trial);
  st.E = E_trial;
  return true;
}

/// Extra full Newton steps with the exact Hessian, each kept only if it lowers ‖∇E‖.
void polish(const Energy& energy, SparseCholesky& solver, Eigen::SparseMatrix<double>& H, const NewtonSettings& s,
            NewtonState& st, NewtonReport& r) {
  for (int k = 0; k < s.polish_iterations; ++k) {
    energy.hessian(st.x, H, false);
    ++r.factorizations;
    if (!solver.factorize(H)) { // the caller sees !solver.factorized()
      st.factor_iteration = -1;
      break;
    }
    r.last_shift = 0.0;
    st.factor_iteration = r.iterations + 1; // the Hessian of the current x: the solution if kept
    solver.solve(st.g, st.d);
    st.trial = st.x - st.d;
    if (!std::isfinite(energy.value(st.trial))) break;
    energy.gradient(st.trial, st.g_trial);
    if (!lowers_residual(st.scale, st.g_trial, st.g)) break;
    st.x.swap(st.trial);
    st.g.swap(st.g_trial);
    st.factor_iteration = r.iterations; // now the Hessian of the previous x
    st.scale = energy.force_scale(st.x);
    r.gradient_norm = st.g.norm();
    r.residual = st.scale.residual(st.g);
    r.energy = energy.value(st.x);
    r.gradient_norms.push_back(r.gradient_norm);
  }
}

/// Makes the held factorization the unshifted Hessian at the solution, if it is not already.
void factorize_at_solution(const Energy& energy, SparseCholesky& solver, Eigen::SparseMatrix<double>& H,
                           NewtonState& st, NewtonReport& r) {
  if (st.factor_iteration == r.iterations + 1 && solver.factorized() && r.last_shift == 0.0) return;
  {
    Timer timer(r.timings.hessian);
    energy.hessian(st.x, H, false);
  }
  Timer timer(r.timings.factorization);
  ++r.factorizations;
  st.factor_iteration = solver.factorize(H) ? r.iterations + 1 : -1;
  r.last_shift = 0.0;
}

/// factor_iteration == iterations + 1 marks a factorization made at the returned x, which only
/// polish and factorize_at_solution make, always of the exact, unshifted Hessian.
FactorState factor_state(const SparseCholesky& solver, const NewtonState& st, const NewtonReport& r) {
  if (!solver.factorized() || st.factor_iteration < 0) return FactorState::none;
  if (st.factor_iteration == r.iterations + 1) return FactorState::solution;
  if (st.factor_iteration == r.iterations && r.iterations > 0) return FactorState::last_iterate;
  return FactorState::older;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// Whether NewtonSettings::budget stops the solve before its next iteration (never the first).
bool interrupt(const NewtonSettings& s, int iterations_here, Clock::time_point start, double longest_iteration) {
  if (iterations_here == 0) return false;
  if (s.budget.iterations > 0 && iterations_here >= s.budget.iterations) return true;
  return seconds_since(start) + longest_iteration > s.budget.seconds;
}

NewtonReport minimize_from(const Energy& energy, Eigen::VectorXd& x, SparseCholesky& solver,
                           Eigen::SparseMatrix<double>& H, const NewtonSettings& s) {
  NewtonReport r;
  Timer total(r.timings.total);
  double threshold = 0.0;
  if (!x.allFinite()) {
    r.message = "start state is not finite";
    r.failure = NewtonFailure::start_not_finite;
    return r;
  }
  NewtonState st;
  const auto total_start = Clock::now();
  int iterations_here = 0;       // this call's iterations (the budget counts these)
  double longest_iteration = 0.0; // seconds, the budget's estimate of the next one
  st.x = x;
  st.factor_iteration = solver.factorized() ? 0 : -1; // whatever an earlier solve left
  // The shift an earlier solve needed is a good first guess for this one's (a drag through an
  // indefinite region: without it every call climbs ×8 from β_min again, 8–9 factorizations).
  st.previous_shift = solver.factorized() ? solver.shift() : 0.0;
  st.E = energy.value(st.x);
  if (!std::isfinite(st.E)) {
    r.message = "start state has an inverted triangle (energy is infinite)";
    r.failure = NewtonFailure::start_inverted;
    return r;
  }
  {
    Timer timer(r.timings.gradient);
    energy.gradient(st.x, st.g);
  }
  for (;;) {
    r.gradient_norms.push_back(st.g.norm());
    r.gradient_norm = r.gradient_norms.back();
    r.energy = st.E;
    if (!std::isfinite(r.gradient_norm)) {
      r.message = "gradient became non-finite";
      r.failure = NewtonFailure::gradient_not_finite;
      return r;
    }
    // The forces at this iterate set the bar (ForceScale): the loads, reactions and inertia
    // acting now, floored at the precision ∇E can be evaluated with here.
    st.scale = energy.force_scale(st.x);
    r.force_scale = st.scale.loads;
    r.roundoff_floor = st.scale.roundoff.norm();
    r.residual = st.scale.residual(st.g);
    r.threshold = threshold = s.tolerance * st.scale.loads;
    // The round-off floors excuse a residual only once Newton has stepped: at the start state a
    // residual below them may still be a coherent load on a soft mode (a stiff body on soft
    // springs), which one Newton step resolves and no floor can tell from noise.
    if (r.residual <= threshold && (r.iterations > 0 || r.gradient_norm <= threshold)) break;
    if (r.iterations >= s.max_iterations) {
      std::ostringstream m;
      m << "no convergence in " << s.max_iterations << " Newton iterations (|grad E| = " << r.gradient_norm;
      if (r.residual < r.gradient_norm) m << ", " << r.residual << " of it above round-off,";
      m << " > " << threshold << " = tolerance x forces acting " << r.force_scale << ")";
      r.message = m.str();
      r.failure = NewtonFailure::iteration_limit;
      return r;
    }
    if (interrupt(s, iterations_here, total_start, longest_iteration)) {
      r.interrupted = true;
      std::ostringstream m;
      m << "interrupted by its budget after " << iterations_here << " iterations (|grad E| = " << r.gradient_norm
        << " > " << threshold << ")";
      r.message = m.str();
      x = st.x;
      return r;
    }
    const auto iteration_start = Clock::now();
    ++r.iterations;
    ++iterations_here;
    if (s.progress) {
      NewtonProgress p;
      p.iteration = r.iterations;
      p.max_iterations = s.max_iterations;
      p.gradient_norm = r.gradient_norm;
      p.threshold = threshold;
      p.energy = st.E;
      p.first_analysis = solver.symbolic_analyses() == 0;
      s.progress(p);
    }
    if (!chord_step(s, st, solver)) {
      Timer timer(r.timings.hessian);
      energy.hessian(st.x, H, s.definiteness == Definiteness::project_elements);
    }
    if (!newton_direction(energy, solver, H, s, threshold, st, r)) {
      r.message = "Hessian could not be made positive definite (non-finite entries or shift limit)";
      r.failure = NewtonFailure::hessian;
      return r;
    }
    const double slope = st.g.dot(st.d);
    if (try_full_step_by_gradient(energy, slope, st, r)) {
      longest_iteration = std::max(longest_iteration, seconds_since(iteration_start));
      continue;
    }
    LineSearchResult ls;
    {
      Timer timer(r.timings.line_search);
      ls = backtrack(energy, st.x, st.d, st.E, slope, s, st.trial);
    }
    if (!ls.ok) {
      std::ostringstream m;
      m << "line search failed after " << s.max_backtracks << " halvings at iteration " << r.iterations
        << " (|grad E| = " << r.gradient_norm << ")";
      r.message = m.str();
      r.failure = NewtonFailure::line_search;
      return r;
    }
    st.x.swap(st.trial);
    st.E = ls.energy;
    {
      Timer timer(r.timings.gradient);
      energy.gradient(st.x, st.g);
    }
    longest_iteration = std::max(longest_iteration, seconds_since(iteration_start));
  }
  polish(energy, solver, H, s, st, r);
  if (s.factorize_at_solution) factorize_at_solution(energy, solver, H, st, r);
  r.factor_state = factor_state(solver, st, r);
  r.converged = true;
  std::ostringstream m;
  m << "converged in " << r.iterations << " iterations";
  r.message = m.str();
  x = st.x;
  return r;
}

} // namespace

NewtonReport minimize_newton(const Energy& energy, Eigen::VectorXd& x, SparseCholesky& solver,
                             Eigen::SparseMatrix<double>& H, const NewtonSettings& s) {
  if (!energy.exact_pins()) return minimize_from(energy, x, solver, H, s);
  // Exact pins: Newton runs on the constraint set, so the pinned dofs first jump to their anchors.
  // When that inverts triangles (a large handle move), the pins are first approached as springs:
  // the penalty solution is within reaction / k of the anchors, and the jump from there is tiny.
  Eigen::VectorXd y = x;
  energy.place_pinned(y);
  NewtonReport approach;
  const bool approached = x.allFinite() && !std::isfinite(energy.value(y));
  if (approached) {
    y = x;
    approach = minimize_from(energy.with_penalty_pins(), y, solver, H, s);
    if (approach.interrupted) {
      // The spring iterate is a valid resumption point: the next call approaches from there.
      approach.penalty_approach = true;
      approach.message = "approaching the exact pins by springs: " + approach.message;
      x = y;
      return approach;
    }
    if (!approach.converged) {
      approach.message = "approaching the exact pins by springs: " + approach.message;
      return approach;
    }
    energy.place_pinned(y);
    if (!std::isfinite(energy.value(y))) {
      approach.converged = false;
      approach.message = "the exact pins invert triangles even from the spring solution";
      approach.failure = NewtonFailure::pins_invert;
      return approach;
    }
  }
  NewtonSettings rest = s; // the approach spent part of the budget
  if (approached && rest.budget.iterations > 0)
    rest.budget.iterations = std::max(1, rest.budget.iterations - approach.iterations);
  if (approached) rest.budget.seconds -= approach.timings.total;
  NewtonReport r = minimize_from(energy, y, solver, H, approached ? rest : s);
  r.iterations += approach.iterations;
  r.factorizations += approach.factorizations;
  r.reused_factorizations += approach.reused_factorizations;
  r.linear_iterations += approach.linear_iterations;
  r.penalty_approach = approached;
  if (r.converged || r.interrupted) x = y;
  return r;
}

double factorize_hessian(const Energy& energy, const Eigen::VectorXd& x, SparseCholesky& solver,
                         Eigen::SparseMatrix<double>& H) {
  energy.hessian(x, H, false);
  NewtonReport report; // factorize_definite's counters; only the shift is returned
  double previous_shift = 0.0;
  return factorize_definite(H, solver, energy.layout(), previous_shift, report) ? report.last_shift : -1.0;
}

StaticsWorkspace::StaticsWorkspace(const Model& model) : layout(make_hessian_layout(model)), hessian(layout.matrix) {}
StaticsWorkspace::StaticsWorkspace(const StaticsWorkspace& other)
    : layout(other.layout), hessian(other.hessian), solver(other.solver.clone()) {}

NewtonReport solve_statics(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                           StaticsWorkspace& ws, const NewtonSettings& settings) {
  const Energy energy(model, ws.layout, u);
  return minimize_newton(energy, x, ws.solver, ws.hessian, settings);
}

namespace {

/// Statics at the load factor s ∈ (0, 1]: the external force s·f (in `scaled`, a copy of model)
/// and the control s·u; s = 1 is the model and u themselves.
NewtonReport solve_at_load_factor(const Model& model, Model& scaled, const Eigen::VectorXd& u, double s,
                                  Eigen::VectorXd& x, StaticsWorkspace& ws, const NewtonSettings& settings) {
  if (s == 1.0) return solve_statics(model, u, x, ws, settings);
  scaled.external_force = s * model.external_force;
  const Eigen::VectorXd us = s * u;
  const Energy energy(scaled, ws.layout, us);
  return minimize_newton(energy, x, ws.solver, ws.hessian, settings);
}

std::string load_factor_text(double s) {
  std::ostringstream m;
  m << std::setprecision(6) << s;
  return m.str();
}

} // namespace

SteppedStatics solve_statics_in_steps(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                                      StaticsWorkspace& ws, int steps, const NewtonSettings& settings) {
  if (steps < 1) throw std::invalid_argument("solve_statics_in_steps: steps must be at least 1");
  SteppedStatics result;
  Model scaled = steps > 1 ? model : Model{}; // the same layout; only the external force changes per step
  Eigen::VectorXd y = x;
  for (int k = 1; k <= steps; ++k) {
    const double s = k == steps ? 1.0 : static_cast<double>(k) / steps;
    result.steps.push_back(solve_at_load_factor(model, scaled, u, s, y, ws, settings));
    result.load_factors.push_back(s);
    result.iterations += result.steps.back().iterations;
    if (!result.steps.back().converged) return result;
    result.load_factor = s;
  }
  result.converged = true;
  x = y;
  return result;
}

SteppedStatics solve_statics_continued(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                                       StaticsWorkspace& ws, const NewtonSettings& settings,
                                       const ContinuationSettings& c) {
  if (!(c.min_increment > 0.0 && c.min_increment <= 1.0) || c.max_attempts < 1)
    throw std::invalid_argument("solve_statics_continued: min_increment must lie in (0, 1] and max_attempts be positive");
  SteppedStatics result;
  Eigen::VectorXd y = x;
  NewtonReport full;
  if (c.full_load_first) {
    full = solve_statics(model, u, y, ws, settings);
    result.iterations = full.iterations;
  } else {
    full.failure = NewtonFailure::iteration_limit; // stands for the caller's stalled solve
    full.residual = std::numeric_limits<double>::infinity();
    full.message = "the caller's solve of the full load";
  }
  if (full.converged || !stalled_far_from_equilibrium(full)) {
    result.converged = full.converged;
    result.load_factor = full.converged ? 1.0 : 0.0;
    result.steps.push_back(std::move(full));
    result.load_factors.push_back(1.0);
    if (result.converged) x = y;
    return result;
  }
  result.automatic = true;
  result.rejected_steps = 1;
  const std::string why = c.full_load_first
                              ? "one solve of the full load stalled far from equilibrium (" + full.message + ")"
                              : std::string("one solve of the full load stalled far from equilibrium");
  Model scaled = model;
  Eigen::VectorXd base = model.rest; // the equilibrium at load factor 0 (no load, no control)
  double s = 0.0, delta = 0.5;       // the whole load (Δ = 1) has just failed
  for (int attempts = 0;; ++attempts) {
    if (attempts >= c.max_attempts) {
      result.message = why + "; automatic load steps gave up after " + std::to_string(attempts) +
                       " steps at load factor " + load_factor_text(s);
      return result;
    }
    const double next = delta >= 1.0 - s ? 1.0 : s + delta;
    y = base;
    NewtonReport r = solve_at_load_factor(model, scaled, u, next, y, ws, settings);
    result.iterations += r.iterations;
    if (r.converged) {
      base.swap(y);
      s = next;
      result.steps.push_back(std::move(r));
      result.load_factors.push_back(s);
      result.load_factor = s;
      if (s == 1.0) break;
      delta = std::min(2.0 * delta, 1.0);
      continue;
    }
    ++result.rejected_steps;
    const bool interrupted = r.interrupted;
    delta *= 0.5;
    if (interrupted || delta < c.min_increment) {
      std::ostringstream m;
      m << why << "; automatic load steps reached load factor " << load_factor_text(s) << " in "
        << result.steps.size() << " steps, and the step to " << load_factor_text(next)
        << (interrupted ? " was interrupted by its budget"
                        : " failed, and a smaller increment would be below the minimum (" +
                              load_factor_text(c.min_increment) + " of the load)")
        << ": " << r.message;
      result.steps.push_back(std::move(r));
      result.load_factors.push_back(next);
      result.message = m.str();
      return result;
    }
  }
  result.converged = true;
  result.message = why + "; reached the full load in " + std::to_string(result.steps.size()) + " automatic load steps";
  x = base;
  return result;
}

} // namespace softmanip
