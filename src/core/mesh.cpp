#include "softmanip/core/mesh.hpp"

#include <algorithm>
#include <cassert>
#include <stdexcept>
#include <string>
#include <map>

namespace softmanip {

Mesh make_bar(const BarSpec& bar) {
  if (bar.columns < 2 || bar.rows < 2 || static_cast<long long>(bar.columns) * bar.rows > kMaxBarNodes)
    throw std::invalid_argument("make_bar: a bar needs 2 to " + std::to_string(kMaxBarNodes) +
                                " nodes with at least 2 columns and 2 rows, got " + std::to_string(bar.columns) +
                                " × " + std::to_string(bar.rows));
  Mesh mesh;
  mesh.rest.resize(2 * bar.columns * bar.rows);
  const double dx = bar.length / (bar.columns - 1);
  const double dy = bar.height / (bar.rows - 1);
  for (int c = 0; c < bar.columns; ++c)
    for (int r = 0; r < bar.rows; ++r)
      node(mesh.rest, bar_node(bar, r, c)) = bar.origin + Eigen::Vector2d(c * dx, r * dy);
  mesh.triangles.reserve(2 * (bar.columns - 1) * (bar.rows - 1));
  for (int c = 0; c + 1 < bar.columns; ++c)
    for (int r = 0; r + 1 < bar.rows; ++r) {
      // Cell corners; the diagonal runs from (r, c) to (r+1, c+1). Both triangles are CCW.
      const int a = bar_node(bar, r, c), b = bar_node(bar, r, c + 1);
      const int d = bar_node(bar, r + 1, c + 1), e = bar_node(bar, r + 1, c);
      mesh.triangles.push_back({a, b, d});
      mesh.triangles.push_back({a, d, e});
    }
  return mesh;
}

double signed_area(const Eigen::VectorXd& x, const std::array<int, 3>& t) {
  const Eigen::Vector2d e1 = node(x, t[1]) - node(x, t[0]);
  const Eigen::Vector2d e2 = node(x, t[2]) - node(x, t[0]);
  return 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
}

std::vector<int> group_nodes(const MeshGroup& group, const Mesh& mesh) {
  std::vector<int> nodes = group.points;
  for (const auto& e : group.edges) nodes.insert(nodes.end(), e.begin(), e.end());
  for (int t : group.triangles) {
    assert(t >= 0 && t < mesh.num_triangles());
    nodes.insert(nodes.end(), mesh.triangles[t].begin(), mesh.triangles[t].end());
  }
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

std::vector<std::array<int, 2>> mesh_boundary_edges(const Mesh& mesh) {
  // An interior edge appears in two triangles, once in each direction; a boundary edge once.
  std::map<std::array<int, 2>, std::pair<int, std::array<int, 2>>> count; // sorted key -> (uses, oriented)
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::array<int, 2> e{t[k], t[(k + 1) % 3]};
      auto& entry = count[{std::min(e[0], e[1]), std::max(e[0], e[1])}];
      ++entry.first;
      entry.second = e;
    }
  std::vector<std::array<int, 2>> out;
  for (const auto& [key, entry] : count)
    if (entry.first == 1) out.push_back(entry.second);
  std::sort(out.begin(), out.end());
  return out;
}

} // namespace softmanip
