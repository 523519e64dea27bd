#include "softmanip/model.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <cmath>

namespace softmanip {

Model build_model(const Scene& scene) {
  Model m;
  const Mesh& mesh = scene.mesh;
  m.num_nodes = mesh.num_nodes();
  m.rest = mesh.rest;
  m.triangles = mesh.triangles;
  m.material = scene.material;
  m.pin_stiffness = scene.pin_stiffness;
  m.mass = Eigen::VectorXd::Zero(m.num_nodes);
  m.Dm_inv.reserve(mesh.triangles.size());
  m.area.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    Eigen::Matrix2d Dm;
    Dm.col(0) = node(m.rest, t[1]) - node(m.rest, t[0]);
    Dm.col(1) = node(m.rest, t[2]) - node(m.rest, t[0]);
    const double A = 0.5 * Dm.determinant();
    assert(A > 0 && "rest triangles are counter-clockwise (validate_scene)");
    m.Dm_inv.push_back(Dm.inverse());
    m.area.push_back(A);
    for (int k = 0; k < 3; ++k) m.mass[t[k]] += scene.density * A / 3.0;
  }
  m.external_force = Eigen::VectorXd::Zero(2 * m.num_nodes);
  for (int i = 0; i < m.num_nodes; ++i) node(m.external_force, i) = m.mass[i] * scene.gravity;
  for (const Load& l : scene.loads) node(m.external_force, l.node) += l.force;
  for (int h = 0; h < scene.num_handles(); ++h) {
    const Handle& handle = scene.handles[h];
    m.handle_centers.push_back(handle.center);
    for (int n : handle.nodes) m.pins.push_back({n, h, node(m.rest, n) - handle.center});
  }
  return m;
}

Eigen::Matrix2d rotation(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}

Eigen::VectorXd pin_anchors(const Model& model, const Eigen::VectorXd& u) {
  const int H = model.num_handles();
  assert(u.size() == 3 * H);
  std::vector<Eigen::Matrix2d> R(H);
  for (int h = 0; h < H; ++h) R[h] = rotation(u[2 * H + h]);
  Eigen::VectorXd p(2 * model.pins.size());
  for (size_t j = 0; j < model.pins.size(); ++j) {
    const Pin& pin = model.pins[j];
    p.segment<2>(2 * j) = model.handle_centers[pin.handle] + u.segment<2>(2 * pin.handle) + R[pin.handle] * pin.offset;
  }
  return p;
}

Eigen::MatrixXd pin_anchors_jacobian(const Model& model, const Eigen::VectorXd& u) {
  const int H = model.num_handles();
  assert(u.size() == 3 * H);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * model.pins.size(), 3 * H);
  for (size_t j = 0; j < model.pins.size(); ++j) {
    const Pin& pin = model.pins[j];
    const double th = u[2 * H + pin.handle];
    Eigen::Matrix2d dR; // dR/dθ = [[−s, −c], [c, −s]]
    dR << -std::sin(th), -std::cos(th), std::cos(th), -std::sin(th);
    J.block<2, 2>(2 * j, 2 * pin.handle).setIdentity();
    J.block<2, 1>(2 * j, 2 * H + pin.handle) = dR * pin.offset;
  }
  return J;
}

HessianLayout make_hessian_layout(const Model& model) {
  const int n = model.num_dofs();
  // Collect (row ≥ col) pairs: every dof's diagonal plus the lower triangle of each element's 6×6.
  std::vector<Eigen::Triplet<double>> trips;
  trips.reserve(n + 21 * model.triangles.size());
  for (int i = 0; i < n; ++i) trips.emplace_back(i, i, 0.0);
  auto dof = [](const std::array<int, 3>& t, int a) { return 2 * t[a / 2] + a % 2; };
  for (const auto& t : model.triangles)
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b <= a; ++b) {
        const int ga = dof(t, a), gb = dof(t, b);
        trips.emplace_back(std::max(ga, gb), std::min(ga, gb), 0.0);
      }
  HessianLayout L;
  L.matrix.resize(n, n);
  L.matrix.setFromTriplets(trips.begin(), trips.end());
  L.matrix.makeCompressed();
  const int* outer = L.matrix.outerIndexPtr();
  const int* inner = L.matrix.innerIndexPtr();
  auto slot = [&](int row, int col) {
    const int* begin = inner + outer[col];
    const int* end = inner + outer[col + 1];
    const int* it = std::lower_bound(begin, end, row);
    assert(it != end && *it == row);
    return static_cast<int>(it - inner);
  };
  L.diagonal_slots.resize(n);
  for (int i = 0; i < n; ++i) L.diagonal_slots[i] = slot(i, i);
  L.triangle_slots.resize(model.triangles.size());
  for (size_t e = 0; e < model.triangles.size(); ++e) {
    int k = 0;
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b <= a; ++b) {
        const int ga = dof(model.triangles[e], a), gb = dof(model.triangles[e], b);
        L.triangle_slots[e][k++] = slot(std::max(ga, gb), std::min(ga, gb));
      }
  }
  std::fill(L.matrix.valuePtr(), L.matrix.valuePtr() + L.matrix.nonZeros(), 0.0);
  return L;
}

} // namespace softmanip
