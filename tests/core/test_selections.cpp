// Node selections in scenes (group, box, circle, polygon, boundary), point loads, tractions and
// cavities along a group's closed curve, on a small explicit mesh with groups; a traction patch
// test against small-strain elasticity.

#include "softmanip/io/mesh_io.hpp"
#include "softmanip/core/model.hpp"
#include "softmanip/solve/newton.hpp"
#include "softmanip/core/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace softmanip {
namespace {

// A 2 × 2 square of four unit cells, nodes (x, y) = (i mod 3, i div 3):
//   6 7 8
//   3 4 5
//   0 1 2
const char* const kMesh = R"("mesh": {
  "vertices": [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1], [0, 2], [1, 2], [2, 2]],
  "triangles": [[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [3, 4, 7], [3, 7, 6], [4, 5, 8], [4, 8, 7]],
  "groups": [
    {"name": "top", "tag": 3, "edges": [[6, 7], [7, 8]]},
    {"name": "tip", "points": [8]},
    {"name": "left", "edges": [[0, 3], [3, 6]]},
    {"name": "cells", "triangles": [0, 1]},
    {"name": "ring", "edges": [[5, 8], [1, 0], [2, 5], [8, 7], [3, 0], [6, 3], [1, 2], [7, 6]]}
  ]})";

Scene scene_with(const std::string& rest) {
  std::string text = "{";
  text.append(kMesh).append(", ").append(rest).append("}");
  return parse_scene(text);
}

std::string error_of(const std::string& rest) {
  try {
    scene_with(rest);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::vector<int> handle_nodes(const std::string& selection) {
  const Scene s = scene_with(R"("handles": [{)" + selection + "}]");
  std::vector<int> nodes = s.handles.at(0).nodes;
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

TEST(Selections, EachKindSelectsTheExpectedNodes) {
  using V = std::vector<int>;
  EXPECT_EQ(handle_nodes(R"("nodes": [4, 0])"), (V{0, 4}));
  EXPECT_EQ(handle_nodes(R"("box": [[-0.1, -0.1], [1.1, 1.1]])"), (V{0, 1, 3, 4}));
  // Nodes exactly on the circle or on the polygon's edges count.
  EXPECT_EQ(handle_nodes(R"("circle": {"center": [1, 1], "radius": 1})"), (V{1, 3, 4, 5, 7}));
  EXPECT_EQ(handle_nodes(R"("polygon": [[0, 0], [2, 0], [0, 2]])"), (V{0, 1, 2, 3, 4, 6}));
  EXPECT_EQ(handle_nodes(R"("polygon": [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])"), (V{4}));
  EXPECT_EQ(handle_nodes(R"("boundary": true)"), (V{0, 1, 2, 3, 5, 6, 7, 8}));
  EXPECT_EQ(handle_nodes(R"("group": "top")"), (V{6, 7, 8}));
  EXPECT_EQ(handle_nodes(R"("group": "tip")"), (V{8}));
  EXPECT_EQ(handle_nodes(R"("group": "cells")"), (V{0, 1, 3, 4}));
  // The same selections one level down, under "nodes".
  EXPECT_EQ(handle_nodes(R"("nodes": {"group": "top"})"), (V{6, 7, 8}));
  EXPECT_EQ(handle_nodes(R"("nodes": {"circle": {"center": [1, 1], "radius": 1}})"), (V{1, 3, 4, 5, 7}));
  EXPECT_EQ(error_of(R"("handles": [{"nodes": {"gruop": "top"}}])"),
            "/handles/0/nodes/gruop: unknown key 'gruop'; did you mean 'group'?");
  EXPECT_EQ(error_of(R"("handles": [{"nodes": {}}])"),
            "/handles/0/nodes: expected a selection: 'group', 'box', 'circle', 'polygon' or 'boundary'");
  EXPECT_EQ(error_of(R"("handles": [{"nodes": {"group": "tpo"}}])").substr(0, 40), "/handles/0/nodes/group: unknown group 't");
  // The default center is the centroid of the selected nodes.
  const Scene s = scene_with(R"("handles": [{"group": "top"}])");
  EXPECT_EQ(s.handles[0].center, Eigen::Vector2d(1, 2));
}

TEST(Selections, ErrorsNameTheirPath) {
  EXPECT_EQ(error_of(R"("handles": [{"circle": {"center": [10, 10], "radius": 0.1}}])"),
            "/handles/0/circle: circle selects no node");
  EXPECT_EQ(error_of(R"("handles": [{"polygon": [[5, 5], [6, 5], [6, 6]]}])"),
            "/handles/0/polygon: polygon selects no node");
  EXPECT_EQ(error_of(R"("handles": [{"polygon": [[5, 5], [6, 5]]}])"),
            "/handles/0/polygon: a polygon needs at least 3 vertices, got 2");
  EXPECT_EQ(error_of(R"("handles": [{"circle": {"center": [1, 1], "radius": 0}}])"),
            "/handles/0/circle/radius: must be positive, got 0");
  EXPECT_EQ(error_of(R"("handles": [{"circle": {"center": [1, 1], "radus": 1}}])"),
            "/handles/0/circle/radus: unknown key 'radus'; did you mean 'radius'?");
  EXPECT_EQ(error_of(R"("handles": [{"boundary": false}])"),
            "/handles/0/boundary: only \"boundary\": true selects (the nodes on the mesh's boundary)");
  EXPECT_EQ(error_of(R"("handles": [{"group": "tpo"}])"),
            "/handles/0/group: unknown group 'tpo'; did you mean 'top'? (groups: top, tip, left, cells, ring)");
  EXPECT_EQ(error_of(R"("handles": [{"group": "middle"}])"),
            "/handles/0/group: unknown group 'middle'; the mesh's groups are: top, tip, left, cells, ring");
  EXPECT_EQ(error_of(R"("handles": [{"group": "top", "box": [[0, 0], [1, 1]]}])"),
            "/handles/0: give one selection, not both 'group' and 'box'");
  EXPECT_EQ(error_of(R"("handles": [{"group": "top", "nodes": [1]}])"),
            "/handles/0: give exactly one of 'nodes', 'box', 'group', 'circle', 'polygon' or 'boundary' (the handle's "
            "nodes)");
  // A bar has no groups at all.
  try {
    parse_scene(R"({"handles": [{"group": "top"}]})");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.path, "/handles/0/group");
    EXPECT_NE(std::string(e.what()).find("the mesh has no groups"), std::string::npos);
  }
}

TEST(Selections, GroupsOfAnExplicitMeshAreValidated) {
  const auto bad = [](const std::string& groups) {
    try {
      parse_scene(R"({"mesh": {"vertices": [[0, 0], [1, 0], [0, 1]], "triangles": [[0, 1, 2]], "groups": )" + groups +
                  "}}");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(bad(R"([{"name": "a", "edges": [[0, 3]]}])"), "/mesh/groups/0/edges/0/1: node index 3 out of range [0, 3)");
  EXPECT_EQ(bad(R"([{"name": "a", "triangles": [1]}])"), "/mesh/groups/0/triangles/0: triangle index 1 out of range [0, 1)");
  EXPECT_EQ(bad(R"([{"name": "a", "points": [0], "edges": [[0, 1]]}])"),
            "/mesh/groups/0: give exactly one of 'points', 'edges' or 'triangles'");
  EXPECT_EQ(bad(R"([{"name": "", "points": [0]}])"), "/mesh/groups/0/name: a group needs a non-empty name");
  EXPECT_EQ(bad(R"([{"name": "a", "points": []}])"), "/mesh/groups/0: group 'a' is empty");
  EXPECT_EQ(bad(R"([{"points": [0]}])"), "/mesh/groups/0/name: missing");
}

TEST(Selections, FeaturesAndCablePointsTakeASelectionOfOneNode) {
  const Scene s = scene_with(R"("features": [{"group": "tip"}, {"circle": {"center": [0, 0], "radius": 0.5}}],
                                "handles": [{"group": "left"}],
                                "cables": [{"points": [{"group": "tip"}, {"node": 2}]}])");
  ASSERT_EQ(s.features.size(), 2u);
  EXPECT_EQ(s.features[0].nodes[0], 8);
  EXPECT_EQ(s.features[1].nodes[0], 0);
  EXPECT_EQ((*s.actuators_of<Cable>()[0]).points[0].nodes[0], 8);
  EXPECT_EQ(error_of(R"("features": [{"group": "top"}])"),
            "/features/0/group: group selects 3 nodes; a point is one node (select one, e.g. a Gmsh physical point, or "
            "use 'point')");
}

TEST(Selections, ACavityGroupGivesItsLoopInOrderCounterClockwise) {
  const Scene s = scene_with(R"("handles": [{"group": "left"}], "cavities": [{"group": "ring"}])");
  EXPECT_EQ((*s.actuators_of<Cavity>()[0]).nodes, (std::vector<int>{0, 1, 2, 5, 8, 7, 6, 3}));
  const Scene nested = scene_with(R"("cavities": [{"nodes": {"group": "ring"}}])");
  EXPECT_EQ((*nested.actuators_of<Cavity>()[0]).nodes, (*s.actuators_of<Cavity>()[0]).nodes);
  EXPECT_EQ(scene_with(R"("loads": [{"nodes": {"group": "top"}, "traction": [0, -2]}])").loads.size(), 3u);
  EXPECT_EQ(error_of(R"("cavities": [{"group": "top"}])"),
            "/cavities/0/group: group 'top' is not a closed curve: node 6 has 1 of its edges (a closed curve has 2 at "
            "every node)");
  EXPECT_EQ(error_of(R"("cavities": [{"group": "tip"}])"),
            "/cavities/0/group: group 'tip' has no edges: a cavity is a closed curve (a group of dimension 1)");
  EXPECT_EQ(error_of(R"("cavities": [{"group": "ring", "nodes": [0, 1, 2]}])"),
            "/cavities/0: give exactly one of 'nodes' (the loop in order) or 'group' (a closed curve)");
}

TEST(Selections, ACavityAroundAnOutlineHoleFollowsTheHole) {
  const Scene s = parse_scene(R"({"mesh": {"outline": [[0, 0], [3, 0], [3, 2], [0, 2]],
      "holes": [[[1, 0.5], [2, 0.5], [2, 1.5], [1, 1.5]]], "size": 0.2},
      "handles": [{"box": [[-0.01, -0.01], [0.01, 2.01]]}], "cavities": [{"group": "hole0"}]})");
  const std::vector<int>& loop = (*s.actuators_of<Cavity>()[0]).nodes;
  const MeshGroup& hole = s.groups[1];
  ASSERT_EQ(hole.name, "hole0");
  EXPECT_EQ(loop.size(), hole.edges.size()); // a closed curve: as many nodes as edges
  std::vector<int> sorted = loop;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, group_nodes(hole, s.mesh));
  double area = 0.0, perimeter = 0.0;
  for (size_t k = 0; k < loop.size(); ++k) {
    const Eigen::Vector2d a = node(s.mesh.rest, loop[k]), b = node(s.mesh.rest, loop[(k + 1) % loop.size()]);
    area += 0.5 * (a.x() * b.y() - a.y() * b.x());
    perimeter += (b - a).norm();
  }
  EXPECT_NEAR(area, 1.0, 1e-12); // the hole's area, counter-clockwise: consecutive nodes are neighbours
  EXPECT_NEAR(perimeter, 4.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Loads

Eigen::Vector2d total_force(const Scene& s) {
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  for (const Load& l : s.loads) f += l.force;
  return f;
}

TEST(Loads, APointLoadIsSpreadBarycentrically) {
  const Eigen::Vector2d p(1.25, 0.5), f(0.3, -2.0);
  const Scene s = scene_with(R"("loads": [{"point": [1.25, 0.5], "force": [0.3, -2]}])");
  ASSERT_EQ(s.loads.size(), 3u);
  EXPECT_NEAR((total_force(s) - f).norm(), 0.0, 1e-15);
  // The weights w_k = f_k / f reproduce the point: Σ w_k X_k = p (the consistent load of a linear element).
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Load& l : s.loads) {
    const double w = l.force.y() / f.y();
    EXPECT_GT(w, 0.0);
    EXPECT_NEAR(l.force.x(), w * f.x(), 1e-15);
    centroid += w * node(s.mesh.rest, l.node);
  }
  EXPECT_NEAR((centroid - p).norm(), 0.0, 1e-14);
  EXPECT_EQ(error_of(R"("loads": [{"point": [5, 5], "force": [0, 1]}])"),
            "/loads/0/point: point (5, 5) lies outside the mesh");
  // On a node: all of it there.
  const Scene on_node = scene_with(R"("loads": [{"point": [1, 1], "force": [0, 1]}])");
  ASSERT_EQ(on_node.loads.size(), 1u);
  EXPECT_EQ(on_node.loads[0].node, 4);
}

TEST(Loads, ATractionGivesHalfOfEachEdgesShareToEachEnd) {
  const Scene s = scene_with(R"("loads": [{"group": "top", "traction": [0, -2]}])");
  ASSERT_EQ(s.loads.size(), 3u);
  EXPECT_EQ(s.loads[0].node, 6);
  EXPECT_EQ(s.loads[0].force, Eigen::Vector2d(0, -1));
  EXPECT_EQ(s.loads[1].node, 7);
  EXPECT_EQ(s.loads[1].force, Eigen::Vector2d(0, -2));
  EXPECT_EQ(s.loads[2].node, 8);
  EXPECT_EQ(s.loads[2].force, Eigen::Vector2d(0, -1));
  // A triangle group's nodes {0, 1, 3, 4}: only the boundary edges 0-1 and 3-0 carry it.
  const Scene cells = scene_with(R"("loads": [{"group": "cells", "traction": [1, 0]}])");
  EXPECT_EQ(total_force(cells), Eigen::Vector2d(2, 0));
  ASSERT_EQ(cells.loads.size(), 3u);
  EXPECT_EQ(cells.loads[0].force, Eigen::Vector2d(1, 0)); // node 0 is on both edges
  // Over the whole boundary a uniform traction sums to t × perimeter.
  const Scene all = scene_with(R"("loads": [{"boundary": true, "traction": [0.5, 0.25]}])");
  EXPECT_NEAR((total_force(all) - 8.0 * Eigen::Vector2d(0.5, 0.25)).norm(), 0.0, 1e-14);
  // A force on a selection acts on each node.
  const Scene each = scene_with(R"("loads": [{"group": "top", "force": [1, 0]}, {"node": 0, "force": [0, 1]}])");
  EXPECT_EQ(each.loads.size(), 4u);
  EXPECT_EQ(total_force(each), Eigen::Vector2d(3, 1));
}

TEST(Loads, BadLoadsNameTheirPath) {
  EXPECT_EQ(error_of(R"("loads": [{"nodes": [4], "traction": [0, 1]}])"),
            "/loads/0/nodes: no boundary edge has both nodes in the selection: a traction acts on edges of the mesh's "
            "boundary");
  EXPECT_EQ(error_of(R"("loads": [{"group": "top", "force": [0, 1], "traction": [0, 1]}])"),
            "/loads/0: give exactly one of 'force' or 'traction'");
  EXPECT_EQ(error_of(R"("loads": [{"node": 1, "traction": [0, 1]}])"),
            "/loads/0/node: a traction acts on edges: select their nodes with 'group' (or 'nodes', 'box', …)");
  EXPECT_EQ(error_of(R"("loads": [{"traction": [0, 1]}])"),
            "/loads/0: a traction needs the nodes of its edges: 'group' (or 'nodes', 'box', …)");
  EXPECT_EQ(error_of(R"("loads": [{"node": 1, "point": [0, 0], "force": [0, 1]}])"),
            "/loads/0: give exactly one of 'node', 'point', 'nodes' or a selection ('group', 'box', 'circle', 'polygon', "
            "'boundary')");
  EXPECT_EQ(error_of(R"("loads": [{"group": "tpo", "traction": [0, 1]}])").substr(0, 40),
            "/loads/0/group: unknown group 'tpo'; did");
  EXPECT_EQ(error_of(R"("loads": [{"box": [[5, 5], [6, 6]], "force": [0, 1]}])"), "/loads/0/box: box selects no node");
}

TEST(Loads, TheRoundTripKeepsResolvedLoadsAndGroups) {
  const Scene s = scene_with(R"("handles": [{"group": "left"}], "loads": [{"group": "top", "traction": [0, -2]},
                                {"point": [1.25, 0.5], "force": [1, 0]}], "cavities": [{"group": "ring"}])");
  const Scene back = parse_scene(scene_to_json(s));
  ASSERT_EQ(back.loads.size(), s.loads.size());
  for (size_t k = 0; k < s.loads.size(); ++k) {
    EXPECT_EQ(back.loads[k].node, s.loads[k].node);
    EXPECT_EQ(back.loads[k].force, s.loads[k].force);
  }
  ASSERT_EQ(back.groups.size(), s.groups.size());
  for (size_t g = 0; g < s.groups.size(); ++g) {
    EXPECT_EQ(back.groups[g].name, s.groups[g].name);
    EXPECT_EQ(back.groups[g].dim, s.groups[g].dim);
    EXPECT_EQ(back.groups[g].tag, s.groups[g].tag);
    EXPECT_EQ(back.groups[g].points, s.groups[g].points);
    EXPECT_EQ(back.groups[g].edges, s.groups[g].edges);
    EXPECT_EQ(back.groups[g].triangles, s.groups[g].triangles);
  }
  EXPECT_EQ((*back.actuators_of<Cavity>()[0]).nodes, (*s.actuators_of<Cavity>()[0]).nodes);
  EXPECT_EQ(scene_to_json(back), scene_to_json(s));
}

// Uniaxial tension by tractions: a 2 × 1 rectangle pulled by ±t on its ends, held at its center
// node only (so nothing constrains the lateral contraction), no gravity. Linear triangles
// represent the uniform strain exactly; plane strain with Lamé (μ, λ = κ) gives
//   ε_xx = t (λ + 2μ) / (4μ(λ + μ)),  ε_yy = −λ / (λ + 2μ) ε_xx,
// and the neo-Hookean response departs from it by O(ε) relatively (ε ≈ 4e-5 here).
TEST(Loads, TractionPatchTestMatchesSmallStrainElasticity) {
  const double t = 0.1, mu = 1024.0, lambda = 1024.0;
  // Bar of 21 × 11 nodes on [0, 2] × [0, 1]: the center (1, 0.5) is node 10·11 + 5 = 115.
  const Scene s = parse_scene(R"({"mesh": {"bar": {"length": 2, "height": 1, "columns": 21, "rows": 11,
      "origin": [0, 0]}}, "gravity": [0, 0], "features": [],
      "handles": [{"nodes": [115]}],
      "loads": [{"box": [[1.99, -1], [3, 2]], "traction": [0.1, 0]}, {"box": [[-1, -1], [0.01, 2]], "traction": [-0.1, 0]}]})");
  EXPECT_NEAR(total_force(s).norm(), 0.0, 1e-15);
  double right = 0.0;
  for (const Load& l : s.loads) right += std::max(l.force.x(), 0.0);
  EXPECT_NEAR(right, t * 1.0, 1e-14); // t × the edge's length
  const Eigen::Vector2d center = node(s.mesh.rest, 115);
  ASSERT_EQ(center, Eigen::Vector2d(1, 0.5));

  const Model model = build_model(s);
  StaticsWorkspace ws(model);
  Eigen::VectorXd x = model.rest;
  NewtonSettings settings;
  const NewtonReport r = solve_statics(model, s.control, x, ws, settings);
  ASSERT_TRUE(r.converged) << r.message;
  const double exx = t * (lambda + 2 * mu) / (4 * mu * (lambda + mu));
  const double eyy = -lambda / (lambda + 2 * mu) * exx;
  const Eigen::Vector2d xc = node(x, 115);
  // Held at one node, the body may still turn a little about it (only the stress resists a turn,
  // so Newton's residual tolerance leaves θ ~ 1e-5): remove the best-fitting small rotation θ·X⊥.
  double num = 0.0, den = 0.0;
  for (int i = 0; i < s.mesh.num_nodes(); ++i) {
    const Eigen::Vector2d X = node(s.mesh.rest, i) - center, perp(-X.y(), X.x());
    const Eigen::Vector2d u = node(x, i) - xc - X - Eigen::Vector2d(exx * X.x(), eyy * X.y());
    num += u.dot(perp), den += X.squaredNorm();
  }
  const double theta = num / den;
  EXPECT_LT(std::abs(theta), 1e-3);
  double worst = 0.0;
  for (int i = 0; i < s.mesh.num_nodes(); ++i) {
    const Eigen::Vector2d X = node(s.mesh.rest, i) - center, perp(-X.y(), X.x());
    const Eigen::Vector2d u = node(x, i) - xc - X - theta * perp;
    const Eigen::Vector2d expected(exx * X.x(), eyy * X.y());
    worst = std::max(worst, (u - expected).norm());
  }
  // |X| ≤ 1.12 and ε ≈ 4e-5: 1% of the largest displacement, well above O(ε²) and the solver's
  // tolerance, well below a wrong traction (a factor 2 in t·ℓ/2 would be off by 100%).
  EXPECT_LT(worst, 1e-2 * exx) << "largest deviation from the uniform strain field, ε_xx = " << exx << ", θ = " << theta;
}

} // namespace
} // namespace softmanip
