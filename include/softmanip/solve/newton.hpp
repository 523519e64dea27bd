#pragma once
/// @file solve/newton.hpp
/// Newton's method for x* = argmin_x E(x) with a backtracking (Armijo) line search, and statics
/// x*(u) = argmin_x E(x; u) on top of it.

#include "softmanip/energy/energy.hpp"
#include "softmanip/solve/linear_solver.hpp"

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace softmanip {

/// How an indefinite Hessian is made positive definite (docs/model.md, "Indefinite Hessians").
enum class Definiteness {
  /// Factor the exact Hessian; if CHOLMOD reports it indefinite, retry with H + βI, β growing
  /// ×10 from a scale-relative start. Near a stable equilibrium β = 0 and convergence is quadratic,
  /// and the last factorization is the exact Hessian (reusable for sensitivities; with factor reuse
  /// see NewtonReport::factor_state and NewtonSettings::factorize_at_solution).
  adaptive_shift,
  /// Project every element's d²Ψ/dF² onto the PSD cone before assembly (always SPD, never exact
  /// where the material is compressed).
  project_elements,
};

/// Whether a Newton iteration may solve with an older factorization instead of a new one.
enum class FactorReuse {
  /// Factorize the Hessian of every iterate (the textbook method; the exact last factorization).
  never,
  /// When a factorization costs more than a few solves (large problems, judged from CHOLMOD's
  /// flop and fill counts, never from clocks, so the result is deterministic): solve H d = −g by
  /// conjugate gradients preconditioned with the factorization already held — from an earlier
  /// iteration or an earlier solve — and refactorize only when that does not converge within a
  /// budget worth less than one factorization, or meets negative curvature.
  automatic,
  /// Like automatic, for any problem size (tests, measurements).
  always,
  /// Solve H d = −g with the held factorization as it is (a chord, or modified Newton, step: one
  /// back-substitution, linear convergence), shifted or not (H + βI is positive definite, so the
  /// step descends), factorizing only when none is held. For callers that refresh the
  /// factorization on their own schedule (live_ik.hpp).
  chord,
};

/// What the solver's factorization holds when minimize_newton returns.
enum class FactorState {
  none,         ///< no usable factorization
  solution,     ///< ∇²E at the returned x, unshifted: sensitivities need one back-substitution
  last_iterate, ///< ∇²E (+ last_shift·I) at the last iterate before the returned x
  older,        ///< an older Hessian (reused as preconditioner, or from before this solve)
};
const char* to_string(FactorState s);

/// What minimize_newton tells NewtonSettings::progress before each iteration.
struct NewtonProgress {
  int iteration = 0;          ///< the iteration about to run, 1-based
  int max_iterations = 0;     ///< NewtonSettings::max_iterations
  double gradient_norm = 0.0; ///< ‖∇E‖₂ at the current iterate (not yet ≤ threshold)
  double threshold = 0.0;     ///< tolerance × the forces acting at this iterate (NewtonReport::threshold)
  double energy = 0.0;        ///< E at the current iterate
  /// The solver has analyzed no pattern yet: this iteration's factorization includes the
  /// symbolic analysis (ordering, elimination tree), the costly part of a first solve.
  bool first_analysis = false;
};

struct NewtonSettings {
  /// Converged when the residual above round-off, ‖(|∇E_i| − φ_i)₊‖₂, is ≤ tolerance · loads at
  /// the iterate (relative, > 0; ForceScale in energy.hpp: φ the per-dof precision of ∇E, loads
  /// the forces acting there).
  double tolerance = 1e-9;
  int max_iterations = 100;     ///< Newton iterations, > 0
  double armijo = 1e-4;         ///< sufficient-decrease constant c in E(x + αd) ≤ E(x) + cα∇E·d
  int max_backtracks = 50;      ///< halvings of α before the line search fails
  Definiteness definiteness = Definiteness::adaptive_shift;
  /// Extra full Newton steps after convergence, each kept only if it lowers ‖∇E‖: drives x* to the
  /// round-off floor, for finite differences of x*(u). 0 for ordinary solves.
  int polish_iterations = 0;
  FactorReuse factor_reuse = FactorReuse::automatic;
  /// On convergence, make sure the solver holds the unshifted factorization of ∇²E at the returned
  /// x (FactorState::solution), refactorizing if the last one is of another iterate. For callers
  /// that solve with H(x*) next: solve_equilibrium sets it, so sensitivities are back-substitutions.
  bool factorize_at_solution = false;
  /// Called before each iteration with its number and ‖∇E‖ (progress reports of long solves; the
  /// library prints nothing itself). Empty by default. Runs on the solving thread, between
  /// iterations; an exception it throws ends the solve and propagates (x is left unchanged).
  std::function<void(const NewtonProgress&)> progress;
  /// Interactive use (the viewer's frames): a solve may stop early and be resumed by calling
  /// again from the x it returns. Before each iteration after the first, the solve stops
  /// (NewtonReport::interrupted, x = the last accepted iterate) when it has run `iterations`
  /// iterations in this call (0: no limit) or when the next one, taking as long as the longest so
  /// far, would end more than `seconds` after the call began. The first iteration always runs, so
  /// every call makes progress. The defaults never interrupt; a time budget makes the number of
  /// iterations per call depend on the clock (not for reproducible runs).
  struct Budget {
    double seconds = std::numeric_limits<double>::infinity();
    int iterations = 0;
  } budget;
};

/// Wall-clock seconds per phase of one minimize_newton call (steady_clock; for benchmarks).
struct NewtonTimings {
  double gradient = 0.0;      ///< ∇E at accepted iterates (assembly)
  double hessian = 0.0;       ///< ∇²E assembly
  double factorization = 0.0; ///< numeric factorizations, shift retries included
  double solve = 0.0;         ///< back-substitutions and conjugate-gradient iterations
  double line_search = 0.0;   ///< trial-point energies (and gradients in the round-off switch)
  double total = 0.0;         ///< the whole call
};

/// Why minimize_newton stopped without converging (NewtonReport::failure).
enum class NewtonFailure {
  none,                ///< converged, or interrupted by the budget
  start_not_finite,    ///< x has a non-finite entry
  start_inverted,      ///< a triangle of x is inverted (E = +∞)
  gradient_not_finite, ///< ∇E became non-finite
  hessian,             ///< no shift made the Hessian positive definite
  line_search,         ///< no step length in max_backtracks halvings lowered E enough
  iteration_limit,     ///< max_iterations reached
  pins_invert,         ///< exact pins invert triangles even from the spring solution
};
const char* to_string(NewtonFailure f);

struct NewtonReport {
  bool converged = false;
  NewtonFailure failure = NewtonFailure::none; ///< why not, when !converged and !interrupted
  /// Stopped by NewtonSettings::budget before converging: x holds the last accepted iterate (a
  /// lower energy than the start) and a new call from it continues the solve.
  bool interrupted = false;
  int iterations = 0;           ///< Newton iterations taken (0 if x was already converged)
  double gradient_norm = 0.0;   ///< ‖∇E‖₂ at the returned x
  double energy = 0.0;          ///< E at the returned x
  double residual = 0.0;        ///< ‖(|∇E_i| − φ_i)₊‖₂ at the returned x: the part of ‖∇E‖ above round-off
  double force_scale = 0.0;     ///< ForceScale::loads at the returned x: what the tolerance is relative to
  double roundoff_floor = 0.0;  ///< ‖φ‖₂ (ForceScale::roundoff) at the returned x
  double threshold = 0.0;       ///< the bar the residual was held to: tolerance · force_scale
  int factorizations = 0;       ///< numeric factorizations (shift retries included)
  double last_shift = 0.0;      ///< β of the last factorization (0: exact Hessian)
  int reused_factorizations = 0; ///< iterations solved by CG preconditioned with an older factorization
  int linear_iterations = 0;    ///< CG iterations over all iterations (0 without reuse)
  FactorState factor_state = FactorState::none;
  bool penalty_approach = false; ///< exact pins reached via a spring solution (one jump would invert)
  NewtonTimings timings;
  std::vector<double> gradient_norms; ///< ‖∇E‖ before each iteration and at the end
  std::string message;          ///< why it stopped, in words
};

/// Minimizes E from x. On success x holds the minimizer; when interrupted by the budget, the last
/// accepted iterate (report.interrupted); on failure x is left unchanged and the
/// report says why (non-finite start, line-search failure, factorization failure, iteration limit).
/// With exact pins (Energy::exact_pins) the pinned dofs are first put on their anchors; if that
/// jump would invert triangles, Newton first solves with the pins as springs and jumps from there
/// (report.penalty_approach; iterations and factorizations count both solves, the timings the
/// last).
/// `solver` keeps the last factorization: report.factor_state says of which Hessian. With
/// FactorReuse::never it is the last iterate's before convergence; with reuse it may be older.
NewtonReport minimize_newton(const Energy& energy, Eigen::VectorXd& x, SparseCholesky& solver,
                             Eigen::SparseMatrix<double>& hessian, const NewtonSettings& settings = {});

/// Assembles H = ∇²E(x) (the lower triangle, in the energy's layout) and factorizes H, or H + βI
/// when H is indefinite, β growing as in minimize_newton's adaptive shift. Returns β ≥ 0, or a
/// negative value when no shift makes it definite (non-finite entries). For callers that
/// interleave their own steps with Newton's (live_ik.hpp).
double factorize_hessian(const Energy& energy, const Eigen::VectorXd& x, SparseCholesky& solver,
                         Eigen::SparseMatrix<double>& hessian);

/// Reusable storage for repeated statics solves on one model (pattern, factorization).
struct StaticsWorkspace {
  explicit StaticsWorkspace(const Model& model);
  /// A copy with the same layout and a clone of the solver (no new layout or analysis).
  StaticsWorkspace(const StaticsWorkspace& other);
  StaticsWorkspace& operator=(const StaticsWorkspace&) = delete;
  HessianLayout layout;
  Eigen::SparseMatrix<double> hessian;
  SparseCholesky solver;
};

/// Static equilibrium x*(u): Newton on E(x; u) warm-started from x (the previous solution).
NewtonReport solve_statics(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                           StaticsWorkspace& workspace, const NewtonSettings& settings = {});

/// Whether a failed solve stalled far from equilibrium: it stopped at the iteration limit, in a
/// line search, on an indefinite Hessian, a non-finite gradient or at exact pins that invert, with
/// the residual above round-off (NewtonReport::residual) larger than both 10⁻³ of the forces
/// acting (NewtonReport::force_scale) and the round-off floor ‖φ‖₂. Such a solve is a hard
/// nonlinear problem (a soft body folding, a large move) that load steps usually get through; a
/// solve that failed below either bound is at its round-off floor, where more load steps cannot
/// help and a looser tolerance or more iterations can. False for converged or interrupted solves
/// and for failures of the start state.
bool stalled_far_from_equilibrium(const NewtonReport& r);

/// Statics reached in load steps, for loads too large for one Newton solve from rest.
struct SteppedStatics {
  /// One report per step solved; fewer than the steps asked for when step steps.size() failed.
  /// Automatic steps: the converged steps, then the failed one if the continuation gave up.
  std::vector<NewtonReport> steps;
  std::vector<double> load_factors; ///< the load factor of each entry of steps
  bool converged = false; ///< every step converged (x holds the equilibrium at full load)
  int iterations = 0;     ///< Newton iterations over all solves, failed attempts included
  /// Automatic continuation ran (solve_statics_continued): one solve of the full load stalled far
  /// from equilibrium, and `steps` are the load steps that replaced it.
  bool automatic = false;
  int rejected_steps = 0; ///< automatic: failed attempts retried with half the increment (the full-load one included)
  double load_factor = 0.0; ///< the largest load factor at equilibrium (1 when converged)
  /// Automatic: why one solve did not do (the full-load solve's message); on failure, why the
  /// continuation gave up, with the load factor it reached.
  std::string message;
};

/// Static equilibrium x*(u) under the full load, reached through `steps` ≥ 1 equilibria: step
/// k = 1 … steps solves at the load factor s = k/steps, with the external force (gravity and
/// loads) scaled to s·f and every control to s·u (handle moves, cable tensions, cavity
/// pressures; u = 0 and f = 0 is the rest state), warm-started from step k − 1. One step is
/// solve_statics. On failure x is left unchanged and the last report says why. Throws
/// std::invalid_argument if steps < 1.
SteppedStatics solve_statics_in_steps(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                                      StaticsWorkspace& workspace, int steps, const NewtonSettings& settings = {});

/// Bounds of the automatic continuation (solve_statics_continued).
struct ContinuationSettings {
  /// The smallest load-factor increment tried (relative to the full load, > 0): below it the
  /// continuation gives up at the load factor it reached.
  double min_increment = 1e-4;
  int max_attempts = 200; ///< load steps tried in all, failed ones included (> 0)
  /// Solve the full load in one go first (false: the caller has just seen that solve stall far
  /// from equilibrium, and the load steps start at once).
  bool full_load_first = true;
};

/// Static equilibrium x*(u) with automatic continuation: solve_statics from x first; only when
/// that stalls far from equilibrium (stalled_far_from_equilibrium) does it back off into load
/// steps by itself. From the rest state at load factor s = 0 (u = 0, f = 0: Model::rest is that
/// equilibrium), with the load scaled as in solve_statics_in_steps, it tries s + Δ warm-started
/// from the last equilibrium: Δ starts at ½ (the whole load just failed), halves on every failure
/// (retried from the last converged s) and doubles on every success, capped at 1 − s; the step
/// to s = 1 is solved with u and f exactly. It gives up when Δ falls below
/// settings.min_increment or after max_attempts steps, with a message naming the load factor
/// reached. Everything depends on counts only, never on clocks: the result is deterministic.
/// On success x holds the equilibrium; on failure x is left unchanged. A failure that is not far
/// from equilibrium (a round-off floor, a bad start) is returned as it is: load steps cannot help.
SteppedStatics solve_statics_continued(const Model& model, const Eigen::VectorXd& u, Eigen::VectorXd& x,
                                       StaticsWorkspace& workspace, const NewtonSettings& settings = {},
                                       const ContinuationSettings& continuation = {});

} // namespace softmanip
