#pragma once
/// @file ik/ik.hpp
/// Soft manipulation: choose handle controls u so that feature points of the static equilibrium
/// x*(u) reach targets.
///
///   O(u) = ½ Σ_f ‖s_f(x*(u)) − t_f‖² + R(x*(u))
///   dO/du = (dx/du)ᵀ ∂O/∂x,   dx/du = H⁻¹ ∂F/∂u   (from F(x*(u); u) = 0, ∂F/∂x = −H)
///   adjoint: H λ = ∂O/∂x,  dO/du = (∂F/∂u)ᵀ λ
///
/// The pieces are free functions; IkState + ik_iterate run one optimizer iteration (the viewer
/// calls it once per frame), solve_ik loops it to convergence.

#include "softmanip/ik/ik_settings.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace softmanip {

/// What to reach: features carried by the body, one target each, and the regularizer.
struct IkTargets {
  std::vector<Feature> features;
  std::vector<Eigen::Vector2d> targets;
};

// ---- the objective as a function of x --------------------------------------------------------

/// Feature residuals r = [s_f(x) − t_f] stacked (length 2F).
Eigen::VectorXd feature_residuals(const IkTargets& goal, const Eigen::VectorXd& x);
/// ∂r/∂x as a dense 2F × 2N matrix (barycentric weights).
Eigen::MatrixXd feature_jacobian(const IkTargets& goal, int num_dofs);

/// The best rigid motion of the rest shape onto x (mass-weighted Procrustes, closed form in 2D).
struct RigidFit {
  double angle = 0.0;            ///< θ* of R*
  Eigen::Vector2d translation;   ///< t* with fit_i = R* X_i + t*
  Eigen::VectorXd deviation;     ///< x − fit, length 2N
  double mean_square = 0.0;      ///< (1/M) Σ m_i ‖deviation_i‖² [length²]
  Eigen::Vector2d rest_centroid; ///< X̄ = (1/M) Σ m_i X_i
  double cos_sum = 0.0;          ///< a = Σ m_i X̃_i · x_i (X̃ = X − X̄); θ* = atan2(b, a)
  double sin_sum = 0.0;          ///< b = Σ m_i X̃_i × x_i
};
RigidFit rigid_fit(const Model& model, const Eigen::VectorXd& x);

/// R(x) at weight w (0 when w = 0).
double regularizer_value(const Model& model, const RegularizerSettings& reg, double weight, const Eigen::VectorXd& x);
/// O(x) = ½ ‖r(x)‖² + R(x).
double objective_value(const Model& model, const IkTargets& goal, const RegularizerSettings& reg, double weight,
                       const Eigen::VectorXd& x);
/// ∂O/∂x (length 2N).
Eigen::VectorXd objective_gradient_x(const Model& model, const IkTargets& goal, const RegularizerSettings& reg,
                                     double weight, const Eigen::VectorXd& x);

// ---- sensitivities ---------------------------------------------------------------------------

/// G = ∂F/∂u, dense 2N × m, such that dx*/du = K⁻¹ G with K the Hessian factorized at x*.
/// Penalty pins: G = k S ∂p′/∂u (F = −∇E; only pinned nodes' rows are non-zero) for the handles'
/// controls; x is unused unless the model has energy actuators.
/// Energy actuators (cables, cavities): their columns are −∂(∇E_a)/∂u_a at x (x = x* required),
/// on the free rows only with exact pins.
/// Exact pins (x = x* required): the lifting −H_fp(x*) ∂p′/∂u on the free rows, from the elements
/// that touch pinned nodes, and μ ∂p′/∂u on the pinned rows — K holds μ I there, so K⁻¹ G is
/// ∂p′/∂u on the pinned dofs and −H_ff⁻¹ H_fp ∂p′/∂u on the free ones.
Eigen::MatrixXd force_control_jacobian(const Model& model, const Eigen::VectorXd& u, const Eigen::VectorXd& x = {});
/// Gᵀ λ in O(pins) work (exact pins: O(elements touching pins)).
Eigen::VectorXd force_control_jacobian_transpose_times(const Model& model, const Eigen::VectorXd& u,
                                                       const Eigen::VectorXd& lambda, const Eigen::VectorXd& x = {});
/// Whether objective_gradient_u can follow `path` for this model: with exact pins solve-dxdu
/// cannot (it differentiates the pin forces in u, which exact pins do not have).
bool gradient_path_supported(const Model& model, GradientPath path);

/// An equilibrium x*(u) together with the factorization of the Hessian used for sensitivities.
struct Equilibrium {
  Eigen::VectorXd u;
  Eigen::VectorXd x;
  NewtonReport report;
  bool ok = false;       ///< statics converged and the Hessian factorization at x* is in the workspace
  /// The workspace's factorization is of ∇²E at x* itself, unshifted (solve_equilibrium makes
  /// sure of it whenever ok): sensitivities cost one back-substitution per right-hand side.
  bool factor_at_solution = false;
  std::string message;   ///< why not, when !ok
};

/// Solves statics at u warm-started from `x_start` and makes sure `ws.solver` holds the
/// factorization of the exact Hessian ∇²E(x*): Newton's own when its last factorization was at x*,
/// otherwise one factorization at x* here (assembly + factorization, once per equilibrium). When
/// !ok, x = x_start and the message says whether statics failed or x* is not a strict minimum
/// (Hessian not positive definite).
Equilibrium solve_equilibrium(const Model& model, const Eigen::VectorXd& u,
                                             const Eigen::VectorXd& x_start, StaticsWorkspace& ws,
                                             const NewtonSettings& newton);

/// Everything a gradient path needs. `eq` must be the equilibrium whose factorization `ws` holds.
struct GradientContext {
  const Model& model;
  const IkTargets& goal;
  const RegularizerSettings& regularizer;
  double weight;                 ///< current regularizer weight
  const Equilibrium& eq;
  StaticsWorkspace& ws;          ///< holds the factorization at eq (read only)
  const NewtonSettings& newton;
  double fd_step = 1e-6;
};

/// dO/du by the chosen path. The finite-difference paths re-solve statics in their own workspace
/// (warm-started from eq.x, with a tightened tolerance) and throw std::runtime_error if such a
/// solve fails.
Eigen::VectorXd objective_gradient_u(const GradientContext& ctx, GradientPath path);

/// X = H(x*)⁻¹ B: one back-substitution with the stored factorization of H(x*) (all columns of B
/// at once). Throws std::logic_error if ctx.eq does not hold that factorization.
Eigen::MatrixXd solve_with_hessian(const GradientContext& ctx, const Eigen::MatrixXd& B);

/// dx/du = H⁻¹ ∂F/∂u at the equilibrium (m right-hand sides in one solve).
Eigen::MatrixXd equilibrium_jacobian(const GradientContext& ctx);

// ---- checking a gradient against a reference --------------------------------------------------

/// The default tolerance of `softmanip check-gradient` and of the viewer's dO/du check.
inline constexpr double kGradientCheckTolerance = 1e-4;

/// How a gradient agrees with a reference (the fd-objective path): the one criterion of
/// `softmanip check-gradient` and of the viewer's dO/du check.
struct GradientAgreement {
  double rel_error = 0.0; ///< ‖g − ref‖₂ / max(‖ref‖₂, 1e-12)
  double abs_error = 0.0; ///< ‖g − ref‖∞
  bool passed = false;    ///< g and ref finite and rel_error ≤ tolerance
  /// ‖ref‖₂ ≤ noise_floor: the reference is as small as its own finite-difference noise (as at an
  /// optimum, where dO/du → 0), so the relative error measures the noise, not the gradient.
  bool too_small = false;
};

/// Compares g with the reference. `noise_floor` (≥ 0) only sets too_small; passed is the same
/// criterion whatever it is.
GradientAgreement gradient_agreement(const Eigen::VectorXd& g, const Eigen::VectorXd& reference, double tolerance,
                                     double noise_floor = 0.0);

/// An estimate of the fd-objective gradient's own error at ctx: ‖g(2h) − g(h)‖₂ with g(h) =
/// `fd_gradient` (the fd-objective path at ctx.fd_step = h). Truncation grows 4× with the step
/// and rounding halves, so the difference bounds both. Re-solves statics 2m times; throws
/// std::runtime_error as objective_gradient_u does. A reference with ‖ref‖ · tolerance below it
/// cannot be judged: pass noise / tolerance as gradient_agreement's noise_floor.
double fd_gradient_noise(const GradientContext& ctx, const Eigen::VectorXd& fd_gradient);

// ---- optimizers ------------------------------------------------------------------------------

struct IkIteration {
  double objective = 0.0;        ///< O (regularizer included) after the iteration
  double target_objective = 0.0; ///< ½ Σ ‖s_f − t_f‖² alone
  double step_norm = 0.0;        ///< ‖Δu‖ of the accepted step
  double weight = 0.0;           ///< regularizer weight in force
  double damping = 0.0;          ///< Levenberg–Marquardt λ (Gauss–Newton only)
  int statics_solves = 0;        ///< statics solves spent on this iteration (rejected trials included)
  int newton_iterations = 0;     ///< Newton iterations spent on it
};

/// Optimizer state between iterations (plain data; the viewer keeps one and steps it per frame).
struct IkState {
  Equilibrium eq;                ///< current iterate u and its equilibrium
  double weight = 0.0;           ///< regularizer weight of the current stage
  int stage = 0;                 ///< continuation stage (0 = the given weight)
  double damping = 1e-3;         ///< LM damping λ (relative to the diagonal of JᵀJ)
  double damping_growth = 2.0;   ///< factor of λ on the next rejected step (doubles per rejection)
  double objective = 0.0;
  std::vector<IkIteration> history;
  // L-BFGS memory: pairs (s_k, y_k) and the last gradient.
  std::vector<Eigen::VectorXd> lbfgs_s, lbfgs_y;
  std::vector<bool> lbfgs_active; ///< the active set the L-BFGS memory was built on
  Eigen::VectorXd gradient;
  /// How the initial statics was reached when one solve did not do (automatic load steps); empty
  /// otherwise.
  std::string start_note;
  bool done = false;             ///< a stopping criterion was met
  bool stalled = false;          ///< stopped at a stationary point without reaching the tolerance
  std::string message;
  /// Statics storage: `workspace` holds the factorization at `eq`; trials are solved in `spare`,
  /// and the two swap when a trial is accepted, so a rejected trial never costs a re-solve.
  std::unique_ptr<StaticsWorkspace> workspace, spare;
};

/// Starts an optimization at controls u0 (within the model's control bounds) from configuration
/// x0. Throws std::invalid_argument for inconsistent settings or u0 outside its bounds, and
/// std::runtime_error if the initial statics solve fails. A start whose statics stalls far from
/// equilibrium (stalled_far_from_equilibrium) is first reached through automatic load steps
/// (solve_statics_continued; IkState::start_note says so, and the first history entry counts
/// those solves). Every optimizer keeps u in the bounds.
IkState ik_start(const Model& model, const IkTargets& goal, const IkSettings& settings, const Eigen::VectorXd& u0,
                 const Eigen::VectorXd& x0, const NewtonSettings& newton = {});

/// One optimizer iteration (a continuation stage change counts as part of the iteration that
/// finishes a stage). Never leaves the state inconsistent: a statics failure rejects the trial.
void ik_iterate(const Model& model, const IkTargets& goal, const IkSettings& settings, IkState& state,
                const NewtonSettings& newton = {});

/// A control that ended on one of its bounds.
struct ActiveBound {
  int control = 0;   ///< index into u (ControlLayout::specs for its name)
  int side = 0;      ///< −1 lower, +1 upper
  double value = 0;  ///< the bound
};

struct IkResult {
  Eigen::VectorXd u, x;
  double objective = 0.0;        ///< ½ Σ ‖s_f − t_f‖² at the end (no regularizer)
  double max_feature_error = 0.0;///< max_f ‖s_f − t_f‖
  bool converged = false;        ///< a stopping criterion was met (not the iteration limit)
  bool reachable = false;        ///< objective < tolerance
  int iterations = 0;
  std::vector<IkIteration> history;
  std::vector<ActiveBound> active_bounds; ///< controls on a bound at the end
  std::string message;
  std::string start_note; ///< IkState::start_note: how the initial statics was reached, if not in one solve
};

/// Runs ik_start and ik_iterate until done or max_iterations.
IkResult solve_ik(const Model& model, const IkTargets& goal, const IkSettings& settings, const Eigen::VectorXd& u0,
                  const Eigen::VectorXd& x0, const NewtonSettings& newton = {});

} // namespace softmanip
