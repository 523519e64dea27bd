// Live manipulation: statics and the controls advanced together, at most one factorization per
// sub-step (or none: chord steps, a worker thread), within a time budget per call (live_ik.hpp).

#include "softmanip/ik/live_ik.hpp"

#include "ik/box_steps.hpp"
#include "ik/continuation.hpp"
#include "ik/least_squares.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <stdexcept>
#include <string>

namespace softmanip {

struct LiveIkBackground {
  SparseCholesky solver; ///< the worker's: same analysis, factorized at (x, u)
  Eigen::SparseMatrix<double> hessian;
  Eigen::VectorXd x, u;
  /// Cᵀ = (∂r/∂x)ᵀ when the adjoint is in use (no regularizer): the worker also computes
  /// Λ = H⁻¹ Cᵀ, so that taking its factorization over costs the frame no back-substitution.
  Eigen::MatrixXd Ct, adjoint;
  std::future<bool> job; ///< true: factorized (shifted where H is indefinite)
  LiveIkBackground() = default;
  LiveIkBackground(const LiveIkBackground&) = delete;
  LiveIkBackground& operator=(const LiveIkBackground&) = delete;
  ~LiveIkBackground() {
    if (job.valid()) job.wait();
  }
};

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// λ's floor. With more controls than residuals JᵀJ is singular, and round-off in Jᵀr, amplified
/// by 1/λ along its null space, moved the controls without end at a smaller floor (1e-12: statics
/// never settled on the default scene, 6 controls for 4 residuals).
constexpr double kMinDamping = 1e-9;
constexpr double kMaxDamping = 1e12;
/// λ of the stationarity test: the decrease an almost undamped step promises (a large λ after
/// poorly predicted steps must not pass for stationarity).
constexpr double kTestDamping = 1e-9;
/// Relative promised decrease below which the held (possibly older) Hessian's model counts as
/// stationary enough to be checked with the exact one.
constexpr double kScreen = 1e-4;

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
  if (final_stage(s, st.weight)) {
    st.settled = true;
    st.reached = reached;
    st.message = reached ? "targets reached" : "stationary: no step decreases the objective";
    return;
  }
  ++st.stage;
  st.weight = next_stage_weight(s, st.stage, st.weight);
  st.pending_ratio = false;
  st.message = "next continuation stage";
}

/// Undoes the last control step: the state before it, λ × growth (the step is retried shorter).
void reject_step(LiveIkState& st, double growth, const char* why) {
  st.u = st.u_before;
  st.x = st.x_before;
  st.factor_at_x = false;
  st.pending_ratio = false;
  st.poor_model = true;
  st.equilibrium = false;
  st.damping = std::min(st.damping * growth, kMaxDamping);
  ++st.rejected_steps;
  st.message = why;
}

/// Counts a new factorization made in the workspace's solver since the last count (Λ is then
/// recomputed); returns whether there was one.
bool count_factorizations(LiveIkState& st) {
  const int n = st.workspace->solver.numeric_factorizations();
  if (n == st.seen_factorizations) return false;
  st.seen_factorizations = n;
  ++st.factor_generation;
  return true;
}

/// LiveIkSettings::background: takes a finished refactorization over, or starts one when due.
void tend_background(const Model& model, const IkTargets& goal, LiveIkState& st, const LiveIkSettings& live,
                     LiveIkFrame& frame) {
  StaticsWorkspace& ws = *st.workspace;
  if (!ws.solver.factorized()) return; // the first one is made in place (Newton's own)
  if (!st.background) {
    st.background = std::make_shared<LiveIkBackground>();
    st.background->solver = ws.solver.clone(); // the analysis, once
    st.background->hessian = ws.hessian;
  }
  LiveIkBackground& bg = *st.background;
  if (bg.job.valid()) {
    if (bg.job.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
    // Taken over unless the held one is already the exact Hessian at this state (settling).
    if (bg.job.get() && !st.factor_at_x) {
      std::swap(ws.solver, bg.solver); // the older one becomes the worker's next target
      std::swap(ws.hessian, bg.hessian);
      st.seen_factorizations = ws.solver.numeric_factorizations();
      ++st.factor_generation;
      st.factor_age = 0;
      st.poor_model = false;
      st.factor_at_x = bg.x == st.x && bg.u == st.u;
      if (bg.Ct.size() > 0 && bg.adjoint.rows() == st.x.size()) {
        st.adjoint.swap(bg.adjoint);
        st.adjoint_generation = st.factor_generation;
      }
      ++frame.background_factorizations;
    }
    return;
  }
  if (st.factor_age + 1 < live.max_factor_age && !st.poor_model) return;
  bg.x = st.x;
  bg.u = st.u;
  if (st.weight == 0.0 && !goal.features.empty())
    bg.Ct = feature_jacobian(goal, static_cast<int>(st.x.size())).transpose();
  else
    bg.Ct.resize(0, 0);
  bg.adjoint.resize(0, 0);
  LiveIkBackground* target = &bg;
  const HessianLayout* layout = &ws.layout;
  bg.job = std::async(std::launch::async, [target, &model, layout] {
    const Energy energy(model, *layout, target->u);
    // Shifted where H is indefinite: H + βI still makes descending chord steps and a usable D.
    if (factorize_hessian(energy, target->x, target->solver, target->hessian) < 0.0) return false;
    if (target->Ct.size() > 0) target->adjoint = target->solver.solve(target->Ct);
    return true;
  });
}

/// Whether the next sub-step's Newton iteration makes a new factorization (live_ik.hpp).
bool will_refactorize(const LiveIkState& st, const LiveIkSettings& live) {
  if (live.background) return !st.workspace->solver.factorized();
  return !st.workspace->solver.factorized() || st.factor_age + 1 >= live.max_factor_age ||
         st.factor_seconds <= 0.25 * live.seconds || st.poor_model;
}

/// The damped Gauss–Newton model at (u, x) with the held factorization.
struct GaussNewtonSystem {
  bool adjoint = false;  ///< J from the adjoint Λ (no regularizer), D left empty
  Eigen::MatrixXd G, D, J, A;
  Eigen::VectorXd b;
  std::vector<bool> active;
  double objective = 0.0;
};

/// Without the regularizer, J = C H⁻¹ G = Λᵀ G with the adjoint Λ = H⁻¹ Cᵀ (C = ∂r/∂x, constant):
/// 2F back-substitutions once per factorization instead of m per sub-step. The rigidity
/// regularizer's residuals need D = H⁻¹ G itself.
void gauss_newton_system(const Model& model, const IkTargets& goal, const IkSettings& s, LiveIkState& st,
                         GaussNewtonSystem& y) {
  const SparseCholesky& solver = st.workspace->solver;
  y.adjoint = st.weight == 0.0;
  y.G = model.num_controls() == 0 ? Eigen::MatrixXd(st.x.size(), 0) : force_control_jacobian(model, st.u, st.x);
  Eigen::VectorXd res;
  if (y.adjoint) {
    if (st.adjoint_generation != st.factor_generation || st.adjoint.rows() != st.x.size()) {
      const Eigen::MatrixXd Ct = feature_jacobian(goal, static_cast<int>(st.x.size())).transpose();
      st.adjoint = Ct.cols() > 0 ? solver.solve(Ct) : Ct;
      st.adjoint_generation = st.factor_generation;
    }
    res = feature_residuals(goal, st.x);
    y.J = st.adjoint.transpose() * y.G;
    y.D.resize(0, 0);
  } else {
    y.D = y.G.cols() > 0 ? solver.solve(y.G) : Eigen::MatrixXd(st.x.size(), 0);
    least_squares_system(model, goal, s.regularizer, st.weight, st.x, y.D, res, y.J);
  }
  y.objective = 0.5 * res.squaredNorm();
  y.A = y.J.transpose() * y.J;
  y.b = y.J.transpose() * res;
  y.active = active_set(model.controls, st.u, y.b);
}

/// The decrease an almost undamped step promises (the stationarity test's measure).
double stationary_step_decrease(const Model& model, const LiveIkState& st, const GaussNewtonSystem& y) {
  return predicted_decrease(y.A, y.b, damped_step(model, y.A, y.b, st.u, y.active, kTestDamping));
}

/// One sub-step (live_ik.hpp, steps 1–4). Returns false when statics failed; the state is then
/// unchanged but for the message. `seconds_left` is what remains of the call's budget: a sub-step whose
/// Newton iteration made a new factorization ends after it when the rest would overrun (the
/// next call's sub-step continues from there), so that a frame pays for one factorization at most.
bool substep(const Model& model, const IkTargets& goal, const IkSettings& s, LiveIkState& st,
             const LiveIkSettings& live, const NewtonSettings& newton, LiveIkFrame& frame, double seconds_left) {
  StaticsWorkspace& ws = *st.workspace;
  const Energy energy(model, ws.layout, st.u);
  const auto start = Clock::now();
  if (live.background) tend_background(model, goal, st, live, frame);

  // 1. One Newton iteration at fixed u. Where a factorization is dear (it took more than a
  //    quarter of the budget), the held one serves for a few sub-steps: a chord step (one
  //    back-substitution) and the sensitivity below with that older Hessian — approximations that
  //    change the path, not the fixed point (settling factorizes at the equilibrium itself).
  NewtonSettings ns = newton;
  const bool refresh = will_refactorize(st, live);
  ns.factor_reuse = refresh ? FactorReuse::never : FactorReuse::chord;
  ns.budget.seconds = std::numeric_limits<double>::infinity();
  ns.budget.iterations = 1;
  ns.factorize_at_solution = false;
  ns.polish_iterations = 0;
  ns.progress = nullptr;
  Eigen::VectorXd x = st.x;
  auto t = Clock::now();
  const NewtonReport r = minimize_newton(energy, x, ws.solver, ws.hessian, ns);
  frame.timings.newton += seconds_since(t);
  t = Clock::now();
  frame.newton_iterations += r.iterations;
  frame.factorizations += r.factorizations;
  if (!r.converged && !r.interrupted) {
    if (st.pending_ratio) { // the last control step went too far for statics to follow
      reject_step(st, 10.0, "statics could not follow the last control step: retrying it shorter");
      return true;
    }
    st.message = "statics step failed: " + r.message;
    return false;
  }
  if (r.iterations > 0) st.factor_at_x = false;
  st.x = std::move(x);
  const bool at_equilibrium = r.converged;
  if (st.pending_ratio) {
    // The damping follows the gain ratio ρ = actual / predicted decrease (Nielsen's update), the
    // actual one measured after the Newton iteration that followed the step, for the targets and
    // weight the step was made for (the targets may have moved since).
    const IkTargets stepped{goal.features, st.step_targets};
    const double actual = objective_value(model, stepped, s.regularizer, st.step_weight, st.x);
    const double promised = st.base_objective - st.predicted_objective;
    const double rho = promised > 0.0 ? (st.base_objective - actual) / promised : 0.0;
    st.pending_ratio = false;
    if (!(actual <= 2.0 * st.base_objective + s.tolerance)) {
      // The linearization failed badly: back to the state before the step, more damping. (Below
      // the tolerance the targets count as reached whatever the ratio: round-off there must not
      // undo steps.)
      reject_step(st, 4.0, "the last control step overshot: retrying it shorter");
      return true;
    }
    const double factor = rho > 0.0 ? std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)) : 4.0;
    st.damping = std::clamp(st.damping * factor, kMinDamping, kMaxDamping);
    st.poor_model = rho < 0.25; // refactorize next: an older Hessian may be what mispredicted
  }

  if (!ws.solver.factorized()) { // Newton converged without a step and none is held
    ++frame.factorizations;
    if (factorize_hessian(energy, st.x, ws.solver, ws.hessian) < 0.0) {
      st.message = "the Hessian could not be factorized (non-finite entries)";
      return false;
    }
    st.factor_at_x = true;
  }
  const bool refactorized = count_factorizations(st); // by Newton, or just above
  if (refactorized) {
    st.factor_age = 0;
    st.factor_seconds = seconds_since(start);
  } else {
    ++st.factor_age;
  }
  // Never twice in a row: if every Newton iteration refactorizes, the controls still move every
  // other call.
  if (refactorized && !st.deferred_controls && seconds_since(start) + st.control_seconds > seconds_left) {
    st.deferred_controls = true;
    st.equilibrium = false;
    st.message = "optimizing (statics this frame, controls next)";
    return true;
  }
  st.deferred_controls = false;
  const auto control_start = Clock::now();

  // 2.–3. The Gauss–Newton system through D = H⁻¹ ∂F/∂u, H the held factorization (Newton's, of
  //    the iterate before its step, or an older one).
  GaussNewtonSystem y;
  gauss_newton_system(model, goal, s, st, y);
  frame.timings.sensitivity += seconds_since(t);
  t = Clock::now();
  const double O = y.objective;
  st.objective = O;
  st.target_objective = 0.5 * feature_residuals(goal, st.x).squaredNorm();
  if (!std::isfinite(O) || !y.J.allFinite()) {
    st.message = "the objective or the sensitivity is not finite";
    return false;
  }
  if (at_equilibrium) {
    if (final_stage(s, st.weight) && st.target_objective < s.tolerance) {
      finish_stage(s, st, true);
      st.equilibrium = true;
      return true;
    }
    // Stationary? Screened with the held Hessian, decided with the exact one at x, whose
    // definiteness also says whether this equilibrium is stable.
    bool stationary = !(stationary_step_decrease(model, st, y) > kScreen * O);
    if (stationary && !st.factor_at_x) {
      ++frame.factorizations;
      const double shift = factorize_hessian(energy, st.x, ws.solver, ws.hessian);
      if (shift < 0.0) {
        st.message = "the Hessian could not be factorized (non-finite entries)";
        return false;
      }
      st.factor_at_x = true;
      st.factor_age = 0;
      count_factorizations(st);
      if (shift > 0.0) {
        // ∇E = 0 where ∇²E is indefinite: a saddle, where the optimizer's steps cannot settle
        // (an iterate walked onto a stability limit). A small push off it; the next Newton
        // iterations descend to a stable equilibrium — the body snaps, as it physically would.
        const double amplitude = 1e-3 * model.element_size;
        for (Eigen::Index i = 0; i < st.x.size(); ++i)
          st.x[i] += amplitude * std::sin(1.618 * static_cast<double>(i) + 0.5);
        st.factor_at_x = false;
        ++frame.snaps;
        st.equilibrium = false;
        st.pending_ratio = false;
        st.message = "the equilibrium was unstable: snapping to a stable one";
        return true;
      }
      gauss_newton_system(model, goal, s, st, y);
    }
    if (stationary && !(stationary_step_decrease(model, st, y) > stationary_decrease(s, st.weight) * O)) {
      finish_stage(s, st, false);
      st.equilibrium = true;
      return true;
    }
  }
  Eigen::VectorXd du = damped_step(model, y.A, y.b, st.u, y.active, st.damping);
  frame.timings.gauss_newton += seconds_since(t);
  t = Clock::now();

  // 4. The predictor along the equilibrium's tangent, halved while it inverts a triangle. The next
  //    Newton iteration would take that step too (−H⁻¹∇E(x; u + Δu) = −H⁻¹∇E(x; u) + D Δu to first
  //    order), but the frame shows x: without the predictor the body trails its controls by a
  //    sub-step (measured on the 10k bar's drag: the feature 0.3% of the body behind its target,
  //    against 1e-11 with it). With exact pins it also keeps the handles' triangles from inverting
  //    when the pinned dofs jump to their new anchors.
  Eigen::VectorXd u_new, x_new;
  bool inverts = false;
  const bool predict = du.squaredNorm() > 0.0;
  const Eigen::VectorXd tangent = !predict   ? Eigen::VectorXd(Eigen::VectorXd::Zero(st.x.size()))
                                  : y.adjoint ? ws.solver.solve(Eigen::VectorXd(y.G * du))
                                              : Eigen::VectorXd(y.D * du);
  double fraction = 1.0; // of du and of its tangent
  for (int k = 0;; ++k) {
    u_new = st.u + du;
    x_new = st.x + fraction * tangent;
    if (!predict) break;
    const Energy moved(model, ws.layout, u_new);
    if (moved.exact_pins()) moved.place_pinned(x_new); // (springs hold their nodes off the anchors)
    if (std::isfinite(moved.value(x_new))) break;
    if (k == live.max_halvings) {
      inverts = true;
      du.setZero();
      u_new = st.u;
      x_new = st.x;
      break;
    }
    du *= 0.5;
    fraction *= 0.5;
    ++frame.halvings;
    st.damping = std::min(st.damping * 4.0, kMaxDamping);
  }
  frame.timings.predictor += seconds_since(t);
  st.control_seconds = seconds_since(control_start);
  // A slowly decaying maximum: sub-steps slow down while the worker factorizes beside them (and
  // the renderer's threads run), and an estimate from the last one alone overran the budget.
  double& estimate = refactorized ? st.refactorizing_seconds : st.chord_seconds;
  estimate = std::max(seconds_since(start), 0.8 * estimate);
  const bool moved = du.squaredNorm() > 0.0;
  st.base_objective = O;
  st.predicted_objective = O - predicted_decrease(y.A, y.b, du);
  st.pending_ratio = moved;
  if (moved) {
    st.u_before = st.u;
    st.x_before = st.x;
    st.step_targets = goal.targets;
    st.step_weight = st.weight;
  }
  st.u = std::move(u_new);
  st.x = std::move(x_new);
  if (moved) st.factor_at_x = false;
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
  if (settings.regularizer.weight > 0 && settings.regularizer.kind == RegularizerKind::elastic)
    throw std::invalid_argument("IK: the elastic regularizer is not least squares; use lbfgs or gradient-descent");
  LiveIkState st;
  st.u = model.controls.bounded() ? model.controls.project(u0) : u0;
  st.x = x0;
  st.workspace = like ? std::make_unique<StaticsWorkspace>(*like) : std::make_unique<StaticsWorkspace>(model);
  st.weight = settings.regularizer.weight;
  st.message = "starting";
  return st;
}

void live_ik_set_controls(const Model& model, LiveIkState& st, const Eigen::VectorXd& u) {
  if (u.size() != model.num_controls())
    throw std::invalid_argument("live_ik_set_controls: expected " + std::to_string(model.num_controls()) +
                                " controls, got " + std::to_string(u.size()));
  const Eigen::VectorXd v = model.controls.bounded() ? model.controls.project(u) : u;
  if (v == st.u) return;
  st.u = v;
  st.settled = false;
  st.reached = false;
  st.equilibrium = false;
  st.factor_at_x = false;
  st.pending_ratio = false;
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
  while (!st.settled) {
    const bool ok = substep(model, goal, settings, st, live, newton, frame, live.seconds - seconds_since(t0));
    ++frame.substeps;
    if (!ok) {
      frame.failed = true;
      break;
    }
    if (live.max_substeps > 0 && frame.substeps >= live.max_substeps) break;
    // The next sub-step, estimated by the last one of its kind (one that refactorizes, or not).
    const double next = will_refactorize(st, live) ? std::max(st.refactorizing_seconds, st.chord_seconds)
                                                   : st.chord_seconds;
    if (seconds_since(t0) + next > live.seconds) break;
  }
  frame.seconds = seconds_since(t0);
  frame.message = st.message;
  return frame;
}

} // namespace softmanip
