// Validation against physics, the fast cases (docs/validation.md has the derivations, the full
// runs and the measured figures the tolerances below come from). The report program
// softmanip_validate runs the same code (validation/cases.cpp) on finer meshes.

#include "cases.hpp"

#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace softmanip;
using namespace softmanip::validation;

namespace {

double order(double e1, double e2, double h1, double h2) { return std::log(std::abs(e1 / e2)) / std::log(h1 / h2); }

} // namespace

// ───────────────────────────── closed forms (no FEM) ─────────────────────────────

TEST(ValidationClosedForm, PiolaIsTheDerivativeOfPsi) {
  const Material m = Material::neo_hookean(1000.0, 3000.0);
  Eigen::Matrix2d F;
  F << 1.3, 0.4, -0.2, 0.7;
  const Eigen::Matrix2d P = first_piola(F, m);
  const double eps = 1e-6;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      Eigen::Matrix2d Fp = F, Fm = F;
      Fp(i, j) += eps;
      Fm(i, j) -= eps;
      EXPECT_NEAR((psi(Fp, m) - psi(Fm, m)) / (2 * eps), P(i, j), 1e-6 * P.norm()) << i << j;
    }
}

TEST(ValidationClosedForm, UniaxialStateHasFreeSidesAndTheStatedTraction) {
  const Material m = Material::neo_hookean(1000.0, 3000.0);
  for (double lambda : {0.7, 1.0, 1.3, 2.0}) {
    const double l2 = lateral_stretch(lambda, m);
    Eigen::Matrix2d F = Eigen::Matrix2d::Zero();
    F(0, 0) = lambda;
    F(1, 1) = l2;
    const Eigen::Matrix2d P = first_piola(F, m);
    EXPECT_NEAR(P(1, 1), 0.0, 1e-12 * m.mu()) << lambda;
    EXPECT_NEAR(P(0, 0), uniaxial_traction(lambda, m), 1e-12 * m.mu()) << lambda;
  }
  EXPECT_DOUBLE_EQ(lateral_stretch(1.0, m), 1.0);
}

TEST(ValidationClosedForm, TwoDimensionalModuliArePlaneStrainOfTheSceneFormatsConversion) {
  // The scene format converts (E, ν) with the plane-strain Lamé formulas; the in-plane 2D moduli
  // must then be E/(1 − ν²) and ν/(1 − ν).
  const Scene s = parse_scene(R"({"material": {"youngs_modulus": 3000, "poisson_ratio": 0.3}})");
  const Moduli2D e = small_strain_moduli(s.material);
  EXPECT_NEAR(e.E, 3000.0 / (1.0 - 0.09), 1e-9);
  EXPECT_NEAR(e.nu, 0.3 / 0.7, 1e-12);
  EXPECT_NEAR(e.G, e.E / (2.0 * (1.0 + e.nu)), 1e-9);
}

// ───────────────────────────── 1. patch tests ─────────────────────────────

class ValidationPatch : public ::testing::TestWithParam<int> {};

TEST_P(ValidationPatch, InteriorNodesReproduceTheHomogeneousDeformation) {
  const PatchCase c = patch_cases()[GetParam()];
  const PatchResult r = run_patch(c);
  ASSERT_TRUE(r.converged) << c.name;
  EXPECT_LE(r.boundary_error, 1e-13) << c.name; // the boundary values are imposed exactly
  EXPECT_LE(r.relative_interior_error(), 1e-8) << c.name << ": " << r.interior_error;
  EXPECT_LE(r.energy_relative_error(), 1e-10) << c.name << ": " << r.energy << " vs " << r.energy_expected;
}

std::string patch_case_name(const ::testing::TestParamInfo<int>& info) {
  static const char* const names[] = {"SmallStretch", "LargeStretch", "Shear", "Compression", "EquibiaxialCompression",
                                      "RotationTimesStretch"};
  return names[info.param];
}

INSTANTIATE_TEST_SUITE_P(AllDeformations, ValidationPatch, ::testing::Range(0, 6), patch_case_name);

TEST(ValidationPatchPins, PlainPinsMissTheBoundaryByReactionOverStiffness) {
  PatchSetup s;
  s.mode = BoundaryMode::plain;
  const PatchCase c = patch_cases()[1]; // large stretch
  s.pin_stiffness = 1e6;
  const PatchResult a = run_patch(c, s);
  s.pin_stiffness = 1e7;
  const PatchResult b = run_patch(c, s);
  ASSERT_TRUE(a.converged && b.converged);
  EXPECT_NEAR(a.boundary_error / a.predicted_boundary_error, 1.0, 0.05);
  EXPECT_NEAR(b.boundary_error / b.predicted_boundary_error, 1.0, 0.05);
  EXPECT_NEAR(a.interior_error / b.interior_error, 10.0, 0.5); // ∝ 1/k
}

TEST(ValidationPatchPins, ExactPinsReproduceTheHomogeneousDeformation) {
  PatchSetup s;
  s.mode = BoundaryMode::pins;
  for (const PatchCase& c : patch_cases()) {
    const PatchResult r = run_patch(c, s);
    ASSERT_TRUE(r.converged) << c.name;
    EXPECT_LE(r.boundary_error, 1e-15) << c.name; // the anchor c + (t − c) is t to round-off
    EXPECT_LE(r.relative_interior_error(), 1e-12) << c.name;
    EXPECT_LE(r.energy_relative_error(), 1e-10) << c.name;
  }
}

// ───────────────────────────── 2. uniaxial tension ─────────────────────────────

TEST(ValidationUniaxial, FreeBlockFollowsTheClosedFormCurve) {
  const auto pts = run_uniaxial({1.01, 1.5, 2.0});
  for (const auto& p : pts) {
    ASSERT_TRUE(p.converged) << p.lambda;
    EXPECT_LE(p.stretch_error(), 1e-6) << p.lambda << ": FEM " << p.lambda_fem;
    EXPECT_LE(p.lateral_error(), 1e-6) << p.lambda << ": FEM " << p.lambda2_fem << " vs " << p.lambda2;
    EXPECT_LE(p.shear_fem, 1e-10) << p.lambda;
    EXPECT_LE(p.inhomogeneity, 1e-10) << p.lambda;
    EXPECT_LE(p.pin_reaction, 1e-10) << p.lambda;
  }
}

TEST(ValidationUniaxial, SmallStrainSlopeIsTheTwoDimensionalYoungsModulus) {
  const UniaxialSetup setup;
  // With a larger level in the list, run_uniaxial solves that first and reaches λ − 1 = 1e-6 from
  // a stressed state: from rest the rotation about the single pin is a zero-stiffness mode and
  // the solve would keep a round-off-sized rotation (stretch error ≈ θ²/2 ≈ 3e-11, i.e. 3e-5 of ε).
  const auto p = run_uniaxial({1.0 + 1e-6, 1.001}, setup).front();
  ASSERT_EQ(p.lambda, 1.0 + 1e-6);
  ASSERT_TRUE(p.converged);
  const Moduli2D e = small_strain_moduli(setup.material);
  EXPECT_NEAR(p.traction / (p.lambda_fem - 1.0) / e.E, 1.0, 1e-5);
  EXPECT_NEAR(-(p.lambda2_fem - 1.0) / (p.lambda_fem - 1.0) / e.nu, 1.0, 1e-5);
}

// ───────────────────────────── 3. cantilevers ─────────────────────────────

TEST(ValidationCantilever, ErrorAgainstTheExact2DSolutionDecaysAtSecondOrder) {
  // Measured (docs/validation.md): tip errors −46 %, −17.7 %, −5.1 % for 3, 5, 9 rows; order 1.79
  // on the last pair, → 1.94 at 17 rows.
  std::vector<CantileverResult> rs;
  for (int rows : {3, 5, 9}) {
    CantileverSpec spec;
    spec.rows = rows;
    spec.clamp = CantileverClamp::exact_tg;
    rs.push_back(run_cantilever(spec));
    ASSERT_TRUE(rs.back().converged) << rows;
  }
  for (size_t k = 1; k < rs.size(); ++k) {
    EXPECT_LT(std::abs(rs[k].error()), std::abs(rs[k - 1].error()));
    EXPECT_LT(rs[k].max_nodal_error, rs[k - 1].max_nodal_error);
  }
  EXPECT_LT(rs[2].error(), 0.0); // linear triangles are too stiff in bending
  EXPECT_LE(std::abs(rs[2].error()), 0.06);
  EXPECT_GE(order(rs[1].error(), rs[2].error(), rs[1].h, rs[2].h), 1.7);
}

TEST(ValidationCantilever, ClampedCantileverApproachesTimoshenko) {
  // Measured: tip load −46.6 %, −18.2 %, −5.5 %, −1.60 % vs Timoshenko for 3, 5, 9, 17 rows
  // (1.3 % of it is discretization, measured on the exact problem; ≈ 0.3 % is the clamp, which is
  // neither beam idealization). Tolerance 2.5 % at 17 rows. Self-weight: −46.6 %, −18.3 %, −5.6 %.
  for (CantileverLoad load : {CantileverLoad::tip, CantileverLoad::gravity}) {
    double previous = 1.0;
    for (int rows : {3, 5, 9, 17}) {
      if (load == CantileverLoad::gravity && rows == 17) continue; // keeps the Debug run short
      CantileverSpec spec;
      spec.rows = rows;
      spec.load = load;
      const CantileverResult r = run_cantilever(spec);
      ASSERT_TRUE(r.converged) << rows;
      EXPECT_LT(r.error(), 0.0) << rows; // too stiff
      EXPECT_LT(std::abs(r.error()), previous) << rows;
      EXPECT_LT(r.even_part, 1e-4) << rows; // the odd part is the linear response
      previous = std::abs(r.error());
      if (rows == 9) {
        EXPECT_LE(std::abs(r.error()), 0.06) << (load == CantileverLoad::tip ? "tip" : "gravity");
      }
      if (rows == 17) {
        EXPECT_LE(std::abs(r.error()), 0.025);
      }
    }
  }
}

// ───────────────────────────── 4. elastica ─────────────────────────────

TEST(ValidationElastica, ShootingReproducesTheEllipticClosedForm) {
  // The elliptic-integral closed form (Bisshopp & Drucker 1945), evaluated independently with mpmath
  // (30 digits): α = PL²/EI → tip deflection / L, horizontal shortening / L.
  const double table[][3] = {{1, 0.3017207738, 0.0564332363},
                             {2, 0.4934574804, 0.1606417208},
                             {5, 0.7137915236, 0.3876283607},
                             {10, 0.8106090249, 0.5549955978}};
  for (const auto& row : table) {
    const Elastica e = solve_elastica(row[0]);
    EXPECT_NEAR(-e.tip_y, row[1], 1e-9) << row[0];
    EXPECT_NEAR(1.0 - e.tip_x, row[2], 1e-9) << row[0];
    EXPECT_NEAR(e.tip_x, std::sqrt(2.0 * std::sin(e.tip_angle) / row[0]), 1e-10) << row[0]; // first integral
  }
}

TEST(ValidationElastica, LargeDeflectionTipAtAlphaTwo) {
  // Measured at α = 2 (docs/validation.md): |Δ| = 0.0152 L for L/H = 10 with 9 rows; for L/H = 20,
  // 0.068 L, 0.018 L, 0.0041 L, 0.0006 L with 5, 9, 17, 33 rows (discretization-dominated).
  // Tolerance 0.02 L; the error must also be on the stiff (locking) side.
  ElasticaSpec spec;
  spec.slenderness = 10;
  spec.rows = 9;
  spec.alphas = {2.0};
  spec.max_step = 2.0; // one load step: the same tip to 1e-9 as steps of 0.5
  const ElasticaRun run = run_elastica(spec);
  ASSERT_TRUE(run.converged);
  const ElasticaPoint& p = run.points.front();
  EXPECT_LE(p.error(), 0.02) << p.tip_x << ", " << p.tip_y;
  EXPECT_GE(p.error(), 0.005) << "suspiciously accurate for 8 linear triangles across";
  EXPECT_GT(p.tip_y, p.reference.tip_y); // too stiff: deflects less than the elastica
  EXPECT_GT(p.tip_x, p.reference.tip_x);
}

// ───────────────────────────── 5. dynamics ─────────────────────────────

TEST(ValidationDynamics, FreeBodyConservesLinearMomentumAndLosesAngularMomentumAsDerived) {
  const FreeBodyRun r = run_free_body(0.01, 0.3);
  ASSERT_TRUE(r.converged);
  EXPECT_LE(r.linear_momentum_error, 1e-11);
  EXPECT_LE(r.identity_error, 1e-11); // ΔL_k = h Σ m v_k × v_{k−1} to round-off
  EXPECT_LT(r.angular_momentum_change, 0.0);
  // Measured 1.06 × the rigid-rotation estimate here (1.12 at T = 0.5, 1.16 at T = 2): the bar
  // stretches under its spin and vibrates.
  EXPECT_GT(r.angular_momentum_change / r.rigid_estimate, 0.9);
  EXPECT_LT(r.angular_momentum_change / r.rigid_estimate, 1.3);
  EXPECT_LE(r.max_energy_increase, 1e-12);
}

TEST(ValidationDynamics, PendulumEnergyLossIsFirstOrderInTheStep) {
  PendulumSpec spec;
  spec.columns = 11; // the report uses 21: the losses differ by 0.2 %
  spec.duration = 2.0; // past the rigid period 1.917
  const PendulumRun a = run_pendulum(0.01, spec), b = run_pendulum(0.005, spec);
  ASSERT_TRUE(a.converged && b.converged);
  EXPECT_LE(a.max_energy_increase, 1e-12);
  EXPECT_LE(b.max_energy_increase, 1e-12);
  // Measured: 39.7 % and 23.4 % per period (ratio 1.69, → 2 as h → 0); 0.82 of the leading-order h·C.
  EXPECT_GT(a.loss_at_period / b.loss_at_period, 1.5);
  EXPECT_LT(a.loss_at_period / b.loss_at_period, 2.05);
  EXPECT_GT(b.loss_at_period / b.predicted_loss, 0.7);
  EXPECT_LT(b.loss_at_period / b.predicted_loss, 1.0);
}
