#!/usr/bin/env bash
# README command 1: install, build and run the main job on the embedded default data:
# the geometry kernel's validation, then the head-to-head evaluation of every controller on the
# paper scenario (6 UAVs, 4 NCEs, 100 episodes, seed 1: the same episodes for every row).
# Output goes to ${VP_OUT:-out}/; the table is ${VP_OUT:-out}/head_to_head.md.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
bin="${VP_BUILD_DIR:-build}/apps/vertiport"
out="${VP_OUT:-out}"
episodes="${VP_EPISODES:-100}"
mkdir -p "$out"

echo "== 1. geometry kernel: closed form and FCL against CGAL exact arithmetic"
"$bin" validate-geometry --samples 200000 --seed 1

echo "== 2. signed distances of a few points to the structure (x y z -> distance component)"
printf '1 0 2\n1 0 0.9\n0 0 3\n0.5 0 1.4\n2 2 0.5\n' | "$bin" geometry-distances

echo "== 3. OctoMap occupancy of the structure inflated by 0.2 m"
"$bin" export-octomap --out "$out/vertiport.bt" --resolution 0.05 --inflate 0.2

echo "== 4. head to head on data/scenarios/paper.yaml, $episodes episodes, seed 1"
runs=()
fly() {  # fly <name> <controller> [run options...]
  local name="$1" controller="$2"
  shift 2
  echo "-- $name"
  "$bin" run --scenario data/scenarios/paper.yaml --controller "$controller" \
    --episodes "$episodes" --seed 1 --out "$out/run_$name" --force "$@"
  runs+=("$out/run_$name")
}
fly straight straight
fly potential potential
fly potential_safety potential --safety ipopt
for policy in dream nno; do
  if [ -f "data/policies/$policy.pt" ]; then
    fly "$policy" "$policy:data/policies/$policy.pt"
    fly "${policy}_safety" "$policy:data/policies/$policy.pt" --safety ipopt
  fi
done
fly ompl_sst ompl:SST

echo "== 5. the table"
"$bin" report "${runs[@]}" --out "$out/head_to_head.md"
