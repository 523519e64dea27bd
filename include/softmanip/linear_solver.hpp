#pragma once
/// @file linear_solver.hpp
/// Sparse symmetric positive-definite solves through CHOLMOD: symbolic analysis once per sparsity
/// pattern, numeric factorization of A + βI on demand, solves with one or many right-hand sides.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

namespace softmanip {

class SparseCholesky {
public:
  enum class Mode { automatic, supernodal, simplicial };
  explicit SparseCholesky(Mode mode = Mode::automatic);
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;

  /// Factorizes A + shift·I, A given by its lower triangle (CSC). Runs the symbolic analysis only
  /// when A's pattern differs from the last one analyzed. Returns false if A + shift·I is not
  /// numerically positive definite (the factorization is then unusable).
  bool factorize(const Eigen::SparseMatrix<double>& A_lower, double shift = 0.0);
  /// x = (A + shift I)⁻¹ b with the last successful factorization.
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;
  /// X = (A + shift I)⁻¹ B for many right-hand sides at once.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const;

  bool factorized() const;
  double shift() const;             ///< shift of the current factorization
  int symbolic_analyses() const;    ///< how many times the pattern was analyzed
  int numeric_factorizations() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The course's solve_AX_EQUALS_B: X = A⁻¹ B for a sparse SPD A (lower triangle) and a dense B.
/// Throws std::runtime_error if A is not positive definite.
Eigen::MatrixXd solve_AX_equals_B(const Eigen::SparseMatrix<double>& A_lower, const Eigen::MatrixXd& B);

} // namespace softmanip
