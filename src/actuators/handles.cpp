// Rigid handles: the anchors their pins follow, p′_j(u) = c + t + R(θ)(X_j − c) for a movable
// handle and p′_j = X_j for a fixed one, and ∂p′/∂u. t and θ come from u through the layout.

#include "softmanip/core/model.hpp"

#include <cassert>
#include <cmath>

namespace softmanip {

Eigen::Matrix2d rotation(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}

Eigen::VectorXd pin_anchors(const Model& model, const Eigen::VectorXd& u) {
  assert(u.size() == model.num_controls());
  const int H = model.num_handles();
  std::vector<Eigen::Matrix2d> R(H);
  for (int h = 0; h < H; ++h) {
    const auto& slots = model.controls.handles[h];
    R[h] = slots.movable() ? rotation(u[slots.angle]) : Eigen::Matrix2d::Identity();
  }
  Eigen::VectorXd p(2 * model.pins.size());
  for (size_t j = 0; j < model.pins.size(); ++j) {
    const Pin& pin = model.pins[j];
    const auto& slots = model.controls.handles[pin.handle];
    const Eigen::Vector2d t = slots.movable() ? Eigen::Vector2d(u.segment<2>(slots.translation)) : Eigen::Vector2d::Zero();
    p.segment<2>(2 * j) = model.handle_centers[pin.handle] + t + R[pin.handle] * pin.offset;
  }
  return p;
}

Eigen::MatrixXd pin_anchors_jacobian(const Model& model, const Eigen::VectorXd& u) {
  assert(u.size() == model.num_controls());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * model.pins.size(), model.num_controls());
  for (size_t j = 0; j < model.pins.size(); ++j) {
    const Pin& pin = model.pins[j];
    const auto& slots = model.controls.handles[pin.handle];
    if (!slots.movable()) continue;
    const double th = u[slots.angle];
    Eigen::Matrix2d dR; // dR/dθ = [[−s, −c], [c, −s]]
    dR << -std::sin(th), -std::cos(th), std::cos(th), -std::sin(th);
    J.block<2, 2>(2 * j, slots.translation).setIdentity();
    J.block<2, 1>(2 * j, slots.angle) = dR * pin.offset;
  }
  return J;
}

} // namespace softmanip
