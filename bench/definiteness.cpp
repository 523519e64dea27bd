// Measures the two ways of handling indefinite Hessians (Definiteness::adaptive_shift and
// ::project_elements) on hard static solves from rest: Newton iterations, factorizations, time.
// Prints a Markdown table (docs/model.md quotes it).

#include "softmanip/solve/app_solver.hpp"
#include "softmanip/solve/newton.hpp"

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace softmanip;

namespace {

struct Case {
  std::string name;
  Scene scene;
  Eigen::VectorXd u;
};

Scene bar(int columns, int rows, double length, double height, Eigen::Vector2d gravity) {
  BarSpec b;
  b.columns = columns;
  b.rows = rows;
  b.length = length;
  b.height = height;
  b.origin = Eigen::Vector2d(0, 0.5 - height / 2);
  Scene s = bar_scene(b);
  s.gravity = gravity;
  return s;
}

Eigen::VectorXd control(double xl, double xr, double tl, double tr) {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(6);
  u << xl, 0, xr, 0, tl, tr;
  return u;
}

} // namespace

int main() {
  use_application_solver_settings(1); // as the applications do (softmanip/solve/app_solver.hpp)
  std::vector<Case> cases = {
      {"default scene, gravity", default_scene(), Eigen::VectorXd::Zero(6)},
      {"default, ends pushed 0.3 inward, ±0.8 rad", default_scene(), control(0.3, -0.3, 0.8, -0.8)},
      {"default, quarter turns opposite (twist)", default_scene(), control(0, 0, 1.5708, -1.5708)},
      {"default, ends pushed 0.45 inward (buckling)", default_scene(), control(0.45, -0.45, 0, 0)},
      {"100×10 bar, g = −200", bar(100, 10, 1.0, 0.1, {0, -200}), Eigen::VectorXd::Zero(6)},
      {"100×10 bar, ends pushed 0.2 inward, ±1 rad", bar(100, 10, 1.0, 0.1, {0, -10}), control(0.2, -0.2, 1.0, -1.0)},
  };
  std::printf("| case | strategy | converged | Newton iterations | factorizations | time [ms] |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    const Model model = build_model(c.scene);
    for (Definiteness d : {Definiteness::adaptive_shift, Definiteness::project_elements}) {
      NewtonSettings s;
      s.definiteness = d;
      s.max_iterations = 500;
      double best_ms = 1e30;
      NewtonReport r;
      for (int rep = 0; rep < 3; ++rep) {
        StaticsWorkspace ws(model);
        Eigen::VectorXd x = model.rest;
        const auto t0 = std::chrono::steady_clock::now();
        r = solve_statics(model, c.u, x, ws, s);
        best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }
      std::printf("| %s | %s | %s | %d | %d | %.2f |\n", c.name.c_str(),
                  d == Definiteness::adaptive_shift ? "adaptive shift" : "per-element projection",
                  r.converged ? "yes" : "no", r.iterations, r.factorizations, best_ms);
    }
  }
}
