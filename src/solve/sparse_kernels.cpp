#include "solve/sparse_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <tbb/parallel_invoke.h>

namespace softmanip {

void SimplicialCholesky::analyze(int n, const int* Bp, const int* Bi) {
  // Elimination tree (cs_etree), with path compression through `ancestor`.
  std::vector<int> parent(n, -1), ancestor(n, -1);
  for (int k = 0; k < n; ++k)
    for (int p = Bp[k]; p < Bp[k + 1]; ++p)
      for (int i = Bi[p]; i != -1 && i < k;) {
        const int up = ancestor[i];
        ancestor[i] = k;
        if (up == -1) parent[i] = k;
        i = up;
      }
  // Row k of L is the reach of B(0..k−1, k) in the tree (cs_ereach), in topological order.
  row_start_.assign(n + 1, 0);
  rows_.clear();
  std::vector<int> mark(n, -1), stack(n), count(n, 1);
  for (int k = 0; k < n; ++k) {
    int top = n;
    mark[k] = k;
    for (int p = Bp[k]; p < Bp[k + 1]; ++p) {
      int len = 0;
      for (int i = Bi[p]; i < k && mark[i] != k; i = parent[i]) {
        stack[len++] = i;
        mark[i] = k;
      }
      while (len > 0) stack[--top] = stack[--len];
    }
    for (int q = top; q < n; ++q) {
      rows_.push_back(stack[q]);
      ++count[stack[q]];
    }
    row_start_[k + 1] = static_cast<int>(rows_.size());
  }
  // Columns of L: the diagonal first, then the rows that reach it, in increasing order.
  Lp_.assign(n + 1, 0);
  for (int j = 0; j < n; ++j) Lp_[j + 1] = Lp_[j] + count[j];
  Li_.resize(Lp_[n]);
  Lx_.assign(Lp_[n], 0.0);
  std::vector<int> fill(Lp_.begin(), Lp_.end() - 1);
  for (int k = 0; k < n; ++k) {
    Li_[fill[k]++] = k;
    for (int q = row_start_[k]; q < row_start_[k + 1]; ++q) Li_[fill[rows_[q]]++] = k;
  }
  next_.resize(n);
  work_.assign(n, 0.0);
  flops_ = 0.0;
  for (int j = 0; j < n; ++j) flops_ += static_cast<double>(count[j]) * count[j];
}

bool SimplicialCholesky::factorize(const int* Bp, const int* Bi, const double* Bx, double beta) {
  const int n = static_cast<int>(Lp_.size()) - 1;
  const int* Lp = Lp_.data();
  const int* Li = Li_.data();
  double* Lx = Lx_.data();
  double* x = work_.data();
  int* next = next_.data();
  for (int j = 0; j < n; ++j) next[j] = Lp[j] + 1; // entries below the diagonal fill in from here
  for (int k = 0; k < n; ++k) {
    // Row k: solve L(0..k−1, 0..k−1) l = B(0..k−1, k) over the reach, in topological order.
    for (int p = Bp[k]; p < Bp[k + 1]; ++p) x[Bi[p]] = Bx[p];
    double d = x[k] + beta;
    x[k] = 0.0;
    for (int q = row_start_[k]; q < row_start_[k + 1]; ++q) {
      const int i = rows_[q];
      const double lki = x[i] / Lx[Lp[i]];
      x[i] = 0.0;
      for (int p = Lp[i] + 1; p < next[i]; ++p) x[Li[p]] -= Lx[p] * lki;
      d -= lki * lki;
      Lx[next[i]++] = lki;
    }
    if (!(d > 0.0) || !std::isfinite(d)) {
      std::fill(work_.begin(), work_.end(), 0.0); // leave the scratch column zero for the next call
      return false;
    }
    Lx[Lp[k]] = std::sqrt(d);
  }
  return true;
}

void SimplicialCholesky::solve(double* y) const {
  const int n = static_cast<int>(Lp_.size()) - 1;
  const int* Lp = Lp_.data();
  const int* Li = Li_.data();
  const double* Lx = Lx_.data();
  for (int j = 0; j < n; ++j) { // L z = y
    const double yj = y[j] /= Lx[Lp[j]];
    for (int p = Lp[j] + 1; p < Lp[j + 1]; ++p) y[Li[p]] -= Lx[p] * yj;
  }
  for (int j = n - 1; j >= 0; --j) { // Lᵀ x = z
    double yj = y[j];
    for (int p = Lp[j] + 1; p < Lp[j + 1]; ++p) yj -= Lx[p] * y[Li[p]];
    y[j] = yj / Lx[Lp[j]];
  }
}

namespace {

/// Σ a_r b_r in 8 interleaved partial sums, added in a fixed order. One running sum makes the
/// backward solve latency bound (one dependent add per nonzero of L, ≈ 4 cycles each).
template <class T>
double dot(const T* a, const double* b, int n) {
  double s[8] = {};
  int r = 0;
  for (; r + 8 <= n; r += 8)
    for (int q = 0; q < 8; ++q) s[q] += static_cast<double>(a[r + q]) * b[r + q];
  double total = ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]));
  for (; r < n; ++r) total += static_cast<double>(a[r]) * b[r];
  return total;
}

/// The factor's arrays, typed.
template <class T>
struct Supernodes {
  const int* super;
  const int* pi;
  const int* px;
  const int* rows;
  const T* x;
  Supernodes(const cholmod_factor& L, const T* values)
      : super(static_cast<const int*>(L.super)), pi(static_cast<const int*>(L.pi)),
        px(static_cast<const int*>(L.px)), rows(static_cast<const int*>(L.s)), x(values) {}

  /// Forward step of supernode k: solves its diagonal block in y and returns in t[nscol, nsrow)
  /// the updates of the rows below, which `apply(row, value)` subtracts.
  template <class Apply>
  void forward(int k, double* y, double* t, const Apply& apply) const {
    const int k1 = super[k], nscol = super[k + 1] - k1, nsrow = pi[k + 1] - pi[k];
    const T* Lk = x + px[k]; // column-major, nsrow × nscol
    const int* r_k = rows + pi[k];
    double* yk = y + k1;
    std::fill(t + nscol, t + nsrow, 0.0);
    for (int j = 0; j < nscol; ++j) {
      const T* col = Lk + static_cast<size_t>(j) * nsrow;
      const double yj = yk[j] /= col[j];
      for (int i = j + 1; i < nscol; ++i) yk[i] -= col[i] * yj;
      for (int r = nscol; r < nsrow; ++r) t[r] += col[r] * yj;
    }
    for (int r = nscol; r < nsrow; ++r) apply(r_k[r], t[r]);
  }

  /// Backward step of supernode k (its ancestors' entries of y already final).
  void backward(int k, double* y, double* t) const {
    const int k1 = super[k], nscol = super[k + 1] - k1, nsrow = pi[k + 1] - pi[k];
    const T* Lk = x + px[k];
    const int* r_k = rows + pi[k];
    double* yk = y + k1;
    for (int r = nscol; r < nsrow; ++r) t[r] = y[r_k[r]];
    for (int j = nscol - 1; j >= 0; --j) {
      const T* col = Lk + static_cast<size_t>(j) * nsrow;
      double yj = yk[j] - dot(col + nscol, t + nscol, nsrow - nscol);
      for (int i = j + 1; i < nscol; ++i) yj -= col[i] * yk[i];
      yk[j] = yj / col[j];
    }
  }
};

} // namespace

const char* supernodal_factor_unsupported(const cholmod_factor& L, bool numeric) {
  if (L.itype != CHOLMOD_INT) return "its indices are not int (itype is not CHOLMOD_INT)";
  if (!L.is_super) return "it is not supernodal";
  if (!numeric) return nullptr;
  if (L.xtype != CHOLMOD_REAL) return "its values are not real (xtype is not CHOLMOD_REAL)";
  if (L.dtype != CHOLMOD_DOUBLE) return "its values are not double (dtype is not CHOLMOD_DOUBLE)";
  if (!L.is_ll) return "it is not an LLᵀ factorization";
  if (!L.x) return "it has no values";
  return nullptr;
}

void require_supernodal_factor(const cholmod_factor& L, bool numeric) {
  if (const char* why = supernodal_factor_unsupported(L, numeric))
    throw std::logic_error(std::string("softmanip's supernodal kernels cannot read this CHOLMOD factor: ") + why);
}

template <class T>
void supernodal_solve(const cholmod_factor& L, const T* values, double* y, double* t) {
  require_supernodal_factor(L);
  const Supernodes<T> S(L, values);
  const int nsuper = static_cast<int>(L.nsuper);
  const auto subtract = [y](int row, double v) { y[row] -= v; };
  for (int k = 0; k < nsuper; ++k) S.forward(k, y, t, subtract); // L z = y
  for (int k = nsuper - 1; k >= 0; --k) S.backward(k, y, t);     // Lᵀ x = z
}

SplitSolve make_split_solve(const cholmod_factor& L, const std::vector<int>& column_part) {
  require_supernodal_factor(L, false);
  SplitSolve split;
  const int* super = static_cast<const int*>(L.super);
  split.column_part.assign(L.n, 2);
  for (int k = 0; k < static_cast<int>(L.nsuper); ++k) {
    const int first = column_part[super[k]];
    bool uniform = first != 2;
    for (int j = super[k]; j < super[k + 1] && uniform; ++j) uniform = column_part[j] == first;
    const int part = uniform ? first : 2;
    (part == 2 ? split.top : split.half[part]).push_back(k);
    for (int j = super[k]; j < super[k + 1]; ++j) {
      split.column_part[j] = static_cast<unsigned char>(part);
      if (part == 2) split.top_columns.push_back(j);
    }
  }
  // The halves are independent only if no supernode of one half has a row in the other and no top
  // supernode has a row in a half (its update would come after the half's solve). A bisection
  // ordering gives that, but the postordering of the elimination tree can move separator columns
  // in front of half columns they are coupled to; then there is no split.
  const int* pi = static_cast<const int*>(L.pi);
  const int* rows = static_cast<const int*>(L.s);
  for (int k = 0; k < static_cast<int>(L.nsuper); ++k) {
    const int own = split.column_part[super[k]];
    for (int p = pi[k]; p < pi[k + 1]; ++p) {
      const int row_part = split.column_part[rows[p]];
      if (row_part != own && row_part != 2) return SplitSolve{};
    }
  }
  return split;
}

void SplitScratch::resize(int n, int tallest) {
  for (int h = 0; h < 2; ++h) {
    rows[h].assign(tallest, 0.0);
    top[h].assign(n, 0.0);
  }
}

template <class T>
void supernodal_solve(const cholmod_factor& L, const T* values, const SplitSolve& split, double* y,
                      SplitScratch& scratch) {
  require_supernodal_factor(L);
  const Supernodes<T> S(L, values);
  const unsigned char* part = split.column_part.data();
  // Forward: the halves in parallel, each sending its updates of top entries to its accumulator;
  // then the accumulators into y (half 0 first), then the top.
  auto forward_half = [&](int h) {
    double* acc = scratch.top[h].data();
    const auto route = [&](int row, double v) {
      if (part[row] == h)
        y[row] -= v;
      else
        acc[row] -= v;
    };
    for (int k : split.half[h]) S.forward(k, y, scratch.rows[h].data(), route);
  };
  tbb::parallel_invoke([&] { forward_half(0); }, [&] { forward_half(1); });
  for (int h = 0; h < 2; ++h) {
    double* acc = scratch.top[h].data();
    for (int j : split.top_columns) {
      y[j] += acc[j];
      acc[j] = 0.0;
    }
  }
  const auto subtract = [y](int row, double v) { y[row] -= v; };
  for (int k : split.top) S.forward(k, y, scratch.rows[0].data(), subtract);
  // Backward: the top first (the halves' ancestors), then the halves in parallel.
  for (auto it = split.top.rbegin(); it != split.top.rend(); ++it) S.backward(*it, y, scratch.rows[0].data());
  auto backward_half = [&](int h) {
    for (auto it = split.half[h].rbegin(); it != split.half[h].rend(); ++it) S.backward(*it, y, scratch.rows[h].data());
  };
  tbb::parallel_invoke([&] { backward_half(0); }, [&] { backward_half(1); });
}

template void supernodal_solve<double>(const cholmod_factor&, const double*, double*, double*);
template void supernodal_solve<float>(const cholmod_factor&, const float*, double*, double*);
template void supernodal_solve<double>(const cholmod_factor&, const double*, const SplitSolve&, double*, SplitScratch&);
template void supernodal_solve<float>(const cholmod_factor&, const float*, const SplitSolve&, double*, SplitScratch&);

} // namespace softmanip
