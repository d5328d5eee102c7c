#!/usr/bin/env bash
# README command 1: install, build and run the main job on the embedded default data:
# the geometry kernel's validation, then the paper's evaluation with `vertiport bench`
# (data/suites/paper.yaml: every controller on the paper scenario, 6 UAVs, 4 NCEs, 100 episodes,
# seed 1, the same episodes for every row; the Fig. 7 density sweeps and the latency sweep).
# Output goes to ${VP_OUT:-out}/: bench/cells.csv, bench/paired.csv, bench/figures/, the table
# head_to_head.md, the browser report with 3D replays of recorded episodes report.html.
# VP_EPISODES=N flies N episodes in every cell (a quick check); VP_RANKS=1 one process.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
bin="${VP_BUILD_DIR:-build}/apps/vertiport"
out="${VP_OUT:-out}"
episodes="${VP_EPISODES:-100}"
mkdir -p "$out"
# What made this output (scripts/refresh-results.sh copies it into docs/results/SOURCE.md).
{
  echo "commit: $(git rev-parse HEAD 2>/dev/null || echo unknown)$(git diff --quiet HEAD 2>/dev/null || echo ' (with uncommitted changes)')"
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo), $(. /etc/os-release && echo "$PRETTY_NAME")"
  echo "command: VP_EPISODES=${VP_EPISODES:-} VP_RANKS=${VP_RANKS:-2} bash scripts/run-main.sh"
  echo "episodes: $episodes"
} >"$out/manifest.txt"

echo "== 1. geometry kernel: closed form and FCL against CGAL exact arithmetic"
"$bin" validate-geometry --samples 200000 --seed 1

echo "== 2. signed distances of a few points to the structure (x y z -> distance component)"
printf '1 0 2\n1 0 0.9\n0 0 3\n0.5 0 1.4\n2 2 0.5\n' | "$bin" geometry-distances

echo "== 3. OctoMap occupancy of the structure inflated by 0.2 m"
"$bin" export-octomap --out "$out/vertiport.bt" --resolution 0.05 --inflate 0.2

echo "== 4. the paper's evaluation: data/suites/paper.yaml (Table II, Fig. 7 sweeps, edge latency)"
# Table II rows: 100 episodes each; sweep cells: 30 (ompl:SST 10); seed 1, the same episodes for
# every controller. Both cores through MPI when Open MPI is installed, else one process.
bench=(bench --suite data/suites/paper.yaml --out "$out/bench" --force)
[ -n "${VP_EPISODES:-}" ] && bench+=(--episodes "$VP_EPISODES")
ranks="${VP_RANKS:-2}"
if command -v mpirun >/dev/null && [ "$ranks" -gt 1 ]; then
  mpi=(mpirun -np "$ranks" --oversubscribe)
  [ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
  "${mpi[@]}" "$bin" "${bench[@]}"
else
  "$bin" "${bench[@]}"
fi

echo "== 5. the figures ($out/bench/figures/) and the Table II rows ($out/head_to_head.md)"
/usr/bin/python3 scripts/bench-figures.py "$out/bench" --learning-curves data/policies
cp "$out/bench/head_to_head.md" "$out/head_to_head.md"

echo "== 6. the browser report with 3D replays of recorded episodes ($out/report.html)"
viewer="${VP_BUILD_DIR:-build}/apps/web/viewer.js"
if [ -f "$viewer" ]; then
  # A few Table II rows flown again with --record (bench keeps no trajectories): the same
  # 100 episodes of seed 1, so their numbers equal the bench's base cells.
  runs=()
  fly() {  # fly <name> <controller> [run options...]
    local name="$1" controller="$2"
    shift 2
    "$bin" run --scenario data/scenarios/paper.yaml --controller "$controller" \
      --episodes "$episodes" --seed 1 --out "$out/run_$name" --record --force "$@" >/dev/null
    runs+=("$out/run_$name")
  }
  fly straight straight
  fly potential potential
  fly dream dream:data/policies/dream.pt
  fly dream_safety dream:data/policies/dream.pt --safety ipopt,braking_decel=0.5,fallback=brake
  fly nno nno:data/policies/nno.pt
  "$bin" view "${runs[@]}" --out "$out/report.html" --max-replay-mb 24 --title "Head to head: paper scenario, $episodes episodes, seed 1"
else
  echo "skipped: $viewer was not built (node and npm were not found when the build ran)"
fi
