// The manipulation subcommands of `softmanip`: ik (move the handles so that the features reach
// their targets) and check-gradient (every dO/du path against central differences of O).
// Like the other commands, each validates its inputs and output paths first, then solves, then
// writes its outputs through an OutputTransaction.

#include "cli.hpp"

#include "softmanip/ik/ik.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/render/render.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace softmanip::cli {

using nlohmann::ordered_json;

namespace {

constexpr std::array all_methods = {IkMethod::gauss_newton, IkMethod::gradient_descent, IkMethod::lbfgs};
constexpr std::array all_paths = {GradientPath::fd_objective,  GradientPath::fd_pieces, GradientPath::analytic_dOdx,
                                  GradientPath::solve_dxdu,    GradientPath::analytic,  GradientPath::adjoint};
constexpr std::array all_kinds = {RegularizerKind::rigidity, RegularizerKind::elastic};

/// Parses a name with the library's from_string; an unknown name is an InputError listing the
/// allowed ones in the scene format's words ("unknown method 'newton'; expected one of: …").
template <typename Enum, std::size_t N>
Enum parse_name(const std::string& option, const std::string& what, const std::string& text,
                const std::array<Enum, N>& allowed) {
  Enum value{};
  if (from_string(text, value)) return value;
  std::string names;
  for (Enum e : allowed) names += (names.empty() ? "" : ", ") + std::string(to_string(e));
  throw InputError(option, "unknown " + what + " '" + text + "'; expected one of: " + names);
}

/// Without features there is nothing to move toward: the objective is identically zero.
void require_features(const Scene& scene, const std::string& scene_path) {
  if (scene.features.empty()) throw InputError(scene_path, "scene has no features to manipulate");
}

/// The targets: --targets as 2 numbers per feature, or the scene's.
std::vector<Eigen::Vector2d> targets_from(const GoalOptions& o, const Scene& scene) {
  if (!o.targets_given) {
    Eigen::VectorXd t(2 * static_cast<Eigen::Index>(scene.targets.size()));
    for (std::size_t f = 0; f < scene.targets.size(); ++f) t.segment<2>(2 * static_cast<Eigen::Index>(f)) = scene.targets[f];
    check_targets(scene, t, "/targets");
    return scene.targets;
  }
  const Eigen::VectorXd t = parse_number_list("--targets", o.targets);
  check_targets(scene, t, "--targets"); // count, finite, scale: the library's words, as in Python
  std::vector<Eigen::Vector2d> targets;
  for (Eigen::Index f = 0; 2 * f < t.size(); ++f) targets.emplace_back(t[2 * f], t[2 * f + 1]);
  return targets;
}

/// The scene's regularizer with --regularizer and --regularize applied.
RegularizerSettings regularizer_from(const GoalOptions& o, RegularizerSettings reg) {
  if (!o.regularizer.empty()) reg.kind = parse_name("--regularizer", "regularizer", o.regularizer, all_kinds);
  if (o.regularize_given) {
    const Eigen::VectorXd w = parse_number_list("--regularize", o.regularize);
    if (w.size() != 1) throw InputError("--regularize", "expected one weight, got " + std::to_string(w.size()));
    check_regularizer_weight("--regularize", w[0]);
    reg.weight = w[0];
  }
  return reg;
}

/// Positions of the features at x, as a 2F vector.
Eigen::VectorXd feature_positions(const std::vector<Feature>& features, const Eigen::VectorXd& x) {
  Eigen::VectorXd p(2 * static_cast<Eigen::Index>(features.size()));
  for (std::size_t f = 0; f < features.size(); ++f) p.segment<2>(2 * static_cast<Eigen::Index>(f)) = features[f].position(x);
  return p;
}

ordered_json points_to_json(const std::vector<Eigen::Vector2d>& points) {
  ordered_json a = ordered_json::array();
  for (const Eigen::Vector2d& p : points) a.push_back(ordered_json::array({p.x(), p.y()}));
  return a;
}

std::string format_points(const std::vector<Eigen::Vector2d>& points) {
  std::string s = "[";
  for (std::size_t k = 0; k < points.size(); ++k)
    s += (k ? ", (" : "(") + format_number(points[k].x()) + ", " + format_number(points[k].y()) + ")";
  return s + "]";
}

/// "1 handle", "2 handles"
std::string count_of(std::size_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

std::string describe_regularizer(const RegularizerSettings& reg) {
  if (reg.weight == 0.0) return "none";
  std::string s = std::string(to_string(reg.kind)) + ", weight " + format_number(reg.weight);
  if (reg.continuation)
    s += " (continuation: x" + format_number(reg.continuation_factor) + " for " +
         count_of(static_cast<std::size_t>(reg.continuation_stages), "stage") + ", then 0)";
  return s;
}

using io::handle_angles_degrees;

/// "[12.5, -90] degrees", and the angles u holds when a handle turned more than half a turn.
std::string handle_angles_text(const Eigen::VectorXd& u, const Model& model) {
  const Eigen::VectorXd wrapped = handle_angles_degrees(u, model, true);
  const Eigen::VectorXd raw = handle_angles_degrees(u, model, false);
  std::string text = format_vector(wrapped) + " degrees";
  if (raw.size() > 0 && (wrapped - raw).cwiseAbs().maxCoeff() > 1e-9)
    text += " (wrapped to (-180, 180]; the control holds " + format_vector(raw) + " degrees)";
  return text;
}

/// "cable 0 tension 2.5, cavity 0 pressure 40" for the energy actuators' controls ("" without).
std::string actuator_controls_text(const Eigen::VectorXd& u, const Model& model) {
  std::string text;
  for (const auto& index : model.controls.actuators)
    for (int k : index) text += (text.empty() ? "" : ", ") + model.controls.specs[k].name + " " + format_number(u[k]);
  return text;
}

/// "cable 0 tension at its upper bound 5, handle 1 angle at its lower bound -45 degrees, …" or
/// "none". A handle angle's bound is in degrees, as the summary's other angles (u holds radians).
std::string active_bounds_text(const std::vector<ActiveBound>& bounds, const Model& model) {
  std::string text;
  for (const ActiveBound& b : bounds) {
    const bool angle = model.controls.specs[b.control].group == ControlGroup::angle;
    text += (text.empty() ? "" : ", ") + model.controls.specs[b.control].name + " at its " +
            (b.side < 0 ? "lower" : "upper") + " bound " +
            (angle ? format_number(b.value * (180.0 / std::numbers::pi)) + " degrees" : format_number(b.value));
  }
  return text.empty() ? "none" : text;
}

/// The library's exception text without its "IK: " prefix; the CLI names the command itself.
std::string without_ik_prefix(const std::string& what) {
  return what.rfind("IK: ", 0) == 0 ? what.substr(4) : what;
}

std::string sci(double v, int digits = 3) {
  char text[40];
  std::snprintf(text, sizeof text, "%.*e", digits, v);
  return text;
}

// ---------------------------------------------------------------------------------------------
// ik

/// The scene's IK settings with the command-line overrides, checked before anything is solved.
IkSettings ik_settings_from(const IkOptions& o, const Scene& scene) {
  IkSettings s = scene.ik;
  if (!o.method.empty()) s.method = parse_name("--method", "method", o.method, all_methods);
  if (!o.gradient.empty()) s.gradient = parse_name("--gradient", "gradient path", o.gradient, all_paths);
  s.regularizer = regularizer_from(o.goal, s.regularizer);
  if (o.max_iterations_given) {
    check_positive_count("--max-iterations", o.max_iterations);
    s.max_iterations = o.max_iterations;
  }
  if (o.tolerance_given) {
    check_positive_finite("--tolerance", o.tolerance);
    s.tolerance = o.tolerance;
  }
  // solve_ik rejects this too (std::invalid_argument), but only after the initial statics solve;
  // checking here names the option that caused it and keeps bad input at exit status 2.
  if (s.method == IkMethod::gauss_newton && s.regularizer.kind == RegularizerKind::elastic &&
      s.regularizer.weight > 0.0) {
    const std::string where = !o.goal.regularizer.empty() ? "--regularizer"
                              : !o.method.empty()         ? "--method"
                              : o.goal.regularize_given   ? "--regularize"
                                                          : "/ik/regularizer/kind";
    throw InputError(where, "the elastic regularizer is not a least-squares term, so gauss-newton cannot use it; "
                            "use --method lbfgs or --method gradient-descent, or --regularizer rigidity");
  }
  if (!o.goal.regularizer.empty() && s.regularizer.weight == 0.0)
    std::cerr << "softmanip: warning: --regularizer " << o.goal.regularizer
              << " has no effect: the regularizer weight is 0 (give --regularize [W])\n";
  if (o.no_continuation) {
    s.regularizer.continuation = false;
    if (s.regularizer.weight == 0.0)
      std::cerr << "softmanip: warning: --no-continuation has no effect: the regularizer weight is 0\n";
  }
  if (!(std::isfinite(o.max_stretch) && o.max_stretch > 1.0))
    throw InputError("--max-stretch", "must be a finite number > 1, got " + format_number(o.max_stretch));
  return s;
}

/// One row per iteration; a long run (gradient descent) shows its first and last rows only, since
/// the full history is in the result JSON.
void print_convergence_table(const std::vector<IkIteration>& history, bool gauss_newton) {
  constexpr std::size_t head = 25, tail = 20;
  std::cout << std::right << std::setw(5) << "iter" << std::setw(12) << "O" << std::setw(12) << "O_targets"
            << std::setw(11) << "|du|" << std::setw(10) << "weight" << std::setw(11) << "damping"
            << std::setw(9) << "statics" << std::setw(8) << "Newton" << "\n";
  for (std::size_t k = 0; k < history.size(); ++k) {
    if (history.size() > head + tail + 1 && k == head) {
      std::cout << "  ... " << count_of(history.size() - head - tail, "iteration")
                << " not shown (--output writes them all)\n";
      k = history.size() - tail;
    }
    const IkIteration& it = history[k];
    std::cout << std::setw(5) << k << std::setw(12) << sci(it.objective) << std::setw(12)
              << sci(it.target_objective) << std::setw(11) << (k == 0 ? "-" : sci(it.step_norm, 2))
              << std::setw(10) << format_number(it.weight, 3) << std::setw(11)
              << (gauss_newton && k > 0 ? sci(it.damping, 2) : "-") << std::setw(9) << it.statics_solves
              << std::setw(8) << it.newton_iterations << "\n";
  }
}

/// The convergence plot: O, and O_targets alone when a regularizer made the two differ.
void stage_plot(OutputTransaction& out, const std::string& path, const IkResult& result, bool regularized,
                const IkSettings& s) {
  std::vector<PlotSeries> series(1);
  series[0].label = "O";
  for (const IkIteration& it : result.history) series[0].values.push_back(it.objective);
  if (regularized) {
    series.push_back({"O_targets", {}});
    for (const IkIteration& it : result.history) series[1].values.push_back(it.target_objective);
  }
  // Gauss-Newton does not use the gradient path: it solves for the whole Jacobian dx/du.
  const std::string title = std::string("ik: ") + to_string(s.method) + ", " +
                            (s.method == IkMethod::gauss_newton ? "Jacobian dx/du" : to_string(s.gradient)) +
                            (regularized ? std::string(", ") + to_string(s.regularizer.kind) +
                                               " w = " + format_number(s.regularizer.weight)
                                         : "");
  const std::string temporary = out.stage("--plot", path);
  try {
    plot_convergence(series, temporary, title);
  } catch (const InputError& e) {
    throw InputError("--plot", "cannot write \"" + path + "\" (" + e.what() + ")");
  }
}

} // namespace

int run_ik(const IkOptions& o) {
  Scene scene = load_scene_file(o.scene);
  require_features(scene, o.scene);
  check_statics_held(scene);
  const Eigen::VectorXd u0 = parse_control(o.control, o.control_given, scene);
  scene.targets = targets_from(o.goal, scene);
  const IkSettings settings = ik_settings_from(o, scene);
  scene.ik = settings; // the embedded scene reproduces this run
  if (!o.output.empty()) validate_output_path("--output", o.output, OutputKind::state);
  const std::vector<std::string> field_names = json_fields_for("--output", o.output, o.fields);
  if (!o.png.empty()) validate_output_path("--png", o.png, OutputKind::picture);
  if (!o.plot.empty()) validate_output_path("--plot", o.plot, OutputKind::picture);
  require_distinct_outputs("--output", o.output, "--png", o.png);
  require_distinct_outputs("--output", o.output, "--plot", o.plot);
  require_distinct_outputs("--png", o.png, "--plot", o.plot);
  check_memory(scene);

  progress("building the model: " + std::to_string(scene.mesh.triangles.size()) + " triangles");
  const Model model = build_model(scene);
  const IkTargets goal{scene.features, scene.targets};
  const auto start = Clock::now();
  IkResult result;
  try {
    NewtonSettings newton;
    newton.progress = newton_progress("ik, a statics solve");
    result = solve_ik(model, goal, settings, u0, model.rest, newton);
    progress_done();
  } catch (const std::invalid_argument& e) {
    throw InputError("ik", without_ik_prefix(e.what())); // settings the checks above let through
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    // The initial statics solve, or a statics solve of a finite-difference gradient, failed.
    throw SolveError("ik", without_ik_prefix(e.what()));
  }
  const double ms = milliseconds_since(start);
  if (!all_finite(result.u) || !all_finite(result.x) || !std::isfinite(result.objective))
    throw SolveError("ik", "the solver returned non-finite values");

  const RigidFit fit = rigid_fit(model, result.x);
  const double fit_rms = std::sqrt(fit.mean_square);
  const Eigen::VectorXd features = feature_positions(scene.features, result.x);
  const bool regularized = settings.regularizer.weight > 0.0;
  const bool gauss_newton = settings.method == IkMethod::gauss_newton;
  const double final_O = result.history.empty() ? result.objective : result.history.back().objective;
  const StretchExtremes stretch = principal_stretch_extremes(model, result.x);
  const bool overstretched = stretch.max_stretch > o.max_stretch;
  const bool single_solve = regularized && !settings.regularizer.continuation;
  // One word for how it ended: the targets reached, a stationary best fit, or the iteration limit.
  const std::string outcome = result.reachable ? "reached" : result.converged ? "stationary" : "iteration-limit";

  OutputTransaction out;
  if (!o.png.empty())
    stage_picture(out, "--png", o.png, scene, model, result.x, result.u,
                  std::string("ik: ") + to_string(settings.method) + ", O = " + format_sci(result.objective) +
                      (result.reachable ? ", targets reached" : ", targets not reached"));
  if (!o.plot.empty()) stage_plot(out, o.plot, result, regularized, settings);
  if (!o.output.empty()) {
    // The IK result record (io::ik_result_json, the one serialisation of an IK run), or the
    // equilibrium at the solution u as a .vtu, through the output table.
    io::IkRecord record;
    record.scene = &scene;
    record.model = &model;
    record.result = &result;
    record.settings = settings;
    record.time_ms = ms;
    record.max_stretch_threshold = o.max_stretch;
    io::OutputData data = io::OutputData::of(io::ik_result, scene, model, result.x, result.u);
    data.ik = &record;
    data.json_fields = field_names;
    stage_output(out, "--output", o.output, data);
  }
  out.commit();

  std::cout << "scene:             " << scene_label(o.scene) << " (" << model.num_nodes << " nodes, "
            << count_of(static_cast<std::size_t>(model.num_handles()), "handle") << ", "
            << count_of(scene.features.size(), "feature") << ")\n"
            << "targets:           " << format_points(scene.targets) << "\n"
            << "start control:     " << format_vector(u0) << "\n\n";
  print_convergence_table(result.history, gauss_newton);
  std::cout << "\nmethod:            " << to_string(settings.method) << "\n"
            << "gradient path:     " << to_string(settings.gradient)
            << (gauss_newton ? " (not used: gauss-newton solves with the Jacobian dx/du)" : "") << "\n"
            << "regularizer:       " << describe_regularizer(settings.regularizer) << "\n"
            << "iterations:        " << result.iterations << " (limit " << settings.max_iterations << ")\n"
            << "final O:           " << sci(final_O) << (regularized ? " (O_targets " + sci(result.objective) + ")" : "")
            << "\n"
            << "max feature error: " << format_sci(result.max_feature_error) << "\n"
            << "outcome:           "
            << (result.reachable ? "targets reached (O_targets < tolerance " + format_number(settings.tolerance) + ")"
                : result.converged && single_solve
                    ? "stationary: best fit of O + R at weight " + format_number(settings.regularizer.weight) +
                          " (--no-continuation: the targets are fitted, not reached; O_targets " +
                          sci(result.objective) + ")"
                : result.converged
                    ? "stationary: the targets are not reachable; best fit found (O_targets " + sci(result.objective) +
                          " >= tolerance " + format_number(settings.tolerance) + ")"
                    : "not converged: iteration limit reached (O_targets " + sci(result.objective) + ")")
            << "\n"
            << "max stretch:       " << format_number(stretch.max_stretch, 4) << " (triangle " << stretch.max_triangle
            << (overstretched ? ", above --max-stretch " + format_number(o.max_stretch) : std::string()) << ")\n"
            << "time:              " << std::fixed << std::setprecision(2) << ms << " ms\n"
            << std::defaultfloat << "final control:     " << format_vector(result.u) << "\n"
            << "handle angles:     " << handle_angles_text(result.u, model) << "\n"
            << (model.actuators.empty() ? "" : "actuators:         " + actuator_controls_text(result.u, model) + "\n")
            << "active bounds:     " << active_bounds_text(result.active_bounds, model) << "\n"
            << "rigid fit:         angle " << format_number(fit.angle * 180.0 / std::numbers::pi) << " degrees, rms "
            << format_sci(fit_rms) << "\n"
            << "message:           " << result.message << "\n";
  if (!result.start_note.empty()) std::cout << "initial statics:   " << result.start_note << "\n";
  if (!o.output.empty()) std::cout << "wrote:             " << o.output << "\n";
  if (!o.png.empty()) std::cout << "wrote:             " << o.png << "\n";
  if (!o.plot.empty()) std::cout << "wrote:             " << o.plot << "\n";
  if (!result.converged)
    std::cerr << "softmanip: warning: ik did not converge: " << result.message
              << " (raise --max-iterations or try another --method)\n";
  if (overstretched)
    std::cerr << "softmanip: warning: the body is stretched " << format_number(stretch.max_stretch, 3)
              << " times its rest length in triangle " << stretch.max_triangle << " (max principal stretch above "
              << "--max-stretch " << format_number(o.max_stretch)
              << "): the answer is far outside small strains; try "
              << (regularized ? "a larger --regularize weight" : "--regularize") << " or closer targets\n";
  return exit_success;
}

// ---------------------------------------------------------------------------------------------
// check-gradient

namespace {

struct PathCheck {
  GradientPath path;
  Eigen::VectorXd gradient;
  double rel_error = 0.0, abs_error = 0.0, ms = 0.0;
  bool passed = true;
};

/// At u = 0 with the targets at the features' rest positions, O only measures the sag under
/// gravity: dO/du is small and dominated by it, so agreement says little about the paths.
bool uninformative(const Scene& scene, const Model& model, const Eigen::VectorXd& u) {
  if (!u.isZero(0.0)) return false;
  for (std::size_t f = 0; f < scene.features.size(); ++f)
    if ((scene.features[f].position(model.rest) - scene.targets[f]).norm() > 1e-12) return false;
  return true;
}

ordered_json finite_or_null(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

} // namespace

int run_check_gradient(const CheckGradientOptions& o) {
  Scene scene = load_scene_file(o.scene);
  require_features(scene, o.scene);
  check_statics_held(scene);
  const Eigen::VectorXd u = parse_control(o.control, o.control_given, scene);
  scene.targets = targets_from(o.goal, scene);
  const RegularizerSettings reg = regularizer_from(o.goal, scene.ik.regularizer);
  check_positive_finite("--tolerance", o.tolerance);
  check_memory(scene);

  const Model model = build_model(scene);
  const IkTargets goal{scene.features, scene.targets};
  const NewtonSettings newton{};
  StaticsWorkspace ws(model);
  const Equilibrium eq = solve_equilibrium(model, u, model.rest, ws, newton);
  if (!eq.ok) throw SolveError("check-gradient", eq.message); // "statics failed: …" or "not a strict minimum"
  if (!all_finite(eq.x)) throw SolveError("statics", "the solver returned non-finite values");
  const GradientContext ctx{model, goal, reg, reg.weight, eq, ws, newton, scene.ik.fd_step};

  // Every path, the reference first. The finite-difference paths re-solve statics and throw
  // std::runtime_error when one of those solves fails.
  std::vector<PathCheck> checks;
  for (GradientPath p : all_paths) {
    if (!gradient_path_supported(model, p)) {
      print_note(std::string("gradient path ") + to_string(p) +
                 " differentiates the pin springs and is skipped with exact pins");
      continue;
    }
    const auto start = Clock::now();
    PathCheck c{p, {}};
    try {
      c.gradient = objective_gradient_u(ctx, p);
    } catch (const std::runtime_error& e) {
      throw SolveError(std::string("gradient ") + to_string(p), e.what());
    }
    c.ms = milliseconds_since(start);
    checks.push_back(std::move(c));
  }
  const Eigen::VectorXd& fd = checks.front().gradient;
  bool all_passed = all_finite(fd);
  for (std::size_t k = 1; k < checks.size(); ++k) {
    PathCheck& c = checks[k];
    const GradientAgreement a = gradient_agreement(c.gradient, fd, o.tolerance); // the viewer's criterion too
    c.rel_error = a.rel_error, c.abs_error = a.abs_error, c.passed = a.passed;
    all_passed = all_passed && c.passed;
  }
  const bool weak = uninformative(scene, model, u);
  const std::string note = "the targets are the features' rest positions and u = 0, so dO/du only reflects the "
                           "sag under gravity and says little; give --control and/or --targets";

  if (o.json) {
    ordered_json paths = ordered_json::object(), errors = ordered_json::object(),
                 abs_errors = ordered_json::object(), times = ordered_json::object();
    for (std::size_t k = 0; k < checks.size(); ++k) {
      const PathCheck& c = checks[k];
      times[to_string(c.path)] = c.ms;
      if (k == 0) continue;
      paths[to_string(c.path)] = vector_to_json(c.gradient);
      errors[to_string(c.path)] = finite_or_null(c.rel_error);
      abs_errors[to_string(c.path)] = finite_or_null(c.abs_error);
    }
    ordered_json j;
    j["fd"] = vector_to_json(fd);
    j["paths"] = std::move(paths);
    j["errors"] = std::move(errors);
    j["abs_errors"] = std::move(abs_errors);
    j["time_ms"] = std::move(times);
    j["passed"] = all_passed;
    j["tolerance"] = o.tolerance;
    j["control"] = vector_to_json(u);
    j["targets"] = points_to_json(scene.targets);
    j["regularizer"] = {{"kind", to_string(reg.kind)}, {"weight", reg.weight}};
    j["fd_step"] = scene.ik.fd_step;
    if (weak) j["note"] = note;
    std::cout << json_text(j);
    if (weak) print_note(note);
  } else {
    std::cout << "scene:       " << scene_label(o.scene) << "\n"
              << "control:     " << format_vector(u) << "\n"
              << "targets:     " << format_points(scene.targets) << "\n"
              << "regularizer: " << describe_regularizer(reg) << "\n"
              << "statics:     " << eq.report.iterations << " Newton iterations, |grad E| = "
              << format_sci(eq.report.gradient_norm) << "\n"
              << "reference:   fd-objective (central differences of O, step " << format_number(scene.ik.fd_step)
              << "), tolerance " << format_number(o.tolerance) << " (relative)\n"
              << "dO/du (fd):  " << format_vector(fd) << "\n\n"
              << "  " << std::left << std::setw(15) << "path" << std::right << std::setw(12) << "rel error"
              << std::setw(12) << "abs error" << std::setw(12) << "time [ms]" << "  result\n";
    for (std::size_t k = 0; k < checks.size(); ++k) {
      const PathCheck& c = checks[k];
      std::ostringstream ms;
      ms << std::fixed << std::setprecision(2) << c.ms;
      std::cout << "  " << std::left << std::setw(15) << to_string(c.path) << std::right << std::setw(12)
                << (k == 0 ? "reference" : format_sci(c.rel_error)) << std::setw(12)
                << (k == 0 ? "-" : format_sci(c.abs_error)) << std::setw(12) << ms.str() << "  "
                << (k == 0 ? "" : c.passed ? "pass" : "FAIL") << "\n";
    }
    if (weak) std::cout << "\nnote: " << note << "\n";
    std::cout << "\n" << (all_passed ? "all gradient paths agree" : "SOME GRADIENT PATHS DISAGREE") << "\n";
  }
  return all_passed ? exit_success : exit_check_failed;
}

} // namespace softmanip::cli
