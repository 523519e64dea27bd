// Numbers that are finite one by one but not together (check_scene_scales), and the memory
// estimate of a mesh (estimate_memory): each problem is reported at the key that was written.

#include "softmanip/solve/linear_solver.hpp"
#include "softmanip/core/memory_estimate.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

using namespace softmanip;

/// The JSON path of the InputError that parsing `text` throws ("" if it parses), and its message.
std::string error_path(const std::string& text, std::string* message = nullptr) {
  try {
    parse_scene(text);
  } catch (const InputError& e) {
    if (message) *message = e.what();
    return e.path;
  }
  return "";
}

TEST(SceneScales, TimestepWhoseSquareUnderflowsIsReportedAtTimestep) {
  std::string message;
  EXPECT_EQ(error_path(R"({"timestep": 5e-324})", &message), "/timestep");
  EXPECT_NE(message.find("underflows"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"({"timestep": 1e-60})"), ""); // tiny but representable: ρAD²/h² ≈ 1e119
  EXPECT_EQ(error_path(R"({"timestep": 1e-100})"), "/timestep"); // h² is a double, but ρAD²/h² ≈ 1e199 is not
  const Scene s = default_scene();
  EXPECT_THROW(check_timestep_scales(s, 1e-160, "--timestep"), InputError);
  EXPECT_NO_THROW(check_timestep_scales(s, 1e-3, "--timestep"));
}

TEST(SceneScales, HugeBarIsReportedAtItsLengthNotAsAnInvertedTriangle) {
  std::string message;
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"length": 1e150, "height": 1e149}}})", &message), "/mesh/bar/length");
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"length": 1e150}}})", &message), "/mesh/bar/length");
  EXPECT_NE(message.find("not resolved"), std::string::npos) << message;
  // Energies out of range although the geometry is representable.
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"length": 1e100, "height": 1e99}}})", &message), "/mesh/bar/length");
  EXPECT_NE(message.find("elastic energy"), std::string::npos) << message;
  // A large but sane bar parses.
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"length": 1e40, "height": 1e39}}, "material": {"mu": 1e-30, "kappa": 1e-30}, "timestep": 1e30})"),
            "");
}

TEST(SceneScales, FarOriginIsReportedAtTheOriginNotAtATriangle) {
  std::string message;
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"origin": [1e17, 0]}}})", &message), "/mesh/bar/origin");
  EXPECT_NE(message.find("spacing of doubles"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"origin": [1e5, 0]}}})"), ""); // resolved: ulp(1e5) = 1.5e-11
  // An explicit mesh far from the origin names its vertices.
  EXPECT_EQ(error_path(R"({"mesh": {"vertices": [[1e17, 0], [1e17, 0], [1e17, 1]], "triangles": [[0, 1, 2]]}})"),
            "/mesh/triangles/0"); // coincident nodes: degenerate, at the triangle
  EXPECT_EQ(error_path(R"({"mesh": {"vertices": [[1e17, 0], [1.0000000001e17, 0], [1e17, 64]], "triangles": [[0, 1, 2]]}})"),
            "/mesh/vertices");
}

TEST(SceneScales, OverflowingModuliAreReportedAtTheKeyWritten) {
  std::string message;
  EXPECT_EQ(error_path(R"({"material": {"youngs_modulus": 1e308, "poisson_ratio": 0.3}})", &message),
            "/material/youngs_modulus");
  EXPECT_NE(message.find("plane strain"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"({"material": {"youngs_modulus": 1e145, "poisson_ratio": 0.4999999999}})"),
            "/material/youngs_modulus"); // κ = E ν / ((1 + ν)(1 − 2ν)) ≈ 1.7e154 > 1e150 although μ ≈ 3e144
  EXPECT_EQ(error_path(R"({"material": {"mu": 1e200}})"), "/material/mu");
  EXPECT_EQ(error_path(R"({"material": {"kappa": 1e-200}})"), "/material/kappa");
  EXPECT_EQ(error_path(R"({"material": {"youngs_modulus": 3e9, "poisson_ratio": 0.3}})"), "");
}

TEST(SceneScales, HandleMovesBeyondTheMeshsResolutionAreReportedAtTheControl) {
  std::string message;
  EXPECT_EQ(error_path(R"({"control": [1e300, 0, 0, 0, 0, 0]})", &message), "/control/0");
  EXPECT_NE(message.find("handle 0 x"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"({"control": [0, 0, 0, -1e14, 0, 0]})"), "/control/3");
  EXPECT_EQ(error_path(R"({"control": [0, 0, 1000, 0, 0, 0]})"), "");
  const Scene s = default_scene();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(6);
  u[1] = 1e300;
  try {
    check_control_scales(s, u, "--control");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "--control");
    EXPECT_NE(std::string(e.what()).find("entry 1 (handle 0 y)"), std::string::npos) << e.what();
  }
}

TEST(SceneScales, OtherProductsNameTheirOutlier) {
  EXPECT_EQ(error_path(R"({"gravity": [0, 1e300]})"), "/gravity");
  EXPECT_EQ(error_path(R"({"density": 1e-300})"), "/density");
  EXPECT_EQ(error_path(R"({"pin_stiffness": 1e200})"), "/pin_stiffness");
  EXPECT_EQ(error_path(R"({"loads": [{"node": 5, "force": [1e200, 0]}]})"), "/loads/0/force");
}

TEST(SceneScales, ScenesBuiltInCodeAreCheckedByValidateScene) {
  Scene s = default_scene();
  s.timestep = 1e-300;
  try {
    validate_scene(s);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/timestep");
  }
  BarSpec far;
  far.origin = {1e17, 0.0};
  try {
    validate_scene(bar_scene(far));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/mesh/bar/origin") << e.what();
  }
}

TEST(SceneScales, BarNodeCountIsCheckedWithoutIntOverflow) {
  std::string message;
  // 100000 × 100000 nodes: the count 1e10 overflows an int; it is reported, not wrapped.
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"columns": 100000, "rows": 100000}}})", &message), "/mesh/bar/columns");
  EXPECT_NE(message.find("10000000000"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"columns": 3, "rows": 100000000}}})"), "/mesh/bar/rows");
  EXPECT_EQ(error_path(R"({"mesh": {"bar": {"columns": 1e150, "rows": 1e149}}})", &message), "/mesh/bar/columns");
  EXPECT_NE(message.find("too many nodes: columns = 1e+150"), std::string::npos) << message;
}

// ---- the memory estimate ----------------------------------------------------------------------

TEST(MemoryEstimate, WidthOfABarIsItsRowCount) {
  for (const auto& [columns, rows] : {std::pair{30, 3}, std::pair{1000, 11}, std::pair{200, 200}, std::pair{7, 90}}) {
    BarSpec bar;
    bar.columns = columns;
    bar.rows = rows;
    const MemoryEstimate e = estimate_memory(make_bar(bar));
    EXPECT_NEAR(e.width_nodes, std::min(columns, rows), 1e-6) << columns << " x " << rows;
  }
}

TEST(MemoryEstimate, HessianNonzerosOfABarAreExact) {
  for (const auto& [columns, rows] : {std::pair{30, 3}, std::pair{100, 7}, std::pair{40, 40}}) {
    BarSpec bar;
    bar.columns = columns;
    bar.rows = rows;
    const Scene scene = bar_scene(bar);
    const Model model = build_model(scene);
    const HessianLayout layout = make_hessian_layout(model);
    EXPECT_DOUBLE_EQ(estimate_memory(scene.mesh).hessian_nonzeros, static_cast<double>(layout.matrix.nonZeros()))
        << columns << " x " << rows;
  }
}

TEST(MemoryEstimate, FactorEstimateBoundsCholmodsCountWithinAFactorOfTwo) {
  for (const auto& [columns, rows] : {std::pair{3000, 3}, std::pair{1000, 11}, std::pair{300, 30}, std::pair{120, 120}}) {
    BarSpec bar;
    bar.columns = columns;
    bar.rows = rows;
    const Scene scene = bar_scene(bar);
    const Model model = build_model(scene);
    StaticsWorkspace ws(model);
    Eigen::VectorXd x = model.rest;
    ASSERT_TRUE(solve_statics(model, scene.control, x, ws).converged);
    const double actual = ws.solver.factor_nonzeros();
    const double estimate = estimate_memory(scene.mesh).factor_nonzeros;
    EXPECT_GE(estimate, actual) << columns << " x " << rows; // errs on the high side
    EXPECT_LE(estimate, 2.0 * actual) << columns << " x " << rows;
  }
}

TEST(MemoryEstimate, GrowsLinearlyOnThinBarsAndTakesHugeCounts) {
  const MemoryEstimate a = estimate_memory(3e5, 4e5), b = estimate_memory(3e6, 4e6);
  EXPECT_NEAR(b.total_bytes() / a.total_bytes(), 10.0, 0.5);
  const MemoryEstimate huge = estimate_memory(1e12, 2e12); // beyond int: still a finite estimate
  EXPECT_TRUE(std::isfinite(huge.total_bytes()));
  EXPECT_GT(huge.total_bytes(), 1e14);
}

} // namespace
