// SparseCholesky over CHOLMOD. The symbolic analysis (fill-reducing ordering, elimination tree,
// supernodes) is kept while the pattern stays the same, so each Newton iteration pays only the
// numeric factorization. CHOLMOD factorizes the permuted matrix P A Pᵀ, kept between calls and
// filled through a value map, so a factorization allocates no matrix (Impl::permuted). Small
// factors and single right-hand sides use our own kernels (sparse_kernels.hpp); blocks go through
// cholmod_solve2 with workspace kept between calls. A solve allocates nothing.
// Mode::eigen_ldlt puts Eigen's SimplicialLDLT behind the same interface (the benchmark baseline).

#include "softmanip/solve/linear_solver.hpp"

#include "solve/ordering.hpp"
#include "solve/sparse_kernels.hpp"

#include <Eigen/SparseCholesky>
#include <cholmod.h>
#include <dlfcn.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// ---- Process-wide settings: none ------------------------------------------------------------
//
// The library defines no OpenMP, BLAS or libc symbol and changes no process-wide setting on its
// own: CHOLMOD runs its OpenMP regions through the process's libgomp, and the BLAS keeps its
// threads unless the application calls set_blas_threads. The applications (CLI, viewer,
// benchmarks, validation report) opt in to both of their measured settings through
// softmanip/solve/app_solver.hpp, a separate target linked only into them.
//
// Thread safety: each SparseCholesky owns its cholmod_common, factor and workspace, so different
// objects may be used from different threads at once (std::thread, TBB, or inside a caller's
// `#pragma omp parallel` team — CHOLMOD's regions are then nested regions of that team, which is
// what libgomp computes correctly). One object is not to be used from two threads at once.

namespace {

// OpenBLAS (Debian's libblas.so.3 is OpenBLAS's pthread build here) has openblas_set_num_threads;
// it is looked up, never defined, and called only from set_blas_threads.
using SetThreads = void (*)(int);
SetThreads openblas_set_threads() {
  static const SetThreads f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  return f;
}
std::atomic<int> g_blas_threads{0}; // the last count set_blas_threads applied; 0 = never

} // namespace

namespace softmanip {

namespace {
/// A failed CHOLMOD call: std::bad_alloc when it ran out of memory (so callers see the usual C++
/// signal for it), else a runtime_error naming the step and the status.
[[noreturn]] void throw_cholmod_failure(const char* step, int status) {
  if (status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
  throw std::runtime_error(std::string("CHOLMOD ") + step + " failed (status " + std::to_string(status) + ")");
}
} // namespace

namespace {
/// Matrices from this many columns get the bisection ordering tried (ordering.hpp). Below, the
/// factors are small and often simplicial, and AMD's analysis is cheaper.
constexpr int kBisectionDofs = 8000;
/// Blocks of up to this many right-hand sides are solved column by column when the solve is split.
constexpr int kSplitColumns = 16;
} // namespace

double estimate_factor_nonzeros(double dofs, double width_nodes) {
  const double nodes = std::max(dofs / 2.0, 2.0);
  const double planar = 5.0 * std::log2(nodes);
  const double per_column = width_nodes > 0.0 ? std::min(2.0 * width_nodes + 2.0, planar) : planar;
  return dofs * std::max(per_column, 1.0);
}

bool set_blas_threads(int threads) {
  if (threads <= 0 || !openblas_set_threads()) return false;
  openblas_set_threads()(threads);
  g_blas_threads.store(threads);
  return true;
}
int blas_threads() { return g_blas_threads.load(); }

struct SparseCholesky::Impl {
  Mode mode;
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  // The permuted matrix B = P A Pᵀ that CHOLMOD factorizes with its natural ordering: the lower
  // triangle for the supernodal method, the upper one for the simplicial (the layouts those
  // methods read directly). Given A, CHOLMOD would otherwise build B by two transposes per
  // factorization — fresh allocations whose page faults cost as much as the arithmetic on this
  // virtual machine (measured: 8 ms → 13–23 ms per factorization at 17k triangles). Here B's
  // pattern is built once per analysis and each factorization scatters A's values through
  // `scatter` (A's k-th stored value goes to B's value scatter[k]).
  cholmod_sparse* permuted = nullptr;
  std::vector<int> perm;    // B = P A Pᵀ: row i of B is row perm[i] of A
  std::vector<int> scatter; // value index in A → value index in B
  // cholmod_solve2 workspace for blocks of right-hand sides (single ones use supernodal_solve):
  // solution X and internal Y, E, reused while the sizes stay the same; `rhs` holds P B.
  struct Workspace {
    cholmod_dense *X = nullptr, *Y = nullptr, *E = nullptr, *rhs = nullptr;
  };
  mutable Workspace block;
  // Factors CHOLMOD's analysis makes simplicial (small, sparse) are computed by our own kernel
  // (sparse_kernels.hpp): CHOLMOD's per-call set-up cost as much as the arithmetic there.
  SimplicialCholesky simplicial;
  bool own_simplicial = false;
  // Whether our supernodal kernels can read CHOLMOD's current factor (int indices, real double
  // values, supernodal LLᵀ: supernodal_factor_unsupported), checked after each factorization;
  // otherwise every solve goes through cholmod_solve2.
  bool own_supernodal = false;
  // Scratch of the own solves: the permuted right-hand side, and supernodal_solve's gather buffer
  // (as long as the tallest supernode).
  mutable std::vector<double> rhs_permuted, supernode_rows;
  // precondition's copy of the supernodal factor's values in single precision, made on first use
  // after each factorization.
  mutable std::vector<float> single;
  mutable bool single_ready = false;
  // When the ordering is a bisection (ordering.hpp), the single right-hand-side solves run the two
  // halves of the elimination tree on two threads.
  SplitSolve split;
  bool use_split = false;
  mutable SplitScratch split_scratch;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt; // Mode::eigen_ldlt
  bool ldlt_analyzed = false;
  std::vector<int> outer, inner; // pattern of the last analysis
  bool ok = false;
  double shift = 0.0;
  int analyses = 0, factorizations = 0;
  double lnz = 0.0, flops = 0.0;

  explicit Impl(Mode m) : mode(m) {
    cholmod_start(&common);
    common.print = 0;
    common.error_handler = nullptr;
    // Keep an LLᵀ factor so that a non-positive pivot is always reported as CHOLMOD_NOT_POSDEF.
    common.final_ll = 1;
  }
  ~Impl() {
    free_workspace(block);
    if (permuted) cholmod_free_sparse(&permuted, &common);
    if (factor) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }

  /// Bytes a factorization of A needs (OutOfMemoryError::bytes_needed): from the symbolic
  /// analysis when there is one, else the a-priori estimate.
  double bytes_needed(const Eigen::SparseMatrix<double>& A, double& factor_nonzeros) const {
    const double n = static_cast<double>(A.cols()), nz = static_cast<double>(A.nonZeros());
    double factor_bytes = 0.0;
    if (factor && factor->is_super && factor->xsize > 0) {
      factor_nonzeros = lnz > 0.0 ? lnz : static_cast<double>(factor->xsize);
      factor_bytes = 8.0 * static_cast<double>(factor->xsize) + 4.0 * static_cast<double>(factor->ssize);
    } else if (lnz > 0.0) {
      factor_nonzeros = lnz;
      factor_bytes = 12.0 * lnz;
    } else {
      factor_nonzeros = estimate_factor_nonzeros(n);
      factor_bytes = 12.0 * factor_nonzeros;
    }
    return factor_bytes + 12.0 * nz + 48.0 * n; // + the permuted copy of A and CHOLMOD's O(n) workspace
  }

  /// Throws OutOfMemoryError for a failure in `stage` while factorizing A.
  [[noreturn]] void out_of_memory(const Eigen::SparseMatrix<double>& A, const char* stage) const {
    double nonzeros = 0.0;
    const double bytes = bytes_needed(A, nonzeros);
    char text[256];
    std::snprintf(text, sizeof text,
                  "out of memory: the factorization needs about %.2g GB (a factor of %.2g nonzeros for %ld "
                  "unknowns; memory ran out in %s)",
                  bytes / 1e9, nonzeros, static_cast<long>(A.cols()), stage);
    throw OutOfMemoryError(text, bytes);
  }

  void free_workspace(Workspace& w) const {
    auto& c = const_cast<cholmod_common&>(common);
    cholmod_free_dense(&w.X, &c);
    cholmod_free_dense(&w.Y, &c);
    cholmod_free_dense(&w.E, &c);
    cholmod_free_dense(&w.rhs, &c);
  }

  static cholmod_sparse view(const Eigen::SparseMatrix<double>& A) {
    cholmod_sparse s{};
    s.nrow = A.rows();
    s.ncol = A.cols();
    s.nzmax = A.nonZeros();
    s.p = const_cast<int*>(A.outerIndexPtr());
    s.i = const_cast<int*>(A.innerIndexPtr());
    s.x = const_cast<double*>(A.valuePtr());
    s.stype = -1; // lower triangle holds the symmetric matrix
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    return s;
  }

  bool analyzed() const {
    return mode == Mode::eigen_ldlt ? ldlt_analyzed : (factor != nullptr || own_simplicial);
  }

  bool same_pattern(const Eigen::SparseMatrix<double>& A) const {
    const size_t n = A.cols() + 1, nz = A.nonZeros();
    return analyzed() && outer.size() == n && inner.size() == nz &&
           std::memcmp(outer.data(), A.outerIndexPtr(), n * sizeof(int)) == 0 &&
           std::memcmp(inner.data(), A.innerIndexPtr(), nz * sizeof(int)) == 0;
  }

  void remember_pattern(const Eigen::SparseMatrix<double>& A) {
    outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.cols() + 1);
    inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
    ++analyses;
  }

  /// CHOLMOD's simplicial analysis of A in the given order `p` (postordered): the permutation and
  /// the exact nnz(L) and flops in common.lnz / common.fl. Never null (throws on failure).
  cholmod_factor* analyze_given(cholmod_sparse& s, int* p) {
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_GIVEN;
    common.postorder = 1;
    common.supernodal = CHOLMOD_SIMPLICIAL;
    cholmod_factor* f = cholmod_analyze_p(&s, p, nullptr, 0, &common);
    if (!f && common.status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
    if (!f) throw_cholmod_failure("analysis", common.status);
    return f;
  }

  /// Two analyses: the first picks the fill-reducing permutation P (AMD, postordered) and the
  /// method; the second analyzes B = P A Pᵀ in its natural order, which is what factorize uses.
  void analyze_cholmod(const Eigen::SparseMatrix<double>& A) {
    lnz = flops = 0.0; // unknown until this analysis succeeds (bytes_needed)
    free_workspace(block);
    if (permuted) cholmod_free_sparse(&permuted, &common);
    if (factor) cholmod_free_factor(&factor, &common);
    own_simplicial = false;
    own_supernodal = false;
    use_split = false;
    split = SplitSolve{};
    const int n = static_cast<int>(A.cols());
    cholmod_sparse s = view(A);
    // Large matrices: a bisection by level sets, the halves then the separator ordered by CAMD,
    // against plain AMD; the one with the smaller factor is kept, as CHOLMOD's own choice among
    // methods would (on the bars the bisection, and its two subtrees make the solves parallel;
    // on squares and very thin strips AMD, by 3–11% of nnz(L)). Neither wins everywhere and no
    // cheap estimate told them apart, so both are computed, at once: AMD (with CHOLMOD's
    // estimate of nnz(L)) as a TBB task in the caller's arena with a cholmod_common of its own,
    // the bisection, CAMD and the column counts of its ordering here. Not METIS: on these meshes
    // it gives no smaller factor (measured: +3% nnz(L) on the bars) and makes the analysis 5–10×
    // slower. This first analysis is simplicial only: it is wanted for the permutation (and
    // whether to go supernodal, CHOLMOD's rule fl/lnz ≥ supernodal_switch, decided here); the
    // supernodal analysis is done once, on B, below.
    bool bisected = false, super = false;
    std::vector<int> part, bisection_perm;
    if (n >= kBisectionDofs) {
      std::vector<int> amd_perm(n);
      double amd_lnz = 0.0;
      bool amd_ok = false, amd_out_of_memory = false;
      tbb::task_group amd_task;
      amd_task.run([&] {
        cholmod_common c;
        cholmod_start(&c);
        c.print = 0;
        c.error_handler = nullptr;
        c.current = 0; // AMD's settings (dense rows, aggressive absorption): CHOLMOD's defaults
        amd_ok = cholmod_amd(&s, nullptr, 0, amd_perm.data(), &c) != 0;
        amd_lnz = c.lnz;
        amd_out_of_memory = c.status == CHOLMOD_OUT_OF_MEMORY;
        cholmod_finish(&c);
      });
      cholmod_factor* given = nullptr;
      try {
        part = level_set_bisection(n, A.outerIndexPtr(), A.innerIndexPtr());
        if (!part.empty()) {
          std::vector<int> members = part;
          bisection_perm.resize(n);
          if (!cholmod_camd(&s, nullptr, 0, members.data(), bisection_perm.data(), &common)) part.clear();
        }
        if (!part.empty()) given = analyze_given(s, bisection_perm.data());
      } catch (...) {
        amd_task.wait(); // the task reads A and writes amd_perm: never left running
        throw;
      }
      amd_task.wait();
      if (amd_out_of_memory) {
        if (given) cholmod_free_factor(&given, &common);
        out_of_memory(A, "the symbolic analysis");
      }
      // CHOLMOD's rule: the bisection (tried first) unless AMD's factor is strictly smaller.
      if (given && !(amd_ok && amd_lnz < common.lnz)) {
        bisected = true;
      } else {
        if (given) cholmod_free_factor(&given, &common);
        if (!amd_ok) throw_cholmod_failure("analysis", CHOLMOD_INVALID);
        given = analyze_given(s, amd_perm.data());
      }
      super = mode == Mode::supernodal   ? true
              : mode == Mode::simplicial ? false
                                         : common.lnz > 0 && common.fl / common.lnz >= common.supernodal_switch;
      perm.assign(static_cast<const int*>(given->Perm), static_cast<const int*>(given->Perm) + n);
      cholmod_free_factor(&given, &common);
    } else {
      common.nmethods = 1;
      common.method[0].ordering = CHOLMOD_AMD;
      common.postorder = 1;
      common.supernodal = mode == Mode::supernodal   ? CHOLMOD_SUPERNODAL
                          : mode == Mode::simplicial ? CHOLMOD_SIMPLICIAL
                                                     : CHOLMOD_AUTO;
      cholmod_factor* first = cholmod_analyze(&s, &common);
      if (!first && common.status == CHOLMOD_OUT_OF_MEMORY) out_of_memory(A, "the symbolic analysis");
      if (!first) throw_cholmod_failure("analysis", common.status);
      super = first->is_super;
      perm.assign(static_cast<const int*>(first->Perm), static_cast<const int*>(first->Perm) + n);
      cholmod_free_factor(&first, &common);
    }
    build_permuted(A, super);
    own_simplicial = !super;
    rhs_permuted.assign(n, 0.0);
    if (own_simplicial) {
      simplicial.analyze(n, static_cast<const int*>(permuted->p), static_cast<const int*>(permuted->i));
      lnz = simplicial.factor_nonzeros();
      flops = simplicial.flops();
      return;
    }

    // Only the natural order: with a second method CHOLMOD could pick AMD's order of B, and our
    // kernels (which read L as the factor of B itself) would then solve with the wrong matrix.
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_NATURAL;
    common.postorder = 0; // P is already postordered
    common.supernodal = CHOLMOD_SUPERNODAL;
    factor = cholmod_analyze(permuted, &common);
    if (!factor && common.status == CHOLMOD_OUT_OF_MEMORY) out_of_memory(A, "the symbolic analysis");
    if (!factor) throw_cholmod_failure("analysis", common.status);
    lnz = common.lnz;
    flops = common.fl;
    if (factor->ordering != CHOLMOD_NATURAL)
      throw std::logic_error("SparseCholesky: CHOLMOD did not keep the natural order of P A Pᵀ");
    if (supernodal_factor_unsupported(*factor, false)) return; // solves by cholmod_solve2 (solve_block)
    const int* pi = static_cast<const int*>(factor->pi);
    int tallest = 0;
    for (size_t k = 0; k < factor->nsuper; ++k) tallest = std::max(tallest, pi[k + 1] - pi[k]);
    supernode_rows.assign(tallest, 0.0);
    if (bisected) {
      std::vector<int> column_part(n);
      for (int i = 0; i < n; ++i) column_part[i] = part[perm[i]];
      split = make_split_solve(*factor, column_part);
      use_split = split.usable();
      if (use_split) split_scratch.resize(n, tallest);
    }
  }

  /// out = A⁻¹ in for one right-hand side with the supernodal factor's values `values` (L.x or its
  /// single-precision copy): permuted, solved — split in halves when the ordering allows — and
  /// permuted back. out may alias in.
  template <class T>
  void supernodal_solve_one(const T* values, const double* in, double* out, Eigen::Index rows) const {
    double* y = rhs_permuted.data();
    for (Eigen::Index i = 0; i < rows; ++i) y[i] = in[perm[i]];
    if (use_split)
      supernodal_solve(*factor, values, split, y, split_scratch);
    else
      supernodal_solve(*factor, values, y, supernode_rows.data());
    for (Eigen::Index i = 0; i < rows; ++i) out[perm[i]] = y[i];
  }

  /// The pattern of B = P A Pᵀ (lower triangle if `lower`, else upper) and the value scatter map.
  void build_permuted(const Eigen::SparseMatrix<double>& A, bool lower) {
    const int n = static_cast<int>(A.cols());
    const int nz = static_cast<int>(A.nonZeros());
    std::vector<int> inverse(n);
    for (int i = 0; i < n; ++i) inverse[perm[i]] = i;
    const int* Ap = A.outerIndexPtr();
    const int* Ai = A.innerIndexPtr();
    // B's entry for A's (i, j), i ≥ j: row/column (inverse[i], inverse[j]), stored in the kept half.
    auto target = [&](int i, int j, int& row, int& col) {
      const int a = inverse[i], b = inverse[j];
      row = lower ? std::max(a, b) : std::min(a, b);
      col = lower ? std::min(a, b) : std::max(a, b);
    };
    permuted = cholmod_allocate_sparse(n, n, nz, /*sorted=*/1, /*packed=*/1, lower ? -1 : 1, CHOLMOD_REAL, &common);
    if (!permuted && common.status == CHOLMOD_OUT_OF_MEMORY) out_of_memory(A, "the symbolic analysis");
    if (!permuted) throw std::runtime_error("CHOLMOD could not allocate the permuted matrix");
    int* Bp = static_cast<int*>(permuted->p);
    int* Bi = static_cast<int*>(permuted->i);
    std::fill(Bp, Bp + n + 1, 0);
    for (int j = 0; j < n; ++j)
      for (int k = Ap[j]; k < Ap[j + 1]; ++k) {
        int row, col;
        target(Ai[k], j, row, col);
        ++Bp[col + 1];
      }
    for (int j = 0; j < n; ++j) Bp[j + 1] += Bp[j];
    // Fill columns in order of increasing row: visiting B's rows in increasing order means
    // visiting A's entries by increasing inverse row, which a counting pass over rows gives.
    std::vector<int> next(Bp, Bp + n);
    std::vector<std::pair<int, int>> entries(nz); // (B row, A value index), bucketed by B column
    for (int j = 0; j < n; ++j)
      for (int k = Ap[j]; k < Ap[j + 1]; ++k) {
        int row, col;
        target(Ai[k], j, row, col);
        entries[next[col]++] = {row, k};
      }
    scatter.assign(nz, 0);
    // Columns are independent (each writes its own range of Bi and the scatter slots of its own
    // entries of A): sorted and filled in parallel, with the same result.
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 2048), [&](const tbb::blocked_range<int>& r) {
      for (int c = r.begin(); c != r.end(); ++c) {
        std::sort(entries.begin() + Bp[c], entries.begin() + Bp[c + 1]);
        for (int q = Bp[c]; q < Bp[c + 1]; ++q) {
          Bi[q] = entries[q].first;
          scatter[entries[q].second] = q;
        }
      }
    });
  }

  void analyze_ldlt(const Eigen::SparseMatrix<double>& A) {
    ldlt.analyzePattern(A);
    ldlt_analyzed = true;
    lnz = flops = 0.0; // known after the first factorization (cost_figures_ldlt)
  }

  /// Eigen reports no cost figures; compute them like CHOLMOD does from the column counts of L:
  /// nnz(L) with the diagonal, flops = Σ_j c_j² with c_j the nonzeros of column j.
  void cost_figures_ldlt() {
    const auto& L = ldlt.matrixL().nestedExpression();
    lnz = static_cast<double>(L.nonZeros() + L.cols());
    flops = 0.0;
    for (Eigen::Index j = 0; j < L.outerSize(); ++j) {
      const double c = L.outerIndexPtr()[j + 1] - L.outerIndexPtr()[j] + 1.0;
      flops += c * c;
    }
  }

  bool factorize_ldlt(const Eigen::SparseMatrix<double>& A, double beta) {
    ldlt.setShift(beta);
    ldlt.factorize(A);
    if (ldlt.info() != Eigen::Success) return false;
    if (lnz == 0.0) cost_figures_ldlt();
    // LDLᵀ does not stop at a negative pivot: A is positive definite exactly when every D_ii > 0.
    const Eigen::VectorXd& D = ldlt.vectorD();
    for (Eigen::Index i = 0; i < D.size(); ++i)
      if (!(D[i] > 0.0 && std::isfinite(D[i]))) return false;
    return true;
  }

  bool factorize_cholmod(const Eigen::SparseMatrix<double>& A, double beta) {
    const double* a = A.valuePtr();
    double* b = static_cast<double*>(permuted->x);
    const int nz = static_cast<int>(scatter.size());
    for (int k = 0; k < nz; ++k) b[scatter[k]] = a[k];
    if (own_simplicial)
      return simplicial.factorize(static_cast<const int*>(permuted->p), static_cast<const int*>(permuted->i),
                                  static_cast<const double*>(permuted->x), beta);
    double shift_pair[2] = {beta, 0.0};
    const int status_ok = cholmod_factorize_p(permuted, shift_pair, nullptr, 0, factor, &common);
    // Out of memory is not indefiniteness: report it instead of retrying with shifts.
    if (common.status == CHOLMOD_OUT_OF_MEMORY) out_of_memory(A, "the numeric factorization");
    own_supernodal = supernodal_factor_unsupported(*factor) == nullptr;
    return status_ok && common.status == CHOLMOD_OK && factor->minor == factor->n;
  }

  bool uses_single() const {
    return mode != Mode::eigen_ldlt && !own_simplicial && factor && own_supernodal &&
           lnz >= SparseCholesky::single_precision_nonzeros();
  }

  void precondition(const double* in, double* out, Eigen::Index rows) const {
    if (!uses_single()) return solve_block(in, out, rows, 1);
    check_solvable(rows);
    if (!single_ready) {
      const double* x = static_cast<const double*>(factor->x);
      single.resize(factor->xsize);
      for (size_t k = 0; k < factor->xsize; ++k) single[k] = static_cast<float>(x[k]);
      single_ready = true;
    }
    supernodal_solve_one(single.data(), in, out, rows);
  }

  void check_solvable(Eigen::Index rows) const {
    if (!ok) throw std::logic_error("SparseCholesky::solve without a successful factorization");
    if (static_cast<size_t>(rows) != outer.size() - 1)
      throw std::invalid_argument("SparseCholesky::solve: size mismatch");
  }

  /// X = A⁻¹ B for a column-major block of `cols` columns, written to `out` (may alias `in`):
  /// X = Pᵀ B⁻¹ P B with B = P A Pᵀ the matrix CHOLMOD factorized.
  void solve_block(const double* in, double* out, Eigen::Index rows, Eigen::Index cols) const {
    check_solvable(rows);
    if (mode == Mode::eigen_ldlt) {
      Eigen::Map<const Eigen::MatrixXd> B(in, rows, cols);
      Eigen::Map<Eigen::MatrixXd> X(out, rows, cols);
      X = ldlt.solve(B);
      return;
    }
    if (own_simplicial) {
      double* y = rhs_permuted.data();
      for (Eigen::Index k = 0; k < cols; ++k) {
        for (Eigen::Index i = 0; i < rows; ++i) y[i] = in[k * rows + perm[i]];
        simplicial.solve(y);
        for (Eigen::Index i = 0; i < rows; ++i) out[k * rows + perm[i]] = y[i];
      }
      return;
    }
    // One right-hand side, or a few when the solve is split: column by column with our kernel
    // (10k triangles, 6 columns: 1.07 ms split vs 1.60 ms for CHOLMOD's BLAS-3 block solve).
    if (own_supernodal && (cols == 1 || (use_split && cols <= kSplitColumns))) {
      for (Eigen::Index k = 0; k < cols; ++k)
        supernodal_solve_one(static_cast<const double*>(factor->x), in + k * rows, out + k * rows, rows);
      return;
    }
    Workspace& w = block;
    auto& c = const_cast<cholmod_common&>(common);
    if (!w.rhs || w.rhs->nrow != static_cast<size_t>(rows) || w.rhs->ncol != static_cast<size_t>(cols)) {
      cholmod_free_dense(&w.rhs, &c);
      w.rhs = cholmod_allocate_dense(rows, cols, rows, CHOLMOD_REAL, &c);
      if (!w.rhs) throw std::runtime_error("CHOLMOD could not allocate a right-hand side");
    }
    double* pb = static_cast<double*>(w.rhs->x);
    for (Eigen::Index k = 0; k < cols; ++k)
      for (Eigen::Index i = 0; i < rows; ++i) pb[k * rows + i] = in[k * rows + perm[i]];
    if (!cholmod_solve2(CHOLMOD_A, factor, w.rhs, nullptr, &w.X, nullptr, &w.Y, &w.E, &c))
      throw_cholmod_failure("solve", common.status);
    const double* px = static_cast<const double*>(w.X->x);
    for (Eigen::Index k = 0; k < cols; ++k)
      for (Eigen::Index i = 0; i < rows; ++i) out[k * rows + perm[i]] = px[k * rows + i];
  }
};

SparseCholesky::SparseCholesky(Mode mode) : impl_(std::make_unique<Impl>(mode)) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

void SparseCholesky::analyze(const Eigen::SparseMatrix<double>& A) {
  if (!A.isCompressed()) throw std::logic_error("SparseCholesky: matrix must be compressed");
  Impl& m = *impl_;
  try {
    if (!m.same_pattern(A)) {
      m.ok = false;
      if (m.mode == Mode::eigen_ldlt)
        m.analyze_ldlt(A);
      else
        m.analyze_cholmod(A);
      m.remember_pattern(A);
    }
  } catch (const OutOfMemoryError&) {
    m.ok = false;
    throw;
  } catch (const std::bad_alloc&) {
    m.ok = false;
    m.out_of_memory(A, "the symbolic analysis");
  }
}

bool SparseCholesky::factorize(const Eigen::SparseMatrix<double>& A, double shift) {
  if (!A.isCompressed()) throw std::logic_error("SparseCholesky: matrix must be compressed");
  Impl& m = *impl_;
  analyze(A); // only when the pattern is new
  // Allocations of our own kernels and of the pattern copies fail with std::bad_alloc; they are
  // reported like CHOLMOD's own out-of-memory status, with the memory the factorization needs.
  ++m.factorizations;
  m.single_ready = false;
  try {
    m.ok = m.mode == Mode::eigen_ldlt ? m.factorize_ldlt(A, shift) : m.factorize_cholmod(A, shift);
  } catch (const OutOfMemoryError&) {
    m.ok = false;
    throw;
  } catch (const std::bad_alloc&) {
    m.ok = false;
    m.out_of_memory(A, "the numeric factorization");
  }
  m.shift = shift;
  return m.ok;
}

SparseCholesky SparseCholesky::clone() const {
  const Impl& m = *impl_;
  SparseCholesky copy(m.mode);
  if (m.mode == Mode::eigen_ldlt || !m.analyzed()) return copy; // Eigen's solver cannot be copied: re-analyzed on use
  Impl& c = *copy.impl_;
  c.common.supernodal = m.common.supernodal;
  if (m.factor) c.factor = cholmod_copy_factor(m.factor, &c.common);
  c.permuted = cholmod_copy_sparse(m.permuted, &c.common);
  if ((m.factor && !c.factor) || !c.permuted) throw std::runtime_error("CHOLMOD could not copy a factorization");
  c.simplicial = m.simplicial;
  c.own_simplicial = m.own_simplicial;
  c.own_supernodal = m.own_supernodal;
  c.rhs_permuted = m.rhs_permuted;
  c.supernode_rows = m.supernode_rows;
  c.split = m.split;
  c.use_split = m.use_split;
  c.split_scratch = m.split_scratch;
  c.perm = m.perm;
  c.scatter = m.scatter;
  c.outer = m.outer;
  c.inner = m.inner;
  c.ok = m.ok;
  c.shift = m.shift;
  c.lnz = m.lnz;
  c.flops = m.flops;
  return copy;
}

void SparseCholesky::invalidate() { impl_->ok = false; }
void SparseCholesky::precondition(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  if (&x != &b) x.resize(b.size());
  impl_->precondition(b.data(), x.data(), b.size());
}
bool SparseCholesky::single_precision_preconditioner() const { return impl_->uses_single(); }
namespace {
// 2·10⁶ nonzeros (16 MB of doubles): below, L stays in the last-level cache, a single-precision
// solve gains little (10k triangles: 0.38 vs 0.34 ms) and the copy costs half a solve.
std::atomic<double> g_single_precision_nonzeros{2e6};
} // namespace
double SparseCholesky::single_precision_nonzeros() { return g_single_precision_nonzeros.load(); }
void SparseCholesky::set_single_precision_nonzeros(double nonzeros) { g_single_precision_nonzeros.store(nonzeros); }
bool SparseCholesky::factorized() const { return impl_->ok; }
double SparseCholesky::shift() const { return impl_->shift; }
int SparseCholesky::symbolic_analyses() const { return impl_->analyses; }
int SparseCholesky::numeric_factorizations() const { return impl_->factorizations; }
double SparseCholesky::factor_nonzeros() const { return impl_->lnz; }
double SparseCholesky::factorization_flops() const { return impl_->flops; }
bool SparseCholesky::supernodal() const {
  return impl_->mode != Mode::eigen_ldlt && impl_->factor && impl_->factor->is_super;
}
bool SparseCholesky::split_solve() const { return supernodal() && impl_->use_split; }
int SparseCholesky::supernodes() const { return supernodal() ? static_cast<int>(impl_->factor->nsuper) : 0; }
SparseCholesky::Mode SparseCholesky::mode() const { return impl_->mode; }

Eigen::MatrixXd SparseCholesky::solve(const Eigen::MatrixXd& B) const {
  Eigen::MatrixXd X(B.rows(), B.cols());
  impl_->solve_block(B.data(), X.data(), B.rows(), B.cols());
  return X;
}

Eigen::VectorXd SparseCholesky::solve(const Eigen::VectorXd& b) const {
  Eigen::VectorXd x(b.size());
  impl_->solve_block(b.data(), x.data(), b.size(), 1);
  return x;
}

void SparseCholesky::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  if (&x != &b) x.resize(b.size());
  impl_->solve_block(b.data(), x.data(), b.size(), 1);
}

Eigen::MatrixXd solve_AX_equals_B(const Eigen::SparseMatrix<double>& A_lower, const Eigen::MatrixXd& B) {
  SparseCholesky chol;
  Eigen::SparseMatrix<double> A = A_lower;
  A.makeCompressed();
  if (!chol.factorize(A)) throw std::runtime_error("solve_AX_equals_B: matrix is not positive definite");
  return chol.solve(B);
}

} // namespace softmanip
