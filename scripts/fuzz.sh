#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang-14, ASan + UBSan + -fsanitize=fuzzer) in ./build-fuzz,
# seeds their corpora from scenes/ (the .msh target also from MSH 2.2 and binary variants of
# scenes/plate-holes.geo, written by scripts/geo-to-msh.cpp through libgmsh), and runs each for a
# fixed time.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]      (default 600 s; targets: scene statics msh)
#
# Findings (crashes, timeouts, out-of-memory, sanitizer reports) land in build-fuzz/findings/<target>/
# and the script exits non-zero if there is any; the logs are build-fuzz/logs/<target>.log (the last
# lines give the executions: "stat::number_of_executed_units"). A finding becomes a regression test
# in tests/regressions/ (docs/reliability.md).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-600}"
shift || true
targets=("$@")
((${#targets[@]})) || targets=(scene statics msh)
build="$root/build-fuzz"

CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSOFTMANIP_FUZZ=ON -DSOFTMANIP_WERROR=ON >/dev/null
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}"

# Sanitizer settings: UBSan aborts on its first report (the code is also built with
# -fno-sanitize-recover); the suppressions are the suite's (tests/sanitizers/).
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$root/tests/sanitizers/ubsan.supp"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp"

status=0
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t" findings="$build/findings/$t" seeds="$build/seeds/$t"
  mkdir -p "$corpus" "$findings" "$seeds" "$build/logs"
  dict="$root/fuzz/scene.dict"
  if [ "$t" = msh ]; then
    # Seeds: the shipped mesh, a small hand-written MSH 2.2 file, and the plate meshed coarsely in
    # every version and encoding (libgmsh writes them; only softmanip's reader reads them).
    dict="$root/fuzz/msh.dict"
    cp "$root"/scenes/*.msh "$seeds/"
    printf '$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n1 5 "bottom"\n$EndPhysicalNames\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n$EndNodes\n$Elements\n4\n1 2 2 1 1 1 2 3\n2 2 2 1 1 1 3 4\n3 1 2 5 2 1 2\n4 15 2 6 3 3\n$EndElements\n' \
      >"$seeds/square-2.2.msh"
    g++ -O1 "$root/scripts/geo-to-msh.cpp" -o "$build/geo-to-msh" -lgmsh
    for v in "4.1" "4.1 --binary" "2.2" "2.2 --binary"; do
      # shellcheck disable=SC2086
      "$build/geo-to-msh" --format $v --size-factor 5 "$root/scenes/plate-holes.geo" \
        "$seeds/plate-coarse-${v// /}.msh" >/dev/null
    done
    [ -d "$root/tests/regressions/msh" ] && cp "$root"/tests/regressions/msh/* "$seeds/" 2>/dev/null || true
  fi
  # Seeds: the example scenes (copied, not kept twice in the repository). The statics target also
  # gets each scene followed by a NUL and parameter bytes (controls, loads: fuzz/fuzz_statics.cpp).
  for f in "$root"/scenes/*.json; do
    [ "$t" = msh ] && break
    cp "$f" "$seeds/"
    if [ "$t" = statics ]; then
      { cat "$f"; printf '\0'; printf '\001\020\000\002\360\000\003\010\000\004\377\377\002\000\001\001\100\000\002\300\000'; } \
        >"$seeds/$(basename "$f" .json)-params"
    fi
  done
  # Regression inputs are seeds too, so the search starts from every bug found so far.
  [ "$t" != msh ] && [ -d "$root/tests/regressions" ] && find "$root/tests/regressions" -name '*.json' -exec cp {} "$seeds/" \;
  echo "fuzz: $t for ${seconds}s (corpus $corpus, findings $findings)"
  set +e
  "$build/fuzz/fuzz_$t" "$corpus" "$seeds" -dict="$dict" -max_total_time="$seconds" \
    -timeout=20 -rss_limit_mb=3072 -max_len=32768 -print_final_stats=1 -artifact_prefix="$findings/" \
    >"$build/logs/$t.log" 2>&1
  rc=$?
  set -e
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb|Done [0-9]+ runs" "$build/logs/$t.log" || true
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $t FAILED (exit $rc): see $build/logs/$t.log and $findings/"
    status=1
  fi
done
exit "$status"
