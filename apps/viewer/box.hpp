#pragma once
// An axis-aligned bounding box of world points, for the session's scale and the view's fit.

#include <Eigen/Core>
#include <limits>

namespace softmanip::viewer {

/// The box of the finite points given to extend(); empty until one is.
struct Box {
  Eigen::Vector2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Eigen::Vector2d hi = -lo;
  void extend(const Eigen::Vector2d& p) {
    if (!p.allFinite()) return;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool empty() const { return !(lo.x() <= hi.x()); }
  /// The larger side [length]; 0 when empty.
  double extent() const { return empty() ? 0.0 : (hi - lo).maxCoeff(); }
};

} // namespace softmanip::viewer
