#pragma once
/// @file live_ik.hpp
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
/// Each sub-step costs one Hessian assembly and factorization and m + 1 back-substitutions.
/// A fixed point has ∇E(x; u) = 0 (x = x*(u)) and Jᵀ r = 0: the optimality condition of the
/// batch Gauss–Newton optimizer. The state is *settled* when a sub-step finds statics converged
/// (NewtonSettings::tolerance) before any step and either O < IkSettings::tolerance or no damped
/// step promises a decrease above 1e-10 O (stationary: unreachable targets, or bounds); then x is
/// an equilibrium of u, and further calls return at once until the targets change.
///
/// The regularizer and its continuation work as in the batch optimizer: a change of targets
/// restarts at the given weight, and each settled stage moves to the next weight.

#include "softmanip/ik.hpp"

#include <memory>
#include <string>

namespace softmanip {

struct LiveIkSettings {
  /// Work per live_ik_step call [s]: sub-steps run while the next one (estimated as the longest so
  /// far in this call) ends within it. The first sub-step always runs. +∞ with max_substeps for
  /// reproducible runs.
  double seconds = 0.010;
  int max_substeps = 0;      ///< at most this many sub-steps per call (0: no limit but the time)
  double damping = 1e-6;     ///< initial λ, relative to the diagonal of JᵀJ
  int max_halvings = 20;     ///< halvings of Δu when the predictor inverts a triangle
};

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
  // Gain-ratio bookkeeping: O before the last Gauss–Newton step and what its model predicted.
  double base_objective = 0.0, predicted_objective = 0.0;
  bool pending_ratio = false;
};

/// What one live_ik_step call did.
struct LiveIkFrame {
  int substeps = 0;
  int newton_iterations = 0;
  int factorizations = 0;
  int halvings = 0;          ///< predictor halvings (inverted triangles avoided)
  double seconds = 0.0;      ///< wall time of the call
  bool failed = false;       ///< a statics step failed: the state is the last good one, `message` says why
  std::string message;
};

/// A live state at controls u0 (projected onto the bounds) and configuration x0, whose workspace
/// is a copy of `like` when given (same layout and analysis: no new symbolic analysis) or new.
/// No solve happens here; the first sub-step starts with statics at u0.
LiveIkState live_ik_start(const Model& model, const IkSettings& settings, const Eigen::VectorXd& u0,
                          const Eigen::VectorXd& x0, const StaticsWorkspace* like = nullptr);

/// Sub-steps toward `goal` within `live`'s budget. Never throws for a failed solve: the state
/// stays the last good one and the frame reports failed. Throws std::invalid_argument when the
/// goal's feature and target counts differ or u/x have the wrong length.
LiveIkFrame live_ik_step(const Model& model, const IkTargets& goal, const IkSettings& settings, LiveIkState& state,
                         const LiveIkSettings& live = {}, const NewtonSettings& newton = {});

} // namespace softmanip
