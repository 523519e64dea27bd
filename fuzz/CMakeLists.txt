# libFuzzer targets (SOFTMANIP_FUZZ=ON, clang only; scripts/fuzz.sh configures, seeds and runs them).
# The library and the targets are compiled with AddressSanitizer and UndefinedBehaviorSanitizer;
# a sanitizer report, a crash or an unexpected exception is a finding.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SOFTMANIP_FUZZ needs clang (libFuzzer): CC=clang-14 CXX=clang++-14")
endif()

foreach(target scene statics msh)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE softmanip::softmanip)
  softmanip_warnings(fuzz_${target})
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
