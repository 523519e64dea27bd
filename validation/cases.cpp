// Validation cases: closed-form references and the FEM runs compared with them (see cases.hpp and
// docs/validation.md for the derivations).

#include "cases.hpp"

#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/material.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>

namespace softmanip::validation {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// splitmix64: a tiny, fully specified generator (std:: distributions differ between libraries).
struct SplitMix {
  std::uint64_t state;
  double uniform() { // [0, 1)
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  double symmetric() { return 2.0 * uniform() - 1.0; }
};

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

double tri_area(const Eigen::VectorXd& X, int a, int b, int c) {
  return 0.5 * cross(node(X, b) - node(X, a), node(X, c) - node(X, a));
}

Eigen::Matrix2d deformation_gradient_of(const Model& model, const Eigen::VectorXd& x, size_t e) {
  const auto& t = model.triangles[e];
  Eigen::Matrix2d Ds;
  Ds.col(0) = node(x, t[1]) - node(x, t[0]);
  Ds.col(1) = node(x, t[2]) - node(x, t[0]);
  return Ds * model.Dm_inv[e];
}

Eigen::VectorXd zero_control(const Model& model) { return Eigen::VectorXd::Zero(model.num_controls()); }

/// The 2D "cross" of a stacked configuration with velocities, Σ m_i (x_i − c) × (v_i − w).
double angular_momentum(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                        const Eigen::Vector2d& c = Eigen::Vector2d::Zero(),
                        const Eigen::Vector2d& w = Eigen::Vector2d::Zero()) {
  double L = 0.0;
  for (int i = 0; i < model.num_nodes; ++i) L += model.mass[i] * cross(node(x, i) - c, node(v, i) - w);
  return L;
}

Eigen::Vector2d linear_momentum(const Model& model, const Eigen::VectorXd& v) {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  for (int i = 0; i < model.num_nodes; ++i) p += model.mass[i] * node(v, i);
  return p;
}

Eigen::Vector2d center_of_mass(const Model& model, const Eigen::VectorXd& x) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (int i = 0; i < model.num_nodes; ++i) c += model.mass[i] * node(x, i);
  return c / model.mass.sum();
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic–geometric mean.
double elliptic_K(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int i = 0; i < 60 && std::abs(a - b) > 1e-16 * a; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return std::numbers::pi / (2.0 * a);
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Closed forms

namespace {
/// The nonlinear closed forms below are neo-Hookean's (independent of src/energy on purpose, so that
/// they test it); they refuse another material rather than silently describe the wrong one.
void require_neo_hookean(const Material& m, const char* what) {
  if (m.model != "neo-hookean")
    throw std::invalid_argument(std::string(what) + ": closed form of the neo-Hookean material, not '" + m.model + "'");
}
} // namespace

double psi(const Eigen::Matrix2d& F, const Material& m) {
  require_neo_hookean(m, "psi");
  const double J = F.determinant();
  if (!(J > 0)) return std::numeric_limits<double>::infinity();
  const double lnJ = std::log(J);
  return 0.5 * m.mu() * (F.squaredNorm() - 2.0) - m.mu() * lnJ + 0.5 * m.kappa() * lnJ * lnJ;
}

Eigen::Matrix2d first_piola(const Eigen::Matrix2d& F, const Material& m) {
  require_neo_hookean(m, "first_piola");
  const double J = F.determinant();
  return m.mu() * F + (m.kappa() * std::log(J) - m.mu()) * F.inverse().transpose();
}

Moduli2D small_strain_moduli(const Material& m) {
  const LameParameters l = make_material_model(m)->small_strain(); // λ = κ for both registered models
  Moduli2D e;
  e.E = 4.0 * l.mu * (l.mu + l.lambda) / (2.0 * l.mu + l.lambda);
  e.nu = l.lambda / (2.0 * l.mu + l.lambda);
  e.G = l.mu;
  return e;
}

double lateral_stretch(double lambda, const Material& m) {
  require_neo_hookean(m, "lateral_stretch");
  // g(l2) = κ ln(λ l2) + μ (l2² − 1) is increasing in l2 > 0, −∞ at 0+, so it has one root.
  auto g = [&](double l2) { return m.kappa() * std::log(lambda * l2) + m.mu() * (l2 * l2 - 1.0); };
  double lo = 1e-12, hi = 1.0;
  while (g(hi) < 0) hi *= 2.0;
  double l2 = 1.0 / std::sqrt(lambda); // initial guess: the incompressible value
  if (!(l2 > lo && l2 < hi)) l2 = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) { // safeguarded Newton
    const double v = g(l2);
    if (v < 0) lo = l2; else hi = l2;
    const double dv = m.kappa() / l2 + 2.0 * m.mu() * l2;
    double next = l2 - v / dv;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - l2) <= 1e-16 * l2) { l2 = next; break; }
    l2 = next;
  }
  return l2;
}

double uniaxial_traction(double lambda, const Material& m) {
  const double l2 = lateral_stretch(lambda, m);
  return m.mu() * (lambda * lambda - l2 * l2) / lambda;
}

namespace {
struct ElasticaState {
  double theta, omega, x, y;
};
ElasticaState elastica_rhs(const ElasticaState& s, double alpha) {
  return {s.omega, -alpha * std::cos(s.theta), std::cos(s.theta), -std::sin(s.theta)};
}
ElasticaState axpy(const ElasticaState& s, double a, const ElasticaState& d) {
  return {s.theta + a * d.theta, s.omega + a * d.omega, s.x + a * d.x, s.y + a * d.y};
}
/// RK4 from s = 0 to 1 with θ'(0) = k0; optionally records the centerline.
ElasticaState integrate_elastica(double alpha, double k0, int steps, std::vector<Eigen::Vector2d>* shape = nullptr,
                                 int shape_points = 0) {
  ElasticaState s{0.0, k0, 0.0, 0.0};
  const double h = 1.0 / steps;
  const int every = shape ? std::max(1, steps / std::max(1, shape_points - 1)) : 0;
  if (shape) shape->push_back({0.0, 0.0});
  for (int i = 0; i < steps; ++i) {
    const ElasticaState k1 = elastica_rhs(s, alpha);
    const ElasticaState k2 = elastica_rhs(axpy(s, 0.5 * h, k1), alpha);
    const ElasticaState k3 = elastica_rhs(axpy(s, 0.5 * h, k2), alpha);
    const ElasticaState k4 = elastica_rhs(axpy(s, h, k3), alpha);
    s.theta += h / 6.0 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta);
    s.omega += h / 6.0 * (k1.omega + 2 * k2.omega + 2 * k3.omega + k4.omega);
    s.x += h / 6.0 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
    s.y += h / 6.0 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y);
    if (shape && (i + 1) % every == 0) shape->push_back({s.x, s.y});
  }
  return s;
}
} // namespace

Elastica solve_elastica(double alpha, int steps, int shape_points) {
  Elastica e;
  e.alpha = alpha;
  if (alpha <= 0) {
    e.tip_x = 1.0;
    for (int i = 0; i < shape_points; ++i) e.shape.push_back({double(i) / (shape_points - 1), 0.0});
    return e;
  }
  // θ'(1) as a function of k0 = θ'(0): −α∫cos θ < 0 at k0 = 0, and k0 − α∫cos θ ≥ 0 at k0 = α.
  double lo = 0.0, hi = alpha;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * alpha; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (integrate_elastica(alpha, mid, steps).omega < 0) lo = mid; else hi = mid;
  }
  e.root_curvature = 0.5 * (lo + hi);
  const ElasticaState s = integrate_elastica(alpha, e.root_curvature, steps, &e.shape, shape_points);
  e.tip_angle = s.theta;
  e.tip_x = s.x;
  e.tip_y = s.y;
  return e;
}

// ---------------------------------------------------------------------------------------------
// Meshes and helpers

Mesh jittered_square(int cells, double size, double jitter, unsigned long long seed) {
  if (cells < 1) throw std::invalid_argument("jittered_square: cells must be ≥ 1");
  SplitMix rng{seed};
  const int n = cells + 1;
  const double h = size / cells;
  Mesh mesh;
  mesh.rest.resize(2 * n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const bool edge_x = (i == 0 || i == cells), edge_y = (j == 0 || j == cells);
      double dx = rng.symmetric() * jitter * h, dy = rng.symmetric() * jitter * h;
      if (edge_x) dx = 0.0; // on a vertical edge: slide along y only
      if (edge_y) dy = 0.0; // on a horizontal edge: slide along x only (corners: both zero)
      node(mesh.rest, i * n + j) = Eigen::Vector2d(i * h + dx, j * h + dy);
    }
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j) {
      const int a = i * n + j, b = (i + 1) * n + j, c = (i + 1) * n + j + 1, d = i * n + j + 1; // CCW
      const bool diag_ac = rng.uniform() < 0.5;
      const std::array<std::array<int, 3>, 2> ac{{{a, b, c}, {a, c, d}}}, bd{{{a, b, d}, {b, c, d}}};
      auto ok = [&](const std::array<std::array<int, 3>, 2>& split) {
        for (const auto& t : split)
          if (!(tri_area(mesh.rest, t[0], t[1], t[2]) > 0.05 * h * h)) return false;
        return true;
      };
      const auto& first = diag_ac ? ac : bd;
      const auto& second = diag_ac ? bd : ac;
      const auto& chosen = ok(first) ? first : second;
      if (!ok(chosen)) throw std::runtime_error("jittered_square: degenerate cell (reduce the jitter)");
      mesh.triangles.push_back(chosen[0]);
      mesh.triangles.push_back(chosen[1]);
    }
  return mesh;
}

std::vector<std::array<int, 2>> boundary_edges(const Mesh& mesh) {
  std::map<std::pair<int, int>, int> count;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<std::array<int, 2>> edges;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (count[{std::min(a, b), std::max(a, b)}] == 1) edges.push_back({a, b});
    }
  return edges;
}

std::vector<Eigen::Vector2d> boundary_weights(const Mesh& mesh, const std::vector<std::array<int, 2>>& edges) {
  std::vector<Eigen::Vector2d> w(mesh.num_nodes(), Eigen::Vector2d::Zero());
  for (const auto& e : edges) {
    const Eigen::Vector2d d = node(mesh.rest, e[1]) - node(mesh.rest, e[0]);
    const Eigen::Vector2d lN(d.y(), -d.x()); // ℓ N: the body is on the left of a → b
    w[e[0]] += 0.5 * lN;
    w[e[1]] += 0.5 * lN;
  }
  return w;
}

std::vector<int> boundary_nodes(const Mesh& mesh) {
  std::vector<int> nodes;
  for (const auto& e : boundary_edges(mesh)) nodes.push_back(e[0]);
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

std::vector<double> parabolic_shear_weights(const std::vector<double>& y, double H) {
  auto tau = [H](double s) { return 1.5 / H * (1.0 - 4.0 * s * s / (H * H)); };
  std::vector<double> f(y.size(), 0.0);
  for (size_t k = 0; k + 1 < y.size(); ++k) {
    const double a = y[k], b = y[k + 1], m = 0.5 * (a + b), l = b - a;
    // Simpson on [a, b] of τ N_a (N_a = 1, ½, 0 at a, m, b) and τ N_b: exact for these cubics.
    f[k] += l / 6.0 * (tau(a) + 4.0 * 0.5 * tau(m));
    f[k + 1] += l / 6.0 * (4.0 * 0.5 * tau(m) + tau(b));
  }
  return f;
}

double max_principal_strain(const Model& model, const Eigen::VectorXd& x) {
  double worst = 0.0;
  for (size_t e = 0; e < model.triangles.size(); ++e) {
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(deformation_gradient_of(model, x, e)).singularValues();
    worst = std::max({worst, std::abs(s[0] - 1.0), std::abs(s[1] - 1.0)});
  }
  return worst;
}

AffineFit fit_affine(const Eigen::VectorXd& rest, const Eigen::VectorXd& x) {
  const int n = static_cast<int>(rest.size() / 2);
  const auto X = rest.reshaped(2, n), Y = x.reshaped(2, n);
  const Eigen::Vector2d Xm = X.rowwise().mean(), Ym = Y.rowwise().mean();
  const Eigen::Matrix2Xd dX = X.colwise() - Xm, dY = Y.colwise() - Ym;
  AffineFit fit;
  fit.F = (dY * dX.transpose()) * (dX * dX.transpose()).inverse();
  fit.c = Ym - fit.F * Xm;
  for (int i = 0; i < n; ++i) fit.residual = std::max(fit.residual, (Y.col(i) - fit.F * X.col(i) - fit.c).norm());
  return fit;
}

NewtonSettings validation_newton_settings() {
  NewtonSettings s;
  s.polish_iterations = 4;
  return s;
}

void add_node_handles(Scene& scene, const std::vector<int>& nodes) {
  for (int n : nodes) scene.handles.push_back(Handle{{n}, node(scene.mesh.rest, n)});
  scene.control = Eigen::VectorXd::Zero(make_control_layout(scene).size());
}

PrescribedReport solve_prescribed(const Model& model, StaticsWorkspace& ws, const std::vector<Eigen::Vector2d>& targets,
                                  Eigen::VectorXd& x, double tolerance, int max_corrections) {
  const int H = model.num_handles();
  if (static_cast<int>(model.pins.size()) != H || static_cast<int>(targets.size()) != H)
    throw std::invalid_argument("solve_prescribed: one single-node handle per target expected");
  for (int k = 0; k < H; ++k)
    if (model.pins[k].handle != k || model.pins[k].offset.norm() != 0.0)
      throw std::invalid_argument("solve_prescribed: handle k must hold exactly pin k, centered on its node");
  Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * H);
  for (int k = 0; k < H; ++k) u.segment<2>(2 * k) = targets[k] - model.handle_centers[k];
  PrescribedReport rep;
  double previous = std::numeric_limits<double>::infinity();
  for (;;) {
    const NewtonReport r = solve_statics(model, u, x, ws, validation_newton_settings());
    ++rep.solves;
    rep.newton_iterations += r.iterations;
    rep.control = u;
    if (!r.converged) {
      rep.message = "statics failed: " + r.message;
      return rep;
    }
    double err = 0.0;
    for (int k = 0; k < H; ++k) err = std::max(err, (node(x, model.pins[k].node) - targets[k]).norm());
    rep.constraint_error = err;
    if (err <= tolerance) {
      rep.converged = true;
      rep.message = "constraints met";
      return rep;
    }
    if (!(err < 0.5 * previous) || rep.solves > max_corrections) {
      rep.message = "anchor corrections stalled";
      return rep;
    }
    previous = err;
    // Uzawa / augmented-Lagrangian step: shift every anchor by minus the node's error.
    for (int k = 0; k < H; ++k) u.segment<2>(2 * k) -= node(x, model.pins[k].node) - targets[k];
  }
}

// ---------------------------------------------------------------------------------------------
// 1. Patch tests

std::vector<PatchCase> patch_cases() {
  auto M = [](double a, double b, double c, double d) {
    Eigen::Matrix2d F;
    F << a, b, c, d;
    return F;
  };
  return {
      {"small stretch diag(1.01, 1)", M(1.01, 0, 0, 1)},
      {"large stretch diag(2, 1)", M(2.0, 0, 0, 1.0)},
      {"simple shear [[1, 0.5], [0, 1]]", M(1, 0.5, 0, 1)},
      {"compression diag(0.6, 1)", M(0.6, 0, 0, 1)},
      {"equibiaxial compression 0.6 I", M(0.6, 0, 0, 0.6)},
      {"rotation 40° × stretch [[1.3, 0.2], [0.2, 0.9]]", rotation(40.0 * std::numbers::pi / 180.0) * M(1.3, 0.2, 0.2, 0.9)},
  };
}

double PatchResult::energy_relative_error() const {
  return std::abs(energy - energy_expected) / std::max(std::abs(energy_expected), 1e-300);
}

Scene patch_scene(const PatchSetup& setup) {
  Scene s;
  s.mesh = jittered_square(setup.cells, 1.0, setup.jitter, setup.seed);
  s.material = setup.material;
  s.density = 1.0;
  s.gravity.setZero();
  s.pin_stiffness = setup.pin_stiffness;
  add_node_handles(s, boundary_nodes(s.mesh));
  validate_scene(s);
  return s;
}

PatchResult run_patch(const PatchCase& c, const PatchSetup& setup) {
  const auto t0 = Clock::now();
  PatchResult res;
  res.name = c.name;
  res.F = c.F;
  const Scene scene = patch_scene(setup);
  const Model model = build_model(scene);
  StaticsWorkspace ws(model);
  res.nodes = model.num_nodes;
  res.triangles = static_cast<int>(model.triangles.size());
  auto exact = [&](int i) -> Eigen::Vector2d { return c.F * node(model.rest, i) + setup.translation; };
  std::vector<Eigen::Vector2d> targets;
  for (const Pin& p : model.pins) targets.push_back(exact(p.node));
  Eigen::VectorXd x = model.rest;
  if (setup.mode == BoundaryMode::exact) {
    const PrescribedReport r = solve_prescribed(model, ws, targets, x);
    res.converged = r.converged;
    res.newton_iterations = r.newton_iterations;
    res.solves = r.solves;
    res.u = r.control;
  } else {
    // Anchors at the exact boundary values: springs (plain) or the library's exact pins.
    Scene solved_scene = scene;
    if (setup.mode == BoundaryMode::pins) solved_scene.pin_mode = PinMode::exact;
    const Model solved = build_model(solved_scene);
    StaticsWorkspace solved_ws(solved);
    Eigen::VectorXd u = zero_control(solved);
    for (int k = 0; k < solved.num_handles(); ++k) u.segment<2>(2 * k) = targets[k] - solved.handle_centers[k];
    const NewtonReport r = solve_statics(solved, u, x, solved_ws, validation_newton_settings());
    res.converged = r.converged;
    res.newton_iterations = r.iterations;
    res.solves = 1;
    res.u = u;
  }
  res.x = x;
  std::vector<bool> on_boundary(model.num_nodes, false);
  for (const Pin& p : model.pins) on_boundary[p.node] = true;
  const auto weights = boundary_weights(scene.mesh, boundary_edges(scene.mesh));
  const Eigen::Matrix2d P = first_piola(c.F, setup.material);
  for (int i = 0; i < model.num_nodes; ++i) {
    const double err = (node(x, i) - exact(i)).norm();
    res.max_displacement = std::max(res.max_displacement, (exact(i) - node(model.rest, i)).norm());
    if (on_boundary[i]) {
      res.boundary_error = std::max(res.boundary_error, err);
      res.predicted_boundary_error = std::max(res.predicted_boundary_error, (P * weights[i]).norm() / setup.pin_stiffness);
    } else {
      res.interior_error = std::max(res.interior_error, err);
    }
  }
  res.energy = elastic_energy(model, x);
  res.energy_expected = 1.0 * psi(c.F, setup.material); // the square has area 1 exactly
  res.seconds = seconds_since(t0);
  return res;
}

// ---------------------------------------------------------------------------------------------
// 2. Uniaxial tension

std::vector<UniaxialPoint> run_uniaxial(const std::vector<double>& lambdas, const UniaxialSetup& setup) {
  Scene s;
  s.mesh = jittered_square(setup.cells, 1.0, setup.jitter, setup.seed);
  s.material = setup.material;
  s.gravity.setZero();
  s.pin_stiffness = setup.soft_pin * setup.material.mu();
  // One soft pin at the node nearest the center removes the translations.
  int center = 0;
  for (int i = 0; i < s.mesh.num_nodes(); ++i)
    if ((node(s.mesh.rest, i) - Eigen::Vector2d(0.5, 0.5)).norm() <
        (node(s.mesh.rest, center) - Eigen::Vector2d(0.5, 0.5)).norm())
      center = i;
  s.handles = {Handle{{center}, node(s.mesh.rest, center)}};
  s.control = Eigen::VectorXd::Zero(3);
  // Consistent loads of the unit traction t = P N with P = e_x ⊗ e_x on the left and right edges.
  std::vector<std::array<int, 2>> loaded;
  for (const auto& e : boundary_edges(s.mesh)) {
    const double xa = node(s.mesh.rest, e[0]).x(), xb = node(s.mesh.rest, e[1]).x();
    if ((xa == 0.0 && xb == 0.0) || (xa == 1.0 && xb == 1.0)) loaded.push_back(e);
  }
  const auto w = boundary_weights(s.mesh, loaded);
  for (int i = 0; i < s.mesh.num_nodes(); ++i)
    if (w[i].x() != 0.0) s.loads.push_back(Load{i, Eigen::Vector2d(w[i].x(), 0.0)});
  validate_scene(s);
  Model model = build_model(s);
  const Eigen::VectorXd unit_force = model.external_force;
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  const Eigen::VectorXd u = zero_control(model);
  std::vector<UniaxialPoint> out;
  // From the largest load down, each level warm-started from the one before: at rest the Hessian
  // is singular in the rotation about the pin (only the stress makes that rotation stiff, by
  // P₁₁Hλ), so a solve from rest leaves a round-off-dependent rotation that a small load cannot
  // remove within the tolerance (measured: 8e-6 rad, stretch error 3e-11, at λ − 1 = 1e-6).
  std::vector<double> order(lambdas.rbegin(), lambdas.rend());
  for (double lambda : order) {
    UniaxialPoint p;
    p.lambda = lambda;
    p.lambda2 = lateral_stretch(lambda, setup.material);
    p.traction = uniaxial_traction(lambda, setup.material);
    model.external_force = p.traction * unit_force;
    const NewtonReport r = solve_statics(model, u, x, ws, validation_newton_settings());
    p.converged = r.converged;
    p.iterations = r.iterations;
    const AffineFit fit = fit_affine(model.rest, x);
    // The stretches from the right stretch tensor U of the polar decomposition F = R U,
    // U = (C + √det C · I)/√(tr C + 2√det C), C = FᵀF, and the rotation R apart.
    const Eigen::Matrix2d C = fit.F.transpose() * fit.F;
    const double sdet = std::sqrt(C.determinant());
    const Eigen::Matrix2d U = (C + sdet * Eigen::Matrix2d::Identity()) / std::sqrt(C.trace() + 2.0 * sdet);
    p.lambda_fem = U(0, 0);
    p.lambda2_fem = U(1, 1);
    p.shear_fem = std::abs(U(0, 1));
    p.rotation = std::atan2(fit.F(1, 0) - fit.F(0, 1), fit.F(0, 0) + fit.F(1, 1));
    p.inhomogeneity = fit.residual;
    p.pin_reaction = model.pin_stiffness * (node(x, center) - node(model.rest, center)).norm() / (p.traction * 1.0);
    out.push_back(p);
  }
  std::reverse(out.begin(), out.end()); // in the order asked
  return out;
}

// ---------------------------------------------------------------------------------------------
// 3. Small-deflection cantilevers

Eigen::Vector2d tg_displacement(double x, double y, double P, double L, double H, const Moduli2D& e) {
  const double I = H * H * H / 12.0, c = 0.5 * H, E = e.E, nu = e.nu, G = e.G;
  const double ux = P * (L * x - 0.5 * x * x) * y / (E * I) - nu * P * y * y * y / (6.0 * E * I) +
                    P * y * y * y / (6.0 * I * G);
  const double uy = -nu * P * (L - x) * y * y / (2.0 * E * I) - P * (0.5 * L * x * x - x * x * x / 6.0) / (E * I) -
                    P * c * c * x / (2.0 * I * G);
  return {ux, uy};
}

double CantileverResult::reference() const { return tg_exact > 0 ? tg_exact : timoshenko; }

CantileverResult run_cantilever(const CantileverSpec& spec) {
  const auto t0 = Clock::now();
  CantileverResult res;
  const double L = spec.length, H = spec.height;
  const int rows = spec.rows;
  const int columns = static_cast<int>(std::lround((rows - 1) * L / H)) + 1;
  const BarSpec bar{L, H, columns, rows, Eigen::Vector2d(0.0, -0.5 * H)};
  const Moduli2D e = small_strain_moduli(spec.material);
  const double I = H * H * H / 12.0, A = H, k_shear = 5.0 / 6.0;
  res.rows = rows;
  res.columns = columns;
  res.h = L / (columns - 1);

  Scene s;
  s.mesh = make_bar(bar);
  s.material = spec.material;
  s.density = 1.0;
  s.gravity.setZero();
  s.pin_stiffness = spec.pin_stiffness;
  std::vector<int> clamp;
  for (int r = 0; r < rows; ++r) clamp.push_back(bar_node(bar, r, 0));
  if (spec.clamp == CantileverClamp::handle) {
    s.handles = {Handle{clamp, node(s.mesh.rest, bar_node(bar, rows / 2, 0))}};
    s.control = Eigen::VectorXd::Zero(3);
  } else {
    add_node_handles(s, clamp);
  }
  if (spec.load == CantileverLoad::tip) {
    res.load = spec.deflection_ratio * L * 3.0 * e.E * I / (L * L * L);
    res.euler_bernoulli = res.load * L * L * L / (3.0 * e.E * I);
    res.timoshenko = res.euler_bernoulli + res.load * L / (k_shear * e.G * A);
    if (spec.clamp == CantileverClamp::exact_tg) res.tg_exact = res.euler_bernoulli + 3.0 * res.load * L / (2.0 * e.G * H);
    std::vector<double> y;
    for (int r = 0; r < rows; ++r) y.push_back(node(s.mesh.rest, bar_node(bar, r, columns - 1)).y());
    const auto f = parabolic_shear_weights(y, H);
    for (int r = 0; r < rows; ++r) s.loads.push_back(Load{bar_node(bar, r, columns - 1), Eigen::Vector2d(0.0, -res.load * f[r])});
  } else {
    if (spec.clamp == CantileverClamp::exact_tg) throw std::invalid_argument("exact_tg needs the tip load");
    res.load = spec.deflection_ratio * L * 8.0 * e.E * I / (L * L * L * L); // q = ρ g H
    s.gravity = Eigen::Vector2d(0.0, -res.load / (s.density * H));
    res.euler_bernoulli = res.load * L * L * L * L / (8.0 * e.E * I);
    res.timoshenko = res.euler_bernoulli + res.load * L * L / (2.0 * k_shear * e.G * A);
  }
  validate_scene(s);
  Model model = build_model(s);
  const Eigen::VectorXd force = model.external_force;
  StaticsWorkspace ws(model);
  res.nodes = model.num_nodes;
  const int tip = bar_node(bar, rows / 2, columns - 1);

  // Solve for +load and −load; the odd part is the linear response up to O(load³).
  Eigen::VectorXd xs[2];
  res.converged = true;
  for (int sign_index = 0; sign_index < 2; ++sign_index) {
    const double sign = sign_index == 0 ? 1.0 : -1.0;
    model.external_force = sign * force;
    Eigen::VectorXd x = model.rest;
    if (spec.clamp == CantileverClamp::handle) {
      const NewtonReport r = solve_statics(model, zero_control(model), x, ws, validation_newton_settings());
      res.converged = res.converged && r.converged;
      res.newton_iterations += r.iterations;
      ++res.solves;
    } else {
      std::vector<Eigen::Vector2d> targets;
      for (int n : clamp) {
        Eigen::Vector2d X = node(model.rest, n);
        if (spec.clamp == CantileverClamp::exact_tg) X += tg_displacement(X.x(), X.y(), sign * res.load, L, H, e);
        targets.push_back(X);
      }
      const PrescribedReport r = solve_prescribed(model, ws, targets, x);
      res.converged = res.converged && r.converged;
      res.newton_iterations += r.newton_iterations;
      res.solves += r.solves;
    }
    xs[sign_index] = x;
  }
  const double uy_plus = xs[0][2 * tip + 1] - model.rest[2 * tip + 1];
  const double uy_minus = xs[1][2 * tip + 1] - model.rest[2 * tip + 1];
  res.deflection = -(uy_plus - uy_minus) / 2.0;
  res.even_part = std::abs(uy_plus + uy_minus) / 2.0 / std::abs(res.deflection);
  if (spec.clamp == CantileverClamp::exact_tg) {
    double err = 0, ref = 0;
    for (int i = 0; i < model.num_nodes; ++i) {
      const Eigen::Vector2d X = node(model.rest, i);
      const Eigen::Vector2d u_fem = (node(xs[0], i) - node(xs[1], i)) / 2.0;
      const Eigen::Vector2d u_ref = tg_displacement(X.x(), X.y(), res.load, L, H, e);
      err = std::max(err, (u_fem - u_ref).norm());
      ref = std::max(ref, u_ref.norm());
    }
    res.max_nodal_error = err / ref;
  }
  res.seconds = seconds_since(t0);
  return res;
}

// ---------------------------------------------------------------------------------------------
// 4. Elastica

ElasticaRun run_elastica(const ElasticaSpec& spec) {
  const auto t0 = Clock::now();
  ElasticaRun run;
  const double L = 1.0, H = L / spec.slenderness;
  const int rows = spec.rows;
  const int columns = static_cast<int>(std::lround((rows - 1) * spec.slenderness)) + 1;
  const BarSpec bar{L, H, columns, rows, Eigen::Vector2d(0.0, -0.5 * H)};
  const Moduli2D e = small_strain_moduli(spec.material);
  const double EI = e.E * H * H * H / 12.0;
  run.rows = rows;
  run.columns = columns;

  Scene s;
  s.mesh = make_bar(bar);
  s.material = spec.material;
  s.gravity.setZero();
  s.pin_stiffness = spec.pin_stiffness;
  std::vector<int> clamp;
  for (int r = 0; r < rows; ++r) clamp.push_back(bar_node(bar, r, 0));
  s.handles = {Handle{clamp, node(s.mesh.rest, bar_node(bar, rows / 2, 0))}};
  s.control = Eigen::VectorXd::Zero(3);
  std::vector<double> y;
  for (int r = 0; r < rows; ++r) y.push_back(node(s.mesh.rest, bar_node(bar, r, columns - 1)).y());
  const auto f = parabolic_shear_weights(y, H);
  for (int r = 0; r < rows; ++r) s.loads.push_back(Load{bar_node(bar, r, columns - 1), Eigen::Vector2d(0.0, -f[r])});
  validate_scene(s);
  Model model = build_model(s);
  const Eigen::VectorXd unit = model.external_force;
  StaticsWorkspace ws(model);
  run.nodes = model.num_nodes;
  const Eigen::VectorXd u = zero_control(model);
  const int tip = bar_node(bar, rows / 2, columns - 1);

  NewtonSettings settings = validation_newton_settings();
  settings.polish_iterations = spec.polish_iterations;
  Eigen::VectorXd x = model.rest;
  double alpha = 0.0, step = spec.max_step;
  run.converged = true;
  for (double target : spec.alphas) {
    while (alpha < target) {
      const double next = std::min(target, alpha + step);
      model.external_force = next * EI / (L * L) * unit;
      Eigen::VectorXd trial = x;
      const NewtonReport r = solve_statics(model, u, trial, ws, settings);
      run.newton_iterations += r.iterations;
      if (!r.converged) {
        step *= 0.5;
        if (step < 1e-3) {
          run.converged = false;
          run.seconds = seconds_since(t0);
          return run;
        }
        continue;
      }
      ++run.load_steps;
      x = trial;
      alpha = next;
      step = std::min(spec.max_step, 2.0 * step);
    }
    ElasticaPoint p;
    p.alpha = target;
    p.tip_x = x[2 * tip] / L;
    p.tip_y = x[2 * tip + 1] / L;
    p.reference = solve_elastica(target);
    for (int c = 0; c < columns; ++c) p.centerline.push_back(node(x, bar_node(bar, rows / 2, c)) / L);
    run.points.push_back(p);
  }
  run.max_strain = max_principal_strain(model, x);
  run.seconds = seconds_since(t0);
  return run;
}

// ---------------------------------------------------------------------------------------------
// 5. Dynamics

FreeBodyRun run_free_body(double h, double duration) {
  const auto t0 = Clock::now();
  FreeBodyRun run;
  run.h = h;
  Scene s = default_scene();
  s.handles.clear();
  s.control.resize(0);
  s.gravity.setZero();
  s.features.clear();
  s.targets.clear();
  validate_scene(s);
  const Model model = build_model(s);
  StaticsWorkspace ws(model);
  DynamicsState state = rest_state(model);
  const Eigen::Vector2d c0 = center_of_mass(model, model.rest);
  Eigen::Matrix2d stretch;
  stretch << 1.05, 0.0, 0.0, 0.97;
  const Eigen::Vector2d V(0.3, -0.1);
  run.omega = 2.0;
  for (int i = 0; i < model.num_nodes; ++i) {
    const Eigen::Vector2d r = stretch * (node(model.rest, i) - c0);
    node(state.x, i) = c0 + r;
    node(state.v, i) = V + run.omega * Eigen::Vector2d(-r.y(), r.x());
  }
  const Eigen::VectorXd u(0);
  const Energy energy(model, ws.layout, u, nullptr, term_elastic);
  auto total_energy = [&](const DynamicsState& st) { return energy.value(st.x) + kinetic_energy(model, st.v); };
  auto L_cm = [&](const DynamicsState& st) {
    return angular_momentum(model, st.x, st.v, center_of_mass(model, st.x), linear_momentum(model, st.v) / model.mass.sum());
  };
  const Eigen::Vector2d p0 = linear_momentum(model, state.v);
  const double L0 = L_cm(state), E0 = total_energy(state);
  run.steps = static_cast<int>(std::lround(duration / h));
  run.time.push_back(0.0);
  run.angular_momentum.push_back(1.0);
  run.converged = true;
  double E_prev = E0;
  for (int k = 1; k <= run.steps; ++k) {
    const DynamicsState previous = state;
    const NewtonReport r = step_implicit_euler(model, u, h, state, ws, validation_newton_settings());
    if (!r.converged) {
      run.converged = false;
      break;
    }
    run.linear_momentum_error = std::max(run.linear_momentum_error, (linear_momentum(model, state.v) - p0).norm() / p0.norm());
    const double dL = angular_momentum(model, state.x, state.v) - angular_momentum(model, previous.x, previous.v);
    double predicted = 0.0;
    for (int i = 0; i < model.num_nodes; ++i) predicted += h * model.mass[i] * cross(node(state.v, i), node(previous.v, i));
    run.identity_error = std::max(run.identity_error, std::abs(dL - predicted) / std::abs(L0));
    const double E = total_energy(state);
    run.max_energy_increase = std::max(run.max_energy_increase, (E - E_prev) / E0);
    E_prev = E;
    run.time.push_back(k * h);
    run.angular_momentum.push_back(L_cm(state) / L0);
  }
  run.angular_momentum_change = run.angular_momentum.back() - 1.0;
  run.energy_change = (E_prev - E0) / E0;
  run.rigid_estimate = 1.0 / std::sqrt(1.0 + 2.0 * run.omega * run.omega * h * duration) - 1.0;
  run.seconds = seconds_since(t0);
  return run;
}

double rigid_pendulum_period(double length, double height, double gravity) {
  const double I_over_m = length * length / 3.0 + height * height / 12.0, d = 0.5 * length;
  return 4.0 * std::sqrt(I_over_m / (gravity * d)) * elliptic_K(std::sin(std::numbers::pi / 4.0));
}

double rigid_pendulum_dissipation(double length, double height, double gravity, double T) {
  const double I_over_m = length * length / 3.0 + height * height / 12.0, d = 0.5 * length;
  const double w2 = gravity * d / I_over_m; // φ̈ = w2 cos φ, φ measured down from the horizontal
  const int n = 200000;
  const double dt = T / n;
  double phi = 0.0, omega = 0.0, integral = 0.0;
  auto integrand = [&](double p, double o) {
    const double acc = w2 * std::cos(p);
    return acc * acc + 2.5 * o * o * o * o;
  };
  double previous = integrand(phi, omega);
  for (int i = 0; i < n; ++i) {
    auto f = [&](double p, double o) { return std::array<double, 2>{o, w2 * std::cos(p)}; };
    const auto k1 = f(phi, omega);
    const auto k2 = f(phi + 0.5 * dt * k1[0], omega + 0.5 * dt * k1[1]);
    const auto k3 = f(phi + 0.5 * dt * k2[0], omega + 0.5 * dt * k2[1]);
    const auto k4 = f(phi + dt * k3[0], omega + dt * k3[1]);
    phi += dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]);
    omega += dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]);
    const double current = integrand(phi, omega);
    integral += 0.5 * dt * (previous + current);
    previous = current;
  }
  // (h/2) I ∫(φ̈² + 5/2 φ̇⁴) dt over m g d, per unit h.
  return 0.5 * I_over_m / (gravity * d) * integral;
}

PendulumRun run_pendulum(double h, const PendulumSpec& spec) {
  const auto t0 = Clock::now();
  PendulumRun run;
  run.h = h;
  const BarSpec bar{spec.length, spec.height, spec.columns, spec.rows, Eigen::Vector2d(0.0, -0.5 * spec.height)};
  Scene s;
  s.mesh = make_bar(bar);
  s.material = spec.material;
  s.density = 1.0;
  s.gravity = Eigen::Vector2d(0.0, -spec.gravity);
  s.pin_stiffness = spec.pin_stiffness;
  const int pivot = bar_node(bar, spec.rows / 2, 0);
  s.handles = {Handle{{pivot}, node(s.mesh.rest, pivot)}};
  s.control = Eigen::VectorXd::Zero(3);
  validate_scene(s);
  const Model model = build_model(s);
  StaticsWorkspace ws(model);
  const Eigen::VectorXd u = zero_control(model);
  const Energy potential(model, ws.layout, u, nullptr, term_elastic | term_pins | term_external);
  DynamicsState state = rest_state(model);
  auto mechanical = [&](const DynamicsState& st) { return potential.value(st.x) + kinetic_energy(model, st.v); };
  const double E_ref = model.mass.sum() * spec.gravity * 0.5 * spec.length;
  const double E0 = mechanical(state);
  const double T_rigid = rigid_pendulum_period(spec.length, spec.height, spec.gravity);
  const int k_period = static_cast<int>(std::lround(T_rigid / h));
  run.steps = static_cast<int>(std::lround(spec.duration / h));
  run.time.push_back(0.0);
  run.energy.push_back(0.0);
  run.converged = true;
  double E_prev = E0;
  NewtonSettings settings = validation_newton_settings();
  settings.polish_iterations = spec.polish_iterations;
  for (int k = 1; k <= run.steps; ++k) {
    const NewtonReport r = step_implicit_euler(model, u, h, state, ws, settings);
    if (!r.converged) {
      run.converged = false;
      break;
    }
    const double E = mechanical(state);
    run.max_energy_increase = std::max(run.max_energy_increase, (E - E_prev) / E_ref);
    E_prev = E;
    run.time.push_back(k * h);
    run.energy.push_back((E - E0) / E_ref);
    if (k == k_period) run.loss_at_period = -(E - E0) / E_ref;
  }
  run.loss_at_end = -run.energy.back();
  run.predicted_loss = h * rigid_pendulum_dissipation(spec.length, spec.height, spec.gravity, k_period * h);
  run.seconds = seconds_since(t0);
  return run;
}

} // namespace softmanip::validation
