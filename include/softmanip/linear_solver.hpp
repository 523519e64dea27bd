#pragma once
/// @file linear_solver.hpp
/// Sparse symmetric positive-definite solves through CHOLMOD: symbolic analysis once per sparsity
/// pattern, numeric factorization of A + βI on demand, solves with one or many right-hand sides.
/// Mode::eigen_ldlt runs the same interface on Eigen's SimplicialLDLT (the course code's solver),
/// as the baseline of the benchmarks (docs/performance.md).

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

namespace softmanip {

class SparseCholesky {
public:
  /// automatic: CHOLMOD picks simplicial for small, sparse factors and supernodal (BLAS-3 on
  /// dense blocks) for large ones. eigen_ldlt: Eigen::SimplicialLDLT, for comparison only.
  enum class Mode { automatic, supernodal, simplicial, eigen_ldlt };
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
  /// x = (A + shift I)⁻¹ b into x (resized); x may alias b. After the first call with a given size
  /// nothing is allocated (the solver keeps its workspace), which is what the Newton loop uses.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;

  /// x ≈ (A + shift I)⁻¹ b, for preconditioning (the conjugate gradients of Newton's factorization
  /// reuse). A supernodal factor with at least single_precision_nonzeros() nonzeros is applied with
  /// its values rounded to single precision, copied on the first call after each factorization
  /// (the arithmetic stays double): its solve is memory bound, and the rounding perturbs the
  /// preconditioned operator only by ≈ ε_single·cond(L) = ε_single·√cond(A). Otherwise exactly
  /// solve(b, x). x may alias b.
  void precondition(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;
  /// Whether precondition uses the single-precision copy for the current analysis.
  bool single_precision_preconditioner() const;
  /// The size (nonzeros of L, default 2·10⁶) from which precondition uses single precision.
  /// Process-wide.
  static double single_precision_nonzeros();
  static void set_single_precision_nonzeros(double nonzeros);

  /// A copy holding the same analysis and factorization (so a second workspace on the same pattern
  /// skips the symbolic analysis); its analysis and factorization counters start at 0. In
  /// Mode::eigen_ldlt the copy is empty and analyzes on first use.
  SparseCholesky clone() const;

  /// Forgets the numeric factorization but keeps the symbolic analysis (benchmarks of cold
  /// solves; Newton then cannot reuse it).
  void invalidate();

  bool factorized() const;
  double shift() const;             ///< shift of the current factorization
  int symbolic_analyses() const;    ///< how many times the pattern was analyzed
  int numeric_factorizations() const;
  /// Cost figures of the current analysis (0 before the first): nonzeros of the factor L and
  /// the flops of one numeric factorization. A solve costs about 4·nnz(L) flops; Newton compares
  /// the two to decide whether reusing an old factorization as a preconditioner pays (newton.cpp).
  double factor_nonzeros() const;
  double factorization_flops() const;
  bool supernodal() const;          ///< the current analysis chose the supernodal method
  /// The current analysis kept the bisection ordering, so single right-hand-side solves run the
  /// two halves of the elimination tree on two threads (bitwise the same result on one).
  bool split_solve() const;
  int supernodes() const;           ///< supernodes of the current analysis (0 if simplicial)
  Mode mode() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The course's solve_AX_EQUALS_B: X = A⁻¹ B for a sparse SPD A (lower triangle) and a dense B.
/// Throws std::runtime_error if A is not positive definite.
Eigen::MatrixXd solve_AX_equals_B(const Eigen::SparseMatrix<double>& A_lower, const Eigen::MatrixXd& B);

/// Sets the threads of the BLAS (OpenBLAS) that CHOLMOD's supernodal factorization calls, for the
/// whole process: a setting for applications, never made by the library itself. A SparseCholesky
/// leaves the BLAS as the process configured it, so embedding softmanip in a program (or a Python
/// process) does not change that program's BLAS. softmanip's own applications call
/// use_application_solver_settings (softmanip/app_solver.hpp), which sets 1: on the 2-core
/// development machine a second BLAS thread made every factorization 5–15% slower
/// (bench/performance_notes.md, change 9). Only OpenBLAS has the call: returns false and changes
/// nothing with another BLAS, or if threads ≤ 0.
bool set_blas_threads(int threads);
/// The thread count the last successful set_blas_threads applied; 0 if it was never called (the
/// BLAS's own choice, e.g. OPENBLAS_NUM_THREADS or one thread per core).
int blas_threads();

/// Thread safety: distinct SparseCholesky objects may factorize and solve on different threads at
/// once — std::thread, TBB tasks, or the threads of a caller's `#pragma omp parallel` team. Each
/// owns its CHOLMOD state; CHOLMOD's own OpenMP regions run through the process's OpenMP runtime
/// (nested in the caller's team if there is one). The library defines no OpenMP, BLAS or libc
/// symbol; the serial running of CHOLMOD's regions that the applications use is an opt-in of
/// softmanip/app_solver.hpp.

} // namespace softmanip
