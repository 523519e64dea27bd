#!/usr/bin/env bash
# Builds and runs the benchmark suite (bench/bench_softmanip.cpp, Google Benchmark), then writes
# docs/performance.md (tables, targets) and docs/performance/scaling.png (log-log plot) from its
# JSON output. If FEniCSx is installed (scripts/install-fenics.sh), also runs the side-by-side
# comparison bench/fenics_compare.py, of the solves and of whole `softmanip statics` processes
# (what a user sees: --whole-process); otherwise the report keeps the last stored comparisons.
# Without FEniCSx the whole CLI processes are still timed (best of 5, printed). Then the viewer's
# own scripted drag and swing (scripts/bench-viewer.sh, under Xvfb without a display).
#
#   scripts/bench.sh                      # everything (~10 minutes on 2 cores)
#   scripts/bench.sh --benchmark_filter=10k   # extra arguments go to the suite
#   SOFTMANIP_BENCH_FENICS=0 scripts/bench.sh # skip the FEniCSx comparison
#
# Timings depend on machine load: run it on a quiet machine (the report records the load average).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=${SOFTMANIP_BENCH_BUILD:-$root/build-bench}
out=$root/docs/performance
mkdir -p "$out"

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSOFTMANIP_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target softmanip_bench softmanip_plot_scaling softmanip_fenics_driver \
  softmanip_cli

echo "bench: running the suite (JSON in $out/bench.json)"
"$build/bench/softmanip_bench" --benchmark_out="$out/bench.json" --benchmark_out_format=json "$@"

if [ "${SOFTMANIP_BENCH_FENICS:-1}" != 0 ] && /usr/bin/python3 -c "import dolfinx" 2>/dev/null; then
  echo "bench: FEniCSx comparison"
  /usr/bin/python3 "$root/bench/fenics_compare.py" --driver "$build/bench/softmanip_fenics_driver" \
    --repeats 7 --json "$out/fenics.json"
  echo "bench: whole CLI processes against FEniCSx"
  /usr/bin/python3 "$root/bench/fenics_compare.py" --whole-process "$build/apps/cli/softmanip" \
    --driver "$build/bench/softmanip_fenics_driver" --repeats 5 --json "$out/cli_whole.json"
else
  echo "bench: FEniCSx not installed (scripts/install-fenics.sh) or skipped; keeping $out/fenics.json" \
    "and $out/cli_whole.json if any"
  # The whole CLI processes alone: wall clock of `softmanip statics BAR --output r.json`, best of 5.
  tmp=$(mktemp -d)
  for bar in 300x30 1001x101; do
    echo "{\"mesh\": {\"bar\": {\"columns\": ${bar%x*}, \"rows\": ${bar#*x}}}, \"pin_mode\": \"exact\"}" > "$tmp/bar.json"
    best=""
    for _ in 1 2 3 4 5; do
      /usr/bin/time -f %e -o "$tmp/t" "$build/apps/cli/softmanip" statics "$tmp/bar.json" --output "$tmp/r.json" \
        >/dev/null 2>&1
      best=$(printf '%s\n%s\n' "$(cat "$tmp/t")" "$best" | grep . | sort -n | head -1)
    done
    echo "bench: softmanip statics on the ${bar} bar --output r.json: ${best} s whole process (best of 5)"
  done
  rm -rf "$tmp"
fi

if command -v xvfb-run >/dev/null || [ -n "${DISPLAY:-}" ]; then
  echo "bench: the viewer's scripted drag and swing (scripts/bench-viewer.sh)"
  SOFTMANIP_BENCH_BUILD=$build "$root/scripts/bench-viewer.sh"
fi

"$build/bench/softmanip_plot_scaling" "$out/bench.json" "$out/scaling.png"
python3 "$root/bench/make_report.py" "$out/bench.json" --fenics "$out/fenics.json" --cli-whole "$out/cli_whole.json" \
  --notes "$root/bench/performance_notes.md" > "$root/docs/performance.md"
echo "bench: wrote docs/performance.md and docs/performance/scaling.png"
