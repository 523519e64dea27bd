#pragma once
/// @file core/model.hpp
/// The Model is the precomputed, solver-ready form of a Scene: per-triangle rest data (Dm⁻¹, area),
/// lumped masses, the constant external force, and one pin per handle node. Built once per scene.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <memory>
#include <vector>

namespace softmanip {

class MaterialModel; // softmanip/energy/material.hpp

/// A zero-length spring from node `node` to its anchor p′ = c_h + t_h + R(θ_h) offset.
struct Pin {
  int node = 0;
  int handle = 0;
  Eigen::Vector2d offset = Eigen::Vector2d::Zero(); ///< X_node − c_h (rest space)
};

struct Model {
  int num_nodes = 0;
  Eigen::VectorXd rest;                        ///< X, length 2N
  std::vector<std::array<int, 3>> triangles;
  std::vector<Eigen::Matrix2d> Dm_inv;         ///< inverse rest edge matrix [X_b − X_a, X_c − X_a]⁻¹ per triangle
  std::vector<double> area;                    ///< rest area A_t per triangle
  Eigen::VectorXd mass;                        ///< lumped mass per node, m_i = Σ_{t∋i} ρ A_t / 3 (length N)
  /// Σ_{t∋i} A_t |∇N_i^t|² per node (N_i the linear shape function of node i on triangle t): times
  /// 2μ + λ, the stiffness of the node's dofs at rest, up to a factor ≤ 2 (ForceScale, energy.hpp).
  Eigen::VectorXd stiffness_weight;
  double element_size = 0.0;                   ///< ℓ = sqrt(Σ_t A_t / #triangles), the mean element size
  Eigen::VectorXd external_force;              ///< gravity m_i g plus loads, length 2N
  Material material;                           ///< the scene's "material": region 0
  std::shared_ptr<const MaterialModel> material_model; ///< the density of `material` (build_model)
  /// Regions 1 … R (the scene's "materials", in order) and their densities.
  std::vector<Material> region_materials;
  std::vector<std::shared_ptr<const MaterialModel>> region_models;
  /// Per triangle, its region (0: `material`; r ≥ 1: region_materials[r − 1]); the last scene
  /// region covering a triangle wins. Empty when the scene has no regions (every triangle in 0),
  /// so that the single-material case reads no table.
  std::vector<int> triangle_region;
  /// The region of triangle e (the VTU "region" cell field).
  int region(std::size_t e) const { return triangle_region.empty() ? 0 : triangle_region[e]; }
  /// The density of triangle e.
  const MaterialModel& triangle_material(std::size_t e) const {
    const int r = region(e);
    return r == 0 ? *material_model : *region_models[static_cast<std::size_t>(r - 1)];
  }
  int num_regions() const { return 1 + static_cast<int>(region_models.size()); }
  /// The density of region r (0: `material`).
  const MaterialModel& region_model(int r) const {
    return r == 0 ? *material_model : *region_models[static_cast<std::size_t>(r - 1)];
  }
  /// The scale of the elastic forces: the small-strain shear modulus of `material`
  /// (MaterialModel::stiffness_scale; μ for neo-Hookean and StVK).
  double stiffness_scale() const;
  double pin_stiffness = 0.0;
  PinMode pin_mode = PinMode::penalty; ///< exact: pinned nodes sit on their anchors (Dirichlet)
  std::vector<Pin> pins;
  std::vector<int> node_pin;                   ///< per node: index of its (first) pin, −1 if none
  std::vector<int> pin_triangles;              ///< triangles with at least one pinned node
  std::vector<Eigen::Vector2d> handle_centers; ///< c_h per handle
  std::vector<std::shared_ptr<const Actuator>> actuators; ///< energy actuators (cables, cavities, forces, …)
  /// The scene's actuator specs, one per entry of `actuators` (for their kinds' output measures).
  std::vector<ActuatorSpec> actuator_specs;
  ControlLayout controls;                      ///< who owns which entry of u, and its bounds
  int num_handles() const { return static_cast<int>(handle_centers.size()); }
  int num_controls() const { return controls.size(); }
  int num_dofs() const { return 2 * num_nodes; }
};

/// Precomputes the model of a validated scene.
Model build_model(const Scene& scene);

/// Rotation matrix R(θ), counter-clockwise for θ > 0.
Eigen::Matrix2d rotation(double theta);

/// θ wrapped to (−π, π]: the same rotation as θ (a handle's angle in u may have turned many times).
double wrap_angle(double theta);

/// The extreme principal stretches (singular values of F = Ds Dm⁻¹) over the triangles at x.
struct StretchExtremes {
  double max_stretch = 1.0; ///< largest σ₁ over the triangles
  int max_triangle = -1;    ///< where (−1 without triangles)
  double min_stretch = 1.0; ///< smallest σ₂ over the triangles (< 1: compression)
  int min_triangle = -1;
};
StretchExtremes principal_stretch_extremes(const Model& model, const Eigen::VectorXd& x);

/// Pin anchors stacked per pin (length 2P): p′_j(u) = c + t + R(θ)(X_j − c) on a movable handle
/// (t, θ read from u through model.controls), p′_j = X_j on a fixed one.
Eigen::VectorXd pin_anchors(const Model& model, const Eigen::VectorXd& u);

/// ∂p′/∂u, a 2P × m matrix: identity blocks for the translations, R′(θ)(X_j − c) for the angles,
/// zero for fixed handles and for the controls of other actuators.
Eigen::MatrixXd pin_anchors_jacobian(const Model& model, const Eigen::VectorXd& u);

/// The sparsity layout of the Hessian (lower triangle in CSC) and where each element writes in it.
/// Fixed for a model: built once, values overwritten in place on every assembly.
struct HessianLayout {
  Eigen::SparseMatrix<double> matrix;              ///< 2N × 2N, lower triangle, pattern only
  std::vector<std::array<int, 21>> triangle_slots; ///< per triangle, value index of local (a ≥ b) pairs
  std::vector<int> diagonal_slots;                 ///< value index of (i, i) for every dof
  /// Per actuator, per element: value index of each (a, b) of its 2s × 2s Hessian, row-major;
  /// −1 where the pair lies in the upper triangle (its transpose is added instead).
  std::vector<std::vector<std::vector<int>>> actuator_slots;
  /// With exact pins: the off-diagonal value indices in a pinned dof's row or column (zeroed by
  /// the assembly, which decouples those dofs). Empty with penalty pins.
  std::vector<int> pinned_offdiagonal_slots;
};
HessianLayout make_hessian_layout(const Model& model);

} // namespace softmanip
