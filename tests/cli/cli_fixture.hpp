#pragma once
// What the `softmanip` tool's tests share: a fresh temporary directory per test, the built binary
// (SOFTMANIP_CLI) run there as a user would, and its exit status and output.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include "test_util.hpp" // slurp

namespace softmanip::test {

namespace fs = std::filesystem;

struct Outcome {
  int status = -1;
  std::string out, err;
};

inline std::string describe(const Outcome& r) {
  return "status " + std::to_string(r.status) + "\n--- stdout:\n" + r.out + "\n--- stderr:\n" + r.err;
}

class CliFixture : public ::testing::Test {
protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("softmanip_cli_" + std::string(info->name()) + "_" + std::to_string(rd()) + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    // Tests may leave files and folders read-only: give them back before removing.
    fs::permissions(dir_, fs::perms::owner_all, ec);
    for (const auto& e : fs::recursive_directory_iterator(dir_, ec)) fs::permissions(e.path(), fs::perms::owner_all, ec);
    if (!HasFailure()) fs::remove_all(dir_, ec);
    else std::cerr << "keeping " << dir_ << " for inspection\n";
  }

  /// Runs `[prefix;] softmanip ARGS` in the test directory (stdin, stdout and stderr not
  /// terminals); stdout and stderr are captured.
  Outcome run(const std::string& args, const std::string& prefix = "") const {
    const std::string command = "cd '" + dir_.string() + "' && " + (prefix.empty() ? "" : prefix + "; ") + "'" +
                                SOFTMANIP_CLI "' " + args + " >'" + (dir_ / "stdout.txt").string() + "' 2>'" +
                                (dir_ / "stderr.txt").string() + "' </dev/null";
    const int raw = std::system(command.c_str()); // /bin/sh -c: a prefix's ulimit applies to this command only
    Outcome r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + (WIFSIGNALED(raw) ? WTERMSIG(raw) : 0);
    r.out = slurp(dir_ / "stdout.txt");
    r.err = slurp(dir_ / "stderr.txt");
    fs::remove(dir_ / "stdout.txt");
    fs::remove(dir_ / "stderr.txt");
    return r;
  }

  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  bool exists(const std::string& name) const { return fs::exists(dir_ / name); }

  fs::path dir_;
};

} // namespace softmanip::test
