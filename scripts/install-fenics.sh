#!/usr/bin/env bash
# Installs FEniCSx (Debian's python3-dolfinx 0.5.2: DOLFINx on PETSc with MUMPS) for the side-by-side
# comparison bench/fenics_compare.py. Not part of setup.sh: the library, its tests and its benchmark
# suite do not need it, and it pulls in MPI, PETSc and a compiler toolchain for JIT (~1 GB).
set -euo pipefail
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
if dpkg-query -W -f='${Status}' python3-dolfinx 2>/dev/null | grep -q "install ok installed"; then
  echo "install-fenics: python3-dolfinx is already installed"
  exit 0
fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends python3-dolfinx python3-numpy
