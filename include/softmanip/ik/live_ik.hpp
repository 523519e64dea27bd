#pragma once
/// @file ik/live_ik.hpp
/// Manipulation at interactive rates: the controls u and the configuration x advance together,
/// a bounded amount of work per call, so that a frame of a viewer never waits for a whole
/// equilibrium (solve_ik and ik_iterate solve statics to convergence for every trial).
///
/// One sub-step at (u, x), with x near — not necessarily at — the equilibrium x*(u):
///   1. one Newton iteration of statics at fixed u:  x ← x + α d,  H d = −∇E(x; u)
///      (H = ∇²E(x), shifted by βI where indefinite; α from the Armijo line search);
///   2. the sensitivity with that factorization:  D = H⁻¹ ∂F/∂u  (= dx*/du at an equilibrium);
///   3. a damped Gauss–Newton (Levenberg–Marquardt) step of O = ½‖r‖² linearized through D,
///        (JᵀJ + λ diag JᵀJ) Δu = −Jᵀ r,   J = (∂r/∂x) D,
///      on the controls not held at a bound, u + Δu projected onto the bounds;
///   4. the predictor  u ← u + Δu,  x ← x + D Δu  (Δu halved until no triangle inverts).
/// Each sub-step costs at most one Hessian assembly and factorization — none where it reuses the
/// held factorization (chord steps, LiveIkSettings::max_factor_age and ::background) — and two
/// back-substitutions (Newton's and the predictor's; without the regularizer the Jacobian comes
/// from the features' adjoint, 2F back-substitutions once per factorization, with it m more). A sub-step that factorized ends after step 1 when steps 2–4 would overrun
/// the budget; the next call goes on from there.
/// A fixed point has ∇E(x; u) = 0 (x = x*(u)) and Jᵀ r = 0: the optimality condition of the
/// batch Gauss–Newton optimizer. The state is *settled* when a sub-step finds statics converged
/// (NewtonSettings::tolerance) before any step and either O < IkSettings::tolerance or no damped
/// step promises a decrease above 1e-10 O (stationary: unreachable targets, or bounds); then x is
/// an equilibrium of u, and further calls return at once until the targets change.
///
/// An equilibrium found to be a saddle (∇²E indefinite there) is pushed off by 1e-3 element
/// sizes, and statics descends to a stable one: the body snaps.
///
/// A control step is undone, and retried with 4–10× the damping, when the objective after the
/// following Newton iteration is more than twice the one before it (plus IkSettings::tolerance),
/// or when statics cannot follow.
///
/// The regularizer and its continuation work as in the batch optimizer: a change of targets
/// restarts at the given weight, and each settled stage moves to the next weight.

#include "softmanip/ik/ik.hpp"

#include <memory>
#include <string>

namespace softmanip {

struct LiveIkSettings {
  /// Work per live_ik_step call [s]: sub-steps run while the next one (estimated by the recent ones
  /// of its kind, with or without a new factorization) ends within it. The first sub-step always runs. +∞ with max_substeps for
  /// reproducible runs.
  double seconds = 0.010;
  int max_substeps = 0;      ///< at most this many sub-steps per call (0: no limit but the time)
  double damping = 1e-6;     ///< initial λ, relative to the diagonal of JᵀJ
  int max_halvings = 20;     ///< halvings of Δu when the predictor inverts a triangle
  /// Where a factorization costs more than a quarter of `seconds`, sub-steps reuse it (chord
  /// steps, FactorReuse::chord) up to this many times in all, or until a step is poorly predicted.
  int max_factor_age = 20;
  /// Make those refactorizations on a worker thread (std::async) while the sub-steps go on with
  /// the held factorization, and take each over when it is done: no call waits for a
  /// factorization but the first. Off by default (the library starts no thread unasked); the
  /// viewer turns it on. The model must outlive the state; destroying the state waits for the
  /// worker.
  bool background = false;
};

/// A refactorization running beside the sub-steps (LiveIkSettings::background; live_ik.cpp).
struct LiveIkBackground;

/// The live optimizer's state (plain data; the viewer keeps one across frames).
struct LiveIkState {
  Eigen::VectorXd u;         ///< controls (within the model's bounds)
  Eigen::VectorXd x;         ///< configuration: x*(u) when `equilibrium`, a prediction of it otherwise
  std::unique_ptr<StaticsWorkspace> workspace; ///< layout, analysis and the last factorization
  std::vector<Eigen::Vector2d> targets;        ///< the targets the state last stepped toward
  double weight = 0.0;       ///< regularizer weight of the current stage
  int stage = 0;             ///< continuation stage
  double damping = 1e-6;     ///< Levenberg–Marquardt λ
  double objective = 0.0;    ///< O (regularizer included) at x, after the last Newton iteration
  double target_objective = 0.0; ///< ½ Σ ‖s_f − t_f‖² at x
  bool equilibrium = false;  ///< x = x*(u): statics converged and u did not move since
  bool settled = false;      ///< equilibrium, and the targets reached or stationary (see the file comment)
  bool reached = false;      ///< settled with target_objective < IkSettings::tolerance
  std::string message;       ///< what the last sub-step did or why it failed
  // Gain-ratio bookkeeping: O before the last control step, what its model predicted, and what
  // it was made for; the state before it, restored when the step fails (rejected).
  double base_objective = 0.0, predicted_objective = 0.0;
  bool pending_ratio = false;
  std::vector<Eigen::Vector2d> step_targets;
  double step_weight = 0.0;
  Eigen::VectorXd u_before, x_before;
  int rejected_steps = 0;    ///< control steps undone since the start (overshoot or statics failure)
  bool factor_at_x = false;  ///< the workspace holds the exact factorization at x (and u)
  double control_seconds = 0.0; ///< duration of the last steps 2–4, to plan the budget
  double chord_seconds = 0.0;   ///< duration of a sub-step without a factorization (decaying maximum)
  double refactorizing_seconds = 0.0; ///< … and of one with
  bool deferred_controls = false; ///< the last sub-step ended after its Newton iteration
  int factor_age = 0;        ///< sub-steps since the held factorization was made
  double factor_seconds = 0.0; ///< duration of the last sub-step's step 1 that factorized [s]
  bool poor_model = false;   ///< the last gain ratio was below 1/4
  Eigen::MatrixXd adjoint;   ///< Λ = H⁻¹ Cᵀ for the held factorization (without the regularizer)
  int adjoint_generation = -1; ///< factor_generation when Λ was computed
  int factor_generation = 0; ///< counts the factorizations the workspace's solver has held
  int seen_factorizations = 0; ///< its SparseCholesky::numeric_factorizations() when last counted
  /// The worker's refactorization (LiveIkSettings::background). Last: destroyed first, waiting
  /// for the worker before the workspace goes.
  std::shared_ptr<LiveIkBackground> background;
};

/// What one live_ik_step call did.
struct LiveIkFrame {
  int substeps = 0;
  int newton_iterations = 0;
  int factorizations = 0;
  int halvings = 0;          ///< predictor halvings (inverted triangles avoided)
  int snaps = 0;             ///< unstable equilibria (saddles) pushed off to snap to a stable one
  int background_factorizations = 0; ///< worker refactorizations taken over in this call
  double seconds = 0.0;      ///< wall time of the call
  /// Wall time per phase of the call's sub-steps [s] (steady_clock).
  struct Timings {
    double newton = 0.0;      ///< step 1: the Newton iteration (assembly, factorization, line search)
    double sensitivity = 0.0; ///< step 2: ∂F/∂u, a factorization when statics took no step, D = H⁻¹ ∂F/∂u
    double gauss_newton = 0.0;///< step 3: the residuals, JᵀJ and the damped step
    double predictor = 0.0;   ///< step 4: the predictor and its inversion test
  } timings;
  bool failed = false;       ///< a statics step failed: the state is the last good one, `message` says why
  std::string message;
};

/// A live state at controls u0 (projected onto the bounds) and configuration x0, whose workspace
/// is a copy of `like` when given (same layout and analysis: no new symbolic analysis) or new.
/// No solve happens here; the first sub-step starts with statics at u0. Throws
/// std::invalid_argument for u0 or x0 of the wrong length, and for the elastic regularizer
/// (not least squares).
LiveIkState live_ik_start(const Model& model, const IkSettings& settings, const Eigen::VectorXd& u0,
                          const Eigen::VectorXd& x0, const StaticsWorkspace* like = nullptr);

/// Moves the controls from outside (a handle dragged by hand), projected onto the bounds: the next
/// sub-steps' Newton iterations follow with statics, the state is no longer settled, and the
/// pending gain ratio is dropped. With an empty goal live_ik_step is then *live statics*: chord
/// steps within the budget, refactorized on the worker, settled once statics has converged.
void live_ik_set_controls(const Model& model, LiveIkState& state, const Eigen::VectorXd& u);

/// Sub-steps toward `goal` within `live`'s budget. Never throws for a failed solve: the state
/// stays the last good one and the frame reports failed. Throws std::invalid_argument when the
/// goal's feature and target counts differ or u/x have the wrong length.
LiveIkFrame live_ik_step(const Model& model, const IkTargets& goal, const IkSettings& settings, LiveIkState& state,
                         const LiveIkSettings& live = {}, const NewtonSettings& newton = {});

} // namespace softmanip
