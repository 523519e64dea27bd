#!/usr/bin/env bash
# Regenerates the pictures of README.md and docs/*.md (run after scripts/build.sh):
#   docs/figures/*.png             the command-line tool (and the viewer, under Xvfb, when it is there)
#   docs/performance/scaling.png   softmanip_plot_scaling from the stored docs/performance/bench.json
#   docs/validation/patch_*.png    softmanip_validate --pictures-of "patch tests" (the other validation
#                                  pictures come with the full report: ./build/validation/softmanip_validate)
# Each command below is also quoted next to its picture in the docs ("Pictures" in README.md).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${SOFTMANIP_BUILD:-$root/build}"  # SOFTMANIP_BUILD: another build folder
B="$build/apps/cli/softmanip"
F="$root/docs/figures"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$F"
cd "$root"
# The vertical targets of the course's challenge problem, without and with the regularizer.
"$B" ik default --targets 0.5,0.75,0.5,0.25 --method gradient-descent --max-iterations 1000 \
  --output "$tmp/gd.json" --png "$F/vertical-plain-gd.png" > /dev/null
"$B" ik default --targets 0.5,0.75,0.5,0.25 --output "$tmp/gn.json" --png "$F/vertical-plain-gn.png" > /dev/null
"$B" ik default --targets 0.5,0.75,0.5,0.25 --regularize --rest \
  --output "$tmp/reg.json" --png "$F/vertical-regularized.png" --plot "$F/vertical-regularized-plot.png" > /dev/null
# Gauss–Newton against gradient descent on a reachable target set.
"$B" ik default --targets 0.2,0.55,0.8,0.5 --rest --png "$F/reach-gn.png" --plot "$F/reach-gn-plot.png" > /dev/null
"$B" ik default --targets 0.2,0.55,0.8,0.5 --method gradient-descent --max-iterations 2000 \
  --plot "$F/reach-gd-plot.png" > /dev/null
"$B" statics default --png "$F/statics-default.png" > /dev/null
# Actuators.
"$B" ik scenes/cable-finger.json --png "$F/cable-finger-ik.png" > /dev/null
"$B" ik scenes/pneumatic-actuator.json --png "$F/pneumatic-actuator-ik.png" > /dev/null
"$B" statics scenes/pneumatic-actuator.json --control=250,250,250,250,250,250 \
  --png "$F/pneumatic-actuator-250.png" > /dev/null
# Meshes from Gmsh: a .msh file with physical groups.
"$B" statics scenes/plate-holes.json --png "$F/plate-holes.png" > /dev/null
echo "wrote $F"

# Benchmark plot from the stored results (scripts/bench.sh reruns the benchmarks themselves).
if [ -x "$build/bench/softmanip_plot_scaling" ]; then
  "$build/bench/softmanip_plot_scaling" docs/performance/bench.json docs/performance/scaling.png
  echo "wrote docs/performance/scaling.png"
fi
# The patch test's pictures (seconds; the full validation report takes minutes).
if [ -x "$build/validation/softmanip_validate" ]; then
  "$build/validation/softmanip_validate" --pictures-of "patch tests" > /dev/null
  echo "wrote docs/validation/patch_mesh.png and patch_deformed.png"
fi

# Viewer screenshots: a real window under a virtual X server (Xvfb, Mesa's software renderer).
V="$build/apps/viewer/softmanip-viewer"
if [ -x "$V" ] && command -v Xvfb > /dev/null; then
  display=":$((90 + RANDOM % 100))"
  Xvfb "$display" -screen 0 1400x900x24 -nolisten tcp > /dev/null 2>&1 &
  xvfb=$!
  trap 'kill "$xvfb" 2> /dev/null; rm -rf "$tmp"' EXIT
  sleep 1
  DISPLAY="$display" LIBGL_ALWAYS_SOFTWARE=1 "$V" scenes/vertical-targets.json --mode manipulate \
    --width 1280 --height 760 --frames 90 --screenshot "$F/viewer.png"
  DISPLAY="$display" LIBGL_ALWAYS_SOFTWARE=1 "$V" scenes/cable-cavity.json \
    --width 1300 --height 800 --frames 30 --screenshot "$F/viewer-cable.png"
  echo "wrote $F/viewer.png and $F/viewer-cable.png"
fi
