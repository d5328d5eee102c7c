#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with Debian's clang (ASan + UBSan + coverage) into
# ${VP_FUZZ_BUILD_DIR:-build-fuzz} and runs each for ${VP_FUZZ_SECONDS:-10} s from its committed
# seed corpus tests/fuzz/corpus/<target>/ (new inputs go to a scratch directory, not the
# repository). A crash, sanitizer report, timeout or leak fails the script; the input that did
# it is left in the build directory (crash-*, timeout-*) to become a regression test.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${VP_FUZZ_BUILD_DIR:-build-fuzz}"
# Seconds per target in CI (.ci/run), which aims to stay under 40 min on this 2-core machine:
# 10 s for each of the 6 targets, beside the sanitized suite and the fuzzers' own build (about
# 4 s with a warm ccache, 4 min cold). Longer runs by hand: VP_FUZZ_SECONDS=300 bash scripts/run-fuzz.sh.
seconds="${VP_FUZZ_SECONDS:-10}"
command -v clang++ >/dev/null || { echo "run-fuzz: clang++ not installed (apt-get install clang)"; exit 1; }
targets=(fuzz_point_line fuzz_vertiport_yaml fuzz_scenario_yaml fuzz_demonstrations)
# The LibTorch targets (train YAML, policy loader); VP_FUZZ_TORCH=0 leaves them out.
[ "${VP_FUZZ_TORCH:-1}" = 1 ] && targets+=(fuzz_train_yaml fuzz_policy)
bash scripts/install-deps.sh
launcher=()
if command -v ccache >/dev/null; then
  # As in scripts/build.sh: a fresh clone hits what another checkout compiled (-g1 included).
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
fi
cmake -S . -B "$build_dir" -G Ninja "${launcher[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER=clang++ -DVP_FUZZ=ON -DVP_BUILD_TESTS=OFF -DVP_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build_dir" --parallel "${VP_JOBS:-2}" --target "${targets[@]}"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
status=0
for t in "${targets[@]}"; do
  scratch="$build_dir/fuzz-corpus/$t"
  mkdir -p "$scratch"
  echo "== $t: ${seconds} s"
  if ! (cd "$build_dir" && "./tests/fuzz/$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=3072 \
        -max_len=65536 -print_final_stats=1 "fuzz-corpus/$t" "$OLDPWD/tests/fuzz/corpus/$t" \
        2>"$t.log"); then
    echo "run-fuzz: $t FAILED (see $build_dir/$t.log and $build_dir/crash-* )"
    tail -40 "$build_dir/$t.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$build_dir/$t.log" | tr '\n' ' '
    echo
  fi
done
exit "$status"
