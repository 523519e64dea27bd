#pragma once
/// @file energy/energy.hpp
/// The total potential E(x; u) = E_FEM(x) + E_pins(x; u) + E_ext(x) + E_act(x; u) [+ E_inertia(x)]
/// and its derivatives, assembled from per-element kernels (src/energy/, src/actuators/).
///
///   E_FEM     = Σ_t A_t Ψ(F_t),  F_t = Ds(x) Dm⁻¹, Ψ neo-Hookean (docs/model.md); +∞ if any J ≤ 0
///   E_pins    = Σ_j k/2 ‖x_{n_j} − p′_j‖²   (penalty pins; with exact pins x_{n_j} = p′_j instead)
///   E_ext     = −Σ_i f_i · x_i     (gravity m_i g and nodal loads)
///   E_act     = Σ_a E_a(x; u_a)    (cables T·L(x), cavities −p·s·A(x); actuator.hpp)
///   E_inertia = 1/(2h²) ‖x − x̂‖²_M (implicit Euler, x̂ = x_{k−1} + h v_{k−1})

#include "softmanip/core/model.hpp"

#include <Eigen/Core>
#include <cmath>
#include <Eigen/SparseCore>
#include <memory>
#include <string>

namespace softmanip {

/// Bit flags selecting energy terms (for per-term derivative checks and plots).
enum EnergyTerm : unsigned {
  term_elastic = 1u << 0,
  term_pins = 1u << 1,
  term_external = 1u << 2,
  term_inertia = 1u << 3,
  term_actuators = 1u << 4,
  term_all = 0x1Fu,
};
const char* term_name(EnergyTerm t);

/// Inertia of one implicit-Euler step.
struct Inertia {
  Eigen::VectorXd predicted; ///< x̂ = x_{k−1} + h v_{k−1}, length 2N
  double timestep = 0.01;    ///< h > 0
};

/// What ∇E(x) is compared with when deciding that x is an equilibrium (docs/model.md §7, "When
/// Newton stops"). Forces are in energy / length.
struct ForceScale {
  /// The forces acting at x, ‖f_ext‖ + ‖M(x − x̂)/h²‖ + ‖f_pins‖ + ‖∇E_act(x; u)‖ (2-norms over
  /// the dofs): the external loads, the inertial force, the pin reactions (k (x − p′) of the
  /// springs; with exact pins the elastic, external and actuator forces on the pinned dofs, which
  /// the constraints balance) and the actuators' forces. The equilibrium balances these, so a
  /// residual that is small against them is small against every force that shapes x, whatever
  /// the moduli: a stiff body under a small load is solved to that load, not to its stiffness.
  double loads = 0.0;
  /// Per dof, φ_i = 4 ε_mach k_i (|x_i| + ℓ): how precisely ∂E/∂x_i can be evaluated at x at all.
  /// A coordinate is stored to ε_mach |x_i|, and the stiffness of its dof, k_i = (2μ + λ)
  /// Σ_{t∋i} A_t |∇N_i^t|² + k_pin + m_i/h² (μ, λ the material's small-strain Lamé constants),
  /// turns that into a force; ℓ (the mean element size) covers the stresses' own rounding,
  /// ε_mach (2μ + λ) per unit strain; 4 covers the sum over a node's elements. Per dof, because
  /// stiffnesses can differ by many decades (k = 10⁹ pins on a μ = 1 body): the pins' floor must
  /// not excuse the soft body's residual. Exact pins: 0 on the pinned dofs (their residual is 0).
  Eigen::VectorXd roundoff;
  /// ℓ ‖k‖₂: the force that a strain of one element size exerts, the moduli and every stiffness
  /// included (a floor for relative derivative checks at states where the loads vanish).
  double stiffness = 0.0;
  /// (2μ + λ) Σ_t A_t + ‖f_ext‖ ‖x‖: the size of the terms E(x) is summed from, whatever E itself
  /// (elastic terms such as μ/2 ‖F‖² cancel to nearly 0 at small strain). E's rounding error is
  /// a few ε_mach times this, which can exceed |E| by many decades on a stiff body.
  double energy = 0.0;

  /// ‖(|g_i| − φ_i)₊‖₂: the part of the residual g above round-off. Newton has converged when
  /// this is ≤ tolerance · loads.
  double residual(const Eigen::VectorXd& g) const {
    double r2 = 0.0;
    for (Eigen::Index i = 0; i < g.size(); ++i) {
      const double e = std::abs(g[i]) - roundoff[i];
      if (e > 0.0) r2 += e * e;
    }
    return std::sqrt(r2);
  }
};

/// How the element loops run in parallel (src/energy/assembly.cpp): elements grouped by a greedy
/// coloring in which no two elements of a color share a node. Opaque outside assembly.cpp.
struct AssemblyPlan;

/// Meshes with at least this many triangles are assembled in parallel (TBB) by color; smaller ones
/// run the plain serial loop. Either way the result does not depend on the number of threads: every
/// Hessian slot and gradient entry is summed in the same order (color by color, at most one
/// element per color touching it) and energies are summed in fixed chunks in a fixed order.
constexpr int kParallelAssemblyTriangles = 1024;

/// E(x; u) for fixed controls u (and optional inertia). Holds references: the model, layout and
/// inertia must outlive it. const member functions may run concurrently.
class Energy {
public:
  /// u: the controls (length model.num_controls()); the pins follow pin_anchors(model, u) and
  /// the actuators read their slices of u.
  Energy(const Model& model, const HessianLayout& layout, const Eigen::VectorXd& u,
         const Inertia* inertia = nullptr, unsigned terms = term_all);

  /// E(x); +∞ when a triangle has J ≤ 0. With exact pins there is no pin term: x is taken to
  /// satisfy the constraints (place_pinned puts it there).
  double value(const Eigen::VectorXd& x) const;
  /// ∇E(x) into g (resized). Undefined (not called by the solvers) where value is +∞. With exact
  /// pins the pinned dofs' components are 0: the gradient on the constraint set x_p = p′.
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const;
  /// ∇²E(x) written into the values of H, which must carry the layout's pattern (lower triangle).
  /// project_psd: project each element's d²Ψ/dF² onto the PSD cone first. With exact pins the
  /// pinned dofs are decoupled: their rows and columns are zero but for μ on the diagonal, so a
  /// Newton step never moves them and the free block is the Hessian restricted to the free dofs.
  void hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>& H, bool project_psd = false) const;

  /// ∂(∇E)/∂u at x, a dense 2N × m matrix, for the selected terms that depend on u: penalty pins
  /// (−k ∂p′/∂u on the pinned nodes' rows) and the energy actuators (their elements' mixed
  /// derivatives). With exact pins the pinned rows are 0, as in the gradient. (The force Jacobian
  /// of the sensitivities, ik.hpp, is −this plus, with exact pins, the lifting of the anchors.)
  Eigen::MatrixXd gradient_control_jacobian(const Eigen::VectorXd& x) const;

  /// Whether the pins are exact constraints (the model's pin_mode, with the pin term selected).
  bool exact_pins() const;
  /// The same energy with the pins as springs of the model's pin_stiffness whatever its pin_mode
  /// (how Newton approaches exact pins that one jump cannot reach, newton.hpp).
  Energy with_penalty_pins() const;
  /// Sets the pinned dofs of x to the anchors (x_p = p′); other dofs unchanged.
  void place_pinned(Eigen::VectorXd& x) const;

  const Model& model() const { return model_; }
  const HessianLayout& layout() const { return layout_; }
  const Eigen::VectorXd& anchors() const { return anchors_; }
  const Eigen::VectorXd& control() const { return u_; }
  unsigned terms() const { return terms_; }
  const Inertia* inertia() const { return inertia_; }
  /// The same energy restricted to the terms in `terms` (for per-term checks).
  Energy restricted(unsigned terms) const;
  /// The scales a convergence test compares ‖∇E(x)‖₂ with (ForceScale; docs/model.md §7).
  ForceScale force_scale(const Eigen::VectorXd& x) const;

private:
  const Model& model_;
  const HessianLayout& layout_;
  Eigen::VectorXd u_;
  Eigen::VectorXd anchors_;
  const Inertia* inertia_;
  unsigned terms_;
  bool penalty_pins_ = false; ///< springs even if the model's pins are exact (with_penalty_pins)
  std::shared_ptr<const AssemblyPlan> plan_; ///< null for small meshes (serial loops)
};

/// E_FEM(x) = Σ_t A_t Ψ(F_t) alone; +∞ when a triangle has J ≤ 0. Summed in fixed chunks (in
/// parallel for large meshes), so the value does not depend on the number of threads.
double elastic_energy(const Model& model, const Eigen::VectorXd& x);
/// g += scale · ∇E_FEM(x). Precondition: no triangle inverted.
void add_elastic_gradient(const Model& model, const Eigen::VectorXd& x, double scale, Eigen::VectorXd& g);

/// Ψ(F_t) per triangle at x (for coloring); +∞ for inverted triangles.
Eigen::VectorXd energy_densities(const Model& model, const Eigen::VectorXd& x);

} // namespace softmanip
