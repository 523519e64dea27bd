#pragma once
// The manipulation objective in least-squares form O = ½‖r‖², for Gauss–Newton.

#include "softmanip/ik/ik.hpp"

namespace softmanip {

/// Residuals r(u) and their Jacobian J = ∂r/∂x · dx/du at the equilibrium, given D = dx/du.
/// r stacks the feature residuals and, for the rigidity regularizer at weight w > 0,
/// sqrt(w m_i / M) (x_i − R* X_i − t*) per node; its Jacobian includes the change of the fit.
void least_squares_system(const Model& model, const IkTargets& goal, const RegularizerSettings& reg, double weight,
                          const Eigen::VectorXd& x, const Eigen::MatrixXd& D, Eigen::VectorXd& r, Eigen::MatrixXd& J);

} // namespace softmanip
