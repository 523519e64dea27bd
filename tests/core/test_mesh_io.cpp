// Gmsh meshes in and out: MSH 2.2 and 4.1 files (ASCII and binary, written here by the Gmsh API),
// read by softmanip's reader and compared with what Gmsh's own reader makes of the same files; a
// hand-written file with clockwise, unused and ignored parts; bad files; outlines; and the MSH 4.1
// writer read back.

#include "softmanip/io/mesh_io.hpp"
#include "softmanip/core/scene.hpp"
#include "test_util.hpp"

#include <gmsh.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace softmanip {
namespace {

namespace fs = std::filesystem;
using test::slurp;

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

/// Variants of the Gmsh-written fixture.
struct Fixture {
  bool save_all = false;            ///< Mesh.SaveAll: also the elements of entities in no physical group
  bool parametric = false;          ///< Mesh.SaveParametric: 4.1 node blocks with parametric coordinates
  bool curve_in_two_groups = false; ///< the left side in physical groups 7 and 8
  bool quads = false;               ///< a second, recombined square of quadrangles in group 9
};

/// A unit square meshed by Gmsh itself (not through softmanip) and written in the given MSH
/// version and encoding, with physical groups: surface "body", curve "top", point "corner" and an
/// unnamed curve group of tag 7 (the left side).
void write_gmsh_fixture(const fs::path& path, double version, bool binary, const Fixture& f = {}) {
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
  int quads = 0;
  if (f.quads) {
    const int q1 = gmsh::model::geo::addPoint(2, 0, 0, h), q2 = gmsh::model::geo::addPoint(3, 0, 0, h);
    const int q3 = gmsh::model::geo::addPoint(3, 1, 0, h), q4 = gmsh::model::geo::addPoint(2, 1, 0, h);
    const int l1 = gmsh::model::geo::addLine(q1, q2), l2 = gmsh::model::geo::addLine(q2, q3);
    const int l3 = gmsh::model::geo::addLine(q3, q4), l4 = gmsh::model::geo::addLine(q4, q1);
    quads = gmsh::model::geo::addPlaneSurface({gmsh::model::geo::addCurveLoop({l1, l2, l3, l4})});
    gmsh::model::geo::mesh::setRecombine(2, quads);
  }
  gmsh::model::geo::synchronize();
  gmsh::model::setPhysicalName(2, gmsh::model::addPhysicalGroup(2, {surface}, 1), "body");
  gmsh::model::setPhysicalName(1, gmsh::model::addPhysicalGroup(1, {top}, 3), "top");
  gmsh::model::addPhysicalGroup(1, {left}, 7); // unnamed
  if (f.curve_in_two_groups) gmsh::model::setPhysicalName(1, gmsh::model::addPhysicalGroup(1, {left}, 8), "left");
  gmsh::model::setPhysicalName(0, gmsh::model::addPhysicalGroup(0, {p3}, 4), "corner");
  if (f.quads) gmsh::model::setPhysicalName(2, gmsh::model::addPhysicalGroup(2, {quads}, 9), "quads");
  gmsh::model::mesh::generate(2);
  gmsh::option::setNumber("Mesh.MshFileVersion", version);
  gmsh::option::setNumber("Mesh.Binary", binary ? 1 : 0);
  gmsh::option::setNumber("Mesh.SaveAll", f.save_all ? 1 : 0);
  gmsh::option::setNumber("Mesh.SaveParametric", f.parametric ? 1 : 0);
  gmsh::write(path.string());
  gmsh::finalize();
}

/// The mesh of a file as Gmsh's own reader sees it, made into an ImportedMesh the way softmanip did
/// before it had its own reader (linear triangles in element-tag order, nodes in tag order, groups
/// by dimension and tag holding the elements of their entities). The reference that softmanip's
/// reader must match on every file Gmsh writes; only trusted files are given to it.
ImportedMesh gmsh_reference(const fs::path& path) {
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::open(path.string());
  std::vector<std::size_t> node_tags;
  std::vector<double> coord, param;
  gmsh::model::mesh::getNodes(node_tags, coord, param);
  std::map<std::size_t, std::size_t> node_at;
  for (std::size_t k = 0; k < node_tags.size(); ++k) node_at[node_tags[k]] = k;
  struct Element {
    std::size_t tag;
    std::vector<std::size_t> nodes;
  };
  std::vector<Element> triangles;
  std::map<std::pair<int, int>, std::vector<Element>> lines_of, points_of;
  std::map<int, int> ignored;
  gmsh::vectorpair entities;
  gmsh::model::getEntities(entities);
  for (const auto& [dim, tag] : entities) {
    std::vector<int> types;
    std::vector<std::vector<std::size_t>> element_tags, element_nodes;
    gmsh::model::mesh::getElements(types, element_tags, element_nodes, dim, tag);
    for (std::size_t i = 0; i < types.size(); ++i) {
      const std::size_t per = types[i] == 2 ? 3 : types[i] == 1 ? 2 : types[i] == 15 ? 1 : 0;
      if (per == 0) {
        ignored[types[i]] += static_cast<int>(element_tags[i].size());
        continue;
      }
      for (std::size_t e = 0; e < element_tags[i].size(); ++e) {
        Element el{element_tags[i][e], std::vector<std::size_t>(element_nodes[i].begin() + e * per,
                                                                 element_nodes[i].begin() + (e + 1) * per)};
        if (per == 3) triangles.push_back(el);
        else (per == 2 ? lines_of : points_of)[{dim, tag}].push_back(el);
      }
    }
  }
  ImportedMesh out;
  for (const auto& [type, count] : ignored) {
    std::string name;
    int d = 0, order = 0, nn = 0, np = 0;
    std::vector<double> local;
    gmsh::model::mesh::getElementProperties(type, name, d, order, nn, local, np);
    out.ignored_elements += count;
    out.ignored_summary += (out.ignored_summary.empty() ? "" : ", ") + std::to_string(count) + " of type " +
                           std::to_string(type) + " (" + name + ")";
  }
  std::sort(triangles.begin(), triangles.end(), [](const Element& a, const Element& b) { return a.tag < b.tag; });
  std::vector<std::size_t> used;
  for (const Element& t : triangles) used.insert(used.end(), t.nodes.begin(), t.nodes.end());
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::map<std::size_t, int> index_of;
  out.mesh.rest.resize(2 * static_cast<Eigen::Index>(used.size()));
  for (std::size_t i = 0; i < used.size(); ++i) {
    index_of[used[i]] = static_cast<int>(i);
    const double* p = &coord[3 * node_at.at(used[i])];
    node(out.mesh.rest, static_cast<int>(i)) = Eigen::Vector2d(p[0], p[1]);
  }
  std::map<std::size_t, int> triangle_of;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    std::array<int, 3> tri{index_of.at(triangles[t].nodes[0]), index_of.at(triangles[t].nodes[1]),
                           index_of.at(triangles[t].nodes[2])};
    if (signed_area(out.mesh.rest, tri) < 0) {
      std::swap(tri[1], tri[2]);
      ++out.reoriented;
    }
    triangle_of[triangles[t].tag] = static_cast<int>(t);
    out.mesh.triangles.push_back(tri);
  }
  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups);
  for (const auto& [dim, ptag] : groups) {
    if (dim > 2) continue;
    MeshGroup g;
    g.dim = dim;
    g.tag = ptag;
    gmsh::model::getPhysicalName(dim, ptag, g.name);
    if (g.name.empty()) g.name = "dim" + std::to_string(dim) + "_tag" + std::to_string(ptag);
    std::vector<int> group_entities;
    gmsh::model::getEntitiesForPhysicalGroup(dim, ptag, group_entities);
    std::vector<std::pair<std::size_t, std::array<int, 2>>> edges;
    std::vector<std::pair<std::size_t, int>> items;
    for (const int entity : group_entities) {
      if (dim == 2) {
        std::vector<int> types;
        std::vector<std::vector<std::size_t>> element_tags, element_nodes;
        gmsh::model::mesh::getElements(types, element_tags, element_nodes, 2, entity);
        for (std::size_t i = 0; i < types.size(); ++i)
          if (types[i] == 2)
            for (const std::size_t tag : element_tags[i]) items.push_back({tag, triangle_of.at(tag)});
      } else {
        for (const Element& e : (dim == 1 ? lines_of : points_of)[{dim, entity}]) {
          if (dim == 1) edges.push_back({e.tag, {index_of.at(e.nodes[0]), index_of.at(e.nodes[1])}});
          else items.push_back({e.tag, index_of.at(e.nodes[0])});
        }
      }
    }
    std::sort(edges.begin(), edges.end());
    std::sort(items.begin(), items.end());
    for (const auto& e : edges) g.edges.push_back(e.second);
    for (const auto& item : items) (dim == 0 ? g.points : g.triangles).push_back(item.second);
    if (!g.points.empty() || !g.edges.empty() || !g.triangles.empty()) out.groups.push_back(std::move(g));
  }
  gmsh::finalize();
  return out;
}

/// Two imported meshes are the same: coordinates bitwise, triangles, counts, groups in order.
void expect_same_mesh(const ImportedMesh& a, const ImportedMesh& b) {
  EXPECT_EQ(a.mesh.rest, b.mesh.rest);
  EXPECT_EQ(a.mesh.triangles, b.mesh.triangles);
  EXPECT_EQ(a.reoriented, b.reoriented);
  EXPECT_EQ(a.ignored_elements, b.ignored_elements);
  EXPECT_EQ(a.ignored_summary, b.ignored_summary);
  ASSERT_EQ(a.groups.size(), b.groups.size());
  for (std::size_t g = 0; g < a.groups.size(); ++g) {
    SCOPED_TRACE(a.groups[g].name);
    EXPECT_EQ(a.groups[g].name, b.groups[g].name);
    EXPECT_EQ(a.groups[g].dim, b.groups[g].dim);
    EXPECT_EQ(a.groups[g].tag, b.groups[g].tag);
    EXPECT_EQ(a.groups[g].points, b.groups[g].points);
    EXPECT_EQ(a.groups[g].edges, b.groups[g].edges);
    EXPECT_EQ(a.groups[g].triangles, b.groups[g].triangles);
  }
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

TEST(GmshFiles, SoftmanipsReaderMatchesGmshsOnEveryFileGmshWrites) {
  const fs::path dir = test_dir("reference");
  std::vector<fs::path> files = {fs::path(SOFTMANIP_SOURCE_DIR) / "scenes" / "plate-holes.msh"};
  write_file(dir / "hand.msh", kHandWritten);
  files.push_back(dir / "hand.msh");
  const std::vector<std::pair<std::string, Fixture>> variants = {
      {"plain", {}}, {"save-all", {true, false, false, false}}, {"parametric", {false, true, false, false}},
      {"quads", {false, false, false, true}}};
  for (const double version : {2.2, 4.1})
    for (const bool binary : {false, true})
      for (const auto& [name, fixture] : variants) {
        if (fixture.parametric && version < 4) continue; // MSH 2's $ParametricNodes: not read (below)
        files.push_back(dir / (name + "-" + std::to_string(version).substr(0, 3) + (binary ? "-bin" : "") + ".msh"));
        write_gmsh_fixture(files.back(), version, binary, fixture);
      }
  write_gmsh_fixture(dir / "parametric.msh", 2.2, false, variants[2].second);
  EXPECT_NE(error_of([&] { read_gmsh_file((dir / "parametric.msh").string()); })
                .find(": $ParametricNodes, line 10: softmanip does not read $ParametricNodes sections"),
            std::string::npos);
  // softmanip's own writer, on an outline's mesh and on the shipped file's mesh and groups.
  const ImportedMesh outline =
      mesh_outline(Outline{{{0, 0}, {2, 0}, {2, 1}, {0, 1}}, {{{0.8, 0.3}, {1.2, 0.3}, {1.2, 0.7}, {0.8, 0.7}}}, 0.1},
                   "/mesh");
  write_file(dir / "outline.msh", gmsh_text(outline.mesh, outline.groups));
  files.push_back(dir / "outline.msh");
  const ImportedMesh plate = read_gmsh_file(files[0].string());
  write_file(dir / "plate-written.msh", gmsh_text(plate.mesh, plate.groups));
  files.push_back(dir / "plate-written.msh");
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.filename().string());
    const ImportedMesh ours = read_gmsh_file(f.string());
    expect_same_mesh(ours, gmsh_reference(f));
    EXPECT_GT(ours.mesh.num_triangles(), 1);
  }
  // The comparison covers groups of every dimension, ignored elements and reoriented triangles.
  EXPECT_EQ(plate.groups.size(), 8u);
  EXPECT_EQ(read_gmsh_file((dir / "quads-4.1-bin.msh").string()).ignored_summary.find("of type 3 (Quadrilateral 4)") !=
                std::string::npos,
            true);
  EXPECT_EQ(read_gmsh_file((dir / "hand.msh").string()).reoriented, 1);
}

TEST(GmshFiles, TheShippedMeshHasItsKnownCountsAndReadsBackFromTheWriter) {
  const ImportedMesh m = read_gmsh_file(SOFTMANIP_SOURCE_DIR "/scenes/plate-holes.msh");
  EXPECT_EQ(m.mesh.num_nodes(), 402);
  std::map<std::string, std::size_t> sizes;
  for (const MeshGroup& g : m.groups) sizes[g.name] = g.points.size() + g.edges.size() + g.triangles.size();
  EXPECT_EQ(sizes.size(), 8u);
  EXPECT_EQ(sizes["plate"], static_cast<std::size_t>(m.mesh.num_triangles()));
  EXPECT_EQ(sizes["tip"], 1u);
  EXPECT_EQ(sizes["bottom"], 25u); // 2 / 0.08
  EXPECT_EQ(sizes["top"], 25u);
  EXPECT_EQ(sizes["left"], sizes["right"]);
  EXPECT_EQ(Eigen::Vector2d(node(m.mesh.rest, find(m, "tip")->points[0])), Eigen::Vector2d(2, 1));
  EXPECT_GT(sizes["left"], 10u);
  // A 2 × 1 plate less two holes of radius 0.2, their arcs cut into chords of about 0.08.
  EXPECT_NEAR(total_area(m.mesh), 2.0 - 2 * M_PI * 0.04, 0.01);
  // softmanip's writer and reader round trip it exactly.
  const ImportedMesh back = read_gmsh_data(gmsh_text(m.mesh, m.groups), "written.msh");
  expect_same_mesh(back, m);
}

TEST(GmshFiles, ACurveInTwoGroupsIsOneEdgePerLineElementInEveryEncoding) {
  const fs::path dir = test_dir("two-groups");
  std::vector<ImportedMesh> meshes;
  Fixture f;
  f.curve_in_two_groups = true;
  for (const double version : {2.2, 4.1})
    for (const bool binary : {false, true}) {
      const fs::path file = dir / ("left-" + std::to_string(version).substr(0, 3) + (binary ? "-bin" : "") + ".msh");
      write_gmsh_fixture(file, version, binary, f);
      meshes.push_back(read_gmsh_file(file.string()));
      if (version == 2.2 && !binary) {
        // Gmsh lists each line of the left side twice in MSH 2.2 (once per group), and its own
        // reader keeps both copies: every edge twice in both groups.
        const ImportedMesh gmsh = gmsh_reference(file);
        ASSERT_NE(find(gmsh, "left"), nullptr);
        EXPECT_EQ(find(gmsh, "left")->edges.size(), 2 * find(meshes.back(), "left")->edges.size());
      }
    }
  for (const ImportedMesh& m : meshes) {
    const MeshGroup *a = find(m, "left"), *b = find(m, "dim1_tag7");
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(a->edges, b->edges);
    EXPECT_EQ(a->edges, find(meshes[0], "left")->edges);
    const std::set<std::array<int, 2>> distinct(a->edges.begin(), a->edges.end());
    EXPECT_EQ(distinct.size(), a->edges.size());
    double length = 0.0;
    for (const auto& e : a->edges) length += (node(m.mesh.rest, e[1]) - node(m.mesh.rest, e[0])).norm();
    EXPECT_NEAR(length, 1.0, 1e-12);
    EXPECT_EQ(m.mesh.triangles, meshes[0].mesh.triangles);
  }
  // `softmanip mesh` writes each edge once: Gmsh's reader sees one line element per edge in it.
  write_file(dir / "written.msh", gmsh_text(meshes[0].mesh, meshes[0].groups));
  const ImportedMesh written = gmsh_reference(dir / "written.msh");
  EXPECT_EQ(find(written, "left")->edges.size(), find(meshes[0], "left")->edges.size());
  EXPECT_EQ(find(written, "dim1_tag7")->edges.size(), find(meshes[0], "left")->edges.size());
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
  // Truncated: where and what, with the file name in front.
  write_file(dir / "truncated.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 3\n");
  EXPECT_EQ(read(dir / "truncated.msh"), (dir / "truncated.msh").string() +
                                             ": $Nodes, line 6: the file ends where the largest node tag should be (it "
                                             "is truncated, or a count in the section is wrong)");
  // Not a regular file.
  ASSERT_EQ(::mkfifo((dir / "fifo.msh").c_str(), 0600), 0);
  EXPECT_EQ(read(dir / "fifo.msh"),
            (dir / "fifo.msh").string() + ": cannot read file: it is not a regular file (a device, FIFO or socket)");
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

/// `text` with its first `from` replaced by `to` (which must be there).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// A unit square of two triangles and a bottom group, as MSH 4.1 ASCII (softmanip's writer) and
/// as MSH 2.2 ASCII.
std::string square41() {
  Mesh m;
  m.rest.resize(8);
  m.rest << 0, 0, 1, 0, 1, 1, 0, 1;
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return gmsh_text(m, {MeshGroup{"bottom", 1, 5, {}, {{0, 1}}, {}}});
}
const std::string kSquare22 = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n"
                              "$EndNodes\n$Elements\n3\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 3 4\n3 1 2 5 2 1 2\n$EndElements\n";

TEST(GmshFiles, CorruptFilesAreInputErrorsNamingFileSectionAndLine) {
  const auto error = [](const std::string& text) { return error_of([&] { read_gmsh_data(text, "c.msh"); }); };
  const std::string s41 = square41();
  ASSERT_EQ(read_gmsh_data(s41, "c.msh").mesh.num_triangles(), 2);
  ASSERT_EQ(read_gmsh_data(kSquare22, "c.msh").mesh.num_triangles(), 2);
  const std::size_t elements41 = static_cast<std::size_t>(std::count(s41.begin(), s41.begin() + s41.find("$Elements"), '\n')) + 1;
  const std::string line = "line " + std::to_string(elements41 + 3); // the first triangle's line
  // Node tags in elements: negative, 2³¹, 2³² + 1 (which Gmsh 4.8 read as node 1), zero.
  EXPECT_EQ(error(replaced(s41, "\n1 1 2 3\n", "\n1 -1 2 3\n")),
            "c.msh: $Elements, " + line + ": the node tag \"-1\" is not an integer from 1 to 9223372036854775807");
  EXPECT_EQ(error(replaced(s41, "\n1 1 2 3\n", "\n1 2147483648 2 3\n")),
            "c.msh: $Elements, " + line + ": element 1 refers to node 2147483648, which $Nodes does not define");
  EXPECT_EQ(error(replaced(s41, "\n1 1 2 3\n", "\n1 4294967297 2 3\n")),
            "c.msh: $Elements, " + line + ": element 1 refers to node 4294967297, which $Nodes does not define");
  EXPECT_EQ(error(replaced(kSquare22, "1 2 2 1 1 1 2 3", "1 2 2 1 1 -1 2 3")),
            "c.msh: $Elements, line 13: the node tag \"-1\" is not an integer from 1 to 2147483647");
  EXPECT_EQ(error(replaced(kSquare22, "1 2 2 1 1 1 2 3", "1 2 2 1 1 2147483648 2 3")),
            "c.msh: $Elements, line 13: the node tag \"2147483648\" is not an integer from 1 to 2147483647");
  EXPECT_EQ(error(replaced(kSquare22, "1 2 2 1 1 1 2 3", "1 2 2 1 1 4294967297 2 3")),
            "c.msh: $Elements, line 13: the node tag \"4294967297\" is not an integer from 1 to 2147483647");
  EXPECT_EQ(error(replaced(kSquare22, "1 2 2 1 1 1 2 3", "1 2 2 1 1 0 2 3")),
            "c.msh: $Elements, line 13: the node tag \"0\" is not an integer from 1 to 2147483647");
  EXPECT_EQ(error(replaced(kSquare22, "1 2 2 1 1 1 2 3", "1 2 2 1 1 9 2 3")),
            "c.msh: $Elements, line 13: element 1 refers to node 9, which $Nodes does not define");
  // Repeated tags.
  EXPECT_EQ(error(replaced(kSquare22, "4 0 1 0", "2 0 1 0")),
            "c.msh: $Nodes, line 9: node tag 2 is defined twice (also at line 7)");
  EXPECT_EQ(error(replaced(kSquare22, "3 1 2 5 2 1 2", "1 1 2 5 2 1 2")),
            "c.msh: $Elements, line 15: element tag 1 is used twice (also at line 13)");
  // Coordinates.
  EXPECT_EQ(error(replaced(kSquare22, "3 1 1 0", "3 1e300 1 0")),
            "c.msh: $Nodes, line 8: the x coordinate of node 3, 1e+300, is not a finite number within ±1e150");
  EXPECT_EQ(error(replaced(kSquare22, "3 1 1 0", "3 1 nan 0")),
            "c.msh: $Nodes, line 8: the y coordinate of node 3, nan, is not a finite number within ±1e150");
  EXPECT_EQ(error(replaced(kSquare22, "3 1 1 0", "3 1 1 1e999")),
            "c.msh: $Nodes, line 8: the z coordinate \"1e999\" is beyond the range of doubles");
  EXPECT_EQ(error(replaced(kSquare22, "3 1 1 0", "3 1 1x 0")), "c.msh: $Nodes, line 8: the y coordinate \"1x\" is not a number");
  // Counts beyond the file's size fail at once, naming the count and the size.
  const std::string huge = replaced(kSquare22, "$Nodes\n4\n", "$Nodes\n600000000\n");
  EXPECT_EQ(error(huge), "c.msh: $Nodes, line 5: the header claims 600000000 nodes, but only " +
                             std::to_string(huge.size() - huge.find("600000000") - 9) + " bytes of the " +
                             std::to_string(huge.size()) + "-byte file remain (at least 8 bytes each)");
  EXPECT_NE(error(replaced(s41, "$Nodes\n1 4 1 4\n", "$Nodes\n1 600000000 1 600000000\n")).find("claims 600000000 nodes"),
            std::string::npos);
  EXPECT_NE(error(replaced(s41, "$Elements\n", "$Elements\n1 99999999999 1 2\n")).find("claims 99999999999 elements"),
            std::string::npos);
  // Truncated, and missing or wrong end markers.
  EXPECT_EQ(error(kSquare22.substr(0, kSquare22.find("2 2 2 1 1"))),
            "c.msh: $Elements, line 12: the header claims 3 elements, but only 17 bytes of the 114-byte file remain "
            "(at least 8 bytes each)");
  EXPECT_EQ(error(kSquare22.substr(0, kSquare22.find("1 3 4\n"))),
            "c.msh: $Elements, line 14: the file ends where the node tag should be (it is truncated, or a count "
            "in the section is wrong)");
  EXPECT_EQ(error(replaced(kSquare22, "$EndNodes", "$EndNode")),
            "c.msh: $Nodes, line 10: expected $EndNodes, found \"$EndNode\" (the section holds more items than its "
            "header counts, or it is corrupted)");
  EXPECT_EQ(error(replaced(kSquare22, "$Elements\n3\n", "$Elements\n2\n")),
            "c.msh: $Elements, line 15: expected $EndElements, found \"3\" (the section holds more items than its "
            "header counts, or it is corrupted)");
  // Other checks: versions, sections, types, entities, names.
  EXPECT_EQ(error(replaced(kSquare22, "2.2 0 8", "4 0 8")),
            "c.msh: $MeshFormat, line 2: format version \"4\": softmanip reads MSH 2.2 and 4.1 (in Gmsh, save with "
            "Mesh.MshFileVersion = 4.1 or 2.2)");
  EXPECT_EQ(error(replaced(kSquare22, "3 1 2 5 2 1 2", "3 200 2 5 2 1 2")),
            "c.msh: $Elements, line 15: element type 200 is not one softmanip reads (a Gmsh type with a fixed number of "
            "nodes)");
  EXPECT_EQ(error(replaced(kSquare22, "$Elements", "$Comments\nno end\n$Elements")),
            "c.msh: $Comments, line 11: the section never ends: $EndComments is missing");
  EXPECT_EQ(read_gmsh_data(replaced(kSquare22, "$Elements", "$Comments\n$Nodes 9\n$EndComments\n$Elements"), "c.msh")
                .mesh.num_triangles(),
            2); // an unknown section is skipped whole
  EXPECT_EQ(error(replaced(kSquare22, "$Elements", "$EndNodes\n$Elements")),
            "c.msh: $EndNodes, line 11: $EndNodes ends a section that was not begun");
  EXPECT_EQ(error(replaced(kSquare22, "$EndMeshFormat\n", "$EndMeshFormat\n$Elements\n0\n$EndElements\n")),
            "c.msh: $Elements, line 4: $Elements comes before $Nodes (the elements' nodes must be defined first)");
  EXPECT_EQ(error(replaced(s41, "\n2 1 2 2\n", "\n1 1 2 2\n")),
            "c.msh: $Elements, line " + std::to_string(elements41 + 2) +
                ": type 2 (Triangle 3) elements are 2-dimensional, but their block's entity has dimension 1");
  EXPECT_EQ(error(replaced(s41, "\n2 1 2 2\n", "\n2 7 2 2\n")),
            "c.msh: $Elements, line " + std::to_string(elements41 + 2) +
                ": the block's entity (dimension 2, tag 7) is not defined in $Entities or $Nodes");
  EXPECT_EQ(error(replaced(s41, "1 5 \"bottom\"", "1 5 \"bot\ntom\"")),
            "c.msh: $PhysicalNames, line 6: the name of physical group 5 has no closing quote on its line");
  EXPECT_EQ(error(replaced(s41, "1 5 \"bottom\"", "1 5 \"bot\xff\"")),
            "c.msh: $PhysicalNames, line 6: the name of physical group 5 is not printable UTF-8 text");
  EXPECT_EQ(error(replaced(kSquare22, "3 1 2 5 2 1 2", "3 1 2 5 2 2 2")), "c.msh: line element 3 has both ends at node 2");
  // Groups that would multiply: 1100 line elements of one entity, each with its own physical tag
  // (each group would hold all 1100 lines).
  std::string many = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n1104\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n";
  for (int k = 5; k <= 1104; ++k) many += std::to_string(k) + " " + std::to_string(k) + " 5 0\n";
  many += "$EndNodes\n$Elements\n1101\n1 2 2 1 1 1 2 3\n";
  for (int k = 1; k <= 1100; ++k)
    many += std::to_string(k + 1) + " 1 2 " + std::to_string(k) + " 9 " + std::to_string(k + 4) + " " +
            std::to_string(k + 5 > 1104 ? 5 : k + 5) + "\n";
  many += "$EndElements\n";
  EXPECT_EQ(error(many), "c.msh: the physical groups would hold 1.21e+06 elements in all (1101 groups on entities of "
                         "1101 elements); softmanip reads at most 1.01762e+06 (16 groups per element)");
  // A long token is cut in the message.
  const std::string long_token = error(replaced(kSquare22, "3 1 1 0", "3 1 " + std::string(100000, '7') + "x 0"));
  EXPECT_LT(long_token.size(), 200u) << long_token;
}

TEST(GmshFiles, CorruptBinaryFilesNameTheByteOffset) {
  const fs::path dir = test_dir("binary");
  write_gmsh_fixture(dir / "b41.msh", 4.1, true);
  write_gmsh_fixture(dir / "b22.msh", 2.2, true);
  const std::string b41 = slurp(dir / "b41.msh"), b22 = slurp(dir / "b22.msh");
  ASSERT_GT(read_gmsh_data(b41, "b.msh").mesh.num_triangles(), 20);
  const auto error = [](const std::string& bytes) { return error_of([&] { read_gmsh_data(bytes, "b.msh"); }); };
  // MSH 4.1: the first element's first node tag zeroed (Gmsh 4.8's reader crashed on it). The
  // section's header is 4 size_t, the first block's 3 ints and a size_t, then the element's tag.
  const std::size_t first_node = b41.find("$Elements\n") + 10 + 32 + 20 + 8;
  std::string zeroed = b41;
  std::fill_n(zeroed.begin() + static_cast<std::ptrdiff_t>(first_node), 8, '\0');
  EXPECT_EQ(error(zeroed),
            "b.msh: $Elements, byte " + std::to_string(first_node) + ": the node tag 0 is not from 1 to 9223372036854775807");
  std::string missing = b41;
  missing[first_node] = '\x7f';
  EXPECT_NE(error(missing).find("b.msh: $Elements, byte " + std::to_string(first_node) + ": element "), std::string::npos);
  // MSH 2.2: the node count and the element headers.
  const std::size_t count22 = b22.find("$Nodes\n") + 7;
  const std::string huge = b22.substr(0, count22) + "600000000" + b22.substr(b22.find('\n', count22));
  EXPECT_NE(error(huge).find("b.msh: $Nodes, byte " + std::to_string(count22) + ": the header claims 600000000 nodes"),
            std::string::npos);
  // The other byte order is named as such; so is a broken marker.
  const std::size_t one = b41.find("4.1 1 8\n") + 8;
  std::string swapped = b41;
  std::reverse(swapped.begin() + static_cast<std::ptrdiff_t>(one), swapped.begin() + static_cast<std::ptrdiff_t>(one) + 4);
  EXPECT_NE(error(swapped).find("b.msh: $MeshFormat, byte " + std::to_string(one) + ": the binary data have the other "
                                "byte order"),
            std::string::npos);
  // Truncated at every section boundary: each an error naming the section.
  for (const char* marker : {"$Entities", "$EndEntities", "$Nodes", "$EndNodes", "$Elements", "$EndElements"}) {
    SCOPED_TRACE(marker);
    for (const std::string* file : {&b41, &b22}) {
      const std::size_t at = file->find(marker);
      if (at == std::string::npos) continue;
      for (const std::size_t cut : {at, at + std::strlen(marker) / 2, at + std::strlen(marker) + 9}) {
        if (cut >= file->size() - 1) continue; // the whole file
        const std::string e = error(file->substr(0, cut));
        EXPECT_EQ(e.rfind("b.msh: ", 0), 0u) << e;
      }
    }
  }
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
  EXPECT_EQ(tiny, "/mesh/size: size 1e-05 would give about 2.30944e+10 triangles (2·area/(√3/4·h²) + perimeter/h, "
                  "area 0.5, perimeter 3.41421); at most 2e+06 are allowed: choose a size of at least 0.00107542");
  // A long thin strip has little area but a long boundary, one triangle per boundary edge: the
  // area alone would estimate 1.2e4 triangles here.
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [250000, 0], [250000, 0.001], [0, 0.001]], "size": 0.1})"),
            "/mesh/size: size 0.1 would give about 5.11547e+06 triangles (2·area/(√3/4·h²) + perimeter/h, area 250, "
            "perimeter 500000); at most 2e+06 are allowed: choose a size of at least 0.252288");
  // At a size the estimate lets through, the strip's short edges are below what Gmsh resolves at
  // its length (Gmsh aborted the process on it): refused before Gmsh starts.
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [250000, 0], [250000, 0.001], [0, 0.001]], "size": 1})"),
            "/mesh/outline/1: the edge from vertex 1 is 0.001 long, 4e-09 of the outline's extent 250000; Gmsh "
            "cannot resolve features below 1e-06 of the extent (rescale the outline or remove the edge)");
  EXPECT_EQ(mesh(R"({"outline": [[0, 0], [1, 0], [1, 1], [0, 1]],
                     "holes": [[[0.1, 0.1], [0.2, 0.1], [0.2, 0.2], [0.1, 0.2], [0.1, 0.1000001]]], "size": 0.1})"),
            "/mesh/holes/0/4: the edge from vertex 4 is 1e-07 long, 7.07107e-08 of the outline's extent 1.41421; Gmsh "
            "cannot resolve features below 1e-06 of the extent (rescale the outline or remove the edge)");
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
