#pragma once
// Tests that run the CLI under `ulimit -v` (an address-space limit) cannot run in an
// AddressSanitizer build: ASan reserves terabytes of address space for its shadow memory at
// start-up, so any such limit stops the process before main. They skip there, saying why; the
// Release and Debug builds run them.

#include <gtest/gtest.h>

#if defined(__SANITIZE_ADDRESS__)
#define SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN()                                                             \
  GTEST_SKIP() << "ulimit -v cannot limit an AddressSanitizer build (its shadow memory reserves terabytes " \
                  "of address space); the Release and Debug builds run this test"
#else
#define SOFTMANIP_SKIP_UNDER_ULIMIT_IF_ASAN() static_cast<void>(0)
#endif
