// Materials per region: the scene's "materials" list (selections of triangles by box, polygon,
// group or index; later entries win; parameters inherited from the body's material), its errors
// with JSON paths, the per-triangle assembly against a hand-built sum over the triangles, and
// statics with a stiff region.

#include "softmanip/energy/energy.hpp"
#include "softmanip/energy/material.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"

#include "energy/triangle.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace softmanip;

namespace {

/// The unit square split into 2 × 2 cells of two triangles each (9 nodes, 8 triangles), with a
/// point group "left" (the nodes with x ≤ 0.5) and a surface group "top" (the triangles of y ≥ 0.5).
const char* kGrid = R"({"vertices": [[0,0],[0.5,0],[1,0],[0,0.5],[0.5,0.5],[1,0.5],[0,1],[0.5,1],[1,1]],
  "triangles": [[0,1,4],[0,4,3],[1,2,5],[1,5,4],[3,4,7],[3,7,6],[4,5,8],[4,8,7]],
  "groups": [{"name": "left", "points": [0,1,3,4,6,7]}, {"name": "top", "triangles": [4,5,6,7]}]})";

Scene grid(const std::string& materials, const std::string& material = R"({"mu": 100, "kappa": 300})") {
  return parse_scene(std::string(R"({"mesh": )") + kGrid + R"(, "material": )" + material +
                     R"(, "handles": [], "features": [], "gravity": [0, 0], "materials": )" + materials + "}");
}

std::string error_path(const std::string& materials, std::string* message = nullptr) {
  try {
    grid(materials);
  } catch (const InputError& e) {
    if (message) *message = e.what();
    return e.path;
  }
  return "(accepted)";
}

} // namespace

TEST(MaterialRegions, SelectTrianglesByBoxPolygonGroupAndIndex) {
  // box and polygon: by centroid; the box [0, 0.5]² holds the centroids of triangles 0 and 1.
  Scene s = grid(R"([{"box": [[0, 0], [0.5, 0.5]], "mu": 1000}])");
  ASSERT_EQ(s.regions.size(), 1u);
  EXPECT_EQ(s.regions[0].triangles, (std::vector<int>{0, 1}));
  s = grid(R"([{"polygon": [[0.5, 0], [1, 0], [1, 0.5]], "mu": 1000}])"); // the lower right half-cell
  EXPECT_EQ(s.regions[0].triangles, (std::vector<int>{2}));
  // a surface group: its triangles; a point group: the triangles whose three nodes it holds.
  s = grid(R"([{"group": "top", "mu": 1000}, {"group": "left", "mu": 2000}, {"triangles": [6, 2], "mu": 3000}])");
  ASSERT_EQ(s.regions.size(), 3u);
  EXPECT_EQ(s.regions[0].triangles, (std::vector<int>{4, 5, 6, 7}));
  EXPECT_EQ(s.regions[1].triangles, (std::vector<int>{0, 1, 4, 5}));
  EXPECT_EQ(s.regions[2].triangles, (std::vector<int>{2, 6}));
  // Later entries override earlier ones; uncovered triangles keep the body's material (region 0).
  const Model m = build_model(s);
  const std::vector<int> expected{2, 2, 3, 0, 2, 2, 3, 1};
  for (std::size_t t = 0; t < expected.size(); ++t) EXPECT_EQ(m.region(t), expected[t]) << t;
  EXPECT_EQ(m.num_regions(), 4);
  // A region inherits the body's values for its model's missing parameters, else the defaults.
  EXPECT_EQ(s.regions[0].material, Material::neo_hookean(1000.0, 300.0));
  s = grid(R"([{"box": [[0, 0], [1, 1]], "model": "stvk", "kappa": 50}])");
  EXPECT_EQ(s.regions[0].material, Material::stvk(Material::defaults("stvk").mu(), 50.0));
  s = grid(R"([{"box": [[0, 0], [1, 1]], "youngs_modulus": 3000, "poisson_ratio": 0.3}])");
  EXPECT_NEAR(s.regions[0].material.mu(), 3000 / 2.6, 1e-12);
}

TEST(MaterialRegions, WithoutRegionsTheModelKeepsNoTable) {
  const Model m = build_model(default_scene());
  EXPECT_TRUE(m.triangle_region.empty());
  EXPECT_EQ(m.num_regions(), 1);
  EXPECT_EQ(m.region(5), 0);
  EXPECT_EQ(&m.triangle_material(5), m.material_model.get());
}

TEST(MaterialRegions, ErrorsNameTheJsonPath) {
  std::string message;
  EXPECT_EQ(error_path(R"([{"box": [[5, 5], [6, 6]]}])", &message), "/materials/0/box");
  EXPECT_NE(message.find("selects no triangle"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"([{"group": "top", "mu": 5}, {"group": "tpo"}])", &message), "/materials/1/group");
  EXPECT_NE(message.find("did you mean 'top'"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"([{"group": "top", "model": "stkv"}])", &message), "/materials/0/model");
  EXPECT_NE(message.find("did you mean 'stvk'"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"([{"group": "top", "mu": -1}])"), "/materials/0/mu");
  EXPECT_EQ(error_path(R"([{"group": "top", "mux": 1}])", &message), "/materials/0/mux");
  EXPECT_NE(message.find("did you mean 'mu'"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"([{"mu": 1}])", &message), "/materials/0");
  EXPECT_NE(message.find("missing the triangles"), std::string::npos) << message;
  EXPECT_EQ(error_path(R"([{"group": "top", "box": [[0, 0], [1, 1]]}])"), "/materials/0");
  EXPECT_EQ(error_path(R"([{"triangles": [8]}])"), "/materials/0/triangles/0");
  EXPECT_EQ(error_path(R"([{"triangles": []}])"), "/materials/0/triangles");
  EXPECT_EQ(error_path(R"({"group": "top"})"), "/materials");
  EXPECT_EQ(error_path(R"([{"group": "top", "mu": 1, "youngs_modulus": 3}])"), "/materials/0");
  // validate_scene checks regions built in code.
  Scene s = grid("[]");
  s.regions.push_back({Material::neo_hookean(1, 1), {}});
  try {
    validate_scene(s);
    ADD_FAILURE() << "an empty region validated";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/materials/0");
  }
  s.regions[0].triangles = {3};
  s.regions[0].material.set("kappa", 0.0);
  try {
    validate_scene(s);
    ADD_FAILURE() << "kappa = 0 validated";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/materials/0/kappa");
  }
}

TEST(MaterialRegions, AssemblyUsesEachTrianglesMaterial) {
  const Scene s = grid(R"([{"group": "top", "model": "stvk", "mu": 900, "kappa": 40},
                           {"triangles": [0], "mu": 5000}])");
  const Model model = build_model(s);
  const std::shared_ptr<const MaterialModel> mats[] = {
      make_material_model(Material::neo_hookean(100, 300)), make_material_model(Material::stvk(900, 40)),
      make_material_model(Material::neo_hookean(5000, 300))};
  const int region_of[] = {2, 0, 0, 0, 1, 1, 1, 1};
  Eigen::VectorXd x = model.rest;
  for (int i = 0; i < x.size(); ++i) x[i] += 0.03 * std::sin(1.7 * i + 0.3);
  // By hand: Σ_t A_t Ψ_t(F_t) and its gradient, each triangle with its own density.
  double energy = 0.0;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(x.size(), x.size());
  for (std::size_t t = 0; t < model.triangles.size(); ++t) {
    const auto& tri = model.triangles[t];
    Vector6d q;
    for (int a = 0; a < 3; ++a) q.segment<2>(2 * a) = x.segment<2>(2 * tri[a]);
    const MaterialModel& mat = *mats[region_of[t]];
    energy += triangle_energy(q, model.Dm_inv[t], model.area[t], mat);
    const Vector6d ge = triangle_gradient(q, model.Dm_inv[t], model.area[t], mat);
    const Matrix6d He = triangle_hessian(q, model.Dm_inv[t], model.area[t], mat);
    for (int a = 0; a < 3; ++a) {
      g.segment<2>(2 * tri[a]) += ge.segment<2>(2 * a);
      for (int b = 0; b < 3; ++b) H.block<2, 2>(2 * tri[a], 2 * tri[b]) += He.block<2, 2>(2 * a, 2 * b);
    }
  }
  EXPECT_NEAR(elastic_energy(model, x), energy, 1e-12 * std::abs(energy));
  Eigen::VectorXd ga = Eigen::VectorXd::Zero(x.size());
  add_elastic_gradient(model, x, 1.0, ga);
  EXPECT_LT((ga - g).norm(), 1e-12 * g.norm());
  const HessianLayout layout = make_hessian_layout(model);
  const Energy e(model, layout, Eigen::VectorXd::Zero(model.num_controls()), nullptr, term_elastic);
  EXPECT_NEAR(e.value(x), energy, 1e-12 * std::abs(energy));
  Eigen::SparseMatrix<double> Hs = layout.matrix;
  e.hessian(x, Hs);
  const Eigen::MatrixXd lower = Eigen::MatrixXd(Hs);
  const Eigen::MatrixXd full = lower + lower.transpose() - Eigen::MatrixXd(lower.diagonal().asDiagonal());
  EXPECT_LT((full - H).norm(), 1e-11 * H.norm());
  // The per-triangle fields: Ψ of each triangle with its own density.
  const Eigen::VectorXd psi = energy_densities(model, x);
  for (std::size_t t = 0; t < model.triangles.size(); ++t) {
    Vector6d q;
    for (int a = 0; a < 3; ++a) q.segment<2>(2 * a) = x.segment<2>(2 * model.triangles[t][a]);
    EXPECT_DOUBLE_EQ(psi[static_cast<Eigen::Index>(t)],
                     element_density(deformation_gradient(q, model.Dm_inv[t]), *mats[region_of[t]]));
  }
}

TEST(MaterialRegions, StaticsWithAStiffRegion) {
  // The default bar, clamped at its left end, sags under gravity. One region over every triangle is
  // exactly the scene with that material; a stiff right half sags between the soft and stiff bars.
  const auto sag = [](const Scene& s) { return test::statics_at_control(s); };
  Scene soft = default_scene();
  soft.handles.resize(1); // the left handle only
  soft.control = Eigen::VectorXd::Zero(3);
  validate_scene(soft);
  Scene stiff = soft;
  stiff.material = Material::neo_hookean(20 * 1024.0, 20 * 1024.0);
  Scene all = soft, half = soft;
  MaterialRegion every{stiff.material, {}}, right{stiff.material, {}};
  for (int t = 0; t < soft.mesh.num_triangles(); ++t) {
    every.triangles.push_back(t);
    const auto& tri = soft.mesh.triangles[static_cast<std::size_t>(t)];
    const double cx = (soft.mesh.rest[2 * tri[0]] + soft.mesh.rest[2 * tri[1]] + soft.mesh.rest[2 * tri[2]]) / 3;
    if (cx > 0.5) right.triangles.push_back(t);
  }
  all.regions = {every};
  half.regions = {right};
  const Eigen::VectorXd xs = sag(soft), xk = sag(stiff), xa = sag(all), xh = sag(half);
  Eigen::Index tip = 1; // the y of the node furthest right (then highest)
  for (int i = 0; i < soft.mesh.num_nodes(); ++i)
    if (std::make_pair(soft.mesh.rest[2 * i], soft.mesh.rest[2 * i + 1]) >
        std::make_pair(soft.mesh.rest[tip - 1], soft.mesh.rest[tip]))
      tip = 2 * i + 1;
  EXPECT_LT((xa - xk).norm(), 1e-9 * xk.norm());
  const double ds = soft.mesh.rest[tip] - xs[tip], dk = soft.mesh.rest[tip] - xk[tip], dh = soft.mesh.rest[tip] - xh[tip];
  EXPECT_GT(dk, 0.0);
  EXPECT_LT(dk, ds / 5); // 20× stiffer sags far less
  EXPECT_GT(dh, dk);
  EXPECT_LT(dh, ds);
}

TEST(MaterialRegions, TheShippedScenesLayerStiffensTheBottomOfTheStrip) {
  const Scene layered = load_scene(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/pneunet-layer.json");
  ASSERT_EQ(layered.regions.size(), 1u);
  EXPECT_GT(layered.regions[0].material.stiffness_scale(), 10 * layered.material.stiffness_scale());
  const Model m = build_model(layered);
  int stiff = 0;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) stiff += m.region(t);
  EXPECT_GT(stiff, 0);
  EXPECT_LT(stiff, static_cast<int>(m.triangles.size()) / 2);
  // The same inflation curls the layered strip further down: the stiff bottom keeps its length
  // while the chambers stretch the top (without the layer the bottom stretches too).
  const Scene plain = load_scene(std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/pneumatic-actuator.json");
  auto tip_y = [](const Scene& s) {
    const Model model = build_model(s);
    StaticsWorkspace ws(model);
    Eigen::VectorXd x = model.rest;
    const NewtonReport r = solve_statics(model, Eigen::VectorXd::Constant(model.num_controls(), 200.0), x, ws);
    EXPECT_TRUE(r.converged) << r.message;
    int tip = 0; // the node at (1.2, 0.1)
    for (int i = 0; i < model.num_nodes; ++i)
      if ((node(model.rest, i) - Eigen::Vector2d(1.2, 0.1)).norm() < (node(model.rest, tip) - Eigen::Vector2d(1.2, 0.1)).norm())
        tip = i;
    return x[2 * tip + 1];
  };
  const double plain_y = tip_y(plain), layered_y = tip_y(layered);
  EXPECT_LT(plain_y, 0.1);            // both curl down
  EXPECT_LT(layered_y, plain_y - 0.05); // the layered one much further (−0.14 against −0.008)
}
