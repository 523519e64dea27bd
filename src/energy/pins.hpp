#pragma once
// Zero-length springs e = k/2 ‖x_i − p′‖² (pins tying nodes to handle anchors):
//   ∂e/∂x_i = k (x_i − p′),  ∂²e/∂x_i² = k I₂.

#include <Eigen/Core>

namespace softmanip {

inline double pin_energy(const Eigen::Vector2d& x, const Eigen::Vector2d& anchor, double k) {
  return 0.5 * k * (x - anchor).squaredNorm();
}
inline Eigen::Vector2d pin_gradient(const Eigen::Vector2d& x, const Eigen::Vector2d& anchor, double k) {
  return k * (x - anchor);
}

} // namespace softmanip
