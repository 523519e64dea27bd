// The default scene, the JSON scene format (every documented default and every rejected input,
// each at its JSON pointer), the example scenes in scenes/, and the JSON round trip.

#include "softmanip/ik/ik_settings.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

using namespace softmanip;
using json = nlohmann::json;

namespace {

std::string scene_file(const std::string& name) { return std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/" + name; }

bool same(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return a.size() == b.size() && a == b; }

/// Exact equality of every field: the round trip and default.json must reproduce scenes bit for bit.
void expect_same_scene(const Scene& a, const Scene& b) {
  EXPECT_TRUE(same(a.mesh.rest, b.mesh.rest));
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.material.mu(), b.material.mu());
  EXPECT_EQ(a.material.kappa(), b.material.kappa());
  EXPECT_EQ(a.material.model, b.material.model);
  EXPECT_EQ(a.density, b.density);
  EXPECT_EQ(a.gravity, b.gravity);
  EXPECT_EQ(a.pin_stiffness, b.pin_stiffness);
  EXPECT_EQ(a.pin_mode, b.pin_mode);
  ASSERT_EQ(a.handles.size(), b.handles.size());
  for (size_t h = 0; h < a.handles.size(); ++h) {
    EXPECT_EQ(a.handles[h].nodes, b.handles[h].nodes) << "handle " << h;
    EXPECT_EQ(a.handles[h].center, b.handles[h].center) << "handle " << h;
  }
  ASSERT_EQ(a.loads.size(), b.loads.size());
  for (size_t l = 0; l < a.loads.size(); ++l) {
    EXPECT_EQ(a.loads[l].node, b.loads[l].node);
    EXPECT_EQ(a.loads[l].force, b.loads[l].force);
  }
  ASSERT_EQ(a.features.size(), b.features.size());
  for (size_t f = 0; f < a.features.size(); ++f) {
    EXPECT_EQ(a.features[f].nodes, b.features[f].nodes) << "feature " << f;
    EXPECT_EQ(a.features[f].weights, b.features[f].weights) << "feature " << f;
  }
  EXPECT_EQ(a.targets, b.targets);
  EXPECT_TRUE(same(a.control, b.control));
  EXPECT_EQ(a.timestep, b.timestep);
  EXPECT_EQ(a.ik.method, b.ik.method);
  EXPECT_EQ(a.ik.gradient, b.ik.gradient);
  EXPECT_EQ(a.ik.regularizer.kind, b.ik.regularizer.kind);
  EXPECT_EQ(a.ik.regularizer.weight, b.ik.regularizer.weight);
  EXPECT_EQ(a.ik.regularizer.continuation, b.ik.regularizer.continuation);
  EXPECT_EQ(a.ik.regularizer.continuation_factor, b.ik.regularizer.continuation_factor);
  EXPECT_EQ(a.ik.regularizer.continuation_stages, b.ik.regularizer.continuation_stages);
  EXPECT_EQ(a.ik.fd_step, b.ik.fd_step);
  EXPECT_EQ(a.ik.max_iterations, b.ik.max_iterations);
  EXPECT_EQ(a.ik.tolerance, b.ik.tolerance);
}

/// Parses `text`, expecting InputError at `path` whose message contains every one of `needles`.
void expect_error(const std::string& text, const std::string& path, std::initializer_list<std::string> needles) {
  SCOPED_TRACE(text);
  try {
    parse_scene(text);
    ADD_FAILURE() << "no InputError; expected one at '" << path << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, path) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    for (const std::string& needle : needles)
      EXPECT_NE(what.find(needle), std::string::npos) << "'" << needle << "' not in: " << what;
  }
}

/// A small explicit mesh: the unit square split into two CCW triangles (nodes 0..3 counter-clockwise).
json unit_square() { return json::parse(R"({"vertices": [[0,0],[1,0],[1,1],[0,1]], "triangles": [[0,1,2],[0,2,3]]})"); }

} // namespace

// ---------------------------------------------------------------------------------------------
// The default scene.

TEST(DefaultScene, CourseSetup) {
  const Scene s = default_scene();
  EXPECT_EQ(s.mesh.num_nodes(), 90);
  EXPECT_EQ(s.mesh.num_triangles(), 116);
  EXPECT_EQ(s.material.mu(), 1024.0);
  EXPECT_EQ(s.material.kappa(), 1024.0);
  EXPECT_EQ(s.density, 1.0);
  EXPECT_EQ(s.gravity, Eigen::Vector2d(0, -10));
  EXPECT_EQ(s.pin_stiffness, 1e6);
  EXPECT_EQ(s.timestep, 0.01);
  ASSERT_EQ(s.num_handles(), 2);
  EXPECT_EQ(s.handles[0].nodes, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(s.handles[1].nodes, (std::vector<int>{87, 88, 89}));
  EXPECT_EQ(s.handles[0].center, Eigen::Vector2d(0, 0.5));
  EXPECT_EQ(s.handles[1].center, Eigen::Vector2d(1, 0.5));
  ASSERT_EQ(s.features.size(), 2u);
  EXPECT_EQ(s.features[0].nodes, (std::array<int, 3>{22, 22, 22}));
  EXPECT_EQ(s.features[1].nodes, (std::array<int, 3>{67, 67, 67}));
  EXPECT_EQ(7 * 3 + 1, 22);
  EXPECT_EQ(22 * 3 + 1, 67);
  for (const Feature& f : s.features)
    EXPECT_EQ(f.weights, Eigen::Vector3d(1, 0, 0));
  ASSERT_EQ(s.targets.size(), 2u);
  EXPECT_EQ(s.targets[0], node(s.mesh.rest, 22));
  EXPECT_EQ(s.targets[1], node(s.mesh.rest, 67));
  EXPECT_EQ(s.control.size(), 6);
  EXPECT_EQ(s.control, Eigen::VectorXd::Zero(6));
  EXPECT_TRUE(s.loads.empty());
  EXPECT_EQ(s.ik.method, IkMethod::gauss_newton);
  EXPECT_EQ(s.ik.gradient, GradientPath::adjoint);
  EXPECT_NO_THROW(validate_scene(s));
}

TEST(DefaultScene, EmptyDocumentAndDefaultNameGiveIt) {
  expect_same_scene(parse_scene("{}"), default_scene());
  expect_same_scene(load_scene("default"), default_scene());
}

// ---------------------------------------------------------------------------------------------
// validate_scene on scenes built in code.

TEST(ValidateScene, RejectsBrokenScenesBuiltInCode) {
  auto expect_invalid = [](const Scene& s, const std::string& path, const std::string& needle) {
    try {
      validate_scene(s);
      ADD_FAILURE() << "no InputError at " << path;
    } catch (const InputError& e) {
      EXPECT_EQ(e.path, path) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Scene s = default_scene();
  s.control.resize(5);
  expect_invalid(s, "/control", "expected 6");
  s = default_scene();
  s.control[3] = std::nan("");
  expect_invalid(s, "/control/3", "finite");
  s = default_scene();
  s.handles[1].nodes.push_back(90);
  expect_invalid(s, "/handles/1/nodes/3", "out of range");
  s = default_scene();
  s.handles[0].nodes.clear();
  expect_invalid(s, "/handles/0/nodes", "no nodes");
  s = default_scene();
  std::swap(s.mesh.triangles[3][1], s.mesh.triangles[3][2]);
  expect_invalid(s, "/mesh/triangles/3", "clockwise");
  s = default_scene();
  s.features[1].nodes[2] = -1;
  expect_invalid(s, "/features/1/nodes/2", "out of range");
  s = default_scene();
  s.targets.pop_back();
  expect_invalid(s, "/targets", "one per feature");
  s = default_scene();
  s.material.set("kappa", 0);
  expect_invalid(s, "/material/kappa", "positive");
  s = default_scene();
  s.timestep = std::numeric_limits<double>::infinity();
  expect_invalid(s, "/timestep", "positive finite");
  s = default_scene();
  s.ik.max_iterations = 0;
  expect_invalid(s, "/ik/max_iterations", "positive");
  s = default_scene();
  s.ik.regularizer.weight = -1;
  expect_invalid(s, "/ik/regularizer/weight", ">= 0");
  s = default_scene();
  s.ik.regularizer.continuation_factor = 0;
  expect_invalid(s, "/ik/regularizer/continuation_factor", "between 0 and 1");
  s = default_scene();
  s.ik.fd_step = -1;
  expect_invalid(s, "/ik/fd_step", "positive");
  s = default_scene();
  s.loads.push_back({100, Eigen::Vector2d::Zero()});
  expect_invalid(s, "/loads/0/node", "out of range");
}

// ---------------------------------------------------------------------------------------------
// Defaults of the format.

TEST(ParseScene, ScalarsOverrideTheDefaults) {
  const Scene s = parse_scene(R"({"density": 2, "gravity": [1, -3], "pin_stiffness": 5e5, "timestep": 0.02,
                                  "material": {"mu": 10}})");
  EXPECT_EQ(s.density, 2.0);
  EXPECT_EQ(s.gravity, Eigen::Vector2d(1, -3));
  EXPECT_EQ(s.pin_stiffness, 5e5);
  EXPECT_EQ(s.timestep, 0.02);
  EXPECT_EQ(s.material.mu(), 10.0);
  EXPECT_EQ(s.material.kappa(), 1024.0); // missing key: the default's value
  EXPECT_EQ(s.mesh.num_nodes(), 90);
}

TEST(ParseScene, YoungsModulusToPlaneStrainLame) {
  const Scene s = parse_scene(R"({"material": {"youngs_modulus": 3000, "poisson_ratio": 0.3}})");
  EXPECT_NEAR(s.material.mu(), 3000 / 2.6, 1e-12);           // E / (2(1+ν)) = 1153.846…
  EXPECT_NEAR(s.material.kappa(), 900 / (1.3 * 0.4), 1e-12); // Eν / ((1+ν)(1−2ν)) = 1730.769…
  EXPECT_NEAR(s.material.mu(), 1153.8461538461538, 1e-9);
  EXPECT_NEAR(s.material.kappa(), 1730.7692307692307, 1e-9);
  // ν = 0.25 gives λ = μ.
  const Scene t = parse_scene(R"({"material": {"youngs_modulus": 2.5, "poisson_ratio": 0.25}})");
  EXPECT_NEAR(t.material.mu(), 1.0, 1e-15);
  EXPECT_NEAR(t.material.kappa(), 1.0, 1e-15);
}

TEST(ParseScene, OtherBarGetsTheDefaultRuleApplied) {
  const Scene s = parse_scene(R"({"mesh": {"bar": {"columns": 10, "rows": 5, "length": 2}}})");
  EXPECT_EQ(s.mesh.num_nodes(), 50);
  EXPECT_EQ(s.mesh.num_triangles(), 2 * 9 * 4);
  ASSERT_EQ(s.num_handles(), 2);
  EXPECT_EQ(s.handles[0].nodes, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(s.handles[1].nodes, (std::vector<int>{45, 46, 47, 48, 49}));
  EXPECT_EQ(s.handles[0].center, node(s.mesh.rest, 2)); // row ⌊5/2⌋ = 2
  EXPECT_EQ(s.handles[1].center, node(s.mesh.rest, 47));
  EXPECT_NEAR(s.handles[1].center.x(), 2.0, 1e-15); // length 2; height and origin default
  EXPECT_NEAR(s.handles[1].center.y(), 0.5, 1e-15);
  ASSERT_EQ(s.features.size(), 2u);
  EXPECT_EQ(s.features[0].nodes[0], 2 * 5 + 2); // column ⌊10/4⌋ = 2
  EXPECT_EQ(s.features[1].nodes[0], 7 * 5 + 2); // column ⌊30/4⌋ = 7
  EXPECT_EQ(s.targets[1], node(s.mesh.rest, 37));
  EXPECT_EQ(s.control.size(), 6);
}

TEST(ParseScene, ExplicitMeshHasNoHandlesFeaturesOrTargetsUnlessNamed) {
  json doc;
  doc["mesh"] = unit_square();
  const Scene s = parse_scene(doc.dump());
  EXPECT_EQ(s.mesh.num_nodes(), 4);
  EXPECT_EQ(s.num_handles(), 0);
  EXPECT_TRUE(s.features.empty());
  EXPECT_TRUE(s.targets.empty());
  EXPECT_EQ(s.control.size(), 0);
}

TEST(ParseScene, ExplicitHandlesGetZeroControlOfTheRightLength) {
  const Scene s = parse_scene(R"({"handles": [{"nodes": [0]}, {"nodes": [1, 2]}, {"box": [[0.9, 0], [1, 1]]}]})");
  ASSERT_EQ(s.num_handles(), 3);
  EXPECT_EQ(s.control, Eigen::VectorXd::Zero(9));
  EXPECT_EQ(s.handles[0].center, node(s.mesh.rest, 0)); // centroid of one node
  EXPECT_NEAR((s.handles[1].center - 0.5 * (node(s.mesh.rest, 1) + node(s.mesh.rest, 2))).norm(), 0, 1e-15);
  // The box [0.9, 1] holds columns 27 and 28 (x = 27/29 ≈ 0.931, 28/29 ≈ 0.966) and 29.
  EXPECT_EQ(s.handles[2].nodes, (std::vector<int>{81, 82, 83, 84, 85, 86, 87, 88, 89}));
}

TEST(ParseScene, BoxIsClosed) {
  // Column 0 lies exactly on x = 0; a box whose edge is x = 0 still selects it.
  const Scene s = parse_scene(R"({"handles": [{"box": [[0, 0.45], [0, 0.55]]}]})");
  ASSERT_EQ(s.num_handles(), 1);
  EXPECT_EQ(s.handles[0].nodes, (std::vector<int>{0, 1, 2}));
}

TEST(ParseScene, ExplicitCenterAndControl) {
  const Scene s = parse_scene(R"({"handles": [{"nodes": [0, 1], "center": [-1, 2]}], "control": [0.1, 0.2, 0.3]})");
  EXPECT_EQ(s.handles[0].center, Eigen::Vector2d(-1, 2));
  EXPECT_EQ(s.control, Eigen::Vector3d(0.1, 0.2, 0.3));
}

TEST(ParseScene, FeatureForms) {
  json doc;
  doc["mesh"] = unit_square();
  doc["features"] = json::parse(R"([{"node": 2}, {"point": [0.75, 0.25]}, {"point": [0, 0.5]},
                                     {"nodes": [0, 1, 3], "weights": [0.5, 0.25, 0.25]}])");
  const Scene s = parse_scene(doc.dump());
  ASSERT_EQ(s.features.size(), 4u);
  EXPECT_EQ(s.features[0].nodes, (std::array<int, 3>{2, 2, 2}));
  EXPECT_EQ(s.features[0].weights, Eigen::Vector3d(1, 0, 0));
  // (0.75, 0.25) lies in triangle [0, 1, 2] only.
  EXPECT_EQ(s.features[1].nodes, (std::array<int, 3>{0, 1, 2}));
  EXPECT_NEAR((s.features[1].weights - Eigen::Vector3d(0.25, 0.5, 0.25)).norm(), 0, 1e-15);
  // A point on the boundary edge 3–0 (inside the closed mesh).
  EXPECT_NEAR((s.features[2].position(s.mesh.rest) - Eigen::Vector2d(0, 0.5)).norm(), 0, 1e-15);
  EXPECT_EQ(s.features[3].nodes, (std::array<int, 3>{0, 1, 3}));
  EXPECT_EQ(s.features[3].weights, Eigen::Vector3d(0.5, 0.25, 0.25));
  // Targets default to the features' rest positions.
  ASSERT_EQ(s.targets.size(), 4u);
  for (size_t f = 0; f < 4; ++f)
    EXPECT_NEAR((s.targets[f] - s.features[f].position(s.mesh.rest)).norm(), 0, 1e-15);
}

TEST(ParseScene, PointOnTheSharedDiagonalReproducesThePoint) {
  json doc;
  doc["mesh"] = unit_square();
  doc["features"] = json::parse(R"([{"point": [0.5, 0.5]}, {"point": [1, 1]}])");
  const Scene s = parse_scene(doc.dump());
  for (size_t f = 0; f < 2; ++f) {
    EXPECT_GE(s.features[f].weights.minCoeff(), -1e-12);
    EXPECT_NEAR(s.features[f].weights.sum(), 1.0, 1e-15);
  }
  EXPECT_NEAR((s.features[0].position(s.mesh.rest) - Eigen::Vector2d(0.5, 0.5)).norm(), 0, 1e-15);
  EXPECT_NEAR((s.features[1].position(s.mesh.rest) - Eigen::Vector2d(1, 1)).norm(), 0, 1e-15);
}

TEST(ParseScene, IkSettings) {
  const Scene s = parse_scene(R"({"ik": {"method": "lbfgs", "gradient": "fd-pieces",
                                         "regularizer": {"kind": "elastic", "weight": 0.5, "continuation": false,
                                                         "continuation_factor": 0.25, "continuation_stages": 0},
                                         "max_iterations": 7, "tolerance": 1e-6, "fd_step": 1e-4}})");
  EXPECT_EQ(s.ik.method, IkMethod::lbfgs);
  EXPECT_EQ(s.ik.gradient, GradientPath::fd_pieces);
  EXPECT_EQ(s.ik.regularizer.kind, RegularizerKind::elastic);
  EXPECT_EQ(s.ik.regularizer.weight, 0.5);
  EXPECT_FALSE(s.ik.regularizer.continuation);
  EXPECT_EQ(s.ik.regularizer.continuation_factor, 0.25);
  EXPECT_EQ(s.ik.regularizer.continuation_stages, 0);
  EXPECT_EQ(s.ik.fd_step, 1e-4);
  EXPECT_EQ(s.ik.max_iterations, 7);
  EXPECT_EQ(s.ik.tolerance, 1e-6);
  // Missing ik keys keep the defaults.
  const Scene t = parse_scene(R"({"ik": {"gradient": "analytic"}})");
  EXPECT_EQ(t.ik.method, IkMethod::gauss_newton);
  EXPECT_EQ(t.ik.gradient, GradientPath::analytic);
  EXPECT_EQ(t.ik.max_iterations, IkSettings{}.max_iterations);
  EXPECT_EQ(t.ik.regularizer.kind, IkSettings{}.regularizer.kind);
}

TEST(ParseScene, IntegralFloatsAreAcceptedAsIndicesAndNameIsIgnored) {
  const Scene s = parse_scene(R"({"name": "x", "description": "y", "features": [{"node": 22.0}, {"node": 67}]})");
  EXPECT_EQ(s.features[0].nodes[0], 22);
}

TEST(IkNames, RoundTripAndRejectUnknown) {
  for (IkMethod m : {IkMethod::gauss_newton, IkMethod::gradient_descent, IkMethod::lbfgs}) {
    IkMethod back{};
    ASSERT_TRUE(from_string(to_string(m), back)) << to_string(m);
    EXPECT_EQ(back, m);
  }
  EXPECT_STREQ(to_string(IkMethod::gauss_newton), "gauss-newton");
  EXPECT_STREQ(to_string(IkMethod::gradient_descent), "gradient-descent");
  EXPECT_STREQ(to_string(IkMethod::lbfgs), "lbfgs");
  const std::pair<GradientPath, const char*> paths[] = {
      {GradientPath::fd_objective, "fd-objective"},   {GradientPath::fd_pieces, "fd-pieces"},
      {GradientPath::analytic_dOdx, "analytic-dOdx"}, {GradientPath::solve_dxdu, "solve-dxdu"},
      {GradientPath::analytic, "analytic"},           {GradientPath::adjoint, "adjoint"}};
  for (const auto& [p, name] : paths) {
    EXPECT_STREQ(to_string(p), name);
    GradientPath back{};
    ASSERT_TRUE(from_string(name, back));
    EXPECT_EQ(back, p);
  }
  IkMethod m = IkMethod::lbfgs;
  EXPECT_FALSE(from_string("newton", m));
  EXPECT_EQ(m, IkMethod::lbfgs); // untouched on failure
  GradientPath p = GradientPath::analytic;
  EXPECT_FALSE(from_string("Adjoint", p));
  for (RegularizerKind k : {RegularizerKind::rigidity, RegularizerKind::elastic}) {
    RegularizerKind back{};
    ASSERT_TRUE(from_string(to_string(k), back)) << to_string(k);
    EXPECT_EQ(back, k);
  }
  EXPECT_STREQ(to_string(RegularizerKind::rigidity), "rigidity");
  EXPECT_STREQ(to_string(RegularizerKind::elastic), "elastic");
  RegularizerKind k = RegularizerKind::elastic;
  EXPECT_FALSE(from_string("smooth", k));
}

// ---------------------------------------------------------------------------------------------
// The example scenes.

TEST(ExampleScenes, DefaultJsonEqualsTheBuiltInDefault) {
  expect_same_scene(load_scene(scene_file("default.json")), default_scene());
}

TEST(ExampleScenes, VerticalTargets) {
  const Scene s = load_scene(scene_file("vertical-targets.json"));
  Scene expected = default_scene();
  expected.targets = {Eigen::Vector2d(0.5, 0.75), Eigen::Vector2d(0.5, 0.25)};
  expect_same_scene(s, expected);
}

TEST(ExampleScenes, ThreeHandles) {
  const Scene s = load_scene(scene_file("three-handles.json"));
  EXPECT_EQ(s.mesh.num_nodes(), 33);
  EXPECT_EQ(s.mesh.num_triangles(), 40);
  ASSERT_EQ(s.num_handles(), 3);
  EXPECT_EQ(s.handles[0].nodes, (std::vector<int>{6, 13, 20}));  // right end, x = 0.8
  EXPECT_EQ(s.handles[1].nodes, (std::vector<int>{30, 31, 32})); // top end, y = 0.8
  EXPECT_EQ(s.handles[2].nodes, (std::vector<int>{0, 1, 7}));
  EXPECT_NEAR((s.handles[0].center - Eigen::Vector2d(0.8, 0.3)).norm(), 0, 1e-15);
  EXPECT_NEAR((s.handles[1].center - Eigen::Vector2d(0.3, 0.8)).norm(), 0, 1e-15);
  EXPECT_EQ(s.handles[2].center, Eigen::Vector2d(0.2, 0.2));
  ASSERT_EQ(s.features.size(), 3u);
  EXPECT_NEAR((s.features[0].position(s.mesh.rest) - Eigen::Vector2d(0.66, 0.33)).norm(), 0, 1e-15);
  EXPECT_NEAR((s.features[1].position(s.mesh.rest) - Eigen::Vector2d(0.33, 0.66)).norm(), 0, 1e-15);
  EXPECT_EQ(s.features[2].nodes, (std::array<int, 3>{16, 16, 16}));
  EXPECT_EQ(s.targets.size(), 3u);
  EXPECT_EQ(s.control.size(), 9);
  EXPECT_NEAR(s.material.mu(), 3000 / 2.6, 1e-12);
  EXPECT_EQ(s.ik.method, IkMethod::lbfgs);
}

TEST(ExampleScenes, TipLoad) {
  const Scene s = load_scene(scene_file("tip-load.json"));
  EXPECT_EQ(s.mesh.num_nodes(), 60);
  ASSERT_EQ(s.num_handles(), 1);
  EXPECT_EQ(s.handles[0].nodes, (std::vector<int>{0, 1, 2}));
  EXPECT_NEAR((s.handles[0].center - Eigen::Vector2d(0, 0.5)).norm(), 0, 1e-15);
  ASSERT_EQ(s.loads.size(), 1u);
  EXPECT_EQ(s.loads[0].node, 58);
  EXPECT_NEAR((node(s.mesh.rest, 58) - Eigen::Vector2d(1, 0.5)).norm(), 0, 1e-15); // the right tip
  EXPECT_EQ(s.loads[0].force, Eigen::Vector2d(0, -0.2));
  ASSERT_EQ(s.features.size(), 1u);
  EXPECT_EQ(s.features[0].nodes[0], 58);
  EXPECT_EQ(s.targets[0], node(s.mesh.rest, 58));
  EXPECT_EQ(s.control.size(), 3);
}

TEST(ExampleScenes, EveryFileInScenesParses) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes"))
    if (entry.path().extension() == ".json") {
      SCOPED_TRACE(entry.path().string());
      EXPECT_NO_THROW(load_scene(entry.path().string()));
      ++count;
    }
  EXPECT_GE(count, 4);
}

// ---------------------------------------------------------------------------------------------
// Round trip.

TEST(RoundTrip, DefaultScene) {
  const Scene s = default_scene();
  expect_same_scene(parse_scene(scene_to_json(s)), s);
}

TEST(RoundTrip, ThreeHandlesAndTipLoad) {
  for (const char* name : {"three-handles.json", "tip-load.json"}) {
    SCOPED_TRACE(name);
    const Scene s = load_scene(scene_file(name));
    const std::string text = scene_to_json(s);
    expect_same_scene(parse_scene(text), s);
    // Writing is a fixed point: the second dump is the first.
    EXPECT_EQ(scene_to_json(parse_scene(text)), text);
  }
}

TEST(RoundTrip, NonDefaultSettingsAndControl) {
  Scene s = load_scene(scene_file("three-handles.json"));
  s.control << 0.1, -0.2, 1e-17, 3, 4, 5, 0.7, -0.123456789012345678, 1e300;
  s.ik.gradient = GradientPath::solve_dxdu;
  s.ik.regularizer = {RegularizerKind::elastic, 0.3, false, 0.5, 7};
  s.ik.fd_step = 1e-5;
  s.gravity = Eigen::Vector2d(0.1, 1.0 / 3.0);
  expect_same_scene(parse_scene(scene_to_json(s)), s);
}

TEST(ParseScene, PinMode) {
  EXPECT_EQ(parse_scene("{}").pin_mode, PinMode::penalty);
  Scene s = parse_scene(R"({"pin_mode": "exact"})");
  EXPECT_EQ(s.pin_mode, PinMode::exact);
  expect_same_scene(parse_scene(scene_to_json(s)), s);
  EXPECT_EQ(build_model(s).pin_mode, PinMode::exact);
  expect_error(R"({"pin_mode": "hard"})", "/pin_mode", {"unknown pin mode 'hard'", "penalty, exact"});
  expect_error(R"({"pin_mode": 1})", "/pin_mode", {"expected a string"});
  // Exact pins: a node on two handles has two places to be. Penalty pins just add the springs.
  const std::string shared = R"("handles": [{"nodes": [0, 1]}, {"nodes": [1, 2]}])";
  EXPECT_NO_THROW(parse_scene("{" + shared + "}"));
  expect_error(R"({"pin_mode": "exact", )" + shared + "}", "/handles/1/nodes/0",
               {"node 1 is also on handle 0", "one handle only"});
}

// ---------------------------------------------------------------------------------------------
// Rejected input: each at its JSON pointer, with a message naming the problem.

TEST(ParseErrors, MalformedJson) {
  expect_error(R"({"density": })", "", {"malformed JSON", "byte 13", "syntax error"});
  expect_error("", "", {"malformed JSON", "end of input"});
  expect_error(R"({"density": 1} trailing)", "", {"malformed JSON"});
}

TEST(ParseErrors, NotAnObject) { expect_error("[1, 2]", "", {"expected an object, got array"}); }

TEST(ParseErrors, UnknownKeysAtAnyLevel) {
  expect_error(R"({"desnity": 2})", "/desnity", {"unknown key 'desnity'", "did you mean 'density'?"});
  expect_error(R"({"zzzzzzzz": 2})", "/zzzzzzzz", {"unknown key 'zzzzzzzz'", "expected one of:", "pin_stiffness"});
  expect_error(R"({"material": {"mu": 1, "kapa": 2}})", "/material/kapa", {"unknown key 'kapa'", "'kappa'"});
  expect_error(R"({"mesh": {"bar": {"colums": 4}}})", "/mesh/bar/colums", {"'columns'"});
  expect_error(R"({"handles": [{"nodes": [0]}, {"nodes": [1], "centre": [0, 0]}]})", "/handles/1/centre",
               {"unknown key 'centre'", "did you mean 'center'?"});
  expect_error(R"({"loads": [{"node": 1, "force": [0, 0], "torque": 1}]})", "/loads/0/torque", {"unknown key"});
  expect_error(R"({"features": [{"node": 1, "weight": 1}]})", "/features/0/weight", {"unknown key 'weight'"});
  expect_error(R"({"ik": {"regularizer": {"wieght": 1}}})", "/ik/regularizer/wieght", {"did you mean 'weight'?"});
  expect_error(R"({"ik": {"max_iter": 1}})", "/ik/max_iter", {"unknown key 'max_iter'"});
  // Keys are escaped as in a JSON pointer.
  expect_error(R"({"a/b": 1})", "/a~1b", {"unknown key 'a/b'"});
}

TEST(ParseErrors, DuplicateKeys) {
  expect_error(R"({"density": 1, "density": 2})", "/density", {"duplicate key 'density'"});
  expect_error(R"({"handles": [{"nodes": [0]}, {"nodes": [1], "nodes": [2]}]})", "/handles/1/nodes",
               {"duplicate key 'nodes'"});
  expect_error(R"({"targets": [[0, 0], [1, 1]], "ik": {"tolerance": 1, "tolerance": 2}})", "/ik/tolerance",
               {"duplicate key"});
}

TEST(ParseErrors, WrongTypes) {
  expect_error(R"({"density": "1"})", "/density", {"expected a number, got string"});
  expect_error(R"({"density": null})", "/density", {"expected a number, got null"});
  expect_error(R"({"gravity": [0]})", "/gravity", {"array of 2 numbers", "got an array of 1"});
  expect_error(R"({"gravity": [0, true]})", "/gravity/1", {"expected a number, got boolean"});
  expect_error(R"({"gravity": {"x": 0}})", "/gravity", {"got object"});
  expect_error(R"({"material": 5})", "/material", {"expected an object, got number"});
  expect_error(R"({"handles": {"nodes": [0]}})", "/handles", {"expected an array, got object"});
  expect_error(R"({"ik": {"method": 3}})", "/ik/method", {"expected a string, got number"});
  expect_error(R"({"name": 3})", "/name", {"expected a string"});
  expect_error(R"({"control": [0, 0, 0, 0, 0, "0"]})", "/control/5", {"expected a number, got string"});
}

TEST(ParseErrors, NonFiniteNumbers) {
  // nlohmann refuses such literals itself; the error is still placed.
  expect_error(R"({"density": 1e400})", "/density", {"not finite", "1e400"});
  expect_error(R"({"gravity": [0, -1e999]})", "/gravity/1", {"not finite", "-1e999"});
  expect_error(R"({"targets": [[0, 0], [1e400, 0]]})", "/targets/1/0", {"not finite"});
  expect_error(R"({"control": [0, 0, 0, 0, 0, 1e309]})", "/control/5", {"not finite"});
  expect_error(R"({"loads": [{"node": 3, "force": [1e400, 0]}]})", "/loads/0/force/0", {"not finite"});
}

TEST(ParseErrors, NodeIndices) {
  expect_error(R"({"handles": [{"nodes": [0, 1.5]}]})", "/handles/0/nodes/1", {"expected an integer, got 1.5"});
  expect_error(R"({"handles": [{"nodes": [0, 1, 90]}]})", "/handles/0/nodes/2", {"node index 90 out of range [0, 90)"});
  expect_error(R"({"handles": [{"nodes": ["0"]}]})", "/handles/0/nodes/0", {"expected an integer, got string"});
  expect_error(R"({"loads": [{"node": -1, "force": [0, 0]}]})", "/loads/0/node", {"out of range"});
  expect_error(R"({"features": [{"node": 12345678901}]})", "/features/0/node", {"out of range"});
  expect_error(R"({"features": [{"node": 1e20}]})", "/features/0/node", {"out of range"});
  expect_error(R"({"loads": [{"force": [0, 0]}]})", "/loads/0/node", {"missing"});
  expect_error(R"({"handles": [{"nodes": [0, 3, 0]}]})", "/handles/0/nodes/2", {"node 0 is listed twice"});
}

TEST(ParseErrors, Mesh) {
  expect_error(R"({"mesh": {}})", "/mesh", {"expected 'bar', 'vertices' and 'triangles', 'file' or 'outline'"});
  expect_error(R"({"mesh": {"bar": {}, "vertices": []}})", "/mesh", {"not several"});
  expect_error(R"({"mesh": {"vertices": [[0, 0]]}})", "/mesh/triangles", {"missing"});
  expect_error(R"({"mesh": {"bar": {"columns": 1}}})", "/mesh/bar/columns", {"at least 2", "got 1"});
  expect_error(R"({"mesh": {"bar": {"rows": 2.5}}})", "/mesh/bar/rows", {"expected an integer"});
  expect_error(R"({"mesh": {"bar": {"length": 0}}})", "/mesh/bar/length", {"must be positive"});
  expect_error(R"({"mesh": {"bar": {"columns": 100000, "rows": 100000}}})", "/mesh/bar/columns", {"too many nodes", "10000000000 nodes"});
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [0, 1]], "triangles": []}})", "/mesh/triangles",
               {"at least one triangle"});
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "triangles": [[0, 1, 2], [0, 2, 4]]}})",
               "/mesh/triangles/1/2", {"node index 4 out of range [0, 4)"});
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "triangles": [[0, 1, 2], [0, 2]]}})",
               "/mesh/triangles/1", {"array of 3 node indices", "got an array of 2"});
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0, 2]], "triangles": []}})", "/mesh/vertices/1",
               {"array of 2 numbers"});
  // Triangle 1 listed clockwise.
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "triangles": [[0, 1, 2], [0, 3, 2]]}})",
               "/mesh/triangles/1", {"clockwise", "counter-clockwise"});
  // Collinear nodes.
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [2, 0], [0, 1]], "triangles": [[0, 1, 2], [0, 1, 3]]}})",
               "/mesh/triangles/0", {"degenerate"});
  // A repeated node is degenerate too.
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [0, 1]], "triangles": [[0, 1, 1], [0, 1, 2]]}})",
               "/mesh/triangles/0", {"degenerate"});
  // Nearly collinear relative to the mesh size (area 1e-17 of a unit mesh).
  expect_error(R"({"mesh": {"vertices": [[0, 0], [1, 0], [0.5, 2e-17], [0, 1]], "triangles": [[0, 1, 2], [0, 1, 3]]}})",
               "/mesh/triangles/0", {"degenerate"});
  // Node 4 is in no triangle.
  expect_error(
      R"({"mesh": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1], [5, 5]], "triangles": [[0, 1, 2], [0, 2, 3]]}})",
      "/mesh/vertices/4", {"node 4 belongs to no triangle"});
}

TEST(ParseErrors, SmallButWellShapedMeshIsFine) {
  // The degeneracy threshold is relative: a 1e-6-sized mesh is not degenerate.
  EXPECT_NO_THROW(parse_scene(R"({"mesh": {"vertices": [[0, 0], [1e-6, 0], [0, 1e-6]], "triangles": [[0, 1, 2]]}})"));
}

TEST(ParseErrors, PositiveParameters) {
  expect_error(R"({"material": {"mu": 0}})", "/material/mu", {"must be positive, got 0"});
  expect_error(R"({"material": {"kappa": -1}})", "/material/kappa", {"must be positive"});
  expect_error(R"({"density": 0})", "/density", {"must be positive"});
  expect_error(R"({"pin_stiffness": -5})", "/pin_stiffness", {"must be positive"});
  expect_error(R"({"timestep": 0})", "/timestep", {"must be positive"});
}

TEST(ParseErrors, Material) {
  expect_error(R"({"material": {"mu": 1, "poisson_ratio": 0.3}})", "/material", {"not a mix"});
  expect_error(R"({"material": {"youngs_modulus": 100}})", "/material/poisson_ratio", {"missing"});
  expect_error(R"({"material": {"poisson_ratio": 0.3}})", "/material/youngs_modulus", {"missing"});
  expect_error(R"({"material": {"youngs_modulus": -1, "poisson_ratio": 0.3}})", "/material/youngs_modulus",
               {"must be positive"});
  expect_error(R"({"material": {"youngs_modulus": 1, "poisson_ratio": 0.5}})", "/material/poisson_ratio",
               {"between 0 and 0.5", "got 0.5"});
  expect_error(R"({"material": {"youngs_modulus": 1, "poisson_ratio": 0}})", "/material/poisson_ratio",
               {"between 0 and 0.5"});
  expect_error(R"({"material": {"youngs_modulus": 1, "poisson_ratio": -0.2}})", "/material/poisson_ratio",
               {"between 0 and 0.5"});
}

TEST(ParseErrors, Handles) {
  expect_error(R"({"handles": [{"nodes": [0]}, {"nodes": []}]})", "/handles/1/nodes", {"handle has no nodes"});
  expect_error(R"({"handles": [{"nodes": [0]}, {"box": [[5, 5], [6, 6]]}]})", "/handles/1/box",
               {"box selects no node"});
  expect_error(R"({"handles": [{"box": [[1, 1], [0, 0]]}]})", "/handles/0/box", {"exceeds max corner"});
  expect_error(R"({"handles": [{"box": [0, 0, 1, 1]}]})", "/handles/0/box", {"[[xmin, ymin], [xmax, ymax]]"});
  expect_error(R"({"handles": [{"nodes": [0], "box": [[0, 0], [1, 1]]}]})", "/handles/0",
               {"exactly one of 'nodes', 'box', 'group', 'circle', 'polygon' or 'boundary'"});
  expect_error(R"({"handles": [{"center": [0, 0]}]})", "/handles/0", {"exactly one of 'nodes', 'box', 'group', 'circle', 'polygon' or 'boundary'"});
  expect_error(R"({"handles": [{"nodes": [0], "center": [0]}]})", "/handles/0/center", {"array of 2 numbers"});
}

TEST(ParseErrors, Features) {
  expect_error(R"({"features": [{"node": 0}, {"point": [2, 0.5]}]})", "/features/1/point",
               {"point (2, 0.5) lies outside the mesh"});
  expect_error(R"({"features": [{"point": [0.5, 0.7]}]})", "/features/0/point", {"lies outside the mesh"});
  expect_error(R"({"features": [{}]})", "/features/0", {"exactly one of 'node', 'point', 'nodes' with 'weights', or a selection of one node"});
  expect_error(R"({"features": [{"node": 0, "point": [0.5, 0.5]}]})", "/features/0", {"exactly one of"});
  expect_error(R"({"features": [{"nodes": [0, 1, 3], "weights": [0.5, 0.5, 0.5]}]})", "/features/0/weights",
               {"weights must sum to 1, got 1.5"});
  expect_error(R"({"features": [{"nodes": [0, 1, 3]}]})", "/features/0/weights", {"missing"});
  expect_error(R"({"features": [{"weights": [1, 0, 0]}]})", "/features/0/nodes", {"missing"});
  expect_error(R"({"features": [{"nodes": [0, 1], "weights": [1, 0, 0]}]})", "/features/0/nodes",
               {"array of 3 node indices"});
  expect_error(R"({"features": [{"nodes": [0, 1, 90], "weights": [1, 0, 0]}]})", "/features/0/nodes/2",
               {"out of range"});
  expect_error(R"({"features": [{"nodes": [0, 1, 2], "weights": [1, 0, 1e400]}]})", "/features/0/weights/2",
               {"not finite"});
}

TEST(ParseErrors, ControlAndTargets) {
  expect_error(R"({"control": [0, 0, 0]})", "/control", {"expected 6 numbers", "2 handles", "got 3"});
  expect_error(R"({"handles": [{"nodes": [0]}], "control": []})", "/control", {"expected 3 numbers", "got 0"});
  expect_error(R"({"targets": [[0, 0]]})", "/targets", {"expected 2 targets (one per feature), got 1"});
  expect_error(R"({"features": [{"node": 3}], "targets": [[0, 0], [1, 1]]})", "/targets", {"expected 1 targets"});
  expect_error(R"({"features": [], "targets": [[0, 0]]})", "/targets", {"expected 0 targets"});
  expect_error(R"({"targets": [[0, 0], [1]]})", "/targets/1", {"array of 2 numbers"});
}

TEST(ParseErrors, Ik) {
  expect_error(R"({"ik": {"method": "newton"}})", "/ik/method",
               {"unknown method 'newton'", "gauss-newton, gradient-descent, lbfgs"});
  expect_error(R"({"ik": {"gradient": "exact"}})", "/ik/gradient",
               {"unknown gradient 'exact'", "fd-objective, fd-pieces, analytic-dOdx, solve-dxdu, analytic, adjoint"});
  expect_error(R"({"ik": {"max_iterations": 0}})", "/ik/max_iterations", {"must be positive"});
  expect_error(R"({"ik": {"max_iterations": 2.5}})", "/ik/max_iterations", {"expected an integer"});
  expect_error(R"({"ik": {"tolerance": 0}})", "/ik/tolerance", {"must be positive"});
  expect_error(R"({"ik": {"regularizer": {"weight": -1}}})", "/ik/regularizer/weight", {"must be >= 0"});
  expect_error(R"({"ik": {"regularizer": 1}})", "/ik/regularizer", {"expected an object"});
  expect_error(R"({"ik": {"regularizer": {"kind": "smooth"}}})", "/ik/regularizer/kind",
               {"unknown regularizer kind 'smooth'", "rigidity, elastic"});
  expect_error(R"({"ik": {"regularizer": {"continuation": 1}}})", "/ik/regularizer/continuation",
               {"expected a boolean, got number"});
  expect_error(R"({"ik": {"regularizer": {"continuation_factor": 1}}})", "/ik/regularizer/continuation_factor",
               {"strictly between 0 and 1"});
  expect_error(R"({"ik": {"regularizer": {"continuation_stages": -1}}})", "/ik/regularizer/continuation_stages",
               {"must be >= 0"});
  expect_error(R"({"ik": {"fd_step": 0}})", "/ik/fd_step", {"must be positive"});
}

// ---------------------------------------------------------------------------------------------
// Files.

TEST(LoadScene, MissingFile) {
  const std::string path = scene_file("no-such-scene.json");
  try {
    load_scene(path);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, path);
    EXPECT_EQ(std::string(e.what()), path + ": cannot read file: no such file");
  }
  const std::string directory = std::string(SOFTMANIP_SOURCE_DIR) + "/scenes";
  try {
    load_scene(directory);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), directory + ": cannot read file: it is a directory");
  }
  // Every input file fails with the same words.
  try {
    read_text_file(path);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot read file: no such file");
  }
}

TEST(Names, ClosestNameSuggestsLikelyMisspellingsOnly) {
  EXPECT_EQ(edit_distance("desnity", "density"), 1u);
  EXPECT_EQ(edit_distance("statcs", "statics"), 1u);
  const std::vector<std::string> commands = {"statics", "simulate", "check-derivatives", "render", "ik",
                                             "check-gradient"};
  EXPECT_EQ(closest_name("statcs", commands), "statics");
  EXPECT_EQ(closest_name("simulte", commands), "simulate");
  EXPECT_EQ(closest_name("rendr", commands), "render");
  EXPECT_EQ(closest_name("check-gradients", commands), "check-gradient");
  EXPECT_EQ(closest_name("frobnicate", commands), "");
  EXPECT_EQ(closest_name("k", commands), "") << "one letter is no basis for a guess";
}

// ---------------------------------------------------------------------------------------------
// Is the body held? (check_statics_held)

namespace {

/// Expects check_statics_held to throw at /handles with all of `needles` in the message.
void expect_not_held(const Scene& s, std::initializer_list<std::string> needles) {
  try {
    check_statics_held(s);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/handles");
    const std::string what = e.what();
    for (const std::string& needle : needles)
      EXPECT_NE(what.find(needle), std::string::npos) << "'" << needle << "' not in: " << what;
  }
}

} // namespace

TEST(StaticsHeld, ABodyWithoutHandlesIsNotHeld) {
  const std::string problem = "the body is not held: add a handle (or pins) so statics has a solution";
  EXPECT_NO_THROW(check_statics_held(default_scene()));
  Scene s = parse_scene(R"({"mesh": {"vertices": [[0,0],[1,0],[1,1],[0,1]], "triangles": [[0,1,2],[0,2,3]]}})");
  ASSERT_TRUE(s.handles.empty());
  expect_not_held(s, {problem});
  // Without gravity too: the equilibrium is then only determined up to a rigid motion.
  s.gravity.setZero();
  expect_not_held(s, {problem});
  // One pinned node holds it (the rotation about it is settled by gravity, like a pendulum's).
  s.handles.push_back(Handle{{0}, node(s.mesh.rest, 0)});
  EXPECT_NO_THROW(check_statics_held(s));
}

TEST(StaticsHeld, CablesPullOnlyUnderTensionAndHoldNothing) {
  Scene s = default_scene();
  s.handles.clear();
  Cable c;
  Feature a, b;
  a.nodes = {40, 40, 40};
  b.nodes = {46, 46, 46};
  c.points = {a, b};
  c.has_pull = true;
  c.pull = Eigen::Vector2d(0.5, 1.0);
  s.actuators.push_back(c);
  s.control = Eigen::VectorXd::Constant(1, 5.0);
  validate_scene(s);
  expect_not_held(s, {"the body is not held", "only under tension"});
  s.actuators[0].as<Cable>().has_pull = false;
  expect_not_held(s, {"the body is not held", "act within the body"});
}

TEST(StaticsHeld, EveryPartOfTheMeshNeedsAHandle) {
  // Two separate squares; a handle on the first only.
  Scene s = parse_scene(R"({"mesh": {"vertices": [[0,0],[1,0],[1,1],[0,1],[2,0],[3,0],[3,1],[2,1]],
                                     "triangles": [[0,1,2],[0,2,3],[4,5,6],[4,6,7]]},
                            "handles": [{"nodes": [0, 1]}]})");
  expect_not_held(s, {"the body is not held", "connected to node 4 (4 of 8 nodes)", "add a handle (or pins)"});
  s.handles.push_back(Handle{{6}, node(s.mesh.rest, 6)});
  s.control = Eigen::VectorXd::Zero(make_control_layout(s).size());
  EXPECT_NO_THROW(check_statics_held(s));
}

TEST(StaticsHeld, TheSceneFilesAreHeld) {
  for (const char* name : {"default.json", "tip-load.json", "three-handles.json", "cable-finger.json",
                           "pneumatic-actuator.json", "cable-cavity.json", "ring.json"})
    EXPECT_NO_THROW(check_statics_held(load_scene(scene_file(name)))) << name;
}

// ---------------------------------------------------------------------------------------------
// Keyframed controls (parse_control_keyframes, interpolate_keyframes)

namespace {

void expect_keyframe_error(const std::string& text, const std::string& path, const std::string& needle) {
  SCOPED_TRACE(text);
  const ControlLayout layout = make_control_layout(default_scene());
  try {
    parse_control_keyframes(text, layout, "keys.json");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, path) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

} // namespace

TEST(Keyframes, ParseAndInterpolateLinearly) {
  const ControlLayout layout = make_control_layout(default_scene());
  const auto keys = parse_control_keyframes(R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]},
                                               {"time": 1, "control": [0.2, 0, 0, 0, 0, 1]},
                                               {"control": [0.2, 0, 0, 0.4, 0, 1], "time": 3}])",
                                            layout, "keys.json");
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[2].time, 3.0);
  const Eigen::VectorXd mid = interpolate_keyframes(keys, 0.25);
  EXPECT_NEAR(mid[0], 0.05, 1e-15);
  EXPECT_NEAR(mid[5], 0.25, 1e-15);
  EXPECT_NEAR(interpolate_keyframes(keys, 2.0)[3], 0.2, 1e-15);
  EXPECT_EQ(interpolate_keyframes(keys, -1.0), keys[0].control) << "held before the first keyframe";
  EXPECT_EQ(interpolate_keyframes(keys, 10.0), keys[2].control) << "held after the last";
  EXPECT_EQ(interpolate_keyframes(keys, 1.0), keys[1].control);
  // The example file, for the default scene.
  const std::string example = std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/keyframes/turn.json";
  EXPECT_EQ(parse_control_keyframes(read_text_file(example), layout, example).size(), 3u);
}

TEST(Keyframes, ErrorsNameTheFileAndTheJsonPath) {
  const std::string zero = "[0, 0, 0, 0, 0, 0]";
  expect_keyframe_error("[{\"time\": 0,", "keys.json", "malformed JSON");
  expect_keyframe_error(R"({"time": 0})", "keys.json", "expected an array of keyframes");
  expect_keyframe_error("[]", "keys.json", "at least one keyframe");
  expect_keyframe_error("[{\"time\": 1, \"control\": " + zero + "}, {\"time\": 0.5, \"control\": " + zero + "}]",
                        "keys.json#/1/time", "times must increase: 0.5 follows 1");
  expect_keyframe_error("[{\"time\": 1, \"control\": " + zero + "}, {\"time\": 1, \"control\": " + zero + "}]",
                        "keys.json#/1/time", "times must increase");
  expect_keyframe_error(R"([{"time": 0, "control": [0, 0, 0]}])", "keys.json#/0/control",
                        "expected 6 values (u = [handle 0 x, handle 0 y, handle 1 x, handle 1 y, handle 0 angle, "
                        "handle 1 angle]), got 3");
  expect_keyframe_error(R"([{"time": 0, "control": [0, 0, "a", 0, 0, 0]}])", "keys.json#/0/control/2",
                        "expected a number");
  expect_keyframe_error(R"([{"time": "0", "control": [0, 0, 0, 0, 0, 0]}])", "keys.json#/0/time", "expected a number");
  expect_keyframe_error(R"([{"time": 0}])", "keys.json#/0", "missing key \"control\"");
  expect_keyframe_error(R"([{"tme": 0, "control": [0, 0, 0, 0, 0, 0]}])", "keys.json#/0/tme", "did you mean 'time'?");
  expect_keyframe_error(R"([3])", "keys.json#/0", "expected a keyframe");
  // Bounds: a cable's tension in [0, 5].
  Scene s = parse_scene(R"({"cables": [{"points": [{"node": 40}, {"node": 46}], "tension_range": [0, 5]}]})");
  try {
    parse_control_keyframes(R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0, 7]}])", make_control_layout(s), "k.json");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "k.json#/0/control/6");
    EXPECT_NE(std::string(e.what()).find("cable 0 tension = 7 lies outside its range [0, 5]"), std::string::npos)
        << e.what();
  }
}

TEST(LoadScene, MalformedFileIsReportedAtTheFileName) {
  const std::string path = (std::filesystem::temp_directory_path() / "softmanip-test-malformed.json").string();
  std::ofstream(path) << "{\"density\": 1,}";
  try {
    load_scene(path);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, path);
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos) << e.what();
  }
  // Other errors keep their JSON pointer (the caller knows the file).
  std::ofstream(path) << "{\"density\": -1}";
  try {
    load_scene(path);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/density");
  }
  std::remove(path.c_str());
}

TEST(ParseScene, ElasticRegularizerNeedsAnOptimizerForGeneralObjectives) {
  try {
    parse_scene(R"({"ik": {"method": "gauss-newton", "regularizer": {"kind": "elastic", "weight": 1}}})");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/ik/regularizer/kind");
    EXPECT_NE(std::string(e.what()).find("lbfgs"), std::string::npos) << e.what();
  }
  // Disabled (weight 0) it is harmless, and L-BFGS takes it.
  EXPECT_NO_THROW(parse_scene(R"({"ik": {"regularizer": {"kind": "elastic"}}})"));
  EXPECT_NO_THROW(parse_scene(R"({"ik": {"method": "lbfgs", "regularizer": {"kind": "elastic", "weight": 1}}})"));
}
