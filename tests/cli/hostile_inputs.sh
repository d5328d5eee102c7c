#!/usr/bin/env bash
# Runs the `vertiport` binary with hostile inputs, one group per class of failure, and checks
# the promise of the README: bad input gives exit code 2 and exactly one line
# `error: <file or option>: <field>: <what>` naming the culprit; no crash, no half-written or
# stale output. Usage: hostile_inputs.sh <vertiport binary> (from the repository root).
# Prints one line per class: cases run, cases that held. Exit code 1 if any case failed.
set -uo pipefail
bin="$(realpath "$1")"
cd "$(dirname "$0")/../.."
root="$PWD"
work="$(mktemp -d "${TMPDIR:-/tmp}/vp_hostile.XXXXXX")"
trap 'rm -rf "$work"' EXIT
export ASAN_OPTIONS="${ASAN_OPTIONS:-}"

declare -A ran held
order=()
failures=0
current=""
class() { current="$1"; order+=("$1"); ran[$1]=0; held[$1]=0; }
fail() { echo "FAIL [$current] $*"; failures=$((failures + 1)); }

# expect_bad NEEDLE [--stdin TEXT] -- CMD...: exit 2, one "error: " line containing NEEDLE,
# no temporary files left in $work.
expect_bad() {
  local needle="$1"; shift
  local input=""
  if [ "$1" = "--stdin" ]; then input="$2"; shift 2; fi
  [ "$1" = "--" ] && shift
  ran[$current]=$((ran[$current] + 1))
  local err="$work/stderr" code
  printf '%s' "$input" | timeout 120 "$@" >"$work/stdout" 2>"$err"
  code=$?
  local lines
  lines=$(wc -l <"$err")
  local tmp
  tmp=$(find "$work" -name '*.tmp.*' | head -1)
  if [ "$code" -ne 2 ]; then fail "exit $code (want 2): $* :: $(head -c 300 "$err")"; return; fi
  if [ "$lines" -ne 1 ] || ! grep -q '^error: ' "$err"; then fail "not one error line: $* :: $(head -c 300 "$err")"; return; fi
  if ! grep -qF -- "$needle" "$err"; then fail "message lacks '$needle': $(cat "$err")"; return; fi
  if [ -n "$tmp" ]; then fail "left $tmp: $*"; rm -rf "$tmp"; return; fi
  held[$current]=$((held[$current] + 1))
}

# expect_ok CMD...: exit 0 (a control case, so that the group can fail for the right reason).
expect_ok() {
  ran[$current]=$((ran[$current] + 1))
  if timeout 300 "$@" >"$work/stdout" 2>"$work/stderr"; then held[$current]=$((held[$current] + 1));
  else fail "exit $? (want 0): $* :: $(head -c 300 "$work/stderr")"; fi
}

# expect_code N CMD...: exit N, one error line (failures that are not bad input: exit 1).
expect_code() {
  local want="$1"; shift
  ran[$current]=$((ran[$current] + 1))
  timeout 120 "$@" >/dev/full 2>"$work/stderr"
  local code=$?
  if [ "$code" -eq "$want" ] && [ "$(wc -l <"$work/stderr")" -eq 1 ]; then held[$current]=$((held[$current] + 1));
  else fail "exit $code (want $want): $* :: $(head -c 300 "$work/stderr")"; fi
}

scenario=data/scenarios/paper.yaml
small="$work/small.yaml"
printf 'name: small\nvertiport: %s/data/vertiport.yaml\nhorizon_steps: 30\nuav: {count: 2}\nnce: {count: 1}\n' "$root" >"$small"

# ---------------------------------------------------------------------------------------------
class "crash: huge or non-finite coordinates"
for p in "1e200 0 0" "0 0 1e155" "nan 0 0" "inf 1 1" "1e6 0 1e7" "-1e308 -1e308 -1e308" "0 0" "1 2 3 4" "x y z"; do
  expect_bad "stdin: line 1" --stdin "$p"$'\n' -- "$bin" geometry-distances
done
expect_bad "stdin: line 2" --stdin $'1 0 2\n1e155 0 0\n' -- "$bin" geometry-distances

# ---------------------------------------------------------------------------------------------
class "wrong exit code: command line"
expect_bad "command line" -- "$bin" run --scenario "$scenario" --controller straight --out "$work/o" --bogus
expect_bad "command line" -- "$bin" run --scenario "$scenario" --controller straight --out
expect_bad "--episodes" -- "$bin" run --scenario "$scenario" --controller straight --out "$work/o" --episodes abc
expect_bad "--safety" -- "$bin" run --scenario "$scenario" --controller straight --out "$work/o" --safety qp
expect_bad "--seed" -- "$bin" run --scenario "$scenario" --controller straight --out "$work/o" --seed 1 --seed 2
expect_bad "--scenario" -- "$bin" run --controller straight --out "$work/o"
expect_bad "command line" -- "$bin" no-such-command
expect_bad "command line" -- "$bin"
expect_bad "--algo" -- "$bin" train --algo ppo --scenario "$scenario" --steps 1 --out "$work/t"
expect_bad "output directory" -- "$bin" run --scenario "$scenario" --controller straight --episodes 1 --out /proc/vp_no/x
expect_bad "output file" -- "$bin" export-octomap --out /proc/vp_no/x.bt

# ---------------------------------------------------------------------------------------------
class "bad value: out-of-range numbers and seeds"
for s in -1 18446744073709551621 1e3 0x10 ""; do
  expect_bad "--seed" -- "$bin" run --scenario "$small" --controller straight --episodes 1 --seed "$s" --out "$work/o"
done
expect_bad "--seed" -- "$bin" demos --scenario "$small" --controller straight --episodes 1 --seed -5 --out "$work/d.bin"
expect_bad "--episodes" -- "$bin" run --scenario "$small" --controller straight --episodes 0 --out "$work/o"
expect_bad "--episodes" -- "$bin" run --scenario "$small" --controller straight --episodes 9223372036854775808 --out "$work/o"
expect_bad "--episodes" -- "$bin" run --scenario "$small" --controller straight --episodes 9223372036854775807 --out "$work/o"
expect_bad "--delta" -- "$bin" validate-geometry --delta 1e200 --samples 10
expect_bad "--delta" -- "$bin" validate-geometry --delta nan --samples 10
expect_bad "--samples" -- "$bin" validate-geometry --samples 0
expect_bad "--resolution" -- "$bin" export-octomap --out "$work/x.bt" --resolution 1e-9
expect_bad "--steps" -- "$bin" train --algo dream --scenario "$small" --steps 0 --out "$work/t"
expect_bad "--time" -- "$bin" plan-bench --out "$work/p.log" --time nan

# ---------------------------------------------------------------------------------------------
class "bad value: YAML files"
y="$work/y"; mkdir -p "$y"
bad_yaml() {  # bad_yaml NAME NEEDLE CONTENT
  printf '%s' "$3" >"$y/$1.yaml"
  expect_bad "$2" -- "$bin" run --scenario "$y/$1.yaml" --controller straight --episodes 1 --out "$work/o"
}
vp="vertiport: $root/data/vertiport.yaml"
bad_yaml dup "seed: duplicate key" "$vp"$'\nseed: 1\nseed: 2\n'
bad_yaml dupnested "uav.count: duplicate key" "$vp"$'\nuav: {count: 2, count: 3}\n'
bad_yaml nonscalar "must be a plain field name" "$vp"$'\n[a, b]: 1\n'
bad_yaml mapkey "must be a plain field name" "$vp"$'\n? {a: 1}\n: 2\n'
bad_yaml seedneg "seed:" "$vp"$'\nseed: -1\n'
bad_yaml seedbig "seed:" "$vp"$'\nseed: 18446744073709551621\n'
bad_yaml dtnan "dt:" "$vp"$'\ndt: .nan\n'
bad_yaml airspace "airspace:" "$vp"$'\nairspace: {lo: [-1e300, -1, 0], hi: [1, 1, 1]}\n'
# Found by fuzz_scenario_yaml / fuzz_vertiport_yaml: yaml-cpp quotes the escaped character, here
# a newline, which broke the one-line message.
for f in tests/fuzz/corpus/fuzz_scenario_yaml/regression-* tests/fuzz/corpus/fuzz_vertiport_yaml/regression-*; do
  expect_bad "malformed YAML" -- "$bin" run --scenario "$f" --controller straight --episodes 1 --out "$work/o"
done
bad_yaml unknown "bogus: unknown field" "$vp"$'\nbogus: 1\n'
bad_yaml malformed "malformed YAML" "$vp"$'\nuav: {count: [\n'
mkdir -p "$y/dir.yaml"
expect_bad "is a directory" -- "$bin" run --scenario "$y/dir.yaml" --controller straight --episodes 1 --out "$work/o"
expect_bad "is a directory" -- "$bin" geometry-distances --vertiport "$y/dir.yaml"
# Vertiport files: region A inside the structure, region of size 0, far-away components.
vert() {  # vert NAME NEEDLE SED-EXPRESSION
  sed -e "$3" data/vertiport.yaml >"$y/$1.yaml"
  expect_bad "$2" --stdin $'0 0 1\n' -- "$bin" geometry-distances --vertiport "$y/$1.yaml"
}
vert regioninside "region_a: grid point" 's/^region_a:.*/region_a: {center: [0.0, 0.0, 0.8], size_x: 0.1, size_y: 0.1, grid_x: 2, grid_y: 2}/'
vert regionzero "size_x: value 0" 's/^region_a:.*/region_a: {center: [0.0, 0.0, 4.5], size_x: 0.0, size_y: 3.0, grid_x: 4, grid_y: 4}/'
vert farcenter "center: coordinates" '0,/center: \[/ s/center: \[[^]]*\]/center: [1e200, 0, 0]/'
# Training configs.
cfg() {  # cfg NAME NEEDLE CONTENT
  printf '%s' "$3" >"$y/$1.yaml"
  expect_bad "$2" -- "$bin" train --algo dream --scenario "$small" --steps 1 --config "$y/$1.yaml" --out "$work/t_$1"
}
cfg beta1 "adam_beta1" $'adam_beta1: 1.0\n'
cfg beta2 "adam_beta2" $'adam_beta2: 1.5\n'
cfg dagger "dagger_beta" $'dagger_beta: 5\n'
cfg dupcfg "epochs: duplicate key" $'epochs: 2\nepochs: 3\n'
cfg width "embedding" $'embedding: 0\n'

# ---------------------------------------------------------------------------------------------
class "bad value: repeated planner options"
expect_bad "max_iterations: option given twice" -- "$bin" run --scenario "$small" --controller ompl:SST,max_iterations=10,max_iterations=20 --episodes 1 --out "$work/o"
expect_bad "--set" -- "$bin" plan-bench --out "$work/p.log" --queries 1 --set goal_bias=0.1 --set goal_bias=0.2

# ---------------------------------------------------------------------------------------------
class "bad value: orca options"
orca_bad() {  # orca_bad NEEDLE CONTROLLER
  expect_bad "$1" -- "$bin" run --scenario "$small" --controller "$2" --episodes 1 --out "$work/o"
}
orca_bad "orca: bogus: unknown orca option" "orca,bogus=1"
orca_bad "orca: time_horizon: value nan" "orca,time_horizon=nan"
orca_bad "orca: time_horizon: value inf" "orca,time_horizon=inf"
orca_bad "orca: time_horizon: value -1" "orca,time_horizon=-1"
orca_bad "orca: time_horizon_obstacles: value 0 " "orca,time_horizon_obstacles=0"
orca_bad "orca: neighbor_dist: value 'far'" "orca,neighbor_dist=far"
orca_bad "orca: margin: option given twice" "orca,margin=0.1,margin=0.2"
expect_ok "$bin" run --scenario "$small" --controller "orca,time_horizon=3" --episodes 1 --out "$work/orca_ok"
expect_ok "$bin" run --scenario "$small" --controller orca --safety cbf --episodes 1 --out "$work/orca_cbf"

# ---------------------------------------------------------------------------------------------
class "bad value: policy and demonstration files"
cp data/policies/dream.pt "$work/flip.pt"
size=$(stat -c %s "$work/flip.pt")
printf '\x55' | dd of="$work/flip.pt" bs=1 seek=$((size / 2)) conv=notrunc status=none
expect_bad "CRC-32" -- "$bin" run --scenario "$small" --controller "dream:$work/flip.pt" --episodes 1 --out "$work/o"
head -c $((size / 2)) data/policies/dream.pt >"$work/half.pt"
expect_bad "half.pt" -- "$bin" run --scenario "$small" --controller "dream:$work/half.pt" --episodes 1 --out "$work/o"
head -c 3000 /dev/urandom >"$work/noise.pt"
expect_bad "noise.pt" -- "$bin" run --scenario "$small" --controller "nno:$work/noise.pt" --episodes 1 --out "$work/o"
expect_bad "is a dream policy" -- "$bin" run --scenario "$small" --controller "nno:data/policies/dream.pt" --episodes 1 --out "$work/o"
expect_ok "$bin" demos --scenario "$scenario" --controller potential --episodes 1 --seed 3 --out "$work/good.bin"
# A NaN in the first record's first ego feature (header 32 bytes + record header 20 bytes).
cp "$work/good.bin" "$work/nan.bin"
printf '\x00\x00\xc0\x7f' | dd of="$work/nan.bin" bs=1 seek=52 conv=notrunc status=none
expect_bad "not finite" -- "$bin" train --algo dream --scenario "$small" --steps 1 --bc "$work/nan.bin" --out "$work/t_nan"
head -c 100 "$work/good.bin" >"$work/short.bin"
expect_bad "truncated" -- "$bin" train --algo dream --scenario "$small" --steps 1 --bc "$work/short.bin" --out "$work/t_short"

# ---------------------------------------------------------------------------------------------
class "corrupt or mixed output: --out ownership and output streams"
expect_ok "$bin" run --scenario "$small" --controller straight --episodes 3 --seed 1 --record --out "$work/own"
expect_bad "not empty" -- "$bin" run --scenario "$small" --controller straight --episodes 1 --seed 1 --out "$work/own"
expect_ok "$bin" run --scenario "$small" --controller straight --episodes 1 --seed 1 --record --force --out "$work/own"
ran[$current]=$((ran[$current] + 1))
n=$(find "$work/own/trajectories" -name 'episode_*.jsonl' | wc -l)
if [ "$n" -eq 1 ]; then held[$current]=$((held[$current] + 1)); else fail "stale trajectories after --force: $n files"; fi
ran[$current]=$((ran[$current] + 1))
if grep -q '"episodes": 1' "$work/own/summary.json" && [ "$(wc -l <"$work/own/episodes.csv")" -eq 3 ]; then
  held[$current]=$((held[$current] + 1)); else fail "summary/episodes.csv not of the second run"; fi
# Values too long for any fixed buffer (rewards near -1e302 print 300 digits): rows stay whole.
sed 's/^name: small$/name: small\nreward: {step: -1e300}/' "$small" >"$work/huge.yaml"
expect_ok "$bin" run --scenario "$work/huge.yaml" --controller straight --episodes 2 --seed 1 --out "$work/huge"
ran[$current]=$((ran[$current] + 1))
if [ "$(wc -l <"$work/huge/episodes.csv")" -eq 5 ] && awk -F, 'NF != 9 || (NR > 1 && length($9) < 300) { bad = 1 } END { exit bad }' "$work/huge/episodes.csv"; then
  held[$current]=$((held[$current] + 1)); else fail "episodes.csv rows with huge rewards not whole"; fi
expect_code 1 "$bin" geometry-distances < <(printf '1 0 2\n')
expect_code 1 "$bin" validate-geometry --samples 100
mkdir -p "$work/rep"; echo '{"controller": "x"}' >"$work/rep/summary.json"
expect_bad "summary.json" -- "$bin" report "$work/rep"
echo '{not json' >"$work/rep/summary.json"
expect_bad "malformed JSON" -- "$bin" report "$work/rep"
# summary.json versions: 1 (no schema_version) and 2 are read, a newer one is refused.
sed '/"schema_version"/d' "$work/own/summary.json" >"$work/rep/summary.json"
expect_ok "$bin" report "$work/rep" "$work/own"
sed 's/"schema_version": 2/"schema_version": 7/' "$work/own/summary.json" >"$work/rep/summary.json"
expect_bad "rep/summary.json: schema_version: value 7 is not supported (this build reads 1-2)" -- "$bin" report "$work/own" "$work/rep"
expect_ok "$bin" train --algo nno --scenario "$small" --steps 1 --seed 1 --out "$work/tr"
expect_bad "not empty" -- "$bin" train --algo nno --scenario "$small" --steps 1 --seed 1 --out "$work/tr"
printf '\x01' | dd of="$work/tr/checkpoints/00000001/model.pt" bs=1 seek=200 conv=notrunc status=none
expect_bad "CRC-32" -- "$bin" train --algo nno --scenario "$small" --steps 2 --seed 1 --resume --out "$work/tr"

# ---------------------------------------------------------------------------------------------
echo
printf '%-60s %6s %6s\n' "class" "cases" "held"
for c in "${order[@]}"; do printf '%-60s %6d %6d\n' "$c" "${ran[$c]}" "${held[$c]}"; done
[ "$failures" -eq 0 ] && echo "all cases held" || echo "$failures cases failed"
[ "$failures" -eq 0 ]
