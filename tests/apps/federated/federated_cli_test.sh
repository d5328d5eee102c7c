#!/usr/bin/env bash
# `vertiport train --federated` end to end on tiny nets and worlds, PPO and DAgger clients:
# - a client whose every update is lost is left out: the federation's global model is then
#   exactly the other client's, trained alone (`--only`), byte for byte;
# - a federation stopped after round 1 and resumed equals the uninterrupted one, and so does
#   one killed (SIGKILL) at a random moment and resumed;
# - bad federation files exit 2 with one line naming file and field;
# - with `mpi <mpirun>`: 2 ranks write the same log, policy and checkpoints as one process.
# Usage: federated_cli_test.sh <vertiport binary> [mpi <mpirun>]   (from the repository root)
set -uo pipefail
bin="$(realpath "$1")"
mode="${2:-}"
mpirun="${3:-mpirun}"
cd "$(dirname "$0")/../../.."
root="$PWD"
work="$(mktemp -d "${TMPDIR:-/tmp}/vp_federated_test.XXXXXX")"
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

for w in a b c; do
  count=$([ $w = b ] && echo 3 || echo 2)
  cat >"$work/world_$w.yaml" <<YAML
name: $w
vertiport: $root/data/vertiport.yaml
horizon_steps: 40
uav: {count: $count}
nce: {count: $([ $w = c ] && echo 3 || echo 1)}
YAML
done
cat >"$work/train.yaml" <<'YAML'
algo: dream
hidden1: 16
hidden2: 16
sensing_range: 1.5
episodes_per_iteration: 2
epochs: 2
minibatch: 64
normalize_returns: true
target_kl: 0.05
dagger_episodes: 1
dagger_epochs: 1
dagger_beta: 1.0
bc_minibatch: 64
threads: 1
YAML
# $1 file, $2 local training, $3 loss of client b, $4 extra top-level lines
federation() {
  cat >"$1" <<YAML
train_config: $work/train.yaml
seed: 9
rounds: 3
local_iterations: 2
local_training: $2
validation_episodes: 2
deadline_s: 5
held_out: $work/world_c.yaml
$4
clients:
  - {name: a, scenario: $work/world_a.yaml, seed: 11, expert: potential, link: {latency_ms: 20, bandwidth_mbps: 10}}
  - {name: b, scenario: $work/world_b.yaml, seed: 12, expert: potential, link: {latency_ms: 50, loss: $3}}
YAML
}
federation "$work/ppo.yaml" ppo 0.0 ""
federation "$work/dagger.yaml" dagger 0.0 ""
federation "$work/lossy.yaml" ppo 1.0 ""
federation "$work/half.yaml" dagger 0.0 "participation: 0.5"

run() { "$bin" train --federated "$@" 2>>"$work/stderr" >/dev/null; }
# Hashes of a run's checkpoint files; state.json without its wall-clock fields, and not the
# optimisers' files (LibTorch keys an optimiser's saved state by tensor address, so those bytes
# differ from run to run; that state is checked by the rounds that follow a resume).
sums() {
  /usr/bin/python3 - "$1" <<'PY'
import hashlib, json, pathlib, sys
root = pathlib.Path(sys.argv[1])
for f in sorted((root / "rounds").rglob("*")):
    if not f.is_file() or f.name.endswith("optimizer.pt"):
        continue
    data = f.read_bytes()
    if f.name == "state.json":
        j = json.loads(data)
        j.pop("wall_time_s")
        j["curve"] = [row[:-1] for row in j["curve"]]
        data = json.dumps(j, sort_keys=True).encode()
    print(hashlib.sha256(data).hexdigest(), f.relative_to(root))
PY
}
# $1 $2 directories: the same log, policy and checkpoints.
same() {
  cmp -s "$1/federated_log.csv" "$2/federated_log.csv" || { fail "$3: logs differ"; diff "$1/federated_log.csv" "$2/federated_log.csv" | head -5; }
  cmp -s "$1/policy.pt" "$2/policy.pt" || fail "$3: policies differ"
  sums "$1" >"$work/sums1"
  sums "$2" >"$work/sums2"
  cmp -s "$work/sums1" "$work/sums2" || fail "$3: checkpoints differ"
}

if [ "$mode" = "mpi" ]; then
  extra=(--oversubscribe)
  [ "$(id -u)" -eq 0 ] && extra+=(--allow-run-as-root)
  for f in ppo dagger half; do
    run "$work/$f.yaml" --out "$work/$f-one" || fail "$f one process: $(tail -1 "$work/stderr")"
    "$mpirun" "${extra[@]}" -np 2 "$bin" train --federated "$work/$f.yaml" --out "$work/$f-two" \
      >/dev/null 2>>"$work/stderr" || fail "$f 2 ranks: $(tail -1 "$work/stderr")"
    same "$work/$f-one" "$work/$f-two" "$f: 2 ranks vs one process"
  done
  [ "$failures" -eq 0 ] && echo "federated_cli_test (mpi): all checks passed"
  exit $((failures > 0))
fi

# The log: a row per client per round (and the held-out world), bytes accounted.
run "$work/ppo.yaml" --out "$work/ppo-full" || fail "ppo: $(tail -1 "$work/stderr")"
/usr/bin/python3 - "$work/ppo-full/federated_log.csv" <<'PY' || fail "ppo: log content"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 3 * 3, len(rows)
for r in rows:
    if r["client"] == "held_out":
        continue
    assert r["included"] == "1" and r["reason"] == "ok", r
    assert int(r["local_samples"]) > 0 and int(r["bytes_up"]) > 1000 and int(r["bytes_up"]) == int(r["bytes_down"]), r
    # 20 ms + 10 Mbit/s each way for a, 50 ms each way for b, plus the compute time.
    assert float(r["arrival_s"]) > (0.04 if r["client"] == "a" else 0.1), r
    assert 0.0 <= float(r["global_validation_success"]) <= 1.0, r
PY

# A lost client is left out: the global model is the other client's own.
run "$work/lossy.yaml" --out "$work/lossy" || fail "lossy: $(tail -1 "$work/stderr")"
grep -q "^1,b,1,0,lost," "$work/lossy/federated_log.csv" || fail "lossy: the log does not say b was lost"
grep -q "^3,b,1,0,lost,.*,5.0000$" "$work/lossy/federated_log.csv" || fail "lossy: the round does not wait for the deadline"
run "$work/lossy.yaml" --only a --out "$work/alone-a" || fail "alone: $(tail -1 "$work/stderr")"
cmp -s "$work/lossy/policy.pt" "$work/alone-a/policy.pt" || fail "lossy: global model is not client a's alone"

# Stopped after round 1, resumed: the same as uninterrupted (PPO, DAgger, partial participation).
for f in ppo dagger half; do
  [ -d "$work/$f-full" ] || run "$work/$f.yaml" --out "$work/$f-full" || fail "$f: $(tail -1 "$work/stderr")"
  run "$work/$f.yaml" --rounds 1 --out "$work/$f-part" || fail "$f part: $(tail -1 "$work/stderr")"
  run "$work/$f.yaml" --resume --out "$work/$f-part" || fail "$f resume: $(tail -1 "$work/stderr")"
  same "$work/$f-full" "$work/$f-part" "$f: resumed after round 1"
done
grep -q "^[0-9],[ab],0,0,idle," "$work/half-full/federated_log.csv" || fail "half: no client sat a round out"

# Killed at a random moment (after round 1's checkpoint), resumed.
"$bin" train --federated "$work/dagger.yaml" --out "$work/killed" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 400); do [ -f "$work/killed/federation.json" ] && break; sleep 0.05; done
sleep "0.$((RANDOM % 9))"
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
run "$work/dagger.yaml" --resume --out "$work/killed" || fail "killed: resume: $(tail -1 "$work/stderr")"
same "$work/dagger-full" "$work/killed" "dagger: killed and resumed"

# Central: one trainer on both worlds; its log has both clients' validation.
run "$work/ppo.yaml" --central --out "$work/central" || fail "central: $(tail -1 "$work/stderr")"
[ "$(grep -c '^[0-9],[ab],1,1,ok' "$work/central/federated_log.csv")" -eq 6 ] || fail "central: log rows"

# Bad input: exit 2, one line naming the file and the field.
expect2() {  # $1 label, $2 expected text, rest: the command's arguments
  local label="$1" want="$2"
  shift 2
  "$bin" train "$@" >/dev/null 2>"$work/err"
  local code=$?
  [ "$code" -eq 2 ] || fail "$label: exit $code, not 2"
  [ "$(wc -l <"$work/err")" -eq 1 ] || fail "$label: $(wc -l <"$work/err") lines of error"
  grep -q -- "$want" "$work/err" || fail "$label: error '$(cat "$work/err")' lacks '$want'"
}
sed 's/local_training: ppo/local_training: sgd/' "$work/ppo.yaml" >"$work/bad1.yaml"
expect2 "local_training" "bad1.yaml: local_training: value 'sgd'" --federated "$work/bad1.yaml" --out "$work/x1"
sed 's/loss: 0.0/loss: 1.5/' "$work/ppo.yaml" >"$work/bad2.yaml"
expect2 "loss" "bad2.yaml: clients\[1\].link.loss" --federated "$work/bad2.yaml" --out "$work/x2"
sed 's/name: b,/name: a,/' "$work/ppo.yaml" >"$work/bad3.yaml"
expect2 "duplicate name" "used by two clients" --federated "$work/bad3.yaml" --out "$work/x3"
sed "s#$work/world_b.yaml#$work/missing.yaml#" "$work/ppo.yaml" >"$work/bad4.yaml"
expect2 "missing world" "clients.b.scenario" --federated "$work/bad4.yaml" --out "$work/x4"
expect2 "--only unknown" "--only: value 'z'" --federated "$work/ppo.yaml" --only z --out "$work/x5"
expect2 "--scenario with --federated" "--scenario: given with --federated" --federated "$work/ppo.yaml" --scenario x --out "$work/x6"
expect2 "not empty" "directory is not empty" --federated "$work/ppo.yaml" --out "$work/ppo-full"
expect2 "--rounds without --federated" "--rounds: needs --federated" --algo dream --scenario "$work/world_a.yaml" --steps 10 --rounds 2 --out "$work/x7"
# A drawn world the vertiport cannot hold (8 pads) is refused before any round, naming the client.
{ cat "$work/train.yaml"; printf 'uavs_min: 2\nuavs_max: 9\n'; } >"$work/train_big.yaml"
sed "s#$work/train.yaml#$work/train_big.yaml#" "$work/ppo.yaml" >"$work/bad5.yaml"
expect2 "drawn worlds too large" "bad5.yaml: clients.a.scenario: uavs_max/nces_max: scenario 'a': uav.count: value 9" \
  --federated "$work/bad5.yaml" --out "$work/x8"
[ -e "$work/x8/federated_log.csv" ] && fail "drawn worlds too large: a log was written"
echo "garbage" >"$work/ppo-full/federation.json"
expect2 "corrupt manifest" "federation.json: manifest: malformed" --federated "$work/ppo.yaml" --resume --out "$work/ppo-full"

[ "$failures" -eq 0 ] && echo "federated_cli_test: all checks passed"
exit $((failures > 0))
