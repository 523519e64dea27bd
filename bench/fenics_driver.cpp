// softmanip's side of bench/fenics_compare.py: the same bar, Newton from rest until the residual is
// 1e-8 of the initial one, timed. Prints one JSON object. The end columns are fixed as DOLFINx fixes
// them, by exact pins (Dirichlet conditions); --pin-stiffness K holds them by penalty springs instead.
//   softmanip_fenics_driver COLUMNS ROWS [REPEATS] [--mode automatic|eigen_ldlt] [--pin-stiffness K]

#include "bench_common.hpp"

#include "softmanip/solve/app_solver.hpp"
#include "softmanip/core/memory.hpp"
#include "softmanip/solve/newton.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <cmath>
#include <memory>
#include <string>

using namespace softmanip;

int main(int argc, char** argv) {
  keep_freed_memory(); // as the applications do (softmanip/core/memory.hpp)
  use_application_solver_settings(1); // as the applications do (softmanip/solve/app_solver.hpp)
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
  scene.pin_mode = pin_stiffness > 0 ? PinMode::penalty : PinMode::exact;
  if (pin_stiffness > 0) scene.pin_stiffness = pin_stiffness;
  const Model model = build_model(scene);
  NewtonSettings settings;
  if (baseline) settings.factor_reuse = FactorReuse::never;
  bool floor_active = false;
  {
    // Stop at 1e-8 of the initial residual, unless that is below the round-off floor of ∇E.
    // softmanip's state is the absolute position x (|x| ≈ 1 on this bar), so every edge vector
    // x_b − x_a carries an error ε|x| that a displacement-based code (DOLFINx: |u| ≈ 0.015) does
    // not have: the elastic forces then scatter by ≈ ε|x|·μ per node, ≈ ε μ |x| √dofs in the norm
    // (measured at 200k triangles: ‖∇E‖ stalls near 1.1e-10 = 3.4e-8 of the initial 3.2e-3).
    // Newton's own test (ForceScale) stops at the larger of tolerance · loads and that floor, so
    // the tolerance is 1e-8 of the initial residual in units of the loads.
    StaticsWorkspace ws(model);
    const Energy energy(model, ws.layout, scene.control);
    Eigen::VectorXd g;
    energy.gradient(model.rest, g);
    settings.tolerance = 1e-8 * g.norm() / energy.force_scale(model.rest).loads;
  }
  double first = 0.0, best = 1e300;
  NewtonReport r;
  NewtonTimings split; // of the best repetition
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
    if ((k > 0 || repeats == 1) && ms < best) {
      best = ms;
      split = r.timings;
    }
  }
  floor_active = r.roundoff_floor > settings.tolerance * r.force_scale; // at the returned x
  std::string history; // ‖∇E‖ / s_F before each Newton iteration and at the end
  for (double g : r.gradient_norms) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%.3e", history.empty() ? "" : ", ", g / r.force_scale);
    history += buf;
  }
  std::printf("{\"triangles\": %zu, \"dofs\": %d, \"iterations\": %d, \"factorizations\": %d, \"cg_iterations\": %d, "
              "\"first_ms\": %.3f, \"best_ms\": %.3f, \"factorization_ms\": %.3f, "
              "\"split_ms\": {\"assembly\": %.3f, \"factorization\": %.3f, \"solve\": %.3f, \"line_search\": %.3f}, \"residual_reduction\": %.3g, "
              "\"pins\": \"%s\", \"round_off_floor_active\": %s, \"tolerance\": %.17g, \"relative_gradient_history\": [%s]}\n",
              model.triangles.size(), model.num_dofs(), r.iterations, r.factorizations, r.linear_iterations, first, best,
              1e3 * split.factorization, 1e3 * (split.gradient + split.hessian), 1e3 * split.factorization,
              1e3 * split.solve, 1e3 * split.line_search, r.gradient_norms.back() / r.gradient_norms.front(),
              to_string(scene.pin_mode), floor_active ? "true" : "false", settings.tolerance, history.c_str());
  return 0;
}
