#!/usr/bin/env bash
# The whole test suite built with AddressSanitizer + UndefinedBehaviorSanitizer
# (-DVP_SANITIZE=ON) in its own build directory, ${VP_SANITIZE_BUILD_DIR:-build-sanitize}.
# Benchmarks are not built (they are not tests). Any sanitizer report fails the test.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${VP_SANITIZE_BUILD_DIR:-build-sanitize}"
VP_BUILD_DIR="$build_dir" bash scripts/build.sh -DVP_SANITIZE=ON -DVP_BUILD_BENCHMARKS=OFF
# halt_on_error: the first report ends the process with a failure. Leak checking stays on for
# our code; tests/sanitizer/lsan.supp, if present, would name third-party leaks (none today).
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
if [ -f tests/sanitizer/lsan.supp ]; then
  export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
fi
# Left out under the sanitizers (the Release suite runs them): the closed-loop statistics of DREAM
# in the dense world, 40 episodes per mode, about 3 min each here; the same layer and policy code
# runs sanitized in the other closed-loop, safety and learning tests. VP_SANITIZE_EXCLUDE=''
# runs everything.
exclude="${VP_SANITIZE_EXCLUDE-ClosedLoop.*DreamDense}"
ctest --test-dir "$build_dir" --output-on-failure --parallel "${VP_JOBS:-2}" --timeout 1800 \
  ${exclude:+--exclude-regex "$exclude"}
