#pragma once
/// @file ik/ik_settings.hpp
/// Settings of the manipulation (inverse kinematics) solver: the scene's "ik" object.

#include <string>

namespace softmanip {

/// Optimizer over the controls u.
enum class IkMethod { gauss_newton, gradient_descent, lbfgs };

/// How dO/du is computed (the course's gradient paths, plus the adjoint).
enum class GradientPath { fd_objective, fd_pieces, analytic_dOdx, solve_dxdu, analytic, adjoint };

/// What the regularizer measures (docs/manipulation.md explains the design).
enum class RegularizerKind {
  /// R = w/(2M) Σ_i m_i ‖x_i − (R* X_i + t*)‖², the mass-weighted squared distance of the
  /// equilibrium to its best-fitting rigid motion of the rest shape. Least squares: works with
  /// every optimizer, Gauss–Newton included.
  rigidity,
  /// R = w E_FEM(x)/μ, the stored elastic energy in units of area. Not least squares: for
  /// L-BFGS and gradient descent.
  elastic,
};

struct RegularizerSettings {
  RegularizerKind kind = RegularizerKind::rigidity;
  double weight = 0.0;               ///< w ≥ 0 (dimensionless); 0 disables the regularizer
  /// Continuation: after converging at weight w, solve again at w·factor, `stages` times, then
  /// once at w = 0, each warm-started. The regularizer picks the basin, the last stage reaches
  /// the targets. false: a single solve of O + R at the given weight.
  bool continuation = true;
  double continuation_factor = 0.1;  ///< in (0, 1)
  int continuation_stages = 1;       ///< ≥ 0
};

/// Default weight of `--regularize` (docs/manipulation.md: chosen so the vertical-targets case
/// ends at the quarter turn).
constexpr double kDefaultRegularizerWeight = 1.0;

struct IkSettings {
  IkMethod method = IkMethod::gauss_newton;
  GradientPath gradient = GradientPath::adjoint;
  RegularizerSettings regularizer;
  int max_iterations = 200;  ///< optimizer iterations (all continuation stages together), > 0
  double tolerance = 1e-12;  ///< targets reached when O < tolerance [length²], > 0
  double fd_step = 1e-6;     ///< step in u of the finite-difference paths [length or radians], > 0
};

/// Names used in JSON and on the command line ("gauss-newton", "adjoint", "rigidity", …).
const char* to_string(IkMethod m);
const char* to_string(GradientPath p);
const char* to_string(RegularizerKind k);
/// Parse a name; returns false when it is not one of the names above.
bool from_string(const std::string& s, IkMethod& m);
bool from_string(const std::string& s, GradientPath& p);
bool from_string(const std::string& s, RegularizerKind& k);

} // namespace softmanip
