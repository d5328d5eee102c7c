#!/usr/bin/env bash
# Chooses the safety layer's settings for a policy on validation episodes (seed 2, never the
# evaluation seed 1): every mode of the grid below flies the same episodes around the policy,
# with the layer sensing what the policy senses. Prints one line per setting, best first
# (success, then fewer collisions, then earlier arrival). Usage:
#   bash scripts/select-safety-mode.sh [controller] [episodes]   (default: DREAM, 100)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${VP_BUILD_DIR:-build}/apps/vertiport"
controller="${1:-dream:data/policies/dream.pt}"
episodes="${2:-100}"
out="${VP_OUT:-out}/safety_selection"
mkdir -p "$out"
grid=()
for fallback in nominal brake; do
  for b in 0 0.5 1; do grid+=("ipopt,braking_decel=$b,fallback=$fallback"); done
  for b in 0.5 1; do
    for gamma in 0.1 0.3 0.6; do grid+=("cbf,braking_decel=$b,gamma=$gamma,fallback=$fallback"); done
  done
done
for spec in "${grid[@]}"; do
  dir="$out/$(echo "$spec" | tr ',=.' '___')"
  "$bin" run --scenario data/scenarios/paper.yaml --controller "$controller" --episodes "$episodes" \
    --seed 2 --out "$dir" --safety "$spec" > /dev/null
  /usr/bin/python3 - "$dir/summary.json" "$spec" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
r = j["rates"]
print("%d %d %.3f %s" % (round(r["success"]["rate"] * j["uav_missions"]),
                          round(r["collision"]["rate"] * j["uav_missions"]),
                          j["arrival_time_s"]["mean"], sys.argv[2]))
PY
done | sort -k1,1nr -k2,2n -k3,3n | awk -v m="$((episodes * 6))" \
  'BEGIN { print "successes collisions arrival_s setting (of " m " missions, seed 2)" } { print }'
