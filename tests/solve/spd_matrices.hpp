#pragma once
// Random sparse symmetric positive-definite test matrices with a mesh-like pattern, for the solver
// tests (test_linear_solver.cpp, test_embedding.cpp).

#include <Eigen/SparseCore>

#include <cmath>
#include <random>
#include <vector>

namespace softmanip::test {

/// The lower triangle (compressed CSC) of a random SPD matrix on an nx × ny grid of nodes with two
/// unknowns each, every node coupled to its 8 neighbours (the pattern of a 2D finite-element
/// stiffness matrix), plus `extra` random long-range couplings. Off-diagonal values are random in
/// [−1, 1], the diagonal makes every row strictly dominant (so cond(A) stays small and relative
/// residuals are at round-off).
inline Eigen::SparseMatrix<double> random_grid_spd(int nx, int ny, int extra, unsigned seed) {
  const int n = 2 * nx * ny;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> value(-1.0, 1.0), positive(0.5, 1.5);
  std::vector<Eigen::Triplet<double>> entries;
  std::vector<double> row_sum(n, 0.0);
  auto couple = [&](int i, int j) { // i > j
    const double v = value(rng);
    entries.emplace_back(i, j, v);
    row_sum[i] += std::abs(v);
    row_sum[j] += std::abs(v);
  };
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const int a = y * nx + x;
      couple(2 * a + 1, 2 * a);
      for (int dy = 0; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dy == 0 && dx <= 0) continue;
          const int X = x + dx, Y = y + dy;
          if (X < 0 || X >= nx || Y >= ny) continue;
          const int b = Y * nx + X; // b > a
          for (int p = 0; p < 2; ++p)
            for (int q = 0; q < 2; ++q) couple(2 * b + p, 2 * a + q);
        }
    }
  std::uniform_int_distribution<int> any(0, n - 1);
  for (int k = 0; k < extra; ++k) {
    const int i = any(rng), j = any(rng);
    if (i != j) couple(std::max(i, j), std::min(i, j)); // duplicates are summed: still dominant
  }
  for (int i = 0; i < n; ++i) entries.emplace_back(i, i, row_sum[i] + positive(rng));
  Eigen::SparseMatrix<double> A(n, n);
  A.setFromTriplets(entries.begin(), entries.end());
  A.makeCompressed();
  return A;
}

/// ‖A x − b‖ / ‖b‖ for A given by its lower triangle.
inline double relative_residual(const Eigen::SparseMatrix<double>& A_lower, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& b) {
  const Eigen::VectorXd Ax = A_lower.selfadjointView<Eigen::Lower>() * x;
  return (Ax - b).norm() / b.norm();
}

} // namespace softmanip::test
