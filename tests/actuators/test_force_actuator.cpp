// The force actuator ("forces", softmanip/actuators/force.hpp): a point, node or group force acts
// exactly as the equivalent dead load, its control follows the cavity pressures in u, IK keeps it
// within its range, and bad entries are reported at their JSON path. (Derivatives, JSON round
// trip and the gradient paths: test_actuator_conformance.cpp, as for every kind.)

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/actuators/force.hpp"
#include "softmanip/ik/ik.hpp"
#include "softmanip/solve/newton.hpp"

#include "test_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

using namespace softmanip;

namespace {

std::string error_path(const std::string& scene_json) {
  try {
    parse_scene(scene_json);
  } catch (const InputError& e) {
    return e.path;
  }
  return "(no error)";
}

/// The default bar clamped at its left end, with `more` (JSON members) added.
std::string clamped_bar(const std::string& more) {
  return R"({"handles": [{"box": [[-0.01, 0.44], [0.01, 0.56]], "fixed": true}], )" + more + "}";
}

} // namespace

TEST(ForceActuator, ActsAsTheEquivalentDeadLoad) {
  // f d̂ with f = 2.5, d = (3, 4)/5: at a node, at a point (barycentric shares) and over the
  // right end's boundary edges (a traction of f d̂ / L, L the end's length 0.1).
  const std::string d = "[3, 4]", fd = "[1.5, 2.0]", t = "[15, 20]";
  const std::string box = R"("box": [[0.99, 0.44], [1.01, 0.56]])";
  const struct {
    std::string force, load;
  } cases[] = {
      {R"({"node": 88, "direction": )" + d + "}", R"({"node": 88, "force": )" + fd + "}"},
      {R"({"point": [0.83, 0.52], "direction": )" + d + "}", R"({"point": [0.83, 0.52], "force": )" + fd + "}"},
      {"{" + box + R"(, "direction": )" + d + "}", "{" + box + R"(, "traction": )" + t + "}"},
  };
  for (const auto& c : cases) {
    Scene with_force = parse_scene(clamped_bar(R"("forces": [)" + c.force + "]"));
    ASSERT_EQ(with_force.control.size(), 1);
    with_force.control[0] = 2.5;
    const Scene with_load = parse_scene(clamped_bar(R"("loads": [)" + c.load + "]"));
    const Eigen::VectorXd a = test::statics_at_control(with_force), b = test::statics_at_control(with_load);
    EXPECT_LT((a - b).norm(), 1e-9 * (b - build_model(with_load).rest).norm()) << c.force;
    EXPECT_GT((a - test::statics_at_control([&] {
                 Scene none = with_force;
                 none.control[0] = 0.0;
                 return none;
               }())).norm(),
              1e-3)
        << "the force moves the body";
  }
}

TEST(ForceActuator, AGroupSpreadsTheForceByBoundaryLength) {
  const Scene s = parse_scene(clamped_bar(
      R"("forces": [{"box": [[0.99, 0.44], [1.01, 0.56]], "direction": [0, 2], "range": [0, 1]}])"));
  const Force& f = s.actuators.at(0).as<Force>();
  // The end column's 3 nodes: its two edges of length 0.05 give 1/4, 1/2, 1/4.
  ASSERT_EQ(f.nodes.size(), 3u);
  EXPECT_NEAR(f.weights[0], 0.25, 1e-12);
  EXPECT_NEAR(f.weights[1], 0.5, 1e-12);
  EXPECT_NEAR(f.weights[2], 0.25, 1e-12);
  EXPECT_EQ(f.direction, Eigen::Vector2d(0.0, 2.0)); // written as given, used normalized
  // Written as explicit nodes and weights, read back equal.
  const nlohmann::json entry = nlohmann::json::parse(scene_to_json(s))["forces"][0];
  EXPECT_EQ(entry["nodes"].size(), 3u);
  EXPECT_EQ(entry["direction"][1].get<double>(), 2.0);
  EXPECT_EQ(scene_to_json(parse_scene(scene_to_json(s))), scene_to_json(s));
  // Its measure: the point's position along d̂, here the end's mean height at rest.
  const ActuatorMeasure& position = Force::actuator_kind().measures[0];
  EXPECT_STREQ(position.name, "position");
  EXPECT_NEAR(position.value(s.actuators[0], s.mesh.rest), 0.5, 1e-12);
}

TEST(ForceActuator, ItsControlFollowsTheCavityPressures) {
  const std::string actuators =
      R"("cables": [{"points": [{"node": 4}, {"node": 85}]}], "cavities": [{"nodes": [30, 33, 34, 31]}])";
  const Scene before = parse_scene("{" + actuators + "}");
  const Scene after = parse_scene("{" + actuators + R"(, "forces": [{"node": 88, "direction": [0, 1]}])" + "}");
  const ControlLayout a = make_control_layout(before), b = make_control_layout(after);
  ASSERT_EQ(b.size(), a.size() + 1);
  for (int k = 0; k < a.size(); ++k) EXPECT_EQ(b.specs[k].name, a.specs[k].name) << "existing entries keep their place";
  EXPECT_EQ(b.specs.back().name, "force 0 magnitude");
  EXPECT_EQ(b.specs.back().unit, "force");
  EXPECT_EQ(b.names_text(), "u = [handle 0 x, handle 0 y, handle 1 x, handle 1 y, handle 0 angle, handle 1 angle, "
                            "cable 0 tension, cavity 0 pressure, force 0 magnitude]");
  // A force listed first in code still takes its place after the cavity (kinds in table order).
  Scene code = after;
  std::rotate(code.actuators.begin(), code.actuators.begin() + 2, code.actuators.end());
  ASSERT_TRUE(code.actuators[0].is<Force>());
  EXPECT_EQ(make_control_layout(code).names_text(), b.names_text());
  EXPECT_EQ(scene_to_json(code), scene_to_json(after));
}

TEST(ForceActuator, IkKeepsTheForceWithinItsRange) {
  // Targets well above what f ≤ 0.5 (half the body's weight) can lift the bar to.
  Scene s = parse_scene(clamped_bar(R"("forces": [{"node": 88, "direction": [0, 1], "range": [-0.5, 0.5]}],
                                      "targets": [[0.2414, 0.7], [0.7586, 0.9]])"));
  s.ik.method = IkMethod::lbfgs;
  s.ik.max_iterations = 60;
  const Model m = build_model(s);
  const IkResult r = solve_ik(m, {s.features, s.targets}, s.ik, s.control, m.rest);
  ASSERT_EQ(r.u.size(), 1);
  EXPECT_LE(r.u[0], 0.5);
  EXPECT_GE(r.u[0], -0.5);
  EXPECT_NEAR(r.u[0], 0.5, 1e-9) << r.message;
  ASSERT_EQ(r.active_bounds.size(), 1u);
  EXPECT_EQ(r.active_bounds[0].control, 0);
  EXPECT_EQ(r.active_bounds[0].side, 1);
}

TEST(ForceActuator, BadEntriesNameTheirJsonPath) {
  EXPECT_EQ(error_path(R"({"forces": [{"node": 3, "direction": [0, 0]}]})"), "/forces/0/direction");
  EXPECT_EQ(error_path(R"({"forces": [{"node": 3}]})"), "/forces/0/direction");
  EXPECT_EQ(error_path(R"({"forces": [{"node": 3, "point": [0.5, 0.5], "direction": [0, 1]}]})"), "/forces/0");
  EXPECT_EQ(error_path(R"({"forces": [{"node": 900, "direction": [0, 1]}]})"), "/forces/0/node");
  EXPECT_EQ(error_path(R"({"forces": [{"point": [5, 5], "direction": [0, 1]}]})"), "/forces/0/point");
  EXPECT_EQ(error_path(R"({"forces": [{"nodes": [1, 2], "weights": [0.5, 0.6], "direction": [0, 1]}]})"),
            "/forces/0/weights");
  EXPECT_EQ(error_path(R"({"forces": [{"node": 3, "direction": [0, 1], "range": [2, 1]}]})"), "/forces/0/range");
  // A selection whose nodes share no boundary edge (two nodes of different columns).
  EXPECT_EQ(error_path(R"({"forces": [{"circle": {"center": [0.5, 0.5], "radius": 0.02}, "direction": [0, 1]}]})"),
            "/forces/0/circle");
  // A spec built in code: validate_scene names the same paths.
  Scene s = default_scene();
  Force f;
  f.nodes = {3};
  f.weights = {1.0};
  f.direction = Eigen::Vector2d::Zero();
  s.actuators.push_back(f);
  s.control = Eigen::VectorXd::Zero(make_control_layout(s).size());
  try {
    validate_scene(s);
    FAIL() << "a zero direction was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/forces/0/direction");
  }
}
