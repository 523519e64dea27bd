// `softmanip` on mesh files and meshed outlines at the edges: a corrupted .msh is bad input (exit 2)
// naming the file, section and line, with nothing written; an outline too fine, or too long and
// thin, for the memory left is refused before Gmsh starts (exit 4, naming /mesh/size), never
// aborted inside Gmsh.

#include <gtest/gtest.h>

#include "cli_fixture.hpp"
#include "ulimit.hpp"

#include <algorithm>
#include <string>

namespace softmanip::test {
namespace {

class CliMsh : public CliFixture {};

TEST_F(CliMsh, ACorruptedMeshFileIsStatus2NamingTheFileSectionAndLine) {
  std::string mesh = slurp(SOFTMANIP_SOURCE_DIR "/scenes/plate-holes.msh");
  // The first triangle's first node tag made −1 (Gmsh 4.8's reader crashed on it).
  const std::size_t block = mesh.find("\n2 1 2 ");
  ASSERT_NE(block, std::string::npos);
  const std::size_t line = mesh.find('\n', block + 1) + 1, node = mesh.find(' ', line) + 1;
  mesh.replace(node, mesh.find(' ', node) - node, "-1");
  write("bad.msh", mesh);
  write("scene.json", R"({"mesh": {"file": "bad.msh"}, "handles": [{"group": "left", "fixed": true}]})");
  const Outcome r = run("statics scene.json --output result.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  const std::string line_number = std::to_string(std::count(mesh.begin(), mesh.begin() + static_cast<long>(line), '\n') + 1);
  EXPECT_NE(r.err.find("softmanip: error: /mesh/file: bad.msh: $Elements, line " + line_number +
                       ": the node tag \"-1\" is not an integer from 1 to"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(exists("result.json"));
  // Truncated: the same, at the point where it ends.
  write("bad.msh", mesh.substr(0, mesh.size() / 2));
  const Outcome t = run("mesh scene.json --output out.msh");
  EXPECT_EQ(t.status, 2) << describe(t);
  EXPECT_NE(t.err.find("softmanip: error: /mesh/file: bad.msh: $Nodes, line "), std::string::npos) << t.err;
  EXPECT_NE(t.err.find(": the file ends where the y coordinate should be"), std::string::npos) << t.err;
  EXPECT_FALSE(exists("out.msh"));
}

// Under a 0.6 GB address space the CLI has about 0.3–0.4 GB left for Gmsh.
constexpr const char* kAddressSpace = "ulimit -v 600000; export MALLOC_ARENA_MAX=2";

TEST_F(CliMsh, AnOutlineTooFineForTheMemoryLeftIsStatus4BeforeGmshStarts) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  // About 1.5 million triangles estimated: Gmsh would abort inside its OpenMP region.
  write("fine.json", R"({"mesh": {"outline": [[0, 0], [2, 0], [2, 1], [0, 1]], "size": 0.0025}})");
  const Outcome r = run("mesh fine.json --output out.msh", kAddressSpace);
  EXPECT_EQ(r.status, 4) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: /mesh/size: meshing the outline at size 0.0025 gives about"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(the address-space limit, ulimit -v): choose a size of at least"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("out.msh"));
  // A long thin strip: little area, a boundary 500 000 long, so about 10⁶ triangles from its
  // boundary edges alone (the area alone would give 4 600).
  write("thin.json", R"({"mesh": {"outline": [[0, 0], [250000, 0], [250000, 0.001], [0, 0.001]], "size": 0.5}})");
  const Outcome t = run("mesh thin.json --output out.msh", kAddressSpace);
  EXPECT_EQ(t.status, 4) << describe(t);
  EXPECT_NE(t.err.find("softmanip: error: /mesh/size: meshing the outline at size 0.5 gives about 1.00"),
            std::string::npos)
      << t.err;
  EXPECT_FALSE(exists("out.msh"));
  // A coarse outline still meshes under the same limit.
  write("coarse.json", R"({"mesh": {"outline": [[0, 0], [2, 0], [2, 1], [0, 1]], "size": 0.1}})");
  const Outcome c = run("mesh coarse.json --output out.msh", kAddressSpace);
  EXPECT_EQ(c.status, 0) << describe(c);
}

} // namespace
} // namespace softmanip::test
