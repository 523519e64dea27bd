#pragma once
/// @file core/scene.hpp
/// A Scene is plain data describing one problem: mesh, material, handles, loads, features and
/// targets, and settings. It is what the JSON scene format (docs/scene-format.md) parses into, and
/// what every front end (CLI, viewer, tests, benchmarks) hands to the library.

#include "softmanip/ik/ik_settings.hpp"
#include "softmanip/core/material_info.hpp"
#include "softmanip/core/mesh.hpp"

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <memory>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

namespace softmanip {

/// The elastic material (softmanip/core/material_info.hpp): a registered model name and its values.
/// The default "neo-hookean" is Ψ(F) = μ/2 (‖F‖²_F − 2) − μ ln J + κ/2 (ln J)²; "stvk" is
/// St. Venant–Kirchhoff. docs/scene-format.md lists every model's parameters.

/// A material region: the triangles of `triangles` take `material` instead of the scene's
/// "material" (the scene's "materials" list; later regions override earlier ones).
struct MaterialRegion {
  Material material;
  std::vector<int> triangles; ///< indices into Mesh::triangles, sorted, without repeats, never empty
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

/// A closed interval [lower, upper] for one control; either end may be infinite.
struct Range {
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

/// A rigid handle: pinned nodes whose anchors follow p′_j(u) = c + t + R(θ)(X_j − c). A fixed
/// handle holds its nodes at their rest positions (p′_j = X_j) and owns no controls.
struct Handle {
  std::vector<int> nodes;  ///< pinned nodes (indices into the mesh), non-empty
  Eigen::Vector2d center;  ///< rotation center c in rest space (default: centroid of the nodes' rest positions)
  bool fixed = false;      ///< true: a clamp with no controls
  Range x_range{}, y_range{}; ///< bounds of t_x, t_y [length] (default unbounded)
  Range angle_range{};     ///< bounds of θ [radians] (default unbounded)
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

struct ActuatorKind; // actuator.hpp: the table of kinds

/// A cable: a polyline of body points, optionally leaving the body towards a point fixed in the
/// world. Its tension T ≥ 0 is a control; the energy E_c = T · L(x) with
/// L = |p₁ − pull| (when there is a pull point) + Σ_k |p_{k+1} − p_k| (docs/model.md).
struct Cable {
  std::vector<Feature> points;             ///< ≥ 2 points carried by the body (nodes or barycentric)
  bool has_pull = false;                   ///< whether `pull` is used
  Eigen::Vector2d pull = Eigen::Vector2d::Zero(); ///< world point where the cable leaves the body
  Range tension_range{0.0, std::numeric_limits<double>::infinity()}; ///< [force]; lower ≥ 0
  static const ActuatorKind& actuator_kind(); ///< "cable" (src/actuators/cable.cpp)
};

/// A pressure cavity: a closed loop of nodes (in order). Its pressure p is a control; the energy
/// E_p = −p · s · A(x), with A the shoelace area of the loop and s = sign A(X), so p > 0 inflates.
struct Cavity {
  std::vector<int> nodes;                  ///< ≥ 3 distinct nodes, in order along the loop
  Range pressure_range;                    ///< [force / length] (default unbounded)
  static const ActuatorKind& actuator_kind(); ///< "cavity" (src/actuators/cavity.cpp)
};

/// One actuator of a scene: its kind (an entry of actuator_kinds(), actuator.hpp) and that kind's
/// plain data (Cable, Cavity, Force, …), held by value: copying a spec copies the data (a few
/// node indices and numbers, small beside the mesh), so copies of a Scene never share state.
/// A data type T names its kind with `static const ActuatorKind& actuator_kind()`.
class ActuatorSpec {
public:
  ActuatorSpec() = default;
  template <class T, class = decltype(T::actuator_kind())>
  ActuatorSpec(T data) // NOLINT: implicit, so that scene.actuators.push_back(Cable{…}) reads naturally
      : kind_(&T::actuator_kind()), data_(std::make_shared<T>(std::move(data))),
        clone_([](const void* p) -> std::shared_ptr<void> { return std::make_shared<T>(*static_cast<const T*>(p)); }) {}
  ActuatorSpec(const ActuatorSpec& o) : kind_(o.kind_), data_(o.data_ ? o.clone_(o.data_.get()) : nullptr), clone_(o.clone_) {}
  ActuatorSpec(ActuatorSpec&&) noexcept = default;
  ActuatorSpec& operator=(const ActuatorSpec& o) { return *this = ActuatorSpec(o); }
  ActuatorSpec& operator=(ActuatorSpec&&) noexcept = default;

  /// Its kind; a default-constructed spec has none (validate_scene refuses it).
  const ActuatorKind* kind() const { return kind_; }
  template <class T> bool is() const { return kind_ == &T::actuator_kind(); }
  /// The data as a T, or nullptr when the spec is of another kind.
  template <class T> const T* get() const { return is<T>() ? static_cast<const T*>(data_.get()) : nullptr; }
  template <class T> T* get() { return is<T>() ? static_cast<T*>(data_.get()) : nullptr; }
  /// The data as a T; throws std::logic_error when the spec is of another kind.
  template <class T> const T& as() const { return *checked<T>(); }
  template <class T> T& as() { return *const_cast<T*>(checked<T>()); }

private:
  template <class T> const T* checked() const {
    if (!is<T>()) throw std::logic_error("ActuatorSpec: not of the requested kind");
    return static_cast<const T*>(data_.get());
  }
  const ActuatorKind* kind_ = nullptr;
  std::shared_ptr<void> data_;
  std::shared_ptr<void> (*clone_)(const void*) = nullptr;
};

struct Scene {
  Mesh mesh;
  /// Named node sets of the mesh (Gmsh physical groups of a mesh file, "outline"/"hole<k>" of an
  /// outline, or an explicit mesh's "groups"); selections name them ({"group": "top"}).
  std::vector<MeshGroup> groups;
  /// The Gmsh file the mesh was read from, as the scene named it resolved against the scene's
  /// folder ("" when the mesh did not come from a file). Front ends treat it as an input.
  std::string mesh_file;
  /// Notes from parsing that are not errors (elements of a mesh file that were ignored, clockwise
  /// triangles reoriented); front ends show them (the CLI on stderr). Not written by scene_to_json.
  std::vector<std::string> warnings;
  Material material;                             ///< the whole body's material
  std::vector<MaterialRegion> regions;           ///< per-triangle overrides ("materials"), in order
  double density = 1.0;                          ///< mass per area ρ, > 0
  Eigen::Vector2d gravity{0.0, -10.0};           ///< gravitational acceleration g [length / time²]
  double pin_stiffness = 1e6;                    ///< k of every handle pin [energy / length²], > 0
  PinMode pin_mode = PinMode::penalty;           ///< springs (penalty) or Dirichlet conditions (exact)
  std::vector<Handle> handles;                   ///< any number, including zero
  /// The energy actuators (cables, cavities, forces, …), each of the kind it names. u holds their
  /// controls after the handles', kinds in table order, then in this list's order.
  std::vector<ActuatorSpec> actuators;
  std::vector<Load> loads;
  std::vector<Feature> features;                 ///< IK feature points
  std::vector<Eigen::Vector2d> targets;          ///< one target per feature
  /// Initial controls u = [t of each movable handle (2 each), θ of each movable handle, cable
  /// tensions, cavity pressures, forces] (controls.hpp: make_control_layout gives its length and
  /// names); with only movable handles u = [t_1 … t_H, θ_1 … θ_H].
  Eigen::VectorXd control;
  double timestep = 0.01;                        ///< implicit-Euler step h [time], > 0
  IkSettings ik;                                 ///< manipulation settings (the scene's "ik" object)
  /// The bar the mesh was made from (the scene's "mesh": {"bar": …}, bar_scene), so that messages
  /// about the mesh's size can name the bar's keys; empty for an explicit mesh.
  std::optional<BarSpec> bar;

  int num_handles() const { return static_cast<int>(handles.size()); }
  /// The actuators of data type T (Cable, Cavity, …), in list order.
  template <class T> std::vector<const T*> actuators_of() const {
    std::vector<const T*> out;
    for (const ActuatorSpec& a : actuators)
      if (const T* t = a.get<T>()) out.push_back(t);
    return out;
  }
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
/// As parse_scene, with the relative paths inside the scene (a "mesh" "file") resolved against
/// `base_dir` (the scene file's folder; "" is the working directory).
Scene parse_scene(const std::string& json_text, const std::string& base_dir);

/// Loads a scene file; the name "default" gives default_scene(). Paths inside the scene are
/// relative to the scene file's folder. Throws InputError (a missing file as read_text_file
/// reports it).
Scene load_scene(const std::string& path_or_default);

/// Wall-clock time of load_scene's phases [ms], for front ends that report where a run's time
/// goes (the CLI's --timings).
struct SceneLoadTimings {
  double read_ms = 0.0;  ///< reading the scene file
  double parse_ms = 0.0; ///< parsing its JSON and reading every key but the mesh
  double mesh_ms = 0.0;  ///< building the mesh ("bar", "outline" meshing, a "file" read)
};
/// load_scene, recording the time of its phases in `timings`.
Scene load_scene(const std::string& path_or_default, SceneLoadTimings& timings);

/// The whole text of an input file (a scene, a result, keyframes). Every input file fails with
/// the same wording, InputError(path, …): "cannot read file: no such file", "cannot read file:
/// it is a directory", or "cannot read file: <reason>" (such as "permission denied").
std::string read_text_file(const std::string& path);

/// Edit distance between two names with adjacent transpositions ("desnity" is one edit from
/// "density"), for "did you mean" suggestions.
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The candidate `word` is most likely a misspelling of: the closest one when it is at most 2
/// edits away and fewer edits than `word` has characters; "" otherwise.
std::string closest_name(const std::string& word, const std::vector<std::string>& candidates);

/// Refuses a scene whose static equilibrium is undetermined because nothing holds (part of) the
/// body: statics, manipulation and gradient checks call it before solving; dynamics of a free
/// body stays legal. Throws InputError("/handles", "the body is not held: add a handle (or pins)
/// so statics has a solution…") when
///   * no handle holds any node (whatever the gravity, loads, cables and cavities: a cable pulls
///     only under tension and holds nothing at zero tension, a cavity acts within the body), or
///   * a part of the mesh not connected to the rest by triangles holds no pinned node.
/// A single pinned node is enough (pins hold in both directions; the rotation about it is
/// settled by gravity and loads, as for a pendulum).
void check_statics_held(const Scene& scene);

/// Numbers a double holds but whose combinations do not: the scales check_scene_scales enforces.
/// Newton forms ‖∇E‖ and ∇E·d as sums of squares, so energies, forces and stiffnesses must stay
/// within 10^±kScaleLimitExponent (their squares then stay normal doubles, 10^±300 of DBL_MAX ≈
/// 1.8·10³⁰⁸ and DBL_MIN ≈ 2.2·10⁻³⁰⁸). Coordinates must resolve the mesh: the smallest edge ℓ at
/// least kMinResolution times the spacing of doubles ulp(M) at the largest coordinate M, so that
/// strains carry round-off below 10⁻⁴ and no two nodes coincide.
constexpr double kScaleLimitExponent = 150.0;
constexpr double kMinResolution = 1e4;

/// Throws InputError, at the key the user wrote, when the scene's numbers — each finite — combine
/// into quantities the solver cannot represent. With A the total and A_min the smallest rest area,
/// D the bounding box's diagonal, M the largest |coordinate|, ℓ the shortest edge, n_p the pins:
///   * geometry: D, M ≤ 10¹⁵⁰ (D² must be a double), ℓ ≥ 10⁻¹⁵⁰, ℓ ≥ kMinResolution·ulp(M);
///   * elastic: μ, κ and (μ + κ)·A within 10^±150, (μ + κ)·A_min ≥ 10⁻¹⁵⁰;
///   * mass and gravity: ρ·A and ρ·A·|g|·max(M, D) ≤ 10¹⁵⁰, ρ·A_min ≥ 10⁻¹⁵⁰;
///   * pins: k·D²·n_p ≤ 10¹⁵⁰; loads: |f|·max(M, D) ≤ 10¹⁵⁰;
///   * time step: h ≥ 10⁻¹⁵⁰ (h² must not underflow) and the inertia scale ρ·A·D²/h² ≤ 10¹⁵⁰;
///   * the control u (check_control_scales, at "/control/k").
/// A product out of range is reported at the factor furthest from 1 in order of magnitude (the
/// one most likely mistyped): "/mesh/bar/length", "/material/mu", "/timestep", …; for a bar
/// (scene.bar) the geometry is named by the bar's keys, for an explicit mesh by "/mesh/vertices".
/// validate_scene calls it.
void check_scene_scales(const Scene& scene);
/// The same for a time step h given elsewhere (the CLI's --timestep): reported at `where`.
void check_timestep_scales(const Scene& scene, double h, const std::string& where);
/// The same for a control u (of the length of make_control_layout(scene)): translations keep the mesh resolved
/// (ℓ ≥ kMinResolution·ulp(M + |t|)) and the pin energy k·|t|²·n_p ≤ 10¹⁵⁰; tensions T·D and
/// pressures p·A ≤ 10¹⁵⁰. Reported at `where` + "/k" for a JSON path ("/control"), or as
/// "<where>: entry k (handle 0 x) …" for an option ("--control").
void check_control_scales(const Scene& scene, const Eigen::VectorXd& u, const std::string& where);

/// Serializes a scene back to JSON text that parse_scene reads into an equal scene
/// (explicit vertices/triangles and the mesh's groups, whatever form the mesh came in; handle
/// node lists; loads as nodal forces, so point loads and tractions appear as the nodal loads
/// they resolved to).
std::string scene_to_json(const Scene& scene);

/// Checks the invariants parse_scene guarantees (indices in range, rest triangles counter-clockwise
/// and non-degenerate, positive parameters, actuators well formed, control length and within its
/// bounds, one target per feature);
/// throws InputError otherwise. Use it on scenes built in code.
void validate_scene(const Scene& scene);

} // namespace softmanip
