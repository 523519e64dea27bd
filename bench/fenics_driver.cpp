// softmanip's side of bench/fenics_compare.py: the same bar, Newton from rest until the residual is
// 1e-8 of the initial one, timed. Prints one JSON object.
//   softmanip_fenics_driver COLUMNS ROWS [REPEATS] [--mode automatic|eigen_ldlt] [--pin-stiffness K]

#include "bench_common.hpp"

#include "softmanip/memory.hpp"
#include "softmanip/newton.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

using namespace softmanip;

int main(int argc, char** argv) {
  keep_freed_memory(); // as the applications do (softmanip/memory.hpp)
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s COLUMNS ROWS [REPEATS] [--mode automatic|eigen_ldlt] [--pin-stiffness K]\n", argv[0]);
    return 2;
  }
  const int columns = std::atoi(argv[1]), rows = std::atoi(argv[2]);
  int repeats = 3;
  bool baseline = false;
  double pin_stiffness = 0.0;
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mode" && i + 1 < argc) baseline = std::string(argv[++i]) == "eigen_ldlt";
    else if (a == "--pin-stiffness" && i + 1 < argc) pin_stiffness = std::atof(argv[++i]);
    else repeats = std::max(1, std::atoi(argv[i]));
  }
  Scene scene = bench::bar_scene(columns, rows);
  if (pin_stiffness > 0) scene.pin_stiffness = pin_stiffness;
  const Model model = build_model(scene);
  NewtonSettings settings;
  if (baseline) settings.factor_reuse = FactorReuse::never;
  bool floor_active = false;
  {
    // Stop at 1e-8 of the initial residual, as DOLFINx's NewtonSolver(rtol = 1e-8) does — unless
    // that is below the round-off floor of the stiff pins: a pin's force k (x − p′) carries an
    // error of k·ε·|x| ≈ 1e6 · 1.1e-16 per pinned dof, ~3e-10 in all, i.e. ~1e-12 of the force
    // scale s_F, while the initial residual (gravity alone) is only ~3e-5 s_F. Then stop at
    // 3e-12 s_F, the tightest reliably reachable level (DOLFINx's Dirichlet rows have no such floor).
    StaticsWorkspace ws(model);
    const Energy energy(model, ws.layout, pin_anchors(model, scene.control));
    Eigen::VectorXd g;
    energy.gradient(model.rest, g);
    const double relative = 1e-8 * g.norm() / energy.force_scale();
    floor_active = relative < 3e-12;
    settings.tolerance = std::max(relative, 3e-12);
  }
  double first = 0.0, best = 1e300;
  NewtonReport r;
  for (int k = 0; k < repeats; ++k) {
    // First: everything from scratch (layout, analysis). Later: the analysis kept, no factorization.
    static std::unique_ptr<StaticsWorkspace> ws;
    const auto t0 = std::chrono::steady_clock::now();
    if (!ws) {
      ws = std::make_unique<StaticsWorkspace>(model);
      if (baseline) ws->solver = SparseCholesky(SparseCholesky::Mode::eigen_ldlt);
    } else {
      ws->solver.invalidate();
    }
    Eigen::VectorXd x = model.rest;
    r = solve_statics(model, scene.control, x, *ws, settings);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r.converged) {
      std::fprintf(stderr, "softmanip: %s\n", r.message.c_str());
      return 1;
    }
    if (k == 0) first = ms;
    if (k > 0 || repeats == 1) best = std::min(best, ms);
  }
  std::string history; // ‖∇E‖ / s_F before each Newton iteration and at the end
  for (double g : r.gradient_norms) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%.3e", history.empty() ? "" : ", ", g / r.force_scale);
    history += buf;
  }
  std::printf("{\"triangles\": %zu, \"dofs\": %d, \"iterations\": %d, \"factorizations\": %d, \"cg_iterations\": %d, "
              "\"first_ms\": %.3f, \"best_ms\": %.3f, \"factorization_ms\": %.3f, \"residual_reduction\": %.3g, "
              "\"pin_floor_active\": %s, \"tolerance\": %.3e, \"relative_gradient_history\": [%s]}\n",
              model.triangles.size(), model.num_dofs(), r.iterations, r.factorizations, r.linear_iterations, first, best,
              1e3 * r.timings.factorization, r.gradient_norms.back() / r.gradient_norms.front(),
              floor_active ? "true" : "false", settings.tolerance, history.c_str());
  return 0;
}
