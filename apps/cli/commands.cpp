// The subcommands of `softmanip`: statics, simulate, check-derivatives, render, and the formatting
// and picture helpers they share with ik_commands.cpp (declared in cli.hpp).
// Each validates all of its inputs and output paths first, then solves, then writes its outputs
// through an OutputTransaction (nothing is written unless everything succeeded).

#include "cli.hpp"

#include "softmanip/io/mesh_io.hpp"

#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/solve/dynamics.hpp"
#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/material.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/render/render.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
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

namespace {
Clock::time_point g_main_start = Clock::now(); // set again by note_main_start
} // namespace

void note_main_start() { g_main_start = Clock::now(); }
Clock::time_point main_start() { return g_main_start; }

double exec_to_main_ms() {
  // Field 22 of /proc/self/stat: the start time in clock ticks since boot; /proc/uptime: now.
  std::ifstream stat("/proc/self/stat"), uptime("/proc/uptime");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  double up = 0.0;
  const std::size_t close = text.rfind(')'); // the command name may hold spaces
  if (close == std::string::npos || !(uptime >> up)) return -1.0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  for (int k = 3; k < 22 && fields >> field; ++k) {}
  unsigned long long start_ticks = 0;
  if (!(fields >> start_ticks)) return -1.0;
  const long ticks = ::sysconf(_SC_CLK_TCK);
  if (ticks <= 0) return -1.0;
  const double since_exec_ms = 1e3 * (up - static_cast<double>(start_ticks) / static_cast<double>(ticks));
  return std::max(0.0, since_exec_ms - milliseconds_since(g_main_start));
}

void PhaseTimer::phase(const std::string& name) {
  const Clock::time_point now = Clock::now();
  phases_.emplace_back(name, std::chrono::duration<double, std::milli>(now - last_).count());
  last_ = now;
}

void PhaseTimer::add(const std::string& name, double ms) {
  phases_.emplace_back(name, ms);
  last_ = Clock::now();
}

void PhaseTimer::print() const {
  if (!on_) return;
  const double exec = exec_to_main_ms();
  std::ostringstream s;
  const auto line = [&](const std::string& name, double ms) {
    s << "softmanip: timing: " << std::left << std::setw(44) << name << std::right << std::fixed
      << std::setprecision(1) << std::setw(9) << ms << " ms\n";
  };
  if (exec >= 0.0) line("start (exec to main)", exec);
  for (const auto& [name, ms] : phases_) line(name, ms);
  line(exec >= 0.0 ? "total (from exec)" : "total (from main)",
       milliseconds_since(g_main_start) + std::max(exec, 0.0));
  std::cerr << s.str() << std::flush;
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
std::string g_picture_field;     // --field; empty or "energy_density": Ψ with the renderer's own rules
bool g_picture_range_given = false;

/// The color bar's heading and unit of a --field.
std::pair<std::string, std::string> field_label(const std::string& name) {
  if (name == "J") return {"area ratio J = det F", "[-]"};
  if (name == "von_mises") return {"von Mises stress", "[force/length]"};
  return {"Cauchy stress \u03C3_" + name.substr(6), "[force/length]"}; // sigma_xx → σ_xx
}
} // namespace

void set_picture_options(const PictureOptions& o) {
  RenderOptions ro;
  ro.color_scale = parse_color_range(o.range, o.log);
  ro.draw_rest = o.rest;
  ro.draw_axes = o.axes;
  ro.draw_scale_bar = o.scale_bar;
  g_picture_options = ro;
  if (!o.field.empty()) check_scalar_field_name("--field", o.field);
  g_picture_field = o.field == "energy_density" ? std::string() : o.field;
  g_picture_range_given = !o.range.empty() && o.range != "auto";
}

RenderOptions picture_render_options(const Model& model, const Eigen::VectorXd& x) {
  RenderOptions ro = g_picture_options;
  if (g_picture_field.empty()) return ro;
  ro.field = scalar_field(cell_fields(model, x), g_picture_field);
  std::tie(ro.field_label, ro.field_unit) = field_label(g_picture_field);
  if (g_picture_field != "J") { // stresses: round-off is of size 1e-9 of the moduli, as for Ψ
    ro.field_round_off = 0.0;
    for (int r = 0; r < model.num_regions(); ++r) { // the largest small-strain modulus (μ, κ of neo-Hookean)
      const LameParameters lame = model.region_model(r).small_strain();
      ro.field_round_off = std::max(ro.field_round_off, 1e-9 * std::max({lame.mu, lame.lambda, 1.0}));
    }
  }
  // J sits near 1 and stress components take either sign: their automatic range is the 2nd to
  // 98th percentile rather than Ψ's [0, 98th percentile]. von Mises is ≥ 0 like Ψ.
  if (!g_picture_range_given && g_picture_field != "von_mises") {
    ro.color_scale.mode = ColorScale::Mode::percentiles;
    ro.color_scale.lo = 2.0;
    ro.color_scale.hi = 98.0;
  }
  return ro;
}

void stage_picture(OutputTransaction& out, const std::string& option, const std::string& path, const Scene& scene,
                   const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u, const std::string& title) {
  io::OutputData data = io::OutputData::of(io::state, scene, model, x, u);
  data.picture = picture_render_options(model, x);
  data.picture.title = title;
  stage_output(out, option, path, data);
}

namespace {

/// The progress text of build_model.
std::string model_phase(const Scene& scene) {
  return "building the model: " + std::to_string(scene.mesh.num_nodes()) + " nodes, " +
         std::to_string(scene.mesh.triangles.size()) + " triangles";
}

/// What to say after a failed solve's message. Far from equilibrium (stalled_far_from_equilibrium:
/// a hard nonlinear problem, e.g. a soft body folding under its weight): `far_hint`, what usually
/// helps there. Stopped near it (the iteration limit or a line search with the residual within
/// 10⁻³ of the forces acting or below the round-off floor): that, and the tolerance that accepts
/// the state.
std::string failure_hint(const NewtonReport& r, const std::string& far_hint) {
  if (stalled_far_from_equilibrium(r)) return far_hint.empty() ? "; still far from equilibrium" : "; " + far_hint;
  const bool near = r.failure == NewtonFailure::iteration_limit || r.failure == NewtonFailure::line_search;
  if (!near || !(r.force_scale > 0.0) || !std::isfinite(r.residual)) return {};
  // The tolerance this state meets, rounded up to one significant digit.
  const double needed = r.residual / r.force_scale;
  const double decade = std::pow(10.0, std::floor(std::log10(needed)));
  const double accepts = std::ceil(needed / decade * (1.0 - 1e-12)) * decade;
  return "; not far from equilibrium (the part of |grad E| above round-off is below 1e-3 of the forces acting or "
         "below the round-off floor " + format_sci(r.roundoff_floor) + "): a larger --max-iterations should converge, "
         "and --tolerance " + format_number(accepts, 2) + " would accept this state";
}

/// Throws SolveError unless the report converged to finite values. `message` replaces the
/// report's own when given (the automatic load steps' summary).
void require_converged(const std::string& where, const NewtonReport& r, const Eigen::VectorXd& x,
                       const std::string& far_hint, const std::string& message = {}, bool converged = true) {
  if (!r.converged || !converged) {
    const std::string hint = failure_hint(r, far_hint);
    if (!message.empty()) throw SolveError(where, message + hint);
    if (!r.message.empty()) throw SolveError(where, r.message + hint);
    throw SolveError(where, "did not converge (after " + std::to_string(r.iterations) +
                                " Newton iterations, |grad E| = " + format_sci(r.gradient_norm) + ")");
  }
  if (!all_finite(x) || !std::isfinite(r.energy) || !std::isfinite(r.gradient_norm))
    throw SolveError(where, "the solver returned non-finite values");
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
public:
  explicit ProgressBar(int total) : total_(total), enabled_(total > 0 && !quiet() && ::isatty(STDERR_FILENO) == 1) {}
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
  check_positive_finite("--tolerance", o.tolerance);
  check_positive_count("--max-iterations", o.max_iterations);
  NewtonSettings s;
  s.tolerance = o.tolerance;
  s.max_iterations = o.max_iterations;
  return s;
}

// ---------------------------------------------------------------------------------------------
// statics

namespace {

/// --embed-scene without a JSON --output would be silently ignored: refused instead.
void require_json_output_for_embed(bool embed, const std::string& output) {
  const io::OutputFormat* format = output.empty() ? nullptr : io::find_output_format(output);
  if (embed && (format == nullptr || !format->record))
    throw InputError("--embed-scene", output.empty() ? "needs a JSON --output (there is none)"
                                                     : "needs a JSON --output; \"" + output +
                                                           "\" is not one (.vtu and .pvd outputs carry no scene)");
}

/// "a, b, c", or "a, b, c, …, x, y, z" beyond 8 entries (a summary line stays one line).
template <class T, class Format>
std::string list_text(const std::vector<T>& items, const Format& format) {
  std::string text;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (items.size() > 8 && k >= 3 && k + 3 < items.size()) {
      if (k == 3) text += ", \u2026";
      continue;
    }
    text += (text.empty() ? "" : ", ") + format(items[k]);
  }
  return text;
}

/// "3, 4, 4" (iterations per load step)
std::string iterations_text(const std::vector<NewtonReport>& steps) {
  return list_text(steps, [](const NewtonReport& r) { return std::to_string(r.iterations); });
}

/// "0.5, 0.75, 1" (the load factors of automatic load steps)
std::string load_factors_text(const std::vector<double>& factors) {
  return list_text(factors, [](double s) { return format_number(s); });
}

} // namespace

int run_statics(const StaticsOptions& o) {
  PhaseTimer timer(o.timings);
  timer.phase("arguments, BLAS threads set"); // main to here: CLI11, use_application_solver_settings, the arena
  progress("reading the scene and building its mesh");
  SceneLoadTimings load;
  const Scene scene = load_scene_file(o.scene, load);
  timer.add("read scene file", load.read_ms);
  timer.add("parse", load.parse_ms);
  timer.add("mesh generation", load.mesh_ms);
  const SceneSource source = o.output.empty() ? SceneSource{} : stamp_scene_files(scene, o.scene, o.embed_scene);
  const Eigen::VectorXd u = parse_control(o.control, o.control_given, scene);
  const NewtonSettings newton = newton_settings_from(o.newton);
  if (o.load_steps < 1 || o.load_steps > 100000)
    throw InputError("--load-steps", "must be between 1 and 100000, got " + std::to_string(o.load_steps));
  check_statics_held(scene);
  if (!o.output.empty()) validate_output_path("--output", o.output, OutputKind::state);
  const std::vector<std::string> field_names = json_fields_for("--output", o.output, o.fields);
  require_json_output_for_embed(o.embed_scene, o.output);
  if (!o.png.empty()) validate_output_path("--png", o.png, OutputKind::picture);
  require_distinct_outputs("--output", o.output, "--png", o.png);
  check_memory(scene);
  timer.phase("checks");

  progress(model_phase(scene));
  const Model model = build_model(scene);
  timer.phase("model");
  if (timer.on()) {
    // TBB starts its worker threads on first use: done here so the solve's time is the solve's.
    // (OpenBLAS starts its threads when it is loaded, before main: in "start".)
    const int workers = tbb::this_task_arena::max_concurrency();
    tbb::parallel_for(0, workers, [](int) {});
    timer.phase("TBB init (" + std::to_string(workers) + " threads)");
  }
  Eigen::VectorXd x = model.rest;
  const auto start = Clock::now();
  progress("building the Hessian's sparsity pattern");
  StaticsWorkspace workspace(model);
  timer.phase("layout");
  progress("analyzing the Hessian's sparsity pattern");
  workspace.solver.analyze(workspace.hessian);
  timer.phase("analysis");
  NewtonSettings newton_shown = newton;
  newton_shown.progress = newton_progress("statics");
  // Without --load-steps: one solve, backing off into automatic load steps only if it stalls far
  // from equilibrium. --load-steps N: exactly N equal steps (N = 1: one solve, no continuation).
  const SteppedStatics stepped = o.load_steps_given
                                     ? solve_statics_in_steps(model, u, x, workspace, o.load_steps, newton_shown)
                                     : solve_statics_continued(model, u, x, workspace, newton_shown);
  const double ms = milliseconds_since(start);
  {
    int factorizations = 0;
    for (const NewtonReport& r : stepped.steps) factorizations += r.factorizations;
    timer.phase("solve (" + std::to_string(stepped.iterations) + " iterations, " + std::to_string(factorizations) +
                " factorizations)");
  }
  const NewtonReport& report = stepped.steps.back();
  const int failed = static_cast<int>(stepped.steps.size());
  const int load_steps = static_cast<int>(stepped.steps.size()); // solved, when converged
  if (stepped.automatic)
    require_converged("statics, automatic load steps", report, x,
                      "still far from equilibrium: try a larger --max-iterations, or --load-steps N for N equal steps",
                      stepped.message, stepped.converged);
  else
    require_converged(o.load_steps <= 1 ? std::string("statics")
                                        : "statics, load step " + std::to_string(failed) + " of " +
                                              std::to_string(o.load_steps) + " (load factor " +
                                              format_number(static_cast<double>(failed) / o.load_steps) + ")",
                      report, x,
                      o.load_steps_given ? "still far from equilibrium: try more --load-steps or a larger --max-iterations"
                                         : "still far from equilibrium: try a larger --max-iterations");

  progress("writing the outputs");
  OutputTransaction out;
  if (!o.png.empty())
    stage_picture(out, "--png", o.png, scene, model, x, u, "statics: E = " + format_number(report.energy, 8));
  if (!o.output.empty()) {
    // Through the output table: JSON streams the arrays straight to the file, only the small
    // summary members go through nlohmann; a .vtu holds the state and every field.
    io::OutputData data = io::OutputData::of(io::equilibrium, scene, model, x, u);
    data.json_fields = field_names;
    ordered_json& j = data.summary;
    j["energy"] = report.energy;
    j["converged"] = report.converged;
    j["iterations"] = stepped.iterations;
    j["gradient_norm"] = report.gradient_norm;
    j["force_scale"] = report.force_scale;
    j["residual"] = report.residual;
    j["roundoff_floor"] = report.roundoff_floor;
    j["message"] = stepped.automatic ? stepped.message : report.message;
    j["tolerance"] = newton.tolerance;
    j["max_iterations"] = newton.max_iterations;
    j["load_steps"] = load_steps;
    j["load_steps_automatic"] = stepped.automatic;
    ordered_json per_step = ordered_json::array(), factors = ordered_json::array();
    for (const NewtonReport& r : stepped.steps) per_step.push_back(r.iterations);
    for (double s : stepped.load_factors) factors.push_back(s);
    j["load_step_iterations"] = per_step;
    j["load_factors"] = factors;
    data.scene_members = [&](JsonObjectWriter& w) { write_scene_members(w, scene, source, o.output); };
    stage_output(out, "--output", o.output, data);
  }
  out.commit();
  progress_done();
  timer.phase("result writing");

  std::cout << "scene:       " << scene_label(o.scene) << " (" << model.num_nodes << " nodes, "
            << model.triangles.size() << " triangles, " << model.num_handles() << " handles)\n"
            << "control:     " << format_vector(u) << "\n"
            << "converged:   " << (report.converged ? "yes" : "no") << " after " << stepped.iterations
            << " Newton iterations"
            << (load_steps > 1 ? " in " + std::to_string(load_steps) + " load steps (" +
                                     iterations_text(stepped.steps) + ")"
                               : std::string())
            << "\n";
  if (stepped.automatic)
    std::cout << "load steps:  automatic, " << load_steps << " (load factors " << load_factors_text(stepped.load_factors)
              << "; " << stepped.rejected_steps << " rejected, the full load in one solve included)\n";
  std::cout
            << "|grad E|:    " << format_sci(report.gradient_norm) << " (above round-off "
            << format_sci(report.residual) << " <= " << format_sci(report.threshold) << " = tolerance x forces acting "
            << format_number(report.force_scale) << ")\n"
            << "energy:      " << format_number(report.energy, 10) << "\n"
            << "time:        " << std::fixed << std::setprecision(2) << ms << " ms\n"
            << std::defaultfloat;
  if (!o.output.empty()) std::cout << "wrote:       " << o.output << "\n";
  if (!o.png.empty()) std::cout << "wrote:       " << o.png << "\n";
  std::cout << std::flush;
  timer.print();
  return exit_success;
}

// ---------------------------------------------------------------------------------------------
// simulate

int run_simulate(const SimulateOptions& o) {
  progress("reading the scene and building its mesh");
  const Scene scene = load_scene_file(o.scene);
  const SceneSource source = o.output.empty() ? SceneSource{} : stamp_scene_files(scene, o.scene, o.embed_scene);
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
  if (o.timestep_given)
    check_timestep(scene, h, "--timestep"); // positive, finite, h² must not underflow
  else
    check_positive_finite("/timestep", h);
  for (std::size_t i = 0; i < keyframes.size(); ++i)
    check_control(scene, keyframes[i].control, o.keyframes + "#/" + std::to_string(i) + "/control");
  const NewtonSettings newton = newton_settings_from(o.newton);
  const auto control_at = [&](int k) { return keyframed ? interpolate_keyframes(keyframes, k * h) : u_constant; };
  const Eigen::VectorXd u = control_at(o.steps); // the control of the last frame
  if (o.every < 1) throw InputError("--every", "must be at least 1, got " + std::to_string(o.every));
  if (!o.output.empty()) validate_output_path("--output", o.output, OutputKind::frames);
  if (!o.png.empty()) validate_output_path("--png", o.png, OutputKind::picture);
  require_distinct_outputs("--output", o.output, "--png", o.png);
  check_memory(scene);
  const std::vector<std::string> field_names = json_fields_for("--output", o.output, o.fields);
  require_json_output_for_embed(o.embed_scene, o.output);
  // Frames are streamed for a record (JSON) and a one-file-per-frame series (.pvd); any other
  // format of the table gets the last frame.
  const io::OutputFormat* format = o.output.empty() ? nullptr : io::find_output_format(o.output);
  const bool to_json = format && format->record, to_pvd = format && format->series_files;
  const bool to_last = format && !to_json && !to_pvd;

  // Frames kept: k = 0, every, 2·every, … and always the last (k = steps).
  const auto kept = [&](int k) { return k % o.every == 0 || k == o.steps; };
  const std::size_t num_kept = static_cast<std::size_t>(o.steps / o.every + 1 + (o.steps % o.every != 0 ? 1 : 0));
  const FrameNames frame_names = to_pvd ? pvd_frame_names(o.output, num_kept) : FrameNames{};
  if (to_pvd) check_frame_files("--output", o.output, frame_names); // one pass over their folder

  progress(model_phase(scene));
  const Model model = build_model(scene);
  DynamicsState state = rest_state(model);
  progress("building the Hessian's sparsity pattern");
  StaticsWorkspace workspace(model);
  progress_done(); // the steps have their own progress bar

  // Frames are written as they are computed (memory stays flat however many steps): JSON into
  // one staged file, PVD as one staged series (the .vtu per frame and the .pvd, in one staging
  // folder). Everything is renamed into place by the commit at the end, the .pvd last; a failure
  // removes every staged file.
  OutputTransaction out;
  std::optional<Writer> json_out;
  std::optional<PvdSeries> pvd;
  if (to_pvd) pvd.emplace(out, "--output", o.output, frame_names);
  std::size_t frames_written = 0;
  const auto write_frame = [&](int k, const Eigen::VectorXd& uk) {
    if (!kept(k)) return;
    const double time = k * h;
    if (to_json) {
      // Streamed like statics' result: the arrays straight to the file, no JSON tree per frame.
      json_out->write(frames_written ? ",\n    " : "    ");
      JsonObjectWriter frame(*json_out, 4);
      frame.member("time", time);
      write_positions_json(frame.key("positions"), state.x, frame.indent());
      if (keyframed) write_numbers_json(frame.key("control"), uk);
      if (!field_names.empty())
        write_fields_json(frame.key("fields"), cell_fields(model, state.x), field_names, frame.indent());
      frame.close();
    } else if (to_pvd) {
      pvd->add(model, state.x, time);
    }
    ++frames_written;
  };
  if (to_json) {
    json_out.emplace(out.open("--output", o.output));
    json_out->write("{\n  \"timestep\": " + json_text_at(ordered_json(h), 2) + ",\n  \"frames\": [\n");
  }
  write_frame(0, control_at(0));

  int total_iterations = 0;
  int max_iterations = 0;
  const auto start = Clock::now();
  {
    ProgressBar progress(o.steps);
    for (int k = 1; k <= o.steps; ++k) {
      const Eigen::VectorXd uk = control_at(k);
      const NewtonReport report = step_implicit_euler(model, uk, h, state, workspace, newton);
      try {
        require_converged("step " + std::to_string(k), report, state.x,
                          "still far from equilibrium: try a smaller --timestep or a larger --max-iterations");
        if (!all_finite(state.v)) throw SolveError("step " + std::to_string(k), "non-finite velocities");
        write_frame(k, uk);
      } catch (...) {
        progress.finish();
        throw;
      }
      total_iterations += report.iterations;
      max_iterations = std::max(max_iterations, report.iterations);
      progress.update(k);
    }
  }
  const double ms = milliseconds_since(start);
  const double kinetic = kinetic_energy(model, state.v);
  if (!std::isfinite(kinetic)) throw SolveError("simulate", "non-finite kinetic energy");

  if (!o.png.empty())
    stage_picture(out, "--png", o.png, scene, model, state.x, u,
                  "simulate: t = " + format_number(o.steps * h) + ", step " + std::to_string(o.steps));
  if (to_json) {
    // The rest of the document, in the order json_text wrote it when frames were kept in memory.
    ordered_json tail;
    tail["control"] = vector_to_json(u);
    if (o.every > 1) tail["every"] = o.every;
    if (keyframed) {
      ordered_json keys = ordered_json::array();
      for (const ControlKeyframe& f : keyframes)
        keys.push_back({{"time", f.time}, {"control", vector_to_json(f.control)}});
      tail["keyframes"] = std::move(keys);
    }
    tail["tolerance"] = newton.tolerance;
    tail["max_iterations"] = newton.max_iterations;
    json_out->write("\n  ]");
    for (const auto& [key, value] : tail.items())
      json_out->write(",\n  " + json_text_at(ordered_json(key), 2) + ": " + json_text_at(value, 2));
    // The scene's members (a reference to the scene file, or the scene with --embed-scene) last,
    // through a writer that continues this object (its brace and members already written).
    JsonObjectWriter rest(*json_out, 0, JsonObjectWriter::continuing);
    write_scene_members(rest, scene, source, o.output);
    rest.close();
    json_out->write("\n");
    json_out->close();
  } else if (to_last) {
    stage_state(out, "--output", o.output, scene, model, state.x, u);
  } else if (to_pvd) {
    pvd->finish(); // renamed last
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
  if (to_pvd)
    std::cout << "wrote:             " << o.output << " (" << frames_written << " frames, "
              << frame_names.path(0) << " ... " << frame_names.path(frames_written - 1) << ")\n";
  else if (!o.output.empty())
    std::cout << "wrote:             " << o.output << (to_json ? " (" + std::to_string(frames_written) + " frames)" : "")
              << "\n";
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
  if (o.step != 0.0) check_positive_finite("--step", o.step); // 0: automatic
  check_positive_finite("--tolerance", o.tolerance);

  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, u, nullptr, term_elastic | term_pins | term_external | term_actuators);
  DerivativeCheckSettings settings;
  settings.step = o.step;
  settings.tolerance = o.tolerance;
  const double step = check_derivatives(energy.restricted(term_external), model.rest, {.step = o.step, .max_dofs = 1})
                          .front()
                          .step; // the ε actually used (automatic unless --step)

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
  table << "scene: " << scene_label(o.scene) << ", control " << format_vector(u) << ", step " << step
        << (o.step > 0.0 ? "" : " (1e-4 x mean element size)") << ", tolerance " << o.tolerance << " (relative)\n";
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
    j["step"] = step;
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
  validate_output_path("--output", o.output, OutputKind::picture_or_vtu);
  if (o.width < 1 || o.width > 20000) throw InputError("--width", "must be between 1 and 20000");
  if (o.height < 1 || o.height > 20000) throw InputError("--height", "must be between 1 and 20000");
  const LoadedState loaded = load_scene_or_result(o.input);
  const Model model = build_model(loaded.scene);
  const Eigen::VectorXd x = loaded.x.size() ? loaded.x : model.rest;

  OutputTransaction out;
  if (!io::find_output_format(o.output)->picture) {
    // The state the input holds (a scene at rest, a result, a simulation's last frame) as data.
    stage_state(out, "--output", o.output, loaded.scene, model, x, loaded.u);
    out.commit();
    std::cout << "converted " << loaded.kind << " " << (o.input == "default" ? "default scene" : o.input) << "\n"
              << "wrote:   " << o.output << "\n";
    return exit_success;
  }
  io::OutputData data = io::OutputData::of(io::state, loaded.scene, model, x, loaded.u);
  data.picture = picture_render_options(model, x);
  data.picture.width = o.width;
  data.picture.height = o.height;
  data.picture.title = o.title;
  stage_output(out, "--output", o.output, data);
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
  io::OutputData data;
  data.content = io::mesh;
  data.scene = &scene;
  stage_output(out, "--output", o.output, data);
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
