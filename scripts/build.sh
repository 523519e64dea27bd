#!/usr/bin/env bash
# Configures and builds softmanip (Release) into ./build with both cores.
# SOFTMANIP_WERROR=ON in the environment makes warnings errors (CI sets it; docs/reliability.md).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DSOFTMANIP_WERROR="${SOFTMANIP_WERROR:-OFF}" >/dev/null
cmake --build "$root/build" -j2
