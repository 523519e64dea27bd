// The built-in default scene and the invariants every Scene must satisfy before a Model is built.

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/material_info.hpp"
#include "softmanip/core/scene.hpp"

#include "core/scene_parse.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace softmanip {

// Shared with scene_json.cpp, which declares these itself (there is no private core header yet):
// the default-scene rule for a bar, and the mesh checks (run early there, so that a bad mesh is
// reported before anything that depends on it, such as a feature point's triangle search).
namespace detail {

void check_mesh_scales(const Scene& s); // scene_scales.cpp

/// Middle-row node features of columns ⌊C/4⌋ and ⌊3C/4⌋ (the course setup).
std::vector<Feature> default_bar_features(const BarSpec& bar) {
  std::vector<Feature> features;
  for (int column : {bar.columns / 4, 3 * bar.columns / 4}) {
    const int i = bar_node(bar, bar.rows / 2, column);
    Feature f;
    f.nodes = {i, i, i};
    f.weights = Eigen::Vector3d(1.0, 0.0, 0.0);
    features.push_back(f);
  }
  return features;
}

/// Two handles holding the first and last column, each rotating about its column's middle-row node.
std::vector<Handle> default_bar_handles(const BarSpec& bar, const Mesh& mesh) {
  std::vector<Handle> handles;
  for (int column : {0, bar.columns - 1}) {
    Handle h;
    for (int r = 0; r < bar.rows; ++r)
      h.nodes.push_back(bar_node(bar, r, column));
    h.center = node(mesh.rest, bar_node(bar, bar.rows / 2, column));
    handles.push_back(h);
  }
  return handles;
}

} // namespace detail

namespace detail {

std::string index_path(const std::string& base, size_t i) { return base + "/" + std::to_string(i); }

std::string format_number(double v);

void validate_range(const Range& r, const std::string& path) {
  if (std::isnan(r.lower) || std::isnan(r.upper) || r.lower == std::numeric_limits<double>::infinity() ||
      r.upper == -std::numeric_limits<double>::infinity())
    throw InputError(path, "bounds must be numbers (or null for no bound)");
  if (r.lower > r.upper)
    throw InputError(path, "lower bound " + format_number(r.lower) + " exceeds upper bound " + format_number(r.upper));
}

/// Shortest text that reads back to v ("0.1", not "0.10000000000000001").
std::string format_number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

void require_positive(double v, const std::string& path) {
  // Written so that NaN fails too.
  if (!(std::isfinite(v) && v > 0.0))
    throw InputError(path, "must be a positive finite number, got " + format_number(v));
}

void require_finite(const Eigen::Ref<const Eigen::VectorXd>& v, const std::string& path) {
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k])) throw InputError(path, "must be finite, got " + format_number(v[k]));
}

void require_node(int i, int num_nodes, const std::string& path) {
  if (i < 0 || i >= num_nodes)
    throw InputError(path, "node index " + std::to_string(i) + " out of range [0, " + std::to_string(num_nodes) + ")");
}

/// Squared diagonal of the rest bounding box: the length scale for the degeneracy test.
double bbox_diagonal_squared(const Mesh& mesh) {
  if (mesh.num_nodes() == 0) return 0.0;
  const auto xy = mesh.rest.reshaped(2, mesh.num_nodes());
  return (xy.rowwise().maxCoeff() - xy.rowwise().minCoeff()).squaredNorm();
}

} // namespace detail

using namespace detail;

namespace detail {

void validate_mesh(const Mesh& mesh) {
  if (mesh.rest.size() % 2 != 0) throw InputError("/mesh/vertices", "rest vector has odd length");
  const int n = mesh.num_nodes();
  // Paths are built only for the entry that fails: a mesh of millions of triangles would otherwise
  // spend seconds making strings for entries that are fine.
  for (int i = 0; i < n; ++i)
    if (!node(mesh.rest, i).allFinite()) require_finite(node(mesh.rest, i), index_path("/mesh/vertices", i));
  if (mesh.triangles.empty()) throw InputError("/mesh/triangles", "the mesh needs at least one triangle");

  const double min_area = 1e-14 * bbox_diagonal_squared(mesh);
  std::vector<bool> used(n, false);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles[t][k] < 0 || mesh.triangles[t][k] >= n)
        require_node(mesh.triangles[t][k], n, index_path(index_path("/mesh/triangles", t), k));
    const double area = signed_area(mesh.rest, mesh.triangles[t]);
    if (area < -min_area || area <= min_area) {
      const std::string path = index_path("/mesh/triangles", t);
      if (area < -min_area)
        throw InputError(path, "triangle is clockwise (inverted, signed rest area " + format_number(area) +
                                   "); list its nodes counter-clockwise");
      throw InputError(path, "triangle is degenerate (rest area " + format_number(area) + ")");
    }
    for (int k = 0; k < 3; ++k)
      used[mesh.triangles[t][k]] = true;
  }
  // A node in no triangle has no stiffness and (unless pinned) no mass: the Hessian would be singular.
  for (int i = 0; i < n; ++i)
    if (!used[i])
      throw InputError(index_path("/mesh/vertices", i), "node " + std::to_string(i) + " belongs to no triangle");
}

} // namespace detail

namespace {

void validate_handles(const Scene& s) {
  const int n = s.mesh.num_nodes();
  for (size_t h = 0; h < s.handles.size(); ++h) {
    const Handle& handle = s.handles[h];
    const std::string path = index_path("/handles", h);
    if (handle.nodes.empty()) throw InputError(path + "/nodes", "handle has no nodes");
    std::vector<bool> seen(n, false);
    for (size_t k = 0; k < handle.nodes.size(); ++k) {
      const int i = handle.nodes[k];
      require_node(i, n, index_path(path + "/nodes", k));
      // A repeated node would silently double its pin stiffness: almost certainly a typo.
      if (seen[i]) throw InputError(index_path(path + "/nodes", k), "node " + std::to_string(i) + " is listed twice");
      seen[i] = true;
    }
    require_finite(handle.center, path + "/center");
    validate_range(handle.x_range, path + "/x_range");
    validate_range(handle.y_range, path + "/y_range");
    validate_range(handle.angle_range, path + "/angle_range");
  }
  // A clamp and a moving handle on one node pull it two ways (the moving handle could never move it).
  std::vector<int> fixed_holder(n, -1);
  for (size_t h = 0; h < s.handles.size(); ++h)
    if (s.handles[h].fixed)
      for (int i : s.handles[h].nodes) fixed_holder[i] = static_cast<int>(h);
  for (size_t h = 0; h < s.handles.size(); ++h) {
    if (s.handles[h].fixed) continue;
    for (size_t k = 0; k < s.handles[h].nodes.size(); ++k)
      if (const int i = s.handles[h].nodes[k]; fixed_holder[i] >= 0)
        throw InputError(index_path(index_path("/handles", h) + "/nodes", k),
                         "node " + std::to_string(i) + " is also on fixed handle " + std::to_string(fixed_holder[i]) +
                             "; a node cannot be both clamped and moved");
  }
  if (s.pin_mode != PinMode::exact) return;
  // Exact pins put a node on its anchor: a node on two handles would have two places to be.
  std::vector<int> holder(n, -1);
  for (size_t h = 0; h < s.handles.size(); ++h)
    for (size_t k = 0; k < s.handles[h].nodes.size(); ++k) {
      const int i = s.handles[h].nodes[k];
      if (holder[i] >= 0)
        throw InputError(index_path(index_path("/handles", h) + "/nodes", k),
                         "node " + std::to_string(i) + " is also on handle " + std::to_string(holder[i]) +
                             "; with pin_mode \"exact\" a node can be held by one handle only");
      holder[i] = static_cast<int>(h);
    }
}

void validate_actuators(const Scene& s) {
  std::vector<int> per_kind(actuator_kinds().size(), 0);
  for (size_t a = 0; a < s.actuators.size(); ++a) {
    const ActuatorKind* kind = s.actuators[a].kind();
    if (!kind) throw InputError(index_path("/actuators", a), "actuator has no kind (a default-constructed ActuatorSpec)");
    // The path the entry has in the scene's JSON: "/cables/1" for the second cable.
    const int index = per_kind[static_cast<size_t>(actuator_kind_index(*kind))]++;
    kind->validate(s.actuators[a], s, index_path(std::string("/") + kind->json_key, static_cast<size_t>(index)));
  }
}

void validate_groups(const Scene& s) {
  const int n = s.mesh.num_nodes();
  for (size_t g = 0; g < s.groups.size(); ++g) {
    const MeshGroup& group = s.groups[g];
    const std::string path = index_path("/mesh/groups", g);
    if (group.name.empty()) throw InputError(path + "/name", "a group needs a name");
    if (group.dim < 0 || group.dim > 2) throw InputError(path, "group dimension must be 0, 1 or 2");
    const size_t used = group.points.size() + group.edges.size() + group.triangles.size();
    const size_t own = group.dim == 0 ? group.points.size() : group.dim == 1 ? group.edges.size() : group.triangles.size();
    if (own == 0 || used != own)
      throw InputError(path, "a group of dimension " + std::to_string(group.dim) + " needs its " +
                                 (group.dim == 0 ? "points" : group.dim == 1 ? "edges" : "triangles") + " only");
    for (size_t k = 0; k < group.points.size(); ++k) require_node(group.points[k], n, index_path(path + "/points", k));
    for (size_t k = 0; k < group.edges.size(); ++k)
      for (int e = 0; e < 2; ++e)
        require_node(group.edges[k][e], n, index_path(index_path(path + "/edges", k), e));
    for (size_t k = 0; k < group.triangles.size(); ++k)
      if (group.triangles[k] < 0 || group.triangles[k] >= s.mesh.num_triangles())
        throw InputError(index_path(path + "/triangles", k),
                         "triangle index " + std::to_string(group.triangles[k]) + " out of range [0, " +
                             std::to_string(s.mesh.num_triangles()) + ")");
  }
}

void validate_features(const Scene& s) {
  const int n = s.mesh.num_nodes();
  for (size_t f = 0; f < s.features.size(); ++f) {
    const std::string path = index_path("/features", f);
    for (int k = 0; k < 3; ++k)
      require_node(s.features[f].nodes[k], n, index_path(path + "/nodes", k));
    require_finite(s.features[f].weights, path + "/weights");
  }
  if (s.targets.size() != s.features.size())
    throw InputError("/targets", "expected " + std::to_string(s.features.size()) + " targets (one per feature), got " +
                                     std::to_string(s.targets.size()));
  for (size_t t = 0; t < s.targets.size(); ++t)
    require_finite(s.targets[t], index_path("/targets", t));
}

/// "3 per movable handle: 2 handles; 1 per cable: 1 cable" for messages about the length of u.
std::string control_counts(const Scene& s) {
  int movable = 0;
  for (const Handle& h : s.handles) movable += h.fixed ? 0 : 1;
  const int fixed = s.num_handles() - movable;
  std::string text = "3 per handle, " + std::to_string(movable) + " handle" + (movable == 1 ? "" : "s");
  if (fixed > 0) text += " (and " + std::to_string(fixed) + " fixed, with none)";
  for (const ActuatorKind* kind : actuator_kinds()) {
    size_t count = 0, controls = 0;
    for (const ActuatorSpec& a : s.actuators)
      if (a.kind() == kind) ++count, controls += kind->controls(a, 0).size();
    if (count == 0) continue;
    const std::string actuators = std::to_string(count) + " " + (count == 1 ? kind->name : kind->json_key);
    if (controls == count) text += std::string(", 1 per ") + kind->name + ", " + actuators;
    else text += ", " + std::to_string(controls) + " for " + actuators;
  }
  return text;
}

void validate_ik(const IkSettings& ik) {
  if (ik.max_iterations <= 0)
    throw InputError("/ik/max_iterations", "must be a positive integer, got " + std::to_string(ik.max_iterations));
  require_positive(ik.tolerance, "/ik/tolerance");
  require_positive(ik.fd_step, "/ik/fd_step");
  const RegularizerSettings& r = ik.regularizer;
  if (!(std::isfinite(r.weight) && r.weight >= 0.0))
    throw InputError("/ik/regularizer/weight", "must be a finite number >= 0, got " + format_number(r.weight));
  if (!(r.continuation_factor > 0.0 && r.continuation_factor < 1.0))
    throw InputError("/ik/regularizer/continuation_factor",
                     "must lie strictly between 0 and 1, got " + format_number(r.continuation_factor));
  if (r.continuation_stages < 0)
    throw InputError("/ik/regularizer/continuation_stages",
                     "must be >= 0, got " + std::to_string(r.continuation_stages));
  if (ik.method == IkMethod::gauss_newton && r.kind == RegularizerKind::elastic && r.weight > 0.0)
    throw InputError("/ik/regularizer/kind", "the elastic regularizer is not a least-squares term and cannot be used "
                                             "with gauss-newton; use method lbfgs or gradient-descent");
}

} // namespace

Scene bar_scene(const BarSpec& bar) {
  Scene s;
  s.mesh = make_bar(bar);
  s.bar = bar;
  s.material = Material::neo_hookean(1024.0, 1024.0);
  s.density = 1.0;
  s.gravity = Eigen::Vector2d(0.0, -10.0);
  s.pin_stiffness = 1e6;
  s.handles = detail::default_bar_handles(bar, s.mesh);
  s.features = detail::default_bar_features(bar);
  for (const Feature& f : s.features)
    s.targets.push_back(f.position(s.mesh.rest));
  s.control = Eigen::VectorXd::Zero(make_control_layout(s).size());
  s.timestep = 0.01;
  s.ik = IkSettings{};
  return s;
}

Scene default_scene() { return bar_scene(BarSpec{}); } // the course bar: 1 × 0.1 at (0, 0.45), 30 × 3 nodes

void validate_scene(const Scene& s) {
  detail::check_mesh_scales(s); // a bar's geometry at its keys, before its triangles are judged
  detail::validate_mesh(s.mesh);
  validate_material(s.material, "/material");
  for (std::size_t r = 0; r < s.regions.size(); ++r) {
    const std::string path = "/materials/" + std::to_string(r);
    validate_material(s.regions[r].material, path);
    const std::vector<int>& tris = s.regions[r].triangles;
    if (tris.empty()) throw InputError(path, "selects no triangle");
    for (std::size_t k = 0; k < tris.size(); ++k)
      if (tris[k] < 0 || tris[k] >= s.mesh.num_triangles())
        throw InputError(path + "/triangles/" + std::to_string(k),
                         "triangle " + std::to_string(tris[k]) + " out of range [0, " +
                             std::to_string(s.mesh.num_triangles()) + ")");
  }
  require_positive(s.density, "/density");
  require_finite(s.gravity, "/gravity");
  require_positive(s.pin_stiffness, "/pin_stiffness");
  require_positive(s.timestep, "/timestep");
  validate_groups(s);
  validate_handles(s);
  for (size_t l = 0; l < s.loads.size(); ++l) {
    require_node(s.loads[l].node, s.mesh.num_nodes(), index_path("/loads", l) + "/node");
    require_finite(s.loads[l].force, index_path("/loads", l) + "/force");
  }
  validate_actuators(s);
  validate_features(s);
  const ControlLayout layout = make_control_layout(s);
  if (s.control.size() != layout.size())
    throw InputError("/control", "expected " + std::to_string(layout.size()) + " numbers (" + control_counts(s) +
                                     "), got " + std::to_string(s.control.size()));
  for (Eigen::Index k = 0; k < s.control.size(); ++k) {
    require_finite(s.control.segment(k, 1), index_path("/control", k));
    const ControlSpec& spec = layout.specs[k];
    if (s.control[k] < spec.range.lower || s.control[k] > spec.range.upper)
      throw InputError(index_path("/control", k), spec.name + " = " + format_number(s.control[k]) +
                                                      " lies outside its range [" + format_number(spec.range.lower) +
                                                      ", " + format_number(spec.range.upper) + "]");
  }
  validate_ik(s.ik);
  check_scene_scales(s);
}

void check_statics_held(const Scene& s) {
  const std::string problem = "the body is not held: add a handle (or pins) so statics has a solution";
  const int n = s.mesh.num_nodes();
  std::vector<char> held(static_cast<size_t>(n), 0);
  bool any_held = false;
  for (const Handle& h : s.handles)
    for (int i : h.nodes)
      if (i >= 0 && i < n) held[static_cast<size_t>(i)] = 1, any_held = true;
  if (!any_held) {
    bool pulled = false;
    for (const Cable* c : s.actuators_of<Cable>()) pulled = pulled || c->has_pull;
    std::string kinds;
    for (const ActuatorKind* kind : actuator_kinds())
      for (const ActuatorSpec& a : s.actuators)
        if (a.kind() == kind) {
          kinds += (kinds.empty() ? "" : " and ") + std::string(kind->json_key);
          break;
        }
    std::string why;
    if (pulled)
      why = " (a cable with a pull point holds the body only under tension, in one direction, and not at all at "
            "zero tension)";
    else if (!kinds.empty())
      why = " (" + kinds + " act within the body and hold nothing)";
    throw InputError("/handles", problem + why);
  }
  // The parts of the mesh joined by triangles (union-find); each needs a pinned node.
  std::vector<int> parent(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) parent[static_cast<size_t>(i)] = i;
  auto root = [&](int i) {
    while (parent[static_cast<size_t>(i)] != i) {
      int& p = parent[static_cast<size_t>(i)];
      p = parent[static_cast<size_t>(p)]; // path halving
      i = p;
    }
    return i;
  };
  for (const auto& t : s.mesh.triangles)
    for (int k = 1; k < 3; ++k) {
      const int a = root(t[0]), b = root(t[k]);
      if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
    }
  std::vector<char> part_held(static_cast<size_t>(n), 0);
  std::vector<int> part_size(static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    const int r = root(i);
    ++part_size[static_cast<size_t>(r)];
    if (held[static_cast<size_t>(i)]) part_held[static_cast<size_t>(r)] = 1;
  }
  // The roots are the smallest node of their part (unions keep the smaller index as root).
  for (int i = 0; i < n; ++i)
    if (root(i) == i && !part_held[static_cast<size_t>(i)])
      throw InputError("/handles", "the body is not held: the part of the mesh connected to node " +
                                       std::to_string(i) + " (" + std::to_string(part_size[static_cast<size_t>(i)]) +
                                       " of " + std::to_string(n) +
                                       " nodes) is on no handle; add a handle (or pins) there so statics has a "
                                       "solution");
}

} // namespace softmanip
