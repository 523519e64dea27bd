// The subcommands of `softmanip`: statics, simulate, check-derivatives, render, and the formatting
// and picture helpers they share with ik_commands.cpp (declared in cli.hpp).
// Each validates all of its inputs and output paths first, then solves, then writes its outputs
// through an OutputTransaction (nothing is written unless everything succeeded).

#include "cli.hpp"

#include "softmanip/mesh_io.hpp"

#include "softmanip/derivative_check.hpp"
#include "softmanip/dynamics.hpp"
#include "softmanip/energy.hpp"
#include "softmanip/model.hpp"
#include "softmanip/newton.hpp"
#include "softmanip/render.hpp"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <unistd.h>

namespace softmanip::cli {

using nlohmann::json;
using nlohmann::ordered_json;

double milliseconds_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string format_number(double v, int precision) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

std::string format_sci(double v) {
  std::ostringstream s;
  s << std::scientific << std::setprecision(2) << v;
  return s.str();
}

std::string format_vector(const Eigen::VectorXd& v) {
  std::ostringstream s;
  s << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) s << (i ? ", " : "") << format_number(v[i]);
  s << ']';
  return s.str();
}

std::string scene_label(const std::string& path) { return path == "default" ? "default scene" : path; }

namespace {
RenderOptions g_picture_options; // set once per run from the command line
} // namespace

void set_picture_options(const PictureOptions& o) {
  RenderOptions ro;
  ro.color_scale = parse_color_range(o.range, o.log);
  ro.draw_rest = o.rest;
  ro.draw_axes = o.axes;
  ro.draw_scale_bar = o.scale_bar;
  g_picture_options = ro;
}

RenderOptions picture_render_options() { return g_picture_options; }

void stage_picture(OutputTransaction& out, const std::string& option, const std::string& path, const Scene& scene,
                   const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const std::string& title) {
  RenderOptions ro = picture_render_options();
  ro.title = title;
  const std::string temporary = out.stage(option, path);
  try {
    render_scene(scene, model, x, u, temporary, ro);
  } catch (const InputError& e) {
    // The renderer names "--output" and the temporary file; report the option and file the user gave.
    throw InputError(option, "cannot write \"" + path + "\" (" + e.what() + ")");
  }
}

namespace {

/// Throws SolveError unless the report converged to finite values.
void require_converged(const std::string& where, const NewtonReport& r, const Eigen::VectorXd& x) {
  if (!r.converged) {
    if (!r.message.empty()) throw SolveError(where, r.message);
    throw SolveError(where, "did not converge (after " + std::to_string(r.iterations) +
                                " Newton iterations, |grad E| = " + format_sci(r.gradient_norm) + ")");
  }
  if (!all_finite(x) || !std::isfinite(r.energy) || !std::isfinite(r.gradient_norm))
    throw SolveError(where, "the solver returned non-finite values");
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
public:
  explicit ProgressBar(int total) : total_(total), enabled_(total > 0 && ::isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() { finish(); }
  void update(int done) {
    if (!enabled_) return;
    const int width = 40;
    const int filled = static_cast<int>(static_cast<long long>(width) * done / total_);
    if (filled == last_filled_ && done != total_) return;
    last_filled_ = filled;
    std::fprintf(stderr, "\r[%s%s] %d/%d steps", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), done, total_);
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (enabled_ && drawn_) {
      std::fprintf(stderr, "\r\033[K");
      std::fflush(stderr);
    }
    drawn_ = false;
  }

private:
  int total_;
  bool enabled_;
  bool drawn_ = false;
  int last_filled_ = -1;
};

} // namespace

NewtonSettings newton_settings_from(const NewtonOptions& o) {
  if (!(std::isfinite(o.tolerance) && o.tolerance > 0.0))
    throw InputError("--tolerance", "must be a positive finite number, got " + format_number(o.tolerance));
  if (o.max_iterations < 1)
    throw InputError("--max-iterations", "must be positive, got " + std::to_string(o.max_iterations));
  NewtonSettings s;
  s.tolerance = o.tolerance;
  s.max_iterations = o.max_iterations;
  return s;
}

// ---------------------------------------------------------------------------------------------
// statics

namespace {

/// "3, 4, 4" (iterations per load step)
std::string iterations_text(const std::vector<NewtonReport>& steps) {
  std::string text;
  for (const NewtonReport& r : steps) text += (text.empty() ? "" : ", ") + std::to_string(r.iterations);
  return text;
}

} // namespace

int run_statics(const StaticsOptions& o) {
  const Scene scene = load_scene_file(o.scene);
  const Eigen::VectorXd u = parse_control(o.control, o.control_given, scene);
  const NewtonSettings newton = newton_settings_from(o.newton);
  if (o.load_steps < 1 || o.load_steps > 100000)
    throw InputError("--load-steps", "must be between 1 and 100000, got " + std::to_string(o.load_steps));
  check_statics_held(scene);
  if (!o.output.empty()) validate_output_path("--output", o.output, OutputKind::json);
  if (!o.png.empty()) validate_output_path("--png", o.png, OutputKind::picture);
  require_distinct_outputs("--output", o.output, "--png", o.png);

  const Model model = build_model(scene);
  Eigen::VectorXd x = model.rest;
  const auto start = Clock::now();
  StaticsWorkspace workspace(model);
  const SteppedStatics stepped = solve_statics_in_steps(model, u, x, workspace, o.load_steps, newton);
  const double ms = milliseconds_since(start);
  const NewtonReport& report = stepped.steps.back();
  const int failed = static_cast<int>(stepped.steps.size());
  require_converged(o.load_steps == 1 ? std::string("statics")
                                      : "statics, load step " + std::to_string(failed) + " of " +
                                            std::to_string(o.load_steps) + " (load factor " +
                                            format_number(static_cast<double>(failed) / o.load_steps) + ")",
                    report, x);

  OutputTransaction out;
  if (!o.png.empty())
    stage_picture(out, "--png", o.png, scene, model, x, u, "statics: E = " + format_number(report.energy, 8));
  if (!o.output.empty()) {
    ordered_json j;
    j["positions"] = positions_to_json(x);
    j["control"] = vector_to_json(u);
    j["energy"] = report.energy;
    j["converged"] = report.converged;
    j["iterations"] = stepped.iterations;
    j["gradient_norm"] = report.gradient_norm;
    j["force_scale"] = report.force_scale;
    j["message"] = report.message;
    j["tolerance"] = newton.tolerance;
    j["max_iterations"] = newton.max_iterations;
    j["load_steps"] = o.load_steps;
    ordered_json per_step = ordered_json::array();
    for (const NewtonReport& r : stepped.steps) per_step.push_back(r.iterations);
    j["load_step_iterations"] = std::move(per_step);
    j["scene"] = scene_value(scene);
    out.write_json("--output", o.output, j);
  }
  out.commit();

  std::cout << "scene:       " << scene_label(o.scene) << " (" << model.num_nodes << " nodes, "
            << model.triangles.size() << " triangles, " << model.num_handles() << " handles)\n"
            << "control:     " << format_vector(u) << "\n"
            << "converged:   " << (report.converged ? "yes" : "no") << " after " << stepped.iterations
            << " Newton iterations"
            << (o.load_steps > 1 ? " in " + std::to_string(o.load_steps) + " load steps (" +
                                       iterations_text(stepped.steps) + ")"
                                 : std::string())
            << "\n"
            << "|grad E|:    " << format_sci(report.gradient_norm) << " (tolerance relative to force scale "
            << format_number(report.force_scale) << ")\n"
            << "energy:      " << format_number(report.energy, 10) << "\n"
            << "time:        " << std::fixed << std::setprecision(2) << ms << " ms\n"
            << std::defaultfloat;
  if (!o.output.empty()) std::cout << "wrote:       " << o.output << "\n";
  if (!o.png.empty()) std::cout << "wrote:       " << o.png << "\n";
  return exit_success;
}

// ---------------------------------------------------------------------------------------------
// simulate

int run_simulate(const SimulateOptions& o) {
  const Scene scene = load_scene_file(o.scene);
  if (o.control_given && !o.keyframes.empty())
    throw InputError("--keyframes", "give either --control (constant controls) or --keyframes, not both");
  const Eigen::VectorXd u_constant = parse_control(o.control, o.control_given, scene);
  std::vector<ControlKeyframe> keyframes;
  note_input(o.keyframes);
  if (!o.keyframes.empty())
    keyframes = parse_control_keyframes(read_text_file(o.keyframes), make_control_layout(scene), o.keyframes);
  const bool keyframed = !keyframes.empty();
  if (o.steps < 1) throw InputError("--steps", "must be at least 1, got " + std::to_string(o.steps));
  const double h = o.timestep_given ? o.timestep : scene.timestep;
  if (!(std::isfinite(h) && h > 0.0))
    throw InputError("--timestep", "must be a positive finite number, got " + format_number(h));
  const NewtonSettings newton = newton_settings_from(o.newton);
  const auto control_at = [&](int k) { return keyframed ? interpolate_keyframes(keyframes, k * h) : u_constant; };
  const Eigen::VectorXd u = control_at(o.steps); // the control of the last frame
  if (!o.output.empty()) validate_output_path("--output", o.output, OutputKind::json);
  if (!o.png.empty()) validate_output_path("--png", o.png, OutputKind::picture);
  require_distinct_outputs("--output", o.output, "--png", o.png);

  const Model model = build_model(scene);
  DynamicsState state = rest_state(model);
  StaticsWorkspace workspace(model);
  ordered_json frames = ordered_json::array();
  const bool keep_frames = !o.output.empty();
  if (keep_frames) {
    frames.push_back({{"time", 0.0}, {"positions", positions_to_json(state.x)}});
    if (keyframed) frames.back()["control"] = vector_to_json(control_at(0));
  }

  int total_iterations = 0;
  int max_iterations = 0;
  const auto start = Clock::now();
  {
    ProgressBar progress(o.steps);
    for (int k = 1; k <= o.steps; ++k) {
      const Eigen::VectorXd uk = control_at(k);
      const NewtonReport report = step_implicit_euler(model, uk, h, state, workspace, newton);
      try {
        require_converged("step " + std::to_string(k), report, state.x);
        if (!all_finite(state.v)) throw SolveError("step " + std::to_string(k), "non-finite velocities");
      } catch (...) {
        progress.finish();
        throw;
      }
      total_iterations += report.iterations;
      max_iterations = std::max(max_iterations, report.iterations);
      if (keep_frames) {
        frames.push_back({{"time", k * h}, {"positions", positions_to_json(state.x)}});
        if (keyframed) frames.back()["control"] = vector_to_json(uk);
      }
      progress.update(k);
    }
  }
  const double ms = milliseconds_since(start);
  const double kinetic = kinetic_energy(model, state.v);
  if (!std::isfinite(kinetic)) throw SolveError("simulate", "non-finite kinetic energy");

  OutputTransaction out;
  if (!o.png.empty())
    stage_picture(out, "--png", o.png, scene, model, state.x, u,
                  "simulate: t = " + format_number(o.steps * h) + ", step " + std::to_string(o.steps));
  if (!o.output.empty()) {
    ordered_json j;
    j["timestep"] = h;
    j["frames"] = std::move(frames);
    j["control"] = vector_to_json(u);
    if (keyframed) {
      ordered_json keys = ordered_json::array();
      for (const ControlKeyframe& f : keyframes)
        keys.push_back({{"time", f.time}, {"control", vector_to_json(f.control)}});
      j["keyframes"] = std::move(keys);
    }
    j["tolerance"] = newton.tolerance;
    j["max_iterations"] = newton.max_iterations;
    j["scene"] = scene_value(scene);
    out.write_json("--output", o.output, j);
  }
  out.commit();

  std::cout << "scene:             " << scene_label(o.scene) << " (" << model.num_nodes << " nodes, "
            << model.triangles.size() << " triangles, " << model.num_handles() << " handles)\n"
            << "steps:             " << o.steps << " of h = " << format_number(h) << " (t = "
            << format_number(o.steps * h) << ")\n"
            << (keyframed ? "controls:          " + std::to_string(keyframes.size()) + " keyframes from " +
                                o.keyframes + ", linearly interpolated; at the end " + format_vector(u) + "\n"
                          : std::string())
            << "Newton iterations: " << total_iterations << " in total, at most " << max_iterations
            << " per step\n"
            << "kinetic energy:    " << format_number(kinetic, 10) << " at the end\n"
            << "time:              " << std::fixed << std::setprecision(2) << ms << " ms\n"
            << std::defaultfloat;
  if (!o.output.empty()) std::cout << "wrote:             " << o.output << "\n";
  if (!o.png.empty()) std::cout << "wrote:             " << o.png << "\n";
  return exit_success;
}

// ---------------------------------------------------------------------------------------------
// check-derivatives

namespace {

/// Uniform in [−1, 1] from a std::mt19937 (whose output sequence the standard fixes), so the
/// perturbed state is the same with every standard library.
double symmetric_unit(std::mt19937& gen) {
  return 2.0 * (static_cast<double>(gen()) / 4294967295.0) - 1.0;
}

/// Every triangle keeps orientation and stays well-shaped: its area between ½ and 2 times rest.
bool well_shaped(const Model& model, const Eigen::VectorXd& x) {
  for (std::size_t t = 0; t < model.triangles.size(); ++t) {
    const double ratio = signed_area(x, model.triangles[t]) / model.area[t];
    if (!(ratio > 0.5 && ratio < 2.0)) return false;
  }
  return true;
}

/// rest + a random displacement (fixed seed) of amplitude 1% of the body's size (the larger side
/// of its bounding box), halved until every triangle is well-shaped.
Eigen::VectorXd perturbed_state(const Model& model, unsigned seed, double& amplitude) {
  const int n = model.num_nodes;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = Eigen::Vector2d::Constant(-INFINITY);
  for (int i = 0; i < n; ++i) {
    lo = lo.cwiseMin(node(model.rest, i));
    hi = hi.cwiseMax(node(model.rest, i));
  }
  const double size = n > 0 ? (hi - lo).maxCoeff() : 1.0;
  amplitude = 0.01 * (size > 0 ? size : 1.0);
  std::mt19937 gen(seed);
  Eigen::VectorXd direction(model.rest.size());
  for (Eigen::Index i = 0; i < direction.size(); ++i) direction[i] = symmetric_unit(gen);
  for (int attempt = 0; attempt < 30; ++attempt) {
    Eigen::VectorXd x = model.rest + amplitude * direction;
    if (well_shaped(model, x)) return x;
    amplitude *= 0.5;
  }
  amplitude = 0.0;
  return model.rest;
}

ordered_json finite_or_null(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

} // namespace

int run_check_derivatives(const CheckDerivativesOptions& o) {
  const Scene scene = load_scene_file(o.scene);
  const Eigen::VectorXd u = parse_control(o.control, o.control_given, scene);
  if (!(std::isfinite(o.step) && o.step > 0.0))
    throw InputError("--step", "must be a positive finite number, got " + format_number(o.step));
  if (!(std::isfinite(o.tolerance) && o.tolerance > 0.0))
    throw InputError("--tolerance", "must be a positive finite number, got " + format_number(o.tolerance));

  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, u, nullptr, term_elastic | term_pins | term_external | term_actuators);
  DerivativeCheckSettings settings;
  settings.step = o.step;
  settings.tolerance = o.tolerance;

  double amplitude = 0.0;
  struct State {
    std::string name, description;
    Eigen::VectorXd x;
  };
  std::vector<State> states;
  states.push_back({"rest", "rest positions", model.rest});
  Eigen::VectorXd perturbed = perturbed_state(model, o.seed, amplitude);
  states.push_back({"perturbed",
                    "rest + random displacement of amplitude " + format_number(amplitude) + " (seed " +
                        std::to_string(o.seed) + ")",
                    std::move(perturbed)});
  if (amplitude == 0.0)
    std::cerr << "softmanip: warning: could not perturb the rest state without distorting a triangle; "
                 "checking at rest twice\n";

  bool all_passed = true;
  ordered_json out_states = ordered_json::array();
  std::ostringstream table;
  table << "scene: " << scene_label(o.scene) << ", control " << format_vector(u) << ", step " << o.step
        << ", tolerance " << o.tolerance << " (relative)\n";
  for (const State& s : states) {
    const std::vector<DerivativeCheck> checks = check_derivatives(energy, s.x, settings);
    bool state_passed = !checks.empty();
    ordered_json jchecks = ordered_json::array();
    table << "\nstate: " << s.name << " (" << s.description << ")\n"
          << "  " << std::left << std::setw(10) << "term" << std::right << std::setw(12) << "grad abs"
          << std::setw(12) << "grad rel" << std::setw(12) << "hess abs" << std::setw(12) << "hess rel"
          << std::setw(12) << "d/du rel" << "  result\n";
    for (const DerivativeCheck& c : checks) {
      const bool finite = std::isfinite(c.gradient_abs_error) && std::isfinite(c.gradient_rel_error) &&
                          std::isfinite(c.hessian_abs_error) && std::isfinite(c.hessian_rel_error);
      const bool passed = c.passed && finite;
      state_passed = state_passed && passed;
      table << "  " << std::left << std::setw(10) << c.term << std::right << std::setw(12)
            << format_sci(c.gradient_abs_error) << std::setw(12) << format_sci(c.gradient_rel_error)
            << std::setw(12) << format_sci(c.hessian_abs_error) << std::setw(12)
            << format_sci(c.hessian_rel_error) << std::setw(12)
            << (c.control_checked ? format_sci(c.control_rel_error) : std::string("-")) << "  "
            << (passed ? "pass" : "FAIL") << "\n";
      jchecks.push_back({{"term", c.term},
                         {"gradient_abs_error", finite_or_null(c.gradient_abs_error)},
                         {"gradient_rel_error", finite_or_null(c.gradient_rel_error)},
                         {"hessian_abs_error", finite_or_null(c.hessian_abs_error)},
                         {"hessian_rel_error", finite_or_null(c.hessian_rel_error)},
                         {"control_abs_error", c.control_checked ? finite_or_null(c.control_abs_error) : nullptr},
                         {"control_rel_error", c.control_checked ? finite_or_null(c.control_rel_error) : nullptr},
                         {"passed", passed}});
    }
    all_passed = all_passed && state_passed;
    out_states.push_back({{"name", s.name}, {"description", s.description}, {"checks", jchecks},
                          {"passed", state_passed}});
  }

  if (o.json) {
    ordered_json j;
    j["states"] = out_states;
    j["step"] = o.step;
    j["tolerance"] = o.tolerance;
    j["control"] = vector_to_json(u);
    j["passed"] = all_passed;
    std::cout << json_text(j);
  } else {
    std::cout << table.str() << "\n" << (all_passed ? "all checks passed" : "SOME CHECKS FAILED") << "\n";
  }
  return all_passed ? exit_success : exit_check_failed;
}

// ---------------------------------------------------------------------------------------------
// render

int run_render(const RenderCommandOptions& o) {
  if (o.output.empty()) throw InputError("--output", "required");
  note_input(o.input);
  validate_output_path("--output", o.output, OutputKind::picture);
  if (o.width < 1 || o.width > 20000) throw InputError("--width", "must be between 1 and 20000");
  if (o.height < 1 || o.height > 20000) throw InputError("--height", "must be between 1 and 20000");
  const LoadedState loaded = load_scene_or_result(o.input);
  const Model model = build_model(loaded.scene);
  const Eigen::VectorXd x = loaded.x.size() ? loaded.x : model.rest;

  RenderOptions ro = picture_render_options();
  ro.width = o.width;
  ro.height = o.height;
  ro.title = o.title;
  OutputTransaction out;
  const std::string temporary = out.stage("--output", o.output);
  try {
    render_scene(loaded.scene, model, x, loaded.u, temporary, ro);
  } catch (const InputError& e) {
    throw InputError("--output", "cannot write \"" + o.output + "\" (" + e.what() + ")");
  }
  out.commit();
  std::cout << "rendered " << loaded.kind << " " << (o.input == "default" ? "default scene" : o.input) << "\n"
            << "wrote:   " << o.output << "\n";
  return exit_success;
}

int run_mesh(const MeshCommandOptions& o) {
  if (o.output.empty()) throw InputError("--output", "required");
  const Scene scene = load_scene_file(o.scene); // notes the scene and its mesh file as inputs
  validate_output_path("--output", o.output, OutputKind::mesh);
  OutputTransaction out;
  out.write_text("--output", o.output, gmsh_text(scene.mesh, scene.groups));
  out.commit();
  std::cout << "mesh of " << scene_label(o.scene) << ": " << scene.mesh.num_nodes() << " nodes, "
            << scene.mesh.num_triangles() << " triangles\n";
  for (const MeshGroup& g : scene.groups) {
    const std::size_t count = g.dim == 0 ? g.points.size() : g.dim == 1 ? g.edges.size() : g.triangles.size();
    std::cout << "group:   " << g.name << " (dimension " << g.dim << ", " << count
              << (g.dim == 0 ? " points" : g.dim == 1 ? " edges" : " triangles") << ")\n";
  }
  std::cout << "wrote:   " << o.output << " (MSH 4.1 ASCII)\n";
  return exit_success;
}

} // namespace softmanip::cli
