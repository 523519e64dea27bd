// Determinism: the same inputs give bitwise-identical output files, run after run and for every
// TBB thread count (--threads). Each case runs the CLI twice at 1 thread and twice at 2 threads and
// compares the SHA-256 of every output file (sha256sum). The scene is a bar of 2 242 triangles, so
// the energy's chunked sums and the colored assembly loops really split across threads.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_fixture.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace {

using namespace softmanip::test;

// 60 × 20 nodes: 2 · 59 · 19 = 2 242 triangles (more than one 2 048-term chunk of the energy sum).
constexpr const char* kScene = R"({
  "mesh": {"bar": {"columns": 60, "rows": 20, "length": 1.0, "height": 0.3}},
  "material": {"mu": 800, "kappa": 2000},
  "loads": [{"node": 1199, "force": [0.0, -0.5]}]
})";

class Determinism : public CliFixture {
protected:
  void SetUp() override {
    CliFixture::SetUp();
    write("scene.json", kScene);
  }

  /// The SHA-256 of a file, as sha256sum prints it.
  std::string sha256(const std::string& name) const {
    const std::string command = "sha256sum '" + (dir_ / name).string() + "'";
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) return "popen failed";
    char buffer[65] = {};
    const size_t n = std::fread(buffer, 1, 64, pipe);
    ::pclose(pipe);
    return std::string(buffer, n);
  }

  /// Runs `command_line` (which writes the files `outputs`) twice at --threads 1 and twice at
  /// --threads 2, and expects the same hash for each output in all four runs. `strip` removes
  /// top-level JSON keys that are measurements, not results (time_ms), before hashing.
  void expect_identical(const std::string& command_line, const std::vector<std::string>& outputs,
                        const std::vector<std::string>& strip = {}) {
    std::map<std::string, std::string> first; // output → hash of the first run
    int runs = 0;
    for (int threads : {1, 2, 1, 2}) {
      ++runs;
      const std::string args = command_line + " --threads " + std::to_string(threads);
      const Outcome r = run(args);
      ASSERT_EQ(r.status, 0) << args << "\n" << r.err;
      for (const std::string& name : outputs) {
        ASSERT_TRUE(fs::exists(dir_ / name)) << name;
        if (!strip.empty()) {
          nlohmann::ordered_json j = nlohmann::ordered_json::parse(slurp(dir_ / name));
          for (const std::string& key : strip) {
            ASSERT_TRUE(j.contains(key)) << key; // the measurement is there, and only it is left out
            j.erase(key);
          }
          std::ofstream(dir_ / name, std::ios::binary | std::ios::trunc) << j.dump();
        }
        const std::string hash = sha256(name);
        ASSERT_EQ(hash.size(), 64u) << "sha256sum of " << name << ": " << hash;
        auto [it, inserted] = first.emplace(name, hash);
        EXPECT_EQ(hash, it->second) << name << " differs in run " << runs << " (--threads " << threads << ")";
        fs::remove(dir_ / name); // the next run writes it anew
      }
    }
  }
};

TEST_F(Determinism, StaticsResultAndPictureAcrossRunsAndThreadCounts) {
  expect_identical("statics scene.json --control=0.05,0.02,-0.05,0.01,0.2,-0.2 --output result.json --png result.png",
                   {"result.json", "result.png"});
}

TEST_F(Determinism, SimulateFramesAcrossRunsAndThreadCounts) {
  expect_identical("simulate scene.json --steps 4 --control=0,0,0,0,0,0.5 --output frames.json --png last.png",
                   {"frames.json", "last.png"});
}

TEST_F(Determinism, IkResultAcrossRunsAndThreadCounts) {
  // The features are the default bar's (middle row, columns 15 and 45); the targets move them.
  expect_identical("ik scene.json --targets 0.26,0.55,0.74,0.5 --max-iterations 4 --output ik.json", {"ik.json"},
                   {"time_ms"});
}

TEST_F(Determinism, ThreadsOptionRejectsZeroAndNegative) {
  for (const char* bad : {"0", "-1", "5000"}) {
    const Outcome r = run(std::string("statics scene.json --output r.json --threads ") + bad);
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_NE(r.err.find("--threads: must be between 1 and 1024"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "r.json"));
  }
}

} // namespace
