// Cable actuator: E_c = T · L(x), L = |p₁ − pull| (with a pull point) + Σ_k |p_{k+1} − p_k|, each
// p_k = Σ_i w_ki x_{n_ki} a body point. One element per segment. With d = p_b − p_a, ℓ = |d|,
// n = d/ℓ and c_i the coefficient of stencil node i in d (−w for p_a's nodes, +w for p_b's):
//   ∂E/∂x_i = T c_i n,   ∂²E/∂x_i∂x_j = T c_i c_j (I − n nᵀ)/ℓ  (PSD for T ≥ 0),   ∂(∂E/∂x_i)/∂T = c_i n.

#include "actuators/kinds.hpp"

#include <cmath>

namespace softmanip {

namespace {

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

  const char* kind() const override { return "cable"; }
  std::vector<ControlSpec> controls() const override {
    return {{ControlGroup::tension, "cable " + std::to_string(index_) + " tension", "force", cable_.tension_range}};
  }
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
  bool closed() const override { return false; }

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

} // namespace softmanip
