#pragma once
/// @file core/validate.hpp
/// The checks of a solve's arguments that do not come from a scene file: a time step, controls,
/// targets, an initial state, keyframes, thread and iteration counts. Every front end (the CLI,
/// the Python module) calls these same functions, so an argument is refused with the same words
/// wherever it is given; the caller names the argument as its user spelled it ("--timestep" on the
/// command line, "timestep" in Python), and the error carries that name.
///
/// Each check throws ArgumentError (an InputError: exit status 2 in the CLI, ValueError in Python;
/// a scale check's error names the scene key instead when that key is the outlier, "/density")
/// before anything is solved, so that a bad argument is named instead of surfacing later as an
/// "inverted triangle", an infinite objective or a blamed neighbour.

#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace softmanip {

/// A bad argument. `argument` is the name the caller gave it ("--timestep", "timestep"), `problem`
/// what is wrong; what() is "<argument>: <problem>", as every InputError.
struct ArgumentError : InputError {
  ArgumentError(const std::string& argument, const std::string& problem)
      : InputError(argument, problem), argument(argument), problem(problem) {}
  std::string argument, problem;
};

/// The most threads a thread-count argument may ask for (the CLI's --threads, Python's
/// set_blas_threads): far above any machine's cores, and below counts whose stacks alone would
/// exhaust memory.
constexpr int kMaxThreads = 1024;

/// value > 0 and finite: "must be a positive finite number, got <value>" (tolerances, steps).
void check_positive_finite(const std::string& argument, double value);
/// value ≥ 1: "must be positive, got <value>" (iteration counts).
void check_positive_count(const std::string& argument, long long value);
/// 1 ≤ threads ≤ kMaxThreads: "must be between 1 and 1024, got <threads>".
void check_thread_count(const std::string& argument, long long threads);
/// A regularizer weight w: finite and ≥ 0 ("the weight must be non-negative, got <w>").
void check_regularizer_weight(const std::string& argument, double w);

/// A time step h for `scene`'s dynamics: positive and finite, and h² and the inertia scale
/// ρ·A·D²/h² within 1e±150 (check_timestep_scales).
void check_timestep(const Scene& scene, double h, const std::string& argument);

/// "u = [handle 0 x, …]", or "3 per handle" for a scene of free handles only: what a control of
/// `scene` holds, for messages about its length.
std::string control_length_text(const Scene& scene);

/// A control u of `scene`: scene.num_controls() entries ("expected 3 values (…), got 2"), each
/// finite ("value 2 is not finite"), within its bounds ("value 1 (handle 0 x = 5) lies outside its
/// range [-1, 1]"), and of a scale the mesh resolves (check_control_scales).
void check_control(const Scene& scene, const Eigen::VectorXd& u, const std::string& argument);

/// Targets, 2 numbers per feature of `scene` stacked (x₁, y₁, x₂, …): the count ("expected 4
/// values (2 per feature), got 2"), finite, and |t| ≤ 1e150 in each coordinate, so that the
/// objective ½Σ|s_f − t_f|² and its gradient are doubles (target 1e300 would make O = +∞).
void check_targets(const Scene& scene, const Eigen::VectorXd& targets, const std::string& argument);

/// A state vector (positions, or velocities) of 2·num_nodes stacked numbers, every one finite
/// ("value 7 (node 3 x) is not finite").
void check_state(const Eigen::VectorXd& x, int num_nodes, const std::string& argument);

/// Initial velocities v of `scene`'s nodes: finite (check_state), and the kinetic energy scale
/// ρ·A·max|v|² within 1e150, like every energy of the scene.
void check_velocities(const Scene& scene, const Eigen::VectorXd& v, const std::string& argument);

/// The time of keyframe k given after keyframe k−1 at `previous` (none for k = 0): finite ("the
/// time is not finite") and strictly later ("times must increase: 1 follows 1 (keyframe 0)").
void check_keyframe_time(const std::string& argument, double time, int k, const double* previous);

/// Keyframes given as arrays (Python's simulate): times[k] by check_keyframe_time at
/// "<times_argument>[k]", controls[k] by check_control at "<controls_argument>[k]".
void check_keyframes(const Scene& scene, const std::vector<ControlKeyframe>& keyframes,
                     const std::string& times_argument, const std::string& controls_argument);

} // namespace softmanip
