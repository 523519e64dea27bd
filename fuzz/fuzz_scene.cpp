// libFuzzer target: the scene parser and the checks every front end runs on a parsed scene
// (softmanip::fuzz::scene_finding in checks.hpp says what is checked). A finding aborts with its
// description; so do an exception other than InputError, a crash and a sanitizer report.

#include "checks.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string finding = softmanip::fuzz::scene_finding(std::string(reinterpret_cast<const char*>(data), size));
  if (!finding.empty()) {
    std::fprintf(stderr, "fuzz_scene: %s\n", finding.c_str());
    std::abort();
  }
  return 0;
}
