#pragma once
/// @file ik_settings.hpp
/// Settings of the manipulation (inverse kinematics) solver: the scene's "ik" object.

#include <string>

namespace softmanip {

/// Optimizer over the controls u.
enum class IkMethod { gauss_newton, gradient_descent, lbfgs };

/// How dO/du is computed (the course's gradient paths, plus the adjoint).
enum class GradientPath { fd_objective, fd_pieces, analytic_dOdx, solve_dxdu, analytic, adjoint };

/// Regularizer added to the objective (docs/manipulation.md explains the design).
struct RegularizerSettings {
  double weight = 0.0;  ///< w ≥ 0; 0 disables
};

struct IkSettings {
  IkMethod method = IkMethod::gauss_newton;
  GradientPath gradient = GradientPath::adjoint;
  RegularizerSettings regularizer;
  int max_iterations = 100;  ///< > 0
  double tolerance = 1e-12;  ///< stop when O < tolerance, or on stagnation; > 0
};

/// Names used in JSON and on the command line ("gauss-newton", "adjoint", …).
const char* to_string(IkMethod m);
const char* to_string(GradientPath p);
/// Parse a name; returns false when it is not one of the names above.
bool from_string(const std::string& s, IkMethod& m);
bool from_string(const std::string& s, GradientPath& p);

} // namespace softmanip
