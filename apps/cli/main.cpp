// softmanip: the command-line front end of the softmanip library.
//
//   softmanip statics SCENE [--control u1,u2,…] [--output result.json] [--png picture.png]
//   softmanip simulate SCENE --steps N [--timestep h] [--control …] [--output frames.json] [--png last.png]
//   softmanip check-derivatives SCENE [--control …] [--json]
//   softmanip render SCENE|RESULT --output picture.png|.svg
//
// Exit statuses: 0 success; 1 a check failed; 2 bad input (scene errors, bad options, command-line
// parse errors, unsupported output extension, unwritable output path); 3 a solve failed;
// 4 internal error. On 2, 3 and 4 nothing is written (see cli.hpp).

#include "cli.hpp"

#include "softmanip/derivative_check.hpp"

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

namespace {

using namespace softmanip::cli;

constexpr const char* scene_help = "scene JSON file, or the word \"default\" for the built-in 1 x 0.1 bar";
constexpr const char* control_help =
    "handle controls u = t1x,t1y,...,tHx,tHy,theta1,...,thetaH: 3 comma-separated numbers per handle "
    "(translations, then angles in radians); default: the scene's control. Write --control=-0.1,0,... "
    "or --control -0.1,0,...";

void print_error(const std::string& what) { std::cerr << "softmanip: error: " << what << std::endl; }

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"softmanip: statics, dynamics and derivative checks of a soft 2D neo-Hookean bar glued to "
               "rigid handles.",
               "softmanip"};
  app.footer(exit_status_help);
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
                          "write the result JSON here (.json): positions, control, energy, converged, "
                          "iterations, gradient_norm, force_scale, message and the scene");
  cmd_statics->add_option("--png", statics.png, "draw the equilibrium here (.png or .svg)");

  // simulate -------------------------------------------------------------------------------------
  SimulateOptions simulate;
  CLI::App* cmd_simulate = app.add_subcommand(
      "simulate", "Run N implicit-Euler steps from rest (zero velocity) under constant controls, print a "
                  "summary, and optionally write every frame as JSON and the last frame as a picture. A "
                  "progress bar is shown on stderr when it is a terminal.");
  cmd_simulate->footer(exit_status_help);
  cmd_simulate->add_option("scene", simulate.scene, scene_help)->required();
  cmd_simulate->add_option("-n,--steps", simulate.steps, "number of time steps (>= 1)")->required();
  CLI::Option* simulate_timestep =
      cmd_simulate->add_option("--timestep", simulate.timestep, "step length h > 0; default: the scene's timestep");
  CLI::Option* simulate_control = cmd_simulate->add_option("--control", simulate.control, control_help);
  cmd_simulate->add_option("-o,--output", simulate.output,
                           "write the frames JSON here (.json): timestep, frames [{time, positions}] with "
                           "frame 0 the initial state, control and the scene");
  cmd_simulate->add_option("--png", simulate.png, "draw the last frame here (.png or .svg)");

  // check-derivatives ----------------------------------------------------------------------------
  CheckDerivativesOptions check;
  check.step = softmanip::DerivativeCheckSettings{}.step;
  check.tolerance = softmanip::DerivativeCheckSettings{}.tolerance;
  CLI::App* cmd_check = app.add_subcommand(
      "check-derivatives",
      "Compare the energy's gradient and Hessian with central finite differences, per term (elastic, pins, "
      "external) and in total, at the rest state and at a randomly perturbed state (fixed seed, amplitude 1% "
      "of the bar's size). Exits with status 1 when a check fails.");
  cmd_check->footer(exit_status_help);
  cmd_check->add_option("scene", check.scene, scene_help)->required();
  CLI::Option* check_control = cmd_check->add_option("--control", check.control, control_help);
  cmd_check->add_flag("--json", check.json,
                      "print JSON instead of a table: {\"states\": [{\"name\", \"checks\": [{\"term\", "
                      "\"gradient_abs_error\", ..., \"passed\"}], \"passed\"}], \"passed\"}");
  cmd_check->add_option("--step", check.step, "finite-difference step epsilon (central differences at x +- epsilon e_i)")
      ->capture_default_str();
  cmd_check->add_option("--tolerance", check.tolerance, "allowed relative error")->capture_default_str();
  cmd_check->add_option("--seed", check.seed, "seed of the random perturbation")->capture_default_str();

  // render ---------------------------------------------------------------------------------------
  RenderCommandOptions render;
  CLI::App* cmd_render = app.add_subcommand(
      "render", "Draw a scene at rest (under the scene's control), a result JSON written by `statics`, or "
                "the last frame of a frames JSON written by `simulate`, as PNG or SVG.");
  cmd_render->footer(exit_status_help);
  cmd_render->add_option("input", render.input,
                         "scene JSON file, \"default\", or a result / frames JSON from statics / simulate")
      ->required();
  cmd_render->add_option("-o,--output", render.output, "picture to write (.png or .svg)")->required();
  cmd_render->add_option("--width", render.width, "width in pixels (PNG) or points (SVG)")->capture_default_str();
  cmd_render->add_option("--height", render.height, "height in pixels (PNG) or points (SVG)")
      ->capture_default_str();
  cmd_render->add_option("--title", render.title, "title drawn at the top left");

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
    if (unknown_command)
      print_error("command line: unknown subcommand \"" + args[1] +
                  "\" (expected statics, simulate, check-derivatives or render)");
    else
      print_error(std::string("command line: ") + e.what());
    std::cerr << "Run with --help for more information." << std::endl;
    return exit_bad_input;
  }

  // run ------------------------------------------------------------------------------------------
  try {
    if (cmd_statics->parsed()) {
      statics.control_given = statics_control->count() > 0;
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
  } catch (const softmanip::InputError& e) {
    print_error(e.what());
    return exit_bad_input;
  } catch (const SolveError& e) {
    print_error(e.what());
    return exit_solve_failed;
  } catch (const std::exception& e) {
    print_error(std::string("internal error: ") + e.what());
    return exit_internal_error;
  }
  print_error("command line: no subcommand");
  return exit_bad_input;
}
