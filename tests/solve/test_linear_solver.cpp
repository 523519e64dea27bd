// SparseCholesky against dense Eigen solves, in every mode: CHOLMOD gets the permuted matrix P A Pᵀ
// filled through a value map, so these check that map (lower layout for supernodal, upper for
// simplicial), the permutation of right-hand sides and solutions, refactorization with new values
// on the same pattern, re-analysis on a new pattern, shifts, and indefinite matrices.

#include "softmanip/energy/energy.hpp"
#include "softmanip/solve/linear_solver.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include "solve/ordering.hpp"
#include "solve/sparse_kernels.hpp"
#include "spd_matrices.hpp"

#include <cholmod.h>
#include <dlfcn.h>

#include <Eigen/Dense>
#include <tbb/global_control.h>

#include <cstring>
#include <random>
#include <stdexcept>

using namespace softmanip;

namespace {

/// The Hessian (lower CSC) of a bar's energy at a randomly perturbed state: SPD thanks to the pins
/// and small perturbations, with the bar's real sparsity pattern.
Eigen::SparseMatrix<double> bar_hessian(int columns, int rows, unsigned seed, bool check_dense = true) {
  BarSpec bar;
  bar.columns = columns;
  bar.rows = rows;
  const Scene scene = bar_scene(bar);
  const Model model = build_model(scene);
  const HessianLayout layout = make_hessian_layout(model);
  const Energy energy(model, layout, scene.control);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-1e-4, 1e-4); // ≪ the cells: H stays SPD
  Eigen::VectorXd x = model.rest;
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += noise(rng);
  Eigen::SparseMatrix<double> H = layout.matrix;
  energy.hessian(x, H, false);
  if (check_dense) { // (too slow beyond a few thousand dofs)
    EXPECT_EQ(Eigen::MatrixXd(H).selfadjointView<Eigen::Lower>().llt().info(), Eigen::Success) << "test matrix not SPD";
  }
  return H;
}

Eigen::MatrixXd dense_symmetric(const Eigen::SparseMatrix<double>& lower) {
  Eigen::MatrixXd L = Eigen::MatrixXd(lower);
  Eigen::MatrixXd A = L + L.transpose();
  A.diagonal() = L.diagonal();
  return A;
}

struct ModeCase {
  SparseCholesky::Mode mode;
  int columns, rows; // the supernodal case needs a problem large enough to form supernodes
};

class SolverModes : public ::testing::TestWithParam<ModeCase> {};

} // namespace

TEST_P(SolverModes, SolvesMatchDenseAndRefactorizationKeepsTheAnalysis) {
  const ModeCase c = GetParam();
  Eigen::SparseMatrix<double> H = bar_hessian(c.columns, c.rows, 1);
  const Eigen::MatrixXd A = dense_symmetric(H);
  SparseCholesky chol(c.mode);
  ASSERT_TRUE(chol.factorize(H));
  if (c.mode == SparseCholesky::Mode::supernodal) {
    EXPECT_TRUE(chol.supernodal());
  }
  if (c.mode == SparseCholesky::Mode::simplicial) {
    EXPECT_FALSE(chol.supernodal());
  }

  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  Eigen::VectorXd b(A.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = normal(rng);
  const Eigen::VectorXd x_ref = A.ldlt().solve(b);
  const double scale = x_ref.norm();
  EXPECT_LT((chol.solve(b) - x_ref).norm(), 1e-9 * scale);
  Eigen::VectorXd x = b; // aliasing form, as the Newton loop uses it
  chol.solve(x, x);
  EXPECT_LT((x - x_ref).norm(), 1e-9 * scale);

  Eigen::MatrixXd B(A.rows(), 3);
  for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = normal(rng);
  const Eigen::MatrixXd X = chol.solve(B);
  EXPECT_LT((A * X - B).norm(), 1e-9 * A.norm() * X.norm());

  // New values on the same pattern: no new analysis, and the solve sees the new matrix.
  Eigen::SparseMatrix<double> H2 = bar_hessian(c.columns, c.rows, 2);
  ASSERT_TRUE(chol.factorize(H2, 0.5));
  Eigen::MatrixXd A2 = dense_symmetric(H2);
  A2.diagonal().array() += 0.5;
  EXPECT_LT((A2 * chol.solve(b) - b).norm(), 1e-9 * A2.norm() * x_ref.norm());
  EXPECT_EQ(chol.symbolic_analyses(), 1);
  EXPECT_EQ(chol.numeric_factorizations(), 2);
  EXPECT_GT(chol.factor_nonzeros(), 0.0);
  EXPECT_GT(chol.factorization_flops(), 0.0);

  // A different pattern is analyzed afresh.
  Eigen::SparseMatrix<double> H3 = bar_hessian(c.columns + 1, c.rows, 3);
  ASSERT_TRUE(chol.factorize(H3));
  EXPECT_EQ(chol.symbolic_analyses(), 2);
  const Eigen::MatrixXd A3 = dense_symmetric(H3);
  Eigen::VectorXd b3 = Eigen::VectorXd::Ones(A3.rows());
  EXPECT_LT((A3 * chol.solve(b3) - b3).norm(), 1e-9 * A3.norm() * chol.solve(b3).norm());
  EXPECT_THROW(chol.solve(b), std::invalid_argument); // the old size no longer fits
}

TEST_P(SolverModes, IndefiniteMatrixIsReportedAndAShiftRepairsIt) {
  const ModeCase c = GetParam();
  Eigen::SparseMatrix<double> H = bar_hessian(c.columns, c.rows, 4);
  // Make one diagonal entry hugely negative: H is indefinite, H + βI for a large β is not.
  double max_diag = 0.0;
  for (int k = 0; k < H.cols(); ++k) max_diag = std::max(max_diag, H.coeff(k, k));
  H.coeffRef(H.cols() / 2, H.cols() / 2) = -max_diag;
  SparseCholesky chol(c.mode);
  EXPECT_FALSE(chol.factorize(H));
  EXPECT_FALSE(chol.factorized());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(H.rows());
  EXPECT_THROW(chol.solve(ones), std::logic_error);
  ASSERT_TRUE(chol.factorize(H, 3.0 * max_diag));
  Eigen::MatrixXd A = dense_symmetric(H);
  A.diagonal().array() += 3.0 * max_diag;
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(A.rows(), -1.0, 1.0);
  EXPECT_LT((A * chol.solve(b) - b).norm(), 1e-10 * A.norm() * chol.solve(b).norm());
  EXPECT_DOUBLE_EQ(chol.shift(), 3.0 * max_diag);
}

TEST_P(SolverModes, CloneSolvesLikeTheOriginalAndIsIndependentOfIt) {
  const ModeCase c = GetParam();
  const Eigen::SparseMatrix<double> H = bar_hessian(c.columns, c.rows, 5);
  SparseCholesky chol(c.mode);
  ASSERT_TRUE(chol.factorize(H));
  SparseCholesky copy = chol.clone();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(H.rows(), 1.0, 2.0);
  const Eigen::VectorXd x = chol.solve(b);
  if (c.mode != SparseCholesky::Mode::eigen_ldlt) { // Eigen's solver is not copyable: the clone starts empty
    ASSERT_TRUE(copy.factorized());
    EXPECT_EQ(copy.solve(b), x); // the same factor, bit for bit
    EXPECT_EQ(copy.symbolic_analyses(), 0);
  }
  // Refactorizing the clone with other values leaves the original's factorization alone.
  ASSERT_TRUE(copy.factorize(H, 1.0));
  EXPECT_EQ(chol.solve(b), x);
  EXPECT_NE(copy.solve(b), x);
}

INSTANTIATE_TEST_SUITE_P(AllModes, SolverModes,
                         ::testing::Values(ModeCase{SparseCholesky::Mode::automatic, 30, 4},
                                           ModeCase{SparseCholesky::Mode::simplicial, 30, 4},
                                           ModeCase{SparseCholesky::Mode::supernodal, 60, 12},
                                           ModeCase{SparseCholesky::Mode::eigen_ldlt, 30, 4}),
                         [](const auto& info) {
                           switch (info.param.mode) {
                           case SparseCholesky::Mode::automatic: return std::string("automatic");
                           case SparseCholesky::Mode::simplicial: return std::string("simplicial");
                           case SparseCholesky::Mode::supernodal: return std::string("supernodal");
                           case SparseCholesky::Mode::eigen_ldlt: return std::string("eigen_ldlt");
                           }
                           return std::string("unknown");
                         });

TEST(SparseCholesky, BlasThreadsAreSetOnlyWhenTheApplicationAsks) {
  // Debian's libblas.so.3 is OpenBLAS on the machines this runs on; with another BLAS there is no
  // thread count to read and set_blas_threads reports that it changed nothing.
  using GetThreads = int (*)();
  const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  const int process_threads = get ? get() : 0;
  // Making and using solvers (a supernodal factorization calls the BLAS) leaves the BLAS alone.
  EXPECT_EQ(blas_threads(), 0) << "nothing in this test program called set_blas_threads yet";
  {
    SparseCholesky chol(SparseCholesky::Mode::supernodal);
    ASSERT_TRUE(chol.factorize(bar_hessian(60, 12, 3)));
    ASSERT_TRUE(chol.supernodal());
  }
  EXPECT_EQ(blas_threads(), 0);
  if (get) {
    EXPECT_EQ(get(), process_threads);
  }

  // The application's call sets it, process-wide.
  const bool applied = set_blas_threads(1);
  EXPECT_EQ(applied, get != nullptr);
  if (applied) {
    EXPECT_EQ(blas_threads(), 1);
    EXPECT_EQ(get(), 1);
  }
  EXPECT_FALSE(set_blas_threads(0)); // refused, and nothing changes
  EXPECT_EQ(blas_threads(), applied ? 1 : 0);
  if (get && process_threads > 0) set_blas_threads(process_threads);
}

TEST(SparseCholesky, SinglePrecisionPreconditionerIsCloseToTheSolveAndFollowsRefactorization) {
  const double before = SparseCholesky::single_precision_nonzeros();
  Eigen::SparseMatrix<double> H = bar_hessian(60, 12, 3);
  const Eigen::MatrixXd A = dense_symmetric(H);
  SparseCholesky chol(SparseCholesky::Mode::supernodal);
  ASSERT_TRUE(chol.factorize(H));
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  Eigen::VectorXd b(H.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = normal(rng);

  // Below the size threshold precondition is the exact solve, bit for bit.
  SparseCholesky::set_single_precision_nonzeros(1e300);
  EXPECT_FALSE(chol.single_precision_preconditioner());
  Eigen::VectorXd x, y;
  chol.solve(b, x);
  chol.precondition(b, y);
  EXPECT_EQ((x - y).norm(), 0.0);

  // Above it: single-precision values, so close to but not equal to the exact solve; the error is
  // about ε_single·cond(L) (here cond(A) ≈ 1e9 from the stiff pins, so ≲ 1e-2 relative).
  SparseCholesky::set_single_precision_nonzeros(0.0);
  ASSERT_TRUE(chol.single_precision_preconditioner());
  chol.precondition(b, y);
  const double relative = (x - y).norm() / x.norm();
  EXPECT_GT(relative, 0.0);
  EXPECT_LT(relative, 1e-2);
  // As a preconditioner: M⁻¹A close to the identity on a random vector.
  const Eigen::VectorXd Ab = A * b;
  chol.precondition(Ab, y);
  EXPECT_LT((y - b).norm() / b.norm(), 1e-2);

  // A new factorization replaces the single-precision copy (the scaled matrix's solve is half).
  Eigen::SparseMatrix<double> H2 = 2.0 * H;
  ASSERT_TRUE(chol.factorize(H2));
  chol.precondition(b, y);
  EXPECT_LT((2.0 * y - x).norm() / x.norm(), 1e-2);
  SparseCholesky::set_single_precision_nonzeros(before);
}

TEST(SparseCholesky, BisectionOrderingSplitsTheSolveDeterministically) {
  // The 10k bar (10 166 dofs): large enough for the bisection ordering (ordering.hpp) to be kept.
  Eigen::SparseMatrix<double> H = bar_hessian(221, 23, 5, false);
  ASSERT_GE(H.rows(), 8000);
  SparseCholesky chol(SparseCholesky::Mode::supernodal);
  ASSERT_TRUE(chol.factorize(H));
  ASSERT_TRUE(chol.split_solve());
  SparseCholesky reference(SparseCholesky::Mode::eigen_ldlt); // an independent factorization
  ASSERT_TRUE(reference.factorize(H));
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  Eigen::VectorXd b(H.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = normal(rng);
  Eigen::VectorXd x, x_ref, x_one;
  chol.solve(b, x);
  reference.solve(b, x_ref);
  EXPECT_LT((x - x_ref).norm() / x_ref.norm(), 1e-9);
  // The block solve (CHOLMOD's own, not split) agrees too.
  const Eigen::MatrixXd X = chol.solve(Eigen::MatrixXd(b));
  EXPECT_LT((X.col(0) - x).norm() / x.norm(), 1e-12);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    chol.solve(b, x_one);
  }
  ASSERT_EQ(x_one.size(), x.size());
  EXPECT_EQ(std::memcmp(x_one.data(), x.data(), sizeof(double) * x.size()), 0);
}

TEST(LevelSetBisection, CutsABarAcrossAndRefusesDisconnectedGraphs) {
  const Eigen::SparseMatrix<double> H = bar_hessian(41, 5, 2);
  const int n = static_cast<int>(H.rows());
  const std::vector<int> part = level_set_bisection(n, H.outerIndexPtr(), H.innerIndexPtr());
  ASSERT_EQ(static_cast<int>(part.size()), n);
  int count[3] = {0, 0, 0};
  for (int p : part) ++count[p];
  EXPECT_GT(count[0], n / 3);
  EXPECT_GT(count[1], n / 3);
  EXPECT_LE(count[2], 4 * 5); // about one column of nodes, 2 dofs each
  // A separator: no entry couples the two halves.
  for (int j = 0; j < n; ++j)
    for (int k = H.outerIndexPtr()[j]; k < H.outerIndexPtr()[j + 1]; ++k) {
      const int i = H.innerIndexPtr()[k];
      EXPECT_FALSE((part[i] == 0 && part[j] == 1) || (part[i] == 1 && part[j] == 0)) << i << ", " << j;
    }
  // Two copies of the matrix side by side: disconnected, no cut.
  Eigen::SparseMatrix<double> two(2 * n, 2 * n);
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < n; ++j)
    for (int k = H.outerIndexPtr()[j]; k < H.outerIndexPtr()[j + 1]; ++k) {
      t.emplace_back(H.innerIndexPtr()[k], j, 1.0);
      t.emplace_back(n + H.innerIndexPtr()[k], n + j, 1.0);
    }
  two.setFromTriplets(t.begin(), t.end());
  two.makeCompressed();
  EXPECT_TRUE(level_set_bisection(2 * n, two.outerIndexPtr(), two.innerIndexPtr()).empty());
}

namespace {

/// CHOLMOD's own factorization of A (lower triangle) in natural order, simplicial or supernodal LLᵀ,
/// and cholmod_solve against it: the reference for our kernels, which read the same factor.
struct CholmodReference {
  cholmod_common c;
  cholmod_sparse view{};
  cholmod_factor* L = nullptr;
  CholmodReference(const Eigen::SparseMatrix<double>& A, bool supernodal) {
    cholmod_start(&c);
    c.print = 0;
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_NATURAL;
    c.postorder = 0;
    c.final_ll = 1;
    c.supernodal = supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    view.nrow = view.ncol = A.rows();
    view.nzmax = A.nonZeros();
    view.p = const_cast<int*>(A.outerIndexPtr());
    view.i = const_cast<int*>(A.innerIndexPtr());
    view.x = const_cast<double*>(A.valuePtr());
    view.stype = -1;
    view.itype = CHOLMOD_INT;
    view.xtype = CHOLMOD_REAL;
    view.dtype = CHOLMOD_DOUBLE;
    view.sorted = view.packed = 1;
    L = cholmod_analyze(&view, &c);
    if (!L || !cholmod_factorize(&view, L, &c) || c.status != CHOLMOD_OK) throw std::runtime_error("CHOLMOD failed");
  }
  ~CholmodReference() {
    cholmod_free_factor(&L, &c);
    cholmod_finish(&c);
  }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) {
    cholmod_dense B{};
    B.nrow = B.d = b.size();
    B.ncol = 1;
    B.nzmax = b.size();
    B.x = const_cast<double*>(b.data());
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    cholmod_dense* X = cholmod_solve(CHOLMOD_A, L, &B, &c);
    Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(X->x), b.size());
    cholmod_free_dense(&X, &c);
    return x;
  }
  int tallest_supernode() const {
    const int* pi = static_cast<const int*>(L->pi);
    int t = 0;
    for (size_t k = 0; k < L->nsuper; ++k) t = std::max(t, pi[k + 1] - pi[k]);
    return t;
  }
};

struct KernelCase {
  int nx, ny, extra;
};
const KernelCase kernel_cases[] = {{1, 1, 0}, {3, 2, 1}, {12, 9, 10}, {30, 25, 40}, {60, 50, 30}};

Eigen::VectorXd random_vector(Eigen::Index n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) b[i] = normal(rng);
  return b;
}

} // namespace

TEST(SparseKernels, SupernodalSolveMatchesCholmodSolveOnRandomSpdMatrices) {
  unsigned seed = 1;
  for (const KernelCase& k : kernel_cases) {
    SCOPED_TRACE("grid " + std::to_string(k.nx) + " x " + std::to_string(k.ny));
    const Eigen::SparseMatrix<double> A = test::random_grid_spd(k.nx, k.ny, k.extra, seed++);
    CholmodReference ref(A, true);
    ASSERT_TRUE(ref.L->is_super);
    ASSERT_EQ(supernodal_factor_unsupported(*ref.L), nullptr);
    const Eigen::VectorXd b = random_vector(A.rows(), seed++);
    const Eigen::VectorXd x_ref = ref.solve(b);
    std::vector<double> scratch(ref.tallest_supernode());
    Eigen::VectorXd x = b;
    supernodal_solve(*ref.L, static_cast<const double*>(ref.L->x), x.data(), scratch.data());
    EXPECT_LE((x - x_ref).norm(), 1e-12 * x_ref.norm());
    EXPECT_LE(test::relative_residual(A, x, b), 1e-12);
    // The single-precision copy of the values: close, not exact (cond(A) is small here).
    const double* Lx = static_cast<const double*>(ref.L->x);
    std::vector<float> single(Lx, Lx + ref.L->xsize);
    Eigen::VectorXd xs = b;
    supernodal_solve(*ref.L, single.data(), xs.data(), scratch.data());
    EXPECT_LE((xs - x_ref).norm(), 1e-5 * x_ref.norm());
  }
}

TEST(SparseKernels, SimplicialCholeskyMatchesCholmodSolveOnRandomSpdMatrices) {
  unsigned seed = 100;
  for (const KernelCase& k : kernel_cases) {
    SCOPED_TRACE("grid " + std::to_string(k.nx) + " x " + std::to_string(k.ny));
    const Eigen::SparseMatrix<double> A = test::random_grid_spd(k.nx, k.ny, k.extra, seed++);
    CholmodReference ref(A, false);
    ASSERT_FALSE(ref.L->is_super);
    const Eigen::SparseMatrix<double> upper = A.transpose(); // the kernel reads the upper triangle
    SimplicialCholesky own;
    own.analyze(static_cast<int>(A.rows()), upper.outerIndexPtr(), upper.innerIndexPtr());
    ASSERT_TRUE(own.factorize(upper.outerIndexPtr(), upper.innerIndexPtr(), upper.valuePtr(), 0.0));
    const Eigen::VectorXd b = random_vector(A.rows(), seed++);
    const Eigen::VectorXd x_ref = ref.solve(b);
    Eigen::VectorXd x = b;
    own.solve(x.data());
    EXPECT_LE((x - x_ref).norm(), 1e-12 * x_ref.norm());
    EXPECT_LE(test::relative_residual(A, x, b), 1e-12);
    EXPECT_EQ(own.factor_nonzeros(), ref.c.lnz); // the same pattern of L
    // The supernodal kernel refuses CHOLMOD's simplicial factor.
    std::vector<double> scratch(A.rows());
    EXPECT_THROW(supernodal_solve(*ref.L, static_cast<const double*>(ref.L->x), x.data(), scratch.data()),
                 std::logic_error);
  }
}

TEST(SparseKernels, FactorsOfAnotherTypeAreRefusedWithAClearError) {
  const Eigen::SparseMatrix<double> A = test::random_grid_spd(20, 15, 10, 7);
  CholmodReference ref(A, true);
  std::vector<double> scratch(ref.tallest_supernode()), y(A.rows(), 1.0);
  const double* Lx = static_cast<const double*>(ref.L->x);
  auto refused = [&](const cholmod_factor& L, const char* reason) {
    ASSERT_NE(supernodal_factor_unsupported(L), nullptr);
    EXPECT_NE(std::string(supernodal_factor_unsupported(L)).find(reason), std::string::npos);
    try {
      supernodal_solve(L, Lx, y.data(), scratch.data());
      ADD_FAILURE() << "no exception for " << reason;
    } catch (const std::logic_error& e) {
      EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
    }
  };
  cholmod_factor other = *ref.L; // shallow copies with one field changed (never freed)
  other.itype = CHOLMOD_LONG;
  refused(other, "CHOLMOD_INT");
  EXPECT_THROW(make_split_solve(other, std::vector<int>(A.rows(), 2)), std::logic_error);
  other = *ref.L;
  other.xtype = CHOLMOD_COMPLEX;
  refused(other, "CHOLMOD_REAL");
  other = *ref.L;
  other.dtype = CHOLMOD_SINGLE;
  refused(other, "CHOLMOD_DOUBLE");
  other = *ref.L;
  other.is_ll = 0;
  refused(other, "LL");
  other = *ref.L;
  other.is_super = 0;
  refused(other, "supernodal");
  // A symbolic factor: its pattern is readable (make_split_solve), its values are not.
  other = *ref.L;
  other.xtype = CHOLMOD_PATTERN;
  EXPECT_EQ(supernodal_factor_unsupported(other, false), nullptr);
  refused(other, "CHOLMOD_REAL");
}
