#pragma once
/// @file mesh.hpp
/// Triangle meshes in 2D and the stacked-position convention used everywhere in softmanip:
/// a configuration of N nodes is one vector x of length 2N, node i at entries 2i and 2i+1.

#include <Eigen/Core>
#include <array>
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

/// Signed area of triangle (a, b, c) in the rest configuration; > 0 for counter-clockwise.
double signed_area(const Eigen::VectorXd& x, const std::array<int, 3>& t);

} // namespace softmanip
