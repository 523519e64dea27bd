#pragma once
// Shared helpers for the test suite: scenes built in code and random well-shaped states.

#include "softmanip/core/model.hpp"
#include "softmanip/core/scene.hpp"
#include "softmanip/solve/newton.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace softmanip::test {

/// x* of a scene at its own control, solved from rest (a test failure when it does not converge).
inline Eigen::VectorXd statics_at_control(const Scene& s) {
  const Model m = build_model(s);
  StaticsWorkspace ws(m);
  Eigen::VectorXd x = m.rest;
  const NewtonReport r = solve_statics(m, s.control, x, ws);
  EXPECT_TRUE(r.converged) << r.message;
  return x;
}

/// The bytes of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Rest positions plus a uniform random displacement of the given amplitude (fixed seed).
inline Eigen::VectorXd perturbed(const Eigen::VectorXd& rest, double amplitude, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-amplitude, amplitude);
  Eigen::VectorXd x = rest;
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += U(rng);
  return x;
}

/// A random controls vector of length n: translations in [−0.1, 0.1], angles in [−0.6, 0.6].
inline Eigen::VectorXd random_control(int num_handles, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> T(-0.1, 0.1), A(-0.6, 0.6);
  Eigen::VectorXd u(3 * num_handles);
  for (int i = 0; i < 2 * num_handles; ++i) u[i] = T(rng);
  for (int i = 0; i < num_handles; ++i) u[2 * num_handles + i] = A(rng);
  return u;
}

/// The default bar with no handles and no gravity: a free body.
inline Scene free_bar() {
  Scene s = default_scene();
  s.handles.clear();
  s.control.resize(0);
  s.gravity.setZero();
  s.features.clear();
  s.targets.clear();
  return s;
}

} // namespace softmanip::test
