#pragma once
/// @file actuators/controls.hpp
/// The control vector u and who owns which entry. Every actuator declares its controls (with a
/// name, a group and bounds); the layout orders them by group, then by actuator, then in the
/// actuator's own order:
///
///   u = [t of each movable handle (2 each), θ of each movable handle, then the energy actuators'
///        controls: kinds in the order of their table (cable tensions, cavity pressures, forces),
///        actuators of a kind in Scene::actuators order]
///
/// Scenes with only movable handles keep the course's u = [t_1 … t_H, θ_1 … θ_H]. Code outside
/// an actuator reads u through the layout (ControlLayout::handles, ::actuators), never by index
/// arithmetic of its own.

#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace softmanip {

/// What a control moves: a handle's translation or angle, or an energy actuator (whose kind says
/// which quantity, ActuatorKind::work_name).
enum class ControlGroup : int { translation = 0, angle = 1, actuator = 2 };

/// One control an actuator owns.
struct ControlSpec {
  ControlGroup group = ControlGroup::translation;
  std::string name;      ///< e.g. "handle 0 x", "cable 1 tension"
  std::string unit;      ///< "length", "rad", "force", "force/length"
  Range range;           ///< bounds honoured by every optimizer
};

/// Where the controls of each actuator sit in u, and their bounds.
struct ControlLayout {
  /// Index of a movable handle's t_x (t_y follows) and θ in u; −1 for a fixed handle.
  struct HandleSlots {
    int translation = -1;
    int angle = -1;
    bool movable() const { return translation >= 0; }
  };
  std::vector<HandleSlots> handles;  ///< per scene handle
  /// Per energy actuator (Model::actuators, in that order): the u index of each of its controls.
  std::vector<std::vector<int>> actuators;
  std::vector<ControlSpec> specs;    ///< per entry of u
  Eigen::VectorXd lower, upper;      ///< bounds per entry of u (±∞ when unbounded)

  int size() const { return static_cast<int>(specs.size()); }
  /// "u = [handle 0 x, …, cable 0 tension]": what u holds, for messages about its length.
  std::string names_text() const;
  bool bounded() const;              ///< any finite bound
  /// The nearest point of the box [lower, upper] (componentwise clamp).
  Eigen::VectorXd project(const Eigen::VectorXd& u) const;
  /// Entries of u at (within `tol` of) a bound: −1 lower, +1 upper, 0 free.
  std::vector<int> at_bound(const Eigen::VectorXd& u, double tol = 0.0) const;
};

/// The controls of a scene's handles and actuators; its size() is the length of u. Handles: t_x,
/// t_y (group translation) and θ (group angle) unless fixed; an energy actuator: the controls its
/// kind declares (ActuatorKind::controls: a cable its tension, a cavity its pressure, …).
ControlLayout make_control_layout(const Scene& scene);

/// The human name of entry k of u ("handle 1 angle", "cable 0 tension").
std::string control_name(const ControlLayout& layout, int k);

/// Controls prescribed at one time, for time-varying controls in dynamics.
struct ControlKeyframe {
  double time = 0.0;        ///< [time]
  Eigen::VectorXd control;  ///< u at that time (the layout's length, within its bounds)
};

/// Parses keyframes from JSON text: a non-empty array [{"time": t, "control": [u…]}, …] with
/// strictly increasing finite times and controls of the layout's length within its bounds.
/// Throws InputError at "<source>#<JSON pointer>" ("keys.json#/2/time: …"; just `source` for
/// malformed JSON or a document that is not an array).
std::vector<ControlKeyframe> parse_control_keyframes(const std::string& json_text, const ControlLayout& layout,
                                                     const std::string& source = "");

/// u(t) by linear interpolation between the keyframes around t; the first keyframe's control
/// before the first time and the last one's after the last time. `keyframes` must be non-empty and
/// sorted (as parse_control_keyframes returns them).
Eigen::VectorXd interpolate_keyframes(const std::vector<ControlKeyframe>& keyframes, double t);

} // namespace softmanip
