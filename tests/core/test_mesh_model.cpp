// make_bar (node numbering, orientation) and build_model (masses, forces, pin anchors and their
// Jacobian).

#include "softmanip/core/mesh.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace softmanip;

TEST(MakeBar, CountsOfTheCourseBar) {
  const Mesh mesh = make_bar(BarSpec{});
  EXPECT_EQ(mesh.num_nodes(), 90);
  EXPECT_EQ(mesh.rest.size(), 180);
  EXPECT_EQ(mesh.num_triangles(), 2 * 29 * 2);
}

TEST(MakeBar, AllTrianglesCounterClockwiseWithCellArea) {
  const BarSpec bar;
  const Mesh mesh = make_bar(bar);
  const double cell = (bar.length / (bar.columns - 1)) * (bar.height / (bar.rows - 1));
  double total = 0;
  for (const auto& t : mesh.triangles) {
    const double a = signed_area(mesh.rest, t);
    EXPECT_GT(a, 0.0);
    EXPECT_NEAR(a, cell / 2, 1e-15);
    total += a;
  }
  EXPECT_NEAR(total, bar.length * bar.height, 1e-14);
}

TEST(MakeBar, NodeNumberingIsColumnMajor) {
  const BarSpec bar;
  const Mesh mesh = make_bar(bar);
  for (int c = 0; c < bar.columns; ++c)
    for (int r = 0; r < bar.rows; ++r) {
      const int i = c * bar.rows + r;
      EXPECT_EQ(bar_node(bar, r, c), i);
      EXPECT_NEAR(node(mesh.rest, i).x(), c / 29.0, 1e-15) << "node " << i;
      EXPECT_NEAR(node(mesh.rest, i).y(), 0.45 + 0.05 * r, 1e-15) << "node " << i;
    }
  // The corners are exact.
  EXPECT_EQ(node(mesh.rest, 0), Eigen::Vector2d(0.0, 0.45));
  EXPECT_EQ(node(mesh.rest, 89).x(), 1.0);
}

TEST(MakeBar, EveryNodeIsUsedAndEveryCellIsSplitAlongItsDiagonal) {
  const BarSpec bar{2.0, 0.5, 4, 3, Eigen::Vector2d(-1.0, 0.0)};
  const Mesh mesh = make_bar(bar);
  ASSERT_EQ(mesh.num_triangles(), 2 * 3 * 2);
  std::vector<int> uses(mesh.num_nodes(), 0);
  for (const auto& t : mesh.triangles)
    for (int k : t)
      ++uses[k];
  for (int i = 0; i < mesh.num_nodes(); ++i)
    EXPECT_GT(uses[i], 0) << "node " << i;
  // First cell: corners (0,0), (0,1), (1,1), (1,0) → nodes 0, 3, 4, 1; diagonal 0–4.
  EXPECT_EQ(mesh.triangles[0], (std::array<int, 3>{0, 3, 4}));
  EXPECT_EQ(mesh.triangles[1], (std::array<int, 3>{0, 4, 1}));
}

TEST(BuildModel, MassesSumToDensityTimesArea) {
  Scene s = default_scene();
  s.density = 2.5;
  const Model m = build_model(s);
  EXPECT_NEAR(m.mass.sum(), 2.5 * 1.0 * 0.1, 1e-14);
  EXPECT_TRUE((m.mass.array() > 0).all());
  // Corner node 0 lies in both triangles of the first cell and in no other: m = ρ · 2 · (cell/2) / 3.
  const double cell = (1.0 / 29) * 0.05;
  EXPECT_NEAR(m.mass[0], 2.5 * cell / 3.0, 1e-15);
}

TEST(BuildModel, ExternalForceIsGravityPlusLoads) {
  Scene s = default_scene();
  s.loads.push_back({45, Eigen::Vector2d(0.3, -0.7)});
  const Model m = build_model(s);
  for (int i = 0; i < m.num_nodes; ++i) {
    Eigen::Vector2d expected = m.mass[i] * s.gravity;
    if (i == 45) expected += Eigen::Vector2d(0.3, -0.7);
    EXPECT_NEAR((node(m.external_force, i) - expected).norm(), 0.0, 1e-15) << "node " << i;
  }
}

TEST(BuildModel, OnePinPerHandleNode) {
  const Scene s = default_scene();
  const Model m = build_model(s);
  ASSERT_EQ(m.pins.size(), 6u);
  ASSERT_EQ(m.num_handles(), 2);
  EXPECT_EQ(m.num_controls(), 6);
  for (const Pin& p : m.pins)
    EXPECT_EQ(p.offset, node(s.mesh.rest, p.node) - s.handles[p.handle].center);
  // At u = 0 the anchors are the rest positions.
  const Eigen::VectorXd p0 = pin_anchors(m, Eigen::VectorXd::Zero(6));
  for (size_t j = 0; j < m.pins.size(); ++j)
    EXPECT_NEAR((p0.segment<2>(2 * j) - node(s.mesh.rest, m.pins[j].node)).norm(), 0.0, 1e-15);
}

TEST(PinAnchors, QuarterTurnAboutTheCenterPlusTranslation) {
  const Scene s = default_scene();
  const Model m = build_model(s);
  Eigen::VectorXd u(6);
  u << 0.1, -0.2, 0.0, 0.3, std::numbers::pi / 2, -std::numbers::pi / 2;
  const Eigen::VectorXd p = pin_anchors(m, u);
  for (size_t j = 0; j < m.pins.size(); ++j) {
    const Pin& pin = m.pins[j];
    const Eigen::Vector2d c = s.handles[pin.handle].center, d = pin.offset, t = u.segment<2>(2 * pin.handle);
    // +90° maps (dx, dy) to (−dy, dx); −90° maps it to (dy, −dx).
    const Eigen::Vector2d turned = pin.handle == 0 ? Eigen::Vector2d(-d.y(), d.x()) : Eigen::Vector2d(d.y(), -d.x());
    EXPECT_NEAR((p.segment<2>(2 * j) - (c + t + turned)).norm(), 0.0, 1e-15) << "pin " << j;
  }
}

TEST(PinAnchors, JacobianMatchesCentralDifferences) {
  const Scene s = default_scene();
  const Model m = build_model(s);
  Eigen::VectorXd u(6);
  u << 0.1, -0.2, 0.05, 0.3, 0.7, -1.3;
  const Eigen::MatrixXd J = pin_anchors_jacobian(m, u);
  ASSERT_EQ(J.rows(), 12);
  ASSERT_EQ(J.cols(), 6);
  const double h = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::VectorXd up = u, um = u;
    up[k] += h;
    um[k] -= h;
    const Eigen::VectorXd fd = (pin_anchors(m, up) - pin_anchors(m, um)) / (2 * h);
    // Central differences: error O(h²·|p‴|) plus rounding O(ε/h) ≈ 1e-10.
    EXPECT_LT((J.col(k) - fd).norm(), 1e-8) << "control " << k;
  }
}

#include "softmanip/core/memory.hpp"

// Whether this test binary is built with AddressSanitizer (GCC defines the macro, clang has the feature).
#if defined(__SANITIZE_ADDRESS__)
#define SOFTMANIP_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SOFTMANIP_TEST_ASAN 1
#endif
#endif

TEST(Memory, AllocatorSettingIsAcceptedOnGlibc) {
#if defined(SOFTMANIP_TEST_ASAN)
  // ASan replaces glibc's malloc with its own allocator, whose mallopt accepts no setting (it
  // returns 0): glibc's thresholds do not exist in this process, so there is nothing to test.
  GTEST_SKIP() << "AddressSanitizer replaces glibc's malloc (its mallopt accepts nothing); "
                  "keep_freed_memory is tested in the builds without ASan";
#elif defined(__GLIBC__)
  EXPECT_TRUE(softmanip::keep_freed_memory()); // mallopt rejects out-of-range thresholds
#else
  EXPECT_FALSE(softmanip::keep_freed_memory());
#endif
}

TEST(Angles, WrapToTheHalfOpenTurnAroundZero) {
  const double pi = std::numbers::pi;
  EXPECT_EQ(wrap_angle(0.0), 0.0);
  EXPECT_NEAR(wrap_angle(0.3), 0.3, 1e-15);
  EXPECT_NEAR(wrap_angle(-0.3), -0.3, 1e-15);
  EXPECT_NEAR(wrap_angle(2 * pi + 0.3), 0.3, 1e-14);
  EXPECT_NEAR(wrap_angle(-7 * pi + 0.1), -pi + 0.1, 1e-13);
  EXPECT_NEAR(wrap_angle(pi), pi, 1e-15) << "+180 degrees stays";
  EXPECT_NEAR(wrap_angle(-pi), pi, 1e-15) << "-180 degrees becomes +180";
  EXPECT_NEAR(wrap_angle(3 * pi), pi, 1e-14);
  // The angles: 2988 and -7408 degrees.
  EXPECT_NEAR(wrap_angle(2988.0 * pi / 180) * 180 / pi, 108.0, 1e-9);
  EXPECT_NEAR(wrap_angle(-7408.0 * pi / 180) * 180 / pi, 152.0, 1e-9);
  for (double theta = -20.0; theta < 20.0; theta += 0.37) {
    const double w = wrap_angle(theta);
    EXPECT_GT(w, -pi);
    EXPECT_LE(w, pi);
    EXPECT_NEAR(std::cos(w), std::cos(theta), 1e-12);
    EXPECT_NEAR(std::sin(w), std::sin(theta), 1e-12);
  }
}

TEST(Stretch, PrincipalStretchesOfAffineDeformations) {
  const Scene scene = default_scene();
  const Model model = build_model(scene);
  StretchExtremes s = principal_stretch_extremes(model, model.rest);
  EXPECT_NEAR(s.max_stretch, 1.0, 1e-12);
  EXPECT_NEAR(s.min_stretch, 1.0, 1e-12);
  // x = R diag(3, 0.5) X: every triangle has stretches 3 and 0.5, whatever the rotation.
  Eigen::Matrix2d F = rotation(2.0) * Eigen::Vector2d(3.0, 0.5).asDiagonal();
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < model.num_nodes; ++i) node(x, i) = F * node(model.rest, i);
  s = principal_stretch_extremes(model, x);
  EXPECT_NEAR(s.max_stretch, 3.0, 1e-12);
  EXPECT_NEAR(s.min_stretch, 0.5, 1e-12);
  // One node pulled far away: the largest stretch is in a triangle holding it.
  node(x, 45) += Eigen::Vector2d(0.0, 5.0);
  s = principal_stretch_extremes(model, x);
  EXPECT_GT(s.max_stretch, 10.0);
  ASSERT_GE(s.max_triangle, 0);
  const auto& t = model.triangles[static_cast<size_t>(s.max_triangle)];
  EXPECT_TRUE(t[0] == 45 || t[1] == 45 || t[2] == 45);
}
