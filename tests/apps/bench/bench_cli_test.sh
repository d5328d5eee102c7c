#!/usr/bin/env bash
# `vertiport bench` end to end on a small suite: bad suites exit 2 with one error line and
# leave no output; two runs write the same cells.csv (timing columns apart) and paired.csv;
# with `mpi` as second argument, 2 MPI ranks write the same files as one process.
# Usage: bench_cli_test.sh <vertiport binary> [mpi <mpirun>]   (from the repository root)
set -uo pipefail
bin="$(realpath "$1")"
mode="${2:-}"
mpirun="${3:-mpirun}"
cd "$(dirname "$0")/../../.."
root="$PWD"
work="$(mktemp -d "${TMPDIR:-/tmp}/vp_bench_test.XXXXXX")"
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

mkdir -p "$work/suites"
cat >"$work/suites/small.yaml" <<YAML
scenario: $root/data/scenarios/paper.yaml
episodes: 12
sweep_episodes: 7
block_episodes: 5
seed: 3
controllers:
  - {controller: straight, sweeps: false}
  - {controller: potential}
  - {controller: potential, safety: "ipopt,braking_decel=0.5,time_budget_ms=1e9", sweep_episodes: 3}   # no wall-clock budget: exact
sweeps:
  uav.count: [4, 8]
  nce.count: [0, 16]
  link.latency_ms: [0, 100]
points:
  - {uav.count: 8, nce.count: 16, link.latency_ms: 100}
YAML

# Strips the timing columns (by header name) of cells.csv and the timing fields of cells.json.
strip() {
  /usr/bin/python3 - "$1" <<'PY'
import csv, json, sys
d = sys.argv[1]
rows = list(csv.reader(open(d + "/cells.csv", newline="")))
keep = [i for i, name in enumerate(rows[0]) if name not in ("wall_time_s", "env_steps_per_s")]
w = csv.writer(sys.stdout, lineterminator="\n")
for r in rows:
    w.writerow([r[i] for i in keep])
j = json.load(open(d + "/cells.json"))
for c in j["cells"]:
    for k in j["timing_fields"]:
        c.pop(k, None)
print(json.dumps(j, sort_keys=True))
PY
}

if [ "$mode" = "mpi" ]; then
  extra=(--oversubscribe)
  [ "$(id -u)" -eq 0 ] && extra+=(--allow-run-as-root)
  "$bin" bench --suite "$work/suites/small.yaml" --out "$work/one" --quiet >/dev/null 2>"$work/err1" ||
    fail "one process: $(cat "$work/err1")"
  "$mpirun" "${extra[@]}" -np 2 "$bin" bench --suite "$work/suites/small.yaml" --out "$work/two" --quiet \
    >"$work/out2" 2>"$work/err2" || fail "2 ranks: $(cat "$work/err2")"
  # Both ranks ran blocks: "2 ranks (blocks run: N, M)" with N, M > 0.
  grep -Eq '2 ranks \(blocks run: [1-9][0-9]*, [1-9][0-9]*\)' "$work/out2" ||
    fail "2 ranks did not share the work: $(cat "$work/out2")"
  cmp -s <(strip "$work/one") <(strip "$work/two") || fail "2 ranks differ from one process (cells)"
  cmp -s "$work/one/paired.csv" "$work/two/paired.csv" || fail "2 ranks differ from one process (paired.csv)"
  [ "$(wc -l <"$work/two/cells.csv")" -eq 18 ] || fail "cells.csv has $(wc -l <"$work/two/cells.csv") lines, want 18"
  [ "$failures" -eq 0 ] && echo "bench over 2 MPI ranks: cells.csv, cells.json, paired.csv equal to one process"
  exit $((failures > 0))
fi

# expect_bad NEEDLE SUITE-BODY: exit 2, exactly one "error: " line containing NEEDLE, no --out.
expect_bad() {
  local needle="$1" body="$2"
  printf '%s' "$body" >"$work/suites/bad.yaml"
  "$bin" bench --suite "$work/suites/bad.yaml" --out "$work/bad_out" --quiet >/dev/null 2>"$work/err"
  local code=$?
  [ "$code" -eq 2 ] || { fail "exit $code (want 2) for '$needle': $(cat "$work/err")"; return; }
  [ "$(wc -l <"$work/err")" -eq 1 ] && grep -q '^error: ' "$work/err" || { fail "not one error line: $(cat "$work/err")"; return; }
  grep -qF -- "$needle" "$work/err" || fail "message lacks '$needle': $(cat "$work/err")"
  [ ! -e "$work/bad_out" ] || fail "left $work/bad_out for '$needle'"
  ls "$work" | grep -q 'tmp\.' && fail "left a staging directory for '$needle'"
}
scen="scenario: $root/data/scenarios/paper.yaml"
expect_bad "bad.yaml: controllers[0].controller: unknown controller 'warp'" "$scen
controllers:
  - {controller: warp}
"
expect_bad "bad.yaml: sweeps.uav.count[0]: value 0 must be in [1, 1000]" "$scen
controllers:
  - {controller: potential}
sweeps:
  uav.count: [0]
"
expect_bad "bad.yaml: scenario" "scenario: missing.yaml
controllers:
  - {controller: potential}
"
expect_bad "bad.yaml: controllers[0]: " "$scen
controllers:
  - {controller: potential, safety: \"ipopt,braking=3\"}
"
expect_bad "bad.yaml: controllers[0]: " "$scen
controllers:
  - {controller: \"ompl:NOPE\"}
"
mkdir -p "$work/taken" && touch "$work/taken/file"
"$bin" bench --suite "$work/suites/small.yaml" --out "$work/taken" --quiet >/dev/null 2>"$work/err"
[ $? -eq 2 ] && [ -e "$work/taken/file" ] || fail "a non-empty --out was not refused: $(cat "$work/err")"

# Determinism: two runs, the same numbers.
"$bin" bench --suite "$work/suites/small.yaml" --out "$work/a" >"$work/outa" 2>"$work/erra" || fail "run a: $(cat "$work/erra")"
"$bin" bench --suite "$work/suites/small.yaml" --out "$work/b" --quiet >/dev/null 2>&1 || fail "run b"
grep -q 'bench: .*cells, .*episodes/s' "$work/erra" || fail "no progress line on stderr: $(cat "$work/erra")"
cmp -s <(strip "$work/a") <(strip "$work/b") || fail "two runs differ (cells)"
cmp -s "$work/a/paired.csv" "$work/b/paired.csv" || fail "two runs differ (paired.csv)"
# A cell holds what `run` reports for the same episodes: counts and outcomes per pad (these
# travel between ranks in the unit records).
"$bin" run --scenario "$root/data/scenarios/paper.yaml" --controller potential --episodes 12 --seed 3 \
  --out "$work/run_potential" >/dev/null 2>&1 || fail "run potential"
/usr/bin/python3 - "$work/a/cells.json" "$work/run_potential/summary.json" <<'PY' || fail "the potential base cell differs from run's summary.json"
import json, sys
cells = json.load(open(sys.argv[1]))["cells"]
summary = json.load(open(sys.argv[2]))
cell = next(c for c in cells if c["axis"] == "base" and c["controller"] == "potential" and c["safety"] == "none")
by_pad = summary["missions_by_pad"]
sys.exit(not (cell["counts"] == summary["counts"] and cell["missions_by_pad"] == by_pad and "none" not in str(by_pad)))
PY
# 3 base cells + 2 controllers x 7 variants, and a header.
[ "$(wc -l <"$work/a/cells.csv")" -eq 18 ] || fail "cells.csv has $(wc -l <"$work/a/cells.csv") lines, want 18"
# A controller with its own sweep_episodes is paired with the others on the episodes both flew.
grep -q '^uav.count,4,potential,none,potential,"ipopt,braking_decel=0.5,time_budget_ms=1e9",3,12,' "$work/a/paired.csv" ||
  fail "pair on the common 3 episodes missing: $(grep '^uav.count,4,' "$work/a/paired.csv")"
head -1 "$work/a/cells.csv" | grep -q '^schema_version,controller,safety,axis,value,episodes,seed,missions,success_rate,collision_rate,timeout_rate,' ||
  fail "cells.csv header: $(head -1 "$work/a/cells.csv")"
# The figures script draws every figure from a bench directory (Debian's python3-matplotlib).
if /usr/bin/python3 "$root/scripts/bench-figures.py" "$work/a" --learning-curves "$root/data/policies" >"$work/figs" 2>&1; then
  for f in table2 fig5_learning_curves fig6_collision_breakdown fig7_density latency arrival_times; do
    for ext in svg png; do [ -s "$work/a/figures/$f.$ext" ] || fail "figure $f.$ext missing"; done
  done
  grep -q '^| potential | none | 72 |' "$work/a/head_to_head.md" || fail "head_to_head.md lacks the potential row"
  [ ! -e "$work/a/figures/performance_profile.svg" ] || fail "a performance profile without multi-seed rows"
else
  fail "bench-figures.py: $(tail -3 "$work/figs")"
fi
# cells.csv versions: 2 (as written: the schema_version column), 1 (without it) are drawn, a
# newer one is refused with one line and exit 2.
/usr/bin/python3 -c 'import csv, sys; sys.exit(any(r["schema_version"] != "2" for r in csv.DictReader(open(sys.argv[1]))))' \
  "$work/a/cells.csv" || fail "cells.csv rows are not schema_version 2"
for v in 1 3; do
  mkdir -p "$work/v$v" && cp "$work/a/cells.json" "$work/v$v/"
  if [ "$v" = 1 ]; then cut -d, -f2- "$work/a/cells.csv"; else sed '2,$s/^2,/3,/' "$work/a/cells.csv"; fi >"$work/v$v/cells.csv"
done
/usr/bin/python3 "$root/scripts/bench-figures.py" "$work/v1" --learning-curves "$root/data/policies" >/dev/null 2>"$work/err" &&
  [ -s "$work/v1/figures/table2.svg" ] || fail "bench-figures.py on a version-1 cells.csv: $(tail -3 "$work/err")"
/usr/bin/python3 "$root/scripts/bench-figures.py" "$work/v3" >/dev/null 2>"$work/err"
[ $? -eq 2 ] && [ "$(cat "$work/err")" = "error: $work/v3/cells.csv: schema_version: value 3 is not supported (this build reads 1-2)" ] ||
  fail "bench-figures.py on a version-3 cells.csv: $(cat "$work/err")"
printf 'not,a,bench\n' >"$work/junk.csv" && mkdir -p "$work/junk" && cp "$work/junk.csv" "$work/junk/cells.csv"
/usr/bin/python3 "$root/scripts/bench-figures.py" "$work/junk" >/dev/null 2>"$work/err"
[ $? -eq 2 ] && grep -q '^error: ' "$work/err" || fail "bench-figures.py on a bad directory: $(cat "$work/err")"
# --force replaces a whole directory; --episodes overrides both episode counts.
"$bin" bench --suite "$work/suites/small.yaml" --out "$work/a" --force --episodes 2 --quiet >/dev/null 2>&1 || fail "--force"
/usr/bin/python3 -c 'import csv, sys; sys.exit(any(r["episodes"] != "2" for r in csv.DictReader(open(sys.argv[1]))))' \
  "$work/a/cells.csv" || fail "--episodes 2 not applied"

# Multi-seed rows (`policies:`, learned controllers: only when this binary has them): each run
# flies the suite's episodes; per-seed rates, IQM and its interval in cells.csv, P(A > B) between
# two multi-seed rows in paired.csv, the performance profile; bad entries exit 2 with one line.
if "$bin" describe-policy "$root/data/policies/dream.pt" >/dev/null 2>&1; then
  pol="$root/data/policies"
  mkdir -p "$work/pol" && cp "$pol/dream_potential.pt" "$work/pol/copy.pt"  # a third seed: the same file
  cat >"$work/suites/seeds.yaml" <<YAML
scenario: $root/data/scenarios/paper.yaml
episodes: 4
block_episodes: 3
seed: 5
controllers:
  - {controller: potential}
  - {controller: "dream:$pol/dream.pt"}
  - {controller: dream, policies: [$pol/dream.pt, $pol/dream_potential.pt]}
  - {controller: dream, policies: [$pol/dream_potential.pt, $pol/dream.pt, $work/pol/copy.pt], label: dream-b}
YAML
  "$bin" bench --suite "$work/suites/seeds.yaml" --out "$work/seeds" --quiet >/dev/null 2>"$work/err" ||
    fail "multi-seed bench: $(cat "$work/err")"
  /usr/bin/python3 - "$work/seeds" <<'PY' || fail "multi-seed columns"
import csv, json, sys
d = sys.argv[1]
cells = {r["controller"]: r for r in csv.DictReader(open(d + "/cells.csv", newline=""))}
ok = True
def check(cond, what):
    global ok
    if not cond:
        print("multi-seed: " + what)
        ok = False
pot, single, a, b = cells["potential"], [v for k, v in cells.items() if k.startswith("dream:")][0], cells["dream"], cells["dream-b"]
for r in (pot, single):
    check(all(r[c] == "" for c in ("seed_success_rates", "iqm", "iqm_lo", "iqm_hi")), "single-policy row has multi-seed values")
ra = [float(x) for x in a["seed_success_rates"].split(";")]
rb = [float(x) for x in b["seed_success_rates"].split(";")]
check(len(ra) == 2 and len(rb) == 3, "seed counts %s %s" % (ra, rb))
# Run 0 of `dream` is dream.pt on the same episodes as the single-policy row; dream-b's runs 0 and 2 are the same file.
check(abs(ra[0] - float(single["success_rate"])) < 1e-6, "run 0 %s != single row %s" % (ra[0], single["success_rate"]))
check(rb[1] == ra[0] and rb[0] == ra[1] == rb[2], "runs of the same file differ: %s %s" % (ra, rb))
check(int(a["missions"]) == 2 * int(pot["missions"]) and int(b["missions"]) == 3 * int(pot["missions"]), "pooled missions")
check(abs(float(a["success_rate"]) - sum(ra) / 2) < 1e-6, "pooled success rate")
for r, rates in ((a, ra), (b, rb)):
    check(float(r["iqm_lo"]) <= float(r["iqm"]) <= float(r["iqm_hi"]), "iqm outside its interval")
    check(abs(float(r["iqm"]) - sum(rates) / len(rates)) < 1e-6, "iqm of 2-3 runs is their mean")
pairs = {(r["controller_a"], r["controller_b"]): r for r in csv.DictReader(open(d + "/paired.csv", newline=""))}
ab = pairs[("dream", "dream-b")]
check(ab["prob_improvement"] != "" and float(ab["prob_improvement_lo"]) <= float(ab["prob_improvement"]) <= float(ab["prob_improvement_hi"]), "P(A > B) %s" % ab)
check(ab["mcnemar_exact_p"] == "" and ab["difference"] != "", "multi-seed pair columns")
ps = pairs[("potential", single["controller"])]
check(ps["prob_improvement"] == "" and ps["mcnemar_exact_p"] != "", "single pair columns")
pa = pairs[("potential", "dream")]
check(pa["prob_improvement"] == "" and pa["mcnemar_exact_p"] == "" and pa["bootstrap_ci_lo"] != "", "single vs multi-seed columns")
j = [c for c in json.load(open(d + "/cells.json"))["cells"] if c["controller"] == "dream"][0]
check(len(j["seed_success_rates"]) == 2 and len(j["policies"]) == 2, "cells.json")
sys.exit(not ok)
PY
  /usr/bin/python3 "$root/scripts/bench-figures.py" "$work/seeds" --learning-curves "$root/data/policies" >/dev/null 2>"$work/err" &&
    [ -s "$work/seeds/figures/performance_profile.svg" ] || fail "no performance profile: $(tail -3 "$work/err")"
  expect_bad "bad.yaml: controllers[0].policies[1]: " "$scen
controllers:
  - {controller: dream, policies: [$pol/dream.pt, $pol/nno.pt]}
"
  expect_bad "bad.yaml: controllers[0].policies: controller 'potential' takes no policy file" "$scen
controllers:
  - {controller: potential, policies: [$pol/dream.pt]}
"
  expect_bad "bad.yaml: controllers[0].policies[1]: file '$pol/none.pt' does not exist" "$scen
controllers:
  - {controller: dream, policies: [$pol/dream.pt, $pol/none.pt]}
"
  expect_bad "bad.yaml: controllers[0].policies: must be a non-empty list" "$scen
controllers:
  - {controller: nno, policies: []}
"
fi
[ "$failures" -eq 0 ] && echo "bench: bad suites, determinism, --force, --episodes: all held"
exit $((failures > 0))
