#include "softmanip/core/model.hpp"

#include "softmanip/core/material_info.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace softmanip {

namespace {
/// The density of `mat` through the registry's `make` (the core never includes the densities).
std::shared_ptr<const MaterialModel> make_density(const Material& mat, const std::string& path) {
  validate_material(mat, path);
  return mat.info()->make(mat);
}
} // namespace

double Model::stiffness_scale() const { return material.stiffness_scale(); }

Model build_model(const Scene& scene) {
  Model m;
  const Mesh& mesh = scene.mesh;
  m.num_nodes = mesh.num_nodes();
  m.rest = mesh.rest;
  m.triangles = mesh.triangles;
  m.material = scene.material;
  m.material_model = make_density(scene.material, "/material");
  if (!scene.regions.empty()) {
    m.triangle_region.assign(mesh.triangles.size(), 0);
    for (std::size_t r = 0; r < scene.regions.size(); ++r) {
      const MaterialRegion& region = scene.regions[r];
      m.region_materials.push_back(region.material);
      m.region_models.push_back(make_density(region.material, "/materials/" + std::to_string(r)));
      for (const int t : region.triangles) m.triangle_region[static_cast<std::size_t>(t)] = static_cast<int>(r + 1);
    }
  }
  m.pin_stiffness = scene.pin_stiffness;
  m.pin_mode = scene.pin_mode;
  m.mass = Eigen::VectorXd::Zero(m.num_nodes);
  m.stiffness_weight = Eigen::VectorXd::Zero(m.num_nodes);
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
    // ∇N_1, ∇N_2 are the rows of Dm⁻¹ and ∇N_0 = −(∇N_1 + ∇N_2) (F = Ds Dm⁻¹).
    const Eigen::Matrix2d& Di = m.Dm_inv.back();
    const Eigen::Vector2d g1 = Di.row(0).transpose(), g2 = Di.row(1).transpose();
    m.stiffness_weight[t[0]] += A * (g1 + g2).squaredNorm();
    m.stiffness_weight[t[1]] += A * g1.squaredNorm();
    m.stiffness_weight[t[2]] += A * g2.squaredNorm();
  }
  if (!mesh.triangles.empty())
    m.element_size = std::sqrt(std::accumulate(m.area.begin(), m.area.end(), 0.0) / mesh.triangles.size());
  m.external_force = Eigen::VectorXd::Zero(2 * m.num_nodes);
  for (int i = 0; i < m.num_nodes; ++i) node(m.external_force, i) = m.mass[i] * scene.gravity;
  for (const Load& l : scene.loads) node(m.external_force, l.node) += l.force;
  for (int h = 0; h < scene.num_handles(); ++h) {
    const Handle& handle = scene.handles[h];
    m.handle_centers.push_back(handle.center);
    for (int n : handle.nodes) m.pins.push_back({n, h, node(m.rest, n) - handle.center});
  }
  m.actuators = make_actuators(scene);
  m.actuator_specs = scene.actuators;
  m.controls = make_control_layout(scene);
  m.node_pin.assign(m.num_nodes, -1);
  for (size_t j = m.pins.size(); j-- > 0;) m.node_pin[m.pins[j].node] = static_cast<int>(j);
  for (size_t e = 0; e < m.triangles.size(); ++e)
    for (int a = 0; a < 3; ++a)
      if (m.node_pin[m.triangles[e][a]] >= 0) {
        m.pin_triangles.push_back(static_cast<int>(e));
        break;
      }
  return m;
}

double wrap_angle(double theta) {
  constexpr double pi = 3.14159265358979323846;
  double r = std::remainder(theta, 2.0 * pi); // in [−π, π]
  if (r <= -pi) r += 2.0 * pi;
  return r;
}

StretchExtremes principal_stretch_extremes(const Model& model, const Eigen::VectorXd& x) {
  StretchExtremes s;
  for (size_t t = 0; t < model.triangles.size(); ++t) {
    const auto& tri = model.triangles[t];
    Eigen::Matrix2d Ds;
    Ds.col(0) = node(x, tri[1]) - node(x, tri[0]);
    Ds.col(1) = node(x, tri[2]) - node(x, tri[0]);
    const Eigen::Matrix2d F = Ds * model.Dm_inv[t];
    // Singular values of a 2×2 matrix in closed form: σ = q ± r.
    const double e = 0.5 * (F(0, 0) + F(1, 1)), f = 0.5 * (F(0, 0) - F(1, 1));
    const double g = 0.5 * (F(1, 0) + F(0, 1)), h = 0.5 * (F(1, 0) - F(0, 1));
    const double q = std::hypot(e, h), r = std::hypot(f, g);
    const double s1 = q + r, s2 = std::abs(q - r);
    if (s.max_triangle < 0 || s1 > s.max_stretch) s.max_stretch = s1, s.max_triangle = static_cast<int>(t);
    if (s.min_triangle < 0 || s2 < s.min_stretch) s.min_stretch = s2, s.min_triangle = static_cast<int>(t);
  }
  return s;
}

HessianLayout make_hessian_layout(const Model& model) {
  const int n = model.num_dofs();
  // The pattern follows from node adjacency: dofs of nodes p ≤ q that share a triangle couple as a
  // 2×2 block. Build each node's sorted list of neighbours q ≥ p (itself included), then write the
  // CSC arrays column by column directly (no triplets, no sort of 21·T entries: 10× faster at 100k
  // triangles than setFromTriplets, which mattered for a first solve).
  // The lists are one array in CSR form (counted, then filled): one allocation, not one per node.
  const int nodes = model.num_nodes;
  std::vector<int> first(static_cast<size_t>(nodes) + 1, 0);
  const auto for_each_pair = [&](auto&& visit) {
    for (int p = 0; p < nodes; ++p) visit(p, p); // every dof has its diagonal
    for (const auto& t : model.triangles)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          if (t[a] < t[b]) visit(t[a], t[b]);
    for (const auto& actuator : model.actuators) // an actuator element couples all nodes of its stencil
      for (int e = 0; e < actuator->num_elements(); ++e)
        for (int p : actuator->element_nodes(e))
          for (int q : actuator->element_nodes(e))
            if (p < q) visit(p, q);
  };
  for_each_pair([&](int p, int) { ++first[p + 1]; });
  for (int p = 0; p < nodes; ++p) first[p + 1] += first[p];
  std::vector<int> neighbours(static_cast<size_t>(first[nodes])), fill(first.begin(), first.end() - 1);
  for_each_pair([&](int p, int q) { neighbours[fill[p]++] = q; });
  // Sorted and made unique per node (in parallel: independent ranges), then compacted in order.
  std::vector<int> count(static_cast<size_t>(nodes));
  tbb::parallel_for(tbb::blocked_range<int>(0, nodes, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int p = r.begin(); p != r.end(); ++p) {
      int* b = neighbours.data() + first[p];
      int* e = neighbours.data() + first[p + 1];
      std::sort(b, e);
      count[p] = static_cast<int>(std::unique(b, e) - b);
    }
  });
  std::vector<int> outer(n + 1, 0), inner;
  inner.reserve(8 * static_cast<size_t>(n));
  for (int p = 0; p < nodes; ++p) {
    const int* nb = neighbours.data() + first[p];
    for (int d = 0; d < 2; ++d) { // column 2p + d holds rows ≥ 2p + d
      for (int k = 0; k < count[p]; ++k)
        for (int e = 0; e < 2; ++e)
          if (2 * nb[k] + e >= 2 * p + d) inner.push_back(2 * nb[k] + e);
      outer[2 * p + d + 1] = static_cast<int>(inner.size());
    }
  }
  HessianLayout L;
  L.matrix.resize(n, n);
  L.matrix.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), L.matrix.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), L.matrix.innerIndexPtr());
  std::fill(L.matrix.valuePtr(), L.matrix.valuePtr() + L.matrix.nonZeros(), 0.0);
  assert(L.matrix.isCompressed());
  auto slot = [&](int row, int col) {
    const int* begin = inner.data() + outer[col];
    const int* end = inner.data() + outer[col + 1];
    const int* it = std::lower_bound(begin, end, row);
    assert(it != end && *it == row);
    return static_cast<int>(it - inner.data());
  };
  auto dof = [](const std::array<int, 3>& t, int a) { return 2 * t[a / 2] + a % 2; };
  L.diagonal_slots.resize(n);
  for (int i = 0; i < n; ++i) L.diagonal_slots[i] = slot(i, i);
  L.triangle_slots.resize(model.triangles.size());
  // 21 binary searches per triangle, independent of each other: in parallel (same result).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, model.triangles.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t e = r.begin(); e != r.end(); ++e) {
                        int k = 0;
                        for (int a = 0; a < 6; ++a)
                          for (int b = 0; b <= a; ++b) {
                            const int ga = dof(model.triangles[e], a), gb = dof(model.triangles[e], b);
                            L.triangle_slots[e][k++] = slot(std::max(ga, gb), std::min(ga, gb));
                          }
                      }
                    });
  L.actuator_slots.resize(model.actuators.size());
  for (size_t a = 0; a < model.actuators.size(); ++a) {
    const Actuator& act = *model.actuators[a];
    L.actuator_slots[a].resize(act.num_elements());
    for (int e = 0; e < act.num_elements(); ++e) {
      const std::vector<int>& nodes = act.element_nodes(e);
      const int s = 2 * static_cast<int>(nodes.size());
      std::vector<int>& slots = L.actuator_slots[a][e];
      slots.assign(static_cast<size_t>(s) * s, -1);
      for (int i = 0; i < s; ++i)
        for (int j = 0; j < s; ++j) {
          const int gi = 2 * nodes[i / 2] + i % 2, gj = 2 * nodes[j / 2] + j % 2;
          if (gi >= gj) slots[static_cast<size_t>(i) * s + j] = slot(gi, gj);
        }
    }
  }
  if (model.pin_mode == PinMode::exact) {
    auto pinned = [&](int dof) { return model.node_pin[dof / 2] >= 0; };
    for (int col = 0; col < n; ++col)
      for (int k = outer[col]; k < outer[col + 1]; ++k)
        if (inner[k] != col && (pinned(col) || pinned(inner[k]))) L.pinned_offdiagonal_slots.push_back(k);
  }
  return L;
}

} // namespace softmanip
