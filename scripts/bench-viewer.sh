#!/usr/bin/env bash
# The viewer's own scripted interaction, as a user sees it: `softmanip-viewer --benchmark-frames`
# in manipulate mode (live IK: reachable targets dragged along the equilibria of a handle swing,
# then held until the optimizer settles; it prints `settled: O = <value> after <n> frames`) and in
# simulate mode with dynamics and with statics (the handle swings), on the 250x21 (9,960 triangles) and 700x41
# (55,920 triangles) bars, each REPEATS times. Without a display it runs under Xvfb, where OpenGL
# is Mesa's llvmpipe software rasterizer: frame and swap times are then the CPU's, and the solver
# shares the 2 cores with the rasterizer. The raw output goes to docs/performance/viewer.txt.
#
#   scripts/bench-viewer.sh            # 3 repeats (about 3 minutes)
#   REPEATS=5 scripts/bench-viewer.sh
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=${SOFTMANIP_BENCH_BUILD:-$root/build-bench}
out=$root/docs/performance/viewer.txt
repeats=${REPEATS:-3}

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSOFTMANIP_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target softmanip_viewer >/dev/null
viewer=$build/apps/viewer/softmanip-viewer

run() {
  if [ -n "${DISPLAY:-}" ]; then "$viewer" "$@"; else xvfb-run -a -s "-screen 0 1280x800x24" "$viewer" "$@"; fi
}

tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
{
  echo "# softmanip-viewer --benchmark-frames 60, $(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores," \
    "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
  for bar in 250x21 700x41; do
    for mode in "--mode manipulate" "--dynamics" "--mode simulate"; do
      for k in $(seq "$repeats"); do
        echo
        echo "## --scene-bar $bar $mode (run $k of $repeats)"
        # shellcheck disable=SC2086 # the mode is two words or one
        run --scene-bar "$bar" $mode --benchmark-frames 60 2>&1
      done
    done
  done
} > "$tmp"
mv "$tmp" "$out"
trap - EXIT
grep -E "^## |solver time|settled" "$out"
echo "bench-viewer: wrote $out"
