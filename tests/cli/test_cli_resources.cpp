// The `softmanip` tool at the edges of the machine: memory (the estimate before allocating, and an
// allocation failing inside the factorization), progress lines on a terminal and --quiet, numbers
// whose combinations overflow, and output folders marked read-only. Each test runs the built
// binary (SOFTMANIP_CLI) in a fresh temporary directory.

#include <gtest/gtest.h>

#include "cli_fixture.hpp"
#include "ulimit.hpp"
#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <pty.h>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

using namespace softmanip::test;

class CliResources : public CliFixture {
protected:
  /// Runs `softmanip ARGS` with stderr (and stdin) on a pseudo-terminal and stdout to a file;
  /// returns what the terminal received in `err`.
  Outcome run_on_terminal(const std::string& args) const {
    const std::string out_file = (dir_ / "stdout.txt").string();
    const std::string command = "cd '" + dir_.string() + "' && exec '" SOFTMANIP_CLI "' " + args + " >'" + out_file + "'";
    int master = -1;
    const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
    if (pid == 0) {
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    Outcome r;
    if (pid < 0) return r;
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::read(master, buffer, sizeof buffer);
      if (n > 0) r.err.append(buffer, static_cast<std::size_t>(n));
      else if (n < 0 && errno == EINTR) continue;
      else break; // EIO once the child closed the terminal
    }
    int raw = 0;
    ::waitpid(pid, &raw, 0);
    ::close(master);
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
    r.out = slurp(out_file);
    fs::remove(out_file);
    return r;
  }
};

// ---- memory --------------------------------------------------------------------------------------

// 1000 × 501 nodes, 999000 triangles: its factor alone needs ≈ 1.2 GB, more than a 1.5 GB
// address space leaves once the program and the model are mapped.
constexpr const char* kMillionTriangles = R"({"mesh": {"bar": {"columns": 1000, "rows": 501}}})";
constexpr const char* kAddressSpace = "ulimit -v 1500000";

TEST_F(CliResources, ASceneTooLargeForTheMachineIsRefusedBeforeAllocatingNamingTheKeyToChange) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  write("big.json", kMillionTriangles);
  const Outcome r = run("statics big.json --output result.json", kAddressSpace);
  EXPECT_EQ(r.status, 4) << describe(r);
  EXPECT_NE(r.err.find("/mesh/bar/columns: a 1000 × 501 bar has"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("needs about"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("GB available"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ulimit -v"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("result.json"));
}

TEST_F(CliResources, OutOfMemoryInsideTheFactorizationExitsFourWithTheMemoryNeeded) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  write("big.json", kMillionTriangles);
  const Outcome r = run("statics big.json --output result.json --no-memory-check", kAddressSpace);
  EXPECT_EQ(r.status, 4) << describe(r);
  EXPECT_NE(r.err.find("out of memory: the factorization needs about"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("positive definite"), std::string::npos) << r.err; // no longer misreported
  EXPECT_FALSE(exists("result.json"));
}

TEST_F(CliResources, ASmallScenePassesTheMemoryCheckUnderTheSameLimit) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  const Outcome r = run("statics default", kAddressSpace);
  EXPECT_EQ(r.status, 0) << describe(r);
}

// ---- progress and --quiet ------------------------------------------------------------------------

// A few seconds of statics (150000 × 3 nodes of a soft, nearly incompressible bar that folds
// under its weight, so Newton needs many iterations; the iteration limit keeps it short): long
// enough for progress lines.
constexpr const char* kSlowStatics =
    R"({"mesh": {"bar": {"columns": 150000, "rows": 3}}, "material": {"mu": 1, "kappa": 1e4}})";

TEST_F(CliResources, LongSolvesShowProgressOnATerminal) {
  write("slow.json", kSlowStatics);
  const Outcome r = run_on_terminal("statics slow.json --max-iterations 20");
  EXPECT_TRUE(r.status == 0 || r.status == 3) << describe(r);
  EXPECT_NE(r.err.find("Newton iteration"), std::string::npos) << describe(r);
  EXPECT_NE(r.err.find("|grad E| = "), std::string::npos) << describe(r);
  EXPECT_EQ(r.out.find("of at most"), std::string::npos) << r.out; // stdout stays clean
  EXPECT_EQ(r.out.find('\r'), std::string::npos) << r.out;
}

TEST_F(CliResources, QuietSilencesProgressOnATerminal) {
  write("slow.json", kSlowStatics);
  const Outcome r = run_on_terminal("statics slow.json --max-iterations 20 --quiet");
  EXPECT_TRUE(r.status == 0 || r.status == 3) << describe(r);
  EXPECT_EQ(r.err.find("Newton iteration"), std::string::npos) << describe(r);
  EXPECT_EQ(r.err.find("building the model"), std::string::npos) << describe(r);
}

TEST_F(CliResources, NoProgressWithoutATerminal) {
  write("slow.json", kSlowStatics);
  const Outcome r = run("statics slow.json --max-iterations 20");
  EXPECT_TRUE(r.status == 0 || r.status == 3) << describe(r);
  EXPECT_EQ(r.err.find("Newton iteration"), std::string::npos) << describe(r);
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << describe(r);
}

TEST_F(CliResources, FastRunsShowNoProgressEvenOnATerminal) {
  const Outcome r = run_on_terminal("statics default");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(r.err.find("softmanip:"), std::string::npos) << describe(r);
}

TEST_F(CliResources, QuietSilencesNotesButNotWarningsOrErrors) {
  // At the rest targets and u = 0 check-gradient notes that dO/du reflects only the regularizer.
  const Outcome noted = run("check-gradient default --json");
  ASSERT_EQ(noted.status, 0) << describe(noted);
  EXPECT_NE(noted.err.find("softmanip: note:"), std::string::npos) << noted.err;
  const Outcome quiet = run("check-gradient default --json --quiet");
  ASSERT_EQ(quiet.status, 0) << describe(quiet);
  EXPECT_EQ(quiet.err.find("note:"), std::string::npos) << quiet.err;
  // The result itself is unchanged (but for the timings).
  const nlohmann::json a = nlohmann::json::parse(quiet.out), b = nlohmann::json::parse(noted.out);
  EXPECT_EQ(a.at("paths"), b.at("paths"));
  EXPECT_EQ(a.at("note"), b.at("note"));
  const Outcome error = run("statics missing.json --quiet");
  EXPECT_EQ(error.status, 2);
  EXPECT_NE(error.err.find("softmanip: error:"), std::string::npos) << error.err;
}

// ---- overflow and non-representable geometry, at the key written ---------------------------------

struct ScaleCase {
  const char* scene;
  const char* command; ///< subcommand and options; the scene file is s.json
  const char* where;   ///< expected start of the message after "softmanip: error: "
};

TEST_F(CliResources, OverflowingNumbersAreBadInputAtTheirKey) {
  const ScaleCase cases[] = {
      {R"({"timestep": 5e-324})", "simulate s.json --steps 2", "/timestep: "},
      {R"({"timestep": 5e-324})", "statics s.json", "/timestep: "},
      {R"({"mesh": {"bar": {"length": 1e150, "height": 1e149}}})", "statics s.json", "/mesh/bar/length: "},
      {R"({"mesh": {"bar": {"length": 1e150}}})", "statics s.json", "/mesh/bar/length: "},
      {R"({"mesh": {"bar": {"origin": [1e17, 0]}}})", "statics s.json", "/mesh/bar/origin: "},
      {R"({"material": {"youngs_modulus": 1e308, "poisson_ratio": 0.3}})", "statics s.json",
       "/material/youngs_modulus: "},
      {R"({"control": [1e300, 0, 0, 0, 0, 0]})", "statics s.json", "/control/0: "},
      {"{}", "statics s.json --control=1e300,0,0,0,0,0", "--control: entry 0 (handle 0 x)"},
      {"{}", "simulate s.json --steps 1 --timestep 1e-200", "--timestep: "},
      {R"({"gravity": [0, 1e300]})", "simulate s.json --steps 1", "/gravity: "},
      {R"({"mesh": {"bar": {"columns": 100000, "rows": 100000}}})", "statics s.json", "/mesh/bar/columns: "},
  };
  for (const ScaleCase& c : cases) {
    write("s.json", c.scene);
    const Outcome r = run(std::string(c.command) + " --output out.json");
    EXPECT_EQ(r.status, 2) << c.scene << " / " << c.command << "\n" << describe(r);
    EXPECT_EQ(r.err.rfind(std::string("softmanip: error: ") + c.where, 0), 0u)
        << c.scene << " / " << c.command << "\n" << r.err;
    EXPECT_EQ(r.err.find("inverted triangle"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("/mesh/triangles"), std::string::npos) << r.err;
    EXPECT_FALSE(exists("out.json"));
  }
}

TEST_F(CliResources, KeyframedControlsAreCheckedAtTheirEntry) {
  write("keys.json", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]}, {"time": 1, "control": [0, 0, 1e200, 0, 0, 0]}])");
  const Outcome r = run("simulate default --steps 1 --keyframes keys.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("keys.json#/1/control: entry 2 (handle 1 x)"), std::string::npos) << r.err;
}

// ---- outputs as root -----------------------------------------------------------------------------

TEST_F(CliResources, AReadOnlyFolderGetsNoOutputEvenForRoot) {
  fs::create_directory(dir_ / "locked");
  fs::permissions(dir_ / "locked", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                       fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  for (const char* command : {"statics default --output locked/result.json", "statics default --png locked/a.png",
                              "render default --output locked/a.svg"}) {
    const Outcome r = run(command);
    EXPECT_EQ(r.status, 2) << command << "\n" << describe(r);
    EXPECT_NE(r.err.find("read-only"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(fs::is_empty(dir_ / "locked"));
}

TEST_F(CliResources, AWritableFolderOfAnotherOwnerStillWorks) {
  // Write bits present (here the owner's): not marked read-only, so the usual access() test rules.
  fs::create_directory(dir_ / "open");
  fs::permissions(dir_ / "open", fs::perms::owner_all);
  const Outcome r = run("statics default --output open/result.json");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(exists("open/result.json"));
}

} // namespace
