#pragma once
/// @file actuators/actuator.hpp
/// Actuators that act through an energy E_a(x; u_a): cables, pressure cavities and point forces
/// (src/actuators/). Each is a list of small elements over a few nodes (its stencil), and gives per
/// element the value, the gradient, the Hessian in x and the mixed derivative ∂(∇ₓE_e)/∂u_a; one
/// generic assembly (src/energy/assembly.cpp) scatters them, and the sensitivities (src/ik/) use
/// the mixed derivative for ∂F/∂u = −∂(∇E)/∂u. Rigid handles act through the pins instead
/// (model.hpp: pin anchors p′(u)).
///
/// Every actuator kind is one entry of a table (ActuatorKind, actuator_kinds()): its JSON key,
/// parser, validation, writer, controls, energy term, draw style and output measures. The scene
/// (Scene::actuators), the control layout, the CLI, Python, the viewer and the pictures all read
/// the table; none of them names a kind. Adding a kind: a file src/actuators/<kind>.cpp defining
/// its plain data and its ActuatorKind, and one line in the table (src/actuators/registry.cpp);
/// docs/extending.md walks through the force actuator.

#include "softmanip/actuators/controls.hpp"

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace softmanip {

struct Scene;
struct Cavity;

/// What an element evaluation fills (requested by the `want_*` flags of evaluate).
struct ElementEval {
  double value = 0.0;
  Eigen::VectorXd gradient;         ///< ∂E_e/∂q, length 2s (q: the stencil's node positions, stacked)
  Eigen::MatrixXd hessian;          ///< ∂²E_e/∂q², 2s × 2s, symmetric
  Eigen::MatrixXd control_jacobian; ///< ∂(∂E_e/∂q)/∂u_a, 2s × m_a
};

class Actuator {
public:
  virtual ~Actuator() = default;
  /// Its entry of the kind table.
  virtual const ActuatorKind& kind_info() const = 0;
  /// "cable", "cavity", … (kind_info().name)
  const char* kind() const;
  /// The controls it owns, in its own order (ControlLayout::actuators maps them into u).
  virtual std::vector<ControlSpec> controls() const = 0;
  virtual int num_elements() const = 0;
  /// Element e's stencil: node indices (a node may appear twice).
  virtual const std::vector<int>& element_nodes(int e) const = 0;
  /// Evaluates element e at stencil positions q (length 2s) and local controls ua.
  virtual void evaluate(int e, const Eigen::VectorXd& q, const Eigen::VectorXd& ua, ElementEval& out,
                        bool want_gradient, bool want_hessian, bool want_control_jacobian) const = 0;
  /// For pictures: the actuator's polyline at x (world coordinates); drawn closed when its kind's
  /// style says so.
  virtual std::vector<Eigen::Vector2d> polyline(const Eigen::VectorXd& x) const = 0;
  bool closed() const;
};

/// How front ends draw a kind: the pictures (render.hpp), the viewer and Python's plot.
struct ActuatorDrawStyle {
  const char* label;  ///< the symbol of its control in tags and the legend: "T" (tag "T = 2.5")
  bool closed;        ///< a closed loop (filled translucent, tag at its centroid) or an open polyline
                      ///< (stroke widening with the control, tag above its middle)
  double color[3];    ///< RGB in [0, 1]
};

/// A scalar of an actuator at a configuration x, for output (VTU field data, JSON results).
struct ActuatorMeasure {
  const char* name;   ///< "length", "area", …
  const char* unit;   ///< "length", "length^2", …
  double (*value)(const ActuatorSpec& spec, const Eigen::VectorXd& x);
};

/// What a kind's control multiplies in its work, for check_control_scales: the control times the
/// body's extent max(M, D) or its total rest area A must stay below 10¹⁵⁰.
enum class ControlWorkScale { extent, area };

/// One entry of the actuator kind table.
struct ActuatorKind {
  const char* name;        ///< "cable": the kind's name (controls "cable 0 tension", Python's .kind)
  const char* json_key;    ///< "cables": the scene's key holding a list of entries (also the plural)
  const char* description; ///< one line, for docs and messages
  const char* control_word; ///< what its (first) control is: "tension", "pressure", "force"
  /// One entry of the scene's list at JSON path `path` ("/cables/0"), read against the scene's
  /// mesh and groups (already parsed); throws InputError naming the JSON path of any problem.
  ActuatorSpec (*parse)(const nlohmann::json& entry, const std::string& path, const Scene& scene);
  /// The invariants parse guarantees, for specs built in code: throws InputError at `path` + key.
  void (*validate)(const ActuatorSpec& spec, const Scene& scene, const std::string& path);
  /// The entry as parse reads it back into an equal spec (explicit nodes and weights).
  nlohmann::ordered_json (*write)(const ActuatorSpec& spec);
  /// Its controls, in its own order; `index` numbers the actuators of this kind ("cable 1 tension").
  std::vector<ControlSpec> (*controls)(const ActuatorSpec& spec, int index);
  /// The energy term (src/energy/assembly.cpp evaluates it); `index` as for controls.
  std::shared_ptr<const Actuator> (*make)(const ActuatorSpec& spec, int index, const Scene& scene);
  /// Scale check of its controls: "<work> overflows" with the control as `work_symbol`.
  const char* work_name;   ///< "the cable's work"
  const char* work_symbol; ///< "T"
  ControlWorkScale work_scale;
  ActuatorDrawStyle style;
  std::span<const ActuatorMeasure> measures;
  /// One entry valid on default_scene() (the 30 × 3 bar, 1 × 0.1 at (0, 0.45)), with a bounded
  /// control range: the conformance test (tests/actuators/test_actuator_conformance.cpp) runs
  /// every registered kind through it.
  const char* example_json;
  /// A control value inside the example's range at which the term does something (nonzero).
  double example_control;
};

/// The registered kinds, in the order of u and of scene_to_json (cables, cavities, forces).
std::span<const ActuatorKind* const> actuator_kinds();
/// The entry named `name` ("cable"), or nullptr.
const ActuatorKind* find_actuator_kind(const std::string& name);
/// Position of `kind` in actuator_kinds().
int actuator_kind_index(const ActuatorKind& kind);

/// The signed shoelace area ½ Σ_k x_k × x_{k+1} of a cavity's loop at x.
double cavity_area(const Cavity& cavity, const Eigen::VectorXd& x);

/// The energy actuators of a scene, in the order of Scene::actuators (= ControlLayout::actuators).
std::vector<std::shared_ptr<const Actuator>> make_actuators(const Scene& scene);

} // namespace softmanip
