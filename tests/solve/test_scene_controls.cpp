// Every example scene in scenes/ solves at controls from 1e-12 of its control to its bounds: statics
// (solve_statics_continued, what `softmanip statics` and Python's statics run) converges at
// u = s·u0 for s ∈ {1e-12, 1e-8, 1e-5, 1e-3, 1} and with each actuator at each of its bounds.
// u0 is the scene's control, with each zero entry replaced by its nonzero bound (a cable's top
// tension, a cavity's top pressure) or, for a movable handle, by a moderate move, so that every
// control is exercised. Tiny controls on a scene without gravity or loads are the stopping test's
// hardest case (the forces acting shrink with the control while the elastic forces' round-off
// does not): they must converge at once, in at most one Newton iteration.
//
// Debug and sanitizer builds run a reduced set (s ∈ {1e-12, 1e-5, 1} and the upper bounds): the
// same checks, a third of the solves.

#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

using namespace softmanip;

namespace {

#if !defined(NDEBUG) || defined(__SANITIZE_ADDRESS__)
constexpr bool kReduced = true;
#else
constexpr bool kReduced = false;
#endif

std::vector<std::string> scene_files() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes"))
    if (e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

/// The scene's control with every zero entry made nonzero (see the file comment).
Eigen::VectorXd full_control(const Scene& scene, const Model& model) {
  const ControlLayout& L = model.controls;
  Eigen::VectorXd u0 = scene.control;
  const double size = model.element_size * std::sqrt(static_cast<double>(model.triangles.size()));
  int movable = 0;
  for (const ControlLayout::HandleSlots& h : L.handles) {
    if (!h.movable()) continue;
    const double sign = movable++ % 2 == 0 ? 1.0 : -1.0;
    if (u0[h.translation] == 0.0 && u0[h.translation + 1] == 0.0) {
      u0[h.translation] = 0.02 * sign * size;
      u0[h.translation + 1] = 0.01 * size;
    }
    if (u0[h.angle] == 0.0) u0[h.angle] = 0.05 * sign;
  }
  for (int k = 0; k < u0.size(); ++k)
    if (u0[k] == 0.0) {
      if (std::isfinite(L.upper[k]) && L.upper[k] != 0.0) u0[k] = L.upper[k];
      else if (std::isfinite(L.lower[k]) && L.lower[k] != 0.0) u0[k] = L.lower[k];
    }
  return L.project(u0);
}

struct Case {
  std::string name;
  Eigen::VectorXd u;
  bool tiny = false; ///< s ≤ 1e-8
};

std::vector<Case> cases_of(const Scene& scene, const Model& model) {
  const Eigen::VectorXd u0 = full_control(scene, model);
  std::vector<Case> cases;
  const std::vector<double> scales = kReduced ? std::vector<double>{1e-12, 1e-5, 1.0}
                                              : std::vector<double>{1e-12, 1e-8, 1e-5, 1e-3, 1.0};
  for (double s : scales) cases.push_back({"s = " + std::to_string(s), s * u0, s <= 1e-8});
  const ControlLayout& L = model.controls;
  for (std::size_t a = 0; a < L.actuators.size(); ++a)
    for (int side : {-1, 1}) {
      if (kReduced && side < 0) continue;
      Eigen::VectorXd u = u0;
      bool bounded = false;
      for (int k : L.actuators[a]) {
        const double b = side < 0 ? L.lower[k] : L.upper[k];
        if (std::isfinite(b)) u[k] = b, bounded = true;
      }
      if (bounded)
        cases.push_back({"actuator " + std::to_string(a) + (side < 0 ? " at its lower" : " at its upper") + " bound", u});
    }
  return cases;
}

} // namespace

TEST(SceneControls, StaticsConvergesOnEverySceneFromTinyControlsToTheBounds) {
  const std::vector<std::string> files = scene_files();
  ASSERT_GE(files.size(), 10u) << "the example scenes were not found";
  int solves = 0;
  for (const std::string& file : files) {
    const Scene scene = load_scene(file);
    const Model model = build_model(scene);
    const bool unloaded = model.external_force.isZero(0.0);
    for (const Case& c : cases_of(scene, model)) {
      StaticsWorkspace ws(model);
      Eigen::VectorXd x = model.rest;
      const SteppedStatics r = solve_statics_continued(model, c.u, x, ws);
      ++solves;
      const NewtonReport& last = r.steps.back();
      ASSERT_TRUE(r.converged) << file << ", " << c.name << ": " << (r.message.empty() ? last.message : r.message);
      EXPECT_LE(last.residual, last.threshold) << file << ", " << c.name;
      if (c.tiny && unloaded) {
        EXPECT_FALSE(r.automatic) << file << ", " << c.name;
        EXPECT_LE(r.iterations, 1) << file << ", " << c.name << ": a tiny control must converge at once ("
                                   << last.message << ")";
      }
    }
  }
  EXPECT_GE(solves, kReduced ? 40 : 70);
}

// The stopping test still refuses what is not an equilibrium at these scales: the rest state
// under a tiny cable tension or cavity pressure, and the equilibrium displaced by 1 % of its
// displacement, are not converged (their residual above round-off exceeds the bar).
TEST(SceneControls, AStateAwayFromEquilibriumIsNotAcceptedAtTinyControls) {
  for (const char* name : {"cable-finger.json", "pneumatic-actuator.json"}) {
    const Scene scene = load_scene(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/" + name);
    const Model model = build_model(scene);
    for (double s : {1e-8, 1e-5}) {
      const Eigen::VectorXd u = s * full_control(scene, model);
      StaticsWorkspace ws(model);
      Eigen::VectorXd x = model.rest;
      const NewtonReport r = solve_statics(model, u, x, ws);
      ASSERT_TRUE(r.converged) << name << ", s = " << s << ": " << r.message;
      EXPECT_GE(r.iterations, 1) << name << ", s = " << s << ": the rest state is no equilibrium";
      const Energy energy(model, ws.layout, u);
      const NewtonSettings defaults;
      Eigen::VectorXd g;
      const auto accepted = [&](const Eigen::VectorXd& y) {
        energy.gradient(y, g);
        const ForceScale fs = energy.force_scale(y);
        return fs.residual(g) <= defaults.tolerance * fs.loads;
      };
      EXPECT_TRUE(accepted(x)) << name << ", s = " << s;
      EXPECT_FALSE(accepted(model.rest)) << name << ", s = " << s;
      const Eigen::VectorXd displaced = x + 0.01 * (x - model.rest);
      EXPECT_FALSE(accepted(displaced)) << name << ", s = " << s << ": 1 % of the displacement off";
    }
  }
}
