// The `softmanip` tool's outputs and messages: two outputs of one run never land on the same file,
// devices, FIFOs and sockets are never replaced, a .pvd run keeps one temporary at any moment,
// messages stay short whatever the input holds, and running out of memory while a scene is read is
// status 4, never an abort. Each test runs the built binary (SOFTMANIP_CLI) in a fresh directory.

#include <gtest/gtest.h>

#include "cli_fixture.hpp"
#include "core/json_tree.hpp"
#include "ulimit.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <new>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

// Allocations counted while `g_counting` (the JSON tree tests below): the replaceable global
// operator new. Not under AddressSanitizer, which has its own.
#if !defined(__SANITIZE_ADDRESS__)
// GCC sees free() inlined where this file's new expressions are, not the operator new above.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::size_t g_allocations = 0;
bool g_counting = false;
} // namespace
void* operator new(std::size_t size) {
  if (g_counting) ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace {

using namespace softmanip::test;

// ---- JSON trees freed without allocating ----------------------------------------------------------

template <class Json>
void expect_released_without_allocating(Json tree, const char* what) {
#if !defined(__SANITIZE_ADDRESS__)
  g_allocations = 0;
  g_counting = true;
#endif
  softmanip::detail::release_json(tree);
#if !defined(__SANITIZE_ADDRESS__)
  g_counting = false;
  EXPECT_EQ(g_allocations, 0u) << what;
#endif
  EXPECT_TRUE(tree.is_null()) << what;
}

TEST(JsonTree, AnyTreeIsFreedWithoutAllocating) {
  using nlohmann::json;
  // Deep: 200000 nested arrays, the innermost holding an object.
  json deep = json::object({{"a", 1}, {"b", json::array({1, 2, 3})}});
  for (int k = 0; k < 200000; ++k) {
    json outer = json::array();
    outer.push_back(std::move(deep));
    outer.push_back(k);
    deep = std::move(outer);
  }
  expect_released_without_allocating(std::move(deep), "deep");
  // Wide, with objects and strings, in both object kinds.
  json wide = json::array();
  for (int k = 0; k < 100000; ++k) wide.push_back({{"name", std::string(40, 'x')}, {"values", {k, k + 1}}});
  expect_released_without_allocating(json({{"wide", wide}, {"empty", json::object()}}), "wide");
  expect_released_without_allocating(nlohmann::ordered_json::parse(wide.dump()), "ordered");
  // nlohmann's own destructor allocates for the same tree: what release_json avoids.
#if !defined(__SANITIZE_ADDRESS__)
  {
    json copy = wide;
    g_allocations = 0;
    g_counting = true;
    copy = nullptr;
    g_counting = false;
    EXPECT_GT(g_allocations, 0u);
  }
#endif
}

TEST(JsonTree, ParsingNamesThePathOfADuplicateKeyOrAnOverflowingNumber) {
  using nlohmann::json;
  softmanip::detail::JsonTree<json> tree;
  softmanip::detail::JsonSyntaxError error;
  EXPECT_TRUE(softmanip::detail::parse_json_tree(R"({"a": [1, {"b": [2, 3]}], "c": "d"})", tree, error));
  EXPECT_EQ(tree.value, json::parse(R"({"a": [1, {"b": [2, 3]}], "c": "d"})"));
  EXPECT_FALSE(softmanip::detail::parse_json_tree(R"({"a": [1, {"b": [2, 3e400]}]})", tree, error));
  EXPECT_EQ(error.id, 406);
  EXPECT_EQ(error.path, "/a/1/b/1");
  EXPECT_TRUE(tree.value.is_null());
  EXPECT_FALSE(softmanip::detail::parse_json_tree(R"({"a": [[0], {"k~/": 1, "k~/": 2}]})", tree, error));
  EXPECT_EQ(error.path, "/a/1/k~0~1");
  EXPECT_EQ(error.duplicate, "k~/");
  EXPECT_FALSE(softmanip::detail::parse_json_tree(R"([1, 2,)", tree, error));
  EXPECT_EQ(error.id, 101);
  EXPECT_EQ(error.byte, 7u);
}

class CliOutputs : public CliFixture {
protected:
  /// The names in the test directory, hidden ones included.
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  static std::string joined(const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += n + " ";
    return s;
  }
};

// ---- outputs naming the same file --------------------------------------------------------------

TEST_F(CliOutputs, TwoOutputsThatAreOneFileAreRefusedBeforeSolvingNamingBothOptions) {
  write("p.png", "an earlier picture");
  fs::create_symlink("p.png", dir_ / "link.png");
  fs::create_hard_link(dir_ / "p.png", dir_ / "hard.png");
  fs::create_symlink("new.png", dir_ / "dangling.png"); // writing it would create new.png
  fs::create_directory(dir_ / "sub");
  const std::string absolute = (dir_ / "p.png").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"p.png", "./p.png"},         {"p.png", absolute},         {"p.png", "sub/../p.png"},
      {"link.png", "p.png"},        {"hard.png", "p.png"},       {"dangling.png", "new.png"},
      {"q.png", "./q.png"}, // a new file under two spellings
  };
  for (const auto& [png, plot] : cases) {
    const Outcome r = run("ik default --png '" + png + "' --plot '" + plot + "'");
    EXPECT_EQ(r.status, 2) << png << " " << plot << "\n" << describe(r);
    EXPECT_NE(r.err.find("--plot: \"" + plot + "\" is the same file as --png \"" + png + "\""), std::string::npos)
        << r.err;
    EXPECT_EQ(r.out, "") << "refused before the solve";
    EXPECT_EQ(slurp(dir_ / "p.png"), "an earlier picture");
    EXPECT_FALSE(exists("q.png"));
    EXPECT_FALSE(exists("new.png"));
  }
  // Distinct files are written.
  const Outcome r = run("ik default --png a.png --plot b.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(exists("a.png") && exists("b.png"));
}

TEST_F(CliOutputs, APvdFrameFileThatIsAnotherFileOfTheRunIsRefused) {
  // --png through a symlink onto a frame's name.
  fs::create_symlink("run_0001.vtu", dir_ / "picture.png");
  Outcome r = run("simulate default --steps 3 --output run.pvd --png picture.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--output: frame file \"run_0001.vtu\" of \"run.pvd\" is the same file as --png \"picture.png\""),
            std::string::npos)
      << r.err;
  fs::remove(dir_ / "picture.png");
  // An existing frame file that is a hard link of the keyframes input.
  write("keys.json", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]}])");
  fs::create_hard_link(dir_ / "keys.json", dir_ / "run_0002.vtu");
  r = run("simulate default --steps 3 --keyframes keys.json --output run.pvd");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--output: frame file \"run_0002.vtu\" of \"run.pvd\" is the same file as the input "
                       "\"keys.json\""),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(dir_ / "keys.json"), R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]}])");
  EXPECT_EQ(joined(entries()), "keys.json run_0002.vtu ");
}

// ---- special files ----------------------------------------------------------------------------------

TEST_F(CliOutputs, DevicesFifosAndSocketsAreNeverReplacedByAnOutput) {
  ASSERT_EQ(::mkfifo((dir_ / "fifo.json").c_str(), 0666), 0);
  fs::create_symlink("/dev/null", dir_ / "null.json");
  // A socket, bound by a relative name (a temporary folder's path may exceed sun_path).
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  const fs::path here = fs::current_path();
  fs::current_path(dir_);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof address.sun_path, "%s", "socket.vtu");
  const int bound = ::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  fs::current_path(here);
  ASSERT_EQ(bound, 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"fifo.json", "a FIFO (named pipe)"},
      {"null.json", "a symbolic link to a character device"},
      {"socket.vtu", "a socket"},
  };
  for (const auto& [name, what] : cases) {
    const Outcome r = run("statics default --output " + name);
    EXPECT_EQ(r.status, 2) << name << "\n" << describe(r);
    EXPECT_NE(r.err.find("--output: \"" + name + "\" is " + what + ", not a regular file"), std::string::npos) << r.err;
  }
  struct stat st {};
  ASSERT_EQ(::lstat((dir_ / "fifo.json").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  ASSERT_EQ(::lstat((dir_ / "socket.vtu").c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(fs::read_symlink(dir_ / "null.json"), fs::path("/dev/null"));
  ::close(fd);
  // A frame file of a .pvd run, checked in the same way.
  ASSERT_EQ(::mkfifo((dir_ / "run_0001.vtu").c_str(), 0666), 0);
  const Outcome r = run("simulate default --steps 2 --output run.pvd");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--output: \"run_0001.vtu\" is a FIFO (named pipe)"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("run.pvd"));
}

// ---- temporaries of a .pvd run ----------------------------------------------------------------------

TEST_F(CliOutputs, AKilledPvdRunLeavesOneHiddenFolderAndItsFirstFrameComesAtOnce) {
  // 2M steps: every frame name used to be checked (and a temporary kept per frame) before and
  // during the run. Now the first frame is staged at once, and a SIGKILL at any moment leaves one
  // hidden staging folder, never a visible frame.
  const std::string cli = SOFTMANIP_CLI;
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::chdir(dir_.c_str()) != 0) ::_exit(127);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execl(cli.c_str(), cli.c_str(), "simulate", "default", "--steps", "2000000", "--output", "run.pvd",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for 30 frames in the staging folder, counting the hidden entries all along.
  std::size_t most_hidden = 0, frames = 0;
  double first_frame_s = -1.0;
  fs::path staging;
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(60) && frames < 30) {
    std::size_t hidden = 0;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (name[0] == '.') {
        ++hidden;
        staging = e.path();
      }
      EXPECT_EQ(name.rfind("run", 0), std::string::npos) << "visible before the end: " << name;
    }
    most_hidden = std::max(most_hidden, hidden);
    frames = 0;
    std::error_code ec;
    if (!staging.empty())
      for (const auto& e : fs::directory_iterator(staging, ec))
        frames += e.path().filename().string().rfind("run_", 0) == 0 ? 1 : 0;
    if (frames > 0 && first_frame_s < 0)
      first_frame_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  EXPECT_TRUE(WIFSIGNALED(raw) && WTERMSIG(raw) == SIGKILL);
  EXPECT_GE(frames, 30u) << "the run did not get going";
  EXPECT_EQ(most_hidden, 1u);
  // Seconds, not the minutes a check per frame name took: generous for a loaded machine.
  EXPECT_GE(first_frame_s, 0.0);
  EXPECT_LT(first_frame_s, 20.0);
  const std::vector<std::string> left = entries();
  ASSERT_EQ(left.size(), 1u) << joined(left);
  EXPECT_EQ(left[0].rfind(".run.pvd.", 0), 0u) << left[0];
  EXPECT_TRUE(fs::is_directory(dir_ / left[0]));
}

TEST_F(CliOutputs, AnInterruptedOrFailedPvdRunLeavesNothing) {
  // SIGTERM: the handler empties and removes the staging folder.
  const std::string command = "cd '" + dir_.string() + "' && ('" SOFTMANIP_CLI "' simulate default --steps 2000000 "
                              "--output run.pvd >/dev/null 2>&1 & p=$!; sleep 2; kill -TERM $p; wait $p; echo $? > "
                              "status.txt)";
  ASSERT_EQ(std::system(command.c_str()), 0);
  EXPECT_EQ(std::stoi(slurp(dir_ / "status.txt")), 128 + SIGTERM);
  fs::remove(dir_ / "status.txt");
  EXPECT_EQ(joined(entries()), "");
  // A step that fails after frames were written: exit 3, and the staged frames are gone.
  write("soft.json", R"({"material": {"mu": 1e-3}, "gravity": [0, -1e6]})");
  const Outcome r = run("simulate soft.json --steps 50 --max-iterations 2 --output run.pvd");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_EQ(joined(entries()), "soft.json ");
}

// ---- short messages -----------------------------------------------------------------------------

TEST_F(CliOutputs, AnOversizedTokenIsCutInTheMessageWhichNamesWhere) {
  const std::string big(10'000'000, 'x'), digits(10'000'000, '9');
  struct Case {
    std::string name, scene, expected;
    std::size_t limit = 300;
  };
  const std::vector<Case> cases = {
      {"number", R"({"density": )" + digits + "}", "softmanip: error: /density: number is not finite (number overflow "
                                                   "parsing '9999"},
      {"nested number", R"({"mesh": {"bar": {"columns": )" + digits + "}}}",
       "/mesh/bar/columns: number is not finite"},
      {"string value", R"({"pin_mode": ")" + big + "\"}", "/pin_mode: unknown pin mode 'xxxx"},
      {"material model", R"({"material": {"model": ")" + big + "\"}}", "/material/model: unknown material model 'xxx"},
      {"unterminated string", R"({"name": ")" + big, "s.json: malformed JSON (byte "},
      {"key", R"({"material": {")" + big + "\": 1}}", "/material/xxxx"},
      {"duplicate key", "{\"" + big + "\": 1, \"" + big + "\": 2}", "duplicate key 'xxxx"},
      // The key is shown once, cut, and the 17 keys allowed at the top are listed.
      {"top-level key", "{\"" + big + "\": 1}", "unknown key of 10000000 bytes; expected one of: name,", 400},
  };
  for (const Case& c : cases) {
    write("s.json", c.scene);
    const Outcome r = run("statics s.json");
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.err.substr(0, 500);
    EXPECT_LT(r.err.size(), c.limit) << c.name << ": " << r.err.substr(0, 500);
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.name << ": " << r.err.substr(0, 500);
    EXPECT_NE(r.err.find(" bytes)"), std::string::npos) << c.name << ": the length is given: " << r.err.substr(0, 500);
  }
  // Keyframes, read by the library's keyframe parser.
  write("keys.json", "[{\"time\": 0, \"" + big + "\": [0, 0, 0, 0, 0, 0]}]");
  const Outcome r = run("simulate default --steps 2 --keyframes keys.json");
  EXPECT_EQ(r.status, 2) << r.err.substr(0, 500);
  EXPECT_LT(r.err.size(), 300u) << r.err.substr(0, 500);
  EXPECT_NE(r.err.find("keys.json#/0/xxxx"), std::string::npos) << r.err.substr(0, 500);
}

TEST_F(CliOutputs, AnOversizedOptionValueIsCutInTheMessage) {
  const std::string big(100'000, '7'); // the kernel allows 128 kB per argument
  Outcome r = run("statics default --control 0,0,0,0,0,x" + big);
  EXPECT_EQ(r.status, 2) << r.err.substr(0, 500);
  EXPECT_LT(r.err.size(), 300u) << r.err.substr(0, 500);
  EXPECT_NE(r.err.find("--control: value 6 (\"x777"), std::string::npos) << r.err.substr(0, 500);
  r = run("statics" + big);
  EXPECT_EQ(r.status, 2) << r.err.substr(0, 500);
  EXPECT_LT(r.err.size(), 400u) << r.err.substr(0, 500);
}

// ---- out of memory -----------------------------------------------------------------------------

TEST_F(CliOutputs, RunningOutOfMemoryWhileReadingALargeSceneIsStatus4NeverAnAbort) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  // An explicit mesh of 300k vertices and 600k triangles (18 MB of JSON, a tree of 3M values):
  // under these limits the parse, the mesh or the model runs out of memory, and the JSON tree is
  // freed while the error unwinds (nlohmann's destructor allocates, which used to end in
  // std::terminate, status 134).
  // Appended piece by piece: GCC 12 flags "[" + std::string (an insert) with a false -Wrestrict.
  std::string scene = R"({"mesh": {"vertices": [)";
  const auto item = [&scene](std::initializer_list<int> values) {
    if (scene.back() == ']') scene += ',';
    scene += '[';
    for (const int v : values) {
      if (scene.back() != '[') scene += ',';
      scene += std::to_string(v);
    }
    scene += ']';
  };
  const int columns = 1500, rows = 200;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) item({i, j});
  scene += R"(], "triangles": [)";
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i + 1 < columns; ++i) {
      const int a = j * columns + i, b = a + 1, c = a + columns, d = c + 1;
      item({a, b, d});
      item({a, d, c});
    }
  scene += "]}}";
  write("big.json", scene);
  int out_of_memory = 0;
  for (int limit = 150000; limit <= 350000; limit += 50000) {
    const std::string command = "cd '" + dir_.string() + "' && ulimit -v " + std::to_string(limit) +
                                " && MALLOC_ARENA_MAX=2 timeout 120 '" SOFTMANIP_CLI
                                "' statics big.json --output r.json >/dev/null 2>err.txt";
    const int raw = std::system(command.c_str());
    const int status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    const std::string err = slurp(dir_ / "err.txt");
    // 2: the scene (no handles) read in full; 4: out of memory on the way. Never 134 (SIGABRT)
    // nor 124 (timeout).
    EXPECT_TRUE(status == 2 || status == 4) << "ulimit -v " << limit << ": status " << status << "\n" << err;
    if (status == 4) {
      ++out_of_memory;
      EXPECT_EQ(err.rfind("softmanip: error: out of memory", 0), 0u) << err;
    }
    EXPECT_FALSE(exists("r.json"));
  }
  EXPECT_GT(out_of_memory, 0) << "no limit ran out of memory: the test would not test it";
}

} // namespace
