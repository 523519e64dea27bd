#!/usr/bin/env bash
# CI after the README's test command (scripts/test.sh): the test suite again in two more build
# trees, each with warnings as errors (docs/reliability.md):
#   build-debug  Debug: assertions on (Eigen's bounds checks, softmanip's asserts), -O1 so that the
#                suite stays fast enough for CI
#   build-asan   RelWithDebInfo with AddressSanitizer + UndefinedBehaviorSanitizer
#                (-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover):
#                any report fails its test
# The benchmarks are left out of both (scripts/test.sh has built them with -Werror already).
# Each stage is timed; the times are printed at the end.
#
#   scripts/ci-sanitize.sh [debug] [asan]      (default: both)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
stages=("$@")
((${#stages[@]})) || stages=(debug asan)
supp="$root/tests/sanitizers"
declare -a report=()

status=0
timed() { # timed NAME COMMAND...: runs COMMAND, records its wall time and status under NAME
  local name="$1" start end rc=0
  shift
  start=$(date +%s)
  "$@" || rc=$?
  end=$(date +%s)
  report+=("$(printf '%-24s %5d s  %s' "$name" $((end - start)) "$([ $rc -eq 0 ] && echo ok || echo "FAILED ($rc)")")")
  echo "ci-sanitize: $name took $((end - start)) s (exit $rc)"
  [ $rc -eq 0 ] || status=1
  return $rc
}
print_times() {
  echo "ci-sanitize: stage times"
  printf '  %s\n' "${report[@]}"
}
trap print_times EXIT

for stage in "${stages[@]}"; do
  case "$stage" in
  debug)
    timed "configure build-debug" cmake -S "$root" -B "$root/build-debug" -DCMAKE_BUILD_TYPE=Debug \
      -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" -DSOFTMANIP_WERROR=ON -DSOFTMANIP_BUILD_BENCH=OFF >/dev/null
    timed "build build-debug" cmake --build "$root/build-debug" -j2
    timed "ctest build-debug" ctest --test-dir "$root/build-debug" --output-on-failure -j2
    ;;
  asan)
    timed "configure build-asan" cmake -S "$root" -B "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DSOFTMANIP_SANITIZE=address,undefined -DSOFTMANIP_WERROR=ON -DSOFTMANIP_BUILD_BENCH=OFF >/dev/null
    timed "build build-asan" cmake --build "$root/build-asan" -j2
    # halt_on_error: UBSan's first report ends the process with an error status (the code is also
    # compiled with -fno-sanitize-recover=undefined). The suppression files list third-party code
    # only, each entry with its reason (tests/sanitizers/).
    export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp"
    export ASAN_OPTIONS="detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1"
    export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
    # Left out under ASan, because they cannot work there yet:
    #  * gui (label gui): the viewer's Mesa GL driver (llvmpipe under Xvfb) is loaded with dlopen,
    #    unloaded before LeakSanitizer's exit check and built without frame pointers, so its
    #    allocations are reported as one-frame "<unknown module>" leaks that no suppression can
    #    match. The viewer's logic (label viewer) runs under ASan.
    #  * python (label python): in Debian's uninstrumented CPython with the ASan runtime preloaded
    #    (tests/CMakeLists.txt), the pytest run exits with status 1 before printing anything; not
    #    understood yet. The binding's C++ (the library) is covered by the other tests here.
    asan_exclude=(-LE "gui|python")
    timed "ctest build-asan" ctest --test-dir "$root/build-asan" --output-on-failure -j2 "${asan_exclude[@]}"
    ;;
  *)
    echo "ci-sanitize: unknown stage '$stage' (expected debug or asan)" >&2
    exit 2
    ;;
  esac
done
exit "$status"
