#pragma once
/// @file actuator.hpp
/// Actuators that act through an energy E_a(x; u_a): cables and pressure cavities today
/// (src/actuators/). Each is a list of small elements over a few nodes (its stencil), and gives per
/// element the value, the gradient, the Hessian in x and the mixed derivative ∂(∇ₓE_e)/∂u_a; one
/// generic assembly (src/energy/assembly.cpp) scatters them, and the sensitivities (src/ik/) use
/// the mixed derivative for ∂F/∂u = −∂(∇E)/∂u. Rigid handles act through the pins instead
/// (model.hpp: pin anchors p′(u)).
///
/// A new actuator kind is a new file implementing this interface, its plain data in the Scene and
/// one line in make_actuators (src/actuators/registry.cpp).

#include "softmanip/controls.hpp"

#include <Eigen/Core>
#include <memory>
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
  /// "cable", "cavity", …
  virtual const char* kind() const = 0;
  /// The controls it owns, in its own order (ControlLayout::actuators maps them into u).
  virtual std::vector<ControlSpec> controls() const = 0;
  virtual int num_elements() const = 0;
  /// Element e's stencil: node indices (a node may appear twice).
  virtual const std::vector<int>& element_nodes(int e) const = 0;
  /// Evaluates element e at stencil positions q (length 2s) and local controls ua.
  virtual void evaluate(int e, const Eigen::VectorXd& q, const Eigen::VectorXd& ua, ElementEval& out,
                        bool want_gradient, bool want_hessian, bool want_control_jacobian) const = 0;
  /// For pictures: the actuator's polyline at x (world coordinates) and whether it is closed.
  virtual std::vector<Eigen::Vector2d> polyline(const Eigen::VectorXd& x) const = 0;
  virtual bool closed() const = 0;
};

/// The signed shoelace area ½ Σ_k x_k × x_{k+1} of a cavity's loop at x.
double cavity_area(const Cavity& cavity, const Eigen::VectorXd& x);

/// The energy actuators of a scene (cables, then cavities), in the order of ControlLayout::actuators.
std::vector<std::shared_ptr<const Actuator>> make_actuators(const Scene& scene);

} // namespace softmanip
