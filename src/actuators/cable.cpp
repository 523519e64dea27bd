// Cable actuator: E_c = T · L(x), L = |p₁ − pull| (with a pull point) + Σ_k |p_{k+1} − p_k|, each
// p_k = Σ_i w_ki x_{n_ki} a body point. One element per segment. With d = p_b − p_a, ℓ = |d|,
// n = d/ℓ and c_i the coefficient of stencil node i in d (−w for p_a's nodes, +w for p_b's):
//   ∂E/∂x_i = T c_i n,   ∂²E/∂x_i∂x_j = T c_i c_j (I − n nᵀ)/ℓ  (PSD for T ≥ 0),   ∂(∂E/∂x_i)/∂T = c_i n.

#include "actuators/kinds.hpp"
#include "core/scene_parse.hpp"

#include <array>
#include <cmath>

namespace softmanip {

namespace {

std::vector<ControlSpec> cable_controls(const Cable& cable, int index) {
  return {{ControlGroup::actuator, "cable " + std::to_string(index) + " tension", "force", cable.tension_range}};
}

/// A body point as (nodes, weights) without the zero-weight padding of a node feature.
struct BodyPoint {
  std::vector<int> nodes;
  std::vector<double> weights;
};

BodyPoint body_point(const Feature& f) {
  BodyPoint p;
  for (int k = 0; k < 3; ++k) {
    if (f.weights[k] == 0.0) continue;
    p.nodes.push_back(f.nodes[k]);
    p.weights.push_back(f.weights[k]);
  }
  return p;
}

class CableActuator final : public Actuator {
public:
  CableActuator(const Cable& cable, int index) : cable_(cable), index_(index) {
    std::vector<BodyPoint> points;
    for (const Feature& f : cable.points) points.push_back(body_point(f));
    if (cable.has_pull) add_segment(nullptr, &points[0]);
    for (size_t k = 0; k + 1 < points.size(); ++k) add_segment(&points[k], &points[k + 1]);
  }

  const ActuatorKind& kind_info() const override { return Cable::actuator_kind(); }
  std::vector<ControlSpec> controls() const override { return cable_controls(cable_, index_); }
  int num_elements() const override { return static_cast<int>(segments_.size()); }
  const std::vector<int>& element_nodes(int e) const override { return segments_[e].nodes; }

  void evaluate(int e, const Eigen::VectorXd& q, const Eigen::VectorXd& ua, ElementEval& out, bool want_gradient,
                bool want_hessian, bool want_control_jacobian) const override {
    const Segment& seg = segments_[e];
    const double T = ua[0];
    const int s = static_cast<int>(seg.nodes.size());
    Eigen::Vector2d d = seg.has_pull ? Eigen::Vector2d(-cable_.pull) : Eigen::Vector2d::Zero();
    for (int i = 0; i < s; ++i) d += seg.coefficients[i] * q.segment<2>(2 * i);
    const double length = d.norm();
    out.value = T * length;
    // A segment of zero length has no direction: no force, no stiffness (never at rest: validated).
    const Eigen::Vector2d n = length > 0.0 ? Eigen::Vector2d(d / length) : Eigen::Vector2d::Zero();
    if (want_gradient) {
      out.gradient.resize(2 * s);
      for (int i = 0; i < s; ++i) out.gradient.segment<2>(2 * i) = T * seg.coefficients[i] * n;
    }
    if (want_hessian) {
      out.hessian.setZero(2 * s, 2 * s);
      if (length > 0.0) {
        const Eigen::Matrix2d P = (Eigen::Matrix2d::Identity() - n * n.transpose()) * (T / length);
        for (int i = 0; i < s; ++i)
          for (int j = 0; j < s; ++j)
            out.hessian.block<2, 2>(2 * i, 2 * j) = seg.coefficients[i] * seg.coefficients[j] * P;
      }
    }
    if (want_control_jacobian) {
      out.control_jacobian.resize(2 * s, 1);
      for (int i = 0; i < s; ++i) out.control_jacobian.block<2, 1>(2 * i, 0) = seg.coefficients[i] * n;
    }
  }

  std::vector<Eigen::Vector2d> polyline(const Eigen::VectorXd& x) const override {
    std::vector<Eigen::Vector2d> line;
    if (cable_.has_pull) line.push_back(cable_.pull);
    for (const Feature& f : cable_.points) line.push_back(f.position(x));
    return line;
  }

private:
  struct Segment {
    std::vector<int> nodes;
    std::vector<double> coefficients; ///< c_i: d = Σ c_i x_{nodes_i} (− pull)
    bool has_pull = false;
  };
  void add_segment(const BodyPoint* a, const BodyPoint* b) {
    Segment seg;
    seg.has_pull = (a == nullptr);
    if (a)
      for (size_t i = 0; i < a->nodes.size(); ++i) {
        seg.nodes.push_back(a->nodes[i]);
        seg.coefficients.push_back(-a->weights[i]);
      }
    for (size_t i = 0; i < b->nodes.size(); ++i) {
      seg.nodes.push_back(b->nodes[i]);
      seg.coefficients.push_back(b->weights[i]);
    }
    segments_.push_back(std::move(seg));
  }

  Cable cable_;
  int index_;
  std::vector<Segment> segments_;
};

} // namespace

std::shared_ptr<const Actuator> make_cable_actuator(const Cable& cable, int index) {
  return std::make_shared<CableActuator>(cable, index);
}

namespace {

using namespace scene_parse;

ActuatorSpec parse_cable(const json& j, const std::string& path, const Scene& scene) {
  const Body body{scene.mesh, scene.groups};
  expect_object(j, path);
  check_keys(j, path, {"points", "pull", "tension_range"});
  Cable c;
  const std::string ppath = child(path, "points");
  const json& points = required_member(j, path, "points");
  expect_array(points, ppath);
  for (size_t k = 0; k < points.size(); ++k) c.points.push_back(read_feature(points[k], child(ppath, k), body));
  if (const json* v = member(j, "pull")) {
    c.has_pull = true;
    c.pull = read_vec2(*v, child(path, "pull"));
  }
  if (const json* v = member(j, "tension_range")) c.tension_range = read_range(*v, child(path, "tension_range"));
  return c;
}

void validate_cable(const ActuatorSpec& spec, const Scene& s, const std::string& path) {
  const Cable& cable = spec.as<Cable>();
  const int n = s.mesh.num_nodes();
  if (cable.points.size() < 2)
    throw InputError(path + "/points", "a cable needs at least 2 points, got " + std::to_string(cable.points.size()));
  for (size_t k = 0; k < cable.points.size(); ++k) {
    const std::string point = child(path + "/points", k);
    for (int a = 0; a < 3; ++a) detail::require_node(cable.points[k].nodes[a], n, point + "/nodes");
    detail::require_finite(cable.points[k].weights, point + "/weights");
  }
  detail::require_finite(cable.pull, path + "/pull");
  detail::validate_range(cable.tension_range, path + "/tension_range");
  if (cable.tension_range.lower < 0)
    throw InputError(path + "/tension_range", "lower bound " + detail::format_number(cable.tension_range.lower) +
                                                  " is negative: a cable can pull but not push");
  // A segment of zero rest length has no direction: its force would be undefined.
  const double scale = std::sqrt(detail::bbox_diagonal_squared(s.mesh));
  auto check_segment = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::string& where) {
    if ((b - a).norm() <= 1e-12 * scale) throw InputError(where, "cable segment has zero rest length");
  };
  if (cable.has_pull) check_segment(cable.pull, cable.points[0].position(s.mesh.rest), path + "/pull");
  for (size_t k = 0; k + 1 < cable.points.size(); ++k)
    check_segment(cable.points[k].position(s.mesh.rest), cable.points[k + 1].position(s.mesh.rest),
                  child(path + "/points", k + 1));
}

ordered_json write_cable(const ActuatorSpec& spec) {
  const Cable& c = spec.as<Cable>();
  ordered_json cj;
  cj["points"] = ordered_json::array();
  for (const Feature& f : c.points) cj["points"].push_back(point_json(f));
  if (c.has_pull) cj["pull"] = vec2_json(c.pull);
  cj["tension_range"] = range_json(c.tension_range);
  return cj;
}

/// L(x): the cable's length, pull segment included.
double cable_length(const ActuatorSpec& spec, const Eigen::VectorXd& x) {
  const Cable& c = spec.as<Cable>();
  double length = c.has_pull ? (c.points[0].position(x) - c.pull).norm() : 0.0;
  for (size_t k = 0; k + 1 < c.points.size(); ++k) length += (c.points[k + 1].position(x) - c.points[k].position(x)).norm();
  return length;
}

constexpr std::array<ActuatorMeasure, 1> kMeasures{{{"length", "length", cable_length}}};

} // namespace

const ActuatorKind& Cable::actuator_kind() {
  static const ActuatorKind kind{
      "cable",
      "cables",
      "a cable through body points (optionally to a world pull point), E = T·L(x), control: its tension T >= 0",
      "tension",
      parse_cable,
      validate_cable,
      write_cable,
      [](const ActuatorSpec& spec, int index) { return cable_controls(spec.as<Cable>(), index); },
      [](const ActuatorSpec& spec, int index, const Scene&) { return make_cable_actuator(spec.as<Cable>(), index); },
      "the cable's work",
      "T",
      ControlWorkScale::extent,
      {"T", false, {0.00, 0.45, 0.70}}, // Okabe–Ito blue
      kMeasures,
      R"({"points": [{"node": 4}, {"point": [0.5, 0.5]}, {"node": 85}], "pull": [-0.1, 0.52],
          "tension_range": [0, 20]})",
      5.0,
  };
  return kind;
}

} // namespace softmanip
