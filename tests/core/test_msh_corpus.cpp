// The MSH reader on a corpus of corrupted files: the cases that crashed or fooled Gmsh 4.8's reader,
// truncations at every section boundary, and random byte flips of the shipped mesh and of its MSH
// 2.2 and binary variants (fixed seed). Each must either read into a valid mesh or be rejected with
// an InputError naming the file (softmanip::fuzz::msh_finding, the fuzzer's own check): never a
// crash, never another exception.

#include "msh_checks.hpp"
#include "test_util.hpp"

#include <gmsh.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace softmanip {
namespace {

namespace fs = std::filesystem;
using test::slurp;

/// The shipped plate (scenes/plate-holes.geo) meshed coarsely by Gmsh and written in `version`,
/// ASCII or binary: trusted input for Gmsh, bytes to corrupt for softmanip's reader.
std::string plate_variant(double version, bool binary) {
  const fs::path file = fs::temp_directory_path() / ("softmanip-corpus-" + std::to_string(::getpid()) + ".msh");
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::option::setNumber("General.NumThreads", 1);
  gmsh::option::setNumber("Mesh.Algorithm", 6);
  gmsh::option::setNumber("Mesh.RandomSeed", 1);
  gmsh::open(SOFTMANIP_SOURCE_DIR "/scenes/plate-holes.geo");
  gmsh::option::setNumber("Mesh.MeshSizeFactor", 3);
  gmsh::model::mesh::generate(2);
  gmsh::option::setNumber("Mesh.MshFileVersion", version);
  gmsh::option::setNumber("Mesh.Binary", binary ? 1 : 0);
  gmsh::write(file.string());
  gmsh::finalize();
  const std::string bytes = slurp(file);
  fs::remove(file);
  return bytes;
}

/// Every base file: the shipped mesh and its three other encodings.
const std::vector<std::pair<std::string, std::string>>& bases() {
  static const std::vector<std::pair<std::string, std::string>> b = {
      {"plate-holes.msh", slurp(SOFTMANIP_SOURCE_DIR "/scenes/plate-holes.msh")},
      {"plate-2.2.msh", plate_variant(2.2, false)},
      {"plate-2.2-bin.msh", plate_variant(2.2, true)},
      {"plate-4.1-bin.msh", plate_variant(4.1, true)},
  };
  return b;
}

std::string rejection(const std::string& bytes) {
  try {
    read_gmsh_data(bytes, "fuzz.msh");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MshCorpus, TheBaseFilesReadAndPassTheChecks) {
  for (const auto& [name, bytes] : bases()) {
    SCOPED_TRACE(name);
    EXPECT_EQ(fuzz::msh_finding(bytes), "");
    const ImportedMesh m = read_gmsh_data(bytes, name);
    EXPECT_GT(m.mesh.num_triangles(), 50);
    EXPECT_EQ(m.groups.size(), 8u);
  }
}

TEST(MshCorpus, TheCasesThatBrokeGmshsReaderAreRejectedQuickly) {
  const std::string ascii = bases()[0].second, bin41 = bases()[3].second;
  std::vector<std::pair<std::string, std::string>> cases; // bytes, expected part of the message
  // Binary 4.1, the first element's first node tag zeroed.
  std::string zeroed = bin41;
  const std::size_t node = bin41.find("$Elements\n") + 10 + 32 + 20 + 8;
  std::fill_n(zeroed.begin() + static_cast<std::ptrdiff_t>(node), 8, '\0');
  cases.push_back({zeroed, "$Elements, byte " + std::to_string(node) + ": the node tag 0 is not from 1 to"});
  // ASCII element node tags −1, 2³¹, 2³² + 1 in the first triangle (element tag 50's line).
  const std::size_t block = ascii.find("\n2 1 2 ");
  ASSERT_NE(block, std::string::npos);
  const std::size_t first = ascii.find('\n', block + 1) + 1, tag_end = ascii.find(' ', first);
  for (const std::string& bad : {std::string("-1"), std::string("2147483648"), std::string("4294967297")}) {
    std::string t = ascii;
    t.replace(tag_end + 1, ascii.find(' ', tag_end + 1) - tag_end - 1, bad);
    cases.push_back({t, bad == "-1" ? "the node tag \"-1\" is not an integer from 1 to"
                                    : "refers to node " + bad + ", which $Nodes does not define"});
  }
  // A huge coordinate (Gmsh crashed in its cleanup after it).
  std::string huge = ascii;
  const std::size_t coordinate = ascii.find("\n2 0 0\n") + 1;
  huge.replace(coordinate, 1, "1e308");
  cases.push_back({huge, "the x coordinate of node 2, 1e+308, is not a finite number within ±1e150"});
  // The 1.7 kB file that claims 600M nodes (Gmsh took 4.7 GB and 15 s to fail).
  std::string claims = ascii.substr(0, 1700);
  const std::size_t nodes = claims.find("$Nodes\n") + 7;
  claims.replace(nodes, claims.find('\n', nodes) - nodes, "25 600000000 1 600000000");
  cases.push_back({claims, "the header claims 600000000 nodes, but only"});
  for (const auto& [bytes, expected] : cases) {
    SCOPED_TRACE(expected);
    const auto start = std::chrono::steady_clock::now();
    const std::string e = rejection(bytes);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
    EXPECT_NE(e.find(expected), std::string::npos) << e;
    EXPECT_EQ(e.rfind("fuzz.msh: $", 0), 0u) << e;
    EXPECT_EQ(fuzz::msh_finding(bytes), "");
  }
}

TEST(MshCorpus, ACurveInTwoGroupsOfAnMsh22FileIsReadAsOneEdgePerElement) {
  // Gmsh lists such a line element twice (tags 3 and 4), once per physical group.
  const std::string text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n"
                           "$EndNodes\n$Elements\n4\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 3 4\n3 1 2 5 2 1 2\n4 1 2 6 2 1 2\n"
                           "$EndElements\n";
  EXPECT_EQ(fuzz::msh_finding(text), "");
  const ImportedMesh m = read_gmsh_data(text, "two.msh");
  ASSERT_EQ(m.groups.size(), 3u);
  EXPECT_EQ(m.groups[0].edges, (std::vector<std::array<int, 2>>{{0, 1}}));
  EXPECT_EQ(m.groups[1].edges, (std::vector<std::array<int, 2>>{{0, 1}}));
  // Written by softmanip: one line element, in both groups.
  const std::string written = gmsh_text(m.mesh, m.groups);
  EXPECT_NE(written.find("$Elements\n2 3 1 3\n"), std::string::npos) << written; // 2 triangles and 1 line
  EXPECT_NE(written.find("\n1 0 0 0 1 0 0 2 5 6 0\n"), std::string::npos) << written; // its curve in groups 5 and 6
}

TEST(MshCorpus, TruncationsAtEverySectionBoundaryAreRejected) {
  int cases = 0;
  for (const auto& [name, bytes] : bases())
    for (std::size_t at = bytes.find("\n$"); at != std::string::npos; at = bytes.find("\n$", at + 1)) {
      const std::size_t line_end = bytes.find('\n', at + 1);
      for (const std::size_t cut : {at, at + 2, line_end, line_end == std::string::npos ? at : line_end + 1,
                                    line_end == std::string::npos ? at : line_end + 9}) {
        if (cut >= bytes.size() - 1) continue; // the whole file, or all but its last newline
        SCOPED_TRACE(name + " cut at " + std::to_string(cut));
        const std::string e = rejection(bytes.substr(0, cut));
        EXPECT_EQ(e.rfind("fuzz.msh: ", 0), 0u) << "accepted: " << e;
        EXPECT_EQ(fuzz::msh_finding(bytes.substr(0, cut)), "");
        ++cases;
      }
    }
  EXPECT_GT(cases, 80);
}

TEST(MshCorpus, RandomByteFlipsAreReadOrRejectedNamingTheFile) {
  std::mt19937 random(23); // fixed: the same corpus every run
  int accepted = 0, rejected = 0;
  for (const auto& [name, bytes] : bases())
    for (int k = 0; k < 150; ++k) {
      std::string t = bytes;
      const int flips = 1 + static_cast<int>(random() % 4);
      for (int f = 0; f < flips; ++f) {
        const std::size_t at = random() % t.size();
        switch (random() % 4) {
        case 0: t[at] = static_cast<char>(random() % 256); break;                         // any byte
        case 1: t[at] = "0123456789-.e $\n"[random() % 16]; break;                         // a plausible one
        case 2: t[at] = static_cast<char>(t[at] ^ (1 << (random() % 8))); break;          // one bit
        default: t.insert(at, std::to_string(static_cast<long long>(random()) * 4099)); // a number
        }
      }
      SCOPED_TRACE(name + " variant " + std::to_string(k));
      ASSERT_EQ(fuzz::msh_finding(t), "");
      (rejection(t).empty() ? accepted : rejected)++;
    }
  // Both outcomes occur: a flip in a coordinate's last digit reads, a flip in a tag does not.
  EXPECT_GT(accepted, 20);
  EXPECT_GT(rejected, 100);
}

TEST(MshCorpus, AFileOnDiskIsNamedInTheMessage) {
  const fs::path file = fs::temp_directory_path() / ("softmanip-corpus-" + std::to_string(::getpid()) + "-bad.msh");
  std::ofstream(file, std::ios::binary) << bases()[0].second.substr(0, 5000);
  try {
    read_gmsh_file(file.string());
    ADD_FAILURE() << "accepted a truncated file";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(file.string() + ": $Nodes, line ", 0), 0u) << e.what();
  }
  fs::remove(file);
}

} // namespace
} // namespace softmanip
