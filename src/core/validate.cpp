// The argument checks every front end shares (validate.hpp): one wording per problem, whichever
// front end the argument came through.

#include "softmanip/core/validate.hpp"

#include <cmath>
#include <sstream>

namespace softmanip {

namespace {

std::string text(double v) {
  std::ostringstream s;
  s << v; // 6 significant digits, as the CLI's format_number
  return s.str();
}

/// |v| ≤ 10^kScaleLimitExponent, as every scale check_scene_scales keeps.
const double kHigh = std::pow(10.0, kScaleLimitExponent);

/// Runs a scene-scale check (scene.hpp), its InputError rethrown as an ArgumentError at the same
/// place: the argument, or the scene key that is the outlier of a product ("/density").
template <class Check>
void as_argument_error(const Check& check) {
  try {
    check();
  } catch (const ArgumentError&) {
    throw;
  } catch (const InputError& e) {
    const std::string what = e.what(), prefix = e.path + ": ";
    throw ArgumentError(e.path, what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
  }
}

double total_rest_area(const Mesh& mesh) {
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector2d a = node(mesh.rest, t[0]), b = node(mesh.rest, t[1]), c = node(mesh.rest, t[2]);
    area += 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  }
  return area;
}

} // namespace

void check_positive_finite(const std::string& argument, double value) {
  if (!(std::isfinite(value) && value > 0.0))
    throw ArgumentError(argument, "must be a positive finite number, got " + text(value));
}

void check_positive_count(const std::string& argument, long long value) {
  if (value < 1) throw ArgumentError(argument, "must be positive, got " + std::to_string(value));
}

void check_thread_count(const std::string& argument, long long threads) {
  if (threads < 1 || threads > kMaxThreads)
    throw ArgumentError(argument, "must be between 1 and " + std::to_string(kMaxThreads) + ", got " +
                                      std::to_string(threads));
}

void check_regularizer_weight(const std::string& argument, double w) {
  if (!std::isfinite(w)) throw ArgumentError(argument, "the weight must be finite, got " + text(w));
  if (w < 0.0) throw ArgumentError(argument, "the weight must be non-negative, got " + text(w));
}

void check_timestep(const Scene& scene, double h, const std::string& argument) {
  check_positive_finite(argument, h);
  as_argument_error([&] { check_timestep_scales(scene, h, argument); }); // h² must not underflow, m/h² not overflow
}

std::string control_length_text(const Scene& scene) {
  if (scene.actuators.empty()) {
    bool any_fixed = false;
    for (const Handle& h : scene.handles) any_fixed = any_fixed || h.fixed;
    if (!any_fixed) return "3 per handle";
  }
  return make_control_layout(scene).names_text();
}

void check_control(const Scene& scene, const Eigen::VectorXd& u, const std::string& argument) {
  const ControlLayout layout = make_control_layout(scene);
  const int expected = layout.size();
  if (u.size() != expected)
    throw ArgumentError(argument, "expected " + std::to_string(expected) + " values (" + control_length_text(scene) +
                                      "), got " + std::to_string(u.size()));
  for (int k = 0; k < layout.size(); ++k) {
    if (!std::isfinite(u[k])) throw ArgumentError(argument, "value " + std::to_string(k + 1) + " is not finite");
    if (u[k] < layout.lower[k] || u[k] > layout.upper[k])
      throw ArgumentError(argument, "value " + std::to_string(k + 1) + " (" + layout.specs[k].name + " = " +
                                        text(u[k]) + ") lies outside its range [" + text(layout.lower[k]) + ", " +
                                        text(layout.upper[k]) + "]");
  }
  // A translation beyond what the mesh's coordinates resolve, a tension or pressure whose work overflows.
  as_argument_error([&] { check_control_scales(scene, u, argument); });
}

void check_targets(const Scene& scene, const Eigen::VectorXd& targets, const std::string& argument) {
  const std::size_t expected = 2 * scene.features.size();
  if (static_cast<std::size_t>(targets.size()) != expected)
    throw ArgumentError(argument, "expected " + std::to_string(expected) + " values (2 per feature), got " +
                                      std::to_string(targets.size()));
  for (Eigen::Index k = 0; k < targets.size(); ++k) {
    const std::string which = "target " + std::to_string(k / 2 + 1) + (k % 2 ? " y" : " x");
    if (!std::isfinite(targets[k])) throw ArgumentError(argument, which + " is not finite");
    if (std::abs(targets[k]) > kHigh)
      throw ArgumentError(argument, which + " = " + text(targets[k]) +
                                        " lies beyond 1e+150: the objective 1/2 |s - t|^2 would overflow; "
                                        "softmanip keeps coordinates within 1e±150 so that their squares are doubles");
  }
}

void check_state(const Eigen::VectorXd& x, int num_nodes, const std::string& argument) {
  if (x.size() != 2 * static_cast<Eigen::Index>(num_nodes))
    throw ArgumentError(argument, "expected " + std::to_string(2 * static_cast<long long>(num_nodes)) +
                                      " values (2 per node), got " + std::to_string(x.size()));
  for (Eigen::Index k = 0; k < x.size(); ++k)
    if (!std::isfinite(x[k]))
      throw ArgumentError(argument, "value " + std::to_string(k + 1) + " (node " + std::to_string(k / 2) +
                                        (k % 2 ? " y" : " x") + ") is not finite");
}

void check_velocities(const Scene& scene, const Eigen::VectorXd& v, const std::string& argument) {
  check_state(v, scene.mesh.num_nodes(), argument);
  const double speed = v.size() ? v.cwiseAbs().maxCoeff() : 0.0;
  const double mass = scene.density * total_rest_area(scene.mesh);
  if (speed > 0.0 && mass > 0.0 &&
      std::log10(mass) + 2.0 * std::log10(speed) > kScaleLimitExponent)
    throw ArgumentError(argument, "the kinetic energy scale ρ·A·|v|² = " + text(mass) + " · " + text(speed) +
                                      "² is above 1e+150 (max |v| = " + text(speed) +
                                      "); softmanip keeps energies within 1e±150 so that their squares are doubles");
}

void check_keyframe_time(const std::string& argument, double time, int k, const double* previous) {
  if (!std::isfinite(time)) throw ArgumentError(argument, "the time is not finite");
  if (previous && !(time > *previous))
    throw ArgumentError(argument, "times must increase: " + text(time) + " follows " + text(*previous) +
                                      " (keyframe " + std::to_string(k - 1) + ")");
}

void check_keyframes(const Scene& scene, const std::vector<ControlKeyframe>& keyframes,
                     const std::string& times_argument, const std::string& controls_argument) {
  if (keyframes.empty()) throw ArgumentError(controls_argument, "expected at least one keyframe");
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    // Appended, not "[" + std::to_string(k): GCC 12 flags that insert with a false -Wrestrict.
    std::string index = "[";
    index += std::to_string(k);
    index += "]";
    check_keyframe_time(times_argument + index, keyframes[k].time, static_cast<int>(k),
                        k ? &keyframes[k - 1].time : nullptr);
    check_control(scene, keyframes[k].control, controls_argument + index);
  }
}

} // namespace softmanip
