#!/usr/bin/env bash
# Installs every build and test dependency from Debian 12 packages. Idempotent:
# a package already present is not fetched again, and apt-get update runs only
# when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config ninja-build ccache
  libompl-dev libboost-filesystem-dev libboost-serialization-dev libboost-system-dev
  libboost-program-options-dev
  libfcl-dev libccd-dev liboctomap-dev libeigen3-dev
  coinor-libipopt-dev libcgal-dev libgmp-dev libmpfr-dev
  libtorch-dev libopenblas0-pthread zlib1g-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-torch
  clang
  libopenmpi-dev openmpi-bin python3-matplotlib
)
# The HTML viewer (apps/web, bundled with npm) and its browser tests: Debian's chromium; Debian's
# nodejs and npm only when none is on the PATH (a newer Node.js already installed is kept).
packages+=(chromium)
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
