#!/usr/bin/env bash
# The main job on the built-in default scene: installs what is missing, builds, and runs it.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
mkdir -p "$root/out"
"$root/build/apps/cli/softmanip" statics default --output "$root/out/statics.json" --png "$root/out/statics.png"
echo "wrote out/statics.json and out/statics.png"
