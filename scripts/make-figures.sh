#!/usr/bin/env bash
# Regenerates the pictures in docs/figures/ from the command-line tool (run after scripts/build.sh).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
B="${SOFTMANIP_BUILD:-$root/build}/apps/cli/softmanip"  # SOFTMANIP_BUILD: another build folder
F="$root/docs/figures"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$F"
# The vertical targets of the course's challenge problem, without and with the regularizer.
"$B" ik default --targets 0.5,0.75,0.5,0.25 --method gradient-descent --max-iterations 1000 \
  --output "$tmp/gd.json" --png "$F/vertical-plain-gd.png" > /dev/null
"$B" ik default --targets 0.5,0.75,0.5,0.25 --output "$tmp/gn.json" --png "$F/vertical-plain-gn.png" > /dev/null
"$B" ik default --targets 0.5,0.75,0.5,0.25 --regularize \
  --output "$tmp/reg.json" --png "$F/vertical-regularized.png" --plot "$F/vertical-regularized-plot.png" > /dev/null
# Gauss–Newton against gradient descent on a reachable target set.
"$B" ik default --targets 0.2,0.55,0.8,0.5 --png "$F/reach-gn.png" --plot "$F/reach-gn-plot.png" > /dev/null
"$B" ik default --targets 0.2,0.55,0.8,0.5 --method gradient-descent --max-iterations 2000 \
  --plot "$F/reach-gd-plot.png" > /dev/null
"$B" statics default --png "$F/statics-default.png" > /dev/null
echo "wrote $F"
