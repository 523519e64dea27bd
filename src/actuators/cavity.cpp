// Pressure cavity: E_p = −p s A(x), A = ½ Σ_k x_k × x_{k+1} the shoelace area of the closed loop
// (a × b = a₁b₂ − a₂b₁) and s = sign A(X), so that p > 0 inflates whatever the loop's direction.
// One element per loop edge (a, b) = (x_k, x_{k+1}) with c = −p s / 2:
//   ∂E/∂a = c (b₂, −b₁),  ∂E/∂b = c (−a₂, a₁),  ∂²E/∂a∂b = c [[0, 1], [−1, 0]],  ∂²E/∂a² = ∂²E/∂b² = 0,
//   ∂(∂E/∂q)/∂p = (∂E/∂q)/p.
// The Hessian is indefinite (pressure is a follower load); the elastic term carries the stiffness.

#include "actuators/kinds.hpp"

namespace softmanip {

namespace {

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

  const char* kind() const override { return "cavity"; }
  std::vector<ControlSpec> controls() const override {
    return {{ControlGroup::pressure, "cavity " + std::to_string(index_) + " pressure", "force/length",
             cavity_.pressure_range}};
  }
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
  bool closed() const override { return true; }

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

} // namespace softmanip
