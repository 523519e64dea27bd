#!/usr/bin/env bash
# Installs softmanip's build and test dependencies from Debian's packages (only what is missing).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libsuitesparse-dev libopenblas-dev   # CHOLMOD on OpenBLAS (reference BLAS is ~2.5x slower)
  nlohmann-json3-dev libcli11-dev libcairo2-dev libtbb-dev
  libgtest-dev libbenchmark-dev
  libglfw3-dev libimgui-dev libepoxy-dev fonts-dejavu-core xvfb x11-xkb-utils xkb-data xdotool x11-xserver-utils libgl1-mesa-dri python3   # softmanip-viewer (apps/viewer) and its GUI tests (tests/gui: Xvfb + xdotool, Mesa llvmpipe)
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-scipy python3-matplotlib python3-pytest   # the Python module (python/) and its tests (tests/python)
  python3-dask python3-distributed python3-setuptools python3-pip   # examples/sweep.py on Dask; pip install . (setup.py)
  libgmsh-dev                                 # Gmsh meshes and outline meshing (mesh.file, mesh.outline)
  python3-meshio python3-vtk9                 # independent VTU/PVD readers in the output tests
  clang-14 libfuzzer-14-dev                   # libFuzzer targets (fuzz/)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
