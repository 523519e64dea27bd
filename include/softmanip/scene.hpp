#pragma once
/// @file scene.hpp
/// A Scene is plain data describing one problem: mesh, material, handles, loads, features and
/// targets, and settings. It is what the JSON scene format (docs/scene-format.md) parses into, and
/// what every front end (CLI, viewer, tests, benchmarks) hands to the library.

#include "softmanip/ik_settings.hpp"
#include "softmanip/mesh.hpp"

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

namespace softmanip {

/// The elastic material: a registered density (softmanip/material.hpp) and its two moduli. The
/// default "neo-hookean" is Ψ(F) = μ/2 (‖F‖²_F − 2) − μ ln J + κ/2 (ln J)²; "stvk" is
/// St. Venant–Kirchhoff. For both, μ and κ are the small-strain Lamé μ and λ.
struct Material {
  double mu = 1024.0;    ///< shear modulus μ [energy / area], > 0
  double kappa = 1024.0; ///< bulk-like modulus κ [energy / area], > 0
  std::string model = "neo-hookean"; ///< registered model name (material_models())
};

/// How handle nodes are held. penalty: zero-length springs of stiffness pin_stiffness to their
/// anchors (the course model; the manipulation gradients differentiate through them). exact: the
/// nodes are placed on their anchors (Dirichlet conditions): the solvers keep those dofs fixed and
/// the residual has no pin terms, so it has no round-off floor of k·ε·|x| and no ill-conditioning
/// from a large k. Every solver and IK gradient path supports them but solve-dxdu (which
/// differentiates the springs' forces in u).
enum class PinMode { penalty, exact };
const char* to_string(PinMode m);
bool from_string(const std::string& s, PinMode& m);

/// A rigid handle: pinned nodes whose anchors follow p′_j(u) = c + t + R(θ)(X_j − c).
struct Handle {
  std::vector<int> nodes;  ///< pinned nodes (indices into the mesh), non-empty
  Eigen::Vector2d center;  ///< rotation center c in rest space (default: centroid of the nodes' rest positions)
};

/// A constant external force on one node; its energy is −f·x_i.
struct Load {
  int node = 0;
  Eigen::Vector2d force = Eigen::Vector2d::Zero();
};

/// A point carried by the body: s(x) = Σ_k w_k x_{n_k}. A node feature has nodes {i, i, i} and
/// weights {1, 0, 0}; a rest-space point has the barycentric weights of the triangle holding it.
struct Feature {
  std::array<int, 3> nodes{0, 0, 0};
  Eigen::Vector3d weights{1.0, 0.0, 0.0};
  Eigen::Vector2d position(const Eigen::VectorXd& x) const {
    return weights[0] * node(x, nodes[0]) + weights[1] * node(x, nodes[1]) + weights[2] * node(x, nodes[2]);
  }
};

struct Scene {
  Mesh mesh;
  Material material;
  double density = 1.0;                          ///< mass per area ρ, > 0
  Eigen::Vector2d gravity{0.0, -10.0};           ///< gravitational acceleration g [length / time²]
  double pin_stiffness = 1e6;                    ///< k of every handle pin [energy / length²], > 0
  PinMode pin_mode = PinMode::penalty;           ///< springs (penalty) or Dirichlet conditions (exact)
  std::vector<Handle> handles;                   ///< any number, including zero
  std::vector<Load> loads;
  std::vector<Feature> features;                 ///< IK feature points
  std::vector<Eigen::Vector2d> targets;          ///< one target per feature
  Eigen::VectorXd control;                       ///< initial u = [t_1 … t_H, θ_1 … θ_H], length 3H
  double timestep = 0.01;                        ///< implicit-Euler step h [time], > 0
  IkSettings ik;                                 ///< manipulation settings (the scene's "ik" object)

  int num_handles() const { return static_cast<int>(handles.size()); }
  int num_controls() const { return 3 * num_handles(); }
};

/// The course setup: a 1 × 0.1 bar of 30 × 3 nodes, μ = κ = 1024, ρ = 1, g = (0, −10), k = 1e6,
/// two handles on the end columns (centered at the middle node of each), h = 0.01, features at the
/// middle-row nodes of columns ⌊30/4⌋ and ⌊3·30/4⌋ with targets at their rest positions.
Scene default_scene();

/// The default scene's setup on any bar: the same material, gravity, pins and time step, two
/// handles on the first and last column (centered at the middle-row node, row ⌊rows/2⌋), features
/// at the middle-row nodes of columns ⌊C/4⌋ and ⌊3C/4⌋ with targets at rest, zero control.
/// default_scene() is bar_scene(BarSpec{}); the benchmarks and large tests use it.
Scene bar_scene(const BarSpec& bar);

/// Raised for any problem with user input; `path` names where (a JSON pointer such as
/// "/handles/1/box" or a command-line option).
struct InputError : std::runtime_error {
  InputError(std::string path, const std::string& problem)
      : std::runtime_error(path + ": " + problem), path(std::move(path)) {}
  std::string path;
};

/// Parses a scene from JSON text (see docs/scene-format.md). Missing keys take the default scene's
/// values (a scene with an explicit mesh has no handles, features or targets unless it names them).
/// Throws InputError naming the JSON path on any problem.
Scene parse_scene(const std::string& json_text);

/// Loads a scene file; the name "default" gives default_scene(). Throws InputError.
Scene load_scene(const std::string& path_or_default);

/// Serializes a scene back to JSON text that parse_scene reads into an equal scene
/// (explicit vertices/triangles, handle node lists).
std::string scene_to_json(const Scene& scene);

/// Checks the invariants parse_scene guarantees (indices in range, rest triangles counter-clockwise
/// and non-degenerate, positive parameters, control length 3H, one target per feature);
/// throws InputError otherwise. Use it on scenes built in code.
void validate_scene(const Scene& scene);

} // namespace softmanip
