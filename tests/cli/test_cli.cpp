// The `softmanip` command-line tool, run as a user would: exit statuses, files written (or not),
// messages. Each test runs the built binary (SOFTMANIP_CLI) in a fresh temporary directory.

#include <gtest/gtest.h>

#include "cli_fixture.hpp"
#include "ulimit.hpp"
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

using namespace softmanip::test;
using nlohmann::json;

class Cli : public CliFixture {
protected:
  json read_json(const std::string& name) const { return json::parse(slurp(dir_ / name)); }
  /// The files in the test directory, besides `keep`.
  std::vector<std::string> files_except(const std::string& keep = "") const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename() != keep) names.push_back(e.path().filename().string());
    return names;
  }
  bool is_png(const std::string& name) const {
    const std::string bytes = slurp(dir_ / name);
    return bytes.size() > 8 && bytes.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) == 0;
  }
};

/// Every number in j is finite and every position is an [x, y] pair of numbers.
void expect_positions(const json& positions, std::size_t n) {
  ASSERT_TRUE(positions.is_array());
  ASSERT_EQ(positions.size(), n);
  for (const json& p : positions) {
    ASSERT_TRUE(p.is_array());
    ASSERT_EQ(p.size(), 2u);
    for (const json& v : p) {
      ASSERT_TRUE(v.is_number());
      EXPECT_TRUE(std::isfinite(v.get<double>()));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// statics

TEST_F(Cli, StaticsDefaultWritesResult) {
  const Outcome r = run("statics default --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("converged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("90 nodes"), std::string::npos) << r.out;
  ASSERT_TRUE(exists("result.json"));
  EXPECT_FALSE(exists("result.json.tmp"));
  const json j = read_json("result.json");
  expect_positions(j.at("positions"), 90);
  EXPECT_EQ(j.at("converged"), true);
  EXPECT_GE(j.at("iterations").get<int>(), 1);
  for (const char* key : {"energy", "gradient_norm", "force_scale"}) {
    ASSERT_TRUE(j.at(key).is_number()) << key;
    EXPECT_TRUE(std::isfinite(j.at(key).get<double>())) << key;
  }
  EXPECT_TRUE(j.at("message").is_string());
  EXPECT_EQ(j.at("control").size(), 6u);
  EXPECT_TRUE(j.at("scene").is_object());
}

// ---------------------------------------------------------------------------------------------
// result files: the scene referred to or embedded

/// A small bar held at both ends, with gravity (a scene file, so results refer to it).
constexpr const char* kSmallBar = R"({"mesh": {"bar": {"columns": 12, "rows": 3}}, "pin_mode": "exact"})";

TEST_F(Cli, StaticsResultRefersToItsSceneFileOrEmbedsIt) {
  fs::create_directories(dir_ / "scenes");
  fs::create_directories(dir_ / "out");
  write("scenes/bar.json", kSmallBar);
  Outcome r = run("statics scenes/bar.json --output out/ref.json --fields all");
  ASSERT_EQ(r.status, 0) << describe(r);
  r = run("statics scenes/bar.json --output out/embedded.json --fields all --embed-scene");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json ref = read_json("out/ref.json"), embedded = read_json("out/embedded.json");
  // The reference: the path relative to the result's folder, the file's size and hash; no mesh.
  EXPECT_FALSE(ref.contains("scene"));
  EXPECT_EQ(ref.at("scene_file"), "../scenes/bar.json");
  EXPECT_EQ(ref.at("scene_file_size").get<std::size_t>(), std::string(kSmallBar).size());
  EXPECT_EQ(ref.at("scene_file_hash").get<std::string>().rfind("fnv1a64:", 0), 0u) << ref.at("scene_file_hash");
  EXPECT_FALSE(ref.contains("mesh_file_hash")); // a bar reads no mesh file
  // The embedded form carries the scene with its mesh and no reference.
  ASSERT_TRUE(embedded.contains("scene"));
  EXPECT_FALSE(embedded.contains("scene_file"));
  EXPECT_EQ(embedded.at("scene").at("mesh").at("vertices").size(), 36u);
  EXPECT_EQ(embedded.at("scene").at("pin_mode"), "exact");
  // Both hold the same numbers, bit for bit (same solve; both written by the same number writer).
  for (const char* key : {"positions", "control", "fields", "energy", "gradient_norm", "residual"})
    EXPECT_EQ(ref.at(key), embedded.at(key)) << key;
  // --embed-scene needs a JSON output to embed into: refused otherwise, naming the option.
  for (const char* args : {"statics scenes/bar.json --embed-scene", "statics scenes/bar.json --output out/e.vtu --embed-scene",
                           "simulate scenes/bar.json --steps 1 --output out/e.pvd --embed-scene"}) {
    const Outcome bad = run(args);
    EXPECT_EQ(bad.status, 2) << args << "\n" << describe(bad);
    EXPECT_NE(bad.err.find("--embed-scene: needs a JSON --output"), std::string::npos) << bad.err;
  }
  EXPECT_FALSE(exists("out/e.vtu"));
  // Floating-point values stay floating-point in the file ("0.0", not "0").
  EXPECT_TRUE(ref.at("control").at(0).is_number_float());
  // The exact pins hold the left handle's nodes where the scene puts them, exactly.
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(ref.at("positions").at(i), embedded.at("scene").at("mesh").at("vertices").at(i)) << "node " << i;
  // render and its .vtu conversion read both forms, from another working directory too.
  for (const char* name : {"out/ref.json", "out/embedded.json"}) {
    r = run(std::string("render ") + name + " --output out/p.png");
    EXPECT_EQ(r.status, 0) << describe(r);
    EXPECT_TRUE(is_png("out/p.png"));
  }
  r = run("render out/ref.json --output out/ref.vtu");
  EXPECT_EQ(r.status, 0) << describe(r);
  const std::string from_out =
      "cd '" + (dir_ / "out").string() + "' && '" SOFTMANIP_CLI "' render ref.json --output q.png >/dev/null 2>&1";
  EXPECT_EQ(std::system(from_out.c_str()), 0);
  EXPECT_TRUE(is_png("out/q.png"));
}

TEST_F(Cli, SimulateFramesReferToTheSceneFileOrEmbedIt) {
  write("bar.json", kSmallBar);
  Outcome r = run("simulate bar.json --steps 3 --output ref.json --fields J");
  ASSERT_EQ(r.status, 0) << describe(r);
  r = run("simulate bar.json --steps 3 --output embedded.json --fields J --embed-scene");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json ref = read_json("ref.json"), embedded = read_json("embedded.json");
  EXPECT_EQ(ref.at("scene_file"), "bar.json");
  EXPECT_FALSE(ref.contains("scene"));
  EXPECT_EQ(embedded.at("scene").at("mesh").at("vertices").size(), 36u);
  ASSERT_EQ(ref.at("frames").size(), 4u);
  EXPECT_EQ(ref.at("frames"), embedded.at("frames")); // the same numbers, frame by frame
  EXPECT_EQ(ref.at("frames")[3].at("fields").at("J").size(), 44u);
  for (const char* name : {"ref.json", "embedded.json"}) {
    r = run(std::string("render ") + name + " --output p.png");
    EXPECT_EQ(r.status, 0) << describe(r);
    EXPECT_NE(r.out.find("rendered frames"), std::string::npos) << r.out;
  }
  write("bar.json", std::string(kSmallBar) + "\n");
  r = run("render ref.json --output q.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("\"bar.json\" has changed"), std::string::npos) << r.err;
  EXPECT_EQ(run("render embedded.json --output q.png").status, 0) << "an embedded scene needs no file";
}

TEST_F(Cli, RenderOfAResultWhoseSceneIsMissingOrChangedIsStatus2) {
  write("bar.json", kSmallBar);
  ASSERT_EQ(run("statics bar.json --output r.json").status, 0);
  // Changed: one more space changes the size and the hash.
  write("bar.json", std::string(kSmallBar) + " ");
  Outcome r = run("render r.json --output p.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/scene_file_hash"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\"bar.json\" has changed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--embed-scene"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("p.png"));
  // Same size, other content: the hash tells.
  std::string same_size = kSmallBar;
  same_size.replace(same_size.find("12"), 2, "13");
  write("bar.json", same_size);
  r = run("render r.json --output p.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("has changed"), std::string::npos) << r.err;
  // Missing.
  fs::remove(dir_ / "bar.json");
  r = run("render r.json --output p.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/scene_file"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\"bar.json\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("p.png"));
  // Restored: readable again.
  write("bar.json", kSmallBar);
  r = run("render r.json --output p.png");
  EXPECT_EQ(r.status, 0) << describe(r);
  // A reference without its size or hash is refused with the key.
  json j = read_json("r.json");
  j.erase("scene_file_hash");
  write("nohash.json", j.dump());
  r = run("render nohash.json --output p2.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/scene_file_hash"), std::string::npos) << r.err;
}

TEST_F(Cli, StaticsTimingsPrintEveryPhase) {
  write("bar.json", kSmallBar);
  const Outcome r = run("statics bar.json --output r.json --timings");
  ASSERT_EQ(r.status, 0) << describe(r);
  for (const char* phase : {"parse", "mesh generation", "model", "TBB init", "layout", "analysis", "solve (",
                            "result writing", "total"}) {
    const std::size_t at = r.err.find("softmanip: timing: " + std::string(phase));
    ASSERT_NE(at, std::string::npos) << phase << "\n" << r.err;
    // Each line ends in a number of milliseconds.
    const std::size_t end = r.err.find('\n', at);
    ASSERT_NE(end, std::string::npos);
    const std::string line = r.err.substr(at, end - at);
    EXPECT_EQ(line.substr(line.size() - 3), " ms") << line;
    const std::size_t number = line.find_last_of(' ', line.size() - 4);
    EXPECT_GE(std::stod(line.substr(number + 1)), 0.0) << line;
  }
  EXPECT_EQ(r.out.find("timing"), std::string::npos) << "timings go to stderr only";
  // Without the flag: none.
  EXPECT_EQ(run("statics bar.json").err.find("timing"), std::string::npos);
}

TEST_F(Cli, StaticsPngHasPngSignature) {
  const Outcome r = run("statics default --png picture.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  ASSERT_TRUE(exists("picture.png"));
  EXPECT_TRUE(is_png("picture.png"));
  EXPECT_EQ(files_except().size(), 1u) << "no temporary file may remain";
}

TEST_F(Cli, ControlMovesLeftHandleInBothSpellings) {
  const Outcome base = run("statics default --output base.json");
  ASSERT_EQ(base.status, 0) << describe(base);
  const Outcome joined = run("statics default --control=-0.1,0,0,0,0,0 --output joined.json");
  ASSERT_EQ(joined.status, 0) << describe(joined);
  const Outcome separate = run("statics default --control -0.1,0,0,0,0,0 --output separate.json");
  ASSERT_EQ(separate.status, 0) << describe(separate);
  const Outcome leading_dot = run("statics default --control -.1,0,0,0,0,0 --output dot.json");
  ASSERT_EQ(leading_dot.status, 0) << describe(leading_dot);

  const json b = read_json("base.json").at("positions");
  for (const char* name : {"joined.json", "separate.json", "dot.json"}) {
    const json m = read_json(name).at("positions");
    ASSERT_EQ(m.size(), 90u);
    // The default bar has 3 rows: nodes 0, 1, 2 are the left column (glued to handle 0),
    // nodes 87, 88, 89 the right one.
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(m[i][0].get<double>() - b[i][0].get<double>(), -0.1, 1e-3) << name << " node " << i;
      EXPECT_NEAR(m[i][1].get<double>() - b[i][1].get<double>(), 0.0, 1e-3) << name << " node " << i;
      EXPECT_NEAR(m[89 - i][0].get<double>() - b[89 - i][0].get<double>(), 0.0, 1e-3) << name;
    }
    EXPECT_EQ(read_json(name).at("control")[0].get<double>(), -0.1) << name;
  }
}

TEST_F(Cli, WrongControlCountIsBadInput) {
  const Outcome r = run("statics default --control=-0.1,0,0,0 --output result.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: --control: expected 6 values (3 per handle), got 4"), std::string::npos)
      << r.err;
  EXPECT_FALSE(exists("result.json"));
}

TEST_F(Cli, MalformedControlIsBadInput) {
  for (const char* control : {"--control=0,0,abc,0,0,0", "--control=0,,0,0,0,0", "--control=0,0,0,0,0,inf",
                              "--control 0,0,0,0,0,1e999"}) {
    const Outcome r = run(std::string("statics default ") + control + " --output result.json");
    EXPECT_EQ(r.status, 2) << control << "\n" << describe(r);
    EXPECT_NE(r.err.find("--control"), std::string::npos) << r.err;
    EXPECT_FALSE(exists("result.json"));
  }
}

TEST_F(Cli, UnsupportedOutputExtensionsWriteNothing) {
  Outcome r = run("statics default --output result.json --png picture.jpg");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--png"), std::string::npos) << r.err;
  r = run("statics default --output result.txt --png picture.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--output"), std::string::npos) << r.err;
  r = run("render default --output picture.bmp");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_TRUE(files_except().empty());
}

TEST_F(Cli, UnwritableOutputPathWritesNothing) {
  const Outcome r = run("statics default --output no/such/dir/result.json --png picture.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: --output:"), std::string::npos) << r.err;
  EXPECT_TRUE(files_except().empty());
}

TEST_F(Cli, StaticsFailureIsStatus3AndWritesNothing) {
  // A load far beyond what the bar can carry: Newton hits its iteration limit.
  write("overload.json", R"({"loads": [{"node": 45, "force": [0, -1e12]}]})");
  // The automatic load steps that follow cannot carry it either; the failure names how far they got.
  const Outcome r = run("statics overload.json --output result.json --png picture.png");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: statics, automatic load steps:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("reached load factor"), std::string::npos) << r.err;
  EXPECT_EQ(files_except("overload.json").size(), 0u);
}

TEST_F(Cli, LegalExtremesConvergeAndPassTheirDerivativeChecks) {
  // Each of these was either accepted unconverged, stuck at a round-off floor or false-failed its
  // derivative check while the stopping test and the check's floor ignored κ, the pins and inertia.
  write("stiff.json", R"({"material": {"mu": 1e9, "kappa": 1e9}})");
  Outcome r = run("statics stiff.json --output stiff_result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json stiff = read_json("stiff_result.json");
  EXPECT_GE(stiff.at("iterations").get<int>(), 1) << "the rest state is no equilibrium under gravity";
  EXPECT_LE(stiff.at("residual").get<double>(), 1e-9 * stiff.at("force_scale").get<double>());
  write("pins.json", R"({"pin_stiffness": 1e10})");
  EXPECT_EQ(run("statics pins.json").status, 0);
  write("small_step.json", R"({"timestep": 1e-7})");
  r = run("simulate small_step.json --steps 3");
  EXPECT_EQ(r.status, 0) << describe(r);
  for (const char* text : {R"({"material": {"mu": 10}})", R"({"material": {"youngs_modulus": 3000, "poisson_ratio": 0.49}})",
                           R"({"pin_stiffness": 1e10})", R"({"material": {"mu": 1, "kappa": 1e4}})"}) {
    write("check.json", text);
    r = run("check-derivatives check.json");
    EXPECT_EQ(r.status, 0) << text << "\n" << describe(r);
  }
}

TEST_F(Cli, StaticsFarFromEquilibriumBacksOffIntoAutomaticLoadSteps) {
  // A soft, nearly incompressible bar (nu ~ 0.4999) folds under its weight: one Newton solve from
  // rest stalls at the iteration limit far from equilibrium, and statics backs off into load steps.
  write("fold.json", R"({"material": {"mu": 1, "kappa": 1e4}})");
  Outcome r = run("statics fold.json --output fold_result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("load steps:  automatic, "), std::string::npos) << r.out;
  const json fold = read_json("fold_result.json");
  EXPECT_TRUE(fold.at("load_steps_automatic").get<bool>());
  EXPECT_GE(fold.at("load_steps").get<int>(), 2);
  EXPECT_EQ(fold.at("load_factors").back().get<double>(), 1.0);
  EXPECT_EQ(fold.at("load_factors").size(), fold.at("load_step_iterations").size());
  // --load-steps N forces N steps: one solve fails far from equilibrium and says what helps.
  r = run("statics fold.json --load-steps 1");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("still far from equilibrium: try more --load-steps or a larger --max-iterations"),
            std::string::npos) << r.err;
  r = run("statics fold.json --max-iterations 400 --load-steps 1");
  EXPECT_EQ(r.status, 0) << describe(r);
  // Near equilibrium (two iterations on the default bar) the advice is not load steps.
  r = run("statics default --max-iterations 2 --load-steps 1");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_EQ(r.err.find("far from equilibrium:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not far from equilibrium"), std::string::npos) << r.err;
  // ik from the folding start reaches its initial statics the same way, and says so.
  r = run("ik fold.json --max-iterations 1");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("initial statics:   the initial statics stalled far from equilibrium"), std::string::npos)
      << r.out;
}

TEST_F(Cli, TinyActuatorControlsConvergeAndCheckGradientPassesOnTheActuatorScenes) {
  const std::string scenes = std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/";
  for (const char* control : {"1e-5", "1e-8", "1e-12"}) {
    const Outcome r = run("statics '" + scenes + "cable-finger.json' --control " + control);
    EXPECT_EQ(r.status, 0) << control << "\n" << describe(r);
    if (std::string(control) != "1e-5") { // a tiny control converges at once
      EXPECT_NE(r.out.find("converged:   yes after 1 Newton"), std::string::npos) << control << "\n" << r.out;
    }
  }
  Outcome r = run("statics '" + scenes + "pneumatic-actuator.json' --control 1e-3,1e-3,1e-3,1e-3,1e-3,1e-3");
  EXPECT_EQ(r.status, 0) << describe(r);
  for (const char* scene : {"cable-finger.json", "pneumatic-actuator.json"}) {
    r = run("check-gradient '" + scenes + scene + "'");
    EXPECT_EQ(r.status, 0) << scene << "\n" << describe(r);
  }
}

// ---------------------------------------------------------------------------------------------
// Bad scenes: exit 2, the JSON path named, nothing written.

struct BadScene {
  const char* name;
  const char* json;  ///< nullptr: the file does not exist
  const char* where; ///< expected in the message
};

const BadScene bad_scenes[] = {
    {"malformed_json", R"({"density": 1,)", "bad.json: malformed JSON"},
    {"unknown_key", R"({"desnity": 2})", "/desnity"},
    {"wrong_type", R"({"density": "heavy"})", "/density"},
    {"handle_node_out_of_range", R"({"handles": [{"nodes": [0, 1000]}]})", "/handles/0/nodes/1"},
    {"inverted_triangle",
     R"({"mesh": {"vertices": [[0, 0], [1, 0], [0, 1]], "triangles": [[0, 2, 1]]}})", "/mesh/triangles/0"},
    {"negative_mu", R"({"material": {"mu": -1}})", "/material/mu"},
    {"zero_timestep", R"({"timestep": 0})", "/timestep"},
    {"box_selects_no_node", R"({"handles": [{"box": [[5, 5], [6, 6]]}]})", "/handles/0/box"},
    {"feature_outside_mesh", R"({"features": [{"point": [5, 5]}], "targets": [[0, 0]]})", "/features/0/point"},
    {"missing_file", nullptr, "bad.json: cannot read file: no such file"},
};

TEST_F(Cli, BadScenesAreBadInputAndWriteNothing) {
  for (const BadScene& c : bad_scenes) {
    SCOPED_TRACE(c.name);
    fs::remove(dir_ / "bad.json");
    if (c.json) write("bad.json", c.json);
    const std::vector<std::string> commands = {
        "statics bad.json --output result.json --png picture.png",
        "simulate bad.json --steps 2 --output frames.json --png last.png",
        "check-derivatives bad.json --json",
        "render bad.json --output picture.png",
        "ik bad.json --output result.json --png picture.png --plot plot.png",
        "check-gradient bad.json --json",
    };
    for (const std::string& command : commands) {
      const Outcome r = run(command);
      EXPECT_EQ(r.status, 2) << command << "\n" << describe(r);
      EXPECT_NE(r.err.find(std::string("softmanip: error: ") + c.where), std::string::npos)
          << command << "\n" << r.err;
      EXPECT_TRUE(r.out.empty()) << command << "\n" << r.out;
      EXPECT_TRUE(files_except("bad.json").empty()) << command;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// simulate

TEST_F(Cli, SimulateDefaultWritesFrames) {
  const Outcome r = run("simulate default --steps 5 --output frames.json --png last.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("kinetic energy"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << "no progress bar when stderr is not a terminal: " << r.err;
  EXPECT_TRUE(is_png("last.png"));
  const json j = read_json("frames.json");
  EXPECT_EQ(j.at("timestep").get<double>(), 0.01);
  const json& frames = j.at("frames");
  ASSERT_EQ(frames.size(), 6u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_NEAR(frames[k].at("time").get<double>(), 0.01 * static_cast<double>(k), 1e-15);
    expect_positions(frames[k].at("positions"), 90);
  }
  // Frame 0 is the rest state: the default bar's nodes on a regular grid from (0, 0.45).
  const json& first = frames[0].at("positions");
  EXPECT_EQ(first[0][0].get<double>(), 0.0);
  EXPECT_EQ(first[0][1].get<double>(), 0.45);
  EXPECT_NEAR(first[89][0].get<double>(), 1.0, 1e-15);
  EXPECT_NEAR(first[89][1].get<double>(), 0.55, 1e-15);
  // Under gravity the bar sags: the middle moves down.
  EXPECT_LT(frames[5].at("positions")[46][1].get<double>(), first[46][1].get<double>());
  EXPECT_TRUE(j.at("scene").is_object());
}

TEST_F(Cli, SimulateTimestepOption) {
  const Outcome r = run("simulate default --steps 2 --timestep 0.005 --output frames.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("frames.json");
  EXPECT_EQ(j.at("timestep").get<double>(), 0.005);
  EXPECT_EQ(j.at("frames").size(), 3u);
}

TEST_F(Cli, SimulateBadOptionsAreBadInput) {
  for (const char* args : {"--steps 0", "--steps -2", "--steps two", "--steps 2 --timestep 0",
                           "--steps 2 --timestep -0.01", "", "--steps 2 --png last.gif"}) {
    const Outcome r = run(std::string("simulate default ") + args + " --output frames.json");
    EXPECT_EQ(r.status, 2) << args << "\n" << describe(r);
    EXPECT_NE(r.err.find("softmanip: error: "), std::string::npos) << r.err;
    EXPECT_TRUE(files_except().empty()) << args;
  }
}

TEST_F(Cli, SimulateFailureIsStatus3AndWritesNothing) {
  write("overload.json", R"({"loads": [{"node": 45, "force": [0, -1e12]}]})");
  const Outcome r = run("simulate overload.json --steps 3 --output frames.json --png last.png");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: step 1:"), std::string::npos) << r.err;
  EXPECT_EQ(files_except("overload.json").size(), 0u);
}

// ---------------------------------------------------------------------------------------------
// check-derivatives

TEST_F(Cli, CheckDerivativesDefaultPasses) {
  const Outcome r = run("check-derivatives default");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("elastic"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("perturbed"), std::string::npos) << r.out;
}

TEST_F(Cli, CheckDerivativesJson) {
  const Outcome r = run("check-derivatives default --control=0.01,-0.02,0.03,0,0.1,-0.2 --json");
  EXPECT_EQ(r.status, 0) << describe(r);
  const json j = json::parse(r.out);
  EXPECT_EQ(j.at("passed"), true);
  ASSERT_EQ(j.at("states").size(), 2u);
  EXPECT_EQ(j["states"][0].at("name"), "rest");
  EXPECT_EQ(j["states"][1].at("name"), "perturbed");
  for (const json& state : j.at("states")) {
    EXPECT_EQ(state.at("passed"), true) << state.dump(2);
    std::vector<std::string> terms;
    for (const json& c : state.at("checks")) {
      terms.push_back(c.at("term"));
      for (const char* key : {"gradient_abs_error", "gradient_rel_error", "hessian_abs_error", "hessian_rel_error"})
        EXPECT_TRUE(c.at(key).is_number()) << key;
      EXPECT_TRUE(c.at("passed").is_boolean());
    }
    EXPECT_EQ(terms, (std::vector<std::string>{"elastic", "pins", "external", "total"}));
  }
}

TEST_F(Cli, CheckDerivativesStvkPasses) {
  write("stvk.json", R"({"material": {"model": "stvk"}})");
  const Outcome r = run("check-derivatives stvk.json --control=0.01,-0.02,0.03,0,0.1,-0.2 --json");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(json::parse(r.out).at("passed"), true) << r.out;
}

TEST_F(Cli, UnknownMaterialModelIsAnInputError) {
  write("bad.json", R"({"material": {"model": "stvk2"}})");
  const Outcome r = run("statics bad.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/material/model"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("neo-hookean, stvk"), std::string::npos) << r.err;
}

TEST_F(Cli, CheckDerivativesFailureIsStatus1) {
  // A tolerance no finite difference can meet.
  const Outcome r = run("check-derivatives default --tolerance 1e-30 --json");
  EXPECT_EQ(r.status, 1) << describe(r);
  EXPECT_EQ(json::parse(r.out).at("passed"), false);
}

// ---------------------------------------------------------------------------------------------
// render

TEST_F(Cli, RenderResultJson) {
  ASSERT_EQ(run("statics default --control=0,0,0,0.1,0,0.3 --output result.json").status, 0);
  const Outcome r = run("render result.json --output picture.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(is_png("picture.png"));
  EXPECT_NE(r.out.find("result"), std::string::npos) << r.out;
}

TEST_F(Cli, RenderSceneFramesAndSvg) {
  write("scene.json", R"({"mesh": {"bar": {"columns": 10, "rows": 2}}, "density": 2})");
  Outcome r = run("render scene.json --output scene.svg");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(slurp(dir_ / "scene.svg").find("<svg"), std::string::npos);
  r = run("render default --output default.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(is_png("default.png"));
  ASSERT_EQ(run("simulate scene.json --steps 2 --output frames.json").status, 0);
  r = run("render frames.json --output last.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(is_png("last.png"));
}

TEST_F(Cli, RenderBadResultNamesJsonPath) {
  ASSERT_EQ(run("statics default --output result.json").status, 0);
  json j = read_json("result.json");
  j["positions"][3] = json::array({1.0});
  write("broken.json", j.dump());
  Outcome r = run("render broken.json --output picture.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/positions/3"), std::string::npos) << r.err;
  j = read_json("result.json");
  j["scene"]["material"]["mu"] = -5;
  write("broken.json", j.dump());
  r = run("render broken.json --output picture.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/scene/material/mu"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("picture.png"));
}

// ---------------------------------------------------------------------------------------------
// ik

/// Features moved up and pulled slightly apart (0.6 between them, 0.52 at rest): the bar stays in
/// tension, so Gauss-Newton goes straight there.
constexpr const char* reachable_targets = "0.2,0.55,0.8,0.5";
constexpr const char* vertical_targets = "0.5,0.75,0.5,0.25";

/// The default bar held by its left end only (one handle: 3 controls).
constexpr const char* one_handle_scene = R"({
  "mesh": {"bar": {"length": 1, "height": 0.1, "columns": 30, "rows": 3, "origin": [0, 0.45]}},
  "handles": [{"box": [[-0.01, 0.44], [0.01, 0.56]]}]
})";

void expect_consistent_ik_result(const json& j) {
  for (const char* key : {"control", "positions", "objective", "max_feature_error", "iterations", "converged",
                          "reachable", "outcome", "handle_angles_degrees", "max_stretch", "message", "history", "history_detail", "method", "gradient", "regularizer",
                          "features", "targets", "rigid_fit", "time_ms", "scene"})
    ASSERT_TRUE(j.contains(key)) << key;
  expect_positions(j.at("positions"), j.at("scene").at("mesh").at("vertices").size());
  ASSERT_EQ(j.at("history").size(), j.at("history_detail").size());
  ASSERT_GE(j.at("history").size(), 1u);
  EXPECT_EQ(j.at("history").size(), static_cast<std::size_t>(j.at("iterations").get<int>()) + 1)
      << "iteration 0 plus one entry per iteration";
  for (std::size_t k = 0; k < j.at("history").size(); ++k)
    EXPECT_EQ(j["history"][k], j["history_detail"][k].at("objective"));
  // The embedded scene carries the targets used, so `render` draws them.
  EXPECT_EQ(j.at("scene").at("targets"), j.at("targets"));
  EXPECT_EQ(j.at("features").size(), j.at("targets").size());
}

TEST_F(Cli, IkReachesMovedTargets) {
  const Outcome r = run(std::string("ik default --targets ") + reachable_targets +
                        " --output result.json --png picture.png --plot plot.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* text : {"O_targets", "statics", "Newton", "gauss-newton", "targets reached", "handle angles"})
    EXPECT_NE(r.out.find(text), std::string::npos) << text << "\n" << r.out;
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  EXPECT_EQ(j.at("converged"), true) << j.at("message");
  EXPECT_EQ(j.at("reachable"), true);
  EXPECT_EQ(j.at("outcome"), "reached");
  EXPECT_NE(r.out.find("outcome:           targets reached"), std::string::npos) << r.out;
  EXPECT_LT(j.at("objective").get<double>(), 1e-12);
  EXPECT_LE(j.at("iterations").get<int>(), 10);
  EXPECT_EQ(j.at("max_stretch").at("exceeded"), false);
  EXPECT_EQ(j.at("handle_angles_degrees").size(), 2u);
  const json& history = j.at("history");
  for (std::size_t k = 1; k < history.size(); ++k)
    EXPECT_LE(history[k].get<double>(), history[k - 1].get<double>()) << "iteration " << k;
  EXPECT_EQ(j.at("method"), "gauss-newton");
  EXPECT_EQ(j.at("regularizer").at("weight").get<double>(), 0.0);
  EXPECT_EQ(j.at("targets"), json::parse("[[0.2, 0.55], [0.8, 0.5]]"));
  for (std::size_t f = 0; f < 2; ++f)
    for (std::size_t k = 0; k < 2; ++k)
      EXPECT_NEAR(j["features"][f][k].get<double>(), j["targets"][f][k].get<double>(), 1e-5);
  EXPECT_TRUE(is_png("picture.png"));
  EXPECT_TRUE(is_png("plot.png"));
  EXPECT_EQ(files_except().size(), 3u) << "no temporary file may remain";

  const Outcome rendered = run("render result.json --output again.png");
  ASSERT_EQ(rendered.status, 0) << describe(rendered);
  EXPECT_TRUE(is_png("again.png"));
}

TEST_F(Cli, IkCompressedTargetsAreReachedByLbfgs) {
  // Features pushed together (0.41 apart, 0.52 at rest) compress the bar: Gauss-Newton can end on
  // the buckling point where the equilibrium branch folds (exit 0 with the best fit found);
  // L-BFGS goes around it.
  const Outcome gn = run("ik default --targets 0.3,0.55,0.7,0.45 --output gn.json");
  ASSERT_EQ(gn.status, 0) << describe(gn);
  const json a = read_json("gn.json");
  expect_consistent_ik_result(a);
  EXPECT_EQ(a.at("reachable").get<bool>(), a.at("objective").get<double>() < 1e-12);
  const Outcome lbfgs = run("ik default --targets 0.3,0.55,0.7,0.45 --method lbfgs --output lbfgs.json");
  ASSERT_EQ(lbfgs.status, 0) << describe(lbfgs);
  const json b = read_json("lbfgs.json");
  EXPECT_EQ(b.at("reachable"), true) << b.at("message");
  EXPECT_LT(b.at("objective").get<double>(), 1e-12);
}

TEST_F(Cli, IkVerticalTargetsWithTheRegularizerTurnTheBar) {
  const Outcome r = run(std::string("ik default --targets ") + vertical_targets +
                        " --regularize --output result.json --plot plot.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  EXPECT_EQ(j.at("converged"), true) << j.at("message");
  EXPECT_EQ(j.at("regularizer").at("kind"), "rigidity");
  EXPECT_EQ(j.at("regularizer").at("weight").get<double>(), 1.0);
  EXPECT_NEAR(j.at("control")[4].get<double>(), -std::numbers::pi / 2, 0.05);
  EXPECT_NEAR(j.at("control")[5].get<double>(), -std::numbers::pi / 2, 0.05);
  EXPECT_LT(j.at("max_feature_error").get<double>(), 1e-4);
  EXPECT_LT(j.at("rigid_fit").at("rms").get<double>(), 0.015);
  EXPECT_NEAR(j.at("rigid_fit").at("angle").get<double>(), -std::numbers::pi / 2, 0.05);
  // The regularizer is in O, not in O_targets: they differ while the weight is non-zero.
  EXPECT_GT(j["history_detail"][1].at("objective").get<double>(),
            j["history_detail"][1].at("target_objective").get<double>());
  EXPECT_TRUE(is_png("plot.png"));
}

TEST_F(Cli, IkVerticalTargetsWithoutTheRegularizerCrumpleTheBar) {
  const Outcome r = run(std::string("ik default --targets ") + vertical_targets +
                        " --method gradient-descent --max-iterations 1000 --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  EXPECT_EQ(j.at("reachable"), true) << j.at("message");
  EXPECT_EQ(j.at("method"), "gradient-descent");
  EXPECT_LT(std::abs(j.at("control")[4].get<double>()), 0.5) << "the handles barely rotate";
  EXPECT_LT(std::abs(j.at("control")[5].get<double>()), 0.5);
  EXPECT_GT(j.at("rigid_fit").at("rms").get<double>(), 0.04) << "the bar is crumpled";
  // A long run prints its first and last rows only.
  EXPECT_NE(r.out.find("not shown"), std::string::npos) << r.out;
}

TEST_F(Cli, IkUnreachableTargetsAreNotAFailure) {
  write("one-handle.json", one_handle_scene);
  const Outcome r = run("ik one-handle.json --targets 0.1,0.5,1.7,0.5 --output result.json --png picture.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("outcome:           stationary: the targets are not reachable; best fit found"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("converged:"), std::string::npos) << "one outcome line, not converged + reachable\n" << r.out;
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  EXPECT_EQ(j.at("converged"), true);
  EXPECT_EQ(j.at("reachable"), false);
  EXPECT_EQ(j.at("outcome"), "stationary");
  EXPECT_GT(j.at("objective").get<double>(), 0.1);
  EXPECT_NE(j.at("message").get<std::string>().find("not reached"), std::string::npos) << j.at("message");
  EXPECT_EQ(j.at("control").size(), 3u);
  EXPECT_TRUE(is_png("picture.png"));
}

TEST_F(Cli, IkLbfgsWithTheFiniteDifferenceGradient) {
  const Outcome r = run(std::string("ik default --targets ") + reachable_targets +
                        " --method lbfgs --gradient fd-objective --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  EXPECT_EQ(j.at("method"), "lbfgs");
  EXPECT_EQ(j.at("gradient"), "fd-objective");
  EXPECT_EQ(j.at("reachable"), true) << j.at("message");
  EXPECT_EQ(j.at("scene").at("ik").at("gradient"), "fd-objective") << "the embedded scene reproduces the run";
}

TEST_F(Cli, IkRegularizeTakesAnOptionalWeightAnywhere) {
  struct Case {
    const char* args;
    double weight;
    const char* method;
  };
  const Case cases[] = {
      {"ik default --regularize --method lbfgs", 1.0, "lbfgs"},
      {"ik --regularize default", 1.0, "gauss-newton"},
      {"ik --regularize default --method lbfgs", 1.0, "lbfgs"},
      {"ik default --regularize", 1.0, "gauss-newton"},
      {"ik default --regularize 0.3", 0.3, "gauss-newton"},
      {"ik --regularize 0.3 default --method lbfgs", 0.3, "lbfgs"},
      {"ik default --regularize=0.3 --method lbfgs", 0.3, "lbfgs"},
      {"ik default --regularize 0", 0.0, "gauss-newton"},
  };
  for (const Case& c : cases) {
    fs::remove(dir_ / "result.json");
    const Outcome r = run(std::string(c.args) + " --targets " + vertical_targets + " --output result.json");
    ASSERT_EQ(r.status, 0) << c.args << "\n" << describe(r);
    const json j = read_json("result.json");
    EXPECT_EQ(j.at("regularizer").at("weight").get<double>(), c.weight) << c.args;
    EXPECT_EQ(j.at("method"), c.method) << c.args;
  }
}

TEST_F(Cli, IkIterationLimitIsAWarning) {
  const Outcome r = run(std::string("ik default --targets ") + vertical_targets +
                        " --method gradient-descent --max-iterations 2 --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.err.find("softmanip: warning: ik did not converge"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("outcome:           not converged: iteration limit reached"), std::string::npos) << r.out;
  const json j = read_json("result.json");
  EXPECT_EQ(j.at("converged"), false);
  EXPECT_EQ(j.at("outcome"), "iteration-limit");
  EXPECT_EQ(j.at("iterations"), 2);
  EXPECT_EQ(j.at("history").size(), 3u);
}

TEST_F(Cli, IkBadInputIsStatus2AndWritesNothing) {
  write("newton.json", R"({"ik": {"method": "newton"}})");
  write("no-iterations.json", R"({"ik": {"max_iterations": 0}})");
  write("elastic.json", R"({"ik": {"regularizer": {"kind": "elastic", "weight": 1}}})");
  write("no-features.json", R"({"mesh": {"vertices": [[0, 0], [1, 0], [0, 1]], "triangles": [[0, 1, 2]]}})");
  const std::vector<std::string> inputs = {"newton.json", "no-iterations.json", "elastic.json", "no-features.json"};
  struct Case {
    const char* args;
    const char* message;
  };
  const Case cases[] = {
      {"default --method newton",
       "--method: unknown method 'newton'; expected one of: gauss-newton, gradient-descent, lbfgs"},
      {"default --gradient exact", "--gradient: unknown gradient path 'exact'; expected one of: fd-objective, "
                                   "fd-pieces, analytic-dOdx, solve-dxdu, analytic, adjoint"},
      {"default --regularizer smooth", "--regularizer: unknown regularizer 'smooth'; expected one of: rigidity, elastic"},
      {"default --regularize -0.3", "--regularize: the weight must be non-negative, got -0.3"},
      {"default --regularize=-1", "--regularize: the weight must be non-negative"},
      {"default --regularize inf", "--regularize:"},
      {"default --regularize=1e999", "--regularize:"},
      {"default --targets 0.1,0.2,0.3", "--targets: expected 4 values (2 per feature), got 3"},
      {"default --targets 0.1,0.2,x,0.4", "--targets: value 3"},
      {"default --regularizer elastic --regularize", "--regularizer: the elastic regularizer is not a least-squares"},
      {"elastic.json", "/ik/regularizer/kind: the elastic regularizer is not a least-squares"},
      {"newton.json", "/ik/method: unknown method 'newton'"},
      {"no-iterations.json", "/ik/max_iterations: must be positive, got 0"},
      {"no-features.json", "no-features.json: scene has no features to manipulate"},
      {"default --max-iterations 0", "--max-iterations: must be positive, got 0"},
      {"default --tolerance -1", "--tolerance: must be a positive finite number"},
      {"default --control=0,0,0", "--control: expected 6 values (3 per handle), got 3"},
      {"default --png picture.jpg", "--png: unsupported extension"},
      {"default --png plot.png", "--plot: \"plot.png\" is the same file as --png \"plot.png\""},
  };
  for (const Case& c : cases) {
    const Outcome r = run(std::string("ik ") + c.args + " --output result.json --plot plot.png");
    EXPECT_EQ(r.status, 2) << c.args << "\n" << describe(r);
    EXPECT_NE(r.err.find(std::string("softmanip: error: ") + c.message), std::string::npos)
        << c.args << "\n" << r.err;
    std::vector<std::string> left = files_except();
    std::erase_if(left, [&](const std::string& f) { return std::find(inputs.begin(), inputs.end(), f) != inputs.end(); });
    EXPECT_TRUE(left.empty()) << c.args << ": " << (left.empty() ? "" : left.front());
  }
}

TEST_F(Cli, IkInitialStaticsFailureIsStatus3) {
  write("overload.json", R"({"loads": [{"node": 45, "force": [0, -1e12]}]})");
  const Outcome r = run("ik overload.json --output result.json --png picture.png --plot plot.png");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: ik: initial statics failed"), std::string::npos) << r.err;
  EXPECT_EQ(files_except("overload.json").size(), 0u);
}

// ---------------------------------------------------------------------------------------------
// check-gradient

constexpr const char* gradient_control = "--control=0.05,-0.03,-0.04,0.02,0.3,-0.5 --targets 0.3,0.6,0.7,0.4";
const char* const other_paths[] = {"fd-pieces", "analytic-dOdx", "solve-dxdu", "analytic", "adjoint"};

void expect_gradient_paths_agree(const json& j, std::size_t num_controls) {
  EXPECT_EQ(j.at("passed"), true) << j.dump(2);
  EXPECT_EQ(j.at("tolerance").get<double>(), 1e-4);
  ASSERT_EQ(j.at("fd").size(), num_controls);
  for (const char* path : other_paths) {
    ASSERT_EQ(j.at("paths").at(path).size(), num_controls) << path;
    EXPECT_LT(j.at("errors").at(path).get<double>(), 1e-4) << path;
  }
}

TEST_F(Cli, CheckGradientEveryPathAgrees) {
  Outcome r = run(std::string("check-gradient default ") + gradient_control + " --json");
  ASSERT_EQ(r.status, 0) << describe(r);
  expect_gradient_paths_agree(json::parse(r.out), 6);
  EXPECT_GT(json::parse(r.out).at("fd")[0].get<double>(), 1e-3) << "an informative gradient";

  r = run(std::string("check-gradient default ") + gradient_control + " --regularize --json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = json::parse(r.out);
  expect_gradient_paths_agree(j, 6);
  EXPECT_EQ(j.at("regularizer").at("weight").get<double>(), 1.0);

  r = run(std::string("check-gradient default ") + gradient_control + " --regularizer elastic --regularize 0.5 --json");
  ASSERT_EQ(r.status, 0) << describe(r);
  expect_gradient_paths_agree(json::parse(r.out), 6);

  r = run(std::string("check-gradient default ") + gradient_control);
  ASSERT_EQ(r.status, 0) << describe(r);
  for (const char* path : other_paths) EXPECT_NE(r.out.find(path), std::string::npos) << path;
  EXPECT_NE(r.out.find("all gradient paths agree"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("note:"), std::string::npos) << r.out;
}

TEST_F(Cli, CheckGradientThreeHandles) {
  const Outcome r = run("check-gradient '" SOFTMANIP_SOURCE_DIR
                        "/scenes/three-handles.json' --control=0.01,-0.02,0.02,0.01,-0.01,0.03,0.1,-0.2,0.05 --json");
  ASSERT_EQ(r.status, 0) << describe(r);
  expect_gradient_paths_agree(json::parse(r.out), 9);
}

TEST_F(Cli, CheckGradientAtRestNotesThatTheGradientSaysLittle) {
  const Outcome r = run("check-gradient default");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("note:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--control"), std::string::npos) << r.out;
  const Outcome j = run("check-gradient default --json");
  ASSERT_EQ(j.status, 0) << describe(j);
  EXPECT_TRUE(json::parse(j.out).contains("note")) << "stdout stays one JSON document";
}

TEST_F(Cli, CheckGradientFailureIsStatus1) {
  const Outcome r = run(std::string("check-gradient default ") + gradient_control + " --tolerance 1e-30 --json");
  EXPECT_EQ(r.status, 1) << describe(r);
  EXPECT_EQ(json::parse(r.out).at("passed"), false);
}

TEST_F(Cli, CheckGradientBadInput) {
  for (const char* args : {"--tolerance 0", "--targets 1,2", "--regularize -1", "--regularizer smooth",
                           "--control=0,0"}) {
    const Outcome r = run(std::string("check-gradient default ") + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << describe(r);
    EXPECT_NE(r.err.find("softmanip: error: --"), std::string::npos) << args << "\n" << r.err;
  }
  write("overload.json", R"({"loads": [{"node": 45, "force": [0, -1e12]}]})");
  const Outcome r = run("check-gradient overload.json");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: check-gradient: statics failed"), std::string::npos) << r.err;
}

// ---------------------------------------------------------------------------------------------
// help and command-line errors

TEST_F(Cli, HelpForEverySubcommand) {
  for (const char* sub : {"", "statics ", "simulate ", "check-derivatives ", "render ", "ik ", "check-gradient "}) {
    const Outcome r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.status, 0) << sub << "\n" << describe(r);
    EXPECT_NE(r.out.find("Usage:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("Exit status"), std::string::npos) << r.out;
  }
}

TEST_F(Cli, VersionIsTheProjectVersion) {
  const Outcome r = run("--version");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(r.out, "softmanip " SOFTMANIP_TEST_VERSION "\n") << r.out;
}

TEST_F(Cli, MisspelledSubcommandsAndOptionsGetASuggestion) {
  Outcome r = run("statcs default");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: command line: unknown subcommand \"statcs\"; did you mean 'statics'?"),
            std::string::npos)
      << r.err;
  r = run("check-gradients default");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("did you mean 'check-gradient'?"), std::string::npos) << r.err;
  r = run("frobnicate default");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("unknown subcommand \"frobnicate\" (expected statics, simulate"), std::string::npos) << r.err;
  r = run("statics default --tolerence 1e-3");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("unknown option \"--tolerence\"; did you mean '--tolerance'?"), std::string::npos) << r.err;
  r = run("ik default --no-continuaton");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("did you mean '--no-continuation'?"), std::string::npos) << r.err;
}

TEST_F(Cli, OneWordingForAMissingFile) {
  const std::string missing = "no-such.json: cannot read file: no such file";
  for (const char* command : {"statics no-such.json", "simulate no-such.json --steps 2", "render no-such.json -o p.png",
                              "ik no-such.json", "check-gradient no-such.json", "check-derivatives no-such.json",
                              "simulate default --steps 2 --keyframes no-such.json"}) {
    const Outcome r = run(command);
    EXPECT_EQ(r.status, 2) << command << "\n" << describe(r);
    EXPECT_NE(r.err.find("softmanip: error: " + missing), std::string::npos) << command << "\n" << r.err;
  }
  fs::create_directory(dir_ / "folder.json");
  const Outcome r = run("render folder.json -o p.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("folder.json: cannot read file: it is a directory"), std::string::npos) << r.err;
}

TEST_F(Cli, HelpSpeaksOfTheBody) {
  for (const char* sub : {"", "statics ", "simulate ", "check-derivatives ", "render ", "ik ", "check-gradient "}) {
    const Outcome r = run(std::string(sub) + "--help");
    ASSERT_EQ(r.status, 0) << sub << "\n" << describe(r);
    EXPECT_EQ(r.out.find("the bar"), std::string::npos) << sub << "\n" << r.out;
    EXPECT_EQ(r.out.find("bar's"), std::string::npos) << sub << "\n" << r.out;
    EXPECT_EQ(r.out.find("neo-Hookean bar"), std::string::npos) << sub << "\n" << r.out;
  }
  EXPECT_NE(run("--help").out.find("body"), std::string::npos);
}

TEST_F(Cli, CommandLineErrorsAreBadInput) {
  for (const char* args : {"", "no-such-command", "statics", "statics default --no-such-option",
                           "render default", "ik", "check-gradient", "ik default --no-such-option"}) {
    const Outcome r = run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << describe(r);
    EXPECT_NE(r.err.find("softmanip: error: "), std::string::npos) << r.err;
  }
}

} // namespace

// ---------------------------------------------------------------------------------------------
// exact pins

TEST_F(Cli, ExactPinsInStaticsIkAndGradientChecks) {
  write("exact.json", R"({"pin_mode": "exact", "control": [0, 0, -0.05, 0.02, 0, 0.3]})");
  Outcome r = run("statics exact.json --output result.json --embed-scene");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  EXPECT_EQ(j.at("converged"), true);
  EXPECT_EQ(j.at("scene").at("pin_mode"), "exact");
  // The left handle (nodes 0–2, not moved) holds its nodes exactly at rest.
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(j.at("positions").at(i), j.at("scene").at("mesh").at("vertices").at(i)) << "node " << i;

  // Gauss–Newton with the adjoint (the defaults) through the exact pins.
  r = run(std::string("ik exact.json --targets ") + reachable_targets + " --output ik.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(read_json("ik.json").at("reachable"), true);
  // check-gradient leaves out the one path that differentiates the springs, and says so.
  r = run(std::string("check-gradient exact.json --targets ") + reachable_targets);
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.err.find("solve-dxdu"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("adjoint"), std::string::npos) << r.out;
  // Asking for that path is bad input, named as such.
  r = run(std::string("ik exact.json --targets ") + reachable_targets + " --method lbfgs --gradient solve-dxdu");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/pin_mode"), std::string::npos) << r.err;

  r = run(std::string("ik exact.json --targets ") + reachable_targets +
          " --method lbfgs --gradient fd-objective --output ik.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(read_json("ik.json").at("reachable"), true);
}

// ---------------------------------------------------------------------------------------------
// A body held by nothing

namespace {

/// Two triangles with a feature and no handles (an explicit mesh gets none by default).
constexpr const char* unheld_scene = R"({
  "mesh": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "triangles": [[0, 1, 2], [0, 2, 3]]},
  "features": [{"node": 2}]
})";

} // namespace

TEST_F(Cli, ABodyHeldByNothingFailsBeforeSolving) {
  write("free.json", unheld_scene);
  const std::string message =
      "softmanip: error: /handles: the body is not held: add a handle (or pins) so statics has a solution";
  for (const char* command : {"statics free.json --output result.json --png picture.png",
                              "ik free.json --targets 1.1,1 --output result.json --png picture.png --plot plot.png",
                              "check-gradient free.json --targets 1.1,1 --json"}) {
    const Outcome r = run(command);
    EXPECT_EQ(r.status, 2) << command << "\n" << describe(r);
    EXPECT_NE(r.err.find(message), std::string::npos) << command << "\n" << r.err;
    EXPECT_EQ(r.err.find("Newton"), std::string::npos) << "nothing was solved\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << command << "\n" << r.out;
    EXPECT_EQ(files_except("free.json").size(), 0u) << command;
  }
  // A part of the mesh held by nothing: a second square beside the held one.
  write("half.json", R"({
    "mesh": {"vertices": [[0,0],[1,0],[1,1],[0,1],[2,0],[3,0],[3,1],[2,1]],
             "triangles": [[0,1,2],[0,2,3],[4,5,6],[4,6,7]]},
    "handles": [{"nodes": [0, 1]}]})");
  Outcome r = run("statics half.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/handles: the body is not held: the part of the mesh connected to node 4"), std::string::npos)
      << r.err;
  // Only cables: they pull in one direction only, under tension.
  write("cable-only.json", R"({
    "handles": [],
    "cables": [{"points": [{"node": 40}, {"node": 46}], "pull": [0.5, 1.0]}],
    "control": [2]})");
  r = run("statics cable-only.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("the body is not held: add a handle (or pins) so statics has a solution (a cable with a pull "
                       "point holds the body only under tension"),
            std::string::npos)
      << r.err;
  // Dynamics of a free body is legal: it falls.
  r = run("simulate free.json --steps 3 --output frames.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json frames = read_json("frames.json").at("frames");
  EXPECT_LT(frames[3].at("positions")[0][1].get<double>(), 0.0);
  // One pinned node holds the body (gravity settles the rotation about it).
  write("pendulum.json", R"({
    "mesh": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "triangles": [[0, 1, 2], [0, 2, 3]]},
    "handles": [{"nodes": [3]}]})");
  r = run("statics pendulum.json");
  EXPECT_EQ(r.status, 0) << describe(r);
}

// ---------------------------------------------------------------------------------------------
// IK answers: wrapped angles, stretch warnings, continuation

TEST_F(Cli, IkReportsWrappedAnglesAndWarnsOfLargeStretch) {
  // The issue's case: targets far outside the bar's reach stretch it many times over.
  const Outcome r = run("ik default --targets 5,5,0.5,0.25 --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  const json& angles = j.at("handle_angles_degrees");
  ASSERT_EQ(angles.size(), 2u);
  for (std::size_t h = 0; h < 2; ++h) {
    const double wrapped = angles[h].get<double>();
    EXPECT_GT(wrapped, -180.0);
    EXPECT_LE(wrapped, 180.0);
    const double raw = j.at("control")[4 + h].get<double>();
    EXPECT_NEAR(std::remainder(raw * 180.0 / std::numbers::pi - wrapped, 360.0), 0.0, 1e-6) << "the same rotation";
  }
  const json& stretch = j.at("max_stretch");
  EXPECT_GT(stretch.at("value").get<double>(), 3.0);
  EXPECT_EQ(stretch.at("threshold").get<double>(), 3.0);
  EXPECT_EQ(stretch.at("exceeded"), true);
  EXPECT_NE(r.err.find("softmanip: warning: the body is stretched"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--max-stretch 3"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("max stretch:"), std::string::npos) << r.out;

  // A threshold above the stretch: no warning.
  const double value = stretch.at("value").get<double>();
  const Outcome quiet = run("ik default --targets 5,5,0.5,0.25 --max-stretch " + std::to_string(2 * value));
  ASSERT_EQ(quiet.status, 0) << describe(quiet);
  EXPECT_EQ(quiet.err.find("stretched"), std::string::npos) << quiet.err;
  for (const char* bad : {"1", "0.5", "-2", "abc"}) {
    const Outcome b = run(std::string("ik default --max-stretch ") + bad + " --output result2.json");
    EXPECT_EQ(b.status, 2) << bad << "\n" << describe(b);
    EXPECT_FALSE(exists("result2.json"));
  }
}

TEST_F(Cli, IkAnglesOfAFullTurnAreShownWrapped) {
  // Start beyond a full turn: the text shows the wrapped angle and the raw one.
  const Outcome r = run(std::string("ik default --targets ") + reachable_targets +
                        " --control=0,0,0,0,6.5,-6.5 --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  for (std::size_t h = 0; h < 2; ++h) {
    const double raw = j.at("control")[4 + h].get<double>() * 180.0 / std::numbers::pi;
    const double wrapped = j.at("handle_angles_degrees")[h].get<double>();
    EXPECT_GT(std::abs(raw), 180.0);
    EXPECT_LE(std::abs(wrapped), 180.0);
  }
  EXPECT_NE(r.out.find("wrapped to (-180, 180]; the control holds"), std::string::npos) << r.out;
}

TEST_F(Cli, IkNoContinuationSolvesOnceAtTheGivenWeight) {
  const Outcome r = run(std::string("ik default --targets ") + vertical_targets +
                        " --regularize 0.5 --no-continuation --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json j = read_json("result.json");
  expect_consistent_ik_result(j);
  EXPECT_EQ(j.at("regularizer").at("continuation"), false);
  EXPECT_EQ(j.at("scene").at("ik").at("regularizer").at("continuation"), false);
  for (const json& it : j.at("history_detail")) EXPECT_EQ(it.at("weight").get<double>(), 0.5);
  EXPECT_NE(r.out.find("regularizer:       rigidity, weight 0.5\n"), std::string::npos) << r.out;
  // With continuation (the default) the last stage runs at weight 0.
  const Outcome c = run(std::string("ik default --targets ") + vertical_targets + " --regularize 0.5 --output c.json");
  ASSERT_EQ(c.status, 0) << describe(c);
  EXPECT_EQ(read_json("c.json").at("history_detail").back().at("weight").get<double>(), 0.0);
  // Without a regularizer the flag does nothing, and says so.
  const Outcome n = run(std::string("ik default --targets ") + reachable_targets + " --no-continuation");
  ASSERT_EQ(n.status, 0) << describe(n);
  EXPECT_NE(n.err.find("--no-continuation has no effect"), std::string::npos) << n.err;
}

// ---------------------------------------------------------------------------------------------
// Newton settings and load steps

TEST_F(Cli, StaticsAndSimulateTakeNewtonSettings) {
  Outcome r = run("statics default --tolerance 1e-4 --max-iterations 50 --output loose.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json loose = read_json("loose.json");
  EXPECT_EQ(loose.at("tolerance").get<double>(), 1e-4);
  EXPECT_EQ(loose.at("max_iterations").get<int>(), 50);
  r = run("statics default --output tight.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  const json tight = read_json("tight.json");
  EXPECT_EQ(tight.at("tolerance").get<double>(), 1e-9);
  EXPECT_LT(loose.at("iterations").get<int>(), tight.at("iterations").get<int>());
  // One Newton iteration cannot reach the default tolerance: a solve failure, nothing written.
  r = run("statics default --max-iterations 1 --load-steps 1 --output result.json");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: statics:"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("result.json"));
  r = run("simulate default --steps 2 --max-iterations 1 --output frames.json");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: step 1:"), std::string::npos) << r.err;
  r = run("simulate default --steps 2 --tolerance 1e-6 --output frames.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(read_json("frames.json").at("tolerance").get<double>(), 1e-6);
  for (const char* name : {"frames.json", "loose.json", "tight.json"}) fs::remove(dir_ / name);
  for (const char* command : {"statics default --tolerance 0", "statics default --tolerance -1e-3",
                              "statics default --max-iterations 0", "simulate default --steps 2 --tolerance 0",
                              "simulate default --steps 2 --max-iterations -3", "statics default --load-steps 0",
                              "statics default --load-steps -2"}) {
    const Outcome b = run(std::string(command) + " --output out.json");
    EXPECT_EQ(b.status, 2) << command << "\n" << describe(b);
    EXPECT_NE(b.err.find("softmanip: error: --"), std::string::npos) << command << "\n" << b.err;
    EXPECT_TRUE(files_except().empty()) << command;
  }
}

TEST_F(Cli, StaticsLoadSteps) {
  Outcome r = run("statics default --control=0.05,0,-0.05,0,0.4,-0.4 --output one.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  r = run("statics default --control=0.05,0,-0.05,0,0.4,-0.4 --load-steps 4 --output four.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("in 4 load steps"), std::string::npos) << r.out;
  const json one = read_json("one.json"), four = read_json("four.json");
  EXPECT_EQ(four.at("load_steps"), 4);
  ASSERT_EQ(four.at("load_step_iterations").size(), 4u);
  int total = 0;
  for (const json& k : four.at("load_step_iterations")) total += k.get<int>();
  EXPECT_EQ(four.at("iterations").get<int>(), total);
  EXPECT_EQ(one.at("load_steps"), 1);
  for (std::size_t i = 0; i < 90; ++i)
    for (std::size_t k = 0; k < 2; ++k)
      EXPECT_NEAR(four["positions"][i][k].get<double>(), one["positions"][i][k].get<double>(), 1e-7);
  // A failure names its load step.
  write("overload.json", R"({"loads": [{"node": 45, "force": [0, -1e12]}]})");
  r = run("statics overload.json --load-steps 3 --max-iterations 30 --output result.json");
  EXPECT_EQ(r.status, 3) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: statics, load step 1 of 3 (load factor 0.333333):"), std::string::npos)
      << r.err;
  EXPECT_FALSE(exists("result.json"));
}

// ---------------------------------------------------------------------------------------------
// Keyframed controls

TEST_F(Cli, SimulateFollowsKeyframedControls) {
  write("keys.json", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]},
                         {"time": 0.04, "control": [0, 0, 0.1, 0, 0, 0.4]}])");
  const Outcome r = run("simulate default --steps 6 --keyframes keys.json --output frames.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("2 keyframes from keys.json"), std::string::npos) << r.out;
  const json j = read_json("frames.json");
  const json& frames = j.at("frames");
  ASSERT_EQ(frames.size(), 7u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double expected = std::min(1.0, 0.01 * static_cast<double>(k) / 0.04);
    EXPECT_NEAR(frames[k].at("control")[2].get<double>(), 0.1 * expected, 1e-12) << "frame " << k;
    EXPECT_NEAR(frames[k].at("control")[5].get<double>(), 0.4 * expected, 1e-12) << "frame " << k;
  }
  EXPECT_EQ(j.at("control"), frames[6].at("control")) << "the last frame's control, for render";
  ASSERT_EQ(j.at("keyframes").size(), 2u);
  // The right end follows its handle: moved right by about 0.1 at the end.
  EXPECT_GT(frames[6].at("positions")[88][0].get<double>(), 1.05);
  EXPECT_LT(frames[1].at("positions")[88][0].get<double>(), 1.05);
}

TEST_F(Cli, BadKeyframesNameTheirJsonPath) {
  write("cable.json", R"({"cables": [{"points": [{"node": 40}, {"node": 46}], "tension_range": [0, 5]}]})");
  struct Case {
    const char* scene;
    const char* keys;
    const char* message;
  };
  const Case cases[] = {
      {"default", R"([{"time": 0.1, "control": [0, 0, 0, 0, 0, 0]}, {"time": 0.05, "control": [0, 0, 0, 0, 0, 0]}])",
       "keys.json#/1/time: times must increase: 0.05 follows 0.1 (keyframe 0)"},
      {"default", R"([{"time": 0, "control": [0, 0, 0, 0]}])",
       "keys.json#/0/control: expected 6 values (u = [handle 0 x, handle 0 y, handle 1 x, handle 1 y, handle 0 "
       "angle, handle 1 angle]), got 4"},
      {"cable.json", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0, 1]}, {"time": 1, "control": [0, 0, 0, 0, 0, 0, 9]}])",
       "keys.json#/1/control/6: cable 0 tension = 9 lies outside its range [0, 5]"},
      {"default", R"([{"time": 0, "contrl": [0, 0, 0, 0, 0, 0]}])", "keys.json#/0/contrl: unknown key 'contrl'"},
      {"default", R"({"time": 0})", "keys.json: expected an array of keyframes"},
      {"default", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]},)", "keys.json: malformed JSON"},
  };
  for (const Case& c : cases) {
    write("keys.json", c.keys);
    const Outcome r = run(std::string("simulate ") + c.scene + " --steps 2 --keyframes keys.json --output frames.json");
    EXPECT_EQ(r.status, 2) << c.keys << "\n" << describe(r);
    EXPECT_NE(r.err.find(std::string("softmanip: error: ") + c.message), std::string::npos) << c.keys << "\n" << r.err;
    EXPECT_FALSE(exists("frames.json")) << c.keys;
  }
  write("keys.json", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]}])");
  const Outcome both = run("simulate default --steps 2 --keyframes keys.json --control=0,0,0,0,0,0");
  EXPECT_EQ(both.status, 2) << describe(both);
  EXPECT_NE(both.err.find("softmanip: error: --keyframes: give either --control"), std::string::npos) << both.err;
}

// ---------------------------------------------------------------------------------------------
// Gauss-Newton on the ring: the damping follows the gain ratio instead of zig-zagging

TEST_F(Cli, IkOnTheRingDoesNotZigZag) {
  const std::string ring = "'" SOFTMANIP_SOURCE_DIR "/scenes/ring.json'";
  // Measured with the former ÷3 / ×10 damping rule: 56 iterations with --regularize and 49
  // without, both stalling at O ≈ 7e-4 and 4e-3 ("not reachable"); with the gain ratio 32 and 13.
  Outcome r = run("ik " + ring + " --regularize --output regularized.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  json j = read_json("regularized.json");
  EXPECT_EQ(j.at("outcome"), "reached") << j.at("message");
  EXPECT_LE(j.at("iterations").get<int>(), 40);
  // No iteration spends more than a few statics solves on rejected trials.
  int solves = 0;
  for (const json& it : j.at("history_detail")) solves += it.at("statics_solves").get<int>();
  EXPECT_LE(solves, 2 * j.at("iterations").get<int>() + 10);
  r = run("ik " + ring + " --output plain.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  j = read_json("plain.json");
  EXPECT_EQ(j.at("outcome"), "reached") << j.at("message");
  EXPECT_LE(j.at("iterations").get<int>(), 20);
}

// ---------------------------------------------------------------------------------------------
// picture options and actuators, as a user runs them

TEST_F(Cli, PictureOptionsWritePdfAndRejectBadRanges) {
  Outcome r = run("statics default --png picture.pdf --range p2,p98 --log --rest --axes --scale-bar");
  ASSERT_EQ(r.status, 0) << describe(r);
  const std::string pdf = slurp(dir_ / "picture.pdf");
  ASSERT_GT(pdf.size(), 100u);
  EXPECT_EQ(pdf.compare(0, 5, "%PDF-"), 0);
  EXPECT_NE(pdf.find("%%EOF"), std::string::npos);
  r = run("statics default --output result.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  r = run("render result.json --output again.png --range 0,5");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(is_png("again.png"));
  for (const char* bad : {"--range 5,1", "--range p2", "--range abc,1", "--range p2,p101"}) {
    r = run(std::string("render result.json --output bad.png ") + bad);
    EXPECT_EQ(r.status, 2) << bad << "\n" << describe(r);
    EXPECT_NE(r.err.find("--range"), std::string::npos) << bad << "\n" << r.err;
    EXPECT_FALSE(exists("bad.png")) << bad;
  }
}

TEST_F(Cli, IkPrintsAHandleAnglesActiveBoundInDegreesAsItsOtherAngles) {
  // The left end clamped, the right handle may only turn, by at most 0.1 rad (5.72958 degrees);
  // a target far below the right end needs more.
  write("turn.json", R"({"handles": [{"nodes": [0, 1, 2], "fixed": true},
                                      {"nodes": [87, 88, 89], "center": [1, 0.5], "x_range": [0, 0],
                                       "y_range": [0, 0], "angle_range": [-0.1, 0.1]}],
                         "gravity": [0, 0], "features": [{"node": 67}], "targets": [[0.73, 0.2]]})");
  const Outcome r = run("ik turn.json --output turn-out.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  // The translations (held at 0) and the angle are at their bounds; the angle's reads in degrees.
  EXPECT_NE(r.out.find("handle angles:     [5.72958] degrees"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("handle 1 angle at its upper bound 5.72958 degrees"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("bound 0.1"), std::string::npos) << "radians beside degrees:\n" << r.out;
  EXPECT_NE(r.out.find("handle 1 x at its lower bound 0,"), std::string::npos) << r.out;
  // The JSON keeps u's unit (radians), as its "control".
  const json j = read_json("turn-out.json");
  bool angle_bound = false;
  for (const json& b : j.at("active_bounds"))
    if (b.at("name") == "handle 1 angle") {
      angle_bound = true;
      EXPECT_EQ(b.at("bound"), "upper");
      EXPECT_DOUBLE_EQ(b.at("value").get<double>(), 0.1);
    }
  EXPECT_TRUE(angle_bound) << j.at("active_bounds").dump();
}

TEST_F(Cli, IkOnTheCableFingerReportsItsActiveBound) {
  const std::string finger = std::string(SOFTMANIP_SOURCE_DIR) + "/scenes/cable-finger.json";
  Outcome r = run("ik '" + finger + "' --targets 0.3,-0.7 --output far.json");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("cable 0 tension at its upper bound 30"), std::string::npos) << r.out;
  const json j = read_json("far.json");
  ASSERT_EQ(j.at("active_bounds").size(), 1u);
  EXPECT_EQ(j.at("active_bounds")[0].at("bound"), "upper");
  EXPECT_EQ(j.at("active_bounds")[0].at("name"), "cable 0 tension");
  EXPECT_EQ(j.at("control")[0].get<double>(), 30.0);
  r = run("statics '" + finger + "' --control=31");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("cable 0 tension = 31) lies outside its range [0, 30]"), std::string::npos) << r.err;
  r = run("check-derivatives '" + finger + "' --control=12");
  EXPECT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("actuators"), std::string::npos) << r.out;
}

// ---------------------------------------------------------------------------------------------
// never losing a user's file

TEST_F(Cli, AnOutputThatIsAnInputIsRefusedAndTheInputKept) {
  const std::string scene = "{\"density\": 2}\n";
  write("scene.json", scene);
  Outcome r = run("statics scene.json --output scene.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("is an input of this run"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ / "scene.json"), scene);
  // Through another spelling of the same file, and for render's input.
  r = run("statics scene.json --output ./scene.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_EQ(slurp(dir_ / "scene.json"), scene);
  ASSERT_EQ(run("statics scene.json --output result.json").status, 0);
  const std::string result = slurp(dir_ / "result.json");
  r = run("ik result.json --output result.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_EQ(slurp(dir_ / "result.json"), result);
}

TEST_F(Cli, TemporaryFilesFollowNoPlantedSymlinkAndNoneRemain) {
  write("victim.txt", "keep me");
  fs::create_symlink(dir_ / "victim.txt", dir_ / "result.json.tmp"); // the old fixed temporary name
  const Outcome r = run("statics default --output result.json --png picture.png");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(slurp(dir_ / "victim.txt"), "keep me");
  EXPECT_TRUE(read_json("result.json").at("converged").get<bool>());
  for (const std::string& name : files_except())
    EXPECT_TRUE(name == "victim.txt" || name == "result.json.tmp" || name == "result.json" || name == "picture.png")
        << "left behind: " << name;
}

TEST_F(Cli, AReadOnlyOutputIsNeverReplacedEvenByRoot) {
  write("result.json", "mine");
  fs::permissions(dir_ / "result.json", fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  const Outcome r = run("statics default --output result.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("read-only"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ / "result.json"), "mine");
  fs::permissions(dir_ / "result.json", fs::perms::owner_all);
}

TEST_F(Cli, TextAfterANulByteIsRejected) {
  write("nul.json", std::string("{\"density\": 2}\0this is not JSON {{{", 36));
  const Outcome r = run("statics nul.json --output result.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("NUL byte"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("result.json"));
}

// ---------------------------------------------------------------------------------------------
// VTU / PVD outputs, cell fields, streamed frames, out of memory
// (tests/cli/test_vtk_readers.py reads the files back with meshio and VTK itself)

namespace {
/// The XML head of a VTU file (everything before the raw appended bytes).
std::string vtu_head(const std::string& bytes) { return bytes.substr(0, bytes.find("<AppendedData")); }
} // namespace

TEST_F(Cli, StaticsWritesABinaryAppendedVtu) {
  const Outcome r = run("statics default --output state.vtu");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_EQ(files_except().size(), 1u); // no temporary left
  const std::string bytes = slurp(dir_ / "state.vtu");
  const std::string head = vtu_head(bytes);
  EXPECT_NE(head.find("type=\"UnstructuredGrid\""), std::string::npos) << head;
  EXPECT_NE(head.find("header_type=\"UInt64\""), std::string::npos) << head;
  EXPECT_NE(head.find("NumberOfPoints=\"90\" NumberOfCells=\"116\""), std::string::npos) << head;
  for (const char* name : {"displacement", "rest_position", "energy_density", "\"J\"", "cauchy_stress", "von_mises", "\"region\""})
    EXPECT_NE(head.find(name), std::string::npos) << name;
  EXPECT_EQ(head.find("format=\"ascii\""), std::string::npos) << head;
  EXPECT_NE(bytes.find("<AppendedData encoding=\"raw\">"), std::string::npos);
  // 90 points × (3 arrays of 3 doubles) + 116 cells × (11 doubles + 4 int64 + 1 byte) + 10 headers.
  const std::size_t payload = 90 * 9 * 8 + 116 * (11 * 8 + 4 * 8 + 1) + 10 * 8;
  EXPECT_GT(bytes.size(), payload);
  EXPECT_LT(bytes.size(), payload + 4000);
}

TEST_F(Cli, VtuFromIkRenderAndSimulateAndRefusedWhereNoState) {
  Outcome r = run("ik default --targets 0.5,0.75,0.5,0.25 --regularize --output ik.vtu");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(vtu_head(slurp(dir_ / "ik.vtu")).find("cauchy_stress"), std::string::npos);
  ASSERT_EQ(run("statics default --output result.json").status, 0);
  r = run("render result.json --output result.vtu");
  ASSERT_EQ(r.status, 0) << describe(r);
  r = run("simulate default --steps 3 --output last.vtu");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_TRUE(exists("last.vtu"));
  // Outputs that hold no state, and extensions outside each command's list.
  r = run("ik default --plot plot.vtu");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--plot: unsupported extension \".vtu\""), std::string::npos) << r.err;
  r = run("statics default --png p.vtu");
  EXPECT_EQ(r.status, 2) << describe(r);
  r = run("statics default --output run.pvd");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("(expected .json or .vtu)"), std::string::npos) << r.err;
  r = run("check-derivatives default --output x.vtu");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_FALSE(exists("p.vtu") || exists("run.pvd") || exists("x.vtu") || exists("plot.vtu"));
}

TEST_F(Cli, FieldsInTheJsonResult) {
  ASSERT_EQ(run("statics default --output plain.json").status, 0);
  EXPECT_FALSE(read_json("plain.json").contains("fields"));
  const Outcome ok = run("statics default --output result.json --fields energy_density,J,von_mises,cauchy_stress");
  ASSERT_EQ(ok.status, 0) << describe(ok);
  const json f = read_json("result.json").at("fields");
  EXPECT_EQ(f.size(), 4u);
  // In the order asked (nlohmann::json sorts keys, so look at the text).
  const std::string text = slurp(dir_ / "result.json");
  const std::size_t at = text.find("\"fields\"");
  EXPECT_LT(text.find("\"energy_density\"", at), text.find("\"J\"", at));
  EXPECT_LT(text.find("\"J\"", at), text.find("\"von_mises\"", at));
  EXPECT_LT(text.find("\"von_mises\"", at), text.find("\"cauchy_stress\"", at));
  ASSERT_EQ(f.at("J").size(), 116u);
  ASSERT_EQ(f.at("cauchy_stress").size(), 116u);
  for (std::size_t t = 0; t < 116; ++t) {
    const double J = f.at("J")[t].get<double>();
    EXPECT_GT(J, 0.9);
    EXPECT_LT(J, 1.1);
    const json& s = f.at("cauchy_stress")[t];
    ASSERT_EQ(s.size(), 9u);
    EXPECT_EQ(s[1].get<double>(), s[3].get<double>()); // σ_xy = σ_yx
    EXPECT_EQ(s[2].get<double>(), 0.0);                // plane strain: no σ_xz
    EXPECT_GE(f.at("von_mises")[t].get<double>(), 0.0);
    EXPECT_GE(f.at("energy_density")[t].get<double>(), 0.0);
  }
  // Under gravity the bar is strained: some energy density is positive.
  double max_psi = 0.0;
  for (const json& v : f.at("energy_density")) max_psi = std::max(max_psi, v.get<double>());
  EXPECT_GT(max_psi, 0.0);
  ASSERT_EQ(run("statics default --output all.json --fields all").status, 0);
  EXPECT_EQ(read_json("all.json").at("fields").size(), 8u);
}

TEST_F(Cli, FieldOptionErrorsAreStatus2WithASuggestion) {
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"statics default --output r.json --fields J,von_mises,enrgy_density",
       "--fields: unknown field \"enrgy_density\"; did you mean 'energy_density'?"},
      {"statics default --output r.json --fields J,,von_mises", "--fields: item 2 is empty"},
      {"statics default --output r.json --fields J,J", "--fields: field \"J\" is listed twice"},
      {"statics default --output r.json --fields all,J", "--fields: \"all\" already lists every field"},
      {"statics default --fields J", "--fields: needs a JSON --output"},
      {"statics default --output r.vtu --fields J", "--fields: applies to JSON output; a .vtu --output"},
      {"simulate default --steps 2 --output r.pvd --fields J", "--fields: applies to JSON output; a .pvd"},
      {"ik default --output r.json --fields sigma", "--fields: unknown field \"sigma\""},
      {"statics default --png p.png --field von_mses", "--field: unknown field \"von_mses\"; did you mean 'von_mises'?"},
      {"render default --output p.png --field cauchy_stress", "--field: unknown field \"cauchy_stress\""},
      {"simulate default --steps 2 --every 0 --output f.json", "--every: must be at least 1, got 0"},
  };
  for (const Case& c : cases) {
    const Outcome r = run(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << describe(r);
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_TRUE(files_except().empty()) << c.args;
  }
}

TEST_F(Cli, PicturesColoredByAField) {
  write("scene.json", R"({"loads": [{"node": 89, "force": [0, -20]}]})");
  for (const char* args : {"--field J", "--field von_mises --range p2,p98", "--field sigma_xx", "--field J --log",
                           "--field sigma_yy --range=-50,50", "--field sigma_xx --log",
                           "--field sigma_xx --log --range=-50,50"}) {
    const Outcome r = run(std::string("statics scene.json --png f.png ") + args);
    ASSERT_EQ(r.status, 0) << args << "\n" << describe(r);
    EXPECT_TRUE(is_png("f.png")) << args;
  }
  ASSERT_EQ(run("statics scene.json --output r.json").status, 0);
  const Outcome r = run("render r.json --output r.svg --field von_mises");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(slurp(dir_ / "r.svg").find("<svg"), std::string::npos);
}

TEST_F(Cli, SimulatePvdWritesOneVtuPerKeptFrameAndTheCollectionLast) {
  const Outcome r = run("simulate default --steps 10 --every 4 --output run.pvd");
  ASSERT_EQ(r.status, 0) << describe(r);
  // Steps 0, 4, 8 and the last, 10.
  std::vector<std::string> files = files_except();
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"run.pvd", "run_0000.vtu", "run_0001.vtu", "run_0002.vtu", "run_0003.vtu"}));
  const std::string pvd = slurp(dir_ / "run.pvd");
  std::vector<double> times;
  for (std::size_t at = pvd.find("timestep=\""); at != std::string::npos; at = pvd.find("timestep=\"", at + 1))
    times.push_back(std::stod(pvd.substr(at + 10)));
  ASSERT_EQ(times.size(), 4u) << pvd;
  EXPECT_DOUBLE_EQ(times[0], 0.0);
  EXPECT_NEAR(times[1], 0.04, 1e-15);
  EXPECT_NEAR(times[2], 0.08, 1e-15);
  EXPECT_NEAR(times[3], 0.10, 1e-15);
  EXPECT_LT(pvd.find("run_0000.vtu"), pvd.find("run_0003.vtu"));
  // The JSON frames follow the same stride.
  ASSERT_EQ(run("simulate default --steps 10 --every 4 --output frames.json").status, 0);
  const json j = read_json("frames.json");
  ASSERT_EQ(j.at("frames").size(), 4u);
  EXPECT_NEAR(j.at("frames")[3].at("time").get<double>(), 0.10, 1e-15);
  EXPECT_EQ(j.at("every"), 4);
  // Every kept frame's positions equal the unstrided run's at the same time.
  ASSERT_EQ(run("simulate default --steps 10 --output all.json").status, 0);
  const json all = read_json("all.json");
  ASSERT_EQ(all.at("frames").size(), 11u);
  EXPECT_EQ(j.at("frames")[2].at("positions"), all.at("frames")[8].at("positions"));
  EXPECT_EQ(j.at("frames")[3].at("positions"), all.at("frames")[10].at("positions"));
  EXPECT_FALSE(all.contains("every"));
}

TEST_F(Cli, SimulateFailingMidRunLeavesNoFrameFiles) {
  // The left handle jumps 50 units at t = 0.05: step 5 fails after frames 0…4 were staged.
  write("jump.json", R"([{"time": 0, "control": [0, 0, 0, 0, 0, 0]}, {"time": 0.04, "control": [0, 0, 0, 0, 0, 0]},
                         {"time": 0.05, "control": [-50, 0, 0, 0, 0, 0]}])");
  for (const char* output : {"run.pvd", "frames.json"}) {
    const Outcome r = run(std::string("simulate default --steps 8 --keyframes jump.json --max-iterations 5 --output ") +
                          output + " --png last.png");
    EXPECT_EQ(r.status, 3) << describe(r);
    EXPECT_NE(r.err.find("step 5:"), std::string::npos) << r.err;
    EXPECT_EQ(files_except("jump.json"), std::vector<std::string>{}) << output;
  }
}

TEST_F(Cli, SimulateStreamsItsFramesUnderAMemoryLimit) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  // 3000 nodes: each frame kept in memory as JSON took about 0.5 MB, so 800 frames overran a
  // 400 MB address space (exit 4) before frames were streamed. Now memory stays flat.
  write("bar.json", R"({"mesh": {"bar": {"columns": 300, "rows": 10}}})");
  // MALLOC_ARENA_MAX: glibc reserves 64 MB of address space per thread arena, so on a machine with
  // many cores the worker threads alone could exhaust the limit; this test is about the frames.
  const std::string command = "cd '" + dir_.string() + "' && ulimit -v 400000 && MALLOC_ARENA_MAX=2 timeout 300 '"
                              SOFTMANIP_CLI "' simulate bar.json --steps 800 --output frames.json >stdout.txt 2>stderr.txt";
  const int raw = std::system(command.c_str());
  const std::string err = slurp(dir_ / "stderr.txt");
  ASSERT_TRUE(WIFEXITED(raw)) << err;
  ASSERT_EQ(WEXITSTATUS(raw), 0) << err;
  const json j = read_json("frames.json");
  ASSERT_EQ(j.at("frames").size(), 801u);
  expect_positions(j.at("frames")[800].at("positions"), 3000);
}

TEST_F(Cli, OutOfMemoryIsStatus4AndWritesNothing) {
  SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN();
  // 10⁷ nodes: the model alone needs gigabytes.
  write("huge.json", R"({"mesh": {"bar": {"columns": 5000, "rows": 2000}}})");
  for (const char* args : {"statics huge.json --output result.json --png p.png", "simulate huge.json --steps 2 --output run.pvd"}) {
    const std::string command = "cd '" + dir_.string() + "' && ulimit -v 400000 && MALLOC_ARENA_MAX=2 timeout 120 '"
                                SOFTMANIP_CLI "' " + args + " >stdout.txt 2>stderr.txt";
    const int raw = std::system(command.c_str());
    const std::string err = slurp(dir_ / "stderr.txt");
    ASSERT_TRUE(WIFEXITED(raw)) << args << "\n" << err;
    EXPECT_EQ(WEXITSTATUS(raw), 4) << args << "\n" << err;
    EXPECT_EQ(err.rfind("softmanip: error: out of memory: ", 0), 0u) << args << "\n" << err;
    fs::remove(dir_ / "stdout.txt");
    fs::remove(dir_ / "stderr.txt");
    EXPECT_EQ(files_except("huge.json"), std::vector<std::string>{}) << args;
  }
}

TEST_F(Cli, InterruptedSimulateLeavesNoTemporary) {
  // Frames stream into temporaries during the run; SIGINT and SIGTERM remove them before the
  // process ends by the signal.
  for (const char* spec : {"INT frames.json", "TERM run.pvd"}) {
    const std::string sig(spec, std::string(spec).find(' '));
    const std::string output = std::string(spec).substr(sig.size() + 1);
    const std::string command = "cd '" + dir_.string() + "' && ('" SOFTMANIP_CLI "' simulate default --steps 10000000 "
                                "--every 7 --output " + output + " >/dev/null 2>&1 & p=$!; sleep 1; kill -" + sig +
                                " $p; wait $p; echo $? > status.txt)";
    ASSERT_EQ(std::system(command.c_str()), 0);
    const int status = std::stoi(slurp(dir_ / "status.txt"));
    EXPECT_EQ(status, 128 + (sig == "INT" ? SIGINT : SIGTERM)) << spec;
    EXPECT_EQ(files_except("status.txt"), std::vector<std::string>{}) << spec;
  }
}

TEST_F(Cli, PvdFrameFilesAreCheckedBeforeSolving) {
  fs::create_directory(dir_ / "run_0002.vtu");
  Outcome r = run("simulate default --steps 4 --output run.pvd");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--output: \"run_0002.vtu\" is a directory"), std::string::npos) << r.err;
  EXPECT_EQ(files_except("run_0002.vtu"), std::vector<std::string>{});
  fs::remove(dir_ / "run_0002.vtu");
  // A name that needs escaping in the collection's XML, and a folder of its own.
  fs::create_directory(dir_ / "out");
  r = run("simulate default --steps 2 --output 'out/a&b \"c\".pvd'");
  ASSERT_EQ(r.status, 0) << describe(r);
  const std::string pvd = slurp(dir_ / "out" / "a&b \"c\".pvd");
  EXPECT_NE(pvd.find("file=\"a&amp;b &quot;c&quot;_0002.vtu\""), std::string::npos) << pvd;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "a&b \"c\"_0002.vtu"));
}

// ---------------------------------------------------------------------------------------------
// Meshes from Gmsh: `softmanip mesh`, file and outline scenes.

const char* const kOutlineScene = R"({
  "mesh": {"outline": [[0, 0], [2, 0], [2, 1], [0, 1]], "holes": [[[0.8, 0.3], [1.2, 0.3], [1.2, 0.7], [0.8, 0.7]]],
           "size": 0.1},
  "gravity": [0, 0],
  "handles": [{"box": [[-0.001, -0.001], [0.001, 1.001]], "fixed": true}],
  "loads": [{"box": [[1.999, -1], [3, 2]], "traction": [5, 0]}],
  "cavities": [{"group": "hole0"}]
})";

TEST_F(Cli, MeshWritesMsh41ThatReadsBackToTheSameMesh) {
  write("outline.json", kOutlineScene);
  const Outcome a = run("mesh outline.json --output a.msh");
  ASSERT_EQ(a.status, 0) << describe(a);
  EXPECT_NE(a.out.find("group:   outline (dimension 1"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("group:   hole0 (dimension 1"), std::string::npos) << a.out;
  const std::string text = slurp(dir_ / "a.msh");
  EXPECT_EQ(text.rfind("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n2\n1 1 \"outline\"\n1 2 \"hole0\"\n", 0), 0u);
  // Meshing the outline again in another process gives the same bytes.
  ASSERT_EQ(run("mesh outline.json -o b.msh").status, 0);
  EXPECT_EQ(slurp(dir_ / "b.msh"), text);
  // The written file as a scene's mesh: the same mesh, so the same file again and the same equilibrium.
  std::string from_file = kOutlineScene;
  const std::size_t begin = from_file.find("\"mesh\""), end = from_file.find("\"gravity\"");
  from_file.replace(begin, end - begin, "\"mesh\": {\"file\": \"a.msh\"},\n  ");
  write("file.json", from_file);
  ASSERT_EQ(run("mesh file.json -o c.msh").status, 0);
  EXPECT_EQ(slurp(dir_ / "c.msh"), text);
  const Outcome s1 = run("statics outline.json --control 0 --output s1.json --embed-scene");
  const Outcome s2 = run("statics file.json --control 0 --output s2.json --embed-scene");
  ASSERT_EQ(s1.status, 0) << describe(s1);
  ASSERT_EQ(s2.status, 0) << describe(s2);
  EXPECT_EQ(read_json("s1.json").at("positions"), read_json("s2.json").at("positions"));
  EXPECT_EQ(read_json("s1.json").at("scene").at("mesh"), read_json("s2.json").at("scene").at("mesh"));
  // A result that refers to a scene with a mesh file records that file's size and hash too: render
  // refuses the result once the mesh file changes, naming it.
  ASSERT_EQ(run("statics file.json --control 0 --output s3.json").status, 0);
  EXPECT_TRUE(read_json("s3.json").contains("mesh_file_hash"));
  Outcome r = run("render s3.json --output s3.png");
  EXPECT_EQ(r.status, 0) << describe(r);
  write("a.msh", text + "\n");
  r = run("render s3.json --output s3.png");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/mesh_file_hash: the mesh file \"a.msh\" has changed"), std::string::npos) << r.err;
}

TEST_F(Cli, MeshOfABarHasNoGroups) {
  const Outcome r = run("mesh default --output bar.msh");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.out.find("90 nodes, 116 triangles"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(dir_ / "bar.msh").find("$PhysicalNames"), std::string::npos);
}

TEST_F(Cli, MeshBadInputIsStatus2AndWritesNothing) {
  write("outline.json", kOutlineScene);
  Outcome r = run("mesh outline.json --output a.txt");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("--output: unsupported extension \".txt\" of \"a.txt\" (expected .msh)"), std::string::npos) << r.err;
  r = run("mesh outline.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  // The scene's own mesh file is an input: never overwritten.
  ASSERT_EQ(run("mesh outline.json --output part.msh").status, 0);
  const std::string part = slurp(dir_ / "part.msh");
  write("file.json", R"({"mesh": {"file": "part.msh"}})");
  r = run("mesh file.json --output part.msh");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("is an input of this run"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir_ / "part.msh"), part);
  // Missing, not a mesh, too fine: named and nothing written.
  write("missing.json", R"({"mesh": {"file": "sub/none.msh"}})");
  r = run("mesh missing.json --output out.msh");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("softmanip: error: /mesh/file: sub/none.msh: cannot read file: no such file"), std::string::npos)
      << r.err;
  write("junk.msh", "hello");
  write("junk.json", R"({"mesh": {"file": "junk.msh"}})");
  r = run("statics junk.json --output out.json");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/mesh/file: junk.msh: not a Gmsh MSH file"), std::string::npos) << r.err;
  write("fine.json", R"({"mesh": {"outline": [[0, 0], [1, 0], [0, 1]], "size": 1e-6}})");
  r = run("mesh fine.json --output out.msh");
  EXPECT_EQ(r.status, 2) << describe(r);
  EXPECT_NE(r.err.find("/mesh/size: size 1e-06 would give about"), std::string::npos) << r.err;
  EXPECT_FALSE(exists("out.msh"));
  EXPECT_FALSE(exists("out.json"));
}

TEST_F(Cli, IgnoredElementsAreAWarningOnStderr) {
  write("quad.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 2 0 0\n"
                    "$EndNodes\n$Elements\n3\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 4 3\n3 3 2 2 2 2 5 3 3\n$EndElements\n");
  write("quad.json", R"({"mesh": {"file": "quad.msh"}})");
  const Outcome r = run("mesh quad.json --output out.msh");
  ASSERT_EQ(r.status, 0) << describe(r);
  EXPECT_NE(r.err.find("softmanip: warning: quad.msh: ignored 1 elements that are not linear triangles, lines or points "
                       "(1 of type 3"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("softmanip: warning: quad.msh: reoriented 1 clockwise triangles"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("4 nodes, 2 triangles"), std::string::npos) << r.out;
}

TEST_F(Cli, TheGmshScenesSolve) {
  for (const char* scene : {"plate-holes.json", "bracket-outline.json"}) {
    SCOPED_TRACE(scene);
    const Outcome r = run(std::string("statics '" SOFTMANIP_SOURCE_DIR "/scenes/") + scene + "' --output r.json");
    ASSERT_EQ(r.status, 0) << describe(r);
    EXPECT_TRUE(read_json("r.json").at("converged").get<bool>());
    EXPECT_TRUE(r.err.empty()) << r.err; // no ignored elements, no reoriented triangles
  }
  // The checked-in .msh is the mesh of its scene, groups included.
  const Outcome m = run("mesh '" SOFTMANIP_SOURCE_DIR "/scenes/plate-holes.json' --output plate.msh");
  ASSERT_EQ(m.status, 0) << describe(m);
  for (const char* group : {"plate", "bottom", "right", "top", "left", "hole_left", "hole_right", "tip"})
    EXPECT_NE(m.out.find(std::string("group:   ") + group + " "), std::string::npos) << group;
}
