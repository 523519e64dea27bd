// The manipulation objective as a function of the configuration x: feature residuals, the
// rigidity and elastic regularizers, and their gradients ∂O/∂x.

#include "softmanip/ik/ik.hpp"

#include "softmanip/energy/energy.hpp"

#include <cmath>

namespace softmanip {

Eigen::VectorXd feature_residuals(const IkTargets& goal, const Eigen::VectorXd& x) {
  Eigen::VectorXd r(2 * goal.features.size());
  for (size_t f = 0; f < goal.features.size(); ++f)
    r.segment<2>(2 * f) = goal.features[f].position(x) - goal.targets[f];
  return r;
}

Eigen::MatrixXd feature_jacobian(const IkTargets& goal, int num_dofs) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * goal.features.size(), num_dofs);
  for (size_t f = 0; f < goal.features.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int n = goal.features[f].nodes[k];
      J(2 * f, 2 * n) += goal.features[f].weights[k];
      J(2 * f + 1, 2 * n + 1) += goal.features[f].weights[k];
    }
  return J;
}

RigidFit rigid_fit(const Model& model, const Eigen::VectorXd& x) {
  // Mass-weighted centroids; with X̃ = X − X̄ the optimal angle is atan2(Σ m X̃ × x, Σ m X̃ · x)
  // (the x̄ shift drops out because Σ m X̃ = 0), and t* = x̄ − R* X̄.
  const double M = model.mass.sum();
  Eigen::Vector2d Xbar = Eigen::Vector2d::Zero(), xbar = Eigen::Vector2d::Zero();
  for (int i = 0; i < model.num_nodes; ++i) {
    Xbar += model.mass[i] * node(model.rest, i);
    xbar += model.mass[i] * node(x, i);
  }
  Xbar /= M;
  xbar /= M;
  double a = 0, b = 0;
  for (int i = 0; i < model.num_nodes; ++i) {
    const Eigen::Vector2d Xt = node(model.rest, i) - Xbar, xi = node(x, i);
    a += model.mass[i] * Xt.dot(xi);
    b += model.mass[i] * (Xt.x() * xi.y() - Xt.y() * xi.x());
  }
  RigidFit fit;
  fit.rest_centroid = Xbar;
  fit.cos_sum = a;
  fit.sin_sum = b;
  fit.angle = std::atan2(b, a);
  const Eigen::Matrix2d R = rotation(fit.angle);
  fit.translation = xbar - R * Xbar;
  fit.deviation.resize(x.size());
  double ms = 0;
  for (int i = 0; i < model.num_nodes; ++i) {
    node(fit.deviation, i) = node(x, i) - R * node(model.rest, i) - fit.translation;
    ms += model.mass[i] * node(fit.deviation, i).squaredNorm();
  }
  fit.mean_square = ms / M;
  return fit;
}

double regularizer_value(const Model& model, const RegularizerSettings& reg, double w, const Eigen::VectorXd& x) {
  if (w == 0.0) return 0.0;
  switch (reg.kind) {
  case RegularizerKind::rigidity: return 0.5 * w * rigid_fit(model, x).mean_square;
  case RegularizerKind::elastic: return w * elastic_energy(model, x) / model.stiffness_scale();
  }
  return 0.0;
}

double objective_value(const Model& model, const IkTargets& goal, const RegularizerSettings& reg, double w,
                       const Eigen::VectorXd& x) {
  return 0.5 * feature_residuals(goal, x).squaredNorm() + regularizer_value(model, reg, w, x);
}

Eigen::VectorXd objective_gradient_x(const Model& model, const IkTargets& goal, const RegularizerSettings& reg,
                                     double w, const Eigen::VectorXd& x) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  const Eigen::VectorXd r = feature_residuals(goal, x);
  for (size_t f = 0; f < goal.features.size(); ++f)
    for (int k = 0; k < 3; ++k) node(g, goal.features[f].nodes[k]) += goal.features[f].weights[k] * r.segment<2>(2 * f);
  if (w == 0.0) return g;
  if (reg.kind == RegularizerKind::rigidity) {
    // Envelope theorem: (R*, t*) minimize the fit, so ∂/∂x_i sees only the explicit dependence.
    const RigidFit fit = rigid_fit(model, x);
    const double M = model.mass.sum();
    for (int i = 0; i < model.num_nodes; ++i) node(g, i) += w * model.mass[i] / M * node(fit.deviation, i);
  } else {
    add_elastic_gradient(model, x, w / model.stiffness_scale(), g);
  }
  return g;
}

} // namespace softmanip

#include "ik/least_squares.hpp"

#include <stdexcept>

namespace softmanip {

void least_squares_system(const Model& model, const IkTargets& goal, const RegularizerSettings& reg, double w,
                          const Eigen::VectorXd& x, const Eigen::MatrixXd& D, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
  const Eigen::VectorXd rf = feature_residuals(goal, x);
  const Eigen::MatrixXd Jf = feature_jacobian(goal, model.num_dofs()) * D;
  if (w == 0.0) {
    r = rf;
    J = Jf;
    return;
  }
  if (reg.kind != RegularizerKind::rigidity)
    throw std::invalid_argument("the elastic regularizer is not a least-squares term");
  const int N = model.num_nodes;
  const Eigen::Index nu = D.cols();
  const double M = model.mass.sum();
  const RigidFit fit = rigid_fit(model, x);
  const Eigen::Vector2d& Xbar = fit.rest_centroid;
  // dθ*/du = (a ∂b − b ∂a)/(a² + b²) with ∂a/∂x_j = m_j X̃_j, ∂b/∂x_j = m_j perp(X̃_j).
  const double a = fit.cos_sum, b = fit.sin_sum;
  Eigen::MatrixXd dxbar = Eigen::MatrixXd::Zero(2, nu);
  Eigen::RowVectorXd da = Eigen::RowVectorXd::Zero(nu), db = Eigen::RowVectorXd::Zero(nu);
  for (int j = 0; j < N; ++j) {
    const Eigen::Vector2d Xt = node(model.rest, j) - Xbar;
    const Eigen::Vector2d perp(-Xt.y(), Xt.x());
    const auto Dj = D.middleRows<2>(2 * j);
    dxbar += model.mass[j] / M * Dj;
    da += model.mass[j] * Xt.transpose() * Dj;
    db += model.mass[j] * perp.transpose() * Dj;
  }
  const Eigen::RowVectorXd dtheta = (a * db - b * da) / (a * a + b * b);
  const double c = std::cos(fit.angle), s = std::sin(fit.angle);
  Eigen::Matrix2d dR;
  dR << -s, -c, c, -s;
  r.resize(rf.size() + 2 * N);
  J.resize(rf.size() + 2 * N, nu);
  r.head(rf.size()) = rf;
  J.topRows(rf.size()) = Jf;
  for (int i = 0; i < N; ++i) {
    const double ci = std::sqrt(w * model.mass[i] / M);
    const Eigen::Vector2d Xt = node(model.rest, i) - Xbar;
    r.segment<2>(rf.size() + 2 * i) = ci * node(fit.deviation, i);
    J.middleRows<2>(rf.size() + 2 * i) = ci * (D.middleRows<2>(2 * i) - dxbar - dR * Xt * dtheta);
  }
}

} // namespace softmanip
