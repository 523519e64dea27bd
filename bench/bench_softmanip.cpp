// The benchmark suite of docs/performance.md (Google Benchmark; run by scripts/bench.sh, which
// turns its JSON into the report and the log-log plot). Not part of the test suite.
//
// Families (each per bar size of bench_common.hpp, "1k" … "400k" triangles):
//   Statics/FromRest      Newton from the rest state, analysis done, no factorization held
//   Statics/Cold          the same plus the Hessian layout and the symbolic analysis
//   Statics/Warm          warm start after a small handle move (factorization held from before)
//   Statics/*/<solver>    the same with Eigen's SimplicialLDLT (course baseline) or CHOLMOD with
//                         its OpenMP regions (the state before this work), no factorization reuse
//   Kernel/*              one energy value, gradient, Hessian assembly, factorization, solve, analysis
//   Assembly/threads      Hessian assembly with 1 and 2 TBB threads
//   Dynamics/Step         one implicit-Euler step of a bar falling under gravity
//   IK/*                  Gauss–Newton IK (solve to convergence, one live frame), adjoint gradient
// Counters (per Newton iteration, in ms, where it applies): assembly_ms, factorization_ms,
// solve_ms, line_search_ms, other_ms, and overhead = (total − factorization) / factorization.

#include "bench_common.hpp"

#include "softmanip/solve/app_solver.hpp"
#include "softmanip/solve/dynamics.hpp"
#include "softmanip/core/memory.hpp"
#include "softmanip/ik/ik.hpp"
#include "softmanip/solve/newton.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>

using namespace softmanip;
using softmanip::bench::BarSize;

namespace {

/// One model per size, built once (building a 400k model takes a while and is not what we measure).
struct Problem {
  Scene scene;
  Model model;
  explicit Problem(const BarSize& s) : scene(bench::bar_scene(s.columns, s.rows)), model(build_model(scene)) {}
};

const Problem& problem(const BarSize& s) {
  static std::map<std::string, std::unique_ptr<Problem>> cache;
  auto& p = cache[s.name];
  if (!p) p = std::make_unique<Problem>(s);
  return *p;
}

enum class Solver { fast, eigen_ldlt, cholmod_openmp };

SparseCholesky make_solver(Solver s) {
  return SparseCholesky(s == Solver::eigen_ldlt ? SparseCholesky::Mode::eigen_ldlt : SparseCholesky::Mode::automatic);
}

NewtonSettings settings_for(Solver s) {
  NewtonSettings n;
  if (s != Solver::fast) n.factor_reuse = FactorReuse::never; // the textbook Newton of the baseline
  return n;
}

/// Restores CHOLMOD's OpenMP regions for the "before" measurements.
class OpenMpMode {
public:
  explicit OpenMpMode(Solver s) : previous_(cholmod_serial_openmp()) {
    set_cholmod_serial_openmp(s != Solver::cholmod_openmp);
  }
  ~OpenMpMode() { set_cholmod_serial_openmp(previous_); }

private:
  bool previous_;
};

/// Accumulates NewtonReports and publishes per-iteration phase times as counters.
struct PhaseCounters {
  NewtonTimings t;
  int iterations = 0, factorizations = 0, reused = 0, cg = 0, solves = 0;
  void add(const NewtonReport& r) {
    t.gradient += r.timings.gradient;
    t.hessian += r.timings.hessian;
    t.factorization += r.timings.factorization;
    t.solve += r.timings.solve;
    t.line_search += r.timings.line_search;
    t.total += r.timings.total;
    iterations += r.iterations;
    factorizations += r.factorizations;
    reused += r.reused_factorizations;
    cg += r.linear_iterations;
    ++solves;
  }
  void publish(benchmark::State& state) const {
    if (solves == 0) return;
    const double per_it = 1e3 / std::max(iterations, 1);
    state.counters["iterations"] = double(iterations) / solves;
    state.counters["factorizations"] = double(factorizations) / solves;
    state.counters["reused"] = double(reused) / solves;
    state.counters["cg_iterations"] = double(cg) / solves;
    state.counters["assembly_ms"] = (t.gradient + t.hessian) * per_it;
    state.counters["factorization_ms"] = t.factorization * per_it;
    state.counters["solve_ms"] = t.solve * per_it;
    state.counters["line_search_ms"] = t.line_search * per_it;
    const double other = t.total - t.gradient - t.hessian - t.factorization - t.solve - t.line_search;
    state.counters["other_ms"] = other * per_it;
    state.counters["iteration_ms"] = t.total * per_it;
    if (t.factorization > 0) state.counters["overhead"] = (t.total - t.factorization) / t.factorization;
  }
};

void label(benchmark::State& state, const BarSize& s) {
  state.counters["triangles"] = s.triangles();
  state.counters["dofs"] = 2.0 * s.columns * s.rows;
}

// ---- statics ----------------------------------------------------------------------------------

void statics_from_rest(benchmark::State& state, BarSize s, Solver solver, bool cold) {
  const Problem& p = problem(s);
  OpenMpMode omp(solver);
  auto ws = std::make_unique<StaticsWorkspace>(p.model);
  ws->solver = make_solver(solver);
  if (!cold) { // the symbolic analysis, outside the timing (large sizes run a single iteration)
    Eigen::VectorXd x = p.model.rest;
    solve_statics(p.model, p.scene.control, x, *ws, settings_for(solver));
  }
  PhaseCounters phases;
  for (auto _ : state) {
    if (cold) {
      ws = std::make_unique<StaticsWorkspace>(p.model); // layout, then analysis inside the solve
      ws->solver = make_solver(solver);
    } else {
      ws->solver.invalidate(); // keep the analysis, drop the factorization: a solve from scratch
    }
    Eigen::VectorXd x = p.model.rest;
    const NewtonReport r = solve_statics(p.model, p.scene.control, x, *ws, settings_for(solver));
    if (!r.converged) state.SkipWithError(r.message.c_str());
    phases.add(r);
  }
  phases.publish(state);
  label(state, s);
}

void statics_warm(benchmark::State& state, BarSize s, Solver solver) {
  const Problem& p = problem(s);
  OpenMpMode omp(solver);
  StaticsWorkspace ws(p.model);
  ws.solver = make_solver(solver);
  const NewtonSettings settings = settings_for(solver);
  Eigen::VectorXd x = p.model.rest, u = p.scene.control;
  solve_statics(p.model, u, x, ws, settings);
  PhaseCounters phases;
  int k = 0;
  for (auto _ : state) {
    u[2] = (k++ % 2 == 0) ? 0.01 : 0.0; // right handle 1% of the length to the right and back
    const NewtonReport r = solve_statics(p.model, u, x, ws, settings);
    if (!r.converged) state.SkipWithError(r.message.c_str());
    phases.add(r);
  }
  phases.publish(state);
  label(state, s);
}

// ---- kernels ----------------------------------------------------------------------------------

struct KernelSetup {
  const Problem& p;
  StaticsWorkspace ws;
  Energy energy;
  Eigen::VectorXd x, g, y;
  explicit KernelSetup(const BarSize& s)
      : p(problem(s)), ws(p.model), energy(p.model, ws.layout, pin_anchors(p.model, p.scene.control)),
        x(p.model.rest) {
    // A deformed state: the equilibrium under gravity.
    solve_statics(p.model, p.scene.control, x, ws);
    energy.gradient(x, g);
    energy.hessian(x, ws.hessian);
  }
};

void kernel(benchmark::State& state, BarSize s, std::string what) {
  KernelSetup k(s);
  for (auto _ : state) {
    if (what == "value") benchmark::DoNotOptimize(k.energy.value(k.x));
    if (what == "gradient") k.energy.gradient(k.x, k.g);
    if (what == "hessian") k.energy.hessian(k.x, k.ws.hessian);
    if (what == "factorize") k.ws.solver.factorize(k.ws.hessian);
    if (what == "solve") k.ws.solver.solve(k.g, k.y);
    if (what == "analyze") {
      SparseCholesky fresh;
      fresh.factorize(k.ws.hessian); // analysis + one factorization; minus Kernel/factorize = analysis
    }
    if (what == "layout") benchmark::DoNotOptimize(make_hessian_layout(k.p.model));
    benchmark::ClobberMemory();
  }
  if (what == "factorize") {
    state.counters["gflops"] = benchmark::Counter(k.ws.solver.factorization_flops() * 1e-9,
                                                  benchmark::Counter::kIsIterationInvariantRate);
    state.counters["nnz_L"] = k.ws.solver.factor_nonzeros();
    state.counters["supernodal"] = k.ws.solver.supernodal();
  }
  label(state, s);
}

void assembly_threads(benchmark::State& state, BarSize s) {
  const int threads = static_cast<int>(state.range(0));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  KernelSetup k(s);
  for (auto _ : state) {
    k.energy.hessian(k.x, k.ws.hessian);
    k.energy.gradient(k.x, k.g);
    benchmark::ClobberMemory();
  }
  label(state, s);
}

// ---- dynamics ---------------------------------------------------------------------------------

void dynamics_step(benchmark::State& state, BarSize s, Solver solver) {
  const Problem& p = problem(s);
  OpenMpMode omp(solver);
  StaticsWorkspace ws(p.model);
  ws.solver = make_solver(solver);
  DynamicsState st = rest_state(p.model);
  // One step outside the timing: the symbolic analysis (large sizes run a single iteration), and
  // the factorization a running simulation holds from its previous step.
  step_implicit_euler(p.model, p.scene.control, p.scene.timestep, st, ws, settings_for(solver));
  st = rest_state(p.model);
  PhaseCounters phases;
  int step = 0;
  for (auto _ : state) {
    if (step++ % 10 == 0) st = rest_state(p.model); // the first 10 steps of the fall, over and over
    const NewtonReport r = step_implicit_euler(p.model, p.scene.control, p.scene.timestep, st, ws, settings_for(solver));
    if (!r.converged) state.SkipWithError(r.message.c_str());
    phases.add(r);
  }
  phases.publish(state);
  label(state, s);
}

// ---- manipulation -----------------------------------------------------------------------------

IkSettings gauss_newton_rigidity() {
  IkSettings s;
  s.method = IkMethod::gauss_newton;
  s.gradient = GradientPath::adjoint;
  s.regularizer.kind = RegularizerKind::rigidity;
  s.regularizer.weight = kDefaultRegularizerWeight;
  return s;
}

/// The manipulation issue's vertical targets: features to (0.5, 0.75) and (0.5, 0.25).
IkTargets vertical_targets(const Scene& scene) {
  IkTargets g;
  g.features = scene.features;
  g.targets = {Eigen::Vector2d(0.5, 0.75), Eigen::Vector2d(0.5, 0.25)};
  return g;
}

/// Features lifted by 5% of the length: a reachable, moderate move.
IkTargets lifted_targets(const Scene& scene) {
  IkTargets g;
  g.features = scene.features;
  for (const Eigen::Vector2d& t : scene.targets) g.targets.push_back(t + Eigen::Vector2d(0.0, 0.05));
  return g;
}

void ik_solve(benchmark::State& state, BarSize s, bool vertical) {
  const Problem& p = problem(s);
  const IkTargets goal = vertical ? vertical_targets(p.scene) : lifted_targets(p.scene);
  const IkSettings settings = gauss_newton_rigidity();
  IkResult r;
  for (auto _ : state) r = solve_ik(p.model, goal, settings, p.scene.control, p.model.rest);
  state.counters["ik_iterations"] = r.iterations;
  state.counters["max_feature_error"] = r.max_feature_error;
  state.counters["reachable"] = r.reachable;
  int newton = 0, solves = 0;
  for (const IkIteration& it : r.history) newton += it.newton_iterations, solves += it.statics_solves;
  state.counters["newton_iterations"] = newton;
  state.counters["statics_solves"] = solves;
  label(state, s);
}

/// One live-IK frame: ik_iterate (one Gauss–Newton iteration with its statics re-solve).
void ik_frame(benchmark::State& state, BarSize s) {
  const Problem& p = problem(s);
  const IkTargets goal = lifted_targets(p.scene);
  const IkSettings settings = gauss_newton_rigidity();
  IkState st = ik_start(p.model, goal, settings, p.scene.control, p.model.rest);
  int frames = 0;
  std::vector<double> times; // per frame [ms], for the median and the slowest frame
  for (auto _ : state) {
    if (st.done) { // start over (outside the timing): the frames of a whole solve are measured
      state.PauseTiming();
      st = ik_start(p.model, goal, settings, p.scene.control, p.model.rest);
      state.ResumeTiming();
    }
    const auto t0 = std::chrono::steady_clock::now();
    ik_iterate(p.model, goal, settings, st);
    times.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    ++frames;
  }
  state.counters["frames"] = frames;
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    state.counters["median_ms"] = times[times.size() / 2];
    state.counters["max_ms"] = times.back();
  }
  label(state, s);
}

/// The adjoint gradient dO/du at a converged equilibrium, next to one Newton iteration.
void adjoint_gradient(benchmark::State& state, BarSize s) {
  const Problem& p = problem(s);
  const IkTargets goal = lifted_targets(p.scene);
  const IkSettings settings = gauss_newton_rigidity();
  StaticsWorkspace ws(p.model);
  const NewtonSettings newton;
  const Equilibrium eq = solve_equilibrium(p.model, p.scene.control, p.model.rest, ws, newton);
  const GradientContext ctx{p.model, goal, settings.regularizer, settings.regularizer.weight, eq, ws, newton};
  for (auto _ : state) benchmark::DoNotOptimize(objective_gradient_u(ctx, GradientPath::adjoint));
  // One Newton iteration for scale: Hessian assembly + factorization + solve.
  const Energy energy(p.model, ws.layout, p.scene.control);
  StaticsWorkspace scratch(p.model);
  Eigen::VectorXd g;
  energy.gradient(eq.x, g);
  double best = 1e30;
  for (int k = 0; k < 3; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    energy.hessian(eq.x, scratch.hessian);
    scratch.solver.factorize(scratch.hessian);
    benchmark::DoNotOptimize(scratch.solver.solve(g));
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  state.counters["newton_iteration_ms"] = best;
  state.counters["factor_at_solution"] = eq.factor_at_solution;
  label(state, s);
}

// ---- registration -----------------------------------------------------------------------------

const char* solver_name(Solver s) {
  return s == Solver::fast ? "" : s == Solver::eigen_ldlt ? "/eigen_ldlt" : "/cholmod_openmp";
}

/// Few, long iterations for big sizes; the minimum of 3 repetitions is what the report uses.
benchmark::internal::Benchmark* configure(benchmark::internal::Benchmark* b, const BarSize& s) {
  b->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(3)->ReportAggregatesOnly(true);
  b->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
  if (s.triangles() > 150000) b->Iterations(1);
  else if (s.triangles() > 50000) b->Iterations(2);
  else b->MinTime(0.2);
  return b;
}

int register_all() {
  for (const BarSize& s : bench::scaling_sizes()) {
    const std::string n = s.name;
    for (Solver solver : {Solver::fast, Solver::eigen_ldlt, Solver::cholmod_openmp}) {
      if (solver != Solver::fast && s.triangles() > 250000) continue; // baselines: minutes at 400k
      configure(benchmark::RegisterBenchmark(("Statics/FromRest/" + n + solver_name(solver)).c_str(),
                                             statics_from_rest, s, solver, false), s);
      configure(benchmark::RegisterBenchmark(("Statics/Warm/" + n + solver_name(solver)).c_str(), statics_warm, s,
                                             solver), s);
      configure(benchmark::RegisterBenchmark(("Dynamics/Step/" + n + solver_name(solver)).c_str(), dynamics_step, s,
                                             solver), s);
    }
    configure(benchmark::RegisterBenchmark(("Statics/Cold/" + n).c_str(), statics_from_rest, s, Solver::fast, true), s);
    for (const char* k : {"value", "gradient", "hessian", "factorize", "solve", "analyze", "layout"})
      configure(benchmark::RegisterBenchmark(("Kernel/" + std::string(k) + "/" + n).c_str(), kernel, s, k), s);
    configure(benchmark::RegisterBenchmark(("Assembly/threads/" + n).c_str(), assembly_threads, s), s)
        ->Arg(1)
        ->Arg(2);
  }
  // Manipulation: the course's default scene (30 × 3) and its 100-column version with the
  // vertical targets, and the 10k bar with lifted targets.
  const BarSize course30{"course30", 30, 3}, course100{"course100", 100, 3};
  const BarSize bar10k = bench::scaling_sizes()[1];
  configure(benchmark::RegisterBenchmark("IK/Solve/vertical/course30", ik_solve, course30, true), course30);
  configure(benchmark::RegisterBenchmark("IK/Solve/vertical/course100", ik_solve, course100, true), course100);
  configure(benchmark::RegisterBenchmark("IK/Solve/lifted/10k", ik_solve, bar10k, false), bar10k);
  configure(benchmark::RegisterBenchmark("IK/Frame/lifted/10k", ik_frame, bar10k), bar10k);
  configure(benchmark::RegisterBenchmark("IK/Frame/lifted/course30", ik_frame, course30), course30);
  for (const BarSize& s : {course30, bar10k, bench::scaling_sizes()[3]})
    configure(benchmark::RegisterBenchmark(("IK/Adjoint/" + std::string(s.name)).c_str(), adjoint_gradient, s), s);
  // The course comparison: the default scene and the 300 × 30 bar, static solve from rest.
  const BarSize course300{"course300", 300, 30};
  for (const BarSize& s : {course30, course300})
    for (Solver solver : {Solver::fast, Solver::eigen_ldlt})
      configure(benchmark::RegisterBenchmark(("Statics/FromRest/" + std::string(s.name) + solver_name(solver)).c_str(),
                                             statics_from_rest, s, solver, false), s);
  return 0;
}

const int registered = register_all();

} // namespace

int main(int argc, char** argv) {
  softmanip::keep_freed_memory(); // as the applications do (softmanip/core/memory.hpp)
  softmanip::use_application_solver_settings(1); // as the applications do (softmanip/solve/app_solver.hpp)
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
