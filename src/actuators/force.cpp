// Force actuator (softmanip/actuators/force.hpp): E = −f d̂·x̄, x̄ = Σ_i w_i x_{n_i}. One element
// over the point's nodes; its energy is linear in x (no stiffness) and in f (∂(∇E)/∂f = ∇E / f).

#include "softmanip/actuators/force.hpp"

#include "actuators/kinds.hpp"
#include "core/scene_parse.hpp"

#include <array>
#include <cmath>
#include <map>

namespace softmanip {

namespace {

using namespace scene_parse;

Eigen::Vector2d unit(const Eigen::Vector2d& d) { return d / d.norm(); }

Eigen::Vector2d force_point(const Force& f, const Eigen::VectorXd& x) {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < f.nodes.size(); ++k) p += f.weights[k] * node(x, f.nodes[k]);
  return p;
}

std::vector<ControlSpec> force_controls(const Force& force, int index) {
  return {{ControlGroup::actuator, "force " + std::to_string(index) + " magnitude", "force", force.range}};
}

class ForceActuator final : public Actuator {
public:
  ForceActuator(const Force& force, int index, const Mesh& mesh)
      : force_(force), index_(index), direction_(unit(force.direction)) {
    // The arrow drawn: a tenth of the body's rest extent along d̂.
    Eigen::Vector2d lo = node(mesh.rest, 0), hi = lo;
    for (int i = 0; i < mesh.num_nodes(); ++i) lo = lo.cwiseMin(node(mesh.rest, i)), hi = hi.cwiseMax(node(mesh.rest, i));
    arrow_ = 0.1 * (hi - lo).norm();
  }

  const ActuatorKind& kind_info() const override { return Force::actuator_kind(); }
  std::vector<ControlSpec> controls() const override { return force_controls(force_, index_); }
  int num_elements() const override { return 1; }
  const std::vector<int>& element_nodes(int) const override { return force_.nodes; }

  void evaluate(int, const Eigen::VectorXd& q, const Eigen::VectorXd& ua, ElementEval& out, bool want_gradient,
                bool want_hessian, bool want_control_jacobian) const override {
    const int s = static_cast<int>(force_.nodes.size());
    const double f = ua[0];
    Eigen::Vector2d p = Eigen::Vector2d::Zero();
    for (int i = 0; i < s; ++i) p += force_.weights[i] * q.segment<2>(2 * i);
    out.value = -f * direction_.dot(p);
    if (want_gradient) {
      out.gradient.resize(2 * s);
      for (int i = 0; i < s; ++i) out.gradient.segment<2>(2 * i) = -f * force_.weights[i] * direction_;
    }
    if (want_hessian) out.hessian.setZero(2 * s, 2 * s);
    if (want_control_jacobian) {
      out.control_jacobian.resize(2 * s, 1);
      for (int i = 0; i < s; ++i) out.control_jacobian.block<2, 1>(2 * i, 0) = -force_.weights[i] * direction_;
    }
  }

  std::vector<Eigen::Vector2d> polyline(const Eigen::VectorXd& x) const override {
    const Eigen::Vector2d p = force_point(force_, x);
    return {p, p + arrow_ * direction_};
  }

private:
  Force force_;
  int index_;
  Eigen::Vector2d direction_;
  double arrow_ = 0.0;
};

/// The nodes of a selection's boundary edges with weights ∝ the rest length around each (a
/// traction's nodal shares, normalized to sum 1); a selection of one node is that node.
void spread_over_boundary(const std::vector<int>& selected, const Mesh& mesh, const std::string& where, Force& f) {
  if (selected.size() == 1) {
    f.nodes = selected;
    f.weights = {1.0};
    return;
  }
  std::vector<bool> in(mesh.num_nodes(), false);
  for (int i : selected) in[i] = true;
  std::map<int, double> share;
  double total = 0.0;
  for (const auto& e : mesh_boundary_edges(mesh)) {
    if (!in[e[0]] || !in[e[1]]) continue;
    const double length = (node(mesh.rest, e[1]) - node(mesh.rest, e[0])).norm();
    for (int i : e) share[i] += 0.5 * length;
    total += length;
  }
  if (share.empty() || !(total > 0.0))
    throw InputError(where, "no boundary edge has both nodes in the selection: a force on a selection is spread over "
                            "its edges on the mesh's boundary (select one node, or use 'point')");
  for (const auto& [i, w] : share) {
    f.nodes.push_back(i);
    f.weights.push_back(w / total);
  }
}

ActuatorSpec parse_force(const json& j, const std::string& path, const Scene& scene) {
  const Body body{scene.mesh, scene.groups};
  expect_object(j, path);
  check_keys(j, path,
             {"point", "node", "nodes", "weights", "group", "box", "circle", "polygon", "boundary", "direction", "range"});
  Force f;
  const std::string key = selection_key(j, path);
  const int forms = int(j.contains("node")) + int(j.contains("point")) +
                    int(j.contains("nodes") || j.contains("weights")) + int(!key.empty());
  if (forms != 1)
    throw InputError(path, "give exactly one of 'point', 'node', a selection ('group', 'box', 'circle', 'polygon', "
                           "'boundary') or 'nodes' with 'weights'");
  if (const json* v = member(j, "node")) {
    f.nodes = {read_node(*v, child(path, "node"), body.num_nodes())};
    f.weights = {1.0};
  } else if (const json* v = member(j, "point")) {
    const std::string p = child(path, "point");
    const Feature at = point_feature(read_vec2(*v, p), scene.mesh, p);
    for (int k = 0; k < 3; ++k)
      if (at.weights[k] != 0.0) f.nodes.push_back(at.nodes[k]), f.weights.push_back(at.weights[k]);
  } else if (!key.empty()) {
    spread_over_boundary(read_selection(j, path, key, body), scene.mesh, child(path, key), f);
  } else { // the explicit form scene_to_json writes
    const std::string npath = child(path, "nodes"), wpath = child(path, "weights");
    f.nodes = read_node_list(required_member(j, path, "nodes", "required with 'weights'"), npath, body.num_nodes());
    const json& w = required_member(j, path, "weights", "required with 'nodes'");
    expect_array_of(w, wpath, f.nodes.size(), "an array of " + std::to_string(f.nodes.size()) + " numbers (one per node)");
    for (size_t k = 0; k < w.size(); ++k) f.weights.push_back(read_number(w[k], child(wpath, k)));
  }
  f.direction = read_vec2(required_member(j, path, "direction"), child(path, "direction"));
  if (const json* v = member(j, "range")) f.range = read_range(*v, child(path, "range"));
  return f;
}

void validate_force(const ActuatorSpec& spec, const Scene& s, const std::string& path) {
  const Force& f = spec.as<Force>();
  if (f.nodes.empty()) throw InputError(path + "/nodes", "a force needs at least one node");
  if (f.weights.size() != f.nodes.size())
    throw InputError(path + "/weights", "expected " + std::to_string(f.nodes.size()) + " weights (one per node), got " +
                                            std::to_string(f.weights.size()));
  double sum = 0.0;
  for (size_t k = 0; k < f.nodes.size(); ++k) {
    detail::require_node(f.nodes[k], s.mesh.num_nodes(), child(path + "/nodes", k));
    if (!std::isfinite(f.weights[k]))
      throw InputError(child(path + "/weights", k), "must be finite, got " + detail::format_number(f.weights[k]));
    sum += f.weights[k];
  }
  // Weights off a partition of unity would make the force's point move under a rigid translation.
  if (std::abs(sum - 1.0) > 1e-9) throw InputError(path + "/weights", "weights must sum to 1, got " + detail::format_number(sum));
  detail::require_finite(f.direction, path + "/direction");
  if (!(f.direction.norm() > 0.0)) throw InputError(path + "/direction", "must be a nonzero vector");
  detail::validate_range(f.range, path + "/range");
}

ordered_json write_force(const ActuatorSpec& spec) {
  const Force& f = spec.as<Force>();
  ordered_json j;
  j["nodes"] = f.nodes;
  j["weights"] = f.weights;
  j["direction"] = vec2_json(f.direction);
  j["range"] = range_json(f.range);
  return j;
}

/// d̂·x̄: the force's point along its direction (its work per unit f, up to a constant).
double position_along(const ActuatorSpec& spec, const Eigen::VectorXd& x) {
  const Force& f = spec.as<Force>();
  return unit(f.direction).dot(force_point(f, x));
}

constexpr std::array<ActuatorMeasure, 1> kMeasures{{{"position", "length", position_along}}};

} // namespace

const ActuatorKind& Force::actuator_kind() {
  static const ActuatorKind kind{
      "force",
      "forces",
      "a force of magnitude f along a fixed direction on a body point or spread over a group, E = -f d·x̄, "
      "control: f",
      "force",
      parse_force,
      validate_force,
      write_force,
      [](const ActuatorSpec& spec, int index) { return force_controls(spec.as<Force>(), index); },
      [](const ActuatorSpec& spec, int index, const Scene& scene) -> std::shared_ptr<const Actuator> {
        return std::make_shared<ForceActuator>(spec.as<Force>(), index, scene.mesh);
      },
      "the force's work",
      "f",
      ControlWorkScale::extent,
      {"f", false, {0.90, 0.60, 0.00}}, // Okabe–Ito orange
      kMeasures,
      R"({"point": [0.8, 0.5], "direction": [0.3, 1], "range": [-4, 4]})",
      2.0,
  };
  return kind;
}

} // namespace softmanip
