#!/usr/bin/env bash
# README command 2: install, build and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
build_dir="${VP_BUILD_DIR:-build}"
ctest --test-dir "$build_dir" --output-on-failure --parallel "${VP_JOBS:-2}" --timeout 900
