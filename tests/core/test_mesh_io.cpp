// Gmsh meshes in and out: MSH 2.2 and 4.1 files (ASCII and binary, written here by the Gmsh API),
// a hand-written file with clockwise, unused and ignored parts, bad files, outlines, and the
// MSH 4.1 writer read back.

#include "softmanip/mesh_io.hpp"
#include "softmanip/scene.hpp"

#include <gmsh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

namespace softmanip {
namespace {

namespace fs = std::filesystem;

fs::path test_root() { return fs::temp_directory_path() / ("softmanip-mesh-io-" + std::to_string(::getpid())); }

/// A fresh folder for this test's files (all removed when the tests end).
fs::path test_dir(const std::string& name) {
  const fs::path dir = test_root() / name;
  fs::create_directories(dir);
  return dir;
}

struct RemoveTestFiles : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(test_root(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const remove_test_files = ::testing::AddGlobalTestEnvironment(new RemoveTestFiles);

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// A unit square with a square hole meshed by Gmsh itself (not through softmanip) and written in
/// the given MSH version and encoding, with physical groups: surface "body", curve "top", point
/// "corner" and an unnamed curve group of tag 7 (the left side).
void write_gmsh_fixture(const fs::path& path, double version, bool binary) {
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("fixture");
  const double h = 0.2;
  const int p1 = gmsh::model::geo::addPoint(0, 0, 0, h), p2 = gmsh::model::geo::addPoint(1, 0, 0, h);
  const int p3 = gmsh::model::geo::addPoint(1, 1, 0, h), p4 = gmsh::model::geo::addPoint(0, 1, 0, h);
  const int bottom = gmsh::model::geo::addLine(p1, p2), right = gmsh::model::geo::addLine(p2, p3);
  const int top = gmsh::model::geo::addLine(p3, p4), left = gmsh::model::geo::addLine(p4, p1);
  const int loop = gmsh::model::geo::addCurveLoop({bottom, right, top, left});
  const int surface = gmsh::model::geo::addPlaneSurface({loop});
  gmsh::model::geo::synchronize();
  gmsh::model::setPhysicalName(2, gmsh::model::addPhysicalGroup(2, {surface}, 1), "body");
  gmsh::model::setPhysicalName(1, gmsh::model::addPhysicalGroup(1, {top}, 3), "top");
  gmsh::model::addPhysicalGroup(1, {left}, 7); // unnamed
  gmsh::model::setPhysicalName(0, gmsh::model::addPhysicalGroup(0, {p3}, 4), "corner");
  gmsh::model::mesh::generate(2);
  gmsh::option::setNumber("Mesh.MshFileVersion", version);
  gmsh::option::setNumber("Mesh.Binary", binary ? 1 : 0);
  gmsh::write(path.string());
  gmsh::finalize();
}

const MeshGroup* find(const ImportedMesh& m, const std::string& name) {
  for (const MeshGroup& g : m.groups)
    if (g.name == name) return &g;
  return nullptr;
}

double total_area(const Mesh& mesh) {
  double a = 0.0;
  for (const auto& t : mesh.triangles) a += signed_area(mesh.rest, t);
  return a;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(GmshFiles, AllFourEncodingsGiveTheSameMeshAndGroups) {
  const fs::path dir = test_dir("encodings");
  std::vector<ImportedMesh> meshes;
  for (const double version : {2.2, 4.1})
    for (const bool binary : {false, true}) {
      const fs::path file = dir / ("square-" + std::to_string(version).substr(0, 3) + (binary ? "-bin" : "") + ".msh");
      write_gmsh_fixture(file, version, binary);
      meshes.push_back(read_gmsh_file(file.string()));
    }
  const ImportedMesh& m = meshes[0];
  ASSERT_GT(m.mesh.num_triangles(), 20);
  EXPECT_NEAR(total_area(m.mesh), 1.0, 1e-12);
  for (const auto& t : m.mesh.triangles) EXPECT_GT(signed_area(m.mesh.rest, t), 0.0);
  // Groups keep their names; the unnamed one is "dim1_tag7"; lines and points define them.
  ASSERT_NE(find(m, "body"), nullptr);
  EXPECT_EQ(find(m, "body")->dim, 2);
  EXPECT_EQ(find(m, "body")->triangles.size(), m.mesh.triangles.size());
  ASSERT_NE(find(m, "top"), nullptr);
  EXPECT_EQ(find(m, "top")->dim, 1);
  double top_length = 0.0;
  for (const auto& e : find(m, "top")->edges) {
    EXPECT_DOUBLE_EQ(node(m.mesh.rest, e[0]).y(), 1.0);
    EXPECT_DOUBLE_EQ(node(m.mesh.rest, e[1]).y(), 1.0);
    top_length += (node(m.mesh.rest, e[1]) - node(m.mesh.rest, e[0])).norm();
  }
  EXPECT_NEAR(top_length, 1.0, 1e-12);
  ASSERT_NE(find(m, "dim1_tag7"), nullptr);
  EXPECT_EQ(find(m, "dim1_tag7")->tag, 7);
  ASSERT_NE(find(m, "corner"), nullptr);
  ASSERT_EQ(find(m, "corner")->points.size(), 1u);
  EXPECT_EQ(Eigen::Vector2d(node(m.mesh.rest, find(m, "corner")->points[0])), Eigen::Vector2d(1, 1));
  EXPECT_EQ(m.ignored_elements, 0);
  for (size_t k = 1; k < meshes.size(); ++k) {
    SCOPED_TRACE("encoding " + std::to_string(k));
    // ASCII files hold 16 significant digits, binary ones every bit: equal up to the last digit,
    // and bitwise between files of one encoding.
    EXPECT_LE((meshes[k].mesh.rest - m.mesh.rest).lpNorm<Eigen::Infinity>(), 1e-15);
    if (k >= 2) {
      EXPECT_EQ(meshes[k].mesh.rest, meshes[k - 2].mesh.rest);
    }
    EXPECT_EQ(meshes[k].mesh.triangles, m.mesh.triangles);
    ASSERT_EQ(meshes[k].groups.size(), m.groups.size());
    for (size_t g = 0; g < m.groups.size(); ++g) {
      EXPECT_EQ(meshes[k].groups[g].name, m.groups[g].name);
      EXPECT_EQ(meshes[k].groups[g].edges, m.groups[g].edges);
      EXPECT_EQ(meshes[k].groups[g].points, m.groups[g].points);
      EXPECT_EQ(meshes[k].groups[g].triangles, m.groups[g].triangles);
    }
  }
}

// Node tags 10…40 used by triangles, 50 and 99 only by a quadrangle; triangle 2 is clockwise.
const char* const kHandWritten = R"($MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
1
1 5 "bottom"
$EndPhysicalNames
$Nodes
6
40 0 1 0
10 0 0 0
99 5 5 0
20 1 0 0
30 1 1 0
50 2 0 0
$EndNodes
$Elements
4
1 2 2 7 1 10 20 30
2 2 2 7 1 10 40 30
3 1 2 5 2 10 20
4 3 2 8 3 20 50 99 30
$EndElements
)";

TEST(GmshFiles, RenumbersCompactlyReorientsAndCountsIgnoredElements) {
  const fs::path file = test_dir("hand") / "hand.msh";
  write_file(file, kHandWritten);
  const ImportedMesh m = read_gmsh_file(file.string());
  // Only the nodes of triangles, in increasing tag: 10, 20, 30, 40 → 0, 1, 2, 3.
  ASSERT_EQ(m.mesh.num_nodes(), 4);
  EXPECT_EQ(Eigen::Vector2d(node(m.mesh.rest, 0)), Eigen::Vector2d(0, 0));
  EXPECT_EQ(Eigen::Vector2d(node(m.mesh.rest, 1)), Eigen::Vector2d(1, 0));
  EXPECT_EQ(Eigen::Vector2d(node(m.mesh.rest, 2)), Eigen::Vector2d(1, 1));
  EXPECT_EQ(Eigen::Vector2d(node(m.mesh.rest, 3)), Eigen::Vector2d(0, 1));
  ASSERT_EQ(m.mesh.num_triangles(), 2);
  EXPECT_EQ(m.mesh.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(m.mesh.triangles[1], (std::array<int, 3>{0, 2, 3})); // given clockwise as 10 40 30
  EXPECT_EQ(m.reoriented, 1);
  EXPECT_EQ(m.ignored_elements, 1);
  EXPECT_NE(m.ignored_summary.find("type 3"), std::string::npos) << m.ignored_summary;
  ASSERT_NE(find(m, "bottom"), nullptr);
  EXPECT_EQ(find(m, "bottom")->edges, (std::vector<std::array<int, 2>>{{0, 1}}));
  ASSERT_NE(find(m, "dim2_tag7"), nullptr);
  EXPECT_EQ(find(m, "dim2_tag7")->triangles, (std::vector<int>{0, 1}));
  EXPECT_EQ(find(m, "dim2_tag8"), nullptr); // the quadrangle's group has no element softmanip uses
}

TEST(GmshFiles, ASceneNotesIgnoredElementsAndReorientedTriangles) {
  const fs::path dir = test_dir("scene-notes");
  write_file(dir / "hand.msh", kHandWritten);
  write_file(dir / "scene.json", R"({"mesh": {"file": "hand.msh"}, "handles": [{"group": "bottom"}]})");
  const Scene s = load_scene((dir / "scene.json").string());
  EXPECT_EQ(s.mesh_file, (dir / "hand.msh").string());
  ASSERT_EQ(s.warnings.size(), 2u);
  EXPECT_NE(s.warnings[0].find("ignored 1 elements"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[1].find("reoriented 1 clockwise"), std::string::npos) << s.warnings[1];
  ASSERT_EQ(s.handles.size(), 1u);
  EXPECT_EQ(s.handles[0].nodes, (std::vector<int>{0, 1}));
  // The round trip writes the mesh explicitly with its groups and reads back equal.
  const Scene again = parse_scene(scene_to_json(s));
  EXPECT_EQ(again.mesh.rest, s.mesh.rest);
  EXPECT_EQ(again.mesh.triangles, s.mesh.triangles);
  ASSERT_EQ(again.groups.size(), s.groups.size());
  for (size_t g = 0; g < s.groups.size(); ++g) EXPECT_EQ(again.groups[g].name, s.groups[g].name);
  EXPECT_TRUE(again.warnings.empty());
}

TEST(GmshFiles, BadFilesAreInputErrorsNamingTheFile) {
  const fs::path dir = test_dir("bad");
  const auto read = [](const fs::path& p) { return error_of([&] { read_gmsh_file(p.string()); }); };
  const std::string missing = (dir / "missing.msh").string();
  EXPECT_EQ(read(missing), missing + ": cannot read file: no such file");
  fs::create_directories(dir / "folder.msh");
  EXPECT_EQ(read(dir / "folder.msh"), (dir / "folder.msh").string() + ": cannot read file: it is a directory");
  write_file(dir / "notes.txt", kHandWritten);
  EXPECT_NE(read(dir / "notes.txt").find("expected the extension .msh"), std::string::npos);
  // Not a mesh: never handed to Gmsh (which would run it as a .geo script).
  write_file(dir / "script.msh", "Point(1) = {0, 0, 0};\n");
  EXPECT_EQ(read(dir / "script.msh"),
            (dir / "script.msh").string() + ": not a Gmsh MSH file (it does not start with $MeshFormat)");
  write_file(dir / "empty.msh", "");
  EXPECT_NE(read(dir / "empty.msh").find("does not start with $MeshFormat"), std::string::npos);
  // Truncated: Gmsh's own complaint, with the file name in front.
  write_file(dir / "truncated.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 3\n");
  const std::string truncated = read(dir / "truncated.msh");
  EXPECT_EQ(truncated.rfind((dir / "truncated.msh").string() + ": Gmsh cannot read the mesh: ", 0), 0u) << truncated;
  // Only lines: no body.
  write_file(dir / "lines.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n2\n1 0 0 0\n2 1 0 0\n$EndNodes\n"
                                "$Elements\n1\n1 1 2 1 1 1 2\n$EndElements\n");
  const std::string lines = read(dir / "lines.msh");
  EXPECT_NE(lines.find("no linear triangles"), std::string::npos) << lines;
  EXPECT_NE(lines.find("1 of type 1"), std::string::npos) << lines;
  // A zero-area triangle, named by its index and element tag.
  write_file(dir / "flat.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 2 0 0\n"
                               "$EndNodes\n$Elements\n2\n1 2 2 1 1 1 2 3\n9 2 2 1 1 1 2 4\n$EndElements\n");
  EXPECT_EQ(read(dir / "flat.msh"),
            (dir / "flat.msh").string() + ": triangle 1 (element tag 9) has zero area (0)");
  // Not planar.
  write_file(dir / "tilted.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0.5\n"
                                 "$EndNodes\n$Elements\n1\n1 2 2 1 1 1 2 3\n$EndElements\n");
  EXPECT_NE(read(dir / "tilted.msh").find("not planar: node tag 3"), std::string::npos);
}

TEST(GmshFiles, SceneErrorsAreAtMeshFile) {
  const fs::path dir = test_dir("scene-errors");
  write_file(dir / "scene.json", R"({"mesh": {"file": "nothing.msh"}})");
  const std::string e = error_of([&] { load_scene((dir / "scene.json").string()); });
  EXPECT_EQ(e, "/mesh/file: " + (dir / "nothing.msh").string() + ": cannot read file: no such file");
  EXPECT_EQ(error_of([] { parse_scene(R"({"mesh": {"file": 3}})"); }), "/mesh/file: expected a string, got number");
  EXPECT_EQ(error_of([] { parse_scene(R"({"mesh": {"file": "a.msh", "bar": {}}})"); }),
            "/mesh: give one of 'bar', 'vertices' and 'triangles', 'file' or 'outline', not several");
}

TEST(GmshFiles, ConcurrentReadsFromSeveralThreadsAgree) {
  const fs::path file = test_dir("threads") / "square.msh";
  write_gmsh_fixture(file, 4.1, false);
  const ImportedMesh reference = read_gmsh_file(file.string());
  std::vector<ImportedMesh> results(4);
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&, k] {
      results[k] = k % 2 ? read_gmsh_file(file.string())
                         : mesh_outline(Outline{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {}, 0.1}, "/mesh");
    });
  for (auto& t : threads) t.join();
  const ImportedMesh outline = mesh_outline(Outline{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {}, 0.1}, "/mesh");
  for (int k = 0; k < 4; ++k) {
    const ImportedMesh& expected = k % 2 ? reference : outline;
    EXPECT_EQ(results[k].mesh.rest, expected.mesh.rest);
    EXPECT_EQ(results[k].mesh.triangles, expected.mesh.triangles);
  }
}

// ---------------------------------------------------------------------------------------------
// Outlines

Outline plate_with_holes(double h) {
  Outline o;
  o.outline = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  o.holes = {{{0.3, 0.3}, {0.7, 0.3}, {0.7, 0.7}, {0.3, 0.7}}, {{1.3, 0.3}, {1.7, 0.5}, {1.3, 0.7}}};
  o.size = h;
  return o;
}

TEST(Outlines, MeshWithHolesHasTheRightAreaGroupsAndEdgeLength) {
  const double h = 0.08;
  const ImportedMesh m = mesh_outline(plate_with_holes(h), "/mesh");
  const double area = 2.0 - 0.16 - 0.08;
  EXPECT_NEAR(total_area(m.mesh), area, 1e-12);
  // About 2A/(√3/4 h²) triangles (the estimate the size check uses), within a factor 2.
  const double estimate = 2.0 * area / (std::sqrt(3.0) / 4.0 * h * h);
  EXPECT_GT(m.mesh.num_triangles(), 0.5 * estimate);
  EXPECT_LT(m.mesh.num_triangles(), 2.0 * estimate);
  ASSERT_EQ(m.groups.size(), 3u);
  EXPECT_EQ(m.groups[0].name, "outline");
  EXPECT_EQ(m.groups[1].name, "hole0");
  EXPECT_EQ(m.groups[2].name, "hole1");
  double perimeter = 0.0, mean_edge = 0.0;
  for (const auto& e : m.groups[0].edges) perimeter += (node(m.mesh.rest, e[1]) - node(m.mesh.rest, e[0])).norm();
  EXPECT_NEAR(perimeter, 6.0, 1e-12);
  for (const auto& e : m.groups[0].edges) mean_edge += (node(m.mesh.rest, e[1]) - node(m.mesh.rest, e[0])).norm();
  mean_edge /= m.groups[0].edges.size();
  EXPECT_GT(mean_edge, 0.7 * h);
  EXPECT_LT(mean_edge, 1.05 * h);
  // Every hole edge lies on its hole's boundary: the hole groups are the mesh's inner boundary.
  const auto boundary = mesh_boundary_edges(m.mesh);
  EXPECT_EQ(boundary.size(), m.groups[0].edges.size() + m.groups[1].edges.size() + m.groups[2].edges.size());
}

TEST(Outlines, SameInputGivesTheSameMeshBitForBit) {
  const ImportedMesh a = mesh_outline(plate_with_holes(0.05), "/mesh");
  const ImportedMesh b = mesh_outline(plate_with_holes(0.05), "/mesh");
  EXPECT_EQ(a.mesh.rest, b.mesh.rest); // Eigen ==: every coordinate bitwise equal (no NaN here)
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(gmsh_text(a.mesh, a.groups), gmsh_text(b.mesh, b.groups));
}

TEST(Outlines, BadOutlinesNameTheirPath) {
  const auto mesh = [](const std::string& j) { return error_of([&] { parse_scene(R"({"mesh": )" + j + "}"); }); };
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0]], "size": 0.1})"),
            "/mesh/outline: a polygon needs at least 3 vertices, got 2");
  EXPECT_NE(mesh(R"({"outline": [[0, 0], [1, 1], [1, 0], [0, 1]], "size": 0.1})")
                .find("/mesh/outline: the polygon intersects itself"),
            std::string::npos);
  EXPECT_NE(mesh(R"({"outline": [[0, 0], [1, 0], [1, 0], [0, 1]], "size": 0.1})")
                .find("/mesh/outline/2: vertex (1, 0) repeats the one before it"),
            std::string::npos);
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [2, 0]], "size": 0.1})"),
            "/mesh/outline: the polygon intersects itself: edge 0 (0, 0)-(1, 0) meets edge 2 (2, 0)-(0, 0)");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]], "holes": [[[2, 2], [3, 2], [2, 3]]], "size": 0.1})"),
            "/mesh/holes/0: the hole lies outside the outline (its vertex (2, 2) is outside)");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]], "holes": [[[0.1, 0.1], [2, 0.1], [0.1, 0.2]]], "size": 0.1})"),
            "/mesh/holes/0: the hole touches or crosses the outline");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [4, 0], [4, 4], [0, 4]], "holes": [[[1, 1], [2, 1], [2, 2], [1, 2]],
                 [[1.5, 1.5], [3, 1.5], [3, 3], [1.5, 3]]], "size": 0.5})"),
            "/mesh/holes/1: the hole overlaps hole 0");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]], "holes": [[[0.1, 0.1], [0.2, 0.1]]], "size": 0.1})"),
            "/mesh/holes/0: a polygon needs at least 3 vertices, got 2");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]], "size": 0})"), "/mesh/size: must be positive, got 0");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]]})"),
            "/mesh/size: missing (the target edge length of the outline's mesh)");
  const std::string tiny = mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]], "size": 1e-5})");
  EXPECT_EQ(tiny.rfind("/mesh/size: size 1e-05 would give about 2.3094e+10 triangles", 0), 0u) << tiny;
  EXPECT_NE(tiny.find("choose a size of at least"), std::string::npos);
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [0, 1]], "holes": [], "size": 0.5, "bar": {}})"),
            "/mesh: give one of 'bar', 'vertices' and 'triangles', 'file' or 'outline', not several");
  EXPECT_EQ(mesh(R"({"bar": {}, "size": 0.5})"), "/mesh/size: 'size' belongs to 'outline'");
}

TEST(Outlines, AClosedRingAndEitherOrientationAreAccepted) {
  const ImportedMesh ccw = mesh_outline(Outline{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {}, 0.25}, "/mesh");
  const ImportedMesh ring = mesh_outline(Outline{{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}}, {}, 0.25}, "/mesh");
  const ImportedMesh cw = mesh_outline(Outline{{{0, 0}, {0, 1}, {1, 1}, {1, 0}}, {}, 0.25}, "/mesh");
  EXPECT_EQ(ring.mesh.rest, ccw.mesh.rest);
  EXPECT_NEAR(total_area(cw.mesh), 1.0, 1e-12);
  for (const auto& t : cw.mesh.triangles) EXPECT_GT(signed_area(cw.mesh.rest, t), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Writing

TEST(GmshWriter, ReadingTheWrittenFileGivesTheSameMeshAndGroups) {
  ImportedMesh m = mesh_outline(plate_with_holes(0.1), "/mesh");
  // Overlapping groups of every dimension: elements in several groups, a group with no tag.
  MeshGroup corner{"corner", 0, 0, {m.groups[0].edges[0][0]}, {}, {}};
  MeshGroup left{"left-triangles", 2, 9, {}, {}, {0, 1, 2}};
  MeshGroup some{"some", 2, 0, {}, {}, {1, 2, 3, 4}};
  MeshGroup first_edges{"first edges", 1, 0, {}, {m.groups[0].edges[0], m.groups[0].edges[1]}, {}};
  m.groups.push_back(corner);
  m.groups.push_back(left);
  m.groups.push_back(some);
  m.groups.push_back(first_edges);
  const fs::path file = test_dir("writer") / "written.msh";
  write_file(file, gmsh_text(m.mesh, m.groups));
  const ImportedMesh back = read_gmsh_file(file.string());
  EXPECT_EQ(back.mesh.rest, m.mesh.rest);
  EXPECT_EQ(back.mesh.triangles, m.mesh.triangles);
  EXPECT_EQ(back.reoriented, 0);
  EXPECT_EQ(back.ignored_elements, 0);
  ASSERT_EQ(back.groups.size(), m.groups.size());
  for (const MeshGroup& g : m.groups) {
    SCOPED_TRACE(g.name);
    const MeshGroup* b = find(back, g.name);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->dim, g.dim);
    EXPECT_EQ(group_nodes(*b, back.mesh), group_nodes(g, m.mesh));
    auto sorted = [](std::vector<std::array<int, 2>> e) { return std::sort(e.begin(), e.end()), e; };
    EXPECT_EQ(sorted(b->edges), sorted(g.edges));
    EXPECT_EQ(b->triangles, g.triangles);
    if (g.tag > 0) {
      EXPECT_EQ(b->tag, g.tag);
    }
  }
}

} // namespace
} // namespace softmanip
