#pragma once
/// @file session.hpp
/// The viewer's session, free of any GL, GLFW, ImGui or view: the scene and model, the simulation
/// and manipulation loops (per-frame statics / implicit Euler / IK within a time budget, last good
/// state on failure), derivative checks on a worker thread, scene and result saves. The View
/// (view.hpp) looks at a Session and drives its controls and targets; the App (app.hpp) holds
/// both with the panel's UiState and the benchmark driver. All of it is unit-tested without a
/// window (tests/gui/test_viewer_logic.cpp).

#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/solve/dynamics.hpp"
#include "softmanip/ik/ik.hpp"
#include "softmanip/ik/live_ik.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/render/render.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace softmanip::viewer {

using Eigen::Vector2d;

// ───────────────────────────── interaction ─────────────────────────────

enum class Mode { simulate, manipulate };
const char* to_string(Mode m);
bool from_string(const std::string& s, Mode& m);

/// Parameters the panel's sliders change; set_parameters rebuilds the model when the physics change.
struct Parameters {
  Material material;
  double pin_stiffness = 1e6;
  bool exact_pins = false; ///< pin_mode "exact": handle nodes held on their anchors, no springs
  bool gravity = true;
  double timestep = 0.01;
  bool operator==(const Parameters&) const = default;
};

/// What the last solve of a frame did.
struct SolveStatus {
  bool ok = true;             ///< the last solve converged at the requested control
  bool partial = false;       ///< it failed there, but a step part of the way converged and is shown
  std::string message;        ///< NewtonReport::message (or the exception text) of the last solve
  std::string failure;        ///< non-empty while the shown state is not the requested one: what failed
  int iterations = 0;         ///< Newton iterations of the last solve
  int frame_iterations = 0;   ///< Newton iterations spent this frame (all solves and IK trials)
  double gradient_norm = 0.0; ///< ‖∇E‖ at the shown state (last converged solve)
  int failures = 0;           ///< failed solves since the start
};

struct IkStatus {
  bool running = false; ///< an optimizer state exists (ik_start succeeded)
  bool done = false;    ///< a stopping criterion was met
  int iterations = 0;   ///< ik_iterate calls since the last (re)start
  int restarts = 0;     ///< (re)starts: ik_start calls, and warm retargets when only the targets moved
  int cold_starts = 0;  ///< ik_start calls (new mode, settings or model)
  int snaps = 0;    ///< restarts that began on an unstable equilibrium and let it snap first
  std::string message;  ///< the optimizer's message, or why it could not start / continue
  bool error = false;   ///< message is an error (ik_start or ik_iterate threw)
};

// ───────────────────────────── derivative checks ─────────────────────────────

struct EnergyCheckResult {
  std::vector<DerivativeCheck> checks; ///< per term, then "total"
  std::string where;                   ///< which state was checked
  double seconds = 0.0;
  std::string error;
};

struct GradientPathCheck {
  GradientPath path = GradientPath::fd_objective;
  Eigen::VectorXd gradient;
  /// Against fd-objective by gradient_agreement (softmanip/ik/ik.hpp), `softmanip check-gradient`'s
  /// criterion: rel_error = ‖g − g_fd‖₂ / ‖g_fd‖₂, abs_error = ‖g − g_fd‖∞, passed when
  /// rel_error ≤ GradientCheckResult::tolerance.
  double abs_error = 0.0;
  double rel_error = 0.0;
  bool passed = false;
  double seconds = 0.0;
  std::string error;
};

struct GradientCheckResult {
  std::vector<GradientPathCheck> paths; ///< every path, fd-objective (the reference) first
  double objective = 0.0;
  double tolerance = kGradientCheckTolerance; ///< the CLI's default
  double reference_norm = 0.0;  ///< ‖g_fd-objective‖₂
  double noise_floor = 0.0;     ///< fd_gradient_noise / tolerance: a smaller ‖g_fd‖ cannot be judged
  bool too_small = false;       ///< ‖g_fd‖ ≤ noise_floor: at an optimum; the relative errors say nothing
  double seconds = 0.0;
  std::string error;
  /// "pass" when every path passed, "FAIL" otherwise (a path that threw counts as failed).
  bool all_passed() const;
};

/// The log10 O plot's axes: whole decades around the values (at least one), their ticks, and
/// iteration ticks on x.
struct ObjectivePlotAxes {
  int decade_lo = 0, decade_hi = 1; ///< y from 10^lo to 10^hi
  std::vector<int> y_ticks;         ///< decades to label (at most max_y_ticks)
  int x_max = 1;                    ///< iterations on x: 0 … x_max
  std::vector<int> x_ticks;
};
ObjectivePlotAxes objective_plot_axes(const std::vector<double>& values, int max_y_ticks = 5, int max_x_ticks = 5);

/// A scene by the name the viewer shows for it: "default", "bar COLSxROWS" (parse_bar_scene), or a
/// scene file. Throws InputError (a missing file names it).
Scene load_named_scene(const std::string& name);

// ───────────────────────────── the application state ─────────────────────────────

/// Told by a Session what its viewers must follow: a new scene, a state reset (handles and targets
/// back to their start, a new mode: a drag in progress no longer applies), a frame's step done.
class SessionObserver {
public:
  virtual void scene_replaced() = 0; ///< at the end of load(): a new mesh, controls and targets
  virtual void state_reset() = 0;    ///< reset(), load() (before scene_replaced) and a set_mode() change
  virtual void stepped() = 0;        ///< at the end of every update(), failed solves included
  virtual ~SessionObserver() = default;
};

class Session {
public:
  /// Loads `scene` (a validated Scene); `name` is shown and written to the state dump.
  explicit Session(Scene scene, std::string name = "default");
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// The one observer (the View) told of new scenes, resets and steps; nullptr for none.
  void set_observer(SessionObserver* o) { observer_ = o; }

  // ---- scene ----
  /// Replaces the scene (keeps mode and settings that still apply); the observer refits its view.
  void load(Scene scene, std::string name);
  const Scene& scene() const { return scene_; }
  const std::string& scene_name() const { return scene_name_; }
  /// The scene as it stands: current parameters, control u and targets.
  Scene current_scene() const;
  /// Writes current_scene() as JSON (scene_to_json). Returns "" or the error.
  std::string save_scene(const std::string& path) const;
  /// Writes the shown state to `path` through the library's output table (softmanip/io/writers.hpp),
  /// the format by its extension: in manipulate mode the IK result record (.json, the record of
  /// the CLI's `ik --output`), else the equilibrium with the last solve's summary; .vtu, .png,
  /// .svg or .pdf for either. Atomic. Returns "" or the error.
  std::string save_result(const std::string& path) const;
  /// Loads the scene named `name` (load_named_scene); on failure the current scene stays and the
  /// error is returned ("" on success).
  std::string load_file(const std::string& name);

  // ---- modes and switches ----
  Mode mode() const { return mode_; }
  void set_mode(Mode m);
  void toggle_mode() { set_mode(mode_ == Mode::simulate ? Mode::manipulate : Mode::simulate); }
  bool dynamics() const { return dynamics_; }
  void set_dynamics(bool on);
  bool slow_motion() const { return slow_motion_; }
  void set_slow_motion(bool on) { slow_motion_ = on; }
  bool paused() const { return paused_; }
  void set_paused(bool p) { paused_ = p; }
  /// While paused: advance by one step (a dynamics step, a statics solve or one IK iteration).
  void single_step() { single_step_ = true; }
  /// Back to the scene's start: rest positions, zero velocity, the scene's control and targets.
  void reset();

  const Parameters& parameters() const { return params_; }
  /// Applies new parameters; rebuilds the model (keeping x) when material, stiffness or gravity change.
  void set_parameters(const Parameters& p);
  void set_gravity(bool on);

  const IkSettings& ik_settings() const { return ik_settings_; }
  /// New optimizer settings: the optimization restarts from the current u and x.
  void set_ik_settings(const IkSettings& s);
  NewtonSettings& newton_settings() { return newton_; }
  /// Seconds per frame for IK iterations and dynamics substeps (at least one runs per frame).
  double frame_budget() const { return budget_; }
  void set_frame_budget(double seconds) { budget_ = seconds; }
  /// On a failed statics solve, try 1/2, 1/4, 1/8 of the way from the last good control.
  bool approach_on_failure = true;

  // ---- the per-frame step ----
  /// Advances the simulation (statics solve, implicit-Euler steps for `frame_dt` seconds of
  /// simulated time, or IK iterations within the budget). Never throws; failures go to status().
  void update(double frame_dt);
  /// Seconds spent in the solvers during the last update.
  double solver_seconds() const { return solver_seconds_; }
  int frame_count() const { return frames_; }

  // ---- state ----
  const Model& model() const { return *model_; }
  const Eigen::VectorXd& x() const { return x_; } ///< last good positions (what is drawn)
  const Eigen::VectorXd& velocity() const { return v_; }
  const Eigen::VectorXd& control() const { return u_; }               ///< requested control (handles as dragged)
  const Eigen::VectorXd& solved_control() const { return solved_u_; } ///< control x was solved at
  void set_control(const Eigen::VectorXd& u);
  const std::vector<Vector2d>& targets() const { return targets_; }
  void set_target(int f, const Vector2d& p);
  IkTargets goal() const { return {scene_.features, targets_}; }
  std::vector<Vector2d> feature_positions() const;
  /// ½ Σ ‖s_f − t_f‖² (+ the regularizer when enabled) at x.
  double objective() const;
  const SolveStatus& status() const { return status_; }
  /// Why the last set_parameters was refused ("" when it was applied).
  const std::string& parameter_notice() const { return parameter_notice_; }
  const IkStatus& ik_status() const { return ik_status_; }
  /// O after every IK iteration since the last reset or mode change (warm restarts included),
  /// at most kMaxObjectiveLog values.
  const std::vector<double>& objective_log() const { return objective_log_; }
  static constexpr size_t kMaxObjectiveLog = 2000;

  /// Handle h's center c + t and its arrow tip c + t + R(θ)(0, L), world, under the requested control.
  /// A fixed handle (no controls) sits at its rest center c and has no arrow: its tip is its center.
  Vector2d handle_center(int h) const;
  Vector2d handle_tip(int h) const;
  double arrow_length() const { return arrow_length_; }
  /// Whether handle h owns controls (t, θ); fixed handles are clamps, never picked nor dragged.
  bool handle_movable(int h) const { return model_->controls.handles[h].movable(); }
  /// t and θ of handle h, read from u through model.controls.handles (0 for a fixed handle).
  Vector2d handle_translation(int h) const;
  double handle_angle(int h) const;

  // ---- energy actuators (model.actuators, in the scene's order; each owns one or more controls) ----
  int num_actuators() const { return static_cast<int>(model_->actuators.size()); }
  /// How many controls actuator a owns (model.controls.actuators[a]).
  int num_actuator_controls(int a) const;
  /// Actuator a's control c in the requested u: a cable's tension, a cavity's pressure, …
  double actuator_value(int a, int c = 0) const;
  /// Sets actuator a's control c, clamped to its range; the next update re-solves the statics
  /// (as a handle drag does). Ignored in manipulate mode, where the optimizer owns u.
  void set_actuator_value(int a, double value, int c = 0);
  /// The spec (name, unit, range) of actuator a's control c, from model.controls.
  const ControlSpec& actuator_spec(int a, int c = 0) const;
  /// Bounds of actuator a's slider: its range where finite; an infinite end is replaced by a span
  /// of actuator_span_factor() × the body weight in force (see session.cpp), and the slider
  /// always reaches the current value.
  Range actuator_slider_range(int a, int c = 0) const;
  /// The span of the sliders' infinite ends in body weights (default 10; the panel adjusts it).
  double actuator_span_factor() const { return actuator_span_factor_; }
  void set_actuator_span_factor(double f) {
    if (std::isfinite(f) && f > 0.0) actuator_span_factor_ = f;
  }
  /// The body weight Σ m |g| with the scene's gravity (also while gravity is switched off).
  double force_scale() const;

  /// Ψ per triangle at x (+∞ for inverted ones), recomputed when x changes, and the color range
  /// (energy_color_range, the pictures' rule: [0, 98th percentile], 0 at rest).
  const Eigen::VectorXd& energy_densities() const;
  const EnergyColorRange& energy_range() const;
  double energy_range_hi() const { return energy_range().hi; }
  bool any_inverted() const { return energy_range().any_inverted; }
  /// Bumped whenever x (or the model) changes: the renderer re-uploads its vertex buffers then.
  std::uint64_t x_version() const { return x_version_; }
  /// Bumped when the mesh topology changes (a new scene).
  std::uint64_t topology_version() const { return topology_version_; }
  /// Bumped whenever the model is rebuilt (a new scene, new physics parameters).
  std::uint64_t model_version() const { return model_version_; }
  /// The statics workspace (Hessian pattern, analysis, factorization) of the shown state; a copy
  /// shares the analysis (the benchmark driver solves its path in one).
  const StaticsWorkspace& workspace() const { return *ws_; }
  const NewtonSettings& newton_settings() const { return newton_; }

  // ---- derivative checks (run in a background thread on copies of the state) ----
  void start_energy_check();
  void start_gradient_check();
  bool energy_check_running() const { return energy_job_.valid(); }
  bool gradient_check_running() const { return gradient_job_.valid(); }
  /// Collects finished checks (update() calls it too).
  void poll_checks();
  /// Waits for the running checks (tests).
  void wait_for_checks();
  const std::optional<EnergyCheckResult>& energy_check() const { return energy_check_; }
  const std::optional<GradientCheckResult>& gradient_check() const { return gradient_check_; }

  // ---- output ----
  /// ½ Σ ‖s_f(x) − t_f‖² at the shown state (no regularizer).
  double target_objective() const;
  /// Manipulate mode: the optimizer has settled at an equilibrium (targets reached or stationary).
  /// What the last frame's live IK did (Gauss–Newton in manipulate mode; zero otherwise).
  const LiveIkFrame& live_frame() const { return live_frame_; }
  bool ik_settled() const { return mode_ == Mode::manipulate && ik_status_.done && !ik_status_.error; }
  /// Manipulate mode, once settled: the outcome in the command line's words, for the status line —
  /// "targets reached" or "stationary: the targets are not reachable; best fit found". Empty
  /// otherwise (optimizing, failed, simulate mode).
  std::string ik_outcome() const;
  /// ik_outcome with "(O_targets … >= tolerance …)" (the IK panel's message once settled).
  std::string ik_outcome_detail() const;

private:
  /// Drops the optimizer, the live IK (and live statics) and a pending step: they belong to the
  /// state or mode being left.
  void clear_ik_state();
  void rebuild_model(bool topology_changed);
  void reset_state();
  void invalidate_x() { ++x_version_; }
  void step_statics();
  /// Statics on a mesh whose factorization is dear: live_ik_step without features (returns false
  /// when the ordinary solve should run instead).
  bool step_live_statics();
  void step_dynamics(double frame_dt);
  void step_ik(double seconds_left);
  /// Gauss–Newton in manipulate mode: live_ik_step within the frame's budget (live_ik.hpp).
  void step_live_ik(double seconds_left);
  void restart_ik();
  /// The bookkeeping of an optimizer (re)start from scratch (cold start counters, flags).
  void begin_cold_start();
  void retarget_ik();
  std::unique_ptr<IkState> start_ik_from_stable_state();
  /// From an unstable equilibrium at u near x0: a stable one (Newton from slightly perturbed
  /// starts descends to a minimum). Returns true and sets eq when found.
  bool snap_to_stable(const Eigen::VectorXd& u, const Eigen::VectorXd& x0, StaticsWorkspace& ws, Equilibrium& eq);
  void log_objective(double O);
  Eigen::VectorXd gravity_vector() const;
  /// The loaded scene with the panel's physics parameters (what the model is built from).
  Scene physics_scene() const;

  Scene scene_; // as loaded (its material etc. are the parameters' start values)
  std::string scene_name_;
  Parameters params_;
  Vector2d scene_gravity_; // gravity when switched on
  std::unique_ptr<Model> model_;
  std::unique_ptr<StaticsWorkspace> ws_;
  double arrow_length_ = 0.15;
  double actuator_span_factor_ = 10.0;

  Eigen::VectorXd x_, v_, u_, solved_u_;
  std::vector<Vector2d> targets_;

  Mode mode_ = Mode::simulate;
  bool dynamics_ = false, slow_motion_ = false, paused_ = false, single_step_ = false;
  double time_accumulator_ = 0.0;
  double budget_ = 0.010;
  NewtonSettings newton_;
  IkSettings ik_settings_;
  std::unique_ptr<IkState> ik_;      // gradient descent and L-BFGS: the batch optimizer, per iteration
  std::unique_ptr<LiveIkState> live_; // Gauss–Newton: live manipulation, per sub-step
  std::unique_ptr<LiveIkState> live_statics_; // simulate mode's statics on large meshes
  double statics_factor_seconds_ = 0.0;       // one factorization of the last ordinary statics solve
  LiveIkFrame live_frame_;
  Eigen::VectorXd pending_step_;      // dynamics: the unfinished Newton iterate of the next step
  std::uint64_t model_version_ = 0; // bumped by rebuild_model
  bool ik_dirty_ = true;          // ik_start needed (mode, settings, model or controls changed)
  bool ik_targets_moved_ = false; // only the targets moved: a warm retarget of the optimizer state
  IkStatus ik_status_;
  std::vector<double> objective_log_;
  SolveStatus status_;
  std::string parameter_notice_;
  double solver_seconds_ = 0.0;
  int frames_ = 0;


  std::uint64_t x_version_ = 1, topology_version_ = 1;
  mutable std::uint64_t psi_version_ = 0;
  mutable Eigen::VectorXd psi_;
  mutable EnergyColorRange psi_range_;

  SessionObserver* observer_ = nullptr;

  std::future<EnergyCheckResult> energy_job_;
  std::future<GradientCheckResult> gradient_job_;
  std::optional<EnergyCheckResult> energy_check_;
  std::optional<GradientCheckResult> gradient_check_;
};

/// Checks an output file before the session starts: the extension (when `extension` is not empty,
/// case-insensitive), not a directory, an existing writable folder. Returns "" or the problem
/// ("cannot write \"shots/a.png\": directory \"shots\" does not exist").
std::string check_output_path(const std::string& path, const std::string& extension);

/// Parses "COLSxROWS" (e.g. "250x21") into the default scene with that bar; throws InputError.
Scene parse_bar_scene(const std::string& cols_x_rows);


} // namespace softmanip::viewer
