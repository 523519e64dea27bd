// The argument checks shared by the CLI and the Python module (validate.hpp): each problem named
// at the argument the caller gave, with one wording.

#include "softmanip/actuators/controls.hpp"
#include "softmanip/core/scene.hpp"
#include "softmanip/core/validate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

namespace {

using namespace softmanip;

/// The what() of the ArgumentError `f` throws, after checking that it names `argument`; "" if none.
std::string refusal(const std::function<void()>& f, const std::string& argument) {
  try {
    f();
  } catch (const ArgumentError& e) {
    EXPECT_EQ(e.argument, argument);
    EXPECT_EQ(std::string(e.what()), argument + ": " + e.problem);
    return e.what();
  }
  return "";
}

const double nan = std::numeric_limits<double>::quiet_NaN();

TEST(Validate, TimestepPositiveFiniteAndSquarable) {
  const Scene s = default_scene();
  EXPECT_EQ(refusal([&] { check_timestep(s, 0.0, "--timestep"); }, "--timestep"),
            "--timestep: must be a positive finite number, got 0");
  EXPECT_EQ(refusal([&] { check_timestep(s, nan, "timestep"); }, "timestep"),
            "timestep: must be a positive finite number, got nan");
  // 1e-200 is positive and finite, but h² underflows: the scale check says so at the argument.
  EXPECT_NE(refusal([&] { check_timestep(s, 1e-200, "timestep"); }, "timestep").find("below 1e-150"),
            std::string::npos);
  EXPECT_EQ(refusal([&] { check_timestep(s, 0.01, "timestep"); }, "timestep"), "");
}

TEST(Validate, ControlLengthFiniteBoundsAndScale) {
  const Scene s = default_scene();
  EXPECT_EQ(refusal([&] { check_control(s, Eigen::VectorXd::Zero(2), "u"); }, "u"),
            "u: expected 6 values (3 per handle), got 2");
  Eigen::VectorXd u = Eigen::VectorXd::Zero(6);
  u[3] = nan;
  EXPECT_EQ(refusal([&] { check_control(s, u, "--control"); }, "--control"), "--control: value 4 is not finite");
  u[3] = 1e14; // a translation the mesh's coordinates no longer resolve
  EXPECT_NE(refusal([&] { check_control(s, u, "--control"); }, "--control"), "");
  EXPECT_EQ(refusal([&] { check_control(s, Eigen::VectorXd::Zero(6), "u"); }, "u"), "");
}

TEST(Validate, TargetsCountFiniteAndScale) {
  const Scene s = default_scene(); // two features
  EXPECT_EQ(refusal([&] { check_targets(s, Eigen::VectorXd::Zero(2), "--targets"); }, "--targets"),
            "--targets: expected 4 values (2 per feature), got 2");
  Eigen::VectorXd t = Eigen::VectorXd::Zero(4);
  t[3] = nan;
  EXPECT_EQ(refusal([&] { check_targets(s, t, "targets"); }, "targets"), "targets: target 2 y is not finite");
  t[3] = 0.0;
  t[0] = 1e300; // the objective ½|s − t|² would be +inf
  EXPECT_EQ(refusal([&] { check_targets(s, t, "targets"); }, "targets").rfind("targets: target 1 x = 1e+300 lies beyond 1e+150", 0),
            0u);
  t[0] = 1e6; // far, representable: merely unreachable
  EXPECT_EQ(refusal([&] { check_targets(s, t, "targets"); }, "targets"), "");
}

TEST(Validate, StatesAndVelocities) {
  const Scene s = default_scene();
  const int n = s.mesh.num_nodes();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(2 * n);
  v[7] = nan;
  EXPECT_EQ(refusal([&] { check_velocities(s, v, "v0"); }, "v0"), "v0: value 8 (node 3 y) is not finite");
  EXPECT_EQ(refusal([&] { check_state(Eigen::VectorXd::Zero(3), n, "x0"); }, "x0"),
            "x0: expected " + std::to_string(2 * n) + " values (2 per node), got 3");
  v.setConstant(1e100);
  EXPECT_NE(refusal([&] { check_velocities(s, v, "v0"); }, "v0").find("kinetic energy scale"), std::string::npos);
  v.setConstant(3.0);
  EXPECT_EQ(refusal([&] { check_velocities(s, v, "v0"); }, "v0"), "");
}

TEST(Validate, KeyframesStrictlyIncreasingFiniteTimes) {
  const Scene s = default_scene();
  std::vector<ControlKeyframe> k(2, ControlKeyframe{0.0, Eigen::VectorXd::Zero(6)});
  EXPECT_EQ(refusal([&] { check_keyframes(s, k, "times", "u"); }, "times[1]"),
            "times[1]: times must increase: 0 follows 0 (keyframe 0)");
  k[1].time = nan;
  EXPECT_EQ(refusal([&] { check_keyframes(s, k, "times", "u"); }, "times[1]"), "times[1]: the time is not finite");
  k[1].time = 1.0;
  k[1].control[0] = nan;
  EXPECT_EQ(refusal([&] { check_keyframes(s, k, "times", "u"); }, "u[1]"), "u[1]: value 1 is not finite");
  // The keyframe file's parser uses the same time check, at the JSON pointer.
  const std::string text = R"([{"time": 0, "control": [0,0,0,0,0,0]}, {"time": 0, "control": [0,0,0,0,0,0]}])";
  try {
    parse_control_keyframes(text, make_control_layout(s), "keys.json");
    ADD_FAILURE() << "equal times accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "keys.json#/1/time: times must increase: 0 follows 0 (keyframe 0)");
  }
}

TEST(Validate, CountsTolerancesThreadsAndWeights) {
  EXPECT_EQ(refusal([] { check_thread_count("threads", 1000000); }, "threads"),
            "threads: must be between 1 and 1024, got 1000000");
  EXPECT_EQ(refusal([] { check_thread_count("--threads", 0); }, "--threads"),
            "--threads: must be between 1 and 1024, got 0");
  EXPECT_EQ(refusal([] { check_thread_count("--threads", 1024); }, "--threads"), "");
  EXPECT_EQ(refusal([] { check_positive_count("--max-iterations", 0); }, "--max-iterations"),
            "--max-iterations: must be positive, got 0");
  EXPECT_EQ(refusal([] { check_positive_finite("--tolerance", -1.0); }, "--tolerance"),
            "--tolerance: must be a positive finite number, got -1");
  EXPECT_EQ(refusal([] { check_regularizer_weight("regularize", -0.5); }, "regularize"),
            "regularize: the weight must be non-negative, got -0.5");
  EXPECT_EQ(refusal([] { check_regularizer_weight("regularize", nan); }, "regularize"),
            "regularize: the weight must be finite, got nan");
}

} // namespace
