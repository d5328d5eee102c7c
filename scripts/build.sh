#!/usr/bin/env bash
# Installs the Debian dependencies (idempotent) and builds everything in Release into
# ${VP_BUILD_DIR:-build}. Extra arguments go to the CMake configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir="${VP_BUILD_DIR:-build}"
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
# ccache (when installed) makes rebuilds of unchanged sources nearly free. Paths relative to the
# checkout and no working directory in the hash: a fresh clone (CI) then hits the objects another
# checkout compiled. Without them every -g compile (the sanitized build's -g1) is hashed with its
# directory and misses in a new clone: measured, a sanitized TU 35 s compiled vs 0.04 s from the
# cache. (Debug info then names the directory of the checkout that compiled an object first.)
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
fi
cmake -S . -B "$build_dir" "${generator[@]}" "${launcher[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$build_dir" --parallel "${VP_JOBS:-2}"
