#!/usr/bin/env bash
# Installs the Debian packages ccdm needs (idempotent; quick when everything is there).
# Usage: tools/setup.sh            (as root, or with sudo available)
set -euo pipefail
packages=(build-essential cmake pkg-config git
  libopenmpi-dev openmpi-bin petsc-dev libmetis-dev libhdf5-openmpi-dev hdf5-tools
  libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libbenchmark-dev clang libclang-rt-14-dev
  python3-h5py python3-matplotlib python3-numpy python3-yaml)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "setup: not root and no sudo; install these Debian packages first: ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
