// Replays the fuzzers' checks (fuzz/checks.hpp, fuzz/msh_checks.hpp) on every input kept in
// tests/regressions/scene/ (scene text: parse, validate, round trip), tests/regressions/statics/
// (scene text, optionally a NUL and control/load bytes: a capped Newton statics solve) and
// tests/regressions/msh/ (.msh bytes: read or rejected naming the file), and on the example scenes
// and meshes, the fuzzers' seeds. An input found by fuzzing is added here with the fix of the bug it showed
// (docs/reliability.md).

#include "checks.hpp"
#include "msh_checks.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using softmanip::test::slurp;

/// The regular files in `dir` (sorted, for a stable order), or none if it does not exist.
std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> files;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

const fs::path kSource = SOFTMANIP_SOURCE_DIR;

TEST(Regressions, SceneInputsFoundByFuzzing) {
  for (const fs::path& f : files_in(kSource / "tests/regressions/scene"))
    EXPECT_EQ(softmanip::fuzz::scene_finding(slurp(f)), "") << f;
}

TEST(Regressions, StaticsInputsFoundByFuzzing) {
  for (const fs::path& f : files_in(kSource / "tests/regressions/statics"))
    EXPECT_EQ(softmanip::fuzz::statics_finding(slurp(f)), "") << f;
}

TEST(Regressions, MshInputsFoundByFuzzingAndTheExampleMeshes) {
  std::vector<fs::path> files = files_in(kSource / "tests/regressions/msh");
  for (const fs::path& f : files_in(kSource / "scenes"))
    if (f.extension() == ".msh") files.push_back(f);
  ASSERT_FALSE(files.empty());
  for (const fs::path& f : files) EXPECT_EQ(softmanip::fuzz::msh_finding(slurp(f)), "") << f;
}

TEST(Regressions, ExampleScenesPassBothChecks) {
  const std::vector<fs::path> scenes = files_in(kSource / "scenes");
  ASSERT_GE(scenes.size(), 5u);
  for (const fs::path& f : scenes) {
    if (f.extension() != ".json") continue;
    const std::string text = slurp(f);
    EXPECT_EQ(softmanip::fuzz::scene_finding(text), "") << f;
    // Once with the scene's own control, once with controls and two loads from parameter bytes.
    EXPECT_EQ(softmanip::fuzz::statics_finding(text), "") << f;
    EXPECT_EQ(softmanip::fuzz::statics_finding(text + std::string(1, '\0') + "\x01\x90\x00\x02\x70\x00\x02\x00\x05\x03\x80\x10\x01\x7f\x00"),
              "")
        << f << " with parameters";
  }
}

TEST(Regressions, RejectedScenesAndFailedSolvesAreNoFindings) {
  // An invalid scene is an InputError, not a finding; a statics solve that cannot start (a NaN
  // control) must fail with a message and leave x unchanged, which the check verifies.
  EXPECT_EQ(softmanip::fuzz::scene_finding("{\"density\": -1}"), "");
  EXPECT_EQ(softmanip::fuzz::scene_finding("{\"mesh\": {\"bar\": {\"columns\": 1}}}"), "");
  // Control 0 of the default scene as NaN (kind byte 15 selects a special value; lo byte 0: NaN).
  const std::string nan_control = std::string("{}") + '\0' + std::string("\x0f\x00\x00", 3);
  EXPECT_EQ(softmanip::fuzz::statics_finding(nan_control), "");
}

} // namespace
