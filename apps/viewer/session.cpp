// The viewer's session (see session.hpp). No GL, GLFW, ImGui or view in here.

#include "session.hpp"
#include "box.hpp"

#include "softmanip/io/writers.hpp"

#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/material.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <regex>
#include <sstream>

namespace softmanip::viewer {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Simulated time runs at this fraction of wall time in slow motion.
constexpr double kSlowMotionFactor = 0.2;
/// At most this many implicit-Euler steps per frame (the rest of the time is dropped, not owed).
constexpr int kMaxStepsPerFrame = 4;

/// A fixed pseudo-random direction of length-scale 1 per entry (deterministic runs), for pushing a
/// state off an unstable equilibrium (buckling fold) before re-solving.
Eigen::VectorXd push_direction(Eigen::Index n) {
  std::mt19937 rng(20240611u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::VectorXd noise(n);
  for (Eigen::Index k = 0; k < n; ++k) noise[k] = unit(rng);
  return noise;
}

} // namespace

const char* to_string(Mode m) { return m == Mode::simulate ? "simulate" : "manipulate"; }

bool from_string(const std::string& s, Mode& m) {
  if (s == "simulate")
    m = Mode::simulate;
  else if (s == "manipulate")
    m = Mode::manipulate;
  else
    return false;
  return true;
}

// ───────────────────────────── construction, scene ─────────────────────────────

Session::Session(Scene scene, std::string name) { load(std::move(scene), std::move(name)); }

Session::~Session() { wait_for_checks(); }

void Session::load(Scene scene, std::string name) {
  wait_for_checks();
  energy_check_.reset();
  gradient_check_.reset();
  scene_ = std::move(scene);
  scene_name_ = std::move(name);
  params_.material = scene_.material;
  params_.pin_stiffness = scene_.pin_stiffness;
  params_.exact_pins = scene_.pin_mode == PinMode::exact;
  params_.gravity = scene_.gravity.squaredNorm() > 0.0;
  params_.timestep = scene_.timestep;
  scene_gravity_ = params_.gravity ? scene_.gravity : Vector2d(0.0, -10.0);
  ik_settings_ = scene_.ik;
  ws_.reset();
  rebuild_model(true);
  ++topology_version_;
  Box rest;
  for (int i = 0; i < model_->num_nodes; ++i)
    rest.extend(node(model_->rest, i));
  arrow_length_ = kArrowLengthFraction * (rest.extent() > 0.0 ? rest.extent() : 1.0);
  reset_state();
  if (observer_) observer_->scene_replaced();
}

Eigen::VectorXd Session::gravity_vector() const {
  return params_.gravity ? Eigen::VectorXd(scene_gravity_) : Eigen::VectorXd(Eigen::VectorXd::Zero(2));
}

Scene Session::physics_scene() const {
  Scene s = scene_;
  s.material = params_.material;
  s.pin_stiffness = params_.pin_stiffness;
  s.pin_mode = params_.exact_pins ? PinMode::exact : PinMode::penalty;
  s.gravity = gravity_vector();
  s.timestep = params_.timestep;
  return s;
}

void Session::rebuild_model(bool topology_changed) {
  live_.reset(); // first: its worker may still be factorizing with the old model
  live_statics_.reset();
  model_ = std::make_unique<Model>(build_model(physics_scene()));
  // The Hessian pattern depends on the topology (triangles, pinned nodes) only.
  if (topology_changed || !ws_) ws_ = std::make_unique<StaticsWorkspace>(*model_);
  ik_.reset();
  live_.reset();
  pending_step_.resize(0);
  ++model_version_;
  ik_dirty_ = true;
  invalidate_x();
}

void Session::clear_ik_state() {
  ik_.reset();
  live_.reset();
  live_statics_.reset();
  pending_step_.resize(0);
  ik_dirty_ = true;
  ik_status_ = {};
  objective_log_.clear();
}

void Session::reset_state() {
  const int m = model_->num_controls();
  x_ = model_->rest;
  v_ = Eigen::VectorXd::Zero(model_->num_dofs());
  u_ = model_->controls.project(scene_.control.size() == m ? scene_.control
                                                           : Eigen::VectorXd(Eigen::VectorXd::Zero(m)));
  // The rest positions are the pins' rest state (no tension, no pressure): the last good control
  // for them is u = 0.
  solved_u_ = Eigen::VectorXd::Zero(m);
  targets_ = scene_.targets;
  time_accumulator_ = 0.0;
  clear_ik_state();
  status_ = {};
  if (observer_) observer_->state_reset();
  invalidate_x();
}

void Session::reset() { reset_state(); }

Scene Session::current_scene() const {
  Scene s = physics_scene();
  s.control = u_;
  s.targets = targets_;
  s.ik = ik_settings_;
  return s;
}

std::string Session::save_scene(const std::string& path) const {
  if (path.empty()) return "no file name given";
  std::string text;
  try {
    text = scene_to_json(current_scene());
  } catch (const std::exception& e) {
    return std::string("cannot serialize the scene: ") + e.what();
  }
  try {
    io::AtomicFile out(path); // a temporary beside it, renamed into place when complete
    out.write(text);
    out.commit();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

std::string Session::save_result(const std::string& path) const {
  try {
    const Scene scene = current_scene(); // its targets and IK settings: the run as shown
    io::OutputData data;
    data.scene = &scene;
    data.model = model_.get();
    data.x = x_;
    data.u = solved_u_;
    data.picture.title = "softmanip-viewer: " + scene_name_;
    IkResult result;
    io::IkRecord record;
    if (mode_ == Mode::manipulate && !scene_.features.empty()) {
      result.u = solved_u_;
      result.x = x_;
      result.objective = target_objective();
      const std::vector<Vector2d> fp = feature_positions();
      for (size_t f = 0; f < fp.size() && f < targets_.size(); ++f)
        result.max_feature_error = std::max(result.max_feature_error, (fp[f] - targets_[f]).norm());
      result.converged = ik_status_.done;
      result.reachable = result.objective < ik_settings_.tolerance;
      result.iterations = ik_status_.iterations;
      result.message = ik_status_.message;
      if (ik_) {
        result.history = ik_->history;
        result.start_note = ik_->start_note;
      } else {
        for (const double O : objective_log_) result.history.push_back(IkIteration{O, O, 0.0, 0.0, 0.0, 0, 0});
      }
      const ControlLayout& layout = model_->controls;
      for (int k = 0; k < static_cast<int>(layout.specs.size()); ++k) {
        const Range& r = layout.specs[static_cast<std::size_t>(k)].range;
        if (solved_u_[k] <= r.lower) result.active_bounds.push_back({k, -1, r.lower});
        else if (solved_u_[k] >= r.upper) result.active_bounds.push_back({k, +1, r.upper});
      }
      record.scene = &scene;
      record.model = model_.get();
      record.result = &result;
      record.settings = ik_settings_;
      data.content = io::ik_result;
      data.ik = &record;
    } else {
      data.content = io::equilibrium;
      data.summary["converged"] = status_.ok;
      data.summary["iterations"] = status_.iterations;
      data.summary["gradient_norm"] = status_.gradient_norm;
      data.summary["message"] = status_.message;
      data.summary["dynamics"] = dynamics_;
    }
    io::write_output(path, data);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

std::string Session::load_file(const std::string& name) {
  try {
    Scene scene = load_named_scene(name);
    load(std::move(scene), name);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

bool GradientCheckResult::all_passed() const {
  if (!error.empty()) return false;
  for (size_t k = 1; k < paths.size(); ++k)
    if (!paths[k].error.empty() || !paths[k].passed) return false;
  return paths.size() > 1;
}

// ───────────────────────────── picking and dragging ─────────────────────────────

Vector2d Session::handle_translation(int h) const {
  const int k = model_->controls.handles[h].translation;
  return k >= 0 ? Vector2d(u_.segment<2>(k)) : Vector2d::Zero();
}

double Session::handle_angle(int h) const {
  const int k = model_->controls.handles[h].angle;
  return k >= 0 ? u_[k] : 0.0;
}

Vector2d Session::handle_center(int h) const { return model_->handle_centers[h] + handle_translation(h); }

Vector2d Session::handle_tip(int h) const {
  if (!handle_movable(h)) return handle_center(h);
  return handle_center(h) + rotation(handle_angle(h)) * Vector2d(0.0, arrow_length_);
}

// ───────────────────────────── energy actuators ─────────────────────────────

int Session::num_actuator_controls(int a) const {
  return a < 0 || a >= num_actuators() ? 0 : static_cast<int>(model_->controls.actuators[a].size());
}

double Session::actuator_value(int a, int c) const {
  if (c < 0 || c >= num_actuator_controls(a)) return 0.0;
  return u_[model_->controls.actuators[a][c]];
}

const ControlSpec& Session::actuator_spec(int a, int c) const {
  return model_->controls.specs[model_->controls.actuators[a][c]];
}

void Session::set_actuator_value(int a, double value, int c) {
  if (mode_ != Mode::simulate || c < 0 || c >= num_actuator_controls(a) || !std::isfinite(value)) return;
  const int k = model_->controls.actuators[a][c];
  u_[k] = std::clamp(value, model_->controls.lower[k], model_->controls.upper[k]);
  ik_dirty_ = true;
}

double Session::force_scale() const { return body_weight(*model_, scene_gravity_); }

Range Session::actuator_slider_range(int a, int c) const {
  // A range end that is infinite (a cable's tension has none above, a cavity's pressure none at
  // all by default) still needs a slider end. The natural force scale of a scene is the body's
  // weight W = Σ m |g|: a cable at T = W lifts the body's weight, so a span of
  // actuator_span_factor (default 10) weights reaches strong bending on the course's bar (a
  // tension of a few W curls it) while keeping the slider fine enough near 0. A pressure acts as
  // p × length: the same force spread over the cavity's size ℓ = √|A| (rest area A), so its span
  // is factor · W / ℓ, both ways (inflate and deflate) when the range has neither end. The
  // factor is adjustable in the panel for stiffer or heavier scenes.
  const Range range = actuator_spec(a, c).range;
  double span = actuator_span_factor_ * force_scale();
  const Actuator& act = *model_->actuators[a];
  if (act.closed()) {
    const std::vector<Vector2d> loop = act.polyline(model_->rest);
    double area = 0.0;
    for (size_t k = 0; k < loop.size(); ++k) {
      const Vector2d& p = loop[k];
      const Vector2d& q = loop[(k + 1) % loop.size()];
      area += 0.5 * (p.x() * q.y() - p.y() * q.x());
    }
    const double size = std::sqrt(std::abs(area));
    if (size > 0.0) span /= size;
  }
  if (!(span > 0.0) || !std::isfinite(span)) span = 1.0;
  Range r = range;
  const bool lo = std::isfinite(range.lower), hi = std::isfinite(range.upper);
  if (!lo && !hi) r = {-span, span};
  else if (!hi) r.upper = std::max(range.lower, 0.0) + span;
  else if (!lo) r.lower = std::min(range.upper, 0.0) - span;
  const double v = actuator_value(a, c); // within the true range: u_ is kept in the box
  r.lower = std::min(r.lower, v);
  r.upper = std::max(r.upper, v);
  return r;
}

// ───────────────────────────── switches ─────────────────────────────

void Session::set_mode(Mode m) {
  if (m == mode_) return;
  if (mode_ == Mode::manipulate) v_.setZero(); // the optimizer's iterates are not a motion
  mode_ = m;
  if (observer_) observer_->state_reset();
  clear_ik_state();
  time_accumulator_ = 0.0;
}

void Session::set_dynamics(bool on) {
  dynamics_ = on;
  v_.setZero();
  time_accumulator_ = 0.0;
}

void Session::set_parameters(const Parameters& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(p.pin_stiffness) || !positive(p.timestep)) return;
  try { // the model's declared parameter bounds
    validate_material(p.material, "/material");
  } catch (const InputError&) {
    return;
  }
  const bool pins = p.exact_pins != params_.exact_pins;
  if (pins && p.exact_pins) { // a node on two handles cannot sit on two anchors
    Scene s = current_scene();
    s.pin_mode = PinMode::exact;
    try {
      validate_scene(s);
    } catch (const InputError& e) {
      parameter_notice_ = std::string("exact pins refused: ") + e.what();
      return;
    }
  }
  parameter_notice_.clear();
  const bool physics = p.material != params_.material ||
                       p.pin_stiffness != params_.pin_stiffness || p.gravity != params_.gravity;
  params_ = p;
  // The Hessian layout depends on the pin mode (exact pins decouple their rows): a new workspace.
  if (physics || pins) rebuild_model(pins);
}

void Session::set_gravity(bool on) {
  Parameters p = params_;
  p.gravity = on;
  set_parameters(p);
}

void Session::set_ik_settings(const IkSettings& s) {
  ik_settings_ = s;
  ik_dirty_ = true;
}

void Session::set_control(const Eigen::VectorXd& u) {
  if (u.size() != u_.size()) return;
  u_ = model_->controls.project(u);
  ik_dirty_ = true;
}

void Session::set_target(int f, const Vector2d& p) {
  if (f < 0 || f >= static_cast<int>(targets_.size())) return;
  targets_[f] = p;
  ik_targets_moved_ = true;
}

std::vector<Vector2d> Session::feature_positions() const {
  std::vector<Vector2d> out;
  for (const Feature& f : scene_.features)
    out.push_back(f.position(x_));
  return out;
}

double Session::objective() const {
  if (scene_.features.size() != targets_.size()) return 0.0;
  const double weight = live_ ? live_->weight : ik_ ? ik_->weight : ik_settings_.regularizer.weight;
  return objective_value(*model_, goal(), ik_settings_.regularizer, weight, x_);
}

double Session::target_objective() const {
  if (scene_.features.size() != targets_.size()) return 0.0;
  return 0.5 * feature_residuals(goal(), x_).squaredNorm();
}

// ───────────────────────────── the per-frame step ─────────────────────────────

void Session::update(double frame_dt) {
  poll_checks();
  live_frame_ = {};
  ++frames_;
  status_.frame_iterations = 0;
  const auto t0 = Clock::now();
  const bool run = !paused_ || single_step_;
  try {
    if (run) {
      if (mode_ == Mode::simulate) {
        if (dynamics_)
          step_dynamics(frame_dt);
        else
          step_statics();
      } else {
        step_ik(budget_);
      }
    }
  } catch (const std::exception& e) {
    // Nothing above should throw; if it does, the last good state stays and the panel says why.
    status_.ok = false;
    status_.failure = std::string("unexpected error: ") + e.what();
    ++status_.failures;
  }
  single_step_ = false;
  solver_seconds_ = seconds_since(t0);
  if (observer_) observer_->stepped();
}

bool Session::step_live_statics() {
  // Where a factorization costs more than a quarter of the frame's budget, statics runs as live
  // IK without features: chord steps with the held factorization, refactorized on the worker
  // thread, so that no frame waits for a factorization (a large mesh in an indefinite region
  // took frames of 100–300 ms retrying shifted factorizations).
  if (single_step_ || statics_factor_seconds_ <= 0.25 * budget_) return false;
  if (!live_statics_) live_statics_ = std::make_unique<LiveIkState>(live_ik_start(*model_, IkSettings{}, u_, x_, ws_.get()));
  live_ik_set_controls(*model_, *live_statics_, u_);
  if (live_statics_->settled) return true;
  LiveIkSettings live;
  live.seconds = budget_;
  live.background = true;
  const LiveIkFrame f = live_ik_step(*model_, IkTargets{}, IkSettings{}, *live_statics_, live, newton_);
  if (f.failed) { // the last good state stays; the ordinary solve (and its approach) takes over
    live_statics_.reset();
    statics_factor_seconds_ = 0.0;
    return false;
  }
  status_.frame_iterations += f.newton_iterations;
  status_.iterations = f.newton_iterations;
  if (f.substeps > 0) {
    x_ = live_statics_->x;
    invalidate_x();
  }
  status_.ok = true;
  status_.partial = !live_statics_->settled;
  status_.failure.clear();
  status_.message = live_statics_->settled ? "converged (live statics)" : "live statics: on the way to the equilibrium";
  if (live_statics_->settled) solved_u_ = u_;
  return true;
}

void Session::step_statics() {
  if (step_live_statics()) return;
  live_statics_.reset();
  Eigen::VectorXd x = x_;
  // Within the frame's budget: an unfinished solve shows its last iterate and goes on next frame.
  NewtonSettings budgeted = newton_;
  if (!single_step_) budgeted.budget.seconds = budget_;
  const NewtonReport r = solve_statics(*model_, u_, x, *ws_, budgeted);
  if (r.factorizations > 0) statics_factor_seconds_ = r.timings.factorization / r.factorizations;
  status_.frame_iterations += r.iterations;
  status_.iterations = r.iterations;
  status_.message = r.message;
  if (r.interrupted) {
    x_ = std::move(x);
    invalidate_x();
    status_.ok = true;
    status_.partial = true; // on the way to the equilibrium of u
    status_.failure.clear();
    status_.gradient_norm = r.gradient_norm;
    return;
  }
  if (r.converged) {
    if (r.iterations > 0) {
      x_ = std::move(x);
      invalidate_x();
    }
    solved_u_ = u_;
    status_.ok = true;
    status_.partial = false;
    status_.failure.clear();
    status_.gradient_norm = r.gradient_norm;
    return;
  }
  ++status_.failures;
  status_.ok = false;
  status_.partial = false;
  status_.failure = "statics failed: " + r.message;
  if (!approach_on_failure || solved_u_.size() != u_.size() || solved_u_ == u_) return;
  // Move part of the way from the last good control; the next frames continue from there.
  for (double f : {0.5, 0.25, 0.125}) {
    const Eigen::VectorXd ua = solved_u_ + f * (u_ - solved_u_);
    x = x_;
    const NewtonReport ra = solve_statics(*model_, ua, x, *ws_, newton_);
    status_.frame_iterations += ra.iterations;
    if (ra.converged) {
      x_ = std::move(x);
      solved_u_ = ua;
      invalidate_x();
      status_.partial = true;
      status_.gradient_norm = ra.gradient_norm;
      std::ostringstream m;
      m << "; showing the equilibrium " << 100.0 * f << "% of the way from the last good control";
      status_.failure += m.str();
      return;
    }
  }
}

void Session::step_dynamics(double frame_dt) {
  live_statics_.reset(); // its x would be stale when statics comes back
  const double h = params_.timestep;
  int steps = 1;
  if (!single_step_) {
    const double dt = std::isfinite(frame_dt) && frame_dt > 0.0 ? frame_dt : 0.0;
    time_accumulator_ =
        std::min(time_accumulator_ + dt * (slow_motion_ ? kSlowMotionFactor : 1.0), kMaxStepsPerFrame * h);
    // A tiny tolerance so that update(h) takes exactly one step despite rounding.
    steps = static_cast<int>(std::floor(time_accumulator_ / h + 1e-9));
  }
  const auto t0 = Clock::now();
  double iteration_seconds = 0.0; // the longest Newton iteration of this frame's steps
  for (int k = 0; k < steps; ++k) {
    // A step's first iteration always runs: start one only if it fits in what is left.
    if (k > 0 && !single_step_ && seconds_since(t0) + iteration_seconds > budget_) return;
    DynamicsState st{x_, v_};
    // Within what is left of the frame's budget; an unfinished step resumes next frame.
    NewtonSettings budgeted = newton_;
    if (!single_step_) budgeted.budget.seconds = budget_ - seconds_since(t0);
    const NewtonReport r = step_implicit_euler(*model_, u_, h, st, *ws_, budgeted, &pending_step_);
    if (r.iterations > 0) iteration_seconds = std::max(iteration_seconds, r.timings.total / r.iterations);
    status_.frame_iterations += r.iterations;
    status_.iterations = r.iterations;
    status_.message = r.message;
    if (r.interrupted) return; // the accumulator keeps the owed time (capped: slow motion, not a backlog)
    if (!r.converged) {
      ++status_.failures;
      status_.ok = false;
      status_.partial = false;
      status_.failure = "implicit Euler step failed: " + r.message;
      time_accumulator_ = 0.0;
      return;
    }
    x_ = std::move(st.x);
    v_ = std::move(st.v);
    solved_u_ = u_;
    invalidate_x();
    status_.ok = true;
    status_.partial = false;
    status_.failure.clear();
    status_.gradient_norm = r.gradient_norm;
    if (!single_step_) time_accumulator_ = std::max(0.0, time_accumulator_ - h);
    if (k + 1 < steps && seconds_since(t0) > budget_) {
      time_accumulator_ = 0.0; // over budget: slow down rather than fall ever further behind
      return;
    }
  }
}

void Session::log_objective(double O) {
  objective_log_.push_back(O);
  if (objective_log_.size() > kMaxObjectiveLog)
    objective_log_.erase(objective_log_.begin(), objective_log_.begin() + (objective_log_.size() - kMaxObjectiveLog));
}

void Session::retarget_ik() {
  // The state ik_start(u, x) would make at the current equilibrium — which the optimizer state
  // already holds, with its factorization — for the new targets: stage 0, fresh memory, O
  // re-evaluated. ik_start itself would also build two new statics workspaces, i.e. two
  // CHOLMOD symbolic analyses (~50–100 ms at 10k triangles), on every frame of a target drag.
  ik_targets_moved_ = false;
  IkState& st = *ik_;
  // Like ik_start, make sure the start is a strict minimum (one factorization at x*, the analysis
  // reused): an accepted iterate can sit on a stability limit, where every trial would be rejected.
  bool snapped = false;
  Equilibrium eq = solve_equilibrium(*model_, st.eq.u, st.eq.x, *st.workspace, newton_);
  status_.frame_iterations += eq.report.iterations;
  if (!eq.ok && eq.message.find("strict minimum") != std::string::npos) {
    snapped = snap_to_stable(st.eq.u, st.eq.x, *st.workspace, eq);
  }
  if (!eq.ok) {
    ik_.reset();
    ++ik_status_.restarts;
    ik_status_.running = false;
    ik_status_.error = true;
    ik_status_.message = "IK could not restart: " + eq.message;
    status_.ok = false;
    status_.failure = ik_status_.message;
    ++status_.failures;
    return;
  }
  st.eq = std::move(eq);
  if (snapped) {
    ++ik_status_.snaps;
    u_ = st.eq.u;
    x_ = st.eq.x;
    solved_u_ = u_;
    invalidate_x();
  }
  const IkTargets g = goal();
  st.weight = ik_settings_.regularizer.weight;
  st.stage = 0;
  // The Levenberg–Marquardt damping is kept: it measures how far Gauss–Newton can be trusted
  // around this state, which a target that moved a little does not change. (Reset to ik_start's
  // 1e-3 on every frame of a drag, it has to climb back by ×10 trial solves each frame.)
  st.lbfgs_s.clear();
  st.lbfgs_y.clear();
  st.gradient.resize(0);
  st.done = false;
  st.stalled = false;
  st.message.clear();
  st.objective = objective_value(*model_, g, ik_settings_.regularizer, st.weight, st.eq.x);
  IkIteration first;
  first.objective = st.objective;
  first.target_objective = 0.5 * feature_residuals(g, st.eq.x).squaredNorm();
  first.weight = st.weight;
  st.history.assign(1, first);
  if (g.features.empty() || model_->num_controls() == 0) {
    st.done = true;
    st.message = g.features.empty() ? "no features: nothing to reach" : "no handles: nothing to control";
  }
  ++ik_status_.restarts;
  ik_status_.iterations = 0;
  ik_status_.done = st.done;
  ik_status_.error = false;
  ik_status_.message = st.done ? st.message : "optimizing";
  log_objective(st.objective);
}

void Session::restart_ik() {
  begin_cold_start();
  std::string snapped;
  try {
    // Warm start: the current control and configuration.
    ik_ = std::make_unique<IkState>(ik_start(*model_, goal(), ik_settings_, u_, x_, newton_));
  } catch (const std::exception& e) {
    std::string why = e.what();
    // The optimizer judges stability at the last Newton iterate, so it can stop on (or just past)
    // a stability limit, where the equilibrium at its own x* is a saddle: every warm restart from
    // there would fail again. Let the body snap to a stable equilibrium at the same control (the
    // shifted Newton steps descend from a slightly perturbed start), then start from that.
    if (why.find("strict minimum") != std::string::npos && (ik_ = start_ik_from_stable_state())) {
      snapped = "; the configuration was unstable there and snapped to a stable equilibrium";
    } else {
      ik_status_.error = true;
      ik_status_.message = "IK could not start: " + why;
      status_.ok = false;
      status_.failure = ik_status_.message;
      ++status_.failures;
      return;
    }
  }
  ik_status_.running = true;
  ik_status_.done = ik_->done;
  ik_status_.message = (ik_->done ? ik_->message : std::string("optimizing")) + snapped;
  if (!snapped.empty()) ++ik_status_.snaps;
  status_.frame_iterations += ik_->eq.report.iterations;
  status_.iterations = ik_->eq.report.iterations;
  status_.message = ik_->eq.report.message;
  status_.ok = true;
  status_.failure.clear();
  status_.gradient_norm = ik_->eq.report.gradient_norm;
  log_objective(ik_->objective);
  u_ = ik_->eq.u;
  x_ = ik_->eq.x;
  solved_u_ = u_;
  invalidate_x();
}

bool Session::snap_to_stable(const Eigen::VectorXd& u, const Eigen::VectorXd& x0, StaticsWorkspace& ws,
                              Equilibrium& eq) {
  const Eigen::VectorXd noise = push_direction(x0.size());
  const double size = arrow_length_ / kArrowLengthFraction;
  for (double amplitude : {1e-5, 1e-4, 1e-3}) {
    const Eigen::VectorXd x = x0 + amplitude * size * noise;
    Equilibrium e = solve_equilibrium(*model_, u, x, ws, newton_);
    status_.frame_iterations += e.report.iterations;
    if (e.ok) {
      eq = std::move(e);
      return true;
    }
  }
  return false;
}

std::unique_ptr<IkState> Session::start_ik_from_stable_state() {
  // The push direction, scaled to a small fraction of the size.
  const Eigen::VectorXd noise = push_direction(x_.size());
  const double size = arrow_length_ / kArrowLengthFraction;
  for (double amplitude : {1e-5, 1e-4, 1e-3}) {
    Eigen::VectorXd x = x_ + amplitude * size * noise;
    const NewtonReport r = solve_statics(*model_, u_, x, *ws_, newton_);
    status_.frame_iterations += r.iterations;
    if (!r.converged) continue;
    try {
      auto st = std::make_unique<IkState>(ik_start(*model_, goal(), ik_settings_, u_, x, newton_));
      return st;
    } catch (const std::exception&) {
      // still not a strict minimum: a larger push
    }
  }
  return nullptr;
}

void Session::begin_cold_start() {
  ik_dirty_ = false;
  ik_targets_moved_ = false;
  ik_.reset();
  ++ik_status_.restarts;
  ++ik_status_.cold_starts;
  ik_status_.iterations = 0;
  ik_status_.done = false;
  ik_status_.error = false;
  ik_status_.running = false;
}

void Session::step_live_ik(double seconds_left) {
  if (ik_dirty_ || !live_ || (ik_targets_moved_ && ik_status_.error)) {
    begin_cold_start();
    try {
      // Warm start at the current control and configuration; the viewer's workspace lends its
      // layout and analysis (no symbolic analysis here).
      live_ = std::make_unique<LiveIkState>(live_ik_start(*model_, ik_settings_, u_, x_, ws_.get()));
    } catch (const std::exception& e) {
      live_.reset();
      ik_status_.running = false;
      ik_status_.error = true;
      ik_status_.message = std::string("IK could not start: ") + e.what();
      status_.ok = false;
      status_.failure = ik_status_.message;
      ++status_.failures;
      return;
    }
    ik_status_.running = true;
  } else if (ik_targets_moved_) {
    // Only the targets moved: the live state notices and restarts its continuation itself.
    ik_targets_moved_ = false;
    ++ik_status_.restarts;
    ik_status_.iterations = 0;
  }
  if (ik_status_.error) return; // a failed step: wait for a change (targets, controls, settings)
  LiveIkSettings live;
  live.seconds = seconds_left;
  live.background = true; // refactorize on the second core while frames go on
  if (single_step_) live.max_substeps = 1;
  live_frame_ = live_ik_step(*model_, goal(), ik_settings_, *live_, live, newton_);
  const LiveIkFrame& f = live_frame_;
  status_.frame_iterations += f.newton_iterations;
  ik_status_.iterations += f.substeps;
  ik_status_.snaps += f.snaps;
  if (f.substeps > 0) {
    log_objective(live_->objective);
    u_ = live_->u;
    x_ = live_->x;
    solved_u_ = u_;
    invalidate_x();
  }
  ik_status_.done = live_->settled;
  ik_status_.message = live_->message;
  if (f.failed) {
    ik_status_.error = true;
    ik_status_.message = "IK step failed: " + f.message;
    status_.ok = false;
    status_.failure = ik_status_.message;
    ++status_.failures;
    return;
  }
  status_.ok = true;
  status_.partial = !live_->equilibrium; // the shown state is a prediction of x*(u) until settled
  status_.failure.clear();
  status_.message = live_->settled ? ik_outcome() : live_->equilibrium ? "equilibrium" : "following the targets";
  if (live_->settled) ik_status_.message = ik_outcome_detail();
}

std::string Session::ik_outcome() const {
  if (!ik_settled()) return "";
  const bool reached = live_ ? live_->reached : ik_ && !ik_->stalled;
  return reached ? "targets reached" : "stationary: the targets are not reachable; best fit found";
}

std::string Session::ik_outcome_detail() const {
  const std::string outcome = ik_outcome();
  if (outcome.empty()) return outcome;
  const double o = target_objective();
  char buf[96];
  std::snprintf(buf, sizeof buf, " (O_targets %.3e %s tolerance %.3g)", o, o < ik_settings_.tolerance ? "<" : ">=",
                ik_settings_.tolerance);
  return outcome + buf;
}

void Session::step_ik(double seconds_left) {
  live_statics_.reset();
  if (ik_settings_.method == IkMethod::gauss_newton) {
    step_live_ik(seconds_left);
    return;
  }
  live_.reset();
  if (ik_dirty_ || (ik_targets_moved_ && (!ik_ || ik_status_.error))) restart_ik();
  else if (ik_targets_moved_) retarget_ik();
  if (!ik_) return;
  const auto t0 = Clock::now();
  double last_iteration = 0.0;
  int done_now = 0;
  while (!ik_->done && ik_status_.iterations < ik_settings_.max_iterations) {
    const auto ti = Clock::now();
    try {
      ik_iterate(*model_, goal(), ik_settings_, *ik_, newton_);
    } catch (const std::exception& e) {
      ik_status_.error = true;
      ik_status_.message = std::string("IK iteration failed: ") + e.what();
      ik_->done = true;
      break;
    }
    ++done_now;
    ++ik_status_.iterations;
    const IkIteration& it = ik_->history.back();
    status_.frame_iterations += it.newton_iterations;
    log_objective(it.objective);
    last_iteration = seconds_since(ti);
    if (single_step_) break;
    // Stop when the next iteration (as long as the last one) would overrun the budget.
    if (seconds_since(t0) + last_iteration > seconds_left) break;
  }
  if (done_now > 0) {
    u_ = ik_->eq.u;
    x_ = ik_->eq.x;
    solved_u_ = u_;
    invalidate_x();
    status_.ok = true;
    status_.failure.clear();
    status_.iterations = ik_->eq.report.iterations;
    status_.message = ik_->eq.report.message;
    status_.gradient_norm = ik_->eq.report.gradient_norm;
  }
  ik_status_.done = ik_->done;
  if (!ik_status_.error) {
    if (ik_->done)
      ik_status_.message = ik_outcome_detail() + ": " + ik_->message;
    else if (ik_status_.iterations >= ik_settings_.max_iterations)
      ik_status_.message = "iteration limit (" + std::to_string(ik_settings_.max_iterations) + ") reached";
    else
      ik_status_.message = "optimizing";
  }
}

// ───────────────────────────── energy coloring ─────────────────────────────

const Eigen::VectorXd& Session::energy_densities() const {
  if (psi_version_ != x_version_) {
    psi_ = softmanip::energy_densities(*model_, x_);
    psi_range_ = energy_color_range(psi_, model_->material); // the pictures' rule (render.hpp)
    psi_version_ = x_version_;
  }
  return psi_;
}

const EnergyColorRange& Session::energy_range() const {
  energy_densities();
  return psi_range_;
}

// ───────────────────────────── derivative checks ─────────────────────────────

void Session::start_energy_check() {
  if (energy_job_.valid()) return;
  const bool with_inertia = dynamics_ && mode_ == Mode::simulate;
  energy_job_ = std::async(
      std::launch::async, [m = *model_, x = x_, u = solved_u_, v = v_, with_inertia, h = params_.timestep]() {
        EnergyCheckResult r;
        const auto t0 = Clock::now();
        try {
          const HessianLayout layout = make_hessian_layout(m);
          const Inertia inertia{x + h * v, h};
          const unsigned terms = term_elastic | term_pins | term_external | (with_inertia ? term_inertia : 0u) |
                                 (m.actuators.empty() ? 0u : term_actuators);
          const Energy energy(m, layout, u, with_inertia ? &inertia : nullptr, terms);
          r.checks = check_derivatives(energy, x);
          r.where = with_inertia ? "current state, with the inertia of the next step" : "current state";
        } catch (const std::exception& e) {
          r.error = e.what();
        }
        r.seconds = seconds_since(t0);
        return r;
      });
}

void Session::start_gradient_check() {
  if (gradient_job_.valid()) return;
  const double weight = ik_ ? ik_->weight : ik_settings_.regularizer.weight;
  gradient_job_ = std::async(std::launch::async, [m = *model_, goal = goal(), reg = ik_settings_.regularizer, weight,
                                                  u = u_, x = x_, newton = newton_, fd = ik_settings_.fd_step]() {
    GradientCheckResult r;
    const auto t0 = Clock::now();
    try {
      StaticsWorkspace ws(m);
      const Equilibrium eq = solve_equilibrium(m, u, x, ws, newton);
      if (!eq.ok) throw std::runtime_error("no equilibrium at the current control: " + eq.message);
      const GradientContext ctx{m, goal, reg, weight, eq, ws, newton, fd};
      r.objective = objective_value(m, goal, reg, weight, eq.x);
      const GradientPath paths[] = {GradientPath::fd_objective, GradientPath::fd_pieces, GradientPath::analytic_dOdx,
                                    GradientPath::solve_dxdu,   GradientPath::analytic,  GradientPath::adjoint};
      Eigen::VectorXd reference;
      for (GradientPath p : paths) {
        GradientPathCheck c;
        c.path = p;
        const auto tp = Clock::now();
        try {
          if (!gradient_path_supported(m, p)) throw std::runtime_error("not available with exact pins");
          c.gradient = objective_gradient_u(ctx, p);
          if (p == GradientPath::fd_objective) {
            reference = c.gradient;
            r.reference_norm = reference.norm();
            // Below this, the reference's own error could exceed the tolerance (ik.hpp).
            r.noise_floor = fd_gradient_noise(ctx, reference) / r.tolerance;
          }
          // check-gradient's criterion, through the one library function.
          const GradientAgreement a = gradient_agreement(c.gradient, reference, r.tolerance, r.noise_floor);
          c.abs_error = a.abs_error;
          c.rel_error = a.rel_error;
          c.passed = a.passed;
          if (p == GradientPath::fd_objective) r.too_small = a.too_small;
        } catch (const std::exception& e) {
          c.error = e.what();
        }
        c.seconds = seconds_since(tp);
        r.paths.push_back(std::move(c));
      }
    } catch (const std::exception& e) {
      r.error = e.what();
    }
    r.seconds = seconds_since(t0);
    return r;
  });
}

void Session::poll_checks() {
  using namespace std::chrono_literals;
  if (energy_job_.valid() && energy_job_.wait_for(0s) == std::future_status::ready) energy_check_ = energy_job_.get();
  if (gradient_job_.valid() && gradient_job_.wait_for(0s) == std::future_status::ready)
    gradient_check_ = gradient_job_.get();
}

void Session::wait_for_checks() {
  if (energy_job_.valid()) energy_job_.wait();
  if (gradient_job_.valid()) gradient_job_.wait();
  poll_checks();
}

// ───────────────────────────── output ─────────────────────────────

Scene parse_bar_scene(const std::string& spec) {
  static const std::regex re(R"(^\s*(\d{1,8})\s*[xX]\s*(\d{1,8})\s*$)");
  std::smatch m;
  if (!std::regex_match(spec, m, re))
    throw InputError("--scene-bar", "expected COLSxROWS such as 250x21, got '" + spec + "'");
  const long cols = std::stol(m[1]), rows = std::stol(m[2]);
  if (cols < 2 || rows < 2 || cols * rows > 10'000'000)
    throw InputError("--scene-bar", "need at least 2 columns and 2 rows (at most 1e7 nodes), got '" + spec + "'");
  BarSpec bar;
  bar.columns = static_cast<int>(cols);
  bar.rows = static_cast<int>(rows);
  return bar_scene(bar); // the default scene's setup on this bar
}

std::string check_output_path(const std::string& path, const std::string& extension) {
  namespace fs = std::filesystem;
  if (path.empty()) return "empty output path";
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!extension.empty() && ext != extension)
    return "unsupported extension \"" + ext + "\" of \"" + path + "\" (expected " + extension + ")";
  std::error_code ec;
  const fs::path p(path);
  if (fs::is_directory(p, ec)) return "\"" + path + "\" is a directory";
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec))
    return "cannot write \"" + path + "\": directory \"" + parent.string() + "\" does not exist";
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    return "cannot write \"" + path + "\": directory \"" + parent.string() + "\" is not writable";
  if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0) return "cannot write \"" + path + "\": the file is not writable";
  return "";
}

Scene load_named_scene(const std::string& name) {
  static const std::regex bar(R"(^\s*bar\s+(\S+)\s*$)");
  std::smatch m;
  if (std::regex_match(name, m, bar)) return parse_bar_scene(m[1]);
  return load_scene(name);
}

ObjectivePlotAxes objective_plot_axes(const std::vector<double>& values, int max_y_ticks, int max_x_ticks) {
  ObjectivePlotAxes a;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v) && v > 0.0) {
      lo = std::min(lo, std::log10(v));
      hi = std::max(hi, std::log10(v));
    }
  if (lo <= hi) {
    a.decade_lo = static_cast<int>(std::floor(lo));
    a.decade_hi = static_cast<int>(std::ceil(hi));
  }
  if (a.decade_hi <= a.decade_lo) a.decade_hi = a.decade_lo + 1;
  const int span = a.decade_hi - a.decade_lo;
  const int y_step = (span + std::max(max_y_ticks, 2) - 2) / (std::max(max_y_ticks, 2) - 1);
  for (int k = a.decade_lo; k <= a.decade_hi; k += std::max(y_step, 1))
    a.y_ticks.push_back(k);
  a.x_max = std::max<int>(1, static_cast<int>(values.size()) - 1);
  const int n = std::max(max_x_ticks, 1);
  int x_step = 0;
  for (int mag = 1; x_step == 0; mag *= 10)
    for (int f : {1, 2, 5})
      if (x_step == 0 && a.x_max / (f * mag) <= n) x_step = f * mag;
  for (int k = 0; k <= a.x_max; k += x_step)
    a.x_ticks.push_back(k);
  return a;
}

} // namespace softmanip::viewer
