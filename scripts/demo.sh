#!/usr/bin/env bash
# The main job on the built-in default scene: installs what is missing, builds, and runs the
# manipulation demo — inverse kinematics (Gauss–Newton, adjoint sensitivities) that moves the two
# feature points of the default bar to new targets. Prints the convergence table and writes the
# result, a picture and a convergence plot to out/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
mkdir -p "$root/out"
"$root/build/apps/cli/softmanip" ik default --targets 0.2,0.55,0.8,0.5 \
  --output "$root/out/ik.json" --png "$root/out/ik.png" --plot "$root/out/convergence.png"
