#!/usr/bin/env bash
# Picks the policy to ship from one or more training runs, on validation episodes only
# (seed 2; the test seed 1 is never looked at):
#   stage 1: every snapshot and the final policy of each run on 50 episodes of seed 2;
#   stage 2: the 3 best of each run (ties: the later) on 200 episodes of seed 2;
#   the best stage-2 score wins (ties: the run named later, then the later policy).
# Usage: scripts/select-policy.sh dream|nno RUN_DIR... (from the repository root)
# Writes RUN_DIR/validation.txt and RUN_DIR/validation200.txt ("policy successes missions",
# incremental: lines already there are kept) and prints the winner's path.
# VP=path/to/vertiport selects the binary (default build/apps/vertiport).
set -euo pipefail
kind=${1:?usage: select-policy.sh dream|nno RUN_DIR...}; shift
[ "$kind" = dream ] || [ "$kind" = nno ] || { echo "select-policy.sh: kind '$kind' must be dream or nno" >&2; exit 2; }
[ $# -ge 1 ] || { echo "select-policy.sh: no run directory" >&2; exit 2; }
vp=${VP:-build/apps/vertiport}

# score RUN NAME EPISODES OUT: appends "NAME successes missions" unless OUT has NAME.
score() {
  local run=$1 name=$2 episodes=$3 out=$4 path tmp
  grep -q "^$name " "$out" 2>/dev/null && return 0
  path=$run/snapshots/$name
  [ "$name" = final ] && path=$run/policy.pt
  tmp=$(mktemp -d)
  "$vp" run --scenario data/scenarios/paper.yaml --controller "$kind:$path" \
    --episodes "$episodes" --seed 2 --out "$tmp" --force >/dev/null
  python3 -c 'import json, sys
s = json.load(open(sys.argv[1]))
print(sys.argv[2], s["counts"]["success"], s["uav_missions"])' "$tmp/summary.json" "$name" >> "$out"
  rm -rf "$tmp"
}

best=""; best_score=-1
for run in "$@"; do
  [ -f "$run/policy.pt" ] || { echo "select-policy.sh: $run/policy.pt: no final policy (not a finished run)" >&2; exit 2; }
  names=$(ls "$run/snapshots" 2>/dev/null | sort -t_ -k2 -n; echo final)
  for name in $names; do score "$run" "$name" 50 "$run/validation.txt"; done
  # Stage 2: the 3 best of stage 1, in stage-1 order so that ties go to the later policy.
  top=$(awk '{print NR, $1, $2}' "$run/validation.txt" | sort -k3,3n -k1,1n | tail -3 | awk '{print $2}')
  for name in $top; do score "$run" "$name" 200 "$run/validation200.txt"; done
  for name in $names; do  # step order, so that ties go to the later policy
    grep -qx "$name" <<< "$top" || continue
    read -r _ successes _ < <(grep "^$name " "$run/validation200.txt")
    if [ "$successes" -ge "$best_score" ]; then
      best_score=$successes
      best=$run/snapshots/$name; [ "$name" = final ] && best=$run/policy.pt
    fi
  done
done
echo "best: $best ($best_score successes on 200 episodes of seed 2)"
