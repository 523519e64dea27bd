// Optimizers over the controls u: Gauss–Newton / Levenberg–Marquardt, gradient descent with the
// course's backtracking, and L-BFGS; continuation on the regularizer weight. Every trial point is
// a statics solve warm-started from the current equilibrium; a failed solve rejects the trial.
//
// Bounds (ControlLayout::lower/upper) are honoured by all three with an active set: a control at
// a bound whose descent direction points outside is held there, the step is taken in the other
// controls, and every trial point is projected onto the box. Without bounds the arithmetic is
// exactly the unbounded method's.

#include "softmanip/ik/ik.hpp"

#include "ik/box_steps.hpp"
#include "ik/continuation.hpp"
#include "ik/least_squares.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace softmanip {

namespace {

constexpr int kLbfgsMemory = 8;
constexpr double kMaxDamping = 1e12;

double target_objective(const IkTargets& goal, const Eigen::VectorXd& x) {
  return 0.5 * feature_residuals(goal, x).squaredNorm();
}

/// A stage is finished: move on to the next weight of the continuation, or stop.
void finish_stage(const Model& model, const IkTargets& goal, const IkSettings& s, IkState& st, bool stalled,
                  const std::string& why) {
  if (final_stage(s, st.weight)) {
    st.done = true;
    st.stalled = stalled;
    st.message = why;
    return;
  }
  ++st.stage;
  st.weight = next_stage_weight(s, st.stage, st.weight);
  st.objective = objective_value(model, goal, s.regularizer, st.weight, st.eq.x);
  st.lbfgs_s.clear();
  st.lbfgs_y.clear();
  st.gradient.resize(0);
}


struct Trial {
  Equilibrium eq;
  double objective = 0.0;
};

/// Statics at the trial controls u, warm-started from `predicted` when given (a first-order
/// prediction x* + (dx/du) Δu), else from the current equilibrium. A prediction that inverts a
/// triangle or from which Newton fails is retried from the current equilibrium.
Trial try_controls(const Model& model, const IkTargets& goal, const IkSettings& s, const IkState& st,
                   const Eigen::VectorXd& u, const NewtonSettings& newton, IkIteration& it,
                   const Eigen::VectorXd* predicted = nullptr) {
  Trial t{solve_equilibrium(model, u, predicted ? *predicted : st.eq.x, *st.spare, newton), 0.0};
  ++it.statics_solves;
  it.newton_iterations += t.eq.report.iterations;
  if (!t.eq.ok && predicted) {
    t.eq = solve_equilibrium(model, u, st.eq.x, *st.spare, newton);
    ++it.statics_solves;
    it.newton_iterations += t.eq.report.iterations;
  }
  t.objective = t.eq.ok ? objective_value(model, goal, s.regularizer, st.weight, t.eq.x)
                        : std::numeric_limits<double>::infinity();
  return t;
}

void accept(IkState& st, Trial&& t, IkIteration& it) {
  it.step_norm = (t.eq.u - st.eq.u).norm();
  st.eq = std::move(t.eq);
  st.objective = t.objective;
  std::swap(st.workspace, st.spare); // the trial's factorization is now the current one
}

Eigen::VectorXd gradient_at(const Model& model, const IkTargets& goal, const IkSettings& s, const IkState& st,
                            const NewtonSettings& newton) {
  const GradientContext ctx{model, goal, s.regularizer, st.weight, st.eq, *st.workspace, newton, s.fd_step};
  return objective_gradient_u(ctx, s.gradient);
}

void iterate_gauss_newton(const Model& model, const IkTargets& goal, const IkSettings& s, IkState& st,
                          const NewtonSettings& newton, IkIteration& it) {
  const GradientContext ctx{model, goal, s.regularizer, st.weight, st.eq, *st.workspace, newton, s.fd_step};
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  const Eigen::MatrixXd dxdu = equilibrium_jacobian(ctx);
  least_squares_system(model, goal, s.regularizer, st.weight, st.eq.x, dxdu, r, J);
  const Eigen::MatrixXd A = J.transpose() * J;
  const Eigen::VectorXd b = J.transpose() * r;
  const double diag_floor = 1e-12 * std::max(A.diagonal().maxCoeff(), 1e-300);
  const double O0 = st.objective;
  const ControlLayout& box = model.controls;
  const std::vector<bool> active = active_set(box, st.eq.u, b);
  while (st.damping <= kMaxDamping) {
    Eigen::MatrixXd Ad = A;
    for (Eigen::Index i = 0; i < A.rows(); ++i) Ad(i, i) += st.damping * std::max(A(i, i), diag_floor);
    // The step within the box: the free controls' step, projected (du = P(u + du) − u).
    const Eigen::VectorXd du_free = solve_free(Ad, b, active);
    const Eigen::VectorXd u_step = st.eq.u + du_free;
    const bool clipped = box.bounded() &&
                         ((u_step.array() < box.lower.array()).any() || (u_step.array() > box.upper.array()).any());
    const Eigen::VectorXd du = clipped ? Eigen::VectorXd(box.project(u_step) - st.eq.u) : du_free;
    // The decrease the Gauss–Newton model ½‖r + J du‖² promises. When even that is below the
    // stationarity threshold, no trial can show a decrease above round-off: the stage is
    // stationary, and trying would only grow the damping solve after solve (measured on the 10k
    // bar: 17 statics solves in one frame before this test).
    const double predicted = -(b.dot(du) + 0.5 * du.dot(A * du));
    if (!(predicted > stationary_decrease(s, st.weight) * O0)) {
      // A step cut short by the bounds can promise nothing while a shorter one, closer to the
      // free gradient, still descends: damp more before calling the stage stationary.
      // (Only when the bounds did cut it: u + du − u differs from du by round-off alone.)
      if (clipped && st.damping * 10.0 <= kMaxDamping) {
        st.damping *= 10.0;
        continue;
      }
      break;
    }
    // Predictor: the tangent of the equilibrium path, x*(u + Δu) ≈ x* + (dx/du) Δu. Newton then
    // starts within O(‖Δu‖²) of the trial's equilibrium (measured on the 10k bar: the frames of
    // large target moves went from 3 Newton iterations to 1–2).
    const Eigen::VectorXd x_predicted = st.eq.x + dxdu * du;
    Trial t = try_controls(model, goal, s, st, st.eq.u + du, newton, it, &x_predicted);
    if (t.objective < O0) {
      // The damping follows the gain ratio ρ = actual / predicted decrease (Nielsen's update):
      // a step the model predicted well (ρ near 1) shrinks λ up to 3 times, a poorly predicted one
      // (ρ near 0) raises it. Dividing by 3 on every decrease instead makes the next, longer step
      // fail whenever the model is poor, and λ zig-zags (×10 on the rejection, ÷3 on the next
      // success) at two statics solves per iteration.
      const double rho = (O0 - t.objective) / predicted;
      accept(st, std::move(t), it);
      const double factor = std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      st.damping = std::clamp(st.damping * factor, 1e-12, kMaxDamping);
      st.damping_growth = 2.0;
      it.damping = st.damping;
      if (st.objective >= O0 * (1.0 - stationary_decrease(s, st.weight)))
        finish_stage(model, goal, s, st, true, "stationary: the objective stopped decreasing");
      return;
    }
    st.damping *= st.damping_growth;
    st.damping_growth *= 2.0;
  }
  it.damping = st.damping;
  st.damping = 1e-3;
  st.damping_growth = 2.0;
  finish_stage(model, goal, s, st, true, "stationary: no damped Gauss-Newton step decreases the objective");
}

void iterate_gradient_descent(const Model& model, const IkTargets& goal, const IkSettings& s, IkState& st,
                              const NewtonSettings& newton, IkIteration& it) {
  const ControlLayout& box = model.controls;
  const Eigen::VectorXd g0 = gradient_at(model, goal, s, st, newton);
  const Eigen::VectorXd g = free_part(g0, active_set(box, st.eq.u, g0));
  if (g.squaredNorm() == 0.0) {
    finish_stage(model, goal, s, st, true, "stationary: every descent direction leaves the control bounds");
    return;
  }
  // The course's backtracking from α = 1 (slow where the controls' units make ‖g‖ small, such
  // as a pressure of hundreds: L-BFGS and Gauss–Newton are the methods for those).
  double alpha = 1.0;
  for (int k = 0; k <= 15; ++k, alpha *= 0.5) {
    Trial t = try_controls(model, goal, s, st, box.project(st.eq.u - alpha * g), newton, it);
    if (t.objective < st.objective) {
      const double O0 = st.objective;
      accept(st, std::move(t), it);
      if (st.objective >= O0 * (1.0 - stationary_decrease(s, st.weight) * 1e-2))
        finish_stage(model, goal, s, st, true, "stationary: the objective stopped decreasing");
      return;
    }
  }
  finish_stage(model, goal, s, st, true, "stationary: no step along -dO/du decreases the objective");
}

/// Two-loop recursion: d = −H_k g with the L-BFGS inverse-Hessian approximation.
Eigen::VectorXd lbfgs_direction(const IkState& st, const Eigen::VectorXd& g) {
  Eigen::VectorXd q = g;
  const size_t m = st.lbfgs_s.size();
  std::vector<double> alpha(m), rho(m);
  for (size_t k = m; k-- > 0;) {
    rho[k] = 1.0 / st.lbfgs_y[k].dot(st.lbfgs_s[k]);
    alpha[k] = rho[k] * st.lbfgs_s[k].dot(q);
    q -= alpha[k] * st.lbfgs_y[k];
  }
  if (m > 0) q *= st.lbfgs_s.back().dot(st.lbfgs_y.back()) / st.lbfgs_y.back().squaredNorm();
  for (size_t k = 0; k < m; ++k) {
    const double beta = rho[k] * st.lbfgs_y[k].dot(q);
    q += (alpha[k] - beta) * st.lbfgs_s[k];
  }
  return -q;
}

void iterate_lbfgs(const Model& model, const IkTargets& goal, const IkSettings& s, IkState& st,
                   const NewtonSettings& newton, IkIteration& it) {
  if (st.gradient.size() == 0) st.gradient = gradient_at(model, goal, s, st, newton);
  const ControlLayout& box = model.controls;
  const std::vector<bool> active = active_set(box, st.eq.u, st.gradient);
  // With bounds, the quasi-Newton model lives on the free controls: its memory is restarted
  // whenever the active set changes (projected L-BFGS).
  if (active != st.lbfgs_active) {
    st.lbfgs_s.clear();
    st.lbfgs_y.clear();
    st.lbfgs_active = active;
  }
  const Eigen::VectorXd g = st.gradient;
  const Eigen::VectorXd gf = free_part(g, active);
  if (gf.squaredNorm() == 0.0) {
    finish_stage(model, goal, s, st, true, "stationary: every descent direction leaves the control bounds");
    return;
  }
  Eigen::VectorXd d = free_part(lbfgs_direction(st, gf), active);
  if (!(gf.dot(d) < 0)) {
    st.lbfgs_s.clear();
    st.lbfgs_y.clear();
    d = -gf;
  }
  // Without memory the direction is −g, whose length depends on the controls' units: a pressure
  // of hundreds gets a step of 1e-5. Stretch it to the Polyak step O/‖g‖² (what a linear model of
  // O ≥ 0 needs to reach 0) when that is longer; controls of unit scale keep −g.
  if (st.lbfgs_s.empty()) d *= std::max(1.0, st.objective / gf.squaredNorm());
  double alpha = 1.0;
  for (int k = 0; k <= 20; ++k, alpha *= 0.5) {
    const Eigen::VectorXd u_trial = box.project(st.eq.u + alpha * d);
    Trial t = try_controls(model, goal, s, st, u_trial, newton, it);
    // Armijo along the projected path: the decrease g·(P(u + αd) − u) predicts.
    const double decrease = box.bounded() ? g.dot(u_trial - st.eq.u) : alpha * g.dot(d);
    if (t.objective <= st.objective + 1e-4 * decrease) {
      const double O0 = st.objective;
      const Eigen::VectorXd u0 = st.eq.u;
      accept(st, std::move(t), it);
      st.gradient = gradient_at(model, goal, s, st, newton);
      const Eigen::VectorXd sk = st.eq.u - u0, yk = free_part(st.gradient - g, active);
      if (sk.dot(yk) > 1e-12 * sk.norm() * yk.norm()) {
        st.lbfgs_s.push_back(sk);
        st.lbfgs_y.push_back(yk);
        if (st.lbfgs_s.size() > kLbfgsMemory) {
          st.lbfgs_s.erase(st.lbfgs_s.begin());
          st.lbfgs_y.erase(st.lbfgs_y.begin());
        }
      }
      if (st.objective >= O0 * (1.0 - stationary_decrease(s, st.weight) * 1e-2))
        finish_stage(model, goal, s, st, true, "stationary: the objective stopped decreasing");
      return;
    }
  }
  finish_stage(model, goal, s, st, true, "stationary: the line search found no decrease");
}

} // namespace

IkState ik_start(const Model& model, const IkTargets& goal, const IkSettings& s, const Eigen::VectorXd& u0,
                 const Eigen::VectorXd& x0, const NewtonSettings& newton) {
  if (goal.features.size() != goal.targets.size())
    throw std::invalid_argument("IK: one target per feature is required");
  if (u0.size() != model.num_controls()) throw std::invalid_argument("IK: control vector has the wrong length");
  for (Eigen::Index k = 0; k < u0.size(); ++k)
    if (!(u0[k] >= model.controls.lower[k] && u0[k] <= model.controls.upper[k]))
      throw std::invalid_argument("IK: the start control " + control_name(model.controls, static_cast<int>(k)) +
                                  " lies outside its bounds");
  if (s.method == IkMethod::gauss_newton && s.regularizer.weight > 0 && s.regularizer.kind == RegularizerKind::elastic)
    throw std::invalid_argument("IK: the elastic regularizer is not least squares; use lbfgs or gradient-descent");
  IkState st;
  st.workspace = std::make_unique<StaticsWorkspace>(model);
  st.eq = solve_equilibrium(model, u0, x0, *st.workspace, newton);
  int start_solves = 1, start_iterations = st.eq.report.iterations;
  if (!st.eq.ok && stalled_far_from_equilibrium(st.eq.report)) {
    // The start control's statics stalled far from equilibrium: reach it through automatic load
    // steps from the rest state (solve_statics_continued), then establish the equilibrium there
    // (its factorization at x*) from that solution.
    Eigen::VectorXd x = x0;
    ContinuationSettings continuation;
    continuation.full_load_first = false; // that is the solve that just stalled
    const SteppedStatics stepped = solve_statics_continued(model, u0, x, *st.workspace, newton, continuation);
    // Its steps and rejected attempts (less the stalled full solve, counted above), and the
    // equilibrium solve below.
    start_solves += static_cast<int>(stepped.steps.size()) + stepped.rejected_steps;
    start_iterations += stepped.iterations;
    const int steps = static_cast<int>(stepped.steps.size());
    if (!stepped.converged)
      throw std::runtime_error("IK: initial statics failed: " +
                               (stepped.message.empty() ? stepped.steps.back().message : stepped.message));
    st.eq = solve_equilibrium(model, u0, x, *st.workspace, newton);
    if (!st.eq.ok) throw std::runtime_error("IK: initial " + st.eq.message);
    start_iterations += st.eq.report.iterations;
    std::ostringstream m;
    m << "the initial statics stalled far from equilibrium in one solve and was reached in " << steps
      << " automatic load steps (load factors";
    for (double f : stepped.load_factors) m << ' ' << f;
    m << ")";
    st.start_note = m.str();
  }
  if (!st.eq.ok) throw std::runtime_error("IK: initial " + st.eq.message);
  // Trials share the layout and symbolic analysis (and start from the same factorization).
  st.spare = std::make_unique<StaticsWorkspace>(*st.workspace);
  st.weight = s.regularizer.weight;
  st.objective = objective_value(model, goal, s.regularizer, st.weight, st.eq.x);
  IkIteration first;
  first.objective = st.objective;
  first.target_objective = target_objective(goal, st.eq.x);
  first.weight = st.weight;
  first.statics_solves = start_solves;
  first.newton_iterations = start_iterations;
  st.history.push_back(first);
  if (goal.features.empty() || model.num_controls() == 0) {
    st.done = true;
    st.message = goal.features.empty() ? "no features: nothing to reach" : "no controls: nothing to move";
  }
  return st;
}

void ik_iterate(const Model& model, const IkTargets& goal, const IkSettings& s, IkState& st,
                const NewtonSettings& newton) {
  if (st.done) return;
  if (final_stage(s, st.weight) && target_objective(goal, st.eq.x) < s.tolerance && st.weight == 0.0) {
    st.done = true;
    st.message = "targets reached";
    return;
  }
  IkIteration it;
  it.weight = st.weight;
  switch (s.method) {
  case IkMethod::gauss_newton: iterate_gauss_newton(model, goal, s, st, newton, it); break;
  case IkMethod::gradient_descent: iterate_gradient_descent(model, goal, s, st, newton, it); break;
  case IkMethod::lbfgs: iterate_lbfgs(model, goal, s, st, newton, it); break;
  }
  it.objective = st.objective;
  it.target_objective = target_objective(goal, st.eq.x);
  st.history.push_back(it);
  if (!st.done && st.weight == 0.0 && it.target_objective < s.tolerance) {
    st.done = true;
    st.stalled = false;
    st.message = "targets reached";
  }
}

IkResult solve_ik(const Model& model, const IkTargets& goal, const IkSettings& s, const Eigen::VectorXd& u0,
                  const Eigen::VectorXd& x0, const NewtonSettings& newton) {
  IkState st = ik_start(model, goal, s, u0, x0, newton);
  int iterations = 0;
  while (!st.done && iterations < s.max_iterations) {
    ik_iterate(model, goal, s, st, newton);
    ++iterations;
  }
  IkResult res;
  res.u = st.eq.u;
  res.x = st.eq.x;
  res.objective = target_objective(goal, st.eq.x);
  const Eigen::VectorXd r = feature_residuals(goal, st.eq.x);
  for (Eigen::Index f = 0; f < r.size() / 2; ++f)
    res.max_feature_error = std::max(res.max_feature_error, r.segment<2>(2 * f).norm());
  res.reachable = res.objective < s.tolerance;
  res.converged = st.done;
  res.iterations = iterations;
  const std::vector<int> side = model.controls.at_bound(res.u);
  for (int k = 0; k < static_cast<int>(side.size()); ++k)
    if (side[k] != 0)
      res.active_bounds.push_back({k, side[k], side[k] < 0 ? model.controls.lower[k] : model.controls.upper[k]});
  res.history = std::move(st.history);
  res.start_note = st.start_note;
  if (st.done) {
    res.message = st.message;
    if (!res.reachable) {
      std::ostringstream m;
      m << "; targets not reached (O = " << res.objective << ", max feature error " << res.max_feature_error
        << "): not reachable from here, this is the best least-squares fit the method found";
      res.message += m.str();
    }
  } else {
    std::ostringstream m;
    m << "iteration limit (" << s.max_iterations << ") reached with O = " << res.objective;
    res.message = m.str();
  }
  return res;
}

} // namespace softmanip
