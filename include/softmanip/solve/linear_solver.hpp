#pragma once
/// @file solve/linear_solver.hpp
/// Sparse symmetric positive-definite solves through CHOLMOD: symbolic analysis once per sparsity
/// pattern, numeric factorization of A + βI on demand, solves with one or many right-hand sides.
/// Mode::eigen_ldlt runs the same interface on Eigen's SimplicialLDLT (the course code's solver),
/// as the baseline of the benchmarks (docs/performance.md).

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <new>
#include <string>

namespace softmanip {

/// Memory ran out inside the sparse factorization: CHOLMOD reported CHOLMOD_OUT_OF_MEMORY (or an
/// allocation of the solver's own kernels failed) during the symbolic analysis or a numeric
/// factorization. A std::bad_alloc, so code that handles allocation failures handles this too;
/// unlike a matrix that is not positive definite it is not retried with a shift (the shift would
/// need the same memory). what() reads "out of memory: the factorization needs about N GB (...)".
///
/// bytes_needed() is the estimate from the symbolic analysis when it got that far: the factor's
/// values and indices (8 + 4 bytes per nonzero of L, or CHOLMOD's supernodal sizes) plus the
/// permuted copy of A (12 bytes per stored entry) and O(n) workspace; before the analysis, the
/// a-priori estimate of estimate_factor_nonzeros. The process needs this on top of what it holds.
class OutOfMemoryError : public std::bad_alloc {
public:
  OutOfMemoryError(std::string message, double bytes_needed)
      : message_(std::move(message)), bytes_needed_(bytes_needed) {}
  const char* what() const noexcept override { return message_.c_str(); }
  double bytes_needed() const noexcept { return bytes_needed_; } ///< bytes the factorization needs (estimate)

private:
  std::string message_;
  double bytes_needed_ = 0.0;
};

/// A-priori estimate of nnz(L), the nonzeros of the Cholesky factor of a 2D finite-element
/// Hessian with `dofs` = 2N unknowns on N nodes, with a fill-reducing ordering:
///   nnz(L) ≈ dofs · min(2·w + 2, 5·log₂ N),
/// where w is the mesh's width in nodes across its narrow direction (a bar of r rows: banded
/// ordering, ≈ 2r nonzeros per column) and 5·log₂ N is the nested-dissection bound of a planar
/// mesh (George: O(N log N)). Pass w ≤ 0 when unknown (explicit meshes): the planar bound alone.
/// Measured (CHOLMOD's lnz / estimate) on bars: 100000×3 0.94, 10000×11 0.92, 3000×30 0.68,
/// 1000×100 0.78, 300×300 0.95 (an over-estimate, as a memory check wants).
double estimate_factor_nonzeros(double dofs, double width_nodes = 0.0);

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
  /// numerically positive definite (the factorization is then unusable). Throws OutOfMemoryError
  /// when the analysis or the factorization runs out of memory.
  bool factorize(const Eigen::SparseMatrix<double>& A_lower, double shift = 0.0);
  /// Runs the symbolic analysis of A's pattern (fill-reducing ordering, elimination tree) now,
  /// unless that pattern is the one last analyzed; factorize then reuses it. Only A's pattern is
  /// read. Lets a caller time the analysis apart from the factorizations. Throws OutOfMemoryError
  /// as factorize does. The last factorization is no longer usable if the pattern changed.
  void analyze(const Eigen::SparseMatrix<double>& A_lower);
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
/// use_application_solver_settings (softmanip/solve/app_solver.hpp), which sets 1: on the 2-core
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
/// softmanip/solve/app_solver.hpp.

} // namespace softmanip
