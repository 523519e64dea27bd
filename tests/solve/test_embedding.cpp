// softmanip embedded in a multithreaded program: SparseCholesky objects factorizing and solving
// their own matrices at the same time on std::threads, TBB tasks, and the threads of the caller's
// `#pragma omp parallel` team (this file is compiled with OpenMP; the library is not). Every
// relative residual must be at round-off.
//
// Built twice: test_embedding links the library alone (CHOLMOD's regions go to libgomp; the
// library defines no OpenMP or BLAS symbol and sets nothing process-wide), and
// test_embedding_app_solver also links softmanip::app_solver with the applications' settings on
// (SOFTMANIP_TEST_APP_SOLVER): CHOLMOD's regions run serially on the calling thread everywhere,
// also on the threads of the caller's team — where their bodies, which split their loops by
// omp_get_num_threads() and omp_get_thread_num(), must see a team of one and not the caller's team
// (running them there with libgomp's answers gave wrong factors: "not positive definite").

#include "softmanip/solve/linear_solver.hpp"
#if SOFTMANIP_TEST_APP_SOLVER
#include "softmanip/solve/app_solver.hpp"
#endif

#include "spd_matrices.hpp"

#include <gtest/gtest.h>
#include <omp.h>
#include <tbb/parallel_for.h>

#include <dlfcn.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace softmanip;

namespace {

constexpr int kThreads = 4;

/// What one thread computed.
struct Outcome {
  bool factorized = false, supernodal = false;
  double residual = 1.0, block_residual = 1.0, refactorized_residual = 1.0;
  int team = 0;                  // omp_get_num_threads() where it ran
  long serial = 0, forwarded = 0; // CHOLMOD's OpenMP regions on this thread (app_solver only)
};

/// Problem t: its own random SPD matrix (sizes from 4 000 to 11 000 unknowns, so both the AMD and
/// the bisection orderings and the split solve are used), factorized supernodally, solved with one
/// and with 12 right-hand sides (CHOLMOD's block solve), refactorized with a shift.
Outcome run(int t) {
  Outcome out;
#if SOFTMANIP_TEST_APP_SOLVER
  const CholmodOpenMpRegions before = cholmod_openmp_regions_on_this_thread();
#endif
  out.team = omp_get_num_threads();
  const Eigen::SparseMatrix<double> A = test::random_grid_spd(50, 40 + 24 * t, 20 * t, 1000 + t);
  SparseCholesky chol(t % 2 ? SparseCholesky::Mode::supernodal : SparseCholesky::Mode::automatic);
  out.factorized = chol.factorize(A);
  if (!out.factorized) return out;
  out.supernodal = chol.supernodal();
  std::mt19937 rng(t);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd B(A.rows(), 12);
  for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = normal(rng);
  const Eigen::VectorXd b = B.col(0);
  Eigen::VectorXd x;
  chol.solve(b, x);
  out.residual = test::relative_residual(A, x, b);
  const Eigen::MatrixXd X = chol.solve(B);
  out.block_residual = 0.0;
  for (Eigen::Index k = 0; k < B.cols(); ++k)
    out.block_residual = std::max(out.block_residual, test::relative_residual(A, X.col(k), B.col(k)));
  const double shift = 0.25;
  if (chol.factorize(A, shift)) {
    chol.solve(b, x);
    const Eigen::VectorXd r = A.selfadjointView<Eigen::Lower>() * x + shift * x - b;
    out.refactorized_residual = r.norm() / b.norm();
  }
#if SOFTMANIP_TEST_APP_SOLVER
  const CholmodOpenMpRegions after = cholmod_openmp_regions_on_this_thread();
  out.serial = after.serial - before.serial;
  out.forwarded = after.forwarded - before.forwarded;
#endif
  return out;
}

void expect_correct(const std::vector<Outcome>& outcomes) {
  for (size_t t = 0; t < outcomes.size(); ++t) {
    SCOPED_TRACE("problem " + std::to_string(t));
    const Outcome& o = outcomes[t];
    ASSERT_TRUE(o.factorized) << "CHOLMOD reported an SPD matrix as not positive definite";
    EXPECT_TRUE(o.supernodal); // CHOLMOD's OpenMP regions are in the supernodal factorization
    EXPECT_LE(o.residual, 1e-12);
    EXPECT_LE(o.block_residual, 1e-12);
    EXPECT_LE(o.refactorized_residual, 1e-12);
  }
}

#if SOFTMANIP_TEST_APP_SOLVER
/// The applications' settings, on for the whole program (as the applications do at start).
class AppSolverSettings : public ::testing::Environment {
public:
  void SetUp() override {
    use_application_solver_settings(1);
    ASSERT_TRUE(cholmod_serial_openmp()) << "the executable's GOMP_parallel is not the one the process uses";
  }
};
const auto* const app_solver_environment = ::testing::AddGlobalTestEnvironment(new AppSolverSettings);
#endif

} // namespace

TEST(Embedding, SolversOnFourStdThreadsAtOnce) {
  std::vector<Outcome> outcomes(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) threads.emplace_back([&outcomes, t] { outcomes[t] = run(t); });
  for (std::thread& th : threads) th.join();
  expect_correct(outcomes);
#if SOFTMANIP_TEST_APP_SOLVER
  for (const Outcome& o : outcomes) { // outside any OpenMP region: serial, nothing forwarded
    EXPECT_GT(o.serial, 0);
    EXPECT_EQ(o.forwarded, 0);
  }
#endif
}

TEST(Embedding, SolversInTbbTasksAtOnce) {
  std::vector<Outcome> outcomes(kThreads);
  tbb::parallel_for(0, kThreads, [&](int t) { outcomes[t] = run(t); });
  expect_correct(outcomes);
}

TEST(Embedding, SolversOnTheThreadsOfTheCallersOpenMpTeam) {
  std::vector<Outcome> outcomes(kThreads);
#pragma omp parallel num_threads(kThreads)
  {
    const int t = omp_get_thread_num();
    outcomes[t] = run(t);
  }
  for (const Outcome& o : outcomes) EXPECT_EQ(o.team, kThreads);
  expect_correct(outcomes);
#if SOFTMANIP_TEST_APP_SOLVER
  for (const Outcome& o : outcomes) { // inside the caller's team too: serial, nothing forwarded
    EXPECT_GT(o.serial, 0);
    EXPECT_EQ(o.forwarded, 0);
  }
#endif
}

TEST(Embedding, SolversInAnOpenMpParallelForWithFourThreads) {
  omp_set_num_threads(kThreads);
  std::vector<Outcome> outcomes(2 * kThreads);
#pragma omp parallel for schedule(dynamic, 1)
  for (int t = 0; t < 2 * kThreads; ++t) outcomes[t] = run(t % kThreads);
  expect_correct(outcomes);
}

#if !SOFTMANIP_TEST_APP_SOLVER
TEST(Embedding, TheLibraryLeavesOpenMpAndTheBlasAlone) {
  // GOMP_parallel is libgomp's: the library does not interpose it.
  Dl_info info{};
  void* gomp = dlsym(RTLD_DEFAULT, "GOMP_parallel");
  ASSERT_NE(gomp, nullptr);
  ASSERT_NE(dladdr(gomp, &info), 0);
  EXPECT_NE(std::strstr(info.dli_fname, "libgomp"), nullptr) << info.dli_fname;
  // Solving does not change OpenBLAS's thread count (no set_blas_threads here).
  using GetThreads = int (*)();
  if (const auto get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"))) {
    const int before = get();
    run(1);
    EXPECT_EQ(get(), before);
  }
  EXPECT_EQ(blas_threads(), 0);
}
#endif
