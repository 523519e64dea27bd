#pragma once
/// @file core/mesh.hpp
/// Triangle meshes in 2D and the stacked-position convention used everywhere in softmanip:
/// a configuration of N nodes is one vector x of length 2N, node i at entries 2i and 2i+1.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace softmanip {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Node i's 2-vector inside a stacked configuration (x.segment<2>(2i)), writable.
inline Eigen::VectorBlock<Eigen::VectorXd, 2> node(Eigen::VectorXd& x, int i) { return x.segment<2>(2 * i); }
/// Node i's 2-vector inside a stacked configuration, read-only.
inline Eigen::VectorBlock<const Eigen::VectorXd, 2> node(const Eigen::VectorXd& x, int i) {
  return x.segment<2>(2 * i);
}

/// Rest geometry: N nodes and counter-clockwise triangles indexing them.
struct Mesh {
  Eigen::VectorXd rest;                      ///< rest positions X, length 2N
  std::vector<std::array<int, 3>> triangles; ///< counter-clockwise node triples
  int num_nodes() const { return static_cast<int>(rest.size() / 2); }
  int num_triangles() const { return static_cast<int>(triangles.size()); }
};

/// A structured bar: `columns` × `rows` nodes on a regular grid, origin at the lower-left corner.
/// Node (row r, column c) has index c·rows + r (columns are contiguous, which keeps the Hessian's
/// bandwidth at the number of rows). Each cell is split along the diagonal from (r, c) to (r+1, c+1).
struct BarSpec {
  double length = 1.0;                     ///< extent along x [length units], > 0
  double height = 0.1;                     ///< extent along y [length units], > 0
  int columns = 30;                        ///< node columns, ≥ 2
  int rows = 3;                            ///< node rows, ≥ 2
  Eigen::Vector2d origin{0.0, 0.45};       ///< lower-left corner
};

/// Index of node (row, column) in a bar mesh built from `bar`.
inline int bar_node(const BarSpec& bar, int row, int column) { return column * bar.rows + row; }

/// The most nodes a bar may have (columns·rows): 10⁷, so that every count and index of it (2N
/// dofs, 2·(columns−1)·(rows−1) triangles, the Hessian's ≈ 7N + 4T entries) fits in an int.
constexpr long long kMaxBarNodes = 10'000'000;

/// Builds the bar mesh: bar.columns·bar.rows nodes, 2·(columns−1)·(rows−1) triangles. Throws
/// std::invalid_argument unless columns, rows ≥ 2 and columns·rows ≤ kMaxBarNodes (counted in
/// 64 bits, so a product that overflows int is refused, not wrapped).
Mesh make_bar(const BarSpec& bar);

/// A named set of mesh entities, as a Gmsh physical group: points (dim 0), edges (dim 1) or
/// triangles (dim 2). Scenes select nodes by group name ({"group": "top"}, docs/scene-format.md).
struct MeshGroup {
  std::string name;                        ///< physical name; unnamed Gmsh groups get "dim<D>_tag<N>"
  int dim = 0;                             ///< 0, 1 or 2: which of the lists below is used
  int tag = 0;                             ///< Gmsh physical tag (0: none; a writer assigns one)
  std::vector<int> points;                 ///< dim 0: node indices
  std::vector<std::array<int, 2>> edges;   ///< dim 1: node pairs (line elements), in file order
  std::vector<int> triangles;              ///< dim 2: indices into Mesh::triangles
};

/// The nodes of a group (its points, the ends of its edges or the corners of its triangles),
/// sorted and without repeats.
std::vector<int> group_nodes(const MeshGroup& group, const Mesh& mesh);

/// The edges of the mesh boundary: edges (a, b) of exactly one triangle, oriented as in that
/// triangle (so the body lies to their left), sorted by (a, b).
std::vector<std::array<int, 2>> mesh_boundary_edges(const Mesh& mesh);

/// Signed area of triangle (a, b, c) in the rest configuration; > 0 for counter-clockwise.
double signed_area(const Eigen::VectorXd& x, const std::array<int, 3>& t);

} // namespace softmanip
