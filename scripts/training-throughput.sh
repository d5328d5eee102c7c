#!/bin/bash
# Training throughput in the regime of a trained policy: PPO from the
# stage-1 students with data/train/dream_finetune.yaml (critic warm-up off; NNO: --algo nno,
# nno_k 5), 50 000 env steps, seed 1, with 1 and 2 threads, ROUNDS rounds; several binaries are
# interleaved run by run so that they see the same machine state.
#
#   scripts/training-throughput.sh [BINARY...]      (default: build/apps/vertiport)
#   ROUNDS=3 STEPS=50000 scripts/training-throughput.sh /tmp/old/vertiport build/apps/vertiport
#
# One line per run: round, binary, algorithm, threads, agent steps/s, then the trainer's time
# shares; the median per (binary, algorithm, threads) at the end. Run from the repository root
# on an otherwise idle machine.
#
# The machine's own speed moves between measurements (up to 13 % here), so each round also
# times OpenBLAS's sgemm at NNO's update shapes on two threads (learning_bench, if built; BENCH
# names another copy): figures from different days compare at a similar sgemm rate.
set -euo pipefail
cd "$(dirname "$0")/.."
binaries=("$@")
[ ${#binaries[@]} -gt 0 ] || binaries=(build/apps/vertiport)
rounds=${ROUNDS:-3}
steps=${STEPS:-50000}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for k in dream nno; do
  for t in 1 2; do
    sed -e 's/^critic_warmup_iterations: .*/critic_warmup_iterations: 0/' -e "s/^threads: .*/threads: $t/" \
      data/train/dream_finetune.yaml > "$work/${k}_t$t.yaml"
    if [ $k = nno ]; then sed -i -e 's/^algo: dream/algo: nno/' -e 's/^pooling: mean/nno_k: 5/' "$work/${k}_t$t.yaml"; fi
    grep -q "^threads: $t" "$work/${k}_t$t.yaml" || { echo "error: could not set threads in the config" >&2; exit 2; }
  done
done

results="$work/results.txt"
bench=${BENCH:-build/tests/bench/learning_bench}
sgemm="$work/sgemm.txt"
for round in $(seq 1 "$rounds"); do
  if [ -x "$bench" ]; then
    g=$("$bench" --benchmark_filter='SgemmAtUpdateShapes/encoder:1/minibatch:512/shards:2/' 2>/dev/null |
      sed -n 's/.*GFLOPs=\([0-9.]*\).*/\1/p' | head -1)
    echo "$round sgemm at NNO's update shapes, 2 threads: $g GFLOP/s" | tee -a "$sgemm"
  fi
  for b in "${binaries[@]}"; do
    for k in dream nno; do
      for t in 2 1; do
        log=$("$b" train --algo $k --config "$work/${k}_t$t.yaml" --init data/policies/${k}_potential.pt \
          --scenario data/scenarios/paper.yaml --steps "$steps" --seed 1 --out "$work/run" --force 2>&1)
        rate=$(echo "$log" | sed -n 's/^done: .* \([0-9]*\) agent steps in \([0-9.]*\) s.*/\1 \2/p' | awk '{printf "%.0f", $1 / $2}')
        shares=$(echo "$log" | grep '^time shares' | tail -1)
        echo "$round $b $k $t $rate  $shares" | tee -a "$results"
      done
    done
  done
done
echo "median agent steps/s (binary, algorithm, threads):"
awk '{print $2, $3, $4, $5}' "$results" | sort -k1,1 -k2,2 -k3,3n -k4,4n |
  awk '{key = $1 " " $2 " " $3; v[key] = v[key] " " $4; n[key]++}
       END {for (k in v) {split(substr(v[k], 2), a, " "); m = a[int((n[k] + 1) / 2)]; print k, m}}' | sort
if [ -s "$sgemm" ]; then
  echo "median sgemm GFLOP/s (NNO's update shapes, 2 threads): $(awk '{print $(NF - 1)}' "$sgemm" | sort -n |
    awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}')"
fi
