// SparseCholesky over CHOLMOD. The matrix is passed as a view of Eigen's CSC arrays (no copy); the
// symbolic analysis (fill-reducing ordering, elimination tree, supernodes) is kept while the
// pattern stays the same, so each Newton iteration pays only the numeric factorization.

#include "softmanip/linear_solver.hpp"

#include <cholmod.h>

#include <cstring>
#include <stdexcept>
#include <vector>

namespace softmanip {

struct SparseCholesky::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  std::vector<int> outer, inner; // pattern of the last analysis
  bool ok = false;
  double shift = 0.0;
  int analyses = 0, factorizations = 0;

  explicit Impl(Mode mode) {
    cholmod_start(&common);
    common.print = 0;
    common.error_handler = nullptr;
    common.supernodal = mode == Mode::supernodal ? CHOLMOD_SUPERNODAL
                        : mode == Mode::simplicial ? CHOLMOD_SIMPLICIAL
                                                   : CHOLMOD_AUTO;
    // Keep an LLᵀ factor so that a non-positive pivot is always reported as CHOLMOD_NOT_POSDEF.
    common.final_ll = 1;
  }
  ~Impl() {
    if (factor) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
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

  bool same_pattern(const Eigen::SparseMatrix<double>& A) const {
    const size_t n = A.cols() + 1, nz = A.nonZeros();
    return factor && outer.size() == n && inner.size() == nz &&
           std::memcmp(outer.data(), A.outerIndexPtr(), n * sizeof(int)) == 0 &&
           std::memcmp(inner.data(), A.innerIndexPtr(), nz * sizeof(int)) == 0;
  }
};

SparseCholesky::SparseCholesky(Mode mode) : impl_(std::make_unique<Impl>(mode)) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

bool SparseCholesky::factorize(const Eigen::SparseMatrix<double>& A, double shift) {
  if (!A.isCompressed()) throw std::logic_error("SparseCholesky: matrix must be compressed");
  Impl& m = *impl_;
  cholmod_sparse s = Impl::view(A);
  if (!m.same_pattern(A)) {
    if (m.factor) cholmod_free_factor(&m.factor, &m.common);
    m.factor = cholmod_analyze(&s, &m.common);
    if (!m.factor) throw std::runtime_error("CHOLMOD analysis failed (status " + std::to_string(m.common.status) + ")");
    m.outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + A.cols() + 1);
    m.inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros());
    ++m.analyses;
  }
  double beta[2] = {shift, 0.0};
  const int status_ok = cholmod_factorize_p(&s, beta, nullptr, 0, m.factor, &m.common);
  ++m.factorizations;
  m.ok = status_ok && m.common.status == CHOLMOD_OK && m.factor->minor == m.factor->n;
  m.shift = shift;
  return m.ok;
}

bool SparseCholesky::factorized() const { return impl_->ok; }
double SparseCholesky::shift() const { return impl_->shift; }
int SparseCholesky::symbolic_analyses() const { return impl_->analyses; }
int SparseCholesky::numeric_factorizations() const { return impl_->factorizations; }

Eigen::MatrixXd SparseCholesky::solve(const Eigen::MatrixXd& B) const {
  Impl& m = *impl_;
  if (!m.ok) throw std::logic_error("SparseCholesky::solve without a successful factorization");
  if (static_cast<size_t>(B.rows()) != m.factor->n) throw std::invalid_argument("SparseCholesky::solve: size mismatch");
  cholmod_dense b{};
  b.nrow = B.rows();
  b.ncol = B.cols();
  b.nzmax = B.size();
  b.d = B.rows();
  b.x = const_cast<double*>(B.data());
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  cholmod_dense* x = cholmod_solve(CHOLMOD_A, m.factor, &b, &m.common);
  if (!x) throw std::runtime_error("CHOLMOD solve failed");
  Eigen::MatrixXd X = Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(x->x), B.rows(), B.cols());
  cholmod_free_dense(&x, &m.common);
  return X;
}

Eigen::VectorXd SparseCholesky::solve(const Eigen::VectorXd& b) const {
  return solve(Eigen::MatrixXd(b)).col(0);
}

Eigen::MatrixXd solve_AX_equals_B(const Eigen::SparseMatrix<double>& A_lower, const Eigen::MatrixXd& B) {
  SparseCholesky chol;
  Eigen::SparseMatrix<double> A = A_lower;
  A.makeCompressed();
  if (!chol.factorize(A)) throw std::runtime_error("solve_AX_equals_B: matrix is not positive definite");
  return chol.solve(B);
}

} // namespace softmanip
