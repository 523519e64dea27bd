// softmanip: the command-line front end of the softmanip library.
//
//   softmanip statics SCENE [--control u1,u2,…] [--load-steps N] [--tolerance T] [--max-iterations N]
//                           [--output result.json|state.vtu] [--fields a,b,…] [--png picture.png] [--field NAME]
//   softmanip simulate SCENE --steps N [--timestep h] [--control … | --keyframes keys.json]
//                            [--tolerance T] [--max-iterations N] [--every K] [--fields a,b,…]
//                            [--output frames.json|run.pvd|last.vtu] [--png last.png]
//   softmanip check-derivatives SCENE [--control …] [--json]
//   softmanip render SCENE|RESULT --output picture.png|.svg|.pdf|state.vtu [--field NAME] [--range LO,HI|pLO,pHI]
//                                 [--log] [--rest] [--axes] [--scale-bar]
//   softmanip mesh SCENE --output part.msh
//   softmanip ik SCENE [--targets x1,y1,…] [--method …] [--gradient …] [--regularize [W]]
//                      [--no-continuation] [--max-stretch S] [--output …]
//   softmanip check-gradient SCENE [--control …] [--targets …] [--regularize [W]] [--json]
//
// Exit statuses: 0 success; 1 a check failed; 2 bad input (scene errors, bad options, command-line
// parse errors, unsupported output extension, unwritable output path); 3 a solve failed;
// 4 out of memory (predicted or met) or an internal error. On 2, 3 and 4 nothing is written
// (see cli.hpp).

#include "cli.hpp"

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/core/material_info.hpp"
#include "softmanip/solve/app_solver.hpp"
#include "softmanip/core/memory.hpp"
#include "softmanip/solve/derivative_check.hpp"
#include "softmanip/ik/ik_settings.hpp"

#include <CLI/CLI.hpp>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <exception>
#include <new>
#include <functional>
#include <iostream>
#include <string_view>

namespace {

using namespace softmanip::cli;

constexpr const char* scene_help =
    "scene JSON file, or the word \"default\" for the built-in scene (a 1 x 0.1 bar held at both ends)";
constexpr const char* control_help =
    "controls u, comma-separated: t1x,t1y,...,tHx,tHy of the movable handles, their angles theta1,...,thetaH "
    "(radians), then each actuator's controls in the order of the actuator kinds (softmanip --help lists them); "
    "a wrong count is refused naming what u holds; default: the scene's control. Write --control=-0.1,0,... "
    "or --control -0.1,0,...";

constexpr const char* targets_help =
    "feature targets x1,y1,x2,y2,...: 2 comma-separated numbers per scene feature; default: the scene's targets";
constexpr const char* regularize_help =
    "add the regularizer at weight W >= 0: --regularize W or --regularize=W; a bare --regularize means the "
    "default weight shown; without the option: the scene's ik.regularizer.weight. (A number after --regularize "
    "is always its weight, so a scene file named like a number must come first.)";
constexpr const char* regularizer_help = "regularizer kind: rigidity or elastic; default: the scene's";

/// --targets, --regularize [W] and --regularizer, shared by ik and check-gradient.
void add_goal_options(CLI::App* cmd, GoalOptions& goal, CLI::Option*& targets, CLI::Option*& regularize) {
  targets = cmd->add_option("--targets", goal.targets, targets_help);
  // normalize_arguments always supplies the value (see cli.hpp); expected(0, 1) shows it as optional.
  regularize = cmd->add_option("--regularize", goal.regularize, regularize_help)
                   ->expected(0, 1)
                   ->default_str(default_regularize_text())
                   ->type_name("[W]");
  cmd->add_option("--regularizer", goal.regularizer, regularizer_help);
}

/// The picture options of `render` and of every --png (PictureOptions in cli.hpp).
void add_picture_options(CLI::App* cmd, PictureOptions& p) {
  cmd->add_option("--field", p.field,
                  "color the triangles by this field: energy_density (default), J, von_mises, sigma_xx, sigma_yy, "
                  "sigma_xy or sigma_zz (plane-strain Cauchy stress)");
  cmd->add_option("--range", p.range,
                  "color range of the field: LO,HI (values) or pLO,pHI (percentiles, e.g. p2,p98); default: 0 to "
                  "the 98th percentile (energy_density, von_mises), the 2nd to the 98th percentile (J, sigma_*)");
  cmd->add_flag("--log", p.log,
                "color by log10 of the field (default range: 2nd to 98th percentile of the positive values); a "
                "signed field (sigma_*) gets a symmetric log sign(v) log10(1 + |v|/c) on a blue-gray-red map");
  cmd->add_flag("--rest", p.rest, "draw the rest shape's outline (dashed)");
  cmd->add_flag("--axes", p.axes, "draw a frame with world-coordinate ticks");
  cmd->add_flag("--scale-bar", p.scale_bar, "draw a scale bar of a round length");
}

/// --threads of every subcommand: the TBB threads of this run (0: TBB's default, every core).
void add_threads_option(CLI::App* cmd, int& threads) {
  cmd->add_option("--threads", threads,
                  "worker threads for the parallel assembly and solves (>= 1; default: one per core); "
                  "results are bitwise identical for every count")
      ->type_name("N");
}

/// "softmanip: error: <prefix><what>" on stderr. Nothing here allocates, so that it reports any
/// error however little memory is left. Values of the user's are cut where messages are made
/// (excerpt); a message still longer than a screenful is cut here, with its length.
void print_error(std::string_view what, std::string_view prefix = {}) {
  progress_done();
  constexpr std::size_t max_bytes = 1000;
  std::fputs("softmanip: error: ", stderr);
  // An empty string_view's data() may be null, which fwrite must not be given even for 0 bytes.
  if (!prefix.empty()) std::fwrite(prefix.data(), 1, prefix.size(), stderr);
  if (what.size() <= max_bytes) {
    if (!what.empty()) std::fwrite(what.data(), 1, what.size(), stderr);
  } else {
    std::size_t cut = max_bytes - 100;
    while (cut > 0 && (static_cast<unsigned char>(what[cut]) & 0xC0) == 0x80) --cut; // inside a UTF-8 character
    std::fwrite(what.data(), 1, cut, stderr);
    std::fprintf(stderr, "… (%zu bytes)", what.size());
  }
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

/// --tolerance and --max-iterations of statics and simulate (Newton's settings).
void add_newton_options(CLI::App* cmd, NewtonOptions& newton) {
  const softmanip::NewtonSettings defaults{};
  newton.tolerance = defaults.tolerance;
  newton.max_iterations = defaults.max_iterations;
  cmd->add_option("--tolerance", newton.tolerance,
                  "Newton converges when |grad E| beyond its round-off is <= T times the forces acting (loads, "
                  "pin reactions, inertia, actuators; relative, > 0)")
      ->capture_default_str();
  cmd->add_option("--max-iterations", newton.max_iterations, "Newton iteration limit per solve (> 0)")
      ->capture_default_str();
}

constexpr const char* fields_help =
    "add per-triangle fields to the JSON result under \"fields\": a comma list of energy_density, J, "
    "cauchy_stress (9 numbers per triangle, row-major 3x3, plane strain), von_mises, sigma_xx, sigma_yy, sigma_xy, "
    "sigma_zz, or all";

/// Long options given in `args` that `cmd` does not know, each with a close known name:
/// "--tolerence" -> "--tolerance".
std::string option_suggestion(const CLI::App* cmd, const std::vector<std::string>& args) {
  std::vector<std::string> known;
  for (const CLI::Option* opt : cmd->get_options())
    for (const std::string& name : opt->get_lnames()) known.push_back(name);
  known.push_back("help");
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--") break;
    if (a.rfind("--", 0) != 0 || a.size() <= 2) continue;
    const std::string name = a.substr(2, a.find('=') == std::string::npos ? std::string::npos : a.find('=') - 2);
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    const std::string best = softmanip::closest_name(name, known);
    if (!best.empty()) return "unknown option \"--" + excerpt(name) + "\"; did you mean '--" + best + "'?";
  }
  return "";
}

} // namespace

namespace {
int run_cli(int argc, char** argv);
int run_main(int argc, char** argv);
} // namespace

namespace {
/// Ends the process with `status`. Under an address-space limit (ulimit -v) without the libraries'
/// exit handlers: OpenBLAS joins its worker threads at exit, and a worker still retrying the
/// allocation of its buffer under a tight limit never ends, so a run that had reported its result
/// or its error would hang. Every output is committed or removed by now; only the streams need
/// flushing.
int finish(int status) {
  if (address_space_limited()) {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    std::_Exit(status);
  }
  return status;
}
} // namespace

int main(int argc, char** argv) {
  softmanip::cli::note_main_start();
  return finish(run_main(argc, argv));
}

namespace {

int run_main(int argc, char** argv) {
  try {
    return run_cli(argc, argv);
  } catch (const std::bad_alloc& e) {
    // Nothing here allocates: a second bad_alloc would terminate. The OutputTransaction of the
    // command has already removed its staged files during unwinding.
    std::fputs("softmanip: error: out of memory: ", stderr);
    std::fputs(e.what(), stderr);
    std::fputs(" (the run needs more memory than is available; a smaller mesh, fewer kept frames or a "
               "higher memory limit may help)\n",
               stderr);
    return exit_internal_error;
  }
}

int run_cli(int argc, char** argv) {
  remove_temporaries_on_interrupt(); // Ctrl-C during a streamed simulate leaves no temporary behind
  softmanip::keep_freed_memory(); // repeated solves: no page faults for recurring buffers
  softmanip::use_application_solver_settings(1); // BLAS at 1 thread, CHOLMOD's regions serial (app_solver.hpp)
  // The registered materials and actuator kinds, from their tables.
  std::string kinds;
  for (const softmanip::ActuatorKind* kind : softmanip::actuator_kinds())
    kinds += std::string(kinds.empty() ? "" : ", ") + kind->json_key;
  CLI::App app{"softmanip: statics, dynamics, manipulation (inverse kinematics: move the handles and actuators "
               "so that feature points reach targets) and derivative and gradient checks of a soft 2D body "
               "(finite elements of the materials " + softmanip::material_model_names() + ") held by rigid handles and "
               "driven by actuators (" + kinds + ").",
               "softmanip"};
  app.footer(exit_status_help);
  app.set_version_flag("--version", "softmanip " SOFTMANIP_VERSION, "print the version and exit");
  app.require_subcommand(1);

  // statics --------------------------------------------------------------------------------------
  StaticsOptions statics;
  CLI::App* cmd_statics = app.add_subcommand(
      "statics", "Solve for the static equilibrium x*(u) = argmin_x E(x; u) by Newton's method from the rest "
                 "positions, print a summary, and optionally write the result as JSON and a picture.");
  cmd_statics->footer(exit_status_help);
  cmd_statics->add_option("scene", statics.scene, scene_help)->required();
  CLI::Option* statics_control = cmd_statics->add_option("--control", statics.control, control_help);
  cmd_statics->add_option("-o,--output", statics.output,
                          "write the result here: JSON (.json: positions, control, energy, converged, "
                          "iterations, gradient_norm, force_scale, message, the actuators' controls and measures, and a "
                          "reference to the scene file) or VTK (.vtu: the mesh with displacement, energy density, J, "
                          "Cauchy stress, von Mises and the material region, the actuators' measures as field data, "
                          "for ParaView; the smaller and faster one for large meshes)");
  cmd_statics->add_option("--fields", statics.fields, fields_help);
  cmd_statics->add_flag("--embed-scene", statics.embed_scene,
                        "put the whole scene (mesh included) into the JSON result instead of referring to the "
                        "scene file by its path, size and hash (the built-in default scene is always embedded)");
  cmd_statics->add_flag("--timings", statics.timings,
                        "print how long each phase took on stderr: parse, mesh, model, TBB/BLAS init, layout, "
                        "analysis, solve, output, total (one line each)");
  PictureOptions picture;
  cmd_statics->add_option("--png", statics.png, "draw the equilibrium here (.png, .svg or .pdf)");
  add_picture_options(cmd_statics, picture);
  add_newton_options(cmd_statics, statics.newton);
  CLI::Option* statics_load_steps = cmd_statics->add_option(
      "--load-steps", statics.load_steps,
      "reach the equilibrium through exactly N equilibria at the load factors 1/N, 2/N, ..., 1 (gravity, loads and "
      "every control scaled), each warm-started from the one before (default: one solve, backing off into "
      "automatic load steps only if it stalls far from equilibrium)");

  // simulate -------------------------------------------------------------------------------------
  SimulateOptions simulate;
  CLI::App* cmd_simulate = app.add_subcommand(
      "simulate", "Run N implicit-Euler steps of the body from rest (zero velocity) under constant controls "
                  "(--control) or keyframed ones (--keyframes), print a summary, and optionally write every "
                  "frame as JSON and the last frame as a picture. A body held by nothing falls freely. A "
                  "progress bar is shown on stderr when it is a terminal.");
  cmd_simulate->footer(exit_status_help);
  cmd_simulate->add_option("scene", simulate.scene, scene_help)->required();
  cmd_simulate->add_flag("--embed-scene", simulate.embed_scene,
                         "put the whole scene (mesh included) into the JSON frames file instead of referring to "
                         "the scene file by its path, size and hash (the built-in default scene is always embedded)");
  cmd_simulate->add_option("-n,--steps", simulate.steps, "number of time steps (>= 1)")->required();
  CLI::Option* simulate_timestep =
      cmd_simulate->add_option("--timestep", simulate.timestep, "step length h > 0; default: the scene's timestep");
  CLI::Option* simulate_control = cmd_simulate->add_option("--control", simulate.control, control_help);
  cmd_simulate->add_option("-o,--output", simulate.output,
                           "write the frames here, streamed as they are computed: JSON (.json: timestep, frames "
                           "[{time, positions}] with frame 0 the initial state, control and the scene), a ParaView "
                           "time series (.pvd, plus NAME_0000.vtu, NAME_0001.vtu, ... beside it, one per kept frame) "
                           "or the last frame alone (.vtu)");
  cmd_simulate->add_option("--fields", simulate.fields, std::string(fields_help) + ", in every JSON frame");
  cmd_simulate->add_option("--every", simulate.every,
                           "keep every K-th frame (steps 0, K, 2K, ...; the last step is always kept) in the JSON "
                           "or PVD output")
      ->capture_default_str();
  cmd_simulate->add_option("--png", simulate.png, "draw the last frame here (.png, .svg or .pdf)");
  add_picture_options(cmd_simulate, picture);
  cmd_simulate->add_option("--keyframes", simulate.keyframes,
                           "time-varying controls: a JSON file [{\"time\": t, \"control\": [u...]}, ...] with "
                           "increasing times, linearly interpolated (the first control before the first time, "
                           "the last after the last); step k uses u(k h). Not with --control");
  add_newton_options(cmd_simulate, simulate.newton);

  // check-derivatives ----------------------------------------------------------------------------
  CheckDerivativesOptions check;
  check.step = softmanip::DerivativeCheckSettings{}.step;
  check.tolerance = softmanip::DerivativeCheckSettings{}.tolerance;
  CLI::App* cmd_check = app.add_subcommand(
      "check-derivatives",
      "Compare the energy's gradient and Hessian with central finite differences, per term (elastic, pins, "
      "external, actuators) and in total, at the rest state and at a randomly perturbed state (fixed seed, "
      "amplitude 1% of the body's size). Exits with status 1 when a check fails.");
  cmd_check->footer(exit_status_help);
  cmd_check->add_option("scene", check.scene, scene_help)->required();
  CLI::Option* check_control = cmd_check->add_option("--control", check.control, control_help);
  cmd_check->add_flag("--json", check.json,
                      "print JSON instead of a table: {\"states\": [{\"name\", \"checks\": [{\"term\", "
                      "\"gradient_abs_error\", ..., \"passed\"}], \"passed\"}], \"passed\"}");
  cmd_check->add_option("--step", check.step,
                        "finite-difference step epsilon [length] (central differences at x +- epsilon e_i); "
                        "default: 1e-4 times the mean element size");
  cmd_check->add_option("--tolerance", check.tolerance, "allowed relative error")->capture_default_str();
  cmd_check->add_option("--seed", check.seed, "seed of the random perturbation")->capture_default_str();

  // render ---------------------------------------------------------------------------------------
  RenderCommandOptions render;
  CLI::App* cmd_render = app.add_subcommand(
      "render", "Draw a scene at rest (under the scene's control), a result JSON written by `statics`, or "
                "the last frame of a frames JSON written by `simulate`, as PNG, SVG or PDF.");
  cmd_render->footer(exit_status_help);
  cmd_render->add_option("input", render.input,
                         "scene JSON file, \"default\", or a result / frames JSON from statics / simulate")
      ->required();
  cmd_render->add_option("-o,--output", render.output,
                         "picture to write (.png, .svg or .pdf), or the input's state as VTK (.vtu)")
      ->required();
  cmd_render->add_option("--width", render.width, "width in pixels (PNG) or points (SVG)")->capture_default_str();
  cmd_render->add_option("--height", render.height, "height in pixels (PNG) or points (SVG)")
      ->capture_default_str();
  cmd_render->add_option("--title", render.title, "title drawn at the top left");
  add_picture_options(cmd_render, picture);

  // mesh -----------------------------------------------------------------------------------------
  MeshCommandOptions mesh;
  CLI::App* cmd_mesh = app.add_subcommand(
      "mesh", "Write the scene's mesh (a bar, explicit vertices, a Gmsh file or a meshed outline) with its "
              "groups as a Gmsh MSH 4.1 ASCII file, to look at in Gmsh or to use as a scene's \"mesh\": "
              "{\"file\": ...}.");
  cmd_mesh->footer(exit_status_help);
  cmd_mesh->add_option("scene", mesh.scene, scene_help)->required();
  cmd_mesh->add_option("-o,--output", mesh.output, "the mesh file to write (.msh)")->required();

  // ik -------------------------------------------------------------------------------------------
  IkOptions ik;
  CLI::App* cmd_ik = app.add_subcommand(
      "ik", "Manipulate: find handle controls u whose static equilibrium puts the scene's features on their "
            "targets, minimizing O(u) = 1/2 sum |s_f(x*(u)) - t_f|^2 (+ a regularizer), starting from the "
            "scene's ik settings. Prints the convergence table and a summary; unreachable targets (the best "
            "fit is printed) and the iteration limit (a warning) still exit 0.");
  cmd_ik->footer(exit_status_help);
  cmd_ik->add_option("scene", ik.scene, scene_help)->required();
  CLI::Option* ik_targets = nullptr;
  CLI::Option* ik_regularize = nullptr;
  add_goal_options(cmd_ik, ik.goal, ik_targets, ik_regularize);
  cmd_ik->add_option("--method", ik.method, "optimizer: gauss-newton, gradient-descent or lbfgs; default: the scene's");
  cmd_ik->add_option("--gradient", ik.gradient,
                     "dO/du path (gradient-descent and lbfgs): fd-objective, fd-pieces, analytic-dOdx, solve-dxdu, "
                     "analytic or adjoint; default: the scene's");
  CLI::Option* ik_max_iterations =
      cmd_ik->add_option("--max-iterations", ik.max_iterations, "iteration limit (> 0); default: the scene's");
  CLI::Option* ik_tolerance = cmd_ik->add_option(
      "--tolerance", ik.tolerance, "targets reached when O_targets < T (> 0, length^2); default: the scene's");
  CLI::Option* ik_control = cmd_ik->add_option("--control", ik.control, "start controls; " + std::string(control_help));
  cmd_ik->add_option("-o,--output", ik.output,
                     "write the result JSON here (.json): control, positions, objective, converged, reachable, "
                     "history, rigid_fit, ..., and the scene with the targets used (softmanip render reads it); "
                     "or the equilibrium at the solution as VTK (.vtu)");
  cmd_ik->add_option("--fields", ik.fields, fields_help);
  cmd_ik->add_option("--png", ik.png, "draw the final equilibrium with features and targets here (.png, .svg or .pdf)");
  add_picture_options(cmd_ik, picture);
  cmd_ik->add_option("--plot", ik.plot, "plot the objective per iteration here (.png, .svg or .pdf, log scale)");
  cmd_ik->add_flag("--no-continuation", ik.no_continuation,
                   "with a regularizer: one solve of O + R at the given weight (no reduced-weight stages and no "
                   "final stage at weight 0; the targets are then fitted, not reached)");
  cmd_ik->add_option("--max-stretch", ik.max_stretch,
                     "warn (stderr, and max_stretch in the JSON) when a triangle's largest principal stretch "
                     "exceeds S (> 1)")
      ->capture_default_str();

  // check-gradient -------------------------------------------------------------------------------
  CheckGradientOptions check_gradient;
  CLI::App* cmd_check_gradient = app.add_subcommand(
      "check-gradient",
      "Compare every dO/du path (fd-pieces, analytic-dOdx, solve-dxdu, analytic, adjoint) with central "
      "differences of the objective (fd-objective) at the static equilibrium under the given controls. "
      "Exits with status 1 when a path's relative error exceeds the tolerance.");
  cmd_check_gradient->footer(exit_status_help);
  cmd_check_gradient->add_option("scene", check_gradient.scene, scene_help)->required();
  CLI::Option* cg_control = cmd_check_gradient->add_option("--control", check_gradient.control, control_help);
  CLI::Option* cg_targets = nullptr;
  CLI::Option* cg_regularize = nullptr;
  add_goal_options(cmd_check_gradient, check_gradient.goal, cg_targets, cg_regularize);
  cmd_check_gradient->add_flag("--json", check_gradient.json,
                               "print JSON instead of a table: {\"fd\": [...], \"paths\": {\"adjoint\": [...], ...}, "
                               "\"errors\": {\"adjoint\": relative error, ...}, \"passed\", \"tolerance\", ...}");
  cmd_check_gradient
      ->add_option("--tolerance", check_gradient.tolerance,
                   "allowed relative error |g - g_fd| / |g_fd| of every path")
      ->capture_default_str();

  // --quiet on every subcommand ------------------------------------------------------------------
  bool quiet_flag = false, no_memory_check = false;
  for (CLI::App* cmd : {cmd_statics, cmd_simulate, cmd_check, cmd_render, cmd_mesh, cmd_ik, cmd_check_gradient})
    cmd->add_flag("-q,--quiet", quiet_flag,
                  "no notes and no progress lines on stderr (progress shows only on a terminal, after about a "
                  "second); warnings and errors still print");
  for (CLI::App* cmd : {cmd_statics, cmd_simulate, cmd_ik, cmd_check_gradient})
    cmd->add_flag("--no-memory-check", no_memory_check,
                  "solve even when the memory estimate (mesh, model, Hessian, factor; within about 10% of the "
                  "measured peak) exceeds the available memory; running out of memory still exits with status 4");
  int threads = 0;
  for (CLI::App* cmd : {cmd_statics, cmd_simulate, cmd_check, cmd_render, cmd_mesh, cmd_ik, cmd_check_gradient})
    add_threads_option(cmd, threads);

  // parse ----------------------------------------------------------------------------------------
  const std::vector<std::string> args = normalize_arguments(argc, argv);
  std::vector<const char*> arg_pointers;
  for (const std::string& a : args) arg_pointers.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(arg_pointers.size()), arg_pointers.data());
  } catch (const CLI::Success& e) {
    return app.exit(e); // --help: prints the help of the selected subcommand, status 0
  } catch (const CLI::ParseError& e) {
    const bool unknown_command = app.get_subcommands().empty() && args.size() > 1 && !args[1].empty() &&
                                 args[1][0] != '-';
    std::vector<std::string> commands;
    const CLI::App& all = app;
    for (const CLI::App* sub : all.get_subcommands(std::function<bool(const CLI::App*)>()))
      commands.push_back(sub->get_name());
    const std::string suggestion = unknown_command ? softmanip::closest_name(args[1], commands) : "";
    const std::string option_hint =
        app.get_subcommands().empty() ? "" : option_suggestion(app.get_subcommands().front(), args);
    if (unknown_command && !suggestion.empty())
      print_error("command line: unknown subcommand \"" + excerpt(args[1]) + "\"; did you mean '" + suggestion + "'?");
    else if (unknown_command)
      print_error("command line: unknown subcommand \"" + excerpt(args[1]) +
                  "\" (expected statics, simulate, check-derivatives, render, mesh, ik or "
                  "check-gradient)");
    else if (!option_hint.empty())
      print_error("command line: " + option_hint);
    else
      print_error(e.what(), "command line: ");
    std::cerr << "Run with --help for more information." << std::endl;
    return exit_bad_input;
  }

  // run ------------------------------------------------------------------------------------------
  set_quiet(quiet_flag);
  set_memory_check(!no_memory_check);
  try {
    if (app.get_subcommands().front()->count("--threads") > 0) softmanip::check_thread_count("--threads", threads);
    // The run's parallel work (the library's TBB loops) happens inside an arena of this many
    // threads: a setting of this process, not of the library. Results do not depend on it.
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    return arena.execute([&]() -> int {
      set_picture_options(picture); // checks --range before any work
      if (cmd_statics->parsed()) {
        statics.control_given = statics_control->count() > 0;
        statics.load_steps_given = statics_load_steps->count() > 0;
        return run_statics(statics);
      }
      if (cmd_simulate->parsed()) {
        simulate.control_given = simulate_control->count() > 0;
        simulate.timestep_given = simulate_timestep->count() > 0;
        return run_simulate(simulate);
      }
      if (cmd_check->parsed()) {
        check.control_given = check_control->count() > 0;
        return run_check_derivatives(check);
      }
      if (cmd_render->parsed()) return run_render(render);
      if (cmd_mesh->parsed()) return run_mesh(mesh);
      if (cmd_ik->parsed()) {
        ik.goal.targets_given = ik_targets->count() > 0;
        ik.goal.regularize_given = ik_regularize->count() > 0;
        ik.control_given = ik_control->count() > 0;
        ik.max_iterations_given = ik_max_iterations->count() > 0;
        ik.tolerance_given = ik_tolerance->count() > 0;
        return run_ik(ik);
      }
      if (cmd_check_gradient->parsed()) {
        check_gradient.goal.targets_given = cg_targets->count() > 0;
        check_gradient.goal.regularize_given = cg_regularize->count() > 0;
        check_gradient.control_given = cg_control->count() > 0;
        return run_check_gradient(check_gradient);
      }
      print_error("command line: no subcommand");
      return exit_bad_input;
    });
  } catch (const softmanip::InputError& e) {
    print_error(e.what());
    return exit_bad_input;
  } catch (const SolveError& e) {
    print_error(e.what());
    return exit_solve_failed;
  } catch (const std::bad_alloc& e) { // softmanip::OutOfMemoryError says how much was needed
    try {
      print_error(out_of_memory_text(e));
    } catch (...) { // no memory even for the message
      std::fputs("softmanip: error: out of memory\n", stderr);
    }
    return exit_out_of_memory;
  } catch (const std::exception& e) {
    print_error(e.what(), "internal error: ");
    return exit_internal_error;
  }
}

} // namespace
