// Live manipulation: statics and the controls advanced together, one factorization per
// sub-step, within a time budget per call (live_ik.hpp has the method).

#include "softmanip/live_ik.hpp"

#include "ik/box_steps.hpp"
#include "ik/least_squares.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace softmanip {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr double kMinDamping = 1e-12;
constexpr double kMaxDamping = 1e12;
/// λ of the stationarity test: the decrease an almost undamped step promises (a large λ after
/// poorly predicted steps must not pass for stationarity).
constexpr double kTestDamping = 1e-9;

bool final_stage(const IkSettings& s, const LiveIkState& st) {
  return st.weight == 0.0 || !s.regularizer.continuation;
}

/// Relative decrease below which a stage is stationary (as in the batch optimizer).
double stationary_decrease(const IkSettings& s, const LiveIkState& st) {
  return final_stage(s, st) ? 1e-10 : 1e-5;
}

bool same_targets(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) return false;
  return true;
}

/// New targets: the continuation starts over at the given weight. The damping is kept: it
/// measures how far the linearization can be trusted around this state, which a target that
/// moved a little does not change.
void begin_targets(const IkSettings& s, const IkTargets& goal, LiveIkState& st) {
  st.targets = goal.targets;
  st.stage = 0;
  st.weight = s.regularizer.weight;
  st.settled = false;
  st.reached = false;
  st.pending_ratio = false;
}

/// The step (JᵀJ + λ diag JᵀJ) Δu = −Jᵀr on the free controls, projected onto the box.
Eigen::VectorXd damped_step(const Model& model, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                            const Eigen::VectorXd& u, const std::vector<bool>& active, double damping) {
  const double floor = 1e-12 * std::max(A.diagonal().maxCoeff(), 1e-300);
  Eigen::MatrixXd Ad = A;
  for (Eigen::Index i = 0; i < A.rows(); ++i) Ad(i, i) += damping * std::max(A(i, i), floor);
  const Eigen::VectorXd du = solve_free(Ad, b, active);
  const ControlLayout& box = model.controls;
  if (!box.bounded()) return du;
  return box.project(u + du) - u;
}

/// The decrease the Gauss–Newton model ½‖r + J Δu‖² promises.
double predicted_decrease(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& du) {
  return -(b.dot(du) + 0.5 * du.dot(A * du));
}

/// A stage ended with statics converged: the next weight, or settled.
void finish_stage(const IkSettings& s, LiveIkState& st, bool reached) {
  if (final_stage(s, st)) {
    st.settled = true;
    st.reached = reached;
    st.message = reached ? "targets reached" : "stationary: no step decreases the objective";
    return;
  }
  ++st.stage;
  st.weight = st.stage > s.regularizer.continuation_stages ? 0.0 : st.weight * s.regularizer.continuation_factor;
  st.pending_ratio = false;
  st.message = "next continuation stage";
}

/// One sub-step (live_ik.hpp, steps 1–4). Returns false when statics failed; the state is then
/// unchanged but for the message.
bool substep(const Model& model, const IkTargets& goal, const IkSettings& s, LiveIkState& st,
             const LiveIkSettings& live, const NewtonSettings& newton, LiveIkFrame& frame) {
  StaticsWorkspace& ws = *st.workspace;
  const Energy energy(model, ws.layout, st.u);

  // 1. One Newton iteration at fixed u, with a new factorization (not an older one reused by CG:
  //    the sensitivity below needs the Hessian of this state).
  NewtonSettings ns = newton;
  ns.budget.seconds = std::numeric_limits<double>::infinity();
  ns.budget.iterations = 1;
  ns.factor_reuse = FactorReuse::never;
  ns.factorize_at_solution = false;
  ns.polish_iterations = 0;
  ns.progress = nullptr;
  Eigen::VectorXd x = st.x;
  const NewtonReport r = minimize_newton(energy, x, ws.solver, ws.hessian, ns);
  frame.newton_iterations += r.iterations;
  frame.factorizations += r.factorizations;
  if (!r.converged && !r.interrupted) {
    st.message = "statics step failed: " + r.message;
    return false;
  }
  st.x = std::move(x);
  const bool at_equilibrium = r.converged;

  // 2. D = H⁻¹ ∂F/∂u with Newton's factorization (of the iterate before its step); statics that
  //    was already converged took no step, so factorize at x.
  if (r.iterations == 0 || !ws.solver.factorized()) {
    ++frame.factorizations;
    if (factorize_hessian(energy, st.x, ws.solver, ws.hessian) < 0.0) {
      st.message = "the Hessian could not be factorized (non-finite entries)";
      return false;
    }
  }
  const Eigen::MatrixXd D = model.num_controls() == 0 ? Eigen::MatrixXd(st.x.size(), 0)
                                                      : ws.solver.solve(force_control_jacobian(model, st.u, st.x));

  // 3. The damped Gauss–Newton step through D.
  Eigen::VectorXd res;
  Eigen::MatrixXd J;
  least_squares_system(model, goal, s.regularizer, st.weight, st.x, D, res, J);
  const double O = 0.5 * res.squaredNorm();
  st.objective = O;
  st.target_objective = 0.5 * feature_residuals(goal, st.x).squaredNorm();
  if (!std::isfinite(O) || !D.allFinite()) {
    st.message = "the objective or the sensitivity is not finite";
    return false;
  }
  if (st.pending_ratio) {
    // The damping follows the gain ratio ρ = actual / predicted decrease (Nielsen's update), the
    // actual one measured after the Newton iteration that corrected the predictor.
    const double promised = st.base_objective - st.predicted_objective;
    const double rho = promised > 0.0 ? (st.base_objective - O) / promised : 0.0;
    const double factor = rho > 0.0 ? std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)) : 4.0;
    st.damping = std::clamp(st.damping * factor, kMinDamping, kMaxDamping);
    st.pending_ratio = false;
  }
  const Eigen::MatrixXd A = J.transpose() * J;
  const Eigen::VectorXd b = J.transpose() * res;
  const std::vector<bool> active = active_set(model.controls, st.u, b);
  if (at_equilibrium) {
    const bool reached = final_stage(s, st) && st.target_objective < s.tolerance;
    const Eigen::VectorXd du_test = damped_step(model, A, b, st.u, active, kTestDamping);
    if (reached || !(predicted_decrease(A, b, du_test) > stationary_decrease(s, st) * O)) {
      finish_stage(s, st, reached);
      st.equilibrium = true;
      return true;
    }
  }
  Eigen::VectorXd du = damped_step(model, A, b, st.u, active, st.damping);

  // 4. The predictor along the equilibrium's tangent, halved while it inverts a triangle.
  Eigen::VectorXd u_new, x_new;
  bool inverts = false;
  for (int k = 0;; ++k) {
    u_new = st.u + du;
    x_new = st.x + D * du;
    const Energy moved(model, ws.layout, u_new);
    if (moved.exact_pins()) moved.place_pinned(x_new);
    if (std::isfinite(moved.value(x_new))) break;
    if (k == live.max_halvings) {
      inverts = true;
      du.setZero();
      u_new = st.u;
      x_new = st.x;
      break;
    }
    du *= 0.5;
    ++frame.halvings;
    st.damping = std::min(st.damping * 4.0, kMaxDamping);
  }
  const bool moved = du.squaredNorm() > 0.0;
  st.base_objective = O;
  st.predicted_objective = O - predicted_decrease(A, b, du);
  st.pending_ratio = moved;
  st.u = std::move(u_new);
  st.x = std::move(x_new);
  st.equilibrium = at_equilibrium && !moved;
  st.message = moved     ? "optimizing"
               : inverts ? "the predictor inverts triangles at every step length: statics only"
                         : "the controls are held at their bounds: statics only";
  return true;
}

} // namespace

LiveIkState live_ik_start(const Model& model, const IkSettings& settings, const Eigen::VectorXd& u0,
                          const Eigen::VectorXd& x0, const StaticsWorkspace* like) {
  if (u0.size() != model.num_controls())
    throw std::invalid_argument("live_ik_start: expected " + std::to_string(model.num_controls()) +
                                " controls, got " + std::to_string(u0.size()));
  if (x0.size() != 2 * model.num_nodes)
    throw std::invalid_argument("live_ik_start: expected " + std::to_string(2 * model.num_nodes) +
                                " coordinates, got " + std::to_string(x0.size()));
  LiveIkState st;
  st.u = model.controls.bounded() ? model.controls.project(u0) : u0;
  st.x = x0;
  st.workspace = like ? std::make_unique<StaticsWorkspace>(*like) : std::make_unique<StaticsWorkspace>(model);
  st.weight = settings.regularizer.weight;
  st.message = "starting";
  return st;
}

LiveIkFrame live_ik_step(const Model& model, const IkTargets& goal, const IkSettings& settings, LiveIkState& st,
                         const LiveIkSettings& live, const NewtonSettings& newton) {
  if (goal.features.size() != goal.targets.size())
    throw std::invalid_argument("live_ik_step: " + std::to_string(goal.features.size()) + " features but " +
                                std::to_string(goal.targets.size()) + " targets");
  if (st.u.size() != model.num_controls() || st.x.size() != 2 * model.num_nodes || !st.workspace)
    throw std::invalid_argument("live_ik_step: the state does not belong to this model (use live_ik_start)");
  const auto t0 = Clock::now();
  LiveIkFrame frame;
  if (!same_targets(st.targets, goal.targets)) begin_targets(settings, goal, st);
  double longest = 0.0;
  while (!st.settled) {
    const auto t = Clock::now();
    const bool ok = substep(model, goal, settings, st, live, newton, frame);
    ++frame.substeps;
    longest = std::max(longest, seconds_since(t));
    if (!ok) {
      frame.failed = true;
      break;
    }
    if (live.max_substeps > 0 && frame.substeps >= live.max_substeps) break;
    if (seconds_since(t0) + longest > live.seconds) break;
  }
  frame.seconds = seconds_since(t0);
  frame.message = st.message;
  return frame;
}

} // namespace softmanip
