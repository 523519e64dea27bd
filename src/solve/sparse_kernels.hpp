#pragma once
// Sparse Cholesky kernels of our own, for the cases where CHOLMOD's per-call overhead dominates
// (docs/model.md §9, docs/performance.md changes 10 and 14): the up-looking simplicial LLᵀ of
// small factors, and single right-hand-side solves with a CHOLMOD supernodal factor. Both work on
// matrices already permuted (natural order); SparseCholesky does the permuting.

#include <cholmod.h>

#include <vector>

namespace softmanip {

/// LLᵀ = B + βI for a symmetric positive-definite B given by its upper triangle in CSC (rows
/// sorted, natural order): the up-looking algorithm of Davis, "Direct Methods for Sparse Linear
/// Systems" §4.8 (cs_chol), with the pattern of L — the elimination tree and every row's reach in
/// it — computed once by analyze, so a factorization is the arithmetic alone.
class SimplicialCholesky {
public:
  /// The pattern of L for B's pattern (n columns, column pointers Bp, row indices Bi).
  void analyze(int n, const int* Bp, const int* Bi);
  /// Numeric factorization of B + βI (values Bx on the analyzed pattern). False at the first
  /// non-positive or non-finite pivot; the factor is then unusable.
  bool factorize(const int* Bp, const int* Bi, const double* Bx, double beta);
  /// y ← (L Lᵀ)⁻¹ y, in place.
  void solve(double* y) const;

  double factor_nonzeros() const { return static_cast<double>(Li_.size()); }
  /// Σ_j c_j² over L's column counts c_j (CHOLMOD's measure of factorization work).
  double flops() const { return flops_; }

private:
  std::vector<int> Lp_, Li_;          // L in CSC, the diagonal first in each column
  std::vector<double> Lx_;
  std::vector<int> row_start_, rows_; // row k of L: its off-diagonal columns, in topological order
  std::vector<int> next_;             // fill position per column during a factorization
  std::vector<double> work_;          // dense scratch column, all zero between calls
  double flops_ = 0.0;
};

/// Why the supernodal kernels below cannot read the CHOLMOD factor L, or nullptr if they can. They
/// read L's index arrays (super, pi, px, s) as int and expect a supernodal factor: itype
/// CHOLMOD_INT and is_super. With `numeric`, they also read its values as real doubles of an LLᵀ
/// factorization: xtype CHOLMOD_REAL, dtype CHOLMOD_DOUBLE, is_ll (a symbolic factor, straight from
/// cholmod_analyze, has xtype CHOLMOD_PATTERN and passes only with numeric = false).
const char* supernodal_factor_unsupported(const cholmod_factor& L, bool numeric = true);
/// Throws std::logic_error with the reason if supernodal_factor_unsupported(L, numeric).
void require_supernodal_factor(const cholmod_factor& L, bool numeric = true);

/// y ← (L Lᵀ)⁻¹ y, in place, with a CHOLMOD supernodal LLᵀ factor in natural order, supernode by
/// supernode: a dense triangular solve with the diagonal block and a product with the rows below.
/// For one right-hand side CHOLMOD makes two BLAS-2 calls per supernode and pass; the supernodes of
/// these meshes are small (≈ 10 columns), and the calls cost more than their arithmetic.
/// L's values are taken from `values`: L.x, or a copy of it in CHOLMOD's layout rounded to single
/// precision (the arithmetic stays in double; the solve streams L twice and is memory bound on
/// large factors, so single-precision values halve its time). `scratch` holds at least as many
/// doubles as the tallest supernode has rows. Throws std::logic_error if L is not a factor these
/// kernels read (require_supernodal_factor); SparseCholesky checks first and uses cholmod_solve2
/// for such factors.
template <class T>
void supernodal_solve(const cholmod_factor& L, const T* values, double* y, double* scratch);

/// A factor whose elimination tree splits below the top into two independent subtrees (the halves
/// of a bisection, ordering.hpp): which supernodes belong to each half and which to the top. The
/// halves' forward and backward solves touch disjoint entries of y except the top's, so they run on
/// two threads; each half adds its updates of top entries into its own accumulator, and the two
/// are applied in a fixed order, so the result does not depend on the number of threads.
struct SplitSolve {
  std::vector<int> half[2];                // supernodes of each half, increasing
  std::vector<int> top;                    // the other supernodes, increasing
  std::vector<int> top_columns;            // their columns
  std::vector<unsigned char> column_part;  // per column: 0 or 1 (its supernode's half) or 2 (top)
  bool usable() const { return !half[0].empty() && !half[1].empty(); }
};
/// The split of L given the part of every column (0, 1: halves, 2: separator). A supernode whose
/// columns are not all in one half belongs to the top. Not usable() if the halves are not
/// independent in L (a row of one half in the other's or the top's supernodes). L may be symbolic; throws std::logic_error
/// if its pattern is not one the kernels read (require_supernodal_factor(L, false)).
SplitSolve make_split_solve(const cholmod_factor& L, const std::vector<int>& column_part);

/// Scratch of the split solve: per half a gather buffer (`tallest`: rows of the tallest supernode)
/// and an accumulator for top entries (n; all zero between calls).
struct SplitScratch {
  std::vector<double> rows[2], top[2];
  void resize(int n, int tallest);
};

/// y ← (L Lᵀ)⁻¹ y as supernodal_solve, with the halves on two threads (TBB). Same checks.
template <class T>
void supernodal_solve(const cholmod_factor& L, const T* values, const SplitSolve& split, double* y,
                      SplitScratch& scratch);

} // namespace softmanip
