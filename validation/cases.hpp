#pragma once
/// @file cases.hpp
/// Validation of softmanip against physics: closed-form references (homogeneous deformations,
/// uniaxial tension, Euler–Bernoulli / Timoshenko / exact 2D-elasticity cantilevers, the elastica,
/// conservation laws of implicit Euler) and the FEM runs compared with them. The unit tests
/// (tests/validation/test_validation.cpp) and the report program (validation/validate.cpp, which
/// writes docs/validation.md) call exactly these functions. The derivations are in docs/validation.md.

#include "softmanip/solve/dynamics.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace softmanip::validation {

// ---------------------------------------------------------------------------------------------
// Closed forms (written independently of src/energy, from the formulas in docs/model.md)

/// The nonlinear closed forms (psi, first_piola, lateral_stretch, uniaxial_traction) are those of the
/// neo-Hookean material and throw std::invalid_argument for another m.model.
/// Ψ(F) = μ/2 (‖F‖² − 2) − μ ln J + κ/2 (ln J)²; +∞ for J ≤ 0.
double psi(const Eigen::Matrix2d& F, const Material& m);
/// P = μ F + (κ ln J − μ) F⁻ᵀ.
Eigen::Matrix2d first_piola(const Eigen::Matrix2d& F, const Material& m);

/// The small-strain (linearized) 2D moduli of any registered material (MaterialModel::small_strain):
/// Lamé μ and λ (= κ for neo-Hookean and StVK), 2D Young's modulus
/// E₂ = 4μ(μ+λ)/(2μ+λ), 2D Poisson ratio ν₂ = λ/(2μ+λ), shear modulus G = μ.
struct Moduli2D {
  double E = 0, nu = 0, G = 0;
};
Moduli2D small_strain_moduli(const Material& m);

/// Free lateral stretch λ₂(λ) of uniaxial tension: the root of κ ln(λ λ₂) + μ(λ₂² − 1) = 0.
double lateral_stretch(double lambda, const Material& m);
/// Nominal (first Piola) stress of uniaxial tension P₁₁(λ) = μ (λ² − λ₂²)/λ.
double uniaxial_traction(double lambda, const Material& m);

/// The inextensible elastica of a cantilever (clamped at s = 0) under a dead tip load:
/// θ'' = −α cos θ on s ∈ [0, 1] (s in units of L), θ(0) = 0, θ'(1) = 0, α = P L²/(E I),
/// solved by shooting on θ'(0) (bisection) with RK4. Coordinates in units of L, y positive up.
struct Elastica {
  double alpha = 0;
  double root_curvature = 0; ///< θ'(0) (times L)
  double tip_angle = 0;      ///< θ(1), rotation of the tip, clockwise positive
  double tip_x = 0, tip_y = 0;
  std::vector<Eigen::Vector2d> shape; ///< centerline at equally spaced s
};
Elastica solve_elastica(double alpha, int steps = 4000, int shape_points = 101);

// ---------------------------------------------------------------------------------------------
// Meshes and helpers

/// An irregular mesh of the square [0, size]²: a (cells+1)² grid whose interior nodes are moved by
/// up to ±jitter·h in x and y and whose edge nodes slide by up to ±jitter·h along their edge (the
/// corners stay), each cell cut along a pseudo-randomly chosen diagonal. Deterministic in `seed`
/// (own generator, so identical on every platform). Node (i, j) has index i·(cells+1) + j.
Mesh jittered_square(int cells, double size, double jitter, unsigned long long seed);

/// Boundary edges (a, b) of the mesh, directed so that the body lies on their left (counter-clockwise).
std::vector<std::array<int, 2>> boundary_edges(const Mesh& mesh);
/// Per node, ñ_i = Σ over the given boundary edges e that contain node i of ½ ℓ_e N_e (N_e the
/// outward rest normal): the consistent nodal weight of a constant traction, f_i = P ñ_i. Zero elsewhere.
std::vector<Eigen::Vector2d> boundary_weights(const Mesh& mesh, const std::vector<std::array<int, 2>>& edges);
/// Nodes on the boundary, increasing.
std::vector<int> boundary_nodes(const Mesh& mesh);
/// Consistent nodal forces of a parabolic shear traction of total 1 on the nodes at heights y
/// (increasing, spanning [−H/2, H/2]): f_j = ∫ (3/(2H))(1 − 4y²/H²) N_j(y) dy (Simpson, exact here).
std::vector<double> parabolic_shear_weights(const std::vector<double>& y, double H);
/// Largest |σ − 1| over the principal stretches σ of every triangle at x.
double max_principal_strain(const Model& model, const Eigen::VectorXd& x);

/// Least-squares homogeneous fit x_i ≈ F X_i + c over all nodes; `residual` = max_i ‖x_i − F X_i − c‖.
struct AffineFit {
  Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  double residual = 0;
};
AffineFit fit_affine(const Eigen::VectorXd& rest, const Eigen::VectorXd& x);

/// The Newton settings every validation solve uses: the library defaults plus a few polishing steps
/// (the default tolerance is relative to μ√A and is loose for the small loads used here).
NewtonSettings validation_newton_settings();

/// Appends one single-node handle (center = the node's rest position) per node; control zeros.
void add_node_handles(Scene& scene, const std::vector<int>& nodes);

/// Exact Dirichlet conditions through penalty pins: every handle of `model` must hold exactly one
/// node (as made by add_node_handles, so that pin k belongs to handle k). Sets the anchors to the
/// targets, solves the statics, then moves each anchor by minus the node's remaining error and
/// re-solves (an augmented-Lagrangian / Uzawa update of the pin multipliers), until the nodes sit on
/// their targets to `tolerance` (absolute) or the error stops decreasing.
struct PrescribedReport {
  bool converged = false;
  int newton_iterations = 0; ///< summed over the solves
  int solves = 0;            ///< statics solves (1 + anchor corrections)
  double constraint_error = 0; ///< max_k ‖x_{n_k} − target_k‖ at the end
  Eigen::VectorXd control;   ///< the final (corrected) controls
  std::string message;
};
PrescribedReport solve_prescribed(const Model& model, StaticsWorkspace& ws, const std::vector<Eigen::Vector2d>& targets,
                                  Eigen::VectorXd& x, double tolerance = 1e-14, int max_corrections = 10);

// ---------------------------------------------------------------------------------------------
// 1. Patch tests

struct PatchCase {
  std::string name;
  Eigen::Matrix2d F;
};
/// small stretch, large stretch, shear, compression, equibiaxial compression, rotation × stretch.
std::vector<PatchCase> patch_cases();

enum class BoundaryMode {
  exact, ///< boundary positions imposed exactly (solve_prescribed)
  plain, ///< plain penalty pins with anchors at F X + c (error ≈ reaction / k)
  pins,  ///< the library's exact pins (pin_mode "exact"), anchors at F X + c: one solve
};

struct PatchResult {
  std::string name;
  Eigen::Matrix2d F;
  bool converged = false;
  int newton_iterations = 0, solves = 0;
  double max_displacement = 0;   ///< max_i ‖F X_i + c − X_i‖
  double interior_error = 0;     ///< max over interior nodes of ‖x_i − (F X_i + c)‖
  double boundary_error = 0;     ///< same over the boundary nodes
  double predicted_boundary_error = 0; ///< plain pins: max_i ‖P ñ_i‖ / k
  double energy = 0, energy_expected = 0; ///< E_FEM(x*) and area · Ψ(F)
  double seconds = 0;
  int nodes = 0, triangles = 0;
  Eigen::VectorXd x, u; ///< the solution and the controls that produced it
  double relative_interior_error() const { return interior_error / max_displacement; }
  double energy_relative_error() const;
};
struct PatchSetup {
  Material material = Material::neo_hookean(1000.0, 3000.0);
  int cells = 8;
  double jitter = 0.3;
  unsigned long long seed = 2024;
  Eigen::Vector2d translation{0.3, -0.2};
  BoundaryMode mode = BoundaryMode::exact;
  double pin_stiffness = 1e6;
};
PatchResult run_patch(const PatchCase& c, const PatchSetup& setup = {});
/// The mesh and the solution of one patch test (for pictures).
Scene patch_scene(const PatchSetup& setup);

// ---------------------------------------------------------------------------------------------
// 2. Uniaxial tension of a free block loaded by consistent edge tractions

struct UniaxialPoint {
  double lambda = 0, lambda2 = 0, traction = 0; ///< closed form: target λ, λ₂(λ), P₁₁(λ)
  double lambda_fem = 0, lambda2_fem = 0;       ///< F₁₁, F₂₂ of the affine fit of the FEM solution
  double shear_fem = 0;                          ///< |U₁₂|, U the stretch of F = R U
  double rotation = 0;                           ///< the angle of R in F = R U [rad]
  double inhomogeneity = 0;                      ///< fit residual (body size 1)
  double pin_reaction = 0;                       ///< ‖k (x_pin − anchor)‖ / (P₁₁ · height)
  bool converged = false;
  int iterations = 0;
  double stretch_error() const { return std::abs(lambda_fem - lambda) / lambda; }
  double lateral_error() const { return std::abs(lambda2_fem - lambda2) / lambda2; }
};
struct UniaxialSetup {
  Material material = Material::neo_hookean(1000.0, 3000.0);
  int cells = 8;
  double jitter = 0.3;
  unsigned long long seed = 77;
  double soft_pin = 1e-6; ///< pin stiffness relative to μ
};
/// Loads the block with P₁₁(λ) for each λ in turn (continuation: each warm-starts from the last).
std::vector<UniaxialPoint> run_uniaxial(const std::vector<double>& lambdas, const UniaxialSetup& setup = {});

// ---------------------------------------------------------------------------------------------
// 3. Small-deflection cantilevers

enum class CantileverLoad { tip, gravity };
enum class CantileverClamp {
  handle,     ///< column 0 held by one rigid handle (penalty pins of stiffness pin_stiffness)
  exact_zero, ///< column 0 fixed exactly (solve_prescribed, targets = rest positions)
  exact_tg,   ///< column 0 moved exactly to the Timoshenko–Goodier displacement (tip load only)
};
struct CantileverSpec {
  double length = 1.0, height = 0.1;
  int rows = 3; ///< columns = (rows − 1) · length/height + 1 (square cells)
  Material material{};
  CantileverLoad load = CantileverLoad::tip;
  CantileverClamp clamp = CantileverClamp::handle;
  double pin_stiffness = 1e6;
  double deflection_ratio = 1e-3; ///< load chosen so that δ_EB = ratio · L
};
struct CantileverResult {
  int rows = 0, columns = 0, nodes = 0;
  double h = 0;              ///< element size (cell side)
  double load = 0;           ///< tip load P or distributed load q = ρ g H
  double deflection = 0;     ///< FEM tip deflection (odd part in the load, positive downwards)
  double even_part = 0;      ///< |δ(+P) + δ(−P)| / 2 / δ_odd: nonlinearity and mesh asymmetry
  double euler_bernoulli = 0, timoshenko = 0; ///< δ_EB, δ_EB + shear correction (k = 5/6)
  double tg_exact = 0;       ///< exact 2D elasticity (tip load): δ_EB + 3PL/(2GH)
  double max_nodal_error = 0; ///< exact_tg: max_i ‖u_i − u_TG(X_i)‖ / max_i ‖u_TG(X_i)‖
  bool converged = false;
  int newton_iterations = 0;
  int solves = 0;            ///< statics solves (2 for the handle, more with the anchor corrections)
  double seconds = 0;
  double reference() const; ///< tg_exact for exact_tg, else timoshenko
  double error() const { return deflection / reference() - 1.0; }
};
CantileverResult run_cantilever(const CantileverSpec& spec);
/// Timoshenko–Goodier displacement (u_x, u_y) of the end-loaded cantilever at (x, y), clamped at
/// x = 0 with the vertical element of the end section fixed, load P downwards at x = L.
Eigen::Vector2d tg_displacement(double x, double y, double P, double L, double H, const Moduli2D& e);

// ---------------------------------------------------------------------------------------------
// 4. Large-deflection cantilever vs the elastica

struct ElasticaSpec {
  double slenderness = 20; ///< L/H, L = 1
  int rows = 5;
  Material material{};
  double pin_stiffness = 1e6;
  std::vector<double> alphas{1, 2, 5, 10}; ///< recorded load levels (increasing)
  double max_step = 0.5;                   ///< continuation step in α
  int polish_iterations = 1;               ///< per load step (the continuation needs no more)
};
struct ElasticaPoint {
  double alpha = 0;
  double tip_x = 0, tip_y = 0; ///< FEM tip (middle node of the last column), units of L
  Elastica reference;
  std::vector<Eigen::Vector2d> centerline; ///< FEM middle-row nodes, units of L
  double error_x() const { return tip_x - reference.tip_x; }
  double error_y() const { return tip_y - reference.tip_y; }
  double error() const { return std::hypot(error_x(), error_y()); }
};
struct ElasticaRun {
  int rows = 0, columns = 0, nodes = 0;
  bool converged = false;
  int newton_iterations = 0, load_steps = 0;
  double max_strain = 0; ///< largest |principal stretch − 1| at the last load level (at the clamp's corners)
  double seconds = 0;
  std::vector<ElasticaPoint> points;
};
ElasticaRun run_elastica(const ElasticaSpec& spec);

// ---------------------------------------------------------------------------------------------
// 5. Dynamics

/// A free bar (no handles, loads or gravity), pre-stretched, translating and spinning.
struct FreeBodyRun {
  double h = 0;
  int steps = 0;
  bool converged = false;
  double omega = 0;                 ///< initial spin
  double linear_momentum_error = 0; ///< max_k ‖p_k − p_0‖ / ‖p_0‖
  double identity_error = 0;        ///< max_k |L_k − L_{k−1} − h Σ m v_k × v_{k−1}| / |L_0|
  double angular_momentum_change = 0; ///< (L_end − L_0) / L_0
  double rigid_estimate = 0;        ///< exp(−ω² h T) − 1, the rigid-rotation prediction
  double energy_change = 0;         ///< (E_end − E_0)/E_0, elastic + kinetic
  double max_energy_increase = 0;   ///< max_k (E_k − E_{k−1}) / E_0 (≤ 0 up to round-off expected)
  std::vector<double> time, angular_momentum; ///< L_k / L_0
  double seconds = 0;
};
FreeBodyRun run_free_body(double h, double duration);

/// A stiff bar hanging from a one-node handle at its left end, released from horizontal under gravity.
struct PendulumRun {
  double h = 0;
  int steps = 0;
  bool converged = false;
  std::vector<double> time, energy; ///< (E_k − E_0) / (m g L/2), E = elastic + pins + gravity + kinetic
  double loss_at_period = 0;        ///< −energy at t = T_rigid (first period of the rigid rod)
  double loss_at_end = 0;
  double max_energy_increase = 0;   ///< max_k (E_k − E_{k−1}) / (m g L/2)
  double predicted_loss = 0;        ///< (h/2)∫‖a‖²_M dt of the rigid rod up to T_rigid, / (m g L/2)
  double seconds = 0;
};
struct PendulumSpec {
  double length = 1.0, height = 0.1;
  int columns = 21, rows = 3;
  Material material = Material::neo_hookean(1e7, 1e7);
  double pin_stiffness = 1e8;
  double gravity = 10.0;
  double duration = 4.0;
  int polish_iterations = 1; ///< per step (more changes no reported digit)
};
PendulumRun run_pendulum(double h, const PendulumSpec& spec = {});
/// Period of the rigid L × H plate pivoting about the middle of one end, released from horizontal:
/// 4 √(I/(m g d)) K(sin π/4), I = m (L²/3 + H²/12), d = L/2.
double rigid_pendulum_period(double length, double height, double gravity);
/// Leading-order energy loss of implicit Euler on that rigid pendulum over [0, T], per unit h and
/// in units of m g d: (1/2)(I/(m g d)) ∫₀ᵀ (φ̈² + 5/2 φ̇⁴) dt (docs/validation.md, §5).
double rigid_pendulum_dissipation(double length, double height, double gravity, double T);

} // namespace softmanip::validation
