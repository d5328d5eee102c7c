#!/usr/bin/env bash
# README command 1: install, build and run the main job on the embedded default data.
# Output goes to ${VP_OUT:-out}/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
bin="${VP_BUILD_DIR:-build}/apps/vertiport"
out="${VP_OUT:-out}"
mkdir -p "$out"

echo "== 1. geometry kernel: closed form and FCL against CGAL exact arithmetic"
"$bin" validate-geometry --samples 200000 --seed 1

echo "== 2. signed distances of a few points to the structure (x y z -> distance component)"
printf '1 0 2\n1 0 0.9\n0 0 3\n0.5 0 1.4\n2 2 0.5\n' | "$bin" geometry-distances

echo "== 3. OctoMap occupancy of the structure inflated by 0.2 m"
"$bin" export-octomap --out "$out/vertiport.bt" --resolution 0.05 --inflate 0.2

echo "== 4. the paper scenario (6 UAVs, 4 NCEs), 100 episodes, seed 1"
for controller in straight potential; do
  "$bin" run --scenario data/scenarios/paper.yaml --controller "$controller" \
    --episodes 100 --seed 1 --out "$out/run_$controller"
done
