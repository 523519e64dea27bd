// libFuzzer target: softmanip's MSH reader on arbitrary bytes (read_gmsh_data, no file), with the
// contract of softmanip::fuzz::msh_finding (msh_checks.hpp): an InputError naming the file, or a
// valid mesh that softmanip's writer round-trips. A finding aborts with its description; so do an
// exception other than InputError, a crash and a sanitizer report.

#include "msh_checks.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string finding = softmanip::fuzz::msh_finding(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!finding.empty()) {
    std::fprintf(stderr, "fuzz_msh: %s\n", finding.c_str());
    std::abort();
  }
  return 0;
}
