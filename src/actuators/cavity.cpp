// Pressure cavity: E_p = −p s A(x), A = ½ Σ_k x_k × x_{k+1} the shoelace area of the closed loop
// (a × b = a₁b₂ − a₂b₁) and s = sign A(X), so that p > 0 inflates whatever the loop's direction.
// One element per loop edge (a, b) = (x_k, x_{k+1}) with c = −p s / 2:
//   ∂E/∂a = c (b₂, −b₁),  ∂E/∂b = c (−a₂, a₁),  ∂²E/∂a∂b = c [[0, 1], [−1, 0]],  ∂²E/∂a² = ∂²E/∂b² = 0,
//   ∂(∂E/∂q)/∂p = (∂E/∂q)/p.
// The Hessian is indefinite (pressure is a follower load); the elastic term carries the stiffness.

#include "actuators/kinds.hpp"
#include "core/scene_parse.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <set>

namespace softmanip {

namespace {

std::vector<ControlSpec> cavity_controls(const Cavity& cavity, int index) {
  return {{ControlGroup::actuator, "cavity " + std::to_string(index) + " pressure", "force/length",
           cavity.pressure_range}};
}

class CavityActuator final : public Actuator {
public:
  CavityActuator(const Cavity& cavity, int index, const Eigen::VectorXd& rest) : cavity_(cavity), index_(index) {
    const size_t m = cavity.nodes.size();
    double area = 0.0;
    for (size_t k = 0; k < m; ++k) {
      const int a = cavity.nodes[k], b = cavity.nodes[(k + 1) % m];
      edges_.push_back({a, b});
      area += cross(node(rest, a), node(rest, b));
    }
    sign_ = area >= 0.0 ? 1.0 : -1.0;
  }

  const ActuatorKind& kind_info() const override { return Cavity::actuator_kind(); }
  std::vector<ControlSpec> controls() const override { return cavity_controls(cavity_, index_); }
  int num_elements() const override { return static_cast<int>(edges_.size()); }
  const std::vector<int>& element_nodes(int e) const override { return edges_[e]; }

  void evaluate(int, const Eigen::VectorXd& q, const Eigen::VectorXd& ua, ElementEval& out, bool want_gradient,
                bool want_hessian, bool want_control_jacobian) const override {
    const Eigen::Vector2d a = q.segment<2>(0), b = q.segment<2>(2);
    const double unit = -0.5 * sign_; // ∂E/∂p per unit of (a × b)
    const double c = unit * ua[0];
    out.value = c * cross(a, b);
    Eigen::Matrix<double, 4, 1> dcross;
    dcross << b.y(), -b.x(), -a.y(), a.x();
    if (want_gradient) out.gradient = c * dcross;
    if (want_hessian) {
      out.hessian.setZero(4, 4);
      out.hessian(0, 3) = c;
      out.hessian(1, 2) = -c;
      out.hessian(3, 0) = c;
      out.hessian(2, 1) = -c;
    }
    if (want_control_jacobian) out.control_jacobian = unit * dcross;
  }

  std::vector<Eigen::Vector2d> polyline(const Eigen::VectorXd& x) const override {
    std::vector<Eigen::Vector2d> loop;
    for (int i : cavity_.nodes) loop.push_back(node(x, i));
    return loop;
  }

private:
  static double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
  Cavity cavity_;
  int index_;
  double sign_ = 1.0;
  std::vector<std::vector<int>> edges_;
};

} // namespace

std::shared_ptr<const Actuator> make_cavity_actuator(const Cavity& cavity, int index, const Eigen::VectorXd& rest) {
  return std::make_shared<CavityActuator>(cavity, index, rest);
}

double cavity_area(const Cavity& cavity, const Eigen::VectorXd& x) {
  double area = 0.0;
  const size_t m = cavity.nodes.size();
  for (size_t k = 0; k < m; ++k) {
    const Eigen::Vector2d a = node(x, cavity.nodes[k]), b = node(x, cavity.nodes[(k + 1) % m]);
    area += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * area;
}

namespace {

using namespace scene_parse;

/// The nodes of the closed curve formed by the edges of the dimension-1 groups named by `j`, in
/// order along it, counter-clockwise (positive rest area; the cavity's energy uses s = sign A(X),
/// so either direction would do, but one is fixed for reproducibility), starting at its smallest node.
std::vector<int> group_loop(const json& j, const std::string& path, const Body& body) {
  const std::vector<const MeshGroup*> groups = find_groups(j, path, body);
  const std::string name = j.get<std::string>();
  std::set<std::pair<int, int>> edges;
  for (const MeshGroup* g : groups)
    for (const auto& e : g->edges)
      if (e[0] != e[1]) edges.insert({std::min(e[0], e[1]), std::max(e[0], e[1])});
  if (edges.empty())
    throw InputError(path, "group " + quote_value(name) + " has no edges: a cavity is a closed curve (a group of dimension 1)");
  std::map<int, std::vector<int>> next;
  for (const auto& [a, b] : edges) next[a].push_back(b), next[b].push_back(a);
  for (const auto& [i, n] : next)
    if (n.size() != 2)
      throw InputError(path, "group " + quote_value(name) + " is not a closed curve: node " + std::to_string(i) + " has " +
                                 std::to_string(n.size()) + " of its edges (a closed curve has 2 at every node)");
  std::vector<int> loop{next.begin()->first};
  int previous = -1, current = loop[0];
  while (true) {
    const std::vector<int>& n = next[current];
    const int step = n[0] != previous ? n[0] : n[1];
    if (step == loop[0]) break;
    previous = current, current = step;
    loop.push_back(current);
  }
  if (loop.size() != next.size())
    throw InputError(path, "group " + quote_value(name) + " is several closed curves (" + std::to_string(loop.size()) + " of its " +
                               std::to_string(next.size()) + " nodes form one); a cavity is one");
  double area = 0.0;
  for (size_t k = 0; k < loop.size(); ++k)
    area += cross2(node(body.mesh.rest, loop[k]), node(body.mesh.rest, loop[(k + 1) % loop.size()]));
  if (area < 0) std::reverse(loop.begin() + 1, loop.end());
  return loop;
}

ActuatorSpec parse_cavity(const json& j, const std::string& path, const Scene& scene) {
  const Body body{scene.mesh, scene.groups};
  expect_object(j, path);
  check_keys(j, path, {"nodes", "group", "pressure_range"});
  if (j.contains("nodes") == j.contains("group"))
    throw InputError(path, "give exactly one of 'nodes' (the loop in order) or 'group' (a closed curve)");
  Cavity c;
  if (const json* v = member(j, "group")) {
    c.nodes = group_loop(*v, child(path, "group"), body);
  } else if (j["nodes"].is_object()) { // "nodes": {"group": "hole0"}
    const std::string p = child(path, "nodes");
    check_keys(j["nodes"], p, {"group"});
    c.nodes = group_loop(required_member(j["nodes"], p, "group", "a cavity's loop is a group's closed curve"),
                         child(p, "group"), body);
  } else {
    c.nodes = read_node_list(j["nodes"], child(path, "nodes"), body.num_nodes());
  }
  if (const json* v = member(j, "pressure_range")) c.pressure_range = read_range(*v, child(path, "pressure_range"));
  return c;
}

void validate_cavity(const ActuatorSpec& spec, const Scene& s, const std::string& path) {
  const Cavity& cavity = spec.as<Cavity>();
  const int n = s.mesh.num_nodes();
  if (cavity.nodes.size() < 3)
    throw InputError(path + "/nodes", "a cavity loop needs at least 3 nodes, got " + std::to_string(cavity.nodes.size()));
  std::vector<bool> seen(n, false);
  for (size_t k = 0; k < cavity.nodes.size(); ++k) {
    const int i = cavity.nodes[k];
    detail::require_node(i, n, child(path + "/nodes", k));
    if (seen[i]) throw InputError(child(path + "/nodes", k), "node " + std::to_string(i) + " is listed twice");
    seen[i] = true;
  }
  double area = 0.0;
  for (size_t k = 0; k < cavity.nodes.size(); ++k) {
    const Eigen::Vector2d a = node(s.mesh.rest, cavity.nodes[k]);
    const Eigen::Vector2d b = node(s.mesh.rest, cavity.nodes[(k + 1) % cavity.nodes.size()]);
    area += 0.5 * (a.x() * b.y() - a.y() * b.x());
  }
  if (std::abs(area) <= 1e-14 * detail::bbox_diagonal_squared(s.mesh))
    throw InputError(path + "/nodes", "the cavity loop has zero rest area (" + detail::format_number(area) + ")");
  detail::validate_range(cavity.pressure_range, path + "/pressure_range");
}

ordered_json write_cavity(const ActuatorSpec& spec) {
  const Cavity& c = spec.as<Cavity>();
  return {{"nodes", c.nodes}, {"pressure_range", range_json(c.pressure_range)}};
}

double area_measure(const ActuatorSpec& spec, const Eigen::VectorXd& x) { return cavity_area(spec.as<Cavity>(), x); }

constexpr std::array<ActuatorMeasure, 1> kMeasures{{{"area", "length^2", area_measure}}};

} // namespace

const ActuatorKind& Cavity::actuator_kind() {
  static const ActuatorKind kind{
      "cavity",
      "cavities",
      "a pressure cavity: a closed loop of nodes, E = -p·s·A(x), control: its pressure p",
      "pressure",
      parse_cavity,
      validate_cavity,
      write_cavity,
      [](const ActuatorSpec& spec, int index) { return cavity_controls(spec.as<Cavity>(), index); },
      [](const ActuatorSpec& spec, int index, const Scene& scene) {
        return make_cavity_actuator(spec.as<Cavity>(), index, scene.mesh.rest);
      },
      "the cavity's work",
      "p",
      ControlWorkScale::area,
      {"p", true, {0.80, 0.47, 0.65}}, // Okabe–Ito reddish purple
      kMeasures,
      R"({"nodes": [30, 33, 34, 31], "pressure_range": [-50, 50]})",
      20.0,
  };
  return kind;
}

} // namespace softmanip
