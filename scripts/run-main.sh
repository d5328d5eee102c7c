#!/usr/bin/env bash
# README command 1: install, build and run the main job on the embedded default data:
# the geometry kernel's validation, then the head-to-head evaluation of every controller on the
# paper scenario (6 UAVs, 4 NCEs, 100 episodes, seed 1: the same episodes for every row).
# Output goes to ${VP_OUT:-out}/; the table is ${VP_OUT:-out}/head_to_head.md, the browser report
# with 3D replays of the recorded episodes ${VP_OUT:-out}/report.html.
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
    --episodes "$episodes" --seed 1 --out "$out/run_$name" --record --force "$@"
  runs+=("$out/run_$name")
}
# Safety modes, each row on the same episodes; the layer senses what the wrapped controller
# senses (the policies' 1.5 m, the scenario's 3 m for the classical controllers):
#   ipopt                    the paper's projection: next-position constraint alone (b = 0),
#                            the original action when no safe one exists
#   ipopt,braking_decel=0.5  the same with room to brake at 0.5 m/s^2 before contact
#   ipopt,braking_decel=0.5,fallback=brake
#                            and braking when no safe action exists (the best setting on
#                            validation episodes, seed 2: scripts/select-safety-mode.sh)
#   cbf                      discrete-time CBF, h(x+) >= (1 - gamma) h(x), braking-aware barrier
safety_modes=(ipopt ipopt,braking_decel=0.5 ipopt,braking_decel=0.5,fallback=brake cbf)
fly_with_modes() {  # fly_with_modes <name> <controller>
  fly "$1" "$2"
  local mode
  for mode in "${safety_modes[@]}"; do
    fly "$1_safety_${mode//[,=.]/_}" "$2" --safety "$mode"
  done
}
fly straight straight
fly_with_modes potential potential
for policy in dream nno; do
  if [ -f "data/policies/$policy.pt" ]; then
    fly_with_modes "$policy" "$policy:data/policies/$policy.pt"
  fi
done
fly ompl_sst ompl:SST

echo "== 5. the table"
"$bin" report "${runs[@]}" --out "$out/head_to_head.md"

echo "== 6. the browser report: table, figures, 3D replays of the failed episodes ($out/report.html)"
viewer="${VP_BUILD_DIR:-build}/apps/web/viewer.js"
if [ -f "$viewer" ]; then
  "$bin" view "${runs[@]}" --out "$out/report.html" --max-replay-mb 24 --title "Head to head: paper scenario, $episodes episodes, seed 1"
else
  echo "skipped: $viewer was not built (node and npm were not found when the build ran)"
fi
