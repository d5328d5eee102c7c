#!/usr/bin/env bash
# The federation experiment of the README ("Federated training"): on the three vertiports of
# data/federated/three_vertiports.yaml, FedAvg against one trainer on the union of their data
# (--central) and against each client alone (--only), the same DAgger rounds and expert
# everywhere; then every policy flies 100 episodes (seed 1) of every client's world and of
# the held-out world. Writes OUT/<run>/ (training), OUT/eval/<run>_<world>/ (runs) and
# OUT/results.csv. A run that is complete is not trained again (--resume continues a killed one).
# Usage: scripts/federated-experiment.sh OUT [EPISODES]   (from a built tree: build/apps/vertiport)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:?usage: federated-experiment.sh OUT [EPISODES]}"
episodes="${2:-100}"
bin="${VP_BIN:-build/apps/vertiport}"
fed=data/federated/three_vertiports.yaml
clients=(crowded fast busy)
mkdir -p "$out"

train() {  # $1 run name, rest: extra flags
  local name="$1"
  shift
  if [ -f "$out/$name/federation.json" ]; then
    "$bin" train --federated "$fed" --out "$out/$name" --resume "$@" 2>"$out/$name.resume.log"
  else
    "$bin" train --federated "$fed" --out "$out/$name" "$@" 2>"$out/$name.log"
  fi
}
train fedavg
train central --central
for c in "${clients[@]}"; do train "alone_$c" --only "$c"; done

mkdir -p "$out/eval"
echo "policy,world,missions,success,collision,timeout" >"$out/results.csv"
# For reference: DREAM's DAgger student of `potential` (trained on the paper's world alone, as
# each client is on its own), the shipped DREAM (drawn worlds, CBF-wrapped expert) and the
# clients' expert.
for run in fedavg central "${clients[@]/#/alone_}" dream_potential shipped_dream potential; do
  controller="dream:$out/$run/policy.pt"
  [ "$run" = dream_potential ] && controller=dream:data/policies/dream_potential.pt
  [ "$run" = shipped_dream ] && controller=dream:data/policies/dream.pt
  [ "$run" = potential ] && controller=potential
  for world in "${clients[@]}" held_out; do
    dir="$out/eval/${run}_$world"
    "$bin" run --controller "$controller" --scenario "data/federated/worlds/$world.yaml" \
      --episodes "$episodes" --seed 1 --out "$dir" --force >/dev/null
    /usr/bin/python3 - "$dir/episodes.csv" "$run" "$world" >>"$out/results.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
n = len(rows)
count = lambda o: sum(r["outcome"].split(":")[0] == o for r in rows)
print(f"{sys.argv[2]},{sys.argv[3]},{n},{count('success') / n:.4f},{count('collision') / n:.4f},{count('timeout') / n:.4f}")
PY
  done
done
column -s, -t "$out/results.csv"

# Communication per run, from the training logs: bytes over all rounds and clients, and the
# simulated time on the links. FedAvg's log has each round's time (download, compute, upload,
# the deadline when an update is lost); central's clients upload their experience (latency +
# bytes / bandwidth on the same links, the slowest client per round); alone runs send nothing.
/usr/bin/python3 - "$out" "$fed" <<'PY' | tee "$out/communication.csv"
import csv, sys, yaml
out, fed = sys.argv[1], yaml.safe_load(open(sys.argv[2]))
links = {c["name"]: c.get("link", {}) for c in fed["clients"]}
print("run,rounds,bytes_total,bytes_per_round,simulated_link_time_s,updates_lost")
for run in ["fedavg", "central"] + ["alone_" + c for c in links]:
    rows = [r for r in csv.DictReader(open(f"{out}/{run}/federated_log.csv")) if r["client"] != "held_out"]
    rounds = sorted({int(r["round"]) for r in rows})
    total = sum(int(r["bytes_up"]) + int(r["bytes_down"]) for r in rows)
    lost = sum(r["reason"] == "lost" for r in rows)
    if run == "central":
        def upload(r):
            l = links[r["client"]]
            bw = l.get("bandwidth_mbps", 0)
            return l.get("latency_ms", 0) / 1000 + (8 * int(r["bytes_up"]) / (bw * 1e6) if bw else 0)
        time = sum(max(upload(r) for r in rows if int(r["round"]) == k) for k in rounds)
    else:
        time = sum(float(next(r for r in rows if int(r["round"]) == k)["round_time_s"]) for k in rounds)
    print(f"{run},{len(rounds)},{total},{total // max(1, len(rounds))},{time:.1f},{lost}")
PY
